/* Auto tangents, Bézier keys and easing presets. */
#include "test_common.h"

#include "marey/curve.h"

#include <float.h>
#include <string.h>

static marey_curve hermite(const float *times, const float *values, uint32_t n, const float *in,
                           const float *out)
{
    marey_curve c;
    memset(&c, 0, sizeof c);
    c.dim = 1;
    c.key_count = n;
    c.times = times;
    c.values = values;
    c.in_tangents = in;
    c.out_tangents = out;
    c.interp = MAREY_INTERP_HERMITE;
    return c;
}

/* Largest excursion of the curve outside [min, max] of each segment's two keys. */
static double max_overshoot(const marey_curve *c)
{
    double worst = 0;
    for (uint32_t k = 0; k + 1 < c->key_count; k++) {
        double lo = fmin(c->values[k], c->values[k + 1]), hi = fmax(c->values[k], c->values[k + 1]);
        for (int i = 0; i <= 400; i++) {
            float t = c->times[k] + (c->times[k + 1] - c->times[k]) * (float)i / 400.0f, v;
            marey_curve_eval(c, t, NULL, &v, NULL);
            worst = fmax(worst, fmax(lo - v, v - hi));
        }
    }
    return worst;
}

static void test_monotone_never_overshoots(void **state)
{
    (void)state;
    /* Plateaus, a steep step, a sign change and uneven spacing: where Catmull-Rom rings. */
    static const float t[9] = {0.0f, 0.2f, 0.25f, 1.0f, 1.1f, 2.5f, 2.6f, 3.0f, 4.2f};
    static const float v[9] = {0.0f, 0.0f, 1.0f, 1.05f, 3.0f, 3.0f, -1.0f, -0.9f, 2.0f};
    float in[9], out[9];
    marey_tangent_options cr = {0};
    assert_int_equal(marey_curve_auto_tangents(t, v, 9, 1, &cr, in, out, NULL), MAREY_OK);
    marey_curve c = hermite(t, v, 9, in, out);
    /* The same keys with Catmull-Rom overshoot clearly: the check can fail. */
    assert_true(max_overshoot(&c) > 0.05);

    marey_tangent_options mono = {MAREY_TANGENT_MONOTONE, 0, 0, 0, NULL};
    assert_int_equal(marey_curve_auto_tangents(t, v, 9, 1, &mono, in, out, NULL), MAREY_OK);
    /* Fritsch–Carlson keeps each cubic within its keys exactly; the float evaluation can
     * stray by rounding only: a few ulps of the values' magnitude (3): 4 · 3 · eps. */
    double tol = 12.0 * FLT_EPSILON;
    double o = max_overshoot(&c);
    if (o > tol) fail_msg("monotone tangents overshoot by %.3g (tolerance %.3g)", o, tol);
    for (int k = 0; k < 9; k++) assert_true(in[k] == out[k]); /* C1 */
    /* Flat segments stay flat, extrema get zero tangents. */
    assert_true(out[0] == 0.0f && out[1] == 0.0f && out[4] == 0.0f && out[5] == 0.0f);
    assert_true(out[6] == 0.0f);
}

