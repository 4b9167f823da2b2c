/* gathers.h: the lanes' loads from and stores to other elements' records (included by lanes.h,
 * after the vec3v helpers): each lane reads or writes a row of its own triangle, vertex or
 * material.
 */
#ifndef CLSHADE_GATHERS_H
#define CLSHADE_GATHERS_H

/* Gathers: lane k reads p[stride * idx_k + offset] (the lanes' triangles or vertices differ). */
INLINE realv gather(global const real *p, intv idx, int stride, int offset)
{
    realv out;
#define GATHER_LANE(k) LANE(out, k) = p[stride * LANE(idx, k) + offset];
    EACH_LANE(GATHER_LANE)
#undef GATHER_LANE
    return out;
}
/* lane k's 3-vector at p[stride * idx_k + offset] (a field of a record) */
INLINE vec3v gather3_record(global const real *p, intv idx, int stride, int offset)
{
    return v3(gather(p, idx, stride, offset), gather(p, idx, stride, offset + 1), gather(p, idx, stride, offset + 2));
}
/* Rows of 4 to lanes: ROW(k) is lane k's 4-vector; x, y, z, w get its components, by shuffles
 * in registers after one vector load a lane (a gather of each component loads and inserts
 * every element on its own). Up to 8 lanes, two rows make an 8-vector h = x0 y0 z0 w0 x1 y1 z1
 * w1; the .even of two such are x0 z0 x1 z1 x2 z2 x3 z3, whose .even are the x and .odd the z
 * (the .odd give y and w). At 16 lanes, four rows make a 16-vector, whose .even.even are the x
 * (.odd.even y, .even.odd z, .odd.odd w). No vector is wider than 8 but at 16 lanes. */
#define PAIR(T8, ROW, a, b) ((T8)(ROW(a), ROW(b)))
#if LANES == 4
#define TRANSPOSE_ROWS(T8, T16, VT, ROW, x, y, z, w) { \
    T8 h0 = PAIR(T8, ROW, 0, 1), h1 = PAIR(T8, ROW, 2, 3); \
    T8 e = (T8)(h0.even, h1.even), o = (T8)(h0.odd, h1.odd); \
    x = e.even; y = o.even; z = e.odd; w = o.odd; }
#elif LANES == 8
#define TRANSPOSE_ROWS(T8, T16, VT, ROW, x, y, z, w) { \
    T8 h0 = PAIR(T8, ROW, 0, 1), h1 = PAIR(T8, ROW, 2, 3), h2 = PAIR(T8, ROW, 4, 5), h3 = PAIR(T8, ROW, 6, 7); \
    T8 e0 = (T8)(h0.even, h1.even), o0 = (T8)(h0.odd, h1.odd), e1 = (T8)(h2.even, h3.even), \
       o1 = (T8)(h2.odd, h3.odd); \
    x = (VT)(e0.even, e1.even); y = (VT)(o0.even, o1.even); z = (VT)(e0.odd, e1.odd); w = (VT)(o0.odd, o1.odd); }
#elif LANES == 16
#define TRANSPOSE_ROWS(T8, T16, VT, ROW, x, y, z, w) { \
    T16 g0 = (T16)(ROW(0), ROW(1), ROW(2), ROW(3)), g1 = (T16)(ROW(4), ROW(5), ROW(6), ROW(7)), \
        g2 = (T16)(ROW(8), ROW(9), ROW(a), ROW(b)), g3 = (T16)(ROW(c), ROW(d), ROW(e), ROW(f)); \
    x = (VT)(g0.even.even, g1.even.even, g2.even.even, g3.even.even); \
    y = (VT)(g0.odd.even, g1.odd.even, g2.odd.even, g3.odd.even); \
    z = (VT)(g0.even.odd, g1.even.odd, g2.even.odd, g3.even.odd); \
    w = (VT)(g0.odd.odd, g1.odd.odd, g2.odd.odd, g3.odd.odd); }
#endif

