/* marey-bench image [--json] [--shared DIR] [--reps N]: texture decode time.
 *
 * The base-colour textures of the Khronos CesiumMan (a 1024 × 1024 JPEG) and Fox (a
 * 1024 × 1024 PNG) in ../shared/models (--shared DIR, else $MAREY_SHARED, else found by
 * walking up from the executable), as marey's glTF loader hands their bytes over, decoded
 * to RGBA with marey_asset_image_decode: milliseconds per image. Baseline measured in the
 * same run: a memcpy of the decoded RGBA bytes (4 MiB), the least any path that hands
 * the pixels over (to the GPU, to a file) costs. */
#include "bench.h"

#include "marey/gltf.h"
#include "marey/image.h"

#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

typedef struct decode_ctx {
    const marey_asset *asset;
    marey_decoded_image img;
    uint8_t *copy;
    bool failed;
} decode_ctx;

static void run_decode(void *p)
{
    decode_ctx *c = p;
    marey_decoded_image img;
    if (marey_asset_image_decode(c->asset, 0, NULL, &img, NULL) != MAREY_OK) c->failed = true;
    else marey_bench_sink += ((const uint8_t *)img.pixels.data)[img.pixels.size / 2];
    marey_decoded_image_free(&img);
}

static void run_copy(void *p)
{
    decode_ctx *c = p;
    memcpy(c->copy, c->img.pixels.data, c->img.pixels.size);
    marey_bench_sink += c->copy[c->img.pixels.size / 3];
}

int marey_bench_image(int argc, char **argv)
{
    marey_bench_report r;
    marey_bench_begin(&r, "image", argc, argv);
    int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 15);
    char dir[PATH_MAX / 2];
    if (!marey_bench_shared_dir_or_skip(&r, argc, argv, "models", dir, sizeof dir)) return 0;
    static const struct {
        const char *file, *name;
    } models[2] = {{"CesiumMan/CesiumMan.glb", "decode_cesiumman_jpeg_1024"},
                   {"Fox/Fox.glb", "decode_fox_png_1024"}};
    for (int m = 0; m < 2; m++) {
        char path[PATH_MAX];
        snprintf(path, sizeof path, "%s/%s", dir, models[m].file);
        marey_asset *a = NULL;
        marey_error e = {0};
        if (marey_gltf_load_file(path, NULL, &a, &e) != MAREY_OK || a->image_count == 0) {
            fprintf(stderr, "marey-bench image: %s: %s\n", path,
                    e.message[0] ? e.message : "the loader gave no image");
            marey_asset_free(a);
            return 1;
        }
        decode_ctx c = {a, {0}, NULL, false};
        if (marey_asset_image_decode(a, 0, NULL, &c.img, &e) != MAREY_OK) {
            fprintf(stderr, "marey-bench image: %s: %s\n", path, e.message);
            marey_asset_free(a);
            return 1;
        }
        c.copy = malloc(c.img.pixels.size);
        if (!c.copy) {
            fprintf(stderr, "marey-bench image: out of memory\n");
            return 1;
        }
        double copy_ms = marey_bench_median(run_copy, &c, reps * 4) * 1e3;
        double decode_ms = marey_bench_median(run_decode, &c, reps) * 1e3;
        if (c.failed) {
            fprintf(stderr, "marey-bench image: %s: a repeated decode failed\n", path);
            return 1;
        }
        char extra[200];
        snprintf(extra, sizeof extra,
                 "\"width\": %u, \"height\": %u, \"encoded_bytes\": %zu, \"megapixels_per_s\": %.4g",
                 c.img.width, c.img.height, a->images[0].size,
                 (double)c.img.width * c.img.height / (decode_ms * 1e3));
        marey_bench_case(&r, models[m].name, decode_ms, "ms", copy_ms,
                         "memcpy of the decoded RGBA", extra);
        free(c.copy);
        marey_decoded_image_free(&c.img);
        marey_asset_free(a);
    }
    marey_bench_end(&r);
    return 0;
}
