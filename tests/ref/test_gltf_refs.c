/* glTF loading + clip sampling + forward kinematics against three.js (r187 GLTFLoader and
 * AnimationMixer): ../shared/refs/<Model>.json, made by ../shared/oracle/oracle.mjs for
 * every model in ../shared/models.
 *
 * For every clip and time of a reference, every node's world matrix must match, and so
 * must the world positions of unskinned primitives (morph targets applied).
 *
 * Size and tolerances. A model's size is the larger of the diagonals of two bounding
 * boxes, both over every frame of the reference: the vertex positions and the node world
 * translations (1 if both are empty). A world matrix matches when its translation is
 * within 1e-5 × size of the reference and its linear part (rotation × scale) within 1e-5
 * of the reference's largest linear entry (at least 1): a relative error, since a node
 * scaled by 100 (AnimatedMorphCube) holds entries of 100 whose float rounding alone is
 * 6e-6. The error reported is the larger of |Δt| / size and |ΔL| / max(1, |L|), entries
 * compared one by one. marey samples and multiplies in float (relative precision 6e-8,
 * a few dozen roundings along a chain), three in double. Positions must be within 1e-4 ×
 * size: they add the morph sums over float data.
 *
 * Skinned primitives: the loaded skins (joints, weights, inverse bind matrices) go
 * through a plain linear blend skinning written in this file (three's conventions: first
 * 4 influences, weights renormalised), within 1e-4 × size as well.
 *
 * Key quaternions that are not unit length (SimpleSkin, AnimatedTriangle, ...) make three's
 * matrices carry a scale |q|²; for those models a <Model>.normalized-rotations.json exists,
 * made with the rotations normalised after sampling, and matching either reference passes.
 */
#include "test_common.h"

#include "marey/asset.h"
#include "marey/gltf.h"
#include "marey/kinematics.h"
#include "marey/skeleton.h"

#include "json.h"
#include <dirent.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define WORLD_TOL 1e-5
#define POSITION_TOL 1e-4
#define SKINNED_TOL 1e-4

/* snprintf for paths: truncation is acceptable here (paths are far below the sizes). */
static void fmt_to(char *out, size_t size, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(out, size, fmt, ap);
    va_end(ap);
}

static mareyi_json *read_json(const char *path)
{
    char *s = marey_test_read_file(path, NULL);
    if (!s) return NULL;
    mareyi_json *j = NULL;
    if (mareyi_json_parse(s, strlen(s), NULL, &j, NULL) != MAREY_OK) j = NULL;
    free(s);
    return j;
}

static bool file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* ---- sampling: rest pose, clip, FK ----------------------------------------------------- */

typedef struct sampler {
    const marey_asset *asset;
    marey_transform *pose;
    marey_mat4 *model;
    float *weights, *defaults;
    uint32_t *offsets;
    uint32_t weight_count;
} sampler;

static uint32_t targets_of(const marey_asset *a, const marey_node *n)
{
    return n->mesh >= 0 ? a->meshes[n->mesh].primitives[0].target_count : 0;
}

static void sampler_init(sampler *s, const marey_asset *a)
{
    memset(s, 0, sizeof *s);
    s->asset = a;
    uint32_t n = a->skeleton.joint_count + 1;
    s->pose = calloc(n, sizeof *s->pose);
    s->model = calloc(n, sizeof *s->model);
    s->offsets = calloc(n, sizeof *s->offsets);
    assert_non_null(s->pose);
    assert_non_null(s->model);
    assert_non_null(s->offsets);
    for (uint32_t j = 0; j < n; j++) s->offsets[j] = MAREY_NO_MORPH;
    for (uint32_t i = 0; i < a->node_count; i++) {
        uint32_t k = targets_of(a, &a->nodes[i]);
        if (!k) continue;
        s->offsets[a->nodes[i].joint] = s->weight_count;
        s->weight_count += k;
    }
    s->weights = calloc(s->weight_count + 1, sizeof *s->weights);
    s->defaults = calloc(s->weight_count + 1, sizeof *s->weights);
    assert_non_null(s->weights);
    assert_non_null(s->defaults);
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *node = &a->nodes[i];
        uint32_t k = targets_of(a, node);
        if (!k) continue;
        const marey_mesh *m = &a->meshes[node->mesh];
        const float *src = node->weight_count ? node->weights : m->weight_count ? m->weights : NULL;
        if (src) memcpy(s->defaults + s->offsets[node->joint], src, k * sizeof(float));
    }
}

