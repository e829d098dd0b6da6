/* The JSON curve format: loading and errors that name the JSON path. */
#include "test_common.h"

#include "marey/formats.h"
#include "marey/curve.h"

#include <string.h>

static marey_result parse(const char *json, marey_curve_set *set, marey_error *e)
{
    memset(e, 0, sizeof *e);
    return marey_curve_set_load_memory(json, strlen(json), "test.json", NULL, set, e);
}

static void test_load_curves(void **state)
{
    (void)state;
    const char *json =
        "{\"curves\": ["
        " {\"name\": \"height\", \"tangents\": \"monotone\", \"post\": \"cycle\","
        "  \"keys\": [{\"time\": 0, \"value\": 0}, {\"time\": 0.5, \"value\": 2, \"out\": 1.5},"
        "            {\"time\": 2, \"value\": 1, \"interpolation\": \"step\"}, {\"time\": 3, \"value\": 4}]},"
        " {\"name\": \"pos\", \"interpolation\": \"bezier\", \"ease\": \"in-out\","
        "  \"keys\": [{\"time\": 0, \"value\": [0, 1, 2]},"
        "            {\"time\": 1, \"value\": [1, 1, 0], \"handles\": {\"in\": [[0.8, 1], [0.7, 1], [0.9, 0.1]]}}]},"
        " {\"name\": \"rot\", \"type\": \"quat\", \"interpolation\": \"squad\","
        "  \"keys\": [{\"time\": 0, \"value\": [0, 0, 0, 1]}, {\"time\": 1, \"value\": [0, 0.7071068, 0, 0.7071068]},"
        "            {\"time\": 2, \"value\": [0, 1, 0, 0]}]}"
        "]}";
    marey_curve_set set;
    marey_error e;
    assert_int_equal(parse(json, &set, &e), MAREY_OK);
    assert_int_equal(set.count, 3);
    assert_string_equal(set.curves[0].name, "height");
    const marey_curve *h = &set.curves[0].curve;
    assert_int_equal(h->key_count, 4);
    assert_int_equal(h->dim, 1);
    assert_int_equal(h->post, MAREY_EXTRAP_CYCLE);
    assert_int_equal(h->key_interp[2], MAREY_INTERP_STEP);
    assert_true(h->out_tangents[1] == 1.5f); /* explicit wins over auto */
    for (uint32_t k = 0; k < 4; k++) {
        float v;
        marey_curve_eval(h, h->times[k], NULL, &v, NULL);
        assert_true(v == h->values[k]);
    }
    const marey_curve *p = &set.curves[1].curve;
    assert_int_equal(p->dim, 3);
    assert_non_null(p->handles);
    assert_true(p->handles[(1 * 3 + 1) * 4 + 0] == 0.7f); /* key 1, component y, in handle time */
    float v[3];
    marey_curve_eval(p, 0.5f, NULL, v, NULL);
    /* key 1's explicit in handle for x (0.8, 1) replaced the preset's: the curve runs
     * ahead of the symmetric ease-in-out (0.5 at mid-time) but stays between the keys */
    assert_true(v[0] > 0.0f && v[0] < 1.0f && fabsf(v[0] - 0.5f) > 0.01f);
    const marey_curve *r = &set.curves[2].curve;
    assert_int_equal(r->type, MAREY_CURVE_QUAT);
    float q[4];
    marey_curve_eval(r, 1.5f, NULL, q, NULL);
    assert_near(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0, 2e-6);
    marey_curve_set_free(&set);
    assert_null(set.curves);
}

typedef struct bad_case {
    const char *json;
    const char *path;     /* expected error path */
    const char *message;  /* a substring of the message */
} bad_case;

