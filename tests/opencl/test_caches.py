"""Caches that are damaged, full, read-only or odd (issue 33; opencl/caches.py, probe.py): a
cache is an optimisation, never a point of failure. Each case as a user meets it: a real
damaged PoCL entry, a real FIFO and /dev/zero for a record, a real read-only or full mount
(where this machine lets the tests mount one), a render in a real process."""
import json
import os
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from clshade import cachedir
from clshade.opencl import caches, probe

ROOT = Path(__file__).resolve().parents[2]
SCENE = ROOT / "scenes_usd" / "three_shadings.usda"


def render(tmp_path, name, **env):
    """A render of the demo at 32x24 in a new process: (the process, the image's bytes)."""
    out = tmp_path / f"{name}.png"
    full = dict(os.environ, PYTHONPATH=str(ROOT), **env)
    done = subprocess.run([sys.executable, "-m", "clshade", "render", str(SCENE), "-o", str(out), "-q",
                           "--resolution", "32x24"], env=full, capture_output=True, text=True, cwd=tmp_path, timeout=300)
    return done, out.read_bytes() if out.exists() else None


def real_caches() -> dict:
    """This machine's caches (the probe's answers, PoCL's builds), so a test starts nothing cold."""
    return {"CLSHADE_CACHE_DIR": str(cachedir.clshade_dir()), "POCL_CACHE_DIR": str(caches.choose().pocl)}


@pytest.fixture(scope="module")
def reference_image(tmp_path_factory):
    done, image = render(tmp_path_factory.mktemp("ref"), "ref", **real_caches())
    assert done.returncode == 0, done.stderr
    return image


