/* GPU skinning through OpenGL ES 3 transform feedback (marey/skin.h, docs/skinning.md).
 *
 * The mesh is uploaded once: positions, normals, 8 joint slots (uint16, integer
 * attributes) and 8 weight slots (float) per vertex, padded with joint 0 / weight 0, and
 * the morph deltas in an RGBA32F texture (2 texels per target and vertex). Each run
 * writes the palette into an RGBA32F texture (LBS: 3 texels per joint, the rows of M_j;
 * DQS: 2 texels, real and dual; plus 3 per joint of stretch columns), draws the vertices as
 * points with GL_RASTERIZER_DISCARD, captures v_position and v_normal (interleaved) and
 * maps the buffer back. Textures rather than a uniform block: a uniform block is only
 * guaranteed 16 KiB (256 matrices), a texture holds any skeleton. */
#include "gl_internal.h"
#include "internal.h"
#include "marey/skin.h"
#include "marey/skin_gpu.h"
#include "skin_gpu_internal.h"

#include <stdlib.h>
#include <string.h>

extern const char mareyi_shader_skin_lbs_vert[];
extern const char mareyi_shader_skin_dqs_vert[];
extern const char mareyi_shader_skin_frag[];

#define MAX_TARGETS 64
#define TEX_WIDTH 1024

struct marey_skin_gpu {
    EGLDisplay display;
    EGLContext context; /* EGL_NO_CONTEXT: created in the caller's context (the renderer) */
    GLuint program[2];
    GLuint vao, buffers[7], feedback; /* positions, normals, joints, weights, uv0, uv1, colours */
    GLuint tex_palette, tex_stretch, tex_morph;
    GLuint fbo, rbo; /* 1x1: a surfaceless context has no complete default framebuffer, and
                        a draw needs one even with rasterisation off */
    uint32_t vertex_count, influence_count, joint_count, target_count;
    int palette_height, stretch_height, morph_width, morph_height;
    bool has_normals;
    float *staging; /* TEX_WIDTH × palette_height × 4 floats, reused every run */
};

static GLuint make_texture(int w, int h, const float *data)
{
    GLuint t = 0;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA32F, w, h, 0, GL_RGBA, GL_FLOAT, data);
    return t;
}

/* Memory comes from the default allocator (marey_alloc with NULL: the mesh description
 * names none). Zeroed count × size bytes, NULL on overflow or failure. */
static void *zalloc(size_t count, size_t size)
{
    if (size && count > SIZE_MAX / size) return NULL;
    void *p = marey_alloc(NULL, count * size);
    if (p) memset(p, 0, count * size);
    return p;
}

/* The palette staging buffer: TEX_WIDTH × palette_height texels of 4 floats. */
static size_t staging_bytes(const marey_skin_gpu *g)
{
    return (size_t)TEX_WIDTH * (size_t)g->palette_height * 4 * sizeof(float);
}

void marey_skin_gpu_destroy(marey_skin_gpu *g)
{
    if (!g) return;
    if (g->context != EGL_NO_CONTEXT || g->vao) {
        if (g->context != EGL_NO_CONTEXT)
            mareyi_gl_make_current(g->display, g->context);
        for (int i = 0; i < 2; i++)
            if (g->program[i]) glDeleteProgram(g->program[i]);
        glDeleteBuffers(7, g->buffers);
        glDeleteBuffers(1, &g->feedback);
        glDeleteVertexArrays(1, &g->vao);
        GLuint t[3] = {g->tex_palette, g->tex_stretch, g->tex_morph};
        glDeleteTextures(3, t);
        glDeleteFramebuffers(1, &g->fbo);
        glDeleteRenderbuffers(1, &g->rbo);
        if (g->context != EGL_NO_CONTEXT) mareyi_gl_close(g->display, g->context);
    }
    marey_free(NULL, g->staging, staging_bytes(g));
    marey_free(NULL, g, sizeof *g);
}

