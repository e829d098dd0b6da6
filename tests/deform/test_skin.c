/* LBS and DQS kernels: exact cases, SIMD against the scalar reference, strides, ranges,
 * threads, validation. */
#include "test_common.h"

#define SKIN_MESH_SEED 12345ULL
#include "skin_mesh.h"

#include "marey/skin.h"
#include "cpu.h"
#include "skin_internal.h"

#include <float.h>
#include <stdlib.h>
#include <string.h>

static marey_mat4 random_matrix(bool rigid)
{
    marey_quat q = marey_quat_normalize(marey_quat_make(srand1(), srand1(), srand1(), srand1()));
    marey_vec3 s = rigid ? marey_vec3_make(1, 1, 1)
                         : marey_vec3_make(0.5f + 1.5f * frand(), 0.5f + 1.5f * frand(), 0.5f + 1.5f * frand());
    marey_transform t = {marey_vec3_make(3 * srand1(), 3 * srand1(), 3 * srand1()), q, s};
    return marey_transform_to_mat4(t);
}

static void identity_palette(void **state)
{
    (void)state;
    mesh m = make_mesh(37, 4, 3);
    marey_mat4 id[3] = {marey_mat4_identity(), marey_mat4_identity(), marey_mat4_identity()};
    marey_dualquat dq[3];
    assert_false(marey_skin_dualquats_from_matrices(id, 3, dq, NULL));
    float *op = malloc(12 * 37), *on = malloc(12 * 37), *ot = malloc(16 * 37);
    marey_skin_job j = mesh_job(&m, id, dq, 3, op, on, ot);
    assert_int_equal(marey_skin_validate(&j, MAREY_SKINNING_LBS, true, NULL), MAREY_OK);
    for (int method = 0; method < 2; method++) {
        marey_skin_run(&j, (marey_skinning_method)method, 0, 37);
        for (uint32_t i = 0; i < 37 * 3; i++) {
            /* weights sum to 1 within ~C ulps: the identity palette scales by Σw */
            assert_near(op[i], m.pos[i], 8 * FLT_EPSILON * 2);
            assert_near(on[i], m.nrm[i], 8 * FLT_EPSILON);
        }
        for (uint32_t i = 0; i < 37; i++) assert_true(ot[4 * i + 3] == m.tan[4 * i + 3]);
    }
    free(op);
    free(on);
    free(ot);
    free_mesh(&m);
}

/* A single rigid joint: LBS and DQS both give M p exactly (to rounding). */
static void single_joint_rigid(void **state)
{
    (void)state;
    mesh m = make_mesh(21, 1, 1);
    for (uint32_t i = 0; i < m.n; i++) m.weights[i] = 1.0f;
    marey_mat4 M = random_matrix(true);
    marey_dualquat dq;
    assert_false(marey_skin_dualquats_from_matrices(&M, 1, &dq, NULL));
    float op[21 * 3], on[21 * 3];
    marey_skin_job j = mesh_job(&m, &M, &dq, 1, op, on, NULL);
    for (int method = 0; method < 2; method++) {
        marey_skin_run(&j, (marey_skinning_method)method, 0, m.n);
        for (uint32_t v = 0; v < m.n; v++) {
            marey_vec3 p = marey_mat4_transform_point(M, marey_vec3_make(m.pos[3 * v], m.pos[3 * v + 1], m.pos[3 * v + 2]));
            marey_vec3 n = marey_mat4_transform_vector(M, marey_vec3_make(m.nrm[3 * v], m.nrm[3 * v + 1], m.nrm[3 * v + 2]));
            /* |p| ≤ 2√3 + 3√3: a few ulps of ~10 */
            assert_near(op[3 * v], p.x, 1e-5);
            assert_near(op[3 * v + 1], p.y, 1e-5);
            assert_near(op[3 * v + 2], p.z, 1e-5);
            assert_near(on[3 * v], n.x, 1e-6);
            assert_near(on[3 * v + 1], n.y, 1e-6);
            assert_near(on[3 * v + 2], n.z, 1e-6);
        }
    }
    free_mesh(&m);
}

/* Normals under non-uniform scale use the inverse transpose: they stay perpendicular to
 * skinned tangents; a mirror keeps them outward. */
