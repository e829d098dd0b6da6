/* IK on real arms (../shared/robots): URDF kinematics against the published limits and
 * zero pose, and the random-target benchmark at a small N (timing lives in bench/). */
#include "test_common.h"

#include "marey/urdf.h"

#include <string.h>

typedef struct robot_case {
    const char *file, *base, *tip;
    uint32_t dof;
    double lower0, upper0; /* the first joint's limits as urdfdom reads them */
} robot_case;

static const robot_case robots[3] = {
    {"robots/panda_arm.urdf", "panda_link0", "panda_link8", 7, -2.8973, 2.8973},
    {"robots/ur5.urdf", "base_link", "tool0", 6, -6.283185307179586, 6.283185307179586},
    {"robots/iiwa14.urdf", "base", "iiwa_link_ee", 7, -2.96705972839, 2.96705972839},
};

static void load_problem(const robot_case *rc, marey_urdf **robot, marey_ik_problem *p)
{
    const char *path;
    MAREY_REQUIRE_SHARED(rc->file, path);
    marey_error err = {0};
    char msg[1024];
    if (marey_urdf_load_file(path, NULL, robot, &err) != MAREY_OK)
        fail_msg("%s", marey_error_format(&err, msg, sizeof msg));
    if (marey_urdf_ik_problem(*robot, rc->base, rc->tip, NULL, p, &err) != MAREY_OK)
        fail_msg("%s", marey_error_format(&err, msg, sizeof msg));
    assert_int_equal(p->joint_count, rc->dof);
    assert_near(p->joints[0].lower, rc->lower0, 1e-12);
    assert_near(p->joints[0].upper, rc->upper0, 1e-12);
}

/* Panda at q = 0: the flange is 0.088 forward and 0.333 + 0.316 + 0.384 − 0.107 up
 * (Franka's DH table), pointing down. */
static void test_panda_zero_pose(void **state)
{
    (void)state;
    marey_urdf *r = NULL;
    marey_ik_problem p;
    load_problem(&robots[0], &r, &p);
    assert_near(p.joints[3].lower, -3.0718, 1e-12);
    assert_near(p.joints[5].upper, 3.7525, 1e-12);
    double q[7] = {0};
    marey_ik_frame ef;
    marey_ik_forward(&p, q, NULL, &ef);
    assert_near(ef.t[0], 0.088, 1e-9);
    assert_near(ef.t[1], 0.0, 1e-9);
    assert_near(ef.t[2], 0.926, 1e-9);
    assert_near(ef.r[8], -1.0, 1e-9); /* the flange's z axis points down */
    marey_ik_problem_reset(&p);
    marey_urdf_free(r);
}

static void run_benchmark(const robot_case *rc)
{
    marey_urdf *r = NULL;
    marey_ik_problem p;
    load_problem(rc, &r, &p);
    for (int position_only = 0; position_only < 2; position_only++) {
        marey_ik_trials t;
        assert_int_equal(marey_ik_random_trials(&p, 200, 2024, position_only, NULL, NULL, &t, NULL),
                         MAREY_OK);
        print_message("%s %s: %u/%u solved, %.1f iterations and %.2f restarts per solve\n", rc->file,
                      position_only ? "3D" : "6D", t.succeeded, t.count, t.mean_iterations,
                      t.mean_restarts);
        /* The bench asks 99.9% of 10000; 99% of 200 here (two misses allowed). */
        assert_true(t.success_rate >= 0.99);
        assert_int_equal(t.outside_limits, 0);
    }
    marey_ik_problem_reset(&p);
    marey_urdf_free(r);
}

static void test_panda_random_targets(void **state) { (void)state; run_benchmark(&robots[0]); }
static void test_ur5_random_targets(void **state) { (void)state; run_benchmark(&robots[1]); }
static void test_iiwa14_random_targets(void **state) { (void)state; run_benchmark(&robots[2]); }

/* A skeleton from URDF: the pose of joint values lands the tip where the IK problem's
 * forward kinematics puts it. */
static void test_urdf_skeleton_pose(void **state)
{
    (void)state;
    marey_urdf *r = NULL;
    marey_ik_problem p;
    load_problem(&robots[2], &r, &p);
    marey_asset *a = NULL;
    assert_int_equal(marey_urdf_to_asset(r, NULL, &a, NULL), MAREY_OK);
    double q[7] = {0.3, -0.7, 1.1, 1.2, -0.4, 0.9, 0.2};
    double values[64] = {0};
    assert_true(r->joint_count <= 64);
    for (uint32_t i = 0; i < p.joint_count; i++) values[p.source[i]] = q[i];
    marey_transform pose[64];
    assert_true(a->skeleton.joint_count <= 64);
    marey_urdf_pose(r, a, values, pose);
    int32_t tip = marey_skeleton_find(&a->skeleton, "iiwa_link_ee");
    assert_true(tip >= 0);
    marey_transform m = pose[tip];
    for (int32_t k = a->skeleton.parents[tip]; k >= 0; k = a->skeleton.parents[k])
        m = marey_transform_mul(pose[k], m);
    marey_ik_frame ef;
    marey_ik_forward(&p, q, NULL, &ef);
    /* 1e-5: the skeleton's transforms are float. */
    assert_near(m.translation.x, ef.t[0], 1e-5);
    assert_near(m.translation.y, ef.t[1], 1e-5);
    assert_near(m.translation.z, ef.t[2], 1e-5);
    marey_asset_free(a);
    marey_ik_problem_reset(&p);
    marey_urdf_free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_panda_zero_pose),
        cmocka_unit_test(test_panda_random_targets),
        cmocka_unit_test(test_ur5_random_targets),
        cmocka_unit_test(test_iiwa14_random_targets),
        cmocka_unit_test(test_urdf_skeleton_pose),
    };
    return marey_test_run(tests, NULL, NULL);
}
