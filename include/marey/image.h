/* marey/image.h — decoding textures (PNG, JPEG, WebP) and writing rendered frames: PNG,
 * animated GIF, MP4 (through ffmpeg).
 *
 * Pixels are 8-bit RGBA, rows top to bottom. Every writer produces its file atomically:
 * it writes a temporary file beside the target and renames it when complete, so a
 * failure never leaves a half-written output.
 */
#ifndef MAREY_IMAGE_H
#define MAREY_IMAGE_H

#include "marey/asset.h"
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

/* ---- decoding textures ------------------------------------------------------------------
 * marey_image_decode turns the encoded bytes of a PNG (libpng), a JPEG (libjpeg) or a WebP
 * (libwebp, when marey was built with it) into 8-bit RGBA, rows top to bottom. The format
 * is sniffed from the bytes' signature; the mime type, when given, only names the format
 * in the error for bytes that are none of them.
 *   PNG: every colour type and bit depth: grey, grey + alpha, palette (with tRNS), RGB
 *        (with tRNS: the matching colour gets alpha 0), RGBA; 16-bit channels are scaled to
 *        8 bits; Adam7 interlacing. Gamma and colour chunks are ignored (values are kept as
 *        stored, which glTF expects: sRGB for colour textures, linear for data).
 *   JPEG: baseline and progressive, greyscale, YCbCr/RGB, and CMYK/YCCK (converted to RGB,
 *        Adobe's inverted CMYK recognised by its APP14 marker); alpha is 255.
 *   WebP: lossy (VP8, with or without an ALPH chunk) and lossless (VP8L) still images; an
 *        animation is MAREY_ERROR_UNSUPPORTED. Without libwebp every WebP is UNSUPPORTED.
 * The size is checked against the caps from the header, before any pixel memory is
 * allocated, so an image bomb (a small file claiming 100000 × 100000) fails at once with
 * MAREY_ERROR_LIMIT. Truncated or corrupt data fails with MAREY_ERROR_PARSE, and bytes of
 * another format with MAREY_ERROR_UNSUPPORTED; never a crash. Thread-safe: no global
 * state. */
typedef enum marey_image_format {
    MAREY_IMAGE_FORMAT_UNKNOWN = 0,
    MAREY_IMAGE_FORMAT_PNG,
    MAREY_IMAGE_FORMAT_JPEG,
    MAREY_IMAGE_FORMAT_WEBP
} marey_image_format;

/* The default caps. 16384 per side is the largest texture OpenGL ES 3 drivers commonly
 * accept (glTF assets stay at 8192 or below); 2^27 pixels (16384 × 8192, 512 MiB of
 * RGBA) still admits a 16K × 8K sky panorama and any 8K square texture, and keeps one
 * image's allocation far below the memory of the machines marey runs on. */
#define MAREY_IMAGE_DEFAULT_MAX_SIDE 16384u
#define MAREY_IMAGE_DEFAULT_MAX_PIXELS ((uint64_t)1 << 27)

/* Options of the decoder. Zero-initialise; every field is optional. */
typedef struct marey_image_decode_options {
    MAREY_OPTIONS_BEGIN
    /* The pixels and libpng's memory; zero: malloc. libjpeg's working memory comes from
     * its own memory manager (malloc), bounded by max_pixels as well; libwebp's (its
     * decoder state, not the pixels) from malloc. */
    marey_allocator allocator;
    /* Caps on width, height (each) and width × height; zero: the defaults above. */
    uint32_t max_width, max_height;
    uint64_t max_pixels;
    /* Warnings from libpng and libjpeg (a bad ancillary chunk, extraneous bytes): passed
     * to `warning` as they happen and counted in *warning_count when it is not NULL. */
    marey_warning_fn warning;
    void *warning_user;
    uint32_t *warning_count;
    MAREY_OPTIONS_END
} marey_image_decode_options;

/* A decoded image. Release it with marey_decoded_image_free. */
typedef struct marey_decoded_image {
    uint32_t width, height;
    marey_image_format format; /* what the bytes were */
    uint32_t channels;         /* channels the file stores (1 grey, 2 grey + alpha, 3, 4;
                                  a palette counts 3, or 4 with tRNS): 2 and 4 have alpha */
    marey_buffer pixels;       /* width × height × 4 bytes of RGBA, rows top to bottom */
} marey_decoded_image;

/* The format the bytes' signature shows (PNG: 89 50 4E 47 0D 0A 1A 0A; JPEG: FF D8 FF;
 * WebP: "RIFF", 4 size bytes, "WEBP"), or MAREY_IMAGE_FORMAT_UNKNOWN. */
MAREY_API marey_image_format marey_image_sniff(const uint8_t *data, size_t size);

/* Decodes `size` bytes at `data` into *out (zeroed first; empty on failure). mime_type
 * and options may be NULL. Errors: MAREY_ERROR_INVALID_ARGUMENT (no data or no output),
 * MAREY_ERROR_UNSUPPORTED (not PNG, JPEG or WebP), MAREY_ERROR_LIMIT (larger than the
 * caps: the message gives both sizes), MAREY_ERROR_PARSE (truncated or corrupt: the
 * message says which, with libpng's or libjpeg's reason), MAREY_ERROR_OUT_OF_MEMORY. */
MAREY_API marey_result marey_image_decode(const uint8_t *data, size_t size, const char *mime_type,
                                          const marey_image_decode_options *options,
                                          marey_decoded_image *out, marey_error *error);

/* Decodes asset->images[image]. On failure the error's message starts with the image it
 * was ("image 2 \"skin\" (textures/skin.png): ..."); an image whose bytes could not be
 * read gives MAREY_ERROR_INVALID_DATA, an index out of range
 * MAREY_ERROR_INVALID_ARGUMENT. */
MAREY_API marey_result marey_asset_image_decode(const marey_asset *asset, uint32_t image,
                                                const marey_image_decode_options *options,
                                                marey_decoded_image *out, marey_error *error);

/* Releases the pixels and zeroes *image. NULL and a zeroed image are accepted. */
MAREY_API void marey_decoded_image_free(marey_decoded_image *image);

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
