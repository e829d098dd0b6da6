#include "cli.h"

#include "marey/gltf.h"
#include "marey/io.h"
#include "marey/skeleton.h"

#include <errno.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <ctype.h>
#include <time.h>
#include <unistd.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>

extern char **environ;

/* What a fatal signal removes besides marey's own temporaries: the tool's temporary files
 * and the program marey_cli_run waits for (which may be writing one). */
#define CLI_TEMPS 8
static _Atomic(const char *) cli_temps[CLI_TEMPS];
static _Atomic int cli_child;

void marey_cli_temp_add(const char *path)
{
    for (int i = 0; i < CLI_TEMPS; i++) {
        const char *expected = NULL;
        if (atomic_compare_exchange_strong(&cli_temps[i], &expected, path)) return;
    }
}

void marey_cli_temp_drop(const char *path)
{
    for (int i = 0; i < CLI_TEMPS; i++) {
        const char *expected = path;
        if (atomic_compare_exchange_strong(&cli_temps[i], &expected, NULL)) return;
    }
}

int marey_cli_report(const char *command, marey_result result, const marey_error *error)
{
    char buf[1024];
    if (error && (error->message[0] || error->file[0])) {
        marey_error_format(error, buf, sizeof buf);
    } else {
        snprintf(buf, sizeof buf, "%s", marey_result_string(result));
    }
    fprintf(stderr, "marey %s: %s\n", command, buf);
    return result == MAREY_ERROR_INVALID_ARGUMENT ? 2 : 1;
}

int marey_cli_usage_error(const char *command, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "marey %s: ", command);
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, " (see 'marey %s --help')\n", command);
    va_end(ap);
    return 2;
}

bool marey_cli_has_ext(const char *path, const char *ext)
{
    size_t n = strlen(path), e = strlen(ext);
    return n >= e && strcasecmp(path + n - e, ext) == 0;
}

marey_result marey_cli_write_file(const char *path, const void *data, size_t size,
                                  marey_error *error)
{
    if (!strcmp(path, "-")) {
        errno = 0;
        if (fwrite(data, 1, size, stdout) != size || fflush(stdout) != 0) {
            if (error) {
                error->result = MAREY_ERROR_IO;
                snprintf(error->message, sizeof error->message, "cannot write to stdout: %s",
                         strerror(errno ? errno : EIO));
            }
            return MAREY_ERROR_IO;
        }
        return MAREY_OK;
    }
    return marey_write_file(path, data, size, error);
}

void marey_cli_buf_append(marey_cli_buf *b, const void *data, size_t size)
{
    if (b->failed) return;
    if (b->size + size + 1 > b->capacity) {
        size_t cap = b->capacity ? b->capacity : 4096;
        while (cap < b->size + size + 1) cap *= 2;
        char *p = realloc(b->data, cap);
        if (!p) {
            b->failed = true;
            return;
        }
        b->data = p;
        b->capacity = cap;
    }
    memcpy(b->data + b->size, data, size);
    b->size += size;
    b->data[b->size] = '\0';
}

void marey_cli_buf_printf(marey_cli_buf *b, const char *fmt, ...)
{
    char small[512];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(small, sizeof small, fmt, ap);
    va_end(ap);
    if (n < 0) {
        b->failed = true;
        return;
    }
    if ((size_t)n < sizeof small) {
        marey_cli_buf_append(b, small, (size_t)n);
        return;
    }
    char *big = malloc((size_t)n + 1);
    if (!big) {
        b->failed = true;
        return;
    }
    va_start(ap, fmt);
    vsnprintf(big, (size_t)n + 1, fmt, ap);
    va_end(ap);
    marey_cli_buf_append(b, big, (size_t)n);
    free(big);
}

void marey_cli_buf_json_string(marey_cli_buf *b, const char *s)
{
    if (!s) {
        marey_cli_buf_printf(b, "null");
        return;
    }
    marey_cli_buf_append(b, "\"", 1);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\')
            marey_cli_buf_printf(b, "\\%c", *p);
        else if (*p < 0x20)
            marey_cli_buf_printf(b, "\\u%04x", *p);
        else
            marey_cli_buf_append(b, p, 1);
    }
    marey_cli_buf_append(b, "\"", 1);
}

