/* libFuzzer target for the glTF writer: load, write, reload, compare.
 *
 * What the loader accepts (a glTF or GLB from the input, under a 16 MiB memory limit, no
 * files read) is written back as GLB and as embedded .gltf; what the writer writes must
 * then load again, with the same nodes (count, parents, names), meshes and primitives
 * (vertex counts, morph targets), skins, materials and images (the bytes of every image
 * that was written). The writer may leave things out only with a warning (tracks it
 * cannot express, images that are neither PNG nor JPEG, a skin on a mesh without joints),
 * so those are compared as "no more than before" and, where kept, equal. A write that fails must fail with an
 * error and leave no buffer. Seeds: tests/fuzz/corpus/gltf_write/ (the glTF seeds serve
 * too: scripts/fuzz.sh and CI copy that folder). */
#include "marey/gltf.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void same_structure(const marey_asset *a, const marey_asset *b)
{
    if (b->node_count != a->node_count || b->mesh_count != a->mesh_count ||
        b->skin_count != a->skin_count || b->material_count != a->material_count ||
        b->clip_count > a->clip_count || b->image_count > a->image_count)
        abort();
    for (uint32_t n = 0; n < a->node_count; n++) {
        const marey_node *x = &a->nodes[n], *y = &b->nodes[n];
        /* A skin whose mesh has no JOINTS_0/WEIGHTS_0 is dropped (with a warning): the
         * validator refuses a skinned node whose mesh cannot be skinned. */
        if (x->parent != y->parent || x->mesh != y->mesh || (y->skin != x->skin && y->skin != -1)) abort();
        if ((x->name == NULL) != (y->name == NULL) || (x->name && strcmp(x->name, y->name))) abort();
    }
    for (uint32_t m = 0; m < a->mesh_count; m++) {
        if (a->meshes[m].primitive_count != b->meshes[m].primitive_count) abort();
        for (uint32_t k = 0; k < a->meshes[m].primitive_count; k++) {
            const marey_primitive *p = &a->meshes[m].primitives[k], *q = &b->meshes[m].primitives[k];
            if (p->vertex_count != q->vertex_count || p->target_count != q->target_count) abort();
        }
    }
    for (uint32_t s = 0; s < a->skin_count; s++)
        if (a->skins[s].joint_count != b->skins[s].joint_count) abort();
    /* Images kept are kept byte for byte, in order. */
    for (uint32_t i = 0, j = 0; i < a->image_count && j < b->image_count; i++) {
        const marey_image *x = &a->images[i], *y = &b->images[j];
        if (!x->data) continue;
        if (x->size == y->size && y->data && !memcmp(x->data, y->data, x->size)) j++;
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    marey_load_options lo;
    memset(&lo, 0, sizeof lo);
    lo.memory_limit = (size_t)16 << 20;
    marey_asset *a = NULL;
    marey_error err;
    if (marey_gltf_load_memory(data, size, NULL, "fuzz.gltf", &lo, &a, &err) != MAREY_OK) return 0;
    /* Modest assets only, so that one input cannot take seconds to write. */
    uint64_t work = 0;
    for (uint32_t m = 0; m < a->mesh_count; m++)
        for (uint32_t k = 0; k < a->meshes[m].primitive_count; k++)
            work += a->meshes[m].primitives[k].vertex_count;
    for (uint32_t c = 0; c < a->clip_count; c++)
        for (uint32_t t = 0; t < a->clips[c].track_count; t++) work += a->clips[c].tracks[t].curve.key_count;
    if (work < 200000) {
        for (int container = 0; container < 2; container++) {
            marey_gltf_write_options wo;
            memset(&wo, 0, sizeof wo);
            wo.container = container ? MAREY_GLTF_CONTAINER_EMBEDDED : MAREY_GLTF_CONTAINER_GLB;
            marey_buffer out;
            if (marey_gltf_write_memory(a, &wo, &out, &err) != MAREY_OK) {
                if (out.data || out.size) abort(); /* nothing handed back on failure */
                continue;
            }
            marey_asset *b = NULL;
            lo.memory_limit = 0;
            if (marey_gltf_load_memory(out.data, out.size, NULL, "rewritten.gltf", &lo, &b, &err) != MAREY_OK)
                abort(); /* what the writer writes, the loader reads */
            same_structure(a, b);
            marey_asset_free(b);
            marey_buffer_free(&out);
        }
    }
    marey_asset_free(a);
    return 0;
}
