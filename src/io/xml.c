/* marey's XML reader (xml.h): one pass over the text, no tree, no recursion. */
#include "xml.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* A growable byte buffer from the parser's allocator. */
typedef struct xbuf {
    char *data;
    size_t size, cap;
} xbuf;

typedef struct parser {
    const char *text, *end, *p;
    const mareyi_xml_options *o;
    marey_error *error;
    size_t held; /* bytes allocated now */
    uint32_t depth, max_depth;
    /* Position cache: `counted` is where line counting has reached, on line `line`
     * that starts at `line_start`. Positions are asked for in increasing order. */
    const char *counted, *line_start;
    uint32_t line;
    xbuf names;    /* the open elements' names, NUL-terminated, one after the other */
    xbuf stack;    /* size_t offsets into names, one per open element */
    xbuf strs;     /* the current tag's attribute names and values, NUL-terminated */
    xbuf offs;     /* size_t offsets into strs: name, value, ... */
    xbuf ptrs;     /* const char *: the attribute array handed to start */
    marey_result result;
} parser;

static void where(parser *P, const char *at, uint32_t *line, uint32_t *column)
{
    if (at < P->counted) P->counted = P->line_start = P->text, P->line = 1;
    for (const char *q = P->counted; q < at; q++) {
        if (*q == '\n' || (*q == '\r' && (q + 1 >= P->end || q[1] != '\n'))) P->line++, P->line_start = q + 1;
    }
    P->counted = at;
    *line = P->line;
    *column = (uint32_t)(at - P->line_start) + 1;
}

static bool fail(parser *P, const char *at, marey_result r, const char *fmt, ...) MAREYI_PRINTF(4, 5);
static bool fail(parser *P, const char *at, marey_result r, const char *fmt, ...)
{
    if (P->result != MAREY_OK) return false;
    P->result = r;
    va_list ap;
    va_start(ap, fmt);
    mareyi_vfail(P->error, r, fmt, ap);
    va_end(ap);
    uint32_t line, column;
    where(P, at, &line, &column);
    mareyi_error_where(P->error, P->o->file, NULL, line, column);
    if (P->error) P->error->byte_offset = (uint64_t)(at - P->text);
    return false;
}

static bool reserve(parser *P, xbuf *b, size_t extra)
{
    if (b->cap - b->size >= extra) return true;
    if (extra > SIZE_MAX / 4 - b->size) return fail(P, P->p, MAREY_ERROR_LIMIT, "an XML tag is too large");
    size_t need = b->size + extra, cap = b->cap ? b->cap : 64;
    while (cap < need) cap *= 2;
    size_t limit = P->o->memory_limit;
    if (limit && (P->held - b->cap > limit || cap > limit - (P->held - b->cap)))
        return fail(P, P->p, MAREY_ERROR_LIMIT, "the XML reader's memory limit (%zu bytes) is reached", limit);
    char *n = b->data ? (char *)marey_realloc(P->o->allocator, b->data, b->cap, cap)
                      : (char *)marey_alloc(P->o->allocator, cap);
    if (!n) return fail(P, P->p, MAREY_ERROR_OUT_OF_MEMORY, "out of memory reading XML");
    P->held = P->held - b->cap + cap;
    b->data = n;
    b->cap = cap;
    return true;
}

static bool put(parser *P, xbuf *b, const void *bytes, size_t n)
{
    if (!reserve(P, b, n)) return false;
    memcpy(b->data + b->size, bytes, n);
    b->size += n;
    return true;
}

static void release(parser *P, xbuf *b)
{
    if (b->data) marey_free(P->o->allocator, b->data, b->cap);
    b->data = NULL;
    b->size = b->cap = 0;
}

static bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }
static bool name_start(char c)
{
    unsigned char u = (unsigned char)c;
    return (u >= 'a' && u <= 'z') || (u >= 'A' && u <= 'Z') || u == '_' || u == ':' || u >= 0x80;
}
static bool name_char(char c) { return name_start(c) || (c >= '0' && c <= '9') || c == '-' || c == '.'; }

static bool skip_space(parser *P)
{
    const char *s = P->p;
    while (P->p < P->end && is_space(*P->p)) P->p++;
    return P->p > s;
}

static bool starts(const parser *P, const char *s)
{
    size_t n = strlen(s);
    return (size_t)(P->end - P->p) >= n && !memcmp(P->p, s, n);
}

