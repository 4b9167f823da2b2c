"""The driver: the device starts a frame once its first stages are enqueued (clshade/opencl/renderer.py's gate)."""

import threading

import numpy as np
import pyopencl as cl
import pytest

from clshade.opencl import stages as ops
from clshade.opencl.renderer import Gate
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
