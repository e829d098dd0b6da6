/* Ordering a skinned mesh by joints once, at load, so that the SIMD kernels blend most
 * blocks of vertices by broadcast: a tube of four bones, its vertices in the order an
 * export might give (by first use in the triangle strip, the influences ranked by weight),
 * reordered with its index buffer remapped; both orders skinned by LBS, and each
 * triangle's corners compared. Headless. */
#include "marey/skin.h"

#include <stdio.h>
#include <stdlib.h>

#define SEG 48   /* vertices around a ring */
#define RINGS 64 /* rings along x, from 0 to 4 */
#define BONES 4
#define C 4
#define N (SEG * RINGS)

int main(void)
{
    static float pos[N * 3], nrm[N * 3], weights[N * C];
    static uint16_t joints[N * C];
    static uint32_t indices[(RINGS - 1) * SEG * 6], file_index[N];
    uint32_t index_count = 0, vertices = 0;
    /* Triangles of the strip between rings r and r + 1, on ring-major ids r · SEG + s;
     * the file numbers the vertices in their order of first use, as exporters do, so
     * that consecutive vertices alternate between two rings. */
    for (uint32_t i = 0; i < N; i++) file_index[i] = UINT32_MAX;
    for (int r = 0; r + 1 < RINGS; r++)
        for (int s = 0; s < SEG; s++) {
            uint32_t a = (uint32_t)(r * SEG + s), b = (uint32_t)(r * SEG + (s + 1) % SEG);
            uint32_t c = a + SEG, d = b + SEG;
            const uint32_t tri[6] = {a, c, b, b, c, d};
            for (int i = 0; i < 6; i++) {
                if (file_index[tri[i]] == UINT32_MAX) file_index[tri[i]] = vertices++;
                indices[index_count++] = file_index[tri[i]];
            }
        }
    for (int r = 0; r < RINGS; r++)
        for (int s = 0; s < SEG; s++) {
            const uint32_t v = file_index[r * SEG + s];
            const float a = 2 * MAREY_PIF * (float)s / SEG, x = 4.0f * (float)r / (RINGS - 1);
            pos[3 * v] = x;
            pos[3 * v + 1] = 0.3f * cosf(a);
            pos[3 * v + 2] = 0.3f * sinf(a);
            nrm[3 * v] = 0;
            nrm[3 * v + 1] = cosf(a);
            nrm[3 * v + 2] = sinf(a);
            /* bone b's weight falls off linearly from its middle, x = b + 0.5, to 0 at
             * 1.5 from it, and varies around the ring (as a shoulder's top and bottom
             * follow different bones);
             * the four slots ranked by weight, as exporters write them, so that
             * neighbours with the same bones list them in different orders */
            float w[BONES], sum = 0;
            for (int b = 0; b < BONES; b++) {
                w[b] = fmaxf(0.0f, 1.5f - fabsf(x - ((float)b + 0.5f))) * (1.0f + 0.9f * cosf(a + 2.0f * (float)b));
                sum += w[b];
            }
            for (int k = 0; k < C; k++) {
                int best = 0;
                for (int b = 1; b < BONES; b++)
                    if (w[b] > w[best]) best = b;
                joints[v * C + k] = (uint16_t)best;
                weights[v * C + k] = fmaxf(w[best], 0.0f) / sum;
                w[best] = -1.0f;
            }
        }

    /* The pose: each bone turned about z at its root, x = b, by 20° more than the last. */
    marey_mat4 M[BONES];
    marey_mat4 chain = marey_mat4_identity();
    for (int b = 0; b < BONES; b++) {
        marey_vec3 root = marey_vec3_make((float)b, 0, 0);
        marey_mat4 turn = marey_mat4_mul(marey_mat4_translation(root),
                                         marey_mat4_mul(marey_mat4_from_quat(marey_quat_from_axis_angle(
                                                            marey_vec3_make(0, 0, 1), marey_radians(20))),
                                                        marey_mat4_translation(marey_vec3_neg(root))));
        chain = marey_mat4_mul(chain, turn);
        M[b] = chain;
    }

    /* Once, at load: influences by joint, the vertex order, every stream through it. */
    static float opos[N * 3], onrm[N * 3], oweights[N * C];
    static uint16_t ojoints[N * C];
    static uint32_t order[N], inverse[N], oindices[(RINGS - 1) * SEG * 6];
    const uint32_t block = marey_skin_block_vertices();
    const uint32_t shared_before = marey_skin_shared_joint_blocks(joints, N, C, block);
    static uint16_t sjoints[N * C];
    static float sweights[N * C];
    for (int i = 0; i < N * C; i++) {
        sjoints[i] = joints[i];
        sweights[i] = weights[i];
    }
    marey_error err = {0};
    if (marey_skin_influences_sort_by_joint(sjoints, sweights, N, C) != MAREY_OK ||
        marey_skin_order_by_joints(sjoints, N, C, NULL, order, &err) != MAREY_OK ||
        marey_skin_order_invert(order, N, inverse) != MAREY_OK ||
        marey_skin_order_apply(order, N, pos, 0, 12, opos, 0) != MAREY_OK ||
        marey_skin_order_apply(order, N, nrm, 0, 12, onrm, 0) != MAREY_OK ||
        marey_skin_order_apply(order, N, sjoints, 0, 2 * C, ojoints, 0) != MAREY_OK ||
        marey_skin_order_apply(order, N, sweights, 0, 4 * C, oweights, 0) != MAREY_OK) {
        fprintf(stderr, "ordering failed: %s\n", err.message[0] ? err.message : "invalid argument");
        return 1;
    }
    for (uint32_t i = 0; i < index_count; i++) oindices[i] = inverse[indices[i]];
    const uint32_t shared_after = marey_skin_shared_joint_blocks(ojoints, N, C, block);

    /* Every frame: skin either mesh the same way. */
    static float out[N * 3], out_normals[N * 3], oout[N * 3], oout_normals[N * 3];
    marey_skin_job job = {0};
    job.vertex_count = N;
    job.influence_count = C;
    job.joints = joints;
    job.weights = weights;
    job.joint_count = BONES;
    job.matrices = M;
    job.in_positions = pos;
    job.in_normals = nrm;
    job.out_positions = out;
    job.out_normals = out_normals;
    if (marey_skin_validate(&job, MAREY_SKINNING_LBS, true, &err) != MAREY_OK) {
        fprintf(stderr, "invalid job: %s\n", err.message);
        return 1;
    }
    marey_skin_lbs(&job, 0, N);
    marey_skin_job ojob = job;
    ojob.joints = ojoints;
    ojob.weights = oweights;
    ojob.in_positions = opos;
    ojob.in_normals = onrm;
    ojob.out_positions = oout;
    ojob.out_normals = oout_normals;
    marey_skin_lbs(&ojob, 0, N);

    /* The same triangles: corner i of the file's mesh against corner i of the ordered one.
     * Sorting the influences reorders each sum of four products: float rounding, a few
     * ulps of the tube's size (~4). */
    float worst = 0;
    for (uint32_t i = 0; i < index_count; i++)
        for (int c = 0; c < 3; c++) {
            worst = fmaxf(worst, fabsf(out[3 * indices[i] + c] - oout[3 * oindices[i] + c]));
            worst = fmaxf(worst, fabsf(out_normals[3 * indices[i] + c] - oout_normals[3 * oindices[i] + c]));
        }
    printf("kernel %s, blocks of %u vertices sharing their joints: %u of %u in the file's order, %u ordered\n",
           marey_simd_level_name(marey_get_simd_level()), block, shared_before, N / block, shared_after);
    printf("largest difference between the two orders, corner by corner: %.2e\n", worst);
    return worst <= 1e-5f ? 0 : 1;
}
