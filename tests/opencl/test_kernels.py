"""Kernel sources: headers inlined (no include path in the build), so the caches do not depend
on where the kernels' folder sits, and the compiler's messages still name the header and line."""
import shutil

import numpy as np
import pyopencl as cl
import pytest

from clshade.opencl import programs as kernels


@pytest.fixture
def kernels_at(tmp_path, monkeypatch):
    """Point clshade at a copy of the kernels' folder under tmp_path/<name>."""
    def at(name):
        d = tmp_path / name
        if not d.exists():
            shutil.copytree(kernels.kernel_dir(), d)
        monkeypatch.setattr(kernels, "kernel_dir", lambda: d)
        kernels._SOURCES.clear()
        kernels.kernel_digest.cache_clear()
        return d
    yield at
    kernels._SOURCES.clear()
    kernels.kernel_digest.cache_clear()


def test_a_stage_source_is_the_same_wherever_the_kernels_are(kernels_at):
    kernels_at("a")
    a = kernels.source("shade")
    kernels_at("elsewhere/b")
    b = kernels.source("shade")
    assert a == b
    assert "#include" not in a[0]
    assert a[0].count("#define CLSHADE_LANES_H") == 1        # each header once


def test_the_stages_of_one_program_share_their_build(renderer):
    """The lighting and shading stages are one program (programs.PROGRAMS): the same options
    in every build, generic, several samples and blending included, so one build serves both."""
    from clshade.opencl.features import features_of, stage_options
    from clshade.scene import ShadingMode
    from clshade.scene.generate import sphere_scene
    from clshade.scene import Light, LightType
    scene = sphere_scene([Light(LightType.DIRECTIONAL)], size=(32, 24), rings=6).with_shading(ShadingMode.GOURAUD)
    for fs in (features_of(scene), features_of(scene, specialize=False),
               features_of(scene.with_settings(samples=4))):
        for stage, files in kernels.PROGRAMS.items():
            assert {stage_options(fs, f) for f in files} == {stage_options(fs, stage)}
    ds = renderer._upload(scene, features_of(scene), renderer.lanes())
    options = ds.options["shade"]
    assert ds.options["light"] == options
    ps = kernels.Programs(renderer.context, renderer.device)
    assert ps.program("light", options) is ps.program("shade", options)
    assert {"light_vertices", "shade"} <= set(ps.program("shade", options).kernel_names.split(";"))


def test_a_build_names_no_path(renderer, kernels_at, monkeypatch):
    d = kernels_at("c")
    seen = []
    build = cl.Program.build
    monkeypatch.setattr(cl.Program, "build", lambda self, options=(), **kw: seen.append(list(options))
                        or build(self, options=options, **kw))
    kernels.Programs(renderer.context, renderer.device)._build(kernels.source("transform")[0], ("-DLANES=4",))
    assert seen and not any(str(d) in o or o.startswith("-I") for o in seen[0])


def test_a_compile_error_names_the_header_and_its_line(renderer, kernels_at):
    d = kernels_at("broken")
    header = d / "lanes_math.h"
    lines = header.read_text().splitlines()
    lines.insert(40, "this is not C;")
    header.write_text("\n".join(lines) + "\n")
    with pytest.raises(cl.RuntimeError) as e:
        cl.Program(renderer.context, kernels.source("fog")[0]).build(options=["-DLANES=4"])
    assert "lanes_math.h:41" in str(e.value)


def test_a_changed_kernel_tree_is_built_anew(renderer, kernels_at):
    """The renderer's kernel objects are keyed on the sources' digest, as its programs are: in
    one process, a changed tree (here: every colour halved) renders with its own kernels."""
    from clshade.scene.generate import quad_scene
    from clshade.opencl.renderer import Renderer
    from clshade.scene import Light, LightType, Material
    scene = quad_scene([Light(LightType.POINT, position=(0, 0, 2))], Material(diffuse=(0.8, 0.8, 0.8)), size=(32, 24))
    renderer = Renderer(lanes=renderer.lanes())      # the width fixed: no probe of the copies
    kernels_at("before")
    before = renderer.render(scene).image
    surface = kernels_at("after") / "surface.h"
    text = surface.read_text()
    assert "return clamp01v(c);" in text
    surface.write_text(text.replace("return clamp01v(c);", "return clamp01v(scale3(c, (realv)(0.5)));"))
    kernels.kernel_digest.cache_clear()
    after = renderer.render(scene).image
    assert after[..., :3].astype(int).sum() < 0.6 * before[..., :3].astype(int).sum()


