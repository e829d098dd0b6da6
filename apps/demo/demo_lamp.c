/* The jumping desk lamp: a rigid hierarchy (base, lower arm, upper arm, head) and one
 * clip of Hermite keys showing the principles of animation the course lists.
 *
 *   slow in / slow out  every pose key (an extreme) has flat tangents, so the motion
 *                       eases out of it and into the next;
 *   anticipation        a crouch before each jump, the opposite of the move to come;
 *   squash and stretch  the base stretches at take-off and squashes on landing with the
 *                       scale (1/√s, s, 1/√s), whose product is 1: the volume is kept.
 *                       The clip cannot key that scale component-wise (three Hermite
 *                       curves interpolated apart do not keep their product at 1
 *                       between keys), so it keys s alone and the pose is made from it;
 *   follow-through      the head's keys come a few frames after the body's and overshoot
 *                       the rest pose before they settle;
 *   arcs                the root's flight is one Hermite segment from take-off to landing
 *                       whose end tangents are those of the parabola y = 4h u (1 − u),
 *                       x = x0 + u (x1 − x0): a cubic Hermite reproduces polynomials of
 *                       degree ≤ 3 from their end values and slopes, so the flight is
 *                       that parabola exactly (a ballistic arc). Take-off and landing
 *                       are broken tangents: zero speed on the ground, the flight's
 *                       speed in the air.
 *
 * Between the two jumps across the station the lamp turns round with a small hop. */
#include "demo_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define L1 0.55f /* lower arm */
#define L2 0.50f /* upper arm */
#define BASE_H 0.09f

enum { BASE, LOWER, UPPER, HEAD, JOINTS };

/* A pose of the arms: forward lean of each joint relative to its parent, degrees (the
 * lamp faces +x in its own frame, so leaning forward is a rotation about −z). */
typedef struct lamp_pose {
    float lower, upper, head;
} lamp_pose;

static const lamp_pose STAND = {-20, 70, 55};
static const lamp_pose CROUCH = {-48, 118, 35};
static const lamp_pose EXTEND = {8, 18, 25};
static const lamp_pose TUCK = {-22, 92, 62};
static const lamp_pose LANDING = {-8, 62, 60};
static const lamp_pose SQUASH = {-52, 128, 40};
static const lamp_pose RECOVER = {-14, 62, 50};

static void rot_z(float lean_deg, float q[4])
{
    float a = -marey_radians(lean_deg) * 0.5f;
    q[0] = 0, q[1] = 0, q[2] = sinf(a), q[3] = cosf(a);
}

static void rot_y(float yaw, float q[4])
{
    q[0] = 0, q[1] = sinf(0.5f * yaw), q[2] = 0, q[3] = cosf(0.5f * yaw);
}

typedef struct lamp_keys {
    mareyi_keys root_t, root_r, lower, upper, head, squash;
} lamp_keys;

static void key_rot(mareyi_keys *k, float t, float lean, mareyi_key_mode mode)
{
    float q[4];
    rot_z(lean, q);
    mareyi_keys_add(k, t, q, mode, NULL, NULL);
}

static void key_scalar(mareyi_keys *k, float t, float v, mareyi_key_mode mode)
{
    mareyi_keys_add(k, t, &v, mode, NULL, NULL);
}

/* One jump starting at time t0 from x0 to x1 (world x; z = z0), apex height h, flight
 * time tf, facing yaw0 and turning to yaw1 in the air. `crouch` scales the anticipation
 * (1: the full crouch). Returns the time the lamp has settled. */
