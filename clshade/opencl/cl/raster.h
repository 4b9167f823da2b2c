/* raster.h: the rasterizer's records and its fixed-point conventions, shared by setup.cl and
 * raster.cl.
 */
#ifndef CLSHADE_RASTER_H
#define CLSHADE_RASTER_H

#include "lanes.h"

/* ---- rasterizer records -------------------------------------------------------------------- */
/* Sub-pixel precision of the fixed-point rasterizer: 1/SUBPIXEL of a pixel. */
#define SUBPIXEL_BITS 8
#define SUBPIXEL (1 << SUBPIXEL_BITS)
/* Guard band: triangles are clipped to |x|, |y| <= GUARD w in clip space, which keeps the
 * fixed-point edge functions inside 64-bit integers for images up to 16384 pixels. */
#define GUARD 4.0f

/* Triangles whose pixel bounding box holds at most SMALL_AREA pixels are rasterized by the
 * work-item that sets them up (setup.cl); larger ones are binned into tiles. 0: tiles only. */
#ifndef SMALL_AREA
#define SMALL_AREA 0
#endif
#define IS_SMALL(t) (SMALL_AREA > 0 && ((t).x1 - (t).x0 + 1) * ((t).y1 - (t).y0 + 1) <= SMALL_AREA)

/* A screen-space triangle ready for rasterization (one per clipped piece of a triangle).
 * Edge function i is E_i(x, y) = a[i] x + b[i] y + c[i] in fixed point at pixel centres; a
 * pixel is covered when all three are >= 0 (the top-left rule is folded into c). */
typedef struct {
    long c[3];
    int a[3], b[3];
    int tri;                 /* original triangle, -1 = culled */
    int x0, y0, x1, y1;      /* covered pixel bounding box, inclusive */
    float inv_area;          /* 1 / (2 * area) in fixed point units */
    float key[3];            /* depth key per vertex (larger = nearer): 1/w, or (1 - z_ndc)/2 */
} SetupTri;

/* ---- back-face culling by cluster (clusters.cl makes the verdicts, clusters.py derives the test) -- */

/* Whether every cluster holding the triangles first .. first + LANES - 1 (below nt) faces away,
 * by the clusters' verdicts (clusters.cl) */
INLINE bool lanes_face_away(global const uchar *cluster_away, int first, int nt)
{
    int last = MIN_(first + LANES, nt) - 1;
    for (int c = first / CLUSTER; c <= last / CLUSTER; ++c)
        if (!cluster_away[c]) return false;
    return true;
}

/* ---- coverage samples (clshade/scene/samples.py) ------------------------------------------ */
/* With SAMPLES > 1 the rasterizing stages draw every sample's plane of the visibility in one
 * pass: sample s sees the triangles moved by minus its offset (sample_offsets[2 s], [2 s + 1],
 * in 1/SUBPIXEL pixels), which adds A dx + B dy to an edge function's value. A piece's box is
 * the union of its samples' boxes. With one sample the offsets are 0 and every loop over the
 * samples is one trip: the code of one sample. */
#ifndef SAMPLES
#define SAMPLES 1
#endif
typedef struct {
    global const int *offsets;    /* (dx, dy) of each sample */
    int plane;                    /* words of a plane of the visibility */
    int dx_min, dx_max, dy_min, dy_max;
} Samples;

#if SAMPLES > 1
#define SAMPLE_DX(sm, s) ((sm).offsets[2 * (s)])
#define SAMPLE_DY(sm, s) ((sm).offsets[2 * (s) + 1])
#else
#define SAMPLE_DX(sm, s) 0
#define SAMPLE_DY(sm, s) 0
#endif

/* The samples of a frame, with the extremes of their offsets (the union boxes' margins). */
INLINE Samples frame_samples(global const int *offsets, int plane)
{
    Samples sm = {offsets, plane, 0, 0, 0, 0};
    for (int s = 0; s < SAMPLES; ++s) {
        sm.dx_min = MIN_(sm.dx_min, SAMPLE_DX(sm, s));
        sm.dx_max = MAX_(sm.dx_max, SAMPLE_DX(sm, s));
        sm.dy_min = MIN_(sm.dy_min, SAMPLE_DY(sm, s));
        sm.dy_max = MAX_(sm.dy_max, SAMPLE_DY(sm, s));
    }
    return sm;
}

