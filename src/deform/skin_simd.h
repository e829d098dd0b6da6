/* The SIMD skinning kernels, one source compiled once per instruction set: skin_avx2.c
 * includes it with MAREYI_SKIN_W 8 (AVX2 + FMA, eight vertices per step) and skin_avx512.c
 * with MAREYI_SKIN_W 16 (AVX-512 F/VL/DQ, sixteen), each under the flags its file name
 * gives it (CMakeLists.txt). Include from nowhere else. skin_ref.c is the reference both
 * must match (the same sums in the same order, contracted into FMAs; normalisation by an
 * approximate reciprocal square root plus one Newton step, ~2 ulps): tests/deform/test_skin.c
 * and tests/core/test_simd.c hold them to it.
 *
 * What both widths share, written once over a vector type `vf` of W floats: the strided
 * streams, the weights widened to float, the point transform, the cofactor normal matrix,
 * its determinant's sign and the normalisation (LBS), the dual quaternion's normalisation,
 * translation and rotation (DQS), and the fast paths for 1, 2, 4 and 8 influences. What
 * differs by width is how the W blended matrices or dual quaternions are formed and
 * brought to structure-of-arrays, and how a range's last partial block is handled:
 *
 * LBS, W = 8. The blended matrix A = Σ w_k M_k is two registers per vertex (columns 0-1
 * and 2-3 of the marey_mat4), each influence costing two loads and two FMAs with its weight
 * broadcast straight from memory (a load, not a shuffle). The eight blended matrices are
 * then transposed to SoA (two 8x8 transposes, the unused last-row lanes skipped). Packed
 * xyz streams (stride 12) are (de)interleaved with 5-6 shuffles per 8 vertices.
 *
 * LBS, W = 16. A marey_mat4 is 64 bytes, one register: each influence costs one load, one
 * broadcast weight and one FMA, so the blended matrices of 16 vertices are 16 registers in
 * AoS. They are transposed to SoA keeping only the 12 entries that matter: 16 unpacks, 12
 * in-lane shuffles and 24 128-bit block shuffles, 52 shuffles per 16 vertices against the
 * 8-wide kernel's 40 per 8. Packed xyz streams are (de)interleaved with two two-source
 * permutes (vpermt2ps) per component.
 *
 * DQS. The antipodality fix needs, per vertex and influence k, the sign of
 * q_k.real · q_dominant.real.
 *   W = 8: the weights are brought to SoA by shuffles and the dominant influence found
 *   with compares and blends (counts 2, 4, 8; a scalar search otherwise); each
 *   influence's real parts for the 8 vertices are transposed to SoA (8
 *   shuffles), the dominant's are picked per lane with blends, the dots and the real-part
 *   blend are vertical FMAs, and the signed weights are stored so that the dual parts can
 *   be blended per vertex in AoS (one 4-wide FMA per influence) and transposed once. A
 *   palette with no flipping pair (every pair's dot product checked once per call, for
 *   palettes of up to 128 joints) is blended instead per vertex in AoS, one 8-float FMA
 *   per influence, and transposed once (24 shuffles), as at W = 16.
 *   W = 16: computing those dots from the vertex data needs the real parts in SoA (a
 *   transpose or four gathers per influence); instead the kernel first tabulates the sign
 *   of every pair of palette entries, once per call (a J x J bit matrix, J ≤ 256 joints:
 *   8 KiB on the stack, J²/16 vector dot products, computed with the reference's own
 *   operations so the signs are identical), and then per influence looks the sign up by
 *   (dominant joint, joint): with permutes over the table held in registers when it has
 *   at most 128 words (J ≤ 64), else with a 16-lane gather (several times slower on the
 *   development VM). The weights and joints of each influence are brought to SoA with
 *   two-source permutes, the dominant influence is found with 16-lane compares and blends,
 *   and the signed weights go back to memory (SoA) so that each vertex's dual quaternion
 *   is blended in AoS (one 8-float load and FMA per influence) and the 16 blended dual
 *   quaternions are transposed once (8 inserts and 24 shuffles). A palette with no
 *   flipping pair (the table all zero) skips the search and the lookups. Palettes larger
 *   than 256 joints use the 8-wide kernel.
 *   Both widths then apply the blend b unnormalised, scaled once by 2 / ‖b₀‖² (dqs_blocks).
 * Jobs with a stretch palette (two-phase skinning) use the scalar reference.
 *
 * Blocks that share their joints (both widths, 1, 2, 4 and 8 influences). When the W
 * vertices of a block have the same joints slot by slot (block_uniform: overlapping
 * compares of the block's joints with themselves shifted by one vertex), the blend is
 * done in SoA directly: each entry of A (or of b) is Σ_k W_k e_k, W_k the block's weights
 * of slot k in SoA (shuffles) and e_k that entry of joint k broadcast from the palette.
 * No palette load per vertex and influence and no transpose: 48 broadcast FMAs per block
 * for LBS at 4 influences, against 64 full-register FMAs (W = 16) or 64 half-matrix ones
 * (W = 8) plus 52 (40) shuffles. The products and their order are those of the per-vertex
 * blend, so a block gives the same bits by either path (tests/deform/test_skin_order.c).
 * For DQS the flips are decided per tuple, once for consecutive blocks with the same
 * joints (from the sign table at W = 16, by the per-vertex path's dot product at W = 8),
 * and the dominant influence is not searched when no weight of the tuple can flip. A mesh
 * ordered by joint tuple (marey_skin_order_by_joints) takes this path for nearly all its
 * blocks.
 *
 * Ranges. W = 8 leaves a range's last partial block to the scalar reference. W = 16 copies
 * it into a zero-padded packed block on the stack, skins it with the same 16-lane code and
 * copies it out, so its results do not depend on how a mesh is split into ranges (or
 * threads).
 *
 * Called only at the matching SIMD level (src/core/cpu.c). */
#include "skin_internal.h"

#include <immintrin.h>
#include <math.h>

#if !defined(MAREYI_SKIN_W) || (MAREYI_SKIN_W != 8 && MAREYI_SKIN_W != 16)
#error "skin_simd.h: define MAREYI_SKIN_W as 8 or 16"
#endif

#define W MAREYI_SKIN_W
#define INLINE static inline __attribute__((always_inline))
#define SKIN_PRAGMA(x) _Pragma(#x)
/* Loops over registers unrolled in full, at -O2 too: both widths measured faster so (the
 * 8-wide blend by broadcast twice as fast: not unrolled, its accumulators live on the stack). */
#define UNROLL(n) SKIN_PRAGMA(GCC unroll n)

/* ---- the vector type ------------------------------------------------------------------------ */

#if W == 16
typedef __m512 vf;
typedef __mmask16 vmask;
#define VALIGN 64
#define SKIN_KERNEL(name) name##_avx512
#define v_set1 _mm512_set1_ps
#define v_zero _mm512_setzero_ps
#define v_load _mm512_load_ps
#define v_store _mm512_store_ps
#define v_add _mm512_add_ps
#define v_mul _mm512_mul_ps
#define v_fmadd _mm512_fmadd_ps
#define v_fmsub _mm512_fmsub_ps
#define v_fnmadd _mm512_fnmadd_ps
#define v_and _mm512_and_ps
#define v_xor _mm512_xor_ps
#define v_rsqrt _mm512_rsqrt14_ps /* 14 bits */
#define v_rcp _mm512_rcp14_ps     /* 14 bits */
INLINE vmask v_gt(vf a, vf b) { return _mm512_cmp_ps_mask(a, b, _CMP_GT_OQ); }
INLINE vmask v_lt(vf a, vf b) { return _mm512_cmp_ps_mask(a, b, _CMP_LT_OQ); }
INLINE vmask m_and(vmask a, vmask b) { return a & b; }
/* m ? a : b, lane-wise */
INLINE vf v_select(vmask m, vf a, vf b) { return _mm512_mask_blend_ps(m, b, a); }
/* 16 unorm8 / unorm16 values to float */
INLINE vf v_from_u8(const uint8_t *p)
{
    return _mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(_mm_loadu_si128((const __m128i *)(const void *)p)));
}
INLINE vf v_from_u16(const uint16_t *p)
{
    return _mm512_cvtepi32_ps(_mm512_cvtepu16_epi32(_mm256_loadu_si256((const __m256i *)(const void *)p)));
}
#else
typedef __m256 vf;
typedef __m256 vmask;
#define VALIGN 32
#define SKIN_KERNEL(name) name##_avx2
#define v_set1 _mm256_set1_ps
#define v_zero _mm256_setzero_ps
#define v_load _mm256_load_ps
#define v_store _mm256_store_ps
#define v_add _mm256_add_ps
#define v_mul _mm256_mul_ps
#define v_fmadd _mm256_fmadd_ps
#define v_fmsub _mm256_fmsub_ps
#define v_fnmadd _mm256_fnmadd_ps
#define v_and _mm256_and_ps
#define v_xor _mm256_xor_ps
#define v_rsqrt _mm256_rsqrt_ps /* 12 bits */
#define v_rcp _mm256_rcp_ps     /* 12 bits */
INLINE vmask v_gt(vf a, vf b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
INLINE vmask v_lt(vf a, vf b) { return _mm256_cmp_ps(a, b, _CMP_LT_OQ); }
INLINE vmask m_and(vmask a, vmask b) { return _mm256_and_ps(a, b); }
INLINE vf v_select(vmask m, vf a, vf b) { return _mm256_blendv_ps(b, a, m); }
/* 8 unorm8 / unorm16 values to float */
INLINE vf v_from_u8(const uint8_t *p)
{
    return _mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(_mm_loadl_epi64((const __m128i *)(const void *)p)));
}
INLINE vf v_from_u16(const uint16_t *p)
{
    return _mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(_mm_loadu_si128((const __m128i *)(const void *)p)));
}
#endif

/* ---- streams -------------------------------------------------------------------------------- */

#if W == 16
/* Lane i of component c of 16 packed xyz triples is float 3i + c of the 48: a two-source
 * permute of the first 32 floats, then one that fills the lanes past float 31 from the
 * last 16 (the tables below; vpermt2ps takes index bit 4 as the source select). */
static const int32_t load_idx[3][2][16] = {
    {{0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 1, 4, 7, 10, 13}, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 17, 20, 23, 26, 29}},
    {{1, 4, 7, 10, 13, 16, 19, 22, 25, 28, 31, 2, 5, 8, 11, 14}, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 18, 21, 24, 27, 30}},
    {{2, 5, 8, 11, 14, 17, 20, 23, 26, 29, 0, 3, 6, 9, 12, 15}, {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 16, 19, 22, 25, 28, 31}},
};
/* The inverse: register R of the output holds floats 16R..16R+15, first x and y merged,
 * then z. */
