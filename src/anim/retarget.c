/* Retargeting, part 2: the transfer of a clip through a map (world-aligned rotations
 * relative to each reference pose, scaled hips travel), foot and hand contacts held by
 * two-bone IK, and the quality report. The roles and the map are in retarget_map.c;
 * docs/retarget.md derives the formulas. */
#include "marey/kinematics.h"
#include "marey/retarget.h"

#include "internal.h"

#include <math.h>
#include <string.h>

#define ROLE(x) MAREY_RETARGET_ROLE_##x

static bool is_chain(uint8_t role) { return role == ROLE(SPINE) || role == ROLE(NECK); }

/* The joint of `roles` that holds `role` at chain position `index` (chains), or the
 * single joint of the role; -1 when none. */
static int32_t chain_joint(const marey_retarget_roles *r, uint8_t role, uint32_t index)
{
    if (!is_chain(role)) return r->joint[role];
    for (uint32_t i = 0; i < r->joint_count; i++)
        if (r->role[i] == role && r->chain_index[i] == index) return (int32_t)i;
    return -1;
}

/* The joint a target joint's bone points to: the next joint of its chain (spine → next
 * spine or neck or head, neck → next neck or head, shoulder → upper arm → lower arm →
 * hand, upper leg → lower leg → foot → toes), or -1 (hips, head, hands, toes). */
static int32_t next_joint(const marey_retarget_roles *r, uint32_t k)
{
    uint8_t role = r->role[k];
    int32_t n = -1;
    switch (role) {
    case ROLE(SPINE):
        n = chain_joint(r, ROLE(SPINE), r->chain_index[k] + 1u);
        if (n < 0) n = chain_joint(r, ROLE(NECK), 0);
        if (n < 0) n = r->joint[ROLE(HEAD)];
        break;
    case ROLE(NECK):
        n = chain_joint(r, ROLE(NECK), r->chain_index[k] + 1u);
        if (n < 0) n = r->joint[ROLE(HEAD)];
        break;
    case ROLE(LEFT_SHOULDER): case ROLE(LEFT_UPPER_ARM): case ROLE(LEFT_LOWER_ARM):
    case ROLE(RIGHT_SHOULDER): case ROLE(RIGHT_UPPER_ARM): case ROLE(RIGHT_LOWER_ARM):
    case ROLE(LEFT_UPPER_LEG): case ROLE(LEFT_LOWER_LEG): case ROLE(LEFT_FOOT):
    case ROLE(RIGHT_UPPER_LEG): case ROLE(RIGHT_LOWER_LEG): case ROLE(RIGHT_FOOT):
        n = r->joint[role + 1];
        break;
    default: break;
    }
    return n;
}

static float smoothstep(float x)
{
    x = marey_clampf(x, 0, 1);
    return x * x * (3 - 2 * x);
}

/* a · b for TRS transforms (exact for uniform scale, as marey_transform_mul), without
 * renormalising the rotation: products of unit quaternions along a chain of tens of
 * joints drift by a few float ulps, and every rotation that leaves this file is
 * normalised. Inlined, it is about a third of marey_transform_mul's cost, which matters:
 * forward kinematics is most of the work of a frame. */
static inline marey_transform compose(const marey_transform *a, const marey_transform *b)
{
    marey_transform r;
    marey_quat q = a->rotation;
    marey_vec3 v = marey_vec3_mul(a->scale, b->translation);
    /* v' = v + w t + q⃗ × t, t = 2 q⃗ × v */
    marey_vec3 qv = marey_vec3_make(q.x, q.y, q.z);
    marey_vec3 t = marey_vec3_scale(marey_vec3_cross(qv, v), 2);
    v = marey_vec3_add(v, marey_vec3_add(marey_vec3_scale(t, q.w), marey_vec3_cross(qv, t)));
    r.translation = marey_vec3_add(a->translation, v);
    r.rotation = marey_quat_mul(q, b->rotation);
    r.scale = marey_vec3_mul(a->scale, b->scale);
    return r;
}

/* Local to world (model) transforms of joints [begin, joint_count), parents first (the
 * joints before `begin` are already in `world`). */
static void world_from(const marey_skeleton *s, const marey_transform *local, marey_transform *world,
                       uint32_t begin)
{
    for (uint32_t i = begin; i < s->joint_count; i++) {
        int32_t p = s->parents[i];
        world[i] = p < 0 ? local[i] : compose(&world[p], &local[i]);
    }
}

/* Local to world (model) transforms, parents first. */
static void world_of(const marey_skeleton *s, const marey_transform *local, marey_transform *world)
{
    for (uint32_t i = 0; i < s->joint_count; i++) {
        int32_t p = s->parents[i];
        world[i] = p < 0 ? local[i] : compose(&world[p], &local[i]);
    }
}

