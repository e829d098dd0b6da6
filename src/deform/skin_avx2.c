/* AVX2 + FMA skinning kernels, eight vertices per step. skin_ref.c is the reference they
 * must match (the same sums in the same order, contracted into FMAs; normalisation by
 * rsqrt plus one Newton step, ~2 ulps): tests/deform/test_skin.c holds them to it.
 *
 * LBS. Blending is done per vertex in AoS: the blended matrix A = Σ w_k M_k is two
 * registers (columns 0-1 and 2-3 of the marey_mat4), each influence costing two loads and
 * two FMAs with its weight broadcast straight from memory (a load, not a shuffle). The
 * eight blended matrices are then transposed to structure-of-arrays (two 8x8 transposes,
 * the unused last-row lanes skipped), and the point transform, the cofactor normal matrix,
 * its determinant's sign and the normalisation run vertically, 8 lanes wide. Packed xyz
 * streams (stride 12) are (de)interleaved with 5-6 shuffles per 8 vertices; other strides
 * go through a small aligned buffer.
 *
 * DQS. The antipodality fix needs, per vertex and influence, the sign of q_k.real ·
 * q_dominant.real. Doing that in AoS means horizontal sums; here instead each influence's
 * real parts for the 8 vertices are transposed to SoA (8 shuffles), the dominant's are
 * picked per lane with blends, the dots and the real-part blend are vertical FMAs, and
 * the signed weights are stored so that the dual parts can be blended per vertex in AoS
 * (one 4-wide FMA per influence, weight broadcast from memory) and transposed once.
 * Jobs with a stretch palette (two-phase skinning) use the scalar reference.
 *
 * Compiled with -mavx2 -mfma (file name); called only after a CPU check. */
#include "skin_internal.h"

#if defined(__x86_64__) || defined(__i386__)

#include <immintrin.h>

bool mareyi_skin_has_avx2(void)
{
    static int cached = -1;
    if (cached < 0) {
        __builtin_cpu_init();
        cached = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    }
    return cached != 0;
}

#define INLINE static inline __attribute__((always_inline))

/* ---- streams ------------------------------------------------------------------------------ */

/* 8 packed xyz triples (24 floats, exactly: nothing read past them) to SoA. */
INLINE void load3_packed(const float *p, __m256 *x, __m256 *y, __m256 *z)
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
INLINE void store3_packed(float *p, __m256 x, __m256 y, __m256 z)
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

INLINE void load3(const float *base, size_t stride, uint32_t v, __m256 *x, __m256 *y, __m256 *z)
{
    if (stride == 12) {
        load3_packed(base + 3 * (size_t)v, x, y, z);
        return;
    }
    _Alignas(32) float t[3][8];
    for (int i = 0; i < 8; i++) {
        const float *q = mareyi_skin_in(base, stride, v + (uint32_t)i);
        t[0][i] = q[0];
        t[1][i] = q[1];
        t[2][i] = q[2];
    }
    *x = _mm256_load_ps(t[0]);
    *y = _mm256_load_ps(t[1]);
    *z = _mm256_load_ps(t[2]);
}

INLINE void store3(float *base, size_t stride, uint32_t v, __m256 x, __m256 y, __m256 z)
{
    if (stride == 12) {
        store3_packed(base + 3 * (size_t)v, x, y, z);
        return;
    }
    _Alignas(32) float t[3][8];
    _mm256_store_ps(t[0], x);
    _mm256_store_ps(t[1], y);
    _mm256_store_ps(t[2], z);
    for (int i = 0; i < 8; i++) {
        float *q = mareyi_skin_out(base, stride, v + (uint32_t)i);
        q[0] = t[0][i];
        q[1] = t[1][i];
        q[2] = t[2][i];
    }
}

/* Tangents (xyzw): xyz in SoA, w kept aside to be copied. */
INLINE void load_tangents(const float *base, size_t stride, uint32_t v, __m256 *x, __m256 *y, __m256 *z,
                          float *w)
{
    _Alignas(32) float t[3][8];
    for (int i = 0; i < 8; i++) {
        const float *q = mareyi_skin_in(base, stride, v + (uint32_t)i);
        t[0][i] = q[0];
        t[1][i] = q[1];
        t[2][i] = q[2];
        w[i] = q[3];
    }
    *x = _mm256_load_ps(t[0]);
    *y = _mm256_load_ps(t[1]);
    *z = _mm256_load_ps(t[2]);
}