/* Row (a, b, c, d) of view_proj m (row-major 4x4: eye-relative world -> clip) applied to (x, y, z, 1):
 * one formula for a point and for lanes, its operations in one order (the transform's lanes and
 * setup's clipped triangles get the same bits) */
#define VIEW_PROJ_ROW(m, a, b, c, d, x, y, z) ((m).a * (x) + (m).b * (y) + (m).c * (z) + (m).d)

/* Vertex v's clip-space position from its eye-relative position (rows of 4 reals) */
INLINE float4 clip_position(global const real *pos, const float16 m, int v)
{
#pragma OPENCL FP_CONTRACT OFF
    float x = (float)pos[4 * v], y = (float)pos[4 * v + 1], z = (float)pos[4 * v + 2];
    return (float4)(VIEW_PROJ_ROW(m, s0, s1, s2, s3, x, y, z), VIEW_PROJ_ROW(m, s4, s5, s6, s7, x, y, z),
                    VIEW_PROJ_ROW(m, s8, s9, sa, sb, x, y, z), VIEW_PROJ_ROW(m, sc, sd, se, sf, x, y, z));
}

/* Window position of clip-space point (x, y, w) in fixed point (1/SUBPIXEL pixel), y down,
 * pixel centres at .5, as whole floats sx, sy: the vertex snapping that coverage is exact for.
 * One formula for a point (RINT f_rint) and for lanes (rint_lanes), its operations in one
 * order: w = 1 for an orthographic projection. */
#define SNAP_FLOATS(x, y, w, width, height, RINT, sx, sy) {                             \
    __typeof__(x) iw_ = 1.0f / (w);                                                      \
    sx = RINT(((x) * iw_ * 0.5f + 0.5f) * (float)(width) * (float)SUBPIXEL);             \
    sy = RINT((0.5f - (y) * iw_ * 0.5f) * (float)(height) * (float)SUBPIXEL); }

/* snap of one point, as integers */
INLINE void snap(float4 q, int width, int height, const int projection, long *X, long *Y)
{
#pragma OPENCL FP_CONTRACT OFF
    float sx, sy;
    SNAP_FLOATS(q.x, q.y, projection == PROJECTION_PERSPECTIVE ? q.w : 1.0f, width, height, f_rint, sx, sy);
    *X = (long)sx;
    *Y = (long)sy;
}

/* ---- the rasterizer's view of a vertex (transform.cl writes it, setup.cl reads it) --------- */
/* Outcode bits: outside one plane of the view volume (a triangle with its three corners outside
 * the same one is rejected), outside the near plane or the guard band (a triangle with a corner
 * there is clipped), and a NaN or Inf coordinate (a triangle with one draws nothing). */
#define OUT_X_POS 1
#define OUT_X_NEG 2
#define OUT_Y_POS 4
#define OUT_Y_NEG 8
#define OUT_Z_POS 16
#define OUT_Z_NEG 32
#define OUT_VOLUME 63
#define OUT_CLIP 64
#define OUT_NONFINITE 128

/* The lanes' vertices as setup reads them, once a vertex rather than once a corner: their
 * outcodes, and (X, Y, key) where a vertex is inside the near plane and the guard band (so X
 * and Y fit 32 bits: |X| < 2.5 W SUBPIXEL): snap's window position and the depth key (1/w, or
 * (1 - z_ndc)/2). Elsewhere they are 0, and setup clips the triangle from its clip-space corners. */
