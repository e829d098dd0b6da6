/* Free-form deformation lattices (Sederberg & Parry 1986): validation, the scalar reference
 * evaluation, rest positions, and building a lattice around a box. The lattice file
 * format lives in ffd_json.c, the AVX2 kernel in ffd_avx2.c. */
#include "deform_internal.h"
#include "internal.h"

#include <math.h>
#include <string.h>

size_t marey_lattice_point_count(const marey_lattice *lattice)
{
    if (!lattice) return 0;
    return (size_t)lattice->points[0] * lattice->points[1] * lattice->points[2];
}

uint32_t marey_lattice_axis_degree(const marey_lattice *lattice, int axis)
{
    if (!lattice || axis < 0 || axis > 2 || lattice->points[axis] < 2) return 0;
    uint32_t n = lattice->points[axis];
    if (lattice->basis != MAREY_LATTICE_BSPLINE) return n - 1;
    uint32_t p = lattice->degree[axis] ? lattice->degree[axis] : 3;
    return p < n - 1 ? p : n - 1;
}

static void cross3(const float a[3], const float b[3], float o[3])
{
    o[0] = a[1] * b[2] - a[2] * b[1];
    o[1] = a[2] * b[0] - a[0] * b[2];
    o[2] = a[0] * b[1] - a[1] * b[0];
}

static double vlen(marey_vec3 v) { return sqrt((double)v.x * v.x + (double)v.y * v.y + (double)v.z * v.z); }

marey_result marey_lattice_validate(const marey_lattice *lat, marey_error *error)
{
    static const char *names[3] = {"S", "T", "U"};
    if (!lat) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "lattice is NULL");
    for (int a = 0; a < 3; a++) {
        if (lat->points[a] < 2 || lat->points[a] > MAREY_LATTICE_MAX_POINTS)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                               "lattice points[%d] = %u: need 2..%d control points per axis (1..%d "
                               "divisions)",
                               a, lat->points[a], MAREY_LATTICE_MAX_POINTS,
                               MAREY_LATTICE_MAX_POINTS - 1);
        if (lat->basis == MAREY_LATTICE_BSPLINE && lat->degree[a] > MAREY_LATTICE_MAX_POINTS - 1)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "lattice degree[%d] = %u is above %d",
                               a, lat->degree[a], MAREY_LATTICE_MAX_POINTS - 1);
        marey_vec3 v = lat->axes[a];
        if (!isfinite(v.x) || !isfinite(v.y) || !isfinite(v.z) || vlen(v) == 0.0)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                               "lattice axis %s (axes[%d]) has zero length or is not finite", names[a], a);
    }
    if ((unsigned)lat->basis > MAREY_LATTICE_BSPLINE)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "lattice basis %d is unknown", (int)lat->basis);
    if ((unsigned)lat->outside > MAREY_LATTICE_OUTSIDE_EXTRAPOLATE)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "lattice outside mode %d is unknown",
                           (int)lat->outside);
    const marey_vec3 *S = &lat->axes[0], *T = &lat->axes[1], *U = &lat->axes[2];
    double tu[3] = {(double)T->y * U->z - (double)T->z * U->y, (double)T->z * U->x - (double)T->x * U->z,
                    (double)T->x * U->y - (double)T->y * U->x};
    double det = tu[0] * S->x + tu[1] * S->y + tu[2] * S->z;
    double scale = vlen(*S) * vlen(*T) * vlen(*U);
    /* 1e-6 relative (axes within ~1e-6 rad of a common plane): coplanar axes given in
     * float keep a determinant of float rounding size (~1e-7 relative), and the local
     * coordinates of such a lattice would be noise. */
    if (!(fabs(det) > 1e-6 * scale))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "lattice axes are coplanar (det[S T U] = %g): the lattice has no volume", det);
    if (!lat->control)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "lattice control points are NULL");
    size_t n = marey_lattice_point_count(lat);
    for (size_t i = 0; i < n; i++) {
        marey_vec3 g = lat->control[i];
        if (!isfinite(g.x) || !isfinite(g.y) || !isfinite(g.z))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "lattice control point %zu is not finite", i);
    }
    return MAREY_OK;
}

/* Clamped uniform knots t[0 .. n + p]: p + 1 zeros, n − p − 1 interior, p + 1 ones. */
static void make_knots(int n, int p, float *t)
{
    int spans = n - p;
    for (int i = 0; i <= n + p; i++) {
        int j = i - p;
        if (j < 0) j = 0;
        if (j > spans) j = spans;
        t[i] = (float)j / (float)spans;
    }
}

