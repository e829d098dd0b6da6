/* Keyframe curves: validation, key search and evaluation (value and first derivative).
 *
 * Evaluation maps the time into the keyed range (extrapolation), finds the segment with
 * the cursor hint, then evaluates the segment's interpolation. Nothing here allocates.
 */
#include "marey/curve.h"

#include "curve_internal.h"
#include "internal.h"

#include <float.h>
#include <math.h>
#include <string.h>

void marey_curve_hermite_basis(float u, float h[4], float dh[4])
{
    float u2 = u * u, u3 = u2 * u;
    /* The lecture's basis; h00 + h01 = 1 is exact in this form only up to rounding, so
     * compute h01 as 1 − h00 to make the partition of unity hold to the last bit. */
    float h00 = 2.0f * u3 - 3.0f * u2 + 1.0f;
    h[0] = h00;
    h[1] = 1.0f - h00;
    h[2] = u3 - 2.0f * u2 + u;
    h[3] = u3 - u2;
    if (dh) {
        dh[0] = 6.0f * u2 - 6.0f * u;
        dh[1] = -dh[0];
        dh[2] = 3.0f * u2 - 4.0f * u + 1.0f;
        dh[3] = 3.0f * u2 - 2.0f * u;
    }
}

static const char *const interp_names[MAREY_INTERP_COUNT] = {"step", "linear", "hermite",
                                                              "bezier", "squad"};
static const char *const extrap_names[MAREY_EXTRAP_COUNT] = {"constant", "linear", "cycle",
                                                              "cycle-offset", "pingpong"};

const char *marey_interp_name(marey_interp interp)
{
    return (unsigned)interp < MAREY_INTERP_COUNT ? interp_names[interp] : NULL;
}

const char *marey_extrap_name(marey_extrap extrap)
{
    return (unsigned)extrap < MAREY_EXTRAP_COUNT ? extrap_names[extrap] : NULL;
}

static marey_interp segment_interp(const marey_curve *c, uint32_t k)
{
    return c->key_interp ? (marey_interp)c->key_interp[k] : c->interp;
}

marey_result marey_curve_validate(const marey_curve *c, marey_error *error)
{
    if (!c) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "curve is NULL");
    if (c->type != MAREY_CURVE_SCALAR && c->type != MAREY_CURVE_QUAT)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "unknown curve type %d",
                           (int)c->type);
    if (c->dim == 0) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "dim is 0");
    if (c->type == MAREY_CURVE_QUAT && c->dim != 4)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "a quaternion curve has dim 4, not %u", c->dim);
    if (c->key_count == 0) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no keys");
    if (!c->times || !c->values)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "times or values is NULL");
    if ((unsigned)c->pre >= MAREY_EXTRAP_COUNT || (unsigned)c->post >= MAREY_EXTRAP_COUNT)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "unknown extrapolation");
    if (!c->key_interp && (unsigned)c->interp >= MAREY_INTERP_COUNT)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "unknown interpolation %d",
                           (int)c->interp);
    for (uint32_t k = 0; k < c->key_count; k++) {
        float t = c->times[k];
        if (!isfinite(t))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "key %u: time is not finite", k);
        if (k > 0 && !(t > c->times[k - 1]))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "key %u: times must increase (%g after %g)", k, (double)t,
                               (double)c->times[k - 1]);
    }
    /* Only segments (keys 0 .. n-2) are interpolated; the last key's mode is unused but
     * must still be a valid value. */
    for (uint32_t k = 0; k < c->key_count; k++) {
        marey_interp m = segment_interp(c, k);
        if ((unsigned)m >= MAREY_INTERP_COUNT)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "key %u: unknown interpolation %d",
                               k, (int)m);
        if (k + 1 == c->key_count) break;
        if (m == MAREY_INTERP_HERMITE && (!c->in_tangents || !c->out_tangents))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "key %u: hermite needs in_tangents and out_tangents", k);
        if (m == MAREY_INTERP_BEZIER) {
            if (c->type == MAREY_CURVE_QUAT)
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                   "key %u: bezier is for scalar curves, not quaternions", k);
            if (!c->handles)
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                   "key %u: bezier needs handles", k);
        }
        if (m == MAREY_INTERP_SQUAD && c->type != MAREY_CURVE_QUAT)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "key %u: squad is for quaternion curves", k);
    }
    return MAREY_OK;
}

