/* Clip sampling internals shared by the track-by-track sampler (clip.c) and the prepared
 * runtime layout (clip_runtime.c, clip_runtime_avx2.c): the segment search and the inline
 * STEP/LINEAR interpolation, which both must compute identically (the runtime's kernels are
 * tested bit for bit against marey_clip_sample). Not installed. */
#ifndef MAREYI_CLIP_INTERNAL_H
#define MAREYI_CLIP_INTERNAL_H

#include "marey/clip_runtime.h"
#include "marey/skeleton.h"

#include <math.h>
#include <stdbool.h>

/* Largest k in [lo, hi] with ts[k] <= t, given ts[lo] <= t. */
static inline uint32_t bsearch_last_le(const float *ts, uint32_t lo, uint32_t hi, float t)
{
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo + 1) / 2;
        if (ts[mid] <= t)
            lo = mid;
        else
            hi = mid - 1;
    }
    return lo;
}

/* Segment k in [0, n-2] with ts[k] <= t <= ts[k+1], for n >= 2 and t already held inside
 * [ts[0], ts[n-1]]. The hint (the cursor) and its successor are tried first: sequential
 * playback stops there. Otherwise the guess is where t falls if keys were evenly spaced
 * (they usually are: files are baked at a frame rate), which is right or one off for
 * even keys, so random access is O(1) too; uneven keys fall back to a binary search on
 * the side of the guess that holds t. */
static inline uint32_t find_segment(const float *ts, uint32_t n, float t, uint32_t hint)
{
    uint32_t last = n - 2;
    if (hint <= last && ts[hint] <= t) {
        if (t < ts[hint + 1] || hint == last) return hint;
        if (hint + 1 == last || t < ts[hint + 2]) return hint + 1;
    }
    float t0 = ts[0], span = ts[n - 1] - t0;
    float f = (t - t0) / span * (float)(n - 1);
    /* The comparisons also keep NaN and inf (from unvalidated times) out of the cast. */
    uint32_t g = f > 0.0f ? (f < (float)last ? (uint32_t)f : last) : 0u;
    if (ts[g] > t) {
        if (g > 0 && ts[g - 1] <= t) return g - 1;
        return g >= 2 ? bsearch_last_le(ts, 0, g - 2, t) : 0;
    }
    if (g == last || t < ts[g + 1]) return g;
    if (g + 1 == last || t < ts[g + 2]) return g + 1;
    uint32_t k = bsearch_last_le(ts, g + 2, n - 1, t);
    return k > last ? last : k;
}

/* sin(uθ)/sin θ as a polynomial in x − 1, x = cos θ (Eberly 2011, "A fast and accurate
 * algorithm for computing SLERP"): the ratio is Σ b_i(u) (x − 1)^i with b_0 = u and
 * b_i = b_{i−1} (u² − i²) / (i (2i + 1)). Six terms leave a remainder below 1.8e-7 (about
 * one float ulp of 1) for θ <= π/4, i.e. x >= 0.7071 — keys less than 90° of rotation
 * apart; wider segments take marey_quat_slerp. Evaluated in Horner form, no trig. */
static inline float slerp_ratio(float u, float xm1)
{
    float u2 = u * u;
    float acc = 1.0f + (u2 * (1.0f / 78.0f) - 6.0f / 13.0f) * xm1;
    acc = 1.0f + (u2 * (1.0f / 55.0f) - 5.0f / 11.0f) * xm1 * acc;
    acc = 1.0f + (u2 * (1.0f / 36.0f) - 4.0f / 9.0f) * xm1 * acc;
    acc = 1.0f + (u2 * (1.0f / 21.0f) - 3.0f / 7.0f) * xm1 * acc;
    acc = 1.0f + (u2 * (1.0f / 10.0f) - 2.0f / 5.0f) * xm1 * acc;
    acc = 1.0f + (u2 * (1.0f / 3.0f) - 1.0f / 3.0f) * xm1 * acc;
    return u * acc;
}

/* Slerp on the shorter arc of two keys, as marey_curve_eval computes it for LINEAR
 * quaternion segments; false when the keys are not unit length (within 1e-5, a few
 * hundred ulps of rounding in a file) or too far apart, for the caller to fall back. */
static inline bool fast_slerp(const float *a, const float *b, float u, marey_quat *out)
{
    float d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    float la = a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3];
    float lb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3];
    float s = d < 0.0f ? -1.0f : 1.0f;
    d *= s;
    if (!(fabsf(la - 1.0f) <= 1e-5f && fabsf(lb - 1.0f) <= 1e-5f && d >= 0.70710678f)) return false;
    float xm1 = d - 1.0f;
    float wb = s * slerp_ratio(u, xm1);
    float wa = slerp_ratio(1.0f - u, xm1);
    *out = marey_quat_make(wa * a[0] + wb * b[0], wa * a[1] + wb * b[1], wa * a[2] + wb * b[2],
                           wa * a[3] + wb * b[3]);
    return true;
}

