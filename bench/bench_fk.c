/* marey-bench fk [--json]: local-to-model in ns per joint, 64 and 1000 joints.
 *
 * A random tree in parents-first order (each joint's parent uniform among the joints
 * before it, so chains and fans both occur), random rotations and non-uniform scales.
 * Baseline measured in the same run: the plain generic chain, each local matrix built as
 * T · R · S with marey_mat4_mul and multiplied by the parent's with marey_mat4_mul; the
 * _vs_scalar cases give the dispatched (AVX-512 where the CPU has it, else AVX2) kernel
 * against the scalar reference kernel measured in the same run, and the ratio to
 * ozz-animation 0.16's figure on the machine this was tuned on; the extras also give the
 * AVX2 kernel measured in the same run. The model matrices go to a 64-byte aligned
 * buffer (one cache line a matrix, as a pose buffer meant for SIMD is allocated); the
 * AVX-512 kernel takes four 16-byte stores a joint instead of one when it is not. */
#include "bench.h"

#include "fk_internal.h"
#include "marey/kinematics.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct fk_ctx {
    marey_skeleton sk;
    marey_transform *local;
    marey_mat4 *model;
    int iters;
    int mode; /* 0 dispatched, 1 scalar reference, 2 generic chain */
} fk_ctx;

static float frand(float lo, float hi) { return lo + (hi - lo) * (float)rand() / (float)RAND_MAX; }

static void run_fk(void *p)
{
    fk_ctx *c = p;
    uint32_t n = c->sk.joint_count;
    for (int it = 0; it < c->iters; it++) {
        if (c->mode == 0) {
            marey_fk_local_to_model(&c->sk, c->local, NULL, 0, n, c->model);
        } else if (c->mode == 1) {
            mareyi_fk_local_to_model_scalar(c->sk.parents, c->local, NULL, 0, n, c->model);
        } else {
            for (uint32_t i = 0; i < n; i++) {
                const marey_transform *x = &c->local[i];
                marey_mat4 l = marey_mat4_mul(marey_mat4_translation(x->translation),
                                              marey_mat4_mul(marey_mat4_from_quat(x->rotation),
                                                             marey_mat4_scaling(x->scale)));
                int32_t pa = c->sk.parents[i];
                c->model[i] = pa >= 0 ? marey_mat4_mul(c->model[pa], l) : l;
            }
        }
        marey_bench_sink += c->model[n - 1].m[12];
    }
}

int marey_bench_fk(int argc, char **argv)
{
    marey_bench_report r;
    marey_bench_begin(&r, "fk", argc, argv);
    int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 21);
    const uint32_t sizes[2] = {64, 1000};
    srand(2);
    for (int s = 0; s < 2; s++) {
        uint32_t n = sizes[s];
        int32_t *parents = malloc(n * sizeof *parents);
        marey_transform *local = malloc(n * sizeof *local);
        marey_mat4 *model = aligned_alloc(64, n * sizeof *model);
        if (!parents || !local || !model) {
            fprintf(stderr, "marey-bench fk: out of memory\n");
            return 1;
        }
        for (uint32_t i = 0; i < n; i++) {
            parents[i] = i == 0 ? -1 : (int32_t)((uint32_t)rand() % i);
            marey_quat q = marey_quat_normalize(
                marey_quat_make(frand(-1, 1), frand(-1, 1), frand(-1, 1), frand(-1, 1)));
            marey_transform x = {{frand(-1, 1), frand(-1, 1), frand(-1, 1)}, q,
                                 {frand(0.9f, 1.1f), frand(0.9f, 1.1f), frand(0.9f, 1.1f)}};
            local[i] = x;
        }
        fk_ctx c = {{n, parents, NULL, local, NULL}, local, model, (int)(200000 / n), 0};
        double per = 1e9 / ((double)c.iters * n);
        c.mode = 2;
        double generic = marey_bench_median(run_fk, &c, reps) * per;
        c.mode = 1;
        double scalar = marey_bench_median(run_fk, &c, reps) * per;
        /* The AVX2 kernel: the dispatched call at the AVX2 level. */
        marey_simd_level level = marey_get_simd_level();
        double avx2 = 0.0;
        if (level >= MAREY_SIMD_AVX2) {
            c.mode = 0;
            marey_set_simd_level(MAREY_SIMD_AVX2);
            avx2 = marey_bench_median(run_fk, &c, reps) * per;
            marey_set_simd_level(level);
        }
        c.mode = 0;
        double fast = marey_bench_median(run_fk, &c, reps) * per;
        char name[64], extra[256];
        snprintf(name, sizeof name, "local_to_model_%u_joints", n);
        snprintf(extra, sizeof extra,
                 "\"kernel\": \"%s\", \"scalar_reference_ns_per_joint\": %.4g, "
                 "\"avx2_kernel_ns_per_joint\": %.4g, \"ozz_0_16_avx2_ns_per_joint\": 5.5",
                 marey_simd_level_name(level), scalar, avx2);
        marey_bench_case(&r, name, fast, "ns/joint", generic, "generic mat4 TRS chain", extra);
        snprintf(name, sizeof name, "local_to_model_%u_joints_vs_scalar", n);
        snprintf(extra, sizeof extra, "\"ozz_0_16_avx2_ns_per_joint\": 5.5, \"ratio_to_ozz\": %.3f", fast / 5.5);
        marey_bench_case(&r, name, fast, "ns/joint", scalar, "scalar reference kernel", extra);
        free(parents);
        free(local);
        free(model);
    }
    marey_bench_end(&r);
    return 0;
}
