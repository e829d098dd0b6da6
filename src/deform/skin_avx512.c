/* AVX-512 skinning kernels, sixteen vertices per step. skin_ref.c is the reference they
 * must match (the same sums in the same order, contracted into FMAs; normalisation by
 * rsqrt14 plus one Newton step, ~2 ulps): tests/deform/test_skin.c holds them to it.
 *
 * LBS. A marey_mat4 is 64 bytes, one register: each influence costs one load, one
 * broadcast weight (a load, not a shuffle) and one FMA, so the blended matrices of 16
 * vertices are 16 registers in AoS. They are transposed to SoA keeping only the 12
 * entries that matter (the last row is skipped): 16 unpacks, 12 in-lane shuffles and 24
 * 128-bit block shuffles, 52 shuffles per 16 vertices against the AVX2 kernel's 40 per 8.
 * The point transform, the cofactor normal matrix, its determinant's sign and the
 * normalisation then run vertically, 16 lanes wide. Packed xyz streams (stride 12) are
 * (de)interleaved with two two-source permutes (vpermt2ps) per component; other strides go
 * through a small aligned buffer.
 *
 * DQS. The antipodality fix needs, per vertex and influence k, the sign of
 * q_k.real · q_dominant.real. Computing those dots from the vertex data needs the real
 * parts in SoA (a transpose or four gathers per influence); instead the kernel first
 * tabulates the sign of every pair of palette entries, once per call (a J x J bit matrix,
 * J ≤ 256 joints: 8 KiB on the stack, J²/16 vector dot products, computed with the
 * reference's own operations so the signs are identical), and then per influence looks
 * the sign up by (dominant joint, joint): with permutes over the table held in registers
 * when it has at most 128 words (J ≤ 64), else with a 16-lane gather (several times
 * slower on the development VM). The weights and joints of each influence are brought to
 * SoA with two-source permutes, the dominant influence is found with 16-lane compares and
 * blends, and the signed weights go back to memory (SoA) so that each vertex's dual
 * quaternion is blended in AoS (one 8-float load and FMA per influence, the weight
 * broadcast from memory) and the 16 blended dual quaternions are transposed once (8 inserts and 24
 * shuffles). Normalisation, point and normal rotation are vertical. Palettes larger than
 * 256 joints and jobs with a stretch palette (two-phase skinning) use the AVX2 kernel.
 *
 * Every vertex goes through the same 16-lane code: a range's last partial block is copied
 * into a zero-padded packed block on the stack, skinned, and copied out, so results do not
 * depend on how a mesh is split into ranges (or threads).
 *
 * Compiled with -mavx512f -mavx512vl -mavx512dq (file name); called only after a CPU
 * check. */
#include "skin_internal.h"

#if defined(__x86_64__) || defined(__i386__)

#include <immintrin.h>
#include <math.h>

bool mareyi_skin_has_avx512(void)
{
    static int cached = -1;
    if (cached < 0) {
        __builtin_cpu_init();
        cached = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                 __builtin_cpu_supports("avx512dq") && mareyi_skin_has_avx2();
    }
    return cached != 0;
}

#define INLINE static inline __attribute__((always_inline))

/* ---- streams ------------------------------------------------------------------------------ */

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

INLINE void load3(const float *base, size_t stride, uint32_t v, __m512 *x, __m512 *y, __m512 *z)
{
    if (stride == 12) {
        const float *p = base + 3 * (size_t)v;
        __m512 a = _mm512_loadu_ps(p), b = _mm512_loadu_ps(p + 16), c = _mm512_loadu_ps(p + 32);
        *x = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, idx(load_idx[0][0]), b), idx(load_idx[0][1]), c);
        *y = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, idx(load_idx[1][0]), b), idx(load_idx[1][1]), c);
        *z = _mm512_permutex2var_ps(_mm512_permutex2var_ps(a, idx(load_idx[2][0]), b), idx(load_idx[2][1]), c);
        return;
    }
    _Alignas(64) float t[3][16];
    for (int i = 0; i < 16; i++) {
        const float *q = mareyi_skin_in(base, stride, v + (uint32_t)i);
        t[0][i] = q[0];
        t[1][i] = q[1];
        t[2][i] = q[2];
    }
    *x = _mm512_load_ps(t[0]);
    *y = _mm512_load_ps(t[1]);
    *z = _mm512_load_ps(t[2]);
}