static float add_jump(lamp_keys *k, bool first, float t0, float x0, float x1, float z0, float h,
                      float tf, float yaw0, float yaw1, float crouch)
{
    float a1 = t0 + 0.30f + 0.15f * crouch; /* deepest crouch */
    float a2 = a1 + 0.16f;                  /* take-off */
    float apex = a2 + 0.5f * tf;
    float a3 = a2 + tf;                     /* landing */
    float a4 = a3 + 0.08f;                  /* deepest squash */
    float a5 = a3 + 0.28f;                  /* overshoot of the recovery */
    float a6 = a3 + 0.50f;                  /* settled */
    lamp_pose cr = {STAND.lower + (CROUCH.lower - STAND.lower) * crouch,
                    STAND.upper + (CROUCH.upper - STAND.upper) * crouch,
                    STAND.head + (CROUCH.head - STAND.head) * crouch};
    lamp_pose sq = {STAND.lower + (SQUASH.lower - STAND.lower) * crouch,
                    STAND.upper + (SQUASH.upper - STAND.upper) * crouch,
                    STAND.head + (SQUASH.head - STAND.head) * crouch};

    /* root: still on the ground until take-off, then the parabola, then still again */
    float p0[3] = {x0, 0, z0}, p1[3] = {x1, 0, z0};
    float vx = (x1 - x0) / tf, vy = 4.0f * h / tf;
    float zero[3] = {0, 0, 0}, up[3] = {vx, vy, 0}, down[3] = {vx, -vy, 0};
    if (first) mareyi_keys_add(&k->root_t, t0, p0, MAREYI_KEY_FLAT, NULL, NULL);
    mareyi_keys_add(&k->root_t, a2, p0, MAREYI_KEY_EXPLICIT, zero, up);
    mareyi_keys_add(&k->root_t, a3, p1, MAREYI_KEY_EXPLICIT, down, zero);
    mareyi_keys_add(&k->root_t, a6, p1, MAREYI_KEY_FLAT, NULL, NULL);

    /* facing: a turn happens in the air, through a key at the apex (a quaternion segment
     * of 180° would be ambiguous) */
    float q[4];
    rot_y(yaw0, q);
    if (first) mareyi_keys_add(&k->root_r, t0, q, MAREYI_KEY_FLAT, NULL, NULL);
    mareyi_keys_add(&k->root_r, a2, q, MAREYI_KEY_FLAT, NULL, NULL);
    if (yaw1 != yaw0) {
        rot_y(0.5f * (yaw0 + yaw1), q);
        mareyi_keys_add(&k->root_r, apex, q, MAREYI_KEY_AUTO, NULL, NULL);
    }
    rot_y(yaw1, q);
    mareyi_keys_add(&k->root_r, a3, q, MAREYI_KEY_FLAT, NULL, NULL);
    mareyi_keys_add(&k->root_r, a6, q, MAREYI_KEY_FLAT, NULL, NULL);

    /* body: every pose an extreme (flat), the landing contact a passing key */
    if (first) {
        key_rot(&k->lower, t0, STAND.lower, MAREYI_KEY_FLAT);
        key_rot(&k->upper, t0, STAND.upper, MAREYI_KEY_FLAT);
        key_rot(&k->head, t0, STAND.head, MAREYI_KEY_FLAT);
        key_scalar(&k->squash, t0, 1.0f, MAREYI_KEY_FLAT);
    }
    key_rot(&k->lower, a1, cr.lower, MAREYI_KEY_FLAT);
    key_rot(&k->upper, a1, cr.upper, MAREYI_KEY_FLAT);
    key_rot(&k->lower, a2, EXTEND.lower, MAREYI_KEY_FLAT);
    key_rot(&k->upper, a2, EXTEND.upper, MAREYI_KEY_FLAT);
    key_rot(&k->lower, apex, TUCK.lower, MAREYI_KEY_FLAT);
    key_rot(&k->upper, apex, TUCK.upper, MAREYI_KEY_FLAT);
    key_rot(&k->lower, a3, LANDING.lower, MAREYI_KEY_AUTO);
    key_rot(&k->upper, a3, LANDING.upper, MAREYI_KEY_AUTO);
    key_rot(&k->lower, a4, sq.lower, MAREYI_KEY_FLAT);
    key_rot(&k->upper, a4, sq.upper, MAREYI_KEY_FLAT);
    key_rot(&k->lower, a5, RECOVER.lower, MAREYI_KEY_FLAT);
    key_rot(&k->upper, a5, RECOVER.upper, MAREYI_KEY_FLAT);
    key_rot(&k->lower, a6, STAND.lower, MAREYI_KEY_FLAT);
    key_rot(&k->upper, a6, STAND.upper, MAREYI_KEY_FLAT);

    /* head: the same beats a few frames late (follow-through), overshooting the rest
     * pose downwards after the landing before it settles */
    const float lag = 0.07f;
    key_rot(&k->head, a1 + lag, cr.head, MAREYI_KEY_FLAT);
    key_rot(&k->head, a2 + lag, EXTEND.head, MAREYI_KEY_FLAT);
    key_rot(&k->head, apex + lag, TUCK.head, MAREYI_KEY_FLAT);
    key_rot(&k->head, a4 + lag, sq.head + 5.0f, MAREYI_KEY_FLAT);
    key_rot(&k->head, a5 + lag, STAND.head + 35.0f * crouch, MAREYI_KEY_FLAT);
    key_rot(&k->head, a6 + 2.0f * lag, STAND.head - 6.0f * crouch, MAREYI_KEY_FLAT);
    key_rot(&k->head, a6 + 0.35f, STAND.head, MAREYI_KEY_FLAT);

    /* squash and stretch of the base */
    key_scalar(&k->squash, a1, 1.0f - 0.10f * crouch, MAREYI_KEY_FLAT);
    key_scalar(&k->squash, a2, 1.0f + 0.16f * crouch, MAREYI_KEY_FLAT);
    key_scalar(&k->squash, apex, 1.0f, MAREYI_KEY_FLAT);
    key_scalar(&k->squash, a3, 1.0f + 0.04f * crouch, MAREYI_KEY_FLAT);
    key_scalar(&k->squash, a4, 1.0f - 0.30f * crouch, MAREYI_KEY_FLAT);
    key_scalar(&k->squash, a5, 1.0f + 0.06f * crouch, MAREYI_KEY_FLAT);
    key_scalar(&k->squash, a6, 1.0f, MAREYI_KEY_FLAT);
    return a6 + 0.35f;
}

