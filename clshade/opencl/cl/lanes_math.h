/* lanes_math.h: elementary functions of lanes, inline, and the numerically stable helpers the
 * lighting is written with (included by lanes.h).
 */
#ifndef CLSHADE_LANES_MATH_H
#define CLSHADE_LANES_MATH_H

/* ---- inline elementary functions ----------------------------------------------------------
 * PoCL 3.0 compiles OpenCL's builtins on vectors (sqrt, fabs, fmax, exp, log ...) to calls into
 * its library, and a call does more harm than its own cost: the x86 calling convention keeps no
 * vector register, so every live vector is spilled to the stack around each one (the Phong
 * shading stage had 39 calls to sqrt, 63 to fabs and 42 to fmax, and a fifth of its
 * instructions moved vectors to and from the stack). The functions below are inline, in IEEE
 * arithmetic throughout (no relaxed math: Inf and NaN keep their meaning). */

#ifndef __has_builtin
#define __has_builtin(x) 0
#endif

/* sqrt, correctly rounded: the instruction itself where the compiler targets x86 vectors of
 * the lanes' width (clang's target builtins), else the OpenCL builtin. */
#if LANES == 1 && CLS_BUILTINS && defined(CLS_DOUBLE)
#define sqrt_lanes(x) __builtin_sqrt(x)
#elif LANES == 1 && CLS_BUILTINS
#define sqrt_lanes(x) __builtin_sqrtf(x)
#elif !defined(CLS_DOUBLE) && LANES == 16 && defined(__AVX512F__) && __has_builtin(__builtin_ia32_sqrtps512)
#define sqrt_lanes(x) __builtin_ia32_sqrtps512(x, 4)        /* 4: the current rounding mode */
#elif !defined(CLS_DOUBLE) && LANES == 8 && defined(__AVX__) && __has_builtin(__builtin_ia32_sqrtps256)
#define sqrt_lanes(x) __builtin_ia32_sqrtps256(x)
#elif !defined(CLS_DOUBLE) && LANES == 4 && defined(__SSE__) && __has_builtin(__builtin_ia32_sqrtps)
#define sqrt_lanes(x) __builtin_ia32_sqrtps(x)
#elif defined(CLS_DOUBLE) && LANES == 8 && defined(__AVX512F__) && __has_builtin(__builtin_ia32_sqrtpd512)
#define sqrt_lanes(x) __builtin_ia32_sqrtpd512(x, 4)
#elif defined(CLS_DOUBLE) && LANES == 4 && defined(__AVX__) && __has_builtin(__builtin_ia32_sqrtpd256)
#define sqrt_lanes(x) __builtin_ia32_sqrtpd256(x)
#elif defined(CLS_DOUBLE) && LANES == 2 && defined(__SSE2__) && __has_builtin(__builtin_ia32_sqrtpd)
#define sqrt_lanes(x) __builtin_ia32_sqrtpd(x)
#else
#define sqrt_lanes(x) sqrt(x)
#endif

/* |x| (clears the sign bit) and fmax(a, b) (NaN gives the other argument, as fmax) */
#ifdef CLS_DOUBLE
INLINE realv fabs_lanes(realv x) { return AS(double, AS(long, x) & 0x7fffffffffffffffL); }
#else
INLINE realv fabs_lanes(realv x) { return AS(float, AS(int, x) & 0x7fffffff); }
#endif
INLINE realv fmax_lanes(realv a, realv b) { return SELECT(a, b, b > a || a != a); }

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