static void test_errors_name_the_json_path(void **state)
{
    (void)state;
    static const bad_case cases[] = {
        {"{\"curves\": [{\"keys\": [{\"time\": 0, \"value\": 1}]}, {\"keys\": [{\"time\": 0, \"value\": 1},"
         "{\"time\": 1, \"value\": 1}, {\"time\": 2, \"value\": 1}, {\"time\": 1.5, \"value\": 0}]}]}",
         "curves[1].keys[3].time", "times must increase"},
        {"{\"curves\": [{\"keys\": [{\"time\": 0, \"value\": [1, 2]}, {\"time\": 1, \"value\": [1]}]}]}",
         "curves[0].keys[1].value", "2 components"},
        {"{\"curves\": [{\"keys\": [{\"time\": 0, \"value\": 1, \"interpolation\": \"cubic\"}]}]}",
         "curves[0].keys[0].interpolation", "unknown interpolation 'cubic'"},
        {"{\"curves\": [{\"keys\": [{\"time\": 0}]}]}", "curves[0].keys[0].value", "missing"},
        {"{\"curves\": [{\"keys\": [{\"time\": \"zero\", \"value\": 1}]}]}", "curves[0].keys[0].time",
         "expected a number"},
        {"{\"curves\": [{\"keys\": []}]}", "curves[0].keys", "at least one key"},
        {"{\"curves\": [{\"type\": \"quat\", \"keys\": [{\"time\": 0, \"value\": [0, 0, 1]}]}]}",
         "curves[0].keys[0].value", "4 components"},
        {"{\"curves\": [{\"type\": \"quat\", \"keys\": [{\"time\": 0, \"value\": [0, 0, 0, 1], "
         "\"interpolation\": \"bezier\"}]}]}",
         "curves[0].keys[0].interpolation", "bezier is for scalar"},
        {"{\"curves\": [{\"post\": \"loop\", \"keys\": [{\"time\": 0, \"value\": 1}]}]}", "curves[0].post",
         "unknown extrapolation"},
        {"{\"curves\": [{\"keys\": [{\"time\": 0, \"value\": 1, \"interpolation\": \"bezier\", "
         "\"handles\": {\"out\": [1]}}, {\"time\": 1, \"value\": 0}]}]}",
         "curves[0].keys[0].handles.out", "[time, value]"},
        {"{\"curves\": [{\"keys\": [{\"time\": 0, \"value\": 1e39}]}]}", "curves[0].keys[0].value",
         "does not fit a float"},
        {"{\"curve\": []}", "curves", "expected an array"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        marey_curve_set set;
        marey_error e;
        marey_result r = parse(cases[i].json, &set, &e);
        if (r == MAREY_OK) fail_msg("case %zu: loaded", i);
        assert_null(set.curves);
        if (strcmp(e.path, cases[i].path) != 0) fail_msg("case %zu: path '%s', expected '%s'", i, e.path, cases[i].path);
        if (!strstr(e.message, cases[i].message)) fail_msg("case %zu: message '%s'", i, e.message);
        assert_string_equal(e.file, "test.json");
        char buf[1024];
        marey_error_format(&e, buf, sizeof buf);
        assert_non_null(strstr(buf, "test.json: "));
        assert_non_null(strstr(buf, cases[i].path));
    }
    /* Syntax errors report the line and column. */
    marey_curve_set set;
    marey_error e;
    assert_int_equal(parse("{\"curves\": [\n  {\"keys\": [}\n]}", &set, &e), MAREY_ERROR_PARSE);
    assert_int_equal(e.line, 2);
    assert_true(e.column > 1);
    /* A missing file */
    memset(&e, 0, sizeof e);
    assert_int_equal(marey_curve_set_load_file("/nonexistent/curves.json", NULL, &set, &e), MAREY_ERROR_IO);
    assert_string_equal(e.file, "/nonexistent/curves.json");
}

static void test_load_file_roundtrip(void **state)
{
    (void)state;
    char path[4200];
    snprintf(path, sizeof path, "%s/curves.json", marey_test_tmpdir());
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs("{\"curves\": [{\"name\": \"a\", \"tangents\": \"tcb\", \"continuity\": 0.5,"
          " \"keys\": [{\"time\": 0, \"value\": 0}, {\"time\": 1, \"value\": 1, \"bias\": 0.5}, {\"time\": 2, \"value\": 0}]}]}",
          f);
    fclose(f);
    marey_curve_set set;
    marey_error e = {0};
    assert_int_equal(marey_curve_set_load_file(path, NULL, &set, &e), MAREY_OK);
    assert_int_equal(set.count, 1);
    /* continuity 0.5 gives different in and out tangents at the middle key */
    assert_true(set.curves[0].curve.in_tangents[1] != set.curves[0].curve.out_tangents[1]);
    marey_curve_set_free(&set);
    remove(path);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_load_curves),
        cmocka_unit_test(test_errors_name_the_json_path),
        cmocka_unit_test(test_load_file_roundtrip),
    };
    return marey_test_run(tests, NULL, NULL);
}
