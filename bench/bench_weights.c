/* marey-bench weights [--json] [--reps N] [--threads T]: bone heat weights (Baran & Popović
 * 2007) on a closed cylinder of 20k and 100k vertices (length 10, radius 0.5, near-square
 * quads) with a chain of 3 and 20 bones along its axis, in seconds per mesh (median).
 *
 * Baseline, same run, same mesh: the Euclidean weights (distance to every bone, falloff,
 * k largest, normalise), the cheapest complete method, so the ratio is what the heat
 * solve costs on top of a pass over the vertices. Each case also reports the time split
 * (visibility rays, assembly + CHOLMOD factorisation, solves) and, for 3 bones, the ratio
 * to Blender 3.4's bone heat on the same machine class (0.83 s at 20k, 6.95 s at 100k). The
 * geodesic weights are timed once per mesh too.
 *
 * Heat is solved by CHOLMOD (marey_heat_cholmod_solve, as `marey rig` does). At 20k
 * vertices a second case times marey-core's built-in solver (IC(0)-preconditioned CG)
 * against it on the same mesh and bones, with the largest weight difference between the
 * two and the CG iteration count. */
#include "bench.h"

#include "marey/heat.h"
#include "marey/weights.h"

#include "../tests/deform/weights_fixtures.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct job {
    marey_weights_mesh mesh;
    marey_bone *bones;
    uint32_t bone_count;
    marey_weights_options opt;
    uint16_t *joints;
    float *weights;
    marey_weights_report rep;
    marey_result result;
} job;

static void run_job(void *p)
{
    job *j = p;
    j->result = marey_weights_compute(&j->mesh, j->bones, j->bone_count, &j->opt, j->joints,
                                      j->weights, &j->rep, NULL);
    marey_bench_sink += j->weights[0];
}

/* The built-in CG solver against CHOLMOD (whose weights j->weights holds, and whose time
 * is t_cholmod) on the same mesh and bones: time, iterations, the largest |Δw| per joint. */
static bool bench_cg_case(marey_bench_report *rep, job *j, const fixture_mesh *m, int reps,
                          double t_cholmod, uint32_t nb)
{
    size_t n = (size_t)m->vertex_count * 4;
    uint16_t *jh = malloc(n * sizeof *jh);
    float *wh = malloc(n * sizeof *wh);
    if (!jh || !wh) {
        fprintf(stderr, "out of memory\n");
        return false;
    }
    memcpy(jh, j->joints, n * sizeof *jh);
    memcpy(wh, j->weights, n * sizeof *wh);
    j->opt.heat_solver = NULL;
    double t_cg = marey_bench_median(run_job, j, reps);
    if (j->result != MAREY_OK) {
        fprintf(stderr, "heat weights (CG) failed: %s\n", marey_result_string(j->result));
        return false;
    }
    /* Joint by joint: the slots of a vertex may order two near-equal weights differently. */
    double worst = 0;
    for (uint32_t v = 0; v < m->vertex_count; v++)
        for (uint32_t a = 0; a < 4; a++) {
            for (int side = 0; side < 2; side++) {
                uint16_t joint = side ? jh[(size_t)v * 4 + a] : j->joints[(size_t)v * 4 + a];
                double wc = 0, wx = 0;
                for (uint32_t b = 0; b < 4; b++) {
                    if (j->joints[(size_t)v * 4 + b] == joint) wc += j->weights[(size_t)v * 4 + b];
                    if (jh[(size_t)v * 4 + b] == joint) wx += wh[(size_t)v * 4 + b];
                }
                worst = fmax(worst, fabs(wc - wx));
            }
        }
    char extra[256], cname[96];
    snprintf(extra, sizeof extra,
             "\"vertices\": %u, \"bones\": %u, \"cg_iterations\": %u, \"cg_residual\": %.3g, "
             "\"solve_s\": %.4g, \"max_weight_difference\": %.3g",
             m->vertex_count, nb, j->rep.solver_iterations, j->rep.solver_residual,
             j->rep.seconds_solve, worst);
    snprintf(cname, sizeof cname, "heat CG %uk vertices %u bones", (m->vertex_count + 500) / 1000, nb);
    marey_bench_case(rep, cname, t_cg, "s", t_cholmod, "heat with CHOLMOD", extra);
    free(jh);
    free(wh);
    return true;
}

