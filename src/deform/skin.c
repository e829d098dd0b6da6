/* Skinning: validation, kernel dispatch, the DQS palette, weight tools and the thread
 * pool. The kernels themselves are in skin_ref.c (scalar reference), skin_avx2.c and
 * skin_avx512.c. */
#include "cpu.h"
#include "internal.h"
#include "skin_internal.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>

const char *marey_skinning_method_name(marey_skinning_method method)
{
    switch (method) {
    case MAREY_SKINNING_LBS: return "lbs";
    case MAREY_SKINNING_DQS: return "dqs";
    default: return NULL;
    }
}

bool marey_skinning_method_parse(const char *name, marey_skinning_method *out)
{
    if (!name || !out) return false;
    if (!strcmp(name, "lbs")) *out = MAREY_SKINNING_LBS;
    else if (!strcmp(name, "dqs")) *out = MAREY_SKINNING_DQS;
    else return false;
    return true;
}

marey_result marey_skin_validate(const marey_skin_job *job, marey_skinning_method method,
                                 bool check_indices, marey_error *error)
{
    if (!job) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "skin job is NULL");
    if (job->influence_count < 1 || job->influence_count > MAREY_SKIN_MAX_INFLUENCES)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "influence_count %u is not in 1..%d", job->influence_count,
                           MAREY_SKIN_MAX_INFLUENCES);
    if (job->vertex_count && (!job->joints || !job->weights))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "joints or weights are NULL");
    if (job->weight_format > MAREY_WEIGHTS_UNORM8)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "unknown weight format %d",
                           (int)job->weight_format);
    if (job->joint_count == 0)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "the palette is empty");
    if (method == MAREY_SKINNING_LBS && !job->matrices)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "LBS needs job->matrices");
    if (method == MAREY_SKINNING_DQS && !job->dualquats)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "DQS needs job->dualquats");
    if (job->normals > MAREY_SKIN_NORMALS_RIGID_UNNORMALIZED)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "unknown normal path %d", (int)job->normals);
    if (method != MAREY_SKINNING_LBS && method != MAREY_SKINNING_DQS)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "unknown skinning method %d",
                           (int)method);
    if (job->vertex_count && (!job->in_positions || !job->out_positions))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "positions in and out are required");
    struct { size_t stride, min; const char *name; const void *p; } s[] = {
        {job->in_position_stride, 12, "in_position_stride", job->in_positions},
        {job->in_normal_stride, 12, "in_normal_stride", job->in_normals},
        {job->in_tangent_stride, 16, "in_tangent_stride", job->in_tangents},
        {job->out_position_stride, 12, "out_position_stride", job->out_positions},
        {job->out_normal_stride, 12, "out_normal_stride", job->out_normals},
        {job->out_tangent_stride, 16, "out_tangent_stride", job->out_tangents},
    };
    for (size_t i = 0; i < sizeof s / sizeof s[0]; i++)
        if (s[i].p && s[i].stride && s[i].stride < s[i].min)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "%s %zu is below %zu bytes",
                               s[i].name, s[i].stride, s[i].min);
    if (check_indices) {
        size_t n = (size_t)job->vertex_count * job->influence_count;
        for (size_t i = 0; i < n; i++)
            if (job->joints[i] >= job->joint_count)
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                   "vertex %zu influence %zu: joint %u >= palette size %u",
                                   i / job->influence_count, i % job->influence_count,
                                   job->joints[i], job->joint_count);
    }
    return MAREY_OK;
}

/* ---- the rigid-palette test ------------------------------------------------------------ */

bool marey_skin_palette_rigid(const marey_mat4 *matrices, uint32_t count)
{
    if (!matrices || count == 0) return false;
    const float tau = MAREY_SKIN_RIGID_TOLERANCE;
    for (uint32_t j = 0; j < count; j++) {
        const float *a = matrices[j].m, *b = a + 4, *c = a + 8; /* the columns of L_j */
        float aa = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
        float bb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
        float cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
        float ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        float ac = a[0] * c[0] + a[1] * c[1] + a[2] * c[2];
        float bc = b[0] * c[0] + b[1] * c[1] + b[2] * c[2];
        float s2 = (aa + bb + cc) * (1.0f / 3.0f);
        /* NaN fails every comparison below, so it is never rigid */
        if (!(s2 > 1e-30f && s2 < 1e30f)) return false;
        float t = tau * s2;
        if (!(fabsf(aa - s2) <= t && fabsf(bb - s2) <= t && fabsf(cc - s2) <= t && fabsf(ab) <= t &&
              fabsf(ac) <= t && fabsf(bc) <= t))
            return false;
        float det = a[0] * (b[1] * c[2] - b[2] * c[1]) + a[1] * (b[2] * c[0] - b[0] * c[2]) +
                    a[2] * (b[0] * c[1] - b[1] * c[0]);
        if (!(det > 0.0f)) return false; /* a mirror */
    }
    return true;
}

