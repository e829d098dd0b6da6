/* AVX2 + FMA lattice kernel: eight vertices per step. The bases are computed once per
 * axis per vertex (Bernstein by the triangular recurrence in registers; B-splines by the
 * scalar Cox–de Boor of ffd.c per lane, scattered into dense rows with zeros outside the
 * support), then the control points are summed innermost along s, then t, then u, each
 * control point broadcast once for the eight vertices. For B-splines only the union of
 * the eight supports is visited, which for neighbouring vertices is the (p + 1)³ of one.
 * Float accumulation; the tests hold it to the double-accumulating reference within
 * 2e-5 of the lattice size. */
#include "deform_internal.h"

#include <string.h>

#include "deform_avx2_inl.h"

#define MAXP MAREY_LATTICE_MAX_POINTS

static void bernstein8(int n, __m256 x, __m256 *B, __m256 *dB)
{
    __m256 y = _mm256_sub_ps(SET1(1.0f), x);
    B[0] = SET1(1.0f);
    for (int j = 1; j <= n; j++) {
        if (j == n && dB) {
            __m256 fn = SET1((float)n);
            for (int k = 0; k <= n; k++) {
                __m256 lo = k > 0 ? B[k - 1] : _mm256_setzero_ps(), hi = k < n ? B[k] : _mm256_setzero_ps();
                dB[k] = _mm256_mul_ps(fn, _mm256_sub_ps(lo, hi));
            }
        }
        __m256 saved = _mm256_setzero_ps();
        for (int k = 0; k < j; k++) {
            __m256 tmp = B[k];
            B[k] = _mm256_fmadd_ps(y, tmp, saved);
            saved = _mm256_mul_ps(x, tmp);
        }
        B[j] = saved;
    }
}

/* Dense B-spline rows for one axis; returns the union [*lo, *hi) of the supports. */
static void bspline8(const mareyi_lattice_prep *L, int axis, __m256 x, __m256 *B, __m256 *dB, int *lo, int *hi)
{
    float xs[8], rows[MAXP][8], drows[MAXP][8];
    float b[MAXP + 1], db[MAXP + 1];
    _mm256_storeu_ps(xs, x);
    int n = L->n[axis], mn = n, mx = 0;
    memset(rows, 0, sizeof(float) * 8 * (size_t)n);
    if (dB) memset(drows, 0, sizeof(float) * 8 * (size_t)n);
    for (int lane = 0; lane < 8; lane++) {
        int len;
        int i0 = mareyi_lattice_bases(L, axis, xs[lane], b, dB ? db : NULL, &len);
        for (int r = 0; r < len; r++) {
            rows[i0 + r][lane] = b[r];
            if (dB) drows[i0 + r][lane] = db[r];
        }
        if (i0 < mn) mn = i0;
        if (i0 + len > mx) mx = i0 + len;
    }
    for (int i = mn; i < mx; i++) {
        B[i] = _mm256_loadu_ps(rows[i]);
        if (dB) dB[i] = _mm256_loadu_ps(drows[i]);
    }
    *lo = mn;
    *hi = mx;
}

