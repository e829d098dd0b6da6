/* Random skinned meshes for the skinning kernels' tests (test_skin.c, test_skin_rigid.c,
 * test_skin_order.c): a 64-bit LCG (Knuth's MMIX constants) for reproducible data, a mesh
 * of positions in [-2, 2)³, unit normals, unit tangents orthogonal to them with the
 * handedness alternating ±1, C influences per vertex on random joints with normalised
 * weights, and those weights quantised to 8 and 16 bits; and a job on such a mesh.
 *
 * Header-only (static functions): define SKIN_MESH_SEED, the generator's start, before
 * including it after test_common.h. */
#ifndef MAREY_TEST_SKIN_MESH_H
#define MAREY_TEST_SKIN_MESH_H

#include "test_common.h"

#include "marey/skin.h"

#include <stdlib.h>
#include <string.h>

#ifndef SKIN_MESH_SEED
#error "define SKIN_MESH_SEED before including skin_mesh.h"
#endif

static uint64_t rng_state = SKIN_MESH_SEED;
static float frand(void) /* [0, 1) */
{
    rng_state = rng_state * 6364136223846793005ULL + 1442695040888963407ULL;
    return (float)((rng_state >> 40) & 0xFFFFFF) / 16777216.0f;
}
static float srand1(void) { return 2.0f * frand() - 1.0f; }

typedef struct mesh {
    uint32_t n, C;
    float *pos, *nrm, *tan;
    uint16_t *joints;
    float *weights;
    uint8_t *w8;
    uint16_t *w16;
} mesh;

/* n vertices of C influences each on joints 0 .. joints - 1. */
static mesh make_mesh(uint32_t n, uint32_t C, uint32_t joints)
{
    mesh m = {n, C, malloc(12 * (size_t)n), malloc(12 * (size_t)n), malloc(16 * (size_t)n),
              malloc(2 * (size_t)n * C), malloc(4 * (size_t)n * C), malloc((size_t)n * C), malloc(2 * (size_t)n * C)};
    for (uint32_t v = 0; v < n; v++) {
        for (int c = 0; c < 3; c++) m.pos[3 * v + c] = 2 * srand1();
        marey_vec3 nn = marey_vec3_normalize(marey_vec3_make(srand1(), srand1(), srand1() + 0.1f));
        memcpy(m.nrm + 3 * v, &nn, 12);
        marey_vec3 tt = marey_vec3_normalize(marey_vec3_cross(nn, marey_vec3_make(0.3f, 1, 0.2f)));
        memcpy(m.tan + 4 * v, &tt, 12);
        m.tan[4 * v + 3] = (v & 1) ? 1.0f : -1.0f;
        for (uint32_t k = 0; k < C; k++) {
            m.joints[v * C + k] = (uint16_t)((uint32_t)(frand() * (float)joints) % joints);
            m.weights[v * C + k] = frand() + 0.01f;
        }
    }
    marey_skin_weights_normalize(m.weights, n, C, NULL);
    assert_int_equal(marey_skin_weights_quantize(m.weights, n, C, 8, m.w8, NULL), MAREY_OK);
    assert_int_equal(marey_skin_weights_quantize(m.weights, n, C, 16, m.w16, NULL), MAREY_OK);
    return m;
}

/* A job on m's streams and float weights, with the palettes and outputs given (NULL
 * outputs: not computed). */
static inline marey_skin_job mesh_job(const mesh *m, const marey_mat4 *mats, const marey_dualquat *dqs,
                                      uint32_t joint_count, float *op, float *on, float *ot)
{
    marey_skin_job j = {0};
    j.vertex_count = m->n;
    j.influence_count = m->C;
    j.joints = m->joints;
    j.weights = m->weights;
    j.joint_count = joint_count;
    j.matrices = mats;
    j.dualquats = dqs;
    j.in_positions = m->pos;
    j.in_normals = m->nrm;
    j.in_tangents = m->tan;
    j.out_positions = op;
    j.out_normals = on;
    j.out_tangents = ot;
    return j;
}

static void free_mesh(mesh *m)
{
    free(m->pos);
    free(m->nrm);
    free(m->tan);
    free(m->joints);
    free(m->weights);
    free(m->w8);
    free(m->w16);
}

#endif
