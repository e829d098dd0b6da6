/* AVX2 + FMA kernels for twist, vortex, bend, taper and squash: eight vertices per step
 * in structure-of-arrays registers, the same formulas as deform_ref.c. sin/cos/exp are
 * polynomial approximations (below), accurate to a few float ulps over the angles a
 * deformer meets; the tests hold these kernels to the scalar reference within 2e-5
 * relative. Compiled with -mavx2 -mfma; called only at the AVX2 SIMD level (src/core/cpu.c). */
#include "deform_internal.h"

#include <string.h>

#include "deform_avx2_inl.h"

static inline __m256 clamp01_8(__m256 u) { return _mm256_min_ps(_mm256_max_ps(u, _mm256_setzero_ps()), SET1(1.0f)); }

/* u in the open interval (0, 1): the region where the piecewise-linear ramps have slope. */
static inline __m256 inside01(__m256 u)
{
    return _mm256_and_ps(_mm256_cmp_ps(u, _mm256_setzero_ps(), _CMP_GT_OQ), _mm256_cmp_ps(u, SET1(1.0f), _CMP_LT_OQ));
}

/* The local map for eight points; J (9 registers, column-major) when not NULL. */
static inline void local8(const mareyi_deform_prep *d, v3 l, v3 *o, __m256 *J)
{
    __m256 zero = _mm256_setzero_ps(), one = SET1(1.0f);
    switch (d->type) {
    case MAREY_DEFORMER_TWIST:
    case MAREY_DEFORMER_VORTEX: {
        __m256 u = _mm256_mul_ps(_mm256_sub_ps(l.z, SET1(d->z0)), SET1(d->inv_len));
        __m256 r = _mm256_mul_ps(SET1(d->amount), clamp01_8(u));
        __m256 g = one, a = r;
        if (d->type == MAREY_DEFORMER_VORTEX) {
            __m256 rho2 = _mm256_fmadd_ps(l.x, l.x, _mm256_mul_ps(l.y, l.y));
            g = exp8(_mm256_mul_ps(rho2, SET1(-d->inv_r2)));
            a = _mm256_mul_ps(r, g);
        }
        __m256 s, c;
        sincos8(a, &s, &c);
        __m256 xr = _mm256_fmsub_ps(c, l.x, _mm256_mul_ps(s, l.y));
        __m256 yr = _mm256_fmadd_ps(s, l.x, _mm256_mul_ps(c, l.y));
        o->x = xr;
        o->y = yr;
        o->z = l.z;
        if (J) {
            __m256 dr = _mm256_and_ps(inside01(u), SET1(d->amount * d->inv_len));
            __m256 ax = zero, ay = zero, az = dr;
            if (d->type == MAREY_DEFORMER_VORTEX) {
                __m256 k2 = _mm256_mul_ps(SET1(-2.0f * d->inv_r2), a);
                ax = _mm256_mul_ps(k2, l.x);
                ay = _mm256_mul_ps(k2, l.y);
                az = _mm256_mul_ps(dr, g);
            }
            J[0] = _mm256_fnmadd_ps(yr, ax, c);
            J[1] = _mm256_fmadd_ps(xr, ax, s);
            J[2] = zero;
            J[3] = _mm256_fnmadd_ps(yr, ay, _mm256_sub_ps(zero, s));
            J[4] = _mm256_fmadd_ps(xr, ay, c);
            J[5] = zero;
            J[6] = _mm256_sub_ps(zero, _mm256_mul_ps(yr, az));
            J[7] = _mm256_mul_ps(xr, az);
            J[8] = one;
        }
        break;
    }
    case MAREY_DEFORMER_BEND: {
        __m256 zc = _mm256_min_ps(_mm256_max_ps(l.z, SET1(d->z0)), SET1(d->z1));
        __m256 dd = _mm256_sub_ps(zc, SET1(d->z0)), e = _mm256_sub_ps(l.z, zc);
        float k = d->k;
        __m256 th = _mm256_mul_ps(SET1(k), dd);
        __m256 s, c, f1, f2;
        sincos8(th, &s, &c);
        if (k > -1e-20f && k < 1e-20f) {
            f1 = dd;
            f2 = zero;
        } else {
            __m256 hs, hc;
            sincos8(_mm256_mul_ps(SET1(0.5f), th), &hs, &hc);
            f1 = _mm256_mul_ps(s, SET1(1.0f / k));
            f2 = _mm256_mul_ps(_mm256_mul_ps(hs, hs), SET1(2.0f / k));
        }
        o->x = _mm256_fmadd_ps(e, s, _mm256_fmadd_ps(l.x, c, f2));
        o->y = l.y;
        o->z = _mm256_fmadd_ps(e, c, _mm256_fnmadd_ps(l.x, s, _mm256_add_ps(SET1(d->z0), f1)));
        if (J) {
            __m256 in = _mm256_and_ps(_mm256_cmp_ps(l.z, SET1(d->z0), _CMP_GT_OQ),
                                      _mm256_cmp_ps(l.z, SET1(d->z1), _CMP_LT_OQ));
            __m256 w = _mm256_fnmadd_ps(_mm256_and_ps(in, SET1(k)), l.x, one);
            J[0] = c; J[1] = zero; J[2] = _mm256_sub_ps(zero, s);
            J[3] = zero; J[4] = one; J[5] = zero;
            J[6] = _mm256_mul_ps(s, w); J[7] = zero; J[8] = _mm256_mul_ps(c, w);
        }
        break;
    }
    case MAREY_DEFORMER_TAPER: {
        __m256 u = _mm256_mul_ps(_mm256_sub_ps(l.z, SET1(d->z0)), SET1(d->inv_len));
        __m256 f = _mm256_fmadd_ps(SET1(d->amount - 1.0f), clamp01_8(u), one);
        o->x = _mm256_mul_ps(f, l.x);
        o->y = _mm256_mul_ps(f, l.y);
        o->z = l.z;
        if (J) {
            __m256 df = _mm256_and_ps(inside01(u), SET1((d->amount - 1.0f) * d->inv_len));
            J[0] = f; J[1] = zero; J[2] = zero;
            J[3] = zero; J[4] = f; J[5] = zero;
            J[6] = _mm256_mul_ps(df, l.x); J[7] = _mm256_mul_ps(df, l.y); J[8] = one;
        }
        break;
    }
    default: /* squash */
        o->x = _mm256_mul_ps(l.x, SET1(d->sq));
        o->y = _mm256_mul_ps(l.y, SET1(d->sq));
        o->z = _mm256_mul_ps(l.z, SET1(d->amount));
        if (J) {
            for (int i = 0; i < 9; i++) J[i] = zero;
            J[0] = SET1(d->sq);
            J[4] = SET1(d->sq);
            J[8] = SET1(d->amount);
        }
        break;
    }
}

