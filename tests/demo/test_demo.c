/* The built-in scene: what each station claims (the lamp keeps its volume, the arm
 * reaches what it can, DQS keeps the bar's section where LBS pinches it), and golden
 * images of a few frames in each style.
 *
 * Golden images live in tests/golden/demo_*.png. Regenerate them after an intended
 * change of the scene or the renderer with
 *     MAREY_UPDATE_GOLDEN=1 ctest -R unit.demo
 * (the test then writes the files into the source tree instead of comparing), and look
 * at them before committing. */
#include "test_common.h"
#include "renderer_fixture.h"
#include "golden_image.h"

#include "demo.h"
#include "marey/image.h"
#include "marey/render.h"

#include <stdlib.h>
#include <string.h>

#define W 320
#define H 180

static marey_demo *scene;

static int setup(void **state)
{
    (void)state;
    marey_error e = {0};
    if (marey_demo_create(NULL, &scene, &e) != MAREY_OK) {
        print_message("the built-in scene failed to build: %s\n", e.message);
        return -1;
    }
    return renderer_open(W, H, 4);
}

static int teardown(void **state)
{
    renderer_teardown(state);
    marey_demo_destroy(scene);
    return 0;
}

/* ---- the scene's logic ------------------------------------------------------------------ */

static void test_shots_cover_the_film(void **state)
{
    (void)state;
    uint32_t n = marey_demo_shot_count(scene);
    assert_int_equal(n, MAREY_DEMO_STATION_COUNT + 1);
    float t = 0;
    bool seen[MAREY_DEMO_STATION_COUNT + 1] = {false};
    for (uint32_t i = 0; i < n; i++) {
        marey_demo_shot s;
        assert_true(marey_demo_shot_get(scene, i, &s));
        assert_near(s.start, t, 1e-6);
        assert_true(s.duration >= 2.5f);
        seen[s.subject] = true;
        t += s.duration;
        assert_non_null(marey_demo_station_name(s.subject));
    }
    for (int k = 0; k <= MAREY_DEMO_STATION_COUNT; k++) assert_true(seen[k]);
    assert_near(marey_demo_duration(scene), t, 1e-5);
    marey_demo_shot s;
    assert_false(marey_demo_shot_get(scene, n, &s));
}

/* Squash and stretch keeps the volume: sx·sy·sz = 1 at every time, not only at keys
 * (tolerance: one square root, a division and two products in float, ~4 ulps). The
 * squash does happen (s reaches 0.75 and below, and 1.1 and above). */
static void test_lamp_keeps_its_volume(void **state)
{
    (void)state;
    float t0 = marey_demo_station_time(scene, MAREY_DEMO_LAMP);
    float lo = 1, hi = 1, top = 0;
    for (int i = 0; i <= 600; i++) {
        marey_demo_state st;
        assert_int_equal(marey_demo_evaluate(scene, t0 + 6.0f * (float)i / 600.0f, &st, NULL), MAREY_OK);
        marey_vec3 s = st.lamp_base_scale;
        assert_near(s.x * s.y * s.z, 1.0, 5e-7);
        assert_near(s.x, s.z, 0);
        lo = fminf(lo, s.y), hi = fmaxf(hi, s.y);
        top = fmaxf(top, st.lamp_base_position.y);
        assert_true(st.lamp_base_position.y >= -1e-6f); /* never below the ground */
    }
    assert_true(lo < 0.75f);
    assert_true(hi > 1.1f);
    /* The flight is the parabola of the keys: its apex is the keyed height (0.55), reached
     * to the sampling's precision (a 10 ms step misses the apex by less than 2e-4). */
    assert_near(top, 0.55, 1e-3);
}

/* Horizontal angle between two directions. */
static float yaw_between(marey_vec3 a, marey_vec3 b)
{
    a.y = b.y = 0;
    float c = marey_vec3_dot(marey_vec3_normalize(a), marey_vec3_normalize(b));
    return acosf(marey_clampf(c, -1, 1));
}

