/* transform.cl: vertex positions to clip space, and to the window positions setup rasterizes.
 *
 * kernel transform (one work-item per LANES consecutive vertices)
 *   pos       (V*4)  real     in   vertex positions relative to the eye, world axes (rows of 4)
 *   clip      (V)    float4   out  with KEEP_CLIP: clip-space positions (OpenGL clip volume)
 *   window    (V)    int4     out  (X, Y, key bits, outcode): snapped window positions, depth keys
 *                                  and outcodes (raster.h window_vertices), once a vertex here
 *                                  rather than once a corner in setup
 *   view_proj float16         in   row-major 4x4: projection * rotation (eye-relative world -> clip)
 *   nv, width, height  int    in   V and the image's size
 *   rt        int16           in   runtime modes of the generic build (PROJECTION)
 */
#include "common.h"

/* Coverage is exact and the same on every device: no a * b + c is contracted into one rounding
 * here (clshade/reference/raster.py repeats this arithmetic and gets the same pixels). */
#pragma OPENCL FP_CONTRACT OFF

/* The clip-space positions are written only where a stage reads them: the texture lookups' st
 * derivatives (shade.cl, cutout.cl; the host decides: opencl/features.py needs_clip_positions).
 * Setup reads the window records, and computes a clipped triangle's corners anew (raster.h
 * clip_position). */
#ifndef KEEP_CLIP
#define KEEP_CLIP 0
#endif

kernel void transform(global const real *pos, global float4 *clip, global int4 *window, const float16 view_proj,
                      const int nv, const int width, const int height, const int16 rt, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    const float16 m = view_proj;
    int first = GLOBAL_ID * LANES;
    if (first >= nv) return;
    vec3v p = gather3_rows(pos, lane_index(first, nv), 4, 0);
    floatv x = CONVERT(float, p.x), y = CONVERT(float, p.y), z = CONVERT(float, p.z);
    floatv cx = VIEW_PROJ_ROW(m, s0, s1, s2, s3, x, y, z), cy = VIEW_PROJ_ROW(m, s4, s5, s6, s7, x, y, z);
    floatv cz = VIEW_PROJ_ROW(m, s8, s9, sa, sb, x, y, z), cw = VIEW_PROJ_ROW(m, sc, sd, se, sf, x, y, z);
    intv X, Y, key_bits, outcode;
    window_vertices(cx, cy, cz, cw, width, height, PROJECTION, &X, &Y, &key_bits, &outcode);
#define STORE_LANE(k)                                                                                \
    if (first + 0x##k < nv) {                                                                        \
        window[first + 0x##k] = (int4)(LANE(X, k), LANE(Y, k), LANE(key_bits, k), LANE(outcode, k)); \
        if (KEEP_CLIP) clip[first + 0x##k] = (float4)(LANE(cx, k), LANE(cy, k), LANE(cz, k), LANE(cw, k)); \
    }
    EACH_LANE(STORE_LANE)
#undef STORE_LANE
}
