/* Materials to the pixel: glTF files written here (a quad filling an orthographic view,
 * its texture a PNG or JPEG made with libpng or libjpeg and embedded in the GLB's binary
 * chunk) are loaded, decoded and drawn by marey_view in the unlit style, whose pixels are
 * the exact sRGB colours of the material: base colour factor × texture × COLOR_0. */
#include "test_common.h"
#include "renderer_fixture.h"

#include "marey/io.h"
#include "marey/render.h"
#include "marey/view.h"

#include <jpeglib.h>
#include <png.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define W 64
#define H 64

static int setup(void **state)
{
    (void)state;
    return renderer_open(W, H, 4);
}

/* ---- writing the files ---------------------------------------------------------------- */

/* A 4 × 4 checker, one texel per cell: white where (x + y) is even, black elsewhere; with
 * `cut`, the black cells are transparent (alpha 0). */
static void checker(uint8_t rgba[4 * 4 * 4], bool cut)
{
    for (int y = 0; y < 4; y++)
        for (int x = 0; x < 4; x++) {
            uint8_t *p = rgba + 4 * (y * 4 + x);
            bool white = (x + y) % 2 == 0;
            p[0] = p[1] = p[2] = white ? 255 : 0;
            p[3] = white || !cut ? 255 : 0;
        }
}

static size_t encode_png(const uint8_t *rgba, uint32_t w, uint32_t h, uint8_t **out)
{
    png_image img;
    memset(&img, 0, sizeof img);
    img.version = PNG_IMAGE_VERSION;
    img.width = w;
    img.height = h;
    img.format = PNG_FORMAT_RGBA;
    png_alloc_size_t size = 0;
    assert_true(png_image_write_to_memory(&img, NULL, &size, 0, rgba, 0, NULL));
    *out = malloc(size);
    assert_true(png_image_write_to_memory(&img, *out, &size, 0, rgba, 0, NULL));
    return size;
}

static size_t encode_jpeg(const uint8_t *rgb, uint32_t w, uint32_t h, int quality, uint8_t **out)
{
    struct jpeg_compress_struct c;
    struct jpeg_error_mgr err;
    c.err = jpeg_std_error(&err);
    jpeg_create_compress(&c);
    unsigned char *buf = NULL;
    unsigned long size = 0;
    jpeg_mem_dest(&c, &buf, &size);
    c.image_width = w;
    c.image_height = h;
    c.input_components = 3;
    c.in_color_space = JCS_RGB;
    jpeg_set_defaults(&c);
    jpeg_set_quality(&c, quality, TRUE);
    jpeg_start_compress(&c, TRUE);
    while (c.next_scanline < h) {
        JSAMPROW row = (JSAMPROW)(rgb + (size_t)c.next_scanline * w * 3);
        jpeg_write_scanlines(&c, &row, 1);
    }
    jpeg_finish_compress(&c);
    jpeg_destroy_compress(&c);
    *out = malloc(size);
    memcpy(*out, buf, size);
    free(buf);
    return size;
}

typedef struct quad_spec {
    const uint8_t *image; /* encoded bytes, or NULL for no texture */
    size_t image_size;
    const char *mime;
    float factor[4];
    bool vertex_green;       /* COLOR_0 = (0, 1, 0, 1) */
    const char *alpha;       /* "OPAQUE", "MASK", "BLEND" */
    bool nearest;
    bool double_sided;
    const char *transform;   /* KHR_texture_transform's JSON, or NULL */
    bool normal_map;         /* the image is the normal texture, not the base colour's */
} quad_spec;

