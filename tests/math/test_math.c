/* Unit tests of the math core: matrices, TRS, quaternions, interpolation, Euler angles,
 * dual quaternions.
 *
 * Tolerances are stated in units of float's epsilon, ε = 2⁻²³ ≈ 1.19e-7 (FLT_EPSILON):
 *   - TOL_ROT (32 ε ≈ 3.8e-6): an entry of a rotation built in float through a few
 *     products and conversions (each entry a sum of ≤ 3 products of values ≤ 1, a few
 *     such steps chained, plus float sin/cos within 1 ulp) carries at most ~10-20
 *     roundings of size ε; 32 ε leaves headroom without hiding a wrong sign or term,
 *     which would show up at the 1e-2 level or more.
 *   - TOL_ANGLE: angles recovered with atan2 from such entries; away from a singularity
 *     by δ the conditioning is 1/sin δ, see the Euler tests.
 * Random inputs come from a fixed-seed generator, so failures are reproducible. */
#include "test_common.h"

#include "marey/math.h"

#include <float.h>
#include <string.h>

#define EPS FLT_EPSILON
#define TOL_ROT (32 * EPS)

/* ---- helpers ------------------------------------------------------------------------- */

static uint64_t rng_state = 0x9E3779B97F4A7C15ull;

static float frand(float lo, float hi)
{
    /* xorshift64*: 24 random bits mapped to [lo, hi]. */
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    uint64_t r = rng_state * 0x2545F4914F6CDD1Dull;
    return lo + (hi - lo) * (float)(r >> 40) / (float)(1u << 24);
}

static marey_vec3 rand_vec3(float lo, float hi) { return marey_vec3_make(frand(lo, hi), frand(lo, hi), frand(lo, hi)); }

static marey_quat rand_quat(void)
{
    for (;;) {
        marey_quat q = marey_quat_make(frand(-1, 1), frand(-1, 1), frand(-1, 1), frand(-1, 1));
        float l = marey_quat_length(q);
        if (l > 0.1f && l <= 1.0f) return marey_quat_scale(q, 1.0f / l);
    }
}

static float mat3_max_diff(marey_mat3 a, marey_mat3 b)
{
    float d = 0;
    for (int i = 0; i < 9; i++) d = fmaxf(d, fabsf(a.m[i] - b.m[i]));
    return d;
}

static float mat4_max_diff(marey_mat4 a, marey_mat4 b)
{
    float d = 0;
    for (int i = 0; i < 16; i++) d = fmaxf(d, fabsf(a.m[i] - b.m[i]));
    return d;
}

/* max |RᵀR − I|: 0 for an orthonormal matrix. */
static float orthonormality_error(marey_mat3 r)
{
    return mat3_max_diff(marey_mat3_mul(marey_mat3_transpose(r), r), marey_mat3_identity());
}

/* Distance between rotations q and p modulo the double cover. */
static float quat_diff(marey_quat a, marey_quat b)
{
    float d1 = fmaxf(fmaxf(fabsf(a.x - b.x), fabsf(a.y - b.y)), fmaxf(fabsf(a.z - b.z), fabsf(a.w - b.w)));
    float d2 = fmaxf(fmaxf(fabsf(a.x + b.x), fabsf(a.y + b.y)), fmaxf(fabsf(a.z + b.z), fabsf(a.w + b.w)));
    return fminf(d1, d2);
}

static void assert_vec3_near(marey_vec3 a, marey_vec3 b, float tol)
{
    assert_near(a.x, b.x, tol);
    assert_near(a.y, b.y, tol);
    assert_near(a.z, b.z, tol);
}

static marey_mat3 mat3_rows(float a, float b, float c, float d, float e, float f, float g, float h, float i)
{
    marey_mat3 m = {{a, d, g, b, e, h, c, f, i}};
    return m;
}

/* ---- mat3 / mat4 --------------------------------------------------------------------- */

static void test_mat3_basics(void **state)
{
    (void)state;
    marey_mat3 a = mat3_rows(1, 2, 3, 4, 5, 6, 7, 8, 10);
    /* Column-major storage: m[col*3 + row]; row 0 col 1 is 2. */
    assert_true(a.m[3] == 2.0f);
    marey_vec3 v = marey_mat3_mul_vec3(a, marey_vec3_make(1, 0, 0));
    assert_vec3_near(v, marey_vec3_make(1, 4, 7), 0);
    assert_near(marey_mat3_determinant(a), -3.0, 1e-6);
    marey_mat3 ai;
    assert_true(marey_mat3_inverse(a, &ai));
    /* Entries of a⁻¹ are ≤ 4 and a's ≤ 10: each product entry sums 3 terms ≤ 40. */
    assert_true(mat3_max_diff(marey_mat3_mul(a, ai), marey_mat3_identity()) < 40 * 3 * EPS);
    assert_true(mat3_max_diff(marey_mat3_transpose(marey_mat3_transpose(a)), a) == 0);
    /* Rx(90°) takes y to z: the right-handed, column-vector convention. */
    assert_vec3_near(marey_mat3_mul_vec3(marey_mat3_rotation_x(MAREY_PIF / 2), marey_vec3_make(0, 1, 0)),
                     marey_vec3_make(0, 0, 1), TOL_ROT);
    assert_vec3_near(marey_mat3_mul_vec3(marey_mat3_rotation_y(MAREY_PIF / 2), marey_vec3_make(0, 0, 1)),
                     marey_vec3_make(1, 0, 0), TOL_ROT);
    assert_vec3_near(marey_mat3_mul_vec3(marey_mat3_rotation_z(MAREY_PIF / 2), marey_vec3_make(1, 0, 0)),
                     marey_vec3_make(0, 1, 0), TOL_ROT);
}

static void test_mat3_singular(void **state)
{
    (void)state;
    marey_mat3 out = mat3_rows(9, 9, 9, 9, 9, 9, 9, 9, 9);
    /* Rank 2: the third row is 2·row2 − row1, det exactly 0 in double. */
    assert_false(marey_mat3_inverse(mat3_rows(1, 2, 3, 4, 5, 6, 7, 8, 9), &out));
    assert_true(mat3_max_diff(out, marey_mat3_identity()) == 0);
    marey_mat3 zero;
    memset(&zero, 0, sizeof zero);
    assert_false(marey_mat3_inverse(zero, &out));
    /* A tiny but regular matrix is invertible: the test is relative to its scale. */
    marey_mat3 tiny = marey_mat3_identity();
    for (int i = 0; i < 9; i++) tiny.m[i] *= 1e-10f;
    assert_true(marey_mat3_inverse(tiny, &out));
    assert_near(out.m[0], 1e10, 1e10 * 4 * EPS);
}

