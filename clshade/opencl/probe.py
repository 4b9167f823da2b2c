"""Which vector width (LANES, cl/lanes.h) a device runs correctly, decided in a child.

The shading stages compute LANES pixels per work-item as OpenCL vectors. Whether a width
works is a property of the device's compiler, not of the scene, and a wrong answer can take
the process down: on a CPU that PoCL 3.0 targets without AVX-512 (Zen 4 is `znver3` to it, and
most CPUs have no AVX-512 at all), `exp` on a float16 segfaults or breaks kernel creation,
`double16` runs and returns wrong numbers, and `double8` takes the compiler 40 s to crash. A
compiler crash cannot be caught inside the process, so each width is tried in a child process
(``python -m clshade.commands.probe_child``, probe_child.py) the first time a device is used:

1. build every stage at that width, specialised to each of three small scenes (each scene's
   own builds, as a render makes them), in two children side by side on two cores,
2. render the scenes, which use every stage, light type, shading mode and fog path, and
3. compare their visibility with the reference rasterizer and their colours with the float64
   reference (``clshade/reference/shading.py``).

The generic builds (every term compiled in: ``--no-specialize``, the report) are other code,
checked apart the first time a generic render asks (their kernels take PoCL 27 s at width 16:
docs/devices.md has the figures of a first run). So are the builds of several coverage samples
and blended transparency (``--samples``, translucent materials: docs/spec.md §8), the first
time a render needs them: a half-plane's edge against its closed-form coverage and blended
layers against the float64 sorted composite, at 4 samples.

Beside the check, one more child renders the scene of the render that asked (``Prebuild``) at
the width being checked: its compiles share the cores with the check's instead of following
them, and where the check passes its builds join the user's PoCL cache with the check's, so the
render finds its own programs built. Its answer never decides the width.

A crash, a time-out, a failed build or a wrong pixel rejects the width, and the next narrower
one is tried. The answers are kept on disk (``cache_dir()``), keyed by the device's platform,
name, driver, version string (which carries the compiler's target) and the kernels' source
digest, so a device is probed once per clshade version.

``CLSHADE_VECTOR_WIDTH=16|8|4|2|1`` forces a width (for testing every path on any machine);
a forced width that the probe rejects on the device is refused with the probe's reason.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import stat
import sys
import threading
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pyopencl as cl

from . import pocl_cpu
from .. import cachedir
from ..output import replace_whole
from ..errors import DeviceError
from .programs import device_label, kernel_digest
from .probe_children import ProbeResult, run_child, stop_children, timeout_s  # noqa: F401  (the CLI's, the tests')

try:
    import fcntl                   # POSIX: the lock between processes (xdist's workers, two clshades)
except ImportError:                # pragma: no cover
    fcntl = None

LANE_CHOICES = (16, 8, 4, 2, 1)
PROBE_VERSION = 3            # raise when the check or the builds change: every device is probed again

# LLVM CPU names (the end of PoCL's "HSTR:" target string) with and without 512-bit vectors.
# They only order the widths tried first: an unknown name starts at 16 and falls back.
_AVX512 = ("avx512", "knl", "knm", "cannonlake", "icelake", "tigerlake", "cooperlake",
           "cascadelake", "sapphirerapids", "rocketlake", "graniterapids", "emeraldrapids",
           "diamondrapids", "znver4", "znver5", "x86-64-v4")
_AVX2 = ("haswell", "broadwell", "skylake", "znver", "alderlake", "raptorlake", "meteorlake",
         "arrowlake", "lunarlake", "gracemont", "sierraforest", "grandridge", "bdver4",
         "core-avx2", "x86-64-v3", "sandybridge", "ivybridge", "bdver", "btver2")
_128 = ("aarch64", "arm", "neon", "x86-64-v2", "nehalem", "westmere", "silvermont", "goldmont",
        "core2", "penryn", "btver1", "riscv", "ppc", "power")


# ------------------------------------------------------------------------------------------------
# What the device is
# ------------------------------------------------------------------------------------------------

def target(device: cl.Device) -> str:
    """The compiler's target as the device states it: PoCL's version string ends in
    "HSTR: pthread-x86_64-unknown-linux-gnu-znver3" (the last part is the CPU it compiles for)."""
    version = device.version
    hstr = version.split("HSTR:", 1)[1].strip() if "HSTR:" in version else ""
    cpu = pocl_cpu.retargeted(device)          # a CPU that PoCL's LLVM did not know (pocl_cpu.py)
    return hstr.rsplit("-", 1)[0] + "-" + cpu if cpu and hstr else hstr


def identity(device: cl.Device) -> dict:
    """What makes two devices the same for the probe: the platform, the device, its driver and
    target, and the kernels' sources (a new clshade probes again)."""
    return {"platform": device.platform.name.strip(), "platform_version": device.platform.version.strip(),
            "device": device.name.strip(), "device_version": device.version.strip(),
            "driver": device.driver_version.strip(), "target": target(device), "kernels": kernel_digest(), "probe": PROBE_VERSION}


