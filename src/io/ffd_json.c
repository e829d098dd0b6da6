/* The lattice file format (JSON, see deform.h): load with errors that name the JSON path,
 * and save with round-trip float precision. */
#include "marey/formats.h"
#include "deform_internal.h"
#include "services.h"

#include <stdio.h>
#include <string.h>

static marey_result jfail(const mareyi_json_ctx *c, marey_result r, const char *path,
                          const char *fmt, const char *detail)
{
    return mareyi_json_fail(c, r, path, fmt, detail ? detail : "");
}

static marey_result get_vec3(const mareyi_json_ctx *c, const mareyi_json *a, const char *path,
                             marey_vec3 *out)
{
    float v[3];
    marey_result r = mareyi_json_floats(c, a, NULL, path, true, v, 3);
    if (r) return r;
    *out = marey_vec3_make(v[0], v[1], v[2]);
    return MAREY_OK;
}

static marey_result get_uint3(const mareyi_json_ctx *c, const mareyi_json *a, const char *path,
                              uint32_t lo, uint32_t hi, uint32_t out[3])
{
    if (!mareyi_json_is_array(a) || mareyi_json_size(a) != 3)
        return jfail(c, MAREY_ERROR_INVALID_DATA, path, "expected an array of 3 integers%s", NULL);
    for (int i = 0; i < 3; i++) {
        char p[MAREY_ERROR_PATH_MAX];
        int64_t v = 0;
        mareyi_json_path_index(p, sizeof p, path, (size_t)i);
        marey_result r = mareyi_json_int(c, mareyi_json_at(a, i), NULL, p, true, lo, hi, &v);
        if (r) return r;
        out[i] = (uint32_t)v;
    }
    return MAREY_OK;
}

