/* Inverse kinematics: frames, forward kinematics and the Jacobian of a marey_ik_problem,
 * the lecture's pseudo-inverse, limits and random configurations. The solvers are in
 * ik_solve.c (pinv, DLS, SDLS, restarts) and ik_ccd.c (CCD, FABRIK). */
#include "ik_internal.h"

#include <float.h>

marey_ik_frame marey_ik_frame_identity(void)
{
    marey_ik_frame f = {{1, 0, 0, 0, 1, 0, 0, 0, 1}, {0, 0, 0}};
    return f;
}

static inline void frame_mul_to(const marey_ik_frame *a, const marey_ik_frame *b,
                                marey_ik_frame *o);

marey_ik_frame marey_ik_frame_mul(marey_ik_frame a, marey_ik_frame b)
{
    marey_ik_frame o;
    frame_mul_to(&a, &b, &o);
    return o;
}

marey_ik_frame marey_ik_frame_inverse(marey_ik_frame a)
{
    marey_ik_frame o;
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 3; r++) o.r[c * 3 + r] = a.r[r * 3 + c];
    mareyi_m3_mul_v3(o.r, a.t, o.t);
    for (int i = 0; i < 3; i++) o.t[i] = -o.t[i];
    return o;
}

marey_ik_frame marey_ik_frame_from_quat(const double q[4], const double t[3])
{
    double x = q[0], y = q[1], z = q[2], w = q[3];
    double n = x * x + y * y + z * z + w * w;
    double s = n > 0 ? 2.0 / n : 0.0;
    marey_ik_frame f;
    f.r[0] = 1 - s * (y * y + z * z), f.r[1] = s * (x * y + w * z), f.r[2] = s * (x * z - w * y);
    f.r[3] = s * (x * y - w * z), f.r[4] = 1 - s * (x * x + z * z), f.r[5] = s * (y * z + w * x);
    f.r[6] = s * (x * z + w * y), f.r[7] = s * (y * z - w * x), f.r[8] = 1 - s * (x * x + y * y);
    for (int i = 0; i < 3; i++) f.t[i] = t ? t[i] : 0.0;
    return f;
}

void marey_ik_frame_rotation_quat(const marey_ik_frame *f, double q[4])
{
    /* Shepperd (1978): divide by the largest of 4w², 4x², 4y², 4z². */
    const double *m = f->r;
    double m00 = m[0], m11 = m[4], m22 = m[8];
    double tr = m00 + m11 + m22;
    double x, y, z, w;
    if (tr >= m00 && tr >= m11 && tr >= m22) {
        double s = 2.0 * sqrt(fmax(1.0 + tr, 0.0));
        w = 0.25 * s;
        x = (m[5] - m[7]) / s, y = (m[6] - m[2]) / s, z = (m[1] - m[3]) / s;
    } else if (m00 >= m11 && m00 >= m22) {
        double s = 2.0 * sqrt(fmax(1.0 + m00 - m11 - m22, 0.0));
        x = 0.25 * s;
        w = (m[5] - m[7]) / s, y = (m[3] + m[1]) / s, z = (m[6] + m[2]) / s;
    } else if (m11 >= m22) {
        double s = 2.0 * sqrt(fmax(1.0 + m11 - m00 - m22, 0.0));
        y = 0.25 * s;
        w = (m[6] - m[2]) / s, x = (m[3] + m[1]) / s, z = (m[7] + m[5]) / s;
    } else {
        double s = 2.0 * sqrt(fmax(1.0 + m22 - m00 - m11, 0.0));
        z = 0.25 * s;
        w = (m[1] - m[3]) / s, x = (m[6] + m[2]) / s, y = (m[7] + m[5]) / s;
    }
    if (w < 0) x = -x, y = -y, z = -z, w = -w;
    double n = sqrt(x * x + y * y + z * z + w * w);
    q[0] = x / n, q[1] = y / n, q[2] = z / n, q[3] = w / n;
}

marey_ik_frame marey_ik_frame_from_transform(marey_transform t)
{
    double q[4] = {t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w};
    double p[3] = {t.translation.x, t.translation.y, t.translation.z};
    return marey_ik_frame_from_quat(q, p);
}

