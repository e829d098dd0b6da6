/* libFuzzer target for the STL reader: binary and ASCII, then a walk over the triangles
 * that survived (every normal must be unit or the +Z fallback, positions finite). */
#include "marey/stl.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    marey_load_options opts = {0};
    opts.memory_limit = 64u << 20;
    marey_asset *a = NULL;
    marey_stl_info info;
    if (marey_stl_load_memory(data, size, "fuzz.stl", &opts, &a, &info, NULL) != MAREY_OK) return 0;
    for (uint32_t m = 0; m < a->mesh_count; m++) {
        const marey_primitive *p = &a->meshes[m].primitives[0];
        for (uint32_t v = 0; v < p->vertex_count; v++) {
            const float *n = p->normals + 3 * v, *x = p->positions + 3 * v;
            double len = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
            /* float rounding of a unit vector: well within 1e-3. Each coordinate is checked
             * on its own: two finite ones near FLT_MAX may sum past it. */
            if (!(fabs(len - 1) < 1e-3) || !isfinite(x[0]) || !isfinite(x[1]) || !isfinite(x[2])) abort();
        }
    }
    marey_asset_free(a);
    return 0;
}
