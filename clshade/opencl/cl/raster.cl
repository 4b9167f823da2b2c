/* raster.cl: the tiles' pass over the larger triangles.
 *
 * Visibility is one 64-bit word per pixel (pack_visibility in raster.h): the depth key's bits
 * over the complement of the triangle id. The larger word is the nearer triangle, and of
 * equal keys the smaller id, so nearest-wins is one max, the same in any order of arrival:
 * every run, launch shape and chunking gives the same image. 0 = background. Small triangles
 * were rasterized into it by setup.cl already.
 *
 * One work-item draws one tile: it keeps the tile's words in private memory as two planes of
 * 32 bits (the key's bits and the complement of the id), walks each piece's rows inside the
 * tile LANES pixels a step, and writes back the words that changed. Where a row's edge
 * functions fit 32 bits (every piece but the largest), they are stepped as ints; elsewhere as
 * 64-bit integers, so the host builds this stage with half the shading stages' LANES in single
 * precision (clshade/opencl/stages.py raster_lanes): 64-bit lanes then fill the same register width,
 * which is what PoCL 3.0's LLVM 14 compiles correctly (long8 on an AVX2 target hangs or
 * crashes it). Both give the same integers, so the same words.
 *
 * kernel raster_tiles (one work-item per tile; those without pieces return at once)
 *   large       (S)        SetupTri  in      the larger set-up pieces
 *   tile_start  (tiles+1)  int       in      where each tile's list begins in tile_list
 *   tile_list   (cap)      int       in      indices into large, grouped by tile
 *   vis_planes  (S*plane)  ulong     in/out  max with the tile's pieces, a plane per sample (each
 *                                            tile has one work-item: no atomics)
 *   floor_planes (S*plane) ulong     in      with CUTOUT or BLEND: only words below it (cutout.cl,
 *                                            and the translucent layers' peeling, renderer.py)
 *   sample_offsets (2*SAMPLES) int   in      with SAMPLES > 1: the samples' offsets (raster.h Samples);
 *                                            the tile is drawn once per sample, into its plane
 *   plane                  int       in      words of a plane
 *   n_tiles, cap           int       in      nothing is drawn where the pairs exceed cap
 *                                            (bin.cl: the frame runs again)
 *   width, height, tiles_x int       in
 *   key_min     float                in      keys below it lie beyond the far plane
 *
 * The visibility is read by the shading stage (shade.cl), which intersects each pixel's ray
 * with its triangle for the barycentrics (raster.h ray_barycentrics).
 */
#include "common.h"

/* Coverage is exact and the same on every device: no a * b + c is contracted into one rounding
 * here (clshade/reference/raster.py repeats this arithmetic and gets the same pixels). */
#pragma OPENCL FP_CONTRACT OFF

#ifndef CUTOUT
#define CUTOUT 0
#endif
#ifndef BLEND
#define BLEND 0
#endif
#define PEEL (CUTOUT || BLEND)      /* the visibility is peeled: a floor per pixel */

/* The tile's words as two planes of 32 bits: the depth key's bits (hi) and ~triangle (lo). */
typedef union { uintv v[TILE * TILE / LANES]; uint s[TILE * TILE]; } TilePlane;

/* Edge functions at a row's LANES pixel centres from their values r at the first: r + k a S */
#define EDGES(T, r, a) ((r) + CONVERT(T, (intv)LANE_IOTA) * ((T)(a) * SUBPIXEL))

