/* common.h: types, enums and the lighting and fog mathematics shared by every stage.
 *
 * Specialisation: every feature below is a -D define built by clshade/features.py. In a
 * specialised build they are literals, so a term the scene does not use is folded away and
 * light loops have compile-time trip counts. In the generic build (--no-specialize) the
 * HAS_* flags are 1 and the counts and modes name fields of the kernel argument `rt`.
 *
 * The enums here are mirrored by clshade/scene.py (tests/test_scene.py checks them).
 */
#ifndef CLSHADE_COMMON_H
#define CLSHADE_COMMON_H

/* ---- enums ------------------------------------------------------------------------------ */
#define LIGHT_DIRECTIONAL 0
#define LIGHT_POINT 1
#define LIGHT_SPOT 2

#define SHADING_FLAT 0
#define SHADING_GOURAUD 1
#define SHADING_PHONG 2

#define LIGHT_MODEL_LECTURE 0
#define LIGHT_MODEL_OPENGL 1

#define FOG_NONE 0
#define FOG_LINEAR 1
#define FOG_EXP 2
#define FOG_EXP2 3

#define FOG_DEPTH 0
#define FOG_RADIAL 1

#define FOG_PIXEL 0
#define FOG_VERTEX 1

#define PROJECTION_PERSPECTIVE 0
#define PROJECTION_ORTHOGRAPHIC 1

/* ---- record layouts (floats of type `real`) ---------------------------------------------- */
/* light k: position(3) direction(3) ambient(3) diffuse(3) specular(3) attenuation(3)
 *          spot_tmax spot_exponent, where spot_tmax = 1 - cos(cutoff) = 2 sin^2(cutoff / 2) */
#define LIGHT_STRIDE 20
/* material m: ambient(3) diffuse(3) specular(3) emissive(3) shininess vertex_color pad pad */
#define MATERIAL_STRIDE 16
/* fog parameters: color(3) start end density table_z0 table_z1 linear_scale, where
 * linear_scale = 1 / (end - start) from float64 on the host, clamped to +-REAL_MAX, and 0 for
 * the step start = end (so start and end that differ only below float32's range still give
 * the right side of the ramp) */
#define FOG_PARAMS 9
/* frame parameters: global_ambient(3) forward(3) background(3) */
#define PARAM_GLOBAL_AMBIENT 0
#define PARAM_FORWARD 1
#define PARAM_BACKGROUND 2

/* ---- lanes: LANES pixels (vertices, faces) per work-item ----------------------------------
 * The shading stages give each work-item LANES consecutive pixels (or vertices, faces) and
 * compute them as `realv` vectors: PoCL vectorises explicit vector types, and its vector exp,
 * log, sqrt, fmin, fmax and select cost one call for all lanes (measured: exp and log 0.4 ns a
 * lane against 2.5 ns scalar). LANES is a build option that follows the device (clshade/
 * probe.py): 16 where the compiler targets AVX-512, 8 on AVX2, 4 on SSE or NEON, 1 on GPUs
 * (one pixel per work-item is their own vector). The host checks each width on each device
 * in a child process first: on a target without AVX-512, PoCL 3.0 breaks on builtins of
 * 16-wide floats, and 8- or 16-wide doubles give wrong results or crash the compiler.
 * 3-vectors of lanes are `vec3v` (x, y, z as realv): structure of arrays. Branches become
 * selects; a branch on a condition that holds for all lanes (all outside a spot cone) still
 * skips the work.
 *
 * Scalar comparisons give 1 and vector ones -1 for true, and any(), all() and select() read a
 * vector mask's sign bit, so lane code tests and picks through ANY, ALL and SELECT, which
 * mean the same at every width. */
#ifndef LANES
#define LANES 16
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
#define ANY(m) any(m)
#define ALL(m) all(m)
#define SELECT(a, b, c) select(a, b, c)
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
#define convert_real3 convert_double3
#define convert_real convert_double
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
#define convert_real3 convert_float3
#define convert_real convert_float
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

/* a 3-vector from an array of reals (as vload3) */
#define LOAD3(i, p) ((real3)((p)[3 * (i)], (p)[3 * (i) + 1], (p)[3 * (i) + 2]))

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

/* Runtime parameters of the generic build: the defines NUM_*, LIGHT_MODEL, FOG_* may name
 * these fields (rt.s0 ...); a specialised build ignores the argument. */
#define RT_NUM_DIRECTIONAL s0
#define RT_NUM_POINT s1
#define RT_NUM_SPOT s2
#define RT_LIGHT_MODEL s3
#define RT_FOG_MODE s4
#define RT_FOG_DISTANCE s5
#define RT_FOG_EVALUATION s6
#define RT_FOG_TABLE s7
#define RT_PROJECTION s8

