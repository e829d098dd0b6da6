/* glTF loading: small files built here, valid ones checked value by value, and a corpus
 * of broken ones, each of which must give its own error (result code, and the JSON path
 * or message naming the fault), never a crash. */
#include "test_common.h"

#include "marey/gltf.h"

#include <stdlib.h>
#include <string.h>

/* ---- helpers ------------------------------------------------------------------------------ */

/* Formats JSON text; "@BUF@" in it is replaced by the data: URI of `bin`. */
static char *make_json(const void *bin, size_t n, const char *fmt, ...)
{
    char tmp[16384];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(tmp, sizeof tmp, fmt, ap);
    va_end(ap);
    char *b64 = marey_test_base64(bin, n);
    size_t cap = strlen(tmp) + strlen(b64) + 64;
    char *out = malloc(cap);
    assert_non_null(out);
    const char *at = strstr(tmp, "@BUF@");
    if (at)
        snprintf(out, cap, "%.*sdata:application/octet-stream;base64,%s%s", (int)(at - tmp), tmp,
                 b64, at + 5);
    else
        snprintf(out, cap, "%s", tmp);
    free(b64);
    return out;
}

static marey_result load_text(const char *json, marey_asset **out, marey_error *err)
{
    marey_load_options opts = {0};
    opts.quiet = true;
    memset(err, 0, sizeof *err);
    return marey_gltf_load_memory(json, strlen(json), NULL, "test.gltf", &opts, out, err);
}

/* Loading must fail with `code`, and the formatted error (file, path, message) must hold
 * `needle`. */
static void expect_error_bytes(const void *data, size_t size, marey_result code,
                               const char *needle)
{
    marey_load_options opts = {0};
    opts.quiet = true;
    marey_asset *asset = (marey_asset *)1;
    marey_error err;
    marey_result r = marey_gltf_load_memory(data, size, NULL, "bad.gltf", &opts, &asset, &err);
    char msg[1024];
    marey_error_format(&err, msg, sizeof msg);
    if (r != code || !strstr(msg, needle))
        fail_msg("expected %s with \"%s\", got %s: %s", marey_result_string(code), needle,
                 marey_result_string(r), msg);
    assert_null(asset);
    assert_non_null(strstr(msg, "bad.gltf"));
}

static void expect_error(const char *json, marey_result code, const char *needle)
{
    expect_error_bytes(json, strlen(json), code, needle);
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

/* The triangle file with `extra` spliced into the root object and the accessor and view
 * lists replaceable. */
static char *tri_json(const char *accessors, const char *views, const char *extra)
{
    uint8_t bin[44];
    tri_bin(bin);
    return make_json(bin, sizeof bin,
                     "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44}],"
                     "\"bufferViews\":[%s],\"accessors\":[%s],"
                     "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"
                     "\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]%s%s}",
                     views ? views
                           : "{\"buffer\":0,\"byteOffset\":0,\"byteLength\":36},"
                             "{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6}",
                     accessors ? accessors
                               : "{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
                                 "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}",
                     extra ? "," : "", extra ? extra : "");
}

/* ---- valid files --------------------------------------------------------------------------- */

static void test_triangle(void **state)
{
    (void)state;
    char *json = tri_json(NULL, NULL, NULL);
    marey_asset *a;
    marey_error err;
    assert_int_equal(load_text(json, &a, &err), MAREY_OK);
    assert_int_equal(a->format, MAREY_FORMAT_GLTF);
    assert_int_equal(a->node_count, 1);
    assert_int_equal(a->mesh_count, 1);
    const marey_primitive *p = &a->meshes[0].primitives[0];
    assert_int_equal(p->vertex_count, 3);
    assert_int_equal(p->mode, MAREY_PRIMITIVE_TRIANGLES);
    assert_int_equal(p->index_count, 3);
    for (int i = 0; i < 9; i++) assert_near(p->positions[i], tri_pos[i], 0);
    assert_int_equal(p->indices[2], 2);
    assert_int_equal(p->material, -1);
    assert_true(a->nodes[0].in_scene);
    assert_int_equal(a->skeleton.joint_count, 1);
    marey_asset_free(a);
    free(json);
}

/* Every component type, normalised or not, by the spec's dequantisation rules. */
static void test_component_types(void **state)
{
    (void)state;
    uint8_t bin[64];
    memset(bin, 0, sizeof bin);
    int8_t b[3] = {-128, -127, 127};            /* offset 0 */
    uint8_t ub[3] = {0, 128, 255};              /* offset 4 */
    int16_t sh[3] = {-32768, 16384, 32767};     /* offset 8 */
    uint16_t us[3] = {0, 32768, 65535};         /* offset 16 */
    uint32_t ui[3] = {7, 100000, 4000000000u};  /* offset 24 */
    float fl[3] = {1.5f, -2.25f, 1e30f};        /* offset 36 */
    memcpy(bin + 0, b, 3);
    memcpy(bin + 4, ub, 3);
    memcpy(bin + 8, sh, 6);
    memcpy(bin + 16, us, 6);
    memcpy(bin + 24, ui, 12);
    memcpy(bin + 36, fl, 12);
    /* Each accessor is one VEC3 POSITION of one vertex, in its own primitive. */
    char *json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"extensionsUsed\":[\"KHR_mesh_quantization\"],"
        "\"extensionsRequired\":[\"KHR_mesh_quantization\"],"
        "\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":64}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":64}],"
        "\"accessors\":["
        "{\"bufferView\":0,\"byteOffset\":0,\"componentType\":5120,\"normalized\":true,\"count\":1,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":0,\"componentType\":5120,\"count\":1,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":4,\"componentType\":5121,\"normalized\":true,\"count\":1,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":4,\"componentType\":5121,\"count\":1,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":8,\"componentType\":5122,\"normalized\":true,\"count\":1,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":8,\"componentType\":5122,\"count\":1,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":16,\"componentType\":5123,\"normalized\":true,\"count\":1,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":16,\"componentType\":5123,\"count\":1,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":24,\"componentType\":5125,\"count\":1,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":36,\"componentType\":5126,\"count\":1,\"type\":\"VEC3\"}],"
        "\"meshes\":[{\"primitives\":["
        "{\"attributes\":{\"POSITION\":0}},{\"attributes\":{\"POSITION\":1}},"
        "{\"attributes\":{\"POSITION\":2}},{\"attributes\":{\"POSITION\":3}},"
        "{\"attributes\":{\"POSITION\":4}},{\"attributes\":{\"POSITION\":5}},"
        "{\"attributes\":{\"POSITION\":6}},{\"attributes\":{\"POSITION\":7}},"
        "{\"attributes\":{\"POSITION\":8}},{\"attributes\":{\"POSITION\":9}}]}]}");
    marey_asset *a;
    marey_error err;
    assert_int_equal(load_text(json, &a, &err), MAREY_OK);
    assert_int_equal(a->warning_count, 0); /* KHR_mesh_quantization is supported */
    const marey_primitive *p = a->meshes[0].primitives;
    const float *v;
    /* BYTE normalised: max(c / 127, -1), so -128 and -127 both give -1. */
    v = p[0].positions;
    assert_near(v[0], -1, 0);
    assert_near(v[1], -1, 0);
    assert_near(v[2], 1, 0);
    v = p[1].positions;
    assert_near(v[0], -128, 0);
    assert_near(v[2], 127, 0);
    v = p[2].positions; /* c / 255 */
    assert_near(v[0], 0, 0);
    assert_near(v[1], 128.0 / 255.0, 1e-7);
    assert_near(v[2], 1, 0);
    v = p[3].positions;
    assert_near(v[1], 128, 0);
    v = p[4].positions; /* max(c / 32767, -1) */
    assert_near(v[0], -1, 0);
    assert_near(v[1], 16384.0 / 32767.0, 1e-7);
    assert_near(v[2], 1, 0);
    v = p[5].positions;
    assert_near(v[0], -32768, 0);
    v = p[6].positions; /* c / 65535 */
    assert_near(v[1], 32768.0 / 65535.0, 1e-7);
    assert_near(v[2], 1, 0);
    v = p[7].positions;
    assert_near(v[2], 65535, 0);
    v = p[8].positions;
    assert_near(v[0], 7, 0);
    assert_near(v[1], 100000, 0);
    assert_near(v[2], 4e9, 4e9 * 1e-7);
    v = p[9].positions;
    assert_near(v[0], 1.5, 0);
    assert_near(v[1], -2.25, 0);
    assert_near(v[2], 1e30, 1e23);
    marey_asset_free(a);
    free(json);
}

/* Interleaved data: POSITION and NORMAL sharing a view with byteStride 24 (+ 8 bytes of
 * padding per vertex in a second, stride-32 layout); a u32 index buffer. */
static void test_byte_stride(void **state)
{
    (void)state;
    uint8_t bin[32 * 3 + 12];
    memset(bin, 0xAB, sizeof bin);
    for (int v = 0; v < 3; v++) {
        float pos[3] = {(float)v, (float)(10 * v), (float)(-v)};
        float nrm[3] = {0, 0, (float)(v + 1)};
        memcpy(bin + 32 * v, pos, 12);
        memcpy(bin + 32 * v + 12, nrm, 12);
    }
    uint32_t idx[3] = {2, 1, 0};
    memcpy(bin + 96, idx, 12);
    char *json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":108}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":96,\"byteStride\":32},"
        "{\"buffer\":0,\"byteOffset\":96,\"byteLength\":12}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":12,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5125,\"count\":3,\"type\":\"SCALAR\"}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"NORMAL\":1},\"indices\":2,"
        "\"mode\":5}]}]}");
    marey_asset *a;
    marey_error err;
    assert_int_equal(load_text(json, &a, &err), MAREY_OK);
    const marey_primitive *p = &a->meshes[0].primitives[0];
    assert_int_equal(p->mode, MAREY_PRIMITIVE_TRIANGLE_STRIP);
    for (int v = 0; v < 3; v++) {
        assert_near(p->positions[3 * v + 1], 10 * v, 0);
        assert_near(p->positions[3 * v + 2], -v, 0);
        assert_near(p->normals[3 * v + 2], v + 1, 0);
    }
    assert_int_equal(p->indices[0], 2);
    assert_int_equal(p->indices[2], 0);
    /* No scenes: every node counts as shown (here there are none). */
    assert_int_equal(a->node_count, 0);
    marey_asset_free(a);
    free(json);
}

