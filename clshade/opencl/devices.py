"""OpenCL platform and device choice.

The default is PoCL (the CPU runtime that pip installs), else the first CPU device, else the
first device of any kind. Where several PoCL platforms are present (pip's and the system's,
say), the default is the one whose probed vector width is widest, then the newer PoCL:
measured on a Zen 4 with pip's PoCL 3.0 (target znver3, width 8) beside Debian's PoCL 3.1
(target skylake-avx512, width 16), the second renders 1080p frames 1.5x faster.
``--device`` (or ``CLSHADE_DEVICE``) takes ``P:D`` indices as listed by ``clshade devices``,
or a case-insensitive substring of "platform / device".
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

import pyopencl as cl

from . import caches, pocl_cpu, probe
from ..errors import DeviceError, SceneError, environment_number
from .programs import is_pocl


OpenCLError = cl.Error          # what a command catches of the OpenCL runtime's own errors


@dataclass(frozen=True)
class DeviceInfo:
    index: str
    platform: str
    name: str
    kind: str
    fp64: bool
    compute_units: int

    def __str__(self) -> str:
        return (f"{self.index}  {self.platform} / {self.name}  [{self.kind}, "
                f"{self.compute_units} compute units, fp64 {'yes' if self.fp64 else 'no'}]")


def _kind(d: cl.Device) -> str:
    t = d.type
    return "gpu" if t & cl.device_type.GPU else "cpu" if t & cl.device_type.CPU else "other"


_PLATFORM_ERROR: list = []      # why the OpenCL loader found no platform, where it said
POCL_THREADS_MAX = 4096         # PoCL aborts the process where it cannot start the threads it is told to


def all_devices() -> list[tuple[DeviceInfo, cl.Device]]:
    # PoCL reads its thread count when the platform starts, and aborts where the threads cannot be made
    environment_number("POCL_MAX_PTHREAD_COUNT", 0, integer=True, low=1, high=POCL_THREADS_MAX)
    caches.choose()                  # PoCL reads its cache folder when the platform starts
    out = []
    try:
        platforms = cl.get_platforms()
    except cl.Error as e:
        _PLATFORM_ERROR[:] = [str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__]
        return out
    for pi, p in enumerate(platforms):
        try:
            devices = p.get_devices()
        except cl.Error:
            continue
        for di, d in enumerate(devices):
            pocl_cpu.retarget(d)                 # PoCL 3.0 on a CPU its LLVM does not know
            fp64 = bool(d.double_fp_config) if hasattr(d, "double_fp_config") else False
            out.append((DeviceInfo(f"{pi}:{di}", p.name.strip(), d.name.strip(), _kind(d), fp64,
                                   d.max_compute_units), d))
    return out


def choose_device(spec: str | None = None) -> tuple[DeviceInfo, cl.Device]:
    """The device named by ``spec`` (or $CLSHADE_DEVICE), else the default order above."""
    source = "--device" if spec else "$CLSHADE_DEVICE"
    spec = spec or os.environ.get("CLSHADE_DEVICE") or None
    devices = all_devices()
    if not devices:
        why = f"the OpenCL loader says: {_PLATFORM_ERROR[0]}; " if _PLATFORM_ERROR else ""
        raise DeviceError(f"no OpenCL device found ({why}is pocl-binary-distribution installed?)")
    if spec:
        for info, d in devices:
            if spec == info.index:
                return info, d
        for info, d in devices:
            if spec.lower() in f"{info.platform} / {info.name}".lower():
                return info, d
        raise SceneError(source, "", "", f"no OpenCL device matches {spec!r}; see 'clshade devices'")
    return default_device(devices)[0]


def _pocl_version(d: cl.Device) -> tuple:
    m = re.search(r"PoCL (\d+)\.(\d+)", d.platform.version)
    return (int(m.group(1)), int(m.group(2))) if m else (0, 0)


def default_device(devices) -> tuple[tuple[DeviceInfo, cl.Device], str]:
    """(the default device, why it was chosen)."""
    pocl = [(i, d) for i, d in devices if is_pocl(d)]
    if len(pocl) == 1:
        return pocl[0], "the only PoCL device"
    if pocl:
        def rank(entry):
            info, d = entry
            try:
                width = probe.lanes(d, info.index, False)
            except DeviceError:
                width = 0                        # no width runs: last
            return (width, _pocl_version(d))
        ranked = sorted(pocl, key=rank, reverse=True)
        width, version = rank(ranked[0])
        return ranked[0], (f"of {len(pocl)} PoCL devices, the widest vector width that runs ({width}), "
                           f"then the newest PoCL ({version[0]}.{version[1]})")
    for info, d in devices:
        if info.kind == "cpu":
            return (info, d), "no PoCL: the first CPU device"
    return devices[0], "no PoCL and no CPU device: the first device"
