/* glTF 2.0 writer: the document, the binary buffer, nodes, meshes, skins, materials,
 * cameras and the .glb / embedded .gltf containers. Animations are in gltf_write_anim.c.
 *
 * Everything goes into one buffer. Each accessor gets its own buffer view, tightly
 * packed and 4-byte aligned, so byteStride is never needed (glTF 2.0 §3.6.2.4 only
 * requires it when several accessors share a vertex view) but for quantised attributes
 * padded to 4 bytes.
 *
 * With options->meshopt every view of a whole number of elements of a size the codec
 * takes is compressed (EXT_meshopt_compression, required): vertex data and animation keys
 * by the ATTRIBUTES codec, indices by TRIANGLES or INDICES. The views then lie in a second,
 * fallback buffer without data, and the first buffer holds the streams (and what is not
 * compressed: images). The codecs are lossless, so nothing is lost but bytes.
 * With options->quantize, KHR_mesh_quantization (required) as gltfpack writes it by
 * default: positions as 14-bit UNSIGNED_SHORT over one box for the whole asset, its
 * dequantisation folded into every skin's inverse bind matrices (so only assets whose
 * meshes are all skinned get quantised positions), normals and tangents as normalised
 * BYTE, texture coordinates in [0, 1] as normalised UNSIGNED_SHORT, weights as normalised
 * UNSIGNED_BYTE. Animation is left as it is.
 */
#include "gltf_write_internal.h"
#include "gltf_meshopt.h"
#include "services.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* A normal, tangent or rotation whose length is within this of 1 is written untouched;
 * further off, it is normalised. The Khronos validator rejects lengths off 1 by more than
 * about 6.7e-3 (measured: |q| = 0.995 passes, 0.99 fails); 1e-3 leaves a wide margin and
 * keeps the slightly denormalised keys of real files (SimpleSkin's |q| = 0.99985) bit for
 * bit, so what a loader gave us survives a round trip. */
#define UNIT_TOL 1e-3
/* Weights whose sum is within this of 1 are kept as they are. The validator allows a
 * few float ulps per weight; a sum off by more is renormalised. */
#define WEIGHT_SUM_TOL 2e-7

/* ---- failures and warnings ---------------------------------------------------------- */

bool mareyi_gw_fail(mareyi_gw *w, marey_result result, const char *path, const char *fmt, ...)
{
    if (w->result != MAREY_OK) return false; /* keep the first failure */
    w->result = result;
    va_list ap;
    va_start(ap, fmt);
    mareyi_vfail(w->error, result, fmt, ap);
    va_end(ap);
    if (path) mareyi_error_where(w->error, NULL, path, 0, 0);
    return false;
}

bool mareyi_gw_oom(mareyi_gw *w)
{
    return mareyi_gw_fail(w, MAREY_ERROR_OUT_OF_MEMORY, NULL, "out of memory writing glTF");
}

void mareyi_gw_warn(mareyi_gw *w, marey_warning_code code, const char *path, const char *fmt, ...)
{
    char msg[MAREY_ERROR_MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    w->report.warning_count++;
    if ((unsigned)code < MAREY_WARNING_CODE_COUNT) w->report.warnings_by_code[code]++;
    mareyi_warn_sink sink = {w->warning, w->warning_user, 0};
    mareyi_warn(&sink, code, path, 0, "%s", msg);
}

/* ---- scratch memory: the options' allocator ----------------------------------------- */

/* A zero-byte request still takes one byte, so that NULL always means failure whatever
 * the allocator does with 0; mareyi_gw_free rounds the same way. */
static size_t scratch_bytes(size_t count, size_t size, bool *overflow)
{
    *overflow = size && count > SIZE_MAX / size;
    size_t n = *overflow ? 0 : count * size;
    return n ? n : 1;
}

void *mareyi_gw_alloc(mareyi_gw *w, size_t count, size_t size)
{
    bool overflow;
    size_t n = scratch_bytes(count, size, &overflow);
    void *p = overflow ? NULL : marey_alloc(&w->allocator, n);
    if (!p) {
        mareyi_gw_oom(w);
        return NULL;
    }
    memset(p, 0, n);
    return p;
}

void mareyi_gw_free(mareyi_gw *w, void *ptr, size_t count, size_t size)
{
    bool overflow;
    if (ptr) marey_free(&w->allocator, ptr, scratch_bytes(count, size, &overflow));
}

void *mareyi_gw_grow(mareyi_gw *w, void *ptr, size_t old_count, size_t new_count, size_t size)
{
    bool o1, o2;
    size_t old_n = scratch_bytes(old_count, size, &o1), new_n = scratch_bytes(new_count, size, &o2);
    void *p = o2 ? NULL
                 : ptr ? marey_realloc(&w->allocator, ptr, old_n, new_n)
                       : marey_alloc(&w->allocator, new_n);
    if (!p) {
        mareyi_gw_oom(w);
        return NULL;
    }
    size_t keep = ptr ? old_n : 0;
    if (new_n > keep) memset((char *)p + keep, 0, new_n - keep);
    return p;
}

bool mareyi_gw_check_finite(mareyi_gw *w, const float *data, size_t n, const char *path)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(data[i]))
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                  "value %zu is not finite (%g)", i, (double)data[i]);
    return true;
}

/* ---- JSON helpers: any allocation failure is recorded and checked at the end --------- */

static mareyi_json *add(mareyi_gw *w, mareyi_json *obj, const char *key, mareyi_json *item)
{
    if (!item) {
        mareyi_gw_oom(w);
        return NULL;
    }
    if (!obj) {
        mareyi_json_free(item);
        return NULL;
    }
    bool ok = key ? mareyi_json_put(obj, key, item) : mareyi_json_append(obj, item);
    if (!ok) {
        mareyi_json_free(item);
        mareyi_gw_oom(w);
        return NULL;
    }
    return item;
}

static void add_num(mareyi_gw *w, mareyi_json *obj, const char *key, double v)
{
    add(w, obj, key, mareyi_json_new_number(&w->allocator, v));
}

static void add_str(mareyi_gw *w, mareyi_json *obj, const char *key, const char *s)
{
    add(w, obj, key, mareyi_json_new_string(&w->allocator, s));
}

/* Floats go through double, which the printer writes with up to 17 digits: the text reads back
 * to the same double, hence to the same float. */
static mareyi_json *float_array(mareyi_gw *w, mareyi_json *obj, const char *key, const float *v, size_t n)
{
    mareyi_json *a = add(w, obj, key, mareyi_json_new_array(&w->allocator));
    for (size_t i = 0; a && i < n; i++) add(w, a, NULL, mareyi_json_new_number(&w->allocator, (double)v[i]));
    return a;
}

/* ---- the binary buffer ------------------------------------------------------------- */

/* The view of `count` elements of `elem` bytes (0: not an element array, never
 * compressed) compressed with EXT_meshopt_compression, or -2 when the codec does not take
 * that layout. byte_stride: written as the view's byteStride when not 0. */
static int add_meshopt_view(mareyi_gw *w, const void *data, size_t size, int target,
                            size_t elem, size_t count, size_t byte_stride)
{
    mareyi_meshopt_mode mode = target == MAREYI_GL_ELEMENT_ARRAY_BUFFER
                                   ? (w->index_triangles && count % 3 == 0 ? MAREYI_MESHOPT_TRIANGLES
                                                                           : MAREYI_MESHOPT_INDICES)
                                   : MAREYI_MESHOPT_ATTRIBUTES;
    bool ok = mode == MAREYI_MESHOPT_ATTRIBUTES ? elem && elem % 4 == 0 && elem <= 256
                                                : elem == 2 || elem == 4;
    if (!ok || !count || size != elem * count) return -2;
    size_t cap = mode == MAREYI_MESHOPT_ATTRIBUTES ? mareyi_meshopt_attributes_bound(count, elem)
                                                   : mareyi_meshopt_indices_bound(count, count);
    uint8_t *enc = (uint8_t *)mareyi_gw_alloc(w, cap ? cap : 1, 1);
    uint32_t *idx = NULL;
    if (!enc) return -1;
    size_t n = 0;
    if (mode == MAREYI_MESHOPT_ATTRIBUTES) {
        n = mareyi_meshopt_encode_attributes(enc, cap, data, count, elem);
    } else if ((idx = (uint32_t *)mareyi_gw_alloc(w, count, sizeof *idx)) != NULL) {
        for (size_t i = 0; i < count; i++) {
            uint16_t s16;
            if (elem == 2) memcpy(&s16, (const uint8_t *)data + 2 * i, 2), idx[i] = s16;
            else memcpy(&idx[i], (const uint8_t *)data + 4 * i, 4);
        }
        n = mareyi_meshopt_encode_indices(enc, cap, idx, count, mode == MAREYI_MESHOPT_TRIANGLES);
        mareyi_gw_free(w, idx, count, sizeof *idx);
    }
    static const uint8_t zeros[4] = {0, 0, 0, 0};
    size_t offset = w->bin.size;
    if (w->result == MAREY_OK && !n)
        mareyi_gw_fail(w, MAREY_ERROR_UNSUPPORTED, NULL,
                       "EXT_meshopt_compression: the encoder refused a view of %zu elements of "
                       "%zu bytes%s",
                       count, elem, mareyi_meshopt_available() ? "" : " (built without meshoptimizer)");
    if (w->result == MAREY_OK && (!mareyi_strbuf_append(&w->bin, enc, n) ||
                                  !mareyi_strbuf_append(&w->bin, zeros, ((n + 3) & ~(size_t)3) - n)))
        mareyi_gw_oom(w);
    mareyi_gw_free(w, enc, cap ? cap : 1, 1);
    if (w->result != MAREY_OK) return -1;
    mareyi_json *v = add(w, w->views, NULL, mareyi_json_new_object(&w->allocator));
    add_num(w, v, "buffer", 1);
    if (w->fallback_size) add_num(w, v, "byteOffset", (double)w->fallback_size);
    add_num(w, v, "byteLength", (double)size);
    if (byte_stride) add_num(w, v, "byteStride", (double)byte_stride);
    if (target) add_num(w, v, "target", target);
    mareyi_json *e = add(w, add(w, v, "extensions", mareyi_json_new_object(&w->allocator)),
                         "EXT_meshopt_compression", mareyi_json_new_object(&w->allocator));
    add_num(w, e, "buffer", 0);
    if (offset) add_num(w, e, "byteOffset", (double)offset);
    add_num(w, e, "byteLength", (double)n);
    add_num(w, e, "byteStride", (double)elem);
    add_str(w, e, "mode", mareyi_meshopt_mode_name(mode));
    add_num(w, e, "count", (double)count);
    w->fallback_size += (size + 3) & ~(size_t)3;
    return w->result == MAREY_OK ? w->view_count++ : -1;
}

