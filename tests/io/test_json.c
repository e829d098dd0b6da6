/* marey's JSON reader and writer (src/io/json.h), against RFC 8259: its examples (§13),
 * its grammar (§2-§7) at every edge, the choices json.h documents (lone surrogates and
 * overflowing numbers refused, a byte order mark refused, the last duplicate key wins),
 * numbers compared bit for bit with strtod, the limits (size, depth, memory to the byte),
 * the printer's layout and round trip, and a failing allocator at every allocation. */
#include "test_common.h"

#include "alloc_sweep.h"
#include "json.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static mareyi_json *parse_ok(const char *text)
{
    mareyi_json *root = NULL;
    marey_error e;
    memset(&e, 0, sizeof e);
    marey_result r = mareyi_json_parse(text, strlen(text), NULL, &root, &e);
    if (r != MAREY_OK) fail_msg("'%s' refused: %s", text, e.message);
    assert_non_null(root);
    return root;
}

/* Refused with `want`, at byte `at` (SIZE_MAX: anywhere). */
static void parse_bad_n(const char *text, size_t size, marey_result want, size_t at)
{
    mareyi_json *root = (mareyi_json *)1;
    marey_error e;
    memset(&e, 0, sizeof e);
    marey_result r = mareyi_json_parse(text, size, NULL, &root, &e);
    if (r != want)
        fail_msg("'%.*s': %s, not %s (%s)", (int)size, text, marey_result_string(r),
                 marey_result_string(want), e.message);
    assert_null(root);
    assert_int_equal(e.result, want);
    if (at != SIZE_MAX && e.byte_offset != at)
        fail_msg("'%.*s': error at byte %llu, not %zu (%s)", (int)size, text,
                 (unsigned long long)e.byte_offset, at, e.message);
}

static void parse_bad(const char *text, marey_result want, size_t at)
{
    parse_bad_n(text, strlen(text), want, at);
}

