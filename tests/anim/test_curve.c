/* Curve evaluation: keys, the Hermite basis, C1 continuity with uneven spacing,
 * derivatives, extrapolation, the cursor, validation, quaternion curves. */
#include "test_common.h"

#include "marey/curve.h"

#include <float.h>
#include <string.h>

/* Uneven key spacing (intervals 0.3, 1.1, 0.45, 0.8): the case the multi-key Hermite form
 * exists for. */
static const float k_times[5] = {0.0f, 0.3f, 1.4f, 1.85f, 2.65f};
static const float k_values[5] = {0.0f, 1.2f, -0.4f, 0.9f, 0.5f};

static marey_curve scalar_curve(marey_interp interp, const float *in, const float *out,
                                const float *handles)
{
    marey_curve c;
    memset(&c, 0, sizeof c);
    c.dim = 1;
    c.key_count = 5;
    c.times = k_times;
    c.values = k_values;
    c.in_tangents = in;
    c.out_tangents = out;
    c.handles = handles;
    c.interp = interp;
    return c;
}

static float eval1(const marey_curve *c, float t, float *d)
{
    float v;
    marey_curve_eval(c, t, NULL, &v, d);
    return v;
}

static void test_hermite_basis_partition_of_unity(void **state)
{
    (void)state;
    for (int i = 0; i <= 1000; i++) {
        float u = (float)i / 1000.0f, h[4], dh[4];
        marey_curve_hermite_basis(u, h, dh);
        /* h01 is computed as 1 − h00 (see curve.c), so the sum is 1 to the last bit. */
        assert_true(h[0] + h[1] == 1.0f);
        assert_true(dh[0] + dh[1] == 0.0f);
        /* The lecture's polynomials, to float rounding of a degree-3 evaluation
         * (terms ≤ 3 in size, a few ulps of 3: 1e-6). */
        double ud = u;
        assert_near(h[0], 2 * ud * ud * ud - 3 * ud * ud + 1, 1e-6);
        assert_near(h[1], -2 * ud * ud * ud + 3 * ud * ud, 1e-6);
        assert_near(h[2], ud * ud * ud - 2 * ud * ud + ud, 1e-6);
        assert_near(h[3], ud * ud * ud - ud * ud, 1e-6);
    }
    float h[4];
    marey_curve_hermite_basis(0.0f, h, NULL);
    assert_true(h[0] == 1.0f && h[1] == 0.0f && h[2] == 0.0f && h[3] == 0.0f);
    marey_curve_hermite_basis(1.0f, h, NULL);
    assert_true(h[0] == 0.0f && h[1] == 1.0f && h[2] == 0.0f && h[3] == 0.0f);
}

static void test_curves_pass_through_keys(void **state)
{
    (void)state;
    float in[5], out[5], handles[20];
    assert_int_equal(marey_curve_auto_tangents(k_times, k_values, 5, 1, NULL, in, out, NULL), MAREY_OK);
    marey_curve_handles_ease(k_times, k_values, 5, 1, MAREY_EASE_IN_OUT, handles);
    for (int m = MAREY_INTERP_STEP; m <= MAREY_INTERP_BEZIER; m++) {
        marey_curve c = scalar_curve((marey_interp)m, in, out, handles);
        assert_int_equal(marey_curve_validate(&c, NULL), MAREY_OK);
        for (int k = 0; k < 5; k++) {
            /* Exact: every form reduces to the key at u = 0 (and at u = 1 for the last). */
            float v = eval1(&c, k_times[k], NULL);
            if (v != k_values[k]) fail_msg("mode %d key %d: %.9g != %.9g", m, k, v, k_values[k]);
        }
    }
    /* Every TCB / cardinal / monotone variant too. */
    marey_tangent_options modes[] = {{MAREY_TANGENT_CARDINAL, 0.4f, 0, 0, NULL},
                                     {MAREY_TANGENT_TCB, 0.2f, -0.5f, 0.3f, NULL},
                                     {MAREY_TANGENT_MONOTONE, 0, 0, 0, NULL},
                                     {MAREY_TANGENT_FLAT, 0, 0, 0, NULL}};
    for (size_t j = 0; j < sizeof modes / sizeof modes[0]; j++) {
        assert_int_equal(marey_curve_auto_tangents(k_times, k_values, 5, 1, &modes[j], in, out, NULL), MAREY_OK);
        marey_curve c = scalar_curve(MAREY_INTERP_HERMITE, in, out, NULL);
        for (int k = 0; k < 5; k++) assert_true(eval1(&c, k_times[k], NULL) == k_values[k]);
    }
}

