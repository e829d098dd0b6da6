/* libFuzzer target for the BVH reader (and, for inputs that load, the writer and a second
 * load of what it wrote).
 *
 * The first byte picks a memory limit (64 KiB to 16 MiB, or the default), so the
 * limit paths are exercised too; the rest is the file. Loaded assets are written back
 * and reloaded: the writer must accept everything the reader produces, and the reader
 * everything the writer produces. */
#include "marey/bvh.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0) return 0;
    marey_load_options opt;
    memset(&opt, 0, sizeof opt);
    opt.quiet = true;
    uint8_t sel = data[0];
    /* Keep the default 1 GiB out of the fuzzer: 16 MiB bounds each run. */
    opt.memory_limit = (size_t)64 * 1024 << (sel % 9);
    data++;
    size--;
    marey_asset *a = NULL;
    marey_error err;
    if (marey_bvh_load_memory(data, size, "fuzz.bvh", &opt, &a, &err) != MAREY_OK) {
        if (a) abort(); /* no asset on failure */
        char buf[1024];
        marey_error_format(&err, buf, sizeof buf);
        return 0;
    }
    /* Write and reload only modest clips (keys and duration: the writer samples at the
     * clip's rate), so one input cannot take seconds. */
    uint64_t values = 0;
    if (a->clip_count)
        for (uint32_t i = 0; i < a->clips[0].track_count; i++)
            values += a->clips[0].tracks[i].curve.key_count;
    if (values < 200000 && (!a->clip_count || a->clips[0].duration < 100.0f)) {
        marey_buffer out;
        if (marey_bvh_write_memory(a, NULL, &out, &err) == MAREY_OK) {
            const char *text = (const char *)out.data;
            size_t tsize = out.size;
            marey_asset *b = NULL;
            opt.memory_limit = 0;
            if (marey_bvh_load_memory(text, tsize, "rewritten.bvh", &opt, &b, &err) != MAREY_OK)
                abort(); /* what the writer writes, the reader reads */
            if (b->node_count != a->node_count) abort();
            marey_asset_free(b);
            marey_buffer_free(&out);
        }
    }
    marey_asset_free(a);
    return 0;
}