/* Sparse accessors over a base view and over zeros. */
static void test_sparse(void **state)
{
    (void)state;
    uint8_t bin[36 + 4 + 24];
    memcpy(bin, tri_pos, 36);
    uint16_t si[2] = {0, 2};
    memcpy(bin + 36, si, 4);
    float sv[6] = {5, 6, 7, -1, -2, -3};
    memcpy(bin + 40, sv, 24);
    char *json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":64}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":4},"
        "{\"buffer\":0,\"byteOffset\":40,\"byteLength\":24}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","
        "\"sparse\":{\"count\":2,\"indices\":{\"bufferView\":1,\"componentType\":5123},"
        "\"values\":{\"bufferView\":2}}},"
        "{\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","
        "\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":1,\"byteOffset\":2,\"componentType\":5123},"
        "\"values\":{\"bufferView\":2,\"byteOffset\":12}}}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},"
        "\"targets\":[{\"POSITION\":1}]}],\"weights\":[0.5],"
        "\"extras\":{\"targetNames\":[\"smile\"]}}]}");
    marey_asset *a;
    marey_error err;
    assert_int_equal(load_text(json, &a, &err), MAREY_OK);
    const marey_primitive *p = &a->meshes[0].primitives[0];
    const float want[9] = {5, 6, 7, 1, 0, 0, -1, -2, -3};
    for (int i = 0; i < 9; i++) assert_near(p->positions[i], want[i], 0);
    assert_int_equal(p->target_count, 1);
    const float dz[9] = {0, 0, 0, 0, 0, 0, -1, -2, -3};
    for (int i = 0; i < 9; i++) assert_near(p->targets[0].positions[i], dz[i], 0);
    assert_null(p->targets[0].normals);
    assert_string_equal(p->targets[0].name, "smile");
    assert_int_equal(a->meshes[0].weight_count, 1);
    assert_near(a->meshes[0].weights[0], 0.5, 0);
    marey_asset_free(a);
    free(json);
}

/* Matrix nodes keep their matrix and get its TRS; hierarchy, scenes and skins. */
static void test_nodes_scene_skin(void **state)
{
    (void)state;
    /* Two inverse bind matrices (identity and a translation). */
    float ibm[32] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1,
                     1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, -2, 0, 1};
    char *json = make_json(
        ibm, sizeof ibm,
        "{" ASSET ",\"scene\":1,\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":128}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":128}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":2,\"type\":\"MAT4\"}],"
        "\"nodes\":[{\"name\":\"other\"},"
        "{\"name\":\"root\",\"children\":[2],"
        "\"matrix\":[0,2,0,0, -2,0,0,0, 0,0,2,0, 1,2,3,1]},"
        "{\"name\":\"tip\",\"translation\":[0,2,0],\"rotation\":[0,0,0.70710678,0.70710678]}],"
        "\"skins\":[{\"joints\":[1,2],\"inverseBindMatrices\":0,\"skeleton\":1}],"
        "\"scenes\":[{\"nodes\":[0]},{\"nodes\":[1]}]}");
    marey_asset *a;
    marey_error err;
    assert_int_equal(load_text(json, &a, &err), MAREY_OK);
    assert_int_equal(a->node_count, 3);
    assert_false(a->nodes[0].in_scene); /* scene 0 is not the default */
    assert_true(a->nodes[1].in_scene);
    assert_true(a->nodes[2].in_scene); /* inherits from its parent */
    assert_int_equal(a->nodes[2].parent, 1);
    const marey_node *root = &a->nodes[1];
    assert_true(root->has_matrix);
    assert_near(root->matrix.m[1], 2, 0);
    assert_near(root->matrix.m[13], 2, 0);
    const marey_transform *rt = &a->skeleton.rest[root->joint];
    assert_near(rt->translation.x, 1, 1e-6);
    assert_near(rt->translation.z, 3, 1e-6);
    assert_near(rt->scale.x, 2, 1e-6);
    assert_near(rt->scale.y, 2, 1e-6);
    /* 90 degrees about +Z: (0, 0, sin 45, cos 45), up to sign. */
    assert_near(fabs(rt->rotation.z), 0.70710678, 1e-6);
    assert_near(fabs(rt->rotation.w), 0.70710678, 1e-6);
    /* Parents come first in the skeleton. */
    assert_true(a->skeleton.parents[a->nodes[2].joint] == (int32_t)root->joint);
    assert_string_equal(a->skeleton.names[a->nodes[2].joint], "tip");
    assert_int_equal(a->skin_count, 1);
    const marey_skin *s = &a->skins[0];
    assert_int_equal(s->joint_count, 2);
    assert_int_equal(s->joints[0], root->joint);
    assert_int_equal(s->joints[1], a->nodes[2].joint);
    assert_int_equal(s->skeleton_root, (int32_t)root->joint);
    assert_near(s->inverse_bind[1].m[13], -2, 0);
    assert_int_equal(marey_asset_find_node(a, "tip"), 2);
    marey_asset_free(a);
    free(json);
}

/* Animations: STEP, LINEAR and CUBICSPLINE samplers; tangents split out of the triplets. */
static void test_animation(void **state)
{
    (void)state;
    uint8_t bin[8 + 24 + 72 + 32];
    float times[2] = {0.5f, 2.0f};
    float trans[6] = {0, 0, 0, 1, 2, 3};
    /* CUBICSPLINE scale: per key (in, value, out) VEC3s. */
    float cubic[18] = {9, 9, 9, 1, 1, 1, 0.5f, 0, 0, 0, 0, -0.5f, 2, 2, 2, 8, 8, 8};
    float rot[8] = {0, 0, 0, 1, 0, 0, 1, 0};
    memcpy(bin, times, 8);
    memcpy(bin + 8, trans, 24);
    memcpy(bin + 32, cubic, 72);
    memcpy(bin + 104, rot, 32);
    char *json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":136}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":136}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\"},"
        "{\"bufferView\":0,\"byteOffset\":8,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":32,\"componentType\":5126,\"count\":6,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":104,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"}],"
        "\"nodes\":[{\"name\":\"a\"},{\"name\":\"b\"}],"
        "\"animations\":[{\"name\":\"go\",\"samplers\":["
        "{\"input\":0,\"output\":1,\"interpolation\":\"STEP\"},"
        "{\"input\":0,\"output\":2,\"interpolation\":\"CUBICSPLINE\"},"
        "{\"input\":0,\"output\":3}],"
        "\"channels\":[{\"sampler\":0,\"target\":{\"node\":1,\"path\":\"translation\"}},"
        "{\"sampler\":1,\"target\":{\"node\":0,\"path\":\"scale\"}},"
        "{\"sampler\":2,\"target\":{\"node\":1,\"path\":\"rotation\"}},"
        "{\"sampler\":2,\"target\":{\"node\":1,\"path\":\"pointer\"}}]}]}");
    marey_asset *a;
    marey_error err;
    assert_int_equal(load_text(json, &a, &err), MAREY_OK);
    assert_int_equal(a->clip_count, 1);
    const marey_clip *c = &a->clips[0];
    assert_string_equal(c->name, "go");
    assert_near(c->duration, 2.0, 0);
    assert_int_equal(c->track_count, 3); /* the "pointer" channel is skipped */
    assert_int_equal(a->warning_count, 1);
    assert_int_equal(a->warnings[0].code, MAREY_WARNING_UNSUPPORTED);
    assert_string_equal(a->warnings[0].path, "animations[0].channels[3].target.path");
    assert_non_null(strstr(a->warnings[0].message, "pointer"));
    const marey_track *t0 = &c->tracks[0], *t1 = &c->tracks[1], *t2 = &c->tracks[2];
    assert_int_equal(t0->path, MAREY_TRACK_TRANSLATION);
    assert_int_equal(t0->joint, a->nodes[1].joint);
    assert_int_equal(t0->curve.interp, MAREY_INTERP_STEP);
    assert_int_equal(t0->curve.key_count, 2);
    assert_near(t0->curve.times[0], 0.5, 0);
    assert_near(t0->curve.values[5], 3, 0);
    assert_int_equal(t1->path, MAREY_TRACK_SCALE);
    assert_int_equal(t1->curve.interp, MAREY_INTERP_HERMITE);
    assert_near(t1->curve.in_tangents[0], 9, 0);
    assert_near(t1->curve.values[0], 1, 0);
    assert_near(t1->curve.out_tangents[0], 0.5, 0);
    assert_near(t1->curve.in_tangents[5], -0.5, 0);
    assert_near(t1->curve.values[3], 2, 0);
    assert_near(t1->curve.out_tangents[5], 8, 0);
    assert_int_equal(t2->path, MAREY_TRACK_ROTATION);
    assert_int_equal(t2->curve.type, MAREY_CURVE_QUAT);
    assert_int_equal(t2->curve.dim, 4);
    assert_int_equal(t2->curve.interp, MAREY_INTERP_LINEAR);
    /* The shared input accessor is read once. */
    assert_ptr_equal(t0->curve.times, t2->curve.times);
    marey_asset_free(a);
    free(json);
}

/* Skin attributes: JOINTS_0/1 and WEIGHTS_0/1 give 8 influences; weights normalised
 * u8 are dequantised; materials. */
static void test_influences_and_materials(void **state)
{
    (void)state;
    char *json;
    uint8_t data[36 + 12 + 12 + 12 + 12];
    memcpy(data, tri_pos, 36);
    uint8_t joints0[12] = {0, 1, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1};
    uint8_t weights0[12] = {255, 0, 0, 0, 128, 127, 0, 0, 51, 51, 51, 51};
    uint8_t joints1[12] = {1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    uint8_t weights1[12] = {0, 0, 0, 0, 0, 0, 0, 0, 51, 0, 0, 0};
    memcpy(data + 36, joints0, 12);
    memcpy(data + 48, weights0, 12);
    memcpy(data + 60, joints1, 12);
    memcpy(data + 72, weights1, 12);
    json = make_json(
        data, sizeof data,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":84}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":84}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":36,\"componentType\":5121,\"count\":3,\"type\":\"VEC4\"},"
        "{\"bufferView\":0,\"byteOffset\":48,\"componentType\":5121,\"normalized\":true,\"count\":3,\"type\":\"VEC4\"},"
        "{\"bufferView\":0,\"byteOffset\":60,\"componentType\":5121,\"count\":3,\"type\":\"VEC4\"},"
        "{\"bufferView\":0,\"byteOffset\":72,\"componentType\":5121,\"normalized\":true,\"count\":3,\"type\":\"VEC4\"}],"
        "\"materials\":[{\"name\":\"red\",\"pbrMetallicRoughness\":{\"baseColorFactor\":[1,0,0,0.5],"
        "\"metallicFactor\":0.25},\"alphaMode\":\"BLEND\",\"doubleSided\":true,"
        "\"extensions\":{\"KHR_materials_unlit\":{}}},{}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"JOINTS_0\":1,\"WEIGHTS_0\":2,"
        "\"JOINTS_1\":3,\"WEIGHTS_1\":4},\"material\":0}]}],"
        "\"nodes\":[{\"mesh\":0,\"skin\":0},{}],\"skins\":[{\"joints\":[1,0]}],"
        "\"extensionsUsed\":[\"KHR_materials_unlit\"],\"scenes\":[{\"nodes\":[0,1]}]}");
    marey_asset *a;
    marey_error err;
    assert_int_equal(load_text(json, &a, &err), MAREY_OK);
    const marey_primitive *p = &a->meshes[0].primitives[0];
    assert_int_equal(p->influence_count, 8);
    assert_int_equal(p->joints[1], 1);
    assert_int_equal(p->joints[4], 1); /* JOINTS_1 of vertex 0 */
    assert_near(p->weights[8 + 0], 128.0 / 255.0, 1e-7);
    assert_near(p->weights[16 + 4], 0.2, 1e-7);
    assert_near(p->weights[0], 1, 0);
    /* KHR_materials_unlit is honoured: no warning. */
    assert_int_equal(a->warning_count, 0);
    assert_true(a->materials[0].unlit);
    assert_false(a->materials[1].unlit);
    assert_int_equal(a->material_count, 2);
    const marey_material *m = &a->materials[0];
    assert_string_equal(m->name, "red");
    assert_near(m->base_color[0], 1, 0);
    assert_near(m->base_color[3], 0.5, 0);
    assert_near(m->metallic, 0.25, 0);
    assert_near(m->roughness, 1, 0);
    assert_int_equal(m->alpha_mode, MAREY_ALPHA_BLEND);
    assert_true(m->double_sided);
    assert_int_equal(m->base_color_texture.texture, -1);
    assert_near(a->materials[1].base_color[1], 1, 0);
    assert_near(a->materials[1].alpha_cutoff, 0.5, 0);
    assert_int_equal(p->material, 0);
    marey_asset_free(a);
    free(json);
}

