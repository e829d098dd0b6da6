/* marey-bench deform [--json] [--reps N]: million vertices per second (and ns per vertex)
 * of each deformer on 100k and 1M vertices, 1 and 2 threads, positions only, plus a few
 * cases with normals. The baseline is a memory copy of the same bytes (12 read + 12
 * written per vertex) measured in the same run, in the same unit: a ratio of 1 means the
 * kernel runs at copy speed. Threads: marey_deform_apply_threaded splits the vertices into
 * contiguous ranges, one per thread. The points are an ordered grid filling the lattice
 * (as mesh vertices come, neighbours close in memory). */
#include "bench.h"

#include "marey/deform.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct job {
    const marey_deformer *d;
    marey_deform_vertices v;
    int threads;
} job;

static void run_job(void *p)
{
    job *j = p;
    marey_deform_apply_threaded(j->d, 1, &j->v, j->threads, NULL);
    marey_bench_sink += j->v.positions_out[0];
}

static void fill_grid(float *p, size_t n)
{
    size_t side = 1;
    while (side * side * side < n) side++;
    uint64_t r = 12345;
    for (size_t i = 0; i < n; i++) {
        size_t x = i % side, y = (i / side) % side, z = i / (side * side);
        float c[3] = {(float)x, (float)y, (float)z};
        for (int k = 0; k < 3; k++) {
            r = r * 6364136223846793005ull + 1442695040888963407ull;
            float jitter = (float)((r >> 40) & 0xFFFF) / 65536.0f - 0.5f;
            /* into [-0.95, 0.95]: inside the lattice, across the deformer regions */
            p[3 * i + k] = -0.95f + 1.9f * (c[k] + 0.5f + 0.5f * jitter) / (float)side;
        }
    }
}