static void test_mat4_inverse(void **state)
{
    (void)state;
    for (int n = 0; n < 200; n++) {
        marey_mat4 m;
        /* Diagonally dominant: condition number below ~10, so M⁻¹M = I to ~100 ε. */
        for (int i = 0; i < 16; i++) m.m[i] = frand(-1, 1);
        for (int i = 0; i < 4; i++) m.m[i * 5] += 5.0f;
        marey_mat4 mi;
        assert_true(marey_mat4_inverse(m, &mi));
        assert_true(mat4_max_diff(marey_mat4_mul(mi, m), marey_mat4_identity()) < 100 * EPS);
        assert_true(mat4_max_diff(marey_mat4_mul(m, mi), marey_mat4_identity()) < 100 * EPS);
        /* det(M⁻¹) = 1 / det(M). */
        assert_near(marey_mat4_determinant(mi) * marey_mat4_determinant(m), 1.0, 100 * EPS);
    }
    /* A rigid transform's inverse is [Rᵀ, −Rᵀt]. */
    marey_mat4 rt = marey_mat4_mul(marey_mat4_translation(marey_vec3_make(1, 2, 3)),
                                   marey_mat4_from_quat(marey_quat_from_axis_angle(marey_vec3_make(1, 1, 0), 0.7f)));
    marey_mat4 ri;
    assert_true(marey_mat4_inverse(rt, &ri));
    assert_vec3_near(marey_mat4_transform_point(ri, marey_vec3_make(1, 2, 3)), marey_vec3_make(0, 0, 0), 8 * TOL_ROT);
    /* Singular: a zero column, and two equal rows. */
    marey_mat4 s = marey_mat4_identity();
    s.m[5] = 0;
    marey_mat4 out;
    assert_false(marey_mat4_inverse(s, &out));
    assert_true(mat4_max_diff(out, marey_mat4_identity()) == 0);
    marey_mat4 rows = marey_mat4_identity();
    rows.m[1] = 1; /* row 1 = (1 1 0 0) */
    rows.m[4] = 1; /* row 0 = (1 1 0 0) */
    assert_false(marey_mat4_inverse(rows, &out));
    assert_near(marey_mat4_determinant(rows), 0.0, 0);
}

static void test_affine(void **state)
{
    (void)state;
    marey_transform t = {{1, -2, 3}, marey_quat_normalize(marey_quat_make(0.2f, 0.3f, -0.1f, 0.9f)), {2, 0.5f, 3}};
    marey_transform u = {{-0.5f, 4, 1}, marey_quat_normalize(marey_quat_make(-0.4f, 0.1f, 0.5f, 0.7f)), {1, 1.5f, 0.25f}};
    marey_mat4 a = marey_transform_to_mat4(t), b = marey_transform_to_mat4(u);
    marey_affine aa = marey_affine_from_mat4(a), ab = marey_affine_from_mat4(b);
    /* Entries up to ~12: products carry ~12·4 ε each. */
    assert_true(mat4_max_diff(marey_affine_to_mat4(marey_affine_mul(aa, ab)), marey_mat4_mul(a, b)) < 64 * EPS * 12);
    marey_vec3 p = marey_vec3_make(0.3f, -0.7f, 2);
    assert_vec3_near(marey_affine_transform_point(aa, p), marey_mat4_transform_point(a, p), 0);
    assert_vec3_near(marey_affine_transform_vector(aa, p), marey_mat4_transform_vector(a, p), 0);
    marey_affine ai;
    assert_true(marey_affine_inverse(aa, &ai));
    assert_vec3_near(marey_affine_transform_point(ai, marey_affine_transform_point(aa, p)), p, 64 * EPS * 4);
    marey_affine sing = marey_affine_identity();
    sing.m[4] = 0;
    assert_false(marey_affine_inverse(sing, &ai));
}

static void test_mat4_projection(void **state)
{
    (void)state;
    marey_vec3 eye = {1, 2, 5}, target = {0, 1, 0}, up = {0, 1, 0};
    marey_mat4 v = marey_mat4_look_at(eye, target, up);
    assert_vec3_near(marey_mat4_transform_point(v, eye), marey_vec3_make(0, 0, 0), 8 * TOL_ROT);
    /* The target lies on the view's −Z axis at its distance. */
    float dist = marey_vec3_distance(eye, target);
    assert_vec3_near(marey_mat4_transform_point(v, target), marey_vec3_make(0, 0, -dist), 8 * TOL_ROT);
    assert_true(orthonormality_error(marey_mat4_to_mat3(v)) < TOL_ROT);
    assert_near(marey_mat4_determinant(v), 1.0, TOL_ROT);
    /* Degenerate: up parallel to the view direction, and eye == target. */
    marey_mat4 d1 = marey_mat4_look_at(marey_vec3_make(0, 0, 0), marey_vec3_make(0, 3, 0), up);
    marey_mat4 d2 = marey_mat4_look_at(eye, eye, up);
    assert_true(orthonormality_error(marey_mat4_to_mat3(d1)) < TOL_ROT);
    assert_true(orthonormality_error(marey_mat4_to_mat3(d2)) < TOL_ROT);
    assert_vec3_near(marey_mat4_transform_point(d1, marey_vec3_make(0, 3, 0)), marey_vec3_make(0, 0, -3), 8 * TOL_ROT);

    /* OpenGL clip space: z = −near → NDC −1, z = −far → +1, the frustum edge → ±1. */
    float n = 0.1f, f = 100.0f, fovy = 1.0f, aspect = 1.5f;
    marey_mat4 p = marey_mat4_perspective(fovy, aspect, n, f);
    marey_vec4 cn = marey_mat4_mul_vec4(p, marey_vec4_make(0, 0, -n, 1));
    marey_vec4 cf = marey_mat4_mul_vec4(p, marey_vec4_make(0, 0, -f, 1));
    /* The depth mapping divides by ~(f−n)/n: a relative error of ~1e-5. */
    assert_near(cn.z / cn.w, -1.0, 1e-5);
    assert_near(cf.z / cf.w, 1.0, 1e-5);
    float yt = 2 * tanf(fovy / 2);
    marey_vec4 ce = marey_mat4_mul_vec4(p, marey_vec4_make(yt * aspect, yt, -2, 1));
    assert_near(ce.x / ce.w, 1.0, 8 * EPS);
    assert_near(ce.y / ce.w, 1.0, 8 * EPS);

    marey_mat4 o = marey_mat4_ortho(-2, 4, -1, 3, 1, 11);
    marey_vec4 lo = marey_mat4_mul_vec4(o, marey_vec4_make(-2, -1, -1, 1));
    marey_vec4 hi = marey_mat4_mul_vec4(o, marey_vec4_make(4, 3, -11, 1));
    assert_vec3_near(marey_vec3_make(lo.x, lo.y, lo.z), marey_vec3_make(-1, -1, -1), 8 * EPS);
    assert_vec3_near(marey_vec3_make(hi.x, hi.y, hi.z), marey_vec3_make(1, 1, 1), 8 * EPS);
}

static void test_normal_matrix(void **state)
{
    (void)state;
    /* Under non-uniform scale a normal transformed by M itself tilts off the surface;
     * by the inverse transpose it stays perpendicular to every transformed tangent. */
    marey_transform t = {{1, 2, 3}, marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 0.5f), {3, 0.5f, 1}};
    marey_mat4 m = marey_transform_to_mat4(t);
    marey_mat3 nm = marey_mat4_normal_matrix(m);
    marey_vec3 nrm = marey_vec3_normalize(marey_vec3_make(1, 1, 0));
    marey_vec3 tan = marey_vec3_make(1, -1, 0);
    marey_vec3 tn = marey_mat4_transform_vector(m, tan);
    assert_near(marey_vec3_dot(marey_mat3_mul_vec3(nm, nrm), tn), 0.0, 16 * EPS * 3);
    assert_true(fabsf(marey_vec3_dot(marey_mat4_transform_vector(m, nrm), tn)) > 0.5f);
}

