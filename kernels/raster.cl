/* raster.cl: the tiles' pass over the larger triangles, and the visibility buffer resolved.
 *
 * Visibility is one 64-bit word per pixel (pack_visibility in common.h): the depth key's bits
 * over the complement of the triangle id. The larger word is the nearer triangle, and of
 * equal keys the smaller id, so nearest-wins is one max, the same in any order of arrival:
 * every run, launch shape and chunking gives the same image. 0 = background. Small triangles
 * were rasterized into it by setup.cl already.
 *
 * kernel raster_tiles (one work-item per pixel; work-groups of TILE x TILE = one tile)
 *   large       (S)        SetupTri  in      the larger set-up pieces
 *   tile_start  (tiles+1)  int       in      where each tile's list begins in tile_list
 *   tile_list   (pairs)    int       in      indices into large, grouped by tile
 *   vis         (H*W)      ulong     in/out  max with the tile's pieces (one work-item per
 *                                            pixel: no atomics)
 *   width, height, tiles_x int       in
 *   key_min     float                in      keys below it lie beyond the far plane
 *
 * kernel resolve_visibility (one work-item per pixel)
 *   vis         (H*W)      ulong     in
 *   tris        (T*3)      int       in
 *   clip        (V)        float4    in      clip-space vertex positions
 *   vis_tri     (H*W)      int       out     nearest triangle id, -1 = background
 *   vis_bary    (H*W)      real2     out     perspective-correct barycentrics (b1, b2) of the
 *                                            pixel centre in the original triangle
 *   width, npix            int       in
 *   rt          int16                in      runtime modes of the generic build (PROJECTION)
 *
 * The barycentrics come from the original triangle: where it needed no clipping, from the
 * exact fixed-point edge functions of its snapped corners (as setup.cl rasterized it) divided
 * by each corner's w; where it was clipped, by 2D homogeneous interpolation (Olano and Greer
 * 1997) over its clip-space corners c_i = (x_i, y_i, w_i): E_i(P) = (c_j x c_k) . P at
 * P = (x_ndc, y_ndc, 1), which holds whether or not a corner lies behind the eye. Either way
 * the pieces of a clipped triangle need carry none.
 */
#include "common.h"

#ifndef PROJECTION
#define PROJECTION PROJECTION_PERSPECTIVE
#endif

kernel void raster_tiles(global const SetupTri *large, global const int *tile_start,
                         global const int *tile_list, global ulong *vis, const int width,
                         const int height, const int tiles_x, const float key_min)
{
    int x = get_global_id(0), y = get_global_id(1);
    if (x >= width || y >= height) return;
    int pix = y * width + x;
    int tile = (y / TILE) * tiles_x + x / TILE;
    ulong best = vis[pix], start = best;
    for (int i = tile_start[tile]; i < tile_start[tile + 1]; ++i) {
        global const SetupTri *t = large + tile_list[i];
        if (x < t->x0 || x > t->x1 || y < t->y0 || y > t->y1) continue;
        ulong word = cover(*t, x, y, key_min);
        best = word > best ? word : best;
    }
    if (best != start) vis[pix] = best;
}

kernel void resolve_visibility(global const ulong *vis, global const int *tris,
                               global const float4 *clip, global int *vis_tri,
                               global real2 *vis_bary, const int width, const int height,
                               const int npix, const int16 rt)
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
    float4 q[3];
    for (int i = 0; i < 3; ++i) q[i] = clip[tris[3 * tri + i]];
    int x = pix % width, y = pix / width;
    real3 e;
    int inside = 1;                             /* in front of the near plane, in the guard band */
    for (int i = 0; i < 3; ++i)
        inside &= q[i].z >= -q[i].w && fabs(q[i].x) <= GUARD * q[i].w && fabs(q[i].y) <= GUARD * q[i].w;
    if (inside) {
        /* the triangle as set up: exact fixed-point edge functions at the pixel centre */
        long X[3], Y[3];
        for (int i = 0; i < 3; ++i) snap(q[i], width, height, PROJECTION, X + i, Y + i);
        long px = (long)x * SUBPIXEL + SUBPIXEL / 2, py = (long)y * SUBPIXEL + SUBPIXEL / 2;
        long E[3];
        for (int i = 0; i < 3; ++i) {
            int a = (i + 1) % 3, b = (i + 2) % 3;             /* the edge opposite vertex i */
            E[i] = (X[b] - X[a]) * (py - Y[a]) - (Y[b] - Y[a]) * (px - X[a]);
        }
        e = (real3)((real)E[0], (real)E[1], (real)E[2]);
        if (PROJECTION == PROJECTION_PERSPECTIVE)          /* perspective-correct: l_i / w_i */
            e *= (real3)(1 / (real)q[0].w, 1 / (real)q[1].w, 1 / (real)q[2].w);
    } else {
        /* clipped: 2D homogeneous interpolation over the original corners */
        real3 c[3];
        for (int i = 0; i < 3; ++i)
            c[i] = (real3)(q[i].x, q[i].y, PROJECTION == PROJECTION_PERSPECTIVE ? q[i].w : 1.0f);
        real3 P = (real3)(((real)x + (real)0.5) / (real)width * 2 - 1,
                          1 - ((real)y + (real)0.5) / (real)height * 2, 1);  /* pixel centre, NDC */
        e = (real3)(dot3(cross3(c[1], c[2]), P), dot3(cross3(c[2], c[0]), P),
                    dot3(cross3(c[0], c[1]), P));
    }
    e /= (e.x + e.y + e.z);
    vis_tri[pix] = tri;
    vis_bary[pix] = (real2)(e.y, e.z);
}
