/* Implicit skinning: HRBF fit, compact reparametrisation, and the elbow that LBS and DQS
 * fold into itself and implicit skinning keeps apart. */
#include "test_common.h"
#include "weights_fixtures.h"

#include "marey/implicit.h"
#include "marey/weights.h"

#include <stdlib.h>
#include <string.h>

static marey_vec3 vec_at(const float *a, uint32_t i)
{
    return marey_vec3_make(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
}

/* Points on a sphere of radius R (a Fibonacci spiral) with outward normals. */
static void sphere_samples(uint32_t n, float R, float *pts, float *nrm)
{
    const float golden = MAREY_PIF * (3.0f - sqrtf(5.0f));
    for (uint32_t i = 0; i < n; i++) {
        float y = 1 - 2 * ((float)i + 0.5f) / (float)n, r = sqrtf(1 - y * y), a = golden * (float)i;
        float d[3] = {r * cosf(a), y, r * sinf(a)};
        for (int k = 0; k < 3; k++) {
            nrm[3 * i + k] = d[k];
            pts[3 * i + k] = R * d[k] + (k == 0 ? 1.0f : 0.0f); /* centred at (1, 0, 0) */
        }
    }
}

static void test_hrbf_reproduces_samples(void **state)
{
    (void)state;
    enum { N = 60 };
    float pts[3 * N], nrm[3 * N];
    sphere_samples(N, 2.0f, pts, nrm);
    marey_hrbf h;
    assert_int_equal(marey_hrbf_fit(pts, nrm, N, NULL, &h, NULL), MAREY_OK);
    float max_val = 0, max_grad = 0;
    for (uint32_t i = 0; i < N; i++) {
        marey_vec3 g;
        float f = marey_hrbf_eval(&h, vec_at(pts, i), &g);
        max_val = fmaxf(max_val, fabsf(f));
        max_grad = fmaxf(max_grad, marey_vec3_distance(g, vec_at(nrm, i)));
    }
    print_message("HRBF at its samples: |h| <= %.2g, |grad h - n| <= %.2g\n", max_val, max_grad);
    /* The interpolation conditions hold to the float evaluation of sums of terms of size
     * ~R³ = 8 (60 of them, ~1e-7 relative each, partly cancelling): 1e-4 of R. */
    assert_true(max_val < 2e-4f);
    assert_true(max_grad < 2e-4f);
    /* Between samples the surface is close to the sphere: off-sample points on it have
     * |h| < 2% of R, and the centre is inside (h < 0), far points outside. */
    float off = 0;
    for (int i = 0; i < 200; i++) {
        float th = 0.7f * (float)i, ph = acosf(1 - 2 * ((float)i + 0.25f) / 200.0f);
        marey_vec3 p = {1 + 2 * sinf(ph) * cosf(th), 2 * cosf(ph), 2 * sinf(ph) * sinf(th)};
        off = fmaxf(off, fabsf(marey_hrbf_eval(&h, p, NULL)));
    }
    assert_true(off < 0.04f);
    assert_true(marey_hrbf_eval(&h, marey_vec3_make(1, 0, 0), NULL) < -1.0f);
    assert_true(marey_hrbf_eval(&h, marey_vec3_make(5, 0, 0), NULL) > 1.0f);
    marey_hrbf_reset(&h, NULL);
    /* errors */
    assert_int_equal(marey_hrbf_fit(pts, nrm, 1, NULL, &h, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    float same[6] = {0, 0, 0, 0, 0, 0}, nn[6] = {1, 0, 0, 1, 0, 0};
    assert_int_equal(marey_hrbf_fit(same, nn, 2, NULL, &h, NULL), MAREY_ERROR_INVALID_DATA);
}

static void test_compact_reparametrisation(void **state)
{
    (void)state;
    float d;
    assert_near(marey_implicit_compact(0, 2, &d), 0.5, 1e-7);
    assert_near(d, -15.0 / 16.0 / 2.0, 1e-7);
    assert_near(marey_implicit_compact(-2, 2, &d), 1.0, 1e-6);
    assert_near(d, 0, 1e-7);
    assert_near(marey_implicit_compact(2, 2, &d), 0.0, 1e-6);
    assert_near(marey_implicit_compact(-5, 2, &d), 1.0, 0);
    assert_near(marey_implicit_compact(5, 2, &d), 0.0, 0);
    /* monotone decreasing on [-r, r] */
    float prev = 2;
    for (int i = -100; i <= 100; i++) {
        float t = marey_implicit_compact((float)i / 50.0f, 2, NULL);
        assert_true(t <= prev);
        prev = t;
    }
}

/* ---- the elbow ------------------------------------------------------------------------------ */

typedef struct elbow {
    fixture_mesh m;
    uint16_t *joints;
    float *weights;
    marey_mat4 skin[2];
} elbow;

/* A tube along x from -3 to 3 (radius 0.5), heat weights for an upper arm [-2.7, 0] and
 * a forearm [0, 2.7], the forearm bent by `angle` about z at the elbow (the origin). */
static elbow make_elbow(uint32_t rings, uint32_t segs, float angle)
{
    elbow e;
    e.m = fixture_cylinder(-3, 3, 0.5f, rings, segs);
    e.joints = malloc(e.m.vertex_count * 4 * sizeof *e.joints);
    e.weights = malloc(e.m.vertex_count * 4 * sizeof *e.weights);
    marey_bone bones[2] = {{{-2.7f, 0, 0}, {0, 0, 0}, 0}, {{0, 0, 0}, {2.7f, 0, 0}, 1}};
    marey_weights_mesh wm = {e.m.vertex_count, e.m.positions, e.m.triangle_count, e.m.indices};
    marey_weights_options wo;
    memset(&wo, 0, sizeof wo);
    wo.method = MAREY_WEIGHTS_METHOD_HEAT;
    marey_result r = marey_weights_compute(&wm, bones, 2, &wo, e.joints, e.weights, NULL, NULL);
    assert_int_equal(r, MAREY_OK);
    e.skin[0] = marey_mat4_identity();
    e.skin[1] = marey_mat4_from_quat(marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), angle));
    return e;
}

static void free_elbow(elbow *e)
{
    free(e->joints);
    free(e->weights);
    fixture_mesh_free(&e->m);
}

static uint64_t intersections(const elbow *e, const float *pos)
{
    uint64_t n = 0;
    assert_int_equal(marey_implicit_count_self_intersections(pos, e->m.vertex_count, e->m.indices,
                                                             e->m.triangle_count, NULL, &n, NULL),
                     MAREY_OK);
    return n;
}

static void test_elbow_contact(void **state)
{
    (void)state;
    elbow e = make_elbow(121, 32, marey_radians(120));
    marey_implicit_mesh im = {e.m.vertex_count, e.m.positions, NULL, e.m.triangle_count, e.m.indices,
                              4, e.joints, e.weights, 2};
    marey_implicit_options opt;
    memset(&opt, 0, sizeof opt);
    opt.thread_count = 2;
    marey_implicit *ctx = NULL;
    marey_error err;
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_implicit_create(&im, &opt, &ctx, &err), MAREY_OK);
    assert_non_null(marey_implicit_field(ctx, 0));
    assert_non_null(marey_implicit_field(ctx, 1));
    /* At rest every vertex is at its own iso-value and nothing moves. */
    marey_mat4 id[2] = {marey_mat4_identity(), marey_mat4_identity()};
    float *pos = malloc(e.m.vertex_count * 3 * sizeof *pos);
    marey_implicit_report rep;
    marey_implicit_deform(ctx, id, pos, &rep);
    float moved = 0;
    for (uint32_t i = 0; i < 3 * e.m.vertex_count; i++) moved = fmaxf(moved, fabsf(pos[i] - e.m.positions[i]));
    /* DQS of identities is exact; relaxation with rest-reproducing weights and the
     * projection leave the rest pose in place up to float noise of the field (1e-4). */
    assert_true(moved < 1e-3f);
    assert_int_equal(rep.vertices_contact, 0);
    assert_int_equal(intersections(&e, e.m.positions), 0);

    /* Bent to 120°: LBS and DQS push the inner side of the forearm into the upper arm. */
    marey_implicit_set_pose(ctx, e.skin);
    marey_implicit_skin_geometric(ctx, MAREY_IMPLICIT_BASE_LBS, pos);
    uint64_t n_lbs = intersections(&e, pos);
    marey_implicit_skin_geometric(ctx, MAREY_IMPLICIT_BASE_DQS, pos);
    uint64_t n_dqs = intersections(&e, pos);
    marey_implicit_deform(ctx, e.skin, pos, &rep);
    uint64_t n_imp = intersections(&e, pos);
    print_message("elbow at 120 deg, %u vertices: intersecting triangle pairs LBS %llu, DQS %llu, "
                  "implicit %llu (%u contact vertices, max |f - iso| %.2g)\n",
                  e.m.vertex_count, (unsigned long long)n_lbs, (unsigned long long)n_dqs,
                  (unsigned long long)n_imp, rep.vertices_contact, rep.max_iso_error);
    /* At this resolution (measured): LBS ~150 pairs, DQS ~50: both well above 0, the
     * interpenetration this test is about. */
    assert_true(n_lbs > 50);
    assert_true(n_dqs > 20);
    assert_true(rep.vertices_contact > 0);
    /* "Far fewer": at most a tenth of DQS's, its starting point. */
    assert_true(n_imp * 10 <= n_dqs);
    /* Outside the elbow region the arm is rigid and implicit skinning leaves it there:
     * the forearm's far end is where DQS (= the rigid motion there) puts it. */
    float far = 0;
    float *dqs = malloc(e.m.vertex_count * 3 * sizeof *dqs);
    marey_implicit_skin_geometric(ctx, MAREY_IMPLICIT_BASE_DQS, dqs);
    for (uint32_t v = 0; v < e.m.vertex_count; v++)
        if (fabsf(e.m.positions[3 * v]) > 2.0f)
            for (int k = 0; k < 3; k++) far = fmaxf(far, fabsf(pos[3 * v + k] - dqs[3 * v + k]));
    assert_true(far < 0.02f);
    /* The outer side of the elbow (rest y = -R near the joint) stays round: within 15% of
     * R of the rest radius from the elbow (measured 0.46 for R = 0.5: the union's crease
     * between the two round ends), and no inner-side vertex is pushed through to the
     * outer side. */
    float outer = 1, flipped = 0;
    for (uint32_t v = 0; v < e.m.vertex_count; v++) {
        const float *r0 = e.m.positions + 3 * v, *q = pos + 3 * v;
        if (r0[1] < -0.45f && fabsf(r0[0]) < 0.1f) outer = fminf(outer, hypotf(q[0], q[1]));
        if (r0[1] > 0.3f && fabsf(r0[0]) < 1.0f && q[1] < 0) flipped++;
    }
    assert_true(outer > 0.5f * 0.85f);
    assert_true(flipped == 0);
    free(dqs);
    free(pos);
    marey_implicit_destroy(ctx);
    free_elbow(&e);
}