/* log x = k ln 2 + log m for x = 2^k m, m in [sqrt(1/2), sqrt(2)); with f = m - 1 (exact),
 * log m = f - f^2/2 + f^3 P(f), P of degree 8 fitted to log1p on that interval (relative
 * error 1.5e-9, a fortieth of a float step), so there is no division. Denormal x is scaled by
 * 2^23 first; log 0 = -Inf, log of a negative or NaN is NaN, log Inf = Inf. */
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
    floatv f = m - 1.0f, f2 = f * f;
    floatv f4 = f2 * f2;                             /* P in Estrin's form: short chains */
    floatv P = ((0.333333194f - 0.250000209f * f) + f2 * (0.200017214f - 0.166673630f * f))
               + f4 * (((0.142261550f - 0.124181733f * f) + f2 * (0.118542016f - 0.115964539f * f))
                       + f4 * 0.0672948137f);
    floatv log_m = f + f2 * (f * P - 0.5f);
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
    realv plain = sqrt_lanes(s);
    maskv safe = s >= REAL_SAFE_MIN && s <= REAL_MAX;
    if (ALL(safe)) return plain;                              /* the common case */
    realv m = fmax_lanes(fabs_lanes(a.x), fmax_lanes(fabs_lanes(a.y), fabs_lanes(a.z)));
    vec3v u = scale3(a, 1 / m);
    realv scaled = SELECT((realv)(0), m * sqrt_lanes(dotv(u, u)), m > 0);
    return SELECT(scaled, plain, safe);
}

/* a / |a|, or `fallback` where a = 0, and |a| in *len (as lengthv): a product by 1 / |a|
 * where every lane's square is in the safe range (the common case), else the careful way. */
INLINE vec3v direction_to(vec3v a, vec3v fallback, realv *len)
{
    realv s = dotv(a, a);
    if (ALL(s >= REAL_SAFE_MIN && s <= REAL_MAX)) {
        realv r = sqrt_lanes(s);
        *len = r;
        return scale3(a, 1 / r);
    }
    realv r = lengthv(a);
    *len = r;
    return select3(fallback, scale3(a, 1 / r), r > 0);
}

/* n / |n|, or `fallback` for a zero, denormal-length or non-finite vector. */
INLINE vec3v safe_normalize(vec3v n, vec3v fallback)
{
    realv len = lengthv(n);
    return select3(fallback, scale3(n, 1 / len), len > 0 && len <= REAL_MAX);
}

/* log(1 + x) for |x| <= 1 from log alone: with u = fl(1 + x) and c = x - (u - 1) its rounding
 * error (both exact for such x), log(1 + x) = log u + c / u to within c^2, and 1 / u is taken
 * as 2 - u (off by (1 - u)^2 / u, where c is at most half a float step): accurate for tiny x,
 * with no division. */
INLINE realv log1pv(realv x)
{
    realv u = 1 + x;
    return log_lanes(u) + (x - (u - 1)) * (2 - u);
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

/* e where it is an integer in [1, 128], else 0 (then (1 - t)^e takes exp and log) */
INLINE uint int_exponent(real e) { return e >= 1 && e <= 128 && e == r_rint(e) ? (uint)e : 0; }

/* b^e for an integer e in [1, 128], by repeated squaring: at most 14 products, against the two
 * dozen operations of exp and log. Each squaring doubles the relative error before it, so the
 * result is within 2e float steps of b's own value. The steps are written out: where e is a
 * compile-time constant (SHININESS_INT, SPOT_EXPONENT_INT: lighting.h) every test folds and
 * only the products are left, with the same products in the same order as for a run-time e. */
INLINE realv pow_int(realv b, uint e)
{
    realv r = (e & 1) ? b : (realv)(1);
#define POW_STEP(j) if (e >> j) { b = b * b; if ((e >> j) & 1) r = r * b; }   /* b = b0^(2^j) */
    POW_STEP(1) POW_STEP(2) POW_STEP(3) POW_STEP(4) POW_STEP(5) POW_STEP(6) POW_STEP(7)
#undef POW_STEP
    return r;
}
/* (1 - t)⁺ ^ e for such e and t in [0, 2]: within 2e float steps (rounding 1 - t included;
 * measured: 1.3e), at most 1.5e-5 relative at e = 128 against 1e-6 through exp and log: under
 * half a percent of an 8-bit step either way. */
INLINE realv pow_one_minus_int(realv t, uint e) { return SELECT(pow_int(1 - t, e), (realv)(0), t >= 1); }

/* d = 1 / (s_c + s_l r + s_q r^2); a zero or underflowing denominator gives the largest
 * finite d, so the clamped result saturates instead of turning into Inf or NaN. */
INLINE realv attenuation(real3 k, realv r)
{
    realv denom = k.x + (k.y + k.z * r) * r;
    realv d = 1 / denom;
    return SELECT((realv)(REAL_MAX), d, denom > 0 && d <= REAL_MAX);
}

#endif
