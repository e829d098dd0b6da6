/* Scalar reference kernels for the global deformers. The AVX2 kernels (deform_avx2.c)
 * compute the same formulas and are tested against these. Formulas: see deform.h. */
#include "deform_internal.h"

#include <math.h>
#include <string.h>

static float clamp01(float x) { return x < 0.0f ? 0.0f : (x > 1.0f ? 1.0f : x); }

/* The local map f(l) and its Jacobian Jl (column-major; may be NULL). */
static void local_map(const mareyi_deform_prep *d, const float l[3], float o[3], float *J)
{
    float x = l[0], y = l[1], z = l[2];
    switch (d->type) {
    case MAREY_DEFORMER_TWIST:
    case MAREY_DEFORMER_VORTEX: {
        float u = (z - d->z0) * d->inv_len;
        bool inside = u > 0.0f && u < 1.0f;
        float r = d->amount * clamp01(u);
        float dr = inside ? d->amount * d->inv_len : 0.0f;
        float g = 1.0f, a = r;
        if (d->type == MAREY_DEFORMER_VORTEX) {
            g = expf(-(x * x + y * y) * d->inv_r2);
            a = r * g;
        }
        float c = cosf(a), s = sinf(a);
        float xr = c * x - s * y, yr = s * x + c * y;
        o[0] = xr;
        o[1] = yr;
        o[2] = z;
        if (J) {
            /* J = Rz(α) + (∂Rz/∂α p) ⊗ ∇α, with ∂Rz/∂α p = (−y', x', 0). */
            float ax = 0.0f, ay = 0.0f, az = dr;
            if (d->type == MAREY_DEFORMER_VORTEX) {
                ax = -2.0f * x * d->inv_r2 * a;
                ay = -2.0f * y * d->inv_r2 * a;
                az = dr * g;
            }
            J[0] = c - yr * ax; J[1] = s + xr * ax; J[2] = 0.0f;
            J[3] = -s - yr * ay; J[4] = c + xr * ay; J[5] = 0.0f;
            J[6] = -yr * az; J[7] = xr * az; J[8] = 1.0f;
        }
        break;
    }
    case MAREY_DEFORMER_BEND: {
        /* Barr 1984 in the x–z plane; see deform.h. f1 = sin θ / k and
         * f2 = (1 − cos θ)/k = 2 sin²(θ/2)/k stay exact as k → 0 (limits d and 0). */
        float zc = z < d->z0 ? d->z0 : (z > d->z1 ? d->z1 : z);
        float dd = zc - d->z0, e = z - zc;
        float k = d->k, th = k * dd;
        float c = cosf(th), s = sinf(th);
        float f1, f2;
        if (fabsf(k) < 1e-20f) {
            f1 = dd;
            f2 = 0.0f;
        } else {
            float h = sinf(0.5f * th);
            f1 = s / k;
            f2 = 2.0f * h * h / k;
        }
        o[0] = f2 + x * c + e * s;
        o[1] = y;
        o[2] = d->z0 + f1 - x * s + e * c;
        if (J) {
            float kin = (z > d->z0 && z < d->z1) ? k : 0.0f;
            float w = 1.0f - kin * x;
            J[0] = c; J[1] = 0.0f; J[2] = -s;
            J[3] = 0.0f; J[4] = 1.0f; J[5] = 0.0f;
            J[6] = s * w; J[7] = 0.0f; J[8] = c * w;
        }
        break;
    }
    case MAREY_DEFORMER_TAPER: {
        float u = (z - d->z0) * d->inv_len;
        float f = 1.0f + (d->amount - 1.0f) * clamp01(u);
        float df = (u > 0.0f && u < 1.0f) ? (d->amount - 1.0f) * d->inv_len : 0.0f;
        o[0] = f * x;
        o[1] = f * y;
        o[2] = z;
        if (J) {
            J[0] = f; J[1] = 0.0f; J[2] = 0.0f;
            J[3] = 0.0f; J[4] = f; J[5] = 0.0f;
            J[6] = df * x; J[7] = df * y; J[8] = 1.0f;
        }
        break;
    }
    case MAREY_DEFORMER_SQUASH:
    default:
        o[0] = x * d->sq;
        o[1] = y * d->sq;
        o[2] = z * d->amount;
        if (J) {
            memset(J, 0, 9 * sizeof *J);
            J[0] = d->sq;
            J[4] = d->sq;
            J[8] = d->amount;
        }
        break;
    }
}

