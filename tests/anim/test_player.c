/* The player: rest pose and default morph weights before any clip, a clip sampled at a
 * time with each wrap mode, seeks in any order, clips switched (each evaluation starts
 * from the rest pose), a clip without duration, huge and non-finite times, world matrices
 * recomputed after the pose is edited, the morph weights of each node, and init's errors
 * and allocations.
 *
 * The player has no play/pause or speed of its own: the caller passes clip time t to
 * marey_player_evaluate (speed and pause are the caller's t = speed * elapsed), so the
 * tests drive t directly; a negative t is what a negative speed produces.
 *
 * Tolerances: LINEAR rotations are slerped by Eberly's polynomial, within 1e-6 of the exact
 * slerp (marey/skeleton.h); positions here are at most 3 units from the origin after two
 * matrix products, so float rounding adds a few ulps of 3 (3 * 2^-23 = 3.6e-7 each):
 * 1e-5 covers both with margin, and a wrong time or a wrong wrap is off by 0.1 or more. */
#include "test_common.h"

#include "marey/asset.h"
#include "marey/player.h"

#include <stdlib.h>
#include <string.h>

#define TOL 1e-5
#define HALF_PI 1.5707963267948966

#define NEW(a, type, n) ((type *)marey_arena_array(&(a)->arena, (n), sizeof(type)))

static float *floats(marey_asset *a, const float *v, size_t n)
{
    float *p = NEW(a, float, n);
    memcpy(p, v, n * sizeof *p);
    return p;
}

static marey_track track(marey_asset *a, uint32_t node, marey_track_path path, uint32_t dim,
                         uint32_t keys, const float *times, const float *values)
{
    marey_track t;
    memset(&t, 0, sizeof t);
    t.joint = a->nodes[node].joint;
    t.path = path;
    t.curve.type = path == MAREY_TRACK_ROTATION ? MAREY_CURVE_QUAT : MAREY_CURVE_SCALAR;
    t.curve.dim = dim;
    t.curve.key_count = keys;
    t.curve.times = floats(a, times, keys);
    t.curve.values = floats(a, values, (size_t)keys * dim);
    t.curve.interp = MAREY_INTERP_LINEAR;
    return t;
}

enum { ROOT, ARM, FACE, FACE2, PLAIN, BLANK, NODES };
enum { TURN, HOLD, CLIPS };

/* Nodes: ROOT (joint at the origin), ARM (child of ROOT, rest translation (1, 0, 0)),
 * FACE (mesh 0: 2 targets, mesh weights {0.25, 0.5}), FACE2 (mesh 0 again, node weights
 * {0.75, 0.125} overriding the mesh's), PLAIN (mesh 1: no targets), BLANK (mesh 2: 3
 * targets, no weights anywhere).
 * Clip TURN (2 s): ROOT turns about +Z from 0 to π/2, ARM slides from x = 1 to x = 3,
 * FACE's weights go from (0, 0) to (1, 1), all LINEAR over [0, 2].
 * Clip HOLD: one key (duration 0): ROOT translated to (0, 5, 0). */
