/* clusters.cl: the records of back-face culling by cluster, once per upload (the test and its
 * derivation: clshade/opencl/clusters.py), and each one's verdict (cluster_faces_away below), which
 * setup.cl reads per frame (raster.h lanes_face_away).
 *
 * kernel cluster_bounds (one work-item per cluster of CLUSTER consecutive triangles; the last
 *                        cluster repeats its last triangle)
 *   tris          (T*4)                int    in   vertex indices, counter-clockwise = front (rows of 4)
 *   pos           (V*4)                real   in   eye-relative positions (rows of 4)
 *   tri_double_sided  (T)                  uchar  in   1 = never culled (read with TWO_SIDED)
 *   clusters      (C*CLUSTER_STRIDE)   float  out  the corners' bounding sphere and the cone of
 *                                                  the normals, its half-angle widened by the
 *                                                  margin (sin MARGIN); CLUSTER_SIN = 2: never
 *   cluster_away  (C)                  uchar  out  1 where the eye (the origin) sees the whole
 *                                                  cluster from behind (cluster_faces_away of the
 *                                                  record, in float32)
 *   nt, n_clusters                     int    in
 *
 * A cluster is never culled where a triangle is double-sided, degenerate or so thin that the
 * rounding of its normal could pass the margin (the sine of its corner angle below 1e-3), or
 * where the cone's half-angle and the margin reach 90 degrees.
 */
#include "common.h"

#ifndef TWO_SIDED
#define TWO_SIDED 0
#endif
#define MARGIN 0.05f          /* sin of the angle past edge-on (opencl/clusters.py MARGIN) */

/* Whether the eye (the origin) sees every triangle of a cluster record from behind, by the
 * margin: the corners' sphere (m, R) seen under alpha, the normals' cone (axis a, sin s and
 * cos c of its half-angle plus the margin), cos(m, a) >= sin(half-angle + margin + alpha). */
INLINE bool cluster_faces_away(global const float *r)
{
#pragma OPENCL FP_CONTRACT OFF   /* no a * b + c in one rounding: the same verdict on every device */
    float s = r[CLUSTER_SIN], radius = r[CLUSTER_RADIUS];
    float mx = r[CLUSTER_CENTER], my = r[CLUSTER_CENTER + 1], mz = r[CLUSTER_CENTER + 2];
    float d2 = mx * mx + my * my + mz * mz;
    if (!(s < 1.0f) || !(d2 > radius * radius)) return false;     /* never, or the eye inside */
    float c = f_sqrt(1.0f - s * s), q = f_sqrt(d2 - radius * radius);
    float along = mx * r[CLUSTER_AXIS] + my * r[CLUSTER_AXIS + 1] + mz * r[CLUSTER_AXIS + 2];
    return along >= s * q + c * radius && c * q > s * radius;
}

kernel void cluster_bounds(global const int *tris, global const real *pos, global const uchar *tri_double_sided,
                           global float *clusters, global uchar *cluster_away, const int nt, const int n_clusters,
                           const int grid_stride)
{
    if (GRID_SKIPPED) return;              /* filling between a widened grid's groups (common.h) */
    int c = GLOBAL_ID;
    if (c >= n_clusters) return;
    real3 normal[CLUSTER], corner[3 * CLUSTER], lo = (real3)(INFINITY), hi = (real3)(-INFINITY), axis = (real3)(0);
    bool good = true;
    for (int k = 0; k < CLUSTER; ++k) {
        int t = MIN_(c * CLUSTER + k, nt - 1);
        for (int i = 0; i < 3; ++i) corner[3 * k + i] = READ3(pos, 4 * tris[4 * t + i]);
        real3 a = corner[3 * k], b = corner[3 * k + 1], d = corner[3 * k + 2];
        real3 u = b - a, v = d - a;
        real3 n = (real3)(u.y * v.z - u.z * v.y, u.z * v.x - u.x * v.z, u.x * v.y - u.y * v.x);
        real n2 = n.x * n.x + n.y * n.y + n.z * n.z;
        real uv2 = (u.x * u.x + u.y * u.y + u.z * u.z) * (v.x * v.x + v.y * v.y + v.z * v.z);
        good = good && n2 > (real)1e-6 * uv2 && n2 <= REAL_MAX && uv2 <= REAL_MAX;   /* not thin */
#if TWO_SIDED
        good = good && tri_double_sided[t] == 0;
#endif
        normal[k] = n * ((real)1 / r_sqrt(n2));
        axis += normal[k];
        lo = (real3)(MIN_(lo.x, MIN_(a.x, MIN_(b.x, d.x))), MIN_(lo.y, MIN_(a.y, MIN_(b.y, d.y))),
                     MIN_(lo.z, MIN_(a.z, MIN_(b.z, d.z))));
        hi = (real3)(MAX_(hi.x, MAX_(a.x, MAX_(b.x, d.x))), MAX_(hi.y, MAX_(a.y, MAX_(b.y, d.y))),
                     MAX_(hi.z, MAX_(a.z, MAX_(b.z, d.z))));
    }
    real axis_len = r_sqrt(axis.x * axis.x + axis.y * axis.y + axis.z * axis.z);
    good = good && axis_len > (real)1e-6;
    axis = axis * ((real)1 / axis_len);
    real3 centre = (real)0.5 * (lo + hi);
    real cos_t = 1, radius2 = 0;
    for (int k = 0; k < CLUSTER; ++k)
        cos_t = MIN_(cos_t, normal[k].x * axis.x + normal[k].y * axis.y + normal[k].z * axis.z);
    for (int i = 0; i < 3 * CLUSTER; ++i) {
        real3 e = corner[i] - centre;
        radius2 = MAX_(radius2, e.x * e.x + e.y * e.y + e.z * e.z);
    }
    /* the half-angle widened by the margin: sin and cos of theta + delta */
    real sin_t = r_sqrt(MAX_((real)1 - cos_t * cos_t, (real)0)), cos_d = r_sqrt((real)1 - MARGIN * MARGIN);
    real s = sin_t * cos_d + cos_t * MARGIN, co = cos_t * cos_d - sin_t * MARGIN;
    good = good && co > (real)1e-6 && cos_t == cos_t;
    /* outwards by float32's rounding of the radius and of the centre */
    real far = r_fabs(centre.x) + r_fabs(centre.y) + r_fabs(centre.z);
    real radius = r_sqrt(radius2) * (real)1.00001 + far * (real)2.4e-7 + (real)1e-30;
    good = good && radius <= (real)1e30 && far <= (real)1e30;
    global float *r = clusters + c * CLUSTER_STRIDE;
    r[CLUSTER_CENTER] = good ? (float)centre.x : 0.0f;
    r[CLUSTER_CENTER + 1] = good ? (float)centre.y : 0.0f;
    r[CLUSTER_CENTER + 2] = good ? (float)centre.z : 0.0f;
    r[CLUSTER_RADIUS] = good ? (float)radius : 0.0f;
    r[CLUSTER_AXIS] = good ? (float)axis.x : 0.0f;
    r[CLUSTER_AXIS + 1] = good ? (float)axis.y : 0.0f;
    r[CLUSTER_AXIS + 2] = good ? (float)axis.z : 0.0f;
    r[CLUSTER_SIN] = good ? (float)s : 2.0f;
    /* the positions are eye-relative for the upload's camera, so the verdict holds as long as
       the records do: setup reads one byte a cluster instead of testing the record per frame */
    cluster_away[c] = cluster_faces_away(r);
}
