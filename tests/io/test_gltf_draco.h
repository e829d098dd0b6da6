/* The Draco encoder side of test_gltf_draco.c (test_gltf_draco.cpp, libdraco's encoder). */
#ifndef MAREYT_GLTF_DRACO_H
#define MAREYT_GLTF_DRACO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct mareyt_draco_input {
    const float *positions; /* vertex_count × 3 */
    const uint16_t *joints; /* vertex_count × 4, or NULL: a GENERIC UINT16 attribute */
    const float *weights;   /* vertex_count × 4, or NULL: a GENERIC FLOAT32 attribute */
    const uint8_t *weights_u8; /* vertex_count × 4, or NULL: GENERIC UINT8, normalized */
    uint32_t vertex_count;
    const uint32_t *indices;
    uint32_t index_count;
    bool edgebreaker;       /* else sequential */
    int position_bits;      /* quantisation bits of POSITION; 0: none (sequential only) */
    bool metadata;          /* add geometry and attribute metadata */
    bool point_cloud;       /* encode a point cloud, not a mesh */
} mareyt_draco_input;

typedef struct mareyt_draco_output {
    uint8_t *data; /* malloc'ed */
    size_t size;
    int position_id, joints_id, weights_id, weights_u8_id; /* unique ids, -1: absent */
} mareyt_draco_output;

/* 0 on success. */
int mareyt_draco_encode(const mareyt_draco_input *in, mareyt_draco_output *out);

#ifdef __cplusplus
}
#endif

#endif
