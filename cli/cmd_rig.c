/* marey rig IN --skeleton S --weights M -o OUT: skins a mesh to a skeleton with automatic
 * weights and writes a glTF that any viewer can play. */
#include "cli.h"

#include "marey/asset.h"
#include "marey/gltf.h"
#include "marey/heat.h"
#include "marey/io.h"
#include "marey/kinematics.h"
#include "marey/weights.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

const char marey_cli_rig_summary[] = "skin a mesh to a skeleton with automatic weights (euclid, heat, geodesic)";

static void usage(FILE *out)
{
    fprintf(out,
            "usage: marey rig IN.(obj|glb|gltf) --skeleton SKELETON.(json|glb|gltf|bvh)\n"
            "                 [--weights euclid|heat|geodesic] [options] -o OUT.(glb|gltf)\n\n"
            "Computes skinning weights of IN's meshes for the skeleton's bones in its rest pose\n"
            "and writes OUT: the meshes (in world space), the skeleton's joints as nodes, a skin\n"
            "with inverse bind matrices from the rest pose, and the skeleton file's clips (BVH\n"
            "motion, glTF animations) so the rig moves in any glTF viewer. The mesh and the\n"
            "skeleton must be in the same space and units. The output is written atomically:\n"
            "on any error OUT is left as it was.\n\n"
            "Skeleton JSON: {\"joints\": [{\"name\": \"hip\", \"parent\": null, \"translation\": [x,y,z],\n"
            "\"rotation\": [x,y,z,w], \"scale\": [x,y,z]}, ...]}, parents before children (by name\n"
            "or index); see docs/weights.md. From a glTF skeleton file, the joints of its first\n"
            "skin (and their ancestors) are used, or every node without a mesh when it has no skin.\n\n"
            "options:\n"
            "  --weights M          euclid (distance falloff), heat (bone heat, Baran & Popovic\n"
            "                       2007; the default), geodesic (surface distances)\n"
            "  --max-influences K   influences per vertex, 1..16 (default 4)\n"
            "  --falloff P          euclid/geodesic exponent of 1/d^P (default 2)\n"
            "  --prune W            drop weights below W (default 0.01; 0: keep all)\n"
            "  --leaf-bones         leaf joints get a bone of their own (half their parent's)\n"
            "  --threads N          threads for the visibility and distance passes (default: CPUs)\n"
            "  -o, --output OUT     the .glb or .gltf to write\n"
            "  -q, --quiet          no warnings or report\n"
            "  -h, --help           this text\n"
            "Exit status: 0 ok, 1 an input could not be loaded or OUT written, 2 bad usage.\n");
}

typedef struct rig_args {
    const char *in, *skeleton, *out;
    marey_weights_options wopt;
    marey_bone_options bopt;
    bool quiet;
} rig_args;

static void on_warning(void *user, const char *message)
{
    (void)user;
    fprintf(stderr, "marey rig: warning: %s\n", message);
}

static marey_result load_skeleton(const char *path, bool quiet, marey_asset **out, marey_error *err)
{
    marey_load_options lo;
    memset(&lo, 0, sizeof lo);
    lo.quiet = quiet;
    if (marey_cli_has_ext(path, ".json")) return marey_skeleton_json_load_file(path, &lo, out, err);
    return marey_asset_load_file(path, &lo, out, err);
}

