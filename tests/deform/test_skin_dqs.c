/* Why DQS exists (Kavan et al. 2008, figs. 1-2): on a cylinder driven by two bones, a
 * 180° twist makes LBS collapse the middle cross-section (the "candy wrapper"), and a 90°
 * bend makes it lose volume at the elbow; DQS keeps both. The figures are printed. */
#include "test_common.h"

#include "marey/skin.h"

#include <stdlib.h>
#include <string.h>

/* A closed cylinder along +x: radius R, length LEN, RINGS rings of SEG vertices, plus the
 * two cap centres. Bone 0 owns x < 1, bone 1 (its joint at x = 1) x > 1, with a linear
 * blend over x in [0.5, 1.5] (two radii). */
#define R 0.5f
#define LEN 2.0f
#define RINGS 41
#define SEG 48
#define NV (RINGS * SEG + 2)
#define NT (2 * SEG * (RINGS - 1) + 2 * SEG)

typedef struct cyl {
    float pos[NV * 3];
    uint16_t joints[NV * 2];
    float weights[NV * 2];
    uint32_t tris[NT * 3];
} cyl;

static cyl *make_cylinder(void)
{
    cyl *c = calloc(1, sizeof *c);
    for (int r = 0; r < RINGS; r++) {
        float x = LEN * (float)r / (RINGS - 1);
        for (int s = 0; s < SEG; s++) {
            float a = 2.0f * MAREY_PIF * (float)s / SEG;
            int v = r * SEG + s;
            c->pos[3 * v] = x;
            c->pos[3 * v + 1] = R * cosf(a);
            c->pos[3 * v + 2] = R * sinf(a);
        }
    }
    int c0 = RINGS * SEG, c1 = c0 + 1;
    c->pos[3 * c0] = 0;
    c->pos[3 * c1] = LEN;
    for (int v = 0; v < NV; v++) {
        float x = c->pos[3 * v];
        float w1 = marey_clampf((x - 0.5f) / 1.0f, 0.0f, 1.0f);
        c->joints[2 * v] = 0;
        c->joints[2 * v + 1] = 1;
        c->weights[2 * v] = 1.0f - w1;
        c->weights[2 * v + 1] = w1;
    }
    int t = 0;
    for (int r = 0; r + 1 < RINGS; r++)
        for (int s = 0; s < SEG; s++) {
            uint32_t a = (uint32_t)(r * SEG + s), b = (uint32_t)(r * SEG + (s + 1) % SEG);
            uint32_t a2 = a + SEG, b2 = b + SEG;
            /* outward orientation: (a, b, b2) has normal along the radius */
            uint32_t q[6] = {a, b, b2, a, b2, a2};
            memcpy(&c->tris[3 * t], q, sizeof q);
            t += 2;
        }
    for (int s = 0; s < SEG; s++) {
        uint32_t a = (uint32_t)s, b = (uint32_t)((s + 1) % SEG);
        uint32_t q0[3] = {(uint32_t)c0, b, a};
        memcpy(&c->tris[3 * t++], q0, sizeof q0);
        uint32_t a2 = a + (RINGS - 1) * SEG, b2 = b + (RINGS - 1) * SEG;
        uint32_t q1[3] = {(uint32_t)c1, a2, b2};
        memcpy(&c->tris[3 * t++], q1, sizeof q1);
    }
    return c;
}

/* Volume by the divergence theorem: Σ p0 · (p1 × p2) / 6 (double). */
static double volume(const float *p, const uint32_t *tris, int nt)
{
    double v = 0;
    for (int t = 0; t < nt; t++) {
        const float *a = p + 3 * tris[3 * t], *b = p + 3 * tris[3 * t + 1], *c = p + 3 * tris[3 * t + 2];
        v += ((double)a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) +
              (double)a[1] * ((double)b[2] * c[0] - (double)b[0] * c[2]) +
              (double)a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0])) / 6.0;
    }
    return v;
}

/* Area of the middle ring (x = 1) as a polygon, projected on the plane x = const (the
 * twist axis is x, so the cross-section stays in that plane for both methods). */
static double ring_area(const float *p, int ring)
{
    double a = 0;
    for (int s = 0; s < SEG; s++) {
        const float *u = p + 3 * (ring * SEG + s), *w = p + 3 * (ring * SEG + (s + 1) % SEG);
        a += 0.5 * ((double)u[1] * w[2] - (double)w[1] * u[2]);
    }
    return fabs(a);
}