marey_ik_frame marey_ik_frame_from_xyz_rpy(const double xyz[3], const double rpy[3])
{
    /* URDF: R = Rz(yaw) Ry(pitch) Rx(roll). */
    double cr = cos(rpy[0]), sr = sin(rpy[0]), cp = cos(rpy[1]), sp = sin(rpy[1]);
    double cy = cos(rpy[2]), sy = sin(rpy[2]);
    marey_ik_frame f;
    f.r[0] = cy * cp, f.r[1] = sy * cp, f.r[2] = -sp;
    f.r[3] = cy * sp * sr - sy * cr, f.r[4] = sy * sp * sr + cy * cr, f.r[5] = cp * sr;
    f.r[6] = cy * sp * cr + sy * sr, f.r[7] = sy * sp * cr - cy * sr, f.r[8] = cp * cr;
    for (int i = 0; i < 3; i++) f.t[i] = xyz[i];
    return f;
}

void mareyi_ik_rotation_log(const double r[9], double out[3])
{
    marey_ik_frame f;
    memcpy(f.r, r, sizeof f.r);
    double q[4];
    marey_ik_frame_rotation_quat(&f, q); /* w >= 0: the angle is in [0, π] */
    double s = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
    /* angle = 2 atan2(s, w); the factor angle / s tends to 2 / w as s → 0. */
    double k = s > 1e-300 ? 2.0 * atan2(s, q[3]) / s : 2.0 / (q[3] > 0 ? q[3] : 1.0);
    out[0] = q[0] * k, out[1] = q[1] * k, out[2] = q[2] * k;
}

void mareyi_ik_axis_angle_matrix(const double a[3], double angle, double r[9])
{
    double c = cos(angle), s = sin(angle), t = 1.0 - c;
    double x = a[0], y = a[1], z = a[2];
    r[0] = t * x * x + c, r[1] = t * x * y + s * z, r[2] = t * x * z - s * y;
    r[3] = t * x * y - s * z, r[4] = t * y * y + c, r[5] = t * y * z + s * x;
    r[6] = t * x * z + s * y, r[7] = t * y * z - s * x, r[8] = t * z * z + c;
}

static inline void frame_mul_to(const marey_ik_frame *a, const marey_ik_frame *b,
                                marey_ik_frame *o)
{
    for (int c = 0; c < 3; c++) {
        const double *bc = &b->r[c * 3];
        for (int r = 0; r < 3; r++)
            o->r[c * 3 + r] = a->r[r] * bc[0] + a->r[3 + r] * bc[1] + a->r[6 + r] * bc[2];
    }
    for (int r = 0; r < 3; r++)
        o->t[r] = a->r[r] * b->t[0] + a->r[3 + r] * b->t[1] + a->r[6 + r] * b->t[2] + a->t[r];
}

void mareyi_ik_joint_frame(const marey_ik_joint *j, const marey_ik_frame *parent, double q,
                           marey_ik_frame *out)
{
    marey_ik_frame a;
    frame_mul_to(parent, &j->origin, &a);
    const double *x = j->axis;
    if (j->type == MAREY_IK_JOINT_PRISMATIC) {
        for (int r = 0; r < 3; r++)
            a.t[r] += q * (a.r[r] * x[0] + a.r[3 + r] * x[1] + a.r[6 + r] * x[2]);
        *out = a;
        return;
    }
    double c = cos(q), s = sin(q);
    memcpy(out->t, a.t, sizeof a.t);
    /* Axis-aligned axes (every URDF arm here, every Euler DOF) turn two columns of the
     * frame: 12 products instead of Rodrigues' matrix and a 3x3 product. */
    int u = -1, v = -1, w = -1;
    double ss = 0;
    if (x[0] == 0 && x[1] == 0) u = 0, v = 1, w = 2, ss = s * x[2];
    else if (x[1] == 0 && x[2] == 0) u = 1, v = 2, w = 0, ss = s * x[0];
    else if (x[0] == 0 && x[2] == 0) u = 2, v = 0, w = 1, ss = s * x[1];
    if (u >= 0) {
        /* R about axis w: column u' = c·a_u + s·a_v, column v' = −s·a_u + c·a_v. */
        for (int r = 0; r < 3; r++) {
            double au = a.r[u * 3 + r], av = a.r[v * 3 + r];
            out->r[u * 3 + r] = c * au + ss * av;
            out->r[v * 3 + r] = c * av - ss * au;
            out->r[w * 3 + r] = a.r[w * 3 + r];
        }
        return;
    }
    double m[9];
    mareyi_ik_axis_angle_matrix(x, q, m);
    for (int cc = 0; cc < 3; cc++)
        for (int r = 0; r < 3; r++)
            out->r[cc * 3 + r] = a.r[r] * m[cc * 3] + a.r[3 + r] * m[cc * 3 + 1] + a.r[6 + r] * m[cc * 3 + 2];
}