void mareyi_lattice_prepare(const marey_lattice *lat, mareyi_lattice_prep *L)
{
    memset(L, 0, sizeof *L);
    float S[3] = {lat->axes[0].x, lat->axes[0].y, lat->axes[0].z};
    float T[3] = {lat->axes[1].x, lat->axes[1].y, lat->axes[1].z};
    float U[3] = {lat->axes[2].x, lat->axes[2].y, lat->axes[2].z};
    float tu[3], us[3], st[3];
    cross3(T, U, tu);
    cross3(U, S, us);
    cross3(S, T, st);
    /* Sederberg & Parry's local coordinates: s = (T×U)·(X − q) / (T×U)·S, and cyclically.
     * All three denominators equal det[S T U]. */
    float det = tu[0] * S[0] + tu[1] * S[1] + tu[2] * S[2];
    float inv = 1.0f / det;
    for (int c = 0; c < 3; c++) {
        L->grad[0][c] = tu[c] * inv;
        L->grad[1][c] = us[c] * inv;
        L->grad[2][c] = st[c] * inv;
    }
    L->q[0] = lat->origin.x;
    L->q[1] = lat->origin.y;
    L->q[2] = lat->origin.z;
    L->bspline = lat->basis == MAREY_LATTICE_BSPLINE;
    L->extrapolate = lat->outside == MAREY_LATTICE_OUTSIDE_EXTRAPOLATE;
    for (int a = 0; a < 3; a++) {
        L->n[a] = (int)lat->points[a];
        L->p[a] = (int)marey_lattice_axis_degree(lat, a);
        if (L->bspline) make_knots(L->n[a], L->p[a], L->knots[a]);
    }
    L->ctrl = (const float *)(const void *)lat->control;
}

/* All Bernstein polynomials of degree n at x by the triangular recurrence
 * B_k^j = (1 − x) B_k^{j−1} + x B_{k−1}^{j−1} (Farin; de Casteljau's scheme run on the
 * bases): O(n²), no binomials, stable. dB_k^n = n (B_{k−1}^{n−1} − B_k^{n−1}). */
static void bernstein(int n, float x, float *B, float *dB)
{
    float y = 1.0f - x;
    B[0] = 1.0f;
    for (int j = 1; j <= n; j++) {
        if (j == n && dB) {
            for (int k = 0; k <= n; k++) {
                float lo = k > 0 ? B[k - 1] : 0.0f, hi = k < n ? B[k] : 0.0f;
                dB[k] = (float)n * (lo - hi);
            }
        }
        float saved = 0.0f;
        for (int k = 0; k < j; k++) {
            float tmp = B[k];
            B[k] = saved + y * tmp;
            saved = x * tmp;
        }
        B[j] = saved;
    }
}

/* Non-zero B-splines N_{span−p .. span, p}(x) (Cox–de Boor in the triangular form of
 * Piegl & Tiller, The NURBS Book, A2.2), evaluated as the polynomial of `span` even for
 * x outside it (that is the extrapolation). dN from the degree p − 1 values. */
static void bspline(const float *t, int span, int p, float x, float *N, float *dN)
{
    float left[MAREY_LATTICE_MAX_POINTS + 1], right[MAREY_LATTICE_MAX_POINTS + 1];
    N[0] = 1.0f;
    for (int j = 1; j <= p; j++) {
        left[j] = x - t[span + 1 - j];
        right[j] = t[span + j] - x;
        if (j == p && dN) {
            /* N holds the degree p − 1 values N_{span−p+1 .. span}. */
            for (int r = 0; r <= p; r++) {
                int i = span - p + r;
                float a = 0.0f, b = 0.0f;
                if (r > 0) {
                    float den = t[i + p] - t[i];
                    a = den > 0.0f ? N[r - 1] / den : 0.0f;
                }
                if (r < p) {
                    float den = t[i + p + 1] - t[i + 1];
                    b = den > 0.0f ? N[r] / den : 0.0f;
                }
                dN[r] = (float)p * (a - b);
            }
        }
        float saved = 0.0f;
        for (int r = 0; r < j; r++) {
            float den = right[r + 1] + left[j - r];
            float tmp = den != 0.0f ? N[r] / den : 0.0f;
            N[r] = saved + right[r + 1] * tmp;
            saved = left[j - r] * tmp;
        }
        N[j] = saved;
    }
}

