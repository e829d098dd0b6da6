/* Inverse kinematics: the solvers on small problems with known answers. */
#include "test_common.h"

#include "marey/kinematics.h"

#include <stdlib.h>
#include <string.h>

/* A planar chain in the XY plane: revolute joints about z, link lengths along x. */
static marey_ik_joint joints_buf[8];
static marey_ik_effector eff_buf[4];

static marey_ik_problem planar(uint32_t n, const double *lengths)
{
    marey_ik_problem p;
    memset(&p, 0, sizeof p);
    memset(joints_buf, 0, sizeof joints_buf);
    for (uint32_t i = 0; i < n; i++) {
        joints_buf[i].type = MAREY_IK_JOINT_REVOLUTE;
        joints_buf[i].parent = (int32_t)i - 1;
        joints_buf[i].origin = marey_ik_frame_identity();
        if (i > 0) joints_buf[i].origin.t[0] = lengths[i - 1];
        joints_buf[i].axis[2] = 1;
    }
    eff_buf[0].joint = n - 1;
    eff_buf[0].offset = marey_ik_frame_identity();
    eff_buf[0].offset.t[0] = lengths[n - 1];
    p.joint_count = n;
    p.joints = joints_buf;
    p.effector_count = 1;
    p.effectors = eff_buf;
    return p;
}

static void *workspace(const marey_ik_problem *p, size_t *size)
{
    *size = marey_ik_workspace_size(p, NULL);
    void *w = malloc(*size);
    assert_non_null(w);
    return w;
}

static marey_ik_target position_target(double x, double y, double z)
{
    marey_ik_target t;
    memset(&t, 0, sizeof t);
    t.type = MAREY_IK_TARGET_POSITION;
    t.position[0] = x, t.position[1] = y, t.position[2] = z;
    t.rotation[3] = 1;
    return t;
}

static void effector_position(const marey_ik_problem *p, const double *q, double out[3])
{
    marey_ik_frame f;
    marey_ik_forward(p, q, NULL, &f);
    memcpy(out, f.t, sizeof f.t);
}

/* The two-link arm: θ2 = ±acos((x² + y² − l1² − l2²) / (2 l1 l2)),
 * θ1 = atan2(y, x) − atan2(l2 sin θ2, l1 + l2 cos θ2). */
static void test_planar_two_link_analytic(void **state)
{
    (void)state;
    const double L[2] = {1.0, 0.8};
    marey_ik_problem p = planar(2, L);
    size_t ws;
    void *w = workspace(&p, &ws);
    const double targets[4][2] = {{1.2, 0.7}, {-0.5, 1.1}, {0.3, -1.4}, {1.7, 0.1}};
    for (int s = MAREY_IK_SOLVER_PINV; s <= MAREY_IK_SOLVER_CCD; s++) {
        for (int k = 0; k < 4; k++) {
            double x = targets[k][0], y = targets[k][1];
            marey_ik_target t = position_target(x, y, 0);
            double q[2] = {0.3, 0.6}; /* the elbow-positive branch */
            marey_ik_options o = {0};
            o.solver = (marey_ik_solver)s;
            o.tolerance_position = 1e-9;
            o.max_iterations = 2000;
            marey_ik_report rep;
            marey_result r = marey_ik_solve(&p, &t, &o, q, w, ws, &rep, NULL);
            assert_int_equal(r, MAREY_OK);
            double c2 = (x * x + y * y - L[0] * L[0] - L[1] * L[1]) / (2 * L[0] * L[1]);
            double t2 = acos(c2) * (sin(q[1]) >= 0 ? 1 : -1);
            double t1 = atan2(y, x) - atan2(L[1] * sin(t2), L[0] + L[1] * cos(t2));
            /* 1e-6: a 1e-9 position error near the workspace edge (target 3) maps to
             * angle errors amplified by 1/sin θ2. */
            assert_near(remainder(q[0] - t1, 2 * MAREY_PI), 0, 1e-6);
            assert_near(remainder(q[1] - t2, 2 * MAREY_PI), 0, 1e-6);
        }
    }
    free(w);
}