static void test_tcb_and_cardinal(void **state)
{
    (void)state;
    static const float t[5] = {0.0f, 0.4f, 1.5f, 1.9f, 3.0f};
    static const float v[10] = {0, 1, 2, 0, 1, 3, 4, 2, 2, 2}; /* dim 2 */
    float cin[10], cout[10], in[10], out[10];
    assert_int_equal(marey_curve_auto_tangents(t, v, 5, 2, NULL, cin, cout, NULL), MAREY_OK);
    /* Non-uniform Catmull-Rom: the derivative of the parabola through three keys. */
    for (int k = 1; k < 4; k++)
        for (int i = 0; i < 2; i++) {
            double t0 = t[k - 1], t1 = t[k], t2 = t[k + 1];
            double p0 = v[(k - 1) * 2 + i], p1 = v[k * 2 + i], p2 = v[(k + 1) * 2 + i];
            double d = p0 * (t1 - t2) / ((t0 - t1) * (t0 - t2)) +
                       p1 * ((t1 - t0) + (t1 - t2)) / ((t1 - t0) * (t1 - t2)) +
                       p2 * (t1 - t0) / ((t2 - t0) * (t2 - t1));
            assert_near(cout[k * 2 + i], d, 1e-5);
        }
    /* TCB with zeros is Catmull-Rom; the cardinal spline scales it by 1 − tension. */
    marey_tangent_options tcb0 = {MAREY_TANGENT_TCB, 0, 0, 0, NULL};
    marey_curve_auto_tangents(t, v, 5, 2, &tcb0, in, out, NULL);
    for (int j = 0; j < 10; j++) {
        assert_near(in[j], cin[j], 1e-6);
        assert_near(out[j], cout[j], 1e-6);
    }
    marey_tangent_options card = {MAREY_TANGENT_CARDINAL, 0.25f, 0, 0, NULL};
    marey_curve_auto_tangents(t, v, 5, 2, &card, in, out, NULL);
    for (int j = 0; j < 10; j++) assert_near(out[j], 0.75 * cout[j], 1e-6);
    card.tension = 1.0f;
    marey_curve_auto_tangents(t, v, 5, 2, &card, in, out, NULL);
    for (int j = 0; j < 10; j++) assert_true(out[j] == 0.0f);

    /* Continuity ≠ 0: in and out differ (a deliberate corner); bias tilts towards a side. */
    marey_tangent_options tc = {MAREY_TANGENT_TCB, 0, -0.6f, 0, NULL};
    marey_curve_auto_tangents(t, v, 5, 2, &tc, in, out, NULL);
    assert_true(fabsf(in[2] - out[2]) > 0.1f);
    /* continuity −1: the out tangent is (1 − b) times the right secant's weight only */
    tc.continuity = -1.0f;
    marey_curve_auto_tangents(t, v, 5, 2, &tc, in, out, NULL);
    double hm = t[1] - t[0], hp = t[2] - t[1];
    double dp = (v[4] - v[2]) / hp, dm = (v[2] - v[0]) / hm;
    assert_near(out[2], 2.0 * hm / (hm + hp) * dp, 1e-5);
    assert_near(in[2], 2.0 * hp / (hm + hp) * dm, 1e-5);
    marey_tangent_options tb = {MAREY_TANGENT_TCB, 0, 0, 1.0f, NULL}; /* full bias: the left secant */
    marey_curve_auto_tangents(t, v, 5, 2, &tb, in, out, NULL);
    assert_near(out[2], 2.0 * hp / (hm + hp) * dm, 1e-5);

    /* Per-key TCB wins over the defaults. */
    float per[15] = {0};
    per[2 * 3 + 0] = 1.0f; /* key 2: tension 1 */
    marey_tangent_options pk = {MAREY_TANGENT_TCB, 0.5f, 0, 0, per};
    marey_curve_auto_tangents(t, v, 5, 2, &pk, in, out, NULL);
    assert_true(out[4] == 0.0f && out[5] == 0.0f);
    assert_near(out[2], cout[2], 1e-6);

    /* Errors */
    float bad_t[3] = {0, 1, 1};
    marey_error e = {0};
    assert_int_equal(marey_curve_auto_tangents(bad_t, v, 3, 1, NULL, in, out, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "key 2"));
    assert_int_equal(marey_curve_auto_tangents(t, v, 5, 0, NULL, in, out, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_curve_auto_tangents(t, v, 0, 1, NULL, in, out, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    marey_tangent_options flat = {MAREY_TANGENT_FLAT, 0, 0, 0, NULL};
    marey_curve_auto_tangents(t, v, 5, 2, &flat, in, out, NULL);
    for (int j = 0; j < 10; j++) assert_true(in[j] == 0.0f && out[j] == 0.0f);
}

static double bez(double a, double b, double c, double d, double u)
{
    double w = 1 - u;
    return w * w * w * a + 3 * w * w * u * b + 3 * w * u * u * c + u * u * u * d;
}

static void test_bezier_solve_accuracy(void **state)
{
    (void)state;
    uint32_t seed = 7;
    double worst = 0;
    for (int trial = 0; trial < 2000; trial++) {
        seed = seed * 1664525u + 1013904223u;
        float r1 = (float)(seed >> 8) / 16777216.0f;
        seed = seed * 1664525u + 1013904223u;
        float r2 = (float)(seed >> 8) / 16777216.0f;
        /* monotone control abscissae, including zero-length handles (r = 0) */
        float x0 = 1.0f, x3 = 3.0f;
        float x1 = x0 + (trial % 5 == 0 ? 0.0f : r1) * (x3 - x0);
        float x2 = x3 - (trial % 7 == 0 ? 0.0f : r2) * (x3 - x1);
        for (int i = 0; i <= 20; i++) {
            float x = x0 + (x3 - x0) * (float)i / 20.0f;
            float u = marey_curve_bezier_solve(x0, x1, x2, x3, x);
            assert_true(u >= 0.0f && u <= 1.0f);
            double err = fabs(bez(x0, x1, x2, x3, u) - x);
            worst = fmax(worst, err);
        }
    }
    /* The solve converges to 1e-9 of the span in double; rounding u to float moves x by
     * x'(u) · ulp(u) ≤ 3 · span · 6e-8 ≈ 4e-7 for span 2. */
    if (worst > 4e-7) fail_msg("x(u) = t solved to %.3g only", worst);
    assert_true(marey_curve_bezier_solve(0, 0.3f, 0.6f, 1, -1.0f) == 0.0f);
    assert_true(marey_curve_bezier_solve(0, 0.3f, 0.6f, 1, 2.0f) == 1.0f);
}

static void test_bezier_keys_and_clamped_handles(void **state)
{
    (void)state;
    static const float t[3] = {0.0f, 1.0f, 1.5f};
    static const float v[3] = {0.0f, 2.0f, 1.0f};
    /* Key 0 out handle far beyond the next key in time (x would fold back unclamped), key 1
     * in handle pointing the wrong way. */
    float h[12] = {-0.5f, 0.0f, 1.6f, 1.5f, /* key 0: in, out */
                   1.2f, 2.5f, 1.2f, 2.5f,  /* key 1 */
                   1.3f, 1.2f, 1.7f, 0.8f}; /* key 2 */
    marey_curve c;
    memset(&c, 0, sizeof c);
    c.dim = 1;
    c.key_count = 3;
    c.times = t;
    c.values = v;
    c.handles = h;
    c.interp = MAREY_INTERP_BEZIER;
    assert_int_equal(marey_curve_validate(&c, NULL), MAREY_OK);
    float prev = 0, vv, d;
    for (int i = 0; i <= 1000; i++) {
        float tt = 1.5f * (float)i / 1000.0f;
        marey_curve_eval(&c, tt, NULL, &vv, &d);
        assert_true(isfinite(vv) && isfinite(d));
        /* a function of time: no jumps between dense samples (|Δv| ≤ 0.05 over 1.5 ms) */
        if (i) assert_true(fabsf(vv - prev) < 0.05f);
        prev = vv;
    }
    for (int k = 0; k < 3; k++) {
        marey_curve_eval(&c, t[k], NULL, &vv, NULL);
        assert_true(vv == v[k]);
    }

    /* Handles at the thirds reproduce the Hermite curve with the same tangents. */
    static const float t5[5] = {0.0f, 0.3f, 1.4f, 1.85f, 2.65f};
    static const float v5[5] = {0.0f, 1.2f, -0.4f, 0.9f, 0.5f};
    float in[5], out[5], hh[20];
    marey_curve_auto_tangents(t5, v5, 5, 1, NULL, in, out, NULL);
    marey_curve_handles_from_tangents(t5, v5, 5, 1, in, out, hh);
    marey_curve hc = hermite(t5, v5, 5, in, out), bc = hc;
    bc.handles = hh;
    bc.interp = MAREY_INTERP_BEZIER;
    for (int i = 0; i <= 500; i++) {
        float tt = 2.65f * (float)i / 500.0f, a, b, da, db;
        marey_curve_eval(&hc, tt, NULL, &a, &da);
        marey_curve_eval(&bc, tt, NULL, &b, &db);
        /* float rounding of the handles (ulp of 2.65 ≈ 2.4e-7) times slopes ≤ 5 */
        assert_near(a, b, 5e-6);
        assert_near(da, db, 5e-5);
    }
}

static void test_easing_presets(void **state)
{
    (void)state;
    for (int e = 0; e < MAREY_EASE_COUNT; e++) {
        float d0, d1;
        assert_true(marey_ease_eval((marey_ease)e, 0.0f, &d0) == 0.0f);
        assert_near(marey_ease_eval((marey_ease)e, 1.0f, &d1), 1.0, 1e-7);
        float prev = -1;
        for (int i = 0; i <= 1000; i++) {
            float u = (float)i / 1000.0f, d;
            float y = marey_ease_eval((marey_ease)e, u, &d);
            assert_true(y >= prev - 1e-7f); /* monotone: a pace, never backwards */
            prev = y;
            if (i > 0 && i < 1000) {
                double h = 1e-3;
                double fd = ((double)marey_ease_eval((marey_ease)e, (float)(u + h), NULL) -
                             (double)marey_ease_eval((marey_ease)e, (float)(u - h), NULL)) /
                            ((double)(float)(u + h) - (double)(float)(u - h));
                /* The slope as a function of u varies fastest where the handle is zero
                 * length; 5e-3 covers the curvature term h²y'''/6 there. */
                assert_near(d, fd, 5e-3 * (1 + fabs(fd)));
            }
        }
        if (e == MAREY_EASE_IN || e == MAREY_EASE_IN_OUT) assert_true(d0 == 0.0f); /* slow start */
        if (e == MAREY_EASE_OUT || e == MAREY_EASE_IN_OUT) assert_near(d1, 0.0, 1e-6); /* slow end */
        if (e == MAREY_EASE_LINEAR) assert_near(marey_ease_eval(MAREY_EASE_LINEAR, 0.3f, NULL), 0.3, 1e-7);
    }
    /* ease-in-out is symmetric: y(1 − u) = 1 − y(u) */
    for (int i = 0; i <= 100; i++) {
        float u = (float)i / 100.0f;
        assert_near(marey_ease_eval(MAREY_EASE_IN_OUT, 1.0f - u, NULL), 1.0 - marey_ease_eval(MAREY_EASE_IN_OUT, u, NULL),
                    2e-7);
    }
    /* A Bézier curve with the preset's handles follows the function between its keys. */
    static const float t[3] = {0.5f, 1.0f, 2.25f};
    static const float v[3] = {1.0f, -2.0f, 3.0f};
    float hd[12];
    marey_curve c;
    memset(&c, 0, sizeof c);
    c.dim = 1;
    c.key_count = 3;
    c.times = t;
    c.values = v;
    c.handles = hd;
    c.interp = MAREY_INTERP_BEZIER;
    for (int e = 0; e < MAREY_EASE_COUNT; e++) {
        marey_curve_handles_ease(t, v, 3, 1, (marey_ease)e, hd);
        for (int k = 0; k < 2; k++)
            for (int i = 0; i <= 50; i++) {
                float u = (float)i / 50.0f, tt = t[k] + (t[k + 1] - t[k]) * u, val;
                marey_curve_eval(&c, tt, NULL, &val, NULL);
                float expect = v[k] + (v[k + 1] - v[k]) * marey_ease_eval((marey_ease)e, (tt - t[k]) / (t[k + 1] - t[k]), NULL);
                assert_near(val, expect, 2e-6);
            }
    }
    float cp[4];
    marey_ease_control_points(MAREY_EASE_IN_OUT, cp);
    assert_near(cp[0], 0.42, 1e-7);
    assert_near(cp[2], 0.58, 1e-7);
    assert_string_equal(marey_ease_name(MAREY_EASE_IN_OUT), "in-out");
    assert_string_equal(marey_tangent_mode_name(MAREY_TANGENT_TCB), "tcb");
    assert_null(marey_tangent_mode_name(MAREY_TANGENT_MODE_COUNT));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_monotone_never_overshoots),
        cmocka_unit_test(test_tcb_and_cardinal),
        cmocka_unit_test(test_bezier_solve_accuracy),
        cmocka_unit_test(test_bezier_keys_and_clamped_handles),
        cmocka_unit_test(test_easing_presets),
    };
    return marey_test_run(tests, NULL, NULL);
}
