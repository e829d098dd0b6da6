/* Headless OpenGL ES 3 renderer over EGL (surfaceless Mesa or a GPU driver). */
#include "gl_internal.h"
#include "internal.h"
#include "marey/render.h"
#include "skin_gpu_internal.h"

#include <GLES3/gl3.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

extern const char mareyi_shader_mesh_vert[];
extern const char mareyi_shader_mesh_frag[];
extern const char mareyi_shader_line_vert[];
extern const char mareyi_shader_line_frag[];
extern const char mareyi_shader_skin_lbs_vert[];
extern const char mareyi_shader_skin_dqs_vert[];

/* The uniforms of shaders/mesh_frag.glsl (shared by the mesh program and the skinned ones). */
typedef struct surface_uniforms {
    GLint mode, flat_color, light_dir, eye, view_dir, opacity, base_color, metal_rough, emissive,
        alpha_mode, alpha_cutoff, textures, has_tangents, uv_set, uv, normal_scale, occlusion_strength;
} surface_uniforms;

typedef struct mesh_program {
    GLuint id;
    GLint model, normal_matrix, view_proj, shadow, outline, viewport;
    surface_uniforms s;
} mesh_program;

/* A skinned program: the skinning vertex stage and the mesh fragment stage. */
typedef struct skinned_program {
    GLuint id;
    GLint view_projection;
    surface_uniforms s;
} skinned_program;

/* The texture units of the five material maps (units 0 to 2 hold the skinning palette,
 * stretch and morph textures). */
#define TEXTURE_UNIT0 3
#define MAP_COUNT 5
/* shaders/mesh_frag.glsl's modes: shaded, ink fill, flat, unlit, shaded ground. */
#define MODE_COUNT 5

struct marey_render_texture {
    GLuint id;
};

typedef struct line_program {
    GLuint id;
    GLint view_proj, viewport, width, round, color;
} line_program;

struct marey_renderer {
    EGLDisplay display;
    EGLContext context;
    bool current; /* drawing with the caller's context into its framebuffer 0 (no EGL of its own) */
    bool overlay; /* the frame is in its pixel-space overlay pass */
    uint32_t width, height, samples;
    GLuint fbo_ms, color_ms, depth_ms; /* multisampled target */
    GLuint fbo, color;                 /* resolved target */
    /* One program per fragment mode (shaders/mesh_frag.glsl's MAREY_MODE) and without or with
     * MASK's discard (which costs early depth tests), made on first use. */
    mesh_program mesh[MODE_COUNT][2];
    line_program line;
    skinned_program skinned[2][MODE_COUNT][2]; /* [LBS, DQS][mode][without, with MASK]: the skinning
                                                  vertex stage + the mesh fragment stage, made on first use */
    GLuint vao, vbo[6], ibo;
    char description[256];
    /* per-frame state */
    bool in_frame;
    marey_frame_settings settings;
    marey_mat4 view_proj;
    marey_vec3 eye, light_dir;
    marey_vec3 view_dir; /* orthographic: towards the camera; zero: perspective */
    marey_vec3 forward;  /* the view direction (eye → target), unit */
    /* scratch, grown as needed and reused across frames */
    void *scratch_f; /* floats: packed vertex data */
    size_t scratch_f_cap;
    void *scratch_u; /* uint32: generated indices */
    size_t scratch_u_cap;
    void *scratch_lines; /* floats: segment end points (grid, wire edges) */
    size_t scratch_lines_cap;
    float *quads;         /* QUAD_BATCH expanded line/dot quads */
    uint8_t *row;         /* one image row, for the vertical flip */
    marey_allocator allocator; /* everything above comes from it (zero: the default) */
};

/* Lines and dots are expanded into quads this many at a time (8 floats × 6 vertices each). */
#define QUAD_BATCH 4096

const char *marey_render_style_name(marey_render_style style)
{
    switch (style) {
    case MAREY_STYLE_SHADED: return "shaded";
    case MAREY_STYLE_INK: return "ink";
    case MAREY_STYLE_WIRE: return "wire";
    case MAREY_STYLE_UNLIT: return "unlit";
    default: return NULL;
    }
}

/* shaders/mesh_frag.glsl's u_mode for a style's surfaces: 0 shaded, 1 ink fill, 3 unlit. */
static int mesh_shader_mode(marey_render_style style)
{
    return style == MAREY_STYLE_INK ? 1 : style == MAREY_STYLE_UNLIT ? 3 : 0;
}

/* The mode of a material's surface: an unlit material (KHR_materials_unlit) is unlit in
 * the shaded style too. */
static int surface_mode(marey_render_style style, const marey_render_material *m)
{
    return style == MAREY_STYLE_SHADED && m->unlit ? 3 : mesh_shader_mode(style);
}

bool marey_render_style_parse(const char *name, marey_render_style *out)
{
    for (int s = 0; s < MAREY_STYLE_COUNT; s++)
        if (!strcmp(name, marey_render_style_name((marey_render_style)s))) {
            *out = (marey_render_style)s;
            return true;
        }
    return false;
}

marey_camera marey_camera_frame_box(marey_vec3 min, marey_vec3 max, float aspect, float azimuth,
                                    float elevation, float margin)
{
    marey_camera cam;
    memset(&cam, 0, sizeof cam);
    cam.fovy = marey_radians(35.0f);
    if (!(margin > 0)) margin = 0.1f;
    if (!(aspect > 0)) aspect = 16.0f / 9.0f;
    marey_vec3 centre = marey_vec3_scale(marey_vec3_add(min, max), 0.5f);
    float radius = 0.5f * marey_vec3_distance(min, max);
    if (!(radius > 1e-6f)) radius = 1.0f;
    float tan_v = tanf(0.5f * cam.fovy), tan_h = tan_v * aspect;
    marey_vec3 back = marey_vec3_make(sinf(azimuth) * cosf(elevation), sinf(elevation),
                                      cosf(azimuth) * cosf(elevation)); /* target → eye */
    marey_vec3 right = marey_vec3_normalize_or(marey_vec3_cross(marey_vec3_make(0, 1, 0), back),
                                               marey_vec3_make(1, 0, 0));
    marey_vec3 up = marey_vec3_cross(back, right);
    /* The tightest distance D that keeps the 8 corners inside both fields of view: a
     * corner at (x, y, z) in the camera basis, z towards the eye, is visible when
     * |x| <= (D - z) tan_h and |y| <= (D - z) tan_v. */
    float dist = 0;
    for (int c = 0; c < 8; c++) {
        marey_vec3 p = marey_vec3_make(c & 1 ? max.x : min.x, c & 2 ? max.y : min.y, c & 4 ? max.z : min.z);
        marey_vec3 d = marey_vec3_sub(p, centre);
        float x = fabsf(marey_vec3_dot(d, right)) * (1.0f + margin);
        float y = fabsf(marey_vec3_dot(d, up)) * (1.0f + margin);
        float z = marey_vec3_dot(d, back);
        float need = fmaxf(z + x / tan_h, z + y / tan_v);
        if (need > dist) dist = need;
    }
    if (!(dist > radius * 0.05f)) dist = radius / sinf(0.5f * cam.fovy);
    cam.target = centre;
    cam.eye = marey_vec3_add(centre, marey_vec3_scale(back, dist));
    cam.up = marey_vec3_make(0, 1, 0);
    cam.znear = dist - radius * 1.5f;
    if (cam.znear < dist * 0.01f) cam.znear = dist * 0.01f;
    cam.zfar = dist + radius * 4.0f;
    return cam;
}

/* The quad batch's size in bytes. */
#define QUADS_BYTES (sizeof(float) * 8 * 6 * QUAD_BATCH)

/* Frees r's memory (not its GL objects), each block with the size it was allocated with. */
static void renderer_free(marey_renderer *r)
{
    const marey_allocator a = r->allocator;
    marey_free(&a, r->scratch_f, r->scratch_f_cap * sizeof(float));
    marey_free(&a, r->scratch_u, r->scratch_u_cap * sizeof(uint32_t));
    marey_free(&a, r->scratch_lines, r->scratch_lines_cap * sizeof(float));
    marey_free(&a, r->quads, QUADS_BYTES);
    marey_free(&a, r->row, (size_t)r->width * 4);
    marey_free(&a, r, sizeof *r);
}

