/* The shared services of services.h: files, atomic output, JSON, text positions. */
#include "services.h"

#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdatomic.h>
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* ---- text positions ----------------------------------------------------------------------- */

void mareyi_line_column(const char *text, size_t size, size_t offset, uint32_t *line,
                        uint32_t *column)
{
    if (offset > size) offset = size;
    uint32_t l = 1, c = 1;
    if (text) {
        for (size_t i = 0; i < offset; i++) {
            if (text[i] == '\n') {
                l++;
                c = 1;
            } else {
                c++;
            }
        }
    }
    if (line) *line = l;
    if (column) *column = c;
}

/* ---- files ---------------------------------------------------------------------------------- */

char *mareyi_path_stem(marey_arena *arena, const char *path)
{
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    const char *dot = strrchr(b, '.');
    size_t n = dot && dot != b ? (size_t)(dot - b) : strlen(b);
    char *s = (char *)marey_arena_alloc(arena, n + 1);
    if (s) memcpy(s, b, n);
    return s;
}

static marey_result file_fail(marey_error *error, marey_result r, const char *path,
                              const char *fmt, ...) MAREYI_PRINTF(4, 5);
static marey_result file_fail(marey_error *error, marey_result r, const char *path,
                              const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    mareyi_vfail(error, r, fmt, ap);
    va_end(ap);
    mareyi_error_where(error, path ? path : "", "", 0, 0);
    if (error) error->byte_offset = UINT64_MAX;
    return r;
}

marey_result mareyi_file_read(const char *path, const marey_allocator *allocator, size_t max_size,
                              marey_buffer *out, marey_error *error)
{
    if (out) memset(out, 0, sizeof *out);
    if (!path || !out)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no path or no output buffer");
    if (!max_size) max_size = MAREYI_FILE_MAX_DEFAULT;
    FILE *f = fopen(path, "rb");
    if (!f) return file_fail(error, MAREY_ERROR_IO, path, "cannot open: %s", strerror(errno));
    struct stat st;
    size_t hint = 0;
    if (fstat(fileno(f), &st) == 0) {
        if (S_ISDIR(st.st_mode)) {
            fclose(f);
            return file_fail(error, MAREY_ERROR_IO, path, "cannot read: %s", strerror(EISDIR));
        }
        if (S_ISREG(st.st_mode)) {
            if ((uint64_t)st.st_size > (uint64_t)max_size) {
                fclose(f);
                return file_fail(error, MAREY_ERROR_LIMIT, path,
                                 "the file has %llu bytes, more than the limit of %zu",
                                 (unsigned long long)st.st_size, max_size);
            }
            hint = (size_t)st.st_size;
        }
    }
    marey_allocator al = {0};
    if (allocator) al = *allocator;
    /* A regular file is read into one allocation of its size + 1 (the NUL); anything else
     * (a pipe, a file that grows while read) grows by doubling up to the limit. */
    size_t cap = hint + 1, size = 0;
    char *data = (char *)marey_alloc(&al, cap);
    marey_result r = MAREY_OK;
    if (!data) {
        fclose(f);
        return file_fail(error, MAREY_ERROR_OUT_OF_MEMORY, path, "out of memory reading %zu bytes",
                         cap);
    }
    for (;;) {
        if (size + 1 >= cap) {
            /* One byte probe past the expected end tells EOF apart from a grown file. */
            int ch = fgetc(f);
            if (ch == EOF) break;
            if (size >= max_size) {
                r = file_fail(error, MAREY_ERROR_LIMIT, path,
                              "the file has more than the limit of %zu bytes", max_size);
                break;
            }
            size_t ncap = cap < 4096 ? 4096 : cap * 2;
            if (ncap < cap || ncap - 1 > max_size) ncap = max_size + 1;
            char *p = (char *)marey_realloc(&al, data, cap, ncap);
            if (!p) {
                r = file_fail(error, MAREY_ERROR_OUT_OF_MEMORY, path,
                              "out of memory reading %zu bytes", ncap);
                break;
            }
            data = p;
            cap = ncap;
            data[size++] = (char)ch;
            continue;
        }
        size_t got = fread(data + size, 1, cap - 1 - size, f);
        size += got;
        if (got == 0) {
            if (ferror(f))
                r = file_fail(error, MAREY_ERROR_IO, path, "cannot read: %s", strerror(errno));
            break;
        }
    }
    if (r == MAREY_OK && ferror(f))
        r = file_fail(error, MAREY_ERROR_IO, path, "cannot read: %s", strerror(errno));
    fclose(f);
    if (r != MAREY_OK) {
        marey_free(&al, data, cap);
        return r;
    }
    data[size] = '\0';
    out->data = data;
    out->size = size;
    out->capacity = cap;
    out->allocator = al;
    return MAREY_OK;
}

