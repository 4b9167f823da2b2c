"""What a scene may need of the machine's memory, estimated before it is allocated.

A scene file of a few bytes can ask for more than any machine has (a PointInstancer of 10^9
instances, a mesh of 10^8 faces, a hundred 8192² textures). The loader adds up what each
part will need, from counts it reads before it builds anything, and refuses a scene past the
budget with one line naming the prim and the figure, instead of letting numpy or USD run out
of memory half-way.

The budget is the memory this process can still use: the smaller of the machine's available
memory (/proc/meminfo's MemAvailable) and what the address-space limit (``ulimit -v``) leaves,
or ``CLSHADE_MEMORY_GB`` where set (a number of GiB: more where swap is welcome, less to keep
room for other work). The per-item figures are measured peaks of loading and rendering
(tests/scene/test_limits.py keeps them honest), rounded up.
"""

from __future__ import annotations

import os
import time

from ..errors import SceneError, environment_number

# measured peaks (resident set of `clshade render`, 2-core EPYC): a grid mesh of 10^6 points and
# 10^6 quads takes 520 MB above an empty scene; 10^6 instances of a cube (24 points, 12
# triangles) take 3.8 GB
BYTES_PER_INSTANCE = 600        # a placed draw: its matrix and copies, its path, the per-draw lists
BYTES_PER_TRIANGLE = 80         # a placed triangle: indices, material, shading, prim, upload
BYTES_PER_VERTEX = 100          # a placed vertex: position, normal, colour, st, upload
BYTES_PER_FACE = 260            # a mesh face while it is read and triangulated (counts, indices, fan)
BYTES_PER_TEXEL = 16            # RGBA, its mip chain, the packed texels and their upload
GIB = 1 << 30


def _meminfo_available() -> int | None:
    try:
        with open("/proc/meminfo") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return None


def _address_space_left() -> int | None:
    """What ``ulimit -v`` leaves of the address space (None where unlimited or unknown)."""
    try:
        import resource
        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
        if soft == resource.RLIM_INFINITY:
            return None
        with open("/proc/self/statm") as f:
            used = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
        return max(0, soft - used)
    except (ImportError, OSError, ValueError, IndexError):
        return None


_MEASURED = [-1e9, 0]           # (when, bytes): the machine's figure, read at most once a second


def budget_bytes() -> int:
    """Bytes a scene may plan to use: $CLSHADE_MEMORY_GB, else what this process can still get."""
    forced = environment_number("CLSHADE_MEMORY_GB", 0.0, low=0, high=1 << 20)
    if forced:
        return int(forced * GIB)
    now = time.monotonic()
    if now - _MEASURED[0] > 1.0:
        known = [b for b in (_meminfo_available(), _address_space_left()) if b is not None]
        _MEASURED[:] = [now, min(known) if known else 64 * GIB]
    return _MEASURED[1]


def check_bytes(need: float, file: str, prim: str, attribute: str, what: str) -> None:
    """Refuse (SceneError) ``what`` (a figure: "1e+07 instances") needing ``need`` bytes
    beyond the budget."""
    budget = budget_bytes()
    if need > budget:
        raise SceneError(file, prim, attribute,
                         f"{what} need about {need / GIB:.3g} GiB, more than the {budget / GIB:.3g} GiB "
                         "this process can use (CLSHADE_MEMORY_GB sets another budget)")
