/* marey_rig: a mesh and a skeleton to a skinned asset with automatic weights (marey/rig.h). */
#include "marey/rig.h"

#include "internal.h"
#include "marey/kinematics.h"
#include "marey/skeleton.h"

#include <string.h>

/* One rigged primitive: where it comes from (the primitive, its node), its node's world
 * matrix, where its vertices start in the concatenated mesh handed to the weights, and
 * where its node's morph targets start among the output mesh's. */
typedef struct rig_part {
    const marey_primitive *src;
    const marey_node *node;
    marey_mat4 world;
    uint32_t first_vertex;
    uint32_t first_target;
} rig_part;

/* Scratch memory of one call, released together. */
typedef struct rig_scratch {
    const marey_allocator *allocator;
    void *ptr[16];
    size_t size[16];
    int count;
} rig_scratch;

static void *scratch_alloc(rig_scratch *s, size_t count, size_t size)
{
    if (s->count == 16 || (size && count > SIZE_MAX / size)) return NULL;
    size_t bytes = count * size;
    if (bytes == 0) bytes = 1;
    void *p = marey_alloc(s->allocator, bytes);
    if (!p) return NULL;
    memset(p, 0, bytes);
    s->ptr[s->count] = p;
    s->size[s->count] = bytes;
    s->count++;
    return p;
}

static void scratch_free(rig_scratch *s)
{
    for (int i = 0; i < s->count; i++) marey_free(s->allocator, s->ptr[i], s->size[i]);
    s->count = 0;
}

/* Which skeleton joints become output joints: keep[j] = 1. The joints of the first skin,
 * or every node but those that only carry a mesh (a mesh node without children); then
 * their ancestors, so the kept joints form closed hierarchies. */
static uint32_t select_joints(const marey_asset *s, uint8_t *keep, uint8_t *has_child)
{
    uint32_t nj = s->skeleton.joint_count;
    memset(keep, 0, nj);
    if (s->skin_count && s->skins[0].joint_count) {
        for (uint32_t k = 0; k < s->skins[0].joint_count; k++)
            if (s->skins[0].joints[k] < nj) keep[s->skins[0].joints[k]] = 1;
    } else {
        memset(has_child, 0, nj);
        for (uint32_t j = 0; j < nj; j++)
            if (s->skeleton.parents[j] >= 0) has_child[s->skeleton.parents[j]] = 1;
        for (uint32_t j = 0; j < nj; j++) {
            uint32_t node = s->joint_nodes ? s->joint_nodes[j] : j;
            bool mesh_leaf = node < s->node_count && s->nodes[node].mesh >= 0 && !has_child[j];
            keep[j] = !mesh_leaf;
        }
    }
    /* Children come after their parents: walking from the end reaches every ancestor. */
    for (uint32_t j = nj; j-- > 0;)
        if (keep[j] && s->skeleton.parents[j] >= 0) keep[s->skeleton.parents[j]] = 1;
    uint32_t count = 0;
    for (uint32_t j = 0; j < nj; j++) count += keep[j];
    return count;
}

static bool is_identity(const marey_mat4 *m)
{
    marey_mat4 id = marey_mat4_identity();
    return !memcmp(m->m, id.m, sizeof id.m);
}

/* n vectors of 3 floats (stride `stride`) through the linear part of `m`, normalised when
 * `unit`; into a new arena array of n × 3. */
static float *transform_dirs(marey_arena *ar, const float *src, uint32_t n, uint32_t stride,
                             const marey_mat3 *m, bool unit, marey_vec3 fallback)
{
    float *d = marey_arena_array(ar, (size_t)n * 3, sizeof(float));
    if (!d) return NULL;
    for (uint32_t v = 0; v < n; v++) {
        const float *s = src + (size_t)stride * v;
        marey_vec3 q = marey_mat3_mul_vec3(*m, marey_vec3_make(s[0], s[1], s[2]));
        if (unit) q = marey_vec3_normalize_or(q, fallback);
        d[3 * v] = q.x, d[3 * v + 1] = q.y, d[3 * v + 2] = q.z;
    }
    return d;
}

/* The morphed direction's delta in world space: f(base + delta) − f(base), f = the
 * transform (and normalisation, as for the base) of the part; exact for positions
 * (linear), and what a viewer that normalises the morphed normal gets for directions. */