static void test_rfc_examples(void **state)
{
    (void)state;
    /* RFC 8259 §13, the first example. */
    const char *image = "{\n"
                        "  \"Image\": {\n"
                        "      \"Width\":  800,\n"
                        "      \"Height\": 600,\n"
                        "      \"Title\":  \"View from 15th Floor\",\n"
                        "      \"Thumbnail\": {\n"
                        "          \"Url\":    \"http://www.example.com/image/481989943\",\n"
                        "          \"Height\": 125,\n"
                        "          \"Width\":  100\n"
                        "      },\n"
                        "      \"Animated\" : false,\n"
                        "      \"IDs\": [116, 943, 234, 38793]\n"
                        "    }\n"
                        "}";
    mareyi_json *root = parse_ok(image);
    mareyi_json *im = mareyi_json_get(root, "Image");
    assert_true(mareyi_json_is_object(im));
    assert_int_equal(mareyi_json_size(im), 6);
    assert_true(mareyi_json_number_value(mareyi_json_get(im, "Width")) == 800);
    assert_string_equal(mareyi_json_string_value(mareyi_json_get(im, "Title")), "View from 15th Floor");
    assert_string_equal(mareyi_json_string_value(mareyi_json_get(mareyi_json_get(im, "Thumbnail"), "Url")),
                        "http://www.example.com/image/481989943");
    assert_true(mareyi_json_is_bool(mareyi_json_get(im, "Animated")));
    assert_false(mareyi_json_is_true(mareyi_json_get(im, "Animated")));
    mareyi_json *ids = mareyi_json_get(im, "IDs");
    assert_int_equal(mareyi_json_size(ids), 4);
    assert_true(mareyi_json_number_value(mareyi_json_at(ids, 3)) == 38793);
    assert_null(mareyi_json_at(ids, 4));
    /* Members keep their order and their names; lookups are case-sensitive. */
    assert_string_equal(mareyi_json_at(im, 0)->key, "Width");
    assert_string_equal(mareyi_json_at(im, 5)->key, "IDs");
    assert_null(mareyi_json_get(im, "width"));
    const mareyi_json *m;
    int n = 0;
    MAREYI_JSON_FOR_EACH(m, ids) n += (int)m->number > 0;
    assert_int_equal(n, 4);
    mareyi_json_free(root);

    /* The second example: an array of two objects. */
    const char *places = "[\n"
                         "  {\n"
                         "     \"precision\": \"zip\",\n"
                         "     \"Latitude\":  37.7668,\n"
                         "     \"Longitude\": -122.3959,\n"
                         "     \"Address\":   \"\",\n"
                         "     \"City\":      \"SAN FRANCISCO\",\n"
                         "     \"State\":     \"CA\",\n"
                         "     \"Zip\":       \"94107\",\n"
                         "     \"Country\":   \"US\"\n"
                         "  },\n"
                         "  {\n"
                         "     \"precision\": \"zip\",\n"
                         "     \"Latitude\":  37.371991,\n"
                         "     \"Longitude\": -122.026020,\n"
                         "     \"Address\":   \"\",\n"
                         "     \"City\":      \"SUNNYVALE\",\n"
                         "     \"State\":     \"CA\",\n"
                         "     \"Zip\":       \"94085\",\n"
                         "     \"Country\":   \"US\"\n"
                         "  }\n"
                         "]";
    root = parse_ok(places);
    assert_int_equal(mareyi_json_size(root), 2);
    assert_true(mareyi_json_number_value(mareyi_json_get(mareyi_json_at(root, 1), "Longitude")) ==
                strtod("-122.026020", NULL));
    assert_string_equal(mareyi_json_string_value(mareyi_json_get(mareyi_json_at(root, 0), "Address")), "");
    mareyi_json_free(root);

    /* §13's small texts: any value may be the whole text. */
    root = parse_ok("\"Hello world!\"");
    assert_string_equal(mareyi_json_string_value(root), "Hello world!");
    mareyi_json_free(root);
    root = parse_ok("42");
    assert_true(mareyi_json_number_value(root) == 42);
    mareyi_json_free(root);
    root = parse_ok(" true ");
    assert_true(mareyi_json_is_true(root));
    mareyi_json_free(root);
    root = parse_ok("null");
    assert_true(mareyi_json_is_null(root));
    assert_true(isnan(mareyi_json_number_value(root))); /* not a number: NaN */
    assert_null(mareyi_json_string_value(root));
    mareyi_json_free(root);
    root = parse_ok("\t\r\n[ ]\n");
    assert_true(mareyi_json_is_array(root));
    assert_int_equal(mareyi_json_size(root), 0);
    mareyi_json_free(root);
    root = parse_ok("{}");
    assert_int_equal(mareyi_json_size(root), 0);
    mareyi_json_free(root);
}

