/* Skeletons: validation (each failure on purpose), lookup, rest pose, subtrees, limits. */
#include "test_common.h"

#include "marey/skeleton.h"

#include <string.h>

static marey_transform ident(void)
{
    marey_transform t = {{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}};
    return t;
}

/*      0 root
 *      ├── 1 spine ── 2 chest ── 3 head
 *      │               └── 5 arm (listed after 4: parents first, not depth first)
 *      └── 4 leg ── 6 foot */
static int32_t tree_parents[7] = {-1, 0, 1, 2, 0, 2, 4};
static char *tree_names[7] = {"root", "spine", "chest", "head", "leg", "arm", "foot"};

static marey_skeleton make_tree(marey_transform rest[7])
{
    for (int i = 0; i < 7; i++) {
        rest[i] = ident();
        rest[i].translation.y = (float)i;
    }
    marey_skeleton s = {7, tree_parents, tree_names, rest, NULL};
    return s;
}

static void test_validate_accepts(void **state)
{
    (void)state;
    marey_transform rest[7];
    marey_skeleton s = make_tree(rest);
    assert_int_equal(marey_skeleton_validate(&s, NULL), MAREY_OK);
    marey_skeleton empty = {0, NULL, NULL, NULL, NULL};
    assert_int_equal(marey_skeleton_validate(&empty, NULL), MAREY_OK);
}

static void expect_fail(const marey_skeleton *s, marey_result code, const char *needle)
{
    marey_error e = {0};
    assert_int_equal(marey_skeleton_validate(s, &e), code);
    assert_int_equal(e.result, code);
    if (needle && !strstr(e.message, needle)) fail_msg("message '%s' lacks '%s'", e.message, needle);
}

static void test_validate_failures(void **state)
{
    (void)state;
    marey_transform rest[7];
    marey_skeleton s = make_tree(rest);
    int32_t parents[7];

    expect_fail(NULL, MAREY_ERROR_INVALID_ARGUMENT, "NULL");

    marey_skeleton z = {0, parents, NULL, NULL, NULL}; /* count 0 with non-NULL arrays */
    expect_fail(&z, MAREY_ERROR_INVALID_ARGUMENT, "joint_count is 0");

    marey_skeleton np = s;
    np.parents = NULL;
    expect_fail(&np, MAREY_ERROR_INVALID_ARGUMENT, "parents");
    marey_skeleton nr = s;
    nr.rest = NULL;
    expect_fail(&nr, MAREY_ERROR_INVALID_ARGUMENT, "rest");

    marey_skeleton b = s;
    b.parents = parents;
    memcpy(parents, tree_parents, sizeof parents);
    parents[2] = 5; /* parent after child */
    expect_fail(&b, MAREY_ERROR_INVALID_DATA, "joint 2: parent 5");
    memcpy(parents, tree_parents, sizeof parents);
    parents[3] = 3; /* self-parent */
    expect_fail(&b, MAREY_ERROR_INVALID_DATA, "joint 3 is its own parent");
    memcpy(parents, tree_parents, sizeof parents);
    parents[4] = -2;
    expect_fail(&b, MAREY_ERROR_INVALID_DATA, "joint 4");

    marey_transform bad[7];
    memcpy(bad, rest, sizeof bad);
    marey_skeleton r = s;
    r.rest = bad;
    bad[6].translation.x = NAN;
    expect_fail(&r, MAREY_ERROR_INVALID_DATA, "joint 6: rest transform is not finite");
    memcpy(bad, rest, sizeof bad);
    bad[1].rotation = marey_quat_make(0, 0, 0, 0);
    expect_fail(&r, MAREY_ERROR_INVALID_DATA, "joint 1: rest rotation");

    marey_joint_limits lim[7];
    memset(lim, 0, sizeof lim);
    marey_skeleton l = s;
    l.limits = lim;
    assert_int_equal(marey_skeleton_validate(&l, NULL), MAREY_OK);
    lim[2].bounded = 1u << MAREY_DOF_RY;
    lim[2].min[MAREY_DOF_RY] = 1.0f;
    lim[2].max[MAREY_DOF_RY] = -1.0f;
    expect_fail(&l, MAREY_ERROR_INVALID_DATA, "joint 2: DOF 4 has min");
    memset(lim, 0, sizeof lim);
    lim[5].order = MAREY_EULER_ORDER_COUNT;
    expect_fail(&l, MAREY_ERROR_INVALID_DATA, "joint 5: limit Euler order");
    memset(lim, 0, sizeof lim);
    lim[0].locked = 0x80;
    expect_fail(&l, MAREY_ERROR_INVALID_DATA, "joint 0");
}