uint32_t marey_curve_find_key(const marey_curve *c, float t, marey_curve_cursor *cursor)
{
    uint32_t n = c->key_count;
    if (n < 2) return 0;
    const float *ts = c->times;
    uint32_t k = cursor ? cursor->key : 0;
    if (k >= n) k = 0;
    /* The hint, then its neighbours: sequential playback lands here. */
    if (ts[k] <= t) {
        if (k + 1 == n || t < ts[k + 1]) goto done;
        if (k + 2 == n || t < ts[k + 2]) {
            k = k + 1;
            goto done;
        }
    } else if (k > 0 && ts[k - 1] <= t) {
        k = k - 1;
        goto done;
    }
    if (!(t >= ts[0])) { /* also NaN */
        k = 0;
        goto done;
    }
    {
        /* Upper bound: the first key with time > t; the segment starts one before. */
        uint32_t lo = 0, hi = n;
        while (lo < hi) {
            uint32_t mid = lo + (hi - lo) / 2;
            if (ts[mid] <= t)
                lo = mid + 1;
            else
                hi = mid;
        }
        k = lo - 1; /* lo >= 1 since ts[0] <= t */
    }
done:
    if (cursor) cursor->key = k;
    return k;
}

/* ---- scalar segments ------------------------------------------------------------------- */

/* Clamped Bézier control points of one component of segment k (see curve.h). */
static void bezier_controls(const marey_curve *c, uint32_t k, uint32_t comp, double x[4],
                            double y[4])
{
    uint32_t dim = c->dim;
    double t0 = c->times[k], t1 = c->times[k + 1], dt = t1 - t0;
    const float *h0 = c->handles + ((size_t)k * dim + comp) * 4;       /* key k */
    const float *h1 = c->handles + ((size_t)(k + 1) * dim + comp) * 4; /* key k+1 */
    double v0 = c->values[(size_t)k * dim + comp], v1 = c->values[(size_t)(k + 1) * dim + comp];
    /* Handle offsets from their keys: out handle of k, in handle of k+1. */
    double ax = (double)h0[2] - t0, ay = (double)h0[3] - v0;
    double bx = t1 - (double)h1[0], by = (double)h1[1] - v1;
    /* A handle pointing the wrong way in time has no useful meaning; flatten it to zero
     * length in time (its value offset kept, as a vertical handle). */
    if (!(ax >= 0)) ax = 0;
    if (!(bx >= 0)) bx = 0;
    /* Handles longer than the interval together would make x(u) fold back; shorten both
     * in proportion, keeping their directions (Blender's BKE_fcurve_correct_bezpart). */
    double sum = ax + bx;
    if (sum > dt) {
        double s = dt / sum;
        ax *= s;
        ay *= s;
        bx *= s;
        by *= s;
    }
    x[0] = t0;
    x[1] = t0 + ax;
    x[2] = t1 - bx;
    x[3] = t1;
    y[0] = v0;
    y[1] = v0 + ay;
    y[2] = v1 + by;
    y[3] = v1;
}

static double bez(const double p[4], double u)
{
    double v = 1.0 - u;
    return v * v * v * p[0] + 3.0 * v * v * u * p[1] + 3.0 * v * u * u * p[2] + u * u * u * p[3];
}

static double bez_d(const double p[4], double u)
{
    double v = 1.0 - u;
    return 3.0 * (v * v * (p[1] - p[0]) + 2.0 * v * u * (p[2] - p[1]) + u * u * (p[3] - p[2]));
}

static double bez_dd(const double p[4], double u)
{
    return 6.0 * ((1.0 - u) * (p[2] - 2.0 * p[1] + p[0]) + u * (p[3] - 2.0 * p[2] + p[1]));
}

