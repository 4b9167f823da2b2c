"""clshade against Mesa's llvmpipe on the same cores (prints figures; asserts nothing).

    python benchmarks/bench_llvmpipe.py [--repeat 7] [--only big|small]

llvmpipe is what a user without a GPU renders this lighting model with. It is driven through
PyOpenGL on a surfaceless EGL context (benchmark-only dependency: `pip install PyOpenGL`),
into a 1920x1080 (or 640x480) framebuffer object:

- Gouraud: OpenGL's fixed-function lighting (8 lights, local viewer, GL_NORMALIZE) and exp2 fog;
- Phong: a GLSL 1.20 per-pixel program evaluating the same equation (docs/spec.md §2, the
  `opengl` light model) per fragment, with exp2 fog per fragment.

Both draw indexed triangles (glDrawElements from buffer objects) with back faces culled, as
clshade culls them. clshade renders the same scene with the `opengl` light model and depth fog
(fixed-function fog's distance is |z| in eye space). A frame is, on both sides, everything
from geometry on the device to the finished 8-bit RGBA image in host memory (glReadPixels
on one side, clshade's shading stage and copy on the other); the median of --repeat frames after two
warm-up frames (clshade: one), in three rounds in which the two take turns, the median round. The images are compared for coverage (pixels one covers and the other does not)
and colour (over pixels both cover, in 8-bit steps), so that the comparison is of the same work.
"""

from __future__ import annotations

import argparse
import ctypes
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
os.environ.setdefault("EGL_PLATFORM", "surfaceless")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from clshade import usd  # noqa: E402
from clshade.opencl.renderer import Renderer  # noqa: E402
from clshade.scene import FogDistance, FogEvaluation, LightModel, LightType, SceneBuffers, ShadingMode  # noqa: E402

HERE = Path(__file__).resolve().parent
EGL_PLATFORM_SURFACELESS_MESA = 0x31DD

VERTEX_SHADER = """
#version 120
varying vec3 p_eye;
varying vec3 n_eye;
void main() {
    vec4 pe = gl_ModelViewMatrix * gl_Vertex;
    p_eye = pe.xyz;
    n_eye = gl_NormalMatrix * gl_Normal;
    gl_Position = gl_ProjectionMatrix * pe;
}
"""

FRAGMENT_SHADER = """
#version 120
#define NUM_LIGHTS %d
varying vec3 p_eye;
varying vec3 n_eye;
void main() {
    vec3 n = normalize(n_eye);
    vec3 v = normalize(-p_eye);
    vec4 c = gl_FrontLightModelProduct.sceneColor;        // emission + global ambient
    for (int i = 0; i < NUM_LIGHTS; ++i) {
        vec3 l;
        float d = 1.0;
        if (gl_LightSource[i].position.w == 0.0) {
            l = normalize(gl_LightSource[i].position.xyz);
        } else {
            vec3 to_light = gl_LightSource[i].position.xyz - p_eye;
            float r = length(to_light);
            l = to_light / r;
            d = 1.0 / (gl_LightSource[i].constantAttenuation + gl_LightSource[i].linearAttenuation * r
                       + gl_LightSource[i].quadraticAttenuation * r * r);
            if (gl_LightSource[i].spotCutoff <= 90.0) {
                float cs = dot(-l, normalize(gl_LightSource[i].spotDirection));
                d *= cs >= gl_LightSource[i].spotCosCutoff ? pow(max(cs, 0.0), gl_LightSource[i].spotExponent) : 0.0;
            }
        }
        float n_dot_l = dot(n, l);
        vec3 h = normalize(l + v);
        float spec = n_dot_l > 0.0 ? pow(max(dot(n, h), 0.0), gl_FrontMaterial.shininess) : 0.0;
        c += d * (gl_FrontLightProduct[i].ambient + max(n_dot_l, 0.0) * gl_FrontLightProduct[i].diffuse
                  + spec * gl_FrontLightProduct[i].specular);
    }
    c = clamp(c, 0.0, 1.0);
    float u = gl_Fog.density * abs(p_eye.z);
    float f = clamp(exp(-u * u), 0.0, 1.0);
    gl_FragColor = vec4(mix(gl_Fog.color.rgb, c.rgb, f), 1.0);
}
"""