void mareyi_ik_effector_frame(const marey_ik_problem *p, const marey_ik_frame *frames,
                              uint32_t e, marey_ik_frame *out)
{
    *out = marey_ik_frame_mul(frames[p->effectors[e].joint], p->effectors[e].offset);
}

static marey_ik_frame problem_base(const marey_ik_problem *p)
{
    return p->base_set ? p->base : marey_ik_frame_identity();
}

void marey_ik_forward(const marey_ik_problem *p, const double *q, marey_ik_frame *joint_frames,
                      marey_ik_frame *effector_frames)
{
    /* Without a joint array, each effector composes its own path from the base. */
    marey_ik_frame base = problem_base(p);
    if (joint_frames) {
        for (uint32_t i = 0; i < p->joint_count; i++) {
            int32_t par = p->joints[i].parent;
            mareyi_ik_joint_frame(&p->joints[i], par < 0 ? &base : &joint_frames[par], q[i],
                                  &joint_frames[i]);
        }
        if (effector_frames)
            for (uint32_t e = 0; e < p->effector_count; e++)
                mareyi_ik_effector_frame(p, joint_frames, e, &effector_frames[e]);
        return;
    }
    if (!effector_frames) return;
    for (uint32_t e = 0; e < p->effector_count; e++) {
        /* Walk from the effector's joint to the base, then compose downwards. */
        marey_ik_frame f = p->effectors[e].offset;
        for (int32_t i = (int32_t)p->effectors[e].joint; i >= 0; i = p->joints[i].parent) {
            marey_ik_frame id = marey_ik_frame_identity(), local;
            mareyi_ik_joint_frame(&p->joints[i], &id, q[i], &local);
            f = marey_ik_frame_mul(local, f);
        }
        effector_frames[e] = marey_ik_frame_mul(base, f);
    }
}

double mareyi_ik_length_scale(const marey_ik_problem *p)
{
    if (p->length_scale > 0) return p->length_scale;
    double sum = 0;
    for (uint32_t i = 0; i < p->joint_count; i++) sum += mareyi_v3_norm(p->joints[i].origin.t);
    for (uint32_t e = 0; e < p->effector_count; e++) sum += mareyi_v3_norm(p->effectors[e].offset.t);
    return sum > 0 ? sum : 1.0;
}

marey_result marey_ik_problem_validate(const marey_ik_problem *p, marey_error *error)
{
    if (!p) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no problem");
    if (p->joint_count == 0 || !p->joints)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "the problem has no joints");
    if (p->effector_count == 0 || !p->effectors)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "the problem has no effectors");
    for (uint32_t i = 0; i < p->joint_count; i++) {
        const marey_ik_joint *j = &p->joints[i];
        if (j->parent < -1 || j->parent >= (int32_t)i)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "joint %u: parent %d does not come before it", i, j->parent);
        if (j->type != MAREY_IK_JOINT_REVOLUTE && j->type != MAREY_IK_JOINT_PRISMATIC)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "joint %u: unknown type %d", i,
                               (int)j->type);
        double n = mareyi_v3_norm(j->axis);
        if (!isfinite(n) || n < 1e-12)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "joint %u: zero axis", i);
        /* Revolute axes must be unit: Rodrigues' formula assumes it. 1e-6 allows float
         * round trips of normalised axes. */
        if (j->type == MAREY_IK_JOINT_REVOLUTE && fabs(n - 1.0) > 1e-6)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "joint %u: revolute axis has length %g, not 1", i, n);
        for (int k = 0; k < 12; k++) {
            double v = k < 9 ? j->origin.r[k] : j->origin.t[k - 9];
            if (!isfinite(v))
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "joint %u: non-finite origin", i);
        }
        if (j->bounded && !(j->lower <= j->upper))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "joint %u: lower limit %g above upper limit %g", i, j->lower,
                               j->upper);
    }
    for (uint32_t e = 0; e < p->effector_count; e++)
        if (p->effectors[e].joint >= p->joint_count)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "effector %u rides on joint %u of %u", e, p->effectors[e].joint,
                               p->joint_count);
    return MAREY_OK;
}

