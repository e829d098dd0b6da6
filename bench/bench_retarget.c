/* marey-bench retarget [--json] [--reps N]: marey_retarget_clip on a 65-joint humanoid.
 *
 * Two generated characters (hips, three spine joints, two neck joints, head with jaw and eyes,
 * shoulders, arms with twist bones, hands with five three-joint fingers, legs with twist
 * bones, feet, toes: 65 joints, 19 of them with a humanoid role), the source Mixamo-named in a T-pose, the target in an A-pose with
 * other proportions and arbitrary bone rolls; a one-second source clip at 120 Hz with a
 * rotation track on every joint and a hips translation track.
 *
 * Cases, each the median of --reps runs (default 15):
 *   - retarget time per second of 120 Hz motion, foot contacts off; the baseline, measured
 *     in the same run, is what any retargeter must do at least: sample the source clip and
 *     run forward kinematics of both skeletons at every frame (marey_clip_sample and
 *     marey_fk_local_to_model);
 *   - the same with foot contacts held on every frame (contact thresholds raised so both
 *     feet are in contact throughout: the worst case), and the contact cost per frame (the
 *     difference over the 121 frames) against one marey_ik_two_bone_solve call. */
#include "bench.h"

#include "marey/kinematics.h"
#include "marey/retarget.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NJ 65
#define FRAMES 121

typedef struct character {
    marey_skeleton s;
    int32_t parents[NJ];
    char *names[NJ];
    char name_store[NJ][64];
    marey_transform rest[NJ];
} character;

static uint32_t add(character *c, uint32_t *n, int32_t parent, const char *name, marey_vec3 world,
                    marey_vec3 *pos)
{
    uint32_t i = (*n)++;
    c->parents[i] = parent;
    snprintf(c->name_store[i], sizeof c->name_store[i], "mixamorig:%s", name);
    c->names[i] = c->name_store[i];
    pos[i] = world;
    return i;
}

