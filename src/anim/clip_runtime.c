/* Prepared clips: the runtime layout (marey/clip_runtime.h), its scalar block kernel (the
 * reference of clip_runtime_avx2.c) and the dispatch.
 *
 * The kernels: mareyi_clip_blocks_scalar below, clip_runtime_avx2.c's for AVX2 + FMA and
 * the same source compiled for AVX-512 (clip_runtime_avx512.c), picked at run time.
 *
 * Layout. Tracks that take the inline path of marey_clip_sample (STEP or LINEAR for every
 * segment, at least two keys) are grouped by kind (vec3 or rotation, step or linear), 8
 * to a block. Their times are copied into one array, track after track, and their keys into
 * another, 4 floats a key, interleaved by block (key k of lane l at 8 k + l in the block's
 * region; see clip_internal.h), so a block kernel addresses every lane from one base with
 * 32-bit offsets and loads a segment's two keys as two 16-byte rows. A block's region is
 * as long as its longest track: lanes with fewer keys leave slots unused. */
#include "clip_internal.h"
#include "cpu.h"
#include "internal.h"

#include <string.h>

/* Whether a track can be sampled into joint_count joints: marey_clip_sample's shape check
 * for the three transform paths (WEIGHTS tracks depend on the morph buffer given when
 * sampling and are always sampled one by one). */
static bool transform_track_fits(const marey_track *tr, uint32_t joint_count)
{
    const marey_curve *c = &tr->curve;
    if (tr->joint >= joint_count || !c->times || !c->values || !c->key_count) return false;
    if (tr->path == MAREY_TRACK_ROTATION) return c->type == MAREY_CURVE_QUAT && c->dim == 4;
    if (tr->path == MAREY_TRACK_TRANSLATION || tr->path == MAREY_TRACK_SCALE)
        return c->type == MAREY_CURVE_SCALAR && c->dim == 3;
    return false;
}

/* Finite, strictly increasing times: the block kernels' cursor step relies on the
 * segment holding a time being unique, as it is for valid curves. Anything else is
 * sampled one by one, whatever marey_curve_eval makes of it. */
static bool times_increasing(const float *ts, uint32_t n)
{
    for (uint32_t k = 0; k < n; k++)
        if (!isfinite(ts[k]) || (k && !(ts[k] > ts[k - 1]))) return false;
    return true;
}

static int track_kind(const marey_track *tr)
{
    bool step = tr->curve.interp == MAREY_INTERP_STEP;
    if (tr->path == MAREY_TRACK_ROTATION) return step ? MAREYI_CLIP_QUAT_STEP : MAREYI_CLIP_QUAT_LINEAR;
    return step ? MAREYI_CLIP_VEC3_STEP : MAREYI_CLIP_VEC3_LINEAR;
}

static uint32_t channel_offset(const marey_track *tr)
{
    size_t off = (size_t)tr->joint * sizeof(marey_transform);
    if (tr->path == MAREY_TRACK_ROTATION) off += offsetof(marey_transform, rotation);
    if (tr->path == MAREY_TRACK_SCALE) off += offsetof(marey_transform, scale);
    return (uint32_t)off;
}