static marey_result gpu_new(const marey_skin_gpu_mesh *mesh, marey_skin_gpu **out, marey_error *error)
{
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out is NULL");
    *out = NULL;
    if (!mesh || !mesh->vertex_count || !mesh->positions)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "the mesh needs vertices and positions");
    if (mesh->influence_count > 8)
        return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED, "the GPU path takes up to 8 influences, not %u",
                           mesh->influence_count);
    if (mesh->influence_count && (!mesh->joints || !mesh->weights || !mesh->joint_count))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "skinned mesh without joints, weights or palette");
    if (mesh->target_count > MAX_TARGETS)
        return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED, "the GPU path takes up to %d morph targets, not %u",
                           MAX_TARGETS, mesh->target_count);
    if (mesh->target_count && !mesh->targets)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "target_count without targets");
    const size_t V = mesh->vertex_count, C = mesh->influence_count;
    for (size_t i = 0; i < V * C; i++)
        if (mesh->joints[i] >= mesh->joint_count)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "vertex %zu: joint %u >= palette size %u", i / C,
                               mesh->joints[i], mesh->joint_count);
    size_t morph_texels = 2 * V * mesh->target_count;
    if (morph_texels > (size_t)TEX_WIDTH * 2048 || 3 * (size_t)mesh->joint_count > (size_t)TEX_WIDTH * 2048)
        return mareyi_fail(error, MAREY_ERROR_LIMIT, "mesh too large for the GPU textures");

    marey_skin_gpu *g = zalloc(1, sizeof *g);
    if (!g) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "no memory");
    g->vertex_count = (uint32_t)V;
    g->influence_count = (uint32_t)C;
    g->joint_count = mesh->joint_count;
    g->target_count = mesh->target_count;
    g->has_normals = mesh->normals != NULL;
    g->display = EGL_NO_DISPLAY;
    g->context = EGL_NO_CONTEXT;
    *out = g;
    return MAREY_OK;
}

