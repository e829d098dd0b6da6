#include "internal.h"
#include "marey/core.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char *marey_result_string(marey_result result)
{
    switch (result) {
    case MAREY_OK: return "ok";
    case MAREY_ERROR_INVALID_ARGUMENT: return "invalid argument";
    case MAREY_ERROR_OUT_OF_MEMORY: return "out of memory";
    case MAREY_ERROR_IO: return "input/output error";
    case MAREY_ERROR_PARSE: return "parse error";
    case MAREY_ERROR_INVALID_DATA: return "invalid data";
    case MAREY_ERROR_UNSUPPORTED: return "unsupported feature";
    case MAREY_ERROR_LIMIT: return "limit exceeded";
    case MAREY_ERROR_NOT_CONVERGED: return "did not converge";
    case MAREY_ERROR_UNREACHABLE: return "target unreachable";
    case MAREY_ERROR_BUFFER_TOO_SMALL: return "buffer too small";
    case MAREY_ERROR_NO_DEVICE: return "no graphics device";
    case MAREY_ERROR_GPU: return "graphics device error";
    case MAREY_RESULT_COUNT: break;
    }
    return "unknown result";
}

const char *marey_version_string(void) { return MAREY_VERSION_STRING; }

const char *marey_warning_code_string(marey_warning_code code)
{
    static const char *const names[MAREY_WARNING_CODE_COUNT] = {
        "warning", "repaired", "ignored", "approximated", "unsupported"};
    return (unsigned)code < MAREY_WARNING_CODE_COUNT ? names[code] : "warning";
}

marey_result mareyi_vfail(marey_error *error, marey_result result, const char *fmt, va_list ap)
{
    if (error) {
        error->result = result;
        vsnprintf(error->message, sizeof error->message, fmt, ap);
    }
    return result;
}

marey_result mareyi_fail(marey_error *error, marey_result result, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    mareyi_vfail(error, result, fmt, ap);
    va_end(ap);
    return result;
}

static void copy_string(char *dst, size_t size, const char *src)
{
    size_t n = strlen(src);
    if (n >= size) n = size - 1;
    memmove(dst, src, n);
    dst[n] = '\0';
}

void mareyi_error_where(marey_error *error, const char *file, const char *path, uint32_t line,
                        uint32_t column)
{
    if (!error) return;
    if (file) copy_string(error->file, sizeof error->file, file);
    if (path) copy_string(error->path, sizeof error->path, path);
    error->line = line;
    error->column = column;
}

char *marey_error_format(const marey_error *error, char *buf, size_t size)
{
    if (!buf || size == 0) return buf;
    buf[0] = '\0';
    if (!error) return buf;
    size_t n = 0;
#define APPEND(...)                                                                            \
    do {                                                                                       \
        if (n < size) {                                                                        \
            int w = snprintf(buf + n, size - n, __VA_ARGS__);                                  \
            if (w > 0) n += (size_t)w;                                                         \
        }                                                                                      \
    } while (0)
    if (error->file[0]) {
        APPEND("%s", error->file);
        if (error->line) {
            APPEND(":%u", error->line);
            if (error->column) APPEND(":%u", error->column);
        }
        APPEND(": ");
    } else if (error->line) {
        APPEND("line %u: ", error->line);
    }
    if (error->path[0]) APPEND("%s: ", error->path);
    if (error->message[0])
        APPEND("%s", error->message);
    else
        APPEND("%s", marey_result_string(error->result));
#undef APPEND
    return buf;
}

/* ---- allocator ---------------------------------------------------------------------- */

void *marey_alloc(const marey_allocator *a, size_t size)
{
    if (a && a->alloc_fn) return a->alloc_fn(a->user, size);
    return malloc(size ? size : 1);
}

void *marey_realloc(const marey_allocator *a, void *ptr, size_t old_size, size_t new_size)
{
    if (a && a->alloc_fn) {
        if (a->realloc_fn) return a->realloc_fn(a->user, ptr, old_size, new_size);
        void *p = a->alloc_fn(a->user, new_size);
        if (!p) return NULL;
        if (ptr) {
            memcpy(p, ptr, old_size < new_size ? old_size : new_size);
            if (a->free_fn) a->free_fn(a->user, ptr, old_size);
        }
        return p;
    }
    return realloc(ptr, new_size ? new_size : 1);
}

