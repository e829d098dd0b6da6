/* Pose blending (weights, normalisation, the zero-weight fallback, masks, hemispheres)
 * and additive animation (identity, known deltas). */
#include "test_common.h"

#include "marey/skeleton.h"

#include <string.h>

static marey_transform ident(void)
{
    marey_transform t = {{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}};
    return t;
}

static marey_quat quat_axis(int axis, float a)
{
    marey_vec3 v = {axis == 0, axis == 1, axis == 2};
    return marey_quat_from_axis_angle(v, a);
}

static marey_transform make(float tx, marey_quat q, float s)
{
    marey_transform t = {{tx, 2 * tx, -tx}, q, {s, s * 2, s * 0.5f}};
    return t;
}

static void assert_transform_near(marey_transform a, marey_transform b, double tol)
{
    const float *x = &a.translation.x, *y = &b.translation.x;
    for (int k = 0; k < 10; k++) assert_near(x[k], y[k], tol);
}

/* Rotations compared as rotations (q ~ -q). */
static void assert_rot_near(marey_quat a, marey_quat b, double tol)
{
    float d = fabsf(marey_quat_dot(a, b));
    assert_near(d, 1.0, tol);
}

static void test_weights_sum_to_one(void **state)
{
    (void)state;
    marey_transform a[2] = {make(1, quat_axis(2, 0.2f), 1), make(-1, quat_axis(0, 0.1f), 2)};
    marey_transform b[2] = {make(3, quat_axis(2, 0.8f), 3), make(5, quat_axis(1, 0.4f), 1)};
    marey_blend_layer layers[2] = {{a, 0.25f, NULL}, {b, 0.75f, NULL}};
    marey_transform out[2];
    assert_int_equal(marey_pose_blend(layers, 2, NULL, 0, 2, out), MAREY_OK);
    for (int j = 0; j < 2; j++) {
        marey_transform e;
        e.translation = marey_vec3_lerp(a[j].translation, b[j].translation, 0.75f);
        e.scale = marey_vec3_lerp(a[j].scale, b[j].scale, 0.75f);
        /* Two layers: nlerp. */
        e.rotation = marey_quat_nlerp(a[j].rotation, b[j].rotation, 0.75f);
        /* 1e-6: a weighted mean of values up to 5 in float, a few ulps. */
        assert_transform_near(out[j], e, 1e-6);
    }
    /* Joint 0: both rotations about Z, so nlerp is on the same great circle: the angle
     * is within nlerp's error of slerp's 0.65 rad (0.6 rad apart: < 2e-3 rad). */
    marey_vec3 axis;
    float angle;
    marey_quat_to_axis_angle(out[0].rotation, &axis, &angle);
    assert_near(angle, 0.65, 2e-3);
    assert_near(axis.z, 1.0, 1e-6);
}

static void test_weights_not_summing_to_one(void **state)
{
    (void)state;
    marey_transform a[1] = {make(1, quat_axis(2, 0.2f), 1)};
    marey_transform b[1] = {make(3, quat_axis(1, 0.9f), 3)};
    marey_transform c[1] = {make(-2, quat_axis(0, -0.5f), 0.5f)};
    marey_blend_layer unit[3] = {{a, 0.2f, NULL}, {b, 0.3f, NULL}, {c, 0.5f, NULL}};
    marey_blend_layer big[3] = {{a, 2, NULL}, {b, 3, NULL}, {c, 5, NULL}};
    marey_blend_layer small[3] = {{a, 0.02f, NULL}, {b, 0.03f, NULL}, {c, 0.05f, NULL}};
    marey_transform o1, o2, o3;
    marey_pose_blend(unit, 3, NULL, 0, 1, &o1);
    marey_pose_blend(big, 3, NULL, 0, 1, &o2);
    marey_pose_blend(small, 3, NULL, 0, 1, &o3);
    /* Normalised per joint: the same result (1e-6: the division by W rounds). */
    assert_transform_near(o1, o2, 1e-6);
    assert_transform_near(o1, o3, 1e-6);
    assert_near(o1.translation.x, 0.2 * 1 + 0.3 * 3 + 0.5 * -2, 1e-6);
    assert_near(marey_quat_length(o1.rotation), 1.0, 1e-6);
    /* A negative weight counts as 0. */
    marey_blend_layer neg[2] = {{a, 1, NULL}, {b, -4, NULL}};
    marey_pose_blend(neg, 2, NULL, 0, 1, &o2);
    assert_transform_near(o2, a[0], 1e-6);
}

