/* Clips: duration, validation and sampling into a pose.
 *
 * Sampling is the hot path of playback: for each track, find the key segment holding the
 * time (the cursor makes that O(1) for sequential times), interpolate, write one channel
 * of one joint. Tracks with uniform STEP or LINEAR interpolation, which is what nearly
 * every file holds, are interpolated inline here; anything else goes through
 * marey_curve_eval, which is the definition that the inline path must agree with. */
#include "marey/skeleton.h"

#include "clip_internal.h"
#include "internal.h"

#include <math.h>
#include <string.h>

float marey_clip_compute_duration(const marey_clip *clip)
{
    if (!clip || !clip->tracks) return 0.0f;
    float d = 0.0f;
    for (uint32_t i = 0; i < clip->track_count; i++) {
        const marey_curve *c = &clip->tracks[i].curve;
        if (c->key_count && c->times) {
            float last = c->times[c->key_count - 1];
            if (last > d) d = last;
        }
    }
    return d;
}

float marey_clip_local_time(const marey_clip *clip, float t, marey_clip_wrap wrap)
{
    float d = clip ? clip->duration : 0.0f;
    if (!(d > 0.0f) || t != t) return 0.0f;
    if (wrap == MAREY_CLIP_LOOP) {
        if (!isfinite(t)) return 0.0f;
        /* Double precision: t - floor(t/d) d stays exact enough after hours of playback,
         * and the result is put back inside [0, d) when float rounding lands on d. */
        double dd = d, local = (double)t - floor((double)t / dd) * dd;
        float r = (float)local;
        if (r >= d || r < 0.0f) r = 0.0f;
        return r;
    }
    return t < 0.0f ? 0.0f : (t > d ? d : t);
}

static const char *const track_path_names[MAREY_TRACK_PATH_COUNT] = {"translation", "rotation", "scale",
                                                                      "weights"};

const char *marey_track_path_name(marey_track_path path)
{
    return (unsigned)path < MAREY_TRACK_PATH_COUNT ? track_path_names[path] : NULL;
}

/* For messages, where the path may be out of range: "?" then. */
static const char *path_name(marey_track_path p)
{
    const char *n = marey_track_path_name(p);
    return n ? n : "?";
}

/* Whether a track can be sampled into a pose of joint_count joints with these morph
 * weights; the reason goes to `why` when it cannot. */
static bool track_fits(const marey_track *tr, uint32_t joint_count, const marey_morph_weights *morph,
                       const char **why)
{
    const marey_curve *c = &tr->curve;
    if (tr->joint >= joint_count) {
        *why = "joint out of range";
        return false;
    }
    if (!c->key_count || !c->times || !c->values || !c->dim) {
        *why = "curve has no keys";
        return false;
    }
    switch (tr->path) {
    case MAREY_TRACK_TRANSLATION:
    case MAREY_TRACK_SCALE:
        if (c->dim != 3 || c->type != MAREY_CURVE_SCALAR) {
            *why = "curve must be a scalar curve of dim 3";
            return false;
        }
        return true;
    case MAREY_TRACK_ROTATION:
        if (c->dim != 4 || c->type != MAREY_CURVE_QUAT) {
            *why = "curve must be a quaternion curve (dim 4)";
            return false;
        }
        return true;
    case MAREY_TRACK_WEIGHTS: {
        if (c->type != MAREY_CURVE_SCALAR) {
            *why = "weights curve must be scalar";
            return false;
        }
        if (!morph || !morph->offsets || !morph->weights) {
            *why = "no morph weight buffer given";
            return false;
        }
        uint32_t off = morph->offsets[tr->joint];
        if (off == MAREY_NO_MORPH || off > morph->count || c->dim > morph->count - off) {
            *why = "weights do not fit the joint's morph weight slot";
            return false;
        }
        return true;
    }
    default:
        *why = "unknown path";
        return false;
    }
}

marey_result marey_clip_validate(const marey_clip *clip, uint32_t joint_count,
                                 const marey_morph_weights *morph, marey_error *error)
{
    if (!clip) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "clip is NULL");
    if (clip->track_count && !clip->tracks)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "track_count %u but tracks is NULL",
                           clip->track_count);
    if (!isfinite(clip->duration) || clip->duration < 0.0f)
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "duration %g is not a finite time >= 0",
                           (double)clip->duration);
    for (uint32_t i = 0; i < clip->track_count; i++) {
        const marey_track *tr = &clip->tracks[i];
        const char *why = NULL;
        if ((unsigned)tr->path >= (unsigned)MAREY_TRACK_PATH_COUNT)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "tracks[%u]: path %d out of range",
                               i, (int)tr->path);
        if (tr->joint >= joint_count)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "tracks[%u] (joint %u %s): joint out of range (%u joints)", i,
                               tr->joint, path_name(tr->path), joint_count);
        marey_error cerr = {0};
        if (marey_curve_validate(&tr->curve, &cerr) != MAREY_OK)
            return mareyi_fail(error, cerr.result ? cerr.result : MAREY_ERROR_INVALID_DATA,
                               "tracks[%u] (joint %u %s): %s", i, tr->joint, path_name(tr->path),
                               cerr.message);
        if (!track_fits(tr, joint_count, morph, &why))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "tracks[%u] (joint %u %s): %s", i,
                               tr->joint, path_name(tr->path), why);
    }
    return MAREY_OK;
}

