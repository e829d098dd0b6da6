/* Golden images of the textured glTF samples in the shaded style: the Fox in its orange
 * texture and CesiumMan in his, posed by marey_view and lit by the physically based
 * shader, against tests/golden/render_*.png; and the colours that say the textures are
 * there (an orange fox, a CesiumMan with blue and green in his white), independently of
 * the files.
 *
 * Regenerate the files after an intended change of the renderer with
 *     MAREY_UPDATE_GOLDEN=1 ctest -R render.render_golden
 * (the test then writes them into the source tree instead of comparing), and look at them
 * before committing. */
#include "test_common.h"
#include "renderer_fixture.h"
#include "golden_image.h"

#include "marey/image.h"
#include "marey/io.h"
#include "marey/render.h"
#include "marey/view.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define W 320
#define H 240

/* Tolerances, as for the built-in scene's golden images (tests/demo/test_demo.c): another
 * Mesa version or a GPU covers silhouette samples a little differently and rounds the
 * lighting by a level or two, so a pixel counts as different only beyond 40 of 255, and a
 * frame matches with at most 1.5% of such pixels and a mean difference under 3 levels.
 * A texture missing (clay instead of orange, CesiumMan all white) moves far more: the
 * textured part of the body, several percent of the frame, by 60 levels and more. */
#define PIXEL_THRESHOLD 40
#define MAX_FRACTION 0.015
#define MAX_MEAN 3.0

static int setup(void **state)
{
    (void)state;
    return renderer_open(W, H, 4);
}

/* The model at time t of its first clip, framed as marey render frames it (the bounds
 * of 12 poses over the clip, azimuth 35°, elevation 15°), shaded, into img. */
static void render_model(const char *rel, float t, uint8_t *img)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", MAREY_SHARED_DIR, rel);
    if (access(path, R_OK) != 0) MAREY_SKIP("%s is absent", path);
    marey_asset *a = NULL;
    marey_error e = {0};
    marey_load_options lo;
    memset(&lo, 0, sizeof lo);
    assert_int_equal(marey_asset_load_file(path, &lo, &a, &e), MAREY_OK);
    marey_view v;
    assert_int_equal(marey_view_init(&v, a, NULL, MAREY_VIEW_SKIN_LBS, &e), MAREY_OK);
    assert_int_equal(a->warning_count, 0); /* the images decode */
    marey_vec3 mn = marey_vec3_make(INFINITY, INFINITY, INFINITY), mx = marey_vec3_neg(mn);
    for (int i = 0; i < 12; i++) {
        marey_view_pose(&v, v.duration * (float)i / 11.0f, NULL);
        marey_view_extend_bounds(&v, &mn, &mx);
    }
    marey_view_pose(&v, t, NULL);
    marey_camera cam = marey_camera_frame_box(mn, mx, (float)W / (float)H, marey_radians(35), marey_radians(15), 0.08f);
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.ground_height = mn.y;
    assert_int_equal(marey_render_begin(renderer, &cam, &fs, &e), MAREY_OK);
    assert_int_equal(marey_view_draw(&v, renderer, 1.0f, NULL, true, &e), MAREY_OK);
    assert_int_equal(marey_render_end(renderer, img, &e), MAREY_OK);
    marey_view_reset(&v);
    marey_asset_free(a);
}

static void compare_golden(const char *name, const uint8_t *img)
{
    char stem[64];
    snprintf(stem, sizeof stem, "render_%s", name);
    if (!golden_image_matches(stem, img, W, H, PIXEL_THRESHOLD, MAX_FRACTION, MAX_MEAN))
        fail_msg("%s differs from tests/golden/%s.png", name, stem);
}

/* Pixels whose colour passes `pred`. */
static int count(const uint8_t *img, bool (*pred)(const uint8_t *))
{
    int n = 0;
    for (int i = 0; i < W * H; i++) n += pred(img + 4 * i);
    return n;
}

/* The fox's fur: red well above blue, green between (hue about 20-40°). */
static bool orange(const uint8_t *p) { return p[0] > 150 && p[0] > p[1] + 40 && p[1] > p[2] + 30; }
/* CesiumMan's texture: saturated blue and green patterns. The background, ground and a
 * clay or untextured body are all near-grey (channels within 40 of each other). */
static bool blue(const uint8_t *p) { return p[2] > p[0] + 60 && p[2] > 120; }
static bool green(const uint8_t *p) { return p[1] > 50 && p[1] > p[0] + 20 && p[1] > p[2] + 30; }

static void test_fox_is_orange(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *img = malloc(W * H * 4);
    render_model("models/Fox/Fox.glb", 0.5f, img);
    /* the fox covers about 5% of the frame, its orange fur about half of that */
    int n = count(img, orange);
    print_message("orange pixels: %d (%.1f%%)\n", n, 100.0 * n / (W * H));
    compare_golden("fox", img);
    assert_true(n > W * H / 100);
    free(img);
}

static void test_cesiumman_wears_his_texture(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *img = malloc(W * H * 4);
    render_model("models/CesiumMan/CesiumMan.glb", 0.5f, img);
    int b = count(img, blue), g = count(img, green);
    print_message("blue pixels: %d, green pixels: %d\n", b, g);
    compare_golden("cesiumman", img);
    assert_true(b > W * H / 400);
    assert_true(g > W * H / 400);
    free(img);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fox_is_orange),
        cmocka_unit_test(test_cesiumman_wears_his_texture),
    };
    return marey_test_run(tests, setup, renderer_teardown);
}
