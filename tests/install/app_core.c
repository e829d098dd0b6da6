/* A runtime's use of marey-core alone, built against the installed package: a two-joint
 * skeleton made in code, a clip that bends its second joint, clip sampling, forward
 * kinematics, two-bone IK and linear-blend and dual-quaternion skinning, each checked
 * against its closed-form value. Exits 0 when every value matches, 1 otherwise.
 *
 * Tolerance: every value is O(1) (lengths up to 2) and comes out of a few dozen float
 * operations, each rounding by at most 2^-24 relative (6e-8), so rounding stays below
 * about 2e-6; the clip's LINEAR rotation is Eberly's slerp polynomial, within 1e-6 of
 * the exact slerp (marey/skeleton.h). 1e-5 leaves a margin over both and is still far
 * below any real error (a wrong joint or weight moves a point by 0.1 or more). */
#include <marey/core.h>
#include <marey/kinematics.h>
#include <marey/skeleton.h>
#include <marey/skin.h>

#include <math.h>
#include <stdio.h>

#define TOL 1e-5f

static int failures;

static void check(const char *what, float got, float want)
{
    if (!(fabsf(got - want) <= TOL)) {
        fprintf(stderr, "app_core: %s = %.7f, expected %.7f\n", what, (double)got, (double)want);
        failures++;
    }
}

static void check3(const char *what, marey_vec3 got, marey_vec3 want)
{
    char name[96];
    snprintf(name, sizeof name, "%s.x", what);
    check(name, got.x, want.x);
    snprintf(name, sizeof name, "%s.y", what);
    check(name, got.y, want.y);
    snprintf(name, sizeof name, "%s.z", what);
    check(name, got.z, want.z);
}

static marey_vec3 column3(const marey_mat4 *m, int c)
{
    return marey_vec3_make(m->m[4 * c], m->m[4 * c + 1], m->m[4 * c + 2]);
}

