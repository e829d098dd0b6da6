/* The renderer's smaller calls: style names, whether ffmpeg runs, the renderer's size and
 * description, lines and points landing on the pixels the camera puts them on, and the
 * view's joint positions, re-posing from an edited pose and its skeleton overlay.
 *
 * The tests that draw need an EGL/OpenGL ES 3 device and skip without one (only on
 * MAREY_ERROR_NO_DEVICE). */
#include "test_common.h"
#include "renderer_fixture.h"

#include "marey/asset.h"
#include "marey/image.h"
#include "marey/render.h"
#include "marey/view.h"

#include "gl_internal.h"

#include <stdlib.h>
#include <string.h>

#define W 96
#define H 64

static int setup(void **state)
{
    (void)state;
    return renderer_open(W, H, 1);
}

static void test_style_names(void **state)
{
    (void)state;
    const char *names[MAREY_STYLE_COUNT] = {"shaded", "ink", "wire", "unlit"};
    for (int s = 0; s < MAREY_STYLE_COUNT; s++) {
        assert_string_equal(marey_render_style_name((marey_render_style)s), names[s]);
        marey_render_style back = MAREY_STYLE_COUNT;
        assert_true(marey_render_style_parse(names[s], &back));
        assert_int_equal(back, s);
    }
    assert_null(marey_render_style_name(MAREY_STYLE_COUNT));
    marey_render_style out = MAREY_STYLE_INK;
    assert_false(marey_render_style_parse("toon", &out));
    assert_false(marey_render_style_parse("Shaded", &out)); /* names are exact */
    assert_int_equal(out, MAREY_STYLE_INK);                 /* untouched on failure */
}

/* The library's answer agrees with the shell's search of PATH. */
static void test_ffmpeg_available(void **state)
{
    (void)state;
    bool shell = system("command -v ffmpeg > /dev/null 2>&1") == 0;
    assert_int_equal(marey_video_ffmpeg_available(), shell);
    assert_int_equal(marey_video_ffmpeg_available(), shell); /* stable across calls */
}

static void test_size_and_description(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint32_t w = 0, h = 0;
    marey_renderer_size(renderer, &w, &h);
    assert_int_equal(w, W);
    assert_int_equal(h, H);
    const char *d = marey_renderer_description(renderer);
    assert_non_null(d);
    print_message("renderer: %s\n", d);
    assert_non_null(strstr(d, "OpenGL ES"));
}

/* A camera on +Z looking at the origin: the origin is the image centre, +X to the right. */
static void begin(void)
{
    marey_camera cam;
    memset(&cam, 0, sizeof cam);
    cam.eye = marey_vec3_make(0, 0, 5);
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.style = MAREY_STYLE_SHADED;
    fs.no_ground = true;
    fs.background[3] = 1; /* opaque black */
    marey_error e = {0};
    if (marey_render_begin(renderer, &cam, &fs, &e) != MAREY_OK) fail_msg("begin: %s", e.message);
}

static void end(uint8_t *img)
{
    marey_error e = {0};
    if (marey_render_end(renderer, img, &e) != MAREY_OK) fail_msg("end: %s", e.message);
}

static const uint8_t *px(const uint8_t *img, int x, int y) { return img + ((size_t)y * W + x) * 4; }
static bool is_red(const uint8_t *p) { return p[0] > 150 && p[1] < 60 && p[2] < 60; }
static bool is_dark(const uint8_t *p) { return p[0] < 30 && p[1] < 30 && p[2] < 30; }

