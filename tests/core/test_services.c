/* The shared services (src/core/strbuf.h, src/io/services.h): text positions, JSON
 * errors with line, column and path, the typed getters, atomic output that never leaves
 * a temporary file, whole-file reading with its size limit, the growable buffer. */
#include "test_common.h"

#include "alloc_sweep.h"
#include "services.h"
#include "strbuf.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* ---- text positions --------------------------------------------------------------------------- */

static void test_line_column(void **state)
{
    (void)state;
    const char *t = "ab\ncd\r\n\nx";
    size_t n = strlen(t);
    uint32_t l, c;
    mareyi_line_column(t, n, 0, &l, &c);
    assert_int_equal(l, 1), assert_int_equal(c, 1);
    mareyi_line_column(t, n, 2, &l, &c); /* the '\n' itself is on line 1 */
    assert_int_equal(l, 1), assert_int_equal(c, 3);
    mareyi_line_column(t, n, 3, &l, &c);
    assert_int_equal(l, 2), assert_int_equal(c, 1);
    mareyi_line_column(t, n, 5, &l, &c); /* '\r' is a column of line 2 */
    assert_int_equal(l, 2), assert_int_equal(c, 3);
    mareyi_line_column(t, n, 8, &l, &c);
    assert_int_equal(l, 4), assert_int_equal(c, 1);
    mareyi_line_column(t, n, 1000, &l, &c); /* clamped to the end */
    assert_int_equal(l, 4), assert_int_equal(c, 2);
}

/* ---- JSON ------------------------------------------------------------------------------------ */

static void test_json_syntax_error_location(void **state)
{
    (void)state;
    const char *t = "{\"a\": [1, 2],\n  \"b\": [3 4]}";
    mareyi_json_options o = {.file = "x.json"};
    mareyi_json *root = (mareyi_json *)1;
    marey_error e = {0};
    assert_int_equal(mareyi_json_parse(t, strlen(t), &o, &root, &e), MAREY_ERROR_PARSE);
    assert_null(root);
    assert_string_equal(e.file, "x.json");
    assert_int_equal(e.line, 2);
    /* The parser stops at the unexpected '4' (column 11, byte 24). */
    assert_true(e.column >= 10 && e.column <= 12);
    assert_true(e.byte_offset >= 23 && e.byte_offset <= 25);
    assert_non_null(strstr(e.message, "invalid JSON"));
    char buf[512];
    marey_error_format(&e, buf, sizeof buf);
    assert_true(strncmp(buf, "x.json:2:", 9) == 0);
    /* Text need not be NUL-terminated: only `size` bytes are read. */
    char unterminated[4] = {'[', '1', ']', 'X'};
    assert_int_equal(mareyi_json_parse(unterminated, 3, NULL, &root, &e), MAREY_OK);
    assert_int_equal(mareyi_json_size(root), 1);
    mareyi_json_free(root);
    assert_int_equal(mareyi_json_parse(NULL, 0, NULL, &root, &e), MAREY_ERROR_INVALID_ARGUMENT);
}

