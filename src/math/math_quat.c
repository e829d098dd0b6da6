/* Quaternions (rotation, conversions, exp/log, interpolation), Rodrigues' formula and
 * dual quaternions. Conventions in include/marey/math.h: {x, y, z, w}, w scalar. */
#include "marey/math.h"

/* gcc's SLP vectoriser packs these 4-float structs into SSE registers although the ABI
 * passes them as two 8-byte halves; every call then pays a store-forwarding stall
 * (two 8-byte stores read back as one 16-byte load), which tripled the cost of nlerp
 * in bench/bench_math.c. Scalar code is faster here. */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("no-tree-slp-vectorize")
#endif

#include <stddef.h>

#define M3(a, r, c) ((a).m[(c) * 3 + (r)])

static marey_vec3 qv(marey_quat q) { return marey_vec3_make(q.x, q.y, q.z); }
static marey_quat quat_sub(marey_quat a, marey_quat b)
{
    return marey_quat_make(a.x - b.x, a.y - b.y, a.z - b.z, a.w - b.w);
}

marey_quat marey_quat_normalize(marey_quat q)
{
    float l2 = marey_quat_dot(q, q);
    /* Same threshold as marey_vec3_normalize_or: below 1e-30 the square root of the
     * squared length has lost its meaning in float. */
    if (!(l2 > 1e-30f) || !isfinite(l2)) return marey_quat_identity();
    return marey_quat_scale(q, 1.0f / sqrtf(l2));
}

marey_quat marey_quat_inverse(marey_quat q)
{
    float l2 = marey_quat_dot(q, q);
    if (!(l2 > 1e-30f) || !isfinite(l2)) return marey_quat_identity();
    return marey_quat_scale(marey_quat_conjugate(q), 1.0f / l2);
}

marey_vec3 marey_quat_rotate(marey_quat q, marey_vec3 v)
{
    /* t = 2 u × v;  v' = v + w t + u × t  (the expansion of q v q* for unit q). */
    marey_vec3 u = qv(q);
    marey_vec3 t = marey_vec3_scale(marey_vec3_cross(u, v), 2.0f);
    return marey_vec3_add(marey_vec3_add(v, marey_vec3_scale(t, q.w)), marey_vec3_cross(u, t));
}

marey_quat marey_quat_from_axis_angle(marey_vec3 axis, float angle)
{
    marey_vec3 n = marey_vec3_normalize_or(axis, marey_vec3_make(0, 0, 0));
    if (n.x == 0 && n.y == 0 && n.z == 0) return marey_quat_identity();
    float s = sinf(0.5f * angle);
    return marey_quat_make(n.x * s, n.y * s, n.z * s, cosf(0.5f * angle));
}

void marey_quat_to_axis_angle(marey_quat q, marey_vec3 *axis, float *angle)
{
    q = marey_quat_normalize(q);
    if (q.w < 0) q = marey_quat_negate(q); /* the shorter of q and -q: angle <= π */
    float s = marey_vec3_length(qv(q));
    /* atan2 keeps full relative precision at both ends, where acos(w) loses it near 0. */
    float a = 2.0f * atan2f(s, q.w);
    marey_vec3 n = s > 0 ? marey_vec3_scale(qv(q), 1.0f / s) : marey_vec3_make(1, 0, 0);
    if (axis) *axis = n;
    if (angle) *angle = s > 0 ? a : 0.0f;
}

marey_mat3 marey_quat_to_mat3(marey_quat q)
{
    /* With s = 2/|q|² the result is the rotation of q/|q| for any non-zero q, so
     * slightly denormalised inputs still give an orthonormal matrix. q and -q enter
     * only through products of pairs, hence give the same matrix. */
    float l2 = marey_quat_dot(q, q);
    if (!(l2 > 1e-30f) || !isfinite(l2)) return marey_mat3_identity();
    float s = 2.0f / l2;
    float xx = q.x * q.x * s, yy = q.y * q.y * s, zz = q.z * q.z * s;
    float xy = q.x * q.y * s, xz = q.x * q.z * s, yz = q.y * q.z * s;
    float wx = q.w * q.x * s, wy = q.w * q.y * s, wz = q.w * q.z * s;
    marey_mat3 r;
    M3(r, 0, 0) = 1 - (yy + zz);
    M3(r, 1, 1) = 1 - (xx + zz);
    M3(r, 2, 2) = 1 - (xx + yy);
    M3(r, 0, 1) = xy - wz;
    M3(r, 1, 0) = xy + wz;
    M3(r, 0, 2) = xz + wy;
    M3(r, 2, 0) = xz - wy;
    M3(r, 1, 2) = yz - wx;
    M3(r, 2, 1) = yz + wx;
    return r;
}

