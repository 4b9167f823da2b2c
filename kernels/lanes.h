/* lanes.h: precision, the lanes (LANES elements per work-item as vectors), and the
 * numerically stable helpers the lighting is written with.
 */
#ifndef CLSHADE_LANES_H
#define CLSHADE_LANES_H

/* ---- lanes: LANES pixels (vertices, faces) per work-item ----------------------------------
 * The shading stages give each work-item LANES consecutive pixels (or vertices, faces) and
 * compute them as `realv` vectors: PoCL vectorises explicit vector types (its builtins on a
 * vector cost one call for all lanes; the hot ones are inline below). LANES is a build option that follows the device (clshade/
 * probe.py): 16 where the compiler targets AVX-512, 8 on AVX2, 4 on SSE or NEON, 1 on GPUs
 * (one pixel per work-item is their own vector). The host checks each width on each device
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
#error "LANES is a build option: the host passes the device's width (clshade/probe.py)"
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
#if LANES > 1
#define DEF_FOLDS(T) \
    inline __attribute__((always_inline, overloadable)) int any_lanes(VEC(T) m) { FOLD_LANES(T, m, |) return f < 0; } \
    inline __attribute__((always_inline, overloadable)) int all_lanes(VEC(T) m) { FOLD_LANES(T, m, &) return f < 0; }
DEF_FOLDS(int)
DEF_FOLDS(long)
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

/* ---- precision ---------------------------------------------------------------------------- */
#ifdef CLS_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real;
typedef double2 real2;
typedef double3 real3;
typedef double4 real4;
typedef VEC(double) realv;
typedef VEC(long) maskv;         /* what a comparison of realv gives: -1 true, 0 false */
#define REAL_MAX DBL_MAX
#define REAL_SAFE_MIN 1e-290         /* squares above it keep full precision */
#define convert_realv(x) CONVERT(double, x)
#define convert_maskv(m) CONVERT(long, m)  /* an intv mask as a realv mask */
#else
typedef float real;
typedef float2 real2;
typedef float3 real3;
typedef float4 real4;
typedef floatv realv;
typedef intv maskv;
#define REAL_MAX FLT_MAX
#define REAL_SAFE_MIN 1e-30f
#define convert_realv(x) CONVERT(float, x)
#define convert_maskv(m) (m)
#endif

/* ---- scalar math without library calls ---------------------------------------------------
 * PoCL 3.0 as pip installs it compiles each OpenCL builtin (sqrt, fmax, rint, isfinite,
 * vload3 ...) to a call into its library that is never inlined, and a scalar call costs
 * 10-40x its arithmetic (measured: a loop of fmax 290 ms against 12 ms with clang's
 * __builtin_fmaxf; exp 1.5 s against 37 ms). The shading stages work on vectors (the lanes
 * below), where one call serves sixteen values; the scalar code left (setup, resolve) uses
 * these, which with CLS_BUILTINS (the host sets it for PoCL) are clang's __builtin_ forms:
 * LLVM intrinsics with the same IEEE results, inline. Elsewhere they are the builtins. */