def vector_bits(device: cl.Device) -> int | None:
    """Register width the target suggests (512, 256, 128), None where it says nothing."""
    if not device.type & cl.device_type.CPU:
        return None
    t = target(device).lower() or device.name.lower()
    cpu = t.rsplit("-gnu-", 1)[-1] if "-gnu-" in t else t
    for names, bits in ((_AVX512, 512), (_AVX2, 256), (_128, 128)):
        if any(n in cpu for n in names):
            return bits
    return None


def candidate_lanes(device: cl.Device, double: bool) -> tuple:
    """Widths to try, widest first: the register width over the element size on CPUs (16
    floats with AVX-512, 8 with AVX2, 4 with SSE or NEON; doubles half as many), from 16 down
    on an unknown CPU, and on GPUs the device's preferred width, then 1."""
    if not device.type & cl.device_type.CPU:
        pref = device.preferred_vector_width_double if double else device.preferred_vector_width_float
        return tuple(sorted({w for w in (pref, 1) if w in LANE_CHOICES}, reverse=True))
    bits = vector_bits(device)
    first = 16 if bits is None else max(1, bits // (64 if double else 32))
    return tuple(w for w in LANE_CHOICES if w <= first)


# ------------------------------------------------------------------------------------------------
# The answers on disk
# ------------------------------------------------------------------------------------------------

def cache_dir() -> Path:
    """clshade's cache folder (cachedir.py: $CLSHADE_CACHE_DIR, else under a real home)."""
    return cachedir.clshade_dir()


def _record_path(ident: dict) -> Path:
    key = hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:20]
    return cache_dir() / "probe" / f"{key}.json"


RECORD_MAX_BYTES = 1 << 20         # a probe record is a few hundred bytes


def _load(ident: dict) -> dict:
    """The record's answers for ``ident``; {} for anything else: a missing, foreign or malformed
    record (a list, a key missing, /dev/zero, a FIFO), which the next answer rewrites."""
    path = _record_path(ident)
    try:
        st = os.stat(path)
        if not stat.S_ISREG(st.st_mode) or st.st_size > RECORD_MAX_BYTES:
            return {}
        rec = json.loads(path.read_text())
    except (OSError, ValueError, UnicodeDecodeError):
        return {}
    if not isinstance(rec, dict) or rec.get("identity") != ident or not isinstance(rec.get("results"), dict):
        return {}
    if rec.get("check") != _check(ident, rec["results"]):
        return {}                  # edited or damaged: the answers are not the ones a child gave
    results = {}
    for precision, widths in rec["results"].items():
        if precision in ("single", "double") and isinstance(widths, dict):
            results[precision] = {w: a for w, a in widths.items()
                                  if isinstance(a, dict) and isinstance(a.get("ok"), bool)
                                  and isinstance(a.get("reason", ""), str) and isinstance(a.get("seconds", 0.0), (int, float))}
    return {k: v for k, v in results.items() if v}


def _check(ident: dict, results) -> str:
    """The record's own check: a digest of its identity and answers."""
    return hashlib.sha256(json.dumps([ident, results], sort_keys=True).encode()).hexdigest()[:16]


