/* AVX2 block kernel of the clip runtime: 8 tracks of one kind at a time. It computes what
 * mareyi_clip_blocks_scalar computes, bit for bit: the same segment (the one holding the
 * time is unique), then the same float operations in the same order, lane-wise (ISO C
 * mode keeps the compiler from contracting them into FMAs). Lanes it does not handle
 * (a cursor more than one segment off, a rotation segment outside the polynomial's
 * range or with non-unit keys) go through the scalar lane functions afterwards.
 *
 * Per block: the cursors' t_k, t_k+1, t_k+2 (three 32-byte loads of the block's
 * interleaved times when all 8 lanes sit in the same segment, as tracks sharing their key
 * times do; else 8 row loads and a transposition), one division for the 8 interpolation
 * parameters, 16 row loads (from one base when the lanes share a segment) and an in-lane
 * 4x4 transposition for the keys, the interpolation, the transposition back and 8 stores.
 *
 * Measured in marey-bench sample (64 joints, T+R+S LINEAR, 30 keys/s, sequential), the
 * interleaved layout took this kernel from about 10.5 to 7 ns/joint: the run-time cost
 * was mostly waiting on keys spread over 192 memory streams. */
#include "clip_internal.h"

/* clip_runtime_avx512.c compiles this same kernel with AVX-512 enabled, under other
 * names (see there). */
#ifdef MAREYI_CLIP_KERNEL_AVX512
#define KERNEL_BLOCKS mareyi_clip_blocks_avx512
#else
#define KERNEL_BLOCKS mareyi_clip_blocks_avx2
#endif

#include <immintrin.h>

/* Rows a (low half) and b (high half). */
static inline __m256 load_pair(const float *a, const float *b)
{
    return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(a)), _mm_loadu_ps(b), 1);
}

/* In-lane 4x4 transposition: rows [lane j | lane j+4] for j = 0..3 to components
 * (lanes 0..7), and back. */
static inline void transpose4(__m256 r0, __m256 r1, __m256 r2, __m256 r3, __m256 out[4])
{
    __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
    __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
    out[0] = _mm256_shuffle_ps(t0, t2, 0x44);
    out[1] = _mm256_shuffle_ps(t0, t2, 0xEE);
    out[2] = _mm256_shuffle_ps(t1, t3, 0x44);
    out[3] = _mm256_shuffle_ps(t1, t3, 0xEE);
}

/* slerp_ratio (clip_internal.h), 8 lanes: the same Horner steps. */
static inline __m256 ratio8(__m256 u, __m256 xm1)
{
    const __m256 one = _mm256_set1_ps(1.0f);
    __m256 u2 = _mm256_mul_ps(u, u);
#define STEP(acc, a, b)                                                                          \
    _mm256_add_ps(one, _mm256_mul_ps(_mm256_mul_ps(_mm256_sub_ps(_mm256_mul_ps(u2, _mm256_set1_ps(a)), \
                                                                 _mm256_set1_ps(b)),             \
                                                   xm1),                                          \
                                     acc))
    __m256 acc = _mm256_add_ps(one, _mm256_mul_ps(_mm256_sub_ps(_mm256_mul_ps(u2, _mm256_set1_ps(1.0f / 78.0f)),
                                                                _mm256_set1_ps(6.0f / 13.0f)),
                                                  xm1));
    acc = STEP(acc, 1.0f / 55.0f, 5.0f / 11.0f);
    acc = STEP(acc, 1.0f / 36.0f, 4.0f / 9.0f);
    acc = STEP(acc, 1.0f / 21.0f, 3.0f / 7.0f);
    acc = STEP(acc, 1.0f / 10.0f, 2.0f / 5.0f);
    acc = STEP(acc, 1.0f / 3.0f, 1.0f / 3.0f);
#undef STEP
    return _mm256_mul_ps(u, acc);
}

static inline __m256 dot4(const __m256 a[4], const __m256 b[4])
{
    return _mm256_add_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1])),
                                       _mm256_mul_ps(a[2], b[2])),
                         _mm256_mul_ps(a[3], b[3]));
}