static marey_result build_meshes(marey_asset *a, marey_error *error)
{
    static const float body[4] = {0.90f, 0.87f, 0.80f, 1}, dark[4] = {0.22f, 0.24f, 0.28f, 1},
                       bulb[4] = {1.0f, 0.93f, 0.45f, 1};
    const float colors[3][4] = {{body[0], body[1], body[2], body[3]},
                                {dark[0], dark[1], dark[2], dark[3]},
                                {bulb[0], bulb[1], bulb[2], bulb[3]}};
    marey_result r = mareyi_demo_asset_arrays(a, JOINTS, colors, 3, 0.5f, error);
    if (r != MAREY_OK) return r;
    mareyi_mesh m[JOINTS][2];
    memset(m, 0, sizeof m);
    /* base: a heavy disc and a hub, in dark metal; the hinge pin of the lower arm */
    mareyi_mesh_frustum(&m[BASE][1], marey_vec3_make(0, 0, 0), marey_vec3_make(0, 0.05f, 0), 0.30f, 0.27f, 40, true, true, dark);
    mareyi_mesh_frustum(&m[BASE][1], marey_vec3_make(0, 0.05f, 0), marey_vec3_make(0, BASE_H, 0), 0.09f, 0.07f, 24, false, true, dark);
    mareyi_mesh_frustum(&m[BASE][0], marey_vec3_make(0, BASE_H, -0.07f), marey_vec3_make(0, BASE_H, 0.07f), 0.035f, 0.035f, 16, true, true, body);
    /* arms: two parallel rods each, with the hinge pin at the far end */
    float lens[2] = {L1, L2};
    for (int k = 0; k < 2; k++) {
        mareyi_mesh *mm = &m[LOWER + k][0];
        float L = lens[k];
        for (int s = -1; s <= 1; s += 2) {
            float z = 0.045f * (float)s;
            mareyi_mesh_box(mm, marey_vec3_make(-0.018f, 0, z - 0.011f), marey_vec3_make(0.018f, L, z + 0.011f), body);
        }
        mareyi_mesh_frustum(mm, marey_vec3_make(0, L, -0.065f), marey_vec3_make(0, L, 0.065f), 0.03f, 0.03f, 16, true, true, body);
        /* a spring along the lower arm, as on the real lamp */
        if (k == 0)
            mareyi_mesh_frustum(&m[LOWER][1], marey_vec3_make(-0.022f, 0.08f, 0), marey_vec3_make(-0.022f, 0.42f, 0), 0.016f, 0.014f, 10, true, true, dark);
    }
    /* head: the shade, open at the front, with the bulb inside; its axis is the head's +y */
    mareyi_mesh_frustum(&m[HEAD][0], marey_vec3_make(0, -0.04f, 0), marey_vec3_make(0, 0.08f, 0), 0.06f, 0.10f, 32, true, false, body);
    mareyi_mesh_frustum(&m[HEAD][0], marey_vec3_make(0, 0.08f, 0), marey_vec3_make(0, 0.30f, 0), 0.10f, 0.22f, 40, false, false, body);
    mareyi_mesh_sphere(&m[HEAD][1], marey_vec3_make(0, 0.16f, 0), 0.075f, 24, 12, bulb);
    static const int32_t second_material[JOINTS] = {1, 1, -1, 2};
    r = MAREY_OK;
    for (int j = 0; j < JOINTS && r == MAREY_OK; j++) {
        uint32_t prims = m[j][1].vertex_count ? 2 : 1;
        marey_mesh *mesh = &a->meshes[j];
        mesh->primitive_count = prims;
        mesh->primitives = marey_arena_array(&a->arena, prims, sizeof(marey_primitive));
        if (!mesh->primitives) r = MAREY_ERROR_OUT_OF_MEMORY;
        int32_t first_material = j == BASE ? 0 : 0;
        if (r == MAREY_OK) r = mareyi_mesh_to_primitive(&m[j][0], a, false, first_material, &mesh->primitives[0]);
        if (r == MAREY_OK && prims == 2)
            r = mareyi_mesh_to_primitive(&m[j][1], a, false, second_material[j], &mesh->primitives[1]);
    }
    for (int j = 0; j < JOINTS; j++) {
        mareyi_mesh_free(&m[j][0]);
        mareyi_mesh_free(&m[j][1]);
    }
    if (r != MAREY_OK) return mareyi_fail(error, r, "out of memory building the lamp");
    return MAREY_OK;
}

