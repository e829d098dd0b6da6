/* Forward kinematics: local transforms to model matrices, parents first, and skinning
 * matrices. This file holds the scalar reference and the run-time dispatch; fk_avx2.c
 * holds the AVX2 kernels and fk_avx512.c an AVX-512 local-to-model, checked against
 * these in tests/kin/test_fk.c.
 *
 * Cost: a generic chain would build each local matrix as T · R · S with two 4x4
 * products (128 multiplies) and then multiply by the parent (64 more). Here the local
 * matrix is written directly — the quaternion's rotation matrix (Shoemake's formula from
 * the nine products xx, xy, ... ) with column j scaled by s_j, and t as the last
 * column — and the parent product uses the local matrix's last row (0 0 0 1):
 * M_i = P · L costs 48 multiplies. */
#include "cpu.h"
#include "fk_internal.h"

#include <string.h>

void mareyi_fk_trs_affine(const marey_transform *x, float m[12])
{
    float qx = x->rotation.x, qy = x->rotation.y, qz = x->rotation.z, qw = x->rotation.w;
    float x2 = qx + qx, y2 = qy + qy, z2 = qz + qz;
    float xx = qx * x2, yy = qy * y2, zz = qz * z2;
    float xy = qx * y2, xz = qx * z2, yz = qy * z2;
    float wx = qw * x2, wy = qw * y2, wz = qw * z2;
    float sx = x->scale.x, sy = x->scale.y, sz = x->scale.z;
    m[0] = (1.0f - (yy + zz)) * sx;
    m[1] = (xy + wz) * sx;
    m[2] = (xz - wy) * sx;
    m[3] = (xy - wz) * sy;
    m[4] = (1.0f - (xx + zz)) * sy;
    m[5] = (yz + wx) * sy;
    m[6] = (xz + wy) * sz;
    m[7] = (yz - wx) * sz;
    m[8] = (1.0f - (xx + yy)) * sz;
    m[9] = x->translation.x;
    m[10] = x->translation.y;
    m[11] = x->translation.z;
}

/* out = P · L for a general 4x4 P and an affine L (3x4, implied last row 0 0 0 1). */
static inline void mul_general_affine(const float *p, const float *l, float *out)
{
    for (int c = 0; c < 3; c++)
        for (int r = 0; r < 4; r++)
            out[c * 4 + r] = p[r] * l[c * 3] + p[4 + r] * l[c * 3 + 1] + p[8 + r] * l[c * 3 + 2];
    for (int r = 0; r < 4; r++)
        out[12 + r] = p[r] * l[9] + p[4 + r] * l[10] + p[8 + r] * l[11] + p[12 + r];
}

void mareyi_fk_local_to_model_scalar(const int32_t *parents, const marey_transform *local,
                                     const marey_mat4 *root, uint32_t begin, uint32_t end,
                                     marey_mat4 *model)
{
    for (uint32_t i = begin; i < end; i++) {
        float l[12];
        mareyi_fk_trs_affine(&local[i], l);
        int32_t p = parents[i];
        const float *pm = p >= 0 ? model[p].m : (root ? root->m : NULL);
        float *o = model[i].m;
        if (pm) {
            mul_general_affine(pm, l, o);
        } else {
            for (int c = 0; c < 4; c++) {
                o[c * 4] = l[c * 3];
                o[c * 4 + 1] = l[c * 3 + 1];
                o[c * 4 + 2] = l[c * 3 + 2];
                o[c * 4 + 3] = c == 3 ? 1.0f : 0.0f;
            }
        }
    }
}

void mareyi_fk_skin_matrices_scalar(const marey_mat4 *model, const uint32_t *joints,
                                    const marey_mat4 *inverse_bind, uint32_t count,
                                    marey_mat4 *out)
{
    for (uint32_t k = 0; k < count; k++) {
        const float *a = model[joints ? joints[k] : k].m;
        if (!inverse_bind) {
            out[k] = model[joints ? joints[k] : k];
            continue;
        }
        const float *b = inverse_bind[k].m;
        float o[16];
        for (int c = 0; c < 4; c++)
            for (int r = 0; r < 4; r++)
                o[c * 4 + r] = a[r] * b[c * 4] + a[4 + r] * b[c * 4 + 1] + a[8 + r] * b[c * 4 + 2] +
                               a[12 + r] * b[c * 4 + 3];
        memcpy(out[k].m, o, sizeof o);
    }
}

/* ---- dispatch ---------------------------------------------------------------------------- */
/* By the process-wide SIMD level (src/core/cpu.c). The AVX-512 level has its own
 * local-to-model kernel; the skinning matrices use the AVX2 one at both SIMD levels (a
 * 4x4 product per joint: nothing wider to gain). */

void marey_fk_local_to_model(const marey_skeleton *skeleton, const marey_transform *local,
                             const marey_mat4 *root, uint32_t begin, uint32_t end,
                             marey_mat4 *model)
{
    if (!skeleton || !local || !model) return;
    if (end > skeleton->joint_count) end = skeleton->joint_count;
    if (begin >= end) return;
    switch (mareyi_simd_level()) {
#ifndef MAREY_NO_SIMD
    case MAREY_SIMD_AVX512:
        mareyi_fk_local_to_model_avx512(skeleton->parents, local, root, begin, end, model);
        break;
    case MAREY_SIMD_AVX2:
        mareyi_fk_local_to_model_avx2(skeleton->parents, local, root, begin, end, model);
        break;
#endif
    default: mareyi_fk_local_to_model_scalar(skeleton->parents, local, root, begin, end, model); break;
    }
}

void marey_fk_skin_matrices(const marey_mat4 *model, const uint32_t *joints,
                            const marey_mat4 *inverse_bind, uint32_t count, marey_mat4 *out)
{
    if (!model || !out || !count) return;
#ifndef MAREY_NO_SIMD
    if (mareyi_simd_level() >= MAREY_SIMD_AVX2) {
        mareyi_fk_skin_matrices_avx2(model, joints, inverse_bind, count, out);
        return;
    }
#endif
    mareyi_fk_skin_matrices_scalar(model, joints, inverse_bind, count, out);
}