INLINE void store_tangents(float *base, size_t stride, uint32_t v, __m256 x, __m256 y, __m256 z,
                           const float *w)
{
    _Alignas(32) float t[3][8];
    _mm256_store_ps(t[0], x);
    _mm256_store_ps(t[1], y);
    _mm256_store_ps(t[2], z);
    for (int i = 0; i < 8; i++) {
        float *q = mareyi_skin_out(base, stride, v + (uint32_t)i);
        q[0] = t[0][i];
        q[1] = t[1][i];
        q[2] = t[2][i];
        q[3] = w[i];
    }
}

/* The weights of 8 vertices as float, AoS (8 × C). Float weights are used in place;
 * unorm weights are widened 8 at a time (8 C is a multiple of 8). */
INLINE const float *block_weights(const marey_skin_job *job, uint32_t v, uint32_t C, float *tmp)
{
    size_t o = (size_t)v * C;
    if (job->weight_format == MAREY_WEIGHTS_FLOAT32) return (const float *)job->weights + o;
    if (job->weight_format == MAREY_WEIGHTS_UNORM8) {
        const uint8_t *s = (const uint8_t *)job->weights + o;
        const __m256 k = _mm256_set1_ps(1.0f / 255.0f);
        for (uint32_t i = 0; i < 8 * C; i += 8) {
            __m128i b = _mm_loadl_epi64((const __m128i *)(const void *)(s + i));
            _mm256_store_ps(tmp + i, _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(b)), k));
        }
    } else {
        const uint16_t *s = (const uint16_t *)job->weights + o;
        const __m256 k = _mm256_set1_ps(1.0f / 65535.0f);
        for (uint32_t i = 0; i < 8 * C; i += 8) {
            __m128i b = _mm_loadu_si128((const __m128i *)(const void *)(s + i));
            _mm256_store_ps(tmp + i, _mm256_mul_ps(_mm256_cvtepi32_ps(_mm256_cvtepu16_epi32(b)), k));
        }
    }
    return tmp;
}

/* ---- vertical helpers ------------------------------------------------------------------- */

/* v *= sign / ‖v‖ where ‖v‖² > 1e-30 (else v is left as it is); sign: sign bits to apply. */
INLINE void normalize8(__m256 *x, __m256 *y, __m256 *z, __m256 sign)
{
    __m256 l2 = _mm256_fmadd_ps(*x, *x, _mm256_fmadd_ps(*y, *y, _mm256_mul_ps(*z, *z)));
    __m256 r = _mm256_rsqrt_ps(l2);
    /* One Newton step: r (1.5 − 0.5 l2 r²), ~23 bits. */
    __m256 hl = _mm256_mul_ps(l2, _mm256_set1_ps(0.5f));
    r = _mm256_mul_ps(r, _mm256_fnmadd_ps(_mm256_mul_ps(hl, r), r, _mm256_set1_ps(1.5f)));
    __m256 ok = _mm256_and_ps(_mm256_cmp_ps(l2, _mm256_set1_ps(1e-30f), _CMP_GT_OQ),
                              _mm256_cmp_ps(l2, _mm256_set1_ps(INFINITY), _CMP_LT_OQ));
    r = _mm256_blendv_ps(_mm256_set1_ps(1.0f), r, ok);
    r = _mm256_xor_ps(r, sign);
    *x = _mm256_mul_ps(*x, r);
    *y = _mm256_mul_ps(*y, r);
    *z = _mm256_mul_ps(*z, r);
}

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

/* ---- LBS --------------------------------------------------------------------------------- */

