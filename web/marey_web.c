/* web/marey_web.c — the WebAssembly module's bindings to marey-core: an asset's nodes and
 * clips, sampling into world matrices, skinning an asset's primitive, an IK chain on the
 * sampled pose, and skinning a caller's own mesh. web/marey_api.js wraps them.
 *
 * Memory: every buffer a call writes is the caller's (JavaScript allocates it in the
 * module's heap once and reuses it); the handles allocate when they are made, never per
 * sample, skin or solve. */
#include "marey_web.h"

#include <emscripten/emscripten.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define WEB EMSCRIPTEN_KEEPALIVE

marey_result mareyi_web_fail(char *message, const marey_error *error, marey_result result)
{
    if (error && error->message[0]) {
        marey_error_format(error, message, MAREY_WEB_MESSAGE_MAX);
        return error->result != MAREY_OK ? error->result : result;
    }
    snprintf(message, MAREY_WEB_MESSAGE_MAX, "%s", marey_result_string(result));
    return result;
}

WEB marey_asset *marey_web_asset_get(const marey_web_asset *h)
{
    return h ? h->asset : NULL;
}

marey_result mareyi_web_adopt(marey_web_asset *h, marey_asset *asset)
{
    marey_error err = {0};
    marey_result r = marey_player_init(&h->player, asset, NULL, &err);
    if (r != MAREY_OK) {
        marey_asset_free(asset);
        return mareyi_web_fail(h->message, &err, r);
    }
    h->player_ready = true;
    /* The largest scratch any primitive needs, for either method (DQS needs more). */
    marey_pose_options po = {.method = MAREY_SKINNING_DQS};
    for (uint32_t i = 0; i < asset->node_count; i++) {
        if (asset->nodes[i].mesh < 0) continue;
        const marey_mesh *m = &asset->meshes[asset->nodes[i].mesh];
        for (uint32_t k = 0; k < m->primitive_count; k++) {
            size_t need = marey_pose_primitive_scratch_size(asset, i, k, &po);
            po.method = MAREY_SKINNING_LBS;
            size_t lbs = marey_pose_primitive_scratch_size(asset, i, k, &po);
            po.method = MAREY_SKINNING_DQS;
            if (lbs > need) need = lbs;
            if (need > h->scratch_size) h->scratch_size = need;
        }
    }
    h->scratch = malloc(h->scratch_size ? h->scratch_size : 1);
    if (!h->scratch) {
        marey_player_reset(&h->player);
        h->player_ready = false;
        marey_asset_free(asset);
        return mareyi_web_fail(h->message, NULL, MAREY_ERROR_OUT_OF_MEMORY);
    }
    h->asset = asset;
    return MAREY_OK;
}

/* ---- the asset ------------------------------------------------------------------------------ */

WEB const char *marey_web_version(void)
{
    return marey_version_string();
}

/* The handle's message: why loading (or the last failed call) failed; "" when none. */
WEB const char *marey_web_message(const marey_web_asset *h)
{
    return h ? h->message : "out of memory";
}

WEB void marey_web_free(marey_web_asset *h)
{
    if (!h) return;
    if (h->player_ready) marey_player_reset(&h->player);
    free(h->scratch);
    marey_asset_free(h->asset);
    free(h);
}

WEB const char *marey_web_format(const marey_web_asset *h)
{
    static const char *const names[] = {"unknown", "gltf", "glb", "bvh", "obj", "urdf", "stl"};
    unsigned f = h && h->asset ? (unsigned)h->asset->format : 0;
    return f < sizeof names / sizeof names[0] ? names[f] : "unknown";
}