static void block8(const mareyi_deform_prep *d, const float *pin, __m256i pidx, float *pout, size_t pos_f,
                   const float *nin, __m256i nidx, float *nout, size_t nos_f, int n)
{
    const float *B = d->B;
    v3 p = gather3(pin, pidx);
    __m256 qx = _mm256_sub_ps(p.x, SET1(d->c[0])), qy = _mm256_sub_ps(p.y, SET1(d->c[1])),
           qz = _mm256_sub_ps(p.z, SET1(d->c[2]));
    v3 l = {dot3(SET1(B[0]), SET1(B[1]), SET1(B[2]), qx, qy, qz),
            dot3(SET1(B[3]), SET1(B[4]), SET1(B[5]), qx, qy, qz),
            dot3(SET1(B[6]), SET1(B[7]), SET1(B[8]), qx, qy, qz)};
    v3 o;
    __m256 J[9];
    local8(d, l, &o, nin ? J : NULL);
    __m256 e = SET1(d->env);
    o.x = _mm256_fmadd_ps(e, _mm256_sub_ps(o.x, l.x), l.x);
    o.y = _mm256_fmadd_ps(e, _mm256_sub_ps(o.y, l.y), l.y);
    o.z = _mm256_fmadd_ps(e, _mm256_sub_ps(o.z, l.z), l.z);
    v3 w;
    w.x = _mm256_fmadd_ps(SET1(B[0]), o.x, _mm256_fmadd_ps(SET1(B[3]), o.y, _mm256_fmadd_ps(SET1(B[6]), o.z, SET1(d->c[0]))));
    w.y = _mm256_fmadd_ps(SET1(B[1]), o.x, _mm256_fmadd_ps(SET1(B[4]), o.y, _mm256_fmadd_ps(SET1(B[7]), o.z, SET1(d->c[1]))));
    w.z = _mm256_fmadd_ps(SET1(B[2]), o.x, _mm256_fmadd_ps(SET1(B[5]), o.y, _mm256_fmadd_ps(SET1(B[8]), o.z, SET1(d->c[2]))));
    if (nin) {
        v3 nw = gather3(nin, nidx);
        v3 nl = {dot3(SET1(B[0]), SET1(B[1]), SET1(B[2]), nw.x, nw.y, nw.z),
                 dot3(SET1(B[3]), SET1(B[4]), SET1(B[5]), nw.x, nw.y, nw.z),
                 dot3(SET1(B[6]), SET1(B[7]), SET1(B[8]), nw.x, nw.y, nw.z)};
        /* J_env = I + e (J − I) */
        __m256 ie = SET1(1.0f - d->env);
        for (int i = 0; i < 9; i++) J[i] = _mm256_mul_ps(e, J[i]);
        J[0] = _mm256_add_ps(J[0], ie);
        J[4] = _mm256_add_ps(J[4], ie);
        J[8] = _mm256_add_ps(J[8], ie);
        v3 m = normal8(J, nl);
        v3 nn;
        nn.x = _mm256_fmadd_ps(SET1(B[0]), m.x, _mm256_fmadd_ps(SET1(B[3]), m.y, _mm256_mul_ps(SET1(B[6]), m.z)));
        nn.y = _mm256_fmadd_ps(SET1(B[1]), m.x, _mm256_fmadd_ps(SET1(B[4]), m.y, _mm256_mul_ps(SET1(B[7]), m.z)));
        nn.z = _mm256_fmadd_ps(SET1(B[2]), m.x, _mm256_fmadd_ps(SET1(B[5]), m.y, _mm256_mul_ps(SET1(B[8]), m.z)));
        scatter3(nout, nos_f, nn, n);
    }
    scatter3(pout, pos_f, w, n);
}