static void test_strings(void **state)
{
    (void)state;
    /* Every escape of §7, and a surrogate pair (U+1F600) as UTF-8. */
    mareyi_json *root = parse_ok("\"\\\" \\\\ \\/ \\b \\f \\n \\r \\t \\u0041 \\u00e9 \\u20AC \\ud83d\\ude00\"");
    assert_string_equal(root->string, "\" \\ / \b \f \n \r \t A \xC3\xA9 \xE2\x82\xAC \xF0\x9F\x98\x80");
    mareyi_json_free(root);
    /* \u0000 is kept, counted in string_size. */
    root = parse_ok("\"a\\u0000b\"");
    assert_int_equal(root->string_size, 3);
    assert_memory_equal(root->string, "a\0b", 4);
    mareyi_json_free(root);
    /* UTF-8 as it is, up to U+10FFFF; DEL needs no escape. */
    root = parse_ok("\"\xC2\xA2 \xE2\x82\xAC \xF4\x8F\xBF\xBF \x7F\"");
    assert_int_equal(root->string_size, 2 + 1 + 3 + 1 + 4 + 1 + 1);
    mareyi_json_free(root);
    /* Keys are decoded the same way. */
    root = parse_ok("{\"\\u00e9t\\u00e9\": 1}");
    assert_non_null(mareyi_json_get(root, "\xC3\xA9t\xC3\xA9"));
    mareyi_json_free(root);

    parse_bad("\"\\x\"", MAREY_ERROR_PARSE, 1);          /* unknown escape */
    parse_bad("\"\\'\"", MAREY_ERROR_PARSE, 1);
    parse_bad("\"\\u12\"", MAREY_ERROR_PARSE, 1);        /* short \u */
    parse_bad("\"\\u12G4\"", MAREY_ERROR_PARSE, 1);
    parse_bad("\"\\ud800\"", MAREY_ERROR_PARSE, 1);      /* lone high surrogate */
    parse_bad("\"\\ud800\\u0041\"", MAREY_ERROR_PARSE, 1);
    parse_bad("\"\\ud800x\"", MAREY_ERROR_PARSE, 1);
    parse_bad("\"\\ud800\\ud800\"", MAREY_ERROR_PARSE, 1);
    parse_bad("\"ab\\udc00\"", MAREY_ERROR_PARSE, 3);    /* lone low surrogate */
    parse_bad("\"a\tb\"", MAREY_ERROR_PARSE, 2);         /* control character */
    parse_bad("\"a\nb\"", MAREY_ERROR_PARSE, 2);
    parse_bad_n("\"a\0b\"", 5, MAREY_ERROR_PARSE, 2);
    parse_bad("\"abc", MAREY_ERROR_PARSE, 0);            /* not closed */
    parse_bad("\"abc\\", MAREY_ERROR_PARSE, 0);
    parse_bad("'abc'", MAREY_ERROR_PARSE, 0);            /* single quotes */
    parse_bad("\"\xC0\x80\"", MAREY_ERROR_PARSE, 1);     /* overlong NUL */
    parse_bad("\"\xE0\x80\xAF\"", MAREY_ERROR_PARSE, 1); /* overlong '/' */
    parse_bad("\"\xED\xA0\x80\"", MAREY_ERROR_PARSE, 1); /* a surrogate in UTF-8 */
    parse_bad("\"\xF4\x90\x80\x80\"", MAREY_ERROR_PARSE, 1); /* past U+10FFFF */
    parse_bad("\"\xE2\x82\"", MAREY_ERROR_PARSE, 1);     /* truncated */
    parse_bad("\"\x80\"", MAREY_ERROR_PARSE, 1);         /* a continuation byte alone */
    parse_bad("\"\xFF\"", MAREY_ERROR_PARSE, 1);
    parse_bad("{\"a\\q\": 1}", MAREY_ERROR_PARSE, 3);    /* in a key too */
}

/* The number text must read as strtod reads it, bit for bit. */
static void number_is_strtod(const char *text)
{
    mareyi_json *root = parse_ok(text);
    double want = strtod(text, NULL);
    assert_true(mareyi_json_is_number(root));
    if (memcmp(&root->number, &want, sizeof want) != 0)
        fail_msg("%s read as %.17g, strtod gives %.17g", text, root->number, want);
    mareyi_json_free(root);
}

static void test_numbers(void **state)
{
    (void)state;
    static const char *const exact[] = {
        "0", "-0", "1", "-1", "0.5", "0.1", "0.2", "0.30000000000000004", "3.141592653589793",
        "2.718281828459045", "1e22", "1e23", "1E+2", "1e-2", "123e-22", "123456789012345",
        "1234567890123456", "9007199254740992", "9007199254740993", "18446744073709551616",
        "123456789012345678901234567890", "0.000001", "1.5e300", "1.7976931348623157e308",
        "2.2250738585072014e-308", "2.2250738585072011e-308", "4.9e-324", "5e-324", "1e-400",
        "-1e-400", "0e0", "-0.0e-0", "0.1e1", "100000000000000000000000", "8.589973e9",
        "0.0000000000000000000000000000000000000000000000001", "1.00000000000000011102230246251565404236316680908203125",
        "7.038531e-26", "1e-99999999999999999999", "-12.5e2",
    };
    for (size_t k = 0; k < sizeof exact / sizeof exact[0]; k++) number_is_strtod(exact[k]);
    /* -0 keeps its sign; an underflow to zero keeps the text's sign. */
    mareyi_json *root = parse_ok("[-0, -1e-400]");
    assert_true(signbit(mareyi_json_at(root, 0)->number));
    assert_true(signbit(mareyi_json_at(root, 1)->number));
    mareyi_json_free(root);

    /* Overflow: refused (json.h), for any exponent length. */
    parse_bad("1e400", MAREY_ERROR_INVALID_DATA, 0);
    parse_bad("[-1e309]", MAREY_ERROR_INVALID_DATA, 1);
    parse_bad("1e99999999999999999999", MAREY_ERROR_INVALID_DATA, 0);
    parse_bad("1.8e308", MAREY_ERROR_INVALID_DATA, 0);
    /* §6's grammar. */
    parse_bad("01", MAREY_ERROR_PARSE, 0);
    parse_bad("-01", MAREY_ERROR_PARSE, 0);
    parse_bad("00", MAREY_ERROR_PARSE, 0);
    parse_bad("+1", MAREY_ERROR_PARSE, 0);
    parse_bad(".5", MAREY_ERROR_PARSE, 0);
    parse_bad("1.", MAREY_ERROR_PARSE, 2);
    parse_bad("1.e5", MAREY_ERROR_PARSE, 2);
    parse_bad("1e", MAREY_ERROR_PARSE, 2);
    parse_bad("1e+", MAREY_ERROR_PARSE, 3);
    parse_bad("-", MAREY_ERROR_PARSE, 1);
    parse_bad("- 1", MAREY_ERROR_PARSE, 1);
    parse_bad("0x10", MAREY_ERROR_PARSE, 1);
    parse_bad("1_000", MAREY_ERROR_PARSE, 1);
    parse_bad("Infinity", MAREY_ERROR_PARSE, 0);
    parse_bad("NaN", MAREY_ERROR_PARSE, 0);
    parse_bad("-Infinity", MAREY_ERROR_PARSE, 1);
}

