/* Threads: the loaders, the clip runtime and forward kinematics used from several threads
 * at once, as an engine loading and playing assets on worker threads does.
 *
 * The contract (docs/api.md): loaders and samplers keep no global state, so different
 * assets may be loaded and sampled on different threads; a prepared clip
 * (marey_clip_runtime) is read-only once built, so many threads may sample one, each with
 * its own cursors and output pose. These tests run that concurrently and require results
 * bit for bit equal to the same work done on one thread (the code is deterministic: no
 * reordering of floating-point work depends on the thread). Under ThreadSanitizer (CI's
 * -DMAREY_TSAN=ON build) they also prove the absence of data races on these paths. */
#include "test_common.h"

#include "marey/asset.h"
#include "marey/clip_runtime.h"
#include "marey/io.h"
#include "marey/kinematics.h"
#include "marey/skeleton.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#define SAMPLES 48

static const char *const files[] = {
    "models/Fox/Fox.glb",           "models/CesiumMan/CesiumMan.glb",
    "models/RiggedFigure/RiggedFigure.glb", "models/InterpolationTest/InterpolationTest.gltf",
    "mocap/cmu_12_01_walk.bvh",     "mocap/pirouette.bvh",
};
#define FILE_COUNT (sizeof files / sizeof files[0])

/* FNV-1a over bytes: a digest of everything a job computed. */
static uint64_t fnv(uint64_t h, const void *data, size_t size)
{
    const unsigned char *p = data;
    for (size_t i = 0; i < size; i++) h = (h ^ p[i]) * 1099511628211ull;
    return h;
}

typedef struct job {
    char path[1024];
    uint64_t digest;  /* of the model matrices of every sample of every clip */
    marey_result result;
    char message[sizeof ((marey_error *)0)->message];
} job;

/* Loads the asset, prepares each clip, samples it SAMPLES times and runs FK. */
static void *run_job(void *arg)
{
    job *jb = arg;
    marey_error e = {0};
    marey_asset *a = NULL;
    uint64_t h = 14695981039346656037ull;
    jb->result = marey_asset_load_file(jb->path, NULL, &a, &e);
    if (jb->result != MAREY_OK) {
        snprintf(jb->message, sizeof jb->message, "%s", e.message);
        return NULL;
    }
    uint32_t n = a->skeleton.joint_count;
    marey_transform *pose = calloc(n ? n : 1, sizeof *pose);
    marey_mat4 *model = calloc(n ? n : 1, sizeof *model);
    for (uint32_t c = 0; pose && model && c < a->clip_count && jb->result == MAREY_OK; c++) {
        marey_arena arena;
        marey_arena_init(&arena, NULL, 0);
        marey_clip_runtime rt;
        jb->result = marey_clip_prepare(&a->clips[c], n, &arena, &rt, &e);
        marey_curve_cursor *cur = calloc(rt.cursor_count ? rt.cursor_count : 1, sizeof *cur);
        for (int i = 0; jb->result == MAREY_OK && cur && i < SAMPLES; i++) {
            float t = a->clips[c].duration * (float)i / (SAMPLES - 1);
            marey_skeleton_rest_pose(&a->skeleton, pose);
            marey_result r = marey_clip_runtime_sample(&rt, t, MAREY_CLIP_CLAMP, cur, pose, n, NULL);
            if (r != MAREY_OK && r != MAREY_ERROR_UNSUPPORTED) jb->result = r;
            marey_fk_local_to_model(&a->skeleton, pose, NULL, 0, n, model);
            h = fnv(h, model, n * sizeof *model);
        }
        free(cur);
        marey_arena_reset(&arena);
    }
    if (!pose || !model) jb->result = MAREY_ERROR_OUT_OF_MEMORY;
    free(pose);
    free(model);
    marey_asset_free(a);
    jb->digest = h;
    return NULL;
}

/* Every file loaded and sampled on its own thread, twice over (two threads per file),
 * equals the same on one thread. */