void marey_ik_problem_reset(marey_ik_problem *p)
{
    if (!p) return;
    if (p->memory) marey_free(&p->allocator, p->memory, p->memory_size);
    p->memory = NULL;
    p->memory_size = 0;
}

/* Writes the target's rows of the Jacobian (unweighted) for effector e. */
static uint32_t effector_rows(const marey_ik_problem *p, const marey_ik_frame *frames, uint32_t e,
                              marey_ik_target_type type, double *jac, uint32_t n)
{
    marey_ik_frame ef;
    mareyi_ik_effector_frame(p, frames, e, &ef);
    bool pos = type == MAREY_IK_TARGET_POSITION || type == MAREY_IK_TARGET_POSE;
    bool ori = type == MAREY_IK_TARGET_ORIENTATION || type == MAREY_IK_TARGET_POSE;
    uint32_t rows = (pos ? 3u : 0u) + (ori ? 3u : 0u);
    memset(jac, 0, sizeof(double) * rows * n);
    for (int32_t i = (int32_t)p->effectors[e].joint; i >= 0; i = p->joints[i].parent) {
        const marey_ik_joint *j = &p->joints[i];
        double z[3], lin[3];
        mareyi_m3_mul_v3(frames[i].r, j->axis, z);
        bool rev = j->type == MAREY_IK_JOINT_REVOLUTE;
        if (rev) {
            double d[3] = {ef.t[0] - frames[i].t[0], ef.t[1] - frames[i].t[1],
                           ef.t[2] - frames[i].t[2]};
            mareyi_v3_cross(z, d, lin);
        } else {
            memcpy(lin, z, sizeof lin);
        }
        uint32_t r = 0;
        if (pos)
            for (int k = 0; k < 3; k++) jac[(r + k) * n + i] = lin[k];
        if (pos) r += 3;
        if (ori)
            for (int k = 0; k < 3; k++) jac[(r + k) * n + i] = rev ? z[k] : 0.0;
    }
    return rows;
}

void marey_ik_jacobian(const marey_ik_problem *p, const marey_ik_target *targets, const double *q,
                       marey_ik_frame *frames, double *jac, uint32_t *rows)
{
    marey_ik_forward(p, q, frames, NULL);
    uint32_t m = 0;
    for (uint32_t e = 0; e < p->effector_count; e++) {
        if (targets[e].type == MAREY_IK_TARGET_NONE) continue;
        m += effector_rows(p, frames, e, targets[e].type, jac + (size_t)m * p->joint_count,
                           p->joint_count);
    }
    if (rows) *rows = m;
}

bool mareyi_ik_cholesky(double *a, uint32_t k)
{
    double dmax = 0;
    for (uint32_t i = 0; i < k; i++) dmax = fmax(dmax, a[i * k + i]);
    /* A pivot below 1e-14 of the largest diagonal entry means the matrix is singular to
     * double precision (≈ 100 ulps). */
    double floor_ = dmax * 1e-14;
    if (!(dmax > 0)) return false;
    for (uint32_t j = 0; j < k; j++) {
        double d = a[j * k + j];
        for (uint32_t s = 0; s < j; s++) d -= a[j * k + s] * a[j * k + s];
        if (!(d > floor_)) return false;
        d = sqrt(d);
        a[j * k + j] = d;
        double inv = 1.0 / d;
        for (uint32_t i = j + 1; i < k; i++) {
            double v = a[i * k + j];
            for (uint32_t s = 0; s < j; s++) v -= a[i * k + s] * a[j * k + s];
            a[i * k + j] = v * inv;
        }
    }
    return true;
}

void mareyi_ik_cholesky_solve(const double *l, uint32_t k, double *b)
{
    for (uint32_t i = 0; i < k; i++) {
        double v = b[i];
        for (uint32_t s = 0; s < i; s++) v -= l[i * k + s] * b[s];
        b[i] = v / l[i * k + i];
    }
    for (uint32_t i = k; i-- > 0;) {
        double v = b[i];
        for (uint32_t s = i + 1; s < k; s++) v -= l[s * k + i] * b[s];
        b[i] = v / l[i * k + i];
    }
}