static float *transform_deltas(marey_arena *ar, const float *base, uint32_t base_stride,
                               const float *delta, uint32_t n, const marey_mat3 *m, bool unit)
{
    float *d = marey_arena_array(ar, (size_t)n * 3, sizeof(float));
    if (!d) return NULL;
    for (uint32_t v = 0; v < n; v++) {
        const float *b = base ? base + (size_t)base_stride * v : NULL, *e = delta + 3 * (size_t)v;
        marey_vec3 q;
        if (unit && b) {
            marey_vec3 z = marey_vec3_make(0, 0, 1);
            marey_vec3 b0 = marey_vec3_normalize_or(
                marey_mat3_mul_vec3(*m, marey_vec3_make(b[0], b[1], b[2])), z);
            marey_vec3 b1 = marey_vec3_normalize_or(
                marey_mat3_mul_vec3(*m, marey_vec3_make(b[0] + e[0], b[1] + e[1], b[2] + e[2])), z);
            q = marey_vec3_sub(b1, b0);
        } else {
            q = marey_mat3_mul_vec3(*m, marey_vec3_make(e[0], e[1], e[2]));
        }
        d[3 * v] = q.x, d[3 * v + 1] = q.y, d[3 * v + 2] = q.z;
    }
    return d;
}

static marey_result fail_input(marey_rig_report *rep, marey_rig_input input, marey_error *error,
                               marey_result r, const char *message)
{
    rep->failed_input = input;
    return mareyi_fail(error, r, "%s", message);
}

