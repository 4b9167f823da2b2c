"""SIGINT, SIGTERM and SIGHUP to a real clshade process (issue 33): every command ends with one
line and exit status 130, 143 or 129, the frames finished so far kept whole, nothing partial
left, and nothing learnt from an interrupted probe kept."""
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from PIL import Image

ROOT = Path(__file__).resolve().parents[2]
CAROUSEL = ROOT / "scenes_usd" / "carousel.usda"
# the console script's entry (pyproject's [project.scripts])
CONSOLE = [sys.executable, "-c", "from clshade.__main__ import run; run()"]


def start(argv, **env):
    return subprocess.Popen(CONSOLE + [str(a) for a in argv], env=dict(os.environ, PYTHONPATH=str(ROOT), **env),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)


def wait_for(condition, timeout=120):
    end = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < end, "the process never got there"
        time.sleep(0.05)


def ended(proc, timeout=60):
    out, err = proc.communicate(timeout=timeout)
    lines = [line for line in err.splitlines() if line.strip() and "%|" not in line]
    return proc.returncode, lines


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_a_range_of_frames_ends_on_a_signal_with_its_finished_frames_whole(tmp_path, sig):
    # more frames than a loaded machine renders between the test's look and its signal
    proc = start(["render", CAROUSEL, "--frames", "1:480", "-o", tmp_path / "f_####.png", "--resolution", "320x180"])
    wait_for(lambda: len(list(tmp_path.glob("f_*.png"))) >= 2)
    proc.send_signal(sig)
    rc, lines = ended(proc)
    assert rc == 128 + sig and len(lines) == 1 and "Traceback" not in lines[0], lines
    frames = sorted(tmp_path.glob("f_*.png"))
    assert 2 <= len(frames) < 480
    for f in frames:
        assert Image.open(f).size == (320, 180) and Image.open(f).load()      # whole
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]      # no temporary left


def test_ctrl_c_twice_is_still_one_line(tmp_path):
    proc = start(["render", CAROUSEL, "--frames", "1:48", "-o", tmp_path / "g_####.png", "--resolution", "320x180"])
    wait_for(lambda: list(tmp_path.glob("g_*.png")))
    os.killpg(proc.pid, signal.SIGINT)                    # as a terminal sends it: to the process group
    time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    rc, lines = ended(proc)
    assert rc == 130 and len(lines) == 1 and "Traceback" not in lines[0], lines
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]


def test_report_ends_on_sigterm_and_leaves_no_partial_file(tmp_path):
    """SIGTERM once the report measures its configurations (its progress on standard error): one
    line and status 143, or, where the signal lands while a stage is being opened (one long call
    into USD, reader.signals_end_the_process), the process ended by the signal itself."""
    out, err = tmp_path / "report", tmp_path / "stderr.txt"
    with open(err, "w") as f:
        proc = subprocess.Popen(CONSOLE + ["report", str(ROOT / "scenes_usd" / "three_shadings.usda"), "-o", str(out),
                                           "--quick"], env=dict(os.environ, PYTHONPATH=str(ROOT)),
                                stdout=subprocess.PIPE, stderr=f, text=True, start_new_session=True)
        wait_for(lambda: "config" in err.read_text() or proc.poll() is not None)
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=60)
    lines = [line for line in err.read_text().splitlines() if line.strip() and "%|" not in line]
    assert (proc.returncode, len(lines)) in ((143, 1), (-signal.SIGTERM, 0)), (proc.returncode, lines)
    assert not out.exists() or not [p for p in out.iterdir() if p.name.startswith(".")]


def test_ctrl_c_during_the_probe_leaves_nothing_and_keeps_no_answer(tmp_path):
    """A fresh cache folder makes clshade probe the device (children building every stage);
    Ctrl-C to the process group kills the children too: none of their folders is left, and no
    width is recorded as failing because its child was killed."""
    cache = tmp_path / "cache"
    before = set(Path(tempfile.gettempdir()).glob("clshade-probe-*"))
    proc = start(["render", ROOT / "scenes_usd" / "three_shadings.usda", "-o", tmp_path / "p.png"],
                 CLSHADE_CACHE_DIR=str(cache))
    wait_for(lambda: set(Path(tempfile.gettempdir()).glob("clshade-probe-*")) - before, timeout=60)
    time.sleep(1.0)
    os.killpg(proc.pid, signal.SIGINT)
    rc, lines = ended(proc, timeout=30)
    probe_line = [line for line in lines if "first use of" in line]
    assert rc == 130 and len(lines) - len(probe_line) == 1, lines
    assert not set(Path(tempfile.gettempdir()).glob("clshade-probe-*")) - before
    assert not list((cache / "probe").glob("*.json"))
    assert not (tmp_path / "p.png").exists()


