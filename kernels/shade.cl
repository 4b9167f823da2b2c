/* shade.cl: one colour per pixel from the visibility buffer.
 *
 * kernel shade (one work-item per LANES consecutive pixels)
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
 *   fog          (FOG_STRIDE) real in
 *   fog_tab      (N)      real   in   fog table (FOG_TABLE), N = fog_n
 *   vfog         (V)      real   in   per-vertex fog factors (FOG_VERTEX)
 *   color        (P)      real4  out  final colour in [0, 1], alpha 1
 *   npix         int
 *   rt           int16
 */
#include "common.h"

#define N_MODES (HAS_FLAT + HAS_GOURAUD + HAS_PHONG)

/* Gouraud colours of the lanes' corners: vertex k's front (or, with TWO_SIDED, back) colour. */
INLINE vec3v vertex_colors(global const real *vcolor, intv i, maskv back)
{
#if TWO_SIDED
    vec3v front = v3(gather(vcolor, i, 6, 0), gather(vcolor, i, 6, 1), gather(vcolor, i, 6, 2));
    if (!ANY(back)) return front;
    vec3v rear = v3(gather(vcolor, i, 6, 3), gather(vcolor, i, 6, 4), gather(vcolor, i, 6, 5));
    return select3(front, rear, back);
#else
    return gather3(vcolor, i);
#endif
}

/* The lanes' triangle ids and barycentrics, from pixels first .. first + LANES - 1 (the last
 * pixel repeated past npix). */
INLINE void load_pixels(global const int *vis_tri, global const real2 *vis_bary, int first, int npix,
                        intv_lanes *tri, realv_lanes *b1, realv_lanes *b2)
{
    for (int k = 0; k < LANES; ++k) {
        int pix = min(first + k, npix - 1);
        tri->s[k] = vis_tri[pix];
        real2 b = vis_bary[pix];
        b1->s[k] = b.x;
        b2->s[k] = b.y;
    }
}

/* color[first + k] = (c_k, 1) for the lanes below npix */
INLINE void store_colors(global real4 *color, vec3v c, int first, int npix)
{
    realv_lanes x = {c.x}, y = {c.y}, z = {c.z};
    for (int k = 0; k < LANES && first + k < npix; ++k) color[first + k] = (real4)(x.s[k], y.s[k], z.s[k], 1);
}

/* Phong: the lighting equation at the pixel, with the interpolated position and normal (and
 * vertex colour), the normal renormalised and turned towards the viewer. */
INLINE vec3v phong_lanes(vec3v p, realv side, realv b0, realv b1, realv b2, intv i0, intv i1, intv i2,
                         intv t, global const real *nrm, global const real *colors,
                         global const int *tri_material, global const real *materials,
                         global const real *lights, global const real *params, const int16 rt)
{
    vec3v v = view_vector(p, READ3(params, PARAM_FORWARD));
    vec3v n_interp = add3(add3(scale3(gather3(nrm, i0), b0), scale3(gather3(nrm, i1), b1)),
                          scale3(gather3(nrm, i2), b2));
    vec3v n = safe_normalize(scale3(n_interp, side), v);   /* renormalised, turned to the viewer */
    vec3v col = v3((realv)(0), (realv)(0), (realv)(0));
#if VERTEX_COLOR
    col = add3(add3(scale3(gather3(colors, i0), b0), scale3(gather3(colors, i1), b1)),
               scale3(gather3(colors, i2), b2));
#endif
    Material m = load_material(materials, gather_int(tri_material, t, 1, 0), col);
    return lighting(p, n, v, m, lights, params,
                    NUM_DIRECTIONAL, NUM_POINT, NUM_SPOT, LIGHT_MODEL);
}

/* fog: c_p = f c_s + (1 - f) c_f, with the fog factor per pixel (exact or from the table) or
 * interpolated from the vertices' */
INLINE vec3v fog_mix(vec3v c, vec3v p, real3 forward, realv b0, realv b1, realv b2, intv i0, intv i1,
                     intv i2, global const real *fog, global const real *fog_tab, const int fog_n,
                     global const real *vfog, const int16 rt)
{
    realv f;
    if (FOG_EVALUATION == FOG_VERTEX)
        f = b0 * gather(vfog, i0, 1, 0) + b1 * gather(vfog, i1, 1, 0) + b2 * gather(vfog, i2, 1, 0);
    else
        f = fog_at(FOG_MODE, FOG_TABLE, fog_distance(FOG_DISTANCE, p, forward), fog, fog_tab, fog_n);
    f = clamp(f, (real)0, (real)1);
    return add3(scale3(c, f), scale3(v3_uniform(READ3(fog, FOG_COLOR)), 1 - f));   /* fog_factor mix */
}