marey_skin_normals marey_skin_lbs_normal_path(const marey_skin_job *job)
{
    if (!job || job->normals == MAREY_SKIN_NORMALS_COFACTOR ||
        job->normals > MAREY_SKIN_NORMALS_RIGID_UNNORMALIZED)
        return MAREY_SKIN_NORMALS_COFACTOR;
    return marey_skin_palette_rigid(job->matrices, job->joint_count) ? job->normals
                                                                     : MAREY_SKIN_NORMALS_COFACTOR;
}

/* The path of one call: the palette is tested only when normals are skinned. */
static marey_skin_normals lbs_path(const marey_skin_job *job)
{
    if (job->normals == MAREY_SKIN_NORMALS_COFACTOR || !job->in_normals || !job->out_normals)
        return MAREY_SKIN_NORMALS_COFACTOR;
    return marey_skin_lbs_normal_path(job);
}

/* ---- dispatch ------------------------------------------------------------------------- */
/* The process-wide SIMD level (src/core/cpu.c) picks the kernel on every call. A scalar-
 * only build (MAREY_NO_SIMD) has no SIMD kernels to name. */

void marey_skin_lbs(const marey_skin_job *job, uint32_t begin, uint32_t end)
{
    if (!job) return;
    if (end > job->vertex_count) end = job->vertex_count;
    if (begin >= end) return;
    const marey_skin_normals path = lbs_path(job);
    switch (mareyi_simd_level()) {
#ifndef MAREY_NO_SIMD
    case MAREY_SIMD_AVX512: mareyi_skin_lbs_avx512(job, begin, end, path); break;
    case MAREY_SIMD_AVX2: mareyi_skin_lbs_avx2(job, begin, end, path); break;
#endif
    default: mareyi_skin_lbs_scalar_path(job, begin, end, path); break;
    }
}

void marey_skin_dqs(const marey_skin_job *job, uint32_t begin, uint32_t end)
{
    if (!job) return;
    if (end > job->vertex_count) end = job->vertex_count;
    if (begin >= end) return;
    switch (mareyi_simd_level()) {
#ifndef MAREY_NO_SIMD
    case MAREY_SIMD_AVX512: mareyi_skin_dqs_avx512(job, begin, end); break;
    case MAREY_SIMD_AVX2: mareyi_skin_dqs_avx2(job, begin, end); break;
#endif
    default: mareyi_skin_dqs_scalar(job, begin, end); break;
    }
}

void marey_skin_run(const marey_skin_job *job, marey_skinning_method method, uint32_t begin,
                    uint32_t end)
{
    if (method == MAREY_SKINNING_DQS) marey_skin_dqs(job, begin, end);
    else marey_skin_lbs(job, begin, end);
}

void marey_skin_lbs_reference(const marey_skin_job *job, uint32_t begin, uint32_t end)
{
    if (!job) return;
    if (end > job->vertex_count) end = job->vertex_count;
    if (begin < end) mareyi_skin_lbs_scalar_path(job, begin, end, lbs_path(job));
}

void marey_skin_dqs_reference(const marey_skin_job *job, uint32_t begin, uint32_t end)
{
    if (!job) return;
    if (end > job->vertex_count) end = job->vertex_count;
    if (begin < end) mareyi_skin_dqs_scalar(job, begin, end);
}

/* ---- DQS palette ------------------------------------------------------------------------ */