void mareyi_transform_normal(const float J[9], const float n[3], float out[3])
{
    const float *a = J, *b = J + 3, *c = J + 6;
    float bc[3] = {b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]};
    float ca[3] = {c[1] * a[2] - c[2] * a[1], c[2] * a[0] - c[0] * a[2], c[0] * a[1] - c[1] * a[0]};
    float ab[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    float det = a[0] * bc[0] + a[1] * bc[1] + a[2] * bc[2];
    float m[3];
    for (int r = 0; r < 3; r++) m[r] = bc[r] * n[0] + ca[r] * n[1] + ab[r] * n[2];
    float l2 = m[0] * m[0] + m[1] * m[1] + m[2] * m[2];
    float sc = l2 > 0.0f ? 1.0f / sqrtf(l2) : 0.0f;
    if (det < 0.0f) sc = -sc;
    for (int r = 0; r < 3; r++) out[r] = m[r] * sc;
}

void mareyi_deform_point_ref(const mareyi_deform_prep *d, const float p[3], float out[3], float J[9])
{
    const float *B = d->B;
    float q[3] = {p[0] - d->c[0], p[1] - d->c[1], p[2] - d->c[2]};
    float l[3], o[3], Jl[9];
    for (int r = 0; r < 3; r++) l[r] = B[3 * r] * q[0] + B[3 * r + 1] * q[1] + B[3 * r + 2] * q[2];
    local_map(d, l, o, J ? Jl : NULL);
    float e = d->env;
    for (int r = 0; r < 3; r++) o[r] = l[r] + e * (o[r] - l[r]);
    for (int r = 0; r < 3; r++) out[r] = d->c[r] + B[r] * o[0] + B[3 + r] * o[1] + B[6 + r] * o[2];
    if (J) {
        /* J_env = I + e (Jl − I), then to world: B J_env Bᵀ. */
        for (int i = 0; i < 9; i++) Jl[i] *= e;
        Jl[0] += 1.0f - e;
        Jl[4] += 1.0f - e;
        Jl[8] += 1.0f - e;
        float T[9]; /* B Jl */
        for (int col = 0; col < 3; col++)
            for (int r = 0; r < 3; r++)
                T[col * 3 + r] = B[r] * Jl[col * 3] + B[3 + r] * Jl[col * 3 + 1] + B[6 + r] * Jl[col * 3 + 2];
        for (int col = 0; col < 3; col++) /* (T Bᵀ)[r][col] = Σ_m T[r][m] B[col][m] */
            for (int r = 0; r < 3; r++)
                J[col * 3 + r] = T[r] * B[col] + T[3 + r] * B[3 + col] + T[6 + r] * B[6 + col];
    }
}

void mareyi_deform_ref(const mareyi_deform_prep *d, const mareyi_span *s)
{
    for (size_t i = 0; i < s->count; i++) {
        const float *pi = (const float *)(const void *)(s->pin + i * s->pis);
        float *po = (float *)(void *)(s->pout + i * s->pos);
        float p[3] = {pi[0], pi[1], pi[2]}, o[3], J[9];
        bool normals = s->nin != NULL;
        if (d->type == MAREY_DEFORMER_FFD)
            mareyi_ffd_point_ref(d->lattice, d->env, p, o, normals ? J : NULL);
        else
            mareyi_deform_point_ref(d, p, o, normals ? J : NULL);
        po[0] = o[0];
        po[1] = o[1];
        po[2] = o[2];
        if (normals) {
            const float *ni = (const float *)(const void *)(s->nin + i * s->nis);
            float *no = (float *)(void *)(s->nout + i * s->nos);
            float n[3] = {ni[0], ni[1], ni[2]};
            mareyi_transform_normal(J, n, no);
        }
    }
}