int mareyi_lattice_bases(const mareyi_lattice_prep *L, int axis, float x, float *B, float *dB, int *len)
{
    int n = L->n[axis], p = L->p[axis];
    if (!L->bspline) {
        bernstein(n - 1, x, B, dB);
        *len = n;
        return 0;
    }
    int spans = n - p;
    float fs = floorf(x * (float)spans);
    int span_idx = fs < 0.0f ? 0 : (fs >= (float)spans ? spans - 1 : (int)fs);
    int span = p + span_idx;
    bspline(L->knots[axis], span, p, x, B, dB);
    *len = p + 1;
    return span - p;
}

void mareyi_ffd_point_ref(const mareyi_lattice_prep *L, float env, const float p[3], float out[3], float J[9])
{
    float d[3] = {p[0] - L->q[0], p[1] - L->q[1], p[2] - L->q[2]};
    float stu[3];
    for (int r = 0; r < 3; r++) stu[r] = L->grad[r][0] * d[0] + L->grad[r][1] * d[1] + L->grad[r][2] * d[2];
    const float lo = -MAREYI_LATTICE_INSIDE_TOL, hi = 1.0f + MAREYI_LATTICE_INSIDE_TOL;
    bool inside = stu[0] >= lo && stu[0] <= hi && stu[1] >= lo && stu[1] <= hi && stu[2] >= lo && stu[2] <= hi;
    if (!inside && !L->extrapolate) {
        out[0] = p[0];
        out[1] = p[1];
        out[2] = p[2];
        if (J) {
            memset(J, 0, 9 * sizeof *J);
            J[0] = J[4] = J[8] = 1.0f;
        }
        return;
    }
    float Bs[MAREY_LATTICE_MAX_POINTS], Bt[MAREY_LATTICE_MAX_POINTS], Bu[MAREY_LATTICE_MAX_POINTS];
    float dBs[MAREY_LATTICE_MAX_POINTS], dBt[MAREY_LATTICE_MAX_POINTS], dBu[MAREY_LATTICE_MAX_POINTS];
    int ls, lt, lu;
    int i0 = mareyi_lattice_bases(L, 0, stu[0], Bs, J ? dBs : NULL, &ls);
    int j0 = mareyi_lattice_bases(L, 1, stu[1], Bt, J ? dBt : NULL, &lt);
    int k0 = mareyi_lattice_bases(L, 2, stu[2], Bu, J ? dBu : NULL, &lu);
    int nx = L->n[0], ny = L->n[1];
    /* Sum innermost over i, then j, then k, so each basis is used once per level:
     * (l+1)(m+1)(n+1) · 3 multiply-adds for the value, not · 9. */
    double v[3] = {0, 0, 0}, ds[3] = {0, 0, 0}, dt[3] = {0, 0, 0}, du[3] = {0, 0, 0};
    for (int k = 0; k < lu; k++) {
        double vk[3] = {0, 0, 0}, dsk[3] = {0, 0, 0}, dtk[3] = {0, 0, 0};
        for (int j = 0; j < lt; j++) {
            double vj[3] = {0, 0, 0}, dsj[3] = {0, 0, 0};
            const float *g = L->ctrl + 3 * ((size_t)(i0) + (size_t)nx * ((size_t)(j0 + j) + (size_t)ny * (size_t)(k0 + k)));
            for (int i = 0; i < ls; i++, g += 3) {
                for (int c = 0; c < 3; c++) {
                    vj[c] += (double)Bs[i] * g[c];
                    if (J) dsj[c] += (double)dBs[i] * g[c];
                }
            }
            for (int c = 0; c < 3; c++) {
                vk[c] += Bt[j] * vj[c];
                if (J) {
                    dsk[c] += Bt[j] * dsj[c];
                    dtk[c] += dBt[j] * vj[c];
                }
            }
        }
        for (int c = 0; c < 3; c++) {
            v[c] += Bu[k] * vk[c];
            if (J) {
                ds[c] += Bu[k] * dsk[c];
                dt[c] += Bu[k] * dtk[c];
                du[c] += dBu[k] * vk[c];
            }
        }
    }
    for (int c = 0; c < 3; c++) out[c] = p[c] + env * ((float)v[c] - p[c]);
    if (J) {
        /* dX'/dX = [∂X'/∂s ∂X'/∂t ∂X'/∂u] · [∇s; ∇t; ∇u], then the envelope. */
        for (int col = 0; col < 3; col++)
            for (int r = 0; r < 3; r++) {
                double jv = ds[r] * L->grad[0][col] + dt[r] * L->grad[1][col] + du[r] * L->grad[2][col];
                J[col * 3 + r] = env * (float)jv + (r == col ? 1.0f - env : 0.0f);
            }
    }
}