static const char glb_json[] =
    "{" ASSET ",\"buffers\":[{\"byteLength\":44}],"
    "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6}],"
    "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
    "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}],"
    "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"
    "\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}]}";

static void test_glb(void **state)
{
    (void)state;
    uint8_t bin[44];
    tri_bin(bin);
    size_t n;
    uint8_t *glb = marey_test_glb(glb_json, &(marey_test_bytes){bin, sizeof bin}, 1, &n);
    marey_asset *a;
    marey_error err;
    marey_load_options opts = {0};
    opts.quiet = true;
    assert_int_equal(marey_gltf_load_memory(glb, n, NULL, "t.glb", &opts, &a, &err), MAREY_OK);
    assert_int_equal(a->format, MAREY_FORMAT_GLB);
    assert_near(a->meshes[0].primitives[0].positions[3], 1, 0);
    marey_asset_free(a);
    free(glb);
}

/* An external .bin beside the .gltf, found through marey_gltf_load_file. */
static void test_external_buffer(void **state)
{
    (void)state;
    char dir[1024], bin_path[1200], gltf_path[1200];
    snprintf(dir, sizeof dir, "%s", marey_test_tmpdir());
    snprintf(bin_path, sizeof bin_path, "%s/tri angle.bin", dir);
    snprintf(gltf_path, sizeof gltf_path, "%s/tri.gltf", dir);
    uint8_t bin[44];
    tri_bin(bin);
    FILE *f = fopen(bin_path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(bin, 1, sizeof bin, f), sizeof bin);
    fclose(f);
    const char *json =
        "{" ASSET ",\"buffers\":[{\"uri\":\"tri%20angle.bin\",\"byteLength\":44}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}],\"nodes\":[{\"mesh\":0}]}";
    f = fopen(gltf_path, "wb");
    assert_non_null(f);
    fputs(json, f);
    fclose(f);
    marey_asset *a;
    marey_error err;
    marey_load_options opts = {0};
    opts.quiet = true;
    assert_int_equal(marey_gltf_load_file(gltf_path, &opts, &a, &err), MAREY_OK);
    assert_near(a->meshes[0].primitives[0].positions[7], 1, 0);
    assert_true(a->nodes[0].in_scene); /* no scenes: shown */
    marey_asset_free(a);
    /* From memory without a base directory, the external buffer is refused. */
    assert_int_equal(marey_gltf_load_memory(json, strlen(json), NULL, "m.gltf", &opts, &a, &err),
                     MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.path, "buffers[0].uri"));
    /* A missing external file is an I/O error naming the buffer. */
    char missing[1200];
    snprintf(missing, sizeof missing, "%s/missing.gltf", dir);
    f = fopen(missing, "wb");
    assert_non_null(f);
    fputs("{" ASSET ",\"buffers\":[{\"uri\":\"nothere.bin\",\"byteLength\":4}]}", f);
    fclose(f);
    assert_int_equal(marey_gltf_load_file(missing, &opts, &a, &err), MAREY_ERROR_IO);
    assert_string_equal(err.path, "buffers[0].uri");
    assert_non_null(strstr(err.message, "nothere.bin"));
    assert_non_null(strstr(err.file, "missing.gltf"));
    /* A .glb file with a bad magic says so. */
    char badglb[1200];
    snprintf(badglb, sizeof badglb, "%s/bad.glb", dir);
    f = fopen(badglb, "wb");
    assert_non_null(f);
    const uint8_t bad_header[20] = {'G', 'L', 'T', 'F', 2, 0, 0, 0, 20, 0, 0, 0};
    assert_int_equal(fwrite(bad_header, 1, sizeof bad_header, f), sizeof bad_header);
    fclose(f);
    assert_int_equal(marey_gltf_load_file(badglb, &opts, &a, &err), MAREY_ERROR_PARSE);
    assert_non_null(strstr(err.message, "bad GLB magic"));
    assert_int_equal(marey_gltf_load_file("/nonexistent/x.gltf", &opts, &a, &err), MAREY_ERROR_IO);
}

/* The memory limit bounds what a file can make the loader allocate. */
static void test_memory_limit(void **state)
{
    (void)state;
    /* 100 million zeros (an accessor without a bufferView) is 1.2 GB of floats. */
    const char *json =
        "{" ASSET ",\"accessors\":[{\"componentType\":5126,\"count\":100000000,\"type\":\"VEC3\"}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}]}";
    marey_load_options opts = {0};
    opts.quiet = true;
    opts.memory_limit = 1 << 20;
    marey_asset *a;
    marey_error err;
    assert_int_equal(marey_gltf_load_memory(json, strlen(json), NULL, "big.gltf", &opts, &a, &err),
                     MAREY_ERROR_LIMIT);
    assert_string_equal(err.path, "meshes[0].primitives[0].attributes.POSITION");
    /* The JSON itself counts: a tiny limit refuses it before parsing. */
    opts.memory_limit = 2048;
    char *tri = tri_json(NULL, NULL, NULL);
    assert_int_equal(marey_gltf_load_memory(tri, strlen(tri), NULL, "t.gltf", &opts, &a, &err),
                     MAREY_ERROR_LIMIT);
    free(tri);
    assert_int_equal(marey_gltf_load_memory(json, strlen(json), NULL, NULL, NULL, NULL, &err),
                     MAREY_ERROR_INVALID_ARGUMENT);
}

/* ---- the broken-file corpus -------------------------------------------------------------- */

static void test_bad_json(void **state)
{
    (void)state;
    const char *json = "{\n  \"asset\": {\"version\": \"2.0\"},\n  \"nodes\": [ {, ]\n}";
    marey_asset *a;
    marey_error err;
    assert_int_equal(load_text(json, &a, &err), MAREY_ERROR_PARSE);
    assert_int_equal(err.line, 3);
    assert_true(err.column > 1);
    expect_error(json, MAREY_ERROR_PARSE, "bad.gltf:3:");
    expect_error("", MAREY_ERROR_PARSE, "invalid JSON");
    expect_error("[1,2]", MAREY_ERROR_INVALID_DATA, "must be an object");
}

static void test_bad_asset(void **state)
{
    (void)state;
    expect_error("{\"nodes\":[]}", MAREY_ERROR_INVALID_DATA, "asset: missing required member");
    expect_error("{\"asset\":{\"version\":\"1.0\"}}", MAREY_ERROR_UNSUPPORTED, "asset.version");
    expect_error("{\"asset\":{}}", MAREY_ERROR_INVALID_DATA, "asset.version: missing required");
#ifdef MAREY_HAVE_DRACO
    /* Built with libdraco the extension is read (tests/io/test_gltf_draco.c): another
     * stands for those marey does not read. */
    expect_error("{" ASSET ",\"extensionsRequired\":[\"EXT_lights_image_based\"]}",
                 MAREY_ERROR_UNSUPPORTED, "extensionsRequired[0]: the file requires extension "
                                          "EXT_lights_image_based");
#else
    expect_error("{" ASSET ",\"extensionsRequired\":[\"KHR_draco_mesh_compression\"]}",
                 MAREY_ERROR_UNSUPPORTED, "extensionsRequired[0]: the file requires extension "
                                          "KHR_draco_mesh_compression");
#endif
}

static void test_bad_glb(void **state)
{
    (void)state;
    uint8_t bin[44];
    tri_bin(bin);
    size_t n;
    uint8_t *glb = marey_test_glb(glb_json, &(marey_test_bytes){bin, sizeof bin}, 1, &n);
    assert_true(n <= 2048);
    /* Truncated: the header promises more than there is. */
    expect_error_bytes(glb, n - 10, MAREY_ERROR_PARSE, "truncated GLB");
    expect_error_bytes(glb, 8, MAREY_ERROR_PARSE, "truncated GLB");
    /* Version 1. */
    uint8_t g2[2048];
    memcpy(g2, glb, n);
    g2[4] = 1;
    expect_error_bytes(g2, n, MAREY_ERROR_UNSUPPORTED, "GLB version 1");
    /* A chunk length past the end. */
    memcpy(g2, glb, n);
    uint32_t big = 100000;
    memcpy(g2 + 12, &big, 4);
    expect_error_bytes(g2, n, MAREY_ERROR_PARSE, "chunk 0 length 100000 runs past the end");
    /* First chunk not JSON. */
    memcpy(g2, glb, n);
    memcpy(g2 + 16, "BIN", 4);
    expect_error_bytes(g2, n, MAREY_ERROR_PARSE, "not JSON");
    /* Buffer 0 without uri and no BIN chunk. */
    size_t m;
    uint8_t *g3 = marey_test_glb(glb_json, NULL, 0, &m);
    expect_error_bytes(g3, m, MAREY_ERROR_INVALID_DATA, "buffers[0]: the buffer has no uri and "
                                                        "the GLB has no BIN chunk");
    /* Header length below 12. */
    memcpy(g2, glb, n);
    uint32_t small = 4;
    memcpy(g2 + 8, &small, 4);
    expect_error_bytes(g2, n, MAREY_ERROR_PARSE, "shorter than the header");
    /* A BIN chunk shorter than the buffer's byteLength. */
    free(g3);
    g3 = marey_test_glb(glb_json, &(marey_test_bytes){bin, 20}, 1, &m);
    expect_error_bytes(g3, m, MAREY_ERROR_INVALID_DATA, "buffer 0 holds 20 bytes but its byteLength is 44");
    free(g3);
    free(glb);
}

