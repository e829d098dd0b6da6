/* 3D paths: interpolation of the points, arc length, constant and eased pace. */
#include "test_common.h"

#include "marey/path.h"

#include <string.h>

static const marey_vec3 pts[6] = {{0, 0, 0}, {1, 0, 0}, {1.2f, 2, 0}, {4, 2.5f, 1}, {4.1f, 2.6f, 1}, {6, 0, -1}};

static void test_path_passes_through_points(void **state)
{
    (void)state;
    marey_path path;
    float table[MAREY_PATH_TABLE_SIZE(6, 16)];
    assert_int_equal(marey_path_init(&path, pts, 6, NULL, table, MAREY_PATH_TABLE_SIZE(6, 16), NULL), MAREY_OK);
    for (int i = 0; i < 6; i++) {
        marey_vec3 p;
        marey_path_eval(&path, (float)i, &p, NULL);
        /* u = i is h00 = 1 (or h01 = 1) exactly; the double evaluation rounds once */
        assert_near(p.x, pts[i].x, 1e-6);
        assert_near(p.y, pts[i].y, 1e-6);
        assert_near(p.z, pts[i].z, 1e-6);
    }
    /* The length is at least the chord lengths' sum and close to a dense polyline's. */
    double chords = 0, poly = 0;
    for (int i = 0; i < 5; i++) chords += marey_vec3_distance(pts[i], pts[i + 1]);
    marey_vec3 prev;
    marey_path_eval(&path, 0, &prev, NULL);
    for (int i = 1; i <= 50000; i++) {
        marey_vec3 p;
        marey_path_eval(&path, 5.0f * (float)i / 50000.0f, &p, NULL);
        poly += marey_vec3_distance(prev, p);
        prev = p;
    }
    assert_true(marey_path_length(&path) >= chords);
    /* A polyline of 1e4 steps per segment underestimates by O(step²) ≈ 1e-8 relative;
     * the float rounding of 5e4 summed distances is ≈ 5e4 · 6e-8 · step ≈ 1e-6 total. */
    assert_near(marey_path_length(&path), poly, 2e-5 * poly);
}

static void test_constant_speed(void **state)
{
    (void)state;
    marey_path path;
    float table[MAREY_PATH_TABLE_SIZE(6, 16)];
    assert_int_equal(marey_path_init(&path, pts, 6, NULL, table, MAREY_PATH_TABLE_SIZE(6, 16), NULL), MAREY_OK);
    float L = marey_path_length(&path);
    /* Independent arc length from 0 to u: composite Simpson (400 intervals per segment)
     * on |C'(u)| from marey_path_eval; its error, ~(1/400)^4 |C^(5)|, and the float
     * derivatives (~1e-7 relative) keep it within ~1e-6 of the exact length. */
    enum { N = 300 };
    double worst = 0, prev_len = 0, prev_s = 0, worst_speed = 0;
    marey_vec3 p, tan;
    for (int i = 0; i <= N; i++) {
        float s0 = L * (float)i / N;
        float u = marey_path_param_at_distance(&path, s0);
        double len = 0;
        for (int k = 0; (float)k < u; k++) {
            double a0 = k, b0 = fmin(u, k + 1.0);
            int m = 400;
            double h = (b0 - a0) / m, acc = 0;
            for (int j = 0; j <= m; j++) {
                marey_vec3 d;
                double uu = a0 + j * h;
                /* stay inside segment k at its right end (dC/du jumps at the points) */
                if (j == m && b0 == k + 1.0) uu = nextafterf((float)b0, 0.0f);
                marey_path_eval(&path, (float)uu, NULL, &d);
                double w = (j == 0 || j == m) ? 1 : (j % 2 ? 4 : 2);
                acc += w * marey_vec3_length(d);
            }
            len += acc * h / 3;
        }
        /* Tolerance: u is a float (≤ 5: half an ulp, 2.4e-7, times |C'| ≤ 3), the table
         * holds floats (half an ulp of L ≈ 12: 4.8e-7), s itself (4.8e-7), and the
         * reference integral (~1.2e-6): 5e-6 in all. */
        double err = fabs(len - s0);
        if (err > 5e-6) fail_msg("arc length to u(%.4f) is %.7f", (double)s0, len);
        worst = fmax(worst, err);
        if (i > 0) {
            /* hence the speed over each step of L/300 ≈ 0.04 is 1 within 2 · 5e-6 / 0.04 */
            double speed = (len - prev_len) / ((double)s0 - prev_s);
            worst_speed = fmax(worst_speed, fabs(speed - 1));
            assert_near(speed, 1.0, 2.5e-4);
        }
        prev_len = len;
        prev_s = s0;
        marey_path_at_distance(&path, s0, &p, &tan);
        assert_near(marey_vec3_length(tan), 1.0, 1e-6);
    }
    print_message("distance error %.3g, speed within %.3g of 1\n", worst, worst_speed);
    /* ... whereas the raw spline parameter is far from constant speed. */
    double smin = 1e30, smax = 0;
    for (int i = 0; i <= 500; i++) {
        marey_vec3 d;
        marey_path_eval(&path, 5.0f * (float)i / 500.0f, NULL, &d);
        smin = fmin(smin, marey_vec3_length(d));
        smax = fmax(smax, marey_vec3_length(d));
    }
    assert_true(smax > 2 * smin);
    /* Ends clamp. */
    marey_path_at_distance(&path, -1.0f, &p, NULL);
    assert_near(p.x, 0, 1e-6);
    marey_path_at_distance(&path, L + 1.0f, &p, NULL);
    assert_near(p.x, 6, 1e-5);
}