/* ---- the gradient-based blend ------------------------------------------------------------ */

static void test_blend_operator(void **state)
{
    (void)state;
    const float cos_union = cosf(marey_radians(100)), cos_blend = cosf(marey_radians(60));
    float max_fd = 0, max_fdc = 0;
    for (int i = 0; i <= 40; i++)
        for (int k = 0; k <= 40; k++) {
            float f1 = (float)i / 40, f2 = (float)k / 40;
            for (int ci = 0; ci <= 20; ci++) {
                float cg = -1 + (float)ci / 10;
                for (int bi = 1; bi <= 2; bi++) {
                    float bulge = 0.5f * (float)bi, d[3], e[3];
                    float g = marey_implicit_blend(f1, f2, cg, bulge, 0, 0, d);
                    float m = fmaxf(f1, f2);
                    /* in [0, 1], never below the union, symmetric (every term is; 1e-7 for
                     * the float rounding of the different operand order) */
                    assert_true(g >= m && g <= 1.0f);
                    assert_near(marey_implicit_blend(f2, f1, cg, bulge, 0, 0, e), g, 1e-7);
                    assert_near(e[0], d[1], 1e-6);
                    /* far apart gradients (α >= α_u = 100°, the default): exactly the union */
                    if (cg <= cos_union) assert_true(g == m);
                    /* a field alone is unchanged: no blend at a distance */
                    if (f1 == 0 || f2 == 0) assert_true(g == m);
                    /* derivatives against central differences (h = 1e-3 in float: ~1e-4
                     * rounding; the truncation error is h²/6 g''' with g'' ~ 1/(2δ), so
                     * points where the blend width δ is under 0.1, or within 2h of its edge
                     * |f1 − f2| = δ or of the union's kink, are left out) */
                    float t = (cg - cos_union) / (cos_blend - cos_union);
                    t = t < 0 ? 0 : t > 1 ? 1 : t;
                    float w = bulge * t * t * (3 - 2 * t), a = 0.5f * (f1 + f2);
                    float delta = 2 * w * a * (1 - a);
                    if (delta < 0.1f || fabsf(fabsf(f1 - f2) - delta) < 4e-3f || f1 < 2e-3f ||
                        f2 < 2e-3f || f1 > 0.998f || f2 > 0.998f)
                        continue;
                    const float h = 1e-3f;
                    float fd1 = (marey_implicit_blend(f1 + h, f2, cg, bulge, 0, 0, NULL) -
                                 marey_implicit_blend(f1 - h, f2, cg, bulge, 0, 0, NULL)) / (2 * h);
                    float fd2 = (marey_implicit_blend(f1, f2 + h, cg, bulge, 0, 0, NULL) -
                                 marey_implicit_blend(f1, f2 - h, cg, bulge, 0, 0, NULL)) / (2 * h);
                    max_fd = fmaxf(max_fd, fmaxf(fabsf(fd1 - d[0]), fabsf(fd2 - d[1])));
                    if (cg > cos_union + 2 * h && cg < cos_blend - 2 * h) {
                        float fdc = (marey_implicit_blend(f1, f2, cg + h, bulge, 0, 0, NULL) -
                                     marey_implicit_blend(f1, f2, cg - h, bulge, 0, 0, NULL)) / (2 * h);
                        max_fdc = fmaxf(max_fdc, fabsf(fdc - d[2]));
                    }
                }
            }
        }
    print_message("blend: |dg/df - finite difference| <= %.2g, |dg/dcos - fd| <= %.2g\n", max_fd, max_fdc);
    assert_true(max_fd < 2e-3f);
    assert_true(max_fdc < 2e-3f);
    assert_true(max_fdc > 0 || max_fd > 0); /* the loops did compare something */
    /* C¹ across the edge of the blend region: the derivative just inside and just outside
     * agree (the rounded max's (δ − |d|)²/(4δ) leaves with zero slope). */
    {
        float a = 0.5f, delta = 2 * a * (1 - a); /* w = 1 */
        float din[3], dout[3];
        marey_implicit_blend(a + 0.5f * delta - 1e-4f, a - 0.5f * delta + 1e-4f, 1, 1, 0, 0, din);
        marey_implicit_blend(a + 0.5f * delta + 1e-4f, a - 0.5f * delta - 1e-4f, 1, 1, 0, 0, dout);
        assert_near(din[0], dout[0], 2e-3);
        assert_near(din[1], dout[1], 2e-3);
    }
    /* The bulge at full blend: the 0.5 iso-value meets f1 = f2 at (3 − √5)/2 = 0.382. */
    float s = 0.5f * (3 - sqrtf(5));
    assert_near(marey_implicit_blend(s, s, 1, 1, 0, 0, NULL), 0.5, 1e-6);
    /* and less bulge, less blend: a half bulge at that point stays below 0.5 */
    assert_true(marey_implicit_blend(s, s, 1, 0.5f, 0, 0, NULL) < 0.5f);
    /* custom angles: union from 100°, so a 120° angle is the union */
    assert_true(marey_implicit_blend(0.4f, 0.45f, cosf(marey_radians(120)), 1, marey_radians(60),
                                     marey_radians(100), NULL) == 0.45f);
}

