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
 * The kinematics and the visuals are read; inertials, collisions, transmissions and
 * vendor tags (drake:, gazebo) are skipped.
 *
 * Visuals. Each <link>'s <visual>s (any number, in file order) keep their <origin xyz
 * rpy> (in the link's frame), their <geometry> (<mesh filename scale>, <box size>,
 * <cylinder radius length> along the visual's z, centred, <sphere radius>) and their
 * <material>: a <color rgba> and <texture filename> of its own, or the name of a
 * robot-level <material> (resolved after the whole file is read, so it may come later).
 * A visual whose geometry is missing or unknown is left out with a warning, not an
 * error (the kinematics stays usable). Parsing reads no mesh: marey_urdf_to_asset loads
 * them.
 *
 * Mesh files. A filename is `package://NAME/PATH`, `file://PATH`, an absolute path or a
 * path relative to the URDF's folder. `package://NAME/PATH` is looked for, in order,
 *   1. in each directory DIR of the load options' package_paths: DIR/NAME/PATH, or
 *      DIR/PATH when DIR's own name is NAME (ROS_PACKAGE_PATH's convention);
 *   2. beside the URDF: in the nearest folder above it named NAME (a package that holds
 *      its URDF), else as PATH relative to the URDF's folder and its parent.
 * The library never reads the environment; the marey tool passes --package-path and
 * ROS_PACKAGE_PATH as package_paths. Formats, by extension: .gltf/.glb (marey/gltf.h),
 * .obj (marey/obj.h), .stl (marey/stl.h). A mesh that cannot be found or read, or
 * another format (.dae), is a warning naming the link and the file, and the visual is
 * left out.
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

typedef enum marey_urdf_geometry {
    MAREY_URDF_GEOMETRY_MESH = 0,
    MAREY_URDF_GEOMETRY_BOX,
    MAREY_URDF_GEOMETRY_CYLINDER,
    MAREY_URDF_GEOMETRY_SPHERE
} marey_urdf_geometry;

/* A <material>: robot-level (named), or a visual's own. */
typedef struct marey_urdf_material {
    char *name;       /* may be NULL for a visual's unnamed material */
    bool has_color;
    double color[4];  /* <color rgba>, as written (display values, 0..1) */
    char *texture;    /* <texture filename>, or NULL */
    uint32_t line;
} marey_urdf_material;

typedef struct marey_urdf_visual {
    char *name;              /* <visual name>, or NULL */
    double origin_xyz[3];    /* in the link's frame */
    double origin_rpy[3];
    marey_urdf_geometry geometry;
    char *filename;          /* MESH: as written */
    double scale[3];         /* MESH: (1, 1, 1) by default */
    double size[3];          /* BOX: full extents */
    double radius, length;   /* CYLINDER (axis z, centred); SPHERE: radius */
    /* Its material: its own <color>/<texture> merged over the named robot material. */
    bool has_material;
    marey_urdf_material material;
    uint32_t line;
} marey_urdf_visual;

typedef struct marey_urdf_link {
    char *name;
    int32_t parent_joint; /* the joint whose child it is, -1 for the root */
    uint32_t line;
    uint32_t visual_count;
    marey_urdf_visual *visuals; /* file order */
} marey_urdf_link;

typedef struct marey_urdf {
    char *name; /* robot name */
    uint32_t link_count;
    marey_urdf_link *links;   /* file order */
    uint32_t joint_count;
    marey_urdf_joint *joints; /* file order */
    uint32_t root_link;
    marey_arena arena;        /* owns everything, including this struct */
    uint32_t material_count;
    marey_urdf_material *materials; /* robot-level <material>s, file order */
    char *file;               /* the path loaded (or the memory load's name), or NULL:
                                 relative mesh paths resolve from its folder */
    /* Recoverable problems met while parsing (visuals left out), in order; also passed to
     * the load options' warning callback as they are met. */
    uint32_t warning_count;
    marey_warning *warnings;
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

/* The robot as an asset (format MAREY_FORMAT_URDF, up_axis MAREY_UP_Z): one node per
 * link first (file order: nodes[i] is links[i], named after it), the skeleton's rest
 * transform of a link the origin of its parent joint (every q = 0). Then, for each link's
 * visuals in order, a node under the link's node whose rest transform is the visual's
 * origin (and its mesh scale), named "LINK/visual" or after the visual, holding:
 *   - box, cylinder (32 sides), sphere (32 × 16): a generated triangle mesh with normals
 *     and texture coordinates, in the URDF material's colour (its rgba taken as sRGB
 *     display values, stored linear) and texture;
 *   - .obj, .stl: the file's mesh, with the URDF material when it has one;
 *   - .gltf/.glb: the file's scene nodes (their hierarchy and transforms), meshes,
 *     materials, textures, images and samplers. glTF is +Y up and URDF +Z up: the file's
 *     root nodes are turned by Rx(+90°), taking +Y to +Z, as Drake does for glTF visuals
 *     (the convention these files are made for). Skins, morph targets, cameras and
 *     animations of a visual are left out.
 * Meshes are found as marey/urdf.h's header says, with the options' package_paths; the
 * ones that cannot be are warnings (in asset->warnings and to options->warning), as are
 * the robot's own parse warnings. A failed allocation or the memory limit is an error. */
MAREY_API marey_result marey_urdf_to_asset(const marey_urdf *robot,
                                           const marey_load_options *options,
                                           marey_asset **out, marey_error *error);
/* A pose of that asset's skeleton for joint values `values` (joint_count entries, one
 * per URDF joint in file order; fixed joints ignored; NULL: all zero). The nodes after
 * the links (visuals) get their rest transforms. */
MAREY_API void marey_urdf_pose(const marey_urdf *robot, const marey_asset *asset,
                               const double *values, marey_transform *pose);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_URDF_H */