INLINE void window_vertices(floatv qx, floatv qy, floatv qz, floatv qw, int width, int height,
                            const int projection, intv *X, intv *Y, intv *key_bits, intv *outcode)
{
#pragma OPENCL FP_CONTRACT OFF
#define OUT_IF(bit, c) SELECT((intv)(0), (intv)(bit), c)
    floatv g = GUARD * qw, sum = qx + qy + qz + qw;     /* sum: NaN or Inf in any coordinate, or too large */
    intv out = OUT_IF(OUT_X_POS, qx > qw) | OUT_IF(OUT_X_NEG, qx < -qw) | OUT_IF(OUT_Y_POS, qy > qw)
               | OUT_IF(OUT_Y_NEG, qy < -qw) | OUT_IF(OUT_Z_POS, qz > qw) | OUT_IF(OUT_Z_NEG, qz < -qw)
               | OUT_IF(OUT_CLIP, qz + qw < 0 || g - qx < 0 || g + qx < 0 || g - qy < 0 || g + qy < 0)
               | OUT_IF(OUT_NONFINITE, (AS(int, sum) & 0x7fffffff) >= 0x7f800000);
#undef OUT_IF
    intv ok = (out & (OUT_CLIP | OUT_NONFINITE)) == 0;
    /* a harmless vertex where nothing is read (no conversion out of range) */
    floatv x = SELECT((floatv)(0), qx, ok), y = SELECT((floatv)(0), qy, ok), z = SELECT((floatv)(0), qz, ok);
    floatv w = projection == PROJECTION_PERSPECTIVE ? SELECT((floatv)(1), qw, ok) : (floatv)(1);
    floatv sx, sy;
    SNAP_FLOATS(x, y, w, width, height, rint_lanes, sx, sy);
    floatv key = projection == PROJECTION_PERSPECTIVE ? 1.0f / w : 0.5f * (1.0f - z);
    *X = SELECT((intv)(0), CONVERT(int, sx), ok);
    *Y = SELECT((intv)(0), CONVERT(int, sy), ok);
    *key_bits = SELECT((intv)(0), AS(int, key), ok);
    *outcode = out;
}

/* Visibility words: the depth key's bits (a non-negative float orders as its bits) over the
 * complement of the triangle id, so the larger word is the nearer triangle and, of equal
 * keys, the smaller id. 0 = background. */
INLINE ulong pack_visibility(float key, int tri)
{
    return ((ulong)(as_uint(key) & 0x7fffffffu) << 32) | (ulong)(0xffffffffu - (uint)tri);
}

/* pack_visibility of LANES keys and triangles at once */
INLINE ulongv pack_visibility_lanes(floatv key, intv tri)
{
    return (CONVERT(ulong, AS(uint, key) & 0x7fffffffu) << 32) | CONVERT(ulong, (uintv)(0xffffffffu) - AS(uint, tri));
}

/* ---- reading the visibility: triangle and barycentrics per pixel -------------------------- */

/* The pixel coordinates (x, y) of pixels first .. first + LANES - 1 of an image `width` wide
 * (the last pixel again past npix): one division for the work-item, then steps along the row. */
INLINE void pixel_coords(int first, int npix, int width, intv *px, intv *py)
{
    int last = npix - 1, y = MIN_(first, last) / width, x = MIN_(first, last) - y * width;
    if (x + LANES <= width && first + LANES - 1 <= last) {      /* the lanes on one row: the common case */
        *px = x + (intv)LANE_IOTA;
        *py = (intv)(y);
        return;
    }
    intv_lanes pl, ql;
    for (int k = 0; k < LANES; ++k) {
        pl.s[k] = x;
        ql.s[k] = y;
        if (first + k < last && ++x == width) {
            x = 0;
            ++y;
        }
    }
    *px = pl.v;
    *py = ql.v;
}

/* The lanes' triangles at pixels first .. first + LANES - 1 (the last pixel again past npix),
 * from their visibility words; -1 = background. */
INLINE intv pixel_triangles(global const ulong *vis, int first, int npix)
{
    ulongv word;
    if (first + LANES <= npix) {
        word = *(global const ulongv *)(vis + first);      /* aligned: first is a multiple of LANES */
    } else {
#define WORD_LANE(k) LANE(word, k) = vis[MIN_(first + 0x##k, npix - 1)];
        EACH_LANE(WORD_LANE)
#undef WORD_LANE
    }
    return (intv)(-1) - LOW_INT(AS(long, word));   /* ~(low 32 bits): the id, and -1 for word 0 */
}

/* The rays through the lanes' pixel centres, eye-relative: o + s d. params: the frame record,
 * whose ray fields are affine in the pixel's offset (u, v) from the image centre
 * (clshade/opencl/pack.py pixel_rays). */
