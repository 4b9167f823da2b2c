/* setup.cl: near-plane and guard-band clipping, culling, triangle setup, and rasterization
 * of the small triangles.
 *
 * kernel setup_size
 *   out   (1)  int  out  sizeof(SetupTri), so the host can size its buffers
 *
 * kernel setup_triangles (one work-item per LANES consecutive input triangles)
 *   tris          (T*4)   int       in      vertex indices, counter-clockwise = front (rows of 4)
 *   cluster_away  (T/CLUSTER) uchar     in      with CLUSTER_CULL: 1 where the cluster faces away
 *                                           from the eye (clusters.cl, opencl/clusters.py); a
 *                                           work-item whose clusters all do returns at once
 *   window        (V)     int4      in      the vertices' window positions, depth keys and outcodes
 *                                           (transform.cl, raster.h window_vertices)
 *   pos           (V*4)   real      in      eye-relative vertex positions (rows of 4), and
 *   view_proj     float16           in      the transform's matrix: the clip-space corners of a
 *                                           triangle that is clipped (raster.h clip_position)
 *   tri_double_sided  (T)     uchar     in      1 = keep back faces (read only with TWO_SIDED)
 *   large         (cap)   SetupTri  out     the pieces too large to rasterize here, in any order
 *   n_large       (1)     int       in/out  how many (may exceed cap: the host then grows the
 *                                           buffer and runs again; the words below are a max,
 *                                           so running twice changes nothing)
 *   vis           (S*plane) ulong   in/out  visibility words (raster.cl), a plane per sample:
 *                                           small pieces are rasterized here with an atomic max
 *   peel_floor    (H*W)   ulong     in      with CUTOUT: only words below it are taken (the
 *                                           peeling of cut-out pixels, cutout.cl)
 *   vertex_used   (V)     uchar     out     with marks & 1: 1 at the corners of every triangle
 *                                           that may cover a pixel (zeroed before; the vertex
 *                                           lighting skips the rest)
 *   tri_used      (T)     uchar     out     with marks & 2: 1 at those triangles (face lighting)
 *   marks         int               in      which of the two to write: 1 vertex_used, 2 tri_used
 *                                           (an argument, not a define: a few stores, and a define
 *                                           rebuilt this stage, 1-1.5 s on PoCL, whenever a scene's
 *                                           shading modes changed)
 *   tri_translucent (T)   uchar     in      with BLEND: 1 = the triangle is blended (its material's
 *                                           opacity below 1)
 *   layer_pass    int               in      with BLEND: 0 draws the opaque triangles only, 1 the
 *                                           translucent ones only (renderer.py peels them)
 *   sample_offsets (2*SAMPLES) int  in      with SAMPLES > 1: each coverage sample's offset from the
 *                                           pixel centre in 1/SUBPIXEL pixels (scene/samples.py)
 *   plane         int               in      words of one sample's plane of vis and peel_floor
 *   cap, nt, width, height   int    in
 *   key_min       float             in      keys below it lie beyond the far plane
 *   rt            int16             in      runtime modes of the generic build (PROJECTION)
 *
 * A triangle is clipped (not dropped) against the near plane z >= -w and against the guard
 * band |x|, |y| <= GUARD w; the polygon left is fanned into at most 7 triangles. A piece whose
 * pixel bounding box holds at most SMALL_AREA pixels (most triangles of a dense mesh) walks
 * that box at once; this needs cl_khr_int64_extended_atomics, and SMALL_AREA = 0 sends every
 * piece to the tiles instead.
 *
 * Every sample's plane is drawn in the one pass (raster.h Samples): a sample at the pixel centre
 * plus (dx, dy) sees the snapped corners moved by minus that offset, whole sub-pixels, so the
 * edge functions stay exact and the reference (clshade/reference/raster.py) gets the same
 * words. Set-up pieces carry the union of their samples' boxes.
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
#ifndef CLUSTER_CULL
#define CLUSTER_CULL 0
#endif

#if SMALL_AREA > 0
#pragma OPENCL EXTENSION cl_khr_int64_base_atomics : enable
#pragma OPENCL EXTENSION cl_khr_int64_extended_atomics : enable
#endif

#if SMALL_AREA > 0
/* *v = max(*v, word), atomically, where now is a value of *v read just before (most words
 * lose against it, or win at once): a compare-and-swap from it, inline with clang's builtin
 * (no atomic at all where the word loses, and no second read where it wins); else OpenCL's
 * atom_max (PoCL's is a call, which spills every live vector around it). */
