"""What a scene needs, and the -D defines that build the kernels for exactly that.

``features_of(scene)`` looks at the flattened scene and returns a FeatureSet; ``defines(fs)``
turns it into the kernels' defines. In a specialised build every define is a literal, so a
term the scene does not use is folded away at compile time and light loops have compile-time
trip counts. ``features_of(scene, specialize=False)`` gives the generic build: every term
compiled in, counts and modes read at run time from the kernel argument ``rt``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..scene.fogtables import resolved_table_size
from ..scene.lights import light_ranges
from ..scene.textures import TextureFilter, TextureSlot
from ..scene import (Display, FogEvaluation, FogMode, LightModel, LightType, Projection, SceneBuffers,
                    ShadingMode, Transparency)

TILE = 16  # rasterizer tile edge in pixels (work-group of TILE x TILE)

# The runtime vector `rt` of the generic build (cl/defs.h RT_*): the light counts by type in
# its first RT_LIGHT_TYPES fields, then these, in order.
RT_LIGHT_TYPES = 8
RT_FIELDS = ("light_model", "fog_mode", "fog_distance", "fog_evaluation", "fog_table", "projection", "display",
             "texture_filter")

# Every stage, by its kernels' file (cl/<stage>.cl)
STAGES = ("transform", "clear", "setup", "bin", "raster", "cutout", "light", "fog", "light_tiles", "shade",
          "clusters", "aov")


@dataclass(frozen=True)
class FeatureSet:
    light_counts: tuple                        # lights of each LightType, indexed by it
    attenuation: bool
    light_ambient: bool
    specular: bool
    emission: bool
    global_ambient: bool
    vertex_color: bool
    two_sided: bool
    shading_modes: frozenset
    light_model: LightModel
    fog_mode: FogMode
    fog_distance: int
    fog_evaluation: int
    fog_table_size: int                        # the fog table's size (fogtables.resolved_table_size), 0 = exact
    projection: Projection
    exposure: bool
    display: Display
    double: bool
    specialized: bool = True
    light_ranges: bool = False                 # light culling: some light has a finite range
    light_tiles: bool = False                  # and per-tile light lists for Phong (light_tiles.cl)
    cluster_cull: bool = False                 # back faces culled by cluster before setup (clusters.py)
    texture_slots: frozenset = frozenset()     # TextureSlot values that a texture feeds
    texture_filter: int = 0                    # TextureFilter, 0 = no textures
    shininess_int: int = 0                     # the integer exponent every material shares, 0 = none
    shininess_set: tuple = ()                  # else the materials' 2-4 integer exponents, each compiled
    spot_exponent_int: int = 0                 # the one every spot light shares, 0 = none
    dome: bool = False                         # textured dome lights: diffuse light by normal (scene/dome.py)
    samples: int = 1                           # coverage samples per pixel (scene/samples.py)
    blend: bool = False                        # translucent triangles, composited in depth order
    layers: int = 0                            # translucent layers kept (0: every one, up to MAX_LAYERS)
    cut_textures: bool = True                  # some textured opacity has a threshold (a cut-out)

    @property
    def num_lights(self) -> int:
        return sum(self.light_counts)

    @property
    def fog_table(self) -> bool:
        """Fog is looked up in a table (of fog_table_size >= 2 entries) rather than evaluated."""
        return self.fog_table_size >= 2

    @property
    def textures(self) -> bool:
        return bool(self.texture_slots) and self.texture_filter > 0

    @property
    def cutouts(self) -> bool:
        """Opacity cut-outs: the visibility is peeled where a cut-out pixel won (renderer.py)."""
        return not self.specialized or (self.textures and TextureSlot.OPACITY in self.texture_slots
                                        and self.cut_textures)

    @property
    def modulate(self) -> bool:
        """Gouraud and flat shading keep E + S and A apart for a textured diffuse colour."""
        diffuse = TextureSlot.DIFFUSE in self.texture_slots if self.specialized else True
        return (self.textures or not self.specialized) and diffuse and bool(
            self.shading_modes & {ShadingMode.GOURAUD, ShadingMode.FLAT} or not self.specialized)

    @property
    def mask_words(self) -> int:
        """32-bit words of a tile's light list (light_tiles.cl): a bit for every light."""
        return max(1, -(-self.num_lights // 32))

    # --- which stages and buffers the frame needs --------------------------------------------
    @property
    def needs_vertex_lighting(self) -> bool:
        return ShadingMode.GOURAUD in self.shading_modes

    @property
    def needs_face_lighting(self) -> bool:
        return ShadingMode.FLAT in self.shading_modes

    @property
    def needs_normals(self) -> bool:
        return bool(self.shading_modes & {ShadingMode.GOURAUD, ShadingMode.PHONG})

    @property
    def needs_clip_positions(self) -> bool:
        """The vertices' clip-space positions are kept (the define KEEP_CLIP of transform.cl,
        and the buffer stages.transform allocates): the texture lookups' st derivatives read them."""
        return self.textures or self.cutouts

    @property
    def needs_vertex_fog(self) -> bool:
        return self.fog_mode != FogMode.NONE and self.fog_evaluation == FogEvaluation.VERTEX

    @property
    def needs_fog_table(self) -> bool:
        return self.fog_mode != FogMode.NONE and self.fog_table

    @property
    def mixed_shading(self) -> bool:
        return len(self.shading_modes) > 1

    def describe(self) -> dict:
        """Features compiled in and left out, for `clshade info` and the timings JSON."""
        flags = {"attenuation": self.attenuation, "light_ambient": self.light_ambient,
                 "specular": self.specular, "emission": self.emission,
                 "global_ambient": self.global_ambient, "vertex_color": self.vertex_color,
                 "two_sided": self.two_sided, "fog_table": self.needs_fog_table,
                 "vertex_fog": self.needs_vertex_fog, "fog": self.fog_mode != FogMode.NONE,
                 "exposure": self.exposure, "textures": self.textures, "light_culling": self.light_ranges,
                 "dome": self.dome, "samples": self.samples > 1, "blending": self.blend,
                 "cluster_culling": self.cluster_cull}
        for slot in TextureSlot:
            flags[f"texture_{slot.name.lower()}"] = self.textures and slot in self.texture_slots
        for m in ShadingMode:
            flags[f"shading_{m.name.lower()}"] = m in self.shading_modes
        for t in LightType:
            flags[f"{t.name.lower()}_lights"] = self.light_counts[t] > 0
        return {
            "specialized": self.specialized,
            "precision": "double" if self.double else "single",
            "lights": {t.name.lower(): self.light_counts[t] for t in LightType},
            "light_model": self.light_model.name.lower(),
            "fog": {"mode": self.fog_mode.name.lower(),
                    "distance": ["depth", "radial"][int(self.fog_distance)],
                    "evaluation": ["pixel", "vertex"][int(self.fog_evaluation)],
                    "table": self.fog_table},
            "texture_filter": TextureFilter(self.texture_filter).name.lower() if self.textures else "none",
            "samples": self.samples,
            "transparency": ("none" if not self.blend else f"layers={self.layers}" if self.layers else "exact"),
            "exponents": {"shininess": self.shininess_int or list(self.shininess_set) or "per material",
                          "spot": self.spot_exponent_int or "per light"},
            "compiled_in": sorted(k for k, v in flags.items() if v or not self.specialized),
            "left_out": sorted(k for k, v in flags.items() if not v and self.specialized),
        }


def shared_int_exponent(values) -> int:
    """The exponent that every value is, where that is an integer in [1, 128] (the kernels'
    int_exponent, lanes_math.h), else 0: then the kernels read each value at run time."""
    v = np.unique(np.asarray(values, np.float64))
    return int(v[0]) if len(v) == 1 and 1 <= v[0] <= 128 and v[0] == np.rint(v[0]) else 0


MAX_SHININESS_SET = 4        # cl/lighting.h SHININESS_SET_0 .. _3


def int_exponent_set(values) -> tuple:
    """The distinct values, sorted, where there are 2 to MAX_SHININESS_SET of them and each is
    an integer in [1, 128]; else (): one value is shared_int_exponent's, more take the run-time
    path."""
    v = np.unique(np.asarray(values, np.float64))
    ok = 2 <= len(v) <= MAX_SHININESS_SET and bool(np.all((v >= 1) & (v <= 128) & (v == np.rint(v))))
    return tuple(int(x) for x in v) if ok else ()


def features_of(scene: SceneBuffers, precision: str = "single", specialize: bool = True) -> FeatureSet:
    s = scene.settings
    positional = scene.light_type != LightType.DIRECTIONAL
    atten = scene.light_attenuation[positional]
    used = np.unique(scene.tri_material) if scene.num_triangles else np.zeros(0, np.int64)

    def any_nonzero(a) -> bool:
        return bool(len(a) and np.any(a != 0))

    vertex_color = bool(np.any(scene.mat_vertex_color[used])) and len(scene.colors) > 0
    slots = scene.textures.slots_used(used) if scene.textures is not None and len(scene.uv) else frozenset()
    mat_ambient = any_nonzero(scene.mat_ambient[used]) or vertex_color or TextureSlot.DIFFUSE in slots
    fog = s.fog
    modes = frozenset(ShadingMode(int(m)) for m in np.unique(scene.tri_shading))
    culled = bool(s.light_cull and np.isfinite(light_ranges(scene)).any())
    lit = np.union1d(used, scene.vertex_material) if ShadingMode.GOURAUD in modes else used
    textured_shininess = TextureSlot.SHININESS in slots
    shininess = 0 if textured_shininess else shared_int_exponent(scene.mat_shininess[lit])
    shininess_set = () if textured_shininess else int_exponent_set(scene.mat_shininess[lit])
    blend = bool(scene.translucent_triangles().any())
    textured_opacity = TextureSlot.OPACITY in slots
    cut_textures = textured_opacity and bool((~scene.textures.blended_materials()[used]
                                              & (scene.textures.mat_slots[used, TextureSlot.OPACITY] >= 0)).any())
    samples = int(s.samples)
    return FeatureSet(
        light_counts=scene.light_counts(),
        attenuation=bool(len(atten) and np.any(atten != np.array([1, 0, 0], np.float32))),
        light_ambient=any_nonzero(scene.light_ambient) and mat_ambient,
        specular=(any_nonzero(scene.mat_specular[used]) or TextureSlot.SPECULAR in slots)
        and any_nonzero(scene.light_specular),
        emission=any_nonzero(scene.mat_emissive[used]) or TextureSlot.EMISSIVE in slots,
        global_ambient=any(c != 0 for c in s.global_ambient) and mat_ambient,
        vertex_color=vertex_color,
        two_sided=bool(np.any(scene.tri_double_sided)),
        shading_modes=modes,
        light_model=LightModel(s.light_model),
        fog_mode=FogMode(fog.mode), fog_distance=int(fog.distance),
        fog_evaluation=int(fog.evaluation),
        fog_table_size=resolved_table_size(scene.camera, fog),
        projection=Projection(scene.camera.projection),
        exposure=float(s.exposure) != 0.0, display=Display(s.display),
        double=precision == "double", specialized=specialize,
        texture_slots=slots, texture_filter=int(s.texture_filter) if slots else 0,
        light_ranges=culled,
        dome=bool(scene.domes) and mat_ambient,
        shininess_int=shininess if specialize else 0,
        shininess_set=shininess_set if specialize else (),
        spot_exponent_int=shared_int_exponent(scene.light_spot_exponent[scene.light_type == LightType.SPOT])
        if specialize else 0,
        samples=samples, blend=blend, cut_textures=cut_textures,
        layers=int(s.transparency_layers) if blend and s.transparency == Transparency.LAYERS else 0,
        # the tiles' depth ranges come from one opaque plane: only where that is every surface
        light_tiles=culled and specialize and ShadingMode.PHONG in modes and samples == 1 and not blend
        and scene.camera.projection == Projection.PERSPECTIVE and os.environ.get("CLSHADE_LIGHT_TILES", "1") != "0",
        cluster_cull=specialize and scene.camera.projection == Projection.PERSPECTIVE
        and not bool(np.all(scene.tri_double_sided)) and os.environ.get("CLSHADE_CLUSTER_CULL", "1") != "0",
    )


def runtime_vector(fs: FeatureSet) -> np.ndarray:
    """The int16 kernel argument `rt`: counts and modes, read by the generic build only."""
    rt = np.zeros(16, np.int32)
    rt[:len(fs.light_counts)] = fs.light_counts
    rt[RT_LIGHT_TYPES:RT_LIGHT_TYPES + len(RT_FIELDS)] = [int(getattr(fs, name)) for name in RT_FIELDS]
    return rt


def light_defines(fs: FeatureSet) -> dict:
    """NUM_LIGHTS_<t> and FIRST_LIGHT_<t> of each light type t (cl/defs.h LIGHT_COUNT and
    LIGHT_FIRST): literals in a specialised build, the run-time vector's fields in the generic one."""
    d = {}
    for t in LightType:
        if fs.specialized:
            d[f"NUM_LIGHTS_{int(t)}"] = str(fs.light_counts[t])
            d[f"FIRST_LIGHT_{int(t)}"] = str(sum(fs.light_counts[:t]))
        else:
            d[f"NUM_LIGHTS_{int(t)}"] = f"rt.s{int(t):x}"
            d[f"FIRST_LIGHT_{int(t)}"] = "(" + "+".join(["0"] + [f"rt.s{u:x}" for u in range(int(t))]) + ")"   # no spaces in an option
    return d


def defines(fs: FeatureSet) -> dict:
    """All -D defines of the shading stages (light, fog, shade)."""
    b = lambda x: "1" if x else "0"  # noqa: E731
    d = {"TILE": str(TILE), **light_defines(fs)}
    if fs.double:
        d["CLS_DOUBLE"] = "1"
    if fs.samples > 1:              # left out at one sample: today's build, no sample loop
        d["SAMPLES"] = str(fs.samples)
    if fs.blend:                    # left out without translucency: no blending code
        d["BLEND"] = "1"
    if fs.specialized:
        d.update({
            "HAS_ATTENUATION": b(fs.attenuation), "HAS_LIGHT_AMBIENT": b(fs.light_ambient),
            "HAS_SPECULAR": b(fs.specular), "HAS_EMISSION": b(fs.emission),
            "HAS_GLOBAL_AMBIENT": b(fs.global_ambient), "VERTEX_COLOR": b(fs.vertex_color),
            "TWO_SIDED": b(fs.two_sided),
            "HAS_FLAT": b(ShadingMode.FLAT in fs.shading_modes),
            "HAS_GOURAUD": b(ShadingMode.GOURAUD in fs.shading_modes),
            "HAS_PHONG": b(ShadingMode.PHONG in fs.shading_modes),
            "LIGHT_MODEL": str(int(fs.light_model)), "FOG_MODE": str(int(fs.fog_mode)),
            "FOG_DISTANCE": str(fs.fog_distance), "FOG_EVALUATION": str(fs.fog_evaluation),
            "FOG_TABLE": b(fs.fog_table), "PROJECTION": str(int(fs.projection)),
            "HAS_EXPOSURE": b(fs.exposure), "DISPLAY": str(int(fs.display)),
        })
        d["CUTOUT"] = b(fs.cutouts)
        d["HAS_LIGHT_RANGE"] = b(fs.light_ranges)
        d["LIGHT_TILES"] = b(fs.light_tiles)
        d["CLUSTER_CULL"] = b(fs.cluster_cull)
        d["HAS_DOME"] = b(fs.dome)
        d["MASK_WORDS"] = str(fs.mask_words)
        d["SHININESS_INT"] = str(fs.shininess_int)
        for k, e in enumerate(fs.shininess_set):
            d[f"SHININESS_SET_{k}"] = str(e)
        d["SPOT_EXPONENT_INT"] = str(fs.spot_exponent_int)
        if fs.textures:
            d.update({"HAS_TEXTURES": "1", "TEX_FILTER": str(fs.texture_filter)})
            d.update({f"TEX_{slot.name}": b(slot in fs.texture_slots) for slot in TextureSlot})
    else:
        d.update({k: "1" for k in ("HAS_ATTENUATION", "HAS_LIGHT_AMBIENT", "HAS_SPECULAR",
                                   "HAS_EMISSION", "HAS_GLOBAL_AMBIENT", "VERTEX_COLOR",
                                   "TWO_SIDED", "HAS_FLAT", "HAS_GOURAUD", "HAS_PHONG", "HAS_EXPOSURE",
                                   "HAS_TEXTURES", "CUTOUT", "HAS_DOME")})
        d.update({f"TEX_{slot.name}": "1" for slot in TextureSlot})
        d.update({"LIGHT_MODEL": "rt.RT_LIGHT_MODEL",
                  "FOG_MODE": "rt.RT_FOG_MODE", "FOG_DISTANCE": "rt.RT_FOG_DISTANCE",
                  "FOG_EVALUATION": "rt.RT_FOG_EVALUATION", "FOG_TABLE": "rt.RT_FOG_TABLE",
                  "PROJECTION": "rt.RT_PROJECTION", "DISPLAY": "rt.RT_DISPLAY",
                  "TEX_FILTER": "rt.RT_TEXTURE_FILTER"})
    d["KEEP_CLIP"] = b(fs.needs_clip_positions)
    return d


# Which defines each stage reads: a stage is rebuilt only when one of its own changes.
GEOMETRY_DEFINES = ("TILE", "CLS_DOUBLE", "PROJECTION", "TWO_SIDED", "CUTOUT")
STAGE_DEFINES = {
    "transform": ("CLS_DOUBLE", "PROJECTION", "KEEP_CLIP"),
    "clear": (),
    "setup": GEOMETRY_DEFINES + ("CLUSTER_CULL", "BLEND", "SAMPLES"),
    "bin": ("TILE",),
    "raster": ("TILE", "CLS_DOUBLE", "PROJECTION", "CUTOUT", "BLEND", "SAMPLES"),
    "light_tiles": ("TILE", "CLS_DOUBLE", "MASK_WORDS"),
    "clusters": ("CLS_DOUBLE", "TWO_SIDED"),
    "aov": ("CLS_DOUBLE", "PROJECTION"),
}

# Defines of the frame rather than the scene, read by these stages only (the fog stage, which
# takes every other define, is not rebuilt for another sample count). The lighting stage takes
# them with the shading stage, with which it is built as one program (programs.py PROGRAMS).
FRAME_DEFINES = {"SAMPLES": ("setup", "raster", "light", "shade"), "BLEND": ("setup", "raster", "light", "shade")}


# The stages that compute colours flush denormal floats to zero (docs/NOTES.md): a term
# under FLT_MIN (1.2e-38) adds nothing to an image, and on x86 every operation that makes or
# reads one takes a microcode assist of about a hundred cycles (a specular power b^32 of a
# small b, a far light's attenuation, dense fog). Coverage stages keep IEEE gradual underflow.
FLUSH_DENORMALS = frozenset({"light", "shade", "fog", "light_tiles"})


def stage_options(fs: FeatureSet, stage: str) -> tuple:
    """Compiler options for one stage, sorted, as a hashable cache key part."""
    d = defines(fs)
    keep = STAGE_DEFINES.get(stage)
    if keep is not None:
        d = {k: v for k, v in d.items() if k in keep}
    for name, readers in FRAME_DEFINES.items():
        if stage not in readers:
            d.pop(name, None)
    flush = ("-cl-denorms-are-zero",) if stage in FLUSH_DENORMALS else ()
    return tuple(f"-D{k}={v}" for k, v in sorted(d.items())) + flush