static marey_asset *make_asset(const marey_load_options *o)
{
    marey_asset *a = marey_asset_create(o);
    assert_non_null(a);
    a->node_count = NODES;
    a->nodes = NEW(a, marey_node, NODES);
    marey_transform rest[NODES];
    for (int i = 0; i < NODES; i++) {
        a->nodes[i].parent = i == ARM ? ROOT : -1;
        a->nodes[i].mesh = -1;
        a->nodes[i].skin = -1;
        a->nodes[i].camera = -1;
        a->nodes[i].in_scene = true;
        rest[i] = marey_transform_identity();
    }
    rest[ARM].translation = marey_vec3_make(1, 0, 0);
    a->nodes[FACE].mesh = 0;
    a->nodes[FACE2].mesh = 0;
    a->nodes[PLAIN].mesh = 1;
    a->nodes[BLANK].mesh = 2;
    static const float node_w[2] = {0.75f, 0.125f};
    a->nodes[FACE2].weight_count = 2;
    a->nodes[FACE2].weights = floats(a, node_w, 2);
    assert_int_equal(marey_asset_build_skeleton(a, rest, NULL), MAREY_OK);

    a->mesh_count = 3;
    a->meshes = NEW(a, marey_mesh, 3);
    static const uint32_t targets[3] = {2, 0, 3};
    for (int m = 0; m < 3; m++) {
        a->meshes[m].primitive_count = 1;
        a->meshes[m].primitives = NEW(a, marey_primitive, 1);
        a->meshes[m].primitives[0].target_count = targets[m];
        a->meshes[m].primitives[0].material = -1;
    }
    static const float mesh_w[2] = {0.25f, 0.5f};
    a->meshes[0].weight_count = 2;
    a->meshes[0].weights = floats(a, mesh_w, 2);

    a->clip_count = CLIPS;
    a->clips = NEW(a, marey_clip, CLIPS);
    marey_clip *c = &a->clips[TURN];
    c->duration = 2;
    c->track_count = 3;
    c->tracks = NEW(a, marey_track, 3);
    static const float t2[2] = {0, 2};
    const float s = (float)sin(HALF_PI / 2), co = (float)cos(HALF_PI / 2);
    const float rot[8] = {0, 0, 0, 1, 0, 0, s, co};
    static const float slide[6] = {1, 0, 0, 3, 0, 0};
    static const float weights[4] = {0, 0, 1, 1};
    c->tracks[0] = track(a, ROOT, MAREY_TRACK_ROTATION, 4, 2, t2, rot);
    c->tracks[1] = track(a, ARM, MAREY_TRACK_TRANSLATION, 3, 2, t2, slide);
    c->tracks[2] = track(a, FACE, MAREY_TRACK_WEIGHTS, 2, 2, t2, weights);
    c = &a->clips[HOLD];
    c->duration = 0;
    c->track_count = 1;
    c->tracks = NEW(a, marey_track, 1);
    static const float t0[1] = {0};
    static const float up[3] = {0, 5, 0};
    c->tracks[0] = track(a, ROOT, MAREY_TRACK_TRANSLATION, 3, 1, t0, up);
    return a;
}

static const marey_mat4 *model_of(const marey_player *p, uint32_t node)
{
    return &p->model[p->asset->nodes[node].joint];
}

/* The world position of ARM when ROOT has turned by `angle` about +Z and ARM sits at
 * x = `x` in ROOT's frame: Rz(angle) (x, 0, 0). */
static void assert_arm_at(const marey_player *p, double angle, double x)
{
    const marey_mat4 *m = model_of(p, ARM);
    assert_near(m->m[12], x * cos(angle), TOL);
    assert_near(m->m[13], x * sin(angle), TOL);
    assert_near(m->m[14], 0, TOL);
    /* ROOT's world x axis is (cos, sin, 0): the first column */
    const marey_mat4 *r = model_of(p, ROOT);
    assert_near(r->m[0], cos(angle), TOL);
    assert_near(r->m[1], sin(angle), TOL);
}

/* The TURN clip at clip time t (already wrapped): angle π/4 t, x = 1 + t. */
static void assert_turn_at(const marey_player *p, double t)
{
    assert_arm_at(p, HALF_PI * t / 2, 1 + t);
    const float *w = marey_player_node_weights(p, FACE);
    assert_non_null(w);
    assert_near(w[0], t / 2, TOL);
    assert_near(w[1], t / 2, TOL);
}

static void test_init_gives_rest_pose_and_default_weights(void **state)
{
    (void)state;
    marey_asset *a = make_asset(NULL);
    marey_player p;
    assert_int_equal(marey_player_init(&p, a, NULL, NULL), MAREY_OK);
    assert_ptr_equal(p.asset, a);
    assert_arm_at(&p, 0, 1);
    /* mesh weights, node weights overriding them, none at all: zeros */
    const float *w = marey_player_node_weights(&p, FACE);
    assert_non_null(w);
    assert_near(w[0], 0.25, 0);
    assert_near(w[1], 0.5, 0);
    w = marey_player_node_weights(&p, FACE2);
    assert_non_null(w);
    assert_near(w[0], 0.75, 0);
    assert_near(w[1], 0.125, 0);
    w = marey_player_node_weights(&p, BLANK);
    assert_non_null(w);
    for (int k = 0; k < 3; k++) assert_near(w[k], 0, 0);
    /* two meshes with targets are distinct slots even when they share a mesh */
    assert_int_equal(p.morph.count, 2 + 2 + 3);
    assert_ptr_not_equal(marey_player_node_weights(&p, FACE), marey_player_node_weights(&p, FACE2));
    /* no targets, no mesh, no such node: NULL */
    assert_null(marey_player_node_weights(&p, PLAIN));
    assert_null(marey_player_node_weights(&p, ROOT));
    assert_null(marey_player_node_weights(&p, NODES));
    assert_null(marey_player_node_weights(&p, UINT32_MAX));
    /* the cursors fit the longest clip */
    assert_int_equal(p.cursor_count, 3);
    marey_player_reset(&p);
    marey_asset_free(a);
}