/* fast_slerp's unit-length test of one key. */
static inline bool key_unit(const float *a)
{
    float la = a[0] * a[0] + a[1] * a[1] + a[2] * a[2] + a[3] * a[3];
    return fabsf(la - 1.0f) <= 1e-5f;
}

/* Whether a track can take the inline path: one interpolation for every segment, STEP or
 * LINEAR, at least two keys. */
static inline bool track_simple(const marey_curve *c)
{
    return !c->key_interp && c->key_count >= 2 &&
           (c->interp == MAREY_INTERP_LINEAR || c->interp == MAREY_INTERP_STEP);
}

/* Where tt lies in segment k of the times ts: 0 at ts[k], 1 at ts[k + 1], clamped. */
static inline float segment_u(const float *ts, uint32_t k, float tt)
{
    float t0 = ts[k];
    float u = (tt - t0) / (ts[k + 1] - t0);
    if (u < 0.0f) u = 0.0f;
    if (u > 1.0f) u = 1.0f;
    return u;
}

/* The rotation u of the way from key p to key q (LINEAR). At the ends, the curve's rule:
 * the first key, or the second moved into the first's hemisphere. */
static inline marey_quat segment_quat(const float *p, const float *q, float u)
{
    if (u >= 1.0f || u <= 0.0f) {
        if (u <= 0.0f) return marey_quat_make(p[0], p[1], p[2], p[3]);
        float sgn = p[0] * q[0] + p[1] * q[1] + p[2] * q[2] + p[3] * q[3] < 0.0f ? -1.0f : 1.0f;
        return marey_quat_make(sgn * q[0], sgn * q[1], sgn * q[2], sgn * q[3]);
    }
    marey_quat r;
    if (!fast_slerp(p, q, u, &r))
        r = marey_quat_slerp(marey_quat_make(p[0], p[1], p[2], p[3]),
                             marey_quat_make(q[0], q[1], q[2], q[3]), u);
    return r;
}

/* The inline path for one track whose curve holds tt (already inside its key range), for
 * dim 3 (x, y, z; w unused) or a quaternion. `k` is the segment. The value comes back in
 * registers: going through a float array and reading it back as a vec3 or quaternion
 * would stall on store forwarding (four 4-byte stores, one 16-byte load). */
static inline marey_quat sample_simple(const marey_curve *c, uint32_t k, float tt)
{
    uint32_t dim = c->dim;
    float u = segment_u(c->times, k, tt);
    const float *p = c->values + (size_t)k * dim, *q = p + dim;
    bool quat = c->type == MAREY_CURVE_QUAT;
    if (c->interp == MAREY_INTERP_STEP) {
        const float *src = u >= 1.0f ? q : p;
        return marey_quat_make(src[0], src[1], src[2], quat ? src[3] : 0.0f);
    }
    if (!quat) {
        /* (1−u)p + uq, as marey_curve_eval writes it: exact at both keys. */
        return marey_quat_make((1.0f - u) * p[0] + u * q[0], (1.0f - u) * p[1] + u * q[1],
                               (1.0f - u) * p[2] + u * q[2], 0.0f);
    }
    return segment_quat(p, q, u);
}

/* Samples one track of `clip` at local time lt into pose / morph, as marey_clip_sample does
 * (hold inside the track's keys, inline path or marey_curve_eval). Returns false, writing
 * nothing, for a track that does not fit joint_count joints and `morph`. */
bool mareyi_clip_sample_track(const marey_track *tr, float lt, marey_curve_cursor *cur,
                              marey_transform *pose, uint32_t joint_count,
                              const marey_morph_weights *morph);

/* One block of 8 lanes of a marey_clip_runtime: 8 STEP or LINEAR tracks of one path.
 * Lanes past `lanes` repeat the last real lane (same track, same destination, a copy of
 * its keys and times), so every kernel can work on 8 lanes. A block's keys are interleaved: key k of lane l is the
 * (8 k + l)-th key of the block's region, so that sequential playback of the 8 tracks
 * reads one forward stream of memory (128 bytes a key) rather than 8 streams, which the
 * hardware prefetchers follow (they track a few dozen streams, not one per track). */
enum { MAREYI_CLIP_LANES = 8 };
typedef enum mareyi_clip_kind {
    MAREYI_CLIP_VEC3_LINEAR = 0, /* translation or scale */
    MAREYI_CLIP_VEC3_STEP,
    MAREYI_CLIP_QUAT_LINEAR,
    MAREYI_CLIP_QUAT_STEP
} mareyi_clip_kind;

