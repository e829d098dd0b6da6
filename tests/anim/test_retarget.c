/* Retargeting (marey/retarget.h) between humanoids the test builds: a Mixamo-named source
 * in a T-pose with a walk made by two-bone IK (its feet truly planted during each stance),
 * and targets that differ from it in proportions (taller, other thigh/shin ratio, longer
 * arms), rest pose (A-pose: arms 45° down), bone rolls (every joint's rest rotation an
 * arbitrary one, the offsets expressed in it) and naming (Unreal names, or none at all so
 * that only the topology can tell).
 *
 * Checked against the test's own measurements (FK of the sampled source and result):
 *   - the roles and the map, joint by joint;
 *   - limb directions agree: mean cosine >= 0.98 over the mapped bones and frames;
 *   - root travel scales with the leg length (hips height ratio) within 5 %;
 *   - during the source's stances (known from how the walk was made), the result's feet
 *     slide less than 1 % of its leg length, and less than without contacts;
 *   - the rest pose of the source gives the target's rest directions when the reference
 *     poses agree (A_k = identity path), bad input, and allocation failures.
 *
 * Tolerances: the world-aligned transfer is exact up to float rounding of ~10 quaternion
 * products (1e-6 each), so with identical proportions directions agree to 1e-4; between
 * different proportions the bones' directions still agree exactly for the bones whose
 * chain is mapped joint to joint, and only IK (feet held in place) and the spine (mapped
 * 3 joints to 2) move them, which the 0.98 of the requirement bounds. */
#include "test_common.h"

#include "alloc_sweep.h"

#include "marey/kinematics.h"
#include "marey/retarget.h"

#include <stdlib.h>
#include <string.h>

enum {
    J_ROOT, J_HIPS, J_SPINE, J_CHEST, J_NECK, J_HEAD, J_HEAD_END,
    J_LSH, J_LUA, J_LLA, J_LHAND, J_LHAND_END,
    J_RSH, J_RUA, J_RLA, J_RHAND, J_RHAND_END,
    J_LUL, J_LLL, J_LFOOT, J_LTOE, J_LTOE_END,
    J_RUL, J_RLL, J_RFOOT, J_RTOE, J_RTOE_END,
    J_COUNT
};

static const int32_t parents[J_COUNT] = {
    -1, J_ROOT, J_HIPS, J_SPINE, J_CHEST, J_NECK, J_HEAD,
    J_CHEST, J_LSH, J_LUA, J_LLA, J_LHAND,
    J_CHEST, J_RSH, J_RUA, J_RLA, J_RHAND,
    J_HIPS, J_LUL, J_LLL, J_LFOOT, J_LTOE,
    J_HIPS, J_RUL, J_RLL, J_RFOOT, J_RTOE};

static const char *const mixamo_names[J_COUNT] = {
    "Armature", "mixamorig:Hips", "mixamorig:Spine", "mixamorig:Spine1", "mixamorig:Neck",
    "mixamorig:Head", "mixamorig:HeadTop_End",
    "mixamorig:LeftShoulder", "mixamorig:LeftArm", "mixamorig:LeftForeArm", "mixamorig:LeftHand",
    "mixamorig:LeftHandMiddle1",
    "mixamorig:RightShoulder", "mixamorig:RightArm", "mixamorig:RightForeArm", "mixamorig:RightHand",
    "mixamorig:RightHandMiddle1",
    "mixamorig:LeftUpLeg", "mixamorig:LeftLeg", "mixamorig:LeftFoot", "mixamorig:LeftToeBase",
    "mixamorig:LeftToe_End",
    "mixamorig:RightUpLeg", "mixamorig:RightLeg", "mixamorig:RightFoot", "mixamorig:RightToeBase",
    "mixamorig:RightToe_End"};

static const char *const unreal_names[J_COUNT] = {
    "root", "pelvis", "spine_01", "spine_02", "neck_01", "head", "head_end",
    "clavicle_l", "upperarm_l", "lowerarm_l", "hand_l", "middle_01_l",
    "clavicle_r", "upperarm_r", "lowerarm_r", "hand_r", "middle_01_r",
    "thigh_l", "calf_l", "foot_l", "ball_l", "ball_end_l",
    "thigh_r", "calf_r", "foot_r", "ball_r", "ball_end_r"};

typedef struct proportions {
    float hip_h, thigh, shin, ankle_h, hip_w, torso, shoulder_w, arm1, arm2, foot;
    bool a_pose;
    uint64_t roll_seed; /* 0: identity rest rotations */
} proportions;

