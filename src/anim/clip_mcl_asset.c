/* A loaded .mcl as an asset (marey_mcl_to_asset): the skeleton it was compressed on and
 * one clip with a key at every grid frame, so that everything that takes an asset (the
 * player, the glTF and BVH writers, marey info and sample) takes a compressed clip too.
 *
 * The keys are the runtime's own output at the grid frames (marey_mcl_sample), so the
 * asset's clip equals the compressed clip at every grid frame, bit for bit. Between grid
 * frames the two differ only in how rotations are blended: the asset's curves slerp,
 * the runtime nlerps with Kapoulkine's correction (within 1e-4 rad of slerp); translations
 * and scales are lerp in both, and a segment that kept every s-th frame is linear between
 * its kept samples, so the grid frames in between lie on that line.
 *
 * marey_mcl_quantize_rotations rounds such an asset's rotation keys to normalised
 * integers where the compressor's metric, measured against the source, allows it. */
#include "clip_mcl_internal.h"
#include "marey/asset.h"

#include <stdlib.h>

/* Grid frame i is at i * period, the last one at the duration (the runtime's mapping);
 * float rounding must not make two times equal, since curve times strictly increase. */
static bool grid_times(const marey_mcl *m, float *times)
{
    uint32_t n = m->frame_count;
    for (uint32_t i = 0; i < n; i++) {
        times[i] = i + 1 == n && n > 1 ? m->duration : (float)((double)i * m->period);
        if (i && !(times[i] > times[i - 1])) return false;
    }
    return true;
}

static bool channel_changes(const marey_transform *frames, uint32_t n, uint32_t stride, uint32_t j,
                            int channel)
{
    const marey_transform *a = &frames[j];
    for (uint32_t f = 1; f < n; f++) {
        const marey_transform *b = &frames[(size_t)f * stride + j];
        bool same = channel == MAREYI_MCL_TRANSLATION ? !memcmp(&a->translation, &b->translation, sizeof a->translation)
                    : channel == MAREYI_MCL_ROTATION  ? !memcmp(&a->rotation, &b->rotation, sizeof a->rotation)
                                                      : !memcmp(&a->scale, &b->scale, sizeof a->scale);
        if (!same) return true;
    }
    return false;
}

static bool channel_steps(const marey_mcl *m, uint32_t j, int channel)
{
    for (uint32_t k = 0; k < m->track_count; k++)
        if (m->tracks[k].joint == j && m->tracks[k].channel == channel) return m->tracks[k].step != 0;
    return false;
}

/* The grid frames that get a key: every one, or each segment's kept samples (its first
 * frame, every stride-th after it, its last; a boundary frame once). Returns the count. */
static uint32_t key_frames(const marey_mcl *m, bool kept, uint32_t *frames)
{
    uint32_t nf = m->frame_count ? m->frame_count : 1, k = 0;
    if (!kept) {
        for (uint32_t f = 0; f < nf; f++) frames[f] = f;
        return nf;
    }
    for (uint32_t s = 0; s < m->segment_count; s++) {
        const struct mareyi_mcl_segment *sg = &m->segments[s];
        for (uint32_t i = 0; i < sg->sample_count; i++) {
            uint32_t f = sg->first_frame + (i + 1 == sg->sample_count ? sg->length : i * sg->stride);
            if (k == 0 || f > frames[k - 1]) frames[k++] = f;
        }
    }
    return k;
}

