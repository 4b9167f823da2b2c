/* light.cl: the lighting equation at vertices (Gouraud) and at face centroids (flat).
 *
 * kernel light_vertices (one work-item per LANES vertices; launched only when a mesh is Gouraud)
 *   pos              (V*3)  real   in   eye-relative positions
 *   nrm              (V*3)  real   in   normals (any length; zero allowed)
 *   colors           (V*3)  real   in   per-vertex colours (read only with VERTEX_COLOR)
 *   vertex_material  (V)    int    in
 *   materials        (M*MAT_STRIDE) real  in
 *   lights           (L*LIGHT_STRIDE)    real  in   eye-relative positions
 *   params           (PARAM_STRIDE) real in   frame parameters (defs.h)
 *   vcolor           (V*3, or V*6 with TWO_SIDED: front then back)  real  out  clamped colours
 *   nv               int
 *   rt               int16         in   runtime modes of the generic build
 *
 * kernel light_faces (one work-item per LANES triangles; launched only when a mesh is flat)
 *   tris (T*3) int in; pos, colors, materials, lights, params as above
 *   tri_material     (T)    int    in
 *   fcolor           (T*3)  real   out  colour at the centroid with the geometric normal,
 *                                       turned towards the viewer
 */
#include "common.h"

kernel void light_vertices(global const real *pos, global const real *nrm,
                           global const real *colors, global const int *vertex_material,
                           global const real *materials, global const real *lights,
                           global const real *params, global real *vcolor, const int nv,
                           const int16 rt)
{
    int first = get_global_id(0) * LANES;
    if (first >= nv) return;
    real3 forward = READ3(params, PARAM_FORWARD);
    intv i = lane_index(first, nv);
    vec3v p = gather3(pos, i);
    vec3v v = view_vector(p, forward);
    vec3v n_raw = gather3(nrm, i);
    vec3v col = v3((realv)(0), (realv)(0), (realv)(0));
#if VERTEX_COLOR
    col = gather3(colors, i);
#endif
    Material m = load_material(materials, gather_int(vertex_material, i, 1, 0), col);
    vec3v n = safe_normalize(n_raw, v);
    vec3v c = lighting(p, n, v, m, lights, params, NUM_DIRECTIONAL, NUM_POINT, NUM_SPOT, LIGHT_MODEL);
#if TWO_SIDED
    scatter3(vcolor, c, first, nv, 6, 0);
    vec3v n_back = safe_normalize(scale3(n_raw, (realv)(-1)), v);   /* the back face sees the flipped normal */
    scatter3(vcolor, lighting(p, n_back, v, m, lights, params, NUM_DIRECTIONAL, NUM_POINT, NUM_SPOT, LIGHT_MODEL),
             first, nv, 6, 3);
#else
    scatter3(vcolor, c, first, nv, 3, 0);
#endif
}

kernel void light_faces(global const int *tris, global const real *pos, global const real *colors,
                        global const int *tri_material, global const real *materials,
                        global const real *lights, global const real *params,
                        global real *fcolor, const int nt, const int16 rt)
{
    int first = get_global_id(0) * LANES;
    if (first >= nt) return;
    real3 forward = READ3(params, PARAM_FORWARD);
    intv t = lane_index(first, nt);
    intv i0 = gather_int(tris, t, 3, 0), i1 = gather_int(tris, t, 3, 1), i2 = gather_int(tris, t, 3, 2);
    vec3v p0 = gather3(pos, i0), p1 = gather3(pos, i1), p2 = gather3(pos, i2);
    vec3v centroid = scale3(add3(add3(p0, p1), p2), (realv)(1) / 3);
    vec3v g = crossv(sub3(p1, p0), sub3(p2, p0));                    /* geometric face normal */
    vec3v v = view_vector(centroid, forward);
    vec3v n = safe_normalize(scale3(g, facing(g, p0, forward, PROJECTION)), v);
    vec3v col = v3((realv)(0), (realv)(0), (realv)(0));
#if VERTEX_COLOR
    col = scale3(add3(add3(gather3(colors, i0), gather3(colors, i1)), gather3(colors, i2)), (realv)(1) / 3);
#endif
    Material m = load_material(materials, gather_int(tri_material, t, 1, 0), col);
    scatter3(fcolor, lighting(centroid, n, v, m, lights, params, NUM_DIRECTIONAL, NUM_POINT, NUM_SPOT, LIGHT_MODEL),
             first, nt, 3, 0);
}
