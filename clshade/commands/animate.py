"""Frames: one image or a range, in one process at the speed of its slowest part, as shards
of a farm, or on a Dask cluster (dask_frames.py).

In one process the three parts of a frame overlap: the main thread renders frame N (the
programs built for the first frame serve the rest, no warm-up frame after it) while a writer
thread writes frame N-1 (ISA-L, zlib and Pillow release the GIL); frame N+1 is read (the stage
opened once per range, what does not vary read once: usd/cache.py) in a loader thread while
frame N renders where reading takes more CPU time than rendering (the first frame's render,
which builds the programs, always), else on the main thread after the render, while the writer
writes: a reader beside the kernels holds the GIL and the cores that the render needs, and on 2
cores cost the render more than it hid (benchmarks/bench_frames.py). A range's stage without a
camera is framed at its first frame and the camera kept still.

For a farm: ``--shard I/N`` renders frames I, I + N, I + 2N, ... (``SLURM_ARRAY_TASK_ID`` and
``SLURM_ARRAY_TASK_COUNT`` where set), ``--no-overwrite`` skips a frame whose file exists and
claims the others with an empty placeholder (any number of machines on one shared folder, no
coordinator, as Blender's placeholders), ``--timings frames.jsonl`` streams one record a
frame, ``--continue-on-error`` renders what it can and ends with a summary and status 1.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from ..errors import SceneError
from ..output import PNG_COMPRESSION, check_output, write_atomic
from . import frames as names
from .options import Options, apply_overrides
from .signals import raise_again
from .threads import Background, done_now
from .outputs import aov_paths, check_bits, needs_float, write_frame


@dataclass
class Job:
    """What a render or record command asks for."""
    scene: str
    options: Options
    output: str                       # a name, or a pattern with a frame placeholder
    frames: str | None = None         # a FrameSpec, or None: one image at options.time
    bits: int | None = None
    aovs: tuple = ()
    transform: object = None          # linear RGB -> display RGB (OpenColorIO), else the scene's
    precision: str = "single"
    specialize: bool = True
    repeat: int = 1
    device: str | None = None
    timings: str | None = None        # .json: one document at the end; .jsonl: a line a frame
    quiet: bool = False
    shard: tuple = (0, 1)             # (I, N): frames I, I + N, ...
    no_overwrite: bool = False
    continue_on_error: bool = False
    png_compression: int = PNG_COMPRESSION


def frame_list(job: Job) -> list:
    """[(time, output name)] of every frame of the job's shard, checked before anything renders."""
    if job.frames is None:
        if names.has_pattern(job.output):
            raise SceneError(job.output, "", "", "has a frame placeholder (#) but no --frames range was given")
        return [(job.options.time, job.output)]
    from ..usd.frames import frame_spec
    try:
        times, precision = frame_spec(job.frames)
        listed = list(zip(times, names.check_names(job.output, times, precision)))
    except ValueError as e:
        raise SceneError(job.output if "output name" in str(e) or "placeholder" in str(e) else job.scene,
                         "", "", f"--frames {job.frames}: {e}") from None
    i, n = job.shard
    return listed[i::n]


def shard_of(text: str | None, environ=os.environ) -> tuple:
    """--shard I/N (0 <= I < N), else Slurm's array task (its id less its first id, of its count),
    else (0, 1)."""
    if text is None and environ.get("SLURM_ARRAY_TASK_ID") and environ.get("SLURM_ARRAY_TASK_COUNT"):
        first = environ.get("SLURM_ARRAY_TASK_MIN", "0")
        text = f"{int(environ['SLURM_ARRAY_TASK_ID']) - int(first)}/{environ['SLURM_ARRAY_TASK_COUNT']}"
    if text is None:
        return 0, 1
    try:
        i, n = (int(x) for x in text.split("/"))
    except ValueError:
        raise ValueError(f"expected I/N, e.g. 0/4, got {text!r}") from None
    if not 0 <= i < n:
        raise ValueError(f"needs 0 <= I < N, got {text!r}")
    return i, n


def check_outputs(job: Job, frames: list) -> None:
    """Every output can be written, and none names another output or the scene's own files."""
    check_bits(job.output, job.bits)
    for _, name in frames[:1]:
        check_output(name)
        for extra in aov_paths(name, job.aovs):
            check_output(extra, image=extra.endswith(".exr"))
    if job.timings:
        check_output(job.timings, image=False)
    inputs = [os.path.realpath(f) for f in (job.scene, job.options.session_layer) if f]
    written: set = set()
    for _, name in frames:
        for out in [name, *aov_paths(name, job.aovs)]:
            if os.path.realpath(out) in written:
                raise SceneError(out, "", "", "is named by two outputs of this command (a frame or an AOV)")
            written.add(os.path.realpath(out))
            refuse_inputs(out, inputs, "the scene")
    if job.timings:
        if os.path.realpath(job.timings) in written:
            raise SceneError(job.timings, "", "", "is named by --timings and by an image of this command")
        refuse_inputs(job.timings, inputs, "the scene")


