/* Free-form deformation: linear precision (identity at rest), translation and affine
 * invariance, B-spline locality, non-orthogonal axes, points outside, the Jacobian against
 * finite differences, AVX2 against the reference, validation and the lattice file. */
#include "test_common.h"

#include "marey/formats.h"
#include "marey/deform.h"

#include <stdlib.h>
#include <string.h>

static uint64_t rng = 0x243F6A8885A308D3ull;
static float frand(float lo, float hi)
{
    rng = rng * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (hi - lo) * (float)((rng >> 40) & 0xFFFFFF) / 16777216.0f;
}

static void assert_vec_near(marey_vec3 a, marey_vec3 b, double tol)
{
    assert_near(a.x, b.x, tol);
    assert_near(a.y, b.y, tol);
    assert_near(a.z, b.z, tol);
}

/* A sheared, non-orthogonal lattice with its rest points in `ctrl`. */
static marey_lattice skew_lattice(marey_lattice_basis basis, uint32_t nx, uint32_t ny, uint32_t nz, marey_vec3 *ctrl)
{
    marey_lattice L;
    memset(&L, 0, sizeof L);
    L.basis = basis;
    L.origin = marey_vec3_make(-1, -0.5f, 0.25f);
    L.axes[0] = marey_vec3_make(2, 0.3f, 0);
    L.axes[1] = marey_vec3_make(0.5f, 1.5f, 0.2f);
    L.axes[2] = marey_vec3_make(-0.3f, 0.4f, 1.8f);
    L.points[0] = nx, L.points[1] = ny, L.points[2] = nz;
    L.control = ctrl;
    for (uint32_t k = 0; k < nz; k++)
        for (uint32_t j = 0; j < ny; j++)
            for (uint32_t i = 0; i < nx; i++) ctrl[i + nx * (j + ny * k)] = marey_lattice_rest_point(&L, i, j, k);
    return L;
}

static marey_vec3 inside_point(const marey_lattice *L)
{
    marey_vec3 p = L->origin;
    p = marey_vec3_add(p, marey_vec3_scale(L->axes[0], frand(0, 1)));
    p = marey_vec3_add(p, marey_vec3_scale(L->axes[1], frand(0, 1)));
    return marey_vec3_add(p, marey_vec3_scale(L->axes[2], frand(0, 1)));
}

static marey_vec3 ffd1(const marey_lattice *L, marey_vec3 p)
{
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_FFD);
    d.lattice = L;
    float in[3] = {p.x, p.y, p.z}, out[3];
    marey_deform_vertices v = {1, in, 0, out, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(&d, 1, &v, 0, 1, NULL), MAREY_OK);
    return marey_vec3_make(out[0], out[1], out[2]);
}

/* Float evaluation of O(1) coordinates: ~1e-7 rounding per operation, a few dozen
 * operations. 1e-5 is far below any real deformation error. */
#define TOL 1e-5

static void test_local_coordinates_non_orthogonal(void **state)
{
    (void)state;
    marey_vec3 ctrl[8];
    marey_lattice L = skew_lattice(MAREY_LATTICE_BERNSTEIN, 2, 2, 2, ctrl);
    marey_vec3 p = marey_vec3_add(L.origin, marey_vec3_add(marey_vec3_scale(L.axes[0], 0.2f),
                                                           marey_vec3_add(marey_vec3_scale(L.axes[1], 0.3f),
                                                                          marey_vec3_scale(L.axes[2], 0.4f))));
    /* The cross-product formula recovers (s, t, u) even though S, T, U are not orthogonal
     * (projecting on the axes, the lecture's orthogonal shortcut, would not). */
    assert_vec_near(marey_lattice_local(&L, p), marey_vec3_make(0.2f, 0.3f, 0.4f), 1e-6);
    assert_int_equal(marey_lattice_validate(&L, NULL), MAREY_OK);
}