/* Which skeleton joints become output joints: keep[j] = 1. */
static uint32_t select_joints(const marey_asset *s, uint8_t *keep)
{
    uint32_t nj = s->skeleton.joint_count;
    memset(keep, 0, nj);
    if (s->skin_count && s->skins[0].joint_count) {
        for (uint32_t k = 0; k < s->skins[0].joint_count; k++)
            if (s->skins[0].joints[k] < nj) keep[s->skins[0].joints[k]] = 1;
    } else {
        /* Every node, except those that only carry a mesh (a mesh node without children). */
        uint8_t *has_child = calloc(nj ? nj : 1, 1);
        if (!has_child) return 0;
        for (uint32_t j = 0; j < nj; j++)
            if (s->skeleton.parents[j] >= 0) has_child[s->skeleton.parents[j]] = 1;
        for (uint32_t j = 0; j < nj; j++) {
            uint32_t node = s->joint_nodes ? s->joint_nodes[j] : j;
            bool mesh_leaf = node < s->node_count && s->nodes[node].mesh >= 0 && !has_child[j];
            keep[j] = !mesh_leaf;
        }
        free(has_child);
    }
    /* Ancestors too, so the kept joints form closed hierarchies (children after parents:
     * walk from the end). */
    for (uint32_t j = nj; j-- > 0;)
        if (keep[j] && s->skeleton.parents[j] >= 0) keep[s->skeleton.parents[j]] = 1;
    uint32_t count = 0;
    for (uint32_t j = 0; j < nj; j++) count += keep[j];
    return count;
}

/* The input's triangle primitives, in world space. */
typedef struct mesh_part {
    const marey_primitive *src;
    marey_mat4 world;
    uint32_t first_vertex;
} mesh_part;

static int fail(const char *what, marey_result r, marey_error *err, const char *file)
{
    if (!err->file[0] && file) snprintf(err->file, sizeof err->file, "%s", file);
    return marey_cli_report(what, r, err);
}

static marey_vec3 xform_point(const marey_mat4 *m, const float *p)
{
    return marey_mat4_transform_point(*m, marey_vec3_make(p[0], p[1], p[2]));
}

