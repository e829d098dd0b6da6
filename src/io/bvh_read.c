/* BVH reader: HIERARCHY + MOTION text to a marey_asset (skeleton + one clip).
 *
 * The parser is a single pass over whitespace-separated tokens with an explicit stack
 * of open joints (no recursion, so nesting depth is bounded by MAREY_BVH_MAX_DEPTH and
 * not by the C stack). Every error carries the file name and the line and column of
 * the token at fault. Numbers are parsed in double; rotation keys are composed in
 * double (q = q(c1) q(c2) q(c3), three.js BVHLoader's rule) and only then rounded to
 * float, so the stored keys are the double result to float precision. */
#include "bvh_internal.h"
#include "marey/bvh.h"
#include "services.h"

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h> /* strtod */
#include <string.h>

#define DEFAULT_MEMORY_LIMIT ((size_t)1 << 30)

typedef struct bvh_token {
    const char *s;
    size_t n;
    uint32_t line, col;
} bvh_token;

/* Per node parse state, beside marey_node (node order). */
typedef struct bvh_joint {
    double offset[3];
    bool has_offset, has_channels, end_site;
    uint32_t first_channel; /* index of its first value in a frame line */
    uint32_t end_sites;     /* End Sites seen among its children, for their names */
    uint32_t open_line;     /* line of its name, for "still open" errors */
} bvh_joint;

typedef struct bvh_parser {
    const char *p, *end, *line_start;
    uint32_t line;
    const char *name; /* for errors */
    marey_error *err;
    marey_asset *asset;
    bvh_joint *joints;
    uint32_t cap;
    uint32_t channel_total;
    uint64_t max_values; /* limits.max_bvh_values */
} bvh_parser;

/* ---- errors ------------------------------------------------------------------------- */

static marey_result fail_at(bvh_parser *ps, marey_result code, uint32_t line, uint32_t col,
                            const char *fmt, ...) MAREYI_PRINTF(5, 6);
static marey_result fail_at(bvh_parser *ps, marey_result code, uint32_t line, uint32_t col,
                            const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    mareyi_vfail(ps->err, code, fmt, ap);
    va_end(ap);
    if (ps->err) ps->err->byte_offset = UINT64_MAX;
    mareyi_error_where(ps->err, ps->name, NULL, line, col);
    return code;
}

/* A token quoted for a message: at most 40 bytes, control bytes shown as '?'. */
static const char *quote(const bvh_token *t, char buf[48])
{
    size_t n = t->n < 40 ? t->n : 40;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = (unsigned char)t->s[i];
        buf[i] = (c < 32 || c == 127) ? '?' : (char)c;
    }
    if (t->n > 40) {
        memcpy(buf + n, "...", 3);
        n += 3;
    }
    buf[n] = '\0';
    return buf;
}

/* ---- lexer ---------------------------------------------------------------------------- */

/* Skips blanks. Stops at the end of the line when `same_line` (returns false there). A
 * CR before LF is a blank; a lone CR is a line end (old Mac files). */
static bool skip_blank(bvh_parser *ps, bool same_line)
{
    while (ps->p < ps->end) {
        char c = *ps->p;
        if (c == ' ' || c == '\t' || c == '\f' || c == '\v') {
            ps->p++;
        } else if (c == '\n' || c == '\r') {
            if (c == '\r' && ps->p + 1 < ps->end && ps->p[1] == '\n') {
                ps->p++;
                continue;
            }
            if (same_line) return false;
            ps->p++;
            ps->line++;
            ps->line_start = ps->p;
        } else {
            return true;
        }
    }
    return false;
}

static bool is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

/* Skips to the next token and starts t there (empty): its place, for an error that names
 * it. False at the end of the input (or of the line when same_line). */
static bool token_start(bvh_parser *ps, bvh_token *t, bool same_line)
{
    bool any = skip_blank(ps, same_line);
    t->s = ps->p;
    t->n = 0;
    t->line = ps->line;
    t->col = (uint32_t)(ps->p - ps->line_start) + 1;
    return any;
}

/* The next token; false at the end of the input (or of the line when same_line). */
static bool next_token(bvh_parser *ps, bvh_token *t, bool same_line)
{
    if (!token_start(ps, t, same_line)) return false;
    while (ps->p < ps->end && !is_blank(*ps->p)) ps->p++;
    t->n = (size_t)(ps->p - t->s);
    return true;
}

/* The rest of the line, trimmed (a joint name may contain spaces). */
static bool rest_of_line(bvh_parser *ps, bvh_token *t)
{
    if (!token_start(ps, t, true)) return false;
    while (ps->p < ps->end && *ps->p != '\n' && *ps->p != '\r') ps->p++;
    const char *e = ps->p;
    while (e > t->s && is_blank(e[-1])) e--;
    t->n = (size_t)(e - t->s);
    return true;
}

static bool tok_is(const bvh_token *t, const char *word)
{
    size_t n = strlen(word);
    return t->n == n && memcmp(t->s, word, n) == 0;
}

/* A decimal number: [+-] digits [. digits] [(e|E) [+-] digits]. Anything else (hex
 * floats, "nan", "inf", "1,5") is rejected before strtod sees it, and a value that
 * overflows double is reported as not finite. */