INLINE void store3(float *base, size_t stride, uint32_t v, __m512 x, __m512 y, __m512 z)
{
    if (stride == 12) {
        float *p = base + 3 * (size_t)v;
#pragma GCC unroll 3
        for (int r = 0; r < 3; r++)
            _mm512_storeu_ps(p + 16 * r, _mm512_permutex2var_ps(_mm512_permutex2var_ps(x, idx(store_idx[r][0]), y),
                                                                idx(store_idx[r][1]), z));
        return;
    }
    _Alignas(64) float t[3][16];
    _mm512_store_ps(t[0], x);
    _mm512_store_ps(t[1], y);
    _mm512_store_ps(t[2], z);
    for (int i = 0; i < 16; i++) {
        float *q = mareyi_skin_out(base, stride, v + (uint32_t)i);
        q[0] = t[0][i];
        q[1] = t[1][i];
        q[2] = t[2][i];
    }
}

/* Tangents (xyzw): xyz in SoA, w kept aside to be copied. */
INLINE void load_tangents(const float *base, size_t stride, uint32_t v, __m512 *x, __m512 *y, __m512 *z,
                          float *w)
{
    _Alignas(64) float t[3][16];
    for (int i = 0; i < 16; i++) {
        const float *q = mareyi_skin_in(base, stride, v + (uint32_t)i);
        t[0][i] = q[0];
        t[1][i] = q[1];
        t[2][i] = q[2];
        w[i] = q[3];
    }
    *x = _mm512_load_ps(t[0]);
    *y = _mm512_load_ps(t[1]);
    *z = _mm512_load_ps(t[2]);
}

INLINE void store_tangents(float *base, size_t stride, uint32_t v, __m512 x, __m512 y, __m512 z,
                           const float *w)
{
    _Alignas(64) float t[3][16];
    _mm512_store_ps(t[0], x);
    _mm512_store_ps(t[1], y);
    _mm512_store_ps(t[2], z);
    for (int i = 0; i < 16; i++) {
        float *q = mareyi_skin_out(base, stride, v + (uint32_t)i);
        q[0] = t[0][i];
        q[1] = t[1][i];
        q[2] = t[2][i];
        q[3] = w[i];
    }
}

/* The weights of 16 vertices as float, AoS (16 × C, a multiple of 16). Float weights are
 * used in place; unorm weights are widened 16 at a time, (float)u · (1/255) exactly as
 * the reference does. */
INLINE const float *block_weights(const marey_skin_job *job, uint32_t v, uint32_t C, float *tmp)
{
    size_t o = (size_t)v * C;
    if (job->weight_format == MAREY_WEIGHTS_FLOAT32) return (const float *)job->weights + o;
    if (job->weight_format == MAREY_WEIGHTS_UNORM8) {
        const uint8_t *s = (const uint8_t *)job->weights + o;
        const __m512 k = _mm512_set1_ps(1.0f / 255.0f);
#pragma GCC unroll 8
        for (uint32_t i = 0; i < 16 * C; i += 16) {
            __m128i b = _mm_loadu_si128((const __m128i *)(const void *)(s + i));
            _mm512_store_ps(tmp + i, _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(b)), k));
        }
    } else {
        const uint16_t *s = (const uint16_t *)job->weights + o;
        const __m512 k = _mm512_set1_ps(1.0f / 65535.0f);
#pragma GCC unroll 8
        for (uint32_t i = 0; i < 16 * C; i += 16) {
            __m256i b = _mm256_loadu_si256((const __m256i *)(const void *)(s + i));
            _mm512_store_ps(tmp + i, _mm512_mul_ps(_mm512_cvtepi32_ps(_mm512_cvtepu16_epi32(b)), k));
        }
    }
    return tmp;
}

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

/* ---- vertical helpers ------------------------------------------------------------------- */

/* v *= sign / ‖v‖ where 1e-30 < ‖v‖² < ∞ (else v is only multiplied by sign);
 * sign: sign bits to apply. */
