/* glTF files that the 2.0 spec allows but that are easy to refuse by mistake, and what
 * marey does with each (docs/gltf.md, "Lenient where the spec allows"): a buffer without
 * uri that nothing reads, later minor versions, a primitive without POSITION, key times
 * without data or with equal values, data: URIs of every form, URIs with a scheme, the
 * transforms a skinned mesh ignores, unknown optional extensions. Every asset is built
 * here and also written to the test's temporary directory (lenient_*.gltf / .glb), so that
 * the glTF validator can be run on the same bytes. */
#include "test_common.h"

#include "marey/gltf.h"
#include "marey/obj.h"
#include "marey/player.h"
#include "marey/pose.h"
#include "marey/rig.h"
#include "marey/view.h"

#include <float.h>
#include <stdlib.h>
#include <string.h>

/* ---- helpers ------------------------------------------------------------------------------ */

/* Every byte as %XX (RFC 3986 percent-encoding), the payload of a data: URI without
 * ";base64". */
static char *percent(const void *data, size_t n)
{
    const uint8_t *p = (const uint8_t *)data;
    char *out = malloc(3 * n + 1);
    assert_non_null(out);
    for (size_t i = 0; i < n; i++) snprintf(out + 3 * i, 4, "%%%02X", p[i]);
    out[3 * n] = '\0';
    return out;
}

/* Formats JSON text; "@BUF@" in it becomes `uri_head` followed by the base64 of `bin`. */
static char *make_json_uri(const char *uri_head, const void *bin, size_t n, const char *fmt, ...)
    MAREY_TEST_PRINTF(4, 5);
static char *make_json_uri(const char *uri_head, const void *bin, size_t n, const char *fmt, ...)
{
    char tmp[8192];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    char *b64 = bin ? marey_test_base64(bin, n) : NULL;
    size_t cap = strlen(tmp) + (b64 ? strlen(b64) : 0) + strlen(uri_head) + 8;
    char *out = malloc(cap);
    assert_non_null(out);
    const char *at = strstr(tmp, "@BUF@");
    if (at)
        snprintf(out, cap, "%.*s%s%s%s", (int)(at - tmp), tmp, uri_head, b64 ? b64 : "", at + 5);
    else
        snprintf(out, cap, "%s", tmp);
    free(b64);
    return out;
}
#define OCTET "data:application/octet-stream;base64,"

/* Writes bytes to <tmpdir>/<name>; returns the path (static storage). */
static const char *save(const char *name, const void *data, size_t size)
{
    static char path[1200];
    snprintf(path, sizeof path, "%s/%s", marey_test_tmpdir(), name);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, size, f), size);
    fclose(f);
    return path;
}

/* Loads `size` bytes from memory as `name` (no base directory), after saving them under
 * that name. */
static marey_result load_named(const char *name, const void *data, size_t size, marey_asset **out,
                               marey_error *err)
{
    save(name, data, size);
    memset(err, 0, sizeof *err);
    marey_load_options opts = {0};
    return marey_gltf_load_memory(data, size, NULL, name, &opts, out, err);
}

static marey_asset *load_ok(const char *name, const char *json)
{
    marey_asset *a = NULL;
    marey_error err;
    marey_result r = load_named(name, json, strlen(json), &a, &err);
    char msg[1024];
    if (r != MAREY_OK) fail_msg("%s: %s", name, marey_error_format(&err, msg, sizeof msg));
    return a;
}

/* Loading must fail with `code`, and the formatted error must hold `needle`. */
static void expect_error_named(const char *name, const void *data, size_t size, marey_result code,
                               const char *needle)
{
    marey_asset *a = (marey_asset *)1;
    marey_error err;
    marey_result r = load_named(name, data, size, &a, &err);
    char msg[1024];
    marey_error_format(&err, msg, sizeof msg);
    if (r != code || !strstr(msg, needle))
        fail_msg("%s: expected %s with \"%s\", got %s: %s", name, marey_result_string(code), needle,
                 marey_result_string(r), msg);
    assert_null(a);
}

static void expect_error(const char *name, const char *json, marey_result code, const char *needle)
{
    expect_error_named(name, json, strlen(json), code, needle);
}

/* The number of warnings at `path` (NULL: any) whose message holds `needle`. */
static uint32_t warnings_at(const marey_asset *a, const char *path, const char *needle)
{
    uint32_t n = 0;
    for (uint32_t i = 0; i < a->warning_count; i++)
        if ((!path || (a->warnings[i].path && !strcmp(a->warnings[i].path, path))) &&
            strstr(a->warnings[i].message, needle))
            n++;
    return n;
}

static void expect_warning(const marey_asset *a, const char *path, const char *needle)
{
    if (warnings_at(a, path, needle) == 1) return;
    for (uint32_t i = 0; i < a->warning_count; i++)
        print_message("warning %u: %s: %s\n", i, a->warnings[i].path, a->warnings[i].message);
    fail_msg("expected one warning at %s holding \"%s\"", path ? path : "(any)", needle);
}

#define ASSET "\"asset\":{\"version\":\"2.0\"}"

/* A triangle: 3 float positions (36 bytes) then 3 u16 indices (6 bytes, padded to 8). */
static const float tri_pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};

static void tri_bin(uint8_t bin[44])
{
    memset(bin, 0, 44);
    memcpy(bin, tri_pos, 36);
    uint16_t idx[3] = {0, 1, 2};
    memcpy(bin + 36, idx, 6);
}

/* The triangle's views and accessors on buffer 0 (views 0 and 1, accessors 0 and 1). */
#define TRI_VIEWS                                                                               \
    "{\"buffer\":0,\"byteLength\":36,\"target\":34962},"                                        \
    "{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6,\"target\":34963}"
