/* A loaded .mcl as an asset (marey_mcl_to_asset): the skeleton it was compressed on and
 * one clip with a key at every grid frame, so that everything that takes an asset (the
 * player, the glTF and BVH writers, marey info and sample) takes a compressed clip too.
 *
 * The keys are the runtime's own output at the grid frames (marey_mcl_sample), so the
 * asset's clip equals the compressed clip at every grid frame, bit for bit. Between grid
 * frames the two differ only in how rotations are blended: the asset's curves slerp,
 * the runtime nlerps with Kapoulkine's correction (within 1e-4 rad of slerp); translations
 * and scales are lerp in both, and a segment that kept every s-th frame is linear between
 * its kept samples, so the grid frames in between lie on that line. */
#include "clip_mcl_internal.h"
#include "marey/asset.h"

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
