/* The SVG plotter: the size-query protocol, escaping, errors, key markers by density and
 * a legend that fits its labels. */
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

/* The whole SVG of `count` curves with default options (caller frees). */
static char *plot(const marey_plot_curve *pc, uint32_t count)
{
    size_t len = 0;
    assert_int_equal(marey_plot_svg(pc, count, NULL, NULL, 0, &len, NULL), MAREY_ERROR_BUFFER_TOO_SMALL);
    char *buf = malloc(len + 1);
    assert_non_null(buf);
    assert_int_equal(marey_plot_svg(pc, count, NULL, buf, len + 1, &len, NULL), MAREY_OK);
    return buf;
}

static size_t count_of(const char *s, const char *what)
{
    size_t n = 0;
    for (const char *p = strstr(s, what); p; p = strstr(p + 1, what)) n++;
    return n;
}

/* A linear curve of n keys over one second. */
static marey_curve dense(uint32_t n, float *times, float *values)
{
    for (uint32_t k = 0; k < n; k++) {
        times[k] = (float)k / (float)(n - 1);
        values[k] = (float)(k % 7);
    }
    marey_curve c;
    memset(&c, 0, sizeof c);
    c.dim = 1;
    c.key_count = n;
    c.times = times;
    c.values = values;
    c.interp = MAREY_INTERP_LINEAR;
    return c;
}

/* The plot area of the default 860 px picture is 860 − 78 − 170 = 612 px wide over 1.08 s
 * (4 % margins each side): 20 keys are 30 px apart (circles), 120 keys 4.8 px (dots),
 * 600 keys under 1 px (none, said in the legend). */
static void test_key_markers_follow_density(void **state)
{
    (void)state;
    static float t20[20], v20[20], t120[120], v120[120], t600[600], v600[600];
    marey_curve sparse = dense(20, t20, v20), mid = dense(120, t120, v120), mocap = dense(600, t600, v600);
    marey_plot_curve pc = {&sparse, "sparse", 0};
    char *svg = plot(&pc, 1);
    assert_int_equal(count_of(svg, "r='3.6'"), 20);
    assert_null(strstr(svg, "keys too dense"));
    free(svg);
    pc.curve = &mid;
    svg = plot(&pc, 1);
    assert_int_equal(count_of(svg, "r='3.6'"), 0);
    assert_int_equal(count_of(svg, "<circle"), 120);
    assert_non_null(strstr(svg, "keys as dots"));
    free(svg);
    pc.curve = &mocap;
    svg = plot(&pc, 1);
    assert_int_equal(count_of(svg, "<circle"), 0);
    assert_non_null(strstr(svg, "keys too dense to mark"));
    assert_non_null(strstr(svg, "<polyline")); /* the curve itself is still drawn */
    free(svg);
}

/* Legend labels are never cut by the picture's edge: the column widens to the longest
 * label (BVH channels: "RightHandIndex1 rotation.x"), and one too long even for 40 % of
 * the width keeps its two ends around an ellipsis. */
static void test_legend_fits(void **state)
{
    (void)state;
    marey_curve c = curve();
    marey_plot_curve pc[2] = {{&c, "RightHandIndex1 rotation", 0}, {&c, NULL, 0}};
    char *svg = plot(pc, 2);
    assert_non_null(strstr(svg, ">RightHandIndex1 rotation</text>"));
    assert_non_null(strstr(svg, ">curve 1</text>"));
    /* The label starts at x = 860 − right + 42 and must end before 860: at 7 px per
     * character, right ≥ 42 + 24 × 7 + 12 = 222 > the old 170. */
    const char *at = strstr(svg, ">RightHandIndex1 rotation</text>");
    const char *x = at;
    while (x > svg && strncmp(x, "<text x='", 9)) x--;
    double lx = strtod(x + 9, NULL);
    assert_true(lx + 24 * 7.0 <= 860.0);
    free(svg);

    char longname[201];
    memset(longname, 'a', 200);
    longname[0] = 'H';
    longname[199] = 'Z';
    longname[200] = '\0';
    marey_plot_curve one = {&c, longname, 0};
    svg = plot(&one, 1);
    assert_null(strstr(svg, longname));
    const char *e = strstr(svg, "\xe2\x80\xa6"); /* … */
    assert_non_null(e);
    assert_non_null(strstr(svg, ">Haaa"));
    assert_non_null(strstr(svg, "aaZ</text>"));
    free(svg);

    /* More entries than fit beside the plot: the rest are counted. */
    static marey_plot_curve many[40];
    for (int i = 0; i < 40; i++) many[i] = (marey_plot_curve){&c, "k", 0};
    svg = plot(many, 40);
    assert_non_null(strstr(svg, " more</text>"));
    free(svg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_size_query_then_write),
        cmocka_unit_test(test_plot_errors),
        cmocka_unit_test(test_key_markers_follow_density),
        cmocka_unit_test(test_legend_fits),
    };
    return marey_test_run(tests, NULL, NULL);
}