static void normals_inverse_transpose(void **state)
{
    (void)state;
    marey_mat4 M[2] = {marey_mat4_scaling(marey_vec3_make(3, 1, 0.5f)), marey_mat4_scaling(marey_vec3_make(-1, 1, 1))};
    float pos[3] = {0, 0, 0}, nrm[3], tan[4];
    marey_vec3 n = marey_vec3_normalize(marey_vec3_make(1, 1, 1));
    marey_vec3 t = marey_vec3_normalize(marey_vec3_make(1, -1, 0));
    memcpy(nrm, &n, 12);
    memcpy(tan, &t, 12);
    tan[3] = 1;
    uint16_t jj = 0;
    float w = 1;
    float op[3], on[3], ot[4];
    marey_skin_job j = {0};
    j.vertex_count = 1;
    j.influence_count = 1;
    j.joints = &jj;
    j.weights = &w;
    j.joint_count = 2;
    j.matrices = M;
    j.in_positions = pos;
    j.in_normals = nrm;
    j.in_tangents = tan;
    j.out_positions = op;
    j.out_normals = on;
    j.out_tangents = ot;
    marey_skin_lbs(&j, 0, 1);
    marey_vec3 N = marey_vec3_make(on[0], on[1], on[2]), T = marey_vec3_make(ot[0], ot[1], ot[2]);
    assert_near(marey_vec3_dot(N, T), 0, 1e-6);
    assert_near(marey_vec3_length(N), 1, 1e-6);
    /* the inverse transpose of diag(3,1,.5) applied to (1,1,1): (1/3, 1, 2) normalised */
    marey_vec3 e = marey_vec3_normalize(marey_vec3_make(1.0f / 3, 1, 2));
    assert_near(N.x, e.x, 1e-6);
    assert_near(N.y, e.y, 1e-6);
    assert_near(N.z, e.z, 1e-6);
    jj = 1; /* the mirror: x flips for the normal too, not the opposite */
    marey_skin_lbs(&j, 0, 1);
    assert_near(on[0], -n.x, 1e-6);
    assert_near(on[1], n.y, 1e-6);
    assert_near(on[2], n.z, 1e-6);
}

/* Tolerance of a kernel against the reference. Both sum C products per matrix entry, the
 * kernel with FMAs (one rounding fewer per term: at most C ulps apart), then 3 more
 * products for the transform, and DQS another ~10 operations (normalisation by rsqrt and
 * a Newton step, 2 ulps, then the rotation). Terms are bounded by |M| (|L| ≤ 2,
 * |t| ≤ 5.2) times |p| ≤ 3.5, so by 16, whose ulp is 16 ε: positions within (C + 4)/2
 * ulps of 16, (C + 4) · 8 ε absolute. Normals and tangents are unit after normalisation;
 * their cofactors are products of two blended entries (2 (C + 2) ulps of |L|² ≤ 4),
 * relative to a length ≥ 0.125 for the scales used (0.5..2): (C + 2) · 32 ε. */
static double tol_pos(uint32_t C) { return (C + 4) * 8.0 * FLT_EPSILON; }
static double tol_nrm(uint32_t C) { return (C + 2) * 32.0 * FLT_EPSILON; }

static void compare(const float *a, const float *b, size_t n, size_t stride_f, int comps, double tol,
                    const char *what, uint32_t C, double *max_err)
{
    for (size_t i = 0; i < n; i++)
        for (int c = 0; c < comps; c++) {
            double d = fabs((double)a[i * stride_f + c] - (double)b[i * stride_f + c]);
            if (d > *max_err) *max_err = d;
            if (!(d <= tol))
                fail_msg("%s C=%u vertex %zu comp %d: %.9g vs %.9g (tol %.3g)", what, C, i, c,
                         a[i * stride_f + c], b[i * stride_f + c], tol);
        }
}

/* The kernel of one SIMD level (behind marey_skin_lbs/dqs) against the scalar reference,
 * every influence count, weight format and stream, in two ranges (the first not a multiple
 * of 8 or 16). At MAREY_SIMD_SCALAR the dispatch itself is checked (the same kernel). */