/* Mean distance from the joint axis (z through the elbow) of the inner fold's vertices:
 * rest y > 0.35 (the side the forearm bends towards), |x| < 0.4 at rest. */
static float fold_distance(const elbow *e, const float *pos)
{
    double sum = 0;
    uint32_t n = 0;
    for (uint32_t v = 0; v < e->m.vertex_count; v++) {
        const float *r0 = e->m.positions + 3 * v;
        if (r0[1] > 0.35f && fabsf(r0[0]) < 0.4f) sum += hypotf(pos[3 * v], pos[3 * v + 1]), n++;
    }
    return n ? (float)(sum / n) : 0;
}

static void test_elbow_bulge(void **state)
{
    (void)state;
    elbow e = make_elbow(121, 32, marey_radians(120));
    marey_implicit_mesh im = {e.m.vertex_count, e.m.positions, NULL, e.m.triangle_count, e.m.indices,
                              4, e.joints, e.weights, 2};
    const int32_t parents[2] = {-1, 0};
    size_t bytes = e.m.vertex_count * 3 * sizeof(float);
    float *dqs = malloc(bytes), *uni = malloc(bytes), *uni2 = malloc(bytes), *bl = malloc(bytes);
    marey_implicit_report rep_u, rep_b;
    /* plain union (the default: no parents) */
    marey_implicit_options opt;
    memset(&opt, 0, sizeof opt);
    marey_implicit *ctx = NULL;
    assert_int_equal(marey_implicit_create(&im, &opt, &ctx, NULL), MAREY_OK);
    marey_implicit_set_pose(ctx, e.skin);
    marey_implicit_skin_geometric(ctx, MAREY_IMPLICIT_BASE_DQS, dqs);
    marey_implicit_deform(ctx, e.skin, uni, &rep_u);
    marey_implicit_destroy(ctx);
    /* the union chosen per joint reproduces it exactly */
    marey_implicit_joint_op ops[2] = {{MAREY_IMPLICIT_OP_UNION, 0}, {MAREY_IMPLICIT_OP_UNION, 0}};
    opt.parents = parents;
    opt.joint_ops = ops;
    assert_int_equal(marey_implicit_create(&im, &opt, &ctx, NULL), MAREY_OK);
    marey_implicit_deform(ctx, e.skin, uni2, NULL);
    marey_implicit_destroy(ctx);
    assert_memory_equal(uni, uni2, bytes);
    /* the blend at the elbow, full bulge */
    ops[1].op = MAREY_IMPLICIT_OP_BLEND;
    ops[1].bulge = 0; /* the default, 0.25 */
    assert_int_equal(marey_implicit_create(&im, &opt, &ctx, NULL), MAREY_OK);
    marey_implicit_deform(ctx, e.skin, bl, &rep_b);
    uint64_t n_dqs = intersections(&e, dqs), n_uni = intersections(&e, uni), n_bl = intersections(&e, bl);
    float d_dqs = fold_distance(&e, dqs), d_uni = fold_distance(&e, uni), d_bl = fold_distance(&e, bl);
    float outer_u = 1, outer_b = 1;
    for (uint32_t v = 0; v < e.m.vertex_count; v++) {
        const float *r0 = e.m.positions + 3 * v;
        if (r0[1] < -0.45f && fabsf(r0[0]) < 0.1f) {
            outer_u = fminf(outer_u, hypotf(uni[3 * v], uni[3 * v + 1]));
            outer_b = fminf(outer_b, hypotf(bl[3 * v], bl[3 * v + 1]));
        }
    }
    print_message("elbow at 120 deg: inner fold mean distance to the joint axis DQS %.4f, union %.4f, "
                  "blend %.4f; intersecting pairs DQS %llu, union %llu, blend %llu; contact vertices "
                  "union %u, blend %u; outer side min radius union %.4f, blend %.4f; blend max |f - iso| %.2g "
                  "(%u vertices off by more than 1e-3, union %u)\n",
                  d_dqs, d_uni, d_bl, (unsigned long long)n_dqs, (unsigned long long)n_uni,
                  (unsigned long long)n_bl, rep_u.vertices_contact, rep_b.vertices_contact, outer_u,
                  outer_b, rep_b.max_iso_error, rep_b.vertices_unconverged, rep_u.vertices_unconverged);
    /* Measured (R = 0.5): DQS 0.487, union 0.498, blend 0.517. The bulge must be more
     * than 2% of R (0.01) beyond both: far above the float noise of the projection (1e-4
     * r) and the union's own spread between runs (it is deterministic: 0). */
    assert_true(d_bl > d_uni + 0.01f);
    assert_true(d_bl > d_dqs + 0.01f);
    assert_true(n_bl <= n_dqs);
    /* the rest of the arm is unchanged: the forearm's far end is where DQS puts it */
    float far = 0;
    for (uint32_t v = 0; v < e.m.vertex_count; v++)
        if (fabsf(e.m.positions[3 * v]) > 2.0f)
            for (int k = 0; k < 3; k++) far = fmaxf(far, fabsf(bl[3 * v + k] - dqs[3 * v + k]));
    assert_true(far < 0.02f);
    marey_implicit_destroy(ctx);
    free(dqs);
    free(uni);
    free(uni2);
    free(bl);
    free_elbow(&e);
}

