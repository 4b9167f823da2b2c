/* setup_lanes.h: setup.cl's path for small triangles, LANES of them at once (culled, set up
 * and rasterized together from their corners' window positions, with the same arithmetic as
 * setup_one and emit). Included by setup.cl only, after its defines (SMALL_AREA, PEEL) and max_word.
 */
#ifndef CLSHADE_SETUP_LANES_H
#define CLSHADE_SETUP_LANES_H

/* floor(a / SUBPIXEL) for lanes, and integer min and max inline */
#define FLOOR_SUB(a) ((a) >> SUBPIXEL_BITS)
#define VMIN(a, b) SELECT(a, b, (b) < (a))
#define VMAX(a, b) SELECT(a, b, (b) > (a))

/* The lanes' boxes of pixel centres inside their corners' bounds moved by minus (dx, dy). */
#define LANE_BOX(minx, maxx, miny, maxy, dx0, dx1, dy0, dy1, x0, x1, y0, y1)        \
    intv x0 = VMAX(-FLOOR_SUB(-((minx) - (dx1) - SUBPIXEL / 2)), (intv)(0));         \
    intv x1 = VMIN(FLOOR_SUB((maxx) - (dx0) - SUBPIXEL / 2), (intv)(width - 1));      \
    intv y0 = VMAX(-FLOOR_SUB(-((miny) - (dy1) - SUBPIXEL / 2)), (intv)(0));         \
    intv y1 = VMIN(FLOOR_SUB((maxy) - (dy0) - SUBPIXEL / 2), (intv)(height - 1))

/* The lanes in `lanes_hit` (a bit each) take the max of their word and pixel pix's: the words
 * packed in lanes, then lane by lane a read and, where the word is larger, max_word's swap
 * (one loop: 5-7 % less setup than all the reads first and the atomics after, and the swap from
 * the word read another 3-5 %, 1080p benchmark at widths 8 and 16). */
INLINE void max_words(uint lanes_hit, intv pix, floatv key, intv tri, volatile global ulong *vis,
                      global const ulong *peel_floor)
{
    intv_lanes pl = {pix};
    union { ulongv v; ulong s[LANES]; } words = {pack_visibility_lanes(key, tri)};
    for (uint b = lanes_hit; b; b &= b - 1) {
        int k = CTZ(b), p = pl.s[k];
        ulong word = words.s[k];
#if PEEL
        if (word >= peel_floor[p]) word = 0;                       /* peeled: behind the cut only */
#endif
        max_word(vis + p, word, vis[p]);
    }
}

/* Small triangles in lanes: cull, set up and rasterize LANES of them at once, with the
 * same arithmetic as setup_one and emit (the same words, bit for bit). Lanes whose triangle
 * does not fit the 32-bit edge functions (extent of 128 pixels or more) or whose box holds
 * more than SMALL_AREA pixels are returned in the mask for the scalar path. */
