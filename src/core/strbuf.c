/* The growable buffer of strbuf.h. */
#include "strbuf.h"

#include <stdio.h>
#include <string.h>

void mareyi_strbuf_init(mareyi_strbuf *b, const marey_allocator *allocator)
{
    memset(b, 0, sizeof *b);
    if (allocator) b->allocator = *allocator;
}

bool mareyi_strbuf_reserve(mareyi_strbuf *b, size_t extra)
{
    if (b->failed) return false;
    if (extra > SIZE_MAX - 1 - b->size) {
        b->failed = true;
        return false;
    }
    size_t need = b->size + extra + 1;
    if (need <= b->capacity) return true;
    /* Doubling keeps appends amortised O(1); 256 bytes avoids a string of tiny blocks. */
    size_t cap = b->capacity ? b->capacity : 256;
    while (cap < need) {
        if (cap > SIZE_MAX / 2) {
            cap = need;
            break;
        }
        cap *= 2;
    }
    char *p = (char *)marey_realloc(&b->allocator, b->data, b->capacity, cap);
    if (!p) {
        b->failed = true;
        return false;
    }
    b->data = p;
    b->capacity = cap;
    return true;
}

bool mareyi_strbuf_append(mareyi_strbuf *b, const void *data, size_t size)
{
    if (!mareyi_strbuf_reserve(b, size)) return false;
    if (size) memcpy(b->data + b->size, data, size);
    b->size += size;
    b->data[b->size] = '\0';
    return true;
}

bool mareyi_strbuf_puts(mareyi_strbuf *b, const char *s)
{
    return mareyi_strbuf_append(b, s, strlen(s));
}

bool mareyi_strbuf_putc(mareyi_strbuf *b, char c) { return mareyi_strbuf_append(b, &c, 1); }

bool mareyi_strbuf_vprintf(mareyi_strbuf *b, const char *fmt, va_list ap)
{
    if (b->failed) return false;
    /* Format straight into the free space; when it does not fit, vsnprintf has told us
     * the length, so one reserve and a second pass always suffice. */
    va_list again;
    va_copy(again, ap);
    size_t room = b->data ? b->capacity - b->size : 0;
    int w = vsnprintf(room ? b->data + b->size : NULL, room, fmt, ap);
    if (w < 0) {
        va_end(again);
        if (b->data) b->data[b->size] = '\0';
        b->failed = true;
        return false;
    }
    if ((size_t)w >= room) {
        if (!mareyi_strbuf_reserve(b, (size_t)w)) {
            va_end(again);
            if (b->data) b->data[b->size] = '\0';
            return false;
        }
        vsnprintf(b->data + b->size, b->capacity - b->size, fmt, again);
    }
    va_end(again);
    b->size += (size_t)w;
    return true;
}

bool mareyi_strbuf_printf(mareyi_strbuf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    bool ok = mareyi_strbuf_vprintf(b, fmt, ap);
    va_end(ap);
    return ok;
}

void mareyi_strbuf_reset(mareyi_strbuf *b)
{
    b->size = 0;
    b->failed = false;
    if (b->data) b->data[0] = '\0';
}

bool mareyi_strbuf_take(mareyi_strbuf *b, marey_buffer *out)
{
    memset(out, 0, sizeof *out);
    if (!b->failed && !b->data) mareyi_strbuf_reserve(b, 0);
    if (b->failed) {
        mareyi_strbuf_free(b);
        return false;
    }
    b->data[b->size] = '\0';
    out->data = b->data;
    out->size = b->size;
    out->capacity = b->capacity;
    out->allocator = b->allocator;
    b->data = NULL;
    b->size = b->capacity = 0;
    return true;
}

void mareyi_strbuf_free(mareyi_strbuf *b)
{
    marey_free(&b->allocator, b->data, b->capacity);
    b->data = NULL;
    b->size = b->capacity = 0;
    b->failed = false;
}