static void block8(const mareyi_lattice_prep *L, float env, const float *pin, __m256i pidx, float *pout,
                   size_t pos_f, const float *nin, __m256i nidx, float *nout, size_t nos_f, int n)
{
    bool normals = nin != NULL;
    v3 p = gather3(pin, pidx);
    __m256 dx = _mm256_sub_ps(p.x, SET1(L->q[0])), dy = _mm256_sub_ps(p.y, SET1(L->q[1])),
           dz = _mm256_sub_ps(p.z, SET1(L->q[2]));
    __m256 stu[3];
    for (int a = 0; a < 3; a++)
        stu[a] = dot3(SET1(L->grad[a][0]), SET1(L->grad[a][1]), SET1(L->grad[a][2]), dx, dy, dz);
    __m256 zero = _mm256_setzero_ps(), one = SET1(1.0f);
    __m256 in_lo = SET1(-MAREYI_LATTICE_INSIDE_TOL), in_hi = SET1(1.0f + MAREYI_LATTICE_INSIDE_TOL);
    __m256 in = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
    for (int a = 0; a < 3; a++)
        in = _mm256_and_ps(in, _mm256_and_ps(_mm256_cmp_ps(stu[a], in_lo, _CMP_GE_OQ),
                                             _mm256_cmp_ps(stu[a], in_hi, _CMP_LE_OQ)));
    __m256 use = L->extrapolate ? _mm256_castsi256_ps(_mm256_set1_epi32(-1)) : in;
    if (_mm256_movemask_ps(use) == 0) {
        /* All eight outside and left alone. */
        if (pin != pout || normals) {
            scatter3(pout, pos_f, p, n);
            if (normals) scatter3(nout, nos_f, gather3(nin, nidx), n);
        }
        return;
    }
    __m256 Bb[3][MAXP], dBb[3][MAXP];
    int lo[3], hi[3];
    for (int a = 0; a < 3; a++) {
        if (L->bspline) {
            bspline8(L, a, stu[a], Bb[a], normals ? dBb[a] : NULL, &lo[a], &hi[a]);
        } else {
            bernstein8(L->n[a] - 1, stu[a], Bb[a], normals ? dBb[a] : NULL);
            lo[a] = 0;
            hi[a] = L->n[a];
        }
    }
    int nx = L->n[0], ny = L->n[1];
    v3 v = {zero, zero, zero}, ds = v, dt = v, du = v;
    for (int k = lo[2]; k < hi[2]; k++) {
        v3 vk = {zero, zero, zero}, dsk = vk, dtk = vk;
        for (int j = lo[1]; j < hi[1]; j++) {
            v3 vj = {zero, zero, zero}, dsj = vj;
            const float *g = L->ctrl + 3 * ((size_t)lo[0] + (size_t)nx * ((size_t)j + (size_t)ny * (size_t)k));
            for (int i = lo[0]; i < hi[0]; i++, g += 3) {
                __m256 gx = _mm256_broadcast_ss(g), gy = _mm256_broadcast_ss(g + 1), gz = _mm256_broadcast_ss(g + 2);
                __m256 b = Bb[0][i];
                vj.x = _mm256_fmadd_ps(b, gx, vj.x);
                vj.y = _mm256_fmadd_ps(b, gy, vj.y);
                vj.z = _mm256_fmadd_ps(b, gz, vj.z);
                if (normals) {
                    __m256 db = dBb[0][i];
                    dsj.x = _mm256_fmadd_ps(db, gx, dsj.x);
                    dsj.y = _mm256_fmadd_ps(db, gy, dsj.y);
                    dsj.z = _mm256_fmadd_ps(db, gz, dsj.z);
                }
            }
            __m256 bt = Bb[1][j];
            vk.x = _mm256_fmadd_ps(bt, vj.x, vk.x);
            vk.y = _mm256_fmadd_ps(bt, vj.y, vk.y);
            vk.z = _mm256_fmadd_ps(bt, vj.z, vk.z);
            if (normals) {
                __m256 dbt = dBb[1][j];
                dsk.x = _mm256_fmadd_ps(bt, dsj.x, dsk.x);
                dsk.y = _mm256_fmadd_ps(bt, dsj.y, dsk.y);
                dsk.z = _mm256_fmadd_ps(bt, dsj.z, dsk.z);
                dtk.x = _mm256_fmadd_ps(dbt, vj.x, dtk.x);
                dtk.y = _mm256_fmadd_ps(dbt, vj.y, dtk.y);
                dtk.z = _mm256_fmadd_ps(dbt, vj.z, dtk.z);
            }
        }
        __m256 bu = Bb[2][k];
        v.x = _mm256_fmadd_ps(bu, vk.x, v.x);
        v.y = _mm256_fmadd_ps(bu, vk.y, v.y);
        v.z = _mm256_fmadd_ps(bu, vk.z, v.z);
        if (normals) {
            __m256 dbu = dBb[2][k];
            ds.x = _mm256_fmadd_ps(bu, dsk.x, ds.x);
            ds.y = _mm256_fmadd_ps(bu, dsk.y, ds.y);
            ds.z = _mm256_fmadd_ps(bu, dsk.z, ds.z);
            dt.x = _mm256_fmadd_ps(bu, dtk.x, dt.x);
            dt.y = _mm256_fmadd_ps(bu, dtk.y, dt.y);
            dt.z = _mm256_fmadd_ps(bu, dtk.z, dt.z);
            du.x = _mm256_fmadd_ps(dbu, vk.x, du.x);
            du.y = _mm256_fmadd_ps(dbu, vk.y, du.y);
            du.z = _mm256_fmadd_ps(dbu, vk.z, du.z);
        }
    }
    /* Envelope, then lanes outside (KEEP) take the input back. */
    __m256 e = _mm256_and_ps(use, SET1(env));
    v3 o;
    o.x = _mm256_fmadd_ps(e, _mm256_sub_ps(v.x, p.x), p.x);
    o.y = _mm256_fmadd_ps(e, _mm256_sub_ps(v.y, p.y), p.y);
    o.z = _mm256_fmadd_ps(e, _mm256_sub_ps(v.z, p.z), p.z);
    if (normals) {
        /* J = e · [∂X'/∂s ∂X'/∂t ∂X'/∂u] [∇s; ∇t; ∇u] + (1 − e) I. */
        __m256 J[9], ie = _mm256_sub_ps(one, e);
        __m256 D[3][3] = {{ds.x, ds.y, ds.z}, {dt.x, dt.y, dt.z}, {du.x, du.y, du.z}};
        for (int col = 0; col < 3; col++)
            for (int r = 0; r < 3; r++) {
                __m256 jv = _mm256_fmadd_ps(D[0][r], SET1(L->grad[0][col]),
                                            _mm256_fmadd_ps(D[1][r], SET1(L->grad[1][col]),
                                                            _mm256_mul_ps(D[2][r], SET1(L->grad[2][col]))));
                jv = _mm256_mul_ps(e, jv);
                J[col * 3 + r] = r == col ? _mm256_add_ps(jv, ie) : jv;
            }
        v3 nn = normal8(J, gather3(nin, nidx));
        scatter3(nout, nos_f, nn, n);
    }
    scatter3(pout, pos_f, o, n);
}