static int add_view_ex(mareyi_gw *w, const void *data, size_t size, int target, size_t elem,
                       size_t count, size_t byte_stride)
{
    if (w->result != MAREY_OK) return -1;
    if (w->meshopt && elem) {
        int v = add_meshopt_view(w, data, size, target, elem, count, byte_stride);
        if (v != -2) return v;
    }
    if (size > UINT32_MAX)
        return mareyi_gw_fail(w, MAREY_ERROR_LIMIT, NULL, "a buffer view of %zu bytes is too large",
                              size),
               -1;
    static const uint8_t zeros[4] = {0, 0, 0, 0};
    size_t offset = w->bin.size;
    if (!mareyi_strbuf_append(&w->bin, data, size) ||
        !mareyi_strbuf_append(&w->bin, zeros, ((size + 3) & ~(size_t)3) - size))
        return mareyi_gw_oom(w), -1;
    mareyi_json *v = add(w, w->views, NULL, mareyi_json_new_object(&w->allocator));
    add_num(w, v, "buffer", 0);
    if (offset) add_num(w, v, "byteOffset", (double)offset);
    add_num(w, v, "byteLength", (double)size);
    if (byte_stride) add_num(w, v, "byteStride", (double)byte_stride);
    if (target) add_num(w, v, "target", target);
    return w->result == MAREY_OK ? w->view_count++ : -1;
}

static int add_view(mareyi_gw *w, const void *data, size_t size, int target)
{
    return add_view_ex(w, data, size, target, 0, 0, 0);
}

static const char *type_name(int ncomp)
{
    switch (ncomp) {
    case 1: return "SCALAR";
    case 2: return "VEC2";
    case 3: return "VEC3";
    case 4: return "VEC4";
    case 16: return "MAT4";
    default: return NULL;
    }
}

static int accessor_json(mareyi_gw *w, int view, int component, uint32_t count, const char *type,
                         const float *min, const float *max, int ncomp, bool normalized);

int mareyi_gw_accessor(mareyi_gw *w, const void *data, size_t size, int target, int component,
                       uint32_t count, const char *type, const float *min, const float *max,
                       int ncomp)
{
    int view = add_view_ex(w, data, size, target, count && size % count == 0 ? size / count : 0,
                           count, 0);
    if (view < 0) return -1;
    return accessor_json(w, view, component, count, type, min, max, ncomp, false);
}

/* The accessor over view `view`. */
static int accessor_json(mareyi_gw *w, int view, int component, uint32_t count, const char *type,
                         const float *min, const float *max, int ncomp, bool normalized)
{
    mareyi_json *a = add(w, w->accessors, NULL, mareyi_json_new_object(&w->allocator));
    if (normalized) add(w, a, "normalized", mareyi_json_new_bool(&w->allocator, true));
    add_num(w, a, "bufferView", view);
    add_num(w, a, "componentType", component);
    add_num(w, a, "count", count);
    add_str(w, a, "type", type);
    if (min) float_array(w, a, "min", min, (size_t)ncomp);
    if (max) float_array(w, a, "max", max, (size_t)ncomp);
    return w->result == MAREY_OK ? w->accessor_count++ : -1;
}

int mareyi_gw_float_accessor(mareyi_gw *w, const float *data, uint32_t count, int ncomp,
                             int target, bool minmax)
{
    float mn[16], mx[16];
    if (minmax) {
        for (int c = 0; c < ncomp; c++) mn[c] = mx[c] = count ? data[c] : 0.0f;
        for (uint32_t i = 1; i < count; i++)
            for (int c = 0; c < ncomp; c++) {
                float v = data[(size_t)i * (size_t)ncomp + (size_t)c];
                if (v < mn[c]) mn[c] = v;
                if (v > mx[c]) mx[c] = v;
            }
    }
    return mareyi_gw_accessor(w, data, (size_t)count * (size_t)ncomp * sizeof(float), target,
                              MAREYI_GL_FLOAT, count, type_name(ncomp), minmax ? mn : NULL,
                              minmax ? mx : NULL, ncomp);
}

/* ---- small numeric repairs --------------------------------------------------------------- */

/* Normalises v (n components) when its length is off 1 by more than UNIT_TOL. A zero or
 * vanishing vector becomes `fallback`. Returns true when v changed. */
static bool unitize(float *v, int n, const float *fallback)
{
    double l2 = 0;
    for (int i = 0; i < n; i++) l2 += (double)v[i] * (double)v[i];
    double l = sqrt(l2);
    if (fabs(l - 1.0) <= UNIT_TOL) return false;
    if (l < 1e-20) {
        memcpy(v, fallback, (size_t)n * sizeof *v);
        return true;
    }
    for (int i = 0; i < n; i++) v[i] = (float)((double)v[i] / l);
    return true;
}

static const float unit_z[3] = {0, 0, 1}, unit_x[3] = {1, 0, 0}, quat_id[4] = {0, 0, 0, 1};

bool mareyi_gw_unit_quat(float q[4]) { return unitize(q, 4, quat_id); }

/* ---- nodes and scene ----------------------------------------------------------------- */

static bool is_default_trs(const marey_transform *t, int what)
{
    switch (what) {
    case 0: return t->translation.x == 0 && t->translation.y == 0 && t->translation.z == 0;
    case 1:
        return t->rotation.x == 0 && t->rotation.y == 0 && t->rotation.z == 0 &&
               t->rotation.w == 1;
    default: return t->scale.x == 1 && t->scale.y == 1 && t->scale.z == 1;
    }
}

static uint32_t mesh_target_count(const marey_mesh *m)
{
    return m->primitive_count ? m->primitives[0].target_count : 0;
}

static bool write_nodes(mareyi_gw *w, const bool *skin_ok)
{
    const marey_asset *a = w->asset;
    uint32_t n = a->node_count;
    if (!n) return true;
    mareyi_json *nodes = add(w, w->root, "nodes", mareyi_json_new_array(&w->allocator));
    bool any_in_scene = false;
    for (uint32_t i = 0; i < n; i++) any_in_scene |= a->nodes[i].in_scene;
    char path[64];
    for (uint32_t i = 0; i < n && w->result == MAREY_OK; i++) {
        const marey_node *nd = &a->nodes[i];
        snprintf(path, sizeof path, "nodes[%u]", i);
        mareyi_json *o = add(w, nodes, NULL, mareyi_json_new_object(&w->allocator));
        if (nd->name) add_str(w, o, "name", nd->name);
        mareyi_json *children = NULL;
        for (uint32_t c = 0; c < n; c++) {
            if (a->nodes[c].parent != (int32_t)i) continue;
            if (!children) children = add(w, o, "children", mareyi_json_new_array(&w->allocator));
            add(w, children, NULL, mareyi_json_new_number(&w->allocator, c));
        }
        const float *m = nd->matrix.m;
        bool matrix_ok = nd->has_matrix && m[3] == 0 && m[7] == 0 && m[11] == 0 && m[15] == 1;
        if (nd->has_matrix && !matrix_ok)
            mareyi_gw_warn(w, MAREY_WARNING_REPAIRED, path,
                           "the matrix is not affine; its TRS decomposition is written");
        if (matrix_ok && w->animated[i]) matrix_ok = false; /* glTF: animated nodes use TRS */
        if (matrix_ok) {
            if (!mareyi_gw_check_finite(w, m, 16, path)) return false;
            float_array(w, o, "matrix", m, 16);
        } else {
            marey_transform t = a->skeleton.rest[nd->joint];
            if (!mareyi_gw_check_finite(w, &t.translation.x, 3, path) ||
                !mareyi_gw_check_finite(w, &t.rotation.x, 4, path) ||
                !mareyi_gw_check_finite(w, &t.scale.x, 3, path))
                return false;
            float q[4] = {t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w};
            if (mareyi_gw_unit_quat(q)) {
                t.rotation = marey_quat_make(q[0], q[1], q[2], q[3]);
                char rp[96];
                snprintf(rp, sizeof rp, "%s.rotation", path);
                mareyi_gw_warn(w, MAREY_WARNING_REPAIRED, rp, "normalised to unit length");
            }
            if (!is_default_trs(&t, 0)) float_array(w, o, "translation", &t.translation.x, 3);
            if (!is_default_trs(&t, 1)) float_array(w, o, "rotation", &t.rotation.x, 4);
            if (!is_default_trs(&t, 2)) float_array(w, o, "scale", &t.scale.x, 3);
        }
        if (nd->mesh >= 0) add_num(w, o, "mesh", nd->mesh);
        if (nd->skin >= 0 && skin_ok[i]) add_num(w, o, "skin", nd->skin);
        /* Only an index into asset.cameras counts: nodes built in code leave camera 0. */
        if (marey_asset_node_camera(a, i)) add_num(w, o, "camera", nd->camera);
        if (nd->weight_count) {
            uint32_t tc = nd->mesh >= 0 ? mesh_target_count(&a->meshes[nd->mesh]) : 0;
            if (tc != nd->weight_count)
                mareyi_gw_warn(w, MAREY_WARNING_IGNORED, path,
                               "%u node weights for %u morph targets; left out",
                               nd->weight_count, tc);
            else if (!nd->weights)
                return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "weights is NULL");
            else if (mareyi_gw_check_finite(w, nd->weights, tc, path))
                float_array(w, o, "weights", nd->weights, tc);
        }
    }
    /* The default scene: the roots that are in it. An asset that marks no node at all
     * (built in code with in_scene left false) gets every root. A Z-up asset (URDF) has
     * them under one more node, last, that turns them upright for glTF's +Y up:
     * Rx(−90°), as marey's view draws it (marey/asset.h). */
    mareyi_json *scenes = add(w, w->root, "scenes", mareyi_json_new_array(&w->allocator));
    mareyi_json *scene = add(w, scenes, NULL, mareyi_json_new_object(&w->allocator));
    mareyi_json *roots = NULL;
    if (a->up_axis == MAREY_UP_Z) {
        mareyi_json *up = add(w, nodes, NULL, mareyi_json_new_object(&w->allocator));
        add_str(w, up, "name", "Z-up to Y-up");
        static const float rx[4] = {-0.70710678f, 0, 0, 0.70710678f};
        float_array(w, up, "rotation", rx, 4);
        roots = add(w, up, "children", mareyi_json_new_array(&w->allocator));
        mareyi_json *scene_nodes = add(w, scene, "nodes", mareyi_json_new_array(&w->allocator));
        add(w, scene_nodes, NULL, mareyi_json_new_number(&w->allocator, n));
    }
    uint32_t left_out = 0;
    for (uint32_t i = 0; i < n; i++) {
        if (a->nodes[i].parent >= 0) continue;
        if (any_in_scene && !a->nodes[i].in_scene) {
            left_out++;
            continue;
        }
        if (!roots) roots = add(w, scene, "nodes", mareyi_json_new_array(&w->allocator));
        add(w, roots, NULL, mareyi_json_new_number(&w->allocator, i));
    }
    add_num(w, w->root, "scene", 0);
    (void)left_out; /* such roots stay nodes outside the scene, as in the source */
    return w->result == MAREY_OK;
}

