/* lighting.h: the lighting equation and fog, over lanes (SPEC sections 1, 2 and 4).
 */
#ifndef CLSHADE_LIGHTING_H
#define CLSHADE_LIGHTING_H

#include "defs.h"
#include "lanes.h"

#ifndef LIGHT_TILES
#define LIGHT_TILES 0
#endif
/* The integer exponents that every material (SHININESS_INT) or every spot light
 * (SPOT_EXPONENT_INT) of the scene shares, in [1, 128]; 0: read per material or light at run
 * time. As constants, the repeated squaring of pow_int is only its products (lanes_math.h). */
#ifndef SHININESS_INT
#define SHININESS_INT 0
#endif
#ifndef SPOT_EXPONENT_INT
#define SPOT_EXPONENT_INT 0
#endif

/* ---- the lighting equation (SPEC section 1 and 2) ------------------------------------------ */

typedef struct {
    vec3v ambient, diffuse, specular, emissive;
    realv shininess;
    uint int_shininess;      /* the lanes' shared shininess where it is an integer in [1, 128], else 0 */
} Material;

/* The lanes' materials; with per-vertex colours the vertex colour replaces ambient and
 * diffuse. One load for all lanes where they share a material (the common case). */
INLINE Material load_material(global const real *materials, intv m, vec3v vertex_color)
{
    Material mat;
    if (ALL(m == FIRST_LANE(m))) {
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

/* One light's contribution at points p (eye-relative world space) with unit normals n and
 * unit view vectors v, times the exposure 2^EV. `type` is a literal at every call site, so
 * each loop gets its own code. Every term is non-negative and the sum is clamped to [0, 1]
 * afterwards, so capping a light's share (after its spot factor and the exposure) at cap = 2
 * changes nothing; the attenuated part saturates at A_CAP first, so d = REAL_MAX gives no Inf
 * (the factor A of textured Gouraud and flat shading, which is not clamped, caps at A_CAP). */
INLINE vec3v one_light(const int type, const int model, global const real *L,
                       vec3v p, vec3v n, vec3v v, Material m, const real exposure, const real cap)
{
    vec3v l;
    realv r = 0;
    maskv in_range = (maskv)(-1);
    if (type == LIGHT_DIRECTIONAL) {
        l = v3_uniform(-READ3(L, LIGHT_DIRECTION));
    } else {
        vec3v to_light = sub3(v3_uniform(READ3(L, LIGHT_POSITION)), p);
#if HAS_LIGHT_RANGE
        /* light culling: beyond its range the light adds under half a step, and is left out
           (lane by lane, so the image does not depend on LANES); skipped where every lane is */
        in_range = dotv(to_light, to_light) < L[LIGHT_RANGE2];
        if (!ANY(in_range)) return v3((realv)(0), (realv)(0), (realv)(0));
#endif
        r = lengthv(to_light);
        l = select3(n, scale3(to_light, 1 / r), r > 0);      /* light on the surface: l = n */
    }

    /* spot: c_spot = ((-l . s_dir)⁺)^s_exp inside the cone, with 1 - (-l . s_dir) = |l + s_dir|^2 / 2 */
    realv c_spot = 1;
    if (type == LIGHT_SPOT) {
        vec3v a = add3(l, v3_uniform(READ3(L, LIGHT_DIRECTION)));
        realv t = (real)0.5 * dotv(a, a);
        maskv inside = t <= L[LIGHT_SPOT_TMAX];                           /* -l . s_dir >= cos(s_cut) */
        if (!ANY(inside)) return v3((realv)(0), (realv)(0), (realv)(0));
        uint e = SPOT_EXPONENT_INT ? SPOT_EXPONENT_INT : int_exponent(L[LIGHT_SPOT_EXPONENT]);
        c_spot = e ? pow_one_minus_int(t, e) : pow_one_minus(t, (realv)(L[LIGHT_SPOT_EXPONENT]));
        c_spot = SELECT((realv)(0), c_spot, inside);
    }

    realv d = 1;
#if HAS_ATTENUATION
    if (type != LIGHT_DIRECTIONAL) d = attenuation(READ3(L, LIGHT_ATTENUATION), r);
#endif

    realv n_dot_l = dotv(n, l);
    vec3v diffuse = scale3(tint3(m.diffuse, READ3(L, LIGHT_DIFFUSE)), SELECT((realv)(0), n_dot_l, n_dot_l > 0));     /* Lambert */

    vec3v specular = v3((realv)(0), (realv)(0), (realv)(0));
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
        realv w = dotv(n, l_plus_v);
        realv c2 = w * (w / q);
        s = pow_int(SELECT(c2, (realv)(1), c2 > 1), m.int_shininess >> 1);
        lit = lit && w > 0;
    } else {
        vec3v h = scale3(l_plus_v, 1 / sqrt_lanes(q));
        vec3v n_minus_h = sub3(n, h);
        realv t = (real)0.5 * dotv(n_minus_h, n_minus_h);    /* 1 - n . h */
        s = m.int_shininess ? pow_one_minus_int(t, m.int_shininess) : pow_one_minus(t, m.shininess);
    }
    s = SELECT((realv)(0), s, lit);
    specular = scale3(tint3(m.specular, READ3(L, LIGHT_SPECULAR)), s);
#endif

    vec3v ambient = v3((realv)(0), (realv)(0), (realv)(0));
#if HAS_LIGHT_AMBIENT
    ambient = tint3(m.ambient, READ3(L, LIGHT_AMBIENT));
#endif

    vec3v c;
    if (model == LIGHT_MODEL_LECTURE)
        c = add3(ambient, fmin3v(scale3(add3(diffuse, specular), d), A_CAP));
    else
        c = fmin3v(scale3(add3(add3(ambient, diffuse), specular), d), A_CAP);
#if HAS_LIGHT_RANGE
    if (type != LIGHT_DIRECTIONAL) c_spot = SELECT((realv)(0), c_spot, in_range);
#endif
    return fmin3v(scale3(c, c_spot * exposure), cap);       /* (c finite, so no 0 Inf) */
}

/* i_tot = (a_glob m_amb + m_emi + sum over lights) 2^EV (exposure), before the clamp.
 * Lights are stored directional first, then point, then spot. params: the frame record.
 * tile_mask: with LIGHT_TILES, the positional lights that may reach the lanes' tile
 * (light_tiles.cl), MASK_WORDS words; 0 = all of them. */
INLINE vec3v lighting_sum(vec3v p, vec3v n, vec3v v, Material m, global const real *lights,
                          global const real *params, const int n_dir, const int n_point,
                          const int n_spot, const int model, const real cap, const uint *tile_mask)
{
    real3 global_ambient = READ3(params, PARAM_GLOBAL_AMBIENT);
    real exposure = 1;                                       /* 2^EV: the camera sees all of it */
#if HAS_EXPOSURE
    exposure = params[PARAM_EXPOSURE];
#endif
    vec3v c = v3((realv)(0), (realv)(0), (realv)(0));
#if HAS_EMISSION
    c = add3(c, m.emissive);                                 /* emission */
#endif
#if HAS_GLOBAL_AMBIENT
    c = add3(c, tint3(m.ambient, global_ambient));           /* global ambient */
#endif
    c = scale3(c, (realv)(exposure));
    for (int k = 0; k < n_dir; ++k)
        c = add3(c, one_light(LIGHT_DIRECTIONAL, model, lights + k * LIGHT_STRIDE, p, n, v, m, exposure, cap));
#if LIGHT_TILES
    if (tile_mask) {                                         /* the tile's lights only */
        for (int w = 0; w < MASK_WORDS; ++w)
            for (uint bits = tile_mask[w]; bits != 0; bits &= bits - 1) {
                int k = 32 * w + CTZ(bits);
                if (k < n_dir + n_point)
                    c = add3(c, one_light(LIGHT_POINT, model, lights + k * LIGHT_STRIDE, p, n, v, m, exposure, cap));
                else
                    c = add3(c, one_light(LIGHT_SPOT, model, lights + k * LIGHT_STRIDE, p, n, v, m, exposure, cap));
            }
    } else
#endif
    {
        for (int k = 0; k < n_point; ++k)
            c = add3(c, one_light(LIGHT_POINT, model, lights + (n_dir + k) * LIGHT_STRIDE, p, n, v, m, exposure, cap));
        for (int k = 0; k < n_spot; ++k)
            c = add3(c, one_light(LIGHT_SPOT, model, lights + (n_dir + n_point + k) * LIGHT_STRIDE, p, n, v, m, exposure, cap));
    }
    return c;
}

/* i_tot clamped to [0, 1] (SPEC section 1) */
INLINE vec3v lighting(vec3v p, vec3v n, vec3v v, Material m, global const real *lights,
                      global const real *params, const int n_dir, const int n_point,
                      const int n_spot, const int model, const uint *tile_mask)
{
    return clamp01v(lighting_sum(p, n, v, m, lights, params, n_dir, n_point, n_spot, model, (real)2, tile_mask));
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