def test_a_signal_ends_a_long_call_into_usd(tmp_path):
    """A clip template of 10^9 times in a binary sublayer (the pre-check reads text layers
    only): USD expands it inside one call, where Python's handlers cannot run; the default
    actions are in place there, and the signal ends the process at once."""
    from pxr import Sdf
    layer = Sdf.Layer.CreateNew(str(tmp_path / "clip.usdc"))
    spec = Sdf.CreatePrimInLayer(layer, "/Model")
    spec.specifier, spec.typeName = Sdf.SpecifierDef, "Xform"
    spec.SetInfo("clips", {"default": {"templateAssetPath": "clip.#.usda", "templateStartTime": 0.0,
                                       "templateEndTime": 1e9, "templateStride": 1.0, "primPath": "/Model"}})
    layer.Save()
    (tmp_path / "root.usda").write_text('#usda 1.0\n(\n    subLayers = [@./clip.usdc@]\n)\n')
    for sig in (signal.SIGINT, signal.SIGTERM):
        proc = start(["render", tmp_path / "root.usda", "-o", tmp_path / "o.png"])
        time.sleep(4)
        proc.send_signal(sig)
        proc.communicate(timeout=20)
        assert proc.returncode == -sig                   # the shell reports 128 + sig
        assert not (tmp_path / "o.png").exists()


def test_a_library_caller_keeps_its_own_signal_handlers():
    """From Python (a notebook, a test harness) a stage opens under the caller's handlers: its
    interrupt stays a KeyboardInterrupt, never the default action that would end the kernel."""
    from clshade.usd.reader import signals_end_the_process
    before = signal.getsignal(signal.SIGINT)
    with signals_end_the_process():
        assert signal.getsignal(signal.SIGINT) is before


def test_a_signal_in_a_finalizer_is_raised_again_after_it(monkeypatch):
    """A signal that lands while the collector runs an object's __del__ (pytools' caches have
    one) would be printed as 'Exception ignored' and dropped: it is raised again instead."""
    import gc
    from clshade.commands import signals as command_signals

    again, raised = [], []
    monkeypatch.setattr(command_signals, "_again", again.append)
    monkeypatch.setattr(command_signals, "_RAISED", [])          # this process's next commands unaffected

    class Cached:
        def __del__(self):
            try:
                command_signals._on_signal(signal.SIGTERM, sys._getframe())
            except BaseException as e:  # noqa: BLE001  what the finalizer would have swallowed
                raised.append(e)

    Cached()
    gc.collect()
    assert again == [signal.SIGTERM] and raised == []
    from clshade.opencl import caches, probe
    for module, name in ((signal, "signal"), (caches, "interrupted"), (probe, "stop_children")):
        monkeypatch.setattr(module, name, lambda *a: None)      # this process's handlers and caches kept
    with pytest.raises(command_signals.Terminated):      # out of the finalizer: the usual unwinding
        command_signals._on_signal(signal.SIGTERM, sys._getframe())


def test_a_signal_whose_exception_a_library_drops_still_ends_the_command(monkeypatch):
    """Something that catches and drops the command's exception does not keep it going: the
    frame loop raises it again between frames (raise_again), and a command that finished anyway
    ends with the signal's status (__main__.py); the next command starts clean."""
    from clshade.commands import signals as command_signals
    from clshade.opencl import caches, probe
    monkeypatch.setattr(command_signals, "_RAISED", [])
    for module, name in ((signal, "signal"), (caches, "interrupted"), (probe, "stop_children")):
        monkeypatch.setattr(module, name, lambda *a: None)
    try:
        command_signals._on_signal(signal.SIGTERM, sys._getframe())
    except BaseException:  # noqa: BLE001  what such a library does
        pass
    assert command_signals.raised() == signal.SIGTERM
    with pytest.raises(command_signals.Terminated):
        command_signals.raise_again()
    command_signals.command_starts()
    command_signals.raise_again()                               # nothing: a new command
    assert command_signals.raised() == 0
