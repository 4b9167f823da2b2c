"""Frames on a Dask cluster (the ``dask`` extra): ``clshade render --frames 1:240 --scheduler
local|tcp://HOST:8786`` and ``clshade.render_frames(scene, frames, output, client=None)``.

The work is a plain function, ``render_chunk(spec) -> timing records``: it renders a chunk of
frames with the process's one Renderer (built once, its programs kept) and writes each image
whole into the shared output folder; another engine (Ray, ``concurrent.futures``) runs it as
it is. On Dask a worker plugin builds that Renderer when the worker starts, chunks go out as
tasks, the bar counts the chunks done, and a chunk whose worker dies runs again elsewhere (its
frames are written whole, so a rerun only rewrites them).

With ``local``, clshade starts a LocalCluster of W worker processes of C PoCL threads each
(``POCL_MAX_PTHREAD_COUNT``), W x C = the cores: one worker per core, the split
bench_frames.py measured fastest on 2 cores (2 x 1 against 1 x 2); LOCAL_SPLIT overrides it.
"""

from __future__ import annotations

import dataclasses
import os
import sys

from ..errors import SceneError
from ..output import remove_orphans
from .animate import Job, check_outputs, frame_list

LOCAL_SPLIT = None          # (workers, threads) or None: one worker per core, one thread each
CHUNK_FRAMES = 4
_RENDERER = None            # this process's Renderer (render_chunk's)


def local_split(cores: int | None = None) -> tuple:
    cores = cores or os.cpu_count() or 1
    return LOCAL_SPLIT or (cores, 1)


def spec_of(job: Job, frames: list) -> dict:
    """A chunk's work as plain data (picklable)."""
    if job.transform is not None:
        raise SceneError(job.scene, "", "", "--colorCorrectionMode openColorIO does not run on Dask (yet)")
    fields = {f.name: getattr(job, f.name) for f in dataclasses.fields(job) if f.name not in ("transform", "timings")}
    return {"job": {**fields, "quiet": True}, "frames": [(t, out) for t, out in frames]}


def render_chunk(spec: dict) -> list:
    """Render a chunk's frames in this process (the engine-neutral work); their timing records."""
    global _RENDERER
    from .animate import Loop
    job = Job(**spec["job"])
    loop = Loop(job, 0)
    loop.renderer = _RENDERER                   # built by the worker plugin, or the first chunk
    try:
        loop.run([tuple(f) for f in spec["frames"]])
        _RENDERER = _RENDERER or loop.renderer
        return loop.timings.records
    finally:
        loop.close()


try:
    from distributed import WorkerPlugin as _WorkerPlugin
except ImportError:                 # the dask extra is not installed: render_chunk still runs
    _WorkerPlugin = object


class RendererPlugin(_WorkerPlugin):
    """Builds the worker's Renderer once, when the worker starts (a Dask worker plugin)."""
    name = "clshade-renderer"

    def __init__(self, device: str | None = None):
        self.device = device

    def setup(self, worker=None):
        global _RENDERER
        if _RENDERER is None:
            from ..opencl.renderer import Renderer
            _RENDERER = Renderer(self.device)


CONNECT_S = 20               # seconds to reach a scheduler before the address is refused


def client_for(scheduler: str, split: tuple | None = None):
    """(a Client, the cluster this started or None): ``local`` (W x C = ``split``, else
    local_split()) or a scheduler's address."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise RuntimeError("frames on Dask need dask.distributed: pip install 'clshade[dask]'") from None
    if scheduler != "local":
        try:
            return Client(scheduler, timeout=CONNECT_S), None
        except (ValueError, OSError, TimeoutError) as e:        # a malformed address, or no scheduler there
            raise SceneError("--scheduler", "", "", f"no Dask scheduler at {scheduler!r} ({str(e).splitlines()[0][:120]}); "
                             "give 'local' or an address such as tcp://HOST:8786") from None
    workers, threads = split or local_split()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           env={"POCL_MAX_PTHREAD_COUNT": str(threads), "CLSHADE_PNG_THREADS": str(threads),
                                "OMP_NUM_THREADS": "1"})
    return Client(cluster), cluster


def render_frames(scene, frames, output, client=None, **options) -> list:
    """Render ``frames`` (a FrameSpec, e.g. "1:48") of the USD file ``scene`` to ``output``
    (a name with a frame placeholder) on ``client`` (a dask.distributed Client; None: a local
    cluster sized to the cores); returns the frames' timing records. ``options``: those of
    clshade.render."""
    from .options import Options
    job = Job(scene=str(scene), options=Options.from_kwargs(**options), output=str(output), frames=str(frames),
              quiet=True)
    return dask_records(job, client)


def run_on_dask(job: Job, scheduler: str) -> int:
    from .animate import Timings
    records = dask_records(job, None, scheduler, bar=not job.quiet and sys.stderr.isatty())
    timings = Timings(job.timings, single=False)
    for r in sorted(records, key=lambda r: r["time"]):
        timings.add(r)
    timings.close()
    if not job.quiet:
        print(f"clshade: {len(records)} frames on Dask", file=sys.stderr)
    return 0


def dask_records(job: Job, client=None, scheduler: str = "local", bar: bool = False) -> list:
    frames = frame_list(job)
    check_outputs(job, frames)
    own = client is None
    cluster = None
    if own:
        client, cluster = client_for(scheduler)
    try:
        client.register_plugin(RendererPlugin(job.device))
        chunks = [frames[i:i + CHUNK_FRAMES] for i in range(0, len(frames), CHUNK_FRAMES)]
        futures = [client.submit(render_chunk, spec_of(job, c), pure=False, retries=2) for c in chunks]
        records = _gather(futures, bar)
        for _, out in frames:             # a worker killed while writing leaves its temporary file
            remove_orphans(out)
        return records
    finally:
        if own:
            client.close()
            if cluster is not None:
                cluster.close()


def _gather(futures, bar: bool) -> list:
    from distributed import as_completed
    progress = None
    if bar:
        from tqdm import tqdm
        progress = tqdm(total=len(futures), desc="clshade (Dask)", unit="chunk", file=sys.stderr)
    records = []
    try:
        for future in as_completed(futures):
            records += future.result()
            if progress is not None:
                progress.update(1)
    finally:
        if progress is not None:
            progress.close()
    return records