static void sampler_free(sampler *s)
{
    free(s->pose);
    free(s->model);
    free(s->weights);
    free(s->defaults);
    free(s->offsets);
}

static void sampler_eval(sampler *s, const marey_clip *clip, double t, bool normalize)
{
    const marey_asset *a = s->asset;
    marey_skeleton_rest_pose(&a->skeleton, s->pose);
    memcpy(s->weights, s->defaults, (s->weight_count + 1) * sizeof(float));
    if (clip) {
        marey_morph_weights morph = {s->weights, s->weight_count, s->offsets};
        assert_int_equal(marey_clip_sample(clip, (float)t, MAREY_CLIP_CLAMP, NULL, s->pose,
                                           a->skeleton.joint_count, &morph),
                         MAREY_OK);
    }
    if (normalize)
        for (uint32_t j = 0; j < a->skeleton.joint_count; j++)
            s->pose[j].rotation = marey_quat_normalize(s->pose[j].rotation);
    marey_fk_local_to_model(&a->skeleton, s->pose, NULL, 0, a->skeleton.joint_count, s->model);
}

/* ---- comparison --------------------------------------------------------------------------- */

static double ref_size(const mareyi_json *ref)
{
    double lo[2][3], hi[2][3];
    bool any[2] = {false, false};
    const mareyi_json *clip, *frame, *node, *prim;
    MAREYI_JSON_FOR_EACH(clip, mareyi_json_get(ref, "clips"))
    {
        MAREYI_JSON_FOR_EACH(frame, mareyi_json_get(clip, "frames"))
        {
            MAREYI_JSON_FOR_EACH(node, mareyi_json_get(frame, "nodes"))
            {
                const mareyi_json *w = mareyi_json_get(node, "world");
                if (!w) continue;
                for (int k = 0; k < 3; k++) {
                    double v = mareyi_json_at(w, 12 + k)->number;
                    if (!any[0] || v < lo[0][k]) lo[0][k] = v;
                    if (!any[0] || v > hi[0][k]) hi[0][k] = v;
                }
                any[0] = true;
            }
            MAREYI_JSON_FOR_EACH(prim, mareyi_json_get(frame, "primitives"))
            {
                const mareyi_json *p = mareyi_json_get(prim, "positions");
                int n = p ? mareyi_json_size(p) : 0, i = 0;
                const mareyi_json *e;
                MAREYI_JSON_FOR_EACH(e, p)
                {
                    int k = i++ % 3;
                    double v = e->number;
                    if (!any[1] || v < lo[1][k]) lo[1][k] = v;
                    if (!any[1] || v > hi[1][k]) hi[1][k] = v;
                    if (k == 2) any[1] = true;
                }
                (void)n;
            }
        }
    }
    double size = 0;
    for (int b = 0; b < 2; b++) {
        if (!any[b]) continue;
        double d = 0;
        for (int k = 0; k < 3; k++) d += (hi[b][k] - lo[b][k]) * (hi[b][k] - lo[b][k]);
        if (sqrt(d) > size) size = sqrt(d);
    }
    return size > 0 ? size : 1.0;
}

typedef struct result {
    double world;     /* max matrix error, relative (see the top of the file) */
    double positions; /* max position error, in model units */
    double skinned;   /* max skinned position error (the loader's skins), in model units */
    uint32_t skinned_checks;
    uint32_t frames, node_checks, position_checks;
    bool structure_ok;
    char why[256];
} result;

