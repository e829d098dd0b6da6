/* Clip sampling: duration, time mapping, per-track holding, the inline interpolation
 * against marey_curve_eval, cursors, morph weights, validation. */
#include "test_common.h"

#include "clip_internal.h"
#include "marey/clip_runtime.h"
#include "marey/skeleton.h"

#include <stdlib.h>
#include <string.h>

static marey_transform ident(void)
{
    marey_transform t = {{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}};
    return t;
}

static float frand_sym(void) { return 2.0f * (float)rand() / (float)RAND_MAX - 1.0f; }

static marey_quat quat_axis(int axis, float a)
{
    marey_vec3 v = {axis == 0, axis == 1, axis == 2};
    return marey_quat_from_axis_angle(v, a);
}

/* A 3-joint clip:
 *   track 0  joint 0 translation, LINEAR, keys 0 .. 2 s
 *   track 1  joint 0 rotation, LINEAR (slerp), keys 0 .. 2 s, 40° apart, one key pair
 *            flipped to the other hemisphere
 *   track 2  joint 1 scale, STEP
 *   track 3  joint 2 translation, LINEAR, keys 0.5 .. 1.0 s only (starts late, ends early)
 *             with pre = post = LINEAR extrapolation, which clip sampling must not use
 *   track 4  joint 1 rotation, HERMITE (the general path)
 *   track 5  joint 2 weights, dim 2 */
static float t_times[5] = {0, 0.5f, 1, 1.5f, 2};
static float t_values[15] = {0, 0, 0, 1, 0, 0, 1, 2, 0, 3, 2, 1, 3, 3, 3};
static float r_times[4] = {0, 0.7f, 1.4f, 2};
static float r_values[16];
static float s_times[3] = {0, 1, 2};
static float s_values[9] = {1, 1, 1, 2, 2, 2, 3, 3, 3};
static float l_times[2] = {0.5f, 1.0f};
static float l_values[6] = {10, 0, 0, 20, 0, 0};
static float h_times[3] = {0, 1, 2};
static float h_values[12];
static float h_tan[12];
static float w_times[3] = {0, 1, 2};
static float w_values[6] = {0, 1, 1, 0, 0.5f, 0.5f};

static marey_track tracks[6];
static marey_clip clip;

static void build_clip(void)
{
    for (int k = 0; k < 4; k++) {
        marey_quat q = quat_axis(2, 0.7f * (float)k);
        if (k == 2) q = marey_quat_negate(q); /* the shorter arc must still be taken */
        memcpy(&r_values[4 * k], &q, sizeof q);
    }
    for (int k = 0; k < 3; k++) {
        marey_quat q = quat_axis(0, 0.5f * (float)k);
        memcpy(&h_values[4 * k], &q, sizeof q);
    }
    memset(h_tan, 0, sizeof h_tan);
    memset(tracks, 0, sizeof tracks);
    tracks[0] = (marey_track){0, MAREY_TRACK_TRANSLATION,
                              {MAREY_CURVE_SCALAR, 3, 5, t_times, t_values, NULL, NULL, NULL, NULL,
                               MAREY_INTERP_LINEAR, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT}};
    tracks[1] = (marey_track){0, MAREY_TRACK_ROTATION,
                              {MAREY_CURVE_QUAT, 4, 4, r_times, r_values, NULL, NULL, NULL, NULL,
                               MAREY_INTERP_LINEAR, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT}};
    tracks[2] = (marey_track){1, MAREY_TRACK_SCALE,
                              {MAREY_CURVE_SCALAR, 3, 3, s_times, s_values, NULL, NULL, NULL, NULL,
                               MAREY_INTERP_STEP, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT}};
    tracks[3] = (marey_track){2, MAREY_TRACK_TRANSLATION,
                              {MAREY_CURVE_SCALAR, 3, 2, l_times, l_values, NULL, NULL, NULL, NULL,
                               MAREY_INTERP_LINEAR, MAREY_EXTRAP_LINEAR, MAREY_EXTRAP_LINEAR}};
    tracks[4] = (marey_track){1, MAREY_TRACK_ROTATION,
                              {MAREY_CURVE_QUAT, 4, 3, h_times, h_values, h_tan, h_tan, NULL, NULL,
                               MAREY_INTERP_HERMITE, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT}};
    tracks[5] = (marey_track){2, MAREY_TRACK_WEIGHTS,
                              {MAREY_CURVE_SCALAR, 2, 3, w_times, w_values, NULL, NULL, NULL, NULL,
                               MAREY_INTERP_LINEAR, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT}};
    clip.name = "test";
    clip.tracks = tracks;
    clip.track_count = 6;
    clip.duration = marey_clip_compute_duration(&clip);
}

