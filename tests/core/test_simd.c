/* The one SIMD level (marey/core.h, src/core/cpu.c): the probe agrees with the compiler's
 * own CPU check, the level can be read, lowered and raised back, a level above what the
 * CPU and build run is refused, MAREY_SIMD_LEVEL is honoured, and every kernel family
 * (skinning, FK, the clip runtime, the deformers and FFD) gives the reference's results
 * at every level this machine runs. The families' own tests (tests/deform/test_skin.c,
 * tests/kin/test_fk.c, tests/anim/test_clip.c, tests/deform/test_deform.c, test_ffd.c)
 * go through the same levels in depth; these are the short cross-family checks. In a
 * scalar-only build (-DMAREY_SIMD=OFF) the detected level is scalar and these check the
 * scalar dispatch alone. */
#include "test_common.h"

#include "cpu.h"
#include "fk_internal.h"
#include "marey/clip_runtime.h"
#include "marey/deform.h"
#include "marey/kinematics.h"
#include "marey/skin.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *self_path;

static float frand(float lo, float hi) { return lo + (hi - lo) * (float)rand() / (float)RAND_MAX; }

/* What the compiler's runtime (libgcc's __builtin_cpu_supports, which also checks that
 * the OS saves the AVX and AVX-512 registers) says this CPU runs. */
static marey_simd_level compiler_cpu_level(void)
{
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    __builtin_cpu_init();
    if (!(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))) return MAREY_SIMD_SCALAR;
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
        __builtin_cpu_supports("avx512dq"))
        return MAREY_SIMD_AVX512;
    return MAREY_SIMD_AVX2;
#else
    return MAREY_SIMD_SCALAR;
#endif
}

static void detection_matches_cpu(void **state)
{
    (void)state;
    marey_simd_level cpu = mareyi_simd_level_cpu(), built = mareyi_simd_level_built();
    assert_int_equal(cpu, compiler_cpu_level());
    assert_int_equal(marey_simd_level_detected(), cpu < built ? cpu : built);
    /* Detection is stable: the probe runs once. */
    assert_int_equal(marey_simd_level_detected(), marey_simd_level_detected());
    print_message("CPU %s, build up to %s: detected %s, in use %s%s\n", marey_simd_level_name(cpu),
                  marey_simd_level_name(built), marey_simd_level_name(marey_simd_level_detected()),
                  marey_simd_level_name(marey_get_simd_level()),
                  built == MAREY_SIMD_SCALAR ? " (scalar only build)" : "");
}

static void set_get_and_names(void **state)
{
    (void)state;
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    assert_true(old <= top);
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        assert_int_equal(marey_get_simd_level(), l);
    }
    assert_string_equal(marey_simd_level_name(MAREY_SIMD_SCALAR), "scalar");
    assert_string_equal(marey_simd_level_name(MAREY_SIMD_AVX2), "avx2");
    assert_string_equal(marey_simd_level_name(MAREY_SIMD_AVX512), "avx512");
    assert_null(marey_simd_level_name((marey_simd_level)3));
    assert_null(marey_simd_level_name((marey_simd_level)-1));
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
}

/* Above the detected level: refused, and the level in use does not change. */
static void above_supported_fails(void **state)
{
    (void)state;
    const marey_simd_level top = marey_simd_level_detected();
    assert_int_equal(marey_set_simd_level(MAREY_SIMD_SCALAR), MAREY_OK);
    for (int l = (int)top + 1; l <= MAREY_SIMD_AVX512; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_ERROR_UNSUPPORTED);
        assert_int_equal(marey_get_simd_level(), MAREY_SIMD_SCALAR);
    }
    assert_int_equal(marey_set_simd_level((marey_simd_level)3), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_set_simd_level((marey_simd_level)-1), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_get_simd_level(), MAREY_SIMD_SCALAR);
    assert_int_equal(marey_set_simd_level(top), MAREY_OK);
}

/* MAREY_SIMD_LEVEL is read once per process: this program run again with it set prints
 * the level it starts at. */
static void environment_variable(void **state)
{
    (void)state;
    const marey_simd_level top = marey_simd_level_detected();
    struct { const char *value; marey_simd_level want; } cases[] = {
        {"scalar", MAREY_SIMD_SCALAR},
        {"avx2", top < MAREY_SIMD_AVX2 ? top : MAREY_SIMD_AVX2},
        {"avx512", top},  /* above the detected level: the detected one */
        {"AVX2", top},    /* unknown values are ignored */
        {"", top},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char cmd[1024], out[64] = "";
        snprintf(cmd, sizeof cmd, "MAREY_SIMD_LEVEL='%s' '%s' --print-level", cases[i].value, self_path);
        FILE *f = popen(cmd, "r");
        assert_non_null(f);
        if (!fgets(out, sizeof out, f)) out[0] = 0;
        assert_int_equal(pclose(f), 0);
        out[strcspn(out, "\n")] = 0;
        assert_string_equal(out, marey_simd_level_name(cases[i].want));
    }
}

