/* Blocks whose vertices share their joints (the SIMD kernels' broadcast blend, skin.h
 * "vertex order") and the tools that order a mesh for them: the broadcast blend against
 * the reference and, bit for bit, against the per-vertex blend of the same vertices;
 * mirrors, non-uniform scales, antipodal dual quaternions and equal weights; the order,
 * its inverse and its application. */
#include "test_common.h"

#define SKIN_MESH_SEED 424242ULL
#include "skin_mesh.h"

#include "marey/skin.h"

#include <float.h>
#include <stdlib.h>
#include <string.h>

#define NJ 24

static marey_mat4 mats[NJ], rigid[NJ];
static marey_dualquat dqs[NJ], dqs_near[NJ];
static const marey_dualquat *dq_palette = dqs; /* the DQS palette job_of gives */

/* Non-uniform scales, every fifth joint a mirror (LBS); rigid joints for DQS, every other
 * dual quaternion negated (the same motion), so that blends cross hemispheres and the
 * antipodality flips are exercised. */
static void make_palettes(void)
{
    for (int j = 0; j < NJ; j++) {
        marey_quat q = marey_quat_normalize(marey_quat_make(srand1(), srand1(), srand1(), srand1()));
        marey_vec3 s = marey_vec3_make(0.5f + 1.5f * frand(), 0.5f + 1.5f * frand(), 0.5f + 1.5f * frand());
        if (j % 5 == 0) s.x = -s.x;
        marey_vec3 t = marey_vec3_make(3 * srand1(), 3 * srand1(), 3 * srand1());
        mats[j] = marey_transform_to_mat4((marey_transform){t, q, s});
        rigid[j] = marey_transform_to_mat4((marey_transform){t, q, marey_vec3_make(1, 1, 1)});
    }
    marey_skin_dualquats_from_matrices(rigid, NJ, dqs, NULL);
    /* rotations within 0.2 rad of the identity: every pair in one hemisphere, so no weight
     * ever flips (the kernels then skip the dominant influence's search) */
    marey_mat4 near[NJ];
    for (int j = 0; j < NJ; j++) {
        marey_quat q = marey_quat_normalize(marey_quat_make(0.1f * srand1(), 0.1f * srand1(), 0.1f * srand1(), 1.0f));
        near[j] = marey_transform_to_mat4(
            (marey_transform){marey_vec3_make(3 * srand1(), 3 * srand1(), 3 * srand1()), q, marey_vec3_make(1, 1, 1)});
    }
    marey_skin_dualquats_from_matrices(near, NJ, dqs_near, NULL);
    for (int j = 0; j < NJ; j++)
        for (int k = 0; k < NJ; k++) {
            const marey_quat a = dqs_near[j].real, b = dqs_near[k].real;
            assert_true(a.x * b.x + a.y * b.y + a.z * b.z + a.w * b.w > 0.5f);
        }
    for (int j = 1; j < NJ; j += 2) {
        float *f = &dqs[j].real.x;
        for (int e = 0; e < 8; e++) f[e] = -f[e];
    }
}

/* Runs of `run` vertices share one tuple of C distinct joints; every seventh vertex has C
 * equal weights (DQS's dominant influence is then the first slot, by the tie rule). */
static mesh runs_mesh(uint32_t n, uint32_t C, uint32_t run)
{
    mesh m = make_mesh(n, C, NJ);
    uint16_t tuple[8] = {0};
    for (uint32_t v = 0; v < n; v++) {
        if (v % run == 0)
            for (uint32_t k = 0; k < C; k++) {
                uint16_t j;
                bool again;
                do {
                    j = (uint16_t)((uint32_t)(frand() * NJ) % NJ);
                    again = false;
                    for (uint32_t i = 0; i < k; i++) again |= tuple[i] == j;
                } while (again);
                tuple[k] = j;
            }
        memcpy(m.joints + (size_t)v * C, tuple, C * sizeof *tuple);
        if (v % 7 == 0)
            for (uint32_t k = 0; k < C; k++) m.weights[(size_t)v * C + k] = 1.0f / (float)C;
    }
    assert_int_equal(marey_skin_weights_quantize(m.weights, n, C, 8, m.w8, NULL), MAREY_OK);
    assert_int_equal(marey_skin_weights_quantize(m.weights, n, C, 16, m.w16, NULL), MAREY_OK);
    return m;
}