INLINE void normalize16(__m512 *x, __m512 *y, __m512 *z, __m512 sign)
{
    __m512 l2 = _mm512_fmadd_ps(*x, *x, _mm512_fmadd_ps(*y, *y, _mm512_mul_ps(*z, *z)));
    __m512 r = _mm512_rsqrt14_ps(l2);
    /* One Newton step: r (1.5 − 0.5 l2 r²); 14 bits become ~24 (the step squares the
     * relative error), then rounding: within 2 ulps of 1/√l2. */
    __m512 hl = _mm512_mul_ps(l2, _mm512_set1_ps(0.5f));
    r = _mm512_mul_ps(r, _mm512_fnmadd_ps(_mm512_mul_ps(hl, r), r, _mm512_set1_ps(1.5f)));
    __mmask16 ok = _mm512_cmp_ps_mask(l2, _mm512_set1_ps(1e-30f), _CMP_GT_OQ) &
                   _mm512_cmp_ps_mask(l2, _mm512_set1_ps(INFINITY), _CMP_LT_OQ);
    r = _mm512_mask_blend_ps(ok, _mm512_set1_ps(1.0f), r);
    r = _mm512_xor_ps(r, sign);
    *x = _mm512_mul_ps(*x, r);
    *y = _mm512_mul_ps(*y, r);
    *z = _mm512_mul_ps(*z, r);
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

/* ---- the last partial block ------------------------------------------------------------- */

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

/* ---- LBS --------------------------------------------------------------------------------- */

INLINE void lbs_blocks(const marey_skin_job *job, uint32_t begin, uint32_t end, const uint32_t C)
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
    _Alignas(64) float wtmp[16 * MAREY_SKIN_MAX_INFLUENCES];
    _Alignas(64) uint32_t otmp[16 * MAREY_SKIN_MAX_INFLUENCES];
    for (uint32_t v = begin; v + 16 <= end; v += 16) {
        const float *w = block_weights(job, v, C, wtmp);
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
        __m512 m[4][3]; /* m[column][row]; column 3 is the translation */
        transpose16_skip_last_row(A, m);
        __m512 px, py, pz, nx = _mm512_setzero_ps(), ny = nx, nz = nx, tx = nx, ty = nx, tz = nx;
        _Alignas(64) float tw[16];
        load3(job->in_positions, ips, v, &px, &py, &pz);
        if (do_n) load3(job->in_normals, ins, v, &nx, &ny, &nz);
        if (do_t) load_tangents(job->in_tangents, its, v, &tx, &ty, &tz, tw);
        __m512 ox = _mm512_fmadd_ps(m[0][0], px, _mm512_fmadd_ps(m[1][0], py, _mm512_fmadd_ps(m[2][0], pz, m[3][0])));
        __m512 oy = _mm512_fmadd_ps(m[0][1], px, _mm512_fmadd_ps(m[1][1], py, _mm512_fmadd_ps(m[2][1], pz, m[3][1])));
        __m512 oz = _mm512_fmadd_ps(m[0][2], px, _mm512_fmadd_ps(m[1][2], py, _mm512_fmadd_ps(m[2][2], pz, m[3][2])));
        store3(job->out_positions, ops, v, ox, oy, oz);
        if (do_n) {
            /* cof(L) columns: k0 = c1 × c2, k1 = c2 × c0, k2 = c0 × c1 (c_i = L's columns). */
            __m512 c0x = m[0][0], c0y = m[0][1], c0z = m[0][2], c1x = m[1][0], c1y = m[1][1], c1z = m[1][2];
            __m512 c2x = m[2][0], c2y = m[2][1], c2z = m[2][2];
            __m512 k0x = _mm512_fmsub_ps(c1y, c2z, _mm512_mul_ps(c1z, c2y));
            __m512 k0y = _mm512_fmsub_ps(c1z, c2x, _mm512_mul_ps(c1x, c2z));
            __m512 k0z = _mm512_fmsub_ps(c1x, c2y, _mm512_mul_ps(c1y, c2x));
            __m512 k1x = _mm512_fmsub_ps(c2y, c0z, _mm512_mul_ps(c2z, c0y));
            __m512 k1y = _mm512_fmsub_ps(c2z, c0x, _mm512_mul_ps(c2x, c0z));
            __m512 k1z = _mm512_fmsub_ps(c2x, c0y, _mm512_mul_ps(c2y, c0x));
            __m512 k2x = _mm512_fmsub_ps(c0y, c1z, _mm512_mul_ps(c0z, c1y));
            __m512 k2y = _mm512_fmsub_ps(c0z, c1x, _mm512_mul_ps(c0x, c1z));
            __m512 k2z = _mm512_fmsub_ps(c0x, c1y, _mm512_mul_ps(c0y, c1x));
            __m512 det = _mm512_fmadd_ps(c0x, k0x, _mm512_fmadd_ps(c0y, k0y, _mm512_mul_ps(c0z, k0z)));
            __m512 sign = _mm512_and_ps(det, _mm512_set1_ps(-0.0f));
            __m512 rx = _mm512_fmadd_ps(k0x, nx, _mm512_fmadd_ps(k1x, ny, _mm512_mul_ps(k2x, nz)));
            __m512 ry = _mm512_fmadd_ps(k0y, nx, _mm512_fmadd_ps(k1y, ny, _mm512_mul_ps(k2y, nz)));
            __m512 rz = _mm512_fmadd_ps(k0z, nx, _mm512_fmadd_ps(k1z, ny, _mm512_mul_ps(k2z, nz)));
            normalize16(&rx, &ry, &rz, sign);
            store3(job->out_normals, ons, v, rx, ry, rz);
        }
        if (do_t) {
            __m512 rx = _mm512_fmadd_ps(m[0][0], tx, _mm512_fmadd_ps(m[1][0], ty, _mm512_mul_ps(m[2][0], tz)));
            __m512 ry = _mm512_fmadd_ps(m[0][1], tx, _mm512_fmadd_ps(m[1][1], ty, _mm512_mul_ps(m[2][1], tz)));
            __m512 rz = _mm512_fmadd_ps(m[0][2], tx, _mm512_fmadd_ps(m[1][2], ty, _mm512_mul_ps(m[2][2], tz)));
            normalize16(&rx, &ry, &rz, _mm512_setzero_ps());
            store_tangents(job->out_tangents, ots, v, rx, ry, rz, tw);
        }
    }
}