/* ---- meshes --------------------------------------------------------------------------- */

static int quantized_weights(mareyi_gw *w, const float *wset, uint32_t nv);

/* Skinning data: `sets` JOINTS/WEIGHTS pairs of 4. Repairs what the validator rejects
 * (repeated joints, negative weights, sums off 1) and counts the repairs. */
static bool write_skinning(mareyi_gw *w, const marey_primitive *p, uint32_t max_joints,
                           mareyi_json *attrs, const char *path)
{
    uint32_t nv = p->vertex_count, ni = p->influence_count;
    uint32_t sets = (ni + 3) / 4, stride = sets * 4;
    if (!p->joints || !p->weights)
        return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                              "influence_count is %u but joints or weights is NULL", ni);
    size_t total = (size_t)nv * stride, set = (size_t)nv * 4;
    uint16_t *jo = (uint16_t *)mareyi_gw_alloc(w, total, sizeof *jo);
    float *we = (float *)mareyi_gw_alloc(w, total, sizeof *we);
    uint8_t *jb = (uint8_t *)mareyi_gw_alloc(w, set, 1);
    float *wset = (float *)mareyi_gw_alloc(w, set, sizeof *wset);
    uint16_t *jset = (uint16_t *)mareyi_gw_alloc(w, set, sizeof *jset);
    bool ok = jo && we && jb && wset && jset;
    uint32_t merged = 0, renormalised = 0, negative = 0, empty = 0;
    uint16_t max_j = 0;
    for (uint32_t v = 0; ok && v < nv; v++) {
        const uint16_t *sj = p->joints + (size_t)v * ni;
        const float *sw = p->weights + (size_t)v * ni;
        uint16_t *dj = jo + (size_t)v * stride;
        float *dw = we + (size_t)v * stride;
        double sum = 0;
        for (uint32_t k = 0; k < ni; k++) {
            float wt = sw[k];
            if (!isfinite(wt)) {
                char ep[256];
                snprintf(ep, sizeof ep, "%s.WEIGHTS", path);
                ok = mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, ep,
                                    "vertex %u: weight %u is not finite", v, k);
                break;
            }
            if (wt < 0) {
                wt = 0;
                negative++;
            }
            dj[k] = sj[k];
            dw[k] = wt;
            if (wt > 0 && sj[k] >= max_joints) {
                char ep[256];
                snprintf(ep, sizeof ep, "%s.JOINTS", path);
                ok = mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, ep,
                                    "vertex %u: joint %u >= the skin's %u joints", v, sj[k],
                                    max_joints);
                break;
            }
            /* A joint already used by this vertex: merge the weights into the first. */
            for (uint32_t e = 0; e < k; e++)
                if (dw[e] > 0 && dw[k] > 0 && dj[e] == dj[k]) {
                    dw[e] += dw[k];
                    dw[k] = 0;
                    merged++;
                    break;
                }
            sum += wt;
        }
        if (!ok) break;
        if (sum <= 0) {
            /* No influence at all: bind the vertex to joint 0, as three.js does. */
            memset(dj, 0, stride * sizeof *dj);
            memset(dw, 0, stride * sizeof *dw);
            dw[0] = 1;
            empty++;
        } else if (fabs(sum - 1.0) > WEIGHT_SUM_TOL) {
            for (uint32_t k = 0; k < ni; k++) dw[k] = (float)((double)dw[k] / sum);
            renormalised++;
        }
        /* A zero-weight slot names joint 0 (the validator warns about anything else, and
         * the value means nothing). */
        for (uint32_t k = 0; k < stride; k++) {
            if (dw[k] == 0) dj[k] = 0;
            if (dj[k] > max_j) max_j = dj[k];
        }
    }
    if (ok && merged)
        mareyi_gw_warn(w, MAREY_WARNING_REPAIRED, path, "%u repeated joint influences merged",
                       merged);
    if (ok && negative)
        mareyi_gw_warn(w, MAREY_WARNING_REPAIRED, path, "%u negative weights set to 0", negative);
    if (ok && empty)
        mareyi_gw_warn(w, MAREY_WARNING_REPAIRED, path,
                       "%u vertices without weight bound to joint 0", empty);
    if (ok && renormalised)
        mareyi_gw_warn(w, MAREY_WARNING_REPAIRED, path,
                       "weights of %u vertices renormalised to sum to 1", renormalised);
    bool bytes = max_j <= 255;
    for (uint32_t s = 0; ok && s < sets; s++) {
        for (uint32_t v = 0; v < nv; v++)
            for (uint32_t k = 0; k < 4; k++) {
                size_t src = (size_t)v * stride + s * 4 + k, dst = (size_t)v * 4 + k;
                wset[dst] = we[src];
                jset[dst] = jo[src];
                jb[dst] = (uint8_t)jo[src];
            }
        char name[32];
        int ja = bytes ? mareyi_gw_accessor(w, jb, (size_t)nv * 4, MAREYI_GL_ARRAY_BUFFER,
                                            MAREYI_GL_UNSIGNED_BYTE, nv, "VEC4", NULL, NULL, 4)
                       : mareyi_gw_accessor(w, jset, (size_t)nv * 8, MAREYI_GL_ARRAY_BUFFER,
                                            MAREYI_GL_UNSIGNED_SHORT, nv, "VEC4", NULL, NULL, 4);
        int wa = w->quantize ? quantized_weights(w, wset, nv)
                             : mareyi_gw_float_accessor(w, wset, nv, 4, MAREYI_GL_ARRAY_BUFFER, false);
        if (ja < 0 || wa < 0) {
            ok = false;
            break;
        }
        snprintf(name, sizeof name, "JOINTS_%u", s);
        add_num(w, attrs, name, ja);
        snprintf(name, sizeof name, "WEIGHTS_%u", s);
        add_num(w, attrs, name, wa);
    }
    mareyi_gw_free(w, jo, total, sizeof *jo);
    mareyi_gw_free(w, we, total, sizeof *we);
    mareyi_gw_free(w, jb, set, 1);
    mareyi_gw_free(w, wset, set, sizeof *wset);
    mareyi_gw_free(w, jset, set, sizeof *jset);
    return ok && w->result == MAREY_OK;
}

static bool write_indices(mareyi_gw *w, const marey_primitive *p, mareyi_json *o, const char *path)
{
    uint32_t n = p->index_count, mx = 0;
    char ip[128];
    snprintf(ip, sizeof ip, "%s.indices", path);
    for (uint32_t i = 0; i < n; i++) {
        if (p->indices[i] >= p->vertex_count)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, ip,
                                  "index %u (%u) >= vertex count %u", i, p->indices[i],
                                  p->vertex_count);
        if (p->indices[i] > mx) mx = p->indices[i];
    }
    /* The largest value of each type is the primitive restart value, which glTF forbids
     * in index data: UNSIGNED_BYTE holds indices up to 254, UNSIGNED_SHORT up to 65534. */
    int acc;
    w->index_triangles = p->mode == MAREY_PRIMITIVE_TRIANGLES;
    if (mx < 255 && !w->meshopt) { /* the index codecs take 2 or 4 bytes */
        uint8_t *b = (uint8_t *)mareyi_gw_alloc(w, n, 1);
        if (!b) return false;
        for (uint32_t i = 0; i < n; i++) b[i] = (uint8_t)p->indices[i];
        acc = mareyi_gw_accessor(w, b, n, MAREYI_GL_ELEMENT_ARRAY_BUFFER, MAREYI_GL_UNSIGNED_BYTE,
                                 n, "SCALAR", NULL, NULL, 1);
        mareyi_gw_free(w, b, n, 1);
    } else if (mx < 65535) {
        uint16_t *s = (uint16_t *)mareyi_gw_alloc(w, n, sizeof *s);
        if (!s) return false;
        for (uint32_t i = 0; i < n; i++) s[i] = (uint16_t)p->indices[i];
        acc = mareyi_gw_accessor(w, s, (size_t)n * 2, MAREYI_GL_ELEMENT_ARRAY_BUFFER,
                                 MAREYI_GL_UNSIGNED_SHORT, n, "SCALAR", NULL, NULL, 1);
        mareyi_gw_free(w, s, n, sizeof *s);
    } else {
        acc = mareyi_gw_accessor(w, p->indices, (size_t)n * 4, MAREYI_GL_ELEMENT_ARRAY_BUFFER,
                                 MAREYI_GL_UNSIGNED_INT, n, "SCALAR", NULL, NULL, 1);
    }
    w->index_triangles = false;
    if (acc < 0) return false;
    add_num(w, o, "indices", acc);
    return w->result == MAREY_OK;
}

/* ---- KHR_mesh_quantization ------------------------------------------------------------- */

#define GL_BYTE 5120
#define POSITION_BITS 14

/* A vertex attribute of `count` elements of `elem` bytes (padded to 4 when the natural
 * size `natural` is not a multiple of 4: the view then gets byteStride = elem). */
static int quant_accessor(mareyi_gw *w, const void *data, uint32_t count, size_t elem,
                          size_t natural, int component, const char *type, bool normalized,
                          const float *min, const float *max, int ncomp)
{
    int view = add_view_ex(w, data, (size_t)count * elem, MAREYI_GL_ARRAY_BUFFER, elem, count,
                           elem != natural ? elem : 0);
    if (view < 0) return -1;
    w->quantized = true;
    return accessor_json(w, view, component, count, type, min, max, ncomp, normalized);
}

/* Positions go on one grid for the whole asset, so one dequantisation D = T(offset) S(scale)
 * serves every mesh; it goes into the inverse bind matrices (IBM D), which is exact, and
 * so only when every node with a mesh has a skin (an unskinned mesh would need D in its
 * node, which its children would inherit). The grid has 2^14 - 1 steps along the box's
 * longest side, uniform, as gltfpack's default. */
