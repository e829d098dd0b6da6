/* IK on skeletons: multi-effector humanoid, limits from marey_joint_limits, poses, and
 * the analytic two-bone solver. */
#include "test_common.h"

#include "marey/kinematics.h"

#include <stdlib.h>
#include <string.h>

enum { HIPS, SPINE, CHEST, LSH, LEL, LHA, RSH, REL, RHA, LHIP, LKN, LFT, RHIP, RKN, RFT, NJ };
static const int32_t parents[NJ] = {-1, 0, 1, 2, 3, 4, 2, 6, 7, 0, 9, 10, 0, 12, 13};
static const float offsets[NJ][3] = {{0, 1, 0},      {0, 0.2f, 0},   {0, 0.2f, 0},
                                     {0.2f, 0.1f, 0}, {0.3f, 0, 0},  {0.25f, 0, 0},
                                     {-0.2f, 0.1f, 0}, {-0.3f, 0, 0}, {-0.25f, 0, 0},
                                     {0.1f, 0, 0},    {0, -0.45f, 0.02f}, {0, -0.45f, 0},
                                     {-0.1f, 0, 0},   {0, -0.45f, 0.02f}, {0, -0.45f, 0}};
static marey_transform rest[NJ];
static marey_joint_limits limits[NJ];
static char *names[NJ];

static marey_skeleton humanoid(bool with_limits)
{
    marey_skeleton s;
    memset(&s, 0, sizeof s);
    for (int i = 0; i < NJ; i++) {
        rest[i] = marey_transform_identity();
        rest[i].translation = marey_vec3_make(offsets[i][0], offsets[i][1], offsets[i][2]);
    }
    memset(limits, 0, sizeof limits);
    /* Knees: a hinge about x, bending backwards only. */
    for (int k = 0; k < 2; k++) {
        marey_joint_limits *l = &limits[k ? RKN : LKN];
        l->locked = (1u << MAREY_DOF_RY) | (1u << MAREY_DOF_RZ);
        l->bounded = 1u << MAREY_DOF_RX;
        l->min[MAREY_DOF_RX] = 0.0f, l->max[MAREY_DOF_RX] = 2.4f;
    }
    s.joint_count = NJ;
    s.parents = (int32_t *)parents;
    s.rest = rest;
    s.names = names;
    s.limits = with_limits ? limits : NULL;
    return s;
}

/* Model-space positions by plain TRS composition (independent of the IK code). */
static void model_positions(const marey_skeleton *s, const marey_transform *pose, marey_vec3 *out)
{
    marey_transform model[NJ];
    for (uint32_t i = 0; i < s->joint_count; i++) {
        model[i] = s->parents[i] < 0 ? pose[i] : marey_transform_mul(model[s->parents[i]], pose[i]);
        out[i] = model[i].translation;
    }
}

static void random_pose(marey_transform *pose, uint64_t seed, float amplitude)
{
    for (int i = 0; i < NJ; i++) {
        pose[i] = rest[i];
        float a[3];
        for (int k = 0; k < 3; k++) {
            seed = seed * 6364136223846793005ull + 1442695040888963407ull;
            a[k] = ((float)(seed >> 40) / 16777216.0f * 2 - 1) * amplitude;
        }
        if (i == LKN || i == RKN) a[0] = fabsf(a[0]) + 0.2f, a[1] = a[2] = 0; /* within the limits */
        pose[i].rotation = marey_euler_to_quat(marey_vec3_make(a[0], a[1], a[2]), MAREY_EULER_XYZ);
    }
}

static void *ws_for(const marey_ik_problem *p, size_t *size)
{
    *size = marey_ik_workspace_size(p, NULL);
    return malloc(*size);
}

