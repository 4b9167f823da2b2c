/* resolve.cl: colours to 8-bit RGBA, through the display transform.
 *
 * kernel resolve (one work-item per pixel)
 *   color  (P)  real4   in   colour in [0, 1], linear
 *   rgba   (P)  uchar4  out  round(255 c), after the display transform (DISPLAY: none | srgb)
 *   npix   int
 *   rt     int16        runtime parameters of the generic build (DISPLAY = rt.RT_DISPLAY)
 */
#include "common.h"

#ifndef DISPLAY
#define DISPLAY DISPLAY_NONE
#endif

/* sRGB's transfer function (IEC 61966-2-1): linear [0, 1] -> encoded [0, 1] */
INLINE real srgb_encode(real c)
{
    return c <= (real)0.0031308 ? (real)12.92 * c
                                : (real)1.055 * exp2(log2(c) * (real)(1 / 2.4)) - (real)0.055;
}

kernel void resolve(global const real4 *color, global uchar4 *rgba, const int npix, const int16 rt)
{
    int i = get_global_id(0);
    if (i >= npix) return;
    real4 c = color[i];          /* in [0, 1]: round to nearest (even), no saturation needed */
    if (DISPLAY == DISPLAY_SRGB)
        c = clamp((real4)(srgb_encode(c.x), srgb_encode(c.y), srgb_encode(c.z), c.w), (real)0, (real)1);
    rgba[i] = (uchar4)((uchar)r_rint(c.x * 255), (uchar)r_rint(c.y * 255), (uchar)r_rint(c.z * 255),
                       (uchar)r_rint(c.w * 255));
}
