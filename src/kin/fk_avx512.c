/* AVX-512 local-to-model kernel. fk.c holds the scalar reference it must match to a few
 * float ulps of the matrix entries (the same products, contracted into FMAs and summed in
 * another order; checked in tests/kin/test_fk.c).
 *
 * Why it is faster than the AVX2 kernel (fk_avx2.c): that one computes a model matrix
 * with 4-wide FMAs whose 12 local-matrix entries are broadcast from memory, 16 loads a
 * joint with the parent's 4 columns, which makes it load-bound. Here the whole 4x4 model
 * matrix is one 16-lane register, lane 4c + r holding row r of column c:
 *
 *     M = P0 ⊙ A + P1 ⊙ B + P2 ⊙ C + P3 ⊙ E
 *
 * with Pk the parent's column k repeated in the four quarters (one broadcast load each),
 * A = (L0 L0 L0 L0, L3 x4, L6 x4, L9 x4), B the same with L1 L4 L7 L10, C with L2 L5 L8
 * L11 (L in mareyi_fk_trs_affine's order) and E selecting the last quarter (the local
 * matrix's implied last row 0 0 0 1). A, B and C are built in registers from the 8-lane
 * structure-of-arrays local matrices with one two-source permutation each, so a joint costs
 * 4 loads, 3 permutations, 3 FMAs and one 64-byte store (four 16-byte stores when the
 * output is not 64-byte aligned, so that no store splits a cache line). */
#include "fk_internal.h"

#include <immintrin.h>
#include <stdint.h>

static inline __m256 load_pair(const float *a, const float *b)
{
    return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(a)), _mm_loadu_ps(b), 1);
}

static inline void transpose4(__m256 r0, __m256 r1, __m256 r2, __m256 r3, __m256 out[4])
{
    __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
    __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
    out[0] = _mm256_shuffle_ps(t0, t2, 0x44);
    out[1] = _mm256_shuffle_ps(t0, t2, 0xEE);
    out[2] = _mm256_shuffle_ps(t1, t3, 0x44);
    out[3] = _mm256_shuffle_ps(t1, t3, 0xEE);
}

/* The 12 local-matrix entries of 8 transforms, lane j = joint j, as fk_avx2.c's
 * affine8_from_trs computes them (the same transposition and operations), in registers.
 * `more`: another transform follows x[7], so 16 bytes may be read from x[7]'s sy. (An
 * 8x8 transposition of 32-byte rows, fewer instructions on paper, measured 1.5x slower
 * in marey-bench fk; at a 40-byte stride about half of those loads split a cache line.) */
static inline void soa8(const marey_transform *x, bool more, __m256 m[12])
{
    const float *f = &x->translation.x;
    __m256 a[4], c[4];
    transpose4(load_pair(f, f + 40), load_pair(f + 10, f + 50), load_pair(f + 20, f + 60),
               load_pair(f + 30, f + 70), a);
    transpose4(load_pair(f + 4, f + 44), load_pair(f + 14, f + 54), load_pair(f + 24, f + 64),
               load_pair(f + 34, f + 74), c);
    __m256 last;
    if (more) {
        last = load_pair(f + 38, f + 78);
    } else {
        __m128 lo = _mm_castpd_ps(_mm_load_sd((const double *)(f + 38)));
        __m128 hi = _mm_castpd_ps(_mm_load_sd((const double *)(f + 78)));
        last = _mm256_insertf128_ps(_mm256_castps128_ps256(lo), hi, 1);
    }
    __m256 s0 = _mm256_unpacklo_ps(load_pair(f + 8, f + 48), load_pair(f + 18, f + 58));
    __m256 s1 = _mm256_unpacklo_ps(load_pair(f + 28, f + 68), last);
    __m256 sy = _mm256_shuffle_ps(s0, s1, 0x44), sz = _mm256_shuffle_ps(s0, s1, 0xEE);
    __m256 tx = a[0], ty = a[1], tz = a[2];
    __m256 qx = a[3], qy = c[0], qz = c[1], qw = c[2], sx = c[3];
    __m256 x2 = _mm256_add_ps(qx, qx), y2 = _mm256_add_ps(qy, qy), z2 = _mm256_add_ps(qz, qz);
    __m256 xx = _mm256_mul_ps(qx, x2), yy = _mm256_mul_ps(qy, y2), zz = _mm256_mul_ps(qz, z2);
    __m256 xy = _mm256_mul_ps(qx, y2), xz = _mm256_mul_ps(qx, z2), yz = _mm256_mul_ps(qy, z2);
    __m256 wx = _mm256_mul_ps(qw, x2), wy = _mm256_mul_ps(qw, y2), wz = _mm256_mul_ps(qw, z2);
    const __m256 one = _mm256_set1_ps(1.0f);
    m[0] = _mm256_mul_ps(_mm256_sub_ps(one, _mm256_add_ps(yy, zz)), sx);
    m[1] = _mm256_mul_ps(_mm256_add_ps(xy, wz), sx);
    m[2] = _mm256_mul_ps(_mm256_sub_ps(xz, wy), sx);
    m[3] = _mm256_mul_ps(_mm256_sub_ps(xy, wz), sy);
    m[4] = _mm256_mul_ps(_mm256_sub_ps(one, _mm256_add_ps(xx, zz)), sy);
    m[5] = _mm256_mul_ps(_mm256_add_ps(yz, wx), sy);
    m[6] = _mm256_mul_ps(_mm256_add_ps(xz, wy), sz);
    m[7] = _mm256_mul_ps(_mm256_sub_ps(yz, wx), sz);
    m[8] = _mm256_mul_ps(_mm256_sub_ps(one, _mm256_add_ps(xx, yy)), sz);
    m[9] = tx;
    m[10] = ty;
    m[11] = tz;
}