marey_result marey_lattice_load_memory(const char *text, size_t size, const char *file_name,
                                     marey_arena *arena, marey_lattice *out, marey_error *error)
{
    mareyi_json_ctx c = {file_name, error};
    if (!text || !arena || !out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "text, arena or out is NULL");
    /* The JSON tree comes from the arena's allocator and counts against what the arena
     * may still take. */
    mareyi_json_options jo = {.file = file_name, .allocator = &arena->allocator};
    if (arena->limit) jo.memory_limit = arena->used < arena->limit ? arena->limit - arena->used : 1;
    mareyi_json *root = NULL;
    marey_result r = mareyi_json_parse(text, size, &jo, &root, error);
    if (r) return r;
    marey_lattice lat;
    memset(&lat, 0, sizeof lat);
    const mareyi_json *f;
    if (!mareyi_json_is_object(root)) {
        r = jfail(&c, MAREY_ERROR_INVALID_DATA, "", "the top level must be an object%s", NULL);
        goto done;
    }
    f = mareyi_json_get(root, "format");
    if (!mareyi_json_is_string(f) || strcmp(f->string, "marey-lattice") != 0) {
        r = jfail(&c, MAREY_ERROR_INVALID_DATA, "format", "expected \"marey-lattice\"%s", NULL);
        goto done;
    }
    f = mareyi_json_get(root, "version");
    if (!mareyi_json_is_number(f) || f->number != 1.0) {
        r = jfail(&c, MAREY_ERROR_UNSUPPORTED, "version", "only version 1 is supported%s", NULL);
        goto done;
    }
    f = mareyi_json_get(root, "basis");
    if (f) {
        if (mareyi_json_is_string(f) && strcmp(f->string, "bernstein") == 0) lat.basis = MAREY_LATTICE_BERNSTEIN;
        else if (mareyi_json_is_string(f) && strcmp(f->string, "bspline") == 0) lat.basis = MAREY_LATTICE_BSPLINE;
        else {
            r = jfail(&c, MAREY_ERROR_INVALID_DATA, "basis", "expected \"bernstein\" or \"bspline\"%s", NULL);
            goto done;
        }
    }
    f = mareyi_json_get(root, "outside");
    if (f) {
        if (mareyi_json_is_string(f) && strcmp(f->string, "keep") == 0) lat.outside = MAREY_LATTICE_OUTSIDE_KEEP;
        else if (mareyi_json_is_string(f) && strcmp(f->string, "extrapolate") == 0)
            lat.outside = MAREY_LATTICE_OUTSIDE_EXTRAPOLATE;
        else {
            r = jfail(&c, MAREY_ERROR_INVALID_DATA, "outside", "expected \"keep\" or \"extrapolate\"%s", NULL);
            goto done;
        }
    }
    f = mareyi_json_get(root, "degree");
    if (f && (r = get_uint3(&c, f, "degree", 1, MAREY_LATTICE_MAX_POINTS - 1, lat.degree)) != MAREY_OK) goto done;
    f = mareyi_json_get(root, "origin");
    if (!f) {
        r = jfail(&c, MAREY_ERROR_INVALID_DATA, "origin", "missing%s", NULL);
        goto done;
    }
    if ((r = get_vec3(&c, f, "origin", &lat.origin)) != MAREY_OK) goto done;
    f = mareyi_json_get(root, "axes");
    if (!mareyi_json_is_array(f) || mareyi_json_size(f) != 3) {
        r = jfail(&c, MAREY_ERROR_INVALID_DATA, "axes", "expected an array of 3 vectors%s", NULL);
        goto done;
    }
    for (int a = 0; a < 3; a++) {
        char p[MAREY_ERROR_PATH_MAX];
        mareyi_json_path_index(p, sizeof p, "axes", (size_t)a);
        if ((r = get_vec3(&c, mareyi_json_at(f, a), p, &lat.axes[a])) != MAREY_OK) goto done;
    }
    f = mareyi_json_get(root, "divisions");
    uint32_t div[3];
    if (!f) {
        r = jfail(&c, MAREY_ERROR_INVALID_DATA, "divisions", "missing%s", NULL);
        goto done;
    }
    if ((r = get_uint3(&c, f, "divisions", 1, MAREY_LATTICE_MAX_POINTS - 1, div)) != MAREY_OK) goto done;
    for (int a = 0; a < 3; a++) lat.points[a] = div[a] + 1;
    size_t n = marey_lattice_point_count(&lat);
    f = mareyi_json_get(root, "points");
    if (!mareyi_json_is_array(f) || (size_t)mareyi_json_size(f) != n) {
        char msg[96];
        snprintf(msg, sizeof msg, " (divisions give %zu)", n);
        r = jfail(&c, MAREY_ERROR_INVALID_DATA, "points", "expected an array of (l+1)(m+1)(n+1) points%s", msg);
        goto done;
    }
    lat.control = marey_arena_array(arena, n, sizeof *lat.control);
    if (!lat.control) {
        r = jfail(&c, MAREY_ERROR_OUT_OF_MEMORY, "points", "out of memory for the control points%s", NULL);
        goto done;
    }
    {
        size_t i = 0;
        const mareyi_json *e;
        MAREYI_JSON_FOR_EACH(e, f)
        {
            char p[MAREY_ERROR_PATH_MAX];
            mareyi_json_path_index(p, sizeof p, "points", i);
            if ((r = get_vec3(&c, e, p, &lat.control[i])) != MAREY_OK) goto done;
            i++;
        }
    }
    if ((r = marey_lattice_validate(&lat, error)) != MAREY_OK) {
        /* Every other field was checked above: what is left is the axes. */
        const char *where = "axes";
        static const char *const axis_paths[3] = {"axes[0]", "axes[1]", "axes[2]"};
        for (int a = 0; a < 3; a++)
            if (lat.axes[a].x == 0.0f && lat.axes[a].y == 0.0f && lat.axes[a].z == 0.0f) {
                where = axis_paths[a];
                break;
            }
        mareyi_error_where(error, file_name ? file_name : "", where, 0, 0);
        goto done;
    }
    *out = lat;
done:
    mareyi_json_free(root);
    return r;
}