bool marey_skin_dualquats_from_matrices(const marey_mat4 *matrices, uint32_t count,
                                        marey_dualquat *dualquats, marey_mat3 *stretch)
{
    bool stretched = false;
    marey_quat prev = marey_quat_identity();
    for (uint32_t j = 0; j < count; j++) {
        marey_mat3 L = marey_mat4_to_mat3(matrices[j]);
        /* Polar decomposition L = R U: R the nearest rotation (Higham's iteration), U = Rᵀ L
         * the stretch in bind space. R U reproduces L exactly up to rounding. */
        marey_mat3 R = marey_mat3_orthonormalize(L);
        marey_mat3 U = marey_mat3_mul(marey_mat3_transpose(R), L);
        marey_quat q = marey_quat_from_mat3(R);
        if (marey_quat_dot(q, prev) < 0.0f) q = marey_quat_negate(q);
        prev = q;
        marey_vec3 t = marey_vec3_make(matrices[j].m[12], matrices[j].m[13], matrices[j].m[14]);
        dualquats[j] = marey_dualquat_from_rt(q, t);
        float dev = 0.0f, scale = 0.0f;
        for (int e = 0; e < 9; e++) {
            float id = (e % 4 == 0) ? 1.0f : 0.0f;
            dev = fmaxf(dev, fabsf(U.m[e] - id));
            scale = fmaxf(scale, fabsf(L.m[e]));
        }
        /* 1e-5: a few float ulps of a rotation's entries survive the decomposition of a
         * rigid matrix; anything larger is real scale or shear. */
        if (dev > 1e-5f) stretched = true;
        if (stretch) stretch[j] = U;
    }
    return stretched;
}

/* ---- weight tools ------------------------------------------------------------------------ */

static void report_reset(marey_weight_report *r)
{
    if (r) memset(r, 0, sizeof *r);
}

/* Compares a vertex's weights before and after a step and updates the report. */
static void report_vertex(marey_weight_report *r, const float *before, const float *after,
                          uint32_t n)
{
    if (!r) return;
    bool changed = false;
    for (uint32_t k = 0; k < n; k++) {
        float d = fabsf(after[k] - before[k]);
        if (after[k] != before[k]) {
            changed = true;
            r->weights_changed++;
        }
        if (d > r->max_change) r->max_change = d;
    }
    if (changed) r->vertices_changed++;
}

/* Normalises one vertex; returns true when its sum was zero. */
static bool normalize_vertex(float *w, uint32_t n)
{
    float sum = 0.0f;
    for (uint32_t k = 0; k < n; k++) {
        if (!(w[k] > 0.0f)) w[k] = 0.0f; /* negatives and NaN */
        sum += w[k];
    }
    if (!(sum > 0.0f) || !isfinite(sum)) {
        for (uint32_t k = 0; k < n; k++) w[k] = k == 0 ? 1.0f : 0.0f;
        return true;
    }
    float inv = 1.0f / sum;
    for (uint32_t k = 0; k < n; k++) w[k] *= inv;
    return false;
}

/* The weight tools' shared argument check. Their per-vertex copies live on the stack,
 * sized for MAREY_SKIN_MAX_INFLUENCES, so a larger count is refused (LIMIT) rather than
 * skipped. */
static marey_result check_weights(const void *other, const float *weights,
                                  uint32_t influence_count)
{
    if (!weights || !other || !influence_count) return MAREY_ERROR_INVALID_ARGUMENT;
    if (influence_count > MAREY_SKIN_MAX_INFLUENCES) return MAREY_ERROR_LIMIT;
    return MAREY_OK;
}

marey_result marey_skin_weights_normalize(float *weights, uint32_t vertex_count,
                                          uint32_t influence_count, marey_weight_report *report)
{
    report_reset(report);
    marey_result r = check_weights(weights, weights, influence_count);
    if (r != MAREY_OK) return r;
    for (uint32_t v = 0; v < vertex_count; v++) {
        float *w = weights + (size_t)v * influence_count, before[MAREY_SKIN_MAX_INFLUENCES];
        memcpy(before, w, influence_count * sizeof(float));
        if (normalize_vertex(w, influence_count) && report) report->zero_sum_vertices++;
        report_vertex(report, before, w, influence_count);
    }
    return MAREY_OK;
}

marey_result marey_skin_weights_prune(float *weights, uint32_t vertex_count,
                                      uint32_t influence_count, float threshold,
                                      marey_weight_report *report)
{
    report_reset(report);
    marey_result r = check_weights(weights, weights, influence_count);
    if (r != MAREY_OK) return r;
    for (uint32_t v = 0; v < vertex_count; v++) {
        float *w = weights + (size_t)v * influence_count, before[MAREY_SKIN_MAX_INFLUENCES];
        memcpy(before, w, influence_count * sizeof(float));
        uint32_t dom = mareyi_skin_dominant(w, influence_count);
        for (uint32_t k = 0; k < influence_count; k++)
            if (k != dom && w[k] != 0.0f && w[k] < threshold) {
                w[k] = 0.0f;
                if (report) report->weights_removed++;
            }
        if (normalize_vertex(w, influence_count) && report) report->zero_sum_vertices++;
        report_vertex(report, before, w, influence_count);
    }
    return MAREY_OK;
}

