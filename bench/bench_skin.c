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
 * lbs/4/1M/1-thread and lbs_sorted/4/1M/1-thread cases report their speed-up over that
 * figure as "vs_ozz".
 *
 * Cases: <variant>[_avx2]/<C>_influences/<n>_vertices/<t>_threads for the variants lbs,
 * dqs and lbs_rigid_normals (LBS with the rigid-palette normal path: this palette is
 * rigid) on the mesh as generated (blocks of 8 or 16 vertices share no joints: the
 * worst case), and lbs_sorted, dqs_sorted on the same mesh ordered by joint tuple
 * (marey_skin_order_by_joints: nearly every block shares its joints,
 * "shared_joint_blocks"); dqs_flips and dqs_flips_sorted with a palette whose blends cross
 * hemispheres (the antipodality fix at work; the plain palette is in one hemisphere,
 * as a rig's usually is); the default kernel and, on a CPU with more than AVX2, the AVX2
 * kernel forced; two threads through a marey_skin_pool, which picks its thread count from
 * the work ("threads_used"). pool_crossover[_sorted]/... times two threads forced against
 * one, alternating, at small sizes: where MAREY_SKIN_POOL_MIN_WORK comes from.
 * model_lbs[_ordered]/<Model>/... (with ../shared/models): real meshes in their file
 * order and ordered. */
#include "bench.h"

#include "marey/io.h"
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

/* The vertex streams every case skins: packed float positions and normals, in and out. */
typedef struct streams {
    const float *pos, *nrm;
    float *op, *on;
} streams;

/* A job on those streams with the influences and palettes given. */
static marey_skin_job bench_job(uint32_t n, uint32_t C, const uint16_t *joints, const void *weights,
                                marey_weight_format format, uint32_t joint_count, const marey_mat4 *mats,
                                const marey_dualquat *dqs, streams s)
{
    marey_skin_job j = {0};
    j.vertex_count = n;
    j.influence_count = C;
    j.joints = joints;
    j.weights = weights;
    j.weight_format = format;
    j.joint_count = joint_count;
    j.matrices = mats;
    j.dualquats = dqs;
    j.in_positions = s.pos;
    j.in_normals = s.nrm;
    j.out_positions = s.op;
    j.out_normals = s.on;
    return j;
}

static uint64_t rng = 7;
static float frand(void)
{
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return (float)((rng >> 40) & 0xFFFFFF) / 16777216.0f;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double median9(double *t, size_t n)
{
    qsort(t, n, sizeof *t, cmp_double);
    return t[n / 2];
}

/* Real meshes: the first skinned primitive of a shared sample model, its influences
 * normalised, tiled to at least 100k vertices (copies one after another, so each keeps
 * the file's vertex order), skinned by LBS with a rigid palette in the file's order and
 * in joint-tuple order (influences sorted by joint, vertices by tuple); normals +z where
 * the file has none. shared_influences_sorted: the fraction with the influences sorted by
 * joint but the vertices left in the file's order. shared_before /
 * shared_after: the fraction of blocks of the kernel's width whose vertices share their
 * joints. */
static void model_cases(marey_bench_report *rep, const char *models, const char *name, int reps)
{
    char path[1200];
    if (snprintf(path, sizeof path, "%.1000s/%.60s/%.60s.glb", models, name, name) >= (int)sizeof path) return;
    marey_load_options lo;
    memset(&lo, 0, sizeof lo);
    lo.quiet = true;
    marey_asset *asset = NULL;
    marey_error e = {0};
    if (marey_asset_load_file(path, &lo, &asset, &e) != MAREY_OK) {
        fprintf(stderr, "marey-bench skin: %s: %s\n", path, e.message);
        return;
    }
    const marey_primitive *pr = NULL;
    for (uint32_t m = 0; m < asset->mesh_count && !pr; m++)
        for (uint32_t p = 0; p < asset->meshes[m].primitive_count && !pr; p++)
            if (asset->meshes[m].primitives[p].influence_count && asset->meshes[m].primitives[p].positions)
                pr = &asset->meshes[m].primitives[p];
    if (!pr) {
        fprintf(stderr, "marey-bench skin: %s has no skinned primitive\n", path);
        marey_asset_free(asset);
        return;
    }
    const uint32_t C = pr->influence_count, nv = pr->vertex_count;
    const uint32_t copies = (100000 + nv - 1) / nv, n = copies * nv;
    uint32_t nj = 1;
    for (size_t i = 0; i < (size_t)nv * C; i++)
        if (pr->joints[i] + 1u > nj) nj = pr->joints[i] + 1u;
    marey_mat4 *mats = malloc(sizeof *mats * nj);
    float *pos = malloc(12 * (size_t)n), *nrm = malloc(12 * (size_t)n), *op = malloc(12 * (size_t)n);
    float *on = malloc(12 * (size_t)n), *w = malloc(4 * (size_t)n * C), *w2 = malloc(4 * (size_t)n * C);
    uint16_t *j = malloc(2 * (size_t)n * C), *j2 = malloc(2 * (size_t)n * C);
    uint32_t *order = malloc(4 * (size_t)n);
    if (!mats || !pos || !nrm || !op || !on || !w || !w2 || !j || !j2 || !order) {
        fprintf(stderr, "marey-bench skin: out of memory\n");
        goto done;
    }
    for (uint32_t k = 0; k < nj; k++) {
        marey_quat q = marey_quat_normalize(marey_quat_make(frand() - 0.5f, frand() - 0.5f, frand() - 0.5f, 1.0f));
        marey_transform t = {marey_vec3_make(frand(), frand(), frand()), q, marey_vec3_make(1, 1, 1)};
        mats[k] = marey_transform_to_mat4(t);
    }
    for (uint32_t c = 0; c < copies; c++) {
        memcpy(pos + 3 * (size_t)c * nv, pr->positions, 12 * (size_t)nv);
        if (pr->normals) memcpy(nrm + 3 * (size_t)c * nv, pr->normals, 12 * (size_t)nv);
        else /* a file without normals (Fox): +z, for the timing's sake */
            for (size_t i = 0; i < nv; i++) memcpy(nrm + 3 * ((size_t)c * nv + i), (const float[3]){0, 0, 1}, 12);
        memcpy(j + (size_t)c * nv * C, pr->joints, 2 * (size_t)nv * C);
        memcpy(w + (size_t)c * nv * C, pr->weights, 4 * (size_t)nv * C);
    }
    marey_skin_weights_normalize(w, n, C, NULL);
    memcpy(j2, j, 2 * (size_t)n * C);
    memcpy(w2, w, 4 * (size_t)n * C);
    marey_skin_influences_sort_by_joint(j2, w2, n, C);
    const uint32_t bw = marey_skin_block_vertices();
    /* the influences sorted by joint, the vertices left in the file's order */
    const double sorted_only = (double)marey_skin_shared_joint_blocks(j2, n, C, bw) / (n / bw);
    if (marey_skin_order_by_joints(j2, n, C, NULL, order, &e) != MAREY_OK) {
        fprintf(stderr, "marey-bench skin: %s\n", e.message);
        goto done;
    }
    /* reorder the influences in place through copies of the sorted ones */
    {
        float *ws = malloc(4 * (size_t)n * C);
        uint16_t *js = malloc(2 * (size_t)n * C);
        if (!ws || !js) {
            free(ws);
            free(js);
            goto done;
        }
        marey_skin_order_apply(order, n, w2, 0, 4 * (size_t)C, ws, 0);
        marey_skin_order_apply(order, n, j2, 0, 2 * (size_t)C, js, 0);
        memcpy(w2, ws, 4 * (size_t)n * C);
        memcpy(j2, js, 2 * (size_t)n * C);
        free(ws);
        free(js);
    }
    const double before = (double)marey_skin_shared_joint_blocks(j, n, C, bw) / (n / bw);
    const double after = (double)marey_skin_shared_joint_blocks(j2, n, C, bw) / (n / bw);
    double ns[2];
    for (int ordered = 0; ordered < 2; ordered++) {
        ctx c = {bench_job(n, C, ordered ? j2 : j, ordered ? w2 : w, MAREY_WEIGHTS_FLOAT32, nj, mats, NULL,
                           (streams){pos, nrm, op, on}),
                 MAREY_SKINNING_LBS, NULL, false};
        ns[ordered] = marey_bench_median(run, &c, reps) / n * 1e9;
    }
    for (int ordered = 0; ordered < 2; ordered++) {
        char cname[96], extra[256];
        snprintf(cname, sizeof cname, "model_lbs%s/%s/%u_influences/%u_vertices/1_threads", ordered ? "_ordered" : "",
                 name, C, n);
        snprintf(extra, sizeof extra,
                 "\"vertices_in_file\": %u, \"copies\": %u, \"joints\": %u, \"block\": %u, \"shared_before\": %.4f, "
                 "\"shared_influences_sorted\": %.4f, \"shared_after\": %.4f, \"kernel\": \"%s\"",
                 nv, copies, nj, bw, before, sorted_only, after, marey_simd_level_name(marey_get_simd_level()));
        marey_bench_case(rep, cname, ns[ordered], "ns/vertex", ns[0], "file-order", extra);
    }
done:
    free(mats), free(pos), free(nrm), free(op), free(on), free(w), free(w2), free(j), free(j2), free(order);
    marey_asset_free(asset);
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
    /* The same motions with every third dual quaternion negated (q and −q are one motion):
     * blends then cross hemispheres and the kernels must find each vertex's dominant
     * influence and flip weights (the dqs_flips cases). */
    marey_dualquat dqs_neg[NJ];
    for (int j = 0; j < NJ; j++) {
        dqs_neg[j] = dqs[j];
        if (j % 3 == 1) {
            float *f = &dqs_neg[j].real.x;
            for (int e = 0; e < 8; e++) f[e] = -f[e];
        }
    }
    size_t N = max_n;
    float *pos = malloc(12 * N), *nrm = malloc(12 * N), *op = malloc(12 * N), *on = malloc(12 * N);
    uint16_t *jnt = malloc(2 * N * 8);
    uint8_t *w8 = malloc(N * 8);
    float *wf = malloc(4 * N * 8);
    /* the same influences in joint-tuple order (marey_skin_order_by_joints) */
    uint16_t *sjnt = malloc(2 * N * 8);
    uint8_t *sw8 = malloc(N * 8);
    float *swf = malloc(4 * N * 8);
    uint32_t *order = malloc(4 * N);
    if (!pos || !nrm || !op || !on || !jnt || !w8 || !wf || !sjnt || !sw8 || !swf || !order) {
        fprintf(stderr, "marey-bench skin: out of memory\n");
        return 1;
    }
    for (size_t i = 0; i < 3 * N; i++) {
        pos[i] = frand() * 2 - 1;
        nrm[i] = frand() * 2 - 1;
    }
    memset(op, 0, 12 * N);
    memset(on, 0, 12 * N);
    const streams io = {pos, nrm, op, on};
    marey_skin_pool *pool2 = NULL, *pool2_forced = NULL;
    marey_skin_pool_create(2, NULL, &pool2, NULL);
    marey_skin_pool_create(2, NULL, &pool2_forced, NULL);
    marey_skin_pool_set_min_work(pool2_forced, 1); /* both threads on every run */
    /* Kernels: the default (the process's SIMD level) and, on a CPU with more, AVX2 forced
     * (the kernel of most desktops: "_avx2" in the case name). */
    const marey_simd_level def_level = marey_get_simd_level();
    const bool with_avx2 = marey_simd_level_detected() >= MAREY_SIMD_AVX2 && def_level != MAREY_SIMD_AVX2;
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
        if (marey_skin_order_by_joints(jnt, (uint32_t)N, C, NULL, order, NULL) != MAREY_OK) {
            fprintf(stderr, "marey-bench skin: could not order the vertices\n");
            return 1;
        }
        marey_skin_order_apply(order, (uint32_t)N, jnt, 2 * C, 2 * C, sjnt, 0);
        marey_skin_order_apply(order, (uint32_t)N, w8, C, C, sw8, 0);
        marey_skin_order_apply(order, (uint32_t)N, wf, 4 * C, 4 * C, swf, 0);
        double bytes_per_vertex = 48.0 + (float_weights ? 6.0 : 3.0) * C;
        for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
            uint32_t n = sizes[si];
            if (n > max_n) continue;
            double traffic = bytes_per_vertex * n;
            double bw = marey_bench_copy_bandwidth((size_t)(traffic / 2));
            double roof_ns = bw > 0 ? traffic / bw / n * 1e9 : 0;
            for (int kernel = 0; kernel < (with_avx2 ? 2 : 1); kernel++) {
                marey_set_simd_level(kernel ? MAREY_SIMD_AVX2 : def_level);
                const char *kname = marey_simd_level_name(marey_get_simd_level());
                double lbs_ns_1t = 0;
                double sorted_lbs_ns_1t = 0;
                /* variant 0 LBS, 1 DQS, 2 LBS with the rigid-palette normal path; 3 LBS and 4
                 * DQS on the mesh ordered by joint tuple */
                static const char *const vnames[] = {"lbs",        "dqs",        "lbs_rigid_normals",
                                                     "lbs_sorted", "dqs_sorted", "dqs_flips",
                                                     "dqs_flips_sorted"};
                for (int variant = 0; variant < 7; variant++) {
                    const marey_skinning_method method =
                        variant == 1 || variant >= 4 ? MAREY_SKINNING_DQS : MAREY_SKINNING_LBS;
                    const char *vname = vnames[variant];
                    const bool sorted = variant == 3 || variant == 4 || variant == 6;
                    for (int threads = 1; threads <= 2; threads++) {
                        if (threads == 2 && !pool2) continue;
                        const void *weights = float_weights ? (const void *)(sorted ? swf : wf)
                                                            : (const void *)(sorted ? sw8 : w8);
                        ctx c = {bench_job(n, C, sorted ? sjnt : jnt, weights,
                                           float_weights ? MAREY_WEIGHTS_FLOAT32 : MAREY_WEIGHTS_UNORM8, NJ, mats,
                                           variant >= 5 ? dqs_neg : dqs, io),
                                 method, threads == 2 ? pool2 : NULL, false};
                        if (variant == 2) c.job.normals = MAREY_SKIN_NORMALS_RIGID;
                        double t = marey_bench_median(run, &c, reps);
                        double ns = t / n * 1e9;
                        char name[96], extra[512];
                        snprintf(name, sizeof name, "%s%s/%u_influences/%u_vertices/%d_threads", vname,
                                 kernel ? "_avx2" : "", C, n, threads);
                        int len = snprintf(extra, sizeof extra,
                                           "\"method\": \"%s\", \"influences\": %u, \"vertices\": %u, \"threads\": %d, "
                                           "\"threads_used\": %u, \"normals\": true, \"bytes_per_vertex\": %.0f, "
                                           "\"bandwidth_gbs\": %.2f, \"roofline_ns_per_vertex\": %.4f, "
                                           "\"roofline_fraction\": %.3f, \"kernel\": \"%s\"",
                                           method ? "dqs" : "lbs", C, n, threads,
                                           threads == 2 ? marey_skin_pool_threads_for(pool2, n, C) : 1,
                                           bytes_per_vertex, bw / 1e9, roof_ns, ns > 0 ? roof_ns / ns : 0.0, kname);
                        if (variant == 0 && threads == 1) lbs_ns_1t = ns;
                        if (variant == 3 && threads == 1) sorted_lbs_ns_1t = ns;
                        if ((variant == 1 || variant == 2) && threads == 1 && lbs_ns_1t > 0 && len > 0 &&
                            (size_t)len < sizeof extra)
                            len += snprintf(extra + len, sizeof extra - (size_t)len, ", \"%s_over_lbs\": %.3f",
                                            variant == 1 ? "dqs" : "rigid", ns / lbs_ns_1t);
                        if (variant == 3 && threads == 1 && lbs_ns_1t > 0 && len > 0 && (size_t)len < sizeof extra)
                            len += snprintf(extra + len, sizeof extra - (size_t)len, ", \"sorted_over_unsorted\": %.3f",
                                            ns / lbs_ns_1t);
                        if ((variant == 4 || variant == 6) && threads == 1 && sorted_lbs_ns_1t > 0 && len > 0 &&
                            (size_t)len < sizeof extra)
                            len += snprintf(extra + len, sizeof extra - (size_t)len, ", \"dqs_over_lbs\": %.3f",
                                            ns / sorted_lbs_ns_1t);
                        if (variant == 5 && threads == 1 && lbs_ns_1t > 0 && len > 0 && (size_t)len < sizeof extra)
                            len += snprintf(extra + len, sizeof extra - (size_t)len, ", \"dqs_over_lbs\": %.3f",
                                            ns / lbs_ns_1t);
                        if (sorted && len > 0 && (size_t)len < sizeof extra) {
                            uint32_t bw_ = marey_skin_block_vertices();
                            len += snprintf(extra + len, sizeof extra - (size_t)len,
                                            ", \"shared_joint_blocks\": %.4f",
                                            (double)marey_skin_shared_joint_blocks(sjnt, n, C, bw_) / (n / bw_));
                        }
                        if ((variant == 0 || variant == 3) && threads == 1 && C == 4 && n == 1000000 && len > 0 &&
                            (size_t)len < sizeof extra)
                            snprintf(extra + len, sizeof extra - (size_t)len,
                                     ", \"ozz_ns_per_vertex\": 4.45, \"vs_ozz\": %.3f", 4.45 / ns);
                        marey_bench_case(&rep, name, ns, "ns/vertex", roof_ns, "copy-roofline", extra);
                    }
                }
            }
            marey_set_simd_level(def_level);
        }
        /* The pool's crossover: two threads on every run against one, alternating rounds
         * (ratio < 1: two threads win at that size). MAREY_SKIN_POOL_MIN_WORK is set
         * from these figures. */
        if (C == 4 && pool2_forced) {
            const uint32_t small[] = {4000, 8000, 16000, 32000, 64000, 128000, 256000};
            /* the mesh as generated, and ordered by joints (the fastest kernel path: where
             * the fixed cost of a second thread weighs most) */
            for (int sorted = 0; sorted < 2; sorted++)
            for (size_t si = 0; si < sizeof small / sizeof small[0]; si++) {
                uint32_t n = small[si];
                if (n > max_n) continue;
                ctx c1 = {bench_job(n, C, sorted ? sjnt : jnt, sorted ? sw8 : w8, MAREY_WEIGHTS_UNORM8, NJ, mats,
                                    NULL, io),
                          MAREY_SKINNING_LBS, NULL, false};
                ctx c2 = c1;
                c2.pool = pool2_forced;
                double t1[9], t2[9];
                for (int r = 0; r < 9; r++) {
                    t1[r] = marey_bench_median(run, &c1, 5);
                    t2[r] = marey_bench_median(run, &c2, 5);
                }
                double m1 = median9(t1, 9) / n * 1e9, m2 = median9(t2, 9) / n * 1e9;
                char name[96], extra[160];
                snprintf(name, sizeof name, "pool_crossover%s/4_influences/%u_vertices/2_threads_forced",
                         sorted ? "_sorted" : "", n);
                snprintf(extra, sizeof extra, "\"work\": %u, \"one_thread_ns_per_vertex\": %.4f, \"kernel\": \"%s\"",
                         n * C, m1, marey_simd_level_name(def_level));
                marey_bench_case(&rep, name, m2, "ns/vertex", m1, "one-thread", extra);
            }
        }
        /* the scalar reference, for the SIMD speed-up */
        if (C == 4 && max_n >= 100000) {
            for (int method = 0; method < 2; method++) {
                ctx c = {bench_job(100000, C, jnt, w8, MAREY_WEIGHTS_UNORM8, NJ, mats, dqs, io),
                         (marey_skinning_method)method, NULL, true};
                double ns = marey_bench_median(run, &c, 5) / 100000 * 1e9;
                char name[96];
                snprintf(name, sizeof name, "%s_scalar_reference/4_influences/100000_vertices/1_threads",
                         method ? "dqs" : "lbs");
                marey_bench_case(&rep, name, ns, "ns/vertex", 0, NULL, "\"kernel\": \"scalar\"");
            }
        }
    }
    char models[1024];
    if (marey_bench_shared_dir(argc, argv, "models", models, sizeof models)) {
        static const char *const names[] = {"CesiumMan", "Fox", "RiggedFigure"};
        for (size_t i = 0; i < sizeof names / sizeof names[0]; i++) model_cases(&rep, models, names[i], reps);
    } else {
        fprintf(stderr, "marey-bench skin: SKIP the model_lbs cases: no shared/models folder (give --shared DIR)\n");
    }
    marey_skin_pool_destroy(pool2);
    marey_skin_pool_destroy(pool2_forced);
    free(pos);
    free(nrm);
    free(op);
    free(on);
    free(jnt);
    free(w8);
    free(wf);
    free(sjnt);
    free(sw8);
    free(swf);
    free(order);
    marey_bench_end(&rep);
    return 0;
}