/* Derivative at t from three samples at a, b, c (Lagrange, in double): second order, so
 * inside a cubic segment its error is |f'''| · |a − b| · |a − c| / 6. */
static double lagrange_d(double t, double a, double fa, double b, double fb, double c, double fc)
{
    return fa * ((t - b) + (t - c)) / ((a - b) * (a - c)) + fb * ((t - a) + (t - c)) / ((b - a) * (b - c)) +
           fc * ((t - a) + (t - b)) / ((c - a) * (c - b));
}

/* Max |f'''| of the Hermite segments of a scalar curve: f''' = (12(p−q) + 6Δ(m0+m1)) / Δ³. */
static double max_third_derivative(const marey_curve *c)
{
    double m = 0;
    for (uint32_t k = 0; k + 1 < c->key_count; k++) {
        double dt = (double)c->times[k + 1] - c->times[k];
        double f3 = (12.0 * ((double)c->values[k] - c->values[k + 1]) +
                     6.0 * dt * ((double)c->out_tangents[k] + c->in_tangents[k + 1])) / (dt * dt * dt);
        if (fabs(f3) > m) m = fabs(f3);
    }
    return m;
}

/* Measures the jump of the derivative at interior key k from one-sided second-order
 * differences of the curve values alone (the analytic derivative is not used). */
static double derivative_jump(const marey_curve *c, uint32_t k, double h, double *tol)
{
    double tk = c->times[k];
    float tl1 = (float)(tk - h), tl2 = (float)(tk - 2 * h), tr1 = (float)(tk + h), tr2 = (float)(tk + 2 * h);
    double f0 = eval1(c, (float)tk, NULL);
    double left = lagrange_d(tk, tk, f0, tl1, eval1(c, tl1, NULL), tl2, eval1(c, tl2, NULL));
    double right = lagrange_d(tk, tk, f0, tr1, eval1(c, tr1, NULL), tr2, eval1(c, tr2, NULL));
    /* Tolerance: truncation |f'''| · h · 2h / 6 on each side, plus rounding: each float
     * evaluation is within ~8 ulps of its magnitude F (a handful of products and sums),
     * and the weights sum to 4/h in absolute value, so 4/h · 8 · FLT_EPSILON · F per side. */
    double F = 0;
    for (uint32_t i = 0; i < c->key_count; i++) F = fmax(F, fabs(c->values[i]));
    F = 2 * F + 1;
    double m3 = max_third_derivative(c);
    *tol = 2 * (m3 * h * h / 3.0 + 32.0 * FLT_EPSILON * F / h);
    return fabs(left - right);
}

static void check_c1(const marey_curve *c, const char *what)
{
    for (uint32_t k = 1; k + 1 < c->key_count; k++) {
        double tol;
        double jump = derivative_jump(c, k, 4e-3, &tol);
        if (!(jump <= tol)) fail_msg("%s: derivative jumps by %.3g at key %u (tolerance %.3g)", what, jump, k, tol);
        /* The measurement agrees with the analytic in/out tangent. */
        float d;
        eval1(c, c->times[k], &d);
        assert_near(d, c->out_tangents[k], 1e-5 * (1 + fabs(d)));
    }
}

static void test_c1_at_interior_keys_uneven_spacing(void **state)
{
    (void)state;
    float in[5], out[5];
    /* Explicit Hermite tangents (in == out) */
    float m[5] = {0.5f, 2.0f, -1.5f, 0.7f, -0.2f};
    marey_curve c = scalar_curve(MAREY_INTERP_HERMITE, m, m, NULL);
    check_c1(&c, "explicit hermite");

    marey_tangent_options cr = {MAREY_TANGENT_CATMULL_ROM, 0, 0, 0, NULL};
    marey_tangent_options card = {MAREY_TANGENT_CARDINAL, 0.35f, 0, 0, NULL};
    float tcb_keys[15] = {0, 0, 0, 0.3f, 0, 0.5f, -0.2f, 0, -0.4f, 0.6f, 0, 0.1f, 0, 0, 0};
    marey_tangent_options tcb = {MAREY_TANGENT_TCB, 0, 0, 0, tcb_keys};
    const marey_tangent_options *opts[3] = {&cr, &card, &tcb};
    const char *names[3] = {"catmull-rom", "cardinal", "tcb continuity 0"};
    for (int j = 0; j < 3; j++) {
        assert_int_equal(marey_curve_auto_tangents(k_times, k_values, 5, 1, opts[j], in, out, NULL), MAREY_OK);
        c = scalar_curve(MAREY_INTERP_HERMITE, in, out, NULL);
        check_c1(&c, names[j]);
    }
}