static const int32_t store_idx[3][2][16] = {
    {{0, 16, 0, 1, 17, 0, 2, 18, 0, 3, 19, 0, 4, 20, 0, 5}, {0, 1, 16, 3, 4, 17, 6, 7, 18, 9, 10, 19, 12, 13, 20, 15}},
    {{21, 0, 6, 22, 0, 7, 23, 0, 8, 24, 0, 9, 25, 0, 10, 26}, {0, 21, 2, 3, 22, 5, 6, 23, 8, 9, 24, 11, 12, 25, 14, 15}},
    {{0, 11, 27, 0, 12, 28, 0, 13, 29, 0, 14, 30, 0, 15, 31, 0}, {26, 1, 2, 27, 4, 5, 28, 7, 8, 29, 10, 11, 30, 13, 14, 31}},
};

INLINE __m512i idx(const int32_t *t) { return _mm512_loadu_si512((const void *)t); }

/* 16 packed xyz triples (48 floats, exactly) to SoA, and back. */
INLINE void load3_packed(const float *p, vf *x, vf *y, vf *z)
{
    __m512 a = _mm512_loadu_ps(p), b = _mm512_loadu_ps(p + 16), c = _mm512_loadu_ps(p + 32);
    *x = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, idx(load_idx[0][0]), b), idx(load_idx[0][1]), c);
    *y = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, idx(load_idx[1][0]), b), idx(load_idx[1][1]), c);
    *z = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, idx(load_idx[2][0]), b), idx(load_idx[2][1]), c);
}

INLINE void store3_packed(float *p, vf x, vf y, vf z)
{
#pragma GCC unroll 3
    for (int r = 0; r < 3; r++)
        _mm512_storeu_ps(p + 16 * r, _mm512_permutex2var_ps(_mm512_permutex2var_ps(x, idx(store_idx[r][0]), y),
                                                            idx(store_idx[r][1]), z));
}
#else
/* 8 packed xyz triples (24 floats, exactly: nothing read past them) to SoA. */
INLINE void load3_packed(const float *p, vf *x, vf *y, vf *z)
{
    __m256 m03 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(p + 0)), _mm_loadu_ps(p + 12), 1);
    __m256 m14 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(p + 4)), _mm_loadu_ps(p + 16), 1);
    __m256 m25 = _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(p + 8)), _mm_loadu_ps(p + 20), 1);
    __m256 xy = _mm256_shuffle_ps(m14, m25, _MM_SHUFFLE(2, 1, 3, 2));
    __m256 yz = _mm256_shuffle_ps(m03, m14, _MM_SHUFFLE(1, 0, 2, 1));
    *x = _mm256_shuffle_ps(m03, xy, _MM_SHUFFLE(2, 0, 3, 0));
    *y = _mm256_shuffle_ps(yz, xy, _MM_SHUFFLE(3, 1, 2, 0));
    *z = _mm256_shuffle_ps(yz, m25, _MM_SHUFFLE(3, 0, 3, 1));
}

/* The inverse: SoA to 24 packed floats (nothing written past them). */
INLINE void store3_packed(float *p, vf x, vf y, vf z)
{
    __m256 rxy = _mm256_shuffle_ps(x, y, _MM_SHUFFLE(2, 0, 2, 0));
    __m256 ryz = _mm256_shuffle_ps(y, z, _MM_SHUFFLE(3, 1, 3, 1));
    __m256 rzx = _mm256_shuffle_ps(z, x, _MM_SHUFFLE(3, 1, 2, 0));
    __m256 r03 = _mm256_shuffle_ps(rxy, rzx, _MM_SHUFFLE(2, 0, 2, 0));
    __m256 r14 = _mm256_shuffle_ps(ryz, rxy, _MM_SHUFFLE(3, 1, 2, 0));
    __m256 r25 = _mm256_shuffle_ps(rzx, ryz, _MM_SHUFFLE(3, 1, 3, 1));
    _mm_storeu_ps(p + 0, _mm256_castps256_ps128(r03));
    _mm_storeu_ps(p + 4, _mm256_castps256_ps128(r14));
    _mm_storeu_ps(p + 8, _mm256_castps256_ps128(r25));
    _mm_storeu_ps(p + 12, _mm256_extractf128_ps(r03, 1));
    _mm_storeu_ps(p + 16, _mm256_extractf128_ps(r14, 1));
    _mm_storeu_ps(p + 20, _mm256_extractf128_ps(r25, 1));
}
#endif

/* xyz streams of any stride: packed ones by shuffles, others through a small aligned
 * buffer. */
INLINE void load3(const float *base, size_t stride, uint32_t v, vf *x, vf *y, vf *z)
{
    if (stride == 12) {
        load3_packed(base + 3 * (size_t)v, x, y, z);
        return;
    }
    _Alignas(VALIGN) float t[3][W];
    for (int i = 0; i < W; i++) {
        const float *q = mareyi_skin_in(base, stride, v + (uint32_t)i);
        t[0][i] = q[0];
        t[1][i] = q[1];
        t[2][i] = q[2];
    }
    *x = v_load(t[0]);
    *y = v_load(t[1]);
    *z = v_load(t[2]);
}

INLINE void store3(float *base, size_t stride, uint32_t v, vf x, vf y, vf z)
{
    if (stride == 12) {
        store3_packed(base + 3 * (size_t)v, x, y, z);
        return;
    }
    _Alignas(VALIGN) float t[3][W];
    v_store(t[0], x);
    v_store(t[1], y);
    v_store(t[2], z);
    for (int i = 0; i < W; i++) {
        float *q = mareyi_skin_out(base, stride, v + (uint32_t)i);
        q[0] = t[0][i];
        q[1] = t[1][i];
        q[2] = t[2][i];
    }
}

/* Tangents (xyzw): xyz in SoA, w kept aside to be copied. */
INLINE void load_tangents(const float *base, size_t stride, uint32_t v, vf *x, vf *y, vf *z, float *w)
{
    _Alignas(VALIGN) float t[3][W];
    for (int i = 0; i < W; i++) {
        const float *q = mareyi_skin_in(base, stride, v + (uint32_t)i);
        t[0][i] = q[0];
        t[1][i] = q[1];
        t[2][i] = q[2];
        w[i] = q[3];
    }
    *x = v_load(t[0]);
    *y = v_load(t[1]);
    *z = v_load(t[2]);
}

INLINE void store_tangents(float *base, size_t stride, uint32_t v, vf x, vf y, vf z, const float *w)
{
    _Alignas(VALIGN) float t[3][W];
    v_store(t[0], x);
    v_store(t[1], y);
    v_store(t[2], z);
    for (int i = 0; i < W; i++) {
        float *q = mareyi_skin_out(base, stride, v + (uint32_t)i);
        q[0] = t[0][i];
        q[1] = t[1][i];
        q[2] = t[2][i];
        q[3] = w[i];
    }
}

/* The weights of W vertices as float, AoS (W × C, a multiple of W). Float weights are used
 * in place; unorm weights are widened W at a time, (float)u · (1/255) exactly as the
 * reference does. */
INLINE const float *block_weights(const marey_skin_job *job, uint32_t v, uint32_t C, float *tmp)
{
    size_t o = (size_t)v * C;
    if (job->weight_format == MAREY_WEIGHTS_FLOAT32) return (const float *)job->weights + o;
    if (job->weight_format == MAREY_WEIGHTS_UNORM8) {
        const uint8_t *s = (const uint8_t *)job->weights + o;
        const vf k = v_set1(1.0f / 255.0f);
        UNROLL(8)
        for (uint32_t i = 0; i < W * C; i += W) v_store(tmp + i, v_mul(v_from_u8(s + i), k));
    } else {
        const uint16_t *s = (const uint16_t *)job->weights + o;
        const vf k = v_set1(1.0f / 65535.0f);
        UNROLL(8)
        for (uint32_t i = 0; i < W * C; i += W) v_store(tmp + i, v_mul(v_from_u16(s + i), k));
    }
    return tmp;
}

/* ---- vertical helpers ----------------------------------------------------------------------- */

/* v *= sign / ‖v‖ where 1e-30 < ‖v‖² < ∞ (else v is only multiplied by sign);
 * sign: sign bits to apply. */
INLINE void normalize_v(vf *x, vf *y, vf *z, vf sign)
{
    vf l2 = v_fmadd(*x, *x, v_fmadd(*y, *y, v_mul(*z, *z)));
    vf r = v_rsqrt(l2);
    /* One Newton step: r (1.5 − 0.5 l2 r²); 12 or 14 bits become ~23-24 (the step squares
     * the relative error), then rounding: within 2 ulps of 1/√l2. */
    vf hl = v_mul(l2, v_set1(0.5f));
    r = v_mul(r, v_fnmadd(v_mul(hl, r), r, v_set1(1.5f)));
    vmask ok = m_and(v_gt(l2, v_set1(1e-30f)), v_lt(l2, v_set1(INFINITY)));
    r = v_select(ok, r, v_set1(1.0f));
    r = v_xor(r, sign);
    *x = v_mul(*x, r);
    *y = v_mul(*y, r);
    *z = v_mul(*z, r);
}

/* r × (r × v + w v): half the rotation's offset of v for a unit quaternion (r, w)
 * (v + 2 · this = q v q*); for q = λ(r, w) it is λ² times that. */
INLINE void rot_offset_half(vf rx, vf ry, vf rz, vf w, vf vx, vf vy, vf vz, vf *ox, vf *oy, vf *oz)
{
    vf ux = v_fmadd(w, vx, v_fmsub(ry, vz, v_mul(rz, vy)));
    vf uy = v_fmadd(w, vy, v_fmsub(rz, vx, v_mul(rx, vz)));
    vf uz = v_fmadd(w, vz, v_fmsub(rx, vy, v_mul(ry, vx)));
    *ox = v_fmsub(ry, uz, v_mul(rz, uy));
    *oy = v_fmsub(rz, ux, v_mul(rx, uz));
    *oz = v_fmsub(rx, uy, v_mul(ry, ux));
}

/* ---- width-specific transposes -------------------------------------------------------------- */

#if W == 16
/* The palette offsets (joint · floats_per_entry) of 16 vertices' influences, AoS, widened
 * and scaled 16 at a time: the blend then addresses the palette with one load of the
 * offset instead of a zero-extension and a shift per influence. */
