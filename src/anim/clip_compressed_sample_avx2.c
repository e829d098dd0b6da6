/* AVX2 kernels of the compressed-clip runtime (clip_compressed_sample.c): 8 tracks at a
 * time, one lane a track. They compute what the scalar kernels compute, bit for bit: the
 * same float operations in the same order, lane-wise (ISO C mode keeps the compiler from
 * contracting the scalar reference's multiply-adds, so the dequantisation v = a + b q is
 * a multiply and an add here too, not an FMA: one rounding fewer would change the last
 * bit and the decoded values would then depend on the CPU; the division and the square
 * roots are IEEE ones, not the approximate reciprocals).
 *
 *   segment  one gather of the 8 tracks' packed bit rates, their 3 fields, the offsets
 *            inside a sample as a prefix sum across the lanes (two in-lane shifts and one
 *            cross-lane step) plus the running total; six byte gathers for the segment
 *            ranges and 8 divisions at once for the dequantisation steps.
 *   decode   per component, one gather of the 32-bit words holding the 8 fields, a
 *            variable shift and a mask (the bit-packed values of 8 tracks at once), the
 *            conversion and v = a + b q; then w = sqrt(1 - x² - y² - z²) and, where a
 *            lane is relative, g r.
 *   blend    both the lerp and the corrected nlerp for the 8 lanes, the one of each lane's
 *            channel kept; a 4x8 transposition and one store per lane (16 bytes for a
 *            rotation, 12 for a translation or scale).
 * Gathers read 4 bytes at each lane's address, as the scalar kernel's loads do; padding
 * lanes repeat the last track, so no lane reads outside the file. */
#include "clip_mcl_internal.h"

#include <immintrin.h>

/* clip_compressed_sample_avx512.c compiles this same source with AVX-512 enabled, under
 * other names. */
#ifdef MAREYI_MCL_KERNEL_AVX512
#define KERNEL(name) mareyi_mcl_##name##_avx512
#else
#define KERNEL(name) mareyi_mcl_##name##_avx2
#endif

