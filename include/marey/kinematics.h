/* marey/kinematics.h — forward kinematics (local poses to model matrices, skinning
 * matrices) and inverse kinematics.
 *
 * Forward kinematics is the lecture's f(Θ) = R1(θ1) T1 R2(θ2) T2 … M0: each joint's
 * model matrix is its parent's model matrix times its local T R S matrix, computed
 * parents first (the skeleton's order guarantees parents[i] < i).
 */
#ifndef MAREY_KINEMATICS_H
#define MAREY_KINEMATICS_H

#include "marey/core.h"
#include "marey/math.h"
#include "marey/skeleton.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- forward kinematics ---------------------------------------------------------------- */

/* model[i] = model[parent] · TRS(local[i]) (root: `root` · TRS, root NULL = identity),
 * for the joints [begin, end). Joints before `begin` must already be in `model`.
 *
 * Ranges let a caller split the work (e.g. one subtree per thread, or re-run only the
 * joints below an IK-edited joint: parents first means [j, end) depends on nothing after
 * it). `end` past joint_count is clamped; begin >= end writes nothing. `root` may be any
 * 4x4 (a projective one too: P · L is computed with P's four rows). `model` must not
 * overlap `local`. The local T·R·S is built directly from the quaternion (no generic
 * 4x4 products) and multiplied as an affine matrix; on x86 with AVX2+FMA (picked at run
 * time) 8 joints' local matrices are built at once. The SIMD and scalar results agree
 * within a few float ulps of each entry. Allocates nothing. */
MAREY_API void marey_fk_local_to_model(const marey_skeleton *skeleton, const marey_transform *local,
                                       const marey_mat4 *root, uint32_t begin, uint32_t end,
                                       marey_mat4 *model);
/* Skinning matrices M_j = T_j · B_j⁻¹ (glTF: jointWorld · inverseBindMatrix) for the
 * `count` joints listed in `joints` (indices into model; NULL means 0 .. count-1):
 * out[k] = model[joints[k]] · inverse_bind[k]. inverse_bind NULL = identity. The full
 * 4x4 product is used, so inverse binds need not be affine. out may be inverse_bind. */
MAREY_API void marey_fk_skin_matrices(const marey_mat4 *model, const uint32_t *joints,
                                      const marey_mat4 *inverse_bind, uint32_t count,
                                      marey_mat4 *out);

/* ==== inverse kinematics ==================================================================
 *
 * The lecture's problem: find Θ such that f(Θ) = M. Every solver here works on one
 * representation, a marey_ik_problem: a tree of 1-DOF joints (parents first), each a
 * revolute joint (a rotation by q about `axis`) or a prismatic one (a translation by
 * q · axis), placed by a fixed `origin` transform in its parent's frame, exactly as URDF
 * describes a robot:
 *
 *     F_i = F_parent(i) · origin_i · motion_i(q_i)        (F_-1 = problem.base)
 *
 * A skeleton's 6-DOF joint (3 translations along the parent axes, 3 Euler rotations,
 * marey_joint_limits) becomes up to 6 such parameters; locked DOFs are left out. A robot
 * arm from URDF becomes one parameter per moving joint (see marey/urdf.h).
 *
 * Effectors ride on a joint's frame with a fixed offset; a target per effector asks for a
 * position (3 rows), an orientation (3 rows) or a full pose (6 rows). Several effectors
 * share one solve (two hands and two feet), each with a weight.
 *
 * Precision: joint values, frames and targets are double. Robot benchmarks ask for
 * 1e-5 m and 1e-4 rad, which float FK (7 products of ~1e-7 relative error over a ~1 m
 * arm) would reach only just; double leaves the solvers' tolerances, not rounding, in
 * charge. Character helpers convert from and to the float pose types.
 *
 * Memory: marey_ik_workspace_size() tells how many bytes a solve needs; the caller owns
 * them. A solve allocates nothing, uses no global state and is deterministic: the random
 * restarts draw from a generator seeded by options.random_seed.
 *
 * Results: MAREY_OK (converged within the tolerances), MAREY_ERROR_NOT_CONVERGED (the
 * iteration budget ran out while the error was still falling), MAREY_ERROR_UNREACHABLE
 * (the solver stopped at a pose where no direction lowers the error, within limits: the
 * target is out of reach or blocked by the limits). In every case q holds the closest
 * pose found, and the report says how close.
 */

/* A rigid frame: rotation r (3x3 column-major, r[col*3 + row]) then translation t,
 * x' = r x + t. */
typedef struct marey_ik_frame {
    double r[9];
    double t[3];
} marey_ik_frame;