INLINE const uint32_t *block_offsets(const uint16_t *jj, uint32_t C, uint32_t *tmp)
{
#pragma GCC unroll 8
    for (uint32_t i = 0; i < 16 * C; i += 16) {
        __m256i j = _mm256_loadu_si256((const __m256i *)(const void *)(jj + i));
        _mm512_store_si512((void *)(tmp + i), _mm512_slli_epi32(_mm512_cvtepu16_epi32(j), 4));
    }
    return tmp;
}

/* Four registers s[g] (g = group of 4 vertices) whose 128-bit block L holds those 4
 * vertices' values of item L: to o[L] holding all 16 vertices' values of item L, lane
 * 4g + i for vertex 4g + i (a 4x4 transpose of 128-bit blocks, 8 shuffles). */
INLINE void transpose_blocks(__m512 s0, __m512 s1, __m512 s2, __m512 s3, __m512 o[4])
{
    __m512 u0 = _mm512_shuffle_f32x4(s0, s1, _MM_SHUFFLE(1, 0, 1, 0));
    __m512 u1 = _mm512_shuffle_f32x4(s2, s3, _MM_SHUFFLE(1, 0, 1, 0));
    __m512 u2 = _mm512_shuffle_f32x4(s0, s1, _MM_SHUFFLE(3, 2, 3, 2));
    __m512 u3 = _mm512_shuffle_f32x4(s2, s3, _MM_SHUFFLE(3, 2, 3, 2));
    o[0] = _mm512_shuffle_f32x4(u0, u1, _MM_SHUFFLE(2, 0, 2, 0));
    o[1] = _mm512_shuffle_f32x4(u0, u1, _MM_SHUFFLE(3, 1, 3, 1));
    o[2] = _mm512_shuffle_f32x4(u2, u3, _MM_SHUFFLE(2, 0, 2, 0));
    o[3] = _mm512_shuffle_f32x4(u2, u3, _MM_SHUFFLE(3, 1, 3, 1));
}

/* Lane i = a[i · C + k] of 16 vertices' values stored AoS (C = 2, 4 or 8 per vertex, 16 C
 * floats, 64-byte aligned or not): each pair of registers holds 32 / C vertices, brought to
 * their lanes by one two-source permute (index C · (i mod 32/C) + k), the C/2 pairs merged
 * by blends. No gather: on this hardware a 16-lane gather costs about as much as a dozen
 * permutes. */
INLINE __m512 soa_column(const float *a, const uint32_t C, uint32_t k, __m512i pair_idx)
{
    const uint32_t per = 32 / C;
    const __m512i ix = _mm512_add_epi32(pair_idx, _mm512_set1_epi32((int)k));
    __m512 r = _mm512_permutex2var_ps(_mm512_loadu_ps(a), ix, _mm512_loadu_ps(a + 16));
#pragma GCC unroll 4
    for (uint32_t p = 1; p < C / 2; p++)
        r = _mm512_mask_blend_ps((__mmask16)(((1u << per) - 1) << (p * per)), r,
                                 _mm512_permutex2var_ps(_mm512_loadu_ps(a + 32 * p), ix, _mm512_loadu_ps(a + 32 * p + 16)));
    return r;
}

/* The index vector soa_column takes for C = 2, 4 or 8: lane i = C · (i mod 32/C). */
INLINE __m512i soa_pair_index(uint32_t C)
{
    return _mm512_mullo_epi32(_mm512_and_si512(_mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                                               _mm512_set1_epi32((int)(32 / C) - 1)),
                              _mm512_set1_epi32((int)C));
}

/* 16 column-major 4x4 matrices (one per register, vertex i in r[i]) to SoA: m[L][row] is
 * entry (row, column L) of the 16 matrices, rows 0..2 only. */
INLINE void transpose16_skip_last_row(const __m512 r[16], __m512 m[4][3])
{
    __m512 s[4][3]; /* s[g][row]: block L = (row, column L) of vertices 4g..4g+3 */
#pragma GCC unroll 4
    for (int g = 0; g < 4; g++) {
        __m512 lo01 = _mm512_unpacklo_ps(r[4 * g], r[4 * g + 1]), hi01 = _mm512_unpackhi_ps(r[4 * g], r[4 * g + 1]);
        __m512 lo23 = _mm512_unpacklo_ps(r[4 * g + 2], r[4 * g + 3]), hi23 = _mm512_unpackhi_ps(r[4 * g + 2], r[4 * g + 3]);
        s[g][0] = _mm512_shuffle_ps(lo01, lo23, _MM_SHUFFLE(1, 0, 1, 0));
        s[g][1] = _mm512_shuffle_ps(lo01, lo23, _MM_SHUFFLE(3, 2, 3, 2));
        s[g][2] = _mm512_shuffle_ps(hi01, hi23, _MM_SHUFFLE(1, 0, 1, 0));
    }
#pragma GCC unroll 3
    for (int row = 0; row < 3; row++) {
        __m512 o[4];
        transpose_blocks(s[0][row], s[1][row], s[2][row], s[3][row], o);
        for (int L = 0; L < 4; L++) m[L][row] = o[L];
    }
}

/* A copy of vertices [v, end) (end − v < 16) of a job as a 16-vertex packed job on the
 * stack, zero-padded (joint 0, weight 0, position 0): skinned by the same 16-lane code,
 * then copied out. */
typedef struct tail_block {
    marey_skin_job job;
    _Alignas(64) float pos[48], nrm[48], tan[64], opos[48], onrm[48], otan[64];
    _Alignas(64) uint16_t joints[16 * MAREY_SKIN_MAX_INFLUENCES];
    _Alignas(64) float weights[16 * MAREY_SKIN_MAX_INFLUENCES];
} tail_block;

static void tail_setup(tail_block *t, const marey_skin_job *job, uint32_t v, uint32_t end)
{
    const uint32_t n = end - v, C = job->influence_count;
    memset(t, 0, sizeof *t);
    t->job = *job;
    t->job.vertex_count = 16;
    t->job.joints = t->joints;
    t->job.weights = t->weights;
    memcpy(t->joints, job->joints + (size_t)v * C, (size_t)n * C * sizeof(uint16_t));
    size_t wsize = job->weight_format == MAREY_WEIGHTS_FLOAT32 ? 4 : job->weight_format == MAREY_WEIGHTS_UNORM16 ? 2 : 1;
    memcpy(t->weights, (const char *)job->weights + (size_t)v * C * wsize, (size_t)n * C * wsize);
    const size_t ips = mareyi_skin_stride(job->in_position_stride, 12);
    const size_t ins = mareyi_skin_stride(job->in_normal_stride, 12);
    const size_t its = mareyi_skin_stride(job->in_tangent_stride, 16);
    for (uint32_t i = 0; i < n; i++) {
        memcpy(t->pos + 3 * i, mareyi_skin_in(job->in_positions, ips, v + i), 12);
        if (job->in_normals) memcpy(t->nrm + 3 * i, mareyi_skin_in(job->in_normals, ins, v + i), 12);
        if (job->in_tangents) memcpy(t->tan + 4 * i, mareyi_skin_in(job->in_tangents, its, v + i), 16);
    }
    t->job.in_positions = t->pos;
    t->job.in_normals = job->in_normals ? t->nrm : NULL;
    t->job.in_tangents = job->in_tangents ? t->tan : NULL;
    t->job.out_positions = t->opos;
    t->job.out_normals = job->out_normals ? t->onrm : NULL;
    t->job.out_tangents = job->out_tangents ? t->otan : NULL;
    t->job.in_position_stride = t->job.in_normal_stride = t->job.out_position_stride = t->job.out_normal_stride = 12;
    t->job.in_tangent_stride = t->job.out_tangent_stride = 16;
}

static void tail_finish(const tail_block *t, const marey_skin_job *job, uint32_t v, uint32_t end)
{
    const size_t ops = mareyi_skin_stride(job->out_position_stride, 12);
    const size_t ons = mareyi_skin_stride(job->out_normal_stride, 12);
    const size_t ots = mareyi_skin_stride(job->out_tangent_stride, 16);
    const bool do_n = job->in_normals && job->out_normals;
    const bool do_t = job->in_tangents && job->out_tangents;
    for (uint32_t i = 0; i < end - v; i++) {
        memcpy(mareyi_skin_out(job->out_positions, ops, v + i), t->opos + 3 * i, 12);
        if (do_n) memcpy(mareyi_skin_out(job->out_normals, ons, v + i), t->onrm + 3 * i, 12);
        if (do_t) memcpy(mareyi_skin_out(job->out_tangents, ots, v + i), t->otan + 4 * i, 16);
    }
}

#else
/* 8x8 transpose keeping outputs 0, 1, 2, 4, 5, 6 (the rows of the two columns held by each
 * input register; rows 3 and 7 are the matrices' last row, not needed). */
INLINE void transpose8_skip37(const __m256 r[8], __m256 o[6])
{
    __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
    __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
    __m256 t4 = _mm256_unpacklo_ps(r[4], r[5]), t5 = _mm256_unpackhi_ps(r[4], r[5]);
    __m256 t6 = _mm256_unpacklo_ps(r[6], r[7]), t7 = _mm256_unpackhi_ps(r[6], r[7]);
    __m256 s0 = _mm256_shuffle_ps(t0, t2, 0x44), s1 = _mm256_shuffle_ps(t0, t2, 0xEE);
    __m256 s2 = _mm256_shuffle_ps(t1, t3, 0x44);
    __m256 s4 = _mm256_shuffle_ps(t4, t6, 0x44), s5 = _mm256_shuffle_ps(t4, t6, 0xEE);
    __m256 s6 = _mm256_shuffle_ps(t5, t7, 0x44);
    o[0] = _mm256_permute2f128_ps(s0, s4, 0x20);
    o[1] = _mm256_permute2f128_ps(s1, s5, 0x20);
    o[2] = _mm256_permute2f128_ps(s2, s6, 0x20);
    o[3] = _mm256_permute2f128_ps(s0, s4, 0x31);
    o[4] = _mm256_permute2f128_ps(s1, s5, 0x31);
    o[5] = _mm256_permute2f128_ps(s2, s6, 0x31);
}

/* Four 4-vectors per 128-bit half (r_i = (v_i | v_{i+4})) to SoA x, y, z, w. */
INLINE void transpose4x8(__m256 r0, __m256 r1, __m256 r2, __m256 r3, __m256 o[4])
{
    __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
    __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
    o[0] = _mm256_shuffle_ps(t0, t2, 0x44);
    o[1] = _mm256_shuffle_ps(t0, t2, 0xEE);
    o[2] = _mm256_shuffle_ps(t1, t3, 0x44);
    o[3] = _mm256_shuffle_ps(t1, t3, 0xEE);
}