WEB uint32_t marey_web_node_count(const marey_web_asset *h) { return h->asset->node_count; }
WEB const char *marey_web_node_name(const marey_web_asset *h, uint32_t i) { return h->asset->nodes[i].name; }
WEB int32_t marey_web_node_parent(const marey_web_asset *h, uint32_t i) { return h->asset->nodes[i].parent; }
WEB int32_t marey_web_node_mesh(const marey_web_asset *h, uint32_t i) { return h->asset->nodes[i].mesh; }
WEB int32_t marey_web_node_skin(const marey_web_asset *h, uint32_t i) { return h->asset->nodes[i].skin; }
WEB int marey_web_node_in_scene(const marey_web_asset *h, uint32_t i) { return h->asset->nodes[i].in_scene; }
WEB uint32_t marey_web_node_joint(const marey_web_asset *h, uint32_t i) { return h->asset->nodes[i].joint; }

/* Primitives of node i's mesh (0 without a mesh) and their vertex counts. */
WEB uint32_t marey_web_primitive_count(const marey_web_asset *h, uint32_t node)
{
    int32_t m = h->asset->nodes[node].mesh;
    return m >= 0 ? h->asset->meshes[m].primitive_count : 0;
}

WEB uint32_t marey_web_primitive_vertex_count(const marey_web_asset *h, uint32_t node, uint32_t k)
{
    return h->asset->meshes[h->asset->nodes[node].mesh].primitives[k].vertex_count;
}

WEB int marey_web_primitive_has_normals(const marey_web_asset *h, uint32_t node, uint32_t k)
{
    return h->asset->meshes[h->asset->nodes[node].mesh].primitives[k].normals != NULL;
}

WEB uint32_t marey_web_clip_count(const marey_web_asset *h) { return h->asset->clip_count; }
WEB const char *marey_web_clip_name(const marey_web_asset *h, uint32_t i) { return h->asset->clips[i].name; }
WEB float marey_web_clip_duration(const marey_web_asset *h, uint32_t i) { return h->asset->clips[i].duration; }

WEB uint32_t marey_web_warning_count(const marey_web_asset *h) { return h->asset->warning_count; }
WEB const char *marey_web_warning(const marey_web_asset *h, uint32_t i) { return h->asset->warnings[i].message; }

/* Images as the file holds them (encoded PNG/JPEG/... bytes): the page decodes them. */
WEB uint32_t marey_web_image_count(const marey_web_asset *h) { return h->asset->image_count; }
WEB const uint8_t *marey_web_image_data(const marey_web_asset *h, uint32_t i) { return h->asset->images[i].data; }
WEB size_t marey_web_image_size(const marey_web_asset *h, uint32_t i) { return h->asset->images[i].size; }
WEB const char *marey_web_image_mime(const marey_web_asset *h, uint32_t i) { return h->asset->images[i].mime_type; }
WEB const char *marey_web_image_name(const marey_web_asset *h, uint32_t i) { return h->asset->images[i].name; }
WEB const char *marey_web_image_uri(const marey_web_asset *h, uint32_t i) { return h->asset->images[i].uri; }

/* ---- sampling ------------------------------------------------------------------------------- */

static void write_world(const marey_web_asset *h, float *out_world)
{
    const marey_asset *a = h->asset;
    for (uint32_t i = 0; i < a->node_count; i++)
        memcpy(out_world + 16 * (size_t)i, h->player.model[a->nodes[i].joint].m, 16 * sizeof(float));
}

/* The rest pose (clip -1), or clip `clip` at t seconds (loop: wrap modulo the duration,
 * else clamp to [0, duration]), then every node's world matrix, column-major, 16 floats a
 * node in file order, into out_world (node_count × 16 floats; NULL: kept in the player
 * only, for marey_web_skin_primitive and marey_web_local). The same matrices as
 * `marey sample FILE --times t` prints. */
WEB int marey_web_sample(marey_web_asset *h, int32_t clip, float t, int loop, float *out_world)
{
    const marey_asset *a = h->asset;
    if (clip >= (int32_t)a->clip_count || clip < -1) {
        snprintf(h->message, sizeof h->message, "no clip %d (the asset has %u)", clip, a->clip_count);
        return MAREY_ERROR_INVALID_ARGUMENT;
    }
    marey_result r = marey_player_evaluate(&h->player, clip >= 0 ? &a->clips[clip] : NULL, t,
                                           loop ? MAREY_CLIP_LOOP : MAREY_CLIP_CLAMP);
    if (r != MAREY_OK) return mareyi_web_fail(h->message, NULL, r);
    if (out_world) write_world(h, out_world);
    return MAREY_OK;
}