#define TRI_ACCESSORS                                                                           \
    "{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","                   \
    "\"min\":[0,0,0],\"max\":[1,1,0]},"                                                         \
    "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}"
#define TRI_MESH                                                                                \
    "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"          \
    "\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}],\"scene\":0"

static void check_triangle(const marey_asset *a)
{
    assert_int_equal(a->mesh_count, 1);
    const marey_primitive *p = &a->meshes[0].primitives[0];
    assert_int_equal(p->vertex_count, 3);
    for (int k = 0; k < 9; k++) assert_near(p->positions[k], tri_pos[k], 0);
    assert_int_equal(p->index_count, 3);
    assert_int_equal(p->indices[2], 2);
}

/* ---- buffers without uri -------------------------------------------------------------------
 * glTF 2.0, buffer.uri: "When the uri is undefined, the buffer's data is provided by
 * other means": the GLB BIN chunk for buffer 0 of a GLB, or an extension's. Reading such a
 * buffer when nothing provides it is an error; declaring it is not. */

static void test_buffer_without_uri(void **state)
{
    (void)state;
    uint8_t bin[44];
    tri_bin(bin);
    /* .gltf: buffer 1 has no uri; its view (2) is read by no accessor. */
    char *json = make_json_uri(OCTET, bin, sizeof bin,
                               "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44},"
                               "{\"byteLength\":16}],"
                               "\"bufferViews\":[" TRI_VIEWS ",{\"buffer\":1,\"byteLength\":16}],"
                               "\"accessors\":[" TRI_ACCESSORS "]," TRI_MESH "}");
    marey_asset *a = load_ok("lenient_buffer_nouri.gltf", json);
    check_triangle(a);
    assert_int_equal(a->warning_count, 0);
    marey_asset_free(a);
    free(json);

    /* .gltf: buffer 0 has no uri (outside a GLB), the data lives in buffer 1. */
    json = make_json_uri(OCTET, bin, sizeof bin,
                         "{" ASSET ",\"buffers\":[{\"byteLength\":4},{\"uri\":\"@BUF@\",\"byteLength\":44}],"
                         "\"bufferViews\":[{\"buffer\":1,\"byteLength\":36},"
                         "{\"buffer\":1,\"byteOffset\":36,\"byteLength\":6}],"
                         "\"accessors\":[" TRI_ACCESSORS "]," TRI_MESH "}");
    a = load_ok("lenient_buffer0_nouri.gltf", json);
    check_triangle(a);
    marey_asset_free(a);
    free(json);

    /* GLB: buffer 0 is the BIN chunk, buffer 1 has no uri and nothing reads it. */
    const char *gj = "{" ASSET ",\"buffers\":[{\"byteLength\":44},{\"byteLength\":8}],"
                     "\"bufferViews\":[" TRI_VIEWS "],\"accessors\":[" TRI_ACCESSORS "]," TRI_MESH "}";
    size_t n;
    uint8_t *glb = marey_test_glb(gj, &(marey_test_bytes){bin, sizeof bin}, 1, &n);
    marey_error err;
    assert_int_equal(load_named("lenient_glb_buffer1_nouri.glb", glb, n, &a, &err), MAREY_OK);
    check_triangle(a);
    marey_asset_free(a);
    free(glb);

    /* Reading it is an error that names the buffer, and who read it. */
    json = make_json_uri(OCTET, bin, sizeof bin,
                         "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44},{\"byteLength\":36}],"
                         "\"bufferViews\":[{\"buffer\":1,\"byteLength\":36},"
                         "{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6}],"
                         "\"accessors\":[" TRI_ACCESSORS "]," TRI_MESH "}");
    expect_error("lenient_buffer_nouri_read.gltf", json, MAREY_ERROR_INVALID_DATA,
                 "meshes[0].primitives[0].attributes.POSITION: accessor 0 reads buffer 1, which has "
                 "no data (no uri");
    free(json);
    /* Sparse values and an image in such a buffer: the same error. */
    json = make_json_uri(OCTET, bin, sizeof bin,
                         "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44},{\"byteLength\":12}],"
                         "\"bufferViews\":[" TRI_VIEWS ",{\"buffer\":1,\"byteLength\":12}],"
                         "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,"
                         "\"type\":\"VEC3\",\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":1,"
                         "\"componentType\":5123},\"values\":{\"bufferView\":2}}},"
                         "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}],"
                         TRI_MESH "}");
    expect_error("lenient_buffer_nouri_sparse.gltf", json, MAREY_ERROR_INVALID_DATA,
                 "accessors[0].sparse.values: bufferView 2 is in buffer 1, which has no data");
    free(json);
    json = make_json_uri(OCTET, bin, sizeof bin,
                         "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44},{\"byteLength\":12}],"
                         "\"bufferViews\":[" TRI_VIEWS ",{\"buffer\":1,\"byteLength\":12}],"
                         "\"images\":[{\"bufferView\":2,\"mimeType\":\"image/png\"}],"
                         "\"accessors\":[" TRI_ACCESSORS "]," TRI_MESH "}");
    expect_error("lenient_buffer_nouri_image.gltf", json, MAREY_ERROR_INVALID_DATA,
                 "images[0].bufferView: bufferView 2 is in buffer 1, which has no data");
    free(json);
    /* A GLB whose buffer 0 has no uri and no BIN chunk to give it stays refused. */
    glb = marey_test_glb(gj, NULL, 0, &n);
    expect_error_named("lenient_glb_no_bin.glb", glb, n, MAREY_ERROR_INVALID_DATA,
                       "buffers[0]: the buffer has no uri and the GLB has no BIN chunk");
    free(glb);
}

