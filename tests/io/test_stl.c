/* STL reading: binary and ASCII files made here, their triangles and normals against the
 * values written, and every malformed input named with its line or byte. */
#include "test_common.h"
#include "alloc_sweep.h"

#include "marey/stl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A binary STL of `n` triangles: 9 corner floats each (`xyz`), file normals `fn` (3 each,
 * or NULL for zeros), header `header` (or NULL). The caller frees it. */
static uint8_t *binary_stl(uint32_t n, const float *xyz, const float *fn, const char *header, size_t *size)
{
    *size = 84 + 50 * (size_t)n;
    uint8_t *b = (uint8_t *)calloc(1, *size);
    assert_non_null(b);
    if (header) memcpy(b, header, strlen(header));
    b[80] = (uint8_t)n, b[81] = (uint8_t)(n >> 8), b[82] = (uint8_t)(n >> 16), b[83] = (uint8_t)(n >> 24);
    for (uint32_t t = 0; t < n; t++) {
        uint8_t *rec = b + 84 + 50 * (size_t)t;
        float v[12] = {0};
        if (fn) memcpy(v, fn + 3 * t, 12);
        memcpy(v + 3, xyz + 9 * t, 36);
        for (int k = 0; k < 12; k++) { /* little-endian, whatever the host */
            uint32_t u;
            memcpy(&u, &v[k], 4);
            for (int i = 0; i < 4; i++) rec[4 * k + i] = (uint8_t)(u >> (8 * i));
        }
    }
    return b;
}

/* Two triangles of a unit square in z = 0, counter-clockwise seen from +z; the file
 * normals are deliberately wrong (−z and zero): the winding decides. */
static const float square[18] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 0, 1, 0};
static const float wrong_normals[6] = {0, 0, -1, 0, 0, 0};

static void test_binary(void **state)
{
    (void)state;
    size_t size;
    uint8_t *b = binary_stl(2, square, wrong_normals, "made by a test", &size);
    marey_asset *a = NULL;
    marey_stl_info info;
    marey_error err = {0};
    assert_int_equal(marey_stl_load_memory(b, size, "meshes/square.stl", NULL, &a, &info, &err), MAREY_OK);
    assert_true(info.binary);
    assert_int_equal(info.triangle_count, 2);
    assert_int_equal(info.degenerate_count, 0);
    assert_int_equal(a->format, MAREY_FORMAT_STL);
    assert_int_equal(a->node_count, 1);
    assert_string_equal(a->nodes[0].name, "square"); /* the file's base name */
    assert_int_equal(a->nodes[0].mesh, 0);
    const marey_primitive *p = &a->meshes[0].primitives[0];
    assert_int_equal(p->mode, MAREY_PRIMITIVE_TRIANGLES);
    assert_int_equal(p->vertex_count, 6);
    assert_null(p->indices);
    assert_int_equal(p->material, -1);
    for (int i = 0; i < 18; i++) assert_true(p->positions[i] == square[i]); /* floats as written */
    for (int v = 0; v < 6; v++) {
        assert_true(p->normals[3 * v] == 0 && p->normals[3 * v + 1] == 0);
        assert_true(p->normals[3 * v + 2] == 1); /* from the winding, exactly */
    }
    marey_asset_free(a);
    free(b);
}

/* A binary header may begin with "solid": the size decides. */
static void test_binary_header_says_solid(void **state)
{
    (void)state;
    size_t size;
    uint8_t *b = binary_stl(2, square, NULL, "solid but binary", &size);
    marey_asset *a = NULL;
    marey_stl_info info;
    assert_int_equal(marey_stl_load_memory(b, size, "x.stl", NULL, &a, &info, NULL), MAREY_OK);
    assert_true(info.binary);
    assert_int_equal(a->meshes[0].primitives[0].vertex_count, 6);
    marey_asset_free(a);
    free(b);
}

static const char ascii[] =
    "solid  Part 1 \n"
    "  facet normal 0 0 0\n"
    "    outer loop\n"
    "      vertex 0 0 0\n"
    "      vertex 1 0 0\n"
    "      vertex 0 0 1\n"
    "    endloop\n"
    "  endfacet\n"
    "endsolid Part 1\n"
    "SOLID second\n"
    "FACET NORMAL 0 1 0 OUTER LOOP VERTEX 0 0 0 VERTEX 1e0 0 0 VERTEX 2 0 0 ENDLOOP ENDFACET\n"
    "endsolid\n";