/* Makes the renderer's own context current; a renderer on the caller's context leaves
 * the caller's as it is. */
static void make_current(const marey_renderer *r)
{
    if (!r->current) mareyi_gl_make_current(r->display, r->context);
}

void marey_renderer_destroy(marey_renderer *r)
{
    if (!r) return;
    if (r->current || (r->context != EGL_NO_CONTEXT && r->context)) {
        make_current(r);
        for (int i = 0; i < MODE_COUNT * 2; i++)
            if (r->mesh[i / 2][i % 2].id) glDeleteProgram(r->mesh[i / 2][i % 2].id);
        if (r->line.id) glDeleteProgram(r->line.id);
        for (int i = 0; i < 2 * MODE_COUNT * 2; i++) {
            skinned_program *sp = &r->skinned[i / (MODE_COUNT * 2)][(i / 2) % MODE_COUNT][i % 2];
            if (sp->id) glDeleteProgram(sp->id);
        }
        glDeleteBuffers(6, r->vbo);
        glDeleteBuffers(1, &r->ibo);
        glDeleteVertexArrays(1, &r->vao);
        GLuint rbs[3] = {r->color_ms, r->depth_ms, r->color};
        glDeleteRenderbuffers(3, rbs);
        GLuint fbs[2] = {r->fbo_ms, r->fbo};
        glDeleteFramebuffers(2, fbs);
        if (!r->current) mareyi_gl_close(r->display, r->context);
    }
    renderer_free(r);
}

/* Storage for the multisampled target and the resolved one at the renderer's size, and
 * their completeness. */
static void allocate_targets(marey_renderer *r, GLenum *st1, GLenum *st2)
{
    glBindRenderbuffer(GL_RENDERBUFFER, r->color_ms);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, (GLsizei)r->samples, GL_RGBA8, (GLsizei)r->width,
                                     (GLsizei)r->height);
    glBindRenderbuffer(GL_RENDERBUFFER, r->depth_ms);
    glRenderbufferStorageMultisample(GL_RENDERBUFFER, (GLsizei)r->samples, GL_DEPTH24_STENCIL8,
                                     (GLsizei)r->width, (GLsizei)r->height);
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_ms);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, r->color_ms);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_RENDERBUFFER, r->depth_ms);
    *st1 = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    glBindRenderbuffer(GL_RENDERBUFFER, r->color);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, (GLsizei)r->width, (GLsizei)r->height);
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, r->color);
    *st2 = glCheckFramebufferStatus(GL_FRAMEBUFFER);
}

/* The fragment stage's uniforms in program p, and its samplers bound to their units. */
static void surface_locations(GLuint p, surface_uniforms *u)
{
    u->mode = glGetUniformLocation(p, "u_mode");
    u->flat_color = glGetUniformLocation(p, "u_flat_color");
    u->light_dir = glGetUniformLocation(p, "u_light_dir");
    u->eye = glGetUniformLocation(p, "u_eye");
    u->view_dir = glGetUniformLocation(p, "u_view_dir");
    u->opacity = glGetUniformLocation(p, "u_opacity");
    u->base_color = glGetUniformLocation(p, "u_base_color");
    u->metal_rough = glGetUniformLocation(p, "u_metal_rough");
    u->emissive = glGetUniformLocation(p, "u_emissive");
    u->alpha_mode = glGetUniformLocation(p, "u_alpha_mode");
    u->alpha_cutoff = glGetUniformLocation(p, "u_alpha_cutoff");
    u->textures = glGetUniformLocation(p, "u_textures");
    u->has_tangents = glGetUniformLocation(p, "u_has_tangents");
    u->uv_set = glGetUniformLocation(p, "u_uv_set");
    u->uv = glGetUniformLocation(p, "u_uv");
    u->normal_scale = glGetUniformLocation(p, "u_normal_scale");
    u->occlusion_strength = glGetUniformLocation(p, "u_occlusion_strength");
    static const char *const samplers[MAP_COUNT] = {"u_tex_base", "u_tex_mr", "u_tex_normal",
                                                    "u_tex_occlusion", "u_tex_emissive"};
    glUseProgram(p);
    for (int k = 0; k < MAP_COUNT; k++) glUniform1i(glGetUniformLocation(p, samplers[k]), TEXTURE_UNIT0 + k);
}

/* The mesh program of a fragment mode, without or with MASK's discard; NULL (error set) when
 * it does not compile. */
static mesh_program *mesh_program_of(marey_renderer *r, int mode, bool mask, marey_error *error)
{
    mesh_program *m = &r->mesh[mode][mask];
    if (m->id) return m;
    char defines[96];
    snprintf(defines, sizeof defines, "#define MAREY_MODE %d\n%s", mode, mask ? "#define MAREY_ALPHA_MASK 1\n" : "");
    GLint bound = 0; /* compiling sets no state, but keep the frame's program bound */
    glGetIntegerv(GL_CURRENT_PROGRAM, &bound);
    m->id = mareyi_gl_program_defines(mareyi_shader_mesh_vert, mareyi_shader_mesh_frag, defines, error);
    if (!m->id) return NULL;
    GLuint q = m->id;
    m->model = glGetUniformLocation(q, "u_model");
    m->normal_matrix = glGetUniformLocation(q, "u_normal_matrix");
    m->view_proj = glGetUniformLocation(q, "u_view_proj");
    m->shadow = glGetUniformLocation(q, "u_shadow");
    m->outline = glGetUniformLocation(q, "u_outline");
    m->viewport = glGetUniformLocation(q, "u_viewport");
    surface_locations(q, &m->s);
    glUseProgram((GLuint)bound);
    return m;
}

static marey_result renderer_create(const marey_render_options *options, bool current,
                                    marey_renderer **out, marey_error *error)
{
    *out = NULL;
    /* The default allocator (r->allocator zeroed): the render options name none yet. */
    marey_renderer *r = marey_alloc(NULL, sizeof *r);
    if (!r) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    memset(r, 0, sizeof *r);
    r->width = options && options->width ? options->width : 960;
    r->height = options && options->height ? options->height : 540;
    r->samples = options && options->samples ? options->samples : 4;
    if (r->width > 16384 || r->height > 16384) {
        renderer_free(r);
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "image size %ux%u is too large",
                           options->width, options->height);
    }
    r->quads = marey_alloc(&r->allocator, QUADS_BYTES);
    r->row = marey_alloc(&r->allocator, (size_t)r->width * 4);
    if (!r->quads || !r->row) {
        renderer_free(r);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    r->current = current;
    marey_result res = MAREY_OK;
    if (!r->current)
        res = mareyi_gl_open(&r->display, &r->context, error);
    else if (!mareyi_gl_has_current())
        res = mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                          "render: no OpenGL ES context is current on this thread");
    if (res != MAREY_OK) {
        renderer_free(r);
        return res;
    }
    snprintf(r->description, sizeof r->description, "%s (%s)",
             (const char *)glGetString(GL_VERSION), (const char *)glGetString(GL_RENDERER));

    GLint max_samples = 1;
    glGetIntegerv(GL_MAX_SAMPLES, &max_samples);
    if ((GLint)r->samples > max_samples) r->samples = (uint32_t)max_samples;
    if (r->samples < 1) r->samples = 1;

    GLuint rbs[3];
    glGenRenderbuffers(3, rbs);
    r->color_ms = rbs[0];
    r->depth_ms = rbs[1];
    r->color = rbs[2];
    GLuint fbs[2];
    glGenFramebuffers(2, fbs);
    r->fbo_ms = fbs[0];
    r->fbo = fbs[1];
    GLenum st1, st2;
    allocate_targets(r, &st1, &st2);
    if (st1 != GL_FRAMEBUFFER_COMPLETE || st2 != GL_FRAMEBUFFER_COMPLETE) {
        marey_renderer_destroy(r);
        return mareyi_fail(error, MAREY_ERROR_GPU, "offscreen framebuffer incomplete (0x%x, 0x%x)",
                           st1, st2);
    }

    r->line.id = mareyi_gl_program(mareyi_shader_line_vert, mareyi_shader_line_frag, error);
    if (!r->line.id || !mesh_program_of(r, 0, false, error)) {
        marey_renderer_destroy(r);
        return MAREY_ERROR_GPU;
    }
    GLuint p = r->line.id;
    r->line.view_proj = glGetUniformLocation(p, "u_view_proj");
    r->line.viewport = glGetUniformLocation(p, "u_viewport");
    r->line.width = glGetUniformLocation(p, "u_width");
    r->line.round = glGetUniformLocation(p, "u_round");
    r->line.color = glGetUniformLocation(p, "u_color");
    glGenVertexArrays(1, &r->vao);
    glGenBuffers(6, r->vbo);
    glGenBuffers(1, &r->ibo);
    *out = r;
    return MAREY_OK;
}

