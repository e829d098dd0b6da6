/* Scalar reference kernels for linear blend skinning and dual-quaternion skinning. They
 * define the results: the SIMD kernels (skin_avx2.c) compute the same sums in the same
 * order (contracted into FMAs) and are tested against these.
 *
 * The formulas and conventions are in marey/skin.h; in short, per vertex:
 *   LBS  A = Σ w_k M_{j_k};  p' = A p;  n' = sign(det L) cof(L) n / ‖·‖;  t' = L t / ‖·‖
 *   DQS  b = Σ s_k w_k q_{j_k} (s_k: hemisphere of the dominant influence), c = b / ‖b₀‖,
 *        p' = c applied to (U p), with U = Σ w_k U_{j_k} the blended stretch (phase 1).
 */
#include "skin_internal.h"

#include <math.h>

/* cof(L) n for a column-major 3x3 L, times sign(det L): the normal matrix without the
 * division by det (see skin.h). */
static inline void cofactor_normal(const float *L, const float *n, float *out)
{
    const float *c0 = L, *c1 = L + 3, *c2 = L + 6;
    float k0[3] = {c1[1] * c2[2] - c1[2] * c2[1], c1[2] * c2[0] - c1[0] * c2[2], c1[0] * c2[1] - c1[1] * c2[0]};
    float k1[3] = {c2[1] * c0[2] - c2[2] * c0[1], c2[2] * c0[0] - c2[0] * c0[2], c2[0] * c0[1] - c2[1] * c0[0]};
    float k2[3] = {c0[1] * c1[2] - c0[2] * c1[1], c0[2] * c1[0] - c0[0] * c1[2], c0[0] * c1[1] - c0[1] * c1[0]};
    float det = c0[0] * k0[0] + c0[1] * k0[1] + c0[2] * k0[2];
    float s = det < 0.0f ? -1.0f : 1.0f;
    for (int r = 0; r < 3; r++) out[r] = s * (k0[r] * n[0] + k1[r] * n[1] + k2[r] * n[2]);
}

/* In-place normalisation; a zero (or non-finite) vector is left as it is. */
static inline void normalize3(float *v)
{
    float l2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
    if (l2 > 0.0f && isfinite(l2)) {
        float s = 1.0f / sqrtf(l2);
        v[0] *= s;
        v[1] *= s;
        v[2] *= s;
    }
}

void mareyi_skin_lbs_scalar(const marey_skin_job *job, uint32_t begin, uint32_t end)
{
    mareyi_skin_lbs_scalar_path(job, begin, end, marey_skin_lbs_normal_path(job));
}