/* Newton with a bisection safeguard on a monotone x(u) (see curve_internal.h). */
double mareyi_bezier_solve(const double x[4], double t)
{
    if (!(t > x[0])) return 0.0;
    if (!(t < x[3])) return 1.0;
    double span = x[3] - x[0];
    /* Stop when x(u) is within a few float ulps of the interval: beyond that the float
     * inputs carry no information. */
    double tol = span * 1e-9;
    double lo = 0.0, hi = 1.0;
    double u = (t - x[0]) / span; /* exact when the handles sit at the thirds */
    for (int i = 0; i < 60; i++) {
        double f = bez(x, u) - t;
        if (fabs(f) <= tol) return u;
        if (f < 0)
            lo = u;
        else
            hi = u;
        double d = bez_d(x, u);
        double next = d > 0 ? u - f / d : -1.0;
        /* Newton only while it stays inside the bracket; otherwise halve it. */
        u = (next > lo && next < hi) ? next : 0.5 * (lo + hi);
        if (hi - lo <= 1e-15) break;
    }
    return u;
}

static void eval_bezier(const marey_curve *c, uint32_t k, uint32_t comp, float t, float *v,
                        float *d)
{
    double x[4], y[4];
    bezier_controls(c, k, comp, x, y);
    double u = mareyi_bezier_solve(x, (double)t);
    *v = (float)bez(y, u);
    if (d) {
        double xd = bez_d(x, u), yd = bez_d(y, u);
        if (fabs(xd) > 1e-12 * (x[3] - x[0])) {
            *d = (float)(yd / xd);
        } else {
            /* A zero-length handle in time makes x'(u) vanish at the key: the slope is the
             * limit y''/x'' (l'Hôpital), or 0 when that too is degenerate. */
            double xdd = bez_dd(x, u), ydd = bez_dd(y, u);
            *d = fabs(xdd) > 1e-12 * (x[3] - x[0]) ? (float)(ydd / xdd) : 0.0f;
        }
    }
}

/* Segment k (0 <= k <= n-2) at time t in [t_k, t_k+1], scalar components. */
static void eval_scalar_segment(const marey_curve *c, uint32_t k, float t, float *value,
                                float *deriv)
{
    uint32_t dim = c->dim;
    float t0 = c->times[k], t1 = c->times[k + 1];
    float dt = t1 - t0;
    float u = (t - t0) / dt;
    if (u < 0.0f) u = 0.0f;
    if (u > 1.0f) u = 1.0f;
    const float *p = c->values + (size_t)k * dim;
    const float *q = p + dim;
    switch (segment_interp(c, k)) {
    case MAREY_INTERP_STEP: {
        const float *src = u >= 1.0f ? q : p;
        memcpy(value, src, dim * sizeof(float));
        if (deriv) memset(deriv, 0, dim * sizeof(float));
        break;
    }
    default:
    case MAREY_INTERP_LINEAR:
    case MAREY_INTERP_SQUAD: /* validation refuses SQUAD on scalar curves */
        for (uint32_t i = 0; i < dim; i++) {
            /* (1−u)p + uq is exact at both ends, so the curve passes through its keys. */
            value[i] = (1.0f - u) * p[i] + u * q[i];
            if (deriv) deriv[i] = (q[i] - p[i]) / dt;
        }
        break;
    case MAREY_INTERP_HERMITE: {
        float h[4], dh[4];
        marey_curve_hermite_basis(u, h, dh);
        const float *m0 = c->out_tangents + (size_t)k * dim;
        const float *m1 = c->in_tangents + (size_t)(k + 1) * dim;
        for (uint32_t i = 0; i < dim; i++) {
            /* The lecture's multi-key form: tangents (per second) times the interval. */
            float a = dt * m0[i], b = dt * m1[i];
            value[i] = h[0] * p[i] + h[1] * q[i] + h[2] * a + h[3] * b;
            if (deriv) deriv[i] = (dh[0] * p[i] + dh[1] * q[i] + dh[2] * a + dh[3] * b) / dt;
        }
        /* h00(0) = 1 and h01(1) = 1 exactly, the others 0: keys are hit exactly. */
        break;
    }
    case MAREY_INTERP_BEZIER:
        for (uint32_t i = 0; i < dim; i++) eval_bezier(c, k, i, t, &value[i], deriv ? &deriv[i] : NULL);
        break;
    }
}

