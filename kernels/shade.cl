/* shade.cl: one colour per pixel from the visibility buffer.
 *
 * kernel shade (one work-item per pixel)
 *   vis_tri      (P)      int    in   nearest triangle, -1 = background
 *   vis_bary     (P)      real2  in   barycentrics (b1, b2) in that triangle
 *   tris         (T*3)    int    in
 *   pos          (V*3)    real   in   eye-relative positions
 *   nrm          (V*3)    real   in   normals (read only by Phong)
 *   colors       (V*3)    real   in   per-vertex colours (read only with VERTEX_COLOR)
 *   tri_material (T)      int    in   (read only by Phong)
 *   tri_shading  (T)      uchar  in   (read only when the scene mixes shading modes)
 *   materials, lights, params        real  in   as in light.cl
 *   vcolor       (V*3 or V*6) real in  Gouraud vertex colours (front, back)
 *   fcolor       (T*3)    real   in   flat face colours
 *   fog          (FOG_PARAMS) real in
 *   fog_tab      (N)      real   in   fog table (FOG_TABLE), N = fog_n
 *   vfog         (V)      real   in   per-vertex fog factors (FOG_VERTEX)
 *   color        (P)      real4  out  final colour in [0, 1], alpha 1
 *   npix         int
 *   rt           int16
 */
#include "common.h"

#define N_MODES (HAS_FLAT + HAS_GOURAUD + HAS_PHONG)

kernel void shade(global const int *vis_tri, global const real2 *vis_bary,
                  global const int *tris, global const real *pos, global const real *nrm,
                  global const real *colors, global const int *tri_material,
                  global const uchar *tri_shading, global const real *materials,
                  global const real *lights, global const real *params,
                  global const real *vcolor, global const real *fcolor,
                  global const real *fog, global const real *fog_tab, const int fog_n,
                  global const real *vfog, global real4 *color, const int npix, const int16 rt)
{
    int pix = get_global_id(0);
    if (pix >= npix) return;
    int t = vis_tri[pix];
    if (t < 0) {
        color[pix] = (real4)(LOAD3(PARAM_BACKGROUND, params), 1);
        return;
    }
    real3 forward = LOAD3(PARAM_FORWARD, params);
    real2 b12 = vis_bary[pix];
    real b0 = 1 - b12.x - b12.y, b1 = b12.x, b2 = b12.y;
    int i0 = tris[3 * t], i1 = tris[3 * t + 1], i2 = tris[3 * t + 2];
    real3 p0 = LOAD3(i0, pos), p1 = LOAD3(i1, pos), p2 = LOAD3(i2, pos);
    real3 p = b0 * p0 + b1 * p1 + b2 * p2;               /* interpolated eye-relative position */
    real side = 1;                                       /* -1 on the back of a two-sided face */
#if TWO_SIDED
    side = facing(cross3(p1 - p0, p2 - p0), p0, forward, PROJECTION);
#endif

#if N_MODES == 1
    const int mode = HAS_FLAT ? SHADING_FLAT : HAS_GOURAUD ? SHADING_GOURAUD : SHADING_PHONG;
#else
    int mode = tri_shading[t];
#endif
    real3 c = (real3)(0);
#if HAS_PHONG
    if (mode == SHADING_PHONG) {
        real3 v = view_vector(p, forward);
        real3 n_interp = b0 * LOAD3(i0, nrm) + b1 * LOAD3(i1, nrm) + b2 * LOAD3(i2, nrm);
        real3 n = safe_normalize(side * n_interp, v);   /* renormalised, turned to the viewer */
        real3 col = (real3)(0);
#if VERTEX_COLOR
        col = b0 * LOAD3(i0, colors) + b1 * LOAD3(i1, colors) + b2 * LOAD3(i2, colors);
#endif
        Material m = load_material(materials, tri_material[t], col);
        c = lighting(p, n, v, m, lights, LOAD3(PARAM_GLOBAL_AMBIENT, params),
                     NUM_DIRECTIONAL, NUM_POINT, NUM_SPOT, LIGHT_MODEL);
    }
#endif
#if HAS_GOURAUD
    if (mode == SHADING_GOURAUD) {
#if TWO_SIDED
        int back = side < 0;
        c = b0 * LOAD3(2 * i0 + back, vcolor) + b1 * LOAD3(2 * i1 + back, vcolor)
          + b2 * LOAD3(2 * i2 + back, vcolor);
#else
        c = b0 * LOAD3(i0, vcolor) + b1 * LOAD3(i1, vcolor) + b2 * LOAD3(i2, vcolor);
#endif
    }
#endif
#if HAS_FLAT
    if (mode == SHADING_FLAT) c = LOAD3(t, fcolor);
#endif

    if (FOG_MODE != FOG_NONE) {
        real f;
        if (FOG_EVALUATION == FOG_VERTEX)
            f = b0 * vfog[i0] + b1 * vfog[i1] + b2 * vfog[i2];
        else
            f = fog_at(FOG_MODE, FOG_TABLE, fog_distance(FOG_DISTANCE, p, forward), fog, fog_tab, fog_n);
        f = clamp01(f);
        c = f * c + (1 - f) * LOAD3(0, fog);          /* c_p = f c_s + (1 - f) c_f */
    }
    /* every colour above is a convex mix of values in [0, 1]; the clamp removes rounding only */
    color[pix] = (real4)(clamp01_3(c), 1);
}
