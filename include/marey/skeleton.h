/* marey/skeleton.h — skeletons, poses, clips, sampling and blending.
 *
 * A skeleton is a parent-index array in which every parent comes before its children
 * (parents[i] < i, -1 for a root), with a name and a rest transform (local TRS) per
 * joint and optional per-joint degree-of-freedom limits: the lecture's 6-DOF joint
 * (3 translations, 3 rotations), each free, locked or bounded.
 *
 * A pose is an array of local transforms, one per joint (marey_transform, M = T R S).
 * A clip is a list of tracks; each track drives one joint's translation, rotation or
 * scale, or the morph weights of the mesh on that joint, with a marey_curve.
 *
 * Sampling and blending write into caller-owned arrays and allocate nothing. Playback
 * speed comes from a caller-owned cursor array (one marey_curve_cursor per track).
 */
#ifndef MAREY_SKELETON_H
#define MAREY_SKELETON_H

#include "marey/core.h"
#include "marey/curve.h"
#include "marey/math.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum marey_dof {
    MAREY_DOF_TX = 0, MAREY_DOF_TY, MAREY_DOF_TZ, /* translations along the parent axes */
    MAREY_DOF_RX, MAREY_DOF_RY, MAREY_DOF_RZ,     /* rotations (Euler angles in `order`) */
    MAREY_DOF_COUNT
} marey_dof;

/* Per-joint limits. Zero-initialised: every DOF free. Translations are offsets from the
 * rest translation, in the asset's units; rotations are the Euler angles (radians, in
 * `order`) of the joint's rotation relative to its rest rotation: R = R_rest · E(angles). */
typedef struct marey_joint_limits {
    uint8_t locked;  /* bit (1 << dof): the DOF stays at its rest value */
    uint8_t bounded; /* bit (1 << dof): the DOF stays within [min[dof], max[dof]] */
    float min[MAREY_DOF_COUNT];
    float max[MAREY_DOF_COUNT];
    marey_euler_order order;
} marey_joint_limits;

typedef struct marey_skeleton {
    uint32_t joint_count;
    int32_t *parents;           /* joint_count; -1 for a root; parents[i] < i */
    char **names;               /* joint_count, or NULL; entries may be NULL */
    marey_transform *rest;      /* joint_count local rest transforms */
    marey_joint_limits *limits; /* joint_count, or NULL when every joint is free */
} marey_skeleton;

/* Checks parent order, counts, finite rest transforms and limit ranges. Fails with
 * MAREY_ERROR_INVALID_ARGUMENT for a NULL skeleton, a joint_count of 0 with non-NULL
 * arrays or a positive joint_count with NULL parents/rest, and MAREY_ERROR_INVALID_DATA
 * (naming the joint) for a parent that is not before its child (parents[i] >= i,
 * including a joint that is its own parent, or below -1), a non-finite rest transform,
 * a rest rotation far from unit length (| |q| - 1 | > 1e-3), a limit order out of range,
 * a bounded DOF with min > max or non-finite bounds. An empty skeleton (0 joints, NULL
 * arrays) is valid. */
MAREY_API marey_result marey_skeleton_validate(const marey_skeleton *skeleton, marey_error *error);
/* Index of the first joint with that name, or -1 (also for a NULL name or names array). */
MAREY_API int32_t marey_skeleton_find(const marey_skeleton *skeleton, const char *name);

/* Copies the rest transforms into pose (joint_count entries): the usual starting point
 * of marey_clip_sample, and the reference of blending. */
MAREY_API void marey_skeleton_rest_pose(const marey_skeleton *skeleton, marey_transform *pose);

/* ---- hierarchy queries (masks) ------------------------------------------------------------
 * "The subtree of j" is j and every joint below it. Because parents come first, a joint
 * i is in it exactly when walking up from i reaches j before an index smaller than j, so
 * these need no scratch memory. */

/* True when `joint` is `ancestor` or lies below it; false for out-of-range indices. */
MAREY_API bool marey_skeleton_is_descendant(const marey_skeleton *skeleton, uint32_t joint,
                                            uint32_t ancestor);
/* in_subtree[i] = 1 for the joints of the subtree of `root`, 0 for the others
 * (joint_count entries; all 0 when root is out of range). One pass in index order.
 * Returns the number of joints in the subtree. */
MAREY_API uint32_t marey_skeleton_subtree(const marey_skeleton *skeleton, uint32_t root,
                                          uint8_t *in_subtree);
/* mask[i] = weight for the joints of the subtree of `root`; other entries are left as
 * they are, so a mask is built by filling it (e.g. with 0) and then setting subtrees:
 * "upper body from the spine down" = fill 0, set_subtree(spine, 1). Returns the count. */
MAREY_API uint32_t marey_skeleton_mask_subtree(const marey_skeleton *skeleton, uint32_t root,
                                               float weight, float *mask);