static void block8(const marey_clip_runtime *rt, const struct mareyi_clip_block *b, float lt,
                   marey_curve_cursor *cur, marey_transform *pose)
{
    const float *times = rt->times;
    const __m256 tt = _mm256_min_ps(_mm256_max_ps(_mm256_set1_ps(lt), _mm256_loadu_ps(b->t_first)),
                                    _mm256_loadu_ps(b->t_last));
    const __m256i last = _mm256_loadu_si256((const __m256i *)b->last);
    const __m256i toff = _mm256_loadu_si256((const __m256i *)b->toff);
    /* A garbage cursor is only a bad hint: keep it inside the keys before gathering. */
    __m256i k = _mm256_min_epu32(_mm256_loadu_si256((const __m256i *)cur), last);
    /* Sequential playback: the time is in the cursor's segment or the next one. Both are
     * tried at once, from three gathered key times, with no branch: the lanes' outcomes
     * change from frame to frame and would defeat a predictor. */
    /* t_k .. t_k+3 of each lane as one 16-byte row, the 8 rows transposed in-lane: 8
     * loads and 12 shuffles, cheaper than three 8-lane gathers (24 element loads). t_k+2
     * and t_k+3 lie past the track's keys near its end: they read the next track's first
     * times or the array's spare elements, and the lane does not use them. */
    __m256 t0, t1, t2;
    uint32_t k0 = (uint32_t)_mm_cvtsi128_si32(_mm256_castsi256_si128(k));
    if (_mm256_movemask_epi8(_mm256_cmpeq_epi32(k, _mm256_set1_epi32((int)k0))) == -1) {
        /* Every lane in the same segment (tracks baked at one rate share their key times,
         * so this is the usual case): three rows of the interleaved copy. */
        const float *it = times + b->ibase + (size_t)k0 * MAREYI_CLIP_LANES;
        t0 = _mm256_loadu_ps(it);
        t1 = _mm256_loadu_ps(it + MAREYI_CLIP_LANES);
        t2 = _mm256_loadu_ps(it + 2 * MAREYI_CLIP_LANES);
    } else {
        _Alignas(32) int32_t ti[8];
        _mm256_store_si256((__m256i *)ti, _mm256_add_epi32(toff, k));
        __m256 tr[4];
        transpose4(load_pair(times + ti[0], times + ti[4]), load_pair(times + ti[1], times + ti[5]),
                   load_pair(times + ti[2], times + ti[6]), load_pair(times + ti[3], times + ti[7]), tr);
        t0 = tr[0], t1 = tr[1], t2 = tr[2];
    }
    __m256 at_last = _mm256_castsi256_ps(_mm256_cmpeq_epi32(k, last));
    __m256 next_last = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_sub_epi32(k, _mm256_set1_epi32(-1)), last));
    __m256 lt1 = _mm256_cmp_ps(tt, t1, _CMP_LT_OQ);
    __m256 stay = _mm256_and_ps(_mm256_cmp_ps(t0, tt, _CMP_LE_OQ), _mm256_or_ps(lt1, at_last));
    __m256 step = _mm256_andnot_ps(_mm256_or_ps(stay, at_last),
                                   _mm256_and_ps(_mm256_cmp_ps(t1, tt, _CMP_LE_OQ),
                                                 _mm256_or_ps(_mm256_cmp_ps(tt, t2, _CMP_LT_OQ), next_last)));
    k = _mm256_sub_epi32(k, _mm256_castps_si256(step));
    t0 = _mm256_blendv_ps(t0, t1, step);
    t1 = _mm256_blendv_ps(t1, t2, step);
    int ok = _mm256_movemask_ps(_mm256_or_ps(stay, step));
    if (ok != 0xFF) {
        /* Anything else (random times, a loop back to the start): search those lanes. */
        _Alignas(32) uint32_t ks[8];
        _Alignas(32) float t0s[8], t1s[8];
        _mm256_store_si256((__m256i *)ks, k);
        _mm256_store_ps(t0s, t0);
        _mm256_store_ps(t1s, t1);
        for (int l = 0; l < 8; l++) {
            if (ok >> l & 1) continue;
            float t_held;
            ks[l] = mareyi_clip_lane_segment(rt, b, l, lt, ks[l], &t_held);
            t0s[l] = times[b->toff[l] + (int32_t)ks[l]];
            t1s[l] = times[b->toff[l] + (int32_t)ks[l] + 1];
        }
        k = _mm256_load_si256((const __m256i *)ks);
        t0 = _mm256_load_ps(t0s);
        t1 = _mm256_load_ps(t1s);
    }
    _mm256_storeu_si256((__m256i *)cur, k);
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
    __m256 u = _mm256_div_ps(_mm256_sub_ps(tt, t0), _mm256_sub_ps(t1, t0));
    u = _mm256_min_ps(_mm256_max_ps(u, zero), one);
    /* The two keys of each lane's segment: rows of 4 floats, 8 keys (32 floats) apart in
     * the block's interleaved region. */
    const float *keys = rt->keys;
    __m256 p[4], q[4], r[4];
    k0 = (uint32_t)_mm_cvtsi128_si32(_mm256_castsi256_si128(k));
    if (_mm256_movemask_epi8(_mm256_cmpeq_epi32(k, _mm256_set1_epi32((int)k0))) == -1) {
        /* One segment for all lanes: lane l's keys at fixed offsets 4 l from one base. */
        const float *kp = keys + 4 * ((size_t)b->kbase + (size_t)k0 * MAREYI_CLIP_LANES), *kq = kp + 32;
        transpose4(load_pair(kp, kp + 16), load_pair(kp + 4, kp + 20), load_pair(kp + 8, kp + 24),
                   load_pair(kp + 12, kp + 28), p);
        transpose4(load_pair(kq, kq + 16), load_pair(kq + 4, kq + 20), load_pair(kq + 8, kq + 24),
                   load_pair(kq + 12, kq + 28), q);
    } else {
        _Alignas(32) int32_t vi[8];
        _mm256_store_si256((__m256i *)vi,
                           _mm256_slli_epi32(_mm256_add_epi32(_mm256_loadu_si256((const __m256i *)b->voff),
                                                              _mm256_slli_epi32(k, 3)),
                                             2));
        const float *nk = keys + 4 * MAREYI_CLIP_LANES;
        transpose4(load_pair(keys + vi[0], keys + vi[4]), load_pair(keys + vi[1], keys + vi[5]),
                   load_pair(keys + vi[2], keys + vi[6]), load_pair(keys + vi[3], keys + vi[7]), p);
        transpose4(load_pair(nk + vi[0], nk + vi[4]), load_pair(nk + vi[1], nk + vi[5]),
                   load_pair(nk + vi[2], nk + vi[6]), load_pair(nk + vi[3], nk + vi[7]), q);
    }
    int fix = 0; /* lanes the scalar code redoes */
    switch ((mareyi_clip_kind)b->kind) {
    case MAREYI_CLIP_VEC3_STEP:
    case MAREYI_CLIP_QUAT_STEP: {
        __m256 at_q = _mm256_cmp_ps(u, one, _CMP_GE_OQ);
        _Pragma("GCC unroll 4") for (int c = 0; c < 4; c++) r[c] = _mm256_blendv_ps(p[c], q[c], at_q);
        break;
    }
    case MAREYI_CLIP_VEC3_LINEAR: {
        __m256 w = _mm256_sub_ps(one, u);
        _Pragma("GCC unroll 4") for (int c = 0; c < 3; c++) r[c] = _mm256_add_ps(_mm256_mul_ps(w, p[c]), _mm256_mul_ps(u, q[c]));
        r[3] = zero;
        break;
    }
    default: {
        /* fast_slerp, and the curve's rule at the segment's ends. */
        __m256 at_p = _mm256_cmp_ps(u, zero, _CMP_LE_OQ), at_q = _mm256_cmp_ps(u, one, _CMP_GE_OQ);
        int starts = _mm256_movemask_ps(at_p), ends = _mm256_movemask_ps(_mm256_or_ps(at_p, at_q));
        if (starts == 0xFF) {
            /* Every lane on its segment's first key (playback at a multiple of the key
             * rate lands there every other frame): the key itself. */
            _Pragma("GCC unroll 4") for (int c = 0; c < 4; c++) r[c] = p[c];
            break;
        }
        __m256 d = dot4(p, q);
        __m256 s = _mm256_blendv_ps(one, _mm256_set1_ps(-1.0f), _mm256_cmp_ps(d, zero, _CMP_LT_OQ));
        d = _mm256_mul_ps(d, s);
        /* fast_slerp's unit-length test of the keys was made once per track by
         * marey_clip_prepare (unit_lanes); lanes that fail it always take the fallback. */
        const __m256i lane_bit = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        __m256 unit = _mm256_castsi256_ps(_mm256_cmpeq_epi32(
            _mm256_and_si256(_mm256_set1_epi32((int)b->unit_lanes), lane_bit), lane_bit));
        __m256 good = _mm256_and_ps(unit, _mm256_cmp_ps(d, _mm256_set1_ps(0.70710678f), _CMP_GE_OQ));
        __m256 xm1 = _mm256_sub_ps(d, one);
        __m256 wb = _mm256_mul_ps(s, ratio8(u, xm1));
        __m256 wa = ratio8(_mm256_sub_ps(one, u), xm1);
        _Pragma("GCC unroll 4") for (int c = 0; c < 4; c++)
            r[c] = _mm256_add_ps(_mm256_mul_ps(wa, p[c]), _mm256_mul_ps(wb, q[c]));
        if (ends) {
            _Pragma("GCC unroll 4") for (int c = 0; c < 4; c++) {
                __m256 v = _mm256_blendv_ps(r[c], _mm256_mul_ps(s, q[c]), at_q);
                r[c] = _mm256_blendv_ps(v, p[c], at_p);
            }
        }
        fix = ~(_mm256_movemask_ps(good) | ends) & 0xFF;
        break;
    }
    }
    __m256 rows[4];
    transpose4(r[0], r[1], r[2], r[3], rows);
    char *base = (char *)pose;
    if (b->kind >= MAREYI_CLIP_QUAT_LINEAR) {
        _Pragma("GCC unroll 4") for (int j = 0; j < 4; j++) {
            _mm_storeu_ps((float *)(base + b->offset[j]), _mm256_castps256_ps128(rows[j]));
            _mm_storeu_ps((float *)(base + b->offset[j + 4]), _mm256_extractf128_ps(rows[j], 1));
        }
    } else {
        /* 12 bytes: the float after a vec3 may belong to another channel or joint, or lie
         * past the pose. */
#ifdef __AVX512VL__
        /* An AVX-512 masked store is one store; AVX's vmaskmovps is several uops. */
        _Pragma("GCC unroll 4") for (int j = 0; j < 4; j++) {
            _mm_mask_storeu_ps((float *)(base + b->offset[j]), 0x7, _mm256_castps256_ps128(rows[j]));
            _mm_mask_storeu_ps((float *)(base + b->offset[j + 4]), 0x7, _mm256_extractf128_ps(rows[j], 1));
        }
#else
        const __m128i xyz = _mm_setr_epi32(-1, -1, -1, 0);
        _Pragma("GCC unroll 4") for (int j = 0; j < 4; j++) {
            _mm_maskstore_ps((float *)(base + b->offset[j]), xyz, _mm256_castps256_ps128(rows[j]));
            _mm_maskstore_ps((float *)(base + b->offset[j + 4]), xyz, _mm256_extractf128_ps(rows[j], 1));
        }
#endif
    }
    if (fix) {
        _Alignas(32) uint32_t ks[8];
        _Alignas(32) float tts[8];
        _mm256_store_si256((__m256i *)ks, k);
        _mm256_store_ps(tts, tt);
        for (int l = 0; l < 8; l++)
            if (fix >> l & 1) mareyi_clip_lane_store(b, l, pose, mareyi_clip_lane_value(rt, b, l, ks[l], tts[l]));
    }
}

void KERNEL_BLOCKS(const marey_clip_runtime *rt, uint32_t begin, uint32_t end, float lt,
                   marey_curve_cursor *cursors, marey_transform *pose)
{
    for (uint32_t bi = begin; bi < end; bi++)
        block8(rt, &rt->blocks[bi], lt, cursors + (size_t)(bi - begin) * MAREYI_CLIP_LANES, pose);
}