/* ---- quaternion segments ----------------------------------------------------------------- */

static marey_quat load_quat(const float *p) { return marey_quat_make(p[0], p[1], p[2], p[3]); }

static void store_quat(float *p, marey_quat q)
{
    p[0] = q.x;
    p[1] = q.y;
    p[2] = q.z;
    p[3] = q.w;
}

/* Double-precision quaternions for the squad derivative (see eval_quat_segment). */
typedef struct dquat {
    double x, y, z, w;
} dquat;

static dquat dq_from(marey_quat q)
{
    dquat r = {q.x, q.y, q.z, q.w};
    return r;
}

static dquat dq_slerp_raw(dquat a, dquat b, double u)
{
    double c = a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w;
    if (c > 1.0) c = 1.0;
    if (c < -1.0) c = -1.0;
    double th = acos(c), s = sin(th), wa, wb;
    if (s < 1e-9) { /* nearly equal: the lerp is exact to second order */
        wa = 1.0 - u;
        wb = u;
    } else {
        wa = sin((1.0 - u) * th) / s;
        wb = sin(u * th) / s;
    }
    dquat r = {wa * a.x + wb * b.x, wa * a.y + wb * b.y, wa * a.z + wb * b.z, wa * a.w + wb * b.w};
    return r;
}

static dquat dq_squad(dquat q1, dquat s1, dquat s2, dquat q2, double u)
{
    return dq_slerp_raw(dq_slerp_raw(q1, q2, u), dq_slerp_raw(s1, s2, u), 2.0 * u * (1.0 - u));
}

/* Neighbour key j of a quaternion curve, moved into the hemisphere of `ref`. */
static marey_quat key_near(const marey_curve *c, uint32_t j, marey_quat ref)
{
    marey_quat q = load_quat(c->values + (size_t)j * 4);
    return marey_quat_dot(q, ref) < 0.0f ? marey_quat_negate(q) : q;
}

