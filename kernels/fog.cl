/* fog.cl: fog factor tables and per-vertex fog.
 *
 * kernel fog_table (one work-item per entry; launched only with table fog)
 *   table  (N)  real  out  f at N distances evenly spaced over [z0, z1]
 *   n      int
 *   fog    (FOG_PARAMS) real in  color(3) start end density z0 z1
 *   rt     int16
 *
 * kernel vertex_fog (one work-item per vertex; launched only with per-vertex fog)
 *   pos     (V*3) real  in   eye-relative positions
 *   params  (9)   real  in   global ambient, forward, background
 *   fog     (FOG_PARAMS) real in
 *   table   (N)   real  in   read only with FOG_TABLE
 *   vfog    (V)   real  out  f at each vertex
 */
#include "common.h"

kernel void fog_table(global real *table, const int n, global const real *fog, const int16 rt)
{
    int i = get_global_id(0);
    if (i >= n) return;
    real z0 = fog[6], z1 = fog[7];
    real z = i == n - 1 ? z1 : z0 + (z1 - z0) * ((real)i / (real)(n - 1));
    table[i] = fog_factor(FOG_MODE, z, fog);
}

kernel void vertex_fog(global const real *pos, global const real *params, global const real *fog,
                       global const real *table, const int table_n, global real *vfog,
                       const int nv, const int16 rt)
{
    int i = get_global_id(0);
    if (i >= nv) return;
    real z = fog_distance(FOG_DISTANCE, LOAD3(i, pos), LOAD3(PARAM_FORWARD, params));
    vfog[i] = fog_at(FOG_MODE, FOG_TABLE, z, fog, table, table_n);
}