/* ---- orthonormalisation and matrix lerp ---------------------------------------------- */

static void test_mat3_lerp_is_not_rotation(void **state)
{
    (void)state;
    marey_mat3 a = marey_mat3_identity();
    marey_mat3 b = marey_mat3_rotation_z(MAREY_PIF / 2);
    marey_mat3 mid = marey_mat3_lerp(a, b, 0.5f);
    /* Columns of ½(I + Rz(90°)) have length √2/2 and det ½: far from a rotation. */
    assert_true(orthonormality_error(mid) > 0.4f);
    assert_near(marey_mat3_determinant(mid), 0.5, 4 * EPS);
    marey_mat3 fixed = marey_mat3_orthonormalize(mid);
    assert_true(orthonormality_error(fixed) < TOL_ROT);
    assert_near(marey_mat3_determinant(fixed), 1.0, TOL_ROT);
    /* The polar factor of ½(A + B) for two rotations is the geodesic midpoint: here
     * Rz(45°), what slerp gives. */
    assert_true(mat3_max_diff(fixed, marey_mat3_rotation_z(MAREY_PIF / 4)) < TOL_ROT);
    for (int n = 0; n < 50; n++) {
        marey_quat qa = rand_quat(), qb = rand_quat();
        if (marey_quat_dot(qa, qb) < 0.2f) continue; /* keep the arc below ~157° */
        marey_mat3 l = marey_mat3_lerp(marey_quat_to_mat3(qa), marey_quat_to_mat3(qb), 0.5f);
        marey_mat3 s = marey_quat_to_mat3(marey_quat_slerp(qa, qb, 0.5f));
        /* The polar iteration is in double; the loss is the float lerp's rounding
         * magnified by 1/σ_min ≤ ~6 at this arc. */
        assert_true(mat3_max_diff(marey_mat3_orthonormalize(l), s) < 4 * TOL_ROT);
    }
}

static void test_orthonormalize_degenerate(void **state)
{
    (void)state;
    marey_mat3 zero;
    memset(&zero, 0, sizeof zero);
    assert_true(mat3_max_diff(marey_mat3_orthonormalize(zero), marey_mat3_identity()) == 0);
    /* Rank 2: a zero third column is completed by the cross product of the others. */
    marey_mat3 r2 = marey_quat_to_mat3(marey_quat_from_axis_angle(marey_vec3_make(1, 2, 3), 1.1f));
    marey_mat3 cut = r2;
    cut.m[6] = cut.m[7] = cut.m[8] = 0;
    assert_true(mat3_max_diff(marey_mat3_orthonormalize(cut), r2) < TOL_ROT);
    /* Rank 1: one direction survives, the frame is any right-handed completion. */
    marey_mat3 r1 = mat3_rows(2, 4, 0, 0, 0, 0, 0, 0, 0);
    marey_mat3 o1 = marey_mat3_orthonormalize(r1);
    assert_true(orthonormality_error(o1) < TOL_ROT);
    assert_near(marey_mat3_determinant(o1), 1.0, TOL_ROT);
    assert_vec3_near(marey_vec3_make(o1.m[3], o1.m[4], o1.m[5]), marey_vec3_make(1, 0, 0), TOL_ROT);
    /* A reflection: the result is still a rotation (first column negated). */
    marey_mat3 refl = mat3_rows(-1, 0, 0, 0, 1, 0, 0, 0, 1);
    marey_mat3 orf = marey_mat3_orthonormalize(refl);
    assert_near(marey_mat3_determinant(orf), 1.0, TOL_ROT);
    assert_true(mat3_max_diff(orf, marey_mat3_identity()) < TOL_ROT);
    /* Noise on a rotation is removed, leaving the nearest rotation. */
    for (int n = 0; n < 50; n++) {
        marey_mat3 r = marey_quat_to_mat3(rand_quat());
        marey_mat3 noisy = r;
        for (int i = 0; i < 9; i++) noisy.m[i] += frand(-1e-3f, 1e-3f);
        marey_mat3 o = marey_mat3_orthonormalize(noisy);
        assert_true(orthonormality_error(o) < TOL_ROT);
        assert_near(marey_mat3_determinant(o), 1.0, TOL_ROT);
        assert_true(mat3_max_diff(o, r) < 3e-3f); /* within the noise's size */
    }
}

/* ---- TRS ----------------------------------------------------------------------------- */

static void test_transform_round_trip(void **state)
{
    (void)state;
    for (int n = 0; n < 200; n++) {
        marey_transform t = {rand_vec3(-10, 10), rand_quat(), rand_vec3(0.1f, 4)};
        if (n % 4 == 1) t.scale.y = -t.scale.y; /* a mirror */
        marey_mat4 m = marey_transform_to_mat4(t);
        marey_transform d;
        assert_true(marey_transform_from_mat4(m, &d));
        /* Rebuilt matrix: entries ≤ 4·1 from R S, with ~32 ε relative error. */
        assert_true(mat4_max_diff(marey_transform_to_mat4(d), m) < 4 * TOL_ROT);
        if (t.scale.y > 0) {
            assert_vec3_near(d.scale, t.scale, 4 * TOL_ROT);
            assert_true(quat_diff(d.rotation, t.rotation) < TOL_ROT * 8);
        } else {
            /* The sign goes to scale.x; the rotation absorbs the remaining 180° turn. */
            assert_true(d.scale.x < 0);
            assert_near(fabsf(d.scale.x), t.scale.x, 4 * TOL_ROT);
        }
        assert_vec3_near(d.translation, t.translation, 0);
        marey_vec3 p = rand_vec3(-1, 1);
        assert_vec3_near(marey_transform_point(t, p), marey_mat4_transform_point(m, p), 4 * 10 * TOL_ROT);
    }
    /* A zero scale keeps the matrix reproducible. */
    marey_transform z = {{1, 2, 3}, marey_quat_from_axis_angle(marey_vec3_make(0, 1, 0), 0.4f), {2, 0, 1}};
    marey_transform dz;
    marey_mat4 mz = marey_transform_to_mat4(z);
    assert_true(marey_transform_from_mat4(mz, &dz));
    assert_near(dz.scale.y, 0.0, 0);
    assert_true(mat4_max_diff(marey_transform_to_mat4(dz), mz) < 4 * TOL_ROT);
    /* A projective matrix is refused. */
    marey_mat4 proj = marey_mat4_perspective(1, 1, 0.1f, 10);
    assert_false(marey_transform_from_mat4(proj, &dz));
}

