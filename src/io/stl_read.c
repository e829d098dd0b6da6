/* STL reading (binary and ASCII) into a one-node, one-mesh asset; see marey/stl.h. */
#include "marey/stl.h"
#include "services.h"

#include <ctype.h>
#include <math.h>
#include <stdlib.h> /* strtod */
#include <string.h>
#include <strings.h>

#define DEFAULT_MEMORY_LIMIT ((size_t)1 << 30)

typedef struct stl_reader {
    const char *name;
    marey_error *error;
    const char *p, *end; /* ASCII: the text still to read */
    uint32_t line;
    char *solid_name;    /* the first solid's name, in the asset's arena (ASCII) */
    uint32_t max_triangles; /* limits.max_stl_triangles */
} stl_reader;

static marey_result fail_line(stl_reader *s, marey_result r, const char *fmt, ...) MAREYI_PRINTF(3, 4);
static marey_result fail_line(stl_reader *s, marey_result r, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    mareyi_vfail(s->error, r, fmt, ap);
    va_end(ap);
    mareyi_error_where(s->error, s->name, NULL, s->line, 0);
    return r;
}

static void skip_blank(stl_reader *s)
{
    while (s->p < s->end && isspace((unsigned char)*s->p)) {
        if (*s->p == '\n') s->line++;
        s->p++;
    }
}

/* The next white-space separated word (not NUL-terminated): its start and length. */
static size_t next_word(stl_reader *s, const char **word)
{
    skip_blank(s);
    *word = s->p;
    while (s->p < s->end && !isspace((unsigned char)*s->p)) s->p++;
    return (size_t)(s->p - *word);
}

static bool word_is(const char *w, size_t n, const char *kw)
{
    return n == strlen(kw) && strncasecmp(w, kw, n) == 0;
}

static marey_result expect(stl_reader *s, const char *kw)
{
    const char *w;
    size_t n = next_word(s, &w);
    if (word_is(w, n, kw)) return MAREY_OK;
    if (n == 0) return fail_line(s, MAREY_ERROR_PARSE, "the file ends where '%s' was expected", kw);
    return fail_line(s, MAREY_ERROR_PARSE, "'%.*s' where '%s' was expected", (int)(n > 40 ? 40 : n), w, kw);
}

/* A finite number as a float. The word is copied so that strtod stops at its end. */
static marey_result number(stl_reader *s, const char *what, float *out)
{
    const char *w;
    size_t n = next_word(s, &w);
    char buf[64];
    if (n == 0) return fail_line(s, MAREY_ERROR_PARSE, "the file ends inside a %s", what);
    if (n >= sizeof buf) return fail_line(s, MAREY_ERROR_PARSE, "a %s number of %zu characters", what, n);
    memcpy(buf, w, n);
    buf[n] = '\0';
    char *e;
    double v = strtod(buf, &e);
    if (e != buf + n || !isfinite(v) || fabs(v) > 3.4e38)
        return fail_line(s, MAREY_ERROR_PARSE, "'%s' in a %s is not a finite number", buf, what);
    *out = (float)v;
    return MAREY_OK;
}

/* The rest of the line (a solid's name), trimmed; NULL when empty. */
static const char *rest_of_line(stl_reader *s, size_t *len)
{
    while (s->p < s->end && (*s->p == ' ' || *s->p == '\t')) s->p++;
    const char *a = s->p;
    while (s->p < s->end && *s->p != '\n' && *s->p != '\r') s->p++;
    const char *b = s->p;
    while (b > a && isspace((unsigned char)b[-1])) b--;
    *len = (size_t)(b - a);
    return *len ? a : NULL;
}

/* One pass over the ASCII text: counts the triangles (xyz NULL) or stores their corners
 * (9 floats each) and file normals (3 each). */