void marey_free(const marey_allocator *a, void *ptr, size_t size)
{
    if (!ptr) return;
    if (a && a->alloc_fn) {
        if (a->free_fn) a->free_fn(a->user, ptr, size);
        return;
    }
    free(ptr);
}

/* ---- arena -------------------------------------------------------------------------- */

struct marey_arena_block {
    marey_arena_block *next;
    size_t size; /* usable bytes after the header */
    size_t top;
    /* data follows, 16-byte aligned */
};

#define ARENA_HEADER ((sizeof(marey_arena_block) + 15u) & ~(size_t)15u)
#define ARENA_MIN_BLOCK ((size_t)64 * 1024)

void marey_arena_init(marey_arena *arena, const marey_allocator *allocator, size_t limit)
{
    memset(arena, 0, sizeof *arena);
    if (allocator) arena->allocator = *allocator;
    arena->limit = limit;
}

void *marey_arena_alloc(marey_arena *arena, size_t size)
{
    if (!arena) return NULL;
    size_t need = (size + 15u) & ~(size_t)15u;
    if (need < size) { /* overflow */
        arena->limit_hit = true;
        return NULL;
    }
    if (arena->limit && (need > arena->limit || arena->used > arena->limit - need)) {
        arena->limit_hit = true;
        return NULL;
    }
    marey_arena_block *b = arena->blocks;
    if (!b || b->size - b->top < need) {
        size_t bs = need > ARENA_MIN_BLOCK ? need : ARENA_MIN_BLOCK;
        if (bs > SIZE_MAX - ARENA_HEADER) {
            arena->limit_hit = true;
            return NULL;
        }
        b = (marey_arena_block *)marey_alloc(&arena->allocator, ARENA_HEADER + bs);
        if (!b) {
            arena->limit_hit = false;
            return NULL;
        }
        b->size = bs;
        b->top = 0;
        /* Keep the fuller block at the head only when the new one is for a big request,
         * so the remaining space of the current block is not wasted. */
        if (arena->blocks && need > ARENA_MIN_BLOCK / 2) {
            b->next = arena->blocks->next;
            arena->blocks->next = b;
        } else {
            b->next = arena->blocks;
            arena->blocks = b;
        }
    }
    unsigned char *p = (unsigned char *)b + ARENA_HEADER + b->top;
    b->top += need;
    arena->used += need;
    memset(p, 0, size);
    return p;
}

void *marey_arena_array(marey_arena *arena, size_t count, size_t size)
{
    if (size && count > SIZE_MAX / size) {
        if (arena) arena->limit_hit = true; /* no allocator could give it */
        return NULL;
    }
    return marey_arena_alloc(arena, count * size);
}

char *marey_arena_strdup(marey_arena *arena, const char *s)
{
    if (!s) s = "";
    size_t n = strlen(s);
    char *d = (char *)marey_arena_alloc(arena, n + 1);
    if (d) memcpy(d, s, n + 1);
    return d;
}

void marey_arena_reset(marey_arena *arena)
{
    if (!arena) return;
    marey_arena_block *b = arena->blocks;
    while (b) {
        marey_arena_block *next = b->next;
        marey_free(&arena->allocator, b, ARENA_HEADER + b->size);
        b = next;
    }
    arena->blocks = NULL;
    arena->used = 0;
}

marey_result mareyi_arena_failure(const marey_arena *arena)
{
    return arena && arena->limit_hit ? MAREY_ERROR_LIMIT : MAREY_ERROR_OUT_OF_MEMORY;
}

/* ---- buffers returned to the caller -------------------------------------------------------- */

void marey_buffer_free(marey_buffer *buffer)
{
    if (!buffer) return;
    marey_free(&buffer->allocator, buffer->data, buffer->capacity);
    memset(buffer, 0, sizeof *buffer);
}