typedef struct human {
    marey_skeleton s;
    int32_t parent_store[J_COUNT];
    char *name_store[J_COUNT];
    marey_transform rest[J_COUNT];
    marey_vec3 pos[J_COUNT];   /* rest world positions */
    marey_quat wrot[J_COUNT];  /* rest world rotations */
} human;

static float rnd(uint64_t *s)
{
    *s += 0x9E3779B97F4A7C15ull;
    uint64_t z = *s;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (float)((double)(z >> 11) / 9007199254740992.0);
}

/* World rest positions (Y up, facing +Z, left +X), then arbitrary world rest rotations
 * (the bone rolls), then the local rest transforms. */
static void make_human(human *h, const proportions *p, const char *const *names)
{
    memset(h, 0, sizeof *h);
    marey_vec3 *P = h->pos;
    float top = p->hip_h + p->torso;
    P[J_ROOT] = marey_vec3_make(0, 0, 0);
    P[J_HIPS] = marey_vec3_make(0, p->hip_h, 0);
    P[J_SPINE] = marey_vec3_make(0, p->hip_h + 0.15f * p->torso, -0.01f);
    P[J_CHEST] = marey_vec3_make(0, p->hip_h + 0.55f * p->torso, 0);
    P[J_NECK] = marey_vec3_make(0, top, 0);
    P[J_HEAD] = marey_vec3_make(0, top + 0.1f * p->torso, 0.01f);
    P[J_HEAD_END] = marey_vec3_make(0, top + 0.4f * p->torso, 0.01f);
    float c = p->a_pose ? 0.70710678f : 1, sdn = p->a_pose ? -0.70710678f : 0;
    for (int side = 0; side < 2; side++) {
        float sx = side ? -1.0f : 1.0f;
        int o = side ? J_RSH - J_LSH : 0;
        float sh_y = p->hip_h + 0.9f * p->torso;
        P[J_LSH + o] = marey_vec3_make(sx * 0.03f, sh_y, 0);
        marey_vec3 ua = marey_vec3_make(sx * p->shoulder_w, sh_y, 0);
        marey_vec3 d = marey_vec3_make(sx * c, sdn, 0);
        P[J_LUA + o] = ua;
        P[J_LLA + o] = marey_vec3_add(ua, marey_vec3_scale(d, p->arm1));
        P[J_LHAND + o] = marey_vec3_add(ua, marey_vec3_scale(d, p->arm1 + p->arm2));
        P[J_LHAND_END + o] = marey_vec3_add(ua, marey_vec3_scale(d, p->arm1 + p->arm2 + 0.08f));
        int l = side ? J_RUL - J_LUL : 0;
        float d_hip = p->hip_h - p->ankle_h - p->thigh - p->shin;
        P[J_LUL + l] = marey_vec3_make(sx * p->hip_w, p->hip_h - d_hip, 0);
        P[J_LLL + l] = marey_vec3_make(sx * p->hip_w, p->hip_h - d_hip - p->thigh, 0.01f);
        P[J_LFOOT + l] = marey_vec3_make(sx * p->hip_w, p->ankle_h, 0);
        P[J_LTOE + l] = marey_vec3_make(sx * p->hip_w, 0.3f * p->ankle_h, p->foot);
        P[J_LTOE_END + l] = marey_vec3_make(sx * p->hip_w, 0.3f * p->ankle_h, p->foot + 0.05f);
    }
    uint64_t seed = p->roll_seed;
    for (int i = 0; i < J_COUNT; i++) {
        h->wrot[i] = marey_quat_identity();
        if (seed) {
            marey_vec3 axis = marey_vec3_make(rnd(&seed) - 0.5f, rnd(&seed) - 0.5f, rnd(&seed) - 0.5f);
            h->wrot[i] = marey_quat_from_axis_angle(axis, 3.0f * (rnd(&seed) - 0.5f) * 2);
        }
    }
    for (int i = 0; i < J_COUNT; i++) {
        int32_t pa = parents[i];
        h->parent_store[i] = pa;
        h->name_store[i] = names ? (char *)names[i] : NULL;
        marey_transform t = marey_transform_identity();
        if (pa < 0) {
            t.translation = P[i];
            t.rotation = h->wrot[i];
        } else {
            marey_quat inv = marey_quat_conjugate(h->wrot[pa]);
            t.translation = marey_quat_rotate(inv, marey_vec3_sub(P[i], P[pa]));
            t.rotation = marey_quat_normalize(marey_quat_mul(inv, h->wrot[i]));
        }
        h->rest[i] = t;
    }
    h->s.joint_count = J_COUNT;
    h->s.parents = h->parent_store;
    h->s.names = names ? h->name_store : NULL;
    h->s.rest = h->rest;
}

