/* Deformer front end: defaults, validation, frames, the stack (blocks through every
 * deformer), curve-driven parameters, the pthreads helper, kernel dispatch and the fold
 * check. The kernels are in deform_ref.c / deform_avx2.c and ffd.c / ffd_avx2.c. */
#include "cpu.h"
#include "deform_internal.h"
#include "internal.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>

static const char *const type_names[MAREY_DEFORMER_TYPE_COUNT] = {"twist", "vortex", "bend",
                                                                  "taper", "squash", "ffd"};

const char *marey_deformer_type_name(marey_deformer_type type)
{
    return (unsigned)type < MAREY_DEFORMER_TYPE_COUNT ? type_names[type] : NULL;
}

marey_deformer marey_deformer_default(marey_deformer_type type)
{
    marey_deformer d;
    memset(&d, 0, sizeof d);
    d.type = type;
    d.axis = marey_vec3_make(0, 0, 1);
    d.z0 = 0.0f;
    d.z1 = 1.0f;
    d.radius = 1.0f;
    d.envelope = 1.0f;
    d.amount = (type == MAREY_DEFORMER_TAPER || type == MAREY_DEFORMER_SQUASH) ? 1.0f : 0.0f;
    return d;
}

static bool finite3(marey_vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }

marey_result marey_deformer_validate(const marey_deformer *d, marey_error *error)
{
    if (!d) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "deformer is NULL");
    if ((unsigned)d->type >= MAREY_DEFORMER_TYPE_COUNT)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "deformer type %d is unknown", (int)d->type);
    const char *name = type_names[d->type];
    if (!(d->envelope >= 0.0f && d->envelope <= 1.0f))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "%s: envelope %g is outside [0, 1]", name,
                           (double)d->envelope);
    if (d->type == MAREY_DEFORMER_FFD) {
        if (!d->lattice) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "ffd: lattice is NULL");
        return marey_lattice_validate(d->lattice, error);
    }
    if (!finite3(d->center)) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "%s: center is not finite", name);
    if (!finite3(d->axis) || !(marey_vec3_length_sq(d->axis) > 1e-30f))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "%s: axis has zero length or is not finite", name);
    if (!finite3(d->ref)) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "%s: ref is not finite", name);
    if (marey_vec3_length_sq(d->ref) > 0.0f) {
        marey_vec3 a = marey_vec3_normalize(d->axis), r = marey_vec3_normalize(d->ref);
        /* |sin| below 1e-4 (0.006°): Gram-Schmidt would amplify float noise into the frame. */
        if (marey_vec3_length(marey_vec3_cross(a, r)) < 1e-4f)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "%s: ref is parallel to the axis", name);
    }
    if (!isfinite(d->amount)) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "%s: amount is not finite", name);
    bool region = d->type != MAREY_DEFORMER_SQUASH;
    if (region) {
        if (!isfinite(d->z0) || !isfinite(d->z1))
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "%s: z0 or z1 is not finite", name);
        if (!(d->z0 < d->z1))
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                               "%s: region is empty (z0 = %g must be below z1 = %g)", name, (double)d->z0,
                               (double)d->z1);
    }
    if (d->type == MAREY_DEFORMER_VORTEX && !(d->radius > 0.0f && isfinite(d->radius)))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "vortex: radius %g must be > 0", (double)d->radius);
    if (d->type == MAREY_DEFORMER_SQUASH && !(d->amount > 0.0f))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "squash: s = %g must be > 0", (double)d->amount);
    if (d->type == MAREY_DEFORMER_BEND) {
        if (!isfinite(d->curvature))
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "bend: curvature is not finite");
        if (d->curvature != 0.0f && d->amount != 0.0f)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                               "bend: give the total angle (amount) or the curvature, not both");
    }
    return MAREY_OK;
}

