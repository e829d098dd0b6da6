/* Auto tangents (Catmull-Rom, cardinal, Kochanek–Bartels, Fritsch–Carlson, flat) and
 * Bézier handles made from tangents or from easing presets. See curve.h for the formulas. */
#include "marey/curve.h"

#include "internal.h"

#include <math.h>
#include <string.h>

static const char *const tangent_names[MAREY_TANGENT_MODE_COUNT] = {
    "catmull-rom", "cardinal", "tcb", "monotone", "flat"};
static const char *const ease_names[MAREY_EASE_COUNT] = {"linear", "in", "out", "in-out"};

const char *marey_tangent_mode_name(marey_tangent_mode mode)
{
    return (unsigned)mode < MAREY_TANGENT_MODE_COUNT ? tangent_names[mode] : NULL;
}

const char *marey_ease_name(marey_ease ease)
{
    return (unsigned)ease < MAREY_EASE_COUNT ? ease_names[ease] : NULL;
}

/* Secant slope of interval k (keys k, k+1), component i. */
static double secant(const float *times, const float *values, uint32_t dim, uint32_t k, uint32_t i)
{
    return ((double)values[(size_t)(k + 1) * dim + i] - (double)values[(size_t)k * dim + i]) /
           ((double)times[k + 1] - (double)times[k]);
}

static void tcb_of(const marey_tangent_options *o, uint32_t k, double *t, double *c, double *b)
{
    if (o->tcb) {
        *t = o->tcb[(size_t)k * 3 + 0];
        *c = o->tcb[(size_t)k * 3 + 1];
        *b = o->tcb[(size_t)k * 3 + 2];
    } else {
        *t = o->tension;
        *c = o->continuity;
        *b = o->bias;
    }
}

marey_result marey_curve_auto_tangents(const float *times, const float *values,
                                       uint32_t key_count, uint32_t dim,
                                       const marey_tangent_options *options, float *in_tangents,
                                       float *out_tangents, marey_error *error)
{
    static const marey_tangent_options defaults = {0};
    const marey_tangent_options *o = options ? options : &defaults;
    if (!times || !values || !in_tangents || !out_tangents)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "NULL array");
    if (dim == 0) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "dim is 0");
    if (key_count == 0) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no keys");
    if ((unsigned)o->mode >= MAREY_TANGENT_MODE_COUNT)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "unknown tangent mode %d",
                           (int)o->mode);
    for (uint32_t k = 1; k < key_count; k++)
        if (!(times[k] > times[k - 1]))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "key %u: times must increase (%g after %g)", k, (double)times[k],
                               (double)times[k - 1]);
    size_t total = (size_t)key_count * dim;
    if (key_count == 1 || o->mode == MAREY_TANGENT_FLAT) {
        memset(in_tangents, 0, total * sizeof(float));
        memset(out_tangents, 0, total * sizeof(float));
        return MAREY_OK;
    }
    uint32_t n = key_count;
    for (uint32_t i = 0; i < dim; i++) {
        for (uint32_t k = 0; k < n; k++) {
            size_t at = (size_t)k * dim + i;
            double mi, mo;
            double scale = 1.0, tt = 0, cc = 0, bb = 0;
            if (o->mode == MAREY_TANGENT_CARDINAL) scale = 1.0 - (double)o->tension;
            if (o->mode == MAREY_TANGENT_TCB) {
                tcb_of(o, k, &tt, &cc, &bb);
                scale = 1.0 - tt;
            }
            if (k == 0 || k == n - 1) {
                /* An end key has one neighbour: the secant of its interval. */
                mi = mo = scale * secant(times, values, dim, k == 0 ? 0 : n - 2, i);
            } else {
                double hm = (double)times[k] - (double)times[k - 1];
                double hp = (double)times[k + 1] - (double)times[k];
                double dm = secant(times, values, dim, k - 1, i);
                double dp = secant(times, values, dim, k, i);
                /* Interval weights: the derivative at t_k of the parabola through the three
                 * keys is wm dm + wp dp (each slope weighted by the other interval). */
                double wm = hp / (hm + hp), wp = hm / (hm + hp);
                if (o->mode == MAREY_TANGENT_TCB) {
                    mo = scale * ((1 + bb) * (1 + cc) * wm * dm + (1 - bb) * (1 - cc) * wp * dp);
                    mi = scale * ((1 + bb) * (1 - cc) * wm * dm + (1 - bb) * (1 + cc) * wp * dp);
                } else {
                    mi = mo = scale * (wm * dm + wp * dp);
                    /* Fritsch–Carlson step 1: a local extremum gets a flat tangent. */
                    if (o->mode == MAREY_TANGENT_MONOTONE && !(dm * dp > 0)) mi = mo = 0;
                }
            }
            in_tangents[at] = (float)mi;
            out_tangents[at] = (float)mo;
        }
        if (o->mode != MAREY_TANGENT_MONOTONE) continue;
        /* Fritsch–Carlson 1980 step 2: with α = m_k/d, β = m_{k+1}/d the cubic is
         * monotone on the segment when α, β >= 0 and α² + β² <= 9; pull (α, β) onto that
         * circle where it lies outside. Shrinking a shared tangent only helps the segment
         * on its other side, so one pass suffices. */
        for (uint32_t k = 0; k + 1 < n; k++) {
            size_t a = (size_t)k * dim + i, b = (size_t)(k + 1) * dim + i;
            double d = secant(times, values, dim, k, i);
            if (d == 0.0) {
                in_tangents[a] = out_tangents[a] = 0.0f;
                in_tangents[b] = out_tangents[b] = 0.0f;
                continue;
            }
            double al = out_tangents[a] / d, be = in_tangents[b] / d;
            if (al < 0) al = 0;
            if (be < 0) be = 0;
            double r2 = al * al + be * be;
            if (r2 > 9.0) {
                double tau = 3.0 / sqrt(r2);
                al *= tau;
                be *= tau;
            }
            in_tangents[a] = out_tangents[a] = (float)(al * d);
            in_tangents[b] = out_tangents[b] = (float)(be * d);
            /* float rounding of α d can push α a hair past the circle; the property
             * tests allow for that (a few ulps of the segment's range). */
        }
    }
    return MAREY_OK;
}