static void test_json_limits(void **state)
{
    (void)state;
    mareyi_json *root = NULL;
    marey_error e = {0};
    /* Depth: 5 nested arrays pass a limit of 5, not 4; the error is at the 5th '['. */
    const char *deep = "[[[[[1]]]]]";
    mareyi_json_options o = {.file = "d.json", .max_depth = 5};
    assert_int_equal(mareyi_json_parse(deep, strlen(deep), &o, &root, &e), MAREY_OK);
    mareyi_json_free(root);
    o.max_depth = 4;
    assert_int_equal(mareyi_json_parse(deep, strlen(deep), &o, &root, &e), MAREY_ERROR_LIMIT);
    assert_null(root);
    assert_int_equal(e.line, 1);
    assert_int_equal(e.column, 5);
    /* Brackets inside strings do not count. */
    const char *str = "[\"[[[[[[[\"]";
    assert_int_equal(mareyi_json_parse(str, strlen(str), &o, &root, &e), MAREY_OK);
    mareyi_json_free(root);
    /* Size. */
    mareyi_json_options s = {.max_size = 4};
    assert_int_equal(mareyi_json_parse("[1, 2]", 6, &s, &root, &e), MAREY_ERROR_LIMIT);
    /* Memory: 3 values need 3 nodes. */
    /* Memory: 3 values need 3 nodes, and more (the array's element list, the parser's
     * scratch); what the limit allows is tested byte by byte in tests/io/test_json.c. */
    mareyi_json_options m = {.memory_limit = 3 * sizeof(mareyi_json)};
    assert_int_equal(mareyi_json_parse("[1, 2]", 6, &m, &root, &e), MAREY_ERROR_LIMIT);
    assert_non_null(strstr(e.message, "memory limit"));
    m.memory_limit = 4096;
    assert_int_equal(mareyi_json_parse("[1, 2]", 6, &m, &root, &e), MAREY_OK);
    mareyi_json_free(root);
}

static void test_json_paths(void **state)
{
    (void)state;
    char p[MAREY_ERROR_PATH_MAX];
    mareyi_json_path_key(p, sizeof p, NULL, "meshes");
    assert_string_equal(p, "meshes");
    mareyi_json_path_index(p, sizeof p, p, 2);
    mareyi_json_path_key(p, sizeof p, p, "primitives");
    mareyi_json_path_index(p, sizeof p, p, 0);
    assert_string_equal(p, "meshes[2].primitives[0]");
    mareyi_json_path_index(p, sizeof p, "", 7);
    assert_string_equal(p, "[7]");
    char small[8];
    mareyi_json_path_key(small, sizeof small, "abcdef", "ghij"); /* truncated, terminated */
    assert_string_equal(small, "abcdef.");
}

static void test_json_getters(void **state)
{
    (void)state;
    const char *t = "{\"n\": 2.5, \"i\": 7, \"big\": 1e39, \"s\": \"x\", \"v\": [1, \"y\", 3],"
                    " \"b\": true, \"nul\": null}";
    mareyi_json *root = NULL;
    marey_error e = {0};
    assert_int_equal(mareyi_json_parse(t, strlen(t), NULL, &root, &e), MAREY_OK);
    mareyi_json_ctx c = {"g.json", &e};
    const char *base = "meshes[2]";
    double d = -1;
    assert_int_equal(mareyi_json_number(&c, root, "n", base, true, &d), MAREY_OK);
    assert_true(d == 2.5);
    /* Optional and absent (or null): the default stays. */
    d = -1;
    assert_int_equal(mareyi_json_number(&c, root, "absent", base, false, &d), MAREY_OK);
    assert_int_equal(mareyi_json_number(&c, root, "nul", base, false, &d), MAREY_OK);
    assert_true(d == -1);
    /* Required and absent: the path names the member. */
    assert_int_equal(mareyi_json_number(&c, root, "absent", base, true, &d), MAREY_ERROR_INVALID_DATA);
    assert_string_equal(e.path, "meshes[2].absent");
    assert_string_equal(e.file, "g.json");
    assert_non_null(strstr(e.message, "missing"));
    assert_int_equal(mareyi_json_number(&c, root, "s", base, true, &d), MAREY_ERROR_INVALID_DATA);
    assert_string_equal(e.path, "meshes[2].s");
    /* The parser refuses 1e999; a built tree may still hold an infinity. */
    assert_non_null(mareyi_json_put_number(root, "inf", INFINITY));
    assert_int_equal(mareyi_json_number(&c, root, "inf", base, true, &d), MAREY_ERROR_INVALID_DATA);
    float f = 0;
    assert_int_equal(mareyi_json_float(&c, root, "big", base, true, &f), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "does not fit a float"));
    int64_t i = 0;
    assert_int_equal(mareyi_json_int(&c, root, "i", base, true, 0, 10, &i), MAREY_OK);
    assert_int_equal(i, 7);
    assert_int_equal(mareyi_json_int(&c, root, "i", base, true, 0, 6, &i), MAREY_ERROR_INVALID_DATA);
    assert_int_equal(mareyi_json_int(&c, root, "n", base, true, 0, 6, &i), MAREY_ERROR_INVALID_DATA);
    assert_int_equal(mareyi_json_int(&c, root, "big", base, true, INT64_MIN, INT64_MAX, &i),
                     MAREY_ERROR_INVALID_DATA);
    const char *s = NULL;
    assert_int_equal(mareyi_json_string(&c, root, "s", base, true, &s), MAREY_OK);
    assert_string_equal(s, "x");
    bool b = false;
    assert_int_equal(mareyi_json_bool(&c, root, "b", base, true, &b), MAREY_OK);
    assert_true(b);
    const mareyi_json *arr = NULL;
    uint32_t count = 0;
    assert_int_equal(mareyi_json_array(&c, root, "v", base, true, &arr, &count), MAREY_OK);
    assert_int_equal(count, 3);
    /* An element's error names the element. */
    float v[3];
    assert_int_equal(mareyi_json_floats(&c, root, "v", base, true, v, 3), MAREY_ERROR_INVALID_DATA);
    assert_string_equal(e.path, "meshes[2].v[1]");
    assert_int_equal(mareyi_json_floats(&c, root, "v", base, true, v, 2), MAREY_ERROR_INVALID_DATA);
    assert_string_equal(e.path, "meshes[2].v");
    /* key NULL: the value itself. */
    assert_int_equal(mareyi_json_number(&c, mareyi_json_at(arr, 0), NULL, "v[0]", true, &d),
                     MAREY_OK);
    assert_true(d == 1);
    /* A NULL error record is accepted. */
    mareyi_json_ctx quiet = {NULL, NULL};
    assert_int_equal(mareyi_json_string(&quiet, root, "n", "", true, &s), MAREY_ERROR_INVALID_DATA);
    mareyi_json_free(root);
}