static void fill_matrix(double *m, uint32_t n, uint64_t seed)
{
    for (uint32_t i = 0; i < n; i++) {
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        m[i] = (double)(seed >> 11) / 9007199254740992.0 * 2 - 1;
    }
}

static void matmul(const double *a, const double *b, uint32_t r, uint32_t k, uint32_t c, double *o)
{
    for (uint32_t i = 0; i < r; i++)
        for (uint32_t j = 0; j < c; j++) {
            double s = 0;
            for (uint32_t x = 0; x < k; x++) s += a[i * k + x] * b[x * c + j];
            o[i * c + j] = s;
        }
}

/* Right inverse (3 × 5: more joints than constraints): J J⁺ = I; left inverse (5 × 3):
 * J⁺ J = I; both: J J⁺ J = J. */
static void test_pseudo_inverse_formulas(void **state)
{
    (void)state;
    double J[15], P[15], JP[25], PJ[25], JPJ[15], scratch[64];
    const uint32_t shapes[3][2] = {{3, 5}, {5, 3}, {3, 3}};
    for (int s = 0; s < 3; s++) {
        uint32_t r = shapes[s][0], c = shapes[s][1];
        fill_matrix(J, r * c, 7 + (uint64_t)s);
        assert_int_equal(marey_ik_pseudo_inverse(J, r, c, P, scratch), MAREY_OK);
        matmul(J, P, r, c, r, JP);
        matmul(P, J, c, r, c, PJ);
        matmul(JP, J, r, r, c, JPJ);
        for (uint32_t i = 0; i < r * c; i++) assert_near(JPJ[i], J[i], 1e-12);
        if (r <= c)
            for (uint32_t i = 0; i < r; i++)
                for (uint32_t j = 0; j < r; j++) assert_near(JP[i * r + j], i == j, 1e-12);
        if (r >= c)
            for (uint32_t i = 0; i < c; i++)
                for (uint32_t j = 0; j < c; j++) assert_near(PJ[i * c + j], i == j, 1e-12);
    }
    /* Rank-deficient: two equal rows. */
    fill_matrix(J, 15, 3);
    memcpy(&J[5], &J[0], 5 * sizeof(double));
    assert_int_equal(marey_ik_pseudo_inverse(J, 3, 5, P, scratch), MAREY_ERROR_INVALID_DATA);
}

/* A three-link arm whose middle joint may bend only up to 0.3 rad. From the straight
 * seed the unconstrained solvers bend it past 0.3; with the limit they must stop it there
 * and still reach the target with the other joints. */
static void test_joint_limit_saturates(void **state)
{
    (void)state;
    const double L[3] = {1.0, 1.0, 1.0};
    marey_ik_problem p = planar(3, L);
    size_t ws;
    void *w = workspace(&p, &ws);
    double goal[3] = {0.2, 0.3, 1.4}, tp[3];
    effector_position(&p, goal, tp);
    marey_ik_target t = position_target(tp[0], tp[1], 0);
    for (int s = MAREY_IK_SOLVER_PINV; s <= MAREY_IK_SOLVER_SDLS; s++) {
        marey_ik_options o = {0};
        o.solver = (marey_ik_solver)s;
        o.max_iterations = 500;
        double q[3] = {0, 0.05, 0.05};
        joints_buf[1].bounded = false;
        assert_int_equal(marey_ik_solve(&p, &t, &o, q, w, ws, NULL, NULL), MAREY_OK);
        assert_true(q[1] > 0.3); /* the limit matters for this seed */
        joints_buf[1].bounded = true;
        joints_buf[1].lower = -0.3, joints_buf[1].upper = 0.3;
        double q2[3] = {0, 0.05, 0.05};
        marey_ik_report rep;
        assert_int_equal(marey_ik_solve(&p, &t, &o, q2, w, ws, &rep, NULL), MAREY_OK);
        assert_true(q2[1] <= 0.3 && q2[1] >= -0.3);
        assert_true(rep.within_limits);
        double ep[3];
        effector_position(&p, q2, ep);
        assert_near(ep[0], tp[0], 1e-6);
        assert_near(ep[1], tp[1], 1e-6);
    }
    joints_buf[1].bounded = false;
    free(w);
}