void KERNEL(segment)(const marey_mcl *clip, const struct mareyi_mcl_segment *sg, struct mareyi_mcl_lanes *lanes)
{
    const __m256i one = _mm256_set1_epi32(1), five = _mm256_set1_epi32(31), byte = _mm256_set1_epi32(255);
    const __m256i high = _mm256_setr_epi32(0, 0, 0, 0, -1, -1, -1, -1), third = _mm256_set1_epi32(3);
    const __m256 inv255 = _mm256_set1_ps(1.0f / 255.0f), half = _mm256_set1_ps(0.5f);
    const int *bits_table = (const int *)(const void *)sg->bits;
    const int *range_table = (const int *)(const void *)sg->ranges;
    uint32_t carry = 0;
    for (uint32_t bi = 0; bi < clip->block_count; bi++) {
        const struct mareyi_mcl_block *bk = &clip->blocks[bi];
        struct mareyi_mcl_lanes *ln = &lanes[bi];
        const __m256i k = _mm256_loadu_si256((const __m256i *)(const void *)bk->track);
        const __m256i packed = _mm256_i32gather_epi32(bits_table, _mm256_add_epi32(k, k), 1);
        __m256i bits[3];
        bits[0] = _mm256_and_si256(packed, five);
        bits[1] = _mm256_and_si256(_mm256_srli_epi32(packed, 5), five);
        bits[2] = _mm256_and_si256(_mm256_srli_epi32(packed, 10), five);
        /* Inclusive prefix sum of each lane's bits across the 8 lanes. */
        const __m256i sum = _mm256_add_epi32(_mm256_add_epi32(bits[0], bits[1]), bits[2]);
        __m256i x = _mm256_add_epi32(sum, _mm256_slli_si256(sum, 4));
        x = _mm256_add_epi32(x, _mm256_slli_si256(x, 8));
        x = _mm256_add_epi32(x, _mm256_and_si256(_mm256_permutevar8x32_epi32(x, third), high));
        __m256i off = _mm256_add_epi32(_mm256_sub_epi32(x, sum), _mm256_set1_epi32((int)carry));
        /* Padding lanes take the last track's offset (their bits already are its). */
        off = _mm256_permutevar8x32_epi32(off, _mm256_loadu_si256((const __m256i *)(const void *)bk->source));
        carry += (uint32_t)_mm256_extract_epi32(x, 7);
        const __m256i k6 = _mm256_mullo_epi32(k, _mm256_set1_epi32(6));
        for (int c = 0; c < 3; c++) {
            const __m256i mask = _mm256_sub_epi32(_mm256_sllv_epi32(one, bits[c]), one);
            _mm256_storeu_si256((__m256i *)(void *)ln->off[c], off);
            _mm256_storeu_si256((__m256i *)(void *)ln->mask[c], mask);
            off = _mm256_add_epi32(off, bits[c]);
            const __m256 mn = _mm256_cvtepi32_ps(_mm256_and_si256(
                _mm256_i32gather_epi32(range_table, _mm256_add_epi32(k6, _mm256_set1_epi32(c)), 1), byte));
            const __m256 ex = _mm256_cvtepi32_ps(_mm256_and_si256(
                _mm256_i32gather_epi32(range_table, _mm256_add_epi32(k6, _mm256_set1_epi32(3 + c)), 1), byte));
            const __m256 lo = _mm256_loadu_ps(bk->min[c]), ext = _mm256_loadu_ps(bk->ext[c]);
            /* mareyi_mcl_dequant, both of its cases */
            const __m256 a0 = _mm256_add_ps(lo, _mm256_mul_ps(ext, _mm256_mul_ps(_mm256_add_ps(mn, _mm256_mul_ps(half, ex)),
                                                                                 inv255)));
            const __m256 a1 = _mm256_add_ps(lo, _mm256_mul_ps(ext, _mm256_mul_ps(mn, inv255)));
            const __m256 b1 = _mm256_div_ps(_mm256_mul_ps(ext, _mm256_mul_ps(ex, inv255)), _mm256_cvtepi32_ps(mask));
            const __m256 none = _mm256_castsi256_ps(_mm256_cmpeq_epi32(bits[c], _mm256_setzero_si256()));
            _mm256_storeu_ps(ln->a[c], _mm256_blendv_ps(a1, a0, none));
            _mm256_storeu_ps(ln->b[c], _mm256_andnot_ps(none, b1));
        }
    }
}

/* Component c of a block's 8 tracks in one sample: the bit-packed fields, v = a + b q. */
static inline __m256 component(const struct mareyi_mcl_lanes *ln, const int *samples, __m256i base, int c)
{
    const __m256i o = _mm256_add_epi32(base, _mm256_loadu_si256((const __m256i *)(const void *)ln->off[c]));
    const __m256i w = _mm256_i32gather_epi32(samples, _mm256_srli_epi32(o, 3), 1);
    const __m256i q = _mm256_and_si256(_mm256_srlv_epi32(w, _mm256_and_si256(o, _mm256_set1_epi32(7))),
                                       _mm256_loadu_si256((const __m256i *)(const void *)ln->mask[c]));
    return _mm256_add_ps(_mm256_loadu_ps(ln->a[c]), _mm256_mul_ps(_mm256_loadu_ps(ln->b[c]), _mm256_cvtepi32_ps(q)));
}