MAREY_API marey_ik_frame marey_ik_frame_identity(void);
/* a · b: b first, then a. */
MAREY_API marey_ik_frame marey_ik_frame_mul(marey_ik_frame a, marey_ik_frame b);
MAREY_API marey_ik_frame marey_ik_frame_inverse(marey_ik_frame a);
/* From a unit quaternion {x, y, z, w} and a translation. */
MAREY_API marey_ik_frame marey_ik_frame_from_quat(const double q[4], const double t[3]);
/* The rotation as a unit quaternion {x, y, z, w} with w >= 0 (Shepperd 1978). */
MAREY_API void marey_ik_frame_rotation_quat(const marey_ik_frame *f, double q[4]);
/* The rigid part of a TRS transform (the scale is dropped). */
MAREY_API marey_ik_frame marey_ik_frame_from_transform(marey_transform t);
/* URDF's <origin xyz rpy>: R = Rz(yaw) · Ry(pitch) · Rx(roll) (fixed-axis roll, pitch,
 * yaw), then the translation. */
MAREY_API marey_ik_frame marey_ik_frame_from_xyz_rpy(const double xyz[3], const double rpy[3]);

typedef enum marey_ik_joint_type {
    MAREY_IK_JOINT_REVOLUTE = 0, /* rotation by q radians about `axis` */
    MAREY_IK_JOINT_PRISMATIC     /* translation by q · axis */
} marey_ik_joint_type;

typedef struct marey_ik_joint {
    marey_ik_joint_type type;
    int32_t parent;        /* the joint whose frame this one follows (< own index), -1: base */
    marey_ik_frame origin; /* this joint's frame in the parent's frame when q = 0 */
    double axis[3];        /* in this joint's frame; unit length for revolute joints */
    bool bounded;          /* false: unbounded (URDF continuous, free skeleton DOFs) */
    double lower, upper;   /* limits when bounded, lower <= upper */
} marey_ik_joint;

typedef struct marey_ik_effector {
    uint32_t joint;        /* the joint whose frame it rides on */
    marey_ik_frame offset; /* the effector's frame in that joint's frame */
} marey_ik_effector;

typedef enum marey_ik_target_type {
    MAREY_IK_TARGET_NONE = 0,    /* the effector is ignored in this solve */
    MAREY_IK_TARGET_POSITION,    /* 3 DOF: the effector's origin at `position` */
    MAREY_IK_TARGET_ORIENTATION, /* 3 DOF: the effector's axes along `rotation` */
    MAREY_IK_TARGET_POSE         /* 6 DOF: both */
} marey_ik_target_type;

/* One target per effector, in the base's space (the space of problem.base). */
typedef struct marey_ik_target {
    marey_ik_target_type type;
    double position[3];
    double rotation[4];        /* unit quaternion {x, y, z, w} */
    double weight;             /* relative importance among effectors; 0 means 1 */
    /* Lengths per radian: how an orientation error weighs against a position error.
     * 0: problem.length_scale (so 1e-3 rad counts like 1e-3 of the arm's reach). */
    double orientation_weight;
} marey_ik_target;

/* The problem. Build it by hand (fill joints and effectors, leave the rest zero), from a
 * skeleton (marey_ik_problem_from_skeleton) or from URDF (marey_urdf_ik_problem). */
typedef struct marey_ik_problem {
    uint32_t joint_count;
    marey_ik_joint *joints;
    uint32_t effector_count;
    marey_ik_effector *effectors;
    marey_ik_frame base;  /* frame of the joints' root in target space; zero = identity */
    bool base_set;        /* false: `base` is ignored and taken as the identity */
    double length_scale;  /* typical reach (for orientation weights and prismatic steps);
                             0: estimated from the origins */
    /* Where each parameter comes from, filled by the builders (NULL by hand): the URDF
     * joint index or the skeleton joint index, and for skeletons the marey_dof. */
    uint32_t *source;
    uint8_t *source_dof;
    /* Builder-owned storage (skeleton bookkeeping); released by marey_ik_problem_reset. */
    struct mareyi_ik_skeleton_map *skeleton_map;
    marey_allocator allocator;
    void *memory;
    size_t memory_size;
} marey_ik_problem;

/* Checks parent order, axes, limits, effector joints and finite values. */
MAREY_API marey_result marey_ik_problem_validate(const marey_ik_problem *problem,
                                                 marey_error *error);
/* Releases what a builder allocated (nothing for a problem built by hand). */
MAREY_API void marey_ik_problem_reset(marey_ik_problem *problem);
#define marey_ik_problem_free marey_ik_problem_reset /* the name before 0.2 */