INLINE __m256 pair128(const float *lo, const float *hi)
{
    return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(lo)), _mm_loadu_ps(hi), 1);
}

/* o[c] lane i = r[i] lane c (24 shuffles). */
INLINE void transpose8x8(const __m256 r[8], __m256 o[8])
{
    __m256 t[8], u[8];
    UNROLL(4)
    for (int i = 0; i < 8; i += 2) {
        t[i] = _mm256_unpacklo_ps(r[i], r[i + 1]);
        t[i + 1] = _mm256_unpackhi_ps(r[i], r[i + 1]);
    }
    UNROLL(2)
    for (int g = 0; g < 8; g += 4) {
        u[g + 0] = _mm256_shuffle_ps(t[g + 0], t[g + 2], 0x44);
        u[g + 1] = _mm256_shuffle_ps(t[g + 0], t[g + 2], 0xEE);
        u[g + 2] = _mm256_shuffle_ps(t[g + 1], t[g + 3], 0x44);
        u[g + 3] = _mm256_shuffle_ps(t[g + 1], t[g + 3], 0xEE);
    }
    UNROLL(4)
    for (int k = 0; k < 4; k++) {
        o[k] = _mm256_permute2f128_ps(u[k], u[4 + k], 0x20);
        o[4 + k] = _mm256_permute2f128_ps(u[k], u[4 + k], 0x31);
    }
}

/* Lane i = a[i · C + k], k = 0..C−1, of 8 vertices' values stored AoS (C = 2, 4 or 8):
 * shuffles of the C registers that hold them (2, 4 and 3 per k). */
INLINE void soa_columns8(const float *a, const uint32_t C, __m256 o[8])
{
    if (C == 2) {
        __m256 r0 = _mm256_loadu_ps(a), r1 = _mm256_loadu_ps(a + 8);
        /* lanes 0 1 4 5 | 2 3 6 7 of the vertices, then the 64-bit pairs put in order */
        o[0] = _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(_mm256_shuffle_ps(r0, r1, 0x88)), 0xD8));
        o[1] = _mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(_mm256_shuffle_ps(r0, r1, 0xDD)), 0xD8));
    } else if (C == 4) {
        /* register r holds vertices 2r and 2r + 1: regroup as (v_i | v_{i+4}) */
        __m256 r0 = _mm256_loadu_ps(a), r1 = _mm256_loadu_ps(a + 8);
        __m256 r2 = _mm256_loadu_ps(a + 16), r3 = _mm256_loadu_ps(a + 24);
        transpose4x8(_mm256_permute2f128_ps(r0, r2, 0x20), _mm256_permute2f128_ps(r0, r2, 0x31),
                     _mm256_permute2f128_ps(r1, r3, 0x20), _mm256_permute2f128_ps(r1, r3, 0x31), o);
    } else {
        __m256 r[8];
        for (int i = 0; i < 8; i++) r[i] = _mm256_loadu_ps(a + 8 * i);
        transpose8x8(r, o);
    }
}
#endif

/* ---- blocks that share their joints --------------------------------------------------------
 * When the W vertices of a block have the same joints slot by slot (a mesh ordered by joint
 * set: marey_skin_order_by_joints), the blend needs no per-vertex palette loads and no
 * transpose: each entry of the blended matrix (or dual quaternion) is Σ_k W_k · e_k, with
 * W_k the block's weights of slot k in SoA and e_k that entry of joint k broadcast from the
 * palette. The sums are the same products in the same order as the per-vertex blend, so
 * both give the same bits and a block may take either path. Influence counts 1, 2, 4 and
 * 8 (the kernels' fast paths) take it. */

/* Whether the W vertices from jj have the same C joints: the block's 2CW bytes from byte
 * 2C on equal those from byte 0, n = 2C(W − 1) bytes compared by overlapping 32- or 16-byte
 * loads, each within the block: [o, o + 32) with o ≤ n − 32, or [0, 16) and [n − 16, n)
 * when 16 ≤ n < 32 (and the same from byte 2C, which ends at 2C + n = 2CW). The one block
 * of fewer bytes (W = 8, C = 1: 16 bytes, n = 14) is compared whole with its first joint. */
INLINE bool block_uniform(const uint16_t *jj, const uint32_t C)
{
    const char *a = (const char *)(const void *)jj, *b = a + 2 * C;
    const uint32_t n = 2 * C * (W - 1);
    if (n < 16) {
        __m128i x = _mm_loadu_si128((const __m128i *)(const void *)a);
        return _mm_movemask_epi8(_mm_cmpeq_epi16(x, _mm_set1_epi16((short)jj[0]))) == 0xFFFF;
    }
    if (n >= 32) {
        for (uint32_t o = 0;; o += 32) {
            if (o + 32 > n) o = n - 32;
            __m256i x = _mm256_loadu_si256((const __m256i *)(const void *)(a + o));
            __m256i y = _mm256_loadu_si256((const __m256i *)(const void *)(b + o));
            if (_mm256_movemask_epi8(_mm256_cmpeq_epi8(x, y)) != -1) return false;
            if (o + 32 >= n) return true;
        }
    }
    /* 16 ≤ n < 32 (W = 8, C = 2; W = 16, C = 1) */
    __m128i x0 = _mm_loadu_si128((const __m128i *)(const void *)a);
    __m128i y0 = _mm_loadu_si128((const __m128i *)(const void *)b);
    __m128i x1 = _mm_loadu_si128((const __m128i *)(const void *)(a + n - 16));
    __m128i y1 = _mm_loadu_si128((const __m128i *)(const void *)(b + n - 16));
    return _mm_movemask_epi8(_mm_and_si128(_mm_cmpeq_epi8(x0, y0), _mm_cmpeq_epi8(x1, y1))) == 0xFFFF;
}

/* The influence counts whose blocks may take the broadcast blend. */
INLINE bool broadcast_counts(const uint32_t C) { return C == 1 || C == 2 || C == 4 || C == 8; }

/* The block's weights by slot, SoA: wk[k] lane i = w[i · C + k] (C = 1, 2, 4 or 8). */
INLINE void block_weights_soa(const float *w, const uint32_t C, vf wk[8])
{
#if W == 16
    if (C == 1) {
        wk[0] = _mm512_loadu_ps(w);
        return;
    }
    const __m512i pair_idx = soa_pair_index(C);
#pragma GCC unroll 8
    for (uint32_t k = 0; k < C; k++) wk[k] = soa_column(w, C, k, pair_idx);
#else
    if (C == 1) wk[0] = _mm256_loadu_ps(w);
    else soa_columns8(w, C, wk);
#endif
}

/* ---- LBS ------------------------------------------------------------------------------------ */

/* The blended matrices A = Σ w_k M_k of vertices [v, v + W) in SoA: m[column][row], rows
 * 0..2 (column 3 is the translation). otmp: W · MAREY_SKIN_MAX_INFLUENCES scratch. */
INLINE void lbs_blend(const marey_skin_job *job, uint32_t v, const uint32_t C, const float *w, uint32_t *otmp,
                      vf m[4][3])
{
    const float *M = job->matrices[0].m;
#if W == 16
    const uint32_t *off = block_offsets(job->joints + (size_t)v * C, C, otmp);
    __m512 A[16];
#pragma GCC unroll 16
    for (uint32_t i = 0; i < 16; i++) {
        __m512 a = _mm512_mul_ps(_mm512_set1_ps(w[i * C]), _mm512_loadu_ps(M + off[i * C]));
#pragma GCC unroll 8
        for (uint32_t k = 1; k < C; k++)
            a = _mm512_fmadd_ps(_mm512_set1_ps(w[i * C + k]), _mm512_loadu_ps(M + off[i * C + k]), a);
        A[i] = a;
    }
    transpose16_skip_last_row(A, m);
#else
    (void)otmp;
    const uint16_t *jj = job->joints + (size_t)v * C;
    __m256 A[8], B[8];
    for (uint32_t i = 0; i < 8; i++) {
        const float *mm = M + 16 * (size_t)jj[i * C];
        __m256 wk = _mm256_broadcast_ss(&w[i * C]);
        __m256 a = _mm256_mul_ps(wk, _mm256_loadu_ps(mm));
        __m256 b = _mm256_mul_ps(wk, _mm256_loadu_ps(mm + 8));
        for (uint32_t k = 1; k < C; k++) {
            mm = M + 16 * (size_t)jj[i * C + k];
            wk = _mm256_broadcast_ss(&w[i * C + k]);
            a = _mm256_fmadd_ps(wk, _mm256_loadu_ps(mm), a);
            b = _mm256_fmadd_ps(wk, _mm256_loadu_ps(mm + 8), b);
        }
        A[i] = a;
        B[i] = b;
    }
    /* a: L00 L10 L20 L01 L11 L21; b: L02 L12 L22 tx ty tz (L row-col) */
    __m256 a[6], b[6];
    transpose8_skip37(A, a);
    transpose8_skip37(B, b);
    for (int r = 0; r < 3; r++) {
        m[0][r] = a[r];
        m[1][r] = a[3 + r];
        m[2][r] = b[r];
        m[3][r] = b[3 + r];
    }
#endif
}

#if W == 16
typedef __m512i vi;
#else
typedef __m256i vi;
#endif

/* The dominant influence's slot per lane, from the weights by slot (wk[k], k < C): strict
 * compares, so that the first of equal weights wins, as in mareyi_skin_dominant. */
INLINE vi dominant_slot(const vf wk[8], const uint32_t C)
{
    vf best = wk[0];
#if W == 16
    __m512i slot = _mm512_setzero_si512();
    UNROLL(8)
    for (uint32_t k = 1; k < C; k++) {
        __mmask16 gt = _mm512_cmp_ps_mask(wk[k], best, _CMP_GT_OQ);
        best = _mm512_mask_mov_ps(best, gt, wk[k]);
        slot = _mm512_mask_mov_epi32(slot, gt, _mm512_set1_epi32((int)k));
    }
#else
    __m256i slot = _mm256_setzero_si256();
    UNROLL(8)
    for (uint32_t k = 1; k < C; k++) {
        __m256 gt = _mm256_cmp_ps(wk[k], best, _CMP_GT_OQ);
        best = _mm256_blendv_ps(best, wk[k], gt);
        slot = _mm256_castps_si256(_mm256_blendv_ps(_mm256_castsi256_ps(slot),
                                                    _mm256_castsi256_ps(_mm256_set1_epi32((int)k)), gt));
    }
#endif
    return slot;
}