void mareyi_deform_prepare(const marey_deformer *d, const mareyi_lattice_prep *lattice, mareyi_deform_prep *o)
{
    memset(o, 0, sizeof *o);
    o->type = d->type;
    o->env = d->envelope;
    o->lattice = lattice;
    if (d->type == MAREY_DEFORMER_FFD) return;
    marey_vec3 a = marey_vec3_normalize(d->axis);
    marey_vec3 r = d->ref;
    if (!(marey_vec3_length_sq(r) > 0.0f)) {
        /* The world axis least aligned with a: always far from parallel. */
        float ax = fabsf(a.x), ay = fabsf(a.y), az = fabsf(a.z);
        r = ax <= ay && ax <= az ? marey_vec3_make(1, 0, 0)
                                 : (ay <= az ? marey_vec3_make(0, 1, 0) : marey_vec3_make(0, 0, 1));
    }
    marey_vec3 x = marey_vec3_normalize(marey_vec3_sub(r, marey_vec3_scale(a, marey_vec3_dot(r, a))));
    marey_vec3 y = marey_vec3_cross(a, x);
    float B[9] = {x.x, x.y, x.z, y.x, y.y, y.z, a.x, a.y, a.z};
    memcpy(o->B, B, sizeof B);
    o->c[0] = d->center.x;
    o->c[1] = d->center.y;
    o->c[2] = d->center.z;
    o->z0 = d->z0;
    o->z1 = d->z1;
    o->inv_len = d->z1 > d->z0 ? 1.0f / (d->z1 - d->z0) : 0.0f;
    o->amount = d->amount;
    o->inv_r2 = d->radius > 0.0f ? 1.0f / (d->radius * d->radius) : 1.0f;
    if (d->type == MAREY_DEFORMER_BEND) o->k = d->curvature != 0.0f ? d->curvature : d->amount * o->inv_len;
    if (d->type == MAREY_DEFORMER_SQUASH && d->amount > 0.0f) o->sq = (float)(1.0 / sqrt((double)d->amount));
}

/* ---- dispatch ---------------------------------------------------------------------------- */
/* The AVX2 kernels (deform_avx2.c, ffd_avx2.c) run at the AVX2 SIMD level and above
 * (src/core/cpu.c); a scalar-only build (MAREY_NO_SIMD) has none. */
static bool simd_active(void)
{
#ifndef MAREY_NO_SIMD
    return mareyi_simd_level() >= MAREY_SIMD_AVX2;
#else
    return false;
#endif
}

static void run_kernel(const mareyi_deform_prep *d, const mareyi_span *s, bool simd)
{
    if (d->env == 0.0f) {
        /* Identity: only a copy when out is not the input. */
        if (s->pin != s->pout || (s->nin && s->nin != s->nout)) {
            for (size_t i = 0; i < s->count; i++) {
                memmove(s->pout + i * s->pos, s->pin + i * s->pis, 12);
                if (s->nin) memmove(s->nout + i * s->nos, s->nin + i * s->nis, 12);
            }
        }
        return;
    }
#ifndef MAREY_NO_SIMD
    if (simd) {
        bool done = d->type == MAREY_DEFORMER_FFD ? mareyi_ffd_avx2(d, s) : mareyi_deform_avx2(d, s);
        if (done) return;
    }
#endif
    mareyi_deform_ref(d, s);
}

/* ---- apply ------------------------------------------------------------------------------ */
static marey_result check_stride(size_t stride, const char *what, marey_error *error)
{
    if (stride != 0 && (stride < 12 || stride % 4 != 0))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "%s stride %zu: must be 0 (packed) or a multiple of 4 of at least 12", what, stride);
    return MAREY_OK;
}

static marey_result validate_all(const marey_deformer *deformers, size_t count, const marey_deform_vertices *v,
                                 size_t begin, size_t end, marey_error *error)
{
    if (!v) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "vertices is NULL");
    if (count && !deformers) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "deformers is NULL");
    if (begin > end || end > v->count)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "range [%zu, %zu) is outside the %zu vertices",
                           begin, end, v->count);
    if (v->count && (!v->positions_in || !v->positions_out))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "positions_in or positions_out is NULL");
    if (v->normals_in && !v->normals_out)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "normals_in is set but normals_out is NULL");
    marey_result r;
    if ((r = check_stride(v->positions_in_stride, "positions_in", error)) != MAREY_OK) return r;
    if ((r = check_stride(v->positions_out_stride, "positions_out", error)) != MAREY_OK) return r;
    if ((r = check_stride(v->normals_in_stride, "normals_in", error)) != MAREY_OK) return r;
    if ((r = check_stride(v->normals_out_stride, "normals_out", error)) != MAREY_OK) return r;
    for (size_t i = 0; i < count; i++) {
        if ((r = marey_deformer_validate(&deformers[i], error)) != MAREY_OK) {
            if (error) {
                char msg[MAREY_ERROR_MESSAGE_MAX];
                snprintf(msg, sizeof msg, "deformer %zu: %.400s", i, error->message);
                memcpy(error->message, msg, sizeof msg);
            }
            return r;
        }
    }
    return MAREY_OK;
}

