/* Texture decoding (marey_image_decode): every PNG colour type and bit depth, interlaced
 * PNG, JPEG (baseline, progressive, greyscale, CMYK), made here with libpng and libjpeg
 * from known pixels; truncated, corrupt and oversized files; allocation failures; the
 * textures of the Khronos CesiumMan (JPEG) and Fox (PNG). */
#include "test_common.h"

#include "alloc_sweep.h"
#include "marey/gltf.h"
#include "marey/image.h"

#include "json.h"
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
/* jpeglib.h needs stdio.h first. */
#include <jpeglib.h>

/* ---- encoders: known pixels to bytes ---------------------------------------------------- */

typedef struct bytes {
    uint8_t *data;
    size_t size, cap;
} bytes;

static void bytes_put(bytes *b, const void *p, size_t n)
{
    if (b->size + n > b->cap) {
        b->cap = (b->size + n) * 2;
        b->data = realloc(b->data, b->cap);
        assert_non_null(b->data);
    }
    memcpy(b->data + b->size, p, n);
    b->size += n;
}

static void png_put(png_structp png, png_bytep p, size_t n)
{
    bytes_put((bytes *)png_get_io_ptr(png), p, n);
}

static void png_flush_none(png_structp png)
{
    (void)png;
}

/* A PNG of `samples` (rows of width × channels samples of `depth` bits, packed as PNG
 * stores them: 16-bit big-endian, sub-byte MSB first). palette/trns may be NULL. */
typedef struct png_spec {
    uint32_t w, h;
    int depth, type, interlace;
    const uint8_t *samples; /* h rows of rowbytes */
    const png_color *palette;
    int palette_count;
    const uint8_t *trns; /* palette alpha, trns_count entries */
    int trns_count;
    const png_color_16 *trns_color; /* grey or RGB colour key */
} png_spec;

static size_t png_rowbytes(const png_spec *s)
{
    int ch = s->type == PNG_COLOR_TYPE_GRAY ? 1 : s->type == PNG_COLOR_TYPE_GRAY_ALPHA ? 2
           : s->type == PNG_COLOR_TYPE_RGB ? 3 : s->type == PNG_COLOR_TYPE_RGB_ALPHA ? 4 : 1;
    return ((size_t)s->w * (size_t)ch * (size_t)s->depth + 7) / 8;
}