marey_result marey_clip_prepare(const marey_clip *clip, uint32_t joint_count, marey_arena *arena,
                                marey_clip_runtime *out, marey_error *error)
{
    if (out) memset(out, 0, sizeof *out);
    if (!clip || !arena || !out)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "clip, arena and out must not be NULL");
    if (clip->track_count && !clip->tracks)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "track_count %u but tracks is NULL",
                           clip->track_count);
    if ((size_t)joint_count * sizeof(marey_transform) > UINT32_MAX)
        return mareyi_fail(error, MAREY_ERROR_LIMIT, "%u joints: pose too large for 32-bit offsets",
                           joint_count);
    uint32_t nt = clip->track_count;
    /* role[i]: 0 left out (does not fit, or overwritten by a later track of the same
     * channel), 1 sampled one by one, 2 a block lane. */
    uint8_t *role = marey_arena_array(arena, nt ? nt : 1, 1);
    uint32_t *last_of = marey_arena_array(arena, (size_t)joint_count * 3 + 1, sizeof(uint32_t));
    if (!role || !last_of) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "arena is full");
    bool skipped = false;
    for (size_t c = 0; c < (size_t)joint_count * 3; c++) last_of[c] = UINT32_MAX;
    for (uint32_t i = 0; i < nt; i++) {
        const marey_track *tr = &clip->tracks[i];
        if (tr->path == MAREY_TRACK_WEIGHTS) {
            role[i] = 1;
        } else if (transform_track_fits(tr, joint_count)) {
            last_of[(size_t)tr->joint * 3 + (size_t)tr->path] = i;
            role[i] = 1;
        } else {
            role[i] = 0;
            skipped = true;
        }
    }
    uint32_t per_kind[4] = {0, 0, 0, 0}, others = 0;
    size_t key_total = 0;
    for (uint32_t i = 0; i < nt; i++) {
        const marey_track *tr = &clip->tracks[i];
        if (!role[i]) continue;
        if (tr->path != MAREY_TRACK_WEIGHTS && last_of[(size_t)tr->joint * 3 + (size_t)tr->path] != i) {
            role[i] = 0; /* a later track writes the same channel */
            continue;
        }
        if (tr->path != MAREY_TRACK_WEIGHTS && track_simple(&tr->curve) &&
            times_increasing(tr->curve.times, tr->curve.key_count)) {
            role[i] = 2;
            per_kind[track_kind(tr)]++;
            key_total += tr->curve.key_count;
        } else {
            others++;
        }
    }
    uint32_t blocks = 0, kind_first[4];
    for (int k = 0; k < 4; k++) {
        kind_first[k] = blocks;
        blocks += (per_kind[k] + MAREYI_CLIP_LANES - 1) / MAREYI_CLIP_LANES;
    }
    /* Blocks in round-robin order of kind (vec3, rotation, vec3, ...): a rotation block's
     * long dependency chain (the slerp polynomial) then overlaps the next vec3 block's
     * loads instead of the next rotation block's chain. place[kind_first[k] + j] is the
     * position of the j-th block of kind k. */
    uint32_t *place = marey_arena_array(arena, blocks ? blocks : 1, sizeof(uint32_t));
    if (!place) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "arena is full");
    {
        uint32_t pos = 0;
        for (uint32_t round = 0; pos < blocks; round++)
            for (int k = 0; k < 4; k++)
                if (round < (per_kind[k] + MAREYI_CLIP_LANES - 1) / MAREYI_CLIP_LANES)
                    place[kind_first[k] + round] = pos++;
    }
    /* Each block's key region: 8 lanes interleaved, as long as its longest lane. */
    uint32_t *longest = marey_arena_array(arena, blocks ? blocks : 1, sizeof(uint32_t));
    size_t *kbase = marey_arena_array(arena, blocks ? blocks : 1, sizeof(size_t));
    if (!longest || !kbase) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "arena is full");
    size_t slot_total = 0;
    {
        uint32_t fill[4] = {0, 0, 0, 0};
        for (uint32_t b = 0; b < blocks; b++) longest[b] = 0;
        for (uint32_t i = 0; i < nt; i++) {
            if (role[i] != 2) continue;
            int kind = track_kind(&clip->tracks[i]);
            uint32_t b = place[kind_first[kind] + fill[kind]++ / MAREYI_CLIP_LANES];
            if (clip->tracks[i].curve.key_count > longest[b]) longest[b] = clip->tracks[i].curve.key_count;
        }
        for (uint32_t b = 0; b < blocks; b++) {
            kbase[b] = slot_total;
            slot_total += (size_t)longest[b] * MAREYI_CLIP_LANES;
        }
    }
    /* The interleaved times: 2 rows more than the longest lane (the kernels read t_k+2). */
    size_t islot_total = slot_total + (size_t)blocks * 2 * MAREYI_CLIP_LANES;
    /* 32-bit lane offsets: 4 floats a key slot must stay below 2^31 floats. */
    if (slot_total > ((size_t)1 << 28) || key_total + 2 + islot_total > ((size_t)1 << 30))
        return mareyi_fail(error, MAREY_ERROR_LIMIT, "%zu key slots: too many for one runtime", slot_total);
    struct mareyi_clip_block *bl = marey_arena_array(arena, blocks ? blocks : 1, sizeof *bl);
    /* Spare times: the SIMD kernels read t_k .. t_k+3 whatever the segment k <= n - 2,
     * so up to two floats past the last track's keys. */
    float *times = marey_arena_array(arena, key_total + 2 + islot_total, sizeof(float));
    float *keys = marey_arena_array(arena, slot_total * 4 + 4, sizeof(float));
    uint32_t *oth = marey_arena_array(arena, others ? others : 1, sizeof(uint32_t));
    if (!bl || !times || !keys || !oth) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "arena is full");
    uint32_t fill[4] = {0, 0, 0, 0}, no = 0;
    size_t kt = 0;
    for (uint32_t i = 0; i < nt; i++) {
        const marey_track *tr = &clip->tracks[i];
        if (role[i] == 1) oth[no++] = i;
        if (role[i] != 2) continue;
        int kind = track_kind(tr);
        uint32_t slot = fill[kind]++;
        uint32_t bpos = place[kind_first[kind] + slot / MAREYI_CLIP_LANES];
        struct mareyi_clip_block *b = &bl[bpos];
        int lane = (int)(slot % MAREYI_CLIP_LANES);
        const marey_curve *c = &tr->curve;
        uint32_t n = c->key_count, dim = c->dim;
        size_t kv = kbase[bpos] + (size_t)lane; /* key 0 of the lane; key k at kv + 8 k */
        memcpy(times + kt, c->times, n * sizeof(float));
        /* The block's interleaved times, this lane and the padding lanes after it. */
        size_t ib = key_total + 2 + kbase[bpos] + (size_t)bpos * 2 * MAREYI_CLIP_LANES;
        for (uint32_t k = 0; k < longest[bpos] + 2; k++)
            for (int l = lane; l < MAREYI_CLIP_LANES; l++)
                times[ib + (size_t)k * MAREYI_CLIP_LANES + (size_t)l] = c->times[k < n ? k : n - 1];
        for (uint32_t k = 0; k < n; k++) {
            const float *s = c->values + (size_t)k * dim;
            for (int l = lane; l < MAREYI_CLIP_LANES; l++) {
                /* This lane, and copies for the padding lanes after it (a later lane of
                 * the block overwrites its own). */
                float *d = keys + 4 * (kv + (size_t)k * MAREYI_CLIP_LANES + (size_t)(l - lane));
                d[0] = s[0];
                d[1] = s[1];
                d[2] = s[2];
                d[3] = dim == 4 ? s[3] : 0.0f;
            }
        }
        bool unit = c->type == MAREY_CURVE_QUAT;
        for (uint32_t k = 0; k < n && unit; k++) unit = key_unit(keys + 4 * (kv + (size_t)k * MAREYI_CLIP_LANES));
        b->kind = (uint32_t)kind;
        b->kbase = (int32_t)kbase[bpos];
        b->ibase = (int32_t)ib;
        b->lanes = (uint32_t)lane + 1;
        /* Lanes past the last real one repeat it: the same track written twice. */
        for (int l = lane; l < MAREYI_CLIP_LANES; l++) {
            b->toff[l] = (int32_t)kt;
            b->voff[l] = (int32_t)(kv + (size_t)(l - lane));
            b->last[l] = (int32_t)(n - 2);
            b->t_first[l] = c->times[0];
            b->t_last[l] = c->times[n - 1];
            b->offset[l] = channel_offset(tr);
            b->track[l] = i;
            if (unit)
                b->unit_lanes |= 1u << l;
            else
                b->unit_lanes &= ~(1u << l);
        }
        kt += n;
    }
    out->clip = clip;
    out->joint_count = joint_count;
    out->block_count = blocks;
    out->other_count = others;
    out->cursor_count = blocks * MAREYI_CLIP_LANES + others;
    out->blocks = bl;
    out->times = times;
    out->keys = keys;
    out->others = oth;
    out->skipped = skipped;
    return MAREY_OK;
}

