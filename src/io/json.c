/* marey's JSON reader and writer (json.h). */
#define _GNU_SOURCE /* strtod_l, newlocale: numbers in the C locale whatever the process's */
#include "json.h"

#include "services.h"

#include <float.h>
#include <limits.h>
#include <locale.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__APPLE__)
#include <xlocale.h>
#endif

/* own: which parts are allocations of their own (the rest live in the value's block, or
 * are borrowed). */
#define OWN_KEY 1u
#define OWN_STRING 2u

/* ---- the parser -------------------------------------------------------------------------- */

typedef struct parser {
    const unsigned char *s;
    size_t n, i;
    const marey_allocator *allocator;
    size_t held, limit; /* bytes held now; the memory limit (0: none) */
    uint32_t max_depth;
    const char *depth_name;
    const char *file;
    marey_error *error;
    bool failed;
    marey_result result;
    /* Elements of the open arrays and objects, innermost last. */
    mareyi_json **stack;
    size_t stack_n, stack_cap;
    /* Decoded keys of the open objects and the string being read, innermost last. */
    char *chars;
    size_t chars_n, chars_cap;
    locale_t c_locale; /* made on the first number that needs strtod; 0: not yet */
} parser;

static void fail_v(parser *p, marey_result r, size_t at, const char *fmt, va_list ap)
{
    if (p->failed) return;
    p->failed = true;
    p->result = r;
    if (!p->error) return;
    mareyi_vfail(p->error, r, fmt, ap);
    uint32_t line, col;
    mareyi_line_column((const char *)p->s, p->n, at, &line, &col);
    mareyi_error_where(p->error, p->file ? p->file : "", "", line, col);
    p->error->byte_offset = at;
}

static void fail(parser *p, marey_result r, size_t at, const char *fmt, ...) MAREYI_PRINTF(4, 5);
static void fail(parser *p, marey_result r, size_t at, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fail_v(p, r, at, fmt, ap);
    va_end(ap);
}

static bool over_limit(parser *p, size_t extra)
{
    if (!p->limit || (extra <= p->limit && p->held <= p->limit - extra)) return false;
    fail(p, MAREY_ERROR_LIMIT, p->i, "the JSON needs more than the memory limit of %zu bytes", p->limit);
    return true;
}

static void *p_alloc(parser *p, size_t size)
{
    if (over_limit(p, size)) return NULL;
    void *m = marey_alloc(p->allocator, size);
    if (!m) {
        fail(p, MAREY_ERROR_OUT_OF_MEMORY, p->i, "out of memory reading the JSON");
        return NULL;
    }
    p->held += size;
    return m;
}

/* Grows *buf (of *cap elements of `elem` bytes) to hold `need`. */
static bool p_grow(parser *p, void **buf, size_t *cap, size_t need, size_t elem)
{
    if (need <= *cap) return true;
    size_t c = *cap ? *cap : 16;
    while (c < need) {
        if (c > SIZE_MAX / 2 / elem) {
            fail(p, MAREY_ERROR_LIMIT, p->i, "the JSON is too large");
            return false;
        }
        c *= 2;
    }
    if (over_limit(p, (c - *cap) * elem)) return false;
    void *m = marey_realloc(p->allocator, *buf, *cap * elem, c * elem);
    if (!m) {
        fail(p, MAREY_ERROR_OUT_OF_MEMORY, p->i, "out of memory reading the JSON");
        return false;
    }
    p->held += (c - *cap) * elem;
    *buf = m;
    *cap = c;
    return true;
}

static bool push_chars(parser *p, const void *src, size_t len)
{
    if (!len) return true;
    if (len > SIZE_MAX - p->chars_n - 1) {
        fail(p, MAREY_ERROR_LIMIT, p->i, "the JSON is too large");
        return false;
    }
    if (!p_grow(p, (void **)&p->chars, &p->chars_cap, p->chars_n + len, 1)) return false;
    memcpy(p->chars + p->chars_n, src, len);
    p->chars_n += len;
    return true;
}

/* A value of `type` whose block holds the key chars[key_off..+key_len) (NUL-terminated;
 * none when key_off is SIZE_MAX) and the string chars[str_off..+str_len). */