static bytes encode_png(const png_spec *s)
{
    bytes b = {0};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    assert_false(setjmp(png_jmpbuf(png)));
    png_set_write_fn(png, &b, png_put, png_flush_none);
    png_set_IHDR(png, info, s->w, s->h, s->depth, s->type, s->interlace, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    if (s->palette) png_set_PLTE(png, info, s->palette, s->palette_count);
    if (s->trns || s->trns_color)
        png_set_tRNS(png, info, s->trns, s->trns_count, s->trns_color);
    png_write_info(png, info);
    size_t rb = png_rowbytes(s);
    int passes = png_set_interlace_handling(png);
    for (int p = 0; p < passes; p++)
        for (uint32_t y = 0; y < s->h; y++) png_write_row(png, s->samples + y * rb);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return b;
}

typedef struct jpeg_spec {
    uint32_t w, h;
    int components;
    J_COLOR_SPACE space;
    const uint8_t *samples; /* h rows of w × components */
    bool progressive;
    int quality;
} jpeg_spec;

static bytes encode_jpeg(const jpeg_spec *s)
{
    struct jpeg_compress_struct c;
    struct jpeg_error_mgr jerr;
    c.err = jpeg_std_error(&jerr);
    jpeg_create_compress(&c);
    unsigned char *out = NULL;
    unsigned long size = 0;
    jpeg_mem_dest(&c, &out, &size);
    c.image_width = s->w;
    c.image_height = s->h;
    c.input_components = s->components;
    c.in_color_space = s->space;
    jpeg_set_defaults(&c);
    jpeg_set_quality(&c, s->quality, TRUE);
    if (s->progressive) jpeg_simple_progression(&c);
    jpeg_start_compress(&c, TRUE);
    while (c.next_scanline < c.image_height) {
        JSAMPROW row = (JSAMPROW)(s->samples + (size_t)c.next_scanline * s->w * (size_t)s->components);
        jpeg_write_scanlines(&c, &row, 1);
    }
    jpeg_finish_compress(&c);
    jpeg_destroy_compress(&c);
    bytes b = {0};
    bytes_put(&b, out, size);
    free(out);
    return b;
}

/* ---- helpers ---------------------------------------------------------------------------- */

static void decode_ok(const bytes *b, marey_decoded_image *img)
{
    marey_error e = {0};
    marey_result r = marey_image_decode(b->data, b->size, NULL, NULL, img, &e);
    if (r != MAREY_OK) fail_msg("decode failed: %s", e.message);
    assert_int_equal(img->pixels.size, (size_t)img->width * img->height * 4);
}

static const uint8_t *px(const marey_decoded_image *img, uint32_t x, uint32_t y)
{
    return (const uint8_t *)img->pixels.data + ((size_t)y * img->width + x) * 4;
}

static void assert_px(const marey_decoded_image *img, uint32_t x, uint32_t y, int r, int g, int b,
                      int a)
{
    const uint8_t *p = px(img, x, y);
    if (p[0] != r || p[1] != g || p[2] != b || p[3] != a)
        fail_msg("pixel (%u, %u) is (%d %d %d %d), expected (%d %d %d %d)", x, y, p[0], p[1], p[2],
                 p[3], r, g, b, a);
}

/* ---- PNG colour types -------------------------------------------------------------------- */

static void test_png_rgba_and_rgb(void **state)
{
    (void)state;
    enum { W = 5, H = 3 }; /* odd sizes catch stride mistakes */
    uint8_t rgba[W * H * 4], rgb[W * H * 3];
    for (int i = 0; i < W * H; i++) {
        for (int c = 0; c < 4; c++) rgba[i * 4 + c] = (uint8_t)(i * 17 + c * 60);
        for (int c = 0; c < 3; c++) rgb[i * 3 + c] = (uint8_t)(i * 13 + c * 70);
    }
    png_spec s = {W, H, 8, PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_NONE, rgba, NULL, 0, NULL, 0, NULL};
    bytes b = encode_png(&s);
    marey_decoded_image img;
    decode_ok(&b, &img);
    assert_int_equal(img.format, MAREY_IMAGE_FORMAT_PNG);
    assert_int_equal(img.width, W);
    assert_int_equal(img.height, H);
    assert_int_equal(img.channels, 4);
    assert_memory_equal(img.pixels.data, rgba, sizeof rgba);
    marey_decoded_image_free(&img);
    assert_null(img.pixels.data);
    free(b.data);

    s.type = PNG_COLOR_TYPE_RGB;
    s.samples = rgb;
    b = encode_png(&s);
    decode_ok(&b, &img);
    assert_int_equal(img.channels, 3);
    for (int i = 0; i < W * H; i++)
        assert_px(&img, (uint32_t)(i % W), (uint32_t)(i / W), rgb[i * 3], rgb[i * 3 + 1],
                  rgb[i * 3 + 2], 255);
    marey_decoded_image_free(&img);
    free(b.data);

    /* An RGB colour key (tRNS): that colour, and only it, becomes transparent. */
    png_color_16 key = {0, rgb[3], rgb[4], rgb[5], 0};
    s.trns_color = &key;
    b = encode_png(&s);
    decode_ok(&b, &img);
    assert_int_equal(img.channels, 4);
    assert_px(&img, 0, 0, rgb[0], rgb[1], rgb[2], 255);
    assert_px(&img, 1, 0, rgb[3], rgb[4], rgb[5], 0);
    marey_decoded_image_free(&img);
    free(b.data);
}

static void test_png_grey(void **state)
{
    (void)state;
    enum { W = 9, H = 2 };
    /* 8-bit grey */
    uint8_t g8[W * H];
    for (int i = 0; i < W * H; i++) g8[i] = (uint8_t)(i * 15);
    png_spec s = {W, H, 8, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, g8, NULL, 0, NULL, 0, NULL};
    bytes b = encode_png(&s);
    marey_decoded_image img;
    decode_ok(&b, &img);
    assert_int_equal(img.channels, 1);
    for (int i = 0; i < W * H; i++) assert_px(&img, (uint32_t)(i % W), (uint32_t)(i / W), g8[i], g8[i], g8[i], 255);
    marey_decoded_image_free(&img);
    free(b.data);

    /* grey with a colour key */
    png_color_16 key = {0, 0, 0, 0, 30};
    s.trns_color = &key;
    b = encode_png(&s);
    decode_ok(&b, &img);
    assert_int_equal(img.channels, 2);
    assert_px(&img, 1, 0, 15, 15, 15, 255);
    assert_px(&img, 2, 0, 30, 30, 30, 0);
    marey_decoded_image_free(&img);
    free(b.data);
    s.trns_color = NULL;

    /* 1-bit grey: bits MSB first; 1 expands to 255. Rows are 2 bytes (9 bits). */
    uint8_t g1[H * 2] = {0xA5, 0x80, 0x0F, 0x00};
    s.depth = 1;
    s.samples = g1;
    b = encode_png(&s);
    decode_ok(&b, &img);
    for (uint32_t y = 0; y < H; y++)
        for (uint32_t x = 0; x < W; x++) {
            int bit = (g1[y * 2 + x / 8] >> (7 - x % 8)) & 1;
            assert_px(&img, x, y, bit * 255, bit * 255, bit * 255, 255);
        }
    marey_decoded_image_free(&img);
    free(b.data);

    /* 4-bit grey: v expands to v × 17 (the PNG spec's bit replication). */
    uint8_t g4[H * 5];
    for (int i = 0; i < H * 5; i++) g4[i] = (uint8_t)((i * 3) << 4 | (i * 3 + 1));
    s.depth = 4;
    s.samples = g4;
    b = encode_png(&s);
    decode_ok(&b, &img);
    for (uint32_t y = 0; y < H; y++)
        for (uint32_t x = 0; x < W; x++) {
            int v = (g4[y * 5 + x / 2] >> (x % 2 ? 0 : 4)) & 15;
            assert_px(&img, x, y, v * 17, v * 17, v * 17, 255);
        }
    marey_decoded_image_free(&img);
    free(b.data);

    /* 16-bit grey + alpha, big-endian: scaled to 8 bits by round(v × 255 / 65535). */
    uint8_t ga16[W * H * 4];
    uint16_t vals[W * H * 2];
    for (int i = 0; i < W * H * 2; i++) {
        vals[i] = (uint16_t)(i * 3001 + 7);
        ga16[i * 2] = (uint8_t)(vals[i] >> 8);
        ga16[i * 2 + 1] = (uint8_t)(vals[i] & 255);
    }
    s.depth = 16;
    s.type = PNG_COLOR_TYPE_GRAY_ALPHA;
    s.samples = ga16;
    b = encode_png(&s);
    decode_ok(&b, &img);
    assert_int_equal(img.channels, 2);
    for (int i = 0; i < W * H; i++) {
        int gv = (int)((vals[i * 2] * 255u + 32767u) / 65535u);
        int av = (int)((vals[i * 2 + 1] * 255u + 32767u) / 65535u);
        assert_px(&img, (uint32_t)(i % W), (uint32_t)(i / W), gv, gv, gv, av);
    }
    marey_decoded_image_free(&img);
    free(b.data);
}

static void test_png_palette(void **state)
{
    (void)state;
    enum { W = 7, H = 3 };
    png_color pal[4] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {10, 20, 30}};
    uint8_t alpha[3] = {0, 128, 255}; /* entry 3 has none: opaque */
    uint8_t idx[W * H];
    for (int i = 0; i < W * H; i++) idx[i] = (uint8_t)(i % 4);
    png_spec s = {W, H, 8, PNG_COLOR_TYPE_PALETTE, PNG_INTERLACE_NONE, idx, pal, 4, NULL, 0, NULL};
    bytes b = encode_png(&s);
    marey_decoded_image img;
    decode_ok(&b, &img);
    assert_int_equal(img.channels, 3);
    for (int i = 0; i < W * H; i++) {
        const png_color *c = &pal[idx[i]];
        assert_px(&img, (uint32_t)(i % W), (uint32_t)(i / W), c->red, c->green, c->blue, 255);
    }
    marey_decoded_image_free(&img);
    free(b.data);

    s.trns = alpha;
    s.trns_count = 3;
    b = encode_png(&s);
    decode_ok(&b, &img);
    assert_int_equal(img.channels, 4);
    for (int i = 0; i < W * H; i++) {
        const png_color *c = &pal[idx[i]];
        assert_px(&img, (uint32_t)(i % W), (uint32_t)(i / W), c->red, c->green, c->blue,
                  idx[i] < 3 ? alpha[idx[i]] : 255);
    }
    marey_decoded_image_free(&img);
    free(b.data);

    /* 2-bit palette indices */
    uint8_t idx2[H * 2];
    for (int i = 0; i < H * 2; i++) idx2[i] = (uint8_t)(0x1B + i * 0x40); /* 0,1,2,3 cycling */
    s.depth = 2;
    s.samples = idx2;
    s.trns = NULL;
    s.trns_count = 0;
    b = encode_png(&s);
    decode_ok(&b, &img);
    for (uint32_t y = 0; y < H; y++)
        for (uint32_t x = 0; x < W; x++) {
            int k = (idx2[y * 2 + x / 4] >> (6 - 2 * (x % 4))) & 3;
            assert_px(&img, x, y, pal[k].red, pal[k].green, pal[k].blue, 255);
        }
    marey_decoded_image_free(&img);
    free(b.data);
}