static void test_lines_and_points(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *img = malloc(W * H * 4);
    assert_non_null(img);
    const float red[4] = {1, 0, 0, 1};
    /* nothing drawn: black everywhere */
    begin();
    end(img);
    assert_true(is_dark(px(img, W / 2, H / 2)));
    /* a horizontal line through the origin, 3 px wide: the centre row is red from side to
     * side of the segment, the rows 10 px above and below are not */
    const float seg[6] = {-1, 0, 0, 1, 0, 0};
    begin();
    marey_error e = {0};
    assert_int_equal(marey_render_lines(renderer, seg, 1, red, 3, false, &e), MAREY_OK);
    end(img);
    assert_true(is_red(px(img, W / 2, H / 2)));
    assert_true(is_red(px(img, W / 2 + 5, H / 2)));
    assert_true(is_dark(px(img, W / 2, H / 2 - 10)));
    assert_true(is_dark(px(img, W / 2, H / 2 + 10)));
    assert_true(is_dark(px(img, 1, H / 2))); /* beyond the segment's end */
    /* a dot of 9 px at the origin: the centre is red, 10 px away is not */
    const float dot[3] = {0, 0, 0};
    begin();
    assert_int_equal(marey_render_points(renderer, dot, 1, red, 9, false, &e), MAREY_OK);
    end(img);
    assert_true(is_red(px(img, W / 2, H / 2)));
    assert_true(is_dark(px(img, W / 2 + 10, H / 2)));
    assert_true(is_dark(px(img, W / 2, H / 2 + 10)));
    /* no segments, no points: nothing drawn, no error */
    begin();
    assert_int_equal(marey_render_lines(renderer, seg, 0, red, 3, true, &e), MAREY_OK);
    assert_int_equal(marey_render_points(renderer, dot, 0, red, 9, true, &e), MAREY_OK);
    end(img);
    assert_true(is_dark(px(img, W / 2, H / 2)));
    free(img);
}

/* ROOT at the origin, ARM 1 along +X below it; one clip turning ROOT a quarter turn
 * about +Z over 1 s. */
static marey_asset *make_arm(void)
{
    marey_asset *a = marey_asset_create(NULL);
    a->node_count = 2;
    a->nodes = marey_arena_array(&a->arena, 2, sizeof *a->nodes);
    marey_transform rest[2] = {marey_transform_identity(), marey_transform_identity()};
    rest[1].translation = marey_vec3_make(1, 0, 0);
    for (int i = 0; i < 2; i++) {
        a->nodes[i].parent = i - 1;
        a->nodes[i].mesh = a->nodes[i].skin = a->nodes[i].camera = -1;
        a->nodes[i].in_scene = true;
    }
    assert_int_equal(marey_asset_build_skeleton(a, rest, NULL), MAREY_OK);
    a->clip_count = 1;
    a->clips = marey_arena_array(&a->arena, 1, sizeof *a->clips);
    a->clips[0].duration = 1;
    a->clips[0].track_count = 1;
    marey_track *t = marey_arena_array(&a->arena, 1, sizeof *t);
    a->clips[0].tracks = t;
    static const float times[2] = {0, 1};
    static float rot[8] = {0, 0, 0, 1, 0, 0, 0, 0};
    rot[6] = (float)sin(MAREY_PI / 4), rot[7] = (float)cos(MAREY_PI / 4);
    t->joint = a->nodes[0].joint;
    t->path = MAREY_TRACK_ROTATION;
    t->curve.type = MAREY_CURVE_QUAT;
    t->curve.dim = 4;
    t->curve.key_count = 2;
    t->curve.times = times;
    t->curve.values = rot;
    t->curve.interp = MAREY_INTERP_LINEAR;
    return a;
}

/* Joint positions follow the clip, then an edited pose through marey_view_pose_current;
 * the view's offset is added. Positions are within float rounding of unit lengths: 1e-6. */