marey_quat marey_quat_from_mat3(marey_mat3 m)
{
    /* Shepperd 1978. From R(q): 4w² = 1 + tr, 4x² = 1 + 2 m00 − tr, ... and the
     * off-diagonal sums/differences give 4wx, 4xy, ...; dividing by the largest of
     * w, x, y, z (chosen by comparing tr, m00, m11, m22) keeps the divisor >= ½ so
     * no 180° turn or near-identity loses precision. */
    float m00 = M3(m, 0, 0), m11 = M3(m, 1, 1), m22 = M3(m, 2, 2);
    float tr = m00 + m11 + m22;
    marey_quat q;
    if (tr >= m00 && tr >= m11 && tr >= m22) {
        float r = sqrtf(1.0f + tr);
        float k = 0.5f / r;
        q = marey_quat_make((M3(m, 2, 1) - M3(m, 1, 2)) * k, (M3(m, 0, 2) - M3(m, 2, 0)) * k,
                            (M3(m, 1, 0) - M3(m, 0, 1)) * k, 0.5f * r);
    } else if (m00 >= m11 && m00 >= m22) {
        float r = sqrtf(fmaxf(1.0f + m00 - m11 - m22, 0.0f));
        float k = 0.5f / r;
        q = marey_quat_make(0.5f * r, (M3(m, 0, 1) + M3(m, 1, 0)) * k,
                            (M3(m, 0, 2) + M3(m, 2, 0)) * k, (M3(m, 2, 1) - M3(m, 1, 2)) * k);
    } else if (m11 >= m22) {
        float r = sqrtf(fmaxf(1.0f - m00 + m11 - m22, 0.0f));
        float k = 0.5f / r;
        q = marey_quat_make((M3(m, 0, 1) + M3(m, 1, 0)) * k, 0.5f * r,
                            (M3(m, 1, 2) + M3(m, 2, 1)) * k, (M3(m, 0, 2) - M3(m, 2, 0)) * k);
    } else {
        float r = sqrtf(fmaxf(1.0f - m00 - m11 + m22, 0.0f));
        float k = 0.5f / r;
        q = marey_quat_make((M3(m, 0, 2) + M3(m, 2, 0)) * k, (M3(m, 1, 2) + M3(m, 2, 1)) * k,
                            0.5f * r, (M3(m, 1, 0) - M3(m, 0, 1)) * k);
    }
    if (q.w < 0) q = marey_quat_negate(q);
    /* A matrix that is slightly off orthonormal gives a slightly non-unit q. */
    return marey_quat_normalize(q);
}

marey_quat marey_quat_exp(marey_quat q)
{
    /* exp(v, w) = e^w (sin|v| v/|v|, cos|v|). sin θ/θ is taken from its series below
     * θ = 1e-4, where 1 − θ²/6 is exact to float precision and the division would
     * turn 0/0 into NaN. */
    marey_vec3 v = qv(q);
    float th = marey_vec3_length(v);
    float k = th > 1e-4f ? sinf(th) / th : 1.0f - th * th / 6.0f;
    float e = q.w != 0 ? expf(q.w) : 1.0f;
    return marey_quat_make(v.x * k * e, v.y * k * e, v.z * k * e, cosf(th) * e);
}