static void test_c1_measurement_detects_a_kink(void **state)
{
    (void)state;
    /* The same measurement on the uniform-parameter Catmull-Rom tangent (p_{k+1} − p_{k−1}) / 2
     * used as if it were per second — the classic mistake with uneven keys — must fail. */
    float in[5], out[5];
    for (int k = 0; k < 5; k++) {
        int a = k > 0 ? k - 1 : 0, b = k < 4 ? k + 1 : 4;
        float per_param = 0.5f * (k_values[b] - k_values[a]);
        /* in: per-second over the left interval, out: over the right one */
        float hl = k > 0 ? k_times[k] - k_times[k - 1] : k_times[1] - k_times[0];
        float hr = k < 4 ? k_times[k + 1] - k_times[k] : hl;
        in[k] = per_param / hl;
        out[k] = per_param / hr;
    }
    marey_curve c = scalar_curve(MAREY_INTERP_HERMITE, in, out, NULL);
    double tol;
    double jump = derivative_jump(&c, 1, 4e-3, &tol);
    assert_true(jump > 10 * tol);
}

static void test_derivative_matches_finite_differences(void **state)
{
    (void)state;
    float in[5], out[5], handles[20];
    marey_curve_auto_tangents(k_times, k_values, 5, 1, NULL, in, out, NULL);
    marey_curve_handles_ease(k_times, k_values, 5, 1, MAREY_EASE_IN_OUT, handles);
    /* Nudge one handle so the Bézier segment's x(u) is not the ease's symmetric one. */
    handles[2 * 4 + 2] += 0.1f;
    for (int m = MAREY_INTERP_LINEAR; m <= MAREY_INTERP_BEZIER; m++) {
        marey_curve c = scalar_curve((marey_interp)m, in, out, handles);
        for (int i = 1; i < 200; i++) {
            float t = 2.65f * (float)i / 200.0f;
            /* keep the stencil inside one segment */
            bool near_key = false;
            for (int k = 0; k < 5; k++) near_key |= fabsf(t - k_times[k]) < 0.01f;
            if (near_key) continue;
            float d;
            eval1(&c, t, &d);
            double h = 1e-3;
            double fd = ((double)eval1(&c, (float)(t + h), NULL) - eval1(&c, (float)(t - h), NULL)) /
                        ((double)(float)(t + h) - (double)(float)(t - h));
            /* central difference: truncation h²|f'''|/6 (≤ 1e-6·|f'''|, f''' ≤ ~200 for
             * these keys → 2e-4) plus rounding 2·8·eps·F/(2h) with F ≤ 4 → 5e-4. */
            if (fabs(d - fd) > 1e-3 * (1 + fabs(fd)))
                fail_msg("mode %d t %.4f: derivative %.6g, finite difference %.6g", m, (double)t, (double)d, fd);
        }
    }
}