/* ---- files ------------------------------------------------------------------------------------ */

/* How many entries of `dir` contain ".tmp." (leftover temporary files). */
static int temp_files_in(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strstr(e->d_name, ".tmp.")) n++;
    closedir(d);
    return n;
}

static void test_atomic_write(void **state)
{
    (void)state;
    char dir[1100], path[1200];
    snprintf(dir, sizeof dir, "%s/atomic", marey_test_tmpdir());
    mkdir(dir, 0755);
    snprintf(path, sizeof path, "%s/out.txt", dir);
    marey_error e = {0};
    assert_int_equal(mareyi_file_write_atomic(path, NULL, "hello", 5, &e), MAREY_OK);
    marey_buffer b;
    assert_int_equal(mareyi_file_read(path, NULL, 0, &b, &e), MAREY_OK);
    assert_int_equal(b.size, 5);
    assert_string_equal((const char *)b.data, "hello"); /* NUL-terminated */
    marey_buffer_free(&b);
    assert_null(b.data);
    /* The target in a missing folder: an I/O error naming the path and the reason. */
    char missing[1300];
    snprintf(missing, sizeof missing, "%s/no/such/dir/out.txt", dir);
    assert_int_equal(mareyi_file_write_atomic(missing, NULL, "x", 1, &e), MAREY_ERROR_IO);
    assert_string_equal(e.file, missing);
    assert_non_null(strstr(e.message, strerror(ENOENT)));
    /* The target is a folder: the temporary file is written, the rename fails, and the
     * temporary file is removed. */
    char sub[1300];
    snprintf(sub, sizeof sub, "%s/a_folder", dir);
    mkdir(sub, 0755);
    assert_int_equal(mareyi_file_write_atomic(sub, NULL, "x", 1, &e), MAREY_ERROR_IO);
    assert_non_null(strstr(e.message, "rename"));
    assert_int_equal(temp_files_in(dir), 0);
    /* A failing run never replaces the existing file. */
    assert_int_equal(mareyi_file_read(path, NULL, 0, &b, &e), MAREY_OK);
    assert_string_equal((const char *)b.data, "hello");
    marey_buffer_free(&b);
    rmdir(sub);
}

