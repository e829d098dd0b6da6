/* The whole library through the umbrella (marey::marey, marey.pc): a two-node glTF with
 * one animation, written here in memory, is loaded (marey-io), its clip sampled and its
 * skeleton posed (marey-core); two images are compared (marey-render); when the package
 * has bone heat through CHOLMOD, a 2x2 system is solved with it (marey-heat). Exits 0
 * when every value matches its closed form.
 *
 * Tolerance 1e-5: the values are O(1) and come from a handful of float operations
 * (rounding ~1e-7 each) plus the slerp polynomial (within 1e-6 of slerp). */
#include <marey/marey.h>

#if defined(__has_include)
#if __has_include(<marey/heat.h>)
#include <marey/heat.h>
#define APP_HAVE_HEAT 1
#endif
#endif

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Node "root" with child "elbow" one unit along x; the animation turns the elbow from
 * identity to 90 degrees about z over one second. The buffer holds the key times
 * {0, 1} and the two quaternions {0,0,0,1}, {0,0,sin 45,cos 45} as little-endian floats. */
static const char gltf[] =
    "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
    "\"nodes\":[{\"name\":\"root\",\"children\":[1]},"
    "{\"name\":\"elbow\",\"translation\":[1,0,0]}],"
    "\"buffers\":[{\"byteLength\":40,\"uri\":\"data:application/octet-stream;base64,"
    "AAAAAAAAgD8AAAAAAAAAAAAAAAAAAIA/AAAAAAAAAADzBDU/8wQ1Pw==\"}],"
    "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":8},"
    "{\"buffer\":0,\"byteOffset\":8,\"byteLength\":32}],"
    "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\","
    "\"min\":[0],\"max\":[1]},"
    "{\"bufferView\":1,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"}],"
    "\"animations\":[{\"name\":\"bend\",\"channels\":[{\"sampler\":0,"
    "\"target\":{\"node\":1,\"path\":\"rotation\"}}],"
    "\"samplers\":[{\"input\":0,\"output\":1,\"interpolation\":\"LINEAR\"}]}]}";

static int near(float a, float b) { return fabsf(a - b) <= 1e-5f; }

int main(void)
{
    marey_asset *asset = NULL;
    marey_error err = {0};
    if (marey_gltf_load_memory(gltf, strlen(gltf), NULL, "two_joints.gltf", NULL, &asset, &err) !=
        MAREY_OK) {
        char msg[1024];
        fprintf(stderr, "app_umbrella: %s\n", marey_error_format(&err, msg, sizeof msg));
        return 1;
    }
    int ok = asset->skeleton.joint_count == 2 && asset->clip_count == 1;
    if (ok) {
        marey_transform pose[2];
        marey_mat4 model[2];
        marey_skeleton_rest_pose(&asset->skeleton, pose);
        marey_clip_sample(&asset->clips[0], 0.5f, MAREY_CLIP_CLAMP, NULL, pose, 2, NULL);
        marey_fk_local_to_model(&asset->skeleton, pose, NULL, 0, 2, model);
        uint32_t e = asset->nodes[1].joint;
        /* At 0.5 s the elbow has turned 45 degrees: its x axis is (cos 45, sin 45, 0). */
        ok = e < 2 && near(model[e].m[0], 0.70710678f) &&
             near(model[e].m[1], 0.70710678f) && near(model[e].m[12], 1.0f) &&
             near(model[e].m[13], 0.0f);
    }
    marey_asset_free(asset);
    if (!ok) {
        fprintf(stderr, "app_umbrella: the loaded clip does not pose the elbow at 45 degrees\n");
        return 1;
    }

    /* marey-render: two 1x1 images one level apart in red. */
    uint8_t a[4] = {10, 20, 30, 255}, b[4] = {11, 20, 30, 255};
    marey_image_diff d = marey_image_compare(a, b, 1, 1, 0);
    if (d.max_abs != 1) {
        fprintf(stderr, "app_umbrella: marey_image_compare max_abs = %u, expected 1\n", d.max_abs);
        return 1;
    }

#ifdef APP_HAVE_HEAT
    /* marey-heat: [[4, 1], [1, 3]] x = [1, 2] has x = (1/11, 7/11). Lower triangle,
     * compressed columns, the diagonal first. */
    uint32_t col_start[3] = {0, 2, 3}, row_index[3] = {0, 1, 1};
    double values[3] = {4, 1, 3}, rhs[2] = {1, 2}, x[2] = {0, 0};
    marey_sparse_spd A = {2, 3, col_start, row_index, values};
    if (marey_heat_cholmod_solve(NULL, &A, rhs, 1, x, &err) != MAREY_OK ||
        fabs(x[0] - 1.0 / 11) > 1e-12 || fabs(x[1] - 7.0 / 11) > 1e-12) {
        fprintf(stderr, "app_umbrella: CHOLMOD solve gave (%g, %g), expected (1/11, 7/11)\n",
                x[0], x[1]);
        return 1;
    }
#endif
    printf("app_umbrella: marey %s: glTF from memory, sampling, FK, image compare%s\n",
           marey_version_string(),
#ifdef APP_HAVE_HEAT
           ", CHOLMOD solve"
#else
           ""
#endif
    );
    return 0;
}