class Llvmpipe:
    """A surfaceless EGL context with an RGBA8 + depth framebuffer object."""

    def __init__(self, width: int, height: int):
        from OpenGL import EGL, GL
        self.GL = GL
        self.width, self.height = width, height
        dpy = EGL.eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA, EGL.EGL_DEFAULT_DISPLAY, None)
        major, minor = EGL.EGLint(), EGL.EGLint()
        if not EGL.eglInitialize(dpy, ctypes.pointer(major), ctypes.pointer(minor)):
            raise RuntimeError("eglInitialize failed")
        cfg, n = EGL.EGLConfig(), EGL.EGLint()
        attrs = (EGL.EGLint * 5)(EGL.EGL_SURFACE_TYPE, EGL.EGL_PBUFFER_BIT, EGL.EGL_RENDERABLE_TYPE,
                                 EGL.EGL_OPENGL_BIT, EGL.EGL_NONE)
        EGL.eglChooseConfig(dpy, attrs, ctypes.pointer(cfg), 1, ctypes.pointer(n))
        EGL.eglBindAPI(EGL.EGL_OPENGL_API)
        ctx = EGL.eglCreateContext(dpy, cfg, EGL.EGL_NO_CONTEXT, None)
        if not EGL.eglMakeCurrent(dpy, EGL.EGL_NO_SURFACE, EGL.EGL_NO_SURFACE, ctx):
            raise RuntimeError("eglMakeCurrent failed")
        self.renderer = GL.glGetString(GL.GL_RENDERER).decode()
        self.version = GL.glGetString(GL.GL_VERSION).decode()
        fbo = GL.glGenFramebuffers(1)
        GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
        color, depth = GL.glGenRenderbuffers(2)
        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, color)
        GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_RGBA8, width, height)
        GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_RENDERBUFFER, color)
        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, depth)
        GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, GL.GL_DEPTH_COMPONENT24, width, height)
        GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, GL.GL_RENDERBUFFER, depth)
        assert GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER) == GL.GL_FRAMEBUFFER_COMPLETE
        GL.glViewport(0, 0, width, height)
        self.program = None

    def load(self, scene: SceneBuffers):
        """Buffers (eye-relative float32 positions, normals, uint32 indices) and fixed-function
        state: camera, lights, material, fog, culling."""
        GL = self.GL
        cam, s = scene.camera, scene.settings
        pos = np.ascontiguousarray(scene.positions - cam.eye, np.float32)
        nrm = np.ascontiguousarray(scene.normals, np.float32)
        idx = np.ascontiguousarray(scene.triangles, np.uint32)
        vbo, nbo, ibo = GL.glGenBuffers(3)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, pos.nbytes, pos, GL.GL_STATIC_DRAW)
        GL.glVertexPointer(3, GL.GL_FLOAT, 0, None)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, nbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, nrm.nbytes, nrm, GL.GL_STATIC_DRAW)
        GL.glNormalPointer(GL.GL_FLOAT, 0, None)
        GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
        GL.glEnableClientState(GL.GL_NORMAL_ARRAY)
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, ibo)
        GL.glBufferData(GL.GL_ELEMENT_ARRAY_BUFFER, idx.nbytes, idx, GL.GL_STATIC_DRAW)
        self.count = idx.size

        GL.glMatrixMode(GL.GL_PROJECTION)
        GL.glLoadMatrixd(np.ascontiguousarray(cam.projection_matrix.T))
        view = np.eye(4)
        view[:3, :3] = cam.rotation                       # positions are already eye-relative
        GL.glMatrixMode(GL.GL_MODELVIEW)
        GL.glLoadMatrixd(np.ascontiguousarray(view.T))

        if scene.num_lights > 8:
            raise SystemExit("fixed-function OpenGL has 8 lights")
        GL.glEnable(GL.GL_LIGHTING)
        GL.glLightModeli(GL.GL_LIGHT_MODEL_LOCAL_VIEWER, GL.GL_TRUE)
        GL.glLightModelfv(GL.GL_LIGHT_MODEL_AMBIENT, (*s.global_ambient, 1.0))
        for k in range(scene.num_lights):
            light = GL.GL_LIGHT0 + k
            GL.glEnable(light)
            kind = LightType(int(scene.light_type[k]))
            p = scene.light_position[k] - cam.eye
            d = scene.light_direction[k]
            GL.glLightfv(light, GL.GL_POSITION, (*(-d), 0.0) if kind == LightType.DIRECTIONAL else (*p, 1.0))
            for name, c in ((GL.GL_AMBIENT, scene.light_ambient[k]), (GL.GL_DIFFUSE, scene.light_diffuse[k]),
                            (GL.GL_SPECULAR, scene.light_specular[k])):
                GL.glLightfv(light, name, (*c, 1.0))
            c, lin, q = (float(x) for x in scene.light_attenuation[k])
            GL.glLightf(light, GL.GL_CONSTANT_ATTENUATION, c)
            GL.glLightf(light, GL.GL_LINEAR_ATTENUATION, lin)
            GL.glLightf(light, GL.GL_QUADRATIC_ATTENUATION, q)
            if kind == LightType.SPOT:
                GL.glLightfv(light, GL.GL_SPOT_DIRECTION, tuple(d))
                GL.glLightf(light, GL.GL_SPOT_CUTOFF, float(min(scene.light_spot_cutoff[k], 90)))
                GL.glLightf(light, GL.GL_SPOT_EXPONENT, float(min(scene.light_spot_exponent[k], 128)))
        if len(scene.mat_diffuse) != 1:
            raise SystemExit("the benchmark scene has one material")
        for name, c in ((GL.GL_AMBIENT, scene.mat_ambient[0]), (GL.GL_DIFFUSE, scene.mat_diffuse[0]),
                        (GL.GL_SPECULAR, scene.mat_specular[0]), (GL.GL_EMISSION, scene.mat_emissive[0])):
            GL.glMaterialfv(GL.GL_FRONT_AND_BACK, name, (*c, 1.0))
        GL.glMaterialf(GL.GL_FRONT_AND_BACK, GL.GL_SHININESS, float(min(scene.mat_shininess[0], 128)))
        GL.glEnable(GL.GL_NORMALIZE)
        GL.glShadeModel(GL.GL_SMOOTH)

        fog = s.fog
        GL.glEnable(GL.GL_FOG)
        GL.glFogi(GL.GL_FOG_MODE, GL.GL_EXP2)
        GL.glFogf(GL.GL_FOG_DENSITY, float(fog.density))
        GL.glFogfv(GL.GL_FOG_COLOR, (*fog.color, 1.0))
        GL.glHint(GL.GL_FOG_HINT, GL.GL_NICEST)
        GL.glEnable(GL.GL_CULL_FACE)
        GL.glCullFace(GL.GL_BACK)
        GL.glFrontFace(GL.GL_CCW)
        GL.glEnable(GL.GL_DEPTH_TEST)
        GL.glDepthFunc(GL.GL_LESS)
        GL.glClearColor(*s.background, 1.0)
        self.num_lights = scene.num_lights

    def use_per_pixel_program(self, on: bool):
        GL = self.GL
        if on and self.program is None:
            from OpenGL.GL import shaders
            self.program = shaders.compileProgram(
                shaders.compileShader(VERTEX_SHADER, GL.GL_VERTEX_SHADER),
                shaders.compileShader(FRAGMENT_SHADER % self.num_lights, GL.GL_FRAGMENT_SHADER))
        GL.glUseProgram(self.program if on else 0)

    def frame(self) -> np.ndarray:
        GL = self.GL
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        GL.glDrawElements(GL.GL_TRIANGLES, self.count, GL.GL_UNSIGNED_INT, None)
        data = GL.glReadPixels(0, 0, self.width, self.height, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE)
        return np.frombuffer(data, np.uint8).reshape(self.height, self.width, 4)[::-1]

    def covered(self) -> np.ndarray:
        GL = self.GL
        depth = GL.glReadPixels(0, 0, self.width, self.height, GL.GL_DEPTH_COMPONENT, GL.GL_FLOAT)
        return np.frombuffer(depth, np.float32).reshape(self.height, self.width)[::-1] < 1.0