/* Forward kinematics of the problem: the frame of every joint (joint_count, or NULL) and
 * of every effector (effector_count, or NULL) for the values q. */
MAREY_API void marey_ik_forward(const marey_ik_problem *problem, const double *q,
                                marey_ik_frame *joint_frames, marey_ik_frame *effector_frames);
/* The geometric Jacobian (row-major, rows × joint_count) of the targets' rows: for an
 * effector point p and joint i with world axis z_i and origin o_i, the position rows are
 * z_i × (p − o_i) (revolute) or z_i (prismatic), the orientation rows z_i (revolute) or
 * 0 — columns of joints that do not move the effector are zero. `rows` receives the
 * number of rows (3 or 6 per active target). Unweighted. `joint_frames` is scratch
 * (joint_count frames). */
MAREY_API void marey_ik_jacobian(const marey_ik_problem *problem, const marey_ik_target *targets,
                                 const double *q, marey_ik_frame *joint_frames, double *jacobian,
                                 uint32_t *rows);
/* The lecture's pseudo-inverse of a rows × cols matrix J (row-major), written to
 * `pinv` (cols × rows, row-major):
 *     J⁺ = Jᵀ (J Jᵀ)⁻¹   when rows < cols (more joints than constraints: right inverse),
 *     J⁺ = (Jᵀ J)⁻¹ Jᵀ   when rows >= cols (left inverse; rows = cols gives J⁻¹).
 * Solved by Cholesky; `scratch` holds min(rows,cols)² + min(rows,cols) doubles.
 * MAREY_ERROR_INVALID_DATA when J J ᵀ (or JᵀJ) is singular (rank-deficient J); the
 * damped solvers below are the answer to that. */
MAREY_API marey_result marey_ik_pseudo_inverse(const double *jacobian, uint32_t rows,
                                               uint32_t cols, double *pinv, double *scratch);

/* Position error (distance) and orientation error (angle, radians) of one effector
 * against its target for the values q; the error of a part the target does not ask
 * for is 0. joint_frames: scratch, joint_count frames. */
MAREY_API void marey_ik_effector_error(const marey_ik_problem *problem, const double *q,
                                       uint32_t effector, const marey_ik_target *target,
                                       marey_ik_frame *joint_frames, double *position_error,
                                       double *orientation_error);
/* True when every bounded joint is within [lower − tolerance, upper + tolerance]. */
MAREY_API bool marey_ik_within_limits(const marey_ik_problem *problem, const double *q,
                                      double tolerance);
/* Clamps q into the limits. */
MAREY_API void marey_ik_clamp(const marey_ik_problem *problem, double *q);
/* A uniformly random configuration within the limits (unbounded revolute joints in
 * [−π, π], unbounded prismatic ones within ±length_scale). `rng` is the state of a
 * splitmix64 generator (any value), advanced. */
MAREY_API void marey_ik_random_configuration(const marey_ik_problem *problem, uint64_t *rng,
                                             double *q);

typedef enum marey_ik_solver {
    /* Damped least squares with random restarts within the limits: the default. */
    MAREY_IK_SOLVER_AUTO = 0,
    /* The lecture's pseudo-inverse step Λ = J⁺ (M − f(Θ)) with Baxter's joint-limit loop:
     * a parameter that would leave its range is set to its limit, its column is removed
     * from J, and the step is solved again without it, until every parameter is in. */
    MAREY_IK_SOLVER_PINV,
    /* Levenberg–Marquardt damped least squares, (J Jᵀ + λ I) y = e, Λ = Jᵀ y, with the
     * damping λ = E/10 + λ̄ following the error E (after Sugihara 2011) and λ̄ raised
     * when a step fails to lower the error; the same joint-limit loop; an optional
     * null-space pull. */
    MAREY_IK_SOLVER_DLS,
    /* Selectively damped least squares (Buss & Kim 2005): each singular direction's step
     * is clamped by how far it can move the effectors; the same joint-limit loop. */
    MAREY_IK_SOLVER_SDLS,
    /* Cyclic coordinate descent: each joint in turn, tip to root, takes the value that
     * best aligns the effectors with their targets (closed form per joint), clamped. */
    MAREY_IK_SOLVER_CCD,
    /* FABRIK (Aristidou & Lasenby 2011) on the chain's joint positions, with optional
     * cone limits, mapped back to the joint values with their limits. One effector,
     * position target, revolute joints. */
    MAREY_IK_SOLVER_FABRIK,
    MAREY_IK_SOLVER_COUNT
} marey_ik_solver;