static const uint32_t morph_offsets[3] = {MAREY_NO_MORPH, MAREY_NO_MORPH, 1};

static int setup(void **state)
{
    (void)state;
    build_clip();
    return 0;
}

static void test_duration_and_local_time(void **state)
{
    (void)state;
    assert_true(clip.duration == 2.0f);
    marey_clip empty = {0};
    assert_true(marey_clip_compute_duration(&empty) == 0.0f);
    assert_true(marey_clip_local_time(&clip, -1.0f, MAREY_CLIP_CLAMP) == 0.0f);
    assert_true(marey_clip_local_time(&clip, 3.0f, MAREY_CLIP_CLAMP) == 2.0f);
    assert_true(marey_clip_local_time(&clip, 1.25f, MAREY_CLIP_CLAMP) == 1.25f);
    assert_true(marey_clip_local_time(&clip, 2.0f, MAREY_CLIP_LOOP) == 0.0f);
    assert_near(marey_clip_local_time(&clip, 5.5f, MAREY_CLIP_LOOP), 1.5f, 1e-6);
    assert_near(marey_clip_local_time(&clip, -0.5f, MAREY_CLIP_LOOP), 1.5f, 1e-6);
    assert_true(marey_clip_local_time(&clip, NAN, MAREY_CLIP_LOOP) == 0.0f);
    assert_true(marey_clip_local_time(&empty, 1.0f, MAREY_CLIP_LOOP) == 0.0f);
    /* A day of looping: the double-precision wrap keeps sub-millisecond accuracy
     * (float t itself is only good to ~8 ms there). */
    float day = 86400.0f + 0.5f;
    assert_near(marey_clip_local_time(&clip, day, MAREY_CLIP_LOOP), 0.5f, 1e-2);
}

static void sample(float t, marey_clip_wrap wrap, marey_curve_cursor *cur, marey_transform pose[3],
                   float weights[4])
{
    for (int i = 0; i < 3; i++) pose[i] = ident();
    for (int i = 0; i < 4; i++) weights[i] = -1.0f;
    marey_morph_weights mw = {weights, 4, morph_offsets};
    assert_int_equal(marey_clip_sample(&clip, t, wrap, cur, pose, 3, &mw), MAREY_OK);
}

/* The definition: every track through marey_curve_eval at the held time. */
static void reference_sample(float lt, marey_transform pose[3], float weights[4])
{
    for (int i = 0; i < 3; i++) pose[i] = ident();
    for (int i = 0; i < 4; i++) weights[i] = -1.0f;
    for (uint32_t i = 0; i < clip.track_count; i++) {
        const marey_curve *c = &tracks[i].curve;
        float tt = marey_clampf(lt, c->times[0], c->times[c->key_count - 1]);
        float v[4];
        marey_curve_eval(c, tt, NULL, tracks[i].path == MAREY_TRACK_WEIGHTS ? &weights[1] : v, NULL);
        marey_transform *x = &pose[tracks[i].joint];
        if (tracks[i].path == MAREY_TRACK_TRANSLATION) x->translation = marey_vec3_make(v[0], v[1], v[2]);
        if (tracks[i].path == MAREY_TRACK_ROTATION) x->rotation = marey_quat_make(v[0], v[1], v[2], v[3]);
        if (tracks[i].path == MAREY_TRACK_SCALE) x->scale = marey_vec3_make(v[0], v[1], v[2]);
    }
}

static void assert_pose_near(const marey_transform *a, const marey_transform *b, int n, double tol)
{
    for (int i = 0; i < n; i++) {
        const float *x = &a[i].translation.x, *y = &b[i].translation.x;
        for (int k = 0; k < 10; k++) assert_near(x[k], y[k], tol);
    }
}

/* The inline path agrees with marey_curve_eval. 1e-6: translations and scales are the
 * same arithmetic (exact), slerp by the polynomial is within ~2e-7 of the trigonometric
 * slerp, and both round differently by a few ulps of 1. */
static void test_matches_curve_eval(void **state)
{
    (void)state;
    marey_transform a[3], b[3];
    float wa[4], wb[4];
    for (int i = 0; i <= 400; i++) {
        float t = -0.5f + 3.0f * (float)i / 400.0f;
        sample(t, MAREY_CLIP_CLAMP, NULL, a, wa);
        reference_sample(marey_clip_local_time(&clip, t, MAREY_CLIP_CLAMP), b, wb);
        assert_pose_near(a, b, 3, 1e-6);
        for (int k = 0; k < 4; k++) assert_near(wa[k], wb[k], 1e-6);
    }
}

