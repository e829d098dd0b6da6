/* The renderer's hooks for a window: the pixel-space overlay pass (inside a frame and
 * over a finished one), meshes refused there, marey_render_end without a read-back, and
 * a renderer on the caller's current context (an EGL pbuffer standing in for a window)
 * that copies each finished picture into the context's framebuffer 0, resized with it.
 *
 * They need an EGL/OpenGL ES 3 device and skip without one (only on
 * MAREY_ERROR_NO_DEVICE). */
#include "test_common.h"
#include "renderer_fixture.h"

#include "marey/render.h"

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

static const float red[4] = {1, 0, 0, 1}, green[4] = {0, 1, 0, 1};

/* A camera on +Z looking at the origin, a black background and no ground. */
static void begin(marey_renderer *r)
{
    marey_camera cam;
    memset(&cam, 0, sizeof cam);
    cam.eye = marey_vec3_make(0, 0, 5);
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.no_ground = true;
    fs.background[3] = 1;
    marey_error e = {0};
    if (marey_render_begin(r, &cam, &fs, &e) != MAREY_OK) fail_msg("begin: %s", e.message);
}

static const uint8_t *px(const uint8_t *img, int x, int y) { return img + ((size_t)y * W + x) * 4; }
static bool is_red(const uint8_t *p) { return p[0] > 150 && p[1] < 60 && p[2] < 60; }
static bool is_green(const uint8_t *p) { return p[1] > 150 && p[0] < 60 && p[2] < 60; }
static bool is_dark(const uint8_t *p) { return p[0] < 30 && p[1] < 30 && p[2] < 30; }

