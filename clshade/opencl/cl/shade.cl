/* shade.cl: the image, one colour per pixel from the visibility buffer (surface.h colours the
 * surfaces).
 *
 * kernel shade (one work-item per LANES consecutive pixels)
 *   vis          (S*plane) ulong in   visibility words (raster.h): the nearest opaque triangle, 0 =
 *                                     background; one plane of `plane` words per coverage sample
 *                                     (SAMPLES of them)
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
 *   accum        (S*plane) real4 in   with BLEND: per sample, the translucent layers in front of the
 *                                     opaque surface composited (premultiplied colour, transmittance)
 *   rgba         (P)      uchar4 out  the image: round(255 c) after the display transform (DISPLAY:
 *                                     none | srgb), alpha round(255 a), a the covered fraction times
 *                                     opacity: 0 on the background (docs/spec.md §8)
 *   color        (P)      real4  out  with store_float (read back): the linear colour in [0, 1] and a
 *   store_float, plane    int
 *   npix, width, height   int
 *   rt           int16
 *
 * With SAMPLES > 1 the pixel's samples are resolved with a box filter in linear light: each
 * distinct triangle among them is shaded once (at the pixel centre, moved onto the triangle:
 * raster.h ray_barycentrics) and weighs as the samples it covers, as multisampling does.
 *
 * kernel blend_layer (with BLEND; one work-item per LANES consecutive pixels)
 *   vis          (S*plane) ulong in   the opaque surface's words, as above
 *   layer        (S*plane) ulong in   the next translucent layer's words: where they differ from
 *                                     vis, a translucent surface lies in front (renderer.py peels)
 *   accum        (S*plane) real4 in/out  under-composited front to back: c += T a colour, T *= 1 - a
 *   n_layer      (1)      int    in/out  samples that had a layer, counted (0: the peeling ends)
 *   tris .. mat_ranges           in   as for shade
 *   plane, npix, width, height   int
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
#include "surface.h"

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
 * rgba = round(255 c), round(255 alpha); with store_float also the linear colour (c, alpha). */
INLINE void store_colors(global uchar4 *rgba, global real4 *color, const int store_float, vec3v c,
                         realv alpha, int first, int npix, const int16 rt)
{
    if (store_float) {
        realv_lanes x = {c.x}, y = {c.y}, z = {c.z}, a = {alpha};
        for (int k = 0; k < LANES && first + k < npix; ++k)
            color[first + k] = (real4)(x.s[k], y.s[k], z.s[k], a.s[k]);
    }
    if (DISPLAY == DISPLAY_SRGB) {                /* c in [0, 1]: so is its encoding, but for rounding */
        c.x = clamp01(srgb_encode(c.x));
        c.y = clamp01(srgb_encode(c.y));
        c.z = clamp01(srgb_encode(c.z));
    }
    /* the pixels as little-endian words r | g << 8 | b << 16 | a << 24, stored at once where
       all lanes are pixels (rgba + first is aligned to the vector: first is a multiple of
       LANES) */
    uintv word = to_byte(c.x) | to_byte(c.y) << 8 | to_byte(c.z) << 16 | to_byte(alpha) << 24;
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


#ifndef SAMPLES
#define SAMPLES 1
#endif

/* The kernels' surface buffers, as surface_color reads them */
#define SURFACE_ARGS global const int *tris, global const real *pos, global const real *nrm, \
    global const real *colors, global const int *tri_material, global const uchar *tri_shading, \
    global const real *materials, global const real *lights, global const real *params, \
    global const real *vcolor, global const real *fcolor, global const real *fog, \
    global const real *fog_table, const int fog_table_size, global const real *vfog, \
    global const float4 *clip, global const real *uv, global const uchar4 *texels, global const int *levels, \
    global const real *bindings, global const int *mat_slots, global const real *lut, \
    global const uint *tile_lights, const int tiles_x, global const real *mat_ranges
#define SURFACE_REFS {tris, pos, nrm, colors, tri_material, tri_shading, materials, lights, params, vcolor, \
    fcolor, fog, fog_table, vfog, mat_ranges, uv, clip, tile_lights, {texels, levels, bindings, mat_slots, lut}, \
    fog_table_size, tiles_x, npix, width, height}

