/* The analytic two-bone solver (hip–knee–ankle, shoulder–elbow–wrist). */
#include "ik_internal.h"

/* Rotation about a unit axis, as a quaternion (no normalisation of the axis). */
static marey_quat axis_angle(marey_vec3 a, float angle)
{
    float s = sinf(0.5f * angle);
    return marey_quat_make(a.x * s, a.y * s, a.z * s, cosf(0.5f * angle));
}

static float angle_between(marey_vec3 a, marey_vec3 b)
{
    /* atan2(|a × b|, a · b): accurate at 0 and π, where acos of the dot is not. */
    return atan2f(marey_vec3_length(marey_vec3_cross(a, b)), marey_vec3_dot(a, b));
}

static marey_vec3 any_perpendicular(marey_vec3 v)
{
    marey_vec3 a = fabsf(v.x) < 0.9f ? marey_vec3_make(1, 0, 0) : marey_vec3_make(0, 1, 0);
    return marey_vec3_normalize(marey_vec3_cross(v, a));
}

marey_result marey_ik_two_bone_solve(const marey_ik_two_bone *p, marey_quat *root_delta,
                                     marey_quat *mid_delta, marey_vec3 *end_out)
{
    if (!p || !root_delta || !mid_delta) return MAREY_ERROR_INVALID_ARGUMENT;
    marey_vec3 a = p->root, b = p->mid, c = p->end, t = p->target;
    float l1 = marey_vec3_distance(a, b), l2 = marey_vec3_distance(b, c);
    /* Bones shorter than 1e-12 have no direction in float. */
    if (!(l1 > 1e-12f) || !(l2 > 1e-12f)) return MAREY_ERROR_INVALID_ARGUMENT;
    marey_vec3 at = marey_vec3_sub(t, a);
    float d = marey_vec3_length(at);
    float dmax = l1 + l2, dmin = fabsf(l1 - l2);
    marey_result res = MAREY_OK;
    /* A hair inside the extremes (1e-5 of the reach) keeps the law-of-cosines angles
     * away from 0 and π, where their derivative is infinite and float noise flips the
     * bend. */
    float eps = 1e-5f * dmax;
    float dd = d;
    if (p->softness > 0 && d > dmax - p->softness) {
        /* Soft reach: past dmax − s the reach follows dmax − s·e^{−(d − (dmax − s))/s},
         * approaching full extension smoothly rather than reaching it at d = dmax. */
        float s = fminf(p->softness, dmax);
        dd = dmax - s * expf(-(d - (dmax - s)) / s);
    }
    if (d > dmax) res = MAREY_ERROR_UNREACHABLE;
    if (d < dmin) res = MAREY_ERROR_UNREACHABLE;
    dd = marey_clampf(dd, dmin + eps, dmax - eps);
    /* 1. Bend at the mid joint about the current bend-plane normal (a hinge stays a
     * hinge) so that |end − root| = dd: the law of cosines gives the interior angle. */
    marey_vec3 ba = marey_vec3_sub(a, b), bc = marey_vec3_sub(c, b);
    marey_vec3 axis = marey_vec3_cross(ba, bc);
    if (marey_vec3_length(axis) < 1e-6f * l1 * l2) {
        /* Straight (or folded) chain: no plane. Any plane through the pole will do (the
         * twist below turns it to face the pole); without a pole, any plane. */
        axis = p->use_pole ? marey_vec3_cross(ba, marey_vec3_sub(p->pole, a)) : marey_vec3_make(0, 0, 0);
        if (marey_vec3_length(axis) < 1e-6f * l1 * marey_vec3_length(marey_vec3_sub(p->pole, a)) ||
            !p->use_pole)
            axis = any_perpendicular(ba);
    }
    axis = marey_vec3_normalize(axis);
    float beta0 = angle_between(ba, bc);
    float cos_beta1 = (l1 * l1 + l2 * l2 - dd * dd) / (2 * l1 * l2);
    float beta1 = acosf(marey_clampf(cos_beta1, -1, 1));
    /* Rotating bc about ba × bc by a positive angle opens the joint. */
    marey_quat bend = axis_angle(axis, beta1 - beta0);
    marey_vec3 c1 = marey_vec3_add(b, marey_quat_rotate(bend, bc));
    /* 2. Swing the whole chain at the root so the end points at the target. */
    marey_vec3 ac1 = marey_vec3_sub(c1, a);
    marey_quat swing = d > 1e-12f ? marey_quat_from_to(marey_vec3_normalize(ac1), marey_vec3_scale(at, 1.0f / d))
                                  : marey_quat_identity();
    marey_quat root_rot = swing;
    /* 3. Twist about the root→target line so the mid joint faces the pole. */
    if (p->use_pole && d > 1e-12f) {
        marey_vec3 n = marey_vec3_scale(at, 1.0f / d);
        marey_vec3 mb = marey_quat_rotate(swing, marey_vec3_sub(b, a));
        marey_vec3 pp = marey_vec3_sub(p->pole, a);
        marey_vec3 mb_p = marey_vec3_sub(mb, marey_vec3_scale(n, marey_vec3_dot(mb, n)));
        marey_vec3 pp_p = marey_vec3_sub(pp, marey_vec3_scale(n, marey_vec3_dot(pp, n)));
        if (marey_vec3_length(mb_p) > 1e-9f * l1 && marey_vec3_length(pp_p) > 1e-9f * l1) {
            float ang = atan2f(marey_vec3_dot(n, marey_vec3_cross(mb_p, pp_p)), marey_vec3_dot(mb_p, pp_p));
            root_rot = marey_quat_mul(axis_angle(n, ang), swing);
        }
    }
    *root_delta = marey_quat_normalize(root_rot);
    /* The mid joint's model rotation gets the root's delta and then its own bend (the
     * bend axis is taken before the root moves, so it is conjugated by the root delta). */
    *mid_delta = marey_quat_normalize(marey_quat_mul(*root_delta, bend));
    if (end_out) {
        marey_vec3 b2 = marey_vec3_add(a, marey_quat_rotate(*root_delta, marey_vec3_sub(b, a)));
        *end_out = marey_vec3_add(b2, marey_quat_rotate(*mid_delta, bc));
    }
    return res;
}

