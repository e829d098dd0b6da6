/* Internal helpers shared by marey's modules. Not installed. */
#ifndef MAREYI_INTERNAL_H
#define MAREYI_INTERNAL_H

#include "marey/core.h"

#include <stdarg.h>

/* Internal functions that one tier calls in another (io and render call core's error
 * helpers): exported from the shared libraries so the tiers link, but declared only here,
 * in a header that is not installed. They are not part of the public API. */
#if defined(__GNUC__)
#define MAREYI_API __attribute__((visibility("default")))
#else
#define MAREYI_API
#endif

#if defined(__GNUC__)
#define MAREYI_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define MAREYI_PRINTF(a, b)

#endif

/* True when `opts` (an options struct with MAREY_OPTIONS_BEGIN/END, or NULL) was not
 * zero-initialised: its guards are not zero. */
#define MAREYI_OPTIONS_DIRTY(opts) ((opts) && ((opts)->_begin_zero != 0 || (opts)->_end_zero != 0))
/* Returns INVALID_ARGUMENT from the calling function for options left uninitialised. */
#define MAREYI_CHECK_OPTIONS(opts, error)                                                        \
    do {                                                                                         \
        if (MAREYI_OPTIONS_DIRTY(opts))                                                          \
            return mareyi_fail((error), MAREY_ERROR_INVALID_ARGUMENT,                            \
                               "%s: the options were not zero-initialised (use = {0} or "       \
                               "designated initialisers)", __func__);                            \
    } while (0)

/* Fills `error` (when not NULL) and returns `result`, so a failing path reads
 * `return mareyi_fail(err, MAREY_ERROR_PARSE, "expected '{'");`. */
MAREYI_API marey_result mareyi_fail(marey_error *error, marey_result result, const char *fmt, ...)
    MAREYI_PRINTF(3, 4);
MAREYI_API marey_result mareyi_vfail(marey_error *error, marey_result result, const char *fmt, va_list ap);

/* Sets the location fields; any of file/path may be NULL to leave them unchanged. */
MAREYI_API void mareyi_error_where(marey_error *error, const char *file, const char *path, uint32_t line,
                        uint32_t column);

/* The result for an arena allocation that just failed: MAREY_ERROR_LIMIT when the
 * arena's limit refused it (or the size overflowed), MAREY_ERROR_OUT_OF_MEMORY when the
 * allocator did. */
MAREYI_API marey_result mareyi_arena_failure(const marey_arena *arena);

/* Writes `size` bytes to `path` atomically (see mareyi_file_write_atomic in
 * src/io/services.h, which this calls with the default allocator). Defined in the io tier
 * (core does no file I/O); declared here for the command-line tool. */
MAREYI_API marey_result mareyi_write_file_atomic(const char *path, const void *data, size_t size,
                                                 marey_error *error);

#endif