/* ---- every kernel family at every level ------------------------------------------------------ */

/* Skinning: LBS and DQS with normals, 4 influences, 101 vertices (a partial last block at
 * every width) against the scalar reference. Tolerances as tests/deform/test_skin.c: the
 * SIMD kernels contract the same sums into FMAs, a few ulps per influence. */
static void skin_at_every_level(void **state)
{
    (void)state;
    enum { N = 101, C = 4, J = 9 };
    static float pos[N * 3], nrm[N * 3], weights[N * C], ref_p[N * 3], ref_n[N * 3], out_p[N * 3], out_n[N * 3];
    static uint16_t joints[N * C];
    marey_mat4 mats[J], rigid[J];
    marey_dualquat dqs[J];
    srand(3);
    for (int j = 0; j < J; j++) {
        marey_quat q = marey_quat_normalize(marey_quat_make(frand(-1, 1), frand(-1, 1), frand(-1, 1), frand(-1, 1)));
        marey_transform x = {marey_vec3_make(frand(-1, 1), frand(-1, 1), frand(-1, 1)), q, marey_vec3_make(1, 1, 1)};
        float m12[12];
        mareyi_fk_trs_affine(&x, m12);
        for (int c = 0; c < 4; c++)
            for (int r = 0; r < 4; r++) rigid[j].m[c * 4 + r] = r < 3 ? m12[c * 3 + r] : (c == 3 ? 1.0f : 0.0f);
        mats[j] = rigid[j];
        mats[j].m[0] *= 1.3f; /* a non-rigid palette for LBS */
    }
    marey_skin_dualquats_from_matrices(rigid, J, dqs, NULL);
    for (int v = 0; v < N; v++) {
        float sum = 0;
        for (int k = 0; k < C; k++) {
            joints[v * C + k] = (uint16_t)(rand() % J);
            sum += weights[v * C + k] = frand(0.05f, 1);
        }
        for (int k = 0; k < C; k++) weights[v * C + k] /= sum;
        marey_vec3 n = marey_vec3_normalize(marey_vec3_make(frand(-1, 1), frand(-1, 1), frand(-1, 1)));
        for (int c = 0; c < 3; c++) pos[v * 3 + c] = frand(-2, 2);
        memcpy(nrm + v * 3, &n, 12);
    }
    marey_skin_job job = {0};
    job.vertex_count = N;
    job.influence_count = C;
    job.joints = joints;
    job.weights = weights;
    job.joint_count = J;
    job.matrices = mats;
    job.dualquats = dqs;
    job.in_positions = pos;
    job.in_normals = nrm;
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int method = 0; method < 2; method++) {
        job.out_positions = ref_p;
        job.out_normals = ref_n;
        if (method == 0) marey_skin_lbs_reference(&job, 0, N);
        else marey_skin_dqs_reference(&job, 0, N);
        for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
            assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
            job.out_positions = out_p;
            job.out_normals = out_n;
            marey_skin_run(&job, (marey_skinning_method)method, 0, N);
            /* positions up to ~4: (C + 4) · 8 ε absolute per unit, as test_skin.c's tol_pos */
            for (int i = 0; i < N * 3; i++) {
                assert_near(out_p[i], ref_p[i], (C + 4) * 8.0 * FLT_EPSILON * (1 + fabs(ref_p[i])));
                assert_near(out_n[i], ref_n[i], (C + 2) * 32.0 * FLT_EPSILON);
            }
        }
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
}

/* FK: a 37-joint chain-and-fan tree against the scalar reference (1e-5 relative, as
 * tests/kin/test_fk.c: FMA contraction compounding down a shallow tree). */
static void fk_at_every_level(void **state)
{
    (void)state;
    enum { N = 37 };
    int32_t parents[N];
    marey_transform local[N];
    marey_mat4 ref[N], out[N], skin_ref[N], skin_out[N];
    srand(5);
    for (int i = 0; i < N; i++) {
        parents[i] = i == 0 ? -1 : (i % 3 ? i - 1 : rand() % i);
        marey_quat q = marey_quat_normalize(marey_quat_make(frand(-1, 1), frand(-1, 1), frand(-1, 1), frand(-1, 1)));
        local[i] = (marey_transform){marey_vec3_make(frand(-1, 1), frand(-1, 1), frand(-1, 1)), q,
                                     marey_vec3_make(frand(0.8f, 1.2f), frand(0.8f, 1.2f), frand(0.8f, 1.2f))};
    }
    marey_skeleton sk = {N, parents, NULL, local, NULL};
    mareyi_fk_local_to_model_scalar(parents, local, NULL, 0, N, ref);
    mareyi_fk_skin_matrices_scalar(ref, NULL, ref, N, skin_ref);
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        marey_fk_local_to_model(&sk, local, NULL, 0, N, out);
        marey_fk_skin_matrices(ref, NULL, ref, N, skin_out);
        for (int i = 0; i < N; i++)
            for (int k = 0; k < 16; k++) {
                assert_near(out[i].m[k], ref[i].m[k], 1e-5 * fmax(1.0, fabs(ref[i].m[k])));
                assert_near(skin_out[i].m[k], skin_ref[i].m[k], 1e-5 * fmax(1.0, fabs(skin_ref[i].m[k])));
            }
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
}