static void test_extrapolation_modes(void **state)
{
    (void)state;
    float in[5], out[5];
    marey_curve_auto_tangents(k_times, k_values, 5, 1, NULL, in, out, NULL);
    marey_curve c = scalar_curve(MAREY_INTERP_HERMITE, in, out, NULL);
    const float t0 = k_times[0], t1 = k_times[4], P = t1 - t0;
    float v, d, vr, dr;

    c.pre = c.post = MAREY_EXTRAP_CONSTANT;
    v = eval1(&c, -3.0f, &d);
    assert_true(v == k_values[0] && d == 0.0f);
    v = eval1(&c, 9.0f, &d);
    assert_true(v == k_values[4] && d == 0.0f);

    c.pre = c.post = MAREY_EXTRAP_LINEAR;
    v = eval1(&c, t1 + 0.5f, &d);
    assert_near(d, in[4], 1e-6);
    assert_near(v, k_values[4] + 0.5 * in[4], 1e-5);
    v = eval1(&c, t0 - 0.25f, &d);
    assert_near(d, out[0], 1e-6);
    assert_near(v, k_values[0] - 0.25 * out[0], 1e-5);

    /* Periodic modes: compare with the matching time inside; the time shift by P rounds
     * in float (P ≈ 2.65, ulp 2.4e-7) and moves the curve by slope·ulp ≤ 1e-5. */
    c.pre = c.post = MAREY_EXTRAP_CYCLE;
    for (int i = 0; i < 50; i++) {
        float t = t0 + P * (float)i / 50.0f + 0.013f;
        v = eval1(&c, t + 2 * P, &d);
        vr = eval1(&c, t, &dr);
        assert_near(v, vr, 2e-5);
        assert_near(d, dr, 2e-4);
        v = eval1(&c, t - 3 * P, &d);
        assert_near(v, vr, 2e-5);
        assert_near(d, dr, 2e-4);
    }
    c.pre = c.post = MAREY_EXTRAP_CYCLE_OFFSET;
    float delta = k_values[4] - k_values[0];
    for (int i = 0; i < 50; i++) {
        float t = t0 + P * (float)i / 50.0f + 0.013f;
        vr = eval1(&c, t, &dr);
        v = eval1(&c, t + 2 * P, &d);
        assert_near(v, vr + 2 * delta, 2e-5);
        assert_near(d, dr, 2e-4);
        v = eval1(&c, t - P, &d);
        assert_near(v, vr - delta, 2e-5);
    }
    /* Offset cycles join continuously at the end key. */
    assert_near(eval1(&c, t1 + 1e-4f, NULL), k_values[4], 1e-3);

    c.pre = c.post = MAREY_EXTRAP_PINGPONG;
    for (int i = 1; i < 50; i++) {
        float tau = P * (float)i / 50.0f;
        vr = eval1(&c, t1 - tau, &dr);
        v = eval1(&c, t1 + tau, &d);
        assert_near(v, vr, 2e-5);
        assert_near(d, -dr, 2e-4); /* the mirrored curve runs backwards */
        vr = eval1(&c, t0 + tau, &dr);
        v = eval1(&c, t0 - tau, &d);
        assert_near(v, vr, 2e-5);
        assert_near(d, -dr, 2e-4);
        /* two reflections: forwards again */
        v = eval1(&c, t0 + 2 * P + tau, &d);
        vr = eval1(&c, t0 + tau, &dr);
        assert_near(v, vr, 3e-5);
        assert_near(d, dr, 3e-4);
    }
    /* Far away times stay finite. */
    v = eval1(&c, 1e30f, &d);
    assert_true(isfinite(v) && isfinite(d));
    v = eval1(&c, NAN, &d);
    assert_true(isnan(v));
}

static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static void test_cursor_matches_cold_search(void **state)
{
    (void)state;
    enum { N = 257 };
    float times[N], values[N * 3], in[N * 3], out[N * 3];
    uint32_t seed = 42;
    float t = 0;
    for (int k = 0; k < N; k++) {
        t += 0.01f + (float)(lcg(&seed) % 1000) * 1e-4f;
        times[k] = t;
        for (int i = 0; i < 3; i++) values[k * 3 + i] = (float)(lcg(&seed) % 2000) * 1e-3f - 1.0f;
    }
    marey_curve_auto_tangents(times, values, N, 3, NULL, in, out, NULL);
    marey_curve c;
    memset(&c, 0, sizeof c);
    c.dim = 3;
    c.key_count = N;
    c.times = times;
    c.values = values;
    c.in_tangents = in;
    c.out_tangents = out;
    c.interp = MAREY_INTERP_HERMITE;
    c.post = MAREY_EXTRAP_CYCLE;
    marey_curve_cursor cur = {0};
    /* Sequential playback at 1/60 s through the keys and one cycle past the end. */
    for (float tt = -0.5f; tt < 2 * times[N - 1]; tt += 1.0f / 60.0f) {
        float a[3], b[3], da[3], db[3];
        marey_curve_eval(&c, tt, &cur, a, da);
        marey_curve_eval(&c, tt, NULL, b, db);
        assert_memory_equal(a, b, sizeof a);
        assert_memory_equal(da, db, sizeof da);
    }
    /* Random times, and find_key against a linear scan. */
    marey_curve_cursor cur2 = {0};
    for (int i = 0; i < 5000; i++) {
        float tt = (float)(lcg(&seed) % 100000) * 1e-5f * (times[N - 1] + 1.0f) - 0.5f;
        if (i % 7 == 0) tt = times[lcg(&seed) % N]; /* exactly on keys */
        float a[3], b[3];
        marey_curve_eval(&c, tt, &cur2, a, NULL);
        marey_curve_eval(&c, tt, NULL, b, NULL);
        assert_memory_equal(a, b, sizeof a);
        uint32_t expect = 0;
        for (uint32_t k = 0; k < N; k++)
            if (times[k] <= tt) expect = k;
        marey_curve_cursor hint = {lcg(&seed) % (N + 5)}; /* any hint, even out of range */
        assert_int_equal(marey_curve_find_key(&c, tt, &hint), expect);
    }
}

