/* shade.cl: the image, one colour per pixel from the visibility buffer.
 *
 * kernel shade (one work-item per LANES consecutive pixels)
 *   vis          (P)      ulong  in   visibility words (raster.h): the nearest triangle, 0 = background
 *   tris         (T*4)    int    in   corner indices, rows of 4 (the 4th unused)
 *   pos          (V*4)    real   in   eye-relative positions (rows of 4, the 4th unused)
 *   nrm          (V*4)    real   in   normals (read only by Phong; rows of 4)
 *   colors       (V*4)    real   in   per-vertex colours (read only with VERTEX_COLOR; rows of 4)
 *   tri_material (T)      int    in   (read only by Phong)
 *   tri_shading  (T)      uchar  in   (read only when the scene mixes shading modes)
 *   materials, lights, params        real  in   as in light.cl (params also: the pixels' rays)
 *   vcolor       (V*VC_STRIDE) real in  Gouraud vertex colours (front, back; texture.h)
 *   fcolor       (T*FC_STRIDE) real in  flat face colours (texture.h)
 *   fog          (FOG_STRIDE) real in
 *   fog_table      (N)      real   in   fog table (FOG_TABLE), N = fog_table_size
 *   vfog         (V)      real   in   per-vertex fog factors (FOG_VERTEX)
 *   clip         (V)      float4 in   clip-space positions (read only with textures: st derivatives)
 *   uv, texels, levels, bindings, mat_slots, lut      in   textures (texture.h; HAS_TEXTURES only)
 *   tile_lights  (tiles*MASK_WORDS) uint in  with LIGHT_TILES: each tile's positional lights
 *                                     (light_tiles.cl); tiles_x tiles a row
 *   mat_ranges   (M*L)    real   in   with HAS_LIGHT_RANGE: the materials' squared light ranges (light.cl)
 *   rgba         (P)      uchar4 out  the image: round(255 c) after the display transform (DISPLAY:
 *                                     none | srgb), alpha 255 where a surface covers the pixel, 0 on
 *                                     the background (docs/spec.md §8)
 *   color        (P)      real4  out  with store_float (read back): the linear colour in [0, 1] and
 *                                     the alpha (1 covered, 0 background)
 *   store_float           int
 *   npix, width, height   int
 *   rt           int16
 *
 * kernel resolve_visibility (read back only: the triangle and barycentrics that shade uses;
 *                           one work-item per LANES consecutive pixels)
 *   vis          (P)      ulong  in
 *   tris, pos, params            in   as above
 *   vis_tri      (P)      int    out  nearest triangle, -1 = background
 *   vis_bary     (P)      real2  out  barycentrics (b1, b2) of the pixel centre in it (0 on background)
 *   npix, width, height   int
 *   rt           int16
 *
 * The barycentrics are those of the pixel centre's ray in the triangle (raster.h
 * ray_barycentrics): perspective-correct, from the corners' positions that shading gathers
 * anyway, so the visibility words need no resolve pass of their own.
 *
 * With a textured diffuse colour, Gouraud and flat shading keep E + S and A apart (light.cl,
 * TEX_MODULATE) and the pixel is clamp(E + S + t A), t sampled per pixel (docs/spec.md §7).
 */
#include "common.h"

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
/* The textured inputs of the lanes' materials replace their constants (docs/spec.md §7). */
INLINE Material textured(Material m, TexRefs tex, intv mat, StFrame f, const int filter)
{
    intv b;
    maskv has;
#define SLOT_VALUE(slot) (b = slot_binding(tex, mat, slot), has = convert_maskv(b >= 0), \
                          ANY(has) ? sample_binding(tex, max(b, 0), f, filter) : m.diffuse)
#if TEX_DIFFUSE
    vec3v d = SLOT_VALUE(SLOT_DIFFUSE);
    m.diffuse = select3(m.diffuse, d, has);
    m.ambient = select3(m.ambient, d, has);
#endif
#if TEX_EMISSIVE
    vec3v e = SLOT_VALUE(SLOT_EMISSIVE);
    m.emissive = select3(m.emissive, e, has);
#endif
#if TEX_SPECULAR
    vec3v sp = SLOT_VALUE(SLOT_SPECULAR);
    m.specular = select3(m.specular, sp, has);
