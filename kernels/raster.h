/* raster.h: the rasterizer's records and its fixed-point conventions, shared by setup.cl and
 * raster.cl.
 */
#ifndef CLSHADE_RASTER_H
#define CLSHADE_RASTER_H

#include "lanes.h"

/* ---- rasterizer records -------------------------------------------------------------------- */
/* Sub-pixel precision of the fixed-point rasterizer: 1/SUBPIXEL of a pixel. */
#define SUBPIXEL_BITS 8
#define SUBPIXEL (1 << SUBPIXEL_BITS)
/* Guard band: triangles are clipped to |x|, |y| <= GUARD w in clip space, which keeps the
 * fixed-point edge functions inside 64-bit integers for images up to 16384 pixels. */
#define GUARD 4.0f

/* Triangles whose pixel bounding box holds at most SMALL_AREA pixels are rasterized by the
 * work-item that sets them up (setup.cl); larger ones are binned into tiles. 0: tiles only. */
#ifndef SMALL_AREA
#define SMALL_AREA 0
#endif
#define IS_SMALL(t) (SMALL_AREA > 0 && ((t).x1 - (t).x0 + 1) * ((t).y1 - (t).y0 + 1) <= SMALL_AREA)

/* A screen-space triangle ready for rasterization (one per clipped piece of a triangle).
 * Edge function i is E_i(x, y) = a[i] x + b[i] y + c[i] in fixed point at pixel centres; a
 * pixel is covered when all three are >= 0 (the top-left rule is folded into c). */
typedef struct {
    long c[3];
    int a[3], b[3];
    int tri;                 /* original triangle, -1 = culled */
    int x0, y0, x1, y1;      /* covered pixel bounding box, inclusive */
    float inv_area;          /* 1 / (2 * area) in fixed point units */
    float key[3];            /* depth key per vertex (larger = nearer): 1/w, or (1 - z_ndc)/2 */
} SetupTri;

/* Window position of clip-space point q in fixed point (1/SUBPIXEL pixel), y down, pixel
 * centres at .5: the vertex snapping that coverage is exact for. */
INLINE void snap(float4 q, int width, int height, const int projection, long *X, long *Y)
{
    float iw = 1.0f / (projection == PROJECTION_PERSPECTIVE ? q.w : 1.0f);
    float sx = (q.x * iw * 0.5f + 0.5f) * (float)width;
    float sy = (0.5f - q.y * iw * 0.5f) * (float)height;
    *X = (long)f_rint(sx * (float)SUBPIXEL);
    *Y = (long)f_rint(sy * (float)SUBPIXEL);
}

/* snap for lanes of corners, with the same operations in the same order (so the same bits) */
INLINE void snapv(floatv qx, floatv qy, floatv qw, int width, int height, longv *X, longv *Y)
{
    floatv iw = 1.0f / qw;                         /* qw = 1 for orthographic projection */
    *X = CONVERT(long, rint((qx * iw * 0.5f + 0.5f) * (float)width * (float)SUBPIXEL));
    *Y = CONVERT(long, rint((0.5f - qy * iw * 0.5f) * (float)height * (float)SUBPIXEL));
}

/* Visibility words: the depth key's bits (a non-negative float orders as its bits) over the
 * complement of the triangle id, so the larger word is the nearer triangle and, of equal
 * keys, the smaller id. 0 = background. */
INLINE ulong pack_visibility(float key, int tri)
{
    return ((ulong)(as_uint(key) & 0x7fffffffu) << 32) | (ulong)(0xffffffffu - (uint)tri);
}
INLINE ulongv pack_visibilityv(floatv key, int tri)
{
    return (CONVERT(ulong, AS(uint, key) & 0x7fffffffu) << 32) | (ulongv)(0xffffffffu - (uint)tri);
}



#endif