marey_result marey_skin_weights_keep_largest(uint16_t *joints, float *weights,
                                             uint32_t vertex_count, uint32_t influence_count,
                                             uint32_t k, marey_weight_report *report)
{
    report_reset(report);
    marey_result r = check_weights(joints, weights, influence_count);
    if (r != MAREY_OK) return r;
    if (k == 0) k = 1;
    for (uint32_t v = 0; v < vertex_count; v++) {
        float *w = weights + (size_t)v * influence_count, before[MAREY_SKIN_MAX_INFLUENCES];
        uint16_t *j = joints + (size_t)v * influence_count;
        memcpy(before, w, influence_count * sizeof(float));
        /* Insertion sort by decreasing weight (stable: equal weights keep their order);
         * from[p] is the old slot of sorted slot p. */
        float sw[MAREY_SKIN_MAX_INFLUENCES];
        uint16_t sj[MAREY_SKIN_MAX_INFLUENCES];
        uint32_t from[MAREY_SKIN_MAX_INFLUENCES];
        for (uint32_t i = 0; i < influence_count; i++) {
            uint32_t p = i;
            while (p > 0 && sw[p - 1] < w[i]) {
                sw[p] = sw[p - 1];
                sj[p] = sj[p - 1];
                from[p] = from[p - 1];
                p--;
            }
            sw[p] = w[i];
            sj[p] = j[i];
            from[p] = i;
        }
        for (uint32_t i = 0; i < influence_count; i++) {
            bool keep = i < k;
            if (!keep && sw[i] != 0.0f && report) report->weights_removed++;
            w[i] = keep ? sw[i] : 0.0f;
            j[i] = keep ? sj[i] : 0;
        }
        if (normalize_vertex(w, influence_count) && report) report->zero_sum_vertices++;
        /* Report per (old slot, joint): moving a weight to another slot is not a change. */
        if (report) {
            float after[MAREY_SKIN_MAX_INFLUENCES];
            for (uint32_t p = 0; p < influence_count; p++) after[from[p]] = p < k ? w[p] : 0.0f;
            report_vertex(report, before, after, influence_count);
        }
    }
    return MAREY_OK;
}

marey_result marey_skin_weights_quantize(const float *weights, uint32_t vertex_count,
                                         uint32_t influence_count, uint32_t bits, void *out,
                                         marey_weight_report *report)
{
    report_reset(report);
    if (bits != 8 && bits != 16) return MAREY_ERROR_INVALID_ARGUMENT;
    marey_result r = check_weights(out, weights, influence_count);
    if (r != MAREY_OK) return r;
    const double scale = bits == 8 ? 255.0 : 65535.0;
    const uint32_t n = influence_count;
    for (uint32_t v = 0; v < vertex_count; v++) {
        const float *w = weights + (size_t)v * n;
        uint32_t q[MAREY_SKIN_MAX_INFLUENCES];
        double rem[MAREY_SKIN_MAX_INFLUENCES], sum = 0.0;
        int64_t total = 0;
        for (uint32_t k = 0; k < n; k++) {
            double x = w[k] > 0.0f ? (double)w[k] * scale : 0.0;
            if (x > scale) x = scale;
            double f = floor(x);
            q[k] = (uint32_t)f;
            rem[k] = x - f;
            total += q[k];
            sum += w[k] > 0.0f ? (double)w[k] : 0.0;
        }
        /* Units to hand out so that Σ q = round(Σ w · scale) (= scale for normalised input). */
        int64_t target = (int64_t)floor(sum * scale + 0.5);
        if (target > (int64_t)scale) target = (int64_t)scale;
        int64_t missing = target - total;
        while (missing > 0) {
            uint32_t best = 0;
            for (uint32_t k = 1; k < n; k++)
                if (rem[k] > rem[best]) best = k;
            if (rem[best] < 0.0) break;
            q[best]++;
            rem[best] = -1.0; /* each weight gets at most one extra unit */
            missing--;
        }
        double qsum = 0.0;
        bool changed = false;
        for (uint32_t k = 0; k < n; k++) {
            double back = q[k] / scale;
            float d = (float)fabs(back - (double)w[k]);
            if (report && d > report->max_change) report->max_change = d;
            if ((float)back != w[k]) {
                changed = true;
                if (report) report->weights_changed++;
            }
            qsum += back;
            if (bits == 8) ((uint8_t *)out)[(size_t)v * n + k] = (uint8_t)q[k];
            else ((uint16_t *)out)[(size_t)v * n + k] = (uint16_t)q[k];
        }
        if (report) {
            if (changed) report->vertices_changed++;
            float se = (float)fabs(qsum - sum);
            if (se > report->max_sum_error) report->max_sum_error = se;
        }
    }
    return MAREY_OK;
}

