/* Pose blending and additive animation (see skeleton.h for the rules). */
#include "marey/skeleton.h"

#include "internal.h"

#include <math.h>

static marey_transform identity_transform(void)
{
    marey_transform t = {{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}};
    return t;
}

/* Accumulators for one joint. */
typedef struct blend_acc {
    marey_vec3 t, s;
    marey_quat q;
    float w;
} blend_acc;

static inline void acc_add(blend_acc *a, const marey_transform *x, float w)
{
    a->t = marey_vec3_add(a->t, marey_vec3_scale(x->translation, w));
    a->s = marey_vec3_add(a->s, marey_vec3_scale(x->scale, w));
    /* Keep every term on the running sum's hemisphere (q ~ -q): the sum then only grows
     * and its normalisation is well defined. */
    float sw = marey_quat_dot(a->q, x->rotation) < 0.0f ? -w : w;
    a->q = marey_quat_add(a->q, marey_quat_scale(x->rotation, sw));
    a->w += w;
}

marey_result marey_pose_blend(const marey_blend_layer *layers, uint32_t layer_count,
                              const marey_transform *reference, float threshold,
                              uint32_t joint_count, marey_transform *out)
{
    if (!out && joint_count) return MAREY_ERROR_INVALID_ARGUMENT;
    if (layer_count && !layers) return MAREY_ERROR_INVALID_ARGUMENT;
    for (uint32_t l = 0; l < layer_count; l++)
        if (!layers[l].pose && joint_count) return MAREY_ERROR_INVALID_ARGUMENT;
    if (!(threshold > 0.0f)) threshold = 0.0f; /* also NaN */
    for (uint32_t j = 0; j < joint_count; j++) {
        blend_acc a = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0, 0}, 0.0f};
        for (uint32_t l = 0; l < layer_count; l++) {
            float w = layers[l].weight;
            if (layers[l].joint_weights) w *= layers[l].joint_weights[j];
            if (!(w > 0.0f)) continue; /* negative, zero and NaN weights contribute nothing */
            acc_add(&a, &layers[l].pose[j], w);
        }
        marey_transform ref = reference ? reference[j] : identity_transform();
        if (a.w < threshold)
            acc_add(&a, &ref, threshold - a.w);
        if (!(a.w > 0.0f)) {
            out[j] = ref;
            continue;
        }
        float inv = 1.0f / a.w;
        marey_transform r;
        r.translation = marey_vec3_scale(a.t, inv);
        r.scale = marey_vec3_scale(a.s, inv);
        r.rotation = marey_quat_normalize(a.q);
        out[j] = r;
    }
    return MAREY_OK;
}

void marey_pose_additive_delta(const marey_transform *reference, const marey_transform *pose,
                               uint32_t joint_count, marey_transform *delta)
{
    if (!reference || !pose || !delta) return;
    for (uint32_t j = 0; j < joint_count; j++) {
        marey_transform r = reference[j], p = pose[j], d;
        d.translation = marey_vec3_sub(p.translation, r.translation);
        /* q_ref⁻¹ q; for unit q_ref the conjugate is the inverse, and a reference that is
         * slightly off unit length is what marey_quat_inverse is for. */
        marey_quat q = marey_quat_normalize(marey_quat_mul(marey_quat_inverse(r.rotation), p.rotation));
        d.rotation = q.w < 0.0f ? marey_quat_negate(q) : q;
        d.scale.x = r.scale.x != 0.0f ? p.scale.x / r.scale.x : 1.0f;
        d.scale.y = r.scale.y != 0.0f ? p.scale.y / r.scale.y : 1.0f;
        d.scale.z = r.scale.z != 0.0f ? p.scale.z / r.scale.z : 1.0f;
        delta[j] = d;
    }
}

void marey_pose_additive_apply(const marey_transform *delta, float weight,
                               const float *joint_weights, uint32_t joint_count,
                               marey_transform *pose)
{
    if (!delta || !pose) return;
    for (uint32_t j = 0; j < joint_count; j++) {
        float w = joint_weights ? weight * joint_weights[j] : weight;
        if (w == 0.0f) continue; /* exactly nothing, not a normalisation round trip */
        const marey_transform *d = &delta[j];
        marey_transform *p = &pose[j];
        p->translation = marey_vec3_add(p->translation, marey_vec3_scale(d->translation, w));
        marey_quat dq = d->rotation;
        if (w != 1.0f) {
            /* nlerp(identity, dq, w) on the shorter arc: the identity's hemisphere is
             * w >= 0, so dq is flipped there first. */
            if (dq.w < 0.0f) dq = marey_quat_negate(dq);
            dq = marey_quat_normalize(marey_quat_make(w * dq.x, w * dq.y, w * dq.z,
                                                      (1.0f - w) + w * dq.w));
        }
        p->rotation = marey_quat_mul(p->rotation, dq);
        p->scale.x *= 1.0f + (d->scale.x - 1.0f) * w;
        p->scale.y *= 1.0f + (d->scale.y - 1.0f) * w;
        p->scale.z *= 1.0f + (d->scale.z - 1.0f) * w;
    }
}