void mareyi_clip_blocks_scalar(const marey_clip_runtime *rt, uint32_t begin, uint32_t end,
                               float lt, marey_curve_cursor *cursors, marey_transform *pose)
{
    for (uint32_t bi = begin; bi < end; bi++) {
        const struct mareyi_clip_block *b = &rt->blocks[bi];
        marey_curve_cursor *cur = cursors + (size_t)(bi - begin) * MAREYI_CLIP_LANES;
        for (int l = 0; l < (int)b->lanes; l++) {
            float tt;
            uint32_t k = mareyi_clip_lane_segment(rt, b, l, lt, cur[l].key, &tt);
            cur[l].key = k;
            mareyi_clip_lane_store(b, l, pose, mareyi_clip_lane_value(rt, b, l, k, tt));
        }
    }
}

/* The block kernel of a SIMD level (src/core/cpu.c); a scalar-only build (MAREY_NO_SIMD)
 * has only the reference. */
typedef void (*blocks_fn)(const marey_clip_runtime *rt, uint32_t begin, uint32_t end, float lt,
                          marey_curve_cursor *cursors, marey_transform *pose);

static blocks_fn blocks_kernel(marey_simd_level level)
{
    switch (level) {
#ifndef MAREY_NO_SIMD
    case MAREY_SIMD_AVX512: return mareyi_clip_blocks_avx512;
    case MAREY_SIMD_AVX2: return mareyi_clip_blocks_avx2;
#endif
    default: return mareyi_clip_blocks_scalar;
    }
}

