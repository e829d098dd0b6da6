/* GPU skinning inside another module's GL context: the renderer draws skinned meshes
 * with the skinning vertex shaders as its vertex stage. */
#ifndef MAREYI_SKIN_GPU_INTERNAL_H
#define MAREYI_SKIN_GPU_INTERNAL_H

#include "gl_internal.h"
#include "marey/skin.h"

/* Uploads the mesh into the CURRENT context (no context of its own, no programs).
 * Destroy it with marey_skin_gpu_destroy while that context is current. */
marey_result mareyi_skin_gpu_create_current(const marey_skin_gpu_mesh *mesh, marey_skin_gpu **out,
                                            marey_error *error);
/* With `program` in use (skin_lbs_vert or skin_dqs_vert as its vertex stage): uploads the
 * palette and morph weights, sets the skinning uniforms and binds the vertex array. The
 * caller then sets u_view_projection and its fragment uniforms and draws. */
void mareyi_skin_gpu_bind(marey_skin_gpu *g, GLuint program, marey_skinning_method method,
                          const marey_mat4 *matrices, const marey_dualquat *dualquats,
                          const marey_mat3 *stretch, const float *morph_weights);

#endif
