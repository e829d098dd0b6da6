/* marey-bench NAME [--json]: the benchmarks. Never run by the tests. */
#include "bench.h"

#include <stdio.h>
#include <string.h>

typedef struct bench_entry {
    const char *name;
    int (*run)(int argc, char **argv);
} bench_entry;

static const bench_entry benches[] = {
#define MAREY_BENCH(n) {#n, marey_bench_##n},
#include "marey_bench_cases.inc"
#undef MAREY_BENCH
    {NULL, NULL}};

/* The options each benchmark reads (bench_NAME.c), for --help. */
static const struct {
    const char *name, *options;
} bench_options[] = {
    {"compress", "[--reps N] [--shared DIR]"},
    {"curve", "[--samples N]"},
    {"deform", "[--reps N]"},
    {"fk", "[--reps N]"},
    {"ik", "[--n N] [--seed S] [--shared DIR]"},
    {"image", "[--reps N] [--shared DIR]"},
    {"json", "[--reps N] [--shared DIR]"},
    {"implicit", "[--reps N]"},
    {"math", "[--n N] [--reps N]"},
    {"render", "[--frames N] [--reps N] [--shared DIR]"},
    {"sample", "[--reps N]"},
    {"skin", "[--max-vertices N] [--reps N] [--float-weights]"},
    {"weights", "[--reps N] [--threads N]"},
};

static void print_help(FILE *out)
{
    fprintf(out, "usage: marey-bench NAME [--json] [options]\n"
                 "       marey-bench all [--json]\n\n"
                 "Each benchmark prints its figures beside a baseline measured in the same run;\n"
                 "--json prints them as one JSON object. --reps N repeats each case N times (the\n"
                 "median is reported); --shared DIR is the reference data folder (else\n"
                 "$MAREY_SHARED, else ../shared, or one found beside the executable's folders):\n"
                 "a case without its file is skipped with a message.\n\n"
                 "benchmarks:\n");
    for (int i = 0; benches[i].name; i++) {
        const char *opts = "";
        for (size_t k = 0; k < sizeof bench_options / sizeof bench_options[0]; k++)
            if (!strcmp(bench_options[k].name, benches[i].name)) opts = bench_options[k].options;
        fprintf(out, "  %-10s [--json] %s\n", benches[i].name, opts);
    }
}

int main(int argc, char **argv)
{
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h")) {
        print_help(argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    if (!strcmp(argv[1], "all")) {
        int rc = 0;
        for (int i = 0; benches[i].name; i++) rc |= benches[i].run(argc - 1, argv + 1);
        return rc;
    }
    for (int i = 0; benches[i].name; i++)
        if (!strcmp(argv[1], benches[i].name)) return benches[i].run(argc - 1, argv + 1);
    fprintf(stderr, "marey-bench: unknown benchmark '%s'\n", argv[1]);
    return 2;
}
