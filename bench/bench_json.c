/* marey-bench json [--json] [--shared DIR] [--reps N]: JSON parse speed.
 *
 * The largest glTF JSON texts in ../shared/models (--shared DIR, else $MAREY_SHARED,
 * else found by walking up from the executable): InterpolationTest.gltf (a .gltf whose
 * buffers are long base64 data: URIs) and the JSON chunk of CesiumMan.glb (structure:
 * nodes, accessors, animation samplers), parsed by src/io/json.h into a tree and freed,
 * in MB/s of text. Baseline measured in the same run: a memcpy of the same bytes, the
 * least reading them costs. Each timed run repeats the parse enough times to last about
 * a millisecond, so the clock's resolution does not matter. */
#include "bench.h"

#include "json.h"

#include <limits.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct json_ctx {
    const char *text;
    size_t size;
    char *copy;
    int inner;
    bool failed;
} json_ctx;

static void run_parse(void *p)
{
    json_ctx *c = p;
    for (int k = 0; k < c->inner; k++) {
        mareyi_json *root = NULL;
        if (mareyi_json_parse(c->text, c->size, NULL, &root, NULL) != MAREY_OK) c->failed = true;
        marey_bench_sink += (float)mareyi_json_size(root);
        mareyi_json_free(root);
    }
}

static void run_copy(void *p)
{
    json_ctx *c = p;
    for (int k = 0; k < c->inner; k++) {
        memcpy(c->copy, c->text, c->size);
        marey_bench_sink += (float)c->copy[(size_t)k % c->size];
    }
}

/* The file's JSON: the whole .gltf, or a GLB's first chunk. NULL when unreadable or empty. */
static char *read_json(const char *path, size_t *size)
{
    size_t n;
    char *buf = marey_bench_read_file(path, &n);
    if (!buf) return NULL;
    if (n >= 20 && memcmp(buf, "glTF", 4) == 0) {
        uint32_t len;
        memcpy(&len, buf + 12, 4);
        if (len > n - 20) {
            free(buf);
            return NULL;
        }
        memmove(buf, buf + 20, len);
        n = len;
    }
    *size = n;
    return buf;
}

int marey_bench_json(int argc, char **argv)
{
    marey_bench_report r;
    marey_bench_begin(&r, "json", argc, argv);
    int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 15);
    char dir[PATH_MAX / 2];
    if (!marey_bench_shared_dir_or_skip(&r, argc, argv, "models", dir, sizeof dir)) return 0;
    static const struct {
        const char *file, *name;
    } inputs[2] = {{"InterpolationTest/InterpolationTest.gltf", "parse_interpolationtest_gltf"},
                   {"CesiumMan/CesiumMan.glb", "parse_cesiumman_glb_json"}};
    int rc = 0;
    for (int i = 0; i < 2; i++) {
        char path[PATH_MAX];
        snprintf(path, sizeof path, "%s/%s", dir, inputs[i].file);
        json_ctx c = {0};
        char *text = read_json(path, &c.size);
        if (!text) {
            fprintf(stderr, "marey-bench json: SKIP %s: cannot read %s\n", inputs[i].name, path);
            continue;
        }
        c.text = text;
        c.copy = malloc(c.size);
        if (!c.copy) {
            free(text);
            return 1;
        }
        /* About 1 ms of parsing per timed run. */
        c.inner = 1;
        double once = marey_bench_median(run_parse, &c, 3);
        c.inner = once > 0 ? (int)(1e-3 / once) + 1 : 1000;
        double t_parse = marey_bench_median(run_parse, &c, reps);
        double t_copy = marey_bench_median(run_copy, &c, reps);
        if (c.failed) {
            fprintf(stderr, "marey-bench json: %s does not parse\n", path);
            rc = 1;
        } else {
            double mb = (double)c.size * c.inner / 1e6;
            char extra[64];
            snprintf(extra, sizeof extra, "\"bytes\": %zu", c.size);
            marey_bench_case(&r, inputs[i].name, mb / t_parse, "MB/s", mb / t_copy, "memcpy", extra);
        }
        free(c.copy);
        free(text);
    }
    marey_bench_end(&r);
    return rc;
}
