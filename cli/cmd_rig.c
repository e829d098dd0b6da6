/* marey rig IN --skeleton S --weights M -o OUT: skins a mesh to a skeleton with automatic
 * weights (marey_rig, marey/rig.h) and writes a glTF that any viewer can play. */
#include "cli.h"

#include "marey/formats.h"
#include "marey/asset.h"
#include "marey/gltf.h"
#include "marey/heat.h"
#include "marey/io.h"
#include "marey/kinematics.h"
#include "marey/rig.h"
#include "marey/weights.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

const char marey_cli_rig_summary[] = "skin a mesh to a skeleton with automatic weights (euclid, heat, geodesic)";

static marey_result load_skeleton(const char *path, bool quiet, marey_asset **out, marey_error *err)
{
    marey_load_options lo = marey_cli_load_options(path, quiet);
    if (marey_cli_has_ext(path, ".json")) return marey_skeleton_json_load_file(path, &lo, out, err);
    return marey_asset_load_file(path, &lo, out, err);
}

static int fail(marey_result r, marey_error *err, const char *file)
{
    if (!err->file[0] && file) snprintf(err->file, sizeof err->file, "%s", file);
    return marey_cli_report("rig", r, err);
}

/* ---- mesh and skeleton at different scales ----------------------------------------------
 * A mesh in metres and a motion-capture skeleton in inches or centimetres (CesiumMan, 1.5
 * units tall, and a CMU BVH, about 25) rig to nonsense weights. The two bounding boxes
 * tell: the mesh's vertices where marey_rig places them (each mesh node's rest world
 * matrix), the skeleton's joints in its rest pose. */

typedef struct box3 {
    float lo[3], hi[3];
} box3;

static void box_add(box3 *b, const float *p)
{
    for (int k = 0; k < 3; k++) {
        if (p[k] < b->lo[k]) b->lo[k] = p[k];
        if (p[k] > b->hi[k]) b->hi[k] = p[k];
    }
}

/* The largest side; 0 for an empty box. */
static float box_size(const box3 *b)
{
    float s = 0;
    for (int k = 0; k < 3; k++)
        if (b->hi[k] - b->lo[k] > s) s = b->hi[k] - b->lo[k];
    return s;
}

/* The rest pose's model matrices (NULL when there are no joints or no memory). */
static marey_mat4 *rest_model(const marey_skeleton *s)
{
    if (!s->joint_count) return NULL;
    marey_mat4 *m = malloc(sizeof *m * s->joint_count);
    if (m) marey_fk_local_to_model(s, s->rest, NULL, 0, s->joint_count, m);
    return m;
}

static box3 mesh_box(const marey_asset *a)
{
    box3 b = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
    marey_mat4 *model = rest_model(&a->skeleton);
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *nd = &a->nodes[i];
        if (nd->mesh < 0 || (uint32_t)nd->mesh >= a->mesh_count) continue;
        marey_mat4 w = model && nd->joint < a->skeleton.joint_count ? model[nd->joint] : marey_mat4_identity();
        const marey_mesh *m = &a->meshes[nd->mesh];
        for (uint32_t p = 0; p < m->primitive_count; p++) {
            const marey_primitive *pr = &m->primitives[p];
            for (uint32_t v = 0; pr->positions && v < pr->vertex_count; v++) {
                const float *s = pr->positions + 3 * (size_t)v;
                marey_vec3 q = marey_mat4_transform_point(w, marey_vec3_make(s[0], s[1], s[2]));
                float f[3] = {q.x, q.y, q.z};
                box_add(&b, f);
            }
        }
    }
    free(model);
    return b;
}

static box3 joint_box(const marey_skeleton *s)
{
    box3 b = {{INFINITY, INFINITY, INFINITY}, {-INFINITY, -INFINITY, -INFINITY}};
    marey_mat4 *model = rest_model(s);
    for (uint32_t j = 0; model && j < s->joint_count; j++) box_add(&b, &model[j].m[12]);
    free(model);
    return b;
}

/* p' = k p + d for a translation's components (d only for a root joint's). */
static void fit_values(float *v, size_t n, uint32_t stride, float k, const float *d)
{
    for (size_t i = 0; i < n; i++) v[i] = k * v[i] + (d ? d[i % stride] : 0);
}

/* Scales the skeleton by k about the origin, then moves it by d: every local rest
 * translation and every translation key is multiplied by k (a joint's world position is
 * a sum of rotated translations, so all of it scales), and the roots' also moved by d.
 * The curves live in the asset's own memory, which is writable; rotations and scales
 * stay as they are. */