/* mesh_job with the weights in format fmt (0 float, 1 unorm16, 2 unorm8) and this file's
 * palettes. */
static marey_skin_job job_of(const mesh *m, int fmt, float *op, float *on, float *ot)
{
    marey_skin_job j = mesh_job(m, mats, dq_palette, NJ, op, on, ot);
    j.weight_format = (marey_weight_format)fmt;
    j.weights = fmt == 0 ? (const void *)m->weights : fmt == 1 ? (const void *)m->w16 : (const void *)m->w8;
    return j;
}

/* The bounds of tests/deform/test_skin.c: positions (C+4)·8ε (|terms| ≤ 16 here),
 * normals and tangents (C+2)·32ε. */
static double tol_pos(uint32_t C) { return (C + 4) * 8.0 * FLT_EPSILON; }
static double tol_nrm(uint32_t C) { return (C + 2) * 32.0 * FLT_EPSILON; }

static double max_diff(const float *a, const float *b, size_t n)
{
    double m = 0;
    for (size_t i = 0; i < n; i++) {
        double d = fabs((double)a[i] - (double)b[i]);
        if (!(d <= m)) m = d; /* NaN propagates */
    }
    return m;
}

static const uint32_t counts[] = {1, 2, 4, 8};

/* Every level against the scalar reference on meshes whose blocks mostly share their
 * joints (runs of 40: blocks of 8 and 16 straddle the runs' ends too). */
static void shared_blocks_match_reference(void **state)
{
    (void)state;
    make_palettes();
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    const uint32_t N = 320;
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        const uint32_t W = marey_skin_block_vertices();
        for (size_t ci = 0; ci < sizeof counts / sizeof counts[0]; ci++) {
            const uint32_t C = counts[ci];
            mesh m = runs_mesh(N, C, 40);
            /* runs of 40 hold at least one whole block of 8 or 16 each */
            assert_true(marey_skin_shared_joint_blocks(m.joints, N, C, W) >= N / 40);
            for (int fmt = 0; fmt < 3; fmt++)
                for (int variant = 0; variant < 3; variant++) { /* LBS, DQS, DQS without flips */
                    const int method = variant ? 1 : 0;
                    dq_palette = variant == 2 ? dqs_near : dqs;
                    float *rp = calloc(N, 12), *rn = calloc(N, 12), *rt = calloc(N, 16);
                    float *sp = calloc(N, 12), *sn = calloc(N, 12), *st = calloc(N, 16);
                    marey_skin_job j = job_of(&m, fmt, rp, rn, rt);
                    if (method == 0) marey_skin_lbs_reference(&j, 0, N);
                    else marey_skin_dqs_reference(&j, 0, N);
                    j.out_positions = sp;
                    j.out_normals = sn;
                    j.out_tangents = st;
                    marey_skin_run(&j, (marey_skinning_method)method, 0, N);
                    double ep = max_diff(rp, sp, 3 * (size_t)N), en = max_diff(rn, sn, 3 * (size_t)N);
                    double et = max_diff(rt, st, 4 * (size_t)N);
                    const char *what = variant == 2 ? "dqs (one hemisphere)" : method ? "dqs" : "lbs";
                    if (!(ep <= tol_pos(C) && en <= tol_nrm(C) && et <= tol_nrm(C)))
                        fail_msg("%s %s C=%u format %d: position %.3g (tol %.3g), normal %.3g, tangent %.3g (tol %.3g)",
                                 marey_simd_level_name((marey_simd_level)l), what, C, fmt, ep, tol_pos(C), en, et,
                                 tol_nrm(C));
                    free(rp), free(rn), free(rt), free(sp), free(sn), free(st);
                }
            dq_palette = dqs;
            free_mesh(&m);
        }
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
}