def test_damaged_pocl_entries_are_removed_and_built_again(tmp_path, reference_image):
    """Flipped bits, garbage, a truncated and an emptied shared object, a garbage bitcode: each
    would crash PoCL (SIGSEGV, abort, 'file too short'); recorded after a good run, each is
    found changed, removed and built again, and the image is the same."""
    pocl = tmp_path / "kcache"
    env = {"CLSHADE_CACHE_DIR": str(cachedir.clshade_dir()), "POCL_CACHE_DIR": str(pocl)}
    done, first = render(tmp_path, "first", **env)
    assert done.returncode == 0 and first == reference_image, done.stderr
    objects, bitcode = sorted(pocl.rglob("*.so")), sorted(pocl.rglob("program.bc"))
    assert len(objects) >= 4 and bitcode
    for k, so in enumerate(objects):
        data = bytearray(so.read_bytes())
        if k % 4 == 0:
            for i in range(0, len(data), 97):
                data[i] ^= 0xFF                         # flipped bits, the same size
        so.write_bytes([bytes(data), os.urandom(len(data) // 2), bytes(data[:100]), b""][k % 4])
    bitcode[0].write_bytes(os.urandom(1000))
    done, again = render(tmp_path, "again", **env)
    assert done.returncode == 0 and done.stderr == "" and again == reference_image, done.stderr[-600:]


def test_probe_records_that_do_not_parse_are_ignored_and_rewritten(tmp_path, monkeypatch):
    monkeypatch.setenv("CLSHADE_CACHE_DIR", str(tmp_path))
    ident = {"device": "a test's", "kernels": "0"}
    good = {"single": {"8": {"ok": True, "reason": "", "seconds": 1.0}}}
    path = probe._record_path(ident)
    probe._store(ident, good)
    assert probe._load(ident) == good
    edited = json.loads(path.read_text())
    edited["results"]["single"]["16"] = {"ok": True, "reason": "", "seconds": 1.0}     # a width no child checked
    without_ok = {"identity": ident, "results": {"single": {"8": {"reason": ""}}}}
    without_ok["check"] = probe._check(ident, without_ok["results"])
    for text in ("[1, 2]", json.dumps(without_ok), json.dumps(edited), '{"identity": ', "\x00\xff" * 20):
        path.write_text(text, errors="surrogateescape") if "\x00" not in text else path.write_bytes(b"\x00\xff" * 20)
        assert probe._load(ident) == {}, text
    path.unlink()
    path.symlink_to("/dev/zero")                        # read whole, it would fill the memory
    assert probe._load(ident) == {}
    path.unlink()
    os.mkfifo(path)                                      # read, it would wait for ever
    answer = []
    reader = threading.Thread(target=lambda: answer.append(probe._load(ident)), daemon=True)
    reader.start()
    reader.join(10)
    assert answer == [{}]
    probe._store(ident, good)                            # rewritten over the FIFO, a regular file again
    assert path.is_file() and probe._load(ident) == good


def test_cache_folders_are_only_under_a_real_home(monkeypatch, tmp_path):
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", "")
    assert cachedir.home_cache() is None                   # not /.cache
    monkeypatch.setenv("HOME", str(tmp_path / "missing"))
    assert cachedir.home_cache() is None
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/cache")       # the XDG spec: ignored where relative
    assert cachedir.home_cache() == tmp_path / ".cache"
    assert cachedir.unusable(Path("/dev/null")) == "not a folder"
    assert cachedir.unusable(Path("relative")) == "not an absolute path"


def test_a_clshade_cache_that_is_not_a_folder_is_replaced_for_the_run(monkeypatch, capsys):
    """(In this process: a new one would probe the device again, a minute.)"""
    monkeypatch.setenv("CLSHADE_CACHE_DIR", "/dev/null")
    first = cachedir.clshade_dir()
    assert first.is_dir() and first != Path("/dev/null") and cachedir.clshade_dir() == first
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "/dev/null cannot be used (not a folder)" in err[0], err


@pytest.mark.parametrize("env", [{"HOME": ""}, {"XDG_CACHE_HOME": "/dev/null"}, {"HOME": "/nonexistent/home"}])
def test_odd_cache_homes_render_with_one_warning(tmp_path, env, reference_image):
    before = Path("/.cache").exists()
    done, image = render(tmp_path, "odd", **{**real_caches(), **env})
    warnings = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 0 and image == reference_image, done.stderr[-600:]
    assert len(warnings) == 1 and "temporary folder" in warnings[0], warnings
    assert not (tmp_path / ".cache").exists() and Path("/.cache").exists() == before


def test_pytools_sqlite_garbage_is_removed(tmp_path, reference_image):
    """pyopencl's invoker cache (pytools' sqlite file) filled with garbage: removed, not a traceback."""
    folder = tmp_path / "xdg" / "pytools"
    folder.mkdir(parents=True)
    name = "pdict-v5-pyopencl-invoker-cache-v42-nano-" + ".".join(map(str, sys.version_info)) + ".sqlite"
    (folder / name).write_bytes(os.urandom(5000))
    (folder / "pdict-v5-other.sqlite").write_bytes(b"SQLite format 3\x00" + b"\x00" * 84)   # truncated
    done, image = render(tmp_path, "sqlite", XDG_CACHE_HOME=str(tmp_path / "xdg"), **real_caches())
    assert done.returncode == 0 and done.stderr == "" and image == reference_image, done.stderr[-600:]
    assert not (folder / "pdict-v5-other.sqlite").exists()


def _mount_tmpfs(path: Path, size: str) -> bool:
    path.mkdir()
    return subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                          capture_output=True).returncode == 0


@pytest.mark.parametrize("kind", ["read-only", "full"])
def test_a_pocl_cache_that_cannot_take_builds_is_bypassed(tmp_path, kind, reference_image):
    mount = tmp_path / "mnt"
    if os.geteuid() != 0 or not _mount_tmpfs(mount, "2m"):
        pytest.skip("needs a tmpfs mount (root, in a container that allows it)")
    try:
        if kind == "read-only":
            subprocess.run(["mount", "-o", "remount,ro", str(mount)], check=True)
        else:
            with open(mount / "filler", "wb") as f:
                try:
                    f.write(b"\x00" * (4 << 20))
                except OSError:
                    pass                                  # no space left: that is the point
        done, image = render(tmp_path, kind, CLSHADE_CACHE_DIR=str(cachedir.clshade_dir()), POCL_CACHE_DIR=str(mount))
        warnings = [line for line in done.stderr.splitlines() if line.strip()]
        assert done.returncode == 0 and image == reference_image, done.stderr[-600:]
        assert len(warnings) == 1 and ("not writable" in warnings[0] or "MB free" in warnings[0]), warnings
    finally:
        subprocess.run(["umount", str(mount)], capture_output=True)