void marey_cli_buf_free(marey_cli_buf *b)
{
    free(b->data);
    memset(b, 0, sizeof *b);
}

double marey_cli_now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void marey_cli_progress_begin(marey_cli_progress *p, const char *label, size_t total, bool quiet)
{
    memset(p, 0, sizeof *p);
    p->label = label;
    p->total = total;
    p->start_s = marey_cli_now_seconds();
    p->enabled = !quiet && isatty(fileno(stderr));
}

void marey_cli_progress_update(marey_cli_progress *p, size_t done)
{
    if (!p->enabled) return;
    double now = marey_cli_now_seconds();
    double elapsed = now - p->start_s;
    /* Only work longer than a second gets a bar; redraw at most 10 times a second. */
    if (elapsed < 1.0 || now - p->last_draw_s < 0.1) return;
    p->last_draw_s = now;
    double rate = elapsed > 0 ? (double)done / elapsed : 0;
    double left = rate > 0 && p->total > done ? (double)(p->total - done) / rate : 0;
    int width = 30;
    int filled = p->total ? (int)((double)width * (double)done / (double)p->total) : 0;
    if (filled > width) filled = width;
    char bar[64];
    for (int i = 0; i < width; i++) bar[i] = i < filled ? '#' : '.';
    bar[width] = '\0';
    fprintf(stderr, "\r%s [%s] %zu/%zu  %.1f/s  %.0fs left ", p->label, bar, done, p->total,
            rate, left);
    fflush(stderr);
    p->drawn = true;
}

void marey_cli_progress_end(marey_cli_progress *p)
{
    if (p->enabled && p->drawn) {
        marey_cli_progress_update(p, p->total);
        fputc('\n', stderr);
    }
}