/* Moves past the first `s` from p on; false when there is none. */
static bool skip_past(parser *P, const char *s)
{
    size_t n = strlen(s);
    for (const char *q = P->p; (size_t)(P->end - q) >= n; q++)
        if (*q == s[0] && !memcmp(q, s, n)) {
            P->p = q + n;
            return true;
        }
    return false;
}

/* The whole text is UTF-8 with only the characters XML 1.0 allows (§2.2). */
static bool check_characters(parser *P)
{
    const unsigned char *q = (const unsigned char *)P->text, *e = (const unsigned char *)P->end;
    while (q < e) {
        unsigned c = *q;
        if (c >= 0x20 && c < 0x80) {
            q++;
            continue;
        }
        if (c < 0x20) {
            if (c == '\t' || c == '\n' || c == '\r') {
                q++;
                continue;
            }
            return fail(P, (const char *)q, MAREY_ERROR_PARSE, "control character 0x%02X is not allowed in XML", c);
        }
        int n = c >= 0xF0 ? 3 : c >= 0xE0 ? 2 : c >= 0xC2 ? 1 : -1;
        if (n < 0 || c > 0xF4 || e - q <= n) goto bad;
        unsigned cp = c & (0x3Fu >> n);
        for (int i = 1; i <= n; i++) {
            if ((q[i] & 0xC0) != 0x80) goto bad;
            cp = (cp << 6) | (q[i] & 0x3Fu);
        }
        if ((n == 2 && cp < 0x800) || (n == 3 && (cp < 0x10000 || cp > 0x10FFFF)) ||
            (cp >= 0xD800 && cp <= 0xDFFF))
            goto bad;
        if (cp == 0xFFFE || cp == 0xFFFF)
            return fail(P, (const char *)q, MAREY_ERROR_PARSE, "U+%04X is not a character XML allows", cp);
        q += n + 1;
        continue;
    bad:
        return fail(P, (const char *)q, MAREY_ERROR_PARSE, "invalid UTF-8");
    }
    return true;
}

/* A name at p, copied NUL-terminated onto b; false (an error) when there is none. */
static bool read_name(parser *P, xbuf *b, const char *what)
{
    const char *s = P->p;
    if (P->p >= P->end || !name_start(*P->p)) {
        if (P->p >= P->end) return fail(P, P->p, MAREY_ERROR_PARSE, "the text ends where %s was expected", what);
        return fail(P, P->p, MAREY_ERROR_PARSE, "expected %s, found '%c'", what, *P->p);
    }
    while (P->p < P->end && name_char(*P->p)) P->p++;
    return put(P, b, s, (size_t)(P->p - s)) && put(P, b, "", 1);
}

static size_t encode_utf8(uint32_t cp, char out[4])
{
    if (cp < 0x80) return out[0] = (char)cp, 1;
    if (cp < 0x800) return out[0] = (char)(0xC0 | (cp >> 6)), out[1] = (char)(0x80 | (cp & 0x3F)), 2;
    if (cp < 0x10000) {
        out[0] = (char)(0xE0 | (cp >> 12));
        out[1] = (char)(0x80 | ((cp >> 6) & 0x3F));
        out[2] = (char)(0x80 | (cp & 0x3F));
        return 3;
    }
    out[0] = (char)(0xF0 | (cp >> 18));
    out[1] = (char)(0x80 | ((cp >> 12) & 0x3F));
    out[2] = (char)(0x80 | ((cp >> 6) & 0x3F));
    out[3] = (char)(0x80 | (cp & 0x3F));
    return 4;
}

