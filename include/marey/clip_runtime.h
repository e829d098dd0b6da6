/* marey/clip_runtime.h — a clip prepared for fast playback.
 *
 * marey_clip_sample reads a clip as it was loaded: track by track, each with its own
 * arrays. For playback of the same clip frame after frame, marey_clip_prepare builds once
 * a runtime layout of it (the raw asset / runtime asset split of ozz-animation), and
 * marey_clip_runtime_sample evaluates it 8 tracks at a time:
 *
 *   - the STEP and LINEAR tracks without per-key modes (what nearly every file holds) are
 *     grouped by kind (translation or scale, rotation; step or linear) into blocks of 8;
 *     their key times are copied one track after another, and their keys as 4 floats each
 *     (x y z 0 for vec3s), so that a segment is two 16-byte loads;
 *   - a block's 8 cursors step forward with one comparison each, the keys are
 *     interpolated 8 lanes wide (AVX2 where the CPU has it, else a scalar loop over the
 *     same layout), and only lanes whose cursor is off by more than a step (random times,
 *     looping back) search their keys one by one;
 *   - every other track (Hermite, Bézier, squad, per-key modes, a single key, morph
 *     weights) is sampled one by one, as marey_clip_sample does.
 *
 * The result is bit for bit that of marey_clip_sample on the same clip (same segments,
 * same operations in the same order; tested), with one exception: when two tracks drive
 * the same channel of the same joint, both samplers give the later track's value, since
 * the earlier one is overwritten anyway, but the runtime does not evaluate the earlier one.
 *
 * The runtime refers to the clip (its name, duration and the tracks sampled one by one),
 * which must outlive it and stay unchanged; the copies live in the arena given to
 * marey_clip_prepare, freed with it. Sampling allocates nothing.
 */
#ifndef MAREY_CLIP_RUNTIME_H
#define MAREY_CLIP_RUNTIME_H

#include "marey/core.h"
#include "marey/skeleton.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

struct mareyi_clip_block;

/* Built by marey_clip_prepare; read-only afterwards (one runtime may serve many threads,
 * each with its own cursors). */
typedef struct marey_clip_runtime {
    const marey_clip *clip;
    uint32_t joint_count;  /* the pose size it was prepared for */
    uint32_t cursor_count; /* cursors marey_clip_runtime_sample takes */
    uint32_t block_count;  /* blocks of 8 STEP/LINEAR tracks */
    uint32_t other_count;  /* tracks sampled one by one */
    const struct mareyi_clip_block *blocks;
    const float *times;     /* the blocks' key times, track after track */
    const float *keys;      /* their keys, 4 floats each, track after track */
    const uint32_t *others; /* indices in clip->tracks, in clip order */
    bool skipped;           /* a track cannot be sampled into joint_count joints */
} marey_clip_runtime;

/* Builds the runtime layout of `clip` for poses of joint_count joints, in `arena`
 * (marey_arena_reset releases it with the rest of the arena). Tracks whose joint is out of
 * range or whose curve has no keys or the wrong shape for its path are left out and
 * reported by marey_clip_runtime_sample as marey_clip_sample reports them. Fails with
 * MAREY_ERROR_INVALID_ARGUMENT for NULL arguments or tracks NULL with track_count > 0,
 * MAREY_ERROR_OUT_OF_MEMORY when the arena cannot hold it (*out is then zeroed). */
MAREY_API marey_result marey_clip_prepare(const marey_clip *clip, uint32_t joint_count,
                                          marey_arena *arena, marey_clip_runtime *out,
                                          marey_error *error);

/* marey_clip_sample for a prepared clip: the same time mapping (marey_clip_local_time with
 * `wrap`, then each track held inside its keys), the same result, the same return codes.
 * `cursors`: runtime->cursor_count caller-owned cursors, zeroed when playback starts, or
 * NULL (every search then starts from scratch: same result, slower). joint_count must be
 * the one the runtime was prepared for (else MAREY_ERROR_INVALID_ARGUMENT). */
MAREY_API marey_result marey_clip_runtime_sample(const marey_clip_runtime *runtime, float t,
                                                 marey_clip_wrap wrap,
                                                 marey_curve_cursor *cursors,
                                                 marey_transform *pose, uint32_t joint_count,
                                                 const marey_morph_weights *morph);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_CLIP_RUNTIME_H */