INLINE void lbs_body(const marey_skin_job *job, uint32_t begin, uint32_t end, const uint32_t C)
{
    const size_t ips = mareyi_skin_stride(job->in_position_stride, 12);
    const size_t ins = mareyi_skin_stride(job->in_normal_stride, 12);
    const size_t its = mareyi_skin_stride(job->in_tangent_stride, 16);
    const size_t ops = mareyi_skin_stride(job->out_position_stride, 12);
    const size_t ons = mareyi_skin_stride(job->out_normal_stride, 12);
    const size_t ots = mareyi_skin_stride(job->out_tangent_stride, 16);
    const bool do_n = job->in_normals && job->out_normals;
    const bool do_t = job->in_tangents && job->out_tangents;
    const float *M = job->matrices[0].m;
    _Alignas(32) float wtmp[8 * MAREY_SKIN_MAX_INFLUENCES];
    uint32_t v = begin;
    for (; v + 8 <= end; v += 8) {
        const float *w = block_weights(job, v, C, wtmp);
        const uint16_t *jj = job->joints + (size_t)v * C;
        __m256 A[8], B[8];
        for (uint32_t i = 0; i < 8; i++) {
            const float *m = M + 16 * (size_t)jj[i * C];
            __m256 wk = _mm256_broadcast_ss(&w[i * C]);
            __m256 a = _mm256_mul_ps(wk, _mm256_loadu_ps(m));
            __m256 b = _mm256_mul_ps(wk, _mm256_loadu_ps(m + 8));
            for (uint32_t k = 1; k < C; k++) {
                m = M + 16 * (size_t)jj[i * C + k];
                wk = _mm256_broadcast_ss(&w[i * C + k]);
                a = _mm256_fmadd_ps(wk, _mm256_loadu_ps(m), a);
                b = _mm256_fmadd_ps(wk, _mm256_loadu_ps(m + 8), b);
            }
            A[i] = a;
            B[i] = b;
        }
        /* a: L00 L10 L20 L01 L11 L21; b: L02 L12 L22 tx ty tz (L row-col) */
        __m256 a[6], b[6];
        transpose8_skip37(A, a);
        transpose8_skip37(B, b);
        __m256 px, py, pz, nx = _mm256_setzero_ps(), ny = nx, nz = nx, tx = nx, ty = nx, tz = nx;
        _Alignas(32) float tw[8];
        load3(job->in_positions, ips, v, &px, &py, &pz);
        if (do_n) load3(job->in_normals, ins, v, &nx, &ny, &nz);
        if (do_t) load_tangents(job->in_tangents, its, v, &tx, &ty, &tz, tw);
        __m256 ox = _mm256_fmadd_ps(a[0], px, _mm256_fmadd_ps(a[3], py, _mm256_fmadd_ps(b[0], pz, b[3])));
        __m256 oy = _mm256_fmadd_ps(a[1], px, _mm256_fmadd_ps(a[4], py, _mm256_fmadd_ps(b[1], pz, b[4])));
        __m256 oz = _mm256_fmadd_ps(a[2], px, _mm256_fmadd_ps(a[5], py, _mm256_fmadd_ps(b[2], pz, b[5])));
        store3(job->out_positions, ops, v, ox, oy, oz);
        if (do_n) {
            /* cof(L) columns: k0 = c1 × c2, k1 = c2 × c0, k2 = c0 × c1 (c_i = L's columns). */
            __m256 c0x = a[0], c0y = a[1], c0z = a[2], c1x = a[3], c1y = a[4], c1z = a[5];
            __m256 c2x = b[0], c2y = b[1], c2z = b[2];
            __m256 k0x = _mm256_fmsub_ps(c1y, c2z, _mm256_mul_ps(c1z, c2y));
            __m256 k0y = _mm256_fmsub_ps(c1z, c2x, _mm256_mul_ps(c1x, c2z));
            __m256 k0z = _mm256_fmsub_ps(c1x, c2y, _mm256_mul_ps(c1y, c2x));
            __m256 k1x = _mm256_fmsub_ps(c2y, c0z, _mm256_mul_ps(c2z, c0y));
            __m256 k1y = _mm256_fmsub_ps(c2z, c0x, _mm256_mul_ps(c2x, c0z));
            __m256 k1z = _mm256_fmsub_ps(c2x, c0y, _mm256_mul_ps(c2y, c0x));
            __m256 k2x = _mm256_fmsub_ps(c0y, c1z, _mm256_mul_ps(c0z, c1y));
            __m256 k2y = _mm256_fmsub_ps(c0z, c1x, _mm256_mul_ps(c0x, c1z));
            __m256 k2z = _mm256_fmsub_ps(c0x, c1y, _mm256_mul_ps(c0y, c1x));
            __m256 det = _mm256_fmadd_ps(c0x, k0x, _mm256_fmadd_ps(c0y, k0y, _mm256_mul_ps(c0z, k0z)));
            __m256 sign = _mm256_and_ps(det, _mm256_set1_ps(-0.0f));
            __m256 rx = _mm256_fmadd_ps(k0x, nx, _mm256_fmadd_ps(k1x, ny, _mm256_mul_ps(k2x, nz)));
            __m256 ry = _mm256_fmadd_ps(k0y, nx, _mm256_fmadd_ps(k1y, ny, _mm256_mul_ps(k2y, nz)));
            __m256 rz = _mm256_fmadd_ps(k0z, nx, _mm256_fmadd_ps(k1z, ny, _mm256_mul_ps(k2z, nz)));
            normalize8(&rx, &ry, &rz, sign);
            store3(job->out_normals, ons, v, rx, ry, rz);
        }
        if (do_t) {
            __m256 rx = _mm256_fmadd_ps(a[0], tx, _mm256_fmadd_ps(a[3], ty, _mm256_mul_ps(b[0], tz)));
            __m256 ry = _mm256_fmadd_ps(a[1], tx, _mm256_fmadd_ps(a[4], ty, _mm256_mul_ps(b[1], tz)));
            __m256 rz = _mm256_fmadd_ps(a[2], tx, _mm256_fmadd_ps(a[5], ty, _mm256_mul_ps(b[2], tz)));
            normalize8(&rx, &ry, &rz, _mm256_setzero_ps());
            store_tangents(job->out_tangents, ots, v, rx, ry, rz, tw);
        }
    }
    if (v < end) mareyi_skin_lbs_scalar(job, v, end);
}

