/* light_tiles.cl: per screen tile, the positional lights that may reach one of its pixels (light
 * culling, HAS_LIGHT_RANGE, in perspective; the shading stage then tests only those).
 *
 * kernel light_tiles (one work-item per tile of TILE x TILE pixels)
 *   vis     (H*W)             ulong  in   visibility words: the depth key 1/w of each covered pixel
 *   lights  (L*LIGHT_STRIDE)  real   in   eye-relative positions and LIGHT_RANGE2
 *   params  (PARAM_STRIDE)    real   in   the pixels' rays and the viewing direction
 *   masks   (tiles*MASK_WORDS) uint  out  bit k % 32 of word k / 32: light k may reach a pixel
 *                                         of the tile (directional lights: never set)
 *   width, height, tiles_x, n_tiles  int
 *
 * A tile's covered pixels lie between the view depths z0 = 1 / max key and z1 = 1 / min key on
 * the rays through its corner pixels, inside the box of those eight points; a light is kept
 * where the box comes within its range. Depths and box are padded by a thousandth, so the
 * rounding of the keys (against the points that shading interpolates) never drops a light that
 * a pixel's own test would keep: the tiles only skip tests, the image is the same.
 */
#include "common.h"

#ifndef MASK_WORDS
#define MASK_WORDS 1
#endif

/* The point at view depth z on the ray through pixel (x, y): direction d scaled to d . f = z. */
INLINE real3 at_depth(global const real *params, real3 forward, int x, int y, int width, int height, real z)
{
    real u = (real)x - (real)0.5 * (real)(width - 1), v = (real)y - (real)0.5 * (real)(height - 1);
    real3 d = READ3(params, PARAM_RAY_DIRECTION) + u * READ3(params, PARAM_RAY_DIRECTION_DU)
              + v * READ3(params, PARAM_RAY_DIRECTION_DV);
    return d * (z / dot(d, forward));
}

/* Whether a spot light's cone (apex c) may meet the box [lo, hi]: the box's bounding sphere
 * against the cone (its centre's distance from the cone's surface against its radius). A cone
 * of 90 degrees or more is kept. */
INLINE bool in_cone(global const real *L, real3 c, real3 lo, real3 hi)
{
    real tmax = L[LIGHT_SPOT_TMAX];                    /* 1 - cos(cutoff) */
    if (!(tmax < (real)0.999)) return true;
    real cos_c = 1 - tmax, sin_c = r_sqrt(tmax * (2 - tmax));
    real3 m = (real)0.5 * (lo + hi) - c, s = READ3(L, LIGHT_DIRECTION), e = hi - lo;
    real radius = (real)0.5 * r_sqrt(e.x * e.x + e.y * e.y + e.z * e.z) * (real)1.001;
    real along = m.x * s.x + m.y * s.y + m.z * s.z, mm = m.x * m.x + m.y * m.y + m.z * m.z;
    real across = r_sqrt(MAX_(mm - along * along, (real)0));
    return cos_c * across - sin_c * along <= radius * (real)1.001 + (real)1e-3 * r_sqrt(mm);
}

kernel void light_tiles(global const ulong *vis, global const real *lights, global const real *params,
                        global uint *masks, const int width, const int height, const int tiles_x,
                        const int n_tiles)
{
    int tile = get_global_id(0);
    if (tile >= n_tiles) return;
    int x0 = (tile % tiles_x) * TILE, y0 = (tile / tiles_x) * TILE;
    int x1 = MIN_(x0 + TILE, width) - 1, y1 = MIN_(y0 + TILE, height) - 1;

    /* the depth keys' range over the tile's covered pixels (keys are positive floats) */
    uint kmin = 0xffffffffu, kmax = 0;
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
            ulong w = vis[y * width + x];
            uint key = (uint)(w >> 32);                /* the float's bits: ordered as the floats */
            if (w != 0) { kmin = MIN_(kmin, key); kmax = MAX_(kmax, key); }
        }
    uint mask[MASK_WORDS];
    for (int i = 0; i < MASK_WORDS; ++i) mask[i] = 0;
    if (kmax > 0) {
        real3 forward = READ3(params, PARAM_FORWARD);
        real z0 = (real)1 / (real)as_float(kmax) * (real)0.999, z1 = (real)1 / (real)as_float(kmin) * (real)1.001;
        real3 lo = at_depth(params, forward, x0, y0, width, height, z0), hi = lo;
        for (int c = 0; c < 8; ++c) {              /* the box of the eight corners */
            real3 p = at_depth(params, forward, c & 1 ? x1 : x0, c & 2 ? y1 : y0, width, height, c & 4 ? z1 : z0);
            lo = (real3)(MIN_(lo.x, p.x), MIN_(lo.y, p.y), MIN_(lo.z, p.z));
            hi = (real3)(MAX_(hi.x, p.x), MAX_(hi.y, p.y), MAX_(hi.z, p.z));
        }
        /* and a thousandth of its distance around it: shading's points are the rays' hits on
           the triangles, clamped onto them, off the rays by a rounding at most */
        real3 far = (real3)(MAX_(-lo.x, hi.x), MAX_(-lo.y, hi.y), MAX_(-lo.z, hi.z));
        real pad = (real)1e-3 * MAX_(far.x, MAX_(far.y, far.z));
        lo -= pad;
        hi += pad;
        for (int k = NUM_DIRECTIONAL; k < NUM_DIRECTIONAL + NUM_POINT + NUM_SPOT; ++k) {
            global const real *L = lights + k * LIGHT_STRIDE;
            real3 c = READ3(L, LIGHT_POSITION);
            real3 out = (real3)(MAX_(MAX_(lo.x - c.x, c.x - hi.x), (real)0), MAX_(MAX_(lo.y - c.y, c.y - hi.y), (real)0),
                                MAX_(MAX_(lo.z - c.z, c.z - hi.z), (real)0));
            real range2 = L[LIGHT_RANGE2];                 /* Inf: never culled */
            bool keep = range2 == INFINITY || out.x * out.x + out.y * out.y + out.z * out.z < range2;
            if (keep && k >= NUM_DIRECTIONAL + NUM_POINT)
                keep = in_cone(L, c, lo, hi);
            if (keep) mask[k >> 5] |= 1u << (k & 31);
        }
    }
    for (int i = 0; i < MASK_WORDS; ++i) masks[tile * MASK_WORDS + i] = mask[i];
}