/* The broadcast blend gives the per-vertex blend's bits: mesh B is mesh A with the last
 * vertex of every block given other joints, so every block of B takes the per-vertex path
 * and every block of A the broadcast one; the other W − 1 vertices of each block must come
 * out identical, at every SIMD level this CPU and build run. */
static void shared_blocks_bitwise(void **state)
{
    (void)state;
    make_palettes();
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    const uint32_t N = 256;
    /* A scalar-only build or CPU checks the same on the reference (blocks of 16 then
     * stand for nothing but the mesh's layout: each vertex is its own). */
    for (int l = top == MAREY_SIMD_SCALAR ? MAREY_SIMD_SCALAR : MAREY_SIMD_AVX2; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        const uint32_t W = l == MAREY_SIMD_SCALAR ? 16 : marey_skin_block_vertices();
        for (size_t ci = 0; ci < sizeof counts / sizeof counts[0]; ci++) {
            const uint32_t C = counts[ci];
            mesh a = runs_mesh(N, C, 64);
            mesh b = runs_mesh(N, C, 64);
            memcpy(b.pos, a.pos, 12 * (size_t)N);
            memcpy(b.nrm, a.nrm, 12 * (size_t)N);
            memcpy(b.tan, a.tan, 16 * (size_t)N);
            memcpy(b.joints, a.joints, 2 * (size_t)N * C);
            memcpy(b.weights, a.weights, 4 * (size_t)N * C);
            memcpy(b.w8, a.w8, (size_t)N * C);
            memcpy(b.w16, a.w16, 2 * (size_t)N * C);
            for (uint32_t v = W - 1; v < N; v += W)
                b.joints[(size_t)v * C] = (uint16_t)((b.joints[(size_t)v * C] + 1) % NJ);
            assert_int_equal(marey_skin_shared_joint_blocks(a.joints, N, C, W), N / W);
            assert_int_equal(marey_skin_shared_joint_blocks(b.joints, N, C, W), 0);
            for (int fmt = 0; fmt < 3; fmt++)
                for (int variant = 0; variant < 4; variant++) { /* LBS, LBS rigid normals, DQS, DQS without flips */
                    dq_palette = variant == 3 ? dqs_near : dqs;
                    float *out[2][3];
                    for (int s = 0; s < 2; s++) {
                        out[s][0] = calloc(N, 12), out[s][1] = calloc(N, 12), out[s][2] = calloc(N, 16);
                        marey_skin_job j = job_of(s ? &b : &a, fmt, out[s][0], out[s][1], out[s][2]);
                        if (variant == 1) {
                            j.matrices = rigid;
                            j.normals = MAREY_SKIN_NORMALS_RIGID;
                            assert_int_equal(marey_skin_lbs_normal_path(&j), MAREY_SKIN_NORMALS_RIGID);
                        }
                        marey_skin_run(&j, variant >= 2 ? MAREY_SKINNING_DQS : MAREY_SKINNING_LBS, 0, N);
                    }
                    for (uint32_t v = 0; v < N; v++) {
                        if (v % W == W - 1) continue;
                        if (memcmp(out[0][0] + 3 * v, out[1][0] + 3 * v, 12) ||
                            memcmp(out[0][1] + 3 * v, out[1][1] + 3 * v, 12) ||
                            memcmp(out[0][2] + 4 * v, out[1][2] + 4 * v, 16))
                            fail_msg("%s variant %d C=%u format %d vertex %u: the broadcast blend differs from the "
                                     "per-vertex blend (%.9g vs %.9g)",
                                     marey_simd_level_name((marey_simd_level)l), variant, C, fmt, v,
                                     out[0][0][3 * v], out[1][0][3 * v]);
                    }
                    for (int s = 0; s < 2; s++)
                        for (int k = 0; k < 3; k++) free(out[s][k]);
                }
            dq_palette = dqs;
            free_mesh(&a);
            free_mesh(&b);
        }
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
}

/* Lexicographic comparison of two vertices' joint tuples. */
static int tuple_cmp(const uint16_t *j, uint32_t C, uint32_t a, uint32_t b)
{
    for (uint32_t k = 0; k < C; k++)
        if (j[(size_t)a * C + k] != j[(size_t)b * C + k]) return j[(size_t)a * C + k] < j[(size_t)b * C + k] ? -1 : 1;
    return 0;
}

/* A random mesh on few joints: influences sorted by joint, then ordered. The order is a
 * stable grouping by tuple; skinning the reordered mesh gives, at every level, the bits of
 * the original mesh's vertices in the new order (N a multiple of 16: no partial block, so
 * each vertex's arithmetic is its lane's at every level); and the order makes more blocks
 * share their joints. */
static void order_by_joints(void **state)
{
    (void)state;
    make_palettes();
    const uint32_t N = 4096, C = 4;
    mesh m = make_mesh(N, C, 6);
    /* a vertex's joints may repeat (make_mesh draws them independently): pairs are kept */
    float sums_before[6] = {0}, sums_after[6] = {0};
    for (size_t i = 0; i < (size_t)N * C; i++) sums_before[m.joints[i]] += m.weights[i];
    assert_int_equal(marey_skin_influences_sort_by_joint(m.joints, m.weights, N, C), MAREY_OK);
    for (uint32_t v = 0; v < N; v++)
        for (uint32_t k = 1; k < C; k++) assert_true(m.joints[v * C + k - 1] <= m.joints[v * C + k]);
    for (size_t i = 0; i < (size_t)N * C; i++) sums_after[m.joints[i]] += m.weights[i];
    for (int j = 0; j < 6; j++) assert_true(fabsf(sums_before[j] - sums_after[j]) <= 1e-3f);
    assert_int_equal(marey_skin_weights_quantize(m.weights, N, C, 8, m.w8, NULL), MAREY_OK);

    uint32_t *order = malloc(4 * (size_t)N), *inverse = malloc(4 * (size_t)N);
    marey_error err = {0};
    assert_int_equal(marey_skin_order_by_joints(m.joints, N, C, NULL, order, &err), MAREY_OK);
    assert_int_equal(marey_skin_order_invert(order, N, inverse), MAREY_OK); /* a permutation */
    for (uint32_t i = 1; i < N; i++) {
        int c = tuple_cmp(m.joints, C, order[i - 1], order[i]);
        assert_true(c < 0 || (c == 0 && order[i - 1] < order[i])); /* grouped, and stable */
    }
    for (uint32_t i = 0; i < N; i++) assert_int_equal(order[inverse[i]], i);

    mesh o = make_mesh(N, C, 6);
    assert_int_equal(marey_skin_order_apply(order, N, m.pos, 0, 12, o.pos, 0), MAREY_OK);
    assert_int_equal(marey_skin_order_apply(order, N, m.nrm, 0, 12, o.nrm, 0), MAREY_OK);
    assert_int_equal(marey_skin_order_apply(order, N, m.tan, 0, 16, o.tan, 0), MAREY_OK);
    assert_int_equal(marey_skin_order_apply(order, N, m.joints, 0, 2 * C, o.joints, 0), MAREY_OK);
    assert_int_equal(marey_skin_order_apply(order, N, m.weights, 0, 4 * C, o.weights, 0), MAREY_OK);
    assert_int_equal(marey_skin_order_apply(order, N, m.w8, 0, C, o.w8, 0), MAREY_OK);
    assert_int_equal(marey_skin_order_apply(order, N, m.w16, 0, 2 * C, o.w16, 0), MAREY_OK);
    assert_true(marey_skin_shared_joint_blocks(o.joints, N, C, 16) > 8 * marey_skin_shared_joint_blocks(m.joints, N, C, 16) + 100);

    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        for (int method = 0; method < 2; method++) {
            float *ap = calloc(N, 12), *an = calloc(N, 12), *bp = calloc(N, 12), *bn = calloc(N, 12);
            marey_skin_job ja = job_of(&m, 2, ap, an, NULL), jb = job_of(&o, 2, bp, bn, NULL);
            marey_skin_run(&ja, (marey_skinning_method)method, 0, N);
            marey_skin_run(&jb, (marey_skinning_method)method, 0, N);
            for (uint32_t i = 0; i < N; i++)
                if (memcmp(bp + 3 * i, ap + 3 * (size_t)order[i], 12) || memcmp(bn + 3 * i, an + 3 * (size_t)order[i], 12))
                    fail_msg("%s %s: ordered vertex %u (was %u) skins differently", marey_simd_level_name((marey_simd_level)l),
                             method ? "dqs" : "lbs", i, order[i]);
            free(ap), free(an), free(bp), free(bn);
        }
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
    free(order);
    free(inverse);
    free_mesh(&m);
    free_mesh(&o);
}

/* Strides: an interleaved stream is gathered element by element; bytes between elements
 * are not written. */
static void order_apply_strides(void **state)
{
    (void)state;
    const uint32_t order[4] = {2, 0, 3, 1};
    float src[4][4], dst[4][5];
    for (int i = 0; i < 4; i++)
        for (int c = 0; c < 4; c++) src[i][c] = (float)(10 * i + c);
    memset(dst, 0xAB, sizeof dst);
    assert_int_equal(marey_skin_order_apply(order, 4, src, 16, 12, dst, 20), MAREY_OK);
    for (int i = 0; i < 4; i++) {
        for (int c = 0; c < 3; c++) assert_true(dst[i][c] == src[order[i]][c]);
        uint32_t spare[2];
        memcpy(spare, &dst[i][3], 8);
        assert_int_equal(spare[0], 0xABABABABu);
        assert_int_equal(spare[1], 0xABABABABu);
    }
}

static void order_errors(void **state)
{
    (void)state;
    uint16_t joints[8] = {3, 1, 2, 0, 3, 1, 2, 0};
    uint32_t order[2], inverse[2];
    marey_error err = {0};
    assert_int_equal(marey_skin_order_by_joints(NULL, 2, 4, NULL, order, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "NULL"));
    assert_int_equal(marey_skin_order_by_joints(joints, 2, 0, NULL, order, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_skin_order_by_joints(joints, 2, 33, NULL, order, &err), MAREY_ERROR_LIMIT);
    assert_non_null(strstr(err.message, "33 influences"));
    /* zero and one vertex: nothing to sort, no scratch */
    assert_int_equal(marey_skin_order_by_joints(joints, 0, 4, NULL, order, NULL), MAREY_OK);
    assert_int_equal(marey_skin_order_by_joints(joints, 1, 4, NULL, order, NULL), MAREY_OK);
    assert_int_equal(order[0], 0);
    /* equal tuples keep their order */
    assert_int_equal(marey_skin_order_by_joints(joints, 2, 4, NULL, order, NULL), MAREY_OK);
    assert_int_equal(order[0], 0);
    assert_int_equal(order[1], 1);
    const uint32_t dup[2] = {1, 1}, big[2] = {0, 2};
    assert_int_equal(marey_skin_order_invert(dup, 2, inverse), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_skin_order_invert(big, 2, inverse), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_skin_order_invert(order, 2, (uint32_t *)order), MAREY_ERROR_INVALID_ARGUMENT);
    float src[2] = {1, 2}, dst[2];
    assert_int_equal(marey_skin_order_apply(big, 2, src, 0, 4, dst, 0), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_skin_order_apply(order, 2, src, 0, 4, src, 0), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_skin_order_apply(order, 2, src, 2, 4, dst, 0), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_skin_influences_sort_by_joint(joints, NULL, 2, 4), MAREY_ERROR_INVALID_ARGUMENT);
    float w[8] = {0};
    assert_int_equal(marey_skin_influences_sort_by_joint(joints, w, 2, 33), MAREY_ERROR_LIMIT);
    assert_int_equal(marey_skin_shared_joint_blocks(NULL, 2, 4, 16), 0);
    assert_int_equal(marey_skin_shared_joint_blocks(joints, 2, 4, 2), 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(shared_blocks_match_reference),
        cmocka_unit_test(shared_blocks_bitwise),
        cmocka_unit_test(order_by_joints),
        cmocka_unit_test(order_apply_strides),
        cmocka_unit_test(order_errors),
    };
    return marey_test_run(tests, NULL, NULL);
}
