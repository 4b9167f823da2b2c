"""Reading cl/*.cl, building programs, caching them, and binding kernels' arguments by name.

Builds are quiet: the compiler's warnings (``-w``) and pyopencl's CompilerWarning are shown
only with CLSHADE_VERBOSE=1 (``clshade --verbose``).

Programs are cached in memory on an explicit key (stage source and header text, options,
device), so a second frame or render in the same process compiles nothing; PoCL keeps its
builds on disk (POCL_CACHE_DIR: each program's bitcode and work-group functions), so a new
process pays only a reload. pyopencl keeps no binaries for PoCL (it leaves caching to drivers
that cache), and clshade keeps none either: asking PoCL for a program's binary
(clGetProgramInfo) compiles every kernel's generic work-group function into it, 4 s more for
the fog demo's first build (2.3 s from source, 6.2 s with the binaries kept), to save what
PoCL's own cache already saves. ``Kernels.compile_s`` adds up the time spent building. A stage
is one program, but for the lighting and the shading, which are one (``PROGRAMS``). A program
goes to the compiler with its headers inlined (``#line`` keeps the messages' files and lines), so no
build option names where cl/ sits: a checkout or install elsewhere reuses those caches.

Every program is built with ``-cl-kernel-arg-info``, so a ``Kernel`` knows its arguments' names
and a stage binds them by name (``Kernel.__call__``): a kernel argument that nothing binds, or a
name the kernel does not take, is a ``KernelArgumentError`` naming the kernel and the argument.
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

import numpy as np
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


# Stages built as one program, each still its own .cl file: every build on PoCL costs about
# 0.2 s whatever it holds (a one-line kernel takes 0.19 s), and the vertex and face lighting
# are built exactly when the shading stage is (their options are the same: features.py
# FRAME_DEFINES). Measured on the fog corridor's Gouraud build: light 0.53 s and shade 0.45 s
# apart, 0.66 s together. light.cl's kernels are built only for the modes present, so a Phong
# scene's program has the shading stage's kernels alone.
LIGHT_AND_SHADE = ("light", "shade")
PROGRAMS = dict.fromkeys(LIGHT_AND_SHADE, LIGHT_AND_SHADE)     # stage -> its program's files


def program_files(stage: str) -> tuple:
    """The stages whose .cl files make up ``stage``'s program."""
    return PROGRAMS.get(stage, (stage,))


def source(stage: str) -> tuple[str, str]:
    """(source text of ``stage``'s program with its headers, digest of the kernel sources), the
    program cache's key."""
    files = program_files(stage)
    if files not in _SOURCES:
        seen: set = set()                          # a header shared by the files goes in once
        text = "\n".join(f'#line 1 "{f}.cl"\n' + _with_headers(f"{f}.cl", seen) for f in files)
        _SOURCES[files] = (text + "\n", kernel_digest())
    return _SOURCES[files]


def device_label(device: cl.Device) -> str:
    """"platform / device", as messages name a device."""
    return f"{device.platform.name.strip()} / {device.name.strip()}"


PREFETCH_WORK_ITEMS = 4      # how far ahead the shading stage prefetches on a CPU (cl/surface.h)


def device_options(device: cl.Device) -> tuple:
    """Options that follow from the device, not the scene: CLS_BUILTINS on PoCL, whose
    OpenCL builtins are calls that cost 10-40x their arithmetic (see cl/lanes.h and
    cl/lanes_math.h); CLS_PREFETCH on a CPU, whose work-items stall on each cache miss of the
    shading's dependent loads (cl/surface.h prefetch_surfaces)."""
    options = ("-DCLS_BUILTINS=1",) if is_pocl(device) else ()
    if device.type & cl.device_type.CPU:
        options += (f"-DCLS_PREFETCH={PREFETCH_WORK_ITEMS}",)
    return options


def is_pocl(device: cl.Device) -> bool:
    name = device.platform.name.lower()
    return "portable computing language" in name or "pocl" in name


def verbose() -> bool:
    """CLSHADE_VERBOSE=1 (or --verbose): show the compiler's warnings and build logs."""
    return os.environ.get("CLSHADE_VERBOSE", "") not in ("", "0")