static inline __m512 pack2(__m256 lo, __m256 hi)
{
    return _mm512_castpd_ps(_mm512_insertf64x4(_mm512_castpd256_pd512(_mm256_castps_pd(lo)), _mm256_castps_pd(hi), 1));
}

void mareyi_fk_local_to_model_avx512(const int32_t *parents, const marey_transform *local,
                                     const marey_mat4 *root, uint32_t begin, uint32_t end,
                                     marey_mat4 *model)
{
    _Alignas(64) float rootm[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    if (root)
        for (int k = 0; k < 16; k++) rootm[k] = root->m[k];
    const bool aligned = ((uintptr_t)model & 63) == 0;
    /* The previous joint's matrix; prev = UINT32_MAX until one has been computed here. */
    __m512 last = _mm512_setzero_ps();
    uint32_t prev = UINT32_MAX;
    for (uint32_t base = begin; base < end; base += 8) {
        uint32_t n = end - base < 8 ? end - base : 8;
        __m256 m[12];
        if (n == 8) {
            soa8(&local[base], end - base > 8, m);
        } else {
            _Alignas(32) float l[12][8] = {{0}};
            for (uint32_t j = 0; j < n; j++) {
                float e[12];
                mareyi_fk_trs_affine(&local[base + j], e);
                for (int c = 0; c < 12; c++) l[c][j] = e[c];
            }
            for (int c = 0; c < 12; c++) m[c] = _mm256_load_ps(l[c]);
        }
        /* Two-source tables: entries (e, e+3) and (e+6, e+9), 8 joints each. */
        const __m512 y03 = pack2(m[0], m[3]), y69 = pack2(m[6], m[9]);
        const __m512 y14 = pack2(m[1], m[4]), y710 = pack2(m[7], m[10]);
        const __m512 y25 = pack2(m[2], m[5]), y811 = pack2(m[8], m[11]);
        /* Lane 4c + r picks table entry 8c + j: joint j's entry of column c. */
        __m512i idx = _mm512_setr_epi32(0, 0, 0, 0, 8, 8, 8, 8, 16, 16, 16, 16, 24, 24, 24, 24);
        const __m512i step = _mm512_set1_epi32(1);
        for (uint32_t j = 0; j < n; j++, idx = _mm512_add_epi32(idx, step)) {
            uint32_t i = base + j;
            int32_t p = parents[i];
            __m512 a = _mm512_permutex2var_ps(y03, idx, y69);
            __m512 b = _mm512_permutex2var_ps(y14, idx, y710);
            __m512 c = _mm512_permutex2var_ps(y25, idx, y811);
            __m512 p0, p1, p2, p3;
            if (p >= 0 && (uint32_t)p == prev) {
                /* A chain: the parent is still in a register (no store-to-load round trip
                 * on the critical path). */
                p0 = _mm512_shuffle_f32x4(last, last, 0x00);
                p1 = _mm512_shuffle_f32x4(last, last, 0x55);
                p2 = _mm512_shuffle_f32x4(last, last, 0xAA);
                p3 = _mm512_maskz_shuffle_f32x4(0xF000, last, last, 0xFF);
            } else {
                const float *pm = p >= 0 ? model[p].m : rootm;
                p0 = _mm512_broadcast_f32x4(_mm_loadu_ps(pm));
                p1 = _mm512_broadcast_f32x4(_mm_loadu_ps(pm + 4));
                p2 = _mm512_broadcast_f32x4(_mm_loadu_ps(pm + 8));
                p3 = _mm512_maskz_broadcast_f32x4(0xF000, _mm_loadu_ps(pm + 12));
            }
            last = _mm512_fmadd_ps(p0, a, _mm512_fmadd_ps(p1, b, _mm512_fmadd_ps(p2, c, p3)));
            float *o = model[i].m;
            if (aligned) {
                _mm512_store_ps(o, last);
            } else {
                _mm_storeu_ps(o, _mm512_castps512_ps128(last));
                _mm_storeu_ps(o + 4, _mm512_extractf32x4_ps(last, 1));
                _mm_storeu_ps(o + 8, _mm512_extractf32x4_ps(last, 2));
                _mm_storeu_ps(o + 12, _mm512_extractf32x4_ps(last, 3));
            }
            prev = i;
        }
    }
}