static marey_result parse_number(bvh_parser *ps, const bvh_token *t, const char *what,
                                 double *out)
{
    char q[48];
    size_t i = 0, digits = 0;
    const char *s = t->s;
    size_t n = t->n;
    if (i < n && (s[i] == '+' || s[i] == '-')) i++;
    while (i < n && s[i] >= '0' && s[i] <= '9') i++, digits++;
    if (i < n && s[i] == '.') {
        i++;
        while (i < n && s[i] >= '0' && s[i] <= '9') i++, digits++;
    }
    if (digits > 0 && i < n && (s[i] == 'e' || s[i] == 'E')) {
        size_t e = i + 1, ed = 0;
        if (e < n && (s[e] == '+' || s[e] == '-')) e++;
        while (e < n && s[e] >= '0' && s[e] <= '9') e++, ed++;
        if (ed) i = e;
    }
    if (digits == 0 || i != n) {
        /* "nan", "inf", "infinity" in any case, and MSVC's "1.#INF", "1.#QNAN", ... */
        size_t k = (n && (s[0] == '+' || s[0] == '-')) ? 1 : 0;
        char low[16];
        size_t m = n - k < sizeof low - 1 ? n - k : sizeof low - 1;
        for (size_t c = 0; c < m; c++) {
            char ch = s[k + c];
            low[c] = (ch >= 'A' && ch <= 'Z') ? (char)(ch - 'A' + 'a') : ch;
        }
        low[m] = '\0';
        bool nonfinite = !strcmp(low, "nan") || !strcmp(low, "inf") ||
                         !strcmp(low, "infinity") || strstr(low, "#inf") || strstr(low, "#ind") ||
                         strstr(low, "#qnan") || !strncmp(low, "nan(", 4);
        if (nonfinite)
            return fail_at(ps, MAREY_ERROR_INVALID_DATA, t->line, t->col,
                           "%s: non-finite value '%s'", what, quote(t, q));
        return fail_at(ps, MAREY_ERROR_PARSE, t->line, t->col, "%s: '%s' is not a number", what,
                       quote(t, q));
    }
    char buf[128];
    if (n >= sizeof buf)
        return fail_at(ps, MAREY_ERROR_PARSE, t->line, t->col, "%s: number '%s' is too long",
                       what, quote(t, q));
    memcpy(buf, s, n);
    buf[n] = '\0';
    double v = strtod(buf, NULL);
    if (!isfinite(v))
        return fail_at(ps, MAREY_ERROR_INVALID_DATA, t->line, t->col,
                       "%s: '%s' is out of range (not finite in double)", what, quote(t, q));
    *out = v;
    return MAREY_OK;
}

/* A non-negative decimal integer up to `max`. */
static marey_result parse_count(bvh_parser *ps, const bvh_token *t, const char *what,
                                uint64_t max, marey_result over, uint64_t *out)
{
    char q[48];
    if (t->n == 0)
        return fail_at(ps, MAREY_ERROR_PARSE, t->line, t->col, "%s: expected a count", what);
    uint64_t v = 0;
    bool big = false;
    for (size_t i = 0; i < t->n; i++) {
        char c = t->s[i];
        if (c < '0' || c > '9') {
            if (i == 0 && c == '-' && t->n > 1)
                return fail_at(ps, MAREY_ERROR_INVALID_DATA, t->line, t->col,
                               "%s: negative count '%s'", what, quote(t, q));
            return fail_at(ps, MAREY_ERROR_PARSE, t->line, t->col,
                           "%s: '%s' is not a non-negative integer", what, quote(t, q));
        }
        if (v > (UINT64_MAX - 9) / 10) big = true;
        else v = v * 10 + (uint64_t)(c - '0');
    }
    if (big || v > max)
        return fail_at(ps, over, t->line, t->col, "%s: %s is over the limit of %llu", what,
                       quote(t, q), (unsigned long long)max);
    *out = v;
    return MAREY_OK;
}

/* ---- nodes ----------------------------------------------------------------------------- */

static marey_result add_node(bvh_parser *ps, int32_t parent, const char *name, size_t name_len,
                             uint32_t line, uint32_t *out)
{
    marey_asset *a = ps->asset;
    if (a->node_count == ps->cap) {
        /* Doubling inside the arena: the old arrays are abandoned there, which costs at
         * most as much again as the final arrays. */
        uint32_t cap = ps->cap ? 2 * ps->cap : 32;
        if (cap < ps->cap)
            return fail_at(ps, MAREY_ERROR_LIMIT, line, 0, "too many joints");
        marey_node *nodes = (marey_node *)marey_arena_array(&a->arena, cap, sizeof *nodes);
        bvh_joint *joints = (bvh_joint *)marey_arena_array(&a->arena, cap, sizeof *joints);
        if (!nodes || !joints)
            return fail_at(ps, MAREY_ERROR_OUT_OF_MEMORY, line, 0,
                           "out of memory (or over the memory limit) after %u joints",
                           a->node_count);
        if (a->node_count) {
            memcpy(nodes, a->nodes, a->node_count * sizeof *nodes);
            memcpy(joints, ps->joints, a->node_count * sizeof *joints);
        }
        a->nodes = nodes;
        ps->joints = joints;
        ps->cap = cap;
    }
    char *s = (char *)marey_arena_alloc(&a->arena, name_len + 1);
    if (!s)
        return fail_at(ps, MAREY_ERROR_OUT_OF_MEMORY, line, 0,
                       "out of memory (or over the memory limit) after %u joints", a->node_count);
    memcpy(s, name, name_len);
    s[name_len] = '\0';
    uint32_t i = a->node_count++;
    marey_node *nd = &a->nodes[i];
    memset(nd, 0, sizeof *nd);
    nd->name = s;
    nd->parent = parent;
    nd->mesh = -1;
    nd->skin = -1;
    nd->in_scene = true;
    nd->euler_order = MAREY_EULER_ZXY;
    memset(&ps->joints[i], 0, sizeof ps->joints[i]);
    ps->joints[i].open_line = line;
    *out = i;
    return MAREY_OK;
}

