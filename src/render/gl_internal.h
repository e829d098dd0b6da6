/* Shared OpenGL ES 3 / EGL plumbing for the renderer and the GPU skinning path. In a
 * WebAssembly build (__EMSCRIPTEN__) the contexts are WebGL 2 ones from Emscripten's HTML5
 * API instead (gl_context_web.c): EGLDisplay and EGLContext are then only handle types, the
 * context's handle cast to a pointer, and no EGL function is called. */
#ifndef MAREYI_GL_INTERNAL_H
#define MAREYI_GL_INTERNAL_H

#include "marey/core.h"

#include <EGL/egl.h>
#include <GLES3/gl3.h>
#include <stdbool.h>

/* Opens a headless EGL display (surfaceless Mesa first, then the default display) and an
 * OpenGL ES 3.0 context without a surface, and makes it current. On failure returns
 * MAREY_ERROR_NO_DEVICE with the reason. */
marey_result mareyi_gl_open(EGLDisplay *display, EGLContext *context, marey_error *error);
/* Destroys the context (the process-wide display stays initialised: EGL hands the same
 * display to every caller, so terminating it could break another user). */
void mareyi_gl_close(EGLDisplay display, EGLContext context);
/* Makes a context from mareyi_gl_open current on this thread; false when it cannot be. */
bool mareyi_gl_make_current(EGLDisplay display, EGLContext context);
/* Whether any OpenGL ES context is current on this thread (the caller's, for a renderer
 * drawing into it). */
bool mareyi_gl_has_current(void);

/* Compiles and links a program; on failure returns 0 and puts the driver's log in error. */
GLuint mareyi_gl_program(const char *vertex_source, const char *fragment_source, marey_error *error);
/* Same, with transform feedback capturing the named varyings (interleaved). */
GLuint mareyi_gl_program_feedback(const char *vertex_source, const char *fragment_source,
                                  const char *const *varyings, int varying_count,
                                  marey_error *error);

/* Like mareyi_gl_program, with `defines` (e.g. "#define MAREY_SKINNED 1\n") inserted in the
 * fragment shader right after its #version line. */
GLuint mareyi_gl_program_defines(const char *vertex_source, const char *fragment_source,
                                 const char *defines, marey_error *error);

#endif
