/* WebP texture decoding (marey_image_decode through libwebp): lossless and lossy files
 * made here with libwebp's encoder from known pixels; the signature; every truncation,
 * bit flips, a header claiming a size over the caps (refused before any pixel memory),
 * the caller's caps and allocation failures; the glTF loader's choice of the WebP image
 * for EXT_texture_webp, and of the fallback for KHR_texture_basisu. */
#include "test_common.h"

#include "marey/gltf.h"
#include "marey/image.h"

#include <stdlib.h>
#include <string.h>

#ifdef MAREY_HAVE_WEBP
#include <webp/encode.h>

#define W 19
#define H 13

/* A smooth gradient (lossy WebP keeps it close) with alpha varying across it. */
static void pixels(uint8_t *rgba, bool alpha)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            uint8_t *p = rgba + 4 * (y * W + x);
            p[0] = (uint8_t)(x * 255 / (W - 1));
            p[1] = (uint8_t)(y * 255 / (H - 1));
            p[2] = (uint8_t)(128 + 60 * (x - y) / (W + H));
            p[3] = alpha ? (uint8_t)(255 - 10 * x) : 255;
        }
}

typedef struct file {
    uint8_t *data;
    size_t size;
} file;

static file lossless(void)
{
    uint8_t rgba[W * H * 4];
    pixels(rgba, true);
    file f;
    f.size = WebPEncodeLosslessRGBA(rgba, W, H, W * 4, &f.data);
    assert_true(f.size > 12);
    return f;
}

static file lossy(void)
{
    uint8_t rgba[W * H * 4];
    pixels(rgba, false);
    file f;
    f.size = WebPEncodeRGBA(rgba, W, H, W * 4, 90.0f, &f.data);
    assert_true(f.size > 12);
    return f;
}

/* An allocator that counts its bytes and can fail from the n-th call on. */
typedef struct counting {
    size_t live, peak, calls, fail_at; /* fail_at 0: never */
} counting;
static void *c_alloc(void *user, size_t size)
{
    counting *c = (counting *)user;
    if (c->fail_at && ++c->calls >= c->fail_at) return NULL;
    c->live += size;
    if (c->live > c->peak) c->peak = c->live;
    return malloc(size);
}
static void *c_realloc(void *user, void *p, size_t old_size, size_t new_size)
{
    counting *c = (counting *)user;
    c->live += new_size - old_size;
    return realloc(p, new_size);
}
static void c_free(void *user, void *p, size_t size)
{
    counting *c = (counting *)user;
    if (p) c->live -= size;
    free(p);
}

static marey_result decode(const file *f, size_t size, marey_image_decode_options *o,
                           counting *c, marey_decoded_image *img, marey_error *e)
{
    marey_image_decode_options local = {0};
    if (!o) o = &local;
    if (c) o->allocator = (marey_allocator){c_alloc, c_realloc, c_free, c};
    return marey_image_decode(f->data, size, "image/webp", o, img, e);
}

static void test_lossless(void **state)
{
    (void)state;
    file f = lossless();
    assert_int_equal(marey_image_sniff(f.data, f.size), MAREY_IMAGE_FORMAT_WEBP);
    marey_decoded_image img;
    marey_error e = {0};
    counting c = {0};
    assert_int_equal(decode(&f, f.size, NULL, &c, &img, &e), MAREY_OK);
    assert_int_equal(img.format, MAREY_IMAGE_FORMAT_WEBP);
    assert_int_equal(img.width, W);
    assert_int_equal(img.height, H);
    assert_int_equal(img.channels, 4);
    uint8_t want[W * H * 4];
    pixels(want, true);
    assert_memory_equal(img.pixels.data, want, sizeof want);
    /* the pixels came from the caller's allocator, and only they */
    assert_int_equal(c.live, sizeof want);
    marey_decoded_image_free(&img);
    assert_int_equal(c.live, 0);
    WebPFree(f.data);
}

/* Lossy VP8 at quality 90 on a smooth 19 × 13 gradient: 4:2:0 chroma and the DCT move
 * channels by a few levels; a mean error under 3 of 255 and a largest under 40 (at the
 * subsampled chroma's edges) hold with room for libwebp's versions. Alpha is opaque. */
static void test_lossy(void **state)
{
    (void)state;
    file f = lossy();
    marey_decoded_image img;
    marey_error e = {0};
    assert_int_equal(decode(&f, f.size, NULL, NULL, &img, &e), MAREY_OK);
    assert_int_equal(img.channels, 3);
    uint8_t want[W * H * 4];
    pixels(want, false);
    double sum = 0;
    int max = 0;
    for (int i = 0; i < W * H * 4; i++) {
        const uint8_t *px = (const uint8_t *)img.pixels.data;
        int d = abs((int)px[i] - want[i]);
        if (i % 4 == 3) assert_int_equal(px[i], 255);
        sum += d;
        if (d > max) max = d;
    }
    assert_true(sum / (W * H * 3) < 3.0);
    assert_true(max < 40);
    marey_decoded_image_free(&img);
    WebPFree(f.data);
}

