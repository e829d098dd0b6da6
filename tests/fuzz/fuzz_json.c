/* libFuzzer target for marey's three small JSON formats: curve files (docs/curves.md),
 * FFD lattices (docs/deformers.md) and skeletons for `marey rig` (docs/weights.md). The
 * first byte picks the format; the rest is the document. A document that loads is also
 * evaluated (curves and lattices), so what the loader accepts must be safe to use. */
#include "marey/formats.h"
#include "marey/curve.h"
#include "marey/deform.h"
#include "marey/weights.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1) return 0;
    uint8_t which = data[0] % 3;
    const char *text = (const char *)data + 1;
    size--;
    marey_error err;
    memset(&err, 0, sizeof err);
    if (which == 0) {
        marey_curve_set set;
        if (marey_curve_set_load_memory(text, size, "fuzz.json", NULL, &set, &err) == MAREY_OK) {
            for (uint32_t i = 0; i < set.count; i++) {
                const marey_curve *c = &set.curves[i].curve;
                if (c->dim > 64) continue;
                float v[64], d[64];
                marey_curve_cursor cur = {0};
                for (int k = -2; k < 10; k++) {
                    float t = c->key_count ? c->times[0] + (float)k * 0.37f : 0;
                    marey_curve_eval(c, t, &cur, v, d);
                }
            }
            marey_curve_set_free(&set);
        }
    } else if (which == 1) {
        marey_arena arena;
        marey_arena_init(&arena, NULL, (size_t)64 << 20);
        marey_lattice lat;
        if (marey_lattice_load_memory(text, size, "fuzz.json", &arena, &lat, &err) == MAREY_OK) {
            marey_mat3 jac;
            for (int k = 0; k < 8; k++)
                (void)marey_lattice_eval(&lat, marey_vec3_make((float)k * 0.3f - 1, 0.5f, (float)k * 0.1f), &jac);
        }
        marey_arena_reset(&arena);
    } else {
        marey_load_options opt;
        memset(&opt, 0, sizeof opt);
        opt.quiet = true;
        opt.memory_limit = (size_t)64 << 20;
        marey_asset *a = NULL;
        if (marey_skeleton_json_load_memory(text, size, "fuzz.json", &opt, &a, &err) == MAREY_OK)
            marey_asset_free(a);
        else if (a)
            abort(); /* no asset on failure */
    }
    return 0;
}