static void plan_positions(mareyi_gw *w)
{
    const marey_asset *a = w->asset;
    bool any = false;
    for (uint32_t i = 0; i < a->node_count; i++)
        if (a->nodes[i].mesh >= 0) {
            if (a->nodes[i].skin < 0) return;
            any = true;
        }
    if (!any) return;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t m = 0; m < a->mesh_count; m++)
        for (uint32_t k = 0; k < a->meshes[m].primitive_count; k++) {
            const marey_primitive *p = &a->meshes[m].primitives[k];
            for (size_t v = 0; p->positions && v < (size_t)p->vertex_count * 3; v++) {
                if (!isfinite(p->positions[v])) return; /* the writer's check names it */
                lo[v % 3] = fminf(lo[v % 3], p->positions[v]);
                hi[v % 3] = fmaxf(hi[v % 3], p->positions[v]);
            }
        }
    if (!(lo[0] <= hi[0])) return;
    float extent = fmaxf(hi[0] - lo[0], fmaxf(hi[1] - lo[1], hi[2] - lo[2]));
    w->qpos_scale = extent > 0 ? extent / (float)((1 << POSITION_BITS) - 1) : 1.0f;
    memcpy(w->qpos_offset, lo, sizeof lo);
    w->quantize_positions = true;
}

static bool write_quantized_positions(mareyi_gw *w, const float *src, uint32_t n,
                                      mareyi_json *attrs, const char *path)
{
    char ap[160];
    snprintf(ap, sizeof ap, "%s.POSITION", path);
    if (!mareyi_gw_check_finite(w, src, (size_t)n * 3, ap)) return false;
    uint16_t *q = (uint16_t *)mareyi_gw_alloc(w, (size_t)n * 4, sizeof *q);
    if (!q) return false;
    float mn[3] = {65535, 65535, 65535}, mx[3] = {0, 0, 0};
    const float top = (float)((1 << POSITION_BITS) - 1);
    for (uint32_t v = 0; v < n; v++)
        for (int c = 0; c < 3; c++) {
            float f = (src[(size_t)v * 3 + c] - w->qpos_offset[c]) / w->qpos_scale;
            f = f < 0 ? 0 : f > top ? top : f;
            uint16_t u = (uint16_t)lrintf(f);
            q[(size_t)v * 4 + c] = u;
            mn[c] = fminf(mn[c], u);
            mx[c] = fmaxf(mx[c], u);
        }
    int acc = quant_accessor(w, q, n, 8, 6, MAREYI_GL_UNSIGNED_SHORT, "VEC3", false, mn, mx, 3);
    mareyi_gw_free(w, q, (size_t)n * 4, sizeof *q);
    if (acc < 0) return false;
    add_num(w, attrs, "POSITION", acc);
    return true;
}

/* Unit vectors (dim 3: normals, 4: tangents with w = ±1) as normalised BYTE, 4 bytes per
 * element (a normal's fourth byte is padding): c = round(127 f), f = c / 127. */
static bool write_quantized_vectors(mareyi_gw *w, const float *unit, uint32_t n, int dim,
                                    mareyi_json *attrs, const char *attr)
{
    int8_t *q = (int8_t *)mareyi_gw_alloc(w, (size_t)n * 4, 1);
    if (!q) return false;
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < dim; c++) {
            float f = unit[i * (size_t)dim + (size_t)c];
            f = f < -1 ? -1 : f > 1 ? 1 : f;
            q[i * 4 + (size_t)c] = (int8_t)lrintf(f * 127.0f);
        }
    int acc = quant_accessor(w, q, n, 4, (size_t)dim, GL_BYTE, dim == 4 ? "VEC4" : "VEC3", true,
                             NULL, NULL, dim);
    mareyi_gw_free(w, q, (size_t)n * 4, 1);
    if (acc < 0) return false;
    add_num(w, attrs, attr, acc);
    return true;
}

/* Texture coordinates as normalised UNSIGNED_SHORT (c = round(65535 f)) when all lie in
 * [0, 1]; false with nothing written otherwise (the caller writes floats). */
static bool write_quantized_texcoords(mareyi_gw *w, const float *src, uint32_t n,
                                      mareyi_json *attrs, const char *attr, bool *done)
{
    *done = false;
    for (size_t i = 0; i < (size_t)n * 2; i++)
        if (!(src[i] >= 0 && src[i] <= 1)) return true;
    uint16_t *q = (uint16_t *)mareyi_gw_alloc(w, (size_t)n * 2, sizeof *q);
    if (!q) return false;
    for (size_t i = 0; i < (size_t)n * 2; i++) q[i] = (uint16_t)lrintf(src[i] * 65535.0f);
    int acc = quant_accessor(w, q, n, 4, 4, MAREYI_GL_UNSIGNED_SHORT, "VEC2", true, NULL, NULL, 2);
    mareyi_gw_free(w, q, (size_t)n * 2, sizeof *q);
    if (acc < 0) return false;
    add_num(w, attrs, attr, acc);
    *done = true;
    return true;
}

/* Weights (sets of 4 summing to 1) as normalised UNSIGNED_BYTE: each rounded down to
 * k/255, then the units left given to the largest remainders, so that every vertex's
 * bytes sum to exactly 255 (what the validator checks). */
static int quantized_weights(mareyi_gw *w, const float *wset, uint32_t nv)
{
    uint8_t *q = (uint8_t *)mareyi_gw_alloc(w, (size_t)nv * 4, 1);
    if (!q) return -1;
    for (size_t v = 0; v < nv; v++) {
        const float *f = wset + v * 4;
        double sum = (double)f[0] + f[1] + f[2] + f[3], rem[4];
        int total = 0;
        for (int k = 0; k < 4; k++) {
            double x = sum > 0 ? f[k] / sum * 255.0 : (k == 0 ? 255.0 : 0.0);
            int b = (int)floor(x);
            q[v * 4 + (size_t)k] = (uint8_t)b;
            rem[k] = x - b;
            total += b;
        }
        for (; total < 255; total++) {
            int best = 0;
            for (int k = 1; k < 4; k++)
                if (rem[k] > rem[best]) best = k;
            q[v * 4 + (size_t)best]++;
            rem[best] = -1;
        }
    }
    int acc = quant_accessor(w, q, nv, 4, 4, MAREYI_GL_UNSIGNED_BYTE, "VEC4", true, NULL, NULL, 4);
    mareyi_gw_free(w, q, (size_t)nv * 4, 1);
    return acc;
}

/* Copies n vectors of `dim` (3 or 4) and makes their xyz unit length (and w = ±1 for
 * tangents), counting the repairs. */
static float *unit_vectors(mareyi_gw *w, const float *src, uint32_t n, int dim, uint32_t *fixed)
{
    float *d = (float *)mareyi_gw_alloc(w, (size_t)n * (size_t)dim, sizeof *d);
    if (!d) return NULL;
    memcpy(d, src, (size_t)n * (size_t)dim * sizeof *d);
    *fixed = 0;
    for (uint32_t i = 0; i < n; i++) {
        float *v = d + (size_t)i * (size_t)dim;
        bool f = unitize(v, 3, dim == 4 ? unit_x : unit_z);
        if (dim == 4 && v[3] != 1 && v[3] != -1) {
            v[3] = v[3] < 0 ? -1.0f : 1.0f;
            f = true;
        }
        *fixed += f;
    }
    return d;
}

static bool write_vectors(mareyi_gw *w, const float *src, uint32_t n, int dim, mareyi_json *attrs,
                          const char *attr, const char *path)
{
    char ap[160];
    snprintf(ap, sizeof ap, "%s.attributes.%s", path, attr);
    if (!mareyi_gw_check_finite(w, src, (size_t)n * (size_t)dim, ap)) return false;
    uint32_t fixed = 0;
    float *d = unit_vectors(w, src, n, dim, &fixed);
    if (!d) return false;
    if (fixed)
        mareyi_gw_warn(w, MAREY_WARNING_REPAIRED, ap,
                       "%u of %u vectors normalised to unit length%s", fixed, n,
                       dim == 4 ? " (or w set to ±1)" : "");
    if (w->quantize) {
        bool ok = write_quantized_vectors(w, d, n, dim, attrs, attr);
        mareyi_gw_free(w, d, (size_t)n * (size_t)dim, sizeof *d);
        return ok;
    }
    int acc = mareyi_gw_float_accessor(w, d, n, dim, MAREYI_GL_ARRAY_BUFFER, false);
    mareyi_gw_free(w, d, (size_t)n * (size_t)dim, sizeof *d);
    if (acc < 0) return false;
    add_num(w, attrs, attr, acc);
    return true;
}

static bool write_plain(mareyi_gw *w, const float *src, uint32_t n, int dim, mareyi_json *attrs,
                        const char *attr, const char *path, bool minmax, int target)
{
    char ap[160];
    snprintf(ap, sizeof ap, "%s.%s", path, attr);
    if (!mareyi_gw_check_finite(w, src, (size_t)n * (size_t)dim, ap)) return false;
    int acc = mareyi_gw_float_accessor(w, src, n, dim, target, minmax);
    if (acc < 0) return false;
    add_num(w, attrs, attr, acc);
    return true;
}