/* lbs_blend for a block whose vertices share their C joints (C = 1, 2, 4, 8). */
INLINE void lbs_blend_uniform(const marey_skin_job *job, const uint16_t *jj, const uint32_t C, const float *w,
                              vf m[4][3])
{
    vf wk[8];
    UNROLL(8)
    for (int k = 0; k < 8; k++) wk[k] = v_zero(); /* defined for -O3's sake; C of them are set */
    block_weights_soa(w, C, wk);
    const float *e = job->matrices[jj[0]].m;
    UNROLL(4)
    for (int c = 0; c < 4; c++)
        UNROLL(3)
        for (int r = 0; r < 3; r++) m[c][r] = v_mul(wk[0], v_set1(e[4 * c + r]));
    UNROLL(8)
    for (uint32_t k = 1; k < C; k++) {
        e = job->matrices[jj[k]].m;
        UNROLL(4)
        for (int c = 0; c < 4; c++)
            UNROLL(3)
            for (int r = 0; r < 3; r++) m[c][r] = v_fmadd(wk[k], v_set1(e[4 * c + r]), m[c][r]);
    }
}

/* Whole blocks of W vertices from begin; end − begin must be a multiple of W. */
INLINE void lbs_blocks(const marey_skin_job *job, uint32_t begin, uint32_t end, const uint32_t C,
                       marey_skin_normals path)
{
    const size_t ips = mareyi_skin_stride(job->in_position_stride, 12);
    const size_t ins = mareyi_skin_stride(job->in_normal_stride, 12);
    const size_t its = mareyi_skin_stride(job->in_tangent_stride, 16);
    const size_t ops = mareyi_skin_stride(job->out_position_stride, 12);
    const size_t ons = mareyi_skin_stride(job->out_normal_stride, 12);
    const size_t ots = mareyi_skin_stride(job->out_tangent_stride, 16);
    const bool do_n = job->in_normals && job->out_normals;
    const bool do_t = job->in_tangents && job->out_tangents;
    _Alignas(VALIGN) float wtmp[W * MAREY_SKIN_MAX_INFLUENCES];
    _Alignas(VALIGN) uint32_t otmp[W * MAREY_SKIN_MAX_INFLUENCES];
    const bool uniform_ok = broadcast_counts(C);
    for (uint32_t v = begin; v + W <= end; v += W) {
        const float *w = block_weights(job, v, C, wtmp);
        vf m[4][3]; /* m[column][row]; column 3 is the translation */
        const uint16_t *jj = job->joints + (size_t)v * C;
        if (uniform_ok && block_uniform(jj, C)) lbs_blend_uniform(job, jj, C, w, m);
        else lbs_blend(job, v, C, w, otmp, m);
        vf px, py, pz, nx = v_zero(), ny = nx, nz = nx, tx = nx, ty = nx, tz = nx;
        _Alignas(VALIGN) float tw[W];
        load3(job->in_positions, ips, v, &px, &py, &pz);
        if (do_n) load3(job->in_normals, ins, v, &nx, &ny, &nz);
        if (do_t) load_tangents(job->in_tangents, its, v, &tx, &ty, &tz, tw);
        vf ox = v_fmadd(m[0][0], px, v_fmadd(m[1][0], py, v_fmadd(m[2][0], pz, m[3][0])));
        vf oy = v_fmadd(m[0][1], px, v_fmadd(m[1][1], py, v_fmadd(m[2][1], pz, m[3][1])));
        vf oz = v_fmadd(m[0][2], px, v_fmadd(m[1][2], py, v_fmadd(m[2][2], pz, m[3][2])));
        store3(job->out_positions, ops, v, ox, oy, oz);
        if (do_n && path != MAREY_SKIN_NORMALS_COFACTOR) {
            /* A rigid palette: L n (skin.h), no cofactor products, no sign. */
            vf rx = v_fmadd(m[0][0], nx, v_fmadd(m[1][0], ny, v_mul(m[2][0], nz)));
            vf ry = v_fmadd(m[0][1], nx, v_fmadd(m[1][1], ny, v_mul(m[2][1], nz)));
            vf rz = v_fmadd(m[0][2], nx, v_fmadd(m[1][2], ny, v_mul(m[2][2], nz)));
            if (path == MAREY_SKIN_NORMALS_RIGID) normalize_v(&rx, &ry, &rz, v_zero());
            store3(job->out_normals, ons, v, rx, ry, rz);
        } else if (do_n) {
            /* cof(L) columns: k0 = c1 × c2, k1 = c2 × c0, k2 = c0 × c1 (c_i = L's columns). */
            vf c0x = m[0][0], c0y = m[0][1], c0z = m[0][2], c1x = m[1][0], c1y = m[1][1], c1z = m[1][2];
            vf c2x = m[2][0], c2y = m[2][1], c2z = m[2][2];
            vf k0x = v_fmsub(c1y, c2z, v_mul(c1z, c2y));
            vf k0y = v_fmsub(c1z, c2x, v_mul(c1x, c2z));
            vf k0z = v_fmsub(c1x, c2y, v_mul(c1y, c2x));
            vf k1x = v_fmsub(c2y, c0z, v_mul(c2z, c0y));
            vf k1y = v_fmsub(c2z, c0x, v_mul(c2x, c0z));
            vf k1z = v_fmsub(c2x, c0y, v_mul(c2y, c0x));
            vf k2x = v_fmsub(c0y, c1z, v_mul(c0z, c1y));
            vf k2y = v_fmsub(c0z, c1x, v_mul(c0x, c1z));
            vf k2z = v_fmsub(c0x, c1y, v_mul(c0y, c1x));
            vf det = v_fmadd(c0x, k0x, v_fmadd(c0y, k0y, v_mul(c0z, k0z)));
            vf sign = v_and(det, v_set1(-0.0f));
            vf rx = v_fmadd(k0x, nx, v_fmadd(k1x, ny, v_mul(k2x, nz)));
            vf ry = v_fmadd(k0y, nx, v_fmadd(k1y, ny, v_mul(k2y, nz)));
            vf rz = v_fmadd(k0z, nx, v_fmadd(k1z, ny, v_mul(k2z, nz)));
            normalize_v(&rx, &ry, &rz, sign);
            store3(job->out_normals, ons, v, rx, ry, rz);
        }
        if (do_t) {
            vf rx = v_fmadd(m[0][0], tx, v_fmadd(m[1][0], ty, v_mul(m[2][0], tz)));
            vf ry = v_fmadd(m[0][1], tx, v_fmadd(m[1][1], ty, v_mul(m[2][1], tz)));
            vf rz = v_fmadd(m[0][2], tx, v_fmadd(m[1][2], ty, v_mul(m[2][2], tz)));
            normalize_v(&rx, &ry, &rz, v_zero());
            store_tangents(job->out_tangents, ots, v, rx, ry, rz, tw);
        }
    }
}

INLINE void lbs_body(const marey_skin_job *job, uint32_t begin, uint32_t end, const uint32_t C,
                     marey_skin_normals path)
{
    uint32_t full = begin + (end - begin) / W * W;
    lbs_blocks(job, begin, full, C, path);
    if (full < end) {
#if W == 16
        tail_block t;
        tail_setup(&t, job, full, end);
        lbs_blocks(&t.job, 0, 16, C, path);
        tail_finish(&t, job, full, end);
#else
        mareyi_skin_lbs_scalar_path(job, full, end, path);
#endif
    }
}

typedef marey_skin_normals lbs_path;
static void lbs_1(const marey_skin_job *j, uint32_t b, uint32_t e, lbs_path p) { lbs_body(j, b, e, 1, p); }
static void lbs_2(const marey_skin_job *j, uint32_t b, uint32_t e, lbs_path p) { lbs_body(j, b, e, 2, p); }
static void lbs_4(const marey_skin_job *j, uint32_t b, uint32_t e, lbs_path p) { lbs_body(j, b, e, 4, p); }
static void lbs_8(const marey_skin_job *j, uint32_t b, uint32_t e, lbs_path p) { lbs_body(j, b, e, 8, p); }
static void lbs_n(const marey_skin_job *j, uint32_t b, uint32_t e, lbs_path p) { lbs_body(j, b, e, j->influence_count, p); }

void SKIN_KERNEL(mareyi_skin_lbs)(const marey_skin_job *job, uint32_t begin, uint32_t end, marey_skin_normals path)
{
    switch (job->influence_count) {
    case 1: lbs_1(job, begin, end, path); break;
    case 2: lbs_2(job, begin, end, path); break;
    case 4: lbs_4(job, begin, end, path); break;
    case 8: lbs_8(job, begin, end, path); break;
    default: lbs_n(job, begin, end, path); break;
    }
}

/* ---- DQS ------------------------------------------------------------------------------------ */

/* The palette's real parts in SoA, r[c · row + j] = component c of joint j, zero past the
 * last joint (row ≥ joint_count). */
static void real_parts_soa(const marey_skin_job *job, uint32_t row, float *r)
{
    memset(r, 0, 4 * (size_t)row * sizeof *r);
    for (uint32_t j = 0; j < job->joint_count; j++) {
        const marey_quat q = job->dualquats[j].real;
        r[j] = q.x;
        r[row + j] = q.y;
        r[2 * row + j] = q.z;
        r[3 * row + j] = q.w;
    }
}

#if W == 8
/* At W = 8 only whether some pair of the palette flips (no table: the per-vertex path
 * decides each flip from the quaternions). */
typedef struct sign_table {
    bool none; /* no pair flips: the whole palette in one hemisphere */
} sign_table;

/* Whether no pair of the palette's real parts has a negative dot product, computed as
 * the per-vertex path computes it (fmadd(a₀, b₀, fmadd(a₁, b₁, fmadd(a₂, b₂, a₃ b₃))),
 * symmetric in a and b), eight pairs at a time: then no weight ever flips. J²/2 dot
 * products, so only asked for palettes of up to 128 joints (a few µs at most). */
static bool palette_one_hemisphere(const marey_skin_job *job)
{
    const uint32_t J = job->joint_count;
    if (J > 128) return false;
    _Alignas(32) float r[4][128 + 8];
    real_parts_soa(job, 128 + 8, r[0]);
    __m256 neg = _mm256_setzero_ps();
    for (uint32_t a = 0; a < J; a++) {
        const __m256 a0 = _mm256_set1_ps(r[0][a]), a1 = _mm256_set1_ps(r[1][a]);
        const __m256 a2 = _mm256_set1_ps(r[2][a]), a3 = _mm256_set1_ps(r[3][a]);
        for (uint32_t b = a + 1 - (a + 1) % 8; b < J; b += 8) { /* padding lanes are 0: no flip */
            __m256 d = _mm256_fmadd_ps(_mm256_load_ps(r[0] + b), a0,
                       _mm256_fmadd_ps(_mm256_load_ps(r[1] + b), a1,
                       _mm256_fmadd_ps(_mm256_load_ps(r[2] + b), a2, _mm256_mul_ps(_mm256_load_ps(r[3] + b), a3))));
            neg = _mm256_or_ps(neg, _mm256_cmp_ps(d, _mm256_setzero_ps(), _CMP_LT_OQ));
        }
    }
    return _mm256_movemask_ps(neg) == 0;
}
#else
struct sign_table;
#endif

