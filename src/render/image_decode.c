/* Texture decoding: PNG through libpng, JPEG through libjpeg, WebP through libwebp (when
 * built with it: MAREY_HAVE_WEBP), into 8-bit RGBA.
 *
 * Both libraries report errors by longjmp. Each decoder keeps everything it changes after
 * setjmp (the library's state, the pixel buffer, the row pointers) in a context struct
 * that lives in the caller's frame, so nothing the error path reads is an automatic
 * variable of the function that called setjmp (C11 7.13.2.1: such variables, when changed
 * after setjmp, are indeterminate after the longjmp). The error path frees exactly what
 * the context says was allocated. */
#include "marey/image.h"
#include "png_internal.h"
#include "services.h"

#include <inttypes.h>
#include <limits.h>
#include <png.h>
#include <setjmp.h>
#include <stdio.h>
#include <string.h>
/* jpeglib.h needs stdio.h (FILE, size_t) first. */
#include <jerror.h>
#include <jpeglib.h>
#ifdef MAREY_HAVE_WEBP
#include <webp/decode.h>
#endif

/* A progressive JPEG may hold any number of scans, each a full pass over the coefficients:
 * a small file can ask for hours of work. Real encoders write at most a few dozen
 * (libjpeg's default progression has 10; mozjpeg's tuned ones under 70). */
#define JPEG_MAX_SCANS 500

typedef struct decode_limits {
    uint32_t max_width, max_height;
    uint64_t max_pixels;
} decode_limits;

static const char *format_name(marey_image_format f)
{
    return f == MAREY_IMAGE_FORMAT_PNG    ? "PNG"
           : f == MAREY_IMAGE_FORMAT_JPEG ? "JPEG"
           : f == MAREY_IMAGE_FORMAT_WEBP ? "WebP"
                                          : "image";
}

marey_image_format marey_image_sniff(const uint8_t *data, size_t size)
{
    static const uint8_t png_sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    if (!data) return MAREY_IMAGE_FORMAT_UNKNOWN;
    if (size >= 8 && !memcmp(data, png_sig, 8)) return MAREY_IMAGE_FORMAT_PNG;
    if (size >= 3 && data[0] == 0xff && data[1] == 0xd8 && data[2] == 0xff)
        return MAREY_IMAGE_FORMAT_JPEG;
    /* RIFF container (RFC 9649, section 2.5): "RIFF", the 32-bit size, "WEBP". */
    if (size >= 12 && !memcmp(data, "RIFF", 4) && !memcmp(data + 8, "WEBP", 4))
        return MAREY_IMAGE_FORMAT_WEBP;
    return MAREY_IMAGE_FORMAT_UNKNOWN;
}

/* The cap check, made from the header before any pixel memory exists. */
static marey_result check_size(marey_image_format f, uint64_t w, uint64_t h,
                               const decode_limits *lim, marey_error *error)
{
    if (w == 0 || h == 0)
        return mareyi_fail(error, MAREY_ERROR_PARSE, "corrupt %s: its header gives a size of "
                           "%" PRIu64 " x %" PRIu64 " pixels", format_name(f), w, h);
    if (w > lim->max_width || h > lim->max_height || w * h > lim->max_pixels)
        return mareyi_fail(error, MAREY_ERROR_LIMIT,
                           "%s too large: %" PRIu64 " x %" PRIu64 " pixels, %" PRIu64
                           " in all, over the cap of %" PRIu32 " x %" PRIu32 " and %" PRIu64
                           " pixels (max_width, max_height, max_pixels of the decode options)",
                           format_name(f), w, h, w * h, lim->max_width, lim->max_height,
                           lim->max_pixels);
    return MAREY_OK;
}

static uint32_t be32(const uint8_t *p)
{
    return ((uint32_t)p[0] << 24) | ((uint32_t)p[1] << 16) | ((uint32_t)p[2] << 8) | p[3];
}

