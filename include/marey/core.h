/* marey/core.h — results, error records, allocator hooks, SIMD level, version.
 *
 * Every marey function that can fail returns a marey_result. Functions that can say
 * more take an optional `marey_error *` (NULL is always accepted) which receives a
 * message and, for loaders, where in the input the problem is: the file, a JSON path
 * (`meshes[2].primitives[0].attributes.WEIGHTS_0`), a line and column, or a byte
 * offset. There is no global error state: two threads loading two files never share
 * anything.
 *
 * Conventions used by every module, stated once:
 *   - quaternions are stored x, y, z, w (the glTF order); w is the scalar part;
 *   - matrices are column-major and multiply column vectors: v' = M v;
 *   - time is in seconds, angles in radians (degrees only where a file format uses them);
 *   - lengths are in the asset's own units.
 *
 * The contract every call keeps (docs/api.md states it in full):
 *   - tiers, each its own library: marey-core (libc, libm, pthread) under marey-io
 *     (its own JSON and XML readers) under marey-render (EGL, GLES 3, libpng, giflib), and marey-heat (CHOLMOD);
 *     a core header never includes a header of another tier;
 *   - names: marey_ is the API, mareyi_ is internal (never part of the API);
 *   - failure: a marey_result, and an optional marey_error * (file, JSON path, line,
 *     column); a call that cannot do its job says so, never does nothing in silence;
 *   - the library never prints: warnings go to the marey_warning_fn in the options and
 *     are kept in the result (a loaded asset's `warnings`);
 *   - memory: every allocation goes through a marey_allocator; a loaded asset is one arena
 *     under a memory limit; whatever the library returns is released with one call, which
 *     honours the allocator it came from (marey_asset_free, marey_buffer_free, _destroy,
 *     _reset); runtime kernels allocate nothing and write into caller-owned buffers, with
 *     a _size function for any scratch they need;
 *   - lifecycles: _create / _destroy for heap objects, _init / _reset for caller storage,
 *     _load_file / _load_memory and marey_asset_free for loaders;
 *   - options structs are zero-initialised, zero meaning the default (NULL: all defaults);
 *   - threads: no global state but the SIMD level (marey_set_simd_level, below).
 */
#ifndef MAREY_CORE_H
#define MAREY_CORE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define MAREY_VERSION_MAJOR 0
#define MAREY_VERSION_MINOR 1
#define MAREY_VERSION_PATCH 0
#define MAREY_VERSION_STRING "0.1.0"

#if defined(_WIN32) && defined(MAREY_SHARED_BUILD)
#define MAREY_API __declspec(dllexport)
#elif defined(__GNUC__)
#define MAREY_API __attribute__((visibility("default")))
#else
#define MAREY_API
#endif

typedef enum marey_result {
    MAREY_OK = 0,
    MAREY_ERROR_INVALID_ARGUMENT, /* a NULL where data is needed, a count of zero, ... */
    MAREY_ERROR_OUT_OF_MEMORY,    /* the allocator failed or a memory limit was hit */
    MAREY_ERROR_IO,               /* a file could not be opened, read or written */
    MAREY_ERROR_PARSE,            /* the input is not well-formed (JSON, XML, BVH syntax) */
    MAREY_ERROR_INVALID_DATA,     /* well-formed but inconsistent (index out of range, ...) */
    MAREY_ERROR_UNSUPPORTED,      /* valid input using a feature marey does not implement */
    MAREY_ERROR_LIMIT,            /* a configured limit (size, count, depth) was exceeded */
    MAREY_ERROR_NOT_CONVERGED,    /* an iterative method stopped before its tolerance */
    MAREY_ERROR_UNREACHABLE,      /* an IK target is out of reach; the closest pose is returned */
    MAREY_ERROR_BUFFER_TOO_SMALL, /* a caller-owned buffer is smaller than needed */
    MAREY_ERROR_NO_DEVICE,        /* no OpenGL/EGL device could be opened */
    MAREY_ERROR_GPU,              /* the device refused the work: a shader failed to compile
                                     or link, a framebuffer is incomplete, an OpenGL error */
    MAREY_RESULT_COUNT
} marey_result;

