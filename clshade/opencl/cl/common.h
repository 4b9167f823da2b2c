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

#endif
