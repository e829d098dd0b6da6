/* The services every loader and writer of the io tier shares (and render's image
 * writers): whole-file reading, atomic output, JSON parsing with located errors, typed
 * JSON getters, text positions. One copy of each, so that every format reports errors
 * the same way and allocates through the same hooks. Not installed.
 *
 * Every function here allocates only through the marey_allocator it is given (NULL: the
 * C library's), never prints and keeps no global state. */
#ifndef MAREYI_SERVICES_H
#define MAREYI_SERVICES_H

#include "internal.h"
#include "json.h"
#include "strbuf.h"

#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/* ---- text positions ---------------------------------------------------------------------
 * 1-based line and column of byte `offset` of text[0..size) (offset is clamped to size).
 * Lines end at '\n' (a "\r\n" pair counts once: '\r' is a column like any other byte);
 * columns count bytes, not characters, which is what an editor's "go to byte" and the
 * error's byte_offset agree on. */
MAREYI_API void mareyi_line_column(const char *text, size_t size, size_t offset, uint32_t *line,
                                   uint32_t *column);

/* ---- files ------------------------------------------------------------------------------ */

/* The file name in `path` without its folders and its last extension ("meshes/Fox.stl":
 * "Fox"; a name that starts with its only dot keeps it), copied into the arena: the name
 * the OBJ and STL readers give a mesh that names none. NULL when out of memory. */
MAREYI_API char *mareyi_path_stem(marey_arena *arena, const char *path);

/* The size limit a reader uses when given 0: 1 GiB, the loaders' default memory limit. */
#define MAREYI_FILE_MAX_DEFAULT ((size_t)1 << 30)

/* Reads the whole file at `path` into *out (allocated with `allocator`, NUL-terminated
 * after its size bytes; release with marey_buffer_free). Files of more than `max_size`
 * bytes (0: MAREYI_FILE_MAX_DEFAULT) fail with MAREY_ERROR_LIMIT before anything is
 * allocated for regular files; pipes are read in chunks up to the same limit. Errors
 * name the file (error->file) and the system's reason ("cannot open: No such file or
 * directory"). On failure *out is zeroed. */
MAREYI_API marey_result mareyi_file_read(const char *path, const marey_allocator *allocator,
                                         size_t max_size, marey_buffer *out, marey_error *error);

/* Writes `size` bytes to `path` atomically: into a temporary file created beside it
 * (mode 0666 less the umask; a symbolic link is written through, see mareyi_atomic_open),
 * renamed over `path` only once complete, so a failure never
 * leaves a half-written output and never touches an existing file. The temporary name is
 * allocated with `allocator`. Errors name the path and the system's reason. */
MAREYI_API marey_result mareyi_file_write_atomic(const char *path, const marey_allocator *allocator,
                                                 const void *data, size_t size,
                                                 marey_error *error);
/* (mareyi_write_file_atomic, the same with the default allocator, is declared in
 * internal.h for the command-line tool.) */

/* The streaming form, for writers that produce their output through a FILE* (libpng,
 * giflib): open gives a FILE* on a temporary file beside `path`; commit closes it and
 * renames it over `path`; abort closes and removes it. Exactly one of commit or abort
 * must follow a successful open; both release everything open allocated. A failed open
 * leaves nothing behind (no file, no memory). */
typedef struct mareyi_atomic_file {
    FILE *file;      /* write here; NULL once committed or aborted */
    char *path;      /* the target, then the temporary name (one allocation) */
    char *tmp_path;
    size_t alloc_size;
    marey_allocator allocator;
    int slot; /* 1 + its entry among the temporary files a signal removes; 0: none */
} mareyi_atomic_file;

/* `path` may be a symbolic link: the file it names (followed to the end, even when that
 * does not exist yet) is the one replaced, and the link stays. The temporary file is
 * created with mode 0666 less the umask, as the final file will have, and is listed for
 * marey_remove_partial_outputs (marey/io.h) until commit or abort. */
MAREYI_API marey_result mareyi_atomic_open(mareyi_atomic_file *af, const char *path,
                                           const marey_allocator *allocator, marey_error *error);
/* Flushes and closes the file and renames it into place. Fails (and removes the
 * temporary file) when a write had failed (ferror), the close fails or the rename does. */
MAREYI_API marey_result mareyi_atomic_commit(mareyi_atomic_file *af, marey_error *error);
/* Names the process (ffmpeg) that writes the temporary file by its name, so that
 * marey_remove_partial_outputs stops it before removing the file. 0: none. */
MAREYI_API void mareyi_atomic_set_writer(mareyi_atomic_file *af, int pid);
/* Closes and removes the temporary file. Accepts an af that was never opened (zeroed),
 * or that is already committed or aborted. */
