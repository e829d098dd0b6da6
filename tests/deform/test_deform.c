/* Global deformers: formulas against hand-computed points, envelope, analytic normals
 * against finite differences, volume of squash-and-stretch, the stack and its curves, the
 * bend + twist combination, the fold check, validation, AVX2 against the scalar
 * reference, threads. */
#include "test_common.h"

#include "marey/deform.h"

#include <stdlib.h>
#include <string.h>

/* Float results of a few operations on O(1) inputs: a few ulps (~1e-7) plus the ulp of
 * sinf/cosf. 2e-6 leaves room for that and catches any formula mistake (which shows at
 * the 1e-2 level). */
#define TOL 2e-6

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static float frand(float lo, float hi)
{
    rng = rng * 6364136223846793005ull + 1442695040888963407ull;
    return lo + (hi - lo) * (float)((rng >> 40) & 0xFFFFFF) / 16777216.0f;
}

static marey_vec3 apply1(const marey_deformer *d, marey_vec3 p)
{
    float in[3] = {p.x, p.y, p.z}, out[3];
    marey_deform_vertices v = {1, in, 0, out, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(d, 1, &v, 0, 1, NULL), MAREY_OK);
    return marey_vec3_make(out[0], out[1], out[2]);
}

static void assert_vec_near(marey_vec3 a, marey_vec3 b, double tol)
{
    assert_near(a.x, b.x, tol);
    assert_near(a.y, b.y, tol);
    assert_near(a.z, b.z, tol);
}

static void test_twist_points(void **state)
{
    (void)state;
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_TWIST);
    d.z0 = 0.0f;
    d.z1 = 2.0f;
    d.amount = (float)MAREY_PI / 2;
    /* Halfway up: r = π/4. */
    assert_vec_near(apply1(&d, marey_vec3_make(1, 0, 1)), marey_vec3_make(0.70710678f, 0.70710678f, 1), TOL);
    /* Below z0: untouched; above z1: the full quarter turn. */
    assert_vec_near(apply1(&d, marey_vec3_make(1, 0, -1)), marey_vec3_make(1, 0, -1), TOL);
    assert_vec_near(apply1(&d, marey_vec3_make(1, 2, 3)), marey_vec3_make(-2, 1, 3), TOL);
}

static void test_twist_any_axis(void **state)
{
    (void)state;
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_TWIST);
    d.axis = marey_vec3_make(1, 2, -2); /* |a| = 3 */
    d.center = marey_vec3_make(0.5f, -1, 2);
    d.z0 = -1;
    d.z1 = 3;
    d.amount = 2.0f;
    marey_vec3 a = marey_vec3_scale(d.axis, 1.0f / 3.0f);
    for (int i = 0; i < 20; i++) {
        marey_vec3 p = marey_vec3_make(frand(-3, 3), frand(-3, 3), frand(-3, 3));
        marey_vec3 q = marey_vec3_sub(p, d.center);
        float z = marey_vec3_dot(q, a);
        float u = marey_clampf((z - d.z0) / (d.z1 - d.z0), 0, 1);
        /* A right-handed rotation about the axis through the centre by r(z). */
        marey_vec3 want = marey_vec3_add(d.center, marey_rodrigues_rotate(q, a, u * d.amount));
        assert_vec_near(apply1(&d, p), want, 1e-5);
    }
}

static void test_vortex_points(void **state)
{
    (void)state;
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_VORTEX);
    d.amount = 1.0f;
    d.radius = 2.0f;
    /* α = r(z) exp(−(x² + y²)/ρ²) = 0.5 exp(−1/4) at (1, 0, 0.5). */
    double a = 0.5 * exp(-0.25);
    assert_vec_near(apply1(&d, marey_vec3_make(1, 0, 0.5f)), marey_vec3_make((float)cos(a), (float)sin(a), 0.5f), TOL);
    /* ρ = 1 is the lecture's exp(−(x² + y²)); at (0, 2, 3): α = 1 · e^-4. */
    d.radius = 1.0f;
    a = exp(-4.0);
    assert_vec_near(apply1(&d, marey_vec3_make(0, 2, 3)),
                    marey_vec3_make((float)(-2 * sin(a)), (float)(2 * cos(a)), 3), TOL);
    /* Far from the axis nothing moves (exp(−100) underflows the angle to ~0). */
    assert_vec_near(apply1(&d, marey_vec3_make(10, 0, 3)), marey_vec3_make(10, 0, 3), TOL);
}