static void test_identity_at_rest(void **state)
{
    (void)state;
    marey_vec3 ctrl[8 * 8 * 8];
    struct { marey_lattice_basis b; uint32_t n[3]; uint32_t deg; } cases[] = {
        {MAREY_LATTICE_BERNSTEIN, {2, 2, 2}, 0}, {MAREY_LATTICE_BERNSTEIN, {4, 4, 4}, 0},
        {MAREY_LATTICE_BERNSTEIN, {3, 5, 6}, 0}, {MAREY_LATTICE_BSPLINE, {7, 5, 8}, 0},
        {MAREY_LATTICE_BSPLINE, {6, 6, 6}, 2},   {MAREY_LATTICE_BSPLINE, {3, 4, 5}, 3},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        marey_lattice L = skew_lattice(cases[c].b, cases[c].n[0], cases[c].n[1], cases[c].n[2], ctrl);
        /* The rest points depend on the degree (Greville abscissae): recompute them. */
        for (int a = 0; a < 3; a++) L.degree[a] = cases[c].deg;
        for (uint32_t k = 0; k < L.points[2]; k++)
            for (uint32_t j = 0; j < L.points[1]; j++)
                for (uint32_t i = 0; i < L.points[0]; i++)
                    ctrl[i + L.points[0] * (j + L.points[1] * k)] = marey_lattice_rest_point(&L, i, j, k);
        for (int t = 0; t < 50; t++) {
            marey_vec3 p = inside_point(&L);
            /* Linear precision: Σ ξ_i B_i(s) = s (Bernstein, and B-splines with Greville
             * abscissae), so the rest lattice is the identity. */
            assert_vec_near(ffd1(&L, p), p, TOL);
            marey_mat3 J;
            marey_lattice_eval(&L, p, &J);
            for (int e = 0; e < 9; e++) assert_near(J.m[e], (e % 4 == 0) ? 1.0 : 0.0, 1e-4);
        }
    }
}

static void test_translation_and_affine(void **state)
{
    (void)state;
    for (int basis = 0; basis < 2; basis++) {
        marey_vec3 ctrl[5 * 4 * 6], moved[5 * 4 * 6];
        marey_lattice L = skew_lattice((marey_lattice_basis)basis, 5, 4, 6, ctrl);
        marey_lattice M = L;
        M.control = moved;
        /* Translation: the bases sum to 1 (partition of unity). */
        marey_vec3 t = marey_vec3_make(0.3f, -1.2f, 2.0f);
        for (int i = 0; i < 5 * 4 * 6; i++) moved[i] = marey_vec3_add(ctrl[i], t);
        for (int k = 0; k < 30; k++) {
            marey_vec3 p = inside_point(&L);
            assert_vec_near(ffd1(&M, p), marey_vec3_add(p, t), TOL);
        }
        /* Affine: X' = A X + b on the control points gives A p + b for every p. */
        float A[9] = {1.1f, 0.2f, -0.1f, 0.3f, 0.9f, 0.05f, -0.2f, 0.1f, 1.3f};
        marey_vec3 b = marey_vec3_make(-0.4f, 0.6f, 0.1f);
        marey_mat3 Am;
        memcpy(Am.m, A, sizeof A);
        for (int i = 0; i < 5 * 4 * 6; i++) moved[i] = marey_vec3_add(marey_mat3_mul_vec3(Am, ctrl[i]), b);
        for (int k = 0; k < 30; k++) {
            marey_vec3 p = inside_point(&L);
            assert_vec_near(ffd1(&M, p), marey_vec3_add(marey_mat3_mul_vec3(Am, p), b), 2 * TOL);
            marey_mat3 J;
            marey_lattice_eval(&M, p, &J);
            for (int e = 0; e < 9; e++) assert_near(J.m[e], A[e], 1e-4);
        }
    }
}

