/* The rigid-palette normal path of LBS (marey_skin_job.normals, marey/skin.h): the palette
 * test and its tolerance, that the path is taken, that every kernel matches the scalar
 * reference on it, that it matches the cofactor path where it should (influences sharing
 * one rotation) and how far it leaves it where it may (a 90° blend), and that mirrors,
 * non-uniform scales and palettes just outside the tolerance take the cofactor path. */
#include "test_common.h"

#define SKIN_MESH_SEED 4242ULL
#include "skin_mesh.h"

#include "marey/skin.h"
#include "cpu.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define TAU MAREY_SKIN_RIGID_TOLERANCE

static marey_quat random_rotation(void)
{
    return marey_quat_normalize(marey_quat_make(srand1(), srand1(), srand1(), srand1()));
}

/* R · diag(s) + t */
static marey_mat4 trs(marey_quat q, marey_vec3 s)
{
    marey_transform t = {marey_vec3_make(3 * srand1(), 3 * srand1(), 3 * srand1()), q, s};
    return marey_transform_to_mat4(t);
}

static marey_vec3 uniform(float s) { return marey_vec3_make(s, s, s); }

static void palette_test(void **state)
{
    (void)state;
    marey_mat4 m[40];
    const float scales[] = {1e-3f, 0.5f, 1.0f, 7.0f, 1e3f};
    for (uint32_t j = 0; j < 40; j++) m[j] = trs(random_rotation(), uniform(scales[j % 5]));
    assert_true(marey_skin_palette_rigid(m, 40));
    marey_mat4 id = marey_mat4_identity();
    assert_true(marey_skin_palette_rigid(&id, 1));
    assert_false(marey_skin_palette_rigid(NULL, 3));
    assert_false(marey_skin_palette_rigid(m, 0));
    /* mirrors: one axis, or all three (uniform scale −1) */
    marey_mat4 bad = trs(random_rotation(), marey_vec3_make(-1, 1, 1));
    assert_false(marey_skin_palette_rigid(&bad, 1));
    bad = trs(random_rotation(), uniform(-2.0f));
    assert_false(marey_skin_palette_rigid(&bad, 1));
    /* a non-uniform scale of 1% */
    bad = trs(random_rotation(), marey_vec3_make(1, 1, 1.01f));
    assert_false(marey_skin_palette_rigid(&bad, 1));
    /* A stretch 1 + δ of one axis moves that column's squared length off the mean s² by
     * 4δ/3 (to first order): δ = τ/4 is a third of the tolerance in, δ = 1.5 τ twice
     * it out; the rotation's own rounding (~ε) is far below either. */
    marey_quat q = random_rotation();
    marey_mat4 in = trs(q, marey_vec3_make(1.0f + 0.25f * TAU, 1, 1));
    marey_mat4 out = trs(q, marey_vec3_make(1.0f + 1.5f * TAU, 1, 1));
    assert_true(marey_skin_palette_rigid(&in, 1));
    assert_false(marey_skin_palette_rigid(&out, 1));
    /* a shear: column 1 += k · column 0 gives c₀·c₁ = k */
    marey_mat4 sh = trs(q, uniform(1));
    marey_mat4 shear_in = sh, shear_out = sh;
    for (int r = 0; r < 3; r++) {
        shear_in.m[4 + r] += 0.5f * TAU * sh.m[r];
        shear_out.m[4 + r] += 2.0f * TAU * sh.m[r];
    }
    assert_true(marey_skin_palette_rigid(&shear_in, 1));
    assert_false(marey_skin_palette_rigid(&shear_out, 1));
    /* one bad joint among good ones, and a NaN */
    m[17] = out;
    assert_false(marey_skin_palette_rigid(m, 40));
    m[17] = id;
    m[17].m[5] = NAN;
    assert_false(marey_skin_palette_rigid(m, 40));
}

typedef struct outputs {
    float *p, *n, *t;
} outputs;

static outputs outputs_make(uint32_t n)
{
    outputs o = {calloc(n, 12), calloc(n, 12), calloc(n, 16)};
    return o;
}

static void outputs_free(outputs *o)
{
    free(o->p);
    free(o->n);
    free(o->t);
}

static marey_skin_job job_for(const mesh *m, const marey_mat4 *mats, uint32_t joint_count, outputs o,
                              marey_skin_normals normals)
{
    marey_skin_job j = mesh_job(m, mats, NULL, joint_count, o.p, o.n, o.t);
    j.normals = normals;
    return j;
}