static void check_skinned(const marey_asset *a, const sampler *s, const marey_node *n,
                          const marey_primitive *pr, const mareyi_json *ref, result *res);

static void compare(const marey_asset *a, const mareyi_json *ref, double size, bool normalize, result *res)
{
    memset(res, 0, sizeof *res);
    res->structure_ok = true;
    sampler s;
    sampler_init(&s, a);
    double *pos = NULL;
    size_t pos_cap = 0;
    const mareyi_json *clip;
    MAREYI_JSON_FOR_EACH(clip, mareyi_json_get(ref, "clips"))
    {
        const mareyi_json *info = mareyi_json_get(clip, "clip");
        const marey_clip *mc = NULL;
        if (mareyi_json_is_object(info)) {
            int ci = mareyi_json_get(info, "index")->number;
            if (ci < 0 || (uint32_t)ci >= a->clip_count) {
                res->structure_ok = false;
                snprintf(res->why, sizeof res->why, "clip %d missing (the asset has %u)", ci,
                         a->clip_count);
                break;
            }
            mc = &a->clips[ci];
            double dur = mareyi_json_get(info, "duration")->number;
            if (fabs(dur - mc->duration) > 1e-6) {
                res->structure_ok = false;
                snprintf(res->why, sizeof res->why, "clip %d lasts %.9g s, the reference %.9g s",
                         ci, (double)mc->duration, dur);
            }
        }
        const mareyi_json *frame;
        MAREYI_JSON_FOR_EACH(frame, mareyi_json_get(clip, "frames"))
        {
            double t = mareyi_json_get(frame, "t")->number;
            sampler_eval(&s, mc, t, normalize);
            res->frames++;
            const mareyi_json *node;
            uint32_t ni = 0;
            MAREYI_JSON_FOR_EACH(node, mareyi_json_get(frame, "nodes"))
            {
                if (ni >= a->node_count) break;
                const marey_node *n = &a->nodes[ni];
                if (mareyi_json_is_null(node) == n->in_scene) {
                    res->structure_ok = false;
                    snprintf(res->why, sizeof res->why, "node %u: in the default scene %s", ni,
                             n->in_scene ? "here, not in the reference" : "in the reference only");
                }
                if (!mareyi_json_is_null(node)) {
                    const mareyi_json *w = mareyi_json_get(node, "world");
                    const float *m = s.model[n->joint].m;
                    double lin = 1;
                    for (int k = 0; k < 12; k++)
                        lin = fmax(lin, fabs(mareyi_json_at(w, k)->number));
                    for (int k = 0; k < 16; k++) {
                        if (k % 4 == 3) continue; /* the last row is 0 0 0 1 on both sides */
                        double d = fabs(mareyi_json_at(w, k)->number - m[k]);
                        d /= k < 12 ? lin : size;
                        if (d > res->world) res->world = d;
                    }
                    res->node_checks++;
                }
                ni++;
            }
            const mareyi_json *prim;
            MAREYI_JSON_FOR_EACH(prim, mareyi_json_get(frame, "primitives"))
            {
                const mareyi_json *p = mareyi_json_get(prim, "positions");
                if (!p) continue;
                bool skinned = mareyi_json_is_true(mareyi_json_get(prim, "skinned"));
                int node_index = mareyi_json_get(prim, "node")->number;
                int pi = mareyi_json_get(prim, "primitive")->number;
                const marey_node *n = &a->nodes[node_index];
                assert_true(n->mesh >= 0);
                const marey_primitive *pr = &a->meshes[n->mesh].primitives[pi];
                if (skinned) {
                    if (n->skin >= 0 && pr->influence_count)
                        check_skinned(a, &s, n, pr, p, res);
                    continue;
                }
                if ((size_t)mareyi_json_size(p) != 3 * (size_t)pr->vertex_count) {
                    res->structure_ok = false;
                    snprintf(res->why, sizeof res->why, "node %d primitive %d: %d coordinates, "
                             "%u vertices here", node_index, pi, mareyi_json_size(p),
                             pr->vertex_count);
                    continue;
                }
                if (pos_cap < 3 * (size_t)pr->vertex_count) {
                    pos_cap = 3 * (size_t)pr->vertex_count;
                    free(pos);
                    pos = malloc(pos_cap * sizeof *pos);
                    assert_non_null(pos);
                }
                const float *w = s.offsets[n->joint] != MAREY_NO_MORPH ? s.weights + s.offsets[n->joint] : NULL;
                const float *m = s.model[n->joint].m;
                mareyi_json *const *e = p->items;
                for (uint32_t v = 0; v < pr->vertex_count; v++) {
                    double x[3];
                    for (int k = 0; k < 3; k++) x[k] = pr->positions[3 * v + k];
                    for (uint32_t q = 0; w && q < pr->target_count; q++)
                        if (pr->targets[q].positions)
                            for (int k = 0; k < 3; k++)
                                x[k] += (double)w[q] * pr->targets[q].positions[3 * v + k];
                    for (int k = 0; k < 3; k++) {
                        double y = m[k] * x[0] + m[4 + k] * x[1] + m[8 + k] * x[2] + m[12 + k];
                        double d = fabs(y - (*e)->number);
                        if (d > res->positions) res->positions = d;
                        e++;
                    }
                }
                res->position_checks++;
            }
        }
    }
    free(pos);
    sampler_free(&s);
}

