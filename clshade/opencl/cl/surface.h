/* surface.h: the colour of the visible surface at the lanes' pixels, as the shading stage
 * (shade.cl: the opaque surface, and each translucent layer) computes it: Phong, Gouraud or
 * flat shading, textures, fog at the surface's own depth.
 */
#ifndef CLSHADE_SURFACE_H
#define CLSHADE_SURFACE_H

#include "common.h"

#ifndef BLEND
#define BLEND 0                     /* translucent surfaces are blended (shade.cl blend_layer) */
#endif

#define N_MODES (HAS_FLAT + HAS_GOURAUD + HAS_PHONG)

/* Gouraud colours of the lanes' corners: vertex k's front (or, with TWO_SIDED, back) colour;
 * `part` 0 is the colour (E + S where the diffuse colour is textured), 1 the factor A. */
INLINE vec3v vertex_colors(global const real *vcolor, intv i, maskv back, const int part)
{
    vec3v front = gather3_rows(vcolor, i, VC_STRIDE, 4 * part);
#if TWO_SIDED
    if (!ANY(back)) return front;
    vec3v rear = gather3_rows(vcolor, i, VC_STRIDE, 4 * (VC_PARTS + part));
    return select3(front, rear, back);
#else
    return front;
#endif
}

#if HAS_TEXTURES
/* the material slots the build samples, a bit each (SLOT_* of defs.h) */
#define MATERIAL_SLOT_BITS ((TEX_DIFFUSE << SLOT_DIFFUSE) | (TEX_EMISSIVE << SLOT_EMISSIVE) | \
                            (TEX_SPECULAR << SLOT_SPECULAR) | (TEX_SHININESS << SLOT_SHININESS))
/* The textured inputs of the lanes' materials replace their constants (docs/spec.md §7), slot by
 * slot in a loop that is not unrolled: one copy of the sampler serves every slot the build has
 * (a trilinear sampler is most of the shading stage's code; PoCL compiled the OpenChessSet's
 * three copies, diffuse, specular and roughness, for 5 s). */
INLINE Material textured(Material m, TexRefs tex, intv mat, StFrame f, const int filter)
{
    _Pragma("unroll 1")
    for (uint bits = MATERIAL_SLOT_BITS; bits != 0; bits &= bits - 1) {
        const int slot = CTZ(bits);
        intv b = slot_binding(tex, mat, slot);
        maskv has = convert_maskv(b >= 0);
        if (!ANY(has)) continue;
        vec3v v = sample_binding(tex, max(b, 0), f, filter);
        if (slot == SLOT_DIFFUSE) {
            m.diffuse = select3(m.diffuse, v, has);
            m.ambient = select3(m.ambient, v, has);
        } else if (slot == SLOT_EMISSIVE) {
            m.emissive = select3(m.emissive, v, has);
        } else if (slot == SLOT_SPECULAR) {
            m.specular = select3(m.specular, v, has);
        } else {
            m.shininess = SELECT(m.shininess, fmax_lanes(v.x, (realv)(0)), has);
            m.int_shininess = 0;
        }
    }
    return m;
}
#endif

#if LIGHT_TILES
/* The positional lights that may reach any of the lanes' pixels: their tiles' lists, or'ed. */
INLINE void lanes_tile_mask(global const uint *tile_lights, int first, int npix, int width, int tiles_x,
                            uint *mask)
{
    intv px, py;
    pixel_coords(first, npix, width, &px, &py);
    intv tile = py / TILE * tiles_x + px / TILE;
    int t0 = FIRST_LANE(tile);
    for (int i = 0; i < MASK_WORDS; ++i) mask[i] = tile_lights[t0 * MASK_WORDS + i];
    if (ALL(tile == t0)) return;
    intv_lanes tl = {tile};
    for (int k = 1; k < LANES; ++k)
        for (int i = 0; i < MASK_WORDS; ++i) mask[i] |= tile_lights[tl.s[k] * MASK_WORDS + i];
}
#endif