INLINE void max_word(volatile global ulong *v, ulong word, ulong now)
{
#if CLS_BUILTINS && __has_builtin(__atomic_compare_exchange_n)
    while (word > now && !__atomic_compare_exchange_n(v, &now, word, 1, __ATOMIC_RELAXED, __ATOMIC_RELAXED))
        ;                                       /* another work-item wrote first: now is its word */
#else
    if (word > now) atom_max(v, word);
#endif
}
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
                     int width, int height, const int projection, Samples sm)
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
    /* the union of the samples' boxes of pixel centres inside the bounds */
    long x0 = MAX_(-floor_sub(-(minx - sm.dx_max - SUBPIXEL / 2)), 0L);
    long x1 = MIN_(floor_sub(maxx - sm.dx_min - SUBPIXEL / 2), (long)width - 1);
    long y0 = MAX_(-floor_sub(-(miny - sm.dy_max - SUBPIXEL / 2)), 0L);
    long y1 = MIN_(floor_sub(maxy - sm.dy_min - SUBPIXEL / 2), (long)height - 1);
    if (x0 > x1 || y0 > y1) return 0;               /* no sample inside the bounds */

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

#if SMALL_AREA > 0
/* Rasterize a small piece into one sample's plane: its pixel centres moved by (dx, dy). */
INLINE void draw_small(SetupTri piece, volatile global ulong *vis, global const ulong *peel_floor, const int width,
                       const float key_min, int dx, int dy)
{
    /* walk the box with the edge functions stepped, not multiplied, from pixel to pixel */
    long step_x[3], row[3];
    long px = (long)piece.x0 * SUBPIXEL + SUBPIXEL / 2 + dx, py = (long)piece.y0 * SUBPIXEL + SUBPIXEL / 2 + dy;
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
#if PEEL
                    if (word >= peel_floor[y * width + x]) word = 0;         /* peeled: behind the cut only */
#endif
                    max_word(v, word, *v);
                }
            }
            e0 += step_x[0]; e1 += step_x[1]; e2 += step_x[2];
        }
        for (int i = 0; i < 3; ++i) row[i] += (long)piece.b[i] * SUBPIXEL;
    }
}
#endif

/* Rasterize a small piece now, into every sample's plane, or hand it to the tiles. */
INLINE void emit(SetupTri piece, global SetupTri *large, global int *n_large, const int cap,
                 volatile global ulong *vis, global const ulong *peel_floor, const int width,
                 const float key_min, Samples sm)
{
#if SMALL_AREA > 0
    if (IS_SMALL(piece)) {
        for (int s = 0; s < SAMPLES; ++s)
            draw_small(piece, vis + s * sm.plane, peel_floor + (PEEL ? s * sm.plane : 0), width, key_min,
                       SAMPLE_DX(sm, s), SAMPLE_DY(sm, s));
        return;
    }
#endif
    int slot = atomic_inc(n_large);
    if (slot < cap) large[slot] = piece;
}

/* Clip, set up and emit one triangle on its own (the scalar path: triangles that cross a
 * clipping plane, or whose box is too large for the lanes' 32-bit edge functions); returns
 * whether any piece of it may cover a pixel. */
INLINE int setup_scalar(int tri, float4 q0, float4 q1, float4 q2, int two_sided, global SetupTri *large,
                         global int *n_large, const int cap, volatile global ulong *vis,
                         global const ulong *peel_floor, const int width, const int height, const float key_min,
                         const int projection, Samples sample)
{
    int out_any = 0;
    float4 q[3] = {q0, q1, q2};
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < 5; ++k) out_any |= (plane_distance(k, q[i]) < 0) << k;
    SetupTri piece;
    int drawn = 0;
    if (!out_any) {                             /* nothing to clip */
        if (setup_one(&piece, tri, q0, q1, q2, two_sided, width, height, projection, sample)) {
            emit(piece, large, n_large, cap, vis, peel_floor, width, key_min, sample);
            drawn = 1;
        }
        return drawn;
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
        if (setup_one(&piece, tri, pq[0], pq[i], pq[i + 1], two_sided, width, height, projection, sample)) {
            emit(piece, large, n_large, cap, vis, peel_floor, width, key_min, sample);
            drawn = 1;
        }
    return drawn;
}

#if SMALL_AREA > 0
#include "setup_lanes.h"        /* the small triangles in lanes */
#endif

