/* Two bars, one skinned by LBS above one skinned by DQS: the candy wrapper.
 *
 * Each bar is a closed cylinder along +x bound to two bones: the first from the fixed end
 * to the middle, the second from the middle to the tip. Weights blend from the first
 * bone to the second over the middle half (a smoothstep in the length fraction u), so the
 * middle ring has 0.5 / 0.5. The second bone twists about the bar's axis to 180° and
 * back. At 180°, LBS averages the identity and a half turn, (I + R_π)/2, which maps the
 * middle ring onto the axis: the section collapses to a point (Kavan et al. 2008, fig. 1).
 * DQS blends the two unit dual quaternions instead, giving the 90° rotation there: the
 * section turns but keeps its area. */
#include "demo_internal.h"

#include "marey/skin.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define RINGS 41     /* along the bar: ring 20 is the middle, u = 0.5 */
#define SEGMENTS 32  /* around */
#define STRIPES 8
#define RADIUS 0.16f
#define LENGTH 2.0f

static float smoothstep(float a, float b, float x)
{
    float u = marey_clampf((x - a) / (b - a), 0, 1);
    return u * u * (3 - 2 * u);
}

marey_result mareyi_bars_create(mareyi_bars *b, marey_arena *arena, marey_vec3 centre,
                                marey_error *error)
{
    memset(b, 0, sizeof *b);
    b->rings = RINGS;
    b->ring_vertices = SEGMENTS;
    b->axis = marey_vec3_make(1, 0, 0);
    b->lift = 0.62f;
    b->root = marey_vec3_add(centre, marey_vec3_make(-0.5f * LENGTH, 0.55f + b->lift, 0));
    b->joint = marey_vec3_add(b->root, marey_vec3_make(0.5f * LENGTH, 0, 0));
    b->tip = marey_vec3_add(b->root, marey_vec3_make(LENGTH, 0, 0));
    /* side rings, then two caps (centre + ring each) */
    uint32_t side = RINGS * SEGMENTS, cap = 1 + SEGMENTS;
    uint32_t n = side + 2 * cap;
    uint32_t tris = (RINGS - 1) * SEGMENTS * 2 + 2 * SEGMENTS;
    b->vertex_count = n;
    b->index_count = 3 * tris;
    b->rest_pos = marey_arena_array(arena, n, 12);
    b->rest_nrm = marey_arena_array(arena, n, 12);
    b->lbs_pos = marey_arena_array(arena, n, 12);
    b->lbs_nrm = marey_arena_array(arena, n, 12);
    b->dqs_pos = marey_arena_array(arena, n, 12);
    b->dqs_nrm = marey_arena_array(arena, n, 12);
    b->col_lbs = marey_arena_array(arena, n, 16);
    b->col_dqs = marey_arena_array(arena, n, 16);
    b->idx = marey_arena_array(arena, b->index_count, 4);
    b->joints = marey_arena_array(arena, (size_t)n * 2, 2);
    b->weights = marey_arena_array(arena, (size_t)n * 2, 4);
    if (!b->rest_pos || !b->rest_nrm || !b->lbs_pos || !b->lbs_nrm || !b->dqs_pos || !b->dqs_nrm ||
        !b->col_lbs || !b->col_dqs || !b->idx || !b->joints || !b->weights)
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    /* Stripes around the bar make the twist visible; warm for LBS, cool for DQS. */
    static const float lbs_a[4] = {0.93f, 0.55f, 0.22f, 1}, lbs_b[4] = {0.96f, 0.90f, 0.80f, 1};
    static const float dqs_a[4] = {0.20f, 0.48f, 0.85f, 1}, dqs_b[4] = {0.90f, 0.92f, 0.96f, 1};
    uint32_t v = 0;
    for (uint32_t r = 0; r < RINGS; r++) {
        float u = (float)r / (float)(RINGS - 1);
        float w1 = smoothstep(0.25f, 0.75f, u);
        for (uint32_t s = 0; s < SEGMENTS; s++, v++) {
            float a = 2.0f * MAREY_PIF * (float)s / (float)SEGMENTS;
            marey_vec3 nr = marey_vec3_make(0, cosf(a), sinf(a));
            marey_vec3 p = marey_vec3_add(b->root, marey_vec3_make(u * LENGTH, RADIUS * nr.y, RADIUS * nr.z));
            memcpy(b->rest_pos + 3 * v, &p, 12);
            memcpy(b->rest_nrm + 3 * v, &nr, 12);
            bool stripe = (s * STRIPES / SEGMENTS) & 1;
            memcpy(b->col_lbs + 4 * v, stripe ? lbs_a : lbs_b, 16);
            memcpy(b->col_dqs + 4 * v, stripe ? dqs_a : dqs_b, 16);
            b->joints[2 * v] = 0, b->joints[2 * v + 1] = 1;
            b->weights[2 * v] = 1 - w1, b->weights[2 * v + 1] = w1;
        }
    }
    uint32_t t = 0;
    for (uint32_t r = 0; r + 1 < RINGS; r++)
        for (uint32_t s = 0; s < SEGMENTS; s++) {
            uint32_t a0 = r * SEGMENTS + s, a1 = r * SEGMENTS + (s + 1) % SEGMENTS;
            uint32_t b0 = a0 + SEGMENTS, b1 = a1 + SEGMENTS;
            uint32_t q[6] = {a0, a1, b1, a0, b1, b0};
            memcpy(b->idx + t, q, sizeof q);
            t += 6;
        }
    for (int end = 0; end < 2; end++) {
        float u = (float)end;
        marey_vec3 n0 = marey_vec3_make(end ? 1.0f : -1.0f, 0, 0);
        uint32_t c = v;
        for (uint32_t k = 0; k <= SEGMENTS; k++, v++) {
            marey_vec3 p = marey_vec3_add(b->root, marey_vec3_make(u * LENGTH, 0, 0));
            if (k) {
                float a = 2.0f * MAREY_PIF * (float)(k - 1) / (float)SEGMENTS;
                p = marey_vec3_add(p, marey_vec3_make(0, RADIUS * cosf(a), RADIUS * sinf(a)));
            }
            memcpy(b->rest_pos + 3 * v, &p, 12);
            memcpy(b->rest_nrm + 3 * v, &n0, 12);
            memcpy(b->col_lbs + 4 * v, lbs_b, 16);
            memcpy(b->col_dqs + 4 * v, dqs_b, 16);
            b->joints[2 * v] = 0, b->joints[2 * v + 1] = 1;
            b->weights[2 * v] = end ? 0.0f : 1.0f, b->weights[2 * v + 1] = end ? 1.0f : 0.0f;
        }
        for (uint32_t k = 0; k < SEGMENTS; k++) {
            uint32_t p0 = c + 1 + k, p1 = c + 1 + (k + 1) % SEGMENTS;
            uint32_t q[3] = {c, end ? p0 : p1, end ? p1 : p0};
            memcpy(b->idx + t, q, sizeof q);
            t += 3;
        }
    }
    /* The post that holds both bars at their fixed ends, and two clamps. */
    static const float steel[4] = {0.30f, 0.32f, 0.36f, 1};
    marey_vec3 foot = marey_vec3_make(b->root.x - 0.12f, 0, b->root.z);
    mareyi_mesh_frustum(&b->post, foot, marey_vec3_add(foot, marey_vec3_make(0, b->root.y + 0.25f, 0)), 0.05f, 0.05f, 20, false, true, steel);
    mareyi_mesh_frustum(&b->post, foot, marey_vec3_add(foot, marey_vec3_make(0, 0.04f, 0)), 0.22f, 0.2f, 32, true, true, steel);
    for (int k = 0; k < 2; k++) {
        marey_vec3 c = marey_vec3_make(b->root.x - 0.06f, b->root.y - (float)k * b->lift, b->root.z);
        mareyi_mesh_box(&b->post, marey_vec3_sub(c, marey_vec3_make(0.09f, 0.2f, 0.2f)),
                        marey_vec3_add(c, marey_vec3_make(0.06f, 0.2f, 0.2f)), steel);
    }
    if (b->post.failed) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    /* The twist: rest, a slow turn to 180°, a hold, back (flat keys: slow in, slow out). */
    mareyi_keys k;
    memset(&k, 0, sizeof k);
    k.dim = 1;
    const float times[6] = {0.0f, 0.5f, 1.7f, 2.4f, 3.5f, 4.0f};
    const float values[6] = {0, 0, MAREY_PIF, MAREY_PIF, 0, 0};
    for (int i = 0; i < 6; i++) mareyi_keys_add(&k, times[i], &values[i], MAREYI_KEY_FLAT, NULL, NULL);
    b->period = times[5];
    marey_result res = mareyi_keys_curve(&k, MAREY_CURVE_SCALAR, arena, &b->twist, error);
    if (res != MAREY_OK) return res;
    mareyi_bars_pose(b, 0);
    return MAREY_OK;
}

