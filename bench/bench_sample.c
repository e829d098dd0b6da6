/* marey-bench sample [--json]: clip sampling in ns per joint.
 *
 * 64 joints, each with translation, rotation and scale tracks keyed at 30 keys/s for
 * 10 s (301 keys, LINEAR: slerp for rotations), each track with its own times array (the
 * worst case: nothing is shared between tracks). Two playback patterns:
 *   sequential  600 samples at 60 Hz with cursors (a game's playback);
 *   random      600 random times (cursors kept, but the hint is useless);
 *   off_keys    (runtime only) the sequential times shifted by half a frame, so that no
 *               sample falls on a key time (at 60 Hz over 30 keys/s every other sample
 *               does, where the runtime's rotation blocks return the keys directly).
 * Baselines measured in the same run: the same tracks through marey_curve_eval with the
 * same cursors (the general evaluator: a per-track call, trigonometric slerp), and, as
 * an extra, a memcpy of the pose bytes (the floor of writing the result).
 *
 * The runtime_* cases sample the same clip prepared by marey_clip_prepare (8 tracks at a
 * time), against marey_clip_sample measured in the same run; the _scalar cases force the
 * runtime's scalar reference kernel; the extras give the AVX2 kernel too where the
 * AVX-512 one is dispatched. The extras give ozz-animation 0.16's figure on the
 * machine this was tuned on and the ratio to it. */
#include "bench.h"

#include "clip_internal.h"
#include "marey/clip_runtime.h"
#include "marey/skeleton.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { JOINTS = 64, KEYS = 301, SAMPLES = 600 };

typedef struct sample_ctx {
    marey_clip clip;
    marey_track *tracks;
    marey_curve_cursor *cursors;
    marey_transform *pose, *rest;
    const float *times; /* SAMPLES times to sample at */
    int iters;
    int mode; /* 0 marey_clip_sample, 1 marey_curve_eval, 2 runtime, 3 runtime scalar, 4 runtime AVX2 */
    const marey_clip_runtime *rt;
    marey_curve_cursor *rt_cursors;
} sample_ctx;

static float frand(float lo, float hi) { return lo + (hi - lo) * (float)rand() / (float)RAND_MAX; }

static void run_sample(void *p)
{
    sample_ctx *c = p;
    /* modes 3 and 4: the runtime at the scalar and (at most) the AVX2 SIMD level */
    marey_simd_level old = marey_get_simd_level();
    if (c->mode == 3) marey_set_simd_level(MAREY_SIMD_SCALAR);
    if (c->mode == 4 && old > MAREY_SIMD_AVX2) marey_set_simd_level(MAREY_SIMD_AVX2);
    for (int it = 0; it < c->iters; it++) {
        memset(c->cursors, 0, c->clip.track_count * sizeof *c->cursors);
        if (c->mode >= 2) memset(c->rt_cursors, 0, c->rt->cursor_count * sizeof *c->rt_cursors);
        for (int s = 0; s < SAMPLES; s++) {
            float t = c->times[s];
            if (c->mode >= 2) {
                marey_clip_runtime_sample(c->rt, t, MAREY_CLIP_LOOP, c->rt_cursors, c->pose, JOINTS, NULL);
            } else if (c->mode == 1) {
                /* The same work through the general evaluator. */
                for (uint32_t i = 0; i < c->clip.track_count; i++) {
                    const marey_track *tr = &c->tracks[i];
                    float v[4];
                    marey_curve_eval(&tr->curve, t, &c->cursors[i], v, NULL);
                    marey_transform *x = &c->pose[tr->joint];
                    if (tr->path == MAREY_TRACK_TRANSLATION) x->translation = marey_vec3_make(v[0], v[1], v[2]);
                    else if (tr->path == MAREY_TRACK_ROTATION) x->rotation = marey_quat_make(v[0], v[1], v[2], v[3]);
                    else x->scale = marey_vec3_make(v[0], v[1], v[2]);
                }
            } else {
                marey_clip_sample(&c->clip, t, MAREY_CLIP_LOOP, c->cursors, c->pose, JOINTS, NULL);
            }
            marey_bench_sink += c->pose[s % JOINTS].rotation.x;
        }
    }
    marey_set_simd_level(old);
}

