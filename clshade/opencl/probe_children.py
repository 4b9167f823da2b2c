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
              coverage: bool = False, build: str | None = None) -> ProbeResult:
    """Try one width in children (``python -m clshade.commands.probe_child``), each with its own
    PoCL kernel cache (a crashed build must not leave a bad entry in the user's) and a time
    limit. The specialised check's three scenes run as two children side by side where there are
    two cores (each child's compiler is single-threaded: on 2 cores 12 s instead of 20 s); the
    generic check is one child (its builds serve every scene). The builds of a width that passes
    join the user's PoCL cache. ``coverage``: the builds of several samples and blending, one
    child (coverage_scenes). ``build``: the file of the render that asked (probe.Prebuild): one
    more child renders it at this width beside the check, and its builds join the user's cache
    too where the check passes, so that render finds its own programs built."""
    if coverage:
        parts = [("coverage", "")]
    elif generic or (os.cpu_count() or 1) < 2:
        parts = [("generic" if generic else "specialized", _scenes(PROBE_SCENES))]
    else:
        parts = [("specialized", _scenes((0,))), ("specialized", _scenes((1, 2)))]
    answered, passed = threading.Event(), threading.Event()

    def check_passed(result: ProbeResult) -> bool:
        answered.wait()
        return result.ok and passed.is_set()

    with ThreadPoolExecutor(max_workers=len(parts) + (build is not None)) as pool:
        if build is not None:               # its answer only decides whether its builds are kept
            pool.submit(_run_part, index, ident, double, lanes, "build", build, check_passed)
        try:
            results = list(pool.map(lambda part: _run_part(index, ident, double, lanes, *part), parts))
            failed = [r for r in results if not r.ok]
            if not failed:
                passed.set()
        finally:
            answered.set()
    return failed[0] if failed else ProbeResult(lanes, double, True, "", max(r.seconds for r in results))


PROBE_SCENES = (0, 1, 2)         # commands/probe_child.py probe_scenes()


def _scenes(which: tuple) -> str:
    return ",".join(map(str, which))


def _run_part(index: str, ident: dict, double: bool, lanes: int, kind: str, what: str,
              keep=lambda result: result.ok) -> ProbeResult:
    """One child: ``kind`` (specialized, generic, coverage or build) of ``what`` (the probe
    scenes' numbers, or the file to build); its builds join the user's PoCL cache where
    ``keep(result)``."""
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="clshade-probe-", ignore_cleanup_errors=True) as tmp:
        env = dict(os.environ, POCL_CACHE_DIR=tmp, PYOPENCL_NO_CACHE="1", CLSHADE_RECORD_POCL="0")
        env.pop("CLSHADE_VECTOR_WIDTH", None)
        cmd = [sys.executable, "-m", "clshade.commands.probe_child", index, json.dumps(ident),
               "double" if double else "single", str(lanes), kind, what]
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
        if keep(result):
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
