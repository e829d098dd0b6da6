/* The glTF writer, checked by reading its output back with an independent reader written
 * here (src/io/json.h + the GLB layout + accessors, from the glTF 2.0 spec), so the tests do not
 * depend on marey's loader. Values that need no repair must come back bit for bit. */
#include "test_common.h"

#include "marey/gltf.h"
#include "io/gltf_write_fixtures.h"

#include "json.h"
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- a small reader ------------------------------------------------------------------- */

typedef struct doc {
    mareyi_json *json;
    uint8_t *bin;
    size_t bin_size;
} doc;

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void doc_glb(doc *d, const uint8_t *data, size_t size)
{
    memset(d, 0, sizeof *d);
    assert_true(size >= 20);
    assert_memory_equal(data, "glTF", 4);
    assert_int_equal(rd32(data + 4), 2);
    assert_int_equal(rd32(data + 8), size);
    uint32_t jl = rd32(data + 12);
    assert_int_equal(rd32(data + 16), 0x4E4F534A);
    assert_int_equal(jl % 4, 0);
    assert_true(20 + (size_t)jl <= size);
    d->json = NULL;
    assert_int_equal(mareyi_json_parse((const char *)data + 20, jl, NULL, &d->json, NULL), MAREY_OK);
    assert_non_null(d->json);
    size_t at = 20 + jl;
    if (at < size) {
        uint32_t bl = rd32(data + at);
        assert_int_equal(rd32(data + at + 4), 0x004E4942);
        assert_int_equal(bl % 4, 0);
        assert_int_equal(at + 8 + bl, size);
        d->bin = malloc(bl);
        memcpy(d->bin, data + at + 8, bl);
        d->bin_size = bl;
        mareyi_json *b0 = mareyi_json_at(mareyi_json_get(d->json, "buffers"), 0);
        assert_non_null(b0);
        assert_null(mareyi_json_get(b0, "uri"));
        double blen = mareyi_json_number_value(mareyi_json_get(b0, "byteLength"));
        assert_true(blen <= bl && blen + 3 >= bl);
    }
}

static int b64val(char c)
{
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
}

static void doc_gltf(doc *d, const char *text, size_t size)
{
    memset(d, 0, sizeof *d);
    d->json = NULL;
    assert_int_equal(mareyi_json_parse(text, size, NULL, &d->json, NULL), MAREY_OK);
    assert_non_null(d->json);
    mareyi_json *b0 = mareyi_json_at(mareyi_json_get(d->json, "buffers"), 0);
    if (!b0) return;
    const char *uri = mareyi_json_string_value(mareyi_json_get(b0, "uri"));
    assert_non_null(uri);
    const char *prefix = "data:application/octet-stream;base64,";
    assert_int_equal(strncmp(uri, prefix, strlen(prefix)), 0);
    const char *s = uri + strlen(prefix);
    size_t n = strlen(s);
    assert_int_equal(n % 4, 0);
    d->bin = malloc(n / 4 * 3 + 1);
    size_t o = 0;
    for (size_t i = 0; i < n; i += 4) {
        int v[4];
        for (int k = 0; k < 4; k++) v[k] = s[i + k] == '=' ? 0 : b64val(s[i + k]);
        for (int k = 0; k < 4; k++) assert_true(v[k] >= 0);
        uint32_t x = (uint32_t)v[0] << 18 | (uint32_t)v[1] << 12 | (uint32_t)v[2] << 6 | (uint32_t)v[3];
        d->bin[o++] = (uint8_t)(x >> 16);
        if (s[i + 2] != '=') d->bin[o++] = (uint8_t)(x >> 8);
        if (s[i + 3] != '=') d->bin[o++] = (uint8_t)x;
    }
    d->bin_size = o;
    assert_int_equal(mareyi_json_number_value(mareyi_json_get(b0, "byteLength")), o);
}

static void doc_free(doc *d)
{
    mareyi_json_free(d->json);
    free(d->bin);
}

static mareyi_json *get(mareyi_json *o, const char *k) { return mareyi_json_get(o, k); }
static mareyi_json *at(mareyi_json *o, int i) { return mareyi_json_at(o, i); }
static double num(mareyi_json *o, const char *k) { return mareyi_json_number_value(get(o, k)); }
static mareyi_json *item(doc *d, const char *k, int i) { return at(get(d->json, k), i); }

static int ncomp_of(const char *type)
{
    if (!strcmp(type, "SCALAR")) return 1;
    if (!strcmp(type, "VEC2")) return 2;
    if (!strcmp(type, "VEC3")) return 3;
    if (!strcmp(type, "VEC4")) return 4;
    if (!strcmp(type, "MAT4")) return 16;
    fail_msg("unknown accessor type %s", type);
    return 0;
}

/* Accessor i as doubles (count * ncomp), checking alignment, bounds and min/max. */
static double *acc_read(doc *d, int i, int *component, uint32_t *count, int *ncomp)
{
    mareyi_json *a = item(d, "accessors", i);
    assert_non_null(a);
    mareyi_json *v = item(d, "bufferViews", (int)num(a, "bufferView"));
    assert_non_null(v);
    assert_null(get(v, "byteStride"));
    assert_null(get(a, "byteOffset"));
    *component = (int)num(a, "componentType");
    *count = (uint32_t)num(a, "count");
    *ncomp = ncomp_of(mareyi_json_string_value(get(a, "type")));
    size_t off = get(v, "byteOffset") ? (size_t)num(v, "byteOffset") : 0;
    size_t len = (size_t)num(v, "byteLength");
    assert_int_equal(off % 4, 0);
    assert_true(off + len <= d->bin_size);
    size_t cs = *component == 5126 || *component == 5125 ? 4 : *component == 5123 ? 2 : 1;
    size_t n = (size_t)*count * (size_t)*ncomp;
    assert_int_equal(len, n * cs);
    double *out = malloc((n + 1) * sizeof *out);
    const uint8_t *p = d->bin + off;
    for (size_t k = 0; k < n; k++) {
        if (*component == 5126) {
            float f;
            memcpy(&f, p + 4 * k, 4);
            out[k] = f;
        } else if (*component == 5125) {
            uint32_t u;
            memcpy(&u, p + 4 * k, 4);
            out[k] = u;
        } else if (*component == 5123) {
            uint16_t u;
            memcpy(&u, p + 2 * k, 2);
            out[k] = u;
        } else {
            out[k] = p[k];
        }
    }
    mareyi_json *mn = get(a, "min"), *mx = get(a, "max");
    if (mn && mx) {
        for (int c = 0; c < *ncomp; c++) {
            double lo = INFINITY, hi = -INFINITY;
            for (uint32_t e = 0; e < *count; e++) {
                double x = out[(size_t)e * (size_t)*ncomp + (size_t)c];
                lo = x < lo ? x : lo;
                hi = x > hi ? x : hi;
            }
            assert_true(mareyi_json_number_value(at(mn, c)) == lo);
            assert_true(mareyi_json_number_value(at(mx, c)) == hi);
        }
    }
    return out;
}

/* Accessor i must hold exactly these floats (bit for bit). */
static void assert_acc_floats(doc *d, int i, const float *want, size_t n)
{
    int ct, nc;
    uint32_t count;
    double *v = acc_read(d, i, &ct, &count, &nc);
    assert_int_equal(ct, 5126);
    assert_int_equal((size_t)count * (size_t)nc, n);
    for (size_t k = 0; k < n; k++) {
        float f = (float)v[k];
        if (memcmp(&f, &want[k], 4)) fail_msg("element %zu: %.9g != %.9g", k, v[k], (double)want[k]);
    }
    free(v);
}