static void test_validation_failures(void **state)
{
    (void)state;
    float in[5] = {0}, out[5] = {0};
    marey_curve c = scalar_curve(MAREY_INTERP_LINEAR, NULL, NULL, NULL);
    marey_error e;
    assert_int_equal(marey_curve_validate(&c, NULL), MAREY_OK);

    float unsorted[5] = {0.0f, 0.5f, 0.4f, 1.0f, 2.0f};
    c.times = unsorted;
    memset(&e, 0, sizeof e);
    assert_int_equal(marey_curve_validate(&c, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "key 2"));
    assert_non_null(strstr(e.message, "increase"));
    float dup[5] = {0.0f, 0.5f, 0.5f, 1.0f, 2.0f};
    c.times = dup;
    assert_int_equal(marey_curve_validate(&c, NULL), MAREY_ERROR_INVALID_DATA);
    float nan_t[5] = {0.0f, NAN, 1.5f, 1.7f, 2.0f};
    c.times = nan_t;
    assert_int_equal(marey_curve_validate(&c, NULL), MAREY_ERROR_INVALID_DATA);
    c.times = k_times;

    c.interp = MAREY_INTERP_HERMITE; /* no tangents */
    memset(&e, 0, sizeof e);
    assert_int_equal(marey_curve_validate(&c, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "tangents"));
    c.in_tangents = in;
    assert_int_equal(marey_curve_validate(&c, NULL), MAREY_ERROR_INVALID_DATA); /* out missing */
    c.out_tangents = out;
    assert_int_equal(marey_curve_validate(&c, NULL), MAREY_OK);

    /* Only a segment that uses HERMITE needs tangents. */
    uint8_t modes[5] = {MAREY_INTERP_LINEAR, MAREY_INTERP_LINEAR, MAREY_INTERP_STEP, MAREY_INTERP_LINEAR,
                        MAREY_INTERP_HERMITE};
    marey_curve lin = scalar_curve(MAREY_INTERP_LINEAR, NULL, NULL, NULL);
    lin.key_interp = modes;
    assert_int_equal(marey_curve_validate(&lin, NULL), MAREY_OK); /* the last key starts no segment */
    modes[1] = MAREY_INTERP_BEZIER;
    assert_int_equal(marey_curve_validate(&lin, NULL), MAREY_ERROR_INVALID_DATA); /* no handles */
    modes[1] = MAREY_INTERP_SQUAD;
    assert_int_equal(marey_curve_validate(&lin, NULL), MAREY_ERROR_INVALID_DATA); /* scalar */
    modes[1] = 77;
    assert_int_equal(marey_curve_validate(&lin, NULL), MAREY_ERROR_INVALID_DATA);

    marey_curve d = scalar_curve(MAREY_INTERP_LINEAR, NULL, NULL, NULL);
    d.dim = 0;
    assert_int_equal(marey_curve_validate(&d, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    d.dim = 1;
    d.key_count = 0;
    assert_int_equal(marey_curve_validate(&d, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    d.key_count = 5;
    d.values = NULL;
    assert_int_equal(marey_curve_validate(&d, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    d.values = k_values;
    d.post = MAREY_EXTRAP_COUNT;
    assert_int_equal(marey_curve_validate(&d, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    d.post = MAREY_EXTRAP_CONSTANT;
    d.type = MAREY_CURVE_QUAT; /* dim 1 */
    assert_int_equal(marey_curve_validate(&d, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_curve_validate(NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
}

/* ---- quaternions ------------------------------------------------------------------------ */

static void make_quat_keys(float *q, float *times, int n)
{
    for (int k = 0; k < n; k++) {
        marey_vec3 axis = marey_vec3_make(sinf(1.3f * k), cosf(0.7f * k), 0.5f);
        marey_quat r = marey_quat_from_axis_angle(axis, 0.9f + 0.6f * k);
        /* Alternate signs: the curve must take the short way regardless of the stored sign. */
        if (k % 2) r = marey_quat_negate(r);
        q[k * 4 + 0] = r.x;
        q[k * 4 + 1] = r.y;
        q[k * 4 + 2] = r.z;
        q[k * 4 + 3] = r.w;
        times[k] = k == 0 ? 0.0f : times[k - 1] + 0.25f + 0.3f * (float)(k % 3);
    }
}

static void test_quat_curves_unit_and_through_keys(void **state)
{
    (void)state;
    enum { N = 6 };
    float q[N * 4], times[N], in[N * 4], out[N * 4];
    make_quat_keys(q, times, N);
    /* Hermite tangents on a sign-consistent copy (glTF exporters store such keys). */
    float qc[N * 4];
    memcpy(qc, q, sizeof q);
    for (int k = 1; k < N; k++) {
        float dot = 0;
        for (int i = 0; i < 4; i++) dot += qc[k * 4 + i] * qc[(k - 1) * 4 + i];
        if (dot < 0)
            for (int i = 0; i < 4; i++) qc[k * 4 + i] = -qc[k * 4 + i];
    }
    marey_curve_auto_tangents(times, qc, N, 4, NULL, in, out, NULL);
    marey_interp modes[3] = {MAREY_INTERP_LINEAR, MAREY_INTERP_HERMITE, MAREY_INTERP_SQUAD};
    for (int m = 0; m < 3; m++) {
        marey_curve c;
        memset(&c, 0, sizeof c);
        c.type = MAREY_CURVE_QUAT;
        c.dim = 4;
        c.key_count = N;
        c.times = times;
        c.values = modes[m] == MAREY_INTERP_HERMITE ? qc : q;
        c.in_tangents = in;
        c.out_tangents = out;
        c.interp = modes[m];
        c.pre = MAREY_EXTRAP_LINEAR;
        c.post = MAREY_EXTRAP_CYCLE_OFFSET;
        assert_int_equal(marey_curve_validate(&c, NULL), MAREY_OK);
        for (int k = 0; k < N; k++) {
            float v[4];
            marey_curve_eval(&c, times[k], NULL, v, NULL);
            /* The key, up to sign (q and −q are one rotation) and a few ulps of
             * renormalisation. */
            float dot = 0;
            for (int i = 0; i < 4; i++) dot += v[i] * c.values[k * 4 + i];
            assert_near(fabsf(dot), 1.0, 2e-6);
        }
        marey_curve_cursor cur = {0};
        float prev[4] = {0};
        for (int i = 0; i <= 2000; i++) {
            float t = -0.5f + (times[N - 1] + 1.5f) * (float)i / 2000.0f, v[4], d[4];
            marey_curve_eval(&c, t, &cur, v, d);
            float len = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
            /* Unit to a few float ulps (normalise or slerp of unit inputs: ≤ 4 eps). */
            if (fabsf(len - 1.0f) > 1e-6f) fail_msg("mode %d t %.4f: |q| = %.9g", m, (double)t, (double)len);
            /* The derivative is tangent to the sphere: q · q' = 0 (relative 1e-4 of |q'|). */
            float qd = v[0] * d[0] + v[1] * d[1] + v[2] * d[2] + v[3] * d[3];
            float dl = sqrtf(d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + d[3] * d[3]);
            assert_true(fabsf(qd) <= 1e-4f * (1 + dl));
            /* The rotation is continuous (q and −q alike); the sign itself follows the
             * stored keys (see marey_curve_quat_make_continuous). */
            if (i > 0 && t > 0 && t < times[N - 1]) {
                float dot = 0;
                for (int j = 0; j < 4; j++) dot += v[j] * prev[j];
                assert_true(fabsf(dot) > 0.9f);
            }
            memcpy(prev, v, sizeof prev);
        }
        /* Derivative vs finite differences inside segments. */
        for (int i = 1; i < 100; i++) {
            float t = times[N - 1] * (float)i / 100.0f;
            bool near_key = false;
            for (int k = 0; k < N; k++) near_key |= fabsf(t - times[k]) < 0.01f;
            if (near_key) continue;
            float v[4], d[4], vp[4], vm[4];
            float h = 2e-3f;
            marey_curve_eval(&c, t, NULL, v, d);
            marey_curve_eval(&c, t + h, NULL, vp, NULL);
            marey_curve_eval(&c, t - h, NULL, vm, NULL);
            double hh = (double)(t + h) - (double)(t - h);
            for (int j = 0; j < 4; j++) {
                double fd = ((double)vp[j] - vm[j]) / hh;
                /* truncation h²|q'''|/6 ≈ 1e-5 for angular speeds ≲ 10 rad/s, rounding
                 * 2·4 eps / (2h) ≈ 1.2e-4 */
                if (fabs(d[j] - fd) > 2e-3 * (1 + fabs(fd)))
                    fail_msg("mode %d t %.4f comp %d: %.6g vs %.6g", m, (double)t, j, (double)d[j], fd);
            }
        }
    }
}

/* A QUAT curve through the n keys (q, times) with the given interpolation, constant
 * extrapolation and no tangents. */
static marey_curve quat_curve(const float *q, const float *times, uint32_t n, marey_interp interp)
{
    marey_curve c;
    memset(&c, 0, sizeof c);
    c.type = MAREY_CURVE_QUAT;
    c.dim = 4;
    c.key_count = n;
    c.times = times;
    c.values = q;
    c.interp = interp;
    return c;
}

/* q* q' of a curve's value v and derivative d: half the angular velocity (in the body
 * frame, ω = 2 q* q'), whatever the sign of q. */
static marey_quat half_omega(const float v[4], const float d[4])
{
    return marey_quat_mul(marey_quat_conjugate(marey_quat_make(v[0], v[1], v[2], v[3])),
                          marey_quat_make(d[0], d[1], d[2], d[3]));
}

static void test_quat_make_continuous(void **state)
{
    (void)state;
    enum { N = 6 };
    float q[N * 4], times[N];
    make_quat_keys(q, times, N);
    marey_curve c = quat_curve(q, times, N, MAREY_INTERP_SQUAD);
    bool flipped = false;
    float prev[4];
    for (int i = 0; i <= 400; i++) {
        float v[4];
        marey_curve_eval(&c, times[N - 1] * (float)i / 400.0f, NULL, v, NULL);
        if (i && v[0] * prev[0] + v[1] * prev[1] + v[2] * prev[2] + v[3] * prev[3] < 0) flipped = true;
        memcpy(prev, v, sizeof v);
    }
    assert_true(flipped); /* the alternating stored signs show through */
    assert_true(marey_curve_quat_make_continuous(q, N) > 0);
    assert_int_equal(marey_curve_quat_make_continuous(q, N), 0); /* idempotent */
    for (int i = 0; i <= 400; i++) {
        float v[4];
        marey_curve_eval(&c, times[N - 1] * (float)i / 400.0f, NULL, v, NULL);
        if (i) assert_true(v[0] * prev[0] + v[1] * prev[1] + v[2] * prev[2] + v[3] * prev[3] > 0.9f);
        memcpy(prev, v, sizeof v);
    }
}

static void test_quat_squad_is_c1_for_even_keys(void **state)
{
    (void)state;
    enum { N = 5 };
    float q[N * 4], times[N];
    make_quat_keys(q, times, N);
    for (int k = 0; k < N; k++) times[k] = 0.5f * (float)k;
    marey_curve c = quat_curve(q, times, N, MAREY_INTERP_SQUAD);
    for (int k = 1; k < N - 1; k++) {
        /* Angular velocity just left and right of the key, from the analytic derivative
         * (ω = 2 q* q', which removes the sign of q). */
        float e = 1e-4f;
        float vl[4], dl[4], vr[4], dr[4];
        marey_curve_eval(&c, times[k] - e, NULL, vl, dl);
        marey_curve_eval(&c, times[k] + e, NULL, vr, dr);
        marey_quat wl = half_omega(vl, dl), wr = half_omega(vr, dr);
        /* Over 2e-4 s the velocity changes by |ω'|·2e-4 ≲ 1e-2 for these keys. */
        assert_near(wl.x, wr.x, 2e-2);
        assert_near(wl.y, wr.y, 2e-2);
        assert_near(wl.z, wr.z, 2e-2);
    }
    /* ... while LINEAR (slerp) has a kink at the same keys. */
    c.interp = MAREY_INTERP_LINEAR;
    float vl[4], dl[4], vr[4], dr[4];
    marey_curve_eval(&c, times[2] - 1e-4f, NULL, vl, dl);
    marey_curve_eval(&c, times[2] + 1e-4f, NULL, vr, dr);
    marey_quat wl = half_omega(vl, dl), wr = half_omega(vr, dr);
    double jump = fabs(wl.x - wr.x) + fabs(wl.y - wr.y) + fabs(wl.z - wr.z);
    assert_true(jump > 0.1);
}

static void test_quat_extrapolation(void **state)
{
    (void)state;
    enum { N = 4 };
    float q[N * 4], times[N];
    make_quat_keys(q, times, N);
    marey_curve c = quat_curve(q, times, N, MAREY_INTERP_LINEAR);
    /* LINEAR: constant angular velocity after the end, equal to the last segment's. */
    c.post = MAREY_EXTRAP_LINEAR;
    float v1[4], d1[4], v2[4], d2[4], vin[4], din[4];
    marey_curve_eval(&c, times[N - 1] - 0.01f, NULL, vin, din);
    marey_curve_eval(&c, times[N - 1] + 0.3f, NULL, v1, d1);
    marey_curve_eval(&c, times[N - 1] + 1.7f, NULL, v2, d2);
    marey_quat w_in = half_omega(vin, din), w1 = half_omega(v1, d1), w2 = half_omega(v2, d2);
    assert_near(w1.x, w_in.x, 1e-4);
    assert_near(w1.y, w_in.y, 1e-4);
    assert_near(w1.z, w_in.z, 1e-4);
    assert_near(w2.x, w1.x, 1e-5);
    assert_near(w2.y, w1.y, 1e-5);
    assert_near(w2.z, w1.z, 1e-5);
    assert_near(sqrtf(v2[0] * v2[0] + v2[1] * v2[1] + v2[2] * v2[2] + v2[3] * v2[3]), 1.0, 1e-6);

    /* CYCLE_OFFSET: one period later the rotation is (q_last q_first⁻¹) q(t). */
    c.post = MAREY_EXTRAP_CYCLE_OFFSET;
    float P = times[N - 1] - times[0];
    marey_quat qf = marey_quat_make(q[0], q[1], q[2], q[3]);
    marey_quat ql = marey_quat_make(q[(N - 1) * 4], q[(N - 1) * 4 + 1], q[(N - 1) * 4 + 2], q[(N - 1) * 4 + 3]);
    marey_quat off = marey_quat_mul(ql, marey_quat_conjugate(qf));
    for (int i = 0; i < 10; i++) {
        float t = times[0] + P * (float)i / 10.0f + 0.01f, a[4], b[4];
        marey_curve_eval(&c, t, NULL, a, NULL);
        marey_curve_eval(&c, t + P, NULL, b, NULL);
        marey_quat expect = marey_quat_mul(off, marey_quat_make(a[0], a[1], a[2], a[3]));
        float dot = expect.x * b[0] + expect.y * b[1] + expect.z * b[2] + expect.w * b[3];
        assert_near(fabsf(dot), 1.0, 1e-5);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hermite_basis_partition_of_unity),
        cmocka_unit_test(test_curves_pass_through_keys),
        cmocka_unit_test(test_c1_at_interior_keys_uneven_spacing),
        cmocka_unit_test(test_c1_measurement_detects_a_kink),
        cmocka_unit_test(test_derivative_matches_finite_differences),
        cmocka_unit_test(test_extrapolation_modes),
        cmocka_unit_test(test_cursor_matches_cold_search),
        cmocka_unit_test(test_validation_failures),
        cmocka_unit_test(test_quat_curves_unit_and_through_keys),
        cmocka_unit_test(test_quat_make_continuous),
        cmocka_unit_test(test_quat_squad_is_c1_for_even_keys),
        cmocka_unit_test(test_quat_extrapolation),
    };
    return marey_test_run(tests, NULL, NULL);
}
