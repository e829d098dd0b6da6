/* Wavefront OBJ reader: see marey/obj.h for what is read, the vertex order and the
 * materials.
 *
 * Two passes over the text: the first counts v, vt, vn lines, faces and corners so that
 * every array is allocated once at its exact size (and the memory limit is checked before
 * anything large is parsed, and positive indices, which may point forward, can be checked
 * at once); the second parses. Triangulation and the vertex layout come last, when every
 * position is known. Material libraries (mtllib) are read when met; the usemtl names are
 * matched with their definitions at the end, so a usemtl may come before its mtllib. */
#include "marey/obj.h"
#include "services.h"

#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEFAULT_MEMORY_LIMIT ((size_t)1 << 30)
#define NONE UINT32_MAX

/* ---- logical lines ------------------------------------------------------------------------ */

typedef struct obj_lines {
    const char *data;
    size_t size, pos;
    uint32_t next_line; /* number of the next physical line */
    char *buf;          /* the current logical line, NUL-terminated */
    size_t cap;
    size_t limit;
    const marey_allocator *al;
    bool oom; /* the allocator failed (rather than the limit refusing a longer line) */
} obj_lines;

static bool lines_reserve(obj_lines *r, size_t need)
{
    if (need <= r->cap) return true;
    if (need > r->limit) return false;
    size_t cap = r->cap ? r->cap : 256;
    while (cap < need) cap = cap > r->limit / 2 ? r->limit : cap * 2;
    char *b = (char *)marey_realloc(r->al, r->buf, r->cap, cap);
    if (!b) {
        r->oom = true;
        return false;
    }
    r->buf = b;
    r->cap = cap;
    return true;
}

/* The next logical line: physical lines joined where one ends with a backslash (the
 * backslash becomes a space), the line ends (LF or CRLF) and comments removed.
 * Returns 1 with *line = the number of its first physical line, 0 at the end, -1 when
 * the line does not fit the memory limit, -2 on a NUL byte. */
static int lines_next(obj_lines *r, uint32_t *line)
{
    if (r->pos >= r->size) return 0;
    *line = r->next_line;
    size_t n = 0;
    for (;;) {
        const char *s = r->data + r->pos;
        size_t left = r->size - r->pos;
        const char *nl = (const char *)memchr(s, '\n', left);
        size_t len = nl ? (size_t)(nl - s) : left;
        r->pos += nl ? len + 1 : len;
        r->next_line++;
        if (memchr(s, '\0', len)) return -2;
        if (len && s[len - 1] == '\r') len--;
        /* A comment ends at the end of its physical line: a backslash inside one does not
         * continue it. */
        const char *hash = (const char *)memchr(s, '#', len);
        if (hash) len = (size_t)(hash - s);
        bool more = !hash && len && s[len - 1] == '\\';
        if (!lines_reserve(r, n + len + 1)) return -1;
        memcpy(r->buf + n, s, len);
        n += len;
        if (more) r->buf[n - 1] = ' ';
        if (!more || r->pos >= r->size) break;
    }
    r->buf[n] = '\0';
    return 1;
}

static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/* Splits the line in place into at most max tokens; returns the number found (which
 * may exceed max: the rest are counted, not stored). */
static size_t tokenize(char *s, char **tok, size_t max)
{
    size_t n = 0;
    for (;;) {
        while (is_space(*s)) s++;
        if (!*s) return n;
        if (n < max) tok[n] = s;
        n++;
        while (*s && !is_space(*s)) s++;
        if (*s) *s++ = '\0';
    }
}

/* ---- the parser state ------------------------------------------------------------------ */

/* A material of a .mtl file, as read. */
typedef struct obj_mtl {
    char *name;
    float kd[3];
    float alpha;
    bool has_d;      /* `d` given: it wins over `Tr` */
    char *map_uri;   /* map_Kd as written, or NULL */
    char *map_path;  /* map_Kd resolved against the .mtl's directory */
    const char *file; /* the .mtl file, for warnings */
    uint32_t line;    /* of map_Kd */
} obj_mtl;

typedef struct obj_parser {
    const char *name;
    marey_error *error;
    marey_asset *asset;
    marey_arena scratch;
    obj_lines lines;
    uint32_t line;
    /* counts from the first pass (totals) and of the second so far */
    size_t nv, nvt, nvn, nf, ncorner;
    uint32_t max_v, max_f; /* limits.max_obj_vertices, max_obj_faces */
    size_t iv, ivt, ivn, jf, jc;
    float *v, *vt, *vn;
    uint32_t *cv, *ct, *cn; /* per corner, NONE when absent */
    uint32_t *face_start;   /* nf + 1 */
    char *object_name;
    /* Materials: the base directory for mtllib (NULL when loaded from memory), the usemtl
     * names met (a face keeps the index of the one in effect, or -1), the definitions
     * read from the mtllib files. All in the scratch arena. */
    const char *base_dir;
    int32_t cur_name;
    int32_t *face_name; /* nf */
    char **names;
    uint32_t name_count, name_cap;
    uint32_t *name_slots; /* open addressing over names (index + 1), name_slot_cap slots */
    uint32_t name_slot_cap;
    obj_mtl *mtls;
    uint32_t mtl_count, mtl_cap;
    int32_t *name_material; /* per usemtl name: index into asset materials, or -1 */
    bool warned_w, warned_lines, warned_mtl_memory;
    bool warn_failed; /* a warning could not be stored: fail with OUT_OF_MEMORY */
    /* unknown statements already reported (first few distinct keywords) */
    char unknown[16][16];
    int unknown_count;
} obj_parser;

static marey_result failf(obj_parser *p, marey_result code, const char *fmt, ...) MAREYI_PRINTF(3, 4);
static marey_result failf(obj_parser *p, marey_result code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    mareyi_vfail(p->error, code, fmt, ap);
    va_end(ap);
    mareyi_error_where(p->error, p->name, NULL, p->line, 0);
    return code;
}

/* A warning at the current line. A warning that cannot be kept (out of memory) makes
 * the load fail: the caller is never left without a warning it should have had. */
static bool warnf(obj_parser *p, const char *fmt, ...) MAREYI_PRINTF(2, 3);
static bool warnf(obj_parser *p, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (marey_asset_warn_at(p->asset, MAREY_WARNING_IGNORED, NULL, p->line, "%s", msg)) return true;
    p->warn_failed = true;
    return false;
}

/* An arena allocation failed: the memory limit, or the allocator. */
static marey_result arena_fail(obj_parser *p, const marey_arena *ar)
{
    marey_result r = mareyi_arena_failure(ar);
    return failf(p, r, r == MAREY_ERROR_LIMIT ? "over the memory limit (%zu bytes)" : "out of memory",
                 ar->limit);
}