/* test_skin.c's bounds: positions (C + 4) · 8 ε, unit normals (C + 2) · 32 ε. The
 * unnormalised normals L n have |L| ≤ 2 entries times |n| ≤ 1, sums ≤ 6 (ulp 8 ε), C + 3
 * roundings apart: inside (C + 2) · 32 ε too. */
static double tol_nrm(uint32_t C) { return (C + 2) * 32.0 * FLT_EPSILON; }

static void compare(const float *a, const float *b, size_t count, double tol, const char *what, uint32_t C)
{
    for (size_t i = 0; i < count; i++) {
        double d = fabs((double)a[i] - (double)b[i]);
        if (!(d <= tol)) fail_msg("%s C=%u float %zu: %.9g vs %.9g (tol %.3g)", what, C, i, a[i], b[i], tol);
    }
}

static bool bitwise(const float *a, const float *b, size_t count) { return !memcmp(a, b, count * sizeof(float)); }

/* The path the call takes, and validation of the field. */
static void path_taken(void **state)
{
    (void)state;
    marey_mat4 rigid[4], stretched[4];
    for (int j = 0; j < 4; j++) {
        rigid[j] = trs(random_rotation(), uniform(0.5f + frand()));
        stretched[j] = rigid[j];
    }
    stretched[2] = trs(random_rotation(), marey_vec3_make(1, 2, 1));
    mesh m = make_mesh(5, 2, 4);
    outputs o = outputs_make(5);
    marey_skin_job j = job_for(&m, rigid, 4, o, MAREY_SKIN_NORMALS_COFACTOR);
    assert_int_equal(marey_skin_lbs_normal_path(&j), MAREY_SKIN_NORMALS_COFACTOR);
    j.normals = MAREY_SKIN_NORMALS_RIGID;
    assert_int_equal(marey_skin_lbs_normal_path(&j), MAREY_SKIN_NORMALS_RIGID);
    assert_int_equal(marey_skin_validate(&j, MAREY_SKINNING_LBS, true, NULL), MAREY_OK);
    j.normals = MAREY_SKIN_NORMALS_RIGID_UNNORMALIZED;
    assert_int_equal(marey_skin_lbs_normal_path(&j), MAREY_SKIN_NORMALS_RIGID_UNNORMALIZED);
    j.matrices = stretched;
    assert_int_equal(marey_skin_lbs_normal_path(&j), MAREY_SKIN_NORMALS_COFACTOR);
    assert_int_equal(marey_skin_lbs_normal_path(NULL), MAREY_SKIN_NORMALS_COFACTOR);
    j.normals = (marey_skin_normals)3;
    marey_error e;
    assert_int_equal(marey_skin_validate(&j, MAREY_SKINNING_LBS, false, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(e.message, "normal path"));
    assert_int_equal(marey_skin_lbs_normal_path(&j), MAREY_SKIN_NORMALS_COFACTOR);
    outputs_free(&o);
    free_mesh(&m);
}

/* Every level against the scalar reference on the fast path (random rotations, uniform
 * scales 0.5..2), normalised and not, in two ranges and on two threads; and, on a palette
 * whose joints share one rotation, the fast path against the cofactor path. */
static void kernels_match(void **state)
{
    (void)state;
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    const uint32_t counts[] = {1, 2, 3, 4, 5, 8}, NJ = 40, N = 203;
    marey_mat4 rigid[40], shared[40];
    const marey_quat q = random_rotation();
    for (uint32_t j = 0; j < NJ; j++) {
        rigid[j] = trs(random_rotation(), uniform(0.5f + 1.5f * frand()));
        shared[j] = trs(q, uniform(0.5f + 1.5f * frand()));
    }
    marey_skin_pool *pool = NULL;
    assert_int_equal(marey_skin_pool_create(2, NULL, &pool, NULL), MAREY_OK);
    marey_skin_pool_set_min_work(pool, 1); /* both threads, however small the call */
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        const char *kname = marey_simd_level_name((marey_simd_level)l);
        for (size_t ci = 0; ci < sizeof counts / sizeof counts[0]; ci++) {
            const uint32_t C = counts[ci];
            mesh m = make_mesh(N, C, NJ);
            for (int mode = MAREY_SKIN_NORMALS_RIGID; mode <= MAREY_SKIN_NORMALS_RIGID_UNNORMALIZED; mode++) {
                outputs r = outputs_make(N), s = outputs_make(N), t = outputs_make(N);
                marey_skin_job jr = job_for(&m, rigid, NJ, r, (marey_skin_normals)mode);
                assert_int_equal(marey_skin_lbs_normal_path(&jr), (marey_skin_normals)mode);
                marey_skin_lbs_reference(&jr, 0, N);
                marey_skin_job js = job_for(&m, rigid, NJ, s, (marey_skin_normals)mode);
                marey_skin_lbs(&js, 0, 77);
                marey_skin_lbs(&js, 77, N);
                char what[48];
                snprintf(what, sizeof what, "%s rigid normals %d", kname, mode);
                compare(r.n, s.n, 3 * (size_t)N, tol_nrm(C), what, C);
                compare(r.p, s.p, 3 * (size_t)N, (C + 4) * 8.0 * FLT_EPSILON, what, C);
                compare(r.t, s.t, 4 * (size_t)N, tol_nrm(C), what, C);
                /* two threads: the same floats as one call */
                marey_skin_job jt = job_for(&m, rigid, NJ, t, (marey_skin_normals)mode);
                marey_skin_pool_run(pool, &jt, MAREY_SKINNING_LBS, 0, N);
                if (l == MAREY_SIMD_AVX512 || l == MAREY_SIMD_SCALAR) {
                    /* these kernels' results do not depend on the split (AVX2 leaves a
                     * range's partial block to the reference) */
                    assert_true(bitwise(s.n, t.n, 3 * (size_t)N));
                } else {
                    compare(s.n, t.n, 3 * (size_t)N, tol_nrm(C), what, C);
                }
                if (mode == MAREY_SKIN_NORMALS_RIGID_UNNORMALIZED) {
                    /* L n, not normalised: |L n| = the blended scale Σ w s for this
                     * palette's one rotation, which lies in 0.5..2 */
                    outputs u = outputs_make(N);
                    marey_skin_job ju = job_for(&m, shared, NJ, u, (marey_skin_normals)mode);
                    marey_skin_lbs(&ju, 0, N);
                    for (uint32_t v = 0; v < N; v++) {
                        double len = sqrt((double)u.n[3 * v] * u.n[3 * v] + (double)u.n[3 * v + 1] * u.n[3 * v + 1] +
                                          (double)u.n[3 * v + 2] * u.n[3 * v + 2]);
                        double sum = 0;
                        for (uint32_t k = 0; k < C; k++) {
                            const float *c0 = shared[m.joints[v * C + k]].m;
                            sum += m.weights[v * C + k] * sqrt((double)c0[0] * c0[0] + (double)c0[1] * c0[1] + (double)c0[2] * c0[2]);
                        }
                        assert_near(len, sum, 1e-5);
                    }
                    outputs_free(&u);
                }
                outputs_free(&r);
                outputs_free(&s);
                outputs_free(&t);
            }
            /* One rotation shared by every joint: L = (Σ w s) R, so L n and cof(L) n have
             * one direction and the fast path is the cofactor path within the bounds. */
            outputs g = outputs_make(N), f = outputs_make(N);
            marey_skin_job jg = job_for(&m, shared, NJ, g, MAREY_SKIN_NORMALS_COFACTOR);
            marey_skin_job jf = job_for(&m, shared, NJ, f, MAREY_SKIN_NORMALS_RIGID);
            marey_skin_lbs(&jg, 0, N);
            marey_skin_lbs(&jf, 0, N);
            char what[48];
            snprintf(what, sizeof what, "%s shared rotation", kname);
            compare(g.n, f.n, 3 * (size_t)N, tol_nrm(C), what, C);
            assert_true(bitwise(g.p, f.p, 3 * (size_t)N)); /* positions and tangents untouched */
            assert_true(bitwise(g.t, f.t, 4 * (size_t)N));
            outputs_free(&g);
            outputs_free(&f);
            free_mesh(&m);
        }
    }
    marey_skin_pool_destroy(pool);
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
    if (top < mareyi_simd_level_built())
        MAREY_SKIP("this CPU runs up to %s: the wider kernels built here are not tested", marey_simd_level_name(top));
}

