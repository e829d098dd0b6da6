/* marey/skin_gpu.h — skinning in a vertex shader, read back through transform feedback
 * (marey-render: needs EGL and OpenGL ES 3). */
#ifndef MAREY_SKIN_GPU_H
#define MAREY_SKIN_GPU_H

#include "marey/core.h"
#include "marey/math.h"
#include "marey/morph.h"
#include "marey/skin.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- GPU skinning (OpenGL ES 3 through EGL, transform feedback) ------------------------
 * The shaders are shaders/skin_lbs_vert.glsl and shaders/skin_dqs_vert.glsl; their
 * interface is documented in docs/skinning.md. A marey_skin_gpu owns a headless context
 * and one mesh uploaded once; each run uploads the palette (and morph weights), draws
 * the vertices as points with rasterisation off, and reads the captured world-space
 * positions (and normals) back. */
typedef struct marey_skin_gpu_mesh {
    uint32_t vertex_count;
    const float *positions;     /* vertex_count × 3 */
    const float *normals;       /* vertex_count × 3, or NULL */
    uint32_t influence_count;   /* 0 (unskinned: identity), 1..8 */
    const uint16_t *joints;     /* vertex_count × influence_count */
    const float *weights;       /* vertex_count × influence_count, float */
    uint32_t joint_count;       /* palette size */
    uint32_t target_count;      /* morph targets, dense (NULL deltas count as zero) */
    const marey_morph_target *targets;
    /* Carried to the fragment stage when drawn by a renderer (marey_render_skinned), unused
     * by marey_skin_gpu_run: vertex_count × 2 texcoords of sets 0 and 1 and × 4 linear RGBA
     * colours, each NULL when absent. */
    const float *texcoords, *texcoords1, *colors;
} marey_skin_gpu_mesh;

typedef struct marey_skin_gpu marey_skin_gpu;
/* MAREY_ERROR_NO_DEVICE when no EGL/GLES 3 device can be opened. */
MAREY_API marey_result marey_skin_gpu_create(const marey_skin_gpu_mesh *mesh,
                                             marey_skin_gpu **out, marey_error *error);
MAREY_API void marey_skin_gpu_destroy(marey_skin_gpu *gpu);
/* palette: job-style, matrices (LBS) or dualquats (+ stretch or NULL) (DQS), joint_count
 * entries; morph_weights: target_count floats or NULL (all 0). out_normals may be NULL. */
MAREY_API marey_result marey_skin_gpu_run(marey_skin_gpu *gpu, marey_skinning_method method,
                                          const marey_mat4 *matrices,
                                          const marey_dualquat *dualquats,
                                          const marey_mat3 *stretch, const float *morph_weights,
                                          float *out_positions, float *out_normals,
                                          marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_SKIN_GPU_H */