static void write_doc(const marey_asset *a, marey_gltf_container c, doc *d)
{
    marey_gltf_write_options o;
    memset(&o, 0, sizeof o);
    o.container = c;
    marey_buffer out;
    marey_error err;
    memset(&err, 0, sizeof err);
    marey_result r = marey_gltf_write_memory(a, &o, &out, &err);
    if (r != MAREY_OK) fail_msg("write failed: %s: %s", err.path, err.message);
    if (c == MAREY_GLTF_CONTAINER_EMBEDDED)
        doc_gltf(d, out.data, out.size);
    else
        doc_glb(d, out.data, out.size);
    marey_buffer_free(&out);
}

/* ---- tests -------------------------------------------------------------------------------- */

static void test_glb_layout_and_header(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    doc d;
    write_doc(a, MAREY_GLTF_CONTAINER_GLB, &d);
    mareyi_json *info = get(d.json, "asset");
    assert_string_equal(mareyi_json_string_value(get(info, "version")), "2.0");
    assert_non_null(strstr(mareyi_json_string_value(get(info, "generator")), "marey"));
    /* every buffer view 4-byte aligned, targets on vertex and index data only */
    mareyi_json *v;
    MAREYI_JSON_FOR_EACH(v, get(d.json, "bufferViews")) {
        mareyi_json *off = get(v, "byteOffset"); /* absent: 0 */
        if (off) assert_int_equal((size_t)mareyi_json_number_value(off) % 4, 0);
    }
    doc_free(&d);
    marey_asset_free(a);
}

static void test_glb_padding_bytes(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    marey_buffer out;
    assert_int_equal(marey_gltf_write_memory(a, NULL, &out, NULL), MAREY_OK);
    const uint8_t *p = out.data;
    uint32_t jl = rd32(p + 12);
    /* JSON padded with spaces: the chunk ends with '}' followed only by spaces */
    size_t end = 20 + jl;
    while (end > 20 && p[end - 1] == ' ') end--;
    assert_int_equal(p[end - 1], '}');
    assert_true(20 + jl - end < 4);
    marey_buffer_free(&out);
    marey_asset_free(a);
}

static void test_nodes_scene_trs(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    doc d;
    write_doc(a, MAREY_GLTF_CONTAINER_EMBEDDED, &d);
    mareyi_json *nodes = get(d.json, "nodes");
    assert_int_equal(mareyi_json_size(nodes), 5);
    assert_string_equal(mareyi_json_string_value(get(at(nodes, 1), "name")), "knee");
    /* children */
    mareyi_json *ch = get(at(nodes, 0), "children");
    assert_int_equal(mareyi_json_size(ch), 1);
    assert_int_equal(mareyi_json_number_value(at(ch, 0)), 1);
    /* TRS exactly */
    mareyi_json *r = get(at(nodes, 1), "rotation");
    assert_true((float)mareyi_json_number_value(at(r, 2)) == 0.38268343f);
    assert_true((float)mareyi_json_number_value(at(r, 3)) == 0.92387953f);
    assert_null(get(at(nodes, 1), "scale")); /* defaults left out */
    assert_int_equal(num(at(nodes, 3), "mesh"), 1);
    assert_int_equal(num(at(nodes, 2), "skin"), 0);
    /* the scene: roots in the scene, not the hidden one */
    assert_int_equal(num(d.json, "scene"), 0);
    mareyi_json *roots = get(item(&d, "scenes", 0), "nodes");
    assert_int_equal(mareyi_json_size(roots), 3);
    assert_int_equal(mareyi_json_number_value(at(roots, 0)), 0);
    assert_int_equal(mareyi_json_number_value(at(roots, 1)), 2);
    assert_int_equal(mareyi_json_number_value(at(roots, 2)), 3);
    doc_free(&d);
    marey_asset_free(a);
}

static void test_no_scene_flags_means_all_roots(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    for (uint32_t i = 0; i < a->node_count; i++) a->nodes[i].in_scene = false;
    doc d;
    write_doc(a, MAREY_GLTF_CONTAINER_GLB, &d);
    assert_int_equal(mareyi_json_size(get(item(&d, "scenes", 0), "nodes")), 4);
    doc_free(&d);
    marey_asset_free(a);
}

static void test_matrix_node_kept_unless_animated(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    marey_mat4 m = marey_mat4_translation(marey_vec3_make(1, 2, 3));
    a->nodes[4].has_matrix = true; /* not animated: written as matrix */
    a->nodes[4].matrix = m;
    a->nodes[1].has_matrix = true; /* animated: TRS */
    a->nodes[1].matrix = marey_transform_to_mat4(a->skeleton.rest[a->nodes[1].joint]);
    doc d;
    write_doc(a, MAREY_GLTF_CONTAINER_GLB, &d);
    mareyi_json *mx = get(item(&d, "nodes", 4), "matrix");
    assert_int_equal(mareyi_json_size(mx), 16);
    assert_true(mareyi_json_number_value(at(mx, 13)) == 2.0);
    assert_null(get(item(&d, "nodes", 4), "translation"));
    assert_null(get(item(&d, "nodes", 1), "matrix"));
    assert_non_null(get(item(&d, "nodes", 1), "rotation"));
    doc_free(&d);
    marey_asset_free(a);
}

static void test_mesh_attributes_exact(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    const marey_primitive *p = &a->meshes[0].primitives[0];
    doc d;
    write_doc(a, MAREY_GLTF_CONTAINER_EMBEDDED, &d);
    mareyi_json *prim = at(get(item(&d, "meshes", 0), "primitives"), 0);
    mareyi_json *attrs = get(prim, "attributes");
    mareyi_json *pa = item(&d, "accessors", (int)num(attrs, "POSITION"));
    assert_non_null(get(pa, "min")); /* required by the spec */
    assert_non_null(get(pa, "max"));
    assert_acc_floats(&d, (int)num(attrs, "POSITION"), p->positions, 12);
    assert_acc_floats(&d, (int)num(attrs, "NORMAL"), p->normals, 12);
    assert_acc_floats(&d, (int)num(attrs, "TEXCOORD_0"), p->texcoords, 8);
    assert_acc_floats(&d, (int)num(attrs, "WEIGHTS_0"), p->weights, 16);
    assert_null(get(attrs, "JOINTS_1"));
    int ct, nc;
    uint32_t n;
    double *j = acc_read(&d, (int)num(attrs, "JOINTS_0"), &ct, &n, &nc);
    assert_int_equal(ct, 5121); /* 2 joints: UNSIGNED_BYTE */
    for (int k = 0; k < 16; k++)
        if (p->weights[k] > 0) assert_int_equal(j[k], p->joints[k]);
        else assert_int_equal(j[k], 0);
    free(j);
    double *ix = acc_read(&d, (int)num(prim, "indices"), &ct, &n, &nc);
    assert_int_equal(ct, 5121);
    for (int k = 0; k < 6; k++) assert_int_equal(ix[k], p->indices[k]);
    free(ix);
    assert_int_equal(num(item(&d, "bufferViews", (int)num(item(&d, "accessors", (int)num(prim, "indices")), "bufferView")), "target"), 34963);
    assert_int_equal(num(item(&d, "bufferViews", (int)num(pa, "bufferView")), "target"), 34962);
    assert_null(get(prim, "mode")); /* TRIANGLES is the default */
    assert_int_equal(num(prim, "material"), 0);
    doc_free(&d);
    marey_asset_free(a);
}

