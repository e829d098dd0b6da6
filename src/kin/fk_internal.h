/* Forward-kinematics kernels: the scalar reference and the SIMD variants, which the
 * public functions pick from at run time. Not installed. */
#ifndef MAREYI_FK_INTERNAL_H
#define MAREYI_FK_INTERNAL_H

#include "marey/kinematics.h"

#include <stdbool.h>

/* The column-major 3x4 matrix T R S of a transform (columns: R S's three, then T). */
void mareyi_fk_trs_affine(const marey_transform *x, float m[12]);

/* The same contract as marey_fk_local_to_model; `parents` is skeleton.parents. */
void mareyi_fk_local_to_model_scalar(const int32_t *parents, const marey_transform *local,
                                     const marey_mat4 *root, uint32_t begin, uint32_t end,
                                     marey_mat4 *model);
void mareyi_fk_skin_matrices_scalar(const marey_mat4 *model, const uint32_t *joints,
                                    const marey_mat4 *inverse_bind, uint32_t count,
                                    marey_mat4 *out);

/* AVX2 + FMA variants (fk_avx2.c); call them only at the AVX2 SIMD level or above
 * (src/core/cpu.h). Not built under MAREY_NO_SIMD. */
void mareyi_fk_local_to_model_avx2(const int32_t *parents, const marey_transform *local,
                                   const marey_mat4 *root, uint32_t begin, uint32_t end,
                                   marey_mat4 *model);
void mareyi_fk_skin_matrices_avx2(const marey_mat4 *model, const uint32_t *joints,
                                  const marey_mat4 *inverse_bind, uint32_t count,
                                  marey_mat4 *out);

/* The AVX-512 variant (fk_avx512.c); call it only at the AVX-512 level. */
void mareyi_fk_local_to_model_avx512(const int32_t *parents, const marey_transform *local,
                                     const marey_mat4 *root, uint32_t begin, uint32_t end,
                                     marey_mat4 *model);

#endif
