/* Inline AVX2 helpers shared by deform_avx2.c and ffd_avx2.c (include only from files
 * compiled with -mavx2 -mfma). */
#ifndef MAREYI_DEFORM_AVX2_INL_H
#define MAREYI_DEFORM_AVX2_INL_H

#include <immintrin.h>
#include <stddef.h>

typedef struct v3 {
    __m256 x, y, z;
} v3;

#define SET1 _mm256_set1_ps

/* sin and cos together: x = j π/2 + y with j = round(2x/π) and Cody–Waite's three-part
 * π/2 (exact products for |j| < 2^16), then minimax polynomials on [−π/4, π/4] (the
 * Cephes single-precision coefficients, ~1 ulp) and the quadrant swap/sign. */
static inline void sincos8(__m256 x, __m256 *s, __m256 *c)
{
    __m256 j = _mm256_round_ps(_mm256_mul_ps(x, SET1(0.63661977236758134f)),
                               _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    __m256 y = _mm256_fnmadd_ps(j, SET1(1.5703125f), x);
    y = _mm256_fnmadd_ps(j, SET1(4.837512969970703125e-4f), y);
    y = _mm256_fnmadd_ps(j, SET1(7.54978995489188216e-8f), y);
    __m256i q = _mm256_cvtps_epi32(j);
    __m256 z = _mm256_mul_ps(y, y);
    __m256 ps = _mm256_fmadd_ps(z, SET1(-1.9515295891e-4f), SET1(8.3321608736e-3f));
    ps = _mm256_fmadd_ps(ps, z, SET1(-1.6666654611e-1f));
    ps = _mm256_fmadd_ps(_mm256_mul_ps(ps, z), y, y);
    __m256 pc = _mm256_fmadd_ps(z, SET1(2.443315711809948e-5f), SET1(-1.388731625493765e-3f));
    pc = _mm256_fmadd_ps(pc, z, SET1(4.166664568298827e-2f));
    pc = _mm256_mul_ps(_mm256_mul_ps(pc, z), z);
    pc = _mm256_add_ps(_mm256_fnmadd_ps(SET1(0.5f), z, SET1(1.0f)), pc);
    __m256 swap = _mm256_castsi256_ps(_mm256_cmpeq_epi32(_mm256_and_si256(q, _mm256_set1_epi32(1)),
                                                         _mm256_set1_epi32(1)));
    __m256 sv = _mm256_blendv_ps(ps, pc, swap);
    __m256 cv = _mm256_blendv_ps(pc, ps, swap);
    __m256 ssign = _mm256_castsi256_ps(_mm256_slli_epi32(_mm256_and_si256(q, _mm256_set1_epi32(2)), 30));
    __m256 csign = _mm256_castsi256_ps(
        _mm256_slli_epi32(_mm256_and_si256(_mm256_add_epi32(q, _mm256_set1_epi32(1)), _mm256_set1_epi32(2)), 30));
    *s = _mm256_xor_ps(sv, ssign);
    *c = _mm256_xor_ps(cv, csign);
}

/* exp(x) for x <= 0: x = n ln2 + r, |r| <= ln2/2, the Taylor polynomial of degree 6
 * (truncation below 1.3e-7 relative) times 2^n built in the exponent bits. Arguments are
 * clamped at −87.3 so 2^n stays a normal float. */
static inline __m256 exp8(__m256 x)
{
    x = _mm256_max_ps(x, SET1(-87.3f));
    x = _mm256_min_ps(x, SET1(0.0f));
    __m256 n = _mm256_round_ps(_mm256_mul_ps(x, SET1(1.44269504088896341f)),
                               _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
    __m256 r = _mm256_fnmadd_ps(n, SET1(0.693359375f), x);
    r = _mm256_fnmadd_ps(n, SET1(-2.12194440e-4f), r);
    __m256 p = _mm256_fmadd_ps(r, SET1(1.0f / 720.0f), SET1(1.0f / 120.0f));
    p = _mm256_fmadd_ps(p, r, SET1(1.0f / 24.0f));
    p = _mm256_fmadd_ps(p, r, SET1(1.0f / 6.0f));
    p = _mm256_fmadd_ps(p, r, SET1(0.5f));
    p = _mm256_fmadd_ps(p, r, SET1(1.0f));
    p = _mm256_fmadd_ps(p, r, SET1(1.0f));
    __m256i e = _mm256_slli_epi32(_mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23);
    return _mm256_mul_ps(p, _mm256_castsi256_ps(e));
}

static inline __m256 dot3(__m256 ax, __m256 ay, __m256 az, __m256 bx, __m256 by, __m256 bz)
{
    return _mm256_fmadd_ps(ax, bx, _mm256_fmadd_ps(ay, by, _mm256_mul_ps(az, bz)));
}

/* n ← sign(det J) cof(J) n / |…| for eight normals (J column-major, 9 registers). */
static inline v3 normal8(const __m256 *J, v3 n)
{
    const __m256 *a = J, *b = J + 3, *c = J + 6;
    __m256 bc0 = _mm256_fmsub_ps(b[1], c[2], _mm256_mul_ps(b[2], c[1]));
    __m256 bc1 = _mm256_fmsub_ps(b[2], c[0], _mm256_mul_ps(b[0], c[2]));
    __m256 bc2 = _mm256_fmsub_ps(b[0], c[1], _mm256_mul_ps(b[1], c[0]));
    __m256 ca0 = _mm256_fmsub_ps(c[1], a[2], _mm256_mul_ps(c[2], a[1]));
    __m256 ca1 = _mm256_fmsub_ps(c[2], a[0], _mm256_mul_ps(c[0], a[2]));
    __m256 ca2 = _mm256_fmsub_ps(c[0], a[1], _mm256_mul_ps(c[1], a[0]));
    __m256 ab0 = _mm256_fmsub_ps(a[1], b[2], _mm256_mul_ps(a[2], b[1]));
    __m256 ab1 = _mm256_fmsub_ps(a[2], b[0], _mm256_mul_ps(a[0], b[2]));
    __m256 ab2 = _mm256_fmsub_ps(a[0], b[1], _mm256_mul_ps(a[1], b[0]));
    __m256 det = dot3(a[0], a[1], a[2], bc0, bc1, bc2);
    v3 m;
    m.x = _mm256_fmadd_ps(bc0, n.x, _mm256_fmadd_ps(ca0, n.y, _mm256_mul_ps(ab0, n.z)));
    m.y = _mm256_fmadd_ps(bc1, n.x, _mm256_fmadd_ps(ca1, n.y, _mm256_mul_ps(ab1, n.z)));
    m.z = _mm256_fmadd_ps(bc2, n.x, _mm256_fmadd_ps(ca2, n.y, _mm256_mul_ps(ab2, n.z)));
    __m256 l2 = dot3(m.x, m.y, m.z, m.x, m.y, m.z);
    /* A true division and square root (not rsqrt's 12 bits) to match the reference. */
    __m256 inv = _mm256_div_ps(SET1(1.0f), _mm256_sqrt_ps(l2));
    inv = _mm256_and_ps(inv, _mm256_cmp_ps(l2, _mm256_setzero_ps(), _CMP_GT_OQ));
    inv = _mm256_xor_ps(inv, _mm256_and_ps(det, SET1(-0.0f)));
    m.x = _mm256_mul_ps(m.x, inv);
    m.y = _mm256_mul_ps(m.y, inv);
    m.z = _mm256_mul_ps(m.z, inv);
    return m;
}

static inline v3 gather3(const float *base, __m256i idx)
{
    v3 r;
    r.x = _mm256_i32gather_ps(base, idx, 4);
    r.y = _mm256_i32gather_ps(base + 1, idx, 4);
    r.z = _mm256_i32gather_ps(base + 2, idx, 4);
    return r;
}

static inline void scatter3(float *base, size_t stride_f, v3 v, int n)
{
    float x[8], y[8], z[8];
    _mm256_storeu_ps(x, v.x);
    _mm256_storeu_ps(y, v.y);
    _mm256_storeu_ps(z, v.z);
    for (int i = 0; i < n; i++) {
        float *p = base + (size_t)i * stride_f;
        p[0] = x[i];
        p[1] = y[i];
        p[2] = z[i];
    }
}

#endif