marey_result marey_renderer_create(const marey_render_options *options, marey_renderer **out,
                                   marey_error *error)
{
    return renderer_create(options, false, out, error);
}

marey_result marey_renderer_create_current(const marey_render_options *options, marey_renderer **out,
                                           marey_error *error)
{
    return renderer_create(options, true, out, error);
}

void marey_renderer_size(const marey_renderer *r, uint32_t *width, uint32_t *height)
{
    if (width) *width = r->width;
    if (height) *height = r->height;
}

const char *marey_renderer_description(const marey_renderer *r) { return r->description; }

/* A scratch array of at least `count` elements of `size` bytes, grown by doubling and kept
 * for the next frames (so drawing allocates only while the scene grows). */
static void *scratch(const marey_allocator *a, void **buf, size_t *cap, size_t count, size_t size)
{
    if (count > *cap) {
        size_t n = *cap ? *cap : 4096;
        while (n < count) n *= 2;
        if (n > SIZE_MAX / size) return NULL;
        void *p = marey_realloc(a, *buf, *cap * size, n * size);
        if (!p) return NULL;
        *buf = p;
        *cap = n;
    }
    return *buf;
}

static float *scratch_floats(marey_renderer *r, size_t count)
{
    return scratch(&r->allocator, &r->scratch_f, &r->scratch_f_cap, count, sizeof(float));
}

static uint32_t *scratch_uints(marey_renderer *r, size_t count)
{
    return scratch(&r->allocator, &r->scratch_u, &r->scratch_u_cap, count, sizeof(uint32_t));
}

static float *scratch_line_points(marey_renderer *r, size_t count)
{
    return scratch(&r->allocator, &r->scratch_lines, &r->scratch_lines_cap, count, sizeof(float));
}