static void test_png_interlaced_16bit(void **state)
{
    (void)state;
    enum { W = 13, H = 11 }; /* Adam7 with partial blocks */
    uint8_t s16[W * H * 8];
    uint16_t v[W * H * 4];
    for (int i = 0; i < W * H * 4; i++) {
        v[i] = (uint16_t)(i * 977 + 11);
        s16[i * 2] = (uint8_t)(v[i] >> 8);
        s16[i * 2 + 1] = (uint8_t)(v[i] & 255);
    }
    png_spec s = {W, H, 16, PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_ADAM7, s16, NULL, 0, NULL, 0, NULL};
    bytes b = encode_png(&s);
    marey_decoded_image img;
    decode_ok(&b, &img);
    for (int i = 0; i < W * H; i++) {
        int c[4];
        for (int k = 0; k < 4; k++) c[k] = (int)((v[i * 4 + k] * 255u + 32767u) / 65535u);
        assert_px(&img, (uint32_t)(i % W), (uint32_t)(i / W), c[0], c[1], c[2], c[3]);
    }
    marey_decoded_image_free(&img);
    free(b.data);
}

/* ---- JPEG ------------------------------------------------------------------------------- */

/* Largest channel difference between the decoded image and the source samples. */
static int jpeg_max_error(const marey_decoded_image *img, const uint8_t *src, int comps)
{
    int worst = 0;
    for (uint32_t i = 0; i < img->width * img->height; i++) {
        const uint8_t *p = (const uint8_t *)img->pixels.data + i * 4;
        for (int c = 0; c < 3; c++) {
            int want = src[i * (uint32_t)comps + (comps == 1 ? 0 : (uint32_t)c)];
            int d = abs((int)p[c] - want);
            if (d > worst) worst = d;
        }
        assert_int_equal(p[3], 255);
    }
    return worst;
}