static int run(const rig_args *args)
{
    marey_error err;
    memset(&err, 0, sizeof err);
    marey_load_options lo;
    memset(&lo, 0, sizeof lo);
    lo.quiet = args->quiet;
    marey_asset *in = NULL, *sk = NULL, *out = NULL;
    int rc = 1;
    marey_result r = marey_asset_load_file(args->in, &lo, &in, &err);
    if (r != MAREY_OK) return fail("rig", r, &err, args->in);
    memset(&err, 0, sizeof err);
    r = load_skeleton(args->skeleton, args->quiet, &sk, &err);
    if (r != MAREY_OK) {
        marey_asset_free(in);
        return fail("rig", r, &err, args->skeleton);
    }
    mesh_part *parts = NULL;
    marey_mat4 *in_model = NULL, *sk_model = NULL;
    uint8_t *keep = NULL;
    int32_t *new_index = NULL;
    float *all_pos = NULL;
    uint32_t *all_idx = NULL;
    uint16_t *all_j = NULL;
    float *all_w = NULL;
    marey_bone *bones = NULL;

    /* ---- the mesh: every TRIANGLES primitive of every mesh node, in world space ---- */
    uint32_t nin = in->skeleton.joint_count;
    in_model = malloc((nin ? nin : 1) * sizeof *in_model);
    parts = malloc((in->node_count ? in->node_count : 1) * 8 * sizeof *parts);
    if (!in_model || !parts) goto oom;
    marey_fk_local_to_model(&in->skeleton, in->skeleton.rest, NULL, 0, nin, in_model);
    uint32_t part_count = 0, part_cap = (in->node_count ? in->node_count : 1) * 8, nv = 0, nt = 0,
             skipped = 0;
    for (uint32_t i = 0; i < in->node_count; i++) {
        const marey_node *nd = &in->nodes[i];
        if (nd->mesh < 0 || (uint32_t)nd->mesh >= in->mesh_count) continue;
        const marey_mesh *m = &in->meshes[nd->mesh];
        for (uint32_t p = 0; p < m->primitive_count; p++) {
            const marey_primitive *pr = &m->primitives[p];
            if (pr->mode != MAREY_PRIMITIVE_TRIANGLES || !pr->vertex_count || !pr->positions) {
                skipped++;
                continue;
            }
            if (part_count == part_cap) {
                mesh_part *np = realloc(parts, 2 * part_cap * sizeof *parts);
                if (!np) goto oom;
                parts = np;
                part_cap *= 2;
            }
            uint32_t tris = (pr->indices ? pr->index_count : pr->vertex_count) / 3;
            if ((uint64_t)nv + pr->vertex_count > UINT32_MAX / 4 || (uint64_t)nt + tris > UINT32_MAX / 4) {
                memset(&err, 0, sizeof err);
                snprintf(err.message, sizeof err.message, "the meshes are too large to rig");
                r = MAREY_ERROR_LIMIT;
                rc = fail("rig", r, &err, args->in);
                goto cleanup;
            }
            parts[part_count].src = pr;
            parts[part_count].world = in_model[nd->joint];
            parts[part_count].first_vertex = nv;
            part_count++;
            nv += pr->vertex_count;
            nt += tris;
        }
    }
    if (!part_count) {
        memset(&err, 0, sizeof err);
        snprintf(err.message, sizeof err.message, "no triangle mesh to rig");
        rc = fail("rig", MAREY_ERROR_INVALID_DATA, &err, args->in);
        goto cleanup;
    }
    if (skipped && !args->quiet)
        fprintf(stderr, "marey rig: warning: %s: %u primitives that are not triangle lists left out\n",
                args->in, skipped);
    all_pos = malloc((size_t)nv * 3 * sizeof *all_pos);
    all_idx = malloc(((size_t)nt * 3 + 1) * sizeof *all_idx);
    if (!all_pos || !all_idx) goto oom;
    {
        size_t t = 0;
        for (uint32_t pi = 0; pi < part_count; pi++) {
            const marey_primitive *pr = parts[pi].src;
            for (uint32_t v = 0; v < pr->vertex_count; v++) {
                marey_vec3 q = xform_point(&parts[pi].world, pr->positions + 3 * (size_t)v);
                float *o = all_pos + 3 * ((size_t)parts[pi].first_vertex + v);
                o[0] = q.x, o[1] = q.y, o[2] = q.z;
            }
            uint32_t count = pr->indices ? pr->index_count : pr->vertex_count;
            for (uint32_t c = 0; c + 2 < count; c += 3)
                for (int k = 0; k < 3; k++) {
                    uint32_t idx = pr->indices ? pr->indices[c + k] : c + (uint32_t)k;
                    if (idx >= pr->vertex_count) {
                        memset(&err, 0, sizeof err);
                        snprintf(err.message, sizeof err.message,
                                 "index %u >= vertex count %u", idx, pr->vertex_count);
                        rc = fail("rig", MAREY_ERROR_INVALID_DATA, &err, args->in);
                        goto cleanup;
                    }
                    all_idx[t++] = parts[pi].first_vertex + idx;
                }
        }
    }

    /* ---- the skeleton: selected joints, bind pose, bones ---- */
    uint32_t nsk = sk->skeleton.joint_count;
    keep = malloc(nsk ? nsk : 1);
    new_index = malloc((nsk ? nsk : 1) * sizeof *new_index);
    sk_model = malloc((nsk ? nsk : 1) * sizeof *sk_model);
    if (!keep || !new_index || !sk_model) goto oom;
    uint32_t nj = select_joints(sk, keep);
    if (!nj) {
        memset(&err, 0, sizeof err);
        snprintf(err.message, sizeof err.message, "no joints to rig with");
        rc = fail("rig", MAREY_ERROR_INVALID_DATA, &err, args->skeleton);
        goto cleanup;
    }
    if (nj > 65535) {
        memset(&err, 0, sizeof err);
        snprintf(err.message, sizeof err.message, "%u joints: more than glTF's 16-bit joint indices", nj);
        rc = fail("rig", MAREY_ERROR_LIMIT, &err, args->skeleton);
        goto cleanup;
    }
    marey_fk_local_to_model(&sk->skeleton, sk->skeleton.rest, NULL, 0, nsk, sk_model);
    /* Output joint k = the k-th kept skeleton joint (parents first stays true). */
    {
        int32_t k = 0;
        for (uint32_t j = 0; j < nsk; j++) new_index[j] = keep[j] ? k++ : -1;
    }
    {
        /* Bones of the kept sub-skeleton, joints renumbered to output indices. */
        marey_skeleton sub;
        memset(&sub, 0, sizeof sub);
        sub.joint_count = nj;
        int32_t *sp = malloc(nj * sizeof *sp);
        marey_mat4 *sm = malloc(nj * sizeof *sm);
        if (!sp || !sm) {
            free(sp);
            free(sm);
            goto oom;
        }
        for (uint32_t j = 0; j < nsk; j++)
            if (keep[j]) {
                int32_t p = sk->skeleton.parents[j];
                sp[new_index[j]] = p >= 0 ? new_index[p] : -1;
                sm[new_index[j]] = sk_model[j];
            }
        sub.parents = sp;
        uint32_t nb = marey_weights_bones_from_skeleton(&sub, sm, &args->bopt, NULL, 0);
        bones = malloc((nb ? nb : 1) * sizeof *bones);
        if (bones) marey_weights_bones_from_skeleton(&sub, sm, &args->bopt, bones, nb);
        free(sp);
        free(sm);
        if (!bones) goto oom;
        uint32_t k = args->wopt.max_influences ? args->wopt.max_influences : 4;
        all_j = malloc((size_t)nv * k * sizeof *all_j);
        all_w = malloc((size_t)nv * k * sizeof *all_w);
        if (!all_j || !all_w) goto oom;
        marey_weights_mesh wm = {nv, all_pos, nt, all_idx};
        marey_weights_report rep;
        memset(&err, 0, sizeof err);
        double t0 = marey_cli_now_seconds();
        r = marey_weights_compute(&wm, bones, nb, &args->wopt, all_j, all_w, &rep, &err);
        if (r != MAREY_OK) {
            rc = fail("rig", r, &err, args->in);
            goto cleanup;
        }
        if (!args->quiet) {
            fprintf(stderr,
                    "marey rig: %s weights: %u vertices (%u welded), %u triangles, %u bones, %u joints, "
                    "%.3f s\n",
                    marey_weights_method_name(args->wopt.method), nv, rep.vertices_welded, nt, nb, nj,
                    marey_cli_now_seconds() - t0);
            if (args->wopt.method != MAREY_WEIGHTS_METHOD_EUCLIDEAN)
                fprintf(stderr, "marey rig: %u connected parts; %u vertices see no bone", rep.components,
                        rep.vertices_invisible);
            if (rep.components_fallback || rep.components_euclidean || rep.vertices_fallback)
                fprintf(stderr, "; fallbacks: %u parts by nearest bone, %u by Euclidean weights, %u vertices",
                        rep.components_fallback, rep.components_euclidean, rep.vertices_fallback);
            if (args->wopt.method != MAREY_WEIGHTS_METHOD_EUCLIDEAN) fputc('\n', stderr);
            if (rep.nonmanifold_edges || rep.degenerate_triangles || rep.vertices_unreferenced)
                fprintf(stderr,
                        "marey rig: warning: %u non-manifold edges, %u degenerate triangles, %u "
                        "vertices in no triangle (handled, see docs/weights.md)\n",
                        rep.nonmanifold_edges, rep.degenerate_triangles, rep.vertices_unreferenced);
        }
    }

    /* ---- the output asset ---- */
    out = marey_asset_create(NULL);
    if (!out) goto oom;
    {
        marey_arena *ar = &out->arena;
        uint32_t k = args->wopt.max_influences ? args->wopt.max_influences : 4;
        uint32_t n_nodes = nj + 1;
        out->format = marey_cli_has_ext(args->out, ".glb") ? MAREY_FORMAT_GLB : MAREY_FORMAT_GLTF;
        out->nodes = marey_arena_array(ar, n_nodes, sizeof *out->nodes);
        marey_transform *rest = marey_arena_array(ar, n_nodes, sizeof *rest);
        out->meshes = marey_arena_alloc(ar, sizeof *out->meshes);
        out->skins = marey_arena_alloc(ar, sizeof *out->skins);
        marey_primitive *prims = marey_arena_array(ar, part_count, sizeof *prims);
        uint32_t *skin_joints = marey_arena_array(ar, nj, sizeof *skin_joints);
        marey_mat4 *ibm = marey_arena_array(ar, nj, sizeof *ibm);
        if (!out->nodes || !rest || !out->meshes || !out->skins || !prims || !skin_joints || !ibm)
            goto oom;
        out->node_count = n_nodes;
        /* Output joint 0, the first kept joint, is a root (parents come first). */
        uint32_t root = 0;
        for (uint32_t j = 0; j < nsk; j++) {
            if (!keep[j]) continue;
            int32_t o = new_index[j];
            marey_node *nd = &out->nodes[o];
            int32_t p = sk->skeleton.parents[j];
            nd->name = sk->skeleton.names ? sk->skeleton.names[j] : NULL;
            nd->parent = p >= 0 ? new_index[p] : -1;
            nd->mesh = nd->skin = -1;
            nd->in_scene = true;
            rest[o] = sk->skeleton.rest[j];
            /* The inverse bind matrix: the joint's rest model matrix, inverted. A singular
             * one (a zero scale) cannot bind anything. */
            if (!marey_mat4_inverse(sk_model[j], &ibm[o])) {
                memset(&err, 0, sizeof err);
                snprintf(err.message, sizeof err.message,
                         "joint %s has a singular rest transform (zero scale?)",
                         nd->name ? nd->name : "(unnamed)");
                rc = fail("rig", MAREY_ERROR_INVALID_DATA, &err, args->skeleton);
                goto cleanup;
            }
            /* glTF wants the last row exactly (0 0 0 1). */
            ibm[o].m[3] = ibm[o].m[7] = ibm[o].m[11] = 0;
            ibm[o].m[15] = 1;
            skin_joints[o] = (uint32_t)o; /* node o; remapped to joints after the build */
        }
        marey_node *mn = &out->nodes[nj];
        mn->name = marey_arena_strdup(ar, "mesh");
        mn->parent = -1;
        mn->mesh = 0;
        mn->skin = 0;
        mn->in_scene = true;
        rest[nj] = marey_transform_identity();
        for (uint32_t pi = 0; pi < part_count; pi++) {
            const marey_primitive *src = parts[pi].src;
            marey_primitive *d = &prims[pi];
            uint32_t n = src->vertex_count;
            *d = *src;
            d->target_count = 0;
            d->targets = NULL;
            d->positions = marey_arena_array(ar, (size_t)n * 3, sizeof(float));
            d->joints = marey_arena_array(ar, (size_t)n * k, sizeof *d->joints);
            d->weights = marey_arena_array(ar, (size_t)n * k, sizeof *d->weights);
            if (!d->positions || !d->joints || !d->weights) goto oom;
            memcpy(d->positions, all_pos + 3 * (size_t)parts[pi].first_vertex, (size_t)n * 3 * sizeof(float));
            memcpy(d->joints, all_j + (size_t)parts[pi].first_vertex * k, (size_t)n * k * sizeof *d->joints);
            memcpy(d->weights, all_w + (size_t)parts[pi].first_vertex * k, (size_t)n * k * sizeof *d->weights);
            d->influence_count = k;
            if (src->normals) {
                /* Normals by the cofactor of the node's linear part (inverse transpose up to a
                 * positive factor), renormalised. */
                marey_mat3 nm = marey_mat4_normal_matrix(parts[pi].world);
                d->normals = marey_arena_array(ar, (size_t)n * 3, sizeof(float));
                if (!d->normals) goto oom;
                for (uint32_t v = 0; v < n; v++) {
                    const float *s = src->normals + 3 * (size_t)v;
                    marey_vec3 q = marey_vec3_normalize_or(
                        marey_mat3_mul_vec3(nm, marey_vec3_make(s[0], s[1], s[2])), marey_vec3_make(0, 0, 1));
                    d->normals[3 * v] = q.x, d->normals[3 * v + 1] = q.y, d->normals[3 * v + 2] = q.z;
                }
            }
            /* Tangents would need the same care; viewers recompute them. */
            d->tangents = NULL;
            if (src->material >= (int32_t)in->material_count) d->material = -1;
        }
        out->meshes[0].name = marey_arena_strdup(ar, "mesh");
        out->meshes[0].primitive_count = part_count;
        out->meshes[0].primitives = prims;
        out->mesh_count = 1;
        out->materials = in->materials; /* the input stays alive until the file is written */
        out->material_count = in->material_count;
        r = marey_asset_build_skeleton(out, rest, &err);
        if (r != MAREY_OK) {
            rc = fail("rig", r, &err, args->skeleton);
            goto cleanup;
        }
        for (uint32_t o = 0; o < nj; o++) skin_joints[o] = out->nodes[o].joint;
        out->skins[0].name = marey_arena_strdup(ar, "rig");
        out->skins[0].joint_count = nj;
        out->skins[0].joints = skin_joints;
        out->skins[0].inverse_bind = ibm;
        out->skins[0].skeleton_root = (int32_t)out->nodes[root].joint;
        out->skin_count = 1;
        /* Clips: tracks on kept joints, renumbered; the curves' keys stay in the skeleton
         * asset, alive until the file is written. */
        if (sk->clip_count) {
            out->clips = marey_arena_array(ar, sk->clip_count, sizeof *out->clips);
            if (!out->clips) goto oom;
            uint32_t dropped = 0;
            for (uint32_t c = 0; c < sk->clip_count; c++) {
                const marey_clip *src = &sk->clips[c];
                marey_clip *dst = &out->clips[out->clip_count];
                dst->name = src->name;
                dst->tracks = marey_arena_array(ar, src->track_count ? src->track_count : 1, sizeof *dst->tracks);
                if (!dst->tracks) goto oom;
                for (uint32_t t = 0; t < src->track_count; t++) {
                    const marey_track *tr = &src->tracks[t];
                    if (tr->joint >= nsk || !keep[tr->joint] || tr->path == MAREY_TRACK_WEIGHTS) {
                        dropped++;
                        continue;
                    }
                    marey_track *dt = &dst->tracks[dst->track_count++];
                    *dt = *tr;
                    dt->joint = out->nodes[new_index[tr->joint]].joint;
                }
                dst->duration = marey_clip_compute_duration(dst);
                if (dst->track_count) out->clip_count++;
            }
            if (dropped && !args->quiet)
                fprintf(stderr, "marey rig: warning: %s: %u tracks on joints outside the rig (or morph "
                        "weights) left out\n", args->skeleton, dropped);
        }
    }
    {
        marey_gltf_write_options go;
        memset(&go, 0, sizeof go);
        go.quiet = args->quiet;
        go.warning = args->quiet ? NULL : on_warning;
        memset(&err, 0, sizeof err);
        r = marey_gltf_write_file(out, args->out, &go, &err);
        if (r != MAREY_OK) {
            rc = fail("rig", r, &err, args->out);
            goto cleanup;
        }
    }
    rc = 0;
    goto cleanup;
oom:
    memset(&err, 0, sizeof err);
    snprintf(err.message, sizeof err.message, "out of memory");
    rc = marey_cli_report("rig", MAREY_ERROR_OUT_OF_MEMORY, &err);
cleanup:
    free(parts);
    free(in_model);
    free(sk_model);
    free(keep);
    free(new_index);
    free(all_pos);
    free(all_idx);
    free(all_j);
    free(all_w);
    free(bones);
    marey_asset_free(out);
    marey_asset_free(sk);
    marey_asset_free(in);
    return rc;
}