/* The quad [-1, 1]² at z = 0 facing +z, uv (0, 0) at the top-left, as a GLB at path. */
static void write_quad(const char *path, const quad_spec *q)
{
    static const float pos[12] = {-1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0};
    static const float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    static const uint16_t idx[8] = {0, 1, 2, 0, 2, 3, 0, 0}; /* 6 used, padded to 16 bytes */
    static const float green[16] = {0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1, 0, 1};
    size_t bin_size = 48 + 32 + 16 + 64 + (q->image_size ? q->image_size : 4); /* view 4 is never empty */
    size_t bin_padded = (bin_size + 3) & ~(size_t)3;
    char json[4096];
    char color_attr[32] = "", material_tex[512] = "", normal_tex[64] = "", images[256] = "", ext[128] = "";
    if (q->vertex_green) snprintf(color_attr, sizeof color_attr, ",\"COLOR_0\":3");
    if (q->image) {
        snprintf(material_tex, sizeof material_tex, ",\"baseColorTexture\":{\"index\":0%s%s%s}",
                 q->transform ? ",\"extensions\":{\"KHR_texture_transform\":" : "", q->transform ? q->transform : "",
                 q->transform ? "}" : "");
        snprintf(images, sizeof images,
                 ",\"textures\":[{\"source\":0,\"sampler\":0}],\"samplers\":[{\"magFilter\":%d,\"minFilter\":%d}],"
                 "\"images\":[{\"bufferView\":4,\"mimeType\":\"%s\"}]",
                 q->nearest ? 9728 : 9729, q->nearest ? 9728 : 9729, q->mime);
    }
    if (q->normal_map) {
        material_tex[0] = '\0';
        snprintf(normal_tex, sizeof normal_tex, ",\"normalTexture\":{\"index\":0}");
    }
    if (q->transform) snprintf(ext, sizeof ext, ",\"extensionsUsed\":[\"KHR_texture_transform\"]");
    int n = snprintf(
        json, sizeof json,
        "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1%s},\"indices\":2,"
        "\"material\":0}]}],"
        "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorFactor\":[%g,%g,%g,%g]%s,\"metallicFactor\":0}%s,"
        "\"alphaMode\":\"%s\","
        "\"doubleSided\":%s}]%s%s,"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\","
        "\"min\":[-1,-1,0],\"max\":[1,1,0]},"
        "{\"bufferView\":1,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"},"
        "{\"bufferView\":2,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"},"
        "{\"bufferView\":3,\"componentType\":5126,\"count\":4,\"type\":\"VEC4\"}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48},"
        "{\"buffer\":0,\"byteOffset\":48,\"byteLength\":32},{\"buffer\":0,\"byteOffset\":80,\"byteLength\":12},"
        "{\"buffer\":0,\"byteOffset\":96,\"byteLength\":64},{\"buffer\":0,\"byteOffset\":160,\"byteLength\":%zu}],"
        "\"buffers\":[{\"byteLength\":%zu}]}",
        color_attr, (double)q->factor[0], (double)q->factor[1], (double)q->factor[2], (double)q->factor[3],
        material_tex, normal_tex, q->alpha ? q->alpha : "OPAQUE", q->double_sided ? "true" : "false", images, ext,
        q->image_size ? q->image_size : 4, bin_padded);
    assert_true(n > 0 && (size_t)n < sizeof json);
    static const uint8_t no_image[4] = {0};
    marey_test_bytes bin[5] = {{pos, 48}, {uv, 32}, {idx, 16}, {green, 64},
                               {q->image_size ? (const void *)q->image : no_image, q->image_size ? q->image_size : 4}};
    size_t total;
    uint8_t *glb = marey_test_glb(json, bin, 5, &total);
    assert_int_equal(total, 12 + 8 + (((size_t)n + 3) & ~(size_t)3) + 8 + bin_padded);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(glb, 1, total, f), total);
    fclose(f);
    free(glb);
}

/* ---- drawing them ------------------------------------------------------------------------ */

static char tmp_path[256];

/* Writes q, loads it, draws it unlit (background pure red) into rgba; the loaded asset's
 * warnings are counted into *warnings when not NULL. `from_behind` looks at the quad's
 * back. */
