/* Forward kinematics: the lecture's product by hand, hierarchies with non-joint nodes and
 * two skins, and the SIMD kernels against the scalar reference. */
#include "test_common.h"

#include "fk_internal.h"
#include "marey/kinematics.h"

#include <stdlib.h>
#include <string.h>

/* ---- explicit double-precision 4x4 matrices (column-major, like marey_mat4) ---------- */
typedef struct dmat4 { double m[16]; } dmat4;

static dmat4 d_identity(void)
{
    dmat4 r = {{0}};
    r.m[0] = r.m[5] = r.m[10] = r.m[15] = 1;
    return r;
}
static dmat4 d_mul(dmat4 a, dmat4 b)
{
    dmat4 r;
    for (int c = 0; c < 4; c++)
        for (int i = 0; i < 4; i++) {
            double s = 0;
            for (int k = 0; k < 4; k++) s += a.m[k * 4 + i] * b.m[c * 4 + k];
            r.m[c * 4 + i] = s;
        }
    return r;
}
static dmat4 d_translate(double x, double y, double z)
{
    dmat4 r = d_identity();
    r.m[12] = x, r.m[13] = y, r.m[14] = z;
    return r;
}
static dmat4 d_scale(double x, double y, double z)
{
    dmat4 r = d_identity();
    r.m[0] = x, r.m[5] = y, r.m[10] = z;
    return r;
}
/* The textbook rotation matrices, written out entry by entry. */
static dmat4 d_rot_x(double a)
{
    dmat4 r = d_identity();
    r.m[5] = cos(a), r.m[6] = sin(a), r.m[9] = -sin(a), r.m[10] = cos(a);
    return r;
}
static dmat4 d_rot_y(double a)
{
    dmat4 r = d_identity();
    r.m[0] = cos(a), r.m[2] = -sin(a), r.m[8] = sin(a), r.m[10] = cos(a);
    return r;
}
static dmat4 d_rot_z(double a)
{
    dmat4 r = d_identity();
    r.m[0] = cos(a), r.m[1] = sin(a), r.m[4] = -sin(a), r.m[5] = cos(a);
    return r;
}
static marey_quat q_axis(int axis, float a)
{
    marey_quat q = {0, 0, 0, cosf(a / 2)};
    float s = sinf(a / 2);
    if (axis == 0) q.x = s;
    if (axis == 1) q.y = s;
    if (axis == 2) q.z = s;
    return q;
}
static marey_transform trs(float tx, float ty, float tz, marey_quat q, float sx, float sy, float sz)
{
    marey_transform t = {{tx, ty, tz}, q, {sx, sy, sz}};
    return t;
}
static void assert_mat_near(const marey_mat4 *a, const dmat4 *b, double tol)
{
    for (int i = 0; i < 16; i++) assert_near(a->m[i], b->m[i], tol);
}

/* f(Θ) = R1(θ1) T1 R2(θ2) T2 R3(θ3) M0 (the lecture's forward kinematics): joint 0 at
 * the origin rotates about Z, joint 1 sits at T1 and rotates about Y, joint 2 at T2
 * about X, and the end effector M0 is an offset in joint 2's frame (a fourth joint). */
static void test_arm_matches_lecture_product(void **state)
{
    (void)state;
    const float th1 = 0.7f, th2 = -0.4f, th3 = 1.1f;
    int32_t parents[4] = {-1, 0, 1, 2};
    marey_transform rest[4] = {
        trs(0, 0, 0, q_axis(2, th1), 1, 1, 1),
        trs(2, 0, 0, q_axis(1, th2), 1, 1, 1),
        trs(0, 1.5f, 0, q_axis(0, th3), 1, 1, 1),
        trs(0, 0, 1, marey_quat_identity(), 1, 1, 1),
    };
    marey_skeleton sk = {4, parents, NULL, rest, NULL};
    marey_mat4 model[4];
    /* at every SIMD level this CPU and build run */
    const marey_simd_level old = marey_get_simd_level();
    for (int l = MAREY_SIMD_SCALAR; l <= (int)marey_simd_level_detected(); l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        marey_fk_local_to_model(&sk, rest, NULL, 0, 4, model);
        assert_int_equal(marey_set_simd_level(old), MAREY_OK);
        dmat4 m = d_rot_z(th1);
        /* 1e-6: entries are at most ~4.5; four float products and float cos/sin of the
         * half angles put the error at a few ulps (ulp(4) = 4.8e-7). */
        assert_mat_near(&model[0], &m, 1e-6);
        m = d_mul(m, d_mul(d_translate(2, 0, 0), d_rot_y(th2)));
        assert_mat_near(&model[1], &m, 1e-6);
        m = d_mul(m, d_mul(d_translate(0, 1.5, 0), d_rot_x(th3)));
        assert_mat_near(&model[2], &m, 2e-6);
        m = d_mul(m, d_translate(0, 0, 1)); /* M0 */
        assert_mat_near(&model[3], &m, 2e-6);
        /* The end effector's position is the last column. */
        dmat4 e = d_mul(d_mul(d_mul(d_mul(d_mul(d_rot_z(th1), d_translate(2, 0, 0)), d_rot_y(th2)),
                                    d_mul(d_translate(0, 1.5, 0), d_rot_x(th3))),
                              d_translate(0, 0, 1)),
                        d_identity());
        assert_near(model[3].m[12], e.m[12], 2e-6);
        assert_near(model[3].m[13], e.m[13], 2e-6);
        assert_near(model[3].m[14], e.m[14], 2e-6);
    }
}

