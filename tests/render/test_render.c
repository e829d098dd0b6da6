/* The headless renderer: a context opens without a window, a lit sphere lands where the
 * camera says, the styles differ the way they should, and frames are deterministic. */
#include "test_common.h"
#include "renderer_fixture.h"

#include "marey/image.h"
#include "marey/render.h"

#include <stdlib.h>
#include <string.h>

#define W 160
#define H 120

static int setup(void **state)
{
    (void)state;
    return renderer_open(W, H, 4);
}

/* A unit sphere centred at (0, 1, 0), counter-clockwise outside. */
static float sphere_pos[33 * 17 * 3];
static uint32_t sphere_idx[32 * 16 * 6];
static uint32_t sphere_vertices, sphere_indices;
static void make_sphere(void)
{
    if (sphere_vertices) return;
    for (int j = 0; j <= 16; j++)
        for (int i = 0; i <= 32; i++) {
            double th = MAREY_PI * j / 16, ph = 2 * MAREY_PI * i / 32;
            float *p = sphere_pos + 3 * sphere_vertices++;
            p[0] = (float)(sin(th) * cos(ph));
            p[1] = (float)(1 + cos(th));
            p[2] = (float)(sin(th) * sin(ph));
        }
    for (uint32_t j = 0; j < 16; j++)
        for (uint32_t i = 0; i < 32; i++) {
            uint32_t a = j * 33 + i, b = a + 1, c = a + 33, d = c + 1;
            uint32_t t[6] = {a, b, c, b, d, c};
            memcpy(sphere_idx + sphere_indices, t, sizeof t);
            sphere_indices += 6;
        }
}

static void draw(marey_render_style style, uint8_t *rgba, bool with_sphere)
{
    make_sphere();
    marey_camera cam = marey_camera_frame_box(marey_vec3_make(-1, 0, -1), marey_vec3_make(1, 2, 1),
                                              (float)W / H, 0, 0.2f, 0);
    marey_frame_settings fs = {0};
    fs.style = style;
    marey_error e = {0};
    assert_int_equal(marey_render_begin(renderer, &cam, &fs, &e), MAREY_OK);
    if (with_sphere) {
        marey_draw_mesh m = {0};
        m.positions = sphere_pos;
        m.vertex_count = sphere_vertices;
        m.indices = sphere_idx;
        m.index_count = sphere_indices;
        m.color[0] = 0.8f, m.color[1] = 0.2f, m.color[2] = 0.1f, m.color[3] = 1;
        assert_int_equal(marey_render_mesh(renderer, &m, &e), MAREY_OK);
    }
    assert_int_equal(marey_render_end(renderer, rgba, &e), MAREY_OK);
}

static const uint8_t *px(const uint8_t *img, int x, int y) { return img + ((size_t)y * W + x) * 4; }

static void test_sphere_is_centred(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *img = malloc(W * H * 4);
    draw(MAREY_STYLE_SHADED, img, true);
    /* The camera looks at the box centre (0,1,0): the middle pixel is the red sphere,
     * a corner of the sky is the light grey background. */
    const uint8_t *c = px(img, W / 2, H / 2);
    assert_true(c[0] > 2 * c[2] && c[0] > 90);
    const uint8_t *sky = px(img, 2, 2);
    assert_true(abs((int)sky[0] - (int)sky[2]) < 20 && sky[0] > 180);
    free(img);
}

static void test_deterministic(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *a = malloc(W * H * 4), *b = malloc(W * H * 4);
    draw(MAREY_STYLE_SHADED, a, true);
    draw(MAREY_STYLE_SHADED, b, true);
    assert_memory_equal(a, b, W * H * 4);
    free(a);
    free(b);
}

static int count_dark(const uint8_t *img)
{
    int n = 0;
    for (int i = 0; i < W * H; i++)
        if (img[i * 4] < 40 && img[i * 4 + 1] < 40 && img[i * 4 + 2] < 40) n++;
    return n;
}