static const float identity4[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
static const float identity3[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};

static void draw_ground(marey_renderer *r, bool fill);
static void draw_ground_plane(marey_renderer *r);
static marey_result draw_quads(marey_renderer *r, const float *verts, uint32_t quad_count,
                               const float color[4], float width, bool round, bool on_top);

marey_result marey_render_begin(marey_renderer *r, const marey_camera *camera,
                                const marey_frame_settings *settings, marey_error *error)
{
    if (!r || !camera) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: no camera");
    make_current(r);
    r->overlay = false;
    if (settings)
        r->settings = *settings;
    else
        memset(&r->settings, 0, sizeof r->settings);
    marey_vec3 up = camera->up;
    if (marey_vec3_length_sq(up) == 0) up = marey_vec3_make(0, 1, 0);
    float fovy = camera->fovy > 0 ? camera->fovy : marey_radians(40.0f);
    float dist = marey_vec3_distance(camera->eye, camera->target);
    if (!(dist > 0)) dist = 1;
    float znear = camera->znear > 0 ? camera->znear : dist * 0.02f;
    float zfar = camera->zfar > znear ? camera->zfar : dist * 20.0f;
    marey_mat4 view = marey_mat4_look_at(camera->eye, camera->target, up);
    float aspect = (float)r->width / (float)r->height;
    marey_mat4 proj;
    memset(&r->view_dir, 0, sizeof r->view_dir);
    if (camera->ortho_height > 0) {
        /* Orthographic: glTF's znear may be 0, and the view direction is the same everywhere. */
        float h = camera->ortho_height, w = h * aspect;
        float on = camera->znear > 0 ? camera->znear : 0, of = camera->zfar > on ? camera->zfar : on + dist * 20.0f;
        proj = marey_mat4_ortho(-w, w, -h, h, on, of);
        r->view_dir = marey_vec3_normalize_or(marey_vec3_sub(camera->eye, camera->target), marey_vec3_make(0, 0, 1));
    } else {
        proj = marey_mat4_perspective(fovy, aspect, znear, zfar);
    }
    r->view_proj = marey_mat4_mul(proj, view);
    r->eye = camera->eye;
    r->forward = marey_vec3_normalize_or(marey_vec3_sub(camera->target, camera->eye), marey_vec3_make(0, 0, -1));
    marey_vec3 l = r->settings.light_dir;
    if (marey_vec3_length_sq(l) == 0) {
        /* Key light from the upper front left of the camera's view. */
        marey_vec3 fwd = marey_vec3_normalize(marey_vec3_sub(camera->target, camera->eye));
        marey_vec3 right = marey_vec3_normalize_or(marey_vec3_cross(fwd, up), marey_vec3_make(1, 0, 0));
        l = marey_vec3_add(marey_vec3_add(marey_vec3_scale(fwd, -0.6f), marey_vec3_scale(right, -0.5f)),
                           marey_vec3_make(0, 1.4f, 0));
    }
    r->light_dir = marey_vec3_normalize_or(l, marey_vec3_make(0, 1, 0));
    if (r->light_dir.y < 0.2f) { /* keep the shadow projection well conditioned */
        r->light_dir.y = 0.2f;
        r->light_dir = marey_vec3_normalize(r->light_dir);
    }
    if (!(r->settings.grid_spacing > 0)) {
        float s = powf(10.0f, floorf(log10f(dist * 0.25f)));
        if (dist * 0.25f / s > 5) s *= 5;
        else if (dist * 0.25f / s > 2) s *= 2;
        r->settings.grid_spacing = s * 0.5f;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_ms);
    glViewport(0, 0, (GLsizei)r->width, (GLsizei)r->height);
    const float *bg = r->settings.background;
    if (bg[0] == 0 && bg[1] == 0 && bg[2] == 0 && bg[3] == 0)
        glClearColor(0.86f, 0.87f, 0.89f, 1.0f);
    else
        glClearColor(bg[0], bg[1], bg[2], bg[3]);
    glClearDepthf(1.0f);
    glClearStencil(0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT | GL_STENCIL_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    glEnable(GL_BLEND);
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    r->in_frame = true;
    /* The wire style keeps the grid (for orientation) but no filled ground or shadows. */
    if (r->settings.style == MAREY_STYLE_UNLIT) r->settings.no_ground = true; /* the colours alone */
    if (!r->settings.no_ground) draw_ground(r, r->settings.style != MAREY_STYLE_WIRE);
    return MAREY_OK;
}

marey_render_material marey_render_material_default(void)
{
    marey_render_material m;
    memset(&m, 0, sizeof m);
    for (int k = 0; k < 4; k++) m.base_color[k] = 1.0f;
    m.metallic = m.roughness = 1.0f;
    m.alpha_cutoff = 0.5f;
    return m;
}

/* The material of a mesh drawn without one: its colour (or clay), a rough dielectric,
 * two-sided. */
static marey_render_material plain_material(const float color[4])
{
    marey_render_material m = marey_render_material_default();
    if (color[0] == 0 && color[1] == 0 && color[2] == 0 && color[3] == 0) {
        static const float clay[4] = {0.72f, 0.58f, 0.46f, 1.0f};
        memcpy(m.base_color, clay, sizeof clay);
    } else {
        memcpy(m.base_color, color, sizeof m.base_color);
    }
    m.metallic = 0.0f;
    m.roughness = 0.6f;
    m.double_sided = true;
    return m;
}

/* The texture maps of a material in the shader's bit order. */
static void material_maps(const marey_render_material *m, const marey_render_texture_ref *maps[MAP_COUNT])
{
    maps[0] = &m->base_color_texture;
    maps[1] = &m->metallic_roughness_texture;
    maps[2] = &m->normal_texture;
    maps[3] = &m->occlusion_texture;
    maps[4] = &m->emissive_texture;
}

/* Sets the fragment stage's uniforms (its program in use) and binds the material's
 * textures: mode 2 draws flat (the material still cuts out MASK texels). */
static void set_surface(const marey_renderer *r, const surface_uniforms *u, int mode, const float flat[4],
                        float opacity, const marey_render_material *m, bool has_tangents)
{
    glUniform1i(u->mode, mode);
    static const float black[4] = {0, 0, 0, 1};
    glUniform4fv(u->flat_color, 1, flat ? flat : black);
    glUniform3f(u->light_dir, r->light_dir.x, r->light_dir.y, r->light_dir.z);
    glUniform3f(u->eye, r->eye.x, r->eye.y, r->eye.z);
    glUniform3f(u->view_dir, r->view_dir.x, r->view_dir.y, r->view_dir.z);
    glUniform1f(u->opacity, opacity);
    glUniform4fv(u->base_color, 1, m->base_color);
    glUniform2f(u->metal_rough, m->metallic, m->roughness);
    glUniform3fv(u->emissive, 1, m->emissive);
    glUniform1i(u->alpha_mode, (int)m->alpha_mode);
    glUniform1f(u->alpha_cutoff, m->alpha_cutoff);
    const marey_render_texture_ref *maps[MAP_COUNT];
    material_maps(m, maps);
    int bits = 0, sets[MAP_COUNT];
    float uv[MAP_COUNT * 9];
    for (int k = 0; k < MAP_COUNT; k++) {
        sets[k] = maps[k]->texcoord == 1 ? 1 : 0;
        memcpy(uv + 9 * k, maps[k]->has_transform ? maps[k]->transform : identity3, sizeof(float) * 9);
        if (!maps[k]->texture) continue;
        bits |= 1 << k;
        glActiveTexture((GLenum)(GL_TEXTURE0 + TEXTURE_UNIT0 + k));
        glBindTexture(GL_TEXTURE_2D, maps[k]->texture->id);
    }
    glActiveTexture(GL_TEXTURE0);
    glUniform1i(u->textures, bits);
    glUniform1i(u->has_tangents, has_tangents ? 1 : 0);
    glUniform1iv(u->uv_set, MAP_COUNT, sets);
    glUniformMatrix3fv(u->uv, MAP_COUNT, GL_FALSE, uv);
    glUniform1f(u->normal_scale, m->normal_texture.scale);
    glUniform1f(u->occlusion_strength, m->occlusion_texture.scale);
}

static marey_result set_mesh_uniforms(marey_renderer *r, const float *model, const float *normal_matrix,
                                      const float *shadow, float outline, int mode, const float flat[4],
                                      float opacity, const marey_render_material *m, bool has_tangents,
                                      marey_error *error)
{
    mesh_program *p = mesh_program_of(r, mode, m->alpha_mode == MAREY_ALPHA_MASK, error);
    if (!p) return MAREY_ERROR_GPU;
    glUseProgram(p->id);
    glUniformMatrix4fv(p->model, 1, GL_FALSE, model);
    glUniformMatrix3fv(p->normal_matrix, 1, GL_FALSE, normal_matrix);
    glUniformMatrix4fv(p->view_proj, 1, GL_FALSE, r->view_proj.m);
    glUniformMatrix4fv(p->shadow, 1, GL_FALSE, shadow ? shadow : identity4);
    glUniform1f(p->outline, outline);
    glUniform2f(p->viewport, (float)r->width, (float)r->height);
    set_surface(r, &p->s, mode, flat, opacity, m, has_tangents);
    return MAREY_OK;
}

/* The GL wrap and filter values. */
static GLint gl_wrap(marey_texture_wrap w)
{
    return w == MAREY_WRAP_MIRRORED_REPEAT ? GL_MIRRORED_REPEAT : w == MAREY_WRAP_CLAMP_TO_EDGE ? GL_CLAMP_TO_EDGE : GL_REPEAT;
}

static GLint gl_filter(marey_texture_filter f, bool min)
{
    switch (f) {
    case MAREY_FILTER_NEAREST: return GL_NEAREST;
    case MAREY_FILTER_LINEAR: return GL_LINEAR;
    case MAREY_FILTER_NEAREST_MIPMAP_NEAREST: return min ? GL_NEAREST_MIPMAP_NEAREST : GL_NEAREST;
    case MAREY_FILTER_LINEAR_MIPMAP_NEAREST: return min ? GL_LINEAR_MIPMAP_NEAREST : GL_LINEAR;
    case MAREY_FILTER_NEAREST_MIPMAP_LINEAR: return min ? GL_NEAREST_MIPMAP_LINEAR : GL_NEAREST;
    case MAREY_FILTER_LINEAR_MIPMAP_LINEAR: return min ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR;
    default: return min ? GL_LINEAR_MIPMAP_LINEAR : GL_LINEAR;
    }
}

marey_result marey_render_texture_create(marey_renderer *r, const marey_render_texture_desc *d,
                                         marey_render_texture **out, marey_error *error)
{
    if (out) *out = NULL;
    if (!r || !d || !out || !d->rgba)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: a texture needs a renderer, pixels and an output");
    if (!d->width || !d->height || d->width > 16384 || d->height > 16384)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: texture size %ux%u is out of range (1 to 16384)",
                           d->width, d->height);
    marey_render_texture *t = marey_alloc(&r->allocator, sizeof *t);
    if (!t) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    make_current(r);
    while (glGetError() != GL_NO_ERROR) {}
    glGenTextures(1, &t->id);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, t->id);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, d->srgb ? GL_SRGB8_ALPHA8 : GL_RGBA8, (GLsizei)d->width, (GLsizei)d->height, 0,
                 GL_RGBA, GL_UNSIGNED_BYTE, d->rgba);
    GLint min = gl_filter(d->min_filter, true);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, min);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, gl_filter(d->mag_filter, false));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, gl_wrap(d->wrap_s));
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, gl_wrap(d->wrap_t));
    if (min != GL_NEAREST && min != GL_LINEAR) glGenerateMipmap(GL_TEXTURE_2D);
    glBindTexture(GL_TEXTURE_2D, 0);
    GLenum e = glGetError();
    if (e != GL_NO_ERROR) {
        glDeleteTextures(1, &t->id);
        marey_free(&r->allocator, t, sizeof *t);
        return mareyi_fail(error, MAREY_ERROR_GPU, "OpenGL error 0x%x uploading a %ux%u texture", e, d->width, d->height);
    }
    *out = t;
    return MAREY_OK;
}

void marey_render_texture_destroy(marey_renderer *r, marey_render_texture *t)
{
    if (!r || !t) return;
    make_current(r);
    glDeleteTextures(1, &t->id);
    marey_free(&r->allocator, t, sizeof *t);
}

static void draw_ground(marey_renderer *r, bool fill)
{
    float g = r->settings.ground_height;
    if (fill) draw_ground_plane(r);
    /* Grid lines every grid_spacing, 40 each side of the point under the eye. */
    int half = 40;
    uint32_t lines = (uint32_t)(2 * (2 * half + 1));
    float sp = r->settings.grid_spacing;
    float ox = floorf(r->eye.x / sp) * sp, oz = floorf(r->eye.z / sp) * sp;
    float ext = sp * (float)half;
    float *pts = scratch_line_points(r, (size_t)6 * lines);
    if (!pts) return;
    uint32_t count = 0;
    for (int i = -half; i <= half; i++) {
        float x = ox + sp * (float)i, z = oz + sp * (float)i;
        float along_z[6] = {x, g, oz - ext, x, g, oz + ext};
        float along_x[6] = {ox - ext, g, z, ox + ext, g, z};
        memcpy(pts + 6 * count++, along_z, sizeof along_z);
        memcpy(pts + 6 * count++, along_x, sizeof along_x);
    }
    static const float grid_color[4] = {0.48f, 0.49f, 0.52f, 0.55f};
    marey_render_lines(r, pts, count, grid_color, 1.0f, false, NULL);
}

