/* glTF 2.0 loading: JSON (through src/io/json.h and the services' getters) to a marey_asset.
 *
 * The order of the passes follows the dependencies: buffers and bufferViews (checked
 * against each other once), images (their encoded bytes), samplers, textures, materials,
 * meshes, cameras, nodes (then the parents-first skeleton),
 * skins, scenes, animations. Accessors are read where they are used, so every error about
 * their data names the JSON path of the property that uses them. Every top-level array
 * (and the arrays inside meshes and animations) goes through load_objects, which checks
 * the array, allocates its slots and hands each object to its loader with its path.
 *
 * Memory: everything that stays lives in the asset's arena, whose limit comes from
 * marey_load_options. What is only needed while loading (the JSON tree, external and
 * data: buffers) is counted against the same limit before it is allocated, so a hostile
 * file can make us hold at most `memory_limit` bytes. Every allocation, the JSON tree's
 * included, goes through the options' allocator, and any failure of it is
 * MAREY_ERROR_OUT_OF_MEMORY with nothing left held.
 * The loader never prints: warnings go to asset->warnings and the options' callback.
 */
#include "gltf_load_internal.h"
#include "gltf_meshopt.h"
#include "marey/gltf.h"
#include "services.h"
#include "strbuf.h"
#ifdef MAREY_HAVE_DRACO
#include "gltf_draco.h"
#endif

#include "json.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PATH_MAX_LEN MAREY_ERROR_PATH_MAX

/* glTF componentType values (spec 3.6.2.2). */
enum {
    CT_BYTE = 5120,
    CT_UNSIGNED_BYTE = 5121,
    CT_SHORT = 5122,
    CT_UNSIGNED_SHORT = 5123,
    CT_UNSIGNED_INT = 5125,
    CT_FLOAT = 5126
};

typedef struct buffer_data {
    const uint8_t *data; /* NULL: the buffer has no uri (nor the GLB BIN chunk): valid, but
                            nothing may read it (glTF 2.0, buffers: "When the uri is
                            undefined, the buffer's data is provided by other means") */
    uint64_t length;    /* the declared byteLength (data holds at least that much) */
    marey_buffer owned; /* read or decoded here (external file, data: URI), freed after
                           loading; zeroed for the GLB BIN chunk */
} buffer_data;

typedef struct view_data {
    uint32_t buffer;
    uint64_t offset, length;
    uint32_t stride; /* 0 when byteStride is absent */
    const uint8_t *bytes; /* its length bytes; NULL when its buffer holds no data (a
                             fallback buffer the view is not decoded into) */
    marey_buffer decoded; /* EXT_meshopt_compression: the decoded bytes, freed after loading */
} view_data;

/* An accessor after its definition has been checked. */
typedef struct accessor {
    uint32_t index;
    int32_t view; /* -1: no bufferView, the base values are zeros */
    uint64_t offset;
    uint32_t ctype, csize;
    bool normalized;
    uint32_t count;
    uint32_t comps;       /* components per element */
    uint32_t columns;     /* matrix columns (0 for scalars and vectors) */
    uint32_t elem_size;   /* bytes per element, column padding included */
    uint32_t stride;      /* bytes between elements */
    const char *type;     /* "VEC3" ... */
    const mareyi_json *sparse;
} accessor;

typedef struct ctx {
    marey_asset *asset;
    marey_arena *arena;
    marey_error *error;
    const char *name;
    const char *base_dir;
    const marey_allocator *allocator;
    mareyi_json_ctx json; /* file and error for the services' JSON getters */
    size_t transient; /* bytes held outside the arena while loading */
    marey_load_limits limits; /* the options' limits, defaults filled in */
    const mareyi_json *root;
    const mareyi_json *accessors;
    uint32_t accessor_count;
    float **accessor_cache; /* float reads shared by animation samplers */
    uint32_t buffer_count;
    buffer_data *buffers;
    uint32_t view_count;
    view_data *views;
    uint32_t texture_count; /* the counts of the arrays materials and textures index, */
    uint32_t image_count;   /* known before those arrays are read */
    uint32_t sampler_count;
    const uint8_t *glb_bin;
    size_t glb_bin_size;
    bool is_glb;
    bool meshopt_required; /* EXT_meshopt_compression is in extensionsRequired */
    bool force_glb; /* the file is named .glb: parse it as GLB whatever its first bytes */
    marey_transform *rest; /* node order */
#ifdef MAREY_HAVE_DRACO
    mareyi_draco_mesh *draco;            /* the decoded stream of the primitive being read */
    const mareyi_json *draco_attributes; /* its extension's "attributes" (semantic: id) */
    const mareyi_json *draco_of;         /* the primitive "attributes" they stand for */
    char draco_path[PATH_MAX_LEN];       /* the JSON path of draco_attributes */
#endif
} ctx;

/* Formats a JSON path into a PATH_MAX_LEN buffer (truncated when longer). */
static void pathf(char *dst, const char *fmt, ...) MAREYI_PRINTF(2, 3);
static void pathf(char *dst, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(dst, PATH_MAX_LEN, fmt, ap);
    va_end(ap);
}

/* ---- errors --------------------------------------------------------------------------- */

static marey_result fail(ctx *c, marey_result code, const char *path, const char *fmt, ...)
    MAREYI_PRINTF(4, 5);
static marey_result fail(ctx *c, marey_result code, const char *path, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    mareyi_vfail(c->error, code, fmt, ap);
    va_end(ap);
    mareyi_error_where(c->error, c->name, path ? path : "", 0, 0);
    return code;
}

#define TRY(expr)                                                                              \
    do {                                                                                       \
        marey_result r_ = (expr);                                                              \
        if (r_ != MAREY_OK) return r_;                                                         \
    } while (0)

static size_t limit_left(const ctx *c)
{
    size_t limit = c->arena->limit ? c->arena->limit : SIZE_MAX;
    size_t used = c->arena->used + c->transient;
    return used < limit ? limit - used : 0;
}

/* Arena array with the memory limit reported as such. */
static marey_result alloc_array(ctx *c, const char *path, size_t count, size_t size, void **out)
{
    *out = NULL;
    if (count == 0) count = 1;
    if (size && count > SIZE_MAX / size)
        return fail(c, MAREY_ERROR_LIMIT, path, "%zu elements of %zu bytes overflow the size type",
                    count, size);
    if (count * size > limit_left(c))
        return fail(c, MAREY_ERROR_LIMIT, path,
                    "needs %zu bytes, more than the memory limit leaves (%zu bytes)",
                    count * size, limit_left(c));
    *out = marey_arena_array(c->arena, count, size);
    if (!*out) {
        /* The arena rounds up and adds block headers, so its own limit can still refuse. */
        marey_result r = mareyi_arena_failure(c->arena);
        return fail(c, r, path, "%s allocating %zu bytes",
                    r == MAREY_ERROR_LIMIT ? "over the memory limit" : "out of memory",
                    count * size);
    }
    return MAREY_OK;
}
#define ALLOC(c, path, count, ptr) alloc_array((c), (path), (count), sizeof *(ptr), (void **)&(ptr))

/* A copy of `s` in the arena (NULL stays NULL). */
static marey_result dup_string(ctx *c, const char *path, const char *s, char **out)
{
    *out = NULL;
    if (!s) return MAREY_OK;
    size_t n = strlen(s) + 1;
    TRY(alloc_array(c, path, n, 1, (void **)out));
    memcpy(*out, s, n);
    return MAREY_OK;
}

/* A warning kept in asset->warnings (and passed to the options' callback) with the JSON
 * path it is about. Keeping it can fail only for want of memory, which fails the load:
 * a loader that dropped warnings when short of memory would succeed with less to say. */
static marey_result warn(ctx *c, marey_warning_code code, const char *path, const char *fmt, ...)
    MAREYI_PRINTF(4, 5);
static marey_result warn(ctx *c, marey_warning_code code, const char *path, const char *fmt, ...)
{
    char msg[MAREY_ERROR_MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (!marey_asset_warn_at(c->asset, code, path, 0, "%s", msg))
        return fail(c, MAREY_ERROR_OUT_OF_MEMORY, path, "out of memory keeping a warning");
    return MAREY_OK;
}

/* ---- JSON helpers -------------------------------------------------------------------------
 * Thin layers over the services' typed getters (src/io/services.h), which put the JSON
 * path and the file in every error. What they add is glTF's own vocabulary: indices into
 * the top-level arrays, counts and offsets that may be as large as a buffer, arrays that
 * the schema requires to be non-empty. */

static const mareyi_json *get(const mareyi_json *obj, const char *key) { return mareyi_json_value(obj, key); }

/* Unsigned integer property (index, count, offset) of obj (obj itself when key is NULL).
 * A value above `max` is MAREY_ERROR_LIMIT: the file is well-formed, marey cannot hold it. */
static marey_result get_uint(ctx *c, const mareyi_json *obj, const char *key, const char *path,
                             bool required, uint64_t max, uint64_t def, uint64_t *out)
{
    /* Integers up to 2^53 are exact in the double the JSON tree keeps. */
    const int64_t exact = (int64_t)1 << 53;
    int64_t v = -1;
    *out = def;
    TRY(mareyi_json_int(&c->json, obj, key, path, required, -exact, exact, &v));
    if (!get(obj, key)) return MAREY_OK;
    char p[PATH_MAX_LEN];
    mareyi_json_path_key(p, sizeof p, path, key);
    if (v < 0) return fail(c, MAREY_ERROR_INVALID_DATA, p, "negative value %lld", (long long)v);
    if ((uint64_t)v > max)
        return fail(c, MAREY_ERROR_LIMIT, p, "value %lld is too large (at most %llu)",
                    (long long)v, (unsigned long long)max);
    *out = (uint64_t)v;
    return MAREY_OK;
}

/* An index into a top-level array of `count` elements named `what`; -1 when absent. */
static marey_result get_index(ctx *c, const mareyi_json *obj, const char *key, const char *path,
                              bool required, uint32_t count, const char *what, int32_t *out)
{
    uint64_t v;
    TRY(get_uint(c, obj, key, path, required, INT32_MAX, UINT64_MAX, &v));
    if (v == UINT64_MAX) {
        *out = -1;
        return MAREY_OK;
    }
    if (v >= count) {
        char p[PATH_MAX_LEN];
        mareyi_json_path_key(p, sizeof p, path, key);
        return fail(c, MAREY_ERROR_INVALID_DATA, p, "%s index %llu is out of range (%u %s)", what,
                    (unsigned long long)v, count, what);
    }
    *out = (int32_t)v;
    return MAREY_OK;
}

/* Element k of an array of indices (children, scene nodes, skin joints). */
static marey_result get_index_at(ctx *c, const mareyi_json *arr, uint32_t k, const char *arr_path,
                                 uint32_t count, const char *what, int32_t *out)
{
    char p[PATH_MAX_LEN];
    mareyi_json_path_index(p, sizeof p, arr_path, k);
    return get_index(c, mareyi_json_at(arr, (int)k), NULL, p, true, count, what, out);
}

static marey_result get_float(ctx *c, const mareyi_json *obj, const char *key, const char *path,
                              float def, float *out)
{
    *out = def;
    return mareyi_json_float(&c->json, obj, key, path, false, out);
}

/* A number property that must be present. */
static marey_result get_required_float(ctx *c, const mareyi_json *obj, const char *key,
                                       const char *path, float *out)
{
    return mareyi_json_float(&c->json, obj, key, path, true, out);
}

/* A fixed-length array of numbers; absent leaves `out` unchanged. */
static marey_result get_floats(ctx *c, const mareyi_json *obj, const char *key, const char *path,
                               uint32_t n, float *out, bool *present)
{
    if (present) *present = get(obj, key) != NULL;
    return mareyi_json_floats(&c->json, obj, key, path, false, out, n);
}

/* An optional array property (a required one, which must not be empty, when `required`).
 * *count 0 when absent. */
static marey_result get_array(ctx *c, const mareyi_json *obj, const char *key, const char *path,
                              bool required, const mareyi_json **out, uint32_t *count)
{
    *out = NULL;
    *count = 0;
    TRY(mareyi_json_array(&c->json, obj, key, path, required, out, count));
    if (required && *count == 0) {
        char p[PATH_MAX_LEN];
        mareyi_json_path_key(p, sizeof p, path, key);
        return fail(c, MAREY_ERROR_INVALID_DATA, p, "the array is empty");
    }
    return MAREY_OK;
}

static marey_result get_string(ctx *c, const mareyi_json *obj, const char *key, const char *path,
                               bool required, const char **out)
{
    *out = NULL;
    return mareyi_json_string(&c->json, obj, key, path, required, out);
}

static marey_result get_bool(ctx *c, const mareyi_json *obj, const char *key, const char *path,
                             bool *out)
{
    *out = false;
    return mareyi_json_bool(&c->json, obj, key, path, false, out);
}

/* An object member; *out NULL when optional and absent. */
static marey_result get_object(ctx *c, const mareyi_json *obj, const char *key, const char *path,
                               bool required, const mareyi_json **out)
{
    *out = NULL;
    return mareyi_json_object(&c->json, obj, key, path, required, out);
}

static marey_result expect_object(ctx *c, const mareyi_json *v, const char *path)
{
    const mareyi_json *o;
    return mareyi_json_object(&c->json, v, NULL, path, true, &o);
}

/* The loader of one element of a glTF array: `obj` is the element (an object), `path`
 * its JSON path ("meshes[2]"), `elem` its slot in the arena array the caller gets (NULL
 * when the array has no slots). */
typedef marey_result (*object_fn)(ctx *c, const mareyi_json *obj, const char *path, uint32_t index,
                                  void *elem, void *user);

/* What every glTF array of objects starts with, in one place: `key` of `parent` (at
 * `parent_path`) is an array (`required`: present and not empty); when `elem_size` is
 * not 0 an arena array of that many zeroed slots goes to *out and the count to *count;
 * then each element, which must be an object, goes to `fn` with its path. */
/* The caller's limits (marey_load_limits) on the arrays that have one. */
static marey_result check_count(ctx *c, const mareyi_json *parent, const char *key,
                                const char *path, uint32_t n)
{
    const marey_load_limits *l = &c->limits;
    uint32_t max = UINT32_MAX;
    const char *name = NULL;
    if (parent == c->root) {
        if (!strcmp(key, "nodes")) max = l->max_nodes, name = "max_nodes";
        else if (!strcmp(key, "meshes")) max = l->max_meshes, name = "max_meshes";
        else if (!strcmp(key, "accessors")) max = l->max_accessors, name = "max_accessors";
        else if (!strcmp(key, "animations")) max = l->max_animations, name = "max_animations";
    } else if (!strcmp(key, "channels")) {
        max = l->max_channels, name = "max_channels";
    }
    if (!name || n <= max) return MAREY_OK;
    return fail(c, MAREY_ERROR_LIMIT, path, "%u %s, more than limits.%s (%u)", n, key, name, max);
}

static marey_result load_objects(ctx *c, const mareyi_json *parent, const char *parent_path,
                                 const char *key, bool required, size_t elem_size, void **out,
                                 uint32_t *count, object_fn fn, void *user)
{
    const mareyi_json *arr;
    uint32_t n;
    TRY(get_array(c, parent, key, parent_path, required, &arr, &n));
    char p[PATH_MAX_LEN];
    pathf(p, "%s%s%s", parent_path, parent_path[0] ? "." : "", key);
    TRY(check_count(c, parent, key, p, n));
    uint8_t *slots = NULL;
    if (elem_size) TRY(alloc_array(c, p, n, elem_size, (void **)&slots));
    if (out) *out = slots;
    if (count) *count = n;
    uint32_t i = 0;
    const mareyi_json *e;
    MAREYI_JSON_FOR_EACH(e, arr)
    {
        char ep[PATH_MAX_LEN];
        pathf(ep, "%s[%u]", p, i);
        TRY(expect_object(c, e, ep));
        TRY(fn(c, e, ep, i, slots ? slots + (size_t)i * elem_size : NULL, user));
        i++;
    }
    return MAREY_OK;
}
#define LOAD_OBJECTS(c, parent, ppath, key, required, array, count, fn, user)                    \
    load_objects((c), (parent), (ppath), (key), (required), sizeof *(array), (void **)&(array), \
                 &(count), (fn), (user))

/* The optional "name" of an object, copied into the arena. */
static marey_result get_name(ctx *c, const mareyi_json *obj, const char *path, char **out)
{
    const char *name;
    TRY(get_string(c, obj, "name", path, false, &name));
    return dup_string(c, path, name, out);
}

/* ---- JSON parsing ----------------------------------------------------------------------- */

/* The JSON tree (and the parser's scratch) may take what the memory limit leaves: the
 * parser counts every byte it allocates (mareyi_json_parse). */
static marey_result parse_json(ctx *c, const char *text, size_t size, mareyi_json **out)
{
    *out = NULL;
    size_t left = limit_left(c);
    if (!left)
        return fail(c, MAREY_ERROR_LIMIT, "", "the JSON needs more than the memory limit allows");
    mareyi_json_options jo = {0};
    jo.file = c->name;
    jo.max_size = size;
    jo.memory_limit = left;
    jo.max_depth = c->limits.max_json_depth;
    jo.depth_name = "limits.max_json_depth";
    jo.allocator = c->allocator;
    mareyi_json *root;
    TRY(mareyi_json_parse(text, size, &jo, &root, c->error));
    if (!mareyi_json_is_object(root)) {
        mareyi_json_free(root);
        return fail(c, MAREY_ERROR_INVALID_DATA, "", "the glTF JSON must be an object");
    }
    *out = root;
    return MAREY_OK;
}

/* ---- buffers and views -------------------------------------------------------------------- */

static bool has_scheme(const char *uri)
{
    for (const char *p = uri; *p; p++) {
        if (*p == ':') return p != uri;
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
              *p == '+' || *p == '-' || *p == '.'))
            return false;
    }
    return false;
}

