/* libFuzzer target for the prepared clip runtime (marey_clip_prepare +
 * marey_clip_runtime_sample), differential against the reference sampler
 * (marey_clip_sample) on clips built from the input.
 *
 * The bytes describe up to 8 joints and 12 tracks: each track's joint, path,
 * interpolation (STEP, LINEAR, HERMITE, BEZIER, SQUAD), extrapolation and up to 24 keys
 * whose times (strictly increasing by construction, or not, when the input asks) and values
 * come from the input as floats (any bit pattern: NaN, infinities, denormals).
 *
 * Whatever the clip, neither sampler may crash or read out of bounds, and both give the
 * same return code. For a clip that marey_clip_validate accepts (a track on the joint past
 * the last is allowed: both samplers skip it) with times and values of modest size
 * (|x| ≤ 10⁶, so that no intermediate overflows in one order of operations and not in
 * the other), the poses agree within float rounding where the runtime's SIMD layout
 * reorders the arithmetic (STEP/LINEAR blocks): |a − b| ≤ 2⁻¹⁸ · max(1, |a|, |b|), a few
 * ulp of the largest operand for a lerp or slerp of values this size; and sampling with
 * cursors (a playback) gives exactly what sampling without them gives. An invalid clip's
 * values are unspecified (the samplers do not validate on every call). */
#include "marey/clip_runtime.h"
#include "marey/skeleton.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

typedef struct reader {
    const uint8_t *p;
    size_t n;
} reader;

static uint8_t u8(reader *r)
{
    if (!r->n) return 0;
    r->n--;
    return *r->p++;
}

static float f32(reader *r)
{
    uint32_t b = 0;
    for (int i = 0; i < 4; i++) b |= (uint32_t)u8(r) << (8 * i);
    float f;
    memcpy(&f, &b, 4);
    return f;
}

/* A bounded float from one byte: key values in [-4, 4) in steps of 1/32, so that most
 * inputs exercise the numeric paths rather than NaN. */
static float small(reader *r) { return ((float)u8(r) - 128.0f) / 32.0f; }

enum { JOINTS = 8, TRACKS = 12, KEYS = 24 };

static bool close_enough(float a, float b)
{
    if (!isfinite(a) || !isfinite(b)) return !isfinite(a) == !isfinite(b) || (isnan(a) && isnan(b));
    float m = fmaxf(1.0f, fmaxf(fabsf(a), fabsf(b)));
    return fabsf(a - b) <= m * 0x1p-18f;
}

