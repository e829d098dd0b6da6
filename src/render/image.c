/* PNG (libpng), animated GIF (giflib, median-cut palettes) and MP4 (the ffmpeg program)
 * writers. Every output goes to a temporary file that is renamed into place when
 * complete. */
#include "marey/image.h"
#include "png_internal.h"
#include "services.h"

#include <errno.h>
#include <fcntl.h>
#include <gif_lib.h>
#include <math.h>
#include <png.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

extern char **environ;

static marey_result io_fail(marey_error *error, const char *path, const char *what)
{
    mareyi_fail(error, MAREY_ERROR_IO, "%s", what);
    mareyi_error_where(error, path, NULL, 0, 0);
    return MAREY_ERROR_IO;
}

/* ---- PNG -------------------------------------------------------------------------------- */

/* libpng's memory (png_internal.h). */
#define PNG_BLOCK_HEADER ((size_t)16)

png_voidp mareyi_png_alloc(png_structp png, png_alloc_size_t size)
{
    mareyi_png_memory *m = (mareyi_png_memory *)png_get_mem_ptr(png);
    unsigned char *p = size <= SIZE_MAX - PNG_BLOCK_HEADER
                           ? (unsigned char *)marey_alloc(&m->allocator, PNG_BLOCK_HEADER + size)
                           : NULL;
    if (!p) {
        m->oom = true;
        return NULL;
    }
    size_t n = size;
    memcpy(p, &n, sizeof n);
    return p + PNG_BLOCK_HEADER;
}

void mareyi_png_free(png_structp png, png_voidp ptr)
{
    if (!ptr) return;
    mareyi_png_memory *m = (mareyi_png_memory *)png_get_mem_ptr(png);
    unsigned char *p = (unsigned char *)ptr - PNG_BLOCK_HEADER;
    size_t n;
    memcpy(&n, p, sizeof n);
    marey_free(&m->allocator, p, PNG_BLOCK_HEADER + n);
}

/* The writer's memory and messages. libpng's default error and warning handlers print to
 * stderr: ours keep the error's text for the marey_error and pass warnings to the
 * options' callback. */
typedef struct png_ctx {
    mareyi_png_memory mem; /* mem.oom: the error is MAREY_ERROR_OUT_OF_MEMORY */
    mareyi_warn_sink *warn;
    char message[128];
} png_ctx;

static void png_on_error(png_structp png, png_const_charp msg)
{
    png_ctx *c = (png_ctx *)png_get_error_ptr(png);
    snprintf(c->message, sizeof c->message, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}

static void png_on_warning(png_structp png, png_const_charp msg)
{
    png_ctx *c = (png_ctx *)png_get_error_ptr(png);
    mareyi_warn(c->warn, MAREY_WARNING_GENERAL, NULL, 0, "libpng: %s", msg ? msg : "");
}

static marey_result write_png_stream(FILE *f, const uint8_t *rgba, uint32_t w, uint32_t h,
                                     png_ctx *c)
{
    png_structp png = png_create_write_struct_2(PNG_LIBPNG_VER_STRING, c, png_on_error,
                                                png_on_warning, &c->mem, mareyi_png_alloc, mareyi_png_free);
    if (!png) return MAREY_ERROR_OUT_OF_MEMORY;
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, NULL);
        return MAREY_ERROR_OUT_OF_MEMORY;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return c->mem.oom ? MAREY_ERROR_OUT_OF_MEMORY : MAREY_ERROR_IO;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, w, h, 8, PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(png, 6);
    png_write_info(png, info);
    for (uint32_t y = 0; y < h; y++) png_write_row(png, (png_const_bytep)(rgba + (size_t)y * w * 4));
    png_write_end(png, NULL);
    png_destroy_write_struct(&png, &info);
    return MAREY_OK;
}