static marey_result ascii_pass(stl_reader *s, const char *text, size_t size, marey_arena *names,
                               float *xyz, float *fn, uint32_t *count)
{
    s->p = text, s->end = text + size, s->line = 1;
    uint32_t t = 0;
    marey_result r = expect(s, "solid");
    while (r == MAREY_OK) {
        size_t nl;
        const char *nm = rest_of_line(s, &nl);
        if (nm && names && !s->solid_name) {
            s->solid_name = (char *)marey_arena_alloc(names, nl + 1);
            if (!s->solid_name) return fail_line(s, mareyi_arena_failure(names), "out of memory");
            memcpy(s->solid_name, nm, nl);
        }
        for (;;) {
            const char *w;
            size_t n = next_word(s, &w);
            if (word_is(w, n, "endsolid")) {
                rest_of_line(s, &nl);
                break;
            }
            if (!word_is(w, n, "facet")) {
                if (n == 0) return fail_line(s, MAREY_ERROR_PARSE, "the file ends before 'endsolid'");
                return fail_line(s, MAREY_ERROR_PARSE, "'%.*s' where 'facet' or 'endsolid' was expected",
                                 (int)(n > 40 ? 40 : n), w);
            }
            if (t == UINT32_MAX / 3) return fail_line(s, MAREY_ERROR_LIMIT, "more than 2^32 / 3 triangles");
            if (t == s->max_triangles)
                return fail_line(s, MAREY_ERROR_LIMIT, "more than limits.max_stl_triangles (%u) triangles",
                                 s->max_triangles);
            float v[12];
            if ((r = expect(s, "normal")) != MAREY_OK) return r;
            for (int k = 0; k < 3; k++)
                if ((r = number(s, "facet normal", &v[9 + k])) != MAREY_OK) return r;
            if ((r = expect(s, "outer")) != MAREY_OK || (r = expect(s, "loop")) != MAREY_OK) return r;
            for (int c = 0; c < 3; c++) {
                const char *vw;
                size_t vn = next_word(s, &vw);
                if (!word_is(vw, vn, "vertex"))
                    return fail_line(s, MAREY_ERROR_PARSE, "a loop with %d vertices (a facet needs 3)", c);
                for (int k = 0; k < 3; k++)
                    if ((r = number(s, "vertex", &v[3 * c + k])) != MAREY_OK) return r;
            }
            const char *ew;
            size_t en = next_word(s, &ew);
            if (word_is(ew, en, "vertex"))
                return fail_line(s, MAREY_ERROR_PARSE, "a loop with more than 3 vertices (a facet needs 3)");
            if (!word_is(ew, en, "endloop"))
                return fail_line(s, MAREY_ERROR_PARSE, "'%.*s' where 'endloop' was expected",
                                 (int)(en > 40 ? 40 : en), ew);
            if ((r = expect(s, "endfacet")) != MAREY_OK) return r;
            if (xyz) {
                memcpy(xyz + 9 * (size_t)t, v, 9 * sizeof(float));
                memcpy(fn + 3 * (size_t)t, v + 9, 3 * sizeof(float));
            }
            t++;
        }
        skip_blank(s);
        if (s->p == s->end) break;
        r = expect(s, "solid"); /* another solid, or text after the last one */
    }
    *count = t;
    return r;
}