def _store(ident: dict, results: dict) -> None:
    """The record, written whole (a temporary file renamed over whatever is there, a FIFO or
    device included: it is clshade's own file)."""
    text = json.dumps({"identity": ident, "results": results, "check": _check(ident, results)}, indent=1)
    try:
        replace_whole(_record_path(ident), lambda tmp: Path(tmp).write_text(text))
    except OSError:
        pass                       # a read-only cache: probe again next time


_MEMO: dict = {}
_THREAD_LOCKS: dict = {}


@contextlib.contextmanager
def _locked(path: Path):
    """Hold ``path``'s lock against this process's other threads and other processes: one
    child probes a width while any other asker of the same width waits for its answer."""
    with _THREAD_LOCKS.setdefault(str(path), threading.Lock()):
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            f = open(path, "a")
        except OSError:            # a read-only cache: no lock between processes
            yield
            return
        with f:
            if fcntl is not None:
                fcntl.flock(f, fcntl.LOCK_EX)
            yield


def _key(double: bool) -> str:
    return "double" if double else "single"


def _width_key(lanes: int, generic: bool, coverage: bool = False) -> str:
    """The record's key of a width's answer: "16" for the specialised builds, "16/generic",
    "16/coverage" (several samples and blending)."""
    return f"{lanes}/coverage" if coverage else f"{lanes}/generic" if generic else str(lanes)


def _known(ident: dict, double: bool, lanes: int, generic: bool = False, coverage: bool = False) -> ProbeResult | None:
    known = _load(ident).get(_key(double), {}).get(_width_key(lanes, generic, coverage))
    if known is None:
        return None
    return ProbeResult(lanes, double, bool(known["ok"]), known.get("reason", ""), known.get("seconds", 0.0))


def probe(device: cl.Device, index: str, double: bool, lanes: int, generic: bool = False,
          coverage: bool = False, prebuild: "Prebuild | None" = None) -> ProbeResult:
    """Whether ``lanes`` runs on the device (the one at ``index``, as 'clshade devices' lists
    it), from memory, disk, or a child process; ``generic``: the generic builds (every term
    compiled in: --no-specialize, the report's generic rows), checked apart and only when asked
    for, since they take a child twice as long as the specialised ones; ``coverage``: the
    builds of several samples and blending (docs/spec.md §8), checked apart the first time a
    render needs them; ``prebuild``: the render that asked, built beside the check (Prebuild)."""
    ident = identity(device)
    memo_key = (json.dumps(ident, sort_keys=True), double, lanes, generic, coverage)
    if memo_key in _MEMO:
        return _MEMO[memo_key]
    r = _known(ident, double, lanes, generic, coverage)
    if r is None:
        record = _record_path(ident)
        kind = ".coverage" if coverage else ".generic" if generic else ""
        with _locked(record.parent / "locks" / f"{record.stem}.{_key(double)}.{lanes}{kind}"):
            r = _known(ident, double, lanes, generic, coverage)   # another asker may have probed it meanwhile
            if r is None:
                _first_use_notice(device)
                asking = prebuild.file() if prebuild is not None else None
                build = {"build": asking} if asking else {}
                r = (run_child(index, ident, double, lanes, coverage=True, **build) if coverage else
                     run_child(index, ident, double, lanes, generic=True, **build) if generic else
                     run_child(index, ident, double, lanes, **build))
                with _locked(record.parent / "locks" / record.stem):
                    results = _load(ident)             # the answers of other widths, as they are now
                    results.setdefault(_key(double), {})[_width_key(lanes, generic, coverage)] = {
                        "ok": r.ok, "reason": r.reason, "seconds": round(r.seconds, 2)}
                    _store(ident, results)
    _MEMO[memo_key] = r
    return r


_NOTICED: set = set()


def _first_use_notice(device: cl.Device) -> None:
    """One line before a device's first probe, so that a first run does not wait in silence
    (CLSHADE_QUIET=1, set by --quiet, keeps it back)."""
    if device.int_ptr in _NOTICED or os.environ.get("CLSHADE_QUIET", "") not in ("", "0"):
        return
    _NOTICED.add(device.int_ptr)
    print(f"clshade: first use of {device_label(device)}: checking which vector widths its compiler runs "
          "correctly (once per device and clshade version; 10-20 s on 2 cores)", file=sys.stderr, flush=True)