/* ---- versions ------------------------------------------------------------------------------
 * glTF 2.0, asset.minVersion: "the minimum glTF version in the form of <major>.<minor> that
 * this asset targets. This property MUST NOT be greater than the asset version." A loader
 * that does not know minVersion must refuse; version 2.x alone says a 2.0 reader can load
 * it. */

static void test_versions(void **state)
{
    (void)state;
    static const char *const fmt = "{\"asset\":{%s},\"nodes\":[{\"name\":\"n\"}]}";
    static const char *const loads[] = {"\"version\":\"2.0\",\"minVersion\":\"2.0\"",
                                        "\"version\":\"2.1\"", "\"version\":\"2.7\",\"minVersion\":\"2.0\""};
    for (size_t k = 0; k < sizeof loads / sizeof loads[0]; k++) {
        char json[256], name[64];
        snprintf(json, sizeof json, fmt, loads[k]);
        snprintf(name, sizeof name, "lenient_version_%zu.gltf", k);
        marey_asset *a = load_ok(name, json);
        assert_int_equal(a->node_count, 1);
        /* A later minor version is one warning (features it adds are not read). */
        assert_int_equal(a->warning_count, k == 0 ? 0 : 1);
        if (k) expect_warning(a, "asset.version", "marey reads 2.0");
        marey_asset_free(a);
    }
    char json[256];
    snprintf(json, sizeof json, fmt, "\"version\":\"2.1\",\"minVersion\":\"2.1\"");
    expect_error("lenient_minversion.gltf", json, MAREY_ERROR_UNSUPPORTED,
                 "asset.minVersion: the file needs glTF 2.1, marey reads 2.0");
    snprintf(json, sizeof json, fmt, "\"version\":\"3.0\"");
    expect_error("lenient_version3.gltf", json, MAREY_ERROR_UNSUPPORTED,
                 "asset.version: glTF version \"3.0\" is not supported (only 2.x)");
}

/* ---- a primitive without POSITION ----------------------------------------------------------
 * glTF 2.0, meshes: "When positions are not specified, client implementations SHOULD skip
 * primitive's rendering unless its positions are provided by other means (e.g., by an
 * extension)." */

static void test_no_position(void **state)
{
    (void)state;
    /* Mesh 0: primitive 0 has NORMAL only (accessor 2: three times (0, 0, 1)), primitive
     * 1 is the triangle. */
    uint8_t bin[80];
    tri_bin(bin);
    const float up[9] = {0, 0, 1, 0, 0, 1, 0, 0, 1};
    memcpy(bin + 44, up, 36);
    char *json = make_json_uri(
        OCTET, bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":80}],"
        "\"bufferViews\":[" TRI_VIEWS ",{\"buffer\":0,\"byteOffset\":44,\"byteLength\":36,"
        "\"target\":34962}],\"accessors\":[" TRI_ACCESSORS ","
        "{\"bufferView\":2,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"NORMAL\":2},\"indices\":1},"
        "{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"
        "\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]}");
    marey_asset *a = load_ok("lenient_no_position.gltf", json);
    free(json);
    const marey_primitive *p = &a->meshes[0].primitives[0];
    assert_null(p->positions);
    assert_non_null(p->normals);
    assert_int_equal(p->vertex_count, 3);
    assert_int_equal(p->index_count, 3);
    assert_int_equal(a->warning_count, 1);
    expect_warning(a, "meshes[0].primitives[0].attributes", "no POSITION");
    assert_non_null(a->meshes[0].primitives[1].positions);

    /* Posing it is an error, not a crash; the other primitive poses. */
    marey_player pl;
    marey_error err = {0};
    assert_int_equal(marey_player_init(&pl, a, NULL, &err), MAREY_OK);
    assert_int_equal(marey_player_evaluate(&pl, NULL, 0, MAREY_CLIP_CLAMP), MAREY_OK);
    float out[9];
    size_t need = marey_pose_primitive_scratch_size(a, 0, 0, NULL);
    void *scratch = malloc(need + 64);
    assert_non_null(scratch);
    assert_int_not_equal(marey_pose_primitive(a, pl.model, &pl.morph, 0, 0, NULL, out, NULL,
                                              scratch, need + 64, &err),
                         MAREY_OK);
    assert_int_equal(marey_pose_primitive(a, pl.model, &pl.morph, 0, 1, NULL, out, NULL, scratch,
                                          need + 64, &err),
                     MAREY_OK);
    assert_near(out[3], 1, 0);
    free(scratch);
    marey_player_reset(&pl);

    /* The viewer (marey render, marey view) draws the other primitive only. */
    marey_view view;
    assert_int_equal(marey_view_init(&view, a, "none", MAREY_VIEW_SKIN_LBS, &err), MAREY_OK);
    assert_int_equal(view.draw_count, 1);
    assert_int_equal(view.draws[0].primitive, 1);
    assert_near(view.draws[0].positions[3], 1, 0);
    marey_view_reset(&view);

    /* The glTF writer keeps it as it is (valid glTF: its other attributes, no POSITION);
     * OBJ, whose vertices are positions, leaves it out with a warning. */
    marey_buffer glb = {0};
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_gltf_write_memory(a, NULL, &glb, &err), MAREY_OK);
    marey_asset *b;
    marey_load_options lo = {0};
    assert_int_equal(marey_gltf_load_memory(glb.data, glb.size, NULL, "w.glb", &lo, &b, &err),
                     MAREY_OK);
    assert_int_equal(b->meshes[0].primitive_count, 2);
    assert_null(b->meshes[0].primitives[0].positions);
    assert_int_equal(b->meshes[0].primitives[0].vertex_count, 3);
    assert_near(b->meshes[0].primitives[0].normals[5], 1, 0);
    assert_near(b->meshes[0].primitives[1].positions[3], 1, 0);
    marey_asset_free(b);
    marey_buffer_free(&glb);
    marey_buffer obj = {0};
    uint32_t obj_warnings = 0;
    marey_obj_write_options oo = {0};
    oo.warning_count = &obj_warnings;
    assert_int_equal(marey_obj_write_memory(a, &oo, &obj, &err), MAREY_OK);
    assert_int_equal(obj_warnings, 1);
    assert_non_null(strstr((const char *)obj.data, "v 1 0 0"));
    marey_buffer_free(&obj);
    marey_asset_free(a);

    /* A primitive with only TEXCOORD_0 (accessor 2, a VEC2 view of the positions' bytes):
     * loads, and nothing draws it. */
    json = make_json_uri(OCTET, bin, 44,
                         "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44}],"
                         "\"bufferViews\":[" TRI_VIEWS "],\"accessors\":[" TRI_ACCESSORS ","
                         "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"}],"
                         "\"meshes\":[{\"primitives\":[{\"attributes\":{\"TEXCOORD_0\":2}}]}],"
                         "\"nodes\":[{\"mesh\":0}]}");
    a = load_ok("lenient_no_position_only.gltf", json);
    free(json);
    assert_null(a->meshes[0].primitives[0].positions);
    assert_int_equal(a->meshes[0].primitives[0].vertex_count, 4);
    memset(&err, 0, sizeof err);
    glb = (marey_buffer){0};
    assert_int_equal(marey_gltf_write_memory(a, NULL, &glb, &err), MAREY_OK);
    marey_buffer_free(&glb);
    marey_asset_free(a);
}

