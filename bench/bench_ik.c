/* marey-bench ik: the random-target IK benchmark on the arms in ../shared/robots (Panda,
 * UR5, iiwa14), 6D and position-only: success rate and median / mean / p99 solve time of
 * the default solver (damped least squares with random restarts), against the plain
 * lecture pseudo-inverse without restarts measured in the same run on the same targets
 * (its success rate is what restarts buy; the time ratio what they cost). One forward
 * kinematics evaluation is timed too, as the unit of work.
 *
 * Options: --n N (targets per robot and mode, default 10000), --seed S, --shared DIR
 * (else $MAREY_SHARED, else ../shared next to the source tree found from the executable).
 *
 * When CMake found KDL (Debian's liborocos-kdl-dev; MAREY_BENCH_HAVE_KDL, see ik_kdl.h),
 * the 6D protocol also runs against KDL's joint-limited Newton-Raphson solver
 * (ChainIkSolverPos_NR_JL over ChainIkSolverVel_pinv, 100 iterations, eps 1e-5: the setup
 * KDL users and the TRAC-IK paper use), on the same targets from the same seeds, one try
 * each, judged by the same thresholds; the cases ROBOT_6d_kdl_* report marey against KDL
 * (ratio = marey / KDL). KDL's chain is built from marey's URDF parse and its forward
 * kinematics is checked against marey's first: a mismatch fails the bench. */
#include "bench.h"

#include "marey/urdf.h"
#ifdef MAREY_BENCH_HAVE_KDL
#include "ik_kdl.h"
#endif

#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

typedef struct fk_ctx {
    const marey_ik_problem *p;
    double q[16];
} fk_ctx;

static void run_fk(void *v)
{
    fk_ctx *c = (fk_ctx *)v;
    marey_ik_frame f[16], e;
    for (int k = 0; k < 1000; k++) {
        c->q[0] += 1e-9;
        marey_ik_forward(c->p, c->q, f, &e);
    }
    marey_bench_sink += (float)e.t[0];
}

#ifdef MAREY_BENCH_HAVE_KDL
static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* Largest difference between two frames: translation (m) and rotation-matrix entries
 * (unitless, ~ radians for small angles), taken together. */
static double frame_difference(const marey_ik_frame *a, const marey_ik_frame *b)
{
    double d = 0;
    for (int i = 0; i < 9; i++) d = fmax(d, fabs(a->r[i] - b->r[i]));
    for (int i = 0; i < 3; i++) d = fmax(d, fabs(a->t[i] - b->t[i]));
    return d;
}

/* Both libraries evaluate the same products of the same doubles in a different order:
 * over a ~1 m chain of 7-9 frames the rounding is ~1e-15, so 1e-10 only fails on a
 * different robot (a wrong axis, origin or frame convention), never on rounding. */
#define KDL_FK_TOLERANCE 1e-10
#define KDL_FK_CHECKS 1000
/* The protocol's success thresholds (marey_ik_random_trials'). */
#define TRIAL_POSITION_TOL 1e-5
#define TRIAL_ORIENTATION_TOL 1e-4

/* The 6D protocol against KDL: the targets and seeds are drawn exactly as
 * marey_ik_random_trials draws them (per trial a goal configuration, then a seed, from
 * one splitmix64 stream), so both libraries solve the same problems. */
