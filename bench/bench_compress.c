/* marey-bench compress [--json] [--shared DIR]: compressed clips (.mcl).
 *
 * For each BVH file of ../shared/mocap (--shared DIR, else $MAREY_SHARED, else found by
 * walking up from the executable) and for a long generated clip (64 joints, 60 s at 30
 * keys/s, translation + rotation + scale per joint, smooth sines):
 *   ratio_*      raw bytes (10 float32 per joint per frame) over .mcl bytes; the extras
 *                give both sizes and the compressor's measured max and p99 error (in
 *                units of the bound E);
 *   compress_*   MB/s of raw input through marey_clip_compress, one thread, against a
 *                memcpy of the raw bytes in the same run;
 *   sequential_* / random_*   marey_mcl_sample ns/joint (600 samples at 60 Hz, and 600
 *                random times) with the kernel of the detected SIMD level (the AVX2
 *                source, built for AVX-512 too, where the CPU has it), against the uncompressed prepared runtime
 *                (marey_clip_prepare + marey_clip_runtime_sample, at its own detected
 *                level) on the same clip in the same run;
 *   sequential_scalar_* / random_scalar_*   the same with the scalar kernel. The three
 *                are timed in turn, one run of each per round, and each is the median of
 *                its rounds: on a loaded machine a burst of load then falls on all three.
 *                They are timed in thread CPU time, not wall time (see cpu_now).
 * --sampling-only leaves out the compression-speed cases (one compression per clip
 * remains, for the clip to sample). */
#include "bench.h"

#include "marey/bvh.h"
#include "marey/clip_compress.h"
#include "marey/clip_runtime.h"

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

enum { SAMPLES = 600 };

typedef struct run_ctx {
    const marey_skeleton *sk;
    const marey_clip *clip;
    const marey_mcl *m;
    marey_mcl_cursor *cur;
    const marey_clip_runtime *rt;
    marey_curve_cursor *rc;
    marey_transform *pose;
    const float *times;
    bool compressed;
    marey_simd_level level; /* the compressed kernel's */
} run_ctx;

static void run_sample(void *p)
{
    run_ctx *c = p;
    uint32_t J = c->sk->joint_count;
    if (c->compressed)
        marey_mcl_cursor_reset(c->cur);
    else
        memset(c->rc, 0, c->rt->cursor_count * sizeof *c->rc);
    for (int s = 0; s < SAMPLES; s++) {
        if (c->compressed)
            marey_mcl_sample(c->m, c->times[s], MAREY_CLIP_LOOP, c->cur, c->pose, J);
        else
            marey_clip_runtime_sample(c->rt, c->times[s], MAREY_CLIP_LOOP, c->rc, c->pose, J, NULL);
        marey_bench_sink += c->pose[s % J].rotation.x;
    }
}

/* This thread's CPU time in seconds: on the shared machine a process may get a third of
 * a core, and wall time would count the time it waits for one. */
static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Medians of nv variants timed in turn (thread CPU time): every round runs each once
 * untimed, to bring its data back into the caches the others used, then once timed, at
 * its SIMD level. */
static void interleaved_medians(run_ctx *v, int nv, int reps, double *out)
{
    enum { MAXR = 101, MAXV = 4 };
    if (reps < 1) reps = 1;
    if (reps > MAXR) reps = MAXR;
    static double t[MAXV][MAXR];
    const marey_simd_level old = marey_get_simd_level();
    for (int r = 0; r < reps; r++)
        for (int i = 0; i < nv; i++) {
            marey_set_simd_level(v[i].compressed ? v[i].level : old);
            run_sample(&v[i]);
            double t0 = cpu_now();
            run_sample(&v[i]);
            t[i][r] = cpu_now() - t0;
        }
    marey_set_simd_level(old);
    for (int i = 0; i < nv; i++) {
        for (int a = 1; a < reps; a++) /* insertion sort: reps is small */
            for (int b = a; b > 0 && t[i][b] < t[i][b - 1]; b--) {
                double x = t[i][b];
                t[i][b] = t[i][b - 1];
                t[i][b - 1] = x;
            }
        out[i] = t[i][reps / 2];
    }
}

typedef struct comp_ctx {
    const marey_skeleton *sk;
    const marey_clip *clip;
} comp_ctx;

static void run_compress(void *p)
{
    comp_ctx *c = p;
    marey_buffer b = {0};
    marey_clip_compress(c->sk, c->clip, NULL, &b, NULL, NULL);
    marey_bench_sink += (float)b.size;
    marey_buffer_free(&b);
}

typedef struct copy_ctx {
    uint8_t *dst, *src;
    size_t n;
} copy_ctx;