/* ---- key times -----------------------------------------------------------------------------
 * glTF 2.0, animations (sampler input): "The values represent time in seconds with time[0] >= 0.0,
 * and strictly increasing values, i.e., time[n + 1] > time[n]." An accessor without
 * bufferView holds zeros (glTF 2.0, accessors), which sparse substitution may then replace. */

/* An animation of node 0's translation with the given input and output accessors (JSON),
 * over `bin` as buffer 0. */
static char *anim_file(const void *bin, size_t n, const char *input, const char *output,
                       const char *interp)
{
    return make_json_uri(OCTET, bin, n,
                         "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":%zu}],"
                         "\"bufferViews\":[{\"buffer\":0,\"byteLength\":%zu}],"
                         "\"accessors\":[%s,%s],\"nodes\":[{}],\"scenes\":[{\"nodes\":[0]}],"
                         "\"animations\":[{\"samplers\":[{\"input\":0,\"output\":1,"
                         "\"interpolation\":\"%s\"}],\"channels\":[{\"sampler\":0,"
                         "\"target\":{\"node\":0,\"path\":\"translation\"}}]}]}",
                         n, n, input, output, interp);
}

static float eval_x(const marey_curve *c, float t)
{
    float v[4];
    marey_curve_eval(c, t, NULL, v, NULL);
    return v[0];
}