/* Where the target is plainly reachable (closer than 85% of the reach but 30% farther
 * than the elbow's limit lets the hand come to the shoulder, 10° inside the shoulder's
 * yaw limit) the hand is on it (DLS converges to 1e-6; 1e-3 leaves room for
 * the float pose the solution is written back into). Where it is plainly too far and
 * within the yaw range, the arm points at it fully stretched. The joints stay within their
 * limits always. */
static void test_ik_arm_reaches_what_it_can(void **state)
{
    (void)state;
    float t0 = marey_demo_station_time(scene, MAREY_DEMO_IK);
    int reachable = 0, too_far = 0, blocked = 0;
    for (int i = 0; i <= 220; i++) {
        marey_demo_state st;
        assert_int_equal(marey_demo_evaluate(scene, t0 + 4.4f * (float)i / 220.0f, &st, NULL), MAREY_OK);
        assert_true(st.ik_within_limits);
        marey_vec3 to_target = marey_vec3_sub(st.ik_target, st.ik_shoulder);
        float dist = marey_vec3_length(to_target);
        float yaw = yaw_between(to_target, st.ik_forward);
        float miss = marey_vec3_distance(st.ik_end, st.ik_target);
        bool in_yaw = yaw < st.ik_yaw_limit - marey_radians(10);
        if (dist < 0.85f * st.ik_reach && dist > 1.3f * st.ik_min_reach && in_yaw) {
            reachable++;
            if (miss > 1e-3f)
                fail_msg("t=%g: reachable target (distance %g, yaw %g°) missed by %g", (double)i / 100,
                         (double)dist, (double)marey_degrees(yaw), (double)miss);
        } else if (dist > 1.05f * st.ik_reach && in_yaw) {
            too_far++;
            marey_vec3 arm = marey_vec3_sub(st.ik_end, st.ik_shoulder);
            assert_true(marey_vec3_length(arm) > 0.99f * st.ik_reach);
            float c = marey_vec3_dot(marey_vec3_normalize(arm), marey_vec3_normalize(to_target));
            assert_true(c > cosf(marey_radians(2)));
        } else if (yaw > st.ik_yaw_limit + marey_radians(10)) {
            blocked++;
            /* the arm stops at its limit: the hand is not at the target */
            assert_true(miss > 0.05f);
        }
    }
    /* the path exercises the three cases */
    assert_true(reachable > 50);
    assert_true(too_far > 10);
    assert_true(blocked > 10);
}

/* Area of ring r of a bar, projected on the plane across the bar's axis (shoelace). */
static double ring_area(const marey_demo_state *st, const float *pos, uint32_t r)
{
    marey_vec3 a = st->bar_axis;
    marey_vec3 e1 = marey_vec3_normalize(marey_vec3_cross(fabsf(a.y) < 0.9f ? marey_vec3_make(0, 1, 0) : marey_vec3_make(1, 0, 0), a));
    marey_vec3 e2 = marey_vec3_cross(a, e1);
    uint32_t n = st->bar_ring_vertices;
    double area = 0;
    for (uint32_t k = 0; k < n; k++) {
        const float *p = pos + 3 * (r * n + k), *q = pos + 3 * (r * n + (k + 1) % n);
        marey_vec3 P = marey_vec3_make(p[0], p[1], p[2]), Q = marey_vec3_make(q[0], q[1], q[2]);
        double px = marey_vec3_dot(P, e1), py = marey_vec3_dot(P, e2);
        double qx = marey_vec3_dot(Q, e1), qy = marey_vec3_dot(Q, e2);
        area += px * qy - qx * py;
    }
    return fabs(area) * 0.5;
}

/* The candy wrapper: at a 180° twist LBS collapses the middle ring ((I + R_π)/2 has rank
 * 1 across the axis: area 0 up to rounding), DQS turns it by 90° and keeps its area
 * (rigid motion of the ring: the same area up to float rounding, 1e-4 relative). */