/* A joint's local matrix is T R S (scale first), with non-uniform scale, under a root
 * matrix that is not affine-trivial. */
static void test_trs_order_and_root(void **state)
{
    (void)state;
    int32_t parents[2] = {-1, 0};
    marey_transform local[2] = {
        trs(1, 2, 3, q_axis(1, 0.5f), 2, 0.5f, 3),
        trs(-1, 0.25f, 4, q_axis(0, -1.2f), 1.5f, 1, 0.75f),
    };
    marey_skeleton sk = {2, parents, NULL, local, NULL};
    dmat4 droot = d_mul(d_translate(10, -5, 2), d_mul(d_rot_z(0.3), d_scale(1, 2, 1)));
    marey_mat4 root;
    for (int i = 0; i < 16; i++) root.m[i] = (float)droot.m[i];
    dmat4 m0 = d_mul(droot, d_mul(d_translate(1, 2, 3), d_mul(d_rot_y(0.5), d_scale(2, 0.5, 3))));
    dmat4 m1 = d_mul(m0, d_mul(d_translate(-1, 0.25, 4), d_mul(d_rot_x(-1.2), d_scale(1.5, 1, 0.75))));
    /* at every SIMD level this CPU and build run */
    const marey_simd_level old = marey_get_simd_level();
    for (int l = MAREY_SIMD_SCALAR; l <= (int)marey_simd_level_detected(); l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        marey_mat4 model[2];
        marey_fk_local_to_model(&sk, local, &root, 0, 2, model);
        assert_int_equal(marey_set_simd_level(old), MAREY_OK);
        /* Entries up to ~30: 2e-5 is ~10 ulps there. */
        assert_mat_near(&model[0], &m0, 2e-5);
        assert_mat_near(&model[1], &m1, 2e-5);
    }
}

static dmat4 d_inverse(const marey_mat4 *m)
{
    /* General inverse by Gauss-Jordan in double (the test's own, independent of marey). */
    double a[4][8];
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) {
            a[r][c] = m->m[c * 4 + r];
            a[r][c + 4] = r == c;
        }
    for (int c = 0; c < 4; c++) {
        int piv = c;
        for (int r = c + 1; r < 4; r++)
            if (fabs(a[r][c]) > fabs(a[piv][c])) piv = r;
        for (int k = 0; k < 8; k++) {
            double t = a[c][k];
            a[c][k] = a[piv][k];
            a[piv][k] = t;
        }
        double d = a[c][c];
        for (int k = 0; k < 8; k++) a[c][k] /= d;
        for (int r = 0; r < 4; r++)
            if (r != c) {
                double f = a[r][c];
                for (int k = 0; k < 8; k++) a[r][k] -= f * a[c][k];
            }
    }
    dmat4 out;
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) out.m[c * 4 + r] = a[r][c + 4];
    return out;
}

/* glTF-style: nodes 0 (armature, not a joint) and 1 (the mesh node, not a joint) in the
 * same hierarchy as the joints 2..5; skin A = {hip, spine, head}, skin B = {leg, hip}
 * (another order, sharing the hip). */