marey_result marey_rig(const marey_asset *in, const marey_asset *sk, const marey_rig_options *options,
                       marey_asset **out_asset, marey_rig_report *report, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    marey_rig_report local_report;
    marey_rig_report *rep = report ? report : &local_report;
    memset(rep, 0, sizeof *rep);
    if (out_asset) *out_asset = NULL;
    if (!in || !sk || !out_asset)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "marey_rig: NULL mesh, skeleton or output");
    marey_rig_options opt;
    if (options) opt = *options;
    else memset(&opt, 0, sizeof opt);
    rig_scratch scratch;
    memset(&scratch, 0, sizeof scratch);
    scratch.allocator = &opt.allocator;
    marey_load_options lo;
    memset(&lo, 0, sizeof lo);
    lo.allocator = opt.allocator;
    lo.warning = opt.warning;
    lo.warning_user = opt.warning_user;
    marey_asset *out = marey_asset_create(&lo);
    if (!out) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    out->warning = opt.warning;
    out->warning_user = opt.warning_user;
    marey_result r = MAREY_OK;
    marey_arena *ar = &out->arena;

    /* ---- the mesh: every TRIANGLES primitive of every mesh node, in world space ---- */
    uint32_t nin = in->skeleton.joint_count;
    marey_mat4 *in_model = scratch_alloc(&scratch, nin, sizeof *in_model);
    uint32_t part_cap = 0;
    for (uint32_t i = 0; i < in->node_count; i++) {
        const marey_node *nd = &in->nodes[i];
        if (nd->mesh >= 0 && (uint32_t)nd->mesh < in->mesh_count)
            part_cap += in->meshes[nd->mesh].primitive_count;
    }
    rig_part *parts = scratch_alloc(&scratch, part_cap, sizeof *parts);
    if (!in_model || !parts) goto oom;
    if (nin) marey_fk_local_to_model(&in->skeleton, in->skeleton.rest, NULL, 0, nin, in_model);
    uint32_t part_count = 0, nv = 0, nt = 0;
    for (uint32_t i = 0; i < in->node_count; i++) {
        const marey_node *nd = &in->nodes[i];
        if (nd->mesh < 0 || (uint32_t)nd->mesh >= in->mesh_count) continue;
        const marey_mesh *m = &in->meshes[nd->mesh];
        for (uint32_t p = 0; p < m->primitive_count; p++) {
            const marey_primitive *pr = &m->primitives[p];
            if (pr->mode != MAREY_PRIMITIVE_TRIANGLES || !pr->vertex_count || !pr->positions) {
                rep->primitives_skipped++;
                continue;
            }
            uint32_t tris = (pr->indices ? pr->index_count : pr->vertex_count) / 3;
            /* 2^30 keeps every index product below 2^32 (3 × and 16 × counts). */
            if ((uint64_t)nv + pr->vertex_count > (1u << 30) || (uint64_t)nt + tris > (1u << 30)) {
                r = fail_input(rep, MAREY_RIG_INPUT_MESH, error, MAREY_ERROR_LIMIT,
                               "the meshes are too large to rig");
                goto done;
            }
            parts[part_count].src = pr;
            parts[part_count].node = nd;
            /* A skinned mesh as stored (its bind shape): its joints place it, and glTF
             * ignores its node's transform and its parents'. */
            bool skinned = nd->skin >= 0 && (uint32_t)nd->skin < in->skin_count && pr->influence_count;
            parts[part_count].world = !skinned && nd->joint < nin ? in_model[nd->joint] : marey_mat4_identity();
            parts[part_count].first_vertex = nv;
            part_count++;
            nv += pr->vertex_count;
            nt += tris;
        }
    }
    if (!part_count) {
        r = fail_input(rep, MAREY_RIG_INPUT_MESH, error, MAREY_ERROR_INVALID_DATA, "no triangle mesh to rig");
        goto done;
    }
    if (rep->primitives_skipped)
        marey_asset_warn_at(out, MAREY_WARNING_IGNORED, NULL, 0,
                            "the mesh: %u primitives that are not triangle lists left out", rep->primitives_skipped);
    float *all_pos = scratch_alloc(&scratch, (size_t)nv * 3, sizeof *all_pos);
    uint32_t *all_idx = scratch_alloc(&scratch, (size_t)nt * 3, sizeof *all_idx);
    if (!all_pos || !all_idx) goto oom;
    {
        size_t t = 0;
        for (uint32_t pi = 0; pi < part_count; pi++) {
            const marey_primitive *pr = parts[pi].src;
            for (uint32_t v = 0; v < pr->vertex_count; v++) {
                const float *s = pr->positions + 3 * (size_t)v;
                marey_vec3 q = marey_mat4_transform_point(parts[pi].world, marey_vec3_make(s[0], s[1], s[2]));
                float *o = all_pos + 3 * ((size_t)parts[pi].first_vertex + v);
                o[0] = q.x, o[1] = q.y, o[2] = q.z;
            }
            uint32_t count = pr->indices ? pr->index_count : pr->vertex_count;
            for (uint32_t c = 0; c + 2 < count; c += 3)
                for (uint32_t k = 0; k < 3; k++) {
                    uint32_t idx = pr->indices ? pr->indices[c + k] : c + k;
                    if (idx >= pr->vertex_count) {
                        rep->failed_input = MAREY_RIG_INPUT_MESH;
                        r = mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "index %u >= vertex count %u",
                                        idx, pr->vertex_count);
                        goto done;
                    }
                    all_idx[t++] = parts[pi].first_vertex + idx;
                }
        }
    }

    /* ---- the skeleton: the kept joints, their bind pose, their bones ---- */
    uint32_t nsk = sk->skeleton.joint_count;
    uint8_t *keep = scratch_alloc(&scratch, nsk, 1);
    uint8_t *has_child = scratch_alloc(&scratch, nsk, 1);
    int32_t *new_index = scratch_alloc(&scratch, nsk, sizeof *new_index);
    marey_mat4 *sk_model = scratch_alloc(&scratch, nsk, sizeof *sk_model);
    if (!keep || !has_child || !new_index || !sk_model) goto oom;
    uint32_t nj = select_joints(sk, keep, has_child);
    if (!nj) {
        r = fail_input(rep, MAREY_RIG_INPUT_SKELETON, error, MAREY_ERROR_INVALID_DATA, "no joints to rig with");
        goto done;
    }
    if (nj > 65535) {
        rep->failed_input = MAREY_RIG_INPUT_SKELETON;
        r = mareyi_fail(error, MAREY_ERROR_LIMIT, "%u joints: more than glTF's 16-bit joint indices", nj);
        goto done;
    }
    marey_fk_local_to_model(&sk->skeleton, sk->skeleton.rest, NULL, 0, nsk, sk_model);
    /* Output joint k = the k-th kept skeleton joint, so parents still come first. */
    {
        int32_t k = 0;
        for (uint32_t j = 0; j < nsk; j++) new_index[j] = keep[j] ? k++ : -1;
    }
    uint32_t k_infl = opt.weights.max_influences ? opt.weights.max_influences : 4;
    uint16_t *all_j = NULL;
    float *all_w = NULL;
    {
        /* Bones of the kept sub-skeleton, joints renumbered to output indices. */
        int32_t *sp = scratch_alloc(&scratch, nj, sizeof *sp);
        marey_mat4 *sm = scratch_alloc(&scratch, nj, sizeof *sm);
        if (!sp || !sm) goto oom;
        for (uint32_t j = 0; j < nsk; j++)
            if (keep[j]) {
                int32_t p = sk->skeleton.parents[j];
                sp[new_index[j]] = p >= 0 ? new_index[p] : -1;
                sm[new_index[j]] = sk_model[j];
            }
        marey_skeleton sub;
        memset(&sub, 0, sizeof sub);
        sub.joint_count = nj;
        sub.parents = sp;
        uint32_t nb = marey_weights_bones_from_skeleton(&sub, sm, &opt.bones, NULL, 0);
        marey_bone *bones = scratch_alloc(&scratch, nb, sizeof *bones);
        if (!bones) goto oom;
        marey_weights_bones_from_skeleton(&sub, sm, &opt.bones, bones, nb);
        if (k_infl > MAREY_WEIGHTS_MAX_INFLUENCES) k_infl = MAREY_WEIGHTS_MAX_INFLUENCES;
        all_j = scratch_alloc(&scratch, (size_t)nv * k_infl, sizeof *all_j);
        all_w = scratch_alloc(&scratch, (size_t)nv * k_infl, sizeof *all_w);
        if (!all_j || !all_w) goto oom;
        marey_weights_mesh wm = {nv, all_pos, nt, all_idx};
        r = marey_weights_compute(&wm, bones, nb, &opt.weights, all_j, all_w, &rep->weights, error);
        if (r != MAREY_OK) goto done;
        rep->vertices = nv;
        rep->triangles = nt;
        rep->bones = nb;
        rep->joints = nj;
        const marey_weights_report *w = &rep->weights;
        if (w->nonmanifold_edges || w->degenerate_triangles || w->vertices_unreferenced)
            marey_asset_warn_at(out, MAREY_WARNING_REPAIRED, NULL, 0,
                                "the mesh: %u non-manifold edges, %u degenerate triangles, %u vertices "
                                "in no triangle (handled, see docs/weights.md)",
                                w->nonmanifold_edges, w->degenerate_triangles, w->vertices_unreferenced);
    }

    /* ---- the output asset ---- */
    if (opt.format != MAREY_FORMAT_UNKNOWN) out->format = opt.format;
    uint32_t n_nodes = nj + 1;
    out->nodes = marey_arena_array(ar, n_nodes, sizeof *out->nodes);
    marey_transform *rest = marey_arena_array(ar, n_nodes, sizeof *rest);
    out->meshes = marey_arena_alloc(ar, sizeof *out->meshes);
    out->skins = marey_arena_alloc(ar, sizeof *out->skins);
    marey_primitive *prims = marey_arena_array(ar, part_count, sizeof *prims);
    uint32_t *skin_joints = marey_arena_array(ar, nj, sizeof *skin_joints);
    marey_mat4 *ibm = marey_arena_array(ar, nj, sizeof *ibm);
    if (!out->nodes || !rest || !out->meshes || !out->skins || !prims || !skin_joints || !ibm) goto oom;
    memset(out->nodes, 0, n_nodes * sizeof *out->nodes);
    memset(out->meshes, 0, sizeof *out->meshes);
    memset(out->skins, 0, sizeof *out->skins);
    out->node_count = n_nodes;
    for (uint32_t j = 0; j < nsk; j++) {
        if (!keep[j]) continue;
        int32_t o = new_index[j];
        marey_node *nd = &out->nodes[o];
        int32_t p = sk->skeleton.parents[j];
        const char *name = sk->skeleton.names ? sk->skeleton.names[j] : NULL;
        nd->name = name ? marey_arena_strdup(ar, name) : NULL;
        if (name && !nd->name) goto oom;
        nd->parent = p >= 0 ? new_index[p] : -1;
        nd->mesh = nd->skin = nd->camera = -1;
        nd->in_scene = true;
        rest[o] = sk->skeleton.rest[j];
        /* The inverse bind matrix: the joint's rest model matrix, inverted. A singular one
         * (a zero scale) cannot bind anything. */
        if (!marey_mat4_inverse(sk_model[j], &ibm[o])) {
            rep->failed_input = MAREY_RIG_INPUT_SKELETON;
            r = mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                            "joint %s has a singular rest transform (zero scale?)",
                            name ? name : "(unnamed)");
            goto done;
        }
        /* glTF wants the last row exactly (0 0 0 1). */
        ibm[o].m[3] = ibm[o].m[7] = ibm[o].m[11] = 0;
        ibm[o].m[15] = 1;
    }
    marey_node *mn = &out->nodes[nj];
    mn->name = marey_arena_strdup(ar, "mesh");
    mn->parent = -1;
    mn->mesh = 0;
    mn->skin = 0;
    mn->camera = -1;
    mn->in_scene = true;
    rest[nj] = marey_transform_identity();
    /* Morph targets: the output mesh holds every rigged mesh node's targets one after
     * the other (a primitive gets zero deltas for the other nodes' targets: glTF gives all
     * primitives of a mesh the same targets), and their default weights (node.weights,
     * else mesh.weights). */
    uint32_t target_total = 0;
    for (uint32_t pi = 0; pi < part_count; pi++) {
        if (pi && parts[pi].node == parts[pi - 1].node) {
            parts[pi].first_target = parts[pi - 1].first_target;
            continue;
        }
        parts[pi].first_target = target_total;
        uint32_t most = 0;
        const marey_mesh *m = &in->meshes[parts[pi].node->mesh];
        for (uint32_t p = 0; p < m->primitive_count; p++)
            if (m->primitives[p].target_count > most) most = m->primitives[p].target_count;
        target_total += most;
    }
    float *out_weights = NULL;
    if (target_total) {
        out_weights = marey_arena_array(ar, target_total, sizeof *out_weights);
        if (!out_weights) goto oom;
        memset(out_weights, 0, target_total * sizeof *out_weights);
        for (uint32_t pi = 0; pi < part_count; pi++) {
            const marey_node *nd = parts[pi].node;
            const marey_mesh *m = &in->meshes[nd->mesh];
            uint32_t wc = nd->weight_count && nd->weights ? nd->weight_count : m->weights ? m->weight_count : 0;
            const float *w = nd->weight_count && nd->weights ? nd->weights : m->weights;
            for (uint32_t t = 0; t < wc && t < parts[pi].src->target_count; t++)
                out_weights[parts[pi].first_target + t] = w[t];
        }
    }
    for (uint32_t pi = 0; pi < part_count; pi++) {
        const marey_primitive *src = parts[pi].src;
        marey_primitive *d = &prims[pi];
        uint32_t n = src->vertex_count;
        *d = *src;
        bool identity = is_identity(&parts[pi].world);
        marey_mat3 lin = marey_mat4_to_mat3(parts[pi].world);
        marey_mat3 nm = marey_mat4_normal_matrix(parts[pi].world);
        d->target_count = target_total;
        d->targets = NULL;
        if (target_total) {
            d->targets = marey_arena_array(ar, target_total, sizeof *d->targets);
            if (!d->targets) goto oom;
            memset(d->targets, 0, target_total * sizeof *d->targets);
        }
        for (uint32_t t = 0; t < src->target_count && src->targets; t++) {
            const marey_morph_target *st = &src->targets[t];
            marey_morph_target *dt = &d->targets[parts[pi].first_target + t];
            *dt = *st; /* the name and, in world = identity, the deltas as they are */
            if (identity) continue;
            if (st->positions &&
                !(dt->positions = transform_deltas(ar, NULL, 0, st->positions, n, &lin, false)))
                goto oom;
            if (st->normals && !(dt->normals = transform_deltas(ar, src->normals, 3, st->normals,
                                                                n, &nm, src->normals != NULL)))
                goto oom;
            if (st->tangents && !(dt->tangents = transform_deltas(ar, src->tangents, 4, st->tangents,
                                                                  n, &lin, src->tangents != NULL)))
                goto oom;
        }
        d->positions = marey_arena_array(ar, (size_t)n * 3, sizeof(float));
        d->joints = marey_arena_array(ar, (size_t)n * k_infl, sizeof *d->joints);
        d->weights = marey_arena_array(ar, (size_t)n * k_infl, sizeof *d->weights);
        if (!d->positions || !d->joints || !d->weights) goto oom;
        size_t v0 = parts[pi].first_vertex;
        memcpy(d->positions, all_pos + 3 * v0, (size_t)n * 3 * sizeof(float));
        memcpy(d->joints, all_j + v0 * k_infl, (size_t)n * k_infl * sizeof *d->joints);
        memcpy(d->weights, all_w + v0 * k_infl, (size_t)n * k_infl * sizeof *d->weights);
        d->influence_count = k_infl;
        /* Normals by the cofactor of the node's linear part (the inverse transpose up to a
         * positive factor), renormalised; tangents by the linear part, renormalised, their
         * handedness flipped by a mirroring transform. The identity keeps them as they
         * are. */
        if (src->normals && !identity &&
            !(d->normals = transform_dirs(ar, src->normals, n, 3, &nm, true, marey_vec3_make(0, 0, 1))))
            goto oom;
        if (src->tangents && !identity) {
            float *dirs = transform_dirs(ar, src->tangents, n, 4, &lin, true, marey_vec3_make(1, 0, 0));
            d->tangents = marey_arena_array(ar, (size_t)n * 4, sizeof(float));
            if (!dirs || !d->tangents) goto oom;
            float flip = marey_mat3_determinant(lin) < 0 ? -1.0f : 1.0f;
            for (uint32_t v = 0; v < n; v++) {
                memcpy(d->tangents + 4 * (size_t)v, dirs + 3 * (size_t)v, 3 * sizeof(float));
                d->tangents[4 * (size_t)v + 3] = flip * src->tangents[4 * (size_t)v + 3];
            }
        }
        if (src->material >= (int32_t)in->material_count) d->material = -1;
    }
    out->meshes[0].name = marey_arena_strdup(ar, "mesh");
    out->meshes[0].primitive_count = part_count;
    out->meshes[0].primitives = prims;
    out->meshes[0].weight_count = target_total;
    out->meshes[0].weights = out_weights;
    out->mesh_count = 1;
    /* Shared, read-only: the result is freed before the inputs. */
    out->materials = in->materials;
    out->material_count = in->material_count;
    out->textures = in->textures;
    out->texture_count = in->texture_count;
    out->images = in->images;
    out->image_count = in->image_count;
    out->samplers = in->samplers;
    out->sampler_count = in->sampler_count;
    r = marey_asset_build_skeleton(out, rest, error);
    if (r != MAREY_OK) {
        rep->failed_input = MAREY_RIG_INPUT_SKELETON;
        goto done;
    }
    for (uint32_t o = 0; o < nj; o++) skin_joints[o] = out->nodes[o].joint;
    out->skins[0].name = marey_arena_strdup(ar, "rig");
    out->skins[0].joint_count = nj;
    out->skins[0].joints = skin_joints;
    out->skins[0].inverse_bind = ibm;
    out->skins[0].skeleton_root = (int32_t)out->nodes[0].joint; /* output joint 0 is a root */
    out->skin_count = 1;
    /* Clips: the tracks on kept joints, renumbered; their keys stay the skeleton's. */
    if (sk->clip_count) {
        out->clips = marey_arena_array(ar, sk->clip_count, sizeof *out->clips);
        if (!out->clips) goto oom;
        for (uint32_t c = 0; c < sk->clip_count; c++) {
            const marey_clip *src = &sk->clips[c];
            marey_clip *dst = &out->clips[out->clip_count];
            memset(dst, 0, sizeof *dst);
            dst->name = src->name ? marey_arena_strdup(ar, src->name) : NULL;
            dst->tracks = marey_arena_array(ar, src->track_count ? src->track_count : 1, sizeof *dst->tracks);
            if (!dst->tracks || (src->name && !dst->name)) goto oom;
            for (uint32_t t = 0; t < src->track_count; t++) {
                const marey_track *tr = &src->tracks[t];
                if (tr->joint >= nsk || !keep[tr->joint] || tr->path == MAREY_TRACK_WEIGHTS) {
                    rep->tracks_dropped++;
                    continue;
                }
                marey_track *dt = &dst->tracks[dst->track_count++];
                *dt = *tr;
                dt->joint = out->nodes[new_index[tr->joint]].joint;
            }
            dst->duration = marey_clip_compute_duration(dst);
            if (dst->track_count) out->clip_count++;
        }
        if (rep->tracks_dropped)
            marey_asset_warn_at(out, MAREY_WARNING_IGNORED, NULL, 0,
                                "the skeleton's clips: %u tracks on joints outside the rig (or morph weights) left out",
                                rep->tracks_dropped);
    }
    scratch_free(&scratch);
    *out_asset = out;
    return MAREY_OK;
oom:
    r = mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
done:
    scratch_free(&scratch);
    marey_asset_free(out);
    return r;
}
