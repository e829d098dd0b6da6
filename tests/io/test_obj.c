/* OBJ reader and writer: every face form, relative indices, triangulation (fan and ear
 * clipping), the vertex order, malformed inputs with their line numbers, and round trips,
 * on texts written here. */
#include "test_common.h"

#include "marey/io.h"
#include "marey/obj.h"

#include <stdlib.h>
#include <string.h>

static marey_asset *load_ok(const char *text, marey_obj_info *info)
{
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.quiet = true;
    marey_asset *a = NULL;
    marey_error err;
    marey_result r = marey_obj_load_memory(text, strlen(text), "t.obj", &o, &a, info, &err);
    if (r != MAREY_OK) {
        char buf[1024];
        fail_msg("load failed: %s", marey_error_format(&err, buf, sizeof buf));
    }
    assert_non_null(a);
    return a;
}

/* Loads text that must fail; returns the formatted error. */
static const char *load_fail(const char *text, marey_result want, uint32_t line)
{
    static char buf[1024];
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.quiet = true;
    marey_asset *a = NULL;
    marey_error err;
    marey_result r = marey_obj_load_memory(text, strlen(text), "bad.obj", &o, &a, NULL, &err);
    marey_error_format(&err, buf, sizeof buf);
    if (r != want) fail_msg("result %d (%s), wanted %d", (int)r, buf, (int)want);
    assert_null(a);
    assert_string_equal(err.file, "bad.obj");
    if (err.line != line) fail_msg("line %u, wanted %u: %s", err.line, line, buf);
    return buf;
}

static const marey_primitive *prim0(const marey_asset *a)
{
    assert_int_equal(a->mesh_count, 1);
    assert_int_equal(a->meshes[0].primitive_count, 1);
    return &a->meshes[0].primitives[0];
}

static void test_positions_only(void **state)
{
    (void)state;
    marey_obj_info info;
    marey_asset *a = load_ok("# a triangle\r\no tri\r\nv 0 0 0\r\nv 1 0 0\r\nv 0 1 0 1\r\n"
                             "f 1 2 3\r\n",
                             &info);
    const marey_primitive *p = prim0(a);
    assert_int_equal(a->format, MAREY_FORMAT_OBJ);
    assert_string_equal(a->nodes[0].name, "tri");
    assert_int_equal(a->nodes[0].mesh, 0);
    assert_int_equal(a->skeleton.joint_count, 1);
    assert_int_equal(p->mode, MAREY_PRIMITIVE_TRIANGLES);
    assert_int_equal(p->vertex_count, 3);
    assert_null(p->normals);
    assert_null(p->texcoords);
    assert_int_equal(p->index_count, 3);
    assert_int_equal(p->indices[0], 0);
    assert_int_equal(p->indices[1], 1);
    assert_int_equal(p->indices[2], 2);
    assert_near(p->positions[3], 1.0, 0);
    assert_false(info.split);
    assert_int_equal(info.position_count, 3);
    assert_int_equal(info.face_count, 1);
    marey_asset_free(a);
}

static void test_face_forms(void **state)
{
    (void)state;
    static const char *forms[] = {"f 1/1 2/2 3/3\n", "f 1//1 2//2 3//3\n", "f 1/1/1 2/2/2 3/3/3\n"};
    for (int k = 0; k < 3; k++) {
        char text[512];
        snprintf(text, sizeof text,
                 "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                 "vn 0 0 1\nvn 0 0 1\nvn 0 0.5 1\n%s",
                 forms[k]);
        marey_obj_info info;
        marey_asset *a = load_ok(text, &info);
        const marey_primitive *p = prim0(a);
        assert_int_equal(p->vertex_count, 3);
        assert_false(info.split);
        assert_true((p->texcoords != NULL) == (k != 1));
        assert_true((p->normals != NULL) == (k != 0));
        /* vt 0 1 is stored as (0, 1 − 1): marey's v runs down from the image's top */
        if (p->texcoords) assert_near(p->texcoords[5], 0.0, 0);
        if (p->normals) assert_near(p->normals[7], 0.5, 0); /* kept as written */
        marey_asset_free(a);
    }
}