static void test_jpeg(void **state)
{
    (void)state;
    enum { W = 40, H = 24 };
    /* Smooth gradients: at quality 95 JPEG's error on them is a few levels. The bound of
     * 8 allows for chroma subsampling (2×2 in libjpeg's defaults) on the colour ramps and
     * for rounding in the colour conversion; a wrong channel order, a stride or an
     * upsampling mistake gives errors of tens to hundreds. */
    uint8_t rgb[W * H * 3], grey[W * H];
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            uint8_t *p = rgb + (y * W + x) * 3;
            p[0] = (uint8_t)(40 + x * 4);
            p[1] = (uint8_t)(200 - y * 5);
            p[2] = (uint8_t)(100 + x + y);
            grey[y * W + x] = (uint8_t)(20 + x * 3 + y * 2);
        }
    for (int progressive = 0; progressive < 2; progressive++) {
        jpeg_spec s = {W, H, 3, JCS_RGB, rgb, progressive != 0, 95};
        bytes b = encode_jpeg(&s);
        marey_decoded_image img;
        decode_ok(&b, &img);
        assert_int_equal(img.format, MAREY_IMAGE_FORMAT_JPEG);
        assert_int_equal(img.width, W);
        assert_int_equal(img.height, H);
        assert_int_equal(img.channels, 3);
        int err = jpeg_max_error(&img, rgb, 3);
        if (err > 8) fail_msg("JPEG (progressive %d) is off by %d levels", progressive, err);
        marey_decoded_image_free(&img);
        free(b.data);
    }
    jpeg_spec s = {W, H, 1, JCS_GRAYSCALE, grey, false, 95};
    bytes b = encode_jpeg(&s);
    marey_decoded_image img;
    decode_ok(&b, &img);
    assert_int_equal(img.channels, 1);
    /* greyscale has no chroma: 4 levels cover quantisation at quality 95 */
    assert_true(jpeg_max_error(&img, grey, 1) <= 4);
    marey_decoded_image_free(&img);
    free(b.data);
}

/* A CMYK JPEG as Adobe writes them (libjpeg adds the Adobe APP14 marker to CMYK files):
 * inverted samples, 255 = no ink. Orange (R 255, G 128, B 0) is C 0, M 0.5, Y 1, K 0,
 * stored inverted as 255, 128, 0, 255. */
static void test_jpeg_cmyk(void **state)
{
    (void)state;
    enum { W = 16, H = 16 };
    uint8_t cmyk[W * H * 4];
    for (int i = 0; i < W * H; i++) {
        cmyk[i * 4] = 255;
        cmyk[i * 4 + 1] = 128;
        cmyk[i * 4 + 2] = 0;
        cmyk[i * 4 + 3] = 255;
    }
    jpeg_spec s = {W, H, 4, JCS_CMYK, cmyk, false, 95};
    bytes b = encode_jpeg(&s);
    marey_decoded_image img;
    decode_ok(&b, &img);
    /* a flat colour survives JPEG but for the DC quantisation: 3 levels */
    const uint8_t *p = px(&img, 7, 9);
    assert_true(abs(p[0] - 255) <= 3);
    assert_true(abs(p[1] - 128) <= 3);
    assert_true(abs(p[2] - 0) <= 3);
    assert_int_equal(p[3], 255);
    marey_decoded_image_free(&img);
    free(b.data);
}

/* ---- bad input ---------------------------------------------------------------------------- */

static bytes small_png(void)
{
    enum { W = 6, H = 5 };
    static uint8_t rgba[W * H * 4];
    for (int i = 0; i < W * H * 4; i++) rgba[i] = (uint8_t)(i * 7);
    png_spec s = {W, H, 8, PNG_COLOR_TYPE_RGB_ALPHA, PNG_INTERLACE_NONE, rgba, NULL, 0, NULL, 0, NULL};
    return encode_png(&s);
}