/* A reference at p ('&'): its UTF-8 into out (*n bytes). */
static bool read_reference(parser *P, char out[4], size_t *n)
{
    const char *amp = P->p++;
    if (P->p < P->end && *P->p == '#') {
        P->p++;
        bool hex = P->p < P->end && *P->p == 'x';
        if (hex) P->p++;
        uint32_t cp = 0;
        int digits = 0;
        for (; P->p < P->end; P->p++, digits++) {
            char c = *P->p;
            unsigned d;
            if (c >= '0' && c <= '9') d = (unsigned)(c - '0');
            else if (hex && c >= 'a' && c <= 'f') d = (unsigned)(c - 'a' + 10);
            else if (hex && c >= 'A' && c <= 'F') d = (unsigned)(c - 'A' + 10);
            else break;
            cp = cp * (hex ? 16u : 10u) + d;
            if (cp > 0x10FFFF) cp = 0x110000; /* stays out of range without overflowing */
        }
        if (!digits || P->p >= P->end || *P->p != ';')
            return fail(P, amp, MAREY_ERROR_PARSE, "a character reference is &#DIGITS; or &#xHEX;");
        P->p++;
        bool allowed = cp == 0x9 || cp == 0xA || cp == 0xD || (cp >= 0x20 && cp <= 0xD7FF) ||
                       (cp >= 0xE000 && cp <= 0xFFFD) || (cp >= 0x10000 && cp <= 0x10FFFF);
        if (!allowed)
            return fail(P, amp, MAREY_ERROR_PARSE, "the character reference %.*s names no character XML allows",
                        (int)(P->p - amp), amp);
        *n = encode_utf8(cp, out);
        return true;
    }
    static const struct {
        const char *name;
        char c;
    } predefined[] = {{"lt", '<'}, {"gt", '>'}, {"amp", '&'}, {"apos", '\''}, {"quot", '"'}};
    const char *s = P->p;
    while (P->p < P->end && name_char(*P->p)) P->p++;
    size_t len = (size_t)(P->p - s);
    if (!len || !name_start(*s) || P->p >= P->end || *P->p != ';')
        return fail(P, amp, MAREY_ERROR_PARSE, "'&' starts a reference (&name; or &#N;); write &amp; for '&'");
    P->p++;
    for (size_t i = 0; i < sizeof predefined / sizeof *predefined; i++)
        if (strlen(predefined[i].name) == len && !memcmp(predefined[i].name, s, len)) {
            out[0] = predefined[i].c;
            *n = 1;
            return true;
        }
    return fail(P, amp, MAREY_ERROR_PARSE, "undefined entity &%.*s; (only &lt; &gt; &amp; &apos; &quot; are known)",
                (int)len, s);
}

/* A quoted attribute value at p, decoded and normalised onto strs. */
static bool read_value(parser *P, const char *attr_name)
{
    if (P->p >= P->end || (*P->p != '"' && *P->p != '\''))
        return fail(P, P->p, MAREY_ERROR_PARSE, "the value of attribute %s must be quoted", attr_name);
    const char *open = P->p;
    char quote = *P->p++;
    for (;;) {
        const char *s = P->p;
        while (P->p < P->end && *P->p != quote && *P->p != '<' && *P->p != '&' && *P->p != '\t' &&
               *P->p != '\n' && *P->p != '\r')
            P->p++;
        if (!put(P, &P->strs, s, (size_t)(P->p - s))) return false;
        if (P->p >= P->end)
            return fail(P, open, MAREY_ERROR_PARSE, "the value of attribute %s is not closed", attr_name);
        char c = *P->p;
        if (c == quote) {
            P->p++;
            return put(P, &P->strs, "", 1);
        }
        if (c == '<') return fail(P, P->p, MAREY_ERROR_PARSE, "'<' in the value of attribute %s", attr_name);
        if (c == '&') {
            char u[4];
            size_t n = 0;
            if (!read_reference(P, u, &n) || !put(P, &P->strs, u, n)) return false;
            continue;
        }
        if (c == '\r' && P->p + 1 < P->end && P->p[1] == '\n') P->p++;
        P->p++;
        if (!put(P, &P->strs, " ", 1)) return false;
    }
}

static bool call_end(parser *P, const char *tag, const char *name)
{
    if (!P->o->end) return true;
    uint32_t line, column;
    where(P, tag, &line, &column);
    marey_result r = P->o->end(P->o->user, name, line, column);
    if (r != MAREY_OK) return P->result = r, false;
    return true;
}