static bool write_primitive(mareyi_gw *w, uint32_t mi, uint32_t pi, uint32_t max_joints,
                            mareyi_json *prims)
{
    const marey_asset *a = w->asset;
    const marey_primitive *p = &a->meshes[mi].primitives[pi];
    char path[96];
    snprintf(path, sizeof path, "meshes[%u].primitives[%u]", mi, pi);
    /* glTF allows a primitive without POSITION (the loader keeps one as it is): it is
     * written as it is, with its other attributes. It needs one of them. */
    if (!p->vertex_count || !(p->positions || p->normals || p->tangents || p->texcoords ||
                              p->texcoords1 || p->colors || p->influence_count))
        return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                              "a primitive needs vertices with an attribute (POSITION or another)");
    uint32_t nv = p->vertex_count;
    mareyi_json *o = add(w, prims, NULL, mareyi_json_new_object(&w->allocator));
    mareyi_json *attrs = add(w, o, "attributes", mareyi_json_new_object(&w->allocator));
    char ap[128];
    snprintf(ap, sizeof ap, "%s.attributes", path);
    if (p->positions &&
        (w->quantize_positions ? !write_quantized_positions(w, p->positions, nv, attrs, ap)
                               : !write_plain(w, p->positions, nv, 3, attrs, "POSITION", ap, true,
                                              MAREYI_GL_ARRAY_BUFFER)))
        return false;
    if (p->normals && !write_vectors(w, p->normals, nv, 3, attrs, "NORMAL", path)) return false;
    if (p->tangents && !write_vectors(w, p->tangents, nv, 4, attrs, "TANGENT", path))
        return false;
    for (int set = 0; set < 2; set++) {
        const float *uv = set ? p->texcoords1 : p->texcoords;
        const char *name = set ? "TEXCOORD_1" : "TEXCOORD_0";
        bool done = false;
        if (!uv) continue;
        if (w->quantize && !write_quantized_texcoords(w, uv, nv, attrs, name, &done)) return false;
        if (!done &&
            !write_plain(w, uv, nv, 2, attrs, name, ap, false, MAREYI_GL_ARRAY_BUFFER))
            return false;
    }
    if (p->colors &&
        !write_plain(w, p->colors, nv, 4, attrs, "COLOR_0", ap, false, MAREYI_GL_ARRAY_BUFFER))
        return false;
    if (p->influence_count && !write_skinning(w, p, max_joints, attrs, ap)) return false;
    if (p->indices && p->index_count && !write_indices(w, p, o, path)) return false;
    if (p->mode != MAREY_PRIMITIVE_TRIANGLES) {
        if ((unsigned)p->mode > MAREY_PRIMITIVE_TRIANGLE_FAN)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "unknown mode %d",
                                  (int)p->mode);
        add_num(w, o, "mode", p->mode);
    }
    if (p->material >= 0) {
        if ((uint32_t)p->material >= a->material_count)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "material %d out of range",
                                  p->material);
        add_num(w, o, "material", p->material);
    }
    if (p->target_count) {
        if (!p->targets)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "targets is NULL");
        mareyi_json *targets = add(w, o, "targets", mareyi_json_new_array(&w->allocator));
        for (uint32_t t = 0; t < p->target_count && w->result == MAREY_OK; t++) {
            const marey_morph_target *mt = &p->targets[t];
            char tp[128];
            snprintf(tp, sizeof tp, "%s.targets[%u]", path, t);
            mareyi_json *to = add(w, targets, NULL, mareyi_json_new_object(&w->allocator));
            /* Deltas of an attribute the base mesh lacks mean nothing (and the validator
             * rejects them). */
            const float *tn = p->normals ? mt->normals : NULL;
            const float *tt = p->tangents ? mt->tangents : NULL;
            if ((mt->normals && !tn) || (mt->tangents && !tt))
                mareyi_gw_warn(w, MAREY_WARNING_IGNORED, tp,
                               "normal or tangent deltas without base normals or tangents are "
                               "left out");
            const float *pos = mt->positions;
            float *zeros = NULL;
            if (!pos && !tn && !tt) {
                /* glTF wants at least one attribute per target: zero deltas. */
                zeros = (float *)mareyi_gw_alloc(w, (size_t)nv * 3, sizeof *zeros);
                if (!zeros) return false;
                pos = zeros;
            }
            /* Quantised positions: the deltas in the same units (divided by the grid's
             * step), still float. */
            float *scaled = NULL;
            if (pos && w->quantize_positions) {
                scaled = (float *)mareyi_gw_alloc(w, (size_t)nv * 3, sizeof *scaled);
                if (!scaled) return false;
                for (size_t i = 0; i < (size_t)nv * 3; i++) scaled[i] = pos[i] / w->qpos_scale;
                pos = scaled;
            }
            /* POSITION deltas need min/max like POSITION itself (glTF 2.0 §3.7.2.2). */
            bool ok = !pos || write_plain(w, pos, nv, 3, to, "POSITION", tp, true,
                                              MAREYI_GL_ARRAY_BUFFER);
            mareyi_gw_free(w, scaled, (size_t)nv * 3, sizeof *scaled);
            mareyi_gw_free(w, zeros, (size_t)nv * 3, sizeof *zeros);
            if (!ok) return false;
            if (tn && !write_plain(w, tn, nv, 3, to, "NORMAL", tp, false, MAREYI_GL_ARRAY_BUFFER))
                return false;
            if (tt && !write_plain(w, tt, nv, 3, to, "TANGENT", tp, false, MAREYI_GL_ARRAY_BUFFER))
                return false;
        }
    }
    return w->result == MAREY_OK;
}

static bool write_meshes(mareyi_gw *w)
{
    const marey_asset *a = w->asset;
    if (!a->mesh_count) return true;
    mareyi_json *meshes = add(w, w->root, "meshes", mareyi_json_new_array(&w->allocator));
    for (uint32_t mi = 0; mi < a->mesh_count && w->result == MAREY_OK; mi++) {
        const marey_mesh *m = &a->meshes[mi];
        char path[64];
        snprintf(path, sizeof path, "meshes[%u]", mi);
        if (!m->primitive_count || !m->primitives)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "a mesh needs a primitive");
        /* Joint values must index every skin the mesh is used with. */
        uint32_t max_joints = UINT32_MAX;
        for (uint32_t i = 0; i < a->node_count; i++)
            if (a->nodes[i].mesh == (int32_t)mi && a->nodes[i].skin >= 0 &&
                a->skins[a->nodes[i].skin].joint_count < max_joints)
                max_joints = a->skins[a->nodes[i].skin].joint_count;
        uint32_t tc = m->primitives[0].target_count;
        for (uint32_t pi = 1; pi < m->primitive_count; pi++)
            if (m->primitives[pi].target_count != tc)
                return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                      "primitive %u has %u morph targets, primitive 0 has %u", pi,
                                      m->primitives[pi].target_count, tc);
        mareyi_json *o = add(w, meshes, NULL, mareyi_json_new_object(&w->allocator));
        if (m->name) add_str(w, o, "name", m->name);
        mareyi_json *prims = add(w, o, "primitives", mareyi_json_new_array(&w->allocator));
        for (uint32_t pi = 0; pi < m->primitive_count; pi++)
            if (!write_primitive(w, mi, pi, max_joints, prims)) return false;
        if (m->weight_count) {
            if (m->weight_count != tc || !m->weights)
                mareyi_gw_warn(w, MAREY_WARNING_IGNORED, path,
                               "%u mesh weights for %u morph targets; left out", m->weight_count,
                               tc);
            else if (mareyi_gw_check_finite(w, m->weights, tc, path))
                float_array(w, o, "weights", m->weights, tc);
        }
        /* Target names: the de-facto convention (three.js, Blender) of extras.targetNames. */
        bool named = false;
        for (uint32_t t = 0; t < tc; t++) named |= m->primitives[0].targets[t].name != NULL;
        if (named) {
            mareyi_json *extras = add(w, o, "extras", mareyi_json_new_object(&w->allocator));
            mareyi_json *names = add(w, extras, "targetNames", mareyi_json_new_array(&w->allocator));
            for (uint32_t t = 0; t < tc; t++) {
                const char *s = m->primitives[0].targets[t].name;
                add(w, names, NULL, mareyi_json_new_string(&w->allocator, s ? s : ""));
            }
        }
    }
    return w->result == MAREY_OK;
}

/* ---- skins and materials ---------------------------------------------------------------- */

static bool write_skins(mareyi_gw *w)
{
    const marey_asset *a = w->asset;
    if (!a->skin_count) return true;
    mareyi_json *skins = add(w, w->root, "skins", mareyi_json_new_array(&w->allocator));
    uint32_t nj = a->skeleton.joint_count;
    for (uint32_t si = 0; si < a->skin_count && w->result == MAREY_OK; si++) {
        const marey_skin *s = &a->skins[si];
        char path[64];
        snprintf(path, sizeof path, "skins[%u]", si);
        if (!s->joint_count || !s->joints)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "a skin needs joints");
        mareyi_json *o = add(w, skins, NULL, mareyi_json_new_object(&w->allocator));
        if (s->name) add_str(w, o, "name", s->name);
        if (s->inverse_bind || w->quantize_positions) {
            char ip[96];
            snprintf(ip, sizeof ip, "%s.inverseBindMatrices", path);
            marey_mat4 *ibm = (marey_mat4 *)mareyi_gw_alloc(w, s->joint_count, sizeof *ibm);
            if (!ibm) return false;
            for (uint32_t j = 0; j < s->joint_count; j++)
                ibm[j] = s->inverse_bind ? s->inverse_bind[j] : marey_mat4_identity();
            if (w->quantize_positions)
                /* IBM D, D = T(offset) S(scale): the columns of IBM's linear part scaled,
                 * its translation moved by IBM's image of the offset. */
                for (uint32_t j = 0; j < s->joint_count; j++) {
                    float *m = ibm[j].m;
                    const float *off = w->qpos_offset;
                    for (int r = 0; r < 4; r++) {
                        m[12 + r] += m[r] * off[0] + m[4 + r] * off[1] + m[8 + r] * off[2];
                        m[r] *= w->qpos_scale;
                        m[4 + r] *= w->qpos_scale;
                        m[8 + r] *= w->qpos_scale;
                    }
                }
            uint32_t fixed = 0;
            for (uint32_t j = 0; j < s->joint_count; j++) {
                float *m = ibm[j].m;
                /* The validator rejects inverse bind matrices that are not affine. */
                if (m[3] != 0 || m[7] != 0 || m[11] != 0 || m[15] != 1) {
                    m[3] = m[7] = m[11] = 0;
                    m[15] = 1;
                    fixed++;
                }
            }
            if (fixed)
                mareyi_gw_warn(w, MAREY_WARNING_REPAIRED, ip,
                               "last row of %u matrices set to (0 0 0 1)", fixed);
            int acc = mareyi_gw_check_finite(w, &ibm[0].m[0], (size_t)s->joint_count * 16, ip)
                          ? mareyi_gw_float_accessor(w, &ibm[0].m[0], s->joint_count, 16, 0, false)
                          : -1;
            mareyi_gw_free(w, ibm, s->joint_count, sizeof *ibm);
            if (acc < 0) return false;
            add_num(w, o, "inverseBindMatrices", acc);
        }
        mareyi_json *joints = add(w, o, "joints", mareyi_json_new_array(&w->allocator));
        for (uint32_t j = 0; j < s->joint_count; j++) {
            if (s->joints[j] >= nj)
                return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                      "joint %u is skeleton joint %u of %u", j, s->joints[j], nj);
            for (uint32_t k = 0; k < j; k++)
                if (s->joints[k] == s->joints[j])
                    return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                          "joints %u and %u are the same joint", k, j);
            add(w, joints, NULL, mareyi_json_new_number(&w->allocator, a->joint_nodes[s->joints[j]]));
        }
        if (s->skeleton_root >= 0) {
            if ((uint32_t)s->skeleton_root >= nj)
                return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                      "skeleton root %d out of range", s->skeleton_root);
            add_num(w, o, "skeleton", a->joint_nodes[s->skeleton_root]);
        }
    }
    return w->result == MAREY_OK;
}

/* ---- images, samplers, textures, materials --------------------------------------------
 * Images are written as their encoded bytes, copied exactly, each in a bufferView of the
 * one buffer (the BIN chunk of a GLB, the data: URI of an embedded .gltf). An image with no
 * bytes (the loader could not read it) is left out with a warning, and the textures that
 * used it lose their source. The extensions used are listed in extensionsUsed. */

enum { EXT_TEXTURE_TRANSFORM = 1, EXT_UNLIT = 2, EXT_EMISSIVE_STRENGTH = 4 };