static void make_character(character *c, float h, bool a_pose, unsigned roll_seed)
{
    memset(c, 0, sizeof *c);
    marey_vec3 pos[NJ];
    uint32_t n = 0;
    float torso = 0.58f * h, ca = a_pose ? 0.7071f : 1, sa = a_pose ? -0.7071f : 0;
    uint32_t hips = add(c, &n, -1, "Hips", marey_vec3_make(0, h, 0), pos);
    uint32_t sp = add(c, &n, (int32_t)hips, "Spine", marey_vec3_make(0, h + 0.15f * torso, 0), pos);
    uint32_t s1 = add(c, &n, (int32_t)sp, "Spine1", marey_vec3_make(0, h + 0.4f * torso, 0), pos);
    uint32_t ch = add(c, &n, (int32_t)s1, "Spine2", marey_vec3_make(0, h + 0.65f * torso, 0), pos);
    uint32_t nk = add(c, &n, (int32_t)ch, "Neck", marey_vec3_make(0, h + torso, 0), pos);
    uint32_t n1 = add(c, &n, (int32_t)nk, "Neck1", marey_vec3_make(0, h + 1.05f * torso, 0), pos);
    uint32_t hd = add(c, &n, (int32_t)n1, "Head", marey_vec3_make(0, h + 1.1f * torso, 0), pos);
    add(c, &n, (int32_t)hd, "HeadTop_End", marey_vec3_make(0, h + 1.4f * torso, 0), pos);
    add(c, &n, (int32_t)hd, "Jaw", marey_vec3_make(0, h + 1.12f * torso, 0.05f * h), pos);
    add(c, &n, (int32_t)hd, "LeftEye", marey_vec3_make(0.03f * h, h + 1.2f * torso, 0.06f * h), pos);
    add(c, &n, (int32_t)hd, "RightEye", marey_vec3_make(-0.03f * h, h + 1.2f * torso, 0.06f * h), pos);
    static const char *const fingers[5] = {"Thumb", "Index", "Middle", "Ring", "Pinky"};
    for (int side = 0; side < 2; side++) {
        float sx = side ? -1.0f : 1.0f;
        const char *S = side ? "Right" : "Left";
        char nm[40];
        float y = h + 0.9f * torso;
        snprintf(nm, sizeof nm, "%sShoulder", S);
        uint32_t shj = add(c, &n, (int32_t)ch, nm, marey_vec3_make(sx * 0.03f * h, y, 0), pos);
        marey_vec3 ua = marey_vec3_make(sx * 0.19f * h, y, 0), d = marey_vec3_make(sx * ca, sa, 0);
        snprintf(nm, sizeof nm, "%sArm", S);
        uint32_t uaj = add(c, &n, (int32_t)shj, nm, ua, pos);
        snprintf(nm, sizeof nm, "%sArmTwist", S);
        add(c, &n, (int32_t)uaj, nm, marey_vec3_add(ua, marey_vec3_scale(d, 0.15f * h)), pos);
        snprintf(nm, sizeof nm, "%sForeArm", S);
        uint32_t laj = add(c, &n, (int32_t)uaj, nm, marey_vec3_add(ua, marey_vec3_scale(d, 0.3f * h)), pos);
        snprintf(nm, sizeof nm, "%sHand", S);
        marey_vec3 hp = marey_vec3_add(ua, marey_vec3_scale(d, 0.57f * h));
        uint32_t hj = add(c, &n, (int32_t)laj, nm, hp, pos);
        for (int f = 0; f < 5; f++) {
            int32_t p = (int32_t)hj;
            for (int k = 1; k <= 3; k++) {
                snprintf(nm, sizeof nm, "%sHand%s%d", S, fingers[f], k);
                marey_vec3 fp = marey_vec3_add(hp, marey_vec3_scale(d, 0.03f * h * (float)k));
                fp.z += 0.012f * h * (float)(f - 2);
                p = (int32_t)add(c, &n, p, nm, fp, pos);
            }
        }
        float x = sx * 0.1f * h;
        snprintf(nm, sizeof nm, "%sUpLeg", S);
        uint32_t ul = add(c, &n, (int32_t)hips, nm, marey_vec3_make(x, 0.95f * h, 0), pos);
        snprintf(nm, sizeof nm, "%sUpLegTwist", S);
        add(c, &n, (int32_t)ul, nm, marey_vec3_make(x, 0.73f * h, 0), pos);
        snprintf(nm, sizeof nm, "%sLeg", S);
        uint32_t ll = add(c, &n, (int32_t)ul, nm, marey_vec3_make(x, 0.5f * h, 0.01f * h), pos);
        snprintf(nm, sizeof nm, "%sLegTwist", S);
        add(c, &n, (int32_t)ll, nm, marey_vec3_make(x, 0.3f * h, 0.005f * h), pos);
        snprintf(nm, sizeof nm, "%sFoot", S);
        uint32_t ft = add(c, &n, (int32_t)ll, nm, marey_vec3_make(x, 0.085f * h, 0), pos);
        snprintf(nm, sizeof nm, "%sToeBase", S);
        uint32_t toe = add(c, &n, (int32_t)ft, nm, marey_vec3_make(x, 0.025f * h, 0.15f * h), pos);
        snprintf(nm, sizeof nm, "%sToe_End", S);
        add(c, &n, (int32_t)toe, nm, marey_vec3_make(x, 0.025f * h, 0.2f * h), pos);
    }
    /* n == 11 + 2·(5 + 15 + 7) = 65. Rest rotations: arbitrary rolls. */
    marey_quat w[NJ];
    srand(roll_seed);
    for (uint32_t i = 0; i < n; i++) {
        w[i] = marey_quat_identity();
        if (roll_seed)
            w[i] = marey_quat_from_axis_angle(marey_vec3_make((float)rand() / RAND_MAX - 0.5f,
                                                              (float)rand() / RAND_MAX - 0.5f,
                                                              (float)rand() / RAND_MAX - 0.5f),
                                              6.0f * ((float)rand() / RAND_MAX - 0.5f));
    }
    for (uint32_t i = 0; i < n; i++) {
        marey_transform t = marey_transform_identity();
        int32_t p = c->parents[i];
        if (p < 0) {
            t.translation = pos[i], t.rotation = w[i];
        } else {
            marey_quat inv = marey_quat_conjugate(w[p]);
            t.translation = marey_quat_rotate(inv, marey_vec3_sub(pos[i], pos[p]));
            t.rotation = marey_quat_normalize(marey_quat_mul(inv, w[i]));
        }
        c->rest[i] = t;
    }
    c->s.joint_count = n;
    c->s.parents = c->parents;
    c->s.names = c->names;
    c->s.rest = c->rest;
}

