/* marey-bench skin: ns per vertex for LBS and DQS at 1, 4 and 8 influences, positions and
 * normals, 10k / 100k / 1M vertices, 1 and 2 threads, against the memory roofline
 * measured in the same run.
 *
 * Data layout (what marey recommends for a runtime mesh): positions and normals as
 * separate packed float32 xyz arrays (12 B each, in and out), joints uint16 and weights
 * unorm8 per vertex (3 B per influence). Bytes per vertex = 24 read + 24 written + 3 C
 * read: 51, 60 and 72 B for 1, 4 and 8 influences. The palette (64 joints) stays in L1.
 *
 * Baseline: the bandwidth-limited time of the case, bytes / B with B the copy bandwidth
 * (marey_bench_copy_bandwidth: a memcpy of half the case's traffic, so that it moves the
 * same number of bytes through the same cache level). roofline_fraction = that time /
 * measured time. For scale, outside this run: ozz-animation 0.16 (AVX2, one thread)
 * was measured at 4.45 ns per vertex for 4 influences with normals at 1M vertices on the
 * development machine (42% of its roofline, 68 B per vertex at 36.5 GB/s); the
 * lbs/4/1M/1-thread case reports its speed-up over that figure as "vs_ozz". */
#include "bench.h"

#include "marey/skin.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NJ 64

typedef struct ctx {
    marey_skin_job job;
    marey_skinning_method method;
    marey_skin_pool *pool;
    bool reference;
} ctx;

static void run(void *p)
{
    ctx *c = p;
    if (c->reference) {
        if (c->method == MAREY_SKINNING_LBS) marey_skin_lbs_reference(&c->job, 0, c->job.vertex_count);
        else marey_skin_dqs_reference(&c->job, 0, c->job.vertex_count);
    } else if (c->pool) {
        marey_skin_pool_run(c->pool, &c->job, c->method, 0, c->job.vertex_count);
    } else {
        marey_skin_run(&c->job, c->method, 0, c->job.vertex_count);
    }
    marey_bench_sink += c->job.out_positions[c->job.vertex_count / 2 * 3];
}

static uint64_t rng = 7;
static float frand(void)
{
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return (float)((rng >> 40) & 0xFFFFFF) / 16777216.0f;
}