kernel void shade(global const int *vis_tri, global const real2 *vis_bary,
                  global const int *tris, global const real *pos, global const real *nrm,
                  global const real *colors, global const int *tri_material,
                  global const uchar *tri_shading, global const real *materials,
                  global const real *lights, global const real *params,
                  global const real *vcolor, global const real *fcolor,
                  global const real *fog, global const real *fog_tab, const int fog_n,
                  global const real *vfog, global real4 *color, const int npix, const int16 rt)
{
    int first = get_global_id(0) * LANES;
    if (first >= npix) return;
    real3 background = READ3(params, PARAM_BACKGROUND);

    /* the lanes' triangles and barycentrics; background lanes shade triangle 0, then are
       replaced by the background colour */
    intv_lanes tri;
    realv_lanes B1, B2;
    load_pixels(vis_tri, vis_bary, first, npix, &tri, &B1, &B2);
    intv covered = tri.v >= 0;
    if (!ANY(covered)) {
        for (int k = 0; k < LANES && first + k < npix; ++k) color[first + k] = (real4)(background, 1);
        return;
    }
    intv t = SELECT((intv)(0), tri.v, covered);
    real3 forward = READ3(params, PARAM_FORWARD);
    realv b1 = B1.v, b2 = B2.v, b0 = 1 - b1 - b2;
    intv i0 = gather_int(tris, t, 3, 0), i1 = gather_int(tris, t, 3, 1), i2 = gather_int(tris, t, 3, 2);
    vec3v p0 = gather3(pos, i0), p1 = gather3(pos, i1), p2 = gather3(pos, i2);
    vec3v p = add3(add3(scale3(p0, b0), scale3(p1, b1)), scale3(p2, b2));   /* interpolated position */
    realv side = 1;                                      /* -1 on the back of a two-sided face */
#if TWO_SIDED
    side = facing(crossv(sub3(p1, p0), sub3(p2, p0)), p0, forward, PROJECTION);
#endif

#if N_MODES > 1
    /* mixed shading: each mode present among the lanes is computed, and selected per lane */
    intv_lanes mode;
    intv_lanes tl = {t};
    for (int k = 0; k < LANES; ++k) mode.s[k] = tri_shading[tl.s[k]];
#define MODE_IS(m) (mode.v == (m))
#else
#define MODE_IS(m) ((intv)(-1))
#endif
    vec3v c = v3((realv)(0), (realv)(0), (realv)(0));
#if HAS_PHONG
    if (N_MODES == 1 || ANY(MODE_IS(SHADING_PHONG))) {
        vec3v phong = phong_lanes(p, side, b0, b1, b2, i0, i1, i2, t, nrm, colors, tri_material,
                                  materials, lights, params, rt);
#if N_MODES > 1
        c = select3(c, phong, convert_maskv(mode.v == SHADING_PHONG));
#else
        c = phong;
#endif
    }
#endif
#if HAS_GOURAUD
    if (N_MODES == 1 || ANY(MODE_IS(SHADING_GOURAUD))) {
        maskv back = side < 0;                           /* interpolated vertex colours */
        vec3v gouraud = add3(add3(scale3(vertex_colors(vcolor, i0, back), b0), scale3(vertex_colors(vcolor, i1, back), b1)),
                             scale3(vertex_colors(vcolor, i2, back), b2));
#if N_MODES > 1
        c = select3(c, gouraud, convert_maskv(mode.v == SHADING_GOURAUD));
#else
        c = gouraud;
#endif
    }
#endif
#if HAS_FLAT
    if (N_MODES == 1 || ANY(MODE_IS(SHADING_FLAT))) {
        vec3v flat = gather3(fcolor, t);
#if N_MODES > 1
        c = select3(c, flat, convert_maskv(mode.v == SHADING_FLAT));
#else
        c = flat;
#endif
    }
#endif

    if (FOG_MODE != FOG_NONE) c = fog_mix(c, p, forward, b0, b1, b2, i0, i1, i2, fog, fog_tab, fog_n, vfog, rt);
    /* every colour above is a convex mix of values in [0, 1]; the clamp removes rounding only */
    c = clamp01v(c);
    c = select3(v3_uniform(background), c, convert_maskv(covered));
    store_colors(color, c, first, npix);
}
