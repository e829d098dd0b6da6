/* The SVG plotter: the size-query protocol, escaping, errors. */
#include "test_common.h"

#include "marey/plot.h"

#include <stdlib.h>
#include <string.h>

static const float t[3] = {0.0f, 0.5f, 2.0f};
static const float v[3] = {0.0f, 1.0f, 0.25f};
static const float m[3] = {0.0f, 0.5f, 0.0f};

static marey_curve curve(void)
{
    marey_curve c;
    memset(&c, 0, sizeof c);
    c.dim = 1;
    c.key_count = 3;
    c.times = t;
    c.values = v;
    c.in_tangents = m;
    c.out_tangents = m;
    c.interp = MAREY_INTERP_HERMITE;
    return c;
}

static void test_size_query_then_write(void **state)
{
    (void)state;
    marey_curve c = curve();
    marey_plot_curve pc = {&c, "a <b> & 'c'", 0};
    marey_plot_options o = {0};
    o.derivative = true;
    o.title = "T";
    size_t len = 0;
    assert_int_equal(marey_plot_svg(&pc, 1, &o, NULL, 0, &len, NULL), MAREY_ERROR_BUFFER_TOO_SMALL);
    assert_true(len > 1000);
    char *buf = malloc(len + 1);
    assert_non_null(buf);
    /* one byte short still fails, and writes within the buffer */
    size_t len2 = 0;
    assert_int_equal(marey_plot_svg(&pc, 1, &o, buf, len, &len2, NULL), MAREY_ERROR_BUFFER_TOO_SMALL);
    assert_int_equal(len2, len);
    assert_int_equal(marey_plot_svg(&pc, 1, &o, buf, len + 1, &len2, NULL), MAREY_OK);
    assert_int_equal(strlen(buf), len);
    assert_non_null(strstr(buf, "a &lt;b&gt; &amp; &apos;c&apos;"));
    assert_non_null(strstr(buf, "<polyline"));
    assert_non_null(strstr(buf, "<circle")); /* keys */
    assert_non_null(strstr(buf, "</svg>\n"));
    free(buf);
}

static void test_plot_errors(void **state)
{
    (void)state;
    marey_curve c = curve();
    c.in_tangents = NULL; /* hermite without tangents */
    marey_plot_curve pc = {&c, "bad", 0};
    marey_error e = {0};
    size_t len;
    assert_int_equal(marey_plot_svg(&pc, 1, NULL, NULL, 0, &len, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "bad"));
    assert_int_equal(marey_plot_svg(&pc, 0, NULL, NULL, 0, &len, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    /* A single key and a flat curve still plot (the ranges are widened). */
    marey_curve one = curve();
    one.key_count = 1;
    pc.curve = &one;
    assert_int_equal(marey_plot_svg(&pc, 1, NULL, NULL, 0, &len, NULL), MAREY_ERROR_BUFFER_TOO_SMALL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_size_query_then_write),
        cmocka_unit_test(test_plot_errors),
    };
    return marey_test_run(tests, NULL, NULL);
}