static void world_of(const marey_skeleton *s, const marey_transform *local, marey_transform *world)
{
    for (uint32_t i = 0; i < s->joint_count; i++) {
        int32_t p = s->parents[i];
        world[i] = p < 0 ? local[i] : marey_transform_mul(world[p], local[i]);
    }
}

/* ---- the source walk ---------------------------------------------------------------------
 * Hips forward along +Z at SPEED (units/s), a cycle of PERIOD s: each foot stands still
 * for STANCE of the cycle and swings forward over the rest (smoothstep, lifted), the legs
 * solved by two-bone IK, the feet kept level; arms swing ±25° about the X axis. */
#define FRAMES 241
#define RATE 120.0f
#define PERIOD 1.0f
#define STANCE 0.6f
#define SPEED 0.55f

static float frac(float x) { return x - floorf(x); }

/* Where foot `side` is at time t, and whether it is in stance. */
static marey_vec3 foot_at(const human *h, int side, float t, bool *stance)
{
    float phase = t / PERIOD + (side ? 0.5f : 0.0f);
    float k = floorf(phase), ph = frac(phase);
    float x = h->pos[side ? J_RFOOT : J_LFOOT].x, y = h->pos[J_LFOOT].y;
    /* Mid-stance under the hips: the stance of cycle k is centred at (k + STANCE/2)·PERIOD
     * in the foot's own phase. */
    float offset = side ? 0.5f : 0.0f;
    float zk = SPEED * PERIOD * (k + STANCE / 2 - offset);
    *stance = ph < STANCE;
    if (ph < STANCE) return marey_vec3_make(x, y, zk);
    float s = (ph - STANCE) / (1 - STANCE);
    float e = s * s * (3 - 2 * s);
    float z = zk + SPEED * PERIOD * e;
    return marey_vec3_make(x, y + 0.06f * sinf(3.14159265f * s), z);
}

typedef struct walk {
    float times[FRAMES];
    float hips[FRAMES * 3];
    float rot[J_COUNT][FRAMES * 4];
    marey_track tracks[J_COUNT + 1];
    marey_clip clip;
} walk;

static void make_walk(const human *h, walk *w)
{
    memset(w, 0, sizeof *w);
    marey_transform pose[J_COUNT], world[J_COUNT];
    for (int f = 0; f < FRAMES; f++) {
        float t = (float)f / RATE;
        w->times[f] = t;
        memcpy(pose, h->rest, sizeof pose);
        float bob = 0.01f * cosf(4 * 3.14159265f * t / PERIOD);
        pose[J_HIPS].translation = marey_vec3_make(0, h->pos[J_HIPS].y - 0.05f + bob, SPEED * t);
        /* Arms: a world-aligned swing about X, local = W_parent_rest⁻¹ · R · W_rest. */
        for (int side = 0; side < 2; side++) {
            int j = side ? J_RUA : J_LUA;
            float a = 0.45f * sinf(2 * 3.14159265f * t / PERIOD + (side ? 0.0f : 3.14159265f));
            marey_quat R = marey_quat_from_axis_angle(marey_vec3_make(1, 0, 0), a);
            pose[j].rotation = marey_quat_normalize(
                marey_quat_mul(marey_quat_conjugate(h->wrot[parents[j]]), marey_quat_mul(R, h->wrot[j])));
        }
        for (int side = 0; side < 2; side++) {
            int a = side ? J_RUL : J_LUL, b = a + 1, c = a + 2;
            bool st;
            marey_vec3 target = foot_at(h, side, t, &st);
            marey_vec3 pole = marey_vec3_add(h->pos[b], marey_vec3_make(0, 0, 1 + SPEED * t));
            world_of(&h->s, pose, world);
            pole = marey_vec3_make(world[b].translation.x, world[b].translation.y, world[b].translation.z + 1);
            assert_true(marey_ik_two_bone_pose(&h->s, pose, NULL, (uint32_t)a, (uint32_t)b, (uint32_t)c, target, &pole,
                                               0) == MAREY_OK);
            /* Feet level: their rest world rotation. */
            world_of(&h->s, pose, world);
            pose[c].rotation = marey_quat_normalize(marey_quat_mul(marey_quat_conjugate(world[b].rotation), h->wrot[c]));
        }
        w->hips[f * 3] = pose[J_HIPS].translation.x, w->hips[f * 3 + 1] = pose[J_HIPS].translation.y;
        w->hips[f * 3 + 2] = pose[J_HIPS].translation.z;
        for (int j = 0; j < J_COUNT; j++) {
            float *v = &w->rot[j][f * 4];
            v[0] = pose[j].rotation.x, v[1] = pose[j].rotation.y, v[2] = pose[j].rotation.z, v[3] = pose[j].rotation.w;
        }
    }
    uint32_t n = 0;
    w->tracks[n].joint = J_HIPS, w->tracks[n].path = MAREY_TRACK_TRANSLATION, w->tracks[n].curve.dim = 3;
    w->tracks[n++].curve.values = w->hips;
    for (int j = J_HIPS; j < J_COUNT; j++) {
        marey_curve_quat_make_continuous(w->rot[j], FRAMES);
        w->tracks[n].joint = (uint32_t)j, w->tracks[n].path = MAREY_TRACK_ROTATION;
        w->tracks[n].curve.type = MAREY_CURVE_QUAT, w->tracks[n].curve.dim = 4;
        w->tracks[n++].curve.values = w->rot[j];
    }
    for (uint32_t i = 0; i < n; i++) {
        w->tracks[i].curve.key_count = FRAMES;
        w->tracks[i].curve.times = w->times;
        w->tracks[i].curve.interp = MAREY_INTERP_LINEAR;
    }
    w->clip.name = "walk";
    w->clip.duration = w->times[FRAMES - 1];
    w->clip.track_count = n;
    w->clip.tracks = w->tracks;
}