static bytes small_jpeg(bool progressive)
{
    enum { W = 16, H = 16 };
    static uint8_t rgb[W * H * 3];
    for (int i = 0; i < W * H * 3; i++) rgb[i] = (uint8_t)(i * 5);
    jpeg_spec s = {W, H, 3, JCS_RGB, rgb, progressive, 90};
    return encode_jpeg(&s);
}

/* Decodes with a counting allocator; checks that nothing is left allocated and that a
 * failure leaves the output empty. Returns the result and the error in *e. */
static marey_result decode_counted(const uint8_t *data, size_t size, const marey_image_decode_options *base,
                                   marey_error *e, size_t *peak)
{
    marey_test_counting_allocator c;
    marey_test_counting_init(&c, 0);
    marey_image_decode_options o = {0};
    if (base) o = *base;
    o.allocator = c.allocator;
    marey_decoded_image img;
    memset(e, 0, sizeof *e);
    marey_result r = marey_image_decode(data, size, NULL, &o, &img, e);
    if (r != MAREY_OK) {
        assert_null(img.pixels.data);
        assert_int_equal(img.width, 0);
    }
    marey_decoded_image_free(&img);
    assert_int_equal(c.outstanding_bytes, 0);
    assert_int_equal(c.outstanding_blocks, 0);
    assert_int_equal(c.size_mismatches, 0);
    if (peak) *peak = c.peak_bytes;
    return r;
}

/* Every proper prefix of a PNG and of a JPEG is refused, as truncated where the format
 * signature survives, without a leak. */
static void test_truncated(void **state)
{
    (void)state;
    bytes files[3] = {small_png(), small_jpeg(false), small_jpeg(true)};
    for (int f = 0; f < 3; f++) {
        const bytes *b = &files[f];
        for (size_t n = 1; n < b->size; n++) {
            marey_error e;
            marey_result r = decode_counted(b->data, n, NULL, &e, NULL);
            if (r == MAREY_OK) fail_msg("file %d cut to %zu of %zu bytes decoded", f, n, b->size);
            if (n >= 8) {
                if (r != MAREY_ERROR_PARSE)
                    fail_msg("file %d cut to %zu bytes: %s (%s)", f, n, marey_result_string(r), e.message);
                if (!strstr(e.message, "truncated") && !strstr(e.message, "corrupt"))
                    fail_msg("file %d cut to %zu bytes: the message says neither truncated nor "
                             "corrupt: %s", f, n, e.message);
            }
        }
        free(files[f].data);
    }
    /* the cut inside the image data names the truncation */
    bytes b = small_png();
    marey_error e;
    assert_int_equal(decode_counted(b.data, b.size - 20, NULL, &e, NULL), MAREY_ERROR_PARSE);
    assert_non_null(strstr(e.message, "truncated PNG"));
    free(b.data);
    b = small_jpeg(false);
    assert_int_equal(decode_counted(b.data, b.size / 2, NULL, &e, NULL), MAREY_ERROR_PARSE);
    assert_non_null(strstr(e.message, "truncated JPEG"));
    free(b.data);
}

/* Byte patches all over both files: never a crash, leak or UB (the sanitizer build runs
 * this too); a PNG patch outside the signature is always caught by a CRC. */
static void test_corrupt(void **state)
{
    (void)state;
    bytes files[2] = {small_png(), small_jpeg(true)};
    for (int f = 0; f < 2; f++) {
        bytes *b = &files[f];
        uint8_t *copy = malloc(b->size);
        for (size_t i = 0; i < b->size; i++)
            for (int k = 0; k < 3; k++) {
                static const uint8_t patch[3] = {0x00, 0xff, 0x5a};
                memcpy(copy, b->data, b->size);
                if (copy[i] == patch[k]) continue;
                copy[i] = patch[k];
                marey_error e;
                marey_result r = decode_counted(copy, b->size, NULL, &e, NULL);
                if (f == 0 && i >= 8 && r == MAREY_OK)
                    fail_msg("PNG patched at byte %zu decoded", i);
                assert_true(r == MAREY_OK || r == MAREY_ERROR_PARSE || r == MAREY_ERROR_LIMIT ||
                            r == MAREY_ERROR_UNSUPPORTED);
            }
        free(copy);
        free(b->data);
    }
    /* a PNG whose image data is damaged says corrupt, with libpng's reason */
    bytes b = small_png();
    b.data[b.size - 12 - 10] ^= 0x55; /* inside IDAT (IEND is the last 12 bytes) */
    marey_error e;
    assert_int_equal(decode_counted(b.data, b.size, NULL, &e, NULL), MAREY_ERROR_PARSE);
    assert_non_null(strstr(e.message, "corrupt PNG: libpng:"));
    free(b.data);
}