void mareyi_skin_lbs_scalar_path(const marey_skin_job *job, uint32_t begin, uint32_t end,
                                 marey_skin_normals path)
{
    const uint32_t C = job->influence_count;
    const size_t ips = mareyi_skin_stride(job->in_position_stride, 12);
    const size_t ins = mareyi_skin_stride(job->in_normal_stride, 12);
    const size_t its = mareyi_skin_stride(job->in_tangent_stride, 16);
    const size_t ops = mareyi_skin_stride(job->out_position_stride, 12);
    const size_t ons = mareyi_skin_stride(job->out_normal_stride, 12);
    const size_t ots = mareyi_skin_stride(job->out_tangent_stride, 16);
    const bool do_n = job->in_normals && job->out_normals;
    const bool do_t = job->in_tangents && job->out_tangents;
    for (uint32_t v = begin; v < end; v++) {
        const uint16_t *jj = job->joints + (size_t)v * C;
        /* A = Σ w_k M_k over the 12 entries that matter (3x3 and translation). */
        float a[16];
        {
            float w = mareyi_skin_weight(job->weights, job->weight_format, (size_t)v * C);
            const float *m = job->matrices[jj[0]].m;
            for (int e = 0; e < 16; e++) a[e] = w * m[e];
        }
        for (uint32_t k = 1; k < C; k++) {
            float w = mareyi_skin_weight(job->weights, job->weight_format, (size_t)v * C + k);
            const float *m = job->matrices[jj[k]].m;
            for (int e = 0; e < 16; e++) a[e] = fmaf(w, m[e], a[e]);
        }
        float L[9] = {a[0], a[1], a[2], a[4], a[5], a[6], a[8], a[9], a[10]};
        const float *p = mareyi_skin_in(job->in_positions, ips, v);
        float px = p[0], py = p[1], pz = p[2];
        float n[3], t[4];
        if (do_n) memcpy(n, mareyi_skin_in(job->in_normals, ins, v), sizeof n);
        if (do_t) memcpy(t, mareyi_skin_in(job->in_tangents, its, v), sizeof t);
        float *o = mareyi_skin_out(job->out_positions, ops, v);
        o[0] = a[0] * px + a[4] * py + a[8] * pz + a[12];
        o[1] = a[1] * px + a[5] * py + a[9] * pz + a[13];
        o[2] = a[2] * px + a[6] * py + a[10] * pz + a[14];
        if (do_n) {
            float r[3];
            if (path == MAREY_SKIN_NORMALS_COFACTOR) {
                cofactor_normal(L, n, r);
                normalize3(r);
            } else {
                /* a rigid palette: L n, summed as the tangents are (see skin.h) */
                r[0] = L[0] * n[0] + L[3] * n[1] + L[6] * n[2];
                r[1] = L[1] * n[0] + L[4] * n[1] + L[7] * n[2];
                r[2] = L[2] * n[0] + L[5] * n[1] + L[8] * n[2];
                if (path == MAREY_SKIN_NORMALS_RIGID) normalize3(r);
            }
            memcpy(mareyi_skin_out(job->out_normals, ons, v), r, sizeof r);
        }
        if (do_t) {
            float r[4] = {L[0] * t[0] + L[3] * t[1] + L[6] * t[2], L[1] * t[0] + L[4] * t[1] + L[7] * t[2],
                          L[2] * t[0] + L[5] * t[1] + L[8] * t[2], t[3]};
            normalize3(r);
            memcpy(mareyi_skin_out(job->out_tangents, ots, v), r, sizeof r);
        }
    }
}

/* Rotation of v by the unit quaternion (r, w): v + 2 r × (r × v + w v). */
static inline void dq_rotate(const float *r, float w, const float *v, float *out)
{
    float u[3] = {r[1] * v[2] - r[2] * v[1] + w * v[0], r[2] * v[0] - r[0] * v[2] + w * v[1],
                  r[0] * v[1] - r[1] * v[0] + w * v[2]};
    out[0] = v[0] + 2.0f * (r[1] * u[2] - r[2] * u[1]);
    out[1] = v[1] + 2.0f * (r[2] * u[0] - r[0] * u[2]);
    out[2] = v[2] + 2.0f * (r[0] * u[1] - r[1] * u[0]);
}