/* The local transforms of the pose last sampled (or solved), 10 floats a node in file
 * order: translation xyz, rotation quaternion xyzw, scale xyz. */
WEB void marey_web_local(const marey_web_asset *h, float *out_trs)
{
    const marey_asset *a = h->asset;
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_transform *tr = &h->player.pose[a->nodes[i].joint];
        float *o = out_trs + 10 * (size_t)i;
        memcpy(o, &tr->translation.x, 3 * sizeof(float));
        memcpy(o + 3, &tr->rotation.x, 4 * sizeof(float));
        memcpy(o + 7, &tr->scale.x, 3 * sizeof(float));
    }
}

/* World-space positions (and normals, when out_normals is not NULL and the primitive has
 * them) of primitive k of node `node` in the pose last sampled: morph targets, then LBS
 * (method 0) or DQS (1) for a skinned node, else the node's world matrix
 * (marey_pose_primitive). max_influences 0: all the file has. */
WEB int marey_web_skin_primitive(marey_web_asset *h, uint32_t node, uint32_t k, int method,
                                 uint32_t max_influences, float *out_positions, float *out_normals)
{
    marey_pose_options po = {.method = method ? MAREY_SKINNING_DQS : MAREY_SKINNING_LBS,
                             .max_influences = max_influences};
    marey_error err = {0};
    marey_result r = marey_pose_primitive(h->asset, h->player.model, &h->player.morph, node, k, &po,
                                          out_positions, out_normals, h->scratch, h->scratch_size,
                                          &err);
    return r == MAREY_OK ? r : mareyi_web_fail(h->message, &err, r);
}

/* ---- IK chains ------------------------------------------------------------------------------ */

/* A chain of the skeleton from node `root` to node `end` (a descendant), solved for a
 * position target of `end` on top of the pose last sampled (marey_ik_solve_pose). */
typedef struct marey_web_chain {
    marey_web_asset *owner;
    mareyi_web_ik ik;
    marey_ik_target target;
} marey_web_chain;

bool mareyi_web_ik_init(mareyi_web_ik *ik, marey_result r, const marey_error *error)
{
    if (r != MAREY_OK) {
        mareyi_web_fail(ik->message, error, r);
        return false;
    }
    ik->problem_ready = true;
    ik->workspace_size = marey_ik_workspace_size(&ik->problem, &ik->options);
    ik->workspace = malloc(ik->workspace_size ? ik->workspace_size : 1);
    if (!ik->workspace) {
        mareyi_web_fail(ik->message, NULL, MAREY_ERROR_OUT_OF_MEMORY);
        return false;
    }
    return true;
}

void mareyi_web_ik_reset(mareyi_web_ik *ik)
{
    if (ik->problem_ready) marey_ik_problem_reset(&ik->problem);
    ik->problem_ready = false;
    free(ik->workspace);
    ik->workspace = NULL;
}

bool mareyi_web_ik_solved(mareyi_web_ik *ik, marey_result *r, const marey_error *error)
{
    if (*r == MAREY_OK || *r == MAREY_ERROR_NOT_CONVERGED || *r == MAREY_ERROR_UNREACHABLE) return true;
    *r = mareyi_web_fail(ik->message, error, *r);
    return false;
}

/* Returns the chain, with an empty message, or one whose message says why it cannot be
 * made (NULL only when out of memory). */
WEB marey_web_chain *marey_web_chain_create(marey_web_asset *h, uint32_t root, uint32_t end)
{
    marey_web_chain *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->owner = h;
    const marey_asset *a = h->asset;
    if (root >= a->node_count || end >= a->node_count) {
        snprintf(c->ik.message, sizeof c->ik.message, "no node %u (the asset has %u)",
                 root >= a->node_count ? root : end, a->node_count);
        return c;
    }
    uint32_t end_joint = a->nodes[end].joint;
    marey_error err = {0};
    marey_result r = marey_ik_problem_from_skeleton(&a->skeleton, a->nodes[root].joint, &end_joint, 1,
                                                    NULL, NULL, &c->ik.problem, &err);
    if (mareyi_web_ik_init(&c->ik, r, &err)) c->target.type = MAREY_IK_TARGET_POSITION;
    return c;
}