static void level_matches_reference(marey_simd_level level)
{
    assert_int_equal(marey_set_simd_level(level), MAREY_OK);
    const char *kname = marey_simd_level_name(level);
    const uint32_t counts[] = {1, 2, 3, 4, 5, 8};
    const uint32_t NJ = 40, N = 203; /* odd: exercises the scalar tail */
    marey_mat4 mats[40];
    marey_dualquat dqs[40];
    for (uint32_t j = 0; j < NJ; j++) mats[j] = random_matrix(false);
    marey_mat4 rigid[40];
    for (uint32_t j = 0; j < NJ; j++) rigid[j] = random_matrix(true);
    marey_skin_dualquats_from_matrices(rigid, NJ, dqs, NULL);
    for (size_t ci = 0; ci < sizeof counts / sizeof counts[0]; ci++) {
        uint32_t C = counts[ci];
        mesh m = make_mesh(N, C, NJ);
        for (int fmt = 0; fmt < 3; fmt++) {
            for (int method = 0; method < 2; method++) {
                double ep = 0, en = 0, et = 0;
                float *rp = calloc(N, 12), *rn = calloc(N, 12), *rt = calloc(N, 16);
                float *sp = calloc(N, 12), *sn = calloc(N, 12), *st = calloc(N, 16);
                marey_skin_job j = mesh_job(&m, mats, dqs, NJ, rp, rn, rt);
                j.weight_format = (marey_weight_format)fmt;
                j.weights = fmt == 0 ? (const void *)m.weights : fmt == 1 ? (const void *)m.w16 : (const void *)m.w8;
                assert_int_equal(marey_skin_validate(&j, (marey_skinning_method)method, true, NULL), MAREY_OK);
                if (method == 0) mareyi_skin_lbs_scalar(&j, 0, N);
                else mareyi_skin_dqs_scalar(&j, 0, N);
                j.out_positions = sp;
                j.out_normals = sn;
                j.out_tangents = st;
                /* in two ranges, the first not a multiple of 8 */
                marey_skin_run(&j, (marey_skinning_method)method, 0, 77);
                marey_skin_run(&j, (marey_skinning_method)method, 77, N);
                char what[32];
                snprintf(what, sizeof what, "%s %s", kname, method == 0 ? "lbs" : "dqs");
                compare(rp, sp, N, 3, 3, tol_pos(C), what, C, &ep);
                compare(rn, sn, N, 3, 3, tol_nrm(C), what, C, &en);
                compare(rt, st, N, 4, 4, tol_nrm(C), what, C, &et);
                if (fmt == 0)
                    print_message("%s C=%u: max |simd - ref| position %.2e (tol %.2e), normal %.2e, tangent %.2e (tol %.2e)\n",
                                  what, C, ep, tol_pos(C), en, et, tol_nrm(C));
                free(rp);
                free(rn);
                free(rt);
                free(sp);
                free(sn);
                free(st);
            }
        }
        free_mesh(&m);
    }
}

/* Every level this CPU and build run. A scalar-only build (or CPU) checks the scalar
 * level alone; a build whose SIMD kernels the CPU cannot run says so as a skip. */
static void simd_matches_reference(void **state)
{
    (void)state;
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) level_matches_reference((marey_simd_level)l);
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
    if (top == MAREY_SIMD_SCALAR) print_message("scalar only (build or CPU): the scalar level alone\n");
    if (top < mareyi_simd_level_built())
        MAREY_SKIP("this CPU runs up to %s: the wider kernels built here are not tested", marey_simd_level_name(top));
}

/* Interleaved vertex buffers (stride 32: position, normal, 2 spare floats) give the same
 * results as separate packed arrays, and the spare floats are not touched. */
