/* Blend shapes: dense and sparse targets, ranges, renormalisation, validation, and the
 * asset's morph weight buffer. */
#include "test_common.h"

#include "marey/morph.h"

#include <stdlib.h>
#include <string.h>

#define N 50

static float base_p[N * 3], base_n[N * 3], base_t[N * 4];
static float d_p[2][N * 3], d_n[2][N * 3];
static marey_morph_target dense[2];

static int setup(void **state)
{
    (void)state;
    for (int v = 0; v < N; v++) {
        for (int c = 0; c < 3; c++) base_p[3 * v + c] = (float)(v * 3 + c) * 0.1f;
        base_n[3 * v] = 0;
        base_n[3 * v + 1] = 0;
        base_n[3 * v + 2] = 1;
        base_t[4 * v] = 1;
        base_t[4 * v + 1] = base_t[4 * v + 2] = 0;
        base_t[4 * v + 3] = -1;
        for (int k = 0; k < 2; k++)
            for (int c = 0; c < 3; c++) {
                /* target 0 moves every 5th vertex, target 1 vertices 10..19 */
                bool moves = k == 0 ? v % 5 == 0 : (v >= 10 && v < 20);
                d_p[k][3 * v + c] = moves ? (float)(k + 1) * (float)(c + 1) : 0.0f;
                d_n[k][3 * v + c] = moves && c == 0 ? 1.0f : 0.0f;
            }
    }
    for (int k = 0; k < 2; k++) {
        memset(&dense[k], 0, sizeof dense[k]);
        dense[k].positions = d_p[k];
        dense[k].normals = d_n[k];
    }
    return 0;
}

static void dense_apply(void **state)
{
    (void)state;
    float w[2] = {0.5f, -2.0f};
    float op[N * 3], on[N * 3], ot[N * 4];
    marey_morph_job j = {0};
    j.vertex_count = N;
    j.base_positions = base_p;
    j.base_normals = base_n;
    j.base_tangents = base_t;
    j.target_count = 2;
    j.dense = dense;
    j.weights = w;
    j.out_positions = op;
    j.out_normals = on;
    j.out_tangents = ot;
    assert_int_equal(marey_morph_validate(&j, NULL), MAREY_OK);
    marey_morph_apply(&j, 0, N);
    for (int v = 0; v < N; v++) {
        for (int c = 0; c < 3; c++)
            assert_near(op[3 * v + c], base_p[3 * v + c] + 0.5f * d_p[0][3 * v + c] - 2.0f * d_p[1][3 * v + c], 1e-5);
        /* the morphed normal, renormalised */
        float n[3];
        for (int c = 0; c < 3; c++) n[c] = base_n[3 * v + c] + 0.5f * d_n[0][3 * v + c] - 2.0f * d_n[1][3 * v + c];
        float l = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int c = 0; c < 3; c++) assert_near(on[3 * v + c], n[c] / l, 1e-6);
        assert_true(ot[4 * v + 3] == -1.0f);
    }
    /* in place, in two ranges, gives the same */
    float ip[N * 3];
    memcpy(ip, base_p, sizeof ip);
    j.base_positions = ip;
    j.out_positions = ip;
    j.out_normals = j.out_tangents = NULL;
    marey_morph_apply(&j, 0, 17);
    marey_morph_apply(&j, 17, N);
    assert_memory_equal(ip, op, sizeof ip);
}

static void sparse_equals_dense(void **state)
{
    (void)state;
    marey_morph_sparse_target sp[2];
    uint32_t *idx[2];
    float *sp_p[2], *sp_n[2];
    for (int k = 0; k < 2; k++) {
        uint32_t n = marey_morph_sparse_count(&dense[k], N, 1e-6f);
        assert_int_equal(n, k == 0 ? 10 : 10);
        idx[k] = malloc(n * 4);
        sp_p[k] = malloc(n * 12);
        sp_n[k] = malloc(n * 12);
        float dropped = -1;
        marey_morph_sparse_fill(&dense[k], N, 1e-6f, idx[k], sp_p[k], sp_n[k], NULL, &sp[k], &dropped);
        assert_int_equal(sp[k].count, n);
        assert_null(sp[k].tangents);
        assert_true(dropped == 0.0f);
    }
    float w[2] = {0.25f, 1.5f};
    float a[N * 3], b[N * 3], an[N * 3], bn[N * 3];
    marey_morph_job j = {0};
    j.vertex_count = N;
    j.base_positions = base_p;
    j.base_normals = base_n;
    j.target_count = 2;
    j.dense = dense;
    j.weights = w;
    j.out_positions = a;
    j.out_normals = an;
    marey_morph_apply(&j, 0, N);
    j.dense = NULL;
    j.sparse = sp;
    j.out_positions = b;
    j.out_normals = bn;
    assert_int_equal(marey_morph_validate(&j, NULL), MAREY_OK);
    marey_morph_apply(&j, 0, 13); /* a range boundary inside target 1's run */
    marey_morph_apply(&j, 13, N);
    assert_memory_equal(a, b, sizeof a);
    assert_memory_equal(an, bn, sizeof an);
    /* a threshold above the smallest delta drops vertices and reports what was lost */
    float dropped;
    uint32_t n = marey_morph_sparse_count(&dense[1], N, 2.5f);
    assert_int_equal(n, 10); /* the z delta of target 1 is 2 * 3 = 6 */
    n = marey_morph_sparse_count(&dense[0], N, 3.5f);
    assert_int_equal(n, 0);
    marey_morph_sparse_fill(&dense[0], N, 3.5f, idx[0], sp_p[0], sp_n[0], NULL, &sp[0], &dropped);
    assert_near(dropped, 3.0f, 0);
    for (int k = 0; k < 2; k++) {
        free(idx[k]);
        free(sp_p[k]);
        free(sp_n[k]);
    }
}