/* The clip runtime: bit for bit marey_clip_sample at every level (the block kernels do
 * the reference's float operations in its order, tests/anim/test_clip.c). */
static void clip_runtime_at_every_level(void **state)
{
    (void)state;
    enum { J = 11, K = 17 };
    static float times[K], values[J * 3][K * 4];
    static marey_track tracks[J * 3];
    srand(7);
    for (int k = 0; k < K; k++) times[k] = (float)k / 24.0f;
    for (int i = 0; i < J * 3; i++) {
        marey_track_path path = (marey_track_path)(i % 3);
        for (int k = 0; k < K; k++) {
            if (path == MAREY_TRACK_ROTATION) {
                marey_quat q = marey_quat_normalize(marey_quat_make(frand(-1, 1), frand(-1, 1), frand(-1, 1), 2));
                memcpy(&values[i][4 * k], &q, sizeof q);
            } else {
                for (int c = 0; c < 3; c++) values[i][3 * k + c] = frand(-2, 2);
            }
        }
        tracks[i] = (marey_track){(uint32_t)(i / 3), path,
                                  {path == MAREY_TRACK_ROTATION ? MAREY_CURVE_QUAT : MAREY_CURVE_SCALAR,
                                   path == MAREY_TRACK_ROTATION ? 4u : 3u, K, times, values[i], NULL, NULL, NULL,
                                   NULL, i % 5 == 1 ? MAREY_INTERP_STEP : MAREY_INTERP_LINEAR,
                                   MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT}};
    }
    marey_clip clip = {"levels", 0, J * 3, tracks};
    clip.duration = marey_clip_compute_duration(&clip);
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_clip_runtime rt;
    assert_int_equal(marey_clip_prepare(&clip, J, &arena, &rt, NULL), MAREY_OK);
    marey_curve_cursor *cur = calloc(rt.cursor_count, sizeof *cur);
    assert_non_null(cur);
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        memset(cur, 0, rt.cursor_count * sizeof *cur);
        for (int s = 0; s < 200; s++) {
            float t = s < 100 ? (float)s / 60.0f : frand(-0.1f, clip.duration + 0.1f);
            marey_transform a[J], b[J];
            memset(a, 0, sizeof a);
            memset(b, 0, sizeof b);
            assert_int_equal(marey_clip_sample(&clip, t, MAREY_CLIP_LOOP, NULL, a, J, NULL), MAREY_OK);
            assert_int_equal(marey_clip_runtime_sample(&rt, t, MAREY_CLIP_LOOP, cur, b, J, NULL), MAREY_OK);
            assert_memory_equal(a, b, sizeof a);
        }
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
    free(cur);
    marey_arena_reset(&arena);
}

/* The deformers and FFD at every level against the scalar level (the AVX2 kernels' bounds
 * of tests/deform/test_deform.c and test_ffd.c: 2e-5 relative for the analytic deformers,
 * whose sin/cos/exp are polynomials; 4e-5 for a lattice of size ~1). */