/* Deformers prepared at once; longer stacks go through in groups (still in order). */
#define GROUP 8
/* Vertices per block: small enough that positions and normals of a block stay in L1
 * (512 · 24 bytes = 12 KiB) while the block visits every deformer of the group. */
#define BLOCK 512

static void apply_range(const marey_deformer *deformers, size_t count, const marey_deform_vertices *v,
                        size_t begin, size_t end)
{
    size_t pis = v->positions_in_stride ? v->positions_in_stride : 12;
    size_t pos = v->positions_out_stride ? v->positions_out_stride : 12;
    size_t nis = v->normals_in_stride ? v->normals_in_stride : 12;
    size_t nos = v->normals_out_stride ? v->normals_out_stride : 12;
    bool simd = simd_active();
    if (count == 0) {
        mareyi_deform_prep id;
        memset(&id, 0, sizeof id);
        mareyi_span s = {(const char *)v->positions_in + begin * pis, pis, (char *)v->positions_out + begin * pos, pos,
                         v->normals_in ? (const char *)v->normals_in + begin * nis : NULL, nis,
                         v->normals_in ? (char *)v->normals_out + begin * nos : NULL, nos, end - begin};
        run_kernel(&id, &s, false);
        return;
    }
    mareyi_deform_prep prep[GROUP];
    mareyi_lattice_prep lprep[GROUP];
    for (size_t g0 = 0; g0 < count; g0 += GROUP) {
        size_t gn = count - g0 < GROUP ? count - g0 : GROUP;
        for (size_t i = 0; i < gn; i++) {
            const marey_deformer *d = &deformers[g0 + i];
            if (d->type == MAREY_DEFORMER_FFD) mareyi_lattice_prepare(d->lattice, &lprep[i]);
            mareyi_deform_prepare(d, d->type == MAREY_DEFORMER_FFD ? &lprep[i] : NULL, &prep[i]);
        }
        /* The first group reads the input; later groups work in place on the output. */
        const char *pin = g0 == 0 ? (const char *)v->positions_in : (const char *)v->positions_out;
        const char *nin = g0 == 0 ? (const char *)v->normals_in : (const char *)v->normals_out;
        size_t gpis = g0 == 0 ? pis : pos, gnis = g0 == 0 ? nis : nos;
        for (size_t b = begin; b < end; b += BLOCK) {
            size_t n = end - b < BLOCK ? end - b : BLOCK;
            for (size_t i = 0; i < gn; i++) {
                mareyi_span s;
                s.pin = i == 0 ? pin + b * gpis : (const char *)v->positions_out + b * pos;
                s.pis = i == 0 ? gpis : pos;
                s.pout = (char *)v->positions_out + b * pos;
                s.pos = pos;
                if (v->normals_in) {
                    s.nin = i == 0 ? nin + b * gnis : (const char *)v->normals_out + b * nos;
                    s.nis = i == 0 ? gnis : nos;
                    s.nout = (char *)v->normals_out + b * nos;
                } else {
                    s.nin = NULL;
                    s.nis = 0;
                    s.nout = NULL;
                }
                s.nos = nos;
                s.count = n;
                run_kernel(&prep[i], &s, simd);
            }
        }
    }
}

marey_result marey_deform_apply(const marey_deformer *deformers, size_t count, const marey_deform_vertices *v,
                                size_t begin, size_t end, marey_error *error)
{
    marey_result r = validate_all(deformers, count, v, begin, end, error);
    if (r != MAREY_OK) return r;
    apply_range(deformers, count, v, begin, end);
    return MAREY_OK;
}

typedef struct thread_job {
    const marey_deformer *deformers;
    size_t count;
    const marey_deform_vertices *v;
    size_t begin, end;
} thread_job;

static void *thread_main(void *p)
{
    thread_job *j = p;
    apply_range(j->deformers, j->count, j->v, j->begin, j->end);
    return NULL;
}

#define MAX_THREADS 64

