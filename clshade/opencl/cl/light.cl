/* light.cl: the lighting equation at vertices (Gouraud) and at face centroids (flat).
 *
 * kernel light_vertices (one work-item per LANES vertices; built and launched only when a mesh is
 *                        Gouraud: HAS_GOURAUD)
 *   pos              (V*4)  real   in   eye-relative positions (rows of 4, the 4th unused)
 *   nrm              (V*4)  real   in   normals (any length; zero allowed; rows of 4)
 *   colors           (V*4)  real   in   per-vertex colours (read only with VERTEX_COLOR; rows of 4)
 *   vertex_material  (V)    int    in
 *   materials        (M*MAT_STRIDE) real  in
 *   lights           (L*LIGHT_STRIDE)    real  in   eye-relative positions
 *   params           (PARAM_STRIDE) real in   frame parameters (defs.h)
 *   mat_slots        (M*NUM_SLOTS) int in  texture bindings (read only with TEX_MODULATE)
 *   mat_ranges       (M*L)  real   in   with HAS_LIGHT_RANGE: light k's squared range for material m at
 *                                       m * L + k (clshade/scene/lights.py material_ranges)
 *   vcolor           (V*VC_STRIDE) real out  clamped colours in rows of 4, front then (TWO_SIDED)
 *                                       back; with TEX_MODULATE each side is E + S, then A (texture.h)
 *   vertex_used      (V)    uchar  in   read where `masked`: 1 = a drawn triangle's corner (setup.cl);
 *                                       work-items whose vertices are all 0 write nothing
 *   masked, nv       int
 *   rt               int16         in   runtime modes of the generic build
 *
 * kernel light_faces (one work-item per LANES triangles; built and launched only when a mesh is flat:
 *                     HAS_FLAT)
 *   tris (T*4) int in (rows of 4); pos, colors, materials, lights, params, mat_slots, mat_ranges as above
 *   tri_material     (T)    int    in
 *   tri_used         (T)    uchar  in   read where `masked`: 1 = drawn (setup.cl)
 *   fcolor           (T*FC_STRIDE) real out colour (rows of 4) at the centroid with the geometric normal,
 *                                       turned towards the viewer (TEX_MODULATE: E + S, then A)
 */
#include "common.h"

/* whether any of elements first .. first + LANES - 1 (below n) is marked used */
INLINE int any_used(global const uchar *used, int first, int n)
{
    int any = 0;
    for (int k = 0; k < LANES && first + k < n; ++k) any |= used[first + k];
    return any;
}

/* The lanes' colour, or where `textured` (the material's diffuse colour comes from a texture,
 * docs/spec.md §7) E + S (clamped: t A >= 0 is added later) and the factor A of the texture
 * t: A = a_glob + sum_k c_spot (s_amb + d (n.l)⁺ s_diff), capped at A_CAP, 0 elsewhere. */
INLINE void light_parts(vec3v p, vec3v n, vec3v v, Material m, maskv textured, global const real *lights,
                        global const real *params, const int16 rt, vec3v *es, vec3v *a)
{
    vec3v zero = v3((realv)(0), (realv)(0), (realv)(0)), one = v3((realv)(1), (realv)(1), (realv)(1));
    Material m0 = m;
    m0.diffuse = select3(m.diffuse, zero, textured);
    m0.ambient = select3(m.ambient, zero, textured);
    /* one loop over the lights for both: the sums do not depend on the material's colours */
    LightSums sum = light_sums(p, n, v, m, lights, params, rt, 0);
    *es = clamp01v(lit_color(sum, m0, params, (real)2));
    *a = zero;
    if (!ANY(textured)) return;
    Material m1 = m;
    m1.ambient = m1.diffuse = one;
    m1.specular = m1.emissive = zero;
    *a = select3(zero, fmin3v(lit_color(sum, m1, params, A_CAP), A_CAP), textured);
}

/* where the lanes' materials have a textured diffuse colour (only with TEX_MODULATE) */
INLINE maskv diffuse_textured(global const int *mat_slots, intv mat)
{
#if TEX_MODULATE
    return convert_maskv(gather_int(mat_slots, mat, NUM_SLOTS, SLOT_DIFFUSE) >= 0);
#else
    return 0;
#endif
}