/* A large square centred under the eye, shaded like any mesh. */
static void draw_ground_plane(marey_renderer *r)
{
    float g = r->settings.ground_height;
    float s = r->settings.grid_spacing * 400.0f;
    marey_vec3 c = r->eye;
    /* counter-clockwise seen from above, so the front face points up */
    float quad[] = {c.x - s, g, c.z - s, c.x - s, g, c.z + s, c.x + s, g, c.z + s,
                    c.x - s, g, c.z - s, c.x + s, g, c.z + s, c.x + s, g, c.z - s};
    float normals[18], colors[24];
    for (int i = 0; i < 6; i++) {
        normals[i * 3] = 0, normals[i * 3 + 1] = 1, normals[i * 3 + 2] = 0;
        colors[i * 4] = 0.62f, colors[i * 4 + 1] = 0.62f, colors[i * 4 + 2] = 0.63f,
        colors[i * 4 + 3] = 1;
    }
    glBindVertexArray(r->vao);
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo[0]);
    glBufferData(GL_ARRAY_BUFFER, sizeof quad, quad, GL_STREAM_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, 0);
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo[1]);
    glBufferData(GL_ARRAY_BUFFER, sizeof normals, normals, GL_STREAM_DRAW);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 0, 0);
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo[2]);
    glBufferData(GL_ARRAY_BUFFER, sizeof colors, colors, GL_STREAM_DRAW);
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 4, GL_FLOAT, GL_FALSE, 0, 0);
    static const float white[4] = {1, 1, 1, 1};
    marey_render_material ground = plain_material(white);
    ground.roughness = 0.8f;
    if (r->settings.style == MAREY_STYLE_SHADED)
        for (int k = 0; k < 3; k++) ground.base_color[k] = 0.95f; /* the studio grey of the ground */
    glDisableVertexAttribArray(3);
    glDisableVertexAttribArray(4);
    glDisableVertexAttribArray(5);
    if (set_mesh_uniforms(r, identity4, identity3, NULL, 0, r->settings.style == MAREY_STYLE_INK ? 1 : 4, NULL,
                          1.0f, &ground, false, NULL) != MAREY_OK) {
        glBindVertexArray(0);
        return;
    }
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.0f, 1.0f);
    glDrawArrays(GL_TRIANGLES, 0, 6);
    glDisable(GL_POLYGON_OFFSET_FILL);
    glBindVertexArray(0);
}

static void compute_normals(const float *pos, size_t stride, uint32_t n, const uint32_t *idx,
                            uint32_t index_count, float *out)
{
    memset(out, 0, sizeof(float) * 3 * n);
    uint32_t tris = idx ? index_count / 3 : n / 3;
    for (uint32_t t = 0; t < tris; t++) {
        uint32_t i0 = idx ? idx[3 * t] : 3 * t, i1 = idx ? idx[3 * t + 1] : 3 * t + 1,
                 i2 = idx ? idx[3 * t + 2] : 3 * t + 2;
        if (i0 >= n || i1 >= n || i2 >= n) continue;
        const float *a = (const float *)((const char *)pos + i0 * stride);
        const float *b = (const float *)((const char *)pos + i1 * stride);
        const float *c = (const float *)((const char *)pos + i2 * stride);
        float e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
        float e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
        /* The cross product's length is twice the area: area-weighted normals. */
        float nx = e1[1] * e2[2] - e1[2] * e2[1], ny = e1[2] * e2[0] - e1[0] * e2[2],
              nz = e1[0] * e2[1] - e1[1] * e2[0];
        uint32_t ids[3] = {i0, i1, i2};
        for (int k = 0; k < 3; k++) {
            out[ids[k] * 3] += nx;
            out[ids[k] * 3 + 1] += ny;
            out[ids[k] * 3 + 2] += nz;
        }
    }
    for (uint32_t i = 0; i < n; i++) {
        float *v = out + 3 * i;
        float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if (l > 1e-30f) {
            v[0] /= l, v[1] /= l, v[2] /= l;
        } else {
            v[0] = 0, v[1] = 1, v[2] = 0;
        }
    }
}

/* Draws the bound triangles. A translucent surface (opacity < 1: onion-skin ghosts, faded
 * poses) first fills the depth buffer alone, so that the colour pass (depth test LEQUAL, same
 * program and vertices, hence the same depths) blends only its nearest layer: without it,
 * the faces behind blend through the ones in front and the mesh looks inside out, and the
 * result depends on the triangle order. */
static void draw_translucent_aware(float opacity, uint32_t index_count)
{
    if (opacity < 1.0f) {
        glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
        glDrawElements(GL_TRIANGLES, (GLsizei)index_count, GL_UNSIGNED_INT, 0);
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    }
    glDrawElements(GL_TRIANGLES, (GLsizei)index_count, GL_UNSIGNED_INT, 0);
}

/* Planar shadow (Blinn 1988, "Me and my (fake) shadow"): every vertex projected onto the
 * ground plane P = (0, 1, 0, -g) along the light L = (l, 0): S = (P·L) I − L Pᵀ, lifted a
 * hair above the ground. */
static marey_mat4 shadow_matrix(const marey_renderer *r)
{
    float g = r->settings.ground_height;
    marey_vec3 l = r->light_dir;
    float P[4] = {0, 1, 0, -g}, L[4] = {l.x, l.y, l.z, 0};
    float dot = P[1] * L[1];
    marey_mat4 S;
    for (int c = 0; c < 4; c++)
        for (int rr = 0; rr < 4; rr++) S.m[c * 4 + rr] = (c == rr ? dot : 0) - L[rr] * P[c];
    marey_mat4 lift = marey_mat4_translation(marey_vec3_make(0, 1e-4f * r->settings.grid_spacing, 0));
    return marey_mat4_mul(lift, S);
}

/* Per-vertex tangents for a normal map: each triangle's tangent and bitangent from its
 * positions and uvs (Lengyel's method), summed (weighted by the triangle's uv-space
 * area, as the unnormalised solution is) at its three vertices, then made orthogonal to
 * the vertex normal (Gram-Schmidt), with w = ±1 the handedness of (n, t, b), b pointing
 * towards decreasing v (glTF's green channel points up the image). MikkTSpace
 * differs in weighting by the corner angle and in splitting vertices where the tangent
 * frame is discontinuous; on a continuous uv layout the two agree up to that weighting.
 * acc: 6 floats per vertex of scratch. */