/* The rotation of the frame (x = side orthogonalised against up, y = up, z = x × y). */
static bool frame_of(marey_vec3 up, marey_vec3 side, marey_mat3 *m)
{
    float lu = marey_vec3_length(up);
    if (!(lu > 0)) return false;
    marey_vec3 y = marey_vec3_scale(up, 1 / lu);
    marey_vec3 x = marey_vec3_sub(side, marey_vec3_scale(y, marey_vec3_dot(side, y)));
    float lx = marey_vec3_length(x);
    if (!(lx > 1e-6f * marey_vec3_length(side)) || !(lx > 0)) return false;
    x = marey_vec3_scale(x, 1 / lx);
    marey_vec3 z = marey_vec3_cross(x, y);
    float v[9] = {x.x, x.y, x.z, y.x, y.y, y.z, z.x, z.y, z.z};
    memcpy(m->m, v, sizeof v);
    return true;
}

static marey_vec3 horizontal(marey_vec3 v, marey_vec3 up)
{
    return marey_vec3_sub(v, marey_vec3_scale(up, marey_vec3_dot(v, up)));
}

/* A limb held by contacts: target joints a (upper), b (lower), c (end), and the source
 * joint whose motion tells when it is planted. */
typedef struct limb {
    bool used;
    bool foot;
    int32_t a, b, c;
    int32_t source_joint;
    int32_t a_track, b_track, c_track; /* rotation tracks */
} limb;

/* The lowest height of the body's joints (body[i]: the hips and every joint below them;
 * nodes beside the body, such as a root or a mesh node at the origin, do not count). */
static float lowest(uint32_t n, const uint8_t *body, const marey_transform *w, marey_vec3 up)
{
    float m = INFINITY;
    for (uint32_t i = 0; i < n; i++)
        if (body[i]) m = fminf(m, marey_vec3_dot(w[i].translation, up));
    return m;
}

typedef struct frame_contact {
    float weight;    /* IK weight at this frame */
    int32_t contact; /* index into the contacts, or -1 */
} frame_contact;