static marey_result to_asset(const marey_mcl *mcl, const marey_load_options *options, bool kept,
                             marey_asset **out, marey_error *error)
{
    if (out) *out = NULL;
    if (!mcl || !out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "mcl and out must not be NULL");
    const uint32_t nj = mcl->joint_count, nf = mcl->frame_count ? mcl->frame_count : 1;
    const marey_allocator *al = options ? &options->allocator : NULL;
    /* The poses at every frame are scratch outside the asset's arena: held to the same
     * limit as the arena (options->memory_limit, 0: 1 GiB), so that a small file claiming
     * many frames of many joints fails instead of exhausting memory. */
    uint64_t limit = options && options->memory_limit ? options->memory_limit : (uint64_t)1 << 30;
    if ((uint64_t)nj * nf * sizeof(marey_transform) > limit)
        return mareyi_fail(error, MAREY_ERROR_LIMIT, "%u joints by %u frames: past the memory limit (%llu bytes)",
                           nj, nf, (unsigned long long)limit);
    size_t frames_size = (size_t)nj * nf * sizeof(marey_transform), grid_size = (size_t)nf * (sizeof(float) + 4);
    marey_transform *frames = marey_alloc(al, frames_size ? frames_size : 1);
    float *grid = marey_alloc(al, grid_size);
    uint32_t *keyf = grid ? (uint32_t *)(grid + nf) : NULL;
    marey_mcl_cursor cursor = {0};
    marey_asset *asset = NULL;
    marey_result r = MAREY_ERROR_OUT_OF_MEMORY;
    if (!frames || !grid || marey_mcl_cursor_init(&cursor, mcl, al) != MAREY_OK) goto oom;
    asset = marey_asset_create(options);
    if (!asset) goto oom;
    marey_arena *ar = &asset->arena;
    if (!grid_times(mcl, grid)) {
        r = mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "grid frames %g s apart do not fit float times",
                        mcl->period);
        goto fail;
    }
    /* nk keys; frames[] holds the pose at each. */
    const uint32_t nk = key_frames(mcl, kept, keyf);
    float *times = marey_arena_array(ar, nk, sizeof *times);
    if (!times) goto oom;
    for (uint32_t f = 0; f < nk; f++) {
        times[f] = grid[keyf[f]];
        (void)marey_mcl_sample(mcl, times[f], MAREY_CLIP_CLAMP, &cursor, frames + (size_t)f * nj, nj);
    }

    /* The skeleton: one node per joint, rest transforms the pose at time 0. */
    marey_node *nodes = marey_arena_array(ar, nj ? nj : 1, sizeof *nodes);
    marey_transform *rest = marey_arena_array(ar, nj ? nj : 1, sizeof *rest);
    if (!nodes || !rest) goto oom;
    for (uint32_t j = 0; j < nj; j++) {
        nodes[j].name = mcl->names[j][0] ? marey_arena_strdup(ar, mcl->names[j]) : NULL;
        if (mcl->names[j][0] && !nodes[j].name) goto oom;
        nodes[j].parent = mcl->parents[j];
        nodes[j].mesh = nodes[j].skin = nodes[j].camera = -1;
        nodes[j].in_scene = true;
        rest[j] = frames[j];
    }
    asset->nodes = nodes;
    asset->node_count = nj;
    if ((r = marey_asset_build_skeleton(asset, rest, error)) != MAREY_OK) goto fail;

    /* One track per channel that changes over the clip, a key at every grid frame. */
    uint32_t nt = 0;
    for (uint32_t j = 0; j < nj; j++)
        for (int c = 0; c < 3; c++) nt += channel_changes(frames, nk, nj, j, c);
    marey_clip *clip = marey_arena_alloc(ar, sizeof *clip);
    marey_track *tracks = marey_arena_array(ar, nt ? nt : 1, sizeof *tracks);
    if (!clip || !tracks) goto oom;
    clip->name = mcl->name[0] ? marey_arena_strdup(ar, mcl->name) : NULL;
    if (mcl->name[0] && !clip->name) goto oom;
    uint32_t k = 0;
    for (uint32_t j = 0; j < nj; j++)
        for (int c = 0; c < 3; c++) {
            if (!channel_changes(frames, nk, nj, j, c)) continue;
            uint32_t dim = c == MAREYI_MCL_ROTATION ? 4 : 3;
            float *v = marey_arena_array(ar, (size_t)nk * dim, sizeof *v);
            if (!v) goto oom;
            for (uint32_t f = 0; f < nk; f++) {
                const marey_transform *x = &frames[(size_t)f * nj + j];
                const float *src = c == MAREYI_MCL_TRANSLATION ? &x->translation.x
                                   : c == MAREYI_MCL_ROTATION  ? &x->rotation.x
                                                               : &x->scale.x;
                memcpy(v + (size_t)f * dim, src, dim * sizeof *v);
            }
            marey_track *t = &tracks[k++];
            t->joint = nodes[j].joint;
            t->path = c == MAREYI_MCL_TRANSLATION ? MAREY_TRACK_TRANSLATION
                      : c == MAREYI_MCL_ROTATION  ? MAREY_TRACK_ROTATION
                                                  : MAREY_TRACK_SCALE;
            if (c == MAREYI_MCL_ROTATION) {
                /* Sign continuity for viewers that do not take the shorter arc. */
                (void)marey_curve_quat_make_continuous(v, nk);
                t->curve.type = MAREY_CURVE_QUAT;
            }
            t->curve.dim = dim;
            t->curve.key_count = nk;
            t->curve.times = times;
            t->curve.values = v;
            t->curve.interp = channel_steps(mcl, j, c) ? MAREY_INTERP_STEP : MAREY_INTERP_LINEAR;
        }
    clip->track_count = nt;
    clip->tracks = tracks;
    clip->duration = nt ? marey_clip_compute_duration(clip) : 0;
    asset->clips = clip;
    asset->clip_count = 1;
    marey_mcl_cursor_free(&cursor);
    marey_free(al, frames, frames_size ? frames_size : 1);
    marey_free(al, grid, grid_size);
    *out = asset;
    return MAREY_OK;