static bool start_tag(parser *P)
{
    const char *tag = P->p++;
    size_t name_at = P->names.size;
    if (!read_name(P, &P->names, "an element name after '<'")) return false;
    if (P->depth >= P->max_depth)
        return fail(P, tag, MAREY_ERROR_LIMIT, "elements are nested deeper than %u", P->max_depth);
    P->strs.size = P->offs.size = 0;
    size_t count = 0;
    bool empty;
    for (;;) {
        bool space = skip_space(P);
        if (P->p >= P->end)
            return fail(P, tag, MAREY_ERROR_PARSE, "the tag <%s is not closed", P->names.data + name_at);
        if (*P->p == '>') {
            P->p++;
            empty = false;
            break;
        }
        if (*P->p == '/') {
            if (P->p + 1 < P->end && P->p[1] == '>') {
                P->p += 2;
                empty = true;
                break;
            }
            return fail(P, P->p, MAREY_ERROR_PARSE, "expected '/>' in <%s", P->names.data + name_at);
        }
        if (!name_start(*P->p))
            return fail(P, P->p, MAREY_ERROR_PARSE, "expected an attribute, '>' or '/>' in <%s, found '%c'",
                        P->names.data + name_at, *P->p);
        if (!space)
            return fail(P, P->p, MAREY_ERROR_PARSE, "white space is needed before an attribute in <%s",
                        P->names.data + name_at);
        if (count >= MAREYI_XML_MAX_ATTRIBUTES)
            return fail(P, P->p, MAREY_ERROR_LIMIT, "<%s has more than %u attributes", P->names.data + name_at,
                        MAREYI_XML_MAX_ATTRIBUTES);
        const char *attr_at = P->p;
        size_t offs[2] = {P->strs.size, 0};
        if (!read_name(P, &P->strs, "an attribute name")) return false;
        const char *an = P->strs.data + offs[0];
        for (size_t i = 0; i < count; i++) {
            size_t prev;
            memcpy(&prev, P->offs.data + 2 * i * sizeof(size_t), sizeof prev);
            if (!strcmp(P->strs.data + prev, an))
                return fail(P, attr_at, MAREY_ERROR_PARSE, "attribute %s is given twice in <%s", an,
                            P->names.data + name_at);
        }
        skip_space(P);
        if (P->p >= P->end || *P->p != '=')
            return fail(P, P->p, MAREY_ERROR_PARSE, "expected '=' after attribute %s", P->strs.data + offs[0]);
        P->p++;
        skip_space(P);
        offs[1] = P->strs.size;
        /* The name is copied: read_value may move strs. */
        char shown[64];
        snprintf(shown, sizeof shown, "%s", P->strs.data + offs[0]);
        if (!read_value(P, shown) || !put(P, &P->offs, offs, sizeof offs)) return false;
        count++;
    }
    size_t top = name_at;
    if (!put(P, &P->stack, &top, sizeof top) || !reserve(P, &P->ptrs, (2 * count + 1) * sizeof(const char *)))
        return false;
    P->depth++;
    const char **atts = (const char **)(void *)P->ptrs.data;
    for (size_t i = 0; i < 2 * count; i++) {
        size_t off;
        memcpy(&off, P->offs.data + i * sizeof off, sizeof off);
        atts[i] = P->strs.data + off;
    }
    atts[2 * count] = NULL;
    const char *name = P->names.data + name_at;
    if (P->o->start) {
        uint32_t line, column;
        where(P, tag, &line, &column);
        marey_result r = P->o->start(P->o->user, name, atts, line, column);
        if (r != MAREY_OK) return P->result = r, false;
    }
    if (empty) {
        if (!call_end(P, tag, name)) return false;
        P->depth--;
        P->stack.size -= sizeof(size_t);
        P->names.size = name_at;
    }
    return true;
}

static bool end_tag(parser *P)
{
    const char *tag = P->p;
    P->p += 2;
    size_t name_at = P->names.size;
    if (!read_name(P, &P->names, "an element name after '</'")) return false;
    const char *name = P->names.data + name_at;
    skip_space(P);
    if (P->p >= P->end || *P->p != '>') return fail(P, tag, MAREY_ERROR_PARSE, "the end tag </%s is not closed", name);
    P->p++;
    if (!P->depth) return fail(P, tag, MAREY_ERROR_PARSE, "end tag </%s> with no element open", name);
    size_t top;
    memcpy(&top, P->stack.data + P->stack.size - sizeof top, sizeof top);
    if (strcmp(P->names.data + top, name))
        return fail(P, tag, MAREY_ERROR_PARSE, "mismatched tag: </%s> where <%s> is open", name, P->names.data + top);
    if (!call_end(P, tag, P->names.data + top)) return false;
    P->depth--;
    P->stack.size -= sizeof top;
    P->names.size = top;
    return true;
}

/* <!-- ... --> at p. */
static bool comment(parser *P)
{
    const char *open = P->p;
    P->p += 4;
    if (!skip_past(P, "--")) return fail(P, open, MAREY_ERROR_PARSE, "the comment is not closed (no '-->')");
    if (P->p >= P->end || *P->p != '>')
        return fail(P, P->p - 2, MAREY_ERROR_PARSE, "'--' inside a comment (XML allows it only in '-->')");
    P->p++;
    return true;
}