marey_result marey_deform_apply_threaded(const marey_deformer *deformers, size_t count,
                                         const marey_deform_vertices *v, int threads, marey_error *error)
{
    marey_result r = validate_all(deformers, count, v, 0, v ? v->count : 0, error);
    if (r != MAREY_OK) return r;
    if (threads > MAX_THREADS) threads = MAX_THREADS;
    size_t n = v->count;
    /* Below a few thousand vertices a thread costs more than it saves. */
    if (threads <= 1 || n < 4096) {
        apply_range(deformers, count, v, 0, n);
        return MAREY_OK;
    }
    thread_job jobs[MAX_THREADS];
    pthread_t tid[MAX_THREADS];
    bool started[MAX_THREADS];
    for (int t = 0; t < threads; t++) {
        /* Ranges aligned to 64 vertices so no two threads share a cache line of output. */
        size_t b = (n * (size_t)t / (size_t)threads) & ~(size_t)63;
        size_t e = t == threads - 1 ? n : ((n * (size_t)(t + 1) / (size_t)threads) & ~(size_t)63);
        jobs[t] = (thread_job){deformers, count, v, b, e};
    }
    for (int t = 1; t < threads; t++) started[t] = pthread_create(&tid[t], NULL, thread_main, &jobs[t]) == 0;
    thread_main(&jobs[0]);
    for (int t = 1; t < threads; t++) {
        if (started[t])
            pthread_join(tid[t], NULL);
        else
            thread_main(&jobs[t]); /* could not start a thread: do its share here */
    }
    return MAREY_OK;
}

marey_vec3 marey_deformer_eval(const marey_deformer *d, marey_vec3 p, marey_mat3 *jacobian)
{
    mareyi_lattice_prep L;
    mareyi_deform_prep prep;
    if (d->type == MAREY_DEFORMER_FFD) mareyi_lattice_prepare(d->lattice, &L);
    mareyi_deform_prepare(d, d->type == MAREY_DEFORMER_FFD ? &L : NULL, &prep);
    float in[3] = {p.x, p.y, p.z}, o[3];
    float *J = jacobian ? jacobian->m : NULL;
    if (d->type == MAREY_DEFORMER_FFD)
        mareyi_ffd_point_ref(&L, prep.env, in, o, J);
    else
        mareyi_deform_point_ref(&prep, in, o, J);
    return marey_vec3_make(o[0], o[1], o[2]);
}

/* ---- the stack ----------------------------------------------------------------------------- */
static marey_result eval_scalar(const marey_curve *c, float t, const char *what, size_t i, float *out,
                                marey_error *error)
{
    if (!c) return MAREY_OK;
    marey_result r = marey_curve_validate(c, error);
    if (r == MAREY_OK && c->dim != 1)
        r = mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "curve has %u components, need 1", c->dim);
    if (r != MAREY_OK) {
        if (error) {
            char msg[MAREY_ERROR_MESSAGE_MAX];
            snprintf(msg, sizeof msg, "stack entry %zu, %s curve: %.400s", i, what, error->message);
            memcpy(error->message, msg, sizeof msg);
        }
        return r;
    }
    marey_curve_eval(c, t, NULL, out, NULL);
    return MAREY_OK;
}

marey_result marey_deform_stack_eval(const marey_deform_stack_entry *entries, size_t count, float t,
                                     marey_deformer *out, marey_error *error)
{
    if (count && (!entries || !out)) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "entries or out is NULL");
    for (size_t i = 0; i < count; i++) {
        const marey_deform_stack_entry *e = &entries[i];
        marey_deformer d = e->deformer;
        marey_result r;
        if ((r = eval_scalar(e->amount, t, "amount", i, &d.amount, error)) != MAREY_OK) return r;
        if ((r = eval_scalar(e->envelope, t, "envelope", i, &d.envelope, error)) != MAREY_OK) return r;
        if ((r = eval_scalar(e->z0, t, "z0", i, &d.z0, error)) != MAREY_OK) return r;
        if ((r = eval_scalar(e->z1, t, "z1", i, &d.z1, error)) != MAREY_OK) return r;
        if (e->envelope) d.envelope = marey_clampf(d.envelope, 0.0f, 1.0f);
        out[i] = d;
    }
    return MAREY_OK;
}

/* ---- fold check ---------------------------------------------------------------------------- */
static void tri_normal(const char *base, size_t stride, const uint32_t *t, double n[3])
{
    const float *a = (const float *)(const void *)(base + t[0] * stride);
    const float *b = (const float *)(const void *)(base + t[1] * stride);
    const float *c = (const float *)(const void *)(base + t[2] * stride);
    double u[3] = {(double)b[0] - a[0], (double)b[1] - a[1], (double)b[2] - a[2]};
    double w[3] = {(double)c[0] - a[0], (double)c[1] - a[1], (double)c[2] - a[2]};
    n[0] = u[1] * w[2] - u[2] * w[1];
    n[1] = u[2] * w[0] - u[0] * w[2];
    n[2] = u[0] * w[1] - u[1] * w[0];
}