/* The clip: across the station, a hop to turn round, back, and a hop again. */
static marey_result lamp_clip(mareyi_lamp *l, marey_asset *a, lamp_keys *k, marey_vec3 centre,
                              marey_error *error)
{
    k->root_t.dim = 3, k->root_r.dim = 4, k->lower.dim = 4, k->upper.dim = 4, k->head.dim = 4;
    k->squash.dim = 1;
    const float xa = centre.x - 0.8f, xb = centre.x + 0.8f, z = centre.z;
    float t = 0.0f;
    l->chrono_t0 = 0.15f;
    t = add_jump(k, true, t, xa, xb, z, 0.55f, 0.56f, 0.0f, 0.0f, 1.0f);
    l->chrono_t1 = t - 0.25f;
    t = add_jump(k, false, t, xb, xb, z, 0.16f, 0.36f, 0.0f, MAREY_PIF, 0.5f);
    t = add_jump(k, false, t, xb, xa, z, 0.55f, 0.56f, MAREY_PIF, MAREY_PIF, 1.0f);
    t = add_jump(k, false, t, xa, xa, z, 0.16f, 0.36f, MAREY_PIF, 2.0f * MAREY_PIF, 0.5f);
    l->period = t;
    /* every track ends on the period, holding its last key */
    mareyi_keys *all[6] = {&k->root_t, &k->root_r, &k->lower, &k->upper, &k->head, &k->squash};
    for (int i = 0; i < 6; i++) {
        mareyi_keys *kk = all[i];
        if (kk->count && kk->times[kk->count - 1] < t)
            mareyi_keys_add(kk, t, kk->values + (kk->count - 1) * kk->dim, MAREYI_KEY_FLAT, NULL, NULL);
    }
    a->clip_count = 1;
    a->clips = marey_arena_array(&a->arena, 1, sizeof(marey_clip));
    marey_track *tracks = marey_arena_array(&a->arena, 5, sizeof(marey_track));
    if (!a->clips || !tracks) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    a->clips[0].name = marey_arena_strdup(&a->arena, "jump");
    a->clips[0].tracks = tracks;
    a->clips[0].track_count = 5;
    const uint32_t joint_of[5] = {BASE, BASE, LOWER, UPPER, HEAD};
    const marey_track_path path_of[5] = {MAREY_TRACK_TRANSLATION, MAREY_TRACK_ROTATION,
                                         MAREY_TRACK_ROTATION, MAREY_TRACK_ROTATION,
                                         MAREY_TRACK_ROTATION};
    marey_result r;
    for (int i = 0; i < 5; i++) {
        tracks[i].joint = a->nodes[joint_of[i]].joint;
        tracks[i].path = path_of[i];
        r = mareyi_keys_curve(all[i], i == 0 ? MAREY_CURVE_SCALAR : MAREY_CURVE_QUAT, &a->arena,
                              &tracks[i].curve, error);
        if (r != MAREY_OK) return r;
    }
    r = mareyi_keys_curve(&k->squash, MAREY_CURVE_SCALAR, &a->arena, &l->squash, error);
    if (r != MAREY_OK) return r;
    a->clips[0].duration = marey_clip_compute_duration(&a->clips[0]);
    return marey_clip_validate(&a->clips[0], a->skeleton.joint_count, NULL, error);
}