marey_result marey_retarget_clip(const marey_skeleton *source, const marey_clip *clip,
                                 const marey_skeleton *target, const marey_retarget_map *map,
                                 const marey_retarget_options *options, marey_arena *arena,
                                 marey_clip *out, marey_retarget_report *report, marey_error *error)
{
    if (report) memset(report, 0, sizeof *report);
    if (!source || !clip || !target || !map || !arena || !out)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "marey_retarget_clip: NULL argument");
    MAREYI_CHECK_OPTIONS(options, error);
    memset(out, 0, sizeof *out);
    marey_retarget_options o;
    memset(&o, 0, sizeof o);
    if (options) o = *options;
    marey_result r = marey_skeleton_validate(source, error);
    if (r == MAREY_OK) r = marey_skeleton_validate(target, error);
    if (r != MAREY_OK) return r;
    for (uint32_t i = 0; i < clip->track_count; i++) {
        const marey_track *tk = &clip->tracks[i];
        if (tk->path == MAREY_TRACK_WEIGHTS) continue;
        if (tk->joint >= source->joint_count)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "tracks[%u]: joint %u is outside the source's %u joints",
                               i, tk->joint, source->joint_count);
        r = marey_curve_validate(&tk->curve, error);
        if (r != MAREY_OK) return r;
    }
    r = marey_retarget_map_check(map, source, target, error);
    if (r != MAREY_OK) return r;

    const uint32_t ns = source->joint_count, nt = target->joint_count;
    marey_vec3 up = o.up;
    float upl = marey_vec3_length(up);
    up = upl > 0 ? marey_vec3_scale(up, 1 / upl) : marey_vec3_make(0, 1, 0);
    float rate = o.sample_rate;
    if (!(rate > 0)) {
        rate = 0;
        for (uint32_t i = 0; i < clip->track_count; i++) {
            const marey_curve *c = &clip->tracks[i].curve;
            if (c->key_count < 2) continue;
            float span = c->times[c->key_count - 1] - c->times[0];
            if (span > 0) rate = fmaxf(rate, (float)(c->key_count - 1) / span);
        }
        rate = rate > 0 ? marey_clampf(rate, 1, 1000) : 30;
    }
    float duration = clip->duration > 0 ? clip->duration : marey_clip_compute_duration(clip);
    if (!(duration * rate >= 1 - 1e-3f))
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                           "the source clip%s%s lasts %g s, shorter than one frame (1/%g s): nothing to retarget",
                           clip->name ? " " : "", clip->name ? clip->name : "", (double)duration, (double)rate);
    if (!(duration * rate < 1e7f))
        return mareyi_fail(error, MAREY_ERROR_LIMIT, "the source clip lasts %g s: too many frames at %g per second",
                           (double)duration, (double)rate);
    uint32_t frames = (uint32_t)ceilf(duration * rate - 1e-3f) + 1;

    const marey_retarget_roles *sr = &map->source_roles, *tr = &map->target_roles;
    const int32_t th = tr->joint[ROLE(HIPS)], sh = map->source[th];

    /* ---- scratch ---- */
    marey_arena sc;
    marey_arena_init(&sc, &arena->allocator, 0);
    marey_transform *s_local = marey_arena_array(&sc, ns, sizeof *s_local);
    marey_transform *s_world = marey_arena_array(&sc, ns, sizeof *s_world);
    marey_transform *s_ref_w = marey_arena_array(&sc, ns, sizeof *s_ref_w);
    marey_transform *t_ref = marey_arena_array(&sc, nt, sizeof *t_ref);
    marey_transform *t_local = marey_arena_array(&sc, nt, sizeof *t_local);
    marey_transform *t_world = marey_arena_array(&sc, nt, sizeof *t_world);
    marey_transform *t_ref_w = marey_arena_array(&sc, nt, sizeof *t_ref_w);
    marey_quat *corr = marey_arena_array(&sc, nt, sizeof *corr);
    marey_quat *align = marey_arena_array(&sc, nt, sizeof *align);
    int32_t *track_of = marey_arena_array(&sc, nt, sizeof *track_of);
    marey_vec3 *s_hips = marey_arena_array(&sc, frames, sizeof *s_hips);
    marey_vec3 *limb_src = marey_arena_array(&sc, (size_t)frames * MAREY_RETARGET_LIMB_COUNT, sizeof *limb_src);
    marey_vec3 *limb_tgt = marey_arena_array(&sc, (size_t)frames * MAREY_RETARGET_LIMB_COUNT, sizeof *limb_tgt);
    frame_contact *fc = marey_arena_array(&sc, (size_t)frames * MAREY_RETARGET_LIMB_COUNT, sizeof *fc);
    marey_retarget_contact *contacts = marey_arena_array(&sc, (size_t)frames / 2 * MAREY_RETARGET_LIMB_COUNT + 4,
                                                         sizeof *contacts);
    marey_vec3 *planted = marey_arena_array(&sc, (size_t)frames / 2 * MAREY_RETARGET_LIMB_COUNT + 4, sizeof *planted);
    marey_vec3 *first_pos = marey_arena_array(&sc, (size_t)frames / 2 * MAREY_RETARGET_LIMB_COUNT + 4,
                                              sizeof *first_pos);
    double *bone_sum = marey_arena_array(&sc, nt, sizeof *bone_sum);
    float *bone_min = marey_arena_array(&sc, nt, sizeof *bone_min);
    uint8_t *s_body = marey_arena_array(&sc, ns, 1), *t_body = marey_arena_array(&sc, nt, 1);
    /* One cursor per source track, zeroed before each pass over the frames: sequential
     * sampling then finds each key in O(1). */
    marey_curve_cursor *cursors = marey_arena_array(&sc, clip->track_count ? clip->track_count : 1, sizeof *cursors);
    if (!s_local || !s_world || !s_ref_w || !t_ref || !t_local || !t_world || !t_ref_w || !corr || !align ||
        !track_of || !s_hips || !limb_src || !limb_tgt || !fc || !contacts || !planted || !first_pos || !bone_sum ||
        !bone_min || !s_body || !t_body || !cursors) {
        r = mareyi_arena_failure(&sc);
        marey_arena_reset(&sc);
        return mareyi_fail(error, r, "retarget: out of memory for %u frames of %u and %u joints", frames, ns, nt);
    }

    marey_skeleton_subtree(source, (uint32_t)sh, s_body);
    marey_skeleton_subtree(target, (uint32_t)th, t_body);

    /* ---- reference poses ---- */
    if (o.source_reference) memcpy(s_local, o.source_reference, ns * sizeof *s_local);
    else marey_skeleton_rest_pose(source, s_local);
    world_of(source, s_local, s_ref_w);
    if (o.target_reference) memcpy(t_ref, o.target_reference, nt * sizeof *t_ref);
    else marey_skeleton_rest_pose(target, t_ref);
    world_of(target, t_ref, t_ref_w);
    float s_floor_ref = lowest(ns, s_body, s_ref_w, up), t_floor = lowest(nt, t_body, t_ref_w, up);
    float ls = marey_vec3_dot(s_ref_w[sh].translation, up) - s_floor_ref;
    float lt = marey_vec3_dot(t_ref_w[th].translation, up) - t_floor;
    if (!(ls > 0) || !(lt > 0)) {
        marey_arena_reset(&sc);
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                           "the %s's hips are not above its lowest joint in the reference pose (leg length %g): "
                           "is the up axis right?",
                           !(ls > 0) ? "source" : "target", (double)(!(ls > 0) ? ls : lt));
    }
    float scale = lt / ls;

    /* ---- rest alignment A_k and the constant part C_k = W_s(ref)⁻¹ · A_k · W_t(ref) ---- */
    for (uint32_t k = 0; k < nt; k++) {
        align[k] = marey_quat_identity();
        int32_t j = map->source[k];
        if (o.no_alignment) continue;
        if ((int32_t)k == th) {
            /* The hip frame: up the spine, across the legs. */
            int32_t tu = tr->joint[ROLE(SPINE)] >= 0 ? tr->joint[ROLE(SPINE)] : tr->joint[ROLE(NECK)];
            int32_t su = sr->joint[ROLE(SPINE)] >= 0 ? sr->joint[ROLE(SPINE)] : sr->joint[ROLE(NECK)];
            int32_t tl = tr->joint[ROLE(LEFT_UPPER_LEG)], trr = tr->joint[ROLE(RIGHT_UPPER_LEG)];
            int32_t sl = sr->joint[ROLE(LEFT_UPPER_LEG)], srr = sr->joint[ROLE(RIGHT_UPPER_LEG)];
            marey_mat3 mt, ms;
            if (tu >= 0 && su >= 0 && tl >= 0 && trr >= 0 && sl >= 0 && srr >= 0 &&
                frame_of(marey_vec3_sub(t_ref_w[tu].translation, t_ref_w[th].translation),
                         marey_vec3_sub(t_ref_w[tl].translation, t_ref_w[trr].translation), &mt) &&
                frame_of(marey_vec3_sub(s_ref_w[su].translation, s_ref_w[sh].translation),
                         marey_vec3_sub(s_ref_w[sl].translation, s_ref_w[srr].translation), &ms))
                align[k] = marey_quat_normalize(marey_quat_from_mat3(marey_mat3_mul(ms, marey_mat3_transpose(mt))));
            continue;
        }
        if (j >= 0 && (tr->role[k] == ROLE(LEFT_FOOT) || tr->role[k] == ROLE(RIGHT_FOOT))) {
            /* Feet take the hips' alignment: a foot is flat in a T-pose and an A-pose
             * alike, and turning it to the source foot's direction would tip a foot of
             * another shape into the ground. */
            align[k] = align[th];
            continue;
        }
        if (j >= 0 && tr->role[k] != ROLE(NONE)) {
            int32_t nk = next_joint(tr, k);
            if (nk >= 0 && map->source[nk] >= 0 && map->source[nk] != j) {
                marey_vec3 dt = marey_vec3_sub(t_ref_w[nk].translation, t_ref_w[k].translation);
                marey_vec3 ds = marey_vec3_sub(s_ref_w[map->source[nk]].translation, s_ref_w[j].translation);
                if (marey_vec3_length(dt) > 1e-6f * lt && marey_vec3_length(ds) > 1e-6f * ls) {
                    align[k] = marey_quat_from_to(marey_vec3_normalize(dt), marey_vec3_normalize(ds));
                    continue;
                }
            }
        }
        /* No direction of its own: the alignment of the nearest ancestor. */
        for (int32_t p = target->parents[k]; p >= 0; p = target->parents[p])
            if (map->source[p] >= 0) {
                align[k] = align[p];
                break;
            }
    }
    uint32_t track_count = 1;
    for (uint32_t k = 0; k < nt; k++) {
        track_of[k] = -1;
        int32_t j = map->source[k];
        if (j < 0) continue;
        track_of[k] = (int32_t)track_count++;
        corr[k] = marey_quat_normalize(marey_quat_mul(
            marey_quat_conjugate(s_ref_w[j].rotation), marey_quat_mul(align[k], t_ref_w[k].rotation)));
    }

    /* ---- the output clip ---- */
    marey_track *tracks = marey_arena_array(arena, track_count, sizeof *tracks);
    float *times = marey_arena_array(arena, frames, sizeof *times);
    float *values = marey_arena_array(arena, (size_t)frames * (3 + 4 * (size_t)(track_count - 1)), sizeof *values);
    if (!tracks || !times || !values) {
        r = mareyi_arena_failure(arena);
        marey_arena_reset(&sc);
        return mareyi_fail(error, r, "retarget: out of memory for %u tracks of %u keys", track_count, frames);
    }
    for (uint32_t f = 0; f < frames; f++) times[f] = fminf((float)f / rate, duration);
    /* Keys strictly increasing (a last key within float rounding of the one before goes). */
    if (frames > 2 && !(times[frames - 1] > times[frames - 2])) frames--;
    tracks[0].joint = (uint32_t)th;
    tracks[0].path = MAREY_TRACK_TRANSLATION;
    tracks[0].curve.dim = 3;
    tracks[0].curve.values = values;
    for (uint32_t k = 0; k < nt; k++) {
        if (track_of[k] < 0) continue;
        marey_track *tk = &tracks[track_of[k]];
        tk->joint = k;
        tk->path = MAREY_TRACK_ROTATION;
        tk->curve.type = MAREY_CURVE_QUAT;
        tk->curve.dim = 4;
        tk->curve.values = values + (size_t)frames * 3 + (size_t)frames * 4 * (size_t)(track_of[k] - 1);
    }
    for (uint32_t i = 0; i < track_count; i++) {
        tracks[i].curve.key_count = frames;
        tracks[i].curve.times = times;
        tracks[i].curve.interp = MAREY_INTERP_LINEAR;
    }