static void test_hierarchy_with_two_skins(void **state)
{
    (void)state;
    int32_t parents[6] = {-1, 0, 0, 2, 3, 2};
    marey_transform rest[6] = {
        trs(0, 0, 0, q_axis(0, -1.5707963f), 0.01f, 0.01f, 0.01f), /* a Z-up, cm armature */
        trs(0, 0, 0, marey_quat_identity(), 1, 1, 1),              /* mesh node */
        trs(0, 100, 0, q_axis(1, 0.2f), 1, 1, 1),                  /* hip */
        trs(0, 20, 0, q_axis(0, 0.1f), 1, 1, 1),                   /* spine */
        trs(0, 30, 0, marey_quat_identity(), 1.2f, 1.2f, 1.2f),    /* head */
        trs(10, -50, 0, q_axis(2, 0.05f), 1, 1, 1),                /* leg */
    };
    marey_skeleton sk = {6, parents, NULL, rest, NULL};
    marey_mat4 bind[6];
    marey_fk_local_to_model(&sk, rest, NULL, 0, 6, bind);
    uint32_t skin_a[3] = {2, 3, 4}, skin_b[2] = {5, 2};
    marey_mat4 ibm_a[3], ibm_b[2], out_a[3], out_b[2];
    for (int k = 0; k < 3; k++) {
        dmat4 inv = d_inverse(&bind[skin_a[k]]);
        for (int i = 0; i < 16; i++) ibm_a[k].m[i] = (float)inv.m[i];
    }
    for (int k = 0; k < 2; k++) {
        dmat4 inv = d_inverse(&bind[skin_b[k]]);
        for (int i = 0; i < 16; i++) ibm_b[k].m[i] = (float)inv.m[i];
    }
    /* At the bind pose every skinning matrix is the identity. */
    dmat4 id = d_identity();
    marey_fk_skin_matrices(bind, skin_a, ibm_a, 3, out_a);
    marey_fk_skin_matrices(bind, skin_b, ibm_b, 2, out_b);
    /* 1e-5: world entries are ~1 (scale 0.01 × 100 cm), the float inverse is rounded. */
    for (int k = 0; k < 3; k++) assert_mat_near(&out_a[k], &id, 1e-5);
    for (int k = 0; k < 2; k++) assert_mat_near(&out_b[k], &id, 1e-5);

    /* Bend the spine: the head's and spine's skinning matrices change, by the exact
     * product model · IBM; the hip and leg do not. */
    marey_transform pose[6];
    memcpy(pose, rest, sizeof pose);
    pose[3].rotation = q_axis(2, 0.6f);
    marey_mat4 model[6];
    marey_fk_local_to_model(&sk, pose, NULL, 0, 6, model);
    marey_fk_skin_matrices(model, skin_a, ibm_a, 3, out_a);
    marey_fk_skin_matrices(model, skin_b, ibm_b, 2, out_b);
    dmat4 world_head = d_identity();
    /* The head's world matrix by hand: armature · hip · spine(posed) · head. */
    world_head = d_mul(d_rot_x(-1.5707963), d_scale(0.01, 0.01, 0.01));
    world_head = d_mul(world_head, d_mul(d_translate(0, 100, 0), d_rot_y(0.2)));
    world_head = d_mul(world_head, d_mul(d_translate(0, 20, 0), d_rot_z(0.6)));
    world_head = d_mul(world_head, d_mul(d_translate(0, 30, 0), d_scale(1.2, 1.2, 1.2)));
    dmat4 ibm_head;
    for (int i = 0; i < 16; i++) ibm_head.m[i] = ibm_a[2].m[i];
    dmat4 expect = d_mul(world_head, ibm_head);
    assert_mat_near(&out_a[2], &expect, 1e-5);
    assert_mat_near(&out_b[0], &id, 1e-5); /* leg */
    assert_mat_near(&out_b[1], &id, 1e-5); /* hip */
    /* The non-joint mesh node is computed too (its world matrix is the armature's). */
    dmat4 arm = d_mul(d_rot_x(-1.5707963), d_scale(0.01, 0.01, 0.01));
    assert_mat_near(&model[1], &arm, 1e-6);
}