static void test_morph_targets(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    const marey_primitive *p = &a->meshes[1].primitives[0];
    doc d;
    write_doc(a, MAREY_GLTF_CONTAINER_GLB, &d);
    mareyi_json *mesh = item(&d, "meshes", 1);
    mareyi_json *targets = get(at(get(mesh, "primitives"), 0), "targets");
    assert_int_equal(mareyi_json_size(targets), 2);
    int pos0 = (int)num(at(targets, 0), "POSITION");
    assert_non_null(get(item(&d, "accessors", pos0), "min"));
    assert_acc_floats(&d, pos0, p->targets[0].positions, 9);
    assert_acc_floats(&d, (int)num(at(targets, 0), "NORMAL"), p->targets[0].normals, 9);
    assert_acc_floats(&d, (int)num(at(targets, 1), "POSITION"), p->targets[1].positions, 9);
    assert_null(get(at(targets, 1), "NORMAL"));
    mareyi_json *w = get(mesh, "weights");
    assert_true(mareyi_json_number_value(at(w, 0)) == 0.25);
    mareyi_json *names = get(get(mesh, "extras"), "targetNames");
    assert_string_equal(mareyi_json_string_value(at(names, 0)), "up");
    assert_string_equal(mareyi_json_string_value(at(names, 1)), "side");
    doc_free(&d);
    marey_asset_free(a);
}

static void test_skin_and_material(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    doc d;
    write_doc(a, MAREY_GLTF_CONTAINER_GLB, &d);
    mareyi_json *skin = item(&d, "skins", 0);
    assert_int_equal(mareyi_json_number_value(at(get(skin, "joints"), 0)), 0);
    assert_int_equal(mareyi_json_number_value(at(get(skin, "joints"), 1)), 1);
    assert_int_equal(num(skin, "skeleton"), 0);
    assert_acc_floats(&d, (int)num(skin, "inverseBindMatrices"), a->skins[0].inverse_bind[0].m, 32);
    assert_null(get(item(&d, "bufferViews", (int)num(item(&d, "accessors", (int)num(skin, "inverseBindMatrices")), "bufferView")), "target"));
    mareyi_json *mat = item(&d, "materials", 0);
    mareyi_json *pbr = get(mat, "pbrMetallicRoughness");
    assert_true((float)mareyi_json_number_value(at(get(pbr, "baseColorFactor"), 0)) == 0.8f);
    assert_true(num(pbr, "metallicFactor") == 0);
    assert_true(num(pbr, "roughnessFactor") == 0.5);
    assert_true(mareyi_json_is_true(get(mat, "doubleSided")));
    assert_null(get(mat, "alphaMode"));
    doc_free(&d);
    marey_asset_free(a);
}

/* The glTF sampler, evaluated by the spec's formulas (Appendix C), for comparison. */
static void gltf_sample(const double *in, uint32_t n, const double *out, uint32_t dim,
                        const char *interp, bool quat, double t, double *v)
{
    bool cubic = !strcmp(interp, "CUBICSPLINE");
    size_t per = cubic ? 3 * dim : dim, vo = cubic ? dim : 0;
    if (t <= in[0] || n == 1) {
        for (uint32_t c = 0; c < dim; c++) v[c] = out[vo + c];
        return;
    }
    if (t >= in[n - 1]) {
        for (uint32_t c = 0; c < dim; c++) v[c] = out[(n - 1) * per + vo + c];
        return;
    }
    uint32_t k = 0;
    while (t >= in[k + 1]) k++;
    double td = in[k + 1] - in[k], u = (t - in[k]) / td;
    const double *a = out + k * per, *b = out + (k + 1) * per;
    if (!strcmp(interp, "STEP")) {
        for (uint32_t c = 0; c < dim; c++) v[c] = a[c];
    } else if (!cubic) {
        if (quat) {
            double dot = 0;
            for (int c = 0; c < 4; c++) dot += a[c] * b[c];
            double s = dot < 0 ? -1 : 1;
            dot *= s;
            double th = acos(dot > 1 ? 1 : dot), sa = sin(th);
            double wa = sa > 1e-9 ? sin((1 - u) * th) / sa : 1 - u,
                   wb = sa > 1e-9 ? sin(u * th) / sa : u;
            for (int c = 0; c < 4; c++) v[c] = wa * a[c] + s * wb * b[c];
        } else {
            for (uint32_t c = 0; c < dim; c++) v[c] = a[c] + u * (b[c] - a[c]);
        }
    } else {
        double u2 = u * u, u3 = u2 * u;
        for (uint32_t c = 0; c < dim; c++)
            v[c] = (2 * u3 - 3 * u2 + 1) * a[dim + c] + td * (u3 - 2 * u2 + u) * a[2 * dim + c] +
                   (-2 * u3 + 3 * u2) * b[dim + c] + td * (u3 - u2) * b[c];
        if (quat) {
            double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]);
            for (int c = 0; c < 4; c++) v[c] /= l;
        }
    }
}

/* Max |glTF sampler − marey curve| over a dense set of times for channel ch of anim 0. */
static double channel_error(doc *d, int ch, const marey_curve *c, const char *want_interp)
{
    mareyi_json *anim = item(d, "animations", 0);
    mareyi_json *chan = at(get(anim, "channels"), ch);
    mareyi_json *smp = at(get(anim, "samplers"), (int)num(chan, "sampler"));
    const char *interp = mareyi_json_string_value(get(smp, "interpolation"));
    assert_string_equal(interp, want_interp);
    mareyi_json *ia = item(d, "accessors", (int)num(smp, "input"));
    assert_non_null(get(ia, "min")); /* required for animation inputs */
    assert_non_null(get(ia, "max"));
    int ct, nc;
    uint32_t n, on;
    double *in = acc_read(d, (int)num(smp, "input"), &ct, &n, &nc);
    double *out = acc_read(d, (int)num(smp, "output"), &ct, &on, &nc);
    for (uint32_t k = 1; k < n; k++) assert_true(in[k] > in[k - 1]);
    assert_true(in[0] >= 0);
    bool quat = c->type == MAREY_CURVE_QUAT;
    double err = 0;
    for (int s = 0; s <= 400; s++) {
        double t = 1.1 * s / 400.0;
        float mv[8];
        double gv[8] = {0};
        marey_curve_eval(c, (float)t, NULL, mv, NULL);
        gltf_sample(in, n, out, c->dim, interp, quat, t, gv);
        double sign = 1;
        if (quat) {
            double dot = 0;
            for (int k = 0; k < 4; k++) dot += gv[k] * mv[k];
            sign = dot < 0 ? -1 : 1;
        }
        for (uint32_t k = 0; k < c->dim; k++) {
            double e = fabs(sign * gv[k] - mv[k]);
            if (e > err) err = e;
        }
    }
    free(in);
    free(out);
    return err;
}