static void test_bend_points(void **state)
{
    (void)state;
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_BEND);
    d.z0 = 0;
    d.z1 = 2;
    d.amount = (float)MAREY_PI / 2; /* k = π/4, R = 4/π */
    double R = 4.0 / MAREY_PI;
    /* The axis lies on the circle of radius R about (R, 0, 0). */
    for (int i = 0; i <= 8; i++) {
        float z = 0.25f * (float)i;
        marey_vec3 q = apply1(&d, marey_vec3_make(0, 0, z));
        double th = z * MAREY_PI / 4;
        assert_near(q.x, R * (1 - cos(th)), TOL);
        assert_near(q.z, R * sin(th), TOL);
        assert_near(q.y, 0, TOL);
    }
    /* A fibre at x = 0.5 lies on the circle of radius R − 0.5; y is carried along. */
    marey_vec3 q = apply1(&d, marey_vec3_make(0.5f, 0.7f, 1));
    assert_near(sqrt((q.x - R) * (q.x - R) + q.z * q.z), R - 0.5, TOL);
    assert_near(q.y, 0.7, TOL);
    /* Above z1: straight along the end tangent (+x after a quarter turn). */
    assert_vec_near(apply1(&d, marey_vec3_make(0, 0, 3)), marey_vec3_make((float)R + 1, 0, (float)R), TOL);
    /* Below z0: rigid (identity). */
    assert_vec_near(apply1(&d, marey_vec3_make(0.3f, 0.2f, -1)), marey_vec3_make(0.3f, 0.2f, -1), TOL);
    /* The same bend given by its curvature. */
    marey_deformer c = d;
    c.amount = 0;
    c.curvature = (float)(MAREY_PI / 4);
    assert_vec_near(apply1(&c, marey_vec3_make(0.5f, 0.7f, 1)), q, TOL);
    /* Zero curvature is the identity (the k → 0 limit, no division by zero). */
    c.curvature = 0;
    assert_vec_near(apply1(&c, marey_vec3_make(0.5f, 0.7f, 2.5f)), marey_vec3_make(0.5f, 0.7f, 2.5f), TOL);
}

static void test_taper_points(void **state)
{
    (void)state;
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_TAPER);
    d.amount = 3;
    assert_vec_near(apply1(&d, marey_vec3_make(1, 2, 0.5f)), marey_vec3_make(2, 4, 0.5f), TOL);
    assert_vec_near(apply1(&d, marey_vec3_make(1, 0, 5)), marey_vec3_make(3, 0, 5), TOL);
    assert_vec_near(apply1(&d, marey_vec3_make(1, -1, -5)), marey_vec3_make(1, -1, -5), TOL);
}

/* A closed UV sphere (poles included), counter-clockwise from outside. */
typedef struct mesh {
    float *p;
    uint32_t *tri;
    size_t nv, nt;
} mesh;

static mesh uv_sphere(int rings, int segs, marey_vec3 c, float r)
{
    mesh m;
    m.nv = (size_t)(rings - 1) * segs + 2;
    m.nt = (size_t)2 * segs * (rings - 1);
    m.p = malloc(m.nv * 12);
    m.tri = malloc(m.nt * 12);
    size_t v = 0, t = 0;
    m.p[0] = c.x, m.p[1] = c.y, m.p[2] = c.z + r;
    v = 1;
    for (int i = 1; i < rings; i++) {
        double th = MAREY_PI * i / rings;
        for (int j = 0; j < segs; j++, v++) {
            double ph = 2 * MAREY_PI * j / segs;
            m.p[3 * v] = c.x + r * (float)(sin(th) * cos(ph));
            m.p[3 * v + 1] = c.y + r * (float)(sin(th) * sin(ph));
            m.p[3 * v + 2] = c.z + r * (float)cos(th);
        }
    }
    uint32_t south = (uint32_t)v;
    m.p[3 * v] = c.x, m.p[3 * v + 1] = c.y, m.p[3 * v + 2] = c.z - r;
    for (int j = 0; j < segs; j++) {
        uint32_t a = 1 + (uint32_t)j, b = 1 + (uint32_t)((j + 1) % segs);
        m.tri[t++] = 0, m.tri[t++] = a, m.tri[t++] = b;
    }
    for (int i = 0; i < rings - 2; i++)
        for (int j = 0; j < segs; j++) {
            uint32_t a = 1 + (uint32_t)(i * segs + j), b = 1 + (uint32_t)(i * segs + (j + 1) % segs);
            uint32_t c2 = a + (uint32_t)segs, d2 = b + (uint32_t)segs;
            m.tri[t++] = a, m.tri[t++] = c2, m.tri[t++] = d2;
            m.tri[t++] = a, m.tri[t++] = d2, m.tri[t++] = b;
        }
    for (int j = 0; j < segs; j++) {
        uint32_t a = 1 + (uint32_t)((rings - 2) * segs + j), b = 1 + (uint32_t)((rings - 2) * segs + (j + 1) % segs);
        m.tri[t++] = a, m.tri[t++] = south, m.tri[t++] = b;
    }
    m.nt = t / 3;
    return m;
}

