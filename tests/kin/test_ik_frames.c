/* The IK building blocks that the solvers rest on: rigid frames (product, inverse, from a
 * quaternion, a TRS transform and URDF's xyz/rpy), limits (clamp, random configurations),
 * the geometric Jacobian against the analytic one of a planar arm and against finite
 * differences of marey_ik_forward, and placing a skeleton problem on a pose and writing
 * the solution back.
 *
 * Tolerances: frames are double; a few products of unit-size entries stay within 1e-12.
 * Finite differences with step h = 1e-6 have truncation error O(h) · |f''| ≈ 1e-6 for a
 * unit arm plus rounding 1e-16 / h = 1e-10: 1e-5. Skeleton poses are float: positions of
 * size ~1 after 3 products, 1e-5. */
#include "test_common.h"

#include "marey/kinematics.h"
#include "marey/skeleton.h"

#include <string.h>

static void apply(const marey_ik_frame *f, const double p[3], double out[3])
{
    for (int r = 0; r < 3; r++)
        out[r] = f->r[0 * 3 + r] * p[0] + f->r[1 * 3 + r] * p[1] + f->r[2 * 3 + r] * p[2] + f->t[r];
}

static void assert_frames_near(const marey_ik_frame *a, const marey_ik_frame *b, double tol)
{
    for (int i = 0; i < 9; i++) assert_near(a->r[i], b->r[i], tol);
    for (int i = 0; i < 3; i++) assert_near(a->t[i], b->t[i], tol);
}

/* Column-major 3x3 products for the independent references. */
static void m3_mul(const double *a, const double *b, double *out)
{
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 3; r++) {
            double s = 0;
            for (int k = 0; k < 3; k++) s += a[k * 3 + r] * b[c * 3 + k];
            out[c * 3 + r] = s;
        }
}

static void rot_axis(int axis, double angle, double *m)
{
    double c = cos(angle), s = sin(angle);
    memset(m, 0, 9 * sizeof *m);
    int i = (axis + 1) % 3, j = (axis + 2) % 3;
    m[axis * 3 + axis] = 1;
    m[i * 3 + i] = c, m[j * 3 + j] = c;
    m[i * 3 + j] = s;  /* column i, row j */
    m[j * 3 + i] = -s; /* column j, row i */
}

static marey_ik_frame some_frame(double angle, double tx)
{
    double axis[3] = {1, 2, 2}; /* |axis| = 3 */
    double s = sin(angle / 2) / 3;
    double q[4] = {axis[0] * s, axis[1] * s, axis[2] * s, cos(angle / 2)};
    double t[3] = {tx, -0.5, 2};
    return marey_ik_frame_from_quat(q, t);
}

static void test_frame_from_quat(void **state)
{
    (void)state;
    /* a quarter turn about z: x -> y, y -> -x */
    double q[4] = {0, 0, sin(MAREY_PI / 4), cos(MAREY_PI / 4)}, t[3] = {1, 2, 3};
    marey_ik_frame f = marey_ik_frame_from_quat(q, t);
    double ref[9];
    rot_axis(2, MAREY_PI / 2, ref);
    for (int i = 0; i < 9; i++) assert_near(f.r[i], ref[i], 1e-15);
    double p[3] = {1, 0, 0}, out[3];
    apply(&f, p, out);
    assert_near(out[0], 1, 1e-15);
    assert_near(out[1], 3, 1e-15);
    assert_near(out[2], 3, 1e-15);
    /* back to a quaternion: the same one (w >= 0), and -q gives it too */
    double back[4];
    marey_ik_frame_rotation_quat(&f, back);
    for (int k = 0; k < 4; k++) assert_near(back[k], q[k], 1e-12);
    double nq[4] = {-q[0], -q[1], -q[2], -q[3]};
    marey_ik_frame g = marey_ik_frame_from_quat(nq, t);
    assert_frames_near(&f, &g, 1e-15);
}