static void test_animation_interpolations(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    const marey_clip *clip = &a->clips[0];
    doc d;
    write_doc(a, MAREY_GLTF_CONTAINER_GLB, &d);
    mareyi_json *anim = item(&d, "animations", 0);
    assert_string_equal(mareyi_json_string_value(get(anim, "name")), "all");
    mareyi_json *chans = get(anim, "channels");
    assert_int_equal(mareyi_json_size(chans), 6);
    const char *paths[6] = {"translation", "rotation", "scale", "translation", "rotation", "weights"};
    int nodes[6] = {1, 1, 0, 0, 0, 3};
    for (int i = 0; i < 6; i++) {
        mareyi_json *t = get(at(chans, i), "target");
        assert_string_equal(mareyi_json_string_value(get(t, "path")), paths[i]);
        assert_int_equal(num(t, "node"), nodes[i]);
    }
    /* STEP, LINEAR and HERMITE are written as they are: the glTF sampler is the curve,
     * up to float evaluation round-off (1e-6 on values of order 1). */
    assert_true(channel_error(&d, 0, &clip->tracks[0].curve, "STEP") <= 1e-6);
    assert_true(channel_error(&d, 1, &clip->tracks[1].curve, "LINEAR") <= 1e-6);
    assert_true(channel_error(&d, 2, &clip->tracks[2].curve, "CUBICSPLINE") <= 1e-6);
    assert_true(channel_error(&d, 5, &clip->tracks[5].curve, "LINEAR") <= 1e-6);
    /* Bézier and squad are resampled at 30 keys/s with exact values and derivatives: the
     * Hermite error bound h⁴/384·|f⁗| is far below 1e-4 for these gentle curves. */
    double eb = channel_error(&d, 3, &clip->tracks[3].curve, "CUBICSPLINE");
    double es = channel_error(&d, 4, &clip->tracks[4].curve, "CUBICSPLINE");
    print_message("resampled: bezier max error %.3g, squad %.3g\n", eb, es);
    assert_true(eb <= 1e-4);
    assert_true(es <= 1e-4);
    /* HERMITE keeps its tangents bit for bit: output = in, value, out per key */
    mareyi_json *smp = at(get(anim, "samplers"), (int)num(at(chans, 2), "sampler"));
    int ct, nc;
    uint32_t n;
    double *o = acc_read(&d, (int)num(smp, "output"), &ct, &n, &nc);
    assert_int_equal(n, 9);
    const marey_curve *hc = &clip->tracks[2].curve;
    for (int k = 0; k < 3; k++)
        for (int c = 0; c < 3; c++) {
            assert_true((float)o[9 * k + c] == hc->in_tangents[3 * k + c]);
            assert_true((float)o[9 * k + 3 + c] == hc->values[3 * k + c]);
            assert_true((float)o[9 * k + 6 + c] == hc->out_tangents[3 * k + c]);
        }
    free(o);
    /* STEP, LINEAR and HERMITE tracks share one input accessor (same key times) */
    mareyi_json *samplers = get(anim, "samplers");
    assert_int_equal(num(at(samplers, 0), "input"), num(at(samplers, 1), "input"));
    assert_int_equal(num(at(samplers, 0), "input"), num(at(samplers, 2), "input"));
    doc_free(&d);
    marey_asset_free(a);
}

static void test_mixed_and_negative_times(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    marey_clip *clip = &a->clips[0];
    /* Track 0 becomes a mix: LINEAR, STEP, HERMITE segments, starting before 0. */
    static const float times[4] = {-0.5f, 0.25f, 0.5f, 1};
    static const float vals[12] = {0, 0, 0, 1, 2, 3, 2, 2, 2, 0, 1, 0};
    static const float tin[12] = {0, 0, 0, 0, 0, 0, 1, 1, 1, 0, 0, 0};
    static const float tout[12] = {0, 0, 0, 0, 0, 0, -1, 2, 0, 0, 0, 0};
    uint8_t *ki = FX_NEW(a, uint8_t, 4);
    ki[0] = MAREY_INTERP_LINEAR;
    ki[1] = MAREY_INTERP_STEP;
    ki[2] = MAREY_INTERP_HERMITE;
    ki[3] = MAREY_INTERP_LINEAR;
    marey_curve *c = &clip->tracks[0].curve;
    *c = fx_curve(a, MAREY_CURVE_SCALAR, 3, 4, times, vals, MAREY_INTERP_LINEAR);
    c->key_interp = ki;
    c->in_tangents = fx_floats(a, tin, 12);
    c->out_tangents = fx_floats(a, tout, 12);
    marey_gltf_write_options o;
    memset(&o, 0, sizeof o);
    marey_buffer out;
    assert_int_equal(marey_gltf_write_memory(a, &o, &out, NULL), MAREY_OK);
    doc d;
    doc_glb(&d, out.data, out.size);
    /* Everything is exact here (scalar lerp and Hermite segments, holds one ulp long),
     * except within one float ulp before the STEP's end. */
    double e = channel_error(&d, 0, c, "CUBICSPLINE");
    print_message("mixed curve max error %.3g\n", e);
    assert_true(e <= 1e-6);
    doc_free(&d);
    marey_buffer_free(&out);
    marey_asset_free(a);
}

typedef struct warn_log {
    int count;
    int by_code[MAREY_WARNING_CODE_COUNT];
    char paths[16][128]; /* the first 16 paths */
} warn_log;

static void on_warning(const marey_warning *w, void *user)
{
    warn_log *l = user;
    assert_non_null(w->path);
    assert_non_null(w->message);
    assert_true(w->message[0] != '\0');
    assert_true((unsigned)w->code < MAREY_WARNING_CODE_COUNT);
    if (l->count < 16) snprintf(l->paths[l->count], sizeof l->paths[0], "%s", w->path);
    l->by_code[w->code]++;
    l->count++;
}

static bool logged_path(const warn_log *l, const char *path)
{
    for (int i = 0; i < l->count && i < 16; i++)
        if (!strcmp(l->paths[i], path)) return true;
    return false;
}

static void test_repairs_are_reported(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    marey_primitive *p = &a->meshes[0].primitives[0];
    p->weights[4] = 0.5f; /* vertex 1: 0.5 + 0.25, sums to 0.75 */
    p->normals[0] = 3;    /* vertex 0: (3, 0, 1) */
    p->joints[9] = 1;     /* vertex 2: joint 1 twice (0.5 + 0.5) */
    p->joints[8] = 1;
    a->clips[0].track_count = 4; /* keep the bezier (resampled: a warning) */
    warn_log log;
    memset(&log, 0, sizeof log);
    marey_gltf_write_report report;
    memset(&report, 0xff, sizeof report); /* the writer zeroes it first */
    marey_gltf_write_options o;
    memset(&o, 0, sizeof o);
    o.warning = on_warning;
    o.warning_user = &log;
    o.report = &report;
    marey_buffer out;
    assert_int_equal(marey_gltf_write_memory(a, &o, &out, NULL), MAREY_OK);
    assert_true(log.count >= 4);
    /* The report counts what the callback was given, code by code. */
    assert_int_equal(report.warning_count, (uint32_t)log.count);
    for (int k = 0; k < MAREY_WARNING_CODE_COUNT; k++)
        assert_int_equal(report.warnings_by_code[k], (uint32_t)log.by_code[k]);
    assert_true(log.by_code[MAREY_WARNING_REPAIRED] >= 3);
    assert_int_equal(log.by_code[MAREY_WARNING_APPROXIMATED], 1); /* the bezier */
    /* Each warning names the output element it is about. */
    assert_true(logged_path(&log, "meshes[0].primitives[0].attributes.NORMAL"));
    assert_true(logged_path(&log, "meshes[0].primitives[0].attributes"));
    assert_true(logged_path(&log, "animations[0].samplers[3]"));
    doc d;
    doc_glb(&d, out.data, out.size);
    mareyi_json *attrs = get(at(get(item(&d, "meshes", 0), "primitives"), 0), "attributes");
    int ct, nc;
    uint32_t n;
    double *w = acc_read(&d, (int)num(attrs, "WEIGHTS_0"), &ct, &n, &nc);
    double *j = acc_read(&d, (int)num(attrs, "JOINTS_0"), &ct, &n, &nc);
    for (uint32_t v = 0; v < n; v++) {
        double s = w[4 * v] + w[4 * v + 1] + w[4 * v + 2] + w[4 * v + 3];
        assert_near(s, 1.0, 2e-7); /* a few float ulps */
    }
    assert_near(w[4], 2.0 / 3.0, 1e-7);
    assert_true(w[8] == 1.0 && w[9] == 0.0 && j[9] == 0); /* merged */
    double *nr = acc_read(&d, (int)num(attrs, "NORMAL"), &ct, &n, &nc);
    assert_near(nr[0] * nr[0] + nr[1] * nr[1] + nr[2] * nr[2], 1.0, 1e-6);
    free(w);
    free(j);
    free(nr);
    doc_free(&d);
    marey_buffer_free(&out);
    /* Without a callback the warnings are still counted. */
    o.warning = NULL;
    assert_int_equal(marey_gltf_write_memory(a, &o, &out, NULL), MAREY_OK);
    assert_int_equal(report.warning_count, (uint32_t)log.count);
    marey_buffer_free(&out);
    marey_asset_free(a);
}