/* The composed field's gradient (∂g/∂f1 ∇f1 + ∂g/∂f2 ∇f2) against central differences of
 * marey_implicit_eval, with exact HRBFs (the gridded fields interpolate ∇h separately from
 * h, so their gradient is not the derivative of their value), at the joint of the straight
 * arm, where the gradients are parallel (α < α_b: the full blend, ∂g/∂c ∇c = 0). */
static void test_blend_gradient(void **state)
{
    (void)state;
    elbow e = make_elbow(61, 16, 0);
    marey_implicit_mesh im = {e.m.vertex_count, e.m.positions, NULL, e.m.triangle_count, e.m.indices,
                              4, e.joints, e.weights, 2};
    const int32_t parents[2] = {-1, 0};
    marey_implicit_options opt;
    memset(&opt, 0, sizeof opt);
    opt.parents = parents;
    opt.joint_op = MAREY_IMPLICIT_OP_BLEND;
    opt.bulge = 1;
    opt.exact_fields = true;
    marey_implicit *ctx = NULL, *uctx = NULL;
    assert_int_equal(marey_implicit_create(&im, &opt, &ctx, NULL), MAREY_OK);
    opt.joint_op = MAREY_IMPLICIT_OP_UNION;
    assert_int_equal(marey_implicit_create(&im, &opt, &uctx, NULL), MAREY_OK);
    float worst = 0, raised = 0, transition = 0;
    uint32_t tested = 0;
    for (int i = 0; i < 24; i++) {
        float th = 2 * MAREY_PIF * (float)i / 24;
        marey_vec3 x = {0.04f * (float)(i % 5) - 0.08f, 0.55f * cosf(th), 0.55f * sinf(th)};
        marey_vec3 g;
        float f = marey_implicit_eval(ctx, x, &g);
        raised = fmaxf(raised, f - marey_implicit_eval(uctx, x, NULL));
        /* h = 1e-2: the float HRBF sums (64 samples, terms ~ |x − x_j|³ up to ~30) carry
         * ~1e-4 of noise in h, which central differences with h = 1e-3 turn into ~5% of the
         * gradient (measured on the single fields); with 1e-2 it is ~0.5%, and the
         * truncation h²/6 f''' (f''' ~ 1/r³ ~ 2.4) ~4e-5 */
        const float h = 1e-2f;
        float fd[3];
        for (int k = 0; k < 3; k++) {
            marey_vec3 a = x, b = x;
            (&a.x)[k] += h, (&b.x)[k] -= h;
            fd[k] = (marey_implicit_eval(ctx, a, NULL) - marey_implicit_eval(ctx, b, NULL)) / (2 * h);
        }
        float err = marey_vec3_distance(g, marey_vec3_make(fd[0], fd[1], fd[2]));
        /* the angle between the two fields' gradients (at rest a field is t(h / r)) */
        marey_vec3 g0, g1;
        marey_hrbf_eval(marey_implicit_field(ctx, 0), x, &g0);
        marey_hrbf_eval(marey_implicit_field(ctx, 1), x, &g1);
        float cg = marey_vec3_dot(g0, g1) / (marey_vec3_length(g0) * marey_vec3_length(g1));
        if (cg > cosf(marey_radians(60)) + 1e-3f) {
            worst = fmaxf(worst, err / fmaxf(marey_vec3_length(g), 1e-6f));
            tested++;
        } else {
            transition = fmaxf(transition, err / fmaxf(marey_vec3_length(g), 1e-6f));
        }
    }
    print_message("blended field at the joint: |grad - finite difference| / |grad| <= %.2g at %u points "
                  "of full blend, %.2g in the transition (the dg/dc term left out); raised above the "
                  "union by up to %.3f\n", worst, tested, transition, raised);
    assert_true(tested >= 8);
    /* |∇f| ~ 1.4 here; 2% covers the ~0.5% difference noise with room. */
    assert_true(worst < 0.02f);
    assert_true(raised > 0.01f); /* the blend does act at the joint */
    marey_implicit_destroy(ctx);
    marey_implicit_destroy(uctx);
    free_elbow(&e);
}

