#include "internal.h"
#include "marey/kinematics.h"
#include "marey/player.h"

#include <string.h>

/* Morph targets of the mesh on a node (glTF requires every primitive of a mesh to have
 * the same number of targets). */
static uint32_t node_target_count(const marey_asset *a, const marey_node *n)
{
    if (n->mesh < 0 || (uint32_t)n->mesh >= a->mesh_count || !a->meshes[n->mesh].primitive_count)
        return 0;
    return a->meshes[n->mesh].primitives[0].target_count;
}

void marey_player_reset(marey_player *p)
{
    if (!p) return;
    const marey_allocator *al = &p->allocator;
    uint32_t n = p->asset ? p->asset->skeleton.joint_count : 0;
    marey_free(al, p->pose, n * sizeof *p->pose);
    marey_free(al, p->model, n * sizeof *p->model);
    marey_free(al, (void *)p->morph.offsets, n * sizeof *p->morph.offsets);
    marey_free(al, p->morph.weights, p->morph.count * sizeof *p->morph.weights);
    marey_free(al, p->default_weights, p->morph.count * sizeof *p->default_weights);
    marey_free(al, p->cursors, p->cursor_count * sizeof *p->cursors);
    memset(p, 0, sizeof *p);
}

marey_result marey_player_init(marey_player *p, const marey_asset *a,
                               const marey_allocator *allocator, marey_error *error)
{
    memset(p, 0, sizeof *p);
    if (!a) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "player: no asset");
    p->asset = a;
    if (allocator) p->allocator = *allocator;
    uint32_t n = a->skeleton.joint_count;
    size_t slots = n ? n : 1;
    p->pose = marey_alloc(&p->allocator, slots * sizeof *p->pose);
    p->model = marey_alloc(&p->allocator, slots * sizeof *p->model);
    uint32_t *offsets = marey_alloc(&p->allocator, slots * sizeof *offsets);
    p->morph.offsets = offsets;
    for (uint32_t c = 0; c < a->clip_count; c++)
        if (a->clips[c].track_count > p->cursor_count) p->cursor_count = a->clips[c].track_count;
    p->cursors = marey_alloc(&p->allocator, (p->cursor_count ? p->cursor_count : 1) * sizeof *p->cursors);
    if (!p->pose || !p->model || !offsets || !p->cursors) goto oom;
    for (uint32_t j = 0; j < n; j++) offsets[j] = MAREY_NO_MORPH;
    for (uint32_t i = 0; i < a->node_count; i++) {
        uint32_t k = node_target_count(a, &a->nodes[i]);
        if (k && a->nodes[i].joint < n) {
            offsets[a->nodes[i].joint] = p->morph.count;
            p->morph.count += k;
        }
    }
    size_t wslots = p->morph.count ? p->morph.count : 1;
    p->morph.weights = marey_alloc(&p->allocator, wslots * sizeof(float));
    p->default_weights = marey_alloc(&p->allocator, wslots * sizeof(float));
    if (!p->morph.weights || !p->default_weights) goto oom;
    memset(p->default_weights, 0, wslots * sizeof(float));
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *node = &a->nodes[i];
        uint32_t k = node_target_count(a, node);
        if (!k || node->joint >= n) continue;
        float *w = p->default_weights + offsets[node->joint];
        const marey_mesh *mesh = &a->meshes[node->mesh];
        if (node->weight_count == k)
            memcpy(w, node->weights, k * sizeof *w);
        else if (mesh->weight_count == k)
            memcpy(w, mesh->weights, k * sizeof *w);
    }
    marey_player_evaluate(p, NULL, 0, MAREY_CLIP_CLAMP);
    return MAREY_OK;
oom:
    marey_player_reset(p);
    return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory for the player state");
}

void marey_player_update_model(marey_player *p)
{
    const marey_skeleton *s = &p->asset->skeleton;
    marey_fk_local_to_model(s, p->pose, NULL, 0, s->joint_count, p->model);
}

marey_result marey_player_evaluate(marey_player *p, const marey_clip *clip, float t,
                                   marey_clip_wrap wrap)
{
    const marey_asset *a = p->asset;
    marey_skeleton_rest_pose(&a->skeleton, p->pose);
    memcpy(p->morph.weights, p->default_weights, p->morph.count * sizeof(float));
    marey_result r = MAREY_OK;
    if (clip) {
        if (clip != p->last_clip) {
            memset(p->cursors, 0, p->cursor_count * sizeof *p->cursors);
            p->last_clip = clip;
        }
        r = marey_clip_sample(clip, t, wrap, clip->track_count <= p->cursor_count ? p->cursors : NULL,
                              p->pose, a->skeleton.joint_count, &p->morph);
    }
    marey_player_update_model(p);
    return r;
}

const float *marey_player_node_weights(const marey_player *p, uint32_t node)
{
    const marey_asset *a = p->asset;
    if (node >= a->node_count) return NULL;
    uint32_t j = a->nodes[node].joint;
    if (j >= a->skeleton.joint_count || p->morph.offsets[j] == MAREY_NO_MORPH) return NULL;
    return p->morph.weights + p->morph.offsets[j];
}