int marey_cli_rig(int argc, char **argv)
{
    rig_args args;
    memset(&args, 0, sizeof args);
    args.wopt.method = MAREY_WEIGHTS_METHOD_HEAT;
    args.wopt.heat_solver = marey_heat_cholmod_solve; /* marey-heat: CHOLMOD for bone heat */
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    args.wopt.thread_count = ncpu > 0 && ncpu < 64 ? (uint32_t)ncpu : 1;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        bool has_next = i + 1 < argc;
        char *end = NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return 0;
        } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
            args.quiet = true;
        } else if (!strcmp(a, "--leaf-bones")) {
            args.bopt.leaf_bones = true;
        } else if (!strcmp(a, "--skeleton") && has_next) {
            args.skeleton = argv[++i];
        } else if ((!strcmp(a, "-o") || !strcmp(a, "--output")) && has_next) {
            args.out = argv[++i];
        } else if (!strcmp(a, "--weights") && has_next) {
            if (!marey_weights_method_parse(argv[++i], &args.wopt.method))
                return marey_cli_usage_error("rig", "--weights takes euclid, heat or geodesic, not '%s'",
                                             argv[i]);
        } else if (!strcmp(a, "--max-influences") && has_next) {
            unsigned long k = strtoul(argv[++i], &end, 10);
            if (!*argv[i] || *end || k < 1 || k > MAREY_WEIGHTS_MAX_INFLUENCES)
                return marey_cli_usage_error("rig", "--max-influences takes 1..%d, not '%s'",
                                             MAREY_WEIGHTS_MAX_INFLUENCES, argv[i]);
            args.wopt.max_influences = (uint32_t)k;
        } else if (!strcmp(a, "--falloff") && has_next) {
            double f = strtod(argv[++i], &end);
            if (!*argv[i] || *end || !(f > 0) || !(f <= 64))
                return marey_cli_usage_error("rig", "--falloff takes an exponent in (0, 64], not '%s'", argv[i]);
            args.wopt.falloff = (float)f;
        } else if (!strcmp(a, "--prune") && has_next) {
            double f = strtod(argv[++i], &end);
            if (!*argv[i] || *end || !(f >= 0) || !(f < 1))
                return marey_cli_usage_error("rig", "--prune takes a weight in [0, 1), not '%s'", argv[i]);
            args.wopt.prune = f == 0 ? -1.0f : (float)f;
        } else if (!strcmp(a, "--threads") && has_next) {
            unsigned long t = strtoul(argv[++i], &end, 10);
            if (!*argv[i] || *end || t < 1 || t > 64)
                return marey_cli_usage_error("rig", "--threads takes 1..64, not '%s'", argv[i]);
            args.wopt.thread_count = (uint32_t)t;
        } else if (!strcmp(a, "--skeleton") || !strcmp(a, "-o") || !strcmp(a, "--output") ||
                   !strcmp(a, "--weights") || !strcmp(a, "--max-influences") ||
                   !strcmp(a, "--falloff") || !strcmp(a, "--prune") || !strcmp(a, "--threads")) {
            return marey_cli_usage_error("rig", "%s needs a value", a);
        } else if (a[0] == '-' && a[1]) {
            return marey_cli_usage_error("rig", "unknown option '%s'", a);
        } else if (!args.in) {
            args.in = a;
        } else {
            return marey_cli_usage_error("rig", "too many arguments ('%s')", a);
        }
    }
    if (!args.in) return marey_cli_usage_error("rig", "needs an input mesh (IN.obj, .glb, .gltf)");
    if (!args.skeleton) return marey_cli_usage_error("rig", "needs --skeleton SKELETON.(json|glb|gltf|bvh)");
    if (!args.out) return marey_cli_usage_error("rig", "needs -o OUT.(glb|gltf)");
    if (!marey_cli_has_ext(args.in, ".obj") && !marey_cli_has_ext(args.in, ".glb") &&
        !marey_cli_has_ext(args.in, ".gltf"))
        return marey_cli_usage_error("rig", "'%s': the mesh must be .obj, .glb or .gltf", args.in);
    if (!marey_cli_has_ext(args.skeleton, ".json") && !marey_cli_has_ext(args.skeleton, ".glb") &&
        !marey_cli_has_ext(args.skeleton, ".gltf") && !marey_cli_has_ext(args.skeleton, ".bvh"))
        return marey_cli_usage_error("rig", "'%s': the skeleton must be .json, .glb, .gltf or .bvh",
                                     args.skeleton);
    if (!marey_cli_has_ext(args.out, ".glb") && !marey_cli_has_ext(args.out, ".gltf"))
        return marey_cli_usage_error("rig", "'%s': the output must be .glb or .gltf", args.out);
    return run(&args);
}
