"""OpenCL platform and device choice.

The default is PoCL (the CPU runtime that pip installs), else the first CPU device, else the
first device of any kind. ``--device`` (or ``CLSHADE_DEVICE``) takes ``P:D`` indices as listed
by ``clshade devices``, or a case-insensitive substring of "platform / device".
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import pyopencl as cl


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


def all_devices() -> list[tuple[DeviceInfo, cl.Device]]:
    out = []
    try:
        platforms = cl.get_platforms()
    except cl.Error:
        return out
    for pi, p in enumerate(platforms):
        try:
            devices = p.get_devices()
        except cl.Error:
            continue
        for di, d in enumerate(devices):
            fp64 = bool(d.double_fp_config) if hasattr(d, "double_fp_config") else False
            out.append((DeviceInfo(f"{pi}:{di}", p.name.strip(), d.name.strip(), _kind(d), fp64,
                                   d.max_compute_units), d))
    return out


def choose_device(spec: str | None = None) -> tuple[DeviceInfo, cl.Device]:
    """The device named by ``spec`` (or $CLSHADE_DEVICE), else the default order above."""
    spec = spec or os.environ.get("CLSHADE_DEVICE") or None
    devices = all_devices()
    if not devices:
        raise RuntimeError("no OpenCL device found (is pocl-binary-distribution installed?)")
    if spec:
        for info, d in devices:
            if spec == info.index:
                return info, d
        for info, d in devices:
            if spec.lower() in f"{info.platform} / {info.name}".lower():
                return info, d
        raise RuntimeError(f"no OpenCL device matches {spec!r}; see 'clshade devices'")
    for pred in (lambda i: "portable computing language" in i.platform.lower() or "pocl" in i.platform.lower(),
                 lambda i: i.kind == "cpu", lambda i: True):
        for info, d in devices:
            if pred(info):
                return info, d
    raise AssertionError("unreachable")
