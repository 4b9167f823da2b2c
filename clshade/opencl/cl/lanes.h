/* lanes.h: precision, the lanes (LANES elements per work-item as vectors), and their gathers;
 * lanes_math.h (included at the end) adds the elementary functions and stable helpers.
 */
#ifndef CLSHADE_LANES_H
#define CLSHADE_LANES_H

/* ---- lanes: LANES pixels (vertices, faces) per work-item ----------------------------------
 * The shading stages give each work-item LANES consecutive pixels (or vertices, faces) and
 * compute them as `realv` vectors: PoCL vectorises explicit vector types (the elementary
 * functions of lanes are inline, in lanes_math.h). LANES is a build option that follows the
 * device (clshade/opencl/probe.py): 16 where the compiler targets AVX-512, 8 on AVX2, 4 on SSE or
 * NEON, 1 on GPUs (one pixel per work-item is their own vector). The host checks each width on each device
 * in a child process first: on a target without AVX-512, PoCL 3.0 breaks on builtins of
 * 16-wide floats, and 8- or 16-wide doubles give wrong results or crash the compiler.
 * 3-vectors of lanes are `vec3v` (x, y, z as realv): structure of arrays. Branches become
 * selects; a branch on a condition that holds for all lanes (all outside a spot cone) still
 * skips the work.
 *
 * Scalar comparisons give 1 and vector ones -1 for true, and vector tests and picks read a
 * mask's sign bit, so lane code tests and picks through ANY, ALL and SELECT, which mean the
 * same at every width. */
#ifndef LANES
#error "LANES is a build option: the host passes the device's width (clshade/opencl/probe.py)"
#endif
#define CAT_(a, b) a##b
#define CAT(a, b) CAT_(a, b)
#if LANES == 1
#define VEC(t) t                             /* the scalar type itself */
#define ANY(m) ((m) != 0)
#define ALL(m) ((m) != 0)
#define SELECT(a, b, c) ((c) ? (b) : (a))
#define FIRST_LANE(v) (v)
#define LANE_IOTA (0)
#else
#define VEC(t) CAT(t, LANES)                 /* float8, int8, ... */
/* inline, not PoCL's out-of-line any(), all() and select(): a fold of the lanes' sign bits,
   and the vector ?: (which OpenCL defines as select) */
#define ANY(m) any_lanes(m)
#define ALL(m) all_lanes(m)
#define SELECT(a, b, c) ((c) ? (b) : (a))
#define FIRST_LANE(v) ((v).s0)
#if LANES == 2
#define LANE_IOTA (0, 1)
#define LANES_X2 4
#elif LANES == 4
#define LANE_IOTA (0, 1, 2, 3)
#define LANES_X2 8
#elif LANES == 8
#define LANE_IOTA (0, 1, 2, 3, 4, 5, 6, 7)
#define LANES_X2 16
#elif LANES == 16
#define LANE_IOTA (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15)
#else
#error "LANES must be 1, 2, 4, 8 or 16"
#endif
#endif
/* convert_float8(x), as_uint8(x), ... at the build's width */
#define CONVERT(t, x) CAT(convert_, VEC(t))(x)
#define AS(t, x) CAT(as_, VEC(t))(x)
/* The low 32 bits of each 64-bit lane, by a shuffle of the little-endian words: PoCL 3.0
 * (LLVM 14) on znver3 compiles convert_int8(long8) to zeros. */
#if LANES == 1
#define LOW_INT(x) ((int)(x))
#elif LANES == 16
#define LOW_INT(x) ((int16)(as_int16((x).lo).even, as_int16((x).hi).even))
#else
#define LOW_INT(x) (CAT(as_int, LANES_X2)(x).even)
#endif
#if LANES == 2
#define FOLD_LANES(T, m, op) T f = m.x op m.y;
#elif LANES == 4
#define FOLD_LANES(T, m, op) T##2 f2 = m.lo op m.hi; T f = f2.x op f2.y;
#elif LANES == 8
#define FOLD_LANES(T, m, op) T##4 f4 = m.lo op m.hi; T##2 f2 = f4.lo op f4.hi; T f = f2.x op f2.y;
#elif LANES == 16
#define FOLD_LANES(T, m, op) T##8 f8 = m.lo op m.hi; T##4 f4 = f8.lo op f8.hi; T##2 f2 = f4.lo op f4.hi; \
                             T f = f2.x op f2.y;