static void test_unreachable_returns_nearest(void **state)
{
    (void)state;
    const double L[2] = {1.0, 0.8};
    marey_ik_problem p = planar(2, L);
    size_t ws;
    void *w = workspace(&p, &ws);
    marey_ik_target t = position_target(3.0, 4.0, 0); /* 5 away, reach 1.8 */
    for (int s = MAREY_IK_SOLVER_AUTO; s <= MAREY_IK_SOLVER_FABRIK; s++) {
        double q[2] = {0.4, 0.9};
        marey_ik_options o = {0};
        o.solver = (marey_ik_solver)s;
        o.restarts = 3;
        o.max_iterations = 500;
        marey_ik_report rep;
        marey_error err = {0};
        marey_result r = marey_ik_solve(&p, &t, &o, q, w, ws, &rep, &err);
        if (s == MAREY_IK_SOLVER_PINV) {
            /* The plain pseudo-inverse crawls towards the stretched pose (its step along
             * the arm blows up near the singularity; the cap and halving hold it) and may
             * run out of iterations first: either failure status is honest. */
            assert_true(r == MAREY_ERROR_UNREACHABLE || r == MAREY_ERROR_NOT_CONVERGED);
        } else {
            assert_int_equal(r, MAREY_ERROR_UNREACHABLE);
            assert_int_equal(err.result, MAREY_ERROR_UNREACHABLE);
        }
        /* The closest pose: stretched straight at the target, 5 − 1.8 away (1e-2 for the
         * crawling pseudo-inverse). */
        double tol = s == MAREY_IK_SOLVER_PINV ? 1e-2 : 1e-5;
        assert_near(rep.position_error, 5.0 - 1.8, tol);
        double ep[3];
        effector_position(&p, q, ep);
        assert_near(ep[0], 1.8 * 0.6, 20 * tol);
        assert_near(ep[1], 1.8 * 0.8, 20 * tol);
    }
    free(w);
}

/* The arm stretched straight is singular: J Jᵀ loses rank along the arm. The steps must
 * stay finite and within the step cap, and the solvers still get there. */
static void test_singular_stretched(void **state)
{
    (void)state;
    const double L[2] = {1.0, 1.0};
    marey_ik_problem p = planar(2, L);
    size_t ws;
    void *w = workspace(&p, &ws);
    const double tg[2][2] = {{1.5, 0.05}, {1.5, 0.0}};
    for (int k = 0; k < 2; k++) {
        marey_ik_target t = position_target(tg[k][0], tg[k][1], 0);
        for (int s = MAREY_IK_SOLVER_PINV; s <= MAREY_IK_SOLVER_SDLS; s++) {
            marey_ik_options o = {0};
            o.solver = (marey_ik_solver)s;
            o.max_iterations = 1;
            o.max_step = 0.4;
            double q[2] = {0, 0};
            marey_ik_solve(&p, &t, &o, q, w, ws, NULL, NULL);
            assert_true(isfinite(q[0]) && isfinite(q[1]));
            assert_true(fabs(q[0]) <= 0.4 + 1e-12 && fabs(q[1]) <= 0.4 + 1e-12);
            /* A full solve: finite whatever happens; with restarts it converges. */
            o.max_iterations = 200;
            o.restarts = 8;
            q[0] = q[1] = 0;
            marey_result r = marey_ik_solve(&p, &t, &o, q, w, ws, NULL, NULL);
            assert_true(isfinite(q[0]) && isfinite(q[1]));
            assert_int_equal(r, MAREY_OK);
        }
    }
    free(w);
}