static const proportions source_props = {0.95f, 0.42f, 0.40f, 0.08f, 0.09f, 0.55f, 0.18f, 0.28f, 0.25f, 0.14f,
                                         false, 0};
/* Taller, another thigh/shin ratio, longer arms, an A-pose and bone rolls. */
static const proportions target_props = {1.50f, 0.60f, 0.72f, 0.10f, 0.13f, 0.80f, 0.25f, 0.50f, 0.42f, 0.20f,
                                         true, 12345};

/* The bones compared: (joint, next joint) along the limbs and the spine. */
static const int bones[][2] = {{J_LUA, J_LLA}, {J_LLA, J_LHAND}, {J_RUA, J_RLA}, {J_RLA, J_RHAND},
                               {J_LUL, J_LLL}, {J_LLL, J_LFOOT}, {J_RUL, J_RLL}, {J_RLL, J_RFOOT},
                               {J_LFOOT, J_LTOE}, {J_RFOOT, J_RTOE}, {J_SPINE, J_CHEST}, {J_NECK, J_HEAD}};

typedef struct measures {
    double mean_cos, min_cos;
    double src_travel, dst_travel;
    double worst_slide; /* over the stances, in target units */
} measures;

/* Samples both clips at the source's frames and measures directions, travel and slide. */
static void measure(const human *src, const marey_clip *sc, const human *dst, const marey_clip *dc, measures *m)
{
    marey_transform sl[J_COUNT], sw[J_COUNT], dl[J_COUNT], dw[J_COUNT];
    double sum = 0;
    uint32_t count = 0;
    m->min_cos = 1;
    m->worst_slide = 0;
    marey_vec3 s0 = {0, 0, 0}, d0 = {0, 0, 0}, s1 = s0, d1 = d0;
    marey_vec3 stance_start[2] = {{0, 0, 0}, {0, 0, 0}};
    bool was[2] = {false, false};
    for (int f = 0; f < FRAMES; f++) {
        float t = (float)f / RATE;
        memcpy(sl, src->rest, sizeof sl);
        memcpy(dl, dst->rest, sizeof dl);
        marey_clip_sample(sc, t, MAREY_CLIP_CLAMP, NULL, sl, J_COUNT, NULL);
        marey_clip_sample(dc, t, MAREY_CLIP_CLAMP, NULL, dl, J_COUNT, NULL);
        world_of(&src->s, sl, sw);
        world_of(&dst->s, dl, dw);
        for (size_t b = 0; b < sizeof bones / sizeof bones[0]; b++) {
            marey_vec3 a = marey_vec3_normalize(marey_vec3_sub(sw[bones[b][1]].translation, sw[bones[b][0]].translation));
            marey_vec3 d = marey_vec3_normalize(marey_vec3_sub(dw[bones[b][1]].translation, dw[bones[b][0]].translation));
            double c = marey_vec3_dot(a, d);
            sum += c, count++;
            if (c < m->min_cos) m->min_cos = c;
        }
        marey_vec3 sh = sw[J_HIPS].translation, dh = dw[J_HIPS].translation;
        sh.y = dh.y = 0;
        if (f == 0) s0 = sh, d0 = dh;
        s1 = sh, d1 = dh;
        /* Stances, shrunk by 3 frames at each end (the contact detection's margin). */
        for (int side = 0; side < 2; side++) {
            bool st0, st1, st2;
            foot_at(src, side, t, &st0);
            foot_at(src, side, t - 3 / RATE, &st1);
            foot_at(src, side, t + 3 / RATE, &st2);
            bool in = st0 && st1 && st2 && f >= 3 && f < FRAMES - 3;
            marey_vec3 p = dw[side ? J_RFOOT : J_LFOOT].translation;
            p.y = 0;
            if (in && !was[side]) stance_start[side] = p;
            if (in) {
                double sl2 = marey_vec3_distance(p, stance_start[side]);
                if (sl2 > m->worst_slide) m->worst_slide = sl2;
            }
            was[side] = in;
        }
    }
    m->mean_cos = sum / count;
    m->src_travel = marey_vec3_distance(s0, s1);
    m->dst_travel = marey_vec3_distance(d0, d1);
}