WEB const char *marey_web_chain_message(const marey_web_chain *c)
{
    return c ? c->ik.message : "out of memory";
}

WEB void marey_web_chain_free(marey_web_chain *c)
{
    if (!c) return;
    mareyi_web_ik_reset(&c->ik);
    free(c);
}

/* Moves the chain's end node to (x, y, z) in world space from the pose last sampled: the
 * solved pose replaces the player's, the world matrices follow (out_world as for
 * marey_web_sample, or NULL). Returns MAREY_OK, MAREY_ERROR_NOT_CONVERGED or
 * MAREY_ERROR_UNREACHABLE (the closest pose is kept: see marey_web_chain_error), or an
 * error with the message set. */
WEB int marey_web_chain_solve(marey_web_chain *c, double x, double y, double z, float *out_world)
{
    marey_web_asset *h = c->owner;
    c->target.position[0] = x;
    c->target.position[1] = y;
    c->target.position[2] = z;
    marey_error err = {0};
    mareyi_web_ik *ik = &c->ik;
    memset(&ik->report, 0, sizeof ik->report);
    marey_result r = marey_ik_solve_pose(&ik->problem, &h->asset->skeleton, h->player.pose, NULL,
                                         &c->target, &ik->options, ik->workspace, ik->workspace_size,
                                         &ik->report, &err);
    if (!mareyi_web_ik_solved(ik, &r, &err)) return r;
    marey_player_update_model(&h->player);
    if (out_world) write_world(h, out_world);
    return r;
}

WEB int marey_web_result_not_converged(void) { return MAREY_ERROR_NOT_CONVERGED; }
WEB int marey_web_result_unreachable(void) { return MAREY_ERROR_UNREACHABLE; }

/* The last solve's largest position error (asset units) and iteration count. */
WEB double marey_web_chain_error(const marey_web_chain *c) { return c->ik.report.position_error; }
WEB uint32_t marey_web_chain_iterations(const marey_web_chain *c) { return c->ik.report.iterations; }
WEB uint32_t marey_web_chain_parameter_count(const marey_web_chain *c) { return c->ik.problem.joint_count; }

/* ---- skinning a caller's own mesh ----------------------------------------------------------- */

/* A mesh to skin, its buffers in the module's heap: the caller fills them once (positions,
 * normals, joints, weights as float32 summing to one) and then, each frame, the joint_count
 * skinning matrices (column-major, M_j = jointWorld_j · inverseBind_j) before a run. */
typedef struct marey_web_skinner {
    marey_skin_job job;
    float *positions, *normals, *weights, *out_positions, *out_normals;
    uint16_t *joints;
    marey_mat4 *matrices;
    marey_dualquat *dualquats;
    marey_mat3 *stretch;
    char message[MAREY_WEB_MESSAGE_MAX];
} marey_web_skinner;

enum {
    WEB_BUF_POSITIONS = 0,
    WEB_BUF_NORMALS,
    WEB_BUF_JOINTS,
    WEB_BUF_WEIGHTS,
    WEB_BUF_MATRICES,
    WEB_BUF_OUT_POSITIONS,
    WEB_BUF_OUT_NORMALS
};

WEB void marey_web_skinner_free(marey_web_skinner *s)
{
    if (!s) return;
    free(s->positions);
    free(s->normals);
    free(s->weights);
    free(s->out_positions);
    free(s->out_normals);
    free(s->joints);
    free(s->matrices);
    free(s->dualquats);
    free(s->stretch);
    free(s);
}

/* NULL when out of memory or a count is 0 or too large (influences above
 * MAREY_SKIN_MAX_INFLUENCES, joints above 65536). */
