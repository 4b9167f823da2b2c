"""The OpenCL wing: SceneBuffers to images on an OpenCL device. Nothing else imports pyopencl.

    devices.py    platforms and devices, the default choice      pocl_cpu.py  PoCL on an unknown CPU
    probe.py      which vector width a device runs (in a child)  programs.py  sources, builds, cache
    probe_children.py  the probe's children, side by side        caches.py    PoCL's and pytools' caches, kept safe
    features.py   what a scene needs: the -D defines             layout.py    the records' fields
    pack.py       SceneBuffers into those records                upload.py    buffers on the device
    clusters.py   back-face culling by cluster (its test)        stages.py    one function per stage
    renderer.py   the driver: Renderer.render(scene) -> Frame     cl/          the kernels, one .cl a stage

docs/architecture.md draws the data flow.
"""

from .renderer import Frame, Renderer

__all__ = ["Frame", "Renderer"]