int marey_bench_weights(int argc, char **argv)
{
    marey_bench_report rep;
    marey_bench_begin(&rep, "weights", argc, argv);
    int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 5);
    int threads = (int)marey_bench_arg_long(argc, argv, "--threads", 2);
    const uint32_t sizes[2] = {20000, 100000};
    const uint32_t bone_counts[2] = {3, 20};
    const double blender_s[2] = {0.83, 6.95};
    const float length = 10, radius = 0.5f;
    for (int si = 0; si < 2; si++) {
        uint32_t rings, segs;
        fixture_tube_resolution(sizes[si], length, radius, &rings, &segs);
        fixture_mesh m = fixture_cylinder(-length / 2, length / 2, radius, rings, segs);
        if (!m.positions) {
            fprintf(stderr, "out of memory\n");
            return 1;
        }
        uint16_t *joints = malloc((size_t)m.vertex_count * 4 * sizeof *joints);
        float *weights = malloc((size_t)m.vertex_count * 4 * sizeof *weights);
        if (!joints || !weights) {
            fprintf(stderr, "out of memory\n");
            return 1;
        }
        for (int bi = 0; bi < 2; bi++) {
            uint32_t nb = bone_counts[bi];
            marey_bone bones[20];
            /* The chain stops a little inside the caps, as a real rig's bones do. */
            float x0 = -length / 2 + radius, x1 = length / 2 - radius;
            for (uint32_t b = 0; b < nb; b++) {
                bones[b].head = marey_vec3_make(x0 + (x1 - x0) * (float)b / (float)nb, 0, 0);
                bones[b].tail = marey_vec3_make(x0 + (x1 - x0) * (float)(b + 1) / (float)nb, 0, 0);
                bones[b].joint = b;
            }
            job j;
            memset(&j, 0, sizeof j);
            j.mesh = (marey_weights_mesh){m.vertex_count, m.positions, m.triangle_count, m.indices};
            j.bones = bones;
            j.bone_count = nb;
            j.joints = joints;
            j.weights = weights;
            j.opt.thread_count = (uint32_t)threads;
            j.opt.method = MAREY_WEIGHTS_METHOD_EUCLIDEAN;
            double t_euclid = marey_bench_median(run_job, &j, reps);
            j.opt.method = MAREY_WEIGHTS_METHOD_GEODESIC;
            double t_geo = marey_bench_median(run_job, &j, reps < 3 ? reps : 3);
            j.opt.method = MAREY_WEIGHTS_METHOD_HEAT;
            j.opt.heat_solver = marey_heat_cholmod_solve;
            double t_heat = marey_bench_median(run_job, &j, reps);
            if (j.result != MAREY_OK) {
                fprintf(stderr, "heat weights failed: %s\n", marey_result_string(j.result));
                return 1;
            }
            char extra[512], cname[96];
            int len = snprintf(extra, sizeof extra,
                               "\"vertices\": %u, \"triangles\": %u, \"bones\": %u, \"threads\": %d, "
                               "\"visibility_s\": %.4g, \"factor_s\": %.4g, \"solve_s\": %.4g, "
                               "\"geodesic_s\": %.4g, \"invisible_vertices\": %u",
                               m.vertex_count, m.triangle_count, nb, threads, j.rep.seconds_visibility,
                               j.rep.seconds_factor, j.rep.seconds_solve, t_geo, j.rep.vertices_invisible);
            if (nb == 3)
                snprintf(extra + len, sizeof extra - (size_t)len,
                         ", \"blender_3_4_s\": %.3g, \"speedup_vs_blender\": %.3g", blender_s[si],
                         blender_s[si] / t_heat);
            snprintf(cname, sizeof cname, "heat %uk vertices %u bones", sizes[si] / 1000, nb);
            marey_bench_case(&rep, cname, t_heat, "s", t_euclid, "euclid weights", extra);
            if (si == 0 && !bench_cg_case(&rep, &j, &m, reps, t_heat, nb)) return 1;
        }
        free(joints);
        free(weights);
        fixture_mesh_free(&m);
    }
    marey_bench_end(&rep);
    return 0;
}