static void test_index_component_types(void **state)
{
    (void)state;
    uint32_t counts[4] = {255, 256, 65535, 65536};
    int want[4] = {5121, 5123, 5123, 5125};
    /* 254 is the largest UNSIGNED_BYTE index (255 restarts primitives), so index 255
     * needs UNSIGNED_SHORT, and index 65535 UNSIGNED_INT. */
    for (int t = 0; t < 4; t++) {
        marey_asset *a = fx_skinned_asset();
        a->clip_count = 0;
        marey_primitive *p = &a->meshes[1].primitives[0];
        p->target_count = 0;
        a->meshes[1].weight_count = 0;
        uint32_t nv = counts[t];
        float *pos = FX_NEW(a, float, (size_t)nv * 3);
        for (uint32_t i = 0; i < nv; i++) pos[3 * i] = (float)i;
        p->positions = pos;
        p->normals = NULL;
        p->vertex_count = nv;
        p->mode = MAREY_PRIMITIVE_POINTS;
        p->index_count = 3;
        p->indices = FX_NEW(a, uint32_t, 3);
        p->indices[0] = 0;
        p->indices[1] = nv - 1;
        p->indices[2] = 1;
        doc d;
        write_doc(a, MAREY_GLTF_CONTAINER_GLB, &d);
        mareyi_json *prim = at(get(item(&d, "meshes", 1), "primitives"), 0);
        assert_int_equal(num(prim, "mode"), 0);
        int ct, nc;
        uint32_t n;
        double *ix = acc_read(&d, (int)num(prim, "indices"), &ct, &n, &nc);
        assert_int_equal(ct, want[t]);
        assert_int_equal(ix[1], nv - 1);
        free(ix);
        doc_free(&d);
        marey_asset_free(a);
    }
}

static void expect_error(marey_asset *a, marey_result want, const char *path_part)
{
    marey_buffer out;
    memset(&out, 0xff, sizeof out);
    marey_error err;
    memset(&err, 0, sizeof err);
    marey_gltf_write_options o;
    memset(&o, 0, sizeof o);
    marey_result r = marey_gltf_write_memory(a, &o, &out, &err);
    if (r != want) fail_msg("result %d, wanted %d (%s: %s)", r, want, err.path, err.message);
    assert_null(out.data);
    assert_int_equal(out.size, 0);
    marey_buffer_free(&out); /* a zeroed buffer is accepted */
    if (path_part && !strstr(err.path, path_part))
        fail_msg("path '%s' lacks '%s' (%s)", err.path, path_part, err.message);
    assert_true(err.message[0] != '\0');
    marey_asset_free(a);
}

static void test_invalid_inputs_fail_with_path(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    a->meshes[0].primitives[0].indices[4] = 9;
    expect_error(a, MAREY_ERROR_INVALID_DATA, "meshes[0].primitives[0].indices");

    a = fx_skinned_asset();
    a->meshes[1].primitives[0].positions[4] = NAN;
    expect_error(a, MAREY_ERROR_INVALID_DATA, "meshes[1].primitives[0].attributes.POSITION");

    a = fx_skinned_asset();
    a->clips[0].tracks[5].joint = a->nodes[0].joint; /* weights on a node without morphs */
    expect_error(a, MAREY_ERROR_INVALID_DATA, "clips[0].tracks[5]");

    a = fx_skinned_asset();
    a->meshes[0].primitives[0].joints[5] = 7; /* past the skin's 2 joints */
    expect_error(a, MAREY_ERROR_INVALID_DATA, "JOINTS");

    a = fx_skinned_asset();
    a->nodes[2].skin = -1; /* skinned mesh without a skin */
    expect_error(a, MAREY_ERROR_INVALID_DATA, "nodes[2]");

    a = fx_skinned_asset();
    a->skeleton.joint_count = 2; /* skeleton not built for every node */
    expect_error(a, MAREY_ERROR_INVALID_ARGUMENT, NULL);

    a = fx_skinned_asset();
    ((float *)a->clips[0].tracks[1].curve.times)[2] = 0.25f; /* times must increase */
    expect_error(a, MAREY_ERROR_INVALID_DATA, "clips[0].tracks[1]");

    a = fx_skinned_asset();
    a->clips[0].tracks[1].curve.dim = 3; /* rotation needs 4 */
    expect_error(a, MAREY_ERROR_INVALID_DATA, "clips[0].tracks[1]");

    assert_int_equal(marey_gltf_write_memory(NULL, NULL, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
}

static void test_write_file_atomic(void **state)
{
    (void)state;
    char path[512], gpath[512];
    snprintf(path, sizeof path, "%s/atomic.glb", marey_test_tmpdir());
    snprintf(gpath, sizeof gpath, "%s/atomic.gltf", marey_test_tmpdir());
    marey_asset *a = fx_skinned_asset();
    marey_gltf_write_options o;
    memset(&o, 0, sizeof o);
    assert_int_equal(marey_gltf_write_file(a, path, &o, NULL), MAREY_OK);
    assert_int_equal(marey_gltf_write_file(a, gpath, &o, NULL), MAREY_OK);
    size_t n, gn;
    char *b = marey_test_read_file(path, &n), *g = marey_test_read_file(gpath, &gn);
    assert_non_null(b);
    assert_memory_equal(b, "glTF", 4); /* .glb: binary */
    assert_int_equal(g[0], '{');       /* .gltf: JSON */
    /* The file (streamed to its temporary) holds the same bytes as the memory output,
     * and the memory .gltf is NUL-terminated text. */
    marey_buffer mem;
    assert_int_equal(marey_gltf_write_memory(a, &o, &mem, NULL), MAREY_OK);
    assert_int_equal(mem.size, n);
    assert_memory_equal(mem.data, b, n);
    marey_buffer_free(&mem);
    o.container = MAREY_GLTF_CONTAINER_EMBEDDED;
    assert_int_equal(marey_gltf_write_memory(a, &o, &mem, NULL), MAREY_OK);
    assert_int_equal(mem.size, gn);
    assert_memory_equal(mem.data, g, gn);
    assert_int_equal(((const char *)mem.data)[mem.size], '\0');
    marey_buffer_free(&mem);
    o.container = MAREY_GLTF_CONTAINER_AUTO;
    free(g);
    /* A failing write leaves the old file as it was, and no temporary beside it. */
    a->meshes[0].primitives[0].indices[0] = 100;
    marey_error err;
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_gltf_write_file(a, path, &o, &err), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(err.file, "atomic.glb"));
    size_t n2;
    char *b2 = marey_test_read_file(path, &n2);
    assert_int_equal(n, n2);
    assert_memory_equal(b, b2, n);
    free(b);
    free(b2);
    a->meshes[0].primitives[0].indices[0] = 0;
    /* An unwritable place is an IO error naming the file. */
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_gltf_write_file(a, "/nonexistent-dir/x.glb", &o, &err), MAREY_ERROR_IO);
    assert_string_equal(err.file, "/nonexistent-dir/x.glb");
    marey_asset_free(a);
}