#endif
#if TEX_SHININESS
    vec3v sh = SLOT_VALUE(SLOT_SHININESS);
    m.shininess = SELECT(m.shininess, fmax_lanes(sh.x, (realv)(0)), has);
    if (ANY(has)) m.int_shininess = 0;
#endif
#undef SLOT_VALUE
    return m;
}
#endif

#ifndef DISPLAY
#define DISPLAY DISPLAY_NONE
#endif

/* sRGB's transfer function (IEC 61966-2-1): linear [0, 1] -> encoded [0, 1] */
INLINE realv srgb_encode(realv c)
{
    return SELECT((real)1.055 * exp_lanes(log_lanes(c) * (real)(1 / 2.4)) - (real)0.055, (real)12.92 * c,
                  c <= (real)0.0031308);
}

/* round(255 c) for c in [0, 1], to nearest (even): below 2^23 (2^52 in double), adding that
 * and taking it away again leaves the rounded integer. */
INLINE uintv to_byte(realv c)
{
#pragma OPENCL FP_CONTRACT OFF
#ifdef CLS_DOUBLE
    const real shift = 4503599627370496.0;
#else
    const real shift = 8388608.0f;
#endif
    realv x = c * 255;
    return CONVERT(uint, (x + shift) - shift);
}

/* The lanes' pixels below npix, through the display transform (DISPLAY: none | srgb) to 8 bits:
 * rgba = round(255 c), alpha 255; with store_float also the linear colour (c, 1). */
INLINE void store_colors(global uchar4 *rgba, global real4 *color, const int store_float, vec3v c,
                         intv covered, int first, int npix, const int16 rt)
{
    if (store_float) {
        realv_lanes x = {c.x}, y = {c.y}, z = {c.z};
        intv_lanes a = {covered};
        for (int k = 0; k < LANES && first + k < npix; ++k)
            color[first + k] = (real4)(x.s[k], y.s[k], z.s[k], a.s[k] != 0 ? 1 : 0);
    }
    if (DISPLAY == DISPLAY_SRGB) {                /* c in [0, 1]: so is its encoding, but for rounding */
        c.x = clamp01(srgb_encode(c.x));
        c.y = clamp01(srgb_encode(c.y));
        c.z = clamp01(srgb_encode(c.z));
    }
    /* the pixels as little-endian words r | g << 8 | b << 16 | a << 24, stored at once where
       all lanes are pixels (rgba + first is aligned to the vector: first is a multiple of
       LANES) */
    uintv alpha = SELECT((uintv)(0), (uintv)(0xff000000u), covered != 0);   /* coverage: 255 or 0 */
    uintv word = to_byte(c.x) | to_byte(c.y) << 8 | to_byte(c.z) << 16 | alpha;
#ifdef __ENDIAN_LITTLE__
    if (first + LANES <= npix) {
        *(global uintv *)(rgba + first) = word;
        return;
    }
#endif
    union { uintv v; uint s[LANES]; } w = {word};
    for (int k = 0; k < LANES && first + k < npix; ++k)
        rgba[first + k] = (uchar4)(w.s[k] & 0xff, (w.s[k] >> 8) & 0xff, (w.s[k] >> 16) & 0xff, w.s[k] >> 24);
}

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