static void test_bspline_locality(void **state)
{
    (void)state;
    enum { N = 8 };
    marey_vec3 ctrl[N * N * N];
    marey_lattice L = skew_lattice(MAREY_LATTICE_BSPLINE, N, N, N, ctrl);
    /* Cubic, 8 points: knots 0,0,0,0, 1/5 .. 4/5, 1,1,1,1. Point (1, 1, 1) is supported on
     * knots t1 .. t5, i.e. s, t, u in [0, 2/5). */
    ctrl[1 + N * (1 + N * 1)] = marey_vec3_add(ctrl[1 + N * (1 + N * 1)], marey_vec3_make(0.5f, 0.5f, -0.5f));
    int far = 0, near = 0;
    for (int k = 0; k < 400; k++) {
        marey_vec3 p = inside_point(&L);
        marey_vec3 stu = marey_lattice_local(&L, p);
        marey_vec3 q = ffd1(&L, p);
        if (stu.x > 0.41f || stu.y > 0.41f || stu.z > 0.41f) {
            assert_vec_near(q, p, TOL); /* outside the support: unmoved */
            far++;
        } else if (stu.x < 0.3f && stu.y < 0.3f && stu.z < 0.3f && stu.x > 0.05f && stu.y > 0.05f &&
                   stu.z > 0.05f) {
            assert_true(marey_vec3_distance(q, p) > 1e-6); /* inside: moved */
            near++;
        }
    }
    assert_true(far > 100 && near > 0);
    /* Bernstein has no locality: the same move shifts a far corner. */
    marey_vec3 bctrl[N * N * N];
    marey_lattice B = skew_lattice(MAREY_LATTICE_BERNSTEIN, N, N, N, bctrl);
    bctrl[1 + N * (1 + N * 1)] = marey_vec3_add(bctrl[1 + N * (1 + N * 1)], marey_vec3_make(50, 50, -50));
    marey_vec3 p = marey_vec3_add(B.origin, marey_vec3_scale(marey_vec3_add(B.axes[0], marey_vec3_add(B.axes[1], B.axes[2])), 0.5f));
    assert_true(marey_vec3_distance(ffd1(&B, p), p) > 1e-3); /* (7/128)³ · 87 ≈ 0.014 */
}

static void test_outside(void **state)
{
    (void)state;
    marey_vec3 ctrl[4 * 4 * 4];
    marey_lattice L = skew_lattice(MAREY_LATTICE_BERNSTEIN, 4, 4, 4, ctrl);
    marey_vec3 t = marey_vec3_make(1, 2, 3);
    for (int i = 0; i < 64; i++) ctrl[i] = marey_vec3_add(ctrl[i], t);
    marey_vec3 out = marey_vec3_add(L.origin, marey_vec3_scale(L.axes[0], 1.5f));
    marey_vec3 in = marey_vec3_add(L.origin, marey_vec3_scale(marey_vec3_add(L.axes[0], marey_vec3_add(L.axes[1], L.axes[2])), 0.5f));
    /* KEEP: points outside are left exactly where they are. */
    marey_vec3 q = ffd1(&L, out);
    assert_true(q.x == out.x && q.y == out.y && q.z == out.z);
    assert_vec_near(ffd1(&L, in), marey_vec3_add(in, t), TOL);
    /* EXTRAPOLATE: the polynomial continues; a translated lattice translates everything. */
    L.outside = MAREY_LATTICE_OUTSIDE_EXTRAPOLATE;
    assert_vec_near(ffd1(&L, out), marey_vec3_add(out, t), 1e-4);
    marey_vec3 bctrl[6 * 6 * 6];
    marey_lattice B = skew_lattice(MAREY_LATTICE_BSPLINE, 6, 6, 6, bctrl);
    for (int i = 0; i < 216; i++) bctrl[i] = marey_vec3_add(bctrl[i], t);
    B.outside = MAREY_LATTICE_OUTSIDE_EXTRAPOLATE;
    marey_vec3 below = marey_vec3_sub(B.origin, marey_vec3_scale(B.axes[2], 0.3f));
    assert_vec_near(ffd1(&B, below), marey_vec3_add(below, t), 1e-4);
}

static void random_lattice(marey_lattice *L)
{
    size_t n = marey_lattice_point_count(L);
    for (size_t i = 0; i < n; i++)
        L->control[i] = marey_vec3_add(L->control[i], marey_vec3_make(frand(-0.2f, 0.2f), frand(-0.2f, 0.2f),
                                                                     frand(-0.2f, 0.2f)));
}

