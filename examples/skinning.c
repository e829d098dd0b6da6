/* Skinning a bent tube with LBS and DQS: two bones, the second turned 90° and twisted
 * 150°, the skinned vertices of the middle ring printed for both methods. Headless. */
#include "marey/skin.h"

#include <stdio.h>

#define SEG 12
#define RINGS 5

int main(void)
{
    float pos[RINGS * SEG * 3], lbs[RINGS * SEG * 3], dqs[RINGS * SEG * 3];
    uint16_t joints[RINGS * SEG * 2];
    float weights[RINGS * SEG * 2];
    for (int r = 0; r < RINGS; r++)
        for (int s = 0; s < SEG; s++) {
            int v = r * SEG + s;
            float a = 2 * MAREY_PIF * (float)s / SEG, x = 2.0f * (float)r / (RINGS - 1);
            pos[3 * v] = x;
            pos[3 * v + 1] = 0.3f * cosf(a);
            pos[3 * v + 2] = 0.3f * sinf(a);
            float w1 = marey_clampf(x - 0.5f, 0, 1); /* bone 1 takes over across [0.5, 1.5] */
            joints[2 * v] = 0;
            joints[2 * v + 1] = 1;
            weights[2 * v] = 1 - w1;
            weights[2 * v + 1] = w1;
        }
    /* M_1 = T(pivot) R T(-pivot): bend about z and twist about x at the elbow (1, 0, 0) */
    marey_quat q = marey_quat_mul(marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), marey_radians(90)),
                                  marey_quat_from_axis_angle(marey_vec3_make(1, 0, 0), marey_radians(150)));
    marey_mat4 M[2] = {marey_mat4_identity(),
                       marey_mat4_mul(marey_mat4_translation(marey_vec3_make(1, 0, 0)),
                                      marey_mat4_mul(marey_mat4_from_quat(q),
                                                     marey_mat4_translation(marey_vec3_make(-1, 0, 0))))};
    marey_dualquat dq[2];
    marey_skin_dualquats_from_matrices(M, 2, dq, NULL);
    marey_skin_job job = {0};
    job.vertex_count = RINGS * SEG;
    job.influence_count = 2;
    job.joints = joints;
    job.weights = weights;
    job.joint_count = 2;
    job.matrices = M;
    job.dualquats = dq;
    job.in_positions = pos;
    job.out_positions = lbs;
    marey_error err = {0};
    if (marey_skin_validate(&job, MAREY_SKINNING_DQS, true, &err) != MAREY_OK) {
        fprintf(stderr, "invalid job: %s\n", err.message);
        return 1;
    }
    marey_skin_lbs(&job, 0, job.vertex_count);
    job.out_positions = dqs;
    marey_skin_dqs(&job, 0, job.vertex_count);
    printf("kernel: %s\nmiddle ring (x = 1), radius from the ring's centre:\n", marey_simd_level_name(marey_get_simd_level()));
    int mid = RINGS / 2;
    for (int m = 0; m < 2; m++) {
        const float *p = m ? dqs : lbs;
        marey_vec3 c = {0, 0, 0};
        for (int s = 0; s < SEG; s++)
            c = marey_vec3_add(c, marey_vec3_make(p[3 * (mid * SEG + s)], p[3 * (mid * SEG + s) + 1], p[3 * (mid * SEG + s) + 2]));
        c = marey_vec3_scale(c, 1.0f / SEG);
        float rmin = 1e9f, rmax = 0;
        for (int s = 0; s < SEG; s++) {
            const float *v = p + 3 * (mid * SEG + s);
            float r = marey_vec3_distance(marey_vec3_make(v[0], v[1], v[2]), c);
            rmin = fminf(rmin, r);
            rmax = fmaxf(rmax, r);
        }
        printf("  %s: radius %.3f .. %.3f (rest 0.300)\n", m ? "DQS" : "LBS", rmin, rmax);
    }
    return 0;
}