typedef struct copy_pose_ctx {
    marey_transform *dst;
    const marey_transform *src;
    int iters;
} copy_pose_ctx;

static void run_copy_pose(void *p)
{
    copy_pose_ctx *c = p;
    for (int it = 0; it < c->iters * SAMPLES; it++) {
        memcpy(c->dst, c->src, JOINTS * sizeof *c->dst);
        marey_bench_sink += c->dst[it % JOINTS].translation.x;
    }
}

int marey_bench_sample(int argc, char **argv)
{
    marey_bench_report r;
    marey_bench_begin(&r, "sample", argc, argv);
    int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 15);
    srand(1);
    uint32_t track_count = JOINTS * 3;
    float *times = malloc((size_t)track_count * KEYS * sizeof(float));
    float *values = malloc((size_t)track_count * KEYS * 4 * sizeof(float));
    marey_track *tracks = calloc(track_count, sizeof *tracks);
    marey_curve_cursor *cursors = calloc(track_count, sizeof *cursors);
    marey_transform *pose = malloc(JOINTS * sizeof *pose), *rest = malloc(JOINTS * sizeof *rest);
    float *seq = malloc(SAMPLES * sizeof(float)), *rnd = malloc(SAMPLES * sizeof(float));
    float *off = malloc(SAMPLES * sizeof(float));
    if (!times || !values || !tracks || !cursors || !pose || !rest || !seq || !rnd || !off) {
        fprintf(stderr, "marey-bench sample: out of memory\n");
        return 1;
    }
    for (uint32_t i = 0; i < track_count; i++) {
        float *ts = times + (size_t)i * KEYS, *vs = values + (size_t)i * KEYS * 4;
        marey_track_path path = (marey_track_path)(i % 3);
        uint32_t dim = path == MAREY_TRACK_ROTATION ? 4 : 3;
        marey_vec3 axis = marey_vec3_normalize(marey_vec3_make(frand(-1, 1), frand(-1, 1), frand(-1, 1)));
        float phase = frand(0, 6.28f), amp = frand(0.2f, 1.5f);
        for (int k = 0; k < KEYS; k++) {
            ts[k] = (float)k / 30.0f;
            float s = amp * sinf(phase + 0.9f * ts[k]);
            if (path == MAREY_TRACK_ROTATION) {
                marey_quat q = marey_quat_from_axis_angle(axis, s);
                memcpy(vs + 4 * k, &q, sizeof q);
            } else {
                float base = path == MAREY_TRACK_SCALE ? 1.0f : 0.0f;
                vs[3 * k] = base + 0.1f * s;
                vs[3 * k + 1] = base + 0.2f * s;
                vs[3 * k + 2] = base - 0.1f * s;
            }
        }
        marey_curve c = {path == MAREY_TRACK_ROTATION ? MAREY_CURVE_QUAT : MAREY_CURVE_SCALAR,
                         dim, KEYS, ts, vs, NULL, NULL, NULL, NULL, MAREY_INTERP_LINEAR,
                         MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT};
        tracks[i].joint = i / 3;
        tracks[i].path = path;
        tracks[i].curve = c;
    }
    for (int j = 0; j < JOINTS; j++) {
        marey_transform id = {{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}};
        rest[j] = pose[j] = id;
    }
    for (int s = 0; s < SAMPLES; s++) {
        seq[s] = (float)s / 60.0f;
        rnd[s] = frand(0, 10.0f);
        off[s] = ((float)s + 0.5f) / 60.0f;
    }
    sample_ctx ctx = {{"bench", 0, track_count, tracks}, tracks, cursors, pose, rest, seq, 4, 0, NULL, NULL};
    ctx.clip.duration = marey_clip_compute_duration(&ctx.clip);
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_clip_runtime rt;
    if (marey_clip_prepare(&ctx.clip, JOINTS, &arena, &rt, NULL) != MAREY_OK) {
        fprintf(stderr, "marey-bench sample: marey_clip_prepare failed\n");
        return 1;
    }
    ctx.rt = &rt;
    ctx.rt_cursors = calloc(rt.cursor_count, sizeof *ctx.rt_cursors);
    if (!ctx.rt_cursors) {
        fprintf(stderr, "marey-bench sample: out of memory\n");
        return 1;
    }
    double per = 1e9 / ((double)ctx.iters * SAMPLES * JOINTS);

    copy_pose_ctx cc = {rest, pose, ctx.iters};
    double copy_ns = marey_bench_median(run_copy_pose, &cc, reps) * per;

    const char *names[2] = {"sequential_64_joints", "random_64_joints"};
    const float *patterns[2] = {seq, rnd};
    const double ozz[2] = {16.0, 77.0};
    double fast[2], general[2], runtime[2], scalar[2], avx2[2];
    for (int m = 0; m < 2; m++) {
        ctx.times = patterns[m];
        ctx.mode = 0;
        fast[m] = marey_bench_median(run_sample, &ctx, reps) * per;
        ctx.mode = 1;
        general[m] = marey_bench_median(run_sample, &ctx, reps) * per;
        ctx.mode = 2;
        runtime[m] = marey_bench_median(run_sample, &ctx, reps) * per;
        ctx.mode = 3;
        scalar[m] = marey_bench_median(run_sample, &ctx, reps) * per;
        ctx.mode = 4;
        avx2[m] = marey_bench_median(run_sample, &ctx, reps) * per;
    }
    for (int m = 0; m < 2; m++) {
        char extra[256];
        snprintf(extra, sizeof extra,
                 "\"tracks_per_joint\": 3, \"keys_per_track\": %d, \"pose_memcpy_ns_per_joint\": %.4g, "
                 "\"ozz_0_16_avx2_ns_per_joint\": %.4g",
                 KEYS, copy_ns, ozz[m]);
        marey_bench_case(&r, names[m], fast[m], "ns/joint", general[m], "marey_curve_eval per track", extra);
    }
    for (int m = 0; m < 2; m++) {
        char name[64], extra[256];
        snprintf(name, sizeof name, "runtime_%s", names[m]);
        snprintf(extra, sizeof extra,
                 "\"kernel\": \"%s\", \"scalar_reference_ns_per_joint\": %.4g, "
                 "\"avx2_kernel_ns_per_joint\": %.4g, "
                 "\"ozz_0_16_avx2_ns_per_joint\": %.4g, \"ratio_to_ozz\": %.3f",
                 marey_simd_level_name(marey_get_simd_level()),
                 scalar[m], avx2[m], ozz[m], runtime[m] / ozz[m]);
        marey_bench_case(&r, name, runtime[m], "ns/joint", fast[m], "marey_clip_sample", extra);
        snprintf(name, sizeof name, "runtime_%s_scalar", names[m]);
        marey_bench_case(&r, name, scalar[m], "ns/joint", fast[m], "marey_clip_sample", NULL);
    }
    {
        ctx.times = off;
        ctx.mode = 0;
        double base = marey_bench_median(run_sample, &ctx, reps) * per;
        ctx.mode = 2;
        double rtm = marey_bench_median(run_sample, &ctx, reps) * per;
        char extra[128];
        snprintf(extra, sizeof extra, "\"ozz_0_16_avx2_ns_per_joint\": 16, \"ratio_to_ozz\": %.3f", rtm / 16.0);
        marey_bench_case(&r, "runtime_sequential_off_keys_64_joints", rtm, "ns/joint", base,
                         "marey_clip_sample", extra);
    }
    marey_bench_end(&r);
    free(ctx.rt_cursors);
    marey_arena_reset(&arena);
    free(times);
    free(values);
    free(tracks);
    free(cursors);
    free(pose);
    free(rest);
    free(seq);
    free(rnd);
    free(off);
    return 0;
}