/* Overlay lines land on the pixels they name, y down from the top, over the 3D picture. */
static void test_overlay_pixels(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *img = malloc(W * H * 4);
    assert_non_null(img);
    marey_error e = {0};
    begin(renderer);
    const float dot[3] = {0, 0, 0};
    assert_int_equal(marey_render_points(renderer, dot, 1, red, 9, false, &e), MAREY_OK);
    assert_int_equal(marey_render_overlay_begin(renderer, &e), MAREY_OK);
    /* from (10, 8) to (40, 8), 3 px wide: rows 7..9 of columns 9..41 (half the width past
     * each end) */
    const float seg[6] = {10, 8, 0, 40, 8, 0};
    assert_int_equal(marey_render_lines(renderer, seg, 1, green, 3, false, &e), MAREY_OK);
    /* meshes have no place in pixel space */
    const float tri[9] = {0, 0, 0, 10, 0, 0, 0, 10, 0};
    marey_draw_mesh m;
    memset(&m, 0, sizeof m);
    m.positions = tri;
    m.vertex_count = 3;
    assert_int_equal(marey_render_mesh(renderer, &m, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_render_end(renderer, img, &e), MAREY_OK);
    assert_true(is_green(px(img, 25, 8)));
    assert_true(is_green(px(img, 10, 7)));
    assert_true(is_dark(px(img, 25, 14)));
    assert_true(is_dark(px(img, 25, H - 9))); /* not flipped to the bottom */
    assert_true(is_dark(px(img, 50, 8)));     /* past the end */
    assert_true(is_red(px(img, W / 2, H / 2))); /* the 3D picture is still there */
    /* The next frame draws in 3D again: meshes are accepted. */
    begin(renderer);
    assert_int_equal(marey_render_mesh(renderer, &m, &e), MAREY_OK);
    assert_int_equal(marey_render_end(renderer, NULL, &e), MAREY_OK); /* no read-back */
    free(img);
}

/* After marey_render_end, the overlay opens a frame over the finished picture. */
static void test_overlay_after_end(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    uint8_t *img = malloc(W * H * 4);
    assert_non_null(img);
    marey_error e = {0};
    begin(renderer);
    const float dot[3] = {0, 0, 0};
    assert_int_equal(marey_render_points(renderer, dot, 1, red, 9, false, &e), MAREY_OK);
    assert_int_equal(marey_render_end(renderer, img, &e), MAREY_OK);
    assert_true(is_red(px(img, W / 2, H / 2)));
    assert_true(is_dark(px(img, 5, 60)));
    assert_int_equal(marey_render_overlay_begin(renderer, &e), MAREY_OK);
    const float seg[6] = {2, 60, 0, 20, 60, 0};
    assert_int_equal(marey_render_lines(renderer, seg, 1, green, 3, false, &e), MAREY_OK);
    assert_int_equal(marey_render_end(renderer, img, &e), MAREY_OK);
    assert_true(is_red(px(img, W / 2, H / 2))); /* not cleared */
    assert_true(is_green(px(img, 5, 60)));
    /* and outside a frame, nothing else draws */
    assert_int_equal(marey_render_lines(renderer, seg, 1, green, 3, false, &e), MAREY_ERROR_INVALID_ARGUMENT);
    free(img);
}

/* An offscreen renderer keeps its size; the current-context constructor needs a context. */
static void test_resize_and_current_refusals(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    marey_error e = {0};
    assert_int_equal(marey_renderer_resize(renderer, 50, 50, &e), MAREY_ERROR_INVALID_ARGUMENT);
    uint32_t w = 0, h = 0;
    marey_renderer_size(renderer, &w, &h);
    assert_int_equal(w, W);
    assert_int_equal(h, H);
    /* no context current on this thread */
    eglMakeCurrent(eglGetCurrentDisplay(), EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    marey_renderer *r = NULL;
    marey_render_options o = {W, H, 1};
    memset(&e, 0, sizeof e);
    assert_int_equal(marey_renderer_create_current(&o, &r, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_null(r);
    assert_non_null(strstr(e.message, "current"));
}

/* A pbuffer context stands in for a window: the renderer made on it draws, and each
 * finished picture is in the context's framebuffer 0 (bottom row first, as GL reads). */
static void test_current_context_framebuffer_zero(void **state)
{
    (void)state;
    EGLDisplay display;
    EGLContext own;
    marey_error err = {0};
    marey_result res = mareyi_gl_open(&display, &own, &err); /* for the display; its context unused */
    MAREY_REQUIRE_DEVICE(res, err.message);
    static const EGLint config_attribs[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                            EGL_OPENGL_ES3_BIT, EGL_RED_SIZE, 8, EGL_GREEN_SIZE, 8,
                                            EGL_BLUE_SIZE, 8, EGL_NONE};
    EGLConfig config;
    EGLint n = 0;
    if (!eglChooseConfig(display, config_attribs, &config, 1, &n) || n < 1) {
        mareyi_gl_close(display, own);
        MAREY_SKIP("the EGL display offers no pbuffer configuration to stand in for a window");
    }
    const EGLint pb_attribs[] = {EGL_WIDTH, 128, EGL_HEIGHT, 80, EGL_NONE};
    EGLSurface surface = eglCreatePbufferSurface(display, config, pb_attribs);
    static const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_NONE};
    EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, ctx_attribs);
    assert_true(surface != EGL_NO_SURFACE && context != EGL_NO_CONTEXT);
    assert_true(eglMakeCurrent(display, surface, surface, context));

    marey_renderer *r = NULL;
    marey_render_options o = {W, H, 4};
    assert_int_equal(marey_renderer_create_current(&o, &r, &err), MAREY_OK);
    assert_true(eglGetCurrentContext() == context); /* the caller's context stays current */
    uint8_t *img = malloc(128 * 80 * 4), *fb0 = malloc(128 * 80 * 4);
    assert_non_null(img);
    assert_non_null(fb0);
    begin(r);
    assert_int_equal(marey_render_overlay_begin(r, &err), MAREY_OK);
    const float seg[6] = {10, 8, 0, 40, 8, 0};
    assert_int_equal(marey_render_lines(r, seg, 1, green, 3, false, &err), MAREY_OK);
    assert_int_equal(marey_render_end(r, NULL, &err), MAREY_OK);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, W, H, GL_RGBA, GL_UNSIGNED_BYTE, fb0);
    assert_int_equal(glGetError(), GL_NO_ERROR);
    assert_true(is_green(fb0 + ((size_t)(H - 1 - 8) * W + 25) * 4)); /* row 8 from the top */
    assert_true(is_dark(fb0 + ((size_t)(H - 1 - 30) * W + 25) * 4));

    /* Resized with its window: the picture fills the new size. */
    assert_int_equal(marey_renderer_resize(r, 128, 80, &err), MAREY_OK);
    begin(r);
    assert_int_equal(marey_render_overlay_begin(r, &err), MAREY_OK);
    const float seg2[6] = {100, 70, 0, 120, 70, 0};
    assert_int_equal(marey_render_lines(r, seg2, 1, red, 3, false, &err), MAREY_OK);
    assert_int_equal(marey_render_end(r, img, &err), MAREY_OK);
    assert_true(is_red(img + ((size_t)70 * 128 + 110) * 4));
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glReadPixels(0, 0, 128, 80, GL_RGBA, GL_UNSIGNED_BYTE, fb0);
    assert_true(is_red(fb0 + ((size_t)(80 - 1 - 70) * 128 + 110) * 4));
    assert_int_equal(marey_renderer_resize(r, 0, 80, &err), MAREY_ERROR_INVALID_ARGUMENT);
    marey_renderer_destroy(r);
    assert_true(eglGetCurrentContext() == context); /* destroying leaves it current */
    free(img);
    free(fb0);
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display, context);
    eglDestroySurface(display, surface);
    mareyi_gl_close(display, own);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_overlay_pixels),
        cmocka_unit_test(test_overlay_after_end),
        cmocka_unit_test(test_resize_and_current_refusals),
        cmocka_unit_test(test_current_context_framebuffer_zero),
    };
    return marey_test_run(tests, setup, renderer_teardown);
}
