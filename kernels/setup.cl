/* setup.cl: near-plane and guard-band clipping, culling, triangle setup, and rasterization
 * of the small triangles.
 *
 * kernel setup_size
 *   out   (1)  int  out  sizeof(SetupTri), so the host can size its buffers
 *
 * kernel setup_triangles (one work-item per input triangle)
 *   tris          (T*3)   int       in      vertex indices, counter-clockwise = front
 *   clip          (V)     float4    in      clip-space vertex positions
 *   double_sided  (T)     uchar     in      1 = keep back faces (read only with TWO_SIDED)
 *   large         (cap)   SetupTri  out     the pieces too large to rasterize here, in any order
 *   n_large       (1)     int       in/out  how many (may exceed cap: the host then grows the
 *                                           buffer and runs again; the words below are a max,
 *                                           so running twice changes nothing)
 *   vis           (H*W)   ulong     in/out  visibility words (raster.cl): small pieces are
 *                                           rasterized here with an atomic max
 *   floor         (H*W)   ulong     in      with CUTOUT: only words below it are taken (the
 *                                           peeling of cut-out pixels, cutout.cl)
 *   cap, nt, width, height   int    in
 *   key_min       float             in      keys below it lie beyond the far plane
 *   rt            int16             in      runtime modes of the generic build (PROJECTION)
 *
 * A triangle is clipped (not dropped) against the near plane z >= -w and against the guard
 * band |x|, |y| <= GUARD w; the polygon left is fanned into at most 7 triangles. A piece whose
 * pixel bounding box holds at most SMALL_AREA pixels (most triangles of a dense mesh) walks
 * that box at once; this needs cl_khr_int64_extended_atomics, and SMALL_AREA = 0 sends every
 * piece to the tiles instead.
 */
#include "common.h"

/* Coverage is exact and the same on every device: no a * b + c is contracted into one rounding
 * here (clshade/reference_raster.py repeats this arithmetic and gets the same pixels). */
#pragma OPENCL FP_CONTRACT OFF

#ifndef CUTOUT
#define CUTOUT 0
#endif

#if SMALL_AREA > 0
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable
#pragma OPENCL EXTENSION cl_khr_int64_extended_atomics : enable
#endif

#ifndef PROJECTION
#define PROJECTION PROJECTION_PERSPECTIVE
#endif

kernel void setup_size(global int *out) { out[0] = (int)sizeof(SetupTri); }

/* floor(a / SUBPIXEL): an arithmetic shift (OpenCL's >> on signed integers is arithmetic) */
INLINE long floor_sub(long a) { return a >> SUBPIXEL_BITS; }

/* Signed distance of clip-space point q to clipping plane k (inside >= 0). */
INLINE float plane_distance(int k, float4 q)
{
    switch (k) {
    case 0: return q.z + q.w;                 /* near */
    case 1: return GUARD * q.w - q.x;
    case 2: return GUARD * q.w + q.x;
    case 3: return GUARD * q.w - q.y;
    default: return GUARD * q.w + q.y;
    }
}

/* Project one triangle and fill *t; returns 0 (and leaves *t alone) if it covers no pixel. */
INLINE int setup_one(SetupTri *t, int tri, float4 q0, float4 q1, float4 q2, int two_sided,
                     int width, int height, const int projection)
{
    float4 q[3] = {q0, q1, q2};
    long X[3], Y[3];
    float key[3];
    for (int i = 0; i < 3; ++i) {
        snap(q[i], width, height, projection, X + i, Y + i);
        float iw = 1.0f / (projection == PROJECTION_PERSPECTIVE ? q[i].w : 1.0f);
        key[i] = projection == PROJECTION_PERSPECTIVE ? iw : 0.5f * (1.0f - q[i].z * iw);
    }
    long area2 = (X[1] - X[0]) * (Y[2] - Y[0]) - (Y[1] - Y[0]) * (X[2] - X[0]);
    if (area2 == 0) return 0;                       /* degenerate in window space */
    if (area2 > 0 && !two_sided) return 0;          /* back face (clockwise in NDC): culled */
    int o[3] = {0, 1, 2};
    if (area2 < 0) { o[1] = 2; o[2] = 1; area2 = -area2; }   /* make the interior positive */

    long minx = MIN_(X[0], MIN_(X[1], X[2])), maxx = MAX_(X[0], MAX_(X[1], X[2]));
    long miny = MIN_(Y[0], MIN_(Y[1], Y[2])), maxy = MAX_(Y[0], MAX_(Y[1], Y[2]));
    long x0 = MAX_(-floor_sub(-(minx - SUBPIXEL / 2)), 0L);
    long x1 = MIN_(floor_sub(maxx - SUBPIXEL / 2), (long)width - 1);
    long y0 = MAX_(-floor_sub(-(miny - SUBPIXEL / 2)), 0L);
    long y1 = MIN_(floor_sub(maxy - SUBPIXEL / 2), (long)height - 1);
    if (x0 > x1 || y0 > y1) return 0;               /* no pixel centre inside the bounds */

    for (int e = 0; e < 3; ++e) {
        /* edge e is opposite vertex e: from o[e+1] to o[e+2] */
        int ia = o[(e + 1) % 3], ib = o[(e + 2) % 3];
        long A = Y[ia] - Y[ib], B = X[ib] - X[ia];
        long dx = X[ib] - X[ia], dy = Y[ib] - Y[ia];
        int top_left = dy < 0 || (dy == 0 && dx > 0);
        t->a[e] = (int)A;
        t->b[e] = (int)B;
        t->c[e] = -(A * X[ia] + B * Y[ia]) - (top_left ? 0 : 1);
        t->key[e] = key[o[e]];
    }
    t->tri = tri;
    t->x0 = (int)x0; t->x1 = (int)x1; t->y0 = (int)y0; t->y1 = (int)y1;
    t->inv_area = 1.0f / (float)area2;
    return 1;
}

