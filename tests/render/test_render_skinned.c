/* Skinning in the renderer's vertex stage gives the picture the CPU skinning gives: a
 * bent two-bone cylinder rendered with CPU LBS and with the GPU path, and with CPU DQS
 * against marey_render_skinned's DQS. */
#include "test_common.h"
#include "renderer_fixture.h"

#include "marey/asset.h"
#include "marey/image.h"
#include "marey/kinematics.h"
#include "marey/render.h"
#include "marey/skin.h"
#include "marey/skin_gpu.h"
#include "marey/view.h"

#include <stdlib.h>
#include <string.h>

#define W 200
#define H 150
#define RINGS 24
#define SIDES 16

static int setup(void **state)
{
    (void)state;
    return renderer_open(W, H, 4);
}

/* A cylinder along +Y from 0 to 2, radius 0.3, bones at y = 0 and y = 1, weights blending
 * linearly over [0.6, 1.4]; the second bone turned 70° about Z. */
static marey_asset *make_bent_cylinder(void)
{
    marey_asset *a = marey_asset_create(NULL);
    marey_arena *ar = &a->arena;
    a->node_count = 3;
    a->nodes = marey_arena_array(ar, 3, sizeof *a->nodes);
    marey_transform rest[3];
    for (int i = 0; i < 3; i++) {
        a->nodes[i].parent = i - 1;
        a->nodes[i].mesh = -1;
        a->nodes[i].skin = -1;
        a->nodes[i].in_scene = true;
        rest[i] = marey_transform_identity();
    }
    a->nodes[0].mesh = 0;
    a->nodes[0].skin = 0;
    a->nodes[0].parent = -1;
    a->nodes[1].parent = -1;
    a->nodes[2].parent = 1;
    rest[2].translation = marey_vec3_make(0, 1, 0);
    assert_int_equal(marey_asset_build_skeleton(a, rest, NULL), MAREY_OK);
    a->skeleton.rest[a->nodes[2].joint].rotation =
        marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), marey_radians(70));
    a->skin_count = 1;
    a->skins = marey_arena_array(ar, 1, sizeof *a->skins);
    a->skins[0].joint_count = 2;
    a->skins[0].joints = marey_arena_array(ar, 2, sizeof(uint32_t));
    a->skins[0].joints[0] = a->nodes[1].joint;
    a->skins[0].joints[1] = a->nodes[2].joint;
    a->skins[0].inverse_bind = marey_arena_array(ar, 2, sizeof(marey_mat4));
    a->skins[0].inverse_bind[0] = marey_mat4_identity();
    a->skins[0].inverse_bind[1] = marey_mat4_translation(marey_vec3_make(0, -1, 0));
    a->skins[0].skeleton_root = -1;
    a->mesh_count = 1;
    a->meshes = marey_arena_array(ar, 1, sizeof *a->meshes);
    a->meshes[0].primitive_count = 1;
    marey_primitive *p = a->meshes[0].primitives = marey_arena_array(ar, 1, sizeof *p);
    p->mode = MAREY_PRIMITIVE_TRIANGLES;
    p->material = -1;
    uint32_t n = (RINGS + 1) * SIDES;
    p->vertex_count = n;
    p->positions = marey_arena_array(ar, n * 3, sizeof(float));
    p->normals = marey_arena_array(ar, n * 3, sizeof(float));
    p->influence_count = 4;
    p->joints = marey_arena_array(ar, n * 4, sizeof(uint16_t));
    p->weights = marey_arena_array(ar, n * 4, sizeof(float));
    for (uint32_t r = 0; r <= RINGS; r++)
        for (uint32_t k = 0; k < SIDES; k++) {
            uint32_t v = r * SIDES + k;
            float y = 2.0f * (float)r / RINGS, ang = 2 * MAREY_PIF * (float)k / SIDES;
            p->positions[3 * v] = 0.3f * cosf(ang);
            p->positions[3 * v + 1] = y;
            p->positions[3 * v + 2] = 0.3f * sinf(ang);
            p->normals[3 * v] = cosf(ang);
            p->normals[3 * v + 2] = sinf(ang);
            float w1 = marey_clampf((y - 0.6f) / 0.8f, 0, 1);
            p->joints[4 * v] = 0;
            p->joints[4 * v + 1] = 1;
            p->weights[4 * v] = 1 - w1;
            p->weights[4 * v + 1] = w1;
        }
    p->index_count = RINGS * SIDES * 6;
    p->indices = marey_arena_array(ar, p->index_count, sizeof(uint32_t));
    uint32_t at = 0;
    for (uint32_t r = 0; r < RINGS; r++)
        for (uint32_t k = 0; k < SIDES; k++) {
            uint32_t a0 = r * SIDES + k, a1 = r * SIDES + (k + 1) % SIDES, b0 = a0 + SIDES, b1 = a1 + SIDES;
            uint32_t t[6] = {a0, b0, a1, a1, b0, b1}; /* counter-clockwise seen from outside */
            memcpy(p->indices + at, t, sizeof t);
            at += 6;
        }
    return a;
}

static void render_view(marey_asset *a, marey_view_skinning mode, uint8_t *img)
{
    marey_view v;
    marey_error e = {0};
    assert_int_equal(marey_view_init(&v, a, NULL, mode, &e), MAREY_OK);
    assert_int_equal(marey_view_pose(&v, 0, &e), MAREY_OK);
    marey_vec3 lo = marey_vec3_make(1e9f, 1e9f, 1e9f), hi = marey_vec3_make(-1e9f, -1e9f, -1e9f);
    marey_view_extend_bounds(&v, &lo, &hi);
    marey_camera cam = marey_camera_frame_box(lo, hi, (float)W / H, 0.3f, 0.2f, 0);
    marey_frame_settings fs = {0};
    fs.ground_height = lo.y;
    if (mode == MAREY_VIEW_SKIN_GPU) v.skip_cpu_skinning = true;
    assert_int_equal(marey_render_begin(renderer, &cam, &fs, &e), MAREY_OK);
    assert_int_equal(marey_view_draw(&v, renderer, 1, NULL, true, &e), MAREY_OK);
    assert_int_equal(marey_render_end(renderer, img, &e), MAREY_OK);
    marey_view_reset(&v);
}

