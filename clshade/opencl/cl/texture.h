/* texture.h: UsdUVTexture sampled in lanes (docs/spec.md §7); compiled only where the scene
 * has textures (TEX_FILTER > 0), with only the slots it textures (TEX_DIFFUSE ...).
 *
 * Buffers (clshade/scene/textures.py builds them):
 *   texels    (N)        uchar4  RGBA, every level of every image, rows bottom first (t = 0)
 *   levels    (K*4)      int     per level: first texel, width, height, 0
 *   bindings  (B*BIND_STRIDE) real  per binding: level 0, level count, channel, wraps, decode,
 *                                   UsdTransform2d, scale and bias (defs.h BIND_*)
 *   mat_slots (M*NUM_SLOTS) int  binding of each material's slot, -1 = the material's constant
 *   lut       (512)      real    the value of each 8-bit code: raw, then sRGB-decoded
 *   uv        (V*2)      real    st per vertex
 */
#ifndef CLSHADE_TEXTURE_H
#define CLSHADE_TEXTURE_H

#include "defs.h"
#include "lanes.h"
#include "raster.h"

#ifndef HAS_TEXTURES
#define HAS_TEXTURES 0
#endif
#ifndef TEX_FILTER
#define TEX_FILTER 0
#endif
#ifndef TEX_DIFFUSE
#define TEX_DIFFUSE 0
#endif
#ifndef TEX_EMISSIVE
#define TEX_EMISSIVE 0
#endif
#ifndef TEX_SPECULAR
#define TEX_SPECULAR 0
#endif
#ifndef TEX_SHININESS
#define TEX_SHININESS 0
#endif
#ifndef TEX_OPACITY
#define TEX_OPACITY 0
#endif

/* Gouraud and flat shading of a textured diffuse colour keep E + S and A apart (docs/spec.md
 * §7): per vertex (face) VC_PARTS colours of 3 reals, each in a row of 4 (shade.cl reads them with
 * gather3_rows), per side, in VC_STRIDE reals; FC_STRIDE per face */
#define TEX_MODULATE (HAS_TEXTURES && TEX_DIFFUSE && (HAS_GOURAUD || HAS_FLAT))
#define VC_PARTS (TEX_MODULATE ? 2 : 1)
#define VC_STRIDE (4 * VC_PARTS * (TWO_SIDED ? 2 : 1))
#define FC_STRIDE (4 * VC_PARTS)

/* the buffers above, passed on together */
typedef struct {
    global const uchar4 *texels;
    global const int *levels;
    global const real *bindings;
    global const int *mat_slots;
    global const real *lut;
} TexRefs;

/* st at the lanes' pixels and its derivatives per pixel step in x and y */
typedef struct { realv s, t, sx, tx, sy, ty; } StFrame;

/* The lanes' st, interpolated with the perspective-correct barycentrics b0, b1, b2, and its
 * exact screen-space derivatives from the triangle's clip-space corners c_i = (x_i, y_i, w_i):
 * with g_i = c_j x c_k, E_i = g_i . P at the pixel centre P = (x_ndc, y_ndc, 1) and D = sum E_i,
 * st = sum E_i st_i / D, so d st / d x_ndc = sum_i g_i.x (st_i - st) / D (and y alike); a
 * pixel step is 2 / width in x_ndc and -2 / height in y_ndc. No finite differences. */