WEB marey_web_skinner *marey_web_skinner_create(uint32_t vertex_count, uint32_t influence_count,
                                                uint32_t joint_count, int with_normals)
{
    if (!vertex_count || !influence_count || influence_count > MAREY_SKIN_MAX_INFLUENCES ||
        !joint_count || joint_count > 65536 || vertex_count > UINT32_MAX / 3 / influence_count)
        return NULL;
    marey_web_skinner *s = calloc(1, sizeof *s);
    if (!s) return NULL;
    size_t v3 = (size_t)vertex_count * 3, vc = (size_t)vertex_count * influence_count;
    s->positions = calloc(v3, sizeof(float));
    s->out_positions = calloc(v3, sizeof(float));
    s->weights = calloc(vc, sizeof(float));
    s->joints = calloc(vc, sizeof(uint16_t));
    s->matrices = calloc(joint_count, sizeof *s->matrices);
    s->dualquats = calloc(joint_count, sizeof *s->dualquats);
    s->stretch = calloc(joint_count, sizeof *s->stretch);
    if (with_normals) {
        s->normals = calloc(v3, sizeof(float));
        s->out_normals = calloc(v3, sizeof(float));
    }
    if (!s->positions || !s->out_positions || !s->weights || !s->joints || !s->matrices ||
        !s->dualquats || !s->stretch || (with_normals && (!s->normals || !s->out_normals))) {
        marey_web_skinner_free(s);
        return NULL;
    }
    for (uint32_t j = 0; j < joint_count; j++) s->matrices[j] = marey_mat4_identity();
    marey_skin_job *job = &s->job;
    job->vertex_count = vertex_count;
    job->influence_count = influence_count;
    job->joints = s->joints;
    job->weights = s->weights;
    job->weight_format = MAREY_WEIGHTS_FLOAT32;
    job->joint_count = joint_count;
    job->matrices = s->matrices;
    job->dualquats = s->dualquats;
    job->in_positions = s->positions;
    job->out_positions = s->out_positions;
    job->in_normals = s->normals;
    job->out_normals = s->out_normals;
    return s;
}

/* The buffer `which` (positions, normals, joints, weights, matrices, out positions, out
 * normals: 0..6), or NULL. */
WEB void *marey_web_skinner_buffer(marey_web_skinner *s, int which)
{
    switch (which) {
    case WEB_BUF_POSITIONS: return s->positions;
    case WEB_BUF_NORMALS: return s->normals;
    case WEB_BUF_JOINTS: return s->joints;
    case WEB_BUF_WEIGHTS: return s->weights;
    case WEB_BUF_MATRICES: return s->matrices;
    case WEB_BUF_OUT_POSITIONS: return s->out_positions;
    case WEB_BUF_OUT_NORMALS: return s->out_normals;
    default: return NULL;
    }
}

WEB const char *marey_web_skinner_message(const marey_web_skinner *s)
{
    return s->message;
}

/* Checks the influences once (every joint index below joint_count: marey_skin_validate),
 * after the joints were written; the runs trust them. */
WEB int marey_web_skinner_check(marey_web_skinner *s)
{
    marey_error err = {0};
    marey_result r = marey_skin_validate(&s->job, MAREY_SKINNING_LBS, true, &err);
    return r == MAREY_OK ? r : mareyi_web_fail(s->message, &err, r);
}

/* Skins every vertex by LBS (method 0) or DQS (1, the palette's dual quaternions and, when
 * a matrix scales or shears, its stretch made from the matrices first). */
WEB void marey_web_skinner_run(marey_web_skinner *s, int method)
{
    if (method) {
        bool stretched = marey_skin_dualquats_from_matrices(s->matrices, s->job.joint_count, s->dualquats,
                                                            s->stretch);
        s->job.stretch = stretched ? s->stretch : NULL;
        marey_skin_dqs(&s->job, 0, s->job.vertex_count);
    } else {
        marey_skin_lbs(&s->job, 0, s->job.vertex_count);
    }
}