static void test_keys_hold_and_channels(void **state)
{
    (void)state;
    marey_transform p[3];
    float w[4];
    sample(1.5f, MAREY_CLIP_CLAMP, NULL, p, w);
    assert_true(p[0].translation.x == 3.0f && p[0].translation.y == 2.0f && p[0].translation.z == 1.0f);
    /* Untracked channels keep the caller's values: joint 2's rotation and scale. */
    assert_true(p[2].rotation.w == 1.0f && p[2].scale.x == 1.0f);
    /* STEP scale holds key 1 on [1, 2). */
    assert_true(p[1].scale.x == 2.0f);
    /* Weights go to offset 1, the slots around stay untouched. */
    assert_true(w[0] == -1.0f && w[3] == -1.0f);
    assert_near(w[1], 0.75f, 1e-7); /* halfway from (1, 0) to (0.5, 0.5) */
    assert_near(w[2], 0.25f, 1e-7);

    /* The late track (keys 0.5 .. 1.0, LINEAR extrapolation on its curve) holds its
     * first key before 0.5 and its last key after 1.0. */
    sample(0.0f, MAREY_CLIP_CLAMP, NULL, p, w);
    assert_true(p[2].translation.x == 10.0f);
    sample(0.25f, MAREY_CLIP_CLAMP, NULL, p, w);
    assert_true(p[2].translation.x == 10.0f);
    sample(0.75f, MAREY_CLIP_CLAMP, NULL, p, w);
    assert_near(p[2].translation.x, 15.0f, 1e-5);
    sample(1.9f, MAREY_CLIP_CLAMP, NULL, p, w);
    assert_true(p[2].translation.x == 20.0f);

    /* Clamping: before 0 is t = 0, after the end is the last key of every track. */
    marey_transform q[3];
    float wq[4];
    sample(-3.0f, MAREY_CLIP_CLAMP, NULL, p, w);
    sample(0.0f, MAREY_CLIP_CLAMP, NULL, q, wq);
    assert_memory_equal(p, q, sizeof p);
    sample(9.0f, MAREY_CLIP_CLAMP, NULL, p, w);
    assert_true(p[0].translation.x == 3.0f && p[0].translation.z == 3.0f);
    assert_true(p[1].scale.x == 3.0f);
    /* The last rotation key, in the hemisphere of the key before it (the curve's rule). */
    marey_quat last = quat_axis(2, 2.1f);
    assert_true(marey_quat_angle_between(p[0].rotation, last) < 1e-5f);
}

static void test_looping(void **state)
{
    (void)state;
    marey_transform a[3], b[3];
    float wa[4], wb[4];
    for (int i = 0; i < 50; i++) {
        float t = 0.037f * (float)i;
        sample(t, MAREY_CLIP_LOOP, NULL, a, wa);
        sample(t + 2.0f * clip.duration, MAREY_CLIP_LOOP, NULL, b, wb);
        /* t + 4 s in float loses up to ulp(6) = 4.8e-7 s of time; values move at most
         * ~3 units/s: 5e-6 covers it. */
        assert_pose_near(a, b, 3, 5e-6);
        sample(t - clip.duration, MAREY_CLIP_LOOP, NULL, b, wb);
        assert_pose_near(a, b, 3, 5e-6);
    }
    /* At exactly the duration a loop is back at its start. */
    sample(2.0f, MAREY_CLIP_LOOP, NULL, a, wa);
    sample(0.0f, MAREY_CLIP_LOOP, NULL, b, wb);
    assert_memory_equal(a, b, sizeof a);
}

/* Cursors change the search, never the result: bit-identical poses for sequential
 * playback (forwards, backwards, looping) and for random times. */