/* Draw the tile's pieces into one sample's plane: its pixel centres moved by (dx, dy). */
INLINE void draw_tile(global const SetupTri *large, global const int *tile_start, global const int *tile_list,
                      global ulong *vis, global const ulong *peel_floor, int tile, int tx, int ty, int nx, int ny,
                      const int width, const float key_min, int dx, int dy)
{
    TilePlane hi, lo;
#if PEEL
    TilePlane below_hi, below_lo;       /* peeling (cutout.cl): only words below the floor */
#endif
    for (int y = 0; y < TILE; ++y)
        for (int x = 0; x < TILE; ++x) {
            bool in = x < nx && y < ny;
            ulong w = in ? vis[(ty + y) * width + tx + x] : 0;
            hi.s[y * TILE + x] = (uint)(w >> 32);
            lo.s[y * TILE + x] = (uint)w;
#if PEEL
            ulong f = in ? peel_floor[(ty + y) * width + tx + x] : 0;
            below_hi.s[y * TILE + x] = (uint)(f >> 32);
            below_lo.s[y * TILE + x] = (uint)f;
#endif
        }

    for (int i = tile_start[tile]; i < tile_start[tile + 1]; ++i) {
        SetupTri t = large[tile_list[i]];
        uint id = 0xffffffffu - (uint)t.tri;                  /* the word's low half */
        int y0 = MAX_(t.y0, ty), y1 = MIN_(t.y1, ty + ny - 1);
        int c0 = (MAX_(t.x0, tx) - tx) / LANES, c1 = (MIN_(t.x1, tx + nx - 1) - tx) / LANES;
        for (int y = y0; y <= y1; ++y) {
            long py = (long)y * SUBPIXEL + SUBPIXEL / 2 + dy;
            for (int c = c0; c <= c1; ++c) {
                long px = (long)(tx + c * LANES) * SUBPIXEL + SUBPIXEL / 2 + dx;
                long r0 = t.a[0] * px + (t.b[0] * py + t.c[0]);
                long r1 = t.a[1] * px + (t.b[1] * py + t.c[1]);
                long r2 = t.a[2] * px + (t.b[2] * py + t.c[2]);
                /* 32 bits hold the row's values where |r| < 2^30 and (LANES - 1) |a| S < 2^30 */
                long lim = 1L << 30, alim = lim / (SUBPIXEL * LANES);
                intv in;
                floatv e0f, e1f, e2f;
                if (MAX_(MAX_(r0, -r0), MAX_(MAX_(r1, -r1), MAX_(r2, -r2))) < lim
                    && MAX_(MAX_(t.a[0], -t.a[0]), MAX_(MAX_(t.a[1], -t.a[1]), MAX_(t.a[2], -t.a[2]))) < alim) {
                    intv e0 = EDGES(int, (int)r0, t.a[0]), e1 = EDGES(int, (int)r1, t.a[1]);
                    intv e2 = EDGES(int, (int)r2, t.a[2]);
                    in = (e0 | e1 | e2) >= 0;                         /* inside all three edges */
                    if (!ANY(in)) continue;
                    e0f = CONVERT(float, e0); e1f = CONVERT(float, e1); e2f = CONVERT(float, e2);
                } else {
                    longv e0 = EDGES(long, r0, t.a[0]), e1 = EDGES(long, r1, t.a[1]);
                    longv e2 = EDGES(long, r2, t.a[2]);
                    in = LOW_INT((e0 | e1 | e2) >= 0);
                    if (!ANY(in)) continue;
                    e0f = long_to_floatv(e0); e1f = long_to_floatv(e1); e2f = long_to_floatv(e2);
                }
                floatv key = (e0f * t.key[0] + e1f * t.key[1] + e2f * t.key[2]) * t.inv_area;
                uintv kh = AS(uint, key) & 0x7fffffffu;               /* the word's high half */
                int at = (y - ty) * (TILE / LANES) + c;
                uintv h = hi.v[at], l = lo.v[at];
                intv wins = in & (key >= key_min) & ((kh > h) | ((kh == h) & (id > l)));   /* the larger word */
#if PEEL
                wins &= (kh < below_hi.v[at]) | ((kh == below_hi.v[at]) & (id < below_lo.v[at]));
#endif
                hi.v[at] = SELECT(h, kh, wins);
                lo.v[at] = SELECT(l, (uintv)(id), wins);
            }
        }
    }

    for (int y = 0; y < ny; ++y)
        for (int x = 0; x < nx; ++x) {
            ulong w = (ulong)hi.s[y * TILE + x] << 32 | lo.s[y * TILE + x];
            global ulong *v = vis + (ty + y) * width + tx + x;
            if (w != *v) *v = w;
        }
}

kernel void raster_tiles(global const SetupTri *large, global const int *tile_start,
                         global const int *tile_list, global ulong *vis_planes, global const ulong *floor_planes,
                         global const int *sample_offsets, const int plane, const int n_tiles, const int cap,
                         const int width, const int height, const int tiles_x, const float key_min,
                         const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int tile = GLOBAL_ID;
    if (tile >= n_tiles || tile_start[n_tiles] > cap || tile_start[tile] == tile_start[tile + 1]) return;
    int tx = (tile % tiles_x) * TILE, ty = (tile / tiles_x) * TILE;
    int nx = MIN_(TILE, width - tx), ny = MIN_(TILE, height - ty);    /* its pixels in the image */
#ifdef PREFETCH
    /* the next tile's words into the cache while this one is drawn, where it has pieces too
       (its rows are lines that setup's small triangles left in memory) */
    if (tile + 1 < n_tiles && tile_start[tile + 1] != tile_start[tile + 2] && tx + TILE < width)
        for (int s = 0; s < SAMPLES; ++s)
            for (int y = 0; y < ny; ++y) {
                global const ulong *row = vis_planes + s * plane + (ty + y) * width + tx + TILE;
                PREFETCH(row);
                PREFETCH(row + TILE - 1);
            }
#endif
    Samples sm = frame_samples(sample_offsets, plane);
    for (int s = 0; s < SAMPLES; ++s)
        draw_tile(large, tile_start, tile_list, vis_planes + s * plane, floor_planes + (PEEL ? s * plane : 0), tile,
                  tx, ty, nx, ny, width, key_min, SAMPLE_DX(sm, s), SAMPLE_DY(sm, s));
}
