"""clshade: the classic lighting model, exactly and fast, on any OpenCL device.

    import clshade
    image = clshade.render("scene.usda", shading="phong")     # (H, W, 4) uint8
    frame = clshade.Renderer().render("scene.usda", fog="exp2")
    scene = clshade.load("scene.usda")

docs/api.md describes the API; docs/architecture.md the package. Importing clshade imports
nothing heavy and changes no global state: the API loads on first use.
"""

from __future__ import annotations

__all__ = ["Frame", "Options", "Renderer", "__version__", "load", "render", "render_frames"]


def _version() -> str:
    try:
        from importlib.metadata import version
        return version("clshade")
    except Exception:  # noqa: BLE001  (a checkout that is not installed)
        return "0+unknown"


__version__ = _version()


def __getattr__(name: str):
    if name in ("Frame", "Renderer", "load", "render"):
        from .commands import api
        return getattr(api, name)
    if name == "Options":
        from .commands.options import Options
        return Options
    if name == "render_frames":
        from .commands.dask_frames import render_frames
        return render_frames
    raise AttributeError(f"module 'clshade' has no attribute {name!r}")