static int kdl_compare(marey_bench_report *rep, const char *const robot_names[4],
                       const marey_urdf *robot, const marey_ik_problem *p, uint32_t count,
                       uint64_t seed, const marey_ik_trials *ours)
{
    char msg[512];
    mareyb_kdl *k = mareyb_kdl_new(robot, robot_names[2], robot_names[3], p, 100, 1e-5, msg, sizeof msg);
    if (!k) {
        fprintf(stderr, "marey-bench ik: %s: KDL chain: %s\n", robot_names[0], msg);
        return 1;
    }
    uint32_t n = p->joint_count, E = p->effector_count;
    double *q = (double *)malloc(sizeof(double) * n * 3);
    marey_ik_frame *frames = (marey_ik_frame *)malloc(sizeof(marey_ik_frame) * (n + E));
    marey_ik_target *targets = (marey_ik_target *)calloc(E, sizeof *targets);
    double *times = (double *)malloc(sizeof(double) * count * 2);
    if (!q || !frames || !targets || !times) {
        fprintf(stderr, "marey-bench ik: out of memory\n");
        free(q), free(frames), free(targets), free(times);
        mareyb_kdl_free(k);
        return 1;
    }
    double *q_goal = q + n, *q_seed = q + 2 * n;
    int rc = 0;
    /* FK check before any timing: the same robot or nothing. */
    uint64_t rng = seed ^ 0x6b646c666b636865ull;
    double worst = 0;
    for (int t = 0; t < KDL_FK_CHECKS; t++) {
        marey_ik_random_configuration(p, &rng, q);
        marey_ik_forward(p, q, frames, frames + n);
        marey_ik_frame kf;
        mareyb_kdl_forward(k, q, &kf);
        worst = fmax(worst, frame_difference(&frames[n], &kf));
    }
    if (!(worst <= KDL_FK_TOLERANCE)) {
        fprintf(stderr,
                "marey-bench ik: %s: FAIL: KDL's forward kinematics differs from marey's by %.3g "
                "(tolerance %.0e) on random configurations: the KDL chain is not the same robot, "
                "KDL not timed\n",
                robot_names[0], worst, KDL_FK_TOLERANCE);
        rc = 1;
        goto done;
    }
    uint32_t succeeded = 0, converged = 0, outside = 0;
    double sum = 0;
    rng = seed ? seed : 1;
    for (uint32_t t = 0; t < count; t++) {
        marey_ik_random_configuration(p, &rng, q_goal);
        marey_ik_forward(p, q_goal, frames, frames + n);
        marey_ik_frame goal = frames[n];
        targets[0].type = MAREY_IK_TARGET_POSE;
        memcpy(targets[0].position, goal.t, sizeof targets[0].position);
        marey_ik_frame_rotation_quat(&goal, targets[0].rotation);
        marey_ik_random_configuration(p, &rng, q_seed);
        double us = 0;
        int kr = mareyb_kdl_solve(k, q_seed, &goal, q, &us);
        times[t] = us;
        sum += us;
        if (kr >= 0) converged++;
        double pe, oe;
        marey_ik_effector_error(p, q, 0, &targets[0], frames, &pe, &oe);
        bool inside = marey_ik_within_limits(p, q, 0.0);
        if (!inside) outside++;
        /* The successes' times apart: KDL's failures all run the full 100 iterations. */
        if (inside && pe < TRIAL_POSITION_TOL && oe < TRIAL_ORIENTATION_TOL)
            times[count + succeeded++] = us;
    }
    qsort(times, count, sizeof(double), cmp_double);
    double median = count % 2 ? times[count / 2] : 0.5 * (times[count / 2 - 1] + times[count / 2]);
    uint32_t i99 = (uint32_t)ceil(0.99 * count);
    double p99 = times[(i99 ? i99 : 1) - 1], mean = sum / count;
    double rate = (double)succeeded / count, success_median = 0;
    if (succeeded) {
        double *st = times + count;
        qsort(st, succeeded, sizeof(double), cmp_double);
        success_median = succeeded % 2 ? st[succeeded / 2] : 0.5 * (st[succeeded / 2 - 1] + st[succeeded / 2]);
    }
    char name[96], extra[768];
    snprintf(extra, sizeof extra,
             "\"robot\": \"%s\", \"targets\": \"6d\", \"count\": %u, "
             "\"success_rate\": %.5f, \"mean_us\": %.2f, \"median_us\": %.2f, \"p99_us\": %.2f, "
             "\"kdl_success_rate\": %.5f, \"kdl_succeeded\": %u, \"kdl_converged\": %u, "
             "\"kdl_outside_limits\": %u, \"kdl_mean_us\": %.2f, \"kdl_median_us\": %.2f, "
             "\"kdl_p99_us\": %.2f, \"kdl_max_us\": %.1f, \"kdl_success_median_us\": %.2f, \"mean_ratio\": %.4g, \"p99_ratio\": %.4g, "
             "\"success_ratio\": %.4g, \"kdl_fk_max_difference\": %.3g, "
             "\"kdl_solver\": \"ChainIkSolverPos_NR_JL + ChainIkSolverVel_pinv, 100 iterations, eps 1e-5, one try\"",
             robot_names[0], count, ours->success_rate, ours->mean_us, ours->median_us,
             ours->p99_us, rate, succeeded, converged, outside, mean, median, p99, times[count - 1], success_median,
             mean > 0 ? ours->mean_us / mean : 0, p99 > 0 ? ours->p99_us / p99 : 0,
             rate > 0 ? ours->success_rate / rate : 0, worst);
    snprintf(name, sizeof name, "%s_6d_kdl_median_solve", robot_names[0]);
    marey_bench_case(rep, name, ours->median_us, "us", median, "KDL NR_JL", extra);
    snprintf(extra, sizeof extra, "\"robot\": \"%s\", \"targets\": \"6d\", \"count\": %u", robot_names[0], count);
    snprintf(name, sizeof name, "%s_6d_kdl_success_rate", robot_names[0]);
    marey_bench_case(rep, name, ours->success_rate, "fraction", rate, "KDL NR_JL", extra);
done:
    free(q), free(frames), free(targets), free(times);
    mareyb_kdl_free(k);
    return rc;
}
#endif

