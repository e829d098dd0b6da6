/* marey-bench: shared helpers. Each bench/bench_NAME.c defines
 *     int marey_bench_NAME(int argc, char **argv);
 * and is listed automatically (`marey-bench NAME [--json]`).
 *
 * Every case is reported with a baseline measured in the same run (a memory copy of the
 * same bytes, or a scalar reference), because the machines are shared and noisy: the
 * ratio is the number to compare across machines, and every value is the median of
 * several repetitions. */
#ifndef MAREY_BENCH_H
#define MAREY_BENCH_H

#include <stdbool.h>
#include <stddef.h>

#define MAREY_BENCH(name) int marey_bench_##name(int argc, char **argv);
#include "marey_bench_cases.inc"
#undef MAREY_BENCH

double marey_bench_now(void); /* monotonic seconds */

/* Runs fn(ctx) `reps` times and returns the median wall time of one run in seconds. */
double marey_bench_median(void (*fn)(void *ctx), void *ctx, int reps);

/* Bytes per second of a memcpy of `bytes` bytes (median of several runs): the
 * STREAM-style copy that bandwidth-bound kernels are compared with. Counts read plus
 * written bytes, as STREAM does. */
double marey_bench_copy_bandwidth(size_t bytes);

/* A report: collects cases and prints them as text or as the JSON shape
 *   {"bench": NAME, "cases": [{"case", "value", "unit", "baseline", "ratio", ...}]}. */
typedef struct marey_bench_report {
    const char *name;
    bool json;
    int count;
    bool first_printed;
} marey_bench_report;

void marey_bench_begin(marey_bench_report *r, const char *name, int argc, char **argv);
/* ratio = value / baseline. `extra` is NULL or extra JSON members without braces,
 * e.g. "\"threads\": 2, \"roofline_fraction\": 0.81". */
void marey_bench_case(marey_bench_report *r, const char *case_name, double value,
                      const char *unit, double baseline, const char *baseline_name,
                      const char *extra);
void marey_bench_end(marey_bench_report *r);

/* Value of "--flag N" in argv, or def. */
long marey_bench_arg_long(int argc, char **argv, const char *flag, long def);
bool marey_bench_has_flag(int argc, char **argv, const char *flag);

/* The folder `sub` (e.g. "models", "mocap", "robots") of the reference data, into out:
 * DIR/sub for --shared DIR, else $MAREY_SHARED/sub, else the first ../shared/sub found
 * beside the executable's folder or one of the five above it (a build folder inside a
 * clone finds the clone's sibling). False when that folder does not exist or out is too
 * small: the caller skips its cases with a message. */
bool marey_bench_shared_dir(int argc, char **argv, const char *sub, char *out, size_t size);
/* marey_bench_shared_dir for report r's cases; without the folder it says so on stderr
 * ("marey-bench NAME: SKIP: no shared/SUB folder ..."), ends the report and returns false:
 * the bench then returns 0. */
bool marey_bench_shared_dir_or_skip(marey_bench_report *r, int argc, char **argv, const char *sub,
                                    char *out, size_t size);

/* The whole file at path in a malloc'd buffer (the caller frees it), its size in *size;
 * NULL when it cannot be read or is empty. */
void *marey_bench_read_file(const char *path, size_t *size);

/* A sink the compiler cannot see through, so measured work is not optimised away. */
extern volatile float marey_bench_sink;

#endif
