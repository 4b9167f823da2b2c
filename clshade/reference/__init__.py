"""The reference wing: the same mathematics as the kernels in float64 NumPy, written for reading.

It reads SceneBuffers and shares nothing with clshade.opencl: the parity tests hold the two
together (tests/opencl/test_lighting_parity.py and the others), `clshade report` measures every
approximation against it, and the probe checks each vector width with it.

    shading.py   the lighting equation, fog, the display transform, and a frame shaded from a
                 visibility buffer (shade_visibility) or rendered whole (render)
    raster.py    the kernels' fixed-point rasterizer, step for step (the coverage they must give)
    texture.py   texture sampling, and the footprint means that the report's exact image uses
    naive.py     the textbook formulation in float32, for comparison (`clshade check`)
"""

from .aov import aovs
from .raster import rasterize
from .shading import display, fog_factor, fog_table_lookup, lighting, render, shade_visibility

__all__ = ["aovs", "rasterize", "display", "fog_factor", "fog_table_lookup", "lighting", "render", "shade_visibility"]
