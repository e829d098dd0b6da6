/* AVX2 + FMA forward-kinematics kernels. fk.c holds the scalar reference they must match:
 * the same products summed in the same order, only contracted into FMAs, so the two agree
 * to a few float ulps of the matrix entries (checked in tests/kin/test_fk.c).
 *
 * local-to-model works on batches of 8 joints: the 8 local TRS (AoS, 10 floats each)
 * are transposed to structure-of-arrays and turned into 8 affine matrices at once, the
 * quaternion-to-matrix formula 8 lanes wide. Then each joint's model matrix is P · L
 * column by column with 4-wide FMAs whose L entries are broadcast straight from memory (a
 * load, not a shuffle). A joint whose parent is the joint just before it (chains: spines,
 * arms, fingers) reuses the parent's columns from registers rather than reloading what
 * was just stored. */
#include "fk_internal.h"

#include <immintrin.h>

/* The 12 entries (mareyi_fk_trs_affine's order) of 8 local matrices, lane j = joint j. */
typedef struct affine8 {
    _Alignas(32) float m[12][8];
} affine8;

/* Rows j and j + 4 of a transposition, one per 128-bit half: the second half is inserted
 * from memory, which costs no shuffle. */
static inline __m256 load_pair(const float *a, const float *b)
{
    return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(a)), _mm_loadu_ps(b), 1);
}

/* In-lane 4x4 transposition of four such rows: out[k] lane j = component k of joint j. */
static inline void transpose4(__m256 r0, __m256 r1, __m256 r2, __m256 r3, __m256 out[4])
{
    __m256 t0 = _mm256_unpacklo_ps(r0, r1), t1 = _mm256_unpackhi_ps(r0, r1);
    __m256 t2 = _mm256_unpacklo_ps(r2, r3), t3 = _mm256_unpackhi_ps(r2, r3);
    out[0] = _mm256_shuffle_ps(t0, t2, 0x44);
    out[1] = _mm256_shuffle_ps(t0, t2, 0xEE);
    out[2] = _mm256_shuffle_ps(t1, t3, 0x44);
    out[3] = _mm256_shuffle_ps(t1, t3, 0xEE);
}

/* `more`: another transform follows x[7] in memory, so 16 bytes may be read from x[7]'s sy. */
static inline void affine8_from_trs(const marey_transform *x, bool more, affine8 *out)
{
    const float *f = &x->translation.x;
    /* The 10 floats of each transform to structure-of-arrays: floats 0-3, 4-7 and 8-9 as
     * three in-lane transpositions of rows loaded two at a time (16 shuffles and no
     * gather, where an 8x8 transposition takes 24 and the last two floats two gathers). */
    __m256 a[4], c[4], sy, sz;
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
    sy = _mm256_shuffle_ps(s0, s1, 0x44);
    sz = _mm256_shuffle_ps(s0, s1, 0xEE);
    __m256 tx = a[0], ty = a[1], tz = a[2], qx = a[3], qy = c[0], qz = c[1], qw = c[2], sx = c[3];
    /* mareyi_fk_trs_affine, 8 lanes wide, the same operations in the same order. */
    __m256 x2 = _mm256_add_ps(qx, qx), y2 = _mm256_add_ps(qy, qy), z2 = _mm256_add_ps(qz, qz);
    __m256 xx = _mm256_mul_ps(qx, x2), yy = _mm256_mul_ps(qy, y2), zz = _mm256_mul_ps(qz, z2);
    __m256 xy = _mm256_mul_ps(qx, y2), xz = _mm256_mul_ps(qx, z2), yz = _mm256_mul_ps(qy, z2);
    __m256 wx = _mm256_mul_ps(qw, x2), wy = _mm256_mul_ps(qw, y2), wz = _mm256_mul_ps(qw, z2);
    const __m256 one = _mm256_set1_ps(1.0f);
    _mm256_store_ps(out->m[0], _mm256_mul_ps(_mm256_sub_ps(one, _mm256_add_ps(yy, zz)), sx));
    _mm256_store_ps(out->m[1], _mm256_mul_ps(_mm256_add_ps(xy, wz), sx));
    _mm256_store_ps(out->m[2], _mm256_mul_ps(_mm256_sub_ps(xz, wy), sx));
    _mm256_store_ps(out->m[3], _mm256_mul_ps(_mm256_sub_ps(xy, wz), sy));
    _mm256_store_ps(out->m[4], _mm256_mul_ps(_mm256_sub_ps(one, _mm256_add_ps(xx, zz)), sy));
    _mm256_store_ps(out->m[5], _mm256_mul_ps(_mm256_add_ps(yz, wx), sy));
    _mm256_store_ps(out->m[6], _mm256_mul_ps(_mm256_add_ps(xz, wy), sz));
    _mm256_store_ps(out->m[7], _mm256_mul_ps(_mm256_sub_ps(yz, wx), sz));
    _mm256_store_ps(out->m[8], _mm256_mul_ps(_mm256_sub_ps(one, _mm256_add_ps(xx, yy)), sz));
    _mm256_store_ps(out->m[9], tx);
    _mm256_store_ps(out->m[10], ty);
    _mm256_store_ps(out->m[11], tz);
}

