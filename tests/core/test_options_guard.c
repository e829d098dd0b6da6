/* Options structs carry zero guards (MAREY_OPTIONS_BEGIN / _END, as ufbx's do): a struct
 * whose guards are not zero was left uninitialised or filled positionally, and the call
 * refuses it with INVALID_ARGUMENT and a message naming the function, instead of running
 * on garbage settings. Zeroed and designated-initialised options pass. */
#include "test_common.h"

#include "marey/asset.h"
#include "marey/bvh.h"
#include "marey/gltf.h"
#include "marey/kinematics.h"
#include "marey/obj.h"
#include "marey/pose.h"

#include <string.h>

static const char bvh_text[] = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n"
                               "  CHANNELS 3 Xposition Yposition Zposition\n"
                               "  End Site\n  {\n    OFFSET 0 1 0\n  }\n}\n"
                               "MOTION\nFrames: 1\nFrame Time: 0.033333\n0 0 0\n";

/* An options struct as an uninitialised stack variable might hold it: garbage everywhere. */
static void fill_garbage(void *p, size_t n) { memset(p, 0xA5, n); }

static void test_load_options(void **state)
{
    (void)state;
    marey_asset *a = NULL;
    marey_error err = {0};
    marey_load_options lo;
    fill_garbage(&lo, sizeof lo);
    assert_int_equal(marey_bvh_load_memory(bvh_text, sizeof bvh_text - 1, "g.bvh", &lo, &a, &err),
                     MAREY_ERROR_INVALID_ARGUMENT);
    assert_null(a);
    assert_non_null(strstr(err.message, "marey_bvh_load_memory"));
    assert_non_null(strstr(err.message, "zero-initialised"));
    /* Only a guard set: still refused (the guards are what is checked). */
    memset(&lo, 0, sizeof lo);
    lo._end_zero = 1;
    assert_int_equal(marey_gltf_load_memory("{}", 2, NULL, "g.gltf", &lo, &a, &err),
                     MAREY_ERROR_INVALID_ARGUMENT);
    assert_null(marey_asset_create(&lo));
    /* Zeroed and designated initialisers pass. */
    marey_load_options ok = {.memory_limit = 1 << 20};
    assert_int_equal(marey_bvh_load_memory(bvh_text, sizeof bvh_text - 1, "g.bvh", &ok, &a, &err),
                     MAREY_OK);
    /* Writers check theirs. */
    marey_obj_write_options wo;
    fill_garbage(&wo, sizeof wo);
    marey_buffer out = {0};
    assert_int_equal(marey_obj_write_memory(a, &wo, &out, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_null(out.data);
    marey_gltf_write_options go;
    fill_garbage(&go, sizeof go);
    assert_int_equal(marey_gltf_write_memory(a, &go, &out, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_null(out.data);
    marey_asset_free(a);
}

static void test_solver_options(void **state)
{
    (void)state;
    marey_ik_options io;
    fill_garbage(&io, sizeof io);
    marey_error err = {0};
    assert_int_equal(marey_ik_solve(NULL, NULL, &io, NULL, NULL, 0, NULL, &err),
                     MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "marey_ik_solve"));
    assert_int_equal(marey_ik_workspace_size(NULL, &io), 0);
    marey_pose_options po;
    fill_garbage(&po, sizeof po);
    assert_int_equal(marey_pose_primitive_scratch_size(NULL, 0, 0, &po), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_load_options),
        cmocka_unit_test(test_solver_options),
    };
    return marey_test_run(tests, NULL, NULL);
}