bool mareyi_deform_avx2(const mareyi_deform_prep *d, const mareyi_span *s)
{
    if (d->type > MAREY_DEFORMER_SQUASH) return false;
    size_t pis_f = s->pis / 4, pos_f = s->pos / 4, nis_f = s->nis / 4, nos_f = s->nos / 4;
    __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    __m256i pidx = _mm256_mullo_epi32(lane, _mm256_set1_epi32((int)pis_f));
    __m256i nidx = _mm256_mullo_epi32(lane, _mm256_set1_epi32((int)nis_f));
    bool normals = s->nin != NULL;
    size_t i = 0;
    for (; i + 8 <= s->count; i += 8) {
        /* Gather indices are 32-bit: step the base pointer, keep the offsets small. */
        const float *pin = (const float *)(const void *)(s->pin + i * s->pis);
        float *pout = (float *)(void *)(s->pout + i * s->pos);
        const float *nin = normals ? (const float *)(const void *)(s->nin + i * s->nis) : NULL;
        float *nout = normals ? (float *)(void *)(s->nout + i * s->nos) : NULL;
        block8(d, pin, pidx, pout, pos_f, nin, nidx, nout, nos_f, 8);
    }
    if (i < s->count) {
        /* The tail: copy to packed buffers padded with the last vertex, run one block. */
        int n = (int)(s->count - i);
        float pbuf[24], nbuf[24];
        for (int k = 0; k < 8; k++) {
            int src = k < n ? k : n - 1;
            memcpy(pbuf + 3 * k, s->pin + (i + (size_t)src) * s->pis, 12);
            if (normals) memcpy(nbuf + 3 * k, s->nin + (i + (size_t)src) * s->nis, 12);
        }
        __m256i packed = _mm256_mullo_epi32(lane, _mm256_set1_epi32(3));
        block8(d, pbuf, packed, (float *)(void *)(s->pout + i * s->pos), pos_f, normals ? nbuf : NULL, packed,
               normals ? (float *)(void *)(s->nout + i * s->nos) : NULL, nos_f, n);
    }
    return true;
}
