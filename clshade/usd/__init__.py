"""USD -> SceneBuffers (docs/spec.md §5). Every pxr call of the loader is in this package.

    scene = load("scene.usda", resolution=(1280, 720))

Meshes are flattened into world space, fan-triangulated and split into vertices wherever a
normal, colour or material differs; lights and materials map onto the lecture's parameters
as docs/spec.md §5 says, `clshade:` attributes overriding them exactly. Bad input raises
SceneError naming the file, the prim and the attribute.

    reader.py         the stage, its settings and checked attribute reads
    precheck.py       what USD cannot be asked (deep nesting, huge clip templates), refused first
    loader.py         the whole stage -> SceneBuffers
    mesh.py, world.py, gprims.py, instancer.py    meshes, implicit surfaces, point instancers
    lights.py         UsdLux lights             camera.py    cameras and usdview's framing
    materials.py, mtlx.py, sources.py, texture_slots.py, images.py
                      UsdShade materials, MaterialX, the inputs' sources, textured slots, images
    preview_layer.py  the preview's view written as a USD camera layer
"""

from .camera import default_camera
from .loader import load
from .reader import open_stage

__all__ = ["default_camera", "load", "open_stage"]