static void draw_quad_styled(const quad_spec *q, marey_render_style style, uint8_t *rgba, uint32_t *warnings,
                             bool from_behind)
{
    snprintf(tmp_path, sizeof tmp_path, "/tmp/marey-test-material-%d.glb", (int)getpid());
    write_quad(tmp_path, q);
    marey_asset *a = NULL;
    marey_error e = {0};
    marey_load_options lo;
    memset(&lo, 0, sizeof lo);
    assert_int_equal(marey_asset_load_file(tmp_path, &lo, &a, &e), MAREY_OK);
    unlink(tmp_path);
    marey_view v;
    assert_int_equal(marey_view_init(&v, a, NULL, MAREY_VIEW_SKIN_LBS, &e), MAREY_OK);
    /* Orthographic, 2 tall and 2 wide: the quad fills the square image exactly. */
    marey_camera cam;
    memset(&cam, 0, sizeof cam);
    cam.eye = marey_vec3_make(0, 0, from_behind ? -5.0f : 5.0f);
    cam.target = marey_vec3_make(0, 0, 0);
    cam.ortho_height = 1.0f;
    cam.znear = 1.0f;
    cam.zfar = 10.0f;
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.style = style;
    fs.no_ground = true;
    fs.background[0] = 1.0f, fs.background[3] = 1.0f;
    assert_int_equal(marey_render_begin(renderer, &cam, &fs, &e), MAREY_OK);
    assert_int_equal(marey_view_draw(&v, renderer, 1.0f, NULL, true, &e), MAREY_OK);
    assert_int_equal(marey_render_end(renderer, rgba, &e), MAREY_OK);
    if (warnings) *warnings = a->warning_count;
    marey_view_reset(&v);
    marey_asset_free(a);
}

static void draw_quad(const quad_spec *q, uint8_t *rgba, uint32_t *warnings, bool from_behind)
{
    draw_quad_styled(q, MAREY_STYLE_UNLIT, rgba, warnings, from_behind);
}

static const uint8_t *px(const uint8_t *rgba, int x, int y) { return rgba + 4 * (y * W + x); }

/* Pixels that differ from want in any channel by more than tol. */
static int count_off(const uint8_t *rgba, int x0, int y0, int x1, int y1, const int want[3], int tol)
{
    int off = 0;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++)
            for (int c = 0; c < 3; c++)
                if (abs((int)px(rgba, x, y)[c] - want[c]) > tol) {
                    off++;
                    break;
                }
    return off;
}

/* Every pixel of a cell (16 × 16 pixels per texel) is exactly its colour: NEAREST sampling
 * at pixel centres, which never fall on a texel edge, and colours 0 and 255 that the sRGB
 * decode and encode keep exactly. shift: the checker moved by that many cells along u. */
static void assert_checker(const uint8_t *rgba, const int on[3], const int off[3], int shift)
{
    for (int cy = 0; cy < 4; cy++)
        for (int cx = 0; cx < 4; cx++) {
            bool white = (cx + shift + cy) % 2 == 0;
            int bad = count_off(rgba, cx * 16, cy * 16, cx * 16 + 16, cy * 16 + 16, white ? on : off, 0);
            if (bad) fail_msg("cell (%d, %d): %d pixels are not (%d, %d, %d)", cx, cy, bad,
                              (white ? on : off)[0], (white ? on : off)[1], (white ? on : off)[2]);
        }
}

/* The quad in the base colour factor (r, g, b, a) times the 4 × 4 checker (`cut` as for
 * checker()) as a PNG sampled NEAREST; *png is the PNG's bytes, the caller's to free. */
static quad_spec checker_quad(bool cut, float r, float g, float b, float a, uint8_t **png)
{
    uint8_t tex[64];
    checker(tex, cut);
    quad_spec q = {0};
    *png = NULL;
    q.image_size = encode_png(tex, 4, 4, png);
    q.image = *png;
    q.mime = "image/png";
    q.factor[0] = r, q.factor[1] = g, q.factor[2] = b, q.factor[3] = a;
    q.nearest = true;
    return q;
}

static void test_checker_times_blue(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *png;
    quad_spec q = checker_quad(false, 0, 0, 1, 1, &png);
    uint8_t *img = malloc(W * H * 4);
    uint32_t warnings = 99;
    draw_quad(&q, img, &warnings, false);
    assert_int_equal(warnings, 0);
    const int blue[3] = {0, 0, 255}, black[3] = {0, 0, 0};
    assert_checker(img, blue, black, 0);
    free(img);
    free(png);
}