/* Every GL object of the mesh, in the current context. On failure g is destroyed. */
static marey_result upload(marey_skin_gpu *g, const marey_skin_gpu_mesh *mesh, marey_error *error)
{
    const size_t V = mesh->vertex_count, C = mesh->influence_count;
    size_t morph_texels = 2 * V * mesh->target_count;
    /* vertex data: positions, normals, 8 joints (uint16), 8 weights (float) */
    const size_t jw_count = V * 8;
    const size_t morph_count = ((morph_texels + TEX_WIDTH - 1) / TEX_WIDTH) * TEX_WIDTH * 4;
    uint16_t *jj = zalloc(jw_count, sizeof *jj);
    float *ww = zalloc(jw_count, sizeof *ww);
    float *morph = morph_texels ? zalloc(morph_count, sizeof(float)) : NULL;
    g->palette_height = (int)((3 * (size_t)(mesh->joint_count ? mesh->joint_count : 1) + TEX_WIDTH - 1) / TEX_WIDTH);
    g->stretch_height = g->palette_height;
    g->staging = zalloc(staging_bytes(g), 1);
    if (!jj || !ww || (morph_texels && !morph) || !g->staging) {
        marey_free(NULL, jj, jw_count * sizeof *jj);
        marey_free(NULL, ww, jw_count * sizeof *ww);
        marey_free(NULL, morph, morph_count * sizeof(float));
        marey_skin_gpu_destroy(g);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "no memory");
    }
    for (size_t v = 0; v < V; v++)
        for (size_t k = 0; k < C; k++) {
            jj[v * 8 + k] = mesh->joints[v * C + k];
            ww[v * 8 + k] = mesh->weights[v * C + k];
        }
    for (uint32_t t = 0; t < mesh->target_count; t++) {
        const marey_morph_target *tg = &mesh->targets[t];
        for (size_t v = 0; v < V; v++) {
            float *d = morph + 4 * 2 * ((size_t)t * V + v);
            if (tg->positions) memcpy(d, tg->positions + 3 * v, 12);
            if (tg->normals) memcpy(d + 4, tg->normals + 3 * v, 12);
        }
    }
    glGenVertexArrays(1, &g->vao);
    glBindVertexArray(g->vao);
    glGenBuffers(7, g->buffers);
    glBindBuffer(GL_ARRAY_BUFFER, g->buffers[0]);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(V * 12), mesh->positions, GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 12, (const void *)0);
    if (mesh->normals) {
        glBindBuffer(GL_ARRAY_BUFFER, g->buffers[1]);
        glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(V * 12), mesh->normals, GL_STATIC_DRAW);
        glEnableVertexAttribArray(1);
        glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, 12, (const void *)0);
    } else {
        /* No normals: a zero normal, which skins to zero, and the fragment stage then
         * lights the face by its own (flat) normal, as glTF asks (shaders/mesh_frag.glsl). */
        glDisableVertexAttribArray(1);
        glVertexAttrib3f(1, 0.0f, 0.0f, 0.0f);
    }
    glBindBuffer(GL_ARRAY_BUFFER, g->buffers[2]);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(V * 16), jj, GL_STATIC_DRAW);
    glEnableVertexAttribArray(2);
    glVertexAttribIPointer(2, 4, GL_UNSIGNED_SHORT, 16, (const void *)0);
    glEnableVertexAttribArray(3);
    glVertexAttribIPointer(3, 4, GL_UNSIGNED_SHORT, 16, (const void *)8);
    glBindBuffer(GL_ARRAY_BUFFER, g->buffers[3]);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(V * 32), ww, GL_STATIC_DRAW);
    glEnableVertexAttribArray(4);
    glVertexAttribPointer(4, 4, GL_FLOAT, GL_FALSE, 32, (const void *)0);
    glEnableVertexAttribArray(5);
    glVertexAttribPointer(5, 4, GL_FLOAT, GL_FALSE, 32, (const void *)16);
    /* For the renderer's fragment stage: texcoords (locations 6, 7) and colours (8). */
    const float *extra[3] = {mesh->texcoords, mesh->texcoords1, mesh->colors};
    for (int k = 0; k < 3; k++) {
        GLuint loc = (GLuint)(6 + k);
        GLint comps = k == 2 ? 4 : 2;
        if (!extra[k]) {
            glDisableVertexAttribArray(loc);
            continue;
        }
        glBindBuffer(GL_ARRAY_BUFFER, g->buffers[4 + k]);
        glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(V * 4 * (size_t)comps), extra[k], GL_STATIC_DRAW);
        glEnableVertexAttribArray(loc);
        glVertexAttribPointer(loc, comps, GL_FLOAT, GL_FALSE, 0, (const void *)0);
    }
    glBindVertexArray(0);
    marey_free(NULL, jj, jw_count * sizeof *jj);
    marey_free(NULL, ww, jw_count * sizeof *ww);
    glGenBuffers(1, &g->feedback);
    glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, g->feedback);
    glBufferData(GL_TRANSFORM_FEEDBACK_BUFFER, (GLsizeiptr)(V * 24), NULL, GL_STREAM_READ);
    glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, 0);
    g->tex_palette = make_texture(TEX_WIDTH, g->palette_height, NULL);
    g->tex_stretch = make_texture(TEX_WIDTH, g->stretch_height, NULL);
    g->morph_width = TEX_WIDTH;
    g->morph_height = morph_texels ? (int)((morph_texels + TEX_WIDTH - 1) / TEX_WIDTH) : 1;
    g->tex_morph = make_texture(TEX_WIDTH, g->morph_height, morph);
    marey_free(NULL, morph, morph_count * sizeof(float));
    glGenRenderbuffers(1, &g->rbo);
    glBindRenderbuffer(GL_RENDERBUFFER, g->rbo);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, 1, 1);
    glGenFramebuffers(1, &g->fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, g->fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, g->rbo);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    GLenum e = glGetError();
    if (e != GL_NO_ERROR) {
        marey_skin_gpu_destroy(g);
        return mareyi_fail(error, MAREY_ERROR_GPU, "OpenGL error 0x%x while uploading the mesh", (unsigned)e);
    }
    return MAREY_OK;
}