static void test_empty_asset(void **state)
{
    (void)state;
    marey_asset *a = marey_asset_create(NULL);
    doc d;
    write_doc(a, MAREY_GLTF_CONTAINER_GLB, &d);
    assert_null(get(d.json, "buffers"));
    assert_null(get(d.json, "accessors"));
    assert_string_equal(mareyi_json_string_value(get(get(d.json, "asset"), "version")), "2.0");
    doc_free(&d);
    marey_asset_free(a);
}

/* ---- round trip through marey's loader ---------------------------------------------------- */

static void assert_floats_bits(const float *a, const float *b, size_t n, const char *what)
{
    assert_true((a == NULL) == (b == NULL));
    if (!a) return;
    for (size_t k = 0; k < n; k++)
        if (memcmp(&a[k], &b[k], 4)) fail_msg("%s[%zu]: %.9g != %.9g", what, k, (double)a[k], (double)b[k]);
}

static marey_asset *reload(const marey_asset *a, marey_gltf_container c)
{
    marey_gltf_write_options o;
    memset(&o, 0, sizeof o);
    o.container = c;
    marey_buffer out;
    assert_int_equal(marey_gltf_write_memory(a, &o, &out, NULL), MAREY_OK);
    marey_load_options lo;
    memset(&lo, 0, sizeof lo);
    lo.quiet = true;
    marey_asset *b = NULL;
    marey_error err;
    memset(&err, 0, sizeof err);
    marey_result r = marey_gltf_load_memory(out.data, out.size, NULL, "written", &lo, &b, &err);
    marey_buffer_free(&out);
    if (r != MAREY_OK) fail_msg("reload failed: %s: %s", err.path, err.message);
    return b;
}

static void check_round_trip(marey_gltf_container container)
{
    marey_asset *a = fx_skinned_asset();
    marey_asset *b = reload(a, container);
    assert_int_equal(b->node_count, a->node_count);
    for (uint32_t i = 0; i < a->node_count; i++) {
        assert_string_equal(b->nodes[i].name, a->nodes[i].name);
        assert_int_equal(b->nodes[i].parent, a->nodes[i].parent);
        assert_int_equal(b->nodes[i].mesh, a->nodes[i].mesh);
        assert_int_equal(b->nodes[i].skin, a->nodes[i].skin);
        assert_int_equal(b->nodes[i].in_scene, a->nodes[i].in_scene);
        marey_transform ta = a->skeleton.rest[a->nodes[i].joint];
        marey_transform tb = b->skeleton.rest[b->nodes[i].joint];
        assert_memory_equal(&ta, &tb, sizeof ta); /* TRS bit for bit */
    }
    assert_int_equal(b->mesh_count, 2);
    for (uint32_t m = 0; m < 2; m++) {
        const marey_primitive *p = &a->meshes[m].primitives[0], *q = &b->meshes[m].primitives[0];
        assert_int_equal(q->vertex_count, p->vertex_count);
        assert_int_equal(q->mode, p->mode);
        size_t nv = p->vertex_count;
        assert_floats_bits(p->positions, q->positions, nv * 3, "positions");
        assert_floats_bits(p->normals, q->normals, nv * 3, "normals");
        assert_floats_bits(p->texcoords, q->texcoords, nv * 2, "texcoords");
        assert_int_equal(q->influence_count, p->influence_count);
        assert_floats_bits(p->weights, q->weights, nv * p->influence_count, "weights");
        for (size_t k = 0; k < nv * p->influence_count; k++)
            if (p->weights[k] > 0) assert_int_equal(q->joints[k], p->joints[k]);
        assert_int_equal(q->index_count, p->index_count);
        if (p->index_count) assert_memory_equal(q->indices, p->indices, p->index_count * 4);
        assert_int_equal(q->target_count, p->target_count);
        for (uint32_t t = 0; t < p->target_count; t++) {
            assert_string_equal(q->targets[t].name, p->targets[t].name);
            assert_floats_bits(p->targets[t].positions, q->targets[t].positions, nv * 3, "target");
            assert_floats_bits(p->targets[t].normals, q->targets[t].normals, nv * 3, "target n");
        }
        assert_int_equal(b->meshes[m].weight_count, a->meshes[m].weight_count);
        assert_floats_bits(a->meshes[m].weights, b->meshes[m].weights, a->meshes[m].weight_count, "mesh weights");
    }
    assert_int_equal(b->skin_count, 1);
    assert_int_equal(b->skins[0].joint_count, 2);
    for (uint32_t j = 0; j < 2; j++)
        assert_int_equal(b->joint_nodes[b->skins[0].joints[j]], a->joint_nodes[a->skins[0].joints[j]]);
    assert_floats_bits(a->skins[0].inverse_bind[0].m, b->skins[0].inverse_bind[0].m, 32, "ibm");
    assert_int_equal(b->material_count, 1);
    assert_floats_bits(a->materials[0].base_color, b->materials[0].base_color, 4, "base colour");
    assert_true(b->materials[0].roughness == 0.5f && b->materials[0].double_sided);
    /* the clip: the same tracks; STEP/LINEAR/HERMITE keys bit for bit, all tracks sampled
     * to the same values (resampled ones within the tolerance of the resampling test) */
    assert_int_equal(b->clip_count, 1);
    const marey_clip *ca = &a->clips[0], *cb = &b->clips[0];
    assert_string_equal(cb->name, "all");
    assert_int_equal(cb->track_count, ca->track_count);
    for (uint32_t t = 0; t < ca->track_count; t++) {
        const marey_track *x = &ca->tracks[t], *y = &cb->tracks[t];
        assert_int_equal(y->path, x->path);
        assert_int_equal(b->joint_nodes[y->joint], a->joint_nodes[x->joint]);
        if (t == 0 || t == 1 || t == 2 || t == 5) {
            assert_int_equal(y->curve.key_count, x->curve.key_count);
            assert_int_equal(y->curve.interp, x->curve.interp);
            size_t n = (size_t)x->curve.key_count * x->curve.dim;
            assert_floats_bits(x->curve.times, y->curve.times, x->curve.key_count, "times");
            assert_floats_bits(x->curve.values, y->curve.values, n, "values");
            if (x->curve.interp == MAREY_INTERP_HERMITE) {
                assert_floats_bits(x->curve.in_tangents, y->curve.in_tangents, n, "in");
                assert_floats_bits(x->curve.out_tangents, y->curve.out_tangents, n, "out");
            }
        }
        for (int s = 0; s <= 100; s++) {
            float tt = (float)s / 100.0f, va[8], vb[8];
            marey_curve_eval(&x->curve, tt, NULL, va, NULL);
            marey_curve_eval(&y->curve, tt, NULL, vb, NULL);
            double dot = 0;
            for (uint32_t k = 0; k < x->curve.dim; k++) dot += va[k] * vb[k];
            double sg = x->curve.type == MAREY_CURVE_QUAT && dot < 0 ? -1 : 1;
            for (uint32_t k = 0; k < x->curve.dim; k++) assert_near(sg * vb[k], va[k], 1e-4);
        }
    }
    marey_asset_free(b);
    marey_asset_free(a);
}