static mareyi_json *make(parser *p, uint8_t type, size_t key_off, size_t key_len, size_t str_off,
                         size_t str_len)
{
    size_t size = sizeof(mareyi_json);
    if (key_off != SIZE_MAX) size += key_len + 1;
    if (type == MAREYI_JSON_STRING) size += str_len + 1;
    mareyi_json *v = p_alloc(p, size);
    if (!v) return NULL;
    memset(v, 0, sizeof *v);
    v->type = type;
    v->allocator = p->allocator;
    v->block_size = size;
    char *tail = (char *)(v + 1);
    if (key_off != SIZE_MAX) {
        if (key_len) memcpy(tail, p->chars + key_off, key_len);
        tail[key_len] = '\0';
        v->key = tail;
        tail += key_len + 1;
    }
    if (type == MAREYI_JSON_STRING) {
        if (str_len) memcpy(tail, p->chars + str_off, str_len);
        tail[str_len] = '\0';
        v->string = tail;
        v->string_size = str_len;
    }
    return v;
}

static void skip_space(parser *p)
{
    while (p->i < p->n) {
        unsigned char c = p->s[p->i];
        if (c != ' ' && c != '\t' && c != '\n' && c != '\r') break;
        p->i++;
    }
}

static int hex_digit(unsigned char c)
{
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* Four hex digits at s[at..); -1 when they are not. */
static long hex4(const parser *p, size_t at)
{
    if (at > p->n || p->n - at < 4) return -1;
    long v = 0;
    for (size_t k = 0; k < 4; k++) {
        int d = hex_digit(p->s[at + k]);
        if (d < 0) return -1;
        v = v * 16 + d;
    }
    return v;
}

/* The length of the well-formed UTF-8 sequence at s[i] (its first byte >= 0x80), 0 when
 * it is not one (RFC 3629 §4: no overlong forms, no surrogates, nothing past U+10FFFF). */
static size_t utf8_length(const unsigned char *s, size_t i, size_t n)
{
    unsigned char c = s[i];
    size_t len;
    unsigned char lo = 0x80, hi = 0xBF;
    if (c >= 0xC2 && c <= 0xDF)
        len = 2;
    else if (c >= 0xE0 && c <= 0xEF) {
        len = 3;
        if (c == 0xE0) lo = 0xA0;
        if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
        len = 4;
        if (c == 0xF0) lo = 0x90;
        if (c == 0xF4) hi = 0x8F;
    } else
        return 0;
    if (n - i < len) return 0;
    if (s[i + 1] < lo || s[i + 1] > hi) return 0;
    for (size_t k = 2; k < len; k++)
        if (s[i + k] < 0x80 || s[i + k] > 0xBF) return 0;
    return len;
}

/* Reads the string whose '"' is at s[i] and pushes its decoded bytes onto chars:
 * *off, *len. */
static bool read_string(parser *p, size_t *off, size_t *len)
{
    size_t start = p->i;
    p->i++;
    *off = p->chars_n;
    for (;;) {
        size_t run = p->i;
        while (p->i < p->n) {
            unsigned char c = p->s[p->i];
            if (c == '"' || c == '\\' || c < 0x20 || c >= 0x80) break;
            p->i++;
        }
        if (p->i > run && !push_chars(p, p->s + run, p->i - run)) return false;
        if (p->i >= p->n) {
            fail(p, MAREY_ERROR_PARSE, start, "invalid JSON: the string is not closed");
            return false;
        }
        unsigned char c = p->s[p->i];
        if (c == '"') {
            p->i++;
            *len = p->chars_n - *off;
            return true;
        }
        if (c < 0x20) {
            fail(p, MAREY_ERROR_PARSE, p->i,
                 "invalid JSON: control character 0x%02x in a string (it must be escaped)", c);
            return false;
        }
        if (c >= 0x80) {
            size_t l = utf8_length(p->s, p->i, p->n);
            if (!l) {
                fail(p, MAREY_ERROR_PARSE, p->i, "invalid JSON: the text is not valid UTF-8");
                return false;
            }
            if (!push_chars(p, p->s + p->i, l)) return false;
            p->i += l;
            continue;
        }
        /* An escape. */
        size_t at = p->i;
        if (p->i + 1 >= p->n) {
            fail(p, MAREY_ERROR_PARSE, start, "invalid JSON: the string is not closed");
            return false;
        }
        unsigned char e = p->s[p->i + 1];
        char out;
        switch (e) {
        case '"': out = '"'; break;
        case '\\': out = '\\'; break;
        case '/': out = '/'; break;
        case 'b': out = '\b'; break;
        case 'f': out = '\f'; break;
        case 'n': out = '\n'; break;
        case 'r': out = '\r'; break;
        case 't': out = '\t'; break;
        case 'u': out = 0; break;
        default:
            fail(p, MAREY_ERROR_PARSE, at, "invalid JSON: unknown escape \\%c in a string",
                 e >= 0x20 && e < 0x7F ? (char)e : '?');
            return false;
        }
        if (e != 'u') {
            p->i += 2;
            if (!push_chars(p, &out, 1)) return false;
            continue;
        }
        long u = hex4(p, p->i + 2);
        if (u < 0) {
            fail(p, MAREY_ERROR_PARSE, at, "invalid JSON: \\u needs four hex digits");
            return false;
        }
        p->i += 6;
        unsigned long cp = (unsigned long)u;
        if (u >= 0xDC00 && u <= 0xDFFF) {
            fail(p, MAREY_ERROR_PARSE, at, "invalid JSON: a lone low surrogate \\u%04lX", cp);
            return false;
        }
        if (u >= 0xD800 && u <= 0xDBFF) {
            long lo = p->i + 1 < p->n && p->s[p->i] == '\\' && p->s[p->i + 1] == 'u' ? hex4(p, p->i + 2) : -1;
            if (lo < 0xDC00 || lo > 0xDFFF) {
                fail(p, MAREY_ERROR_PARSE, at,
                     "invalid JSON: a high surrogate \\u%04lX not followed by a low one", cp);
                return false;
            }
            p->i += 6;
            cp = 0x10000 + ((cp - 0xD800) << 10) + ((unsigned long)lo - 0xDC00);
        }
        unsigned char b[4];
        size_t bl;
        if (cp < 0x80) {
            b[0] = (unsigned char)cp;
            bl = 1;
        } else if (cp < 0x800) {
            b[0] = (unsigned char)(0xC0 | (cp >> 6));
            b[1] = (unsigned char)(0x80 | (cp & 0x3F));
            bl = 2;
        } else if (cp < 0x10000) {
            b[0] = (unsigned char)(0xE0 | (cp >> 12));
            b[1] = (unsigned char)(0x80 | ((cp >> 6) & 0x3F));
            b[2] = (unsigned char)(0x80 | (cp & 0x3F));
            bl = 3;
        } else {
            b[0] = (unsigned char)(0xF0 | (cp >> 18));
            b[1] = (unsigned char)(0x80 | ((cp >> 12) & 0x3F));
            b[2] = (unsigned char)(0x80 | ((cp >> 6) & 0x3F));
            b[3] = (unsigned char)(0x80 | (cp & 0x3F));
            bl = 4;
        }
        if (!push_chars(p, b, bl)) return false;
    }
}

static const double pow10_exact[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                       1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                       1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/* The number at s[i] (RFC 8259 §6 grammar), as strtod reads it in the C locale. */
static bool read_number(parser *p, double *out)
{
    size_t start = p->i, i = p->i, n = p->n;
    const unsigned char *s = p->s;
    bool neg = false;
    if (i < n && s[i] == '-') {
        neg = true;
        i++;
    }
    if (i >= n || s[i] < '0' || s[i] > '9') {
        fail(p, MAREY_ERROR_PARSE, i, "invalid JSON: expected a digit");
        return false;
    }
    /* Significant digits as an integer while they fit 15 digits exactly; past that (or
     * with an exponent beyond the exact powers of ten) strtod decides. */
    uint64_t mant = 0;
    int digits = 0, frac = 0;
    if (s[i] == '0') {
        i++;
        if (i < n && s[i] >= '0' && s[i] <= '9') {
            fail(p, MAREY_ERROR_PARSE, start, "invalid JSON: a number with a leading zero");
            return false;
        }
    } else {
        while (i < n && s[i] >= '0' && s[i] <= '9') {
            if (digits < 19) mant = mant * 10 + (uint64_t)(s[i] - '0');
            digits++;
            i++;
        }
    }
    if (i < n && s[i] == '.') {
        i++;
        if (i >= n || s[i] < '0' || s[i] > '9') {
            fail(p, MAREY_ERROR_PARSE, i, "invalid JSON: expected a digit after the decimal point");
            return false;
        }
        while (i < n && s[i] >= '0' && s[i] <= '9') {
            if (digits || s[i] != '0') {
                if (digits < 19) mant = mant * 10 + (uint64_t)(s[i] - '0');
                digits++;
            }
            frac++;
            i++;
        }
    }
    long exp10 = 0;
    bool exp_big = false;
    if (i < n && (s[i] == 'e' || s[i] == 'E')) {
        i++;
        bool eneg = false;
        if (i < n && (s[i] == '+' || s[i] == '-')) eneg = s[i++] == '-';
        if (i >= n || s[i] < '0' || s[i] > '9') {
            fail(p, MAREY_ERROR_PARSE, i, "invalid JSON: expected a digit in the exponent");
            return false;
        }
        while (i < n && s[i] >= '0' && s[i] <= '9') {
            if (exp10 < 100000)
                exp10 = exp10 * 10 + (s[i] - '0');
            else
                exp_big = true;
            i++;
        }
        if (eneg) exp10 = -exp10;
    }
    p->i = i;
    /* Exact: a mantissa below 10^15 (< 2^53) and a power of ten that is exact in a
     * double make one correctly rounded IEEE operation (with no excess precision). */
#if FLT_EVAL_METHOD == 0
    long e = exp10 - frac;
    if (!exp_big && digits <= 15 && e >= -22 && e <= 22) {
        double v = (double)mant;
        v = e < 0 ? v / pow10_exact[-e] : v * pow10_exact[e];
        *out = neg ? -v : v;
        return true;
    }
#endif
    size_t len = i - start, mark = p->chars_n;
    if (!push_chars(p, s + start, len) || !push_chars(p, "", 1)) return false;
    if (!p->c_locale) {
        p->c_locale = newlocale(LC_NUMERIC_MASK, "C", (locale_t)0);
        if (!p->c_locale) {
            fail(p, MAREY_ERROR_OUT_OF_MEMORY, start, "out of memory reading the JSON");
            return false;
        }
    }
    char *end = NULL;
    double v = strtod_l(p->chars + mark, &end, p->c_locale);
    bool whole = end == p->chars + mark + len;
    p->chars_n = mark;
    if (!whole) {
        fail(p, MAREY_ERROR_PARSE, start, "invalid JSON: a number strtod does not read");
        return false;
    }
    if (!isfinite(v)) {
        fail(p, MAREY_ERROR_INVALID_DATA, start, "the number %.*s is too large for a double",
             (int)(len < 40 ? len : 40), (const char *)s + start);
        return false;
    }
    *out = v;
    return true;
}

static bool literal(parser *p, const char *word, size_t len)
{
    if (p->n - p->i < len || memcmp(p->s + p->i, word, len) != 0) {
        fail(p, MAREY_ERROR_PARSE, p->i, "invalid JSON: expected a value");
        return false;
    }
    p->i += len;
    return true;
}

static bool push_value(parser *p, mareyi_json *v)
{
    if (!p_grow(p, (void **)&p->stack, &p->stack_cap, p->stack_n + 1, sizeof *p->stack)) {
        mareyi_json_free(v);
        return false;
    }
    p->stack[p->stack_n++] = v;
    return true;
}

/* Closes the array or object whose elements start at stack[base]. */
static mareyi_json *close_container(parser *p, uint8_t type, size_t base, size_t key_off, size_t key_len)
{
    size_t count = p->stack_n - base;
    if (count > INT_MAX) {
        fail(p, MAREY_ERROR_LIMIT, p->i, "an array or object with more than %d elements", INT_MAX);
        return NULL;
    }
    mareyi_json **items = NULL;
    if (count) {
        items = p_alloc(p, count * sizeof *items);
        if (!items) return NULL;
    }
    mareyi_json *v = make(p, type, key_off, key_len, 0, 0);
    if (!v) {
        if (items) {
            marey_free(p->allocator, items, count * sizeof *items);
            p->held -= count * sizeof *items;
        }
        return NULL;
    }
    if (count) memcpy(items, p->stack + base, count * sizeof *items);
    v->items = items;
    v->count = v->capacity = (int)count;
    p->stack_n = base;
    return v;
}

/* The value at s[i] (after blanks), at nesting `depth` (0: the root), with the member
 * name chars[key_off..+key_len) (key_off SIZE_MAX: none). */
static mareyi_json *read_value(parser *p, uint32_t depth, size_t key_off, size_t key_len)
{
    if (p->i >= p->n) {
        fail(p, MAREY_ERROR_PARSE, p->i, "invalid JSON: expected a value, found the end of the text");
        return NULL;
    }
    unsigned char c = p->s[p->i];
    switch (c) {
    case '"': {
        size_t off, len;
        if (!read_string(p, &off, &len)) return NULL;
        mareyi_json *v = make(p, MAREYI_JSON_STRING, key_off, key_len, off, len);
        p->chars_n = off;
        return v;
    }
    case 't':
        return literal(p, "true", 4) ? make(p, MAREYI_JSON_TRUE, key_off, key_len, 0, 0) : NULL;
    case 'f':
        return literal(p, "false", 5) ? make(p, MAREYI_JSON_FALSE, key_off, key_len, 0, 0) : NULL;
    case 'n':
        return literal(p, "null", 4) ? make(p, MAREYI_JSON_NULL, key_off, key_len, 0, 0) : NULL;
    case '[':
    case '{': {
        if (depth + 1 > p->max_depth) {
            fail(p, MAREY_ERROR_LIMIT, p->i, "nested deeper than %u arrays and objects%s%s%s", p->max_depth,
                 p->depth_name ? " (" : "", p->depth_name ? p->depth_name : "", p->depth_name ? ")" : "");
            return NULL;
        }
        bool obj = c == '{';
        char close = obj ? '}' : ']';
        size_t base = p->stack_n;
        p->i++;
        skip_space(p);
        if (p->i < p->n && p->s[p->i] == close) {
            p->i++;
            return close_container(p, obj ? MAREYI_JSON_OBJECT : MAREYI_JSON_ARRAY, base, key_off, key_len);
        }
        for (;;) {
            size_t koff = SIZE_MAX, klen = 0;
            if (obj) {
                if (p->i >= p->n || p->s[p->i] != '"') {
                    fail(p, MAREY_ERROR_PARSE, p->i, "invalid JSON: expected a member name in quotes");
                    return NULL;
                }
                if (!read_string(p, &koff, &klen)) return NULL;
                skip_space(p);
                if (p->i >= p->n || p->s[p->i] != ':') {
                    fail(p, MAREY_ERROR_PARSE, p->i, "invalid JSON: expected ':' after the member name");
                    return NULL;
                }
                p->i++;
                skip_space(p);
            }
            mareyi_json *v = read_value(p, depth + 1, koff, klen);
            if (obj) p->chars_n = koff;
            if (!v || !push_value(p, v)) return NULL;
            skip_space(p);
            if (p->i < p->n && p->s[p->i] == ',') {
                p->i++;
                skip_space(p);
                continue;
            }
            if (p->i < p->n && p->s[p->i] == close) {
                p->i++;
                return close_container(p, obj ? MAREYI_JSON_OBJECT : MAREYI_JSON_ARRAY, base, key_off, key_len);
            }
            fail(p, MAREY_ERROR_PARSE, p->i, "invalid JSON: expected ',' or '%c'", close);
            return NULL;
        }
    }
    default:
        if (c == '-' || (c >= '0' && c <= '9')) {
            double d;
            if (!read_number(p, &d)) return NULL;
            mareyi_json *v = make(p, MAREYI_JSON_NUMBER, key_off, key_len, 0, 0);
            if (v) v->number = d;
            return v;
        }
        fail(p, MAREY_ERROR_PARSE, p->i, "invalid JSON: expected a value");
        return NULL;
    }
}

marey_result mareyi_json_parse(const char *text, size_t size, const mareyi_json_options *options,
                               mareyi_json **out_root, marey_error *error)
{
    if (out_root) *out_root = NULL;
    mareyi_json_options o = {0};
    if (options) o = *options;
    if (!text || !out_root) {
        marey_result r = mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no JSON text");
        if (error) mareyi_error_where(error, o.file ? o.file : "", "", 0, 0);
        return r;
    }
    size_t max_size = o.max_size ? o.max_size : MAREYI_FILE_MAX_DEFAULT;
    if (size > max_size) {
        marey_result r = mareyi_fail(error, MAREY_ERROR_LIMIT,
                                     "the JSON text has %zu bytes, more than the limit of %zu", size,
                                     max_size);
        if (error) mareyi_error_where(error, o.file ? o.file : "", "", 0, 0);
        return r;
    }
    parser p;
    memset(&p, 0, sizeof p);
    p.s = (const unsigned char *)text;
    p.n = size;
    p.allocator = o.allocator;
    p.limit = o.memory_limit;
    p.max_depth = o.max_depth ? o.max_depth : MAREYI_JSON_MAX_DEPTH_DEFAULT;
    if (p.max_depth > MAREYI_JSON_MAX_DEPTH_CAP) p.max_depth = MAREYI_JSON_MAX_DEPTH_CAP;
    p.depth_name = o.depth_name;
    p.file = o.file;
    p.error = error;
    mareyi_json *root = NULL;
    if (size >= 3 && memcmp(text, "\xEF\xBB\xBF", 3) == 0) {
        fail(&p, MAREY_ERROR_PARSE, 0, "invalid JSON: the text starts with a byte order mark");
    } else {
        skip_space(&p);
        root = read_value(&p, 0, SIZE_MAX, 0);
        if (root) {
            skip_space(&p);
            if (p.i < p.n) {
                fail(&p, MAREY_ERROR_PARSE, p.i, "invalid JSON: text after the end of the value");
                mareyi_json_free(root);
                root = NULL;
            }
        }
    }
    for (size_t k = 0; k < p.stack_n; k++) mareyi_json_free(p.stack[k]);
    marey_free(p.allocator, p.stack, p.stack_cap * sizeof *p.stack);
    marey_free(p.allocator, p.chars, p.chars_cap);
    if (p.c_locale) freelocale(p.c_locale);
    if (!root) return p.result ? p.result : MAREY_ERROR_PARSE;
    *out_root = root;
    return MAREY_OK;
}

void mareyi_json_free(mareyi_json *v)
{
    if (!v) return;
    for (int k = 0; k < v->count; k++) mareyi_json_free(v->items[k]);
    const marey_allocator *a = v->allocator;
    if (v->items) marey_free(a, v->items, (size_t)v->capacity * sizeof *v->items);
    if (v->own & OWN_KEY) marey_free(a, (void *)v->key, strlen(v->key) + 1);
    if (v->own & OWN_STRING) marey_free(a, (void *)v->string, v->string_size + 1);
    marey_free(a, v, v->block_size);
}

/* ---- reading ------------------------------------------------------------------------------ */

mareyi_json *mareyi_json_get(const mareyi_json *obj, const char *key)
{
    if (!obj || obj->type != MAREYI_JSON_OBJECT || !key) return NULL;
    for (int k = obj->count; k-- > 0;)
        if (strcmp(obj->items[k]->key, key) == 0) return obj->items[k];
    return NULL;
}

mareyi_json *mareyi_json_at(const mareyi_json *v, size_t index)
{
    if (!v || (v->type != MAREYI_JSON_ARRAY && v->type != MAREYI_JSON_OBJECT)) return NULL;
    return index < (size_t)v->count ? v->items[index] : NULL;
}

int mareyi_json_size(const mareyi_json *v)
{
    return v && (v->type == MAREYI_JSON_ARRAY || v->type == MAREYI_JSON_OBJECT) ? v->count : 0;
}

/* ---- building ----------------------------------------------------------------------------- */

static mareyi_json *new_value(const marey_allocator *a, uint8_t type)
{
    mareyi_json *v = marey_alloc(a, sizeof *v);
    if (!v) return NULL;
    memset(v, 0, sizeof *v);
    v->type = type;
    v->allocator = a;
    v->block_size = sizeof *v;
    return v;
}

mareyi_json *mareyi_json_new_null(const marey_allocator *allocator) { return new_value(allocator, MAREYI_JSON_NULL); }

mareyi_json *mareyi_json_new_bool(const marey_allocator *allocator, bool b)
{
    return new_value(allocator, b ? MAREYI_JSON_TRUE : MAREYI_JSON_FALSE);
}

mareyi_json *mareyi_json_new_number(const marey_allocator *allocator, double d)
{
    mareyi_json *v = new_value(allocator, MAREYI_JSON_NUMBER);
    if (v) v->number = d;
    return v;
}

mareyi_json *mareyi_json_new_string(const marey_allocator *allocator, const char *s)
{
    if (!s) s = "";
    size_t len = strlen(s);
    if (len > SIZE_MAX - sizeof(mareyi_json) - 1) return NULL;
    mareyi_json *v = marey_alloc(allocator, sizeof *v + len + 1);
    if (!v) return NULL;
    memset(v, 0, sizeof *v);
    v->type = MAREYI_JSON_STRING;
    v->allocator = allocator;
    v->block_size = sizeof *v + len + 1;
    char *t = (char *)(v + 1);
    memcpy(t, s, len + 1);
    v->string = t;
    v->string_size = len;
    return v;
}

mareyi_json *mareyi_json_new_string_ref(const marey_allocator *allocator, const char *s)
{
    mareyi_json *v = new_value(allocator, MAREYI_JSON_STRING);
    if (!v) return NULL;
    v->string = s ? s : "";
    v->string_size = strlen(v->string);
    return v;
}

mareyi_json *mareyi_json_new_array(const marey_allocator *allocator) { return new_value(allocator, MAREYI_JSON_ARRAY); }

mareyi_json *mareyi_json_new_object(const marey_allocator *allocator) { return new_value(allocator, MAREYI_JSON_OBJECT); }

static bool add_item(mareyi_json *c, mareyi_json *item)
{
    if (c->count == c->capacity) {
        if (c->capacity > INT_MAX / 2) return false;
        int cap = c->capacity ? c->capacity * 2 : 4;
        mareyi_json **m = marey_realloc(c->allocator, c->items, (size_t)c->capacity * sizeof *m,
                                        (size_t)cap * sizeof *m);
        if (!m) return false;
        c->items = m;
        c->capacity = cap;
    }
    c->items[c->count++] = item;
    return true;
}

bool mareyi_json_append(mareyi_json *array, mareyi_json *item)
{
    if (!array || array->type != MAREYI_JSON_ARRAY || !item || item->key) return false;
    return add_item(array, item);
}

bool mareyi_json_put(mareyi_json *obj, const char *key, mareyi_json *item)
{
    if (!obj || obj->type != MAREYI_JSON_OBJECT || !key || !item || item->key) return false;
    size_t len = strlen(key);
    char *k = marey_alloc(obj->allocator, len + 1);
    if (!k) return false;
    memcpy(k, key, len + 1);
    item->key = k;
    item->own |= OWN_KEY;
    if (add_item(obj, item)) return true;
    item->key = NULL;
    item->own &= (uint8_t)~OWN_KEY;
    marey_free(obj->allocator, k, len + 1);
    return false;
}

static mareyi_json *put_new(mareyi_json *obj, const char *key, mareyi_json *item)
{
    if (!obj || !item || !mareyi_json_put(obj, key, item)) {
        mareyi_json_free(item);
        return NULL;
    }
    return item;
}

mareyi_json *mareyi_json_put_number(mareyi_json *obj, const char *key, double d)
{
    return obj ? put_new(obj, key, mareyi_json_new_number(obj->allocator, d)) : NULL;
}

mareyi_json *mareyi_json_put_string(mareyi_json *obj, const char *key, const char *s)
{
    return obj ? put_new(obj, key, mareyi_json_new_string(obj->allocator, s)) : NULL;
}

mareyi_json *mareyi_json_put_array(mareyi_json *obj, const char *key)
{
    return obj ? put_new(obj, key, mareyi_json_new_array(obj->allocator)) : NULL;
}

mareyi_json *mareyi_json_put_object(mareyi_json *obj, const char *key)
{
    return obj ? put_new(obj, key, mareyi_json_new_object(obj->allocator)) : NULL;
}

/* ---- printing ----------------------------------------------------------------------------- */

/* snprintf's text of d with `digits` significant digits, its decimal point made '.'
 * whatever the locale (any run of bytes that is not a digit, sign or exponent is the
 * locale's decimal point). */
static void format_double(char *buf, size_t size, double d, int digits)
{
    char raw[64];
    snprintf(raw, sizeof raw, "%.*g", digits, d);
    size_t o = 0;
    for (size_t k = 0; raw[k] && o + 1 < size;) {
        char c = raw[k];
        if ((c >= '0' && c <= '9') || c == '-' || c == '+' || c == 'e') {
            buf[o++] = c;
            k++;
        } else {
            buf[o++] = '.';
            while (raw[k] && !((raw[k] >= '0' && raw[k] <= '9') || raw[k] == '-' || raw[k] == '+' ||
                               raw[k] == 'e'))
                k++;
        }
    }
    buf[o] = '\0';
}

static void print_number(double d, mareyi_strbuf *out, locale_t *loc)
{
    char buf[64];
    if (!isfinite(d)) {
        mareyi_strbuf_puts(out, "null"); /* JSON has no infinities or NaN */
        return;
    }
    if (d == 0) {
        mareyi_strbuf_puts(out, signbit(d) ? "-0" : "0");
        return;
    }
    if (fabs(d) < 9007199254740992.0 && d == floor(d)) {
        snprintf(buf, sizeof buf, "%lld", (long long)d);
        mareyi_strbuf_puts(out, buf);
        return;
    }
    if (!*loc) *loc = newlocale(LC_NUMERIC_MASK, "C", (locale_t)0);
    for (int digits = 15; digits <= 17; digits++) {
        format_double(buf, sizeof buf, d, digits);
        if (digits == 17 || (*loc && strtod_l(buf, NULL, *loc) == d)) break;
    }
    mareyi_strbuf_puts(out, buf);
}

static void print_string(const char *s, size_t len, mareyi_strbuf *out)
{
    mareyi_strbuf_putc(out, '"');
    size_t run = 0;
    for (size_t k = 0; k < len; k++) {
        unsigned char c = (unsigned char)s[k];
        if (c >= 0x20 && c != '"' && c != '\\') continue;
        mareyi_strbuf_append(out, s + run, k - run);
        run = k + 1;
        char esc[8];
        switch (c) {
        case '"': mareyi_strbuf_puts(out, "\\\""); break;
        case '\\': mareyi_strbuf_puts(out, "\\\\"); break;
        case '\b': mareyi_strbuf_puts(out, "\\b"); break;
        case '\f': mareyi_strbuf_puts(out, "\\f"); break;
        case '\n': mareyi_strbuf_puts(out, "\\n"); break;
        case '\r': mareyi_strbuf_puts(out, "\\r"); break;
        case '\t': mareyi_strbuf_puts(out, "\\t"); break;
        default:
            snprintf(esc, sizeof esc, "\\u%04x", c);
            mareyi_strbuf_puts(out, esc);
            break;
        }
    }
    mareyi_strbuf_append(out, s + run, len - run);
    mareyi_strbuf_putc(out, '"');
}

static void indent_to(mareyi_strbuf *out, uint32_t depth)
{
    for (uint32_t k = 0; k < depth; k++) mareyi_strbuf_putc(out, '\t');
}

static void print_value(const mareyi_json *v, bool indent, uint32_t depth, mareyi_strbuf *out,
                        locale_t *loc)
{
    switch (v->type) {
    case MAREYI_JSON_NULL: mareyi_strbuf_puts(out, "null"); break;
    case MAREYI_JSON_FALSE: mareyi_strbuf_puts(out, "false"); break;
    case MAREYI_JSON_TRUE: mareyi_strbuf_puts(out, "true"); break;
    case MAREYI_JSON_NUMBER: print_number(v->number, out, loc); break;
    case MAREYI_JSON_STRING: print_string(v->string, v->string_size, out); break;
    case MAREYI_JSON_ARRAY:
        mareyi_strbuf_putc(out, '[');
        for (int k = 0; k < v->count && !out->failed; k++) {
            if (k) mareyi_strbuf_puts(out, indent ? ", " : ",");
            print_value(v->items[k], indent, depth + 1, out, loc);
        }
        mareyi_strbuf_putc(out, ']');
        break;
    case MAREYI_JSON_OBJECT:
        mareyi_strbuf_putc(out, '{');
        if (indent) mareyi_strbuf_putc(out, '\n');
        for (int k = 0; k < v->count && !out->failed; k++) {
            const mareyi_json *m = v->items[k];
            if (indent) indent_to(out, depth + 1);
            print_string(m->key ? m->key : "", m->key ? strlen(m->key) : 0, out);
            mareyi_strbuf_puts(out, indent ? ":\t" : ":");
            print_value(m, indent, depth + 1, out, loc);
            if (k + 1 < v->count) mareyi_strbuf_putc(out, ',');
            if (indent) mareyi_strbuf_putc(out, '\n');
        }
        if (indent) indent_to(out, depth);
        mareyi_strbuf_putc(out, '}');
        break;
    default: break;
    }
}

bool mareyi_json_print(const mareyi_json *v, bool indent, mareyi_strbuf *out)
{
    if (!out) return false;
    locale_t loc = (locale_t)0;
    if (v)
        print_value(v, indent, 0, out, &loc);
    else
        mareyi_strbuf_puts(out, "null");
    if (loc) freelocale(loc);
    return !out->failed;
}