static void test_negative_indices(void **state)
{
    (void)state;
    /* -1 is the last vertex read so far, not the last in the file. */
    marey_asset *a = load_ok("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n"
                             "v 5 5 5\nv 6 5 5\nf -5 -2 -1\n",
                             NULL);
    const marey_primitive *p = prim0(a);
    assert_int_equal(p->vertex_count, 5);
    assert_int_equal(p->index_count, 6);
    uint32_t want[6] = {0, 1, 2, 0, 3, 4};
    for (int i = 0; i < 6; i++) assert_int_equal(p->indices[i], want[i]);
    marey_asset_free(a);
    /* Relative vt and vn indices too. */
    a = load_ok("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n"
                "f -3/-3/-1 -2/-2/-1 -1/-1/-1\n",
                NULL);
    p = prim0(a);
    assert_int_equal(p->vertex_count, 3);
    assert_near(p->texcoords[2], 1.0, 0);
    assert_near(p->normals[5], 1.0, 0);
    marey_asset_free(a);
}

static void test_quad_fan(void **state)
{
    (void)state;
    marey_asset *a = load_ok("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n", NULL);
    const marey_primitive *p = prim0(a);
    assert_int_equal(p->index_count, 6);
    uint32_t want[6] = {0, 1, 2, 0, 2, 3};
    for (int i = 0; i < 6; i++) assert_int_equal(p->indices[i], want[i]);
    marey_asset_free(a);
}

/* Signed area of triangle (a, b, c) in the xy plane, times 2. */
static double area2(const float *P, uint32_t a, uint32_t b, uint32_t c)
{
    return (P[3 * b] - P[3 * a]) * (P[3 * c + 1] - P[3 * a + 1]) -
           (P[3 * b + 1] - P[3 * a + 1]) * (P[3 * c] - P[3 * a]);
}

static void check_triangulation(const marey_primitive *p, double want_area, double sign)
{
    double sum = 0;
    for (uint32_t t = 0; t < p->index_count / 3; t++) {
        double s = area2(p->positions, p->indices[3 * t], p->indices[3 * t + 1],
                         p->indices[3 * t + 2]);
        /* Every triangle keeps the polygon's winding: none is flipped or empty. */
        if (!(s * sign > 0)) fail_msg("triangle %u has signed area %g", t, s / 2);
        sum += s / 2;
    }
    assert_near(sum * sign, want_area, 1e-6);
}

static void test_concave_ear_clipping(void **state)
{
    (void)state;
    /* An L shape (area 3) whose fan from corner 1 would leave the outline: the corner at
     * (1, 1) is reflex. The first corner is chosen so that a fan fails. */
    marey_asset *a = load_ok("v 1 1 0\nv 0 2 0\nv 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 2 0\n"
                             "f 6 2 3 4 5 1\n",
                             NULL);
    const marey_primitive *p = prim0(a);
    assert_int_equal(p->index_count, 12);
    check_triangulation(p, 3.0, 1.0);
    marey_asset_free(a);
    /* The same outline wound clockwise, and tilted out of the xy plane a little: the
     * best-fit plane still finds it. */
    a = load_ok("v 1 1 0.1\nv 2 1 0.2\nv 2 0 0.2\nv 0 0 0\nv 0 2 0\nv 1 2 0.1\n"
                "f 6 1 2 3 4 5\n",
                NULL);
    p = prim0(a);
    assert_int_equal(p->index_count, 12);
    check_triangulation(p, 3.0, -1.0);
    marey_asset_free(a);
    /* A star with 5 reflex corners. */
    char text[2048] = "";
    size_t n = 0;
    for (int i = 0; i < 10; i++) {
        double r = i % 2 ? 0.4 : 1.0, ang = 2 * MAREY_PI * i / 10;
        n += (size_t)snprintf(text + n, sizeof text - n, "v %.9g %.9g 0\n", r * cos(ang),
                              r * sin(ang));
    }
    n += (size_t)snprintf(text + n, sizeof text - n, "f 2 3 4 5 6 7 8 9 10 1\n");
    a = load_ok(text, NULL);
    p = prim0(a);
    assert_int_equal(p->index_count, 24);
    /* Star area: 10 triangles (centre, outer, inner) of area ½ · 1 · 0.4 · sin 36°. */
    check_triangulation(p, 10 * 0.5 * 0.4 * sin(MAREY_PI / 5), 1.0);
    marey_asset_free(a);
}

