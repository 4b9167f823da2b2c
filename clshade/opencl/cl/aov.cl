/* aov.cl: the arbitrary output values beside the image (docs/spec.md §8), computed from the
 * visibility words as the shading stage reads them; run only where a user asks for them.
 *
 * kernel aovs (one work-item per LANES consecutive pixels)
 *   vis       (P)      ulong   in   visibility words (raster.h): the nearest triangle, 0 = background
 *   tris      (T*4)    int     in   corner indices, rows of 4
 *   pos       (V*4)    real    in   eye-relative positions, rows of 4
 *   nrm       (V*4)    real    in   world normals, rows of 4
 *   params             real    in   the frame record: the pixels' rays, the camera's direction
 *   tri_prim  (T)      int     in   each triangle's prim: its index in SceneBuffers.mesh_paths
 *   depth     (P)      float   out  distance along the camera's viewing direction (its -Z), scene
 *                                   units; +Inf on the background
 *   normal    (P)      float4  out  the interpolated normal, unit, world axes; 0 on the background
 *                                   and where the normals cancel
 *   prim_id   (P)      int     out  the triangle's prim; -1 on the background
 *   npix, width, height int
 *   rt        int16
 */
#include "common.h"

kernel void aovs(global const ulong *vis, global const int *tris, global const real *pos, global const real *nrm,
                 global const real *params, global const int *tri_prim, global float *depth,
                 global float4 *normal, global int *prim_id, const int npix, const int width, const int height,
                 const int16 rt, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int first = GLOBAL_ID * LANES;
    if (first >= npix) return;
    intv tri = pixel_triangles(vis, first, npix);
    intv covered = tri >= 0;
    intv t, i0, i1, i2;
    vec3v p0, p1, p2, p;
    realv b0, b1, b2;
    pixel_surface(tris, pos, params, tri, first, npix, width, height, PROJECTION, &t, &i0, &i1, &i2,
                  &p0, &p1, &p2, &b0, &b1, &b2, &p);
    realv z = dotv(p, v3_uniform(READ3(params, PARAM_FORWARD)));            /* along the view */
    vec3v n = add3(add3(scale3(gather3(nrm, i0), b0), scale3(gather3(nrm, i1), b1)), scale3(gather3(nrm, i2), b2));
    vec3v zero = v3((realv)(0), (realv)(0), (realv)(0));
    n = safe_normalize(n, zero);
    realv_lanes Z = {z}, NX = {n.x}, NY = {n.y}, NZ = {n.z};
    intv_lanes T = {t}, C = {covered};
    for (int k = 0; k < LANES && first + k < npix; ++k) {
        int here = C.s[k] != 0;
        depth[first + k] = here ? (float)Z.s[k] : INFINITY;
        normal[first + k] = here ? (float4)((float)NX.s[k], (float)NY.s[k], (float)NZ.s[k], 0.0f) : (float4)(0.0f);
        prim_id[first + k] = here ? tri_prim[T.s[k]] : -1;
    }
}
