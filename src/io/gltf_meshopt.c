/* EXT_meshopt_compression: the rules of the extension object, and the bitstreams through
 * meshoptimizer (see gltf_meshopt.h).
 *
 * meshoptimizer's decoders are written for untrusted input (they never read past the
 * given bytes and report a short or malformed stream), but they assert on arguments that
 * the format rules out: a vertex size that is not a multiple of 4 in [4, 256], an index
 * size other than 2 or 4, a triangle list whose count is not a multiple of 3. Every one
 * of those is checked by mareyi_meshopt_check first, so no file can reach an assertion. */
#include "gltf_meshopt.h"

#include <stdio.h>
#include <string.h>

#ifdef MAREY_HAVE_MESHOPT
#include <meshoptimizer.h>
#endif

static const char *const mode_names[] = {"ATTRIBUTES", "TRIANGLES", "INDICES"};
static const char *const filter_names[] = {"NONE", "OCTAHEDRAL", "QUATERNION", "EXPONENTIAL"};

bool mareyi_meshopt_mode_parse(const char *name, mareyi_meshopt_mode *out)
{
    for (int k = 0; k < 3; k++)
        if (!strcmp(name, mode_names[k])) {
            *out = (mareyi_meshopt_mode)k;
            return true;
        }
    return false;
}

bool mareyi_meshopt_filter_parse(const char *name, mareyi_meshopt_filter *out)
{
    for (int k = 0; k < 4; k++)
        if (!strcmp(name, filter_names[k])) {
            *out = (mareyi_meshopt_filter)k;
            return true;
        }
    return false;
}

const char *mareyi_meshopt_mode_name(mareyi_meshopt_mode mode)
{
    return (unsigned)mode < 3 ? mode_names[mode] : "?";
}

const char *mareyi_meshopt_filter_name(mareyi_meshopt_filter filter)
{
    return (unsigned)filter < 4 ? filter_names[filter] : "?";
}

bool mareyi_meshopt_available(void)
{
#ifdef MAREY_HAVE_MESHOPT
    return true;
#else
    return false;
#endif
}

static marey_result refuse(char *message, size_t size, const char **field, const char *name,
                           const char *text)
{
    snprintf(message, size, "%s", text);
    *field = name;
    return MAREY_ERROR_INVALID_DATA;
}

marey_result mareyi_meshopt_check(const mareyi_meshopt_view *v, uint64_t source_length,
                                  char *message, size_t message_size, const char **field)
{
    char m[256];
    *field = "";
    if (v->count == 0) return refuse(message, message_size, field, "count", "count must be at least 1");
    if (v->byte_length == 0)
        return refuse(message, message_size, field, "byteLength", "byteLength must be at least 1");
    if (v->view_stride && v->view_stride != v->byte_stride) {
        snprintf(m, sizeof m,
                 "byteStride %llu differs from the bufferView's byteStride %llu (they must match)",
                 (unsigned long long)v->byte_stride, (unsigned long long)v->view_stride);
        return refuse(message, message_size, field, "byteStride", m);
    }
    if (v->mode == MAREYI_MESHOPT_ATTRIBUTES) {
        if (v->byte_stride == 0 || v->byte_stride > 256 || v->byte_stride % 4) {
            snprintf(m, sizeof m,
                     "byteStride %llu: ATTRIBUTES need a multiple of 4 in [4, 256]",
                     (unsigned long long)v->byte_stride);
            return refuse(message, message_size, field, "byteStride", m);
        }
    } else {
        if (v->byte_stride != 2 && v->byte_stride != 4) {
            snprintf(m, sizeof m, "byteStride %llu: %s need 2 or 4",
                     (unsigned long long)v->byte_stride, mareyi_meshopt_mode_name(v->mode));
            return refuse(message, message_size, field, "byteStride", m);
        }
        if (v->filter != MAREYI_MESHOPT_FILTER_NONE) {
            snprintf(m, sizeof m, "filter %s: %s take no filter",
                     mareyi_meshopt_filter_name(v->filter), mareyi_meshopt_mode_name(v->mode));
            return refuse(message, message_size, field, "filter", m);
        }
        if (v->mode == MAREYI_MESHOPT_TRIANGLES && v->count % 3) {
            snprintf(m, sizeof m, "count %llu: TRIANGLES need a multiple of 3",
                     (unsigned long long)v->count);
            return refuse(message, message_size, field, "count", m);
        }
    }
    if ((v->filter == MAREYI_MESHOPT_FILTER_OCTAHEDRAL && v->byte_stride != 4 &&
         v->byte_stride != 8) ||
        (v->filter == MAREYI_MESHOPT_FILTER_QUATERNION && v->byte_stride != 8)) {
        snprintf(m, sizeof m, "byteStride %llu: the %s filter needs %s",
                 (unsigned long long)v->byte_stride, mareyi_meshopt_filter_name(v->filter),
                 v->filter == MAREYI_MESHOPT_FILTER_QUATERNION ? "8" : "4 or 8");
        return refuse(message, message_size, field, "byteStride", m);
    }
    /* count < 2^53 and byteStride <= 256 (checked), so the product fits 64 bits. */
    if (v->count > (UINT64_MAX >> 9) || v->count * v->byte_stride != v->view_length) {
        snprintf(m, sizeof m,
                 "count %llu x byteStride %llu is not the bufferView's byteLength %llu",
                 (unsigned long long)v->count, (unsigned long long)v->byte_stride,
                 (unsigned long long)v->view_length);
        return refuse(message, message_size, field, "count", m);
    }
    if (v->byte_offset > source_length || v->byte_length > source_length - v->byte_offset) {
        snprintf(m, sizeof m, "compressed bytes [%llu, %llu) lie past the end of their buffer "
                 "(%llu bytes)",
                 (unsigned long long)v->byte_offset,
                 (unsigned long long)(v->byte_offset + v->byte_length),
                 (unsigned long long)source_length);
        return refuse(message, message_size, field, "byteLength", m);
    }
    if (v->view_length > SIZE_MAX || v->byte_length > SIZE_MAX)
        return refuse(message, message_size, field, "count", "the bufferView is too large");
    return MAREY_OK;
}

