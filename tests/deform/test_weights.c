/* Automatic skinning weights: Euclidean, bone heat (with the built-in solver and with
 * CHOLMOD), geodesic; islands; the sparse solvers; allocation failures; validation. */
#include "test_common.h"
#include "alloc_sweep.h"
#include "weights_fixtures.h"
#include "weights_internal.h"

#include "marey/heat.h"
#include "marey/kinematics.h"
#include "marey/weights.h"

#include <float.h>
#include <stdlib.h>
#include <string.h>

/* Weight of `joint` at vertex v (0 when it is not among the influences). */
static float weight_of(const uint16_t *joints, const float *weights, uint32_t k, uint32_t v,
                       uint32_t joint)
{
    float w = 0;
    for (uint32_t i = 0; i < k; i++)
        if (joints[(size_t)v * k + i] == joint) w += weights[(size_t)v * k + i];
    return w;
}

static void check_normalised(const float *weights, uint32_t n, uint32_t k)
{
    for (uint32_t v = 0; v < n; v++) {
        float s = 0;
        for (uint32_t i = 0; i < k; i++) {
            float w = weights[(size_t)v * k + i];
            assert_true(w >= 0.0f && w <= 1.0f);
            s += w;
        }
        /* float sum of at most 16 terms each rounded once: a few ulps of 1 */
        assert_near(s, 1.0, 1e-5);
    }
}

/* ---- Euclidean ---------------------------------------------------------------------------- */

static void test_euclid_on_bone_and_monotone(void **state)
{
    (void)state;
    /* Two bones along x: [0,1] (joint 0) and [1,2] (joint 1). Points along a line parallel
     * to x at height y: the first ones on the bones (y = 0), then above them. */
    marey_bone bones[2] = {{{0, 0, 0}, {1, 0, 0}, 0}, {{1, 0, 0}, {2, 0, 0}, 1}};
    enum { N = 21 };
    float pos[2 * N * 3];
    for (int i = 0; i < N; i++) {
        float x = 2.0f * (float)i / (N - 1);
        float *a = pos + 3 * i, *b = pos + 3 * (N + i);
        a[0] = x, a[1] = 0, a[2] = 0;
        b[0] = x, b[1] = 0.3f, b[2] = 0;
    }
    marey_weights_mesh mesh = {2 * N, pos, 0, NULL};
    marey_weights_options opt;
    memset(&opt, 0, sizeof opt);
    opt.max_influences = 2;
    opt.prune = -1; /* keep every weight: monotonicity is about the raw falloff */
    uint16_t joints[2 * N * 2];
    float weights[2 * N * 2];
    marey_weights_report rep;
    assert_int_equal(marey_weights_compute(&mesh, bones, 2, &opt, joints, weights, &rep, NULL), MAREY_OK);
    check_normalised(weights, 2 * N, 2);
    for (int i = 0; i < N; i++) {
        float x = 2.0f * (float)i / (N - 1);
        float w0 = weight_of(joints, weights, 2, (uint32_t)i, 0);
        /* On bone 0 only (x < 1): exactly 1 (d_min = 0 gives the others 0). At x = 1 both
         * bones touch the point: 1/2 each. */
        if (x < 0.99f) assert_near(w0, 1.0, 0.0);
        else if (x > 1.01f) assert_near(w0, 0.0, 0.0);
        else assert_near(w0, 0.5, 1e-6);
    }
    /* Above the bones: the weight of joint 0 falls monotonically with x. */
    float prev = 2;
    for (int i = 0; i < N; i++) {
        float w0 = weight_of(joints, weights, 2, (uint32_t)(N + i), 0);
        assert_true(w0 <= prev + 1e-7f);
        assert_true(w0 > 0 && w0 < 1);
        prev = w0;
    }
    /* and at the middle of the line, symmetry: 1/2 */
    assert_near(weight_of(joints, weights, 2, N + N / 2, 0), 0.5, 1e-5);
}

static void test_euclid_k_nearest_and_prune(void **state)
{
    (void)state;
    /* Five point bones on a line; a point nearest to bone 0: with k = 2 only joints 0 and
     * 1 remain; with the default prune, far ones vanish. */
    marey_bone bones[5];
    for (int b = 0; b < 5; b++) {
        bones[b].head = bones[b].tail = marey_vec3_make((float)b, 0, 0);
        bones[b].joint = (uint32_t)(10 + b);
    }
    float pos[3] = {0.2f, 0.5f, 0};
    marey_weights_mesh mesh = {1, pos, 0, NULL};
    marey_weights_options opt;
    memset(&opt, 0, sizeof opt);
    opt.max_influences = 2;
    uint16_t j[2];
    float w[2];
    assert_int_equal(marey_weights_compute(&mesh, bones, 5, &opt, j, w, NULL, NULL), MAREY_OK);
    assert_int_equal(j[0], 10);
    assert_int_equal(j[1], 11);
    assert_true(w[0] > w[1]);
    assert_near(w[0] + w[1], 1.0, 1e-6);
    /* Falloff p = 2: raw weights 1 and (d0/d1)² before normalisation. */
    float d0 = sqrtf(0.04f + 0.25f), d1 = sqrtf(0.64f + 0.25f);
    float r = (d0 / d1) * (d0 / d1);
    assert_near(w[1], r / (1 + r), 1e-6);
}

static void test_bones_from_skeleton(void **state)
{
    (void)state;
    /* root -> a -> b (leaf), root -> c (leaf) */
    int32_t parents[4] = {-1, 0, 1, 0};
    marey_transform rest[4];
    for (int i = 0; i < 4; i++) rest[i] = marey_transform_identity();
    rest[1].translation = marey_vec3_make(1, 0, 0);
    rest[2].translation = marey_vec3_make(1, 0, 0);
    rest[3].translation = marey_vec3_make(0, 2, 0);
    marey_skeleton sk = {4, parents, NULL, rest, NULL};
    marey_mat4 model[4];
    marey_fk_local_to_model(&sk, rest, NULL, 0, 4, model);
    marey_bone bones[8];
    assert_int_equal(marey_weights_bones_from_skeleton(&sk, model, NULL, NULL, 0), 3);
    assert_int_equal(marey_weights_bones_from_skeleton(&sk, model, NULL, bones, 8), 3);
    /* segment root->a drives root, a->b drives a, root->c drives root */
    assert_int_equal(bones[0].joint, 0);
    assert_int_equal(bones[1].joint, 1);
    assert_near(bones[1].head.x, 1, 0);
    assert_near(bones[1].tail.x, 2, 0);
    assert_int_equal(bones[2].joint, 0);
    marey_bone_options bo = {.leaf_bones = true};
    assert_int_equal(marey_weights_bones_from_skeleton(&sk, model, &bo, bones, 8), 5);
    /* leaf b: from (2,0,0) along a->b for half of it */
    assert_int_equal(bones[3].joint, 2);
    assert_near(bones[3].tail.x, 2.5, 1e-6);
    assert_int_equal(bones[4].joint, 3);
    assert_near(bones[4].tail.y, 3, 1e-6);
    /* only roots: point bones */
    int32_t roots[2] = {-1, -1};
    marey_skeleton sr = {2, roots, NULL, rest, NULL};
    assert_int_equal(marey_weights_bones_from_skeleton(&sr, model, NULL, bones, 8), 2);
    assert_int_equal(bones[1].joint, 1);
}