/* ---- atomic output ---------------------------------------------------------------------- */

static marey_result atomic_fail(marey_error *error, const char *path, const char *what, int err)
{
    return file_fail(error, MAREY_ERROR_IO, path, "%s (%s)", what, strerror(err));
}

/* The temporary files being written now, so that a signal handler can remove them
 * (marey_remove_partial_outputs). Lock-free atomics only, since the handler may run in the
 * middle of any of these functions: a slot is claimed by a compare-and-swap from NULL and
 * cleared before its name is freed. A full table leaves a file untracked (it is still
 * written and renamed as usual). Process-wide by nature, as signals are. */
#define TEMP_SLOTS 64
static _Atomic(char *) temp_paths[TEMP_SLOTS];
static _Atomic int temp_writers[TEMP_SLOTS]; /* a process writing the file (ffmpeg), or 0 */
static _Atomic unsigned temp_counter;

static int temp_register(char *path)
{
    for (int i = 0; i < TEMP_SLOTS; i++) {
        char *expected = NULL;
        if (atomic_compare_exchange_strong(&temp_paths[i], &expected, path)) return i + 1;
    }
    return 0;
}

static void temp_unregister(mareyi_atomic_file *af)
{
    if (af->slot <= 0 || af->slot > TEMP_SLOTS) return;
    atomic_store(&temp_writers[af->slot - 1], 0);
    atomic_store(&temp_paths[af->slot - 1], NULL);
    af->slot = 0;
}

void mareyi_atomic_set_writer(mareyi_atomic_file *af, int pid)
{
    if (af && af->slot > 0 && af->slot <= TEMP_SLOTS) atomic_store(&temp_writers[af->slot - 1], pid);
}

void marey_remove_partial_outputs(void)
{
    /* Async-signal-safe: atomic loads, kill(2) and unlink(2) only. The writer goes first,
     * so that it cannot create the file again once it is removed. */
    for (int i = 0; i < TEMP_SLOTS; i++) {
        int pid = atomic_load(&temp_writers[i]);
        if (pid > 0) kill((pid_t)pid, SIGKILL);
        char *path = atomic_load(&temp_paths[i]);
        if (path) unlink(path);
    }
}

static void atomic_release(mareyi_atomic_file *af)
{
    temp_unregister(af);
    marey_free(&af->allocator, af->path, af->alloc_size);
    af->path = af->tmp_path = NULL;
    af->alloc_size = 0;
    af->file = NULL;
}

/* The file a path names once its symbolic links are followed (a link's target may not
 * exist yet: it is where the output goes), in *out (allocated with al, *out_size bytes).
 * Only the last component is followed: links among the folders are resolved by the
 * kernel anyway, and the rename happens in the final file's own folder. */
static marey_result follow_links(const char *path, const marey_allocator *al, char **out,
                                 size_t *out_size, marey_error *error)
{
    size_t cap = strlen(path) + 1;
    char *cur = (char *)marey_alloc(al, cap);
    if (!cur) return file_fail(error, MAREY_ERROR_OUT_OF_MEMORY, path, "out of memory");
    memcpy(cur, path, cap);
    for (int hops = 0;; hops++) {
        struct stat st;
        if (lstat(cur, &st) != 0 || !S_ISLNK(st.st_mode)) break;
        if (hops == 40) {
            marey_free(al, cur, cap);
            return atomic_fail(error, path, "cannot follow the link", ELOOP);
        }
        char target[4096];
        ssize_t n = readlink(cur, target, sizeof target - 1);
        if (n <= 0) {
            int err = n < 0 ? errno : ENOENT;
            marey_free(al, cur, cap);
            return atomic_fail(error, path, "cannot follow the link", err);
        }
        target[n] = '\0';
        /* A relative target is relative to the link's folder. */
        const char *slash = strrchr(cur, '/');
        size_t dir = target[0] != '/' && slash ? (size_t)(slash - cur) + 1 : 0;
        size_t ncap = dir + (size_t)n + 1;
        char *next = (char *)marey_alloc(al, ncap);
        if (!next) {
            marey_free(al, cur, cap);
            return file_fail(error, MAREY_ERROR_OUT_OF_MEMORY, path, "out of memory");
        }
        memcpy(next, cur, dir);
        memcpy(next + dir, target, (size_t)n + 1);
        marey_free(al, cur, cap);
        cur = next;
        cap = ncap;
    }
    *out = cur;
    *out_size = cap;
    return MAREY_OK;
}

