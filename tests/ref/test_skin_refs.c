/* World-space vertices of every skinned or morphed model in ../shared/models against the
 * three.js oracle (../shared/refs/<Model>.json): for every clip and every sampled time,
 * load → rest pose + default morph weights → marey_clip_sample → FK →
 * marey_pose_primitive (LBS, the first 4 influences as three.js uses) must match the
 * ref's primitives[].positions within 1e-4 × the model's size.
 *
 * Size: the diagonal of the axis-aligned box around every reference position of the file
 * (all clips, frames and primitives). The tolerance covers float32 evaluation against
 * three's doubles: ~1e-7 relative per operation through FK chains of ~20 joints and
 * 4-influence blends is ~1e-5 of the size at worst. */
#include "test_common.h"

#include "marey/gltf.h"
#include "marey/kinematics.h"
#include "marey/morph.h"
#include "marey/skin.h"

#include "json.h"
#include <dirent.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static bool asset_deforms(const marey_asset *a)
{
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *nd = &a->nodes[i];
        if (nd->mesh < 0) continue;
        const marey_mesh *m = &a->meshes[nd->mesh];
        for (uint32_t p = 0; p < m->primitive_count; p++)
            if (m->primitives[p].target_count || (nd->skin >= 0 && m->primitives[p].influence_count)) return true;
    }
    return false;
}

/* Bounding-box diagonal of every reference position in the file. */
static double ref_size(const mareyi_json *clips)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    const mareyi_json *clip, *frame, *prim, *x;
    MAREYI_JSON_FOR_EACH(clip, clips) MAREYI_JSON_FOR_EACH(frame, mareyi_json_get(clip, "frames"))
        MAREYI_JSON_FOR_EACH(prim, mareyi_json_get(frame, "primitives"))
    {
        int i = 0;
        MAREYI_JSON_FOR_EACH(x, mareyi_json_get(prim, "positions"))
        {
            double v = x->number;
            if (v < lo[i % 3]) lo[i % 3] = v;
            if (v > hi[i % 3]) hi[i % 3] = v;
            i++;
        }
    }
    double d = 0;
    for (int c = 0; c < 3; c++) d += (hi[c] - lo[c]) * (hi[c] - lo[c]);
    return sqrt(d);
}

typedef struct model_result {
    double max_err, size;
    uint32_t frames, primitives;
} model_result;

/* normalize: normalise every sampled rotation before FK, to compare with the
 * <Model>.normalized-rotations.json reference (made for files whose key quaternions are
 * not unit length; matching either reference is right). */