void mareyi_bars_destroy(mareyi_bars *b) { mareyi_mesh_free(&b->post); }

void mareyi_bars_pose(mareyi_bars *b, float t)
{
    float th;
    marey_curve_eval(&b->twist, mareyi_wrap(t, b->period), NULL, &th, NULL);
    b->angle = th;
    /* Skinning matrices M_j = T_j B_j⁻¹: the first bone never moves (identity); the
     * second turns about the bar's axis through its own joint: T(c) R_x(θ) T(−c). */
    marey_mat4 m[2];
    m[0] = marey_mat4_identity();
    m[1] = marey_mat4_mul(marey_mat4_translation(b->joint),
                          marey_mat4_mul(marey_mat4_from_quat(marey_quat_from_axis_angle(b->axis, th)),
                                         marey_mat4_translation(marey_vec3_neg(b->joint))));
    marey_dualquat dq[2];
    marey_skin_dualquats_from_matrices(m, 2, dq, NULL);
    marey_skin_job job;
    memset(&job, 0, sizeof job);
    job.vertex_count = b->vertex_count;
    job.influence_count = 2;
    job.joints = b->joints;
    job.weights = b->weights;
    job.weight_format = MAREY_WEIGHTS_FLOAT32;
    job.joint_count = 2;
    job.matrices = m;
    job.dualquats = dq;
    job.in_positions = b->rest_pos;
    job.in_normals = b->rest_nrm;
    job.out_positions = b->lbs_pos;
    job.out_normals = b->lbs_nrm;
    marey_skin_lbs(&job, 0, b->vertex_count);
    job.out_positions = b->dqs_pos;
    job.out_normals = b->dqs_nrm;
    marey_skin_dqs(&job, 0, b->vertex_count);
    /* the DQS bar hangs below the LBS one */
    for (uint32_t i = 0; i < b->vertex_count; i++) b->dqs_pos[3 * i + 1] -= b->lift;
}