/* One block of one sample into out. */
static inline void decode_block(const struct mareyi_mcl_block *bk, const struct mareyi_mcl_lanes *ln,
                                const int *samples, __m256i base, float *out)
{
    const __m256 one = _mm256_set1_ps(1.0f), zero = _mm256_setzero_ps();
    /* Constant indices only, no loops over v: GCC keeps an array of vectors that a loop
     * indexes on the stack. */
    __m256 v[4];
    v[0] = component(ln, samples, base, 0);
    v[1] = component(ln, samples, base, 1);
    v[2] = component(ln, samples, base, 2);
    /* mareyi_mcl_value: w from the unit norm (max(w2, 0) is 0 for w2 <= 0 or NaN,
     * as the scalar w2 > 0 test gives), 0 for vec3 lanes. */
    const __m256 w2 = _mm256_sub_ps(
        one, _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(v[0], v[0]), _mm256_mul_ps(v[1], v[1])), _mm256_mul_ps(v[2], v[2])));
    v[3] = _mm256_and_ps(_mm256_sqrt_ps(_mm256_max_ps(w2, zero)),
                         _mm256_castsi256_ps(_mm256_loadu_si256((const __m256i *)(const void *)bk->rotation)));
    if (bk->any_relative) {
        /* mareyi_mcl_unrelative, where the lane is relative */
        const __m256 g0 = _mm256_loadu_ps(bk->basis[0]), g1 = _mm256_loadu_ps(bk->basis[1]);
        const __m256 g2 = _mm256_loadu_ps(bk->basis[2]), g3 = _mm256_loadu_ps(bk->basis[3]);
        const __m256 x = v[0], y = v[1], z = v[2], w = v[3];
        const __m256 rx = _mm256_sub_ps(
            _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(g3, x), _mm256_mul_ps(g0, w)), _mm256_mul_ps(g1, z)),
            _mm256_mul_ps(g2, y));
        const __m256 ry = _mm256_add_ps(
            _mm256_add_ps(_mm256_sub_ps(_mm256_mul_ps(g3, y), _mm256_mul_ps(g0, z)), _mm256_mul_ps(g1, w)),
            _mm256_mul_ps(g2, x));
        const __m256 rz = _mm256_add_ps(
            _mm256_sub_ps(_mm256_add_ps(_mm256_mul_ps(g3, z), _mm256_mul_ps(g0, y)), _mm256_mul_ps(g1, x)),
            _mm256_mul_ps(g2, w));
        const __m256 rw = _mm256_sub_ps(
            _mm256_sub_ps(_mm256_sub_ps(_mm256_mul_ps(g3, w), _mm256_mul_ps(g0, x)), _mm256_mul_ps(g1, y)),
            _mm256_mul_ps(g2, z));
        const __m256 rel = _mm256_castsi256_ps(_mm256_loadu_si256((const __m256i *)(const void *)bk->relative));
        v[0] = _mm256_blendv_ps(x, rx, rel);
        v[1] = _mm256_blendv_ps(y, ry, rel);
        v[2] = _mm256_blendv_ps(z, rz, rel);
        v[3] = _mm256_blendv_ps(w, rw, rel);
    }
    _mm256_store_ps(out, v[0]);
    _mm256_store_ps(out + MAREYI_MCL_LANES, v[1]);
    _mm256_store_ps(out + 2 * MAREYI_MCL_LANES, v[2]);
    _mm256_store_ps(out + 3 * MAREYI_MCL_LANES, v[3]);
}

void KERNEL(decode)(const marey_mcl *clip, const struct mareyi_mcl_segment *sg, const struct mareyi_mcl_lanes *lanes,
                    uint32_t count, const uint32_t *m, float *const *slots)
{
    const int *samples = (const int *)(const void *)sg->samples;
    const size_t stride = MAREYI_MCL_SAMPLE_FLOATS;
    if (count == 2) {
        /* Both samples block by block: two independent chains (gather, dequantise, square
         * root) in flight instead of one. */
        const __m256i b0 = _mm256_set1_epi32((int)(m[0] * sg->frame_bits));
        const __m256i b1 = _mm256_set1_epi32((int)(m[1] * sg->frame_bits));
        for (uint32_t bi = 0; bi < clip->block_count; bi++) {
            decode_block(&clip->blocks[bi], &lanes[bi], samples, b0, slots[0] + bi * stride);
            decode_block(&clip->blocks[bi], &lanes[bi], samples, b1, slots[1] + bi * stride);
        }
    } else if (count == 1) {
        const __m256i b0 = _mm256_set1_epi32((int)(m[0] * sg->frame_bits));
        for (uint32_t bi = 0; bi < clip->block_count; bi++)
            decode_block(&clip->blocks[bi], &lanes[bi], samples, b0, slots[0] + bi * stride);
    }
}