/* the lanes' colours (TEX_MODULATE: E + S, then A) at out[stride * element + offset] */
INLINE void store_parts(global real *out, vec3v p, vec3v n, vec3v v, Material m, maskv textured,
                        global const real *lights, global const real *params, const int16 rt,
                        int first, int n_out, int stride, int offset)
{
#if TEX_MODULATE
    vec3v es, a;
    light_parts(p, n, v, m, textured, lights, params, rt, &es, &a);
    scatter3(out, es, first, n_out, stride, offset);
    scatter3(out, a, first, n_out, stride, offset + 4);
#else
    scatter3(out, lighting(p, n, v, m, lights, params, rt, 0), first, n_out, stride, offset);
#endif
}

#if HAS_GOURAUD
kernel void light_vertices(global const real *pos, global const real *nrm,
                           global const real *colors, global const int *vertex_material,
                           global const real *materials, global const real *lights,
                           global const real *params, global const int *mat_slots,
                           global const real *mat_ranges, global real *vcolor,
                           global const uchar *vertex_used, const int masked, const int nv, const int16 rt,
                           const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int first = GLOBAL_ID * LANES;
    if (first >= nv || (masked && !any_used(vertex_used, first, nv))) return;
    real3 forward = READ3(params, PARAM_FORWARD);
    intv i = lane_index(first, nv);
    vec3v p = gather3(pos, i);
    vec3v v = view_vector(p, forward);
    vec3v n_raw = gather3(nrm, i);
    vec3v col = v3((realv)(0), (realv)(0), (realv)(0));
#if VERTEX_COLOR
    col = gather3(colors, i);
#endif
    intv mat = gather_int(vertex_material, i, 1, 0);
    Material m = load_material(materials, mat, col, mat_ranges);
    maskv textured = diffuse_textured(mat_slots, mat);
    vec3v n = safe_normalize(n_raw, v);
    store_parts(vcolor, p, n, v, m, textured, lights, params, rt, first, nv, VC_STRIDE, 0);
#if TWO_SIDED
    vec3v n_back = safe_normalize(scale3(n_raw, (realv)(-1)), v);   /* the back face sees the flipped normal */
    store_parts(vcolor, p, n_back, v, m, textured, lights, params, rt, first, nv, VC_STRIDE, 4 * VC_PARTS);
#endif
}
#endif

#if HAS_FLAT
kernel void light_faces(global const int *tris, global const real *pos, global const real *colors,
                        global const int *tri_material, global const real *materials,
                        global const real *lights, global const real *params,
                        global const int *mat_slots, global const real *mat_ranges, global real *fcolor,
                        global const uchar *tri_used, const int masked, const int nt, const int16 rt,
                        const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int first = GLOBAL_ID * LANES;
    if (first >= nt || (masked && !any_used(tri_used, first, nt))) return;
    real3 forward = READ3(params, PARAM_FORWARD);
    intv t = lane_index(first, nt);
    intv i0, i1, i2;
    triangle_corners(tris, t, &i0, &i1, &i2);
    vec3v p0 = gather3(pos, i0), p1 = gather3(pos, i1), p2 = gather3(pos, i2);
    vec3v centroid = scale3(add3(add3(p0, p1), p2), (realv)(1) / 3);
    vec3v g = crossv(sub3(p1, p0), sub3(p2, p0));                    /* geometric face normal */
    vec3v v = view_vector(centroid, forward);
    vec3v n = safe_normalize(scale3(g, facing(g, p0, forward, PROJECTION)), v);
    vec3v col = v3((realv)(0), (realv)(0), (realv)(0));
#if VERTEX_COLOR
    col = scale3(add3(add3(gather3(colors, i0), gather3(colors, i1)), gather3(colors, i2)), (realv)(1) / 3);
#endif
    intv mat = gather_int(tri_material, t, 1, 0);
    Material m = load_material(materials, mat, col, mat_ranges);
    maskv textured = diffuse_textured(mat_slots, mat);
    store_parts(fcolor, centroid, n, v, m, textured, lights, params, rt, first, nt, FC_STRIDE, 0);
}
#endif