/* The MIME type an image is written with: its own, else its signature's. */
static const char *image_mime(const marey_image *img)
{
    static const uint8_t png[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
    if (img->mime_type) return img->mime_type;
    if (img->size >= 8 && !memcmp(img->data, png, 8)) return "image/png";
    if (img->size >= 3 && img->data[0] == 0xFF && img->data[1] == 0xD8 && img->data[2] == 0xFF)
        return "image/jpeg";
    return NULL;
}

/* Writes images (filling out_index: the written index of each image, or -1), samplers and
 * textures. */
static bool write_textures(mareyi_gw *w, int32_t *out_index)
{
    const marey_asset *a = w->asset;
    if ((a->image_count && !a->images) || (a->sampler_count && !a->samplers) ||
        (a->texture_count && !a->textures))
        return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, "textures",
                              "an image, sampler or texture array is NULL with a non-zero count");
    mareyi_json *images = NULL;
    int32_t written = 0;
    for (uint32_t i = 0; i < a->image_count && w->result == MAREY_OK; i++) {
        const marey_image *img = &a->images[i];
        out_index[i] = -1;
        const char *mime = img->data && img->size ? image_mime(img) : NULL;
        /* Core glTF images are PNG or JPEG; others (KTX2, WebP) need an extension that
         * marey does not write. */
        bool core = mime && (!strcmp(mime, "image/png") || !strcmp(mime, "image/jpeg"));
        if (!core) {
            mareyi_gw_warn(w, MAREY_WARNING_IGNORED, "",
                           "image %u%s%s%s is left out: %s%s", i, img->name ? " (" : "",
                           img->name ? img->name : "", img->name ? ")" : "",
                           !img->data || !img->size ? "its bytes were not read"
                           : mime ? "core glTF holds PNG and JPEG, not "
                                  : "its format is unknown (no MIME type)",
                           img->data && img->size && mime ? mime : "");
            continue;
        }
        if (!images) images = add(w, w->root, "images", mareyi_json_new_array(&w->allocator));
        int view = add_view(w, img->data, img->size, 0);
        if (view < 0) return false;
        mareyi_json *o = add(w, images, NULL, mareyi_json_new_object(&w->allocator));
        if (img->name) add_str(w, o, "name", img->name);
        add_num(w, o, "bufferView", view);
        add_str(w, o, "mimeType", mime);
        out_index[i] = written++;
    }
    if (a->sampler_count) {
        static const int filters[6] = {9728, 9729, 9984, 9985, 9986, 9987};
        static const int wraps[3] = {10497, 33648, 33071};
        mareyi_json *samplers = add(w, w->root, "samplers", mareyi_json_new_array(&w->allocator));
        for (uint32_t i = 0; i < a->sampler_count && w->result == MAREY_OK; i++) {
            const marey_sampler *sm = &a->samplers[i];
            char path[64];
            snprintf(path, sizeof path, "samplers[%u]", i);
            mareyi_json *o = add(w, samplers, NULL, mareyi_json_new_object(&w->allocator));
            if (sm->name) add_str(w, o, "name", sm->name);
            /* magFilter has only NEAREST and LINEAR; a mipmap filter there means the
             * viewer's choice. */
            unsigned mag = (unsigned)sm->mag_filter, min = (unsigned)sm->min_filter;
            if (mag > MAREY_FILTER_LINEAR) {
                mareyi_gw_warn(w, MAREY_WARNING_REPAIRED, path,
                               "mag filter %u is a minification filter; left to the viewer", mag);
                mag = MAREY_FILTER_DEFAULT;
            }
            if (min > MAREY_FILTER_LINEAR_MIPMAP_LINEAR)
                return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "unknown min filter %u",
                                      min);
            if ((unsigned)sm->wrap_s > MAREY_WRAP_CLAMP_TO_EDGE ||
                (unsigned)sm->wrap_t > MAREY_WRAP_CLAMP_TO_EDGE)
                return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "unknown wrap mode");
            if (mag) add_num(w, o, "magFilter", filters[mag - 1]);
            if (min) add_num(w, o, "minFilter", filters[min - 1]);
            if (sm->wrap_s) add_num(w, o, "wrapS", wraps[sm->wrap_s]);
            if (sm->wrap_t) add_num(w, o, "wrapT", wraps[sm->wrap_t]);
        }
    }
    if (a->texture_count) {
        mareyi_json *textures = add(w, w->root, "textures", mareyi_json_new_array(&w->allocator));
        for (uint32_t i = 0; i < a->texture_count && w->result == MAREY_OK; i++) {
            const marey_texture *t = &a->textures[i];
            char path[64];
            snprintf(path, sizeof path, "textures[%u]", i);
            if (t->source >= (int32_t)a->image_count || t->sampler >= (int32_t)a->sampler_count)
                return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                      "source %d or sampler %d is out of range (%u images, %u "
                                      "samplers)",
                                      t->source, t->sampler, a->image_count, a->sampler_count);
            mareyi_json *o = add(w, textures, NULL, mareyi_json_new_object(&w->allocator));
            if (t->name) add_str(w, o, "name", t->name);
            if (t->sampler >= 0) add_num(w, o, "sampler", t->sampler);
            if (t->source >= 0 && out_index[t->source] >= 0)
                add_num(w, o, "source", out_index[t->source]);
            else if (t->source >= 0)
                mareyi_gw_warn(w, MAREY_WARNING_IGNORED, path,
                               "the texture's image %d is left out; the texture has no source",
                               t->source);
        }
    }
    return w->result == MAREY_OK;
}

/* Bit n set: some primitive using material `mi` has no TEXCOORD_n (n = 0, 1). */
static unsigned missing_texcoords(const marey_asset *a, uint32_t mi)
{
    unsigned missing = 0;
    for (uint32_t m = 0; m < a->mesh_count; m++)
        for (uint32_t p = 0; p < a->meshes[m].primitive_count; p++) {
            const marey_primitive *pr = &a->meshes[m].primitives[p];
            if (pr->material != (int32_t)mi) continue;
            missing |= (pr->texcoords ? 0u : 1u) | (pr->texcoords1 ? 0u : 2u);
        }
    return missing;
}

/* A textureInfo (with KHR_texture_transform when the reference has one) as `key` of
 * `parent`; nothing when the reference has no texture. A reference to a coordinate set
 * that a primitive using the material lacks is left out with a warning (the spec wants
 * the set on every primitive that samples it). */
static bool write_texture_ref(mareyi_gw *w, mareyi_json *parent, const char *key,
                              const marey_texture_ref *ref, const char *scale_key,
                              const char *mpath, unsigned missing, unsigned *exts)
{
    /* Index 0 of an asset without textures is a zero-initialised reference (asset.h:
     * readers check 0 <= texture < texture_count), not a fault. */
    if (ref->texture < 0 || !w->asset->texture_count) return true;
    char path[128];
    snprintf(path, sizeof path, "%s.%s", mpath, key);
    if (ref->texcoord > 1 || (missing & (1u << ref->texcoord))) {
        if ((uint32_t)ref->texture < w->asset->texture_count)
            mareyi_gw_warn(w, MAREY_WARNING_IGNORED, path,
                           "left out: a primitive using the material has no TEXCOORD_%u",
                           ref->texcoord);
        else
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                  "texture %d is out of range (%u textures)", ref->texture,
                                  w->asset->texture_count);
        return true;
    }
    if ((uint32_t)ref->texture >= w->asset->texture_count)
        return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                              "texture %d is out of range (%u textures)", ref->texture,
                              w->asset->texture_count);
    float f[6] = {ref->scale, ref->offset[0], ref->offset[1], ref->rotation, ref->uv_scale[0],
                  ref->uv_scale[1]};
    if (!mareyi_gw_check_finite(w, f, ref->has_transform ? 6 : 1, path)) return false;
    mareyi_json *o = add(w, parent, key, mareyi_json_new_object(&w->allocator));
    add_num(w, o, "index", ref->texture);
    if (ref->texcoord) add_num(w, o, "texCoord", ref->texcoord);
    if (scale_key) {
        float v = ref->scale;
        /* occlusionTexture.strength lies in [0, 1] (the schema). */
        if (!strcmp(scale_key, "strength")) v = v < 0 ? 0.0f : v > 1 ? 1.0f : v;
        if (v != 1) add_num(w, o, scale_key, (double)v);
    }
    if (ref->has_transform) {
        mareyi_json *ext = add(w, o, "extensions", mareyi_json_new_object(&w->allocator));
        mareyi_json *tt = add(w, ext, "KHR_texture_transform", mareyi_json_new_object(&w->allocator));
        if (ref->offset[0] != 0 || ref->offset[1] != 0) float_array(w, tt, "offset", ref->offset, 2);
        if (ref->rotation != 0) add_num(w, tt, "rotation", (double)ref->rotation);
        if (ref->uv_scale[0] != 1 || ref->uv_scale[1] != 1)
            float_array(w, tt, "scale", ref->uv_scale, 2);
        *exts |= EXT_TEXTURE_TRANSFORM;
    }
    return w->result == MAREY_OK;
}

static float clamp01(float v) { return v < 0 ? 0.0f : v > 1 ? 1.0f : v; }

