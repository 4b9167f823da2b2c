"""The records the host packs for the kernels, field by field: offsets in reals.

They mirror cl/defs.h (LIGHT_*, MAT_*, FOG_*, PARAM_*); tests/opencl/test_defs_mirror.py checks that
the two agree. ``pack.py`` packs SceneBuffers into them.
"""

from __future__ import annotations

from ..scene.textures import BindingRecord


class LightRecord:
    """One light; lights are stored directional, then point, then spot."""
    POSITION = 0           # 3: relative to the eye
    DIRECTION = 3          # 3: unit, where the light shines
    AMBIENT = 6
    DIFFUSE = 9
    SPECULAR = 12
    ATTENUATION = 15       # 3: constant, linear, quadratic
    SPOT_TMAX = 18         # 1 - cos(cutoff) = 2 sin^2(cutoff / 2)
    SPOT_EXPONENT = 19
    RANGE2 = 20            # r^2 beyond which the light adds under half a step (light culling)
    STRIDE = 21


class LightBounds:
    """The lights' culling bounds as structure of arrays for the light tiles (light_tiles.cl):
    row r holds field r of every light, padded to a multiple of the lanes (pack.py)."""
    X = 0                  # position relative to the eye
    Y = 1
    Z = 2
    RANGE2 = 3             # as LightRecord's; -1: never kept (directional lights, padding)
    SPOT_TMAX = 4          # as LightRecord's; 1 (a cone of 90 degrees): not a spot light
    DIR_X = 5              # the spot light's direction
    DIR_Y = 6
    DIR_Z = 7
    ROWS = 8


class MaterialRecord:
    AMBIENT = 0
    DIFFUSE = 3
    SPECULAR = 6
    EMISSIVE = 9
    SHININESS = 12
    VERTEX_COLOR = 13      # 1: ambient and diffuse come from the vertex colours
    OPACITY = 14           # alpha of a blended surface (1: opaque)
    STRIDE = 16


class FogRecord:
    COLOR = 0
    START = 3
    END = 4
    DENSITY = 5
    TABLE_Z0 = 6           # the table's samples span [z0, z1]
    TABLE_Z1 = 7
    LINEAR_SCALE = 8       # 1 / (end - start), 0 for the step start = end
    STRIDE = 9


class FrameParams:
    GLOBAL_AMBIENT = 0
    FORWARD = 3
    BACKGROUND = 6
    EXPOSURE = 9
    # the ray through the centre of the pixel at offset (u, v) = (x - (W - 1) / 2, y - (H - 1) / 2)
    # from the image centre, eye-relative: origin O + u O_DU + v O_DV and direction
    # D + u D_DU + v D_DV (any length); perspective: origin 0 (pack.py pixel_rays)
    RAY_ORIGIN = 10        # 3 each
    RAY_ORIGIN_DU = 13
    RAY_ORIGIN_DV = 16
    RAY_DIRECTION = 19
    RAY_DIRECTION_DU = 22
    RAY_DIRECTION_DV = 25
    DOME = 28              # 27: the textured domes' E(n) / pi polynomial (scene/dome.py), 3 k + c
    STRIDE = 55


class ClusterRecord:
    """CLUSTER consecutive triangles (clusters.py), eye-relative, in float32 in every build."""
    CENTER = 0             # 3: of the corners' bounding sphere
    RADIUS = 3
    AXIS = 4               # 3: unit, of the cone of the triangles' normals
    SIN = 7                # sin of its half-angle plus the margin; >= 1: never culled
    STRIDE = 8


# the kernels' prefix of each record's defines
PREFIXES = {LightRecord: "LIGHT_", MaterialRecord: "MAT_", FogRecord: "FOG_", FrameParams: "PARAM_",
            BindingRecord: "BIND_", ClusterRecord: "CLUSTER_", LightBounds: "BOUND_"}


def fields(record: type) -> dict:
    return {k: v for k, v in vars(record).items() if k.isupper()}