marey_result marey_image_write_png_with(const char *path, const uint8_t *rgba, uint32_t width,
                                        uint32_t height, const marey_image_write_options *options,
                                        marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (!path || !rgba || !width || !height)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "PNG: empty image or no path");
    marey_image_write_options o = {0};
    if (options) o = *options;
    if (o.warning_count) *o.warning_count = 0;
    mareyi_warn_sink warn = {o.warning, o.warning_user, 0};
    png_ctx c;
    memset(&c, 0, sizeof c);
    c.mem.allocator = o.allocator;
    c.warn = &warn;
    mareyi_atomic_file af;
    marey_result r = mareyi_atomic_open(&af, path, &o.allocator, error);
    if (r) return r;
    r = write_png_stream(af.file, rgba, width, height, &c);
    if (r != MAREY_OK) {
        /* libpng says "Write Error"; the system says why. */
        int err = errno;
        const char *why = ferror(af.file) && err ? strerror(err) : NULL;
        mareyi_atomic_abort(&af);
        if (r == MAREY_ERROR_OUT_OF_MEMORY)
            mareyi_fail(error, r, "out of memory writing the PNG file");
        else
            mareyi_fail(error, r, "cannot write the PNG file%s%s%s%s%s", c.message[0] ? ": " : "",
                        c.message, why ? " (" : "", why ? why : "", why ? ")" : "");
        mareyi_error_where(error, path, "", 0, 0);
        return r;
    }
    r = mareyi_atomic_commit(&af, error);
    if (o.warning_count) *o.warning_count = warn.count;
    return r;
}

marey_result marey_image_write_png(const char *path, const uint8_t *rgba, uint32_t width,
                                   uint32_t height, marey_error *error)
{
    return marey_image_write_png_with(path, rgba, width, height, NULL, error);
}

marey_result marey_image_read_png(const char *path, const marey_allocator *allocator,
                                  marey_buffer *out_rgba, uint32_t *width, uint32_t *height,
                                  marey_error *error)
{
    if (out_rgba) memset(out_rgba, 0, sizeof *out_rgba);
    if (!path || !out_rgba || !width || !height)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "PNG: no path or no output");
    /* libpng's simplified reader allocates its own state with malloc (it takes no memory
     * functions); the pixels come from `allocator`. */
    png_image image;
    memset(&image, 0, sizeof image);
    image.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&image, path))
        return io_fail(error, path, image.message[0] ? image.message : "cannot read the PNG file");
    image.format = PNG_FORMAT_RGBA;
    size_t size = PNG_IMAGE_SIZE(image);
    uint8_t *buf = (uint8_t *)marey_alloc(allocator, size ? size : 1);
    if (!buf) {
        png_image_free(&image);
        mareyi_error_where(error, path, "", 0, 0);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory reading a PNG");
    }
    if (!png_image_finish_read(&image, NULL, buf, 0, NULL)) {
        marey_free(allocator, buf, size ? size : 1);
        return io_fail(error, path, image.message[0] ? image.message : "cannot decode the PNG file");
    }
    out_rgba->data = buf;
    out_rgba->size = size;
    out_rgba->capacity = size ? size : 1;
    if (allocator) out_rgba->allocator = *allocator;
    *width = image.width;
    *height = image.height;
    return MAREY_OK;
}

marey_image_diff marey_image_compare(const uint8_t *a, const uint8_t *b, uint32_t width,
                                     uint32_t height, uint32_t threshold)
{
    marey_image_diff d = {0, INFINITY, 0, 0};
    size_t pixels = (size_t)width * height;
    if (!pixels) return d;
    double sum = 0, sq = 0;
    size_t over = 0;
    for (size_t i = 0; i < pixels; i++) {
        uint32_t worst = 0;
        for (int c = 0; c < 3; c++) {
            int diff = abs((int)a[i * 4 + c] - (int)b[i * 4 + c]);
            sum += diff;
            sq += (double)diff * diff;
            if ((uint32_t)diff > worst) worst = (uint32_t)diff;
        }
        if (worst > d.max_abs) d.max_abs = worst;
        if (worst > threshold) over++;
    }
    d.mean_abs = sum / (3.0 * (double)pixels);
    double mse = sq / (3.0 * (double)pixels);
    d.psnr_db = mse > 0 ? 10.0 * log10(255.0 * 255.0 / mse) : INFINITY;
    d.fraction_over = (double)over / (double)pixels;
    return d;
}

/* ---- GIF: median cut (Heckbert 1982) on a 5-bit-per-channel histogram ------------------ */

typedef struct color_box {
    uint8_t lo[3], hi[3]; /* inclusive bin ranges */
    uint64_t count;
} color_box;

#define BIN(r, g, b) (((uint32_t)(r) << 10) | ((uint32_t)(g) << 5) | (uint32_t)(b))