/* Phong: the lighting equation at the pixel, with the interpolated position and normal (and
 * vertex colour), the normal renormalised and turned towards the viewer. */
INLINE vec3v phong_lanes(vec3v p, realv side, realv b0, realv b1, realv b2, intv i0, intv i1, intv i2,
                         intv mat, global const real *nrm, global const real *colors,
                         global const real *materials, global const real *mat_ranges, TexRefs tex,
                         StFrame f, global const real *lights, global const real *params,
                         global const uint *tile_lights, int tiles_x, int first, int npix, int width,
                         const int16 rt)
{
    const uint *tile_mask = 0;                           /* 0: every light */
#if LIGHT_TILES
    uint mask[MASK_WORDS];                               /* the lanes' tiles' lights only */
    lanes_tile_mask(tile_lights, first, npix, width, tiles_x, mask);
    tile_mask = mask;
#endif
    vec3v v = view_vector(p, READ3(params, PARAM_FORWARD));
    vec3v n_interp = add3(add3(scale3(gather3(nrm, i0), b0), scale3(gather3(nrm, i1), b1)),
                          scale3(gather3(nrm, i2), b2));
    vec3v n = safe_normalize(scale3(n_interp, side), v);   /* renormalised, turned to the viewer */
    vec3v col = v3((realv)(0), (realv)(0), (realv)(0));
#if VERTEX_COLOR
    col = add3(add3(scale3(gather3(colors, i0), b0), scale3(gather3(colors, i1), b1)),
               scale3(gather3(colors, i2), b2));
#endif
    Material m = load_material(materials, mat, col, mat_ranges);
#if HAS_TEXTURES
    m = textured(m, tex, mat, f, TEX_FILTER);
#endif
    return lighting(p, n, v, m, lights, params, rt, tile_mask);
}

/* docs/spec.md §7: clamp(E + S + t A) */
INLINE vec3v modulated(vec3v es, vec3v a, vec3v t)
{
    return clamp01v(add3(es, v3(t.x * a.x, t.y * a.y, t.z * a.z)));
}

/* Gouraud: the vertex colours interpolated (with TEX_MODULATE E + S and A apart, then t A) */
INLINE vec3v gouraud_lanes(global const real *vcolor, intv i0, intv i1, intv i2, realv b0, realv b1, realv b2,
                           maskv back, vec3v t_diff)
{
    vec3v c = add3(add3(scale3(vertex_colors(vcolor, i0, back, 0), b0), scale3(vertex_colors(vcolor, i1, back, 0), b1)),
                   scale3(vertex_colors(vcolor, i2, back, 0), b2));
#if TEX_MODULATE
    vec3v a = add3(add3(scale3(vertex_colors(vcolor, i0, back, 1), b0), scale3(vertex_colors(vcolor, i1, back, 1), b1)),
                   scale3(vertex_colors(vcolor, i2, back, 1), b2));
    c = modulated(c, a, t_diff);
#endif
    return c;
}

/* fog: c_p = f c_s + (1 - f) c_f, with the fog factor per pixel (exact or from the table) or
 * interpolated from the vertices' */
INLINE vec3v fog_mix(vec3v c, vec3v p, real3 forward, realv b0, realv b1, realv b2, intv i0, intv i1,
                     intv i2, global const real *fog, global const real *fog_table, const int fog_table_size,
                     global const real *vfog, const int16 rt)
{
    realv f;
    if (FOG_EVALUATION == FOG_VERTEX)
        f = b0 * gather(vfog, i0, 1, 0) + b1 * gather(vfog, i1, 1, 0) + b2 * gather(vfog, i2, 1, 0);
    else
        f = fog_at(FOG_MODE, FOG_TABLE, fog_distance(FOG_DISTANCE, p, forward), fog, fog_table, fog_table_size);
    f = clamp01(f);
    return add3(scale3(c, f), scale3(v3_uniform(READ3(fog, FOG_COLOR)), 1 - f));   /* fog_factor mix */
}