static void test_jacobian_vs_finite_differences(void **state)
{
    (void)state;
    for (int basis = 0; basis < 2; basis++) {
        marey_vec3 ctrl[4 * 5 * 6];
        marey_lattice L = skew_lattice((marey_lattice_basis)basis, 4, 5, 6, ctrl);
        random_lattice(&L);
        for (int k = 0; k < 40; k++) {
            marey_vec3 p = inside_point(&L);
            marey_vec3 stu = marey_lattice_local(&L, p);
            /* away from the faces (KEEP switches there) and the B-spline knots (C2 only) */
            if (fminf(stu.x, fminf(stu.y, stu.z)) < 0.02f || fmaxf(stu.x, fmaxf(stu.y, stu.z)) > 0.98f) continue;
            marey_mat3 J;
            marey_lattice_eval(&L, p, &J);
            const float h = 4e-3f;
            for (int c = 0; c < 3; c++) {
                marey_vec3 a = p, b = p;
                (&a.x)[c] += h;
                (&b.x)[c] -= h;
                marey_vec3 fa = marey_lattice_eval(&L, a, NULL), fb = marey_lattice_eval(&L, b, NULL);
                /* h²/6 |X'''| ~ 1e-5 and float rounding 1e-7 / h ~ 3e-5 */
                assert_near(J.m[3 * c], (fa.x - fb.x) / (2 * h), 1e-3);
                assert_near(J.m[3 * c + 1], (fa.y - fb.y) / (2 * h), 1e-3);
                assert_near(J.m[3 * c + 2], (fa.z - fb.z) / (2 * h), 1e-3);
            }
            /* The kernel's normal is J^-T n. */
            marey_vec3 n = marey_vec3_normalize(marey_vec3_make(frand(-1, 1), frand(-1, 1), frand(-1, 1)));
            marey_mat3 inv;
            assert_true(marey_mat3_inverse(J, &inv));
            marey_vec3 want = marey_vec3_normalize(marey_mat3_mul_vec3(marey_mat3_transpose(inv), n));
            marey_deformer d = marey_deformer_default(MAREY_DEFORMER_FFD);
            d.lattice = &L;
            float pin[3] = {p.x, p.y, p.z}, pout[3], nin[3] = {n.x, n.y, n.z}, nout[3];
            marey_deform_vertices v = {1, pin, 0, pout, 0, nin, 0, nout, 0};
            assert_int_equal(marey_deform_apply(&d, 1, &v, 0, 1, NULL), MAREY_OK);
            assert_vec_near(marey_vec3_make(nout[0], nout[1], nout[2]), want, 1e-4);
        }
    }
}

typedef struct vtx {
    float p[3], n[3], uv[2];
} vtx;