static void test_transform_mul_inverse(void **state)
{
    (void)state;
    for (int n = 0; n < 100; n++) {
        float s = frand(0.2f, 3);
        marey_transform a = {rand_vec3(-5, 5), rand_quat(), {s, s, s}};
        marey_transform b = {rand_vec3(-5, 5), rand_quat(), rand_vec3(0.2f, 3)};
        marey_mat4 ab = marey_mat4_mul(marey_transform_to_mat4(a), marey_transform_to_mat4(b));
        /* Exact for a uniform scale of a. Entries ≤ ~50 (translations 5·3·3). */
        assert_true(mat4_max_diff(marey_transform_to_mat4(marey_transform_mul(a, b)), ab) < 50 * TOL_ROT);
        marey_mat4 ai;
        assert_true(marey_mat4_inverse(marey_transform_to_mat4(a), &ai));
        assert_true(mat4_max_diff(marey_transform_to_mat4(marey_transform_inverse(a)), ai) < 50 * TOL_ROT);
        marey_transform id = marey_transform_mul(a, marey_transform_inverse(a));
        assert_vec3_near(id.translation, marey_vec3_make(0, 0, 0), 50 * TOL_ROT);
        assert_true(quat_diff(id.rotation, marey_quat_identity()) < TOL_ROT);
    }
    marey_transform zs = {{1, 1, 1}, marey_quat_identity(), {0, 2, 1}};
    marey_transform zi = marey_transform_inverse(zs);
    assert_near(zi.scale.x, 0.0, 0);
    assert_near(zi.scale.y, 0.5, 0);
}

/* ---- quaternions --------------------------------------------------------------------- */

static void test_quat_degenerate(void **state)
{
    (void)state;
    marey_quat zero = {0, 0, 0, 0};
    assert_true(quat_diff(marey_quat_normalize(zero), marey_quat_identity()) == 0);
    assert_true(quat_diff(marey_quat_inverse(zero), marey_quat_identity()) == 0);
    assert_true(mat3_max_diff(marey_quat_to_mat3(zero), marey_mat3_identity()) == 0);
    marey_quat nanq = {NAN, 0, 0, 1};
    assert_true(quat_diff(marey_quat_normalize(nanq), marey_quat_identity()) == 0);
    /* Zero-length axes give the identity / leave vectors unchanged. */
    marey_vec3 z = {0, 0, 0}, v = {1, 2, 3};
    assert_true(quat_diff(marey_quat_from_axis_angle(z, 1.0f), marey_quat_identity()) == 0);
    assert_true(mat3_max_diff(marey_mat3_from_axis_angle(z, 1.0f), marey_mat3_identity()) == 0);
    assert_vec3_near(marey_rodrigues_rotate(v, z, 1.0f), v, 0);
    marey_vec3 axis;
    float angle;
    marey_quat_to_axis_angle(marey_quat_identity(), &axis, &angle);
    assert_vec3_near(axis, marey_vec3_make(1, 0, 0), 0);
    assert_near(angle, 0.0, 0);
    marey_quat_to_axis_angle(zero, &axis, &angle);
    assert_near(angle, 0.0, 0);
    assert_true(quat_diff(marey_quat_log(zero), marey_quat_make(0, 0, 0, 0)) == 0);
    assert_true(quat_diff(marey_quat_from_to(z, v), marey_quat_identity()) == 0);
    /* A non-unit quaternion still gives a rotation matrix (of q/|q|). */
    marey_quat big = marey_quat_scale(marey_quat_from_axis_angle(v, 0.8f), 3.0f);
    assert_true(orthonormality_error(marey_quat_to_mat3(big)) < TOL_ROT);
    assert_true(quat_diff(marey_quat_mul(big, marey_quat_inverse(big)), marey_quat_identity()) < 8 * EPS);
}

static void test_quat_double_cover(void **state)
{
    (void)state;
    for (int n = 0; n < 200; n++) {
        marey_quat q = rand_quat();
        marey_mat3 a = marey_quat_to_mat3(q), b = marey_quat_to_mat3(marey_quat_negate(q));
        /* Every entry is a sum of products of pairs of components: bit-identical. */
        assert_true(mat3_max_diff(a, b) == 0);
        marey_vec3 v = rand_vec3(-1, 1);
        assert_vec3_near(marey_quat_rotate(q, v), marey_quat_rotate(marey_quat_negate(q), v), 8 * EPS);
        assert_near(marey_quat_angle_between(q, marey_quat_negate(q)), 0.0, 1e-3);
        /* The rotation matrix agrees with q v q*. */
        assert_vec3_near(marey_mat3_mul_vec3(a, v), marey_quat_rotate(q, v), 2 * TOL_ROT);
    }
}

static void test_rodrigues_matches_quaternion(void **state)
{
    (void)state;
    for (int n = 0; n < 200; n++) {
        marey_vec3 axis = rand_vec3(-2, 2), v = rand_vec3(-3, 3);
        float angle = frand(-7, 7);
        marey_vec3 r1 = marey_rodrigues_rotate(v, axis, angle);
        marey_vec3 r2 = marey_quat_rotate(marey_quat_from_axis_angle(axis, angle), v);
        marey_vec3 r3 = marey_mat3_mul_vec3(marey_mat3_from_axis_angle(axis, angle), v);
        /* |v| ≤ 3√3, so absolute errors scale by ~5. */
        assert_vec3_near(r1, r2, 5 * TOL_ROT);
        assert_vec3_near(r1, r3, 5 * TOL_ROT);
        assert_near(marey_vec3_length(r1), marey_vec3_length(v), 5 * TOL_ROT);
    }
}

static void test_shepperd(void **state)
{
    (void)state;
    /* 180° turns: w = 0, the case where dividing by w (the naive method) fails. */
    const marey_vec3 axes[] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {0, 1, -1}, {1, 1, 1}, {-1, 2, 3}};
    for (size_t i = 0; i < sizeof axes / sizeof axes[0]; i++) {
        marey_quat q = marey_quat_from_axis_angle(axes[i], MAREY_PIF);
        marey_mat3 m = marey_quat_to_mat3(q);
        marey_quat r = marey_quat_from_mat3(m);
        assert_true(quat_diff(r, q) < TOL_ROT);
        assert_near(marey_quat_length(r), 1.0, 4 * EPS);
        assert_true(mat3_max_diff(marey_quat_to_mat3(r), m) < TOL_ROT);
    }
    /* The exact axis matrices diag(1,-1,-1) etc. */
    marey_quat rx = marey_quat_from_mat3(mat3_rows(1, 0, 0, 0, -1, 0, 0, 0, -1));
    assert_true(quat_diff(rx, marey_quat_make(1, 0, 0, 0)) == 0);
    marey_quat ry = marey_quat_from_mat3(mat3_rows(-1, 0, 0, 0, 1, 0, 0, 0, -1));
    assert_true(quat_diff(ry, marey_quat_make(0, 1, 0, 0)) == 0);
    marey_quat rz = marey_quat_from_mat3(mat3_rows(-1, 0, 0, 0, -1, 0, 0, 0, 1));
    assert_true(quat_diff(rz, marey_quat_make(0, 0, 1, 0)) == 0);
    assert_true(quat_diff(marey_quat_from_mat3(marey_mat3_identity()), marey_quat_identity()) == 0);
    for (int n = 0; n < 1000; n++) {
        marey_quat q = rand_quat();
        marey_quat r = marey_quat_from_mat3(marey_quat_to_mat3(q));
        assert_true(r.w >= 0);
        assert_true(quat_diff(r, q) < TOL_ROT);
    }
}

