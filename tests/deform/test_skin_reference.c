/* The scalar reference kernels on an analytic case: joint 0 the identity, joint 1 a
 * quarter turn about z, a vertex at (1, 0, 0) held half by each. LBS averages the two
 * positions, (1,0,0) and (0,1,0), to (0.5, 0.5, 0) — the chord, shortened to |0.707|, the
 * candy-wrapper loss; DQS blends the rotations to an eighth of a turn, (cos 45°, sin 45°,
 * 0), keeping the length. Vertices outside [begin, end) are not written. */
#include "test_common.h"

#include "marey/math.h"
#include "marey/skin.h"

#include <string.h>

/* Float math on unit-sized values: a few ulps of 1 (2^-23 ≈ 1.2e-7) per operation. */
#define TOL 1e-6

static void setup_job(marey_skin_job *job, marey_mat4 *mats, marey_dualquat *dqs,
                      const float *in, float *out, const float *nin, float *nout,
                      const uint16_t *joints, const float *weights)
{
    mats[0] = marey_mat4_identity();
    marey_transform t = {{0, 0, 0}, marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 1.5707963f),
                         {1, 1, 1}};
    mats[1] = marey_transform_to_mat4(t);
    /* A rigid palette: no stretch (the call says so by returning false). */
    assert_false(marey_skin_dualquats_from_matrices(mats, 2, dqs, NULL));
    memset(job, 0, sizeof *job);
    job->vertex_count = 2;
    job->influence_count = 2;
    job->joints = joints;
    job->weights = weights;
    job->joint_count = 2;
    job->matrices = mats;
    job->dualquats = dqs;
    job->in_positions = in;
    job->out_positions = out;
    job->in_normals = nin;
    job->out_normals = nout;
}

static void test_lbs_and_dqs_reference(void **state)
{
    (void)state;
    const float in[6] = {1, 0, 0, 1, 0, 0}, nin[6] = {1, 0, 0, 1, 0, 0};
    const uint16_t joints[4] = {0, 1, 0, 1};
    const float weights[4] = {0.5f, 0.5f, 0.5f, 0.5f};
    float out[6], nout[6];
    marey_mat4 mats[2];
    marey_dualquat dqs[2];
    marey_skin_job job;
    setup_job(&job, mats, dqs, in, out, nin, nout, joints, weights);
    assert_int_equal(marey_skin_validate(&job, MAREY_SKINNING_LBS, true, NULL), MAREY_OK);

    for (int i = 0; i < 6; i++) out[i] = nout[i] = -9.0f;
    marey_skin_lbs_reference(&job, 0, 1); /* the first vertex only */
    assert_near(out[0], 0.5, TOL);
    assert_near(out[1], 0.5, TOL);
    assert_near(out[2], 0.0, TOL);
    /* Normals are renormalised after the blend: (0.5, 0.5, 0) / |.|. */
    assert_near(nout[0], 0.70710678, TOL);
    assert_near(nout[1], 0.70710678, TOL);
    assert_near(out[3], -9.0, 0); /* outside [0, 1): untouched */

    for (int i = 0; i < 6; i++) out[i] = nout[i] = -9.0f;
    marey_skin_dqs_reference(&job, 0, 2);
    for (int v = 0; v < 2; v++) {
        assert_near(out[3 * v + 0], 0.70710678, TOL);
        assert_near(out[3 * v + 1], 0.70710678, TOL);
        assert_near(out[3 * v + 2], 0.0, TOL);
        assert_near(nout[3 * v + 0], 0.70710678, TOL);
        assert_near(nout[3 * v + 1], 0.70710678, TOL);
    }
    /* The dispatched kernels agree with the references (whatever SIMD level runs). */
    float ref[6];
    memcpy(ref, out, sizeof ref);
    marey_skin_run(&job, MAREY_SKINNING_DQS, 0, 2);
    for (int i = 0; i < 6; i++) assert_near(out[i], ref[i], TOL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lbs_and_dqs_reference),
    };
    return marey_test_run(tests, NULL, NULL);
}