/* ---- bone heat ---------------------------------------------------------------------------- */

/* The heat tests run once per solver: the test's state names it. */
typedef struct heat_solver_case {
    const char *name;
    marey_sparse_spd_solve_fn fn;
} heat_solver_case;
static heat_solver_case solver_builtin = {"built-in CG", NULL};
static heat_solver_case solver_cholmod = {"CHOLMOD", marey_heat_cholmod_solve};

static void heat_options(void **state, marey_weights_options *opt)
{
    memset(opt, 0, sizeof *opt);
    opt->method = MAREY_WEIGHTS_METHOD_HEAT;
    const heat_solver_case *c = state && *state ? (const heat_solver_case *)*state : &solver_builtin;
    opt->heat_solver = c->fn;
}

static void test_heat_cylinder_two_bones(void **state)
{
    /* Cylinder x in [-2, 2], radius 0.5; bones [-2, 0] (joint 0) and [0, 2] (joint 1). */
    fixture_mesh m = fixture_cylinder(-2, 2, 0.5f, 41, 16);
    assert_non_null(m.positions);
    marey_bone bones[2] = {{{-2, 0, 0}, {0, 0, 0}, 0}, {{0, 0, 0}, {2, 0, 0}, 1}};
    marey_weights_mesh mesh = {m.vertex_count, m.positions, m.triangle_count, m.indices};
    marey_weights_options opt;
    heat_options(state, &opt);
    uint16_t *j = malloc(m.vertex_count * 4 * sizeof *j);
    float *w = malloc(m.vertex_count * 4 * sizeof *w);
    marey_weights_report rep;
    marey_error err;
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_weights_compute(&mesh, bones, 2, &opt, j, w, &rep, &err), MAREY_OK);
    check_normalised(w, m.vertex_count, 4);
    assert_int_equal(rep.components, 1);
    assert_int_equal(rep.components_fallback, 0);
    assert_int_equal(rep.vertices_fallback, 0);
    /* The inside of a convex tube sees its axis from everywhere. */
    assert_int_equal(rep.vertices_invisible, 0);
    assert_int_equal(rep.boundary_edges, 0);
    assert_int_equal(rep.nonmanifold_edges, 0);
    float prev = 2;
    for (uint32_t v = 0; v < m.vertex_count; v++) {
        float x = m.positions[3 * v];
        float w0 = weight_of(j, w, 4, v, 0);
        /* ~1 near the ends. On a tube, H = c / R² makes the other bone's weight decay like
         * ½ exp(−|x| / R) away from the joint (the 1D equation −w'' + w / R² = 0), so three
         * radii out (|x| >= 1.5) it is ½ e⁻³ ≈ 0.025, plus the discretisation: 0.03. */
        if (x < -1.5f) assert_near(w0, 1.0, 0.03);
        if (x > 1.5f) assert_near(w0, 0.0, 0.03);
        /* blended in the middle: the ring at the joint is symmetric */
        if (fabsf(x) < 1e-4f) assert_near(w0, 0.5, 0.02);
    }
    /* Along one generator line (vertex k = 0 of each ring), w0 falls monotonically. */
    for (uint32_t i = 0; i < 41; i++) {
        float w0 = weight_of(j, w, 4, i * 16, 0);
        assert_true(w0 <= prev + 1e-6f);
        prev = w0;
    }
    free(j);
    free(w);
    fixture_mesh_free(&m);
}

static void test_heat_islands_fallback(void **state)
{
    /* Two disjoint cylinders: the bones run inside the first; nothing inside the second
     * can see them (every ray crosses the first's closed surface), which would leave the
     * second's block singular. It must fall back, get non-zero weights and say so. */
    fixture_mesh a = fixture_cylinder(-2, 2, 0.5f, 21, 12);
    fixture_mesh b = fixture_cylinder(-2, 2, 0.5f, 21, 12);
    uint32_t nv = a.vertex_count + b.vertex_count, nt = a.triangle_count + b.triangle_count;
    float *pos = malloc((size_t)nv * 3 * sizeof *pos);
    uint32_t *idx = malloc((size_t)nt * 3 * sizeof *idx);
    memcpy(pos, a.positions, (size_t)a.vertex_count * 3 * sizeof *pos);
    for (uint32_t v = 0; v < b.vertex_count; v++) {
        pos[3 * (a.vertex_count + v)] = b.positions[3 * v];
        pos[3 * (a.vertex_count + v) + 1] = b.positions[3 * v + 1] + 3.0f; /* beside it */
        pos[3 * (a.vertex_count + v) + 2] = b.positions[3 * v + 2];
    }
    memcpy(idx, a.indices, (size_t)a.triangle_count * 3 * sizeof *idx);
    for (uint32_t t = 0; t < 3 * b.triangle_count; t++)
        idx[3 * a.triangle_count + t] = b.indices[t] + a.vertex_count;
    /* Bones stop short of the caps: a bone touching the surface would be visible from
     * outside. */
    marey_bone bones[2] = {{{-1.8f, 0, 0}, {0, 0, 0}, 0}, {{0, 0, 0}, {1.8f, 0, 0}, 1}};
    marey_weights_mesh mesh = {nv, pos, nt, idx};
    marey_weights_options opt;
    heat_options(state, &opt);
    uint16_t *j = malloc(nv * 4 * sizeof *j);
    float *w = malloc(nv * 4 * sizeof *w);
    marey_weights_report rep;
    assert_int_equal(marey_weights_compute(&mesh, bones, 2, &opt, j, w, &rep, NULL), MAREY_OK);
    check_normalised(w, nv, 4);
    assert_int_equal(rep.components, 2);
    assert_int_equal(rep.components_fallback, 1);
    assert_int_equal(rep.vertices_fallback, b.vertex_count);
    assert_int_equal(rep.vertices_invisible, b.vertex_count);
    /* Both parts have weights (check_normalised: every vertex sums to 1), and the second
     * follows the bones along x. Its H = c / d² comes from distances of ~3 instead of 0.5,
     * so heat spreads ~6 times further there: a broad blend, not the first part's sharp
     * one, hence only the ordering is asserted. */
    float left = 0, right = 0;
    for (uint32_t v = a.vertex_count; v < nv; v++) {
        float x = pos[3 * v];
        float w0 = weight_of(j, w, 4, v, 0);
        if (x < -1.5f) left = fmaxf(left, w0);
        if (x > 1.5f) right = fmaxf(right, w0);
    }
    assert_true(left > 0.6f);
    assert_true(right < 0.4f);
    free(j);
    free(w);
    free(pos);
    free(idx);
    fixture_mesh_free(&a);
    fixture_mesh_free(&b);
}