oom:
    r = mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
fail:
    marey_asset_free(asset);
    marey_mcl_cursor_free(&cursor);
    if (frames) marey_free(al, frames, frames_size ? frames_size : 1);
    if (grid) marey_free(al, grid, grid_size);
    return r;
}

marey_result marey_mcl_to_asset(const marey_mcl *mcl, const marey_load_options *options, marey_asset **out,
                                marey_error *error)
{
    return to_asset(mcl, options, false, out, error);
}

marey_result marey_mcl_to_asset_kept(const marey_mcl *mcl, const marey_load_options *options, marey_asset **out,
                                     marey_error *error)
{
    return to_asset(mcl, options, true, out, error);
}

/* ---- normalised-integer rotation keys (marey_mcl_quantize_rotations) ---------------------- */

enum { LEVEL_BYTE = 0, LEVEL_SHORT = 1, LEVEL_FLOAT = 2 };
static const double level_scale[2] = {127.0, 32767.0};

/* The validator's bound on a rotation output's length is |len - 1| <= 0.00769 (about one
 * 8-bit step); byte keys must stay inside it with a margin. */
#define UNIT_SLACK 0.0075

typedef struct quant_ctx {
    const marey_skeleton *sk;
    const marey_clip *kept;
    const marey_transform *rest; /* the kept asset's rest pose, in joint order */
    const uint32_t *joint_of;    /* skeleton joint j -> kept joint */
    uint32_t J, ns;
    const float *times;          /* ns sample times */
    const marey_transform *src;  /* ns * J object transforms of the source */
    marey_transform *pose, *obj; /* J each */
    double *errs;                /* ns * J */
    float D;
} quant_ctx;

