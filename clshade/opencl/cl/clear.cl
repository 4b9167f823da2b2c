/* clear.cl: the visibility words (and the cut-outs' floor) set to one value before a frame.
 *
 * A kernel, not clEnqueueFillBuffer: PoCL fills with one thread, 1.5-1.9 ms for the 16.6 MB of
 * a 1080p frame's words, where this kernel's vector stores on every core take 0.6-0.9 ms.
 *
 * kernel clear_words (one work-item per LANES consecutive words)
 *   words  (n)  ulong  out  each = hi 2^32 + lo
 *   n           int    in
 *   lo, hi      uint   in
 */
#include "common.h"

kernel void clear_words(global ulong *words, const int n, const uint lo, const uint hi, const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int first = GLOBAL_ID * LANES;
    if (first >= n) return;
#if LANES > 1
    if (first + LANES <= n) {
        /* LANES words as two vectors of LANES uints: lo, hi, lo, hi, ... (little-endian) */
        uintv v = SELECT((uintv)(lo), (uintv)(hi), ((intv)LANE_IOTA & 1) != 0);
        global uintv *p = (global uintv *)(words + first);
        p[0] = v;
        p[1] = v;
        return;
    }
#endif
    for (int i = first; i < MIN_(first + LANES, n); ++i) words[i] = (ulong)hi << 32 | lo;
}