static void test_axis_angle_exp_log(void **state)
{
    (void)state;
    for (int n = 0; n < 200; n++) {
        marey_vec3 axis = marey_vec3_normalize(rand_vec3(-1, 1));
        float angle = frand(0.01f, 3.1f);
        marey_quat q = marey_quat_from_axis_angle(axis, angle);
        marey_vec3 a2;
        float ang2;
        marey_quat_to_axis_angle(q, &a2, &ang2);
        assert_near(ang2, angle, 4 * TOL_ROT);
        assert_vec3_near(a2, axis, 4 * TOL_ROT / sinf(angle / 2));
        /* The shorter of q and -q: −q is the same rotation, angle still ≤ π. */
        marey_quat_to_axis_angle(marey_quat_negate(q), &a2, &ang2);
        assert_near(ang2, angle, 4 * TOL_ROT);
        marey_quat l = marey_quat_log(q);
        assert_vec3_near(marey_vec3_make(l.x, l.y, l.z), marey_vec3_scale(axis, angle / 2), 4 * TOL_ROT);
        assert_near(l.w, 0.0, 0);
        assert_true(quat_diff(marey_quat_exp(l), q) < 4 * TOL_ROT);
        marey_quat h = marey_quat_pow(q, 0.5f);
        assert_true(quat_diff(marey_quat_mul(h, h), q) < 4 * TOL_ROT);
        assert_true(quat_diff(marey_quat_pow(q, 1.0f), q) < 4 * TOL_ROT);
        assert_true(quat_diff(marey_quat_pow(q, 0.0f), marey_quat_identity()) < 4 * TOL_ROT);
    }
    /* Tiny vector parts: exp keeps its first-order term (no 0/0). */
    marey_quat e = marey_quat_exp(marey_quat_make(1e-20f, 0, 0, 0));
    assert_near(e.x, 1e-20, 1e-26);
    assert_near(e.w, 1.0, 0);
    /* q = −1: log has length π (a full 2π turn), exp gives −1 back. */
    marey_quat m1 = marey_quat_exp(marey_quat_log(marey_quat_make(0, 0, 0, -1)));
    assert_near(m1.w, -1.0, 4 * EPS);
}

static void test_from_to(void **state)
{
    (void)state;
    for (int n = 0; n < 200; n++) {
        marey_vec3 a = rand_vec3(-2, 2), b = rand_vec3(-2, 2);
        marey_quat q = marey_quat_from_to(a, b);
        marey_vec3 an = marey_vec3_normalize(a), bn = marey_vec3_normalize(b);
        assert_vec3_near(marey_quat_rotate(q, an), bn, 2 * TOL_ROT);
        /* Shortest arc: the rotation angle is the angle between the vectors. */
        marey_vec3 axis;
        float ang;
        marey_quat_to_axis_angle(q, &axis, &ang);
        assert_near(ang, acosf(marey_clampf(marey_vec3_dot(an, bn), -1, 1)), 1e-3);
    }
    /* Antipodal vectors: a 180° turn about some axis perpendicular to a. */
    const marey_vec3 vs[] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}, {0.3f, -0.2f, 0.9f}};
    for (size_t i = 0; i < sizeof vs / sizeof vs[0]; i++) {
        marey_vec3 a = vs[i];
        marey_quat q = marey_quat_from_to(a, marey_vec3_neg(a));
        assert_near(marey_quat_length(q), 1.0, 4 * EPS);
        assert_vec3_near(marey_quat_rotate(q, marey_vec3_normalize(a)), marey_vec3_normalize(marey_vec3_neg(a)), 2 * TOL_ROT);
        assert_near(q.w, 0.0, 4 * EPS);
    }
    marey_quat same = marey_quat_from_to(marey_vec3_make(0, 2, 0), marey_vec3_make(0, 5, 0));
    assert_true(quat_diff(same, marey_quat_identity()) == 0);
}

/* ---- interpolation ------------------------------------------------------------------- */

static void test_slerp_constant_speed(void **state)
{
    (void)state;
    marey_quat a = marey_quat_from_axis_angle(marey_vec3_make(0.2f, 1, 0.1f), -0.3f);
    marey_quat b = marey_quat_from_axis_angle(marey_vec3_make(1, -0.5f, 0.3f), 2.6f);
    enum { N = 64 };
    float smin = 1e9f, smax = 0, lmin = 1e9f, lmax = 0;
    marey_quat ps = a, pl = a;
    for (int i = 1; i <= N; i++) {
        float t = (float)i / N;
        marey_quat s = marey_quat_slerp(a, b, t);
        marey_quat l = marey_quat_normalize(marey_quat_lerp(a, b, t));
        float ds = marey_quat_angle_between(ps, s), dl = marey_quat_angle_between(pl, l);
        smin = fminf(smin, ds);
        smax = fmaxf(smax, ds);
        lmin = fminf(lmin, dl);
        lmax = fmaxf(lmax, dl);
        ps = s;
        pl = l;
        assert_near(marey_quat_length(s), 1.0, 8 * EPS);
    }
    float total = marey_quat_angle_between(a, b);
    /* Each slerp step is total/N. The step (~0.04 rad) is measured by atan2 from a
     * quaternion product with ~ε absolute error, i.e. ~1e-4 relative at worst. */
    assert_near(smin, total / N, 1e-3 * total / N);
    assert_near(smax, total / N, 1e-3 * total / N);
    /* Normalised lerp speeds up in the middle of a wide arc: its steps differ by far
     * more than slerp's (the chord's projection onto the sphere is not uniform). */
    assert_true(lmax / lmin > 1.3f);
    /* Endpoints and the shortest path: b and −b give the same slerp. */
    assert_true(quat_diff(marey_quat_slerp(a, b, 0), a) < 4 * EPS);
    assert_true(quat_diff(marey_quat_slerp(a, b, 1), b) < TOL_ROT);
    for (int i = 0; i <= 8; i++) {
        float t = (float)i / 8;
        assert_true(quat_diff(marey_quat_slerp(a, b, t), marey_quat_slerp(a, marey_quat_negate(b), t)) < TOL_ROT);
        assert_true(quat_diff(marey_quat_nlerp(a, b, t), marey_quat_nlerp(a, marey_quat_negate(b), t)) < TOL_ROT);
    }
    /* The shortest path through −b is at most π/2 on S³, so the rotation angle of each
     * half is at most π/2: not the long way round. */
    marey_quat far = marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 3.0f);
    marey_quat mid = marey_quat_slerp(marey_quat_identity(), marey_quat_negate(far), 0.5f);
    assert_near(marey_quat_angle_between(marey_quat_identity(), mid), 1.5, 4 * TOL_ROT);
}