static inline void affine8_lane_from_trs(const marey_transform *x, affine8 *out, int lane)
{
    float l[12];
    mareyi_fk_trs_affine(x, l);
    for (int c = 0; c < 12; c++) out->m[c][lane] = l[c];
}

void mareyi_fk_local_to_model_avx2(const int32_t *parents, const marey_transform *local,
                                   const marey_mat4 *root, uint32_t begin, uint32_t end,
                                   marey_mat4 *model)
{
    __m128 r0, r1, r2, r3;
    if (root) {
        r0 = _mm_loadu_ps(root->m);
        r1 = _mm_loadu_ps(root->m + 4);
        r2 = _mm_loadu_ps(root->m + 8);
        r3 = _mm_loadu_ps(root->m + 12);
    } else {
        r0 = _mm_setr_ps(1, 0, 0, 0);
        r1 = _mm_setr_ps(0, 1, 0, 0);
        r2 = _mm_setr_ps(0, 0, 1, 0);
        r3 = _mm_setr_ps(0, 0, 0, 1);
    }
    /* The previous joint's columns; prev = UINT32_MAX until one has been computed here
     * (a parent computed by an earlier call is loaded from `model`). */
    __m128 c0 = r0, c1 = r1, c2 = r2, c3 = r3;
    uint32_t prev = UINT32_MAX;
    affine8 L;
    for (uint32_t base = begin; base < end; base += 8) {
        uint32_t n = end - base < 8 ? end - base : 8;
        if (n == 8)
            affine8_from_trs(&local[base], end - base > 8, &L);
        else
            for (uint32_t j = 0; j < n; j++) affine8_lane_from_trs(&local[base + j], &L, (int)j);
        for (uint32_t j = 0; j < n; j++) {
            uint32_t i = base + j;
            int32_t p = parents[i];
            __m128 p0, p1, p2, p3;
            if (p >= 0 && (uint32_t)p == prev) {
                p0 = c0, p1 = c1, p2 = c2, p3 = c3;
            } else if (p >= 0) {
                const float *pm = model[p].m;
                p0 = _mm_loadu_ps(pm);
                p1 = _mm_loadu_ps(pm + 4);
                p2 = _mm_loadu_ps(pm + 8);
                p3 = _mm_loadu_ps(pm + 12);
            } else {
                p0 = r0, p1 = r1, p2 = r2, p3 = r3;
            }
            c0 = _mm_fmadd_ps(p2, _mm_broadcast_ss(&L.m[2][j]),
                              _mm_fmadd_ps(p1, _mm_broadcast_ss(&L.m[1][j]),
                                           _mm_mul_ps(p0, _mm_broadcast_ss(&L.m[0][j]))));
            c1 = _mm_fmadd_ps(p2, _mm_broadcast_ss(&L.m[5][j]),
                              _mm_fmadd_ps(p1, _mm_broadcast_ss(&L.m[4][j]),
                                           _mm_mul_ps(p0, _mm_broadcast_ss(&L.m[3][j]))));
            c2 = _mm_fmadd_ps(p2, _mm_broadcast_ss(&L.m[8][j]),
                              _mm_fmadd_ps(p1, _mm_broadcast_ss(&L.m[7][j]),
                                           _mm_mul_ps(p0, _mm_broadcast_ss(&L.m[6][j]))));
            c3 = _mm_add_ps(_mm_fmadd_ps(p2, _mm_broadcast_ss(&L.m[11][j]),
                                         _mm_fmadd_ps(p1, _mm_broadcast_ss(&L.m[10][j]),
                                                      _mm_mul_ps(p0, _mm_broadcast_ss(&L.m[9][j])))),
                            p3);
            float *o = model[i].m;
            _mm_storeu_ps(o, c0);
            _mm_storeu_ps(o + 4, c1);
            _mm_storeu_ps(o + 8, c2);
            _mm_storeu_ps(o + 12, c3);
            prev = i;
        }
    }
}

void mareyi_fk_skin_matrices_avx2(const marey_mat4 *model, const uint32_t *joints,
                                  const marey_mat4 *inverse_bind, uint32_t count,
                                  marey_mat4 *out)
{
    if (!inverse_bind) {
        mareyi_fk_skin_matrices_scalar(model, joints, NULL, count, out);
        return;
    }
    for (uint32_t k = 0; k < count; k++) {
        const float *a = model[joints ? joints[k] : k].m;
        const float *b = inverse_bind[k].m;
        __m128 a0 = _mm_loadu_ps(a), a1 = _mm_loadu_ps(a + 4);
        __m128 a2 = _mm_loadu_ps(a + 8), a3 = _mm_loadu_ps(a + 12);
        __m128 o[4];
        for (int c = 0; c < 4; c++)
            o[c] = _mm_fmadd_ps(a3, _mm_broadcast_ss(b + 4 * c + 3),
                                _mm_fmadd_ps(a2, _mm_broadcast_ss(b + 4 * c + 2),
                                             _mm_fmadd_ps(a1, _mm_broadcast_ss(b + 4 * c + 1),
                                                          _mm_mul_ps(a0, _mm_broadcast_ss(b + 4 * c)))));
        /* Stores after all loads: out may be the same array as inverse_bind. */
        float *d = out[k].m;
        for (int c = 0; c < 4; c++) _mm_storeu_ps(d + 4 * c, o[c]);
    }
}
