/* marey_write_file: the bytes land whole, an existing file is replaced only on success,
 * and a failure (a folder that does not exist) leaves nothing and names the path. Also the
 * skeleton JSON loader from memory: joints, parents, rest transforms, and an error with
 * the JSON path. */
#include "test_common.h"

#include "marey/asset.h"
#include "marey/formats.h"
#include "marey/io.h"

#include <dirent.h>
#include <stdlib.h>
#include <stdio.h>
#include <string.h>

static size_t read_all(const char *path, char *buf, size_t cap)
{
    FILE *f = fopen(path, "rb");
    if (!f) return (size_t)-1;
    size_t n = fread(buf, 1, cap, f);
    fclose(f);
    return n;
}

static int files_in(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) n++;
    closedir(d);
    return n;
}

static void test_write_file(void **state)
{
    (void)state;
    char dir[512], path[600], bad[640], buf[64];
    snprintf(dir, sizeof dir, "%s/write_file", marey_test_tmpdir());
    if (files_in(dir) < 0) {
        char cmd[600];
        snprintf(cmd, sizeof cmd, "mkdir -p '%s'", dir);
        assert_int_equal(system(cmd), 0);
    }
    snprintf(path, sizeof path, "%s/out.bin", dir);
    marey_error err = {0};
    assert_int_equal(marey_write_file(path, "first", 5, &err), MAREY_OK);
    assert_int_equal(marey_write_file(path, "second!", 7, &err), MAREY_OK);
    size_t n = read_all(path, buf, sizeof buf);
    assert_int_equal(n, 7);
    assert_memory_equal(buf, "second!", 7);
    assert_int_equal(files_in(dir), 1); /* no temporary file left beside it */

    snprintf(bad, sizeof bad, "%s/no/such/folder/out.bin", dir);
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_write_file(bad, "x", 1, &err), MAREY_ERROR_IO);
    assert_non_null(strstr(err.file, "no/such/folder/out.bin"));
    assert_int_equal(files_in(dir), 1);
    assert_int_equal(marey_write_file(NULL, "x", 1, &err), MAREY_ERROR_INVALID_ARGUMENT);
}

static void test_skeleton_json_memory(void **state)
{
    (void)state;
    static const char good[] = "{\"joints\": [{\"name\": \"hip\", \"translation\": [0, 1, 0]},"
                               "{\"name\": \"knee\", \"parent\": \"hip\", \"translation\": [0, -0.5, 0]}]}";
    marey_asset *a = NULL;
    marey_error err = {0};
    assert_int_equal(marey_skeleton_json_load_memory(good, sizeof good - 1, "s.json", NULL, &a, &err),
                     MAREY_OK);
    assert_int_equal(a->skeleton.joint_count, 2);
    assert_int_equal(a->skeleton.parents[0], -1);
    assert_int_equal(a->skeleton.parents[1], 0);
    assert_string_equal(a->skeleton.names[1], "knee");
    assert_near(a->skeleton.rest[1].translation.y, -0.5, 0);
    assert_near(a->skeleton.rest[1].rotation.w, 1, 0);
    marey_asset_free(a);

    static const char bad[] = "{\"joints\": [{\"name\": \"hip\"}, {\"name\": \"knee\", \"parent\": \"ankle\"}]}";
    a = NULL;
    assert_int_not_equal(marey_skeleton_json_load_memory(bad, sizeof bad - 1, "s.json", NULL, &a, &err),
                         MAREY_OK);
    assert_null(a);
    assert_string_equal(err.file, "s.json");
    assert_non_null(strstr(err.path, "joints[1].parent"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_write_file),
        cmocka_unit_test(test_skeleton_json_memory),
    };
    return marey_test_run(tests, NULL, NULL);
}
