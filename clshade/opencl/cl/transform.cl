/* transform.cl: vertex positions to clip space.
 *
 * kernel transform
 *   pos   (V*4)  real    in   vertex positions relative to the eye, world axes (rows of 4)
 *   clip  (V)    float4  out  clip-space positions (OpenGL clip volume)
 *   view_proj float16        in   row-major 4x4: projection * rotation (eye-relative world -> clip)
 *   nv    int            in   V
 */
#include "common.h"

/* Coverage is exact and the same on every device: no a * b + c is contracted into one rounding
 * here (clshade/reference/raster.py repeats this arithmetic and gets the same pixels). */
#pragma OPENCL FP_CONTRACT OFF

kernel void transform(global const real *pos, global float4 *clip, const float16 view_proj, const int nv)
{
    const float16 m = view_proj;
    int i = get_global_id(0);
    if (i >= nv) return;
    float x = (float)pos[4 * i], y = (float)pos[4 * i + 1], z = (float)pos[4 * i + 2];
    clip[i] = (float4)(m.s0 * x + m.s1 * y + m.s2 * z + m.s3,
                       m.s4 * x + m.s5 * y + m.s6 * z + m.s7,
                       m.s8 * x + m.s9 * y + m.sa * z + m.sb,
                       m.sc * x + m.sd * y + m.se * z + m.sf);
}
