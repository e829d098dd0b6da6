/* marey/retarget.h — put a clip made for one skeleton on another (marey-core).
 *
 * Two steps, each a plain call:
 *   1. a map: for every joint of the target skeleton, the source joint it follows (or
 *      none), and why. marey_retarget_map_auto finds the humanoid roles (hips, spine,
 *      neck, head, shoulders, arms, legs, feet, toes) in each skeleton by name (Mixamo,
 *      CMU and Biovision BVH, CMU ASF, MotionBuilder/HumanIK, VRM, Unreal's mannequin,
 *      3ds Max Biped, Blender, and their Left/L/_l, UpLeg/Thigh, ForeArm/LowerArm
 *      variants), falls back on the tree's shape and rest positions for the roles names
 *      did not give, and pairs the roles; marey_retarget_map_set overrides one entry;
 *   2. marey_retarget_clip samples the source clip, transfers each mapped joint's
 *      rotation in world-aligned frames relative to each skeleton's reference pose (its
 *      rest pose unless the options give another), scales the hips' travel by the ratio
 *      of the legs' lengths, keeps every bone length of the target, plants the feet
 *      where the source's feet are planted (two-bone IK, blended in and out), and writes
 *      a new clip for the target with a quality report.
 *
 * The transfer, for a target joint k that follows source joint j (docs/retarget.md
 * derives it), with W the model-space (world) rotation, "ref" the reference pose:
 *
 *     W_t[k](t) = W_s[j](t) · W_s[j](ref)⁻¹ · A_k · W_t[k](ref)
 *
 * W_s[j](t) · W_s[j](ref)⁻¹ is the source bone's motion away from its reference, taken
 * in world axes, so neither skeleton's local axes (bone rolls) matter. A_k is the rest
 * alignment: the shortest rotation taking the target bone's reference direction (towards
 * the next mapped joint of its chain) onto the source bone's, so that a T-pose source
 * moves an A-pose target's arms where the source's go; for the hips, the rotation taking
 * the target's hip frame (up the spine, across the legs) onto the source's; the feet take
 * the hips' (a foot is flat in either rest pose). Joints without a direction take their
 * nearest mapped ancestor's alignment. With options.no_alignment A_k is the
 * identity (the formula for two skeletons whose reference poses already agree). Then
 * local = W_t[parent]⁻¹ · W_t, parents first. Unmapped joints keep their reference local
 * rotation; every joint but the hips keeps its reference translation.
 *
 * Lengths are in each skeleton's own units; "up" is +Y unless the options say otherwise.
 * Nothing here prints; nothing is kept between calls; the calls are thread-safe on
 * distinct outputs. Memory comes from the caller's arena (results) and a scratch arena
 * made with the same allocator (released before returning).
 */
#ifndef MAREY_RETARGET_H
#define MAREY_RETARGET_H

#include "marey/core.h"
#include "marey/math.h"
#include "marey/skeleton.h"

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The humanoid roles. SPINE and NECK are chains: several joints may hold them, in order
 * from the hips up (chain_index 0, 1, ...). */
typedef enum marey_retarget_role {
    MAREY_RETARGET_ROLE_NONE = 0,
    MAREY_RETARGET_ROLE_HIPS,
    MAREY_RETARGET_ROLE_SPINE,
    MAREY_RETARGET_ROLE_NECK,
    MAREY_RETARGET_ROLE_HEAD,
    MAREY_RETARGET_ROLE_LEFT_SHOULDER, /* the clavicle */
    MAREY_RETARGET_ROLE_LEFT_UPPER_ARM,
    MAREY_RETARGET_ROLE_LEFT_LOWER_ARM,
    MAREY_RETARGET_ROLE_LEFT_HAND,
    MAREY_RETARGET_ROLE_RIGHT_SHOULDER,
    MAREY_RETARGET_ROLE_RIGHT_UPPER_ARM,
    MAREY_RETARGET_ROLE_RIGHT_LOWER_ARM,
    MAREY_RETARGET_ROLE_RIGHT_HAND,
    MAREY_RETARGET_ROLE_LEFT_UPPER_LEG,
    MAREY_RETARGET_ROLE_LEFT_LOWER_LEG,
    MAREY_RETARGET_ROLE_LEFT_FOOT,
    MAREY_RETARGET_ROLE_LEFT_TOES,
    MAREY_RETARGET_ROLE_RIGHT_UPPER_LEG,
    MAREY_RETARGET_ROLE_RIGHT_LOWER_LEG,
    MAREY_RETARGET_ROLE_RIGHT_FOOT,
    MAREY_RETARGET_ROLE_RIGHT_TOES,
    MAREY_RETARGET_ROLE_COUNT
} marey_retarget_role;