static void box_shrink(color_box *box, const uint32_t *hist)
{
    uint8_t lo[3] = {31, 31, 31}, hi[3] = {0, 0, 0};
    uint64_t count = 0;
    for (int r = box->lo[0]; r <= box->hi[0]; r++)
        for (int g = box->lo[1]; g <= box->hi[1]; g++)
            for (int b = box->lo[2]; b <= box->hi[2]; b++) {
                uint32_t n = hist[BIN(r, g, b)];
                if (!n) continue;
                count += n;
                int v[3] = {r, g, b};
                for (int c = 0; c < 3; c++) {
                    if (v[c] < lo[c]) lo[c] = (uint8_t)v[c];
                    if (v[c] > hi[c]) hi[c] = (uint8_t)v[c];
                }
            }
    box->count = count;
    if (count) {
        memcpy(box->lo, lo, 3);
        memcpy(box->hi, hi, 3);
    }
}

/* Builds a palette of at most 256 colours for one frame and the map from histogram bin
 * to palette index. */
static int median_cut(const uint8_t *rgba, size_t pixels, uint32_t *hist, uint8_t *bin_to_index,
                      GifColorType *palette)
{
    memset(hist, 0, 32768 * sizeof *hist);
    for (size_t i = 0; i < pixels; i++)
        hist[BIN(rgba[i * 4] >> 3, rgba[i * 4 + 1] >> 3, rgba[i * 4 + 2] >> 3)]++;
    color_box boxes[256];
    int count = 1;
    boxes[0] = (color_box){{0, 0, 0}, {31, 31, 31}, 0};
    box_shrink(&boxes[0], hist);
    while (count < 256) {
        /* Split the box with the most pixels among those that can still be split,
         * along its longest side, at the median of its pixel counts. */
        int best = -1;
        for (int i = 0; i < count; i++) {
            int span = 0;
            for (int c = 0; c < 3; c++) span |= boxes[i].hi[c] - boxes[i].lo[c];
            if (span && (best < 0 || boxes[i].count > boxes[best].count)) best = i;
        }
        if (best < 0) break;
        color_box *bx = &boxes[best];
        int axis = 0;
        for (int c = 1; c < 3; c++)
            if (bx->hi[c] - bx->lo[c] > bx->hi[axis] - bx->lo[axis]) axis = c;
        uint64_t plane[32] = {0};
        for (int r = bx->lo[0]; r <= bx->hi[0]; r++)
            for (int g = bx->lo[1]; g <= bx->hi[1]; g++)
                for (int b = bx->lo[2]; b <= bx->hi[2]; b++) {
                    int v[3] = {r, g, b};
                    plane[v[axis]] += hist[BIN(r, g, b)];
                }
        uint64_t acc = 0;
        int cut = bx->lo[axis];
        for (int v = bx->lo[axis]; v < bx->hi[axis]; v++) {
            acc += plane[v];
            cut = v;
            if (2 * acc >= bx->count) break;
        }
        color_box a = *bx, b = *bx;
        a.hi[axis] = (uint8_t)cut;
        b.lo[axis] = (uint8_t)(cut + 1);
        box_shrink(&a, hist);
        box_shrink(&b, hist);
        *bx = a;
        boxes[count++] = b;
    }
    memset(bin_to_index, 0, 32768);
    for (int i = 0; i < count; i++) {
        double sum[3] = {0, 0, 0};
        uint64_t n = 0;
        for (int r = boxes[i].lo[0]; r <= boxes[i].hi[0]; r++)
            for (int g = boxes[i].lo[1]; g <= boxes[i].hi[1]; g++)
                for (int b = boxes[i].lo[2]; b <= boxes[i].hi[2]; b++) {
                    uint32_t k = BIN(r, g, b), h = hist[k];
                    bin_to_index[k] = (uint8_t)i;
                    /* bin centre: (v << 3) + 4 */
                    sum[0] += (double)h * ((r << 3) + 4);
                    sum[1] += (double)h * ((g << 3) + 4);
                    sum[2] += (double)h * ((b << 3) + 4);
                    n += h;
                }
        if (!n) n = 1;
        palette[i].Red = (GifByteType)(sum[0] / (double)n);
        palette[i].Green = (GifByteType)(sum[1] / (double)n);
        palette[i].Blue = (GifByteType)(sum[2] / (double)n);
    }
    for (int i = count; i < 256; i++) palette[i] = palette[0];
    return count;
}

