"""The Python API (clshade/commands/api.py): one options object with the command line, the same
image for the same option, nothing global changed on import, and the README's example as written."""
import argparse
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import clshade
from clshade.commands.cli import main
from clshade.commands.options import OPTIONS, Options, add_scene_options

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "scenes_usd" / "three_shadings.usda"
FOG = ROOT / "scenes_usd" / "fog_corridor.usda"

# each option of the table with a value: (the API's keyword value, the command line's words)
VALUES = {
    "resolution": ((80, 40), ["80x40"]), "camera": ("/Camera", ["/Camera"]), "time": (0.0, ["0"]),
    "shading": ("flat", ["flat"]), "light_model": ("opengl", ["opengl"]), "fog": ("exp2", ["exp2"]),
    "fog_distance": ("depth", ["depth"]), "fog_evaluation": ("vertex", ["vertex"]), "fog_table": (16, ["16"]),
    "fog_tolerance": (0.01, ["0.01"]), "fog_density": (0.2, ["0.2"]), "fog_start": (1.0, ["1"]),
    "fog_end": (9.0, ["9"]), "exposure": (-0.5, ["-0.5"]), "display": ("srgb", ["srgb"]),
    "light_cull": (True, []), "texture_filter": ("nearest", ["nearest"]), "samples": (4, ["4"]),
    "transparency": ("layers=2", ["layers=2"]),
    "variants": ({"look": "shiny"}, ["look=shiny"]), "purposes": (("render", "proxy"), ["render,proxy"]),
    "cull_style": ("nothing", ["nothing"]),
}


def test_every_option_has_a_value_here():
    assert set(VALUES) == {o.name for o in OPTIONS}


@pytest.mark.parametrize("option", OPTIONS, ids=lambda o: o.name)
def test_an_option_means_the_same_from_python_and_the_command_line(option):
    """The API's keyword and the command line's flag give equal Options, so equal scenes."""
    p = argparse.ArgumentParser()
    add_scene_options(p)
    value, words = VALUES[option.name]
    args = p.parse_args(["s.usda", option.flag, *words])
    assert Options.from_args(args) == Options.from_kwargs(**{option.name: value}) != Options()


def test_bad_keywords_and_values_are_one_clear_error():
    with pytest.raises(TypeError, match="unknown option 'shadng'"):
        Options.from_kwargs(shadng="phong")
    with pytest.raises(ValueError, match="shading: 'glossy' is not one of flat, gouraud, phong"):
        Options.from_kwargs(shading="glossy")
    with pytest.raises(ValueError, match="resolution"):
        Options.from_kwargs(resolution=(64.7, float("nan")))


def test_fog_from_python_is_fitted_as_from_the_command_line(tmp_path):
    """--fog exp fits the fog to the scene's depths; so does fog="exp" (it kept density 1 once)."""
    a = clshade.load(DEMO, fog="exp")
    args = argparse.ArgumentParser()
    add_scene_options(args)
    from clshade.commands.options import load_scene
    b = load_scene(str(DEMO), Options.from_args(args.parse_args([str(DEMO), "--fog", "exp"])))
    assert a.settings.fog == b.settings.fog and a.settings.fog.fitted


@pytest.mark.parametrize("kw, words", [({"shading": "gouraud"}, ["--shading", "gouraud"]),
                                       ({"fog": "exp2", "fog_evaluation": "vertex"},
                                        ["--fog", "exp2", "--fog-evaluation", "vertex"]),
                                       ({"display": "srgb", "exposure": 0.5}, ["--display", "srgb", "--exposure", "0.5"])])
def test_the_api_and_the_cli_give_the_same_image(tmp_path, kw, words):
    out = tmp_path / "cli.png"
    assert main(["render", str(DEMO), str(out), "--resolution", "96x40", "-q", *words]) == 0
    image = clshade.render(str(DEMO), resolution=(96, 40), **kw)
    assert image.shape == (40, 96, 4) and image.dtype == np.uint8
    assert np.array_equal(np.asarray(Image.open(out)), image)


def test_a_frame_has_its_images_and_shows_in_a_notebook():
    frame = clshade.Renderer().render(str(DEMO), resolution=(96, 40))
    assert frame.image.shape == (40, 96, 4) and frame.color.shape == (40, 96, 3) and frame.color.dtype == np.float32
    covered = frame.prim_id >= 0
    assert covered.any() and not covered.all()
    assert np.array_equal(frame.alpha > 0, covered) and np.all(frame.image[~covered, 3] == 0)
    assert np.all(np.isinf(frame.depth[~covered])) and np.all(frame.depth[covered] > 0)
    assert np.allclose(np.linalg.norm(frame.normal[covered], axis=-1), 1, atol=1e-5)
    assert frame._repr_png_()[:8] == b"\x89PNG\r\n\x1a\n" and "96x40" in repr(frame)
    assert {frame.prim_paths[i] for i in np.unique(frame.prim_id[covered])} <= set(frame.scene.mesh_paths)


def test_a_loaded_scene_takes_the_overriding_options_only():
    scene = clshade.load(DEMO, resolution=(64, 32))
    assert clshade.render(scene, shading="flat").shape == (32, 64, 4)
    with pytest.raises(TypeError, match="applies while a scene is loaded"):
        clshade.render(scene, camera="/Camera")


def test_importing_clshade_changes_no_global_state():
    code = ("import matplotlib; before = matplotlib.get_backend(); import sys; import clshade; "
            "import clshade.commands.plots, clshade.commands.report; "
            "assert matplotlib.get_backend() == before, matplotlib.get_backend(); "
            "assert 'pyopencl' not in sys.modules and 'pxr' not in sys.modules; print('ok')")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env={"MPLBACKEND": "svg", "PATH": "/usr/bin:/bin", "HOME": str(Path.home())})
    assert done.stdout.strip() == "ok", done.stderr[-500:]


def test_the_readmes_python_example_runs_as_written(tmp_path, monkeypatch):
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "the README has a Python example"
    (tmp_path / "scenes_usd").symlink_to(ROOT / "scenes_usd")       # the example's paths, from the checkout
    monkeypatch.chdir(tmp_path)
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {"__name__": "__readme__"})
    assert np.asarray(Image.open(tmp_path / "corridor.png")).shape == (90, 160, 4)