static void test_styles_differ(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *shaded = malloc(W * H * 4), *ink = malloc(W * H * 4), *wire = malloc(W * H * 4),
            *empty = malloc(W * H * 4);
    draw(MAREY_STYLE_SHADED, shaded, true);
    draw(MAREY_STYLE_INK, ink, true);
    draw(MAREY_STYLE_WIRE, wire, true);
    draw(MAREY_STYLE_SHADED, empty, false);
    /* Ink outlines are near-black pixels the shaded style does not have. */
    assert_true(count_dark(ink) > count_dark(shaded) + 50);
    /* The wireframe leaves background between its edges at the sphere's centre region,
     * so it differs a lot from the filled render. */
    marey_image_diff d = marey_image_compare(shaded, wire, W, H, 30);
    assert_true(d.fraction_over > 0.05);
    /* And the sphere changes the image against an empty scene. */
    d = marey_image_compare(shaded, empty, W, H, 30);
    assert_true(d.fraction_over > 0.1);
    free(shaded);
    free(ink);
    free(wire);
    free(empty);
}

/* Unlit: every pixel of the sphere is its colour, sRGB-encoded, whatever the light:
 * 255 sRGB(0.8, 0.2, 0.1) = (231.1, 123.6, 89.0), to the rounding of an 8-bit target
 * (±1). Only the multisampled silhouette blends with the background, so most of the disc
 * (it covers about a fifth of the frame) is exactly that colour, where shading varies. */
static void test_unlit_is_the_colour(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *unlit = malloc(W * H * 4), *shaded = malloc(W * H * 4);
    draw(MAREY_STYLE_UNLIT, unlit, true);
    draw(MAREY_STYLE_SHADED, shaded, true);
    const int want[3] = {231, 124, 89};
    int exact_unlit = 0, exact_shaded = 0;
    for (int i = 0; i < W * H; i++) {
        bool u = true, sh = true;
        for (int c = 0; c < 3; c++) {
            u = u && abs((int)unlit[i * 4 + c] - want[c]) <= 1;
            sh = sh && abs((int)shaded[i * 4 + c] - want[c]) <= 1;
        }
        exact_unlit += u;
        exact_shaded += sh;
    }
    const uint8_t *c = px(unlit, W / 2, H / 2);
    for (int k = 0; k < 3; k++) assert_true(abs((int)c[k] - want[k]) <= 1);
    assert_true(exact_unlit > W * H / 8);
    assert_true(exact_shaded < exact_unlit / 10);
    assert_string_equal(marey_render_style_name(MAREY_STYLE_UNLIT), "unlit");
    marey_render_style st;
    assert_true(marey_render_style_parse("unlit", &st) && st == MAREY_STYLE_UNLIT);
    free(unlit);
    free(shaded);
}

static void test_errors(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    marey_error e = {0};
    marey_draw_mesh m = {0};
    float p[9] = {0};
    uint32_t idx[3] = {0, 1, 7};
    m.positions = p;
    m.vertex_count = 3;
    m.indices = idx;
    m.index_count = 3;
    /* outside a frame */
    assert_int_equal(marey_render_mesh(renderer, &m, &e), MAREY_ERROR_INVALID_ARGUMENT);
    marey_camera cam = marey_camera_frame_box(marey_vec3_make(-1, -1, -1), marey_vec3_make(1, 1, 1),
                                              1, 0, 0, 0);
    assert_int_equal(marey_render_begin(renderer, &cam, NULL, &e), MAREY_OK);
    assert_int_equal(marey_render_mesh(renderer, &m, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "index 7"));
    uint8_t *img = malloc(W * H * 4);
    assert_int_equal(marey_render_end(renderer, img, &e), MAREY_OK);
    free(img);
    marey_render_style s;
    assert_true(marey_render_style_parse("ink", &s));
    assert_int_equal(s, MAREY_STYLE_INK);
    assert_false(marey_render_style_parse("toon", &s));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sphere_is_centred),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_styles_differ),
        cmocka_unit_test(test_unlit_is_the_colour),
        cmocka_unit_test(test_errors),
    };
    return marey_test_run(tests, setup, renderer_teardown);
}