marey_result marey_skin_gpu_create(const marey_skin_gpu_mesh *mesh, marey_skin_gpu **out, marey_error *error)
{
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out is NULL");
    *out = NULL;
    marey_skin_gpu *g = NULL;
    marey_result r = gpu_new(mesh, &g, error);
    if (r != MAREY_OK) return r;
    r = mareyi_gl_open(&g->display, &g->context, error);
    if (r != MAREY_OK) {
        marey_free(NULL, g, sizeof *g);
        return r;
    }
    const char *varyings[2] = {"v_position", "v_normal"};
    g->program[0] = mareyi_gl_program_feedback(mareyi_shader_skin_lbs_vert, mareyi_shader_skin_frag, varyings, 2, error);
    g->program[1] = g->program[0] ? mareyi_gl_program_feedback(mareyi_shader_skin_dqs_vert, mareyi_shader_skin_frag,
                                                               varyings, 2, error)
                                  : 0;
    if (!g->program[0] || !g->program[1]) {
        marey_skin_gpu_destroy(g);
        return MAREY_ERROR_GPU;
    }
    r = upload(g, mesh, error);
    if (r == MAREY_OK) *out = g;
    return r;
}

marey_result mareyi_skin_gpu_create_current(const marey_skin_gpu_mesh *mesh, marey_skin_gpu **out,
                                            marey_error *error)
{
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out is NULL");
    *out = NULL;
    marey_skin_gpu *g = NULL;
    marey_result r = gpu_new(mesh, &g, error);
    if (r != MAREY_OK) return r;
    r = upload(g, mesh, error);
    if (r == MAREY_OK) *out = g;
    return r;
}

static void set_int(GLuint p, const char *name, int v) { glUniform1i(glGetUniformLocation(p, name), v); }

/* Uploads the palette (and stretch), sets the skinning uniforms of program p (in use)
 * and binds the mesh's vertex array. */
static void bind(marey_skin_gpu *g, GLuint p, marey_skinning_method method, const marey_mat4 *matrices,
                 const marey_dualquat *dualquats, const marey_mat3 *stretch, const float *morph_weights)
{
    const uint32_t J = g->joint_count;
    float *s = g->staging;
    bool has_stretch = false;
    if (g->influence_count) {
        if (method == MAREY_SKINNING_LBS) {
            for (uint32_t j = 0; j < J; j++)
                for (int r = 0; r < 3; r++)
                    for (int c = 0; c < 4; c++) s[(3 * (size_t)j + (size_t)r) * 4 + (size_t)c] = matrices[j].m[c * 4 + r];
        } else {
            for (uint32_t j = 0; j < J; j++) memcpy(s + 8 * (size_t)j, &dualquats[j], 32);
        }
        glActiveTexture(GL_TEXTURE0);
        glBindTexture(GL_TEXTURE_2D, g->tex_palette);
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, TEX_WIDTH, g->palette_height, GL_RGBA, GL_FLOAT, s);
        if (method == MAREY_SKINNING_DQS && stretch) {
            has_stretch = true;
            for (uint32_t j = 0; j < J; j++)
                for (int c = 0; c < 3; c++) {
                    float *t = s + (3 * (size_t)j + (size_t)c) * 4;
                    memcpy(t, stretch[j].m + 3 * c, 12);
                    t[3] = 0.0f;
                }
            glActiveTexture(GL_TEXTURE1);
            glBindTexture(GL_TEXTURE_2D, g->tex_stretch);
            glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, TEX_WIDTH, g->stretch_height, GL_RGBA, GL_FLOAT, s);
        }
    }
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, g->tex_palette);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, g->tex_stretch);
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_2D, g->tex_morph);
    set_int(p, "u_palette", 0);
    set_int(p, "u_palette_width", TEX_WIDTH);
    set_int(p, "u_stretch", 1);
    set_int(p, "u_stretch_width", TEX_WIDTH);
    set_int(p, "u_has_stretch", has_stretch);
    set_int(p, "u_influences", (int)g->influence_count);
    set_int(p, "u_morph", 2);
    set_int(p, "u_morph_width", g->morph_width);
    set_int(p, "u_morph_count", morph_weights ? (int)g->target_count : 0);
    set_int(p, "u_vertex_count", (int)g->vertex_count);
    if (morph_weights && g->target_count)
        glUniform1fv(glGetUniformLocation(p, "u_morph_weights"), (GLsizei)g->target_count, morph_weights);
    glBindVertexArray(g->vao);
}