/* Divergence theorem: V = Σ a·(b × c) / 6 over the triangles, in double. */
static double volume(const float *p, const uint32_t *tri, size_t nt)
{
    double v = 0;
    for (size_t t = 0; t < nt; t++) {
        const float *a = p + 3 * tri[3 * t], *b = p + 3 * tri[3 * t + 1], *c = p + 3 * tri[3 * t + 2];
        v += a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) + a[1] * ((double)b[2] * c[0] - (double)b[0] * c[2]) +
             a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0]);
    }
    return v / 6;
}

static void test_squash_volume(void **state)
{
    (void)state;
    mesh m = uv_sphere(24, 48, marey_vec3_make(0.3f, -0.2f, 0.5f), 1.0f);
    double v0 = volume(m.p, m.tri, m.nt);
    assert_true(v0 > 4.0); /* closed and outward: close to 4π/3 */
    float *out = malloc(m.nv * 12);
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_SQUASH);
    d.axis = marey_vec3_make(1, 2, 3);
    d.center = marey_vec3_make(0.1f, 0.2f, -0.3f);
    float ss[3] = {2.5f, 0.4f, 1.7f};
    for (int i = 0; i < 3; i++) {
        d.amount = ss[i];
        marey_deform_vertices v = {m.nv, m.p, 0, out, 0, NULL, 0, NULL, 0};
        assert_int_equal(marey_deform_apply_threaded(&d, 1, &v, 1, NULL), MAREY_OK);
        double v1 = volume(out, m.tri, m.nt);
        /* det = s · (1/√s)² = 1 exactly; what is left is float rounding of the vertices
         * (relative 6e-8 each, averaging out over the surface): 1e-6 is the bound asked. */
        assert_near(v1 / v0, 1.0, 1e-6);
        /* and it did stretch along the axis */
        assert_true(fabs(out[0] - m.p[0]) + fabs(out[2] - m.p[2]) > 1e-2);
    }
    /* Taper is not volume preserving: the test can tell. */
    marey_deformer t = marey_deformer_default(MAREY_DEFORMER_TAPER);
    t.z0 = -1, t.z1 = 1, t.amount = 1.5f;
    marey_deform_vertices v = {m.nv, m.p, 0, out, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(&t, 1, &v, 0, m.nv, NULL), MAREY_OK);
    assert_true(fabs(volume(out, m.tri, m.nt) / v0 - 1.0) > 1e-2);
    free(out);
    free(m.p);
    free(m.tri);
}

static marey_deformer sample_deformer(marey_deformer_type type)
{
    marey_deformer d = marey_deformer_default(type);
    d.center = marey_vec3_make(0.2f, -0.1f, 0.3f);
    d.axis = marey_vec3_make(0.3f, 1.0f, 0.2f);
    d.ref = marey_vec3_make(1, 0, 0.5f);
    d.z0 = -0.8f;
    d.z1 = 1.1f;
    d.radius = 1.3f;
    switch (type) {
    case MAREY_DEFORMER_TWIST: d.amount = 2.0f; break;
    case MAREY_DEFORMER_VORTEX: d.amount = 2.5f; break;
    case MAREY_DEFORMER_BEND: d.amount = 1.2f; break;
    case MAREY_DEFORMER_TAPER: d.amount = 0.4f; break;
    case MAREY_DEFORMER_SQUASH: d.amount = 1.8f; break;
    default: break;
    }
    return d;
}