/* Every prefix fails as truncated or corrupt (MAREY_ERROR_PARSE), never decodes. */
static void test_truncated(void **state)
{
    (void)state;
    file files[2] = {lossless(), lossy()};
    for (int k = 0; k < 2; k++) {
        for (size_t n = 12; n < files[k].size; n++) {
            uint8_t *cut = (uint8_t *)malloc(n);
            assert_non_null(cut);
            memcpy(cut, files[k].data, n);
            file c = {cut, n};
            marey_decoded_image img;
            marey_error e = {0};
            marey_result r = decode(&c, n, NULL, NULL, &img, &e);
            if (r != MAREY_ERROR_PARSE)
                fail_msg("file %d cut to %zu of %zu bytes: %s (%s)", k, n, files[k].size,
                         marey_result_string(r), e.message);
            if (!strstr(e.message, "truncated WebP") && !strstr(e.message, "corrupt WebP"))
                fail_msg("file %d cut to %zu bytes: %s", k, n, e.message);
            assert_null(img.pixels.data);
            free(cut);
        }
        WebPFree(files[k].data);
    }
}

/* Bit flips everywhere: a decoded image or MAREY_ERROR_PARSE / LIMIT / UNSUPPORTED, no
 * crash, leak or read out of bounds (the sanitizer build runs this too). */
static void test_corrupt(void **state)
{
    (void)state;
    file files[2] = {lossless(), lossy()};
    for (int k = 0; k < 2; k++) {
        uint8_t *copy = (uint8_t *)malloc(files[k].size);
        assert_non_null(copy);
        for (size_t i = 12; i < files[k].size; i++)
            for (int bit = 0; bit < 8; bit += 3) {
                memcpy(copy, files[k].data, files[k].size);
                copy[i] ^= (uint8_t)(1u << bit);
                file c = {copy, files[k].size};
                marey_decoded_image img;
                marey_error e = {0};
                marey_result r = decode(&c, c.size, NULL, NULL, &img, &e);
                assert_true(r == MAREY_OK || r == MAREY_ERROR_PARSE || r == MAREY_ERROR_LIMIT ||
                            r == MAREY_ERROR_UNSUPPORTED);
                if (r == MAREY_OK) {
                    assert_int_equal(img.pixels.size, (size_t)img.width * img.height * 4);
                    marey_decoded_image_free(&img);
                }
            }
        free(copy);
        WebPFree(files[k].data);
    }
    /* RIFF but not WebP inside is not sniffed as WebP */
    static const uint8_t wav[16] = "RIFF\x08\0\0\0WAVEfmt ";
    marey_decoded_image img;
    marey_error e = {0};
    assert_int_equal(marey_image_sniff(wav, sizeof wav), MAREY_IMAGE_FORMAT_UNKNOWN);
    assert_int_equal(marey_image_decode(wav, sizeof wav, NULL, NULL, &img, &e),
                     MAREY_ERROR_UNSUPPORTED);
}

/* A lossless header claiming 16384 × 16384 (2^28 pixels, over the 2^27 cap): refused from
 * the header with nothing allocated; the caps of the options likewise. */
static void test_caps(void **state)
{
    (void)state;
    file f = lossless();
    /* "RIFF" size "WEBP" "VP8L" size, the signature 0x2F at 20, then 14 bits of width - 1,
     * 14 of height - 1 (WebP lossless bitstream spec, section 3). */
    assert_memory_equal(f.data + 12, "VP8L", 4);
    assert_int_equal(f.data[20], 0x2f);
    uint32_t bits = (uint32_t)f.data[21] | ((uint32_t)f.data[22] << 8) |
                    ((uint32_t)f.data[23] << 16) | ((uint32_t)f.data[24] << 24);
    assert_int_equal((bits & 0x3fff) + 1, W);
    uint32_t big = (bits & ~0x0fffffffu) | 16383u | (16383u << 14);
    for (int k = 0; k < 4; k++) f.data[21 + k] = (uint8_t)(big >> (8 * k));
    marey_decoded_image img;
    marey_error e = {0};
    counting c = {0};
    assert_int_equal(decode(&f, f.size, NULL, &c, &img, &e), MAREY_ERROR_LIMIT);
    assert_non_null(strstr(e.message, "WebP too large: 16384 x 16384 pixels"));
    assert_int_equal(c.peak, 0);
    WebPFree(f.data);

    f = lossless();
    marey_image_decode_options o = {.max_width = 18};
    assert_int_equal(decode(&f, f.size, &o, NULL, &img, &e), MAREY_ERROR_LIMIT);
    assert_non_null(strstr(e.message, "19 x 13"));
    o = (marey_image_decode_options){.max_pixels = W * H - 1};
    assert_int_equal(decode(&f, f.size, &o, NULL, &img, &e), MAREY_ERROR_LIMIT);
    o = (marey_image_decode_options){.max_width = W, .max_height = H, .max_pixels = W * H};
    assert_int_equal(decode(&f, f.size, &o, NULL, &img, &e), MAREY_OK);
    marey_decoded_image_free(&img);
    /* the pixel allocation failing */
    c = (counting){.fail_at = 1};
    assert_int_equal(decode(&f, f.size, NULL, &c, &img, &e), MAREY_ERROR_OUT_OF_MEMORY);
    assert_null(img.pixels.data);
    assert_int_equal(c.live, 0);
    WebPFree(f.data);
}