#if W == 16
/* The most joints the sign table covers (a 256 x 256 bit matrix, 8 KiB). */
#define SIGN_TABLE_JOINTS 256

/* bits[d · W + k / 32] bit k % 32 = (q_k.real · q_d.real < 0), W = words per row (a power
 * of two, 1 << log_w). */
typedef struct sign_table {
    uint32_t log_w;
    uint32_t words; /* 32 or 128 when the table is looked up with permutes (J ≤ 64), else 0 */
    bool none;      /* no pair flips: the whole palette in one hemisphere */
    _Alignas(64) uint32_t bits[SIGN_TABLE_JOINTS * SIGN_TABLE_JOINTS / 32];
} sign_table;

/* The antipodality signs of every palette pair, with the reference's own arithmetic (the
 * products summed left to right, no FMA), so that each flip is the reference's. */
static void sign_table_build(const marey_skin_job *job, sign_table *t)
{
    const uint32_t J = job->joint_count, blocks = (J + 15) / 16;
    uint32_t log_w = 0;
    while ((1u << log_w) * 32 < J) log_w++;
    t->log_w = log_w;
    t->words = J <= 32 ? 32 : J <= 64 ? 128 : 0;
    memset(t->bits, 0, 128 * sizeof(uint32_t)); /* the permute lookup loads all 128 words */
    _Alignas(64) float r[4][SIGN_TABLE_JOINTS];
    real_parts_soa(job, SIGN_TABLE_JOINTS, r[0]);
    uint16_t *rows = (uint16_t *)(void *)t->bits;
    const uint32_t row16 = 2u << log_w; /* 16-bit words per row */
    for (uint32_t d = 0; d < J; d++) {
        __m512 d0 = _mm512_set1_ps(r[0][d]), d1 = _mm512_set1_ps(r[1][d]);
        __m512 d2 = _mm512_set1_ps(r[2][d]), d3 = _mm512_set1_ps(r[3][d]);
        for (uint32_t b = 0; b < row16; b++) {
            __mmask16 m = 0;
            if (b < blocks) {
                __m512 dot = _mm512_add_ps(_mm512_mul_ps(_mm512_load_ps(r[0] + 16 * b), d0),
                                           _mm512_mul_ps(_mm512_load_ps(r[1] + 16 * b), d1));
                dot = _mm512_add_ps(dot, _mm512_mul_ps(_mm512_load_ps(r[2] + 16 * b), d2));
                dot = _mm512_add_ps(dot, _mm512_mul_ps(_mm512_load_ps(r[3] + 16 * b), d3));
                m = _mm512_cmp_ps_mask(dot, _mm512_setzero_ps(), _CMP_LT_OQ);
            }
            rows[d * row16 + b] = (uint16_t)m;
        }
    }
    uint32_t any = 0;
    for (uint32_t i = 0; i < (J << log_w); i++) any |= t->bits[i];
    t->none = any == 0;
}

/* Lane i = t[word_i] for a table of 32 or 128 words (word_i < words): two-source permutes
 * over 32 words each, merged by bits 5 and 6 of the index. 4 permutes and 3 blends against
 * one gather, which costs several times more here (about 10 ns per 16 lanes on the
 * development VM, where gathers are microcoded). */
INLINE __m512i table_lookup(const uint32_t *t, uint32_t words, __m512i word)
{
    const __m512i *q = (const __m512i *)(const void *)t;
    __m512i r = _mm512_permutex2var_epi32(_mm512_load_si512(q), word, _mm512_load_si512(q + 1));
    if (words > 32) {
        __m512i r1 = _mm512_permutex2var_epi32(_mm512_load_si512(q + 2), word, _mm512_load_si512(q + 3));
        __m512i r2 = _mm512_permutex2var_epi32(_mm512_load_si512(q + 4), word, _mm512_load_si512(q + 5));
        __m512i r3 = _mm512_permutex2var_epi32(_mm512_load_si512(q + 6), word, _mm512_load_si512(q + 7));
        __mmask16 b5 = _mm512_test_epi32_mask(word, _mm512_set1_epi32(32));
        r = _mm512_mask_blend_epi32(b5, r, r1);
        r2 = _mm512_mask_blend_epi32(b5, r2, r3);
        r = _mm512_mask_blend_epi32(_mm512_test_epi32_mask(word, _mm512_set1_epi32(64)), r, r2);
    }
    return r;
}

/* Z[i] = (blend of vertex lo[i] | blend of vertex lo[i] + 4), lo = 0 1 2 3 8 9 10 11: to
 * o[c] = component c of the 16 vertices, lane = vertex (8x8 transposes of the 256-bit
 * halves, the last step also putting the halves in vertex order: 24 shuffles). */
INLINE void transpose_dq(const __m512 Z[8], __m512 o[8])
{
    __m512 t[8], s[8];
#pragma GCC unroll 4
    for (int g = 0; g < 8; g += 4) {
        t[g + 0] = _mm512_unpacklo_ps(Z[g + 0], Z[g + 1]);
        t[g + 1] = _mm512_unpackhi_ps(Z[g + 0], Z[g + 1]);
        t[g + 2] = _mm512_unpacklo_ps(Z[g + 2], Z[g + 3]);
        t[g + 3] = _mm512_unpackhi_ps(Z[g + 2], Z[g + 3]);
        s[g + 0] = _mm512_shuffle_ps(t[g + 0], t[g + 2], _MM_SHUFFLE(1, 0, 1, 0));
        s[g + 1] = _mm512_shuffle_ps(t[g + 0], t[g + 2], _MM_SHUFFLE(3, 2, 3, 2));
        s[g + 2] = _mm512_shuffle_ps(t[g + 1], t[g + 3], _MM_SHUFFLE(1, 0, 1, 0));
        s[g + 3] = _mm512_shuffle_ps(t[g + 1], t[g + 3], _MM_SHUFFLE(3, 2, 3, 2));
    }
    /* s[m] block 2h + b: component 4b + m of vertices 0-3 (h = 0) or 4-7 (h = 1); s[4 + m]
     * the same for vertices 8-11 and 12-15. */
#pragma GCC unroll 4
    for (int m = 0; m < 4; m++) {
        o[m] = _mm512_shuffle_f32x4(s[m], s[4 + m], _MM_SHUFFLE(2, 0, 2, 0));
        o[4 + m] = _mm512_shuffle_f32x4(s[m], s[4 + m], _MM_SHUFFLE(3, 1, 3, 1));
    }
}

#endif

/* What the blend of one block needs besides the job: scratch, and at W = 16 the sign table
 * and two permute index vectors (set once per call). */
typedef struct dqs_ctx {
    _Alignas(VALIGN) float sws[W * MAREY_SKIN_MAX_INFLUENCES]; /* signed weights, SoA: [k · W + i] */
    /* blocks that share their joints: the last tuple seen and its flips, flips[k] bit d =
     * whether slot k's weight flips when slot d is dominant */
    bool tuple_valid, tuple_flips; /* tuple_flips: some flips[k] is not 0 */
    uint16_t tuple[8];
    uint32_t flips[8];
    const sign_table *signs;
#if W == 16
    _Alignas(64) uint32_t otmp[16 * MAREY_SKIN_MAX_INFLUENCES];
    __m512i lane_c, pair_idx;
#endif
} dqs_ctx;

/* flips[k] bit d: whether influence k's weight changes sign when influence d dominates,
 * for a block whose vertices share the joints jj (C = 2, 4, 8), decided exactly as the
 * per-vertex path decides it: from the sign table at W = 16, by the same FMA dot product
 * at W = 8. Kept for the next block with the same joints (ordered meshes repeat them).
 * NULL when no weight flips whichever influence dominates (the joints' quaternions in one
 * hemisphere, as marey_skin_dualquats_from_matrices puts neighbours): then the dominant
 * influence need not be found at all. */
INLINE const uint32_t *uniform_flips(const marey_skin_job *job, const uint16_t *jj, const uint32_t C, dqs_ctx *cx)
{
    if (cx->tuple_valid && !memcmp(cx->tuple, jj, C * sizeof *jj)) return cx->tuple_flips ? cx->flips : NULL;
    memcpy(cx->tuple, jj, C * sizeof *jj);
    cx->tuple_valid = true;
    cx->tuple_flips = false;
    for (uint32_t k = 0; k < C; k++) {
        uint32_t m = 0;
        for (uint32_t d = 0; d < C; d++) {
#if W == 16
            const sign_table *t = cx->signs;
            m |= ((t->bits[((uint32_t)jj[d] << t->log_w) + (jj[k] >> 5)] >> (jj[k] & 31)) & 1u) << d;
#else
            const float *a = &job->dualquats[jj[k]].real.x, *b = &job->dualquats[jj[d]].real.x;
            __m128 dot = _mm_fmadd_ss(_mm_set_ss(a[0]), _mm_set_ss(b[0]),
                         _mm_fmadd_ss(_mm_set_ss(a[1]), _mm_set_ss(b[1]),
                         _mm_fmadd_ss(_mm_set_ss(a[2]), _mm_set_ss(b[2]),
                                      _mm_mul_ss(_mm_set_ss(a[3]), _mm_set_ss(b[3])))));
            m |= (uint32_t)_mm_comilt_ss(dot, _mm_setzero_ps()) << d; /* d < 0, as the per-vertex path */
#endif
        }
        cx->flips[k] = m;
        cx->tuple_flips |= m != 0;
    }
#if W == 16
    (void)job;
#endif
    return cx->tuple_flips ? cx->flips : NULL;
}

/* dqs_blend for a block whose vertices share their C joints (C = 1, 2, 4, 8): the signed
 * weights in SoA, each entry of the blend a sum of weights times an entry broadcast. */