static void test_frame_mul_and_inverse(void **state)
{
    (void)state;
    marey_ik_frame a = some_frame(0.8, 1), b = some_frame(-2.1, 0.25);
    marey_ik_frame ab = marey_ik_frame_mul(a, b);
    /* a · b applies b first */
    double p[3] = {0.3, -1.2, 0.7}, pb[3], pab[3], direct[3];
    apply(&b, p, pb);
    apply(&a, pb, pab);
    apply(&ab, p, direct);
    for (int k = 0; k < 3; k++) assert_near(direct[k], pab[k], 1e-12);
    /* f · f⁻¹ = f⁻¹ · f = identity */
    marey_ik_frame id = marey_ik_frame_identity();
    marey_ik_frame ai = marey_ik_frame_inverse(a);
    marey_ik_frame x = marey_ik_frame_mul(a, ai), y = marey_ik_frame_mul(ai, a);
    assert_frames_near(&x, &id, 1e-12);
    assert_frames_near(&y, &id, 1e-12);
    /* (a b)⁻¹ = b⁻¹ a⁻¹ */
    marey_ik_frame abi = marey_ik_frame_inverse(ab);
    marey_ik_frame biai = marey_ik_frame_mul(marey_ik_frame_inverse(b), ai);
    assert_frames_near(&abi, &biai, 1e-12);
}

static void test_frame_from_transform_drops_scale(void **state)
{
    (void)state;
    marey_transform t = marey_transform_identity();
    t.rotation = marey_quat_from_axis_angle(marey_vec3_make(0, 1, 0), 0.5f);
    t.translation = marey_vec3_make(1, 2, 3);
    t.scale = marey_vec3_make(2, 3, 4);
    marey_ik_frame f = marey_ik_frame_from_transform(t);
    double ref[9];
    rot_axis(1, 0.5, ref);
    /* the float quaternion: 0.5 rad to ~1e-7 */
    for (int i = 0; i < 9; i++) assert_near(f.r[i], ref[i], 1e-6);
    assert_near(f.t[0], 1, 0);
    assert_near(f.t[1], 2, 0);
    assert_near(f.t[2], 3, 0);
}

/* URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll), built here from the three axis rotations. */
static void test_frame_from_xyz_rpy(void **state)
{
    (void)state;
    double xyz[3] = {0.1, -0.2, 0.3}, rpy[3] = {0.4, -0.7, 2.5};
    marey_ik_frame f = marey_ik_frame_from_xyz_rpy(xyz, rpy);
    double rx[9], ry[9], rz[9], zy[9], ref[9];
    rot_axis(0, rpy[0], rx);
    rot_axis(1, rpy[1], ry);
    rot_axis(2, rpy[2], rz);
    m3_mul(rz, ry, zy);
    m3_mul(zy, rx, ref);
    for (int i = 0; i < 9; i++) assert_near(f.r[i], ref[i], 1e-12);
    for (int k = 0; k < 3; k++) assert_near(f.t[k], xyz[k], 0);
    /* roll alone turns about x */
    double roll[3] = {MAREY_PI / 2, 0, 0}, zero[3] = {0, 0, 0}, p[3] = {0, 1, 0}, out[3];
    marey_ik_frame g = marey_ik_frame_from_xyz_rpy(zero, roll);
    apply(&g, p, out);
    assert_near(out[0], 0, 1e-15);
    assert_near(out[1], 0, 1e-15);
    assert_near(out[2], 1, 1e-15);
}

/* Three joints: bounded revolute [-1, 1], unbounded revolute, prismatic [0, 0.5], and an
 * unbounded prismatic one (within ±length_scale for random configurations). */
static marey_ik_joint joints[4];
static marey_ik_effector effector;
static marey_ik_problem limits_problem(void)
{
    memset(joints, 0, sizeof joints);
    for (int i = 0; i < 4; i++) {
        joints[i].parent = i - 1;
        joints[i].origin = marey_ik_frame_identity();
        joints[i].axis[2] = 1;
    }
    joints[0].bounded = true, joints[0].lower = -1, joints[0].upper = 1;
    joints[2].type = MAREY_IK_JOINT_PRISMATIC;
    joints[2].bounded = true, joints[2].lower = 0, joints[2].upper = 0.5;
    joints[3].type = MAREY_IK_JOINT_PRISMATIC;
    memset(&effector, 0, sizeof effector);
    effector.joint = 3;
    effector.offset = marey_ik_frame_identity();
    marey_ik_problem p;
    memset(&p, 0, sizeof p);
    p.joint_count = 4;
    p.joints = joints;
    p.effector_count = 1;
    p.effectors = &effector;
    p.length_scale = 2;
    return p;
}