static void run_copy(void *p)
{
    copy_ctx *c = p;
    memcpy(c->dst, c->src, c->n);
    marey_bench_sink += c->dst[c->n / 2];
}

static void bench_clip(marey_bench_report *r, const char *label, const marey_skeleton *sk, const marey_clip *clip,
                       int reps, bool speed, size_t *raw_total, size_t *comp_total)
{
    marey_buffer b = {0};
    marey_compress_stats st;
    marey_error e = {0};
    if (marey_clip_compress(sk, clip, NULL, &b, &st, &e) != MAREY_OK) {
        fprintf(stderr, "marey-bench compress: %s: %s\n", label, e.message);
        return;
    }
    *raw_total += st.raw_size;
    *comp_total += st.compressed_size;
    char name[160], extra[512];
    snprintf(extra, sizeof extra,
             "\"raw_bytes\": %zu, \"mcl_bytes\": %zu, \"joints\": %u, \"frames\": %u, \"rate_hz\": %.4g, "
             "\"error_bound\": %.4g, \"max_error_in_E\": %.3f, \"p99_error_in_E\": %.3f",
             st.raw_size, st.compressed_size, st.joint_count, st.frame_count, (double)st.sample_rate,
             (double)st.error, (double)(st.max_error / st.error), (double)(st.p99_error / st.error));
    snprintf(name, sizeof name, "ratio_%s", label);
    marey_bench_case(r, name, (double)st.raw_size / (double)st.compressed_size, "x raw", 1.0, "raw", extra);

    if (speed) {
        comp_ctx cc = {sk, clip};
        int creps = st.raw_size > ((size_t)8 << 20) ? 1 : 3;
        double ct = marey_bench_median(run_compress, &cc, creps);
        copy_ctx cp = {malloc(st.raw_size), malloc(st.raw_size), st.raw_size};
        memset(cp.src, 1, cp.n);
        double mt = marey_bench_median(run_copy, &cp, reps);
        free(cp.dst);
        free(cp.src);
        snprintf(name, sizeof name, "compress_%s", label);
        marey_bench_case(r, name, (double)st.raw_size / ct / 1e6, "MB/s", (double)st.raw_size / mt / 1e6,
                         "memcpy of the raw bytes", "\"acl_mb_per_s_one_thread\": 12.7");
    }

    marey_mcl *m = NULL;
    marey_mcl_cursor cur = {0};
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_clip_runtime rt;
    if (marey_mcl_load_memory(b.data, b.size, NULL, &m, NULL) != MAREY_OK ||
        marey_mcl_cursor_init(&cur, m, NULL) != MAREY_OK ||
        marey_clip_prepare(clip, sk->joint_count, &arena, &rt, NULL) != MAREY_OK) {
        fprintf(stderr, "marey-bench compress: %s: load or prepare failed\n", label);
        return;
    }
    marey_curve_cursor *rc = calloc(rt.cursor_count ? rt.cursor_count : 1, sizeof *rc);
    marey_transform *pose = malloc(sk->joint_count * sizeof *pose);
    float seq[SAMPLES], rnd[SAMPLES];
    for (int s = 0; s < SAMPLES; s++) {
        seq[s] = (float)s / 60.0f;
        rnd[s] = clip->duration * (float)rand() / (float)RAND_MAX;
    }
    marey_skeleton_rest_pose(sk, pose);
    const char *modes[2] = {"sequential", "random"};
    const float *ts[2] = {seq, rnd};
    double per = 1e9 / ((double)SAMPLES * sk->joint_count);
    const marey_simd_level top = marey_get_simd_level();
    for (int k = 0; k < 2; k++) {
        run_ctx v[3] = {{sk, clip, m, &cur, &rt, rc, pose, ts[k], true, top},
                        {sk, clip, m, &cur, &rt, rc, pose, ts[k], true, MAREY_SIMD_SCALAR},
                        {sk, clip, m, &cur, &rt, rc, pose, ts[k], false, top}};
        double tm[3];
        interleaved_medians(v, 3, reps, tm);
        const char *ozz = k == 0 ? "\"ozz_ns_per_joint\": 16" : "\"ozz_ns_per_joint\": \"34-90\"";
        snprintf(extra, sizeof extra, "\"kernel\": \"%s\", %s", marey_simd_level_name(top), ozz);
        snprintf(name, sizeof name, "%s_%s", modes[k], label);
        marey_bench_case(r, name, tm[0] * per, "ns/joint", tm[2] * per, "prepared runtime (uncompressed)", extra);
        snprintf(name, sizeof name, "%s_scalar_%s", modes[k], label);
        marey_bench_case(r, name, tm[1] * per, "ns/joint", tm[2] * per, "prepared runtime (uncompressed)", ozz);
    }
    free(rc);
    free(pose);
    marey_arena_reset(&arena);
    marey_mcl_cursor_free(&cur);
    marey_mcl_free(m);
    marey_buffer_free(&b);
}