#endif
/* A mask's sign bits as the bits of an integer (bit k: lane k), in one instruction where the
   target has one: AVX-512's vpmovd2m (and vpmovq2m for 64-bit lanes), AVX's vmovmskps, SSE's
   movmskps. ANY and ALL are then a test of that integer (kortestw), where the fold below takes
   a dozen shuffles and ors; a light loop tests two or three masks a light. */
#ifndef __has_builtin
#define __has_builtin(x) 0
#endif
#if LANES == 16 && defined(__AVX512DQ__) && __has_builtin(__builtin_ia32_cvtd2mask512)
#define SIGN_BITS_INT(m) ((uint)__builtin_ia32_cvtd2mask512(m))
#elif LANES == 8 && defined(__AVX__) && __has_builtin(__builtin_ia32_movmskps256)
#define SIGN_BITS_INT(m) ((uint)__builtin_ia32_movmskps256(as_float8(m)))
#elif LANES == 4 && defined(__SSE__) && __has_builtin(__builtin_ia32_movmskps)
#define SIGN_BITS_INT(m) ((uint)__builtin_ia32_movmskps(as_float4(m)))
#endif
#if LANES == 8 && defined(__AVX512DQ__) && __has_builtin(__builtin_ia32_cvtq2mask512)
#define SIGN_BITS_LONG(m) ((uint)__builtin_ia32_cvtq2mask512(m))
#endif
#if LANES > 1
#define ALL_LANE_BITS ((uint)((1ul << LANES) - 1))
#define DEF_FOLDS(T) \
    static inline __attribute__((always_inline, overloadable)) int any_lanes(VEC(T) m) { FOLD_LANES(T, m, |) return f < 0; } \
    static inline __attribute__((always_inline, overloadable)) int all_lanes(VEC(T) m) { FOLD_LANES(T, m, &) return f < 0; }
#define DEF_SIGN_BITS(T, bits) \
    static inline __attribute__((always_inline, overloadable)) int any_lanes(VEC(T) m) { return bits(m) != 0; } \
    static inline __attribute__((always_inline, overloadable)) int all_lanes(VEC(T) m) { return bits(m) == ALL_LANE_BITS; }
#ifdef SIGN_BITS_INT
DEF_SIGN_BITS(int, SIGN_BITS_INT)
#else
DEF_FOLDS(int)
#endif
#ifdef SIGN_BITS_LONG
DEF_SIGN_BITS(long, SIGN_BITS_LONG)
#else
DEF_FOLDS(long)
#endif
#endif
/* Lane k of a vector as an lvalue or value, and F(k) for every lane k: gathers written with
   them build vectors in registers (insert and extract), where a union written lane by lane and
   read as a vector goes through memory and stalls on store forwarding. */
#if LANES == 1
#define LANE(v, k) (v)
#define EACH_LANE(F) F(0)
#else
#define LANE(v, k) ((v).s##k)
#if LANES == 2
#define EACH_LANE(F) F(0) F(1)
#elif LANES == 4
#define EACH_LANE(F) F(0) F(1) F(2) F(3)
#elif LANES == 8
#define EACH_LANE(F) F(0) F(1) F(2) F(3) F(4) F(5) F(6) F(7)
#else
#define EACH_LANE(F) F(0) F(1) F(2) F(3) F(4) F(5) F(6) F(7) F(8) F(9) F(a) F(b) F(c) F(d) F(e) F(f)
#endif
#endif
typedef VEC(float) floatv;
typedef VEC(int) intv;
typedef VEC(long) longv;
typedef VEC(ulong) ulongv;
typedef VEC(uint) uintv;

/* bit k set where lane k of mask m is (at most 16 lanes: a uint), for a loop over the lanes
   that hold something: while (b) { k = CTZ(b); b &= b - 1; ... } */
#if LANES == 1
#define LANE_BITS(m) ((uint)((m) != 0))
#else
#define LANE_BITS(m) lane_bits(m)
static inline __attribute__((always_inline)) uint lane_bits(intv m)
{
#ifdef SIGN_BITS_INT
    return SIGN_BITS_INT(m);                 /* m is a mask: its sign bits are the lanes' bits */
#else
    intv bits = (intv)LANE_IOTA;
    bits = (intv)(1) << bits & m;
    FOLD_LANES(int, bits, |)
    return (uint)f;
#endif
}
#endif