marey_result marey_lattice_load_file(const char *path, marey_arena *arena, marey_lattice *out, marey_error *error)
{
    if (!path) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "path is NULL");
    if (!arena) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "arena is NULL");
    /* The text is read with the arena's allocator and bounded by what it may still take. */
    size_t limit = arena->limit ? (arena->used < arena->limit ? arena->limit - arena->used : 1) : 0;
    marey_buffer text;
    marey_result r = mareyi_file_read(path, &arena->allocator, limit, &text, error);
    if (r) return r;
    r = marey_lattice_load_memory((const char *)text.data, text.size, path, arena, out, error);
    marey_buffer_free(&text);
    return r;
}

/* Appends to buf like snprintf, tracking the length needed. */
typedef struct wbuf {
    char *buf;
    size_t size, len;
} wbuf;

static void wput(wbuf *w, const char *fmt, ...) MAREYI_PRINTF(2, 3);
static void wput(wbuf *w, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    size_t room = w->len < w->size ? w->size - w->len : 0;
    int n = vsnprintf(room ? w->buf + w->len : NULL, room, fmt, ap);
    va_end(ap);
    if (n > 0) w->len += (size_t)n;
}

static void wvec(wbuf *w, marey_vec3 v) { wput(w, "[%.9g, %.9g, %.9g]", (double)v.x, (double)v.y, (double)v.z); }

size_t marey_lattice_write_json(const marey_lattice *lat, char *buf, size_t size)
{
    wbuf w = {buf, buf ? size : 0, 0};
    if (w.size) buf[0] = '\0';
    if (!lat) return 0;
    wput(&w, "{\n  \"format\": \"marey-lattice\",\n  \"version\": 1,\n  \"basis\": \"%s\",\n",
         lat->basis == MAREY_LATTICE_BSPLINE ? "bspline" : "bernstein");
    if (lat->basis == MAREY_LATTICE_BSPLINE)
        wput(&w, "  \"degree\": [%u, %u, %u],\n", marey_lattice_axis_degree(lat, 0),
             marey_lattice_axis_degree(lat, 1), marey_lattice_axis_degree(lat, 2));
    wput(&w, "  \"outside\": \"%s\",\n  \"origin\": ",
         lat->outside == MAREY_LATTICE_OUTSIDE_EXTRAPOLATE ? "extrapolate" : "keep");
    wvec(&w, lat->origin);
    wput(&w, ",\n  \"axes\": [");
    for (int a = 0; a < 3; a++) {
        wvec(&w, lat->axes[a]);
        wput(&w, a < 2 ? ", " : "],\n");
    }
    wput(&w, "  \"divisions\": [%u, %u, %u],\n  \"points\": [", lat->points[0] ? lat->points[0] - 1 : 0,
         lat->points[1] ? lat->points[1] - 1 : 0, lat->points[2] ? lat->points[2] - 1 : 0);
    size_t n = marey_lattice_point_count(lat);
    for (size_t i = 0; lat->control && i < n; i++) {
        wput(&w, "%s", i ? ",\n    " : "\n    ");
        wvec(&w, lat->control[i]);
    }
    wput(&w, "\n  ]\n}\n");
    return w.len;
}

marey_result marey_lattice_write_file(const marey_lattice *lat, const char *path,
                                     const marey_lattice_write_options *options,
                                     marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    marey_result r = marey_lattice_validate(lat, error);
    if (r != MAREY_OK) return r;
    if (!path) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "path is NULL");
    marey_lattice_write_options o = {0};
    if (options) o = *options;
    if (o.warning_count) *o.warning_count = 0;
    /* The text is built in memory first (one allocation of the exact size), then written
     * atomically: a failure leaves no file, not a truncated one. */
    size_t len = marey_lattice_write_json(lat, NULL, 0);
    mareyi_strbuf b;
    mareyi_strbuf_init(&b, &o.allocator);
    if (!mareyi_strbuf_reserve(&b, len)) {
        mareyi_strbuf_free(&b);
        mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory for %zu bytes of text", len + 1);
        mareyi_error_where(error, path, "", 0, 0);
        return MAREY_ERROR_OUT_OF_MEMORY;
    }
    b.size = marey_lattice_write_json(lat, b.data, b.capacity);
    r = mareyi_file_write_atomic(path, &o.allocator, b.data, b.size, error);
    mareyi_strbuf_free(&b);
    return r;
}