/* ---- thread pool ---------------------------------------------------------------------------- */

struct marey_skin_pool {
    marey_allocator allocator;
    uint32_t thread_count; /* including the caller */
    pthread_t *threads;
    size_t threads_size; /* bytes of the worker block */
    pthread_mutex_t mutex;
    pthread_cond_t wake, done;
    uint64_t generation; /* bumped per run */
    uint32_t min_work;   /* vertices × influences per thread before another one is woken */
    uint32_t active;     /* threads of the current run (workers past it sit it out) */
    uint32_t pending;    /* workers still busy with this generation */
    bool quit;
    /* the current run */
    const marey_skin_job *job;
    marey_skinning_method method;
    uint32_t begin, end;
};

typedef struct pool_worker_arg {
    marey_skin_pool *pool;
    uint32_t index; /* 1..thread_count-1 (0 is the caller) */
} pool_worker_arg;

static void pool_chunk(const marey_skin_pool *p, uint32_t index, uint32_t *b, uint32_t *e)
{
    uint64_t n = p->end - p->begin;
    /* Chunk boundaries on multiples of 16 vertices so SIMD blocks (8 or 16) are not split. */
    uint64_t per = (n + p->active - 1) / p->active;
    per = (per + 15) & ~(uint64_t)15;
    uint64_t lo = p->begin + per * index, hi = lo + per;
    if (lo > p->end) lo = p->end;
    if (hi > p->end) hi = p->end;
    *b = (uint32_t)lo;
    *e = (uint32_t)hi;
}

static void *pool_main(void *arg_)
{
    pool_worker_arg *arg = arg_;
    marey_skin_pool *p = arg->pool;
    uint64_t seen = 0;
    pthread_mutex_lock(&p->mutex);
    for (;;) {
        while (!p->quit && p->generation == seen) pthread_cond_wait(&p->wake, &p->mutex);
        if (p->quit) break;
        seen = p->generation;
        if (arg->index >= p->active) continue; /* a small run: not this worker's */
        uint32_t b, e;
        pool_chunk(p, arg->index, &b, &e);
        pthread_mutex_unlock(&p->mutex);
        if (b < e) marey_skin_run(p->job, p->method, b, e);
        pthread_mutex_lock(&p->mutex);
        if (--p->pending == 0) pthread_cond_signal(&p->done);
    }
    pthread_mutex_unlock(&p->mutex);
    return NULL;
}

/* ---- vertex order --------------------------------------------------------------------- */

marey_result marey_skin_influences_sort_by_joint(uint16_t *joints, float *weights, uint32_t vertex_count,
                                                 uint32_t influence_count)
{
    marey_result r = check_weights(joints, weights, influence_count);
    if (r != MAREY_OK) return r;
    for (uint32_t v = 0; v < vertex_count; v++) {
        uint16_t *j = joints + (size_t)v * influence_count;
        float *w = weights + (size_t)v * influence_count;
        /* insertion sort by increasing joint, stable (C ≤ 32) */
        for (uint32_t i = 1; i < influence_count; i++) {
            uint16_t jj = j[i];
            float ww = w[i];
            uint32_t p = i;
            while (p > 0 && j[p - 1] > jj) {
                j[p] = j[p - 1];
                w[p] = w[p - 1];
                p--;
            }
            j[p] = jj;
            w[p] = ww;
        }
    }
    return MAREY_OK;
}

/* The joints of vertex a before those of vertex b, slot by slot. */
static int tuple_cmp(const uint16_t *joints, uint32_t C, uint32_t a, uint32_t b)
{
    const uint16_t *x = joints + (size_t)a * C, *y = joints + (size_t)b * C;
    for (uint32_t k = 0; k < C; k++)
        if (x[k] != y[k]) return x[k] < y[k] ? -1 : 1;
    return 0;
}