static void fit_skeleton(marey_asset *a, float k, const float d[3])
{
    marey_skeleton *s = &a->skeleton;
    for (uint32_t j = 0; j < s->joint_count; j++) {
        marey_vec3 *t = &s->rest[j].translation;
        bool root = s->parents[j] < 0;
        t->x = k * t->x + (root ? d[0] : 0);
        t->y = k * t->y + (root ? d[1] : 0);
        t->z = k * t->z + (root ? d[2] : 0);
    }
    for (uint32_t c = 0; c < a->clip_count; c++)
        for (uint32_t i = 0; i < a->clips[c].track_count; i++) {
            marey_track *tr = &a->clips[c].tracks[i];
            if (tr->path != MAREY_TRACK_TRANSLATION || tr->joint >= s->joint_count || tr->curve.dim != 3)
                continue;
            marey_curve *cv = &tr->curve;
            const float *dd = s->parents[tr->joint] < 0 ? d : NULL;
            size_t n = (size_t)cv->key_count * 3;
            fit_values((float *)(uintptr_t)cv->values, n, 3, k, dd);
            /* Tangents are rates: scaled, never moved. */
            if (cv->in_tangents) fit_values((float *)(uintptr_t)cv->in_tangents, n, 3, k, NULL);
            if (cv->out_tangents) fit_values((float *)(uintptr_t)cv->out_tangents, n, 3, k, NULL);
            /* Handles: (time, value) pairs, in then out, per key and component. */
            if (cv->handles) {
                float *h = (float *)(uintptr_t)cv->handles;
                for (size_t e = 0; e < n; e++)
                    for (int side = 0; side < 2; side++) {
                        float *val = &h[4 * e + 2 * (size_t)side + 1];
                        *val = k * *val + (dd ? dd[e % 3] : 0);
                    }
            }
        }
}

/* Warns when the skeleton's size is outside [1/2, 2] times the mesh's, or with `fit`
 * scales and centres it onto the mesh's box (saying so). */
static void check_scale(const marey_asset *mesh, marey_asset *sk, bool fit, bool quiet, const char *skeleton)
{
    box3 mb = mesh_box(mesh), jb = joint_box(&sk->skeleton);
    float ms = box_size(&mb), js = box_size(&jb);
    if (!(ms > 0) || !(js > 0) || !isfinite(ms) || !isfinite(js)) return;
    float ratio = js / ms;
    if (!fit) {
        if (ratio < 0.5f || ratio > 2.0f)
            marey_cli_warn(quiet, skeleton,
                           "the skeleton is %.3g times the mesh's size (%.3g against %.3g units, the "
                           "largest sides of their boxes): the weights will not fit; --fit scales and "
                           "centres the skeleton onto the mesh",
                           (double)ratio, (double)js, (double)ms);
        return;
    }
    float k = ms / js, d[3];
    for (int c = 0; c < 3; c++)
        d[c] = 0.5f * (mb.lo[c] + mb.hi[c]) - k * 0.5f * (jb.lo[c] + jb.hi[c]);
    fit_skeleton(sk, k, d);
    marey_cli_warn(quiet, skeleton, "--fit: skeleton scaled by %.4g and moved by (%.4g, %.4g, %.4g) "
                   "onto the mesh's box", (double)k, (double)d[0], (double)d[1], (double)d[2]);
}

/* The report: one line (two for heat and geodesic) on stderr, or JSON on stdout. */
static void print_report(const marey_rig_options *ro, const marey_rig_report *rep, double seconds,
                         const char *out, bool json, bool quiet)
{
    const marey_weights_report *w = &rep->weights;
    const char *method = marey_weights_method_name(ro->weights.method);
    if (json) {
        marey_cli_buf b = {0};
        marey_cli_buf_printf(&b, "{\"output\":");
        marey_cli_buf_json_string(&b, out);
        marey_cli_buf_printf(&b,
                             ",\"weights\":\"%s\",\"vertices\":%u,\"welded\":%u,\"triangles\":%u,"
                             "\"bones\":%u,\"joints\":%u,\"seconds\":%.6f,\"components\":%u,"
                             "\"invisible\":%u,\"fallbackParts\":%u,\"euclideanParts\":%u,"
                             "\"fallbackVertices\":%u,\"nonmanifoldEdges\":%u,\"degenerateTriangles\":%u,"
                             "\"unreferencedVertices\":%u,\"skippedPrimitives\":%u,\"droppedTracks\":%u}\n",
                             method, rep->vertices, w->vertices_welded, rep->triangles, rep->bones,
                             rep->joints, seconds, w->components, w->vertices_invisible,
                             w->components_fallback, w->components_euclidean, w->vertices_fallback,
                             w->nonmanifold_edges, w->degenerate_triangles, w->vertices_unreferenced,
                             rep->primitives_skipped, rep->tracks_dropped);
        if (!b.failed) fwrite(b.data, 1, b.size, stdout);
        marey_cli_buf_free(&b);
        return;
    }
    if (quiet) return;
    fprintf(stderr, "marey rig: %s weights: %u vertices (%u welded), %u triangles, %u bones, %u joints, %.3f s\n",
            method, rep->vertices, w->vertices_welded, rep->triangles, rep->bones, rep->joints, seconds);
    if (ro->weights.method != MAREY_WEIGHTS_METHOD_EUCLIDEAN)
        fprintf(stderr, "marey rig: %u connected parts; %u vertices see no bone", w->components,
                w->vertices_invisible);
    if (w->components_fallback || w->components_euclidean || w->vertices_fallback)
        fprintf(stderr, "; fallbacks: %u parts by nearest bone, %u by Euclidean weights, %u vertices",
                w->components_fallback, w->components_euclidean, w->vertices_fallback);
    if (ro->weights.method != MAREY_WEIGHTS_METHOD_EUCLIDEAN) fputc('\n', stderr);
}