static void compute_tangents(const float *pos, const float *nrm, const float *uv, uint32_t n,
                             const uint32_t *idx, uint32_t index_count, float *acc, float *out)
{
    memset(acc, 0, sizeof(float) * 6 * n);
    for (uint32_t t = 0; t + 2 < index_count; t += 3) {
        uint32_t v[3] = {idx[t], idx[t + 1], idx[t + 2]};
        const float *p0 = pos + 3 * v[0], *p1 = pos + 3 * v[1], *p2 = pos + 3 * v[2];
        const float *w0 = uv + 2 * v[0], *w1 = uv + 2 * v[1], *w2 = uv + 2 * v[2];
        float e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]};
        float e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
        float s1 = w1[0] - w0[0], t1 = w1[1] - w0[1], s2 = w2[0] - w0[0], t2 = w2[1] - w0[1];
        float det = s1 * t2 - s2 * t1;
        if (!(fabsf(det) > 1e-20f)) continue;
        float sign = det > 0 ? 1.0f : -1.0f; /* |det| weighting: the sums without 1/det */
        float sd[3], td[3];
        for (int k = 0; k < 3; k++) {
            sd[k] = sign * (t2 * e1[k] - t1 * e2[k]);
            td[k] = sign * (s1 * e2[k] - s2 * e1[k]);
        }
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < 3; k++) {
                acc[6 * v[c] + k] += sd[k];
                acc[6 * v[c] + 3 + k] += td[k];
            }
    }
    for (uint32_t i = 0; i < n; i++) {
        const float *nn = nrm + 3 * i, *tt = acc + 6 * i, *bb = acc + 6 * i + 3;
        float d = nn[0] * tt[0] + nn[1] * tt[1] + nn[2] * tt[2];
        float x[3] = {tt[0] - nn[0] * d, tt[1] - nn[1] * d, tt[2] - nn[2] * d};
        float l = sqrtf(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        float *o = out + 4 * i;
        if (!(l > 1e-20f)) {
            /* no uv gradient here: any unit vector orthogonal to the normal */
            float a[3] = {fabsf(nn[0]) < 0.9f ? 1.0f : 0.0f, fabsf(nn[0]) < 0.9f ? 0.0f : 1.0f, 0.0f};
            float e = nn[0] * a[0] + nn[1] * a[1];
            x[0] = a[0] - nn[0] * e, x[1] = a[1] - nn[1] * e, x[2] = -nn[2] * e;
            l = sqrtf(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
            if (!(l > 1e-20f)) x[0] = 1, x[1] = 0, x[2] = 0, l = 1;
        }
        o[0] = x[0] / l, o[1] = x[1] / l, o[2] = x[2] / l;
        float c[3] = {nn[1] * o[2] - nn[2] * o[1], nn[2] * o[0] - nn[0] * o[2], nn[0] * o[1] - nn[1] * o[0]};
        /* glTF's v runs down the image, and its bitangent (n × t) w points up it: towards
         * decreasing v, against the accumulated ∂p/∂v */
        o[3] = c[0] * bb[0] + c[1] * bb[1] + c[2] * bb[2] > 0 ? -1.0f : 1.0f;
    }
}

/* Uploads `count` vertices of `comps` floats to buffer `vbo` as attribute `loc`, or, with
 * data NULL, disables the attribute (its constant value then applies). */
static void vertex_attribute(GLuint vbo, GLuint loc, int comps, const float *data, uint32_t count)
{
    if (!data) {
        glDisableVertexAttribArray(loc);
        return;
    }
    glBindBuffer(GL_ARRAY_BUFFER, vbo);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(sizeof(float) * (size_t)comps * count), data, GL_STREAM_DRAW);
    glEnableVertexAttribArray(loc);
    glVertexAttribPointer(loc, comps, GL_FLOAT, GL_FALSE, 0, 0);
}

/* Whether the material reads texture coordinate set k through any of its maps. */
static bool uses_texcoord(const marey_render_material *m, uint32_t k)
{
    const marey_render_texture_ref *maps[MAP_COUNT];
    material_maps(m, maps);
    for (int i = 0; i < MAP_COUNT; i++)
        if (maps[i]->texture && (maps[i]->texcoord == 1) == (k == 1)) return true;
    return false;
}

/* The face culling of a material: single-sided ones lose their back faces. */
static void set_culling(const marey_render_material *m, bool on)
{
    if (on && !m->double_sided) {
        glEnable(GL_CULL_FACE);
        glCullFace(GL_BACK);
    } else {
        glDisable(GL_CULL_FACE);
    }
}

marey_result marey_render_mesh(marey_renderer *r, const marey_draw_mesh *mesh, marey_error *error)
{
    if (!r || !r->in_frame) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: no frame begun");
    if (r->overlay) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: no meshes in the overlay pass");
    if (!mesh || !mesh->positions || mesh->vertex_count == 0) return MAREY_OK;
    uint32_t n = mesh->vertex_count;
    if (mesh->indices)
        for (uint32_t i = 0; i < mesh->index_count; i++)
            if (mesh->indices[i] >= n)
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                   "render: index %u at %u is past the %u vertices", mesh->indices[i],
                                   i, n);
    size_t ps = mesh->position_stride ? mesh->position_stride : 12;
    size_t ns = mesh->normal_stride ? mesh->normal_stride : 12;
    uint32_t index_count = mesh->indices ? mesh->index_count - mesh->index_count % 3 : n - n % 3;
    if (index_count == 0) return MAREY_OK;
    static const float white[4] = {1, 1, 1, 1};
    /* without a material, vertex colours replace `color` */
    const marey_render_material plain = plain_material(mesh->colors ? white : mesh->color);
    const marey_render_material *mat = mesh->material ? mesh->material : &plain;
    marey_render_style style = r->settings.style;
    const bool textured = style != MAREY_STYLE_WIRE;
    const float *uv0 = textured && uses_texcoord(mat, 0) ? mesh->texcoords : NULL;
    const float *uv1 = textured && uses_texcoord(mat, 1) ? mesh->texcoords1 : NULL;
    const float *normal_uv = mat->normal_texture.texcoord == 1 ? uv1 : uv0;
    const bool tangents = style == MAREY_STYLE_SHADED && mat->normal_texture.texture && !mat->unlit &&
                          (mesh->tangents || normal_uv);
    /* Packed copies: positions, normals; tangents (with 6 floats of accumulators). */
    float *buf = scratch_floats(r, (size_t)n * (tangents && !mesh->tangents ? 16 : 6));
    if (!buf) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    float *pos = buf, *nrm = buf + (size_t)n * 3;
    for (uint32_t i = 0; i < n; i++) memcpy(pos + 3 * i, (const char *)mesh->positions + i * ps, 12);
    if (mesh->normals)
        for (uint32_t i = 0; i < n; i++) memcpy(nrm + 3 * i, (const char *)mesh->normals + i * ns, 12);
    else
        compute_normals(pos, 12, n, mesh->indices, mesh->index_count, nrm);
    const marey_render_material own = plain_material(mesh->color);
    const float *base = mesh->material ? mat->base_color : own.base_color; /* the wire colour */
    uint32_t *idx = NULL;
    if (mesh->indices) {
        idx = (uint32_t *)mesh->indices;
    } else {
        idx = scratch_uints(r, index_count);
        if (!idx) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        for (uint32_t i = 0; i < index_count; i++) idx[i] = i;
    }
    const float *tan = NULL;
    if (tangents && mesh->tangents) {
        tan = mesh->tangents;
    } else if (tangents) {
        float *t = buf + (size_t)n * 6, *acc = buf + (size_t)n * 10;
        /* normals and uvs rotate with the model matrix alike: tangents in model space */
        compute_tangents(pos, nrm, normal_uv, n, idx, index_count, acc, t);
        tan = t;
    }
    glBindVertexArray(r->vao);
    vertex_attribute(r->vbo[0], 0, 3, pos, n);
    vertex_attribute(r->vbo[1], 1, 3, nrm, n);
    vertex_attribute(r->vbo[2], 2, 4, textured ? mesh->colors : NULL, n);
    if (!textured || !mesh->colors) glVertexAttrib4f(2, 1.0f, 1.0f, 1.0f, 1.0f);
    vertex_attribute(r->vbo[3], 3, 2, uv0, n);
    vertex_attribute(r->vbo[4], 4, 2, uv1, n);
    vertex_attribute(r->vbo[5], 5, 4, tan, n);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)(sizeof(uint32_t) * index_count), idx,
                 GL_STREAM_DRAW);

    marey_mat4 model = mesh->model ? *mesh->model : marey_mat4_identity();
    marey_mat3 nm = marey_mat4_normal_matrix(model);
    float opacity = mesh->opacity > 0 ? mesh->opacity : 1.0f;

    /* The planar shadow; the stencil makes each shadow pixel darken once even where
     * triangles overlap. */
    if (!r->settings.no_ground && !mesh->no_shadow && style != MAREY_STYLE_WIRE) {
        marey_mat4 S = shadow_matrix(r);
        float shadow_color[4] = {0.05f, 0.05f, 0.08f, 0.28f * opacity};
        if (set_mesh_uniforms(r, model.m, nm.m, S.m, 0, 2, shadow_color, 1.0f, mat, false, error) != MAREY_OK)
            return MAREY_ERROR_GPU;
        glEnable(GL_STENCIL_TEST);
        glStencilFunc(GL_EQUAL, 0, 0xff);
        glStencilOp(GL_KEEP, GL_KEEP, GL_INCR);
        glDepthMask(GL_FALSE);
        glDrawElements(GL_TRIANGLES, (GLsizei)index_count, GL_UNSIGNED_INT, 0);
        glDepthMask(GL_TRUE);
        glDisable(GL_STENCIL_TEST);
        glClear(GL_STENCIL_BUFFER_BIT);
    }

    if (style == MAREY_STYLE_WIRE) {
        /* Hidden-line wireframe: the surface fills the depth buffer only (pushed back a
         * little), then the edges are drawn as screen-space lines. */
        marey_render_material flat = plain;
        if (set_mesh_uniforms(r, model.m, nm.m, NULL, 0, 2, NULL, 1.0f, &flat, false, error) != MAREY_OK)
            return MAREY_ERROR_GPU;
        glColorMask(GL_FALSE, GL_FALSE, GL_FALSE, GL_FALSE);
        glEnable(GL_POLYGON_OFFSET_FILL);
        glPolygonOffset(2.0f, 2.0f);
        glDrawElements(GL_TRIANGLES, (GLsizei)index_count, GL_UNSIGNED_INT, 0);
        glDisable(GL_POLYGON_OFFSET_FILL);
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
        glBindVertexArray(0);
        uint32_t tris = index_count / 3;
        float *pts = scratch_line_points(r, (size_t)18 * tris);
        if (!pts) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        for (uint32_t t = 0; t < tris; t++)
            for (int e = 0; e < 3; e++) {
                uint32_t a = idx[3 * t + e], b = idx[3 * t + (e + 1) % 3];
                marey_vec3 pa = marey_mat4_transform_point(model, marey_vec3_make(pos[3 * a], pos[3 * a + 1], pos[3 * a + 2]));
                marey_vec3 pb = marey_mat4_transform_point(model, marey_vec3_make(pos[3 * b], pos[3 * b + 1], pos[3 * b + 2]));
                float *o = pts + 18 * (size_t)t + 6 * e;
                o[0] = pa.x, o[1] = pa.y, o[2] = pa.z, o[3] = pb.x, o[4] = pb.y, o[5] = pb.z;
            }
        float wc[4] = {base[0] * 0.5f, base[1] * 0.5f, base[2] * 0.5f, opacity};
        return marey_render_lines(r, pts, tris * 3, wc, 1.2f, false, error);
    }

    if (style == MAREY_STYLE_INK) {
        /* Outline: the surface pushed out along its screen-space normals by a constant
         * width and drawn in ink behind the fill (an "inverted hull" that does not
         * depend on the triangles' winding: the depth offset keeps it behind). */
        static const float ink[4] = {0.05f, 0.04f, 0.04f, 1.0f};
        float ink_a[4] = {ink[0], ink[1], ink[2], opacity};
        if (set_mesh_uniforms(r, model.m, nm.m, NULL, 1.8f, 2, ink_a, 1.0f, mat, false, error) != MAREY_OK)
            return MAREY_ERROR_GPU;
        glEnable(GL_POLYGON_OFFSET_FILL);
        glPolygonOffset(4.0f, 64.0f);
        glDrawElements(GL_TRIANGLES, (GLsizei)index_count, GL_UNSIGNED_INT, 0);
        glDisable(GL_POLYGON_OFFSET_FILL);
    }
    if (set_mesh_uniforms(r, model.m, nm.m, NULL, 0, surface_mode(style, mat), NULL, opacity, mat, tan != NULL,
                          error) != MAREY_OK)
        return MAREY_ERROR_GPU;
    set_culling(mat, true);
    draw_translucent_aware(opacity, index_count);
    set_culling(mat, false);
    glBindVertexArray(0);
    return MAREY_OK;
}