static void test_atomic_stream(void **state)
{
    (void)state;
    char dir[1100], path[1200];
    snprintf(dir, sizeof dir, "%s/atomic_stream", marey_test_tmpdir());
    mkdir(dir, 0755);
    snprintf(path, sizeof path, "%s/s.txt", dir);
    remove(path);
    marey_test_counting_allocator c;
    marey_test_counting_init(&c, 0);
    mareyi_atomic_file af;
    marey_error e = {0};
    /* Abort: nothing is left, the target never appears, nothing leaks. */
    assert_int_equal(mareyi_atomic_open(&af, path, &c.allocator, &e), MAREY_OK);
    fputs("partial", af.file);
    assert_int_equal(temp_files_in(dir), 1);
    mareyi_atomic_abort(&af);
    assert_int_equal(temp_files_in(dir), 0);
    assert_int_equal(access(path, F_OK), -1);
    mareyi_atomic_abort(&af); /* twice is harmless */
    /* Commit: the content appears under the target name only then. */
    assert_int_equal(mareyi_atomic_open(&af, path, &c.allocator, &e), MAREY_OK);
    fputs("whole", af.file);
    assert_int_equal(access(path, F_OK), -1);
    assert_int_equal(mareyi_atomic_commit(&af, &e), MAREY_OK);
    assert_int_equal(temp_files_in(dir), 0);
    assert_int_equal(c.outstanding_bytes, 0);
    assert_int_equal(c.size_mismatches, 0);
    marey_buffer b;
    assert_int_equal(mareyi_file_read(path, NULL, 0, &b, &e), MAREY_OK);
    assert_string_equal((const char *)b.data, "whole");
    marey_buffer_free(&b);
    /* Out of memory for the names: a clean error, nothing created. */
    marey_test_counting_init(&c, 1);
    assert_int_equal(mareyi_atomic_open(&af, path, &c.allocator, &e), MAREY_ERROR_OUT_OF_MEMORY);
    assert_int_equal(temp_files_in(dir), 0);
    remove(path);
}

static void test_file_read_limits(void **state)
{
    (void)state;
    char path[1200];
    snprintf(path, sizeof path, "%s/ten.txt", marey_test_tmpdir());
    marey_error e = {0};
    assert_int_equal(mareyi_file_write_atomic(path, NULL, "0123456789", 10, &e), MAREY_OK);
    marey_buffer b;
    /* Exactly at the limit is allowed; one byte over is not. */
    assert_int_equal(mareyi_file_read(path, NULL, 10, &b, &e), MAREY_OK);
    assert_int_equal(b.size, 10);
    marey_buffer_free(&b);
    assert_int_equal(mareyi_file_read(path, NULL, 9, &b, &e), MAREY_ERROR_LIMIT);
    assert_null(b.data);
    assert_string_equal(e.file, path);
    /* A missing file: the file and the system's reason. */
    assert_int_equal(mareyi_file_read("/nonexistent/x", NULL, 0, &b, &e), MAREY_ERROR_IO);
    assert_string_equal(e.file, "/nonexistent/x");
    assert_non_null(strstr(e.message, strerror(ENOENT)));
    /* A folder is not a file. */
    assert_int_equal(mareyi_file_read(marey_test_tmpdir(), NULL, 0, &b, &e), MAREY_ERROR_IO);
    /* The allocator is used, with the size it was given back on release. */
    marey_test_counting_allocator c;
    marey_test_counting_init(&c, 0);
    assert_int_equal(mareyi_file_read(path, &c.allocator, 0, &b, &e), MAREY_OK);
    assert_true(c.outstanding_bytes > 0);
    marey_buffer_free(&b);
    assert_int_equal(c.outstanding_bytes, 0);
    assert_int_equal(c.size_mismatches, 0);
    marey_test_counting_init(&c, 1);
    assert_int_equal(mareyi_file_read(path, &c.allocator, 0, &b, &e), MAREY_ERROR_OUT_OF_MEMORY);
    assert_int_equal(c.outstanding_bytes, 0);
    remove(path);
}