/* A short, stable, English description of a result code ("out of memory"). */
MAREY_API const char *marey_result_string(marey_result result);

#define MAREY_ERROR_MESSAGE_MAX 512
#define MAREY_ERROR_FILE_MAX 256
#define MAREY_ERROR_PATH_MAX 256

/* Where and why something failed. Zero-initialise it; every field is optional. */
typedef struct marey_error {
    marey_result result;
    char message[MAREY_ERROR_MESSAGE_MAX]; /* human-readable, without the location */
    char file[MAREY_ERROR_FILE_MAX];       /* input file, "" when not from a file */
    char path[MAREY_ERROR_PATH_MAX];       /* JSON/XML path inside the file, "" if none */
    uint32_t line;                         /* 1-based line, 0 when unknown */
    uint32_t column;                       /* 1-based column, 0 when unknown */
    uint64_t byte_offset;                  /* offset in the file, UINT64_MAX when unknown */
} marey_error;

/* Formats an error as "file:line:column: path: message" (absent parts left out) into
 * buf (always NUL-terminated when size > 0). Returns buf. */
MAREY_API char *marey_error_format(const marey_error *error, char *buf, size_t size);

/* Warnings: something a loader or writer repaired, approximated or left out, without
 * failing. The library never prints: every loader and writer takes a warning callback in
 * its options (`warning`, `warning_user`), called once per warning as it happens; with
 * none, warnings are only counted and kept in the result (a loaded asset's `warnings`, a
 * writer's report). The command-line tool is what prints them. */
typedef enum marey_warning_code {
    MAREY_WARNING_GENERAL = 0,  /* anything else */
    MAREY_WARNING_REPAIRED,     /* invalid data fixed (weights renormalised, ...) */
    MAREY_WARNING_IGNORED,      /* data skipped (unknown extension, broken image, line) */
    MAREY_WARNING_APPROXIMATED, /* the result approximates the input (resampled curve) */
    MAREY_WARNING_UNSUPPORTED,  /* a feature marey does not implement, left out */
    MAREY_WARNING_CODE_COUNT
} marey_warning_code;

typedef struct marey_warning {
    marey_warning_code code;
    const char *path;    /* JSON/XML path in the input or output, "" when none */
    uint32_t line;       /* 1-based line in a text input, 0 when none */
    const char *message; /* human-readable, without the location */
} marey_warning;

/* Called with a warning that lives only for the duration of the call. */
typedef void (*marey_warning_fn)(const marey_warning *warning, void *user);

/* "repaired", "ignored", ... */
MAREY_API const char *marey_warning_code_string(marey_warning_code code);

/* Zero guards (as ufbx has them): an options struct begins with `_begin_zero` and ends
 * with `_end_zero`. Zero-initialise options (`= {0}`, memset, or designated initialisers
 * such as `{.method = ...}`): a call given options whose guards are not zero (a struct
 * left uninitialised on the stack, or filled positionally) fails with
 * MAREY_ERROR_INVALID_ARGUMENT instead of running on garbage settings. */
#define MAREY_OPTIONS_BEGIN uint32_t _begin_zero;
#define MAREY_OPTIONS_END uint32_t _end_zero;

/* Allocator hooks. A zeroed struct means the C library's malloc/realloc/free.
 * `realloc_fn` may be NULL, in which case marey uses alloc + copy + free. */
typedef struct marey_allocator {
    void *(*alloc_fn)(void *user, size_t size);
    void *(*realloc_fn)(void *user, void *ptr, size_t old_size, size_t new_size);
    void (*free_fn)(void *user, void *ptr, size_t size);
    void *user;
} marey_allocator;

MAREY_API void *marey_alloc(const marey_allocator *allocator, size_t size);
MAREY_API void *marey_realloc(const marey_allocator *allocator, void *ptr, size_t old_size,
                              size_t new_size);
MAREY_API void marey_free(const marey_allocator *allocator, void *ptr, size_t size);

/* A block of memory the library returns to the caller (the text of a writer's
 * *_write_memory, the pixels of a decoded image). It remembers the allocator it was made
 * with, so the one way to release it is marey_buffer_free, whatever allocator the call
 * was given. Text is NUL-terminated: data[size] == '\0', not counted in size. */