typedef struct { realv x, y, z; } vec3v;
typedef union { realv v; real s[LANES]; } realv_lanes;
typedef union { intv v; int s[LANES]; } intv_lanes;

INLINE vec3v v3(realv x, realv y, realv z) { vec3v r = {x, y, z}; return r; }
INLINE vec3v v3_uniform(real3 a) { return v3((realv)(a.x), (realv)(a.y), (realv)(a.z)); }
INLINE vec3v add3(vec3v a, vec3v b) { return v3(a.x + b.x, a.y + b.y, a.z + b.z); }
INLINE vec3v sub3(vec3v a, vec3v b) { return v3(a.x - b.x, a.y - b.y, a.z - b.z); }
INLINE vec3v mul3(vec3v a, vec3v b) { return v3(a.x * b.x, a.y * b.y, a.z * b.z); }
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
INLINE vec3v fmin3v(vec3v a, real b) { return v3(fmin(a.x, b), fmin(a.y, b), fmin(a.z, b)); }
INLINE vec3v clamp01v(vec3v a) { return v3(clamp(a.x, (real)0, (real)1), clamp(a.y, (real)0, (real)1),
                                           clamp(a.z, (real)0, (real)1)); }

/* Gathers: lane k reads p[stride * idx_k + offset] (the lanes' triangles or vertices differ). */
INLINE realv gather(global const real *p, intv idx, int stride, int offset)
{
    intv_lanes i = {idx};
    realv_lanes out;
    for (int k = 0; k < LANES; ++k) out.s[k] = p[stride * i.s[k] + offset];
    return out.v;
}
INLINE vec3v gather3(global const real *p, intv idx)
{
    return v3(gather(p, idx, 3, 0), gather(p, idx, 3, 1), gather(p, idx, 3, 2));
}
INLINE intv gather_int(global const int *p, intv idx, int stride, int offset)
{
    intv_lanes i = {idx}, out;
    for (int k = 0; k < LANES; ++k) out.s[k] = p[stride * i.s[k] + offset];
    return out.v;
}
/* Lanes from consecutive elements first..first+LANES-1; lanes past n read element n - 1. */
INLINE intv lane_index(int first, int n)
{
    intv_lanes out;
    for (int k = 0; k < LANES; ++k) out.s[k] = min(first + k, n - 1);
    return out.v;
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
INLINE realv long_to_realv(longv e)
{
    return convert_realv(LOW_INT(e >> 24)) * (real)16777216 + convert_realv(LOW_INT(e & 0xffffff));
}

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
    return SELECT(log(u) * (x / (u - 1)), x, u == 1);
}

/* (1 - t)⁺ ^ e for t in [0, 2], with 0^0 := 1.
 * The caller passes t = 1 - cos directly (as |a - b|^2 / 2), so large exponents see the
 * small quantity t itself instead of the rounding left after subtracting from 1; log1p keeps
 * log(1 - t) accurate for tiny t. */