static void lbs_1(const marey_skin_job *j, uint32_t b, uint32_t e) { lbs_body(j, b, e, 1); }
static void lbs_2(const marey_skin_job *j, uint32_t b, uint32_t e) { lbs_body(j, b, e, 2); }
static void lbs_4(const marey_skin_job *j, uint32_t b, uint32_t e) { lbs_body(j, b, e, 4); }
static void lbs_8(const marey_skin_job *j, uint32_t b, uint32_t e) { lbs_body(j, b, e, 8); }
static void lbs_n(const marey_skin_job *j, uint32_t b, uint32_t e) { lbs_body(j, b, e, j->influence_count); }

void mareyi_skin_lbs_avx2(const marey_skin_job *job, uint32_t begin, uint32_t end)
{
    switch (job->influence_count) {
    case 1: lbs_1(job, begin, end); break;
    case 2: lbs_2(job, begin, end); break;
    case 4: lbs_4(job, begin, end); break;
    case 8: lbs_8(job, begin, end); break;
    default: lbs_n(job, begin, end); break;
    }
}

/* ---- DQS --------------------------------------------------------------------------------- */

/* 2 r × (r × v + w v): the rotation's offset of v (v + this = q v q*). */
INLINE void rot_offset(__m256 rx, __m256 ry, __m256 rz, __m256 w, __m256 vx, __m256 vy, __m256 vz,
                       __m256 *ox, __m256 *oy, __m256 *oz)
{
    __m256 ux = _mm256_fmadd_ps(w, vx, _mm256_fmsub_ps(ry, vz, _mm256_mul_ps(rz, vy)));
    __m256 uy = _mm256_fmadd_ps(w, vy, _mm256_fmsub_ps(rz, vx, _mm256_mul_ps(rx, vz)));
    __m256 uz = _mm256_fmadd_ps(w, vz, _mm256_fmsub_ps(rx, vy, _mm256_mul_ps(ry, vx)));
    __m256 two = _mm256_set1_ps(2.0f);
    *ox = _mm256_mul_ps(two, _mm256_fmsub_ps(ry, uz, _mm256_mul_ps(rz, uy)));
    *oy = _mm256_mul_ps(two, _mm256_fmsub_ps(rz, ux, _mm256_mul_ps(rx, uz)));
    *oz = _mm256_mul_ps(two, _mm256_fmsub_ps(rx, uy, _mm256_mul_ps(ry, ux)));
}