#define ROT_VALUES(k) ((float *)tracks[track_of[k]].curve.values)
#define POS_VALUES ((float *)tracks[0].curve.values)

    /* ---- limbs ---- */
    limb limbs[MAREY_RETARGET_LIMB_COUNT];
    memset(limbs, 0, sizeof limbs);
    static const uint8_t limb_roles[MAREY_RETARGET_LIMB_COUNT][4] = {
        {ROLE(LEFT_UPPER_LEG), ROLE(LEFT_LOWER_LEG), ROLE(LEFT_FOOT), ROLE(LEFT_TOES)},
        {ROLE(RIGHT_UPPER_LEG), ROLE(RIGHT_LOWER_LEG), ROLE(RIGHT_FOOT), ROLE(RIGHT_TOES)},
        {ROLE(LEFT_UPPER_ARM), ROLE(LEFT_LOWER_ARM), ROLE(LEFT_HAND), ROLE(NONE)},
        {ROLE(RIGHT_UPPER_ARM), ROLE(RIGHT_LOWER_ARM), ROLE(RIGHT_HAND), ROLE(NONE)}};
    for (int l = 0; l < MAREY_RETARGET_LIMB_COUNT; l++) {
        limb *lb = &limbs[l];
        lb->foot = l < 2;
        if (lb->foot ? o.no_foot_contacts : !o.hand_contacts) continue;
        lb->a = tr->joint[limb_roles[l][0]], lb->b = tr->joint[limb_roles[l][1]], lb->c = tr->joint[limb_roles[l][2]];
        if (lb->a < 0 || lb->b < 0 || lb->c < 0 || track_of[lb->a] < 0 || track_of[lb->b] < 0 || track_of[lb->c] < 0)
            continue;
        if (!marey_skeleton_is_descendant(target, (uint32_t)lb->b, (uint32_t)lb->a) || lb->b == lb->a ||
            !marey_skeleton_is_descendant(target, (uint32_t)lb->c, (uint32_t)lb->b) || lb->c == lb->b)
            continue;
        int32_t st = limb_roles[l][3] != ROLE(NONE) ? sr->joint[limb_roles[l][3]] : -1;
        lb->source_joint = st >= 0 ? st : map->source[lb->c];
        lb->a_track = track_of[lb->a], lb->b_track = track_of[lb->b], lb->c_track = track_of[lb->c];
        lb->used = true;
    }

    /* ---- pass 0: the source's hips path and floor, its limbs' paths ---- */
    float s_floor = INFINITY;
    memset(cursors, 0, (clip->track_count ? clip->track_count : 1) * sizeof *cursors);
    for (uint32_t f = 0; f < frames; f++) {
        marey_skeleton_rest_pose(source, s_local);
        (void)marey_clip_sample(clip, times[f], MAREY_CLIP_CLAMP, cursors, s_local, ns, NULL);
        world_of(source, s_local, s_world);
        s_hips[f] = s_world[sh].translation;
        s_floor = fminf(s_floor, lowest(ns, s_body, s_world, up));
        for (int l = 0; l < MAREY_RETARGET_LIMB_COUNT; l++)
            if (limbs[l].used) limb_src[(size_t)f * MAREY_RETARGET_LIMB_COUNT + l] = s_world[limbs[l].source_joint].translation;
    }

    /* ---- pass 1: the transfer ---- */
    marey_vec3 t_hips_ref = t_ref_w[th].translation;
    marey_vec3 base = marey_vec3_sub(t_hips_ref, marey_vec3_scale(up, marey_vec3_dot(t_hips_ref, up)));
    marey_vec3 s_start = horizontal(s_hips[0], up);
    memset(cursors, 0, (clip->track_count ? clip->track_count : 1) * sizeof *cursors);
    for (uint32_t f = 0; f < frames; f++) {
        marey_skeleton_rest_pose(source, s_local);
        (void)marey_clip_sample(clip, times[f], MAREY_CLIP_CLAMP, cursors, s_local, ns, NULL);
        world_of(source, s_local, s_world);
        memcpy(t_local, t_ref, nt * sizeof *t_local);
        marey_vec3 hp = marey_vec3_add(base, marey_vec3_scale(marey_vec3_sub(horizontal(s_hips[f], up), s_start), scale));
        hp = marey_vec3_add(hp, marey_vec3_scale(up, t_floor + scale * (marey_vec3_dot(s_hips[f], up) - s_floor)));
        for (uint32_t k = 0; k < nt; k++) {
            int32_t p = target->parents[k];
            int32_t j = map->source[k];
            if (j >= 0) {
                marey_quat w = marey_quat_normalize(marey_quat_mul(s_world[j].rotation, corr[k]));
                marey_quat pr = p >= 0 ? t_world[p].rotation : marey_quat_identity();
                marey_quat q = marey_quat_normalize(marey_quat_mul(marey_quat_conjugate(pr), w));
                t_local[k].rotation = q;
                float *v = ROT_VALUES(k) + (size_t)f * 4;
                v[0] = q.x, v[1] = q.y, v[2] = q.z, v[3] = q.w;
            }
            if ((int32_t)k == th) {
                marey_vec3 lp = p >= 0 ? marey_transform_point(marey_transform_inverse(t_world[p]), hp) : hp;
                t_local[k].translation = lp;
                float *v = POS_VALUES + (size_t)f * 3;
                v[0] = lp.x, v[1] = lp.y, v[2] = lp.z;
            }
            t_world[k] = p < 0 ? t_local[k] : compose(&t_world[p], &t_local[k]);
        }
        for (int l = 0; l < MAREY_RETARGET_LIMB_COUNT; l++)
            if (limbs[l].used) limb_tgt[(size_t)f * MAREY_RETARGET_LIMB_COUNT + l] = t_world[limbs[l].c].translation;
    }

    /* ---- contacts ---- */
    float ch = (o.contact_height > 0 ? o.contact_height : 0.05f) * ls;
    float cs = (o.contact_speed > 0 ? o.contact_speed : 0.25f) * ls;
    float cmin = o.contact_min_duration > 0 ? o.contact_min_duration : 0.05f;
    float blend = o.contact_blend > 0 ? o.contact_blend : 0.1f;
    uint32_t contact_count = 0;
    const size_t LC = MAREY_RETARGET_LIMB_COUNT;
    for (size_t i = 0; i < (size_t)frames * LC; i++) fc[i].weight = 0, fc[i].contact = -1;
    for (int l = 0; l < MAREY_RETARGET_LIMB_COUNT; l++) {
        if (!limbs[l].used || frames < 2) continue;
        float hmin = INFINITY;
        for (uint32_t f = 0; f < frames; f++) hmin = fminf(hmin, marey_vec3_dot(limb_src[f * LC + l], up));
        uint32_t f = 0;
        while (f < frames) {
            bool in = false;
            uint32_t first = f;
            for (; f < frames; f++) {
                uint32_t f0 = f > 0 ? f - 1 : 0, f1 = f + 1 < frames ? f + 1 : f;
                float dtime = times[f1] - times[f0];
                float speed = dtime > 0 ? marey_vec3_length(horizontal(
                                              marey_vec3_sub(limb_src[f1 * LC + l], limb_src[f0 * LC + l]), up)) / dtime
                                        : 0;
                bool c = speed < cs && (!limbs[l].foot || marey_vec3_dot(limb_src[f * LC + l], up) - hmin < ch);
                if (c && !in) in = true, first = f;
                if (!c && in) break;
            }
            if (!in) break;
            uint32_t last = f - 1;
            if (times[last] - times[first] >= cmin) {
                marey_retarget_contact *c = &contacts[contact_count];
                c->limb = (marey_retarget_limb)l, c->first = first, c->last = last;
                marey_vec3 mean = marey_vec3_make(0, 0, 0);
                marey_vec3 s0 = limb_src[first * LC + l];
                float slide = 0;
                for (uint32_t g = first; g <= last; g++) {
                    mean = marey_vec3_add(mean, limb_tgt[g * LC + l]);
                    slide = fmaxf(slide, marey_vec3_length(horizontal(marey_vec3_sub(limb_src[g * LC + l], s0), up)));
                }
                c->source_slide = slide;
                planted[contact_count] = marey_vec3_scale(mean, 1.0f / (float)(last - first + 1));
                /* The weight: 1 inside, eased over `blend` on each side; a frame between two
                 * contacts follows the one whose weight is larger. */
                for (uint32_t g = 0; g < frames; g++) {
                    float w = g >= first && g <= last ? 1
                              : g < first            ? smoothstep(1 - (times[first] - times[g]) / blend)
                                                     : smoothstep(1 - (times[g] - times[last]) / blend);
                    if (w > fc[g * LC + l].weight) fc[g * LC + l].weight = w, fc[g * LC + l].contact = (int32_t)contact_count;
                }
                contact_count++;
            }
        }
    }

    /* ---- pass 2: IK, then the quality measures ---- */
    uint32_t unreachable = 0;
    float worst_pen = 0;
    for (uint32_t k = 0; k < nt; k++) bone_sum[k] = 0, bone_min[k] = 1;
    memset(cursors, 0, (clip->track_count ? clip->track_count : 1) * sizeof *cursors);
    for (uint32_t f = 0; f < frames; f++) {
        memcpy(t_local, t_ref, nt * sizeof *t_local);
        {
            const float *v = POS_VALUES + (size_t)f * 3;
            t_local[th].translation = marey_vec3_make(v[0], v[1], v[2]);
        }
        for (uint32_t k = 0; k < nt; k++)
            if (track_of[k] >= 0) {
                const float *v = ROT_VALUES(k) + (size_t)f * 4;
                t_local[k].rotation = marey_quat_make(v[0], v[1], v[2], v[3]);
            }
        world_of(target, t_local, t_world);
        /* The goals of the limbs in contact: a foot held in place horizontally, its height
         * following the transferred motion (the ankle rises as the heel lifts); a hand
         * held in place. */
        marey_vec3 goal[MAREY_RETARGET_LIMB_COUNT];
        bool active[MAREY_RETARGET_LIMB_COUNT];
        float drop = 0;
        for (int l = 0; l < MAREY_RETARGET_LIMB_COUNT; l++) {
            const frame_contact *c = &fc[f * LC + l];
            active[l] = limbs[l].used && c->contact >= 0 && c->weight > 0;
            if (!active[l]) continue;
            const limb *lb = &limbs[l];
            marey_vec3 free_p = limb_tgt[f * LC + l];
            marey_vec3 hold = planted[c->contact];
            if (lb->foot) {
                /* A foot's height follows the motion but stays at or above its reference
                 * height (the target's legs may reach lower than its floor). */
                float hgt = fmaxf(marey_vec3_dot(free_p, up), marey_vec3_dot(t_ref_w[lb->c].translation, up));
                hold = marey_vec3_add(horizontal(hold, up), marey_vec3_scale(up, hgt));
            }
            goal[l] = marey_vec3_lerp(free_p, hold, c->weight);
            /* A leg that cannot reach its goal lowers the hips by the least amount δ that
             * lets it (|v + δ·up| = reach, v = goal − hip joint): the target's legs may be
             * shorter than the hips' height ratio makes them. Continuous in the goal, so
             * it fades with the contact's weight. Hands do not move the hips. */
            if (!lb->foot) continue;
            marey_vec3 pa = t_world[lb->a].translation;
            float reach = 0.999f * (marey_vec3_distance(pa, t_world[lb->b].translation) +
                                    marey_vec3_distance(t_world[lb->b].translation, t_world[lb->c].translation));
            marey_vec3 v = marey_vec3_sub(goal[l], pa);
            float vu = marey_vec3_dot(v, up), vv = marey_vec3_dot(v, v);
            if (vv <= reach * reach) continue;
            float disc = vu * vu - (vv - reach * reach);
            float d = disc >= 0 ? -vu - sqrtf(disc) : -vu;
            if (d > drop) drop = d;
        }
        if (drop > 0) {
            int32_t p = target->parents[th];
            marey_vec3 hp = marey_vec3_sub(t_world[th].translation, marey_vec3_scale(up, drop));
            marey_vec3 lp = p >= 0 ? marey_transform_point(marey_transform_inverse(t_world[p]), hp) : hp;
            t_local[th].translation = lp;
            float *v = POS_VALUES + (size_t)f * 3;
            v[0] = lp.x, v[1] = lp.y, v[2] = lp.z;
            world_of(target, t_local, t_world);
        }
        for (int l = 0; l < MAREY_RETARGET_LIMB_COUNT; l++) {
            if (!active[l]) continue;
            const limb *lb = &limbs[l];
            marey_ik_two_bone tb;
            memset(&tb, 0, sizeof tb);
            tb.root = t_world[lb->a].translation, tb.mid = t_world[lb->b].translation, tb.end = t_world[lb->c].translation;
            tb.target = goal[l];
            marey_quat da, db;
            marey_result ir = marey_ik_two_bone_solve(&tb, &da, &db, NULL);
            if (ir == MAREY_ERROR_UNREACHABLE) unreachable++;
            if (ir != MAREY_OK && ir != MAREY_ERROR_UNREACHABLE) continue;
            /* New world rotations: a and what lies between a and b turn by da, b and what
             * lies between b and c by db; c keeps its world rotation. */
            int32_t pa = target->parents[lb->a], pb = target->parents[lb->b], pc = target->parents[lb->c];
            marey_quat wpa = pa >= 0 ? t_world[pa].rotation : marey_quat_identity();
            marey_quat wa = marey_quat_normalize(marey_quat_mul(da, t_world[lb->a].rotation));
            marey_quat wpb = pb == lb->a ? wa : marey_quat_normalize(marey_quat_mul(da, t_world[pb].rotation));
            marey_quat wb = marey_quat_normalize(marey_quat_mul(db, t_world[lb->b].rotation));
            marey_quat wpc = pc == lb->b ? wb : marey_quat_normalize(marey_quat_mul(db, t_world[pc].rotation));
            marey_quat qa = marey_quat_normalize(marey_quat_mul(marey_quat_conjugate(wpa), wa));
            marey_quat qb = marey_quat_normalize(marey_quat_mul(marey_quat_conjugate(wpb), wb));
            marey_quat qc = marey_quat_normalize(marey_quat_mul(marey_quat_conjugate(wpc), t_world[lb->c].rotation));
            t_local[lb->a].rotation = qa, t_local[lb->b].rotation = qb, t_local[lb->c].rotation = qc;
            float *v;
            v = ROT_VALUES(lb->a) + (size_t)f * 4, v[0] = qa.x, v[1] = qa.y, v[2] = qa.z, v[3] = qa.w;
            v = ROT_VALUES(lb->b) + (size_t)f * 4, v[0] = qb.x, v[1] = qb.y, v[2] = qb.z, v[3] = qb.w;
            v = ROT_VALUES(lb->c) + (size_t)f * 4, v[0] = qc.x, v[1] = qc.y, v[2] = qc.z, v[3] = qc.w;
            world_from(target, t_local, t_world, (uint32_t)lb->a); /* only a's subtree moved */
        }
        /* Quality: bone directions against the source's, slides, penetration. */
        marey_skeleton_rest_pose(source, s_local);
        (void)marey_clip_sample(clip, times[f], MAREY_CLIP_CLAMP, cursors, s_local, ns, NULL);
        world_of(source, s_local, s_world);
        for (uint32_t k = 0; k < nt; k++) {
            int32_t j = map->source[k];
            int32_t nk = j >= 0 && tr->role[k] != ROLE(NONE) ? next_joint(tr, k) : -1;
            if (nk < 0 || map->source[nk] < 0 || map->source[nk] == j) continue;
            marey_vec3 dt = marey_vec3_sub(t_world[nk].translation, t_world[k].translation);
            marey_vec3 ds = marey_vec3_sub(s_world[map->source[nk]].translation, s_world[j].translation);
            float lt2 = marey_vec3_length(dt), ls2 = marey_vec3_length(ds);
            float cosv = lt2 > 0 && ls2 > 0 ? marey_vec3_dot(dt, ds) / (lt2 * ls2) : 1;
            bone_sum[k] += cosv;
            bone_min[k] = fminf(bone_min[k], cosv);
        }
        worst_pen = fmaxf(worst_pen, t_floor - lowest(nt, t_body, t_world, up));
        for (int l = 0; l < MAREY_RETARGET_LIMB_COUNT; l++) {
            if (!limbs[l].used) continue;
            marey_vec3 p = t_world[limbs[l].c].translation;
            for (uint32_t i = 0; i < contact_count; i++) {
                marey_retarget_contact *c = &contacts[i];
                if ((int)c->limb != l || f < c->first || f > c->last) continue;
                if (f == c->first) first_pos[i] = p;
                c->result_slide = fmaxf(c->result_slide, marey_vec3_length(horizontal(marey_vec3_sub(p, first_pos[i]), up)));
            }
        }
    }
    for (uint32_t i = 1; i < track_count; i++)
        marey_curve_quat_make_continuous((float *)tracks[i].curve.values, frames);

    out->name = marey_arena_strdup(arena, clip->name ? clip->name : "retargeted");
    out->duration = times[frames - 1];
    out->track_count = track_count;
    out->tracks = tracks;
    if (!out->name) {
        r = mareyi_arena_failure(arena);
        marey_arena_reset(&sc);
        memset(out, 0, sizeof *out);
        return mareyi_fail(error, r, "retarget: out of memory");
    }
    if (report) {
        report->frame_count = frames;
        report->sample_rate = rate;
        report->source_leg_length = ls, report->target_leg_length = lt, report->scale = scale;
        report->unreachable_frames = unreachable;
        report->worst_penetration = worst_pen;
        uint32_t nb = 0;
        for (uint32_t k = 0; k < nt; k++) {
            int32_t j = map->source[k];
            int32_t nk = j >= 0 && tr->role[k] != ROLE(NONE) ? next_joint(tr, k) : -1;
            if (nk >= 0 && map->source[nk] >= 0 && map->source[nk] != j) nb++;
        }
        report->bones = nb ? marey_arena_array(arena, nb, sizeof *report->bones) : NULL;
        report->contacts = contact_count ? marey_arena_array(arena, contact_count, sizeof *report->contacts) : NULL;
        if ((nb && !report->bones) || (contact_count && !report->contacts)) {
            r = mareyi_arena_failure(arena);
            marey_arena_reset(&sc);
            memset(out, 0, sizeof *out);
            memset(report, 0, sizeof *report);
            return mareyi_fail(error, r, "retarget: out of memory for the report");
        }
        double sum = 0;
        float mn = 1;
        for (uint32_t k = 0; k < nt; k++) {
            int32_t j = map->source[k];
            int32_t nk = j >= 0 && tr->role[k] != ROLE(NONE) ? next_joint(tr, k) : -1;
            if (nk < 0 || map->source[nk] < 0 || map->source[nk] == j) continue;
            marey_retarget_bone_quality *b = &report->bones[report->bone_count++];
            b->target_joint = k, b->source_joint = j;
            b->mean_cosine = (float)(bone_sum[k] / frames), b->min_cosine = bone_min[k];
            sum += b->mean_cosine;
            mn = fminf(mn, b->min_cosine);
        }
        report->mean_cosine = report->bone_count ? (float)(sum / report->bone_count) : 1;
        report->min_cosine = report->bone_count ? mn : 1;
        report->contact_count = contact_count;
        for (uint32_t i = 0; i < contact_count; i++) {
            report->contacts[i] = contacts[i];
            if (contacts[i].limb > MAREY_RETARGET_LIMB_RIGHT_FOOT) continue;
            report->source_foot_slide = fmaxf(report->source_foot_slide, contacts[i].source_slide / ls);
            report->result_foot_slide = fmaxf(report->result_foot_slide, contacts[i].result_slide / lt);
        }
    }
    marey_arena_reset(&sc);
    return MAREY_OK;
#undef ROT_VALUES
#undef POS_VALUES
}