static void test_key_times(void **state)
{
    (void)state;
    /* One key, no bufferView: the time is 0. */
    float vals[12] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    char *json = anim_file(vals, sizeof vals,
                           "{\"componentType\":5126,\"count\":1,\"type\":\"SCALAR\",\"min\":[0],\"max\":[0]}",
                           "{\"bufferView\":0,\"componentType\":5126,\"count\":1,\"type\":\"VEC3\"}",
                           "LINEAR");
    marey_asset *a = load_ok("lenient_input_zeros_1.gltf", json);
    free(json);
    const marey_curve *c = &a->clips[0].tracks[0].curve;
    assert_int_equal(c->key_count, 1);
    assert_near(c->times[0], 0, 0);
    assert_near(a->clips[0].duration, 0, 0);
    assert_int_equal(a->warning_count, 0);
    marey_asset_free(a);

    /* Sparse only: zeros with keys 1 and 2 set to 0.5 and 1. */
    uint8_t bin[48 + 8 + 8];
    memcpy(bin, vals, 36);
    uint16_t sidx[2] = {1, 2};
    float sval[2] = {0.5f, 1};
    memcpy(bin + 48, sidx, 4);
    memcpy(bin + 56, sval, 8);
    json = make_json_uri(
        OCTET, bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":64}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":48,\"byteLength\":4},"
        "{\"buffer\":0,\"byteOffset\":56,\"byteLength\":8}],"
        "\"accessors\":[{\"componentType\":5126,\"count\":3,\"type\":\"SCALAR\",\"min\":[0],\"max\":[1],"
        "\"sparse\":{\"count\":2,\"indices\":{\"bufferView\":1,\"componentType\":5123},"
        "\"values\":{\"bufferView\":2}}},"
        "{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}],"
        "\"nodes\":[{}],\"scenes\":[{\"nodes\":[0]}],"
        "\"animations\":[{\"samplers\":[{\"input\":0,\"output\":1}],\"channels\":[{\"sampler\":0,"
        "\"target\":{\"node\":0,\"path\":\"translation\"}}]}]}");
    a = load_ok("lenient_input_sparse.gltf", json);
    free(json);
    c = &a->clips[0].tracks[0].curve;
    assert_int_equal(c->key_count, 3);
    assert_near(c->times[1], 0.5, 0);
    assert_near(c->times[2], 1, 0);
    assert_near(a->clips[0].duration, 1, 0);
    assert_near(eval_x(c, 0.75f), 5.5, 1e-6); /* halfway between 4 and 7 */
    assert_int_equal(a->warning_count, 0);
    marey_asset_free(a);

    /* Equal times 0, 0.5, 0.5, 1 (values x = 1, 4, 7, 10): a jump at 0.5. The first 0.5
     * moves down to the float before it, so both segments keep their keys and at 0.5
     * itself the curve has the value after the jump (as three.js gives). */
    float data[4 + 12] = {0, 0.5f, 0.5f, 1, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    json = anim_file(data, sizeof data,
                     "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"SCALAR\","
                     "\"min\":[0],\"max\":[1]}",
                     "{\"bufferView\":0,\"byteOffset\":16,\"componentType\":5126,\"count\":4,"
                     "\"type\":\"VEC3\"}",
                     "LINEAR");
    a = load_ok("lenient_equal_times.gltf", json);
    free(json);
    c = &a->clips[0].tracks[0].curve;
    assert_int_equal(c->key_count, 4);
    assert_true(c->times[1] == nextafterf(0.5f, 0.0f));
    assert_true(c->times[2] == 0.5f);
    expect_warning(a, "animations[0].samplers[0].input", "key 2 has the time of key 1");
    assert_int_equal(a->warnings[0].code, MAREY_WARNING_REPAIRED);
    /* Linear in each segment; 1e-6: float interpolation of values below 10. */
    assert_near(eval_x(c, 0.25f), 2.5, 1e-6);
    assert_near(eval_x(c, 0.5f), 7, 0);
    assert_near(eval_x(c, 0.75f), 8.5, 1e-6);
    assert_near(eval_x(c, 1), 10, 0);
    marey_asset_free(a);

    /* No data at all: two keys of zeros. Both at 0: the first cannot move below 0, so
     * the second moves up, to FLT_MIN (the smallest step that keeps the interval a
     * normal float). */
    json = anim_file(vals, sizeof vals,
                     "{\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"min\":[0],\"max\":[0]}",
                     "{\"bufferView\":0,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"}",
                     "STEP");
    a = load_ok("lenient_input_zeros_2.gltf", json);
    free(json);
    c = &a->clips[0].tracks[0].curve;
    assert_int_equal(c->key_count, 2);
    assert_near(c->times[0], 0, 0);
    assert_true(c->times[1] == FLT_MIN);
    expect_warning(a, "animations[0].samplers[0].input", "key 1 has the time of key 0");
    marey_asset_free(a);

    /* CUBICSPLINE with a repeated time: the same repair, the triplets untouched. */
    float cub[3 + 27];
    memset(cub, 0, sizeof cub);
    cub[0] = 0, cub[1] = 1, cub[2] = 1;
    for (int k = 0; k < 3; k++) cub[3 + 9 * k + 3] = (float)(10 * k); /* values x = 0, 10, 20 */
    json = anim_file(cub, sizeof cub,
                     "{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"SCALAR\","
                     "\"min\":[0],\"max\":[1]}",
                     "{\"bufferView\":0,\"byteOffset\":12,\"componentType\":5126,\"count\":9,"
                     "\"type\":\"VEC3\"}",
                     "CUBICSPLINE");
    a = load_ok("lenient_equal_times_cubic.gltf", json);
    free(json);
    c = &a->clips[0].tracks[0].curve;
    assert_near(c->values[3], 10, 0);
    assert_near(c->values[6], 20, 0);
    assert_true(c->times[1] == nextafterf(1.0f, 0.0f));
    assert_near(eval_x(c, 1), 20, 0);
    marey_asset_free(a);

    /* Decreasing times stay refused, with the rule. */
    float dec[4 + 12] = {0, 1, 0.5f, 2};
    json = anim_file(dec, sizeof dec,
                     "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"SCALAR\"}",
                     "{\"bufferView\":0,\"byteOffset\":16,\"componentType\":5126,\"count\":4,"
                     "\"type\":\"VEC3\"}",
                     "LINEAR");
    expect_error("lenient_decreasing_times.gltf", json, MAREY_ERROR_INVALID_DATA,
                 "animations[0].samplers[0].input: key times must increase: key 2 (0.5) follows 1");
    free(json);
}

/* A 1×1 red PNG (valid: the validator decodes it). */
static const uint8_t png[69] = {
    0x89, 0x50, 0x4E, 0x47, 0x0D, 0x0A, 0x1A, 0x0A, 0x00, 0x00, 0x00, 0x0D, 0x49, 0x48,
    0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x08, 0x02, 0x00, 0x00,
    0x00, 0x90, 0x77, 0x53, 0xDE, 0x00, 0x00, 0x00, 0x0C, 0x49, 0x44, 0x41, 0x54, 0x78,
    0x9C, 0x63, 0xF8, 0xCF, 0xC0, 0x00, 0x00, 0x03, 0x01, 0x01, 0x00, 0xC9, 0xFE, 0x92,
    0xEF, 0x00, 0x00, 0x00, 0x00, 0x49, 0x45, 0x4E, 0x44, 0xAE, 0x42, 0x60, 0x82};

/* ---- data: URIs ------------------------------------------------------------------------------
 * RFC 2397: data:[<mediatype>][;base64],<data>; without ";base64" the data is
 * percent-encoded octets (RFC 3986 §2.1). */