marey_result mareyi_atomic_open(mareyi_atomic_file *af, const char *path,
                                const marey_allocator *allocator, marey_error *error)
{
    if (!af) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no atomic file");
    memset(af, 0, sizeof *af);
    if (!path || !path[0])
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no path to write");
    if (allocator) af->allocator = *allocator;
    /* A symbolic link is written through: the file it names is replaced, the link stays. */
    char *target = NULL;
    size_t target_size = 0;
    marey_result fr = follow_links(path, &af->allocator, &target, &target_size, error);
    if (fr != MAREY_OK) return fr;
    /* One allocation holds the target name and the temporary one: "<target>.tmp.XXXXXX"
     * in the same folder, so the final rename stays within one file system (rename(2) is
     * atomic only there). */
    size_t n = target_size - 1;
    static const char suffix[] = ".tmp.XXXXXX";
    if (n > (SIZE_MAX - sizeof suffix) / 2 - 1) {
        marey_free(&af->allocator, target, target_size);
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "path too long");
    }
    size_t total = (n + 1) + (n + sizeof suffix);
    char *mem = (char *)marey_alloc(&af->allocator, total);
    if (!mem) {
        marey_free(&af->allocator, target, target_size);
        return file_fail(error, MAREY_ERROR_OUT_OF_MEMORY, path, "out of memory");
    }
    af->path = mem;
    af->tmp_path = mem + n + 1;
    af->alloc_size = total;
    memcpy(af->path, target, n + 1);
    marey_free(&af->allocator, target, target_size);
    memcpy(af->tmp_path, af->path, n);
    memcpy(af->tmp_path + n, suffix, sizeof suffix);
    /* Not mkstemp: it creates mode 0600. O_EXCL with mode 0666 gives the new file what the
     * umask allows, like any other program's output; a name taken already is retried. */
    static const char digits[] = "0123456789abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ";
    int fd = -1, err = EEXIST;
    for (int attempt = 0; attempt < 100 && fd < 0 && err == EEXIST; attempt++) {
        uint64_t v = ((uint64_t)getpid() << 20) ^ (uint64_t)atomic_fetch_add(&temp_counter, 1u) ^
                     ((uint64_t)(uintptr_t)af << 7) ^ ((uint64_t)attempt * 0x9E3779B97F4A7C15ull);
        for (int k = 0; k < 6; k++) {
            af->tmp_path[n + sizeof suffix - 7 + k] = digits[v % 62];
            v /= 62;
        }
        fd = open(af->tmp_path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        err = fd < 0 ? errno : 0;
    }
    /* Registered once it is ours (never before: a name another process holds must not be
     * removed); a signal in between leaves this one file behind. */
    if (fd >= 0) af->slot = temp_register(af->tmp_path);
    if (fd < 0) {
        atomic_release(af);
        return atomic_fail(error, path, "cannot create a temporary file beside it", err);
    }
    af->file = fdopen(fd, "wb");
    if (!af->file) {
        err = errno;
        close(fd);
        remove(af->tmp_path);
        atomic_release(af);
        return atomic_fail(error, path, "cannot open the temporary file", err);
    }
    return MAREY_OK;
}

marey_result mareyi_atomic_commit(mareyi_atomic_file *af, marey_error *error)
{
    if (!af || !af->file)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "the file is not open");
    const char *what = NULL;
    int err = 0;
    if (fflush(af->file) != 0 || ferror(af->file)) {
        err = errno ? errno : EIO;
        what = "cannot write";
    }
    if (fclose(af->file) != 0 && !what) {
        err = errno;
        what = "cannot write";
    }
    af->file = NULL;
    if (!what && rename(af->tmp_path, af->path) != 0) {
        err = errno;
        what = "cannot rename the temporary file over it";
    }
    marey_result r = MAREY_OK;
    if (what) {
        remove(af->tmp_path);
        r = atomic_fail(error, af->path, what, err);
    }
    atomic_release(af);
    return r;
}

void mareyi_atomic_abort(mareyi_atomic_file *af)
{
    if (!af) return;
    if (af->file) {
        fclose(af->file);
        af->file = NULL;
        remove(af->tmp_path);
    }
    atomic_release(af);
}