static void object_space(const marey_skeleton *sk, const marey_transform *local, marey_transform *obj)
{
    for (uint32_t j = 0; j < sk->joint_count; j++) {
        marey_transform t = local[j];
        float l = marey_quat_length(t.rotation);
        if (l > 0) t.rotation = marey_quat_scale(t.rotation, 1.0f / l);
        obj[j] = sk->parents[j] < 0 ? t : marey_transform_mul(obj[sk->parents[j]], t);
    }
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The kept clip as it is now against the source: the largest virtual-vertex displacement,
 * and with p99 != NULL the 99th percentile, over every sample time and joint. */
static double quant_error(quant_ctx *q, double *p99)
{
    const uint32_t J = q->J;
    double worst = 0;
    for (uint32_t s = 0; s < q->ns; s++) {
        memcpy(q->pose, q->rest, J * sizeof *q->pose);
        (void)marey_clip_sample(q->kept, q->times[s], MAREY_CLIP_CLAMP, NULL, q->pose, J, NULL);
        /* kept joint order -> skeleton order */
        for (uint32_t j = 0; j < J; j++) q->obj[j] = q->pose[q->joint_of[j]];
        memcpy(q->pose, q->obj, J * sizeof *q->pose);
        object_space(q->sk, q->pose, q->obj);
        const marey_transform *o = q->src + (size_t)s * J;
        for (uint32_t j = 0; j < J; j++) {
            double e = 0;
            for (int ax = 0; ax < 3; ax++) {
                marey_vec3 v = marey_vec3_make(ax == 0 ? q->D : 0, ax == 1 ? q->D : 0, ax == 2 ? q->D : 0);
                marey_vec3 pa = marey_transform_point(o[j], v), pb = marey_transform_point(q->obj[j], v);
                double dx = (double)pa.x - pb.x, dy = (double)pa.y - pb.y, dz = (double)pa.z - pb.z;
                double d = sqrt(dx * dx + dy * dy + dz * dz);
                if (d > e) e = d;
            }
            q->errs[(size_t)s * J + j] = e;
            if (e > worst) worst = e;
        }
    }
    if (p99) {
        size_t ne = (size_t)q->ns * J;
        qsort(q->errs, ne, sizeof *q->errs, cmp_double);
        *p99 = ne ? q->errs[(size_t)(0.99 * (double)(ne - 1))] : 0;
    }
    return worst;
}

/* Track values at a level: float as kept, or each component rounded to c / scale, the
 * value a glTF reader decodes (glTF 2.0 3.11: max(c / 127, -1), max(c / 32767, -1), in
 * double, then float, as marey's loader does). False when a byte key's length leaves
 * UNIT_SLACK. */
static bool set_level(float *v, const float *orig, uint32_t count, int level)
{
    if (level == LEVEL_FLOAT) {
        memcpy(v, orig, (size_t)count * 4 * sizeof *v);
        return true;
    }
    const double sc = level_scale[level];
    bool unit = true;
    for (uint32_t k = 0; k < count; k++) {
        double l2 = 0;
        for (int c = 0; c < 4; c++) {
            double x = nearbyint((double)orig[4 * k + c] * sc);
            if (x > sc) x = sc;
            if (x < -sc) x = -sc;
            v[4 * k + c] = (float)(x / sc);
            l2 += (double)v[4 * k + c] * v[4 * k + c];
        }
        if (fabs(sqrt(l2) - 1.0) > UNIT_SLACK) unit = false;
    }
    return unit;
}

marey_result marey_mcl_quantize_rotations(const marey_mcl *mcl, const marey_skeleton *skeleton,
                                          const marey_clip *source, marey_asset *kept,
                                          marey_quantize_stats *stats, marey_error *error)
{
    if (stats) memset(stats, 0, sizeof *stats);
    if (!mcl || !skeleton || !source || !kept)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "mcl, skeleton, source and kept must not be NULL");
    const uint32_t J = skeleton->joint_count;
    if (J != mcl->joint_count || kept->skeleton.joint_count != J || kept->clip_count != 1 ||
        kept->node_count != J)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "kept must be marey_mcl_to_asset_kept of the .mcl, skeleton the one it was compressed on "
                           "(%u joints)", mcl->joint_count);
    marey_clip *clip = &kept->clips[0];
    const marey_allocator *al = &kept->arena.allocator;
    const uint32_t n = mcl->frame_count ? mcl->frame_count : 1, ns = 2 * n - 1;
    /* The tracks that may change: rotations, LINEAR or STEP (as marey_mcl_to_asset_kept
     * makes them). */
    uint32_t R = 0, keys = 0;
    for (uint32_t t = 0; t < clip->track_count; t++)
        if (clip->tracks[t].path == MAREY_TRACK_ROTATION && clip->tracks[t].curve.dim == 4) {
            R++;
            keys += clip->tracks[t].curve.key_count;
        }
    size_t sz_times = (size_t)ns * sizeof(float) + (size_t)n * sizeof(float);
    size_t sz_src = (size_t)ns * J * sizeof(marey_transform), sz_pose = 3 * (size_t)J * sizeof(marey_transform);
    size_t sz_errs = (size_t)ns * J * sizeof(double), sz_map = (size_t)J * sizeof(uint32_t);
    size_t sz_orig = (size_t)keys * 4 * sizeof(float), sz_r = (size_t)R * (sizeof(uint32_t) + 3 * sizeof(double) + 2);
    size_t total = sz_times + sz_src + sz_pose + sz_errs + sz_map + sz_orig + sz_r + 64;
    uint8_t *mem = marey_alloc(al, total);
    if (!mem) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (%zu bytes)", total);
    uint8_t *at = mem;
#define TAKE(type, name, bytes)                                                                  \
    type *name = (type *)(void *)at;                                                             \
    at += ((bytes) + 7) & ~(size_t)7
    TAKE(marey_transform, src, sz_src);
    TAKE(marey_transform, pose, sz_pose);
    TAKE(double, errs, sz_errs);
    TAKE(double, solo, (size_t)R * 3 * sizeof(double));
    TAKE(float, times, sz_times);
    TAKE(float, orig, sz_orig);
    TAKE(uint32_t, joint_of, sz_map);
    TAKE(uint32_t, rtrack, (size_t)R * sizeof(uint32_t));
    TAKE(uint8_t, level, R);
    TAKE(uint8_t, byte_ok, R);