MAREYI_API void mareyi_atomic_abort(mareyi_atomic_file *af);

/* ---- JSON ----------------------------------------------------------------------------------
 * The parser and the tree are json.h's (mareyi_json_parse, mareyi_json_free); what
 * follows are the paths and typed getters every JSON format shares. */

/* JSON paths for errors: "meshes[2].primitives[0]". Both write into buf (always
 * NUL-terminated, truncated to size) and return buf; base may be NULL or "" (then the
 * key alone: "meshes"). buf may be base itself (appending in place). */
MAREYI_API char *mareyi_json_path_key(char *buf, size_t size, const char *base, const char *key);
MAREYI_API char *mareyi_json_path_index(char *buf, size_t size, const char *base, size_t index);

/* Typed getters. Each reads member `key` of object `obj`, or `obj` itself when key is
 * NULL (an array element); `path` is obj's JSON path, and errors carry `path.key` in
 * error->path and `file` in error->file, with MAREY_ERROR_INVALID_DATA ("expected a
 * number", "missing required member"). When `required` is false and the member is
 * absent (or JSON null), *out is left unchanged (the caller's default) and MAREY_OK is
 * returned. */
typedef struct mareyi_json_ctx {
    const char *file;   /* NULL: none */
    marey_error *error; /* may be NULL */
} mareyi_json_ctx;

/* Fills the error with file, path, result and message; returns result. */
MAREYI_API marey_result mareyi_json_fail(const mareyi_json_ctx *c, marey_result result,
                                         const char *path, const char *fmt, ...)
    MAREYI_PRINTF(4, 5);

MAREYI_API marey_result mareyi_json_vfail(const mareyi_json_ctx *c, marey_result result,
                                          const char *path, const char *fmt, va_list ap);

/* The member (or obj itself when key is NULL); NULL when absent or JSON null. */
MAREYI_API const mareyi_json *mareyi_json_value(const mareyi_json *obj, const char *key);

/* A finite number (the parser refuses 1e999 already; built trees may hold anything). */
MAREYI_API marey_result mareyi_json_number(const mareyi_json_ctx *c, const mareyi_json *obj,
                                           const char *key, const char *path, bool required,
                                           double *out);
/* A finite number that fits a float (|v| <= FLT_MAX). */
MAREYI_API marey_result mareyi_json_float(const mareyi_json_ctx *c, const mareyi_json *obj,
                                          const char *key, const char *path, bool required,
                                          float *out);
/* An integer (no fractional part) in [min, max]. */
MAREYI_API marey_result mareyi_json_int(const mareyi_json_ctx *c, const mareyi_json *obj,
                                        const char *key, const char *path, bool required,
                                        int64_t min, int64_t max, int64_t *out);
/* A string; *out points into the tree. */
MAREYI_API marey_result mareyi_json_string(const mareyi_json_ctx *c, const mareyi_json *obj,
                                           const char *key, const char *path, bool required,
                                           const char **out);
MAREYI_API marey_result mareyi_json_bool(const mareyi_json_ctx *c, const mareyi_json *obj,
                                         const char *key, const char *path, bool required,
                                         bool *out);
/* An array (*out_count elements, may be 0) or an object. */
MAREYI_API marey_result mareyi_json_array(const mareyi_json_ctx *c, const mareyi_json *obj,
                                          const char *key, const char *path, bool required,
                                          const mareyi_json **out, uint32_t *out_count);
MAREYI_API marey_result mareyi_json_object(const mareyi_json_ctx *c, const mareyi_json *obj,
                                           const char *key, const char *path, bool required,
                                           const mareyi_json **out);
/* An array of exactly n numbers (floats: each fits a float); an element's error names
 * it: "points[12][1]". */
MAREYI_API marey_result mareyi_json_floats(const mareyi_json_ctx *c, const mareyi_json *obj,
                                           const char *key, const char *path, bool required,
                                           float *out, uint32_t n);
MAREYI_API marey_result mareyi_json_numbers(const mareyi_json_ctx *c, const mareyi_json *obj,
                                            const char *key, const char *path, bool required,
                                            double *out, uint32_t n);

/* ---- warnings from writers --------------------------------------------------------------
 * Writers have no asset to keep warnings in: they pass each to the options' callback and
 * count them (the count goes to the caller through the options' `warning_count`). */
typedef struct mareyi_warn_sink {
    marey_warning_fn fn; /* NULL: only counted */
    void *user;
    uint32_t count;
} mareyi_warn_sink;

MAREYI_API void mareyi_warn(mareyi_warn_sink *sink, marey_warning_code code, const char *path,
                            uint32_t line, const char *fmt, ...) MAREYI_PRINTF(5, 6);

#endif