marey_result marey_render_skinned_create(marey_renderer *r, const marey_skin_gpu_mesh *mesh,
                                         marey_skin_gpu **out, marey_error *error)
{
    if (!r) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: no renderer");
    make_current(r);
    /* Creation may happen in the middle of a frame: keep the frame's framebuffer bound. */
    GLint bound = 0;
    glGetIntegerv(GL_FRAMEBUFFER_BINDING, &bound);
    marey_result res = mareyi_skin_gpu_create_current(mesh, out, error);
    glBindFramebuffer(GL_FRAMEBUFFER, (GLuint)bound);
    return res;
}

void marey_render_skinned_destroy(marey_renderer *r, marey_skin_gpu *mesh)
{
    if (!r || !mesh) return;
    make_current(r);
    marey_skin_gpu_destroy(mesh);
}

/* The skinned program of a skinning method, fragment mode and MASK choice, made on first use. */
static skinned_program *skinned_program_of(marey_renderer *r, int which, int mode, bool mask, marey_error *error)
{
    skinned_program *sp = &r->skinned[which][mode][mask];
    if (sp->id) return sp;
    char defines[128];
    snprintf(defines, sizeof defines, "#define MAREY_SKINNED 1\n#define MAREY_MODE %d\n%s", mode,
             mask ? "#define MAREY_ALPHA_MASK 1\n" : "");
    sp->id = mareyi_gl_program_defines(which ? mareyi_shader_skin_dqs_vert : mareyi_shader_skin_lbs_vert,
                                       mareyi_shader_mesh_frag, defines, error);
    if (!sp->id) return NULL;
    sp->view_projection = glGetUniformLocation(sp->id, "u_view_projection");
    surface_locations(sp->id, &sp->s);
    return sp;
}

marey_result marey_render_skinned(marey_renderer *r, const marey_draw_skinned *d, marey_error *error)
{
    if (!r || !r->in_frame) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: no frame begun");
    if (r->overlay) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: no meshes in the overlay pass");
    if (!d || !d->mesh || !d->indices || d->index_count < 3)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: skinned draw without a mesh or triangles");
    if (r->settings.style == MAREY_STYLE_WIRE)
        return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                           "the wire style needs the posed vertices: skin on the CPU for it");
    int which = d->method == MAREY_SKINNING_DQS ? 1 : 0;
    const marey_render_material plain = plain_material(d->color);
    const marey_render_material *mat = d->material ? d->material : &plain;
    bool mask = mat->alpha_mode == MAREY_ALPHA_MASK;
    const int mode = surface_mode(r->settings.style, mat);
    const bool shadow = !r->settings.no_ground && !d->no_shadow;
    skinned_program *sp = skinned_program_of(r, which, mode, mask, error);
    skinned_program *ss = shadow ? skinned_program_of(r, which, 2, mask, error) : NULL;
    if (!sp || (shadow && !ss)) return MAREY_ERROR_GPU;
    glUseProgram(sp->id);
    mareyi_skin_gpu_bind(d->mesh, sp->id, d->method, d->matrices, d->dualquats, d->stretch, d->morph_weights);
    /* The constant colour of a mesh without vertex colours (an attribute's constant value
     * is context state, not the vertex array's). */
    glVertexAttrib4f(8, 1.0f, 1.0f, 1.0f, 1.0f);
    uint32_t count = d->index_count - d->index_count % 3;
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)(sizeof(uint32_t) * count), d->indices, GL_STREAM_DRAW);
    float opacity = d->opacity > 0 ? d->opacity : 1.0f;
    if (shadow) {
        /* The planar shadow of marey_render_mesh, folded into the view-projection. */
        marey_mat4 S = shadow_matrix(r);
        marey_mat4 vps = marey_mat4_mul(r->view_proj, S);
        float shadow_color[4] = {0.05f, 0.05f, 0.08f, 0.28f * opacity};
        glUseProgram(ss->id);
        mareyi_skin_gpu_bind(d->mesh, ss->id, d->method, d->matrices, d->dualquats, d->stretch, d->morph_weights);
        glUniformMatrix4fv(ss->view_projection, 1, GL_FALSE, vps.m);
        set_surface(r, &ss->s, 2, shadow_color, 1.0f, mat, false);
        glEnable(GL_STENCIL_TEST);
        glStencilFunc(GL_EQUAL, 0, 0xff);
        glStencilOp(GL_KEEP, GL_KEEP, GL_INCR);
        glDepthMask(GL_FALSE);
        glDrawElements(GL_TRIANGLES, (GLsizei)count, GL_UNSIGNED_INT, 0);
        glDepthMask(GL_TRUE);
        glDisable(GL_STENCIL_TEST);
        glClear(GL_STENCIL_BUFFER_BIT);
    }
    glUseProgram(sp->id); /* its skinning uniforms set above, the mesh's vertex array still bound */
    glUniformMatrix4fv(sp->view_projection, 1, GL_FALSE, r->view_proj.m);
    set_surface(r, &sp->s, mode, NULL, opacity, mat, false);
    set_culling(mat, true);
    draw_translucent_aware(opacity, count);
    set_culling(mat, false);
    glBindVertexArray(0);
    GLenum e = glGetError();
    if (e != GL_NO_ERROR) return mareyi_fail(error, MAREY_ERROR_GPU, "OpenGL error 0x%x drawing a skinned mesh", e);
    return MAREY_OK;
}