marey_quat marey_quat_log(marey_quat q)
{
    /* log(q) = (atan2(|v|, w) v/|v|, ln|q|); for unit q that is (θ n, 0), θ in [0, π].
     * The zero quaternion (whose log is −∞) is treated as the identity, as in
     * marey_quat_normalize, and gives 0. */
    float l2 = marey_quat_dot(q, q);
    if (!(l2 > 1e-30f) || !isfinite(l2)) return marey_quat_make(0, 0, 0, 0);
    marey_vec3 v = qv(q);
    float s = marey_vec3_length(v);
    float th = atan2f(s, q.w);
    /* θ/sin θ → 1 as s → 0 with w > 0; for w < 0 and s = 0 (q = −1) the axis is
     * undefined and the log is taken about x, any axis giving exp = −1. */
    marey_vec3 r;
    if (s > 1e-30f)
        r = marey_vec3_scale(v, th / s);
    else
        r = q.w > 0 ? marey_vec3_make(0, 0, 0) : marey_vec3_make(MAREY_PIF, 0, 0);
    float lw = 0.5f * logf(l2);
    /* |q| = 1 within float rounding: report exactly 0 rather than ±6e-8. */
    if (fabsf(lw) < 2.5e-7f) lw = 0;
    return marey_quat_make(r.x, r.y, r.z, lw);
}

marey_quat marey_quat_pow(marey_quat q, float t)
{
    return marey_quat_exp(marey_quat_scale(marey_quat_log(q), t));
}

marey_quat marey_quat_from_to(marey_vec3 a, marey_vec3 b)
{
    marey_vec3 zero = marey_vec3_make(0, 0, 0);
    a = marey_vec3_normalize_or(a, zero);
    b = marey_vec3_normalize_or(b, zero);
    if ((a.x == 0 && a.y == 0 && a.z == 0) || (b.x == 0 && b.y == 0 && b.z == 0))
        return marey_quat_identity();
    marey_vec3 c = marey_vec3_cross(a, b);
    float s = marey_vec3_length(c), d = marey_vec3_dot(a, b);
    /* Within ~1e-6 rad of antipodal the cross product is rounding noise (unit floats
     * carry ~6e-8 each): turn 180° about a vector perpendicular to a. */
    if (d < 0 && s < 1e-6f) {
        float ax = fabsf(a.x), ay = fabsf(a.y), az = fabsf(a.z);
        marey_vec3 e = ax <= ay && ax <= az ? marey_vec3_make(1, 0, 0)
                       : ay <= az           ? marey_vec3_make(0, 1, 0)
                                            : marey_vec3_make(0, 0, 1);
        marey_vec3 n = marey_vec3_normalize(marey_vec3_cross(a, e));
        return marey_quat_make(n.x, n.y, n.z, 0);
    }
    if (!(s > 0)) return marey_quat_identity();
    /* The half angle from atan2 is accurate near 0 and near π alike, where (a×b, 1+a·b)
     * normalised would lose the w component to cancellation. */
    float half = 0.5f * atan2f(s, d);
    float k = sinf(half) / s;
    return marey_quat_make(c.x * k, c.y * k, c.z * k, cosf(half));
}

float marey_quat_angle_between(marey_quat a, marey_quat b)
{
    marey_quat r = marey_quat_mul(marey_quat_normalize(b), marey_quat_conjugate(marey_quat_normalize(a)));
    /* |w| folds q and -q together; atan2 is accurate for small angles where acos is not. */
    return 2.0f * atan2f(marey_vec3_length(qv(r)), fabsf(r.w));
}

marey_quat marey_quat_lerp(marey_quat a, marey_quat b, float t)
{
    return marey_quat_make(a.x + (b.x - a.x) * t, a.y + (b.y - a.y) * t, a.z + (b.z - a.z) * t,
                           a.w + (b.w - a.w) * t);
}

marey_quat marey_quat_nlerp(marey_quat a, marey_quat b, float t)
{
    if (marey_quat_dot(a, b) < 0) b = marey_quat_negate(b);
    return marey_quat_normalize(marey_quat_lerp(a, b, t));
}