void mareyi_skin_gpu_bind(marey_skin_gpu *g, GLuint program, marey_skinning_method method,
                          const marey_mat4 *matrices, const marey_dualquat *dualquats,
                          const marey_mat3 *stretch, const float *morph_weights)
{
    bind(g, program, method, matrices, dualquats, stretch, morph_weights);
}

marey_result marey_skin_gpu_run(marey_skin_gpu *g, marey_skinning_method method, const marey_mat4 *matrices,
                                const marey_dualquat *dualquats, const marey_mat3 *stretch,
                                const float *morph_weights, float *out_positions, float *out_normals,
                                marey_error *error)
{
    if (!g || !out_positions) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "gpu and out_positions are required");
    if (method != MAREY_SKINNING_LBS && method != MAREY_SKINNING_DQS)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "unknown method");
    if (g->influence_count && method == MAREY_SKINNING_LBS && !matrices)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "LBS needs matrices");
    if (g->influence_count && method == MAREY_SKINNING_DQS && !dualquats)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "DQS needs dual quaternions");
    if (!mareyi_gl_make_current(g->display, g->context))
        return mareyi_fail(error, MAREY_ERROR_NO_DEVICE, "cannot make the skinning context current");
    GLuint p = g->program[method == MAREY_SKINNING_DQS];
    glUseProgram(p);
    bind(g, p, method, matrices, dualquats, stretch, morph_weights);
    marey_mat4 id = marey_mat4_identity();
    glUniformMatrix4fv(glGetUniformLocation(p, "u_view_projection"), 1, GL_FALSE, id.m);
    glBindFramebuffer(GL_FRAMEBUFFER, g->fbo);
    glEnable(GL_RASTERIZER_DISCARD);
    glBindBufferBase(GL_TRANSFORM_FEEDBACK_BUFFER, 0, g->feedback);
    glBeginTransformFeedback(GL_POINTS);
    glDrawArrays(GL_POINTS, 0, (GLsizei)g->vertex_count);
    glEndTransformFeedback();
    glDisable(GL_RASTERIZER_DISCARD);
    glBindVertexArray(0);
    glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, g->feedback);
    const float *m = glMapBufferRange(GL_TRANSFORM_FEEDBACK_BUFFER, 0, (GLsizeiptr)(g->vertex_count * 24), GL_MAP_READ_BIT);
    if (!m) {
        GLenum e = glGetError();
        glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, 0);
        return mareyi_fail(error, MAREY_ERROR_GPU, "cannot read the transform feedback buffer (0x%x)", (unsigned)e);
    }
    for (uint32_t v = 0; v < g->vertex_count; v++) {
        memcpy(out_positions + 3 * (size_t)v, m + 6 * (size_t)v, 12);
        if (out_normals && g->has_normals) memcpy(out_normals + 3 * (size_t)v, m + 6 * (size_t)v + 3, 12);
    }
    glUnmapBuffer(GL_TRANSFORM_FEEDBACK_BUFFER);
    glBindBuffer(GL_TRANSFORM_FEEDBACK_BUFFER, 0);
    glBindBufferBase(GL_TRANSFORM_FEEDBACK_BUFFER, 0, 0);
    GLenum e = glGetError();
    if (e != GL_NO_ERROR) return mareyi_fail(error, MAREY_ERROR_GPU, "OpenGL error 0x%x while skinning", (unsigned)e);
    return MAREY_OK;
}