static void test_zero_total_falls_back_to_reference(void **state)
{
    (void)state;
    marey_transform a[2] = {make(1, quat_axis(2, 0.2f), 1), make(2, quat_axis(0, 0.3f), 2)};
    marey_transform ref[2] = {make(7, quat_axis(1, 1.0f), 0.5f), make(8, quat_axis(1, -1.0f), 4)};
    float mask[2] = {1, 0};
    marey_blend_layer l[1] = {{a, 1, mask}};
    marey_transform out[2];
    assert_int_equal(marey_pose_blend(l, 1, ref, 0, 2, out), MAREY_OK);
    assert_transform_near(out[0], a[0], 1e-6);
    assert_memory_equal(&out[1], &ref[1], sizeof out[1]); /* exactly the reference */
    /* No layer at all, every weight zero, NULL reference: the identity. */
    l[0].weight = 0;
    marey_pose_blend(l, 1, ref, 0, 2, out);
    assert_memory_equal(out, ref, sizeof out);
    marey_pose_blend(NULL, 0, NULL, 0, 2, out);
    marey_transform id = ident();
    assert_memory_equal(&out[0], &id, sizeof id);
    assert_memory_equal(&out[1], &id, sizeof id);
    /* Threshold: W = 0.05 under a threshold of 0.1 mixes the reference in with 0.05: half
     * and half. */
    l[0].weight = 0.05f;
    l[0].joint_weights = NULL;
    marey_pose_blend(l, 1, ref, 0.1f, 2, out);
    assert_near(out[0].translation.x, 0.5 * (1 + 7), 1e-6);
    assert_rot_near(out[0].rotation, marey_quat_nlerp(a[0].rotation, ref[0].rotation, 0.5f), 1e-6);
    /* ... and above the threshold the reference plays no part. */
    l[0].weight = 0.5f;
    marey_pose_blend(l, 1, ref, 0.1f, 2, out);
    assert_transform_near(out[0], a[0], 1e-6);
    /* Argument errors. */
    assert_int_equal(marey_pose_blend(NULL, 1, NULL, 0, 2, out), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_pose_blend(l, 1, NULL, 0, 2, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    marey_blend_layer nullpose = {NULL, 1, NULL};
    assert_int_equal(marey_pose_blend(&nullpose, 1, NULL, 0, 2, out), MAREY_ERROR_INVALID_ARGUMENT);
}

/* Upper body from one clip, legs from another: root ── spine ── head, root ── leg ── foot. */
static void test_masks(void **state)
{
    (void)state;
    int32_t parents[5] = {-1, 0, 1, 0, 3};
    marey_transform rest[5];
    for (int i = 0; i < 5; i++) rest[i] = ident();
    marey_skeleton sk = {5, parents, NULL, rest, NULL};
    marey_transform upper[5], legs[5];
    for (int i = 0; i < 5; i++) {
        upper[i] = make((float)i, quat_axis(0, 0.1f * (float)i), 1);
        legs[i] = make(-(float)i, quat_axis(1, -0.2f * (float)i), 2);
    }
    float mu[5] = {0}, ml[5];
    marey_skeleton_mask_subtree(&sk, 1, 1.0f, mu); /* spine down */
    for (int i = 0; i < 5; i++) ml[i] = 1.0f - mu[i];
    marey_blend_layer l[2] = {{upper, 1, mu}, {legs, 1, ml}};
    marey_transform out[5];
    marey_pose_blend(l, 2, rest, 0, 5, out);
    for (int i = 0; i < 5; i++) {
        marey_transform e = mu[i] > 0 ? upper[i] : legs[i];
        assert_transform_near(out[i], e, 1e-6);
    }
    /* A soft mask (0.5 on the spine) mixes only there. */
    mu[1] = 0.5f;
    ml[1] = 0.5f;
    marey_pose_blend(l, 2, rest, 0, 5, out);
    assert_near(out[1].translation.x, 0.0, 1e-6);
    assert_transform_near(out[2], upper[2], 1e-6);
    /* out may alias a layer. */
    marey_blend_layer self[1] = {{upper, 1, NULL}};
    marey_transform copy[5];
    memcpy(copy, upper, sizeof copy);
    marey_pose_blend(self, 1, NULL, 0, 5, upper);
    for (int i = 0; i < 5; i++) assert_transform_near(upper[i], copy[i], 1e-6);
}

/* q and -q are the same rotation: blending them gives it back, not a zero sum. */
static void test_hemisphere(void **state)
{
    (void)state;
    marey_quat q = quat_axis(1, 0.8f);
    marey_transform a = make(0, q, 1), b = make(0, marey_quat_negate(q), 1);
    marey_blend_layer l[2] = {{&a, 0.5f, NULL}, {&b, 0.5f, NULL}};
    marey_transform out;
    marey_pose_blend(l, 2, NULL, 0, 1, &out);
    assert_rot_near(out.rotation, q, 1e-6);
    /* Three layers, one flipped: same as all aligned. */
    marey_quat r = quat_axis(1, 1.2f);
    marey_transform c = make(0, r, 1), cn = make(0, marey_quat_negate(r), 1);
    marey_blend_layer l1[3] = {{&a, 1, NULL}, {&c, 1, NULL}, {&a, 1, NULL}};
    marey_blend_layer l2[3] = {{&a, 1, NULL}, {&cn, 1, NULL}, {&b, 1, NULL}};
    marey_transform o1, o2;
    marey_pose_blend(l1, 3, NULL, 0, 1, &o1);
    marey_pose_blend(l2, 3, NULL, 0, 1, &o2);
    assert_rot_near(o1.rotation, o2.rotation, 1e-6);
}

static void test_additive_identity(void **state)
{
    (void)state;
    marey_transform ref[3] = {make(1, quat_axis(2, 0.4f), 2), make(-3, quat_axis(0, 1.9f), 0.5f),
                              make(0, marey_quat_negate(quat_axis(1, 0.3f)), 1)};
    marey_transform delta[3];
    marey_pose_additive_delta(ref, ref, 3, delta);
    marey_transform id = ident();
    /* 1e-6: q_ref⁻¹ q_ref in float is the identity to a few ulps. */
    for (int j = 0; j < 3; j++) assert_transform_near(delta[j], id, 1e-6);
    marey_transform base[3] = {make(5, quat_axis(1, 0.7f), 3), make(2, quat_axis(2, -0.2f), 1),
                               make(-1, quat_axis(0, 2.5f), 0.25f)};
    marey_transform p[3];
    for (float w = 0; w <= 1.0f; w += 0.25f) {
        memcpy(p, base, sizeof p);
        marey_pose_additive_apply(delta, w, NULL, 3, p);
        for (int j = 0; j < 3; j++) assert_transform_near(p[j], base[j], 1e-6);
    }
}

static void test_additive_known_delta(void **state)
{
    (void)state;
    marey_transform ref = make(1, quat_axis(1, 0.5f), 2);
    marey_transform pose = ref;
    pose.translation = marey_vec3_add(ref.translation, marey_vec3_make(1, 0, -2));
    pose.rotation = marey_quat_mul(ref.rotation, quat_axis(2, 0.3f)); /* Rz(0.3) after ref */
    pose.scale = marey_vec3_mul(ref.scale, marey_vec3_make(2, 1, 0.5f));
    marey_transform d;
    marey_pose_additive_delta(&ref, &pose, 1, &d);
    assert_near(d.translation.x, 1, 1e-6);
    assert_near(d.translation.z, -2, 1e-6);
    assert_rot_near(d.rotation, quat_axis(2, 0.3f), 1e-6);
    assert_true(d.rotation.w >= 0);
    assert_near(d.scale.x, 2, 1e-6);
    assert_near(d.scale.z, 0.5, 1e-6);

    /* On top of another pose with weight 1. */
    marey_transform base = make(-4, quat_axis(0, 1.0f), 1);
    marey_transform p = base;
    marey_pose_additive_apply(&d, 1.0f, NULL, 1, &p);
    assert_near(p.translation.x, base.translation.x + 1, 1e-6);
    assert_near(p.translation.z, base.translation.z - 2, 1e-6);
    assert_rot_near(p.rotation, marey_quat_mul(base.rotation, quat_axis(2, 0.3f)), 1e-6);
    assert_near(p.scale.x, base.scale.x * 2, 1e-6);
    /* Delta of P against R applied on R gives P back. */
    p = ref;
    marey_pose_additive_apply(&d, 1.0f, NULL, 1, &p);
    assert_transform_near(p, pose, 1e-6);
    /* Half weight: half the translation, Rz(0.15) (the nlerp midpoint is the slerp
     * midpoint), the scale halfway from 1 to the ratio. */
    p = base;
    marey_pose_additive_apply(&d, 0.5f, NULL, 1, &p);
    assert_near(p.translation.x, base.translation.x + 0.5, 1e-6);
    assert_rot_near(p.rotation, marey_quat_mul(base.rotation, quat_axis(2, 0.15f)), 1e-6);
    assert_near(p.scale.x, base.scale.x * 1.5, 1e-6);
    assert_near(p.scale.z, base.scale.z * 0.75, 1e-6);
    /* A per-joint mask of 0 leaves the joint alone. */
    float zero = 0;
    p = base;
    marey_pose_additive_apply(&d, 1.0f, &zero, 1, &p);
    assert_memory_equal(&p, &base, sizeof p);
    /* A zero reference scale gives ratio 1 rather than inf. */
    marey_transform zr = ref;
    zr.scale.y = 0;
    marey_pose_additive_delta(&zr, &pose, 1, &d);
    assert_true(d.scale.y == 1.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_weights_sum_to_one),
        cmocka_unit_test(test_weights_not_summing_to_one),
        cmocka_unit_test(test_zero_total_falls_back_to_reference),
        cmocka_unit_test(test_masks),
        cmocka_unit_test(test_hemisphere),
        cmocka_unit_test(test_additive_identity),
        cmocka_unit_test(test_additive_known_delta),
    };
    return marey_test_run(tests, NULL, NULL);
}
