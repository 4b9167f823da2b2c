/* bin.cl: sort the larger set-up pieces (setup.cl's `large`) into screen tiles of TILE x TILE
 * pixels, on the device: the host reads no count between the stages (it reads the counts with
 * the image, and runs the frame again with more room where they did not fit).
 *
 * kernel bin_count (one work-item per set-up piece in [first, first + n), below count[0])
 *   large       (S)      SetupTri  in
 *   count       (1)      int       in      how many pieces setup wrote (setup.cl n_large)
 *   tile_count  (tiles)  int       in/out  zeroed before; += number of pieces touching the tile
 *   first, n, tiles_x    int       in
 *
 * kernel tile_scan (one work-item)
 *   tile_count  (tiles)    int     in
 *   tile_start  (tiles+1)  int     out     exclusive scan of tile_count; [tiles] = the pairs
 *   tile_fill   (tiles)    int     out     zeros, for bin_fill
 *   n_tiles                int     in
 *
 * kernel bin_fill (the range of bin_count)
 *   large       (S)        SetupTri  in
 *   count       (1)        int       in
 *   tile_start  (tiles+1)  int       in      tile_scan's
 *   tile_fill   (tiles)    int       in/out  slots used so far
 *   tile_list   (cap)      int       out     indices into large, grouped by tile (nothing is
 *                                            written past cap: the frame then runs again)
 *   first, n, tiles_x, cap int       in
 *
 * The order inside a tile's list depends on the atomics; the rasterizer's depth test
 * breaks ties by triangle id, so the image does not.
 */
#include "common.h"

kernel void bin_count(global const SetupTri *setup, global const int *count, global int *tile_count,
                      const int first, const int n, const int tiles_x, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int i = GLOBAL_ID;
    if (i >= MIN_(n, count[0] - first)) return;
    global const SetupTri *t = setup + first + i;
    for (int ty = t->y0 / TILE; ty <= t->y1 / TILE; ++ty)
        for (int tx = t->x0 / TILE; tx <= t->x1 / TILE; ++tx)
            atomic_inc(tile_count + ty * tiles_x + tx);
}

kernel void tile_scan(global const int *tile_count, global int *tile_start, global int *tile_fill,
                      const int n_tiles)
{
    int sum = 0;
    for (int t = 0; t < n_tiles; ++t) {
        tile_start[t] = sum;
        sum += tile_count[t];
        tile_fill[t] = 0;
    }
    tile_start[n_tiles] = sum;
}

kernel void bin_fill(global const SetupTri *setup, global const int *count, global const int *tile_start,
                     global int *tile_fill, global int *tile_list,
                     const int first, const int n, const int tiles_x, const int cap, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int i = GLOBAL_ID;
    if (i >= MIN_(n, count[0] - first)) return;
    global const SetupTri *t = setup + first + i;
    for (int ty = t->y0 / TILE; ty <= t->y1 / TILE; ++ty)
        for (int tx = t->x0 / TILE; tx <= t->x1 / TILE; ++tx) {
            int tile = ty * tiles_x + tx;
            int slot = tile_start[tile] + atomic_inc(tile_fill + tile);
            if (slot < cap) tile_list[slot] = first + i;
        }
}
