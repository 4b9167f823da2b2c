/* lighting.h: the lighting equation and fog, over lanes (docs/spec.md §1-4).
 */
#ifndef CLSHADE_LIGHTING_H
#define CLSHADE_LIGHTING_H

#include "defs.h"
#include "lanes.h"

#ifndef LIGHT_TILES
#define LIGHT_TILES 0
#endif
#define PLUS_LIGHT_COUNT(type) + LIGHT_COUNT(type)
#define NUM_LIGHTS (0 LIGHT_TYPES(PLUS_LIGHT_COUNT))
/* The integer exponents that every material (SHININESS_INT) or every spot light
 * (SPOT_EXPONENT_INT) of the scene shares, in [1, 128]; 0: read per material or light at run
 * time. As constants, the repeated squaring of pow_int is only its products (lanes_math.h). */
#ifndef SHININESS_INT
#define SHININESS_INT 0
#endif
#ifndef SPOT_EXPONENT_INT
#define SPOT_EXPONENT_INT 0
#endif
/* Else the 2-4 integer exponents of the scene's materials (SHININESS_SET_k; 0: none), each a
 * case of its own in pow_shininess. */
#ifndef SHININESS_SET_0
#define SHININESS_SET_0 0
#endif
#ifndef SHININESS_SET_1
#define SHININESS_SET_1 0
#endif
#ifndef SHININESS_SET_2
#define SHININESS_SET_2 0
#endif
#ifndef SHININESS_SET_3
#define SHININESS_SET_3 0
#endif

/* pow_int(b, e >> shift) for a material's exponent e: where e is one of the scene's
 * SHININESS_SET, the case with that constant is only its products (lanes_math.h), against the
 * tests and branches of a run-time e. */
INLINE realv pow_shininess(realv b, uint e, const int shift)
{
#define SHININESS_CASE(c) if ((c) && e == (c)) return pow_int(b, (uint)(c) >> shift);
    SHININESS_CASE(SHININESS_SET_0) SHININESS_CASE(SHININESS_SET_1)
    SHININESS_CASE(SHININESS_SET_2) SHININESS_CASE(SHININESS_SET_3)
#undef SHININESS_CASE
    return pow_int(b, e >> shift);
}

/* ---- the lighting equation (docs/spec.md §1 and 2) ------------------------------------------ */

typedef struct {
    vec3v ambient, diffuse, specular, emissive;
    realv shininess;
    uint int_shininess;      /* the lanes' shared shininess where it is an integer in [1, 128], else 0 */
    intv index;              /* the lanes' materials */
    int shared;              /* the one they share, or -1 */
    global const real *ranges;   /* with HAS_LIGHT_RANGE: (M, NUM_LIGHTS) squared ranges (mat_ranges) */
} Material;

/* The lanes' materials; with per-vertex colours the vertex colour replaces ambient and
 * diffuse. One load for all lanes where they share a material (the common case).
 * mat_ranges: with HAS_LIGHT_RANGE, each material's squared light ranges (scene/lights.py
 * material_ranges), (M, NUM_LIGHTS). */
INLINE Material load_material(global const real *materials, intv m, vec3v vertex_color,
                              global const real *mat_ranges)
{
    Material mat;
    mat.index = m;
    mat.shared = ALL(m == FIRST_LANE(m)) ? FIRST_LANE(m) : -1;
    mat.ranges = mat_ranges;
    if (mat.shared >= 0) {
        global const real *r = materials + FIRST_LANE(m) * MAT_STRIDE;
        mat.ambient = v3_uniform(READ3(r, MAT_AMBIENT));
        mat.diffuse = v3_uniform(READ3(r, MAT_DIFFUSE));
        mat.specular = v3_uniform(READ3(r, MAT_SPECULAR));
        mat.emissive = v3_uniform(READ3(r, MAT_EMISSIVE));
        mat.shininess = (realv)(r[MAT_SHININESS]);
        mat.int_shininess = SHININESS_INT ? SHININESS_INT : int_exponent(r[MAT_SHININESS]);
    } else {
        mat.ambient = gather3_record(materials, m, MAT_STRIDE, MAT_AMBIENT);
        mat.diffuse = gather3_record(materials, m, MAT_STRIDE, MAT_DIFFUSE);
        mat.specular = gather3_record(materials, m, MAT_STRIDE, MAT_SPECULAR);
        mat.emissive = gather3_record(materials, m, MAT_STRIDE, MAT_EMISSIVE);
        mat.shininess = gather(materials, m, MAT_STRIDE, MAT_SHININESS);
        mat.int_shininess = SHININESS_INT;      /* 0 unless every material shares it */
    }
#if VERTEX_COLOR
    maskv use = gather(materials, m, MAT_STRIDE, MAT_VERTEX_COLOR) != 0;
    mat.ambient = select3(mat.ambient, vertex_color, use);
    mat.diffuse = select3(mat.diffuse, vertex_color, use);
#endif
    return mat;
}