marey_result marey_ik_pseudo_inverse(const double *J, uint32_t rows, uint32_t cols, double *pinv,
                                     double *scratch)
{
    if (!J || !pinv || !scratch || rows == 0 || cols == 0) return MAREY_ERROR_INVALID_ARGUMENT;
    bool right = rows < cols; /* more joints than constraints */
    uint32_t k = right ? rows : cols;
    double *g = scratch, *b = scratch + (size_t)k * k;
    /* g = J Jᵀ (k = rows) or Jᵀ J (k = cols). */
    for (uint32_t i = 0; i < k; i++)
        for (uint32_t j = 0; j <= i; j++) {
            double s = 0;
            if (right)
                for (uint32_t c = 0; c < cols; c++) s += J[i * cols + c] * J[j * cols + c];
            else
                for (uint32_t r = 0; r < rows; r++) s += J[r * cols + i] * J[r * cols + j];
            g[i * k + j] = g[j * k + i] = s;
        }
    if (!mareyi_ik_cholesky(g, k)) return MAREY_ERROR_INVALID_DATA;
    if (right) {
        /* J⁺ = Jᵀ (J Jᵀ)⁻¹: column r of (J Jᵀ)⁻¹ by a solve, then Jᵀ times it. */
        for (uint32_t r = 0; r < rows; r++) {
            for (uint32_t i = 0; i < k; i++) b[i] = i == r ? 1.0 : 0.0;
            mareyi_ik_cholesky_solve(g, k, b);
            for (uint32_t c = 0; c < cols; c++) {
                double s = 0;
                for (uint32_t i = 0; i < rows; i++) s += J[i * cols + c] * b[i];
                pinv[c * rows + r] = s;
            }
        }
    } else {
        /* J⁺ = (Jᵀ J)⁻¹ Jᵀ: each column of Jᵀ (a row of J) solved through Jᵀ J. */
        for (uint32_t r = 0; r < rows; r++) {
            for (uint32_t i = 0; i < k; i++) b[i] = J[r * cols + i];
            mareyi_ik_cholesky_solve(g, k, b);
            for (uint32_t c = 0; c < cols; c++) pinv[c * rows + r] = b[c];
        }
    }
    return MAREY_OK;
}

/* Position and orientation error of one effector frame against a target: the vectors
 * (target − current, and log(R_target R_currentᵀ) in base space). */
static void frame_error(const marey_ik_frame *ef, const marey_ik_target *t, double ep[3],
                        double eo[3])
{
    for (int k = 0; k < 3; k++) ep[k] = t->position[k] - ef->t[k];
    marey_ik_frame tf = marey_ik_frame_from_quat(t->rotation, NULL);
    double r[9];
    /* R_t R_eᵀ */
    for (int c = 0; c < 3; c++)
        for (int row = 0; row < 3; row++) {
            double s = 0;
            for (int k = 0; k < 3; k++) s += tf.r[k * 3 + row] * ef->r[k * 3 + c];
            r[c * 3 + row] = s;
        }
    mareyi_ik_rotation_log(r, eo);
}

void marey_ik_effector_error(const marey_ik_problem *p, const double *q, uint32_t e,
                             const marey_ik_target *t, marey_ik_frame *frames, double *pe,
                             double *oe)
{
    marey_ik_forward(p, q, frames, NULL);
    marey_ik_frame ef;
    mareyi_ik_effector_frame(p, frames, e, &ef);
    double ep[3], eo[3];
    frame_error(&ef, t, ep, eo);
    bool pos = t->type == MAREY_IK_TARGET_POSITION || t->type == MAREY_IK_TARGET_POSE;
    bool ori = t->type == MAREY_IK_TARGET_ORIENTATION || t->type == MAREY_IK_TARGET_POSE;
    if (pe) *pe = pos ? mareyi_v3_norm(ep) : 0.0;
    if (oe) *oe = ori ? mareyi_v3_norm(eo) : 0.0;
}

