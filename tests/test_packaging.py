"""The wheel holds every module and kernel file: an installed clshade imports and renders as
the checkout does (pyproject.toml lists the packages by hand)."""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def source_copy(dest: Path) -> Path:
    """The project's files as git lists them (tracked, and untracked but not ignored), without
    a build/ folder that setuptools would reuse."""
    listed = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, capture_output=True,
                            text=True, check=True).stdout.split()
    for name in listed:
        if (ROOT / name).is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)
    return dest


def test_wheel_holds_every_module_and_kernel(tmp_path):
    src = source_copy(tmp_path / "src")
    done = subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps",
                           "-w", str(tmp_path), str(src)], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-500:]
    names = set(zipfile.ZipFile(next(tmp_path.glob("*.whl"))).namelist())
    modules = {p.relative_to(ROOT).as_posix() for p in (ROOT / "clshade").rglob("*.py")}
    kernels = {"clshade/opencl/cl/" + p.name for p in (ROOT / "clshade/opencl/cl").iterdir() if p.suffix in (".cl", ".h")}
    assert modules - names == set()
    assert kernels - names == set()