marey_result mareyi_lamp_create(mareyi_lamp *l, marey_vec3 centre, marey_error *error)
{
    memset(l, 0, sizeof *l);
    marey_asset *a = marey_asset_create(NULL);
    if (!a) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    l->asset = a;
    a->format = MAREY_FORMAT_UNKNOWN;
    static const char *const names[JOINTS] = {"base", "lower_arm", "upper_arm", "head"};
    marey_transform rest[JOINTS];
    marey_result chain = mareyi_demo_chain_nodes(a, names, JOINTS, rest, error);
    if (chain != MAREY_OK) return chain;
    rest[LOWER].translation = marey_vec3_make(0, BASE_H, 0);
    rest[UPPER].translation = marey_vec3_make(0, L1, 0);
    rest[HEAD].translation = marey_vec3_make(0, L2, 0);
    marey_result r = marey_asset_build_skeleton(a, rest, error);
    if (r == MAREY_OK) r = build_meshes(a, error);
    if (r != MAREY_OK) return r;
    /* the key lists are large: built on the heap, once */
    lamp_keys *k = calloc(1, sizeof *k);
    if (!k) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    r = lamp_clip(l, a, k, centre, error);
    free(k);
    if (r != MAREY_OK) return r;
    l->base = a->nodes[BASE].joint;
    l->head = a->nodes[HEAD].joint;
    r = marey_view_init(&l->view, a, NULL, MAREY_VIEW_SKIN_LBS, error);
    if (r != MAREY_OK) return r;
    mareyi_lamp_pose(l, 0);
    return MAREY_OK;
}

void mareyi_lamp_destroy(mareyi_lamp *l)
{
    if (l->view.asset) marey_view_reset(&l->view);
    marey_asset_free(l->asset);
    memset(l, 0, sizeof *l);
}

void mareyi_lamp_pose(mareyi_lamp *l, float t)
{
    float tl = mareyi_wrap(t, l->period);
    marey_player_evaluate(&l->view.player, l->view.clip, tl, MAREY_CLIP_CLAMP);
    float s;
    marey_curve_eval(&l->squash, tl, NULL, &s, NULL);
    /* s stays within [0.7, 1.16]: every extreme key is flat, so no segment overshoots its
     * keys by much. 1/√s on both horizontal axes makes the product 1 up to the rounding of
     * one square root and two products (a few float ulps). */
    float h = 1.0f / sqrtf(s);
    l->scale = marey_vec3_make(h, s, h);
    l->view.player.pose[l->base].scale = l->scale;
    marey_view_pose_current(&l->view, NULL);
}