static void test_ascii(void **state)
{
    (void)state;
    marey_asset *a = NULL;
    marey_stl_info info;
    marey_error err = {0};
    assert_int_equal(marey_stl_load_memory(ascii, strlen(ascii), "p.stl", NULL, &a, &info, &err), MAREY_OK);
    assert_false(info.binary);
    assert_int_equal(info.triangle_count, 2); /* both solids, one mesh */
    assert_int_equal(info.degenerate_count, 1);
    assert_string_equal(a->nodes[0].name, "Part 1");
    const marey_primitive *p = &a->meshes[0].primitives[0];
    assert_int_equal(p->vertex_count, 6);
    /* (1,0,0) × (0,0,1) = (0,−1,0): counter-clockwise seen from −y. */
    assert_true(p->normals[0] == 0 && p->normals[1] == -1 && p->normals[2] == 0);
    /* The second triangle is a line (zero area): its file normal (0,1,0) is used. */
    assert_true(p->normals[9] == 0 && p->normals[10] == 1 && p->normals[11] == 0);
    assert_true(p->positions[12] == 1);
    marey_asset_free(a);
}

/* Zero area and a zero file normal: +Z, counted. */
static void test_degenerate_normal(void **state)
{
    (void)state;
    const float point[9] = {1, 2, 3, 1, 2, 3, 1, 2, 3};
    size_t size;
    uint8_t *b = binary_stl(1, point, NULL, NULL, &size);
    marey_asset *a = NULL;
    marey_stl_info info;
    assert_int_equal(marey_stl_load_memory(b, size, "x.stl", NULL, &a, &info, NULL), MAREY_OK);
    assert_int_equal(info.degenerate_count, 1);
    const float *n = a->meshes[0].primitives[0].normals;
    assert_true(n[0] == 0 && n[1] == 0 && n[2] == 1);
    marey_asset_free(a);
    free(b);
}

/* Corners of opposite sign near FLT_MAX: their differences exceed FLT_MAX, so they must be
 * taken in double, or the normal comes out NaN. The triangle lies in the plane x = 0, so its
 * normal is exactly ±x; 1e-6 is a few float ulps of a unit component. */
static void test_normal_near_flt_max(void **state)
{
    (void)state;
    const float big[9] = {0, 2.5e38f, 0, 0, -1.7e38f, -1.7e38f, 0, 0, 1};
    size_t size;
    uint8_t *b = binary_stl(1, big, NULL, NULL, &size);
    marey_asset *a = NULL;
    marey_stl_info info;
    assert_int_equal(marey_stl_load_memory(b, size, "x.stl", NULL, &a, &info, NULL), MAREY_OK);
    assert_int_equal(info.degenerate_count, 0);
    const float *n = a->meshes[0].primitives[0].normals;
    for (int c = 0; c < 3; c++) {
        assert_true(fabsf(fabsf(n[3 * c]) - 1) < 1e-6f);
        assert_true(fabsf(n[3 * c + 1]) < 1e-6f && fabsf(n[3 * c + 2]) < 1e-6f);
    }
    marey_asset_free(a);
    free(b);
}

static void test_empty(void **state)
{
    (void)state;
    size_t size;
    uint8_t *b = binary_stl(0, NULL, NULL, NULL, &size);
    marey_asset *a = NULL;
    assert_int_equal(marey_stl_load_memory(b, size, "empty.stl", NULL, &a, NULL, NULL), MAREY_OK);
    assert_int_equal(a->node_count, 1);
    assert_int_equal(a->nodes[0].mesh, -1);
    assert_int_equal(a->mesh_count, 0);
    marey_asset_free(a);
    free(b);
    const char *text = "solid nothing\nendsolid nothing\n";
    assert_int_equal(marey_stl_load_memory(text, strlen(text), "e.stl", NULL, &a, NULL, NULL), MAREY_OK);
    assert_int_equal(a->mesh_count, 0);
    assert_string_equal(a->nodes[0].name, "nothing");
    marey_asset_free(a);
}

static void expect_error(const char *text, size_t size, marey_result want, uint32_t line, const char *needle)
{
    marey_asset *a = (marey_asset *)1;
    marey_error err = {0};
    marey_result r = marey_stl_load_memory(text, size, "bad.stl", NULL, &a, NULL, &err);
    if (r != want) fail_msg("'%.40s...': %s, not %s (%s)", text, marey_result_string(r), marey_result_string(want),
                            err.message);
    assert_null(a);
    assert_string_equal(err.file, "bad.stl");
    if (line) assert_int_equal(err.line, line);
    if (!strstr(err.message, needle)) fail_msg("'%s' does not say '%s'", err.message, needle);
}

