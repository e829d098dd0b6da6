/* One headless renderer for a test program's whole group (creating an EGL context is slow,
 * so the group's setup opens it once and its teardown closes it):
 *     static int setup(void **state) { (void)state; return renderer_open(W, H, 4); }
 *     ...
 *     return marey_test_run(tests, setup, renderer_teardown);
 * and each test that draws begins with REQUIRE_RENDERER(), which skips it where there is
 * no EGL/OpenGL ES 3 device (MAREY_ERROR_NO_DEVICE, and only then) and fails it on any
 * other reason the renderer could not be opened.
 *
 * Header-only (static functions), included after test_common.h. */
#ifndef MAREY_TEST_RENDERER_FIXTURE_H
#define MAREY_TEST_RENDERER_FIXTURE_H

#include "test_common.h"

#include "marey/render.h"

static marey_renderer *renderer;
/* Why there is no renderer: the tests that need one skip on MAREY_ERROR_NO_DEVICE only. */
static marey_result renderer_result;
static marey_error renderer_error;

/* Opens `renderer` at width × height with `samples` MSAA samples (1 = none). A failure is
 * kept (renderer NULL) for REQUIRE_RENDERER, so the group still runs: returns 0. */
static int renderer_open(uint32_t width, uint32_t height, uint32_t samples)
{
    marey_render_options o = {width, height, samples};
    renderer_result = marey_renderer_create(&o, &renderer, &renderer_error);
    if (renderer_result != MAREY_OK) renderer = NULL;
    return 0;
}

static int renderer_teardown(void **state)
{
    (void)state;
    marey_renderer_destroy(renderer);
    renderer = NULL;
    return 0;
}

#define REQUIRE_RENDERER() MAREY_REQUIRE_DEVICE(renderer_result, renderer_error.message)

#endif