static void test_vertex_colour_green(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    quad_spec q = {0};
    q.factor[0] = q.factor[1] = q.factor[2] = q.factor[3] = 1;
    q.vertex_green = true;
    uint8_t *img = malloc(W * H * 4);
    draw_quad(&q, img, NULL, false);
    const int green[3] = {0, 255, 0};
    assert_int_equal(count_off(img, 0, 0, W, H, green, 0), 0);
    /* and times a texture: the white cells green, the black ones black */
    uint8_t *png;
    q = checker_quad(false, 1, 1, 1, 1, &png);
    q.vertex_green = true;
    draw_quad(&q, img, NULL, false);
    const int black[3] = {0, 0, 0};
    assert_checker(img, green, black, 0);
    free(img);
    free(png);
}

static void test_mask_cuts_out(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *png;
    quad_spec q = checker_quad(true, 1, 1, 1, 1, &png);
    q.alpha = "MASK"; /* alphaCutoff 0.5 by default */
    uint8_t *img = malloc(W * H * 4);
    draw_quad(&q, img, NULL, false);
    const int white[3] = {255, 255, 255}, red[3] = {255, 0, 0};
    assert_checker(img, white, red, 0);
    /* OPAQUE ignores the alpha: the black cells are drawn black */
    q.alpha = "OPAQUE";
    draw_quad(&q, img, NULL, false);
    const int black[3] = {0, 0, 0};
    assert_checker(img, white, black, 0);
    free(img);
    free(png);
}

static void test_texture_transform_offset(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *png;
    quad_spec q = checker_quad(false, 1, 1, 1, 1, &png);
    /* uv' = uv + (0.25, 0): one cell along u, and the sampler repeats */
    q.transform = "{\"offset\":[0.25,0]}";
    uint8_t *img = malloc(W * H * 4);
    uint32_t warnings = 99;
    draw_quad(&q, img, &warnings, false);
    assert_int_equal(warnings, 0);
    const int white[3] = {255, 255, 255}, black[3] = {0, 0, 0};
    assert_checker(img, white, black, 1);
    /* two cells along v: back to the untransformed pattern */
    q.transform = "{\"offset\":[0,0.5]}";
    draw_quad(&q, img, NULL, false);
    assert_checker(img, white, black, 0);
    free(img);
    free(png);
}

/* A JPEG of 16 × 16 patches of flat colours, drawn 1:1 (64 texels on 64 pixels, LINEAR at
 * texel centres is the texel itself). Tolerance: at quality 90 libjpeg's error on flat
 * 16 × 16 patches (aligned with the 4:2:0 MCUs) stays within a few levels; 6 of 255 away
 * from the patch borders, where the chroma upsampling blends neighbours. */
static void test_jpeg_within_its_error(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    static const uint8_t colors[4][3] = {{200, 60, 40}, {40, 160, 90}, {50, 80, 200}, {230, 210, 120}};
    uint8_t *rgb = malloc(64 * 64 * 3), *jpg = NULL;
    for (int y = 0; y < 64; y++)
        for (int x = 0; x < 64; x++) memcpy(rgb + 3 * (y * 64 + x), colors[(x / 16 + y / 16) % 4], 3);
    quad_spec q = {0};
    q.image_size = encode_jpeg(rgb, 64, 64, 90, &jpg);
    q.image = jpg;
    q.mime = "image/jpeg";
    q.factor[0] = q.factor[1] = q.factor[2] = q.factor[3] = 1;
    uint8_t *img = malloc(W * H * 4);
    draw_quad(&q, img, NULL, false);
    for (int cy = 0; cy < 4; cy++)
        for (int cx = 0; cx < 4; cx++) {
            const uint8_t *c = colors[(cx + cy) % 4];
            int want[3] = {c[0], c[1], c[2]};
            int bad = count_off(img, cx * 16 + 3, cy * 16 + 3, cx * 16 + 13, cy * 16 + 13, want, 6);
            if (bad) fail_msg("patch (%d, %d): %d pixels are more than 6 from (%d, %d, %d)", cx, cy, bad, want[0],
                              want[1], want[2]);
        }
    free(img);
    free(jpg);
    free(rgb);
}

