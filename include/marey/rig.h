/* marey/rig.h — skins a mesh to a skeleton with automatic weights: what `marey rig` does,
 * without the files.
 *
 *   marey_rig(mesh, skeleton, &options, &rigged, &report, &error)
 *
 * takes the TRIANGLES primitives of every mesh node of `mesh` (in world space: each
 * node's rest-pose model matrix applied, normals by its cofactor matrix), the joints of
 * `skeleton` (those of its first skin and their ancestors; with no skin, every node but
 * the mesh-only leaves), computes skinning weights for the skeleton's bones in its rest
 * pose (marey_weights_compute, with options.weights: the method, influences, threads and
 * the heat solver), and builds a new asset: the skeleton's kept joints as nodes (parents
 * first, as in the skeleton), one skinned mesh node "mesh" with one primitive per input
 * primitive, one skin "rig" whose inverse bind matrices are the inverted rest-pose model
 * matrices, and the skeleton's clips restricted to the kept joints (morph weight tracks
 * and tracks on other joints are left out, with a warning). The mesh and the skeleton
 * must be in the same space and units.
 *
 * What the mesh carries besides its shape is kept: materials, textures, images and
 * samplers; texture coordinates and colours; tangents (xyz by the node's linear part,
 * renormalised, w flipped by a mirroring one); morph targets, moved into world space with
 * their node (position deltas by the linear part; normal and tangent deltas as the
 * difference of the transformed, renormalised morphed and base directions). The output
 * mesh holds the targets of every rigged mesh node one after the other (a primitive has
 * zero deltas for the other nodes' targets, as glTF gives every primitive of a mesh the
 * same targets), with their default weights (node.weights, else mesh.weights). A node
 * whose world matrix is the identity keeps its arrays as they are.
 *
 * The result shares the inputs' read-only data (materials, textures, images, index and
 * texture coordinate arrays, clip keys, ...): free it before either input. Write it with marey_gltf_write_file
 * (marey/gltf.h) to get a file any glTF viewer plays.
 *
 * In marey-core: it needs no file format. Thread-safe for distinct outputs. */
#ifndef MAREY_RIG_H
#define MAREY_RIG_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/weights.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Zero-initialise: zero means the default. */
typedef struct marey_rig_options {
    MAREY_OPTIONS_BEGIN
    /* How the weights are computed (marey/weights.h): method (zero: Euclidean),
     * max_influences (0: 4), falloff, prune, thread_count, heat_solver, ... */
    marey_weights_options weights;
    marey_bone_options bones; /* leaf bones */
    /* The result's `format` (what a writer by format makes of it); 0 (MAREY_FORMAT_UNKNOWN)
     * is kept as it is. */
    marey_asset_format format;
    /* The result's arena and the scratch memory (NULL hooks: malloc). */
    marey_allocator allocator;
    /* Called once per warning (also kept in the result's `warnings`). */
    marey_warning_fn warning;
    void *warning_user;
    MAREY_OPTIONS_END
} marey_rig_options;

/* Which input a failure is about. */
typedef enum marey_rig_input {
    MAREY_RIG_INPUT_NONE = 0,
    MAREY_RIG_INPUT_MESH,
    MAREY_RIG_INPUT_SKELETON
} marey_rig_input;

/* What was done; zeroed by marey_rig before it fills it. */
typedef struct marey_rig_report {
    marey_weights_report weights; /* marey_weights_compute's report */
    uint32_t vertices, triangles;  /* of the primitives rigged */
    uint32_t bones, joints;        /* bones weighted, joints in the skin */
    uint32_t primitives_skipped;   /* not triangle lists (or without positions): left out */
    uint32_t tracks_dropped;       /* clip tracks on joints outside the rig, or morph weights */
    marey_rig_input failed_input;  /* on failure: the input at fault, when one is */
} marey_rig_report;

/* Rigs `mesh` to `skeleton` (see above) into *out_asset, released with marey_asset_free.
 * Fails with INVALID_ARGUMENT for NULL inputs, INVALID_DATA when the mesh has no
 * triangles, an index is out of range, the skeleton keeps no joint or has a singular
 * rest transform (failed_input says which), LIMIT for more than 65535 joints or 2^30
 * vertices or triangles, and the errors of marey_weights_compute. `options`, `report`
 * and `error` may be NULL. */
MAREY_API marey_result marey_rig(const marey_asset *mesh, const marey_asset *skeleton,
                                 const marey_rig_options *options, marey_asset **out_asset,
                                 marey_rig_report *report, marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_RIG_H */