def probe_lanes(device: cl.Device, index: str, double: bool, choices=LANE_CHOICES, generic: bool = False) -> dict:
    """{width: ProbeResult} for several widths, the children that are needed running side by
    side, one per core (each child's compiler is single-threaded): the tests that render at
    every width ask for all of them."""
    workers = max(1, min(len(choices), os.cpu_count() or 1))
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return dict(zip(choices, pool.map(lambda w: probe(device, index, double, w, generic), choices)))


# ------------------------------------------------------------------------------------------------
# Choosing
# ------------------------------------------------------------------------------------------------

def known(devices) -> bool:
    """Whether every device's single-precision answers are on disk already."""
    return all(_load(identity(d)).get("single") for _, d in devices)


def forced_lanes() -> int | None:
    text = os.environ.get("CLSHADE_VECTOR_WIDTH", "").strip()
    if not text:
        return None
    if not (text.isascii() and text.isdigit()) or int(text) not in LANE_CHOICES:
        raise DeviceError(f"CLSHADE_VECTOR_WIDTH must be one of {', '.join(map(str, LANE_CHOICES))}, got {text!r}")
    return int(text)


def lanes(device: cl.Device, index: str, double: bool, generic: bool = False, coverage: bool = False,
          prebuild: "Prebuild | None" = None) -> int:
    """The width the shading stages use on this device: CLSHADE_VECTOR_WIDTH if set (and the
    probe accepts it), else the widest candidate that the probe accepts (``generic``: for the
    generic builds; ``coverage``: and for several samples and blending; ``prebuild``: the
    render that asked, whose programs a child builds beside the first check a width needs)."""
    def check(w):
        r = probe(device, index, double, w, generic, prebuild=prebuild)
        return probe(device, index, double, w, coverage=True) if r.ok and coverage else r

    forced = forced_lanes()
    if forced is not None:
        r = check(forced)
        if not r.ok:
            runs = [w for w in LANE_CHOICES if w < forced and check(w).ok][:1]
            raise DeviceError(f"CLSHADE_VECTOR_WIDTH={forced} does not run on {device_label(device)} "
                              f"in {_key(double)} precision ({r.reason})"
                              + (f"; width {runs[0]} does" if runs else ""))
        return forced
    tried = []
    for w in candidate_lanes(device, double):
        r = check(w)
        if r.ok:
            return w
        tried.append(r.describe())
    raise DeviceError(f"no vector width runs on {device_label(device)} "
                      f"in {_key(double)} precision ({'; '.join(tried)}); try another --device "
                      "(see 'clshade devices')")


class Prebuild:
    """The render that asks for a width, as a file that a child renders at the width being
    checked, beside the check (probe_children.run_child): on a first run its compiles share the
    cores with the check's instead of following them (a fresh machine's first image, 2 cores:
    benchmarks/bench_first_image.py). Only a scene of at most MAX_BYTES is written; a larger one
    compiles after the check, as before. The file is removed at exit."""

    MAX_BYTES = 32 << 20

    def __init__(self, scene, precision: str, specialize: bool, aovs: bool = False):
        self.job = {"scene": scene, "precision": precision, "specialize": specialize, "aovs": aovs}
        self.path = None

    def file(self) -> str | None:
        if self.path is None:
            import atexit
            import pickle
            import tempfile
            if _array_bytes(self.job["scene"]) > self.MAX_BYTES:
                self.path = ""
                return None
            data = pickle.dumps(self.job, protocol=pickle.HIGHEST_PROTOCOL)
            fd, self.path = tempfile.mkstemp(prefix="clshade-prebuild-", suffix=".pickle")
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            atexit.register(lambda path=self.path: Path(path).unlink(missing_ok=True))
        return self.path or None


def _array_bytes(value) -> int:
    """The bytes of the numpy arrays in a dataclass and the dataclasses, tuples and lists in it."""
    import dataclasses
    if hasattr(value, "nbytes") and hasattr(value, "dtype"):
        return int(value.nbytes)
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return sum(_array_bytes(getattr(value, f.name)) for f in dataclasses.fields(value))
    if isinstance(value, (tuple, list)):
        return sum(_array_bytes(v) for v in value)
    return 0