static marey_result lines_fail(obj_parser *p, int code)
{
    if (code == -2) return failf(p, MAREY_ERROR_PARSE, "NUL byte in the text (not an OBJ file?)");
    if (p->lines.oom) return failf(p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    return failf(p, MAREY_ERROR_LIMIT, "line longer than the memory limit allows (%zu bytes)",
                 p->lines.limit);
}

static bool parse_float(const char *s, float *out)
{
    char *end = NULL;
    errno = 0;
    double d = strtod(s, &end);
    if (end == s || *end || !isfinite(d) || fabs(d) > (double)FLT_MAX) return false;
    *out = (float)d;
    return true;
}

static marey_result parse_floats(obj_parser *p, const char *what, char **tok, size_t n,
                                 float *out)
{
    for (size_t i = 0; i < n; i++)
        if (!parse_float(tok[i], &out[i]))
            return failf(p, MAREY_ERROR_PARSE, "bad number '%.40s' in %s", tok[i], what);
    return MAREY_OK;
}

/* ---- pass 1: counts ------------------------------------------------------------------------ */

static marey_result count_pass(obj_parser *p)
{
    char *tok[2];
    int got;
    while ((got = lines_next(&p->lines, &p->line)) == 1) {
        size_t n = tokenize(p->lines.buf, tok, 1);
        if (!n) continue;
        const char *k = tok[0];
        if (!strcmp(k, "v")) {
            if (++p->nv > p->max_v)
                return failf(p, MAREY_ERROR_LIMIT, "more than limits.max_obj_vertices (%u) vertices",
                             p->max_v);
        } else if (!strcmp(k, "vt")) p->nvt++;
        else if (!strcmp(k, "vn")) p->nvn++;
        else if (!strcmp(k, "f")) {
            if (++p->nf > p->max_f)
                return failf(p, MAREY_ERROR_LIMIT, "more than limits.max_obj_faces (%u) faces",
                             p->max_f);
            p->ncorner += n - 1;
        }
    }
    if (got < 0) return lines_fail(p, got);
    p->line = 0;
    if (p->nv > UINT32_MAX - 1 || p->nvt > UINT32_MAX - 1 || p->nvn > UINT32_MAX - 1 ||
        p->nf > UINT32_MAX - 1 || p->ncorner > UINT32_MAX - 1)
        return failf(p, MAREY_ERROR_LIMIT, "more than 2^32 - 1 vertices, faces or face corners");
    return MAREY_OK;
}

/* ---- pass 2: statements ------------------------------------------------------------------- */

/* Parses one index of a corner ("12", "-3") into a 0-based index of a list with `total`
 * elements of which `so_far` are read. */
static marey_result parse_index(obj_parser *p, const char *s, size_t len, size_t total,
                                size_t so_far, const char *what, const char *plural,
                                uint32_t *out)
{
    size_t i = 0;
    bool neg = false;
    if (i < len && (s[i] == '-' || s[i] == '+')) neg = s[i++] == '-';
    if (i == len) return failf(p, MAREY_ERROR_PARSE, "bad %s index '%.*s'", what, (int)len, s);
    uint64_t v = 0;
    for (; i < len; i++) {
        if (s[i] < '0' || s[i] > '9')
            return failf(p, MAREY_ERROR_PARSE, "bad %s index '%.*s'", what,
                         (int)(len > 40 ? 40 : len), s);
        if (v < ((uint64_t)1 << 40)) v = v * 10 + (uint64_t)(s[i] - '0');
    }
    if (v == 0)
        return failf(p, MAREY_ERROR_INVALID_DATA, "%s index 0 (OBJ indices start at 1)", what);
    if (neg) {
        if (v > so_far)
            return failf(p, MAREY_ERROR_INVALID_DATA,
                         "%s index -%llu out of range (%zu %s so far)", what,
                         (unsigned long long)v, so_far, plural);
        *out = (uint32_t)(so_far - v);
    } else {
        if (v > total)
            return failf(p, MAREY_ERROR_INVALID_DATA, "%s index %llu out of range (%zu %s)", what,
                         (unsigned long long)v, total, plural);
        *out = (uint32_t)(v - 1);
    }
    return MAREY_OK;
}

static marey_result parse_face(obj_parser *p, char *rest)
{
    size_t start = p->jc;
    for (;;) {
        while (is_space(*rest)) rest++;
        if (!*rest) break;
        char *c = rest;
        while (*rest && !is_space(*rest)) rest++;
        size_t len = (size_t)(rest - c);
        /* split on '/' into at most three parts */
        const char *part[3] = {c, NULL, NULL};
        size_t plen[3] = {len, 0, 0};
        int parts = 1;
        for (size_t i = 0; i < len; i++) {
            if (c[i] != '/') continue;
            if (parts == 3)
                return failf(p, MAREY_ERROR_PARSE, "bad face corner '%.*s' (v, v/vt, v//vn or v/vt/vn)",
                             (int)(len > 40 ? 40 : len), c);
            plen[parts - 1] = (size_t)(c + i - part[parts - 1]);
            part[parts] = c + i + 1;
            plen[parts] = (size_t)(c + len - part[parts]);
            parts++;
        }
        bool bad = plen[0] == 0 || (parts == 2 && plen[1] == 0) || (parts == 3 && plen[2] == 0);
        if (bad)
            return failf(p, MAREY_ERROR_PARSE, "bad face corner '%.*s' (v, v/vt, v//vn or v/vt/vn)",
                         (int)(len > 40 ? 40 : len), c);
        if (p->jc >= p->ncorner) /* cannot happen: pass 1 counted the same tokens */
            return failf(p, MAREY_ERROR_PARSE, "internal: more corners than counted");
        uint32_t iv = NONE, it = NONE, in = NONE;
        marey_result r = parse_index(p, part[0], plen[0], p->nv, p->iv, "face", "vertices", &iv);
        if (!r && parts >= 2 && plen[1])
            r = parse_index(p, part[1], plen[1], p->nvt, p->ivt, "texture coordinate",
                            "texture coordinates", &it);
        if (!r && parts == 3)
            r = parse_index(p, part[2], plen[2], p->nvn, p->ivn, "normal", "normals", &in);
        if (r) return r;
        p->cv[p->jc] = iv;
        p->ct[p->jc] = it;
        p->cn[p->jc] = in;
        p->jc++;
    }
    size_t corners = p->jc - start;
    if (corners < 3)
        return failf(p, MAREY_ERROR_INVALID_DATA, "face with %zu corner%s (at least 3 needed)",
                     corners, corners == 1 ? "" : "s");
    p->face_name[p->jf] = p->cur_name;
    p->face_start[++p->jf] = (uint32_t)p->jc;
    return MAREY_OK;
}

static void warn_unknown(obj_parser *p, const char *k)
{
    for (int i = 0; i < p->unknown_count; i++)
        if (!strncmp(p->unknown[i], k, sizeof p->unknown[i] - 1)) return;
    if (p->unknown_count == 16) return;
    snprintf(p->unknown[p->unknown_count++], sizeof p->unknown[0], "%s", k);
    warnf(p, "unknown statement '%.15s' ignored (and any later ones)", k);
}

/* ---- materials (.mtl) -------------------------------------------------------------------- */

/* Room for one more element in a scratch-arena array (grown by doubling; the old block
 * stays in the arena until the load ends). */
static bool grow(marey_arena *ar, void **arr, uint32_t *cap, uint32_t count, size_t elem)
{
    if (count < *cap) return true;
    if (*cap > UINT32_MAX / 4) return false;
    uint32_t ncap = *cap ? *cap * 2 : 8;
    void *n = marey_arena_array(ar, ncap, elem);
    if (!n) return false;
    if (count) memcpy(n, *arr, (size_t)count * elem);
    *arr = n;
    *cap = ncap;
    return true;
}

static char *trim(char *s)
{
    while (is_space(*s)) s++;
    size_t n = strlen(s);
    while (n && is_space(s[n - 1])) s[--n] = '\0';
    return s;
}

/* dir + name ("" dir: name alone). In the scratch arena. */
static char *join_path(obj_parser *p, const char *dir, const char *name)
{
    size_t a = strlen(dir), b = strlen(name);
    char *s = (char *)marey_arena_alloc(&p->scratch, a + b + 2);
    if (!s) return NULL;
    memcpy(s, dir, a);
    size_t o = a;
    if (a && dir[a - 1] != '/') s[o++] = '/';
    memcpy(s + o, name, b + 1);
    return s;
}

/* The directory part of a path, with its slash ("" when none). */
static char *dir_of(marey_arena *ar, const char *path)
{
    const char *slash = strrchr(path, '/');
    size_t n = slash ? (size_t)(slash - path) + 1 : 0;
    char *s = (char *)marey_arena_alloc(ar, n + 1);
    if (s) memcpy(s, path, n);
    return s;
}

static uint64_t str_hash(const char *s)
{
    uint64_t h = 0xcbf29ce484222325ull; /* FNV-1a */
    for (; *s; s++) h = (h ^ (unsigned char)*s) * 0x100000001b3ull;
    return h;
}

/* The slot of `key` in a table of `cap` slots (a power of two) holding indices + 1 into
 * keys: its own, or the empty one where it would go. */
static uint32_t slot_of(const uint32_t *slots, uint32_t cap, char *const *keys, const char *key)
{
    uint32_t h = (uint32_t)(str_hash(key) & (cap - 1));
    while (slots[h] && strcmp(keys[slots[h] - 1], key)) h = (h + 1) & (cap - 1);
    return h;
}

/* A table over keys[0..count), or NULL out of memory. *cap_out: its size. */
static uint32_t *name_table(marey_arena *ar, char *const *keys, uint32_t count, uint32_t *cap_out)
{
    uint32_t cap = 16;
    while (cap < 2 * (uint64_t)count + 2) {
        if (cap >= (uint32_t)1 << 30) return NULL;
        cap *= 2;
    }
    uint32_t *slots = (uint32_t *)marey_arena_array(ar, cap, sizeof *slots);
    if (!slots) return NULL;
    for (uint32_t i = 0; i < count; i++) {
        uint32_t h = slot_of(slots, cap, keys, keys[i]);
        if (!slots[h]) slots[h] = i + 1; /* the first of equal keys wins */
    }
    *cap_out = cap;
    return slots;
}

/* The index of a usemtl name, added when new; -2 out of memory. */
static int32_t usemtl_index(obj_parser *p, const char *name)
{
    if (p->name_slots) {
        uint32_t h = slot_of(p->name_slots, p->name_slot_cap, p->names, name);
        if (p->name_slots[h]) return (int32_t)(p->name_slots[h] - 1);
    }
    if (p->name_count >= INT32_MAX - 1 ||
        !grow(&p->scratch, (void **)&p->names, &p->name_cap, p->name_count, sizeof *p->names))
        return -2;
    char *copy = marey_arena_strdup(&p->scratch, name);
    if (!copy) return -2;
    p->names[p->name_count++] = copy;
    /* Rebuilt at twice the size when half full (the old table stays in the arena). */
    if (!p->name_slots || 2 * (uint64_t)p->name_count > p->name_slot_cap) {
        p->name_slots = name_table(&p->scratch, p->names, p->name_count, &p->name_slot_cap);
        if (!p->name_slots) return -2;
    } else {
        p->name_slots[slot_of(p->name_slots, p->name_slot_cap, p->names, copy)] = p->name_count;
    }
    return (int32_t)(p->name_count - 1);
}

/* A map_Kd line after the keyword: options (-o u v w, -s u v w, -clamp on, -bm 1, ...)
 * come first, each with its values; the rest of the line is the file name, which may hold
 * spaces. */
static char *map_file_name(char *s)
{
    for (;;) {
        s = trim(s);
        if (*s != '-') return s;
        while (*s && !is_space(*s)) s++;
        /* the option's values: numbers, on/off, or one word for -type/-imfchan */
        for (;;) {
            char *t = s;
            while (is_space(*t)) t++;
            char *e = t;
            while (*e && !is_space(*e)) e++;
            if (e == t) return e;
            char save = *e;
            *e = '\0';
            char *end = NULL;
            (void)strtod(t, &end);
            bool value = (end && *end == '\0') || !strcmp(t, "on") || !strcmp(t, "off") ||
                         (strlen(t) == 1 && strchr("rgbmlz", t[0]));
            *e = save;
            /* a lone last word is the file name, even if it reads as a value */
            char *after = e;
            while (is_space(*after)) after++;
            if (!value || !*after) break;
            s = e;
        }
    }
}

/* Reads one .mtl file: newmtl, Kd, d, Tr, map_Kd; everything else is ignored. A bad
 * statement is a warning that names the .mtl file and line, and is skipped. */
static marey_result read_mtl(obj_parser *p, const char *path, const marey_buffer *text)
{
    obj_lines ml;
    memset(&ml, 0, sizeof ml);
    ml.data = (const char *)text->data;
    ml.size = text->size;
    ml.next_line = 1;
    ml.limit = p->lines.limit;
    ml.al = p->lines.al;
    const char *dir = dir_of(&p->scratch, path);
    const char *file = marey_arena_strdup(&p->scratch, path);
    marey_result r = MAREY_OK;
    if (!dir || !file) r = arena_fail(p, &p->scratch);
    obj_mtl *cur = NULL;
    uint32_t line = 0;
    int got = 0;
    char *tok[5];
    while (!r && (got = lines_next(&ml, &line)) == 1) {
        char *s = ml.buf;
        while (is_space(*s)) s++;
        if (!*s) continue;
        char *k = s;
        while (*s && !is_space(*s)) s++;
        if (*s) *s++ = '\0';
        if (!strcmp(k, "newmtl")) {
            s = trim(s);
            if (!grow(&p->scratch, (void **)&p->mtls, &p->mtl_cap, p->mtl_count, sizeof *p->mtls) ||
                !(s = marey_arena_strdup(&p->scratch, s))) {
                r = arena_fail(p, &p->scratch);
                break;
            }
            cur = &p->mtls[p->mtl_count++];
            memset(cur, 0, sizeof *cur);
            cur->name = s;
            cur->kd[0] = cur->kd[1] = cur->kd[2] = 1.0f;
            cur->alpha = 1.0f;
            cur->file = file;
            continue;
        }
        bool kd = !strcmp(k, "Kd"), d = !strcmp(k, "d"), tr = !strcmp(k, "Tr");
        bool map = !strcmp(k, "map_Kd");
        if (!kd && !d && !tr && !map) continue;
        if (!cur) {
            if (!marey_asset_warn_at(p->asset, MAREY_WARNING_IGNORED, file, line,
                                     "%s before any newmtl: ignored", k))
                p->warn_failed = true;
            continue;
        }
        if (map) {
            char *name = map_file_name(s);
            if (!*name) continue;
            /* Exporters on Windows write backslashes; a path that leaves the .mtl's
             * directory is read as it stands (the user's own files). */
            for (char *c = name; *c; c++)
                if (*c == '\\') *c = '/';
            cur->map_uri = marey_arena_strdup(&p->scratch, name);
            cur->map_path = name[0] == '/' ? cur->map_uri : join_path(p, dir, name);
            cur->line = line;
            if (!cur->map_uri || !cur->map_path) r = arena_fail(p, &p->scratch);
            continue;
        }
        size_t n = tokenize(s, tok, 4);
        float val[3] = {0, 0, 0};
        bool ok = n >= 1 && n <= (kd ? 3u : 1u) && (kd || n == 1);
        for (size_t i = 0; ok && i < n; i++) ok = parse_float(tok[i], &val[i]);
        if (!ok) {
            if (!marey_asset_warn_at(p->asset, MAREY_WARNING_IGNORED, file, line,
                                     "bad %s in material '%s': ignored (Kd takes r [g b], d and "
                                     "Tr one value)",
                                     k, cur->name))
                p->warn_failed = true;
            continue;
        }
        if (kd) {
            if (n == 1) val[1] = val[2] = val[0];
            memcpy(cur->kd, val, sizeof cur->kd);
        } else if (d) {
            cur->alpha = val[0];
            cur->has_d = true;
        } else if (!cur->has_d) {
            cur->alpha = 1.0f - val[0];
        }
    }
    if (!r && got < 0) {
        if (got == -2 || !ml.oom) {
            if (!marey_asset_warn_at(p->asset, MAREY_WARNING_IGNORED, file, line,
                                     "%s: the rest of the file is not read", got == -2
                                         ? "NUL byte (not a .mtl file?)" : "line too long"))
                p->warn_failed = true;
        } else {
            r = failf(p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        }
    }
    marey_free(ml.al, ml.buf, ml.cap);
    return r;
}

/* mtllib FILE...: the files, relative to the OBJ's directory. A file that cannot be read
 * is a warning (its materials are left out). The whole rest of the line is tried first
 * as one name, since names may hold spaces; then each word. */
static marey_result parse_mtllib(obj_parser *p, char *rest)
{
    rest = trim(rest);
    if (!*rest) return MAREY_OK;
    if (!p->base_dir) {
        if (!p->warned_mtl_memory) {
            p->warned_mtl_memory = true;
            warnf(p, "mtllib %.200s not read: the OBJ was read from memory, with no directory "
                     "to find it in (and any later ones)", rest);
        }
        return MAREY_OK;
    }
    char *names[16];
    size_t count = 0;
    char whole[1024];
    snprintf(whole, sizeof whole, "%s", rest);
    for (int attempt = 0; attempt < 2; attempt++) {
        if (attempt == 0) {
            names[0] = whole;
            count = 1;
        } else {
            if (!strpbrk(rest, " \t")) break;
            count = tokenize(rest, names, 16);
            if (count > 16) count = 16;
        }
        bool all_read = true;
        for (size_t i = 0; i < count; i++) {
            char *path = names[i][0] == '/' ? names[i] : join_path(p, p->base_dir, names[i]);
            if (!path) return arena_fail(p, &p->scratch);
            marey_buffer text;
            marey_error e;
            memset(&e, 0, sizeof e);
            marey_result r = mareyi_file_read(path, p->lines.al, p->lines.limit, &text, &e);
            if (r == MAREY_ERROR_OUT_OF_MEMORY) return failf(p, r, "out of memory");
            if (r) {
                /* a whole-line name that is not a file: try the words */
                if (attempt == 0 && strpbrk(rest, " \t")) {
                    all_read = false;
                    break;
                }
                warnf(p, "mtllib %.200s: cannot read %.300s (%.200s); its materials are left out",
                      names[i], path, e.message);
                continue;
            }
            r = read_mtl(p, path, &text);
            marey_buffer_free(&text);
            if (r) return r;
        }
        if (all_read) break;
    }
    return MAREY_OK;
}

/* The sniffed type of an image's bytes, else the name's extension, else NULL. */
static const char *image_mime(const uint8_t *d, size_t n, const char *name)
{
    if (n >= 8 && !memcmp(d, "\x89PNG\r\n\x1a\n", 8)) return "image/png";
    if (n >= 3 && d[0] == 0xff && d[1] == 0xd8 && d[2] == 0xff) return "image/jpeg";
    const char *dot = strrchr(name, '.');
    if (dot && (!strcmp(dot, ".png") || !strcmp(dot, ".PNG"))) return "image/png";
    if (dot && (!strcmp(dot, ".jpg") || !strcmp(dot, ".jpeg") || !strcmp(dot, ".JPG") ||
                !strcmp(dot, ".JPEG")))
        return "image/jpeg";
    return NULL;
}

/* The asset's materials, textures and images from the .mtl definitions (a map_Kd file
 * that cannot be read is a warning: that material keeps its colour, without texture),
 * and each usemtl name matched with its material (an unknown one is a warning; its faces
 * get no material). */
static marey_result build_materials(obj_parser *p)
{
    marey_asset *A = p->asset;
    marey_arena *ar = &A->arena;
    p->name_material = (int32_t *)marey_arena_array(&p->scratch, p->name_count + 1, sizeof(int32_t));
    /* The materials by name (the first definition of a name wins). */
    char **mtl_names = (char **)marey_arena_array(&p->scratch, p->mtl_count + 1, sizeof(char *));
    if (!p->name_material || !mtl_names) return arena_fail(p, &p->scratch);
    for (uint32_t m = 0; m < p->mtl_count; m++) mtl_names[m] = p->mtls[m].name;
    uint32_t mcap = 0;
    uint32_t *mslots = name_table(&p->scratch, mtl_names, p->mtl_count, &mcap);
    if (!mslots) return arena_fail(p, &p->scratch);
    uint32_t unknown = 0;
    for (uint32_t i = 0; i < p->name_count; i++) {
        uint32_t h = slot_of(mslots, mcap, mtl_names, p->names[i]);
        p->name_material[i] = mslots[h] ? (int32_t)(mslots[h] - 1) : -1;
        /* One warning per unknown name, for the first 16. */
        if (p->name_material[i] < 0 && unknown++ < 16 &&
            !marey_asset_warn_at(A, MAREY_WARNING_IGNORED, NULL, 0,
                                 "usemtl %.200s: no such material in the mtllib files; its faces "
                                 "have no material",
                                 p->names[i]))
            return failf(p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    if (unknown > 16 &&
        !marey_asset_warn_at(A, MAREY_WARNING_IGNORED, NULL, 0,
                             "%u more usemtl names with no such material", unknown - 16))
        return failf(p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    if (!p->mtl_count) return MAREY_OK;
    uint32_t maps = 0;
    for (uint32_t m = 0; m < p->mtl_count; m++) maps += p->mtls[m].map_path != NULL;
    A->materials = (marey_material *)marey_arena_array(ar, p->mtl_count, sizeof *A->materials);
    if (!A->materials) return arena_fail(p, ar);
    if (maps) {
        A->images = (marey_image *)marey_arena_array(ar, maps, sizeof *A->images);
        A->textures = (marey_texture *)marey_arena_array(ar, maps, sizeof *A->textures);
        if (!A->images || !A->textures) return arena_fail(p, ar);
    }
    A->material_count = p->mtl_count;
    marey_texture_ref none;
    memset(&none, 0, sizeof none);
    none.texture = -1;
    none.scale = 1.0f;
    none.uv_scale[0] = none.uv_scale[1] = 1.0f;
    for (uint32_t m = 0; m < p->mtl_count; m++) {
        const obj_mtl *o = &p->mtls[m];
        marey_material *mt = &A->materials[m];
        memset(mt, 0, sizeof *mt);
        mt->name = marey_arena_strdup(ar, o->name);
        if (!mt->name) return arena_fail(p, ar);
        memcpy(mt->base_color, o->kd, sizeof o->kd);
        mt->base_color[3] = o->alpha < 0 ? 0 : o->alpha > 1 ? 1 : o->alpha;
        mt->base_color_texture = mt->metallic_roughness_texture = mt->normal_texture = none;
        mt->occlusion_texture = mt->emissive_texture = none;
        /* A diffuse surface: MTL's Kd/d model has no metal. */
        mt->metallic = 0.0f;
        mt->roughness = 1.0f;
        mt->emissive_strength = 1.0f;
        mt->alpha_cutoff = 0.5f;
        mt->alpha_mode = mt->base_color[3] < 1.0f ? MAREY_ALPHA_BLEND : MAREY_ALPHA_OPAQUE;
        if (!o->map_path) continue;
        /* One image and texture per file, shared by the materials that name it. */
        int32_t tex = -1;
        for (uint32_t q = 0; q < m && tex < 0; q++)
            if (p->mtls[q].map_path && !strcmp(p->mtls[q].map_path, o->map_path))
                tex = A->materials[q].base_color_texture.texture;
        if (tex < 0) {
            marey_buffer bytes;
            marey_error e;
            memset(&e, 0, sizeof e);
            marey_result r = mareyi_file_read(o->map_path, p->lines.al, p->lines.limit, &bytes, &e);
            if (r == MAREY_ERROR_OUT_OF_MEMORY) return failf(p, r, "out of memory");
            if (r) {
                if (!marey_asset_warn_at(A, MAREY_WARNING_IGNORED, o->file, o->line,
                                         "map_Kd %.200s of material '%.100s': cannot read %.300s "
                                         "(%.200s); the material has no texture",
                                         o->map_uri, o->name, o->map_path, e.message))
                    return failf(p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
                continue;
            }
            size_t size = bytes.size;
            uint8_t *data = size ? (uint8_t *)marey_arena_alloc(ar, size) : NULL;
            if (size && data) memcpy(data, bytes.data, size);
            marey_buffer_free(&bytes);
            if (!size) {
                if (!marey_asset_warn_at(A, MAREY_WARNING_IGNORED, o->file, o->line,
                                         "map_Kd %.200s of material '%.100s' is empty; the "
                                         "material has no texture",
                                         o->map_uri, o->name))
                    return failf(p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
                continue;
            }
            if (!data) return arena_fail(p, ar);
            marey_image *im = &A->images[A->image_count];
            memset(im, 0, sizeof *im);
            im->uri = marey_arena_strdup(ar, o->map_uri);
            const char *mime = image_mime(data, size, o->map_uri);
            im->mime_type = mime ? marey_arena_strdup(ar, mime) : NULL;
            if (!im->uri || (mime && !im->mime_type)) return arena_fail(p, ar);
            im->data = data;
            im->size = size;
            marey_texture *t = &A->textures[A->texture_count];
            t->name = NULL;
            t->source = (int32_t)A->image_count++;
            t->sampler = -1;
            tex = (int32_t)A->texture_count++;
        }
        mt->base_color_texture.texture = tex;
    }
    return MAREY_OK;
}

static marey_result parse_pass(obj_parser *p)
{
    p->lines.pos = 0;
    p->lines.next_line = 1;
    char *tok[9];
    int got;
    while ((got = lines_next(&p->lines, &p->line)) == 1) {
        char *s = p->lines.buf;
        while (is_space(*s)) s++;
        if (!*s) continue;
        char *k = s;
        while (*s && !is_space(*s)) s++;
        if (*s) *s++ = '\0';
        marey_result r = MAREY_OK;
        if (!strcmp(k, "v")) {
            size_t n = tokenize(s, tok, 8);
            if (n < 3) return failf(p, MAREY_ERROR_PARSE, "v needs 3 coordinates, found %zu", n);
            if (n > 7)
                return failf(p, MAREY_ERROR_PARSE,
                             "v has %zu values (x y z, then at most w and r g b)", n);
            float val[7];
            if ((r = parse_floats(p, "v", tok, n, val))) return r;
            memcpy(p->v + 3 * p->iv++, val, 3 * sizeof(float));
            if ((n == 4 || n == 7) && val[3] != 1.0f && !p->warned_w) {
                p->warned_w = true;
                warnf(p, "v with w = %g: the weight is ignored (and any later ones)", val[3]);
            }
        } else if (!strcmp(k, "vt")) {
            size_t n = tokenize(s, tok, 8);
            if (n < 1 || n > 3)
                return failf(p, MAREY_ERROR_PARSE, "vt needs 1 to 3 values, found %zu", n);
            float val[3] = {0, 0, 0};
            if ((r = parse_floats(p, "vt", tok, n, val))) return r;
            /* OBJ's v runs up from the bottom of the image, glTF's (marey's) down from
             * the top. */
            val[1] = 1.0f - val[1];
            memcpy(p->vt + 2 * p->ivt++, val, 2 * sizeof(float));
        } else if (!strcmp(k, "vn")) {
            size_t n = tokenize(s, tok, 8);
            if (n != 3) return failf(p, MAREY_ERROR_PARSE, "vn needs 3 values, found %zu", n);
            float val[3];
            if ((r = parse_floats(p, "vn", tok, n, val))) return r;
            memcpy(p->vn + 3 * p->ivn++, val, 3 * sizeof(float));
        } else if (!strcmp(k, "f")) {
            if ((r = parse_face(p, s))) return r;
        } else if (!strcmp(k, "o")) {
            while (is_space(*s)) s++;
            size_t n = strlen(s);
            while (n && is_space(s[n - 1])) s[--n] = '\0';
            if (!p->object_name && n) {
                p->object_name = marey_arena_strdup(&p->asset->arena, s);
                if (!p->object_name) return failf(p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
            }
        } else if (!strcmp(k, "usemtl")) {
            s = trim(s);
            int32_t idx = *s ? usemtl_index(p, s) : -1;
            if (idx == -2) return arena_fail(p, &p->scratch);
            p->cur_name = idx;
        } else if (!strcmp(k, "mtllib")) {
            if ((r = parse_mtllib(p, s))) return r;
        } else if (!strcmp(k, "g") || !strcmp(k, "s")) {
            /* accepted: groups and smoothing groups do not split the mesh */
        } else if (!strcmp(k, "l") || !strcmp(k, "p")) {
            if (!p->warned_lines) {
                p->warned_lines = true;
                warnf(p, "'%s' (lines and points) ignored (and any later ones)", k);
            }
        } else {
            warn_unknown(p, k);
        }
    }
    if (got < 0) return lines_fail(p, got);
    p->line = 0;
    return MAREY_OK;
}

/* ---- triangulation ----------------------------------------------------------------------- */

typedef struct tri_scratch {
    double *x, *y;
    uint32_t *prev, *next;
    uint8_t *reflex;
} tri_scratch;

static double cross2(const double *x, const double *y, uint32_t a, uint32_t b, uint32_t c)
{
    return (x[b] - x[a]) * (y[c] - y[b]) - (y[b] - y[a]) * (x[c] - x[b]);
}

/* Inside or on the boundary of the counter-clockwise triangle abc. */
static bool in_triangle(const double *x, const double *y, uint32_t a, uint32_t b, uint32_t c,
                        uint32_t q)
{
    return cross2(x, y, a, b, q) >= 0 && cross2(x, y, b, c, q) >= 0 && cross2(x, y, c, a, q) >= 0;
}

/* Writes n − 2 triangles of local corner indices (0..n−1) into out. */
static void triangulate(const float *pos, const uint32_t *cv, uint32_t n, tri_scratch *s,
                        uint32_t *out)
{
    size_t o = 0;
    if (n > 3 && n <= MAREY_OBJ_MAX_EAR_CLIP) {
        /* Newell's normal: twice the vector area, robust for non-planar polygons. */
        double N[3] = {0, 0, 0}, c[3] = {0, 0, 0};
        for (uint32_t i = 0; i < n; i++) {
            const float *a = pos + 3 * (size_t)cv[i], *b = pos + 3 * (size_t)cv[(i + 1) % n];
            N[0] += ((double)a[1] - b[1]) * ((double)a[2] + b[2]);
            N[1] += ((double)a[2] - b[2]) * ((double)a[0] + b[0]);
            N[2] += ((double)a[0] - b[0]) * ((double)a[1] + b[1]);
            for (int k = 0; k < 3; k++) c[k] += a[k];
        }
        double len = sqrt(N[0] * N[0] + N[1] * N[1] + N[2] * N[2]);
        if (len > 0 && isfinite(len)) {
            for (int k = 0; k < 3; k++) N[k] /= len, c[k] /= n;
            /* u ⟂ N from the world axis least aligned with N, v = N × u, so (u, v, N) is
             * right-handed and the polygon winds counter-clockwise in (u, v). */
            double ax[3] = {0, 0, 0};
            int m = fabs(N[0]) <= fabs(N[1]) ? (fabs(N[0]) <= fabs(N[2]) ? 0 : 2)
                                             : (fabs(N[1]) <= fabs(N[2]) ? 1 : 2);
            ax[m] = 1;
            double d = ax[0] * N[0] + ax[1] * N[1] + ax[2] * N[2];
            double u[3] = {ax[0] - d * N[0], ax[1] - d * N[1], ax[2] - d * N[2]};
            double ul = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
            for (int k = 0; k < 3; k++) u[k] /= ul;
            double v[3] = {N[1] * u[2] - N[2] * u[1], N[2] * u[0] - N[0] * u[2],
                           N[0] * u[1] - N[1] * u[0]};
            for (uint32_t i = 0; i < n; i++) {
                const float *a = pos + 3 * (size_t)cv[i];
                double q[3] = {a[0] - c[0], a[1] - c[1], a[2] - c[2]};
                s->x[i] = q[0] * u[0] + q[1] * u[1] + q[2] * u[2];
                s->y[i] = q[0] * v[0] + q[1] * v[1] + q[2] * v[2];
                s->prev[i] = (i + n - 1) % n;
                s->next[i] = (i + 1) % n;
            }
            bool convex = true;
            for (uint32_t i = 0; i < n; i++) {
                s->reflex[i] = cross2(s->x, s->y, s->prev[i], i, s->next[i]) < 0;
                if (s->reflex[i]) convex = false;
            }
            if (!convex) {
                uint32_t left = n, i = 0, tries = 0;
                while (left > 3 && tries < left) {
                    uint32_t a = s->prev[i], b = i, cc = s->next[i];
                    bool ear = cross2(s->x, s->y, a, b, cc) > 0;
                    /* Only reflex corners can lie inside an ear of a simple polygon. */
                    for (uint32_t q = s->next[cc]; ear && q != a; q = s->next[q])
                        if (s->reflex[q] && in_triangle(s->x, s->y, a, b, cc, q) &&
                            !(s->x[q] == s->x[a] && s->y[q] == s->y[a]) &&
                            !(s->x[q] == s->x[cc] && s->y[q] == s->y[cc]))
                            ear = false;
                    if (!ear) {
                        i = cc;
                        tries++;
                        continue;
                    }
                    out[o++] = a, out[o++] = b, out[o++] = cc;
                    s->next[a] = cc;
                    s->prev[cc] = a;
                    left--;
                    s->reflex[a] = cross2(s->x, s->y, s->prev[a], a, s->next[a]) < 0;
                    s->reflex[cc] = cross2(s->x, s->y, s->prev[cc], cc, s->next[cc]) < 0;
                    i = cc;
                    tries = 0;
                }
                /* The last triangle, or a fan over what ear clipping could not finish
                 * (a self-intersecting outline). */
                uint32_t f0 = i;
                for (uint32_t k = s->next[f0]; s->next[k] != f0; k = s->next[k])
                    out[o++] = f0, out[o++] = k, out[o++] = s->next[k];
                return;
            }
        }
    }
    for (uint32_t k = 1; k + 1 < n; k++) out[o++] = 0, out[o++] = k, out[o++] = k + 1;
}

/* ---- vertex layout ----------------------------------------------------------------------- */

static uint64_t hash3(uint32_t a, uint32_t b, uint32_t c)
{
    uint64_t h = (uint64_t)a * 0x9E3779B97F4A7C15ull;
    h ^= ((uint64_t)b + 0x632BE59BD9B4E019ull) * 0xC2B2AE3D27D4EB4Full;
    h ^= ((uint64_t)c + 0x165667B19E3779F9ull) * 0x85EBCA77C2B2AE63ull;
    return h ^ (h >> 29);
}

/* The whole mesh before a split by material (in the scratch arena). */
typedef struct obj_whole {
    uint32_t V;
    const float *P, *T, *N;
    const uint32_t *pidx, *idx;
} obj_whole;

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : x > y;
}

/* One primitive per material group: the faces of the group in file order, the vertices
 * they use in increasing order of their index in the whole mesh. position_index covers
 * the primitives' vertices one after the other. */
static marey_result split_materials(obj_parser *p, marey_mesh *mesh, marey_primitive *prims,
                                    uint32_t ngroups, const int32_t *gmat,
                                    const uint32_t *face_group, const uint32_t *face_tri,
                                    const obj_whole *w, marey_obj_info *info)
{
    marey_arena *ar = &p->asset->arena, *sc = &p->scratch;
    size_t nf = p->nf;
    /* Faces ordered by group (a stable counting sort). */
    uint32_t *start = (uint32_t *)marey_arena_array(sc, (size_t)ngroups + 1, sizeof *start);
    uint32_t *order = (uint32_t *)marey_arena_array(sc, nf, sizeof *order);
    uint32_t *stamp = (uint32_t *)marey_arena_array(sc, w->V, sizeof *stamp);
    uint32_t *remap = (uint32_t *)marey_arena_array(sc, w->V, sizeof *remap);
    uint32_t *list = (uint32_t *)marey_arena_array(sc, w->V, sizeof *list);
    uint32_t *count = (uint32_t *)marey_arena_array(sc, ngroups, sizeof *count);
    if (!start || !order || !stamp || !remap || !list || !count) return arena_fail(p, sc);
    for (size_t f = 0; f < nf; f++) start[face_group[f] + 1]++;
    for (uint32_t g = 0; g < ngroups; g++) start[g + 1] += start[g];
    {
        uint32_t *fill = (uint32_t *)marey_arena_array(sc, ngroups, sizeof *fill);
        if (!fill) return arena_fail(p, sc);
        for (size_t f = 0; f < nf; f++) order[start[face_group[f]] + fill[face_group[f]]++] = (uint32_t)f;
    }
    /* Vertex counts per group (stamps g + 1), then the layout (stamps ngroups + g + 1). */
    size_t total = 0;
    for (uint32_t g = 0; g < ngroups; g++) {
        for (uint32_t q = start[g]; q < start[g + 1]; q++)
            for (uint32_t k = face_tri[order[q]]; k < face_tri[order[q] + 1]; k++)
                if (stamp[w->idx[k]] != g + 1) stamp[w->idx[k]] = g + 1, count[g]++;
        total += count[g];
    }
    uint32_t *pidx = (uint32_t *)marey_arena_array(ar, total ? total : 1, sizeof *pidx);
    if (!pidx) return arena_fail(p, ar);
    size_t base = 0;
    for (uint32_t g = 0; g < ngroups; g++) {
        uint32_t n = 0;
        size_t nidx = 0;
        for (uint32_t q = start[g]; q < start[g + 1]; q++) {
            nidx += face_tri[order[q] + 1] - face_tri[order[q]];
            for (uint32_t k = face_tri[order[q]]; k < face_tri[order[q] + 1]; k++) {
                uint32_t v = w->idx[k];
                if (stamp[v] != ngroups + g + 1) stamp[v] = ngroups + g + 1, list[n++] = v;
            }
        }
        qsort(list, n, sizeof *list, cmp_u32);
        marey_primitive *pr = &prims[g];
        memset(pr, 0, sizeof *pr);
        pr->mode = MAREY_PRIMITIVE_TRIANGLES;
        pr->vertex_count = n;
        pr->material = gmat[g];
        pr->index_count = (uint32_t)nidx;
        pr->positions = (float *)marey_arena_array(ar, (size_t)n * 3, sizeof(float));
        pr->texcoords = w->T ? (float *)marey_arena_array(ar, (size_t)n * 2, sizeof(float)) : NULL;
        pr->normals = w->N ? (float *)marey_arena_array(ar, (size_t)n * 3, sizeof(float)) : NULL;
        pr->indices = (uint32_t *)marey_arena_array(ar, nidx, sizeof(uint32_t));
        if (!pr->positions || (w->T && !pr->texcoords) || (w->N && !pr->normals) || !pr->indices)
            return arena_fail(p, ar);
        for (uint32_t i = 0; i < n; i++) {
            uint32_t v = list[i];
            remap[v] = i;
            pidx[base + i] = w->pidx[v];
            memcpy(pr->positions + 3 * (size_t)i, w->P + 3 * (size_t)v, 3 * sizeof(float));
            if (w->T) memcpy(pr->texcoords + 2 * (size_t)i, w->T + 2 * (size_t)v, 2 * sizeof(float));
            if (w->N) memcpy(pr->normals + 3 * (size_t)i, w->N + 3 * (size_t)v, 3 * sizeof(float));
        }
        size_t o = 0;
        for (uint32_t q = start[g]; q < start[g + 1]; q++)
            for (uint32_t k = face_tri[order[q]]; k < face_tri[order[q] + 1]; k++)
                pr->indices[o++] = remap[w->idx[k]];
        base += n;
    }
    mesh->primitive_count = ngroups;
    mesh->primitives = prims;
    if (info) info->position_index = pidx;
    return MAREY_OK;
}

static marey_result build(obj_parser *p, marey_obj_info *info)
{
    marey_asset *A = p->asset;
    marey_arena *ar = &A->arena, *sc = &p->scratch;
    size_t nc = p->ncorner, nv = p->nv;
    /* Attributes every corner has; those only some corners have are dropped. */
    size_t with_t = 0, with_n = 0;
    for (size_t i = 0; i < nc; i++) with_t += p->ct[i] != NONE, with_n += p->cn[i] != NONE;
    bool tex = nc && with_t == nc, nrm = nc && with_n == nc;
    if (with_t && !tex &&
        !marey_asset_warn_at(A, MAREY_WARNING_IGNORED, NULL, 0,
                             "texture coordinates on only %zu of %zu face corners: dropped", with_t,
                             nc))
        return failf(p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    if (with_n && !nrm &&
        !marey_asset_warn_at(A, MAREY_WARNING_IGNORED, NULL, 0,
                             "normals on only %zu of %zu face corners: dropped", with_n, nc))
        return failf(p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    for (size_t i = 0; i < nc; i++) {
        if (!tex) p->ct[i] = NONE;
        if (!nrm) p->cn[i] = NONE;
    }
    bool direct = true;
    for (size_t i = 0; i < nc && direct; i++)
        direct = (!tex || p->ct[i] == p->cv[i]) && (!nrm || p->cn[i] == p->cv[i]);

    uint32_t *vert = (uint32_t *)marey_arena_array(sc, nc ? nc : 1, sizeof *vert);
    uint32_t *first_t = (uint32_t *)marey_arena_array(sc, nv ? nv : 1, sizeof *first_t);
    uint32_t *first_n = (uint32_t *)marey_arena_array(sc, nv ? nv : 1, sizeof *first_n);
    if (!vert || !first_t || !first_n) return arena_fail(p, sc);
    for (size_t i = 0; i < nv; i++) first_t[i] = first_n[i] = NONE;
    size_t extra = 0;
    uint32_t *ex_v = NULL, *ex_t = NULL, *ex_n = NULL;
    if (direct) {
        for (size_t i = 0; i < nc; i++) vert[i] = p->cv[i];
    } else {
        size_t cap = 16;
        while (cap < 2 * nc) cap *= 2;
        uint32_t *table = (uint32_t *)marey_arena_array(sc, cap, sizeof *table); /* id + 1 */
        ex_v = (uint32_t *)marey_arena_array(sc, nc, sizeof *ex_v);
        ex_t = (uint32_t *)marey_arena_array(sc, nc, sizeof *ex_t);
        ex_n = (uint32_t *)marey_arena_array(sc, nc, sizeof *ex_n);
        if (!table || !ex_v || !ex_t || !ex_n) return arena_fail(p, sc);
        bool *used = (bool *)marey_arena_array(sc, nv, sizeof *used);
        if (!used) return arena_fail(p, sc);
        for (size_t i = 0; i < nc; i++) {
            uint32_t v = p->cv[i], t = p->ct[i], n = p->cn[i];
            if (!used[v]) {
                used[v] = true;
                first_t[v] = t;
                first_n[v] = n;
                vert[i] = v;
                continue;
            }
            if (first_t[v] == t && first_n[v] == n) {
                vert[i] = v;
                continue;
            }
            size_t h = (size_t)(hash3(v, t, n) & (cap - 1));
            for (;;) {
                uint32_t e = table[h];
                if (!e) {
                    ex_v[extra] = v, ex_t[extra] = t, ex_n[extra] = n;
                    table[h] = (uint32_t)(extra + 1);
                    vert[i] = (uint32_t)(nv + extra++);
                    break;
                }
                if (ex_v[e - 1] == v && ex_t[e - 1] == t && ex_n[e - 1] == n) {
                    vert[i] = (uint32_t)(nv + e - 1);
                    break;
                }
                h = (h + 1) & (cap - 1);
            }
        }
    }
    if (nv + extra > UINT32_MAX - 1)
        return failf(p, MAREY_ERROR_LIMIT, "more than 2^32 - 1 vertices after splitting");
    uint32_t V = (uint32_t)(nv + extra);

    /* Triangles: n − 2 per polygon. */
    size_t tri = 0, maxn = 3, maxclip = 3;
    for (size_t f = 0; f < p->nf; f++) {
        size_t n = p->face_start[f + 1] - p->face_start[f];
        tri += n - 2;
        if (n > maxn) maxn = n;
        if (n > maxclip && n <= MAREY_OBJ_MAX_EAR_CLIP) maxclip = n;
    }
    if (tri > (UINT32_MAX - 1) / 3) return failf(p, MAREY_ERROR_LIMIT, "more than 2^32 - 1 indices");

    if (info) {
        info->position_count = (uint32_t)p->nv;
        info->texcoord_count = (uint32_t)p->nvt;
        info->normal_count = (uint32_t)p->nvn;
        info->face_count = (uint32_t)p->nf;
        info->split = !direct;
        info->position_index = NULL;
    }
    if (!V) return MAREY_OK;

    /* The material of each face; the distinct ones (no material included) in order of
     * first use. With more than one, the mesh is built whole in the scratch arena and then
     * split into one primitive per material. */
    uint32_t M = A->material_count;
    int32_t *group_of = (int32_t *)marey_arena_array(sc, (size_t)M + 1, sizeof *group_of);
    int32_t *gmat = (int32_t *)marey_arena_array(sc, (size_t)M + 1, sizeof *gmat);
    uint32_t *face_group = (uint32_t *)marey_arena_array(sc, p->nf + 1, sizeof *face_group);
    if (!group_of || !gmat || !face_group) return arena_fail(p, sc);
    for (uint32_t m = 0; m <= M; m++) group_of[m] = -1;
    uint32_t ngroups = 0;
    for (size_t f = 0; f < p->nf; f++) {
        int32_t nm = p->face_name[f];
        int32_t m = nm >= 0 ? p->name_material[nm] : -1;
        uint32_t key = m < 0 ? M : (uint32_t)m;
        if (group_of[key] < 0) {
            group_of[key] = (int32_t)ngroups;
            gmat[ngroups++] = m;
        }
        face_group[f] = (uint32_t)group_of[key];
    }
    bool split_by_material = ngroups > 1;
    marey_arena *dst = split_by_material ? sc : ar;

    marey_mesh *mesh = (marey_mesh *)marey_arena_alloc(ar, sizeof *mesh);
    marey_primitive *prim = (marey_primitive *)marey_arena_array(ar, ngroups ? ngroups : 1, sizeof *prim);
    float *P = (float *)marey_arena_array(dst, (size_t)V * 3, sizeof *P);
    float *T = tex ? (float *)marey_arena_array(dst, (size_t)V * 2, sizeof *T) : NULL;
    float *N = nrm ? (float *)marey_arena_array(dst, (size_t)V * 3, sizeof *N) : NULL;
    uint32_t *pidx = (uint32_t *)marey_arena_array(dst, V, sizeof *pidx);
    uint32_t *idx = tri ? (uint32_t *)marey_arena_array(dst, tri * 3, sizeof *idx) : NULL;
    uint32_t *face_tri = (uint32_t *)marey_arena_array(sc, p->nf + 1, sizeof *face_tri);
    tri_scratch ts;
    ts.x = (double *)marey_arena_array(sc, maxclip, sizeof(double));
    ts.y = (double *)marey_arena_array(sc, maxclip, sizeof(double));
    ts.prev = (uint32_t *)marey_arena_array(sc, maxclip, sizeof(uint32_t));
    ts.next = (uint32_t *)marey_arena_array(sc, maxclip, sizeof(uint32_t));
    ts.reflex = (uint8_t *)marey_arena_array(sc, maxclip, 1);
    uint32_t *local = (uint32_t *)marey_arena_array(sc, 3 * (maxn - 2), sizeof *local);
    if (!mesh || !prim || !P || (tex && !T) || (nrm && !N) || !pidx || (tri && !idx) || !ts.x ||
        !ts.y || !ts.prev || !ts.next || !ts.reflex || !local || !face_tri)
        return arena_fail(p, ar->limit_hit ? ar : sc);
    for (uint32_t i = 0; i < V; i++) {
        uint32_t v = i < nv ? i : ex_v[i - nv];
        uint32_t t = i < nv ? (direct ? (i < p->nvt ? i : NONE) : first_t[i]) : ex_t[i - nv];
        uint32_t n = i < nv ? (direct ? (i < p->nvn ? i : NONE) : first_n[i]) : ex_n[i - nv];
        /* A vertex no face uses takes the vt / vn of its own index when there is one. */
        if (!direct && i < nv && first_t[i] == NONE && first_n[i] == NONE) {
            t = i < p->nvt ? i : NONE;
            n = i < p->nvn ? i : NONE;
        }
        pidx[i] = v;
        memcpy(P + 3 * (size_t)i, p->v + 3 * (size_t)v, 3 * sizeof(float));
        if (T) {
            T[2 * (size_t)i] = t != NONE ? p->vt[2 * (size_t)t] : 0.0f;
            T[2 * (size_t)i + 1] = t != NONE ? p->vt[2 * (size_t)t + 1] : 0.0f;
        }
        if (N) {
            if (n != NONE) memcpy(N + 3 * (size_t)i, p->vn + 3 * (size_t)n, 3 * sizeof(float));
            else N[3 * (size_t)i] = 0, N[3 * (size_t)i + 1] = 0, N[3 * (size_t)i + 2] = 1;
        }
    }
    size_t o = 0;
    for (size_t f = 0; f < p->nf; f++) {
        uint32_t s0 = p->face_start[f], n = p->face_start[f + 1] - s0;
        face_tri[f] = (uint32_t)o;
        triangulate(p->v, p->cv + s0, n, &ts, local);
        for (uint32_t k = 0; k < 3 * (n - 2); k++) idx[o++] = vert[s0 + local[k]];
    }
    face_tri[p->nf] = (uint32_t)o;
    mesh->name = A->nodes[0].name;
    A->mesh_count = 1;
    A->meshes = mesh;
    A->nodes[0].mesh = 0;
    if (split_by_material)
        return split_materials(p, mesh, prim, ngroups, gmat, face_group, face_tri,
                               &(obj_whole){V, P, T, N, pidx, idx}, info);
    prim->mode = tri ? MAREY_PRIMITIVE_TRIANGLES : MAREY_PRIMITIVE_POINTS;
    prim->vertex_count = V;
    prim->positions = P;
    prim->normals = N;
    prim->texcoords = T;
    prim->index_count = (uint32_t)(tri * 3);
    prim->indices = idx;
    prim->material = ngroups ? gmat[0] : -1;
    mesh->primitive_count = 1;
    mesh->primitives = prim;
    if (info) info->position_index = pidx;
    return MAREY_OK;
}

/* ---- entry points ------------------------------------------------------------------------- */

/* base_dir: where mtllib files are looked for (with its trailing slash, "" for the
 * current directory), NULL when the text came from memory. */
static marey_result load_text(const void *data, size_t size, const char *name,
                              const char *base_dir, const marey_load_options *options,
                              marey_asset **out_asset, marey_obj_info *info, marey_error *error)
{
    if (error) {
        memset(error, 0, sizeof *error);
        error->byte_offset = UINT64_MAX;
    }
    if (info) memset(info, 0, sizeof *info);
    if (!out_asset || (!data && size))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "marey_obj_load_memory: NULL data or out_asset");
    *out_asset = NULL;
    if (!name) name = "<memory>";
    size_t limit = options && options->memory_limit ? options->memory_limit : DEFAULT_MEMORY_LIMIT;
    if (size >= limit) {
        mareyi_error_where(error, name, NULL, 0, 0);
        return mareyi_fail(error, MAREY_ERROR_LIMIT,
                           "the file has %zu bytes, more than the memory limit allows (%zu)", size,
                           limit);
    }
    marey_asset *A = marey_asset_create(options);
    if (!A) {
        mareyi_error_where(error, name, NULL, 0, 0);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    A->format = MAREY_FORMAT_OBJ;
    obj_parser p;
    memset(&p, 0, sizeof p);
    p.name = name;
    p.error = error;
    p.asset = A;
    p.base_dir = base_dir;
    p.cur_name = -1;
    marey_load_limits lim = marey_load_limits_resolve(options);
    p.max_v = lim.max_obj_vertices;
    p.max_f = lim.max_obj_faces;
    const marey_allocator *al = options ? &options->allocator : NULL;
    marey_arena_init(&p.scratch, al, limit);
    p.lines.data = (const char *)data;
    p.lines.size = size;
    p.lines.next_line = 1;
    p.lines.limit = limit;
    p.lines.al = al;

    marey_result r = count_pass(&p);
    if (!r) {
        marey_arena *sc = &p.scratch;
        p.v = (float *)marey_arena_array(sc, p.nv ? p.nv * 3 : 1, sizeof(float));
        p.vt = (float *)marey_arena_array(sc, p.nvt ? p.nvt * 2 : 1, sizeof(float));
        p.vn = (float *)marey_arena_array(sc, p.nvn ? p.nvn * 3 : 1, sizeof(float));
        p.cv = (uint32_t *)marey_arena_array(sc, p.ncorner ? p.ncorner : 1, sizeof(uint32_t));
        p.ct = (uint32_t *)marey_arena_array(sc, p.ncorner ? p.ncorner : 1, sizeof(uint32_t));
        p.cn = (uint32_t *)marey_arena_array(sc, p.ncorner ? p.ncorner : 1, sizeof(uint32_t));
        p.face_start = (uint32_t *)marey_arena_array(sc, p.nf + 1, sizeof(uint32_t));
        p.face_name = (int32_t *)marey_arena_array(sc, p.nf + 1, sizeof(int32_t));
        if (!p.v || !p.vt || !p.vn || !p.cv || !p.ct || !p.cn || !p.face_start || !p.face_name)
            r = failf(&p, mareyi_arena_failure(sc),
                      "%zu vertices and %zu face corners do not fit in memory (limit %zu bytes)",
                      p.nv, p.ncorner, limit);
    }
    if (!r) r = parse_pass(&p);
    if (!r) r = build_materials(&p);
    if (!r && p.warn_failed) r = failf(&p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory keeping a warning");
    if (!r) {
        A->nodes = (marey_node *)marey_arena_alloc(&A->arena, sizeof *A->nodes);
        if (!A->nodes) {
            r = failf(&p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        } else {
            A->node_count = 1;
            A->nodes[0].name = p.object_name ? p.object_name : mareyi_path_stem(&A->arena, name);
            A->nodes[0].parent = -1;
            A->nodes[0].mesh = -1;
            A->nodes[0].skin = -1;
            A->nodes[0].in_scene = true;
            r = build(&p, info);
        }
    }
    if (!r) {
        marey_transform rest = marey_transform_identity();
        r = marey_asset_build_skeleton(A, &rest, error);
        if (r) mareyi_error_where(error, name, NULL, 0, 0);
    }
    marey_arena_reset(&p.scratch);
    marey_free(al, p.lines.buf, p.lines.cap);
    if (r) {
        if (info) memset(info, 0, sizeof *info);
        marey_asset_free(A);
        return r;
    }
    *out_asset = A;
    return MAREY_OK;
}

marey_result marey_obj_load_memory(const void *data, size_t size, const char *name,
                                   const marey_load_options *options, marey_asset **out_asset,
                                   marey_obj_info *info, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    return load_text(data, size, name, NULL, options, out_asset, info, error);
}

marey_result marey_obj_load_file(const char *path, const marey_load_options *options,
                                 marey_asset **out_asset, marey_obj_info *info,
                                 marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (error) {
        memset(error, 0, sizeof *error);
        error->byte_offset = UINT64_MAX;
    }
    if (info) memset(info, 0, sizeof *info);
    if (!path || !out_asset)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "marey_obj_load_file: NULL path or out_asset");
    *out_asset = NULL;
    size_t limit = options && options->memory_limit ? options->memory_limit : DEFAULT_MEMORY_LIMIT;
    marey_buffer text;
    marey_result r = mareyi_file_read(path, options ? &options->allocator : NULL, limit, &text, error);
    if (r) return r;
    /* The directory of the file, for its mtllib (which names files relative to it). */
    const char *slash = strrchr(path, '/');
    size_t dn = slash ? (size_t)(slash - path) + 1 : 0;
    char dir_buf[1024];
    char *dir = dn < sizeof dir_buf ? dir_buf : (char *)marey_alloc(options ? &options->allocator : NULL, dn + 1);
    if (!dir) {
        marey_buffer_free(&text);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    memcpy(dir, path, dn);
    dir[dn] = '\0';
    r = load_text(text.data, text.size, path, dir, options, out_asset, info, error);
    if (dir != dir_buf) marey_free(options ? &options->allocator : NULL, dir, dn + 1);
    marey_buffer_free(&text);
    return r;
}
