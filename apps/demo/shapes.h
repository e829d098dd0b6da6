/* shapes.h — meshes built in code for `marey mesh`: the bar, the cylinder and the body
 * that the examples of README.md and docs/ deform, rig and draw, so that every example
 * runs with no file of its own. Part of apps/demo (the built-in scene's builders), not of
 * any installed library.
 *
 *   bar        a box along +y from y = 0 to `length` (default 2), a square section of side
 *              `width` (default 0.4), each face divided into quads (divisions x, y, z:
 *              default 2, 16, 2), each quad with its own four vertices and one of two
 *              colours in a checkerboard, so that a twist or a bend reads at a glance.
 *   cylinder   a closed cylinder along +y from y = 0 to `length` (default 2), of radius
 *              `radius` (default 0.25): `rings` rings (default 21) of `segments` vertices
 *              (default 12) shared by the side and the flat caps, plus one centre vertex
 *              per cap. Every edge has two triangles: the surface is closed and manifold.
 *   body       a figure of capsules fitted to a skeleton in its rest pose, one closed
 *              capsule per bone (a bone: a joint to one of its children), so that it can
 *              be rigged to that skeleton as it is (`marey rig`). With H the largest side
 *              of the box of the joints: a bone whose child has three or more leaves
 *              below it (the spine) gets radius 0.09 H, a bone ending at a leaf (a head,
 *              a finger tip, a BVH End Site) a sphere of radius min(0.55 L, 0.065 H) round
 *              its middle, and every other bone radius min(0.28 L, 0.045 H), L its length;
 *              bones shorter than H / 10000 are left out. No two vertices share a
 *              position (a bone's rings turn half a segment from its parent bone's), so
 *              that welding coincident vertices (marey rig) never sews two capsules. Without a skeleton: a figure of
 *              22 joints in a T-pose, `height` tall (default 1.8), its feet at y ≈ 0,
 *              facing +z (marey_shape_humanoid gives that skeleton).
 *
 * Every shape is Y-up, counter-clockwise seen from outside, with unit normals. The asset
 * has one node (named after the shape) holding one mesh of one triangle primitive;
 * marey_asset_write_file writes it as OBJ or glTF. Release it with marey_asset_free. */
#ifndef MAREY_SHAPES_H
#define MAREY_SHAPES_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum marey_shape_kind {
    MAREY_SHAPE_BAR = 0,
    MAREY_SHAPE_CYLINDER,
    MAREY_SHAPE_BODY
} marey_shape_kind;

/* Zero-initialise: zero means the default (above). */
typedef struct marey_shape_options {
    marey_shape_kind kind;
    float length;           /* bar, cylinder */
    float width;            /* bar */
    float radius;           /* cylinder */
    uint32_t divisions[3];  /* bar: quads per face along x, y, z (each 0: the default) */
    uint32_t rings;         /* cylinder: >= 2 */
    uint32_t segments;      /* cylinder, body: vertices round (>= 3; body default 12) */
    float height;           /* body without a skeleton */
    const marey_skeleton *skeleton; /* body: NULL for the built-in figure */
} marey_shape_options;

/* The largest divisions, rings and segments accepted (a mesh of a few million vertices
 * at most). */
#define MAREY_SHAPE_MAX_DIVISIONS 1024u
#define MAREY_SHAPE_MAX_RINGS 4096u
#define MAREY_SHAPE_MAX_SEGMENTS 1024u

/* The shape as a new asset. Fails with MAREY_ERROR_INVALID_ARGUMENT (the message says
 * which value) for a length, width, radius or height that is not finite and > 0, or
 * divisions, rings or segments out of range; with MAREY_ERROR_INVALID_DATA for a skeleton
 * that fails marey_skeleton_validate, whose joints all coincide or that has no bone left;
 * MAREY_ERROR_OUT_OF_MEMORY. */
MAREY_API marey_result marey_shape_create(const marey_shape_options *options, marey_asset **out,
                                          marey_error *error);

/* The number of joints of the built-in figure. */
#define MAREY_SHAPE_HUMANOID_JOINTS 22u

/* The built-in figure's skeleton, `height` tall (<= 0: 1.8): names (static strings),
 * parents and rest transforms (translations only) into the caller's arrays of
 * MAREY_SHAPE_HUMANOID_JOINTS entries. The body made without a skeleton is made from
 * this one. */
MAREY_API void marey_shape_humanoid(float height, const char **names, int32_t *parents,
                                    marey_transform *rest);

#ifdef __cplusplus
}
#endif

#endif
