/* BVH against three.js: every file of ../shared/mocap loads, and its joint world matrices
 * at every frame and time of ../shared/refs-bvh/<name>.f64.json (three.js r187 BVHLoader
 * with double-precision tracks, played by AnimationMixer) match.
 *
 * Our side: marey_bvh_load_file, the rest pose, marey_clip_sample (clamped), then
 * marey_fk_local_to_model. Everything on our side is float, so the comparison is to
 * float precision.
 *
 * Sample times. A frame entry k is sampled at (float)(k × Frame Time), the product taken
 * in double and rounded once: that is exactly the key time the loader stored for frame
 * k (it computes the same expression), so the sampler returns key k itself with no
 * interpolation. The ref's own `t` for frame k is k × Frame Time in double (the f64 refs;
 * the float32 refs hold three's Math.fround of it, the same float as ours). Taking the
 * ref's t as a float would also land on the key, but computing k × ft in float
 * arithmetic would not always: the float product can differ from the rounded double
 * product by an ulp and fall just before the key, so the sampler would interpolate from
 * key k − 1 (a 1e-7-relative effect, but no longer "key k exactly"). The test checks that
 * the key times equal (float)(k × ft) bit for bit. Entries with frame null are times in
 * seconds (between frames, past the end): they are sampled at (float)t; three
 * interpolates in double there (lerp, slerp), we in float.
 *
 * Tolerance: 1e-5 × the skeleton's size, where size is the diagonal of the bounding box
 * of every joint world position over all the reference's samples (the `p` values), for
 * the translation column; 1e-5 for the entries of the 3x3 rotation part (a unit-size
 * quantity). Float keys carry ~6e-8 relative error and the float FK chain adds a few ulps
 * per level (depth ≤ 12 here), so the expected errors are ~1e-6 relative. */
#include "test_common.h"

#include "marey/bvh.h"
#include "marey/kinematics.h"
#include "marey/skeleton.h"

#include "json.h"
#include <dirent.h>
#include <stdlib.h>
#include <string.h>

/* Checks one mocap file against its reference; false (nothing checked) when either file
 * is absent, which the caller reports as a skip once every other file is checked. */