/* "hips", "spine", "neck", "head", "left shoulder", "left upper arm", ...; NULL when out
 * of range. */
MAREY_API const char *marey_retarget_role_name(marey_retarget_role role);

/* How a joint got its role, or how a target joint got its source. */
typedef enum marey_retarget_match {
    MAREY_RETARGET_MATCH_NONE = 0, /* no role / no source */
    MAREY_RETARGET_MATCH_NAME,     /* its name follows a known convention */
    MAREY_RETARGET_MATCH_TOPOLOGY, /* found by the tree's shape and rest positions */
    MAREY_RETARGET_MATCH_MAP       /* given by the caller (marey_retarget_map_set) */
} marey_retarget_match;

/* "none", "name", "topology", "map". */
MAREY_API const char *marey_retarget_match_name(marey_retarget_match match);

/* The roles found in one skeleton. */
typedef struct marey_retarget_roles {
    uint32_t joint_count;
    uint8_t *role;        /* joint_count marey_retarget_role */
    uint8_t *how;         /* joint_count marey_retarget_match: how the role was found */
    uint8_t *chain_index; /* joint_count: position in the SPINE or NECK chain, else 0 */
    int32_t joint[MAREY_RETARGET_ROLE_COUNT]; /* the joint of each single role, or -1
                                                 (SPINE, NECK: the chain's first joint) */
    uint32_t spine_count, neck_count;         /* joints in those chains */
    /* The naming convention the names matched most ("mixamo", "cmu-bvh", "cmu-asf",
     * "humanik", "vrm", "unreal", "biped", "generic"), or "none" when no name did. A
     * static string. */
    const char *convention;
} marey_retarget_roles;

/* The map: for every target joint, the source joint it follows, or -1. */
typedef struct marey_retarget_map {
    uint32_t target_joint_count;
    int32_t *source;     /* target_joint_count: a source joint, or -1 (keeps its rest) */
    uint8_t *how;        /* target_joint_count marey_retarget_match: why it was paired */
    marey_retarget_roles source_roles, target_roles;
} marey_retarget_map;

/* Finds the roles of one skeleton (names first, then topology for what names left
 * out), into memory from `arena`. MAREY_OK even when roles are missing: see
 * marey_retarget_roles_check. Fails on an invalid skeleton or an arena that is full. */
MAREY_API marey_result marey_retarget_roles_find(const marey_skeleton *skeleton, marey_arena *arena,
                                                 marey_retarget_roles *out, marey_error *error);
/* MAREY_OK when the roles make a humanoid: hips, and for each leg an upper leg, a lower
 * leg and a foot. Otherwise MAREY_ERROR_INVALID_DATA with "no humanoid found in the
 * WHICH skeleton: missing left foot, right foot" (WHICH: the text given, e.g. "target"). */
MAREY_API marey_result marey_retarget_roles_check(const marey_retarget_roles *roles,
                                                  const char *which, marey_error *error);

/* The automatic map: roles of both skeletons (marey_retarget_roles_find), then each
 * target joint with a role takes the source joint with the same role; a SPINE (NECK)
 * chain of n target joints takes the source chain of m joints by position along it
 * (target i takes source round((i + 1)·m / n) − 1, so the top joints agree). Arrays come
 * from `arena`. Fails (MAREY_ERROR_INVALID_DATA, with what is missing) when either
 * skeleton is not a humanoid (marey_retarget_roles_check), the map being filled as far
 * as it goes all the same, so a caller may complete it with marey_retarget_map_set. */
MAREY_API marey_result marey_retarget_map_auto(const marey_skeleton *source,
                                               const marey_skeleton *target, marey_arena *arena,
                                               marey_retarget_map *out, marey_error *error);
/* Sets one entry (source -1: unmapped). A target joint without a role of its own takes
 * the role of its source joint, so the feet of a map given by hand are still found.
 * MAREY_ERROR_INVALID_ARGUMENT for an index out of range. */
MAREY_API marey_result marey_retarget_map_set(marey_retarget_map *map, const marey_skeleton *source,
                                              uint32_t target_joint, int32_t source_joint);
/* MAREY_OK when the map is usable by marey_retarget_clip: sizes agree with the
 * skeletons, every source index is in range, and the hips are mapped (target joint with
 * the HIPS role, whose source has the HIPS role); otherwise MAREY_ERROR_INVALID_DATA
 * saying what is wrong. */
MAREY_API marey_result marey_retarget_map_check(const marey_retarget_map *map,
                                                const marey_skeleton *source,
                                                const marey_skeleton *target, marey_error *error);