#define INLINE inline __attribute__((always_inline))
#if CLS_BUILTINS
#ifdef CLS_DOUBLE
#define r_rint(x) __builtin_rint(x)
#else
#define r_rint(x) __builtin_rintf(x)
#endif
#define f_rint(x) __builtin_rintf(x)
#define r_isfinite(x) __builtin_isfinite(x)
#else
#define r_rint(x) rint(x)
#define f_rint(x) rint(x)
#define r_isfinite(x) isfinite(x)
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
INLINE realv min_or(realv a, real b) { return SELECT((realv)(b), a, a <= b); }
INLINE realv clamp01(realv a) { return SELECT((realv)(0), SELECT((realv)(1), a, a < 1), a > 0); }
INLINE vec3v fmin3v(vec3v a, real b) { return v3(min_or(a.x, b), min_or(a.y, b), min_or(a.z, b)); }
INLINE vec3v clamp01v(vec3v a) { return v3(clamp01(a.x), clamp01(a.y), clamp01(a.z)); }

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
INLINE vec3v gather3(global const real *p, intv idx)
{
    return v3(gather(p, idx, 3, 0), gather(p, idx, 3, 1), gather(p, idx, 3, 2));
}
INLINE intv gather_int(global const int *p, intv idx, int stride, int offset)
{
    intv out;
#define GATHER_LANE(k) LANE(out, k) = p[stride * LANE(idx, k) + offset];
    EACH_LANE(GATHER_LANE)
#undef GATHER_LANE
    return out;
}
/* Lanes from consecutive elements first..first+LANES-1; lanes past n read element n - 1. */
INLINE intv lane_index(int first, int n)
{
    return first + LANES <= n ? first + (intv)LANE_IOTA : min(first + (intv)LANE_IOTA, (intv)(n - 1));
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

/* 64-bit integer lanes as floats. LLVM 14 cannot select a vector long -> float conversion on
 * x86 without AVX-512DQ (it aborts: "Cannot select X86ISD::FILD"), so e = hi 2^24 + lo with
 * 0 <= lo < 2^24 is converted as two ints: hi 2^24 and lo are exact floats, and their sum is
 * rounded once, so the result is the correctly rounded conversion (equal to convert_float)
 * wherever |e| < 2^48; the rasterizer's edge functions stay below that up to 8192 pixels. */
INLINE floatv long_to_floatv(longv e)
{
    return CONVERT(float, LOW_INT(e >> 24)) * 16777216.0f + CONVERT(float, LOW_INT(e & 0xffffff));
}

/* ---- inline elementary functions ----------------------------------------------------------
 * PoCL's exp, log, fmin, fmax and clamp are out-of-line calls (exp and log held about a
 * quarter of the Phong shading stage's profile; inline, the stage gained under 1 ms at 1080p).
 * In single precision these are inline, in IEEE arithmetic throughout (no relaxed math: Inf and
 * NaN keep their meaning); double precision builds call the builtins. */

/* rint: |x| + 2^23 - 2^23 rounds to the nearest integer, ties to even, below 2^23; from 2^23 on
 * every float is an integer already. */
INLINE floatv rint_lanes(floatv x)
{
    floatv ax = AS(float, AS(int, x) & 0x7fffffff);
    floatv r = (ax + 8388608.0f) - 8388608.0f;
    r = SELECT(r, ax, ax >= 8388608.0f);
    return AS(float, AS(int, r) | (AS(int, x) & (int)0x80000000));
}

#ifdef CLS_DOUBLE
#define exp_lanes(y) exp(y)
#define log_lanes(x) log(x)
#else
/* e^y = 2^n e^r, n = rint(y / ln 2), r = y - n ln 2 with ln 2 in two parts (Cody and Waite:
 * n ln2_hi is exact, so r is y's own precision), |r| <= ln 2 / 2. e^r is its Taylor series to
 * r^7 / 7! (the rest is below 0.35^8 / 8! = 6e-9, a tenth of a float step); 2^n is built in two
 * halves from exponent bits, so that gradual underflow and overflow to Inf come out of the
 * product. Below -104 (under the smallest float) 0, above 89 Inf, NaN stays NaN. */
INLINE floatv exp_lanes(floatv y)
{
    floatv yc = SELECT(SELECT(y, -150.0f, y < -150.0f), 150.0f, y > 150.0f);   /* keeps k in range */
    floatv n = rint_lanes(yc * 1.44269504088896341f);
    floatv r = (y - n * 0.693359375f) + n * 2.12194440e-4f;
    floatv p = 1.0f + r * (1.0f + r * (0.5f + r * (1.0f / 6 + r * (1.0f / 24 + r * (1.0f / 120
               + r * (1.0f / 720 + r * (1.0f / 5040)))))));
    intv k = CONVERT(int, n), k1 = k >> 1, k2 = k - k1;          /* 2^n = 2^k1 2^k2 */
    floatv out = p * AS(float, (k1 + 127) << 23) * AS(float, (k2 + 127) << 23);
    out = SELECT(out, 0.0f, y < -104.0f);
    out = SELECT(out, INFINITY, y > 89.0f);
    return SELECT(out, y, y != y);
}

/* log x = k ln 2 + log m for x = 2^k m, m in [sqrt(1/2), sqrt(2)); with s = (m - 1) / (m + 1)
 * (m - 1 is exact), log m = 2 atanh s = 2 (s + s^3/3 + s^5/5 + s^7/7 + s^9/9) with the rest
 * below 2e-9 relative (|s| <= 0.172). Denormal x is scaled by 2^23 first; log 0 = -Inf,
 * log of a negative or NaN is NaN, log Inf = Inf. */
INLINE floatv log_lanes(floatv x)
{
    intv tiny = x < 1.17549435e-38f;
    floatv xs = SELECT(x, x * 8388608.0f, tiny);
    intv bits = AS(int, xs);
    intv k = ((bits >> 23) & 0xff) - SELECT((intv)(127), (intv)(150), tiny);
    floatv m = AS(float, (bits & 0x007fffff) | 0x3f800000);      /* [1, 2) */
    intv high = m > 1.41421356f;
    m = SELECT(m, m * 0.5f, high);
    k = SELECT(k, k + 1, high);
    floatv s = (m - 1.0f) / (m + 1.0f), s2 = s * s;
    floatv log_m = 2.0f * (s + s * s2 * (1.0f / 3 + s2 * (1.0f / 5 + s2 * (1.0f / 7 + s2 * (1.0f / 9)))));
    floatv kf = CONVERT(float, k);
    floatv out = kf * 0.693359375f + (log_m - kf * 2.12194440e-4f);
    out = SELECT(out, -INFINITY, x == 0.0f);
    out = SELECT(out, x, x == INFINITY);
    return SELECT(out, NAN, x < 0.0f || x != x);
}
#endif

/* ---- stable helpers ---------------------------------------------------------------------- */

/* |a| without overflow or underflow in the squares (as OpenCL's length): where the sum of
 * squares leaves the safe range, a is scaled by its largest component first. */
INLINE realv lengthv(vec3v a)
{
    realv s = dotv(a, a);
    realv plain = sqrt(s);
    maskv safe = s >= REAL_SAFE_MIN && s <= REAL_MAX;
    if (ALL(safe)) return plain;                              /* the common case */
    realv m = fmax(fabs(a.x), fmax(fabs(a.y), fabs(a.z)));
    vec3v u = scale3(a, 1 / m);
    realv scaled = SELECT((realv)(0), m * sqrt(dotv(u, u)), m > 0);
    return SELECT(scaled, plain, safe);
}

/* n / |n|, or `fallback` for a zero, denormal-length or non-finite vector. */
INLINE vec3v safe_normalize(vec3v n, vec3v fallback)
{
    realv len = lengthv(n);
    return select3(fallback, scale3(n, 1 / len), len > 0 && len <= REAL_MAX);
}

/* log(1 + x) from log alone: log(u) x / (u - 1) with u = fl(1 + x) cancels u's rounding
 * (Goldberg), so it stays accurate for tiny x. */
INLINE realv log1pv(realv x)
{
    realv u = 1 + x;
    return SELECT(log_lanes(u) * (x / (u - 1)), x, u == 1);
}

/* (1 - t)⁺ ^ e for t in [0, 2], with 0^0 := 1.
 * The caller passes t = 1 - cos directly (as |a - b|^2 / 2), so large exponents see the
 * small quantity t itself instead of the rounding left after subtracting from 1; log1p keeps
 * log(1 - t) accurate for tiny t. */
INLINE realv pow_one_minus(realv t, realv e)
{
    realv r = exp_lanes(e * log1pv(-t));
    r = SELECT(r, (realv)(0), t >= 1);       /* base (1 - t) <= 0 */
    return SELECT(r, (realv)(1), e == 0);    /* 0^0 := 1, and x^0 = 1 */
}

/* d = 1 / (s_c + s_l r + s_q r^2); a zero or underflowing denominator gives the largest
 * finite d, so the clamped result saturates instead of turning into Inf or NaN. */
INLINE realv attenuation(real3 k, realv r)
{
    realv denom = k.x + (k.y + k.z * r) * r;
    realv d = 1 / denom;
    return SELECT((realv)(REAL_MAX), d, denom > 0 && d <= REAL_MAX);
}


#endif