int marey_bench_deform(int argc, char **argv)
{
    marey_bench_report rep;
    marey_bench_begin(&rep, "deform", argc, argv);
    int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 9);

    /* Lattices around [-1, 1]³ with every interior point moved a little. */
    static marey_vec3 c4[4 * 4 * 4], c6[6 * 6 * 6], c5[5 * 5 * 5], c3[27];
    marey_lattice l4, l6, l5, l3;
    memset(&l3, 0, sizeof l3);
    memset(&l4, 0, sizeof l4);
    memset(&l6, 0, sizeof l6);
    memset(&l5, 0, sizeof l5);
    l5.basis = MAREY_LATTICE_BSPLINE;
    uint32_t d3[3] = {3, 3, 3}, d5[3] = {5, 5, 5}, d4[3] = {4, 4, 4}, d2[3] = {2, 2, 2};
    marey_vec3 lo = {-1, -1, -1}, hi = {1, 1, 1};
    marey_lattice_init_box(&l4, lo, hi, d3, c4, 64, NULL);
    marey_lattice_init_box(&l6, lo, hi, d5, c6, 216, NULL);
    marey_lattice_init_box(&l5, lo, hi, d4, c5, 125, NULL);
    marey_lattice_init_box(&l3, lo, hi, d2, c3, 27, NULL);
    c3[13].x += 0.2f;
    for (int i = 0; i < 64; i++) c4[i].x += 0.05f * (float)((i * 7) % 5 - 2);
    for (int i = 0; i < 216; i++) c6[i].y += 0.03f * (float)((i * 5) % 7 - 3);
    for (int i = 0; i < 125; i++) c5[i].z += 0.04f * (float)((i * 3) % 5 - 2);

    enum { NCASES = 9 };
    marey_deformer ds[NCASES];
    const char *names[NCASES] = {"twist", "vortex", "bend", "taper", "squash",
                                 "lattice 3x3x3 cells bernstein cubic (4^3 points)",
                                 "lattice 5x5x5 cells bernstein quintic (6^3 points)",
                                 "lattice 5x5x5 points bspline cubic",
                                 "lattice 3x3x3 points bernstein quadratic"};
    ds[0] = marey_deformer_default(MAREY_DEFORMER_TWIST);
    ds[0].z0 = -1, ds[0].z1 = 1, ds[0].amount = 1.5f;
    ds[1] = marey_deformer_default(MAREY_DEFORMER_VORTEX);
    ds[1].z0 = -1, ds[1].z1 = 1, ds[1].amount = 2.0f, ds[1].radius = 0.7f;
    ds[2] = marey_deformer_default(MAREY_DEFORMER_BEND);
    ds[2].z0 = -0.5f, ds[2].z1 = 0.5f, ds[2].amount = 1.0f;
    ds[3] = marey_deformer_default(MAREY_DEFORMER_TAPER);
    ds[3].z0 = -1, ds[3].z1 = 1, ds[3].amount = 0.3f;
    ds[4] = marey_deformer_default(MAREY_DEFORMER_SQUASH);
    ds[4].amount = 1.6f;
    for (int i = 5; i < 9; i++) ds[i] = marey_deformer_default(MAREY_DEFORMER_FFD);
    ds[5].lattice = &l4;
    ds[6].lattice = &l6;
    ds[7].lattice = &l5;
    ds[8].lattice = &l3;

    size_t sizes[2] = {100000, 1000000};
    size_t maxn = sizes[1];
    float *in = malloc(maxn * 12), *out = malloc(maxn * 12), *nin = malloc(maxn * 12), *nout = malloc(maxn * 12);
    if (!in || !out || !nin || !nout) {
        fprintf(stderr, "out of memory\n");
        return 1;
    }
    fill_grid(in, maxn);
    for (size_t i = 0; i < maxn; i++) nin[3 * i] = 0, nin[3 * i + 1] = 0.6f, nin[3 * i + 2] = 0.8f;

    for (int si = 0; si < 2; si++) {
        size_t n = sizes[si];
        /* copy of the same bytes, as vertices per second */
        double copy_mvps = marey_bench_copy_bandwidth(n * 24) / 24.0 / 1e6;
        for (int c = 0; c < NCASES; c++) {
            for (int threads = 1; threads <= 2; threads++) {
                job j = {&ds[c], {n, in, 0, out, 0, NULL, 0, NULL, 0}, threads};
                double t = marey_bench_median(run_job, &j, reps);
                double mvps = (double)n / t / 1e6;
                char extra[256], cname[160];
                int len = snprintf(extra, sizeof extra, "\"vertices\": %zu, \"threads\": %d, \"ns_per_vertex\": %.4g, \"simd\": %s",
                                   n, threads, 1e9 * t / (double)n, marey_get_simd_level() >= MAREY_SIMD_AVX2 ? "true" : "false");
                if (si == 0 && threads == 1) {
                    /* the scalar reference, same run */
                    marey_simd_level level = marey_get_simd_level();
                    marey_set_simd_level(MAREY_SIMD_SCALAR);
                    double ts = marey_bench_median(run_job, &j, reps < 5 ? reps : 5);
                    marey_set_simd_level(level);
                    snprintf(extra + len, sizeof extra - (size_t)len, ", \"scalar_mvps\": %.4g, \"simd_speedup\": %.3g",
                             (double)n / ts / 1e6, ts / t);
                }
                snprintf(cname, sizeof cname, "%s %zuk %dt", names[c], n / 1000, threads);
                marey_bench_case(&rep, cname, mvps, "Mvert/s", copy_mvps, "memcpy", extra);
            }
        }
        if (si == 0) {
            /* with normals (36 bytes per vertex more traffic and the Jacobian) */
            double copy_n = marey_bench_copy_bandwidth(n * 48) / 48.0 / 1e6;
            int withn[3] = {0, 2, 5};
            for (int k = 0; k < 3; k++) {
                job j = {&ds[withn[k]], {n, in, 0, out, 0, nin, 0, nout, 0}, 2};
                double t = marey_bench_median(run_job, &j, reps);
                char extra[160], cname[160];
                snprintf(extra, sizeof extra, "\"vertices\": %zu, \"threads\": 2, \"ns_per_vertex\": %.4g, \"normals\": true", n,
                         1e9 * t / (double)n);
                snprintf(cname, sizeof cname, "%s +normals %zuk 2t", names[withn[k]], n / 1000);
                marey_bench_case(&rep, cname, (double)n / t / 1e6, "Mvert/s", copy_n, "memcpy", extra);
            }
        }
    }
    marey_bench_end(&rep);
    free(in);
    free(out);
    free(nin);
    free(nout);
    return 0;
}