INLINE void dqs_blend_uniform(const marey_skin_job *job, const uint16_t *jj, const uint32_t C, const float *w,
                              dqs_ctx *cx, const bool none, vf br[4], vf bd[4])
{
    vf wk[8];
    UNROLL(8)
    for (int k = 0; k < 8; k++) wk[k] = v_zero(); /* defined for -O3's sake; C of them are set */
    block_weights_soa(w, C, wk);
    const uint32_t *fl = C > 1 && !none ? uniform_flips(job, jj, C, cx) : NULL;
    if (fl) {
        const vi slot = dominant_slot(wk, C);
#if W == 16
        UNROLL(8)
        for (uint32_t k = 0; k < C; k++) {
            __mmask16 flip = _mm512_test_epi32_mask(_mm512_srlv_epi32(_mm512_set1_epi32((int)fl[k]), slot),
                                                    _mm512_set1_epi32(1));
            wk[k] = _mm512_mask_xor_ps(wk[k], flip, wk[k], _mm512_set1_ps(-0.0f));
        }
#else
        const __m256i one = _mm256_set1_epi32(1);
        UNROLL(8)
        for (uint32_t k = 0; k < C; k++) {
            __m256i bit = _mm256_and_si256(_mm256_srlv_epi32(_mm256_set1_epi32((int)fl[k]), slot), one);
            __m256 flip = _mm256_and_ps(_mm256_castsi256_ps(_mm256_cmpeq_epi32(bit, one)), _mm256_set1_ps(-0.0f));
            wk[k] = _mm256_xor_ps(wk[k], flip);
        }
#endif
    }
    const float *q = &job->dualquats[jj[0]].real.x;
    UNROLL(4)
    for (int e = 0; e < 4; e++) {
        br[e] = v_mul(wk[0], v_set1(q[e]));
        bd[e] = v_mul(wk[0], v_set1(q[4 + e]));
    }
    UNROLL(8)
    for (uint32_t k = 1; k < C; k++) {
        q = &job->dualquats[jj[k]].real.x;
        UNROLL(4)
        for (int e = 0; e < 4; e++) {
            br[e] = v_fmadd(wk[k], v_set1(q[e]), br[e]);
            bd[e] = v_fmadd(wk[k], v_set1(q[4 + e]), bd[e]);
        }
    }
}

/* The blended dual quaternions b = Σ s_k w_k q_k of vertices [v, v + W) in SoA, summed as
 * the reference sums them (a product, then FMAs in influence order): br the real part
 * (x y z w), bd the dual part. */
INLINE void dqs_blend(const marey_skin_job *job, uint32_t v, const uint32_t C, const float *w, dqs_ctx *cx,
                      const bool none, vf br[4], vf bd[4])
{
    const float *Q = &job->dualquats[0].real.x;
    const uint16_t *jj = job->joints + (size_t)v * C;
#if W == 16
    uint32_t *otmp = cx->otmp;
    float *sws = cx->sws;
    const sign_table *signs = cx->signs;
    /* palette offsets (joint · 8 floats), AoS */
#pragma GCC unroll 8
    for (uint32_t i = 0; i < 16 * C; i += 16) {
        __m256i j = _mm256_loadu_si256((const __m256i *)(const void *)(jj + i));
        _mm512_store_si512((void *)(otmp + i), _mm512_slli_epi32(_mm512_cvtepu16_epi32(j), 3));
    }
    /* sw[k · 16 + i]: signed weight of influence k of vertex i (SoA; for C = 1 the same
     * as the AoS weights). */
    const float *sw = w;
    if (C > 1) {
        /* Each influence's weights (and, when weights may flip, joints) to SoA, index
         * i · C + k. Without flips the weights are stored as they are; else the dominant
         * influence is found 16 vertices at once, a running maximum kept with a strict
         * compare so that the first of equal weights wins, as in mareyi_skin_dominant,
         * and per influence the table bit (dominant, joint) flips the weight's sign. */
        __m512i jk[MAREY_SKIN_MAX_INFLUENCES];
        __m512 wk[MAREY_SKIN_MAX_INFLUENCES];
#pragma GCC unroll 8
        for (uint32_t k = 0; k < C; k++) {
            if (C == 2 || C == 4 || C == 8) {
                wk[k] = soa_column(w, C, k, cx->pair_idx);
                if (!none)
                    jk[k] = _mm512_srli_epi32(_mm512_castps_si512(soa_column((const float *)(const void *)otmp, C, k, cx->pair_idx)), 3);
            } else {
                __m512i ik = _mm512_add_epi32(cx->lane_c, _mm512_set1_epi32((int)k));
                wk[k] = _mm512_i32gather_ps(ik, (const void *)w, 4);
                if (!none) jk[k] = _mm512_srli_epi32(_mm512_i32gather_epi32(ik, (const void *)otmp, 4), 3);
            }
        }
        sw = sws;
        if (none) {
#pragma GCC unroll 8
            for (uint32_t k = 0; k < C; k++) _mm512_store_ps(sws + 16 * k, wk[k]);
        } else {
            __m512 best = wk[0];
            __m512i jd = jk[0];
#pragma GCC unroll 8
            for (uint32_t k = 1; k < C; k++) {
                __mmask16 gt = _mm512_cmp_ps_mask(wk[k], best, _CMP_GT_OQ);
                best = _mm512_mask_mov_ps(best, gt, wk[k]);
                jd = _mm512_mask_mov_epi32(jd, gt, jk[k]);
            }
            const __m512i row = _mm512_slli_epi32(jd, (unsigned)signs->log_w);
            const __m512i low5 = _mm512_set1_epi32(31), one = _mm512_set1_epi32(1);
#pragma GCC unroll 8
            for (uint32_t k = 0; k < C; k++) {
                __m512i word = _mm512_add_epi32(row, _mm512_srli_epi32(jk[k], 5));
                __m512i bits = signs->words ? table_lookup(signs->bits, signs->words, word)
                                            : _mm512_i32gather_epi32(word, (const void *)signs->bits, 4);
                __mmask16 flip = _mm512_test_epi32_mask(bits, _mm512_sllv_epi32(one, _mm512_and_si512(jk[k], low5)));
                _mm512_store_ps(sws + 16 * k, _mm512_mask_xor_ps(wk[k], flip, wk[k], _mm512_set1_ps(-0.0f)));
            }
        }
    }
    /* Per vertex in AoS; vertex pairs (i, i + 4) share a register. */
    __m512 Z[8];
#pragma GCC unroll 8
    for (uint32_t g = 0; g < 8; g++) {
        const uint32_t a = (g & 3) + (g & 4) * 2, b = a + 4; /* 0 1 2 3 8 9 10 11, +4 */
        __m256 qa = _mm256_mul_ps(_mm256_set1_ps(sw[a]), _mm256_loadu_ps(Q + otmp[a * C]));
        __m256 qb = _mm256_mul_ps(_mm256_set1_ps(sw[b]), _mm256_loadu_ps(Q + otmp[b * C]));
#pragma GCC unroll 8
        for (uint32_t k = 1; k < C; k++) {
            qa = _mm256_fmadd_ps(_mm256_set1_ps(sw[16 * k + a]), _mm256_loadu_ps(Q + otmp[a * C + k]), qa);
            qb = _mm256_fmadd_ps(_mm256_set1_ps(sw[16 * k + b]), _mm256_loadu_ps(Q + otmp[b * C + k]), qb);
        }
        Z[g] = _mm512_insertf32x8(_mm512_castps256_ps512(qa), qb, 1);
    }
    __m512 o[8]; /* real xyzw, dual xyzw */
    transpose_dq(Z, o);
    for (int e = 0; e < 4; e++) {
        br[e] = o[e];
        bd[e] = o[4 + e];
    }
#else
    float *sws = cx->sws;
    if (C == 1) {
        /* One influence: no blending, no sign, q is unit already. */
        const float *q[8];
        for (int i = 0; i < 8; i++) q[i] = Q + 8 * (size_t)jj[i];
        transpose4x8(pair128(q[0], q[4]), pair128(q[1], q[5]), pair128(q[2], q[6]),
                     pair128(q[3], q[7]), br);
        transpose4x8(pair128(q[0] + 4, q[4] + 4), pair128(q[1] + 4, q[5] + 4),
                     pair128(q[2] + 4, q[6] + 4), pair128(q[3] + 4, q[7] + 4), bd);
        __m256 wv = _mm256_setr_ps(w[0], w[1], w[2], w[3], w[4], w[5], w[6], w[7]);
        for (int e = 0; e < 4; e++) {
            br[e] = _mm256_mul_ps(wv, br[e]);
            bd[e] = _mm256_mul_ps(wv, bd[e]);
        }
        return;
    }
    /* The weights by influence in SoA and the dominant influence per lane: for C = 2, 4, 8
     * by shuffles and strict compares (the first of equal weights wins, as in
     * mareyi_skin_dominant); a scalar search through memory for other counts. The scalar
     * search's data-dependent branches and the lane-by-lane stores read back as vectors
     * cost more than the whole blend on random weights. */
    if (none) {
        /* No weight flips: each vertex's 8 floats blended in AoS (one load and FMA per
         * influence, the weight broadcast from memory), then one 8x8 transpose. The
         * same products in the same order as below. */
        __m256 Z[8];
        UNROLL(8)
        for (uint32_t i = 0; i < 8; i++) {
            __m256 a = _mm256_mul_ps(_mm256_broadcast_ss(&w[i * C]), _mm256_loadu_ps(Q + 8 * (size_t)jj[i * C]));
            UNROLL(8)
            for (uint32_t k = 1; k < C; k++)
                a = _mm256_fmadd_ps(_mm256_broadcast_ss(&w[i * C + k]), _mm256_loadu_ps(Q + 8 * (size_t)jj[i * C + k]), a);
            Z[i] = a;
        }
        __m256 o[8];
        transpose8x8(Z, o);
        for (int e = 0; e < 4; e++) {
            br[e] = o[e];
            bd[e] = o[4 + e];
        }
        return;
    }
    _Alignas(32) float wsoa[MAREY_SKIN_MAX_INFLUENCES][8];
    __m256i domv;
    if (C == 2 || C == 4 || C == 8) {
        __m256 wk[8];
        UNROLL(8)
        for (int k = 0; k < 8; k++) wk[k] = v_zero(); /* defined for -O3's sake; C of them are set */
        block_weights_soa(w, C, wk);
        domv = dominant_slot(wk, C);
        UNROLL(8)
        for (uint32_t k = 0; k < C; k++) _mm256_store_ps(wsoa[k], wk[k]);
    } else {
        _Alignas(32) int32_t dom[8];
        for (uint32_t i = 0; i < 8; i++) {
            dom[i] = (int32_t)mareyi_skin_dominant(w + i * C, C);
            for (uint32_t k = 0; k < C; k++) wsoa[k][i] = w[i * C + k];
        }
        domv = _mm256_load_si256((const __m256i *)dom);
    }
    /* SoA real parts of every influence, and the dominant's per lane. */
    __m256 R[MAREY_SKIN_MAX_INFLUENCES][4], D[4];
    for (int e = 0; e < 4; e++) D[e] = _mm256_setzero_ps();
    for (uint32_t k = 0; k < C; k++) {
        const float *q[8];
        for (uint32_t i = 0; i < 8; i++) q[i] = Q + 8 * (size_t)jj[i * C + k];
        transpose4x8(pair128(q[0], q[4]), pair128(q[1], q[5]), pair128(q[2], q[6]),
                     pair128(q[3], q[7]), R[k]);
        __m256 sel = _mm256_castsi256_ps(_mm256_cmpeq_epi32(domv, _mm256_set1_epi32((int)k)));
        for (int e = 0; e < 4; e++) D[e] = k == 0 ? R[0][e] : _mm256_blendv_ps(D[e], R[k][e], sel);
    }
    for (uint32_t k = 0; k < C; k++) {
        __m256 d = _mm256_fmadd_ps(R[k][0], D[0], _mm256_fmadd_ps(R[k][1], D[1],
                   _mm256_fmadd_ps(R[k][2], D[2], _mm256_mul_ps(R[k][3], D[3]))));
        /* the scalar reference flips when d < 0; -0.0 and NaN do not flip */
        __m256 flip = _mm256_and_ps(_mm256_cmp_ps(d, _mm256_setzero_ps(), _CMP_LT_OQ),
                                    _mm256_set1_ps(-0.0f));
        __m256 wk = _mm256_load_ps(wsoa[k]);
        __m256 sw = _mm256_xor_ps(wk, flip);
        _mm256_store_ps(sws + 8 * k, sw);
        for (int e = 0; e < 4; e++)
            br[e] = k == 0 ? _mm256_mul_ps(sw, R[0][e]) : _mm256_fmadd_ps(sw, R[k][e], br[e]);
    }
    /* Dual parts: AoS blend per vertex, one transpose. */
    __m128 dv[8];
    for (uint32_t i = 0; i < 8; i++) {
        __m128 acc = _mm_mul_ps(_mm_broadcast_ss(&sws[i]), _mm_loadu_ps(Q + 8 * (size_t)jj[i * C] + 4));
        for (uint32_t k = 1; k < C; k++)
            acc = _mm_fmadd_ps(_mm_broadcast_ss(&sws[8 * k + i]),
                               _mm_loadu_ps(Q + 8 * (size_t)jj[i * C + k] + 4), acc);
        dv[i] = acc;
    }
    transpose4x8(_mm256_set_m128(dv[4], dv[0]), _mm256_set_m128(dv[5], dv[1]),
                 _mm256_set_m128(dv[6], dv[2]), _mm256_set_m128(dv[7], dv[3]), bd);
#endif
}

