"""PoCL on a CPU that its LLVM does not know: name a CPU it does know, with the same features.

PoCL asks LLVM for the host CPU's name and compiles every kernel for it. pip's PoCL 3.0 carries
LLVM 14, which names CPUs newer than itself (AMD's Zen 5, family 26, for one) ``generic``; its
distro build then passes ``-target-cpu generic`` to clang, which refuses it ("unknown target
CPU 'generic'"), so no program builds at all. Newer PoCLs fall back to the CPU of the kernel
library they chose by the CPU's features; this module does the same for PoCL 3.0: where a
PoCL CPU device's target (the end of "HSTR:" in its version string) is ``generic`` on x86-64,
it points the device's CPU name at the CPU that PoCL's own kernel-library variants name for
the features the CPU reports (``/proc/cpuinfo``), e.g. ``skylake-avx512`` for AVX-512.

The name lives in PoCL's device record (``cl_device_id->llvm_cpu``, 640 bytes in on PoCL
3.0-rc2). It is found by its value: the first pointer among the record's first 1 KB that points
at the string "generic" (every address read is checked against ``/proc/self/maps`` first; the
heap beyond the record can hold other such pointers, so the scan stops at 1 KB, inside the
record's named fields). Nothing is changed where no such pointer is found; ``CLSHADE_POCL_RETARGET=0`` turns this off. docs/devices.md says
more. Measured on a 2-core Zen 5 (pip's PoCL 3.0-rc2): every build failed before; with
``skylake-avx512`` the kernels build and run as fast as under Debian's PoCL 3.1.
"""

from __future__ import annotations

import ctypes
import os
import platform

import pyopencl as cl

# PoCL's x86-64 kernel-library variants (widest first): the flags each needs, and the LLVM CPU
# that PoCL's distro builds name for it.
VARIANTS = (
    (("avx512f", "avx512bw", "avx512vl", "avx512dq"), "skylake-avx512"),
    (("avx2", "fma", "f16c"), "haswell"),
    (("avx", "f16c"), "ivybridge"),
    (("avx",), "sandybridge"),
    (("sse4_1",), "penryn"),
    (("ssse3",), "core2"),
    ((), "x86-64"),
)
SCAN_WORDS = 128                 # the device record's first 1 KB: its names, versions and the CPU

_KEEP: dict = {}                 # device record address -> the C string put there (kept alive)


def cpu_flags() -> set:
    """The CPU's feature flags as Linux reports them (empty where it does not)."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("flags"):
                    return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


def known_cpu(flags: set) -> str:
    """The LLVM CPU of the widest PoCL kernel-library variant that ``flags`` allow."""
    return next(cpu for needs, cpu in VARIANTS if all(f in flags for f in needs))


def needs_retarget(device: cl.Device) -> bool:
    version = device.version
    return (platform.machine() in ("x86_64", "AMD64") and bool(device.type & cl.device_type.CPU)
            and "pocl" in device.platform.name.lower() + device.platform.version.lower()
            and "HSTR:" in version and version.rsplit("-", 1)[-1].strip() == "generic"
            and os.environ.get("CLSHADE_POCL_RETARGET", "1") != "0")


def retargeted(device: cl.Device) -> str | None:
    """The CPU name this module gave the device (None: it has its own)."""
    name = _KEEP.get(getattr(device, "int_ptr", None))
    return name.value.decode() if name is not None else None


def retarget(device: cl.Device) -> str | None:
    """Give a PoCL device whose LLVM CPU is ``generic`` a CPU that its compiler knows (see the
    module's docstring); returns the name now in force, None where nothing was changed."""
    if getattr(device, "int_ptr", None) in _KEEP:
        return retargeted(device)
    if not needs_retarget(device):
        return None
    slots = _pointers_to(device.int_ptr, b"generic\0")
    if not slots:
        return None
    name = ctypes.create_string_buffer(known_cpu(cpu_flags()).encode())
    ctypes.c_uint64.from_address(slots[0]).value = ctypes.addressof(name)
    _KEEP[device.int_ptr] = name
    return name.value.decode()


def _readable() -> list:
    spans = []
    try:
        with open("/proc/self/maps") as f:
            for line in f:
                span, perms = line.split()[:2]
                if perms.startswith("r"):
                    lo, hi = (int(x, 16) for x in span.split("-"))
                    spans.append((lo, hi))
    except OSError:
        pass
    return spans


def _pointers_to(base: int, text: bytes) -> list:
    """Addresses of the words in [base, base + SCAN_WORDS words) that point at ``text``."""
    spans = _readable()

    def ok(addr: int, n: int) -> bool:
        return any(lo <= addr and addr + n <= hi for lo, hi in spans)

    found = []
    for i in range(SCAN_WORDS):
        slot = base + 8 * i
        if not ok(slot, 8):
            break
        value = ctypes.c_uint64.from_address(slot).value
        if value > 4096 and ok(value, len(text)) and ctypes.string_at(value, len(text)) == text:
            found.append(slot)
    return found