static void test_envelope(void **state)
{
    (void)state;
    for (int ty = 0; ty < MAREY_DEFORMER_FFD; ty++) {
        marey_deformer d = sample_deformer((marey_deformer_type)ty);
        for (int i = 0; i < 20; i++) {
            marey_vec3 p = marey_vec3_make(frand(-1.5f, 1.5f), frand(-1.5f, 1.5f), frand(-1.5f, 1.5f));
            d.envelope = 1.0f;
            marey_vec3 full = marey_deformer_eval(&d, p, NULL);
            assert_vec_near(apply1(&d, p), full, 1e-5);
            d.envelope = 0.0f;
            marey_vec3 id = apply1(&d, p);
            /* Envelope 0 is exactly the identity (the kernels copy). */
            assert_true(id.x == p.x && id.y == p.y && id.z == p.z);
            d.envelope = 0.25f;
            assert_vec_near(apply1(&d, p), marey_vec3_lerp(p, full, 0.25f), 1e-5);
        }
    }
}

/* Central differences of the deformer at p (float map, h = 1e-2). */
static void fd_jacobian(const marey_deformer *d, marey_vec3 p, float J[9])
{
    const float h = 1e-2f;
    for (int c = 0; c < 3; c++) {
        marey_vec3 a = p, b = p;
        (&a.x)[c] += h;
        (&b.x)[c] -= h;
        marey_vec3 fa = marey_deformer_eval(d, a, NULL), fb = marey_deformer_eval(d, b, NULL);
        J[3 * c] = (fa.x - fb.x) / (2 * h);
        J[3 * c + 1] = (fa.y - fb.y) / (2 * h);
        J[3 * c + 2] = (fa.z - fb.z) / (2 * h);
    }
}

static marey_vec3 inv_transpose_normal(const float J[9], marey_vec3 n)
{
    marey_mat3 m;
    memcpy(m.m, J, sizeof m.m);
    marey_mat3 inv;
    assert_true(marey_mat3_inverse(m, &inv));
    marey_vec3 r = marey_mat3_mul_vec3(marey_mat3_transpose(inv), n);
    return marey_vec3_normalize(r);
}

static void test_normals_vs_finite_differences(void **state)
{
    (void)state;
    for (int ty = 0; ty < MAREY_DEFORMER_FFD; ty++) {
        marey_deformer d = sample_deformer((marey_deformer_type)ty);
        d.envelope = ty == MAREY_DEFORMER_TAPER ? 0.7f : 1.0f;
        marey_vec3 a = marey_vec3_normalize(d.axis);
        int tested = 0;
        while (tested < 40) {
            marey_vec3 p = marey_vec3_make(frand(-1.2f, 1.2f), frand(-1.2f, 1.2f), frand(-1.2f, 1.2f));
            float z = marey_vec3_dot(marey_vec3_sub(p, d.center), a);
            /* Stay away from the kinks at z0 and z1, where J jumps. */
            if (fabsf(z - d.z0) < 0.05f || fabsf(z - d.z1) < 0.05f) continue;
            tested++;
            marey_mat3 J;
            marey_deformer_eval(&d, p, &J);
            float F[9];
            fd_jacobian(&d, p, F);
            /* Truncation h²/6 |f'''| (~1e-4 here) plus rounding 6e-8 |p| / h (~1e-5). */
            for (int i = 0; i < 9; i++) assert_near(J.m[i], F[i], 2e-3);
            /* The kernel's normal is the inverse transpose of the finite-difference J. */
            marey_vec3 n = marey_vec3_normalize(marey_vec3_make(frand(-1, 1), frand(-1, 1), frand(-1, 1)));
            float pin[3] = {p.x, p.y, p.z}, pout[3], nin[3] = {n.x, n.y, n.z}, nout[3];
            marey_deform_vertices v = {1, pin, 0, pout, 0, nin, 0, nout, 0};
            assert_int_equal(marey_deform_apply(&d, 1, &v, 0, 1, NULL), MAREY_OK);
            marey_vec3 want = inv_transpose_normal(F, n);
            assert_vec_near(marey_vec3_make(nout[0], nout[1], nout[2]), want, 5e-3);
        }
    }
}