/* Tolerance: both paths compute the same sums in float, in a different order, so
 * vertices differ by a few ulps and only pixels on triangle edges can flip: a handful of
 * pixels, and a PSNR far above what any visible change gives (a one-pixel shift of the
 * silhouette alone drops it below 40 dB). */
static void assert_same_picture(const uint8_t *a, const uint8_t *b)
{
    marey_image_diff d = marey_image_compare(a, b, W, H, 24);
    print_message("GPU vs CPU: mean %.4f, max %u, %.5f of pixels over 24, PSNR %.1f dB\n", d.mean_abs,
                  d.max_abs, d.fraction_over, d.psnr_db);
    assert_true(d.fraction_over < 0.002);
    assert_true(d.psnr_db > 45);
}

static void gpu_lbs_matches_cpu_lbs(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    marey_asset *a = make_bent_cylinder();
    uint8_t *cpu = malloc(W * H * 4), *gpu = malloc(W * H * 4), *rest = malloc(W * H * 4);
    render_view(a, MAREY_VIEW_SKIN_LBS, cpu);
    render_view(a, MAREY_VIEW_SKIN_GPU, gpu);
    assert_same_picture(cpu, gpu);
    /* and the bend matters: the straight cylinder is a different picture */
    a->skeleton.rest[a->nodes[2].joint].rotation = marey_quat_identity();
    render_view(a, MAREY_VIEW_SKIN_LBS, rest);
    marey_image_diff d = marey_image_compare(cpu, rest, W, H, 24);
    assert_true(d.fraction_over > 0.01);
    free(cpu);
    free(gpu);
    free(rest);
    marey_asset_free(a);
}

static void gpu_dqs_matches_cpu_dqs(void **state)
{
    (void)state;
    REQUIRE_RENDERER();
    marey_asset *a = make_bent_cylinder();
    uint8_t *cpu = malloc(W * H * 4), *gpu = malloc(W * H * 4);
    render_view(a, MAREY_VIEW_SKIN_DQS, cpu);
    /* The same frame drawn by marey_render_skinned with a DQS palette. */
    marey_view v;
    marey_error e = {0};
    assert_int_equal(marey_view_init(&v, a, NULL, MAREY_VIEW_SKIN_DQS, &e), MAREY_OK);
    assert_int_equal(marey_view_pose(&v, 0, &e), MAREY_OK);
    marey_vec3 lo = marey_vec3_make(1e9f, 1e9f, 1e9f), hi = marey_vec3_make(-1e9f, -1e9f, -1e9f);
    marey_view_extend_bounds(&v, &lo, &hi);
    const marey_primitive *p = &a->meshes[0].primitives[0];
    marey_skin_gpu_mesh gm = {0};
    gm.vertex_count = p->vertex_count;
    gm.positions = p->positions;
    gm.normals = p->normals;
    gm.influence_count = p->influence_count;
    gm.joints = p->joints;
    gm.weights = p->weights;
    gm.joint_count = 2;
    marey_skin_gpu *mesh = NULL;
    assert_int_equal(marey_render_skinned_create(renderer, &gm, &mesh, &e), MAREY_OK);
    marey_mat4 m[2];
    marey_dualquat dq[2];
    marey_fk_skin_matrices(v.player.model, a->skins[0].joints, a->skins[0].inverse_bind, 2, m);
    assert_false(marey_skin_dualquats_from_matrices(m, 2, dq, NULL));
    marey_camera cam = marey_camera_frame_box(lo, hi, (float)W / H, 0.3f, 0.2f, 0);
    marey_frame_settings fs = {0};
    fs.ground_height = lo.y;
    marey_draw_skinned ds = {0};
    ds.mesh = mesh;
    ds.method = MAREY_SKINNING_DQS;
    ds.dualquats = dq;
    ds.indices = p->indices;
    ds.index_count = p->index_count;
    ds.color[0] = 0.8f, ds.color[1] = 0.8f, ds.color[2] = 0.8f, ds.color[3] = 1; /* the view's default */
    assert_int_equal(marey_render_begin(renderer, &cam, &fs, &e), MAREY_OK);
    assert_int_equal(marey_render_skinned(renderer, &ds, &e), MAREY_OK);
    assert_int_equal(marey_render_end(renderer, gpu, &e), MAREY_OK);
    assert_same_picture(cpu, gpu);
    /* the wire style cannot be drawn from the GPU path */
    fs.style = MAREY_STYLE_WIRE;
    assert_int_equal(marey_render_begin(renderer, &cam, &fs, &e), MAREY_OK);
    assert_int_equal(marey_render_skinned(renderer, &ds, &e), MAREY_ERROR_UNSUPPORTED);
    assert_int_equal(marey_render_end(renderer, gpu, &e), MAREY_OK);
    marey_render_skinned_destroy(renderer, mesh);
    marey_view_reset(&v);
    free(cpu);
    free(gpu);
    marey_asset_free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(gpu_lbs_matches_cpu_lbs),
        cmocka_unit_test(gpu_dqs_matches_cpu_dqs),
    };
    return marey_test_run(tests, setup, renderer_teardown);
}