/* "auto", "pinv", "dls", "sdls", "ccd", "fabrik"; NULL for an invalid value. */
MAREY_API const char *marey_ik_solver_name(marey_ik_solver solver);
MAREY_API bool marey_ik_solver_parse(const char *name, marey_ik_solver *out);

/* Zero-initialise: zero means the default. */
typedef struct marey_ik_options {
    MAREY_OPTIONS_BEGIN
    marey_ik_solver solver;
    uint32_t max_iterations;      /* per attempt; 0: 64 (pinv, dls, sdls), 200 (ccd, fabrik) */
    /* Random restarts from configurations within the limits when an attempt stalls,
     * ends at a local minimum, or exhausts its iterations. 0: 200 for AUTO, none for the
     * other solvers; negative: none. */
    int32_t restarts;
    double tolerance_position;    /* 0: 1e-6 (asset units) */
    double tolerance_orientation; /* 0: 1e-6 rad */
    double max_step;              /* largest |Δq| per iteration (rad; × length_scale for
                                     prismatic joints); 0: 0.5 */
    double damping;               /* the DLS floor λ̄ relative to length_scale²; 0: 1e-4 */
    /* Null-space pull towards `rest` (DLS/AUTO): Λ = J⁺ e + (I − J⁺J) k (rest − q), with
     * k = nullspace_gain. 0: off. The pull keeps the solution on the seed's branch. */
    double nullspace_gain;
    const double *rest;           /* joint_count values; NULL: the seed */
    const double *cone_limits;    /* FABRIK: per joint, the largest angle (rad) between the
                                     bone leaving that joint and the bone before it; 0 or
                                     NULL: no cone */
    uint64_t random_seed;         /* 0: a fixed default */
    MAREY_OPTIONS_END
} marey_ik_options;

typedef struct marey_ik_report {
    marey_result result;
    uint32_t iterations;      /* over every attempt */
    uint32_t restarts;        /* attempts after the first */
    double position_error;    /* the largest over the effectors with a target */
    double orientation_error; /* radians, the largest */
    bool within_limits;
} marey_ik_report;

/* Bytes of workspace marey_ik_solve (and marey_ik_solve_pose) needs for this problem. */
MAREY_API size_t marey_ik_workspace_size(const marey_ik_problem *problem,
                                         const marey_ik_options *options);
/* Solves for one target per effector (effector_count entries). q: in, the seed (clamped
 * into the limits first); out, the solution or the closest pose found. report: NULL or
 * filled. Returns MAREY_OK, MAREY_ERROR_NOT_CONVERGED, MAREY_ERROR_UNREACHABLE, or an
 * argument error (a workspace smaller than marey_ik_workspace_size: BUFFER_TOO_SMALL). */
MAREY_API marey_result marey_ik_solve(const marey_ik_problem *problem,
                                      const marey_ik_target *targets,
                                      const marey_ik_options *options, double *q, void *workspace,
                                      size_t workspace_size, marey_ik_report *report,
                                      marey_error *error);

/* ---- IK on skeletons and poses ---------------------------------------------------------- */

/* Zero-initialise: zero means the default. */
typedef struct marey_ik_skeleton_options {
    MAREY_OPTIONS_BEGIN
    /* Expand translation DOFs that are free (neither locked nor bounded). Off by default:
     * a character's bones keep their lengths; bounded translations are always expanded. */
    bool free_translations;
    MAREY_OPTIONS_END
} marey_ik_skeleton_options;

/* A problem over the joints of `skeleton` on the paths from `root` to each of the
 * `end_count` joints in `ends` (each a descendant of root, or root itself), with one
 * effector per end joint (its frame, offset identity), in the order given. Each joint
 * contributes its unlocked DOFs in the order TX, TY, TZ, then the rotations in its Euler
 * order (limits->order; XYZ without limits): local = T(t_rest + d) · R_rest · E(angles).
 * Frames are rigid: the scale of a joint is folded into its children's offsets, exact
 * for uniform scale. Until marey_ik_problem_set_pose, the problem describes the rest
 * pose with the root's parent at the identity. */
MAREY_API marey_result marey_ik_problem_from_skeleton(const marey_skeleton *skeleton,
                                                      uint32_t root, const uint32_t *ends,
                                                      uint32_t end_count,
                                                      const marey_ik_skeleton_options *options,
                                                      const marey_allocator *allocator,
                                                      marey_ik_problem *out, marey_error *error);
/* Re-places the problem on a pose (local transforms, one per skeleton joint): the base
 * becomes the model frame of the root's parent (`model_root`, NULL = identity, times
 * the pose's ancestors), DOFs left out take the pose's values, and q (joint_count)
 * receives the pose's values of the expanded DOFs. Allocates nothing. */