def test_kernel_arguments_are_bound_by_name(renderer):
    """A stage names its kernel's arguments: one the kernel does not take, or one that nothing
    binds, is one clear error naming the kernel and the argument."""
    from clshade.opencl import stages
    from clshade.opencl.programs import KernelArgumentError
    from clshade.scene import Light, LightType
    from clshade.scene.generate import quad_scene
    from clshade.opencl.features import features_of
    scene = quad_scene([Light(LightType.DIRECTIONAL)])
    fs = features_of(scene)
    ds = renderer._upload(scene, fs, renderer.lanes())
    ctx = stages.StageContext(renderer.programs, renderer.queue, ds, renderer.frame_buffers)
    kern = ctx.kernel("transform", "transform")
    assert kern.arg_names == ("pos", "clip", "window", "view_proj", "nv", "width", "height", "rt", "grid_stride")
    with pytest.raises(KernelArgumentError, match=r"kernel 'transform' \(transform.cl\) takes no argument 'clp'"):
        ctx.run("transform", "transform", (64,), (64,), clp=ds.args["dummy"])
    with pytest.raises(KernelArgumentError, match=r"nothing binds its argument 'clip'"):
        ctx.run("transform", "transform", (64,), (64,))
    clip, window = stages.transform(ctx)      # bound in full, it runs
    renderer.queue.finish()
    assert clip is None and window is not None   # no texture reads the clip-space positions


def test_a_grid_is_widened_to_the_devices_least_its_groups_spread_and_a_task_is_not():
    """Kernel launches a grid of at least min_grid work-items, the real work-groups every
    grid_stride-th one (cl/common.h GLOBAL_ID); a wider grid, a kernel that takes no grid_stride
    (a task) and a call that says widen=False as asked."""
    launched = []

    class Fake:
        function_name = "k"

        def __init__(self, *names):
            self.names = names
            self.num_args = len(names)

        def get_arg_info(self, i, what):
            return self.names[i]

        def __call__(self, queue, global_size, local_size, *values):
            launched.append((global_size, values))

    k = kernels.Kernel(Fake("n", "grid_stride"), "stage", min_grid=kernels.POCL_SMALL_GRID)
    for size, local in (((64,), (64,)), ((640,), (64,)), ((8,), (8,)), ((70016,), (64,))):
        k(None, size, local, {}, n=5)
    k(None, (640,), (64,), {}, n=5, widen=False)
    assert launched == [((65536,), (5, 1024)), ((65920,), (5, 103)), ((65536,), (5, 8192)), ((70016,), (5, 1)),
                        ((640,), (5, 1))]
    launched.clear()
    kernels.Kernel(Fake("n"), "stage", min_grid=kernels.POCL_SMALL_GRID)(None, (1,), (1,), {}, n=5)
    kernels.Kernel(Fake("n", "grid_stride"), "stage")(None, (64,), (64,), {}, n=5)      # no least: as asked
    assert launched == [((1,), (5,)), ((64,), (5, 1))]


def test_a_small_grid_compiles_the_code_every_size_shares(renderer):
    """On PoCL a grid under its small-grid limit is widened past it: the work-group code that PoCL
    makes at a kernel's first launch is then the one every image size and mesh uses (no second
    build at a larger size), and the work-groups between the real ones write nothing."""
    import time
    from clshade.opencl import caches
    if not kernels.is_pocl(renderer.device):
        pytest.skip("PoCL's small-grid specialisation only")
    ps = kernels.Programs(renderer.context, renderer.device)
    lanes = renderer.lanes()
    options = (f"-DLANES={lanes}", f"-DCLS_TEST_NONCE={time.time_ns()}")   # a build of its own
    n = 3 * 64 * lanes + 5                         # four work-groups, the last one part full
    words = np.full(n + 64, 7, np.uint64)
    buf = cl.Buffer(renderer.context, cl.mem_flags.READ_WRITE | cl.mem_flags.COPY_HOST_PTR, hostbuf=words)
    started = time.time() - 1
    ps.kernel("clear", "clear_words", options)(renderer.queue, (4 * 64,), (64,), {}, words=buf, n=np.int32(n),
                                                lo=np.uint32(1), hi=np.uint32(0))
    cl.enqueue_copy(renderer.queue, words, buf)
    assert (words[:n] == 1).all() and (words[n:] == 7).all()
    made = [d.name for d in caches.choose().pocl.glob("*/*/clear_words/*") if d.stat().st_mtime >= started]
    assert made and not any("smallgrid" in name for name in made), made
