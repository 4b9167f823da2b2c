"""USD -> SceneBuffers (SPEC section 5). Every pxr call of the loader is in this package.

    scene = load("scene.usda", resolution=(1280, 720))

Meshes are flattened into world space, fan-triangulated and split into vertices wherever a
normal, colour or material differs; lights and materials map onto the lecture's parameters
as SPEC section 5 says, `clshade:` attributes overriding them exactly. Bad input raises
SceneError naming the file, the prim and the attribute.

reader.py (stage, settings, checked attributes), materials.py, mesh.py, lights.py, camera.py,
loader.py (the whole stage). The preview's USD writing is clshade/preview_usd.py.
"""

from .camera import default_camera
from .loader import load
from .reader import open_stage

__all__ = ["default_camera", "load", "open_stage"]