static void test_find_and_rest_pose(void **state)
{
    (void)state;
    marey_transform rest[7], pose[7];
    marey_skeleton s = make_tree(rest);
    assert_int_equal(marey_skeleton_find(&s, "root"), 0);
    assert_int_equal(marey_skeleton_find(&s, "arm"), 5);
    assert_int_equal(marey_skeleton_find(&s, "tail"), -1);
    assert_int_equal(marey_skeleton_find(&s, NULL), -1);
    marey_skeleton anon = s;
    anon.names = NULL;
    assert_int_equal(marey_skeleton_find(&anon, "root"), -1);
    memset(pose, 0, sizeof pose);
    marey_skeleton_rest_pose(&s, pose);
    assert_memory_equal(pose, rest, sizeof pose);
}

static void test_subtrees(void **state)
{
    (void)state;
    marey_transform rest[7];
    marey_skeleton s = make_tree(rest);
    uint8_t in[7];
    assert_int_equal(marey_skeleton_subtree(&s, 2, in), 3); /* chest, head, arm */
    uint8_t expect_chest[7] = {0, 0, 1, 1, 0, 1, 0};
    assert_memory_equal(in, expect_chest, 7);
    assert_int_equal(marey_skeleton_subtree(&s, 4, in), 2);
    uint8_t expect_leg[7] = {0, 0, 0, 0, 1, 0, 1};
    assert_memory_equal(in, expect_leg, 7);
    assert_int_equal(marey_skeleton_subtree(&s, 0, in), 7);
    assert_int_equal(marey_skeleton_subtree(&s, 99, in), 0);
    for (int i = 0; i < 7; i++) assert_int_equal(in[i], 0);

    assert_true(marey_skeleton_is_descendant(&s, 5, 1));
    assert_true(marey_skeleton_is_descendant(&s, 5, 5));
    assert_false(marey_skeleton_is_descendant(&s, 6, 1));
    assert_false(marey_skeleton_is_descendant(&s, 1, 5));
    assert_false(marey_skeleton_is_descendant(&s, 7, 0));

    /* Upper body (spine down) from one layer, the rest from another. */
    float mask[7];
    for (int i = 0; i < 7; i++) mask[i] = 0.0f;
    assert_int_equal(marey_skeleton_mask_subtree(&s, 1, 1.0f, mask), 4);
    float expect_mask[7] = {0, 1, 1, 1, 0, 1, 0};
    for (int i = 0; i < 7; i++) assert_true(mask[i] == expect_mask[i]);
}

static marey_quat quat_axis(int axis, float a)
{
    marey_vec3 v = {axis == 0, axis == 1, axis == 2};
    return marey_quat_from_axis_angle(v, a);
}

