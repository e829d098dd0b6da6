/* What the glTF writer produces must pass the Khronos glTF-Validator with no errors.
 *
 * The validator is a node.js package; the test runs it when MAREY_GLTF_VALIDATOR names
 * a validate.mjs whose directory has the package installed (see docs/convert.md), and
 * skips with a message otherwise (fails under MAREY_FORBID_SKIPS=1). */
#include "test_common.h"

#include "marey/gltf.h"
#include "io/gltf_write_fixtures.h"

#include <stdlib.h>
#include <string.h>

/* The validator's script; skips the running test when there is none. */
static const char *validator(void)
{
    const char *v = getenv("MAREY_GLTF_VALIDATOR");
    if (!v || !v[0])
        MAREY_SKIP("MAREY_GLTF_VALIDATOR is not set (path of a validate.mjs with "
                   "gltf-validator installed beside it)");
    if (system("node --version > /dev/null 2>&1") != 0) MAREY_SKIP("node is not installed");
    return v;
}

/* Writes the asset as .glb and .gltf and runs the validator on both. */
static void validate(marey_asset *a, const char *name, const char *v)
{
    char glb[512], gltf[512], cmd[2048];
    snprintf(glb, sizeof glb, "%s/%s.glb", marey_test_tmpdir(), name);
    snprintf(gltf, sizeof gltf, "%s/%s.gltf", marey_test_tmpdir(), name);
    marey_gltf_write_options o;
    memset(&o, 0, sizeof o); /* the repairs are only counted */
    marey_error err;
    memset(&err, 0, sizeof err);
    if (marey_gltf_write_file(a, glb, &o, &err) != MAREY_OK ||
        marey_gltf_write_file(a, gltf, &o, &err) != MAREY_OK)
        fail_msg("%s: %s", err.path, err.message);
    snprintf(cmd, sizeof cmd, "node '%s' '%s' '%s'", v, glb, gltf);
    int rc = system(cmd);
    if (rc != 0) fail_msg("the validator reports errors for %s (exit %d)", name, rc);
}

static void test_skinned_morph_animated(void **state)
{
    (void)state;
    const char *v = validator();
    marey_asset *a = fx_skinned_asset();
    validate(a, "fixture", v);
    marey_asset_free(a);
}

/* Data the validator rejects as given (weights off 1, repeated joints, long normals,
 * non-unit key rotations, keys before 0, a STEP/Bézier mix) is repaired on the way out. */
static void test_repaired_inputs(void **state)
{
    (void)state;
    const char *v = validator();
    marey_asset *a = fx_skinned_asset();
    marey_primitive *p = &a->meshes[0].primitives[0];
    p->weights[4] = 0.5f;
    p->normals[0] = 3;
    p->joints[8] = 1;
    p->joints[9] = 1;
    float *rv = (float *)a->clips[0].tracks[1].curve.values;
    rv[7] = 0.9f; /* |q| = 0.9 */
    float *tt = (float *)a->clips[0].tracks[0].curve.times;
    tt[0] = -0.25f;
    uint8_t *ki = FX_NEW(a, uint8_t, 3);
    ki[0] = MAREY_INTERP_STEP;
    ki[1] = MAREY_INTERP_BEZIER;
    ki[2] = MAREY_INTERP_BEZIER;
    marey_curve *c = &a->clips[0].tracks[3].curve;
    c->key_interp = ki;
    validate(a, "repaired", v);
    marey_asset_free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_skinned_morph_animated),
        cmocka_unit_test(test_repaired_inputs),
    };
    return marey_test_run(tests, NULL, NULL);
}