INLINE StFrame st_frame(global const float4 *clip, global const real *uv, intv i0, intv i1, intv i2,
                        realv b0, realv b1, realv b2, int first, int npix, int width, int height,
                        const int projection)
{
    intv ids[3] = {i0, i1, i2};
    vec3v c[3];
    realv u[3], w[3];
    for (int i = 0; i < 3; ++i) {
        intv v = ids[i];
        floatv x, y, z, q;
        gather_float4(clip, v, &x, &y, &z, &q);
        if (projection != PROJECTION_PERSPECTIVE) q = 1.0f;
        c[i] = v3(realv_of_floats(x), realv_of_floats(y), realv_of_floats(q));
        realv us, ws;
#define UV_LANE(k) { LANE(us, k) = uv[2 * LANE(v, k)]; LANE(ws, k) = uv[2 * LANE(v, k) + 1]; }
        EACH_LANE(UV_LANE)
#undef UV_LANE
        u[i] = us; w[i] = ws;
    }
    StFrame f;
    f.s = b0 * u[0] + b1 * u[1] + b2 * u[2];
    f.t = b0 * w[0] + b1 * w[1] + b2 * w[2];
    intv px, py;                                  /* lane k's pixel is first + k */
    pixel_coords(first, npix, width, &px, &py);
    realv xn = (convert_realv(px) + (real)0.5) / (real)width * 2 - 1;
    realv yn = 1 - (convert_realv(py) + (real)0.5) / (real)height * 2;
    vec3v P = v3(xn, yn, (realv)(1));
    vec3v g[3];
    realv D = 0;
    for (int i = 0; i < 3; ++i) {
        g[i] = crossv(c[(i + 1) % 3], c[(i + 2) % 3]);
        D += dotv(g[i], P);
    }
    f.sx = f.tx = f.sy = f.ty = 0;
    for (int i = 0; i < 3; ++i) {
        f.sx += g[i].x * (u[i] - f.s);
        f.tx += g[i].x * (w[i] - f.t);
        f.sy += g[i].y * (u[i] - f.s);
        f.ty += g[i].y * (w[i] - f.t);
    }
    realv kx = (real)2 / (real)width / D, ky = (real)-2 / (real)height / D;
    f.sx *= kx; f.tx *= kx; f.sy *= ky; f.ty *= ky;
    return f;
}

/* texel index along an axis of n texels, wrapped (black: clamped here, zeroed by the caller).
 * The coordinates were reduced first (reduce_coord), so x lies within one period of the
 * range: [-1, n] for repeat, [-1, 2n] for mirror; a select or two wraps it, with no integer
 * division (which vector units do not have). */
INLINE intv wrap_index(intv x, intv n, intv mode)
{
    intv r = SELECT(x, x + n, x < 0);
    r = SELECT(r, r - n, r >= n);                                   /* repeat */
    intv n2 = 2 * n;
    intv m = SELECT(x, x + n2, x < 0);
    m = SELECT(m, m - n2, m >= n2);
    intv mirror = SELECT(m, n2 - 1 - m, m >= n);                    /* mirror: period 2n */
    intv edge = clamp(x, (intv)(0), n - 1);                         /* clamp and black */
    intv out = SELECT(r, mirror, mode == WRAP_MIRROR);
    return SELECT(out, edge, mode >= WRAP_CLAMP);
}

/* coordinates brought into a small range where that does not change the texel (repeat:
 * s - floor(s); mirror: modulo 2; clamp, black: within [-1, 2]); NaN and Inf give 0 */
INLINE realv reduce_coord(realv s, intv mode)
{
    s = SELECT((realv)(0), s, s == s && fabs(s) <= (real)1e30);
    maskv m = convert_maskv(mode);
    realv rep = s - floor(s), mir = s - 2 * floor(s * (real)0.5), edge = clamp(s, (real)-1, (real)2);
    realv out = SELECT(rep, mir, m == WRAP_MIRROR);
    return SELECT(out, edge, m >= WRAP_CLAMP);
}

typedef struct { realv r, g, b, a; } rgbav;

/* which channels a sample needs (all lanes' bindings together): RGB, alpha or both */
#define NEED_RGB 1
#define NEED_A 2

INLINE rgbav rgba_scale(rgbav x, realv w)
{
    rgbav o = {x.r * w, x.g * w, x.b * w, x.a * w};
    return o;
}
INLINE rgbav rgba_add(rgbav x, rgbav y)
{
    rgbav o = {x.r + y.r, x.g + y.g, x.b + y.b, x.a + y.a};
    return o;
}

