/* resolve.cl: colours to 8-bit RGBA.
 *
 * kernel resolve (one work-item per pixel)
 *   color  (P)  real4   in   colour in [0, 1]
 *   rgba   (P)  uchar4  out  round(255 c), saturated
 *   npix   int
 */
#include "common.h"

kernel void resolve(global const real4 *color, global uchar4 *rgba, const int npix)
{
    int i = get_global_id(0);
    if (i >= npix) return;
    real4 c = color[i];          /* in [0, 1]: round to nearest (even), no saturation needed */
    rgba[i] = (uchar4)((uchar)r_rint(c.x * 255), (uchar)r_rint(c.y * 255), (uchar)r_rint(c.z * 255),
                       (uchar)r_rint(c.w * 255));
}