static bool check_model(const char *name, const char *path, const char *ref_path, bool normalize,
                        model_result *res)
{
    memset(res, 0, sizeof *res);
    marey_asset *a = NULL;
    marey_error err = {0};
    marey_load_options lo = {0};
    lo.quiet = true;
    if (marey_gltf_load_file(path, &lo, &a, &err) != MAREY_OK) {
        char buf[1024];
        print_message("%s: load failed: %s\n", name, marey_error_format(&err, buf, sizeof buf));
        return false;
    }
    if (!asset_deforms(a)) {
        marey_asset_free(a);
        return true; /* not skinned nor morphed: not this test's business */
    }
    char *text = marey_test_read_file(ref_path, NULL);
    mareyi_json *ref = NULL;
    if (text && mareyi_json_parse(text, strlen(text), NULL, &ref, NULL) != MAREY_OK) ref = NULL;
    free(text);
    if (!ref) {
        print_message("%s: cannot read %s\n", name, ref_path);
        marey_asset_free(a);
        return false;
    }
    const mareyi_json *clips = mareyi_json_get(ref, "clips");
    res->size = ref_size(clips);
    const uint32_t J = a->skeleton.joint_count;
    marey_transform *pose = calloc(J ? J : 1, sizeof *pose);
    marey_mat4 *model = calloc(J ? J : 1, sizeof *model);
    uint32_t *offsets = calloc(J ? J : 1, sizeof *offsets);
    uint32_t wn = marey_morph_weights_init(a, NULL, NULL, NULL);
    float *weights = calloc(wn ? wn : 1, sizeof *weights);
    marey_morph_weights mw;
    marey_pose_options po = {.method = MAREY_SKINNING_LBS, .max_influences = 4};
    size_t scratch_size = 0;
    for (uint32_t n = 0; n < a->node_count; n++)
        if (a->nodes[n].mesh >= 0)
            for (uint32_t p = 0; p < a->meshes[a->nodes[n].mesh].primitive_count; p++) {
                size_t s = marey_pose_primitive_scratch_size(a, n, p, &po);
                if (s > scratch_size) scratch_size = s;
            }
    void *scratch = malloc(scratch_size ? scratch_size : 1);
    bool ok = true;
    const mareyi_json *clip;
    MAREYI_JSON_FOR_EACH(clip, clips)
    {
        const mareyi_json *ci = mareyi_json_get(clip, "clip");
        const mareyi_json *idx = ci ? mareyi_json_get(ci, "index") : NULL;
        int clip_index = idx && mareyi_json_is_number(idx) ? idx->number : -1;
        if (clip_index >= (int)a->clip_count) {
            print_message("%s: ref clip %d but the asset has %u clips\n", name, clip_index, a->clip_count);
            ok = false;
            continue;
        }
        const mareyi_json *frame;
        MAREYI_JSON_FOR_EACH(frame, mareyi_json_get(clip, "frames"))
        {
            double t = mareyi_json_get(frame, "t")->number;
            marey_skeleton_rest_pose(&a->skeleton, pose);
            marey_morph_weights_init(a, offsets, weights, &mw);
            if (clip_index >= 0) {
                marey_result r = marey_clip_sample(&a->clips[clip_index], (float)t, MAREY_CLIP_CLAMP, NULL, pose, J, &mw);
                if (r != MAREY_OK) {
                    print_message("%s clip %d t=%g: sampling returned %s\n", name, clip_index, t, marey_result_string(r));
                    ok = false;
                }
            }
            if (normalize)
                for (uint32_t j = 0; j < J; j++) pose[j].rotation = marey_quat_normalize(pose[j].rotation);
            marey_fk_local_to_model(&a->skeleton, pose, NULL, 0, J, model);
            res->frames++;
            const mareyi_json *prim;
            MAREYI_JSON_FOR_EACH(prim, mareyi_json_get(frame, "primitives"))
            {
                uint32_t node = (uint32_t)mareyi_json_get(prim, "node")->number;
                uint32_t pi = (uint32_t)mareyi_json_get(prim, "primitive")->number;
                uint32_t count = (uint32_t)mareyi_json_get(prim, "count")->number;
                const mareyi_json *pos = mareyi_json_get(prim, "positions");
                float *out = malloc(12 * (size_t)(count ? count : 1));
                marey_result r = marey_pose_primitive(a, model, &mw, node, pi, &po, out, NULL, scratch, scratch_size, &err);
                if (r != MAREY_OK) {
                    print_message("%s node %u primitive %u: %s\n", name, node, pi, err.message);
                    ok = false;
                    free(out);
                    continue;
                }
                res->primitives++;
                const mareyi_json *x;
                size_t i = 0;
                MAREYI_JSON_FOR_EACH(x, pos)
                {
                    if (i >= 3 * (size_t)count) break;
                    double e = fabs((double)out[i] - x->number);
                    if (e > res->max_err) res->max_err = e;
                    i++;
                }
                free(out);
            }
        }
    }
    mareyi_json_free(ref);
    free(scratch);
    free(pose);
    free(model);
    free(offsets);
    free(weights);
    marey_asset_free(a);
    double tol = 1e-4 * res->size;
    print_message("%-22s size %8.4g  frames %4u  primitives %5u  max |marey - three| %.3g (%.2e of size; tol 1e-4)\n",
                  name, res->size, res->frames, res->primitives, res->max_err,
                  res->size > 0 ? res->max_err / res->size : 0.0);
    return ok && res->max_err <= tol;
}

static void world_positions_match_three(void **state)
{
    (void)state;
    const char *models_dir;
    MAREY_REQUIRE_SHARED("models", models_dir);
    char models[1024];
    snprintf(models, sizeof models, "%s", models_dir);
    const char *refs_dir;
    MAREY_REQUIRE_SHARED("refs", refs_dir);
    char refs[1024];
    snprintf(refs, sizeof refs, "%s", refs_dir);
    DIR *d = opendir(models);
    assert_non_null(d);
    struct dirent *e;
    char names[64][256];
    int n = 0;
    while ((e = readdir(d)) && n < 64) {
        if (e->d_name[0] == '.') continue;
        snprintf(names[n++], sizeof names[0], "%s", e->d_name);
    }
    closedir(d);
    qsort(names, (size_t)n, sizeof names[0], (int (*)(const void *, const void *))strcmp);
    int failures = 0, checked = 0;
    for (int i = 0; i < n; i++) {
        char path[2048], ref[2048];
        struct stat st;
        if (snprintf(path, sizeof path, "%s/%s/%s.gltf", models, names[i], names[i]) >= (int)sizeof path) continue;
        if (stat(path, &st) != 0 &&
            snprintf(path, sizeof path, "%s/%s/%s.glb", models, names[i], names[i]) >= (int)sizeof path)
            continue;
        if (stat(path, &st) != 0) continue;
        if (snprintf(ref, sizeof ref, "%s/%s.json", refs, names[i]) >= (int)sizeof ref) continue;
        if (stat(ref, &st) != 0) continue;
        model_result r;
        bool match = check_model(names[i], path, ref, false, &r);
        char nref[2048];
        if (!match &&
            snprintf(nref, sizeof nref, "%s/%s.normalized-rotations.json", refs, names[i]) < (int)sizeof nref &&
            stat(nref, &st) == 0) {
            print_message("%s: trying the normalized-rotations reference\n", names[i]);
            match = check_model(names[i], path, nref, true, &r);
        }
        if (!match) failures++;
        if (r.frames) checked++;
    }
    print_message("%d skinned or morphed models checked, %d failed\n", checked, failures);
    assert_true(checked > 0);
    assert_int_equal(failures, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(world_positions_match_three),
    };
    return marey_test_run(tests, NULL, NULL);
}