bool mareyi_ffd_avx2(const mareyi_deform_prep *d, const mareyi_span *s)
{
    const mareyi_lattice_prep *L = d->lattice;
    size_t pos_f = s->pos / 4, nos_f = s->nos / 4;
    __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    __m256i pidx = _mm256_mullo_epi32(lane, _mm256_set1_epi32((int)(s->pis / 4)));
    __m256i nidx = _mm256_mullo_epi32(lane, _mm256_set1_epi32((int)(s->nis / 4)));
    bool normals = s->nin != NULL;
    size_t i = 0;
    for (; i + 8 <= s->count; i += 8) {
        const float *pin = (const float *)(const void *)(s->pin + i * s->pis);
        float *pout = (float *)(void *)(s->pout + i * s->pos);
        const float *nin = normals ? (const float *)(const void *)(s->nin + i * s->nis) : NULL;
        float *nout = normals ? (float *)(void *)(s->nout + i * s->nos) : NULL;
        block8(L, d->env, pin, pidx, pout, pos_f, nin, nidx, nout, nos_f, 8);
    }
    if (i < s->count) {
        int n = (int)(s->count - i);
        float pbuf[24], nbuf[24];
        for (int k = 0; k < 8; k++) {
            int src = k < n ? k : n - 1;
            memcpy(pbuf + 3 * k, s->pin + (i + (size_t)src) * s->pis, 12);
            if (normals) memcpy(nbuf + 3 * k, s->nin + (i + (size_t)src) * s->nis, 12);
        }
        __m256i packed = _mm256_mullo_epi32(lane, _mm256_set1_epi32(3));
        block8(L, d->env, pbuf, packed, (float *)(void *)(s->pout + i * s->pos), pos_f, normals ? nbuf : NULL,
               packed, normals ? (float *)(void *)(s->nout + i * s->nos) : NULL, nos_f, n);
    }
    return true;
}