static void test_simd_matches_reference(void **state)
{
    (void)state;
    /* The widest SIMD level this CPU and build run against the scalar one; a scalar-only
     * build (or CPU) compares the scalar level with itself. */
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    if (top == MAREY_SIMD_SCALAR) print_message("scalar only (build or CPU): the scalar level alone\n");
    enum { N = 2005 };
    vtx *in = malloc(N * sizeof *in), *a = malloc(N * sizeof *a), *b = malloc(N * sizeof *b);
    marey_vec3 ctrl[7 * 6 * 5];
    struct { marey_lattice_basis b; uint32_t n[3]; marey_lattice_outside o; } cases[] = {
        {MAREY_LATTICE_BERNSTEIN, {4, 4, 4}, MAREY_LATTICE_OUTSIDE_KEEP},
        {MAREY_LATTICE_BERNSTEIN, {6, 3, 5}, MAREY_LATTICE_OUTSIDE_EXTRAPOLATE},
        {MAREY_LATTICE_BSPLINE, {7, 6, 5}, MAREY_LATTICE_OUTSIDE_KEEP},
        {MAREY_LATTICE_BSPLINE, {7, 6, 5}, MAREY_LATTICE_OUTSIDE_EXTRAPOLATE},
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        marey_lattice L = skew_lattice(cases[c].b, cases[c].n[0], cases[c].n[1], cases[c].n[2], ctrl);
        L.outside = cases[c].o;
        random_lattice(&L);
        for (int i = 0; i < N; i++) {
            /* mostly inside, some outside (s, t, u in [−0.1, 1.1]) */
            marey_vec3 p = L.origin;
            for (int ax = 0; ax < 3; ax++) p = marey_vec3_add(p, marey_vec3_scale(L.axes[ax], frand(-0.1f, 1.1f)));
            memcpy(in[i].p, &p, 12);
            marey_vec3 n = marey_vec3_normalize(marey_vec3_make(frand(-1, 1), frand(-1, 1), frand(-1, 1)));
            memcpy(in[i].n, &n, 12);
            in[i].uv[0] = in[i].uv[1] = 0.25f;
        }
        marey_deformer d = marey_deformer_default(MAREY_DEFORMER_FFD);
        d.lattice = &L;
        d.envelope = 0.8f;
        memcpy(a, in, N * sizeof *in);
        memcpy(b, in, N * sizeof *in);
        /* in place, interleaved */
        marey_deform_vertices va = {N, a[0].p, sizeof(vtx), a[0].p, sizeof(vtx), a[0].n, sizeof(vtx), a[0].n, sizeof(vtx)};
        marey_deform_vertices vb = {N, b[0].p, sizeof(vtx), b[0].p, sizeof(vtx), b[0].n, sizeof(vtx), b[0].n, sizeof(vtx)};
        assert_int_equal(marey_set_simd_level(top), MAREY_OK);
        assert_int_equal(marey_deform_apply(&d, 1, &va, 0, N, NULL), MAREY_OK);
        assert_int_equal(marey_set_simd_level(MAREY_SIMD_SCALAR), MAREY_OK);
        assert_int_equal(marey_deform_apply(&d, 1, &vb, 0, N, NULL), MAREY_OK);
        assert_int_equal(marey_set_simd_level(old), MAREY_OK);
        for (int i = 0; i < N; i++) {
            /* float against double accumulation over up to 210 terms, FMA contraction:
             * 2e-5 of the lattice size (~2). Normals: 1e-4 (J is a sum of differences). */
            for (int k = 0; k < 3; k++) {
                assert_near(a[i].p[k], b[i].p[k], 4e-5);
                assert_near(a[i].n[k], b[i].n[k], 1e-4);
            }
            assert_true(a[i].uv[0] == 0.25f && a[i].uv[1] == 0.25f);
        }
    }
    free(in);
    free(a);
    free(b);
}

static void test_validation(void **state)
{
    (void)state;
    marey_vec3 ctrl[27];
    marey_lattice L = skew_lattice(MAREY_LATTICE_BERNSTEIN, 3, 3, 3, ctrl);
    marey_error err = {0};
    assert_int_equal(marey_lattice_validate(&L, &err), MAREY_OK);
    marey_lattice b = L;
    b.axes[1] = marey_vec3_make(0, 0, 0);
    assert_int_equal(marey_lattice_validate(&b, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "zero length"));
    b = L;
    b.axes[2] = marey_vec3_add(b.axes[0], b.axes[1]); /* coplanar */
    assert_int_equal(marey_lattice_validate(&b, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "coplanar"));
    b = L;
    b.points[0] = 1; /* zero divisions */
    assert_int_equal(marey_lattice_validate(&b, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "points[0]"));
    b = L;
    b.control = NULL;
    assert_int_equal(marey_lattice_validate(&b, &err), MAREY_ERROR_INVALID_ARGUMENT);
    /* through the deformer */
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_FFD);
    b = L;
    b.points[2] = 0;
    d.lattice = &b;
    assert_int_equal(marey_deformer_validate(&d, &err), MAREY_ERROR_INVALID_ARGUMENT);
    /* init_box */
    marey_lattice box;
    memset(&box, 0, sizeof box);
    uint32_t div0[3] = {2, 0, 2};
    assert_int_equal(marey_lattice_init_box(&box, marey_vec3_make(0, 0, 0), marey_vec3_make(1, 1, 1), div0, ctrl, 27, &err),
                     MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "divisions[1]"));
    uint32_t div[3] = {2, 2, 2};
    assert_int_equal(marey_lattice_init_box(&box, marey_vec3_make(0, 0, 0), marey_vec3_make(1, 1, 1), div, ctrl, 26, &err),
                     MAREY_ERROR_BUFFER_TOO_SMALL);
}

