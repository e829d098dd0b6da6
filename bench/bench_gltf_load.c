/* marey-bench gltf_load BASELINE.glb FILE.glb... [--json] [--reps N]: glTF load time.
 *
 * Each file is read into memory once, then loaded from memory (marey_gltf_load_memory,
 * default options) N times: milliseconds per load, the median. The first file is the
 * baseline measured in the same run, typically the uncompressed original of the others
 * (a Draco or meshopt copy made by glTF-Transform, gltfpack or `marey convert`), so the
 * ratio is what the compression costs at load time. Reading the file is left out: it is
 * the same work for every loader and a compressed file is the cheaper one to read.
 * Also reported: the file's size and its vertices (all primitives), and the load speed in
 * vertices per microsecond. */
#include "bench.h"

#include "marey/gltf.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct load_ctx {
    const char *name;
    void *data;
    size_t size;
    bool failed;
} load_ctx;

static void run_load(void *p)
{
    load_ctx *c = p;
    marey_asset *a = NULL;
    if (marey_gltf_load_memory(c->data, c->size, NULL, c->name, NULL, &a, NULL) != MAREY_OK)
        c->failed = true;
    else
        marey_bench_sink += (float)a->mesh_count;
    marey_asset_free(a);
}

int marey_bench_gltf_load(int argc, char **argv)
{
    marey_bench_report r;
    marey_bench_begin(&r, "gltf_load", argc, argv);
    int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 15);
    const char *files[16];
    int nf = 0;
    for (int i = 1; i < argc && nf < 16; i++) {
        if (!strcmp(argv[i], "--reps")) {
            i++;
            continue;
        }
        if (argv[i][0] != '-') files[nf++] = argv[i];
    }
    if (nf < 1) {
        fprintf(stderr, "usage: marey-bench gltf_load BASELINE.glb [FILE.glb...] [--reps N]\n");
        marey_bench_end(&r);
        return 2;
    }
    double base_ms = 0;
    for (int k = 0; k < nf; k++) {
        load_ctx c = {files[k], NULL, 0, false};
        c.data = marey_bench_read_file(files[k], &c.size);
        if (!c.data) {
            fprintf(stderr, "marey-bench gltf_load: cannot read %s\n", files[k]);
            return 1;
        }
        marey_asset *a = NULL;
        marey_error e = {0};
        if (marey_gltf_load_memory(c.data, c.size, NULL, files[k], NULL, &a, &e) != MAREY_OK) {
            fprintf(stderr, "marey-bench gltf_load: %s: %s\n", files[k], e.message);
            free(c.data);
            return 1;
        }
        uint64_t vertices = 0;
        for (uint32_t m = 0; m < a->mesh_count; m++)
            for (uint32_t p = 0; p < a->meshes[m].primitive_count; p++)
                vertices += a->meshes[m].primitives[p].vertex_count;
        marey_asset_free(a);
        /* Untimed loads of every file first: glibc's malloc serves large blocks by mmap
         * (a page fault per page, every load) until a large block has been freed, which
         * raises its threshold; without this the first file timed, the baseline, alone
         * would pay for it (10 to 20 times slower). */
        if (k == 0)
            for (int w = 0; w < nf; w++) {
                load_ctx wc = {files[w], NULL, 0, false};
                wc.data = marey_bench_read_file(files[w], &wc.size);
                if (wc.data) run_load(&wc);
                free(wc.data);
            }
        double ms = marey_bench_median(run_load, &c, reps) * 1e3;
        if (c.failed) {
            fprintf(stderr, "marey-bench gltf_load: %s: a repeated load failed\n", files[k]);
            free(c.data);
            return 1;
        }
        if (k == 0) base_ms = ms;
        const char *slash = strrchr(files[k], '/');
        char extra[300];
        snprintf(extra, sizeof extra,
                 "\"file\": \"%s\", \"bytes\": %zu, \"vertices\": %llu, \"vertices_per_us\": %.4g",
                 slash ? slash + 1 : files[k], c.size, (unsigned long long)vertices,
                 (double)vertices / (ms * 1e3));
        char name[64];
        snprintf(name, sizeof name, k == 0 ? "load_baseline" : "load_%d", k);
        marey_bench_case(&r, name, ms, "ms", base_ms, "load of the first file", extra);
        free(c.data);
    }
    marey_bench_end(&r);
    return 0;
}
