"""Reading cl/*.cl, building programs, and caching them.

Builds are quiet: the compiler's warnings (``-w``) and pyopencl's CompilerWarning are shown
only with CLSHADE_VERBOSE=1 (``clshade --verbose``).

Programs are cached in memory on an explicit key (stage source and header text, options,
device), so a second frame or render in the same process compiles nothing; pyopencl keeps
binaries on disk on the same inputs, and PoCL its own cache (POCL_CACHE_DIR), so a new process
pays only a reload. ``Kernels.compile_s`` adds up the time spent building. A stage goes to
the compiler with its headers inlined (``#line`` keeps the messages' files and lines), so no
build option names where cl/ sits: a checkout or install elsewhere reuses those caches.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import sys
import time
import warnings
from pathlib import Path

import pyopencl as cl

from ..errors import DeviceError

def kernel_dir() -> Path:
    """The kernels' sources: cl/ beside this module, in a checkout and an install alike."""
    return Path(__file__).resolve().parent / "cl"


_SOURCES: dict = {}
_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')


def _with_headers(name: str, seen: set) -> str:
    """cl/<name> with each `#include "h"` replaced by h's text, each header once (they
    have include guards), `#line` keeping the compiler's messages on the right file and line.
    A build then needs no `-I` naming where cl/ sits, so pyopencl's and PoCL's caches
    (keyed on source and options) are shared by every checkout and install of the same
    kernels, wherever they are."""
    out = []
    for n, line in enumerate((kernel_dir() / name).read_text().splitlines(), 1):
        m = _INCLUDE.match(line)
        if m is None:
            out.append(line)
            continue
        if m.group(1) not in seen:
            seen.add(m.group(1))
            out += [f'#line 1 "{m.group(1)}"', _with_headers(m.group(1), seen)]
        out.append(f'#line {n + 1} "{name}"')
    return "\n".join(out)


@functools.lru_cache(maxsize=None)
def kernel_digest() -> str:
    """Digest of every kernel source and header: the program cache's key and the probe's."""
    h = hashlib.sha256()
    for p in sorted(kernel_dir().iterdir()):
        if p.suffix in (".cl", ".h"):
            h.update(p.name.encode() + p.read_bytes())
    return h.hexdigest()[:16]


def source(stage: str) -> tuple[str, str]:
    """(source text with its headers, digest of the kernel sources), the program cache's key."""
    if stage not in _SOURCES:
        _SOURCES[stage] = (_with_headers(f"{stage}.cl", set()) + "\n", kernel_digest())
    return _SOURCES[stage]


def device_label(device: cl.Device) -> str:
    """"platform / device", as messages name a device."""
    return f"{device.platform.name.strip()} / {device.name.strip()}"


def device_options(device: cl.Device) -> tuple:
    """Options that follow from the device, not the scene: CLS_BUILTINS on PoCL, whose
    OpenCL builtins are calls that cost 10-40x their arithmetic (see cl/lanes.h and
    cl/lanes_math.h)."""
    return ("-DCLS_BUILTINS=1",) if is_pocl(device) else ()


def is_pocl(device: cl.Device) -> bool:
    name = device.platform.name.lower()
    return "portable computing language" in name or "pocl" in name


def verbose() -> bool:
    """CLSHADE_VERBOSE=1 (or --verbose): show the compiler's warnings and build logs."""
    return os.environ.get("CLSHADE_VERBOSE", "") not in ("", "0")


class Kernels:
    """Built programs for one context, cached on (stage, kernel digest, options, device).

    A build is checked by creating its kernels at once: PoCL can report a build as done whose
    kernels cannot be created (a compiler that broke on the target, or a bad entry left in its
    disk cache by a crashed build). Such a program is built once more with both caches
    bypassed (pyopencl's off, and a define that changes PoCL's cache key); a failure that
    survives that is a DeviceError naming the device and the stage. Only programs whose
    kernels exist are kept.
    """

    _programs: dict = {}  # shared by every instance: key -> cl.Program

    def __init__(self, context: cl.Context, device: cl.Device):
        self.context, self.device = context, device
        self.compile_s = 0.0
        self.rebuilds = 0
        self._kernels: dict = {}

    def program(self, stage: str, options: tuple) -> cl.Program:
        text, digest = source(stage)
        options = tuple(options) + device_options(self.device)
        key = (stage, digest, options, self.device.int_ptr, self.context.int_ptr)
        prog = Kernels._programs.get(key)
        if prog is None:
            t0 = time.perf_counter()
            try:
                prog = self._build(text, options)
            except cl.Error as first:
                self.rebuilds += 1
                try:
                    prog = self._build(text, options + (f"-DCLS_REBUILD={time.time_ns()}",), cache=False)
                except cl.Error as second:
                    if verbose():
                        print(str(second), file=sys.stderr)         # the whole build log
                    raise DeviceError(
                        f"{device_label(self.device)} cannot run the "
                        f"'{stage}' stage ({_first_line(second) or _first_line(first)}); try another --device "
                        "(see 'clshade devices'), CLSHADE_VECTOR_WIDTH=4, or CLSHADE_VERBOSE=1 for the "
                        "compiler's output") from None
            finally:
                self.compile_s += time.perf_counter() - t0
            Kernels._programs[key] = prog
        return prog

    def _build(self, text: str, options: tuple, cache: bool = True) -> cl.Program:
        """Build and create every kernel (raises cl.Error if either fails)."""
        opts = list(options) + ([] if verbose() else ["-w"])
        with warnings.catch_warnings():
            if not verbose():
                warnings.simplefilter("ignore", cl.CompilerWarning)
            prog = cl.Program(self.context, text).build(options=opts, devices=[self.device],
                                                         cache_dir=None if cache else False)
        for name in prog.kernel_names.split(";"):    # each kernel the program lists must exist
            if name:
                cl.Kernel(prog, name)
        return prog

    def kernel(self, stage: str, name: str, options: tuple) -> cl.Kernel:
        """A cl.Kernel object, reused between frames (its arguments are set anew each call); keyed
        on the sources' digest too, as the programs are, so a changed kernel tree is never served
        an old tree's kernel."""
        key = (stage, name, options, source(stage)[1])
        k = self._kernels.get(key)
        if k is None:
            prog = self.program(stage, options)
            try:
                k = cl.Kernel(prog, name)
            except cl.Error as e:
                raise DeviceError(f"{device_label(self.device)}: kernel "
                                  f"'{name}' of the '{stage}' stage cannot be created ({_first_line(e)})") from None
            self._kernels[key] = k
        return k


def _first_line(e: Exception) -> str:
    text = str(e).strip()
    return text.splitlines()[0][:200] if text else type(e).__name__
