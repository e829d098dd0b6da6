// Draco decoding for the glTF loader, behind the C interface of gltf_draco.h.
//
// Every entry point catches every exception: nothing of C++ crosses into the C code.
// libdraco reports failure through draco::Status, which becomes MAREYI_DRACO_CORRUPT
// with its message; its allocations (operator new) failing become
// MAREYI_DRACO_OUT_OF_MEMORY.
#include "gltf_draco.h"

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/mesh/mesh.h>

#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <memory>
#include <new>

struct mareyi_draco_mesh {
    std::unique_ptr<draco::Mesh> mesh;
};

namespace {

void say(char *message, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
void say(char *message, const char *fmt, ...)
{
    if (!message) return;
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(message, MAREYI_DRACO_MESSAGE_MAX, fmt, ap);
    va_end(ap);
}

// A cursor over the stream, for the header and the connectivity counts.
struct reader {
    const uint8_t *p;
    size_t left;
    bool u8(uint8_t *out)
    {
        if (!left) return false;
        *out = *p++;
        left--;
        return true;
    }
    bool u16(uint16_t *out)
    {
        if (left < 2) return false;
        *out = (uint16_t)(p[0] | (p[1] << 8));
        p += 2;
        left -= 2;
        return true;
    }
    bool u32(uint32_t *out)
    {
        if (left < 4) return false;
        *out = (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) |
               ((uint32_t)p[3] << 24);
        p += 4;
        left -= 4;
        return true;
    }
    // Draco's unsigned varint: 7 bits a byte, least significant group first, at most 5
    // bytes for 32 bits; bits beyond 32 are dropped as libdraco drops them.
    bool varint(uint32_t *out)
    {
        uint32_t v = 0;
        for (int k = 0; k < 5; k++) {
            uint8_t b;
            if (!u8(&b)) return false;
            v |= (uint32_t)(b & 0x7f) << (7 * k);
            if (!(b & 0x80)) {
                *out = v;
                return true;
            }
        }
        return false;
    }
    bool skip(size_t n)
    {
        if (n > left) return false;
        p += n;
        left -= n;
        return true;
    }
    bool name()
    {
        uint8_t n;
        return u8(&n) && skip(n);
    }
};

// Steps over the metadata block (Draco bitstream spec, "Metadata"): attribute metadata,
// then the geometry's, each a tree of entries and named sub-metadata. Every node takes
// at least two bytes, so the walk is bounded by the stream's length.
bool skip_metadata(reader &r)
{
    uint32_t att;
    if (!r.varint(&att)) return false;
    // Trees are walked as counts of nodes still to read: the roots (each attribute's
    // tree, preceded by its unique id, then the geometry's) and the named sub-metadata
    // nodes, which follow their parent depth first.
    uint64_t roots = (uint64_t)att + 1, sub = 0;
    while (roots || sub) {
        if (sub) {
            if (!r.name()) return false;
            sub--;
        } else {
            if (roots > 1 && !r.varint(&att)) return false; // an attribute tree's unique id
            roots--;
        }
        uint32_t entries;
        if (!r.varint(&entries)) return false;
        for (uint32_t e = 0; e < entries; e++) {
            uint32_t n;
            if (!r.name() || !r.varint(&n) || n == 0 || !r.skip(n)) return false;
        }
        uint32_t children;
        if (!r.varint(&children) || children > r.left) return false;
        sub += children;
    }
    return true;
}

float normalize(double v, const mareyi_draco_accessor &a)
{
    if (!a.normalized) return (float)v;
    switch (a.component_type) {
    case 5120: return (float)std::fmax(v / 127.0, -1.0);
    case 5121: return (float)(v / 255.0);
    case 5122: return (float)std::fmax(v / 32767.0, -1.0);
    case 5123: return (float)(v / 65535.0);
    default: return (float)v;
    }
}

} // namespace

extern "C" {

const char *mareyi_draco_status_string(mareyi_draco_status status)
{
    switch (status) {
    case MAREYI_DRACO_OK: return "ok";
    case MAREYI_DRACO_TRUNCATED: return "truncated stream";
    case MAREYI_DRACO_CORRUPT: return "corrupt stream";
    case MAREYI_DRACO_UNSUPPORTED: return "unsupported stream";
    case MAREYI_DRACO_LIMIT: return "over the memory limit";
    case MAREYI_DRACO_NO_ATTRIBUTE: return "no such attribute";
    case MAREYI_DRACO_BAD_ATTRIBUTE: return "bad attribute";
    case MAREYI_DRACO_OUT_OF_MEMORY: return "out of memory";
    case MAREYI_DRACO_INTERNAL: return "internal error";
    }
    return "unknown status";
}

mareyi_draco_status mareyi_draco_read_header(const uint8_t *data, size_t size,
                                             mareyi_draco_header *out, char *message)
{
    std::memset(out, 0, sizeof *out);
    reader r = {data, data ? size : 0};
    if (r.left < 5 || std::memcmp(r.p, "DRACO", 5) != 0) {
        say(message, "%s", r.left < 5 ? "the stream is shorter than the \"DRACO\" magic"
                                      : "the stream does not start with \"DRACO\"");
        return r.left < 5 ? MAREYI_DRACO_TRUNCATED : MAREYI_DRACO_CORRUPT;
    }
    r.skip(5);
    uint16_t flags;
    if (!r.u8(&out->version_major) || !r.u8(&out->version_minor) ||
        !r.u8(&out->encoder_type) || !r.u8(&out->method) || !r.u16(&flags)) {
        say(message, "the stream ends inside its %zu-byte header", (size_t)11);
        return MAREYI_DRACO_TRUNCATED;
    }
    if (out->encoder_type != 1) {
        say(message, "the stream is a %s, not a triangle mesh",
            out->encoder_type == 0 ? "point cloud" : "geometry of unknown type");
        return MAREYI_DRACO_UNSUPPORTED;
    }
    const unsigned version = out->version_major * 256u + out->version_minor;
    // libdraco 1.5 reads mesh bitstreams 1.x to 2.2 (kDracoMeshBitstreamVersion).
    if (out->version_major < 1 || version > 2 * 256u + 2) {
        say(message, "Draco bitstream version %u.%u (this decoder reads 1.0 to 2.2)",
            out->version_major, out->version_minor);
        return MAREYI_DRACO_UNSUPPORTED;
    }
    if (out->method > 1) {
        say(message, "unknown Draco encoding method %u", out->method);
        return MAREYI_DRACO_UNSUPPORTED;
    }
    if (version >= 1 * 256u + 3 && (flags & 0x8000) && !skip_metadata(r)) {
        say(message, "the stream ends inside its metadata");
        return MAREYI_DRACO_TRUNCATED;
    }
    const bool old = version < 2 * 256u; // fixed 32-bit counts before bitstream 2.0
    uint32_t faces = 0, points = 0;
    bool ok;
    if (out->method == 0) {
        // Sequential: faces, then points (32-bit before 2.2, varints from 2.2).
        ok = version < 2 * 256u + 2 ? r.u32(&faces) && r.u32(&points)
                                    : r.varint(&faces) && r.varint(&points);
    } else {
        // Edgebreaker: the traversal type, (before 2.2) the new vertices, the encoded
        // vertices and faces, the attribute data count, the symbols and split symbols.
        uint8_t traversal, attribute_data;
        uint32_t new_vertices = 0, vertices = 0, symbols = 0, splits = 0;
        ok = r.u8(&traversal);
        if (ok && version < 2 * 256u + 2)
            ok = old ? r.u32(&new_vertices) : r.varint(&new_vertices);
        ok = ok && (old ? r.u32(&vertices) && r.u32(&faces) : r.varint(&vertices) && r.varint(&faces));
        ok = ok && r.u8(&attribute_data);
        ok = ok && (old ? r.u32(&symbols) && r.u32(&splits) : r.varint(&symbols) && r.varint(&splits));
        points = vertices + (splits < UINT32_MAX - vertices ? splits : UINT32_MAX - vertices);
    }
    if (!ok) {
        say(message, "the stream ends inside its connectivity counts");
        return MAREYI_DRACO_TRUNCATED;
    }
    out->faces = faces;
    out->points = points;
    return MAREYI_DRACO_OK;
}

uint64_t mareyi_draco_budget_needed(const mareyi_draco_header *header)
{
    return header->faces * 40u + header->points * 30u;
}

mareyi_draco_status mareyi_draco_decode(const uint8_t *data, size_t size, uint64_t budget,
                                        mareyi_draco_mesh **out, char *message)
{
    *out = nullptr;
    if (message) message[0] = '\0';
    try {
        mareyi_draco_header h;
        mareyi_draco_status s = mareyi_draco_read_header(data, size, &h, message);
        if (s != MAREYI_DRACO_OK) return s;
        if (budget && mareyi_draco_budget_needed(&h) > budget) {
            say(message,
                "the stream claims %llu faces and %llu points, which would take the decoder "
                "about %llu bytes, more than the %llu the memory limit leaves",
                (unsigned long long)h.faces, (unsigned long long)h.points,
                (unsigned long long)mareyi_draco_budget_needed(&h),
                (unsigned long long)budget);
            return MAREYI_DRACO_LIMIT;
        }
        draco::DecoderBuffer buffer;
        buffer.Init(reinterpret_cast<const char *>(data), size);
        draco::Decoder decoder;
        auto result = decoder.DecodeMeshFromBuffer(&buffer);
        if (!result.ok()) {
            say(message, "libdraco: %s", result.status().error_msg());
            return MAREYI_DRACO_CORRUPT;
        }
        std::unique_ptr<mareyi_draco_mesh> m(new mareyi_draco_mesh);
        m->mesh = std::move(result).value();
        if (!m->mesh) {
            say(message, "libdraco returned no mesh");
            return MAREYI_DRACO_CORRUPT;
        }
        *out = m.release();
        return MAREYI_DRACO_OK;
    } catch (const std::bad_alloc &) {
        say(message, "out of memory in the Draco decoder");
        return MAREYI_DRACO_OUT_OF_MEMORY;
    } catch (const std::exception &e) {
        say(message, "the Draco decoder failed: %s", e.what());
        return MAREYI_DRACO_INTERNAL;
    } catch (...) {
        say(message, "the Draco decoder failed");
        return MAREYI_DRACO_INTERNAL;
    }
}

void mareyi_draco_free(mareyi_draco_mesh *mesh) { delete mesh; }

uint32_t mareyi_draco_point_count(const mareyi_draco_mesh *mesh)
{
    return mesh->mesh->num_points();
}

uint32_t mareyi_draco_face_count(const mareyi_draco_mesh *mesh)
{
    return mesh->mesh->num_faces();
}

void mareyi_draco_indices(const mareyi_draco_mesh *mesh, uint32_t *out)
{
    const draco::Mesh &m = *mesh->mesh;
    for (draco::FaceIndex f(0); f < m.num_faces(); ++f) {
        const draco::Mesh::Face &face = m.face(f);
        for (int k = 0; k < 3; k++) out[(size_t)f.value() * 3 + k] = face[k].value();
    }
}

uint32_t mareyi_draco_attribute_components(const mareyi_draco_mesh *mesh, uint32_t id)
{
    const draco::PointAttribute *a = mesh->mesh->GetAttributeByUniqueId(id);
    return a ? a->num_components() : 0;
}

mareyi_draco_status mareyi_draco_read(const mareyi_draco_mesh *mesh, uint32_t id,
                                      uint32_t components, mareyi_draco_accessor accessor,
                                      float *out, char *message)
{
    try {
        const draco::Mesh &m = *mesh->mesh;
        const draco::PointAttribute *a = m.GetAttributeByUniqueId(id);
        if (!a) {
            say(message, "the stream has no attribute with id %u", id);
            return MAREYI_DRACO_NO_ATTRIBUTE;
        }
        if (a->num_components() != components) {
            say(message, "attribute %u has %u components, the accessor %u", id,
                (unsigned)a->num_components(), components);
            return MAREYI_DRACO_BAD_ATTRIBUTE;
        }
        // The stored values as doubles: GeometryAttribute::ConvertValue scales integers
        // to [0, 1] or [-1, 1] only when the stream marks the attribute normalized, so
        // the flag is honoured here from the glTF accessor instead, on the raw values.
        const bool integer = a->data_type() != draco::DT_FLOAT32 &&
                             a->data_type() != draco::DT_FLOAT64;
        const bool stream_normalized = a->normalized();
        double v[256];
        for (draco::PointIndex p(0); p < m.num_points(); ++p) {
            const draco::AttributeValueIndex vi = a->mapped_index(p);
            if (vi.value() >= a->size()) {
                say(message, "attribute %u maps point %u to value %u of %u", id, p.value(),
                    vi.value(), (unsigned)a->size());
                return MAREYI_DRACO_BAD_ATTRIBUTE;
            }
            if (stream_normalized && integer) {
                // Read the raw integers: a normalized attribute converts to [0, 1] on
                // the way out, which the accessor's own type then scales.
                int64_t raw[256];
                if (!a->ConvertValue<int64_t>(vi, (int8_t)components, raw)) {
                    say(message, "attribute %u: value %u cannot be read", id, vi.value());
                    return MAREYI_DRACO_BAD_ATTRIBUTE;
                }
                for (uint32_t k = 0; k < components; k++) v[k] = (double)raw[k];
            } else if (!a->ConvertValue<double>(vi, (int8_t)components, v)) {
                say(message, "attribute %u: value %u cannot be read", id, vi.value());
                return MAREYI_DRACO_BAD_ATTRIBUTE;
            }
            float *dst = out + (size_t)p.value() * components;
            for (uint32_t k = 0; k < components; k++)
                dst[k] = integer ? normalize(v[k], accessor) : (float)v[k];
        }
        return MAREYI_DRACO_OK;
    } catch (const std::bad_alloc &) {
        say(message, "out of memory reading attribute %u", id);
        return MAREYI_DRACO_OUT_OF_MEMORY;
    } catch (...) {
        say(message, "the Draco decoder failed reading attribute %u", id);
        return MAREYI_DRACO_INTERNAL;
    }
}

} // extern "C"