static void test_heat_unreferenced_and_degenerate(void **state)
{
    fixture_mesh m = fixture_cylinder(-1, 1, 0.5f, 11, 8);
    uint32_t nv = m.vertex_count + 1, nt = m.triangle_count + 1;
    float *pos = malloc((size_t)nv * 3 * sizeof *pos);
    uint32_t *idx = malloc((size_t)nt * 3 * sizeof *idx);
    memcpy(pos, m.positions, (size_t)m.vertex_count * 3 * sizeof *pos);
    pos[3 * m.vertex_count] = 5, pos[3 * m.vertex_count + 1] = 0, pos[3 * m.vertex_count + 2] = 0;
    memcpy(idx, m.indices, (size_t)m.triangle_count * 3 * sizeof *idx);
    /* a degenerate triangle (repeated index) */
    idx[3 * m.triangle_count] = 0, idx[3 * m.triangle_count + 1] = 0, idx[3 * m.triangle_count + 2] = 1;
    marey_bone bones[2] = {{{-1, 0, 0}, {0, 0, 0}, 0}, {{0, 0, 0}, {1, 0, 0}, 1}};
    marey_weights_mesh mesh = {nv, pos, nt, idx};
    marey_weights_options opt;
    heat_options(state, &opt);
    uint16_t j[4 * 100];
    float w[4 * 100];
    assert_true(nv <= 100);
    marey_weights_report rep;
    assert_int_equal(marey_weights_compute(&mesh, bones, 2, &opt, j, w, &rep, NULL), MAREY_OK);
    check_normalised(w, nv, 4);
    assert_int_equal(rep.vertices_unreferenced, 1);
    assert_int_equal(rep.degenerate_triangles, 1);
    assert_int_equal(rep.components, 1);
    /* the lone vertex at x = 5: Euclidean, nearest is bone 1 */
    assert_true(weight_of(j, w, 4, nv - 1, 1) > 0.5f);
    free(pos);
    free(idx);
    fixture_mesh_free(&m);
}

/* m split at every edge, as some exporters write flat-shaded meshes: each triangle with
 * three vertices of its own (copies of m's), in m's order. */
static fixture_mesh unwelded(const fixture_mesh *m)
{
    fixture_mesh u = {3 * m->triangle_count, m->triangle_count, NULL, NULL};
    u.positions = malloc((size_t)u.vertex_count * 3 * sizeof *u.positions);
    u.indices = malloc((size_t)u.vertex_count * sizeof *u.indices);
    assert_non_null(u.positions);
    assert_non_null(u.indices);
    for (uint32_t c = 0; c < u.vertex_count; c++) {
        memcpy(u.positions + 3 * c, m->positions + 3 * m->indices[c], 3 * sizeof *u.positions);
        u.indices[c] = c;
    }
    return u;
}

static void test_heat_welds_seams(void **state)
{
    /* A cylinder whose every triangle has its own three vertices (a mesh split at every
     * edge, as some exporters write flat-shaded meshes): welded back into one surface, it
     * gives the same weights as the indexed cylinder. */
    fixture_mesh m = fixture_cylinder(-2, 2, 0.5f, 21, 12);
    fixture_mesh u = unwelded(&m);
    uint32_t nv = u.vertex_count;
    marey_bone bones[2] = {{{-1.8f, 0, 0}, {0, 0, 0}, 0}, {{0, 0, 0}, {1.8f, 0, 0}, 1}};
    marey_weights_options opt;
    heat_options(state, &opt);
    marey_weights_mesh split = {nv, u.positions, u.triangle_count, u.indices};
    marey_weights_mesh whole = {m.vertex_count, m.positions, m.triangle_count, m.indices};
    uint16_t *js = malloc(nv * 4 * sizeof *js), *jw = malloc(m.vertex_count * 4 * sizeof *jw);
    float *ws = malloc(nv * 4 * sizeof *ws), *ww = malloc(m.vertex_count * 4 * sizeof *ww);
    marey_weights_report rep;
    assert_int_equal(marey_weights_compute(&whole, bones, 2, &opt, jw, ww, &rep, NULL), MAREY_OK);
    assert_int_equal(rep.vertices_welded, 0);
    assert_int_equal(marey_weights_compute(&split, bones, 2, &opt, js, ws, &rep, NULL), MAREY_OK);
    assert_int_equal(rep.vertices_welded, nv - m.vertex_count);
    assert_int_equal(rep.components, 1);
    for (uint32_t c = 0; c < nv; c++)
        for (uint32_t j = 0; j < 2; j++)
            /* the same system up to the vertex numbering (AMD's ordering may differ): the
             * same solution within the solver's rounding */
            assert_near(weight_of(js, ws, 4, c, j), weight_of(jw, ww, 4, m.indices[c], j), 1e-5);
    /* Without welding every triangle is its own island. */
    opt.no_weld = true;
    assert_int_equal(marey_weights_compute(&split, bones, 2, &opt, js, ws, &rep, NULL), MAREY_OK);
    assert_int_equal(rep.components, m.triangle_count);
    free(js);
    free(jw);
    free(ws);
    free(ww);
    fixture_mesh_free(&u);
    fixture_mesh_free(&m);
}

/* ---- the two solvers against each other ----------------------------------------------------- */

