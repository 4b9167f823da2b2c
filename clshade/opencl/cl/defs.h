/* defs.h: what Python mirrors: the enums, the layouts of the records the host packs, and the
 * runtime fields of the generic build. clshade/scene/enums.py (enums), clshade/opencl/layout.py (records)
 * and clshade/opencl/features.py (RT_FIELDS) hold the same numbers; tests/opencl/test_defs_mirror.py checks them.
 */
#ifndef CLSHADE_DEFS_H
#define CLSHADE_DEFS_H

/* ---- enums ------------------------------------------------------------------------------ */
#define LIGHT_DIRECTIONAL 0
#define LIGHT_POINT 1
#define LIGHT_SPOT 2
/* Every light type, in the order the lights are stored (an X-macro: X(type) for each). The
 * build gives each type's count and first index (NUM_LIGHTS_<type>, FIRST_LIGHT_<type>:
 * clshade/opencl/features.py light_defines), read through LIGHT_COUNT and LIGHT_FIRST. */
#define POSITIONAL_LIGHT_TYPES(X) X(LIGHT_POINT) X(LIGHT_SPOT)
#define LIGHT_TYPES(X) X(LIGHT_DIRECTIONAL) POSITIONAL_LIGHT_TYPES(X)
#define CLS_CAT_(a, b) a##b
#define CLS_CAT(a, b) CLS_CAT_(a, b)
#define LIGHT_COUNT(type) CLS_CAT(NUM_LIGHTS_, type)
#define LIGHT_FIRST(type) CLS_CAT(FIRST_LIGHT_, type)

#define SHADING_FLAT 0
#define SHADING_GOURAUD 1
#define SHADING_PHONG 2

#define LIGHT_MODEL_LECTURE 0
#define LIGHT_MODEL_OPENGL 1

#define FOG_NONE 0
#define FOG_LINEAR 1
#define FOG_EXP 2
#define FOG_EXP2 3

#define FOG_DEPTH 0
#define FOG_RADIAL 1

#define FOG_PIXEL 0
#define FOG_VERTEX 1

#define PROJECTION_PERSPECTIVE 0
#define PROJECTION_ORTHOGRAPHIC 1
#ifndef PROJECTION                  /* a build's projection (features.py); perspective if none */
#define PROJECTION PROJECTION_PERSPECTIVE
#endif

#define DISPLAY_NONE 0
#define DISPLAY_SRGB 1

/* textures (clshade/scene/textures.py) */
#define FILTER_NEAREST 1
#define FILTER_BILINEAR 2
#define FILTER_TRILINEAR 3
#define WRAP_REPEAT 0
#define WRAP_MIRROR 1
#define WRAP_CLAMP 2
#define WRAP_BLACK 3
#define CHANNEL_R 0
#define CHANNEL_G 1
#define CHANNEL_B 2
#define CHANNEL_A 3
#define CHANNEL_RGB 4
#define SLOT_DIFFUSE 0            /* m_diff and m_amb */
#define SLOT_EMISSIVE 1
#define SLOT_SPECULAR 2
#define SLOT_SHININESS 3
#define SLOT_OPACITY 4            /* below BIND_THRESHOLD: cut out */
#define NUM_SLOTS 5

/* ---- record layouts: offsets in reals (of type `real`) --------------------------------- */
/* light k, at lights + k * LIGHT_STRIDE; lights are stored directional, then point, then spot */
#define LIGHT_POSITION 0          /* 3: relative to the eye */
#define LIGHT_DIRECTION 3         /* 3: unit, where the light shines */
#define LIGHT_AMBIENT 6           /* 3 */
#define LIGHT_DIFFUSE 9           /* 3 */
#define LIGHT_SPECULAR 12         /* 3 */
#define LIGHT_ATTENUATION 15      /* 3: constant, linear, quadratic */
#define LIGHT_SPOT_TMAX 18        /* 1 - cos(cutoff) = 2 sin^2(cutoff / 2), without cancellation */
#define LIGHT_SPOT_EXPONENT 19
#define LIGHT_RANGE2 20           /* r^2 beyond which the light adds under half a step (HAS_LIGHT_RANGE) */
#define LIGHT_STRIDE 21
/* material m, at materials + m * MAT_STRIDE */
#define MAT_AMBIENT 0             /* 3 */
#define MAT_DIFFUSE 3             /* 3 */
#define MAT_SPECULAR 6            /* 3 */
#define MAT_EMISSIVE 9            /* 3 */
#define MAT_SHININESS 12
#define MAT_VERTEX_COLOR 13       /* 1: ambient and diffuse come from the vertex colours */
#define MAT_OPACITY 14            /* alpha of a blended surface (1: opaque) */
#define MAT_STRIDE 16             /* one real of padding */
/* fog parameters. FOG_LINEAR_SCALE = 1 / (end - start) from float64 on the host, clamped to
 * +-REAL_MAX, and 0 for the step start = end (so start and end that differ only below
 * float32's range still give the right side of the ramp) */
