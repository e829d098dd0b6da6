/* libFuzzer target for the glTF loader (.gltf JSON and .glb, told apart by content).
 *
 * The input is loaded from memory under a small memory limit (so a hostile count or
 * length fails with MAREY_ERROR_LIMIT instead of exhausting the fuzzer), with no base
 * directory (external URIs are refused, so nothing is read from disk). On success every
 * array the loader promises is walked, so the sanitizers see any count that does not
 * match its data, and every index (material, texture, image, sampler) is checked to be in
 * range or -1. Then the same input is loaded again with an allocator that fails one
 * allocation (which one comes from the input's length), as ufbx's fuzzer does: the load
 * must then fail with MAREY_ERROR_OUT_OF_MEMORY or succeed, and hand back every byte.
 * Seeds: tests/fuzz/corpus/gltf/. */
#include "fuzz_alloc.h"
#include "marey/gltf.h"

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static volatile float sink;

static void touch(const marey_asset *a)
{
    float acc = 0;
    for (uint32_t m = 0; m < a->mesh_count; m++) {
        const marey_mesh *mesh = &a->meshes[m];
        for (uint32_t k = 0; k < mesh->primitive_count; k++) {
            const marey_primitive *p = &mesh->primitives[k];
            /* positions is NULL for a primitive without POSITION (valid glTF). */
            for (uint32_t v = 0; p->positions && v < 3 * p->vertex_count; v++) acc += p->positions[v];
            for (uint32_t i = 0; p->positions && i < p->index_count; i++)
                acc += p->positions[3 * p->indices[i]];
            for (uint32_t v = 0; v < p->vertex_count * p->influence_count; v++)
                acc += p->weights[v] + p->joints[v];
            for (uint32_t v = 0; v < 2 * p->vertex_count; v++) {
                if (p->texcoords) acc += p->texcoords[v];
                if (p->texcoords1) acc += p->texcoords1[v];
            }
            for (uint32_t v = 0; p->colors && v < 4 * p->vertex_count; v++) acc += p->colors[v];
            if (p->material >= (int32_t)a->material_count) abort();
            for (uint32_t t = 0; t < p->target_count; t++)
                if (p->targets[t].positions)
                    for (uint32_t v = 0; v < 3 * p->vertex_count; v++) acc += p->targets[t].positions[v];
        }
    }
    for (uint32_t s = 0; s < a->skin_count; s++)
        for (uint32_t j = 0; j < a->skins[s].joint_count; j++)
            acc += a->skins[s].inverse_bind[j].m[0] + (float)a->skeleton.parents[a->skins[s].joints[j]];
    for (uint32_t c = 0; c < a->clip_count; c++)
        for (uint32_t t = 0; t < a->clips[c].track_count; t++) {
            const marey_track *tr = &a->clips[c].tracks[t];
            const marey_curve *cv = &tr->curve;
            acc += a->skeleton.rest[tr->joint].translation.x;
            for (uint32_t k = 0; k < cv->key_count; k++) acc += cv->times[k];
            for (uint32_t k = 0; k < cv->key_count * cv->dim; k++) {
                acc += cv->values[k];
                if (cv->in_tangents) acc += cv->in_tangents[k] + cv->out_tangents[k];
            }
        }
    for (uint32_t n = 0; n < a->node_count; n++) acc += (float)a->joint_nodes[a->nodes[n].joint];
    /* Images keep their bytes; every index the loader hands out is in range or -1. */
    for (uint32_t i = 0; i < a->image_count; i++)
        for (size_t b = 0; a->images[i].data && b < a->images[i].size; b++) acc += a->images[i].data[b];
    for (uint32_t t = 0; t < a->texture_count; t++)
        if (a->textures[t].source >= (int32_t)a->image_count ||
            a->textures[t].sampler >= (int32_t)a->sampler_count)
            abort();
    for (uint32_t m = 0; m < a->material_count; m++) {
        const marey_material *mt = &a->materials[m];
        const marey_texture_ref *refs[5] = {&mt->base_color_texture, &mt->metallic_roughness_texture,
                                            &mt->normal_texture, &mt->occlusion_texture,
                                            &mt->emissive_texture};
        for (int k = 0; k < 5; k++)
            if (refs[k]->texture < -1 || refs[k]->texture >= (int32_t)a->texture_count ||
                refs[k]->texcoord > 1)
                abort();
    }
    sink = acc;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    marey_load_options opts = {0};
    opts.memory_limit = (size_t)64 << 20;
    marey_asset *asset = NULL;
    marey_error err;
    if (marey_gltf_load_memory(data, size, NULL, "fuzz.gltf", &opts, &asset, &err) == MAREY_OK) {
        touch(asset);
        marey_asset_free(asset);
    }
    fuzz_failing f;
    opts.allocator = fuzz_failing_allocator(&f, 1 + size % 7);
    asset = NULL;
    marey_result r = marey_gltf_load_memory(data, size, NULL, "fuzz.gltf", &opts, &asset, &err);
    if (r == MAREY_OK) touch(asset);
    marey_asset_free(asset);
    /* A load stops at its first failure, so one that met the injected one reports it. */
    if (f.count >= f.fail_at && r != MAREY_ERROR_OUT_OF_MEMORY) abort();
    if (f.outstanding) abort(); /* leaked */
    return 0;
}
