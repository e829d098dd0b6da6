/* The glTF loader's door to Draco (KHR_draco_mesh_compression): a C interface over
 * Google's C++ decoder (libdraco), implemented in gltf_draco.cpp. Not installed.
 *
 * What crosses this boundary is plain C: a status code with a message, never a C++
 * exception (every entry point catches them, std::bad_alloc included). The decoded mesh
 * is a transient object of the decoder's own memory (C++ new), released with
 * mareyi_draco_free; what the asset keeps is copied by mareyi_draco_indices and
 * mareyi_draco_read into arrays the caller allocated (from the asset's arena), so nothing
 * that outlives the load is allocated outside marey's allocator.
 *
 * Vertex order is the decoder's: point p of the decoded mesh is vertex p of the glTF
 * primitive, and the indices refer to points. Attributes are found by the unique id the
 * extension's "attributes" object gives them (the Draco stream's attribute unique_id).
 *
 * Before libdraco sees a stream, its header and connectivity counts are read here
 * (Draco bitstream 2.2 spec, "Header" and "Connectivity"; earlier bitstreams 1.x-2.1 as
 * libdraco reads them) and checked against the caller's memory budget: libdraco
 * allocates arrays sized by these counts before it knows whether the stream holds that
 * many (a sequential stream's point count is not checked against its size at all), so a
 * few bytes claiming 2^32 points would otherwise ask it for tens of gigabytes. */
#ifndef MAREYI_GLTF_DRACO_H
#define MAREYI_GLTF_DRACO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum mareyi_draco_status {
    MAREYI_DRACO_OK = 0,
    MAREYI_DRACO_TRUNCATED,     /* the stream ends inside its header or connectivity counts */
    MAREYI_DRACO_CORRUPT,       /* libdraco refused the stream (its reason in the message) */
    MAREYI_DRACO_UNSUPPORTED,   /* not a triangle mesh (a point cloud), or an unknown
                                   bitstream version or method */
    MAREYI_DRACO_LIMIT,         /* the counts the stream claims need more than the budget */
    MAREYI_DRACO_NO_ATTRIBUTE,  /* no attribute with the requested unique id */
    MAREYI_DRACO_BAD_ATTRIBUTE, /* the attribute's components differ from the request, or a
                                   value cannot be converted */
    MAREYI_DRACO_OUT_OF_MEMORY, /* the decoder's own allocation failed (std::bad_alloc) */
    MAREYI_DRACO_INTERNAL       /* any other C++ exception */
} mareyi_draco_status;

/* A name for the status ("corrupt stream", ...). */
const char *mareyi_draco_status_string(mareyi_draco_status status);

typedef struct mareyi_draco_mesh mareyi_draco_mesh;

/* Messages are at most this long, NUL included. */
#define MAREYI_DRACO_MESSAGE_MAX 200

/* The counts a stream's header claims, read without decoding it. */
typedef struct mareyi_draco_header {
    uint8_t version_major, version_minor;
    uint8_t encoder_type;   /* 0 point cloud, 1 triangular mesh */
    uint8_t method;         /* 0 sequential, 1 edgebreaker */
    uint64_t faces;         /* faces claimed */
    uint64_t points;        /* points claimed (edgebreaker: at most 3 × faces) */
} mareyi_draco_header;

/* Reads the header and the connectivity counts of `size` bytes at `data`. */
mareyi_draco_status mareyi_draco_read_header(const uint8_t *data, size_t size,
                                             mareyi_draco_header *out, char *message);

/* The working memory libdraco is expected to need for those counts: an estimate with
 * room to spare (its corner table, attribute arrays and point maps come to about 40
 * bytes per face and 30 per point for a mesh with a handful of attributes). */
uint64_t mareyi_draco_budget_needed(const mareyi_draco_header *header);

/* Decodes a Draco triangle mesh. `budget`: bytes the decoder may use (checked with
 * mareyi_draco_budget_needed before decoding; 0: no check). On success *out is the mesh,
 * to be released with mareyi_draco_free; on failure *out is NULL and `message` (at least
 * MAREYI_DRACO_MESSAGE_MAX bytes; may be NULL) says why. */
mareyi_draco_status mareyi_draco_decode(const uint8_t *data, size_t size, uint64_t budget,
                                        mareyi_draco_mesh **out, char *message);
void mareyi_draco_free(mareyi_draco_mesh *mesh);

uint32_t mareyi_draco_point_count(const mareyi_draco_mesh *mesh);
uint32_t mareyi_draco_face_count(const mareyi_draco_mesh *mesh);
/* The triangles' point indices, 3 × face_count of them, into `out`. */
void mareyi_draco_indices(const mareyi_draco_mesh *mesh, uint32_t *out);

/* Components of the attribute with unique id `id` (0 when there is none). */
uint32_t mareyi_draco_attribute_components(const mareyi_draco_mesh *mesh, uint32_t id);

/* How a glTF accessor says to read an attribute's values: its componentType (5120 BYTE ...
 * 5126 FLOAT) and normalized flag. */
typedef struct mareyi_draco_accessor {
    uint32_t component_type;
    bool normalized;
} mareyi_draco_accessor;

/* Writes point_count × components values of attribute `id` into `out`, point by point.
 * `components` must be the attribute's. Values the stream stores as integers are read as
 * integers and, when the accessor is normalized, mapped as glTF says for its component
 * type (glTF 2.0 §3.11: max(c / 127, -1) for BYTE, c / 255 for UNSIGNED_BYTE, max(c / 32767,
 * -1) for SHORT, c / 65535 for UNSIGNED_SHORT); float values (quantised positions come back
 * dequantised) are taken as they are. */
mareyi_draco_status mareyi_draco_read(const mareyi_draco_mesh *mesh, uint32_t id,
                                      uint32_t components, mareyi_draco_accessor accessor,
                                      float *out, char *message);

#ifdef __cplusplus
}
#endif

#endif