MAREY_API void marey_ik_problem_set_pose(marey_ik_problem *problem, const marey_skeleton *skeleton,
                                         const marey_transform *pose, const marey_mat4 *model_root,
                                         double *q);
/* Writes q back into the pose's joints covered by the problem (others untouched). */
MAREY_API void marey_ik_problem_write_pose(const marey_ik_problem *problem,
                                           const marey_skeleton *skeleton, const double *q,
                                           marey_transform *pose);
/* IK on top of a pose (a sampled clip frame: foot planting, reaching): set_pose, solve
 * from the pose's values, write the result back into `pose`. Targets are in model space.
 * The workspace must hold marey_ik_workspace_size bytes (it includes room for q). */
MAREY_API marey_result marey_ik_solve_pose(marey_ik_problem *problem,
                                           const marey_skeleton *skeleton, marey_transform *pose,
                                           const marey_mat4 *model_root,
                                           const marey_ik_target *targets,
                                           const marey_ik_options *options, void *workspace,
                                           size_t workspace_size, marey_ik_report *report,
                                           marey_error *error);

/* ---- analytic two-bone IK ----------------------------------------------------------------- */

/* Zero-initialise, then set the positions. All in one space (model space). */
typedef struct marey_ik_two_bone {
    marey_vec3 root, mid, end; /* current positions of the three joints (hip, knee, ankle) */
    marey_vec3 target;         /* where `end` should go */
    marey_vec3 pole;           /* a point the mid joint should bend towards */
    bool use_pole;             /* false: keep the current bend plane (smallest swing) */
    /* Soft reach: within `softness` of full extension the reach approaches the target
     * exponentially instead of snapping straight (no knee pop). 0: hard reach. */
    float softness;
} marey_ik_two_bone;

/* Rotations (model space, about the joints' own positions) that bring `end` to the
 * target: the mid joint bends by the law of cosines about the current bend-plane
 * normal (a hinge stays a hinge), the root swings the chain onto the target, then twists
 * it about the root→target line so the mid joint faces the pole. Apply as
 * R_root' = root_delta · R_root and R_mid' = mid_delta · R_mid (model rotations).
 * end_out (NULL allowed): where the end lands. MAREY_ERROR_UNREACHABLE when the target is
 * farther than the two bones reach (or closer than their difference): the chain points
 * at it at full (or least) extension. MAREY_ERROR_INVALID_ARGUMENT for zero-length bones. */
MAREY_API marey_result marey_ik_two_bone_solve(const marey_ik_two_bone *problem,
                                               marey_quat *root_delta, marey_quat *mid_delta,
                                               marey_vec3 *end_out);
/* The same on a pose: joints a (root), b = child of a, c = child of b, in `skeleton`;
 * target and pole in model space; the local rotations of a and b are rewritten.
 * model_root as for marey_ik_problem_set_pose. */
MAREY_API marey_result marey_ik_two_bone_pose(const marey_skeleton *skeleton, marey_transform *pose,
                                              const marey_mat4 *model_root, uint32_t a,
                                              uint32_t b, uint32_t c, marey_vec3 target,
                                              const marey_vec3 *pole, float softness);

/* ---- the random-target benchmark ----------------------------------------------------------
 * The protocol robot IK is compared by (TRAC-IK, Beeson & Ames 2015): `count` random
 * configurations within the limits, forward kinematics of each to a target (6D, or the
 * position alone), a solve from another random configuration within the limits. A
 * success is a position error below 1e-5 (asset units: metres for URDF), an orientation
 * error below 1e-4 rad (6D only) and every joint within its limits, all measured again
 * after the solve. Targets use effector 0; the others get no target. */
typedef struct marey_ik_trials {
    uint32_t count;
    uint32_t succeeded;
    uint32_t converged;     /* the solver returned MAREY_OK */
    uint32_t unreachable;   /* ... MAREY_ERROR_UNREACHABLE */
    uint32_t not_converged; /* ... MAREY_ERROR_NOT_CONVERGED */
    uint32_t outside_limits;
    double success_rate;    /* succeeded / count */
    double mean_us, median_us, p99_us, max_us; /* wall time of one solve */
    double mean_iterations, mean_restarts;
} marey_ik_trials;

/* Runs the benchmark (allocates its workspace with the default allocator). times_us:
 * NULL or `count` entries that receive each solve's time, unsorted. */
MAREY_API marey_result marey_ik_random_trials(const marey_ik_problem *problem, uint32_t count,
                                              uint64_t seed, bool position_only,
                                              const marey_ik_options *options, double *times_us,
                                              marey_ik_trials *out, marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_KINEMATICS_H */