static float le_f32(const uint8_t *b)
{
    uint32_t u = (uint32_t)b[0] | (uint32_t)b[1] << 8 | (uint32_t)b[2] << 16 | (uint32_t)b[3] << 24;
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* The primitive's normals from the corners (see marey/stl.h); returns the degenerate
 * triangles' count. */
static uint32_t facet_normals(const float *xyz, const float *fn, uint32_t count, float *normals)
{
    uint32_t degenerate = 0;
    for (uint32_t t = 0; t < count; t++) {
        const float *a = xyz + 9 * (size_t)t, *b = a + 3, *c = a + 6;
        /* Differences in double: two finite floats of opposite sign near FLT_MAX differ
         * by more than FLT_MAX, which a float subtraction would round to infinity. */
        double u[3] = {(double)b[0] - a[0], (double)b[1] - a[1], (double)b[2] - a[2]};
        double v[3] = {(double)c[0] - a[0], (double)c[1] - a[1], (double)c[2] - a[2]};
        double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        double len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        /* Zero area in double precision from float corners: the cross product is exactly
         * zero or within rounding of it; 1e-30 only keeps the division finite. */
        if (!(len > 1e-30)) {
            degenerate++;
            for (int k = 0; k < 3; k++) n[k] = fn[3 * (size_t)t + k];
            len = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            if (!(len > 1e-30) || !isfinite(len)) n[0] = 0, n[1] = 0, n[2] = 1, len = 1;
        }
        for (int c3 = 0; c3 < 3; c3++)
            for (int k = 0; k < 3; k++) normals[9 * (size_t)t + 3 * c3 + k] = (float)(n[k] / len);
    }
    return degenerate;
}

marey_result marey_stl_load_memory(const void *data, size_t size, const char *name,
                                   const marey_load_options *options, marey_asset **out_asset,
                                   marey_stl_info *info, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (info) memset(info, 0, sizeof *info);
    if (!out_asset || (!data && size))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "marey_stl_load_memory: NULL data or out_asset");
    *out_asset = NULL;
    if (!name) name = "<memory>";
    stl_reader s;
    memset(&s, 0, sizeof s);
    s.name = name;
    s.error = error;
    s.max_triangles = marey_load_limits_resolve(options).max_stl_triangles;
    const uint8_t *bytes = (const uint8_t *)data;
    bool binary = false;
    uint32_t count = 0;
    if (size >= 84) {
        count = (uint32_t)bytes[80] | (uint32_t)bytes[81] << 8 | (uint32_t)bytes[82] << 16 |
                (uint32_t)bytes[83] << 24;
        binary = (uint64_t)size == 84 + 50 * (uint64_t)count;
    }
    if (!binary) {
        size_t i = 0;
        while (i < size && isspace(bytes[i])) i++;
        bool solid = size - i >= 5 && strncasecmp((const char *)bytes + i, "solid", 5) == 0;
        if (!solid) {
            mareyi_error_where(error, name, NULL, 0, 0);
            if (size < 84)
                return mareyi_fail(error, MAREY_ERROR_PARSE,
                                   "%zu bytes: too short for a binary STL (84-byte header) and not "
                                   "ASCII STL (no 'solid')", size);
            return mareyi_fail(error, MAREY_ERROR_PARSE,
                               "not an STL file: a binary STL of %u triangles has %llu bytes, this one "
                               "%zu, and it does not start with 'solid' (ASCII STL)",
                               count, (unsigned long long)(84 + 50 * (uint64_t)count), size);
        }
    }
    if (binary && count > s.max_triangles) {
        mareyi_error_where(error, name, NULL, 0, 0);
        if (error) error->byte_offset = 80;
        return mareyi_fail(error, MAREY_ERROR_LIMIT,
                           "the header counts %u triangles, more than limits.max_stl_triangles (%u)",
                           count, s.max_triangles);
    }
    marey_asset *A = marey_asset_create(options);
    if (!A) {
        mareyi_error_where(error, name, NULL, 0, 0);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    A->format = MAREY_FORMAT_STL;
    const marey_allocator *al = options ? &options->allocator : NULL;
    size_t limit = options && options->memory_limit ? options->memory_limit : DEFAULT_MEMORY_LIMIT;
    marey_arena scratch;
    marey_arena_init(&scratch, al, limit);
    marey_result r = MAREY_OK;
    float *xyz = NULL, *fn = NULL;
    if (!binary) {
        /* Count, then read: the arrays are sized once, never regrown. */
        r = ascii_pass(&s, (const char *)data, size, &A->arena, NULL, NULL, &count);
        if (r == MAREY_OK && count) {
            xyz = (float *)marey_arena_array(&scratch, (size_t)count * 9, sizeof(float));
            fn = (float *)marey_arena_array(&scratch, (size_t)count * 3, sizeof(float));
            if (!xyz || !fn) {
                mareyi_error_where(error, name, NULL, 0, 0);
                r = mareyi_fail(error, mareyi_arena_failure(&scratch), "%u triangles do not fit in memory", count);
            } else {
                r = ascii_pass(&s, (const char *)data, size, NULL, xyz, fn, &count);
            }
        }
    } else if (count) {
        xyz = (float *)marey_arena_array(&scratch, (size_t)count * 9, sizeof(float));
        fn = (float *)marey_arena_array(&scratch, (size_t)count * 3, sizeof(float));
        if (!xyz || !fn) {
            mareyi_error_where(error, name, NULL, 0, 84);
            r = mareyi_fail(error, mareyi_arena_failure(&scratch), "%u triangles do not fit in memory", count);
        }
        for (uint32_t t = 0; r == MAREY_OK && t < count; t++) {
            const uint8_t *rec = bytes + 84 + 50 * (size_t)t;
            for (int k = 0; k < 3; k++) fn[3 * (size_t)t + k] = le_f32(rec + 4 * k);
            for (int k = 0; k < 9; k++) {
                float v = le_f32(rec + 12 + 4 * k);
                if (!isfinite(v)) {
                    mareyi_fail(error, MAREY_ERROR_PARSE, "triangle %u: vertex %d has a non-finite coordinate",
                                t, k / 3);
                    mareyi_error_where(error, name, NULL, 0, 0);
                    if (error) error->byte_offset = (uint64_t)(84 + 50 * (size_t)t + 12 + 4 * (size_t)k);
                    r = MAREY_ERROR_PARSE;
                    break;
                }
                xyz[9 * (size_t)t + k] = v;
            }
            /* A non-finite file normal is only used for degenerate triangles, and then
             * replaced by +Z (facet_normals). */
        }
    }
    if (r == MAREY_OK) {
        A->nodes = (marey_node *)marey_arena_alloc(&A->arena, sizeof *A->nodes);
        if (!A->nodes) {
            mareyi_error_where(error, name, NULL, 0, 0);
            r = mareyi_fail(error, mareyi_arena_failure(&A->arena), "out of memory");
        }
    }
    uint32_t degenerate = 0;
    if (r == MAREY_OK) {
        A->node_count = 1;
        marey_node *node = &A->nodes[0];
        node->name = s.solid_name ? s.solid_name : mareyi_path_stem(&A->arena, name);
        if (!node->name) {
            mareyi_error_where(error, name, NULL, 0, 0);
            r = mareyi_fail(error, mareyi_arena_failure(&A->arena), "out of memory");
        }
        node->parent = -1;
        node->mesh = -1;
        node->skin = -1;
        node->camera = -1;
        node->in_scene = true;
        if (r == MAREY_OK && count) {
            A->meshes = (marey_mesh *)marey_arena_alloc(&A->arena, sizeof *A->meshes);
            marey_primitive *p = (marey_primitive *)marey_arena_alloc(&A->arena, sizeof *p);
            float *pos = (float *)marey_arena_array(&A->arena, (size_t)count * 9, sizeof(float));
            float *nor = (float *)marey_arena_array(&A->arena, (size_t)count * 9, sizeof(float));
            if (!A->meshes || !p || !pos || !nor) {
                mareyi_error_where(error, name, NULL, 0, 0);
                r = mareyi_fail(error, mareyi_arena_failure(&A->arena),
                                "%u triangles do not fit in the memory limit (%zu bytes)", count, limit);
            } else {
                memcpy(pos, xyz, sizeof(float) * 9 * (size_t)count);
                degenerate = facet_normals(xyz, fn, count, nor);
                p->mode = MAREY_PRIMITIVE_TRIANGLES;
                p->vertex_count = 3 * count;
                p->positions = pos;
                p->normals = nor;
                p->material = -1;
                A->mesh_count = 1;
                A->meshes[0].name = node->name;
                A->meshes[0].primitive_count = 1;
                A->meshes[0].primitives = p;
                node->mesh = 0;
            }
        }
    }
    if (r == MAREY_OK) {
        marey_transform rest = marey_transform_identity();
        r = marey_asset_build_skeleton(A, &rest, error);
        if (r) mareyi_error_where(error, name, NULL, 0, 0);
    }
    marey_arena_reset(&scratch);
    if (r != MAREY_OK) {
        marey_asset_free(A);
        return r;
    }
    if (info) {
        info->binary = binary;
        info->triangle_count = count;
        info->degenerate_count = degenerate;
    }
    *out_asset = A;
    return MAREY_OK;
}

marey_result marey_stl_load_file(const char *path, const marey_load_options *options,
                                 marey_asset **out_asset, marey_stl_info *info, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (info) memset(info, 0, sizeof *info);
    if (!path || !out_asset)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "marey_stl_load_file: NULL path or out_asset");
    *out_asset = NULL;
    size_t limit = options && options->memory_limit ? options->memory_limit : DEFAULT_MEMORY_LIMIT;
    marey_buffer bytes;
    marey_result r = mareyi_file_read(path, options ? &options->allocator : NULL, limit, &bytes, error);
    if (r) return r;
    r = marey_stl_load_memory(bytes.data, bytes.size, path, options, out_asset, info, error);
    marey_buffer_free(&bytes);
    return r;
}
