/* Internal helpers shared by the IK sources. Not installed. */
#ifndef MAREYI_IK_INTERNAL_H
#define MAREYI_IK_INTERNAL_H

#include "internal.h"
#include "marey/kinematics.h"

#include <math.h>
#include <string.h>

#define MAREYI_IK_ROWS_PER_EFFECTOR 6

static inline void mareyi_v3_cross(const double a[3], const double b[3], double out[3])
{
    double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2],
           z = a[0] * b[1] - a[1] * b[0];
    out[0] = x, out[1] = y, out[2] = z;
}
static inline double mareyi_v3_dot(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
static inline double mareyi_v3_norm(const double a[3]) { return sqrt(mareyi_v3_dot(a, a)); }
/* r · v for a column-major 3x3 r. */
static inline void mareyi_m3_mul_v3(const double r[9], const double v[3], double out[3])
{
    double x = r[0] * v[0] + r[3] * v[1] + r[6] * v[2];
    double y = r[1] * v[0] + r[4] * v[1] + r[7] * v[2];
    double z = r[2] * v[0] + r[5] * v[1] + r[8] * v[2];
    out[0] = x, out[1] = y, out[2] = z;
}

/* The rotation vector (axis · angle, angle in [0, π]) of a rotation matrix, through its
 * quaternion (Shepperd) so that angles near π stay accurate. */
void mareyi_ik_rotation_log(const double r[9], double out[3]);
/* Rodrigues: the rotation by `angle` about the unit `axis`. */
void mareyi_ik_axis_angle_matrix(const double axis[3], double angle, double r[9]);
/* The frame of joint i given its parent's frame and its value. */
void mareyi_ik_joint_frame(const marey_ik_joint *joint, const marey_ik_frame *parent, double q,
                           marey_ik_frame *out);
/* Effector frame from the joint frames. */
void mareyi_ik_effector_frame(const marey_ik_problem *problem, const marey_ik_frame *frames,
                              uint32_t effector, marey_ik_frame *out);
/* length_scale, or its estimate from the joint origins when 0. */
double mareyi_ik_length_scale(const marey_ik_problem *problem);
/* splitmix64 (Steele, Lea & Flood 2014): a tiny, well-mixed generator. */
static inline uint64_t mareyi_ik_rng_next(uint64_t *state)
{
    uint64_t z = (*state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
static inline double mareyi_ik_rng_uniform(uint64_t *state)
{
    return (double)(mareyi_ik_rng_next(state) >> 11) * (1.0 / 9007199254740992.0);
}

/* The shared solver context carved from the caller's workspace. */
typedef struct mareyi_ik_ctx {
    const marey_ik_problem *problem;
    const marey_ik_target *targets;
    uint32_t n;          /* joints */
    uint32_t m;          /* active rows */
    double length_scale;
    double tol_p, tol_o;
    double max_step;
    marey_ik_frame *frames;    /* n */
    double *jac;               /* m × n, weighted rows */
    double *err;               /* m, weighted */
    double *row_w;             /* m: the weight of each row */
    double *gram;              /* max(m,n)² */
    double *tmp;               /* 2 max(m, n) + n */
    double *dq, *q_try, *q_best, *q_start, *z;  /* n each */
    double *svd_v;             /* n × n */
    double *svd_s;             /* n */
    double *aux;               /* 4 (n + 1) + 3 n: FABRIK points and lengths */
    uint8_t *active;           /* n */
} mareyi_ik_ctx;

/* Fills frames for q and computes the weighted error vector; returns ½|e|² (weighted),
 * and the largest unweighted position / orientation errors. */
double mareyi_ik_evaluate(mareyi_ik_ctx *c, const double *q, double *max_p, double *max_o);
/* Weighted Jacobian at the frames of the last evaluate. */
void mareyi_ik_build_jacobian(mareyi_ik_ctx *c);
/* Dense Cholesky of the k×k symmetric positive matrix a (in place, lower); false when a
 * pivot is not positive (relative to the largest diagonal entry). */
bool mareyi_ik_cholesky(double *a, uint32_t k);
void mareyi_ik_cholesky_solve(const double *l, uint32_t k, double *b);

/* The q area of a workspace (joint_count doubles) that marey_ik_solve leaves alone. */
double *mareyi_ik_workspace_q(void *workspace);

marey_result mareyi_ik_solve_ccd(mareyi_ik_ctx *c, const marey_ik_options *o, double *q,
                                 uint32_t max_iter, uint32_t *iters);
marey_result mareyi_ik_solve_fabrik(mareyi_ik_ctx *c, const marey_ik_options *o, double *q,
                                    uint32_t max_iter, uint32_t *iters, marey_error *error);

#endif
