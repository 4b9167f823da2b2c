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
#define convert_real3 convert_double3
#define convert_real convert_double
#else
typedef float real;
typedef float2 real2;
typedef float3 real3;
typedef float4 real4;
#define REAL_MAX FLT_MAX
#define convert_real3 convert_float3
#define convert_real convert_float
#endif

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
inline Material load_material(global const real *materials, int m, real3 vertex_color)
{
    global const real *r = materials + m * MATERIAL_STRIDE;
    Material mat;
    mat.ambient = vload3(0, r);
    mat.diffuse = vload3(1, r);
    mat.specular = vload3(2, r);
    mat.emissive = vload3(3, r);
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
inline real3 safe_normalize(real3 n, real3 fallback)
{
    real len = length(n);
    return (len > 0 && len <= REAL_MAX) ? n / len : fallback;
}

/* (1 - t)⁺ ^ e for t in [0, 2], with 0^0 := 1.
 * The caller passes t = 1 - cos directly (as |a - b|^2 / 2), so large exponents see the
 * small quantity t itself instead of the rounding left after subtracting from 1; log1p keeps
 * log(1 - t) accurate for tiny t. */
inline real pow_one_minus(real t, real e)
{
    if (e == 0) return 1;       /* 0^0 := 1, and x^0 = 1 */
    if (t >= 1) return 0;       /* base (1 - t) <= 0 */
    return exp(e * log1p(-t));
}

/* d = 1 / (s_c + s_l r + s_q r^2); a zero or underflowing denominator gives the largest
 * finite d, so the clamped result saturates instead of turning into Inf or NaN. */
inline real attenuation(real3 k, real r)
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
inline real3 one_light(const int type, const int model, global const real *L,
                       real3 p, real3 n, real3 v, Material m)
{
    real3 l;
    real r = 0;
    if (type == LIGHT_DIRECTIONAL) {
        l = -vload3(1, L);
    } else {
        real3 to_light = vload3(0, L) - p;
        r = length(to_light);
        l = r > 0 ? to_light / r : n;          /* light on the surface: l = n */
    }

    /* spot: c_spot = ((-l . s_dir)⁺)^s_exp inside the cone, with 1 - (-l . s_dir) = |l + s_dir|^2 / 2 */
    real c_spot = 1;
    if (type == LIGHT_SPOT) {
        real3 a = l + vload3(1, L);
        real t = (real)0.5 * dot(a, a);
        if (t > L[18]) return (real3)(0);      /* outside the cone: -l . s_dir < cos(s_cut) */
        c_spot = pow_one_minus(t, L[19]);
        if (c_spot == 0) return (real3)(0);
    }

    real d = 1;
#if HAS_ATTENUATION
    if (type != LIGHT_DIRECTIONAL) d = attenuation(vload3(5, L), r);
#endif

    real n_dot_l = dot(n, l);
    real3 diffuse = fmax(n_dot_l, (real)0) * m.diffuse * vload3(3, L);       /* Lambert */

    real3 specular = (real3)(0);
#if HAS_SPECULAR
    real3 l_plus_v = l + v;
    real len_lv = length(l_plus_v);
    if (len_lv > 0 && (model == LIGHT_MODEL_LECTURE || n_dot_l > 0)) {       /* l + v = 0: no highlight */
        real3 h = l_plus_v / len_lv;                                         /* Blinn half vector */
        real3 n_minus_h = n - h;
        real t = (real)0.5 * dot(n_minus_h, n_minus_h);                      /* 1 - n . h */
        specular = pow_one_minus(t, m.shininess) * m.specular * vload3(4, L);
    }
#endif

    real3 ambient = (real3)(0);
#if HAS_LIGHT_AMBIENT
    ambient = m.ambient * vload3(2, L);
#endif

    real3 c;
    if (model == LIGHT_MODEL_LECTURE)
        c = ambient + fmin(d * (diffuse + specular), (real3)(2));
    else
        c = fmin(d * (ambient + diffuse + specular), (real3)(2));
    return c_spot * c;
}

/* i_tot = a_glob m_amb + m_emi + sum over lights, clamped to [0, 1]. Lights are stored
 * directional first, then point, then spot. */
inline real3 lighting(real3 p, real3 n, real3 v, Material m, global const real *lights,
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
    return clamp(c, (real)0, (real)1);
}

/* View vector from p (eye-relative) to the eye at the origin. */
inline real3 view_vector(real3 p, real3 forward)
{
    return safe_normalize(-p, -forward);
}

/* +1 when the triangle with corner p0 and geometric normal g faces the eye, else -1. */
inline real facing(real3 g, real3 p0, real3 forward, const int projection)
{
    real s = projection == PROJECTION_PERSPECTIVE ? dot(g, -p0) : dot(g, -forward);
    return s < 0 ? (real)-1 : (real)1;
}

/* ---- fog (SPEC section 4) ------------------------------------------------------------------- */

/* Fog distance z_p of eye-relative point p: |z| in eye space, or Euclidean distance. */
inline real fog_distance(const int distance, real3 p, real3 forward)
{
    return distance == FOG_DEPTH ? fabs(dot(p, forward)) : length(p);
}

/* fog_factor f(z), clamped to [0, 1]. fog: the FOG_PARAMS record */
inline real fog_factor(const int mode, real z, global const real *fog)
{
    real start = fog[3], end = fog[4], density = fog[5], scale = fog[8];
    real f = 1;
    if (mode == FOG_LINEAR) {
        if (scale == 0) f = z <= start ? 1 : 0;            /* start = end: a step */
        else f = (end - z) * scale;                        /* (end - z) / (end - start) */
    } else if (mode == FOG_EXP) {
        f = exp(-density * z);
    } else if (mode == FOG_EXP2) {
        real u = density * z;
        f = exp(-(u * u));
    }
    return clamp(f, (real)0, (real)1);
}

/* f from a table of n samples evenly spaced over [z0, z1], linearly interpolated; the end
 * values outside. */
inline real fog_lookup(global const real *table, int n, real z, global const real *fog)
{
    real z0 = fog[6], z1 = fog[7];
    real s = (z - z0) / (z1 - z0) * (real)(n - 1);
    if (!(s > 0)) return table[0];
    if (s >= (real)(n - 1)) return table[n - 1];
    int i = min((int)s, n - 2);
    real w = s - (real)i;
    return table[i] + w * (table[i + 1] - table[i]);
}

/* The fog factor as the build asks for it: exact, or from the table. */
inline real fog_at(const int mode, const int use_table, real z, global const real *fog,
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
    float iw[3];             /* 1/w per vertex, for perspective-correct barycentrics */
    float u[3], v[3];        /* barycentrics (b1, b2) of each vertex in the original triangle */
} SetupTri;

#endif