/* ---- PNG -------------------------------------------------------------------------------- */

typedef struct png_dec {
    mareyi_png_memory mem; /* the allocator, and mem.oom: an allocation failed */
    mareyi_warn_sink *warn;
    const uint8_t *data;
    size_t size, pos;
    bool truncated; /* the read function ran out of bytes */
    char message[160];
    png_structp png;
    png_infop info;
    uint8_t *pixels;
    size_t pixels_size;
    png_bytep *rows;
    size_t rows_size;
    uint32_t width, height, channels;
} png_dec;

static void png_dec_error(png_structp png, png_const_charp msg)
{
    png_dec *d = (png_dec *)png_get_error_ptr(png);
    if (!d->truncated) snprintf(d->message, sizeof d->message, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}

static void png_dec_warning(png_structp png, png_const_charp msg)
{
    png_dec *d = (png_dec *)png_get_error_ptr(png);
    mareyi_warn(d->warn, MAREY_WARNING_GENERAL, NULL, 0, "libpng: %s", msg ? msg : "");
}

static void png_dec_read(png_structp png, png_bytep out, size_t n)
{
    png_dec *d = (png_dec *)png_get_io_ptr(png);
    if (n > d->size - d->pos) {
        d->truncated = true;
        png_error(png, "truncated");
    }
    memcpy(out, d->data + d->pos, n);
    d->pos += n;
}

/* Runs libpng on d->data. Everything it changes lives in *d. */
static int png_dec_run(png_dec *d, const decode_limits *lim)
{
    if (setjmp(png_jmpbuf(d->png))) return 1;
    png_set_read_fn(d->png, d, png_dec_read);
    /* libpng checks the IHDR against these too; check_size already did. */
    png_set_user_limits(d->png, lim->max_width, lim->max_height);
    png_read_info(d->png, d->info);
    png_uint_32 w = 0, h = 0;
    int depth = 0, type = 0;
    png_get_IHDR(d->png, d->info, &w, &h, &depth, &type, NULL, NULL, NULL);
    bool trns = png_get_valid(d->png, d->info, PNG_INFO_tRNS) != 0;
    switch (type) {
    case PNG_COLOR_TYPE_GRAY: d->channels = trns ? 2 : 1; break;
    case PNG_COLOR_TYPE_GRAY_ALPHA: d->channels = 2; break;
    case PNG_COLOR_TYPE_PALETTE: d->channels = trns ? 4 : 3; break;
    case PNG_COLOR_TYPE_RGB: d->channels = trns ? 4 : 3; break;
    default: d->channels = 4; break;
    }
    if (type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(d->png);
    if (type == PNG_COLOR_TYPE_GRAY && depth < 8) png_set_expand_gray_1_2_4_to_8(d->png);
    if (trns) png_set_tRNS_to_alpha(d->png);
    if (depth == 16) png_set_scale_16(d->png);
    if (type == PNG_COLOR_TYPE_GRAY || type == PNG_COLOR_TYPE_GRAY_ALPHA)
        png_set_gray_to_rgb(d->png);
    if (!(type & PNG_COLOR_MASK_ALPHA) && !trns) png_set_add_alpha(d->png, 0xff, PNG_FILLER_AFTER);
    png_set_interlace_handling(d->png);
    png_read_update_info(d->png, d->info);
    if (png_get_rowbytes(d->png, d->info) != (size_t)w * 4) png_error(d->png, "unexpected row size");
    d->width = w;
    d->height = h;
    d->pixels_size = (size_t)w * h * 4;
    d->pixels = (uint8_t *)marey_alloc(&d->mem.allocator, d->pixels_size);
    d->rows_size = (size_t)h * sizeof *d->rows;
    d->rows = d->pixels ? (png_bytep *)marey_alloc(&d->mem.allocator, d->rows_size) : NULL;
    if (!d->rows) {
        d->mem.oom = true;
        png_error(d->png, "out of memory");
    }
    for (png_uint_32 y = 0; y < h; y++) d->rows[y] = d->pixels + (size_t)y * w * 4;
    png_read_image(d->png, d->rows);
    /* The chunks after the image, to IEND: a file cut anywhere is refused. */
    png_read_end(d->png, NULL);
    return 0;
}

static marey_result decode_png(const uint8_t *data, size_t size, const decode_limits *lim,
                               const marey_allocator *allocator, mareyi_warn_sink *warn,
                               marey_decoded_image *out, marey_error *error)
{
    /* Signature, then the IHDR chunk: length 13, "IHDR", width, height. */
    if (size < 8 + 8 + 13 + 4)
        return mareyi_fail(error, MAREY_ERROR_PARSE,
                           "truncated PNG: %zu bytes, too few for its header", size);
    if (be32(data + 8) != 13 || memcmp(data + 12, "IHDR", 4) != 0)
        return mareyi_fail(error, MAREY_ERROR_PARSE,
                           "corrupt PNG: it does not start with an IHDR chunk");
    marey_result r = check_size(MAREY_IMAGE_FORMAT_PNG, be32(data + 16), be32(data + 20), lim, error);
    if (r) return r;

    png_dec d;
    memset(&d, 0, sizeof d);
    d.mem.allocator = *allocator;
    d.warn = warn;
    d.data = data;
    d.size = size;
    d.png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, &d, png_dec_error, png_dec_warning,
                                     &d.mem, mareyi_png_alloc, mareyi_png_free);
    if (d.png) d.info = png_create_info_struct(d.png);
    if (!d.info) d.mem.oom = true;
    int failed = d.info ? png_dec_run(&d, lim) : 1;
    if (d.png) png_destroy_read_struct(&d.png, d.info ? &d.info : NULL, NULL);
    marey_free(&d.mem.allocator, d.rows, d.rows_size);
    /* An allocation that failed fails the decode even where libpng carried on without it
     * (png_malloc_warn for an ancillary chunk): the caller asked for that memory. */
    if (failed || d.mem.oom) {
        marey_free(&d.mem.allocator, d.pixels, d.pixels_size);
        if (d.mem.oom)
            return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory decoding a PNG");
        if (d.truncated)
            return mareyi_fail(error, MAREY_ERROR_PARSE,
                               "truncated PNG: its %zu bytes end before the image does", size);
        return mareyi_fail(error, MAREY_ERROR_PARSE, "corrupt PNG: libpng: %s", d.message);
    }
    out->width = d.width;
    out->height = d.height;
    out->channels = d.channels;
    out->format = MAREY_IMAGE_FORMAT_PNG;
    out->pixels.data = d.pixels;
    out->pixels.size = d.pixels_size;
    out->pixels.capacity = d.pixels_size;
    out->pixels.allocator = *allocator;
    return MAREY_OK;
}

/* ---- JPEG ------------------------------------------------------------------------------- */

typedef struct jpeg_dec {
    struct jpeg_decompress_struct cinfo;
    struct jpeg_error_mgr jerr;
    struct jpeg_progress_mgr progress;
    jmp_buf jump;
    mareyi_warn_sink *warn;
    uint32_t warnings; /* passed on; the rest only counted by libjpeg */
    bool created, truncated, unsupported, too_many_scans;
    char message[JMSG_LENGTH_MAX];
    marey_allocator allocator;
    uint8_t *pixels;
    size_t pixels_size;
    uint32_t width, height, channels;
} jpeg_dec;

static jpeg_dec *jpeg_dec_of(j_common_ptr cinfo)
{
    return (jpeg_dec *)cinfo->client_data;
}

static void jpeg_dec_error_exit(j_common_ptr cinfo)
{
    jpeg_dec *d = jpeg_dec_of(cinfo);
    cinfo->err->format_message(cinfo, d->message);
    longjmp(d->jump, 1);
}

/* libjpeg's warnings. Running out of data (it would pad the image with grey) and losing
 * the entropy-coded stream are errors here: the image would be wrong. Others (extraneous
 * bytes between markers, a bad ICC profile) go to the warning callback. */
static void jpeg_dec_emit(j_common_ptr cinfo, int level)
{
    if (level >= 0) return; /* trace messages */
    jpeg_dec *d = jpeg_dec_of(cinfo);
    int code = cinfo->err->msg_code;
    if (code == JWRN_JPEG_EOF || code == JWRN_HIT_MARKER || code == JWRN_MUST_RESYNC ||
        code == JWRN_NOT_SEQUENTIAL) {
        d->truncated = code == JWRN_JPEG_EOF || code == JWRN_HIT_MARKER;
        cinfo->err->format_message(cinfo, d->message);
        longjmp(d->jump, 1);
    }
    /* A corrupt file can repeat a warning for every block: pass on the first few. */
    if (d->warnings++ < 8) {
        char msg[JMSG_LENGTH_MAX];
        cinfo->err->format_message(cinfo, msg);
        mareyi_warn(d->warn, MAREY_WARNING_GENERAL, NULL, 0, "libjpeg: %s", msg);
    }
}

static void jpeg_dec_progress(j_common_ptr cinfo)
{
    jpeg_dec *d = jpeg_dec_of(cinfo);
    if (d->cinfo.input_scan_number > JPEG_MAX_SCANS) {
        d->too_many_scans = true;
        snprintf(d->message, sizeof d->message, "more than %d scans", JPEG_MAX_SCANS);
        longjmp(d->jump, 1);
    }
}

static void cmyk_to_rgba(uint8_t *row, uint32_t width, bool inverted)
{
    for (uint32_t x = 0; x < width; x++, row += 4) {
        unsigned c = row[0], m = row[1], y = row[2], k = row[3];
        if (!inverted) {
            c = 255 - c;
            m = 255 - m;
            y = 255 - y;
            k = 255 - k;
        }
        /* Now 255 means no ink: R = (1 − C)(1 − K), rounded. */
        row[0] = (uint8_t)((c * k + 127) / 255);
        row[1] = (uint8_t)((m * k + 127) / 255);
        row[2] = (uint8_t)((y * k + 127) / 255);
        row[3] = 255;
    }
}

/* Runs libjpeg on the bytes. Everything it changes lives in *d. */
static int jpeg_dec_run(jpeg_dec *d, const uint8_t *data, size_t size, const decode_limits *lim,
                        marey_error *error, marey_result *size_result)
{
    if (setjmp(d->jump)) return 1;
    d->cinfo.err = jpeg_std_error(&d->jerr);
    d->jerr.error_exit = jpeg_dec_error_exit;
    d->jerr.emit_message = jpeg_dec_emit;
    d->cinfo.client_data = d;
    jpeg_create_decompress(&d->cinfo);
    d->created = true;
    d->progress.progress_monitor = jpeg_dec_progress;
    d->cinfo.progress = &d->progress;
    /* libjpeg's working memory (a progressive file keeps every coefficient: 2 bytes per
     * sample, up to 8 bytes a pixel) bounded to what an image within the caps needs. */
    uint64_t mem = lim->max_pixels * 8 + ((uint64_t)16 << 20);
    d->cinfo.mem->max_memory_to_use = mem > (uint64_t)LONG_MAX ? LONG_MAX : (long)mem;
    jpeg_mem_src(&d->cinfo, data, (unsigned long)size);
    jpeg_read_header(&d->cinfo, TRUE);
    *size_result = check_size(MAREY_IMAGE_FORMAT_JPEG, d->cinfo.image_width,
                              d->cinfo.image_height, lim, error);
    if (*size_result) return 1;
    bool cmyk = false;
    switch (d->cinfo.jpeg_color_space) {
    case JCS_GRAYSCALE: d->channels = 1; break;
    case JCS_YCbCr:
    case JCS_RGB: d->channels = 3; break;
    case JCS_CMYK:
    case JCS_YCCK:
        d->channels = 3;
        cmyk = true;
        break;
    default:
        d->unsupported = true;
        snprintf(d->message, sizeof d->message, "%d colour components in an unknown colour space",
                 d->cinfo.num_components);
        return 1;
    }
    d->cinfo.out_color_space = cmyk ? JCS_CMYK : JCS_EXT_RGBA;
    jpeg_start_decompress(&d->cinfo);
    if (d->cinfo.output_components != 4 || d->cinfo.output_width != d->cinfo.image_width ||
        d->cinfo.output_height != d->cinfo.image_height) {
        snprintf(d->message, sizeof d->message, "unexpected output layout");
        return 1;
    }
    d->width = d->cinfo.output_width;
    d->height = d->cinfo.output_height;
    d->pixels_size = (size_t)d->width * d->height * 4;
    d->pixels = (uint8_t *)marey_alloc(&d->allocator, d->pixels_size);
    if (!d->pixels) {
        snprintf(d->message, sizeof d->message, "out of memory");
        return 2;
    }
    while (d->cinfo.output_scanline < d->cinfo.output_height) {
        JSAMPROW row = d->pixels + (size_t)d->cinfo.output_scanline * d->width * 4;
        if (jpeg_read_scanlines(&d->cinfo, &row, 1) != 1) {
            d->truncated = true;
            snprintf(d->message, sizeof d->message, "no more scanlines");
            return 1;
        }
        if (cmyk) cmyk_to_rgba(row, d->width, d->cinfo.saw_Adobe_marker);
    }
    jpeg_finish_decompress(&d->cinfo);
    return 0;
}

static const char *jpeg_space_name(int space)
{
    switch (space) {
    case JCS_GRAYSCALE: return "greyscale";
    case JCS_RGB: return "RGB";
    case JCS_YCbCr: return "YCbCr";
    case JCS_CMYK: return "CMYK";
    case JCS_YCCK: return "YCCK";
    default: return "unknown";
    }
}

static marey_result decode_jpeg(const uint8_t *data, size_t size, const decode_limits *lim,
                                const marey_allocator *allocator, mareyi_warn_sink *warn,
                                marey_decoded_image *out, marey_error *error)
{
    if ((uint64_t)size > (uint64_t)ULONG_MAX)
        return mareyi_fail(error, MAREY_ERROR_LIMIT, "JPEG too large: %zu bytes", size);
    jpeg_dec *d = (jpeg_dec *)marey_alloc(allocator, sizeof *d);
    if (!d) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory decoding a JPEG");
    memset(d, 0, sizeof *d);
    d->allocator = *allocator;
    d->warn = warn;
    marey_result size_result = MAREY_OK;
    int failed = jpeg_dec_run(d, data, size, lim, error, &size_result);
    int space = d->created ? (int)d->cinfo.jpeg_color_space : JCS_UNKNOWN;
    if (d->created) jpeg_destroy_decompress(&d->cinfo);
    marey_result r = MAREY_OK;
    if (failed) {
        marey_free(allocator, d->pixels, d->pixels_size);
        if (size_result)
            r = size_result;
        else if (failed == 2)
            r = mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory decoding a JPEG");
        else if (d->unsupported)
            r = mareyi_fail(error, MAREY_ERROR_UNSUPPORTED, "unsupported JPEG (%s): %s",
                            jpeg_space_name(space), d->message);
        else if (d->truncated)
            r = mareyi_fail(error, MAREY_ERROR_PARSE,
                            "truncated JPEG: its %zu bytes end before the image does (libjpeg: %s)",
                            size, d->message);
        else if (d->jerr.msg_code == JERR_OUT_OF_MEMORY ||
                 d->jerr.msg_code == JERR_NO_BACKING_STORE)
            r = mareyi_fail(error, MAREY_ERROR_LIMIT,
                            "JPEG needs more working memory than its size allows (libjpeg: %s)",
                            d->message);
        else
            r = mareyi_fail(error, MAREY_ERROR_PARSE, "corrupt JPEG: %s%s",
                            d->too_many_scans ? "" : "libjpeg: ", d->message);
    } else {
        out->width = d->width;
        out->height = d->height;
        out->channels = d->channels;
        out->format = MAREY_IMAGE_FORMAT_JPEG;
        out->pixels.data = d->pixels;
        out->pixels.size = d->pixels_size;
        out->pixels.capacity = d->pixels_size;
        out->pixels.allocator = *allocator;
    }
    marey_free(allocator, d, sizeof *d);
    return r;
}

/* ---- WebP ------------------------------------------------------------------------------- */

#ifdef MAREY_HAVE_WEBP
static const char *webp_status_name(VP8StatusCode st)
{
    switch (st) {
    case VP8_STATUS_OUT_OF_MEMORY: return "out of memory";
    case VP8_STATUS_INVALID_PARAM: return "invalid parameter";
    case VP8_STATUS_BITSTREAM_ERROR: return "bitstream error";
    case VP8_STATUS_UNSUPPORTED_FEATURE: return "unsupported feature";
    case VP8_STATUS_SUSPENDED: return "suspended";
    case VP8_STATUS_USER_ABORT: return "aborted";
    case VP8_STATUS_NOT_ENOUGH_DATA: return "not enough data";
    default: return "error";
    }
}

/* libwebp's advanced API: the header's features first (size, alpha, animation), the caps
 * checked, then a decode straight into our RGBA buffer (external memory: libwebp
 * allocates only its own working state, through malloc). */
static marey_result decode_webp(const uint8_t *data, size_t size, const decode_limits *lim,
                                const marey_allocator *allocator, marey_decoded_image *out,
                                marey_error *error)
{
    WebPDecoderConfig config;
    if (!WebPInitDecoderConfig(&config))
        return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED, "libwebp's version does not match its header");
    VP8StatusCode st = WebPGetFeatures(data, size, &config.input);
    if (st == VP8_STATUS_NOT_ENOUGH_DATA)
        return mareyi_fail(error, MAREY_ERROR_PARSE,
                           "truncated WebP: %zu bytes, too few for its header", size);
    if (st != VP8_STATUS_OK)
        return mareyi_fail(error, MAREY_ERROR_PARSE, "corrupt WebP header: libwebp: %s",
                           webp_status_name(st));
    if (config.input.has_animation)
        return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                           "unsupported WebP: an animation (glTF textures are still images)");
    marey_result r = check_size(MAREY_IMAGE_FORMAT_WEBP, (uint64_t)(uint32_t)config.input.width,
                                (uint64_t)(uint32_t)config.input.height, lim, error);
    if (r) return r;
    uint32_t w = (uint32_t)config.input.width, h = (uint32_t)config.input.height;
    size_t bytes = (size_t)w * h * 4;
    uint8_t *pixels = (uint8_t *)marey_alloc(allocator, bytes);
    if (!pixels) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory decoding a WebP");
    config.output.colorspace = MODE_RGBA;
    config.output.is_external_memory = 1;
    config.output.u.RGBA.rgba = pixels;
    config.output.u.RGBA.stride = (int)w * 4;
    config.output.u.RGBA.size = bytes;
    st = WebPDecode(data, size, &config);
    WebPFreeDecBuffer(&config.output);
    if (st != VP8_STATUS_OK) {
        marey_free(allocator, pixels, bytes);
        if (st == VP8_STATUS_OUT_OF_MEMORY)
            return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory in libwebp");
        if (st == VP8_STATUS_NOT_ENOUGH_DATA)
            return mareyi_fail(error, MAREY_ERROR_PARSE,
                               "truncated WebP: its %zu bytes end before the image does", size);
        return mareyi_fail(error, MAREY_ERROR_PARSE, "corrupt WebP: libwebp: %s",
                           webp_status_name(st));
    }
    out->width = w;
    out->height = h;
    out->channels = config.input.has_alpha ? 4 : 3;
    out->format = MAREY_IMAGE_FORMAT_WEBP;
    out->pixels.data = pixels;
    out->pixels.size = bytes;
    out->pixels.capacity = bytes;
    out->pixels.allocator = *allocator;
    return MAREY_OK;
}
#endif