marey_result marey_skin_order_by_joints(const uint16_t *joints, uint32_t vertex_count, uint32_t influence_count,
                                        const marey_allocator *allocator, uint32_t *order, marey_error *error)
{
    if (!joints || !order) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "joints or order is NULL");
    if (!influence_count || influence_count > MAREY_SKIN_MAX_INFLUENCES)
        return mareyi_fail(error, influence_count ? MAREY_ERROR_LIMIT : MAREY_ERROR_INVALID_ARGUMENT,
                           "%u influences per vertex (1 to %u)", influence_count, MAREY_SKIN_MAX_INFLUENCES);
    const size_t bytes = (size_t)vertex_count * sizeof(uint32_t);
    uint32_t *tmp = vertex_count > 1 ? marey_alloc(allocator, bytes) : NULL;
    if (vertex_count > 1 && !tmp)
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "no memory to order %u vertices", vertex_count);
    for (uint32_t i = 0; i < vertex_count; i++) order[i] = i;
    /* Bottom-up merge sort of the indices: stable, O(n log n) compares, one scratch array. */
    uint32_t *src = order, *dst = tmp;
    for (size_t width = 1; width < vertex_count; width *= 2) {
        for (size_t lo = 0; lo < vertex_count; lo += 2 * width) {
            size_t mid = lo + width < vertex_count ? lo + width : vertex_count;
            size_t hi = lo + 2 * width < vertex_count ? lo + 2 * width : vertex_count;
            size_t a = lo, b = mid, o = lo;
            while (a < mid && b < hi)
                dst[o++] = tuple_cmp(joints, influence_count, src[b], src[a]) < 0 ? src[b++] : src[a++];
            while (a < mid) dst[o++] = src[a++];
            while (b < hi) dst[o++] = src[b++];
        }
        uint32_t *t = src;
        src = dst;
        dst = t;
    }
    if (src != order) memcpy(order, src, bytes);
    marey_free(allocator, tmp, bytes);
    return MAREY_OK;
}

marey_result marey_skin_order_invert(const uint32_t *order, uint32_t vertex_count, uint32_t *inverse)
{
    if (!order || !inverse || order == inverse) return MAREY_ERROR_INVALID_ARGUMENT;
    for (uint32_t i = 0; i < vertex_count; i++) inverse[i] = UINT32_MAX;
    for (uint32_t i = 0; i < vertex_count; i++) {
        if (order[i] >= vertex_count || inverse[order[i]] != UINT32_MAX) return MAREY_ERROR_INVALID_ARGUMENT;
        inverse[order[i]] = i;
    }
    return MAREY_OK;
}

marey_result marey_skin_order_apply(const uint32_t *order, uint32_t vertex_count, const void *src,
                                    size_t src_stride, size_t element_size, void *dst, size_t dst_stride)
{
    if (!order || !src || !dst || src == dst || !element_size) return MAREY_ERROR_INVALID_ARGUMENT;
    if (!src_stride) src_stride = element_size;
    if (!dst_stride) dst_stride = element_size;
    if (src_stride < element_size || dst_stride < element_size) return MAREY_ERROR_INVALID_ARGUMENT;
    for (uint32_t i = 0; i < vertex_count; i++)
        if (order[i] >= vertex_count) return MAREY_ERROR_INVALID_ARGUMENT;
    for (uint32_t i = 0; i < vertex_count; i++)
        memcpy((char *)dst + (size_t)i * dst_stride, (const char *)src + (size_t)order[i] * src_stride, element_size);
    return MAREY_OK;
}

uint32_t marey_skin_shared_joint_blocks(const uint16_t *joints, uint32_t vertex_count, uint32_t influence_count,
                                        uint32_t block)
{
    if (!joints || !influence_count || !block) return 0;
    uint32_t n = 0;
    for (size_t v = 0; v + block <= vertex_count; v += block) {
        const uint16_t *j = joints + v * influence_count;
        if (!memcmp(j, j + influence_count, (size_t)(block - 1) * influence_count * sizeof *j)) n++;
    }
    return n;
}

uint32_t marey_skin_block_vertices(void)
{
    switch (mareyi_simd_level()) {
    case MAREY_SIMD_AVX512: return 16;
    case MAREY_SIMD_AVX2: return 8;
    default: return 1;
    }
}

