/* light_tiles.cl: per screen tile, the positional lights that may reach one of its pixels (light
 * culling, HAS_LIGHT_RANGE, in perspective; the shading stage then tests only those).
 *
 * kernel light_tiles (one work-item per tile of TILE x TILE pixels)
 *   vis     (H*W)             ulong  in   visibility words: the depth key 1/w of each covered pixel
 *   light_bounds  (BOUND_ROWS*n_bounds) real in the lights' positions, ranges and cones as rows of
 *                                         n_bounds (the lights padded to a multiple of LANES;
 *                                         defs.h BOUND_*, opencl/pack.py pack_light_bounds)
 *   params  (PARAM_STRIDE)    real   in   the pixels' rays and the viewing direction
 *   tile_lights   (tiles*MASK_WORDS) uint  out  bit k % 32 of word k / 32: light k may reach a pixel
 *                                         of the tile (directional lights: never set)
 *   width, height, tiles_x, n_tiles, n_bounds  int
 *
 * Each work-item reads its tile's depth keys LANES pixels at a time and tests LANES lights at
 * a time.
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

/* Whether the lanes' spot lights' cones (apex c, direction s, tmax = 1 - cos(cutoff)) may meet
 * the box with centre mid and bounding-sphere radius `radius`: the centre's distance from the
 * cone's surface against the radius. A cone of 90 degrees or more (and a point light's, tmax 1)
 * is kept. */
INLINE maskv in_cones(realv tmax, vec3v c, vec3v s, real3 mid, real radius)
{
    realv cos_c = 1 - tmax, sin_c = sqrt_lanes(fmax_lanes(tmax * (2 - tmax), (realv)(0)));
    vec3v m = sub3(v3_uniform(mid), c);
    realv along = dotv(m, s), mm = dotv(m, m);
    realv across = sqrt_lanes(fmax_lanes(mm - along * along, (realv)(0)));
    return !(tmax < (real)0.999) || cos_c * across - sin_c * along <= radius * (real)1.001 + (real)1e-3 * sqrt_lanes(mm);
}

/* The depth keys' range [*kmin, *kmax] over the tile's covered pixels (keys are positive
 * floats, whose bits order as the floats do; *kmax = 0: none covered), LANES pixels of a row at a
 * time. */
INLINE void key_range(global const ulong *vis, int width, int x0, int y0, int x1, int y1, uint *kmin, uint *kmax)
{
    intv lo = (intv)(0x7fffffff), hi = (intv)(0);
    for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; x += LANES) {
            global const ulong *row = vis + y * width + x;
            ulongv w;
            if (x + LANES - 1 <= x1 && (y * width + x) % LANES == 0) {
                w = *(global const ulongv *)row;         /* aligned, every lane in the tile */
            } else {
#define WORD_LANE(k) LANE(w, k) = x + 0x##k <= x1 ? row[0x##k] : 0;
                EACH_LANE(WORD_LANE)
#undef WORD_LANE
            }
            intv key = LOW_INT(AS(long, w >> 32));        /* below 2^31: the signed order is the keys' */
            intv covered = (LOW_INT(AS(long, w)) | key) != 0;      /* word 0: background */
            lo = SELECT(lo, key, covered && key < lo);
            hi = SELECT(hi, key, covered && key > hi);
        }
    intv_lanes l = {lo}, h = {hi};
    *kmin = 0xffffffffu;
    *kmax = 0;
    for (int k = 0; k < LANES; ++k) {
        if (h.s[k] > 0) *kmin = MIN_(*kmin, (uint)l.s[k]);
        *kmax = MAX_(*kmax, (uint)h.s[k]);
    }
}

kernel void light_tiles(global const ulong *vis, global const real *light_bounds, global const real *params,
                        global uint *tile_lights, const int width, const int height, const int tiles_x,
                        const int n_tiles, const int n_bounds, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int tile = GLOBAL_ID;
    if (tile >= n_tiles) return;
    int x0 = (tile % tiles_x) * TILE, y0 = (tile / tiles_x) * TILE;
    int x1 = MIN_(x0 + TILE, width) - 1, y1 = MIN_(y0 + TILE, height) - 1;

    uint kmin, kmax;
    key_range(vis, width, x0, y0, x1, y1, &kmin, &kmax);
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
        real3 mid = (real)0.5 * (lo + hi), e = hi - lo;
        real radius = (real)0.5 * r_sqrt(e.x * e.x + e.y * e.y + e.z * e.z) * (real)1.001;
        /* LANES lights at a time: kept where the box comes within the light's range (range2
           saturated: never culled) and, for spot lights, where it may meet the cone */
        for (int k = 0; k < n_bounds; k += LANES) {
#define ROW(f) (*(global const realv *)(light_bounds + (f) * n_bounds + k))
            vec3v c = v3(ROW(BOUND_X), ROW(BOUND_Y), ROW(BOUND_Z));
            realv dx = fmax_lanes(fmax_lanes(lo.x - c.x, c.x - hi.x), (realv)(0));
            realv dy = fmax_lanes(fmax_lanes(lo.y - c.y, c.y - hi.y), (realv)(0));
            realv dz = fmax_lanes(fmax_lanes(lo.z - c.z, c.z - hi.z), (realv)(0));
            realv range2 = ROW(BOUND_RANGE2);
            maskv keep = range2 >= REAL_MAX || (dx * dx + dy * dy + dz * dz < range2);
            if (ANY(keep))
                keep = keep && in_cones(ROW(BOUND_SPOT_TMAX), c, v3(ROW(BOUND_DIR_X), ROW(BOUND_DIR_Y), ROW(BOUND_DIR_Z)),
                                        mid, radius);
#undef ROW
            mask[k >> 5] |= MASK_BITS(keep) << (k & 31);
        }
    }
    for (int i = 0; i < MASK_WORDS; ++i) tile_lights[tile * MASK_WORDS + i] = mask[i];
}