#define A_CAP ((real)1e30)

/* The lanes' sums over the lights of each light's colours times its factors at the point
 * (docs/spec.md §2): with c_spot the spot factor and d the attenuation,
 *   ambient  += c_spot s_amb             (c_spot d s_amb in the OpenGL light model)
 *   diffuse  += c_spot d (n . l)⁺ s_diff
 *   specular += c_spot d (n . h)^shi s_spec.
 * The material's colours multiply the sums once, after the loop over the lights (lit_color):
 * per light only the factors and three products a sum are left. */
typedef struct {
    vec3v ambient, diffuse, specular;
#if HAS_DOME
    vec3v dome;              /* E(n) / pi of the textured domes: it multiplies m_amb, as a_glob does */
#endif
} LightSums;

#ifndef HAS_DOME
#define HAS_DOME 0
#endif
#if HAS_DOME
/* The textured domes' irradiance over pi at unit normals n (world axes): the quadratic of
 * their nine spherical-harmonic coefficients (clshade/scene/dome.py), never below 0. */
INLINE vec3v dome_irradiance(global const real *params, vec3v n)
{
    global const real *c = params + PARAM_DOME;
    realv t[9] = {(realv)(1), n.y, n.z, n.x, n.x * n.y, n.y * n.z, 3 * n.z * n.z - 1, n.x * n.z,
                  n.x * n.x - n.y * n.y};
    vec3v e = v3((realv)(0), (realv)(0), (realv)(0));
    for (int k = 0; k < 9; ++k) {
        e.x = e.x + t[k] * c[3 * k];
        e.y = e.y + t[k] * c[3 * k + 1];
        e.z = e.z + t[k] * c[3 * k + 2];
    }
    return v3(fmax_lanes(e.x, (realv)(0)), fmax_lanes(e.y, (realv)(0)), fmax_lanes(e.z, (realv)(0)));
}
#endif

/* sum += k c (one expression, so that the compiler contracts it to fused multiply-adds) */
INLINE void accumulate(vec3v *sum, realv k, real3 c)
{
    sum->x = sum->x + k * c.x;
    sum->y = sum->y + k * c.y;
    sum->z = sum->z + k * c.z;
}

/* One light's factors at points p (eye-relative world space) with unit normals n and unit view
 * vectors v, added to `sum`. `type` is a literal at every call site, so each loop gets its own
 * code. Every factor is finite and non-negative (d = REAL_MAX for a zero denominator), so the
 * sums are too, or +Inf for absurd light colours, which lit_color caps. */