marey_quat marey_quat_slerp_long(marey_quat a, marey_quat b, float t)
{
    /* The angle θ between a and b on S³. acos(a·b) loses half the digits as |a·b| → 1
     * (its slope 1/sin θ blows up), so there Kahan's θ = 2 atan2(|a − b|, |a + b|) is
     * used, accurate at both ends; for |a·b| < 0.9 acos is within ~3 ulps and cheaper. */
    float d = marey_quat_dot(a, b), th, s;
    if (fabsf(d) < 0.9f) {
        th = acosf(d);
        s = sqrtf(1.0f - d * d);
    } else {
        float dm = marey_quat_length(quat_sub(a, b));
        float dp = marey_quat_length(marey_quat_add(a, b));
        th = 2.0f * atan2f(dm, dp);
        s = sinf(th);
    }
    /* sin θ below 1e-6: θ is within a few ulps of 0 (or π), where the weights
     * sin((1−t)θ)/sin θ are 0/0 in float. */
    if (s < 1e-6f) {
        if (th < 1.5f) return marey_quat_normalize(marey_quat_lerp(a, b, t));
        /* b = −a: every great circle through a reaches b; take the one through the
         * quaternion perpendicular to a (Shoemake 1985), rotating by 2πt. */
        marey_quat p = marey_quat_make(-a.y, a.x, -a.w, a.z);
        float ca = cosf(MAREY_PIF * t), sa = sinf(MAREY_PIF * t);
        return marey_quat_add(marey_quat_scale(a, ca), marey_quat_scale(p, sa));
    }
    float wa = sinf((1.0f - t) * th) / s, wb = sinf(t * th) / s;
    return marey_quat_add(marey_quat_scale(a, wa), marey_quat_scale(b, wb));
}

marey_quat marey_quat_slerp(marey_quat a, marey_quat b, float t)
{
    if (marey_quat_dot(a, b) < 0) b = marey_quat_negate(b);
    return marey_quat_slerp_long(a, b, t);
}

marey_quat marey_quat_squad(marey_quat q1, marey_quat s1, marey_quat s2, marey_quat q2, float t)
{
    return marey_quat_slerp_long(marey_quat_slerp_long(q1, q2, t), marey_quat_slerp_long(s1, s2, t),
                                 2.0f * t * (1.0f - t));
}

marey_quat marey_quat_squad_control(marey_quat q_prev, marey_quat q, marey_quat q_next)
{
    /* Shoemake 1987 / Dam, Koch & Lillholm 1998 §6.2: the s_i that make the tangents of
     * the two squad segments meeting at q_i equal. */
    if (marey_quat_dot(q_prev, q) < 0) q_prev = marey_quat_negate(q_prev);
    if (marey_quat_dot(q_next, q) < 0) q_next = marey_quat_negate(q_next);
    marey_quat qi = marey_quat_inverse(q);
    marey_quat ln = marey_quat_log(marey_quat_mul(qi, q_next));
    marey_quat lp = marey_quat_log(marey_quat_mul(qi, q_prev));
    marey_quat e = marey_quat_scale(marey_quat_add(ln, lp), -0.25f);
    e.w = 0; /* unit keys: the scalar parts of the logs are zero up to rounding */
    return marey_quat_normalize(marey_quat_mul(q, marey_quat_exp(e)));
}

/* ---- Rodrigues ------------------------------------------------------------------------ */

marey_vec3 marey_rodrigues_rotate(marey_vec3 v, marey_vec3 axis, float angle)
{
    marey_vec3 n = marey_vec3_normalize_or(axis, marey_vec3_make(0, 0, 0));
    if (n.x == 0 && n.y == 0 && n.z == 0) return v;
    float c = cosf(angle), s = sinf(angle);
    return marey_vec3_add(marey_vec3_add(marey_vec3_scale(v, c), marey_vec3_scale(marey_vec3_cross(n, v), s)),
                          marey_vec3_scale(n, (1.0f - c) * marey_vec3_dot(n, v)));
}

/* ---- dual quaternions ------------------------------------------------------------------ */

/* The blend's weighted sums do gain from SLP (8 floats per influence): re-enabled here. */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("tree-slp-vectorize")
#endif

marey_dualquat marey_dualquat_identity(void)
{
    marey_dualquat d = {{0, 0, 0, 1}, {0, 0, 0, 0}};
    return d;
}

marey_dualquat marey_dualquat_from_rt(marey_quat rotation, marey_vec3 translation)
{
    marey_dualquat d;
    d.real = rotation;
    d.dual = marey_quat_scale(
        marey_quat_mul(marey_quat_make(translation.x, translation.y, translation.z, 0), rotation), 0.5f);
    return d;
}

marey_dualquat marey_dualquat_from_mat4(marey_mat4 m)
{
    marey_quat r = marey_quat_from_mat3(marey_mat3_orthonormalize(marey_mat4_to_mat3(m)));
    return marey_dualquat_from_rt(r, marey_vec3_make(m.m[12], m.m[13], m.m[14]));
}