static void test_bad_base64(void **state)
{
    (void)state;
    expect_error("{" ASSET ",\"buffers\":[{\"uri\":\"data:application/octet-stream;base64,AAA*AAAA\","
                 "\"byteLength\":6}]}",
                 MAREY_ERROR_INVALID_DATA, "buffers[0].uri: bad base64: character 0x2a at offset 3");
    expect_error("{" ASSET ",\"buffers\":[{\"uri\":\"data:application/octet-stream;base64,AAAAA\","
                 "\"byteLength\":3}]}",
                 MAREY_ERROR_INVALID_DATA, "not a valid encoded length");
    expect_error("{" ASSET ",\"buffers\":[{\"uri\":\"data:application/octet-stream,a%zz\","
                 "\"byteLength\":3}]}",
                 MAREY_ERROR_INVALID_DATA, "buffers[0].uri: bad percent-encoding at offset 1");
    expect_error("{" ASSET ",\"buffers\":[{\"uri\":\"data:application/octet-stream;base64,AAAA\","
                 "\"byteLength\":4}]}",
                 MAREY_ERROR_INVALID_DATA, "buffer 0 holds 3 bytes but its byteLength is 4");
    expect_error("{" ASSET ",\"buffers\":[{\"uri\":\"data:application/octet-stream;base64,AAAA\"}]}",
                 MAREY_ERROR_INVALID_DATA, "buffers[0].byteLength: missing required member");
    expect_error("{" ASSET ",\"buffers\":[{\"uri\":\"http://example.com/a.bin\",\"byteLength\":4}]}",
                 MAREY_ERROR_UNSUPPORTED, "buffers[0].uri: buffer \"http://example.com/a.bin\" is not "
                                          "read: marey reads local files only");
}

static void expect_tri_error(const char *accessors, const char *views, const char *extra,
                             marey_result code, const char *needle)
{
    char *json = tri_json(accessors, views, extra);
    expect_error(json, code, needle);
    free(json);
}

#define POS_OK "{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}"
#define IDX_OK "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}"

static void test_bad_accessors(void **state)
{
    (void)state;
    /* An index past the accessor list. */
    expect_tri_error(POS_OK, NULL, NULL, MAREY_ERROR_INVALID_DATA,
                     "meshes[0].primitives[0].indices: accessors index 1 is out of range (1 accessors)");
    /* Past the end of its view: 4 vec3 in 36 bytes. */
    expect_tri_error("{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"}," IDX_OK,
                     NULL, NULL, MAREY_ERROR_INVALID_DATA,
                     "meshes[0].primitives[0].attributes.POSITION: accessor 0 reads past buffer 0");
    /* The same through byteOffset. */
    expect_tri_error("{\"bufferView\":0,\"byteOffset\":4,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}," IDX_OK,
                     NULL, NULL, MAREY_ERROR_INVALID_DATA, "accessor 0 reads past buffer 0");
    /* A bad component type. */
    expect_tri_error("{\"bufferView\":0,\"componentType\":5124,\"count\":3,\"type\":\"VEC3\"}," IDX_OK,
                     NULL, NULL, MAREY_ERROR_INVALID_DATA,
                     "accessors[0].componentType: bad componentType 5124");
    /* A bad type. */
    expect_tri_error("{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC5\"}," IDX_OK,
                     NULL, NULL, MAREY_ERROR_INVALID_DATA, "accessors[0].type: bad type \"VEC5\"");
    /* A negative count, a zero count, a missing count, a huge count. */
    expect_tri_error("{\"bufferView\":0,\"componentType\":5126,\"count\":-3,\"type\":\"VEC3\"}," IDX_OK,
                     NULL, NULL, MAREY_ERROR_INVALID_DATA, "accessors[0].count: negative value -3");
    expect_tri_error("{\"bufferView\":0,\"componentType\":5126,\"count\":0,\"type\":\"VEC3\"}," IDX_OK,
                     NULL, NULL, MAREY_ERROR_INVALID_DATA, "accessors[0].count: count must be at least 1");
    expect_tri_error("{\"bufferView\":0,\"componentType\":5126,\"type\":\"VEC3\"}," IDX_OK, NULL, NULL,
                     MAREY_ERROR_INVALID_DATA, "accessors[0].count: missing required member");
    expect_tri_error("{\"bufferView\":0,\"componentType\":5126,\"count\":1e12,\"type\":\"VEC3\"}," IDX_OK,
                     NULL, NULL, MAREY_ERROR_LIMIT, "accessors[0].count: value 1000000000000 is too large");
    expect_tri_error("{\"bufferView\":0,\"componentType\":5126,\"count\":2.5,\"type\":\"VEC3\"}," IDX_OK,
                     NULL, NULL, MAREY_ERROR_INVALID_DATA, "accessors[0].count: expected an integer");
    /* A normalised float. */
    expect_tri_error("{\"bufferView\":0,\"componentType\":5126,\"normalized\":true,\"count\":3,\"type\":\"VEC3\"}," IDX_OK,
                     NULL, NULL, MAREY_ERROR_INVALID_DATA, "a FLOAT accessor cannot be normalized");
    /* The wrong type for the attribute. */
    expect_tri_error("{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC2\"}," IDX_OK,
                     NULL, NULL, MAREY_ERROR_INVALID_DATA, "accessor 0 has type VEC2, expected VEC3");
    /* Float indices. */
    expect_tri_error(POS_OK ",{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"SCALAR\"}",
                     NULL, NULL, MAREY_ERROR_INVALID_DATA, "indices must be unsigned integers");
    /* A bufferView index out of range. */
    expect_tri_error("{\"bufferView\":9,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}," IDX_OK,
                     NULL, NULL, MAREY_ERROR_INVALID_DATA, "accessors[0].bufferView: bufferViews index 9 is out of range");
}

static void test_bad_views(void **state)
{
    (void)state;
    expect_tri_error(NULL, "{\"buffer\":0,\"byteLength\":36,\"byteStride\":6},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6}",
                     NULL, MAREY_ERROR_INVALID_DATA, "bufferViews[0].byteStride: bad byteStride 6");
    expect_tri_error(NULL, "{\"buffer\":0,\"byteLength\":36,\"byteStride\":8},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6}",
                     NULL, MAREY_ERROR_INVALID_DATA, "has byteStride 8, smaller than one VEC3 FLOAT element (12 bytes)");
    expect_tri_error(NULL, "{\"buffer\":0,\"byteOffset\":20,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6}",
                     NULL, MAREY_ERROR_INVALID_DATA, "bufferViews[0]: bytes [20, 56) lie past the end of buffer 0");
    expect_tri_error(NULL, "{\"buffer\":3,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6}",
                     NULL, MAREY_ERROR_INVALID_DATA, "bufferViews[0].buffer: buffers index 3 is out of range");
    expect_tri_error(NULL, "{\"buffer\":0},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6}",
                     NULL, MAREY_ERROR_INVALID_DATA, "bufferViews[0].byteLength: missing required member");
}

static void test_bad_sparse(void **state)
{
    (void)state;
    /* Index 5 in a 3-element accessor (the index bytes come from the u16 index view). */
    uint8_t bin[36 + 8 + 12];
    memcpy(bin, tri_pos, 36);
    uint16_t si[2] = {5, 0};
    memcpy(bin + 36, si, 4);
    memset(bin + 40, 0, 16);
    char *json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":56}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":4},"
        "{\"buffer\":0,\"byteOffset\":44,\"byteLength\":12}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","
        "\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":1,\"componentType\":5123},"
        "\"values\":{\"bufferView\":2}}}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}]}");
    expect_error(json, MAREY_ERROR_INVALID_DATA,
                 "accessors[0].sparse.indices: sparse index 5 (entry 0) is out of range");
    free(json);
    /* Sparse values past their view; a sparse count above the accessor's. */
    json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":56}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":4},"
        "{\"buffer\":0,\"byteOffset\":44,\"byteLength\":12}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","
        "\"sparse\":{\"count\":2,\"indices\":{\"bufferView\":1,\"componentType\":5123},"
        "\"values\":{\"bufferView\":2}}},"
        "{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","
        "\"sparse\":{\"count\":4,\"indices\":{\"bufferView\":1,\"componentType\":5123},"
        "\"values\":{\"bufferView\":2}}}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":%d}}]}]}",
        0);
    expect_error(json, MAREY_ERROR_INVALID_DATA,
                 "accessors[0].sparse.values: 2 sparse values read past buffer 0");
    free(json);
    json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":56}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","
        "\"sparse\":{\"count\":4,\"indices\":{\"bufferView\":0,\"componentType\":5123},"
        "\"values\":{\"bufferView\":0}}}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}]}");
    expect_error(json, MAREY_ERROR_INVALID_DATA, "accessors[0].sparse.count: sparse count 4 must be in [1, 3]");
    free(json);
    json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":56}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","
        "\"sparse\":{\"count\":1,\"indices\":{\"bufferView\":0,\"componentType\":5126},"
        "\"values\":{\"bufferView\":0}}}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}]}");
    expect_error(json, MAREY_ERROR_INVALID_DATA, "bad sparse index componentType 5126");
    free(json);
}

static void test_bad_nodes(void **state)
{
    (void)state;
    /* A cycle 0 -> 1 -> 0. */
    expect_error("{" ASSET ",\"nodes\":[{\"children\":[1]},{\"children\":[0]}]}",
                 MAREY_ERROR_INVALID_DATA, "nodes: the node hierarchy has a cycle");
    /* A node that is its own child. */
    expect_error("{" ASSET ",\"nodes\":[{\"children\":[0]}]}", MAREY_ERROR_INVALID_DATA,
                 "nodes[0].children[0]: node 0 is its own child");
    /* Two parents. */
    expect_error("{" ASSET ",\"nodes\":[{\"children\":[2]},{\"children\":[2]},{}]}",
                 MAREY_ERROR_INVALID_DATA, "nodes[1].children[0]: node 2 already has parent 0");
    /* A child out of range. */
    expect_error("{" ASSET ",\"nodes\":[{\"children\":[7]}]}", MAREY_ERROR_INVALID_DATA,
                 "nodes[0].children[0]: nodes index 7 is out of range (1 nodes)");
    /* A mesh index out of range. */
    expect_error("{" ASSET ",\"nodes\":[{\"mesh\":0}]}", MAREY_ERROR_INVALID_DATA,
                 "nodes[0].mesh: meshes index 0 is out of range (0 meshes)");
    /* A bad matrix and a bad rotation. */
    expect_error("{" ASSET ",\"nodes\":[{\"matrix\":[1,0,0]}]}", MAREY_ERROR_INVALID_DATA,
                 "nodes[0].matrix: expected an array of 16 numbers");
    expect_error("{" ASSET ",\"nodes\":[{\"rotation\":[0,0,\"x\",1]}]}", MAREY_ERROR_INVALID_DATA,
                 "nodes[0].rotation[2]: expected a number");
    expect_error("{" ASSET ",\"nodes\":[{\"matrix\":[1,0,0,1, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]}",
                 MAREY_ERROR_INVALID_DATA, "nodes[0].matrix: the matrix is not affine");
    /* Scenes naming a node that does not exist; a default scene out of range. */
    expect_error("{" ASSET ",\"nodes\":[{}],\"scenes\":[{\"nodes\":[3]}]}", MAREY_ERROR_INVALID_DATA,
                 "scenes[0].nodes[0]: nodes index 3 is out of range (1 nodes)");
    expect_error("{" ASSET ",\"nodes\":[{}],\"scene\":2,\"scenes\":[{\"nodes\":[0]}]}",
                 MAREY_ERROR_INVALID_DATA, "scene: scenes index 2 is out of range");
    expect_error("{" ASSET ",\"nodes\":{}}", MAREY_ERROR_INVALID_DATA, "nodes: expected an array");
    expect_error("{" ASSET ",\"nodes\":[3]}", MAREY_ERROR_INVALID_DATA, "nodes[0]: expected an object");
}

