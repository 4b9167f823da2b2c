/* raster.cl: the tiles' pass over the larger triangles.
 *
 * Visibility is one 64-bit word per pixel (pack_visibility in raster.h): the depth key's bits
 * over the complement of the triangle id. The larger word is the nearer triangle, and of
 * equal keys the smaller id, so nearest-wins is one max, the same in any order of arrival:
 * every run, launch shape and chunking gives the same image. 0 = background. Small triangles
 * were rasterized into it by setup.cl already.
 *
 * The kernel works on LANES pixels per work-item. Their edge functions are 64-bit integers,
 * so the host builds this stage with half the shading stages' LANES in single precision
 * (clshade/ops.py raster_lanes): 64-bit lanes then fill the same register width, which is
 * what PoCL 3.0's LLVM 14 compiles correctly (long8 on an AVX2 target hangs or crashes it).
 *
 * kernel raster_tiles (one work-item per LANES pixels of a tile row, as vectors; work-groups of
 *                      one tile: TILE / LANES x TILE work-items, one group per tile that some
 *                      piece touches)
 *   large       (S)        SetupTri  in      the larger set-up pieces
 *   tile_start  (tiles+1)  int       in      where each tile's list begins in tile_list
 *   tile_list   (pairs)    int       in      indices into large, grouped by tile
 *   vis         (H*W)      ulong     in/out  max with the tile's pieces (each pixel has one
 *                                            work-item: no atomics)
 *   floor       (H*W)      ulong     in      with CUTOUT: only words below it (cutout.cl)
 *   active      (groups)   int       in      the tiles with pieces, one per work-group
 *   width, height, tiles_x int       in
 *   key_min     float                in      keys below it lie beyond the far plane
 *
 * The visibility is read by the shading stage (shade.cl), which intersects each pixel's ray
 * with its triangle for the barycentrics (raster.h ray_barycentrics).
 */
#include "common.h"

/* Coverage is exact and the same on every device: no a * b + c is contracted into one rounding
 * here (clshade/reference_raster.py repeats this arithmetic and gets the same pixels). */
#pragma OPENCL FP_CONTRACT OFF

#ifndef PROJECTION
#define PROJECTION PROJECTION_PERSPECTIVE
#endif
#ifndef CUTOUT
#define CUTOUT 0
#endif

kernel void raster_tiles(global const SetupTri *large, global const int *tile_start,
                         global const int *tile_list, global ulong *vis, global const ulong *floor,
                         global const int *active, const int width, const int height, const int tiles_x,
                         const float key_min)
{
    /* work-group g: tile active[g]; work-item (lx, ly): pixels x0 .. x0 + LANES - 1 of its row ly */
    int tile = active[get_group_id(0)];
    int x0 = (tile % tiles_x) * TILE + get_local_id(0) * LANES, y = (tile / tiles_x) * TILE + get_local_id(1);
    if (y >= height) return;
    ulongv best, start;
    union { ulongv v; ulong s[LANES]; } lanes;
    for (int k = 0; k < LANES; ++k) lanes.s[k] = x0 + k < width ? vis[y * width + x0 + k] : 0;
    best = start = lanes.v;
#if CUTOUT
    /* peeling (cutout.cl): only words below the floor, behind the surface cut out there */
    for (int k = 0; k < LANES; ++k) lanes.s[k] = x0 + k < width ? floor[y * width + x0 + k] : 0;
    ulongv below = lanes.v;
#endif
    /* the pixel centres' x as 32-bit values widened: each a * px below is one 32 x 32 -> 64-bit
       product (a is an int), not a full 64-bit one */
    longv px = CONVERT(long, ((intv)LANE_IOTA + x0) * SUBPIXEL + SUBPIXEL / 2);
    long py = (long)y * SUBPIXEL + SUBPIXEL / 2;
    for (int i = tile_start[tile]; i < tile_start[tile + 1]; ++i) {
        global const SetupTri *t = large + tile_list[i];
        if (y < t->y0 || y > t->y1 || x0 + LANES - 1 < t->x0 || x0 > t->x1) continue;
        longv e0 = t->a[0] * px + (t->b[0] * py + t->c[0]);
        longv e1 = t->a[1] * px + (t->b[1] * py + t->c[1]);
        longv e2 = t->a[2] * px + (t->b[2] * py + t->c[2]);
        longv in = (e0 | e1 | e2) >= 0;                   /* inside all three edges */
        if (!ANY(in)) continue;
        floatv key = (long_to_floatv(e0) * t->key[0] + long_to_floatv(e1) * t->key[1]
                      + long_to_floatv(e2) * t->key[2]) * t->inv_area;
        ulongv word = pack_visibilityv(key, t->tri);
        longv wins = in & CONVERT(long, key >= key_min) & (AS(long, word) > AS(long, best));  /* words < 2^63 */
#if CUTOUT
        wins &= word < below;
#endif
        best = SELECT(best, word, wins);
    }
    lanes.v = best;
    union { ulongv v; ulong s[LANES]; } before = {start};
    for (int k = 0; k < LANES && x0 + k < width; ++k)
        if (lanes.s[k] != before.s[k]) vis[y * width + x0 + k] = lanes.s[k];
}