static const char *const channel_names[MAREY_DOF_COUNT] = {
    "Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};

bool mareyi_bvh_channel_order(const uint8_t *ch, uint32_t n, marey_euler_order *order,
                              uint32_t *rotations)
{
    int axes[3], k = 0;
    uint32_t total = 0;
    bool ok = true;
    for (uint32_t i = 0; i < n; i++) {
        if (ch[i] < MAREY_DOF_RX) continue;
        if (total++ < 3) axes[k++] = ch[i] - MAREY_DOF_RX;
    }
    *rotations = total;
    *order = MAREY_EULER_ZXY;
    if (total > 3) return false;
    if (k == 3 && axes[0] == axes[2] && axes[0] != axes[1]) {
        static const marey_euler_order proper[3][3] = {
            {MAREY_EULER_ORDER_COUNT, MAREY_EULER_XYX, MAREY_EULER_XZX},
            {MAREY_EULER_YXY, MAREY_EULER_ORDER_COUNT, MAREY_EULER_YZY},
            {MAREY_EULER_ZXZ, MAREY_EULER_ZYZ, MAREY_EULER_ORDER_COUNT}};
        *order = proper[axes[0]][axes[1]];
        return true;
    }
    bool used[3] = {false, false, false};
    for (int i = 0; i < k; i++) {
        if (used[axes[i]]) ok = false;
        used[axes[i]] = true;
    }
    if (!ok) return false;
    for (int a = 0; a < 3 && k < 3; a++)
        if (!used[a]) axes[k++] = a;
    static const marey_euler_order tb[3][3] = {
        {MAREY_EULER_ORDER_COUNT, MAREY_EULER_XYZ, MAREY_EULER_XZY},
        {MAREY_EULER_YXZ, MAREY_EULER_ORDER_COUNT, MAREY_EULER_YZX},
        {MAREY_EULER_ZXY, MAREY_EULER_ZYX, MAREY_EULER_ORDER_COUNT}};
    *order = tb[axes[0]][axes[1]];
    return true;
}

static marey_result parse_channels(bvh_parser *ps, uint32_t node, const bvh_token *kw)
{
    bvh_token t;
    char q[48];
    marey_node *nd = &ps->asset->nodes[node];
    bvh_joint *j = &ps->joints[node];
    if (j->end_site)
        return fail_at(ps, MAREY_ERROR_PARSE, kw->line, kw->col, "an End Site has no CHANNELS");
    if (j->has_channels)
        return fail_at(ps, MAREY_ERROR_PARSE, kw->line, kw->col,
                       "second CHANNELS line for joint '%s'", nd->name);
    next_token(ps, &t, false);
    uint64_t count;
    marey_result r = parse_count(ps, &t, "CHANNELS count", 6, MAREY_ERROR_INVALID_DATA, &count);
    if (r) return r;
    bool seen_pos[3] = {false, false, false};
    for (uint64_t i = 0; i < count; i++) {
        if (!next_token(ps, &t, true)) {
            return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                           "CHANNELS %u lists only %u channel names", (unsigned)count,
                           (unsigned)i);
        }
        int dof = -1;
        for (int d = 0; d < MAREY_DOF_COUNT; d++)
            if (tok_is(&t, channel_names[d])) dof = d;
        if (dof < 0)
            return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                           "bad channel name '%s' (expected Xposition, Yposition, Zposition, "
                           "Xrotation, Yrotation or Zrotation)",
                           quote(&t, q));
        if (dof < MAREY_DOF_RX) {
            if (seen_pos[dof])
                return fail_at(ps, MAREY_ERROR_INVALID_DATA, t.line, t.col,
                               "channel '%s' listed twice", channel_names[dof]);
            seen_pos[dof] = true;
        }
        nd->channels[i] = (uint8_t)dof;
    }
    /* The count must match the names: a name left on the line means a wrong count. */
    const char *save = ps->p;
    if (next_token(ps, &t, true)) {
        bool is_channel = false;
        for (int d = 0; d < MAREY_DOF_COUNT; d++)
            if (tok_is(&t, channel_names[d])) is_channel = true;
        if (is_channel)
            return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                           "CHANNELS %u is followed by more channel names ('%s')",
                           (unsigned)count, quote(&t, q));
        ps->p = save;
    }
    nd->channel_count = (uint8_t)count;
    uint32_t rotations;
    mareyi_bvh_channel_order(nd->channels, nd->channel_count, &nd->euler_order, &rotations);
    j->has_channels = true;
    j->first_channel = ps->channel_total;
    ps->channel_total += (uint32_t)count;
    return MAREY_OK;
}