static void eval_quat_segment(const marey_curve *c, uint32_t k, float t, float *value,
                              float *deriv)
{
    uint32_t n = c->key_count;
    float t0 = c->times[k], t1 = c->times[k + 1];
    float dt = t1 - t0;
    float u = (t - t0) / dt;
    if (u < 0.0f) u = 0.0f;
    if (u > 1.0f) u = 1.0f;
    marey_quat qa = load_quat(c->values + (size_t)k * 4);
    marey_quat qb = key_near(c, k + 1, qa); /* the shorter arc */
    switch (segment_interp(c, k)) {
    case MAREY_INTERP_STEP:
        store_quat(value, u >= 1.0f ? load_quat(c->values + (size_t)(k + 1) * 4) : qa);
        if (deriv) memset(deriv, 0, 4 * sizeof(float));
        break;
    default:
    case MAREY_INTERP_BEZIER: /* refused by validation for quaternions */
    case MAREY_INTERP_LINEAR: {
        marey_quat q = u >= 1.0f ? qb : (u <= 0.0f ? qa : marey_quat_slerp(qa, qb, u));
        store_quat(value, q);
        if (deriv) {
            /* slerp = a (a⁻¹ b)^u, so dq/du = q log(a⁻¹ b) (Shoemake 1985). */
            marey_quat l = marey_quat_log(marey_quat_mul(marey_quat_conjugate(qa), qb));
            store_quat(deriv, marey_quat_scale(marey_quat_mul(q, l), 1.0f / dt));
        }
        break;
    }
    case MAREY_INTERP_HERMITE: {
        /* glTF CUBICSPLINE: component-wise Hermite with tangents scaled by the interval,
         * then normalised. The keys are used as stored (the exporter chose their signs). */
        float h[4], dh[4];
        marey_curve_hermite_basis(u, h, dh);
        const float *p = c->values + (size_t)k * 4, *q = p + 4;
        const float *m0 = c->out_tangents + (size_t)k * 4;
        const float *m1 = c->in_tangents + (size_t)(k + 1) * 4;
        float r[4], rd[4];
        for (int i = 0; i < 4; i++) {
            float a = dt * m0[i], b = dt * m1[i];
            r[i] = h[0] * p[i] + h[1] * q[i] + h[2] * a + h[3] * b;
            rd[i] = (dh[0] * p[i] + dh[1] * q[i] + dh[2] * a + dh[3] * b) / dt;
        }
        marey_quat rq = load_quat(r);
        float len = marey_quat_length(rq);
        marey_quat qn = len > 0.0f ? marey_quat_scale(rq, 1.0f / len) : marey_quat_identity();
        store_quat(value, qn);
        if (deriv) {
            /* d(r/|r|) = (r' − q (q·r')) / |r|: the part of r' tangent to the sphere. */
            marey_quat rdq = load_quat(rd);
            if (len > 0.0f) {
                float dot = marey_quat_dot(qn, rdq);
                marey_quat tan = marey_quat_add(rdq, marey_quat_scale(qn, -dot));
                store_quat(deriv, marey_quat_scale(tan, 1.0f / len));
            } else {
                memset(deriv, 0, 4 * sizeof(float));
            }
        }
        break;
    }
    case MAREY_INTERP_SQUAD: {
        /* Inner control points from the neighbours; an end key is its own control point
         * (the curve then leaves the end key along the slerp arc). */
        marey_quat qp = k > 0 ? key_near(c, k - 1, qa) : qa;
        marey_quat qn = k + 2 < n ? key_near(c, k + 2, qb) : qb;
        marey_quat s1 = k > 0 ? marey_quat_squad_control(qp, qa, qb) : qa;
        marey_quat s2 = k + 2 < n ? marey_quat_squad_control(qa, qb, qn) : qb;
        marey_quat q = u <= 0.0f ? qa : (u >= 1.0f ? qb : marey_quat_squad(qa, s1, s2, qb, u));
        store_quat(value, q);
        if (deriv) {
            /* The analytic derivative of squad needs the derivative of exp of a
             * non-commuting, time-varying argument. A central difference of a double
             * evaluation is exact to float precision instead: with h = 1e-5 the
             * truncation error is ~h²|q'''|/6 ≈ 1e-10 and the rounding ~1e-16/h ≈ 1e-11,
             * both far below float resolution (6e-8). */
            const double hh = 1e-5;
            dquat a = dq_from(qa), b = dq_from(qb), c1 = dq_from(s1), c2 = dq_from(s2);
            dquat qp2 = dq_squad(a, c1, c2, b, (double)u + hh);
            dquat qm2 = dq_squad(a, c1, c2, b, (double)u - hh);
            double sc = 1.0 / (2.0 * hh * (double)dt);
            deriv[0] = (float)((qp2.x - qm2.x) * sc);
            deriv[1] = (float)((qp2.y - qm2.y) * sc);
            deriv[2] = (float)((qp2.z - qm2.z) * sc);
            deriv[3] = (float)((qp2.w - qm2.w) * sc);
        }
        break;
    }
    }
}

/* Value and derivative at a time inside [t_0, t_{n-1}] (clamped there). */
static void eval_inside(const marey_curve *c, float t, marey_curve_cursor *cursor, float *value,
                        float *deriv)
{
    uint32_t k = marey_curve_find_key(c, t, cursor);
    /* At (or past) the last key use the last segment at u = 1: the value is the last key
     * and the derivative the left-hand one, which LINEAR extrapolation continues. */
    if (k + 1 >= c->key_count) k = c->key_count - 2;
    if (c->type == MAREY_CURVE_QUAT)
        eval_quat_segment(c, k, t, value, deriv);
    else
        eval_scalar_segment(c, k, t, value, deriv);
}

/* dim floats from key j. */
static const float *key_value(const marey_curve *c, uint32_t j) { return c->values + (size_t)j * c->dim; }