marey_result marey_clip_runtime_sample(const marey_clip_runtime *rt, float t, marey_clip_wrap wrap,
                                       marey_curve_cursor *cursors, marey_transform *pose,
                                       uint32_t joint_count, const marey_morph_weights *morph)
{
    if (!rt || !rt->clip || joint_count != rt->joint_count || (joint_count && !pose))
        return MAREY_ERROR_INVALID_ARGUMENT;
    float lt = marey_clip_local_time(rt->clip, t, wrap);
    const blocks_fn blocks = blocks_kernel(mareyi_simd_level());
    if (cursors) {
        blocks(rt, 0, rt->block_count, lt, cursors, pose);
    } else {
        /* No cursors: fresh ones for each run of blocks (every search from scratch). */
        enum { RUN = 16 };
        marey_curve_cursor tmp[RUN * MAREYI_CLIP_LANES];
        for (uint32_t b = 0; b < rt->block_count; b += RUN) {
            uint32_t e = rt->block_count - b < RUN ? rt->block_count : b + RUN;
            memset(tmp, 0, sizeof tmp);
            blocks(rt, b, e, lt, tmp, pose);
        }
    }
    bool skipped = rt->skipped;
    marey_curve_cursor *oc = cursors ? cursors + (size_t)rt->block_count * MAREYI_CLIP_LANES : NULL;
    for (uint32_t i = 0; i < rt->other_count; i++)
        if (!mareyi_clip_sample_track(&rt->clip->tracks[rt->others[i]], lt, oc ? &oc[i] : NULL, pose,
                                      joint_count, morph))
            skipped = true;
    return skipped ? MAREY_ERROR_INVALID_DATA : MAREY_OK;
}