/* ---- sampling ------------------------------------------------------------------------------- */

/* WEIGHTS tracks (any dim) on the inline path, straight into the morph buffer. */
static void sample_simple_n(const marey_curve *c, uint32_t k, float tt, float *dst)
{
    uint32_t dim = c->dim;
    float u = segment_u(c->times, k, tt);
    const float *p = c->values + (size_t)k * dim, *q = p + dim;
    if (c->interp == MAREY_INTERP_STEP)
        memcpy(dst, u >= 1.0f ? q : p, dim * sizeof(float));
    else
        for (uint32_t j = 0; j < dim; j++) dst[j] = (1.0f - u) * p[j] + u * q[j];
}

/* The common shapes are checked inline; anything else takes the full check. */
static inline bool track_fits_fast(const marey_track *tr, uint32_t joint_count,
                                   const marey_morph_weights *morph)
{
    const marey_curve *c = &tr->curve;
    const char *why;
    bool ok = tr->joint < joint_count && c->times && c->values && c->key_count &&
              ((tr->path == MAREY_TRACK_ROTATION && c->type == MAREY_CURVE_QUAT && c->dim == 4) ||
               ((tr->path == MAREY_TRACK_TRANSLATION || tr->path == MAREY_TRACK_SCALE) &&
                c->type == MAREY_CURVE_SCALAR && c->dim == 3));
    return ok || track_fits(tr, joint_count, morph, &why);
}

/* The segment last found, for the next track: tracks often share one times array (glTF
 * samplers share input accessors), so the segment found for one serves the next. */
typedef struct segment_memo {
    const float *times;
    uint32_t n, k;
} segment_memo;

/* Samples a track that fits (track_fits_fast) at clip time lt, held inside its own keys
 * (glTF clamps each sampler), into the pose or the morph weights. memo: NULL, or the
 * segment memo of the tracks sampled before (rotation, translation and scale tracks). */
static inline void sample_fitting_track(const marey_track *tr, float lt, marey_curve_cursor *cur,
                                        marey_transform *pose, const marey_morph_weights *morph,
                                        segment_memo *memo)
{
    const marey_curve *c = &tr->curve;
    const float *ts = c->times;
    uint32_t n = c->key_count;
    float tt = lt < ts[0] ? ts[0] : (lt > ts[n - 1] ? ts[n - 1] : lt);
    if (tr->path == MAREY_TRACK_WEIGHTS) {
        float *dst = morph->weights + morph->offsets[tr->joint];
        if (track_simple(c)) {
            uint32_t k = find_segment(ts, n, tt, cur ? cur->key : 0);
            if (cur) cur->key = k;
            sample_simple_n(c, k, tt, dst);
        } else if (n == 1) {
            memcpy(dst, c->values, c->dim * sizeof(float));
        } else {
            marey_curve_eval(c, tt, cur, dst, NULL);
        }
        return;
    }
    marey_quat v;
    if (track_simple(c)) {
        uint32_t k;
        if (memo && ts == memo->times && n == memo->n)
            k = memo->k;
        else
            k = find_segment(ts, n, tt, cur ? cur->key : 0);
        if (memo) {
            memo->times = ts;
            memo->n = n;
            memo->k = k;
        }
        if (cur) cur->key = k;
        v = sample_simple(c, k, tt);
    } else {
        float tmp[4] = {0, 0, 0, 0};
        if (n == 1)
            memcpy(tmp, c->values, c->dim * sizeof(float));
        else
            marey_curve_eval(c, tt, cur, tmp, NULL);
        v = marey_quat_make(tmp[0], tmp[1], tmp[2], tmp[3]);
    }
    marey_transform *x = &pose[tr->joint];
    if (tr->path == MAREY_TRACK_ROTATION)
        x->rotation = v;
    else if (tr->path == MAREY_TRACK_TRANSLATION)
        x->translation = marey_vec3_make(v.x, v.y, v.z);
    else
        x->scale = marey_vec3_make(v.x, v.y, v.z);
}

bool mareyi_clip_sample_track(const marey_track *tr, float lt, marey_curve_cursor *cur,
                              marey_transform *pose, uint32_t joint_count,
                              const marey_morph_weights *morph)
{
    if (!track_fits_fast(tr, joint_count, morph)) return false;
    sample_fitting_track(tr, lt, cur, pose, morph, NULL);
    return true;
}

marey_result marey_clip_sample(const marey_clip *clip, float t, marey_clip_wrap wrap,
                               marey_curve_cursor *cursors, marey_transform *pose,
                               uint32_t joint_count, const marey_morph_weights *morph)
{
    if (!clip || (joint_count && !pose) || (clip->track_count && !clip->tracks))
        return MAREY_ERROR_INVALID_ARGUMENT;
    float lt = marey_clip_local_time(clip, t, wrap);
    bool skipped = false;
    segment_memo memo = {NULL, 0, 0};
    for (uint32_t i = 0; i < clip->track_count; i++) {
        const marey_track *tr = &clip->tracks[i];
        if (!track_fits_fast(tr, joint_count, morph)) {
            skipped = true;
            continue;
        }
        sample_fitting_track(tr, lt, cursors ? &cursors[i] : NULL, pose, morph, &memo);
    }
    return skipped ? MAREY_ERROR_INVALID_DATA : MAREY_OK;
}
