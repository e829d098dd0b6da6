/* A growable byte buffer on a marey_allocator, for the writers that build text (BVH,
 * OBJ, glTF JSON, lattice JSON) and for error messages built in pieces. Core tier: no I/O.
 *
 * Failure is sticky: after an allocation fails every further append does nothing and
 * `failed` stays true, so a writer appends freely and checks once at the end. The data
 * is always NUL-terminated once anything was appended (the NUL is not counted in size),
 * so text can be handed to the caller as it is. Not installed. */
#ifndef MAREYI_STRBUF_H
#define MAREYI_STRBUF_H

#include "internal.h"

#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>

typedef struct mareyi_strbuf {
    char *data;       /* NULL until the first append or reserve */
    size_t size;      /* bytes appended, without the terminating NUL */
    size_t capacity;  /* bytes allocated (size + 1 <= capacity once data is set) */
    marey_allocator allocator;
    bool failed;      /* an allocation failed (or a size overflowed): the content is incomplete */
} mareyi_strbuf;

/* An empty buffer on `allocator` (NULL: the C library's). Allocates nothing. */
MAREYI_API void mareyi_strbuf_init(mareyi_strbuf *b, const marey_allocator *allocator);
/* Makes room for `extra` more bytes (plus the NUL). False when out of memory. */
MAREYI_API bool mareyi_strbuf_reserve(mareyi_strbuf *b, size_t extra);
MAREYI_API bool mareyi_strbuf_append(mareyi_strbuf *b, const void *data, size_t size);
MAREYI_API bool mareyi_strbuf_puts(mareyi_strbuf *b, const char *s);
MAREYI_API bool mareyi_strbuf_putc(mareyi_strbuf *b, char c);
MAREYI_API bool mareyi_strbuf_printf(mareyi_strbuf *b, const char *fmt, ...) MAREYI_PRINTF(2, 3);
MAREYI_API bool mareyi_strbuf_vprintf(mareyi_strbuf *b, const char *fmt, va_list ap);
/* Empties the buffer and clears `failed`; keeps the memory for reuse. */
MAREYI_API void mareyi_strbuf_reset(mareyi_strbuf *b);
/* Moves the content into *out (released with marey_buffer_free, which uses the buffer's
 * allocator) and leaves `b` empty. An empty buffer gives a one-byte "" allocation, so the
 * caller always gets a NUL-terminated string. False (and *out zeroed, `b` released) when
 * the buffer had failed or that allocation fails. */
MAREYI_API bool mareyi_strbuf_take(mareyi_strbuf *b, marey_buffer *out);
/* Releases the memory; `b` is left empty and usable. */
MAREYI_API void mareyi_strbuf_free(mareyi_strbuf *b);

#endif