int marey_bench_ik(int argc, char **argv)
{
    marey_bench_report rep;
    char dir[PATH_MAX];
    if (!marey_bench_shared_dir(argc, argv, "robots", dir, sizeof dir)) {
        fprintf(stderr, "marey-bench ik: SKIP: no shared/robots folder (use --shared DIR or MAREY_SHARED)\n");
        marey_bench_begin(&rep, "ik", argc, argv);
        marey_bench_end(&rep);
        return 0;
    }
    long count = marey_bench_arg_long(argc, argv, "--n", 10000);
    long seed = marey_bench_arg_long(argc, argv, "--seed", 2024);
    if (count <= 0) count = 10000;
    static const char *const robots[3][4] = {{"panda", "panda_arm.urdf", "panda_link0", "panda_link8"},
                                             {"ur5", "ur5.urdf", "base_link", "tool0"},
                                             {"iiwa14", "iiwa14.urdf", "base", "iiwa_link_ee"}};
#ifdef MAREY_BENCH_HAVE_KDL
    const char *kdl_state = "compared";
#else
    const char *kdl_state = "not found at build time";
    fprintf(stderr, "marey-bench ik: KDL not found at build time (liborocos-kdl-dev) or disabled "
                    "(MAREY_BENCH_KDL=OFF); the KDL comparison was skipped\n");
#endif
    marey_bench_begin(&rep, "ik", argc, argv);
    int rc = 0;
    for (int r = 0; r < 3; r++) {
        char path[PATH_MAX + 64];
        snprintf(path, sizeof path, "%s/%s", dir, robots[r][1]);
        marey_urdf *robot = NULL;
        marey_ik_problem p;
        marey_error err = {0};
        if (marey_urdf_load_file(path, NULL, &robot, &err) != MAREY_OK ||
            marey_urdf_ik_problem(robot, robots[r][2], robots[r][3], NULL, &p, &err) != MAREY_OK) {
            char msg[1024];
            fprintf(stderr, "marey-bench ik: %s\n", marey_error_format(&err, msg, sizeof msg));
            marey_urdf_free(robot);
            rc = 1;
            continue;
        }
        fk_ctx fc = {&p, {0}};
        double fk_ns = marey_bench_median(run_fk, &fc, 15) / 1000 * 1e9;
        for (int po = 0; po < 2; po++) {
            marey_ik_trials ours, plain;
            marey_ik_options o = {0};
            marey_ik_random_trials(&p, (uint32_t)count, (uint64_t)seed, po, &o, NULL, &ours, NULL);
            marey_ik_options b = {0};
            b.solver = MAREY_IK_SOLVER_PINV;
            b.restarts = -1;
            b.max_iterations = 100;
            marey_ik_random_trials(&p, (uint32_t)count, (uint64_t)seed, po, &b, NULL, &plain, NULL);
            char name[96], extra[512];
            snprintf(extra, sizeof extra,
                     "\"robot\": \"%s\", \"targets\": \"%s\", \"count\": %u, \"success_rate\": %.5f, "
                     "\"succeeded\": %u, \"mean_us\": %.2f, \"median_us\": %.2f, \"p99_us\": %.2f, "
                     "\"max_us\": %.1f, \"mean_iterations\": %.1f, \"mean_restarts\": %.2f, "
                     "\"baseline_success_rate\": %.5f, \"baseline_mean_us\": %.2f, \"fk_ns\": %.1f, "
                     "\"kdl\": \"%s\"",
                     robots[r][0], po ? "3d" : "6d", ours.count, ours.success_rate, ours.succeeded,
                     ours.mean_us, ours.median_us, ours.p99_us, ours.max_us, ours.mean_iterations,
                     ours.mean_restarts, plain.success_rate, plain.mean_us, fk_ns, kdl_state);
            snprintf(name, sizeof name, "%s_%s_median_solve", robots[r][0], po ? "3d" : "6d");
            marey_bench_case(&rep, name, ours.median_us, "us", plain.median_us,
                             "pinv without restarts", extra);
#ifdef MAREY_BENCH_HAVE_KDL
            if (!po && kdl_compare(&rep, robots[r], robot, &p, (uint32_t)count, (uint64_t)seed, &ours))
                rc = 1;
#endif
        }
        marey_ik_problem_reset(&p);
        marey_urdf_free(robot);
    }
    marey_bench_end(&rep);
    return rc;
}