/* ---- joint limits -------------------------------------------------------------------------
 * Translations: the offset d = t - t_rest, per axis: locked -> 0, bounded -> clamped to
 * [min, max]. Rotations: the rotation relative to rest, q_rel = q_rest⁻¹ q (so that
 * q = q_rest ⊗ q_rel, R = R_rest · E(angles)), is turned into Euler angles in
 * `limits.order` (marey_euler_from_quat: the middle angle in [-π/2, π/2] for Tait-Bryan
 * orders, [0, π] for proper ones, the others in (-π, π]); locked angles become 0, bounded
 * ones are clamped, and q = q_rest ⊗ E(angles), put in the hemisphere of the input q so
 * that blending downstream does not see a sign flip. Bounds outside those angle ranges
 * never bind. The Euler round trip is only made when some rotation DOF is locked or
 * bounded and some angle moves by more than 1e-6 rad (the float noise of the
 * decomposition), so a rotation within its limits keeps its exact quaternion. For proper
 * orders (XYX ...) the first and third angles are about the same axis and share its DOF.
 * Scale is not limited. */

/* The transform `local` of a joint with rest transform `rest`, limited. limits NULL:
 * `local` unchanged. */
MAREY_API marey_transform marey_joint_limits_apply(const marey_joint_limits *limits,
                                                   marey_transform rest, marey_transform local);
/* True when `local` already satisfies the limits within `tolerance` (asset units for
 * translations, radians for angles). */
MAREY_API bool marey_joint_limits_check(const marey_joint_limits *limits, marey_transform rest,
                                        marey_transform local, float tolerance);
/* Applies every joint's limits to pose[begin, end) in place (nothing when limits is NULL). */
MAREY_API void marey_skeleton_apply_limits(const marey_skeleton *skeleton, marey_transform *pose,
                                           uint32_t begin, uint32_t end);

/* ---- clips ----------------------------------------------------------------------------- */
typedef enum marey_track_path {
    MAREY_TRACK_TRANSLATION = 0, /* curve dim 3 */
    MAREY_TRACK_ROTATION,        /* curve type MAREY_CURVE_QUAT, dim 4 */
    MAREY_TRACK_SCALE,           /* curve dim 3 */
    MAREY_TRACK_WEIGHTS,         /* curve dim = morph target count of the joint's mesh */
    MAREY_TRACK_PATH_COUNT
} marey_track_path;

/* "translation", "rotation", "scale", "weights" (glTF's channel target paths); NULL when
 * out of range. */
MAREY_API const char *marey_track_path_name(marey_track_path path);

typedef struct marey_track {
    uint32_t joint; /* the joint it drives (for WEIGHTS: the joint carrying the mesh) */
    marey_track_path path;
    marey_curve curve;
} marey_track;

typedef struct marey_clip {
    char *name;
    float duration; /* seconds: the largest last key time over all tracks */
    uint32_t track_count;
    marey_track *tracks;
} marey_clip;

/* The largest last key time over all tracks (what `duration` should hold); 0 for a clip
 * without tracks. */
MAREY_API float marey_clip_compute_duration(const marey_clip *clip);

/* How clip time is mapped before sampling. */
typedef enum marey_clip_wrap {
    MAREY_CLIP_CLAMP = 0, /* t < 0 acts as 0, t > duration as duration */
    MAREY_CLIP_LOOP       /* t wrapped modulo duration into [0, duration) */
} marey_clip_wrap;

/* The time at which the tracks are read for clip time t: clamped to [0, duration] or
 * wrapped into [0, duration) (in double, so long playback does not drift). A duration of
 * 0 (or below) gives 0; NaN gives 0. */
MAREY_API float marey_clip_local_time(const marey_clip *clip, float t, marey_clip_wrap wrap);

/* Where WEIGHTS tracks write. The morph weights of every mesh-carrying joint live in one
 * caller-owned float buffer; offsets[j] is the index in `weights` of joint j's first
 * weight (MAREY_NO_MORPH when joint j carries none). A WEIGHTS track on joint j with a
 * curve of dim N writes weights[offsets[j] .. offsets[j] + N). A zeroed struct: no
 * morph weights (WEIGHTS tracks are then reported as skipped). */
#define MAREY_NO_MORPH UINT32_MAX
typedef struct marey_morph_weights {
    float *weights;          /* `count` floats */
    uint32_t count;
    const uint32_t *offsets; /* one per joint, or NULL */
} marey_morph_weights;

/* Checks every track: the joint is below joint_count, the curve is valid (see
 * marey_curve_validate) and has the path's shape (dim 3 for translation and scale, a
 * quaternion curve of dim 4 for rotation, a WEIGHTS track fits `morph`, which may be NULL
 * when the clip has none), and `duration` is finite and not negative. The error names
 * the track: "tracks[3] (joint 5 rotation): ...". */