/* Rasterize a small piece now, or hand it to the tiles. */
INLINE void emit(SetupTri piece, global SetupTri *large, global int *n_large, const int cap,
                 volatile global ulong *vis, global const ulong *floor, const int width, const float key_min)
{
#if SMALL_AREA > 0
    if (IS_SMALL(piece)) {
        /* walk the box with the edge functions stepped, not multiplied, from pixel to pixel */
        long step_x[3], row[3];
        long px = (long)piece.x0 * SUBPIXEL + SUBPIXEL / 2, py = (long)piece.y0 * SUBPIXEL + SUBPIXEL / 2;
        for (int i = 0; i < 3; ++i) {
            step_x[i] = (long)piece.a[i] * SUBPIXEL;
            row[i] = piece.a[i] * px + piece.b[i] * py + piece.c[i];
        }
        for (int y = piece.y0; y <= piece.y1; ++y) {
            long e0 = row[0], e1 = row[1], e2 = row[2];
            for (int x = piece.x0; x <= piece.x1; ++x) {
                if ((e0 | e1 | e2) >= 0) {                 /* inside all three edges */
                    float key = ((float)e0 * piece.key[0] + (float)e1 * piece.key[1]
                                 + (float)e2 * piece.key[2]) * piece.inv_area;
                    if (key >= key_min) {
                        ulong word = pack_visibility(key, piece.tri);
                        volatile global ulong *v = vis + y * width + x;
#if CUTOUT
                        if (word >= floor[y * width + x]) word = 0;         /* peeled: behind the cut only */
#endif
                        if (word > *v) atom_max(v, word);   /* a plain read first: most lose */
                    }
                }
                e0 += step_x[0]; e1 += step_x[1]; e2 += step_x[2];
            }
            for (int i = 0; i < 3; ++i) row[i] += (long)piece.b[i] * SUBPIXEL;
        }
        return;
    }
#endif
    int slot = atomic_inc(n_large);
    if (slot < cap) large[slot] = piece;
}

kernel void setup_triangles(global const int *tris, global const float4 *clip,
                            global const uchar *double_sided, global SetupTri *large,
                            global int *n_large, volatile global ulong *vis,
                            global const ulong *floor, const int cap,
                            const int nt, const int width, const int height, const float key_min,
                            const int16 rt)
{
    int tri = get_global_id(0);
    if (tri >= nt) return;
    float4 q0 = clip[tris[3 * tri]], q1 = clip[tris[3 * tri + 1]], q2 = clip[tris[3 * tri + 2]];
    int two_sided = TWO_SIDED ? double_sided[tri] : 0;

    /* Outcodes: trivially rejected when all three are outside one frustum plane. */
    int out_all = 0x3f, out_any = 0;
    float4 q[3] = {q0, q1, q2};
    for (int i = 0; i < 3; ++i) {
        int code = (q[i].x > q[i].w) | (q[i].x < -q[i].w) << 1 | (q[i].y > q[i].w) << 2
                 | (q[i].y < -q[i].w) << 3 | (q[i].z > q[i].w) << 4 | (q[i].z < -q[i].w) << 5;
        out_all &= code;
        int clip_code = 0;
        for (int k = 0; k < 5; ++k) clip_code |= (plane_distance(k, q[i]) < 0) << k;
        out_any |= clip_code;
    }
    if (out_all) return;
    for (int i = 0; i < 3; ++i)                 /* NaN or Inf coordinates: nothing to draw */
        if (!r_isfinite(q[i].x + q[i].y + q[i].z + q[i].w)) return;

    SetupTri piece;
    if (!out_any) {                             /* the common case: nothing to clip */
        if (setup_one(&piece, tri, q0, q1, q2, two_sided, width, height, PROJECTION))
            emit(piece, large, n_large, cap, vis, floor, width, key_min);
        return;
    }

    /* Sutherland-Hodgman against the planes the triangle crosses. */
    float4 pq[9], nq[9];
    pq[0] = q0; pq[1] = q1; pq[2] = q2;
    int n = 3;
    for (int k = 0; k < 5 && n > 0; ++k) {
        if (!(out_any & (1 << k))) continue;
        int m = 0;
        for (int i = 0; i < n; ++i) {
            int j = (i + 1) % n;
            float di = plane_distance(k, pq[i]), dj = plane_distance(k, pq[j]);
            if (di >= 0) nq[m++] = pq[i];
            if ((di >= 0) != (dj >= 0)) nq[m++] = pq[i] + (di / (di - dj)) * (pq[j] - pq[i]);
        }
        n = m;
        for (int i = 0; i < n; ++i) pq[i] = nq[i];
    }
    for (int i = 1; i + 1 < n; ++i)             /* fan the clipped polygon */
        if (setup_one(&piece, tri, pq[0], pq[i], pq[i + 1], two_sided, width, height, PROJECTION))
            emit(piece, large, n_large, cap, vis, floor, width, key_min);
}