/* Two hands and two feet at once, on one tree rooted at the hips. */
static void test_humanoid_four_effectors(void **state)
{
    (void)state;
    marey_skeleton s = humanoid(true);
    const uint32_t ends[4] = {LHA, RHA, LFT, RFT};
    marey_ik_problem p;
    marey_error err = {0};
    assert_int_equal(marey_ik_problem_from_skeleton(&s, HIPS, ends, 4, NULL, NULL, &p, &err), MAREY_OK);
    /* 13 joints with 3 rotations, 2 knees with 1: 41 parameters; translations left out. */
    assert_int_equal(p.joint_count, 13 * 3 + 2);
    size_t ws;
    void *w = ws_for(&p, &ws);
    for (uint64_t trial = 1; trial <= 5; trial++) {
        marey_transform goal[NJ], pose[NJ];
        random_pose(goal, trial, 0.6f);
        goal[HIPS].rotation = marey_quat_identity(); /* keep the hips: targets stay spread */
        marey_vec3 gp[NJ];
        model_positions(&s, goal, gp);
        marey_ik_target t[4];
        memset(t, 0, sizeof t);
        for (int e = 0; e < 4; e++) {
            t[e].type = MAREY_IK_TARGET_POSITION;
            t[e].position[0] = gp[ends[e]].x, t[e].position[1] = gp[ends[e]].y,
            t[e].position[2] = gp[ends[e]].z;
            t[e].weight = e < 2 ? 1.0 : 2.0; /* feet matter more */
        }
        memcpy(pose, rest, sizeof pose);
        marey_ik_report rep;
        marey_result r = marey_ik_solve_pose(&p, &s, pose, NULL, t, NULL, w, ws, &rep, &err);
        assert_int_equal(r, MAREY_OK);
        marey_vec3 mp[NJ];
        model_positions(&s, pose, mp);
        for (int e = 0; e < 4; e++)
            /* 1e-4: the pose is float (angles rounded to ~1e-7 rad over ~1 m). */
            assert_true(marey_vec3_distance(mp[ends[e]], gp[ends[e]]) < 1e-4f);
        for (int k = LKN; k <= RKN; k += RKN - LKN)
            assert_true(marey_joint_limits_check(&limits[k], rest[k], pose[k], 1e-4f));
    }
    marey_ik_problem_reset(&p);
    free(w);
}

/* Foot planting on an animated pose: the leg chain only; the rest of the pose stays. */
static void test_foot_planting_on_pose(void **state)
{
    (void)state;
    marey_skeleton s = humanoid(true);
    const uint32_t end = LFT;
    marey_ik_problem p;
    assert_int_equal(marey_ik_problem_from_skeleton(&s, LHIP, &end, 1, NULL, NULL, &p, NULL), MAREY_OK);
    size_t ws;
    void *w = ws_for(&p, &ws);
    marey_transform pose[NJ], before[NJ];
    random_pose(pose, 11, 0.3f);
    pose[HIPS].translation = marey_vec3_make(0.3f, 0.95f, 0.1f);
    memcpy(before, pose, sizeof pose);
    marey_vec3 mp[NJ];
    model_positions(&s, pose, mp);
    marey_ik_target t = {0};
    t.type = MAREY_IK_TARGET_POSITION;
    t.position[0] = mp[LFT].x + 0.05, t.position[1] = mp[LFT].y + 0.12, t.position[2] = mp[LFT].z + 0.08;
    marey_mat4 root = marey_mat4_identity();
    marey_ik_report rep;
    assert_int_equal(marey_ik_solve_pose(&p, &s, pose, &root, &t, NULL, w, ws, &rep, NULL), MAREY_OK);
    model_positions(&s, pose, mp);
    assert_near(mp[LFT].x, t.position[0], 1e-4);
    assert_near(mp[LFT].y, t.position[1], 1e-4);
    assert_near(mp[LFT].z, t.position[2], 1e-4);
    for (int i = 0; i < NJ; i++) {
        if (i == LHIP || i == LKN || i == LFT) continue;
        assert_memory_equal(&pose[i], &before[i], sizeof pose[i]);
    }
    assert_true(marey_joint_limits_check(&limits[LKN], rest[LKN], pose[LKN], 1e-4f));
    marey_ik_problem_reset(&p);
    free(w);
}

static void test_skeleton_problem_errors(void **state)
{
    (void)state;
    marey_skeleton s = humanoid(true);
    marey_ik_problem p;
    marey_error err = {0};
    const uint32_t hand = LHA;
    /* The hand is not below the left hip. */
    assert_int_equal(marey_ik_problem_from_skeleton(&s, LHIP, &hand, 1, NULL, NULL, &p, &err),
                     MAREY_ERROR_INVALID_DATA);
    /* Everything locked: nothing to solve. */
    for (int i = 0; i < NJ; i++) limits[i].locked = 0x3f;
    const uint32_t foot = LFT;
    assert_int_equal(marey_ik_problem_from_skeleton(&s, LHIP, &foot, 1, NULL, NULL, &p, &err),
                     MAREY_ERROR_INVALID_DATA);
    /* Bounded translations are expanded, free ones only on request. */
    marey_skeleton s2 = humanoid(false);
    marey_ik_skeleton_options so = {0};
    so.free_translations = true;
    assert_int_equal(marey_ik_problem_from_skeleton(&s2, LHIP, &foot, 1, &so, NULL, &p, &err), MAREY_OK);
    assert_int_equal(p.joint_count, 3 * 6);
    marey_ik_problem_reset(&p);
}

static marey_vec3 rotate_about(marey_quat q, marey_vec3 v) { return marey_quat_rotate(q, v); }