static void test_ccd_and_fabrik_with_limits(void **state)
{
    (void)state;
    const double L[4] = {0.5, 0.5, 0.5, 0.5};
    marey_ik_problem p = planar(4, L);
    for (int i = 0; i < 4; i++) {
        joints_buf[i].bounded = true;
        joints_buf[i].lower = -1.0, joints_buf[i].upper = 1.0;
    }
    size_t ws;
    void *w = workspace(&p, &ws);
    double goal[4] = {0.5, 0.8, -0.4, 0.9}, tp[3];
    effector_position(&p, goal, tp);
    marey_ik_target t = position_target(tp[0], tp[1], 0);
    for (int s = MAREY_IK_SOLVER_CCD; s <= MAREY_IK_SOLVER_FABRIK; s++) {
        double q[4] = {0, 0, 0, 0};
        marey_ik_options o = {0};
        o.solver = (marey_ik_solver)s;
        o.max_iterations = 5000;
        o.tolerance_position = 1e-5;
        marey_ik_report rep;
        assert_int_equal(marey_ik_solve(&p, &t, &o, q, w, ws, &rep, NULL), MAREY_OK);
        assert_true(marey_ik_within_limits(&p, q, 0));
        assert_true(rep.position_error <= 1e-5);
    }
    /* Tight limits the target needs to exceed: CCD stays within them. */
    for (int i = 0; i < 4; i++) joints_buf[i].lower = -0.2, joints_buf[i].upper = 0.2;
    marey_ik_target far = position_target(-1.0, 0.5, 0);
    double q[4] = {0, 0, 0, 0};
    marey_ik_options o = {0};
    o.solver = MAREY_IK_SOLVER_CCD;
    marey_result r = marey_ik_solve(&p, &far, &o, q, w, ws, NULL, NULL);
    assert_true(r != MAREY_OK);
    assert_true(marey_ik_within_limits(&p, q, 0));
    free(w);
}

/* FABRIK cones on a 3D chain of ball joints (three revolute axes at each point). */
static void test_fabrik_cones(void **state)
{
    (void)state;
    static marey_ik_joint js[12];
    memset(js, 0, sizeof js);
    for (int i = 0; i < 12; i++) {
        js[i].type = MAREY_IK_JOINT_REVOLUTE;
        js[i].parent = i - 1;
        js[i].origin = marey_ik_frame_identity();
        if (i % 3 == 0 && i > 0) js[i].origin.t[1] = 0.5;
        js[i].axis[i % 3] = 1;
    }
    marey_ik_effector e = {11, marey_ik_frame_identity()};
    e.offset.t[1] = 0.5;
    marey_ik_problem p = {0};
    p.joint_count = 12, p.joints = js, p.effector_count = 1, p.effectors = &e;
    size_t ws;
    void *w = workspace(&p, &ws);
    double cones[12] = {0};
    for (int i = 3; i < 12; i += 3) cones[i] = 0.6;
    marey_ik_target t = position_target(1.1, 1.2, 0.8);
    double q[12] = {0};
    marey_ik_options o = {0};
    o.solver = MAREY_IK_SOLVER_FABRIK;
    o.cone_limits = cones;
    o.max_iterations = 500;
    o.tolerance_position = 1e-5;
    marey_ik_report rep;
    marey_ik_solve(&p, &t, &o, q, w, ws, &rep, NULL);
    /* Check the bends after one FABRIK pass-and-map: each bone within 0.6 rad (+ what
     * the mapping back to joint values leaves: 0.05) of the one before. */
    marey_ik_frame f[12], ef;
    marey_ik_forward(&p, q, f, &ef);
    double pts[5][3];
    for (int g = 0; g < 4; g++) memcpy(pts[g], f[g * 3].t, sizeof pts[g]);
    memcpy(pts[4], ef.t, sizeof pts[4]);
    for (int g = 1; g < 4; g++) {
        double a[3], b[3];
        for (int k = 0; k < 3; k++) a[k] = pts[g][k] - pts[g - 1][k], b[k] = pts[g + 1][k] - pts[g][k];
        double c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) /
                   sqrt((a[0] * a[0] + a[1] * a[1] + a[2] * a[2]) * (b[0] * b[0] + b[1] * b[1] + b[2] * b[2]));
        assert_true(acos(fmin(1.0, c)) <= 0.6 + 0.05);
    }
    assert_true(rep.position_error < 1e-3);
    /* Orientation targets are not FABRIK's: a clear refusal. */
    t.type = MAREY_IK_TARGET_POSE;
    assert_int_equal(marey_ik_solve(&p, &t, &o, q, w, ws, NULL, NULL), MAREY_ERROR_UNSUPPORTED);
    free(w);
}

