/* Internal pieces shared by the skinning kernels (skin_ref.c, skin_simd.h) and skin.c. */
#ifndef MAREYI_SKIN_INTERNAL_H
#define MAREYI_SKIN_INTERNAL_H

#include "marey/skin.h"

#include <stdbool.h>
#include <string.h>

static inline size_t mareyi_skin_stride(size_t stride, size_t packed) { return stride ? stride : packed; }

static inline const float *mareyi_skin_in(const float *base, size_t stride, uint32_t i)
{
    return (const float *)(const void *)((const char *)base + (size_t)i * stride);
}
static inline float *mareyi_skin_out(float *base, size_t stride, uint32_t i)
{
    return (float *)(void *)((char *)base + (size_t)i * stride);
}

/* Weight k of vertex v as float. */
static inline float mareyi_skin_weight(const void *weights, marey_weight_format f, size_t idx)
{
    switch (f) {
    case MAREY_WEIGHTS_UNORM16: return (float)((const uint16_t *)weights)[idx] * (1.0f / 65535.0f);
    case MAREY_WEIGHTS_UNORM8: return (float)((const uint8_t *)weights)[idx] * (1.0f / 255.0f);
    default: return ((const float *)weights)[idx];
    }
}

/* Index of the largest weight among n (the first on ties): the dominant influence. */
static inline uint32_t mareyi_skin_dominant(const float *w, uint32_t n)
{
    uint32_t d = 0;
    for (uint32_t k = 1; k < n; k++)
        if (w[k] > w[d]) d = k;
    return d;
}

/* Kernels: the scalar reference (skin_ref.c) and, unless MAREY_NO_SIMD, the SIMD kernels
 * (skin_simd.h compiled as skin_avx2.c and skin_avx512.c). skin.c picks one by the SIMD
 * level (src/core/cpu.h); call a SIMD kernel only at or above its level. */
/* The LBS kernels take the normal path already decided for the call
 * (marey_skin_lbs_normal_path), so the palette is checked once, not per kernel or tail;
 * mareyi_skin_lbs_scalar decides it itself. */
void mareyi_skin_lbs_scalar(const marey_skin_job *job, uint32_t begin, uint32_t end);
void mareyi_skin_lbs_scalar_path(const marey_skin_job *job, uint32_t begin, uint32_t end,
                                 marey_skin_normals path);
void mareyi_skin_dqs_scalar(const marey_skin_job *job, uint32_t begin, uint32_t end);
void mareyi_skin_lbs_avx2(const marey_skin_job *job, uint32_t begin, uint32_t end, marey_skin_normals path);
void mareyi_skin_dqs_avx2(const marey_skin_job *job, uint32_t begin, uint32_t end);
void mareyi_skin_lbs_avx512(const marey_skin_job *job, uint32_t begin, uint32_t end, marey_skin_normals path);
void mareyi_skin_dqs_avx512(const marey_skin_job *job, uint32_t begin, uint32_t end);

#endif