typedef struct marey_buffer {
    void *data;                /* NULL when empty */
    size_t size;               /* bytes of content */
    size_t capacity;           /* bytes allocated (what marey_free is given) */
    marey_allocator allocator; /* what data came from */
} marey_buffer;

/* Releases buffer->data with its allocator and zeroes the struct. NULL, and a zeroed
 * buffer, are accepted. */
MAREY_API void marey_buffer_free(marey_buffer *buffer);

/* An arena: many allocations released together. Loaded assets live in one. Blocks come
 * from the allocator; `limit` (bytes, 0 = none) bounds the total so that a hostile file
 * cannot exhaust memory. */
typedef struct marey_arena_block marey_arena_block;
typedef struct marey_arena {
    marey_allocator allocator;
    marey_arena_block *blocks;
    size_t used;  /* bytes handed out, for reports */
    size_t limit; /* 0: unlimited */
    /* Why the last failed allocation failed: true when `limit` refused it, false when
     * the allocator did (so a loader can tell MAREY_ERROR_LIMIT from OUT_OF_MEMORY). */
    bool limit_hit;
} marey_arena;

MAREY_API void marey_arena_init(marey_arena *arena, const marey_allocator *allocator,
                                size_t limit);
/* Zeroed memory aligned to 16 bytes, or NULL (out of memory or over the limit). */
MAREY_API void *marey_arena_alloc(marey_arena *arena, size_t size);
/* Like marey_arena_alloc for count*size with an overflow check. */
MAREY_API void *marey_arena_array(marey_arena *arena, size_t count, size_t size);
MAREY_API char *marey_arena_strdup(marey_arena *arena, const char *s);
MAREY_API void marey_arena_reset(marey_arena *arena);
#define marey_arena_free marey_arena_reset /* the name before 0.2 */

/* SIMD kernels. Skinning, FK, the clip runtime, the deformers and FFD each have a scalar
 * reference and, on x86-64 builds, AVX2+FMA and AVX-512 kernels. Which ones run is one
 * process-wide level, probed once from the CPU (CPUID) and the OS (XGETBV: the OS saves
 * the AVX and AVX-512 registers) and capped by what the build has (-DMAREY_SIMD=OFF, or
 * another processor: scalar only).
 *   MAREY_SIMD_AVX2    AVX2 + FMA
 *   MAREY_SIMD_AVX512  AVX-512 F, VL and DQ (and AVX2 + FMA)
 * The environment variable MAREY_SIMD_LEVEL=scalar|avx2|avx512, read once at the first
 * query, lowers the starting level; it exists for benchmarks and tests (a level above the
 * detected one gives the detected one, an unknown value is ignored and reported by
 * marey_simd_level_env_unknown, for the program to warn about). Every level computes
 * the same results within the tolerances the tests state. marey_set_simd_level may be
 * called at any time from any thread: calls already running finish with the level they
 * read. */
typedef enum marey_simd_level {
    MAREY_SIMD_SCALAR = 0,
    MAREY_SIMD_AVX2,
    MAREY_SIMD_AVX512
} marey_simd_level;

/* The widest level this CPU, its OS and this build run. */
MAREY_API marey_simd_level marey_simd_level_detected(void);
/* Selects the level for every module. MAREY_ERROR_UNSUPPORTED (and no change) above
 * marey_simd_level_detected(), MAREY_ERROR_INVALID_ARGUMENT for an unknown value. */
MAREY_API marey_result marey_set_simd_level(marey_simd_level level);
/* The level in use: the detected one, unless MAREY_SIMD_LEVEL or marey_set_simd_level
 * lowered it. */
MAREY_API marey_simd_level marey_get_simd_level(void);
/* "scalar", "avx2", "avx512"; NULL for an unknown value. */
MAREY_API const char *marey_simd_level_name(marey_simd_level level);
/* The value of MAREY_SIMD_LEVEL when it was set at the first query but is none of
 * "scalar", "avx2", "avx512" (so it was ignored); NULL when it was unset or recognised.
 * marey never prints: the command-line tool warns about it once. */
MAREY_API const char *marey_simd_level_env_unknown(void);

MAREY_API const char *marey_version_string(void);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_CORE_H */