/* Palettes the test refuses (a joint just outside the tolerance, a mirror, a non-uniform
 * scale) give the cofactor path's floats exactly, at every level, though the job asks
 * for the fast path; one just inside takes the fast path. */
static void refused_palettes_general(void **state)
{
    (void)state;
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    const uint32_t NJ = 12, N = 99, C = 4;
    marey_mat4 base[12];
    for (uint32_t j = 0; j < NJ; j++) base[j] = trs(random_rotation(), uniform(0.5f + frand()));
    marey_quat q = random_rotation();
    const marey_mat4 refused[3] = {
        trs(q, marey_vec3_make(1.0f + 1.5f * TAU, 1, 1)), /* just outside */
        trs(q, marey_vec3_make(1, -1, 1)),                /* a mirror */
        trs(q, marey_vec3_make(1, 1, 1.5f)),              /* non-uniform */
    };
    mesh m = make_mesh(N, C, NJ);
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        for (int r = 0; r < 4; r++) {
            marey_mat4 pal[12];
            memcpy(pal, base, sizeof pal);
            pal[5] = r < 3 ? refused[r] : trs(q, marey_vec3_make(1.0f + 0.25f * TAU, 1, 1)); /* r = 3: just inside */
            outputs g = outputs_make(N), f = outputs_make(N), ref = outputs_make(N);
            marey_skin_job jg = job_for(&m, pal, NJ, g, MAREY_SKIN_NORMALS_COFACTOR);
            marey_skin_job jf = job_for(&m, pal, NJ, f, MAREY_SKIN_NORMALS_RIGID);
            marey_skin_lbs(&jg, 0, N);
            marey_skin_lbs(&jf, 0, N);
            if (r < 3) {
                assert_int_equal(marey_skin_lbs_normal_path(&jf), MAREY_SKIN_NORMALS_COFACTOR);
                assert_true(bitwise(g.n, f.n, 3 * (size_t)N));
            } else {
                assert_int_equal(marey_skin_lbs_normal_path(&jf), MAREY_SKIN_NORMALS_RIGID);
                marey_skin_job jr = job_for(&m, pal, NJ, ref, MAREY_SKIN_NORMALS_RIGID);
                marey_skin_lbs_reference(&jr, 0, N);
                compare(ref.n, f.n, 3 * (size_t)N, tol_nrm(C), "just inside", C);
                /* random rotations blend: the fast path is not the cofactor path */
                assert_false(bitwise(g.n, f.n, 3 * (size_t)N));
            }
            assert_true(bitwise(g.p, f.p, 3 * (size_t)N));
            outputs_free(&g);
            outputs_free(&f);
            outputs_free(&ref);
        }
    }
    free_mesh(&m);
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
    if (top < mareyi_simd_level_built())
        MAREY_SKIP("this CPU runs up to %s: the wider kernels built here are not tested", marey_simd_level_name(top));
}

