/* raster.cl: the tiles' pass over the larger triangles, and the visibility buffer resolved.
 *
 * Visibility is one 64-bit word per pixel (pack_visibility in raster.h): the depth key's bits
 * over the complement of the triangle id. The larger word is the nearer triangle, and of
 * equal keys the smaller id, so nearest-wins is one max, the same in any order of arrival:
 * every run, launch shape and chunking gives the same image. 0 = background. Small triangles
 * were rasterized into it by setup.cl already.
 *
 * Both kernels work on LANES pixels per work-item. Their edge functions are 64-bit integers,
 * so the host builds this stage with half the shading stages' LANES in single precision
 * (clshade/ops.py raster_lanes): 64-bit lanes then fill the same register width, which is
 * what PoCL 3.0's LLVM 14 compiles correctly (long8 on an AVX2 target hangs or crashes it).
 *
 * kernel raster_tiles (one work-item per LANES pixels of a tile row, as vectors; work-groups of
 *                      one tile: TILE / LANES x TILE work-items)
 *   large       (S)        SetupTri  in      the larger set-up pieces
 *   tile_start  (tiles+1)  int       in      where each tile's list begins in tile_list
 *   tile_list   (pairs)    int       in      indices into large, grouped by tile
 *   vis         (H*W)      ulong     in/out  max with the tile's pieces (each pixel has one
 *                                            work-item: no atomics)
 *   floor       (H*W)      ulong     in      with CUTOUT: only words below it (cutout.cl)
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
                         const int width, const int height, const int tiles_x, const float key_min)
{
    /* work-item (gx, y): pixels x0 .. x0 + LANES - 1 of row y, in tile column x0 / TILE */
    int x0 = get_global_id(0) * LANES, y = get_global_id(1);
    if (y >= height) return;
    int tile = (y / TILE) * tiles_x + x0 / TILE;
    ulongv best, start;
    union { ulongv v; ulong s[LANES]; } lanes;
    for (int k = 0; k < LANES; ++k) lanes.s[k] = x0 + k < width ? vis[y * width + x0 + k] : 0;
    best = start = lanes.v;
#if CUTOUT
    /* peeling (cutout.cl): only words below the floor, behind the surface cut out there */
    for (int k = 0; k < LANES; ++k) lanes.s[k] = x0 + k < width ? floor[y * width + x0 + k] : 0;
    ulongv below = lanes.v;
#endif
    longv px = ((longv)LANE_IOTA + x0) * SUBPIXEL + SUBPIXEL / 2;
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

kernel void resolve_visibility(global const ulong *vis, global const int *tris,
                               global const float4 *clip, global int *vis_tri,
                               global real2 *vis_bary, const int width, const int height,
                               const int npix, const int16 rt)
{
    int first = get_global_id(0) * LANES;        /* LANES consecutive pixels per work-item */
    if (first >= npix) return;
    intv_lanes tri, px_lanes, py_lanes;
    int py = first / width, px = first - py * width;      /* one division per work-item, then steps */
    for (int k = 0; k < LANES; ++k) {
        int pix = min(first + k, npix - 1);
        ulong word = vis[pix];
        tri.s[k] = word == 0 ? -1 : (int)(0xffffffffu - (uint)word);
        if (first + k >= npix) {                          /* past the end: the last pixel again */
            px = (npix - 1) % width;
            py = (npix - 1) / width;
        }
        px_lanes.s[k] = px;
        py_lanes.s[k] = py;
        if (++px == width) {
            px = 0;
            ++py;
        }
    }
    intv covered = tri.v >= 0;
    realv b1 = 0, b2 = 0;
    if (ANY(covered)) {
        intv t = SELECT((intv)(0), tri.v, covered);
        /* the lanes' corners in clip space */
        floatv qx[3], qy[3], qz[3], qw[3];
        for (int i = 0; i < 3; ++i) {
            intv_lanes v = {gather_int(tris, t, 3, i)};
            union { floatv v; float s[LANES]; } x, y, z, w;
            for (int k = 0; k < LANES; ++k) {
                float4 q = clip[v.s[k]];
                x.s[k] = q.x; y.s[k] = q.y; z.s[k] = q.z; w.s[k] = q.w;
            }
            qx[i] = x.v; qy[i] = y.v; qz[i] = z.v;
            qw[i] = PROJECTION == PROJECTION_PERSPECTIVE ? w.v : (floatv)(1.0f);
        }
        intv inside = (intv)(-1);              /* in front of the near plane, in the guard band */
        for (int i = 0; i < 3; ++i)
            inside &= qz[i] >= -qw[i] && fabs(qx[i]) <= GUARD * qw[i] && fabs(qy[i]) <= GUARD * qw[i];

        /* unclipped: the exact fixed-point edge functions of the snapped corners (as setup.cl
           rasterized them) at the pixel centre, divided by each corner's w */
        longv X[3], Y[3];
        for (int i = 0; i < 3; ++i) snapv(qx[i], qy[i], qw[i], width, height, X + i, Y + i);
        longv px = CONVERT(long, px_lanes.v) * SUBPIXEL + SUBPIXEL / 2;
        longv py = CONVERT(long, py_lanes.v) * SUBPIXEL + SUBPIXEL / 2;
        realv e[3];
        for (int i = 0; i < 3; ++i) {
            int a = (i + 1) % 3, b = (i + 2) % 3;             /* the edge opposite vertex i */
            longv E = (X[b] - X[a]) * (py - Y[a]) - (Y[b] - Y[a]) * (px - X[a]);
            e[i] = long_to_realv(E) / convert_realv(qw[i]);
        }
        if (!ALL(inside)) {
            /* clipped: 2D homogeneous interpolation over the original corners */
            realv xn = (convert_realv(px_lanes.v) + (real)0.5) / (real)width * 2 - 1;
            realv yn = 1 - (convert_realv(py_lanes.v) + (real)0.5) / (real)height * 2;
            vec3v P = v3(xn, yn, (realv)(1));
            vec3v c[3];
            for (int i = 0; i < 3; ++i) c[i] = v3(convert_realv(qx[i]), convert_realv(qy[i]), convert_realv(qw[i]));
            maskv clipped = convert_maskv(!inside);
            for (int i = 0; i < 3; ++i)
                e[i] = SELECT(e[i], dotv(crossv(c[(i + 1) % 3], c[(i + 2) % 3]), P), clipped);
        }
        realv sum = e[0] + e[1] + e[2];
        b1 = e[1] / sum;
        b2 = e[2] / sum;
        maskv cov = convert_maskv(covered);
        b1 = SELECT((realv)(0), b1, cov);
        b2 = SELECT((realv)(0), b2, cov);
    }
    realv_lanes B1 = {b1}, B2 = {b2};
    for (int k = 0; k < LANES && first + k < npix; ++k) {
        vis_tri[first + k] = tri.s[k];
        vis_bary[first + k] = (real2)(B1.s[k], B2.s[k]);
    }
}