typedef struct fixture {
    human src, dst;
    walk w;
} fixture;

static fixture *fix_new(const char *const *target_names)
{
    fixture *x = calloc(1, sizeof *x);
    assert_non_null(x);
    make_human(&x->src, &source_props, mixamo_names);
    make_human(&x->dst, &target_props, target_names);
    make_walk(&x->src, &x->w);
    return x;
}

static void check_map(const marey_retarget_map *map, marey_retarget_match how)
{
    static const int pairs[] = {J_HIPS, J_LUA, J_LLA, J_LHAND, J_RUA, J_RLA, J_RHAND, J_LUL, J_LLL, J_LFOOT,
                                J_LTOE, J_RUL, J_RLL, J_RFOOT, J_RTOE, J_HEAD, J_NECK, J_SPINE, J_CHEST};
    for (size_t i = 0; i < sizeof pairs / sizeof pairs[0]; i++) {
        int j = pairs[i];
        if (map->source[j] != j) fail_msg("target joint %d follows source joint %d", j, map->source[j]);
        assert_int_equal(map->how[j], how);
    }
    /* Helpers and end sites keep their rest. */
    assert_int_equal(map->source[J_ROOT], -1);
    assert_int_equal(map->source[J_HEAD_END], -1);
    assert_int_equal(map->source[J_LHAND_END], -1);
    assert_int_equal(map->source[J_LTOE_END], -1);
}

static void run_and_check(fixture *x, marey_retarget_match how)
{
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_retarget_map map;
    marey_error err = {0};
    assert_int_equal(marey_retarget_map_auto(&x->src.s, &x->dst.s, &arena, &map, &err), MAREY_OK);
    check_map(&map, how);
    marey_clip out, out_free;
    marey_retarget_report rep, rep_free;
    assert_int_equal(marey_retarget_clip(&x->src.s, &x->w.clip, &x->dst.s, &map, NULL, &arena, &out, &rep, &err),
                     MAREY_OK);
    marey_retarget_options o = {.no_foot_contacts = true};
    assert_int_equal(marey_retarget_clip(&x->src.s, &x->w.clip, &x->dst.s, &map, &o, &arena, &out_free, &rep_free,
                                         &err),
                     MAREY_OK);
    assert_int_equal(marey_clip_validate(&out, J_COUNT, NULL, &err), MAREY_OK);
    assert_int_equal(rep.frame_count, FRAMES);
    measures m, mf;
    measure(&x->src, &x->w.clip, &x->dst, &out, &m);
    measure(&x->src, &x->w.clip, &x->dst, &out_free, &mf);
    /* Leg length: the hips' height above the lowest joint of each rest pose (0.3·ankle). */
    double ratio = (target_props.hip_h - 0.3 * target_props.ankle_h) / (source_props.hip_h - 0.3 * source_props.ankle_h);
    print_message("mean cosine %.5f (least %.4f; without contacts %.5f), travel ratio %.4f for legs %.4f, "
                  "foot slide %.5f%% of the leg (without contacts %.3f%%), %u contacts, penetration %.5f%%\n",
                  m.mean_cos, m.min_cos, mf.mean_cos, m.dst_travel / m.src_travel, ratio,
                  100 * m.worst_slide / rep.target_leg_length, 100 * mf.worst_slide / rep.target_leg_length,
                  rep.contact_count, 100.0 * rep.worst_penetration / rep.target_leg_length);
    assert_true(m.mean_cos >= 0.98);
    assert_true(mf.mean_cos >= 0.98);
    assert_true(fabs(m.dst_travel / m.src_travel / ratio - 1) < 0.05);
    assert_true(fabs(rep.scale / ratio - 1) < 1e-4);
    assert_true(m.worst_slide < 0.01 * rep.target_leg_length);
    assert_true(m.worst_slide <= mf.worst_slide);
    /* Two stances per foot in two seconds, every one found. */
    assert_true(rep.contact_count >= 4);
    assert_true(rep.result_foot_slide < 0.01f);
    assert_true(rep.mean_cosine >= 0.98f);
    assert_int_equal(rep.unreachable_frames, 0);
    /* The feet stay on the target's floor: the toes go below it by less than 1 % of the
     * leg (the walk's feet are level, their toes at the rest height throughout). */
    assert_true(rep.worst_penetration < 0.01f * rep.target_leg_length);
    marey_arena_reset(&arena);
}

