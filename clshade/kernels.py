"""Reading kernels/*.cl, building programs, and caching them.

Programs are cached in memory on an explicit key (stage source and header text, options,
device), so a second frame or render in the same process compiles nothing; pyopencl keeps
binaries on disk on the same inputs, and PoCL its own cache (POCL_CACHE_DIR), so a new process
pays only a reload. ``Kernels.compile_s`` adds up the time spent building.
"""

from __future__ import annotations

import hashlib
import time
from pathlib import Path

import pyopencl as cl

STAGES = ("transform", "setup", "bin", "raster", "light", "fog", "shade", "resolve")


def kernel_dir() -> Path:
    """kernels/ of a source checkout, else the copy inside the installed wheel."""
    here = Path(__file__).resolve().parent
    checkout = here.parent / "kernels"
    if (checkout / "common.h").is_file():
        return checkout
    return here / "cl"            # the wheel ships kernels/ as clshade/cl/


_SOURCES: dict = {}


def source(stage: str) -> tuple[str, str]:
    """(source text, digest of source plus header) of a stage."""
    if stage not in _SOURCES:
        d = kernel_dir()
        text = (d / f"{stage}.cl").read_text()
        header = (d / "common.h").read_text()
        _SOURCES[stage] = (text, hashlib.sha256((text + header).encode()).hexdigest())
    return _SOURCES[stage]


def device_options(device: cl.Device) -> tuple:
    """Options that follow from the device, not the scene: CLS_BUILTINS on PoCL, whose
    OpenCL builtins are calls that cost 10-40x their arithmetic (see kernels/common.h)."""
    pocl = "Portable Computing Language" in device.platform.name
    return ("-DCLS_BUILTINS=1",) if pocl else ()


class Kernels:
    """Built programs for one context, cached on (stage digest, options, device)."""

    _programs: dict = {}  # shared by every instance: key -> cl.Program

    def __init__(self, context: cl.Context, device: cl.Device):
        self.context, self.device = context, device
        self.compile_s = 0.0
        self._kernels: dict = {}

    def program(self, stage: str, options: tuple) -> cl.Program:
        text, digest = source(stage)
        options = tuple(options) + device_options(self.device)
        key = (digest, options, self.device.int_ptr, self.context.int_ptr)
        prog = Kernels._programs.get(key)
        if prog is None:
            t0 = time.perf_counter()
            opts = list(options) + [f"-I{kernel_dir()}"]
            prog = cl.Program(self.context, text).build(options=opts, devices=[self.device])
            self.compile_s += time.perf_counter() - t0
            Kernels._programs[key] = prog
        return prog

    def kernel(self, stage: str, name: str, options: tuple) -> cl.Kernel:
        """A cl.Kernel object, reused between frames (its arguments are set anew each call)."""
        key = (stage, name, options)
        k = self._kernels.get(key)
        if k is None:
            k = getattr(self.program(stage, options), name)
            self._kernels[key] = k
        return k
