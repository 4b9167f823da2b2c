/* cutout.cl: opacity cut-outs (opacityThreshold, docs/spec.md §5-7), by depth peeling.
 *
 * kernel cutout (one work-item per LANES consecutive pixels; built only with CUTOUT)
 *   tris         (T*4)       int    in   corner indices, rows of 4
 *   pos          (V*4)       real   in   eye-relative positions, rows of 4 (the pixels' barycentrics)
 *   params       (PARAM_STRIDE) real in  the frame record (the pixels' rays)
 *   clip         (V)         float4 in   clip-space positions (st derivatives)
 *   tri_material (T)         int    in
 *   uv, texels, levels, bindings, mat_slots, lut  in   textures (texture.h)
 *   vis          (P)         ulong  in/out  the visibility words: a cut-out pixel's is cleared
 *   peel_floor   (P)         ulong  out  a cut-out pixel's old word (the next pass takes only
 *                                        what lies behind it), 0 elsewhere (nothing changes)
 *   n_cut        (1)         int    in/out  cut-out pixels, counted
 *   npix, width, height      int
 *   rt           int16
 *
 * A pixel is cut out where its triangle's material has a textured opacity whose value
 * (sampled as the shading samples it) is below the binding's threshold (by more than a
 * relative 1e-6, float32's rounding of the filter). The host then
 * rasterizes again, taking at each cut-out pixel only the nearest word below its floor, and
 * repeats while pixels are cut out (at most MAX_PEELS times; what is cut out after that
 * shows the background).
 */
#include "common.h"

kernel void cutout(global const int *tris, global const real *pos, global const real *params,
                   global const float4 *clip, global const int *tri_material, global const real *uv,
                   global const uchar4 *texels, global const int *levels, global const real *bindings,
                   global const int *mat_slots, global const real *lut, global ulong *vis,
                   global ulong *peel_floor, global int *n_cut, const int npix, const int width,
                   const int height, const int16 rt, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int first = GLOBAL_ID * LANES;
    if (first >= npix) return;
    intv_lanes tri = {pixel_triangles(vis, first, npix)};
    intv covered = tri.v >= 0;
    intv t = SELECT((intv)(0), tri.v, covered);
    TexRefs tex = {texels, levels, bindings, mat_slots, lut};
    intv b = slot_binding(tex, gather_int(tri_material, t, 1, 0), SLOT_OPACITY);
    intv_lanes bl = {b};
    realv_lanes op, th;
    for (int k = 0; k < LANES; ++k) op.s[k] = th.s[k] = 0;
    if (ANY(covered && b >= 0)) {
        intv i0, i1, i2;
        triangle_corners(tris, t, &i0, &i1, &i2);
        realv b1, b2;
        pixel_barycentrics(params, first, npix, width, height, PROJECTION, gather3(pos, i0), gather3(pos, i1),
                           gather3(pos, i2), &b1, &b2);
        realv b0 = 1 - b1 - b2;
        StFrame f = st_frame(clip, uv, i0, i1, i2, b0, b1, b2, first, npix, width, height,
                             PROJECTION);
        intv bb = max(b, 0);
        op.v = sample_binding(tex, bb, f, TEX_FILTER).x;                  /* opacity */
        th.v = gather(bindings, bb, BIND_STRIDE, BIND_THRESHOLD);         /* opacityThreshold */
    }
    for (int k = 0; k < LANES && first + k < npix; ++k) {
        int pix = first + k;
        /* below the threshold by more than rounding: a filtered opacity of texels that are all 1
           may come out one ulp short of a threshold of 1 */
        if (tri.s[k] >= 0 && bl.s[k] >= 0 && op.s[k] < th.s[k] * (real)(1 - 1e-6)) {
            peel_floor[pix] = vis[pix];
            vis[pix] = 0;
            atomic_inc(n_cut);
        } else {
            peel_floor[pix] = 0;
        }
    }
}
