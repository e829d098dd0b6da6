#include "bench.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

volatile float marey_bench_sink;

double marey_bench_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double marey_bench_median(void (*fn)(void *ctx), void *ctx, int reps)
{
    if (reps < 1) reps = 1;
    if (reps > 101) reps = 101;
    double t[101];
    fn(ctx); /* warm caches and page in buffers */
    for (int i = 0; i < reps; i++) {
        double t0 = marey_bench_now();
        fn(ctx);
        t[i] = marey_bench_now() - t0;
    }
    qsort(t, (size_t)reps, sizeof t[0], cmp_double);
    return t[reps / 2];
}

typedef struct copy_ctx {
    void *dst;
    const void *src;
    size_t bytes;
} copy_ctx;

static void run_copy(void *p)
{
    copy_ctx *c = p;
    memcpy(c->dst, c->src, c->bytes);
    marey_bench_sink += ((volatile unsigned char *)c->dst)[c->bytes / 2];
}

double marey_bench_copy_bandwidth(size_t bytes)
{
    if (bytes < 4096) bytes = 4096;
    void *a = malloc(bytes), *b = malloc(bytes);
    if (!a || !b) {
        free(a);
        free(b);
        return 0;
    }
    memset(a, 1, bytes);
    memset(b, 2, bytes);
    copy_ctx c = {b, a, bytes};
    double t = marey_bench_median(run_copy, &c, 15);
    free(a);
    free(b);
    return t > 0 ? 2.0 * (double)bytes / t : 0;
}

void marey_bench_begin(marey_bench_report *r, const char *name, int argc, char **argv)
{
    memset(r, 0, sizeof *r);
    r->name = name;
    r->json = marey_bench_has_flag(argc, argv, "--json");
    if (r->json)
        printf("{\"bench\": \"%s\", \"cases\": [", name);
    else
        printf("marey-bench %s (medians; ratio = value / baseline measured in the same run)\n",
               name);
    fflush(stdout);
}

void marey_bench_case(marey_bench_report *r, const char *case_name, double value,
                      const char *unit, double baseline, const char *baseline_name,
                      const char *extra)
{
    double ratio = baseline != 0 ? value / baseline : 0;
    if (r->json) {
        printf("%s\n  {\"case\": \"%s\", \"value\": %.6g, \"unit\": \"%s\", \"baseline\": %.6g, "
               "\"baseline_name\": \"%s\", \"ratio\": %.6g%s%s}",
               r->count ? "," : "", case_name, value, unit, baseline,
               baseline_name ? baseline_name : "", ratio, extra ? ", " : "", extra ? extra : "");
    } else {
        printf("  %-44s %12.4g %-8s baseline %-10.4g (%s)  ratio %.3f%s%s\n", case_name, value,
               unit, baseline, baseline_name ? baseline_name : "", ratio, extra ? "  " : "",
               extra ? extra : "");
    }
    fflush(stdout);
    r->count++;
}

void marey_bench_end(marey_bench_report *r)
{
    if (r->json) printf("\n]}\n");
    fflush(stdout);
}

long marey_bench_arg_long(int argc, char **argv, const char *flag, long def)
{
    for (int i = 0; i + 1 < argc; i++)
        if (!strcmp(argv[i], flag)) return strtol(argv[i + 1], NULL, 10);
    return def;
}

bool marey_bench_has_flag(int argc, char **argv, const char *flag)
{
    for (int i = 0; i < argc; i++)
        if (!strcmp(argv[i], flag)) return true;
    return false;
}

static bool is_dir(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISDIR(st.st_mode);
}

bool marey_bench_shared_dir(int argc, char **argv, const char *sub, char *out, size_t size)
{
    const char *flag = NULL;
    for (int i = 0; i + 1 < argc; i++)
        if (!strcmp(argv[i], "--shared")) flag = argv[i + 1];
    const char *env = getenv("MAREY_SHARED");
    const char *given = flag ? flag : (env && env[0] ? env : NULL);
    if (given) {
        int n = snprintf(out, size, "%s/%s", given, sub);
        return n > 0 && (size_t)n < size && is_dir(out);
    }
    char exe[4096];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0) return false;
    exe[n] = 0;
    for (int up = 0; up < 6; up++) {
        char *slash = strrchr(exe, '/');
        if (!slash) break;
        *slash = 0;
        int k = snprintf(out, size, "%s/../shared/%s", exe, sub);
        if (k > 0 && (size_t)k < size && is_dir(out)) return true;
    }
    return false;
}

bool marey_bench_shared_dir_or_skip(marey_bench_report *r, int argc, char **argv, const char *sub,
                                    char *out, size_t size)
{
    if (marey_bench_shared_dir(argc, argv, sub, out, size)) return true;
    fprintf(stderr, "marey-bench %s: SKIP: no shared/%s folder (use --shared DIR or MAREY_SHARED)\n",
            r->name, sub);
    marey_bench_end(r);
    return false;
}

void *marey_bench_read_file(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    bool ok = fseek(f, 0, SEEK_END) == 0;
    long n = ok ? ftell(f) : -1;
    ok = n > 0 && fseek(f, 0, SEEK_SET) == 0;
    void *data = ok ? malloc((size_t)n) : NULL;
    ok = data && fread(data, 1, (size_t)n, f) == (size_t)n;
    fclose(f);
    if (!ok) {
        free(data);
        return NULL;
    }
    *size = (size_t)n;
    return data;
}