INLINE realv pow_one_minus(realv t, realv e)
{
    realv r = exp(e * log1pv(-t));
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

/* ---- the lighting equation (SPEC section 1 and 2) ------------------------------------------ */

typedef struct {
    vec3v ambient, diffuse, specular, emissive;
    realv shininess;
} Material;

/* The lanes' materials; with per-vertex colours the vertex colour replaces ambient and
 * diffuse. One load for all lanes where they share a material (the common case). */
INLINE Material load_material(global const real *materials, intv m, vec3v vertex_color)
{
    Material mat;
    if (ALL(m == FIRST_LANE(m))) {
        global const real *r = materials + FIRST_LANE(m) * MATERIAL_STRIDE;
        mat.ambient = v3_uniform(LOAD3(0, r));
        mat.diffuse = v3_uniform(LOAD3(1, r));
        mat.specular = v3_uniform(LOAD3(2, r));
        mat.emissive = v3_uniform(LOAD3(3, r));
        mat.shininess = (realv)(r[12]);
    } else {
        mat.ambient = v3(gather(materials, m, MATERIAL_STRIDE, 0), gather(materials, m, MATERIAL_STRIDE, 1),
                         gather(materials, m, MATERIAL_STRIDE, 2));
        mat.diffuse = v3(gather(materials, m, MATERIAL_STRIDE, 3), gather(materials, m, MATERIAL_STRIDE, 4),
                         gather(materials, m, MATERIAL_STRIDE, 5));
        mat.specular = v3(gather(materials, m, MATERIAL_STRIDE, 6), gather(materials, m, MATERIAL_STRIDE, 7),
                          gather(materials, m, MATERIAL_STRIDE, 8));
        mat.emissive = v3(gather(materials, m, MATERIAL_STRIDE, 9), gather(materials, m, MATERIAL_STRIDE, 10),
                          gather(materials, m, MATERIAL_STRIDE, 11));
        mat.shininess = gather(materials, m, MATERIAL_STRIDE, 12);
    }
#if VERTEX_COLOR
    maskv use = gather(materials, m, MATERIAL_STRIDE, 13) != 0;
    mat.ambient = select3(mat.ambient, vertex_color, use);
    mat.diffuse = select3(mat.diffuse, vertex_color, use);
#endif
    return mat;
}

/* One light's contribution at points p (eye-relative world space) with unit normals n and
 * unit view vectors v. `type` is a literal at every call site, so each loop gets its own code.
 * Every term is non-negative and the sum is clamped to [0, 1] afterwards, so clamping a
 * light's contribution at 2 changes nothing, and keeps d = REAL_MAX from producing Inf. */
INLINE vec3v one_light(const int type, const int model, global const real *L,
                       vec3v p, vec3v n, vec3v v, Material m)
{
    vec3v l;
    realv r = 0;
    if (type == LIGHT_DIRECTIONAL) {
        l = v3_uniform(-LOAD3(1, L));
    } else {
        vec3v to_light = sub3(v3_uniform(LOAD3(0, L)), p);
        r = lengthv(to_light);
        l = select3(n, scale3(to_light, 1 / r), r > 0);      /* light on the surface: l = n */
    }

    /* spot: c_spot = ((-l . s_dir)⁺)^s_exp inside the cone, with 1 - (-l . s_dir) = |l + s_dir|^2 / 2 */
    realv c_spot = 1;
    if (type == LIGHT_SPOT) {
        vec3v a = add3(l, v3_uniform(LOAD3(1, L)));
        realv t = (real)0.5 * dotv(a, a);
        maskv inside = t <= L[18];                           /* -l . s_dir >= cos(s_cut) */
        if (!ANY(inside)) return v3((realv)(0), (realv)(0), (realv)(0));
        c_spot = SELECT((realv)(0), pow_one_minus(t, (realv)(L[19])), inside);
    }

    realv d = 1;
#if HAS_ATTENUATION
    if (type != LIGHT_DIRECTIONAL) d = attenuation(LOAD3(5, L), r);
#endif

    realv n_dot_l = dotv(n, l);
    vec3v diffuse = scale3(tint3(m.diffuse, LOAD3(3, L)), fmax(n_dot_l, (real)0));     /* Lambert */

    vec3v specular = v3((realv)(0), (realv)(0), (realv)(0));
#if HAS_SPECULAR
    vec3v l_plus_v = add3(l, v);
    realv len_lv = lengthv(l_plus_v);
    vec3v h = scale3(l_plus_v, 1 / len_lv);                  /* Blinn half vector */
    vec3v n_minus_h = sub3(n, h);
    realv t = (real)0.5 * dotv(n_minus_h, n_minus_h);        /* 1 - n . h */
    maskv lit = len_lv > 0;                                  /* l + v = 0: no highlight */
    if (model == LIGHT_MODEL_OPENGL) lit = lit && n_dot_l > 0;
    realv s = SELECT((realv)(0), pow_one_minus(t, m.shininess), lit);
    specular = scale3(tint3(m.specular, LOAD3(4, L)), s);
#endif

    vec3v ambient = v3((realv)(0), (realv)(0), (realv)(0));
#if HAS_LIGHT_AMBIENT
    ambient = tint3(m.ambient, LOAD3(2, L));
#endif

    vec3v c;
    if (model == LIGHT_MODEL_LECTURE)
        c = add3(ambient, fmin3v(scale3(add3(diffuse, specular), d), 2));
    else
        c = fmin3v(scale3(add3(add3(ambient, diffuse), specular), d), 2);
    return scale3(c, c_spot);
}

/* i_tot = a_glob m_amb + m_emi + sum over lights, clamped to [0, 1]. Lights are stored
 * directional first, then point, then spot. */
INLINE vec3v lighting(vec3v p, vec3v n, vec3v v, Material m, global const real *lights,
                      real3 global_ambient, const int n_dir, const int n_point, const int n_spot,
                      const int model)
{
    vec3v c = v3((realv)(0), (realv)(0), (realv)(0));
#if HAS_EMISSION
    c = add3(c, m.emissive);                                 /* emission */
#endif
#if HAS_GLOBAL_AMBIENT
    c = add3(c, tint3(m.ambient, global_ambient));           /* global ambient */
#endif
    for (int k = 0; k < n_dir; ++k)
        c = add3(c, one_light(LIGHT_DIRECTIONAL, model, lights + k * LIGHT_STRIDE, p, n, v, m));
    for (int k = 0; k < n_point; ++k)
        c = add3(c, one_light(LIGHT_POINT, model, lights + (n_dir + k) * LIGHT_STRIDE, p, n, v, m));
    for (int k = 0; k < n_spot; ++k)
        c = add3(c, one_light(LIGHT_SPOT, model, lights + (n_dir + n_point + k) * LIGHT_STRIDE, p, n, v, m));
    return clamp01v(c);
}

/* View vectors from p (eye-relative) to the eye at the origin. */
INLINE vec3v view_vector(vec3v p, real3 forward)
{
    return safe_normalize(scale3(p, (realv)(-1)), v3_uniform(-forward));
}

/* +1 where the triangle with corner p0 and geometric normal g faces the eye, else -1. */
INLINE realv facing(vec3v g, vec3v p0, real3 forward, const int projection)
{
    realv s = projection == PROJECTION_PERSPECTIVE ? -dotv(g, p0) : -dotv(g, v3_uniform(forward));
    return SELECT((realv)(1), (realv)(-1), s < 0);
}

/* ---- fog (SPEC section 4) ------------------------------------------------------------------- */

/* Fog distance z_p of eye-relative points p: |z| in eye space, or Euclidean distance. */
INLINE realv fog_distance(const int distance, vec3v p, real3 forward)
{
    return distance == FOG_DEPTH ? fabs(dotv(p, v3_uniform(forward))) : lengthv(p);
}

/* fog_factor f(z), clamped to [0, 1]. fog: the FOG_PARAMS record */
INLINE realv fog_factor(const int mode, realv z, global const real *fog)
{
    real start = fog[3], end = fog[4], density = fog[5], scale = fog[8];
    realv f = 1;
    if (mode == FOG_LINEAR) {
        if (scale == 0) f = SELECT((realv)(0), (realv)(1), z <= start);   /* start = end: a step */
        else f = (end - z) * scale;                                        /* (end - z) / (end - start) */
    } else if (mode == FOG_EXP) {
        f = exp(-density * z);
    } else if (mode == FOG_EXP2) {
        realv u = density * z;
        f = exp(-(u * u));
    }
    return clamp(f, (real)0, (real)1);
}

/* f from a table of n samples evenly spaced over [z0, z1], linearly interpolated; the end
 * values outside. */
INLINE realv fog_lookup(global const real *table, int n, realv z, global const real *fog)
{
    real z0 = fog[6], z1 = fog[7];
    realv s = clamp((z - z0) / (z1 - z0) * (real)(n - 1), (real)0, (real)(n - 1));
    s = SELECT((realv)(0), s, s == s);                          /* NaN: the first entry */
    intv i = min(CONVERT(int, s), n - 2);
    realv w = s - convert_realv(i);
    realv f0 = gather(table, i, 1, 0), f1 = gather(table, i, 1, 1);
    return f0 + w * (f1 - f0);
}

/* The fog factor as the build asks for it: exact, or from the table. */
INLINE realv fog_at(const int mode, const int use_table, realv z, global const real *fog,
                    global const real *table, int table_n)
{
    if (use_table) return fog_lookup(table, table_n, z, fog);
    return fog_factor(mode, z, fog);
}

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

/* Window position of clip-space point q in fixed point (1/SUBPIXEL pixel), y down, pixel
 * centres at .5: the vertex snapping that coverage is exact for. */
INLINE void snap(float4 q, int width, int height, const int projection, long *X, long *Y)
{
    float iw = 1.0f / (projection == PROJECTION_PERSPECTIVE ? q.w : 1.0f);
    float sx = (q.x * iw * 0.5f + 0.5f) * (float)width;
    float sy = (0.5f - q.y * iw * 0.5f) * (float)height;
    *X = (long)f_rint(sx * (float)SUBPIXEL);
    *Y = (long)f_rint(sy * (float)SUBPIXEL);
}

/* Visibility words: the depth key's bits (a non-negative float orders as its bits) over the
 * complement of the triangle id, so the larger word is the nearer triangle and, of equal
 * keys, the smaller id. 0 = background. */
INLINE ulong pack_visibility(float key, int tri)
{
    return ((ulong)(as_uint(key) & 0x7fffffffu) << 32) | (ulong)(0xffffffffu - (uint)tri);
}


#endif