def frame_outputs(job: Job, name: str) -> list:
    """The files one frame makes: its image, its AOVs' files and (per frame) the timings."""
    return [name, *aov_paths(name, job.aovs), *([job.timings] if job.timings else [])]


def distinct(*outputs) -> None:
    """Refused: two outputs of one command on one file (the second would replace the first)."""
    seen = set()
    for out in outputs:
        if out and os.path.realpath(out) in seen:
            raise SceneError(out, "", "", "is named by two outputs of this command")
        seen.add(os.path.realpath(out) if out else None)


def refuse_inputs(out: str, inputs, what: str) -> None:
    """Refused before anything is written: an output that would overwrite a file the scene reads."""
    if os.path.realpath(out) in inputs:
        raise SceneError(out, "", "", f"is a file {what} reads (a layer or a texture); writing it would destroy it")


def claim(path: str) -> bool:
    """Create ``path`` empty where it does not exist (the placeholder other machines skip);
    False where it exists already, or another machine created it first."""
    try:
        os.close(os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
        return True
    except FileExistsError:
        return False


class Timings:
    """--timings: a JSON document at the end (.json), or a line a frame as it ends (.jsonl)."""

    def __init__(self, path: str | None, single: bool):
        self.path, self.single, self.records = path, single, []
        self.stream = open(path, "a") if path and path.endswith(".jsonl") else None

    def add(self, record: dict) -> None:
        self.records.append(record)
        if self.stream is not None:
            self.stream.write(json.dumps(record) + "\n")
            self.stream.flush()

    def close(self) -> None:
        if self.stream is not None:
            self.stream.close()
        elif self.path and self.records:
            doc = self.records[0] if self.single else self.records
            write_atomic(self.path, lambda tmp: Path(tmp).write_text(json.dumps(doc, indent=2)))


def run(job: Job) -> int:
    """Render every frame of the job; returns the exit status."""
    frames = frame_list(job)
    check_outputs(job, frames)
    if job.no_overwrite:
        frames = [(t, out) for t, out in frames if not os.path.exists(out)]
    loop = Loop(job, len(frames))
    try:
        return loop.run(frames)
    finally:
        loop.close()


class Loop:
    """The pipelined frame loop (see the module's docstring)."""

    def __init__(self, job: Job, n: int):
        from ..usd.cache import RangeCache
        self.job, self.cache, self.framed = job, RangeCache(meshes=job.frames is not None), None
        self.renderer, self.said, self.failed = None, set(), []
        self.claims: set = set()                    # placeholders this run made and has not filled yet
        self.timings = Timings(job.timings, single=job.frames is None)
        self.loader, self.writer = Background(), ThreadPoolExecutor(1)
        self.bar = _progress(n, job.quiet)

    def run(self, frames: list) -> int:
        self.started = time.perf_counter()          # the timing records' elapsed_s count from here
        # the first frame loads here, on the main thread: the stage is opened there, where a
        # signal can end a long call into USD (usd/reader.py signals_end_the_process)
        pending_load = done_now(self.load, *frames[0]) if frames else None
        pending_write, ahead = None, True
        for k, (t, out) in enumerate(frames):
            raise_again()                        # a signal whose exception something dropped
            try:
                scene, load_s, load_cpu_s, claimed = pending_load.result()
            except (SceneError, OSError) as e:
                scene, claimed, load_cpu_s = self.fail(t, out, e), False, 0.0
            following = frames[k + 1] if k + 1 < len(frames) else None
            if following and ahead:              # frame N + 1 loads while frame N renders
                pending_load = self.loader.submit(self.load, *following)
            if scene is None:
                if following and not ahead:
                    pending_load = done_now(self.load, *following)
                continue
            for name in frame_outputs(self.job, out):
                refuse_inputs(name, scene.inputs, f"{self.job.scene}")
            try:
                t0 = time.perf_counter()
                frame = self.render(scene)
                render_s = time.perf_counter() - t0
            except (SceneError, OSError) as e:
                self.fail(t, out, e, claimed)
                continue
            pending_write = self.settle(pending_write)
            pending_write = self.writer.submit(self.write, t, out, scene, frame, (load_s, render_s), claimed)
            if following and not ahead:          # frame N + 1 loads here while frame N is written
                pending_load = done_now(self.load, *following)
            ahead = load_cpu_s > render_s
        self.settle(pending_write)
        return self.summary(len(frames))

    def load(self, t, out):
        """(scene, load seconds, its CPU seconds, whether this run claimed the output) of one
        frame; the CPU seconds are the load's own (its wall time grows beside a render)."""
        job = self.job
        claimed = job.no_overwrite and claim(out)
        if job.no_overwrite and not claimed:
            return None, 0.0, 0.0, False            # another machine has it
        if claimed:
            self.claims.add(out)
        t0, cpu0 = time.perf_counter(), time.thread_time()
        options = dataclasses.replace(job.options, time=t) if job.frames is not None else job.options
        from .. import usd
        try:
            scene = apply_overrides(usd.load(job.scene, **options.load_kwargs(), framed=self.framed, cache=self.cache),
                                    options)
        except BaseException:
            if claimed:
                _unclaim(out)
            raise
        if job.frames is not None and self.framed is None and scene.camera.path.startswith("<"):
            self.framed = scene.camera              # framed once, at the range's first frame
        return scene, time.perf_counter() - t0, time.thread_time() - cpu0, claimed

    def render(self, scene):
        for w in scene.warnings:
            if w not in self.said:                  # once per kind, over all the frames
                self.said.add(w)
                _say(self.bar, f"clshade: warning: {w}")
        if self.renderer is None:
            from ..opencl.renderer import Renderer
            self.renderer = Renderer(self.job.device)
        job = self.job
        wants_float = needs_float(job.output, job.bits, job.aovs) or job.transform is not None
        return self.renderer.render(scene, precision=job.precision, specialize=job.specialize, repeat=job.repeat,
                                    read_back=wants_float, aovs=bool(job.aovs))

    def write(self, t, out, scene, frame, seconds, claimed):
        job, (load_s, render_s), t0 = self.job, seconds, time.perf_counter()
        try:
            write_frame(out, frame, scene, bits=job.bits, aovs=job.aovs, transform=job.transform,
                        png_compression=job.png_compression)
        except BaseException:
            if claimed:
                _unclaim(out)
            raise
        self.claims.discard(out)
        from .outputs import timings_dict
        record = {**timings_dict(scene, frame, self.renderer, load_s), "output": out, "time": t,
                  "render_s": render_s, "write_s": time.perf_counter() - t0,
                  "elapsed_s": time.perf_counter() - self.started}     # since the range began, at this frame's end
        self.timings.add(record)
        if self.bar is not None:
            self.bar.update(1)
        elif not job.quiet:
            _say(None, _summary(out, scene, frame, self.renderer, load_s))

    def settle(self, pending):
        """Wait for a write; its failure ends the run, or with --continue-on-error is counted."""
        if pending is not None:
            try:
                pending.result()
            except (SceneError, OSError) as e:
                if not self.job.continue_on_error:
                    raise
                self.failed.append(str(e))
        return None

    def fail(self, t, out, error, claimed=False):
        if claimed:
            _unclaim(out)
        if not self.job.continue_on_error:
            raise error
        self.failed.append(f"frame {t:g}: {error}" if isinstance(t, float) else str(error))
        _say(self.bar, f"clshade: frame {t}: {error}")
        return None

    def summary(self, n: int) -> int:
        if self.failed:
            _say(self.bar, f"clshade: {len(self.failed)} of {n} frames failed; the first: {self.failed[0]}")
            return 1
        return 0

    def close(self):
        self.loader.shutdown()                      # a load still running only reads: not waited for
        self.writer.shutdown(wait=True)             # a frame being written is finished whole
        self.cache.clear()
        for out in list(self.claims):               # interrupted: nothing half-claimed stays
            _unclaim(out)
        if self.bar is not None:
            self.bar.close()
        self.timings.close()


def _unclaim(out: str) -> None:
    """Remove this run's placeholder (an empty file), so that another run may render the frame."""
    try:
        if os.path.getsize(out) == 0:
            os.unlink(out)
    except OSError:
        pass


def _summary(out, scene, frame, renderer, load_s) -> str:
    return (f"{out}: {scene.settings.width}x{scene.settings.height}, {scene.num_triangles} triangles, "
            f"{scene.num_lights} lights; frame {frame.frame_s * 1e3:.1f} ms (median {frame.frame_median_s * 1e3:.1f}), "
            f"compile {frame.compile_s:.2f} s, load {load_s:.2f} s on {renderer.device_info.platform} / "
            f"{renderer.device_info.name}, vector width {frame.stats['vector_width']}")


def _progress(n: int, quiet: bool):
    """A bar over a range's frames (done/total, ETA) where standard error is a terminal."""
    if quiet or n < 2 or not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    return tqdm(total=n, desc="clshade", unit="frame", file=sys.stderr)


def _say(bar, text: str) -> None:
    if bar is not None:
        bar.write(text, file=sys.stderr)
    else:
        print(text, file=sys.stderr if text.startswith("clshade:") else sys.stdout)