static void test_data_uris(void **state)
{
    (void)state;
    /* data:application/gltf-buffer,0 is the one byte '0', here read as an image. */
    marey_asset *a = load_ok(
        "lenient_data_one_byte.gltf",
        "{" ASSET ",\"buffers\":[{\"uri\":\"data:application/gltf-buffer,0\",\"byteLength\":1}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":1}],"
        "\"images\":[{\"bufferView\":0,\"mimeType\":\"image/png\"}]}");
    assert_int_equal(a->image_count, 1);
    assert_int_equal(a->images[0].size, 1);
    assert_int_equal(a->images[0].data[0], '0');
    assert_int_equal(a->warning_count, 0);
    marey_asset_free(a);

    /* The triangle percent-encoded, every byte as %XX. */
    uint8_t bin[44];
    tri_bin(bin);
    char *pct = percent(bin, sizeof bin);
    char *json = make_json_uri(pct, NULL, 0,
                               "{" ASSET ",\"buffers\":[{\"uri\":\"data:application/octet-stream,@BUF@\","
                               "\"byteLength\":44}],\"bufferViews\":[" TRI_VIEWS "],"
                               "\"accessors\":[" TRI_ACCESSORS "]," TRI_MESH "}");
    free(pct);
    a = load_ok("lenient_data_percent.gltf", json);
    check_triangle(a);
    assert_int_equal(a->warning_count, 0);
    marey_asset_free(a);
    free(json);

    /* Another media type (an image type, none: text/plain, an application type): loads, one
     * warning naming it. */
    static const char *const heads[] = {"data:image/png;base64,", "data:;base64,",
                                        "data:application/x-whatever;base64,"};
    static const char *const named[] = {"image/png", "text/plain", "application/x-whatever"};
    for (int k = 0; k < 3; k++) {
        json = make_json_uri(heads[k], bin, sizeof bin,
                             "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44}],"
                             "\"bufferViews\":[" TRI_VIEWS "],\"accessors\":[" TRI_ACCESSORS "],"
                             TRI_MESH "}");
        char name[64];
        snprintf(name, sizeof name, "lenient_data_media_%d.gltf", k);
        a = load_ok(name, json);
        check_triangle(a);
        expect_warning(a, "buffers[0].uri", named[k]);
        marey_asset_free(a);
        free(json);
    }

    /* Broken percent-encoding in a buffer is an error (the geometry would be lost). */
    expect_error("lenient_data_bad_percent.gltf",
                 "{" ASSET ",\"buffers\":[{\"uri\":\"data:application/octet-stream,ab%G0\","
                 "\"byteLength\":3}]}",
                 MAREY_ERROR_INVALID_DATA, "buffers[0].uri: bad percent-encoding at offset 2");

    /* A GLB whose JSON holds data: URIs (buffer 1 and an image): loads, one warning each. */
    char *img = marey_test_base64(png, sizeof png);
    char gj[4096];
    snprintf(gj, sizeof gj,
             "{" ASSET ",\"buffers\":[{\"byteLength\":44},"
             "{\"uri\":\"data:application/gltf-buffer,%%00%%01\",\"byteLength\":2}],"
             "\"bufferViews\":[" TRI_VIEWS ",{\"buffer\":1,\"byteLength\":2}],"
             "\"accessors\":[" TRI_ACCESSORS "],"
             "\"images\":[{\"uri\":\"data:image/png;base64,%s\"}]," TRI_MESH "}",
             img);
    free(img);
    size_t n;
    uint8_t *glb = marey_test_glb(gj, &(marey_test_bytes){bin, sizeof bin}, 1, &n);
    marey_error err;
    assert_int_equal(load_named("lenient_glb_data_uri.glb", glb, n, &a, &err), MAREY_OK);
    check_triangle(a);
    expect_warning(a, "buffers[1].uri", "data: URI in a GLB");
    expect_warning(a, "images[0].uri", "data: URI in a GLB");
    assert_string_equal(a->images[0].mime_type, "image/png");
    assert_int_equal(a->images[0].size, sizeof png);
    marey_asset_free(a);
    free(glb);

    /* An image whose data: URI says application/octet-stream: its type from its bytes. */
    img = marey_test_base64(png, sizeof png);
    snprintf(gj, sizeof gj, "{" ASSET ",\"images\":[{\"uri\":\"" OCTET "%s\"}]}", img);
    free(img);
    a = load_ok("lenient_data_image_octet.gltf", gj);
    assert_int_equal(a->warning_count, 0);
    assert_string_equal(a->images[0].mime_type, "image/png");
    assert_int_equal(a->images[0].size, sizeof png);
    marey_asset_free(a);
}

/* ---- URIs with a scheme ----------------------------------------------------------------------
 * marey reads relative paths beside the .gltf and data: URIs, nothing else: not the
 * network, and not file: URIs, which name absolute paths (a file could otherwise make
 * marey read any file of the machine into an asset it then writes out). */

static void test_uri_schemes(void **state)
{
    (void)state;
    static const char *const uris[] = {"http://example.com/a.bin", "https://example.com/a.bin",
                                       "file:///etc/passwd", "file:a.bin", "HTTP://EXAMPLE.COM/A"};
    for (size_t k = 0; k < sizeof uris / sizeof uris[0]; k++) {
        char json[512], name[64], needle[256];
        snprintf(json, sizeof json,
                 "{" ASSET ",\"buffers\":[{\"uri\":\"%s\",\"byteLength\":4}]}", uris[k]);
        snprintf(name, sizeof name, "lenient_scheme_%zu.gltf", k);
        snprintf(needle, sizeof needle,
                 "buffers[0].uri: buffer \"%s\" is not read: marey reads local files only",
                 uris[k]);
        /* From memory (no base directory) and from a file: the same refusal. */
        expect_error(name, json, MAREY_ERROR_UNSUPPORTED, needle);
        marey_asset *a = (marey_asset *)1;
        marey_error err;
        const char *path = save(name, json, strlen(json));
        assert_int_equal(marey_gltf_load_file(path, NULL, &a, &err), MAREY_ERROR_UNSUPPORTED);
        assert_null(a);
        assert_non_null(strstr(err.message, "marey reads local files only"));
    }
    /* An image with a scheme: a warning with the same words; the asset loads. */
    marey_asset *a = load_ok("lenient_scheme_image.gltf",
                             "{" ASSET ",\"images\":[{\"uri\":\"https://example.com/t.png\"}]}");
    expect_warning(a, "images[0].uri", "marey reads local files only");
    assert_null(a->images[0].data);
    marey_asset_free(a);
}