/* Where rotations differ the fast path is LBS's classical normal, not the cofactor one:
 * joints at 0° and 90° about z, weights ½ ½, give L = R₄₅ diag(√½, √½, 1), and the normal
 * at 45° between the plane and the axis moves by atan √2 − atan √½ = asin ⅓ = 19.47°
 * (the largest for this L), the figure marey/skin.h states. */
static void blend_deviation(void **state)
{
    (void)state;
    marey_mat4 pal[2] = {marey_mat4_identity(),
                         marey_mat4_from_quat(marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 1.5707963f))};
    const uint16_t joints[2] = {0, 1};
    const float weights[2] = {0.5f, 0.5f};
    const float pos[3] = {0, 0, 0};
    const float nrm[3] = {0.70710678f, 0, 0.70710678f};
    float op[3], cof[3], fast[3];
    marey_skin_job j = {0};
    j.vertex_count = 1;
    j.influence_count = 2;
    j.joints = joints;
    j.weights = weights;
    j.joint_count = 2;
    j.matrices = pal;
    j.in_positions = pos;
    j.in_normals = nrm;
    j.out_positions = op;
    j.out_normals = cof;
    marey_skin_lbs(&j, 0, 1);
    j.out_normals = fast;
    j.normals = MAREY_SKIN_NORMALS_RIGID;
    marey_skin_lbs(&j, 0, 1);
    /* cofactor: in-plane part scaled by 1/√½ relative to z, fast path: by √½ */
    marey_vec3 ec = marey_vec3_normalize(marey_vec3_make(0.5f, 0.5f, 0.5f));
    marey_vec3 ef = marey_vec3_normalize(marey_vec3_make(0.5f, 0.5f, 1.0f));
    for (int c = 0; c < 3; c++) {
        assert_near(cof[c], (&ec.x)[c], 1e-6);
        assert_near(fast[c], (&ef.x)[c], 1e-6);
    }
    double dot = (double)cof[0] * fast[0] + (double)cof[1] * fast[1] + (double)cof[2] * fast[2];
    assert_near(acos(dot), asin(1.0 / 3.0), 1e-5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(palette_test),
        cmocka_unit_test(path_taken),
        cmocka_unit_test(kernels_match),
        cmocka_unit_test(refused_palettes_general),
        cmocka_unit_test(blend_deviation),
    };
    return marey_test_run(tests, NULL, NULL);
}
