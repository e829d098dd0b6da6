/* marey/urdf.h — robot descriptions (URDF) in, as kinematic trees, IK problems and
 * skeletons.
 *
 * URDF (ROS's Unified Robot Description Format) is XML: <robot> holds <link>s and
 * <joint>s; each joint names a parent and a child link, an <origin xyz rpy> (metres;
 * roll-pitch-yaw radians about the fixed axes: R = Rz(yaw) · Ry(pitch) · Rx(roll)), an
 * <axis xyz> (in the joint frame, normalised here; default 1 0 0) and, for revolute and
 * prismatic joints, a <limit lower upper effort velocity>. The child link's frame is
 *
 *     F_child = F_parent · origin · motion(q)
 *
 * Only the kinematics is read: inertials, visuals, collisions, transmissions and vendor
 * tags (drake:, gazebo) are skipped. Meshes are not loaded.
 *
 * Errors name the file and line: malformed XML, a missing attribute (a joint without a
 * parent, a revolute joint without <limit>), an unknown joint type, a zero axis, links
 * that do not exist, a link with two parent joints, cycles, or not exactly one root.
 */
#ifndef MAREY_URDF_H
#define MAREY_URDF_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/kinematics.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum marey_urdf_joint_type {
    MAREY_URDF_JOINT_FIXED = 0,
    MAREY_URDF_JOINT_REVOLUTE,   /* rotation about axis, within [lower, upper] */
    MAREY_URDF_JOINT_CONTINUOUS, /* rotation about axis, unbounded */
    MAREY_URDF_JOINT_PRISMATIC,  /* translation along axis, within [lower, upper] */
    MAREY_URDF_JOINT_FLOATING,   /* parsed, but no IK chain may cross it */
    MAREY_URDF_JOINT_PLANAR      /* parsed, but no IK chain may cross it */
} marey_urdf_joint_type;

typedef struct marey_urdf_joint {
    char *name;
    marey_urdf_joint_type type;
    uint32_t parent_link, child_link; /* indices into links */
    double origin_xyz[3];
    double origin_rpy[3];
    double axis[3];                   /* unit */
    bool has_limit;
    double lower, upper, effort, velocity;
    uint32_t line;                    /* where it is in the file */
} marey_urdf_joint;

typedef struct marey_urdf_link {
    char *name;
    int32_t parent_joint; /* the joint whose child it is, -1 for the root */
    uint32_t line;
} marey_urdf_link;

typedef struct marey_urdf {
    char *name; /* robot name */
    uint32_t link_count;
    marey_urdf_link *links;   /* file order */
    uint32_t joint_count;
    marey_urdf_joint *joints; /* file order */
    uint32_t root_link;
    marey_arena arena;        /* owns everything, including this struct */
} marey_urdf;

MAREY_API marey_result marey_urdf_load_file(const char *path, const marey_load_options *options,
                                            marey_urdf **out, marey_error *error);
/* `name` is used in error messages (NULL: "<memory>"). */
MAREY_API marey_result marey_urdf_load_memory(const void *data, size_t size, const char *name,
                                              const marey_load_options *options, marey_urdf **out,
                                              marey_error *error);
MAREY_API void marey_urdf_free(marey_urdf *robot);

MAREY_API int32_t marey_urdf_find_link(const marey_urdf *robot, const char *name);
MAREY_API int32_t marey_urdf_find_joint(const marey_urdf *robot, const char *name);

/* The joints from link `base` down to link `tip` (base must be an ancestor of tip), in
 * order from the base. Call with joints NULL to learn the count. Fixed joints included.
 * INVALID_ARGUMENT for an unknown link, INVALID_DATA when tip does not descend from base,
 * BUFFER_TOO_SMALL when capacity is short (*count then holds what is needed). */
MAREY_API marey_result marey_urdf_chain(const marey_urdf *robot, const char *base,
                                        const char *tip, uint32_t *joints, uint32_t capacity,
                                        uint32_t *count, marey_error *error);

/* An IK problem for the chain base → tip: one parameter per revolute, continuous or
 * prismatic joint (fixed joints folded into the next origin, or into the effector
 * offset), problem.source[i] the URDF joint index; one effector at the tip link's frame.
 * The base link's frame is the problem's space. length_scale is the chain's length.
 * Allocates with `allocator` (NULL: malloc); release with marey_ik_problem_reset. */
MAREY_API marey_result marey_urdf_ik_problem(const marey_urdf *robot, const char *base,
                                             const char *tip, const marey_allocator *allocator,
                                             marey_ik_problem *out, marey_error *error);

/* The robot as an asset (format MAREY_FORMAT_URDF): one node per link (file order), the
 * skeleton's rest transform of a link the origin of its parent joint (every q = 0).
 * nodes[].name are the link names. */
MAREY_API marey_result marey_urdf_to_asset(const marey_urdf *robot,
                                           const marey_load_options *options,
                                           marey_asset **out, marey_error *error);
/* A pose of that asset's skeleton for joint values `values` (joint_count entries, one
 * per URDF joint in file order; fixed joints ignored; NULL: all zero). */
MAREY_API void marey_urdf_pose(const marey_urdf *robot, const marey_asset *asset,
                               const double *values, marey_transform *pose);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_URDF_H */