double mareyi_ik_evaluate(mareyi_ik_ctx *c, const double *q, double *max_p, double *max_o)
{
    const marey_ik_problem *p = c->problem;
    marey_ik_forward(p, q, c->frames, NULL);
    double sum = 0, mp = 0, mo = 0;
    uint32_t r = 0;
    for (uint32_t e = 0; e < p->effector_count; e++) {
        const marey_ik_target *t = &c->targets[e];
        if (t->type == MAREY_IK_TARGET_NONE) continue;
        marey_ik_frame ef;
        mareyi_ik_effector_frame(p, c->frames, e, &ef);
        double ep[3], eo[3];
        frame_error(&ef, t, ep, eo);
        double w = t->weight > 0 ? sqrt(t->weight) : 1.0;
        double ow = w * (t->orientation_weight > 0 ? t->orientation_weight : c->length_scale);
        if (t->type == MAREY_IK_TARGET_POSITION || t->type == MAREY_IK_TARGET_POSE) {
            for (int k = 0; k < 3; k++) c->err[r + k] = w * ep[k], c->row_w[r + k] = w;
            r += 3;
            mp = fmax(mp, mareyi_v3_norm(ep));
        }
        if (t->type == MAREY_IK_TARGET_ORIENTATION || t->type == MAREY_IK_TARGET_POSE) {
            for (int k = 0; k < 3; k++) c->err[r + k] = ow * eo[k], c->row_w[r + k] = ow;
            r += 3;
            mo = fmax(mo, mareyi_v3_norm(eo));
        }
    }
    for (uint32_t i = 0; i < r; i++) sum += c->err[i] * c->err[i];
    if (max_p) *max_p = mp;
    if (max_o) *max_o = mo;
    return 0.5 * sum;
}

void mareyi_ik_build_jacobian(mareyi_ik_ctx *c)
{
    const marey_ik_problem *p = c->problem;
    uint32_t n = c->n, r = 0;
    for (uint32_t e = 0; e < p->effector_count; e++) {
        if (c->targets[e].type == MAREY_IK_TARGET_NONE) continue;
        r += effector_rows(p, c->frames, e, c->targets[e].type, c->jac + (size_t)r * n, n);
    }
    for (uint32_t i = 0; i < r; i++)
        for (uint32_t j = 0; j < n; j++) c->jac[i * n + j] *= c->row_w[i];
}

bool marey_ik_within_limits(const marey_ik_problem *p, const double *q, double tol)
{
    for (uint32_t i = 0; i < p->joint_count; i++) {
        const marey_ik_joint *j = &p->joints[i];
        if (!isfinite(q[i])) return false;
        if (j->bounded && (q[i] < j->lower - tol || q[i] > j->upper + tol)) return false;
    }
    return true;
}

void marey_ik_clamp(const marey_ik_problem *p, double *q)
{
    for (uint32_t i = 0; i < p->joint_count; i++) {
        const marey_ik_joint *j = &p->joints[i];
        if (!isfinite(q[i])) q[i] = j->bounded ? 0.5 * (j->lower + j->upper) : 0.0;
        if (j->bounded) q[i] = q[i] < j->lower ? j->lower : (q[i] > j->upper ? j->upper : q[i]);
    }
}

void marey_ik_random_configuration(const marey_ik_problem *p, uint64_t *rng, double *q)
{
    double L = mareyi_ik_length_scale(p);
    for (uint32_t i = 0; i < p->joint_count; i++) {
        const marey_ik_joint *j = &p->joints[i];
        double u = mareyi_ik_rng_uniform(rng);
        if (j->bounded)
            q[i] = j->lower + (j->upper - j->lower) * u;
        else if (j->type == MAREY_IK_JOINT_REVOLUTE)
            q[i] = (2.0 * u - 1.0) * MAREY_PI;
        else
            q[i] = (2.0 * u - 1.0) * L;
    }
}

static const char *const solver_names[MAREY_IK_SOLVER_COUNT] = {"auto", "pinv", "dls",
                                                                "sdls", "ccd",  "fabrik"};

const char *marey_ik_solver_name(marey_ik_solver s)
{
    return (unsigned)s < MAREY_IK_SOLVER_COUNT ? solver_names[s] : NULL;
}

bool marey_ik_solver_parse(const char *name, marey_ik_solver *out)
{
    if (!name) return false;
    for (int i = 0; i < MAREY_IK_SOLVER_COUNT; i++)
        if (!strcmp(name, solver_names[i])) {
            if (out) *out = (marey_ik_solver)i;
            return true;
        }
    return false;
}