kernel void setup_triangles(global const int *tris, global const uchar *cluster_away, global const int4 *window,
                            global const real *pos, const float16 view_proj,
                            global const uchar *tri_double_sided, global SetupTri *large,
                            global int *n_large, volatile global ulong *vis,
                            global const ulong *peel_floor, global uchar *vertex_used,
                            global uchar *tri_used, const int marks, global const uchar *tri_translucent,
                            const int layer_pass, global const int *sample_offsets, const int plane, const int cap,
                            const int nt, const int width, const int height, const float key_min,
                            const int16 rt, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    /* LANES consecutive triangles per work-item */
    int first = GLOBAL_ID * LANES;
    if (first >= nt) return;
#if CLUSTER_CULL
    if (lanes_face_away(cluster_away, first, nt)) return;         /* seen from behind: no work at all */
#endif
    intv tri = lane_index(first, nt);
#if BLEND
    intv_lanes blended, tb = {tri};
    for (int k = 0; k < LANES; ++k) blended.s[k] = tri_translucent[tb.s[k]];
    intv this_pass = blended.v == layer_pass;  /* this pass's triangles only */
    if (!ANY(this_pass)) return;               /* none: no work at all */
#endif
    /* the corners as the transform left them: window positions, keys and outcodes */
    intv corner[3], X[3], Y[3], key_bits[3], out[3];
    triangle_corners(tris, tri, &corner[0], &corner[1], &corner[2]);
    UNROLL for (int i = 0; i < 3; ++i) gather_int4(window, corner[i], &X[i], &Y[i], &key_bits[i], &out[i]);
    floatv key[3] = {AS(float, key_bits[0]), AS(float, key_bits[1]), AS(float, key_bits[2])};
    intv two_sided = 0;
#if TWO_SIDED
    intv_lanes ds, tl = {tri};
    for (int k = 0; k < LANES; ++k) ds.s[k] = tri_double_sided[tl.s[k]];
    two_sided = ds.v;
#endif

    /* Trivially rejected when all three corners are outside one plane of the view volume;
       clipped when a corner is outside the near plane or the guard band (raster.h OUT_*). */
    intv out_all = out[0] & out[1] & out[2], out_any = out[0] | out[1] | out[2];
    intv clipped = (out_any & OUT_CLIP) != 0;
    intv live = (intv)LANE_IOTA + first < nt && (out_any & OUT_NONFINITE) == 0 && (out_all & OUT_VOLUME) == 0;
#if BLEND
    live &= this_pass;
#endif
    Samples sample = frame_samples(sample_offsets, plane);
    intv scalar = live, drawn = 0;
#if SMALL_AREA > 0
    /* most triangles: not clipped, small, in lanes */
    scalar = live & clipped;
    if (ANY(live & !clipped))
        scalar |= setup_lanes(&drawn, live & !clipped, tri, X, Y, key, two_sided, vis, peel_floor, width, height,
                              key_min, sample);
#endif
    if (!ANY(drawn | scalar)) return;
    if (ANY(scalar)) {                          /* the rest one at a time: clipped, or too large for the lanes */
        intv_lanes sl = {scalar}, dl = {drawn}, tl = {tri}, tw = {two_sided};
        for (int k = 0; k < LANES; ++k) {
            int t = tl.s[k];
            if (sl.s[k])
                dl.s[k] = setup_scalar(t, clip_position(pos, view_proj, tris[4 * t]),
                                       clip_position(pos, view_proj, tris[4 * t + 1]),
                                       clip_position(pos, view_proj, tris[4 * t + 2]), tw.s[k],
                                       large, n_large, cap, vis, peel_floor, width, height, key_min, PROJECTION,
                                       sample);
        }
        drawn = dl.v;
    }
    /* what the lighting stages need: the corners (Gouraud) or faces (flat) drawn, lane by lane
       in straight code from the corner vectors (kept as an array of lane unions for a loop, they
       were in memory for the whole kernel, a copy per work-item: cl/lanes.h UNROLL). The corners
       are read again, from cache, rather than kept in registers through the walk above. */
    if (marks & 1) {
        intv c[3];
        triangle_corners(tris, tri, &c[0], &c[1], &c[2]);
#define MARK_CORNERS(k) \
        if (LANE(drawn, k)) vertex_used[LANE(c[0], k)] = vertex_used[LANE(c[1], k)] = vertex_used[LANE(c[2], k)] = 1;
        EACH_LANE(MARK_CORNERS)
#undef MARK_CORNERS
    }
    if (marks & 2) {
#define MARK_FACE(k) if (LANE(drawn, k)) tri_used[LANE(tri, k)] = 1;
        EACH_LANE(MARK_FACE)
#undef MARK_FACE
    }
}