/* Splitting the joints into ranges gives the same result as one call. */
static void test_ranges(void **state)
{
    (void)state;
    enum { N = 37 };
    int32_t parents[N];
    marey_transform local[N];
    srand(5);
    for (int i = 0; i < N; i++) {
        parents[i] = i == 0 ? -1 : rand() % i;
        float a = (float)rand() / RAND_MAX * 6.28f;
        local[i] = trs((float)(rand() % 7) - 3, 1, 0.5f, q_axis(i % 3, a), 1, 1.1f, 0.9f);
    }
    marey_skeleton sk = {N, parents, NULL, local, NULL};
    marey_mat4 a[N], b[N];
    marey_fk_local_to_model(&sk, local, NULL, 0, N, a);
    marey_fk_local_to_model(&sk, local, NULL, 0, 11, b);
    marey_fk_local_to_model(&sk, local, NULL, 11, 12, b);
    marey_fk_local_to_model(&sk, local, NULL, 12, N, b);
    assert_memory_equal(a, b, sizeof a);
    /* end past the count is clamped; an empty range writes nothing. */
    marey_fk_local_to_model(&sk, local, NULL, 5, 5, NULL);
    marey_fk_local_to_model(&sk, local, NULL, 0, 1000, b);
    assert_memory_equal(a, b, sizeof a);
}

static float frand(float lo, float hi) { return lo + (hi - lo) * (float)rand() / (float)RAND_MAX; }

/* Column-wise relative closeness of two model-matrix arrays. */
static void assert_models_near(const marey_mat4 *got, const marey_mat4 *ref, int begin, int n, double rel)
{
    for (int i = begin; i < n; i++)
        for (int c = 0; c < 4; c++) {
            double mag = 1.0;
            for (int k = 0; k < 4; k++) mag = fmax(mag, fabs(ref[i].m[c * 4 + k]));
            for (int k = 0; k < 4; k++) assert_near(got[i].m[c * 4 + k], ref[i].m[c * 4 + k], rel * mag);
        }
}

/* The kernels of every SIMD level this CPU and build run (behind marey_fk_local_to_model
 * and marey_fk_skin_matrices) against the scalar reference on a random 1000-joint tree; a
 * scalar-only build checks the dispatch at the scalar level. */
static void test_simd_matches_scalar(void **state)
{
    (void)state;
    enum { N = 1003 }; /* not a multiple of 8: the tail batch is exercised */
    int32_t *parents = malloc(N * sizeof *parents);
    marey_transform *local = malloc(N * sizeof *local);
    marey_mat4 *a = malloc(N * sizeof *a);
    /* 64-byte aligned (one store a joint at AVX-512) and 16 bytes off (four stores) */
    marey_mat4 *c64 = aligned_alloc(64, (N + 1) * sizeof *c64);
    assert_non_null(parents);
    assert_non_null(local);
    assert_non_null(a);
    assert_non_null(c64);
    srand(42);
    for (int i = 0; i < N; i++) {
        /* Mostly chains (parent = i-1, the register path) and random earlier parents. */
        parents[i] = i == 0 ? -1 : (rand() % 3 == 0 ? i - 1 : rand() % i);
        if (i > 0 && rand() % 50 == 0) parents[i] = -1;
        marey_quat q = marey_quat_normalize(
            marey_quat_make(frand(-1, 1), frand(-1, 1), frand(-1, 1), frand(-1, 1)));
        local[i] = trs(frand(-1, 1), frand(-1, 1), frand(-1, 1), q, frand(0.8f, 1.25f),
                       frand(0.8f, 1.25f), frand(0.8f, 1.25f));
    }
    marey_skeleton sk = {N, parents, NULL, local, NULL};
    marey_mat4 root = {{0.5f, 0.1f, 0, 0, -0.1f, 0.5f, 0, 0, 0, 0, 0.5f, 0, 3, 4, 5, 1}};
    enum { S = 77 };
    uint32_t joints[S];
    marey_mat4 ibm[S], sa[S], sb[S];
    for (int k = 0; k < S; k++) {
        joints[k] = (uint32_t)(rand() % N);
        for (int i = 0; i < 16; i++) ibm[k].m[i] = frand(-1, 1);
    }
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        print_message("level %s\n", marey_simd_level_name((marey_simd_level)l));
        for (int r = 0; r < 2; r++) {
            const marey_mat4 *rp = r ? &root : NULL;
            mareyi_fk_local_to_model_scalar(parents, local, rp, 0, N, a);
            for (int off = 0; off < 2; off++) {
                marey_mat4 *cm = off ? (marey_mat4 *)(void *)((char *)c64 + 16) : c64;
                marey_fk_local_to_model(&sk, local, rp, 0, N, cm);
                /* The SIMD kernels differ from the reference only by FMA contraction (one
                 * rounding instead of two per product) and summation order. Errors compound
                 * down the tree, so the bound is relative to the column's size: 1e-5 ≈ 80
                 * ulps, a depth of ~50 joints of a few ulps each. */
                assert_models_near(cm, a, 0, N, 1e-5);
            }
        }
        /* Skinning matrices, with `out` a separate array. */
        mareyi_fk_skin_matrices_scalar(a, joints, ibm, S, sa);
        marey_fk_skin_matrices(a, joints, ibm, S, sb);
        for (int k = 0; k < S; k++)
            for (int i = 0; i < 16; i++) {
                /* Sums of 4 products of entries up to ~|model| · 1: 1e-5 relative. */
                double mag = 1.0;
                for (int j = 0; j < 16; j++) mag = fmax(mag, fabs(a[joints[k]].m[j]));
                assert_near(sb[k].m[i], sa[k].m[i], 1e-5 * mag);
            }
        /* No inverse binds: the model matrices themselves. */
        marey_fk_skin_matrices(a, joints, NULL, S, sb);
        for (int k = 0; k < S; k++) assert_memory_equal(&sb[k], &a[joints[k]], sizeof sb[k]);
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
    free(parents);
    free(local);
    free(a);
    free(c64);
}