/* lane k's texel (x_k, y_k) of the level at texel offset base_k, width w_k: decoded (RGB through
 * the code table at decode_k = 0 or 256; alpha raw), zero where `keep` is false (black wrap).
 * The lanes are a loop, not unrolled: written lane by lane (EACH_LANE), the eight fetches of a
 * trilinear sample were some 600 loads of straight code, and PoCL took 6.3-6.6 s to compile a
 * textured scene's shading kernel (now 3.5 s), which also ran slower (the textured demo's
 * shading at 1080p 57.5 -> 52.0 ms at width 16, the OpenChessSet's 36.9 -> 31.4 ms). */
INLINE rgbav fetch(TexRefs tex, intv base, intv w, intv x, intv y, intv decode, intv keep, const int need)
{
    intv_lanes at = {base + y * w + x}, kept = {keep}, table = {decode};
    realv_lanes r, g, b, a;
    _Pragma("unroll 1")
    for (int k = 0; k < LANES; ++k) {
        uchar4 t = tex.texels[at.s[k]];
        real on = kept.s[k] ? (real)1 : (real)0;
        int d = table.s[k];
        r.s[k] = need & NEED_RGB ? tex.lut[d + t.x] * on : (real)0;
        g.s[k] = need & NEED_RGB ? tex.lut[d + t.y] * on : (real)0;
        b.s[k] = need & NEED_RGB ? tex.lut[d + t.z] * on : (real)0;
        a.s[k] = need & NEED_A ? tex.lut[t.w] * on : (real)0;
    }
    rgbav o = {r.v, g.v, b.v, a.v};
    return o;
}

/* one level (index lv per lane): nearest, or bilinear with texel centres at half-integers */
INLINE rgbav sample_level(TexRefs tex, intv lv, realv s, realv t, intv wrap_s, intv wrap_t, intv decode,
                          const int nearest, const int need)
{
    intv base = gather_int(tex.levels, lv, 4, 0), w = gather_int(tex.levels, lv, 4, 1),
         h = gather_int(tex.levels, lv, 4, 2);
    realv x = s * convert_realv(w), y = t * convert_realv(h);
    intv black_s = wrap_s == WRAP_BLACK, black_t = wrap_t == WRAP_BLACK;
    if (nearest) {
        intv xi = CONVERT(int, floor(x)), yi = CONVERT(int, floor(y));
        intv keep = (!black_s || (xi >= 0 && xi < w)) && (!black_t || (yi >= 0 && yi < h));
        return fetch(tex, base, w, wrap_index(xi, w, wrap_s), wrap_index(yi, h, wrap_t), decode, keep, need);
    }
    x -= (real)0.5;
    y -= (real)0.5;
    realv fx0 = floor(x), fy0 = floor(y);
    realv fx = x - fx0, fy = y - fy0;                                 /* bilinear weights */
    intv x0 = CONVERT(int, fx0), y0 = CONVERT(int, fy0);
    rgbav sum = {0, 0, 0, 0};
    for (int j = 0; j < 2; ++j)
        for (int i = 0; i < 2; ++i) {
            intv xi = x0 + i, yi = y0 + j;
            intv keep = (!black_s || (xi >= 0 && xi < w)) && (!black_t || (yi >= 0 && yi < h));
            realv weight = (i ? fx : 1 - fx) * (j ? fy : 1 - fy);
            sum = rgba_add(sum, rgba_scale(fetch(tex, base, w, wrap_index(xi, w, wrap_s), wrap_index(yi, h, wrap_t),
                                                 decode, keep, need), weight));
        }
    return sum;
}

/* The value of binding b (per lane) at the lanes' st: SCALE * texel + BIAS, the texel filtered
 * as TEX_FILTER says. Trilinear: the level of detail is log2 of the larger length of the st
 * derivatives in level-0 texels, between the two nearest levels. */
