/* raster.cl: the visibility buffer, in two passes and a resolve.
 *
 * Visibility is one 64-bit word per pixel, the depth key's bits over the complement of the
 * triangle id: the larger word is the nearer triangle, and of equal keys the smaller id. So
 * the nearest-wins test is one max, the same in any order of arrival: every run, launch shape
 * and chunking gives the same image. 0 = background.
 *
 * kernel raster_small (one work-item per set-up triangle in [first, first + n); only with
 *                      SMALL_AREA > 0, which needs cl_khr_int64_extended_atomics)
 *   setup       (S)        SetupTri  in
 *   vis         (H*W)      ulong     in/out  atomic max of the packed words
 *   first, n, width        int       in
 *   key_min     float                in      keys below it lie beyond the far plane
 *   Triangles whose pixel bounding box holds at most SMALL_AREA pixels walk that box; most
 *   triangles of a dense mesh are such, and cover a pixel or two.
 *
 * kernel raster_tiles (one work-item per pixel; work-groups of TILE x TILE = one tile)
 *   setup       (S)        SetupTri  in
 *   tile_start  (tiles+1)  int       in      where each tile's list begins in tile_list
 *   tile_list   (pairs)    int       in      set-up triangle indices (larger triangles), by tile
 *   vis         (H*W)      ulong     in/out  max with the tile's triangles (one work-item
 *                                            per pixel: no atomics)
 *   width, height, tiles_x int       in;  key_min as above
 *
 * kernel resolve_visibility (one work-item per pixel)
 *   setup       (S)        SetupTri  in      slot t holds the first piece of triangle t
 *   vis         (H*W)      ulong     in
 *   vis_tri     (H*W)      int       out     nearest triangle id, -1 = background
 *   vis_bary    (H*W)      real2     out     perspective-correct barycentrics (b1, b2) of the
 *                                            pixel centre in the original triangle
 *   width, npix            int       in
 *   The barycentrics come from the triangle's first piece: every piece of a clipped triangle
 *   carries the same rational-linear interpolation of the whole triangle.
 *
 * A pixel centre (x + 0.5, y + 0.5) is covered when the three fixed-point edge functions are
 * >= 0 (the top-left rule is folded into them: shared edges are hit exactly once).
 */
#include "common.h"

#if SMALL_AREA > 0
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable
#pragma OPENCL EXTENSION cl_khr_int64_extended_atomics : enable
#endif

/* Nearest first: the key's bits (a non-negative float orders as its bits) over ~tri. */
inline ulong pack_visibility(float key, int tri)
{
    return ((ulong)(as_uint(key) & 0x7fffffffu) << 32) | (ulong)(0xffffffffu - (uint)tri);
}

/* The packed word of triangle t at pixel (x, y), or 0 where it does not cover the centre. */
inline ulong cover(global const SetupTri *t, int x, int y, float key_min)
{
    long px = (long)x * SUBPIXEL + SUBPIXEL / 2, py = (long)y * SUBPIXEL + SUBPIXEL / 2;
    long e0 = t->a[0] * px + t->b[0] * py + t->c[0];
    long e1 = t->a[1] * px + t->b[1] * py + t->c[1];
    long e2 = t->a[2] * px + t->b[2] * py + t->c[2];
    if ((e0 | e1 | e2) < 0) return 0;                  /* outside an edge */
    float key = ((float)e0 * t->key[0] + (float)e1 * t->key[1] + (float)e2 * t->key[2]) * t->inv_area;
    if (!(key >= key_min)) return 0;                   /* beyond the far plane */
    return pack_visibility(key, t->tri);
}

#if SMALL_AREA > 0
kernel void raster_small(global const SetupTri *setup, volatile global ulong *vis,
                         const int first, const int n, const int width, const float key_min)
{
    int i = get_global_id(0);
    if (i >= n) return;
    global const SetupTri *t = setup + first + i;
    if (t->tri < 0 || !IS_SMALL(t)) return;
    for (int y = t->y0; y <= t->y1; ++y)
        for (int x = t->x0; x <= t->x1; ++x) {
            ulong word = cover(t, x, y, key_min);
            if (word) atom_max(vis + y * width + x, word);
        }
}
#endif

kernel void raster_tiles(global const SetupTri *setup, global const int *tile_start,
                         global const int *tile_list, global ulong *vis, const int width,
                         const int height, const int tiles_x, const float key_min)
{
    int x = get_global_id(0), y = get_global_id(1);
    if (x >= width || y >= height) return;
    int pix = y * width + x;
    int tile = (y / TILE) * tiles_x + x / TILE;
    ulong best = vis[pix], start = best;
    for (int i = tile_start[tile]; i < tile_start[tile + 1]; ++i) {
        global const SetupTri *t = setup + tile_list[i];
        if (x < t->x0 || x > t->x1 || y < t->y0 || y > t->y1) continue;
        ulong word = cover(t, x, y, key_min);
        best = word > best ? word : best;
    }
    if (best != start) vis[pix] = best;
}

kernel void resolve_visibility(global const SetupTri *setup, global const ulong *vis,
                               global int *vis_tri, global real2 *vis_bary, const int width,
                               const int npix)
{
    int pix = get_global_id(0);
    if (pix >= npix) return;
    ulong word = vis[pix];
    if (word == 0) {
        vis_tri[pix] = -1;
        vis_bary[pix] = (real2)(0);
        return;
    }
    int tri = (int)(0xffffffffu - (uint)word);
    global const SetupTri *t = setup + tri;
    int x = pix % width, y = pix / width;
    long px = (long)x * SUBPIXEL + SUBPIXEL / 2, py = (long)y * SUBPIXEL + SUBPIXEL / 2;
    /* screen barycentrics of the piece (exact edge functions), then perspective-correct:
       weights l_i / w_i, normalised, mapped to the original triangle's (b1, b2) */
    real3 l = (real3)((real)(t->a[0] * px + t->b[0] * py + t->c[0]),
                      (real)(t->a[1] * px + t->b[1] * py + t->c[1]),
                      (real)(t->a[2] * px + t->b[2] * py + t->c[2]));
    real3 w = l * (real3)(t->iw[0], t->iw[1], t->iw[2]);
    w /= (w.x + w.y + w.z);
    vis_tri[pix] = tri;
    vis_bary[pix] = (real2)(w.x * t->u[0] + w.y * t->u[1] + w.z * t->u[2],
                            w.x * t->v[0] + w.y * t->v[1] + w.z * t->v[2]);
}