static void validation(void **state)
{
    (void)state;
    marey_error err = {0};
    assert_int_equal(marey_morph_validate(NULL, &err), MAREY_ERROR_INVALID_ARGUMENT);
    uint32_t bad[2] = {3, 3};
    float dp[6] = {0};
    marey_morph_sparse_target sp = {2, bad, dp, NULL, NULL};
    float out[N * 3];
    marey_morph_job j = {0};
    j.vertex_count = N;
    j.base_positions = base_p;
    j.target_count = 1;
    j.sparse = &sp;
    j.out_positions = out;
    assert_int_equal(marey_morph_validate(&j, &err), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(err.message, "ascending"));
    bad[1] = N;
    assert_int_equal(marey_morph_validate(&j, &err), MAREY_ERROR_INVALID_DATA);
    j.dense = dense; /* both kinds */
    assert_int_equal(marey_morph_validate(&j, &err), MAREY_ERROR_INVALID_ARGUMENT);
    j.dense = NULL;
    j.sparse = NULL;
    assert_int_equal(marey_morph_validate(&j, &err), MAREY_ERROR_INVALID_ARGUMENT);
    j.target_count = 0;
    j.base_positions = NULL;
    assert_int_equal(marey_morph_validate(&j, &err), MAREY_ERROR_INVALID_ARGUMENT);
}

/* Node weights override mesh weights; the buffer is what clip sampling writes into. */
static void asset_weights(void **state)
{
    (void)state;
    marey_asset *a = marey_asset_create(NULL);
    assert_non_null(a);
    a->mesh_count = 1;
    a->meshes = marey_arena_alloc(&a->arena, sizeof(marey_mesh));
    a->meshes[0].primitive_count = 1;
    a->meshes[0].primitives = marey_arena_alloc(&a->arena, sizeof(marey_primitive));
    a->meshes[0].primitives[0].target_count = 2;
    a->meshes[0].weight_count = 2;
    a->meshes[0].weights = marey_arena_alloc(&a->arena, 8);
    a->meshes[0].weights[0] = 0.25f;
    a->meshes[0].weights[1] = 0.75f;
    a->node_count = 3;
    a->nodes = marey_arena_alloc(&a->arena, 3 * sizeof(marey_node));
    for (int i = 0; i < 3; i++) {
        a->nodes[i].parent = -1;
        a->nodes[i].mesh = i == 1 ? -1 : 0;
        a->nodes[i].skin = -1;
    }
    a->nodes[2].weight_count = 2;
    a->nodes[2].weights = marey_arena_alloc(&a->arena, 8);
    a->nodes[2].weights[0] = 1.0f;
    marey_transform rest[3] = {marey_transform_identity(), marey_transform_identity(), marey_transform_identity()};
    assert_int_equal(marey_asset_build_skeleton(a, rest, NULL), MAREY_OK);
    uint32_t offsets[3];
    uint32_t n = marey_morph_weights_init(a, NULL, NULL, NULL);
    assert_int_equal(n, 4);
    float w[4];
    marey_morph_weights mw;
    assert_int_equal(marey_morph_weights_init(a, offsets, w, &mw), 4);
    assert_int_equal(offsets[a->nodes[1].joint], MAREY_NO_MORPH);
    uint32_t cnt;
    const float *w0 = marey_morph_weights_of_node(a, &mw, 0, &cnt);
    assert_int_equal(cnt, 2);
    assert_true(w0[0] == 0.25f && w0[1] == 0.75f);
    const float *w2 = marey_morph_weights_of_node(a, &mw, 2, &cnt);
    assert_true(w2[0] == 1.0f && w2[1] == 0.0f);
    assert_null(marey_morph_weights_of_node(a, &mw, 1, &cnt));
    marey_asset_free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(dense_apply),
        cmocka_unit_test(sparse_equals_dense),
        cmocka_unit_test(validation),
        cmocka_unit_test(asset_weights),
    };
    return marey_test_run(tests, setup, NULL);
}
