/* transform.cl: vertex positions to clip space.
 *
 * kernel transform
 *   pos   (V*3)  real    in   vertex positions relative to the eye, world axes
 *   clip  (V)    float4  out  clip-space positions (OpenGL clip volume)
 *   m     float16        in   row-major 4x4: projection * rotation (eye-relative world -> clip)
 *   nv    int            in   V
 */
#include "common.h"

kernel void transform(global const real *pos, global float4 *clip, const float16 m, const int nv)
{
    int i = get_global_id(0);
    if (i >= nv) return;
    float3 p = convert_float3(vload3(i, pos));
    clip[i] = (float4)(dot(m.s012, p) + m.s3,
                       dot(m.s456, p) + m.s7,
                       dot(m.s89a, p) + m.sb,
                       dot(m.scde, p) + m.sf);
}
