"""The probe's children (probe.py): run them side by side with a time limit, read their
answers, and stop them when a signal ends clshade. Each child is ``python -m
clshade.commands.probe_child`` with its own PoCL kernel cache."""

from __future__ import annotations

import contextlib
import json
import os
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from . import caches
from ..errors import environment_number

TIMEOUT_S = 120.0             # seconds a width's check may take (CLSHADE_PROBE_TIMEOUT)


def timeout_s() -> float:
    return environment_number("CLSHADE_PROBE_TIMEOUT", TIMEOUT_S, low=1, high=86400)


@dataclass(frozen=True)
class ProbeResult:
    lanes: int
    double: bool
    ok: bool
    reason: str          # why it failed ("" when ok)
    seconds: float       # how long the child took

    def describe(self) -> str:
        return f"width {self.lanes}: " + ("runs" if self.ok else f"fails ({self.reason})")


def run_child(index: str, ident: dict, double: bool, lanes: int, generic: bool = False,
              coverage: bool = False) -> ProbeResult:
    """Try one width in children (``python -m clshade.commands.probe_child``), each with its own
    PoCL kernel cache (a crashed build must not leave a bad entry in the user's) and a time
    limit. The specialised check's three scenes run as two children side by side where there are
    two cores (each child's compiler is single-threaded: on 2 cores 12 s instead of 20 s); the
    generic check is one child (its builds serve every scene). The builds of a width that passes
    join the user's PoCL cache, so the render that asked compiles only what is its own.
    ``coverage``: the builds of several samples and blending, one child (coverage_scenes)."""
    if coverage:
        return _run_part(index, ident, double, lanes, False, (), coverage=True)
    parts = [PROBE_SCENES] if generic or (os.cpu_count() or 1) < 2 else [(0,), (1, 2)]
    if len(parts) == 1:
        return _run_part(index, ident, double, lanes, generic, parts[0])
    with ThreadPoolExecutor(max_workers=len(parts)) as pool:
        results = list(pool.map(lambda scenes: _run_part(index, ident, double, lanes, generic, scenes), parts))
    failed = [r for r in results if not r.ok]
    return failed[0] if failed else ProbeResult(lanes, double, True, "", max(r.seconds for r in results))


PROBE_SCENES = (0, 1, 2)         # commands/probe_child.py probe_scenes()


def _run_part(index: str, ident: dict, double: bool, lanes: int, generic: bool, scenes: tuple,
              coverage: bool = False) -> ProbeResult:
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="clshade-probe-", ignore_cleanup_errors=True) as tmp:
        env = dict(os.environ, POCL_CACHE_DIR=tmp, PYOPENCL_NO_CACHE="1", CLSHADE_RECORD_POCL="0")
        env.pop("CLSHADE_VECTOR_WIDTH", None)
        cmd = [sys.executable, "-m", "clshade.commands.probe_child", index, json.dumps(ident),
               "double" if double else "single", str(lanes),
               "coverage" if coverage else "generic" if generic else "specialized", ",".join(map(str, scenes))]
        child = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        with _CHILDREN_LOCK:
            _CHILDREN.add(child)
        try:
            out, err = child.communicate(timeout=timeout_s())
        except subprocess.TimeoutExpired:
            child.kill()
            child.communicate()
            return ProbeResult(lanes, double, False, f"no answer within {timeout_s():g} s",
                               time.perf_counter() - t0)
        finally:
            with _CHILDREN_LOCK:
                _CHILDREN.discard(child)
            if child.poll() is None:             # interrupted here: the child goes before its folder
                child.kill()
                child.wait()
        if STOPPED.is_set():
            raise Interrupted(f"the check of width {lanes} was stopped")
        done = subprocess.CompletedProcess(cmd, child.returncode, out, err)
        result = _answer(done, lanes, double, time.perf_counter() - t0)
        if result.ok:
            caches.keep_builds(Path(tmp))
    return result


class Interrupted(Exception):
    """A probe stopped by stop_children (a signal): nothing is recorded of it."""


STOPPED = threading.Event()
_CHILDREN: set = set()
_CHILDREN_LOCK = threading.Lock()


def stop_children() -> None:
    """Kill the probe's running children (SIGINT, SIGTERM or SIGHUP to clshade): the threads
    waiting on them return at once, their temporary folders are removed, and their answers
    (a killed child looks like a crashed compiler) are not recorded."""
    STOPPED.set()
    with _CHILDREN_LOCK:
        for child in list(_CHILDREN):
            with contextlib.suppress(OSError):
                child.kill()


def _answer(done: subprocess.CompletedProcess, lanes: int, double: bool, seconds: float) -> ProbeResult:
    """The child's verdict: its last line of JSON, else how it ended."""
    last = done.stdout.strip().splitlines()[-1:] or [""]
    try:
        answer = json.loads(last[0])
        return ProbeResult(lanes, double, bool(answer["ok"]), answer.get("reason", ""), seconds)
    except (ValueError, KeyError, TypeError):
        if done.returncode < 0:
            reason = f"the compiler crashed (signal {-done.returncode})"
        else:
            tail = (done.stderr.strip().splitlines() or ["no output"])[-1][:160]
            reason = f"exit status {done.returncode}: {tail}"
        return ProbeResult(lanes, double, False, reason, seconds)