marey_result mareyi_meshopt_read(const mareyi_json_ctx *jc, const mareyi_json *ext,
                                 const char *path, uint32_t buffer_count, uint64_t view_length,
                                 uint64_t view_stride, uint32_t *out_buffer,
                                 mareyi_meshopt_view *out)
{
    memset(out, 0, sizeof *out);
    marey_result r = mareyi_json_object(jc, ext, NULL, path, true, &ext);
    if (r != MAREY_OK) return r;
    /* Offsets and lengths up to 2^53 (a double's integers), as the loader's. */
    const int64_t big = (int64_t)1 << 53;
    int64_t buffer, offset = 0, length, stride, count;
    const char *mode, *filter = NULL;
    if ((r = mareyi_json_int(jc, ext, "buffer", path, true, 0, big, &buffer)) != MAREY_OK ||
        (r = mareyi_json_int(jc, ext, "byteOffset", path, false, 0, big, &offset)) != MAREY_OK ||
        (r = mareyi_json_int(jc, ext, "byteLength", path, true, 0, big, &length)) != MAREY_OK ||
        (r = mareyi_json_int(jc, ext, "byteStride", path, true, 0, big, &stride)) != MAREY_OK ||
        (r = mareyi_json_int(jc, ext, "count", path, true, 0, big, &count)) != MAREY_OK ||
        (r = mareyi_json_string(jc, ext, "mode", path, true, &mode)) != MAREY_OK ||
        (r = mareyi_json_string(jc, ext, "filter", path, false, &filter)) != MAREY_OK)
        return r;
    char fp[MAREY_ERROR_PATH_MAX];
    if ((uint64_t)buffer >= buffer_count) {
        snprintf(fp, sizeof fp, "%s.buffer", path);
        return mareyi_json_fail(jc, MAREY_ERROR_INVALID_DATA, fp,
                                "buffer %lld is out of range (%u buffers)", (long long)buffer,
                                buffer_count);
    }
    if (!mareyi_meshopt_mode_parse(mode, &out->mode)) {
        snprintf(fp, sizeof fp, "%s.mode", path);
        return mareyi_json_fail(jc, MAREY_ERROR_INVALID_DATA, fp,
                                "unknown mode \"%s\" (ATTRIBUTES, TRIANGLES or INDICES)", mode);
    }
    if (filter && !mareyi_meshopt_filter_parse(filter, &out->filter)) {
        snprintf(fp, sizeof fp, "%s.filter", path);
        return mareyi_json_fail(jc, MAREY_ERROR_INVALID_DATA, fp,
                                "unknown filter \"%s\" (NONE, OCTAHEDRAL, QUATERNION or "
                                "EXPONENTIAL)",
                                filter);
    }
    *out_buffer = (uint32_t)buffer;
    out->byte_offset = (uint64_t)offset;
    out->byte_length = (uint64_t)length;
    out->byte_stride = (uint64_t)stride;
    out->count = (uint64_t)count;
    out->view_length = view_length;
    out->view_stride = view_stride;
    return MAREY_OK;
}

#ifdef MAREY_HAVE_MESHOPT
/* meshoptimizer 0.18's return codes: -1 the header byte is not one it decodes (another
 * stream kind or a newer version), -2 the stream ends before `count` elements, -3 bytes
 * are left after them. */