static void test_bad_skins(void **state)
{
    (void)state;
    expect_error("{" ASSET ",\"nodes\":[{}],\"skins\":[{\"joints\":[0,4]}]}", MAREY_ERROR_INVALID_DATA,
                 "skins[0].joints[1]: nodes index 4 is out of range (1 nodes)");
    expect_error("{" ASSET ",\"nodes\":[{}],\"skins\":[{}]}", MAREY_ERROR_INVALID_DATA,
                 "skins[0].joints: missing required member");
    expect_error("{" ASSET ",\"nodes\":[{\"skin\":1}],\"skins\":[{\"joints\":[0]}]}",
                 MAREY_ERROR_INVALID_DATA, "nodes[0].skin: skins index 1 is out of range");
    /* Too few inverse bind matrices. */
    float ibm[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    char *json = make_json(
        ibm, sizeof ibm,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":64}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":64}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":1,\"type\":\"MAT4\"}],"
        "\"nodes\":[{},{}],\"skins\":[{\"joints\":[0,1],\"inverseBindMatrices\":0}]}");
    expect_error(json, MAREY_ERROR_INVALID_DATA,
                 "skins[0].inverseBindMatrices: accessor 0 has 1 matrices for 2 joints");
    free(json);
    /* A weighted vertex using a joint the skin does not have. */
    uint8_t data[36 + 12 + 12];
    memcpy(data, tri_pos, 36);
    uint8_t joints[12] = {0, 0, 0, 0, 3, 0, 0, 0, 0, 0, 0, 0};
    uint8_t weights[12] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 0, 0, 0};
    memcpy(data + 36, joints, 12);
    memcpy(data + 48, weights, 12);
    const char *fmt =
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":60}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":60}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":36,\"componentType\":%d,\"count\":3,\"type\":\"VEC4\"},"
        "{\"bufferView\":0,\"byteOffset\":48,\"componentType\":5121,\"normalized\":true,\"count\":3,\"type\":\"VEC4\"}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"JOINTS_0\":1%s}}]}],"
        "\"nodes\":[{\"mesh\":0,\"skin\":0},{}],\"skins\":[{\"joints\":[1]}]}";
    json = make_json(data, sizeof data, fmt, 5121, ",\"WEIGHTS_0\":2");
    expect_error(json, MAREY_ERROR_INVALID_DATA,
                 "meshes[0].primitives[0].attributes.JOINTS_0: vertex 1 uses joint 3 but skin 0");
    free(json);
    json = make_json(data, sizeof data, fmt, 5121, "");
    expect_error(json, MAREY_ERROR_INVALID_DATA, "attributes.JOINTS_0: JOINTS_0 without WEIGHTS_0");
    free(json);
    json = make_json(data, sizeof data, fmt, 5122, ",\"WEIGHTS_0\":2");
    expect_error(json, MAREY_ERROR_INVALID_DATA, "joints must be UNSIGNED_BYTE or UNSIGNED_SHORT");
    free(json);
}

static void test_bad_meshes(void **state)
{
    (void)state;
    expect_error("{" ASSET ",\"meshes\":[{}]}", MAREY_ERROR_INVALID_DATA,
                 "meshes[0].primitives: missing required member");
    expect_error("{" ASSET ",\"meshes\":[{\"primitives\":[]}]}", MAREY_ERROR_INVALID_DATA,
                 "meshes[0].primitives: the array is empty");
    expect_error("{" ASSET ",\"meshes\":[{\"primitives\":[{}]}]}", MAREY_ERROR_INVALID_DATA,
                 "meshes[0].primitives[0].attributes: missing required member");
    /* Without POSITION a primitive loads (tests/io/test_gltf_lenient.c); its attributes
     * are still checked. */
    expect_error("{" ASSET ",\"meshes\":[{\"primitives\":[{\"attributes\":{\"NORMAL\":0}}]}]}",
                 MAREY_ERROR_INVALID_DATA,
                 "meshes[0].primitives[0].attributes.NORMAL: accessors index 0 is out of range");
    /* An index value past the vertices. */
    uint8_t bin[44];
    tri_bin(bin);
    bin[38] = 9;
    char *json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6}],"
        "\"accessors\":[" POS_OK "," IDX_OK "],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":%d}]}]}",
        4);
    expect_error(json, MAREY_ERROR_INVALID_DATA,
                 "meshes[0].primitives[0].indices: index 9 (entry 1 of accessor 1) is out of range (3 vertices)");
    free(json);
    tri_bin(bin);
    json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6}],"
        "\"accessors\":[" POS_OK "," IDX_OK "],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":%d}]}]}",
        9);
    expect_error(json, MAREY_ERROR_INVALID_DATA, "meshes[0].primitives[0].mode: bad primitive mode 9");
    free(json);
    /* Attribute counts that disagree, morph weights that do not match the targets. */
    json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36}],"
        "\"accessors\":[" POS_OK ",{\"bufferView\":0,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"NORMAL\":1}}]}]}");
    expect_error(json, MAREY_ERROR_INVALID_DATA,
                 "attributes.NORMAL: accessor 1 has 2 elements but the primitive has 3 vertices");
    free(json);
    json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36}],"
        "\"accessors\":[" POS_OK "],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"targets\":[{\"POSITION\":0}]}],"
        "\"weights\":[0,1]}]}");
    expect_error(json, MAREY_ERROR_INVALID_DATA, "meshes[0].weights: 2 weights for 1 morph targets");
    free(json);
    json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":44}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36}],"
        "\"accessors\":[" POS_OK "],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"material\":2}]}]}");
    expect_error(json, MAREY_ERROR_INVALID_DATA, "meshes[0].primitives[0].material: materials index 2 is out of range");
    free(json);
    expect_error("{" ASSET ",\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}]}",
                 MAREY_ERROR_INVALID_DATA,
                 "materials[0].pbrMetallicRoughness.baseColorTexture.index: textures index 0 is out of range");
}

static char *anim_json(const char *sampler, const char *target, int out_count, const char *out_type,
                       bool bad_times)
{
    float data[12] = {0, 0.5f, 1, 0, 0, 0, 1, 1, 1, 2, 2, 2};
    if (bad_times) {
        data[1] = 1;
        data[2] = 0.5f;
    }
    return make_json(
        data, sizeof data,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":48}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":48}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"SCALAR\"},"
        "{\"bufferView\":0,\"byteOffset\":12,\"componentType\":5126,\"count\":%d,\"type\":\"%s\"}],"
        "\"nodes\":[{}],\"animations\":[{\"samplers\":[%s],\"channels\":[{\"sampler\":0,\"target\":%s}]}]}",
        out_count, out_type, sampler, target);
}

static void expect_anim_error(const char *sampler, const char *target, int out_count,
                              const char *out_type, marey_result code, const char *needle)
{
    char *json = anim_json(sampler, target, out_count, out_type, false);
    expect_error(json, code, needle);
    free(json);
}

static void test_bad_animations(void **state)
{
    (void)state;
    /* Times 0, 1, 0.5: not increasing. */
    char *bad = anim_json("{\"input\":0,\"output\":1}", "{\"node\":0,\"path\":\"translation\"}", 3,
                          "VEC3", true);
    expect_error(bad, MAREY_ERROR_INVALID_DATA,
                 "animations[0].samplers[0].input: key times must increase: key 2 (0.5) follows 1");
    free(bad);
    expect_anim_error("{\"input\":0,\"output\":1,\"interpolation\":\"CUBIC\"}",
                      "{\"node\":0,\"path\":\"translation\"}", 3, "VEC3", MAREY_ERROR_INVALID_DATA,
                      "animations[0].samplers[0].interpolation: unknown interpolation \"CUBIC\"");
    expect_anim_error("{\"input\":1,\"output\":1}", "{\"node\":0,\"path\":\"translation\"}", 3, "VEC3",
                      MAREY_ERROR_INVALID_DATA, "key times must be FLOAT SCALAR");
    expect_anim_error("{\"input\":0,\"output\":1}", "{\"node\":0,\"path\":\"rotation\"}", 3, "VEC3",
                      MAREY_ERROR_INVALID_DATA,
                      "animations[0].samplers[0].output: accessor 1 has type VEC3, expected VEC4");
    expect_anim_error("{\"input\":0,\"output\":7}", "{\"node\":0,\"path\":\"scale\"}", 3, "VEC3",
                      MAREY_ERROR_INVALID_DATA, "animations[0].samplers[0].output: accessors index 7");
    expect_anim_error("{\"input\":0,\"output\":1}", "{\"node\":5,\"path\":\"scale\"}", 3, "VEC3",
                      MAREY_ERROR_INVALID_DATA,
                      "animations[0].channels[0].target.node: nodes index 5 is out of range");
    expect_anim_error("{\"input\":0,\"output\":1}", "{\"node\":0,\"path\":\"weights\"}", 3, "SCALAR",
                      MAREY_ERROR_INVALID_DATA, "a weights channel on node 0, which has no mesh");
    expect_anim_error("{\"input\":0,\"output\":1}", "{\"node\":0}", 3, "VEC3",
                      MAREY_ERROR_INVALID_DATA, "animations[0].channels[0].target.path: missing required");
    /* CUBICSPLINE needs three elements per key. */
    float data[12] = {0, 1, 2, 0, 0, 0, 1, 1, 1, 2, 2, 2};
    char *json = make_json(
        data, sizeof data,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":48}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":48}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"SCALAR\"},"
        "{\"bufferView\":0,\"byteOffset\":12,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}],"
        "\"nodes\":[{}],\"animations\":[{\"samplers\":[{\"input\":0,\"output\":1,"
        "\"interpolation\":\"CUBICSPLINE\"}],\"channels\":[{\"sampler\":0,"
        "\"target\":{\"node\":0,\"path\":\"translation\"}}]}]}");
    expect_error(json, MAREY_ERROR_INVALID_DATA,
                 "accessor 1 has 3 elements; 3 keys (CUBICSPLINE: in-tangent, value, out-tangent) of VEC3 need 9");
    free(json);
    expect_error("{" ASSET ",\"nodes\":[{}],\"animations\":[{\"samplers\":[],\"channels\":[]}]}",
                 MAREY_ERROR_INVALID_DATA, "animations[0].samplers: the array is empty");
    expect_error("{" ASSET ",\"nodes\":[{}],\"animations\":[{\"samplers\":[{}],\"channels\":[]}]}",
                 MAREY_ERROR_INVALID_DATA, "animations[0].channels: the array is empty");
    expect_error("{" ASSET ",\"nodes\":[{}],\"animations\":[{\"samplers\":[{}],"
                 "\"channels\":[{\"sampler\":3,\"target\":{\"node\":0,\"path\":\"scale\"}}]}]}",
                 MAREY_ERROR_INVALID_DATA, "animations[0].channels[0].sampler: samplers index 3");
}

