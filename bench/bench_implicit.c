/* marey-bench implicit [--json] [--reps N]: implicit skinning (Vaillant et al. 2013) of a
 * 10k-vertex elbow (a tube of radius 0.5 and length 6, heat weights for two bones) bent to
 * 90° and 120°, in milliseconds per frame (median), with 1 and 2 threads.
 *
 * Baseline, same run, same mesh and pose: the DQS pass alone (the geometric skinning that
 * implicit skinning starts from, single-threaded scalar code inside marey_implicit), so
 * the ratio is what the field projection, relaxation and smoothing cost on top of it. Each
 * case also reports the set-up time (two HRBF fits) and the intersecting triangle pairs of
 * DQS and of the implicit result. Each case runs with the fields composed by union and
 * with the gradient-based blend at the elbow (default bulge), the latter also reporting
 * the mean distance of the inner fold's vertices to the joint axis for both. */
#include "bench.h"

#include "marey/implicit.h"
#include "marey/weights.h"

#include "../tests/deform/weights_fixtures.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct job {
    marey_implicit *ctx;
    marey_mat4 skin[2];
    float *out;
    bool geometric_only;
} job;

static void run_job(void *p)
{
    job *j = p;
    if (j->geometric_only) {
        marey_implicit_set_pose(j->ctx, j->skin);
        marey_implicit_skin_geometric(j->ctx, MAREY_IMPLICIT_BASE_DQS, j->out);
    } else {
        marey_implicit_deform(j->ctx, j->skin, j->out, NULL);
    }
    marey_bench_sink += j->out[0];
}

int marey_bench_implicit(int argc, char **argv)
{
    marey_bench_report rep;
    marey_bench_begin(&rep, "implicit", argc, argv);
    int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 9);
    uint32_t rings, segs;
    fixture_tube_resolution(10000, 6.0f, 0.5f, &rings, &segs);
    fixture_mesh m = fixture_cylinder(-3, 3, 0.5f, rings, segs);
    uint16_t *joints = malloc((size_t)m.vertex_count * 4 * sizeof *joints);
    float *weights = malloc((size_t)m.vertex_count * 4 * sizeof *weights);
    float *out = malloc((size_t)m.vertex_count * 3 * sizeof *out);
    if (!m.positions || !joints || !weights || !out) {
        fprintf(stderr, "out of memory\n");
        return 1;
    }
    marey_bone bones[2] = {{{-2.7f, 0, 0}, {0, 0, 0}, 0}, {{0, 0, 0}, {2.7f, 0, 0}, 1}};
    marey_weights_mesh wm = {m.vertex_count, m.positions, m.triangle_count, m.indices};
    marey_weights_options wo;
    memset(&wo, 0, sizeof wo);
    wo.method = MAREY_WEIGHTS_METHOD_HEAT;
    if (marey_weights_compute(&wm, bones, 2, &wo, joints, weights, NULL, NULL) != MAREY_OK) {
        fprintf(stderr, "weights failed\n");
        return 1;
    }
    marey_implicit_mesh im = {m.vertex_count, m.positions, NULL, m.triangle_count, m.indices,
                              4, joints, weights, 2};
    const float angles[2] = {90, 120};
    const int32_t parents[2] = {-1, 0};
    for (uint32_t run = 0; run < 4; run++) {
        uint32_t threads = 1 + (run & 1);
        bool blend = run >= 2;
        marey_implicit_options opt;
        memset(&opt, 0, sizeof opt);
        opt.thread_count = threads;
        if (blend) {
            opt.parents = parents;
            opt.joint_op = MAREY_IMPLICIT_OP_BLEND;
        }
        marey_implicit *ctx = NULL;
        double t0 = marey_bench_now();
        if (marey_implicit_create(&im, &opt, &ctx, NULL) != MAREY_OK) {
            fprintf(stderr, "implicit set-up failed\n");
            return 1;
        }
        double setup = marey_bench_now() - t0;
        for (int a = 0; a < 2; a++) {
            job j;
            memset(&j, 0, sizeof j);
            j.ctx = ctx;
            j.out = out;
            j.skin[0] = marey_mat4_identity();
            j.skin[1] = marey_mat4_from_quat(
                marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), marey_radians(angles[a])));
            j.geometric_only = true;
            double t_dqs = marey_bench_median(run_job, &j, reps);
            uint64_t n_dqs = 0, n_imp = 0;
            marey_implicit_count_self_intersections(out, m.vertex_count, m.indices, m.triangle_count,
                                                    NULL, &n_dqs, NULL);
            j.geometric_only = false;
            double t_imp = marey_bench_median(run_job, &j, reps);
            marey_implicit_report ir;
            marey_implicit_deform(ctx, j.skin, out, &ir);
            marey_implicit_count_self_intersections(out, m.vertex_count, m.indices, m.triangle_count,
                                                    NULL, &n_imp, NULL);
            /* inner fold: rest y > 0.35 R-units, |x| < 0.4; distance to the z axis */
            double fold = 0;
            uint32_t nf = 0;
            for (uint32_t v = 0; v < m.vertex_count; v++) {
                const float *r0 = m.positions + 3 * (size_t)v;
                if (r0[1] > 0.35f && fabsf(r0[0]) < 0.4f) fold += hypotf(out[3 * v], out[3 * v + 1]), nf++;
            }
            char extra[448], cname[96];
            snprintf(extra, sizeof extra,
                     "\"vertices\": %u, \"threads\": %u, \"bend_deg\": %.0f, \"compose\": \"%s\", "
                     "\"setup_ms\": %.4g, \"contact_vertices\": %u, \"intersecting_pairs_dqs\": %llu, "
                     "\"intersecting_pairs_implicit\": %llu, \"inner_fold_radius\": %.4g, \"fps\": %.4g",
                     m.vertex_count, threads, angles[a], blend ? "blend" : "union", 1e3 * setup,
                     ir.vertices_contact, (unsigned long long)n_dqs, (unsigned long long)n_imp,
                     nf ? fold / nf : 0.0, 1.0 / t_imp);
            snprintf(cname, sizeof cname, "implicit elbow 10k %.0fdeg %ut%s", angles[a], threads,
                     blend ? " blend" : "");
            marey_bench_case(&rep, cname, 1e3 * t_imp, "ms/frame", 1e3 * t_dqs, "dqs alone", extra);
        }
        marey_implicit_destroy(ctx);
    }
    free(joints);
    free(weights);
    free(out);
    fixture_mesh_free(&m);
    marey_bench_end(&rep);
    return 0;
}