static void skin_both(const cyl *c, const marey_mat4 M[2], float *lbs, float *dqs)
{
    marey_dualquat dq[2];
    assert_false(marey_skin_dualquats_from_matrices(M, 2, dq, NULL));
    marey_skin_job j = {0};
    j.vertex_count = NV;
    j.influence_count = 2;
    j.joints = c->joints;
    j.weights = c->weights;
    j.joint_count = 2;
    j.matrices = M;
    j.dualquats = dq;
    j.in_positions = c->pos;
    j.out_positions = lbs;
    assert_int_equal(marey_skin_validate(&j, MAREY_SKINNING_DQS, true, NULL), MAREY_OK);
    marey_skin_lbs(&j, 0, NV);
    j.out_positions = dqs;
    marey_skin_dqs(&j, 0, NV);
}

static void candy_wrapper_twist(void **state)
{
    (void)state;
    cyl *c = make_cylinder();
    float *lbs = malloc(sizeof c->pos), *dqs = malloc(sizeof c->pos);
    const int mid = (RINGS - 1) / 2; /* x = 1, weights 0.5 / 0.5 */
    double rest = ring_area(c->pos, mid);
    const float angles[] = {90, 135, 180};
    for (size_t i = 0; i < sizeof angles / sizeof angles[0]; i++) {
        marey_vec3 pivot = marey_vec3_make(1, 0, 0);
        marey_mat4 M[2] = {marey_mat4_identity(),
                           marey_mat4_mul(marey_mat4_translation(pivot),
                                          marey_mat4_mul(marey_mat4_from_quat(marey_quat_from_axis_angle(
                                                             marey_vec3_make(1, 0, 0), marey_radians(angles[i]))),
                                                         marey_mat4_translation(marey_vec3_neg(pivot))))};
        skin_both(c, M, lbs, dqs);
        double al = ring_area(lbs, mid) / rest, ad = ring_area(dqs, mid) / rest;
        print_message("twist %3.0f deg: middle cross-section area / rest: LBS %.4f, DQS %.4f\n",
                      angles[i], al, ad);
        /* DQS rotates the section rigidly: its area is kept to rounding */
        assert_true(fabs(ad - 1.0) < 0.02);
        /* LBS at the middle averages p and R p: area cos²(θ/2), 0 at 180° */
        double e = cos(marey_radians(angles[i]) / 2);
        assert_true(fabs(al - e * e) < 0.01);
    }
    free(lbs);
    free(dqs);
    free(c);
}

static void bend_volume(void **state)
{
    (void)state;
    cyl *c = make_cylinder();
    float *lbs = malloc(sizeof c->pos), *dqs = malloc(sizeof c->pos);
    double rest = volume(c->pos, c->tris, NT);
    /* the closed polygonal cylinder: area of the SEG-gon times the length */
    double expect = 0.5 * SEG * R * R * sin(2 * MAREY_PI / SEG) * LEN;
    assert_true(fabs(rest - expect) < 1e-4 * expect);
    const float angles[] = {45, 90, 120};
    for (size_t i = 0; i < sizeof angles / sizeof angles[0]; i++) {
        marey_vec3 pivot = marey_vec3_make(1, 0, 0);
        marey_mat4 M[2] = {marey_mat4_identity(),
                           marey_mat4_mul(marey_mat4_translation(pivot),
                                          marey_mat4_mul(marey_mat4_from_quat(marey_quat_from_axis_angle(
                                                             marey_vec3_make(0, 0, 1), marey_radians(angles[i]))),
                                                         marey_mat4_translation(marey_vec3_neg(pivot))))};
        skin_both(c, M, lbs, dqs);
        double vl = volume(lbs, c->tris, NT) / rest, vd = volume(dqs, c->tris, NT) / rest;
        print_message("bend  %3.0f deg: closed-cylinder volume / rest:      LBS %.4f, DQS %.4f\n",
                      angles[i], vl, vd);
        if (angles[i] == 90) {
            assert_true(vl < 0.97);            /* LBS loses volume at the elbow */
            assert_true(fabs(vd - 1.0) < 0.03); /* DQS keeps it within a few percent */
            assert_true(fabs(vd - 1.0) < fabs(vl - 1.0) / 2);
        }
    }
    free(lbs);
    free(dqs);
    free(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(candy_wrapper_twist),
        cmocka_unit_test(bend_volume),
    };
    return marey_test_run(tests, NULL, NULL);
}