static void test_eased_pace(void **state)
{
    (void)state;
    marey_path path;
    float table[MAREY_PATH_TABLE_SIZE(6, 8)];
    assert_int_equal(marey_path_init(&path, pts, 6, NULL, table, MAREY_PATH_TABLE_SIZE(6, 8), NULL), MAREY_OK);
    float L = marey_path_length(&path);
    enum { N = 1000 };
    marey_vec3 p, q, prev;
    double first = 0, middle = 0;
    marey_path_at_pace(&path, 0, MAREY_EASE_IN_OUT, &prev, NULL, NULL);
    for (int i = 1; i <= N; i++) {
        float f = (float)i / N, speed, de;
        marey_path_at_pace(&path, f, MAREY_EASE_IN_OUT, &p, NULL, &speed);
        /* the pace is the ease applied to the distance */
        float e = marey_ease_eval(MAREY_EASE_IN_OUT, f, &de);
        marey_path_at_distance(&path, e * L, &q, NULL);
        assert_true(p.x == q.x && p.y == q.y && p.z == q.z);
        assert_near(speed, de * L, 1e-6 * L);
        double step = marey_vec3_distance(prev, p);
        if (i == 1) first = step;
        if (i == N / 2) middle = step;
        prev = p;
    }
    /* slow in, slow out: the first step is a small fraction of a middle one */
    assert_true(first < 0.05 * middle);
    float s0, s5;
    marey_path_at_pace(&path, 0.0f, MAREY_EASE_IN_OUT, &p, NULL, &s0);
    marey_path_at_pace(&path, 0.5f, MAREY_EASE_IN_OUT, &p, NULL, &s5);
    assert_true(s0 == 0.0f && s5 > L);
}

static void test_path_errors(void **state)
{
    (void)state;
    marey_path path;
    float table[64];
    marey_error e = {0};
    assert_int_equal(marey_path_init(&path, pts, 1, NULL, table, 1, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_path_init(&path, pts, 6, NULL, table, 7, NULL), MAREY_ERROR_BUFFER_TOO_SMALL);
    marey_vec3 dup[3] = {{0, 0, 0}, {1, 1, 1}, {1, 1, 1}};
    assert_int_equal(marey_path_init(&path, dup, 3, NULL, table, MAREY_PATH_TABLE_SIZE(3, 4), &e),
                     MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "coincide"));
    /* Uniform and chordal variants work as well. */
    marey_path_options uni = {-1.0f}, chord = {1.0f};
    assert_int_equal(marey_path_init(&path, pts, 6, &uni, table, MAREY_PATH_TABLE_SIZE(6, 4), NULL), MAREY_OK);
    assert_true(path.alpha == 0.0f);
    assert_int_equal(marey_path_init(&path, pts, 6, &chord, table, MAREY_PATH_TABLE_SIZE(6, 4), NULL), MAREY_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_path_passes_through_points),
        cmocka_unit_test(test_constant_speed),
        cmocka_unit_test(test_eased_pace),
        cmocka_unit_test(test_path_errors),
    };
    return marey_test_run(tests, NULL, NULL);
}