static void test_two_bone_pole(void **state)
{
    (void)state;
    marey_ik_two_bone tb = {0};
    tb.root = marey_vec3_make(0, 1, 0);
    tb.mid = marey_vec3_make(0, 0.55f, 0.05f);
    tb.end = marey_vec3_make(0, 0.1f, 0);
    tb.target = marey_vec3_make(0.2f, 0.3f, 0.3f);
    tb.pole = marey_vec3_make(0.5f, 0.6f, 1.0f);
    tb.use_pole = true;
    marey_quat da, db;
    marey_vec3 end;
    assert_int_equal(marey_ik_two_bone_solve(&tb, &da, &db, &end), MAREY_OK);
    marey_vec3 b2 = marey_vec3_add(tb.root, rotate_about(da, marey_vec3_sub(tb.mid, tb.root)));
    marey_vec3 c2 = marey_vec3_add(b2, rotate_about(db, marey_vec3_sub(tb.end, tb.mid)));
    /* 1e-5: float arithmetic on ~1 m bones. */
    assert_true(marey_vec3_distance(c2, tb.target) < 1e-5f);
    assert_true(marey_vec3_distance(end, tb.target) < 1e-5f);
    assert_near(marey_vec3_distance(b2, tb.root), marey_vec3_distance(tb.mid, tb.root), 1e-5);
    /* The knee faces the pole: its offset from the root→target line points the pole's way. */
    marey_vec3 n = marey_vec3_normalize(marey_vec3_sub(tb.target, tb.root));
    marey_vec3 kb = marey_vec3_sub(b2, tb.root), kp = marey_vec3_sub(tb.pole, tb.root);
    kb = marey_vec3_sub(kb, marey_vec3_scale(n, marey_vec3_dot(kb, n)));
    kp = marey_vec3_sub(kp, marey_vec3_scale(n, marey_vec3_dot(kp, n)));
    assert_true(marey_vec3_dot(marey_vec3_normalize(kb), marey_vec3_normalize(kp)) > 0.9999f);
    /* Out of reach: pointing at the target, fully extended, and said so. */
    tb.target = marey_vec3_make(0, -2, 0.5f);
    assert_int_equal(marey_ik_two_bone_solve(&tb, &da, &db, &end), MAREY_ERROR_UNREACHABLE);
    float reach = marey_vec3_distance(tb.mid, tb.root) + marey_vec3_distance(tb.end, tb.mid);
    assert_near(marey_vec3_distance(end, tb.root), reach, 1e-4);
    marey_vec3 dir = marey_vec3_normalize(marey_vec3_sub(end, tb.root));
    marey_vec3 want = marey_vec3_normalize(marey_vec3_sub(tb.target, tb.root));
    assert_true(marey_vec3_dot(dir, want) > 0.99999f);
    /* Soft reach: just inside full extension the end stops short, smoothly. */
    tb.target = marey_vec3_add(tb.root, marey_vec3_scale(want, reach - 0.01f));
    tb.softness = 0.1f;
    assert_int_equal(marey_ik_two_bone_solve(&tb, &da, &db, &end), MAREY_OK);
    float got = marey_vec3_distance(end, tb.root);
    assert_true(got < reach - 0.01f - 1e-3f && got > reach - 0.1f);
    /* Straight start (singular for the bend plane) with a pole. */
    tb.mid = marey_vec3_make(0, 0.55f, 0);
    tb.softness = 0;
    tb.target = marey_vec3_make(0.1f, 0.4f, 0.1f);
    assert_int_equal(marey_ik_two_bone_solve(&tb, &da, &db, &end), MAREY_OK);
    assert_true(marey_vec3_distance(end, tb.target) < 1e-5f);
}

static void test_two_bone_on_pose(void **state)
{
    (void)state;
    marey_skeleton s = humanoid(false);
    marey_transform pose[NJ];
    random_pose(pose, 5, 0.2f);
    marey_vec3 mp[NJ];
    model_positions(&s, pose, mp);
    marey_vec3 target = marey_vec3_add(mp[LFT], marey_vec3_make(0.05f, 0.2f, 0.1f));
    marey_vec3 pole = marey_vec3_add(mp[LKN], marey_vec3_make(0, 0, 1));
    assert_int_equal(marey_ik_two_bone_pose(&s, pose, NULL, LHIP, LKN, LFT, target, &pole, 0), MAREY_OK);
    model_positions(&s, pose, mp);
    assert_true(marey_vec3_distance(mp[LFT], target) < 1e-4f);
    assert_true(mp[LKN].z > mp[LHIP].z); /* bent forwards, towards the pole */
    assert_int_equal(marey_ik_two_bone_pose(&s, pose, NULL, LHIP, LFT, LKN, target, NULL, 0),
                     MAREY_ERROR_INVALID_ARGUMENT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_humanoid_four_effectors),
        cmocka_unit_test(test_foot_planting_on_pose),
        cmocka_unit_test(test_skeleton_problem_errors),
        cmocka_unit_test(test_two_bone_pole),
        cmocka_unit_test(test_two_bone_on_pose),
    };
    return marey_test_run(tests, NULL, NULL);
}