int marey_bench_compress(int argc, char **argv)
{
    marey_bench_report r;
    marey_bench_begin(&r, "compress", argc, argv);
    int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 9);
    bool speed = !marey_bench_has_flag(argc, argv, "--sampling-only");
    srand(1);
    size_t raw = 0, comp = 0;
    char dir[PATH_MAX / 2];
    if (marey_bench_shared_dir(argc, argv, "mocap", dir, sizeof dir)) {
        static const char *files[] = {"cmu_12_01_walk", "pirouette", "pybvh_test1", "pybvh_test2", "rotation_first_root"};
        for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
            char path[PATH_MAX];
            snprintf(path, sizeof path, "%s/%s.bvh", dir, files[i]);
            marey_asset *a = NULL;
            if (marey_bvh_load_file(path, NULL, &a, NULL) != MAREY_OK || !a->clip_count) {
                fprintf(stderr, "marey-bench compress: cannot load %s\n", path);
                marey_asset_free(a);
                continue;
            }
            bench_clip(&r, files[i], &a->skeleton, &a->clips[0], reps, speed, &raw, &comp);
            marey_asset_free(a);
        }
        marey_bench_case(&r, "ratio_all_shared_mocap", (double)raw / (double)comp, "x raw", 20.0,
                         "the 20:1 requirement", "\"acl_cmu_ratio\": 19.8");
    } else {
        fprintf(stderr, "marey-bench compress: ../shared/mocap not found (--shared DIR): mocap cases skipped\n");
    }

    /* The long generated clip: 64 joints in a chain of 8 limbs of 8, 60 s at 30 keys/s. */
    enum { GJ = 64, GK = 1801 };
    int32_t par[GJ];
    marey_transform rest[GJ];
    for (int j = 0; j < GJ; j++) {
        par[j] = j % 8 == 0 ? (j ? 0 : -1) : j - 1;
        rest[j] = marey_transform_identity();
        if (j) rest[j].translation = marey_vec3_make(0.1f, 0, 0);
    }
    marey_skeleton sk = {GJ, par, NULL, rest, NULL};
    float *times = malloc(GK * sizeof(float));
    float *vals = malloc((size_t)GJ * 3 * GK * 4 * sizeof(float));
    marey_track *tracks = calloc(GJ * 3, sizeof *tracks);
    for (int k = 0; k < GK; k++) times[k] = (float)k / 30.0f;
    for (int i = 0; i < GJ * 3; i++) {
        float *v = vals + (size_t)i * GK * 4;
        marey_track_path path = (marey_track_path)(i % 3);
        marey_vec3 axis = marey_vec3_normalize(marey_vec3_make((float)rand() / RAND_MAX - 0.5f,
                                                               (float)rand() / RAND_MAX - 0.5f, 0.3f));
        float ph = 6.28f * (float)rand() / RAND_MAX, w = 0.5f + 2.0f * (float)rand() / RAND_MAX;
        for (int k = 0; k < GK; k++) {
            float s = sinf(ph + w * times[k]);
            if (path == MAREY_TRACK_ROTATION) {
                marey_quat q = marey_quat_from_axis_angle(axis, 0.6f * s);
                memcpy(v + 4 * k, &q, sizeof q);
            } else if (path == MAREY_TRACK_TRANSLATION) {
                v[3 * k] = 0.1f + 0.01f * s, v[3 * k + 1] = 0.005f * s, v[3 * k + 2] = 0;
            } else {
                v[3 * k] = v[3 * k + 1] = v[3 * k + 2] = 1.0f + 0.02f * s;
            }
        }
        marey_curve c = {path == MAREY_TRACK_ROTATION ? MAREY_CURVE_QUAT : MAREY_CURVE_SCALAR,
                         path == MAREY_TRACK_ROTATION ? 4u : 3u, GK, times, v, NULL, NULL, NULL, NULL,
                         MAREY_INTERP_LINEAR, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT};
        tracks[i] = (marey_track){(uint32_t)(i / 3), path, c};
    }
    static char gname[] = "generated";
    marey_clip clip = {gname, 60.0f, GJ * 3, tracks};
    size_t graw = 0, gcomp = 0;
    bench_clip(&r, "generated_64_joints_60s", &sk, &clip, reps, speed, &graw, &gcomp);
    free(times);
    free(vals);
    free(tracks);
    marey_bench_end(&r);
    return 0;
}
