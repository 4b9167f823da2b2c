/* bin.cl: sort the larger set-up pieces (setup.cl's `large`) into screen tiles of TILE x TILE pixels.
 *
 * kernel bin_count (one work-item per set-up triangle in [first, first + n))
 *   large       (S)      SetupTri  in
 *   tile_count  (tiles)  int       in/out  += number of triangles touching the tile
 *   first, n, tiles_x    int       in
 *
 * kernel bin_fill (same range)
 *   large       (S)        SetupTri  in
 *   tile_start  (tiles+1)  int       in      exclusive scan of tile_count
 *   tile_fill   (tiles)    int       in/out  zeroed before; slots used so far
 *   tile_list   (pairs)    int       out     indices into large, grouped by tile
 *
 * The order inside a tile's list depends on the atomics; the rasterizer's depth test
 * breaks ties by triangle id, so the image does not.
 */
#include "common.h"

kernel void bin_count(global const SetupTri *setup, global int *tile_count,
                      const int first, const int n, const int tiles_x)
{
    int i = get_global_id(0);
    if (i >= n) return;
    global const SetupTri *t = setup + first + i;
    for (int ty = t->y0 / TILE; ty <= t->y1 / TILE; ++ty)
        for (int tx = t->x0 / TILE; tx <= t->x1 / TILE; ++tx)
            atomic_inc(tile_count + ty * tiles_x + tx);
}

kernel void bin_fill(global const SetupTri *setup, global const int *tile_start,
                     global int *tile_fill, global int *tile_list,
                     const int first, const int n, const int tiles_x)
{
    int i = get_global_id(0);
    if (i >= n) return;
    global const SetupTri *t = setup + first + i;
    for (int ty = t->y0 / TILE; ty <= t->y1 / TILE; ++ty)
        for (int tx = t->x0 / TILE; tx <= t->x1 / TILE; ++tx) {
            int tile = ty * tiles_x + tx;
            tile_list[tile_start[tile] + atomic_inc(tile_fill + tile)] = first + i;
        }
}