void marey_dualquat_to_rt(marey_dualquat d, marey_quat *rotation, marey_vec3 *translation)
{
    /* t = 2 dual ⊗ real* / |real|², which tolerates a real part that is not unit. */
    float l2 = marey_quat_dot(d.real, d.real);
    if (!(l2 > 1e-30f) || !isfinite(l2)) {
        if (rotation) *rotation = marey_quat_identity();
        if (translation) *translation = marey_vec3_make(0, 0, 0);
        return;
    }
    marey_quat t = marey_quat_mul(d.dual, marey_quat_conjugate(d.real));
    if (rotation) *rotation = marey_quat_scale(d.real, 1.0f / sqrtf(l2));
    if (translation) *translation = marey_vec3_scale(qv(t), 2.0f / l2);
}

marey_mat4 marey_dualquat_to_mat4(marey_dualquat d)
{
    marey_quat r;
    marey_vec3 t;
    marey_dualquat_to_rt(d, &r, &t);
    marey_mat4 m = marey_mat4_from_quat(r);
    m.m[12] = t.x;
    m.m[13] = t.y;
    m.m[14] = t.z;
    return m;
}

marey_dualquat marey_dualquat_mul(marey_dualquat a, marey_dualquat b)
{
    marey_dualquat r;
    r.real = marey_quat_mul(a.real, b.real);
    r.dual = marey_quat_add(marey_quat_mul(a.real, b.dual), marey_quat_mul(a.dual, b.real));
    return r;
}

marey_dualquat marey_dualquat_conjugate(marey_dualquat d)
{
    marey_dualquat r = {marey_quat_conjugate(d.real), marey_quat_conjugate(d.dual)};
    return r;
}

marey_dualquat marey_dualquat_normalize(marey_dualquat d)
{
    /* q / ‖q‖ with the dual-number norm ‖q‖ = |r| + ε (r·d)/|r| (Kavan et al. 2008,
     * §3): real/|r| and dual/|r| − real (r·d)/|r|³. */
    float l2 = marey_quat_dot(d.real, d.real);
    if (!(l2 > 1e-30f) || !isfinite(l2)) return marey_dualquat_identity();
    float inv = 1.0f / sqrtf(l2);
    marey_dualquat r;
    r.real = marey_quat_scale(d.real, inv);
    r.dual = marey_quat_scale(d.dual, inv);
    r.dual = marey_quat_add(r.dual, marey_quat_scale(r.real, -marey_quat_dot(r.real, r.dual)));
    return r;
}

marey_vec3 marey_dualquat_transform_point(marey_dualquat d, marey_vec3 p)
{
    /* For a unit dual quaternion: p' = R p + t, t = 2 (w_r d_v − w_d r_v + r_v × d_v). */
    marey_vec3 rv = qv(d.real), dv = qv(d.dual);
    marey_vec3 t = marey_vec3_add(marey_vec3_sub(marey_vec3_scale(dv, d.real.w), marey_vec3_scale(rv, d.dual.w)),
                                  marey_vec3_cross(rv, dv));
    return marey_vec3_add(marey_quat_rotate(d.real, p), marey_vec3_scale(t, 2.0f));
}

marey_vec3 marey_dualquat_transform_vector(marey_dualquat d, marey_vec3 v)
{
    return marey_quat_rotate(d.real, v);
}

marey_dualquat marey_dualquat_blend(const marey_dualquat *dqs, const float *weights, size_t count)
{
    if (!dqs || !weights || count == 0) return marey_dualquat_identity();
    marey_quat pivot = dqs[0].real;
    marey_dualquat s = {{0, 0, 0, 0}, {0, 0, 0, 0}};
    for (size_t i = 0; i < count; i++) {
        /* q and −q are the same transform, but their sum is not: bring every term into
         * the hemisphere of the first (Kavan et al. 2008, §4). */
        float w = marey_quat_dot(dqs[i].real, pivot) < 0 ? -weights[i] : weights[i];
        s.real = marey_quat_add(s.real, marey_quat_scale(dqs[i].real, w));
        s.dual = marey_quat_add(s.dual, marey_quat_scale(dqs[i].dual, w));
    }
    return marey_dualquat_normalize(s);
}