INLINE void lbs_body(const marey_skin_job *job, uint32_t begin, uint32_t end, const uint32_t C)
{
    uint32_t full = begin + (end - begin) / 16 * 16;
    lbs_blocks(job, begin, full, C);
    if (full < end) {
        tail_block t;
        tail_setup(&t, job, full, end);
        lbs_blocks(&t.job, 0, 16, C);
        tail_finish(&t, job, full, end);
    }
}

static void lbs_1(const marey_skin_job *j, uint32_t b, uint32_t e) { lbs_body(j, b, e, 1); }
static void lbs_2(const marey_skin_job *j, uint32_t b, uint32_t e) { lbs_body(j, b, e, 2); }
static void lbs_4(const marey_skin_job *j, uint32_t b, uint32_t e) { lbs_body(j, b, e, 4); }
static void lbs_8(const marey_skin_job *j, uint32_t b, uint32_t e) { lbs_body(j, b, e, 8); }
static void lbs_n(const marey_skin_job *j, uint32_t b, uint32_t e) { lbs_body(j, b, e, j->influence_count); }

void mareyi_skin_lbs_avx512(const marey_skin_job *job, uint32_t begin, uint32_t end)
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

/* The most joints the sign table covers (a 256 x 256 bit matrix, 8 KiB). */
#define SIGN_TABLE_JOINTS 256

/* bits[d · W + k / 32] bit k % 32 = (q_k.real · q_d.real < 0), W = words per row (a power
 * of two, 1 << log_w). */