static void test_clamp(void **state)
{
    (void)state;
    marey_ik_problem p = limits_problem();
    assert_int_equal(marey_ik_problem_validate(&p, NULL), MAREY_OK);
    double q[4] = {2, 10, -1, -7};
    marey_ik_clamp(&p, q);
    assert_near(q[0], 1, 0);
    assert_near(q[1], 10, 0); /* unbounded: untouched */
    assert_near(q[2], 0, 0);
    assert_near(q[3], -7, 0);
    double inside[4] = {-0.25, -3, 0.5, 1};
    double copy[4];
    memcpy(copy, inside, sizeof copy);
    marey_ik_clamp(&p, inside);
    assert_memory_equal(inside, copy, sizeof copy);
    assert_true(marey_ik_within_limits(&p, inside, 0));
}

/* Draws stay inside the limits, cover them (the mean of a uniform draw on [a, b] is
 * (a + b) / 2; 4000 draws put it within 4 sigma = 4 (b - a) / sqrt(12 · 4000) ≈ 0.018 (b - a)),
 * and one seed gives one sequence. */
static void test_random_configuration(void **state)
{
    (void)state;
    marey_ik_problem p = limits_problem();
    enum { N = 4000 };
    const double lo[4] = {-1, -MAREY_PI, 0, -2}, hi[4] = {1, MAREY_PI, 0.5, 2};
    double sum[4] = {0}, mn[4] = {1e9, 1e9, 1e9, 1e9}, mx[4] = {-1e9, -1e9, -1e9, -1e9};
    uint64_t rng = 12345;
    for (int n = 0; n < N; n++) {
        double q[4];
        uint64_t before = rng;
        marey_ik_random_configuration(&p, &rng, q);
        assert_true(rng != before);
        for (int j = 0; j < 4; j++) {
            assert_true(q[j] >= lo[j] && q[j] <= hi[j]);
            sum[j] += q[j];
            mn[j] = fmin(mn[j], q[j]);
            mx[j] = fmax(mx[j], q[j]);
        }
    }
    for (int j = 0; j < 4; j++) {
        double w = hi[j] - lo[j];
        assert_near(sum[j] / N, (lo[j] + hi[j]) / 2, 0.018 * w);
        assert_true(mn[j] < lo[j] + 0.01 * w); /* reaches both ends */
        assert_true(mx[j] > hi[j] - 0.01 * w);
    }
    uint64_t r1 = 99, r2 = 99;
    double a[4], b[4];
    marey_ik_random_configuration(&p, &r1, a);
    marey_ik_random_configuration(&p, &r2, b);
    assert_memory_equal(a, b, sizeof a);
}

/* A planar two-link arm (unit links, both joints about +Z): the effector at
 * p = (cos θ1 + cos θ12, sin θ1 + sin θ12, 0), so
 * ∂p/∂θ1 = (−sin θ1 − sin θ12, cos θ1 + cos θ12, 0), ∂p/∂θ2 = (−sin θ12, cos θ12, 0),
 * and both orientation columns are z. */
