"""The driver: the device starts a frame once its first stages are enqueued (clshade/opencl/renderer.py's gate)."""

import threading
from pathlib import Path

import numpy as np
import pyopencl as cl
import pytest

from clshade.opencl import stages as ops
from clshade.opencl.renderer import Gate, Renderer
from clshade.scene.generate import make_scene
from clshade.scene import Light, LightType, Settings, make_camera


def small_scene():
    pos = [(-1, -1, 0), (1, -1, 0), (0, 1, 0)]
    cam = make_camera((0, 0, 4), (0, 0, 0), fovy=50, aspect=4 / 3, near=0.1, far=50)
    return make_scene(pos, [(0, 1, 2)], normals=np.tile([0, 0, 1.0], (3, 1)), camera=cam,
                      lights=[Light(LightType.DIRECTIONAL, direction=(0, 0, -1))],
                      settings=Settings(width=64, height=48))


def test_a_stage_that_fails_mid_frame_leaves_the_queue_running(renderer, monkeypatch):
    """The device waits for the host to open the frame's gate (once setup is enqueued); a stage
    that raises before that still opens it, so the queue drains and the next frame renders."""
    scene = small_scene()
    good = renderer.render(scene)
    monkeypatch.setattr(ops, "setup_triangles", lambda *a, **k: (_ for _ in ()).throw(RuntimeError("planted")))
    with pytest.raises(RuntimeError, match="planted"):
        renderer.render(scene)
    drained = threading.Thread(target=renderer.queue.finish, daemon=True)
    drained.start()
    drained.join(timeout=30)
    assert not drained.is_alive(), "the queue still waits on the frame's gate"
    monkeypatch.undo()
    assert np.array_equal(renderer.render(scene).image, good.image)


def test_the_counts_arrive_with_the_image(renderer):
    """The statistics that were device counts (the larger pieces, the tiles' pairs) are plain
    ints once the frame is read."""
    f = renderer.render(small_scene())
    assert isinstance(f.stats["large_pieces"], int) and isinstance(f.stats["pairs"], int)
    assert f.stats["large_pieces"] >= 1 and f.stats["pairs"] >= f.stats["large_pieces"]


def test_a_gate_set_just_before_an_interrupt_opens_again_quietly(renderer):
    """Ctrl-C can land in Gate.open() after the event is set and before the gate notes it; the
    `finally` that opens the gate again must not fail on the event (OpenCL refuses a second
    status: INVALID_OPERATION), or the interrupt ends as an OpenCL error."""
    gate = Gate(renderer.queue)
    gate.event.set_status(cl.command_execution_status.COMPLETE)     # the first call, interrupted
    gate.open()
    renderer.queue.finish()


DEMOS = Path(__file__).resolve().parents[2] / "scenes_usd"


@pytest.mark.parametrize("demo", ["three_shadings.usda", "textured.usda"])
def test_the_prefetches_change_no_pixel(renderer, monkeypatch, demo):
    """On a CPU the shading stage prefetches the rows of the work-items ahead (cl/surface.h
    prefetch_surfaces) and the tiles' pass the next tile's words (cl/raster.cl): hints, so the
    image is the same bytes with them and without."""
    from clshade import usd
    from clshade.opencl import programs

    scene = usd.load(str(DEMOS / demo), resolution=(160, 120))
    if renderer.device.type & cl.device_type.CPU:
        assert f"-DCLS_PREFETCH={programs.PREFETCH_WORK_ITEMS}" in programs.device_options(renderer.device)
    frame = renderer.render(scene)
    assert frame.stats["large_pieces"] > 0                  # the tiles' pass draws some of it
    with_them = frame.image
    monkeypatch.setattr(programs, "PREFETCH_WORK_ITEMS", 0)
    assert not any(o.startswith("-DCLS_PREFETCH=") and o != "-DCLS_PREFETCH=0"
                   for o in programs.device_options(renderer.device))
    without = Renderer(lanes=renderer.lanes()).render(scene).image
    assert np.array_equal(with_them, without)