/* One-sided derivative of component i at the first (before) or last key, in closed form
 * per component, so no scratch buffer is needed whatever the dim. */
static float end_slope(const marey_curve *c, bool before, uint32_t i)
{
    uint32_t n = c->key_count, dim = c->dim;
    uint32_t k = before ? 0 : n - 2; /* the end segment */
    float dt = c->times[k + 1] - c->times[k];
    switch (segment_interp(c, k)) {
    case MAREY_INTERP_STEP: return 0.0f;
    case MAREY_INTERP_HERMITE:
        /* dγ/dt at u = 0 is the out tangent, at u = 1 the in tangent (h10'(0) = h11'(1) = 1). */
        return before ? c->out_tangents[i] : c->in_tangents[(size_t)(n - 1) * dim + i];
    case MAREY_INTERP_BEZIER: {
        float v, d;
        eval_bezier(c, k, i, before ? c->times[0] : c->times[n - 1], &v, &d);
        return d;
    }
    default:
        return (c->values[(size_t)(k + 1) * dim + i] - c->values[(size_t)k * dim + i]) / dt;
    }
}

static void eval_extrapolated(const marey_curve *c, marey_extrap mode, float t,
                              marey_curve_cursor *cursor, float *value, float *deriv)
{
    uint32_t n = c->key_count, dim = c->dim;
    bool before = t < c->times[0];
    double t0 = c->times[0], t1 = c->times[n - 1], period = t1 - t0;
    switch (mode) {
    default:
    case MAREY_EXTRAP_CONSTANT:
        memcpy(value, key_value(c, before ? 0 : n - 1), dim * sizeof(float));
        if (deriv) memset(deriv, 0, dim * sizeof(float));
        return;
    case MAREY_EXTRAP_LINEAR: {
        float tend = before ? c->times[0] : c->times[n - 1];
        float tau = t - tend;
        if (c->type == MAREY_CURVE_QUAT) {
            float qv[4], qd[4];
            eval_inside(c, tend, cursor, qv, qd);
            marey_quat q = marey_quat_normalize(load_quat(qv));
            /* Constant angular velocity: q(τ) = q_end exp(τ ω) with ω = q_end⁻¹ q'_end,
             * a pure quaternion (half the body-frame angular velocity). */
            marey_quat w = marey_quat_mul(marey_quat_conjugate(q), load_quat(qd));
            w.w = 0.0f;
            marey_quat r = marey_quat_mul(q, marey_quat_exp(marey_quat_scale(w, tau)));
            store_quat(value, r);
            if (deriv) store_quat(deriv, marey_quat_mul(r, w));
            return;
        }
        /* The end's one-sided derivative, continued along a straight line. */
        const float *end = key_value(c, before ? 0 : n - 1);
        for (uint32_t i = 0; i < dim; i++) {
            float d = end_slope(c, before, i);
            value[i] = end[i] + tau * d;
            if (deriv) deriv[i] = d;
        }
        return;
    }
    case MAREY_EXTRAP_CYCLE:
    case MAREY_EXTRAP_CYCLE_OFFSET:
    case MAREY_EXTRAP_PINGPONG: {
        /* Cycle index and local time in double, so long playback does not drift. */
        double cyc = floor(((double)t - t0) / period);
        double local = (double)t - cyc * period;
        bool mirrored = mode == MAREY_EXTRAP_PINGPONG && fmod(fabs(cyc), 2.0) == 1.0;
        if (mirrored) local = t1 - (local - t0);
        if (local < t0) local = t0;
        if (local > t1) local = t1;
        eval_inside(c, (float)local, cursor, value, deriv);
        if (mirrored && deriv)
            for (uint32_t i = 0; i < dim; i++) deriv[i] = -deriv[i];
        if (mode == MAREY_EXTRAP_CYCLE_OFFSET) {
            if (c->type == MAREY_CURVE_QUAT) {
                /* Each cycle continues from the last key: q(t + P) = (q_last q_first⁻¹) q(t). */
                marey_quat qf = load_quat(key_value(c, 0)), ql = load_quat(key_value(c, n - 1));
                marey_quat off = marey_quat_pow(marey_quat_mul(ql, marey_quat_conjugate(qf)),
                                                (float)cyc);
                store_quat(value, marey_quat_mul(off, load_quat(value)));
                if (deriv) store_quat(deriv, marey_quat_mul(off, load_quat(deriv)));
            } else {
                const float *f = key_value(c, 0), *l = key_value(c, n - 1);
                for (uint32_t i = 0; i < dim; i++)
                    value[i] = (float)((double)value[i] + cyc * ((double)l[i] - (double)f[i]));
            }
        }
        return;
    }
    }
}