static marey_result parse_offset(bvh_parser *ps, uint32_t node, const bvh_token *kw)
{
    bvh_joint *j = &ps->joints[node];
    if (j->has_offset)
        return fail_at(ps, MAREY_ERROR_PARSE, kw->line, kw->col, "second OFFSET for '%s'",
                       ps->asset->nodes[node].name);
    for (int k = 0; k < 3; k++) {
        bvh_token t;
        if (!next_token(ps, &t, true))
            return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                           "OFFSET needs 3 numbers, found %d", k);
        marey_result r = parse_number(ps, &t, "OFFSET", &j->offset[k]);
        if (r) return r;
        if (!(fabs(j->offset[k]) <= FLT_MAX))
            return fail_at(ps, MAREY_ERROR_INVALID_DATA, t.line, t.col,
                           "OFFSET: %g is out of float range", j->offset[k]);
    }
    j->has_offset = true;
    return MAREY_OK;
}

/* ---- HIERARCHY ----------------------------------------------------------------------- */

static marey_result expect_open(bvh_parser *ps, const char *after)
{
    bvh_token t;
    char q[48];
    if (!next_token(ps, &t, false))
        return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                       "unexpected end of file: expected '{' after %s", after);
    if (!tok_is(&t, "{"))
        return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col, "expected '{' after %s, found '%s'",
                       after, quote(&t, q));
    return MAREY_OK;
}

static marey_result parse_hierarchy(bvh_parser *ps, bvh_token *motion)
{
    bvh_token t;
    char q[48];
    int32_t stack[MAREY_BVH_MAX_DEPTH];
    uint32_t depth = 0;
    marey_result r;
    for (;;) {
        if (!next_token(ps, &t, false)) {
            if (depth > 0) {
                uint32_t open = (uint32_t)stack[depth - 1];
                return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                               "unexpected end of file (truncated?): %u '{' still open, the "
                               "innermost for '%s' at line %u",
                               depth, ps->asset->nodes[open].name, ps->joints[open].open_line);
            }
            if (ps->asset->node_count == 0)
                return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                               "unexpected end of file: HIERARCHY has no ROOT");
            return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                           "unexpected end of file (truncated?): missing MOTION section");
        }
        bool is_root = tok_is(&t, "ROOT"), is_joint = tok_is(&t, "JOINT");
        if (depth == 0) {
            if (tok_is(&t, "MOTION")) {
                if (ps->asset->node_count == 0)
                    return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                                   "MOTION before any ROOT: the hierarchy is empty");
                *motion = t;
                return MAREY_OK;
            }
            if (!is_root) {
                if (tok_is(&t, "}"))
                    return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                                   "unbalanced braces: '}' with no joint open");
                return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                               "expected ROOT or MOTION, found '%s'", quote(&t, q));
            }
        } else if (is_root) {
            return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                           "ROOT inside a joint (a '}' is missing before it)");
        }
        if (is_root || is_joint) {
            const char *kw = is_root ? "ROOT" : "JOINT";
            bvh_token name;
            if (!rest_of_line(ps, &name))
                return fail_at(ps, MAREY_ERROR_PARSE, name.line, name.col, "%s has no name", kw);
            /* "JOINT name {" on one line: the brace is not part of the name. */
            bool brace = false;
            if (name.n >= 1 && name.s[name.n - 1] == '{') {
                size_t n = name.n - 1;
                while (n > 0 && is_blank(name.s[n - 1])) n--;
                if (n == 0)
                    return fail_at(ps, MAREY_ERROR_PARSE, name.line, name.col, "%s has no name",
                                   kw);
                if (n < name.n - 1) {
                    name.n = n;
                    brace = true;
                }
            }
            if (depth == MAREY_BVH_MAX_DEPTH)
                return fail_at(ps, MAREY_ERROR_LIMIT, t.line, t.col,
                               "joints nested deeper than %d levels", MAREY_BVH_MAX_DEPTH);
            uint32_t node;
            int32_t parent = depth ? stack[depth - 1] : -1;
            if (depth && ps->joints[parent].end_site)
                return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                               "an End Site cannot have children");
            r = add_node(ps, parent, name.s, name.n, t.line, &node);
            if (r) return r;
            if (!brace) {
                char after[64];
                snprintf(after, sizeof after, "%s name", kw);
                r = expect_open(ps, after);
                if (r) return r;
            }
            stack[depth++] = (int32_t)node;
        } else if (tok_is(&t, "End")) {
            bvh_token site;
            if (!next_token(ps, &site, true) || !tok_is(&site, "Site"))
                return fail_at(ps, MAREY_ERROR_PARSE, site.line, site.col,
                               "expected 'Site' after 'End'");
            int32_t parent = stack[depth - 1];
            if (ps->joints[parent].end_site)
                return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                               "an End Site cannot have children");
            if (depth == MAREY_BVH_MAX_DEPTH)
                return fail_at(ps, MAREY_ERROR_LIMIT, t.line, t.col,
                               "joints nested deeper than %d levels", MAREY_BVH_MAX_DEPTH);
            /* "<parent>/EndSite", "#2", "#3" for further End Sites of the same joint. */
            const char *pn = ps->asset->nodes[parent].name;
            uint32_t k = ++ps->joints[parent].end_sites;
            size_t len = strlen(pn) + 32;
            char *buf = (char *)marey_arena_alloc(&ps->asset->arena, len);
            if (!buf)
                return fail_at(ps, MAREY_ERROR_OUT_OF_MEMORY, t.line, t.col, "out of memory");
            if (k == 1)
                snprintf(buf, len, "%s/EndSite", pn);
            else
                snprintf(buf, len, "%s/EndSite#%u", pn, k);
            uint32_t node;
            r = add_node(ps, parent, buf, strlen(buf), t.line, &node);
            if (r) return r;
            ps->joints[node].end_site = true;
            r = expect_open(ps, "End Site");
            if (r) return r;
            stack[depth++] = (int32_t)node;
        } else if (tok_is(&t, "OFFSET")) {
            r = parse_offset(ps, (uint32_t)stack[depth - 1], &t);
            if (r) return r;
        } else if (tok_is(&t, "CHANNELS")) {
            r = parse_channels(ps, (uint32_t)stack[depth - 1], &t);
            if (r) return r;
        } else if (tok_is(&t, "}")) {
            uint32_t node = (uint32_t)stack[--depth];
            if (!ps->joints[node].has_offset)
                return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                               "'%s' (line %u) has no OFFSET", ps->asset->nodes[node].name,
                               ps->joints[node].open_line);
        } else if (tok_is(&t, "{")) {
            return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                           "unbalanced braces: '{' without ROOT, JOINT or End Site");
        } else if (tok_is(&t, "MOTION")) {
            uint32_t open = (uint32_t)stack[depth - 1];
            return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                           "unbalanced braces: MOTION with %u '{' still open (innermost for "
                           "'%s' at line %u)",
                           depth, ps->asset->nodes[open].name, ps->joints[open].open_line);
        } else {
            return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col, "unknown keyword '%s'",
                           quote(&t, q));
        }
    }
}

