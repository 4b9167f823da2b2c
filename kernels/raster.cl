/* raster.cl: the visibility buffer.
 *
 * kernel rasterize (one work-item per pixel; work-groups of TILE x TILE = one tile)
 *   setup       (S)        SetupTri  in
 *   tile_start  (tiles+1)  int       in      where each tile's list begins in tile_list
 *   tile_list   (pairs)    int       in      set-up triangle indices, grouped by tile
 *   vis_tri     (H*W)      int       in/out  nearest triangle id, -1 = background
 *   vis_key     (H*W)      float     in/out  its depth key (larger = nearer)
 *   vis_bary    (H*W)      real2     in/out  perspective-correct barycentrics (b1, b2) of
 *                                            the pixel centre in the original triangle
 *   width, height, tiles_x int       in
 *   key_min     float                in      keys below it lie beyond the far plane
 *
 * A pixel centre (x + 0.5, y + 0.5) is covered when the three fixed-point edge functions
 * are >= 0 (top-left rule inside them: shared edges are hit exactly once). The nearest key
 * wins; equal keys go to the smaller triangle id, so the image is the same on every run and
 * for every launch shape. Reading the buffers back in lets the host rasterize in chunks.
 */
#include "common.h"

kernel void rasterize(global const SetupTri *setup, global const int *tile_start,
                      global const int *tile_list, global int *vis_tri, global float *vis_key,
                      global real2 *vis_bary, const int width, const int height,
                      const int tiles_x, const float key_min)
{
    int x = get_global_id(0), y = get_global_id(1);
    if (x >= width || y >= height) return;
    int pix = y * width + x;
    int tile = (y / TILE) * tiles_x + x / TILE;
    long px = (long)x * SUBPIXEL + SUBPIXEL / 2, py = (long)y * SUBPIXEL + SUBPIXEL / 2;

    int best = vis_tri[pix];
    float best_key = vis_key[pix];
    int best_piece = -1;
    float3 best_l = (float3)(0);
    for (int i = tile_start[tile]; i < tile_start[tile + 1]; ++i) {
        int s = tile_list[i];
        global const SetupTri *t = setup + s;
        if (x < t->x0 || x > t->x1 || y < t->y0 || y > t->y1) continue;
        long e0 = t->a[0] * px + t->b[0] * py + t->c[0];
        long e1 = t->a[1] * px + t->b[1] * py + t->c[1];
        long e2 = t->a[2] * px + t->b[2] * py + t->c[2];
        if ((e0 | e1 | e2) < 0) continue;                  /* outside an edge */
        float3 l = (float3)((float)e0, (float)e1, (float)e2) * t->inv_area;  /* screen barycentrics */
        float key = l.x * t->key[0] + l.y * t->key[1] + l.z * t->key[2];
        if (key < key_min) continue;                       /* beyond the far plane */
        if (key > best_key || (key == best_key && t->tri < best)) {
            best = t->tri;
            best_key = key;
            best_piece = s;
            best_l = l;
        }
    }
    if (best_piece < 0) return;
    global const SetupTri *t = setup + best_piece;
    /* perspective-correct: weights l_i / w_i, normalised */
    real3 w = convert_real3(best_l) * (real3)(t->iw[0], t->iw[1], t->iw[2]);
    w /= (w.x + w.y + w.z);
    vis_tri[pix] = best;
    vis_key[pix] = best_key;
    vis_bary[pix] = (real2)(w.x * t->u[0] + w.y * t->u[1] + w.z * t->u[2],
                            w.x * t->v[0] + w.y * t->v[1] + w.z * t->v[2]);
}