/* Ranges that end on a whole batch of 8 joints, in arrays allocated to the exact size (so
 * that the sanitizers see any read past the last transform): the SIMD kernels read the
 * last batch's transforms without running past the array, and agree with the scalar
 * reference as in test_simd_matches_scalar; at every level this CPU and build run. */
static void test_simd_exact_batches(void **state)
{
    (void)state;
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int N = 8; N <= 24; N += 8) {
        int32_t *parents = malloc((size_t)N * sizeof *parents);
        marey_transform *local = malloc((size_t)N * sizeof *local);
        marey_mat4 *a = malloc((size_t)N * sizeof *a), *b = malloc((size_t)N * sizeof *b);
        assert_non_null(parents);
        assert_non_null(local);
        assert_non_null(a);
        assert_non_null(b);
        srand(9 + (unsigned)N);
        for (int i = 0; i < N; i++) {
            parents[i] = i == 0 ? -1 : (i % 2 ? i - 1 : rand() % i);
            marey_quat q = marey_quat_normalize(
                marey_quat_make(frand(-1, 1), frand(-1, 1), frand(-1, 1), frand(-1, 1)));
            local[i] = trs(frand(-1, 1), frand(-1, 1), frand(-1, 1), q, frand(0.8f, 1.25f),
                           frand(0.8f, 1.25f), frand(0.8f, 1.25f));
        }
        marey_skeleton sk = {(uint32_t)N, parents, NULL, local, NULL};
        marey_mat4 root = {{0.5f, 0.1f, 0, 0, -0.1f, 0.5f, 0, 0, 0, 0, 0.5f, 0, 3, 4, 5, 1}};
        for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
            assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
            mareyi_fk_local_to_model_scalar(parents, local, NULL, 0, (uint32_t)N, a);
            marey_fk_local_to_model(&sk, local, NULL, 0, (uint32_t)N, b);
            /* Shallow trees (depth <= 24): the 1e-5 relative bound of test_simd_matches_scalar. */
            for (int i = 0; i < N; i++)
                for (int k = 0; k < 16; k++) assert_near(b[i].m[k], a[i].m[k], 1e-5 * fmax(1.0, fabs(a[i].m[k])));
            /* A range starting inside a batch, with a root. */
            mareyi_fk_local_to_model_scalar(parents, local, &root, 3, (uint32_t)N, a);
            marey_fk_local_to_model(&sk, local, &root, 3, (uint32_t)N, b);
            for (int i = 3; i < N; i++)
                for (int k = 0; k < 16; k++) assert_near(b[i].m[k], a[i].m[k], 1e-5 * fmax(1.0, fabs(a[i].m[k])));
        }
        free(parents);
        free(local);
        free(a);
        free(b);
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_arm_matches_lecture_product),
        cmocka_unit_test(test_trs_order_and_root),
        cmocka_unit_test(test_hierarchy_with_two_skins),
        cmocka_unit_test(test_ranges),
        cmocka_unit_test(test_simd_matches_scalar),
        cmocka_unit_test(test_simd_exact_batches),
    };
    return marey_test_run(tests, NULL, NULL);
}