static void put_be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

/* The PNG chunk CRC (ISO 3309, as the PNG specification's annex D gives it). */
static uint32_t crc32_png(const uint8_t *p, size_t n)
{
    uint32_t c = 0xffffffffu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = (c >> 1) ^ (0xedb88320u & (0u - (c & 1u)));
    }
    return c ^ 0xffffffffu;
}

/* A PNG that claims w × h RGBA pixels: a valid IHDR (with its CRC), an IDAT of a few
 * bytes and IEND. */
static size_t bomb_png(uint8_t *out, uint32_t w, uint32_t h)
{
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    size_t n = 0;
    memcpy(out, sig, 8);
    n = 8;
    uint8_t ihdr[17] = {'I', 'H', 'D', 'R'};
    put_be32(ihdr + 4, w);
    put_be32(ihdr + 8, h);
    ihdr[12] = 8;
    ihdr[13] = 6;
    put_be32(out + n, 13);
    memcpy(out + n + 4, ihdr, 17);
    put_be32(out + n + 21, crc32_png(ihdr, 17));
    n += 25;
    uint8_t idat[4 + 8] = {'I', 'D', 'A', 'T', 0x78, 0x9c, 0x63, 0x60, 0x00, 0x00, 0x00, 0x02};
    put_be32(out + n, 8);
    memcpy(out + n + 4, idat, 12);
    put_be32(out + n + 16, crc32_png(idat, 12));
    n += 20;
    uint8_t iend[4] = {'I', 'E', 'N', 'D'};
    put_be32(out + n, 0);
    memcpy(out + n + 4, iend, 4);
    put_be32(out + n + 8, crc32_png(iend, 4));
    return n + 12;
}

static void test_bomb(void **state)
{
    (void)state;
    uint8_t png[128];
    size_t n = bomb_png(png, 100000, 100000);
    marey_error e;
    size_t peak = 0;
    assert_int_equal(decode_counted(png, n, NULL, &e, &peak), MAREY_ERROR_LIMIT);
    assert_non_null(strstr(e.message, "PNG too large: 100000 x 100000 pixels"));
    assert_non_null(strstr(e.message, "16384 x 16384"));
    /* refused from the header: nothing was allocated at all */
    assert_int_equal(peak, 0);

    /* within the side cap, over the pixel cap (16000² > 2^27) */
    n = bomb_png(png, 16000, 16000);
    assert_int_equal(decode_counted(png, n, NULL, &e, &peak), MAREY_ERROR_LIMIT);
    assert_int_equal(peak, 0);

    /* the caps come from the options */
    marey_image_decode_options o = {.max_width = 64, .max_height = 64, .max_pixels = 1000};
    bytes b = small_png(); /* 6 × 5 */
    assert_int_equal(decode_counted(b.data, b.size, &o, &e, NULL), MAREY_OK);
    o.max_width = 5;
    assert_int_equal(decode_counted(b.data, b.size, &o, &e, NULL), MAREY_ERROR_LIMIT);
    assert_non_null(strstr(e.message, "6 x 5"));
    o.max_width = 64;
    o.max_pixels = 29;
    assert_int_equal(decode_counted(b.data, b.size, &o, &e, NULL), MAREY_ERROR_LIMIT);
    free(b.data);

    /* a JPEG whose frame header claims 60000 × 60000: refused before libjpeg allocates
     * its buffers or marey the pixels */
    b = small_jpeg(false);
    size_t sof = 0;
    for (size_t i = 2; i + 9 < b.size; i++)
        if (b.data[i] == 0xff && b.data[i + 1] == 0xc0) {
            sof = i;
            break;
        }
    assert_true(sof > 0);
    b.data[sof + 5] = 0xea; /* height, then width: 0xEA60 = 60000 */
    b.data[sof + 6] = 0x60;
    b.data[sof + 7] = 0xea;
    b.data[sof + 8] = 0x60;
    assert_int_equal(decode_counted(b.data, b.size, NULL, &e, &peak), MAREY_ERROR_LIMIT);
    assert_non_null(strstr(e.message, "JPEG too large: 60000 x 60000 pixels"));
    /* only the decoder's state (a few KiB), no pixels */
    assert_true(peak < 16384);
    free(b.data);
}