static void test_cursor_equals_no_cursor(void **state)
{
    (void)state;
    marey_curve_cursor cur[6];
    memset(cur, 0, sizeof cur);
    marey_transform a[3], b[3];
    float wa[4], wb[4];
    for (int i = 0; i < 600; i++) {
        float t = (float)i / 60.0f; /* 10 s at 60 Hz, wrapping 5 times */
        sample(t, MAREY_CLIP_LOOP, cur, a, wa);
        sample(t, MAREY_CLIP_LOOP, NULL, b, wb);
        assert_memory_equal(a, b, sizeof a);
        assert_memory_equal(wa, wb, sizeof wa);
    }
    for (int i = 600; i >= 0; i--) {
        float t = (float)i / 97.0f;
        sample(t, MAREY_CLIP_CLAMP, cur, a, wa);
        sample(t, MAREY_CLIP_CLAMP, NULL, b, wb);
        assert_memory_equal(a, b, sizeof a);
    }
    srand(7);
    for (int i = 0; i < 1000; i++) {
        float t = -0.5f + 3.0f * (float)rand() / (float)RAND_MAX;
        sample(t, MAREY_CLIP_CLAMP, cur, a, wa);
        sample(t, MAREY_CLIP_CLAMP, NULL, b, wb);
        assert_memory_equal(a, b, sizeof a);
        assert_memory_equal(wa, wb, sizeof wa);
    }
    /* A garbage cursor is only a bad hint. */
    for (int i = 0; i < 6; i++) cur[i].key = 1000u + (uint32_t)i;
    sample(1.3f, MAREY_CLIP_CLAMP, cur, a, wa);
    sample(1.3f, MAREY_CLIP_CLAMP, NULL, b, wb);
    assert_memory_equal(a, b, sizeof a);
}

/* Uneven keys: the even-spacing guess is wrong and the binary search takes over. */
static void test_uneven_keys(void **state)
{
    (void)state;
    enum { N = 64 };
    float times[N], values[N * 3];
    for (int k = 0; k < N; k++) {
        times[k] = (float)(k * k) * 0.01f; /* quadratic spacing */
        values[3 * k] = (float)k;
        values[3 * k + 1] = sinf((float)k);
        values[3 * k + 2] = 0;
    }
    marey_track tr = {0, MAREY_TRACK_TRANSLATION,
                      {MAREY_CURVE_SCALAR, 3, N, times, values, NULL, NULL, NULL, NULL,
                       MAREY_INTERP_LINEAR, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT}};
    marey_clip c = {"uneven", 0, 1, &tr};
    c.duration = marey_clip_compute_duration(&c);
    marey_curve_cursor cur = {0};
    srand(3);
    for (int i = 0; i < 2000; i++) {
        float t = c.duration * (float)rand() / (float)RAND_MAX;
        marey_transform p = ident(), q = ident();
        assert_int_equal(marey_clip_sample(&c, t, MAREY_CLIP_CLAMP, i % 2 ? &cur : NULL, &p, 1, NULL), MAREY_OK);
        float v[3];
        marey_curve_eval(&tr.curve, t, NULL, v, NULL);
        q.translation = marey_vec3_make(v[0], v[1], v[2]);
        assert_memory_equal(&p.translation, &q.translation, sizeof p.translation);
    }
}

/* The polynomial slerp against the trigonometric one, for keys up to 90° apart (the
 * inline range) and beyond (the fallback), and non-unit keys (the general path). */
static void test_slerp_accuracy(void **state)
{
    (void)state;
    float times[2] = {0, 1};
    float values[8];
    marey_track tr = {0, MAREY_TRACK_ROTATION,
                      {MAREY_CURVE_QUAT, 4, 2, times, values, NULL, NULL, NULL, NULL,
                       MAREY_INTERP_LINEAR, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT}};
    marey_clip c = {"slerp", 1, 1, &tr};
    double worst = 0;
    for (int a = 1; a <= 170; a += 3) {
        marey_quat q0 = marey_quat_normalize(marey_quat_make(0.3f, -0.2f, 0.5f, 0.8f));
        marey_quat q1 = marey_quat_mul(q0, marey_quat_from_axis_angle(marey_vec3_make(1, 2, 3),
                                                                       marey_radians((float)a)));
        for (int s = 0; s < 2; s++) {
            float scale = s ? 1.01f : 1.0f; /* 1% off unit: the general path */
            marey_quat k0 = marey_quat_scale(q0, scale), k1 = marey_quat_negate(q1);
            memcpy(values, &k0, 16);
            memcpy(values + 4, &k1, 16);
            for (int i = 0; i <= 20; i++) {
                float u = (float)i / 20.0f;
                marey_transform p = ident();
                marey_clip_sample(&c, u, MAREY_CLIP_CLAMP, NULL, &p, 1, NULL);
                float v[4];
                marey_curve_eval(&tr.curve, u, NULL, v, NULL);
                const float *pq = &p.rotation.x;
                for (int k = 0; k < 4; k++) {
                    double e = fabs(pq[k] - v[k]);
                    if (e > worst) worst = e;
                }
            }
        }
    }
    /* 1e-6: the series remainder (< 1.8e-7) plus float rounding of both. */
    if (worst > 1e-6) fail_msg("slerp differs from marey_curve_eval by %g", worst);
}