static bool write_materials(mareyi_gw *w, unsigned *exts)
{
    const marey_asset *a = w->asset;
    if (!a->material_count) return true;
    mareyi_json *mats = add(w, w->root, "materials", mareyi_json_new_array(&w->allocator));
    for (uint32_t i = 0; i < a->material_count && w->result == MAREY_OK; i++) {
        const marey_material *m = &a->materials[i];
        char path[64];
        snprintf(path, sizeof path, "materials[%u]", i);
        float f[11] = {m->base_color[0], m->base_color[1], m->base_color[2], m->base_color[3],
                       m->metallic, m->roughness, m->emissive[0], m->emissive[1], m->emissive[2],
                       m->emissive_strength, m->alpha_cutoff};
        if (!mareyi_gw_check_finite(w, f, 11, path)) return false;
        /* The factors are bounded to [0, 1] by the schema. */
        for (int k = 0; k < 9; k++) f[k] = clamp01(f[k]);
        mareyi_json *o = add(w, mats, NULL, mareyi_json_new_object(&w->allocator));
        if (m->name) add_str(w, o, "name", m->name);
        mareyi_json *pbr = add(w, o, "pbrMetallicRoughness", mareyi_json_new_object(&w->allocator));
        if (f[0] != 1 || f[1] != 1 || f[2] != 1 || f[3] != 1)
            float_array(w, pbr, "baseColorFactor", f, 4);
        if (f[4] != 1) add_num(w, pbr, "metallicFactor", (double)f[4]);
        if (f[5] != 1) add_num(w, pbr, "roughnessFactor", (double)f[5]);
        char pp[96];
        snprintf(pp, sizeof pp, "%s.pbrMetallicRoughness", path);
        unsigned miss = a->texture_count ? missing_texcoords(a, i) : 0;
        if (!write_texture_ref(w, pbr, "baseColorTexture", &m->base_color_texture, NULL, pp,
                               miss, exts) ||
            !write_texture_ref(w, pbr, "metallicRoughnessTexture", &m->metallic_roughness_texture,
                               NULL, pp, miss, exts) ||
            !write_texture_ref(w, o, "normalTexture", &m->normal_texture, "scale", path, miss,
                               exts) ||
            !write_texture_ref(w, o, "occlusionTexture", &m->occlusion_texture, "strength", path,
                               miss, exts) ||
            !write_texture_ref(w, o, "emissiveTexture", &m->emissive_texture, NULL, path, miss,
                               exts))
            return false;
        /* A strength of 0 (also a zero-initialised material's) means no emission: the
         * factor is left at glTF's default, black. */
        if ((f[6] != 0 || f[7] != 0 || f[8] != 0) && m->emissive_strength != 0)
            float_array(w, o, "emissiveFactor", f + 6, 3);
        if (m->alpha_mode == MAREY_ALPHA_MASK) {
            add_str(w, o, "alphaMode", "MASK");
            if (m->alpha_cutoff != 0.5f && m->alpha_cutoff >= 0)
                add_num(w, o, "alphaCutoff", (double)m->alpha_cutoff);
        } else if (m->alpha_mode == MAREY_ALPHA_BLEND) {
            add_str(w, o, "alphaMode", "BLEND");
        }
        if (m->double_sided) add(w, o, "doubleSided", mareyi_json_new_bool(&w->allocator, true));
        bool strength = m->emissive_strength != 1 && m->emissive_strength > 0;
        if (m->emissive_strength < 0)
            mareyi_gw_warn(w, MAREY_WARNING_REPAIRED, path,
                           "a negative emissive strength is left out (1)");
        if (!m->unlit && !strength) continue;
        mareyi_json *ext = add(w, o, "extensions", mareyi_json_new_object(&w->allocator));
        if (m->unlit) {
            add(w, ext, "KHR_materials_unlit", mareyi_json_new_object(&w->allocator));
            *exts |= EXT_UNLIT;
        }
        if (strength) {
            mareyi_json *es = add(w, ext, "KHR_materials_emissive_strength", mareyi_json_new_object(&w->allocator));
            add_num(w, es, "emissiveStrength", (double)m->emissive_strength);
            *exts |= EXT_EMISSIVE_STRENGTH;
        }
    }
    return w->result == MAREY_OK;
}

/* Images, samplers, textures, materials, then extensionsUsed for what they use. */
static bool write_looks(mareyi_gw *w)
{
    const marey_asset *a = w->asset;
    unsigned exts = 0;
    int32_t *index = NULL;
    if (a->image_count && !(index = (int32_t *)mareyi_gw_alloc(w, a->image_count, sizeof *index)))
        return false;
    bool ok = write_textures(w, index) && write_materials(w, &exts);
    mareyi_gw_free(w, index, a->image_count, sizeof *index);
    if (!ok || !exts) return ok;
    static const char *const names[3] = {"KHR_texture_transform", "KHR_materials_unlit",
                                         "KHR_materials_emissive_strength"};
    mareyi_json *used = add(w, w->root, "extensionsUsed", mareyi_json_new_array(&w->allocator));
    for (int k = 0; k < 3; k++)
        if (exts & (1u << k)) add(w, used, NULL, mareyi_json_new_string(&w->allocator, names[k]));
    return w->result == MAREY_OK;
}

/* glTF 2.0 §5.12-5.14. A camera the spec would reject fails the write rather than produce
 * a file other tools refuse. */
static bool write_cameras(mareyi_gw *w)
{
    const marey_asset *a = w->asset;
    if (!a->camera_count) return true;
    if (!a->cameras)
        return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, "cameras", "cameras is NULL");
    mareyi_json *cams = add(w, w->root, "cameras", mareyi_json_new_array(&w->allocator));
    for (uint32_t i = 0; i < a->camera_count && w->result == MAREY_OK; i++) {
        const marey_camera_info *c = &a->cameras[i];
        char path[64];
        snprintf(path, sizeof path, "cameras[%u]", i);
        float f[6] = {c->yfov, c->aspect_ratio, c->xmag, c->ymag, c->znear, c->zfar};
        if (!mareyi_gw_check_finite(w, f, 6, path)) return false;
        mareyi_json *o = add(w, cams, NULL, mareyi_json_new_object(&w->allocator));
        if (c->name) add_str(w, o, "name", c->name);
        if (c->type == MAREY_CAMERA_PERSPECTIVE) {
            if (!(c->yfov > 0) || !(c->znear > 0) || c->aspect_ratio < 0 ||
                (c->zfar != 0 && !(c->zfar > c->znear)))
                return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                      "perspective camera needs yfov > 0, znear > 0, "
                                      "aspect_ratio >= 0 and zfar 0 or > znear");
            add_str(w, o, "type", "perspective");
            mareyi_json *p = add(w, o, "perspective", mareyi_json_new_object(&w->allocator));
            add_num(w, p, "yfov", (double)c->yfov);
            add_num(w, p, "znear", (double)c->znear);
            if (c->aspect_ratio > 0) add_num(w, p, "aspectRatio", (double)c->aspect_ratio);
            if (c->zfar > 0) add_num(w, p, "zfar", (double)c->zfar);
        } else if (c->type == MAREY_CAMERA_ORTHOGRAPHIC) {
            if (c->xmag == 0 || c->ymag == 0 || !(c->znear >= 0) || !(c->zfar > c->znear))
                return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                      "orthographic camera needs xmag, ymag non-zero and "
                                      "zfar > znear >= 0");
            add_str(w, o, "type", "orthographic");
            mareyi_json *p = add(w, o, "orthographic", mareyi_json_new_object(&w->allocator));
            add_num(w, p, "xmag", (double)c->xmag);
            add_num(w, p, "ymag", (double)c->ymag);
            add_num(w, p, "znear", (double)c->znear);
            add_num(w, p, "zfar", (double)c->zfar);
        } else {
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "unknown camera type %d",
                                  (int)c->type);
        }
    }
    return w->result == MAREY_OK;
}

/* ---- the document ---------------------------------------------------------------------- */

static bool check_asset(mareyi_gw *w, bool *skin_ok)
{
    const marey_asset *a = w->asset;
    if (a->skeleton.joint_count != a->node_count ||
        (a->node_count && (!a->skeleton.rest || !a->joint_nodes || !a->nodes)))
        return mareyi_gw_fail(w, MAREY_ERROR_INVALID_ARGUMENT, NULL,
                              "the skeleton must hold one joint per node "
                              "(marey_asset_build_skeleton): %u joints, %u nodes",
                              a->skeleton.joint_count, a->node_count);
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *nd = &a->nodes[i];
        char path[64];
        snprintf(path, sizeof path, "nodes[%u]", i);
        if (nd->parent < -1 || nd->parent >= (int32_t)a->node_count || nd->parent == (int32_t)i)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "parent %d out of range",
                                  nd->parent);
        if (nd->joint >= a->node_count || a->joint_nodes[nd->joint] != i)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                  "joint %u does not map back to the node", nd->joint);
        if (nd->mesh < -1 || nd->mesh >= (int32_t)a->mesh_count)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "mesh %d out of range",
                                  nd->mesh);
        if (nd->skin < -1 || nd->skin >= (int32_t)a->skin_count)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "skin %d out of range",
                                  nd->skin);
        skin_ok[i] = nd->skin >= 0;
        if (nd->mesh < 0) {
            if (nd->skin >= 0) {
                mareyi_gw_warn(w, MAREY_WARNING_IGNORED, path, "a skin without a mesh is left out");
                skin_ok[i] = false;
            }
            continue;
        }
        const marey_mesh *m = &a->meshes[nd->mesh];
        bool skinned = false;
        for (uint32_t p = 0; p < m->primitive_count; p++)
            skinned |= m->primitives && m->primitives[p].influence_count > 0;
        if (skinned && nd->skin < 0)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                  "mesh %d has joints and weights but the node has no skin",
                                  nd->mesh);
        if (!skinned && nd->skin >= 0) {
            mareyi_gw_warn(w, MAREY_WARNING_IGNORED, path,
                           "mesh %d has no joints and weights; the skin is left out", nd->mesh);
            skin_ok[i] = false;
        }
    }
    return true;
}

static mareyi_json *build_document(mareyi_gw *w, const marey_gltf_write_options *opt)
{
    const marey_asset *a = w->asset;
    w->root = mareyi_json_new_object(&w->allocator);
    if (!w->root) return mareyi_gw_oom(w), NULL;
    mareyi_json *info = add(w, w->root, "asset", mareyi_json_new_object(&w->allocator));
    add_str(w, info, "version", "2.0");
    char gen[64];
    snprintf(gen, sizeof gen, "marey %s", marey_version_string());
    add_str(w, info, "generator", opt && opt->generator ? opt->generator : gen);
    w->accessors = mareyi_json_new_array(&w->allocator);
    w->views = mareyi_json_new_array(&w->allocator);
    if (!w->accessors || !w->views) return mareyi_gw_oom(w), NULL;
    bool *skin_ok = (bool *)mareyi_gw_alloc(w, a->node_count, sizeof *skin_ok);
    w->animated = (uint8_t *)mareyi_gw_alloc(w, a->node_count, 1);
    if (!skin_ok || !w->animated) {
        mareyi_gw_free(w, skin_ok, a->node_count, sizeof *skin_ok);
        return NULL;
    }
    if (w->quantize) plan_positions(w);
    if (check_asset(w, skin_ok) && mareyi_gw_mark_animated(w) && write_nodes(w, skin_ok) &&
        write_meshes(w) && write_skins(w) && write_looks(w) && write_cameras(w))
        mareyi_gw_animations(w);
    mareyi_gw_free(w, skin_ok, a->node_count, sizeof *skin_ok);
    return w->result == MAREY_OK ? w->root : NULL;
}