static void test_unsupported_and_arguments(void **state)
{
    (void)state;
    static const uint8_t gif[] = "GIF89a\x01\x00\x01\x00\x00\x00\x00;";
    marey_decoded_image img;
    marey_error e = {0};
    assert_int_equal(marey_image_decode(gif, sizeof gif - 1, "image/gif", NULL, &img, &e),
                     MAREY_ERROR_UNSUPPORTED);
    assert_non_null(strstr(e.message, "image/gif"));
    assert_null(img.pixels.data);
    assert_int_equal(marey_image_decode(gif, sizeof gif - 1, NULL, NULL, &img, &e),
                     MAREY_ERROR_UNSUPPORTED);
    assert_non_null(strstr(e.message, "neither PNG nor JPEG"));
    assert_int_equal(marey_image_decode(NULL, 10, NULL, NULL, &img, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_image_decode(gif, 0, NULL, NULL, &img, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_image_decode(gif, 4, NULL, NULL, NULL, &e), MAREY_ERROR_INVALID_ARGUMENT);
    marey_image_decode_options dirty;
    memset(&dirty, 0, sizeof dirty);
    dirty._end_zero = 1;
    bytes b = small_png();
    assert_int_equal(marey_image_decode(b.data, b.size, NULL, &dirty, &img, &e), MAREY_ERROR_INVALID_ARGUMENT);
    /* the sniffed format wins over a wrong mime type */
    assert_int_equal(marey_image_decode(b.data, b.size, "image/jpeg", NULL, &img, &e), MAREY_OK);
    assert_int_equal(img.format, MAREY_IMAGE_FORMAT_PNG);
    marey_decoded_image_free(&img);
    marey_decoded_image_free(NULL);
    assert_int_equal(marey_image_sniff(b.data, b.size), MAREY_IMAGE_FORMAT_PNG);
    assert_int_equal(marey_image_sniff(b.data, 7), MAREY_IMAGE_FORMAT_UNKNOWN);
    free(b.data);
}

/* Allocation failures anywhere (libpng's state, the pixels, the row pointers, the JPEG
 * decoder's context) give OUT_OF_MEMORY and leave nothing allocated. */
static const bytes *sweep_input;

static marey_result sweep_decode(void *user, const marey_allocator *al, marey_error *err)
{
    (void)user;
    marey_image_decode_options o = {.allocator = *al};
    marey_decoded_image img;
    marey_result r = marey_image_decode(sweep_input->data, sweep_input->size, NULL, &o, &img, err);
    marey_decoded_image_free(&img);
    return r;
}

static void test_allocation_failures(void **state)
{
    (void)state;
    bytes b = small_png();
    sweep_input = &b;
    assert_true(marey_test_alloc_sweep("PNG decode", sweep_decode, NULL, NULL) > 2);
    free(b.data);
    b = small_jpeg(true);
    sweep_input = &b;
    assert_true(marey_test_alloc_sweep("JPEG decode", sweep_decode, NULL, NULL) >= 2);
    free(b.data);
}

/* ---- the Khronos samples ------------------------------------------------------------------ */

/* The bytes of images[0] of a GLB, read here from its JSON and binary chunks (glTF 2.0
 * §4.4), independently of marey's loader. */
static bytes glb_image0(const char *path, char *mime, size_t mime_size)
{
    bytes out = {0};
    uint8_t *glb = (uint8_t *)marey_test_read_file(path, NULL);
    assert_non_null(glb);
    uint32_t json_len;
    memcpy(&json_len, glb + 12, 4);
    mareyi_json *j = NULL;
    if (mareyi_json_parse((const char *)glb + 20, json_len, NULL, &j, NULL) != MAREY_OK) j = NULL;
    assert_non_null(j);
    const uint8_t *bin = glb + 20 + json_len + 8;
    mareyi_json *im = mareyi_json_at(mareyi_json_get(j, "images"), 0);
    snprintf(mime, mime_size, "%s", mareyi_json_string_value(mareyi_json_get(im, "mimeType")));
    int bvi = (int)mareyi_json_number_value(mareyi_json_get(im, "bufferView"));
    mareyi_json *bv = mareyi_json_at(mareyi_json_get(j, "bufferViews"), bvi);
    mareyi_json *off = mareyi_json_get(bv, "byteOffset");
    size_t o = off ? (size_t)mareyi_json_number_value(off) : 0;
    size_t len = (size_t)mareyi_json_number_value(mareyi_json_get(bv, "byteLength"));
    bytes_put(&out, bin + o, len);
    mareyi_json_free(j);
    free(glb);
    return out;
}

/* Reference values from an independent decoder (FFmpeg's PNG and JPEG decoders, run once
 * on the same bytes): the size, the mean of each channel over all pixels, and a few
 * pixels. PNG is lossless, so Fox's must match exactly (means to the rounding of the
 * printed figures); JPEG decoders differ by their IDCT's rounding, ±3 levels per pixel
 * and a hundredth of a level in the means over a million pixels (0.05 allowed). */
typedef struct sample_ref {
    const char *file, *mime;
    marey_image_format format;
    double mean[3];
    uint32_t px[2][2];
    int px_rgb[2][3];
    int tol;
} sample_ref;

static void check_sample(const marey_decoded_image *img, const sample_ref *ref)
{
    assert_int_equal(img->format, ref->format);
    assert_int_equal(img->width, 1024);
    assert_int_equal(img->height, 1024);
    double sum[3] = {0, 0, 0};
    const uint8_t *p = (const uint8_t *)img->pixels.data;
    for (size_t i = 0; i < (size_t)1024 * 1024; i++)
        for (int c = 0; c < 3; c++) sum[c] += p[i * 4 + c];
    for (int c = 0; c < 3; c++) assert_near(sum[c] / (1024.0 * 1024.0), ref->mean[c], ref->tol ? 0.05 : 0.001);
    for (int k = 0; k < 2; k++) {
        const uint8_t *q = px(img, ref->px[k][0], ref->px[k][1]);
        for (int c = 0; c < 3; c++) assert_true(abs(q[c] - ref->px_rgb[k][c]) <= ref->tol);
        assert_int_equal(q[3], 255);
    }
}

static void test_khronos_samples(void **state)
{
    (void)state;
    static const sample_ref refs[2] = {
        {"models/CesiumMan/CesiumMan.glb", "image/jpeg", MAREY_IMAGE_FORMAT_JPEG,
         {221.53421, 233.74337, 231.15412}, {{300, 200}, {512, 512}}, {{91, 135, 38}, {255, 255, 255}}, 3},
        {"models/Fox/Fox.glb", "image/png", MAREY_IMAGE_FORMAT_PNG,
         {142.20708, 108.09003, 56.39349}, {{512, 512}, {0, 0}}, {{219, 135, 41}, {67, 63, 30}}, 0},
    };
    for (int i = 0; i < 2; i++) {
        const char *path;
        MAREY_REQUIRE_SHARED(refs[i].file, path);
        char full[4200];
        snprintf(full, sizeof full, "%s", path);
        char mime[64];
        bytes b = glb_image0(full, mime, sizeof mime);
        assert_string_equal(mime, refs[i].mime);
        marey_decoded_image img;
        decode_ok(&b, &img);
        check_sample(&img, &refs[i]);

        /* the loader's bytes decode to the same pixels */
        marey_asset *a = NULL;
        marey_error e = {0};
        assert_int_equal(marey_gltf_load_file(full, NULL, &a, &e), MAREY_OK);
        if (a->image_count > 0) {
            marey_decoded_image img2;
            assert_int_equal(marey_asset_image_decode(a, 0, NULL, &img2, &e), MAREY_OK);
            assert_memory_equal(img2.pixels.data, img.pixels.data, img.pixels.size);
            marey_decoded_image_free(&img2);
            assert_int_equal(marey_asset_image_decode(a, a->image_count, NULL, &img2, &e),
                             MAREY_ERROR_INVALID_ARGUMENT);
            assert_non_null(strstr(e.message, "out of range"));
        }
        marey_asset_free(a);
        marey_decoded_image_free(&img);
        free(b.data);
    }
}

/* marey_asset_image_decode names the image in its errors. */
static void test_asset_image_errors(void **state)
{
    (void)state;
    bytes good = small_png();
    marey_image images[3] = {
        {"skin", "textures/skin.png", "image/png", good.data, good.size},
        {NULL, "missing.png", "image/png", NULL, 0},
        {"half", NULL, "image/png", good.data, good.size / 2},
    };
    marey_asset a;
    memset(&a, 0, sizeof a);
    a.image_count = 3;
    a.images = images;
    marey_decoded_image img;
    marey_error e = {0};
    assert_int_equal(marey_asset_image_decode(&a, 0, NULL, &img, &e), MAREY_OK);
    assert_int_equal(img.width, 6);
    marey_decoded_image_free(&img);
    assert_int_equal(marey_asset_image_decode(&a, 1, NULL, &img, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "image 1 (missing.png): its bytes could not be read"));
    assert_int_equal(marey_asset_image_decode(&a, 2, NULL, &img, &e), MAREY_ERROR_PARSE);
    assert_non_null(strstr(e.message, "image 2 \"half\": truncated PNG"));
    assert_int_equal(marey_asset_image_decode(&a, 3, NULL, &img, &e), MAREY_ERROR_INVALID_ARGUMENT);
    free(good.data);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_png_rgba_and_rgb),
        cmocka_unit_test(test_png_grey),
        cmocka_unit_test(test_png_palette),
        cmocka_unit_test(test_png_interlaced_16bit),
        cmocka_unit_test(test_jpeg),
        cmocka_unit_test(test_jpeg_cmyk),
        cmocka_unit_test(test_truncated),
        cmocka_unit_test(test_corrupt),
        cmocka_unit_test(test_bomb),
        cmocka_unit_test(test_unsupported_and_arguments),
        cmocka_unit_test(test_allocation_failures),
        cmocka_unit_test(test_khronos_samples),
        cmocka_unit_test(test_asset_image_errors),
    };
    return marey_test_run(tests, NULL, NULL);
}
