/* fog.cl: fog factor tables and per-vertex fog.
 *
 * kernel fog_table (one work-item per LANES entries; launched only with table fog)
 *   fog_table       (N)  real  out  f at N distances evenly spaced over [z0, z1]
 *   fog_table_size  int       N
 *   fog             (FOG_STRIDE) real in   the fog parameter record (defs.h)
 *   rt     int16
 *
 * kernel vertex_fog (one work-item per LANES vertices; launched only with per-vertex fog)
 *   pos     (V*4) real  in   eye-relative positions (rows of 4)
 *   params  (PARAM_STRIDE) real in  frame parameters (defs.h)
 *   fog     (FOG_STRIDE) real in
 *   fog_table (N) real  in   read only with FOG_TABLE; fog_table_size int: N
 *   vfog    (V)   real  out  f at each vertex
 */
#include "common.h"

INLINE void store_lanes(global real *out, realv f, int first, int n)
{
    realv_lanes u = {f};
    for (int k = 0; k < LANES && first + k < n; ++k) out[first + k] = u.s[k];
}

kernel void fog_table(global real *fog_table, const int fog_table_size, global const real *fog, const int16 rt,
                      const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    const int n = fog_table_size;
    int first = GLOBAL_ID * LANES;
    if (first >= n) return;
    real z0 = fog[FOG_TABLE_Z0], z1 = fog[FOG_TABLE_Z1];
    realv i = convert_realv(lane_index(first, n));
    realv z = SELECT(z0 + (z1 - z0) * (i / (real)(n - 1)), (realv)(z1), i == (real)(n - 1));
    store_lanes(fog_table, fog_factor(FOG_MODE, z, fog), first, n);
}

kernel void vertex_fog(global const real *pos, global const real *params, global const real *fog,
                       global const real *fog_table, const int fog_table_size, global real *vfog,
                       const int nv, const int16 rt, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int first = GLOBAL_ID * LANES;
    if (first >= nv) return;
    realv z = fog_distance(FOG_DISTANCE, gather3(pos, lane_index(first, nv)), READ3(params, PARAM_FORWARD));
    store_lanes(vfog, fog_at(FOG_MODE, FOG_TABLE, z, fog, fog_table, fog_table_size), first, nv);
}