/* ---- MOTION ---------------------------------------------------------------------------- */

/* "Frames:" or "Frames :" (and "Frame Time:" likewise); `word` without the colon. The
 * value may be glued to the colon ("Frames:10"). Returns the value token in *val. */
static marey_result expect_label(bvh_parser *ps, const char *word, const char *label,
                                 bvh_token *val)
{
    bvh_token t;
    char q[48];
    if (!next_token(ps, &t, false))
        return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col,
                       "unexpected end of file (truncated?): expected '%s'", label);
    size_t wl = strlen(word);
    if (t.n < wl || memcmp(t.s, word, wl) != 0 || (t.n > wl && t.s[wl] != ':'))
        return fail_at(ps, MAREY_ERROR_PARSE, t.line, t.col, "expected '%s', found '%s'", label,
                       quote(&t, q));
    if (t.n == wl) {
        bvh_token c;
        if (!next_token(ps, &c, true) || c.s[0] != ':')
            return fail_at(ps, MAREY_ERROR_PARSE, c.line, c.col, "expected ':' after '%s'",
                           word);
        t = c;
        wl = 0;
    }
    if (t.n > wl + 1) { /* glued value */
        val->s = t.s + wl + 1;
        val->n = t.n - wl - 1;
        val->line = t.line;
        val->col = t.col + (uint32_t)wl + 1;
        return MAREY_OK;
    }
    if (!next_token(ps, val, true))
        return fail_at(ps, MAREY_ERROR_PARSE, val->line, val->col, "'%s' has no value", label);
    return MAREY_OK;
}

/* Quaternion {x, y, z, w} of R = R_c1 R_c2 ... for the listed rotation channels, in
 * double: the product of axis-angle quaternions in listed order (Hamilton product,
 * R(a ⊗ b) = R(a) R(b)). */
static void compose_rotation(const uint8_t *ch, uint32_t n, const double *values, double q[4])
{
    q[0] = q[1] = q[2] = 0.0;
    q[3] = 1.0;
    for (uint32_t i = 0; i < n; i++) {
        if (ch[i] < MAREY_DOF_RX) continue;
        int axis = ch[i] - MAREY_DOF_RX;
        double half = values[i] * (MAREY_PI / 180.0) * 0.5;
        double s = sin(half), c = cos(half);
        /* q ⊗ (s e_axis, c) */
        double r[4];
        double e[3] = {0, 0, 0};
        e[axis] = s;
        r[0] = q[3] * e[0] + q[0] * c + q[1] * e[2] - q[2] * e[1];
        r[1] = q[3] * e[1] - q[0] * e[2] + q[1] * c + q[2] * e[0];
        r[2] = q[3] * e[2] + q[0] * e[1] - q[1] * e[0] + q[2] * c;
        r[3] = q[3] * c - q[0] * e[0] - q[1] * e[1] - q[2] * e[2];
        memcpy(q, r, sizeof r);
    }
    double l = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    for (int k = 0; k < 4; k++) q[k] /= l;
}

typedef struct bvh_track_plan {
    int32_t translation; /* track index or -1 */
    int32_t rotation;
    float *tvalues, *rvalues;
} bvh_track_plan;

static void clip_name(const char *name, char *buf, size_t size)
{
    const char *base = name ? name : "";
    for (const char *s = base; *s; s++)
        if (*s == '/' || *s == '\\') base = s + 1;
    size_t n = strlen(base);
    const char *dot = strrchr(base, '.');
    if (dot && dot != base) n = (size_t)(dot - base);
    if (n == 0) {
        snprintf(buf, size, "motion");
        return;
    }
    if (n >= size) n = size - 1;
    memcpy(buf, base, n);
    buf[n] = '\0';
}