def timed(fn, repeat: int):
    fn(), fn()                                         # warm-up
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def compare_scene(scene: SceneBuffers) -> SceneBuffers:
    """clshade's side of the comparison: the opengl light model, |z| fog per pixel, exact."""
    return scene.with_settings(light_model=LightModel.OPENGL).with_fog(
        distance=FogDistance.DEPTH, evaluation=FogEvaluation.PIXEL, table_size=0, tolerance=0.0)


ROUNDS = 3


def run(scene_path: Path, resolution, repeat: int, targets: dict, save: Path | None = None):
    w, h = resolution
    scene = compare_scene(usd.load(str(scene_path), resolution=(w, h)))
    print(f"\n== {scene_path.name} at {w}x{h}: {scene.num_triangles} triangles, {scene.num_lights} lights "
          f"{ {k: v for k, v in scene.light_counts_by_name().items() if v} }, fog {scene.settings.fog.mode.name.lower()}")
    gl = Llvmpipe(w, h)
    gl.load(scene)
    renderer = Renderer()
    print(f"peer:    {gl.renderer}, OpenGL {gl.version}")
    print(f"clshade: {renderer.device_info}")
    results = {}
    for mode, per_pixel, peer_name in ((ShadingMode.GOURAUD, False, "fixed-function"),
                                       (ShadingMode.PHONG, True, "GLSL per-pixel")):
        s = scene.with_shading(mode)
        gl.use_per_pixel_program(per_pixel)
        # ROUNDS rounds, the two renderers taking turns (each slows the other's first frames
        # after it: caches, and the cores' clocks); each figure is the median of its rounds' medians
        gl_times, cl_times = [], []
        for _ in range(ROUNDS):
            gl_s, gl_image = timed(gl.frame, repeat)
            gl_times.append(gl_s)
            cl_times.append(renderer.render(s, repeat=repeat).frame_median_s)
        gl_s, cl_s = statistics.median(gl_times), statistics.median(cl_times)
        gl_cov = gl.covered()
        frame = renderer.render(s, repeat=1, read_back=True)
        cl_cov = frame.vis_tri >= 0
        both = gl_cov & cl_cov
        diff = np.abs(gl_image[..., :3].astype(np.int16) - frame.image[..., :3].astype(np.int16))[both].max(axis=1)
        ratio = gl_s / cl_s
        target = targets[mode]
        verdict = "met" if ratio >= target else f"NOT met: {target / ratio:.2f}x short"
        print(f"{mode.name.lower():8s} llvmpipe {peer_name:15s} {gl_s * 1e3:8.1f} ms | clshade {cl_s * 1e3:8.1f} ms "
              f"(stages: {', '.join(f'{k} {v * 1e3:.0f}' for k, v in frame.stages.items())}) | "
              f"speed-up {ratio:5.2f}x (target {target:g}x: {verdict})")
        print(f"         agreement: coverage differs on {np.mean(gl_cov != cl_cov) * 100:.3f}% of pixels "
              f"({int(np.sum(gl_cov & ~cl_cov))} only llvmpipe, {int(np.sum(cl_cov & ~gl_cov))} only clshade); colour over "
              f"{int(both.sum())} pixels both cover: mean {diff.mean():.2f}, 99th percentile {np.percentile(diff, 99):.0f}, "
              f"max {diff.max()} steps; {np.mean(diff > 2) * 100:.2f}% of them more than 2 steps apart")
        results[mode] = (gl_s, cl_s)
        if save:
            from PIL import Image
            save.mkdir(parents=True, exist_ok=True)
            Image.fromarray(gl_image).save(save / f"llvmpipe_{mode.name.lower()}_{w}x{h}.png")
            Image.fromarray(frame.image).save(save / f"clshade_{mode.name.lower()}_{w}x{h}.png")
    return results


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--repeat", type=int, default=7)
    p.add_argument("--only", choices=("big", "small"))
    p.add_argument("--save", help="folder for both sides' images")
    a = p.parse_args()
    from make_benchmark_scene import build
    targets = {ShadingMode.PHONG: 3.0, ShadingMode.GOURAUD: 1.0}
    save = Path(a.save) if a.save else None
    if a.only != "small":
        big = HERE / "out" / "benchmark.usdc"
        if not big.exists():
            build(big)
        run(big, (1920, 1080), a.repeat, targets, save)
    if a.only != "big":
        small = HERE / "out" / "benchmark_small.usdc"
        if not small.exists():
            build(small, spheres=64, rings=18)
        run(small, (640, 480), a.repeat, targets, save)


if __name__ == "__main__":
    main()