static void test_init_box(void **state)
{
    (void)state;
    marey_vec3 ctrl[4 * 3 * 2];
    marey_lattice L;
    memset(&L, 0, sizeof L);
    uint32_t div[3] = {3, 2, 1};
    /* A flat box (zero extent along z) still gets a valid lattice. */
    assert_int_equal(marey_lattice_init_box(&L, marey_vec3_make(-1, 0, 2), marey_vec3_make(2, 4, 2), div, ctrl, 24, NULL),
                     MAREY_OK);
    assert_int_equal(marey_lattice_validate(&L, NULL), MAREY_OK);
    assert_int_equal(L.points[0], 4);
    assert_vec_near(ctrl[0], marey_vec3_make(-1, 0, 2 - 0.002f), 1e-6);
    assert_vec_near(ctrl[1], marey_vec3_make(0, 0, 2 - 0.002f), 1e-6);
    assert_vec_near(ctrl[23], marey_vec3_make(2, 4, 2 + 0.002f), 1e-6);
    marey_vec3 p = marey_vec3_make(0.5f, 1.5f, 2);
    assert_vec_near(ffd1(&L, p), p, TOL);
}

static void test_in_stack_with_envelope(void **state)
{
    (void)state;
    marey_vec3 ctrl[8];
    marey_lattice L = skew_lattice(MAREY_LATTICE_BERNSTEIN, 2, 2, 2, ctrl);
    for (int i = 0; i < 8; i++) ctrl[i] = marey_vec3_add(ctrl[i], marey_vec3_make(0, 0, 1));
    marey_deformer st[2] = {marey_deformer_default(MAREY_DEFORMER_FFD), marey_deformer_default(MAREY_DEFORMER_SQUASH)};
    st[0].lattice = &L;
    st[0].envelope = 0.5f;
    st[1].amount = 4.0f; /* z ×4, x and y ×1/2 */
    marey_vec3 p = marey_vec3_add(L.origin, marey_vec3_scale(marey_vec3_add(L.axes[0], L.axes[2]), 0.5f));
    float in[3] = {p.x, p.y, p.z}, out[3];
    marey_deform_vertices v = {1, in, 0, out, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(st, 2, &v, 0, 1, NULL), MAREY_OK);
    assert_near(out[0], p.x * 0.5, TOL);
    assert_near(out[1], p.y * 0.5, TOL);
    assert_near(out[2], (p.z + 0.5) * 4, 4 * TOL);
}

static const char *good_json =
    "{\"format\": \"marey-lattice\", \"version\": 1, \"basis\": \"bspline\", \"degree\": [2, 1, 1],\n"
    " \"origin\": [0, 0, 0], \"axes\": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], \"divisions\": [2, 1, 1],\n"
    " \"points\": [[0,0,0],[0.5,0,0],[1,0,0],[0,1,0],[0.5,1,0],[1,1,0],\n"
    "            [0,0,1],[0.5,0,1],[1,0,1],[0,1,1],[0.5,1,1],[1,1,1]]}";

static void expect_json_error(const char *text, marey_result want, const char *path)
{
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_lattice L;
    marey_error err;
    memset(&err, 0, sizeof err);
    marey_result r = marey_lattice_load_memory(text, strlen(text), "lat.json", &arena, &L, &err);
    if (r != want) fail_msg("result %d, want %d (%s)", (int)r, (int)want, err.message);
    if (strcmp(err.path, path) != 0) fail_msg("path '%s', want '%s' (%s)", err.path, path, err.message);
    assert_string_equal(err.file, "lat.json");
    marey_arena_reset(&arena);
}

static char *replace(const char *s, const char *from, const char *to)
{
    static char buf[4096];
    const char *at = strstr(s, from);
    assert_non_null(at);
    snprintf(buf, sizeof buf, "%.*s%s%s", (int)(at - s), s, to, at + strlen(from));
    return buf;
}