/* A broken image is a warning: the texture is dropped, the asset drawn in its factor. */
static void test_broken_image_is_a_warning(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *png;
    quad_spec q = checker_quad(false, 0, 1, 0, 1, &png);
    q.image_size /= 2; /* truncated */
    uint8_t *img = malloc(W * H * 4);
    uint32_t warnings = 0;
    draw_quad(&q, img, &warnings, false);
    assert_true(warnings >= 1);
    const int green[3] = {0, 255, 0};
    assert_int_equal(count_off(img, 0, 0, W, H, green, 0), 0);
    free(img);
    free(png);
}

/* Single-sided: the back face is culled (the background shows); double-sided: drawn. */
static void test_double_sided(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    quad_spec q = {0};
    q.factor[2] = 1, q.factor[3] = 1;
    uint8_t *img = malloc(W * H * 4);
    draw_quad(&q, img, NULL, true);
    const int red[3] = {255, 0, 0}, blue[3] = {0, 0, 255};
    assert_int_equal(count_off(img, 0, 0, W, H, red, 0), 0);
    q.double_sided = true;
    draw_quad(&q, img, NULL, true);
    assert_int_equal(count_off(img, 0, 0, W, H, blue, 0), 0);
    /* and from the front, single-sided, it is there */
    q.double_sided = false;
    draw_quad(&q, img, NULL, false);
    assert_int_equal(count_off(img, 0, 0, W, H, blue, 0), 0);
    free(img);
}

/* BLEND: alpha 0.5 white over the red background gives the average of the two in the
 * (non-linear) framebuffer values: 255, 127.5 ± 1, 127.5 ± 1. */
static void test_blend(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    quad_spec q = {0};
    q.factor[0] = q.factor[1] = q.factor[2] = 1, q.factor[3] = 0.5f;
    q.alpha = "BLEND";
    uint8_t *img = malloc(W * H * 4);
    draw_quad(&q, img, NULL, false);
    const int pink[3] = {255, 128, 128};
    assert_int_equal(count_off(img, 0, 0, W, H, pink, 1), 0);
    free(img);
}

/* Normal maps, shaded, with the tangents computed by the renderer (the quad has none): a
 * flat map (0.5, 0.5, 1) leaves the surface as it is, one tilted towards the light (from
 * the upper left of the camera: up the image, green +1, and left, red −1) brightens it and
 * one tilted away darkens it. Brightness: the green channel at the centre. */
static int shaded_green(const char *rgb_hex)
{
    uint8_t tex[4] = {0, 0, 0, 255}, *png = NULL;
    unsigned r = 0, g = 0, b = 0;
    quad_spec q = {0};
    q.factor[0] = q.factor[1] = q.factor[2] = 0.5f, q.factor[3] = 1;
    if (rgb_hex) {
        sscanf(rgb_hex, "%2x%2x%2x", &r, &g, &b);
        tex[0] = (uint8_t)r, tex[1] = (uint8_t)g, tex[2] = (uint8_t)b;
        q.image_size = encode_png(tex, 1, 1, &png);
        q.image = png;
        q.mime = "image/png";
        q.normal_map = true;
    }
    uint8_t *img = malloc(W * H * 4);
    draw_quad_styled(&q, MAREY_STYLE_SHADED, img, NULL, false);
    int v = px(img, W / 2, H / 2)[1];
    free(img);
    free(png);
    return v;
}

static void test_normal_map(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    int none = shaded_green(NULL), flat = shaded_green("8080ff");
    int up = shaded_green("80e0c0"), down = shaded_green("8020c0");
    int left = shaded_green("2080c0"), right = shaded_green("e080c0");
    print_message("none %d flat %d up %d down %d left %d right %d\n", none, flat, up, down, left, right);
    assert_true(abs(none - flat) <= 2); /* 128/255 is not exactly 0.5: a level or two */
    assert_true(up > flat + 10);
    assert_true(down < flat - 10);
    assert_true(left > right + 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_checker_times_blue),
        cmocka_unit_test(test_vertex_colour_green),
        cmocka_unit_test(test_mask_cuts_out),
        cmocka_unit_test(test_texture_transform_offset),
        cmocka_unit_test(test_jpeg_within_its_error),
        cmocka_unit_test(test_broken_image_is_a_warning),
        cmocka_unit_test(test_double_sided),
        cmocka_unit_test(test_blend),
        cmocka_unit_test(test_normal_map),
    };
    return marey_test_run(tests, setup, renderer_teardown);
}