static void test_round_trip_glb(void **state)
{
    (void)state;
    check_round_trip(MAREY_GLTF_CONTAINER_GLB);
}

static void test_round_trip_embedded(void **state)
{
    (void)state;
    check_round_trip(MAREY_GLTF_CONTAINER_EMBEDDED);
}

/* Cameras and node.camera survive a round trip; a node built in code with camera left 0
 * in an asset without cameras gets none. */
static void test_cameras_round_trip(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    doc d;
    write_doc(a, MAREY_GLTF_CONTAINER_GLB, &d);
    assert_null(get(d.json, "cameras"));
    for (uint32_t i = 0; i < a->node_count; i++) assert_null(get(item(&d, "nodes", (int)i), "camera"));
    doc_free(&d);

    a->camera_count = 2;
    a->cameras = marey_arena_array(&a->arena, 2, sizeof *a->cameras);
    assert_non_null(a->cameras);
    a->cameras[0].name = marey_arena_strdup(&a->arena, "shot");
    a->cameras[0].type = MAREY_CAMERA_PERSPECTIVE;
    a->cameras[0].yfov = 0.7f;
    a->cameras[0].aspect_ratio = 1.7777778f;
    a->cameras[0].znear = 0.05f; /* zfar 0: infinite, so not written */
    a->cameras[1].type = MAREY_CAMERA_ORTHOGRAPHIC;
    a->cameras[1].xmag = 3.5f;
    a->cameras[1].ymag = 2.25f;
    a->cameras[1].znear = 0.0f;
    a->cameras[1].zfar = 40.0f;
    for (uint32_t i = 0; i < a->node_count; i++) a->nodes[i].camera = -1;
    a->nodes[a->node_count - 1].camera = 0;
    a->nodes[0].camera = 1;
    write_doc(a, MAREY_GLTF_CONTAINER_EMBEDDED, &d);
    mareyi_json *c0 = item(&d, "cameras", 0);
    assert_string_equal(mareyi_json_string_value(get(c0, "type")), "perspective");
    assert_null(get(get(c0, "perspective"), "zfar"));
    doc_free(&d);

    marey_asset *b = reload(a, MAREY_GLTF_CONTAINER_GLB);
    assert_int_equal(b->camera_count, 2);
    for (uint32_t k = 0; k < 2; k++) {
        const marey_camera_info *x = &a->cameras[k], *y = &b->cameras[k];
        assert_int_equal(y->type, x->type);
        const float fx[6] = {x->yfov, x->aspect_ratio, x->xmag, x->ymag, x->znear, x->zfar};
        const float fy[6] = {y->yfov, y->aspect_ratio, y->xmag, y->ymag, y->znear, y->zfar};
        assert_floats_bits(fx, fy, 6, "camera");
    }
    assert_string_equal(b->cameras[0].name, "shot");
    assert_null(b->cameras[1].name);
    for (uint32_t i = 0; i < a->node_count; i++) assert_int_equal(b->nodes[i].camera, a->nodes[i].camera);
    marey_asset_free(b);

    /* A camera the spec rejects fails the write, naming it. */
    a->cameras[0].yfov = 0;
    expect_error(a, MAREY_ERROR_INVALID_DATA, "cameras[0]");
}


/* ---- images, samplers, textures, materials ---------------------------------------------- */

static bool texref_equal(const marey_texture_ref *x, const marey_texture_ref *y)
{
    return x->texture == y->texture && x->texcoord == y->texcoord && x->scale == y->scale &&
           x->has_transform == y->has_transform && x->offset[0] == y->offset[0] &&
           x->offset[1] == y->offset[1] && x->rotation == y->rotation &&
           x->uv_scale[0] == y->uv_scale[0] && x->uv_scale[1] == y->uv_scale[1];
}

static void count_warning(const marey_warning *w, void *user)
{
    (void)w;
    (*(int *)user)++;
}

/* The JSON as the spec has it (read with the independent reader), the image bytes in
 * their bufferViews exactly, then everything back through marey's loader. */
static void check_textures(marey_gltf_container container)
{
    static const uint8_t fx_png_bytes[] = FX_PNG_BYTES, fx_jpeg_bytes[] = FX_JPEG_BYTES;
    marey_asset *a = fx_skinned_asset();
    fx_add_textures(a);
    doc d;
    write_doc(a, container, &d);
    /* Image 2 has no bytes: left out, so texture 2 has no source. */
    mareyi_json *images = get(d.json, "images");
    assert_int_equal(mareyi_json_size(images), 2);
    const uint8_t *want[2] = {fx_png_bytes, fx_jpeg_bytes};
    const size_t want_size[2] = {sizeof fx_png_bytes, sizeof fx_jpeg_bytes};
    const char *mime[2] = {"image/png", "image/jpeg"};
    for (int i = 0; i < 2; i++) {
        mareyi_json *img = at(images, i);
        assert_null(get(img, "uri"));
        assert_string_equal(mareyi_json_string_value(get(img, "mimeType")), mime[i]);
        mareyi_json *v = item(&d, "bufferViews", (int)num(img, "bufferView"));
        size_t off = get(v, "byteOffset") ? (size_t)num(v, "byteOffset") : 0;
        assert_int_equal((size_t)num(v, "byteLength"), want_size[i]);
        assert_null(get(v, "target"));
        assert_true(off + want_size[i] <= d.bin_size);
        assert_memory_equal(d.bin + off, want[i], want_size[i]);
    }
    assert_string_equal(mareyi_json_string_value(get(at(images, 0), "name")), "checker");
    mareyi_json *s0 = item(&d, "samplers", 0), *s1 = item(&d, "samplers", 1);
    assert_int_equal(num(s0, "magFilter"), 9728);
    assert_int_equal(num(s0, "minFilter"), 9985);
    assert_int_equal(num(s0, "wrapS"), 33071);
    assert_int_equal(num(s0, "wrapT"), 33648);
    assert_int_equal(mareyi_json_size(s1), 0); /* defaults left out */
    assert_int_equal(num(item(&d, "textures", 0), "source"), 0);
    assert_int_equal(num(item(&d, "textures", 0), "sampler"), 0);
    assert_null(get(item(&d, "textures", 1), "sampler"));
    assert_null(get(item(&d, "textures", 2), "source"));
    mareyi_json *m = item(&d, "materials", 0);
    mareyi_json *bct = get(get(m, "pbrMetallicRoughness"), "baseColorTexture");
    assert_int_equal(num(bct, "texCoord"), 1);
    mareyi_json *tt = get(get(bct, "extensions"), "KHR_texture_transform");
    assert_non_null(tt);
    assert_true((float)mareyi_json_number_value(at(get(tt, "offset"), 1)) == -0.25f);
    assert_null(get(tt, "texCoord"));
    assert_true((float)num(get(m, "normalTexture"), "scale") == 0.5f);
    assert_true((float)num(get(m, "occlusionTexture"), "strength") == 0.25f);
    assert_non_null(get(get(m, "extensions"), "KHR_materials_unlit"));
    assert_true((float)num(get(get(m, "extensions"), "KHR_materials_emissive_strength"),
                           "emissiveStrength") == 3.0f);
    mareyi_json *used = get(d.json, "extensionsUsed");
    assert_int_equal(mareyi_json_size(used), 3);
    assert_string_equal(mareyi_json_string_value(at(used, 0)), "KHR_texture_transform");
    assert_string_equal(mareyi_json_string_value(at(used, 1)), "KHR_materials_unlit");
    assert_string_equal(mareyi_json_string_value(at(used, 2)), "KHR_materials_emissive_strength");
    assert_null(get(d.json, "extensionsRequired"));
    mareyi_json *attrs = get(at(get(item(&d, "meshes", 0), "primitives"), 0), "attributes");
    assert_acc_floats(&d, (int)num(attrs, "TEXCOORD_1"), a->meshes[0].primitives[0].texcoords1, 8);
    assert_acc_floats(&d, (int)num(attrs, "COLOR_0"), a->meshes[0].primitives[0].colors, 16);
    doc_free(&d);

    /* Read back: every field as written (factors and transforms bit for bit). */
    marey_asset *b = reload(a, container);
    assert_int_equal(b->image_count, 2);
    for (int i = 0; i < 2; i++) {
        assert_int_equal(b->images[i].size, want_size[i]);
        assert_memory_equal(b->images[i].data, want[i], want_size[i]);
        assert_string_equal(b->images[i].mime_type, mime[i]);
    }
    assert_int_equal(b->sampler_count, 2);
    assert_memory_equal(&b->samplers[0].mag_filter, &a->samplers[0].mag_filter,
                        sizeof(marey_sampler) - offsetof(marey_sampler, mag_filter));
    assert_int_equal(b->texture_count, 3);
    assert_int_equal(b->textures[0].source, 0);
    assert_string_equal(b->textures[0].name, "base");
    assert_int_equal(b->textures[1].source, 1);
    assert_int_equal(b->textures[1].sampler, -1);
    assert_int_equal(b->textures[2].source, -1);
    const marey_material *x = &a->materials[0], *y = &b->materials[0];
    assert_true(texref_equal(&x->base_color_texture, &y->base_color_texture));
    assert_true(texref_equal(&x->metallic_roughness_texture, &y->metallic_roughness_texture));
    assert_true(texref_equal(&x->normal_texture, &y->normal_texture));
    assert_true(texref_equal(&x->occlusion_texture, &y->occlusion_texture));
    assert_true(texref_equal(&x->emissive_texture, &y->emissive_texture));
    assert_floats_bits(x->emissive, y->emissive, 3, "emissive");
    assert_true(y->emissive_strength == 3.0f && y->unlit);
    assert_true(y->alpha_mode == MAREY_ALPHA_MASK && y->alpha_cutoff == 0.25f);
    assert_floats_bits(x->base_color, y->base_color, 4, "base colour");
    const marey_primitive *p = &a->meshes[0].primitives[0], *q = &b->meshes[0].primitives[0];
    assert_floats_bits(p->texcoords1, q->texcoords1, 8, "TEXCOORD_1");
    assert_floats_bits(p->colors, q->colors, 16, "COLOR_0");
    marey_asset_free(b);
    marey_asset_free(a);
}

