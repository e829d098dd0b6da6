#include "gl_internal.h"
#include "internal.h"

#include <string.h>

#ifndef __EMSCRIPTEN__ /* the browser's WebGL 2 contexts are in gl_context_web.c */
#include <EGL/eglext.h>

static EGLDisplay open_display(void)
{
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_platform_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    const char *ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    EGLDisplay d = EGL_NO_DISPLAY;
    /* Surfaceless first: it needs neither a window system nor a DRM device. */
    if (get_platform_display && ext && strstr(ext, "EGL_MESA_platform_surfaceless"))
        d = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    if (d != EGL_NO_DISPLAY && eglInitialize(d, NULL, NULL)) return d;
    d = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    if (d != EGL_NO_DISPLAY && eglInitialize(d, NULL, NULL)) return d;
    return EGL_NO_DISPLAY;
}

marey_result mareyi_gl_open(EGLDisplay *display, EGLContext *context, marey_error *error)
{
    *display = open_display();
    *context = EGL_NO_CONTEXT;
    if (*display == EGL_NO_DISPLAY)
        return mareyi_fail(error, MAREY_ERROR_NO_DEVICE,
                           "no EGL display could be opened (is Mesa's libegl-mesa0 installed?)");
    eglBindAPI(EGL_OPENGL_ES_API);
    static const EGLint config_attribs[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_ES3_BIT, EGL_NONE};
    EGLConfig config = NULL;
    EGLint n = 0;
    eglChooseConfig(*display, config_attribs, &config, 1, &n);
    static const EGLint ctx_attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 3, EGL_CONTEXT_MINOR_VERSION, 0,
                                         EGL_NONE};
    *context = eglCreateContext(*display, n > 0 ? config : (EGLConfig)0, EGL_NO_CONTEXT, ctx_attribs);
    if (*context == EGL_NO_CONTEXT ||
        !eglMakeCurrent(*display, EGL_NO_SURFACE, EGL_NO_SURFACE, *context)) {
        EGLint e = eglGetError();
        if (*context != EGL_NO_CONTEXT) eglDestroyContext(*display, *context);
        *context = EGL_NO_CONTEXT;
        return mareyi_fail(error, MAREY_ERROR_NO_DEVICE,
                           "no OpenGL ES 3 context without a surface (EGL error 0x%x)", (unsigned)e);
    }
    return MAREY_OK;
}

void mareyi_gl_close(EGLDisplay display, EGLContext context)
{
    if (display == EGL_NO_DISPLAY || context == EGL_NO_CONTEXT) return;
    eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display, context);
}

bool mareyi_gl_make_current(EGLDisplay display, EGLContext context)
{
    return eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, context) == EGL_TRUE;
}

bool mareyi_gl_has_current(void) { return eglGetCurrentContext() != EGL_NO_CONTEXT; }
#endif

/* Compiles `src`, with `defines` (or NULL) inserted after its first line (#version). */
static GLuint compile_shader_defines(GLenum type, const char *src, const char *defines,
                                     marey_error *error)
{
    GLuint s = glCreateShader(type);
    const char *eol = strchr(src, '\n');
    if (defines && eol) {
        const char *parts[3] = {src, defines, eol + 1};
        GLint lengths[3] = {(GLint)(eol + 1 - src), -1, -1};
        glShaderSource(s, 3, parts, lengths);
    } else {
        glShaderSource(s, 1, &src, NULL);
    }
    glCompileShader(s);
    GLint ok = 0;
    glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[1024] = "";
        glGetShaderInfoLog(s, sizeof log, NULL, log);
        mareyi_fail(error, MAREY_ERROR_GPU, "%s shader compilation failed: %s",
                    type == GL_VERTEX_SHADER ? "vertex" : "fragment", log);
        glDeleteShader(s);
        return 0;
    }
    return s;
}

static GLuint compile_shader(GLenum type, const char *src, marey_error *error)
{
    return compile_shader_defines(type, src, NULL, error);
}

static GLuint link(const char *vs, const char *fs, const char *fs_defines, const char *const *varyings,
                   int varying_count, marey_error *error)
{
    GLuint v = compile_shader(GL_VERTEX_SHADER, vs, error);
    if (!v) return 0;
    GLuint f = compile_shader_defines(GL_FRAGMENT_SHADER, fs, fs_defines, error);
    if (!f) {
        glDeleteShader(v);
        return 0;
    }
    GLuint p = glCreateProgram();
    glAttachShader(p, v);
    glAttachShader(p, f);
    if (varyings && varying_count > 0)
        glTransformFeedbackVaryings(p, varying_count, varyings, GL_INTERLEAVED_ATTRIBS);
    glLinkProgram(p);
    glDeleteShader(v);
    glDeleteShader(f);
    GLint ok = 0;
    glGetProgramiv(p, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[1024] = "";
        glGetProgramInfoLog(p, sizeof log, NULL, log);
        mareyi_fail(error, MAREY_ERROR_GPU, "shader link failed: %s", log);
        glDeleteProgram(p);
        return 0;
    }
    return p;
}

GLuint mareyi_gl_program_feedback(const char *vs, const char *fs, const char *const *varyings,
                                  int varying_count, marey_error *error)
{
    return link(vs, fs, NULL, varyings, varying_count, error);
}

GLuint mareyi_gl_program_defines(const char *vs, const char *fs, const char *defines, marey_error *error)
{
    return link(vs, fs, defines, NULL, 0, error);
}

GLuint mareyi_gl_program(const char *vs, const char *fs, marey_error *error)
{
    return link(vs, fs, NULL, NULL, 0, error);
}