static void test_stack_curves(void **state)
{
    (void)state;
    /* The twist angle goes 0 → π over a second (linear), the envelope 1 → 0 over 2 s. */
    float times[2] = {0, 1}, values[2] = {0, (float)MAREY_PI};
    marey_curve amount = {0};
    amount.type = MAREY_CURVE_SCALAR, amount.dim = 1, amount.key_count = 2;
    amount.times = times, amount.values = values, amount.interp = MAREY_INTERP_LINEAR;
    float etimes[2] = {0, 2}, evalues[2] = {1, 0};
    marey_curve env = amount;
    env.times = etimes, env.values = evalues;
    marey_deform_stack_entry e[2];
    memset(e, 0, sizeof e);
    e[0].deformer = marey_deformer_default(MAREY_DEFORMER_TWIST);
    e[0].amount = &amount;
    e[1].deformer = marey_deformer_default(MAREY_DEFORMER_TAPER);
    e[1].deformer.amount = 2.0f;
    e[1].envelope = &env;
    marey_deformer out[2];
    assert_int_equal(marey_deform_stack_eval(e, 2, 0.5f, out, NULL), MAREY_OK);
    assert_near(out[0].amount, MAREY_PI / 2, 1e-6);
    assert_near(out[1].envelope, 0.75, 1e-6);
    /* Point (1, 0, 1): twisted a quarter turn to (0, 1, 1), then tapered by
     * lerp(1, 2, 0.75) = 1.75. */
    float p[3] = {1, 0, 1}, q[3];
    marey_deform_vertices v = {1, p, 0, q, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(out, 2, &v, 0, 1, NULL), MAREY_OK);
    assert_near(q[0], 0, TOL);
    assert_near(q[1], 1.75, TOL);
    assert_near(q[2], 1, TOL);
    /* A curve with the wrong dimension is reported, naming the entry and the parameter. */
    marey_curve bad = amount;
    bad.dim = 3;
    marey_error err = {0};
    e[0].amount = &bad;
    assert_int_not_equal(marey_deform_stack_eval(e, 1, 0.5f, out, &err), MAREY_OK);
    assert_non_null(strstr(err.message, "amount"));
}

static void test_bend_twist_combination(void **state)
{
    (void)state;
    /* A bar along z over [0, L], twisted by θt then bent by a quarter turn: the lecture's
     * "Bend+Twist". The centre line lies on the arc of radius R = L / (π/2) about (R, 0, 0),
     * and the end section is turned by θt within its own plane. */
    const float L = 3.0f, th = 1.1f;
    marey_deformer st[2];
    st[0] = marey_deformer_default(MAREY_DEFORMER_TWIST);
    st[0].z1 = L, st[0].amount = th;
    st[1] = marey_deformer_default(MAREY_DEFORMER_BEND);
    st[1].z1 = L, st[1].amount = (float)MAREY_PI / 2;
    const double R = L / (MAREY_PI / 2);
    enum { N = 13 };
    float pin[3 * 2 * N], pout[3 * 2 * N];
    for (int i = 0; i < N; i++) {
        float z = L * (float)i / (N - 1);
        pin[6 * i] = 0, pin[6 * i + 1] = 0, pin[6 * i + 2] = z;           /* centre line */
        pin[6 * i + 3] = 0.2f, pin[6 * i + 4] = 0, pin[6 * i + 5] = z;    /* a fibre on +x */
    }
    marey_deform_vertices v = {2 * N, pin, 0, pout, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(st, 2, &v, 0, 2 * N, NULL), MAREY_OK);
    for (int i = 0; i < N; i++) {
        const float *c = pout + 6 * i;
        assert_near(sqrt((c[0] - R) * (c[0] - R) + c[1] * c[1] + c[2] * c[2]), R, 1e-5);
        assert_near(c[1], 0, 1e-6);
    }
    /* The end section is the plane x = R; local x went to −z, y stayed y. The fibre's
     * angle there, atan2(y, −(z − R)), is the twist angle at the end. */
    const float *f = pout + 6 * (N - 1) + 3, *c = pout + 6 * (N - 1);
    assert_near(f[0], R, 1e-5);
    assert_near(atan2(f[1] - c[1], -(f[2] - c[2])), th, 1e-5);
    /* Half way along, the twist is half of θt, measured in the section's own frame:
     * the section normal is the arc tangent (cos 45°, 0, sin 45°)... */
    const float *fm = pout + 6 * (N / 2) + 3, *cm = pout + 6 * (N / 2);
    double dx = fm[0] - cm[0], dy = fm[1] - cm[1], dz = fm[2] - cm[2];
    /* ...its local x maps to (cos 45°, 0, −sin 45°). */
    double ex = dx * cos(MAREY_PI / 4) - dz * sin(MAREY_PI / 4);
    assert_near(atan2(dy, ex), th / 2, 1e-5);
    assert_near(sqrt(dx * dx + dy * dy + dz * dz), 0.2, 1e-5);
}