static void test_textures_glb(void **state)
{
    (void)state;
    check_textures(MAREY_GLTF_CONTAINER_GLB);
}

static void test_textures_embedded(void **state)
{
    (void)state;
    check_textures(MAREY_GLTF_CONTAINER_EMBEDDED);
}

/* What is left out says so; bad references fail naming them. */
static void test_texture_warnings_and_errors(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset();
    fx_add_textures(a);
    marey_gltf_write_options o;
    memset(&o, 0, sizeof o);
    int warnings = 0;
    o.warning = count_warning;
    o.warning_user = &warnings;
    marey_gltf_write_report rep;
    o.report = &rep;
    marey_buffer out;
    assert_int_equal(marey_gltf_write_memory(a, &o, &out, NULL), MAREY_OK);
    marey_buffer_free(&out);
    /* image 2 left out, texture 2 without source */
    assert_int_equal(rep.warnings_by_code[MAREY_WARNING_IGNORED], 2);
    assert_int_equal(warnings, (int)rep.warning_count);
    /* An asset without textures whose references were left zero-initialised (index 0)
     * writes no texture reference. */
    marey_asset *z = fx_skinned_asset();
    memset(&z->materials[0].normal_texture, 0, sizeof z->materials[0].normal_texture);
    doc d;
    write_doc(z, MAREY_GLTF_CONTAINER_GLB, &d);
    assert_null(get(item(&d, "materials", 0), "normalTexture"));
    assert_null(get(d.json, "textures"));
    assert_null(get(d.json, "extensionsUsed"));
    doc_free(&d);
    marey_asset_free(z);
    /* A coordinate set a primitive using the material lacks: the references to it are
     * left out (the validator wants the set); an image core glTF does not hold (KTX2)
     * is left out too. */
    a->meshes[0].primitives[0].texcoords1 = NULL;
    a->images[0].mime_type = marey_arena_strdup(&a->arena, "image/ktx2");
    assert_int_equal(marey_gltf_write_memory(a, &o, &out, NULL), MAREY_OK);
    doc_glb(&d, out.data, out.size);
    marey_buffer_free(&out);
    mareyi_json *m0 = item(&d, "materials", 0);
    assert_null(get(get(m0, "pbrMetallicRoughness"), "baseColorTexture"));
    assert_null(get(m0, "occlusionTexture"));
    assert_non_null(get(m0, "normalTexture"));
    assert_int_equal(mareyi_json_size(get(d.json, "images")), 1);
    /* The transform went with its reference: unlit and emissive strength remain. */
    assert_int_equal(mareyi_json_size(get(d.json, "extensionsUsed")), 2);
    assert_string_equal(mareyi_json_string_value(at(get(d.json, "extensionsUsed"), 0)),
                        "KHR_materials_unlit");
    doc_free(&d);
    /* images 0 and 2, textures 0 and 2 without source, two references */
    assert_int_equal(rep.warnings_by_code[MAREY_WARNING_IGNORED], 6);
    marey_asset_free(a);
    a = fx_skinned_asset();
    fx_add_textures(a);
    a->materials[0].emissive_texture.texture = 3;
    expect_error(a, MAREY_ERROR_INVALID_DATA, "materials[0].emissiveTexture");
    a = fx_skinned_asset();
    fx_add_textures(a);
    a->textures[1].source = 3;
    expect_error(a, MAREY_ERROR_INVALID_DATA, "textures[1]");
    a = fx_skinned_asset();
    fx_add_textures(a);
    a->materials[0].base_color_texture.rotation = NAN;
    expect_error(a, MAREY_ERROR_INVALID_DATA, "baseColorTexture");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_glb_layout_and_header),
        cmocka_unit_test(test_glb_padding_bytes),
        cmocka_unit_test(test_nodes_scene_trs),
        cmocka_unit_test(test_no_scene_flags_means_all_roots),
        cmocka_unit_test(test_matrix_node_kept_unless_animated),
        cmocka_unit_test(test_mesh_attributes_exact),
        cmocka_unit_test(test_morph_targets),
        cmocka_unit_test(test_skin_and_material),
        cmocka_unit_test(test_textures_glb),
        cmocka_unit_test(test_textures_embedded),
        cmocka_unit_test(test_texture_warnings_and_errors),
        cmocka_unit_test(test_animation_interpolations),
        cmocka_unit_test(test_mixed_and_negative_times),
        cmocka_unit_test(test_repairs_are_reported),
        cmocka_unit_test(test_index_component_types),
        cmocka_unit_test(test_invalid_inputs_fail_with_path),
        cmocka_unit_test(test_write_file_atomic),
        cmocka_unit_test(test_empty_asset),
        cmocka_unit_test(test_round_trip_glb),
        cmocka_unit_test(test_round_trip_embedded),
        cmocka_unit_test(test_cameras_round_trip),
    };
    return marey_test_run(tests, NULL, NULL);
}