marey_result mareyi_file_write_atomic(const char *path, const marey_allocator *allocator,
                                      const void *data, size_t size, marey_error *error)
{
    if (!path || !path[0] || (size && !data))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no path or no data to write");
    mareyi_atomic_file af;
    marey_result r = mareyi_atomic_open(&af, path, allocator, error);
    if (r) return r;
    if (size && fwrite(data, 1, size, af.file) != size) {
        int err = errno;
        char target[MAREY_ERROR_FILE_MAX];
        snprintf(target, sizeof target, "%s", af.path);
        mareyi_atomic_abort(&af);
        return atomic_fail(error, target, "cannot write", err);
    }
    return mareyi_atomic_commit(&af, error);
}

marey_result mareyi_write_file_atomic(const char *path, const void *data, size_t size,
                                      marey_error *error)
{
    return mareyi_file_write_atomic(path, NULL, data, size, error);
}

/* ---- JSON --------------------------------------------------------------------------------- */

char *mareyi_json_path_key(char *buf, size_t size, const char *base, const char *key)
{
    if (!buf || !size) return buf;
    size_t n = 0;
    if (base && base[0]) {
        n = strnlen(base, size - 1);
        if (base != buf) memmove(buf, base, n);
    }
    buf[n] = '\0';
    if (key) snprintf(buf + n, size - n, "%s%s", n ? "." : "", key);
    return buf;
}

char *mareyi_json_path_index(char *buf, size_t size, const char *base, size_t index)
{
    if (!buf || !size) return buf;
    size_t n = 0;
    if (base && base[0]) {
        n = strnlen(base, size - 1);
        if (base != buf) memmove(buf, base, n);
    }
    buf[n] = '\0';
    snprintf(buf + n, size - n, "[%zu]", index);
    return buf;
}

marey_result mareyi_json_vfail(const mareyi_json_ctx *c, marey_result result, const char *path,
                               const char *fmt, va_list ap)
{
    marey_error *e = c ? c->error : NULL;
    if (!e) return result;
    mareyi_vfail(e, result, fmt, ap);
    mareyi_error_where(e, c->file ? c->file : "", path ? path : "", 0, 0);
    e->byte_offset = UINT64_MAX;
    return result;
}

marey_result mareyi_json_fail(const mareyi_json_ctx *c, marey_result result, const char *path,
                              const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    mareyi_json_vfail(c, result, path, fmt, ap);
    va_end(ap);
    return result;
}

const mareyi_json *mareyi_json_value(const mareyi_json *obj, const char *key)
{
    const mareyi_json *v = key ? (mareyi_json_is_object(obj) ? mareyi_json_get(obj, key) : NULL)
                         : obj;
    return v && !mareyi_json_is_null(v) ? v : NULL;
}

/* The member and its path; MAREY_OK with *out NULL when optional and absent. */
static marey_result member(const mareyi_json_ctx *c, const mareyi_json *obj, const char *key,
                           const char *path, bool required, char *mpath, const mareyi_json **out)
{
    mareyi_json_path_key(mpath, MAREY_ERROR_PATH_MAX, path, key);
    *out = mareyi_json_value(obj, key);
    if (!*out && required) {
        if (key && !mareyi_json_is_object(obj))
            return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, path, "expected an object");
        return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, mpath, "missing required member");
    }
    return MAREY_OK;
}

marey_result mareyi_json_number(const mareyi_json_ctx *c, const mareyi_json *obj, const char *key,
                                const char *path, bool required, double *out)
{
    char p[MAREY_ERROR_PATH_MAX];
    const mareyi_json *v;
    marey_result r = member(c, obj, key, path, required, p, &v);
    if (r || !v) return r;
    if (!mareyi_json_is_number(v)) return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, p, "expected a number");
    if (!isfinite(v->number))
        return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, p, "the number is out of range");
    *out = v->number;
    return MAREY_OK;
}

marey_result mareyi_json_float(const mareyi_json_ctx *c, const mareyi_json *obj, const char *key,
                               const char *path, bool required, float *out)
{
    double d = 0;
    char p[MAREY_ERROR_PATH_MAX];
    const mareyi_json *v;
    marey_result r = member(c, obj, key, path, required, p, &v);
    if (r || !v) return r;
    if ((r = mareyi_json_number(c, v, NULL, p, true, &d))) return r;
    if (fabs(d) > (double)FLT_MAX)
        return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, p, "%g does not fit a float", d);
    *out = (float)d;
    return MAREY_OK;
}