MAREY_API marey_result marey_clip_validate(const marey_clip *clip, uint32_t joint_count,
                                           const marey_morph_weights *morph, marey_error *error);

/* Samples the clip at clip time t into `pose` (joint_count transforms, which the caller
 * fills first, usually with the rest pose: a track overwrites only its own channel, so
 * untracked channels keep what is there).
 *
 * Time: t is mapped by marey_clip_local_time, then each track is read at that time held
 * inside its own key range, whatever the curve's pre/post extrapolation: before its first
 * key a track gives its first key, after its last key its last key (glTF: a track may
 * start after 0 and end before the clip does).
 *
 * `cursors`: track_count caller-owned cursors (zero them when the clip starts), or NULL.
 * They only make the key search O(1) for sequential times; the result is the same
 * without them. STEP and LINEAR tracks without per-key modes take an inlined path (LINEAR
 * rotations: slerp on the shorter arc by Eberly's polynomial, within 1e-6 of
 * marey_quat_slerp for unit keys); every other track goes through marey_curve_eval.
 *
 * Rotations are written as the curve gives them (unit for unit keys; not renormalised).
 * A track whose joint is >= joint_count, or a WEIGHTS track that does not fit `morph`
 * (NULL allowed), is skipped and the call returns MAREY_ERROR_INVALID_DATA after sampling
 * every other track; marey_clip_validate says why. Allocates nothing. */
MAREY_API marey_result marey_clip_sample(const marey_clip *clip, float t, marey_clip_wrap wrap,
                                         marey_curve_cursor *cursors, marey_transform *pose,
                                         uint32_t joint_count, const marey_morph_weights *morph);

/* ---- blending -----------------------------------------------------------------------------
 * marey_pose_blend mixes N poses. For each joint j, layer i contributes with
 * w_ij = max(weight_i, 0) · (joint_weights_i ? max(joint_weights_i[j], 0) : 1) and
 * W_j = Σ_i w_ij. Translations and scales are the weighted means Σ w t / W (weights that
 * do not sum to one are thus normalised per joint). Rotations are the normalised weighted
 * sum of quaternions (nlerp-accumulate, as ozz-animation does): each q_i is first negated
 * if its dot product with the running sum is negative (q and -q are the same rotation:
 * this keeps every term on the running sum's hemisphere, so the sum never cancels), then
 * the sum is normalised. For two poses this is nlerp, whose angle differs from slerp's by
 * at most 0.11° for rotations 45° apart and 0.92° for 90° (8° at 180°); it is
 * order-independent up to the hemisphere choice and costs no trigonometry.
 *
 * Where W_j < threshold, the reference pose (usually the rest pose) is added with weight
 * threshold − W_j, so a joint fades continuously into the reference as its layers fade
 * out. threshold 0 is the hard rule: only a joint with W_j = 0 exactly (no layer, every
 * weight 0 or negative) takes the reference. reference NULL means the identity
 * transform.
 *
 * out may be one of the layers' poses (each joint reads its inputs before writing).
 * Fails (INVALID_ARGUMENT) on NULL out, or layers NULL with layer_count > 0, or a NULL
 * layer pose. */
typedef struct marey_blend_layer {
    const marey_transform *pose; /* joint_count transforms */
    float weight;                /* layer weight (negative acts as 0) */
    const float *joint_weights;  /* per-joint mask (joint_count), or NULL for all 1 */
} marey_blend_layer;

MAREY_API marey_result marey_pose_blend(const marey_blend_layer *layers, uint32_t layer_count,
                                        const marey_transform *reference, float threshold,
                                        uint32_t joint_count, marey_transform *out);

/* Additive animation. The delta of a pose against a reference, per joint (delta =
 * ref⁻¹ · pose channel by channel): translation t − t_ref, rotation q_ref⁻¹ ⊗ q (put on
 * the w >= 0 hemisphere), scale s / s_ref per axis (1 where s_ref is 0). The delta of the
 * reference itself is the identity (0, identity, 1). delta may alias pose. */
MAREY_API void marey_pose_additive_delta(const marey_transform *reference,
                                         const marey_transform *pose, uint32_t joint_count,
                                         marey_transform *delta);
/* Applies a delta on top of pose in place, with weight w (times joint_weights[j] when
 * not NULL): t += w d_t; q = q ⊗ nlerp(identity, d_q, w) (normalised; exactly q ⊗ d_q at
 * w = 1); s *= lerp(1, d_s, w) per axis. With w = 1, applying the delta of pose P against
 * R on top of R gives P back (up to float rounding); applying the identity delta changes
 * nothing. */
MAREY_API void marey_pose_additive_apply(const marey_transform *delta, float weight,
                                         const float *joint_weights, uint32_t joint_count,
                                         marey_transform *pose);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_SKELETON_H */