/* Cameras (glTF 2.0 §5.12): both types, optional fields at their defaults, node.camera. */
static void test_cameras(void **state)
{
    (void)state;
    const char *json =
        "{" ASSET ",\"cameras\":["
        "{\"name\":\"lens\",\"type\":\"perspective\",\"perspective\":"
        "{\"yfov\":0.6,\"aspectRatio\":1.5,\"znear\":0.01,\"zfar\":100}},"
        "{\"type\":\"perspective\",\"perspective\":{\"yfov\":1.0,\"znear\":0.1}},"
        "{\"type\":\"orthographic\",\"orthographic\":"
        "{\"xmag\":2,\"ymag\":-1.5,\"znear\":0,\"zfar\":50}}],"
        "\"nodes\":[{\"name\":\"rig\",\"children\":[1]},"
        "{\"name\":\"cam\",\"camera\":2,\"translation\":[0,1,5]},{\"camera\":0}]}";
    marey_asset *a;
    marey_error err;
    assert_int_equal(load_text(json, &a, &err), MAREY_OK);
    assert_int_equal(a->camera_count, 3);
    const marey_camera_info *c0 = &a->cameras[0];
    assert_string_equal(c0->name, "lens");
    assert_int_equal(c0->type, MAREY_CAMERA_PERSPECTIVE);
    assert_near(c0->yfov, 0.6, 1e-7);
    assert_near(c0->aspect_ratio, 1.5, 0);
    assert_near(c0->znear, 0.01, 1e-9);
    assert_near(c0->zfar, 100, 0);
    /* Absent aspectRatio and zfar read as 0 (the viewer's aspect, an infinite far plane). */
    assert_null(a->cameras[1].name);
    assert_near(a->cameras[1].aspect_ratio, 0, 0);
    assert_near(a->cameras[1].zfar, 0, 0);
    const marey_camera_info *c2 = &a->cameras[2];
    assert_int_equal(c2->type, MAREY_CAMERA_ORTHOGRAPHIC);
    assert_near(c2->xmag, 2, 0);
    assert_near(c2->ymag, -1.5, 0); /* negative magnifications are allowed, zero is not */
    assert_near(c2->zfar, 50, 0);
    assert_int_equal(a->nodes[0].camera, -1);
    assert_int_equal(a->nodes[1].camera, 2);
    assert_int_equal(a->nodes[2].camera, 0);
    assert_null(marey_asset_node_camera(a, 0));
    assert_ptr_equal(marey_asset_node_camera(a, 1), c2);
    assert_ptr_equal(marey_asset_node_camera(a, 2), c0);
    assert_null(marey_asset_node_camera(a, 3)); /* out of range */
    marey_asset_free(a);
    /* A file without cameras: none, and every node at -1. */
    assert_int_equal(load_text("{" ASSET ",\"nodes\":[{}]}", &a, &err), MAREY_OK);
    assert_int_equal(a->camera_count, 0);
    assert_int_equal(a->nodes[0].camera, -1);
    marey_asset_free(a);
}

static void test_bad_cameras(void **state)
{
    (void)state;
    expect_error("{" ASSET ",\"cameras\":[{\"type\":\"perspective\",\"perspective\":"
                 "{\"yfov\":0,\"znear\":0.1}}]}",
                 MAREY_ERROR_INVALID_DATA, "cameras[0].perspective.yfov: must be > 0");
    expect_error("{" ASSET ",\"cameras\":[{\"type\":\"perspective\",\"perspective\":"
                 "{\"yfov\":1}}]}",
                 MAREY_ERROR_INVALID_DATA, "cameras[0].perspective.znear: missing required member");
    expect_error("{" ASSET ",\"cameras\":[{\"type\":\"perspective\",\"perspective\":"
                 "{\"yfov\":1,\"znear\":1,\"zfar\":0.5}}]}",
                 MAREY_ERROR_INVALID_DATA, "cameras[0].perspective.zfar: must be > znear");
    expect_error("{" ASSET ",\"cameras\":[{\"type\":\"fisheye\"}]}", MAREY_ERROR_INVALID_DATA,
                 "cameras[0].type: unknown camera type \"fisheye\"");
    expect_error("{" ASSET ",\"cameras\":[{\"perspective\":{\"yfov\":1,\"znear\":1}}]}",
                 MAREY_ERROR_INVALID_DATA, "cameras[0].type: missing required member");
    expect_error("{" ASSET ",\"cameras\":[{\"type\":\"orthographic\"}]}", MAREY_ERROR_INVALID_DATA,
                 "cameras[0].orthographic: missing required member");
    expect_error("{" ASSET ",\"cameras\":[{\"type\":\"orthographic\",\"orthographic\":"
                 "{\"xmag\":0,\"ymag\":1,\"znear\":0,\"zfar\":1}}]}",
                 MAREY_ERROR_INVALID_DATA, "cameras[0].orthographic.xmag: must not be zero");
    expect_error("{" ASSET ",\"cameras\":[{\"type\":\"perspective\",\"perspective\":"
                 "{\"yfov\":1,\"znear\":0.1}}],\"nodes\":[{\"camera\":1}]}",
                 MAREY_ERROR_INVALID_DATA, "nodes[0].camera: cameras index 1 is out of range (1 cameras)");
}


/* ---- images, samplers, textures, materials ---------------------------------------------------
 * io never decodes images, so any bytes serve: what matters is that they arrive intact and
 * that their MIME type is the file's or their signature's. */

static const uint8_t fake_png[12] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 1, 2, 3, 4};
static const uint8_t fake_ktx2[13] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB,
                                      0x0D, 0x0A, 0x1A, 0x0A, 7};

static bool has_warning(const marey_asset *a, const char *path, const char *needle)
{
    for (uint32_t i = 0; i < a->warning_count; i++)
        if ((!path || (a->warnings[i].path && !strcmp(a->warnings[i].path, path))) &&
            strstr(a->warnings[i].message, needle))
            return true;
    return false;
}

static void print_warnings(const marey_asset *a)
{
    for (uint32_t i = 0; i < a->warning_count; i++)
        print_message("warning %u: %s: %s\n", i, a->warnings[i].path ? a->warnings[i].path : "",
                      a->warnings[i].message);
}

/* The triangle's buffer (44 bytes) followed by: TEXCOORD_0 (3 × VEC2 float, 24 bytes),
 * TEXCOORD_1 (24 bytes), COLOR_0 as normalised UNSIGNED_BYTE VEC3 with a stride of 4 (12 bytes),
 * the fake PNG (12 bytes). */
#define TEX_BIN_SIZE (44 + 24 + 24 + 12 + 12)
static void tex_bin(uint8_t bin[TEX_BIN_SIZE])
{
    tri_bin(bin);
    const float uv0[6] = {0, 0, 1, 0, 0, 1}, uv1[6] = {0.5f, 0.5f, 0.25f, 0.75f, 1, 1};
    memcpy(bin + 44, uv0, 24);
    memcpy(bin + 68, uv1, 24);
    const uint8_t col[12] = {255, 0, 0, 0, 0, 255, 0, 0, 0, 0, 51, 0};
    memcpy(bin + 92, col, 12);
    memcpy(bin + 104, fake_png, 12);
}

#define TEX_VIEWS                                                                              \
    "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,"       \
    "\"byteLength\":6},{\"buffer\":0,\"byteOffset\":44,\"byteLength\":48},"   \
    "{\"buffer\":0,\"byteOffset\":104,\"byteLength\":12},"                                 \
    "{\"buffer\":0,\"byteOffset\":92,\"byteLength\":12,\"byteStride\":4}],"