static void test_clamp_and_loop(void **state)
{
    (void)state;
    marey_asset *a = make_asset(NULL);
    marey_player p;
    assert_int_equal(marey_player_init(&p, a, NULL, NULL), MAREY_OK);
    const marey_clip *turn = &a->clips[TURN];
    /* inside the clip both wraps agree */
    for (int wrap = 0; wrap < 2; wrap++) {
        assert_int_equal(marey_player_evaluate(&p, turn, 1, (marey_clip_wrap)wrap), MAREY_OK);
        assert_turn_at(&p, 1);
        assert_int_equal(marey_player_evaluate(&p, turn, 0.5f, (marey_clip_wrap)wrap), MAREY_OK);
        assert_turn_at(&p, 0.5);
    }
    /* past the end: CLAMP holds the last pose, LOOP starts over (2.5 -> 0.5) */
    assert_int_equal(marey_player_evaluate(&p, turn, 2.5f, MAREY_CLIP_CLAMP), MAREY_OK);
    assert_turn_at(&p, 2);
    assert_int_equal(marey_player_evaluate(&p, turn, 2.5f, MAREY_CLIP_LOOP), MAREY_OK);
    assert_turn_at(&p, 0.5);
    /* at the end exactly: CLAMP gives the end, LOOP wraps into [0, 2) and gives the start */
    assert_int_equal(marey_player_evaluate(&p, turn, 2, MAREY_CLIP_CLAMP), MAREY_OK);
    assert_turn_at(&p, 2);
    assert_int_equal(marey_player_evaluate(&p, turn, 2, MAREY_CLIP_LOOP), MAREY_OK);
    assert_turn_at(&p, 0);
    /* before the start (a negative speed runs there): CLAMP holds the first pose, LOOP
     * wraps from the end (-0.5 -> 1.5, -4.75 -> 1.25) */
    assert_int_equal(marey_player_evaluate(&p, turn, -0.5f, MAREY_CLIP_CLAMP), MAREY_OK);
    assert_turn_at(&p, 0);
    assert_int_equal(marey_player_evaluate(&p, turn, -0.5f, MAREY_CLIP_LOOP), MAREY_OK);
    assert_turn_at(&p, 1.5);
    assert_int_equal(marey_player_evaluate(&p, turn, -4.75f, MAREY_CLIP_LOOP), MAREY_OK);
    assert_turn_at(&p, 1.25);
    marey_player_reset(&p);
    marey_asset_free(a);
}

/* Playing backwards (a negative speed) frame by frame gives, at each frame, what a fresh
 * player gives at that time: the cursors are a hint, never a state that changes results. */