static void test_view_joint_positions(void **state)
{
    (void)state;
    marey_asset *a = make_arm();
    marey_view v;
    marey_error e = {0};
    assert_int_equal(marey_view_init(&v, a, NULL, MAREY_VIEW_SKIN_LBS, &e), MAREY_OK);
    uint32_t arm = a->nodes[1].joint, root = a->nodes[0].joint;
    assert_int_equal(marey_view_pose(&v, 0, &e), MAREY_OK);
    marey_vec3 p = marey_view_joint_position(&v, arm);
    assert_near(p.x, 1, 1e-6);
    assert_near(p.y, 0, 1e-6);
    assert_int_equal(marey_view_pose(&v, 1, &e), MAREY_OK);
    p = marey_view_joint_position(&v, arm);
    assert_near(p.x, 0, 1e-6);
    assert_near(p.y, 1, 1e-6);
    /* an edited pose: nothing moves until pose_current */
    v.player.pose[root].rotation = marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), (float)MAREY_PI);
    p = marey_view_joint_position(&v, arm);
    assert_near(p.y, 1, 1e-6);
    assert_int_equal(marey_view_pose_current(&v, &e), MAREY_OK);
    p = marey_view_joint_position(&v, arm);
    assert_near(p.x, -1, 1e-6);
    assert_near(p.y, 0, 1e-6);
    /* the overlay follows: one bone from ROOT to ARM */
    assert_int_equal(v.bone_count, 1);
    assert_near(v.bone_segments[3], -1, 1e-6);
    v.offset = marey_vec3_make(0, 0, 2);
    p = marey_view_joint_position(&v, arm);
    assert_near(p.z, 2, 1e-6);
    marey_view_reset(&v);
    marey_asset_free(a);
}

/* The skeleton overlay draws the bone where the joints are: pixels along the bone change,
 * pixels away from it do not. */
static void test_view_draw_skeleton(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    marey_asset *a = make_arm();
    marey_view v;
    marey_error e = {0};
    assert_int_equal(marey_view_init(&v, a, NULL, MAREY_VIEW_SKIN_LBS, &e), MAREY_OK);
    assert_int_equal(marey_view_pose(&v, 0, &e), MAREY_OK); /* the bone from (0,0,0) to (1,0,0) */
    uint8_t *none = malloc(W * H * 4), *bones = malloc(W * H * 4);
    begin();
    end(none);
    begin();
    assert_int_equal(marey_view_draw_skeleton(&v, renderer, 1, &e), MAREY_OK);
    end(bones);
    /* halfway along the bone, right of the centre; and far above it */
    int x = W / 2 + 4, y = H / 2;
    int diff_on = 0, diff_off = 0;
    for (int c = 0; c < 3; c++) {
        diff_on += abs((int)px(bones, x, y)[c] - (int)px(none, x, y)[c]);
        diff_off += abs((int)px(bones, x, 2)[c] - (int)px(none, x, 2)[c]);
    }
    assert_true(diff_on > 60);
    assert_int_equal(diff_off, 0);
    free(none);
    free(bones);
    marey_view_reset(&v);
    marey_asset_free(a);
}

/* A shader that does not compile is the device refusing the work (MAREY_ERROR_GPU), not the
 * absence of a device: the render tests skip only on MAREY_ERROR_NO_DEVICE, so a broken
 * shader must not read as "no GPU". */
static void test_broken_shader_is_gpu_error(void **state)
{
    (void)state;
    EGLDisplay display;
    EGLContext context;
    marey_error err = {0};
    marey_result r = mareyi_gl_open(&display, &context, &err);
    MAREY_REQUIRE_DEVICE(r, err.message);
    assert_int_equal(r, MAREY_OK);
    static const char vert[] = "#version 300 es\nvoid main() { gl_Position = vec4(0.0); }\n";
    static const char bad_frag[] = "#version 300 es\nprecision mediump float;\nout vec4 c;\n"
                                   "void main() { c = undefined_name; }\n";
    memset(&err, 0, sizeof err);
    GLuint p = mareyi_gl_program(vert, bad_frag, &err);
    assert_int_equal(p, 0);
    assert_int_equal(err.result, MAREY_ERROR_GPU);
    assert_non_null(strstr(err.message, "shader"));
    assert_string_equal(marey_result_string(MAREY_ERROR_GPU), "graphics device error");
    mareyi_gl_close(display, context);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_style_names),
        cmocka_unit_test(test_ffmpeg_available),
        cmocka_unit_test(test_size_and_description),
        cmocka_unit_test(test_lines_and_points),
        cmocka_unit_test(test_view_joint_positions),
        cmocka_unit_test(test_view_draw_skeleton),
        cmocka_unit_test(test_broken_shader_is_gpu_error),
    };
    return marey_test_run(tests, setup, renderer_teardown);
}