/* <?target ...?> at p; the XML declaration only when `first`. */
static bool processing_instruction(parser *P, bool first)
{
    const char *open = P->p;
    P->p += 2;
    const char *t = P->p;
    if (P->p >= P->end || !name_start(*P->p))
        return fail(P, open, MAREY_ERROR_PARSE, "a processing instruction needs a target name after '<?'");
    while (P->p < P->end && name_char(*P->p)) P->p++;
    int tlen = (int)(P->p - t) > 32 ? 32 : (int)(P->p - t);
    bool xml = P->p - t == 3 && (t[0] | 0x20) == 'x' && (t[1] | 0x20) == 'm' && (t[2] | 0x20) == 'l';
    if (xml && (!first || memcmp(t, "xml", 3)))
        return fail(P, open, MAREY_ERROR_PARSE, "the XML declaration <?xml ...?> may only come first in the document");
    if (P->p < P->end && !is_space(*P->p) && !starts(P, "?>"))
        return fail(P, P->p, MAREY_ERROR_PARSE, "white space or '?>' must follow the target of '<?%.*s'",
                    tlen, t);
    if (xml) {
        skip_space(P);
        if (!starts(P, "version"))
            return fail(P, P->p, MAREY_ERROR_PARSE, "the XML declaration must start with version=");
    }
    if (!skip_past(P, "?>"))
        return fail(P, open, MAREY_ERROR_PARSE, "'<?%.*s' is not closed (no '?>')", tlen, t);
    return true;
}

/* Character data at p (depth > 0): checked and dropped. */
static bool text(parser *P)
{
    while (P->p < P->end && *P->p != '<') {
        if (*P->p == '&') {
            char u[4];
            size_t n;
            if (!read_reference(P, u, &n)) return false;
            continue;
        }
        if (*P->p == ']' && starts(P, "]]>"))
            return fail(P, P->p, MAREY_ERROR_PARSE, "']]>' is not allowed in text (write ]]&gt;)");
        P->p++;
    }
    return true;
}

static bool document(parser *P)
{
    if (!check_characters(P)) return false;
    if (starts(P, "\xEF\xBB\xBF")) P->p += 3;
    if (starts(P, "<?xml") && !processing_instruction(P, true)) return false;
    bool root = false;
    while (P->p < P->end) {
        if (*P->p != '<') {
            if (P->depth) {
                if (!text(P)) return false;
                continue;
            }
            if (!is_space(*P->p))
                return fail(P, P->p, MAREY_ERROR_PARSE, "text outside the root element");
            P->p++;
            continue;
        }
        bool ok;
        if (starts(P, "<!--")) ok = comment(P);
        else if (starts(P, "<?")) ok = processing_instruction(P, false);
        else if (starts(P, "<![CDATA[")) {
            const char *open = P->p;
            if (!P->depth) return fail(P, open, MAREY_ERROR_PARSE, "a CDATA section outside the root element");
            P->p += 9;
            ok = skip_past(P, "]]>") || fail(P, open, MAREY_ERROR_PARSE, "the CDATA section is not closed (no ']]>')");
        } else if (starts(P, "<!DOCTYPE")) {
            return fail(P, P->p, MAREY_ERROR_UNSUPPORTED,
                        "a DOCTYPE is not supported: marey reads no DTD and expands no declared entity");
        } else if (starts(P, "<!")) {
            return fail(P, P->p, MAREY_ERROR_PARSE, "'<!' starts only a comment, a CDATA section or a DOCTYPE");
        } else if (starts(P, "</")) {
            ok = end_tag(P);
        } else {
            if (!P->depth && root) {
                return fail(P, P->p, MAREY_ERROR_PARSE, "a second root element (a document has exactly one)");
            }
            root = true;
            ok = start_tag(P);
        }
        if (!ok) return false;
    }
    if (P->depth) {
        size_t top;
        memcpy(&top, P->stack.data + P->stack.size - sizeof top, sizeof top);
        return fail(P, P->end, MAREY_ERROR_PARSE, "the text ends with <%s> open", P->names.data + top);
    }
    if (!root) return fail(P, P->end, MAREY_ERROR_PARSE, "no root element");
    return true;
}

marey_result mareyi_xml_parse(const char *text, size_t size, const mareyi_xml_options *options,
                              marey_error *error)
{
    if (!options || (!text && size))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "mareyi_xml_parse: NULL %s",
                           options ? "text" : "options");
    parser P;
    memset(&P, 0, sizeof P);
    P.text = P.p = P.counted = P.line_start = text ? text : "";
    P.end = P.text + size;
    P.line = 1;
    P.o = options;
    P.error = error;
    P.max_depth = options->max_depth ? options->max_depth : MAREYI_XML_MAX_DEPTH_DEFAULT;
    document(&P);
    release(&P, &P.names);
    release(&P, &P.stack);
    release(&P, &P.strs);
    release(&P, &P.offs);
    release(&P, &P.ptrs);
    return P.result;
}