typedef struct sign_table {
    uint32_t log_w;
    uint32_t words; /* 32 or 128 when the table is looked up with permutes (J ≤ 64), else 0 */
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
    memset(r, 0, sizeof r);
    for (uint32_t j = 0; j < J; j++) {
        const marey_quat q = job->dualquats[j].real;
        r[0][j] = q.x;
        r[1][j] = q.y;
        r[2][j] = q.z;
        r[3][j] = q.w;
    }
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

/* 2 r × (r × v + w v): the rotation's offset of v (v + this = q v q*). */
INLINE void rot_offset(__m512 rx, __m512 ry, __m512 rz, __m512 w, __m512 vx, __m512 vy, __m512 vz,
                       __m512 *ox, __m512 *oy, __m512 *oz)
{
    __m512 ux = _mm512_fmadd_ps(w, vx, _mm512_fmsub_ps(ry, vz, _mm512_mul_ps(rz, vy)));
    __m512 uy = _mm512_fmadd_ps(w, vy, _mm512_fmsub_ps(rz, vx, _mm512_mul_ps(rx, vz)));
    __m512 uz = _mm512_fmadd_ps(w, vz, _mm512_fmsub_ps(rx, vy, _mm512_mul_ps(ry, vx)));
    __m512 two = _mm512_set1_ps(2.0f);
    *ox = _mm512_mul_ps(two, _mm512_fmsub_ps(ry, uz, _mm512_mul_ps(rz, uy)));
    *oy = _mm512_mul_ps(two, _mm512_fmsub_ps(rz, ux, _mm512_mul_ps(rx, uz)));
    *oz = _mm512_mul_ps(two, _mm512_fmsub_ps(rx, uy, _mm512_mul_ps(ry, ux)));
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

INLINE void dqs_blocks(const marey_skin_job *job, uint32_t begin, uint32_t end, const uint32_t C,
                       const sign_table *signs)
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
    _Alignas(64) float wtmp[16 * MAREY_SKIN_MAX_INFLUENCES];
    _Alignas(64) float sws[16 * MAREY_SKIN_MAX_INFLUENCES]; /* signed weights, SoA */
    _Alignas(64) uint32_t otmp[16 * MAREY_SKIN_MAX_INFLUENCES];
    const __m512i lane_c = _mm512_mullo_epi32(_mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                                              _mm512_set1_epi32((int)C));
    /* C · (i mod 32/C): for soa_column (C = 2, 4, 8) */
    const __m512i pair_idx = _mm512_mullo_epi32(_mm512_and_si512(_mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15),
                                                                 _mm512_set1_epi32((int)(32 / C) - 1)),
                                                _mm512_set1_epi32((int)C));
    for (uint32_t v = begin; v + 16 <= end; v += 16) {
        const float *w = block_weights(job, v, C, wtmp);
        const uint16_t *jj = job->joints + (size_t)v * C;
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
            /* The dominant influence, 16 vertices at once: each influence's weights and
             * joints gathered to SoA (index i · C + k), a running maximum kept with a
             * strict compare so that the first of equal weights wins, as in
             * mareyi_skin_dominant. Then per influence the table bit (dominant, joint)
             * flips the weight's sign. */
            __m512i jk[MAREY_SKIN_MAX_INFLUENCES];
            __m512 wk[MAREY_SKIN_MAX_INFLUENCES];
#pragma GCC unroll 8
            for (uint32_t k = 0; k < C; k++) {
                if (C == 2 || C == 4 || C == 8) {
                    wk[k] = soa_column(w, C, k, pair_idx);
                    jk[k] = _mm512_srli_epi32(_mm512_castps_si512(soa_column((const float *)(const void *)otmp, C, k, pair_idx)), 3);
                } else {
                    __m512i ik = _mm512_add_epi32(lane_c, _mm512_set1_epi32((int)k));
                    wk[k] = _mm512_i32gather_ps(ik, (const void *)w, 4);
                    jk[k] = _mm512_srli_epi32(_mm512_i32gather_epi32(ik, (const void *)otmp, 4), 3);
                }
            }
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
            sw = sws;
        }
        /* b = Σ s_k w_k q_k per vertex in AoS, as the reference sums it (a product, then
         * FMAs in influence order); vertex pairs (i, i + 4) share a register. */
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
        __m512 br[8]; /* real xyzw, dual xyzw */
        transpose_dq(Z, br);
        /* c = b / ‖b₀‖ (Kavan et al. 2008, Alg. 1); a zero real part gives the identity. */
        __m512 n0 = _mm512_fmadd_ps(br[0], br[0], _mm512_fmadd_ps(br[1], br[1],
                    _mm512_fmadd_ps(br[2], br[2], _mm512_mul_ps(br[3], br[3]))));
        __m512 inv = _mm512_rsqrt14_ps(n0);
        __m512 hn = _mm512_mul_ps(n0, _mm512_set1_ps(0.5f));
        inv = _mm512_mul_ps(inv, _mm512_fnmadd_ps(_mm512_mul_ps(hn, inv), inv, _mm512_set1_ps(1.5f)));
        __mmask16 ok = _mm512_cmp_ps_mask(n0, _mm512_set1_ps(1e-30f), _CMP_GT_OQ);
        inv = _mm512_maskz_mov_ps(ok, inv);
        __m512 rx = _mm512_mul_ps(br[0], inv), ry = _mm512_mul_ps(br[1], inv), rz = _mm512_mul_ps(br[2], inv);
        __m512 w0 = _mm512_mask_mul_ps(_mm512_set1_ps(1.0f), ok, br[3], inv);
        __m512 ex = _mm512_mul_ps(br[4], inv), ey = _mm512_mul_ps(br[5], inv), ez = _mm512_mul_ps(br[6], inv);
        __m512 we = _mm512_mul_ps(br[7], inv);
        /* translation 2 (w₀ r_ε − w_ε r₀ + r₀ × r_ε) */
        __m512 two = _mm512_set1_ps(2.0f);
        __m512 trx = _mm512_mul_ps(two, _mm512_fmadd_ps(w0, ex, _mm512_fnmadd_ps(we, rx, _mm512_fmsub_ps(ry, ez, _mm512_mul_ps(rz, ey)))));
        __m512 try_ = _mm512_mul_ps(two, _mm512_fmadd_ps(w0, ey, _mm512_fnmadd_ps(we, ry, _mm512_fmsub_ps(rz, ex, _mm512_mul_ps(rx, ez)))));
        __m512 trz = _mm512_mul_ps(two, _mm512_fmadd_ps(w0, ez, _mm512_fnmadd_ps(we, rz, _mm512_fmsub_ps(rx, ey, _mm512_mul_ps(ry, ex)))));
        __m512 px, py, pz, qx, qy, qz;
        load3(job->in_positions, ips, v, &px, &py, &pz);
        rot_offset(rx, ry, rz, w0, px, py, pz, &qx, &qy, &qz);
        __m512 nx = _mm512_setzero_ps(), ny = nx, nz = nx, tx = nx, ty = nx, tz = nx;
        _Alignas(64) float tw[16];
        if (do_n) load3(job->in_normals, ins, v, &nx, &ny, &nz);
        if (do_t) load_tangents(job->in_tangents, its, v, &tx, &ty, &tz, tw);
        store3(job->out_positions, ops, v, _mm512_add_ps(_mm512_add_ps(px, qx), trx),
               _mm512_add_ps(_mm512_add_ps(py, qy), try_), _mm512_add_ps(_mm512_add_ps(pz, qz), trz));
        if (do_n) {
            rot_offset(rx, ry, rz, w0, nx, ny, nz, &qx, &qy, &qz);
            nx = _mm512_add_ps(nx, qx);
            ny = _mm512_add_ps(ny, qy);
            nz = _mm512_add_ps(nz, qz);
            normalize16(&nx, &ny, &nz, _mm512_setzero_ps());
            store3(job->out_normals, ons, v, nx, ny, nz);
        }
        if (do_t) {
            rot_offset(rx, ry, rz, w0, tx, ty, tz, &qx, &qy, &qz);
            tx = _mm512_add_ps(tx, qx);
            ty = _mm512_add_ps(ty, qy);
            tz = _mm512_add_ps(tz, qz);
            normalize16(&tx, &ty, &tz, _mm512_setzero_ps());
            store_tangents(job->out_tangents, ots, v, tx, ty, tz, tw);
        }
    }
}