/* The skin data as loaded (joints, weights, inverse bind matrices), checked with a
 * plain linear blend skinning written here, three's way: JOINTS_0/WEIGHTS_0 only, weights
 * divided by their sum (all-zero weights give joint 0 alone), world = Σ w_i J_i B_i⁻¹ v.
 * This checks the loader's skins, not a skinning module. */
static void check_skinned(const marey_asset *a, const sampler *s, const marey_node *n,
                          const marey_primitive *pr, const mareyi_json *ref, result *res)
{
    const marey_skin *skin = &a->skins[n->skin];
    if ((size_t)mareyi_json_size(ref) != 3 * (size_t)pr->vertex_count) {
        res->structure_ok = false;
        snprintf(res->why, sizeof res->why, "a skinned primitive has %d coordinates, %u vertices "
                 "here", mareyi_json_size(ref), pr->vertex_count);
        return;
    }
    mareyi_json *const *e = ref->items;
    for (uint32_t v = 0; v < pr->vertex_count; v++) {
        const uint16_t *j = pr->joints + (size_t)v * pr->influence_count;
        const float *w = pr->weights + (size_t)v * pr->influence_count;
        double sum = (double)w[0] + w[1] + w[2] + w[3];
        double y[3] = {0, 0, 0};
        const float *x = pr->positions + 3 * (size_t)v;
        for (int k = 0; k < 4; k++) {
            double wk = sum > 0 ? w[k] / sum : (k == 0);
            if (wk == 0) continue;
            marey_mat4 m = marey_mat4_mul(s->model[skin->joints[j[k]]], skin->inverse_bind[j[k]]);
            for (int r = 0; r < 3; r++)
                y[r] += wk * (m.m[r] * x[0] + m.m[4 + r] * x[1] + m.m[8 + r] * x[2] + m.m[12 + r]);
        }
        for (int r = 0; r < 3; r++) {
            double d = fabs(y[r] - (*e)->number);
            if (d > res->skinned) res->skinned = d;
            e++;
        }
    }
    res->skinned_checks++;
}

/* The glTF or GLB file of a model folder, or false. */
static bool model_file(const char *dir, const char *name, char *out, size_t size)
{
    const char *exts[] = {".gltf", ".glb"};
    for (int i = 0; i < 2; i++) {
        fmt_to(out, size, "%s/%s%s", dir, name, exts[i]);
        if (file_exists(out)) return true;
    }
    return false;
}