/* Largest |w_cg − w_cholmod| over every vertex and joint, with every joint kept and no
 * pruning, so that no threshold turns a tiny difference into a large one. */
static float heat_solver_difference(const marey_weights_mesh *mesh, const marey_bone *bones,
                                    uint32_t nb, uint32_t joints, uint32_t *iterations)
{
    uint32_t k = joints < MAREY_WEIGHTS_MAX_INFLUENCES ? joints : MAREY_WEIGHTS_MAX_INFLUENCES;
    size_t n = (size_t)mesh->vertex_count * k;
    uint16_t *jc = malloc(n * sizeof *jc), *jh = malloc(n * sizeof *jh);
    float *wc = malloc(n * sizeof *wc), *wh = malloc(n * sizeof *wh);
    assert_non_null(jc);
    assert_non_null(jh);
    assert_non_null(wc);
    assert_non_null(wh);
    marey_weights_options opt;
    heat_options(NULL, &opt);
    opt.max_influences = k;
    opt.prune = -1;
    marey_weights_report rep;
    marey_error err;
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_weights_compute(mesh, bones, nb, &opt, jc, wc, &rep, &err), MAREY_OK);
    assert_true(rep.solver_iterations > 0);
    assert_true(rep.solver_residual <= mareyi_pcg_tolerance(mesh->vertex_count));
    *iterations = rep.solver_iterations;
    opt.heat_solver = marey_heat_cholmod_solve;
    assert_int_equal(marey_weights_compute(mesh, bones, nb, &opt, jh, wh, &rep, &err), MAREY_OK);
    assert_int_equal(rep.solver_iterations, 0); /* only the built-in counts them */
    float worst = 0;
    for (uint32_t v = 0; v < mesh->vertex_count; v++)
        for (uint32_t j = 0; j < joints; j++)
            worst = fmaxf(worst, fabsf(weight_of(jc, wc, k, v, j) - weight_of(jh, wh, k, v, j)));
    free(jc);
    free(jh);
    free(wc);
    free(wh);
    return worst;
}

static void test_heat_cg_matches_cholmod(void **state)
{
    (void)state;
    /* CG stops at ‖r‖ ≤ τ ‖b‖ (τ = 2^6 ε √n ≈ 2e-12 here), which on these meshes puts its
     * solution within ~1e-8 of CHOLMOD's before the cast to float (measured). The weights
     * are then floats (2^-24 ≈ 6e-8 each) divided by a float sum of up to 16 of them, a
     * few ulps of 1 (measured: ≤ 1.8e-7); 2^-20 ≈ 9.5e-7 is 16 ulps, and far below
     * anything visible (a unorm16 step is 1.5e-5). */
    const float tol = 0x1p-20f;
    uint32_t it;
    /* a straight cylinder with two bones */
    fixture_mesh c = fixture_cylinder(-2, 2, 0.5f, 41, 16);
    marey_bone b2[2] = {{{-2, 0, 0}, {0, 0, 0}, 0}, {{0, 0, 0}, {2, 0, 0}, 1}};
    marey_weights_mesh mc = {c.vertex_count, c.positions, c.triangle_count, c.indices};
    float d = heat_solver_difference(&mc, b2, 2, 2, &it);
    print_message("cylinder, 2 bones: max |CG - CHOLMOD| = %.3g, %u CG iterations\n", d, it);
    assert_true(d <= tol);
    /* the same cylinder with a chain of 12 bones: many right-hand sides, sharper blends */
    marey_bone b12[12];
    for (uint32_t b = 0; b < 12; b++) {
        b12[b].head = marey_vec3_make(-1.8f + 3.6f * (float)b / 12, 0, 0);
        b12[b].tail = marey_vec3_make(-1.8f + 3.6f * (float)(b + 1) / 12, 0, 0);
        b12[b].joint = b;
    }
    d = heat_solver_difference(&mc, b12, 12, 12, &it);
    print_message("cylinder, 12 bones: max |CG - CHOLMOD| = %.3g, %u CG iterations\n", d, it);
    assert_true(d <= tol);
    /* two fingers joined by a bend, three bones */
    fixture_u u = {0.7f, 4.0f};
    fixture_mesh f = fixture_tube(fixture_u_path, &u, 120, 16, 0.5f);
    marey_bone b3[3] = {{{-0.7f, 4, 0}, {-0.7f, 0, 0}, 0},
                        {{-0.7f, 0, 0}, {0.7f, 0, 0}, 1},
                        {{0.7f, 0, 0}, {0.7f, 4, 0}, 2}};
    marey_weights_mesh mf = {f.vertex_count, f.positions, f.triangle_count, f.indices};
    d = heat_solver_difference(&mf, b3, 3, 3, &it);
    print_message("fingers, 3 bones: max |CG - CHOLMOD| = %.3g, %u CG iterations\n", d, it);
    assert_true(d <= tol);
    /* the fingers' vertices moved a little off the grid, so that the triangles are uneven
     * (obtuse ones clamp their cotangents) */
    uint64_t rng = 11;
    for (uint32_t v = 0; v < f.vertex_count; v++)
        for (int k = 0; k < 3; k++) {
            rng = rng * 6364136223846793005ull + 1442695040888963407ull;
            f.positions[3 * v + k] += ((float)((rng >> 33) % 1000) / 1000.0f - 0.5f) * 0.03f;
        }
    d = heat_solver_difference(&mf, b3, 3, 3, &it);
    print_message("jittered fingers, 3 bones: max |CG - CHOLMOD| = %.3g, %u CG iterations\n", d, it);
    assert_true(d <= tol);
    fixture_mesh_free(&c);
    fixture_mesh_free(&f);
}

