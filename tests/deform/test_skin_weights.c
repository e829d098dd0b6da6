/* Weight tools: normalize, prune, keep the k largest, quantize; each with its report. */
#include "test_common.h"

#include "marey/skin.h"

#include <string.h>

static void normalize(void **state)
{
    (void)state;
    float w[12] = {1, 1, 2, 0, /* sum 4 */ 0, 0, 0, 0, /* zero sum */ 0.25f, 0.25f, 0.25f, 0.25f};
    marey_weight_report r;
    assert_int_equal(marey_skin_weights_normalize(w, 3, 4, &r), MAREY_OK);
    assert_near(w[0], 0.25, 0);
    assert_near(w[2], 0.5, 0);
    assert_true(w[4] == 1 && w[5] == 0 && w[6] == 0 && w[7] == 0);
    assert_int_equal(r.zero_sum_vertices, 1);
    assert_int_equal(r.vertices_changed, 2);
    assert_int_equal(r.weights_changed, 4); /* 3 of the first vertex, 1 of the second */
    assert_near(r.max_change, 1.5, 0);      /* 2 -> 0.5 */
}

static void prune(void **state)
{
    (void)state;
    float w[8] = {0.6f, 0.3f, 0.07f, 0.03f, 0.04f, 0.03f, 0.02f, 0.01f};
    marey_weight_report r;
    assert_int_equal(marey_skin_weights_prune(w, 2, 4, 0.05f, &r), MAREY_OK);
    /* 0.03 goes, 0.07 stays */
    assert_near(w[0], 0.6 / 0.97, 1e-6);
    assert_near(w[1], 0.3 / 0.97, 1e-6);
    assert_near(w[2], 0.07 / 0.97, 1e-6);
    assert_true(w[3] == 0);
    /* the second vertex is all below the threshold: its largest stays, alone */
    assert_near(w[4], 1, 0);
    assert_true(w[5] == 0 && w[6] == 0 && w[7] == 0);
    assert_int_equal(r.weights_removed, 4);
    assert_int_equal(r.vertices_changed, 2);
}

static void keep_largest(void **state)
{
    (void)state;
    uint16_t j[6] = {10, 11, 12, 13, 14, 15};
    float w[6] = {0.1f, 0.4f, 0.05f, 0.2f, 0.25f, 0.0f};
    marey_weight_report r;
    assert_int_equal(marey_skin_weights_keep_largest(j, w, 1, 6, 3, &r), MAREY_OK);
    /* sorted: 11 (0.4), 14 (0.25), 13 (0.2), renormalised by 0.85 */
    assert_int_equal(j[0], 11);
    assert_int_equal(j[1], 14);
    assert_int_equal(j[2], 13);
    assert_near(w[0], 0.4 / 0.85, 1e-6);
    assert_near(w[1], 0.25 / 0.85, 1e-6);
    assert_near(w[2], 0.2 / 0.85, 1e-6);
    assert_true(w[3] == 0 && w[4] == 0 && w[5] == 0);
    assert_int_equal(r.weights_removed, 2);
    assert_near(r.max_change, 0.1, 1e-6); /* joint 10's weight removed */
}