static void test_limits(void **state)
{
    (void)state;
    marey_transform rest = ident();
    rest.translation = marey_vec3_make(1, 2, 3);
    rest.rotation = quat_axis(1, 0.4f);
    marey_joint_limits lim = {0};
    lim.order = MAREY_EULER_XYZ;
    lim.locked = (1u << MAREY_DOF_TX) | (1u << MAREY_DOF_RX);
    lim.bounded = (1u << MAREY_DOF_TY) | (1u << MAREY_DOF_RZ);
    lim.min[MAREY_DOF_TY] = -0.5f;
    lim.max[MAREY_DOF_TY] = 0.25f;
    lim.min[MAREY_DOF_RZ] = -0.5f;
    lim.max[MAREY_DOF_RZ] = 0.5f;

    marey_transform in = rest;
    in.translation = marey_vec3_make(5, 2 + 1.0f, 3 + 7.0f);
    in.rotation = marey_quat_mul(rest.rotation, quat_axis(2, 1.0f)); /* 1 rad about Z */
    in.scale = marey_vec3_make(2, 2, 2);
    marey_transform out = marey_joint_limits_apply(&lim, rest, in);
    assert_true(out.translation.x == 1.0f);  /* locked: the rest value */
    assert_near(out.translation.y, 2.25f, 1e-6); /* bounded: rest + max */
    assert_true(out.translation.z == 10.0f); /* free */
    assert_true(out.scale.x == 2.0f);        /* scale is not limited */
    /* Rotation relative to rest clamped to Rz(0.5): compare as rotations (q ~ -q);
     * 1e-5 covers the Euler round trip in float. */
    marey_quat expect = marey_quat_mul(rest.rotation, quat_axis(2, 0.5f));
    assert_true(marey_quat_angle_between(out.rotation, expect) < 1e-5f);
    assert_true(marey_quat_dot(out.rotation, in.rotation) >= 0.0f); /* same hemisphere */
    assert_false(marey_joint_limits_check(&lim, rest, in, 1e-4f));
    assert_true(marey_joint_limits_check(&lim, rest, out, 1e-4f));

    /* A locked X rotation is removed, leaving the free Y part. */
    in = rest;
    in.rotation = marey_quat_mul(rest.rotation, marey_quat_mul(quat_axis(0, 0.3f), quat_axis(1, 0.2f)));
    out = marey_joint_limits_apply(&lim, rest, in);
    expect = marey_quat_mul(rest.rotation, quat_axis(1, 0.2f));
    assert_true(marey_quat_angle_between(out.rotation, expect) < 1e-5f);

    /* Inside the limits nothing changes, exactly (no Euler round trip). */
    in = rest;
    in.rotation = marey_quat_mul(rest.rotation, marey_quat_mul(quat_axis(1, 0.7f), quat_axis(2, 0.2f)));
    in.translation.y += 0.1f;
    out = marey_joint_limits_apply(&lim, rest, in);
    assert_memory_equal(&out.rotation, &in.rotation, sizeof out.rotation);
    assert_true(out.translation.y == in.translation.y);

    /* NULL or empty limits: unchanged. */
    marey_joint_limits none = {0};
    out = marey_joint_limits_apply(&none, rest, in);
    assert_memory_equal(&out, &in, sizeof out);
    out = marey_joint_limits_apply(NULL, rest, in);
    assert_memory_equal(&out, &in, sizeof out);
}

static void test_apply_limits_to_pose(void **state)
{
    (void)state;
    marey_transform rest[7], pose[7];
    marey_skeleton s = make_tree(rest);
    marey_joint_limits lim[7];
    memset(lim, 0, sizeof lim);
    for (int i = 0; i < 7; i++) lim[i].locked = 0x3F; /* every DOF locked */
    s.limits = lim;
    for (int i = 0; i < 7; i++) {
        pose[i] = rest[i];
        pose[i].translation.x += 1.0f;
        pose[i].rotation = quat_axis(i % 3, 0.5f);
    }
    marey_skeleton_apply_limits(&s, pose, 2, 5); /* only joints 2, 3, 4 */
    for (int i = 0; i < 7; i++) {
        bool limited = i >= 2 && i < 5;
        assert_true((pose[i].translation.x == rest[i].translation.x) == limited);
        if (limited) assert_true(marey_quat_angle_between(pose[i].rotation, rest[i].rotation) < 1e-5f);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_validate_accepts),
        cmocka_unit_test(test_validate_failures),
        cmocka_unit_test(test_find_and_rest_pose),
        cmocka_unit_test(test_subtrees),
        cmocka_unit_test(test_limits),
        cmocka_unit_test(test_apply_limits_to_pose),
    };
    return marey_test_run(tests, NULL, NULL);
}