marey_result marey_deform_check_folds(const float *original, size_t original_stride, const float *deformed,
                                      size_t deformed_stride, size_t vertex_count, const uint32_t *indices,
                                      size_t triangle_count, marey_fold_report *report, marey_error *error)
{
    if (!report) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "report is NULL");
    memset(report, 0, sizeof *report);
    if (triangle_count && (!original || !deformed || !indices))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "original, deformed or indices is NULL");
    marey_result r;
    if ((r = check_stride(original_stride, "original", error)) != MAREY_OK) return r;
    if ((r = check_stride(deformed_stride, "deformed", error)) != MAREY_OK) return r;
    size_t os = original_stride ? original_stride : 12, ds = deformed_stride ? deformed_stride : 12;
    for (size_t t = 0; t < 3 * triangle_count; t++)
        if (indices[t] >= vertex_count)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "triangle %zu: index %u is outside the %zu vertices",
                               t / 3, indices[t], vertex_count);
    for (size_t t = 0; t < triangle_count; t++) {
        double n0[3], n1[3];
        tri_normal((const char *)original, os, indices + 3 * t, n0);
        tri_normal((const char *)deformed, ds, indices + 3 * t, n1);
        double l0 = n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2];
        double l1 = n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2];
        double dot = n0[0] * n1[0] + n0[1] * n1[1] + n0[2] * n1[2];
        if (l0 == 0.0 || l1 == 0.0)
            report->degenerate++;
        else if (dot < 0.0)
            report->folded++;
    }
    report->triangles = triangle_count;
    return MAREY_OK;
}

marey_result marey_deform_check_folds_stack(const marey_deformer *deformers, size_t count, const float *original,
                                            size_t original_stride, const float *deformed, size_t deformed_stride,
                                            size_t vertex_count, const uint32_t *indices, size_t triangle_count,
                                            marey_fold_report *report, marey_error *error)
{
    marey_result r = marey_deform_check_folds(original, original_stride, deformed, deformed_stride, vertex_count,
                                              indices, triangle_count, report, error);
    if (r != MAREY_OK) return r;
    if (count && !deformers) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "deformers is NULL");
    for (size_t i = 0; i < count; i++)
        if ((r = marey_deformer_validate(&deformers[i], error)) != MAREY_OK) return r;
    memset(report, 0, sizeof *report);
    report->triangles = triangle_count;
    size_t os = original_stride ? original_stride : 12, ds = deformed_stride ? deformed_stride : 12;
    for (size_t t = 0; t < triangle_count; t++) {
        const uint32_t *tri = indices + 3 * t;
        double n0[3], n1[3];
        tri_normal((const char *)original, os, tri, n0);
        tri_normal((const char *)deformed, ds, tri, n1);
        double l0 = n0[0] * n0[0] + n0[1] * n0[1] + n0[2] * n0[2];
        double l1 = n1[0] * n1[0] + n1[1] * n1[1] + n1[2] * n1[2];
        if (l0 == 0.0 || l1 == 0.0) {
            report->degenerate++;
            continue;
        }
        /* The expected normal: the original one moved by the stack's Jacobian at the
         * centroid (chain rule through the stack), sign(det J) cof(J) n. */
        marey_vec3 c = marey_vec3_make(0, 0, 0);
        for (int k = 0; k < 3; k++) {
            const float *v = (const float *)(const void *)((const char *)original + tri[k] * os);
            c = marey_vec3_add(c, marey_vec3_make(v[0] / 3.0f, v[1] / 3.0f, v[2] / 3.0f));
        }
        float n[3] = {(float)n0[0], (float)n0[1], (float)n0[2]};
        double sc = 1.0 / sqrt(l0);
        for (int k = 0; k < 3; k++) n[k] = (float)(n0[k] * sc);
        for (size_t i = 0; i < count; i++) {
            marey_mat3 J;
            marey_vec3 next = marey_deformer_eval(&deformers[i], c, &J);
            float m[3];
            mareyi_transform_normal(J.m, n, m);
            memcpy(n, m, sizeof n);
            c = next;
        }
        if (n[0] * n1[0] + n[1] * n1[1] + n[2] * n1[2] < 0.0) report->folded++;
    }
    return MAREY_OK;
}