marey_vec3 marey_lattice_local(const marey_lattice *lattice, marey_vec3 p)
{
    mareyi_lattice_prep L;
    mareyi_lattice_prepare(lattice, &L);
    float d[3] = {p.x - L.q[0], p.y - L.q[1], p.z - L.q[2]}, r[3];
    for (int a = 0; a < 3; a++) r[a] = L.grad[a][0] * d[0] + L.grad[a][1] * d[1] + L.grad[a][2] * d[2];
    return marey_vec3_make(r[0], r[1], r[2]);
}

marey_vec3 marey_lattice_eval(const marey_lattice *lattice, marey_vec3 p, marey_mat3 *jacobian)
{
    mareyi_lattice_prep L;
    mareyi_lattice_prepare(lattice, &L);
    float in[3] = {p.x, p.y, p.z}, o[3];
    mareyi_ffd_point_ref(&L, 1.0f, in, o, jacobian ? jacobian->m : NULL);
    return marey_vec3_make(o[0], o[1], o[2]);
}

/* Greville abscissa ξ_i of the clamped uniform knots (i / (n − 1) for Bernstein). */
static float greville(const marey_lattice *lat, int axis, uint32_t i)
{
    int n = (int)lat->points[axis];
    int p = (int)marey_lattice_axis_degree(lat, axis);
    if (n < 2) return 0.0f;
    if (lat->basis != MAREY_LATTICE_BSPLINE || p == n - 1) return (float)i / (float)(n - 1);
    float t[2 * MAREY_LATTICE_MAX_POINTS + 2];
    make_knots(n, p, t);
    double sum = 0.0;
    for (int m = 1; m <= p; m++) sum += t[(int)i + m];
    return (float)(sum / p);
}

marey_vec3 marey_lattice_rest_point(const marey_lattice *lat, uint32_t i, uint32_t j, uint32_t k)
{
    float a = greville(lat, 0, i), b = greville(lat, 1, j), c = greville(lat, 2, k);
    marey_vec3 r = lat->origin;
    r = marey_vec3_add(r, marey_vec3_scale(lat->axes[0], a));
    r = marey_vec3_add(r, marey_vec3_scale(lat->axes[1], b));
    r = marey_vec3_add(r, marey_vec3_scale(lat->axes[2], c));
    return r;
}

marey_result marey_lattice_init_box(marey_lattice *lat, marey_vec3 min, marey_vec3 max,
                                    const uint32_t divisions[3], marey_vec3 *control,
                                    size_t control_capacity, marey_error *error)
{
    if (!lat || !divisions) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "lattice or divisions is NULL");
    for (int a = 0; a < 3; a++)
        if (divisions[a] < 1 || divisions[a] > MAREY_LATTICE_MAX_POINTS - 1)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                               "divisions[%d] = %u: need 1..%d cells per axis", a, divisions[a],
                               MAREY_LATTICE_MAX_POINTS - 1);
    float lo[3] = {min.x, min.y, min.z}, hi[3] = {max.x, max.y, max.z};
    float ext[3], big = 0.0f;
    for (int a = 0; a < 3; a++) {
        if (!isfinite(lo[a]) || !isfinite(hi[a]) || hi[a] < lo[a])
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "bounding box is empty or not finite");
        ext[a] = hi[a] - lo[a];
        if (ext[a] > big) big = ext[a];
    }
    for (int a = 0; a < 3; a++) {
        if (ext[a] > 0.0f) continue;
        float w = big > 0.0f ? 1e-3f * big : 1.0f;
        lo[a] -= 0.5f * w;
        ext[a] = w;
    }
    size_t need = (size_t)(divisions[0] + 1) * (divisions[1] + 1) * (divisions[2] + 1);
    if (!control || control_capacity < need)
        return mareyi_fail(error, MAREY_ERROR_BUFFER_TOO_SMALL, "lattice needs %zu control points, got %zu",
                           need, control ? control_capacity : 0);
    lat->origin = marey_vec3_make(lo[0], lo[1], lo[2]);
    lat->axes[0] = marey_vec3_make(ext[0], 0, 0);
    lat->axes[1] = marey_vec3_make(0, ext[1], 0);
    lat->axes[2] = marey_vec3_make(0, 0, ext[2]);
    for (int a = 0; a < 3; a++) lat->points[a] = divisions[a] + 1;
    lat->control = control;
    for (uint32_t k = 0; k < lat->points[2]; k++)
        for (uint32_t j = 0; j < lat->points[1]; j++)
            for (uint32_t i = 0; i < lat->points[0]; i++)
                control[i + lat->points[0] * (j + lat->points[1] * k)] = marey_lattice_rest_point(lat, i, j, k);
    return MAREY_OK;
}
