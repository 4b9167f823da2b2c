"""SceneError: a scene that cannot be rendered as written (docs/spec.md §6); DeviceError: an
OpenCL device that cannot run a stage (the CLI prints either as one line)."""


class SceneError(Exception):
    """Names the file, the prim and the attribute, so the CLI can print one clear line."""

    def __init__(self, file: str, prim: str, attribute: str, message: str):
        self.file, self.prim, self.attribute, self.message = file, prim, attribute, message
        super().__init__(str(self))

    def __str__(self) -> str:
        where = ":".join(x for x in (self.file, self.prim) if x)
        if self.attribute:
            where += f".{self.attribute}" if self.prim else f":{self.attribute}"
        return f"{where}: {self.message}" if where else self.message


class DeviceError(RuntimeError):
    """A device, width or build that cannot run: one line naming the device (and the stage),
    with a hint (another --device, another CLSHADE_VECTOR_WIDTH)."""


def environment_number(name: str, default: float, *, integer: bool = False, low: float = 0,
                       high: float = float("inf")):
    """The environment variable ``name`` as a finite number in [low, high] (an int where
    ``integer``), ``default`` where unset or empty; anything else is a SceneError naming it."""
    import math
    import os
    text = os.environ.get(name, "").strip()
    if not text:
        return default
    try:
        value = int(text) if integer and text.isascii() else float(text)
    except ValueError:
        value = math.nan
    if integer and not isinstance(value, int) or not math.isfinite(value) or not low <= value <= high:
        kind = "an integer" if integer else "a number"
        raise SceneError(f"${name}", "", "", f"must be {kind} from {low:.10g} to {high:.10g}, got {text!r}")
    return value