INLINE void one_light(const int type, const int model, global const real *lights, int k, vec3v p,
                      vec3v n, vec3v v, realv n_dot_v, Material m, LightSums *sum)
{
    global const real *L = lights + k * LIGHT_STRIDE;
    vec3v l;
    realv r = 0;
    maskv in_range = (maskv)(-1);
    if (type == LIGHT_DIRECTIONAL) {
        l = v3_uniform(-READ3(L, LIGHT_DIRECTION));
    } else {
        vec3v to_light = sub3(v3_uniform(READ3(L, LIGHT_POSITION)), p);
#if HAS_LIGHT_RANGE
        /* light culling: beyond its range for the point's material the light adds under half
           a step, and is left out (lane by lane, so the image does not depend on LANES);
           skipped where every lane is */
        global const real *range2 = m.ranges + k;           /* row m: material m's */
        in_range = dotv(to_light, to_light) < (m.shared >= 0 ? (realv)(range2[m.shared * NUM_LIGHTS])
                                                              : gather(range2, m.index, NUM_LIGHTS, 0));
        if (!ANY(in_range)) return;
#endif
        l = direction_to(to_light, n, &r);                   /* light on the surface: l = n */
    }

    /* spot: c_spot = ((-l . s_dir)⁺)^s_exp inside the cone, with 1 - (-l . s_dir) = |l + s_dir|^2 / 2 */
    realv c_spot = 1;
    if (type == LIGHT_SPOT) {
        vec3v a = add3(l, v3_uniform(READ3(L, LIGHT_DIRECTION)));
        realv t = (real)0.5 * dotv(a, a);
        maskv inside = t <= L[LIGHT_SPOT_TMAX];                           /* -l . s_dir >= cos(s_cut) */
        if (!ANY(inside)) return;
        uint e = SPOT_EXPONENT_INT ? SPOT_EXPONENT_INT : int_exponent(L[LIGHT_SPOT_EXPONENT]);
        c_spot = e ? pow_one_minus_int(t, e) : pow_one_minus(t, (realv)(L[LIGHT_SPOT_EXPONENT]));
        c_spot = SELECT((realv)(0), c_spot, inside);
    }

    realv d = 1;
#if HAS_ATTENUATION
    if (type != LIGHT_DIRECTIONAL) d = attenuation(READ3(L, LIGHT_ATTENUATION), r);
#endif
    realv f = c_spot * d;                                    /* in [0, REAL_MAX] */
#if HAS_LIGHT_RANGE
    if (type != LIGHT_DIRECTIONAL) {
        f = SELECT((realv)(0), f, in_range);
        c_spot = SELECT((realv)(0), c_spot, in_range);
    }
#endif

    realv n_dot_l = dotv(n, l);
    accumulate(&sum->diffuse, SELECT((realv)(0), n_dot_l, n_dot_l > 0) * f, READ3(L, LIGHT_DIFFUSE));   /* Lambert */

#if HAS_SPECULAR
    vec3v l_plus_v = add3(l, v);                             /* Blinn: h = (l + v) / |l + v| */
    realv q = dotv(l_plus_v, l_plus_v);                      /* at most 4: no overflow */
    maskv lit = q > 0;                                       /* l + v = 0: no highlight */
    if (model == LIGHT_MODEL_OPENGL) lit = lit && n_dot_l > 0;
    realv s;
    if (m.int_shininess && !(m.int_shininess & 1) && m.int_shininess <= 64) {
        /* an even exponent up to 64: (n . h)^e = (w (w / q))^(e/2) with w = n . (l + v), no
           square root; within 6e-6 of the exact value (the t form below: 2.3e-6; above 64 the
           error of w w / q, a few float steps, grows past 1e-5) */
        realv w = n_dot_l + n_dot_v;                         /* n . (l + v) */
        realv c2 = w * (w / q);
        s = pow_shininess(SELECT(c2, (realv)(1), c2 > 1), m.int_shininess, 1);
        lit = lit && w > 0;
    } else {
        vec3v h = scale3(l_plus_v, 1 / sqrt_lanes(q));
        vec3v n_minus_h = sub3(n, h);
        realv t = (real)0.5 * dotv(n_minus_h, n_minus_h);    /* 1 - n . h */
        s = m.int_shininess ? SELECT(pow_shininess(1 - t, m.int_shininess, 0), (realv)(0), t >= 1)
                              : pow_one_minus(t, m.shininess);           /* (1 - t)⁺ ^ e */
    }
    accumulate(&sum->specular, SELECT((realv)(0), s, lit) * f, READ3(L, LIGHT_SPECULAR));
#endif

#if HAS_LIGHT_AMBIENT
    accumulate(&sum->ambient, model == LIGHT_MODEL_LECTURE ? c_spot : f, READ3(L, LIGHT_AMBIENT));
#endif
}

/* m c for a sum c of non-negative terms: c capped at REAL_MAX first, so that an overflowed sum
 * and a zero colour give 0, not NaN. */
INLINE vec3v tinted(vec3v m, vec3v c)
{
    c = fmin3v(c, REAL_MAX);
    return v3(m.x * c.x, m.y * c.y, m.z * c.z);
}

#ifdef LIGHT_MODEL   /* the stages that light: their builds give the light counts (features.py) */

/* The lanes' sums over the lights (one_light for each; the material gives its shininess and
 * ranges), type by type in LIGHT_TYPES' order, as the lights are stored. tile_mask: with
 * LIGHT_TILES, the positional lights that may reach the lanes' tile (light_tiles.cl),
 * MASK_WORDS words; 0 = all of them. rt: the generic build's counts and light model. */