/* Model rotation and position of joint j (rigid parts; scales folded into offsets). */
static void model_of(const marey_skeleton *s, const marey_transform *pose, const marey_mat4 *root,
                     uint32_t j, marey_quat *rot, marey_vec3 *pos)
{
    marey_ik_frame f;
    double sc[3] = {1, 1, 1};
    uint32_t chain[256], n = 0;
    for (int32_t k = (int32_t)j; k >= 0 && n < 256; k = s->parents[k]) chain[n++] = (uint32_t)k;
    f = marey_ik_frame_identity();
    if (root) {
        marey_transform t;
        if (marey_transform_from_mat4(*root, &t)) {
            f = marey_ik_frame_from_transform(t);
            sc[0] = t.scale.x, sc[1] = t.scale.y, sc[2] = t.scale.z;
        }
    }
    while (n-- > 0) {
        const marey_transform *t = &pose[chain[n]];
        double q[4] = {t->rotation.x, t->rotation.y, t->rotation.z, t->rotation.w};
        double tt[3] = {sc[0] * t->translation.x, sc[1] * t->translation.y, sc[2] * t->translation.z};
        f = marey_ik_frame_mul(f, marey_ik_frame_from_quat(q, tt));
        sc[0] *= t->scale.x, sc[1] *= t->scale.y, sc[2] *= t->scale.z;
    }
    double q[4];
    marey_ik_frame_rotation_quat(&f, q);
    *rot = marey_quat_make((float)q[0], (float)q[1], (float)q[2], (float)q[3]);
    *pos = marey_vec3_make((float)f.t[0], (float)f.t[1], (float)f.t[2]);
}

marey_result marey_ik_two_bone_pose(const marey_skeleton *s, marey_transform *pose,
                                    const marey_mat4 *model_root, uint32_t a, uint32_t b,
                                    uint32_t c, marey_vec3 target, const marey_vec3 *pole,
                                    float softness)
{
    if (!s || !pose || a >= s->joint_count || b >= s->joint_count || c >= s->joint_count ||
        s->parents[b] != (int32_t)a || s->parents[c] != (int32_t)b)
        return MAREY_ERROR_INVALID_ARGUMENT;
    marey_quat ra, rb, rc, rp = marey_quat_identity();
    marey_vec3 pa, pb, pc, pp;
    model_of(s, pose, model_root, a, &ra, &pa);
    model_of(s, pose, model_root, b, &rb, &pb);
    model_of(s, pose, model_root, c, &rc, &pc);
    if (s->parents[a] >= 0) model_of(s, pose, model_root, (uint32_t)s->parents[a], &rp, &pp);
    else if (model_root) {
        marey_transform t;
        if (marey_transform_from_mat4(*model_root, &t)) rp = t.rotation;
    }
    marey_ik_two_bone tb = {0};
    tb.root = pa, tb.mid = pb, tb.end = pc, tb.target = target;
    tb.use_pole = pole != NULL;
    if (pole) tb.pole = *pole;
    tb.softness = softness;
    marey_quat da, db;
    marey_result r = marey_ik_two_bone_solve(&tb, &da, &db, NULL);
    if (r != MAREY_OK && r != MAREY_ERROR_UNREACHABLE) return r;
    /* New model rotations, then back to local: local_a = R_parent⁻¹ R_a',
     * local_b = R_a'⁻¹ R_b'. */
    marey_quat na = marey_quat_normalize(marey_quat_mul(da, ra));
    marey_quat nb = marey_quat_normalize(marey_quat_mul(db, rb));
    pose[a].rotation = marey_quat_normalize(marey_quat_mul(marey_quat_conjugate(rp), na));
    pose[b].rotation = marey_quat_normalize(marey_quat_mul(marey_quat_conjugate(na), nb));
    return r;
}