/* ---- precision ---------------------------------------------------------------------------- */
#ifdef CLS_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real;
typedef double2 real2;
typedef double3 real3;
typedef double4 real4;
typedef double8 real8;
typedef double16 real16;
typedef VEC(double) realv;
typedef VEC(long) maskv;         /* what a comparison of realv gives: -1 true, 0 false */
#define REAL_MAX DBL_MAX
#define REAL_SAFE_MIN 1e-290         /* squares above it keep full precision */
#define convert_realv(x) CONVERT(double, x)
#define realv_of_floats(x) CONVERT(double, x)   /* floatv lanes as realv */
#define convert_maskv(m) CONVERT(long, m)  /* an intv mask as a realv mask */
#else
typedef float real;
typedef float2 real2;
typedef float3 real3;
typedef float4 real4;
typedef float8 real8;
typedef float16 real16;
typedef floatv realv;
typedef intv maskv;
#define REAL_MAX FLT_MAX
#define REAL_SAFE_MIN 1e-30f
#define convert_realv(x) CONVERT(float, x)
#define realv_of_floats(x) (x)
#define convert_maskv(m) (m)
#endif

/* LANE_BITS of a comparison of realv (a maskv: 64-bit lanes in double precision) */
#if LANES == 1 || !defined(CLS_DOUBLE)
#define MASK_BITS(m) LANE_BITS(m)
#else
#define MASK_BITS(m) LANE_BITS(LOW_INT(m))
#endif

/* ---- scalar math without library calls ---------------------------------------------------
 * PoCL 3.0 as pip installs it compiles each OpenCL builtin (sqrt, fmax, rint, isfinite,
 * vload3 ...) to a call into its library that is never inlined, and a scalar call costs
 * 10-40x its arithmetic (measured: a loop of fmax 290 ms against 12 ms with clang's
 * __builtin_fmaxf; exp 1.5 s against 37 ms). The shading stages work on vectors (the lanes
 * below), where one call serves sixteen values; the scalar code left (setup, resolve) uses
 * these, which with CLS_BUILTINS (the host sets it for PoCL) are clang's __builtin_ forms:
 * LLVM intrinsics with the same IEEE results, inline. Elsewhere they are the builtins. */
#define INLINE static inline __attribute__((always_inline))
/* A loop of a few trips over corners or edges, unrolled before anything else: PoCL builds the
 * program with such loops still rolled, so the arrays they index stay in memory, and its
 * work-group loop then gives every work-item its own copy of them on the stack (setup.cl's
 * triangles: 148 -> 83 KB of stack a work-group, setup 18 -> 16 ms on the 1080p benchmark). */
#define UNROLL _Pragma("unroll")
/* PREFETCH(p): ask for the line at p before it is read, where the host sets CLS_PREFETCH (CPU
 * devices: opencl/programs.py device_options) and the compiler has clang's builtin; undefined
 * elsewhere. A hint: no result depends on it. */
#ifndef CLS_PREFETCH
#define CLS_PREFETCH 0
#endif
#if CLS_PREFETCH && defined(__has_builtin)
#if __has_builtin(__builtin_prefetch)
#define PREFETCH(p) __builtin_prefetch(p, 0, 3)
#endif
#endif
#if CLS_BUILTINS
#ifdef CLS_DOUBLE
#define r_rint(x) __builtin_rint(x)
#else
#define r_rint(x) __builtin_rintf(x)
#endif
#define f_rint(x) __builtin_rintf(x)
#define f_sqrt(x) __builtin_sqrtf(x)
#define r_isfinite(x) __builtin_isfinite(x)
#ifdef CLS_DOUBLE
#define r_sqrt(x) __builtin_sqrt(x)
#define r_fabs(x) __builtin_fabs(x)
#else
#define r_sqrt(x) __builtin_sqrtf(x)
#define r_fabs(x) __builtin_fabsf(x)
#endif
#else
#define r_rint(x) rint(x)
#define f_rint(x) rint(x)
#define f_sqrt(x) sqrt(x)
#define r_isfinite(x) isfinite(x)
#define r_sqrt(x) sqrt(x)
#define r_fabs(x) fabs(x)
#endif
/* the index of the lowest bit set in a nonzero uint */
#if CLS_BUILTINS
#define CTZ(b) __builtin_ctz(b)
#else
#define CTZ(b) popcount(((b) & (0u - (b))) - 1u)
#endif
#define MIN_(a, b) ((a) < (b) ? (a) : (b))
#define MAX_(a, b) ((a) > (b) ? (a) : (b))