void marey_curve_eval(const marey_curve *c, float t, marey_curve_cursor *cursor, float *value,
                      float *derivative)
{
    uint32_t n = c->key_count, dim = c->dim;
    if (t != t) { /* NaN in, NaN out (and no undefined casts below) */
        for (uint32_t i = 0; i < dim; i++) {
            value[i] = NAN;
            if (derivative) derivative[i] = NAN;
        }
        return;
    }
    if (n == 1) {
        memcpy(value, c->values, dim * sizeof(float));
        if (derivative) memset(derivative, 0, dim * sizeof(float));
        return;
    }
    if (t < c->times[0])
        eval_extrapolated(c, c->pre, t, cursor, value, derivative);
    else if (t > c->times[n - 1])
        eval_extrapolated(c, c->post, t, cursor, value, derivative);
    else
        eval_inside(c, t, cursor, value, derivative);
}

/* ---- Bézier solve and easing presets --------------------------------------------------- */

float marey_curve_bezier_solve(float x0, float x1, float x2, float x3, float x)
{
    double p[4] = {x0, x1, x2, x3};
    if (!(x3 > x0)) return 0.0f;
    return (float)mareyi_bezier_solve(p, (double)x);
}

static const float ease_controls[MAREY_EASE_COUNT][4] = {
    {1.0f / 3.0f, 1.0f / 3.0f, 2.0f / 3.0f, 2.0f / 3.0f}, /* LINEAR: handles on the diagonal */
    {0.42f, 0.0f, 1.0f, 1.0f},                            /* IN  (CSS ease-in) */
    {0.0f, 0.0f, 0.58f, 1.0f},                            /* OUT (CSS ease-out) */
    {0.42f, 0.0f, 0.58f, 1.0f},                           /* IN_OUT (CSS ease-in-out) */
};

void marey_ease_control_points(marey_ease ease, float control[4])
{
    if ((unsigned)ease >= MAREY_EASE_COUNT) ease = MAREY_EASE_LINEAR;
    memcpy(control, ease_controls[ease], sizeof ease_controls[0]);
}

float marey_ease_eval(marey_ease ease, float u, float *derivative)
{
    if ((unsigned)ease >= MAREY_EASE_COUNT) ease = MAREY_EASE_LINEAR;
    if (!(u > 0.0f)) u = 0.0f; /* also NaN */
    if (u > 1.0f) u = 1.0f;
    const float *e = ease_controls[ease];
    double x[4] = {0.0, e[0], e[2], 1.0}, y[4] = {0.0, e[1], e[3], 1.0};
    double s = mareyi_bezier_solve(x, (double)u);
    if (derivative) {
        double xd = bez_d(x, s), yd = bez_d(y, s);
        if (fabs(xd) > 1e-12) {
            *derivative = (float)(yd / xd);
        } else { /* a handle of zero length at the end: l'Hôpital */
            double xdd = bez_dd(x, s), ydd = bez_dd(y, s);
            *derivative = fabs(xdd) > 1e-12 ? (float)(ydd / xdd) : 0.0f;
        }
    }
    return (float)bez(y, s);
}

/* A curve set is core data (its loader is in marey-io), so its release is here: a core-only
 * program that builds a set in its own arena frees it without linking the io tier. */
void marey_curve_set_free(marey_curve_set *set)
{
    if (!set) return;
    marey_arena_reset(&set->arena);
    memset(set, 0, sizeof *set);
}