/* The glTF loader's choice of image for textures with EXT_texture_webp and
 * KHR_texture_basisu, both required: the WebP image is used (and decodes), a KTX2 one falls
 * back to the core source, a texture with only a KTX2 image is dropped with a warning, and
 * the asset loads. The PNG and KTX2 bytes are only named (the loader never decodes). */
static void test_gltf_textures(void **state)
{
    (void)state;
    file w = lossless();
    static const uint8_t png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    static const uint8_t ktx2[12] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, '\r', '\n', 0x1A, '\n'};
    size_t wn = (w.size + 3) & ~(size_t)3, bn = 8 + 12 + wn;
    char json[2048];
    snprintf(json, sizeof json,
             "{\"asset\":{\"version\":\"2.0\"},"
             "\"extensionsUsed\":[\"EXT_texture_webp\",\"KHR_texture_basisu\"],"
             "\"extensionsRequired\":[\"EXT_texture_webp\",\"KHR_texture_basisu\"],"
             "\"buffers\":[{\"byteLength\":%zu}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteLength\":8},"
             "{\"buffer\":0,\"byteOffset\":8,\"byteLength\":12},"
             "{\"buffer\":0,\"byteOffset\":20,\"byteLength\":%zu}],"
             "\"images\":[{\"bufferView\":0,\"mimeType\":\"image/png\"},"
             "{\"bufferView\":1,\"mimeType\":\"image/ktx2\"},"
             "{\"bufferView\":2,\"mimeType\":\"image/webp\"}],"
             "\"textures\":[{\"source\":0,\"extensions\":{\"EXT_texture_webp\":{\"source\":2}}},"
             "{\"source\":0,\"extensions\":{\"KHR_texture_basisu\":{\"source\":1}}},"
             "{\"extensions\":{\"KHR_texture_basisu\":{\"source\":1}}}]}",
             bn, w.size);
    marey_test_bytes bin[3] = {{png, sizeof png}, {ktx2, sizeof ktx2}, {w.data, w.size}};
    size_t size;
    uint8_t *g = marey_test_glb(json, bin, 3, &size);
    marey_asset *a = NULL;
    marey_error e = {0};
    assert_int_equal(marey_gltf_load_memory(g, size, NULL, "tex.glb", NULL, &a, &e), MAREY_OK);
    assert_int_equal(a->texture_count, 3);
    assert_int_equal(a->textures[0].source, 2);
    assert_int_equal(a->textures[1].source, 0);
    assert_int_equal(a->textures[2].source, -1);
    bool dropped = false, basisu = false;
    for (uint32_t k = 0; k < a->warning_count; k++) {
        if (!strcmp(a->warnings[k].path, "textures[2]")) dropped = true;
        if (strstr(a->warnings[k].message, "KHR_texture_basisu")) basisu = true;
        assert_null(strstr(a->warnings[k].message, "extension EXT_texture_webp"));
    }
    assert_true(dropped);
    assert_true(basisu);
    marey_decoded_image img;
    assert_int_equal(marey_asset_image_decode(a, 2, NULL, &img, &e), MAREY_OK);
    assert_int_equal(img.width, W);
    marey_decoded_image_free(&img);
    marey_asset_free(a);
    free(g);
    WebPFree(w.data);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lossless), cmocka_unit_test(test_lossy),
        cmocka_unit_test(test_truncated), cmocka_unit_test(test_corrupt),
        cmocka_unit_test(test_caps), cmocka_unit_test(test_gltf_textures),
    };
    return marey_test_run(tests, NULL, NULL);
}

#else

/* Without libwebp a WebP is refused as unsupported, by name. */
static void test_no_webp(void **state)
{
    (void)state;
    static const uint8_t webp[16] = "RIFF\x08\0\0\0WEBPVP8L";
    marey_decoded_image img;
    marey_error e = {0};
    assert_int_equal(marey_image_sniff(webp, sizeof webp), MAREY_IMAGE_FORMAT_WEBP);
    assert_int_equal(marey_image_decode(webp, sizeof webp, NULL, NULL, &img, &e),
                     MAREY_ERROR_UNSUPPORTED);
    assert_non_null(strstr(e.message, "no WebP decoder"));
    MAREY_SKIP("built without libwebp (libwebp-dev): only the refusal was checked");
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_no_webp)};
    return marey_test_run(tests, NULL, NULL);
}

#endif