static void strided_interleaved(void **state)
{
    (void)state;
    const uint32_t N = 45, NJ = 6, C = 4;
    mesh m = make_mesh(N, C, NJ);
    marey_mat4 mats[6];
    for (uint32_t j = 0; j < NJ; j++) mats[j] = random_matrix(false);
    marey_dualquat dqs[6];
    marey_mat4 rig[6];
    for (uint32_t j = 0; j < NJ; j++) rig[j] = random_matrix(true);
    marey_skin_dualquats_from_matrices(rig, NJ, dqs, NULL);
    float *buf = malloc(32 * (size_t)N), *out = malloc(32 * (size_t)N);
    for (uint32_t v = 0; v < N; v++) {
        memcpy(buf + 8 * v, m.pos + 3 * v, 12);
        memcpy(buf + 8 * v + 3, m.nrm + 3 * v, 12);
        buf[8 * v + 6] = 42.0f;
        buf[8 * v + 7] = -7.0f;
        out[8 * v + 6] = 1.5f;
        out[8 * v + 7] = 2.5f;
    }
    for (int method = 0; method < 2; method++) {
        float *rp = malloc(12 * (size_t)N), *rn = malloc(12 * (size_t)N);
        marey_skin_job j = mesh_job(&m, mats, dqs, NJ, rp, rn, NULL);
        j.in_tangents = NULL;
        marey_skin_run(&j, (marey_skinning_method)method, 0, N);
        marey_skin_job k = j;
        k.in_positions = buf;
        k.in_normals = buf + 3;
        k.in_position_stride = k.in_normal_stride = 32;
        k.out_positions = out;
        k.out_normals = out + 3;
        k.out_position_stride = k.out_normal_stride = 32;
        marey_skin_run(&k, (marey_skinning_method)method, 0, N);
        for (uint32_t v = 0; v < N; v++) {
            for (int c = 0; c < 3; c++) {
                assert_true(out[8 * v + c] == rp[3 * v + c]);
                assert_true(out[8 * v + 3 + c] == rn[3 * v + c]);
            }
            assert_true(out[8 * v + 6] == 1.5f && out[8 * v + 7] == 2.5f);
        }
        /* in place: the interleaved buffer overwritten by its own skinned vertices */
        float *inplace = malloc(32 * (size_t)N);
        memcpy(inplace, buf, 32 * (size_t)N);
        k.in_positions = k.out_positions = inplace;
        k.in_normals = k.out_normals = inplace + 3;
        marey_skin_run(&k, (marey_skinning_method)method, 0, N);
        for (uint32_t v = 0; v < N; v++)
            for (int c = 0; c < 3; c++) assert_true(inplace[8 * v + c] == rp[3 * v + c]);
        free(inplace);
        free(rp);
        free(rn);
    }
    free(buf);
    free(out);
    free_mesh(&m);
}

static void threads_match_single(void **state)
{
    (void)state;
    const uint32_t N = 10007, NJ = 30, C = 4;
    mesh m = make_mesh(N, C, NJ);
    marey_mat4 mats[30];
    for (uint32_t j = 0; j < NJ; j++) mats[j] = random_matrix(true);
    marey_dualquat dqs[30];
    marey_skin_dualquats_from_matrices(mats, NJ, dqs, NULL);
    float *a = malloc(12 * (size_t)N), *b = malloc(12 * (size_t)N);
    marey_skin_pool *pool = NULL;
    assert_int_equal(marey_skin_pool_create(3, NULL, &pool, NULL), MAREY_OK);
    assert_int_equal(marey_skin_pool_thread_count(pool), 3);
    /* The thread count from the work (vertices × influences), min_work per thread. */
    const uint32_t mw = MAREY_SKIN_POOL_MIN_WORK;
    assert_int_equal(marey_skin_pool_threads_for(pool, N, C), (N * C) / mw >= 3 ? 3 : (N * C) / mw ? (N * C) / mw : 1);
    assert_int_equal(marey_skin_pool_threads_for(pool, 2 * mw - 1, 1), 1);
    assert_int_equal(marey_skin_pool_threads_for(pool, 2 * mw, 1), 2);
    assert_int_equal(marey_skin_pool_threads_for(pool, mw, 2), 2);
    assert_int_equal(marey_skin_pool_threads_for(pool, 100 * mw, 8), 3);
    assert_int_equal(marey_skin_pool_threads_for(pool, 0, 4), 1);
    assert_int_equal(marey_skin_pool_threads_for(NULL, 10, 4), 0);
    /* min_work 1: every thread on every run (then 0 gives the default back) */
    for (int forced = 0; forced < 2; forced++) {
        marey_skin_pool_set_min_work(pool, forced ? 1 : 0);
        assert_int_equal(marey_skin_pool_threads_for(pool, N, C), forced ? 3 : (N * C) / mw >= 3 ? 3 : (N * C) / mw ? (N * C) / mw : 1);
        for (int method = 0; method < 2; method++) {
            marey_skin_job j = mesh_job(&m, mats, dqs, NJ, a, NULL, NULL);
            marey_skin_run(&j, (marey_skinning_method)method, 0, N);
            j.out_positions = b;
            for (int rep = 0; rep < 3; rep++) {
                memset(b, 0, 12 * (size_t)N);
                marey_skin_pool_run(pool, &j, (marey_skinning_method)method, 0, N);
                assert_memory_equal(a, b, 12 * (size_t)N);
            }
            /* a sub-range on fewer threads than the pool has (from 16: the AVX2
             * kernel's partial blocks, left to the reference, stay where they were) */
            marey_skin_pool_set_min_work(pool, forced ? (N / 2) * C : 0);
            memset(b, 0, 12 * (size_t)N);
            marey_skin_pool_run(pool, &j, (marey_skinning_method)method, 16, N);
            assert_memory_equal(a + 48, b + 48, 12 * (size_t)(N - 16));
            assert_true(b[0] == 0.0f && b[47] == 0.0f);
            marey_skin_pool_set_min_work(pool, forced ? 1 : 0);
        }
    }
    marey_skin_pool_set_min_work(pool, 0);
    assert_int_equal(marey_skin_pool_threads_for(pool, 2 * mw, 1), 2);
    marey_skin_pool_destroy(pool);
    free(a);
    free(b);
    free_mesh(&m);
}