static void test_slerp_small_angle(void **state)
{
    (void)state;
    marey_quat a = marey_quat_from_axis_angle(marey_vec3_make(1, 2, 3), 0.5f);
    marey_quat b = marey_quat_normalize(marey_quat_make(a.x + 1e-7f, a.y, a.z, a.w));
    for (int i = 0; i <= 4; i++) {
        marey_quat s = marey_quat_slerp(a, b, (float)i / 4);
        assert_true(isfinite(s.x) && isfinite(s.w));
        assert_near(marey_quat_length(s), 1.0, 4 * EPS);
        assert_true(quat_diff(s, a) < 1e-6f);
    }
    marey_quat same = marey_quat_slerp(a, a, 0.3f);
    assert_true(quat_diff(same, a) < 4 * EPS);
    /* slerp_long between q and −q (a full turn) stays finite and unit. */
    marey_quat h = marey_quat_slerp_long(a, marey_quat_negate(a), 0.5f);
    assert_near(marey_quat_length(h), 1.0, 8 * EPS);
    assert_near(marey_quat_angle_between(a, h), MAREY_PI, 1e-3);
    /* Lerp is not normalised: its midpoint between distant keys is short. */
    marey_quat l = marey_quat_lerp(marey_quat_identity(), marey_quat_make(1, 0, 0, 0), 0.5f);
    assert_near(marey_quat_length(l), sqrt(0.5), 4 * EPS);
}

/* Keys in one hemisphere chain and their squad control points. */
enum { NKEYS = 5 };
static void squad_setup(marey_quat q[NKEYS], marey_quat s[NKEYS], bool naive)
{
    for (int i = 0; i < NKEYS; i++) {
        q[i] = marey_quat_from_axis_angle(rand_vec3(-1, 1), frand(0.2f, 2.5f));
        if (i > 0 && marey_quat_dot(q[i], q[i - 1]) < 0) q[i] = marey_quat_negate(q[i]);
    }
    for (int i = 0; i < NKEYS; i++) {
        int p = i > 0 ? i - 1 : 0, n = i < NKEYS - 1 ? i + 1 : NKEYS - 1;
        s[i] = naive ? q[i] : marey_quat_squad_control(q[p], q[i], q[n]);
    }
}

static marey_quat squad_seg(const marey_quat *q, const marey_quat *s, int i, float t)
{
    return marey_quat_squad(q[i], s[i], s[i + 1], q[i + 1], t);
}

/* Largest component difference between the left and right derivative at interior keys,
 * by second-order one-sided differences, h = 1e-2: truncation ~h²|q'''|/3 ≈ 1e-4·|q'''|,
 * rounding ~ε/h ≈ 1e-5. */
static float squad_kink(const marey_quat *q, const marey_quat *s)
{
    const float h = 1e-2f;
    float worst = 0;
    for (int i = 1; i < NKEYS - 1; i++) {
        marey_quat l0 = squad_seg(q, s, i - 1, 1), l1 = squad_seg(q, s, i - 1, 1 - h), l2 = squad_seg(q, s, i - 1, 1 - 2 * h);
        marey_quat r0 = squad_seg(q, s, i, 0), r1 = squad_seg(q, s, i, h), r2 = squad_seg(q, s, i, 2 * h);
        const float *L0 = &l0.x, *L1 = &l1.x, *L2 = &l2.x, *R0 = &r0.x, *R1 = &r1.x, *R2 = &r2.x;
        for (int c = 0; c < 4; c++) {
            float dl = (3 * L0[c] - 4 * L1[c] + L2[c]) / (2 * h);
            float dr = (-3 * R0[c] + 4 * R1[c] - R2[c]) / (2 * h);
            worst = fmaxf(worst, fabsf(dl - dr));
        }
    }
    return worst;
}

static void test_squad_keys_and_c1(void **state)
{
    (void)state;
    float worst_good = 0, worst_naive_min = 1e9f;
    for (int trial = 0; trial < 20; trial++) {
        marey_quat q[NKEYS], s[NKEYS];
        uint64_t seed = rng_state;
        squad_setup(q, s, false);
        for (int i = 0; i < NKEYS - 1; i++) {
            assert_true(quat_diff(squad_seg(q, s, i, 0), q[i]) < 4 * EPS);
            assert_true(quat_diff(squad_seg(q, s, i, 1), q[i + 1]) < TOL_ROT);
            assert_near(marey_quat_length(squad_seg(q, s, i, 0.37f)), 1.0, 8 * EPS);
        }
        worst_good = fmaxf(worst_good, squad_kink(q, s));
        /* The same keys with s_i = q_i (plain slerp-like tangents) are not C1. */
        rng_state = seed;
        squad_setup(q, s, true);
        worst_naive_min = fminf(worst_naive_min, squad_kink(q, s));
    }
    /* Derivatives are O(1) (angles up to 2.5 rad per segment); 5e-3 is above the
     * finite-difference error estimated at squad_kink, and the naive control points
     * miss by far more on every trial. */
    assert_true(worst_good < 5e-3f);
    assert_true(worst_naive_min > 5e-2f);
}

/* ---- Euler angles -------------------------------------------------------------------- */

static void test_euler_names(void **state)
{
    (void)state;
    marey_euler_order o;
    for (int i = 0; i < MAREY_EULER_ORDER_COUNT; i++) {
        const char *n = marey_euler_order_name((marey_euler_order)i);
        assert_non_null(n);
        assert_true(marey_euler_order_parse(n, &o));
        assert_int_equal(o, i);
    }
    assert_true(marey_euler_order_parse("zyx", &o));
    assert_int_equal(o, MAREY_EULER_ZYX);
    assert_false(marey_euler_order_parse("XXY", &o));
    assert_false(marey_euler_order_parse("XYZW", &o));
    assert_false(marey_euler_order_parse("XY", &o));
    assert_false(marey_euler_order_parse(NULL, &o));
    assert_null(marey_euler_order_name(MAREY_EULER_ORDER_COUNT));
    int ax[3];
    marey_euler_order_axes(MAREY_EULER_ZXZ, ax);
    assert_int_equal(ax[0], 2);
    assert_int_equal(ax[1], 0);
    assert_int_equal(ax[2], 2);
}

static void test_euler_convention(void **state)
{
    (void)state;
    /* Intrinsic XYZ = Rx(a) Ry(b) Rz(c); the quaternion agrees with the matrix. */
    marey_vec3 e = {0.3f, -0.7f, 1.9f};
    marey_mat3 expect = marey_mat3_mul(marey_mat3_mul(marey_mat3_rotation_x(e.x), marey_mat3_rotation_y(e.y)),
                                       marey_mat3_rotation_z(e.z));
    assert_true(mat3_max_diff(marey_euler_to_mat3(e, MAREY_EULER_XYZ), expect) == 0);
    marey_mat3 zxz = marey_mat3_mul(marey_mat3_mul(marey_mat3_rotation_z(e.x), marey_mat3_rotation_x(e.y)),
                                    marey_mat3_rotation_z(e.z));
    assert_true(mat3_max_diff(marey_euler_to_mat3(e, MAREY_EULER_ZXZ), zxz) == 0);
    for (int o = 0; o < MAREY_EULER_ORDER_COUNT; o++)
        assert_true(mat3_max_diff(marey_quat_to_mat3(marey_euler_to_quat(e, (marey_euler_order)o)),
                                  marey_euler_to_mat3(e, (marey_euler_order)o)) < TOL_ROT);
    /* The lecture's example: [π,0,0] and [0,π,π] in XYZ are both diag(1,−1,−1). */
    marey_mat3 d = mat3_rows(1, 0, 0, 0, -1, 0, 0, 0, -1);
    marey_mat3 m1 = marey_euler_to_mat3(marey_vec3_make(MAREY_PIF, 0, 0), MAREY_EULER_XYZ);
    marey_mat3 m2 = marey_euler_to_mat3(marey_vec3_make(0, MAREY_PIF, MAREY_PIF), MAREY_EULER_XYZ);
    /* sin(float π) = −8.7e-8 ≈ ε: the off-diagonal zeros come out at that level. */
    assert_true(mat3_max_diff(m1, d) < 4 * EPS);
    assert_true(mat3_max_diff(m2, d) < 4 * EPS);
    assert_true(quat_diff(marey_euler_to_quat(marey_vec3_make(MAREY_PIF, 0, 0), MAREY_EULER_XYZ),
                          marey_euler_to_quat(marey_vec3_make(0, MAREY_PIF, MAREY_PIF), MAREY_EULER_XYZ)) < 4 * EPS);
    /* Euler lerp is component-wise. */
    marey_vec3 l = marey_euler_lerp(marey_vec3_make(0, 1, 2), marey_vec3_make(2, 3, 4), 0.25f);
    assert_vec3_near(l, marey_vec3_make(0.5f, 1.5f, 2.5f), 0);
}