/* Pose targets and orientation-only targets on a 6-joint spatial arm; determinism. */
static void test_pose_and_orientation_targets(void **state)
{
    (void)state;
    static marey_ik_joint js[6];
    memset(js, 0, sizeof js);
    const int axes[6] = {2, 1, 1, 0, 1, 0};
    for (int i = 0; i < 6; i++) {
        js[i].type = MAREY_IK_JOINT_REVOLUTE;
        js[i].parent = i - 1;
        js[i].origin = marey_ik_frame_identity();
        js[i].origin.t[2] = i == 1 || i == 2 ? 0.4 : 0.1;
        js[i].axis[axes[i]] = 1;
    }
    marey_ik_effector e = {5, marey_ik_frame_identity()};
    e.offset.t[2] = 0.1;
    marey_ik_problem p = {0};
    p.joint_count = 6, p.joints = js, p.effector_count = 1, p.effectors = &e;
    size_t ws;
    void *w = workspace(&p, &ws);
    double goal[6] = {0.3, -0.5, 1.0, 0.4, -0.6, 0.2};
    marey_ik_frame ef;
    marey_ik_forward(&p, goal, NULL, &ef);
    marey_ik_target t = {0};
    t.type = MAREY_IK_TARGET_POSE;
    memcpy(t.position, ef.t, sizeof t.position);
    marey_ik_frame_rotation_quat(&ef, t.rotation);
    double q[6] = {0}, q2[6] = {0};
    marey_ik_report rep;
    assert_int_equal(marey_ik_solve(&p, &t, NULL, q, w, ws, &rep, NULL), MAREY_OK);
    assert_true(rep.position_error <= 1e-6 && rep.orientation_error <= 1e-6);
    assert_int_equal(marey_ik_solve(&p, &t, NULL, q2, w, ws, NULL, NULL), MAREY_OK);
    assert_memory_equal(q, q2, sizeof q); /* deterministic */
    t.type = MAREY_IK_TARGET_ORIENTATION;
    memset(q, 0, sizeof q);
    assert_int_equal(marey_ik_solve(&p, &t, NULL, q, w, ws, &rep, NULL), MAREY_OK);
    double pe, oe;
    marey_ik_frame fr[6];
    marey_ik_effector_error(&p, q, 0, &t, fr, &pe, &oe);
    assert_true(oe <= 1e-6);
    assert_near(pe, 0, 0);
    free(w);
}

/* The null-space pull keeps a redundant arm near its rest posture. */
static void test_nullspace_pull(void **state)
{
    (void)state;
    const double L[4] = {0.5, 0.5, 0.5, 0.5};
    marey_ik_problem p = planar(4, L);
    size_t ws;
    void *w = workspace(&p, &ws);
    marey_ik_target t = position_target(1.2, 0.9, 0);
    double rest[4] = {1.2, -0.5, -0.4, 0.2};
    double dist[2];
    for (int k = 0; k < 2; k++) {
        double q[4] = {0.2, 0.3, 0.3, 0.3};
        marey_ik_options o = {0};
        o.solver = MAREY_IK_SOLVER_DLS;
        o.max_iterations = 400;
        o.tolerance_position = 1e-8;
        o.nullspace_gain = k ? 0.5 : 0;
        o.rest = rest;
        marey_ik_report rep;
        marey_result r = marey_ik_solve(&p, &t, &o, q, w, ws, &rep, NULL);
        assert_int_equal(r, MAREY_OK);
        dist[k] = 0;
        for (int i = 0; i < 4; i++) dist[k] += (q[i] - rest[i]) * (q[i] - rest[i]);
    }
    assert_true(dist[1] < 0.7 * dist[0]);
    free(w);
}