static void test_jacobian_planar_arm(void **state)
{
    (void)state;
    marey_ik_joint j[2];
    memset(j, 0, sizeof j);
    for (int i = 0; i < 2; i++) {
        j[i].parent = i - 1;
        j[i].origin = marey_ik_frame_identity();
        j[i].axis[2] = 1;
    }
    j[1].origin.t[0] = 1;
    marey_ik_effector e = {1, marey_ik_frame_identity()};
    e.offset.t[0] = 1;
    marey_ik_problem p;
    memset(&p, 0, sizeof p);
    p.joint_count = 2, p.joints = j, p.effector_count = 1, p.effectors = &e;
    assert_int_equal(marey_ik_problem_validate(&p, NULL), MAREY_OK);
    const double q[2] = {0.6, -1.1};
    double t1 = q[0], t12 = q[0] + q[1];
    marey_ik_target tg;
    memset(&tg, 0, sizeof tg);
    tg.type = MAREY_IK_TARGET_POSE;
    marey_ik_frame frames[2];
    double jac[12];
    uint32_t rows = 0;
    marey_ik_jacobian(&p, &tg, q, frames, jac, &rows);
    assert_int_equal(rows, 6);
    const double want[6][2] = {{-sin(t1) - sin(t12), -sin(t12)}, {cos(t1) + cos(t12), cos(t12)},
                               {0, 0}, {0, 0}, {0, 0}, {1, 1}};
    for (int r = 0; r < 6; r++)
        for (int c = 0; c < 2; c++) assert_near(jac[r * 2 + c], want[r][c], 1e-12);
    /* position only: the first three rows; none: no rows */
    tg.type = MAREY_IK_TARGET_POSITION;
    marey_ik_jacobian(&p, &tg, q, frames, jac, &rows);
    assert_int_equal(rows, 3);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 2; c++) assert_near(jac[r * 2 + c], want[r][c], 1e-12);
    tg.type = MAREY_IK_TARGET_ORIENTATION;
    marey_ik_jacobian(&p, &tg, q, frames, jac, &rows);
    assert_int_equal(rows, 3);
    for (int c = 0; c < 2; c++) assert_near(jac[2 * 2 + c], 1, 0);
    tg.type = MAREY_IK_TARGET_NONE;
    marey_ik_jacobian(&p, &tg, q, frames, jac, &rows);
    assert_int_equal(rows, 0);
}

/* A spatial chain with revolute joints about different axes and a prismatic one: the
 * position rows are the derivatives of the effector's position (central differences of
 * marey_ik_forward). */
static void test_jacobian_matches_finite_differences(void **state)
{
    (void)state;
    marey_ik_joint j[4];
    memset(j, 0, sizeof j);
    const double axes[4][3] = {{0, 0, 1}, {0, 1, 0}, {1, 0, 0}, {0.6, 0, 0.8}};
    for (int i = 0; i < 4; i++) {
        j[i].parent = i - 1;
        j[i].origin = some_frame(0.3 * i, 0.2 * i);
        memcpy(j[i].axis, axes[i], sizeof j[i].axis);
    }
    j[2].type = MAREY_IK_JOINT_PRISMATIC;
    marey_ik_effector e = {3, some_frame(1.0, 0.4)};
    marey_ik_problem p;
    memset(&p, 0, sizeof p);
    p.joint_count = 4, p.joints = j, p.effector_count = 1, p.effectors = &e;
    assert_int_equal(marey_ik_problem_validate(&p, NULL), MAREY_OK);
    double q[4] = {0.4, -0.9, 0.3, 1.7};
    marey_ik_target tg;
    memset(&tg, 0, sizeof tg);
    tg.type = MAREY_IK_TARGET_POSITION;
    marey_ik_frame frames[4];
    double jac[12];
    uint32_t rows;
    marey_ik_jacobian(&p, &tg, q, frames, jac, &rows);
    assert_int_equal(rows, 3);
    const double h = 1e-6;
    for (int c = 0; c < 4; c++) {
        double qp[4], qm[4];
        memcpy(qp, q, sizeof qp);
        memcpy(qm, q, sizeof qm);
        qp[c] += h;
        qm[c] -= h;
        marey_ik_frame ep, em;
        marey_ik_forward(&p, qp, NULL, &ep);
        marey_ik_forward(&p, qm, NULL, &em);
        for (int r = 0; r < 3; r++) assert_near(jac[r * 4 + c], (ep.t[r] - em.t[r]) / (2 * h), 1e-5);
    }
}

/* A three-joint skeleton chain: set_pose places the problem on a pose (the effector's
 * frame is then the pose's model frame of the end joint, the base the root's parent),
 * and write_pose puts q back into the pose's joints, leaving the others alone. */
