// Draco streams for test_gltf_draco.c, made with libdraco's own encoder (draco::Encoder),
// so the shim is checked against the library's writer rather than against itself.
#include "test_gltf_draco.h"

#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>

#include <cstdlib>
#include <cstring>
#include <memory>

namespace {

int add(draco::PointCloud *pc, draco::GeometryAttribute::Type type, int comps,
        draco::DataType dt, bool normalized, const void *values, uint32_t n)
{
    draco::GeometryAttribute ga;
    const int size = (int)draco::DataTypeLength(dt);
    ga.Init(type, nullptr, (int8_t)comps, dt, normalized, size * comps, 0);
    const int id = pc->AddAttribute(ga, true, n);
    draco::PointAttribute *a = pc->attribute(id);
    for (uint32_t v = 0; v < n; v++)
        a->SetAttributeValue(draco::AttributeValueIndex(v),
                             static_cast<const uint8_t *>(values) + (size_t)v * size * comps);
    return (int)a->unique_id();
}

} // namespace

extern "C" int mareyt_draco_encode(const mareyt_draco_input *in, mareyt_draco_output *out)
{
    std::memset(out, 0, sizeof *out);
    std::unique_ptr<draco::PointCloud> pc(in->point_cloud ? new draco::PointCloud
                                                          : new draco::Mesh);
    pc->set_num_points(in->vertex_count);
    out->position_id = add(pc.get(), draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32,
                           false, in->positions, in->vertex_count);
    out->joints_id = out->weights_id = out->weights_u8_id = -1;
    if (in->joints)
        out->joints_id = add(pc.get(), draco::GeometryAttribute::GENERIC, 4, draco::DT_UINT16,
                             false, in->joints, in->vertex_count);
    if (in->weights)
        out->weights_id = add(pc.get(), draco::GeometryAttribute::GENERIC, 4, draco::DT_FLOAT32,
                              false, in->weights, in->vertex_count);
    if (in->weights_u8)
        out->weights_u8_id = add(pc.get(), draco::GeometryAttribute::GENERIC, 4,
                                 draco::DT_UINT8, true, in->weights_u8, in->vertex_count);
    if (!in->point_cloud) {
        draco::Mesh *mesh = static_cast<draco::Mesh *>(pc.get());
        for (uint32_t f = 0; f < in->index_count / 3; f++) {
            draco::Mesh::Face face;
            for (int k = 0; k < 3; k++) face[k] = in->indices[3 * f + k];
            mesh->AddFace(face);
        }
    }
    if (in->metadata) {
        std::unique_ptr<draco::GeometryMetadata> md(new draco::GeometryMetadata);
        md->AddEntryString("name", "test mesh");
        std::unique_ptr<draco::Metadata> sub(new draco::Metadata);
        sub->AddEntryInt("level", 2);
        md->AddSubMetadata("sub", std::move(sub));
        pc->AddMetadata(std::move(md));
        std::unique_ptr<draco::AttributeMetadata> am(new draco::AttributeMetadata);
        am->AddEntryString("semantic", "position");
        pc->AddAttributeMetadata(out->position_id, std::move(am));
    }
    draco::Encoder encoder;
    encoder.SetEncodingMethod(in->edgebreaker ? draco::MESH_EDGEBREAKER_ENCODING
                                              : draco::MESH_SEQUENTIAL_ENCODING);
    if (in->position_bits)
        encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, in->position_bits);
    draco::EncoderBuffer buffer;
    draco::Status s = in->point_cloud
                          ? encoder.EncodePointCloudToBuffer(*pc, &buffer)
                          : encoder.EncodeMeshToBuffer(*static_cast<draco::Mesh *>(pc.get()),
                                                       &buffer);
    if (!s.ok()) return 1;
    out->size = buffer.size();
    out->data = static_cast<uint8_t *>(std::malloc(out->size));
    if (!out->data) return 1;
    std::memcpy(out->data, buffer.data(), out->size);
    return 0;
}