/* ---- retargeting a clip ----------------------------------------------------------------
 *
 * Contacts (docs/retarget.md): a foot is in contact at a frame when its lowest joint
 * (toes, else the foot) is within `contact_height` (× the source's leg length) of the
 * lowest height that joint reaches in the clip and moves slower than `contact_speed`
 * (leg lengths per second, horizontally); runs shorter than `contact_min_duration` are
 * dropped. During a contact the target's foot joint is held at its mean position over
 * the contact (two-bone IK on upper leg, lower leg, foot, the foot's world rotation
 * kept), with the IK's weight eased in over `contact_blend` seconds before the contact
 * and out over as long after it (smoothstep), so nothing pops. Hands (hand_contacts) use
 * the speed test only, on the hand joint. */

/* Zero-initialise: zero means the default. */
typedef struct marey_retarget_options {
    MAREY_OPTIONS_BEGIN
    /* Reference poses (local transforms, one per joint of that skeleton) against which
     * the motion is measured; NULL: the skeleton's rest pose. */
    const marey_transform *source_reference;
    const marey_transform *target_reference;
    bool no_alignment;     /* A_k = identity: the reference poses already agree */
    float sample_rate;     /* keys per second of the result; 0: the source clip's key
                              rate (its densest track), or 30 when it has no keys to tell */
    marey_vec3 up;         /* world up; zero: +Y */
    bool no_foot_contacts; /* true: no foot planting */
    bool hand_contacts;    /* plant the hands too (when their chains are mapped) */
    float contact_height;  /* × source leg length; 0: 0.05 */
    float contact_speed;   /* source leg lengths per second; 0: 0.25 */
    float contact_min_duration; /* seconds; 0: 0.05 */
    float contact_blend;   /* seconds; 0: 0.1 */
    MAREY_OPTIONS_END
} marey_retarget_options;

/* Agreement of one target bone's direction with its source bone's, over the frames.
 * The bone of a joint goes to the next mapped joint of its chain. */
typedef struct marey_retarget_bone_quality {
    uint32_t target_joint;
    int32_t source_joint;
    float mean_cosine, min_cosine;
} marey_retarget_bone_quality;

typedef enum marey_retarget_limb {
    MAREY_RETARGET_LIMB_LEFT_FOOT = 0,
    MAREY_RETARGET_LIMB_RIGHT_FOOT,
    MAREY_RETARGET_LIMB_LEFT_HAND,
    MAREY_RETARGET_LIMB_RIGHT_HAND,
    MAREY_RETARGET_LIMB_COUNT
} marey_retarget_limb;

/* One contact, frames [first, last] of the result. Slides are the largest horizontal
 * distance of the contact joint from its place at the contact's first frame, in each
 * skeleton's units. */
typedef struct marey_retarget_contact {
    marey_retarget_limb limb;
    uint32_t first, last;
    float source_slide, result_slide;
} marey_retarget_contact;

typedef struct marey_retarget_report {
    uint32_t frame_count;
    float sample_rate;
    float source_leg_length, target_leg_length; /* the hips' height above the lowest joint
                                                   below them, in each reference pose */
    float scale;                  /* target_leg_length / source_leg_length */
    uint32_t bone_count;          /* bones compared (from the arena) */
    marey_retarget_bone_quality *bones;
    float mean_cosine, min_cosine; /* over every bone and frame */
    uint32_t contact_count;
    marey_retarget_contact *contacts; /* from the arena */
    float source_foot_slide, result_foot_slide; /* the largest over the contacts, as a
                                                   fraction of each leg length */
    uint32_t unreachable_frames;  /* IK frames whose target was out of the limb's reach */
    /* The worst penetration of the ground: how far the lowest joint of the result's body
     * (the hips and below) goes under the lowest one of the target's reference pose
     * (target units; 0 when never). */
    float worst_penetration;
} marey_retarget_report;

/* Retargets `clip` (of `source`) onto `target` through `map` into *out: a clip named
 * like the source's, with one rotation track per mapped target joint and a translation
 * track for the target's hips, keyed at the sample rate (LINEAR, every track on the same
 * times, quaternions made sign-continuous), in memory from `arena`. `report` (NULL
 * allowed) is filled, its arrays from `arena`. Fails with INVALID_ARGUMENT on a NULL or
 * dirty argument, INVALID_DATA for an invalid skeleton or clip, a map that does not
 * check (marey_retarget_map_check), or a clip shorter than one frame at the sample rate
 * (the message says how long it is), OUT_OF_MEMORY / LIMIT when the arena is full. */
MAREY_API marey_result marey_retarget_clip(const marey_skeleton *source, const marey_clip *clip,
                                           const marey_skeleton *target,
                                           const marey_retarget_map *map,
                                           const marey_retarget_options *options,
                                           marey_arena *arena, marey_clip *out,
                                           marey_retarget_report *report, marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_RETARGET_H */