/* ---- video writer ----------------------------------------------------------------------- */

struct marey_video_writer {
    marey_video_format format;
    uint32_t width, height;
    float fps;
    marey_allocator allocator; /* this struct, the path copy and the GIF buffers */
    marey_image_write_options options;
    char *path; /* the user's path (a %d pattern for PNG sequences) */
    size_t path_size;
    mareyi_atomic_file out; /* GIF and MP4: the temporary file renamed on close */
    uint32_t frames;
    /* GIF */
    GifFileType *gif;
    uint32_t *hist;
    uint8_t *bin_to_index, *indices;
    double gif_time_cs; /* accumulated time in 1/100 s, for exact average frame rate */
    /* MP4 */
    pid_t ffmpeg;
    int pipe_fd;
    int log_fd;            /* ffmpeg's stderr (non-blocking), -1 once closed */
    char log[512];         /* its first bytes: what went wrong */
    size_t log_size;
};

bool marey_video_ffmpeg_available(void)
{
    int devnull = open("/dev/null", O_RDWR);
    if (devnull < 0) return false;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, devnull, 0);
    posix_spawn_file_actions_adddup2(&fa, devnull, 1);
    posix_spawn_file_actions_adddup2(&fa, devnull, 2);
    char *argv[] = {"ffmpeg", "-version", NULL};
    pid_t pid;
    int rc = posix_spawnp(&pid, "ffmpeg", &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(devnull);
    if (rc != 0) return false;
    int status = 0;
    if (waitpid(pid, &status, 0) < 0) return false;
    return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

marey_video_format marey_video_format_from_path(const char *path)
{
    size_t n = strlen(path);
    if (strchr(path, '%')) return MAREY_VIDEO_PNG_SEQUENCE;
    if (n >= 4 && !strcasecmp(path + n - 4, ".gif")) return MAREY_VIDEO_GIF;
    if (n >= 4 && !strcasecmp(path + n - 4, ".mp4")) return MAREY_VIDEO_MP4;
    if (n >= 4 && !strcasecmp(path + n - 4, ".png")) return MAREY_VIDEO_PNG_SEQUENCE;
    return MAREY_VIDEO_AUTO;
}

static void writer_free(marey_video_writer *w)
{
    if (!w) return;
    marey_allocator al = w->allocator;
    mareyi_atomic_abort(&w->out); /* nothing left when already committed */
    if (w->log_fd >= 0) close(w->log_fd);
    marey_free(&al, w->path, w->path_size);
    marey_free(&al, w->hist, 32768 * sizeof *w->hist);
    marey_free(&al, w->bin_to_index, 32768);
    marey_free(&al, w->indices, (size_t)w->width * w->height);
    marey_free(&al, w, sizeof *w);
}

/* giflib writes through this (EGifOpen), into the atomic temporary file. */
static int gif_output(GifFileType *gif, const GifByteType *data, int size)
{
    FILE *f = (FILE *)gif->UserData;
    return size > 0 ? (int)fwrite(data, 1, (size_t)size, f) : 0;
}

static marey_result open_ffmpeg(marey_video_writer *w, marey_error *error)
{
    int fds[2], log_fds[2];
    if (pipe(fds) != 0) return io_fail(error, w->path, "cannot create a pipe to ffmpeg");
    if (pipe(log_fds) != 0) {
        close(fds[0]);
        close(fds[1]);
        return io_fail(error, w->path, "cannot create a pipe to ffmpeg");
    }
    /* Our ends are not inherited by ffmpeg (nor by any other program started meanwhile,
     * which would keep ffmpeg's input open); its stderr is read as frames are sent. */
    (void)fcntl(fds[1], F_SETFD, FD_CLOEXEC);
    (void)fcntl(log_fds[0], F_SETFD, FD_CLOEXEC);
    (void)fcntl(log_fds[0], F_SETFL, O_NONBLOCK);
    int devnull = open("/dev/null", O_RDWR);
    char size[32], rate[32];
    snprintf(size, sizeof size, "%ux%u", w->width, w->height);
    snprintf(rate, sizeof rate, "%g", (double)w->fps);
    /* yuv420p needs even dimensions: pad by one pixel when odd. */
    char *argv[] = {"ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgba",
                    "-s", size, "-r", rate, "-i", "-", "-vf",
                    "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264", "-pix_fmt", "yuv420p",
                    "-movflags", "+faststart", "-f", "mp4", w->out.tmp_path, NULL};
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, fds[0], 0);
    if (devnull >= 0) posix_spawn_file_actions_adddup2(&fa, devnull, 1);
    posix_spawn_file_actions_adddup2(&fa, log_fds[1], 2);
    int rc = posix_spawnp(&w->ffmpeg, "ffmpeg", &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(fds[0]);
    close(log_fds[1]);
    if (devnull >= 0) close(devnull);
    if (rc != 0) {
        close(fds[1]);
        close(log_fds[0]);
        return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                           "MP4 output needs the ffmpeg program, which is not installed "
                           "(apt-get install ffmpeg); write a .gif or .png instead");
    }
    w->pipe_fd = fds[1];
    w->log_fd = log_fds[0];
    mareyi_atomic_set_writer(&w->out, (int)w->ffmpeg);
    return MAREY_OK;
}