/* ---- transforms a skinned mesh ignores -------------------------------------------------------
 * glTF 2.0, skins: "Only the joint transforms are applied to the skinned mesh; the transform of the
 * skinned mesh node MUST be ignored." Node 0 (translated by 5 in x) holds node 1, the
 * skinned mesh node (translated by 7 in y, animated in z), and node 2, the one joint
 * (translated by 1 in x, IBM the identity). The triangle must come out at
 * joint world · IBM · p = p + (6, 0, 0), whatever node 1 does. three.js computes the same
 * (its bindMatrixInverse undoes the mesh's world matrix, ../shared/oracle/README.md). */

static void test_skinned_node_transform(void **state)
{
    (void)state;
    uint8_t bin[44 + 48 + 12 + 8 + 24];
    tri_bin(bin);
    uint8_t joints[12] = {0};
    float weights[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    float times[2] = {0, 1};
    float trans[6] = {0, 0, 0, 0, 0, 3};
    memcpy(bin + 44, weights, 48);
    memcpy(bin + 92, joints, 12);
    memcpy(bin + 104, times, 8);
    memcpy(bin + 112, trans, 24);
    char *json = make_json_uri(
        OCTET, bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":136}],"
        "\"bufferViews\":[" TRI_VIEWS ",{\"buffer\":0,\"byteOffset\":44,\"byteLength\":48},"
        "{\"buffer\":0,\"byteOffset\":92,\"byteLength\":12},"
        "{\"buffer\":0,\"byteOffset\":104,\"byteLength\":32}],"
        "\"accessors\":[" TRI_ACCESSORS ","
        "{\"bufferView\":2,\"componentType\":5126,\"count\":3,\"type\":\"VEC4\"},"
        "{\"bufferView\":3,\"componentType\":5121,\"count\":3,\"type\":\"VEC4\"},"
        "{\"bufferView\":4,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"min\":[0],\"max\":[1]},"
        "{\"bufferView\":4,\"byteOffset\":8,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"WEIGHTS_0\":2,\"JOINTS_0\":3},"
        "\"indices\":1}]}],"
        "\"nodes\":[{\"translation\":[5,0,0],\"children\":[1,2]},"
        "{\"mesh\":0,\"skin\":0,\"translation\":[0,7,0]},{\"translation\":[1,0,0]}],"
        "\"skins\":[{\"joints\":[2]}],\"scenes\":[{\"nodes\":[0]}],"
        "\"animations\":[{\"samplers\":[{\"input\":4,\"output\":5}],"
        "\"channels\":[{\"sampler\":0,\"target\":{\"node\":1,\"path\":\"translation\"}}]}]}");
    marey_asset *a = load_ok("lenient_skinned_node_transform.gltf", json);
    free(json);
    /* The channel is kept (node 1 could carry children) and named in a warning. */
    assert_int_equal(a->clips[0].track_count, 1);
    expect_warning(a, "animations[0].channels[0].target", "skinned mesh");
    marey_player pl;
    marey_error err = {0};
    assert_int_equal(marey_player_init(&pl, a, NULL, &err), MAREY_OK);
    size_t need = marey_pose_primitive_scratch_size(a, 1, 0, NULL);
    void *scratch = malloc(need);
    assert_non_null(scratch);
    for (int f = 0; f < 3; f++) {
        float t = 0.5f * (float)f, out[9];
        assert_int_equal(marey_player_evaluate(&pl, &a->clips[0], t, MAREY_CLIP_CLAMP), MAREY_OK);
        /* The node itself moves: the parent's (5, 0, 0) plus the animated translation
         * (0, 0, 3t), which replaces the rest (0, 7, 0). */
        assert_near(pl.model[a->nodes[1].joint].m[12], 5, 0);
        assert_near(pl.model[a->nodes[1].joint].m[13], 0, 0);
        assert_near(pl.model[a->nodes[1].joint].m[14], 3 * t, 1e-6);
        assert_int_equal(marey_pose_primitive(a, pl.model, &pl.morph, 1, 0, NULL, out, NULL,
                                              scratch, need, &err),
                         MAREY_OK);
        /* Exact: a translation by whole numbers of float vertices. */
        for (int v = 0; v < 3; v++) {
            assert_near(out[3 * v], tri_pos[3 * v] + 6, 0);
            assert_near(out[3 * v + 1], tri_pos[3 * v + 1], 0);
            assert_near(out[3 * v + 2], tri_pos[3 * v + 2], 0);
        }
    }
    free(scratch);
    marey_player_reset(&pl);
    /* marey rig takes a skinned mesh as stored (its bind shape), as the OBJ writer does,
     * not moved by node 1 and its parent (which would put vertex 1 at (6, 7, 0)). */
    marey_asset *rigged = NULL;
    marey_rig_report rr;
    memset(&err, 0, sizeof err);
    marey_result r = marey_rig(a, a, NULL, &rigged, &rr, &err);
    if (r != MAREY_OK) fail_msg("marey_rig: %s", err.message);
    const marey_primitive *rp = NULL;
    for (uint32_t m = 0; m < rigged->mesh_count && !rp; m++)
        if (rigged->meshes[m].primitives[0].vertex_count == 3) rp = &rigged->meshes[m].primitives[0];
    assert_non_null(rp);
    for (int k = 0; k < 9; k++) assert_near(rp->positions[k], tri_pos[k], 0);
    marey_asset_free(rigged);
    marey_asset_free(a);
}

/* ---- unknown optional extensions ------------------------------------------------------------ */

static void test_unknown_extensions(void **state)
{
    (void)state;
    marey_asset *a = load_ok(
        "lenient_unknown_extensions.gltf",
        "{" ASSET ",\"extensionsUsed\":[\"EXT_made_up\",\"KHR_materials_unlit\",\"VENDOR_other\"],"
        "\"nodes\":[{\"extensions\":{\"EXT_made_up\":{\"x\":1}}},"
        "{\"extensions\":{\"VENDOR_other\":{}}}],"
        "\"materials\":[{\"extensions\":{\"EXT_made_up\":{},\"KHR_materials_unlit\":{}}}]}");
    assert_int_equal(a->warning_count, 2);
    expect_warning(a, "extensionsUsed[0]", "EXT_made_up");
    expect_warning(a, "extensionsUsed[2]", "VENDOR_other");
    assert_int_equal(a->warnings[0].code, MAREY_WARNING_UNSUPPORTED);
    assert_true(a->materials[0].unlit);
    marey_asset_free(a);
    /* Required, it is refused. */
    expect_error("lenient_required_extension.gltf",
                 "{" ASSET ",\"extensionsUsed\":[\"EXT_made_up\"],\"extensionsRequired\":[\"EXT_made_up\"]}",
                 MAREY_ERROR_UNSUPPORTED, "extensionsRequired[0]: the file requires extension EXT_made_up");
}

/* ---- hostile files stay refused ------------------------------------------------------------- */

static void test_hostile_kept(void **state)
{
    (void)state;
    expect_error("lenient_cycle.gltf", "{" ASSET ",\"nodes\":[{\"children\":[1]},{\"children\":[0]}]}",
                 MAREY_ERROR_INVALID_DATA, "cycle");
    expect_error("lenient_lying_count.gltf",
                 "{" ASSET ",\"buffers\":[{\"uri\":\"data:application/gltf-buffer,0000\",\"byteLength\":4}],"
                 "\"bufferViews\":[{\"buffer\":0,\"byteLength\":4}],"
                 "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":1000000000,"
                 "\"type\":\"VEC3\"}],\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}]}",
                 MAREY_ERROR_INVALID_DATA, "accessor 0 reads past buffer 0");
    /* No bufferView: a billion zeros claimed, refused by the memory limit. */
    expect_error("lenient_lying_zeros.gltf",
                 "{" ASSET ",\"accessors\":[{\"componentType\":5126,\"count\":4000000000,"
                 "\"type\":\"VEC3\"}],\"meshes\":[{\"primitives\":[{\"attributes\":{\"NORMAL\":0}}]}]}",
                 MAREY_ERROR_LIMIT, "memory limit");
    /* A chain of 100000 nodes, each the child of the one before, closing into a cycle. */
    enum { N = 100000 };
    size_t cap = (size_t)N * 24 + 256;
    char *json = malloc(cap);
    assert_non_null(json);
    size_t o = (size_t)snprintf(json, cap, "{" ASSET ",\"nodes\":[");
    for (int i = 0; i < N; i++)
        o += (size_t)snprintf(json + o, cap - o, "%s{\"children\":[%d]}", i ? "," : "", (i + 1) % N);
    snprintf(json + o, cap - o, "]}");
    expect_error("lenient_deep_cycle.gltf", json, MAREY_ERROR_INVALID_DATA, "cycle");
    /* Open at the end: a valid 100000-deep hierarchy loads. */
    o = (size_t)snprintf(json, cap, "{" ASSET ",\"nodes\":[");
    for (int i = 0; i < N; i++)
        o += (size_t)(i + 1 < N ? snprintf(json + o, cap - o, "%s{\"children\":[%d]}", i ? "," : "", i + 1)
                                : snprintf(json + o, cap - o, ",{}"));
    snprintf(json + o, cap - o, "]}");
    marey_asset *a;
    marey_error err;
    marey_load_options opts = {0};
    assert_int_equal(marey_gltf_load_memory(json, strlen(json), NULL, "deep.gltf", &opts, &a, &err),
                     MAREY_OK);
    assert_int_equal(a->node_count, N);
    assert_int_equal(a->nodes[N - 1].parent, N - 2);
    marey_asset_free(a);
    free(json);
    /* GLB: a chunk length that lies, a truncated header. */
    uint8_t bin[44];
    tri_bin(bin);
    const char *gj = "{" ASSET ",\"buffers\":[{\"byteLength\":44}],"
                     "\"bufferViews\":[" TRI_VIEWS "],\"accessors\":[" TRI_ACCESSORS "]," TRI_MESH "}";
    size_t n;
    uint8_t *glb = marey_test_glb(gj, &(marey_test_bytes){bin, sizeof bin}, 1, &n);
    uint32_t big = 0x7FFFFFF0u;
    memcpy(glb + 12, &big, 4);
    expect_error_named("lenient_lying_chunk.glb", glb, n, MAREY_ERROR_PARSE, "runs past the end");
    expect_error_named("lenient_truncated.glb", glb, 10, MAREY_ERROR_PARSE, "truncated GLB");
    free(glb);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_buffer_without_uri),
        cmocka_unit_test(test_versions),
        cmocka_unit_test(test_no_position),
        cmocka_unit_test(test_key_times),
        cmocka_unit_test(test_data_uris),
        cmocka_unit_test(test_uri_schemes),
        cmocka_unit_test(test_skinned_node_transform),
        cmocka_unit_test(test_unknown_extensions),
        cmocka_unit_test(test_hostile_kept),
    };
    return marey_test_run(tests, NULL, NULL);
}