static marey_result parse_motion(bvh_parser *ps)
{
    marey_asset *a = ps->asset;
    bvh_token t, frames_tok, ft_tok;
    char q[48];
    marey_result r = expect_label(ps, "Frames", "Frames:", &frames_tok);
    if (r) return r;
    uint64_t frames;
    r = parse_count(ps, &frames_tok, "Frames", UINT32_MAX - 1, MAREY_ERROR_LIMIT, &frames);
    if (r) return r;
    bvh_token label;
    if (!next_token(ps, &label, false) || !tok_is(&label, "Frame"))
        return fail_at(ps, MAREY_ERROR_PARSE, label.line, label.col,
                       label.n ? "expected 'Frame Time:', found '%s'"
                               : "unexpected end of file (truncated?): expected 'Frame Time:'%s",
                       label.n ? quote(&label, q) : "");
    r = expect_label(ps, "Time", "Frame Time:", &ft_tok);
    if (r) return r;
    double ft;
    r = parse_number(ps, &ft_tok, "Frame Time", &ft);
    if (r) return r;
    if (!(ft > 0.0))
        return fail_at(ps, MAREY_ERROR_INVALID_DATA, ft_tok.line, ft_tok.col,
                       "Frame Time must be positive, found '%s'", quote(&ft_tok, q));
    if (frames > 0 && (double)(frames - 1) * ft > 3.0e38)
        return fail_at(ps, MAREY_ERROR_INVALID_DATA, ft_tok.line, ft_tok.col,
                       "%llu frames of %g s last longer than a float can hold",
                       (unsigned long long)frames, ft);

    /* Tracks: translation for joints with a position channel, rotation for joints with a
     * rotation channel. Joints without position channels keep OFFSET as their constant
     * rest translation; End Sites have none. */
    uint32_t n = a->node_count, tracks = 0, ntrans = 0, nrot = 0;
    for (uint32_t i = 0; i < n; i++) {
        const marey_node *nd = &a->nodes[i];
        bool pos = false, rot = false;
        for (uint32_t c = 0; c < nd->channel_count; c++) {
            if (nd->channels[c] < MAREY_DOF_RX) pos = true;
            else rot = true;
        }
        ntrans += pos;
        nrot += rot;
    }
    tracks = ntrans + nrot;

    /* Bound the memory before allocating anything per frame: key times (4 bytes), 12
     * bytes per translation key, 16 per rotation key, plus the per-track headers. */
    size_t limit = a->arena.limit ? a->arena.limit : DEFAULT_MEMORY_LIMIT;
    size_t avail = limit > a->arena.used ? limit - a->arena.used : 0;
    double need = (double)frames * ((tracks ? 4.0 : 0.0) + 12.0 * ntrans + 16.0 * nrot);
    need += (double)tracks * (sizeof(marey_track) + 64) + (double)ps->channel_total * 8.0 + 4096;
    if (need > (double)avail)
        return fail_at(ps, MAREY_ERROR_LIMIT, frames_tok.line, frames_tok.col,
                       "Frames: %llu with %u channels needs %.0f bytes, over the memory limit "
                       "(%zu bytes left of %zu)",
                       (unsigned long long)frames, ps->channel_total, need, avail, limit);
    /* The caller's limit (after the memory check, which a hostile count meets first). */
    if (ps->channel_total && frames > ps->max_values / ps->channel_total)
        return fail_at(ps, MAREY_ERROR_LIMIT, frames_tok.line, frames_tok.col,
                       "Frames: %llu with %u channels, more than limits.max_bvh_values (%llu) values",
                       (unsigned long long)frames, ps->channel_total,
                       (unsigned long long)ps->max_values);
    /* A frame line holds at least one byte and one separator per value, so a Frames
     * count the rest of the file cannot hold is caught before allocating for it. */
    size_t rest = (size_t)(ps->end - ps->p);
    if (ps->channel_total && frames > (rest + 1) / (2 * (uint64_t)ps->channel_total))
        return fail_at(ps, MAREY_ERROR_INVALID_DATA, frames_tok.line, frames_tok.col,
                       "Frames: %llu, but the %zu bytes left hold at most %llu frames of %u "
                       "values (truncated file or wrong Frames count)",
                       (unsigned long long)frames, rest,
                       (unsigned long long)((rest + 1) / (2 * (uint64_t)ps->channel_total)),
                       ps->channel_total);

    marey_arena *ar = &a->arena;
    bvh_track_plan *plan = (bvh_track_plan *)marey_arena_array(ar, n, sizeof *plan);
    double *line_values =
        (double *)marey_arena_array(ar, ps->channel_total ? ps->channel_total : 1, sizeof(double));
    if (!plan || !line_values)
        return fail_at(ps, MAREY_ERROR_OUT_OF_MEMORY, frames_tok.line, 0, "out of memory");
    float *times = NULL;
    marey_clip *clip = NULL;
    if (frames > 0) {
        /* Key times are shared by every track; none are needed without channels. */
        times = tracks ? (float *)marey_arena_array(ar, (size_t)frames, sizeof *times) : NULL;
        clip = (marey_clip *)marey_arena_alloc(ar, sizeof *clip);
        marey_track *tr =
            (marey_track *)marey_arena_array(ar, tracks ? tracks : 1, sizeof *tr);
        char cname[128];
        clip_name(ps->name, cname, sizeof cname);
        if ((tracks && !times) || !clip || !tr)
            return fail_at(ps, MAREY_ERROR_OUT_OF_MEMORY, frames_tok.line, 0, "out of memory");
        clip->name = marey_arena_strdup(ar, cname);
        clip->tracks = tr;
        /* k × Frame Time in double, then rounded to float once: the same key times as
         * three.js BVHLoader, so frame k sampled at (float)(k × ft) is key k exactly. */
        if (times)
            for (uint64_t k = 0; k < frames; k++) {
                times[k] = (float)((double)k * ft);
                /* Curves need strictly increasing key times: a Frame Time too small for
                 * float to tell frames apart (or 2^24 frames and more) cannot be kept. */
                if (k > 0 && !(times[k] > times[k - 1]))
                    return fail_at(ps, MAREY_ERROR_LIMIT, ft_tok.line, ft_tok.col,
                                   "Frame Time %g is too small for %llu frames: frames %llu and "
                                   "%llu get the same float time",
                                   ft, (unsigned long long)frames, (unsigned long long)k - 1,
                                   (unsigned long long)k);
            }
        clip->duration = (float)((double)(frames - 1) * ft);
    }
    uint32_t ti = 0;
    for (uint32_t i = 0; i < n; i++) {
        const marey_node *nd = &a->nodes[i];
        bool pos = false, rot = false;
        for (uint32_t c = 0; c < nd->channel_count; c++) {
            if (nd->channels[c] < MAREY_DOF_RX) pos = true;
            else rot = true;
        }
        plan[i].translation = plan[i].rotation = -1;
        if (!clip) continue;
        for (int pass = 0; pass < 2; pass++) {
            if (pass == 0 ? !pos : !rot) continue;
            uint32_t dim = pass == 0 ? 3 : 4;
            float *v = (float *)marey_arena_array(ar, (size_t)frames * dim, sizeof(float));
            if (!v) return fail_at(ps, MAREY_ERROR_OUT_OF_MEMORY, frames_tok.line, 0, "out of memory");
            marey_track *tk = &clip->tracks[ti];
            tk->joint = nd->joint;
            tk->path = pass == 0 ? MAREY_TRACK_TRANSLATION : MAREY_TRACK_ROTATION;
            tk->curve.type = pass == 0 ? MAREY_CURVE_SCALAR : MAREY_CURVE_QUAT;
            tk->curve.dim = dim;
            tk->curve.key_count = (uint32_t)frames;
            tk->curve.times = times;
            tk->curve.values = v;
            tk->curve.interp = MAREY_INTERP_LINEAR;
            tk->curve.pre = tk->curve.post = MAREY_EXTRAP_CONSTANT;
            if (pass == 0) {
                plan[i].translation = (int32_t)ti;
                plan[i].tvalues = v;
            } else {
                plan[i].rotation = (int32_t)ti;
                plan[i].rvalues = v;
            }
            ti++;
        }
    }
    if (clip) clip->track_count = ti;

    /* Frame lines: one frame per line, values separated by blanks; blank lines skipped. */
    uint32_t frames_line = frames_tok.line;
    for (uint64_t f = 0; ps->channel_total && f < frames; f++) {
        if (!skip_blank(ps, false)) {
            return fail_at(ps, MAREY_ERROR_INVALID_DATA, ps->line, 0,
                           "the file ends after %llu of the %llu frames given by 'Frames:' at "
                           "line %u (truncated file or wrong Frames count)",
                           (unsigned long long)f, (unsigned long long)frames, frames_line);
        }
        uint32_t line = ps->line;
        for (uint32_t c = 0; c < ps->channel_total; c++) {
            if (!next_token(ps, &t, true))
                return fail_at(ps, MAREY_ERROR_INVALID_DATA, line, t.col,
                               "frame %llu has %u values, expected %u (one per channel)",
                               (unsigned long long)f, c, ps->channel_total);
            char what[64];
            snprintf(what, sizeof what, "frame %llu value %u", (unsigned long long)f, c + 1);
            r = parse_number(ps, &t, what, &line_values[c]);
            if (r) return r;
        }
        if (next_token(ps, &t, true))
            return fail_at(ps, MAREY_ERROR_INVALID_DATA, t.line, t.col,
                           "frame %llu has more than %u values (one per channel): extra '%s'",
                           (unsigned long long)f, ps->channel_total, quote(&t, q));
        for (uint32_t i = 0; i < n; i++) {
            const marey_node *nd = &a->nodes[i];
            const bvh_joint *j = &ps->joints[i];
            const double *vals = line_values + j->first_channel;
            if (plan[i].translation >= 0) {
                double p[3] = {j->offset[0], j->offset[1], j->offset[2]};
                for (uint32_t c = 0; c < nd->channel_count; c++)
                    if (nd->channels[c] < MAREY_DOF_RX) p[nd->channels[c]] += vals[c];
                float *dst = plan[i].tvalues + (size_t)f * 3;
                for (int k = 0; k < 3; k++) {
                    if (!(fabs(p[k]) <= FLT_MAX))
                        return fail_at(ps, MAREY_ERROR_INVALID_DATA, line, 0,
                                       "frame %llu: the position of '%s' (%g) is out of float "
                                       "range",
                                       (unsigned long long)f, nd->name, p[k]);
                    dst[k] = (float)p[k];
                }
            }
            if (plan[i].rotation >= 0) {
                double qd[4];
                compose_rotation(nd->channels, nd->channel_count, vals, qd);
                float *dst = plan[i].rvalues + (size_t)f * 4;
                for (int k = 0; k < 4; k++) dst[k] = (float)qd[k];
            }
        }
    }
    if (ps->channel_total && skip_blank(ps, false)) {
        next_token(ps, &t, false);
        if (!marey_asset_warn_at(a, MAREY_WARNING_IGNORED, NULL, t.line,
                                 "text after the last of the %llu frames is ignored ('%s')",
                                 (unsigned long long)frames, quote(&t, q)))
            return fail_at(ps, MAREY_ERROR_OUT_OF_MEMORY, t.line, t.col, "out of memory");
    }
    if (clip) {
        a->clip_count = 1;
        a->clips = clip;
    }
    return MAREY_OK;
}

