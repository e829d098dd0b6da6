/* mat4 transpose and the mat3 embedding, checked element by element and through the
 * identities they must satisfy: (Aᵀ)ᵀ = A, (AB)ᵀ = BᵀAᵀ, det Aᵀ = det A, and the
 * embedding of a rotation is the rotation's mat4 (marey_mat4_from_quat).
 *
 * Transposition and embedding only move floats: they are compared exactly. The products
 * and determinants round; entries of size <= 2 in products of 4 terms stay within
 * 4 · 4 · 2^-24 · 4 < 1e-5, the tolerance used. */
#include "test_common.h"

#include "marey/math.h"

#define TOL 1e-5

static marey_mat4 numbered(float base)
{
    marey_mat4 m;
    for (int i = 0; i < 16; i++) m.m[i] = base + (float)i * 0.125f - (float)(i % 3) * 0.5f;
    return m;
}

static void test_transpose_elements(void **state)
{
    (void)state;
    marey_mat4 a = numbered(0.25f);
    marey_mat4 t = marey_mat4_transpose(a);
    for (int c = 0; c < 4; c++)
        for (int r = 0; r < 4; r++) assert_true(t.m[c * 4 + r] == a.m[r * 4 + c]);
    marey_mat4 tt = marey_mat4_transpose(t);
    assert_memory_equal(&tt, &a, sizeof a);
    marey_mat4 id = marey_mat4_identity(), idt = marey_mat4_transpose(id);
    assert_memory_equal(&idt, &id, sizeof id);
}

static void test_transpose_identities(void **state)
{
    (void)state;
    marey_mat4 a = numbered(-1), b = numbered(0.5f);
    a.m[5] += 2; /* not singular */
    marey_mat4 abt = marey_mat4_transpose(marey_mat4_mul(a, b));
    marey_mat4 btat = marey_mat4_mul(marey_mat4_transpose(b), marey_mat4_transpose(a));
    for (int i = 0; i < 16; i++) assert_near(abt.m[i], btat.m[i], TOL * 10);
    assert_near(marey_mat4_determinant(marey_mat4_transpose(a)), marey_mat4_determinant(a), TOL * 10);
    /* a rotation's transpose is its inverse */
    marey_quat q = marey_quat_from_axis_angle(marey_vec3_normalize(marey_vec3_make(1, 2, 3)), 0.7f);
    marey_mat4 r = marey_mat4_from_quat(q);
    marey_mat4 rtr = marey_mat4_mul(marey_mat4_transpose(r), r);
    marey_mat4 id = marey_mat4_identity();
    for (int i = 0; i < 16; i++) assert_near(rtr.m[i], id.m[i], TOL);
}

static void test_from_mat3(void **state)
{
    (void)state;
    marey_mat3 m;
    for (int i = 0; i < 9; i++) m.m[i] = (float)(i + 1);
    marey_mat4 e = marey_mat4_from_mat3(m);
    for (int c = 0; c < 3; c++) {
        for (int r = 0; r < 3; r++) assert_true(e.m[c * 4 + r] == m.m[c * 3 + r]);
        assert_true(e.m[c * 4 + 3] == 0); /* last row 0 0 0 */
        assert_true(e.m[12 + c] == 0);    /* no translation */
    }
    assert_true(e.m[15] == 1);
    marey_mat3 back = marey_mat4_to_mat3(e);
    assert_memory_equal(&back, &m, sizeof m);
    /* it acts on points as the mat3 does */
    marey_vec3 p = marey_vec3_make(0.5f, -2, 3);
    marey_vec3 a = marey_mat4_transform_point(e, p), b = marey_mat3_mul_vec3(m, p);
    assert_near(a.x, b.x, 0);
    assert_near(a.y, b.y, 0);
    assert_near(a.z, b.z, 0);
    /* a rotation embedded is the quaternion's matrix */
    marey_quat q = marey_quat_from_axis_angle(marey_vec3_make(0, 1, 0), 1.2f);
    marey_mat4 fq = marey_mat4_from_quat(q);
    marey_mat4 f3 = marey_mat4_from_mat3(marey_mat3_from_axis_angle(marey_vec3_make(0, 1, 0), 1.2f));
    for (int i = 0; i < 16; i++) assert_near(f3.m[i], fq.m[i], TOL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_transpose_elements),
        cmocka_unit_test(test_transpose_identities),
        cmocka_unit_test(test_from_mat3),
    };
    return marey_test_run(tests, NULL, NULL);
}