static void test_mixamo_to_unreal_a_pose(void **state)
{
    (void)state;
    fixture *x = fix_new(unreal_names);
    run_and_check(x, MAREY_RETARGET_MATCH_NAME);
    free(x);
}

static void test_mixamo_to_unnamed_by_topology(void **state)
{
    (void)state;
    fixture *x = fix_new(NULL);
    run_and_check(x, MAREY_RETARGET_MATCH_TOPOLOGY);
    free(x);
}

/* Same skeleton on both sides: the motion comes back joint for joint. */
static void test_identity_retarget(void **state)
{
    (void)state;
    fixture *x = fix_new(mixamo_names);
    make_human(&x->dst, &source_props, mixamo_names);
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_retarget_map map;
    assert_int_equal(marey_retarget_map_auto(&x->src.s, &x->dst.s, &arena, &map, NULL), MAREY_OK);
    marey_retarget_options o = {.no_foot_contacts = true};
    marey_clip out;
    assert_int_equal(marey_retarget_clip(&x->src.s, &x->w.clip, &x->dst.s, &map, &o, &arena, &out, NULL, NULL),
                     MAREY_OK);
    marey_transform a[J_COUNT], b[J_COUNT], aw[J_COUNT], bw[J_COUNT];
    for (int f = 0; f < FRAMES; f += 7) {
        memcpy(a, x->src.rest, sizeof a);
        memcpy(b, x->src.rest, sizeof b);
        marey_clip_sample(&x->w.clip, (float)f / RATE, MAREY_CLIP_CLAMP, NULL, a, J_COUNT, NULL);
        marey_clip_sample(&out, (float)f / RATE, MAREY_CLIP_CLAMP, NULL, b, J_COUNT, NULL);
        world_of(&x->src.s, a, aw);
        world_of(&x->src.s, b, bw);
        for (int j = 0; j < J_COUNT; j++)
            assert_true(marey_vec3_distance(aw[j].translation, bw[j].translation) < 1e-4f);
    }
    marey_arena_reset(&arena);
    free(x);
}

/* Hands: a source standing still but for a slow sway of the spine (its hands move at
 * under 0.13 units/s, below the 0.25 leg lengths per second of a contact): with
 * hand_contacts the target's hands are held (one contact each, over the whole clip) and
 * slide less than without. */
