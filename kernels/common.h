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

/* ---- precision ---------------------------------------------------------------------------- */
#ifdef CLS_DOUBLE
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
typedef double real;
typedef double2 real2;
typedef double3 real3;
typedef double4 real4;
#define REAL_MAX DBL_MAX
#define REAL_SAFE_MIN 1e-290         /* squares above it keep full precision */
#define convert_real3 convert_double3
#define convert_real convert_double
#else
typedef float real;
typedef float2 real2;
typedef float3 real3;
typedef float4 real4;
#define REAL_MAX FLT_MAX
#define REAL_SAFE_MIN 1e-30f
#define convert_real3 convert_float3
#define convert_real convert_float
#endif

/* ---- math without library calls ----------------------------------------------------------
 * PoCL 3.0 as pip installs it compiles each OpenCL builtin (sqrt, fmax, exp, dot, vload3 ...)
 * to a call into its library that is never inlined, and a call costs 10-40x its arithmetic
 * (measured: a loop of fmax 290 ms against 12 ms with clang's __builtin_fmaxf; exp 1.5 s
 * against 37 ms; the call also stops PoCL's work-group vectoriser). With CLS_BUILTINS, which
 * the host sets for PoCL, the helpers below use clang's __builtin_ forms, which become LLVM
 * intrinsics: the same IEEE results (sqrt, fmin, fmax, fabs, floor, rint exact; exp and log
 * within 1 ulp, measured), inline. On other devices they are the OpenCL builtins. */
#define INLINE inline __attribute__((always_inline))
#if CLS_BUILTINS
#ifdef CLS_DOUBLE
#define R_(name) __builtin_##name
#else
#define R_(name) __builtin_##name##f
#endif
#define r_sqrt(x) R_(sqrt)(x)
#define r_exp(x) R_(exp)(x)
#define r_log(x) R_(log)(x)
#define r_fmin(a, b) R_(fmin)(a, b)
#define r_fmax(a, b) R_(fmax)(a, b)
#define r_fabs(x) R_(fabs)(x)
#define r_rint(x) R_(rint)(x)
#define f_rint(x) __builtin_rintf(x)
#define r_isfinite(x) __builtin_isfinite(x)
#else
#define r_sqrt(x) sqrt(x)
#define r_exp(x) exp(x)
#define r_log(x) log(x)
#define r_fmin(a, b) fmin(a, b)
#define r_fmax(a, b) fmax(a, b)
#define r_fabs(x) fabs(x)
#define r_rint(x) rint(x)
#define f_rint(x) rint(x)
#define r_isfinite(x) isfinite(x)
#endif
#define MIN_(a, b) ((a) < (b) ? (a) : (b))
#define MAX_(a, b) ((a) > (b) ? (a) : (b))

/* 3-vectors from and to arrays of reals (as vload3 / vstore3) */
#define LOAD3(i, p) ((real3)((p)[3 * (i)], (p)[3 * (i) + 1], (p)[3 * (i) + 2]))
#define STORE3(v, i, p) do { real3 v_ = (v); (p)[3 * (i)] = v_.x; (p)[3 * (i) + 1] = v_.y; \
                             (p)[3 * (i) + 2] = v_.z; } while (0)