/* verts: quad_count × 4 corners × (p0 xyz, p1 xyz, corner xy) expanded to 6 vertices. */
static marey_result draw_quads(marey_renderer *r, const float *verts, uint32_t quad_count,
                               const float color[4], float width, bool round, bool on_top)
{
    glBindVertexArray(r->vao);
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo[0]);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(sizeof(float) * 8 * 6 * (size_t)quad_count), verts,
                 GL_STREAM_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 32, (void *)0);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 32, (void *)12);
    glEnableVertexAttribArray(2);
    glVertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, 32, (void *)24);
    for (GLuint loc = 3; loc < 6; loc++) glDisableVertexAttribArray(loc); /* a mesh's texcoords, tangents */
    glUseProgram(r->line.id);
    glUniformMatrix4fv(r->line.view_proj, 1, GL_FALSE, r->view_proj.m);
    glUniform2f(r->line.viewport, (float)r->width, (float)r->height);
    glUniform1f(r->line.width, width);
    glUniform1i(r->line.round, round ? 1 : 0);
    glUniform4fv(r->line.color, 1, color);
    if (on_top) glDisable(GL_DEPTH_TEST);
    glDrawArrays(GL_TRIANGLES, 0, (GLsizei)(6 * quad_count));
    if (on_top) glEnable(GL_DEPTH_TEST);
    glBindVertexArray(0);
    return MAREY_OK;
}

static marey_result emit_quads(marey_renderer *r, const float *points, uint32_t count, bool dots,
                               const float color[4], float width, bool on_top, marey_error *error)
{
    if (!r || !r->in_frame) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: no frame begun");
    if (!points || !count) return MAREY_OK;
    const uint32_t batch = QUAD_BATCH;
    float *v = r->quads;
    static const float corners[6][2] = {{0, -1}, {1, -1}, {1, 1}, {0, -1}, {1, 1}, {0, 1}};
    for (uint32_t start = 0; start < count; start += batch) {
        uint32_t m = count - start < batch ? count - start : batch;
        for (uint32_t s = 0; s < m; s++) {
            const float *p0 = dots ? points + 3 * (size_t)(start + s) : points + 6 * (size_t)(start + s);
            const float *p1 = dots ? p0 : p0 + 3;
            for (int k = 0; k < 6; k++) {
                float *o = v + (size_t)(s * 6 + (uint32_t)k) * 8;
                memcpy(o, p0, 12);
                memcpy(o + 3, p1, 12);
                o[6] = corners[k][0];
                o[7] = corners[k][1];
            }
        }
        draw_quads(r, v, m, color, width, dots, on_top);
    }
    return MAREY_OK;
}

marey_result marey_render_lines(marey_renderer *r, const float *points, uint32_t segment_count,
                                const float color[4], float width_px, bool on_top, marey_error *error)
{
    return emit_quads(r, points, segment_count, false, color, width_px > 0 ? width_px : 1.0f, on_top,
                      error);
}

marey_result marey_render_points(marey_renderer *r, const float *points, uint32_t count,
                                 const float color[4], float size_px, bool on_top, marey_error *error)
{
    return emit_quads(r, points, count, true, color, size_px > 0 ? size_px : 4.0f, on_top, error);
}

float marey_render_depth(const marey_renderer *r, marey_vec3 p)
{
    return r ? marey_vec3_dot(marey_vec3_sub(p, r->eye), r->forward) : 0.0f;
}

marey_result marey_render_end(marey_renderer *r, uint8_t *rgba, marey_error *error)
{
    if (!r || !r->in_frame) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: no frame begun");
    r->in_frame = false;
    r->overlay = false;
    glEnable(GL_DEPTH_TEST);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, r->fbo_ms);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, r->fbo);
    glBlitFramebuffer(0, 0, (GLint)r->width, (GLint)r->height, 0, 0, (GLint)r->width,
                      (GLint)r->height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    if (r->current) {
        /* Into the caller's framebuffer 0 (the window's back buffer), which may differ in
         * format and multisampling: a plain copy of the resolved picture, so the window
         * shows exactly what an offscreen renderer would read back. */
        glBindFramebuffer(GL_READ_FRAMEBUFFER, r->fbo);
        glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
        glBlitFramebuffer(0, 0, (GLint)r->width, (GLint)r->height, 0, 0, (GLint)r->width,
                          (GLint)r->height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    }
    glBindFramebuffer(GL_READ_FRAMEBUFFER, r->fbo);
    if (!rgba) {
        GLenum e = glGetError();
        return e == GL_NO_ERROR ? MAREY_OK : mareyi_fail(error, MAREY_ERROR_GPU, "OpenGL error 0x%x", e);
    }
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, (GLsizei)r->width, (GLsizei)r->height, GL_RGBA, GL_UNSIGNED_BYTE, rgba);
    GLenum e = glGetError();
    if (e != GL_NO_ERROR) return mareyi_fail(error, MAREY_ERROR_GPU, "OpenGL error 0x%x", e);
    /* GL's rows go bottom to top; images go top to bottom. */
    size_t row = (size_t)r->width * 4;
    uint8_t *tmp = r->row;
    for (uint32_t y = 0; y < r->height / 2; y++) {
        uint8_t *a = rgba + y * row, *b = rgba + (r->height - 1 - y) * row;
        memcpy(tmp, a, row);
        memcpy(a, b, row);
        memcpy(b, tmp, row);
    }
    /* The background alpha is opaque; keep the image opaque for every viewer. */
    for (size_t i = 0; i < (size_t)r->width * r->height; i++) rgba[i * 4 + 3] = 255;
    return MAREY_OK;
}

marey_result marey_renderer_resize(marey_renderer *r, uint32_t width, uint32_t height,
                                   marey_error *error)
{
    if (!r || !r->current || r->in_frame)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "render: only a renderer on the caller's context, between frames, is resized");
    if (!width || !height || width > 16384 || height > 16384)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "image size %ux%u is out of range",
                           width, height);
    if (width != r->width) {
        uint8_t *row = marey_realloc(&r->allocator, r->row, (size_t)r->width * 4, (size_t)width * 4);
        if (!row) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        r->row = row;
    }
    r->width = width;
    r->height = height;
    GLenum st1, st2;
    allocate_targets(r, &st1, &st2);
    if (st1 != GL_FRAMEBUFFER_COMPLETE || st2 != GL_FRAMEBUFFER_COMPLETE)
        return mareyi_fail(error, MAREY_ERROR_GPU, "offscreen framebuffer incomplete (0x%x, 0x%x)", st1, st2);
    return MAREY_OK;
}

marey_result marey_render_overlay_begin(marey_renderer *r, marey_error *error)
{
    if (!r) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "render: no renderer");
    if (!r->in_frame) {
        /* Over the picture just finished, still in the multisampled target. */
        make_current(r);
        glBindFramebuffer(GL_FRAMEBUFFER, r->fbo_ms);
        glViewport(0, 0, (GLsizei)r->width, (GLsizei)r->height);
        glEnable(GL_BLEND);
        glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
        r->in_frame = true;
    }
    /* Pixels to clip space: x' = 2x/w − 1, y' = 1 − 2y/h (y down, as images go), z' = 0. */
    memset(&r->view_proj, 0, sizeof r->view_proj);
    r->view_proj.m[0] = 2.0f / (float)r->width;
    r->view_proj.m[5] = -2.0f / (float)r->height;
    r->view_proj.m[12] = -1.0f;
    r->view_proj.m[13] = 1.0f;
    r->view_proj.m[15] = 1.0f;
    glDisable(GL_DEPTH_TEST);
    r->overlay = true;
    return MAREY_OK;
}