/* ---- strbuf and arenas -------------------------------------------------------------------------- */

static void test_strbuf(void **state)
{
    (void)state;
    marey_test_counting_allocator c;
    marey_test_counting_init(&c, 0);
    mareyi_strbuf b;
    mareyi_strbuf_init(&b, &c.allocator);
    assert_int_equal(c.count, 0); /* nothing until the first append */
    for (int i = 0; i < 100; i++) mareyi_strbuf_printf(&b, "%d,", i);
    char big[600];
    memset(big, 'x', sizeof big - 1);
    big[sizeof big - 1] = '\0';
    mareyi_strbuf_printf(&b, "%s", big); /* longer than the free space */
    mareyi_strbuf_putc(&b, '!');
    assert_false(b.failed);
    assert_int_equal(b.size, 290 + 599 + 1);
    assert_true(strncmp(b.data, "0,1,2,", 6) == 0);
    assert_int_equal(b.data[b.size - 1], '!');
    assert_int_equal(b.data[b.size], '\0');
    marey_buffer out;
    assert_true(mareyi_strbuf_take(&b, &out));
    assert_null(b.data);
    assert_int_equal(out.size, 890);
    marey_buffer_free(&out);
    assert_int_equal(c.outstanding_bytes, 0);
    assert_int_equal(c.size_mismatches, 0);
    /* An empty buffer still hands out "". */
    assert_true(mareyi_strbuf_take(&b, &out));
    assert_string_equal((const char *)out.data, "");
    marey_buffer_free(&out);
    /* A failure is sticky and take reports it (and releases). */
    marey_test_counting_init(&c, 2);
    mareyi_strbuf_init(&b, &c.allocator);
    assert_true(mareyi_strbuf_puts(&b, "short"));
    assert_false(mareyi_strbuf_append(&b, big, sizeof big - 1));
    assert_true(b.failed);
    assert_false(mareyi_strbuf_puts(&b, "more"));
    assert_false(mareyi_strbuf_take(&b, &out));
    assert_null(out.data);
    assert_int_equal(c.outstanding_bytes, 0);
    /* reset keeps the memory and clears the failure. */
    mareyi_strbuf_init(&b, NULL);
    mareyi_strbuf_puts(&b, "abc");
    mareyi_strbuf_reset(&b);
    assert_int_equal(b.size, 0);
    assert_string_equal(b.data, "");
    mareyi_strbuf_free(&b);
}

static void test_arena_failure_reason(void **state)
{
    (void)state;
    marey_arena a;
    marey_arena_init(&a, NULL, 1024);
    assert_null(marey_arena_alloc(&a, 4096));
    assert_int_equal(mareyi_arena_failure(&a), MAREY_ERROR_LIMIT);
    marey_arena_reset(&a);
    marey_test_counting_allocator c;
    marey_test_counting_init(&c, 1);
    marey_arena_init(&a, &c.allocator, 0);
    assert_null(marey_arena_alloc(&a, 16));
    assert_int_equal(mareyi_arena_failure(&a), MAREY_ERROR_OUT_OF_MEMORY);
    marey_arena_reset(&a);
    marey_buffer_free(NULL); /* accepted */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_line_column),
        cmocka_unit_test(test_json_syntax_error_location),
        cmocka_unit_test(test_json_limits),
        cmocka_unit_test(test_json_paths),
        cmocka_unit_test(test_json_getters),
        cmocka_unit_test(test_atomic_write),
        cmocka_unit_test(test_atomic_stream),
        cmocka_unit_test(test_file_read_limits),
        cmocka_unit_test(test_strbuf),
        cmocka_unit_test(test_arena_failure_reason),
    };
    return marey_test_run(tests, NULL, NULL);
}