/* A lane's channel: 16 bytes for a rotation, 12 for a translation or scale. */
static inline void store_lane(uint8_t *at, __m128 row, uint32_t rotation)
{
    float *p = (float *)(void *)at;
    if (rotation) {
        _mm_storeu_ps(p, row);
    } else {
        _mm_storel_pi((__m64 *)(void *)p, row);
        _mm_store_ss(p + 2, _mm_movehl_ps(row, row));
    }
}

void KERNEL(blend)(const marey_mcl *clip, const float *sa, const float *sb, float u, marey_transform *pose)
{
    const __m256 one = _mm256_set1_ps(1.0f), zero = _mm256_setzero_ps(), halfv = _mm256_set1_ps(0.5f);
    const __m256 sign = _mm256_set1_ps(-0.0f);
    /* mareyi_mcl_blend's step rule, and its parameter for the other lanes */
    const __m256 u_step = _mm256_set1_ps(u >= 0.999f ? 1.0f : 0.0f), u_lin = _mm256_set1_ps(u);
    uint8_t *dst = (uint8_t *)pose;
    for (uint32_t bi = 0; bi < clip->block_count; bi++) {
        const struct mareyi_mcl_block *bk = &clip->blocks[bi];
        const float *pa = sa + (size_t)bi * MAREYI_MCL_SAMPLE_FLOATS, *pb = sb + (size_t)bi * MAREYI_MCL_SAMPLE_FLOATS;
        /* Named vectors, not arrays: GCC keeps a loop's array of vectors on the stack. */
        const __m256 a0 = _mm256_load_ps(pa), a1 = _mm256_load_ps(pa + MAREYI_MCL_LANES);
        const __m256 a2 = _mm256_load_ps(pa + 2 * MAREYI_MCL_LANES), a3 = _mm256_load_ps(pa + 3 * MAREYI_MCL_LANES);
        const __m256 b0 = _mm256_load_ps(pb), b1 = _mm256_load_ps(pb + MAREYI_MCL_LANES);
        const __m256 b2 = _mm256_load_ps(pb + 2 * MAREYI_MCL_LANES), b3 = _mm256_load_ps(pb + 3 * MAREYI_MCL_LANES);
        const __m256 t = _mm256_blendv_ps(u_lin, u_step,
                                          _mm256_castsi256_ps(_mm256_loadu_si256((const __m256i *)(const void *)bk->step)));
        const __m256 rot = _mm256_castsi256_ps(_mm256_loadu_si256((const __m256i *)(const void *)bk->rotation));
        /* the corrected nlerp (Kapoulkine 2015; mareyi_mcl_blend has the why) */
        const __m256 d = _mm256_add_ps(
            _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(a0, b0), _mm256_mul_ps(a1, b1)), _mm256_mul_ps(a2, b2)),
            _mm256_mul_ps(a3, b3));
        const __m256 ad = _mm256_andnot_ps(sign, d);
        const __m256 A = _mm256_add_ps(
            _mm256_set1_ps(1.0904f),
            _mm256_mul_ps(ad, _mm256_add_ps(_mm256_set1_ps(-3.2452f),
                                            _mm256_mul_ps(ad, _mm256_sub_ps(_mm256_set1_ps(3.55645f),
                                                                            _mm256_mul_ps(ad, _mm256_set1_ps(1.43519f)))))));
        const __m256 B = _mm256_add_ps(
            _mm256_set1_ps(0.848013f),
            _mm256_mul_ps(ad, _mm256_add_ps(_mm256_set1_ps(-1.06021f), _mm256_mul_ps(ad, _mm256_set1_ps(0.215638f)))));
        const __m256 h = _mm256_sub_ps(t, halfv);
        const __m256 kk = _mm256_add_ps(_mm256_mul_ps(_mm256_mul_ps(A, h), h), B);
        const __m256 uc = _mm256_add_ps(t, _mm256_mul_ps(_mm256_mul_ps(_mm256_mul_ps(t, h), _mm256_sub_ps(t, one)), kk));
        const __m256 ub = _mm256_blendv_ps(uc, _mm256_xor_ps(uc, sign), _mm256_cmp_ps(d, zero, _CMP_LT_OQ));
        const __m256 ua = _mm256_sub_ps(one, uc);
        const __m256 q0 = _mm256_add_ps(_mm256_mul_ps(ua, a0), _mm256_mul_ps(ub, b0));
        const __m256 q1 = _mm256_add_ps(_mm256_mul_ps(ua, a1), _mm256_mul_ps(ub, b1));
        const __m256 q2 = _mm256_add_ps(_mm256_mul_ps(ua, a2), _mm256_mul_ps(ub, b2));
        const __m256 q3 = _mm256_add_ps(_mm256_mul_ps(ua, a3), _mm256_mul_ps(ub, b3));
        const __m256 n = _mm256_add_ps(
            _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(q0, q0), _mm256_mul_ps(q1, q1)), _mm256_mul_ps(q2, q2)),
            _mm256_mul_ps(q3, q3));
        const __m256 pos = _mm256_cmp_ps(n, zero, _CMP_GT_OQ);
        const __m256 s = _mm256_and_ps(_mm256_div_ps(one, _mm256_sqrt_ps(n)), pos);
        /* each lane's channel: the lerp or the rotation */
        const __m256 r0 = _mm256_blendv_ps(_mm256_add_ps(a0, _mm256_mul_ps(t, _mm256_sub_ps(b0, a0))), _mm256_mul_ps(q0, s), rot);
        const __m256 r1 = _mm256_blendv_ps(_mm256_add_ps(a1, _mm256_mul_ps(t, _mm256_sub_ps(b1, a1))), _mm256_mul_ps(q1, s), rot);
        const __m256 r2 = _mm256_blendv_ps(_mm256_add_ps(a2, _mm256_mul_ps(t, _mm256_sub_ps(b2, a2))), _mm256_mul_ps(q2, s), rot);
        const __m256 r3 = _mm256_blendv_ps(one, _mm256_mul_ps(q3, s), pos);
        /* 4 components x 8 lanes to 8 rows: lane l in the low half of row l (l < 4) or
         * the high half of row l - 4; stored lane by lane with constant indices, so the
         * rows stay in registers. */
        const __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
        const __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
        const __m256 w0 = _mm256_shuffle_ps(t0, t2, 0x44), w1 = _mm256_shuffle_ps(t0, t2, 0xEE);
        const __m256 w2 = _mm256_shuffle_ps(t1, t3, 0x44), w3 = _mm256_shuffle_ps(t1, t3, 0xEE);
        const uint32_t nl = bk->lanes, rb = bk->rotation_bits;
        store_lane(dst + bk->offset[0], _mm256_castps256_ps128(w0), rb & 1u);
        if (nl > 1) store_lane(dst + bk->offset[1], _mm256_castps256_ps128(w1), rb >> 1 & 1u);
        if (nl > 2) store_lane(dst + bk->offset[2], _mm256_castps256_ps128(w2), rb >> 2 & 1u);
        if (nl > 3) store_lane(dst + bk->offset[3], _mm256_castps256_ps128(w3), rb >> 3 & 1u);
        if (nl > 4) store_lane(dst + bk->offset[4], _mm256_extractf128_ps(w0, 1), rb >> 4 & 1u);
        if (nl > 5) store_lane(dst + bk->offset[5], _mm256_extractf128_ps(w1, 1), rb >> 5 & 1u);
        if (nl > 6) store_lane(dst + bk->offset[6], _mm256_extractf128_ps(w2, 1), rb >> 6 & 1u);
        if (nl > 7) store_lane(dst + bk->offset[7], _mm256_extractf128_ps(w3, 1), rb >> 7 & 1u);
    }
}
