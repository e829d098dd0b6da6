/* EXT_meshopt_compression (the Khronos vendor extension, "bufferView extension" and
 * Appendices A and B): the decoding of one compressed bufferView and the encoding the glTF
 * writer uses, through meshoptimizer (Debian's libmeshoptimizer-dev, 0.18). The loader
 * hands over the extension object (mareyi_meshopt_read) or its fields; this checks them
 * against the extension's rules and decodes. Not installed.
 *
 * Built without meshoptimizer (MAREY_HAVE_MESHOPT undefined: the WebAssembly build),
 * mareyi_meshopt_available() is false, the checks still run, and decoding or encoding
 * fails with MAREY_ERROR_UNSUPPORTED. */
#ifndef MAREYI_GLTF_MESHOPT_H
#define MAREYI_GLTF_MESHOPT_H

#include "marey/core.h"
#include "services.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

typedef enum mareyi_meshopt_mode {
    MAREYI_MESHOPT_ATTRIBUTES, /* mode 0: vertex attributes, animation inputs and outputs */
    MAREYI_MESHOPT_TRIANGLES,  /* mode 1: a triangle list's indices */
    MAREYI_MESHOPT_INDICES     /* mode 2: any other index sequence */
} mareyi_meshopt_mode;

typedef enum mareyi_meshopt_filter {
    MAREYI_MESHOPT_FILTER_NONE,
    MAREYI_MESHOPT_FILTER_OCTAHEDRAL,  /* unit vectors, 4 or 8 bytes */
    MAREYI_MESHOPT_FILTER_QUATERNION,  /* unit quaternions, 8 bytes */
    MAREYI_MESHOPT_FILTER_EXPONENTIAL  /* floats as 8-bit exponent, 24-bit mantissa */
} mareyi_meshopt_filter;

/* The extension object of one bufferView, and what of its parent bufferView the rules
 * involve. */
typedef struct mareyi_meshopt_view {
    uint64_t byte_offset;  /* of the compressed bytes, in their buffer */
    uint64_t byte_length;  /* of the compressed bytes */
    uint64_t byte_stride;  /* of one decoded element */
    uint64_t count;        /* decoded elements */
    mareyi_meshopt_mode mode;
    mareyi_meshopt_filter filter;
    uint64_t view_length;  /* the parent bufferView's byteLength (the decoded size) */
    uint64_t view_stride;  /* the parent bufferView's byteStride, 0 when it has none */
} mareyi_meshopt_view;

/* The extension's names for modes and filters; false for any other name. */
bool mareyi_meshopt_mode_parse(const char *name, mareyi_meshopt_mode *out);
bool mareyi_meshopt_filter_parse(const char *name, mareyi_meshopt_filter *out);
const char *mareyi_meshopt_mode_name(mareyi_meshopt_mode mode);
const char *mareyi_meshopt_filter_name(mareyi_meshopt_filter filter);

/* True when the library was built with meshoptimizer. */
bool mareyi_meshopt_available(void);

/* Checks the fields against the extension's rules ("For the extension object to be
 * valid, the following must hold") and the compressed range against the `source_length`
 * bytes of its buffer. On failure returns MAREY_ERROR_INVALID_DATA, fills `message`
 * (`message_size` bytes) and sets *field to the name of the property at fault ("count",
 * "byteStride", "filter", "byteLength", ...), for the JSON path. */
marey_result mareyi_meshopt_check(const mareyi_meshopt_view *v, uint64_t source_length,
                                  char *message, size_t message_size, const char **field);

/* Reads the extension object `ext` of a bufferView (`path` is its own JSON path,
 * "bufferViews[3].extensions.EXT_meshopt_compression"), whose parent has `view_length`
 * bytes and byteStride `view_stride` (0: none): the buffer index (< buffer_count) into
 * *out_buffer and the fields into *out. Errors name the property (JSON getters' messages,
 * an unknown mode or filter); the rules are mareyi_meshopt_check's. */
marey_result mareyi_meshopt_read(const mareyi_json_ctx *jc, const mareyi_json *ext,
                                 const char *path, uint32_t buffer_count, uint64_t view_length,
                                 uint64_t view_stride, uint32_t *out_buffer,
                                 mareyi_meshopt_view *out);

/* Decodes the view_length bytes of a checked view from its compressed bytes `src`
 * (byte_length of them) into `dst`, then applies its filter in place. A stream the
 * decoder refuses (a bad header byte, truncated, corrupt, or holding a different number
 * of elements than `count`) is MAREY_ERROR_INVALID_DATA with the reason in `message`;
 * `dst` then holds garbage. Never reads or writes outside the given ranges. */
marey_result mareyi_meshopt_decode(const mareyi_meshopt_view *v, const uint8_t *src, void *dst,
                                   char *message, size_t message_size);

/* ---- encoding (the writer) -------------------------------------------------------------
 * Each returns the encoded size, 0 when `capacity` is too small (the bounds below are the
 * worst case) or meshoptimizer is absent. */
size_t mareyi_meshopt_attributes_bound(size_t count, size_t stride);
size_t mareyi_meshopt_encode_attributes(uint8_t *out, size_t capacity, const void *data,
                                        size_t count, size_t stride);
size_t mareyi_meshopt_indices_bound(size_t index_count, size_t vertex_count);
/* TRIANGLES when `triangles` (index_count a multiple of 3), INDICES otherwise. */
size_t mareyi_meshopt_encode_indices(uint8_t *out, size_t capacity, const uint32_t *indices,
                                     size_t index_count, bool triangles);

/* Filter encoders, from 4 floats per element (OCTAHEDRAL: x, y, z, w with w kept as is;
 * QUATERNION: x, y, z, w), with `bits` of precision, into `count` elements of `stride`
 * bytes. EXPONENTIAL: stride / 4 floats per element sharing one exponent. */
void mareyi_meshopt_filter_oct(void *out, size_t count, size_t stride, int bits,
                               const float *data);
void mareyi_meshopt_filter_quat(void *out, size_t count, int bits, const float *data);
void mareyi_meshopt_filter_exp(void *out, size_t count, size_t stride, int bits,
                               const float *data);

#endif
