/* marey/player.h — the animated state of an asset: play a clip, get world matrices.
 *
 * A marey_player holds what playing an asset needs between frames: the local pose, the
 * model (world) matrices of every skeleton joint, the morph weights of every
 * mesh-carrying node and the clip cursors that make sequential sampling O(1). It
 * allocates once, in marey_player_init, and never while playing.
 *
 *     marey_player p;
 *     marey_player_init(&p, asset, NULL);
 *     for (frame ...) {
 *         marey_player_evaluate(&p, clip, t, MAREY_CLIP_CLAMP);  // clip NULL: rest pose
 *         ... p.model[asset->nodes[i].joint] is node i's world matrix ...
 *     }
 *     marey_player_reset(&p);
 */
#ifndef MAREY_PLAYER_H
#define MAREY_PLAYER_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct marey_player {
    const marey_asset *asset;
    marey_transform *pose;    /* skeleton.joint_count local transforms */
    marey_mat4 *model;        /* skeleton.joint_count world matrices */
    marey_morph_weights morph; /* weights of every mesh-carrying joint; offsets per joint */
    float *default_weights;   /* morph.count weights before any clip: node, else mesh weights */
    marey_curve_cursor *cursors;
    uint32_t cursor_count;    /* the most tracks of any clip of the asset */
    const marey_clip *last_clip; /* cursors belong to this clip */
    marey_allocator allocator;
} marey_player;

/* Allocates the state for `asset` (allocator NULL: malloc). */
MAREY_API marey_result marey_player_init(marey_player *player, const marey_asset *asset,
                                         const marey_allocator *allocator, marey_error *error);
MAREY_API void marey_player_reset(marey_player *player);
#define marey_player_free marey_player_reset /* the name before 0.2 */

/* Rest pose (and default morph weights), then `clip` (NULL: none) at time t, then the
 * world matrices. Morph weights: node weights override the mesh's (glTF 2.0), absent
 * both they are 0, and WEIGHTS tracks override those. */
MAREY_API marey_result marey_player_evaluate(marey_player *player, const marey_clip *clip, float t,
                                             marey_clip_wrap wrap);
/* Recomputes the world matrices from player->pose as it is now (after IK or blending
 * edited the pose). */
MAREY_API void marey_player_update_model(marey_player *player);
/* The morph weights of node `node` (its mesh's target count of them), or NULL. */
MAREY_API const float *marey_player_node_weights(const marey_player *player, uint32_t node);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_PLAYER_H */