INLINE intv setup_lanes(intv *drawn, intv fast, intv tri, const intv *corner_x, const intv *corner_y,
                        const floatv *corner_key, intv two_sided, volatile global ulong *vis,
                        global const ulong *peel_floor, const int width, const int height, const float key_min,
                        Samples sm)
{
    /* the corners' window positions and keys (transform.cl), which the lanes below reorder */
    intv X[3] = {corner_x[0], corner_x[1], corner_x[2]}, Y[3] = {corner_y[0], corner_y[1], corner_y[2]};
    floatv key[3] = {corner_key[0], corner_key[1], corner_key[2]};
    intv minx = VMIN(X[0], VMIN(X[1], X[2])), maxx = VMAX(X[0], VMAX(X[1], X[2]));
    intv miny = VMIN(Y[0], VMIN(Y[1], Y[2])), maxy = VMAX(Y[0], VMAX(Y[1], Y[2]));
    /* the union of the samples' boxes */
    LANE_BOX(minx, maxx, miny, maxy, sm.dx_min, sm.dx_max, sm.dy_min, sm.dy_max, x0, x1, y0, y1);
    /* below 2^15 in extent, every product below is under 2^30: exact in 32 bits (a sample's
       offset, under half a pixel, takes from that room) */
    const int extent = (1 << 15) - (SAMPLES > 1 ? SUBPIXEL : 0);
    intv fits = maxx - minx < extent && maxy - miny < extent
                && (x1 - x0 + 1) * (y1 - y0 + 1) <= SMALL_AREA;
    intv scalar = fast & !fits;
    fast &= fits;
    fast &= x0 <= x1 && y0 <= y1;               /* some pixel centre inside the bounds */
    UNROLL for (int i = 0; i < 3; ++i) {               /* and no product below overflows in the others */
        X[i] = SELECT((intv)(0), X[i], fast);
        Y[i] = SELECT((intv)(0), Y[i], fast);
    }
    intv area2 = (X[1] - X[0]) * (Y[2] - Y[0]) - (Y[1] - Y[0]) * (X[2] - X[0]);
    fast &= area2 != 0 && (area2 < 0 || two_sided != 0);   /* degenerate, or a culled back face */
    *drawn = fast;
    if (!ANY(fast)) return scalar;

    intv flip = area2 < 0;                      /* make the interior positive: corners 1 and 2 swap */
    intv X1 = SELECT(X[1], X[2], flip), X2 = SELECT(X[2], X[1], flip);
    intv Y1 = SELECT(Y[1], Y[2], flip), Y2 = SELECT(Y[2], Y[1], flip);
    floatv k1 = SELECT(key[1], key[2], flip), k2 = SELECT(key[2], key[1], flip);
    X[1] = X1; X[2] = X2; Y[1] = Y1; Y[2] = Y2; key[1] = k1; key[2] = k2;
    area2 = SELECT(area2, -area2, flip);
    intv A[3], B[3], bias[3];
    UNROLL for (int e = 0; e < 3; ++e) {               /* edge e is opposite vertex e */
        int ia = (e + 1) % 3, ib = (e + 2) % 3;
        A[e] = Y[ia] - Y[ib];
        B[e] = X[ib] - X[ia];
        intv dy = -A[e], dx = B[e];
        bias[e] = SELECT((intv)(1), (intv)(0), dy < 0 || (dy == 0 && dx > 0));   /* top-left rule */
    }
    floatv inv_area = 1.0f / CONVERT(float, area2);

    for (int s = 0; s < SAMPLES; ++s) {
        /* sample s: the corners moved by minus its offset, and their box */
        int dx = SAMPLE_DX(sm, s), dy = SAMPLE_DY(sm, s);
        LANE_BOX(minx, maxx, miny, maxy, dx, dx, dy, dy, sx0, sx1, sy0, sy1);
        intv EX[3], EY[3];                      /* E_e(P) = A (Px - X[ia]) + B (Py - Y[ia]) - bias */
        UNROLL for (int e = 0; e < 3; ++e) {
            EX[e] = X[(e + 1) % 3] - dx;
            EY[e] = Y[(e + 1) % 3] - dy;
        }
        /* walk the boxes together, one pixel of each lane's box a step */
        intv n_box = SELECT((intv)(0), (sx1 - sx0 + 1) * (sy1 - sy0 + 1), fast && sx0 <= sx1 && sy0 <= sy1);
        intv_lanes nb = {n_box};
        int steps = 0;
        for (int k = 0; k < LANES; ++k) steps = MAX_(steps, nb.s[k]);
        volatile global ulong *plane_vis = vis + s * sm.plane;
        global const ulong *plane_floor = peel_floor + (PEEL ? s * sm.plane : 0);
        intv x = sx0, y = sy0;
        for (int j = 0; j < steps; ++j) {
            intv px = x * SUBPIXEL + SUBPIXEL / 2, py = y * SUBPIXEL + SUBPIXEL / 2;
            intv e0 = A[0] * (px - EX[0]) + B[0] * (py - EY[0]) - bias[0];
            intv e1 = A[1] * (px - EX[1]) + B[1] * (py - EY[1]) - bias[1];
            intv e2 = A[2] * (px - EX[2]) + B[2] * (py - EY[2]) - bias[2];
            floatv kv = (CONVERT(float, e0) * key[0] + CONVERT(float, e1) * key[1]
                         + CONVERT(float, e2) * key[2]) * inv_area;
            intv hit = j < n_box && (e0 | e1 | e2) >= 0 && kv >= key_min;   /* inside all three edges */
            uint lanes_hit = LANE_BITS(hit);
            if (lanes_hit) max_words(lanes_hit, y * width + x, kv, tri, plane_vis, plane_floor);
            intv wrap = x >= sx1, more = j + 1 < n_box;  /* next pixel of the box, row by row; none past it */
            x = SELECT(x, SELECT(x + 1, sx0, wrap), more);
            y = SELECT(y, SELECT(y, y + 1, wrap), more);
        }
    }
    return scalar;
}

#endif
