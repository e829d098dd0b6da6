/* World-space vertices of one primitive of an asset (marey/skin.h, "posing an asset's
 * primitive"): morph, then skin (LBS or DQS) with the skin's joints and inverse bind
 * matrices, or the node's world matrix for an unskinned node. This is the glTF formula
 * and what three.js computes (getVertexPosition then matrixWorld). */
#include "internal.h"
#include "marey/kinematics.h"
#include "marey/morph.h"
#include "marey/pose.h"
#include "marey/skin.h"

#include <math.h>
#include <string.h>

typedef struct layout {
    size_t morph_pos, morph_nrm;        /* V × 3 floats each (0 size when not needed) */
    size_t matrices, dualquats, stretch; /* per skin joint */
    size_t joints, weights;             /* V × C */
    size_t total;
    uint32_t influences; /* C used */
} layout;

static size_t align64(size_t x) { return (x + 63) & ~(size_t)63; }

static bool get_prim(const marey_asset *a, uint32_t node, uint32_t primitive, const marey_node **nd,
                     const marey_mesh **mesh, const marey_primitive **prim)
{
    if (!a || node >= a->node_count) return false;
    *nd = &a->nodes[node];
    if ((*nd)->mesh < 0 || (uint32_t)(*nd)->mesh >= a->mesh_count) return false;
    *mesh = &a->meshes[(*nd)->mesh];
    if (primitive >= (*mesh)->primitive_count) return false;
    *prim = &(*mesh)->primitives[primitive];
    return true;
}

static const marey_skin *node_skin(const marey_asset *a, const marey_node *nd, const marey_primitive *p)
{
    if (nd->skin < 0 || (uint32_t)nd->skin >= a->skin_count || !p->influence_count || !p->joints || !p->weights)
        return NULL;
    return &a->skins[nd->skin];
}

static layout compute_layout(const marey_asset *a, const marey_node *nd, const marey_primitive *p,
                             const marey_pose_options *opt)
{
    layout L = {0};
    size_t V = p->vertex_count, o = 0;
    bool morphs = p->target_count > 0;
    L.morph_pos = o;
    if (morphs) o = align64(o + V * 12);
    L.morph_nrm = o;
    if (morphs && p->normals) o = align64(o + V * 12);
    const marey_skin *skin = node_skin(a, nd, p);
    if (skin) {
        uint32_t C = p->influence_count;
        if (opt && opt->max_influences && opt->max_influences < C) C = opt->max_influences;
        L.influences = C;
        L.matrices = o;
        o = align64(o + (size_t)skin->joint_count * sizeof(marey_mat4));
        L.dualquats = o;
        o = align64(o + (size_t)skin->joint_count * sizeof(marey_dualquat));
        L.stretch = o;
        o = align64(o + (size_t)skin->joint_count * sizeof(marey_mat3));
        L.joints = o;
        o = align64(o + V * C * sizeof(uint16_t));
        L.weights = o;
        o = align64(o + V * C * sizeof(float));
    }
    L.total = o + 64; /* room to align the caller's pointer */
    return L;
}

size_t marey_pose_primitive_scratch_size(const marey_asset *asset, uint32_t node, uint32_t primitive,
                                         const marey_pose_options *options)
{
    if (MAREYI_OPTIONS_DIRTY(options)) return 0;
    const marey_node *nd;
    const marey_mesh *mesh;
    const marey_primitive *p;
    if (!get_prim(asset, node, primitive, &nd, &mesh, &p)) return 0;
    return compute_layout(asset, nd, p, options).total;
}

/* The weights three.js uses: w / Σ|w| (SkinnedMesh.normalizeSkinWeights, manhattan
 * length), and (1, 0, ...) when the sum is 0. */
static void three_normalize(float *w, uint32_t C)
{
    double s = 0;
    for (uint32_t k = 0; k < C; k++) s += fabs((double)w[k]);
    if (s > 0 && isfinite(s)) {
        for (uint32_t k = 0; k < C; k++) w[k] = (float)(w[k] / s);
    } else {
        for (uint32_t k = 0; k < C; k++) w[k] = k == 0 ? 1.0f : 0.0f;
    }
}

