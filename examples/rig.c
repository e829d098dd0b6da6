/* Rig a procedural arm: a tube, a shoulder-elbow-wrist skeleton, bone heat weights, a
 * skinned glTF (rig.glb) with a clip that bends the elbow, and implicit skinning of the
 * bent pose compared with DQS by counting intersecting triangles. Runs headless. */
#include "marey/asset.h"
#include "marey/gltf.h"
#include "marey/implicit.h"
#include "marey/kinematics.h"
#include "marey/weights.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { RINGS = 61, SEGS = 24, NV = RINGS * SEGS, NT = 2 * SEGS * (RINGS - 1) };

int main(void)
{
    /* An open tube along x from 0 to 6, radius 0.5 (open ends are fine for every method). */
    static float pos[NV * 3];
    static uint32_t idx[NT * 3];
    for (int i = 0; i < RINGS; i++)
        for (int k = 0; k < SEGS; k++) {
            float a = 2 * MAREY_PIF * (float)k / SEGS, *p = pos + 3 * (i * SEGS + k);
            p[0] = 6.0f * (float)i / (RINGS - 1), p[1] = 0.5f * cosf(a), p[2] = 0.5f * sinf(a);
        }
    uint32_t *t = idx;
    for (uint32_t i = 0; i + 1 < RINGS; i++)
        for (uint32_t k = 0; k < SEGS; k++) {
            uint32_t a = i * SEGS + k, b = i * SEGS + (k + 1) % SEGS;
            *t++ = a, *t++ = b + SEGS, *t++ = a + SEGS;
            *t++ = a, *t++ = b, *t++ = b + SEGS;
        }

    /* Skeleton: shoulder at the origin, elbow at x = 3, wrist at x = 6 (a leaf: no bone). */
    marey_asset *asset = marey_asset_create(NULL);
    if (!asset) return 1;
    marey_arena *ar = &asset->arena;
    const char *names[3] = {"shoulder", "elbow", "wrist"};
    asset->node_count = 4; /* 3 joints + the mesh */
    asset->nodes = marey_arena_array(ar, 4, sizeof *asset->nodes);
    marey_transform rest[4];
    for (int i = 0; i < 4; i++) {
        rest[i] = marey_transform_identity();
        asset->nodes[i].name = marey_arena_strdup(ar, i < 3 ? names[i] : "arm");
        asset->nodes[i].parent = i == 0 || i == 3 ? -1 : i - 1;
        asset->nodes[i].mesh = i == 3 ? 0 : -1;
        asset->nodes[i].skin = i == 3 ? 0 : -1;
        asset->nodes[i].in_scene = true;
    }
    rest[1].translation.x = rest[2].translation.x = 3;
    if (marey_asset_build_skeleton(asset, rest, NULL) != MAREY_OK) return 1;
    marey_mat4 model[4];
    marey_fk_local_to_model(&asset->skeleton, asset->skeleton.rest, NULL, 0, 4, model);

    /* Bones (joint indices are skeleton joints; here nodes 0-2 are joints 0-2) and heat
     * weights, 4 influences per vertex. */
    marey_bone bones[8];
    uint32_t nb = marey_weights_bones_from_skeleton(&asset->skeleton, model, NULL, bones, 8);
    marey_weights_mesh wm = {NV, pos, NT, idx};
    marey_weights_options wo = {0};
    wo.method = MAREY_WEIGHTS_METHOD_HEAT;
    marey_primitive *prim = marey_arena_alloc(ar, sizeof *prim);
    uint16_t *joints = marey_arena_array(ar, NV * 4, sizeof *joints);
    float *weights = marey_arena_array(ar, NV * 4, sizeof *weights);
    marey_weights_report rep;
    marey_error err = {0};
    if (marey_weights_compute(&wm, bones, nb, &wo, joints, weights, &rep, &err) != MAREY_OK) {
        fprintf(stderr, "weights: %s\n", err.message);
        return 1;
    }
    printf("heat weights: %u vertices, %u bones, %u part(s), %u vertices see no bone, %.3f s\n",
           NV, rep.bones, rep.components, rep.vertices_invisible, rep.seconds_total);

    /* The skinned asset: skin over the 3 joints, inverse binds from the rest pose. */
    prim->mode = MAREY_PRIMITIVE_TRIANGLES;
    prim->vertex_count = NV;
    prim->positions = pos;
    prim->index_count = NT * 3;
    prim->indices = idx;
    prim->influence_count = 4;
    prim->joints = joints;
    prim->weights = weights;
    prim->material = -1;
    asset->mesh_count = 1;
    asset->meshes = marey_arena_alloc(ar, sizeof *asset->meshes);
    asset->meshes[0].primitive_count = 1;
    asset->meshes[0].primitives = prim;
    asset->skin_count = 1;
    asset->skins = marey_arena_alloc(ar, sizeof *asset->skins);
    static uint32_t skin_joints[3] = {0, 1, 2};
    static marey_mat4 ibm[3];
    for (int j = 0; j < 3; j++) marey_mat4_inverse(model[j], &ibm[j]);
    asset->skins[0] = (marey_skin){NULL, 3, skin_joints, ibm, 0};
    /* A clip: the elbow bends to 120° about z over one second. */
    static float times[2] = {0, 1}, rots[8];
    marey_quat q0 = marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 0);
    marey_quat q1 = marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), marey_radians(120));
    memcpy(rots, &q0, sizeof q0);
    memcpy(rots + 4, &q1, sizeof q1);
    static marey_track track;
    track.joint = 1;
    track.path = MAREY_TRACK_ROTATION;
    track.curve.type = MAREY_CURVE_QUAT;
    track.curve.dim = 4;
    track.curve.key_count = 2;
    track.curve.times = times;
    track.curve.values = rots;
    track.curve.interp = MAREY_INTERP_LINEAR;
    asset->clip_count = 1;
    asset->clips = marey_arena_alloc(ar, sizeof *asset->clips);
    asset->clips[0] = (marey_clip){"bend", 1.0f, 1, &track};
    marey_gltf_write_options go = {0}; /* warnings are only counted */
    if (marey_gltf_write_file(asset, "rig.glb", &go, &err) != MAREY_OK) {
        fprintf(stderr, "rig.glb: %s\n", err.message);
        return 1;
    }
    printf("wrote rig.glb (open it in any glTF viewer and play \"bend\")\n");

    /* The bent pose through implicit skinning, against DQS. */
    marey_transform pose[4];
    memcpy(pose, asset->skeleton.rest, sizeof pose);
    pose[1].rotation = q1;
    marey_mat4 posed[4], skin[3];
    marey_fk_local_to_model(&asset->skeleton, pose, NULL, 0, 4, posed);
    marey_fk_skin_matrices(posed, skin_joints, ibm, 3, skin);
    marey_implicit_mesh im = {NV, pos, NULL, NT, idx, 4, joints, weights, 3};
    marey_implicit *ctx = NULL;
    if (marey_implicit_create(&im, NULL, &ctx, &err) != MAREY_OK) {
        fprintf(stderr, "implicit: %s\n", err.message);
        return 1;
    }
    static float out[NV * 3];
    uint64_t n_dqs, n_imp;
    marey_implicit_set_pose(ctx, skin);
    marey_implicit_skin_geometric(ctx, MAREY_IMPLICIT_BASE_DQS, out);
    marey_implicit_count_self_intersections(out, NV, idx, NT, NULL, &n_dqs, NULL);
    marey_implicit_report ir;
    marey_implicit_deform(ctx, skin, out, &ir);
    marey_implicit_count_self_intersections(out, NV, idx, NT, NULL, &n_imp, NULL);
    printf("elbow at 120 deg: %llu intersecting triangle pairs with DQS, %llu with implicit "
           "skinning (%u vertices stopped at the contact)\n",
           (unsigned long long)n_dqs, (unsigned long long)n_imp, ir.vertices_contact);
    marey_implicit_destroy(ctx);
    /* the asset's arrays that are static here are not the arena's: only free the arena */
    marey_asset_free(asset);
    return n_imp <= n_dqs ? 0 : 1;
}