static int hex_value(char ch)
{
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

/* A data: URI ("data:[<media type>][;base64],<data>", RFC 2397) holding a buffer: base64
 * or percent-encoded. The spec names application/octet-stream and application/gltf-buffer;
 * another media type, or a data: URI inside a GLB, is a warning and the bytes are read. */
static marey_result load_data_uri(ctx *c, const char *uri, const char *path, buffer_data *b)
{
    const char *comma = strchr(uri, ',');
    if (!comma) return fail(c, MAREY_ERROR_INVALID_DATA, path, "data: URI without a comma");
    const char *head = uri + 5;
    size_t head_len = (size_t)(comma - head);
    bool b64 = head_len >= 7 && !strncmp(comma - 7, ";base64", 7);
    int mlen = (int)strcspn(head, ";,");
    if (!((mlen == 24 && !strncmp(head, "application/octet-stream", 24)) ||
          (mlen == 23 && !strncmp(head, "application/gltf-buffer", 23))))
        TRY(warn(c, MAREY_WARNING_GENERAL, path,
                 "the data: URI's media type is %s%.*s%s, not application/octet-stream or "
                 "application/gltf-buffer; its bytes are read",
                 mlen ? "\"" : "", mlen ? mlen : 10, mlen ? head : "text/plain",
                 mlen ? "\"" : " (none given)"));
    if (c->is_glb)
        TRY(warn(c, MAREY_WARNING_GENERAL, path,
                 "a data: URI in a GLB (whose data belongs in its BIN chunk); it is read"));
    const char *text = comma + 1;
    size_t len = strlen(text), size = 0, bad = 0;
    if (!b64) {
        size = len; /* at most: every escape makes three characters one byte */
    } else if (!mareyi_base64_decoded_size(text, len, &size, &bad)) {
        if (bad < len)
            return fail(c, MAREY_ERROR_INVALID_DATA, path,
                        "bad base64: character 0x%02x at offset %zu of the data",
                        (unsigned)(unsigned char)text[bad], bad);
        return fail(c, MAREY_ERROR_INVALID_DATA, path,
                    "bad base64: %zu characters is not a valid encoded length", len);
    }
    if (size >= limit_left(c))
        return fail(c, MAREY_ERROR_LIMIT, path, "the buffer (%zu bytes) exceeds the memory limit",
                    size);
    b->length = 0;
    b->data = (const uint8_t *)"";
    if (size == 0) return MAREY_OK; /* too short for any byteLength: load_buffer says so */
    uint8_t *data = (uint8_t *)marey_alloc(c->allocator, size);
    if (!data) return fail(c, MAREY_ERROR_OUT_OF_MEMORY, path, "out of memory (%zu bytes)", size);
    b->owned.data = data;
    b->owned.size = b->owned.capacity = size;
    if (c->allocator) b->owned.allocator = *c->allocator;
    c->transient += size;
    if (b64) {
        mareyi_base64_decode(text, len, data);
    } else if (!mareyi_percent_decode(text, len, data, &size, &bad)) {
        return fail(c, MAREY_ERROR_INVALID_DATA, path,
                    "bad percent-encoding at offset %zu of the data (\"%%\" must be followed by "
                    "two hexadecimal digits)",
                    bad);
    }
    b->owned.size = size;
    b->length = size;
    b->data = data;
    return MAREY_OK;
}

/* "<base_dir>/<uri>" with the URI percent-decoded (RFC 3986) into `full`. What can go
 * wrong: a "%00" (which no file name can hold) or running out of memory. */
typedef enum uri_path_status { URI_PATH_OK, URI_PATH_NUL, URI_PATH_OOM } uri_path_status;

static uri_path_status uri_file_path(ctx *c, const char *uri, mareyi_strbuf *full)
{
    mareyi_strbuf_init(full, c->allocator);
    mareyi_strbuf_puts(full, c->base_dir);
    if (full->size && full->data[full->size - 1] != '/') mareyi_strbuf_putc(full, '/');
    size_t ulen = strlen(uri);
    for (size_t i = 0; i < ulen; i++) {
        if (uri[i] == '%' && i + 2 < ulen + 1 && hex_value(uri[i + 1]) >= 0 &&
            hex_value(uri[i + 2]) >= 0) {
            char ch = (char)(hex_value(uri[i + 1]) * 16 + hex_value(uri[i + 2]));
            if (ch == '\0') {
                mareyi_strbuf_free(full);
                return URI_PATH_NUL;
            }
            mareyi_strbuf_putc(full, ch);
            i += 2;
        } else {
            mareyi_strbuf_putc(full, uri[i]);
        }
    }
    if (full->failed || !full->data) {
        mareyi_strbuf_free(full);
        return URI_PATH_OOM;
    }
    return URI_PATH_OK;
}

/* marey reads files beside the .gltf only: no network (http:, https:), and no file: URI
 * or absolute path, which could make a file pull any file of the machine into an asset. */
static marey_result load_external(ctx *c, const char *uri, const char *path, buffer_data *b)
{
    if (has_scheme(uri))
        return fail(c, MAREY_ERROR_UNSUPPORTED, path,
                    "buffer \"%s\" is not read: marey reads local files only (relative paths "
                    "beside the .gltf, and data: URIs)",
                    uri);
    if (uri[0] == '/' || uri[0] == '\\')
        return fail(c, MAREY_ERROR_UNSUPPORTED, path,
                    "buffer \"%s\" is not read: an absolute path (marey reads files beside the "
                    ".gltf only)",
                    uri);
    if (!c->base_dir)
        return fail(c, MAREY_ERROR_INVALID_ARGUMENT, path,
                    "external buffer \"%s\" but no base directory was given", uri);
    mareyi_strbuf full;
    uri_path_status st = uri_file_path(c, uri, &full);
    if (st == URI_PATH_NUL) return fail(c, MAREY_ERROR_INVALID_DATA, path, "the URI contains %%00");
    if (st == URI_PATH_OOM) return fail(c, MAREY_ERROR_OUT_OF_MEMORY, path, "out of memory");
    size_t left = limit_left(c);
    marey_error sub = {0};
    marey_result r = left ? mareyi_file_read(full.data, c->allocator, left - 1, &b->owned, &sub)
                          : MAREY_ERROR_LIMIT;
    mareyi_strbuf_free(&full);
    if (r == MAREY_ERROR_LIMIT && !left)
        snprintf(sub.message, sizeof sub.message, "no memory left");
    if (r != MAREY_OK)
        return fail(c, r, path, "cannot load external buffer \"%s\": %s", uri, sub.message);
    b->data = (const uint8_t *)b->owned.data;
    b->length = b->owned.size;
    c->transient += b->owned.capacity;
    return MAREY_OK;
}

static marey_result load_buffer(ctx *c, const mareyi_json *b, const char *p, uint32_t i, void *elem,
                                void *user)
{
    buffer_data *bd = (buffer_data *)elem;
    uint64_t length;
    TRY(get_uint(c, b, "byteLength", p, true, UINT64_MAX >> 11, 0, &length));
    if (length == 0)
        return fail(c, MAREY_ERROR_INVALID_DATA, p, "byteLength must be at least 1");
    if (length > c->limits.max_buffer_bytes)
        return fail(c, MAREY_ERROR_LIMIT, p, "byteLength %llu, more than limits.max_buffer_bytes (%llu)",
                    (unsigned long long)length, (unsigned long long)c->limits.max_buffer_bytes);
    const char *uri;
    TRY(get_string(c, b, "uri", p, false, &uri));
    char up[PATH_MAX_LEN];
    pathf(up, "%s.uri", p);
    if (!uri && (!c->is_glb || i != 0)) {
        /* Data from elsewhere (an extension) or none: only reading it is an error
         * (buffer_missing). */
        bd->data = NULL;
        bd->length = length;
        return MAREY_OK;
    }
    if (!uri) {
        if (!c->glb_bin)
            return fail(c, MAREY_ERROR_INVALID_DATA, p,
                        "the buffer has no uri and the GLB has no BIN chunk");
        bd->data = c->glb_bin;
        bd->length = c->glb_bin_size;
    } else if (!strncmp(uri, "data:", 5)) {
        TRY(load_data_uri(c, uri, up, bd));
    } else {
        TRY(load_external(c, uri, up, bd));
    }
    if (bd->length < length)
        return fail(c, MAREY_ERROR_INVALID_DATA, p,
                    "buffer %u holds %llu bytes but its byteLength is %llu", i,
                    (unsigned long long)bd->length, (unsigned long long)length);
    bd->length = length;
    return MAREY_OK;
}

/* Fails when buffer `b`, read through bufferView `view` for `where`, has no data (and
 * the view was not decoded from EXT_meshopt_compression). */
static marey_result buffer_missing(ctx *c, uint32_t b, int32_t view, const char *where)
{
    if (c->views[view].bytes) return MAREY_OK;
    return fail(c, MAREY_ERROR_INVALID_DATA, where,
                "bufferView %d is in buffer %u, which has no data (no uri%s)", view, b,
                c->is_glb ? ", and only the first buffer of a GLB has the BIN chunk" : "");
}

/* EXT_meshopt_compression on bufferView `v` (path p): its bytes decoded from the
 * extension's buffer into view->decoded. When the extension is used but not required and
 * the stream cannot be decoded, the view's own (fallback) bytes are used, with a warning,
 * where its buffer holds them. */
static marey_result load_view_meshopt(ctx *c, const mareyi_json *v, const char *p, view_data *view)
{
    const mareyi_json *ext = get(get(v, "extensions"), "EXT_meshopt_compression");
    if (!ext || !mareyi_meshopt_available()) return MAREY_OK;
    char ep[PATH_MAX_LEN];
    pathf(ep, "%s.extensions.EXT_meshopt_compression", p);
    mareyi_meshopt_view mv;
    uint32_t src;
    TRY(mareyi_meshopt_read(&c->json, ext, ep, c->buffer_count, view->length, view->stride, &src,
                            &mv));
    char msg[MAREY_ERROR_MESSAGE_MAX], fp[PATH_MAX_LEN];
    const char *field;
    const buffer_data *sb = &c->buffers[src];
    marey_result r = sb->data ? mareyi_meshopt_check(&mv, sb->length, msg, sizeof msg, &field)
                              : MAREY_ERROR_INVALID_DATA;
    if (!sb->data) {
        snprintf(msg, sizeof msg, "buffer %u is a fallback buffer and holds no data", src);
        field = "buffer";
    }
    if (r != MAREY_OK) {
        pathf(fp, "%s.%s", ep, field);
        return fail(c, r, fp, "%s", msg);
    }
    if (view->length >= limit_left(c))
        return fail(c, MAREY_ERROR_LIMIT, ep, "the decoded bufferView (%llu bytes) exceeds the "
                    "memory limit", (unsigned long long)view->length);
    uint8_t *dst = (uint8_t *)marey_alloc(c->allocator, (size_t)view->length);
    if (!dst)
        return fail(c, MAREY_ERROR_OUT_OF_MEMORY, ep, "out of memory (%llu bytes)",
                    (unsigned long long)view->length);
    view->decoded.data = dst;
    view->decoded.size = view->decoded.capacity = (size_t)view->length;
    if (c->allocator) view->decoded.allocator = *c->allocator;
    c->transient += (size_t)view->length;
    r = mareyi_meshopt_decode(&mv, sb->data + mv.byte_offset, dst, msg, sizeof msg);
    if (r == MAREY_OK) {
        view->bytes = dst;
        return MAREY_OK;
    }
    c->transient -= view->decoded.capacity;
    marey_buffer_free(&view->decoded);
    if (view->bytes && !c->meshopt_required)
        return warn(c, MAREY_WARNING_REPAIRED, ep, "%s; the bufferView's uncompressed fallback "
                    "data is used instead", msg);
    return fail(c, r, ep, "%s", msg);
}

static marey_result load_view(ctx *c, const mareyi_json *v, const char *p, uint32_t i, void *elem,
                              void *user)
{
    view_data *view = (view_data *)elem;
    int32_t buf;
    uint64_t off, len, stride;
    TRY(get_index(c, v, "buffer", p, true, c->buffer_count, "buffers", &buf));
    TRY(get_uint(c, v, "byteOffset", p, false, UINT64_MAX >> 11, 0, &off));
    TRY(get_uint(c, v, "byteLength", p, true, UINT64_MAX >> 11, 0, &len));
    TRY(get_uint(c, v, "byteStride", p, false, UINT32_MAX, 0, &stride));
    if (len == 0) return fail(c, MAREY_ERROR_INVALID_DATA, p, "byteLength must be at least 1");
    if (get(v, "byteStride") && (stride < 4 || stride > 252 || (stride & 3u))) {
        char sp[PATH_MAX_LEN];
        pathf(sp, "%s.byteStride", p);
        return fail(c, MAREY_ERROR_INVALID_DATA, sp,
                    "bad byteStride %llu (must be a multiple of 4 in [4, 252])",
                    (unsigned long long)stride);
    }
    if (off + len > c->buffers[buf].length)
        return fail(c, MAREY_ERROR_INVALID_DATA, p,
                    "bytes [%llu, %llu) lie past the end of buffer %d (%llu bytes)",
                    (unsigned long long)off, (unsigned long long)(off + len), buf,
                    (unsigned long long)c->buffers[buf].length);
    view->buffer = (uint32_t)buf;
    view->offset = off;
    view->length = len;
    view->stride = (uint32_t)stride;
    view->bytes = c->buffers[buf].data ? c->buffers[buf].data + off : NULL;
    return load_view_meshopt(c, v, p, view);
}

/* ---- accessors ------------------------------------------------------------------------- */

static uint32_t component_size(uint32_t ctype)
{
    switch (ctype) {
    case CT_BYTE:
    case CT_UNSIGNED_BYTE: return 1;
    case CT_SHORT:
    case CT_UNSIGNED_SHORT: return 2;
    case CT_UNSIGNED_INT:
    case CT_FLOAT: return 4;
    default: return 0;
    }
}

static const char *ctype_name(uint32_t ctype)
{
    switch (ctype) {
    case CT_BYTE: return "BYTE";
    case CT_UNSIGNED_BYTE: return "UNSIGNED_BYTE";
    case CT_SHORT: return "SHORT";
    case CT_UNSIGNED_SHORT: return "UNSIGNED_SHORT";
    case CT_UNSIGNED_INT: return "UNSIGNED_INT";
    case CT_FLOAT: return "FLOAT";
    default: return "?";
    }
}

/* One component as a double: normalized integers by the spec's rules (3.11,
 * "Animations" / KHR_mesh_quantization): f = max(c / 127, -1) for BYTE, c / 255 for
 * UNSIGNED_BYTE, max(c / 32767, -1) for SHORT, c / 65535 for UNSIGNED_SHORT. */
static double read_component(const uint8_t *p, uint32_t ctype, bool normalized)
{
    switch (ctype) {
    case CT_BYTE: {
        double v = (double)(int8_t)p[0];
        return normalized ? fmax(v / 127.0, -1.0) : v;
    }
    case CT_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : (double)p[0];
    case CT_SHORT: {
        int16_t s;
        memcpy(&s, p, 2);
        return normalized ? fmax(s / 32767.0, -1.0) : (double)s;
    }
    case CT_UNSIGNED_SHORT: {
        uint16_t s;
        memcpy(&s, p, 2);
        return normalized ? s / 65535.0 : (double)s;
    }
    case CT_UNSIGNED_INT: {
        uint32_t u;
        memcpy(&u, p, 4);
        return (double)u;
    }
    default: {
        float f;
        memcpy(&f, p, 4);
        return (double)f;
    }
    }
}

static bool type_shape(const char *type, uint32_t *comps, uint32_t *columns)
{
    static const struct { const char *name; uint32_t comps, columns; } types[] = {
        {"SCALAR", 1, 0}, {"VEC2", 2, 0}, {"VEC3", 3, 0}, {"VEC4", 4, 0},
        {"MAT2", 4, 2},   {"MAT3", 9, 3}, {"MAT4", 16, 4}};
    for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
        if (!strcmp(type, types[i].name)) {
            *comps = types[i].comps;
            *columns = types[i].columns;
            return true;
        }
    return false;
}

/* Byte offset of component k inside an element: matrix columns start on 4-byte
 * boundaries (spec 3.6.2.4, "Data Alignment"), so MAT2/MAT3 of bytes or shorts have
 * padding after each column. */
static uint32_t component_offset(const accessor *a, uint32_t k)
{
    if (!a->columns) return k * a->csize;
    uint32_t rows = a->columns;
    uint32_t col_stride = (rows * a->csize + 3u) & ~3u;
    return (k / rows) * col_stride + (k % rows) * a->csize;
}

/* Checks the definition of accessors[index] and that its elements lie inside its
 * bufferView. `where` is the property that uses it, for the messages. */
static marey_result accessor_open(ctx *c, int32_t index, const char *where, accessor *a)
{
    memset(a, 0, sizeof *a);
    const mareyi_json *def = mareyi_json_at(c->accessors, index);
    char p[PATH_MAX_LEN];
    pathf(p, "accessors[%d]", index);
    TRY(expect_object(c, def, p));
    a->index = (uint32_t)index;
    uint64_t ctype, count, offset;
    TRY(get_index(c, def, "bufferView", p, false, c->view_count, "bufferViews", &a->view));
    TRY(get_uint(c, def, "byteOffset", p, false, UINT64_MAX >> 11, 0, &offset));
    TRY(get_uint(c, def, "componentType", p, true, UINT32_MAX, 0, &ctype));
    TRY(get_uint(c, def, "count", p, true, UINT32_MAX, 0, &count));
    const char *type;
    TRY(get_string(c, def, "type", p, true, &type));
    char fp[PATH_MAX_LEN];
    a->ctype = (uint32_t)ctype;
    a->csize = component_size(a->ctype);
    if (!a->csize) {
        pathf(fp, "%s.componentType", p);
        return fail(c, MAREY_ERROR_INVALID_DATA, fp, "bad componentType %u (read for %s)", a->ctype,
                    where);
    }
    if (count == 0) {
        pathf(fp, "%s.count", p);
        return fail(c, MAREY_ERROR_INVALID_DATA, fp, "count must be at least 1 (read for %s)",
                    where);
    }
    TRY(get_bool(c, def, "normalized", p, &a->normalized));
    if (a->normalized && (a->ctype == CT_FLOAT || a->ctype == CT_UNSIGNED_INT)) {
        pathf(fp, "%s.normalized", p);
        return fail(c, MAREY_ERROR_INVALID_DATA, fp, "a %s accessor cannot be normalized",
                    ctype_name(a->ctype));
    }
    if (!type_shape(type, &a->comps, &a->columns)) {
        pathf(fp, "%s.type", p);
        return fail(c, MAREY_ERROR_INVALID_DATA, fp, "bad type \"%s\" (read for %s)", type, where);
    }
    a->type = type;
    a->count = (uint32_t)count;
    a->offset = offset;
    a->elem_size = a->columns ? component_offset(a, a->comps - 1) + a->csize : a->comps * a->csize;
    if (a->columns) a->elem_size = (a->elem_size + 3u) & ~3u;
    a->stride = a->elem_size;
    if (a->view >= 0) {
        const view_data *v = &c->views[a->view];
        if (!v->bytes)
            return fail(c, MAREY_ERROR_INVALID_DATA, where,
                        "accessor %d reads buffer %u, which has no data (no uri%s)", index,
                        v->buffer,
                        c->is_glb ? ", and only the first buffer of a GLB has the BIN chunk" : "");
        if (v->stride) {
            if (v->stride < a->elem_size)
                return fail(c, MAREY_ERROR_INVALID_DATA, where,
                            "accessor %d: bufferView %d has byteStride %u, smaller than one %s %s "
                            "element (%u bytes)",
                            index, a->view, v->stride, type, ctype_name(a->ctype), a->elem_size);
            a->stride = v->stride;
        }
        /* offset + stride * (count - 1) + element size must fit in the view (spec
         * 3.6.2.4); count <= 2^32 and stride <= 252, so nothing overflows 64 bits. */
        uint64_t need = offset + (uint64_t)a->stride * (count - 1) + a->elem_size;
        if (need > v->length)
            return fail(c, MAREY_ERROR_INVALID_DATA, where,
                        "accessor %d reads past buffer %u (bufferView %d: %u elements of %u "
                        "bytes with stride %u from offset %llu need %llu bytes, the view holds %llu)",
                        index, v->buffer, a->view, a->count, a->elem_size, a->stride,
                        (unsigned long long)offset, (unsigned long long)need,
                        (unsigned long long)v->length);
    } else if (offset) {
        pathf(fp, "%s.byteOffset", p);
        return fail(c, MAREY_ERROR_INVALID_DATA, fp, "byteOffset without a bufferView");
    }
    /* Without a bufferView or sparse the values are zeros (spec: "When undefined, the
     * accessor MUST be initialized with zeros"). */
    return get_object(c, def, "sparse", p, false, &a->sparse);
}

typedef enum out_kind { OUT_F32, OUT_U32, OUT_U16 } out_kind;

static void store(void *dst, out_kind kind, size_t i, double v)
{
    switch (kind) {
    case OUT_F32: ((float *)dst)[i] = (float)v; break;
    case OUT_U32: ((uint32_t *)dst)[i] = (uint32_t)v; break;
    case OUT_U16: ((uint16_t *)dst)[i] = (uint16_t)v; break;
    }
}

/* Reads all count × comps components into dst (dense), then applies the sparse
 * substitution (spec 3.6.2.3): the base is the bufferView data, or zeros. */
static marey_result accessor_read(ctx *c, const accessor *a, const char *where, out_kind kind,
                                  void *dst)
{
    size_t total = (size_t)a->count * a->comps;
    if (a->view >= 0) {
        const view_data *v = &c->views[a->view];
        const uint8_t *base = v->bytes + a->offset;
        uint32_t offs[16];
        for (uint32_t k = 0; k < a->comps; k++) offs[k] = component_offset(a, k);
        for (uint32_t e = 0; e < a->count; e++) {
            const uint8_t *el = base + (size_t)e * a->stride;
            for (uint32_t k = 0; k < a->comps; k++)
                store(dst, kind, (size_t)e * a->comps + k,
                      read_component(el + offs[k], a->ctype, a->normalized));
        }
    } else {
        size_t bytes = kind == OUT_F32 ? 4 : kind == OUT_U32 ? 4 : 2;
        memset(dst, 0, total * bytes);
    }
    if (!a->sparse) return MAREY_OK;
    char p[PATH_MAX_LEN];
    pathf(p, "accessors[%u].sparse", a->index);
    uint64_t scount;
    TRY(get_uint(c, a->sparse, "count", p, true, UINT32_MAX, 0, &scount));
    if (scount == 0 || scount > a->count) {
        char cp[PATH_MAX_LEN];
        pathf(cp, "%s.count", p);
        return fail(c, MAREY_ERROR_INVALID_DATA, cp,
                    "sparse count %llu must be in [1, %u] (the accessor's count)",
                    (unsigned long long)scount, a->count);
    }
    const mareyi_json *ind, *val;
    char ip[PATH_MAX_LEN], vp[PATH_MAX_LEN];
    pathf(ip, "%s.indices", p);
    pathf(vp, "%s.values", p);
    TRY(get_object(c, a->sparse, "indices", p, true, &ind));
    TRY(get_object(c, a->sparse, "values", p, true, &val));
    int32_t iview, vview;
    uint64_t ioff, voff, ictype;
    TRY(get_index(c, ind, "bufferView", ip, true, c->view_count, "bufferViews", &iview));
    TRY(get_uint(c, ind, "byteOffset", ip, false, UINT64_MAX >> 11, 0, &ioff));
    TRY(get_uint(c, ind, "componentType", ip, true, UINT32_MAX, 0, &ictype));
    TRY(get_index(c, val, "bufferView", vp, true, c->view_count, "bufferViews", &vview));
    TRY(get_uint(c, val, "byteOffset", vp, false, UINT64_MAX >> 11, 0, &voff));
    if (ictype != CT_UNSIGNED_BYTE && ictype != CT_UNSIGNED_SHORT && ictype != CT_UNSIGNED_INT) {
        char tp[PATH_MAX_LEN];
        pathf(tp, "%s.componentType", ip);
        return fail(c, MAREY_ERROR_INVALID_DATA, tp,
                    "bad sparse index componentType %llu (UNSIGNED_BYTE, UNSIGNED_SHORT or "
                    "UNSIGNED_INT)",
                    (unsigned long long)ictype);
    }
    uint32_t isize = component_size((uint32_t)ictype);
    const view_data *iv = &c->views[iview], *vv = &c->views[vview];
    TRY(buffer_missing(c, iv->buffer, iview, ip));
    TRY(buffer_missing(c, vv->buffer, vview, vp));
    if (ioff + scount * isize > iv->length)
        return fail(c, MAREY_ERROR_INVALID_DATA, ip,
                    "%llu sparse indices read past buffer %u (bufferView %d holds %llu bytes)",
                    (unsigned long long)scount, iv->buffer, iview, (unsigned long long)iv->length);
    if (voff + scount * a->elem_size > vv->length)
        return fail(c, MAREY_ERROR_INVALID_DATA, vp,
                    "%llu sparse values read past buffer %u (bufferView %d holds %llu bytes)",
                    (unsigned long long)scount, vv->buffer, vview, (unsigned long long)vv->length);
    const uint8_t *ibase = iv->bytes + ioff;
    const uint8_t *vbase = vv->bytes + voff;
    for (uint64_t s = 0; s < scount; s++) {
        uint32_t idx = (uint32_t)read_component(ibase + s * isize, (uint32_t)ictype, false);
        if (idx >= a->count)
            return fail(c, MAREY_ERROR_INVALID_DATA, ip,
                        "sparse index %u (entry %llu) is out of range: accessor %u has %u elements "
                        "(read for %s)",
                        idx, (unsigned long long)s, a->index, a->count, where);
        const uint8_t *el = vbase + s * a->elem_size;
        for (uint32_t k = 0; k < a->comps; k++)
            store(dst, kind, (size_t)idx * a->comps + k,
                  read_component(el + component_offset(a, k), a->ctype, a->normalized));
    }
    return MAREY_OK;
}

/* Opens and reads accessor `index` as floats into a new arena array. `cached`: the array
 * may be shared with other users of the same accessor (animation data). */
static marey_result read_floats(ctx *c, int32_t index, const char *where, bool cached,
                                accessor *a, float **out)
{
    TRY(accessor_open(c, index, where, a));
    if (cached && c->accessor_cache[index]) {
        *out = c->accessor_cache[index];
        return MAREY_OK;
    }
    float *data;
    TRY(alloc_array(c, where, (size_t)a->count * a->comps, sizeof(float), (void **)&data));
    TRY(accessor_read(c, a, where, OUT_F32, data));
    if (cached) c->accessor_cache[index] = data;
    *out = data;
    return MAREY_OK;
}

static marey_result expect_type(ctx *c, const accessor *a, const char *where, const char *t1,
                                const char *t2)
{
    if (!strcmp(a->type, t1) || (t2 && !strcmp(a->type, t2))) return MAREY_OK;
    return fail(c, MAREY_ERROR_INVALID_DATA, where, "accessor %u has type %s, expected %s%s%s",
                a->index, a->type, t1, t2 ? " or " : "", t2 ? t2 : "");
}

/* ---- images, samplers, textures ------------------------------------------------------------
 * An image is kept as its encoded bytes (in the arena), never decoded here. Whatever keeps
 * an image from being read (a missing or unreadable file, a URI with a scheme, broken
 * base64) is a warning and leaves image.data NULL: the textures that use it are dropped,
 * not the asset. A malformed reference (an index out of range) is an error, as anywhere
 * else. */

/* The bytes of a data: URI ("data:[<media type>][;base64],<data>", RFC 2397) into the
 * arena; *media gets the media type's span (not NUL-terminated), *media_len its length. */
static marey_result image_data_uri(ctx *c, const char *uri, const char *up, marey_image *img,
                                   const char **media, size_t *media_len)
{
    const char *comma = strchr(uri, ',');
    if (!comma) return warn(c, MAREY_WARNING_IGNORED, up, "data: URI without a comma; the image is dropped");
    const char *head = uri + 5;
    size_t head_len = (size_t)(comma - head);
    bool b64 = head_len >= 7 && !strncmp(comma - 7, ";base64", 7);
    size_t mlen = strcspn(head, ";,");
    *media = head;
    *media_len = mlen;
    const char *text = comma + 1;
    size_t len = strlen(text), size = 0, bad = 0;
    if (b64) {
        if (!mareyi_base64_decoded_size(text, len, &size, &bad))
            return warn(c, MAREY_WARNING_IGNORED, up,
                        bad < len ? "bad base64 at offset %zu of the data; the image is dropped"
                                  : "bad base64 (%zu characters is not a valid encoded length); "
                                    "the image is dropped",
                        bad < len ? bad : len);
    } else {
        size = len; /* at most: every escape makes three characters one byte */
    }
    if (size == 0) return warn(c, MAREY_WARNING_IGNORED, up, "the data: URI holds no bytes; the image is dropped");
    uint8_t *data;
    TRY(alloc_array(c, up, size, 1, (void **)&data));
    if (b64) {
        mareyi_base64_decode(text, len, data);
    } else if (!mareyi_percent_decode(text, len, data, &size, &bad)) {
        return warn(c, MAREY_WARNING_IGNORED, up,
                    "bad percent-encoding at offset %zu of the data; the image is dropped", bad);
    }
    img->data = data;
    img->size = size;
    return MAREY_OK;
}

/* A file beside the glTF: relative URIs only, with no ".." segment, so that a file cannot
 * make marey read outside its own directory. */
static marey_result image_file(ctx *c, const char *uri, const char *up, marey_image *img)
{
    TRY(dup_string(c, up, uri, &img->uri));
    if (has_scheme(uri))
        return warn(c, MAREY_WARNING_UNSUPPORTED, up,
                    "image \"%s\" is not read: marey reads local files only (relative paths "
                    "beside the .gltf, and data: URIs); the image is dropped",
                    uri);
    if (uri[0] == '/' || uri[0] == '\\')
        return warn(c, MAREY_WARNING_UNSUPPORTED, up,
                    "image \"%s\" is not read: an absolute path; the image is dropped", uri);
    for (const char *s = uri; *s; s++) {
        bool at_start = s == uri || s[-1] == '/' || s[-1] == '\\';
        if (at_start && s[0] == '.' && s[1] == '.' && (s[2] == '\0' || s[2] == '/' || s[2] == '\\'))
            return warn(c, MAREY_WARNING_UNSUPPORTED, up,
                        "image \"%s\" is not read: it leaves the file's directory (\"..\"); the "
                        "image is dropped",
                        uri);
    }
    if (!c->base_dir)
        return warn(c, MAREY_WARNING_IGNORED, up,
                    "image \"%s\" is not read: no base directory was given; the image is dropped",
                    uri);
    mareyi_strbuf full;
    uri_path_status st = uri_file_path(c, uri, &full);
    if (st == URI_PATH_NUL)
        return warn(c, MAREY_WARNING_IGNORED, up, "the URI contains %%00; the image is dropped");
    if (st == URI_PATH_OOM) return fail(c, MAREY_ERROR_OUT_OF_MEMORY, up, "out of memory");
    size_t left = limit_left(c);
    marey_error sub = {0};
    marey_buffer file = {0};
    marey_result r = left ? mareyi_file_read(full.data, c->allocator, left - 1, &file, &sub)
                          : MAREY_ERROR_LIMIT;
    mareyi_strbuf_free(&full);
    if (r == MAREY_ERROR_OUT_OF_MEMORY || r == MAREY_ERROR_LIMIT) {
        if (r == MAREY_ERROR_LIMIT && !left) snprintf(sub.message, sizeof sub.message, "no memory left");
        return fail(c, r, up, "cannot load image \"%s\": %s", uri, sub.message);
    }
    if (r != MAREY_OK)
        return warn(c, MAREY_WARNING_IGNORED, up, "cannot read image \"%s\": %s; the image is dropped",
                    uri, sub.message);
    if (file.size == 0) {
        marey_buffer_free(&file);
        return warn(c, MAREY_WARNING_IGNORED, up, "image \"%s\" is empty; the image is dropped", uri);
    }
    c->transient += file.capacity;
    uint8_t *data;
    r = alloc_array(c, up, file.size, 1, (void **)&data);
    c->transient -= file.capacity;
    if (r == MAREY_OK) {
        memcpy(data, file.data, file.size);
        img->data = data;
        img->size = file.size;
    }
    marey_buffer_free(&file);
    return r;
}

static marey_result load_image(ctx *c, const mareyi_json *ij, const char *p, uint32_t i, void *elem,
                               void *user)
{
    marey_image *img = (marey_image *)elem;
    TRY(get_name(c, ij, p, &img->name));
    const char *uri, *mime;
    int32_t view;
    TRY(get_string(c, ij, "uri", p, false, &uri));
    TRY(get_string(c, ij, "mimeType", p, false, &mime));
    TRY(get_index(c, ij, "bufferView", p, false, c->view_count, "bufferViews", &view));
    char up[PATH_MAX_LEN];
    pathf(up, "%s.uri", p);
    const char *media = NULL;
    size_t media_len = 0;
    if (uri && view >= 0)
        return fail(c, MAREY_ERROR_INVALID_DATA, p, "the image has both a uri and a bufferView");
    if (view >= 0) {
        const view_data *v = &c->views[view];
        uint8_t *data;
        char vp[PATH_MAX_LEN];
        pathf(vp, "%s.bufferView", p);
        TRY(buffer_missing(c, v->buffer, view, vp));
        TRY(alloc_array(c, vp, (size_t)v->length, 1, (void **)&data));
        memcpy(data, v->bytes, (size_t)v->length);
        img->data = data;
        img->size = (size_t)v->length;
    } else if (!uri) {
        TRY(warn(c, MAREY_WARNING_IGNORED, p,
                 "the image has neither a uri nor a bufferView; it is dropped"));
    } else if (!strncmp(uri, "data:", 5)) {
        if (c->is_glb)
            TRY(warn(c, MAREY_WARNING_GENERAL, up,
                     "a data: URI in a GLB (whose data belongs in its BIN chunk); it is read"));
        TRY(image_data_uri(c, uri, up, img, &media, &media_len));
    } else {
        TRY(image_file(c, uri, up, img));
    }
    /* The MIME type: the image's own, else a data: URI's image/... media type, else the
     * signature of the bytes. */
    if (mime) return dup_string(c, p, mime, &img->mime_type);
    if (media && media_len > 6 && !strncmp(media, "image/", 6)) {
        TRY(alloc_array(c, p, media_len + 1, 1, (void **)&img->mime_type));
        memcpy(img->mime_type, media, media_len);
        img->mime_type[media_len] = '\0';
        return MAREY_OK;
    }
    return dup_string(c, p, mareyi_image_sniff(img->data, img->size), &img->mime_type);
}

/* A GL enum property mapped to marey's enum: values[k] becomes first + k; absent is
 * `def`; a value not in the table is a warning and `def`. */
static marey_result get_gl_enum(ctx *c, const mareyi_json *o, const char *key, const char *p,
                                const uint32_t *values, uint32_t n, int first, int def, int *out)
{
    uint64_t v;
    *out = def;
    TRY(get_uint(c, o, key, p, false, UINT32_MAX, UINT64_MAX, &v));
    if (v == UINT64_MAX) return MAREY_OK;
    for (uint32_t k = 0; k < n; k++)
        if (values[k] == v) {
            *out = first + (int)k;
            return MAREY_OK;
        }
    char kp[PATH_MAX_LEN];
    mareyi_json_path_key(kp, sizeof kp, p, key);
    return warn(c, MAREY_WARNING_REPAIRED, kp, "unknown value %llu; the default is used",
                (unsigned long long)v);
}

static marey_result load_sampler(ctx *c, const mareyi_json *sj, const char *p, uint32_t i, void *elem,
                                 void *user)
{
    static const uint32_t filters[6] = {9728, 9729, 9984, 9985, 9986, 9987};
    static const uint32_t wraps[3] = {10497, 33648, 33071};
    marey_sampler *s = (marey_sampler *)elem;
    int mag, min, ws, wt;
    TRY(get_name(c, sj, p, &s->name));
    TRY(get_gl_enum(c, sj, "magFilter", p, filters, 2, MAREY_FILTER_NEAREST, 0, &mag));
    TRY(get_gl_enum(c, sj, "minFilter", p, filters, 6, MAREY_FILTER_NEAREST, 0, &min));
    TRY(get_gl_enum(c, sj, "wrapS", p, wraps, 3, MAREY_WRAP_REPEAT, MAREY_WRAP_REPEAT, &ws));
    TRY(get_gl_enum(c, sj, "wrapT", p, wraps, 3, MAREY_WRAP_REPEAT, MAREY_WRAP_REPEAT, &wt));
    s->mag_filter = (marey_texture_filter)mag;
    s->min_filter = (marey_texture_filter)min;
    s->wrap_s = (marey_texture_wrap)ws;
    s->wrap_t = (marey_texture_wrap)wt;
    return MAREY_OK;
}

/* The images marey-render decodes (marey_image_decode): PNG, JPEG, and WebP when it was
 * built with libwebp. */
static bool image_is_decodable(const marey_image *img)
{
    if (!img->mime_type) return false;
    if (!strcmp(img->mime_type, "image/png") || !strcmp(img->mime_type, "image/jpeg")) return true;
#ifdef MAREY_HAVE_WEBP
    if (!strcmp(img->mime_type, "image/webp")) return true;
#endif
    return false;
}

/* The texture extensions that name another image in place of the core source: KTX2, which
 * marey does not decode (there is no KTX2 decoder in Debian), and WebP, which it decodes
 * when built with libwebp. */
static const char *const alternative_source_extensions[] = {"KHR_texture_basisu",
                                                            "EXT_texture_webp"};

static marey_result load_texture(ctx *c, const mareyi_json *tj, const char *p, uint32_t i, void *elem,
                                 void *user)
{
    marey_texture *t = (marey_texture *)elem;
    TRY(get_name(c, tj, p, &t->name));
    TRY(get_index(c, tj, "source", p, false, c->image_count, "images", &t->source));
    TRY(get_index(c, tj, "sampler", p, false, c->sampler_count, "samplers", &t->sampler));
    const mareyi_json *ext;
    TRY(get_object(c, tj, "extensions", p, false, &ext));
    char ep[PATH_MAX_LEN];
    pathf(ep, "%s.extensions", p);
    int32_t alt = -1;
    const char *alt_name = NULL;
    for (size_t k = 0; ext && k < sizeof alternative_source_extensions / sizeof(char *); k++) {
        const mareyi_json *e;
        TRY(get_object(c, ext, alternative_source_extensions[k], ep, false, &e));
        if (!e) continue;
        char xp[PATH_MAX_LEN];
        pathf(xp, "%s.%s", ep, alternative_source_extensions[k]);
        int32_t s;
        TRY(get_index(c, e, "source", xp, false, c->image_count, "images", &s));
        /* Such an image is KTX2 or WebP by the extension's definition; one that marey
         * decodes (a WebP, or one that is in fact PNG or JPEG) is used, preferred to the
         * core source as the extensions ask. Otherwise the core source stands in for it. */
        if (s >= 0 && image_is_decodable(&c->asset->images[s])) {
            t->source = s;
            return MAREY_OK;
        }
        if (s >= 0) {
            alt = s;
            alt_name = alternative_source_extensions[k];
        }
    }
    if (t->source >= 0) return MAREY_OK;
    if (alt >= 0)
        return warn(c, MAREY_WARNING_UNSUPPORTED, p,
                    "the texture has only a %s image (image %d, %s), which marey does not "
                    "decode; the texture is dropped",
                    alt_name, alt,
                    c->asset->images[alt].mime_type ? c->asset->images[alt].mime_type
                                                    : "of unknown type");
    return warn(c, MAREY_WARNING_IGNORED, p, "the texture has no source; it is dropped");
}

/* ---- materials --------------------------------------------------------------------------- */

static void texture_ref_init(marey_texture_ref *ref)
{
    memset(ref, 0, sizeof *ref);
    ref->texture = -1;
    ref->scale = 1.0f;
    ref->uv_scale[0] = ref->uv_scale[1] = 1.0f;
}

/* A textureInfo `key` of `parent` (at `pp`) into *ref: index, texCoord, `scale_key`
 * ("scale", "strength" or NULL) and KHR_texture_transform. A coordinate set other than 0
 * and 1 is a warning and the reference is dropped (marey reads TEXCOORD_0 and 1). */
static marey_result load_texture_info(ctx *c, const mareyi_json *parent, const char *key,
                                      const char *pp, const char *scale_key,
                                      marey_texture_ref *ref)
{
    texture_ref_init(ref);
    const mareyi_json *t;
    TRY(get_object(c, parent, key, pp, false, &t));
    if (!t) return MAREY_OK;
    char tp[PATH_MAX_LEN];
    pathf(tp, "%s.%s", pp, key);
    int32_t index;
    uint64_t set;
    TRY(get_index(c, t, "index", tp, true, c->texture_count, "textures", &index));
    TRY(get_uint(c, t, "texCoord", tp, false, UINT32_MAX, 0, &set));
    if (scale_key) TRY(get_float(c, t, scale_key, tp, 1.0f, &ref->scale));
    char sp[PATH_MAX_LEN];
    pathf(sp, "%s.texCoord", tp);
    const mareyi_json *ext, *tt = NULL;
    TRY(get_object(c, t, "extensions", tp, false, &ext));
    char ep[PATH_MAX_LEN];
    pathf(ep, "%s.extensions", tp);
    if (ext) TRY(get_object(c, ext, "KHR_texture_transform", ep, false, &tt));
    if (tt) {
        char xp[PATH_MAX_LEN];
        pathf(xp, "%s.KHR_texture_transform", ep);
        ref->has_transform = true;
        TRY(get_floats(c, tt, "offset", xp, 2, ref->offset, NULL));
        TRY(get_float(c, tt, "rotation", xp, 0.0f, &ref->rotation));
        TRY(get_floats(c, tt, "scale", xp, 2, ref->uv_scale, NULL));
        if (get(tt, "texCoord")) {
            TRY(get_uint(c, tt, "texCoord", xp, false, UINT32_MAX, 0, &set));
            pathf(sp, "%s.texCoord", xp);
        }
    }
    if (set > 1)
        return warn(c, MAREY_WARNING_UNSUPPORTED, sp,
                    "TEXCOORD_%llu is not read (marey reads sets 0 and 1); the texture is dropped",
                    (unsigned long long)set);
    ref->texture = index;
    ref->texcoord = (uint32_t)set;
    return MAREY_OK;
}

static marey_result load_material(ctx *c, const mareyi_json *m, const char *p, uint32_t i, void *elem,
                                  void *user)
{
    marey_material *mat = (marey_material *)elem;
    TRY(get_name(c, m, p, &mat->name));
    for (int k = 0; k < 4; k++) mat->base_color[k] = 1.0f;
    mat->metallic = mat->roughness = 1.0f;
    mat->alpha_cutoff = 0.5f;
    mat->emissive_strength = 1.0f;
    texture_ref_init(&mat->base_color_texture);
    texture_ref_init(&mat->metallic_roughness_texture);
    const mareyi_json *pbr;
    TRY(get_object(c, m, "pbrMetallicRoughness", p, false, &pbr));
    if (pbr) {
        char pp[PATH_MAX_LEN];
        pathf(pp, "%s.pbrMetallicRoughness", p);
        TRY(get_floats(c, pbr, "baseColorFactor", pp, 4, mat->base_color, NULL));
        TRY(get_float(c, pbr, "metallicFactor", pp, 1.0f, &mat->metallic));
        TRY(get_float(c, pbr, "roughnessFactor", pp, 1.0f, &mat->roughness));
        TRY(load_texture_info(c, pbr, "baseColorTexture", pp, NULL, &mat->base_color_texture));
        TRY(load_texture_info(c, pbr, "metallicRoughnessTexture", pp, NULL,
                              &mat->metallic_roughness_texture));
    }
    TRY(load_texture_info(c, m, "normalTexture", p, "scale", &mat->normal_texture));
    TRY(load_texture_info(c, m, "occlusionTexture", p, "strength", &mat->occlusion_texture));
    TRY(load_texture_info(c, m, "emissiveTexture", p, NULL, &mat->emissive_texture));
    TRY(get_floats(c, m, "emissiveFactor", p, 3, mat->emissive, NULL));
    const char *mode;
    TRY(get_string(c, m, "alphaMode", p, false, &mode));
    if (mode) {
        if (!strcmp(mode, "OPAQUE"))
            mat->alpha_mode = MAREY_ALPHA_OPAQUE;
        else if (!strcmp(mode, "MASK"))
            mat->alpha_mode = MAREY_ALPHA_MASK;
        else if (!strcmp(mode, "BLEND"))
            mat->alpha_mode = MAREY_ALPHA_BLEND;
        else {
            char mp[PATH_MAX_LEN];
            pathf(mp, "%s.alphaMode", p);
            TRY(warn(c, MAREY_WARNING_REPAIRED, mp, "unknown mode \"%s\", OPAQUE used", mode));
        }
    }
    TRY(get_float(c, m, "alphaCutoff", p, 0.5f, &mat->alpha_cutoff));
    TRY(get_bool(c, m, "doubleSided", p, &mat->double_sided));
    const mareyi_json *ext, *e;
    TRY(get_object(c, m, "extensions", p, false, &ext));
    if (!ext) return MAREY_OK;
    char ep[PATH_MAX_LEN];
    pathf(ep, "%s.extensions", p);
    TRY(get_object(c, ext, "KHR_materials_unlit", ep, false, &e));
    mat->unlit = e != NULL;
    TRY(get_object(c, ext, "KHR_materials_emissive_strength", ep, false, &e));
    if (e) {
        char xp[PATH_MAX_LEN];
        pathf(xp, "%s.KHR_materials_emissive_strength", ep);
        TRY(get_float(c, e, "emissiveStrength", xp, 1.0f, &mat->emissive_strength));
        if (mat->emissive_strength < 0.0f) {
            char sp[PATH_MAX_LEN];
            pathf(sp, "%s.emissiveStrength", xp);
            mat->emissive_strength = 1.0f;
            TRY(warn(c, MAREY_WARNING_REPAIRED, sp, "a negative strength; 1 is used"));
        }
    }
    return MAREY_OK;
}

/* ---- KHR_draco_mesh_compression ----------------------------------------------------------
 * A primitive with the extension has its Draco stream (the extension's bufferView) decoded
 * by libdraco, through the C shim of gltf_draco.h, before its attributes are read. Each
 * attribute the extension's "attributes" names then takes its values from the decoded
 * mesh by its Draco unique id, while its glTF accessor still says count, type,
 * componentType and normalized (the accessor's bufferView, when it has one, is the
 * uncompressed fallback, which the extension says to ignore). Vertex order is the
 * decoder's, and so are the triangles. Morph targets are not in a Draco stream: their
 * accessors hold plain data, in the decoded vertex order (the extension's implementation
 * note: the uncompressed data is written "decompressed from the Draco buffer"), so they are
 * read as usual and must have the decoded vertex count. Without libdraco (MAREY_DRACO off)
 * none of this is built and the extension is refused by name when required. */
#ifdef MAREY_HAVE_DRACO
static void draco_end(ctx *c)
{
    mareyi_draco_free(c->draco);
    c->draco = NULL;
    c->draco_attributes = NULL;
    c->draco_of = NULL;
}

static marey_result draco_fail(ctx *c, mareyi_draco_status st, const char *path,
                               const char *msg)
{
    marey_result r = st == MAREYI_DRACO_OUT_OF_MEMORY ? MAREY_ERROR_OUT_OF_MEMORY
                     : st == MAREYI_DRACO_LIMIT       ? MAREY_ERROR_LIMIT
                     : st == MAREYI_DRACO_UNSUPPORTED ? MAREY_ERROR_UNSUPPORTED
                                                      : MAREY_ERROR_INVALID_DATA;
    return fail(c, r, path, "Draco: %s: %s", mareyi_draco_status_string(st), msg);
}

/* Decodes the Draco stream of the primitive `pj` (attributes `attrs`), when it has one. */
static marey_result draco_begin(ctx *c, const mareyi_json *pj, const mareyi_json *attrs,
                                const char *pp)
{
    draco_end(c);
    const mareyi_json *ext, *d;
    TRY(get_object(c, pj, "extensions", pp, false, &ext));
    char ep[PATH_MAX_LEN];
    pathf(ep, "%s.extensions", pp);
    TRY(get_object(c, ext, "KHR_draco_mesh_compression", ep, false, &d));
    if (!d) return MAREY_OK;
    char dp[PATH_MAX_LEN], bp[PATH_MAX_LEN];
    pathf(dp, "%s.KHR_draco_mesh_compression", ep);
    pathf(bp, "%s.bufferView", dp);
    uint64_t mode;
    TRY(get_uint(c, pj, "mode", pp, false, UINT32_MAX, MAREY_PRIMITIVE_TRIANGLES, &mode));
    if (mode != MAREY_PRIMITIVE_TRIANGLES && mode != MAREY_PRIMITIVE_TRIANGLE_STRIP) {
        char mp[PATH_MAX_LEN];
        pathf(mp, "%s.mode", pp);
        return fail(c, MAREY_ERROR_INVALID_DATA, mp,
                    "a Draco-compressed primitive has mode %llu; the extension allows TRIANGLES "
                    "(4) and TRIANGLE_STRIP (5) only",
                    (unsigned long long)mode);
    }
    int32_t vi;
    TRY(get_index(c, d, "bufferView", dp, true, c->view_count, "bufferViews", &vi));
    const mareyi_json *da;
    TRY(get_object(c, d, "attributes", dp, true, &da));
    const view_data *v = &c->views[vi];
    char msg[MAREYI_DRACO_MESSAGE_MAX];
    mareyi_draco_status st =
        mareyi_draco_decode(c->buffers[v->buffer].data + v->offset, (size_t)v->length,
                            limit_left(c), &c->draco, msg);
    if (st != MAREYI_DRACO_OK) return draco_fail(c, st, bp, msg);
    c->draco_attributes = da;
    c->draco_of = attrs;
    pathf(c->draco_path, "%s.attributes", dp);
    return MAREY_OK;
}

/* Accessor `a` of `semantic` read from the decoded Draco mesh (attribute `id`). */
static marey_result draco_read(ctx *c, uint32_t id, const accessor *a, const char *where,
                               out_kind kind, void *dst)
{
    uint32_t n = mareyi_draco_point_count(c->draco);
    if (a->count != n)
        return fail(c, MAREY_ERROR_INVALID_DATA, where,
                    "accessor %u has %u elements but the Draco stream decodes %u points",
                    a->index, a->count, n);
    float *f = (float *)dst;
    if (kind != OUT_F32) TRY(alloc_array(c, where, (size_t)n * a->comps, sizeof *f, (void **)&f));
    char msg[MAREYI_DRACO_MESSAGE_MAX];
    mareyi_draco_accessor how = {a->ctype, a->normalized};
    mareyi_draco_status st = mareyi_draco_read(c->draco, id, a->comps, how, f, msg);
    if (st != MAREYI_DRACO_OK) return draco_fail(c, st, where, msg);
    if (kind == OUT_F32) return MAREY_OK;
    /* Integers (JOINTS_n): the stream's values must be whole and fit the output type. */
    double max = kind == OUT_U16 ? 65535.0 : 4294967295.0;
    for (size_t k = 0; k < (size_t)n * a->comps; k++) {
        if (!(f[k] >= 0 && f[k] <= max) || f[k] != floorf(f[k]))
            return fail(c, MAREY_ERROR_INVALID_DATA, where,
                        "Draco attribute %u: value %g (point %zu) is not an unsigned integer "
                        "of accessor %u's type",
                        id, (double)f[k], k / a->comps, a->index);
        store(dst, kind, k, f[k]);
    }
    return MAREY_OK;
}

/* The values of accessor `a`, attribute `semantic` of `attrs`: from the Draco stream when
 * the primitive's extension names it, else from the accessor's bufferView. */
static marey_result attribute_read(ctx *c, const mareyi_json *attrs, const char *semantic,
                                   const accessor *a, const char *where, out_kind kind,
                                   void *dst)
{
    if (!c->draco || attrs != c->draco_of || !get(c->draco_attributes, semantic))
        return accessor_read(c, a, where, kind, dst);
    uint64_t id;
    TRY(get_uint(c, c->draco_attributes, semantic, c->draco_path, true, UINT32_MAX, 0, &id));
    return draco_read(c, (uint32_t)id, a, where, kind, dst);
}

/* The triangles of a Draco primitive: the decoder's, checked against the indices
 * accessor `ii` (-1: none) and the vertex count. */
static marey_result draco_indices(ctx *c, const char *pp, int32_t ii, marey_primitive *prim)
{
    if (!c->draco) return MAREY_OK;
    char ip[PATH_MAX_LEN];
    pathf(ip, "%s.indices", pp);
    uint64_t count = (uint64_t)mareyi_draco_face_count(c->draco) * 3;
    if (ii >= 0 && count != prim->index_count)
        return fail(c, MAREY_ERROR_INVALID_DATA, ip,
                    "accessor %d has %u elements but the Draco stream decodes %llu triangle "
                    "corners",
                    ii, prim->index_count, (unsigned long long)count);
    if (count > UINT32_MAX)
        return fail(c, MAREY_ERROR_LIMIT, ip, "%llu Draco triangle corners",
                    (unsigned long long)count);
    if (ii < 0) TRY(ALLOC(c, ip, (size_t)count, prim->indices));
    prim->index_count = (uint32_t)count;
    mareyi_draco_indices(c->draco, prim->indices);
    /* The decoder checks its indices against its point count, which the accessors'
     * count matched: checked again, as a read past the arrays would be fatal. */
    for (uint32_t e = 0; e < prim->index_count; e++)
        if (prim->indices[e] >= prim->vertex_count)
            return fail(c, MAREY_ERROR_INVALID_DATA, ip,
                        "Draco index %u (corner %u) is out of range (%u vertices)",
                        prim->indices[e], e, prim->vertex_count);
    /* A strip's stream decodes to a list of triangles. */
    prim->mode = MAREY_PRIMITIVE_TRIANGLES;
    return MAREY_OK;
}
#else
static void draco_end(ctx *c) { (void)c; }
static marey_result draco_begin(ctx *c, const mareyi_json *pj, const mareyi_json *attrs,
                                const char *pp)
{
    (void)c, (void)pj, (void)attrs, (void)pp;
    return MAREY_OK;
}
static marey_result attribute_read(ctx *c, const mareyi_json *attrs, const char *semantic,
                                   const accessor *a, const char *where, out_kind kind,
                                   void *dst)
{
    (void)attrs, (void)semantic;
    return accessor_read(c, a, where, kind, dst);
}
static marey_result draco_indices(ctx *c, const char *pp, int32_t ii, marey_primitive *prim)
{
    (void)c, (void)pp, (void)ii, (void)prim;
    return MAREY_OK;
}
#endif

/* ---- meshes ------------------------------------------------------------------------------- */

/* Reads a vertex attribute of `vertex_count` elements with `want` components into a new
 * float array. `type2` is a second accepted type (COLOR_0: VEC3 or VEC4, expanded). */
static marey_result read_attribute(ctx *c, const mareyi_json *attrs, const char *semantic,
                                   const char *prim_path, uint32_t *vertex_count,
                                   const char *type, const char *type2, uint32_t want,
                                   float **out)
{
    *out = NULL;
    if (!get(attrs, semantic)) return MAREY_OK;
    char p[PATH_MAX_LEN];
    pathf(p, "%s.%s", prim_path, semantic);
    int32_t index;
    char parent[PATH_MAX_LEN];
    pathf(parent, "%s", prim_path);
    TRY(get_index(c, attrs, semantic, parent, true, c->accessor_count, "accessors", &index));
    accessor a;
    TRY(accessor_open(c, index, p, &a));
    TRY(expect_type(c, &a, p, type, type2));
    if (*vertex_count && a.count != *vertex_count)
        return fail(c, MAREY_ERROR_INVALID_DATA, p,
                    "accessor %d has %u elements but the primitive has %u vertices", index,
                    a.count, *vertex_count);
    *vertex_count = a.count;
    float *tmp;
    TRY(alloc_array(c, p, (size_t)a.count * a.comps, sizeof(float), (void **)&tmp));
    TRY(attribute_read(c, attrs, semantic, &a, p, OUT_F32, tmp));
    if (a.comps == want) {
        *out = tmp;
        return MAREY_OK;
    }
    /* VEC3 colours get alpha 1. */
    float *dst;
    TRY(alloc_array(c, p, (size_t)a.count * want, sizeof(float), (void **)&dst));
    for (uint32_t v = 0; v < a.count; v++)
        for (uint32_t k = 0; k < want; k++)
            dst[(size_t)v * want + k] = k < a.comps ? tmp[(size_t)v * a.comps + k] : 1.0f;
    *out = dst;
    return MAREY_OK;
}

/* COLOR_0 is FLOAT or normalised UNSIGNED_BYTE / UNSIGNED_SHORT (glTF 2.0 §3.7.2.1); any
 * other type has no colour meaning. */
static marey_result check_color_type(ctx *c, const mareyi_json *attrs, const char *ap)
{
    if (!get(attrs, "COLOR_0")) return MAREY_OK;
    char p[PATH_MAX_LEN];
    pathf(p, "%s.COLOR_0", ap);
    int32_t index;
    TRY(get_index(c, attrs, "COLOR_0", ap, true, c->accessor_count, "accessors", &index));
    accessor a;
    TRY(accessor_open(c, index, p, &a));
    if (a.ctype == CT_FLOAT ||
        (a.normalized && (a.ctype == CT_UNSIGNED_BYTE || a.ctype == CT_UNSIGNED_SHORT)))
        return MAREY_OK;
    return fail(c, MAREY_ERROR_INVALID_DATA, p,
                "accessor %d has componentType %s%s; COLOR_0 must be FLOAT or normalized "
                "UNSIGNED_BYTE or UNSIGNED_SHORT",
                index, ctype_name(a.ctype), a.normalized ? " (normalized)" : "");
}

/* TEXCOORD_2..., COLOR_1...: sets marey does not read, one warning each. */
static marey_result warn_unread_sets(ctx *c, const mareyi_json *attrs, const char *ap)
{
    const mareyi_json *e;
    MAREYI_JSON_FOR_EACH(e, attrs)
    {
        const char *k = e->key;
        unsigned long set = 0;
        const char *digits = !strncmp(k, "TEXCOORD_", 9) ? k + 9 : !strncmp(k, "COLOR_", 6) ? k + 6 : NULL;
        if (!digits || !*digits || strspn(digits, "0123456789") != strlen(digits)) continue;
        set = strtoul(digits, NULL, 10);
        if (set < (k[0] == 'T' ? 2ul : 1ul)) continue;
        char p[PATH_MAX_LEN];
        pathf(p, "%s.%s", ap, k);
        TRY(warn(c, MAREY_WARNING_UNSUPPORTED, p, "%s is not read (marey reads TEXCOORD_0, "
                 "TEXCOORD_1 and COLOR_0)", k));
    }
    return MAREY_OK;
}

static marey_result load_skin_sets(ctx *c, const mareyi_json *attrs, const char *pp,
                                   marey_primitive *prim)
{
    uint32_t sets = 0;
    for (;;) {
        char jn[PATH_MAX_LEN], wn[PATH_MAX_LEN];
        pathf(jn, "JOINTS_%u", sets);
        pathf(wn, "WEIGHTS_%u", sets);
        bool hj = get(attrs, jn) != NULL, hw = get(attrs, wn) != NULL;
        if (!hj && !hw) break;
        if (hj != hw) {
            char p[PATH_MAX_LEN];
            pathf(p, "%s.%s", pp, hj ? jn : wn);
            return fail(c, MAREY_ERROR_INVALID_DATA, p, "%s without %s", hj ? jn : wn,
                        hj ? wn : jn);
        }
        if (sets >= 64) break;
        sets++;
    }
    if (!sets) return MAREY_OK;
    uint32_t n = prim->vertex_count, inf = 4 * sets;
    prim->influence_count = inf;
    TRY(ALLOC(c, pp, (size_t)n * inf, prim->joints));
    TRY(ALLOC(c, pp, (size_t)n * inf, prim->weights));
    for (uint32_t s = 0; s < sets; s++) {
        char jn[PATH_MAX_LEN], wn[PATH_MAX_LEN], jp[PATH_MAX_LEN], wp[PATH_MAX_LEN];
        pathf(jn, "JOINTS_%u", s);
        pathf(wn, "WEIGHTS_%u", s);
        pathf(jp, "%s.%s", pp, jn);
        pathf(wp, "%s.%s", pp, wn);
        int32_t ji, wi;
        TRY(get_index(c, attrs, jn, pp, true, c->accessor_count, "accessors", &ji));
        TRY(get_index(c, attrs, wn, pp, true, c->accessor_count, "accessors", &wi));
        accessor ja, wa;
        TRY(accessor_open(c, ji, jp, &ja));
        TRY(accessor_open(c, wi, wp, &wa));
        TRY(expect_type(c, &ja, jp, "VEC4", NULL));
        TRY(expect_type(c, &wa, wp, "VEC4", NULL));
        if (ja.ctype != CT_UNSIGNED_BYTE && ja.ctype != CT_UNSIGNED_SHORT)
            return fail(c, MAREY_ERROR_INVALID_DATA, jp,
                        "accessor %d has componentType %s; joints must be UNSIGNED_BYTE or "
                        "UNSIGNED_SHORT",
                        ji, ctype_name(ja.ctype));
        if (ja.count != n || wa.count != n)
            return fail(c, MAREY_ERROR_INVALID_DATA, ja.count != n ? jp : wp,
                        "accessor %d has %u elements but the primitive has %u vertices",
                        ja.count != n ? ji : wi, ja.count != n ? ja.count : wa.count, n);
        uint16_t *jt;
        float *wt;
        TRY(alloc_array(c, jp, (size_t)n * 4, sizeof *jt, (void **)&jt));
        TRY(alloc_array(c, wp, (size_t)n * 4, sizeof *wt, (void **)&wt));
        TRY(attribute_read(c, attrs, jn, &ja, jp, OUT_U16, jt));
        TRY(attribute_read(c, attrs, wn, &wa, wp, OUT_F32, wt));
        for (uint32_t v = 0; v < n; v++)
            for (uint32_t k = 0; k < 4; k++) {
                prim->joints[(size_t)v * inf + 4 * s + k] = jt[(size_t)v * 4 + k];
                prim->weights[(size_t)v * inf + 4 * s + k] = wt[(size_t)v * 4 + k];
            }
    }
    return MAREY_OK;
}

/* A morph target of the primitive `user`: deltas for its vertices. */
static marey_result load_target(ctx *c, const mareyi_json *tj, const char *tp, uint32_t t, void *elem,
                                void *user)
{
    const marey_primitive *prim = (const marey_primitive *)user;
    marey_morph_target *mt = (marey_morph_target *)elem;
    uint32_t tn = prim->vertex_count;
    TRY(read_attribute(c, tj, "POSITION", tp, &tn, "VEC3", NULL, 3, &mt->positions));
    TRY(read_attribute(c, tj, "NORMAL", tp, &tn, "VEC3", NULL, 3, &mt->normals));
    TRY(read_attribute(c, tj, "TANGENT", tp, &tn, "VEC3", NULL, 3, &mt->tangents));
    return MAREY_OK;
}

/* A primitive of the mesh `user`; every primitive of a mesh has as many morph targets as
 * its first. */
static marey_result load_primitive(ctx *c, const mareyi_json *pj, const char *pp, uint32_t k,
                                   void *elem, void *user)
{
    const marey_mesh *mesh = (const marey_mesh *)user;
    marey_primitive *prim = (marey_primitive *)elem;
    const mareyi_json *attrs;
    char ap[PATH_MAX_LEN];
    pathf(ap, "%s.attributes", pp);
    TRY(get_object(c, pj, "attributes", pp, true, &attrs));
    TRY(draco_begin(c, pj, attrs, pp));
    /* Valid glTF (positions may come from an extension): "client implementations SHOULD
     * skip primitive's rendering" (glTF 2.0, meshes). positions stays NULL. */
    if (!get(attrs, "POSITION"))
        TRY(warn(c, MAREY_WARNING_IGNORED, ap,
                 "the primitive has no POSITION attribute: it is loaded, and not drawn"));
    uint32_t n = 0;
    TRY(read_attribute(c, attrs, "POSITION", ap, &n, "VEC3", NULL, 3, &prim->positions));
    TRY(read_attribute(c, attrs, "NORMAL", ap, &n, "VEC3", NULL, 3, &prim->normals));
    TRY(read_attribute(c, attrs, "TANGENT", ap, &n, "VEC4", NULL, 4, &prim->tangents));
    TRY(read_attribute(c, attrs, "TEXCOORD_0", ap, &n, "VEC2", NULL, 2, &prim->texcoords));
    TRY(read_attribute(c, attrs, "TEXCOORD_1", ap, &n, "VEC2", NULL, 2, &prim->texcoords1));
    TRY(check_color_type(c, attrs, ap));
    TRY(read_attribute(c, attrs, "COLOR_0", ap, &n, "VEC4", "VEC3", 4, &prim->colors));
    prim->vertex_count = n;
    TRY(warn_unread_sets(c, attrs, ap));
    TRY(load_skin_sets(c, attrs, ap, prim));

    uint64_t mode;
    TRY(get_uint(c, pj, "mode", pp, false, UINT32_MAX, MAREY_PRIMITIVE_TRIANGLES, &mode));
    if (mode > MAREY_PRIMITIVE_TRIANGLE_FAN) {
        char mp[PATH_MAX_LEN];
        pathf(mp, "%s.mode", pp);
        return fail(c, MAREY_ERROR_INVALID_DATA, mp, "bad primitive mode %llu (0 to 6)",
                    (unsigned long long)mode);
    }
    prim->mode = (marey_primitive_mode)mode;
    TRY(get_index(c, pj, "material", pp, false, c->asset->material_count, "materials",
                  &prim->material));

    int32_t ii;
    TRY(get_index(c, pj, "indices", pp, false, c->accessor_count, "accessors", &ii));
    if (ii >= 0) {
        char ip[PATH_MAX_LEN];
        pathf(ip, "%s.indices", pp);
        accessor a;
        TRY(accessor_open(c, ii, ip, &a));
        TRY(expect_type(c, &a, ip, "SCALAR", NULL));
        if (a.normalized ||
            (a.ctype != CT_UNSIGNED_BYTE && a.ctype != CT_UNSIGNED_SHORT &&
             a.ctype != CT_UNSIGNED_INT))
            return fail(c, MAREY_ERROR_INVALID_DATA, ip,
                        "accessor %d has componentType %s%s; indices must be unsigned integers",
                        ii, ctype_name(a.ctype), a.normalized ? " (normalized)" : "");
        TRY(ALLOC(c, ip, a.count, prim->indices));
        TRY(accessor_read(c, &a, ip, OUT_U32, prim->indices));
        prim->index_count = a.count;
        for (uint32_t e = 0; e < a.count; e++)
            if (prim->indices[e] >= n)
                return fail(c, MAREY_ERROR_INVALID_DATA, ip,
                            "index %u (entry %u of accessor %d) is out of range (%u vertices)",
                            prim->indices[e], e, ii, n);
    }

    TRY(draco_indices(c, pp, ii, prim));
    TRY(LOAD_OBJECTS(c, pj, pp, "targets", false, prim->targets, prim->target_count, load_target,
                     prim));
    if (k > 0 && prim->target_count != mesh->primitives[0].target_count)
        return fail(c, MAREY_ERROR_INVALID_DATA, pp,
                    "%u morph targets, but primitive 0 has %u (they must match)",
                    prim->target_count, mesh->primitives[0].target_count);
    draco_end(c);
    return MAREY_OK;
}

static marey_result load_mesh(ctx *c, const mareyi_json *m, const char *p, uint32_t i, void *elem,
                              void *user)
{
    marey_mesh *mesh = (marey_mesh *)elem;
    TRY(get_name(c, m, p, &mesh->name));
    TRY(LOAD_OBJECTS(c, m, p, "primitives", true, mesh->primitives, mesh->primitive_count,
                     load_primitive, mesh));
    uint32_t targets = mesh->primitives[0].target_count;
    const mareyi_json *w;
    TRY(get_array(c, m, "weights", p, false, &w, &mesh->weight_count));
    if (w) {
        char wp[PATH_MAX_LEN];
        pathf(wp, "%s.weights", p);
        if (mesh->weight_count != targets)
            return fail(c, MAREY_ERROR_INVALID_DATA, wp, "%u weights for %u morph targets",
                        mesh->weight_count, targets);
        TRY(ALLOC(c, wp, mesh->weight_count, mesh->weights));
        TRY(get_floats(c, m, "weights", p, mesh->weight_count, mesh->weights, NULL));
    }
    /* Target names: the de-facto convention mesh.extras.targetNames. */
    const mareyi_json *names = get(get(m, "extras"), "targetNames");
    if (!mareyi_json_is_array(names)) return MAREY_OK;
    char np[PATH_MAX_LEN];
    pathf(np, "%s.extras.targetNames", p);
    if ((uint32_t)mareyi_json_size(names) != targets)
        return warn(c, MAREY_WARNING_IGNORED, np, "%d names for %u targets, ignored",
                    mareyi_json_size(names), targets);
    uint32_t t = 0;
    const mareyi_json *nm;
    MAREYI_JSON_FOR_EACH(nm, names)
    {
        char *s;
        TRY(dup_string(c, np, mareyi_json_is_string(nm) ? nm->string : NULL, &s));
        for (uint32_t q = 0; q < mesh->primitive_count; q++)
            mesh->primitives[q].targets[t].name = s;
        t++;
    }
    return MAREY_OK;
}

/* ---- cameras ------------------------------------------------------------------------------- */

/* glTF 2.0 §5.12-5.14. The spec's MUSTs are errors; yfov ≥ π is a SHOULD, so a warning. */
static marey_result load_camera(ctx *c, const mareyi_json *cj, const char *p, uint32_t i, void *elem,
                                void *user)
{
    marey_camera_info *cam = (marey_camera_info *)elem;
    char tp[PATH_MAX_LEN], fp[PATH_MAX_LEN];
    const char *type;
    TRY(get_name(c, cj, p, &cam->name));
    TRY(get_string(c, cj, "type", p, true, &type));
    if (!strcmp(type, "perspective")) {
        cam->type = MAREY_CAMERA_PERSPECTIVE;
    } else if (!strcmp(type, "orthographic")) {
        cam->type = MAREY_CAMERA_ORTHOGRAPHIC;
    } else {
        pathf(fp, "%s.type", p);
        return fail(c, MAREY_ERROR_INVALID_DATA, fp,
                    "unknown camera type \"%s\" (perspective or orthographic)", type);
    }
    const char *key = cam->type == MAREY_CAMERA_PERSPECTIVE ? "perspective" : "orthographic";
    pathf(tp, "%s.%s", p, key);
    const mareyi_json *t;
    TRY(get_object(c, cj, key, p, true, &t));
    if (cam->type == MAREY_CAMERA_PERSPECTIVE) {
        TRY(get_required_float(c, t, "yfov", tp, &cam->yfov));
        TRY(get_required_float(c, t, "znear", tp, &cam->znear));
        TRY(get_float(c, t, "aspectRatio", tp, 0.0f, &cam->aspect_ratio));
        TRY(get_float(c, t, "zfar", tp, 0.0f, &cam->zfar));
        if (!(cam->yfov > 0)) {
            pathf(fp, "%s.yfov", tp);
            return fail(c, MAREY_ERROR_INVALID_DATA, fp, "must be > 0 (got %g)",
                        (double)cam->yfov);
        }
        if (cam->yfov >= MAREY_PIF) {
            pathf(fp, "%s.yfov", tp);
            TRY(warn(c, MAREY_WARNING_GENERAL, fp, "%g radians is not less than pi",
                     (double)cam->yfov));
        }
        if (!(cam->znear > 0)) {
            pathf(fp, "%s.znear", tp);
            return fail(c, MAREY_ERROR_INVALID_DATA, fp, "must be > 0 (got %g)",
                        (double)cam->znear);
        }
        if (get(t, "aspectRatio") && !(cam->aspect_ratio > 0)) {
            pathf(fp, "%s.aspectRatio", tp);
            return fail(c, MAREY_ERROR_INVALID_DATA, fp, "must be > 0 (got %g)",
                        (double)cam->aspect_ratio);
        }
        if (get(t, "zfar") && !(cam->zfar > cam->znear)) {
            pathf(fp, "%s.zfar", tp);
            return fail(c, MAREY_ERROR_INVALID_DATA, fp, "must be > znear (got %g <= %g)",
                        (double)cam->zfar, (double)cam->znear);
        }
    } else {
        TRY(get_required_float(c, t, "xmag", tp, &cam->xmag));
        TRY(get_required_float(c, t, "ymag", tp, &cam->ymag));
        TRY(get_required_float(c, t, "znear", tp, &cam->znear));
        TRY(get_required_float(c, t, "zfar", tp, &cam->zfar));
        if (cam->xmag == 0 || cam->ymag == 0) {
            pathf(fp, "%s.%s", tp, cam->xmag == 0 ? "xmag" : "ymag");
            return fail(c, MAREY_ERROR_INVALID_DATA, fp, "must not be zero");
        }
        if (!(cam->znear >= 0)) {
            pathf(fp, "%s.znear", tp);
            return fail(c, MAREY_ERROR_INVALID_DATA, fp, "must be >= 0 (got %g)",
                        (double)cam->znear);
        }
        if (!(cam->zfar > cam->znear)) {
            pathf(fp, "%s.zfar", tp);
            return fail(c, MAREY_ERROR_INVALID_DATA, fp, "must be > znear (got %g <= %g)",
                        (double)cam->zfar, (double)cam->znear);
        }
    }
    return MAREY_OK;
}

/* ---- nodes, skeleton, scenes --------------------------------------------------------------- */

static marey_result load_node(ctx *c, const mareyi_json *nj, const char *p, uint32_t i, void *elem,
                              void *user)
{
    marey_asset *as = c->asset;
    marey_node *node = (marey_node *)elem;
    /* The rest transforms (node order) go to marey_asset_build_skeleton. */
    if (!c->rest) TRY(ALLOC(c, "nodes", as->node_count, c->rest));
    TRY(get_name(c, nj, p, &node->name));
    TRY(get_index(c, nj, "mesh", p, false, as->mesh_count, "meshes", &node->mesh));
    TRY(get_index(c, nj, "skin", p, false, *(const uint32_t *)user, "skins", &node->skin));
    TRY(get_index(c, nj, "camera", p, false, as->camera_count, "cameras", &node->camera));
    marey_transform t = marey_transform_identity();
    bool has_matrix = false, has_t = false, has_r = false, has_s = false;
    TRY(get_floats(c, nj, "matrix", p, 16, node->matrix.m, &has_matrix));
    TRY(get_floats(c, nj, "translation", p, 3, &t.translation.x, &has_t));
    TRY(get_floats(c, nj, "rotation", p, 4, &t.rotation.x, &has_r));
    TRY(get_floats(c, nj, "scale", p, 3, &t.scale.x, &has_s));
    if (has_matrix) {
        if (has_t || has_r || has_s)
            TRY(warn(c, MAREY_WARNING_IGNORED, p,
                     "both matrix and TRS given; the matrix is used"));
        node->has_matrix = true;
        if (!marey_transform_from_mat4(node->matrix, &t)) {
            char mp[PATH_MAX_LEN];
            pathf(mp, "%s.matrix", p);
            return fail(c, MAREY_ERROR_INVALID_DATA, mp,
                        "the matrix is not affine (its last row is not 0 0 0 1)");
        }
    } else {
        node->matrix = marey_transform_to_mat4(t);
    }
    c->rest[i] = t;
    const mareyi_json *w;
    TRY(get_array(c, nj, "weights", p, false, &w, &node->weight_count));
    if (w) {
        char wp[PATH_MAX_LEN];
        pathf(wp, "%s.weights", p);
        if (node->mesh < 0)
            return fail(c, MAREY_ERROR_INVALID_DATA, wp, "weights on a node without a mesh");
        uint32_t targets = as->meshes[node->mesh].primitives[0].target_count;
        if (node->weight_count != targets)
            return fail(c, MAREY_ERROR_INVALID_DATA, wp,
                        "%u weights for the %u morph targets of mesh %d", node->weight_count,
                        targets, node->mesh);
        TRY(ALLOC(c, wp, node->weight_count, node->weights));
        TRY(get_floats(c, nj, "weights", p, node->weight_count, node->weights, NULL));
    }
    return MAREY_OK;
}

/* Parents from the children lists: each node has at most one parent. */
static marey_result load_children(ctx *c, const mareyi_json *nj, const char *p, uint32_t i, void *elem,
                                  void *user)
{
    marey_asset *as = c->asset;
    const mareyi_json *children;
    uint32_t n;
    char ap[PATH_MAX_LEN], cp[PATH_MAX_LEN];
    mareyi_json_path_key(ap, sizeof ap, p, "children");
    TRY(get_array(c, nj, "children", p, false, &children, &n));
    for (uint32_t k = 0; k < n; k++) {
        int32_t child;
        TRY(get_index_at(c, children, k, ap, as->node_count, "nodes", &child));
        mareyi_json_path_index(cp, sizeof cp, ap, k);
        if ((uint32_t)child == i)
            return fail(c, MAREY_ERROR_INVALID_DATA, cp,
                        "node %u is its own child (a cycle)", i);
        if (as->nodes[child].parent >= 0)
            return fail(c, MAREY_ERROR_INVALID_DATA, cp,
                        "node %d already has parent %d (a node has at most one parent)",
                        child, as->nodes[child].parent);
        as->nodes[child].parent = (int32_t)i;
    }
    return MAREY_OK;
}

static marey_result load_nodes(ctx *c)
{
    marey_asset *as = c->asset;
    uint32_t skin_count = 0;
    const mareyi_json *skins = get(c->root, "skins");
    if (mareyi_json_is_array(skins)) skin_count = (uint32_t)mareyi_json_size(skins);
    TRY(LOAD_OBJECTS(c, c->root, "", "nodes", false, as->nodes, as->node_count, load_node,
                     &skin_count));
    if (!c->rest) TRY(ALLOC(c, "nodes", as->node_count, c->rest));
    for (uint32_t i = 0; i < as->node_count; i++) as->nodes[i].parent = -1;
    TRY(load_objects(c, c->root, "", "nodes", false, 0, NULL, NULL, load_children, NULL));
    marey_result r = marey_asset_build_skeleton(as, c->rest, c->error);
    if (r != MAREY_OK) {
        mareyi_error_where(c->error, c->name, "nodes", 0, 0);
        return r;
    }
    return MAREY_OK;
}

/* A scene: its nodes must exist (and should be roots); the default one marks them. */
static marey_result load_scene(ctx *c, const mareyi_json *sj, const char *p, uint32_t s, void *elem,
                               void *user)
{
    marey_asset *as = c->asset;
    int32_t scene = *(const int32_t *)user;
    const mareyi_json *nodes;
    uint32_t n;
    char ap[PATH_MAX_LEN], np[PATH_MAX_LEN];
    mareyi_json_path_key(ap, sizeof ap, p, "nodes");
    TRY(get_array(c, sj, "nodes", p, false, &nodes, &n));
    for (uint32_t k = 0; k < n; k++) {
        int32_t node;
        TRY(get_index_at(c, nodes, k, ap, as->node_count, "nodes", &node));
        mareyi_json_path_index(np, sizeof np, ap, k);
        if (as->nodes[node].parent >= 0)
            TRY(warn(c, MAREY_WARNING_GENERAL, np, "node %d is not a root node", node));
        if ((int32_t)s == scene) as->nodes[node].in_scene = true;
    }
    return MAREY_OK;
}

static marey_result load_scenes(ctx *c)
{
    marey_asset *as = c->asset;
    const mareyi_json *arr;
    uint32_t count;
    TRY(get_array(c, c->root, "scenes", "", false, &arr, &count));
    int32_t scene;
    TRY(get_index(c, c->root, "scene", "", false, count, "scenes", &scene));
    /* Every scene is checked; the default one (`scene`, else scene 0, as the common
     * viewers do) marks its nodes. Without scenes every node counts as shown. */
    if (count == 0) {
        for (uint32_t i = 0; i < as->node_count; i++) as->nodes[i].in_scene = true;
        return MAREY_OK;
    }
    if (scene < 0) scene = 0;
    TRY(load_objects(c, c->root, "", "scenes", false, 0, NULL, NULL, load_scene, &scene));
    /* Descendants inherit: the skeleton order visits parents first. */
    for (uint32_t j = 0; j < as->skeleton.joint_count; j++) {
        uint32_t node = as->joint_nodes[j];
        int32_t parent = as->nodes[node].parent;
        if (parent >= 0 && as->nodes[parent].in_scene) as->nodes[node].in_scene = true;
    }
    return MAREY_OK;
}

static marey_result load_skin(ctx *c, const mareyi_json *sj, const char *p, uint32_t i, void *elem,
                              void *user)
{
    marey_asset *as = c->asset;
    marey_skin *skin = (marey_skin *)elem;
    TRY(get_name(c, sj, p, &skin->name));
    const mareyi_json *joints;
    char jp[PATH_MAX_LEN];
    mareyi_json_path_key(jp, sizeof jp, p, "joints");
    TRY(get_array(c, sj, "joints", p, true, &joints, &skin->joint_count));
    TRY(ALLOC(c, jp, skin->joint_count, skin->joints));
    TRY(ALLOC(c, jp, skin->joint_count, skin->inverse_bind));
    for (uint32_t k = 0; k < skin->joint_count; k++) {
        int32_t node;
        TRY(get_index_at(c, joints, k, jp, as->node_count, "nodes", &node));
        skin->joints[k] = as->nodes[node].joint;
        skin->inverse_bind[k] = marey_mat4_identity();
    }
    int32_t root;
    TRY(get_index(c, sj, "skeleton", p, false, as->node_count, "nodes", &root));
    skin->skeleton_root = root >= 0 ? (int32_t)as->nodes[root].joint : -1;
    int32_t ibm;
    TRY(get_index(c, sj, "inverseBindMatrices", p, false, c->accessor_count, "accessors", &ibm));
    if (ibm >= 0) {
        char ip[PATH_MAX_LEN];
        pathf(ip, "%s.inverseBindMatrices", p);
        accessor a;
        float *m;
        TRY(read_floats(c, ibm, ip, false, &a, &m));
        TRY(expect_type(c, &a, ip, "MAT4", NULL));
        if (a.count < skin->joint_count)
            return fail(c, MAREY_ERROR_INVALID_DATA, ip,
                        "accessor %d has %u matrices for %u joints", ibm, a.count,
                        skin->joint_count);
        memcpy(skin->inverse_bind, m, sizeof(marey_mat4) * skin->joint_count);
    }
    return MAREY_OK;
}

static marey_result load_skins(ctx *c)
{
    marey_asset *as = c->asset;
    TRY(LOAD_OBJECTS(c, c->root, "", "skins", false, as->skins, as->skin_count, load_skin, NULL));
    /* Joint values of skinned primitives index the skin's joint list. */
    for (uint32_t n = 0; n < as->node_count; n++) {
        const marey_node *node = &as->nodes[n];
        if (node->skin < 0 || node->mesh < 0) continue;
        uint32_t jc = as->skins[node->skin].joint_count;
        marey_mesh *mesh = &as->meshes[node->mesh];
        for (uint32_t k = 0; k < mesh->primitive_count; k++) {
            marey_primitive *pr = &mesh->primitives[k];
            size_t total = (size_t)pr->vertex_count * pr->influence_count;
            for (size_t e = 0; e < total; e++) {
                if (pr->joints[e] < jc) continue;
                /* A joint nobody weighs is harmless: point it at joint 0. */
                if (pr->weights[e] == 0.0f) {
                    pr->joints[e] = 0;
                    continue;
                }
                char np[PATH_MAX_LEN];
                pathf(np, "meshes[%d].primitives[%u].attributes.JOINTS_%zu",
                         node->mesh, k, (e % pr->influence_count) / 4);
                return fail(c, MAREY_ERROR_INVALID_DATA, np,
                            "vertex %zu uses joint %u but skin %d (of node %u) has %u joints",
                            e / pr->influence_count, pr->joints[e], node->skin, n, jc);
            }
        }
    }
    return MAREY_OK;
}

/* ---- animations ---------------------------------------------------------------------------- */

/* The animation whose channels are being read. */
typedef struct anim_ctx {
    const mareyi_json *json;
    const char *path;
    uint32_t sampler_count;
    marey_clip *clip;
} anim_ctx;

static marey_result load_track(ctx *c, const mareyi_json *anim, const mareyi_json *ch, const char *p,
                               const char *ap, uint32_t sampler_count, marey_track *track,
                               bool *used);

/* A channel becomes the clip's next track; one that marey skips (with a warning) leaves
 * no gap. */
static marey_result load_channel(ctx *c, const mareyi_json *ch, const char *p, uint32_t k, void *elem,
                                 void *user)
{
    anim_ctx *an = (anim_ctx *)user;
    marey_clip *clip = an->clip;
    marey_track *track = &clip->tracks[clip->track_count];
    bool used = false;
    TRY(load_track(c, an->json, ch, p, an->path, an->sampler_count, track, &used));
    if (used) {
        float last = track->curve.times[track->curve.key_count - 1];
        if (last > clip->duration) clip->duration = last;
        clip->track_count++;
    }
    return MAREY_OK;
}

/* The float after (dir > 0) or before (dir < 0) t, at least FLT_MIN away (so that a key
 * interval is a normal float whatever t is). */
static float step_time(float t, int dir)
{
    float n = nextafterf(t, dir > 0 ? INFINITY : -INFINITY);
    if (fabsf(n - t) < FLT_MIN) n = dir > 0 ? t + FLT_MIN : t - FLT_MIN;
    return n;
}

/* Key times (glTF 2.0, animations: "strictly increasing values"). A decrease is an error.
 * Equal times (a jump) are repaired, with one warning for the accessor: the last key of a
 * run of equal times keeps the time, the ones before it move down by one float step each
 * (so that at the time itself the curve has the value after the jump, as three.js
 * gives), or, where that would cross the key before or go below 0, the later ones move up.
 * Every key is kept, and each segment keeps its ends, which dropping a key would not.
 * The times may be shared with other samplers of the same accessor, which then find them
 * repaired. */
static marey_result check_times(ctx *c, float *times, uint32_t count, const char *inp)
{
    for (uint32_t t = 0; t < count; t++) {
        if (!isfinite(times[t]))
            return fail(c, MAREY_ERROR_INVALID_DATA, inp, "key %u has a non-finite time", t);
        if (t > 0 && times[t] < times[t - 1])
            return fail(c, MAREY_ERROR_INVALID_DATA, inp,
                        "key times must increase: key %u (%.9g) follows %.9g", t,
                        (double)times[t], (double)times[t - 1]);
    }
    uint32_t moved = 0, first = 0;
    float first_time = 0;
    for (uint32_t a = 0, b; a < count; a = b + 1) {
        for (b = a; b + 1 < count && times[b + 1] == times[a];) b++;
        if (b == a) continue;
        if (!moved) first = a + 1, first_time = times[a];
        moved += b - a;
        float x = times[a];
        for (uint32_t k = b; k > a; k--) x = step_time(x, -1);
        if (a > 0 ? x > times[a - 1] : x >= 0.0f)
            for (uint32_t k = b; k-- > a;) times[k] = step_time(times[k + 1], -1);
    }
    /* Where the keys could not move down: up, one step after the key before. */
    for (uint32_t t = 1; t < count; t++)
        if (!(times[t] > times[t - 1])) times[t] = step_time(times[t - 1], 1);
    if (!moved) return MAREY_OK;
    return warn(c, MAREY_WARNING_REPAIRED, inp,
                "key times must increase strictly: key %u has the time of key %u (%.9g); %u "
                "such keys moved by one float step, apart from the last at each time",
                first, first - 1, (double)first_time, moved);
}

/* Rotation keys stored as normalised integers (KHR_mesh_quantization) dequantise to
 * quaternions a little off unit length (16-bit: up to about 4e-5, gltfpack's 12-bit keys
 * more); glTF's rotations are unit quaternions (node.rotation is "the node's unit
 * quaternion", and the spec's slerp assumes unit keys), so each key is normalised, in a
 * copy (the float
 * array may be shared with other samplers). three.js reaches nearly the same: its slerpFlat
 * normalises the lerp it takes between keys closer than acos(0.9995), which resampled keys
 * are. CUBICSPLINE: the values are normalised, the tangents kept. */
static marey_result unit_rotation_keys(ctx *c, const char *path, uint32_t count, uint32_t per_key,
                                       float **values)
{
    float *q;
    TRY(alloc_array(c, path, (size_t)count * 4, sizeof(float), (void **)&q));
    memcpy(q, *values, (size_t)count * 4 * sizeof(float));
    for (uint32_t k = per_key == 3 ? 1 : 0; k < count; k += per_key) {
        float *v = q + (size_t)k * 4;
        double l = sqrt((double)v[0] * v[0] + (double)v[1] * v[1] + (double)v[2] * v[2] +
                        (double)v[3] * v[3]);
        if (l > 0)
            for (int i = 0; i < 4; i++) v[i] = (float)(v[i] / l);
    }
    *values = q;
    return MAREY_OK;
}

static marey_result load_track(ctx *c, const mareyi_json *anim, const mareyi_json *ch, const char *p,
                               const char *ap, uint32_t sampler_count, marey_track *track,
                               bool *used)
{
    marey_asset *as = c->asset;
    *used = false;
    int32_t si;
    TRY(get_index(c, ch, "sampler", p, true, sampler_count, "samplers", &si));
    const mareyi_json *target;
    char tp[PATH_MAX_LEN];
    pathf(tp, "%s.target", p);
    TRY(get_object(c, ch, "target", p, true, &target));
    int32_t node;
    TRY(get_index(c, target, "node", tp, false, as->node_count, "nodes", &node));
    const char *path;
    TRY(get_string(c, target, "path", tp, true, &path));
    marey_track_path tpath;
    if (!strcmp(path, "translation"))
        tpath = MAREY_TRACK_TRANSLATION;
    else if (!strcmp(path, "rotation"))
        tpath = MAREY_TRACK_ROTATION;
    else if (!strcmp(path, "scale"))
        tpath = MAREY_TRACK_SCALE;
    else if (!strcmp(path, "weights"))
        tpath = MAREY_TRACK_WEIGHTS;
    else {
        char pp[PATH_MAX_LEN];
        pathf(pp, "%s.path", tp);
        return warn(c, MAREY_WARNING_UNSUPPORTED, pp,
                    "unsupported target path \"%s\"; channel ignored", path);
    }
    if (node < 0) {
        return warn(c, MAREY_WARNING_IGNORED, tp, "no target node; channel ignored");
    }
    if (tpath != MAREY_TRACK_WEIGHTS && as->nodes[node].skin >= 0 && as->nodes[node].mesh >= 0)
        TRY(warn(c, MAREY_WARNING_GENERAL, tp,
                 "node %d holds a skinned mesh, which its own transform does not move (glTF "
                 "2.0, skins): the channel moves its children only",
                 node));
    uint32_t dim = tpath == MAREY_TRACK_ROTATION ? 4 : 3;
    if (tpath == MAREY_TRACK_WEIGHTS) {
        int32_t mesh = as->nodes[node].mesh;
        if (mesh < 0)
            return fail(c, MAREY_ERROR_INVALID_DATA, tp,
                        "a weights channel on node %d, which has no mesh", node);
        dim = as->meshes[mesh].primitives[0].target_count;
        if (dim == 0)
            return fail(c, MAREY_ERROR_INVALID_DATA, tp,
                        "a weights channel on node %d, whose mesh %d has no morph targets", node,
                        mesh);
    }

    const mareyi_json *sj = mareyi_json_at(get(anim, "samplers"), si);
    char sp[PATH_MAX_LEN];
    pathf(sp, "%s.samplers[%d]", ap, si);
    TRY(expect_object(c, sj, sp));
    int32_t in, out;
    TRY(get_index(c, sj, "input", sp, true, c->accessor_count, "accessors", &in));
    TRY(get_index(c, sj, "output", sp, true, c->accessor_count, "accessors", &out));
    const char *interp_name;
    TRY(get_string(c, sj, "interpolation", sp, false, &interp_name));
    marey_interp interp = MAREY_INTERP_LINEAR;
    uint32_t per_key = 1;
    if (interp_name) {
        if (!strcmp(interp_name, "LINEAR"))
            interp = MAREY_INTERP_LINEAR;
        else if (!strcmp(interp_name, "STEP"))
            interp = MAREY_INTERP_STEP;
        else if (!strcmp(interp_name, "CUBICSPLINE")) {
            interp = MAREY_INTERP_HERMITE;
            per_key = 3;
        } else {
            char ip[PATH_MAX_LEN];
            pathf(ip, "%s.interpolation", sp);
            return fail(c, MAREY_ERROR_INVALID_DATA, ip, "unknown interpolation \"%s\"",
                        interp_name);
        }
    }
    char inp[PATH_MAX_LEN], outp[PATH_MAX_LEN];
    pathf(inp, "%s.input", sp);
    pathf(outp, "%s.output", sp);
    double keys = mareyi_json_number_value(get(mareyi_json_at(c->accessors, (size_t)in), "count"));
    if (keys > c->limits.max_keys)
        return fail(c, MAREY_ERROR_LIMIT, inp, "%.0f key frames, more than limits.max_keys (%u)",
                    keys, c->limits.max_keys);
    accessor ia, oa;
    float *times, *values;
    TRY(read_floats(c, in, inp, true, &ia, &times));
    if (strcmp(ia.type, "SCALAR") || ia.ctype != CT_FLOAT)
        return fail(c, MAREY_ERROR_INVALID_DATA, inp,
                    "accessor %d is %s %s; key times must be FLOAT SCALAR", in,
                    ctype_name(ia.ctype), ia.type);
    TRY(check_times(c, times, ia.count, inp));
    TRY(read_floats(c, out, outp, true, &oa, &values));
    if (tpath == MAREY_TRACK_ROTATION && oa.normalized && !strcmp(oa.type, "VEC4"))
        TRY(unit_rotation_keys(c, outp, oa.count, per_key, &values));
    const char *want = tpath == MAREY_TRACK_ROTATION ? "VEC4"
                       : tpath == MAREY_TRACK_WEIGHTS ? "SCALAR"
                                                      : "VEC3";
    TRY(expect_type(c, &oa, outp, want, NULL));
    uint64_t expect = (uint64_t)ia.count * per_key * dim;
    if ((uint64_t)oa.count * oa.comps != expect)
        return fail(c, MAREY_ERROR_INVALID_DATA, outp,
                    "accessor %d has %u elements; %u keys%s of %s need %llu", out, oa.count,
                    ia.count, per_key == 3 ? " (CUBICSPLINE: in-tangent, value, out-tangent)" : "",
                    tpath == MAREY_TRACK_WEIGHTS ? "weights" : want,
                    (unsigned long long)(expect / (tpath == MAREY_TRACK_WEIGHTS ? 1 : dim)));

    marey_curve *cv = &track->curve;
    track->joint = as->nodes[node].joint;
    track->path = tpath;
    cv->type = tpath == MAREY_TRACK_ROTATION ? MAREY_CURVE_QUAT : MAREY_CURVE_SCALAR;
    cv->dim = dim;
    cv->key_count = ia.count;
    cv->times = times;
    cv->interp = interp;
    cv->pre = cv->post = MAREY_EXTRAP_CONSTANT;
    if (per_key == 1) {
        cv->values = values;
    } else {
        /* CUBICSPLINE stores (in-tangent, value, out-tangent) per key; the tangents are
         * derivatives per second already, which is marey_curve's unit (the spec's
         * Hermite multiplies them by the key interval, as marey_curve_eval does). */
        float *v, *ti, *to;
        size_t n = (size_t)ia.count * dim;
        TRY(alloc_array(c, outp, n, sizeof(float), (void **)&v));
        TRY(alloc_array(c, outp, n, sizeof(float), (void **)&ti));
        TRY(alloc_array(c, outp, n, sizeof(float), (void **)&to));
        for (uint32_t key = 0; key < ia.count; key++) {
            const float *src = values + (size_t)key * 3 * dim;
            memcpy(ti + (size_t)key * dim, src, dim * sizeof(float));
            memcpy(v + (size_t)key * dim, src + dim, dim * sizeof(float));
            memcpy(to + (size_t)key * dim, src + 2 * dim, dim * sizeof(float));
        }
        cv->values = v;
        cv->in_tangents = ti;
        cv->out_tangents = to;
    }
    *used = true;
    return MAREY_OK;
}

static marey_result load_animation(ctx *c, const mareyi_json *aj, const char *p, uint32_t i, void *elem,
                                   void *user)
{
    marey_clip *clip = (marey_clip *)elem;
    TRY(get_name(c, aj, p, &clip->name));
    anim_ctx an = {aj, p, 0, clip};
    const mareyi_json *samplers;
    TRY(get_array(c, aj, "samplers", p, true, &samplers, &an.sampler_count));
    uint32_t channel_count;
    return load_objects(c, aj, p, "channels", true, sizeof *clip->tracks, (void **)&clip->tracks,
                        &channel_count, load_channel, &an);
}

/* ---- top level ------------------------------------------------------------------------------ */

/* The extensions marey honours: their data is read and used (docs/gltf.md lists them). */
static const char *const honoured_extensions[] = {
    "KHR_mesh_quantization", "KHR_materials_unlit", "KHR_materials_emissive_strength",
    "KHR_texture_transform",
#ifdef MAREY_HAVE_DRACO
    "KHR_draco_mesh_compression",
#endif
#ifdef MAREY_HAVE_WEBP
    "EXT_texture_webp",
#endif
};

static bool extension_supported(const char *name)
{
    if (!strcmp(name, "EXT_meshopt_compression")) return mareyi_meshopt_available();
    for (size_t k = 0; k < sizeof honoured_extensions / sizeof honoured_extensions[0]; k++)
        if (!strcmp(name, honoured_extensions[k])) return true;
    return false;
}

static bool extension_has_fallback(const char *name)
{
    for (size_t k = 0; k < sizeof alternative_source_extensions / sizeof(char *); k++)
        if (!strcmp(name, alternative_source_extensions[k])) return true;
    return false;
}

static marey_result check_asset_and_extensions(ctx *c)
{
    const mareyi_json *asset;
    TRY(get_object(c, c->root, "asset", "", true, &asset));
    const char *version, *min_version;
    TRY(get_string(c, asset, "version", "asset", true, &version));
    TRY(get_string(c, asset, "minVersion", "asset", false, &min_version));
    if (version[0] != '2' || (version[1] != '.' && version[1] != '\0'))
        return fail(c, MAREY_ERROR_UNSUPPORTED, "asset.version",
                    "glTF version \"%s\" is not supported (only 2.x)", version);
    if (min_version && strcmp(min_version, "2.0") != 0)
        return fail(c, MAREY_ERROR_UNSUPPORTED, "asset.minVersion",
                    "the file needs glTF %s, marey reads 2.0", min_version);
    /* A later 2.x without minVersion says a 2.0 reader may load it. */
    if (strcmp(version, "2.0") != 0)
        TRY(warn(c, MAREY_WARNING_GENERAL, "asset.version",
                 "glTF %s: marey reads 2.0 (what later versions add is not read)", version));
    static const char *const lists[2] = {"extensionsRequired", "extensionsUsed"};
    for (int l = 0; l < 2; l++) {
        const mareyi_json *arr;
        uint32_t n;
        TRY(get_array(c, c->root, lists[l], "", false, &arr, &n));
        for (uint32_t i = 0; i < n; i++) {
            char p[PATH_MAX_LEN];
            mareyi_json_path_index(p, sizeof p, lists[l], i);
            const char *name;
            TRY(get_string(c, mareyi_json_at(arr, (int)i), NULL, p, true, &name));
            if (l == 0 && !strcmp(name, "EXT_meshopt_compression")) c->meshopt_required = true;
            if (extension_supported(name)) continue;
            /* A texture extension's image has the core source as its fallback, even where
             * the file requires the extension: the asset loads, and a texture without an
             * image marey decodes is dropped with a warning of its own (load_texture). The
             * extension's warning comes from extensionsUsed, which lists every required
             * one. */
            if (l == 0 && extension_has_fallback(name)) continue;
            if (l == 0)
                return fail(c, MAREY_ERROR_UNSUPPORTED, p,
                            "the file requires extension %s, which marey does not support", name);
            if (extension_has_fallback(name))
                TRY(warn(c, MAREY_WARNING_UNSUPPORTED, p,
                         "extension %s is not supported: its images are not decoded, textures "
                         "use their core source (PNG or JPEG) where they have one and are "
                         "dropped otherwise",
                         name));
            else
                TRY(warn(c, MAREY_WARNING_UNSUPPORTED, p,
                         "extension %s is not supported; its data is ignored", name));
        }
    }
    return MAREY_OK;
}

static marey_result load_all(ctx *c)
{
    TRY(check_asset_and_extensions(c));
    const mareyi_json *textures;
    TRY(get_array(c, c->root, "textures", "", false, &textures, &c->texture_count));
    uint32_t accessor_count;
    TRY(get_array(c, c->root, "accessors", "", false, &c->accessors, &accessor_count));
    TRY(check_count(c, c->root, "accessors", "accessors", accessor_count));
    c->accessor_count = accessor_count;
    TRY(ALLOC(c, "accessors", accessor_count, c->accessor_cache));
    marey_asset *as = c->asset;
    /* The top-level arrays, in the order of their dependencies. */
#define TOP(key, array, count, fn)                                                             \
    LOAD_OBJECTS(c, c->root, "", (key), false, array, count, fn, NULL)
    TRY(TOP("buffers", c->buffers, c->buffer_count, load_buffer));
    TRY(TOP("bufferViews", c->views, c->view_count, load_view));
    TRY(TOP("images", as->images, as->image_count, load_image));
    c->image_count = as->image_count;
    TRY(TOP("samplers", as->samplers, as->sampler_count, load_sampler));
    c->sampler_count = as->sampler_count;
    TRY(TOP("textures", as->textures, as->texture_count, load_texture));
    TRY(TOP("materials", as->materials, as->material_count, load_material));
    TRY(TOP("meshes", as->meshes, as->mesh_count, load_mesh));
    TRY(TOP("cameras", as->cameras, as->camera_count, load_camera));
    TRY(load_nodes(c));
    TRY(load_skins(c));
    TRY(load_scenes(c));
    TRY(TOP("animations", as->clips, as->clip_count, load_animation));
#undef TOP
    return MAREY_OK;
}

static marey_result load_memory(const void *data, size_t size, const char *base_dir,
                                const char *name, const marey_load_options *options,
                                bool force_glb, marey_asset **out_asset, marey_error *error)
{
    if (error) {
        memset(error, 0, sizeof *error);
        error->byte_offset = UINT64_MAX;
    }
    if (!out_asset) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out_asset is NULL");
    *out_asset = NULL;
    if (!name) name = "<memory>";
    if (!data && size) {
        mareyi_error_where(error, name, "", 0, 0);
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "data is NULL");
    }
    marey_asset *asset = marey_asset_create(options);
    if (!asset) {
        mareyi_error_where(error, name, "", 0, 0);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory creating the asset");
    }
    ctx c;
    memset(&c, 0, sizeof c);
    c.asset = asset;
    c.arena = &asset->arena;
    c.error = error;
    c.name = name;
    c.json.file = name;
    c.json.error = error;
    c.base_dir = base_dir;
    c.allocator = &asset->arena.allocator;
    c.force_glb = force_glb;
    c.limits = marey_load_limits_resolve(options);

    const char *text = (const char *)data;
    size_t text_size = size;
    marey_result r = MAREY_OK;
    if (mareyi_glb_detect(data, size) || c.force_glb) {
        mareyi_glb glb;
        r = mareyi_glb_split(data, size, name, asset, &glb, error);
        if (r == MAREY_OK) {
            c.is_glb = true;
            c.glb_bin = glb.bin;
            c.glb_bin_size = glb.bin_size;
            text = (const char *)glb.json;
            text_size = glb.json_size;
            asset->format = MAREY_FORMAT_GLB;
        }
    } else {
        asset->format = MAREY_FORMAT_GLTF;
    }
    /* A UTF-8 byte order mark is allowed before the JSON (spec 3.2 says it MUST NOT be
     * there, but common exporters wrote one). */
    if (r == MAREY_OK && text_size >= 3 && (unsigned char)text[0] == 0xEF &&
        (unsigned char)text[1] == 0xBB && (unsigned char)text[2] == 0xBF) {
        text += 3;
        text_size -= 3;
    }
    mareyi_json *root = NULL;
    if (r == MAREY_OK) r = parse_json(&c, text ? text : "", text_size, &root);
    if (r == MAREY_OK) {
        c.root = root;
        r = load_all(&c);
    }
    mareyi_json_free(root);
    draco_end(&c);
    for (uint32_t i = 0; c.buffers && i < c.buffer_count; i++)
        marey_buffer_free(&c.buffers[i].owned);
    for (uint32_t i = 0; c.views && i < c.view_count; i++) marey_buffer_free(&c.views[i].decoded);
    if (r != MAREY_OK) {
        marey_asset_free(asset);
        return r;
    }
    *out_asset = asset;
    return MAREY_OK;
}