static const char *decode_reason(int rc)
{
    switch (rc) {
    case -1: return "its header byte is not a stream version this decoder reads";
    case -2: return "it is truncated or corrupt (it ends before count elements)";
    case -3: return "its length does not match count (bytes are left after count elements)";
    default: return "the decoder refused it";
    }
}
#endif

marey_result mareyi_meshopt_decode(const mareyi_meshopt_view *v, const uint8_t *src, void *dst,
                                   char *message, size_t message_size)
{
#ifdef MAREY_HAVE_MESHOPT
    size_t count = (size_t)v->count, stride = (size_t)v->byte_stride;
    size_t length = (size_t)v->byte_length;
    int rc;
    switch (v->mode) {
    case MAREYI_MESHOPT_ATTRIBUTES:
        rc = meshopt_decodeVertexBuffer(dst, count, stride, src, length);
        break;
    case MAREYI_MESHOPT_TRIANGLES:
        rc = meshopt_decodeIndexBuffer(dst, count, stride, src, length);
        break;
    default:
        rc = meshopt_decodeIndexSequence(dst, count, stride, src, length);
        break;
    }
    if (rc != 0) {
        snprintf(message, message_size, "the %s stream (%zu bytes for %zu elements of %zu bytes) "
                 "cannot be decoded: %s (meshoptimizer error %d)",
                 mareyi_meshopt_mode_name(v->mode), length, count, stride, decode_reason(rc), rc);
        return MAREY_ERROR_INVALID_DATA;
    }
    switch (v->filter) {
    case MAREYI_MESHOPT_FILTER_OCTAHEDRAL: meshopt_decodeFilterOct(dst, count, stride); break;
    case MAREYI_MESHOPT_FILTER_QUATERNION: meshopt_decodeFilterQuat(dst, count, stride); break;
    case MAREYI_MESHOPT_FILTER_EXPONENTIAL: meshopt_decodeFilterExp(dst, count, stride); break;
    default: break;
    }
    return MAREY_OK;
#else
    snprintf(message, message_size,
             "EXT_meshopt_compression cannot be decoded: marey was built without meshoptimizer");
    return MAREY_ERROR_UNSUPPORTED;
#endif
}

/* ---- encoding ------------------------------------------------------------------------ */

size_t mareyi_meshopt_attributes_bound(size_t count, size_t stride)
{
#ifdef MAREY_HAVE_MESHOPT
    return meshopt_encodeVertexBufferBound(count, stride);
#else
    return 0;
#endif
}

size_t mareyi_meshopt_encode_attributes(uint8_t *out, size_t capacity, const void *data,
                                        size_t count, size_t stride)
{
#ifdef MAREY_HAVE_MESHOPT
    if (!count || !stride || stride > 256 || stride % 4) return 0;
    return meshopt_encodeVertexBuffer(out, capacity, data, count, stride);
#else
    return 0;
#endif
}

size_t mareyi_meshopt_indices_bound(size_t index_count, size_t vertex_count)
{
#ifdef MAREY_HAVE_MESHOPT
    /* The sequence bound is the larger of the two in 0.18; either mode fits in it. */
    size_t a = meshopt_encodeIndexBufferBound(index_count - index_count % 3, vertex_count);
    size_t b = meshopt_encodeIndexSequenceBound(index_count, vertex_count);
    return a > b ? a : b;
#else
    return 0;
#endif
}

size_t mareyi_meshopt_encode_indices(uint8_t *out, size_t capacity, const uint32_t *indices,
                                     size_t index_count, bool triangles)
{
#ifdef MAREY_HAVE_MESHOPT
    if (!index_count) return 0;
    if (triangles) {
        if (index_count % 3) return 0;
        return meshopt_encodeIndexBuffer(out, capacity, indices, index_count);
    }
    return meshopt_encodeIndexSequence(out, capacity, indices, index_count);
#else
    return 0;
#endif
}

void mareyi_meshopt_filter_oct(void *out, size_t count, size_t stride, int bits,
                               const float *data)
{
#ifdef MAREY_HAVE_MESHOPT
    meshopt_encodeFilterOct(out, count, stride, bits, data);
#else
    memset(out, 0, count * stride);
#endif
}

void mareyi_meshopt_filter_quat(void *out, size_t count, int bits, const float *data)
{
#ifdef MAREY_HAVE_MESHOPT
    meshopt_encodeFilterQuat(out, count, 8, bits, data);
#else
    memset(out, 0, count * 8);
#endif
}

void mareyi_meshopt_filter_exp(void *out, size_t count, size_t stride, int bits,
                               const float *data)
{
#ifdef MAREY_HAVE_MESHOPT
    meshopt_encodeFilterExp(out, count, stride, bits, data);
#else
    memset(out, 0, count * stride);
#endif
}