struct mareyi_clip_block {
    int32_t toff[MAREYI_CLIP_LANES];  /* index in runtime.times of the lane's first key time */
    int32_t voff[MAREYI_CLIP_LANES];  /* index in runtime.keys of its first key (4 floats);
                                         key k is at voff + 8 k (see MAREYI_CLIP_LANES) */
    int32_t last[MAREYI_CLIP_LANES];  /* key_count - 2: its last segment */
    float t_first[MAREYI_CLIP_LANES]; /* its first and last key times */
    float t_last[MAREYI_CLIP_LANES];
    uint32_t offset[MAREYI_CLIP_LANES]; /* byte offset in the pose of the channel written */
    int32_t kbase; /* index in runtime.keys of the block's region: voff[l] = kbase + l */
    int32_t ibase; /* index in runtime.times of the block's interleaved copy of its lanes'
                      times: time k of lane l at ibase + 8 k + l, for k up to the longest
                      lane's key count + 1 (shorter lanes repeat their last time) */
    uint32_t track[MAREYI_CLIP_LANES];  /* index in clip->tracks */
    uint32_t kind;                      /* mareyi_clip_kind */
    uint32_t unit_lanes; /* rotations: bit l set when every key of lane l passes fast_slerp's
                            unit-length test */
    uint32_t lanes;                     /* real lanes, 1 .. 8 */
};

/* One lane of a block, the scalar way: its segment k (from the cursor hint) at local time
 * lt, and its value (x y z w; w unused for vec3s), exactly as marey_clip_sample computes
 * it from the original track. The SIMD kernels use it for the lanes they do not handle. */
static inline uint32_t mareyi_clip_lane_segment(const marey_clip_runtime *rt,
                                                const struct mareyi_clip_block *b, int lane,
                                                float lt, uint32_t hint, float *tt_out)
{
    const float *ts = rt->times + b->toff[lane];
    uint32_t n = (uint32_t)b->last[lane] + 2u;
    float tt = lt < ts[0] ? ts[0] : (lt > ts[n - 1] ? ts[n - 1] : lt);
    *tt_out = tt;
    return find_segment(ts, n, tt, hint);
}

/* sample_simple on the runtime's copy: keys of 4 floats (vec3s: x y z 0). */
static inline marey_quat mareyi_clip_lane_value(const marey_clip_runtime *rt,
                                                const struct mareyi_clip_block *b, int lane,
                                                uint32_t k, float tt)
{
    float u = segment_u(rt->times + b->toff[lane], k, tt);
    const float *p = rt->keys + 4 * ((size_t)b->voff[lane] + (size_t)k * MAREYI_CLIP_LANES);
    const float *q = p + 4 * MAREYI_CLIP_LANES;
    switch ((mareyi_clip_kind)b->kind) {
    case MAREYI_CLIP_VEC3_STEP:
    case MAREYI_CLIP_QUAT_STEP: {
        const float *src = u >= 1.0f ? q : p;
        return marey_quat_make(src[0], src[1], src[2], b->kind == MAREYI_CLIP_QUAT_STEP ? src[3] : 0.0f);
    }
    case MAREYI_CLIP_VEC3_LINEAR:
        return marey_quat_make((1.0f - u) * p[0] + u * q[0], (1.0f - u) * p[1] + u * q[1],
                               (1.0f - u) * p[2] + u * q[2], 0.0f);
    default:
        break;
    }
    return segment_quat(p, q, u);
}

/* Writes a lane's value into its channel (3 floats, or 4 for rotations). */
static inline void mareyi_clip_lane_store(const struct mareyi_clip_block *b, int lane,
                                          marey_transform *pose, marey_quat v)
{
    float *d = (float *)((char *)pose + b->offset[lane]);
    d[0] = v.x;
    d[1] = v.y;
    d[2] = v.z;
    if (b->kind >= MAREYI_CLIP_QUAT_LINEAR) d[3] = v.w;
}

/* The block kernels: sample blocks [begin, end) at local time lt; `cursors` holds the
 * 8 cursors of each of those blocks, block `begin` first. */
void mareyi_clip_blocks_scalar(const marey_clip_runtime *rt, uint32_t begin, uint32_t end,
                               float lt, marey_curve_cursor *cursors, marey_transform *pose);
/* clip_runtime_avx2.c; call it only at the AVX2 SIMD level or above (src/core/cpu.h). */
void mareyi_clip_blocks_avx2(const marey_clip_runtime *rt, uint32_t begin, uint32_t end,
                             float lt, marey_curve_cursor *cursors, marey_transform *pose);
/* clip_runtime_avx2.c's kernel compiled with AVX-512 F/VL/DQ (clip_runtime_avx512.c), for
 * the AVX-512 level. Neither SIMD kernel is built under MAREY_NO_SIMD. */
void mareyi_clip_blocks_avx512(const marey_clip_runtime *rt, uint32_t begin, uint32_t end,
                               float lt, marey_curve_cursor *cursors, marey_transform *pose);

#endif