/* Standard base64 (RFC 4648 §4) with padding, appended to `out`. */
static void base64(mareyi_strbuf *out, const uint8_t *d, size_t n)
{
    static const char tab[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    if (n / 3 + 1 > SIZE_MAX / 4 || !mareyi_strbuf_reserve(out, 4 * ((n + 2) / 3))) {
        out->failed = true;
        return;
    }
    char *o = out->data + out->size;
    size_t i = 0;
    for (; i + 2 < n; i += 3) {
        uint32_t v = (uint32_t)d[i] << 16 | (uint32_t)d[i + 1] << 8 | d[i + 2];
        *o++ = tab[v >> 18];
        *o++ = tab[(v >> 12) & 63];
        *o++ = tab[(v >> 6) & 63];
        *o++ = tab[v & 63];
    }
    if (i < n) {
        uint32_t v = (uint32_t)d[i] << 16 | (i + 1 < n ? (uint32_t)d[i + 1] << 8 : 0);
        *o++ = tab[v >> 18];
        *o++ = tab[(v >> 12) & 63];
        *o++ = i + 1 < n ? tab[(v >> 6) & 63] : '=';
        *o++ = '=';
    }
    *o = '\0';
    out->size = (size_t)(o - out->data);
}

static void put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

/* Where the finished file goes: a buffer (marey_gltf_write_memory) or the temporary file
 * of an atomic write (marey_gltf_write_file), so that a file never needs the whole GLB
 * in memory a second time. */
typedef struct sink {
    mareyi_strbuf *buf;
    FILE *file;
    bool failed;
} sink;

static void put(sink *o, const void *data, size_t size)
{
    if (o->failed || !size) return;
    if (o->buf)
        o->failed = !mareyi_strbuf_append(o->buf, data, size);
    else
        o->failed = fwrite(data, 1, size, o->file) != size;
}

static void put_fill(sink *o, uint8_t byte, size_t n)
{
    uint8_t pad[4];
    memset(pad, byte, sizeof pad);
    put(o, pad, n);
}

/* The writer's state for one call, from the options. */
static void gw_init(mareyi_gw *w, const marey_asset *asset, const marey_gltf_write_options *opt,
                    marey_error *error)
{
    memset(w, 0, sizeof *w);
    w->asset = asset;
    w->error = error;
    w->resample_rate = opt && opt->resample_rate > 0 ? opt->resample_rate : 30.0f;
    w->normalized_rotations = opt && opt->normalized_rotations;
    if (opt) {
        w->allocator = opt->allocator;
        w->warning = opt->warning;
        w->warning_user = opt->warning_user;
        w->meshopt = opt->meshopt;
        w->quantize = opt->quantize;
    }
    mareyi_strbuf_init(&w->bin, &w->allocator);
}

static void gw_release(mareyi_gw *w, const marey_gltf_write_options *opt)
{
    mareyi_json_free(w->root);
    mareyi_json_free(w->views);
    mareyi_json_free(w->accessors);
    w->root = w->views = w->accessors = NULL;
    mareyi_strbuf_free(&w->bin);
    mareyi_gw_free(w, w->animated, w->asset->node_count, 1);
    w->animated = NULL;
    for (uint32_t i = 0; i < w->input_count; i++)
        mareyi_gw_free(w, w->inputs[i].times, w->inputs[i].count, sizeof(float));
    mareyi_gw_free(w, w->inputs, w->input_cap, sizeof *w->inputs);
    w->inputs = NULL;
    if (opt && opt->report) *opt->report = w->report;
}

/* Builds the document and prints its JSON text into `json` (compact for GLB, indented
 * for .gltf). False after a failure recorded in w. */
static bool build_json(mareyi_gw *w, const marey_gltf_write_options *opt, bool glb,
                       mareyi_strbuf *uri, mareyi_strbuf *json)
{
    mareyi_json *root = build_document(w, opt);
    if (!root) return false;
    /* Views and accessors were built on the side; they go in once complete. Empty arrays
     * are not allowed by the schema. */
    if (w->view_count) {
        mareyi_json *buffers = add(w, root, "buffers", mareyi_json_new_array(&w->allocator));
        mareyi_json *b = add(w, buffers, NULL, mareyi_json_new_object(&w->allocator));
        add_num(w, b, "byteLength", (double)w->bin.size);
        if (!glb) {
            /* The data: URI is referenced, not copied, by the tree: it lives in `uri`
             * until the text is printed. */
            mareyi_strbuf_puts(uri, "data:application/octet-stream;base64,");
            base64(uri, (const uint8_t *)w->bin.data, w->bin.size);
            if (uri->failed)
                mareyi_gw_oom(w);
            else
                add(w, b, "uri", mareyi_json_new_string_ref(&w->allocator, uri->data));
        }
        if (w->fallback_size) {
            /* EXT_meshopt_compression's fallback buffer: where the views would lie
             * uncompressed; it holds no data, so the extension is required. */
            mareyi_json *f = add(w, buffers, NULL, mareyi_json_new_object(&w->allocator));
            add_num(w, f, "byteLength", (double)w->fallback_size);
            mareyi_json *fe = add(w, add(w, f, "extensions", mareyi_json_new_object(&w->allocator)),
                                  "EXT_meshopt_compression", mareyi_json_new_object(&w->allocator));
            add(w, fe, "fallback", mareyi_json_new_bool(&w->allocator, true));
        }
        add(w, root, "bufferViews", w->views);
        add(w, root, "accessors", w->accessors);
    } else {
        mareyi_json_free(w->views);
        mareyi_json_free(w->accessors);
    }
    w->views = w->accessors = NULL;
    const char *required[2];
    int nreq = 0;
    if (w->quantized) required[nreq++] = "KHR_mesh_quantization";
    if (w->fallback_size) required[nreq++] = "EXT_meshopt_compression";
    if (nreq) {
        mareyi_json *used = mareyi_json_get(root, "extensionsUsed");
        if (!used) used = add(w, root, "extensionsUsed", mareyi_json_new_array(&w->allocator));
        mareyi_json *req = add(w, root, "extensionsRequired", mareyi_json_new_array(&w->allocator));
        for (int k = 0; k < nreq; k++) {
            add(w, used, NULL, mareyi_json_new_string(&w->allocator, required[k]));
            add(w, req, NULL, mareyi_json_new_string(&w->allocator, required[k]));
        }
    }
    if (w->result != MAREY_OK) return false;
    if (!mareyi_json_print(root, !glb, json)) return mareyi_gw_oom(w);
    return true;
}

/* The bytes of the file: the .gltf text with a final newline, or the GLB (glTF 2.0 §4.4:
 * 12-byte header, JSON chunk padded with spaces, BIN chunk padded with zeros, every
 * chunk 4-byte aligned). */
static void emit(mareyi_gw *w, const char *json, bool glb, sink *o)
{
    size_t jl = strlen(json);
    if (!glb) {
        put(o, json, jl);
        put(o, "\n", 1);
        return;
    }
    size_t bin = w->bin.size;
    size_t jp = (jl + 3) & ~(size_t)3, bp = (bin + 3) & ~(size_t)3;
    size_t size = 12 + 8 + jp + (bin ? 8 + bp : 0);
    if (jl > UINT32_MAX || bin > UINT32_MAX || size > UINT32_MAX) {
        mareyi_gw_fail(w, MAREY_ERROR_LIMIT, NULL,
                       "the GLB would be %zu bytes, over the format's 4 GiB", size);
        return;
    }
    if (o->buf && !mareyi_strbuf_reserve(o->buf, size)) o->failed = true;
    uint8_t head[20];
    memcpy(head, "glTF", 4);
    put_u32(head + 4, 2);
    put_u32(head + 8, (uint32_t)size);
    put_u32(head + 12, (uint32_t)jp);
    put_u32(head + 16, 0x4E4F534Au); /* "JSON" */
    put(o, head, sizeof head);
    put(o, json, jl);
    put_fill(o, ' ', jp - jl);
    if (bin) {
        put_u32(head, (uint32_t)bp);
        put_u32(head + 4, 0x004E4942u); /* "BIN\0" */
        put(o, head, 8);
        put(o, w->bin.data, bin);
        put_fill(o, 0, bp - bin);
    }
}

static bool container_is_glb(const marey_gltf_write_options *options, const char *path);

static marey_result write_to(const marey_asset *asset, const marey_gltf_write_options *opt,
                             const char *path, marey_buffer *out, marey_error *error)
{
    mareyi_gw w;
    gw_init(&w, asset, opt, error);
    bool glb = container_is_glb(opt, path);
    mareyi_strbuf uri, text, json;
    mareyi_strbuf_init(&uri, &w.allocator);
    mareyi_strbuf_init(&text, &w.allocator);
    mareyi_strbuf_init(&json, &w.allocator);
    if (build_json(&w, opt, glb, &uri, &json)) {
        sink o = {0};
        mareyi_atomic_file af;
        memset(&af, 0, sizeof af);
        if (out) {
            o.buf = &text;
        } else {
            marey_result r = mareyi_atomic_open(&af, path, &w.allocator, error);
            if (r != MAREY_OK)
                w.result = r; /* the services' error names the path and the reason */
            o.file = af.file;
        }
        if (w.result == MAREY_OK) emit(&w, json.data, glb, &o);
        if (w.result == MAREY_OK && o.failed) {
            if (out)
                mareyi_gw_oom(&w);
            else
                o.failed = false; /* commit finds the failed write (ferror) and says why */
        }
        if (!out && af.file) {
            if (w.result == MAREY_OK)
                w.result = mareyi_atomic_commit(&af, error);
            else
                mareyi_atomic_abort(&af);
        }
        if (out && w.result == MAREY_OK && !mareyi_strbuf_take(&text, out)) mareyi_gw_oom(&w);
    }
    mareyi_strbuf_free(&json);
    mareyi_strbuf_free(&uri);
    mareyi_strbuf_free(&text);
    gw_release(&w, opt);
    if (w.result != MAREY_OK && path) mareyi_error_where(error, path, NULL, 0, 0);
    return w.result;
}

marey_result marey_gltf_write_memory(const marey_asset *asset,
                                     const marey_gltf_write_options *options, marey_buffer *out,
                                     marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (options && options->report) memset(options->report, 0, sizeof *options->report);
    if (out) memset(out, 0, sizeof *out);
    if (!asset || !out)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "marey_gltf_write_memory: asset and out are required");
    return write_to(asset, options, NULL, out, error);
}

static bool ends_with_glb(const char *path)
{
    size_t n = strlen(path);
    if (n < 4) return false;
    const char *e = path + n - 4;
    return e[0] == '.' && (e[1] | 32) == 'g' && (e[2] | 32) == 'l' && (e[3] | 32) == 'b';
}

/* GLB unless EMBEDDED is asked for, or AUTO picks .gltf from a path not ending in .glb
 * (memory output has no path: GLB). */
static bool container_is_glb(const marey_gltf_write_options *options, const char *path)
{
    marey_gltf_container c = options ? options->container : MAREY_GLTF_CONTAINER_AUTO;
    if (c == MAREY_GLTF_CONTAINER_AUTO) return !path || ends_with_glb(path);
    return c == MAREY_GLTF_CONTAINER_GLB;
}

marey_result marey_gltf_write_file(const marey_asset *asset, const char *path,
                                   const marey_gltf_write_options *options, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (options && options->report) memset(options->report, 0, sizeof *options->report);
    if (!asset || !path || !path[0])
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "marey_gltf_write_file: asset and path are required");
    return write_to(asset, options, path, NULL, error);
}