static void test_skipped_tracks_and_validation(void **state)
{
    (void)state;
    marey_error e = {0};
    float w[4];
    marey_morph_weights mw = {w, 4, morph_offsets};
    assert_int_equal(marey_clip_validate(&clip, 3, &mw, &e), MAREY_OK);
    /* Without a morph buffer the weights track is refused, and skipped when sampling. */
    assert_int_equal(marey_clip_validate(&clip, 3, NULL, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "tracks[5] (joint 2 weights)"));
    marey_transform p[3];
    for (int i = 0; i < 3; i++) p[i] = ident();
    assert_int_equal(marey_clip_sample(&clip, 1.5f, MAREY_CLIP_CLAMP, NULL, p, 3, NULL),
                     MAREY_ERROR_INVALID_DATA);
    assert_true(p[0].translation.x == 3.0f); /* the others were still sampled */
    /* A morph slot too small for the curve's dim. */
    marey_morph_weights small = {w, 2, morph_offsets};
    assert_int_equal(marey_clip_validate(&clip, 3, &small, &e), MAREY_ERROR_INVALID_DATA);
    /* Too few joints. */
    assert_int_equal(marey_clip_validate(&clip, 2, &mw, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "joint out of range"));
    assert_int_equal(marey_clip_sample(&clip, 0.5f, MAREY_CLIP_CLAMP, NULL, p, 2, &mw),
                     MAREY_ERROR_INVALID_DATA);
    /* Wrong shapes. */
    marey_track bad = tracks[0];
    bad.path = MAREY_TRACK_ROTATION;
    marey_clip c = {"bad", 2, 1, &bad};
    assert_int_equal(marey_clip_validate(&c, 3, NULL, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "quaternion"));
    bad = tracks[1];
    bad.path = MAREY_TRACK_SCALE;
    assert_int_equal(marey_clip_validate(&c, 3, NULL, &e), MAREY_ERROR_INVALID_DATA);
    /* A curve that fails its own validation (times not increasing). */
    float times[2] = {1, 0.5f};
    bad = tracks[0];
    bad.curve.key_count = 2;
    bad.curve.times = times;
    assert_int_equal(marey_clip_validate(&c, 3, NULL, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "tracks[0] (joint 0 translation)"));
    c.duration = -1;
    bad = tracks[0];
    assert_int_equal(marey_clip_validate(&c, 3, NULL, &e), MAREY_ERROR_INVALID_DATA);
    assert_int_equal(marey_clip_validate(NULL, 3, NULL, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_clip_sample(NULL, 0, MAREY_CLIP_CLAMP, NULL, p, 3, NULL),
                     MAREY_ERROR_INVALID_ARGUMENT);
}


/* ---- the prepared runtime ------------------------------------------------------------------ */

/* A clip that fills several blocks of every kind: J joints, for each a translation,
 * rotation and scale track (LINEAR or STEP, with their own key counts and start/end
 * times), plus rotations 100°-170° apart per segment (the trigonometric fallback lanes),
 * non-unit rotation keys, a HERMITE track, a duplicate channel, a single-key track and a
 * track on a joint out of range. */
enum { RJ = 21, RK = 40 };
static float r_t[RJ * 3][RK], r_v[RJ * 3][RK * 4];
static float r_dup_t[3] = {0, 1, 2}, r_dup_v[9] = {5, 5, 5, 6, 6, 6, 7, 7, 7};
static float r_one_t[1] = {0.3f}, r_one_v[3] = {1, 2, 3};
static marey_track r_tracks[RJ * 3 + 8];
static marey_clip r_clip;

static void build_runtime_clip(void)
{
    srand(11);
    uint32_t nt = 0;
    for (int i = 0; i < RJ * 3; i++) {
        marey_track_path path = (marey_track_path)(i % 3);
        uint32_t n = 2 + (uint32_t)(rand() % (RK - 1));
        float t0 = (float)(rand() % 5) * 0.1f, dt = 0.02f + 0.05f * (float)rand() / (float)RAND_MAX;
        bool wide = i % 7 == 1, unnormal = i % 11 == 4;
        marey_quat q = marey_quat_normalize(marey_quat_make(frand_sym(), frand_sym(), frand_sym(), 1));
        for (uint32_t k = 0; k < n; k++) {
            /* mostly even spacing, sometimes uneven */
            r_t[i][k] = t0 + dt * (float)k + (i % 5 == 0 ? 0.01f * (float)(k * k % 7) : 0.0f);
            if (path == MAREY_TRACK_ROTATION) {
                float step = wide ? marey_radians(100.0f + 70.0f * (float)rand() / (float)RAND_MAX)
                                  : 0.4f * (float)rand() / (float)RAND_MAX;
                q = marey_quat_mul(q, marey_quat_from_axis_angle(
                                          marey_vec3_normalize(marey_vec3_make(frand_sym(), frand_sym(), 1)), step));
                marey_quat kq = rand() % 4 == 0 ? marey_quat_negate(q) : q;
                if (unnormal) kq = marey_quat_scale(kq, 1.02f);
                memcpy(&r_v[i][4 * k], &kq, sizeof kq);
            } else {
                for (int c = 0; c < 3; c++) r_v[i][3 * k + (uint32_t)c] = 4.0f * frand_sym();
            }
        }
        marey_interp interp = i % 4 == 3 ? MAREY_INTERP_STEP : MAREY_INTERP_LINEAR;
        r_tracks[nt++] = (marey_track){(uint32_t)(i / 3), path,
                                       {path == MAREY_TRACK_ROTATION ? MAREY_CURVE_QUAT : MAREY_CURVE_SCALAR,
                                        path == MAREY_TRACK_ROTATION ? 4u : 3u, n, r_t[i], r_v[i], NULL, NULL,
                                        NULL, NULL, interp, MAREY_EXTRAP_LINEAR, MAREY_EXTRAP_CYCLE}};
    }
    /* joint 2's scale again, later: it wins in both samplers. */
    r_tracks[nt++] = (marey_track){2, MAREY_TRACK_SCALE,
                                   {MAREY_CURVE_SCALAR, 3, 3, r_dup_t, r_dup_v, NULL, NULL, NULL, NULL,
                                    MAREY_INTERP_LINEAR, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT}};
    /* a single key (sampled one by one) and a Hermite rotation. */
    r_tracks[nt++] = (marey_track){5, MAREY_TRACK_TRANSLATION,
                                   {MAREY_CURVE_SCALAR, 3, 1, r_one_t, r_one_v, NULL, NULL, NULL, NULL,
                                    MAREY_INTERP_LINEAR, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT}};
    r_tracks[nt++] = (marey_track){RJ - 1, MAREY_TRACK_ROTATION, tracks[4].curve};
    r_clip.name = "runtime";
    r_clip.tracks = r_tracks;
    r_clip.track_count = nt;
    r_clip.duration = marey_clip_compute_duration(&r_clip);
}

static void fill_rest(marey_transform *p, int n)
{
    for (int i = 0; i < n; i++) p[i] = ident();
}

/* Every kernel of the runtime against marey_clip_sample, bit for bit, with and without
 * cursors, for sequential playback (forwards at 60 Hz and 240 Hz, looping, backwards)
 * and random times. */
static void test_runtime_matches_sample(void **state)
{
    (void)state;
    build_runtime_clip();
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_clip_runtime rt;
    marey_error e = {0};
    assert_int_equal(marey_clip_prepare(&r_clip, RJ, &arena, &rt, &e), MAREY_OK);
    assert_true(rt.block_count >= 8); /* every kind, and more than one block of some */
    assert_int_equal(rt.other_count, 2);
    marey_curve_cursor *cur_rt = calloc(rt.cursor_count, sizeof *cur_rt);
    marey_curve_cursor *cur_ref = calloc(r_clip.track_count, sizeof *cur_ref);
    assert_non_null(cur_rt);
    assert_non_null(cur_ref);
    marey_transform a[RJ], b[RJ], c[RJ];
    float d = r_clip.duration;
    /* Every SIMD level this CPU and build run (a scalar-only build: the reference alone). */
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        memset(cur_rt, 0, rt.cursor_count * sizeof *cur_rt);
        for (int i = 0; i < 2500; i++) {
            float t;
            if (i < 600) t = (float)i / 60.0f;                        /* loops several times */
            else if (i < 1200) t = (float)(i - 600) / 240.0f;          /* small steps */
            else if (i < 1600) t = d * (float)(1600 - i) / 400.0f;     /* backwards */
            else t = -0.3f + (d + 0.6f) * (float)rand() / (float)RAND_MAX; /* random */
            marey_clip_wrap wrap = i < 1200 ? MAREY_CLIP_LOOP : MAREY_CLIP_CLAMP;
            fill_rest(a, RJ);
            fill_rest(b, RJ);
            fill_rest(c, RJ);
            assert_int_equal(marey_clip_sample(&r_clip, t, wrap, i % 2 ? cur_ref : NULL, a, RJ, NULL), MAREY_OK);
            assert_int_equal(marey_clip_runtime_sample(&rt, t, wrap, cur_rt, b, RJ, NULL), MAREY_OK);
            assert_int_equal(marey_clip_runtime_sample(&rt, t, wrap, NULL, c, RJ, NULL), MAREY_OK);
            assert_memory_equal(a, b, sizeof a);
            assert_memory_equal(a, c, sizeof a);
        }
        /* Garbage cursors are only bad hints. */
        for (uint32_t i = 0; i < rt.cursor_count; i++) cur_rt[i].key = 7919u * i;
        fill_rest(a, RJ);
        fill_rest(b, RJ);
        marey_clip_sample(&r_clip, 0.77f, MAREY_CLIP_CLAMP, NULL, a, RJ, NULL);
        marey_clip_runtime_sample(&rt, 0.77f, MAREY_CLIP_CLAMP, cur_rt, b, RJ, NULL);
        assert_memory_equal(a, b, sizeof a);
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
    free(cur_rt);
    free(cur_ref);
    marey_arena_reset(&arena);
}

/* Tracks that share their key times (a clip baked at one rate): the blocks' lanes then
 * sit in the same segment, which the SIMD kernels read from the interleaved copies with
 * fixed offsets. 13 joints (39 tracks: blocks with padding lanes), some tracks one key
 * shorter (a lane leaving the common segment at the end) and STEP ones; every kernel
 * against marey_clip_sample, bit for bit, sequential at 60 Hz and 240 Hz and random. */
static void test_runtime_shared_times(void **state)
{
    (void)state;
    enum { SJ = 13, SK = 31 };
    static float st[SK], sv[SJ * 3][SK * 4];
    static marey_track str[SJ * 3];
    srand(5);
    for (int k = 0; k < SK; k++) st[k] = (float)k / 30.0f;
    for (int i = 0; i < SJ * 3; i++) {
        marey_track_path path = (marey_track_path)(i % 3);
        marey_quat q = marey_quat_normalize(marey_quat_make(frand_sym(), frand_sym(), frand_sym(), 1));
        for (int k = 0; k < SK; k++) {
            if (path == MAREY_TRACK_ROTATION) {
                q = marey_quat_mul(q, marey_quat_from_axis_angle(
                                          marey_vec3_normalize(marey_vec3_make(frand_sym(), frand_sym(), 1)),
                                          0.3f * (float)rand() / (float)RAND_MAX));
                memcpy(&sv[i][4 * k], &q, sizeof q);
            } else {
                for (int c = 0; c < 3; c++) sv[i][3 * k + c] = 2.0f * frand_sym();
            }
        }
        uint32_t n = i % 5 == 2 ? SK - 1 : SK;
        str[i] = (marey_track){(uint32_t)(i / 3), path,
                               {path == MAREY_TRACK_ROTATION ? MAREY_CURVE_QUAT : MAREY_CURVE_SCALAR,
                                path == MAREY_TRACK_ROTATION ? 4u : 3u, n, st, sv[i], NULL, NULL, NULL, NULL,
                                i % 7 == 3 ? MAREY_INTERP_STEP : MAREY_INTERP_LINEAR, MAREY_EXTRAP_CONSTANT,
                                MAREY_EXTRAP_CONSTANT}};
    }
    marey_clip sc = {"shared", 0, SJ * 3, str};
    sc.duration = marey_clip_compute_duration(&sc);
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_clip_runtime rt;
    assert_int_equal(marey_clip_prepare(&sc, SJ, &arena, &rt, NULL), MAREY_OK);
    assert_int_equal(rt.other_count, 0);
    marey_curve_cursor *cur = calloc(rt.cursor_count, sizeof *cur);
    assert_non_null(cur);
    marey_transform a[SJ], b[SJ];
    /* Every SIMD level this CPU and build run (a scalar-only build: the reference alone). */
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        memset(cur, 0, rt.cursor_count * sizeof *cur);
        for (int i = 0; i < 900; i++) {
            float t = i < 300 ? (float)i / 60.0f
                    : i < 600 ? (float)(i - 300) / 240.0f
                              : -0.1f + 1.2f * sc.duration * (float)rand() / (float)RAND_MAX;
            fill_rest(a, SJ);
            fill_rest(b, SJ);
            assert_int_equal(marey_clip_sample(&sc, t, MAREY_CLIP_LOOP, NULL, a, SJ, NULL), MAREY_OK);
            assert_int_equal(marey_clip_runtime_sample(&rt, t, MAREY_CLIP_LOOP, cur, b, SJ, NULL), MAREY_OK);
            assert_memory_equal(a, b, sizeof a);
        }
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
    free(cur);
    marey_arena_reset(&arena);
}

/* The small clip (weights, a late track, Hermite): same results and return codes, and the
 * runtime's arguments. */
static void test_runtime_small_clip_and_arguments(void **state)
{
    (void)state;
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_clip_runtime rt;
    assert_int_equal(marey_clip_prepare(&clip, 3, &arena, &rt, NULL), MAREY_OK);
    marey_curve_cursor cur[64];
    assert_true(rt.cursor_count <= 64);
    memset(cur, 0, sizeof cur);
    float wa[4], wb[4];
    marey_morph_weights mw = {wb, 4, morph_offsets};
    for (int i = 0; i <= 300; i++) {
        float t = -0.5f + 3.0f * (float)i / 300.0f;
        marey_transform a[3], b[3];
        sample(t, MAREY_CLIP_CLAMP, NULL, a, wa);
        fill_rest(b, 3);
        for (int k = 0; k < 4; k++) wb[k] = -1.0f;
        assert_int_equal(marey_clip_runtime_sample(&rt, t, MAREY_CLIP_CLAMP, cur, b, 3, &mw), MAREY_OK);
        assert_memory_equal(a, b, sizeof a);
        assert_memory_equal(wa, wb, sizeof wa);
        /* Without morph weights the weights track is skipped, the rest still sampled. */
        fill_rest(b, 3);
        assert_int_equal(marey_clip_runtime_sample(&rt, t, MAREY_CLIP_CLAMP, cur, b, 3, NULL),
                         MAREY_ERROR_INVALID_DATA);
        assert_memory_equal(a, b, sizeof a);
    }
    /* Prepared for 2 joints: joint 2's tracks are left out and reported. */
    marey_clip_runtime rt2;
    assert_int_equal(marey_clip_prepare(&clip, 2, &arena, &rt2, NULL), MAREY_OK);
    marey_transform p[3], q[3];
    fill_rest(p, 3);
    fill_rest(q, 3);
    assert_int_equal(marey_clip_runtime_sample(&rt2, 1.5f, MAREY_CLIP_CLAMP, NULL, p, 2, &mw),
                     MAREY_ERROR_INVALID_DATA);
    assert_int_equal(marey_clip_sample(&clip, 1.5f, MAREY_CLIP_CLAMP, NULL, q, 2, &mw),
                     MAREY_ERROR_INVALID_DATA);
    assert_memory_equal(p, q, sizeof p);
    /* Arguments. */
    marey_error e = {0};
    assert_int_equal(marey_clip_prepare(NULL, 3, &arena, &rt2, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_clip_prepare(&clip, 3, NULL, &rt2, &e), MAREY_ERROR_INVALID_ARGUMENT);
    marey_clip broken = {"broken", 1, 2, NULL};
    assert_int_equal(marey_clip_prepare(&broken, 3, &arena, &rt2, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_clip_runtime_sample(&rt, 0.5f, MAREY_CLIP_CLAMP, cur, p, 2, &mw),
                     MAREY_ERROR_INVALID_ARGUMENT); /* not the prepared joint count */
    assert_int_equal(marey_clip_runtime_sample(NULL, 0.5f, MAREY_CLIP_CLAMP, cur, p, 3, &mw),
                     MAREY_ERROR_INVALID_ARGUMENT);
    /* An arena too small. */
    marey_arena tiny;
    marey_arena_init(&tiny, NULL, 64);
    assert_int_equal(marey_clip_prepare(&r_clip, RJ, &tiny, &rt2, &e),
                     MAREY_ERROR_OUT_OF_MEMORY);
    assert_int_equal(rt2.block_count, 0);
    marey_arena_reset(&tiny);
    /* An empty clip prepares to nothing and samples nothing. */
    marey_clip empty = {"empty", 0, 0, NULL};
    assert_int_equal(marey_clip_prepare(&empty, 3, &arena, &rt2, &e), MAREY_OK);
    assert_int_equal(marey_clip_runtime_sample(&rt2, 0.5f, MAREY_CLIP_LOOP, NULL, p, 3, NULL), MAREY_OK);
    marey_arena_reset(&arena);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_duration_and_local_time),
        cmocka_unit_test(test_matches_curve_eval),
        cmocka_unit_test(test_keys_hold_and_channels),
        cmocka_unit_test(test_looping),
        cmocka_unit_test(test_cursor_equals_no_cursor),
        cmocka_unit_test(test_uneven_keys),
        cmocka_unit_test(test_slerp_accuracy),
        cmocka_unit_test(test_skipped_tracks_and_validation),
        cmocka_unit_test(test_runtime_matches_sample),
        cmocka_unit_test(test_runtime_shared_times),
        cmocka_unit_test(test_runtime_small_clip_and_arguments),
    };
    return marey_test_run(tests, setup, NULL);
}
