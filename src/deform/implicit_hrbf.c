/* Hermite RBF fitting and evaluation (Macêdo, Gois & Velho 2011), and the compact
 * reparametrisation of implicit skinning (Vaillant et al. 2013). */
#include "internal.h"

#include "marey/implicit.h"

#include <math.h>
#include <string.h>

float marey_implicit_compact(float h, float r, float *derivative)
{
    if (!(r > 0)) {
        if (derivative) *derivative = 0;
        return h < 0 ? 1.0f : h > 0 ? 0.0f : 0.5f;
    }
    float u = h / r;
    if (u <= -1) {
        if (derivative) *derivative = 0;
        return 1;
    }
    if (u >= 1) {
        if (derivative) *derivative = 0;
        return 0;
    }
    float u2 = u * u;
    if (derivative) *derivative = -15.0f / 16.0f * (u2 - 1) * (u2 - 1) / r;
    return ((-3.0f / 16.0f * u2 + 5.0f / 8.0f) * u2 - 15.0f / 16.0f) * u + 0.5f;
}

float marey_hrbf_eval(const marey_hrbf *h, marey_vec3 x, marey_vec3 *gradient)
{
    /* φ(v) = |v|³, ∇φ = 3|v| v, Hφ = 3 (|v| I + v vᵀ / |v|) (0 at v = 0). */
    float f = h->a[0] * x.x + h->a[1] * x.y + h->a[2] * x.z + h->b;
    float gx = h->a[0], gy = h->a[1], gz = h->a[2];
    const float *c = h->centers, *be = h->beta;
    for (uint32_t j = 0; j < h->count; j++, c += 3, be += 3) {
        float vx = x.x - c[0], vy = x.y - c[1], vz = x.z - c[2];
        float r2 = vx * vx + vy * vy + vz * vz;
        float r = sqrtf(r2);
        float al = h->alpha[j];
        float bv = be[0] * vx + be[1] * vy + be[2] * vz;
        /* h += α r³ − β · 3 r v */
        f += r * (al * r2 - 3.0f * bv);
        /* ∇h += 3 α r v − 3 (r β + v (v · β) / r) */
        float inv_r = r > 0 ? 1.0f / r : 0.0f;
        float kv = 3.0f * (al * r - bv * inv_r);
        gx += kv * vx - 3.0f * r * be[0];
        gy += kv * vy - 3.0f * r * be[1];
        gz += kv * vz - 3.0f * r * be[2];
    }
    if (gradient) *gradient = marey_vec3_make(gx, gy, gz);
    return f;
}

void marey_hrbf_reset(marey_hrbf *h, const marey_allocator *al)
{
    if (!h) return;
    marey_free(al, h->centers, (size_t)h->count * 3 * sizeof(float));
    marey_free(al, h->alpha, (size_t)h->count * sizeof(float));
    marey_free(al, h->beta, (size_t)h->count * 3 * sizeof(float));
    memset(h, 0, sizeof *h);
}

/* Solves A x = b in place (A n × n row-major, b n) by Gaussian elimination with partial
 * pivoting. False for a (numerically) singular A: a pivot below 1e-12 of the largest entry
 * of its column before elimination. */
static bool lu_solve(double *A, double *b, uint32_t n)
{
    double amax = 0;
    for (size_t i = 0; i < (size_t)n * n; i++) amax = fmax(amax, fabs(A[i]));
    if (!(amax > 0)) return false;
    for (uint32_t k = 0; k < n; k++) {
        uint32_t piv = k;
        double best = fabs(A[(size_t)k * n + k]);
        for (uint32_t i = k + 1; i < n; i++) {
            double v = fabs(A[(size_t)i * n + k]);
            if (v > best) best = v, piv = i;
        }
        if (!(best > 1e-12 * amax)) return false;
        if (piv != k) {
            for (uint32_t j = 0; j < n; j++) {
                double t = A[(size_t)k * n + j];
                A[(size_t)k * n + j] = A[(size_t)piv * n + j];
                A[(size_t)piv * n + j] = t;
            }
            double t = b[k];
            b[k] = b[piv];
            b[piv] = t;
        }
        double inv = 1.0 / A[(size_t)k * n + k];
        for (uint32_t i = k + 1; i < n; i++) {
            double m = A[(size_t)i * n + k] * inv;
            if (m == 0) continue;
            double *ri = A + (size_t)i * n, *rk = A + (size_t)k * n;
            for (uint32_t j = k + 1; j < n; j++) ri[j] -= m * rk[j];
            b[i] -= m * b[k];
        }
    }
    for (uint32_t k = n; k-- > 0;) {
        double s = b[k];
        for (uint32_t j = k + 1; j < n; j++) s -= A[(size_t)k * n + j] * b[j];
        b[k] = s / A[(size_t)k * n + k];
    }
    return true;
}