#define FOG_COLOR 0               /* 3 */
#define FOG_START 3
#define FOG_END 4
#define FOG_DENSITY 5
#define FOG_TABLE_Z0 6            /* the table's samples span [z0, z1] */
#define FOG_TABLE_Z1 7
#define FOG_LINEAR_SCALE 8
#define FOG_STRIDE 9
/* texture binding b, at bindings + b * BIND_STRIDE: value = SCALE * texel + BIAS */
#define BIND_LEVEL0 0             /* index of the image's level 0 in the levels table */
#define BIND_LEVELS 1             /* its number of levels */
#define BIND_CHANNEL 2
#define BIND_WRAP_S 3
#define BIND_WRAP_T 4
#define BIND_DECODE 5             /* 1: RGB is sRGB-encoded */
#define BIND_XFORM 6              /* 6: s' = x0 s + x1 t + x2, t' = x3 s + x4 t + x5 */
#define BIND_SCALE 12             /* 3 */
#define BIND_BIAS 15              /* 3 */
#define BIND_THRESHOLD 18         /* opacityThreshold (the opacity slot) */
#define BIND_STRIDE 20
/* the lights' culling bounds (light_tiles.cl): field BOUND_f of light k at bounds[BOUND_f * n + k],
 * n the lights padded to a multiple of LANES */
#define BOUND_X 0                 /* 3 rows: the position, eye-relative */
#define BOUND_Y 1
#define BOUND_Z 2
#define BOUND_RANGE2 3            /* LIGHT_RANGE2; -1: never kept (directional lights, padding) */
#define BOUND_SPOT_TMAX 4         /* LIGHT_SPOT_TMAX; 1: no cone (point lights) */
#define BOUND_DIR_X 5             /* 3 rows: the spot light's direction */
#define BOUND_DIR_Y 6
#define BOUND_DIR_Z 7
#define BOUND_ROWS 8

/* cluster c of CLUSTER consecutive triangles, at clusters + c * CLUSTER_STRIDE (floats, eye-
 * relative; clshade/opencl/clusters.py): back-face culling before setup (clusters.cl cluster_faces_away) */
#define CLUSTER 8
#define CLUSTER_CENTER 0          /* 3: the corners' bounding sphere */
#define CLUSTER_RADIUS 3
#define CLUSTER_AXIS 4            /* 3: unit, the axis of the normals' cone */
#define CLUSTER_SIN 7             /* sin(half-angle + margin); >= 1: never culled */
#define CLUSTER_STRIDE 8
/* frame parameters */
#define PARAM_GLOBAL_AMBIENT 0    /* 3 */
#define PARAM_FORWARD 3           /* 3: the camera's viewing direction, world axes */
#define PARAM_BACKGROUND 6        /* 3 */
#define PARAM_EXPOSURE 9          /* 2^EV: i_tot is scaled by it before the clamp */
/* the ray through the centre of the pixel at offset (u, v) = (x - (W - 1) / 2, y - (H - 1) / 2)
   from the image centre, eye-relative: origin O + u O_DU + v O_DV, direction D + u D_DU + v D_DV
   (any length); 3 each; perspective: origin 0 */
#define PARAM_RAY_ORIGIN 10
#define PARAM_RAY_ORIGIN_DU 13
#define PARAM_RAY_ORIGIN_DV 16
#define PARAM_RAY_DIRECTION 19
#define PARAM_RAY_DIRECTION_DU 22
#define PARAM_RAY_DIRECTION_DV 25
#define PARAM_DOME 28             /* 27: the textured domes' polynomial, coefficient k channel c at 3 k + c (HAS_DOME) */
#define PARAM_STRIDE 55

/* Runtime parameters of the generic build: the defines NUM_LIGHTS_*, FIRST_LIGHT_*,
 * LIGHT_MODEL, FOG_* may name these fields; a specialised build ignores the argument. The
 * light counts by type are rt.s0 .. rt.s7 (room for 8 types), the modes follow. */
#define RT_LIGHT_MODEL s8
#define RT_FOG_MODE s9
#define RT_FOG_DISTANCE sa
#define RT_FOG_EVALUATION sb
#define RT_FOG_TABLE sc
#define RT_PROJECTION sd
#define RT_DISPLAY se
#define RT_TEXTURE_FILTER sf


#endif
