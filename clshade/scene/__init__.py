"""The scene wing: SceneBuffers, the one boundary between USD and OpenCL, and its host maths.

Everything a renderer needs is a flat numpy array (or a plain scalar) in frozen dataclasses; no
``pxr`` object and no OpenCL object ever enters this package, so tests build scenes by hand
(``generate.make_scene``) and the float64 reference reads the same buffers as the kernels.

    enums.py      the enums (their values are the kernels' #defines)
    camera.py     Camera, look_at, perspective_matrix
    model.py      Light and Material as the lecture defines them, packed into flat arrays
    buffers.py    Fog, Settings, SceneBuffers
    textures.py   images, mip chains and the bindings of textured inputs
    fogtables.py  fog tables, their sizes and error bounds, fog fitted to a scene
    lights.py     each light's reach (light culling) and the exposure scale
    materials.py  Storm's UsdPreviewSurface mapping onto the lecture's material
    clip.py       the camera's clipping planes applied to geometry
    limits.py     what a scene may need of the machine's memory, estimated before it is made
    rows.py       the distinct rows of a table (vertices split by normal, colour, st, material)
    samples.py    the coverage samples' pattern (anti-aliasing)
    generate.py   scenes from plain lists, and the generated test scenes
"""

from .buffers import HEADLIGHT, MAX_PIXELS, MAX_SIDE, Fog, SceneBuffers, Settings, check_resolution
from .camera import Camera, look_at, make_camera, perspective_matrix
from .enums import (CullStyle, Display, FogDistance, FogEvaluation, FogMode, LightModel, LightType, Projection,
                    ShadingMode, Transparency, cull_style_from_name, enum_from_name)
from .model import F32_MAX, Light, Material, light_arrays, material_arrays

__all__ = ["HEADLIGHT", "MAX_PIXELS", "MAX_SIDE", "Fog", "SceneBuffers", "Settings", "check_resolution",
           "Camera", "look_at", "make_camera", "perspective_matrix", "CullStyle", "Display", "FogDistance",
           "FogEvaluation", "FogMode", "LightModel", "LightType", "Projection", "ShadingMode", "Transparency",
           "cull_style_from_name", "enum_from_name", "F32_MAX", "Light", "Material", "light_arrays",
           "material_arrays"]