marey_result marey_skin_pool_create(uint32_t thread_count, const marey_allocator *allocator,
                                    marey_skin_pool **out, marey_error *error)
{
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out is NULL");
    *out = NULL;
    if (thread_count == 0) thread_count = 1;
    if (thread_count > 256)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "%u threads is too many", thread_count);
    marey_skin_pool *p = marey_alloc(allocator, sizeof *p);
    size_t extra = (thread_count - 1) * (sizeof(pthread_t) + sizeof(pool_worker_arg));
    void *mem = extra ? marey_alloc(allocator, extra) : NULL;
    if (!p || (extra && !mem)) {
        marey_free(allocator, p, sizeof *p);
        marey_free(allocator, mem, extra);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "no memory for the skinning pool");
    }
    memset(p, 0, sizeof *p);
    if (allocator) p->allocator = *allocator;
    p->thread_count = thread_count;
    p->min_work = MAREY_SKIN_POOL_MIN_WORK;
    p->threads = mem;
    p->threads_size = extra;
    pool_worker_arg *args = (pool_worker_arg *)(void *)((char *)mem + (thread_count - 1) * sizeof(pthread_t));
    pthread_mutex_init(&p->mutex, NULL);
    pthread_cond_init(&p->wake, NULL);
    pthread_cond_init(&p->done, NULL);
    for (uint32_t i = 1; i < thread_count; i++) {
        args[i - 1].pool = p;
        args[i - 1].index = i;
        if (pthread_create(&p->threads[i - 1], NULL, pool_main, &args[i - 1]) != 0) {
            p->thread_count = i; /* the ones started so far */
            marey_skin_pool_destroy(p);
            return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "could not start thread %u", i);
        }
    }
    *out = p;
    return MAREY_OK;
}

void marey_skin_pool_destroy(marey_skin_pool *p)
{
    if (!p) return;
    pthread_mutex_lock(&p->mutex);
    p->quit = true;
    pthread_cond_broadcast(&p->wake);
    pthread_mutex_unlock(&p->mutex);
    for (uint32_t i = 1; i < p->thread_count; i++) pthread_join(p->threads[i - 1], NULL);
    pthread_mutex_destroy(&p->mutex);
    pthread_cond_destroy(&p->wake);
    pthread_cond_destroy(&p->done);
    marey_allocator a = p->allocator;
    marey_free(&a, p->threads, p->threads_size);
    marey_free(&a, p, sizeof *p);
}

uint32_t marey_skin_pool_thread_count(const marey_skin_pool *pool) { return pool ? pool->thread_count : 0; }

void marey_skin_pool_set_min_work(marey_skin_pool *pool, uint32_t min_work)
{
    if (pool) pool->min_work = min_work ? min_work : MAREY_SKIN_POOL_MIN_WORK;
}

uint32_t marey_skin_pool_threads_for(const marey_skin_pool *pool, uint32_t vertices, uint32_t influences)
{
    if (!pool) return 0;
    uint64_t work = (uint64_t)vertices * (influences ? influences : 1);
    uint64_t t = work / pool->min_work;
    if (t > pool->thread_count) t = pool->thread_count;
    return t ? (uint32_t)t : 1;
}

void marey_skin_pool_run(marey_skin_pool *p, const marey_skin_job *job, marey_skinning_method method,
                         uint32_t begin, uint32_t end)
{
    if (!p || !job) return;
    if (end > job->vertex_count) end = job->vertex_count;
    if (begin >= end) return;
    /* min_work is not written by runs, only by its setter, which the caller orders */
    const uint32_t active = marey_skin_pool_threads_for(p, end - begin, job->influence_count);
    if (active == 1) {
        marey_skin_run(job, method, begin, end);
        return;
    }
    pthread_mutex_lock(&p->mutex);
    p->job = job;
    p->method = method;
    p->begin = begin;
    p->end = end;
    p->active = active;
    p->pending = active - 1;
    p->generation++;
    pthread_cond_broadcast(&p->wake);
    pthread_mutex_unlock(&p->mutex);
    uint32_t b, e;
    pool_chunk(p, 0, &b, &e);
    if (b < e) marey_skin_run(job, method, b, e);
    pthread_mutex_lock(&p->mutex);
    while (p->pending > 0) pthread_cond_wait(&p->done, &p->mutex);
    pthread_mutex_unlock(&p->mutex);
}