/* Interval lengths on either side of key k; an end key borrows its one interval, a lone
 * key uses one second (its handles only matter for drawing). */
static void side_intervals(const float *times, uint32_t n, uint32_t k, float *left, float *right)
{
    float l = k > 0 ? times[k] - times[k - 1] : 0.0f;
    float r = k + 1 < n ? times[k + 1] - times[k] : 0.0f;
    if (k == 0) l = r;
    if (k + 1 == n) r = l;
    if (n == 1) l = r = 1.0f;
    *left = l;
    *right = r;
}

void marey_curve_handles_from_tangents(const float *times, const float *values, uint32_t key_count,
                                       uint32_t dim, const float *in_tangents,
                                       const float *out_tangents, float *handles)
{
    for (uint32_t k = 0; k < key_count; k++) {
        float l, r;
        side_intervals(times, key_count, k, &l, &r);
        for (uint32_t i = 0; i < dim; i++) {
            size_t at = (size_t)k * dim + i;
            float *h = handles + at * 4;
            float v = values[at];
            /* Control points at the thirds make x(u) linear, and y then has the Hermite
             * segment's Bernstein coefficients v0 + m0 Δ/3, v1 − m1 Δ/3: the same curve. */
            h[0] = times[k] - l / 3.0f;
            h[1] = v - in_tangents[at] * l / 3.0f;
            h[2] = times[k] + r / 3.0f;
            h[3] = v + out_tangents[at] * r / 3.0f;
        }
    }
}

void marey_curve_handles_ease(const float *times, const float *values, uint32_t key_count,
                              uint32_t dim, marey_ease ease, float *handles)
{
    float e[4];
    marey_ease_control_points(ease, e);
    for (uint32_t i = 0; i < dim; i++) {
        for (uint32_t k = 0; k + 1 < key_count; k++) {
            size_t a = (size_t)k * dim + i, b = (size_t)(k + 1) * dim + i;
            float t0 = times[k], dt = times[k + 1] - times[k];
            float v0 = values[a], dv = values[b] - values[a];
            handles[a * 4 + 2] = t0 + e[0] * dt;
            handles[a * 4 + 3] = v0 + e[1] * dv;
            handles[b * 4 + 0] = t0 + e[2] * dt;
            handles[b * 4 + 1] = v0 + e[3] * dv;
        }
        /* The outer handles mirror the inner ones (only extrapolation and plots see them). */
        size_t f = i, l = (size_t)(key_count - 1) * dim + i;
        if (key_count == 1) {
            handles[f * 4 + 0] = times[0] - 1.0f / 3.0f;
            handles[f * 4 + 1] = values[f];
            handles[f * 4 + 2] = times[0] + 1.0f / 3.0f;
            handles[f * 4 + 3] = values[f];
            continue;
        }
        handles[f * 4 + 0] = 2.0f * times[0] - handles[f * 4 + 2];
        handles[f * 4 + 1] = 2.0f * values[f] - handles[f * 4 + 3];
        handles[l * 4 + 2] = 2.0f * times[key_count - 1] - handles[l * 4 + 0];
        handles[l * 4 + 3] = 2.0f * values[l] - handles[l * 4 + 1];
    }
}

uint32_t marey_curve_quat_make_continuous(float *values, uint32_t key_count)
{
    uint32_t flips = 0;
    for (uint32_t k = 1; k < key_count; k++) {
        float *a = values + (size_t)(k - 1) * 4, *b = values + (size_t)k * 4;
        if (a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0.0f) {
            for (int i = 0; i < 4; i++) b[i] = -b[i];
            flips++;
        }
    }
    return flips;
}