marey_result marey_hrbf_fit(const float *points, const float *normals, uint32_t count,
                            const marey_allocator *al, marey_hrbf *out, marey_error *error)
{
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "marey_hrbf_fit: out is NULL");
    memset(out, 0, sizeof *out);
    if (!points || !normals || count < 2)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "marey_hrbf_fit: needs at least 2 points with normals");
    if (count > 4096)
        return mareyi_fail(error, MAREY_ERROR_LIMIT, "marey_hrbf_fit: %u samples (at most 4096: the "
                           "dense solve grows with the cube)", count);
    for (size_t i = 0; i < 3 * (size_t)count; i++)
        if (!isfinite(points[i]) || !isfinite(normals[i]))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "sample %zu is not finite", i / 3);
    /* Unknowns: [α_j, β_j (3)] per sample, then a (3), b. Rows: per sample the value and
     * the gradient conditions, then Σ α_j = 0 and Σ α_j x_j + β_j = 0. The points are
     * centred and scaled to unit size first: φ = r³ spans many orders of magnitude in
     * other units, which would cost the double solve its precision. */
    double cx = 0, cy = 0, cz = 0;
    for (uint32_t i = 0; i < count; i++)
        cx += points[3 * i], cy += points[3 * i + 1], cz += points[3 * i + 2];
    cx /= count, cy /= count, cz /= count;
    double sc = 0;
    for (uint32_t i = 0; i < count; i++) {
        double dx = points[3 * i] - cx, dy = points[3 * i + 1] - cy, dz = points[3 * i + 2] - cz;
        sc = fmax(sc, sqrt(dx * dx + dy * dy + dz * dz));
    }
    if (!(sc > 0)) return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "every sample is at the same place");
    uint32_t n = 4 * count + 4;
    size_t asize = (size_t)n * n * sizeof(double);
    double *A = marey_alloc(al, asize);
    double *rhs = marey_alloc(al, (size_t)n * sizeof(double));
    double *x = marey_alloc(al, (size_t)count * 3 * sizeof(double));
    if (!A || !rhs || !x) {
        marey_free(al, A, asize);
        marey_free(al, rhs, (size_t)n * sizeof(double));
        marey_free(al, x, (size_t)count * 3 * sizeof(double));
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (HRBF system of %u)", n);
    }
    for (uint32_t i = 0; i < count; i++) {
        x[3 * i] = (points[3 * i] - cx) / sc;
        x[3 * i + 1] = (points[3 * i + 1] - cy) / sc;
        x[3 * i + 2] = (points[3 * i + 2] - cz) / sc;
    }
    memset(A, 0, asize);
    memset(rhs, 0, (size_t)n * sizeof(double));
    for (uint32_t i = 0; i < count; i++) {
        double *rv = A + (size_t)(4 * i) * n; /* value row */
        double *rg[3] = {rv + n, rv + 2 * (size_t)n, rv + 3 * (size_t)n};
        for (uint32_t j = 0; j < count; j++) {
            double v[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
            double r = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            double phi = r * r * r;
            double grad[3] = {3 * r * v[0], 3 * r * v[1], 3 * r * v[2]};
            uint32_t c = 4 * j;
            rv[c] = phi;
            for (int k = 0; k < 3; k++) rv[c + 1 + k] = -grad[k];
            for (int k = 0; k < 3; k++) {
                rg[k][c] = grad[k];
                for (int l = 0; l < 3; l++) {
                    double hkl = r > 0 ? 3 * ((k == l ? r : 0) + v[k] * v[l] / r) : 0;
                    rg[k][c + 1 + l] = -hkl;
                }
            }
        }
        uint32_t pc = 4 * count;
        for (int k = 0; k < 3; k++) rv[pc + k] = x[3 * i + k];
        rv[pc + 3] = 1;
        for (int k = 0; k < 3; k++) {
            rg[k][pc + k] = 1;
            rhs[4 * i + 1 + k] = normals[3 * i + k];
        }
    }
    double *p0 = A + (size_t)(4 * count) * n;
    for (uint32_t j = 0; j < count; j++) {
        p0[4 * j] = 1;
        for (int k = 0; k < 3; k++) {
            double *pk = p0 + (size_t)(1 + k) * n;
            pk[4 * j] = x[3 * j + k];
            pk[4 * j + 1 + k] = 1;
        }
    }
    bool ok = lu_solve(A, rhs, n);
    marey_free(al, A, asize);
    if (!ok) {
        marey_free(al, rhs, (size_t)n * sizeof(double));
        marey_free(al, x, (size_t)count * 3 * sizeof(double));
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                           "the HRBF system is singular (samples at the same place?)");
    }
    out->centers = marey_alloc(al, (size_t)count * 3 * sizeof(float));
    out->alpha = marey_alloc(al, (size_t)count * sizeof(float));
    out->beta = marey_alloc(al, (size_t)count * 3 * sizeof(float));
    if (!out->centers || !out->alpha || !out->beta) {
        out->count = count;
        marey_hrbf_reset(out, al);
        marey_free(al, rhs, (size_t)n * sizeof(double));
        marey_free(al, x, (size_t)count * 3 * sizeof(double));
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    out->count = count;
    /* Undo the normalisation y = (x − c) / s. With h̃ fitted in y (unit normals, so h̃ ≈
     * signed distance in y units), h(x) = s · h̃((x − c) / s) is the signed distance in x
     * units with the same normals: φ(v/s) = φ(v)/s³, ∇φ(v/s) = ∇φ(v)/s², so
     *   α = α̃ / s², β = β̃ / s, a = ã, b = s b̃ − ã · c. */
    double s2 = sc * sc;
    for (uint32_t j = 0; j < count; j++) {
        out->alpha[j] = (float)(rhs[4 * j] / s2);
        for (int k = 0; k < 3; k++) {
            out->centers[3 * j + k] = points[3 * j + k];
            out->beta[3 * j + k] = (float)(rhs[4 * j + 1 + k] / sc);
        }
    }
    const double *pa = rhs + 4 * count;
    for (int k = 0; k < 3; k++) out->a[k] = (float)pa[k];
    out->b = (float)(sc * pa[3] - (pa[0] * cx + pa[1] * cy + pa[2] * cz));
    marey_free(al, rhs, (size_t)n * sizeof(double));
    marey_free(al, x, (size_t)count * 3 * sizeof(double));
    return MAREY_OK;
}