marey_result mareyi_json_int(const mareyi_json_ctx *c, const mareyi_json *obj, const char *key,
                             const char *path, bool required, int64_t min, int64_t max,
                             int64_t *out)
{
    double d = 0;
    char p[MAREY_ERROR_PATH_MAX];
    const mareyi_json *v;
    marey_result r = member(c, obj, key, path, required, p, &v);
    if (r || !v) return r;
    if ((r = mareyi_json_number(c, v, NULL, p, true, &d))) return r;
    if (d != floor(d)) return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, p, "expected an integer, got %g", d);
    /* Compared as doubles first: converting an out-of-range double to int64 is undefined. */
    if (d < (double)min || d > (double)max || (int64_t)d < min || (int64_t)d > max)
        return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, p, "%.17g is out of range [%lld, %lld]",
                                d, (long long)min, (long long)max);
    *out = (int64_t)d;
    return MAREY_OK;
}

marey_result mareyi_json_string(const mareyi_json_ctx *c, const mareyi_json *obj, const char *key,
                                const char *path, bool required, const char **out)
{
    char p[MAREY_ERROR_PATH_MAX];
    const mareyi_json *v;
    marey_result r = member(c, obj, key, path, required, p, &v);
    if (r || !v) return r;
    if (!mareyi_json_is_string(v) || !v->string)
        return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, p, "expected a string");
    *out = v->string;
    return MAREY_OK;
}

marey_result mareyi_json_bool(const mareyi_json_ctx *c, const mareyi_json *obj, const char *key,
                              const char *path, bool required, bool *out)
{
    char p[MAREY_ERROR_PATH_MAX];
    const mareyi_json *v;
    marey_result r = member(c, obj, key, path, required, p, &v);
    if (r || !v) return r;
    if (!mareyi_json_is_bool(v)) return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, p, "expected true or false");
    *out = mareyi_json_is_true(v);
    return MAREY_OK;
}

marey_result mareyi_json_array(const mareyi_json_ctx *c, const mareyi_json *obj, const char *key,
                               const char *path, bool required, const mareyi_json **out,
                               uint32_t *out_count)
{
    char p[MAREY_ERROR_PATH_MAX];
    const mareyi_json *v;
    marey_result r = member(c, obj, key, path, required, p, &v);
    if (r || !v) return r;
    if (!mareyi_json_is_array(v)) return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, p, "expected an array");
    *out = v;
    if (out_count) *out_count = (uint32_t)mareyi_json_size(v);
    return MAREY_OK;
}

marey_result mareyi_json_object(const mareyi_json_ctx *c, const mareyi_json *obj, const char *key,
                                const char *path, bool required, const mareyi_json **out)
{
    char p[MAREY_ERROR_PATH_MAX];
    const mareyi_json *v;
    marey_result r = member(c, obj, key, path, required, p, &v);
    if (r || !v) return r;
    if (!mareyi_json_is_object(v)) return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, p, "expected an object");
    *out = v;
    return MAREY_OK;
}

static marey_result json_vector(const mareyi_json_ctx *c, const mareyi_json *obj, const char *key,
                                const char *path, bool required, float *fout, double *dout,
                                uint32_t n)
{
    char p[MAREY_ERROR_PATH_MAX];
    const mareyi_json *v;
    marey_result r = member(c, obj, key, path, required, p, &v);
    if (r || !v) return r;
    if (!mareyi_json_is_array(v) || (uint32_t)mareyi_json_size(v) != n)
        return mareyi_json_fail(c, MAREY_ERROR_INVALID_DATA, p, "expected an array of %u numbers", n);
    uint32_t i = 0;
    const mareyi_json *e;
    char ep[MAREY_ERROR_PATH_MAX];
    MAREYI_JSON_FOR_EACH(e, v)
    {
        mareyi_json_path_index(ep, sizeof ep, p, i);
        r = fout ? mareyi_json_float(c, e, NULL, ep, true, &fout[i])
                 : mareyi_json_number(c, e, NULL, ep, true, &dout[i]);
        if (r) return r;
        i++;
    }
    return MAREY_OK;
}

marey_result mareyi_json_floats(const mareyi_json_ctx *c, const mareyi_json *obj, const char *key,
                                const char *path, bool required, float *out, uint32_t n)
{
    return json_vector(c, obj, key, path, required, out, NULL, n);
}

marey_result mareyi_json_numbers(const mareyi_json_ctx *c, const mareyi_json *obj, const char *key,
                                 const char *path, bool required, double *out, uint32_t n)
{
    return json_vector(c, obj, key, path, required, NULL, out, n);
}

/* ---- warnings from writers -------------------------------------------------------------- */

void mareyi_warn(mareyi_warn_sink *sink, marey_warning_code code, const char *path, uint32_t line,
                 const char *fmt, ...)
{
    if (!sink) return;
    sink->count++;
    if (!sink->fn) return;
    char msg[MAREY_ERROR_MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    marey_warning w = {code, path ? path : "", line, msg};
    sink->fn(&w, sink->user);
}