INLINE LightSums light_sums(vec3v p, vec3v n, vec3v v, Material m, global const real *lights,
                            global const real *params, const int16 rt, const uint *tile_mask)
{
    vec3v zero = v3((realv)(0), (realv)(0), (realv)(0));
    LightSums sum;
    sum.ambient = sum.diffuse = sum.specular = zero;
#if HAS_DOME
    sum.dome = dome_irradiance(params, n);
#endif
    realv n_dot_v = dotv(n, v);
#define EVERY_LIGHT(type) \
    for (int k = 0; k < LIGHT_COUNT(type); ++k) \
        one_light(type, LIGHT_MODEL, lights, LIGHT_FIRST(type) + k, p, n, v, n_dot_v, m, &sum);
#define TILE_LIGHT(type) \
    if (k < LIGHT_FIRST(type) + LIGHT_COUNT(type)) { \
        one_light(type, LIGHT_MODEL, lights, k, p, n, v, n_dot_v, m, &sum); \
        continue; \
    }
    EVERY_LIGHT(LIGHT_DIRECTIONAL)                           /* never culled by tile */
#if LIGHT_TILES
    if (tile_mask) {                                         /* the tile's lights only */
        for (int w = 0; w < MASK_WORDS; ++w)
            for (uint bits = tile_mask[w]; bits != 0; bits &= bits - 1) {
                int k = 32 * w + CTZ(bits);
                POSITIONAL_LIGHT_TYPES(TILE_LIGHT)
            }
    } else
#endif
    {
        POSITIONAL_LIGHT_TYPES(EVERY_LIGHT)
    }
#undef EVERY_LIGHT
#undef TILE_LIGHT
    return sum;
}

/* i_tot = (m_emi + a_glob m_amb + the material's colours times the sums) 2^EV (exposure),
 * capped at `cap` (2 before the clamp to [0, 1], A_CAP for the unclamped factor A: either way
 * no Inf). params: the frame record. */
INLINE vec3v lit_color(LightSums sum, Material m, global const real *params, const real cap)
{
    vec3v c = tinted(m.diffuse, sum.diffuse);                /* diffuse */
#if HAS_SPECULAR
    c = add3(c, tinted(m.specular, sum.specular));           /* specular */
#endif
#if HAS_LIGHT_AMBIENT
    c = add3(c, tinted(m.ambient, sum.ambient));             /* the lights' ambient */
#endif
#if HAS_EMISSION
    c = add3(c, m.emissive);                                 /* emission */
#endif
#if HAS_GLOBAL_AMBIENT
    c = add3(c, tint3(m.ambient, READ3(params, PARAM_GLOBAL_AMBIENT)));   /* global ambient */
#endif
#if HAS_DOME
    c = add3(c, tinted(m.ambient, sum.dome));                /* the textured domes, by normal */
#endif
#if HAS_EXPOSURE
    c = scale3(c, (realv)(params[PARAM_EXPOSURE]));          /* 2^EV: the camera sees all of it */
#endif
    return fmin3v(c, cap);
}

/* i_tot clamped to [0, 1] (docs/spec.md §1) */
INLINE vec3v lighting(vec3v p, vec3v n, vec3v v, Material m, global const real *lights,
                      global const real *params, const int16 rt, const uint *tile_mask)
{
    LightSums sum = light_sums(p, n, v, m, lights, params, rt, tile_mask);
    return clamp01v(lit_color(sum, m, params, (real)2));
}

#endif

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

/* ---- fog (docs/spec.md §4) ------------------------------------------------------------------- */

/* Fog distance z_p of eye-relative points p: |z| in eye space, or Euclidean distance. */
INLINE realv fog_distance(const int distance, vec3v p, real3 forward)
{
    return distance == FOG_DEPTH ? fabs_lanes(dotv(p, v3_uniform(forward))) : lengthv(p);
}

/* fog_factor f(z), clamped to [0, 1]. fog: the fog parameter record (defs.h) */
INLINE realv fog_factor(const int mode, realv z, global const real *fog)
{
    real start = fog[FOG_START], end = fog[FOG_END], density = fog[FOG_DENSITY], scale = fog[FOG_LINEAR_SCALE];
    realv f = 1;
    if (mode == FOG_LINEAR) {
        if (scale == 0) f = SELECT((realv)(0), (realv)(1), z <= start);   /* start = end: a step */
        else f = (end - z) * scale;                                        /* (end - z) / (end - start) */
    } else if (mode == FOG_EXP) {
        f = exp_lanes(-density * z);
    } else if (mode == FOG_EXP2) {
        realv u = density * z;
        f = exp_lanes(-(u * u));
    }
    return clamp01(f);
}

/* f from a table of n samples evenly spaced over [z0, z1], linearly interpolated; the end
 * values outside. */
INLINE realv fog_lookup(global const real *table, int n, realv z, global const real *fog)
{
    real z0 = fog[FOG_TABLE_Z0], z1 = fog[FOG_TABLE_Z1];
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


#endif