static void test_split_vertex_order(void **state)
{
    (void)state;
    /* A cube corner shared by faces with different normals: v 1 is used with vn 1 and
     * vn 2, v 3 is never used. */
    marey_obj_info info;
    marey_asset *a = load_ok("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 9 9 9\nv 0 0 1\n"
                             "vn 0 0 1\nvn 0 1 0\n"
                             "f 1//1 2//1 3//1\nf 1//2 5//2 2//1\n",
                             &info);
    const marey_primitive *p = prim0(a);
    assert_true(info.split);
    /* v lines first, in order (the unused one included), then the extra (v 1, vn 2). */
    assert_int_equal(p->vertex_count, 6);
    for (int i = 0; i < 5; i++) assert_int_equal(info.position_index[i], i);
    assert_int_equal(info.position_index[5], 0);
    assert_near(p->positions[3 * 3], 9.0, 0);
    assert_near(p->normals[3 * 0 + 2], 1.0, 0); /* first use: vn 1 */
    assert_near(p->normals[3 * 5 + 1], 1.0, 0); /* the extra: vn 2 */
    assert_near(p->normals[3 * 4 + 1], 1.0, 0); /* v 5 only with vn 2 */
    assert_near(p->normals[3 * 3 + 2], 1.0, 0); /* unused: (0, 0, 1) */
    uint32_t want[6] = {0, 1, 2, 5, 4, 1};
    for (int i = 0; i < 6; i++) assert_int_equal(p->indices[i], want[i]);

    /* Written with the index, the v lines come back the same, in the same order. */
    marey_obj_write_options wo;
    memset(&wo, 0, sizeof wo);
    wo.position_index = info.position_index;
    wo.position_count = info.position_count;
    marey_buffer out;
    assert_int_equal(marey_obj_write_memory(a, &wo, &out, NULL), MAREY_OK);
    const char *text = (const char *)out.data;
    marey_obj_info info2;
    marey_asset *b = load_ok(text, &info2);
    assert_int_equal(info2.position_count, 5);
    const marey_primitive *q = prim0(b);
    assert_int_equal(q->vertex_count, 6);
    assert_memory_equal(q->positions, p->positions, 6 * 3 * sizeof(float));
    assert_memory_equal(q->normals, p->normals, 6 * 3 * sizeof(float));
    assert_memory_equal(q->indices, p->indices, 6 * sizeof(uint32_t));
    marey_buffer_free(&out);
    marey_asset_free(b);
    marey_asset_free(a);
}

static void test_partial_attributes_dropped(void **state)
{
    (void)state;
    marey_asset *a = load_ok("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\n"
                             "f 1//1 2//1 3//1\nf 2 4 3\n",
                             NULL);
    const marey_primitive *p = prim0(a);
    assert_null(p->normals);
    assert_int_equal(p->vertex_count, 4);
    assert_int_equal(a->warning_count, 1);
    assert_non_null(strstr(a->warnings[0].message, "normals on only 3 of 6"));
    marey_asset_free(a);
}

static void test_statements_and_continuations(void **state)
{
    (void)state;
    marey_asset *a = load_ok("mtllib x.mtl\ng a b\nusemtl red\ns 1\ns off\n"
                             "v 0 0 0 1 0 0\nv 1 0 0 0.5 0.5 0.5\nv \\\n 0 1 0\n"
                             "vp 0.5\n# comment \\\nf 1 \\\r\n 2 3   # trailing\nl 1 2\n"
                             "cstype bezier\nvp 1\n",
                             NULL);
    const marey_primitive *p = prim0(a);
    assert_int_equal(p->vertex_count, 3);
    assert_int_equal(p->index_count, 3);
    assert_near(p->positions[7], 1.0, 0);
    /* mtllib from memory (no directory to read it from), vp once (both lines), l, cstype,
     * and the usemtl name no .mtl defined: five warnings, each with its line (the last,
     * found when the names are matched at the end, has none). */
    assert_int_equal(a->warning_count, 5);
    static const uint32_t lines[5] = {1, 10, 14, 15, 0};
    static const char *const what[5] = {"mtllib x.mtl not read", "unknown statement 'vp'", "'l'",
                                        "unknown statement 'cstype'", "usemtl red: no such material"};
    for (int i = 0; i < 5; i++) {
        assert_non_null(strstr(a->warnings[i].message, what[i]));
        assert_int_equal(a->warnings[i].line, lines[i]);
        assert_int_equal(a->warnings[i].code, MAREY_WARNING_IGNORED);
    }
    assert_string_equal(a->nodes[0].name, "t");
    marey_asset_free(a);
}

static void test_points_and_empty(void **state)
{
    (void)state;
    marey_asset *a = load_ok("v 0 0 0\nv 1 2 3\n", NULL);
    const marey_primitive *p = prim0(a);
    assert_int_equal(p->mode, MAREY_PRIMITIVE_POINTS);
    assert_int_equal(p->vertex_count, 2);
    assert_int_equal(p->index_count, 0);
    marey_asset_free(a);
    a = load_ok("# nothing\n", NULL);
    assert_int_equal(a->mesh_count, 0);
    assert_int_equal(a->node_count, 1);
    assert_int_equal(a->nodes[0].mesh, -1);
    marey_asset_free(a);
}