int marey_cli_run(char *const argv[])
{
    int devnull = open("/dev/null", O_RDWR);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    if (devnull >= 0) {
        posix_spawn_file_actions_adddup2(&fa, devnull, 0);
        posix_spawn_file_actions_adddup2(&fa, devnull, 1);
        posix_spawn_file_actions_adddup2(&fa, devnull, 2);
    }
    pid_t pid;
    int rc = posix_spawnp(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (devnull >= 0) close(devnull);
    if (rc != 0) return 127;
    atomic_store(&cli_child, (int)pid);
    int status = 0;
    pid_t got;
    while ((got = waitpid(pid, &status, 0)) < 0 && errno == EINTR) {}
    atomic_store(&cli_child, 0);
    if (got < 0) return 127;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 126;
}

/* "marey: warning: FILE: [path: | line N: ]message" on stderr. */
void marey_cli_warning(const marey_warning *w, void *user)
{
    const char *file = user;
    fprintf(stderr, "marey: warning: ");
    if (file && *file) fprintf(stderr, "%s: ", file);
    if (w->path && *w->path) fprintf(stderr, "%s: ", w->path);
    else if (w->line) fprintf(stderr, "line %u: ", w->line);
    fprintf(stderr, "%s\n", w->message ? w->message : "");
}

void marey_cli_warn(bool quiet, const char *file, const char *fmt, ...)
{
    if (quiet) return;
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    marey_warning w = {MAREY_WARNING_GENERAL, "", 0, buf};
    marey_cli_warning(&w, (void *)file);
}

marey_load_options marey_cli_load_options(const char *path, bool quiet)
{
    marey_load_options opts;
    memset(&opts, 0, sizeof opts);
    opts.quiet = true;
    if (!quiet) {
        opts.warning = marey_cli_warning;
        opts.warning_user = (void *)path;
    }
    marey_cli_package_paths(&opts);
    return opts;
}

marey_result marey_cli_load_asset(const char *path, bool quiet, marey_asset **out,
                                  marey_error *error)
{
    marey_load_options opts = marey_cli_load_options(path, quiet);
    /* A file is known by its content as well (marey_asset_load_file); what cannot be
     * looked at first (stdin, a pipe) without a known extension is glTF's to tell. */
    struct stat st;
    bool regular = strcmp(path, "-") && (stat(path, &st) != 0 || S_ISREG(st.st_mode) ||
                                         S_ISDIR(st.st_mode));
    marey_result r = marey_asset_format_from_path(path) == MAREY_FORMAT_UNKNOWN && !regular
                         ? marey_gltf_load_file(path, &opts, out, error)
                         : marey_asset_load_file(path, &opts, out, error);
    if (r != MAREY_OK && error && !error->file[0]) snprintf(error->file, sizeof error->file, "%s", path);
    return r;
}

/* SIGINT, SIGTERM, SIGHUP: the partial outputs go, then the signal does what it would
 * have done (the exit status says the signal), as async-signal-safe calls only. */
static void on_fatal_signal(int sig)
{
    int child = atomic_load(&cli_child);
    if (child > 0) kill((pid_t)child, SIGKILL);
    for (int i = 0; i < CLI_TEMPS; i++) {
        const char *path = atomic_load(&cli_temps[i]);
        if (path) unlink(path);
    }
    marey_remove_partial_outputs();
    signal(sig, SIG_DFL);
    raise(sig);
}

void marey_cli_remove_outputs_on_signals(void)
{
    static const int sigs[] = {SIGINT, SIGTERM, SIGHUP};
    for (size_t i = 0; i < sizeof sigs / sizeof sigs[0]; i++) {
        struct sigaction old, sa;
        /* A signal the parent had ignored (nohup, a background job) stays ignored. */
        if (sigaction(sigs[i], NULL, &old) != 0 || old.sa_handler == SIG_IGN) continue;
        memset(&sa, 0, sizeof sa);
        sa.sa_handler = on_fatal_signal;
        sigemptyset(&sa.sa_mask);
        sigaction(sigs[i], &sa, NULL);
    }
}

int marey_cli_make_parent_dirs(const char *path)
{
    char buf[4096];
    size_t n = strlen(path);
    if (n >= sizeof buf) return ENAMETOOLONG;
    memcpy(buf, path, n + 1);
    char *slash = strrchr(buf, '/');
    if (!slash || slash == buf) return 0;
    *slash = '\0';
    /* Each prefix in turn, as mkdir -p does; a folder that exists already is fine. */
    for (char *p = buf + 1;; p++) {
        if (*p == '/' || *p == '\0') {
            char c = *p;
            *p = '\0';
            struct stat st;
            if (mkdir(buf, 0777) != 0 && errno != EEXIST) return errno;
            if (stat(buf, &st) != 0) return errno;
            if (!S_ISDIR(st.st_mode)) return ENOTDIR;
            *p = c;
            if (!c) break;
        }
    }
    return 0;
}

/* Levenshtein distance, ignoring case, of two names (each cut at 63 characters). */
static size_t name_distance(const char *a, const char *b)
{
    size_t na = strlen(a), nb = strlen(b);
    if (na > 63) na = 63;
    if (nb > 63) nb = 63;
    size_t row[64];
    for (size_t j = 0; j <= nb; j++) row[j] = j;
    for (size_t i = 1; i <= na; i++) {
        size_t diag = row[0];
        row[0] = i;
        for (size_t j = 1; j <= nb; j++) {
            size_t up = row[j];
            size_t cost = tolower((unsigned char)a[i - 1]) != tolower((unsigned char)b[j - 1]);
            size_t best = diag + cost;
            if (up + 1 < best) best = up + 1;
            if (row[j - 1] + 1 < best) best = row[j - 1] + 1;
            row[j] = best;
            diag = up;
        }
    }
    return row[nb];
}

void marey_cli_names_hint(char *buf, size_t size, const char *what, const char *wanted,
                          const char *(*name_at)(const void *ctx, size_t i), const void *ctx,
                          size_t count)
{
    if (!size) return;
    buf[0] = '\0';
    if (!count) {
        snprintf(buf, size, "there are no %s", what);
        return;
    }
    size_t len = (size_t)snprintf(buf, size, "%s: ", what);
    size_t shown = 0, best = SIZE_MAX, best_d = SIZE_MAX;
    bool tie = false;
    for (size_t i = 0; i < count; i++) {
        const char *name = name_at(ctx, i);
        if (!name || !*name) continue;
        size_t d = wanted ? name_distance(wanted, name) : SIZE_MAX;
        if (d == best_d) tie = true;
        if (d < best_d) best_d = d, best = i, tie = false;
        /* Up to about 400 characters of names; the rest are counted. */
        if (len < 400 && len < size) {
            len += (size_t)snprintf(buf + len, size - len, "%s%s", shown ? ", " : "", name);
            shown++;
        }
    }
    size_t named = 0;
    for (size_t i = 0; i < count; i++) named += name_at(ctx, i) && *name_at(ctx, i);
    if (shown < named && len < size)
        len += (size_t)snprintf(buf + len, size - len, ", ... (%zu more)", named - shown);
    /* A suggestion only when it is close (at most a third of the name's letters wrong, at
     * least one) and the only one that close. */
    size_t limit = wanted ? strlen(wanted) / 3 : 0;
    if (limit < 1) limit = 1;
    if (best != SIZE_MAX && !tie && best_d <= limit && len < size)
        snprintf(buf + len, size - len, " (did you mean '%s'?)", name_at(ctx, best));
}

static const char *clip_name_at(const void *ctx, size_t i)
{
    return ((const marey_asset *)ctx)->clips[i].name;
}

static const char *joint_name_at(const void *ctx, size_t i)
{
    const marey_skeleton *s = ctx;
    return s->names ? s->names[i] : NULL;
}

void marey_cli_clip_hint(char *buf, size_t size, const marey_asset *asset, const char *wanted)
{
    marey_cli_names_hint(buf, size, "clips", wanted, clip_name_at, asset, asset->clip_count);
}

void marey_cli_joint_hint(char *buf, size_t size, const marey_skeleton *skeleton, const char *wanted)
{
    marey_cli_names_hint(buf, size, "joints", wanted, joint_name_at, skeleton, skeleton->joint_count);
}

int32_t marey_cli_find_clip(const marey_asset *asset, const char *spec)
{
    char *end;
    long v = strtol(spec, &end, 10);
    if (*spec && !*end) return v >= 0 && v < (long)asset->clip_count ? (int32_t)v : -1;
    for (uint32_t c = 0; c < asset->clip_count; c++)
        if (asset->clips[c].name && !strcmp(asset->clips[c].name, spec)) return (int32_t)c;
    return -1;
}

int marey_cli_no_clip_error(const char *command, const char *file, const marey_asset *asset,
                            const char *spec)
{
    char hint[1024];
    marey_cli_clip_hint(hint, sizeof hint, asset, spec);
    return marey_cli_usage_error(command, "%s: no clip '%s'; %s", file, spec, hint);
}

int marey_cli_check_clip(const char *command, const marey_asset *asset, const char *spec)
{
    if (!spec || !strcmp(spec, "none") || !asset->clip_count) return 0;
    char *end = NULL;
    long n = strtol(spec, &end, 10);
    if (end != spec && *end == '\0') {
        if (n >= 0 && n < (long)asset->clip_count) return 0;
        return marey_cli_usage_error(command, "no clip %s: the file has %u clip%s (0..%u)", spec,
                                     asset->clip_count, asset->clip_count == 1 ? "" : "s",
                                     asset->clip_count - 1);
    }
    for (uint32_t i = 0; i < asset->clip_count; i++)
        if (asset->clips[i].name && !strcmp(asset->clips[i].name, spec)) return 0;
    char hint[1024];
    marey_cli_clip_hint(hint, sizeof hint, asset, spec);
    return marey_cli_usage_error(command, "no clip '%s'; %s", spec, hint);
}