/* q and −q are the same motion: without the antipodality fix their blend would cancel. */
static void dqs_antipodal(void **state)
{
    (void)state;
    marey_mat4 M = marey_mat4_mul(marey_mat4_translation(marey_vec3_make(1, 2, 3)),
                                  marey_mat4_from_quat(marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 2.5f)));
    marey_dualquat dq[2];
    marey_skin_dualquats_from_matrices(&M, 1, dq, NULL);
    dq[1].real = marey_quat_negate(dq[0].real);
    dq[1].dual = marey_quat_negate(dq[0].dual);
    uint16_t jj[16];
    float ww[16], pos[24], op[24];
    for (int v = 0; v < 8; v++) {
        jj[2 * v] = (uint16_t)(v & 1);
        jj[2 * v + 1] = (uint16_t)(1 - (v & 1));
        ww[2 * v] = 0.5f + 0.05f * (float)v;
        ww[2 * v + 1] = 1.0f - ww[2 * v];
        pos[3 * v] = (float)v;
        pos[3 * v + 1] = 1;
        pos[3 * v + 2] = -1;
    }
    marey_skin_job j = {0};
    j.vertex_count = 8;
    j.influence_count = 2;
    j.joints = jj;
    j.weights = ww;
    j.joint_count = 2;
    j.dualquats = dq;
    j.in_positions = pos;
    j.out_positions = op;
    marey_skin_dqs(&j, 0, 8);
    for (int v = 0; v < 8; v++) {
        marey_vec3 e = marey_mat4_transform_point(M, marey_vec3_make(pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]));
        assert_near(op[3 * v], e.x, 1e-5);
        assert_near(op[3 * v + 1], e.y, 1e-5);
        assert_near(op[3 * v + 2], e.z, 1e-5);
    }
}

/* Two-phase DQS: a scaled joint is reproduced exactly (phase 1 carries the scale), and
 * the polar split reproduces M. */
static void dqs_two_phase_scale(void **state)
{
    (void)state;
    marey_mat4 M[2];
    for (int i = 0; i < 2; i++) M[i] = random_matrix(false);
    marey_dualquat dq[2];
    marey_mat3 U[2];
    assert_true(marey_skin_dualquats_from_matrices(M, 2, dq, U));
    for (int i = 0; i < 2; i++) {
        /* R U t == M */
        marey_mat4 R = marey_dualquat_to_mat4(dq[i]);
        marey_mat3 RU = marey_mat3_mul(marey_mat4_to_mat3(R), U[i]);
        marey_mat3 L = marey_mat4_to_mat3(M[i]);
        for (int e = 0; e < 9; e++) assert_near(RU.m[e], L.m[e], 1e-5);
        for (int e = 12; e < 15; e++) assert_near(R.m[e], M[i].m[e], 1e-5);
        /* U symmetric */
        assert_near(U[i].m[1], U[i].m[3], 1e-5);
        assert_near(U[i].m[2], U[i].m[6], 1e-5);
        assert_near(U[i].m[5], U[i].m[7], 1e-5);
    }
    float pos[3] = {0.3f, -0.7f, 1.1f}, nrm[3] = {0, 0.6f, 0.8f}, op[3], on[3];
    uint16_t jj = 1;
    float w = 1;
    marey_skin_job j = {0};
    j.vertex_count = 1;
    j.influence_count = 1;
    j.joints = &jj;
    j.weights = &w;
    j.joint_count = 2;
    j.matrices = M;
    j.dualquats = dq;
    j.stretch = U;
    j.in_positions = pos;
    j.in_normals = nrm;
    j.out_positions = op;
    j.out_normals = on;
    float lp[3], ln[3];
    marey_skin_lbs(&j, 0, 1);
    memcpy(lp, op, 12);
    memcpy(ln, on, 12);
    marey_skin_dqs(&j, 0, 1);
    for (int c = 0; c < 3; c++) {
        assert_near(op[c], lp[c], 1e-5);
        assert_near(on[c], ln[c], 1e-5);
    }
}