static void test_dqs_keeps_the_section_lbs_pinches(void **state)
{
    (void)state;
    float t0 = marey_demo_station_time(scene, MAREY_DEMO_SKINNING);
    marey_demo_state st;
    assert_int_equal(marey_demo_evaluate(scene, t0 + 2.0f, &st, NULL), MAREY_OK);
    assert_near(st.bar_twist, MAREY_PI, 1e-4);
    uint32_t mid = st.bar_ring_count / 2;
    double rest = ring_area(&st, st.bar_rest, mid);
    double lbs = ring_area(&st, st.bar_lbs, mid), dqs = ring_area(&st, st.bar_dqs, mid);
    assert_true(rest > 0.05);
    assert_true(lbs < 0.01 * rest);
    assert_near(dqs / rest, 1.0, 1e-4);
    /* half way into the twist (about 90°) LBS has already lost a good part */
    float lbs_half = 0, turn = 0;
    for (int i = 0; i <= 200 && turn < MAREY_PIF * 0.5f; i++) {
        assert_int_equal(marey_demo_evaluate(scene, t0 + 0.5f + 1.2f * (float)i / 200.0f, &st, NULL), MAREY_OK);
        turn = st.bar_twist;
        lbs_half = (float)(ring_area(&st, st.bar_lbs, mid) / rest);
    }
    assert_true(lbs_half < 0.75f);
    assert_near(ring_area(&st, st.bar_dqs, mid) / rest, 1.0, 1e-4);
    /* at rest both bars are the rest bar */
    assert_int_equal(marey_demo_evaluate(scene, t0 + 0.1f, &st, NULL), MAREY_OK);
    assert_near(ring_area(&st, st.bar_lbs, mid) / rest, 1.0, 1e-5);
}

/* The face goes through each expression fully, one at a time. */
static void test_face_changes_expression(void **state)
{
    (void)state;
    float t0 = marey_demo_station_time(scene, MAREY_DEMO_MORPH);
    float peak[3] = {0, 0, 0};
    for (int i = 0; i <= 100; i++) {
        marey_demo_state st;
        assert_int_equal(marey_demo_evaluate(scene, t0 + 4.0f * (float)i / 100.0f, &st, NULL), MAREY_OK);
        for (int k = 0; k < 3; k++) {
            assert_true(st.morph_weights[k] >= -1e-6f && st.morph_weights[k] <= 1 + 1e-6f);
            peak[k] = fmaxf(peak[k], st.morph_weights[k]);
        }
    }
    for (int k = 0; k < 3; k++) assert_near(peak[k], 1.0, 1e-3);
}