#define TEX_ACCESSORS                                                                          \
    "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"  \
    "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"},"              \
    "{\"bufferView\":2,\"componentType\":5126,\"count\":3,\"type\":\"VEC2\"},"                \
    "{\"bufferView\":2,\"byteOffset\":24,\"componentType\":5126,\"count\":3,\"type\":\"VEC2\"}," \
    "{\"bufferView\":4,\"componentType\":5121,\"normalized\":true,"                        \
    "\"count\":3,\"type\":\"VEC3\"}],"

static void test_textures(void **state)
{
    (void)state;
    uint8_t bin[TEX_BIN_SIZE];
    tex_bin(bin);
    char *png64 = marey_test_base64(fake_png, sizeof fake_png);
    char *ktx64 = marey_test_base64(fake_ktx2, sizeof fake_ktx2);
    char *json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":%d}]," TEX_VIEWS TEX_ACCESSORS
        "\"images\":[{\"bufferView\":3,\"mimeType\":\"image/png\",\"name\":\"view\"},"
        "{\"uri\":\"data:application/octet-stream;base64,%s\"},"
        "{\"uri\":\"data:image/jpeg,%%FF%%D8%%FFab%%20c\"},"
        "{\"uri\":\"http://example.com/far.png\"},"
        "{\"uri\":\"../up.png\"},"
        "{\"uri\":\"beside.png\"},"
        "{\"uri\":\"data:image/ktx2;base64,%s\"},"
        "{\"uri\":\"data:image/png;base64,@@@@\"}],"
        "\"samplers\":[{\"magFilter\":9728,\"minFilter\":9984,\"wrapS\":33071,\"wrapT\":33648},"
        "{},{\"magFilter\":9987,\"wrapS\":1}],"
        "\"textures\":[{\"source\":0,\"sampler\":0},{\"source\":1},{},"
        "{\"source\":2,\"extensions\":{\"KHR_texture_basisu\":{\"source\":6}}},"
        "{\"extensions\":{\"EXT_texture_webp\":{\"source\":6}}},"
        "{\"source\":6,\"extensions\":{\"EXT_texture_webp\":{\"source\":1}}}],"
        "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0,"
        "\"extensions\":{\"KHR_texture_transform\":{\"offset\":[0.5,0.25],\"rotation\":1.5,"
        "\"scale\":[2,3],\"texCoord\":1}}},\"metallicRoughnessTexture\":{\"index\":1,\"texCoord\":1}},"
        "\"normalTexture\":{\"index\":2,\"scale\":0.5},\"occlusionTexture\":{\"index\":3,"
        "\"strength\":0.25},\"emissiveTexture\":{\"index\":4,\"texCoord\":2},"
        "\"emissiveFactor\":[1,0.5,0.25],\"alphaMode\":\"MASK\",\"alphaCutoff\":0.3,"
        "\"extensions\":{\"KHR_materials_emissive_strength\":{\"emissiveStrength\":4},"
        "\"KHR_materials_unlit\":{}}},{}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":2,"
        "\"TEXCOORD_1\":3,\"COLOR_0\":4,\"TEXCOORD_2\":2},\"indices\":1,\"material\":0}]}],"
        "\"nodes\":[{\"mesh\":0}],"
        "\"extensionsUsed\":[\"KHR_texture_transform\",\"KHR_materials_unlit\","
        "\"KHR_materials_emissive_strength\",\"KHR_texture_basisu\",\"EXT_texture_webp\","
        "\"KHR_materials_sheen\"]}",
        TEX_BIN_SIZE, png64, ktx64);
    free(png64);
    free(ktx64);
    marey_asset *a;
    marey_error err;
    if (load_text(json, &a, &err) != MAREY_OK) fail_msg("%s: %s", err.path, err.message);
    print_warnings(a);
    /* Images: bytes intact, MIME types from the file, the data: URI or the signature. */
    assert_int_equal(a->image_count, 8);
    assert_string_equal(a->images[0].name, "view");
    assert_int_equal(a->images[0].size, sizeof fake_png);
    assert_memory_equal(a->images[0].data, fake_png, sizeof fake_png);
    assert_string_equal(a->images[0].mime_type, "image/png");
    assert_null(a->images[0].uri);
    assert_int_equal(a->images[1].size, sizeof fake_png);
    assert_memory_equal(a->images[1].data, fake_png, sizeof fake_png);
    assert_string_equal(a->images[1].mime_type, "image/png"); /* sniffed */
    assert_int_equal(a->images[2].size, 7);
    assert_memory_equal(a->images[2].data, "\xFF\xD8\xFF" "ab c", 7);
    assert_string_equal(a->images[2].mime_type, "image/jpeg");
    /* Not read: a URI with a scheme, one leaving the directory, a file without a base
     * directory, bad base64. Each is a warning at its uri, and the asset loads. */
    for (int k = 3; k <= 7; k++)
        if (k != 6) assert_null(a->images[k].data);
    assert_true(has_warning(a, "images[3].uri", "http://example.com/far.png"));
    assert_true(has_warning(a, "images[4].uri", "\"..\""));
    assert_true(has_warning(a, "images[5].uri", "no base directory"));
    assert_true(has_warning(a, "images[7].uri", "bad base64"));
    assert_string_equal(a->images[3].uri, "http://example.com/far.png");
    assert_string_equal(a->images[5].uri, "beside.png");
    assert_string_equal(a->images[6].mime_type, "image/ktx2");
    assert_string_equal(a->images[7].mime_type, "image/png"); /* the data: URI's own */
    /* Samplers: GL enums mapped; an unknown value is a warning and the default. */
    assert_int_equal(a->sampler_count, 3);
    assert_int_equal(a->samplers[0].mag_filter, MAREY_FILTER_NEAREST);
    assert_int_equal(a->samplers[0].min_filter, MAREY_FILTER_NEAREST_MIPMAP_NEAREST);
    assert_int_equal(a->samplers[0].wrap_s, MAREY_WRAP_CLAMP_TO_EDGE);
    assert_int_equal(a->samplers[0].wrap_t, MAREY_WRAP_MIRRORED_REPEAT);
    assert_int_equal(a->samplers[1].mag_filter, MAREY_FILTER_DEFAULT);
    assert_int_equal(a->samplers[1].wrap_s, MAREY_WRAP_REPEAT);
    assert_int_equal(a->samplers[2].mag_filter, MAREY_FILTER_DEFAULT); /* a min-only value */
    assert_true(has_warning(a, "samplers[2].magFilter", "unknown value 9987"));
    assert_true(has_warning(a, "samplers[2].wrapS", "unknown value 1"));
    /* Textures: source and sampler; none is a warning; an extension's KTX2 image gives way
     * to the core source, a PNG one is used. */
    assert_int_equal(a->texture_count, 6);
    assert_int_equal(a->textures[0].source, 0);
    assert_int_equal(a->textures[0].sampler, 0);
    assert_int_equal(a->textures[1].source, 1);
    assert_int_equal(a->textures[1].sampler, -1);
    assert_int_equal(a->textures[2].source, -1);
    assert_true(has_warning(a, "textures[2]", "no source"));
    assert_int_equal(a->textures[3].source, 2);
    assert_int_equal(a->textures[4].source, -1);
    assert_true(has_warning(a, "textures[4]", "EXT_texture_webp image (image 6, image/ktx2)"));
    assert_int_equal(a->textures[5].source, 1);
    /* Materials: every textureInfo, the transform, texCoord 2 dropped with a warning. */
    const marey_material *m = &a->materials[0];
    assert_int_equal(m->base_color_texture.texture, 0);
    assert_true(m->base_color_texture.has_transform);
    assert_int_equal(m->base_color_texture.texcoord, 1); /* the extension's texCoord */
    assert_near(m->base_color_texture.offset[0], 0.5, 0);
    assert_near(m->base_color_texture.offset[1], 0.25, 0);
    assert_near(m->base_color_texture.rotation, 1.5, 0);
    assert_near(m->base_color_texture.uv_scale[0], 2, 0);
    assert_near(m->base_color_texture.uv_scale[1], 3, 0);
    assert_near(m->base_color_texture.scale, 1, 0);
    assert_int_equal(m->metallic_roughness_texture.texture, 1);
    assert_int_equal(m->metallic_roughness_texture.texcoord, 1);
    assert_false(m->metallic_roughness_texture.has_transform);
    assert_near(m->metallic_roughness_texture.uv_scale[1], 1, 0);
    assert_int_equal(m->normal_texture.texture, 2);
    assert_near(m->normal_texture.scale, 0.5, 0);
    assert_int_equal(m->occlusion_texture.texture, 3);
    assert_near(m->occlusion_texture.scale, 0.25, 0);
    assert_int_equal(m->emissive_texture.texture, -1);
    assert_true(has_warning(a, "materials[0].emissiveTexture.texCoord", "TEXCOORD_2"));
    assert_near(m->emissive[0], 1, 0);
    assert_near(m->emissive[2], 0.25, 0);
    assert_near(m->emissive_strength, 4, 0);
    assert_true(m->unlit);
    assert_int_equal(m->alpha_mode, MAREY_ALPHA_MASK);
    assert_near(m->alpha_cutoff, 0.3, 1e-7);
    /* The defaults of an empty material: no texture anywhere (index 0 is a texture). */
    const marey_material *d = &a->materials[1];
    const marey_texture_ref *refs[5] = {&d->base_color_texture, &d->metallic_roughness_texture,
                                        &d->normal_texture, &d->occlusion_texture,
                                        &d->emissive_texture};
    for (int k = 0; k < 5; k++) {
        assert_int_equal(refs[k]->texture, -1);
        assert_near(refs[k]->scale, 1, 0);
    }
    assert_near(d->emissive_strength, 1, 0);
    assert_near(d->emissive[0], 0, 0);
    assert_false(d->unlit);
    /* Vertex data: both coordinate sets, normalised unsigned-byte RGB colours with alpha 1
     * (c / 255 exactly as a float). */
    const marey_primitive *p = &a->meshes[0].primitives[0];
    assert_near(p->texcoords[2], 1, 0);
    assert_near(p->texcoords1[3], 0.75, 0);
    assert_near(p->colors[0], 1, 0);
    assert_near(p->colors[3], 1, 0);
    assert_near(p->colors[5], 1, 0);
    assert_near(p->colors[10], (float)(51.0 / 255.0), 0);
    assert_true(has_warning(a, "meshes[0].primitives[0].attributes.TEXCOORD_2", "not read"));
    /* Extensions: the honoured ones say nothing, the others one warning each. */
    assert_false(has_warning(a, "extensionsUsed[0]", ""));
    assert_false(has_warning(a, "extensionsUsed[2]", ""));
    assert_true(has_warning(a, "extensionsUsed[3]", "core source"));
#ifdef MAREY_HAVE_WEBP
    assert_false(has_warning(a, "extensionsUsed[4]", "")); /* decoded through libwebp */
#else
    assert_true(has_warning(a, "extensionsUsed[4]", "EXT_texture_webp"));
#endif
    assert_true(has_warning(a, "extensionsUsed[5]", "KHR_materials_sheen"));
    marey_asset_free(a);
    free(json);
}

/* COLOR_0 as normalised UNSIGNED_SHORT VEC4, TEXCOORD_1 as normalised UNSIGNED_SHORT VEC2
 * (the spec's c / 65535, computed in double and rounded once to float). */
static void test_color_ushort(void **state)
{
    (void)state;
    uint8_t bin[36 + 24 + 12];
    memcpy(bin, tri_pos, 36);
    const uint16_t col[12] = {65535, 0, 0, 32768, 0, 65535, 0, 65535, 0, 0, 13107, 0};
    const uint16_t uv1[6] = {0, 65535, 32768, 13107, 65535, 0};
    memcpy(bin + 36, col, 24);
    memcpy(bin + 60, uv1, 12);
    char *json = make_json(
        bin, sizeof bin,
        "{" ASSET ",\"buffers\":[{\"uri\":\"@BUF@\",\"byteLength\":72}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":72}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"byteOffset\":36,\"componentType\":5123,\"normalized\":true,"
        "\"count\":3,\"type\":\"VEC4\"},"
        "{\"bufferView\":0,\"byteOffset\":60,\"componentType\":5123,\"normalized\":true,"
        "\"count\":3,\"type\":\"VEC2\"}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"COLOR_0\":1,"
        "\"TEXCOORD_1\":2}}]}],"
        "\"nodes\":[{\"mesh\":0}]}");
    marey_asset *a;
    marey_error err;
    assert_int_equal(load_text(json, &a, &err), MAREY_OK);
    const float *t1 = a->meshes[0].primitives[0].texcoords1;
    for (int k = 0; k < 6; k++) assert_true(t1[k] == (float)(uv1[k] / 65535.0));
    const float *c = a->meshes[0].primitives[0].colors;
    assert_near(c[0], 1, 0);
    assert_near(c[3], (float)(32768.0 / 65535.0), 0);
    assert_near(c[10], (float)(13107.0 / 65535.0), 0);
    assert_near(c[11], 0, 0);
    marey_asset_free(a);
    /* An unnormalised unsigned byte colour has no colour meaning: refused. */
    char *bad = strstr(json, "\"normalized\":true,");
    memset(bad, ' ', 18);
    expect_error(json, MAREY_ERROR_INVALID_DATA, "attributes.COLOR_0: accessor 1 has componentType "
                                                 "UNSIGNED_SHORT; COLOR_0 must be FLOAT");
    free(json);
}

