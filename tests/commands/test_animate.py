"""Animations (clshade/commands/animate.py, dask_frames.py): a range in one process gives the
images frame-by-frame renders give; shards and placeholders share a folder between processes;
a Dask cluster gives the same files, also when a worker dies mid-range."""
import json
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from clshade.commands.animate import shard_of
from clshade.commands.cli import main

ROOT = Path(__file__).resolve().parents[2]
CAROUSEL = str(ROOT / "scenes_usd" / "carousel.usda")


def cli(*argv, cwd=None, wait=True):
    cmd = [sys.executable, "-m", "clshade", *map(str, argv)]
    if not wait:
        return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd)
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, timeout=300)


def test_a_pipelined_range_equals_frame_by_frame_renders(tmp_path):
    timings = tmp_path / "t.jsonl"
    assert main(["render", CAROUSEL, str(tmp_path / "r.##.png"), "--frames", "1:12x3", "--resolution", "160x90",
                 "-q", "--timings", str(timings)]) == 0
    records = [json.loads(line) for line in timings.read_text().splitlines()]
    assert [r["time"] for r in records] == [1, 4, 7, 10] and all("write_s" in r for r in records)
    assert all(r["compile_s"] == 0 for r in records[1:])               # built once, no warm-up after
    for t in (1, 4, 7, 10):
        assert main(["render", CAROUSEL, str(tmp_path / f"one{t}.png"), "--time", str(t), "--resolution", "160x90",
                     "-q"]) == 0
        assert (tmp_path / f"r.{t:02d}.png").read_bytes() == (tmp_path / f"one{t}.png").read_bytes(), t
    frames = [np.asarray(Image.open(tmp_path / f"r.{t:02d}.png")) for t in (1, 4)]
    assert not np.array_equal(frames[0], frames[1])                        # the camera moved


def test_shards(monkeypatch):
    assert shard_of("1/4") == (1, 4) and shard_of(None, {}) == (0, 1)
    assert shard_of(None, {"SLURM_ARRAY_TASK_ID": "7", "SLURM_ARRAY_TASK_COUNT": "4", "SLURM_ARRAY_TASK_MIN": "5"}) == (2, 4)
    for bad in ("4/4", "x", "-1/2", "1/0"):
        with pytest.raises(ValueError):
            shard_of(bad)


def test_two_processes_share_a_folder(tmp_path):
    """--shard 0/2 and 1/2 render every frame once between them; two --no-overwrite runs of the
    whole range at once render every frame once, each claimed by a placeholder."""
    procs = [cli("render", CAROUSEL, tmp_path / "s.###.png", "--frames", "1:8", "--resolution", "96x54", "-q",
                 "--shard", f"{k}/2", "--timings", tmp_path / f"s{k}.jsonl", wait=False) for k in (0, 1)]
    assert [p.wait(timeout=300) for p in procs] == [0, 0], [p.stderr.read() for p in procs]
    done = [[json.loads(x)["time"] for x in (tmp_path / f"s{k}.jsonl").read_text().splitlines()] for k in (0, 1)]
    assert done == [[1, 3, 5, 7], [2, 4, 6, 8]]
    procs = [cli("render", CAROUSEL, tmp_path / "n.###.png", "--frames", "1:16", "--resolution", "96x54", "-q",
                 "--no-overwrite", "--timings", tmp_path / f"n{k}.jsonl", wait=False) for k in (0, 1)]
    assert [p.wait(timeout=300) for p in procs] == [0, 0]
    done = [json.loads(x)["time"] for k in (0, 1) for x in (tmp_path / f"n{k}.jsonl").read_text().splitlines()]
    assert sorted(done) == list(range(1, 17))                              # each frame once, between the two
    assert all((tmp_path / f"n.{t:03d}.png").stat().st_size > 0 for t in range(1, 17))
    assert cli("render", CAROUSEL, tmp_path / "n.###.png", "--frames", "1:16", "-q", "--no-overwrite",
               "--timings", tmp_path / "n2.jsonl").returncode == 0
    assert not (tmp_path / "n2.jsonl").exists() or (tmp_path / "n2.jsonl").read_text() == ""   # nothing left


def test_continue_on_error_renders_what_it_can(tmp_path):
    scene = tmp_path / "s.usda"
    scene.write_text('#usda 1.0\n(\n startTimeCode = 1\n endTimeCode = 3\n)\n'
                     'def Sphere "S" {\n double radius.timeSamples = { 1: 0.5, 2: nan, 3: 1.5 }\n}\n')
    out = tmp_path / "f.#.png"
    done = cli("render", scene, out, "--frames", "1:3", "--resolution", "32x24", "-q", "--continue-on-error")
    assert done.returncode == 1 and "1 of 3 frames failed" in done.stderr and "Traceback" not in done.stderr
    assert sorted(p.name for p in tmp_path.glob("f.*.png")) == ["f.1.png", "f.3.png"]
    done = cli("render", scene, tmp_path / "g.#.png", "--frames", "1:3", "--resolution", "32x24", "-q")
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def cluster():
    distributed = pytest.importorskip("distributed")
    c = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                 env={"POCL_MAX_PTHREAD_COUNT": "1"})
    client = distributed.Client(c)
    yield client
    client.close()
    c.close()


def test_frames_on_a_local_dask_cluster_equal_the_serial_ones(tmp_path, cluster):
    import clshade
    records = clshade.render_frames(CAROUSEL, "1:8", tmp_path / "d.###.png", client=cluster, resolution=(160, 90))
    assert sorted(r["time"] for r in records) == list(range(1, 9))
    assert main(["render", CAROUSEL, str(tmp_path / "s.###.png"), "--frames", "1:8", "--resolution", "160x90",
                 "-q"]) == 0
    for t in range(1, 9):
        assert (tmp_path / f"d.{t:03d}.png").read_bytes() == (tmp_path / f"s.{t:03d}.png").read_bytes(), t


def test_a_worker_that_dies_mid_range_leaves_every_frame_whole(tmp_path, cluster):
    from clshade.commands import dask_frames
    from clshade.commands.animate import Job
    from clshade.commands.options import Options
    job = Job(scene=CAROUSEL, options=Options(resolution=(1280, 720)), output=str(tmp_path / "k.###.png"),
              frames="1:16", quiet=True)
    pids = list(cluster.run(os.getpid).values())
    with ThreadPoolExecutor(1) as pool:
        pending = pool.submit(dask_frames.dask_records, job, cluster)
        time.sleep(1.5)
        os.kill(pids[0], signal.SIGKILL)                                   # mid-range
        records = pending.result(timeout=240)
    assert sorted(r["time"] for r in records) == list(range(1, 17))
    for t in range(1, 17):
        with Image.open(tmp_path / f"k.{t:03d}.png") as im:
            im.load()                                                      # whole: it decodes
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]   # no temporary file left