static void test_fold_check(void **state)
{
    (void)state;
    /* A grid in the x–z plane, x in [−1, 3], z in [0, 2]; bending with radius R folds the
     * part beyond the centre of curvature (x > R, where 1 − kx < 0). */
    enum { NX = 9, NZ = 5 };
    float p[NX * NZ * 3], q[NX * NZ * 3];
    uint32_t tri[(NX - 1) * (NZ - 1) * 6];
    size_t nt = 0;
    for (int k = 0; k < NZ; k++)
        for (int i = 0; i < NX; i++) {
            float *v = p + 3 * (k * NX + i);
            v[0] = -1 + 0.5f * i, v[1] = 0, v[2] = 0.5f * k;
        }
    for (int k = 0; k + 1 < NZ; k++)
        for (int i = 0; i + 1 < NX; i++) {
            uint32_t a = (uint32_t)(k * NX + i), b = a + 1, c = a + NX, d = c + 1;
            tri[3 * nt] = a, tri[3 * nt + 1] = b, tri[3 * nt + 2] = d, nt++;
            tri[3 * nt] = a, tri[3 * nt + 1] = d, tri[3 * nt + 2] = c, nt++;
        }
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_BEND);
    d.z1 = 2;
    d.curvature = 0.2f; /* R = 5: no fold */
    marey_deform_vertices v = {NX * NZ, p, 0, q, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(&d, 1, &v, 0, NX * NZ, NULL), MAREY_OK);
    marey_fold_report r;
    assert_int_equal(marey_deform_check_folds(p, 0, q, 0, NX * NZ, tri, nt, &r, NULL), MAREY_OK);
    assert_int_equal(r.folded, 0);
    assert_int_equal(r.triangles, nt);
    d.curvature = 1.0f; /* R = 1: columns x in [1.5, 3] are beyond the centre */
    assert_int_equal(marey_deform_apply(&d, 1, &v, 0, NX * NZ, NULL), MAREY_OK);
    assert_int_equal(marey_deform_check_folds(p, 0, q, 0, NX * NZ, tri, nt, &r, NULL), MAREY_OK);
    /* The 3 columns of quads wholly beyond the centre (x from 1.5 to 3) times the 4 rows,
     * 2 triangles each, turn over. The line x = 1 maps onto the centre of curvature (one
     * point), so the triangles with an edge on it collapse (degenerate, at most 8) or go
     * either way (the column [1, 1.5]: at most 8 more folded). */
    assert_true(r.folded >= 3 * 4 * 2 && r.folded <= 4 * 4 * 2);
    assert_true(r.degenerate <= 8);
    /* The Jacobian-based check finds the same inside-out part. */
    marey_fold_report rs;
    assert_int_equal(marey_deform_check_folds_stack(&d, 1, p, 0, q, 0, NX * NZ, tri, nt, &rs, NULL), MAREY_OK);
    assert_true(rs.folded >= 3 * 4 * 2 && rs.folded <= 4 * 4 * 2);
    /* A half-circle bend of a strip in the y–z plane (on the axis, far from the centre of
     * curvature at x = 0.64) turns its normals (along x) by up to 180° without any fold:
     * the plain check counts them, the Jacobian one does not. */
    marey_deformer h = marey_deformer_default(MAREY_DEFORMER_BEND);
    h.z1 = 2, h.amount = (float)MAREY_PI; /* k = π/2, centre at x = 0.64 */
    float p2[NX * NZ * 3], q2[NX * NZ * 3];
    for (int i = 0; i < NX * NZ; i++) {
        p2[3 * i] = 0, p2[3 * i + 1] = p[3 * i], p2[3 * i + 2] = p[3 * i + 2];
    }
    marey_deform_vertices v2 = {NX * NZ, p2, 0, q2, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(&h, 1, &v2, 0, NX * NZ, NULL), MAREY_OK);
    assert_int_equal(marey_deform_check_folds(p2, 0, q2, 0, NX * NZ, tri, nt, &r, NULL), MAREY_OK);
    assert_true(r.folded > 0);
    assert_int_equal(marey_deform_check_folds_stack(&h, 1, p2, 0, q2, 0, NX * NZ, tri, nt, &rs, NULL), MAREY_OK);
    assert_int_equal(rs.folded, 0);
    assert_int_equal(rs.degenerate, 0);
    uint32_t badtri[3] = {0, 1, 999};
    marey_error err = {0};
    assert_int_equal(marey_deform_check_folds(p, 0, q, 0, NX * NZ, badtri, 1, &r, &err), MAREY_ERROR_INVALID_DATA);
}