/* ---- entry points ---------------------------------------------------------------------- */

marey_result marey_bvh_load_memory(const void *data, size_t size, const char *name,
                                   const marey_load_options *options, marey_asset **out_asset,
                                   marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (error) {
        memset(error, 0, sizeof *error);
        error->byte_offset = UINT64_MAX;
    }
    if (!out_asset || (!data && size))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "marey_bvh_load_memory: NULL data or out_asset");
    *out_asset = NULL;
    if (!name) name = "<memory>";
    bvh_parser ps;
    memset(&ps, 0, sizeof ps);
    ps.p = (const char *)data;
    ps.end = ps.p + size;
    ps.line_start = ps.p;
    ps.line = 1;
    ps.name = name;
    ps.err = error;
    ps.max_values = marey_load_limits_resolve(options).max_bvh_values;
    /* A UTF-8 byte order mark is allowed before HIERARCHY. */
    if (size >= 3 && memcmp(ps.p, "\xEF\xBB\xBF", 3) == 0) ps.p += 3, ps.line_start = ps.p;
    /* BVH is text: a NUL byte is refused where it is (as the OBJ reader does), so that no
     * joint name holds one, which C strings would cut (the name written back would then
     * differ from the one read). */
    const char *nul = size ? (const char *)memchr(data, 0, size) : NULL;
    if (nul) {
        uint32_t line = 1;
        const char *start = (const char *)data;
        for (const char *c = start; c < nul; c++)
            if (*c == '\n' || (*c == '\r' && (c + 1 == nul || c[1] != '\n'))) line++, start = c + 1;
        mareyi_fail(error, MAREY_ERROR_PARSE, "NUL byte in the text (not a BVH file?)");
        mareyi_error_where(error, name, NULL, line, (uint32_t)(nul - start) + 1);
        if (error) error->byte_offset = (uint64_t)(nul - (const char *)data);
        return MAREY_ERROR_PARSE;
    }

    bvh_token t;
    char q[48];
    if (!next_token(&ps, &t, false))
        return fail_at(&ps, MAREY_ERROR_PARSE, 1, 0, "empty file (expected HIERARCHY)");
    if (!tok_is(&t, "HIERARCHY"))
        return fail_at(&ps, MAREY_ERROR_PARSE, t.line, t.col,
                       "expected HIERARCHY at the start of a BVH file, found '%s'", quote(&t, q));

    marey_asset *asset = marey_asset_create(options);
    if (!asset) return fail_at(&ps, MAREY_ERROR_OUT_OF_MEMORY, t.line, 0, "out of memory");
    asset->format = MAREY_FORMAT_BVH;
    ps.asset = asset;

    bvh_token motion = {NULL, 0, 0, 0};
    marey_result r = parse_hierarchy(&ps, &motion);
    if (r == MAREY_OK) {
        /* Rest pose: OFFSET and no rotation. */
        marey_transform *rest =
            (marey_transform *)marey_arena_array(&asset->arena, asset->node_count, sizeof *rest);
        if (!rest) {
            r = fail_at(&ps, MAREY_ERROR_OUT_OF_MEMORY, motion.line, 0, "out of memory");
        } else {
            for (uint32_t i = 0; i < asset->node_count; i++) {
                rest[i] = marey_transform_identity();
                rest[i].translation = marey_vec3_make((float)ps.joints[i].offset[0],
                                                      (float)ps.joints[i].offset[1],
                                                      (float)ps.joints[i].offset[2]);
            }
            r = marey_asset_build_skeleton(asset, rest, error);
            if (r) mareyi_error_where(error, name, NULL, motion.line, motion.col);
        }
    }
    if (r == MAREY_OK) r = parse_motion(&ps);
    if (r != MAREY_OK) {
        marey_asset_free(asset);
        return r;
    }
    *out_asset = asset;
    return MAREY_OK;
}

marey_result marey_bvh_load_file(const char *path, const marey_load_options *options,
                                 marey_asset **out_asset, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (error) {
        memset(error, 0, sizeof *error);
        error->byte_offset = UINT64_MAX;
    }
    if (!path || !out_asset)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "marey_bvh_load_file: NULL path or out_asset");
    *out_asset = NULL;
    size_t limit = options && options->memory_limit ? options->memory_limit : DEFAULT_MEMORY_LIMIT;
    marey_buffer text;
    marey_result r = mareyi_file_read(path, options ? &options->allocator : NULL, limit, &text, error);
    if (r) return r;
    r = marey_bvh_load_memory(text.data, text.size, path, options, out_asset, error);
    marey_buffer_free(&text);
    return r;
}