static void same_pose(const marey_transform *a, const marey_transform *b, uint32_t n)
{
    for (uint32_t j = 0; j < n; j++) {
        const float *x = (const float *)&a[j], *y = (const float *)&b[j];
        for (size_t k = 0; k < sizeof a[j] / sizeof(float); k++)
            if (!close_enough(x[k], y[k])) abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    reader r = {data, size};
    static float times[TRACKS][KEYS], values[TRACKS][KEYS * 4], tin[TRACKS][KEYS * 4],
        tout[TRACKS][KEYS * 4], handles[TRACKS][KEYS * 4 * 4];
    marey_track tracks[TRACKS];
    memset(tracks, 0, sizeof tracks);
    uint32_t joint_count = 1 + u8(&r) % JOINTS;
    uint32_t track_count = u8(&r) % (TRACKS + 1);
    uint8_t flags = u8(&r);
    bool raw_floats = flags & 1; /* any bit pattern for times and values */
    for (uint32_t i = 0; i < track_count; i++) {
        marey_track *t = &tracks[i];
        marey_curve *c = &t->curve;
        uint8_t h = u8(&r);
        t->joint = u8(&r) % (joint_count + 1); /* one past the end: a skipped track */
        t->path = (marey_track_path)(h % 3);   /* translation, rotation, scale */
        c->type = t->path == MAREY_TRACK_ROTATION ? MAREY_CURVE_QUAT : MAREY_CURVE_SCALAR;
        c->dim = t->path == MAREY_TRACK_ROTATION ? 4 : 3;
        c->interp = (marey_interp)((h >> 2) % MAREY_INTERP_COUNT);
        uint8_t e = u8(&r);
        c->pre = (marey_extrap)(e % MAREY_EXTRAP_COUNT);
        c->post = (marey_extrap)((e / MAREY_EXTRAP_COUNT) % MAREY_EXTRAP_COUNT);
        c->key_count = 1 + u8(&r) % KEYS;
        float time = 0;
        for (uint32_t k = 0; k < c->key_count; k++) {
            time += raw_floats ? f32(&r) : (1.0f + (float)u8(&r)) / 64.0f;
            times[i][k] = time;
            for (uint32_t d = 0; d < c->dim; d++) {
                size_t at = (size_t)k * c->dim + d;
                values[i][at] = raw_floats ? f32(&r) : small(&r);
                tin[i][at] = small(&r);
                tout[i][at] = small(&r);
                for (int s = 0; s < 2; s++) {
                    /* Handles a third of the way to the neighbouring keys, moved a little. */
                    handles[i][at * 4 + (size_t)s * 2] = time + (s ? 1.0f : -1.0f) * (float)(u8(&r) % 8) / 256.0f;
                    handles[i][at * 4 + (size_t)s * 2 + 1] = small(&r);
                }
            }
        }
        c->times = times[i];
        c->values = values[i];
        c->in_tangents = tin[i];
        c->out_tangents = tout[i];
        c->handles = handles[i];
    }
    marey_clip clip = {NULL, 0, track_count, tracks};
    clip.duration = marey_clip_compute_duration(&clip);
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_clip_runtime rt;
    marey_error err;
    if (marey_clip_prepare(&clip, joint_count, &arena, &rt, &err) != MAREY_OK) {
        marey_arena_reset(&arena);
        return 0;
    }
    /* Comparable: valid (joint_count + 1 lets the skipped track through) and modest. */
    bool comparable = marey_clip_validate(&clip, joint_count + 1, NULL, &err) == MAREY_OK;
    for (uint32_t i = 0; comparable && i < track_count; i++) {
        const marey_curve *c = &tracks[i].curve;
        for (uint32_t k = 0; k < c->key_count; k++) {
            comparable &= fabsf(c->times[k]) <= 1e6f;
            for (uint32_t d = 0; d < c->dim; d++) comparable &= fabsf(c->values[(size_t)k * c->dim + d]) <= 1e6f;
        }
    }
    marey_transform ref[JOINTS], run[JOINTS], seq[JOINTS];
    marey_curve_cursor cur_ref[TRACKS + 1], cur_rt[TRACKS * 8 + 8];
    memset(cur_ref, 0, sizeof cur_ref);
    if (rt.cursor_count > sizeof cur_rt / sizeof cur_rt[0]) abort();
    memset(cur_rt, 0, sizeof cur_rt);
    marey_clip_wrap wrap = (flags >> 1) & 1 ? MAREY_CLIP_LOOP : MAREY_CLIP_CLAMP;
    float span = isfinite(clip.duration) ? clip.duration : 1.0f;
    for (int s = 0; s < 16; s++) {
        /* Times before, inside and past the clip, in order (a playback) then anywhere. */
        float t = s < 12 ? span * ((float)s - 2.0f) / 8.0f : f32(&r);
        if (comparable && !(fabsf(t) <= 1e6f)) t = 0.5f * span; /* a modest time too */
        for (uint32_t j = 0; j < joint_count; j++) ref[j] = run[j] = seq[j] = marey_transform_identity();
        marey_result a = marey_clip_sample(&clip, t, wrap, NULL, ref, joint_count, NULL);
        marey_result b = marey_clip_runtime_sample(&rt, t, wrap, NULL, run, joint_count, NULL);
        marey_result c = marey_clip_runtime_sample(&rt, t, wrap, cur_rt, seq, joint_count, NULL);
        if (a != b || b != c) abort();
        if (comparable && (a == MAREY_OK || a == MAREY_ERROR_UNSUPPORTED)) {
            same_pose(ref, run, joint_count);
            if (memcmp(run, seq, joint_count * sizeof run[0])) abort(); /* cursors change nothing */
        }
    }
    marey_arena_reset(&arena);
    return 0;
}