static bool order_is_proper(int o) { return o >= MAREY_EULER_XYX; }

static marey_vec3 rand_euler(int o, float margin)
{
    float b = order_is_proper(o) ? frand(margin, MAREY_PIF - margin)
                                 : frand(-MAREY_PIF / 2 + margin, MAREY_PIF / 2 - margin);
    /* First and third strictly inside (−π, π) so the expected value is unambiguous. */
    return marey_vec3_make(frand(-3.1f, 3.1f), b, frand(-3.1f, 3.1f));
}

static void test_euler_round_trip(void **state)
{
    (void)state;
    /* 0.05 rad from the singularity: the first and third angles are conditioned by
     * 1/sin(0.05) ≈ 20, so 20 · TOL_ROT bounds their error; the middle one and the
     * rebuilt matrix stay at TOL_ROT-level. */
    const float margin = 0.05f, tol_angle = 20 * TOL_ROT;
    for (int o = 0; o < MAREY_EULER_ORDER_COUNT; o++) {
        for (int n = 0; n < 300; n++) {
            marey_vec3 e = rand_euler(o, margin), r;
            marey_mat3 m = marey_euler_to_mat3(e, (marey_euler_order)o);
            bool locked = marey_euler_from_mat3(m, (marey_euler_order)o, &r);
            if (locked || fabsf(r.x - e.x) > tol_angle || fabsf(r.y - e.y) > tol_angle || fabsf(r.z - e.z) > tol_angle)
                fail_msg("order %s: (%.7g %.7g %.7g) -> (%.7g %.7g %.7g) lock %d", marey_euler_order_name((marey_euler_order)o),
                         e.x, e.y, e.z, r.x, r.y, r.z, locked);
            assert_true(mat3_max_diff(marey_euler_to_mat3(r, (marey_euler_order)o), m) < TOL_ROT);

            marey_quat q = marey_euler_to_quat(e, (marey_euler_order)o);
            locked = marey_euler_from_quat(q, (marey_euler_order)o, &r);
            assert_false(locked);
            assert_near(r.x, e.x, tol_angle);
            assert_near(r.y, e.y, tol_angle);
            assert_near(r.z, e.z, tol_angle);
            assert_true(quat_diff(marey_euler_to_quat(r, (marey_euler_order)o), q) < TOL_ROT);
        }
    }
}

static void test_euler_gimbal_lock(void **state)
{
    (void)state;
    for (int o = 0; o < MAREY_EULER_ORDER_COUNT; o++) {
        const float mids_tb[2] = {MAREY_PIF / 2, -MAREY_PIF / 2}, mids_pr[2] = {0, MAREY_PIF};
        for (int k = 0; k < 2; k++) {
            for (int n = 0; n < 50; n++) {
                marey_vec3 e = {frand(-3, 3), order_is_proper(o) ? mids_pr[k] : mids_tb[k], frand(-3, 3)};
                marey_mat3 m = marey_euler_to_mat3(e, (marey_euler_order)o);
                marey_vec3 r;
                assert_true(marey_euler_from_mat3(m, (marey_euler_order)o, &r));
                /* Documented resolution: the third angle is 0, the first takes it all. */
                assert_near(r.z, 0.0, 0);
                assert_near(r.y, e.y, 1e-6 * 4);
                /* Reproduces the matrix: the only loss is the dropped cos(middle) of
                 * at most 1e-6 (the lock threshold) in a few entries. */
                assert_true(mat3_max_diff(marey_euler_to_mat3(r, (marey_euler_order)o), m) < 2e-6f + TOL_ROT);
                marey_quat q = marey_euler_to_quat(e, (marey_euler_order)o);
                assert_true(marey_euler_from_quat(q, (marey_euler_order)o, &r));
                assert_true(quat_diff(marey_euler_to_quat(r, (marey_euler_order)o), q) < 2e-6f + TOL_ROT);
            }
        }
        /* Just outside the threshold: not reported, still exact. */
        marey_vec3 e = {0.4f, order_is_proper(o) ? 1e-3f : MAREY_PIF / 2 - 1e-3f, -0.8f}, r;
        marey_mat3 m = marey_euler_to_mat3(e, (marey_euler_order)o);
        assert_false(marey_euler_from_mat3(m, (marey_euler_order)o, &r));
        assert_true(mat3_max_diff(marey_euler_to_mat3(r, (marey_euler_order)o), m) < TOL_ROT);
    }
    /* XYZ at +90°: Rx(a) Ry(90°) Rz(c) = Rx(a + c) Ry(90°). */
    marey_vec3 r;
    marey_euler_from_mat3(marey_euler_to_mat3(marey_vec3_make(0.5f, MAREY_PIF / 2, 0.25f), MAREY_EULER_XYZ),
                          MAREY_EULER_XYZ, &r);
    assert_near(r.x, 0.75, 4 * TOL_ROT);
}

/* ---- dual quaternions ---------------------------------------------------------------- */

static marey_dualquat rand_dq(void) { return marey_dualquat_from_rt(rand_quat(), rand_vec3(-5, 5)); }