static void test_any_order_of_times(void **state)
{
    (void)state;
    marey_asset *a = make_asset(NULL);
    marey_player p, fresh;
    assert_int_equal(marey_player_init(&p, a, NULL, NULL), MAREY_OK);
    const marey_clip *turn = &a->clips[TURN];
    const float times[] = {0.1f, 0.7f, 1.9f, 0.3f, -0.2f, 1.2f, 5.1f, 0.05f, 1.999f, 0};
    for (int wrap = 0; wrap < 2; wrap++) {
        for (float t = 2; t >= -2; t -= 1.0f / 30) { /* backwards at 30 frames a second */
            assert_int_equal(marey_player_evaluate(&p, turn, t, (marey_clip_wrap)wrap), MAREY_OK);
            float lt = marey_clip_local_time(turn, t, (marey_clip_wrap)wrap);
            assert_turn_at(&p, lt);
        }
        for (size_t i = 0; i < sizeof times / sizeof times[0]; i++) {
            assert_int_equal(marey_player_evaluate(&p, turn, times[i], (marey_clip_wrap)wrap), MAREY_OK);
            assert_int_equal(marey_player_init(&fresh, a, NULL, NULL), MAREY_OK);
            assert_int_equal(marey_player_evaluate(&fresh, turn, times[i], (marey_clip_wrap)wrap), MAREY_OK);
            assert_memory_equal(p.model, fresh.model, a->skeleton.joint_count * sizeof *p.model);
            assert_memory_equal(p.morph.weights, fresh.morph.weights, p.morph.count * sizeof(float));
            marey_player_reset(&fresh);
        }
    }
    marey_player_reset(&p);
    marey_asset_free(a);
}

/* Each evaluation starts from the rest pose and the default weights: what one clip set
 * does not leak into the next clip, or into "no clip". */
static void test_switching_clips(void **state)
{
    (void)state;
    marey_asset *a = make_asset(NULL);
    marey_player p;
    assert_int_equal(marey_player_init(&p, a, NULL, NULL), MAREY_OK);
    const marey_clip *turn = &a->clips[TURN], *hold = &a->clips[HOLD];
    assert_int_equal(marey_player_evaluate(&p, turn, 1.9f, MAREY_CLIP_CLAMP), MAREY_OK);
    assert_ptr_equal(p.last_clip, turn);
    assert_int_equal(marey_player_evaluate(&p, hold, 0, MAREY_CLIP_CLAMP), MAREY_OK);
    assert_ptr_equal(p.last_clip, hold);
    /* HOLD moves ROOT up; ARM keeps its rest place below it; FACE is back to its defaults */
    assert_near(model_of(&p, ROOT)->m[13], 5, 0);
    assert_near(model_of(&p, ARM)->m[12], 1, 0);
    assert_near(model_of(&p, ARM)->m[13], 5, 0);
    const float *w = marey_player_node_weights(&p, FACE);
    assert_near(w[0], 0.25, 0);
    assert_near(w[1], 0.5, 0);
    /* back to TURN, early on: the cursors left at the end of TURN were reset */
    assert_int_equal(marey_player_evaluate(&p, turn, 0.1f, MAREY_CLIP_CLAMP), MAREY_OK);
    assert_turn_at(&p, 0.1);
    assert_near(model_of(&p, ROOT)->m[13], 0, 0); /* HOLD's translation is gone */
    /* no clip: the rest pose and default weights again */
    assert_int_equal(marey_player_evaluate(&p, NULL, 1, MAREY_CLIP_LOOP), MAREY_OK);
    assert_arm_at(&p, 0, 1);
    w = marey_player_node_weights(&p, FACE);
    assert_near(w[0], 0.25, 0);
    assert_near(w[1], 0.5, 0);
    marey_player_reset(&p);
    marey_asset_free(a);
}

/* A clip of one key has no duration: every time, with either wrap, reads that key. */
static void test_zero_length_clip(void **state)
{
    (void)state;
    marey_asset *a = make_asset(NULL);
    marey_player p;
    assert_int_equal(marey_player_init(&p, a, NULL, NULL), MAREY_OK);
    const float times[] = {0, 1, -3, 1e9f, INFINITY, -INFINITY, NAN};
    for (int wrap = 0; wrap < 2; wrap++)
        for (size_t i = 0; i < sizeof times / sizeof times[0]; i++) {
            assert_int_equal(marey_player_evaluate(&p, &a->clips[HOLD], times[i], (marey_clip_wrap)wrap),
                             MAREY_OK);
            assert_near(model_of(&p, ROOT)->m[13], 5, 0);
            assert_near(model_of(&p, ARM)->m[12], 1, 0);
        }
    marey_player_reset(&p);
    marey_asset_free(a);
}

/* Long playback: LOOP wraps in double precision, so after 10^6 s (500000 loops) the pose
 * is the one at 0.5 s; non-finite times give the start, never NaN matrices. */