INLINE void dqs_body(const marey_skin_job *job, uint32_t begin, uint32_t end, const uint32_t C)
{
    const size_t ips = mareyi_skin_stride(job->in_position_stride, 12);
    const size_t ins = mareyi_skin_stride(job->in_normal_stride, 12);
    const size_t its = mareyi_skin_stride(job->in_tangent_stride, 16);
    const size_t ops = mareyi_skin_stride(job->out_position_stride, 12);
    const size_t ons = mareyi_skin_stride(job->out_normal_stride, 12);
    const size_t ots = mareyi_skin_stride(job->out_tangent_stride, 16);
    const bool do_n = job->in_normals && job->out_normals;
    const bool do_t = job->in_tangents && job->out_tangents;
    const float *Q = &job->dualquats[0].real.x;
    _Alignas(32) float wtmp[8 * MAREY_SKIN_MAX_INFLUENCES];
    _Alignas(32) float sws[MAREY_SKIN_MAX_INFLUENCES][8]; /* signed weights, SoA */
    uint32_t v = begin;
    for (; v + 8 <= end; v += 8) {
        const float *w = block_weights(job, v, C, wtmp);
        const uint16_t *jj = job->joints + (size_t)v * C;
        /* Zeroed so that -O3 sees them defined on every path (every lane is written below). */
        __m256 br[4], bd[4];
        for (int e = 0; e < 4; e++) br[e] = bd[e] = _mm256_setzero_ps();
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
        } else {
            _Alignas(32) int32_t dom[8];
            _Alignas(32) float wsoa[MAREY_SKIN_MAX_INFLUENCES][8];
            for (uint32_t i = 0; i < 8; i++) {
                dom[i] = (int32_t)mareyi_skin_dominant(w + i * C, C);
                for (uint32_t k = 0; k < C; k++) wsoa[k][i] = w[i * C + k];
            }
            __m256i domv = _mm256_load_si256((const __m256i *)dom);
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
                _mm256_store_ps(sws[k], sw);
                for (int e = 0; e < 4; e++)
                    br[e] = k == 0 ? _mm256_mul_ps(sw, R[0][e]) : _mm256_fmadd_ps(sw, R[k][e], br[e]);
            }
            /* Dual parts: AoS blend per vertex, one transpose. */
            __m128 dv[8];
            for (uint32_t i = 0; i < 8; i++) {
                __m128 acc = _mm_mul_ps(_mm_broadcast_ss(&sws[0][i]), _mm_loadu_ps(Q + 8 * (size_t)jj[i * C] + 4));
                for (uint32_t k = 1; k < C; k++)
                    acc = _mm_fmadd_ps(_mm_broadcast_ss(&sws[k][i]),
                                       _mm_loadu_ps(Q + 8 * (size_t)jj[i * C + k] + 4), acc);
                dv[i] = acc;
            }
            transpose4x8(_mm256_set_m128(dv[4], dv[0]), _mm256_set_m128(dv[5], dv[1]),
                         _mm256_set_m128(dv[6], dv[2]), _mm256_set_m128(dv[7], dv[3]), bd);
        }
        /* c = b / ‖b₀‖ (Kavan et al. 2008, Alg. 1); a zero real part gives the identity. */
        __m256 n0 = _mm256_fmadd_ps(br[0], br[0], _mm256_fmadd_ps(br[1], br[1],
                    _mm256_fmadd_ps(br[2], br[2], _mm256_mul_ps(br[3], br[3]))));
        __m256 inv = _mm256_rsqrt_ps(n0);
        __m256 hn = _mm256_mul_ps(n0, _mm256_set1_ps(0.5f));
        inv = _mm256_mul_ps(inv, _mm256_fnmadd_ps(_mm256_mul_ps(hn, inv), inv, _mm256_set1_ps(1.5f)));
        __m256 ok = _mm256_cmp_ps(n0, _mm256_set1_ps(1e-30f), _CMP_GT_OQ);
        inv = _mm256_and_ps(inv, ok);
        __m256 rx = _mm256_mul_ps(br[0], inv), ry = _mm256_mul_ps(br[1], inv), rz = _mm256_mul_ps(br[2], inv);
        __m256 w0 = _mm256_blendv_ps(_mm256_set1_ps(1.0f), _mm256_mul_ps(br[3], inv), ok);
        __m256 ex = _mm256_mul_ps(bd[0], inv), ey = _mm256_mul_ps(bd[1], inv), ez = _mm256_mul_ps(bd[2], inv);
        __m256 we = _mm256_mul_ps(bd[3], inv);
        /* translation 2 (w₀ r_ε − w_ε r₀ + r₀ × r_ε) */
        __m256 two = _mm256_set1_ps(2.0f);
        __m256 trx = _mm256_mul_ps(two, _mm256_fmadd_ps(w0, ex, _mm256_fnmadd_ps(we, rx, _mm256_fmsub_ps(ry, ez, _mm256_mul_ps(rz, ey)))));
        __m256 try_ = _mm256_mul_ps(two, _mm256_fmadd_ps(w0, ey, _mm256_fnmadd_ps(we, ry, _mm256_fmsub_ps(rz, ex, _mm256_mul_ps(rx, ez)))));
        __m256 trz = _mm256_mul_ps(two, _mm256_fmadd_ps(w0, ez, _mm256_fnmadd_ps(we, rz, _mm256_fmsub_ps(rx, ey, _mm256_mul_ps(ry, ex)))));
        __m256 px, py, pz, qx, qy, qz;
        load3(job->in_positions, ips, v, &px, &py, &pz);
        rot_offset(rx, ry, rz, w0, px, py, pz, &qx, &qy, &qz);
        __m256 nx = _mm256_setzero_ps(), ny = nx, nz = nx, tx = nx, ty = nx, tz = nx;
        _Alignas(32) float tw[8];
        if (do_n) load3(job->in_normals, ins, v, &nx, &ny, &nz);
        if (do_t) load_tangents(job->in_tangents, its, v, &tx, &ty, &tz, tw);
        store3(job->out_positions, ops, v, _mm256_add_ps(_mm256_add_ps(px, qx), trx),
               _mm256_add_ps(_mm256_add_ps(py, qy), try_), _mm256_add_ps(_mm256_add_ps(pz, qz), trz));
        if (do_n) {
            rot_offset(rx, ry, rz, w0, nx, ny, nz, &qx, &qy, &qz);
            nx = _mm256_add_ps(nx, qx);
            ny = _mm256_add_ps(ny, qy);
            nz = _mm256_add_ps(nz, qz);
            normalize8(&nx, &ny, &nz, _mm256_setzero_ps());
            store3(job->out_normals, ons, v, nx, ny, nz);
        }
        if (do_t) {
            rot_offset(rx, ry, rz, w0, tx, ty, tz, &qx, &qy, &qz);
            tx = _mm256_add_ps(tx, qx);
            ty = _mm256_add_ps(ty, qy);
            tz = _mm256_add_ps(tz, qz);
            normalize8(&tx, &ty, &tz, _mm256_setzero_ps());
            store_tangents(job->out_tangents, ots, v, tx, ty, tz, tw);
        }
    }
    if (v < end) mareyi_skin_dqs_scalar(job, v, end);
}

static void dqs_1(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 1); }
static void dqs_2(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 2); }
static void dqs_4(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 4); }
static void dqs_8(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 8); }
static void dqs_n(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, j->influence_count); }

void mareyi_skin_dqs_avx2(const marey_skin_job *job, uint32_t begin, uint32_t end)
{
    if (job->stretch) {
        mareyi_skin_dqs_scalar(job, begin, end);
        return;
    }
    switch (job->influence_count) {
    case 1: dqs_1(job, begin, end); break;
    case 2: dqs_2(job, begin, end); break;
    case 4: dqs_4(job, begin, end); break;
    case 8: dqs_8(job, begin, end); break;
    default: dqs_n(job, begin, end); break;
    }
}

#else /* not x86: the dispatcher never calls these */

bool mareyi_skin_has_avx2(void) { return false; }
void mareyi_skin_lbs_avx2(const marey_skin_job *job, uint32_t begin, uint32_t end) { mareyi_skin_lbs_scalar(job, begin, end); }
void mareyi_skin_dqs_avx2(const marey_skin_job *job, uint32_t begin, uint32_t end) { mareyi_skin_dqs_scalar(job, begin, end); }

#endif