/* Indices out of range are errors naming the property; required unknown extensions too. */
static void test_bad_textures(void **state)
{
    (void)state;
    static const struct {
        const char *extra, *needle;
        marey_result code;
    } cases[] = {
        {"\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":1}}}],"
         "\"textures\":[{}]",
         "materials[0].pbrMetallicRoughness.baseColorTexture.index: textures index 1 is out of "
         "range (1 textures)",
         MAREY_ERROR_INVALID_DATA},
        {"\"materials\":[{\"normalTexture\":{}}],\"textures\":[{}]",
         "materials[0].normalTexture.index", MAREY_ERROR_INVALID_DATA},
        {"\"materials\":[{\"emissiveTexture\":{\"index\":0}}]",
         "materials[0].emissiveTexture.index: textures index 0 is out of range (0 textures)",
         MAREY_ERROR_INVALID_DATA},
        {"\"textures\":[{\"source\":2}],\"images\":[{\"uri\":\"data:,a\"}]",
         "textures[0].source: images index 2 is out of range (1 images)", MAREY_ERROR_INVALID_DATA},
        {"\"textures\":[{\"sampler\":0}]", "textures[0].sampler: samplers index 0",
         MAREY_ERROR_INVALID_DATA},
        {"\"textures\":[{\"extensions\":{\"KHR_texture_basisu\":{\"source\":0}}}]",
         "textures[0].extensions.KHR_texture_basisu.source: images index 0",
         MAREY_ERROR_INVALID_DATA},
        {"\"images\":[{\"bufferView\":9}]", "images[0].bufferView: bufferViews index 9",
         MAREY_ERROR_INVALID_DATA},
        {"\"images\":[{\"bufferView\":0,\"uri\":\"x.png\"}]", "both a uri and a bufferView",
         MAREY_ERROR_INVALID_DATA},
        {"\"images\":[{\"uri\":7}]", "images[0].uri", MAREY_ERROR_INVALID_DATA},
        {"\"samplers\":[{\"wrapS\":\"REPEAT\"}]", "samplers[0].wrapS", MAREY_ERROR_INVALID_DATA},
        {"\"materials\":[{\"occlusionTexture\":{\"index\":0,\"strength\":\"x\"}}],"
         "\"textures\":[{}]",
         "materials[0].occlusionTexture.strength", MAREY_ERROR_INVALID_DATA},
        {"\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0,"
         "\"extensions\":{\"KHR_texture_transform\":{\"offset\":[1]}}}}}],\"textures\":[{}]",
         "baseColorTexture.extensions.KHR_texture_transform.offset", MAREY_ERROR_INVALID_DATA},
        /* EXT_meshopt_compression is read now; instancing is not. */
        {"\"extensionsRequired\":[\"EXT_mesh_gpu_instancing\"]",
         "requires extension EXT_mesh_gpu_instancing", MAREY_ERROR_UNSUPPORTED},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char *json = tri_json(NULL, NULL, cases[k].extra);
        expect_error(json, cases[k].code, cases[k].needle);
        free(json);
    }
    /* KHR_texture_basisu may be required: the core source is its images' fallback, so the
     * asset loads, with the extension's warning. */
    {
        char *bj = tri_json(NULL, NULL,
                            "\"extensionsRequired\":[\"KHR_texture_basisu\"],"
                            "\"extensionsUsed\":[\"KHR_texture_basisu\"]");
        marey_asset *ba;
        marey_error be;
        assert_int_equal(load_text(bj, &ba, &be), MAREY_OK);
        assert_true(has_warning(ba, "extensionsUsed[0]", "dropped otherwise"));
        marey_asset_free(ba);
        free(bj);
    }
    /* The honoured extensions may be required. */
    char *json = tri_json(NULL, NULL,
                          "\"extensionsRequired\":[\"KHR_texture_transform\",\"KHR_materials_unlit\","
                          "\"KHR_materials_emissive_strength\",\"KHR_mesh_quantization\"],"
                          "\"extensionsUsed\":[\"KHR_texture_transform\",\"KHR_materials_unlit\","
                          "\"KHR_materials_emissive_strength\",\"KHR_mesh_quantization\"]");
    marey_asset *a;
    marey_error err;
    assert_int_equal(load_text(json, &a, &err), MAREY_OK);
    assert_int_equal(a->warning_count, 0);
    marey_asset_free(a);
    free(json);
}

/* An image in the GLB's BIN chunk, and one in a file beside a .gltf (read through
 * marey_gltf_load_file, with a percent-encoded space in its name); a missing one is a
 * warning naming it. */
static void test_image_sources(void **state)
{
    (void)state;
    uint8_t bin[44 + 12];
    tri_bin(bin);
    memcpy(bin + 44, fake_png, sizeof fake_png);
    const char *json =
        "{" ASSET ",\"buffers\":[{\"byteLength\":56}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6},"
        "{\"buffer\":0,\"byteOffset\":44,\"byteLength\":12}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}],"
        "\"images\":[{\"bufferView\":2}],\"textures\":[{\"source\":0}],"
        "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1,\"material\":0}]}],"
        "\"nodes\":[{\"mesh\":0}]}";
    size_t n;
    uint8_t *glb = marey_test_glb(json, &(marey_test_bytes){bin, sizeof bin}, 1, &n);
    marey_asset *a;
    marey_error err;
    marey_load_options opts = {0};
    assert_int_equal(marey_gltf_load_memory(glb, n, NULL, "t.glb", &opts, &a, &err), MAREY_OK);
    assert_int_equal(a->image_count, 1);
    assert_int_equal(a->images[0].size, sizeof fake_png);
    assert_memory_equal(a->images[0].data, fake_png, sizeof fake_png);
    /* No mimeType: sniffed (the spec requires one with a bufferView; readers cope). */
    assert_string_equal(a->images[0].mime_type, "image/png");
    assert_int_equal(a->materials[0].base_color_texture.texture, 0);
    marey_asset_free(a);
    free(glb);

    char img_path[1200], gltf_path[1200];
    snprintf(img_path, sizeof img_path, "%s/tex ture.png", marey_test_tmpdir());
    snprintf(gltf_path, sizeof gltf_path, "%s/textured.gltf", marey_test_tmpdir());
    FILE *f = fopen(img_path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(fake_png, 1, sizeof fake_png, f), sizeof fake_png);
    fclose(f);
    char *text = tri_json(NULL, NULL,
                          "\"images\":[{\"uri\":\"tex%20ture.png\",\"mimeType\":\"image/png\"},"
                          "{\"uri\":\"nothere.jpg\"},{\"uri\":\"/etc/passwd\"}]");
    f = fopen(gltf_path, "wb");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    free(text);
    assert_int_equal(marey_gltf_load_file(gltf_path, &opts, &a, &err), MAREY_OK);
    assert_int_equal(a->image_count, 3);
    assert_int_equal(a->images[0].size, sizeof fake_png);
    assert_memory_equal(a->images[0].data, fake_png, sizeof fake_png);
    assert_string_equal(a->images[0].uri, "tex%20ture.png");
    assert_null(a->images[1].data);
    assert_null(a->images[1].mime_type);
    assert_true(has_warning(a, "images[1].uri", "cannot read image \"nothere.jpg\""));
    assert_null(a->images[2].data);
    assert_true(has_warning(a, "images[2].uri", "absolute path"));
    assert_int_equal(a->warning_count, 2);
    marey_asset_free(a);
}

/* The shared Khronos models: Fox embeds a PNG, CesiumMan a JPEG, each in a bufferView of
 * the BIN chunk (sizes and end bytes read from the files with a GLB reader of our own). */
static void test_shared_textures(void **state)
{
    (void)state;
    static const struct {
        const char *rel, *mime;
        size_t size;
        uint8_t head[4], tail[4];
        marey_texture_filter mag, min;
    } models[] = {
        {"models/Fox/Fox.glb", "image/png", 26764, {0x89, 0x50, 0x4e, 0x47},
         {0xae, 0x42, 0x60, 0x82}, MAREY_FILTER_LINEAR, MAREY_FILTER_LINEAR_MIPMAP_LINEAR},
        {"models/CesiumMan/CesiumMan.glb", "image/jpeg", 209908, {0xff, 0xd8, 0xff, 0xe1},
         {0xc5, 0x5f, 0xff, 0xd9}, MAREY_FILTER_LINEAR, MAREY_FILTER_NEAREST_MIPMAP_LINEAR},
    };
    for (size_t k = 0; k < 2; k++) {
        const char *path;
        MAREY_REQUIRE_SHARED(models[k].rel, path);
        marey_asset *a;
        marey_error err;
        marey_load_options opts = {0};
        if (marey_gltf_load_file(path, &opts, &a, &err) != MAREY_OK)
            fail_msg("%s: %s", path, err.message);
        assert_int_equal(a->warning_count, 0);
        assert_int_equal(a->image_count, 1);
        assert_int_equal(a->texture_count, 1);
        assert_int_equal(a->sampler_count, 1);
        const marey_image *img = &a->images[0];
        assert_string_equal(img->mime_type, models[k].mime);
        assert_int_equal(img->size, models[k].size);
        assert_memory_equal(img->data, models[k].head, 4);
        assert_memory_equal(img->data + img->size - 4, models[k].tail, 4);
        assert_int_equal(a->textures[0].source, 0);
        assert_int_equal(a->textures[0].sampler, 0);
        assert_int_equal(a->samplers[0].mag_filter, models[k].mag);
        assert_int_equal(a->samplers[0].min_filter, models[k].min);
        assert_int_equal(a->samplers[0].wrap_s, MAREY_WRAP_REPEAT);
        assert_int_equal(a->material_count, 1);
        assert_int_equal(a->materials[0].base_color_texture.texture, 0);
        assert_int_equal(a->materials[0].base_color_texture.texcoord, 0);
        assert_int_equal(a->materials[0].normal_texture.texture, -1);
        assert_near(a->materials[0].metallic, 0, 0);
        assert_non_null(a->meshes[0].primitives[0].texcoords);
        marey_asset_free(a);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_triangle),
        cmocka_unit_test(test_component_types),
        cmocka_unit_test(test_byte_stride),
        cmocka_unit_test(test_sparse),
        cmocka_unit_test(test_nodes_scene_skin),
        cmocka_unit_test(test_animation),
        cmocka_unit_test(test_influences_and_materials),
        cmocka_unit_test(test_glb),
        cmocka_unit_test(test_external_buffer),
        cmocka_unit_test(test_memory_limit),
        cmocka_unit_test(test_bad_json),
        cmocka_unit_test(test_bad_asset),
        cmocka_unit_test(test_bad_glb),
        cmocka_unit_test(test_bad_base64),
        cmocka_unit_test(test_bad_accessors),
        cmocka_unit_test(test_bad_views),
        cmocka_unit_test(test_bad_sparse),
        cmocka_unit_test(test_bad_nodes),
        cmocka_unit_test(test_bad_skins),
        cmocka_unit_test(test_bad_meshes),
        cmocka_unit_test(test_bad_animations),
        cmocka_unit_test(test_cameras),
        cmocka_unit_test(test_bad_cameras),
        cmocka_unit_test(test_textures),
        cmocka_unit_test(test_color_ushort),
        cmocka_unit_test(test_bad_textures),
        cmocka_unit_test(test_image_sources),
        cmocka_unit_test(test_shared_textures),
    };
    return marey_test_run(tests, NULL, NULL);
}