static void quantize(void **state)
{
    (void)state;
    /* thirds do not divide 255 evenly with rounding: 85+85+85 = 255 works, but
     * (0.2, 0.3, 0.5) * 255 = 51, 76.5, 127.5: rounding each gives 256 */
    float w[8] = {0.2f, 0.3f, 0.5f, 0.0f, 1.0f / 7, 2.0f / 7, 4.0f / 7, 0.0f};
    uint8_t q8[8];
    uint16_t q16[8];
    marey_weight_report r;
    assert_int_equal(marey_skin_weights_quantize(w, 2, 4, 8, q8, &r), MAREY_OK);
    for (int v = 0; v < 2; v++) assert_int_equal(q8[4 * v] + q8[4 * v + 1] + q8[4 * v + 2] + q8[4 * v + 3], 255);
    assert_true(r.max_change < 1.0f / 255);
    assert_true(r.max_sum_error < 1e-6f);
    assert_int_equal(marey_skin_weights_quantize(w, 2, 4, 16, q16, &r), MAREY_OK);
    for (int v = 0; v < 2; v++)
        assert_int_equal(q16[4 * v] + q16[4 * v + 1] + q16[4 * v + 2] + q16[4 * v + 3], 65535);
    assert_true(r.max_change < 1.0f / 65535);
    assert_int_equal(marey_skin_weights_quantize(w, 2, 4, 12, q16, &r), MAREY_ERROR_INVALID_ARGUMENT);
    /* many random vertices: every sum exact */
    enum { NV = 1000, C = 5 };
    static float ww[NV * C];
    static uint8_t qq[NV * C];
    uint32_t s = 1;
    for (int i = 0; i < NV * C; i++) {
        s = s * 1103515245u + 12345u;
        ww[i] = (float)((s >> 8) & 0xFFFF) / 65536.0f;
    }
    assert_int_equal(marey_skin_weights_normalize(ww, NV, C, NULL), MAREY_OK);
    assert_int_equal(marey_skin_weights_quantize(ww, NV, C, 8, qq, &r), MAREY_OK);
    for (int v = 0; v < NV; v++) {
        int sum = 0;
        for (int k = 0; k < C; k++) sum += qq[v * C + k];
        assert_int_equal(sum, 255);
    }
    assert_true(r.max_change < 1.0f / 255);
    print_message("quantize 8 bits, %d vertices x %d: max |dw| %.3g (< 1/255 = %.3g), %u weights changed\n",
                  NV, C, r.max_change, 1.0 / 255, r.weights_changed);
}

static void refuse_bad_counts(void **state)
{
    (void)state;
    /* More influences than the tools handle (their per-vertex copies are sized for
     * MAREY_SKIN_MAX_INFLUENCES): an error, and the weights untouched, where they used to
     * be returned unchanged in silence. */
    enum { C = MAREY_SKIN_MAX_INFLUENCES + 1 };
    float w[2 * C], orig[2 * C];
    uint16_t j[2 * C];
    uint8_t q[2 * C];
    for (int i = 0; i < 2 * C; i++) {
        w[i] = orig[i] = (float)(i % 3) + 0.5f; /* not normalised: a silent no-op would show */
        j[i] = (uint16_t)i;
    }
    marey_weight_report r;
    memset(&r, 0xab, sizeof r);
    assert_int_equal(marey_skin_weights_normalize(w, 2, C, &r), MAREY_ERROR_LIMIT);
    assert_int_equal(r.vertices_changed, 0); /* the report says nothing was done */
    assert_int_equal(marey_skin_weights_prune(w, 2, C, 0.1f, &r), MAREY_ERROR_LIMIT);
    assert_int_equal(marey_skin_weights_keep_largest(j, w, 2, C, 4, &r), MAREY_ERROR_LIMIT);
    assert_int_equal(marey_skin_weights_quantize(w, 2, C, 8, q, &r), MAREY_ERROR_LIMIT);
    assert_memory_equal(w, orig, sizeof w);
    /* exactly the limit works */
    assert_int_equal(marey_skin_weights_normalize(w, 2, C - 1, &r), MAREY_OK);
    float s = 0;
    for (int i = 0; i < C - 1; i++) s += w[i];
    assert_near(s, 1.0, 1e-6);
    /* NULL arrays and zero influences */
    assert_int_equal(marey_skin_weights_normalize(NULL, 2, 4, &r), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_skin_weights_normalize(w, 2, 0, &r), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_skin_weights_prune(NULL, 2, 4, 0.1f, &r), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_skin_weights_keep_largest(NULL, w, 2, 4, 2, &r), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_skin_weights_keep_largest(j, NULL, 2, 4, 2, &r), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_skin_weights_quantize(w, 2, 4, 8, NULL, &r), MAREY_ERROR_INVALID_ARGUMENT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(normalize),
        cmocka_unit_test(prune),
        cmocka_unit_test(keep_largest),
        cmocka_unit_test(quantize),
        cmocka_unit_test(refuse_bad_counts),
    };
    return marey_test_run(tests, NULL, NULL);
}