static void test_rejects_null(void **state)
{
    (void)state;
    assert_int_equal(marey_demo_create(NULL, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    uint8_t px[4];
    assert_int_equal(marey_demo_render_frame(NULL, NULL, 0, NULL, px, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_demo_evaluate(scene, 0, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    assert_null(marey_demo_station_name((marey_demo_station)99));
    marey_demo_destroy(NULL);
}

/* ---- golden images ----------------------------------------------------------------------
 * Tolerances. The files come from Mesa's llvmpipe; another Mesa version or a GPU may
 * rasterise silhouettes a little differently (which samples an edge covers, the MSAA
 * resolve) and round the lighting differently (a level or two). So a pixel counts as
 * different only when some channel differs by more than 40 of 255, and a frame matches
 * when at most 1.5% of its pixels do and the mean difference is below 3 levels. A
 * frame that really changed — a mesh missing or moved, another camera, time or
 * style — differs on far more: the test below shows that the frame a quarter of a second
 * later (six frames of the film) already fails. */
#define PIXEL_THRESHOLD 40
#define MAX_FRACTION 0.015
#define MAX_MEAN 3.0

typedef struct golden {
    const char *name;
    marey_demo_station shot;
    float t; /* seconds into the shot; < 0: the chronophotograph */
    marey_render_style style;
} golden;

/* Moments where things move (so that the test below can see a change in time). */
static const golden goldens[] = {
    {"wide_shaded", MAREY_DEMO_WIDE, 1.5f, MAREY_STYLE_SHADED},
    {"lamp_flight_shaded", MAREY_DEMO_LAMP, 0.75f, MAREY_STYLE_SHADED},
    {"bars_ink", MAREY_DEMO_SKINNING, 1.2f, MAREY_STYLE_INK},
    {"ik_wire", MAREY_DEMO_IK, 2.6f, MAREY_STYLE_WIRE},
    {"deformers_shaded", MAREY_DEMO_DEFORMERS, 1.2f, MAREY_STYLE_SHADED},
    {"face_ink", MAREY_DEMO_MORPH, 1.55f, MAREY_STYLE_INK},
    {"chrono_shaded", MAREY_DEMO_LAMP, -1.0f, MAREY_STYLE_SHADED},
};

static void render_golden(const golden *g, float dt, uint8_t *img)
{
    marey_demo_frame_options o = {0};
    o.style = g->style;
    marey_error e = {0};
    float t = marey_demo_station_time(scene, g->shot) + g->t + dt;
    marey_result r = g->t < 0 ? marey_demo_render_chrono(scene, renderer, &o, img, &e)
                              : marey_demo_render_frame(scene, renderer, t, &o, img, &e);
    if (r != MAREY_OK) fail_msg("%s: %s", g->name, e.message);
}

static void test_golden_images(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *img = malloc(W * H * 4);
    assert_non_null(img);
    int failures = 0;
    for (size_t i = 0; i < sizeof goldens / sizeof goldens[0]; i++) {
        const golden *g = &goldens[i];
        char stem[64];
        snprintf(stem, sizeof stem, "demo_%s", g->name);
        render_golden(g, 0, img);
        if (!golden_image_matches(stem, img, W, H, PIXEL_THRESHOLD, MAX_FRACTION, MAX_MEAN)) failures++;
    }
    free(img);
    assert_int_equal(failures, 0);
}

/* The tolerance is tight enough to see a change: frames a quarter of a second away, or
 * in another style, are outside it. */
static void test_golden_tolerance_catches_changes(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *a = malloc(W * H * 4), *b = malloc(W * H * 4);
    assert_non_null(a);
    assert_non_null(b);
    for (size_t i = 0; i < sizeof goldens / sizeof goldens[0]; i++) {
        const golden *g = &goldens[i];
        if (g->t < 0) continue;
        render_golden(g, 0, a);
        render_golden(g, 0.25f, b);
        marey_image_diff d = marey_image_compare(a, b, W, H, PIXEL_THRESHOLD);
        print_message("%-20s vs +1/4 s: mean %.3f over %.3f%%\n", g->name, d.mean_abs, 100 * d.fraction_over);
        assert_true(d.fraction_over > MAX_FRACTION || d.mean_abs > MAX_MEAN);
        golden other = *g;
        other.style = (marey_render_style)((g->style + 1) % MAREY_STYLE_COUNT);
        render_golden(&other, 0, b);
        d = marey_image_compare(a, b, W, H, PIXEL_THRESHOLD);
        assert_true(d.fraction_over > MAX_FRACTION || d.mean_abs > MAX_MEAN);
    }
    free(a);
    free(b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_shots_cover_the_film),
        cmocka_unit_test(test_lamp_keeps_its_volume),
        cmocka_unit_test(test_ik_arm_reaches_what_it_can),
        cmocka_unit_test(test_dqs_keeps_the_section_lbs_pinches),
        cmocka_unit_test(test_face_changes_expression),
        cmocka_unit_test(test_rejects_null),
        cmocka_unit_test(test_golden_images),
        cmocka_unit_test(test_golden_tolerance_catches_changes),
    };
    return marey_test_run(tests, setup, teardown);
}