static void test_loaders_and_samplers_in_parallel(void **state)
{
    (void)state;
    job ref[FILE_COUNT];
    for (size_t f = 0; f < FILE_COUNT; f++) {
        const char *p;
        MAREY_REQUIRE_SHARED(files[f], p);
        memset(&ref[f], 0, sizeof ref[f]);
        snprintf(ref[f].path, sizeof ref[f].path, "%s", p);
        run_job(&ref[f]);
        if (ref[f].result != MAREY_OK) fail_msg("%s: %s", files[f], ref[f].message);
    }
    enum { COPIES = 2 };
    job jobs[FILE_COUNT * COPIES];
    pthread_t threads[FILE_COUNT * COPIES];
    for (size_t i = 0; i < FILE_COUNT * COPIES; i++) {
        memset(&jobs[i], 0, sizeof jobs[i]);
        memcpy(jobs[i].path, ref[i % FILE_COUNT].path, sizeof jobs[i].path);
        assert_int_equal(pthread_create(&threads[i], NULL, run_job, &jobs[i]), 0);
    }
    for (size_t i = 0; i < FILE_COUNT * COPIES; i++) {
        pthread_join(threads[i], NULL);
        assert_int_equal(jobs[i].result, MAREY_OK);
        if (jobs[i].digest != ref[i % FILE_COUNT].digest)
            fail_msg("%s sampled on a thread differs from the same on one thread",
                     files[i % FILE_COUNT]);
    }
}

typedef struct shared_job {
    const marey_asset *asset;
    const marey_clip_runtime *rt;
    uint32_t phase;          /* each thread plays the clip from another start */
    marey_transform *poses;  /* SAMPLES × joints: what it sampled */
    marey_result result;
} shared_job;

/* Plays the shared prepared clip forward with this thread's own cursors. */
static void *play_shared(void *arg)
{
    shared_job *sj = arg;
    uint32_t n = sj->asset->skeleton.joint_count;
    marey_curve_cursor *cur = calloc(sj->rt->cursor_count ? sj->rt->cursor_count : 1, sizeof *cur);
    if (!cur) {
        sj->result = MAREY_ERROR_OUT_OF_MEMORY;
        return NULL;
    }
    float d = sj->rt->clip->duration;
    for (int i = 0; i < SAMPLES; i++) {
        int k = (int)((i + sj->phase) % SAMPLES);
        marey_transform *pose = sj->poses + (size_t)k * n;
        marey_skeleton_rest_pose(&sj->asset->skeleton, pose);
        marey_result r = marey_clip_runtime_sample(sj->rt, d * (float)k / (SAMPLES - 1), MAREY_CLIP_CLAMP,
                                                   cur, pose, n, NULL);
        if (r != MAREY_OK && r != MAREY_ERROR_UNSUPPORTED) sj->result = r;
    }
    free(cur);
    return NULL;
}

/* Four threads sampling one prepared clip at once, each from a different start (so their
 * cursors move through different keys at the same moment), get what one thread gets. */
static void test_one_prepared_clip_many_threads(void **state)
{
    (void)state;
    const char *p;
    MAREY_REQUIRE_SHARED("mocap/cmu_12_01_walk.bvh", p);
    marey_error e = {0};
    marey_asset *a = NULL;
    assert_int_equal(marey_asset_load_file(p, NULL, &a, &e), MAREY_OK);
    assert_true(a->clip_count >= 1);
    uint32_t n = a->skeleton.joint_count;
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_clip_runtime rt;
    assert_int_equal(marey_clip_prepare(&a->clips[0], n, &arena, &rt, &e), MAREY_OK);
    enum { THREADS = 4 };
    shared_job ref = {a, &rt, 0, calloc((size_t)SAMPLES * n, sizeof(marey_transform)), MAREY_OK};
    assert_non_null(ref.poses);
    play_shared(&ref);
    assert_int_equal(ref.result, MAREY_OK);
    shared_job jobs[THREADS];
    pthread_t threads[THREADS];
    for (uint32_t i = 0; i < THREADS; i++) {
        jobs[i] = (shared_job){a, &rt, i * (SAMPLES / THREADS) + i,
                               calloc((size_t)SAMPLES * n, sizeof(marey_transform)), MAREY_OK};
        assert_non_null(jobs[i].poses);
        assert_int_equal(pthread_create(&threads[i], NULL, play_shared, &jobs[i]), 0);
    }
    for (uint32_t i = 0; i < THREADS; i++) {
        pthread_join(threads[i], NULL);
        assert_int_equal(jobs[i].result, MAREY_OK);
        assert_memory_equal(jobs[i].poses, ref.poses, (size_t)SAMPLES * n * sizeof(marey_transform));
        free(jobs[i].poses);
    }
    free(ref.poses);
    marey_arena_reset(&arena);
    marey_asset_free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_loaders_and_samplers_in_parallel),
        cmocka_unit_test(test_one_prepared_clip_many_threads),
    };
    return marey_test_run(tests, NULL, NULL);
}