static void test_set_pose_and_write_pose(void **state)
{
    (void)state;
    enum { NJ = 4 };
    const int32_t parents[NJ] = {-1, 0, 1, 1};
    marey_transform rest[NJ];
    for (int i = 0; i < NJ; i++) rest[i] = marey_transform_identity();
    rest[1].translation = marey_vec3_make(0, 1, 0);
    rest[2].translation = marey_vec3_make(0, 0.8f, 0);
    rest[3].translation = marey_vec3_make(0.3f, 0, 0);
    marey_skeleton s;
    memset(&s, 0, sizeof s);
    s.joint_count = NJ;
    s.parents = (int32_t *)parents;
    s.rest = rest;
    marey_ik_problem p;
    const uint32_t ends[1] = {2};
    assert_int_equal(marey_ik_problem_from_skeleton(&s, 1, ends, 1, NULL, NULL, &p, NULL), MAREY_OK);
    /* the root is joint 1: its parent (joint 0) turned and moved in the pose */
    marey_transform pose[NJ];
    memcpy(pose, rest, sizeof pose);
    pose[0].translation = marey_vec3_make(2, 0, 0);
    pose[0].rotation = marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 0.5f);
    pose[1].rotation = marey_euler_to_quat(marey_vec3_make(0.3f, -0.2f, 0.6f), MAREY_EULER_XYZ);
    pose[2].rotation = marey_euler_to_quat(marey_vec3_make(-0.4f, 0.1f, 0.2f), MAREY_EULER_XYZ);
    double q[16];
    assert_true(p.joint_count <= 16);
    marey_ik_problem_set_pose(&p, &s, pose, NULL, q);
    /* the effector where the pose puts joint 2 */
    marey_transform model[NJ];
    for (int i = 0; i < NJ; i++)
        model[i] = parents[i] < 0 ? pose[i] : marey_transform_mul(model[parents[i]], pose[i]);
    marey_ik_frame ef;
    marey_ik_forward(&p, q, NULL, &ef);
    assert_near(ef.t[0], model[2].translation.x, 1e-5);
    assert_near(ef.t[1], model[2].translation.y, 1e-5);
    assert_near(ef.t[2], model[2].translation.z, 1e-5);
    marey_ik_frame want = marey_ik_frame_from_transform(model[2]);
    for (int i = 0; i < 9; i++) assert_near(ef.r[i], want.r[i], 1e-5);
    /* writing q back into the rest pose gives the pose's rotations on the chain only */
    marey_transform out[NJ];
    memcpy(out, rest, sizeof out);
    marey_ik_problem_write_pose(&p, &s, q, out);
    for (int i = 1; i <= 2; i++) {
        float d = fabsf(marey_quat_dot(out[i].rotation, pose[i].rotation));
        assert_near(d, 1, 1e-5);
        assert_near(out[i].translation.y, pose[i].translation.y, 1e-6);
    }
    assert_memory_equal(&out[0], &rest[0], sizeof out[0]); /* not in the problem */
    assert_memory_equal(&out[3], &rest[3], sizeof out[3]);
    /* a changed q moves the written pose the same way FK of the problem moves */
    for (uint32_t k = 0; k < p.joint_count; k++) q[k] += 0.1 * (k + 1);
    marey_ik_problem_write_pose(&p, &s, q, out);
    marey_ik_forward(&p, q, NULL, &ef);
    out[0] = pose[0];
    for (int i = 0; i < NJ; i++)
        model[i] = parents[i] < 0 ? out[i] : marey_transform_mul(model[parents[i]], out[i]);
    assert_near(ef.t[0], model[2].translation.x, 1e-5);
    assert_near(ef.t[1], model[2].translation.y, 1e-5);
    assert_near(ef.t[2], model[2].translation.z, 1e-5);
    marey_ik_problem_reset(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_from_quat),
        cmocka_unit_test(test_frame_mul_and_inverse),
        cmocka_unit_test(test_frame_from_transform_drops_scale),
        cmocka_unit_test(test_frame_from_xyz_rpy),
        cmocka_unit_test(test_clamp),
        cmocka_unit_test(test_random_configuration),
        cmocka_unit_test(test_jacobian_planar_arm),
        cmocka_unit_test(test_jacobian_matches_finite_differences),
        cmocka_unit_test(test_set_pose_and_write_pose),
    };
    return marey_test_run(tests, NULL, NULL);
}