int marey_bench_skin(int argc, char **argv)
{
    marey_bench_report rep;
    marey_bench_begin(&rep, "skin", argc, argv);
    const uint32_t max_n = (uint32_t)marey_bench_arg_long(argc, argv, "--max-vertices", 1000000);
    const int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 11);
    /* --float-weights: float32 weights instead of unorm8 (4 B per influence instead of 1) */
    const bool float_weights = marey_bench_has_flag(argc, argv, "--float-weights");
    const uint32_t sizes[] = {10000, 100000, 1000000};
    const uint32_t counts[] = {1, 4, 8};
    /* Rigid palette (a posed character): rotations about random axes, translations. */
    marey_mat4 mats[NJ];
    marey_dualquat dqs[NJ];
    for (int j = 0; j < NJ; j++) {
        marey_quat q = marey_quat_normalize(marey_quat_make(frand() - 0.5f, frand() - 0.5f, frand() - 0.5f, 1.0f));
        marey_transform t = {marey_vec3_make(frand(), frand(), frand()), q, marey_vec3_make(1, 1, 1)};
        mats[j] = marey_transform_to_mat4(t);
    }
    marey_skin_dualquats_from_matrices(mats, NJ, dqs, NULL);
    size_t N = max_n;
    float *pos = malloc(12 * N), *nrm = malloc(12 * N), *op = malloc(12 * N), *on = malloc(12 * N);
    uint16_t *jnt = malloc(2 * N * 8);
    uint8_t *w8 = malloc(N * 8);
    float *wf = malloc(4 * N * 8);
    if (!pos || !nrm || !op || !on || !jnt || !w8 || !wf) {
        fprintf(stderr, "marey-bench skin: out of memory\n");
        return 1;
    }
    for (size_t i = 0; i < 3 * N; i++) {
        pos[i] = frand() * 2 - 1;
        nrm[i] = frand() * 2 - 1;
    }
    memset(op, 0, 12 * N);
    memset(on, 0, 12 * N);
    marey_skin_pool *pool2 = NULL;
    marey_skin_pool_create(2, NULL, &pool2, NULL);
    for (size_t ci = 0; ci < sizeof counts / sizeof counts[0]; ci++) {
        uint32_t C = counts[ci];
        /* Joints of one vertex are neighbours in the skeleton (as in real rigs); weights
         * random, normalised and quantised so each vertex sums to exactly 255. */
        for (size_t v = 0; v < N; v++) {
            uint32_t base = (uint32_t)(frand() * (NJ - 8));
            for (uint32_t k = 0; k < C; k++) {
                jnt[v * C + k] = (uint16_t)(base + k);
                wf[v * C + k] = frand() + 0.05f;
            }
        }
        marey_skin_weights_normalize(wf, (uint32_t)N, C, NULL);
        marey_skin_weights_quantize(wf, (uint32_t)N, C, 8, w8, NULL);
        double bytes_per_vertex = 48.0 + (float_weights ? 6.0 : 3.0) * C;
        for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
            uint32_t n = sizes[si];
            if (n > max_n) continue;
            double traffic = bytes_per_vertex * n;
            double bw = marey_bench_copy_bandwidth((size_t)(traffic / 2));
            double roof_ns = bw > 0 ? traffic / bw / n * 1e9 : 0;
            double lbs_ns_1t = 0;
            for (int method = 0; method < 2; method++) {
                for (int threads = 1; threads <= 2; threads++) {
                    if (threads == 2 && !pool2) continue;
                    ctx c = {{0}, (marey_skinning_method)method, threads == 2 ? pool2 : NULL, false};
                    c.job.vertex_count = n;
                    c.job.influence_count = C;
                    c.job.joints = jnt;
                    c.job.weights = float_weights ? (const void *)wf : (const void *)w8;
                    c.job.weight_format = float_weights ? MAREY_WEIGHTS_FLOAT32 : MAREY_WEIGHTS_UNORM8;
                    c.job.joint_count = NJ;
                    c.job.matrices = mats;
                    c.job.dualquats = dqs;
                    c.job.in_positions = pos;
                    c.job.in_normals = nrm;
                    c.job.out_positions = op;
                    c.job.out_normals = on;
                    double t = marey_bench_median(run, &c, reps);
                    double ns = t / n * 1e9;
                    char name[96], extra[512];
                    snprintf(name, sizeof name, "%s/%u_influences/%u_vertices/%d_threads",
                             method ? "dqs" : "lbs", C, n, threads);
                    int len = snprintf(extra, sizeof extra,
                                       "\"method\": \"%s\", \"influences\": %u, \"vertices\": %u, \"threads\": %d, "
                                       "\"normals\": true, \"bytes_per_vertex\": %.0f, \"bandwidth_gbs\": %.2f, "
                                       "\"roofline_ns_per_vertex\": %.4f, \"roofline_fraction\": %.3f, \"kernel\": \"%s\"",
                                       method ? "dqs" : "lbs", C, n, threads, bytes_per_vertex, bw / 1e9, roof_ns,
                                       ns > 0 ? roof_ns / ns : 0.0, marey_simd_level_name(marey_get_simd_level()));
                    if (method == 0 && threads == 1) lbs_ns_1t = ns;
                    if (method == 1 && threads == 1 && lbs_ns_1t > 0 && len > 0 && (size_t)len < sizeof extra)
                        len += snprintf(extra + len, sizeof extra - (size_t)len, ", \"dqs_over_lbs\": %.3f", ns / lbs_ns_1t);
                    if (method == 0 && threads == 1 && C == 4 && n == 1000000 && len > 0 && (size_t)len < sizeof extra)
                        snprintf(extra + len, sizeof extra - (size_t)len, ", \"ozz_ns_per_vertex\": 4.45, \"vs_ozz\": %.3f",
                                 4.45 / ns);
                    marey_bench_case(&rep, name, ns, "ns/vertex", roof_ns, "copy-roofline", extra);
                }
            }
        }
        /* The AVX2 kernel on the largest mesh, against the default kernel's time in this
         * run (ratio > 1: the default is that much faster). */
        if (C == 4 && marey_simd_level_detected() >= MAREY_SIMD_AVX2 &&
            marey_get_simd_level() != MAREY_SIMD_AVX2) {
            uint32_t n = max_n < 1000000 ? max_n : 1000000;
            for (int method = 0; method < 2; method++) {
                ctx c = {{0}, (marey_skinning_method)method, NULL, false};
                c.job.vertex_count = n;
                c.job.influence_count = C;
                c.job.joints = jnt;
                c.job.weights = float_weights ? (const void *)wf : (const void *)w8;
                c.job.weight_format = float_weights ? MAREY_WEIGHTS_FLOAT32 : MAREY_WEIGHTS_UNORM8;
                c.job.joint_count = NJ;
                c.job.matrices = mats;
                c.job.dualquats = dqs;
                c.job.in_positions = pos;
                c.job.in_normals = nrm;
                c.job.out_positions = op;
                c.job.out_normals = on;
                double def = marey_bench_median(run, &c, reps) / n * 1e9;
                marey_simd_level old = marey_get_simd_level();
                marey_set_simd_level(MAREY_SIMD_AVX2);
                double ns = marey_bench_median(run, &c, reps) / n * 1e9;
                marey_set_simd_level(old);
                char name[96], extra[160];
                snprintf(name, sizeof name, "%s_avx2/4_influences/%u_vertices/1_threads", method ? "dqs" : "lbs", n);
                snprintf(extra, sizeof extra, "\"kernel\": \"avx2\", \"baseline_kernel\": \"%s\"",
                         marey_simd_level_name(old));
                marey_bench_case(&rep, name, ns, "ns/vertex", def, "default-kernel", extra);
            }
        }
        /* the scalar reference, for the SIMD speed-up */
        if (C == 4 && max_n >= 100000) {
            for (int method = 0; method < 2; method++) {
                ctx c = {{0}, (marey_skinning_method)method, NULL, true};
                c.job.vertex_count = 100000;
                c.job.influence_count = C;
                c.job.joints = jnt;
                c.job.weights = w8;
                c.job.weight_format = MAREY_WEIGHTS_UNORM8;
                c.job.joint_count = NJ;
                c.job.matrices = mats;
                c.job.dualquats = dqs;
                c.job.in_positions = pos;
                c.job.in_normals = nrm;
                c.job.out_positions = op;
                c.job.out_normals = on;
                double ns = marey_bench_median(run, &c, 5) / 100000 * 1e9;
                char name[96];
                snprintf(name, sizeof name, "%s_scalar_reference/4_influences/100000_vertices/1_threads",
                         method ? "dqs" : "lbs");
                marey_bench_case(&rep, name, ns, "ns/vertex", 0, NULL, "\"kernel\": \"scalar\"");
            }
        }
    }
    marey_skin_pool_destroy(pool2);
    free(pos);
    free(nrm);
    free(op);
    free(on);
    free(jnt);
    free(w8);
    free(wf);
    marey_bench_end(&rep);
    return 0;
}