/* Reads what ffmpeg has written to its stderr, keeping the first bytes. `wait`: until it
 * closes it (ffmpeg has exited), else what is there now. */
static void drain_ffmpeg_log(marey_video_writer *w, bool wait)
{
    if (w->log_fd < 0) return;
    if (wait) (void)fcntl(w->log_fd, F_SETFL, 0);
    char buf[4096];
    for (;;) {
        ssize_t n = read(w->log_fd, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) {
            if (n == 0 || wait) {
                close(w->log_fd);
                w->log_fd = -1;
            }
            return;
        }
        size_t keep = sizeof w->log - 1 - w->log_size;
        if (keep > (size_t)n) keep = (size_t)n;
        memcpy(w->log + w->log_size, buf, keep);
        w->log_size += keep;
        w->log[w->log_size] = '\0';
    }
}

/* ffmpeg may exit 0 after "Error writing trailer" (a full disk, a file-size limit): with
 * -loglevel error it says nothing unless something went wrong, so any error line counts,
 * as do the system's messages for a failed write. */
static bool ffmpeg_log_failed(const char *log)
{
    return strstr(log, "rror") || strstr(log, "No space left") || strstr(log, "too large");
}

/* A complete MP4 (ISO/IEC 14496-12, 4.2): top-level boxes, each a 32-bit big-endian size
 * (1: a 64-bit size follows the type; 0: to the end of the file) and a type, that tile the
 * file exactly, with ftyp, mdat and moov among them. A write cut short leaves the last box
 * shorter than its size, or no moov (ffmpeg writes it at the end). */
static bool mp4_complete(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) return false;
    bool ftyp = false, mdat = false, moov = false, ok = true;
    uint64_t at = 0, file_size = 0;
    if (fseek(f, 0, SEEK_END) != 0) ok = false;
    long end = ok ? ftell(f) : -1;
    if (end < 0) ok = false;
    else file_size = (uint64_t)end;
    while (ok && at < file_size) {
        unsigned char h[16];
        if (file_size - at < 8 || fseek(f, (long)at, SEEK_SET) != 0 || fread(h, 1, 8, f) != 8) {
            ok = false;
            break;
        }
        uint64_t size = ((uint64_t)h[0] << 24) | ((uint64_t)h[1] << 16) | ((uint64_t)h[2] << 8) | h[3];
        uint64_t header = 8;
        if (size == 1) {
            if (fread(h + 8, 1, 8, f) != 8) {
                ok = false;
                break;
            }
            size = 0;
            for (int i = 8; i < 16; i++) size = (size << 8) | h[i];
            header = 16;
        } else if (size == 0) {
            size = file_size - at;
        }
        if (size < header || size > file_size - at) {
            ok = false;
            break;
        }
        if (!memcmp(h + 4, "ftyp", 4)) ftyp = true;
        if (!memcmp(h + 4, "mdat", 4)) mdat = true;
        if (!memcmp(h + 4, "moov", 4)) moov = true;
        at += size;
    }
    fclose(f);
    return ok && ftyp && mdat && moov;
}

