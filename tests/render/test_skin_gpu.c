/* GPU skinning (GLSL ES 3.00 through transform feedback, Mesa's software OpenGL when no
 * GPU is present) against the CPU path: morph then LBS or DQS (rigid and two-phase).
 * Tolerance: 1e-5 relative to the size of the skinned mesh (its bounding-box diagonal):
 * both sides are float32 with different operation orders, ~10 roundings of values the
 * size of the mesh, i.e. ~1e-6. Skips with a message when no EGL device opens. */
#include "test_common.h"

#include "marey/morph.h"
#include "marey/skin.h"
#include "marey/skin_gpu.h"

#include <float.h>
#include <stdlib.h>
#include <string.h>

#define NV 517
#define C 4
#define NJ 24
#define NT 2

static uint64_t rng = 99;
static float frand(void)
{
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    return (float)((rng >> 40) & 0xFFFFFF) / 16777216.0f;
}
static float srand1(void) { return 2.0f * frand() - 1.0f; }

static float pos[NV * 3], nrm[NV * 3], wts[NV * C], dpos[NT][NV * 3], dnrm[NT][NV * 3];
static uint16_t jnt[NV * C];
static marey_morph_target targets[NT];

static void make_data(void)
{
    for (int v = 0; v < NV; v++) {
        for (int c = 0; c < 3; c++) pos[3 * v + c] = 2 * srand1();
        marey_vec3 n = marey_vec3_normalize(marey_vec3_make(srand1(), srand1(), srand1() + 0.1f));
        memcpy(nrm + 3 * v, &n, 12);
        for (int k = 0; k < C; k++) {
            jnt[v * C + k] = (uint16_t)((unsigned)(frand() * NJ) % NJ);
            wts[v * C + k] = frand() + 0.01f;
        }
        for (int t = 0; t < NT; t++)
            for (int c = 0; c < 3; c++) {
                dpos[t][3 * v + c] = 0.3f * srand1();
                dnrm[t][3 * v + c] = 0.2f * srand1();
            }
    }
    marey_skin_weights_normalize(wts, NV, C, NULL);
    for (int t = 0; t < NT; t++) {
        memset(&targets[t], 0, sizeof targets[t]);
        targets[t].positions = dpos[t];
        targets[t].normals = dnrm[t];
    }
}

static marey_mat4 random_matrix(bool rigid)
{
    marey_quat q = marey_quat_normalize(marey_quat_make(srand1(), srand1(), srand1(), srand1()));
    marey_vec3 s = rigid ? marey_vec3_make(1, 1, 1)
                         : marey_vec3_make(0.6f + frand(), 0.6f + frand(), 0.6f + frand());
    marey_transform t = {marey_vec3_make(srand1(), srand1(), srand1()), q, s};
    return marey_transform_to_mat4(t);
}

static void gpu_matches_cpu(void **state)
{
    (void)state;
    make_data();
    marey_skin_gpu_mesh mesh = {NV, pos, nrm, C, jnt, wts, NJ, NT, targets, NULL, NULL, NULL};
    marey_skin_gpu *gpu = NULL;
    marey_error err = {0};
    marey_result r = marey_skin_gpu_create(&mesh, &gpu, &err);
    MAREY_REQUIRE_DEVICE(r, err.message);
    float mw[NT] = {0.7f, -0.4f};
    /* CPU: morph, then skin */
    static float mp[NV * 3], mn[NV * 3], cp[NV * 3], cn[NV * 3], gp[NV * 3], gn[NV * 3];
    marey_morph_job mj = {0};
    mj.vertex_count = NV;
    mj.base_positions = pos;
    mj.base_normals = nrm;
    mj.target_count = NT;
    mj.dense = targets;
    mj.weights = mw;
    mj.out_positions = mp;
    mj.out_normals = mn;
    mj.no_renormalize = true; /* the shader does not renormalise between the two steps */
    marey_morph_apply(&mj, 0, NV);
    const char *names[3] = {"LBS", "DQS rigid", "DQS two-phase"};
    for (int c = 0; c < 3; c++) {
        marey_mat4 mats[NJ];
        marey_dualquat dqs[NJ];
        marey_mat3 st[NJ];
        for (int j = 0; j < NJ; j++) mats[j] = random_matrix(c == 1);
        bool stretched = marey_skin_dualquats_from_matrices(mats, NJ, dqs, st);
        if (stretched != (c != 1)) fail_msg("case %d: stretched %d", c, (int)stretched);
        marey_skinning_method m = c == 0 ? MAREY_SKINNING_LBS : MAREY_SKINNING_DQS;
        marey_skin_job j = {0};
        j.vertex_count = NV;
        j.influence_count = C;
        j.joints = jnt;
        j.weights = wts;
        j.joint_count = NJ;
        j.matrices = mats;
        j.dualquats = dqs;
        j.stretch = c == 2 ? st : NULL;
        j.in_positions = mp;
        j.in_normals = mn;
        j.out_positions = cp;
        j.out_normals = cn;
        marey_skin_run(&j, m, 0, NV);
        r = marey_skin_gpu_run(gpu, m, mats, dqs, c == 2 ? st : NULL, mw, gp, gn, &err);
        if (r != MAREY_OK) fail_msg("%s: %s", names[c], err.message);
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (int v = 0; v < NV; v++)
            for (int k = 0; k < 3; k++) {
                lo[k] = fmin(lo[k], cp[3 * v + k]);
                hi[k] = fmax(hi[k], cp[3 * v + k]);
            }
        double size = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                           (hi[2] - lo[2]) * (hi[2] - lo[2]));
        double ep = 0, en = 0;
        for (int i = 0; i < NV * 3; i++) {
            ep = fmax(ep, fabs((double)gp[i] - cp[i]));
            en = fmax(en, fabs((double)gn[i] - cn[i]));
        }
        print_message("%-14s GPU vs CPU: max position error %.3g (%.2e of size %.3g), max normal error %.3g\n",
                      names[c], ep, ep / size, size, en);
        assert_true(ep <= 1e-5 * size);
        assert_true(en <= 1e-5); /* unit normals: 1e-5 relative is 1e-5 absolute */
    }
    marey_skin_gpu_destroy(gpu);
}

static void gpu_validation(void **state)
{
    (void)state;
    marey_skin_gpu *gpu = NULL;
    assert_int_equal(marey_skin_gpu_create(NULL, &gpu, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    make_data();
    marey_skin_gpu_mesh mesh = {NV, pos, nrm, 9, jnt, wts, NJ, 0, NULL, NULL, NULL, NULL};
    assert_int_equal(marey_skin_gpu_create(&mesh, &gpu, NULL), MAREY_ERROR_UNSUPPORTED);
    mesh.influence_count = C;
    mesh.joint_count = 3; /* joints up to 23 */
    marey_error err = {0};
    assert_int_equal(marey_skin_gpu_create(&mesh, &gpu, &err), MAREY_ERROR_INVALID_DATA);
    assert_null(gpu);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(gpu_matches_cpu),
        cmocka_unit_test(gpu_validation),
    };
    return marey_test_run(tests, NULL, NULL);
}