static void test_heat_many_bones_threads(void **state)
{
    (void)state;
    /* 300 point bones (past the 256 kept on the stack in the nearest-bone pass): the same
     * weights with 1 and 3 threads, bit for bit (each bone's CG runs the same operations
     * whichever thread does it), and with CHOLMOD within the tolerance above. */
    fixture_mesh m = fixture_cylinder(-2, 2, 0.5f, 21, 8);
    enum { NB = 300 };
    marey_bone *bones = malloc(NB * sizeof *bones);
    assert_non_null(bones);
    for (uint32_t b = 0; b < NB; b++) {
        bones[b].head = bones[b].tail = marey_vec3_make(-1.9f + 3.8f * (float)b / (NB - 1), 0, 0);
        bones[b].joint = b;
    }
    marey_weights_mesh mesh = {m.vertex_count, m.positions, m.triangle_count, m.indices};
    size_t n = (size_t)m.vertex_count * 4;
    uint16_t *j1 = malloc(n * sizeof *j1), *j3 = malloc(n * sizeof *j3), *jh = malloc(n * sizeof *jh);
    float *w1 = malloc(n * sizeof *w1), *w3 = malloc(n * sizeof *w3), *wh = malloc(n * sizeof *wh);
    marey_weights_options opt;
    heat_options(NULL, &opt);
    opt.thread_count = 1;
    assert_int_equal(marey_weights_compute(&mesh, bones, NB, &opt, j1, w1, NULL, NULL), MAREY_OK);
    opt.thread_count = 3;
    assert_int_equal(marey_weights_compute(&mesh, bones, NB, &opt, j3, w3, NULL, NULL), MAREY_OK);
    assert_memory_equal(j1, j3, n * sizeof *j1);
    assert_memory_equal(w1, w3, n * sizeof *w1);
    check_normalised(w1, m.vertex_count, 4);
    opt.heat_solver = marey_heat_cholmod_solve;
    assert_int_equal(marey_weights_compute(&mesh, bones, NB, &opt, jh, wh, NULL, NULL), MAREY_OK);
    for (uint32_t v = 0; v < m.vertex_count; v++)
        for (uint32_t i = 0; i < 4; i++) {
            uint16_t jj = j1[(size_t)v * 4 + i];
            /* the top weights only: a slot may hold another joint where two tie */
            if (i == 0) assert_near(weight_of(j1, w1, 4, v, jj), weight_of(jh, wh, 4, v, jj), 0x1p-20);
        }
    free(bones);
    free(j1);
    free(j3);
    free(jh);
    free(w1);
    free(w3);
    free(wh);
    fixture_mesh_free(&m);
}

/* A solver that records what it was given and hands the system to the built-in one. */
typedef struct recording_solver {
    void *user;
    uint32_t n, rhs;
    marey_result result; /* MAREY_OK: solve; else return this */
} recording_solver;
static recording_solver recorded;

static marey_result record_solve(void *user, const marey_sparse_spd *A, const double *B,
                                 uint32_t rhs_count, double *X, marey_error *error)
{
    recorded.user = user;
    recorded.n = A->n;
    recorded.rhs = rhs_count;
    /* the layout the header promises: diagonal first, rows increasing below it */
    for (uint32_t j = 0; j < A->n; j++) {
        assert_int_equal(A->row_index[A->col_start[j]], j);
        for (uint32_t p = A->col_start[j] + 1; p < A->col_start[j + 1]; p++) {
            assert_true(A->row_index[p] > A->row_index[p - 1]);
            assert_true(A->values[p] <= 0); /* an M-matrix */
        }
    }
    if (recorded.result != MAREY_OK) return recorded.result;
    return marey_sparse_spd_solve_pcg(NULL, A, B, rhs_count, X, error);
}

static void test_heat_custom_solver(void **state)
{
    (void)state;
    fixture_mesh m = fixture_cylinder(-1, 1, 0.5f, 11, 8);
    marey_bone bones[2] = {{{-1, 0, 0}, {0, 0, 0}, 0}, {{0, 0, 0}, {1, 0, 0}, 1}};
    marey_weights_mesh mesh = {m.vertex_count, m.positions, m.triangle_count, m.indices};
    uint16_t j[4 * 100];
    float w[4 * 100];
    assert_true(m.vertex_count <= 100);
    marey_weights_options opt;
    heat_options(NULL, &opt);
    opt.heat_solver = record_solve;
    memset(&recorded, 0, sizeof recorded);
    assert_int_equal(marey_weights_compute(&mesh, bones, 2, &opt, j, w, NULL, NULL), MAREY_OK);
    assert_int_equal(recorded.n, m.vertex_count);
    assert_int_equal(recorded.rhs, 2);
    /* user NULL: the options' allocator (a copy of it, inside the call) */
    assert_non_null(recorded.user);
    assert_memory_equal(recorded.user, &opt.allocator, sizeof opt.allocator);
    int token;
    opt.heat_solver_user = &token;
    assert_int_equal(marey_weights_compute(&mesh, bones, 2, &opt, j, w, NULL, NULL), MAREY_OK);
    assert_ptr_equal(recorded.user, &token);
    /* a solver's failure is the call's */
    recorded.result = MAREY_ERROR_NOT_CONVERGED;
    assert_int_equal(marey_weights_compute(&mesh, bones, 2, &opt, j, w, NULL, NULL),
                     MAREY_ERROR_NOT_CONVERGED);
    fixture_mesh_free(&m);
}

/* ---- allocation failures ------------------------------------------------------------------ */

typedef struct sweep_case {
    marey_weights_mesh mesh;
    const marey_bone *bones;
    uint32_t bone_count;
    marey_weights_method method;
    uint32_t threads;
} sweep_case;

static marey_result sweep_weights(void *user, const marey_allocator *al, marey_error *err)
{
    const sweep_case *c = user;
    marey_weights_options opt;
    memset(&opt, 0, sizeof opt);
    opt.method = c->method;
    opt.thread_count = c->threads;
    opt.allocator = *al;
    uint16_t j[4 * 700];
    float w[4 * 700];
    assert_true(c->mesh.vertex_count <= 700);
    return marey_weights_compute(&c->mesh, c->bones, c->bone_count, &opt, j, w, NULL, err);
}

static void test_heat_alloc_failures(void **state)
{
    (void)state;
    /* Every allocation of heat (built-in solver) and geodesic weights goes through the
     * options' allocator, and each failing one gives OUT_OF_MEMORY with nothing leaked:
     * on a mesh split at every edge (the welding path), and with 300 bones and 2 threads
     * (the nearest-bone scratch and one CG per thread). */
    fixture_mesh m = fixture_cylinder(-1, 1, 0.5f, 6, 6);
    fixture_mesh u = unwelded(&m);
    uint32_t nv = u.vertex_count;
    marey_bone bones[300];
    for (uint32_t b = 0; b < 300; b++) {
        bones[b].head = bones[b].tail = marey_vec3_make(-0.9f + 1.8f * (float)b / 299, 0, 0);
        bones[b].joint = b % 7;
    }
    sweep_case c = {{nv, u.positions, u.triangle_count, u.indices}, bones, 2, MAREY_WEIGHTS_METHOD_HEAT, 1};
    size_t n = marey_test_alloc_sweep("heat, welded", sweep_weights, &c, NULL);
    c.mesh = (marey_weights_mesh){m.vertex_count, m.positions, m.triangle_count, m.indices};
    c.bone_count = 300;
    c.threads = 2;
    n += marey_test_alloc_sweep("heat, 300 bones, 2 threads", sweep_weights, &c, NULL);
    c.method = MAREY_WEIGHTS_METHOD_GEODESIC;
    n += marey_test_alloc_sweep("geodesic, 300 bones, 2 threads", sweep_weights, &c, NULL);
    print_message("%zu allocations failed one at a time\n", n);
    fixture_mesh_free(&u);
    fixture_mesh_free(&m);
}