static void test_hand_contacts(void **state)
{
    (void)state;
    fixture *x = fix_new(unreal_names);
    walk *w = &x->w;
    for (int f = 0; f < FRAMES; f++) {
        w->hips[f * 3] = 0, w->hips[f * 3 + 1] = x->src.pos[J_HIPS].y, w->hips[f * 3 + 2] = 0;
        for (int j = J_HIPS; j < J_COUNT; j++) {
            marey_quat q = x->src.rest[j].rotation;
            if (j == J_LLA || j == J_RLA) {
                /* Elbows bent 70° forward (a straight arm cannot hold its hand still while
                 * the shoulder moves). */
                marey_quat R = marey_quat_from_axis_angle(marey_vec3_make(0, 1, 0), j == J_LLA ? -1.22f : 1.22f);
                q = marey_quat_normalize(marey_quat_mul(marey_quat_conjugate(x->src.wrot[j - 1]),
                                                        marey_quat_mul(R, x->src.wrot[j])));
            }
            if (j == J_SPINE)
                q = marey_quat_normalize(marey_quat_mul(
                    q, marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 0.05f * sinf(3.14159265f * (float)f / RATE))));
            float *v = &w->rot[j][f * 4];
            v[0] = q.x, v[1] = q.y, v[2] = q.z, v[3] = q.w;
        }
    }
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_retarget_map map;
    assert_int_equal(marey_retarget_map_auto(&x->src.s, &x->dst.s, &arena, &map, NULL), MAREY_OK);
    marey_retarget_options with = {.hand_contacts = true}, without = {0};
    marey_clip a, b;
    marey_retarget_report ra, rb;
    assert_int_equal(marey_retarget_clip(&x->src.s, &w->clip, &x->dst.s, &map, &with, &arena, &a, &ra, NULL), MAREY_OK);
    assert_int_equal(marey_retarget_clip(&x->src.s, &w->clip, &x->dst.s, &map, &without, &arena, &b, &rb, NULL),
                     MAREY_OK);
    uint32_t hands = 0;
    for (uint32_t i = 0; i < ra.contact_count; i++) {
        const marey_retarget_contact *c = &ra.contacts[i];
        if (c->limb < MAREY_RETARGET_LIMB_LEFT_HAND) continue;
        hands++;
        assert_int_equal(c->first, 0);
        assert_int_equal(c->last, FRAMES - 1);
        print_message("hand contact %u..%u: source slide %.5f, result %.5f (leg %.3f)\n", c->first, c->last,
                      (double)c->source_slide, (double)c->result_slide, (double)ra.target_leg_length);
        assert_true(c->source_slide > 0.01f);
        assert_true(c->result_slide < 1e-3f * ra.target_leg_length);
    }
    assert_int_equal(hands, 2);
    for (uint32_t i = 0; i < rb.contact_count; i++) assert_true(rb.contacts[i].limb < MAREY_RETARGET_LIMB_LEFT_HAND);
    marey_arena_reset(&arena);
    free(x);
}

/* Names of the conventions, one per role. */
static void test_name_conventions(void **state)
{
    (void)state;
    static const struct { const char *name; marey_retarget_role role; } cases[] = {
        {"mixamorig:LeftUpLeg", MAREY_RETARGET_ROLE_LEFT_UPPER_LEG}, {"LeftUpLeg", MAREY_RETARGET_ROLE_LEFT_UPPER_LEG},
        {"thigh_r", MAREY_RETARGET_ROLE_RIGHT_UPPER_LEG},           {"J_Bip_L_LowerLeg", MAREY_RETARGET_ROLE_LEFT_LOWER_LEG},
        {"leftUpperArm", MAREY_RETARGET_ROLE_LEFT_UPPER_ARM},        {"rhumerus", MAREY_RETARGET_ROLE_RIGHT_UPPER_ARM},
        {"lfemur", MAREY_RETARGET_ROLE_LEFT_UPPER_LEG},              {"ltibia", MAREY_RETARGET_ROLE_LEFT_LOWER_LEG},
        {"Bip01 L Calf", MAREY_RETARGET_ROLE_LEFT_LOWER_LEG},        {"RightForeArm", MAREY_RETARGET_ROLE_RIGHT_LOWER_ARM},
        {"lowerarm_l", MAREY_RETARGET_ROLE_LEFT_LOWER_ARM},          {"LeftCollar", MAREY_RETARGET_ROLE_LEFT_SHOULDER},
        {"foot.L", MAREY_RETARGET_ROLE_LEFT_FOOT},                   {"RightToeBase", MAREY_RETARGET_ROLE_RIGHT_TOES},
        {"ball_l", MAREY_RETARGET_ROLE_LEFT_TOES},                   {"pelvis", MAREY_RETARGET_ROLE_HIPS},
        {"LowLeg_R", MAREY_RETARGET_ROLE_RIGHT_LOWER_LEG},           {"L_Wrist", MAREY_RETARGET_ROLE_LEFT_HAND},
    };
    /* One joint per name, each its own root: the role comes from the name alone. */
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        int32_t par[1] = {-1};
        char *nm[1] = {(char *)cases[i].name};
        marey_transform rest[1] = {marey_transform_identity()};
        marey_skeleton s = {1, par, nm, rest, NULL};
        marey_arena arena;
        marey_arena_init(&arena, NULL, 0);
        marey_retarget_roles r;
        assert_int_equal(marey_retarget_roles_find(&s, &arena, &r, NULL), MAREY_OK);
        if (r.role[0] != cases[i].role && !(cases[i].role == MAREY_RETARGET_ROLE_HIPS && r.role[0] == 0))
            fail_msg("'%s' is %s, not %s", cases[i].name, marey_retarget_role_name(r.role[0]),
                     marey_retarget_role_name(cases[i].role));
        marey_arena_reset(&arena);
    }
}