INLINE real dot3(real3 a, real3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
/* |a| without overflow or underflow in the squares (as OpenCL's length): where the sum of
 * squares leaves the safe range, a is scaled by its largest component first. */
INLINE real length3(real3 a)
{
    real s = dot3(a, a);
    if (s >= REAL_SAFE_MIN && s <= REAL_MAX) return r_sqrt(s);     /* the common case */
    real m = r_fmax(r_fabs(a.x), r_fmax(r_fabs(a.y), r_fabs(a.z)));
    real3 u = a * (1 / m);
    return m > 0 ? m * r_sqrt(dot3(u, u)) : (real)0;
}
INLINE real3 cross3(real3 a, real3 b)
{
    return (real3)(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}
INLINE real3 fmin3(real3 a, real b) { return (real3)(r_fmin(a.x, b), r_fmin(a.y, b), r_fmin(a.z, b)); }
INLINE real clamp01(real x) { return r_fmin(r_fmax(x, (real)0), (real)1); }
INLINE real3 clamp01_3(real3 c) { return (real3)(clamp01(c.x), clamp01(c.y), clamp01(c.z)); }

/* log(1 + x) from log alone: log(u) x / (u - 1) with u = fl(1 + x) cancels u's rounding
 * (Goldberg), so it stays accurate for tiny x. */
INLINE real r_log1p(real x)
{
    real u = 1 + x;
    return u == 1 ? x : r_log(u) * (x / (u - 1));
}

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

typedef struct {
    real3 ambient, diffuse, specular, emissive;
    real shininess;
} Material;

/* Load material m; with per-vertex colours the vertex colour replaces ambient and diffuse. */
INLINE Material load_material(global const real *materials, int m, real3 vertex_color)
{
    global const real *r = materials + m * MATERIAL_STRIDE;
    Material mat;
    mat.ambient = LOAD3(0, r);
    mat.diffuse = LOAD3(1, r);
    mat.specular = LOAD3(2, r);
    mat.emissive = LOAD3(3, r);
    mat.shininess = r[12];
#if VERTEX_COLOR
    if (r[13] != 0) {
        mat.ambient = vertex_color;
        mat.diffuse = vertex_color;
    }
#endif
    return mat;
}

/* ---- stable helpers ---------------------------------------------------------------------- */

/* n / |n|, or `fallback` for a zero, denormal-length or non-finite vector. */
INLINE real3 safe_normalize(real3 n, real3 fallback)
{
    real len = length3(n);
    return (len > 0 && len <= REAL_MAX) ? n / len : fallback;
}

/* (1 - t)⁺ ^ e for t in [0, 2], with 0^0 := 1.
 * The caller passes t = 1 - cos directly (as |a - b|^2 / 2), so large exponents see the
 * small quantity t itself instead of the rounding left after subtracting from 1; log1p keeps
 * log(1 - t) accurate for tiny t. */
INLINE real pow_one_minus(real t, real e)
{
    if (e == 0) return 1;       /* 0^0 := 1, and x^0 = 1 */
    if (t >= 1) return 0;       /* base (1 - t) <= 0 */
    return r_exp(e * r_log1p(-t));
}

/* d = 1 / (s_c + s_l r + s_q r^2); a zero or underflowing denominator gives the largest
 * finite d, so the clamped result saturates instead of turning into Inf or NaN. */
INLINE real attenuation(real3 k, real r)
{
    real denom = k.x + (k.y + k.z * r) * r;
    real d = 1 / denom;
    return (denom > 0 && d <= REAL_MAX) ? d : REAL_MAX;
}

/* ---- the lighting equation (SPEC section 1 and 2) ------------------------------------------ */

/* One light's contribution at point p (eye-relative world space) with unit normal n and unit
 * view vector v. `type` is a literal at every call site, so each loop gets its own code.
 * Every term is non-negative and the sum is clamped to [0, 1] afterwards, so clamping a
 * light's contribution at 2 changes nothing, and keeps d = REAL_MAX from producing Inf. */
INLINE real3 one_light(const int type, const int model, global const real *L,
                       real3 p, real3 n, real3 v, Material m)
{
    real3 l;
    real r = 0;
    if (type == LIGHT_DIRECTIONAL) {
        l = -LOAD3(1, L);
    } else {
        real3 to_light = LOAD3(0, L) - p;
        r = length3(to_light);
        l = r > 0 ? to_light / r : n;          /* light on the surface: l = n */
    }

    /* spot: c_spot = ((-l . s_dir)⁺)^s_exp inside the cone, with 1 - (-l . s_dir) = |l + s_dir|^2 / 2 */
    real c_spot = 1;
    if (type == LIGHT_SPOT) {
        real3 a = l + LOAD3(1, L);
        real t = (real)0.5 * dot3(a, a);
        if (t > L[18]) return (real3)(0);      /* outside the cone: -l . s_dir < cos(s_cut) */
        c_spot = pow_one_minus(t, L[19]);
        if (c_spot == 0) return (real3)(0);
    }

    real d = 1;
#if HAS_ATTENUATION
    if (type != LIGHT_DIRECTIONAL) d = attenuation(LOAD3(5, L), r);
#endif

    real n_dot_l = dot3(n, l);
    real3 diffuse = r_fmax(n_dot_l, (real)0) * m.diffuse * LOAD3(3, L);       /* Lambert */

    real3 specular = (real3)(0);
#if HAS_SPECULAR
    real3 l_plus_v = l + v;
    real len_lv = length3(l_plus_v);
    if (len_lv > 0 && (model == LIGHT_MODEL_LECTURE || n_dot_l > 0)) {       /* l + v = 0: no highlight */
        real3 h = l_plus_v / len_lv;                                         /* Blinn half vector */
        real3 n_minus_h = n - h;
        real t = (real)0.5 * dot3(n_minus_h, n_minus_h);                      /* 1 - n . h */
        specular = pow_one_minus(t, m.shininess) * m.specular * LOAD3(4, L);
    }
#endif

    real3 ambient = (real3)(0);
#if HAS_LIGHT_AMBIENT
    ambient = m.ambient * LOAD3(2, L);
#endif

    real3 c;
    if (model == LIGHT_MODEL_LECTURE)
        c = ambient + fmin3(d * (diffuse + specular), (real)2);
    else
        c = fmin3(d * (ambient + diffuse + specular), (real)2);
    return c_spot * c;
}

/* i_tot = a_glob m_amb + m_emi + sum over lights, clamped to [0, 1]. Lights are stored
 * directional first, then point, then spot. */
INLINE real3 lighting(real3 p, real3 n, real3 v, Material m, global const real *lights,
                      real3 global_ambient, const int n_dir, const int n_point, const int n_spot,
                      const int model)
{
    real3 c = (real3)(0);
#if HAS_EMISSION
    c += m.emissive;                                   /* emission */
#endif
#if HAS_GLOBAL_AMBIENT
    c += global_ambient * m.ambient;                   /* global ambient */
#endif
    for (int k = 0; k < n_dir; ++k)
        c += one_light(LIGHT_DIRECTIONAL, model, lights + k * LIGHT_STRIDE, p, n, v, m);
    for (int k = 0; k < n_point; ++k)
        c += one_light(LIGHT_POINT, model, lights + (n_dir + k) * LIGHT_STRIDE, p, n, v, m);
    for (int k = 0; k < n_spot; ++k)
        c += one_light(LIGHT_SPOT, model, lights + (n_dir + n_point + k) * LIGHT_STRIDE, p, n, v, m);
    return clamp01_3(c);
}

/* View vector from p (eye-relative) to the eye at the origin. */
INLINE real3 view_vector(real3 p, real3 forward)
{
    return safe_normalize(-p, -forward);
}

/* +1 when the triangle with corner p0 and geometric normal g faces the eye, else -1. */
INLINE real facing(real3 g, real3 p0, real3 forward, const int projection)
{
    real s = projection == PROJECTION_PERSPECTIVE ? dot3(g, -p0) : dot3(g, -forward);
    return s < 0 ? (real)-1 : (real)1;
}

/* ---- fog (SPEC section 4) ------------------------------------------------------------------- */

/* Fog distance z_p of eye-relative point p: |z| in eye space, or Euclidean distance. */
INLINE real fog_distance(const int distance, real3 p, real3 forward)
{
    return distance == FOG_DEPTH ? r_fabs(dot3(p, forward)) : length3(p);
}

/* fog_factor f(z), clamped to [0, 1]. fog: the FOG_PARAMS record */
INLINE real fog_factor(const int mode, real z, global const real *fog)
{
    real start = fog[3], end = fog[4], density = fog[5], scale = fog[8];
    real f = 1;
    if (mode == FOG_LINEAR) {
        if (scale == 0) f = z <= start ? 1 : 0;            /* start = end: a step */
        else f = (end - z) * scale;                        /* (end - z) / (end - start) */
    } else if (mode == FOG_EXP) {
        f = r_exp(-density * z);
    } else if (mode == FOG_EXP2) {
        real u = density * z;
        f = r_exp(-(u * u));
    }
    return clamp01(f);
}

/* f from a table of n samples evenly spaced over [z0, z1], linearly interpolated; the end
 * values outside. */
INLINE real fog_lookup(global const real *table, int n, real z, global const real *fog)
{
    real z0 = fog[6], z1 = fog[7];
    real s = (z - z0) / (z1 - z0) * (real)(n - 1);
    if (!(s > 0)) return table[0];
    if (s >= (real)(n - 1)) return table[n - 1];
    int i = MIN_((int)s, n - 2);
    real w = s - (real)i;
    return table[i] + w * (table[i + 1] - table[i]);
}

/* The fog factor as the build asks for it: exact, or from the table. */
INLINE real fog_at(const int mode, const int use_table, real z, global const real *fog,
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

/* Visibility words: the depth key's bits (a non-negative float orders as its bits) over the
 * complement of the triangle id, so the larger word is the nearer triangle and, of equal
 * keys, the smaller id. 0 = background. */
INLINE ulong pack_visibility(float key, int tri)
{
    return ((ulong)(as_uint(key) & 0x7fffffffu) << 32) | (ulong)(0xffffffffu - (uint)tri);
}

/* The packed word of set-up triangle t at pixel (x, y), or 0 where it does not cover the
 * pixel centre (x + 0.5, y + 0.5) or lies beyond the far plane (key < key_min). */
INLINE ulong cover(const SetupTri t, int x, int y, float key_min)
{
    long px = (long)x * SUBPIXEL + SUBPIXEL / 2, py = (long)y * SUBPIXEL + SUBPIXEL / 2;
    long e0 = t.a[0] * px + t.b[0] * py + t.c[0];
    long e1 = t.a[1] * px + t.b[1] * py + t.c[1];
    long e2 = t.a[2] * px + t.b[2] * py + t.c[2];
    if ((e0 | e1 | e2) < 0) return 0;                  /* outside an edge */
    float key = ((float)e0 * t.key[0] + (float)e1 * t.key[1] + (float)e2 * t.key[2]) * t.inv_area;
    if (!(key >= key_min)) return 0;
    return pack_visibility(key, t.tri);
}

#endif