kernel void shade(global const ulong *vis, global const int *tris, global const real *pos, global const real *nrm,
                  global const real *colors, global const int *tri_material,
                  global const uchar *tri_shading, global const real *materials,
                  global const real *lights, global const real *params,
                  global const real *vcolor, global const real *fcolor,
                  global const real *fog, global const real *fog_table, const int fog_table_size,
                  global const real *vfog, global const float4 *clip, global const real *uv,
                  global const uchar4 *texels, global const int *levels, global const real *bindings,
                  global const int *mat_slots, global const real *lut,
                  global const uint *tile_lights, const int tiles_x, global const real *mat_ranges,
                  global uchar4 *rgba, global real4 *color, const int store_float,
                  const int npix, const int width, const int height, const int16 rt)
{
    int first = get_global_id(0) * LANES;
    if (first >= npix) return;
    real3 background = READ3(params, PARAM_BACKGROUND);

    /* the lanes' triangles; background lanes shade triangle 0, then are replaced by the
       background colour */
    intv tri = pixel_triangles(vis, first, npix);
    intv covered = tri >= 0;
    if (!ANY(covered)) {
        store_colors(rgba, color, store_float, v3_uniform(background), covered, first, npix, rt);
        return;
    }
    real3 forward = READ3(params, PARAM_FORWARD);
    intv t, i0, i1, i2;
    vec3v p0, p1, p2, p;
    realv b0, b1, b2;
    pixel_surface(tris, pos, params, tri, first, npix, width, height, PROJECTION, &t, &i0, &i1, &i2,
                  &p0, &p1, &p2, &b0, &b1, &b2, &p);
    realv side = 1;                                      /* -1 on the back of a two-sided face */
#if TWO_SIDED
    side = facing(crossv(sub3(p1, p0), sub3(p2, p0)), p0, forward, PROJECTION);
#endif

    intv mat = gather_int(tri_material, t, 1, 0);
    TexRefs tex = {texels, levels, bindings, mat_slots, lut};
    StFrame f = {0, 0, 0, 0, 0, 0};
#if HAS_TEXTURES
    f = st_frame(clip, uv, i0, i1, i2, b0, b1, b2, first, npix, width, height, PROJECTION);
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
    for (int k = 0; k < LANES; ++k) mode.s[k] = tri_shading[tl.s[k]];
#define MODE_IS(m) (mode.v == (m))
#define PICK(c, value, m) c = select3(c, value, convert_maskv(mode.v == (m)))
#else
#define MODE_IS(m) ((intv)(-1))
#define PICK(c, value, m) c = value
#endif
    vec3v c = v3((realv)(0), (realv)(0), (realv)(0));
#if HAS_PHONG
    if (N_MODES == 1 || ANY(MODE_IS(SHADING_PHONG))) {
        vec3v phong = phong_lanes(p, side, b0, b1, b2, i0, i1, i2, mat, nrm, colors, materials, mat_ranges,
                                  tex, f, lights, params, tile_lights, tiles_x, first, npix, width, rt);
        PICK(c, phong, SHADING_PHONG);
    }
#endif
#if HAS_GOURAUD
    if (N_MODES == 1 || ANY(MODE_IS(SHADING_GOURAUD))) {
        vec3v gouraud = gouraud_lanes(vcolor, i0, i1, i2, b0, b1, b2, side < 0, t_diff);
        PICK(c, gouraud, SHADING_GOURAUD);
    }
#endif
#if HAS_FLAT
    if (N_MODES == 1 || ANY(MODE_IS(SHADING_FLAT))) {
        vec3v flat = gather3_rows(fcolor, t, FC_STRIDE, 0);
#if TEX_MODULATE
        flat = modulated(flat, gather3_rows(fcolor, t, FC_STRIDE, 4), t_diff);
#endif
        PICK(c, flat, SHADING_FLAT);
    }
#endif

    if (FOG_MODE != FOG_NONE) c = fog_mix(c, p, forward, b0, b1, b2, i0, i1, i2, fog, fog_table, fog_table_size, vfog, rt);
    /* every colour above is a convex mix of values in [0, 1]; the clamp removes rounding only */
    c = clamp01v(c);
    c = select3(v3_uniform(background), c, convert_maskv(covered));
    store_colors(rgba, color, store_float, c, covered, first, npix, rt);
}

kernel void resolve_visibility(global const ulong *vis, global const int *tris, global const real *pos,
                               global const real *params, global int *vis_tri, global real2 *vis_bary,
                               const int npix, const int width, const int height, const int16 rt)
{
    int first = get_global_id(0) * LANES;
    if (first >= npix) return;
    intv tri = pixel_triangles(vis, first, npix);
    intv t, i0, i1, i2;
    vec3v p0, p1, p2, p;
    realv b0, b1, b2;
    pixel_surface(tris, pos, params, tri, first, npix, width, height, PROJECTION, &t, &i0, &i1, &i2,
                  &p0, &p1, &p2, &b0, &b1, &b2, &p);                    /* the shading stage's surface, read back */
    maskv cov = convert_maskv(tri >= 0);
    realv_lanes B1 = {SELECT((realv)(0), b1, cov)}, B2 = {SELECT((realv)(0), b2, cov)};
    intv_lanes tl = {tri};
    for (int k = 0; k < LANES && first + k < npix; ++k) {
        vis_tri[first + k] = tl.s[k];
        vis_bary[first + k] = (real2)(B1.s[k], B2.s[k]);
    }
}