#undef TAKE
    float *grid = times + ns;
    marey_result r = MAREY_OK;
    if (!grid_times(mcl, grid)) {
        r = mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "grid frames %g s apart do not fit float times", mcl->period);
        goto done;
    }
    for (uint32_t i = 0; i < n; i++) {
        times[2 * i] = grid[i];
        if (i + 1 < n) times[2 * i + 1] = (float)(0.5 * ((double)grid[i] + grid[i + 1]));
    }
    for (uint32_t j = 0; j < J; j++) joint_of[j] = kept->nodes[j].joint;
    marey_transform *p = pose, *o = pose + J, *rest = pose + 2 * J;
    memcpy(rest, kept->skeleton.rest, J * sizeof *rest); /* kept joint order, as sampled */
    for (uint32_t s = 0; s < ns; s++) {
        marey_skeleton_rest_pose(skeleton, p);
        (void)marey_clip_sample(source, times[s], MAREY_CLIP_CLAMP, NULL, p, J, NULL);
        object_space(skeleton, p, src + (size_t)s * J);
    }
    quant_ctx q = {skeleton, clip, rest, joint_of, J, ns, times, src, p, o, errs, mcl->distance};
    /* The rotation tracks and their float keys. */
    {
        uint32_t i = 0;
        float *ov = orig;
        for (uint32_t t = 0; t < clip->track_count; t++) {
            const marey_curve *c = &clip->tracks[t].curve;
            if (clip->tracks[t].path != MAREY_TRACK_ROTATION || c->dim != 4) continue;
            rtrack[i++] = t;
            memcpy(ov, c->values, (size_t)c->key_count * 4 * sizeof *ov);
            ov += (size_t)c->key_count * 4;
        }
    }
    const double base = quant_error(&q, NULL);
    /* Quantisation may not take the error past the bound, or past what the float keys
     * already have where they are over it (a segment-boundary frame; see the header). */
    const double bound = base > (double)mcl->error ? base : (double)mcl->error;
    /* Each track alone at each level, the others float. */
    float *ov = orig;
    for (uint32_t i = 0; i < R; i++) {
        marey_curve *c = &clip->tracks[rtrack[i]].curve;
        float *v = (float *)(uintptr_t)c->values;
        byte_ok[i] = set_level(v, ov, c->key_count, LEVEL_BYTE);
        solo[3 * i + LEVEL_BYTE] = byte_ok[i] ? quant_error(&q, NULL) : INFINITY;
        (void)set_level(v, ov, c->key_count, LEVEL_SHORT);
        solo[3 * i + LEVEL_SHORT] = quant_error(&q, NULL);
        solo[3 * i + LEVEL_FLOAT] = base;
        level[i] = solo[3 * i + LEVEL_BYTE] <= bound ? LEVEL_BYTE : solo[3 * i + LEVEL_SHORT] <= bound ? LEVEL_SHORT
                                                                                                   : LEVEL_FLOAT;
        (void)set_level(v, ov, c->key_count, level[i]);
        ov += (size_t)c->key_count * 4;
    }
    /* All together; while over the bound, the track whose level adds the most error
     * alone goes one level up (byte to short to float). */
    double worst = quant_error(&q, NULL);
    while (worst > bound) {
        uint32_t pick = UINT32_MAX;
        double most = -1;
        for (uint32_t i = 0; i < R; i++)
            if (level[i] != LEVEL_FLOAT && solo[3 * i + level[i]] > most) most = solo[3 * i + level[i]], pick = i;
        if (pick == UINT32_MAX) break; /* all float: the kept keys as they were */
        level[pick]++;
        float *pv = orig;
        for (uint32_t i = 0; i < pick; i++) pv += (size_t)clip->tracks[rtrack[i]].curve.key_count * 4;
        marey_curve *c = &clip->tracks[rtrack[pick]].curve;
        (void)set_level((float *)(uintptr_t)c->values, pv, c->key_count, level[pick]);
        worst = quant_error(&q, NULL);
    }
    double p99 = 0;
    worst = quant_error(&q, &p99);
    if (stats) {
        for (uint32_t i = 0; i < R; i++) {
            if (level[i] == LEVEL_BYTE) stats->byte_tracks++;
            else if (level[i] == LEVEL_SHORT) stats->short_tracks++;
            else stats->float_tracks++;
        }
        stats->max_error = (float)worst;
        stats->p99_error = (float)p99;
        stats->float_max_error = (float)base;
    }
done:
    marey_free(al, mem, total);
    return r;
}