typedef struct ctx {
    character src, dst;
    float times[FRAMES];
    float values[(NJ * 4 + 3) * FRAMES];
    marey_track tracks[NJ + 1];
    marey_clip clip;
    marey_retarget_map map;
    marey_arena map_arena;
    marey_retarget_options options;
    /* baseline scratch */
    marey_transform local[NJ];
    marey_mat4 model[NJ];
    /* two-bone case */
    marey_ik_two_bone tb;
} ctx;

static void run_retarget(void *p)
{
    ctx *c = p;
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_clip out;
    marey_retarget_report rep;
    marey_result r = marey_retarget_clip(&c->src.s, &c->clip, &c->dst.s, &c->map, &c->options, &arena, &out, &rep, NULL);
    if (r != MAREY_OK) {
        fprintf(stderr, "marey-bench retarget: marey_retarget_clip failed: %s\n", marey_result_string(r));
        exit(1);
    }
    marey_bench_sink += rep.mean_cosine;
    marey_arena_reset(&arena);
}

static void run_baseline(void *p)
{
    ctx *c = p;
    for (int f = 0; f < FRAMES; f++) {
        marey_skeleton_rest_pose(&c->src.s, c->local);
        marey_clip_sample(&c->clip, c->times[f], MAREY_CLIP_CLAMP, NULL, c->local, NJ, NULL);
        marey_fk_local_to_model(&c->src.s, c->local, NULL, 0, NJ, c->model);
        marey_fk_local_to_model(&c->dst.s, c->local, NULL, 0, NJ, c->model);
        marey_bench_sink += c->model[NJ - 1].m[12];
    }
}

static void run_two_bone(void *p)
{
    ctx *c = p;
    marey_quat a, b;
    for (int i = 0; i < 1000; i++) {
        c->tb.target.z = 0.001f * (float)(i & 63);
        marey_ik_two_bone_solve(&c->tb, &a, &b, NULL);
        marey_bench_sink += a.w + b.w;
    }
}