static void validation(void **state)
{
    (void)state;
    marey_error err = {0};
    assert_int_equal(marey_skin_validate(NULL, MAREY_SKINNING_LBS, false, &err), MAREY_ERROR_INVALID_ARGUMENT);
    float p[6] = {0}, o[6];
    uint16_t jj[2] = {0, 3};
    float w[2] = {1, 1};
    marey_mat4 M = marey_mat4_identity();
    marey_skin_job j = {0};
    j.vertex_count = 2;
    j.influence_count = 1;
    j.joints = jj;
    j.weights = w;
    j.joint_count = 1;
    j.matrices = &M;
    j.in_positions = p;
    j.out_positions = o;
    assert_int_equal(marey_skin_validate(&j, MAREY_SKINNING_LBS, false, &err), MAREY_OK);
    assert_int_equal(marey_skin_validate(&j, MAREY_SKINNING_LBS, true, &err), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(err.message, "vertex 1"));
    assert_int_equal(marey_skin_validate(&j, MAREY_SKINNING_DQS, false, &err), MAREY_ERROR_INVALID_ARGUMENT);
    j.influence_count = 0;
    assert_int_equal(marey_skin_validate(&j, MAREY_SKINNING_LBS, false, &err), MAREY_ERROR_INVALID_ARGUMENT);
    j.influence_count = 1;
    j.in_position_stride = 8;
    assert_int_equal(marey_skin_validate(&j, MAREY_SKINNING_LBS, false, &err), MAREY_ERROR_INVALID_ARGUMENT);
    j.in_position_stride = 0;
    j.out_positions = NULL;
    assert_int_equal(marey_skin_validate(&j, MAREY_SKINNING_LBS, false, &err), MAREY_ERROR_INVALID_ARGUMENT);
    marey_skinning_method mm;
    assert_true(marey_skinning_method_parse("dqs", &mm) && mm == MAREY_SKINNING_DQS);
    assert_false(marey_skinning_method_parse("xyz", &mm));
    assert_string_equal(marey_skinning_method_name(MAREY_SKINNING_LBS), "lbs");
    print_message("SIMD level in use: %s\n", marey_simd_level_name(marey_get_simd_level()));
}

/* The tests above under every SIMD level this CPU and build run (the level's API itself
 * is tested in tests/core/test_simd.c). */
static void every_kernel(void **state)
{
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        print_message("level %s\n", marey_simd_level_name((marey_simd_level)l));
        identity_palette(state);
        single_joint_rigid(state);
        normals_inverse_transpose(state);
        strided_interleaved(state);
        threads_match_single(state);
        dqs_antipodal(state);
        dqs_two_phase_scale(state);
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
}

/* The AVX-512 kernel skins a range's last partial block with the same 16-lane code, so a
 * mesh split anywhere gives the same bits as one call; so does the scalar reference (a
 * scalar-only build or CPU checks that). The AVX2 kernel leaves partial blocks to the
 * reference, so its bits do depend on the split. */
