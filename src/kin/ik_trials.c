/* The random-target IK benchmark (marey_ik_random_trials). */
#include "ik_internal.h"

#include <stdlib.h>
#include <time.h>

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The benchmark's success thresholds (the published protocol's). */
#define TRIAL_POSITION_TOL 1e-5
#define TRIAL_ORIENTATION_TOL 1e-4

/* Frees the trials' scratch (NULLs allowed), each block with its size. */
static void trials_free(const marey_allocator *al, void *ws, size_t ws_size, double *q, size_t q_bytes,
                        marey_ik_frame *frames, size_t frame_bytes, marey_ik_target *targets,
                        size_t target_bytes, double *sorted, double *times, size_t time_bytes)
{
    marey_free(al, ws, ws_size);
    marey_free(al, q, q_bytes);
    marey_free(al, frames, frame_bytes);
    marey_free(al, targets, target_bytes);
    marey_free(al, sorted, time_bytes);
    marey_free(al, times, time_bytes);
}

marey_result marey_ik_random_trials(const marey_ik_problem *p, uint32_t count, uint64_t seed,
                                    bool position_only, const marey_ik_options *options,
                                    double *times_us, marey_ik_trials *out, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (!out || count == 0)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out and a positive count are required");
    memset(out, 0, sizeof *out);
    marey_result r = marey_ik_problem_validate(p, error);
    if (r != MAREY_OK) return r;
    marey_ik_options o = options ? *options : (marey_ik_options){0};
    /* The solver's own tolerances sit a decade inside the success thresholds, so that a
     * converged solve is a success however the last step rounds. */
    if (o.tolerance_position <= 0) o.tolerance_position = 1e-6;
    if (o.tolerance_orientation <= 0) o.tolerance_orientation = 1e-5;
    size_t ws_size = marey_ik_workspace_size(p, &o);
    uint32_t n = p->joint_count, E = p->effector_count;
    /* Scratch from the problem's allocator (zero: the default), freed before returning. */
    const marey_allocator *al = &p->allocator;
    const size_t q_bytes = sizeof(double) * n * 2, frame_bytes = sizeof(marey_ik_frame) * (n + E);
    const size_t target_bytes = sizeof(marey_ik_target) * E, time_bytes = sizeof(double) * count;
    void *ws = marey_alloc(al, ws_size);
    double *q_goal = (double *)marey_alloc(al, q_bytes);
    marey_ik_frame *frames = (marey_ik_frame *)marey_alloc(al, frame_bytes);
    marey_ik_target *targets = (marey_ik_target *)marey_alloc(al, target_bytes);
    double *times = times_us ? times_us : (double *)marey_alloc(al, time_bytes);
    double *sorted = (double *)marey_alloc(al, time_bytes);
    if (targets) memset(targets, 0, target_bytes);
    if (!ws || !q_goal || !frames || !targets || !times || !sorted) {
        trials_free(al, ws, ws_size, q_goal, q_bytes, frames, frame_bytes, targets, target_bytes, sorted,
                    times_us ? NULL : times, time_bytes);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    double *q = q_goal + n;
    uint64_t rng = seed ? seed : 1;
    double sum_t = 0, sum_it = 0, sum_rs = 0;
    for (uint32_t t = 0; t < count; t++) {
        marey_ik_random_configuration(p, &rng, q_goal);
        marey_ik_forward(p, q_goal, frames, frames + n);
        marey_ik_frame *ef = &frames[n];
        targets[0].type = position_only ? MAREY_IK_TARGET_POSITION : MAREY_IK_TARGET_POSE;
        memcpy(targets[0].position, ef->t, sizeof targets[0].position);
        marey_ik_frame_rotation_quat(ef, targets[0].rotation);
        marey_ik_random_configuration(p, &rng, q);
        /* Each trial's restarts get their own stream, derived from the trial index, so
         * any single trial can be replayed. */
        o.random_seed = (seed ? seed : 1) * 0x9e3779b97f4a7c15ull + t + 1;
        marey_ik_report rep;
        double t0 = now_seconds();
        marey_result sr = marey_ik_solve(p, targets, &o, q, ws, ws_size, &rep, NULL);
        double dt = (now_seconds() - t0) * 1e6;
        times[t] = dt;
        sum_t += dt;
        sum_it += rep.iterations;
        sum_rs += rep.restarts;
        if (sr == MAREY_OK) out->converged++;
        else if (sr == MAREY_ERROR_UNREACHABLE) out->unreachable++;
        else out->not_converged++;
        double pe, oe;
        marey_ik_effector_error(p, q, 0, &targets[0], frames, &pe, &oe);
        bool inside = marey_ik_within_limits(p, q, 0.0);
        if (!inside) out->outside_limits++;
        if (inside && pe < TRIAL_POSITION_TOL && (position_only || oe < TRIAL_ORIENTATION_TOL))
            out->succeeded++;
    }
    memcpy(sorted, times, sizeof(double) * count);
    qsort(sorted, count, sizeof(double), cmp_double);
    out->count = count;
    out->success_rate = (double)out->succeeded / count;
    out->mean_us = sum_t / count;
    out->median_us = count % 2 ? sorted[count / 2] : 0.5 * (sorted[count / 2 - 1] + sorted[count / 2]);
    uint32_t i99 = (uint32_t)ceil(0.99 * count);
    out->p99_us = sorted[(i99 ? i99 : 1) - 1];
    out->max_us = sorted[count - 1];
    out->mean_iterations = sum_it / count;
    out->mean_restarts = sum_rs / count;
    trials_free(al, ws, ws_size, q_goal, q_bytes, frames, frame_bytes, targets, target_bytes, sorted,
                times_us ? NULL : times, time_bytes);
    return MAREY_OK;
}