/* ---- the sparse solvers on small systems --------------------------------------------------- */

/* The tridiagonal −x'' + s x on n points (diagonal 2 + s, off-diagonal −1), lower
 * triangle in compressed columns. */
typedef struct tridiag {
    uint32_t cs[65], ri[128];
    double v[128];
    marey_sparse_spd A;
} tridiag;

static void tridiag_make(tridiag *t, uint32_t n, double s)
{
    uint32_t at = 0;
    for (uint32_t j = 0; j < n; j++) {
        t->cs[j] = at;
        t->ri[at] = j;
        t->v[at++] = 2 + s;
        if (j + 1 < n) {
            t->ri[at] = j + 1;
            t->v[at++] = -1;
        }
    }
    t->cs[n] = at;
    t->A = (marey_sparse_spd){n, at, t->cs, t->ri, t->v};
}

static void test_sparse_pcg_small(void **state)
{
    (void)state;
    enum { N = 64 };
    tridiag t;
    tridiag_make(&t, N, 0.05);
    /* B = A X* for a known X* (two columns), plus a zero column (X must come back 0) */
    double xs[2 * N], B[3 * N], X[3 * N], Xc[3 * N];
    for (uint32_t i = 0; i < N; i++) {
        xs[i] = sin(0.1 * i);
        xs[N + i] = (double)(i % 5) - 2;
    }
    for (uint32_t c = 0; c < 2; c++)
        for (uint32_t i = 0; i < N; i++) {
            double s = (2 + 0.05) * xs[c * N + i];
            if (i > 0) s -= xs[c * N + i - 1];
            if (i + 1 < N) s -= xs[c * N + i + 1];
            B[c * N + i] = s;
        }
    memset(B + 2 * N, 0, N * sizeof *B);
    memset(X, 0xff, sizeof X); /* NaN: every entry must be written */
    assert_int_equal(marey_sparse_spd_solve_pcg(NULL, &t.A, B, 3, X, NULL), MAREY_OK);
    assert_int_equal(marey_heat_cholmod_solve(NULL, &t.A, B, 3, Xc, NULL), MAREY_OK);
    /* κ ≤ (4 + s) / s ≈ 81 and τ = 2^6 ε √64 ≈ 1.1e-13: |x − x*| ≲ κ τ |x*| ≈ 1e-11 */
    for (uint32_t i = 0; i < 2 * N; i++) {
        assert_near(X[i], xs[i], 1e-9);
        assert_near(Xc[i], xs[i], 1e-12); /* a direct solve: rounding only */
    }
    for (uint32_t i = 0; i < N; i++) assert_true(X[2 * N + i] == 0);
    /* IC(0) of a tridiagonal matrix has no fill to drop: it is the exact Cholesky factor,
     * so CG ends after one iteration. */
    mareyi_pcg_stats st;
    assert_int_equal(mareyi_sparse_spd_pcg(&t.A, B, 2, X, NULL, 2, &st, NULL), MAREY_OK);
    assert_int_equal(st.iterations, 1);
    assert_false(st.jacobi);
    /* an empty system is solved */
    marey_sparse_spd empty = {0, 0, t.cs, t.ri, t.v};
    assert_int_equal(marey_sparse_spd_solve_pcg(NULL, &empty, B, 1, X, NULL), MAREY_OK);
}