marey_result marey_video_open_with(const char *path, marey_video_format format, uint32_t width,
                                   uint32_t height, float fps,
                                   const marey_image_write_options *options,
                                   marey_video_writer **out, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    *out = NULL;
    if (!path || !width || !height || !(fps > 0))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "video: bad size, rate or path");
    if (format == MAREY_VIDEO_AUTO) format = marey_video_format_from_path(path);
    if (format == MAREY_VIDEO_AUTO) {
        mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                    "cannot tell the output format from the name (use .mp4, .gif, .png or %%04d.png)");
        mareyi_error_where(error, path, NULL, 0, 0);
        return MAREY_ERROR_INVALID_ARGUMENT;
    }
    if (format == MAREY_VIDEO_MP4 && !marey_video_ffmpeg_available())
        return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                           "MP4 output needs the ffmpeg program, which is not installed "
                           "(apt-get install ffmpeg); write a .gif or .png instead");
    marey_image_write_options o = {0};
    if (options) o = *options;
    marey_video_writer *w = (marey_video_writer *)marey_alloc(&o.allocator, sizeof *w);
    if (!w) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    memset(w, 0, sizeof *w);
    w->allocator = o.allocator;
    w->options = o;
    w->format = format;
    w->width = width;
    w->height = height;
    w->fps = fps;
    w->pipe_fd = -1;
    w->log_fd = -1;
    w->path_size = strlen(path) + 1;
    w->path = (char *)marey_alloc(&w->allocator, w->path_size);
    if (!w->path) {
        writer_free(w);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    memcpy(w->path, path, w->path_size);
    /* GIF and MP4 go to one temporary file beside the target (MP4: ffmpeg writes it by
     * name; our stream on it stays empty and only closes). A PNG sequence writes each
     * frame atomically on its own. */
    if (format == MAREY_VIDEO_GIF || format == MAREY_VIDEO_MP4) {
        marey_result ro = mareyi_atomic_open(&w->out, path, &w->allocator, error);
        if (ro != MAREY_OK) {
            writer_free(w);
            return ro;
        }
    }
    marey_result r = MAREY_OK;
    if (format == MAREY_VIDEO_GIF) {
        int gerr = 0;
        w->hist = (uint32_t *)marey_alloc(&w->allocator, 32768 * sizeof *w->hist);
        w->bin_to_index = (uint8_t *)marey_alloc(&w->allocator, 32768);
        w->indices = (uint8_t *)marey_alloc(&w->allocator, (size_t)width * height);
        if (!w->hist || !w->bin_to_index || !w->indices) {
            writer_free(w);
            mareyi_error_where(error, path, "", 0, 0);
            return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        }
        /* giflib allocates its own state with malloc (it takes no memory functions). */
        w->gif = EGifOpen(w->out.file, gif_output, &gerr);
        if (!w->gif) {
            writer_free(w);
            mareyi_error_where(error, path, "", 0, 0);
            return mareyi_fail(error, gerr == E_GIF_ERR_NOT_ENOUGH_MEM ? MAREY_ERROR_OUT_OF_MEMORY
                                                                        : MAREY_ERROR_IO,
                               "cannot start the GIF file");
        }
        EGifSetGifVersion(w->gif, true);
        if (EGifPutScreenDesc(w->gif, (int)width, (int)height, 8, 0, NULL) == GIF_ERROR) r = MAREY_ERROR_IO;
        /* NETSCAPE2.0 application extension: loop forever. */
        static const GifByteType app[11] = {'N', 'E', 'T', 'S', 'C', 'A', 'P', 'E', '2', '.', '0'};
        static const GifByteType loop[3] = {1, 0, 0};
        if (r == MAREY_OK &&
            (EGifPutExtensionLeader(w->gif, APPLICATION_EXT_FUNC_CODE) == GIF_ERROR ||
             EGifPutExtensionBlock(w->gif, 11, app) == GIF_ERROR ||
             EGifPutExtensionBlock(w->gif, 3, loop) == GIF_ERROR ||
             EGifPutExtensionTrailer(w->gif) == GIF_ERROR))
            r = MAREY_ERROR_IO;
        if (r != MAREY_OK) {
            marey_video_abort(w);
            return io_fail(error, path, "cannot write the GIF header");
        }
    } else if (format == MAREY_VIDEO_MP4) {
        r = open_ffmpeg(w, error);
        if (r != MAREY_OK) {
            writer_free(w);
            return r;
        }
    }
    *out = w;
    return MAREY_OK;
}