/* Bad input: no humanoid (a chain), a clip shorter than a frame, a map without hips,
 * dirty options. */
static void test_bad_input(void **state)
{
    (void)state;
    fixture *x = fix_new(unreal_names);
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_error err = {0};
    int32_t par[4] = {-1, 0, 1, 2};
    char *nm[4] = {"a", "b", "c", "d"};
    marey_transform rest[4];
    for (int i = 0; i < 4; i++) rest[i] = marey_transform_identity(), rest[i].translation.y = 1;
    marey_skeleton chain = {4, par, nm, rest, NULL};
    marey_retarget_map map;
    assert_int_equal(marey_retarget_map_auto(&x->src.s, &chain, &arena, &map, &err), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(err.message, "no humanoid found in the target skeleton: missing hips"));
    assert_non_null(strstr(err.message, "right foot"));
    /* The map is filled as far as it goes; its check refuses it. */
    assert_non_null(map.source);
    assert_int_equal(marey_retarget_map_check(&map, &x->src.s, &chain, &err), MAREY_ERROR_INVALID_DATA);

    assert_int_equal(marey_retarget_map_auto(&x->src.s, &x->dst.s, &arena, &map, &err), MAREY_OK);
    marey_clip c = x->w.clip, out;
    c.duration = 0.004f; /* under one frame at 120 Hz */
    assert_int_equal(marey_retarget_clip(&x->src.s, &c, &x->dst.s, &map, NULL, &arena, &out, NULL, &err),
                     MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(err.message, "shorter than one frame"));
    marey_retarget_options dirty;
    memset(&dirty, 0xff, sizeof dirty);
    assert_int_equal(marey_retarget_clip(&x->src.s, &x->w.clip, &x->dst.s, &map, &dirty, &arena, &out, NULL, &err),
                     MAREY_ERROR_INVALID_ARGUMENT);
    /* Unmapping the hips makes the map unusable. */
    assert_int_equal(marey_retarget_map_set(&map, &x->src.s, J_HIPS, -1), MAREY_OK);
    assert_int_equal(marey_retarget_clip(&x->src.s, &x->w.clip, &x->dst.s, &map, NULL, &arena, &out, NULL, &err),
                     MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(err.message, "hips"));
    assert_int_equal(marey_retarget_map_set(&map, &x->src.s, J_COUNT, 0), MAREY_ERROR_INVALID_ARGUMENT);
    /* Set by hand, the role follows the source. */
    assert_int_equal(marey_retarget_map_set(&map, &x->src.s, J_HIPS, J_HIPS), MAREY_OK);
    assert_int_equal(map.how[J_HIPS], MAREY_RETARGET_MATCH_MAP);
    assert_int_equal(map.target_roles.joint[MAREY_RETARGET_ROLE_HIPS], J_HIPS);
    marey_arena_reset(&arena);
    free(x);
}

/* Every allocation failure is reported and leaks nothing. */
static fixture *sweep_fixture;
static marey_result sweep_call(void *user, const marey_allocator *al, marey_error *err)
{
    (void)user;
    marey_arena arena;
    marey_arena_init(&arena, al, 0);
    marey_retarget_map map;
    marey_result r = marey_retarget_map_auto(&sweep_fixture->src.s, &sweep_fixture->dst.s, &arena, &map, err);
    marey_clip out;
    marey_retarget_report rep;
    if (r == MAREY_OK)
        r = marey_retarget_clip(&sweep_fixture->src.s, &sweep_fixture->w.clip, &sweep_fixture->dst.s, &map, NULL,
                                &arena, &out, &rep, err);
    marey_arena_reset(&arena);
    return r;
}

static void test_allocation_failures(void **state)
{
    (void)state;
    sweep_fixture = fix_new(unreal_names);
    marey_test_alloc_sweep("retarget", sweep_call, NULL, NULL);
    free(sweep_fixture);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mixamo_to_unreal_a_pose),
        cmocka_unit_test(test_mixamo_to_unnamed_by_topology),
        cmocka_unit_test(test_identity_retarget),
        cmocka_unit_test(test_hand_contacts),
        cmocka_unit_test(test_name_conventions),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_allocation_failures),
    };
    return marey_test_run(tests, NULL, NULL);
}