INLINE void dqs_body(const marey_skin_job *job, uint32_t begin, uint32_t end, const uint32_t C)
{
    sign_table signs;
    if (C > 1) sign_table_build(job, &signs);
    else signs.log_w = signs.words = 0; /* one influence: its own sign, never flipped */
    uint32_t full = begin + (end - begin) / 16 * 16;
    dqs_blocks(job, begin, full, C, &signs);
    if (full < end) {
        tail_block t;
        tail_setup(&t, job, full, end);
        dqs_blocks(&t.job, 0, 16, C, &signs);
        tail_finish(&t, job, full, end);
    }
}

static void dqs_1(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 1); }
static void dqs_2(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 2); }
static void dqs_4(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 4); }
static void dqs_8(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, 8); }
static void dqs_n(const marey_skin_job *j, uint32_t b, uint32_t e) { dqs_body(j, b, e, j->influence_count); }

void mareyi_skin_dqs_avx512(const marey_skin_job *job, uint32_t begin, uint32_t end)
{
    if (job->stretch || job->joint_count > SIGN_TABLE_JOINTS) {
        mareyi_skin_dqs_avx2(job, begin, end);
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

bool mareyi_skin_has_avx512(void) { return false; }
void mareyi_skin_lbs_avx512(const marey_skin_job *job, uint32_t begin, uint32_t end) { mareyi_skin_lbs_scalar(job, begin, end); }
void mareyi_skin_dqs_avx512(const marey_skin_job *job, uint32_t begin, uint32_t end) { mareyi_skin_dqs_scalar(job, begin, end); }

#endif