static bool check_file(const char *name)
{
    char rel[256];
    snprintf(rel, sizeof rel, "mocap/%s.bvh", name);
    const char *p = marey_test_shared_path(rel);
    if (!p) {
        print_message("../shared/%s is absent\n", rel);
        return false;
    }
    char bvh_path[4096];
    snprintf(bvh_path, sizeof bvh_path, "%s", p);
    snprintf(rel, sizeof rel, "refs-bvh/%s.f64.json", name);
    p = marey_test_shared_path(rel);
    if (!p) {
        print_message("../shared/%s is absent\n", rel);
        return false;
    }
    size_t jsize = 0;
    char *json = marey_test_read_file(p, &jsize);
    assert_non_null(json);
    mareyi_json *ref = NULL;
    assert_int_equal(mareyi_json_parse(json, jsize, NULL, &ref, NULL), MAREY_OK);
    free(json);
    assert_non_null(ref);

    marey_load_options opt;
    memset(&opt, 0, sizeof opt);
    opt.quiet = true;
    marey_asset *a = NULL;
    marey_error err;
    char buf[1024];
    if (marey_bvh_load_file(bvh_path, &opt, &a, &err))
        fail_msg("%s", marey_error_format(&err, buf, sizeof buf));
    assert_int_equal(a->clip_count, 1);
    const marey_clip *clip = &a->clips[0];
    double ft = mareyi_json_get(ref, "frameTime")->number;
    int frames = mareyi_json_get(ref, "numFrames")->number;
    assert_true(clip->track_count > 0);
    const marey_curve *c0 = &clip->tracks[0].curve;
    assert_int_equal(c0->key_count, (uint32_t)frames);
    for (int k = 0; k < frames; k++) assert_true(c0->times[k] == (float)((double)k * ft));
    assert_true(clip->duration == (float)mareyi_json_get(ref, "duration")->number);

    /* Joints: every ref joint (End Sites keyed "<parent>/EndSite") is a node of ours. */
    mareyi_json *joints = mareyi_json_get(ref, "joints");
    int nj = mareyi_json_size(joints);
    assert_int_equal(nj, (int)a->node_count);
    int32_t *node_of = (int32_t *)calloc((size_t)nj, sizeof *node_of);
    for (int i = 0; i < nj; i++) {
        const char *key = mareyi_json_get(mareyi_json_at(joints, i), "key")->string;
        node_of[i] = marey_asset_find_node(a, key);
        if (node_of[i] < 0) fail_msg("%s: joint '%s' not loaded", name, key);
    }

    /* Size: bounding-box diagonal of all reference world positions. */
    mareyi_json *rframes = mareyi_json_get(ref, "frames");
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    mareyi_json *fr;
    MAREYI_JSON_FOR_EACH(fr, rframes)
    {
        mareyi_json *js = mareyi_json_get(fr, "joints"), *j;
        MAREYI_JSON_FOR_EACH(j, js)
        {
            mareyi_json *pp = mareyi_json_get(j, "p");
            for (int k = 0; k < 3; k++) {
                double v = mareyi_json_at(pp, k)->number;
                lo[k] = fmin(lo[k], v);
                hi[k] = fmax(hi[k], v);
            }
        }
    }
    double size = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (hi[2] - lo[2]) * (hi[2] - lo[2]));
    assert_true(size > 0);

    uint32_t n = a->skeleton.joint_count;
    marey_transform *pose = (marey_transform *)malloc(n * sizeof *pose);
    marey_mat4 *model = (marey_mat4 *)malloc(n * sizeof *model);
    marey_curve_cursor *cursors =
        (marey_curve_cursor *)calloc(clip->track_count, sizeof *cursors);
    double max_pos = 0, max_rot = 0;
    int samples = 0;
    MAREYI_JSON_FOR_EACH(fr, rframes)
    {
        mareyi_json *fk = mareyi_json_get(fr, "frame");
        double tref = mareyi_json_get(fr, "t")->number;
        float t = mareyi_json_is_number(fk) ? (float)((double)(int)fk->number * ft) : (float)tref;
        marey_skeleton_rest_pose(&a->skeleton, pose);
        assert_int_equal(marey_clip_sample(clip, t, MAREY_CLIP_CLAMP, cursors, pose, n, NULL),
                         MAREY_OK);
        marey_fk_local_to_model(&a->skeleton, pose, NULL, 0, n, model);
        mareyi_json *js = mareyi_json_get(fr, "joints");
        for (int i = 0; i < nj; i++) {
            const char *key = mareyi_json_get(mareyi_json_at(joints, i), "key")->string;
            mareyi_json *w = mareyi_json_get(mareyi_json_get(js, key), "world");
            assert_non_null(w);
            const float *m = model[a->nodes[node_of[i]].joint].m;
            for (int e = 0; e < 16; e++) {
                double d = fabs((double)m[e] - mareyi_json_at(w, e)->number);
                if (e >= 12 && e < 15) {
                    if (d > max_pos) max_pos = d;
                } else if (e % 4 != 3 && e < 12) {
                    if (d > max_rot) max_rot = d;
                }
            }
        }
        samples++;
    }
    print_message("%-22s %2d samples, %2d joints, size %8.3f: max |dpos| %.3g (%.3g of size), "
                  "max |drot| %.3g\n",
                  name, samples, nj, size, max_pos, max_pos / size, max_rot);
    assert_true(samples >= 5);
    assert_true(max_pos <= 1e-5 * size);
    assert_true(max_rot <= 1e-5);
    free(pose);
    free(model);
    free(cursors);
    free(node_of);
    mareyi_json_free(ref);
    marey_asset_free(a);
    return true;
}

static int cmp_str(const void *x, const void *y)
{
    return strcmp(*(char *const *)x, *(char *const *)y);
}

/* Every .bvh file of ../shared/mocap, in name order. */
static void test_mocap_refs(void **state)
{
    (void)state;
    const char *dir;
    MAREY_REQUIRE_SHARED("mocap", dir);
    DIR *d = opendir(dir);
    assert_non_null(d);
    char *names[256];
    int count = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL && count < 256) {
        size_t len = strlen(e->d_name);
        if (len > 4 && !strcmp(e->d_name + len - 4, ".bvh")) {
            names[count] = (char *)malloc(len - 3);
            memcpy(names[count], e->d_name, len - 4);
            names[count][len - 4] = '\0';
            count++;
        }
    }
    closedir(d);
    qsort(names, (size_t)count, sizeof names[0], cmp_str);
    assert_true(count > 0);
    int unchecked = 0;
    for (int i = 0; i < count; i++) {
        unchecked += !check_file(names[i]);
        free(names[i]);
    }
    if (unchecked) MAREY_SKIP("%d of %d mocap files have no reference in ../shared/refs-bvh", unchecked, count);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mocap_refs),
    };
    return marey_test_run(tests, NULL, NULL);
}