int main(void)
{
    /* root at the origin, elbow 1 along x; the bone beyond the elbow is 1 long too. */
    int32_t parents[2] = {-1, 0};
    char *names[2] = {"root", "elbow"};
    marey_transform rest[2] = {
        {{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}},
        {{1, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}},
    };
    marey_skeleton skel = {2, parents, names, rest, NULL};
    marey_error err = {0};
    if (marey_skeleton_validate(&skel, &err) != MAREY_OK) {
        fprintf(stderr, "app_core: skeleton: %s\n", err.message);
        return 1;
    }

    /* The elbow turns from 0 to 90 degrees about z over one second (LINEAR: slerp). */
    const float half = 0.70710678f; /* sin 45 = cos 45 */
    float times[2] = {0, 1};
    float keys[8] = {0, 0, 0, 1, 0, 0, half, half};
    marey_track track = {1, MAREY_TRACK_ROTATION,
                         {MAREY_CURVE_QUAT, 4, 2, times, keys, NULL, NULL, NULL, NULL,
                          MAREY_INTERP_LINEAR, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT}};
    marey_clip clip = {"bend", 0, 1, &track};
    clip.duration = marey_clip_compute_duration(&clip);
    check("clip duration", clip.duration, 1.0f);
    if (marey_clip_validate(&clip, skel.joint_count, NULL, &err) != MAREY_OK) {
        fprintf(stderr, "app_core: clip: %s\n", err.message);
        return 1;
    }

    /* Sampling at 0.5 s: slerp halfway, 45 degrees about z: (0, 0, sin 22.5, cos 22.5). */
    marey_curve_cursor cursors[1] = {{0}};
    marey_transform pose[2];
    marey_skeleton_rest_pose(&skel, pose);
    if (marey_clip_sample(&clip, 0.5f, MAREY_CLIP_CLAMP, cursors, pose, 2, NULL) != MAREY_OK) {
        fprintf(stderr, "app_core: marey_clip_sample failed\n");
        return 1;
    }
    const float s22 = 0.38268343f, c22 = 0.92387953f;
    check("sampled rotation z", pose[1].rotation.z, s22);
    check("sampled rotation w", pose[1].rotation.w, c22);

    /* FK: the elbow stays at (1, 0, 0) with its x axis turned to (cos 45, sin 45, 0); the
     * tip, 1 along the elbow's x, lands at (1 + cos 45, sin 45, 0). */
    marey_mat4 model[2];
    marey_fk_local_to_model(&skel, pose, NULL, 0, 2, model);
    check3("elbow position", column3(&model[1], 3), marey_vec3_make(1, 0, 0));
    check3("elbow x axis", column3(&model[1], 0), marey_vec3_make(half, half, 0));
    marey_vec3 tip = marey_mat4_transform_point(model[1], marey_vec3_make(1, 0, 0));
    check3("tip", tip, marey_vec3_make(1 + half, half, 0));

    /* Two-bone IK from that bent pose to a target at distance d = 1.5 from the root:
     * the end reaches the target, both bones keep length 1, and the interior angle at
     * the elbow obeys the law of cosines, cos = (1 + 1 - d^2) / 2 = -0.125. */
    marey_ik_two_bone tb = {0};
    tb.root = marey_vec3_make(0, 0, 0);
    tb.mid = column3(&model[1], 3);
    tb.end = tip;
    tb.target = marey_vec3_make(0.9f, 1.2f, 0);
    marey_quat root_delta, mid_delta;
    marey_vec3 end_out;
    if (marey_ik_two_bone_solve(&tb, &root_delta, &mid_delta, &end_out) != MAREY_OK) {
        fprintf(stderr, "app_core: marey_ik_two_bone_solve failed\n");
        return 1;
    }
    marey_vec3 mid2 = marey_vec3_add(tb.root, marey_quat_rotate(root_delta, marey_vec3_sub(tb.mid, tb.root)));
    marey_vec3 end2 = marey_vec3_add(mid2, marey_quat_rotate(mid_delta, marey_vec3_sub(tb.end, tb.mid)));
    check3("IK end", end_out, tb.target);
    check3("IK end (deltas applied)", end2, tb.target);
    check("IK upper bone", marey_vec3_distance(mid2, tb.root), 1.0f);
    check("IK lower bone", marey_vec3_distance(end2, mid2), 1.0f);
    check("IK elbow cosine",
          marey_vec3_dot(marey_vec3_sub(tb.root, mid2), marey_vec3_sub(end2, mid2)), -0.125f);

    /* Skinning with the sampled pose. Bind pose = rest pose, so M_j = model_j · B_j⁻¹ is
     * the identity for the root and the 45-degree turn about (1, 0, 0) for the elbow. */
    marey_mat4 inverse_bind[2], bind[2], skin[2];
    marey_fk_local_to_model(&skel, rest, NULL, 0, 2, bind);
    for (int j = 0; j < 2; j++)
        if (!marey_mat4_inverse(bind[j], &inverse_bind[j])) return 1;
    marey_fk_skin_matrices(model, NULL, inverse_bind, 2, skin);
    /* v0 on the root, v1 on the elbow, v2 and v3 shared half and half. */
    float in[4 * 3] = {0.5f, 0, 0, 2, 0, 0, 1, 0, 0, 1.5f, 0, 0};
    uint16_t joints[4 * 2] = {0, 1, 1, 0, 0, 1, 0, 1};
    float weights[4 * 2] = {1, 0, 1, 0, 0.5f, 0.5f, 0.5f, 0.5f};
    float lbs[4 * 3], dqs[4 * 3];
    marey_dualquat dq[2];
    marey_skin_dualquats_from_matrices(skin, 2, dq, NULL);
    marey_skin_job job = {0};
    job.vertex_count = 4;
    job.influence_count = 2;
    job.joints = joints;
    job.weights = weights;
    job.joint_count = 2;
    job.matrices = skin;
    job.dualquats = dq;
    job.in_positions = in;
    job.out_positions = lbs;
    if (marey_skin_validate(&job, MAREY_SKINNING_DQS, true, &err) != MAREY_OK) {
        fprintf(stderr, "app_core: skin job: %s\n", err.message);
        return 1;
    }
    marey_skin_run(&job, MAREY_SKINNING_LBS, 0, job.vertex_count);
    job.out_positions = dqs;
    marey_skin_run(&job, MAREY_SKINNING_DQS, 0, job.vertex_count);
    /* LBS: v1 = (1 + cos 45, sin 45, 0); v2 is on the pivot; v3 averages (1.5, 0, 0) and
     * its turned image (1 + 0.5 cos 45, 0.5 sin 45, 0): (1.25 + 0.25 cos 45, 0.25 sin 45). */
    check3("LBS v0", marey_vec3_make(lbs[0], lbs[1], lbs[2]), marey_vec3_make(0.5f, 0, 0));
    check3("LBS v1", marey_vec3_make(lbs[3], lbs[4], lbs[5]), marey_vec3_make(1 + half, half, 0));
    check3("LBS v2", marey_vec3_make(lbs[6], lbs[7], lbs[8]), marey_vec3_make(1, 0, 0));
    check3("LBS v3", marey_vec3_make(lbs[9], lbs[10], lbs[11]),
           marey_vec3_make(1.25f + 0.25f * half, 0.25f * half, 0));
    /* DQS blends the two rigid motions into the half turn, 22.5 degrees about the pivot:
     * v3 = (1 + 0.5 cos 22.5, 0.5 sin 22.5, 0) (Kavan et al. 2008: the blend of rotations
     * about one centre is the rotation by the blended angle). */
    check3("DQS v1", marey_vec3_make(dqs[3], dqs[4], dqs[5]), marey_vec3_make(1 + half, half, 0));
    check3("DQS v3", marey_vec3_make(dqs[9], dqs[10], dqs[11]),
           marey_vec3_make(1 + 0.5f * c22, 0.5f * s22, 0));

    if (failures) {
        fprintf(stderr, "app_core: %d values wrong\n", failures);
        return 1;
    }
    printf("app_core: marey %s: sampling, FK, IK, LBS and DQS match their closed forms\n",
           marey_version_string());
    return 0;
}