/* Whole blocks of W vertices from begin; end − begin must be a multiple of W. `signs`:
 * the palette's sign table at W = 16 and C > 1, else unused. */
INLINE void dqs_blocks(const marey_skin_job *job, uint32_t begin, uint32_t end, const uint32_t C,
                       const struct sign_table *signs, const bool none)
{
    const size_t ips = mareyi_skin_stride(job->in_position_stride, 12);
    const size_t ins = mareyi_skin_stride(job->in_normal_stride, 12);
    const size_t its = mareyi_skin_stride(job->in_tangent_stride, 16);
    const size_t ops = mareyi_skin_stride(job->out_position_stride, 12);
    const size_t ons = mareyi_skin_stride(job->out_normal_stride, 12);
    const size_t ots = mareyi_skin_stride(job->out_tangent_stride, 16);
    const bool do_n = job->in_normals && job->out_normals;
    const bool do_t = job->in_tangents && job->out_tangents;
    _Alignas(VALIGN) float wtmp[W * MAREY_SKIN_MAX_INFLUENCES];
    const bool uniform_ok = broadcast_counts(C);
    dqs_ctx cx;
    cx.tuple_valid = false;
    cx.signs = signs;
#if W == 16
    cx.lane_c = _mm512_mullo_epi32(_mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                                   _mm512_set1_epi32((int)C));
    /* C · (i mod 32/C): for soa_column (C = 2, 4, 8) */
    cx.pair_idx = soa_pair_index(C);
#endif
    for (uint32_t v = begin; v + W <= end; v += W) {
        const float *w = block_weights(job, v, C, wtmp);
        /* Zeroed so that -O3 sees them defined on every path (every lane is written). */
        vf br[4], bd[4];
        for (int e = 0; e < 4; e++) br[e] = bd[e] = v_zero();
        const uint16_t *jj = job->joints + (size_t)v * C;
        if (uniform_ok && block_uniform(jj, C)) dqs_blend_uniform(job, jj, C, w, &cx, none, br, bd);
        else dqs_blend(job, v, C, w, &cx, none, br, bd);
        /* c = b / ‖b₀‖ (Kavan et al. 2008, Alg. 1), applied without normalising b: the
         * rotation's offset and the translation are both quadratic in b, so with
         * s = 2 / ‖b₀‖² (an approximate reciprocal and one Newton step, ~2 ulps)
         *   p' = p + s (b₀ × (b₀ × p + w₀ p) + w₀ b_ε − w_ε b₀ + b₀ × b_ε)
         *   n' ∝ n + s b₀ × (b₀ × n + w₀ n)
         * which spares the seven products by 1/‖b₀‖ and lets the offsets start before
         * the reciprocal is known. A zero real part (‖b₀‖² ≤ 1e-30) gives s = 0: the
         * identity, as in the reference. */
        vf n0 = v_fmadd(br[0], br[0], v_fmadd(br[1], br[1], v_fmadd(br[2], br[2], v_mul(br[3], br[3]))));
        vf rc = v_rcp(n0);
        vf sc = v_mul(v_add(rc, rc), v_fnmadd(n0, rc, v_set1(2.0f)));
        sc = v_select(v_gt(n0, v_set1(1e-30f)), sc, v_zero());
        const vf rx = br[0], ry = br[1], rz = br[2], w0 = br[3];
        const vf ex = bd[0], ey = bd[1], ez = bd[2], we = bd[3];
        /* translation w₀ b_ε − w_ε b₀ + b₀ × b_ε (times s below) */
        vf trx = v_fmadd(w0, ex, v_fnmadd(we, rx, v_fmsub(ry, ez, v_mul(rz, ey))));
        vf try_ = v_fmadd(w0, ey, v_fnmadd(we, ry, v_fmsub(rz, ex, v_mul(rx, ez))));
        vf trz = v_fmadd(w0, ez, v_fnmadd(we, rz, v_fmsub(rx, ey, v_mul(ry, ex))));
        vf px, py, pz, qx, qy, qz;
        load3(job->in_positions, ips, v, &px, &py, &pz);
        rot_offset_half(rx, ry, rz, w0, px, py, pz, &qx, &qy, &qz);
        vf nx = v_zero(), ny = nx, nz = nx, tx = nx, ty = nx, tz = nx;
        _Alignas(VALIGN) float tw[W];
        if (do_n) load3(job->in_normals, ins, v, &nx, &ny, &nz);
        if (do_t) load_tangents(job->in_tangents, its, v, &tx, &ty, &tz, tw);
        store3(job->out_positions, ops, v, v_fmadd(sc, v_add(qx, trx), px), v_fmadd(sc, v_add(qy, try_), py),
               v_fmadd(sc, v_add(qz, trz), pz));
        if (do_n) {
            rot_offset_half(rx, ry, rz, w0, nx, ny, nz, &qx, &qy, &qz);
            nx = v_fmadd(sc, qx, nx);
            ny = v_fmadd(sc, qy, ny);
            nz = v_fmadd(sc, qz, nz);
            normalize_v(&nx, &ny, &nz, v_zero());
            store3(job->out_normals, ons, v, nx, ny, nz);
        }
        if (do_t) {
            rot_offset_half(rx, ry, rz, w0, tx, ty, tz, &qx, &qy, &qz);
            tx = v_fmadd(sc, qx, tx);
            ty = v_fmadd(sc, qy, ty);
            tz = v_fmadd(sc, qz, tz);
            normalize_v(&tx, &ty, &tz, v_zero());
            store_tangents(job->out_tangents, ots, v, tx, ty, tz, tw);
        }
    }
}

/* dqs_blocks with `none` a constant in each of its two copies: a palette without flips
 * compiles to a loop without the sign logic (and the other loop is not burdened by the
 * palette-wide shortcut). */
INLINE void dqs_range(const marey_skin_job *job, uint32_t begin, uint32_t end, const uint32_t C,
                      const struct sign_table *signs)
{
    if (signs->none) dqs_blocks(job, begin, end, C, signs, true);
    else dqs_blocks(job, begin, end, C, signs, false);
}

INLINE void dqs_body(const marey_skin_job *job, uint32_t begin, uint32_t end, const uint32_t C)
{
    uint32_t full = begin + (end - begin) / W * W;
#if W == 16
    sign_table signs;
    if (C > 1) sign_table_build(job, &signs);
    else { /* one influence: its own sign, never flipped */
        signs.log_w = signs.words = 0;
        signs.none = true;
    }
    dqs_range(job, begin, full, C, &signs);
    if (full < end) {
        tail_block t;
        tail_setup(&t, job, full, end);
        dqs_range(&t.job, 0, 16, C, &signs);
        tail_finish(&t, job, full, end);
    }
#else
    sign_table signs = {C > 1 ? palette_one_hemisphere(job) : true};
    dqs_range(job, begin, full, C, &signs);
    if (full < end) mareyi_skin_dqs_scalar(job, full, end);
#endif
}

static void dqs_1(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 1); }
static void dqs_2(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 2); }
static void dqs_4(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 4); }
static void dqs_8(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 8); }
static void dqs_n(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, j->influence_count); }

void SKIN_KERNEL(mareyi_skin_dqs)(const marey_skin_job *job, uint32_t begin, uint32_t end)
{
    if (job->stretch) {
        mareyi_skin_dqs_scalar(job, begin, end);
        return;
    }
#if W == 16
    if (job->joint_count > SIGN_TABLE_JOINTS) {
        mareyi_skin_dqs_avx2(job, begin, end);
        return;
    }
#endif
    switch (job->influence_count) {
    case 1: dqs_1(job, begin, end); break;
    case 2: dqs_2(job, begin, end); break;
    case 4: dqs_4(job, begin, end); break;
    case 8: dqs_8(job, begin, end); break;
    default: dqs_n(job, begin, end); break;
    }
}