void mareyi_skin_dqs_scalar(const marey_skin_job *job, uint32_t begin, uint32_t end)
{
    const uint32_t C = job->influence_count;
    const size_t ips = mareyi_skin_stride(job->in_position_stride, 12);
    const size_t ins = mareyi_skin_stride(job->in_normal_stride, 12);
    const size_t its = mareyi_skin_stride(job->in_tangent_stride, 16);
    const size_t ops = mareyi_skin_stride(job->out_position_stride, 12);
    const size_t ons = mareyi_skin_stride(job->out_normal_stride, 12);
    const size_t ots = mareyi_skin_stride(job->out_tangent_stride, 16);
    const bool do_n = job->in_normals && job->out_normals;
    const bool do_t = job->in_tangents && job->out_tangents;
    const float *dq = &job->dualquats[0].real.x; /* 8 floats per joint: real xyzw, dual xyzw */
    for (uint32_t v = begin; v < end; v++) {
        const uint16_t *jj = job->joints + (size_t)v * C;
        float w[MAREY_SKIN_MAX_INFLUENCES];
        for (uint32_t k = 0; k < C; k++)
            w[k] = mareyi_skin_weight(job->weights, job->weight_format, (size_t)v * C + k);
        const float *qd = dq + 8 * (size_t)jj[mareyi_skin_dominant(w, C)];
        /* b = Σ s_k w_k q_k, s_k = sign(q_k.real · q_dom.real) (Kavan et al. 2008, §3.2). */
        float b[8] = {0};
        for (uint32_t k = 0; k < C; k++) {
            const float *q = dq + 8 * (size_t)jj[k];
            float d = q[0] * qd[0] + q[1] * qd[1] + q[2] * qd[2] + q[3] * qd[3];
            float sw = d < 0.0f ? -w[k] : w[k];
            for (int e = 0; e < 8; e++) b[e] = fmaf(sw, q[e], b[e]);
        }
        float n0 = b[0] * b[0] + b[1] * b[1] + b[2] * b[2] + b[3] * b[3];
        float inv = n0 > 0.0f ? 1.0f / sqrtf(n0) : 0.0f;
        float r0[3] = {b[0] * inv, b[1] * inv, b[2] * inv}, w0 = n0 > 0.0f ? b[3] * inv : 1.0f;
        float re[3] = {b[4] * inv, b[5] * inv, b[6] * inv}, we = b[7] * inv;
        /* Phase 1: the blended stretch U = Σ w_k U_k (in bind space). */
        float U[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
        if (job->stretch) {
            for (int e = 0; e < 9; e++) U[e] = 0.0f;
            for (uint32_t k = 0; k < C; k++) {
                const float *u = job->stretch[jj[k]].m;
                for (int e = 0; e < 9; e++) U[e] = fmaf(w[k], u[e], U[e]);
            }
        }
        const float *p = mareyi_skin_in(job->in_positions, ips, v);
        float p1[3] = {p[0], p[1], p[2]};
        if (job->stretch) {
            p1[0] = U[0] * p[0] + U[3] * p[1] + U[6] * p[2];
            p1[1] = U[1] * p[0] + U[4] * p[1] + U[7] * p[2];
            p1[2] = U[2] * p[0] + U[5] * p[1] + U[8] * p[2];
        }
        float n[3], t[4];
        if (do_n) memcpy(n, mareyi_skin_in(job->in_normals, ins, v), sizeof n);
        if (do_t) memcpy(t, mareyi_skin_in(job->in_tangents, its, v), sizeof t);
        float rp[3];
        dq_rotate(r0, w0, p1, rp);
        float *o = mareyi_skin_out(job->out_positions, ops, v);
        /* translation 2 vec(c_ε c₀*) = 2 (w₀ r_ε − w_ε r₀ + r₀ × r_ε) (Kavan et al. 2008, Alg. 1) */
        o[0] = rp[0] + 2.0f * (w0 * re[0] - we * r0[0] + r0[1] * re[2] - r0[2] * re[1]);
        o[1] = rp[1] + 2.0f * (w0 * re[1] - we * r0[1] + r0[2] * re[0] - r0[0] * re[2]);
        o[2] = rp[2] + 2.0f * (w0 * re[2] - we * r0[2] + r0[0] * re[1] - r0[1] * re[0]);
        if (do_n) {
            float n1[3] = {n[0], n[1], n[2]}, r[3];
            if (job->stretch) cofactor_normal(U, n, n1);
            dq_rotate(r0, w0, n1, r);
            normalize3(r);
            memcpy(mareyi_skin_out(job->out_normals, ons, v), r, sizeof r);
        }
        if (do_t) {
            float t1[3] = {t[0], t[1], t[2]}, r[4];
            if (job->stretch) {
                t1[0] = U[0] * t[0] + U[3] * t[1] + U[6] * t[2];
                t1[1] = U[1] * t[0] + U[4] * t[1] + U[7] * t[2];
                t1[2] = U[2] * t[0] + U[5] * t[1] + U[8] * t[2];
            }
            dq_rotate(r0, w0, t1, r);
            normalize3(r);
            r[3] = t[3];
            memcpy(mareyi_skin_out(job->out_tangents, ots, v), r, sizeof r);
        }
    }
}