static void avx512_ranges_bitwise(void **state)
{
    (void)state;
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    if (top == MAREY_SIMD_AVX2) MAREY_SKIP("no AVX-512 on this CPU");
    assert_int_equal(marey_set_simd_level(top), MAREY_OK);
    print_message("level %s\n", marey_simd_level_name(top));
    const uint32_t N = 150, NJ = 12;
    marey_mat4 mats[12], rigid[12];
    marey_dualquat dqs[12];
    for (uint32_t j = 0; j < NJ; j++) {
        mats[j] = random_matrix(false);
        rigid[j] = random_matrix(true);
    }
    marey_skin_dualquats_from_matrices(rigid, NJ, dqs, NULL);
    const uint32_t counts[] = {1, 3, 4, 8};
    for (size_t ci = 0; ci < sizeof counts / sizeof counts[0]; ci++) {
        mesh m = make_mesh(N, counts[ci], NJ);
        for (int method = 0; method < 2; method++) {
            float *a = calloc(N, 12), *an = calloc(N, 12), *b = calloc(N, 12), *bn = calloc(N, 12);
            marey_skin_job j = mesh_job(&m, mats, dqs, NJ, a, an, NULL);
            void (*f)(const marey_skin_job *, uint32_t, uint32_t) = method == 0 ? marey_skin_lbs : marey_skin_dqs;
            f(&j, 0, N);
            j.out_positions = b;
            j.out_normals = bn;
            const uint32_t cuts[] = {0, 1, 5, 16, 17, 40, 63, 64, 100, 149, N};
            for (size_t c = 0; c + 1 < sizeof cuts / sizeof cuts[0]; c++) f(&j, cuts[c], cuts[c + 1]);
            assert_memory_equal(a, b, 12 * (size_t)N);
            assert_memory_equal(an, bn, 12 * (size_t)N);
            free(a);
            free(an);
            free(b);
            free(bn);
        }
        free_mesh(&m);
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
}

/* DQS against the reference for palettes on each side of the AVX-512 sign table's lookup
 * limits (≤ 32 and ≤ 64 joints: permutes; more: gathers), with the influence counts that
 * take the permuted (2, 4, 8) and gathered (3) dominant-influence search; at every level
 * this CPU and build run. */
static void avx512_dqs_palette_sizes(void **state)
{
    (void)state;
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    const uint32_t N = 203, sizes[] = {12, 33, 64, 100};
    marey_mat4 rigid[100];
    marey_dualquat dqs[100];
    for (uint32_t j = 0; j < 100; j++) rigid[j] = random_matrix(true);
    marey_skin_dualquats_from_matrices(rigid, 100, dqs, NULL);
    const uint32_t counts[] = {2, 3, 4, 8};
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        for (size_t si = 0; si < sizeof sizes / sizeof sizes[0]; si++) {
            for (size_t ci = 0; ci < sizeof counts / sizeof counts[0]; ci++) {
                const uint32_t NJ = sizes[si], C = counts[ci];
                mesh m = make_mesh(N, C, NJ);
                float *rp = calloc(N, 12), *rn = calloc(N, 12), *sp = calloc(N, 12), *sn = calloc(N, 12);
                marey_skin_job j = mesh_job(&m, rigid, dqs, NJ, rp, rn, NULL);
                mareyi_skin_dqs_scalar(&j, 0, N);
                j.out_positions = sp;
                j.out_normals = sn;
                marey_skin_dqs(&j, 0, N);
                double ep = 0, en = 0;
                char what[48];
                snprintf(what, sizeof what, "%s dqs, %u joints", marey_simd_level_name((marey_simd_level)l), NJ);
                compare(rp, sp, N, 3, 3, tol_pos(C), what, C, &ep);
                compare(rn, sn, N, 3, 3, tol_nrm(C), what, C, &en);
                free(rp);
                free(rn);
                free(sp);
                free(sn);
                free_mesh(&m);
            }
        }
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
    if (top < mareyi_simd_level_built()) MAREY_SKIP("no AVX-512 on this CPU: its sign table is not tested");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(identity_palette),
        cmocka_unit_test(single_joint_rigid),
        cmocka_unit_test(normals_inverse_transpose),
        cmocka_unit_test(simd_matches_reference),
        cmocka_unit_test(strided_interleaved),
        cmocka_unit_test(threads_match_single),
        cmocka_unit_test(dqs_antipodal),
        cmocka_unit_test(dqs_two_phase_scale),
        cmocka_unit_test(validation),
        cmocka_unit_test(every_kernel),
        cmocka_unit_test(avx512_ranges_bitwise),
        cmocka_unit_test(avx512_dqs_palette_sizes),
    };
    return marey_test_run(tests, NULL, NULL);
}