static void expect_invalid(const marey_deformer *d, const char *needle)
{
    marey_error err = {0};
    assert_int_equal(marey_deformer_validate(d, &err), MAREY_ERROR_INVALID_ARGUMENT);
    if (!strstr(err.message, needle)) fail_msg("message '%s' does not mention '%s'", err.message, needle);
    float p[3] = {1, 2, 3}, q[3] = {7, 7, 7};
    marey_deform_vertices v = {1, p, 0, q, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(d, 1, &v, 0, 1, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    assert_true(q[0] == 7 && q[1] == 7 && q[2] == 7); /* nothing written */
}

static void test_validation(void **state)
{
    (void)state;
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_TWIST);
    assert_int_equal(marey_deformer_validate(&d, NULL), MAREY_OK);
    d.axis = marey_vec3_make(0, 0, 0);
    expect_invalid(&d, "axis");
    d = marey_deformer_default(MAREY_DEFORMER_TWIST);
    d.z0 = d.z1 = 1;
    expect_invalid(&d, "z0");
    d = marey_deformer_default(MAREY_DEFORMER_BEND);
    d.ref = marey_vec3_make(0, 0, 2);
    expect_invalid(&d, "ref");
    d = marey_deformer_default(MAREY_DEFORMER_BEND);
    d.amount = 1, d.curvature = 1;
    expect_invalid(&d, "curvature");
    d = marey_deformer_default(MAREY_DEFORMER_VORTEX);
    d.radius = 0;
    expect_invalid(&d, "radius");
    d = marey_deformer_default(MAREY_DEFORMER_SQUASH);
    d.amount = 0;
    expect_invalid(&d, "s =");
    d = marey_deformer_default(MAREY_DEFORMER_TAPER);
    d.envelope = 1.5f;
    expect_invalid(&d, "envelope");
    d = marey_deformer_default(MAREY_DEFORMER_FFD);
    expect_invalid(&d, "lattice");
    /* squash has no region: z0 == z1 is fine there */
    d = marey_deformer_default(MAREY_DEFORMER_SQUASH);
    d.z0 = d.z1 = 0;
    assert_int_equal(marey_deformer_validate(&d, NULL), MAREY_OK);
    /* vertex buffers */
    d = marey_deformer_default(MAREY_DEFORMER_TWIST);
    float p[6] = {0}, q[6];
    marey_error err = {0};
    marey_deform_vertices v = {2, p, 10, q, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(&d, 1, &v, 0, 2, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "stride"));
    v.positions_in_stride = 0;
    assert_int_equal(marey_deform_apply(&d, 1, &v, 1, 3, &err), MAREY_ERROR_INVALID_ARGUMENT);
    v.normals_in = p;
    assert_int_equal(marey_deform_apply(&d, 1, &v, 0, 2, &err), MAREY_ERROR_INVALID_ARGUMENT);
    /* the message of a stack says which entry */
    marey_deformer st[2] = {marey_deformer_default(MAREY_DEFORMER_TWIST), marey_deformer_default(MAREY_DEFORMER_TWIST)};
    st[1].z1 = -1;
    v.normals_in = NULL;
    assert_int_equal(marey_deform_apply(st, 2, &v, 0, 2, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "deformer 1"));
}

/* Interleaved vertices: position, normal, uv (32 bytes). */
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
    enum { N = 1003 }; /* not a multiple of 8: the tail path runs too */
    vtx *in = malloc(N * sizeof *in), *a = malloc(N * sizeof *a), *b = malloc(N * sizeof *b);
    for (int i = 0; i < N; i++) {
        for (int c = 0; c < 3; c++) in[i].p[c] = frand(-2, 2);
        marey_vec3 n = marey_vec3_normalize(marey_vec3_make(frand(-1, 1), frand(-1, 1), frand(-1, 1)));
        in[i].n[0] = n.x, in[i].n[1] = n.y, in[i].n[2] = n.z;
        in[i].uv[0] = in[i].uv[1] = 0.5f;
    }
    for (int ty = 0; ty < MAREY_DEFORMER_FFD; ty++) {
        marey_deformer d = sample_deformer((marey_deformer_type)ty);
        d.envelope = 0.9f;
        memcpy(a, in, N * sizeof *in);
        memcpy(b, in, N * sizeof *in);
        marey_deform_vertices va = {N, in[0].p, sizeof(vtx), a[0].p, sizeof(vtx), in[0].n, sizeof(vtx), a[0].n, sizeof(vtx)};
        marey_deform_vertices vb = va;
        vb.positions_out = b[0].p, vb.normals_out = b[0].n;
        assert_int_equal(marey_set_simd_level(top), MAREY_OK);
        assert_int_equal(marey_deform_apply(&d, 1, &va, 0, N, NULL), MAREY_OK);
        assert_int_equal(marey_set_simd_level(MAREY_SIMD_SCALAR), MAREY_OK);
        assert_int_equal(marey_deform_apply(&d, 1, &vb, 0, N, NULL), MAREY_OK);
        assert_int_equal(marey_set_simd_level(old), MAREY_OK);
        for (int i = 0; i < N; i++) {
            /* The polynomial sin/cos/exp are within a few ulps of libm; with FMA
             * contraction the results agree to ~1e-6 of the coordinates' size. 2e-5 also
             * covers normals near a fold, where J is badly conditioned. */
            for (int c = 0; c < 3; c++) {
                assert_near(a[i].p[c], b[i].p[c], 2e-5 * (1 + fabs(b[i].p[c])));
                assert_near(a[i].n[c], b[i].n[c], 2e-5);
            }
            assert_true(a[i].uv[0] == 0.5f && a[i].uv[1] == 0.5f); /* strides respected */
        }
    }
    free(in);
    free(a);
    free(b);
}