static void test_structure(void **state)
{
    (void)state;
    parse_bad("", MAREY_ERROR_PARSE, 0);
    parse_bad(" \n\t ", MAREY_ERROR_PARSE, 4);
    parse_bad("[1,]", MAREY_ERROR_PARSE, 3);          /* trailing commas */
    parse_bad("{\"a\": 1,}", MAREY_ERROR_PARSE, 8);
    parse_bad("[,1]", MAREY_ERROR_PARSE, 1);
    parse_bad("[1 2]", MAREY_ERROR_PARSE, 3);
    parse_bad("[1", MAREY_ERROR_PARSE, 2);
    parse_bad("{\"a\" 1}", MAREY_ERROR_PARSE, 5);
    parse_bad("{\"a\": }", MAREY_ERROR_PARSE, 6);
    parse_bad("{a: 1}", MAREY_ERROR_PARSE, 1);
    parse_bad("{1: 1}", MAREY_ERROR_PARSE, 1);
    parse_bad("[1] x", MAREY_ERROR_PARSE, 4);         /* trailing garbage */
    parse_bad("[1][2]", MAREY_ERROR_PARSE, 3);
    parse_bad("1 2", MAREY_ERROR_PARSE, 2);
    parse_bad("tru", MAREY_ERROR_PARSE, 0);
    parse_bad("nul", MAREY_ERROR_PARSE, 0);
    parse_bad("True", MAREY_ERROR_PARSE, 0);
    parse_bad("[1] // c", MAREY_ERROR_PARSE, 4);      /* no comments */
    parse_bad("/* c */ 1", MAREY_ERROR_PARSE, 0);
    parse_bad("\f1", MAREY_ERROR_PARSE, 0);           /* only the four blanks of §2 */
    parse_bad_n("[1]\0", 4, MAREY_ERROR_PARSE, 3);
    /* A byte order mark is refused (json.h). */
    parse_bad("\xEF\xBB\xBF{}", MAREY_ERROR_PARSE, 0);

    /* Only size bytes are read: no NUL needed, and a cut value is incomplete. */
    char cut[8] = {'[', '1', '2', ']', '9', '9', '9', '9'};
    mareyi_json *root = NULL;
    marey_error e;
    memset(&e, 0, sizeof e);
    assert_int_equal(mareyi_json_parse(cut, 4, NULL, &root, &e), MAREY_OK);
    assert_true(mareyi_json_at(root, 0)->number == 12);
    mareyi_json_free(root);
    parse_bad_n(cut, 2, MAREY_ERROR_PARSE, 2);
    parse_bad_n("\"abc\"", 4, MAREY_ERROR_PARSE, 0);
    parse_bad_n("true", 3, MAREY_ERROR_PARSE, 0);
    parse_bad_n("1e5", 2, MAREY_ERROR_PARSE, 2);
    /* Arguments. */
    assert_int_equal(mareyi_json_parse(NULL, 0, NULL, &root, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(mareyi_json_parse("1", 1, NULL, NULL, &e), MAREY_ERROR_INVALID_ARGUMENT);
    /* No error record: the result alone. */
    assert_int_equal(mareyi_json_parse("[1,]", 4, NULL, &root, NULL), MAREY_ERROR_PARSE);
    assert_int_equal(mareyi_json_parse("1e999", 5, NULL, &root, NULL), MAREY_ERROR_INVALID_DATA);
}

static void test_error_location(void **state)
{
    (void)state;
    const char *t = "{\n  \"a\": [1,\n\t2,\n  ]\n}";
    mareyi_json_options o = {.file = "loc.json"};
    mareyi_json *root = NULL;
    marey_error e;
    memset(&e, 0, sizeof e);
    assert_int_equal(mareyi_json_parse(t, strlen(t), &o, &root, &e), MAREY_ERROR_PARSE);
    assert_string_equal(e.file, "loc.json");
    assert_int_equal(e.line, 4); /* the ']' after the trailing comma */
    assert_int_equal(e.column, 3);
    assert_int_equal(e.byte_offset, (uint64_t)(strchr(t, ']') - t));
    assert_non_null(strstr(e.message, "invalid JSON"));
    char buf[256];
    marey_error_format(&e, buf, sizeof buf);
    assert_true(strncmp(buf, "loc.json:4:3: ", 14) == 0);
}

static void test_duplicate_keys(void **state)
{
    (void)state;
    /* The last one wins for lookups; both stay in the tree, in order. */
    mareyi_json *root = parse_ok("{\"a\": 1, \"b\": 2, \"a\": 3}");
    assert_true(mareyi_json_get(root, "a")->number == 3);
    assert_int_equal(mareyi_json_size(root), 3);
    assert_true(mareyi_json_at(root, 0)->number == 1);
    assert_string_equal(mareyi_json_at(root, 2)->key, "a");
    /* Keys with the same bytes up to a NUL are not the same key; "" is a key. */
    mareyi_json_free(root);
    root = parse_ok("{\"\": 5, \"a\\u0000b\": 6}");
    assert_true(mareyi_json_get(root, "")->number == 5);
    mareyi_json_free(root);
}

/* depth '[' around a 1, and as many ']'. */
static void nest(int depth, char **text_out)
{
    char *t = malloc((size_t)depth * 2 + 2);
    assert_non_null(t);
    memset(t, '[', (size_t)depth);
    t[depth] = '1';
    memset(t + depth + 1, ']', (size_t)depth);
    t[2 * depth + 1] = '\0';
    *text_out = t;
}

static void test_depth(void **state)
{
    (void)state;
    char *t;
    mareyi_json *root = NULL;
    marey_error e;
    memset(&e, 0, sizeof e);
    /* The default: 64 levels. */
    nest(64, &t);
    assert_int_equal(mareyi_json_parse(t, strlen(t), NULL, &root, &e), MAREY_OK);
    mareyi_json_free(root);
    free(t);
    nest(65, &t);
    assert_int_equal(mareyi_json_parse(t, strlen(t), NULL, &root, &e), MAREY_ERROR_LIMIT);
    assert_int_equal(e.byte_offset, 64); /* the 65th '[' */
    assert_non_null(strstr(e.message, "nested deeper than 64"));
    free(t);
    /* Objects count as arrays do. */
    const char *obj = "{\"a\": {\"b\": [{}]}}";
    mareyi_json_options o = {.max_depth = 3};
    assert_int_equal(mareyi_json_parse(obj, strlen(obj), &o, &root, &e), MAREY_ERROR_LIMIT);
    assert_int_equal(e.byte_offset, 13);
    o.max_depth = 4;
    assert_int_equal(mareyi_json_parse(obj, strlen(obj), &o, &root, &e), MAREY_OK);
    mareyi_json_free(root);
    /* A limit past the cap is the cap: a million brackets are refused, not recursed into. */
    o.max_depth = 1000000;
    nest(1000000, &t);
    assert_int_equal(mareyi_json_parse(t, strlen(t), &o, &root, &e), MAREY_ERROR_LIMIT);
    assert_int_equal(e.byte_offset, MAREYI_JSON_MAX_DEPTH_CAP);
    free(t);
    /* Unclosed deep nesting: the depth error comes first. */
    nest(100, &t);
    t[100] = '\0';
    assert_int_equal(mareyi_json_parse(t, 100, NULL, &root, &e), MAREY_ERROR_LIMIT);
    free(t);
}

/* Parses text with the counting allocator and the limit; the peak it held. */
static size_t parse_peak(const char *text, size_t limit, marey_result want)
{
    marey_test_counting_allocator c;
    marey_test_counting_init(&c, 0);
    mareyi_json_options o = {.allocator = &c.allocator, .memory_limit = limit};
    mareyi_json *root = NULL;
    marey_error e;
    memset(&e, 0, sizeof e);
    marey_result r = mareyi_json_parse(text, strlen(text), &o, &root, &e);
    if (r != want) fail_msg("limit %zu: %s, not %s (%s)", limit, marey_result_string(r),
                            marey_result_string(want), e.message);
    if (r == MAREY_ERROR_LIMIT) assert_non_null(strstr(e.message, "memory limit"));
    mareyi_json_free(root);
    assert_int_equal(c.outstanding_bytes, 0);
    assert_int_equal(c.size_mismatches, 0);
    return c.peak_bytes;
}

static void test_memory_limit(void **state)
{
    (void)state;
    /* The limit bounds the peak of what the parse holds, to the byte. */
    const char *t = "{\"name\": \"a longer string than the key\", \"v\": [1, 2.5, [true, null]], "
                    "\"deep\": {\"x\": {\"y\": \"z\"}}, \"big\": 1.2345678901234567890e-7}";
    size_t peak = parse_peak(t, 0, MAREY_OK);
    assert_true(peak > 8 * sizeof(mareyi_json));
    assert_int_equal(parse_peak(t, peak, MAREY_OK), peak);
    parse_peak(t, peak - 1, MAREY_ERROR_LIMIT);
    parse_peak(t, 1, MAREY_ERROR_LIMIT);
    /* The size limit. */
    mareyi_json_options s = {.max_size = 3};
    mareyi_json *root = NULL;
    marey_error e;
    memset(&e, 0, sizeof e);
    assert_int_equal(mareyi_json_parse("[1]", 3, &s, &root, &e), MAREY_OK);
    mareyi_json_free(root);
    assert_int_equal(mareyi_json_parse("[1] ", 4, &s, &root, &e), MAREY_ERROR_LIMIT);
}

typedef struct sweep_text {
    const char *text;
} sweep_text;

static marey_result parse_print_once(void *user, const marey_allocator *al, marey_error *err)
{
    const sweep_text *st = (const sweep_text *)user;
    mareyi_json_options o = {.allocator = al};
    mareyi_json *root = NULL;
    marey_result r = mareyi_json_parse(st->text, strlen(st->text), &o, &root, err);
    if (r) return r;
    mareyi_strbuf b;
    mareyi_strbuf_init(&b, al);
    bool ok = mareyi_json_print(root, true, &b) && mareyi_json_print(root, false, &b);
    mareyi_strbuf_free(&b);
    mareyi_json_free(root);
    return ok ? MAREY_OK : mareyi_fail(err, MAREY_ERROR_OUT_OF_MEMORY, "printing");
}

static marey_result build_once(void *user, const marey_allocator *al, marey_error *err)
{
    (void)user;
    bool ok = true;
    mareyi_json *root = mareyi_json_new_object(al);
    ok = root != NULL;
    mareyi_json *arr = mareyi_json_put_array(root, "list");
    ok = ok && arr;
    for (int k = 0; ok && k < 9; k++) {
        mareyi_json *n = mareyi_json_new_number(al, k * 0.5);
        if (!mareyi_json_append(arr, n)) {
            mareyi_json_free(n);
            ok = false;
        }
    }
    ok = ok && mareyi_json_put_string(root, "name", "sweep") && mareyi_json_put_number(root, "n", 3) &&
         mareyi_json_put_object(root, "o");
    mareyi_json *t = mareyi_json_new_bool(al, true);
    if (ok && !mareyi_json_put(root, "t", t)) ok = false, mareyi_json_free(t);
    else if (!ok) mareyi_json_free(t);
    mareyi_json_free(root);
    return ok ? MAREY_OK : mareyi_fail(err, MAREY_ERROR_OUT_OF_MEMORY, "building");
}

static void test_allocation_failures(void **state)
{
    (void)state;
    /* Every allocation of the parser (nodes, element lists, its scratch, a long number
     * copied for strtod) and of the printer fails once. */
    sweep_text st = {"{\"name\": \"\\u00e9l\\u00e9ment\", \"v\": [1, 2.5, [true, null, false]], "
                     "\"deep\": {\"x\": {\"y\": \"z\"}}, \"big\": 1.2345678901234567890e-7, "
                     "\"list\": [0,1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20]}"};
    assert_true(marey_test_alloc_sweep("parse and print", parse_print_once, &st, NULL) > 10);
    marey_test_alloc_sweep("build", build_once, NULL, NULL);
}

static char *print(const mareyi_json *v, bool indent)
{
    mareyi_strbuf b;
    mareyi_strbuf_init(&b, NULL);
    assert_true(mareyi_json_print(v, indent, &b));
    char *s = strdup(b.data);
    mareyi_strbuf_free(&b);
    return s;
}

static void test_print(void **state)
{
    (void)state;
    /* The layout: indented with tabs, arrays on one line; compact without blanks. */
    mareyi_json *root = parse_ok("{\"a\": [1, -2.5, \"x\"], \"o\": {\"t\": true, \"n\": null}, \"e\": {}, "
                                 "\"z\": [], \"f\": false}");
    char *s = print(root, true);
    assert_string_equal(s, "{\n\t\"a\":\t[1, -2.5, \"x\"],\n\t\"o\":\t{\n\t\t\"t\":\ttrue,\n\t\t\"n\":\tnull\n\t},\n"
                           "\t\"e\":\t{\n\t},\n\t\"z\":\t[],\n\t\"f\":\tfalse\n}");
    free(s);
    s = print(root, false);
    assert_string_equal(s, "{\"a\":[1,-2.5,\"x\"],\"o\":{\"t\":true,\"n\":null},\"e\":{},\"z\":[],\"f\":false}");
    free(s);
    mareyi_json_free(root);

    /* Escapes: every control character, quotes and backslashes; UTF-8 and '/' as they are. */
    root = mareyi_json_new_string(NULL, "q\" b\\ / \x01\x1f\b\f\n\r\t \xC3\xA9");
    s = print(root, false);
    assert_string_equal(s, "\"q\\\" b\\\\ / \\u0001\\u001f\\b\\f\\n\\r\\t \xC3\xA9\"");
    free(s);
    mareyi_json_free(root);
    root = parse_ok("\"a\\u0000b\"");
    s = print(root, false);
    assert_string_equal(s, "\"a\\u0000b\"");
    free(s);
    mareyi_json_free(root);

    /* Numbers: integers as integers, -0 as -0, non-finite as null (JSON has none). */
    static const struct {
        double v;
        const char *text;
    } nums[] = {{0, "0"}, {-0.0, "-0"}, {42, "42"}, {-7, "-7"}, {1e15, "1000000000000000"},
                {9007199254740991.0, "9007199254740991"}, {9007199254740992.0, "9007199254740992"}, {1e17, "1e+17"},
                {0.1, "0.1"}, {0.5, "0.5"}, {1.0 / 3, "0.3333333333333333"}, {1e300, "1e+300"},
                {INFINITY, "null"}, {NAN, "null"}};
    for (size_t k = 0; k < sizeof nums / sizeof nums[0]; k++) {
        mareyi_json *n = mareyi_json_new_number(NULL, nums[k].v);
        s = print(n, false);
        if (strcmp(s, nums[k].text)) fail_msg("%.17g printed as %s, not %s", nums[k].v, s, nums[k].text);
        free(s);
        mareyi_json_free(n);
    }
}

static void test_round_trip(void **state)
{
    (void)state;
    /* Every double prints to text that reads back as the same bits: the edges of the
     * format and a deterministic spread of random bit patterns. */
    double vals[2100];
    size_t n = 0;
    const double edges[] = {DBL_MAX, -DBL_MAX, DBL_MIN, 4.9406564584124654e-324, 2.225073858507201e-308,
                            0.1, 0.2, 0.30000000000000004, 1.0 / 3, 2.0 / 3, 123456.789, 1e21,
                            1e22, 1e23, 5e-324, -0.0, 9007199254740993.0, 0.1f, 1.17549435e-38f,
                            3.4028235e38f};
    for (size_t k = 0; k < sizeof edges / sizeof edges[0]; k++) vals[n++] = edges[k];
    uint64_t x = 0x9E3779B97F4A7C15u;
    while (n < sizeof vals / sizeof vals[0]) {
        x ^= x << 13, x ^= x >> 7, x ^= x << 17;
        double d;
        memcpy(&d, &x, sizeof d);
        if (isfinite(d)) vals[n++] = d;
    }
    mareyi_json *arr = mareyi_json_new_array(NULL);
    for (size_t k = 0; k < n; k++) assert_true(mareyi_json_append(arr, mareyi_json_new_number(NULL, vals[k])));
    char *s = print(arr, false);
    mareyi_json *back = parse_ok(s);
    assert_int_equal(mareyi_json_size(back), (int)n);
    for (size_t k = 0; k < n; k++) {
        double got = mareyi_json_at(back, k)->number;
        if (memcmp(&got, &vals[k], sizeof got) != 0)
            fail_msg("%.17g came back as %.17g", vals[k], got);
    }
    /* And the text prints the same again. */
    char *again = print(back, false);
    assert_string_equal(s, again);
    free(again);
    free(s);
    mareyi_json_free(back);
    mareyi_json_free(arr);
}

static void test_builders(void **state)
{
    (void)state;
    mareyi_json *obj = mareyi_json_new_object(NULL), *arr = mareyi_json_new_array(NULL);
    mareyi_json *n = mareyi_json_new_number(NULL, 1);
    /* Wrong containers and NULLs are refused and leave the item the caller's. */
    assert_false(mareyi_json_append(obj, n));
    assert_false(mareyi_json_put(arr, "k", n));
    assert_false(mareyi_json_append(NULL, n));
    assert_false(mareyi_json_append(arr, NULL));
    assert_false(mareyi_json_put(obj, NULL, n));
    assert_true(mareyi_json_put(obj, "k", n));
    /* An item already in an object (it has a key) cannot go in again. */
    assert_false(mareyi_json_append(arr, n));
    assert_null(mareyi_json_put_number(NULL, "x", 1));
    assert_null(mareyi_json_put_number(arr, "x", 1)); /* not an object: the new value released */
    /* A referenced string is not copied. */
    char buf[4] = "abc";
    mareyi_json *ref = mareyi_json_new_string_ref(NULL, buf);
    assert_ptr_equal(ref->string, buf);
    assert_true(mareyi_json_append(arr, ref));
    assert_true(mareyi_json_put(obj, "arr", arr));
    assert_ptr_equal(mareyi_json_get(obj, "arr"), arr);
    assert_true(mareyi_json_put_object(obj, "o") != NULL);
    assert_true(mareyi_json_is_null(mareyi_json_at(obj, 2)) == false);
    char *s = print(obj, false);
    assert_string_equal(s, "{\"k\":1,\"arr\":[\"abc\"],\"o\":{}}");
    free(s);
    mareyi_json_free(obj);
    mareyi_json_free(NULL);
    /* Readers accept NULL and the wrong kind. */
    assert_null(mareyi_json_get(NULL, "a"));
    assert_null(mareyi_json_at(NULL, 0));
    assert_int_equal(mareyi_json_size(NULL), 0);
    assert_false(mareyi_json_is_string(NULL));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rfc_examples),   cmocka_unit_test(test_strings),
        cmocka_unit_test(test_numbers),        cmocka_unit_test(test_structure),
        cmocka_unit_test(test_error_location), cmocka_unit_test(test_duplicate_keys),
        cmocka_unit_test(test_depth),          cmocka_unit_test(test_memory_limit),
        cmocka_unit_test(test_allocation_failures), cmocka_unit_test(test_print),
        cmocka_unit_test(test_round_trip),     cmocka_unit_test(test_builders),
    };
    return marey_test_run(tests, NULL, NULL);
}