int marey_cli_rig(int argc, char **argv)
{
    const char *in = NULL, *skeleton = NULL, *out = NULL, *method = "heat";
    bool quiet = false, json = false, fit = false;
    float prune = 0;
    marey_rig_options ro;
    memset(&ro, 0, sizeof ro);
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    ro.weights.thread_count = ncpu > 0 && ncpu < 64 ? (uint32_t)ncpu : 1;
    ro.weights.heat_solver = marey_heat_cholmod_solve; /* marey-heat: CHOLMOD for bone heat */
    ro.weights.heat_solver = marey_heat_cholmod_solve; /* marey-heat: CHOLMOD for bone heat */
    marey_cli_option options[] = {
        {"--skeleton", 0, MAREY_CLI_STRING, &skeleton, 0, 0, "the skeleton to skin to", "FILE", NULL, 0,
         NULL, NULL, 0},
        {"--weights", 0, MAREY_CLI_STRING, &method, 0, 0,
         "euclid (distance falloff), heat (bone heat, Baran & Popovic\n"
         "2007; the default), geodesic (surface distances)",
         "M", NULL, 0, NULL, NULL, 0},
        {"--max-influences", 0, MAREY_CLI_UINT, &ro.weights.max_influences, 1, MAREY_WEIGHTS_MAX_INFLUENCES,
         "influences per vertex, 1..16 (default 4)", "K", NULL, 0, NULL, NULL, 0},
        {"--falloff", 0, MAREY_CLI_FLOAT, &ro.weights.falloff, 0, 64,
         "euclid/geodesic exponent of 1/d^P (default 2)", "P", NULL, MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        {"--prune", 0, MAREY_CLI_FLOAT, &prune, 0, 1, "drop weights below W (default 0.01; 0: keep all)", "W",
         NULL, MAREY_CLI_MAX_EXCLUSIVE, NULL, NULL, 0},
        {"--leaf-bones", 0, MAREY_CLI_FLAG, &ro.bones.leaf_bones, 0, 0,
         "leaf joints get a bone of their own (half their parent's)", NULL, NULL, 0, NULL, NULL, 0},
        {"--fit", 0, MAREY_CLI_FLAG, &fit, 0, 0,
         "scale and centre the skeleton (its rest pose and its clips'\n"
         "translations) so that its joints' box spans the mesh's", NULL, NULL, 0, NULL, NULL, 0},
        {"--threads", 0, MAREY_CLI_UINT, &ro.weights.thread_count, 1, 64,
         "threads for the visibility and distance passes (default: CPUs)", "N", NULL, 0, NULL, NULL, 0},
        MAREY_CLI_OPT_OUTPUT(&out, "OUT", "the .glb or .gltf to write"),
        MAREY_CLI_OPT_JSON(&json),
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "rig",
        "IN.(obj|glb|gltf) --skeleton SKELETON.(json|glb|gltf|bvh)\n"
        "    [--weights euclid|heat|geodesic] [options] -o OUT.(glb|gltf)",
        "Computes skinning weights of IN's meshes for the skeleton's bones in its rest pose\n"
        "and writes OUT: the meshes (in world space, with their morph targets, tangents,\n"
        "materials and textures), the skeleton's joints as nodes, a skin\n"
        "with inverse bind matrices from the rest pose, and the skeleton file's clips (BVH\n"
        "motion, glTF animations) so the rig moves in any glTF viewer. The mesh and the\n"
        "skeleton must be in the same space and units: a skeleton more than twice or less\n"
        "than half the mesh's size is warned about, and --fit scales it to the mesh. The\n"
        "output is written atomically: on any error OUT is left as it was. Reports what\n"
        "was done on stderr (with --json: as JSON on stdout).\n\n"
        "Skeleton JSON: {\"joints\": [{\"name\": \"hip\", \"parent\": null, \"translation\": [x,y,z],\n"
        "\"rotation\": [x,y,z,w], \"scale\": [x,y,z]}, ...]}, parents before children (by name\n"
        "or index); see docs/weights.md. From a glTF skeleton file, the joints of its first\n"
        "skin (and their ancestors) are used, or every node without a mesh when it has no skin.\n",
        "Exit status: 0 ok, 1 an input could not be loaded or OUT written, 2 bad usage.\n",
        options, &in, 1, 0};
    int prc = marey_cli_parse(&spec, argc, argv);
    if (prc != MAREY_CLI_CONTINUE) return prc;
    if (!marey_weights_method_parse(method, &ro.weights.method))
        return marey_cli_usage_error("rig", "--weights takes euclid, heat or geodesic, not '%s'", method);
    if (marey_cli_given(&spec, "--prune")) ro.weights.prune = prune == 0 ? -1.0f : prune;
    if (!in) return marey_cli_usage_error("rig", "needs an input mesh (IN.obj, .glb, .gltf)");
    if (!skeleton) return marey_cli_usage_error("rig", "needs --skeleton SKELETON.(json|glb|gltf|bvh)");
    if (!out) return marey_cli_usage_error("rig", "needs -o OUT.(glb|gltf)");
    if (!marey_cli_has_ext(in, ".obj") && !marey_cli_has_ext(in, ".glb") && !marey_cli_has_ext(in, ".gltf"))
        return marey_cli_usage_error("rig", "'%s': the mesh must be .obj, .glb or .gltf", in);
    if (!marey_cli_has_ext(skeleton, ".json") && !marey_cli_has_ext(skeleton, ".glb") &&
        !marey_cli_has_ext(skeleton, ".gltf") && !marey_cli_has_ext(skeleton, ".bvh"))
        return marey_cli_usage_error("rig", "'%s': the skeleton must be .json, .glb, .gltf or .bvh", skeleton);
    if (!marey_cli_has_ext(out, ".glb") && !marey_cli_has_ext(out, ".gltf"))
        return marey_cli_usage_error("rig", "'%s': the output must be .glb or .gltf", out);

    marey_error err;
    memset(&err, 0, sizeof err);
    marey_asset *mesh = NULL, *sk = NULL, *rigged = NULL;
    marey_load_options lo = marey_cli_load_options(in, quiet);
    marey_result r = marey_asset_load_file(in, &lo, &mesh, &err);
    if (r != MAREY_OK) return fail(r, &err, in);
    memset(&err, 0, sizeof err);
    r = load_skeleton(skeleton, quiet, &sk, &err);
    if (r != MAREY_OK) {
        marey_asset_free(mesh);
        return fail(r, &err, skeleton);
    }
    check_scale(mesh, sk, fit, quiet, skeleton);
    /* The rig's own warnings are about the asset it makes: they name OUT. */
    ro.format = marey_cli_has_ext(out, ".glb") ? MAREY_FORMAT_GLB : MAREY_FORMAT_GLTF;
    ro.warning = quiet ? NULL : marey_cli_warning;
    ro.warning_user = (void *)out;
    marey_rig_report rep;
    memset(&err, 0, sizeof err);
    double t0 = marey_cli_now_seconds();
    r = marey_rig(mesh, sk, &ro, &rigged, &rep, &err);
    double seconds = marey_cli_now_seconds() - t0;
    int rc = 0;
    if (r != MAREY_OK) {
        rc = fail(r, &err, rep.failed_input == MAREY_RIG_INPUT_SKELETON ? skeleton : in);
    } else {
        marey_gltf_write_options go;
        memset(&go, 0, sizeof go);
        go.warning = quiet ? NULL : marey_cli_warning;
        go.warning_user = (void *)out;
        memset(&err, 0, sizeof err);
        r = marey_gltf_write_file(rigged, out, &go, &err);
        if (r != MAREY_OK) rc = fail(r, &err, out);
        else print_report(&ro, &rep, seconds, out, json, quiet);
    }
    /* The rigged asset shares the inputs' data: it goes first. */
    marey_asset_free(rigged);
    marey_asset_free(sk);
    marey_asset_free(mesh);
    return rc;
}