static void test_json(void **state)
{
    (void)state;
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_lattice L;
    marey_error err = {0};
    assert_int_equal(marey_lattice_load_memory(good_json, strlen(good_json), NULL, &arena, &L, &err), MAREY_OK);
    assert_int_equal(L.basis, MAREY_LATTICE_BSPLINE);
    assert_int_equal(L.points[0], 3);
    assert_int_equal(L.degree[0], 2);
    assert_near(L.control[4].x, 0.5, 0);
    /* Round trip through the file, bit for bit. */
    random_lattice(&L);
    L.outside = MAREY_LATTICE_OUTSIDE_EXTRAPOLATE;
    char path[512];
    snprintf(path, sizeof path, "%s/lattice.json", marey_test_tmpdir());
    assert_int_equal(marey_lattice_write_file(&L, path, NULL, &err), MAREY_OK);
    marey_lattice R;
    assert_int_equal(marey_lattice_load_file(path, &arena, &R, &err), MAREY_OK);
    assert_int_equal(R.outside, MAREY_LATTICE_OUTSIDE_EXTRAPOLATE);
    assert_memory_equal(R.control, L.control, 12 * sizeof *L.control);
    assert_memory_equal(R.axes, L.axes, sizeof L.axes);
    /* snprintf-style size query */
    size_t need = marey_lattice_write_json(&L, NULL, 0);
    char small[16];
    assert_int_equal(marey_lattice_write_json(&L, small, sizeof small), need);
    assert_int_equal(strlen(small), sizeof small - 1);
    marey_arena_reset(&arena);

    /* Errors name the JSON path. */
    expect_json_error(replace(good_json, "[0.5,1,0]", "[0.5,\"x\",0]"), MAREY_ERROR_INVALID_DATA, "points[4][1]");
    expect_json_error(replace(good_json, "[1,1,1]]", "[1,1]]"), MAREY_ERROR_INVALID_DATA, "points[11]");
    expect_json_error(replace(good_json, ",[1,1,1]]", "]"), MAREY_ERROR_INVALID_DATA, "points");
    expect_json_error(replace(good_json, "\"divisions\": [2, 1, 1]", "\"divisions\": [2, 0, 1]"),
                      MAREY_ERROR_INVALID_DATA, "divisions[1]");
    expect_json_error(replace(good_json, "[0, 1, 0]", "[0, 0, 0]"), MAREY_ERROR_INVALID_ARGUMENT, "axes[1]");
    expect_json_error(replace(good_json, "[0, 0, 1]]", "[1, 1, 0]]"), MAREY_ERROR_INVALID_ARGUMENT, "axes");
    expect_json_error(replace(good_json, "\"origin\": [0, 0, 0], ", ""), MAREY_ERROR_INVALID_DATA, "origin");
    expect_json_error(replace(good_json, "\"bspline\"", "\"nurbs\""), MAREY_ERROR_INVALID_DATA, "basis");
    expect_json_error(replace(good_json, "\"version\": 1", "\"version\": 2"), MAREY_ERROR_UNSUPPORTED, "version");
    expect_json_error(replace(good_json, "\"marey-lattice\"", "\"other\""), MAREY_ERROR_INVALID_DATA, "format");
    /* Syntax errors give a line and column. */
    marey_arena_init(&arena, NULL, 0);
    const char *bad = replace(good_json, "\"divisions\": [2, 1, 1],", "\"divisions\": [2, 1 1],");
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_lattice_load_memory(bad, strlen(bad), "lat.json", &arena, &L, &err), MAREY_ERROR_PARSE);
    assert_int_equal(err.line, 2);
    assert_true(err.column > 60);
    marey_arena_reset(&arena);
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_lattice_load_file("/nonexistent/dir/lat.json", &arena, &L, &err), MAREY_ERROR_IO);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_local_coordinates_non_orthogonal),
        cmocka_unit_test(test_identity_at_rest),
        cmocka_unit_test(test_translation_and_affine),
        cmocka_unit_test(test_bspline_locality),
        cmocka_unit_test(test_outside),
        cmocka_unit_test(test_jacobian_vs_finite_differences),
        cmocka_unit_test(test_simd_matches_reference),
        cmocka_unit_test(test_validation),
        cmocka_unit_test(test_init_box),
        cmocka_unit_test(test_in_stack_with_envelope),
        cmocka_unit_test(test_json),
    };
    return marey_test_run(tests, NULL, NULL);
}