class Programs:
    """Built programs for one context, cached on (stage, kernel digest, options, device).

    A build is checked by creating its kernels at once: PoCL can report a build as done whose
    kernels cannot be created (a compiler that broke on the target, or a bad entry left in its
    disk cache by a crashed build). Such a program is built once more with both caches
    bypassed (pyopencl's off, and a define that changes PoCL's cache key); a failure that
    survives that is a DeviceError naming the device and the stage. Only programs whose
    kernels exist are kept.
    """

    _built: dict = {}  # shared by every instance: key -> cl.Program

    def __init__(self, context: cl.Context, device: cl.Device):
        self.context, self.device = context, device
        self.compile_s = 0.0
        self.rebuilds = 0
        self._kernels: dict = {}

    @property
    def kernels_made(self) -> int:
        """How many kernels this context has made: each one's first launch compiles its code."""
        return len(self._kernels)

    def program(self, stage: str, options: tuple) -> cl.Program:
        text, digest = source(stage)
        options = tuple(options) + device_options(self.device)
        key = (program_files(stage), digest, options, self.device.int_ptr, self.context.int_ptr)
        prog = Programs._built.get(key)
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
            Programs._built[key] = prog
        return prog

    def _build(self, text: str, options: tuple, cache: bool = True) -> cl.Program:
        """Build and create every kernel (raises cl.Error if either fails)."""
        opts = list(options) + ["-cl-kernel-arg-info"] + ([] if verbose() else ["-w"])
        with warnings.catch_warnings():
            if not verbose():
                warnings.simplefilter("ignore", cl.CompilerWarning)
            prog = cl.Program(self.context, text).build(options=opts, devices=[self.device],
                                                         cache_dir=None if cache else False)
        for name in prog.kernel_names.split(";"):    # each kernel the program lists must exist
            if name:
                cl.Kernel(prog, name)
        return prog

    def kernel(self, stage: str, name: str, options: tuple) -> "Kernel":
        """A kernel, reused between frames (its arguments are set anew each call); keyed on the
        sources' digest too, as the programs are, so a changed kernel tree is never served an old
        tree's kernel."""
        key = (stage, name, options, source(stage)[1])
        k = self._kernels.get(key)
        if k is None:
            prog = self.program(stage, options)
            try:
                k = Kernel(cl.Kernel(prog, name), stage, min_grid(self.device))
            except cl.Error as e:
                raise DeviceError(f"{device_label(self.device)}: kernel "
                                  f"'{name}' of the '{stage}' stage cannot be created ({_first_line(e)})") from None
            self._kernels[key] = k
        return k


class KernelArgumentError(TypeError):
    """A kernel argument that nothing binds, or a bound name that the kernel does not take."""


POCL_SMALL_GRID = 65535     # PoCL compiles a kernel's work-group function apart for grids
                            # narrower than this (its "smallgrid" specialisation)


def min_grid(device: cl.Device) -> int:
    """The fewest work-items a launch over a grid takes on ``device`` (0: any number).
    PoCL compiles each kernel's work-group function at its first launch, and again for the first
    launch on the other side of POCL_SMALL_GRID: a large mesh or image after a small one
    compiled every kernel again (0.1-1.4 s each). Every grid is therefore at least that wide on
    PoCL, and one build serves every size."""
    return POCL_SMALL_GRID if is_pocl(device) else 0


class Kernel:
    """A cl.Kernel whose arguments are bound by name: ``k(queue, global_size, local_size,
    scene_args, **args)`` takes each of the kernel's arguments from ``args``, else from
    ``scene_args`` (the uploaded scene's buffers and values, upload.py).

    A kernel over a grid takes ``grid_stride``, which this class binds (cl/common.h
    GLOBAL_ID): a grid narrower than ``min_grid`` work-items is widened to it, its work-groups
    every grid_stride-th one of the wider grid and the rest returning at once. Spread so, each
    of PoCL's threads still gets its share of the real work (the runs of work-groups it deals
    out would otherwise give one thread all of a small grid); unless the call says
    ``widen=False``."""

    def __init__(self, kernel: cl.Kernel, stage: str, min_grid: int = 0):
        self.kernel, self.stage = kernel, stage
        self.name = kernel.function_name
        self.arg_names = tuple(kernel.get_arg_info(i, cl.kernel_arg_info.NAME) for i in range(kernel.num_args))
        self.over_grid = "grid_stride" in self.arg_names      # else a task, launched as asked
        self.min_grid = min_grid if self.over_grid else 0

    def values(self, scene_args: dict, args: dict) -> list:
        """The kernel's arguments in its order, by name."""
        unknown = set(args) - set(self.arg_names)
        if unknown:
            raise KernelArgumentError(f"kernel '{self.name}' ({self.stage}.cl) takes no argument "
                                      f"'{sorted(unknown)[0]}'; it takes {', '.join(self.arg_names)}")
        out = []
        for n in self.arg_names:
            if n in args:
                out.append(args[n])
            elif n in scene_args:
                out.append(scene_args[n])
            else:
                raise KernelArgumentError(f"kernel '{self.name}' ({self.stage}.cl): nothing binds its argument '{n}'")
        return out

    def __call__(self, queue, global_size, local_size, scene_args: dict, *, widen: bool = True, **args):
        (n,), (local,) = global_size, local_size
        groups, stride = -(-n // local), 1
        if widen and n < self.min_grid:
            stride = -(-(-(-self.min_grid // local)) // groups)    # ceil(ceil(min_grid / local) / groups)
        if self.over_grid:
            args = {**args, "grid_stride": np.int32(stride)}
        self.kernel(queue, (groups * stride * local,), local_size, *self.values(scene_args, args))


def _first_line(e: Exception) -> str:
    text = str(e).strip()
    return text.splitlines()[0][:200] if text else type(e).__name__