marey_result marey_video_open(const char *path, marey_video_format format, uint32_t width,
                              uint32_t height, float fps, marey_video_writer **out,
                              marey_error *error)
{
    return marey_video_open_with(path, format, width, height, fps, NULL, out, error);
}

/* write() that reports a dead reader as an error instead of killing the process with
 * SIGPIPE (blocked for this thread during the write, and any pending one consumed). While
 * the pipe is full, ffmpeg's stderr is drained, so that neither side waits on the other. */
static bool write_all_nosigpipe(marey_video_writer *w, int fd, const uint8_t *data, size_t size)
{
    sigset_t block, old;
    sigemptyset(&block);
    sigaddset(&block, SIGPIPE);
    pthread_sigmask(SIG_BLOCK, &block, &old);
    bool ok = true;
    while (size) {
        if (w->log_fd >= 0) {
            struct pollfd p[2] = {{fd, POLLOUT, 0}, {w->log_fd, POLLIN, 0}};
            if (poll(p, 2, -1) < 0 && errno != EINTR) {
                ok = false;
                break;
            }
            if (p[1].revents) drain_ffmpeg_log(w, false);
            if (!(p[0].revents & (POLLOUT | POLLERR | POLLHUP))) continue;
        }
        ssize_t n = write(fd, data, size);
        if (n < 0) {
            if (errno == EINTR) continue;
            ok = false;
            break;
        }
        data += n;
        size -= (size_t)n;
    }
    if (!ok && errno == EPIPE) {
        struct timespec zero = {0, 0};
        sigtimedwait(&block, NULL, &zero);
    }
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    return ok;
}

/* "WHAT (the system's reason)" when the temporary file's write failed. */
static marey_result gif_fail(marey_video_writer *w, marey_error *error, const char *what)
{
    int err = errno;
    if (w->out.file && ferror(w->out.file) && err) {
        mareyi_fail(error, MAREY_ERROR_IO, "%s (%s)", what, strerror(err));
        mareyi_error_where(error, w->path, NULL, 0, 0);
        return MAREY_ERROR_IO;
    }
    return io_fail(error, w->path, what);
}

/* "WHAT: ffmpeg's first line" */
static marey_result ffmpeg_fail(marey_video_writer *w, marey_error *error, const char *what)
{
    size_t n = strcspn(w->log, "\r\n");
    mareyi_fail(error, MAREY_ERROR_IO, "%s%s%.*s", what, n ? ": " : "", (int)(n > 200 ? 200 : n),
                w->log);
    mareyi_error_where(error, w->path, NULL, 0, 0);
    return MAREY_ERROR_IO;
}

