/* libFuzzer target for the URDF loader: parse, then build an IK problem and an asset for
 * the first and last links, which exercises the tree checks on whatever survived, and the
 * visuals: materials, generated shapes, and mesh paths looked up (relative ones against
 * a folder that does not exist, so that they find nothing). */
#include "marey/urdf.h"

#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    marey_load_options opts = {0};
    opts.memory_limit = 64u << 20;
    marey_urdf *r = NULL;
    if (marey_urdf_load_memory(data, size, "/nonexistent-fuzz-dir/fuzz.urdf", &opts, &r, NULL) != MAREY_OK) return 0;
    if (r->link_count > 0) {
        marey_ik_problem p;
        const char *base = r->links[r->root_link].name, *tip = r->links[r->link_count - 1].name;
        if (marey_urdf_ik_problem(r, base, tip, NULL, &p, NULL) == MAREY_OK) {
            double q[256] = {0};
            marey_ik_frame ef;
            marey_ik_forward(&p, q, NULL, &ef);
            marey_ik_problem_reset(&p);
        }
        marey_asset *a = NULL;
        if (marey_urdf_to_asset(r, &opts, &a, NULL) == MAREY_OK) marey_asset_free(a);
    }
    marey_urdf_free(r);
    return 0;
}