static void test_sparse_pcg_rejects(void **state)
{
    (void)state;
    marey_error err;
    memset(&err, 0, sizeof err);
    /* [[1, −2], [−2, 1]] is indefinite (eigenvalues −1 and 3): IC(0) breaks down (1 − 4 <
     * 0), Jacobi takes over and CG meets pᵀ A p < 0 in its second step. */
    uint32_t cs[3] = {0, 2, 3}, ri[3] = {0, 1, 1};
    double v[3] = {1, -2, 1}, b[2] = {1, 0}, x[2];
    marey_sparse_spd A = {2, 3, cs, ri, v};
    assert_int_equal(marey_sparse_spd_solve_pcg(NULL, &A, b, 1, x, &err), MAREY_ERROR_NOT_CONVERGED);
    assert_non_null(strstr(err.message, "not positive definite"));
    assert_int_equal(marey_heat_cholmod_solve(NULL, &A, b, 1, x, &err), MAREY_ERROR_NOT_CONVERGED);
    /* layouts the header rules out */
    v[1] = -0.5;
    ri[0] = 1; /* column 0 does not start with its diagonal */
    assert_int_equal(marey_sparse_spd_solve_pcg(NULL, &A, b, 1, x, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "column 0"));
    ri[0] = 0;
    v[2] = 0; /* a zero pivot */
    assert_int_equal(marey_sparse_spd_solve_pcg(NULL, &A, b, 1, x, &err), MAREY_ERROR_INVALID_DATA);
    v[2] = 1;
    cs[2] = 2; /* col_start[n] is not nnz */
    assert_int_equal(marey_sparse_spd_solve_pcg(NULL, &A, b, 1, x, &err), MAREY_ERROR_INVALID_ARGUMENT);
    cs[2] = 3;
    assert_int_equal(marey_sparse_spd_solve_pcg(NULL, NULL, b, 1, x, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_sparse_spd_solve_pcg(NULL, &A, NULL, 1, x, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_heat_cholmod_solve(NULL, &A, b, 1, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    /* and, valid again, solved: [[1, −½], [−½, 1]] x = (1, 0) gives x = (4/3, 2/3) */
    assert_int_equal(marey_sparse_spd_solve_pcg(NULL, &A, b, 1, x, NULL), MAREY_OK);
    assert_near(x[0], 4.0 / 3.0, 1e-12);
    assert_near(x[1], 2.0 / 3.0, 1e-12);
    /* the iteration cap and tolerance as the header states them */
    assert_int_equal(mareyi_pcg_max_iterations(10000), 2500);
    assert_int_equal(mareyi_pcg_max_iterations(100), 110);
    assert_near(mareyi_pcg_tolerance(20000), 64 * DBL_EPSILON * sqrt(20000.0), 1e-20);
}

/* ---- geodesic ------------------------------------------------------------------------------ */

static void test_geodesic_no_leak_between_fingers(void **state)
{
    (void)state;
    /* Two fingers 1.4 apart (radius 0.5: a 0.4 gap) joined by a bend at the bottom. Bones:
     * finger A (joint 0), the bend (joint 1), finger B (joint 2). */
    fixture_u u = {0.7f, 4.0f};
    fixture_mesh m = fixture_tube(fixture_u_path, &u, 120, 16, 0.5f);
    marey_bone bones[3] = {{{-0.7f, 4, 0}, {-0.7f, 0, 0}, 0},
                           {{-0.7f, 0, 0}, {0.7f, 0, 0}, 1},
                           {{0.7f, 0, 0}, {0.7f, 4, 0}, 2}};
    /* the bend bone as a straight chord is enough for this test: it is far from the tips */
    marey_weights_mesh mesh = {m.vertex_count, m.positions, m.triangle_count, m.indices};
    uint16_t *je = malloc(m.vertex_count * 4 * sizeof *je), *jg = malloc(m.vertex_count * 4 * sizeof *jg);
    float *we = malloc(m.vertex_count * 4 * sizeof *we), *wg = malloc(m.vertex_count * 4 * sizeof *wg);
    marey_weights_options opt;
    memset(&opt, 0, sizeof opt);
    assert_int_equal(marey_weights_compute(&mesh, bones, 3, &opt, je, we, NULL, NULL), MAREY_OK);
    opt.method = MAREY_WEIGHTS_METHOD_GEODESIC;
    marey_weights_report rep;
    assert_int_equal(marey_weights_compute(&mesh, bones, 3, &opt, jg, wg, &rep, NULL), MAREY_OK);
    check_normalised(wg, m.vertex_count, 4);
    assert_int_equal(rep.components, 1);
    /* Vertices of finger A, high up (y > 2.5), on the side facing finger B (x > -0.3). */
    uint32_t checked = 0;
    float max_geo = 0, min_euc = 1;
    for (uint32_t v = 0; v < m.vertex_count; v++) {
        float x = m.positions[3 * v], y = m.positions[3 * v + 1];
        if (x < 0 && x > -0.3f && y > 2.5f && y < 3.9f) {
            float e = weight_of(je, we, 4, v, 2), g = weight_of(jg, wg, 4, v, 2);
            max_geo = fmaxf(max_geo, g);
            min_euc = fminf(min_euc, e);
            checked++;
        }
    }
    assert_true(checked > 10);
    print_message("finger B's weight on finger A's inner side: Euclidean >= %.3f, geodesic <= %.4f\n",
                  min_euc, max_geo);
    /* Euclidean: 0.5 vs 0.9 from the two axes, (0.5/0.9)² = 0.31 raw, ~0.23 normalised:
     * noticeable. Geodesic: the shortest walk from finger B goes down B, round the inside
     * of the bend (radius 0.2) and up A: ≥ 0.5 + 0.6 + 2.5 ≈ 3.6 for y > 2.5, so
     * (0.5/3.6)² < 0.02 raw, and about half of that at the top. 10x less than Euclidean. */
    assert_true(min_euc > 0.15f);
    assert_true(max_geo < 0.02f);
    free(je);
    free(jg);
    free(we);
    free(wg);
    fixture_mesh_free(&m);
}

static void test_geodesic_islands(void **state)
{
    (void)state;
    /* An island with no bone nearby still gets weights (its vertices seed their nearest
     * bone ignoring visibility). */
    fixture_mesh a = fixture_cylinder(-1, 1, 0.5f, 11, 8);
    uint32_t nv = 2 * a.vertex_count, nt = 2 * a.triangle_count;
    float *pos = malloc((size_t)nv * 3 * sizeof *pos);
    uint32_t *idx = malloc((size_t)nt * 3 * sizeof *idx);
    for (uint32_t v = 0; v < a.vertex_count; v++)
        for (int k = 0; k < 3; k++) {
            pos[3 * v + k] = a.positions[3 * v + k];
            pos[3 * (a.vertex_count + v) + k] = a.positions[3 * v + k] + (k == 1 ? 3.0f : 0.0f);
        }
    for (uint32_t t = 0; t < 3 * a.triangle_count; t++) {
        idx[t] = a.indices[t];
        idx[3 * a.triangle_count + t] = a.indices[t] + a.vertex_count;
    }
    marey_bone bones[2] = {{{-0.8f, 0, 0}, {0, 0, 0}, 0}, {{0, 0, 0}, {0.8f, 0, 0}, 1}};
    marey_weights_mesh mesh = {nv, pos, nt, idx};
    marey_weights_options opt;
    memset(&opt, 0, sizeof opt);
    opt.method = MAREY_WEIGHTS_METHOD_GEODESIC;
    uint16_t *j = malloc(nv * 4 * sizeof *j);
    float *w = malloc(nv * 4 * sizeof *w);
    marey_weights_report rep;
    assert_int_equal(marey_weights_compute(&mesh, bones, 2, &opt, j, w, &rep, NULL), MAREY_OK);
    check_normalised(w, nv, 4);
    assert_int_equal(rep.components, 2);
    assert_int_equal(rep.vertices_fallback, a.vertex_count);
    free(j);
    free(w);
    free(pos);
    free(idx);
    fixture_mesh_free(&a);
}

/* ---- internals: BVH and edges ---------------------------------------------------------------- */

static void test_bvh_matches_brute_force(void **state)
{
    (void)state;
    fixture_u u = {0.7f, 2.0f};
    fixture_mesh m = fixture_tube(fixture_u_path, &u, 40, 10, 0.5f);
    mareyi_bvh bvh;
    assert_int_equal(mareyi_bvh_build(&bvh, m.positions, m.indices, m.triangle_count, NULL), MAREY_OK);
    uint64_t rng = 7;
    int hits = 0;
    for (int i = 0; i < 2000; i++) {
        float c[6];
        for (int k = 0; k < 6; k++) {
            rng = rng * 6364136223846793005ull + 1442695040888963407ull;
            c[k] = (float)((rng >> 33) % 10000) / 10000.0f * 5.0f - 2.5f;
        }
        marey_vec3 p = {c[0], c[1] + 1, c[2] * 0.3f}, q = {c[3], c[4] + 1, c[5] * 0.3f};
        bool brute = false;
        for (uint32_t t = 0; t < m.triangle_count && !brute; t++) {
            const uint32_t *tri = m.indices + 3 * t;
            brute = mareyi_segment_triangle(p, marey_vec3_sub(q, p), mareyi_vtx(m.positions, tri[0]),
                                            mareyi_vtx(m.positions, tri[1]),
                                            mareyi_vtx(m.positions, tri[2]), 0, 1);
        }
        assert_int_equal(mareyi_bvh_segment_blocked(&bvh, p, q, 0, 1, UINT32_MAX), brute);
        hits += brute;
    }
    assert_true(hits > 100 && hits < 1900); /* both outcomes exercised */
    mareyi_bvh_free(&bvh);
    fixture_mesh_free(&m);
}

static void test_edges_cotangents(void **state)
{
    (void)state;
    /* A unit right isoceles pair of triangles (a square split on its diagonal): the
     * diagonal's two opposite angles are 90° (cot 0), each side's is 45° (cot 1). */
    float pos[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    mareyi_edge *e;
    uint32_t n, degen;
    assert_int_equal(mareyi_mesh_edges(pos, 4, idx, 2, NULL, &e, &n, &degen), MAREY_OK);
    assert_int_equal(n, 5);
    assert_int_equal(degen, 0);
    for (uint32_t i = 0; i < n; i++) {
        if (e[i].a == 0 && e[i].b == 2) {
            assert_int_equal(e[i].triangles, 2);
            assert_near(e[i].cot_sum, 0.0, 1e-6);
        } else {
            assert_int_equal(e[i].triangles, 1);
            assert_near(e[i].cot_sum, 1.0, 1e-6);
        }
    }
    marey_free(NULL, e, n * sizeof *e);
}

/* ---- validation ------------------------------------------------------------------------------ */

static void test_validation(void **state)
{
    float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    uint32_t idx[3] = {0, 1, 3};
    marey_bone bone = {{0, 0, 0}, {1, 0, 0}, 0};
    marey_weights_mesh mesh = {3, pos, 1, idx};
    uint16_t j[3 * 4];
    float w[3 * 4];
    marey_error err;
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_weights_compute(&mesh, &bone, 1, NULL, j, w, NULL, &err), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(err.message, "triangle 0"));
    idx[2] = 2;
    assert_int_equal(marey_weights_compute(NULL, &bone, 1, NULL, j, w, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_weights_compute(&mesh, &bone, 0, NULL, j, w, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    marey_weights_options opt;
    heat_options(state, &opt);
    opt.method = MAREY_WEIGHTS_METHOD_EUCLIDEAN;
    opt.max_influences = MAREY_WEIGHTS_MAX_INFLUENCES + 1;
    assert_int_equal(marey_weights_compute(&mesh, &bone, 1, &opt, j, w, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    opt.max_influences = 0;
    opt.method = MAREY_WEIGHTS_METHOD_COUNT;
    assert_int_equal(marey_weights_compute(&mesh, &bone, 1, &opt, j, w, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    opt.method = MAREY_WEIGHTS_METHOD_HEAT;
    pos[4] = NAN;
    assert_int_equal(marey_weights_compute(&mesh, &bone, 1, &opt, j, w, NULL, &err), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(err.message, "vertex 1"));
    pos[4] = 0;
    bone.joint = 70000;
    assert_int_equal(marey_weights_compute(&mesh, &bone, 1, &opt, j, w, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    bone.joint = 0;
    /* a single triangle with one bone: heat gives weight 1 everywhere */
    assert_int_equal(marey_weights_compute(&mesh, &bone, 1, &opt, j, w, NULL, NULL), MAREY_OK);
    for (int v = 0; v < 3; v++) assert_near(w[4 * v], 1.0, 1e-6);
    marey_weights_method mth;
    assert_true(marey_weights_method_parse("geodesic", &mth));
    assert_int_equal(mth, MAREY_WEIGHTS_METHOD_GEODESIC);
    assert_true(marey_weights_method_parse("euclidean", &mth));
    assert_false(marey_weights_method_parse("harmonic", &mth));
    assert_string_equal(marey_weights_method_name(MAREY_WEIGHTS_METHOD_HEAT), "heat");
    assert_null(marey_weights_method_name(MAREY_WEIGHTS_METHOD_COUNT));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_euclid_on_bone_and_monotone),
        cmocka_unit_test(test_euclid_k_nearest_and_prune),
        cmocka_unit_test(test_bones_from_skeleton),
        cmocka_unit_test_prestate(test_heat_cylinder_two_bones, &solver_builtin),
        cmocka_unit_test_prestate(test_heat_cylinder_two_bones, &solver_cholmod),
        cmocka_unit_test_prestate(test_heat_islands_fallback, &solver_builtin),
        cmocka_unit_test_prestate(test_heat_islands_fallback, &solver_cholmod),
        cmocka_unit_test_prestate(test_heat_unreferenced_and_degenerate, &solver_builtin),
        cmocka_unit_test_prestate(test_heat_unreferenced_and_degenerate, &solver_cholmod),
        cmocka_unit_test_prestate(test_heat_welds_seams, &solver_builtin),
        cmocka_unit_test_prestate(test_heat_welds_seams, &solver_cholmod),
        cmocka_unit_test(test_heat_cg_matches_cholmod),
        cmocka_unit_test(test_heat_many_bones_threads),
        cmocka_unit_test(test_heat_custom_solver),
        cmocka_unit_test(test_heat_alloc_failures),
        cmocka_unit_test(test_sparse_pcg_small),
        cmocka_unit_test(test_sparse_pcg_rejects),
        cmocka_unit_test(test_geodesic_no_leak_between_fingers),
        cmocka_unit_test(test_geodesic_islands),
        cmocka_unit_test(test_bvh_matches_brute_force),
        cmocka_unit_test(test_edges_cotangents),
        cmocka_unit_test_prestate(test_validation, &solver_builtin),
        cmocka_unit_test_prestate(test_validation, &solver_cholmod),
    };
    return marey_test_run(tests, NULL, NULL);
}
