/* marey/pose.h — the world-space vertices of an asset's primitive in a pose (marey-core).
 *
 * The asset-level step after FK: morph targets, then linear-blend or dual-quaternion
 * skinning with the skin's joints and inverse bind matrices, or the node transform for an
 * unskinned node. The kernels it runs are in marey/skin.h. */
#ifndef MAREY_POSE_H
#define MAREY_POSE_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/math.h"
#include "marey/morph.h"
#include "marey/skin.h"

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- posing an asset's primitive ---------------------------------------------------------
 * World-space vertices of one primitive of one node, as glTF specifies and three.js
 * computes them:
 *   1. morph: p = p₀ + Σ_k w_k d_k (and normals, renormalised), the weights being the
 *      node's entry in `morph` (a marey_morph_weights filled by marey_morph_weights_init
 *      and by clip sampling: node weights override mesh weights);
 *   2. skinned node (node.skin >= 0): p_world = Σ_k w_k jointModel_{j_k} · IBM_{j_k} · p
 *      with the skin's joints and inverse bind matrices; the skinned node's own transform
 *      is ignored (glTF 2.0 §3.7.3.3). Weights are renormalised to sum to one the way
 *      three.js does at load (w / Σ|w|, an all-zero vertex gets (1, 0, 0, ...)). Only the
 *      first `max_influences` influences are used (0: all the file has; 4: JOINTS_0 /
 *      WEIGHTS_0 only, like three.js);
 *   3. unskinned node: p_world = nodeModel · p (normals by its cofactor matrix).
 * `model` holds the model (= world) matrices of every skeleton joint (FK of the pose).
 * Scratch memory comes from the caller (marey_pose_primitive_scratch_size bytes). */
typedef struct marey_pose_options {
    MAREY_OPTIONS_BEGIN
    marey_skinning_method method;
    uint32_t max_influences; /* 0: all */
    MAREY_OPTIONS_END
} marey_pose_options;

MAREY_API size_t marey_pose_primitive_scratch_size(const marey_asset *asset, uint32_t node,
                                                   uint32_t primitive,
                                                   const marey_pose_options *options);
/* out_positions: vertex_count × 3 floats; out_normals: vertex_count × 3 or NULL (ignored
 * for primitives without normals). Fails with INVALID_ARGUMENT for a node without a mesh,
 * a primitive out of range or a scratch buffer that is too small (BUFFER_TOO_SMALL), and
 * INVALID_DATA for a joint index outside the skin. */
MAREY_API marey_result marey_pose_primitive(const marey_asset *asset, const marey_mat4 *model,
                                            const marey_morph_weights *morph, uint32_t node,
                                            uint32_t primitive, const marey_pose_options *options,
                                            float *out_positions, float *out_normals,
                                            void *scratch, size_t scratch_size,
                                            marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_POSE_H */