INLINE void pixel_rays(global const real *params, int first, int npix, int width, int height,
                       const int projection, vec3v *o, vec3v *d)
{
#pragma OPENCL FP_CONTRACT OFF
    intv px, py;
    pixel_coords(first, npix, width, &px, &py);
    realv u = convert_realv(px) - (real)0.5 * (real)(width - 1);     /* exact */
    realv v = convert_realv(py) - (real)0.5 * (real)(height - 1);
    *d = add3(add3(v3_uniform(READ3(params, PARAM_RAY_DIRECTION)), scale3(v3_uniform(READ3(params, PARAM_RAY_DIRECTION_DU)), u)),
              scale3(v3_uniform(READ3(params, PARAM_RAY_DIRECTION_DV)), v));
    *o = v3((realv)(0), (realv)(0), (realv)(0));
    if (projection != PROJECTION_PERSPECTIVE)
        *o = add3(add3(v3_uniform(READ3(params, PARAM_RAY_ORIGIN)), scale3(v3_uniform(READ3(params, PARAM_RAY_ORIGIN_DU)), u)),
                  scale3(v3_uniform(READ3(params, PARAM_RAY_ORIGIN_DV)), v));
}

/* Barycentrics (b1, b2) where the rays o + s d meet the planes of the triangles (p0, p1, p2)
 * (Moeller and Trumbore 1997), with e1 = p1 - p0, e2 = p2 - p0, q = o - p0:
 *     det = e1 . (d x e2),   b1 = q . (d x e2) / det,   b2 = d . (q x e1) / det.
 * This is perspective-correct interpolation at the pixel centre, of the triangle as given (not
 * as snapped to sub-pixels), in either projection and whether or not the triangle was clipped.
 * A centre covered only through the snapping lies a fraction of a sub-pixel outside; it is
 * moved onto the triangle (b >= 0, b1 + b2 <= 1), and a ray parallel to the plane (det = 0,
 * or b1 + b2 beyond the range) takes the centroid: never NaN. */
INLINE void ray_barycentrics(vec3v p0, vec3v p1, vec3v p2, vec3v o, vec3v d, realv *b1, realv *b2)
{
#pragma OPENCL FP_CONTRACT OFF
    vec3v e1 = sub3(p1, p0), e2 = sub3(p2, p0), q = sub3(o, p0);
    vec3v h = crossv(d, e2);
    realv det = dotv(e1, h);
    realv u = dotv(q, h) / det, v = dotv(d, crossv(q, e1)) / det;
    u = SELECT((realv)(0), u, u > 0);                  /* NaN and negative: 0 */
    v = SELECT((realv)(0), v, v > 0);
    realv sum = u + v;
    maskv over = sum > 1;
    u = SELECT(u, u / sum, over);
    v = SELECT(v, v / sum, over);
    maskv parallel = sum > REAL_MAX;
    *b1 = SELECT(u, (realv)(1.0 / 3.0), parallel);
    *b2 = SELECT(v, (realv)(1.0 / 3.0), parallel);
}

/* The barycentrics (b1, b2) of the lanes' pixel centres in their triangles (p0, p1, p2). */
INLINE void pixel_barycentrics(global const real *params, int first, int npix, int width, int height,
                               const int projection, vec3v p0, vec3v p1, vec3v p2, realv *b1, realv *b2)
{
    vec3v o, d;
    pixel_rays(params, first, npix, width, height, projection, &o, &d);
    ray_barycentrics(p0, p1, p2, o, d, b1, b2);
}

/* The visible surface at the lanes' pixels, as the shading stage and the AOVs read it from the
 * lanes' triangles tri (pixel_triangles): t, each lane's triangle (0 on the background, whose
 * lanes compute triangle 0 and are replaced afterwards), its corners i0..i2 and their
 * eye-relative positions p0..p2, the barycentrics b0..b2 of the pixel centre (where its ray
 * meets the triangle) and the interpolated position p = b0 p0 + b1 p1 + b2 p2. */
INLINE void pixel_surface(global const int *tris, global const real *pos, global const real *params, intv tri,
                          int first, int npix, int width, int height, const int projection, intv *t, intv *i0,
                          intv *i1, intv *i2, vec3v *p0, vec3v *p1, vec3v *p2, realv *b0, realv *b1, realv *b2,
                          vec3v *p)
{
    *t = SELECT((intv)(0), tri, tri >= 0);
    triangle_corners(tris, *t, i0, i1, i2);
    *p0 = gather3(pos, *i0);
    *p1 = gather3(pos, *i1);
    *p2 = gather3(pos, *i2);
    pixel_barycentrics(params, first, npix, width, height, projection, *p0, *p1, *p2, b1, b2);
    *b0 = 1 - *b1 - *b2;
    *p = add3(add3(scale3(*p0, *b0), scale3(*p1, *b1)), scale3(*p2, *b2));
}



#endif