/* The buffers a surface's colour reads (shade.cl's kernel header lists them). */
typedef struct {
    global const int *tris;
    global const real *pos, *nrm, *colors;
    global const int *tri_material;
    global const uchar *tri_shading;
    global const real *materials, *lights, *params, *vcolor, *fcolor, *fog, *fog_table, *vfog, *mat_ranges, *uv;
    global const float4 *clip;
    global const uint *tile_lights;
    TexRefs tex;
    int fog_table_size, tiles_x, npix, width, height;
} SurfaceRefs;

/* ---- prefetching (CPU devices: CLS_PREFETCH, a distance in work-items; lanes.h PREFETCH) ----
 * A pixel's surface is a chain of dependent loads (its visibility word, its triangle's row,
 * the corners' rows), and on a CPU one work-item's chain stalls on every cache miss: a
 * work-item's out-of-order window does not reach the next one's loads. So each work-item
 * asks for the rows that the work-items ahead will read: the triangles' rows 2 CLS_PREFETCH
 * work-items ahead, and the corners' rows CLS_PREFETCH ahead (reading the triangle rows asked
 * for before). The prefetches are hints: the pixels are the same with them or without
 * (measured on the 1080p benchmark at width 8: Gouraud's shading 11.8 -> 7.2 ms, Phong's
 * 16.8 -> 14.2). */
#ifdef PREFETCH
/* The surfaces of the pixels CLS_PREFETCH and 2 CLS_PREFETCH work-items after first into the cache. */
INLINE void prefetch_surfaces(SurfaceRefs r, global const ulong *vis, int first)
{
    int far = first + 2 * CLS_PREFETCH * LANES, near = first + CLS_PREFETCH * LANES;
    if (far + LANES <= r.npix) {
        intv_lanes t = {max(pixel_triangles(vis, far, r.npix), 0)};
        for (int k = 0; k < LANES; ++k) {
            PREFETCH(r.tris + 4 * t.s[k]);
#if HAS_PHONG || HAS_TEXTURES
            PREFETCH(r.tri_material + t.s[k]);
#endif
        }
    }
    if (near + LANES > r.npix) return;
    intv_lanes c[3];
    triangle_corners(r.tris, max(pixel_triangles(vis, near, r.npix), 0), &c[0].v, &c[1].v, &c[2].v);
    for (int i = 0; i < 3; ++i)
        for (int k = 0; k < LANES; ++k) {
            int v = c[i].s[k];
            PREFETCH(r.pos + 4 * v);
#if HAS_PHONG
            PREFETCH(r.nrm + 4 * v);
#endif
#if HAS_GOURAUD
            PREFETCH(r.vcolor + VC_STRIDE * v);
#endif
#if HAS_TEXTURES
            PREFETCH(r.clip + v);
            PREFETCH(r.uv + 2 * v);
#endif
        }
}
#else
#define prefetch_surfaces(r, vis, first) ((void)0)
#endif

/* The colour in [0, 1] of the lanes' triangles tri (>= 0; a background lane's value is
 * computed for triangle 0 and not used) at the pixels first .. first + LANES - 1, lit, textured
 * and fogged; *alpha: the surface's opacity (its material's, with BLEND; else 1). */
