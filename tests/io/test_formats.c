/* The format a path names, and the names of the formats. */
#include "test_common.h"

#include "marey/io.h"

static void test_format_from_path(void **state)
{
    (void)state;
    const struct {
        const char *path;
        marey_asset_format want;
    } cases[] = {
        {"a.gltf", MAREY_FORMAT_GLTF},    {"dir.glb/x.gltf", MAREY_FORMAT_GLTF},
        {"A.GLTF", MAREY_FORMAT_GLTF},    {"m.glb", MAREY_FORMAT_GLB},
        {"M.Glb", MAREY_FORMAT_GLB},      {"walk.bvh", MAREY_FORMAT_BVH},
        {"WALK.BVH", MAREY_FORMAT_BVH},   {"cube.obj", MAREY_FORMAT_OBJ},
        {"arm.urdf", MAREY_FORMAT_URDF},  {"ARM.URDF", MAREY_FORMAT_URDF},
        {"a.gltf.bak", MAREY_FORMAT_UNKNOWN}, {"gltf", MAREY_FORMAT_UNKNOWN},
        {"a.fbx", MAREY_FORMAT_UNKNOWN},  {"", MAREY_FORMAT_UNKNOWN},
        {".glb", MAREY_FORMAT_GLB},       {"x.gl", MAREY_FORMAT_UNKNOWN},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++)
        if (marey_asset_format_from_path(cases[i].path) != cases[i].want)
            fail_msg("%s: format %d, wanted %d", cases[i].path,
                     (int)marey_asset_format_from_path(cases[i].path), (int)cases[i].want);
    assert_int_equal(marey_asset_format_from_path(NULL), MAREY_FORMAT_UNKNOWN);
}

/* Each format's name is its extension, and names lead back to the format. */
static void test_format_names(void **state)
{
    (void)state;
    assert_string_equal(marey_asset_format_name(MAREY_FORMAT_GLTF), "gltf");
    assert_string_equal(marey_asset_format_name(MAREY_FORMAT_GLB), "glb");
    assert_string_equal(marey_asset_format_name(MAREY_FORMAT_BVH), "bvh");
    assert_string_equal(marey_asset_format_name(MAREY_FORMAT_OBJ), "obj");
    assert_string_equal(marey_asset_format_name(MAREY_FORMAT_URDF), "urdf");
    assert_string_equal(marey_asset_format_name(MAREY_FORMAT_UNKNOWN), "unknown");
    assert_string_equal(marey_asset_format_name((marey_asset_format)99), "unknown");
    for (int f = MAREY_FORMAT_GLTF; f <= MAREY_FORMAT_URDF; f++) {
        char path[32];
        snprintf(path, sizeof path, "x.%s", marey_asset_format_name((marey_asset_format)f));
        assert_int_equal(marey_asset_format_from_path(path), f);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_format_from_path),
        cmocka_unit_test(test_format_names),
    };
    return marey_test_run(tests, NULL, NULL);
}