static void test_intersection_count(void **state)
{
    (void)state;
    /* Two triangles crossing each other, one far away, one sharing a vertex. */
    float pos[] = {0, 0, 0, 2, 0, 0, 0, 2, 0,        /* in z = 0 */
                   0.5f, 0.5f, -1, 0.5f, 0.5f, 1, 3, 3, 0, /* crosses the first */
                   10, 10, 10, 11, 10, 10, 10, 11, 10};
    uint32_t idx[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 0, 3, 4};
    uint64_t n;
    assert_int_equal(marey_implicit_count_self_intersections(pos, 9, idx, 3, NULL, &n, NULL), MAREY_OK);
    assert_int_equal(n, 1);
    /* triangle 3 shares vertex 0 with triangle 0 and 3, 4 with triangle 1: not counted */
    assert_int_equal(marey_implicit_count_self_intersections(pos, 9, idx, 4, NULL, &n, NULL), MAREY_OK);
    assert_int_equal(n, 1);
    idx[0] = 9;
    assert_int_equal(marey_implicit_count_self_intersections(pos, 9, idx, 3, NULL, &n, NULL),
                     MAREY_ERROR_INVALID_DATA);
}

static void test_create_validation(void **state)
{
    (void)state;
    float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    uint32_t idx[3] = {0, 1, 2};
    uint16_t j[3] = {0, 0, 5};
    float w[3] = {1, 1, 1};
    marey_implicit_mesh m = {3, pos, NULL, 1, idx, 1, j, w, 2};
    marey_implicit *c = NULL;
    marey_error err;
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_implicit_create(&m, NULL, &c, &err), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(err.message, "vertex 2"));
    assert_null(c);
    j[2] = 1;
    /* a parent out of range */
    marey_implicit_options po;
    memset(&po, 0, sizeof po);
    const int32_t bad_parents[2] = {-1, 2};
    po.parents = bad_parents;
    assert_int_equal(marey_implicit_create(&m, &po, &c, &err), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(err.message, "parent"));
    assert_null(c);
    m.influence_count = 0;
    assert_int_equal(marey_implicit_create(&m, NULL, &c, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    m.influence_count = 1;
    /* too small to fit a field: a context without fields, which moves nothing */
    assert_int_equal(marey_implicit_create(&m, NULL, &c, NULL), MAREY_OK);
    assert_null(marey_implicit_field(c, 0));
    marey_mat4 id[2] = {marey_mat4_identity(), marey_mat4_identity()};
    float out[9];
    marey_implicit_deform(c, id, out, NULL);
    for (int i = 0; i < 9; i++) assert_near(out[i], pos[i], 1e-6);
    marey_implicit_destroy(c);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hrbf_reproduces_samples),
        cmocka_unit_test(test_compact_reparametrisation),
        cmocka_unit_test(test_blend_operator),
        cmocka_unit_test(test_blend_gradient),
        cmocka_unit_test(test_intersection_count),
        cmocka_unit_test(test_create_validation),
        cmocka_unit_test(test_elbow_contact),
        cmocka_unit_test(test_elbow_bulge),
    };
    return marey_test_run(tests, NULL, NULL);
}