INLINE vec3v surface_color(SurfaceRefs r, intv tri, int first, const int16 rt, realv *alpha)
{
    real3 forward = READ3(r.params, PARAM_FORWARD);
    intv t, i0, i1, i2;
    vec3v p0, p1, p2, p;
    realv b0, b1, b2;
    pixel_surface(r.tris, r.pos, r.params, tri, first, r.npix, r.width, r.height, PROJECTION, &t, &i0, &i1, &i2,
                  &p0, &p1, &p2, &b0, &b1, &b2, &p);
    realv side = 1;                                      /* -1 on the back of a two-sided face */
#if TWO_SIDED
    side = facing(crossv(sub3(p1, p0), sub3(p2, p0)), p0, forward, PROJECTION);
#endif

    intv mat = gather_int(r.tri_material, t, 1, 0);
    TexRefs tex = r.tex;
    StFrame f = {0, 0, 0, 0, 0, 0};
#if HAS_TEXTURES
    f = st_frame(r.clip, r.uv, i0, i1, i2, b0, b1, b2, first, r.npix, r.width, r.height, PROJECTION);
#endif
    vec3v t_diff = v3((realv)(1), (realv)(1), (realv)(1));  /* Gouraud and flat's textured diffuse */
#if TEX_MODULATE
    intv bd = slot_binding(tex, mat, SLOT_DIFFUSE);       /* (1 where there is none: A = 0 there) */
    if (ANY(bd >= 0)) t_diff = select3(t_diff, sample_binding(tex, max(bd, 0), f, TEX_FILTER), convert_maskv(bd >= 0));
#endif

#if N_MODES > 1
    /* mixed shading: each mode present among the lanes is computed, and selected per lane */
    intv_lanes mode;
    intv_lanes tl = {t};
    for (int k = 0; k < LANES; ++k) mode.s[k] = r.tri_shading[tl.s[k]];
#define MODE_IS(m) (mode.v == (m))
#define PICK(c, value, m) c = select3(c, value, convert_maskv(mode.v == (m)))
#else
#define MODE_IS(m) ((intv)(-1))
#define PICK(c, value, m) c = value
#endif
    vec3v c = v3((realv)(0), (realv)(0), (realv)(0));
#if HAS_PHONG
    if (N_MODES == 1 || ANY(MODE_IS(SHADING_PHONG))) {
        vec3v phong = phong_lanes(p, side, b0, b1, b2, i0, i1, i2, mat, r.nrm, r.colors, r.materials, r.mat_ranges,
                                  tex, f, r.lights, r.params, r.tile_lights, r.tiles_x, first, r.npix, r.width, rt);
        PICK(c, phong, SHADING_PHONG);
    }
#endif
#if HAS_GOURAUD
    if (N_MODES == 1 || ANY(MODE_IS(SHADING_GOURAUD))) {
        vec3v gouraud = gouraud_lanes(r.vcolor, i0, i1, i2, b0, b1, b2, side < 0, t_diff);
        PICK(c, gouraud, SHADING_GOURAUD);
    }
#endif
#if HAS_FLAT
    if (N_MODES == 1 || ANY(MODE_IS(SHADING_FLAT))) {
        vec3v flat = gather3_rows(r.fcolor, t, FC_STRIDE, 0);
#if TEX_MODULATE
        flat = modulated(flat, gather3_rows(r.fcolor, t, FC_STRIDE, 4), t_diff);
#endif
        PICK(c, flat, SHADING_FLAT);
    }
#endif
#undef MODE_IS
#undef PICK

    if (FOG_MODE != FOG_NONE)
        c = fog_mix(c, p, forward, b0, b1, b2, i0, i1, i2, r.fog, r.fog_table, r.fog_table_size, r.vfog, rt);
    *alpha = 1;
#if BLEND
    *alpha = clamp01(gather(r.materials, mat, MAT_STRIDE, MAT_OPACITY));
#if HAS_TEXTURES && TEX_OPACITY
    intv bo = slot_binding(tex, mat, SLOT_OPACITY);      /* a texture's opacity replaces the constant */
    if (ANY(bo >= 0))
        *alpha = SELECT(*alpha, clamp01(sample_binding(tex, max(bo, 0), f, TEX_FILTER).x), convert_maskv(bo >= 0));
#endif
#endif
    /* every colour above is a convex mix of values in [0, 1]; the clamp removes rounding only */
    return clamp01v(c);
}

#endif