/* ---- the API ---------------------------------------------------------------------------- */

marey_result marey_image_decode(const uint8_t *data, size_t size, const char *mime_type,
                                const marey_image_decode_options *options,
                                marey_decoded_image *out, marey_error *error)
{
    if (out) memset(out, 0, sizeof *out);
    MAREYI_CHECK_OPTIONS(options, error);
    if (!data || !size || !out)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "image decode: no data or no output");
    marey_image_decode_options o = {0};
    if (options) o = *options;
    if (o.warning_count) *o.warning_count = 0;
    decode_limits lim = {o.max_width ? o.max_width : MAREY_IMAGE_DEFAULT_MAX_SIDE,
                         o.max_height ? o.max_height : MAREY_IMAGE_DEFAULT_MAX_SIDE,
                         o.max_pixels ? o.max_pixels : MAREY_IMAGE_DEFAULT_MAX_PIXELS};
    mareyi_warn_sink warn = {o.warning, o.warning_user, 0};
    marey_result r;
    switch (marey_image_sniff(data, size)) {
    case MAREY_IMAGE_FORMAT_PNG:
        r = decode_png(data, size, &lim, &o.allocator, &warn, out, error);
        break;
    case MAREY_IMAGE_FORMAT_JPEG:
        r = decode_jpeg(data, size, &lim, &o.allocator, &warn, out, error);
        break;
    case MAREY_IMAGE_FORMAT_WEBP:
#ifdef MAREY_HAVE_WEBP
        r = decode_webp(data, size, &lim, &o.allocator, out, error);
#else
        r = mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                        "unsupported image (WebP): this build has no WebP decoder (libwebp)");
