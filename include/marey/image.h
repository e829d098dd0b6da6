/* marey/image.h — writing rendered frames: PNG, animated GIF, MP4 (through ffmpeg).
 *
 * Pixels are 8-bit RGBA, rows top to bottom. Every writer produces its file atomically:
 * it writes a temporary file beside the target and renames it when complete, so a
 * failure never leaves a half-written output.
 */
#ifndef MAREY_IMAGE_H
#define MAREY_IMAGE_H

#include "marey/core.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Options of the writers. Zero-initialise; every field is optional. */
typedef struct marey_image_write_options {
    MAREY_OPTIONS_BEGIN
    /* libpng's memory, the temporary file name and the GIF writer's buffers; zero:
     * malloc. giflib's own state and libpng's simplified reader take no memory functions
     * and use malloc. */
    marey_allocator allocator;
    /* Warnings (libpng's, see marey/core.h): passed to `warning` as they happen, and
     * their number stored in *warning_count when it is not NULL (PNG writes only). */
    marey_warning_fn warning;
    void *warning_user;
    uint32_t *warning_count;
    MAREY_OPTIONS_END
} marey_image_write_options;

/* Writes an 8-bit RGBA PNG atomically. options may be NULL (marey_image_write_png). */
MAREY_API marey_result marey_image_write_png_with(const char *path, const uint8_t *rgba,
                                                  uint32_t width, uint32_t height,
                                                  const marey_image_write_options *options,
                                                  marey_error *error);
MAREY_API marey_result marey_image_write_png(const char *path, const uint8_t *rgba, uint32_t width,
                                             uint32_t height, marey_error *error);
/* Reads an 8-bit RGBA PNG (any PNG colour type is converted) into *out_rgba
 * (width * height * 4 bytes, allocated with `allocator`, NULL: malloc): release it with
 * marey_buffer_free(out_rgba). On failure *out_rgba is empty. */
MAREY_API marey_result marey_image_read_png(const char *path, const marey_allocator *allocator,
                                            marey_buffer *out_rgba, uint32_t *width,
                                            uint32_t *height, marey_error *error);

/* Comparison of two images of the same size, for golden-image tests. */
typedef struct marey_image_diff {
    double mean_abs;        /* mean |a − b| over all RGB channels, in 0..255 */
    double psnr_db;         /* peak signal-to-noise ratio (inf for identical images) */
    uint32_t max_abs;       /* largest channel difference */
    double fraction_over;   /* fraction of pixels whose largest channel difference > threshold */
} marey_image_diff;
MAREY_API marey_image_diff marey_image_compare(const uint8_t *a, const uint8_t *b, uint32_t width,
                                               uint32_t height, uint32_t threshold);

/* ---- animation writers ---------------------------------------------------------------- */
typedef enum marey_video_format {
    MAREY_VIDEO_AUTO = 0, /* from the file name: .gif, .mp4, .png, or a %d pattern */
    MAREY_VIDEO_GIF,      /* animated GIF, one median-cut palette per frame, looping */
    MAREY_VIDEO_MP4,      /* H.264 through the `ffmpeg` program */
    MAREY_VIDEO_PNG_SEQUENCE /* path is a printf pattern such as out/%04d.png */
} marey_video_format;

typedef struct marey_video_writer marey_video_writer;

/* True when the `ffmpeg` program can be run (MP4 output needs it). */
MAREY_API bool marey_video_ffmpeg_available(void);
MAREY_API marey_video_format marey_video_format_from_path(const char *path);
/* Opens a writer. MP4 without ffmpeg fails with MAREY_ERROR_UNSUPPORTED and a message
 * saying so, so that callers can fall back to GIF. */
MAREY_API marey_result marey_video_open(const char *path, marey_video_format format, uint32_t width,
                                        uint32_t height, float fps, marey_video_writer **out,
                                        marey_error *error);
/* The same with options (NULL: defaults); the writer and its buffers come from
 * options->allocator, and PNG sequence frames are written with the same options. */
MAREY_API marey_result marey_video_open_with(const char *path, marey_video_format format,
                                             uint32_t width, uint32_t height, float fps,
                                             const marey_image_write_options *options,
                                             marey_video_writer **out, marey_error *error);
MAREY_API marey_result marey_video_add_frame(marey_video_writer *writer, const uint8_t *rgba,
                                             marey_error *error);
/* Finishes the file (renames it into place). Always releases the writer. */
MAREY_API marey_result marey_video_close(marey_video_writer *writer, marey_error *error);
/* Drops a partly written file and releases the writer. */
MAREY_API void marey_video_abort(marey_video_writer *writer);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_IMAGE_H */