static void test_dualquat_basics(void **state)
{
    (void)state;
    for (int n = 0; n < 200; n++) {
        marey_quat r = rand_quat();
        marey_vec3 t = rand_vec3(-5, 5), p = rand_vec3(-2, 2);
        marey_dualquat d = marey_dualquat_from_rt(r, t);
        marey_mat4 m = marey_dualquat_to_mat4(d);
        marey_mat4 expect = marey_mat4_mul(marey_mat4_translation(t), marey_mat4_from_quat(r));
        /* Translations up to 5√3: 10 · TOL_ROT absolute. */
        assert_true(mat4_max_diff(m, expect) < 10 * TOL_ROT);
        assert_vec3_near(marey_dualquat_transform_point(d, p), marey_mat4_transform_point(expect, p), 10 * TOL_ROT);
        assert_vec3_near(marey_dualquat_transform_vector(d, p), marey_mat4_transform_vector(expect, p), 4 * TOL_ROT);
        marey_quat r2;
        marey_vec3 t2;
        marey_dualquat_to_rt(d, &r2, &t2);
        assert_true(quat_diff(r2, r) < 4 * EPS);
        assert_vec3_near(t2, t, 10 * TOL_ROT);
        /* From a matrix (with a scale that the rigid part drops). */
        marey_dualquat dm = marey_dualquat_from_mat4(marey_mat4_mul(expect, marey_mat4_scaling(marey_vec3_make(2, 2, 2))));
        assert_vec3_near(marey_dualquat_transform_point(dm, p), marey_mat4_transform_point(expect, p), 10 * TOL_ROT);
        /* mul composes like the matrices; conjugate·d is the identity for unit d. */
        marey_dualquat e = rand_dq();
        marey_mat4 me = marey_dualquat_to_mat4(e);
        assert_true(mat4_max_diff(marey_dualquat_to_mat4(marey_dualquat_mul(d, e)), marey_mat4_mul(m, me)) < 40 * TOL_ROT);
    }
    marey_dualquat id = marey_dualquat_identity();
    assert_vec3_near(marey_dualquat_transform_point(id, marey_vec3_make(1, 2, 3)), marey_vec3_make(1, 2, 3), 0);
    marey_dualquat z = {{0, 0, 0, 0}, {1, 2, 3, 4}};
    marey_dualquat zn = marey_dualquat_normalize(z);
    assert_true(quat_diff(zn.real, marey_quat_identity()) == 0 && quat_diff(zn.dual, marey_quat_make(0, 0, 0, 0)) == 0);
    /* Conjugation of both parts: d ⊗ d̄ has real part |real|² and no vector part. */
    marey_dualquat d = rand_dq();
    marey_dualquat dd = marey_dualquat_mul(d, marey_dualquat_conjugate(d));
    assert_true(quat_diff(dd.real, marey_quat_identity()) < 4 * EPS);
}

static void test_dualquat_normalize(void **state)
{
    (void)state;
    for (int n = 0; n < 100; n++) {
        marey_dualquat d = rand_dq();
        marey_dualquat s = {marey_quat_scale(d.real, 2.5f), marey_quat_add(marey_quat_scale(d.dual, 2.5f),
                                                                          marey_quat_scale(d.real, 0.3f))};
        marey_dualquat u = marey_dualquat_normalize(s);
        assert_near(marey_quat_length(u.real), 1.0, 4 * EPS);
        assert_near(marey_quat_dot(u.real, u.dual), 0.0, 10 * TOL_ROT);
        assert_true(mat4_max_diff(marey_dualquat_to_mat4(u), marey_dualquat_to_mat4(d)) < 10 * TOL_ROT);
    }
}

static void check_rigid(marey_mat4 m)
{
    marey_mat3 r = marey_mat4_to_mat3(m);
    assert_true(orthonormality_error(r) < TOL_ROT);
    assert_near(marey_mat3_determinant(r), 1.0, TOL_ROT);
    assert_near(m.m[3], 0.0, 0);
    assert_near(m.m[15], 1.0, 0);
}

static void test_dualquat_blend_rigid(void **state)
{
    (void)state;
    for (int n = 0; n < 200; n++) {
        marey_dualquat d[3] = {rand_dq(), rand_dq(), rand_dq()};
        float w[3] = {frand(0, 1), frand(0, 1), frand(0, 1)};
        marey_dualquat b = marey_dualquat_blend(d, w, 2);
        marey_mat4 m = marey_dualquat_to_mat4(b);
        check_rigid(m);
        /* The unit condition holds, so the transform of a point matches the matrix. */
        assert_near(marey_quat_dot(b.real, b.dual), 0.0, 10 * TOL_ROT);
        marey_vec3 p = rand_vec3(-2, 2);
        assert_vec3_near(marey_dualquat_transform_point(b, p), marey_mat4_transform_point(m, p), 10 * TOL_ROT);
        /* Antipodality: −q for one input changes nothing. */
        marey_dualquat flipped[3] = {d[0], {marey_quat_negate(d[1].real), marey_quat_negate(d[1].dual)}, d[2]};
        marey_dualquat bf = marey_dualquat_blend(flipped, w, 3);
        assert_true(mat4_max_diff(marey_dualquat_to_mat4(bf), marey_dualquat_to_mat4(marey_dualquat_blend(d, w, 3))) <
                    10 * TOL_ROT);
        check_rigid(marey_dualquat_to_mat4(bf));
    }
    /* Weight 1 on one input gives that input. */
    marey_dualquat d[2] = {rand_dq(), rand_dq()};
    float w1[2] = {0, 1};
    assert_true(mat4_max_diff(marey_dualquat_to_mat4(marey_dualquat_blend(d, w1, 2)), marey_dualquat_to_mat4(d[1])) <
                10 * TOL_ROT);
    /* Two rotations about one axis blend to the rotation halfway, with translation. */
    marey_dualquat ra[2] = {marey_dualquat_from_rt(marey_quat_identity(), marey_vec3_make(0, 0, 0)),
                            marey_dualquat_from_rt(marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 1.0f),
                                                   marey_vec3_make(0, 0, 2))};
    float wh[2] = {0.5f, 0.5f};
    marey_dualquat h = marey_dualquat_blend(ra, wh, 2);
    marey_quat hr;
    marey_vec3 ht;
    marey_dualquat_to_rt(h, &hr, &ht);
    assert_true(quat_diff(hr, marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 0.5f)) < TOL_ROT);
    assert_vec3_near(ht, marey_vec3_make(0, 0, 1), TOL_ROT);
    /* No weights: the identity. */
    float w0[2] = {0, 0};
    marey_dualquat i0 = marey_dualquat_blend(ra, w0, 2);
    assert_true(quat_diff(i0.real, marey_quat_identity()) == 0);
    marey_dualquat i1 = marey_dualquat_blend(NULL, NULL, 0);
    assert_true(quat_diff(i1.real, marey_quat_identity()) == 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mat3_basics),
        cmocka_unit_test(test_mat3_singular),
        cmocka_unit_test(test_mat4_inverse),
        cmocka_unit_test(test_affine),
        cmocka_unit_test(test_mat4_projection),
        cmocka_unit_test(test_normal_matrix),
        cmocka_unit_test(test_mat3_lerp_is_not_rotation),
        cmocka_unit_test(test_orthonormalize_degenerate),
        cmocka_unit_test(test_transform_round_trip),
        cmocka_unit_test(test_transform_mul_inverse),
        cmocka_unit_test(test_quat_degenerate),
        cmocka_unit_test(test_quat_double_cover),
        cmocka_unit_test(test_rodrigues_matches_quaternion),
        cmocka_unit_test(test_shepperd),
        cmocka_unit_test(test_axis_angle_exp_log),
        cmocka_unit_test(test_from_to),
        cmocka_unit_test(test_slerp_constant_speed),
        cmocka_unit_test(test_slerp_small_angle),
        cmocka_unit_test(test_squad_keys_and_c1),
        cmocka_unit_test(test_euler_names),
        cmocka_unit_test(test_euler_convention),
        cmocka_unit_test(test_euler_round_trip),
        cmocka_unit_test(test_euler_gimbal_lock),
        cmocka_unit_test(test_dualquat_basics),
        cmocka_unit_test(test_dualquat_normalize),
        cmocka_unit_test(test_dualquat_blend_rigid),
    };
    return marey_test_run(tests, NULL, NULL);
}