static void deform_at_every_level(void **state)
{
    (void)state;
    enum { N = 203 };
    static float in[N * 3], ref[N * 3], out[N * 3];
    srand(11);
    for (int i = 0; i < N * 3; i++) in[i] = frand(-0.2f, 1.2f);
    marey_vec3 ctrl[3 * 3 * 3];
    marey_lattice L = {marey_vec3_make(0, 0, 0), {marey_vec3_make(1, 0, 0), marey_vec3_make(0, 1, 0), marey_vec3_make(0, 0, 1)},
                       {3, 3, 3}, {0, 0, 0}, MAREY_LATTICE_BERNSTEIN, MAREY_LATTICE_OUTSIDE_KEEP, ctrl};
    for (uint32_t k = 0; k < 3; k++)
        for (uint32_t j = 0; j < 3; j++)
            for (uint32_t i = 0; i < 3; i++) {
                marey_vec3 p = marey_lattice_rest_point(&L, i, j, k);
                ctrl[i + 3 * (j + 3 * k)] = marey_vec3_make(p.x + frand(-0.1f, 0.1f), p.y + frand(-0.1f, 0.1f), p.z);
            }
    assert_int_equal(marey_lattice_validate(&L, NULL), MAREY_OK);
    marey_deformer ds[3] = {marey_deformer_default(MAREY_DEFORMER_TWIST), marey_deformer_default(MAREY_DEFORMER_BEND),
                            marey_deformer_default(MAREY_DEFORMER_FFD)};
    ds[0].amount = 1.3f;
    ds[1].amount = 0.7f;
    ds[2].lattice = &L;
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int d = 0; d < 3; d++) {
        marey_deform_vertices v = {N, in, 0, ref, 0, NULL, 0, NULL, 0};
        assert_int_equal(marey_set_simd_level(MAREY_SIMD_SCALAR), MAREY_OK);
        assert_int_equal(marey_deform_apply(&ds[d], 1, &v, 0, N, NULL), MAREY_OK);
        v.positions_out = out;
        for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
            assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
            assert_int_equal(marey_deform_apply(&ds[d], 1, &v, 0, N, NULL), MAREY_OK);
            for (int i = 0; i < N * 3; i++) assert_near(out[i], ref[i], 4e-5 * (1 + fabs(ref[i])));
        }
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
}

/* Points on a face of a skewed lattice (t = 0 exactly, up to how o + s S + u U rounds)
 * are inside at every level: the reference's separate products and the AVX2 kernel's FMAs
 * put t a few ulps either side of 0, and both must deform the point. Every control point is
 * moved by +z, so a deformed point moves by exactly (0, 0, 1) (Bernstein bases sum to 1):
 * 1e-5 is ~40 ulps of coordinates up to ~3. The lattice is tests/deform/test_ffd.c's. */
static void lattice_face_points_at_every_level(void **state)
{
    (void)state;
    enum { N = 64 };
    marey_vec3 ctrl[8];
    marey_lattice L = {marey_vec3_make(-1, -0.5f, 0.25f),
                       {marey_vec3_make(2, 0.3f, 0), marey_vec3_make(0.5f, 1.5f, 0.2f), marey_vec3_make(-0.3f, 0.4f, 1.8f)},
                       {2, 2, 2}, {0, 0, 0}, MAREY_LATTICE_BERNSTEIN, MAREY_LATTICE_OUTSIDE_KEEP, ctrl};
    for (uint32_t k = 0; k < 2; k++)
        for (uint32_t j = 0; j < 2; j++)
            for (uint32_t i = 0; i < 2; i++)
                ctrl[i + 2 * (j + 2 * k)] = marey_vec3_add(marey_lattice_rest_point(&L, i, j, k), marey_vec3_make(0, 0, 1));
    static float in[N * 3], out[N * 3];
    srand(13);
    for (int i = 0; i < N; i++) {
        float fs = frand(0.05f, 0.95f), fu = frand(0.05f, 0.95f);
        marey_vec3 p = i % 2 ? marey_vec3_add(L.origin, marey_vec3_scale(marey_vec3_add(marey_vec3_scale(L.axes[0], fs),
                                                                                        marey_vec3_scale(L.axes[2], fu)), 1.0f))
                             : marey_vec3_add(L.origin, marey_vec3_scale(marey_vec3_add(L.axes[0], L.axes[2]), fs));
        memcpy(in + 3 * i, &p, 12);
    }
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_FFD);
    d.lattice = &L;
    marey_deform_vertices v = {N, in, 0, out, 0, NULL, 0, NULL, 0};
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        assert_int_equal(marey_deform_apply(&d, 1, &v, 0, N, NULL), MAREY_OK);
        for (int i = 0; i < N; i++) {
            assert_near(out[3 * i], in[3 * i], 1e-5);
            assert_near(out[3 * i + 1], in[3 * i + 1], 1e-5);
            assert_near(out[3 * i + 2], in[3 * i + 2] + 1.0f, 1e-5);
        }
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
}

int main(int argc, char **argv)
{
    if (argc > 1 && !strcmp(argv[1], "--print-level")) {
        puts(marey_simd_level_name(marey_get_simd_level()));
        return 0;
    }
    self_path = argv[0];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(detection_matches_cpu),
        cmocka_unit_test(set_get_and_names),
        cmocka_unit_test(above_supported_fails),
        cmocka_unit_test(environment_variable),
        cmocka_unit_test(skin_at_every_level),
        cmocka_unit_test(fk_at_every_level),
        cmocka_unit_test(clip_runtime_at_every_level),
        cmocka_unit_test(deform_at_every_level),
        cmocka_unit_test(lattice_face_points_at_every_level),
    };
    return marey_test_run(tests, NULL, NULL);
}