/* Lane k's 3-vector at p[stride * idx_k + offset .. + 2] where that starts a row of 4 reals
 * (stride and offset multiples of 4, the 4th real there to read) */
INLINE vec3v gather3_rows(global const real *p, intv idx, int stride, int offset)
{
#if LANES >= 4
    realv x, y, z, w;
#define ROW(k) (*(global const real4 *)(p + stride * LANE(idx, k) + offset))
    TRANSPOSE_ROWS(real8, real16, realv, ROW, x, y, z, w)
#undef ROW
    return v3(x, y, z);
#else
    return gather3_record(p, idx, stride, offset);
#endif
}

/* lane k's p[idx_k] as components: gather_float4 (the clip-space corners of texture.h
 * st_frame) and gather_int4 (the window records of setup.cl: raster.h window_vertices) */
#if LANES >= 4
#define DEF_GATHER4(T)                                                                            \
INLINE void gather_##T##4(global const T##4 *p, intv idx, T##v *x, T##v *y, T##v *z, T##v *w)      \
{                                                                                                 \
    TRANSPOSE_ROWS(T##8, T##16, T##v, ROW, *x, *y, *z, *w)                                        \
}
#define ROW(k) p[LANE(idx, k)]
#else
#define DEF_GATHER4(T)                                                                            \
INLINE void gather_##T##4(global const T##4 *p, intv idx, T##v *x, T##v *y, T##v *z, T##v *w)      \
{                                                                                                 \
    EACH_LANE(ROW_LANE)                                                                           \
}
#define ROW_LANE(k) { LANE(*x, k) = p[LANE(idx, k)].x; LANE(*y, k) = p[LANE(idx, k)].y; \
                      LANE(*z, k) = p[LANE(idx, k)].z; LANE(*w, k) = p[LANE(idx, k)].w; }
#endif
DEF_GATHER4(float)
DEF_GATHER4(int)
#undef DEF_GATHER4
#undef ROW
#undef ROW_LANE
INLINE intv gather_int(global const int *p, intv idx, int stride, int offset)
{
    intv out;
#define GATHER_LANE(k) LANE(out, k) = p[stride * LANE(idx, k) + offset];
    EACH_LANE(GATHER_LANE)
#undef GATHER_LANE
    return out;
}
/* lane k's triangle's corners from the index rows of 4 (the 4th unused: opencl/upload.py rows4) */
INLINE void triangle_corners(global const int *tris, intv t, intv *i0, intv *i1, intv *i2)
{
#if LANES >= 4
    intv unused;
#define ROW(k) (*(global const int4 *)(tris + 4 * LANE(t, k)))
    TRANSPOSE_ROWS(int8, int16, intv, ROW, *i0, *i1, *i2, unused)
#undef ROW
#else
    *i0 = gather_int(tris, t, 4, 0);
    *i1 = gather_int(tris, t, 4, 1);
    *i2 = gather_int(tris, t, 4, 2);
#endif
}
/* lane k's 3-vector of a buffer of them padded to rows of 4 (positions, normals, colours:
   opencl/upload.py rows4) */
INLINE vec3v gather3(global const real *p, intv idx) { return gather3_rows(p, idx, 4, 0); }
/* Lanes from consecutive elements first..first+LANES-1; lanes past n read element n - 1. */
INLINE intv lane_index(int first, int n)
{
    intv i = first + (intv)LANE_IOTA;
    return first + LANES <= n ? i : SELECT(i, (intv)(n - 1), i > n - 1);
}
/* Store lane k's colour to out[stride * (first + k) + offset], for lanes below n. */
INLINE void scatter3(global real *out, vec3v c, int first, int n, int stride, int offset)
{
    realv_lanes x = {c.x}, y = {c.y}, z = {c.z};
    for (int k = 0; k < LANES && first + k < n; ++k) {
        global real *o = out + stride * (first + k) + offset;
        o[0] = x.s[k]; o[1] = y.s[k]; o[2] = z.s[k];
    }
}

#endif
