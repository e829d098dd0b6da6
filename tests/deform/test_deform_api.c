/* Deformer names, the degree a lattice uses along each axis (checked through the Greville
 * abscissae of the rest points it implies), and the support radius of the implicit
 * skinning fields (support × the part's radius, 0 without a field). */
#include "test_common.h"

#include "marey/deform.h"
#include "marey/implicit.h"

#include <stdlib.h>
#include <string.h>

static void test_deformer_type_names(void **state)
{
    (void)state;
    const char *names[MAREY_DEFORMER_TYPE_COUNT] = {"twist", "vortex", "bend", "taper", "squash", "ffd"};
    for (int t = 0; t < MAREY_DEFORMER_TYPE_COUNT; t++) {
        assert_string_equal(marey_deformer_type_name((marey_deformer_type)t), names[t]);
        assert_int_equal(marey_deformer_default((marey_deformer_type)t).type, t);
    }
    assert_null(marey_deformer_type_name(MAREY_DEFORMER_TYPE_COUNT));
    assert_null(marey_deformer_type_name((marey_deformer_type)-1));
}

/* The second rest point along an axis of a unit lattice sits at the Greville abscissa
 * ξ_1: for a clamped uniform B-spline of degree p on n points the knots are p + 1 zeros,
 * j / (n − p) for j = 1 .. n − p − 1, then p + 1 ones, so ξ_1 = (t_2 + … + t_{p+1}) / p
 * = 1 / (p (n − p)); for Bernstein (degree n − 1) ξ_1 = 1 / (n − 1). */
static void test_lattice_axis_degree(void **state)
{
    (void)state;
    /* Zeroed: validation reads the control points (they must be finite). */
    marey_vec3 ctrl[6 * 4 * 2];
    memset(ctrl, 0, sizeof ctrl);
    marey_lattice L;
    memset(&L, 0, sizeof L);
    L.axes[0] = marey_vec3_make(1, 0, 0);
    L.axes[1] = marey_vec3_make(0, 1, 0);
    L.axes[2] = marey_vec3_make(0, 0, 1);
    L.points[0] = 6, L.points[1] = 4, L.points[2] = 2;
    L.control = ctrl;
    /* Bernstein: points − 1, whatever degree says */
    L.degree[0] = 2;
    assert_int_equal(marey_lattice_axis_degree(&L, 0), 5);
    assert_int_equal(marey_lattice_axis_degree(&L, 1), 3);
    assert_int_equal(marey_lattice_axis_degree(&L, 2), 1);
    assert_near(marey_lattice_rest_point(&L, 1, 0, 0).x, 1.0 / 5, 1e-6);
    /* B-spline: degree (0 = cubic), capped at points − 1 */
    L.basis = MAREY_LATTICE_BSPLINE;
    const struct {
        uint32_t points, degree, want;
    } cases[] = {{6, 0, 3}, {6, 2, 2}, {6, 1, 1}, {6, 5, 5}, {6, 9, 5}, {4, 0, 3}, {3, 0, 2}, {2, 0, 1}};
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        L.points[0] = cases[i].points;
        L.degree[0] = cases[i].degree;
        uint32_t p = marey_lattice_axis_degree(&L, 0), n = cases[i].points;
        assert_int_equal(p, cases[i].want);
        assert_int_equal(marey_lattice_validate(&L, NULL), MAREY_OK);
        assert_near(marey_lattice_rest_point(&L, 1, 0, 0).x, 1.0 / ((double)p * (n - p)), 1e-6);
    }
    /* no such axis, too few points, no lattice: 0 */
    assert_int_equal(marey_lattice_axis_degree(&L, 3), 0);
    assert_int_equal(marey_lattice_axis_degree(&L, -1), 0);
    assert_int_equal(marey_lattice_axis_degree(NULL, 0), 0);
    L.points[0] = 1;
    assert_int_equal(marey_lattice_axis_degree(&L, 0), 0);
}

/* A tube of radius R = 0.5 along x, its halves on joints 0 and 1 (rigidly), joint 2 with no
 * vertex. The samples lie on the tube's triangles, between R cos(π/S) (mid-chord) and R
 * from the axis, so r = support · R within that band. */
static void test_implicit_field_radius(void **state)
{
    (void)state;
    enum { RINGS = 41, S = 24 };
    const float R = 0.5f;
    uint32_t nv = RINGS * S, nt = (RINGS - 1) * S * 2;
    float *pos = malloc(nv * 3 * sizeof *pos);
    uint32_t *idx = malloc(nt * 3 * sizeof *idx);
    uint16_t *jts = malloc(nv * sizeof *jts);
    float *wts = malloc(nv * sizeof *wts);
    for (uint32_t i = 0; i < RINGS; i++)
        for (uint32_t k = 0; k < S; k++) {
            uint32_t v = i * S + k;
            double a = 2 * MAREY_PI * k / S;
            pos[3 * v] = -2 + 4.0f * (float)i / (RINGS - 1);
            pos[3 * v + 1] = R * (float)cos(a);
            pos[3 * v + 2] = R * (float)sin(a);
            jts[v] = pos[3 * v] < 0 ? 0 : 1;
            wts[v] = 1;
        }
    uint32_t t = 0;
    for (uint32_t i = 0; i + 1 < RINGS; i++)
        for (uint32_t k = 0; k < S; k++) {
            uint32_t a = i * S + k, b = i * S + (k + 1) % S, c = a + S, d = b + S;
            uint32_t tri[6] = {a, b, d, a, d, c};
            memcpy(idx + 3 * t, tri, sizeof tri);
            t += 2;
        }
    marey_implicit_mesh m = {nv, pos, NULL, nt, idx, 1, jts, wts, 3};
    const float supports[2] = {0, 2}; /* 0: the default 1.5 */
    for (int s = 0; s < 2; s++) {
        marey_implicit_options o;
        memset(&o, 0, sizeof o);
        o.support = supports[s];
        float k = supports[s] ? supports[s] : 1.5f;
        marey_implicit *ctx = NULL;
        marey_error e = {0};
        if (marey_implicit_create(&m, &o, &ctx, &e) != MAREY_OK) fail_msg("create: %s", e.message);
        for (uint32_t j = 0; j < 2; j++) {
            float r = marey_implicit_field_radius(ctx, j);
            assert_non_null(marey_implicit_field(ctx, j));
            if (!(r >= k * R * (float)cos(MAREY_PI / S) * 0.999f && r <= k * R * 1.001f))
                fail_msg("joint %u: r = %g, wanted %g × [%g, %g]", j, r, k, R * cos(MAREY_PI / S), R);
        }
        assert_null(marey_implicit_field(ctx, 2));
        assert_near(marey_implicit_field_radius(ctx, 2), 0, 0); /* no vertex, no field */
        assert_near(marey_implicit_field_radius(ctx, 3), 0, 0); /* no such joint */
        marey_implicit_destroy(ctx);
    }
    assert_near(marey_implicit_field_radius(NULL, 0), 0, 0);
    free(pos);
    free(idx);
    free(jts);
    free(wts);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_deformer_type_names),
        cmocka_unit_test(test_lattice_axis_degree),
        cmocka_unit_test(test_implicit_field_radius),
    };
    return marey_test_run(tests, NULL, NULL);
}