int marey_bench_retarget(int argc, char **argv)
{
    marey_bench_report r;
    marey_bench_begin(&r, "retarget", argc, argv);
    int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 15);
    ctx *c = calloc(1, sizeof *c);
    if (!c) return 1;
    make_character(&c->src, 0.95f, false, 0);
    make_character(&c->dst, 1.5f, true, 7);
    if (c->src.s.joint_count != NJ) {
        fprintf(stderr, "marey-bench retarget: %u joints, not %d\n", c->src.s.joint_count, NJ);
        return 1;
    }
    /* The source clip: every joint swings, the hips walk forward. */
    uint32_t nt = 0;
    float *v = c->values;
    for (int f = 0; f < FRAMES; f++) c->times[f] = (float)f / 120.0f;
    c->tracks[nt].joint = 0, c->tracks[nt].path = MAREY_TRACK_TRANSLATION, c->tracks[nt].curve.dim = 3;
    for (int f = 0; f < FRAMES; f++) {
        float t = c->times[f];
        v[f * 3] = 0, v[f * 3 + 1] = 0.93f + 0.01f * cosf(12.566f * t), v[f * 3 + 2] = 1.2f * t;
    }
    c->tracks[nt++].curve.values = v;
    v += 3 * FRAMES;
    for (uint32_t j = 0; j < NJ; j++) {
        for (int f = 0; f < FRAMES; f++) {
            float t = c->times[f];
            marey_quat q = marey_quat_from_axis_angle(marey_vec3_make(1, 0.2f * (float)(j % 3), 0),
                                                      0.4f * sinf(6.283f * t + 0.3f * (float)j));
            q = marey_quat_normalize(marey_quat_mul(c->src.rest[j].rotation, q));
            v[f * 4] = q.x, v[f * 4 + 1] = q.y, v[f * 4 + 2] = q.z, v[f * 4 + 3] = q.w;
        }
        marey_curve_quat_make_continuous(v, FRAMES);
        c->tracks[nt].joint = j, c->tracks[nt].path = MAREY_TRACK_ROTATION;
        c->tracks[nt].curve.type = MAREY_CURVE_QUAT, c->tracks[nt].curve.dim = 4;
        c->tracks[nt++].curve.values = v;
        v += 4 * FRAMES;
    }
    for (uint32_t i = 0; i < nt; i++) {
        c->tracks[i].curve.key_count = FRAMES;
        c->tracks[i].curve.times = c->times;
        c->tracks[i].curve.interp = MAREY_INTERP_LINEAR;
    }
    c->clip.name = "bench";
    c->clip.duration = c->times[FRAMES - 1];
    c->clip.track_count = nt;
    c->clip.tracks = c->tracks;
    marey_arena_init(&c->map_arena, NULL, 0);
    marey_error err = {0};
    if (marey_retarget_map_auto(&c->src.s, &c->dst.s, &c->map_arena, &c->map, &err) != MAREY_OK) {
        fprintf(stderr, "marey-bench retarget: %s\n", err.message);
        return 1;
    }
    uint32_t mapped = 0;
    for (uint32_t k = 0; k < NJ; k++) mapped += c->map.source[k] >= 0;

    double base = marey_bench_median(run_baseline, c, reps);
    memset(&c->options, 0, sizeof c->options);
    c->options.no_foot_contacts = true;
    double plain = marey_bench_median(run_retarget, c, reps);
    memset(&c->options, 0, sizeof c->options);
    c->options.contact_height = 100; /* every frame a contact: IK on both feet throughout */
    c->options.contact_speed = 1000;
    double contacts = marey_bench_median(run_retarget, c, reps);
    c->tb.root = marey_vec3_make(0.1f, 0.9f, 0), c->tb.mid = marey_vec3_make(0.1f, 0.5f, 0.02f);
    c->tb.end = marey_vec3_make(0.1f, 0.08f, 0), c->tb.target = marey_vec3_make(0.1f, 0.12f, 0.05f);
    double two_bone = marey_bench_median(run_two_bone, c, reps) / 1000;

    char extra[160];
    snprintf(extra, sizeof extra, "\"joints\": %d, \"mapped\": %u, \"frames\": %d", NJ, mapped, FRAMES);
    /* The clip lasts exactly one second: the time of one run is the time per second. */
    marey_bench_case(&r, "retarget_ms_per_s_120hz", plain * 1e3, "ms", base * 1e3, "sample_and_fk_both", extra);
    marey_bench_case(&r, "retarget_with_contacts_ms_per_s_120hz", contacts * 1e3, "ms", plain * 1e3,
                     "retarget_no_contacts", extra);
    double per_frame = (contacts - plain) / FRAMES;
    marey_bench_case(&r, "contact_cost_us_per_frame", per_frame * 1e6, "us", 2 * two_bone * 1e6,
                     "two_two_bone_solves", "\"feet\": 2");
    marey_bench_end(&r);
    marey_arena_reset(&c->map_arena);
    free(c);
    return 0;
}