marey_result marey_gltf_load_memory(const void *data, size_t size, const char *base_dir,
                                    const char *name, const marey_load_options *options,
                                    marey_asset **out_asset, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    return load_memory(data, size, base_dir, name, options, false, out_asset, error);
}

static bool ends_with_glb(const char *path)
{
    size_t n = strlen(path);
    if (n < 4) return false;
    const char *e = path + n - 4;
    return e[0] == '.' && (e[1] | 32) == 'g' && (e[2] | 32) == 'l' && (e[3] | 32) == 'b';
}

marey_result marey_gltf_load_file(const char *path, const marey_load_options *options,
                                  marey_asset **out_asset, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (error) {
        memset(error, 0, sizeof *error);
        error->byte_offset = UINT64_MAX;
    }
    if (!out_asset) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out_asset is NULL");
    *out_asset = NULL;
    if (!path) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "path is NULL");
    size_t limit = options && options->memory_limit ? options->memory_limit : ((size_t)1 << 30);
    const marey_allocator *alloc = options ? &options->allocator : NULL;
    /* A file of `limit` bytes or more could not leave room for anything else. */
    marey_buffer file;
    marey_result r = mareyi_file_read(path, alloc, limit - 1, &file, error);
    if (r != MAREY_OK) return r;
    /* External buffers are relative to the file's directory ("/" for a file at the root,
     * "." for a bare name). */
    const char *slash = strrchr(path, '/');
    mareyi_strbuf dir;
    mareyi_strbuf_init(&dir, alloc);
    if (!slash)
        mareyi_strbuf_putc(&dir, '.');
    else if (slash == path)
        mareyi_strbuf_putc(&dir, '/');
    else
        mareyi_strbuf_append(&dir, path, (size_t)(slash - path));
    if (dir.failed) {
        mareyi_strbuf_free(&dir);
        marey_buffer_free(&file);
        mareyi_error_where(error, path, "", 0, 0);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    /* The file's bytes count against the limit while the asset is built. */
    marey_load_options opts = {0};
    if (options) opts = *options;
    opts.memory_limit = limit > file.capacity ? limit - file.capacity : 1;
    r = load_memory(file.data, file.size, dir.data, path, &opts, ends_with_glb(path), out_asset,
                    error);
    if (r == MAREY_OK) (*out_asset)->arena.limit = limit;
    mareyi_strbuf_free(&dir);
    marey_buffer_free(&file);
    return r;
}