static void test_validation(void **state)
{
    (void)state;
    const double L[2] = {1.0, 1.0};
    marey_ik_problem p = planar(2, L);
    marey_error err = {0};
    assert_int_equal(marey_ik_problem_validate(&p, &err), MAREY_OK);
    joints_buf[1].parent = 1;
    assert_int_equal(marey_ik_problem_validate(&p, &err), MAREY_ERROR_INVALID_DATA);
    joints_buf[1].parent = 0;
    joints_buf[1].axis[2] = 0;
    assert_int_equal(marey_ik_problem_validate(&p, &err), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(err.message, "zero axis"));
    joints_buf[1].axis[2] = 1;
    joints_buf[1].bounded = true, joints_buf[1].lower = 1, joints_buf[1].upper = 0;
    assert_int_equal(marey_ik_problem_validate(&p, &err), MAREY_ERROR_INVALID_DATA);
    joints_buf[1].bounded = false;
    eff_buf[0].joint = 5;
    assert_int_equal(marey_ik_problem_validate(&p, &err), MAREY_ERROR_INVALID_DATA);
    eff_buf[0].joint = 1;
    size_t ws = marey_ik_workspace_size(&p, NULL);
    void *w = malloc(ws);
    marey_ik_target t = position_target(1, 1, 0);
    double q[2] = {0, 0};
    assert_int_equal(marey_ik_solve(&p, &t, NULL, q, w, ws - 64, NULL, &err),
                     MAREY_ERROR_BUFFER_TOO_SMALL);
    t.type = MAREY_IK_TARGET_POSE;
    t.rotation[3] = 2; /* not unit */
    assert_int_equal(marey_ik_solve(&p, &t, NULL, q, w, ws, NULL, &err), MAREY_ERROR_INVALID_ARGUMENT);
    marey_ik_solver s;
    assert_true(marey_ik_solver_parse("sdls", &s) && s == MAREY_IK_SOLVER_SDLS);
    assert_false(marey_ik_solver_parse("newton", &s));
    assert_string_equal(marey_ik_solver_name(MAREY_IK_SOLVER_FABRIK), "fabrik");
    free(w);
}

static void test_prismatic(void **state)
{
    (void)state;
    /* A slide along x, then a turn about z, then a 1 m arm. */
    marey_ik_joint js[2];
    memset(js, 0, sizeof js);
    js[0].type = MAREY_IK_JOINT_PRISMATIC, js[0].parent = -1, js[0].origin = marey_ik_frame_identity();
    js[0].axis[0] = 1, js[0].bounded = true, js[0].lower = -0.5, js[0].upper = 2;
    js[1].type = MAREY_IK_JOINT_REVOLUTE, js[1].parent = 0, js[1].origin = marey_ik_frame_identity();
    js[1].axis[2] = 1;
    marey_ik_effector e = {1, marey_ik_frame_identity()};
    e.offset.t[0] = 1;
    marey_ik_problem p = {0};
    p.joint_count = 2, p.joints = js, p.effector_count = 1, p.effectors = &e;
    size_t ws;
    void *w = workspace(&p, &ws);
    marey_ik_target t = position_target(2.0, 0.6, 0);
    for (int s = MAREY_IK_SOLVER_AUTO; s <= MAREY_IK_SOLVER_CCD; s++) {
        double q[2] = {0, 0};
        marey_ik_options o = {0};
        o.solver = (marey_ik_solver)s;
        o.max_iterations = 1000;
        assert_int_equal(marey_ik_solve(&p, &t, &o, q, w, ws, NULL, NULL), MAREY_OK);
        double ep[3];
        effector_position(&p, q, ep);
        assert_near(ep[0], 2.0, 1e-6);
        assert_near(ep[1], 0.6, 1e-6);
    }
    free(w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_planar_two_link_analytic),
        cmocka_unit_test(test_pseudo_inverse_formulas),
        cmocka_unit_test(test_joint_limit_saturates),
        cmocka_unit_test(test_unreachable_returns_nearest),
        cmocka_unit_test(test_singular_stretched),
        cmocka_unit_test(test_ccd_and_fabrik_with_limits),
        cmocka_unit_test(test_fabrik_cones),
        cmocka_unit_test(test_pose_and_orientation_targets),
        cmocka_unit_test(test_nullspace_pull),
        cmocka_unit_test(test_validation),
        cmocka_unit_test(test_prismatic),
    };
    return marey_test_run(tests, NULL, NULL);
}