static void test_huge_and_non_finite_times(void **state)
{
    (void)state;
    marey_asset *a = make_asset(NULL);
    marey_player p;
    assert_int_equal(marey_player_init(&p, a, NULL, NULL), MAREY_OK);
    const marey_clip *turn = &a->clips[TURN];
    /* 1000000.5 is a float exactly (2^19 < 10^6 < 2^20: steps of 1/16) */
    assert_int_equal(marey_player_evaluate(&p, turn, 1000000.5f, MAREY_CLIP_LOOP), MAREY_OK);
    assert_turn_at(&p, 0.5);
    assert_int_equal(marey_player_evaluate(&p, turn, 1000000.5f, MAREY_CLIP_CLAMP), MAREY_OK);
    assert_turn_at(&p, 2);
    assert_int_equal(marey_player_evaluate(&p, turn, -1e30f, MAREY_CLIP_CLAMP), MAREY_OK);
    assert_turn_at(&p, 0);
    /* 1e30 is an even integer in float: the loop is at its start */
    assert_int_equal(marey_player_evaluate(&p, turn, 1e30f, MAREY_CLIP_LOOP), MAREY_OK);
    assert_turn_at(&p, 0);
    const float bad[] = {INFINITY, -INFINITY, NAN};
    for (size_t i = 0; i < 3; i++)
        for (int wrap = 0; wrap < 2; wrap++) {
            assert_int_equal(marey_player_evaluate(&p, turn, bad[i], (marey_clip_wrap)wrap), MAREY_OK);
            float lt = marey_clip_local_time(turn, bad[i], (marey_clip_wrap)wrap);
            assert_true(isfinite(lt));
            assert_turn_at(&p, lt);
            for (uint32_t j = 0; j < a->skeleton.joint_count; j++)
                for (int k = 0; k < 16; k++) assert_true(isfinite(p.model[j].m[k]));
        }
    marey_player_reset(&p);
    marey_asset_free(a);
}

/* A pose edited after evaluation (IK, blending) reaches the world matrices through
 * marey_player_update_model, children included. */
static void test_update_model_after_editing_the_pose(void **state)
{
    (void)state;
    marey_asset *a = make_asset(NULL);
    marey_player p;
    assert_int_equal(marey_player_init(&p, a, NULL, NULL), MAREY_OK);
    assert_int_equal(marey_player_evaluate(&p, &a->clips[TURN], 1, MAREY_CLIP_CLAMP), MAREY_OK);
    uint32_t root = a->nodes[ROOT].joint, arm = a->nodes[ARM].joint;
    p.pose[root].rotation = marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), (float)HALF_PI);
    p.pose[arm].translation = marey_vec3_make(2, 0, 0);
    assert_arm_at(&p, HALF_PI / 2, 2); /* not yet: still the evaluated matrices */
    marey_player_update_model(&p);
    assert_arm_at(&p, HALF_PI, 2);
    marey_player_reset(&p);
    marey_asset_free(a);
}

/* A clip that does not fit the asset (a track on a joint it lacks, a WEIGHTS track on a
 * joint without targets) is reported, and its other tracks still play. A clip with more
 * tracks than any of the asset's (so more than the player has cursors) plays without
 * cursors, with the same result. */
static void test_clip_from_elsewhere(void **state)
{
    (void)state;
    marey_asset *a = make_asset(NULL);
    marey_player p;
    assert_int_equal(marey_player_init(&p, a, NULL, NULL), MAREY_OK);
    marey_clip c = a->clips[TURN];
    marey_track tracks[5];
    memcpy(tracks, c.tracks, 3 * sizeof *tracks);
    tracks[3] = tracks[1];
    tracks[3].joint = a->skeleton.joint_count; /* no such joint */
    tracks[4] = tracks[2];
    tracks[4].joint = a->nodes[ROOT].joint; /* ROOT has no mesh */
    c.tracks = tracks;
    c.track_count = 5;
    assert_int_equal(marey_player_evaluate(&p, &c, 1, MAREY_CLIP_CLAMP), MAREY_ERROR_INVALID_DATA);
    assert_turn_at(&p, 1);
    /* the same tracks, all valid, more than the cursors */
    tracks[3] = tracks[1];
    tracks[4] = tracks[0];
    assert_int_equal(marey_player_evaluate(&p, &c, 0.5f, MAREY_CLIP_CLAMP), MAREY_OK);
    assert_turn_at(&p, 0.5);
    marey_player_reset(&p);
    marey_asset_free(a);
}