marey_result marey_video_add_frame(marey_video_writer *w, const uint8_t *rgba, marey_error *error)
{
    if (!w || !rgba) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "video: no frame");
    size_t pixels = (size_t)w->width * w->height;
    if (w->format == MAREY_VIDEO_PNG_SEQUENCE) {
        char name[4096];
        if (strchr(w->path, '%')) {
            /* The pattern comes from the user: only one integer conversion is allowed. */
            const char *p = strchr(w->path, '%');
            const char *q = p + 1;
            while (*q >= '0' && *q <= '9') q++;
            if (*q != 'd' || strchr(q, '%'))
                return io_fail(error, w->path, "a frame pattern needs exactly one %d (e.g. out/%04d.png)");
#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
#endif
            snprintf(name, sizeof name, w->path, (int)w->frames);
#if defined(__GNUC__)
#pragma GCC diagnostic pop
#endif
        } else if (w->frames == 0) {
            snprintf(name, sizeof name, "%s", w->path);
        } else {
            return io_fail(error, w->path, "a single .png holds one frame; use a %04d pattern");
        }
        marey_result r = marey_image_write_png_with(name, rgba, w->width, w->height, &w->options, error);
        if (r == MAREY_OK) w->frames++;
        return r;
    }
    if (w->format == MAREY_VIDEO_GIF) {
        GifColorType colors[256];
        median_cut(rgba, pixels, w->hist, w->bin_to_index, colors);
        for (size_t i = 0; i < pixels; i++)
            w->indices[i] =
                w->bin_to_index[BIN(rgba[i * 4] >> 3, rgba[i * 4 + 1] >> 3, rgba[i * 4 + 2] >> 3)];
        ColorMapObject *map = GifMakeMapObject(256, colors);
        if (!map) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        /* GIF delays are whole 1/100 s: accumulate the exact time so that the average
         * rate is right (30 fps alternates 3 and 4). */
        double next = w->gif_time_cs + 100.0 / (double)w->fps;
        int delay = (int)(floor(next + 0.5) - floor(w->gif_time_cs + 0.5));
        if (delay < 2) delay = 2; /* browsers treat 0 and 1 as 10 */
        w->gif_time_cs = next;
        GraphicsControlBlock gcb = {DISPOSE_DO_NOT, false, delay, NO_TRANSPARENT_COLOR};
        GifByteType ext[4];
        EGifGCBToExtension(&gcb, ext);
        bool ok = EGifPutExtension(w->gif, GRAPHICS_EXT_FUNC_CODE, 4, ext) != GIF_ERROR &&
                  EGifPutImageDesc(w->gif, 0, 0, (int)w->width, (int)w->height, false, map) !=
                      GIF_ERROR;
        for (uint32_t y = 0; ok && y < w->height; y++)
            ok = EGifPutLine(w->gif, w->indices + (size_t)y * w->width, (int)w->width) != GIF_ERROR;
        GifFreeMapObject(map);
        if (!ok) return gif_fail(w, error, "cannot write a GIF frame");
        w->frames++;
        return MAREY_OK;
    }
    if (w->format == MAREY_VIDEO_MP4) {
        if (!write_all_nosigpipe(w, w->pipe_fd, rgba, pixels * 4)) {
            drain_ffmpeg_log(w, false);
            return ffmpeg_fail(w, error, "ffmpeg stopped accepting frames");
        }
        w->frames++;
        return MAREY_OK;
    }
    return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "video: unknown format");
}

marey_result marey_video_close(marey_video_writer *w, marey_error *error)
{
    if (!w) return MAREY_OK;
    marey_result r = MAREY_OK;
    if (w->format == MAREY_VIDEO_GIF) {
        int gerr = 0;
        if (EGifCloseFile(w->gif, &gerr) == GIF_ERROR) r = MAREY_ERROR_IO;
        w->gif = NULL;
    } else if (w->format == MAREY_VIDEO_MP4) {
        close(w->pipe_fd);
        w->pipe_fd = -1;
        drain_ffmpeg_log(w, true);
        int status = 0;
        pid_t got;
        while ((got = waitpid(w->ffmpeg, &status, 0)) < 0 && errno == EINTR) {}
        mareyi_atomic_set_writer(&w->out, 0);
        /* No frames: said below. */
        const char *what = NULL;
        if (w->frames && (got < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0))
            what = "ffmpeg failed to encode the video";
        else if (w->frames && ffmpeg_log_failed(w->log))
            what = "ffmpeg could not finish the video";
        else if (w->frames && !mp4_complete(w->out.tmp_path))
            what = "ffmpeg wrote an incomplete MP4 file (is the disk full?)";
        if (what) {
            ffmpeg_fail(w, error, what);
            writer_free(w); /* removes the temporary file */
            return MAREY_ERROR_IO;
        }
    } else {
        writer_free(w);
        return MAREY_OK;
    }
    if (r == MAREY_OK && w->frames == 0) r = MAREY_ERROR_INVALID_ARGUMENT;
    if (r != MAREY_OK) {
        if (r == MAREY_ERROR_INVALID_ARGUMENT)
            mareyi_fail(error, r, "no frames were written");
        else
            gif_fail(w, error, "cannot finish the GIF file");
        mareyi_atomic_abort(&w->out);
    } else {
        r = mareyi_atomic_commit(&w->out, error);
    }
    writer_free(w);
    return r;
}

void marey_video_abort(marey_video_writer *w)
{
    if (!w) return;
    if (w->format == MAREY_VIDEO_GIF && w->gif) {
        int gerr = 0;
        EGifCloseFile(w->gif, &gerr);
    } else if (w->format == MAREY_VIDEO_MP4 && w->pipe_fd >= 0) {
        close(w->pipe_fd);
        drain_ffmpeg_log(w, true);
        int status;
        while (waitpid(w->ffmpeg, &status, 0) < 0 && errno == EINTR) {}
    }
    writer_free(w); /* removes the temporary file */
}