void mareyi_bars_bounds(const mareyi_bars *b, marey_vec3 *min, marey_vec3 *max)
{
    *min = marey_vec3_min(*min, marey_vec3_make(b->root.x - 0.35f, 0, b->root.z - 0.3f));
    *max = marey_vec3_max(*max, marey_vec3_make(b->tip.x + 0.05f, b->root.y + 0.3f, b->root.z + 0.3f));
}

marey_result mareyi_bars_draw(mareyi_bars *b, marey_renderer *r, bool skeleton, marey_error *error)
{
    marey_draw_mesh m;
    memset(&m, 0, sizeof m);
    m.vertex_count = b->vertex_count;
    m.indices = b->idx;
    m.index_count = b->index_count;
    m.positions = b->lbs_pos;
    m.normals = b->lbs_nrm;
    m.colors = b->col_lbs;
    marey_result res = marey_render_mesh(r, &m, error);
    if (res != MAREY_OK) return res;
    m.positions = b->dqs_pos;
    m.normals = b->dqs_nrm;
    m.colors = b->col_dqs;
    res = marey_render_mesh(r, &m, error);
    if (res != MAREY_OK) return res;
    marey_draw_mesh post;
    memset(&post, 0, sizeof post);
    post.positions = b->post.pos;
    post.normals = b->post.nrm;
    post.colors = b->post.col;
    post.vertex_count = b->post.vertex_count;
    post.indices = b->post.idx;
    post.index_count = b->post.index_count;
    res = marey_render_mesh(r, &post, error);
    if (res != MAREY_OK || !skeleton) return res;
    float seg[2 * 2 * 6], pts[2 * 3 * 3];
    for (int k = 0; k < 2; k++) {
        marey_vec3 d = marey_vec3_make(0, -(float)k * b->lift, 0);
        marey_vec3 p[3] = {marey_vec3_add(b->root, d), marey_vec3_add(b->joint, d), marey_vec3_add(b->tip, d)};
        memcpy(seg + 12 * k, &p[0], 12);
        memcpy(seg + 12 * k + 3, &p[1], 12);
        memcpy(seg + 12 * k + 6, &p[1], 12);
        memcpy(seg + 12 * k + 9, &p[2], 12);
        memcpy(pts + 9 * k, p, sizeof p);
    }
    static const float bone[4] = {0.10f, 0.35f, 0.85f, 1}, joint[4] = {0.95f, 0.55f, 0.10f, 1};
    res = marey_render_lines(r, seg, 4, bone, 3.0f, true, error);
    if (res == MAREY_OK) res = marey_render_points(r, pts, 6, joint, 8.0f, true, error);
    return res;
}