static void test_empty_asset(void **state)
{
    (void)state;
    marey_asset *a = marey_asset_create(NULL);
    assert_non_null(a);
    marey_player p;
    assert_int_equal(marey_player_init(&p, a, NULL, NULL), MAREY_OK);
    assert_int_equal(p.morph.count, 0);
    assert_int_equal(marey_player_evaluate(&p, NULL, 1, MAREY_CLIP_LOOP), MAREY_OK);
    assert_null(marey_player_node_weights(&p, 0));
    marey_player_reset(&p);
    marey_asset_free(a);
}

static void test_init_rejects_no_asset(void **state)
{
    (void)state;
    marey_player p;
    memset(&p, 0xab, sizeof p);
    marey_error e = {0};
    assert_int_equal(marey_player_init(&p, NULL, NULL, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(e.result, MAREY_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(e.message, "asset"));
    assert_null(p.asset);
    assert_null(p.pose);
    marey_player_reset(&p); /* a failed init leaves a player that frees */
    marey_player_reset(NULL);
    assert_int_equal(marey_player_init(&p, NULL, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
}

/* An allocator that counts live bytes and fails the allocation numbered `fail_at`. */
typedef struct counting {
    long live, calls, fail_at;
} counting;

static void *c_alloc(void *user, size_t size)
{
    counting *c = user;
    if (++c->calls == c->fail_at) return NULL;
    c->live += (long)size;
    return malloc(size);
}

static void *c_realloc(void *user, void *ptr, size_t old_size, size_t new_size)
{
    counting *c = user;
    if (++c->calls == c->fail_at) return NULL;
    c->live += (long)new_size - (long)old_size;
    return realloc(ptr, new_size);
}

static void c_free(void *user, void *ptr, size_t size)
{
    counting *c = user;
    if (ptr) c->live -= (long)size;
    free(ptr);
}

/* Every allocation goes through the player's allocator and is given back by
 * marey_player_reset with the size it had; each allocation failing in turn gives
 * OUT_OF_MEMORY and leaks nothing. */
static void test_allocator_and_failures(void **state)
{
    (void)state;
    marey_asset *a = make_asset(NULL);
    counting c = {0, 0, 0};
    marey_allocator al = {c_alloc, c_realloc, c_free, &c};
    marey_player p;
    assert_int_equal(marey_player_init(&p, a, &al, NULL), MAREY_OK);
    long allocations = c.calls;
    assert_true(allocations > 0);
    assert_true(c.live > 0);
    assert_int_equal(marey_player_evaluate(&p, &a->clips[TURN], 0.5f, MAREY_CLIP_LOOP), MAREY_OK);
    assert_int_equal(c.calls, allocations); /* playing allocates nothing */
    marey_player_reset(&p);
    assert_int_equal(c.live, 0);
    for (long k = 1; k <= allocations; k++) {
        c = (counting){0, 0, k};
        marey_error e = {0};
        assert_int_equal(marey_player_init(&p, a, &al, &e), MAREY_ERROR_OUT_OF_MEMORY);
        assert_true(e.message[0] != 0);
        assert_int_equal(c.live, 0);
        assert_null(p.pose);
    }
    marey_asset_free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_init_gives_rest_pose_and_default_weights),
        cmocka_unit_test(test_clamp_and_loop),
        cmocka_unit_test(test_any_order_of_times),
        cmocka_unit_test(test_switching_clips),
        cmocka_unit_test(test_zero_length_clip),
        cmocka_unit_test(test_huge_and_non_finite_times),
        cmocka_unit_test(test_update_model_after_editing_the_pose),
        cmocka_unit_test(test_clip_from_elsewhere),
        cmocka_unit_test(test_empty_asset),
        cmocka_unit_test(test_init_rejects_no_asset),
        cmocka_unit_test(test_allocator_and_failures),
    };
    return marey_test_run(tests, NULL, NULL);
}