static void test_in_place_and_threads(void **state)
{
    (void)state;
    enum { N = 20000 };
    float *p = malloc(N * 12), *q = malloc(N * 12), *r = malloc(N * 12);
    for (int i = 0; i < 3 * N; i++) p[i] = frand(-2, 2);
    marey_deformer st[3] = {sample_deformer(MAREY_DEFORMER_TWIST), sample_deformer(MAREY_DEFORMER_BEND),
                            sample_deformer(MAREY_DEFORMER_VORTEX)};
    marey_deform_vertices v = {N, p, 0, q, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(st, 3, &v, 0, N, NULL), MAREY_OK);
    memcpy(r, p, N * 12);
    marey_deform_vertices w = {N, r, 0, r, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply_threaded(st, 3, &w, 2, NULL), MAREY_OK);
    /* Same kernels on the same vertices: identical bits, threads or not, in place or not. */
    assert_memory_equal(q, r, N * 12);
    /* A range only touches its vertices. */
    memcpy(r, p, N * 12);
    assert_int_equal(marey_deform_apply(st, 3, &w, 100, 200, NULL), MAREY_OK);
    assert_memory_equal(r, p, 100 * 12);
    assert_memory_equal(r + 300, q + 300, 100 * 12);
    assert_memory_equal(r + 600, p + 600, (N - 200) * 12);
    /* No deformers: a copy. */
    marey_deform_vertices c = {N, p, 0, r, 0, NULL, 0, NULL, 0};
    assert_int_equal(marey_deform_apply(NULL, 0, &c, 0, N, NULL), MAREY_OK);
    assert_memory_equal(r, p, N * 12);
    free(p);
    free(q);
    free(r);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_twist_points),
        cmocka_unit_test(test_twist_any_axis),
        cmocka_unit_test(test_vortex_points),
        cmocka_unit_test(test_bend_points),
        cmocka_unit_test(test_taper_points),
        cmocka_unit_test(test_squash_volume),
        cmocka_unit_test(test_envelope),
        cmocka_unit_test(test_normals_vs_finite_differences),
        cmocka_unit_test(test_stack_curves),
        cmocka_unit_test(test_bend_twist_combination),
        cmocka_unit_test(test_fold_check),
        cmocka_unit_test(test_validation),
        cmocka_unit_test(test_simd_matches_reference),
        cmocka_unit_test(test_in_place_and_threads),
    };
    return marey_test_run(tests, NULL, NULL);
}