static void test_malformed(void **state)
{
    (void)state;
    const char *m;
    m = load_fail("v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 5012\n", MAREY_ERROR_INVALID_DATA, 5);
    assert_non_null(strstr(m, "bad.obj:5: face index 5012 out of range (3 vertices)"));
    m = load_fail("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 0\n", MAREY_ERROR_INVALID_DATA, 4);
    assert_non_null(strstr(m, "index 0"));
    m = load_fail("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n", MAREY_ERROR_INVALID_DATA, 3);
    assert_non_null(strstr(m, "face index -3 out of range (2 vertices so far)"));
    m = load_fail("v 0 0 0\nv 1 zero 0\n", MAREY_ERROR_PARSE, 2);
    assert_non_null(strstr(m, "bad number 'zero' in v"));
    m = load_fail("v 0 0 nan\n", MAREY_ERROR_PARSE, 1);
    assert_non_null(strstr(m, "bad number"));
    m = load_fail("v 0 0 1e39\n", MAREY_ERROR_PARSE, 1);
    m = load_fail("v 0 0\n", MAREY_ERROR_PARSE, 1);
    assert_non_null(strstr(m, "v needs 3 coordinates, found 2"));
    m = load_fail("vn 0 0\n", MAREY_ERROR_PARSE, 1);
    m = load_fail("vt 0 0 0 0\n", MAREY_ERROR_PARSE, 1);
    m = load_fail("v 0 0 0\nv 1 0 0\nf 1 2\n", MAREY_ERROR_INVALID_DATA, 3);
    assert_non_null(strstr(m, "face with 2 corners (at least 3 needed)"));
    m = load_fail("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n", MAREY_ERROR_PARSE, 4);
    assert_non_null(strstr(m, "bad face corner '1/1/1/1'"));
    m = load_fail("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2/ 3/\n", MAREY_ERROR_PARSE, 4);
    m = load_fail("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3x\n", MAREY_ERROR_PARSE, 4);
    assert_non_null(strstr(m, "bad face index '3x'"));
    m = load_fail("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/2 2/1 3/1\n", MAREY_ERROR_INVALID_DATA, 5);
    assert_non_null(strstr(m, "texture coordinate index 2 out of range (1 texture coordinates)"));
    m = load_fail("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n", MAREY_ERROR_INVALID_DATA, 4);
    assert_non_null(strstr(m, "normal index 1 out of range (0 normals)"));
    m = load_fail("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n",
                  MAREY_ERROR_INVALID_DATA, 4);
    /* The line of a continued statement is its first physical line. */
    m = load_fail("v 0 0 0\nv 1 \\\n 0 \\\n q\n", MAREY_ERROR_PARSE, 2);
    (void)m;
}

static void test_nul_byte(void **state)
{
    (void)state;
    static const char text[] = "v 0 0 0\nv 1 0\0 0\n";
    marey_asset *a = NULL;
    marey_error err;
    assert_int_equal(marey_obj_load_memory(text, sizeof text - 1, "n.obj", NULL, &a, NULL, &err),
                     MAREY_ERROR_PARSE);
    assert_int_equal(err.line, 2);
    assert_null(a);
}

static void test_memory_limit(void **state)
{
    (void)state;
    /* 20000 vertex lines fit in 400 KB of text but not in a 200 KB budget. */
    size_t cap = 20000 * 24 + 64, n = 0;
    char *text = malloc(cap);
    assert_non_null(text);
    for (int i = 0; i < 20000; i++) n += (size_t)snprintf(text + n, cap - n, "v %d 0 0\n", i);
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.quiet = true;
    o.memory_limit = 200000;
    marey_asset *a = NULL;
    marey_error err;
    marey_result r = marey_obj_load_memory(text, n, "big.obj", &o, &a, NULL, &err);
    assert_int_equal(r, MAREY_ERROR_LIMIT);
    assert_null(a);
    o.memory_limit = 4u << 20;
    assert_int_equal(marey_obj_load_memory(text, n, "big.obj", &o, &a, NULL, &err), MAREY_OK);
    assert_int_equal(a->meshes[0].primitives[0].vertex_count, 20000);
    marey_asset_free(a);
    free(text);
}

