/* common.h: what every stage includes: defs.h (enums, record layouts), lanes.h (precision,
 * lanes, stable helpers), lighting.h (lighting and fog), raster.h (the rasterizer's records),
 * texture.h (texture sampling).
 *
 * Specialisation: every feature below is a -D define built by clshade/opencl/features.py. In a
 * specialised build they are literals, so a term the scene does not use is folded away and
 * light loops have compile-time trip counts. In the generic build (--no-specialize) the
 * HAS_* flags are 1 and the counts and modes name fields of the kernel argument `rt`.
 *
 */
#ifndef CLSHADE_COMMON_H
#define CLSHADE_COMMON_H

#include "defs.h"
#include "lanes.h"
#include "lighting.h"
#include "raster.h"
#include "texture.h"

/* ---- the grid -------------------------------------------------------------------------------
 * GLOBAL_ID is the work-item's index in the grid the host asked for. On PoCL the host widens a
 * grid of fewer than 65536 work-items (opencl/programs.py Kernel and min_grid): PoCL compiles
 * a kernel's code apart for narrower grids, so one build then serves every image and mesh. The
 * real work-groups are every grid_stride-th one of the wider grid, so that each thread's run of
 * work-groups (PoCL hands a thread 32 per thread of the device at a time, or more) holds its
 * share of them; the groups between return at once (GRID_SKIPPED). Every kernel over a grid
 * takes the int grid_stride (1: the grid as asked). */
#define GRID_SKIPPED (get_group_id(0) % grid_stride != 0)
#define GLOBAL_ID ((int)(get_group_id(0) / grid_stride * get_local_size(0) + get_local_id(0)))

#endif