static void test_errors(void **state)
{
    (void)state;
#define E(text, want, line, needle) expect_error(text, sizeof text - 1, want, line, needle)
    E("", MAREY_ERROR_PARSE, 0, "too short");
    E("solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n endloop\n", MAREY_ERROR_PARSE, 6,
      "2 vertices");
    E("solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n vertex 1 1 0\n vertex 2 2 2\n",
      MAREY_ERROR_PARSE, 7, "more than 3");
    E("solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 zero 0\n", MAREY_ERROR_PARSE, 5,
      "'zero' in a vertex");
    E("solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 nan 0\n", MAREY_ERROR_PARSE, 5,
      "finite");
    E("solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 1e39 0\n", MAREY_ERROR_PARSE, 5,
      "finite");
    E("solid x\n facet normal 0 0 1\n", MAREY_ERROR_PARSE, 3, "'outer'");
    E("solid x\n facet normal 0 0 1\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n vertex 1 1 0\n endloop\n",
      MAREY_ERROR_PARSE, 8, "'endfacet'");
    E("solid x\n face\n", MAREY_ERROR_PARSE, 2, "'facet' or 'endsolid'");
    E("solid x\nendsolid x\nextra\n", MAREY_ERROR_PARSE, 3, "'solid'");
#undef E
    /* Binary: a size the count does not explain. */
    size_t size;
    uint8_t *b = binary_stl(2, square, NULL, NULL, &size);
    expect_error((const char *)b, size - 1, MAREY_ERROR_PARSE, 0, "a binary STL of 2 triangles has 184 bytes");
    /* A non-finite coordinate, named by its byte. */
    float bad[18];
    memcpy(bad, square, sizeof bad);
    bad[13] = INFINITY;
    free(b);
    b = binary_stl(2, bad, NULL, NULL, &size);
    marey_asset *a = NULL;
    marey_error err = {0};
    assert_int_equal(marey_stl_load_memory(b, size, "bad.stl", NULL, &a, NULL, &err), MAREY_ERROR_PARSE);
    assert_non_null(strstr(err.message, "triangle 1: vertex 1"));
    assert_int_equal(err.byte_offset, 84 + 50 + 12 + 4 * 4);
    free(b);
}

/* The memory limit holds the triangles (each costs 72 bytes in the asset). */
static void test_memory_limit(void **state)
{
    (void)state;
    enum { N = 2000 };
    float *xyz = (float *)calloc(9 * N, sizeof(float));
    assert_non_null(xyz);
    for (int t = 0; t < N; t++) xyz[9 * t + 3] = 1, xyz[9 * t + 7] = 1;
    size_t size;
    uint8_t *b = binary_stl(N, xyz, NULL, NULL, &size);
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.memory_limit = 64 * 1024; /* below the 144 kB the positions and normals need */
    marey_asset *a = NULL;
    marey_error err = {0};
    assert_int_equal(marey_stl_load_memory(b, size, "big.stl", &o, &a, NULL, &err), MAREY_ERROR_LIMIT);
    assert_null(a);
    o.memory_limit = 0;
    assert_int_equal(marey_stl_load_memory(b, size, "big.stl", &o, &a, NULL, &err), MAREY_OK);
    assert_int_equal(a->meshes[0].primitives[0].vertex_count, 3 * N);
    marey_asset_free(a);
    free(b);
    free(xyz);
}

static marey_result sweep_ascii(void *user, const marey_allocator *al, marey_error *err)
{
    (void)user;
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.allocator = *al;
    marey_asset *a = NULL;
    marey_result r = marey_stl_load_memory(ascii, strlen(ascii), "p.stl", &o, &a, NULL, err);
    marey_asset_free(a);
    return r;
}

static void test_allocation_failures(void **state)
{
    (void)state;
    marey_test_alloc_sweep("stl ascii", sweep_ascii, NULL, NULL);
}

static void test_file(void **state)
{
    (void)state;
    char path[1024];
    snprintf(path, sizeof path, "%s/sq.stl", marey_test_tmpdir());
    size_t size;
    uint8_t *b = binary_stl(2, square, NULL, NULL, &size);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(b, 1, size, f), size);
    fclose(f);
    free(b);
    marey_asset *a = NULL;
    assert_int_equal(marey_stl_load_file(path, NULL, &a, NULL, NULL), MAREY_OK);
    assert_int_equal(a->meshes[0].primitives[0].vertex_count, 6);
    marey_asset_free(a);
    marey_error err = {0};
    snprintf(path, sizeof path, "%s/absent.stl", marey_test_tmpdir());
    assert_int_not_equal(marey_stl_load_file(path, NULL, &a, NULL, &err), MAREY_OK);
    assert_null(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_binary),
        cmocka_unit_test(test_binary_header_says_solid),
        cmocka_unit_test(test_ascii),
        cmocka_unit_test(test_degenerate_normal),
        cmocka_unit_test(test_normal_near_flt_max),
        cmocka_unit_test(test_empty),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_memory_limit),
        cmocka_unit_test(test_allocation_failures),
        cmocka_unit_test(test_file),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