static void test_round_trip_file(void **state)
{
    (void)state;
    marey_asset *a = load_ok("v 0.1 0.2 0.3\nv 1e-7 -3.4028e38 7\nv 0 1 0\nv 1 1 1\n"
                             "vt 0.25 0.75\nvt 1 0\nvt 0 1\nvt 0.5 0.5\n"
                             "vn 0 0 1\nvn 0 1 0\nvn 1 0 0\nvn 0.6 0.8 0\n"
                             "f 1/1/1 2/2/2 3/3/3 4/4/4\n",
                             NULL);
    char path[512];
    snprintf(path, sizeof path, "%s/round.obj", marey_test_tmpdir());
    marey_error err;
    assert_int_equal(marey_asset_write_file(a, path, &err), MAREY_OK);
    marey_asset *b = NULL;
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.quiet = true;
    assert_int_equal(marey_asset_load_file(path, &o, &b, &err), MAREY_OK);
    const marey_primitive *p = prim0(a), *q = prim0(b);
    assert_int_equal(q->vertex_count, p->vertex_count);
    /* 9 significant digits: every float comes back bit for bit. */
    assert_memory_equal(q->positions, p->positions, 4 * 3 * sizeof(float));
    assert_memory_equal(q->texcoords, p->texcoords, 4 * 2 * sizeof(float));
    assert_memory_equal(q->normals, p->normals, 4 * 3 * sizeof(float));
    assert_int_equal(q->index_count, p->index_count);
    assert_memory_equal(q->indices, p->indices, p->index_count * sizeof(uint32_t));
    marey_asset_free(b);
    /* A failing write leaves no file behind. */
    char bad[600];
    snprintf(bad, sizeof bad, "%s/no/such/dir/x.obj", marey_test_tmpdir());
    assert_int_equal(marey_obj_write_file(a, bad, NULL, &err), MAREY_ERROR_IO);
    assert_string_equal(err.file, bad);
    marey_asset_free(a);
    assert_int_equal(marey_obj_load_file(path, NULL, &b, NULL, &err), MAREY_OK);
    marey_asset_free(b);
    snprintf(bad, sizeof bad, "%s/none.obj", marey_test_tmpdir());
    assert_int_equal(marey_obj_load_file(bad, NULL, &b, NULL, &err), MAREY_ERROR_IO);
    assert_string_equal(err.file, bad);
}

static void test_write_strip_and_points(void **state)
{
    (void)state;
    marey_asset *a = marey_asset_create(NULL);
    float pos[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0};
    marey_primitive prim[2];
    memset(prim, 0, sizeof prim);
    prim[0].mode = MAREY_PRIMITIVE_TRIANGLE_STRIP;
    prim[0].vertex_count = 4;
    prim[0].positions = pos;
    prim[1].mode = MAREY_PRIMITIVE_POINTS;
    prim[1].vertex_count = 2;
    prim[1].positions = pos;
    marey_mesh mesh;
    memset(&mesh, 0, sizeof mesh);
    mesh.name = "strip";
    mesh.primitive_count = 2;
    mesh.primitives = prim;
    a->mesh_count = 1;
    a->meshes = &mesh;
    marey_buffer out;
    assert_int_equal(marey_obj_write_memory(a, NULL, &out, NULL), MAREY_OK);
    const char *text = (const char *)out.data;
    assert_non_null(strstr(text, "o strip\ng strip_0\n"));
    /* The second strip triangle is flipped back to the strip's winding. */
    assert_non_null(strstr(text, "f 1 2 3\nf 3 2 4\n"));
    marey_asset *b = load_ok(text, NULL);
    assert_int_equal(prim0(b)->vertex_count, 6);
    marey_asset_free(b);
    marey_buffer_free(&out);
    prim[1].mode = MAREY_PRIMITIVE_LINES;
    marey_error err;
    assert_int_equal(marey_obj_write_memory(a, NULL, &out, &err), MAREY_ERROR_UNSUPPORTED);
    assert_null(out.data);
    assert_non_null(strstr(err.message, "primitives[1]"));
    a->mesh_count = 0;
    a->meshes = NULL;
    marey_asset_free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_positions_only),
        cmocka_unit_test(test_face_forms),
        cmocka_unit_test(test_negative_indices),
        cmocka_unit_test(test_quad_fan),
        cmocka_unit_test(test_concave_ear_clipping),
        cmocka_unit_test(test_split_vertex_order),
        cmocka_unit_test(test_partial_attributes_dropped),
        cmocka_unit_test(test_statements_and_continuations),
        cmocka_unit_test(test_points_and_empty),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_nul_byte),
        cmocka_unit_test(test_memory_limit),
        cmocka_unit_test(test_round_trip_file),
        cmocka_unit_test(test_write_strip_and_points),
    };
    return marey_test_run(tests, NULL, NULL);
}
