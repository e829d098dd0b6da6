/* libFuzzer target for the images inside glTF files: the input is loaded as a .gltf or
 * .glb from memory (a memory limit, no base directory: nothing is read from disk), and
 * every image the loader kept is decoded (marey_asset_image_decode) under small caps, its
 * pixels read, its failures named. This drives the PNG and JPEG decoders through what a
 * GLB's binary chunk, a bufferView or a data: URI hands them.
 * Seeds: tests/fuzz/corpus/gltf_images/ (a textured quad with a PNG, with a JPEG, and
 * with three images: a palette PNG with tRNS, a progressive JPEG and a PNG header that
 * claims 100000 × 100000 pixels). */
#include "marey/gltf.h"
#include "marey/image.h"

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

static volatile unsigned sink;

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    marey_load_options opts = {0};
    opts.memory_limit = (size_t)64 << 20;
    marey_asset *asset = NULL;
    marey_error err;
    if (marey_gltf_load_memory(data, size, NULL, "fuzz.glb", &opts, &asset, &err) != MAREY_OK)
        return 0;
    marey_image_decode_options dec = {0};
    dec.max_width = 512;
    dec.max_height = 512;
    dec.max_pixels = (uint64_t)1 << 16;
    unsigned acc = 0;
    for (uint32_t i = 0; i < asset->image_count; i++) {
        marey_decoded_image img;
        marey_result r = marey_asset_image_decode(asset, i, &dec, &img, &err);
        if (r == MAREY_OK) {
            const uint8_t *p = (const uint8_t *)img.pixels.data;
            for (size_t k = 0; k < (size_t)img.width * img.height * 4; k++) acc += p[k];
        } else if (!err.message[0] || img.pixels.data) {
            abort(); /* a failure names itself and leaves nothing behind */
        }
        marey_decoded_image_free(&img);
    }
    for (uint32_t t = 0; t < asset->texture_count; t++) {
        int32_t s = asset->textures[t].source;
        if (s >= 0 && (uint32_t)s >= asset->image_count) abort();
    }
    sink = acc;
    marey_asset_free(asset);
    return 0;
}
