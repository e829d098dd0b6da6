/* An asset's warnings (kept in the arena, in order, each passed to the callback as it is
 * met; false once the arena is full, the callback still called), and the names of the
 * curve interpolations and extrapolations. */
#include "test_common.h"

#include "marey/asset.h"
#include "marey/curve.h"

#include <string.h>

typedef struct seen {
    int calls;
    marey_warning_code code;
    char path[64], message[600];
    uint32_t line;
} seen;

static void on_warning(const marey_warning *w, void *user)
{
    seen *s = user;
    s->calls++;
    s->code = w->code;
    s->line = w->line;
    snprintf(s->path, sizeof s->path, "%s", w->path);
    snprintf(s->message, sizeof s->message, "%s", w->message);
}

static void test_warnings_are_kept_in_order(void **state)
{
    (void)state;
    marey_asset *a = marey_asset_create(NULL);
    assert_non_null(a);
    assert_true(marey_asset_warn_at(a, MAREY_WARNING_REPAIRED, "/meshes/0", 7, "weights of %d vertices", 3));
    assert_true(marey_asset_warn(a, "plain %s", "note"));
    char path[32];
    for (int i = 0; i < 40; i++) { /* past several doublings of the array */
        snprintf(path, sizeof path, "/nodes/%d", i);
        assert_true(marey_asset_warn_at(a, MAREY_WARNING_IGNORED, path, (uint32_t)i, "n%d", i));
    }
    assert_int_equal(a->warning_count, 42);
    assert_int_equal(a->warnings[0].code, MAREY_WARNING_REPAIRED);
    assert_string_equal(a->warnings[0].path, "/meshes/0");
    assert_int_equal(a->warnings[0].line, 7);
    assert_string_equal(a->warnings[0].message, "weights of 3 vertices");
    /* marey_asset_warn: a general warning without a place */
    assert_int_equal(a->warnings[1].code, MAREY_WARNING_GENERAL);
    assert_string_equal(a->warnings[1].path, "");
    assert_int_equal(a->warnings[1].line, 0);
    assert_string_equal(a->warnings[1].message, "plain note");
    for (int i = 0; i < 40; i++) {
        char want[16];
        snprintf(path, sizeof path, "/nodes/%d", i);
        snprintf(want, sizeof want, "n%d", i);
        assert_string_equal(a->warnings[2 + i].path, path);
        assert_string_equal(a->warnings[2 + i].message, want);
        assert_int_equal(a->warnings[2 + i].line, i);
    }
    /* a NULL path is "" too */
    assert_true(marey_asset_warn_at(a, MAREY_WARNING_UNSUPPORTED, NULL, 0, "x"));
    assert_string_equal(a->warnings[42].path, "");
    marey_asset_free(a);
    assert_false(marey_asset_warn(NULL, "no asset"));
    assert_false(marey_asset_warn_at(NULL, MAREY_WARNING_GENERAL, NULL, 0, "no asset"));
}

/* The callback sees each warning as it is met, with its code, place and message; the
 * warning it sees lives only for the call, the kept copy in the arena. */
static void test_callback(void **state)
{
    (void)state;
    marey_asset *a = marey_asset_create(NULL);
    seen s;
    memset(&s, 0, sizeof s);
    a->warning = on_warning;
    a->warning_user = &s;
    char long_message[400];
    memset(long_message, 'x', sizeof long_message - 1);
    long_message[sizeof long_message - 1] = 0;
    assert_true(marey_asset_warn_at(a, MAREY_WARNING_APPROXIMATED, "/animations/1", 12, "%s", long_message));
    assert_int_equal(s.calls, 1);
    assert_int_equal(s.code, MAREY_WARNING_APPROXIMATED);
    assert_string_equal(s.path, "/animations/1");
    assert_int_equal(s.line, 12);
    assert_string_equal(s.message, long_message);
    assert_string_equal(a->warnings[0].message, long_message);
    marey_asset_warn(a, "second");
    assert_int_equal(s.calls, 2);
    assert_string_equal(s.path, "");
    assert_string_equal(s.message, "second");
    marey_asset_free(a);
}

/* When the arena's memory limit is reached the warning is not kept (false), yet the
 * callback still hears of it; the asset stays usable and frees. */
static void test_warnings_past_the_memory_limit(void **state)
{
    (void)state;
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.memory_limit = 32 * 1024;
    marey_asset *a = marey_asset_create(&o);
    assert_non_null(a);
    seen s;
    memset(&s, 0, sizeof s);
    a->warning = on_warning;
    a->warning_user = &s;
    char msg[500];
    memset(msg, 'w', sizeof msg - 1);
    msg[sizeof msg - 1] = 0;
    int kept = 0, attempts = 0;
    bool ok = true;
    while (ok && attempts < 10000) {
        attempts++;
        ok = marey_asset_warn(a, "%s", msg);
        if (ok) kept++;
    }
    assert_false(ok); /* 10000 warnings of 500 bytes do not fit in 32 KiB */
    assert_int_equal(s.calls, attempts);
    assert_true(kept > 0);
    assert_true((int)a->warning_count <= kept);
    marey_asset_free(a);
}

static void test_curve_names(void **state)
{
    (void)state;
    const char *interp[MAREY_INTERP_COUNT] = {"step", "linear", "hermite", "bezier", "squad"};
    for (int i = 0; i < MAREY_INTERP_COUNT; i++)
        assert_string_equal(marey_interp_name((marey_interp)i), interp[i]);
    assert_null(marey_interp_name(MAREY_INTERP_COUNT));
    assert_null(marey_interp_name((marey_interp)-1));
    const char *extrap[MAREY_EXTRAP_COUNT] = {"constant", "linear", "cycle", "cycle-offset", "pingpong"};
    for (int i = 0; i < MAREY_EXTRAP_COUNT; i++)
        assert_string_equal(marey_extrap_name((marey_extrap)i), extrap[i]);
    assert_null(marey_extrap_name(MAREY_EXTRAP_COUNT));
    assert_null(marey_extrap_name((marey_extrap)-1));
    const char *path[MAREY_TRACK_PATH_COUNT] = {"translation", "rotation", "scale", "weights"};
    for (int i = 0; i < MAREY_TRACK_PATH_COUNT; i++)
        assert_string_equal(marey_track_path_name((marey_track_path)i), path[i]);
    assert_null(marey_track_path_name(MAREY_TRACK_PATH_COUNT));
    assert_null(marey_track_path_name((marey_track_path)-1));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_warnings_are_kept_in_order),
        cmocka_unit_test(test_callback),
        cmocka_unit_test(test_warnings_past_the_memory_limit),
        cmocka_unit_test(test_curve_names),
    };
    return marey_test_run(tests, NULL, NULL);
}
