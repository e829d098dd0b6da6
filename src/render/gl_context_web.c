/* The renderer's contexts in a browser: WebGL 2 (OpenGL ES 3.0's web counterpart) from
 * Emscripten's HTML5 API, in place of gl_context.c's EGL ones. Compiled only into the
 * WebAssembly build; the shader helpers of gl_context.c serve both. */
#ifdef __EMSCRIPTEN__
#include "gl_internal.h"
#include "internal.h"

#include <emscripten/html5.h>
#include <stdint.h>

/* The page's canvas that a renderer of its own (marey_renderer_create) draws on: the
 * element Emscripten knows as Module.canvas. Its picture is read back with glReadPixels as
 * a headless one's is; a page that shows the frames uses marey_renderer_create_current on
 * a context of its own instead. */
#define CANVAS "#canvas"

/* The handles are small integers (0: none), carried in EGLContext's pointer. */
static EMSCRIPTEN_WEBGL_CONTEXT_HANDLE handle_of(EGLContext context)
{
    return (EMSCRIPTEN_WEBGL_CONTEXT_HANDLE)(intptr_t)context;
}

marey_result mareyi_gl_open(EGLDisplay *display, EGLContext *context, marey_error *error)
{
    *display = EGL_NO_DISPLAY;
    *context = EGL_NO_CONTEXT;
    EmscriptenWebGLContextAttributes attrs;
    emscripten_webgl_init_context_attributes(&attrs);
    attrs.majorVersion = 2; /* WebGL 2 = OpenGL ES 3.0 */
    attrs.minorVersion = 0;
    /* The renderer draws into its own multisampled framebuffer: the canvas's needs no
     * depth, stencil or antialiasing of its own. */
    attrs.depth = EM_FALSE;
    attrs.stencil = EM_FALSE;
    attrs.antialias = EM_FALSE;
    EMSCRIPTEN_WEBGL_CONTEXT_HANDLE h = emscripten_webgl_create_context(CANVAS, &attrs);
    if (h <= 0)
        return mareyi_fail(error, MAREY_ERROR_NO_DEVICE,
                           "no WebGL 2 context on the page's canvas (" CANVAS "): error %d; does the "
                           "browser have WebGL 2?", (int)h);
    if (emscripten_webgl_make_context_current(h) != EMSCRIPTEN_RESULT_SUCCESS) {
        emscripten_webgl_destroy_context(h);
        return mareyi_fail(error, MAREY_ERROR_NO_DEVICE, "the WebGL 2 context cannot be made current");
    }
    *display = (EGLDisplay)(intptr_t)1; /* no display on the web: any non-null value */
    *context = (EGLContext)(intptr_t)h;
    return MAREY_OK;
}

void mareyi_gl_close(EGLDisplay display, EGLContext context)
{
    (void)display;
    if (context == EGL_NO_CONTEXT) return;
    if (emscripten_webgl_get_current_context() == handle_of(context))
        emscripten_webgl_make_context_current(0);
    emscripten_webgl_destroy_context(handle_of(context));
}

bool mareyi_gl_make_current(EGLDisplay display, EGLContext context)
{
    (void)display;
    return emscripten_webgl_make_context_current(handle_of(context)) == EMSCRIPTEN_RESULT_SUCCESS;
}

bool mareyi_gl_has_current(void) { return emscripten_webgl_get_current_context() != 0; }
#endif