marey_result marey_pose_primitive(const marey_asset *asset, const marey_mat4 *model,
                                  const marey_morph_weights *morph, uint32_t node, uint32_t primitive,
                                  const marey_pose_options *options, float *out_positions,
                                  float *out_normals, void *scratch, size_t scratch_size,
                                  marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    const marey_node *nd;
    const marey_mesh *mesh;
    const marey_primitive *p;
    if (!asset || !model || !out_positions)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "asset, model and out_positions are required");
    if (!get_prim(asset, node, primitive, &nd, &mesh, &p))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "node %u has no mesh primitive %u", node, primitive);
    marey_pose_options opt = {0};
    if (options) opt = *options;
    layout L = compute_layout(asset, nd, p, &opt);
    if (!scratch || scratch_size < L.total)
        return mareyi_fail(error, MAREY_ERROR_BUFFER_TOO_SMALL, "scratch holds %zu bytes, %zu needed",
                           scratch ? scratch_size : 0, L.total);
    char *base = (char *)(((uintptr_t)scratch + 63) & ~(uintptr_t)63);
    const uint32_t V = p->vertex_count;
    if (!V) return MAREY_OK;
    if (!p->positions) return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "primitive has no positions");
    if (!p->normals) out_normals = NULL;

    /* 1. morph (node weights override mesh weights: marey_morph_weights_init) */
    const float *pos = p->positions, *nrm = p->normals;
    if (p->target_count) {
        uint32_t wc = 0;
        const float *w = marey_morph_weights_of_node(asset, morph, node, &wc);
        float defaults[256];
        if (!w) {
            /* no buffer: the file's defaults */
            wc = p->target_count < 256 ? p->target_count : 256;
            for (uint32_t k = 0; k < wc; k++)
                defaults[k] = nd->weight_count ? (k < nd->weight_count ? nd->weights[k] : 0.0f)
                                               : (k < mesh->weight_count ? mesh->weights[k] : 0.0f);
            w = defaults;
        }
        marey_morph_job mj = {0};
        mj.vertex_count = V;
        mj.base_positions = p->positions;
        mj.base_normals = p->normals;
        mj.target_count = wc < p->target_count ? wc : p->target_count;
        mj.dense = p->targets;
        mj.weights = w;
        mj.out_positions = (float *)(void *)(base + L.morph_pos);
        mj.out_normals = out_normals ? (float *)(void *)(base + L.morph_nrm) : NULL;
        marey_morph_apply(&mj, 0, V);
        pos = mj.out_positions;
        if (mj.out_normals) nrm = mj.out_normals;
    }

    const marey_skin *skin = node_skin(asset, nd, p);
    if (!skin) {
        /* 3. unskinned: the node's world matrix */
        if (nd->joint >= asset->skeleton.joint_count)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "node %u has no skeleton joint", node);
        marey_mat4 M = model[nd->joint];
        marey_mat3 N = marey_mat4_normal_matrix(M);
        for (uint32_t v = 0; v < V; v++) {
            marey_vec3 q = marey_mat4_transform_point(M, marey_vec3_make(pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]));
            memcpy(out_positions + 3 * (size_t)v, &q, 12);
            if (out_normals) {
                marey_vec3 n = marey_vec3_normalize(
                    marey_mat3_mul_vec3(N, marey_vec3_make(nrm[3 * v], nrm[3 * v + 1], nrm[3 * v + 2])));
                memcpy(out_normals + 3 * (size_t)v, &n, 12);
            }
        }
        return MAREY_OK;
    }

    /* 2. skinned: M_j = jointModel_j · IBM_j; the node's own transform is ignored */
    const uint32_t C = L.influences, FC = p->influence_count;
    marey_mat4 *mats = (marey_mat4 *)(void *)(base + L.matrices);
    for (uint32_t j = 0; j < skin->joint_count; j++)
        if (skin->joints[j] >= asset->skeleton.joint_count)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "skin joint %u: skeleton joint %u out of range", j,
                               skin->joints[j]);
    marey_fk_skin_matrices(model, skin->joints, skin->inverse_bind, skin->joint_count, mats);
    uint16_t *jj = (uint16_t *)(void *)(base + L.joints);
    float *ww = (float *)(void *)(base + L.weights);
    for (uint32_t v = 0; v < V; v++) {
        for (uint32_t k = 0; k < C; k++) {
            uint16_t j = p->joints[(size_t)v * FC + k];
            float w = p->weights[(size_t)v * FC + k];
            if (j >= skin->joint_count) {
                if (w != 0.0f)
                    return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                       "vertex %u influence %u: joint %u >= skin joint count %u", v, k, j,
                                       skin->joint_count);
                j = 0; /* a zero weight on an unused slot: harmless */
            }
            jj[(size_t)v * C + k] = j;
            ww[(size_t)v * C + k] = w;
        }
        three_normalize(ww + (size_t)v * C, C);
    }
    marey_skin_job job = {0};
    job.vertex_count = V;
    job.influence_count = C;
    job.joints = jj;
    job.weights = ww;
    job.joint_count = skin->joint_count;
    job.matrices = mats;
    job.in_positions = pos;
    job.in_normals = out_normals ? nrm : NULL;
    job.out_positions = out_positions;
    job.out_normals = out_normals;
    if (opt.method == MAREY_SKINNING_DQS) {
        marey_dualquat *dq = (marey_dualquat *)(void *)(base + L.dualquats);
        marey_mat3 *st = (marey_mat3 *)(void *)(base + L.stretch);
        job.dualquats = dq;
        job.stretch = marey_skin_dualquats_from_matrices(mats, skin->joint_count, dq, st) ? st : NULL;
    }
    marey_result r = marey_skin_validate(&job, opt.method, false, error);
    if (r != MAREY_OK) return r;
    marey_skin_run(&job, opt.method, 0, V);
    return MAREY_OK;
}