kernel void shade(global const ulong *vis, SURFACE_ARGS, global const real4 *accum, global uchar4 *rgba,
                  global real4 *color, const int store_float, const int plane, const int npix, const int width,
                  const int height, const int16 rt, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int first = GLOBAL_ID * LANES;
    if (first >= npix) return;
    real3 background = READ3(params, PARAM_BACKGROUND);
    SurfaceRefs r = SURFACE_REFS;
    realv opacity;                                       /* (opaque surfaces: 1) */
#if SAMPLES == 1 && !BLEND
    /* the lanes' triangles; background lanes shade triangle 0, then are replaced by the
       background colour */
    intv tri = pixel_triangles(vis, first, npix);
    maskv covered = convert_maskv(tri >= 0);
    realv alpha = SELECT((realv)(0), (realv)(1), covered);
    if (!ANY(tri >= 0)) {
        store_colors(rgba, color, store_float, v3_uniform(background), alpha, first, npix, rt);
        return;
    }
    prefetch_surfaces(r, vis, first);                    /* the work-items ahead: CPUs only */
    vec3v c = surface_color(r, tri, first, rt, &opacity);
    c = select3(v3_uniform(background), c, covered);
    store_colors(rgba, color, store_float, c, alpha, first, npix, rt);
#else
    /* Sample s sees the translucent layers in accum[s] (premultiplied colour, transmittance T_s)
       and behind them its opaque triangle tri[s] or the background:
           pixel = (1/S) sum_s (layers_s + T_s c(tri[s])),   alpha = (1/S) sum_s (1 - T_s [background]).
       Each distinct triangle among the samples is shaded once and weighs sum of T_j over the
       samples j it covers. */
    intv tri[SAMPLES];
    realv keep[SAMPLES];
    vec3v sum = v3((realv)(0), (realv)(0), (realv)(0));
    realv behind = 0;                                    /* sum of T_s where the background shows */
    for (int s = 0; s < SAMPLES; ++s) {
        tri[s] = pixel_triangles(vis + s * plane, first, npix);
        keep[s] = 1;
#if BLEND
        realv_lanes ax, ay, az, at;
        for (int k = 0; k < LANES; ++k) {
            real4 a = accum[s * plane + MIN_(first + k, npix - 1)];
            ax.s[k] = a.x; ay.s[k] = a.y; az.s[k] = a.z; at.s[k] = a.w;
        }
        sum = add3(sum, v3(ax.v, ay.v, az.v));
        keep[s] = at.v;
#endif
        behind += SELECT((realv)(0), keep[s], convert_maskv(tri[s] < 0));
    }
    realv weight[SAMPLES];                               /* 0 where an earlier sample has the triangle */
    for (int s = 0; s < SAMPLES; ++s) {
        intv seen = tri[s] < 0;                          /* the background, or shaded already */
        for (int j = 0; j < s; ++j) seen |= tri[j] == tri[s];
        realv w = 0;
        for (int j = s; j < SAMPLES; ++j) w += SELECT((realv)(0), keep[j], convert_maskv(tri[j] == tri[s]));
        weight[s] = SELECT(w, (realv)(0), convert_maskv(seen));
    }
    for (int s = 0; s < SAMPLES; ++s) {
        if (!ANY(weight[s] > 0)) continue;
        vec3v c = surface_color(r, tri[s], first, rt, &opacity);
        sum = add3(sum, scale3(c, weight[s]));
    }
    sum = add3(sum, scale3(v3_uniform(background), behind));
    const real inv = (real)1 / SAMPLES;
    store_colors(rgba, color, store_float, clamp01v(scale3(sum, (realv)(inv))), clamp01(1 - behind * inv), first,
                 npix, rt);
#endif
}

#if BLEND
kernel void blend_layer(global const ulong *vis, global const ulong *layer, global real4 *accum,
                        global int *n_layer, SURFACE_ARGS, const int plane, const int npix, const int width,
                        const int height, const int16 rt, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int first = GLOBAL_ID * LANES;
    if (first >= npix) return;
    SurfaceRefs r = SURFACE_REFS;
    int found = 0;
    for (int s = 0; s < SAMPLES; ++s) {
        intv under = pixel_triangles(vis + s * plane, first, npix);
        intv tri = pixel_triangles(layer + s * plane, first, npix);
        intv has = tri >= 0 && tri != under;             /* a translucent surface in front */
        if (!ANY(has)) continue;
        realv alpha;
        vec3v c = surface_color(r, tri, first, rt, &alpha);
        intv_lanes hl = {has};
        realv_lanes cx = {c.x}, cy = {c.y}, cz = {c.z}, al = {alpha};
        for (int k = 0; k < LANES && first + k < npix; ++k) {
            if (!hl.s[k]) continue;
            global real4 *a = accum + s * plane + first + k;
            real4 v = *a;
            real t = v.w * al.s[k];                      /* under: C += T a c, T *= 1 - a */
            *a = (real4)(v.x + t * cx.s[k], v.y + t * cy.s[k], v.z + t * cz.s[k], v.w * (1 - al.s[k]));
            ++found;
        }
    }
    if (found) atomic_add(n_layer, found);
}
#endif

kernel void resolve_visibility(global const ulong *vis, global const int *tris, global const real *pos,
                               global const real *params, global int *vis_tri, global real2 *vis_bary,
                               const int npix, const int width, const int height, const int16 rt, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int first = GLOBAL_ID * LANES;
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