/* the 3-vector at p[offset] of a record (offsets: defs.h) */
#define READ3(p, offset) ((real3)((p)[offset], (p)[(offset) + 1], (p)[(offset) + 2]))

/* ---- defaults for builds that leave a define out (a stage that does not use it) ---------- */
#ifndef HAS_ATTENUATION
#define HAS_ATTENUATION 1
#endif
#ifndef HAS_SPECULAR
#define HAS_SPECULAR 1
#endif
#ifndef HAS_LIGHT_AMBIENT
#define HAS_LIGHT_AMBIENT 1
#endif
#ifndef HAS_EMISSION
#define HAS_EMISSION 1
#endif
#ifndef HAS_GLOBAL_AMBIENT
#define HAS_GLOBAL_AMBIENT 1
#endif
#ifndef VERTEX_COLOR
#define VERTEX_COLOR 1
#endif
#ifndef TWO_SIDED
#define TWO_SIDED 1
#endif
#ifndef HAS_EXPOSURE
#define HAS_EXPOSURE 1
#endif
#ifndef HAS_LIGHT_RANGE
#define HAS_LIGHT_RANGE 0
#endif

typedef struct { realv x, y, z; } vec3v;      /* 3-vectors of lanes: structure of arrays */
typedef union { realv v; real s[LANES]; } realv_lanes;
typedef union { intv v; int s[LANES]; } intv_lanes;

INLINE vec3v v3(realv x, realv y, realv z) { vec3v r = {x, y, z}; return r; }
INLINE vec3v v3_uniform(real3 a) { return v3((realv)(a.x), (realv)(a.y), (realv)(a.z)); }
INLINE vec3v add3(vec3v a, vec3v b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
INLINE vec3v sub3(vec3v a, vec3v b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
INLINE vec3v scale3(vec3v a, realv s) { return v3(a.x * s, a.y * s, a.z * s); }
INLINE vec3v tint3(vec3v a, real3 c) { return v3(a.x * c.x, a.y * c.y, a.z * c.z); }
INLINE realv dotv(vec3v a, vec3v b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
INLINE vec3v crossv(vec3v a, vec3v b)
{
    return v3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
/* c ? b : a, lane by lane */
INLINE vec3v select3(vec3v a, vec3v b, maskv c)
{
    return v3(SELECT(a.x, b.x, c), SELECT(a.y, b.y, c), SELECT(a.z, b.z, c));
}
/* min(a, b) and clamp(a, 0, 1) inline (PoCL's fmin and clamp are calls); NaN gives b and 0, as
   fmin and fmax do */
INLINE realv min_or(realv a, real b) { return SELECT((realv)(b), a, a < b); }
INLINE realv clamp01(realv a)
{
    realv m = SELECT((realv)(0), a, a > 0);
    return SELECT((realv)(1), m, m < 1);
}
INLINE vec3v fmin3v(vec3v a, real b) { return v3(min_or(a.x, b), min_or(a.y, b), min_or(a.z, b)); }
INLINE vec3v clamp01v(vec3v a) { return v3(clamp01(a.x), clamp01(a.y), clamp01(a.z)); }

#include "gathers.h"            /* gather, gather3, triangle_corners, scatter3 ... */

/* 64-bit integer lanes as floats. LLVM 14 cannot select a vector long -> float conversion on
 * x86 without AVX-512DQ (it aborts: "Cannot select X86ISD::FILD"), so e = hi 2^24 + lo with
 * 0 <= lo < 2^24 is converted as two ints: hi 2^24 and lo are exact floats, and their sum is
 * rounded once, so the result is the correctly rounded conversion (equal to convert_float)
 * wherever |e| < 2^48; the rasterizer's edge functions stay below that up to 8192 pixels. */
INLINE floatv long_to_floatv(longv e)
{
    return CONVERT(float, LOW_INT(e >> 24)) * 16777216.0f + CONVERT(float, LOW_INT(e & 0xffffff));
}

#include "lanes_math.h"          /* inline elementary functions and the stable helpers */

#endif
