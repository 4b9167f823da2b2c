/* light.cl: the lighting equation at vertices (Gouraud) and at face centroids (flat).
 *
 * kernel light_vertices (one work-item per vertex; launched only when a mesh is Gouraud)
 *   pos              (V*3)  real   in   eye-relative positions
 *   nrm              (V*3)  real   in   normals (any length; zero allowed)
 *   colors           (V*3)  real   in   per-vertex colours (read only with VERTEX_COLOR)
 *   vertex_material  (V)    int    in
 *   materials        (M*MATERIAL_STRIDE) real  in
 *   lights           (L*LIGHT_STRIDE)    real  in   eye-relative positions
 *   params           (9)    real   in   global ambient, forward, background
 *   vcolor           (V*3, or V*6 with TWO_SIDED: front then back)  real  out  clamped colours
 *   nv               int
 *   rt               int16         in   runtime modes of the generic build
 *
 * kernel light_faces (one work-item per triangle; launched only when a mesh is flat)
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
    int i = get_global_id(0);
    if (i >= nv) return;
    real3 forward = LOAD3(PARAM_FORWARD, params), ga = LOAD3(PARAM_GLOBAL_AMBIENT, params);
    real3 p = LOAD3(i, pos);
    real3 v = view_vector(p, forward);
    real3 n_raw = LOAD3(i, nrm);
    real3 col = VERTEX_COLOR ? LOAD3(i, colors) : (real3)(0);
    Material m = load_material(materials, vertex_material[i], col);
    real3 n = safe_normalize(n_raw, v);
    real3 c = lighting(p, n, v, m, lights, ga, NUM_DIRECTIONAL, NUM_POINT, NUM_SPOT, LIGHT_MODEL);
#if TWO_SIDED
    STORE3(c, 2 * i, vcolor);
    real3 n_back = safe_normalize(-n_raw, v);        /* the back face sees the flipped normal */
    STORE3(lighting(p, n_back, v, m, lights, ga, NUM_DIRECTIONAL, NUM_POINT, NUM_SPOT, LIGHT_MODEL),
            2 * i + 1, vcolor);
#else
    STORE3(c, i, vcolor);
#endif
}

kernel void light_faces(global const int *tris, global const real *pos, global const real *colors,
                        global const int *tri_material, global const real *materials,
                        global const real *lights, global const real *params,
                        global real *fcolor, const int nt, const int16 rt)
{
    int t = get_global_id(0);
    if (t >= nt) return;
    real3 forward = LOAD3(PARAM_FORWARD, params), ga = LOAD3(PARAM_GLOBAL_AMBIENT, params);
    int i0 = tris[3 * t], i1 = tris[3 * t + 1], i2 = tris[3 * t + 2];
    real3 p0 = LOAD3(i0, pos), p1 = LOAD3(i1, pos), p2 = LOAD3(i2, pos);
    real3 centroid = (p0 + p1 + p2) / (real)3;
    real3 g = cross3(p1 - p0, p2 - p0);                  /* geometric face normal */
    real3 v = view_vector(centroid, forward);
    real3 n = safe_normalize(g * facing(g, p0, forward, PROJECTION), v);
    real3 col = (real3)(0);
#if VERTEX_COLOR
    col = (LOAD3(i0, colors) + LOAD3(i1, colors) + LOAD3(i2, colors)) / (real)3;
#endif
    Material m = load_material(materials, tri_material[t], col);
    STORE3(lighting(centroid, n, v, m, lights, ga, NUM_DIRECTIONAL, NUM_POINT, NUM_SPOT, LIGHT_MODEL),
            t, fcolor);
}