#endif
        break;
    default:
        if (mime_type && *mime_type)
            r = mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                            "unsupported image (%s): the bytes are neither PNG nor JPEG nor WebP",
                            mime_type);
        else
            r = mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                            "unsupported image: the bytes are neither PNG nor JPEG nor WebP");
        break;
    }
    if (o.warning_count) *o.warning_count = warn.count;
    return r;
}

marey_result marey_asset_image_decode(const marey_asset *asset, uint32_t image,
                                      const marey_image_decode_options *options,
                                      marey_decoded_image *out, marey_error *error)
{
    if (out) memset(out, 0, sizeof *out);
    if (!asset || !out)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "image decode: no asset or no output");
    if (image >= asset->image_count)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "image %" PRIu32 " is out of range (the asset has %" PRIu32 ")", image,
                           asset->image_count);
    const marey_image *im = &asset->images[image];
    char label[200];
    int n = snprintf(label, sizeof label, "image %" PRIu32, image);
    if (im->name && n >= 0 && (size_t)n < sizeof label)
        n += snprintf(label + n, sizeof label - (size_t)n, " \"%s\"", im->name);
    if (im->uri && n >= 0 && (size_t)n < sizeof label)
        snprintf(label + n, sizeof label - (size_t)n, " (%s)", im->uri);
    if (!im->data || !im->size)
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "%s: its bytes could not be read", label);
    marey_error inner;
    memset(&inner, 0, sizeof inner);
    marey_result r = marey_image_decode(im->data, im->size, im->mime_type, options, out, &inner);
    if (r) return mareyi_fail(error, r, "%s: %s", label, inner.message);
    return MAREY_OK;
}

void marey_decoded_image_free(marey_decoded_image *image)
{
    if (!image) return;
    marey_buffer_free(&image->pixels);
    memset(image, 0, sizeof *image);
}