static void test_models_against_three(void **state)
{
    (void)state;
    const char *p;
    MAREY_REQUIRE_SHARED("refs", p);
    char refs_dir[1024], models_dir[1024];
    fmt_to(refs_dir, sizeof refs_dir, "%s", p);
    MAREY_REQUIRE_SHARED("models", p);
    fmt_to(models_dir, sizeof models_dir, "%s", p);
    DIR *d = opendir(models_dir);
    assert_non_null(d);
    char names[64][256];
    int count = 0;
    struct dirent *e;
    while ((e = readdir(d)) && count < 64) {
        if (e->d_name[0] == '.') continue;
        char ref[2048];
        fmt_to(ref, sizeof ref, "%s/%s.json", refs_dir, e->d_name);
        if (!file_exists(ref)) continue;
        fmt_to(names[count++], sizeof names[0], "%s", e->d_name);
    }
    closedir(d);
    qsort(names, (size_t)count, sizeof names[0], (int (*)(const void *, const void *))strcmp);
    assert_true(count > 0);
    int failures = 0;
    for (int i = 0; i < count; i++) {
        char dir[2048], file[4096];
        fmt_to(dir, sizeof dir, "%s/%s", models_dir, names[i]);
        if (!model_file(dir, names[i], file, sizeof file)) {
            print_message("%-22s no .gltf/.glb file, skipped\n", names[i]);
            continue;
        }
        marey_load_options opts = {0};
        opts.quiet = true;
        marey_asset *asset = NULL;
        marey_error err = {0};
        marey_result r = marey_gltf_load_file(file, &opts, &asset, &err);
        if (r != MAREY_OK) {
            char msg[1024];
            print_message("%-22s FAILED to load: %s\n", names[i], marey_error_format(&err, msg, sizeof msg));
            failures++;
            continue;
        }
        const char *variants[2] = {".json", ".normalized-rotations.json"};
        bool passed = false;
        double best_world = INFINITY, best_pos = 0, best_skin = 0, size = 1;
        const char *best_variant = "";
        uint32_t frames = 0, node_checks = 0, position_checks = 0, skinned_checks = 0;
        char why[256] = "";
        for (int v = 0; v < 2; v++) {
            char ref_path[4096];
            fmt_to(ref_path, sizeof ref_path, "%s/%s%s", refs_dir, names[i], variants[v]);
            if (!file_exists(ref_path)) continue;
            mareyi_json *ref = read_json(ref_path);
            assert_non_null(ref);
            if (v == 0) size = ref_size(ref);
            result res;
            compare(asset, ref, size, v == 1, &res);
            mareyi_json_free(ref);
            bool ok = res.structure_ok && res.world <= WORLD_TOL &&
                      res.positions <= POSITION_TOL * size && res.skinned <= SKINNED_TOL * size;
            if (!res.structure_ok) fmt_to(why, sizeof why, "%s", res.why);
            if (ok || (!passed && res.world < best_world)) {
                best_world = res.world;
                best_pos = res.positions;
                best_skin = res.skinned;
                skinned_checks = res.skinned_checks;
                best_variant = variants[v];
                frames = res.frames;
                node_checks = res.node_checks;
                position_checks = res.position_checks;
            }
            if (ok) {
                passed = true;
                break;
            }
        }
        print_message("%-20s size %-8.4g world %.1e  positions %.1e  skinned %.1e (x size)  "
                      "%u frames, %u node, %u + %u primitive checks [%s]%s%s\n",
                      names[i], size, best_world, best_pos / size, best_skin / size,
                      frames, node_checks, position_checks, skinned_checks, best_variant + 1,
                      passed ? "" : "  FAILED ", passed ? "" : why);
        if (!passed) failures++;
        marey_asset_free(asset);
    }
    assert_int_equal(failures, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_models_against_three),
    };
    return marey_test_run(tests, NULL, NULL);
}
