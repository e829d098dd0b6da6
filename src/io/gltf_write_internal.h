/* Shared state of the glTF writer (gltf_write.c: document, buffer, meshes, skins;
 * gltf_write_anim.c: clips to animations). Not installed. */
#ifndef MAREYI_GLTF_WRITE_INTERNAL_H
#define MAREYI_GLTF_WRITE_INTERNAL_H

#include "internal.h"
#include "marey/gltf.h"
#include "strbuf.h"

#include "json.h"

/* glTF component types and buffer view targets. */
#define MAREYI_GL_BYTE 5120
#define MAREYI_GL_SHORT 5122
#define MAREYI_GL_UNSIGNED_BYTE 5121
#define MAREYI_GL_UNSIGNED_SHORT 5123
#define MAREYI_GL_UNSIGNED_INT 5125
#define MAREYI_GL_FLOAT 5126
#define MAREYI_GL_ARRAY_BUFFER 34962
#define MAREYI_GL_ELEMENT_ARRAY_BUFFER 34963

typedef struct mareyi_gw_input {
    float *times; /* a copy, for sharing one input accessor between samplers */
    uint32_t count;
    int accessor;
} mareyi_gw_input;

typedef struct mareyi_gw {
    const marey_asset *asset;
    marey_error *error;
    marey_result result; /* the first failure; MAREY_OK while all is well */
    mareyi_json *root, *accessors, *views;
    mareyi_strbuf bin; /* the one binary buffer, on the options' allocator */
    int accessor_count, view_count;
    float resample_rate;
    bool normalized_rotations; /* options.normalized_rotations (gltf_write_anim.c) */
    marey_allocator allocator; /* every allocation, the JSON tree's included */
    marey_warning_fn warning;
    void *warning_user;
    marey_gltf_write_report report; /* counts, copied to options->report at the end */
    /* Per node: the glTF paths some clip animates (bit 1 << marey_track_path). */
    uint8_t *animated;
    mareyi_gw_input *inputs;
    uint32_t input_count, input_cap;
    /* EXT_meshopt_compression and KHR_mesh_quantization (gltf_write.c). */
    bool meshopt, quantize;
    bool quantized;        /* some attribute was written quantised */
    bool index_triangles;  /* the indices being written are a triangle list's */
    size_t fallback_size;  /* bytes of the fallback buffer the compressed views lie in */
    bool quantize_positions; /* one box for every primitive, folded into the skins */
    float qpos_offset[3], qpos_scale;
} mareyi_gw;

/* Records the first failure (with its JSON path) and returns false. */
bool mareyi_gw_fail(mareyi_gw *w, marey_result result, const char *path, const char *fmt, ...)
    MAREYI_PRINTF(4, 5);
bool mareyi_gw_oom(mareyi_gw *w);
/* A warning about output element `path` (a JSON path of the written file, "" when the
 * warning is about something left out): counted in the report and passed to the
 * options' callback. */
void mareyi_gw_warn(mareyi_gw *w, marey_warning_code code, const char *path, const char *fmt, ...)
    MAREYI_PRINTF(4, 5);

/* Zeroed scratch memory for count elements of `size` bytes from the options' allocator
 * (NULL after recording MAREY_ERROR_OUT_OF_MEMORY, also on overflow); released with
 * mareyi_gw_free and the same count and size. */
void *mareyi_gw_alloc(mareyi_gw *w, size_t count, size_t size);
void mareyi_gw_free(mareyi_gw *w, void *ptr, size_t count, size_t size);
/* Grows an array from old_count to new_count elements (the new ones zeroed); NULL (the
 * old array kept) after recording the failure. */
void *mareyi_gw_grow(mareyi_gw *w, void *ptr, size_t old_count, size_t new_count, size_t size);

/* Appends `size` bytes as a new buffer view (4-byte aligned; target 0 = none) and an
 * accessor over it. min/max (ncomp floats each) may be NULL. Returns the accessor index,
 * or -1 after mareyi_gw_fail. */
int mareyi_gw_accessor(mareyi_gw *w, const void *data, size_t size, int target, int component,
                       uint32_t count, const char *type, const float *min, const float *max,
                       int ncomp);
/* Float data, count elements of ncomp components (type from ncomp: SCALAR, VEC2, VEC3,
 * VEC4, MAT4 for 16), with min/max when asked. */
int mareyi_gw_float_accessor(mareyi_gw *w, const float *data, uint32_t count, int ncomp,
                             int target, bool minmax);

/* Checks that every value is finite; fails naming `path` otherwise. */
bool mareyi_gw_check_finite(mareyi_gw *w, const float *data, size_t n, const char *path);

/* Normalises a quaternion whose length is off 1 by more than the writer's tolerance (a
 * zero one becomes the identity). Returns true when it changed. */
bool mareyi_gw_unit_quat(float q[4]);

/* Adds the "animations" array (gltf_write_anim.c). */
bool mareyi_gw_animations(mareyi_gw *w);

/* Marks, per node, the paths that clips animate (and checks the track joints). */
bool mareyi_gw_mark_animated(mareyi_gw *w);

#endif