INLINE vec3v sample_binding(TexRefs tex, intv b, StFrame f, const int filter)
{
    global const real *B = tex.bindings;
    intv level0 = CONVERT(int, gather(B, b, BIND_STRIDE, BIND_LEVEL0));
    intv n_levels = CONVERT(int, gather(B, b, BIND_STRIDE, BIND_LEVELS));
    intv channel = CONVERT(int, gather(B, b, BIND_STRIDE, BIND_CHANNEL));
    intv wrap_s = CONVERT(int, gather(B, b, BIND_STRIDE, BIND_WRAP_S));
    intv wrap_t = CONVERT(int, gather(B, b, BIND_STRIDE, BIND_WRAP_T));
    intv decode = CONVERT(int, gather(B, b, BIND_STRIDE, BIND_DECODE)) * 256;
    realv x[6];
    for (int i = 0; i < 6; ++i) x[i] = gather(B, b, BIND_STRIDE, BIND_XFORM + i);
    /* UsdTransform2d: st' = A st + t; derivatives by A alone */
    realv s = x[0] * f.s + x[1] * f.t + x[2], t = x[3] * f.s + x[4] * f.t + x[5];
    const int need = ALL(channel == CHANNEL_RGB) ? NEED_RGB : ANY(channel == CHANNEL_RGB) ? NEED_RGB | NEED_A
                   : ALL(channel == CHANNEL_A) ? NEED_A : NEED_RGB | NEED_A;
    rgbav c;
    if (filter == FILTER_TRILINEAR) {
        realv w0 = convert_realv(gather_int(tex.levels, level0, 4, 1));
        realv h0 = convert_realv(gather_int(tex.levels, level0, 4, 2));
        realv ux = (x[0] * f.sx + x[1] * f.tx) * w0, vx = (x[3] * f.sx + x[4] * f.tx) * h0;
        realv uy = (x[0] * f.sy + x[1] * f.ty) * w0, vy = (x[3] * f.sy + x[4] * f.ty) * h0;
        realv rho2 = fmax(ux * ux + vx * vx, uy * uy + vy * vy);
        realv lod = (real)0.5 * log2(rho2);                           /* log2 of the larger length */
        realv top = convert_realv(n_levels - 1);
        lod = SELECT((realv)(0), clamp(lod, (real)0, top), lod == lod);   /* NaN: level 0 */
        realv fl = fmin(floor(lod), top);
        realv frac = lod - fl;
        intv l0 = CONVERT(int, fl);
        intv l1 = min(l0 + 1, n_levels - 1);
        s = reduce_coord(s, wrap_s);
        t = reduce_coord(t, wrap_t);
        c = sample_level(tex, level0 + l0, s, t, wrap_s, wrap_t, decode, 0, need);
        if (ANY(frac > 0)) {
            rgbav c1 = sample_level(tex, level0 + l1, s, t, wrap_s, wrap_t, decode, 0, need);
            c = rgba_add(rgba_scale(c, 1 - frac), rgba_scale(c1, frac));
        }
    } else {
        s = reduce_coord(s, wrap_s);
        t = reduce_coord(t, wrap_t);
        c = sample_level(tex, level0, s, t, wrap_s, wrap_t, decode, filter == FILTER_NEAREST, need);
    }
    /* the output connected: rgb, or one channel for all three */
    maskv one = convert_maskv(channel != CHANNEL_RGB);
    maskv is_g = convert_maskv(channel == CHANNEL_G), is_b = convert_maskv(channel == CHANNEL_B),
          is_a = convert_maskv(channel == CHANNEL_A);
    realv single = SELECT(SELECT(SELECT(c.r, c.g, is_g), c.b, is_b), c.a, is_a);
    vec3v v = select3(v3(c.r, c.g, c.b), v3(single, single, single), one);
    vec3v scale = gather3_record(B, b, BIND_STRIDE, BIND_SCALE), bias = gather3_record(B, b, BIND_STRIDE, BIND_BIAS);
    return v3(scale.x * v.x + bias.x, scale.y * v.y + bias.y, scale.z * v.z + bias.z);
}

/* the lanes' binding of a material slot (-1: none) */
INLINE intv slot_binding(TexRefs tex, intv material, const int slot)
{
    return gather_int(tex.mat_slots, material, NUM_SLOTS, slot);
}

#endif
