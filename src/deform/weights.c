/* Automatic skinning weights: bones from a skeleton, validation, the Euclidean method,
 * nearest visible bones (shared by heat and geodesic), and the post-processing (per-joint
 * sum, k largest, prune, normalise). See marey/weights.h for the formulas. */
#include "internal.h"
#include "weights_internal.h"

#include "marey/skin.h"

#include <float.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h> /* qsort */
#include <string.h>
#include <time.h>

double mareyi_weights_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static const char *const method_names[MAREY_WEIGHTS_METHOD_COUNT] = {"euclid", "heat", "geodesic"};

const char *marey_weights_method_name(marey_weights_method method)
{
    return (unsigned)method < MAREY_WEIGHTS_METHOD_COUNT ? method_names[method] : NULL;
}

bool marey_weights_method_parse(const char *name, marey_weights_method *out)
{
    if (!name) return false;
    for (int i = 0; i < MAREY_WEIGHTS_METHOD_COUNT; i++)
        if (strcmp(name, method_names[i]) == 0) {
            if (out) *out = (marey_weights_method)i;
            return true;
        }
    if (strcmp(name, "euclidean") == 0) {
        if (out) *out = MAREY_WEIGHTS_METHOD_EUCLIDEAN;
        return true;
    }
    return false;
}

/* ---- bones ------------------------------------------------------------------------------ */

static marey_vec3 model_position(const marey_mat4 *m)
{
    return marey_vec3_make(m->m[12], m->m[13], m->m[14]);
}

uint32_t marey_weights_bones_from_skeleton(const marey_skeleton *skeleton,
                                           const marey_mat4 *model,
                                           const marey_bone_options *options,
                                           marey_bone *bones, uint32_t capacity)
{
    if (MAREYI_OPTIONS_DIRTY(options)) return 0;
    if (!skeleton || !model || !skeleton->joint_count || !skeleton->parents) return 0;
    bool leaves = options && options->leaf_bones;
    float frac = options && options->leaf_fraction > 0 ? options->leaf_fraction : 0.5f;
    uint32_t n = skeleton->joint_count, count = 0;
    /* Segments parent -> child, in child order (parents come first, so the order is the
     * skeleton's). */
    for (uint32_t j = 0; j < n; j++) {
        int32_t p = skeleton->parents[j];
        if (p < 0 || (uint32_t)p >= n) continue;
        if (count < capacity && bones) {
            bones[count].head = model_position(&model[p]);
            bones[count].tail = model_position(&model[j]);
            bones[count].joint = (uint32_t)p;
        }
        count++;
    }
    if (count == 0) {
        /* Only roots: one point bone each. */
        for (uint32_t j = 0; j < n; j++) {
            if (count < capacity && bones) {
                bones[count].head = bones[count].tail = model_position(&model[j]);
                bones[count].joint = j;
            }
            count++;
        }
        return count;
    }
    if (leaves) {
        for (uint32_t j = 0; j < n; j++) {
            int32_t p = skeleton->parents[j];
            if (p < 0) continue;
            bool leaf = true;
            /* Children come after their parent. */
            for (uint32_t c = j + 1; c < n && leaf; c++)
                if (skeleton->parents[c] == (int32_t)j) leaf = false;
            if (!leaf) continue;
            marey_vec3 a = model_position(&model[p]), b = model_position(&model[j]);
            marey_vec3 d = marey_vec3_sub(b, a);
            if (count < capacity && bones) {
                bones[count].head = b;
                bones[count].tail = marey_vec3_add(b, marey_vec3_scale(d, frac));
                bones[count].joint = j;
            }
            count++;
        }
    }
    return count;
}

/* ---- distances and the Euclidean falloff ------------------------------------------------ */

float mareyi_weights_bone_distance(const mareyi_weights_ctx *ctx, uint32_t v, uint32_t b)
{
    marey_vec3 p = mareyi_vtx(ctx->mesh->positions, v);
    const marey_bone *bone = &ctx->bones[b];
    return marey_vec3_distance(p, mareyi_segment_closest(bone->head, bone->tail, p));
}

void mareyi_weights_euclid_row(const mareyi_weights_ctx *ctx, const float *d, float *row)
{
    uint32_t nb = ctx->bone_count;
    float dmin = FLT_MAX;
    for (uint32_t b = 0; b < nb; b++) dmin = fminf(dmin, d[b]);
    float p = ctx->opt.falloff;
    for (uint32_t b = 0; b < nb; b++) {
        if (!(d[b] < FLT_MAX)) row[b] = 0; /* unreachable (geodesic: another island) */
        else if (d[b] <= dmin) row[b] = 1;   /* the nearest, also when d = 0 */
        else row[b] = powf(dmin / d[b], p);
    }
}

/* ---- nearest visible bones ---------------------------------------------------------------- */

/* The relative distance within which bones count as tied (Baran & Popović share p and
 * multiply H by the number of tied bones): 1e-3 absorbs the float error of the two
 * distances to a shared joint (~1e-7 relative) with a wide margin while staying far below
 * any distance difference that means a different bone. */
#define TIE_REL 1e-3f

static bool bone_visible(const mareyi_weights_ctx *ctx, uint32_t v, uint32_t b, float d)
{
    /* A vertex (almost) on the bone sees it. The ray leaves out the triangles around the
     * vertex (they all touch its start) and the first and last 1e-4 of its length, so a
     * bone lying on the surface or a grazing start is not taken as hidden. */
    if (d <= 1e-6f * ctx->scale) return true;
    marey_vec3 p = mareyi_vtx(ctx->mesh->positions, v);
    const marey_bone *bone = &ctx->bones[b];
    marey_vec3 c = mareyi_segment_closest(bone->head, bone->tail, p);
    return !mareyi_bvh_segment_blocked(&ctx->bvh, p, c, 1e-4f, 1.0f - 1e-4f, v);
}

void mareyi_weights_nearest(const mareyi_weights_ctx *ctx, bool visible, uint32_t begin,
                            uint32_t end, float *p, float *nearest, uint32_t slot)
{
    uint32_t nb = ctx->bone_count;
    bool rays = visible && !ctx->opt.ignore_visibility && ctx->have_bvh;
    /* Per-vertex distances and "tried" flags: on the stack for the usual skeleton sizes,
     * else in this slot's part of the scratch that nearest_all allocated. */
    float dstack[256], tstack[256];
    float *d = dstack, *tried = tstack;
    if (nb > 256) {
        d = ctx->nearest_scratch + (size_t)slot * 2 * nb;
        tried = d + nb;
    }
    for (uint32_t v = begin; v < end; v++) {
        float *row = p + (size_t)v * nb;
        memset(row, 0, nb * sizeof *row);
        for (uint32_t b = 0; b < nb; b++) d[b] = mareyi_weights_bone_distance(ctx, v, b);
        memset(tried, 0, nb * sizeof *tried);
        float best = -1;
        /* Bones in increasing distance until one is visible (usually the first). */
        for (uint32_t step = 0; step < nb; step++) {
            uint32_t bi = UINT32_MAX;
            for (uint32_t b = 0; b < nb; b++)
                if (tried[b] == 0 && (bi == UINT32_MAX || d[b] < d[bi])) bi = b;
            tried[bi] = 1;
            if (!rays || bone_visible(ctx, v, bi, d[bi])) {
                best = d[bi];
                break;
            }
        }
        nearest[v] = best;
        if (best < 0) continue;
        float lim = best * (1 + TIE_REL) + 1e-7f * ctx->scale;
        uint32_t k = 0;
        for (uint32_t b = 0; b < nb; b++)
            if (d[b] <= lim && (d[b] == best || !rays || bone_visible(ctx, v, b, d[b]))) {
                row[b] = 1;
                k++;
            }
        for (uint32_t b = 0; b < nb; b++) row[b] /= (float)k;
    }
}

typedef struct nearest_job {
    const mareyi_weights_ctx *ctx;
    float *p, *nearest;
    uint32_t slots;
} nearest_job;

/* One task per slot, each taking its share of the vertices with its own scratch. */
static void nearest_slots(void *user, uint32_t begin, uint32_t end)
{
    nearest_job *j = user;
    uint64_t n = j->ctx->mesh->vertex_count;
    for (uint32_t s = begin; s < end; s++)
        mareyi_weights_nearest(j->ctx, true, (uint32_t)(n * s / j->slots),
                               (uint32_t)(n * (s + 1) / j->slots), j->p, j->nearest, s);
}

marey_result mareyi_weights_nearest_all(mareyi_weights_ctx *ctx, float *p, float *nearest)
{
    double t0 = mareyi_weights_now();
    if (!ctx->opt.ignore_visibility && !ctx->have_bvh) {
        marey_result r = mareyi_bvh_build(&ctx->bvh, ctx->mesh->positions, ctx->mesh->indices,
                                          ctx->mesh->triangle_count, ctx->allocator);
        if (r != MAREY_OK) return mareyi_fail(ctx->error, r, "out of memory building the BVH");
        ctx->have_bvh = true;
    }
    uint32_t n = ctx->mesh->vertex_count, slots = ctx->opt.thread_count;
    if (slots > 64) slots = 64; /* mareyi_parallel_for's most */
    if (slots > n) slots = n;
    if (slots < 1) slots = 1;
    if (ctx->bone_count > 256 && !ctx->nearest_scratch) {
        ctx->nearest_scratch =
            marey_alloc(ctx->allocator, (size_t)slots * 2 * ctx->bone_count * sizeof(float));
        if (!ctx->nearest_scratch)
            return mareyi_fail(ctx->error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (nearest bones)");
        ctx->nearest_slots = slots;
    }
    nearest_job job = {ctx, p, nearest, slots};
    mareyi_parallel_for(slots, slots, nearest_slots, &job);
    uint32_t invisible = 0;
    for (uint32_t v = 0; v < n; v++) invisible += nearest[v] < 0;
    ctx->report->vertices_invisible = invisible;
    ctx->report->seconds_visibility += mareyi_weights_now() - t0;
    return MAREY_OK;
}

void mareyi_weights_ctx_release(mareyi_weights_ctx *ctx)
{
    if (ctx->have_bvh) mareyi_bvh_free(&ctx->bvh);
    ctx->have_bvh = false;
    marey_free(ctx->allocator, ctx->nearest_scratch,
               (size_t)ctx->nearest_slots * 2 * ctx->bone_count * sizeof(float));
    ctx->nearest_scratch = NULL;
    ctx->nearest_slots = 0;
}

uint32_t mareyi_components(uint32_t vertex_count, const mareyi_edge *edges, uint32_t edge_count,
                           const uint8_t *keep, uint32_t *comp)
{
    /* Union-find with path halving, union by index (the smaller root wins), then ids
     * renumbered densely in vertex order. */
    for (uint32_t v = 0; v < vertex_count; v++) comp[v] = v;
    for (uint32_t e = 0; e < edge_count; e++) {
        if (keep && !keep[e]) continue;
        uint32_t a = edges[e].a, b = edges[e].b;
        while (comp[a] != a) a = comp[a] = comp[comp[a]];
        while (comp[b] != b) b = comp[b] = comp[comp[b]];
        if (a < b) comp[b] = a;
        else if (b < a) comp[a] = b;
    }
    /* Every parent has a smaller index than its child (unions link the larger root under
     * the smaller, halving only shortens links), so in one increasing pass each vertex's
     * parent already holds its final id, stored as UINT32_MAX - id to tell it from a
     * link (vertex counts stay far below UINT32_MAX / 2). */
    uint32_t count = 0;
    for (uint32_t v = 0; v < vertex_count; v++) {
        if (comp[v] == v) comp[v] = UINT32_MAX - count++;
        else comp[v] = comp[comp[v]];
    }
    for (uint32_t v = 0; v < vertex_count; v++) comp[v] = UINT32_MAX - comp[v];
    return count;
}

/* ---- post-processing ------------------------------------------------------------------- */

typedef struct finish_job {
    const mareyi_weights_ctx *ctx;
    const float *dense;
    uint16_t *joints;
    float *weights;
    const uint32_t *bone_slot; /* bone -> index of its joint among the distinct joints */
    const uint32_t *slot_joint;
    uint32_t slot_count;
    float *sums;               /* slot_count scratch */
} finish_job;

/* Per vertex: sum per joint, keep the k largest (insertion into a sorted list of k <= 16),
 * sorted by decreasing weight. Not normalised yet. */
static void finish_vertex(finish_job *j, uint32_t v)
{
    const mareyi_weights_ctx *ctx = j->ctx;
    uint32_t nb = ctx->bone_count, k = ctx->opt.max_influences;
    const float *row = j->dense + (size_t)v * nb;
    uint16_t *oj = j->joints + (size_t)v * k;
    float *ow = j->weights + (size_t)v * k;
    memset(j->sums, 0, j->slot_count * sizeof *j->sums);
    for (uint32_t b = 0; b < nb; b++)
        if (row[b] > 0) j->sums[j->bone_slot[b]] += row[b];
    uint32_t kj[MAREY_WEIGHTS_MAX_INFLUENCES];
    float kw[MAREY_WEIGHTS_MAX_INFLUENCES];
    uint32_t kn = 0;
    for (uint32_t sl = 0; sl < j->slot_count; sl++) {
        float w = j->sums[sl];
        if (!(w > 0)) continue;
        if (kn < k) kn++;
        else if (!(w > kw[kn - 1])) continue;
        uint32_t i = kn - 1;
        while (i > 0 && kw[i - 1] < w) {
            kw[i] = kw[i - 1];
            kj[i] = kj[i - 1];
            i--;
        }
        kw[i] = w;
        kj[i] = j->slot_joint[sl];
    }
    float sum = 0;
    for (uint32_t i = 0; i < kn; i++) sum += kw[i];
    if (kn && sum > 0 && isfinite(sum)) {
        /* normalised and pruned afterwards by the skinning module's weight tools */
    } else {
        /* No bone gave anything (the methods here always give some bone a positive weight;
         * this guards against a NaN slipping through): the nearest bone takes it all. */
        uint32_t bi = 0;
        for (uint32_t b = 1; b < nb; b++)
            if (mareyi_weights_bone_distance(ctx, v, b) < mareyi_weights_bone_distance(ctx, v, bi)) bi = b;
        kn = 1;
        kj[0] = ctx->bones[bi].joint;
        kw[0] = 1;
    }
    for (uint32_t i = 0; i < k; i++) {
        oj[i] = i < kn ? (uint16_t)kj[i] : 0;
        ow[i] = i < kn ? kw[i] : 0;
    }
}

/* ---- Euclidean --------------------------------------------------------------------------- */

static void euclid_range(void *user, uint32_t begin, uint32_t end)
{
    finish_job *j = user;
    const mareyi_weights_ctx *ctx = j->ctx;
    uint32_t nb = ctx->bone_count;
    float *dense = (float *)j->dense;
    for (uint32_t v = begin; v < end; v++) {
        float *row = dense + (size_t)v * nb;
        /* row doubles as the distance buffer: distances first, then weights in place
         * (euclid_row reads d[b] before writing row[b] only after the minimum is known). */
        for (uint32_t b = 0; b < nb; b++) row[b] = mareyi_weights_bone_distance(ctx, v, b);
        float dmin = FLT_MAX;
        for (uint32_t b = 0; b < nb; b++) dmin = fminf(dmin, row[b]);
        for (uint32_t b = 0; b < nb; b++)
            row[b] = row[b] <= dmin ? 1.0f : powf(dmin / row[b], ctx->opt.falloff);
    }
}

/* ---- welding ------------------------------------------------------------------------------ */

static const float *weld_sort_positions;

static int weld_cmp(const void *a, const void *b)
{
    uint32_t i = *(const uint32_t *)a, j = *(const uint32_t *)b;
    const float *p = weld_sort_positions + 3 * (size_t)i, *q = weld_sort_positions + 3 * (size_t)j;
    for (int k = 0; k < 3; k++) {
        if (p[k] < q[k]) return -1;
        if (p[k] > q[k]) return 1;
    }
    return i < j ? -1 : (i > j); /* stable: the smallest index first in a group */
}

typedef struct weld_result {
    uint32_t unique;
    uint32_t *map;    /* vertex -> welded vertex */
    float *positions; /* unique × 3 */
    uint32_t *indices;
} weld_result;

/* qsort has no context pointer in C11, hence the file-level pointer: guarded by a mutex
 * so two threads welding at once do not mix their meshes. */
static pthread_mutex_t weld_lock = PTHREAD_MUTEX_INITIALIZER;

static marey_result weld(const marey_weights_mesh *mesh, const marey_allocator *al, weld_result *w)
{
    uint32_t n = mesh->vertex_count;
    memset(w, 0, sizeof *w);
    uint32_t *order = marey_alloc(al, (size_t)n * sizeof *order);
    w->map = marey_alloc(al, (size_t)n * sizeof *w->map);
    if (!order || !w->map) {
        marey_free(al, order, (size_t)n * sizeof *order);
        marey_free(al, w->map, (size_t)n * sizeof *w->map);
        w->map = NULL;
        return MAREY_ERROR_OUT_OF_MEMORY;
    }
    for (uint32_t v = 0; v < n; v++) order[v] = v;
    pthread_mutex_lock(&weld_lock);
    weld_sort_positions = mesh->positions;
    qsort(order, n, sizeof *order, weld_cmp);
    weld_sort_positions = NULL;
    pthread_mutex_unlock(&weld_lock);
    /* Welded vertices are numbered in the order of their first (smallest-index) member, so
     * a mesh without duplicates maps to itself. */
    uint32_t *rep = w->map; /* first: the group's smallest index */
    for (uint32_t i = 0; i < n;) {
        uint32_t j = i + 1;
        const float *p = mesh->positions + 3 * (size_t)order[i];
        while (j < n) {
            const float *q = mesh->positions + 3 * (size_t)order[j];
            if (p[0] != q[0] || p[1] != q[1] || p[2] != q[2]) break;
            j++;
        }
        for (uint32_t k = i; k < j; k++) rep[order[k]] = order[i];
        i = j;
    }
    marey_free(al, order, (size_t)n * sizeof *order);
    uint32_t unique = 0;
    for (uint32_t v = 0; v < n; v++) {
        if (rep[v] == v) rep[v] = unique++ | 0x80000000u; /* mark: a new welded index */
        else rep[v] = rep[rep[v]];                         /* its representative came first */
    }
    for (uint32_t v = 0; v < n; v++) rep[v] &= 0x7fffffffu;
    w->unique = unique;
    if (unique == n) return MAREY_OK;
    w->positions = marey_alloc(al, (size_t)unique * 3 * sizeof *w->positions);
    w->indices = marey_alloc(al, (size_t)mesh->triangle_count * 3 * sizeof *w->indices + 1);
    if (!w->positions || !w->indices) return MAREY_ERROR_OUT_OF_MEMORY;
    for (uint32_t v = 0; v < n; v++) memcpy(w->positions + 3 * (size_t)rep[v], mesh->positions + 3 * (size_t)v, 3 * sizeof(float));
    for (size_t t = 0; t < 3 * (size_t)mesh->triangle_count; t++) w->indices[t] = rep[mesh->indices[t]];
    return MAREY_OK;
}

static void weld_free(const marey_weights_mesh *mesh, const marey_allocator *al, weld_result *w)
{
    marey_free(al, w->map, (size_t)mesh->vertex_count * sizeof *w->map);
    marey_free(al, w->positions, (size_t)w->unique * 3 * sizeof *w->positions);
    marey_free(al, w->indices, (size_t)mesh->triangle_count * 3 * sizeof *w->indices + 1);
}

/* ---- the entry point ----------------------------------------------------------------------- */

marey_result marey_weights_compute(const marey_weights_mesh *mesh, const marey_bone *bones,
                                   uint32_t bone_count, const marey_weights_options *options,
                                   uint16_t *out_joints, float *out_weights,
                                   marey_weights_report *report, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    double t0 = mareyi_weights_now();
    marey_weights_report local_report;
    if (!report) report = &local_report;
    memset(report, 0, sizeof *report);
    if (!mesh || !bones || !out_joints || !out_weights)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "marey_weights_compute: NULL mesh, bones or output");
    if (!bone_count) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no bones");
    if (mesh->vertex_count && !mesh->positions)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "mesh positions are NULL");
    if (mesh->triangle_count && !mesh->indices)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "mesh indices are NULL");
    mareyi_weights_ctx ctx;
    memset(&ctx, 0, sizeof ctx);
    if (options) ctx.opt = *options;
    if ((unsigned)ctx.opt.method >= MAREY_WEIGHTS_METHOD_COUNT)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "unknown weights method %d",
                           (int)ctx.opt.method);
    if (!ctx.opt.max_influences) ctx.opt.max_influences = 4;
    if (ctx.opt.max_influences > MAREY_WEIGHTS_MAX_INFLUENCES)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "max_influences %u is above %d", ctx.opt.max_influences,
                           MAREY_WEIGHTS_MAX_INFLUENCES);
    if (!(ctx.opt.falloff > 0)) ctx.opt.falloff = 2;
    if (!(ctx.opt.heat_c > 0)) ctx.opt.heat_c = 1;
    if (ctx.opt.prune == 0) ctx.opt.prune = 0.01f;
    if (ctx.opt.thread_count == 0) ctx.opt.thread_count = 1;
    for (uint32_t b = 0; b < bone_count; b++) {
        const marey_bone *bn = &bones[b];
        if (!isfinite(bn->head.x) || !isfinite(bn->head.y) || !isfinite(bn->head.z) ||
            !isfinite(bn->tail.x) || !isfinite(bn->tail.y) || !isfinite(bn->tail.z))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "bones[%u]: non-finite position", b);
        if (bn->joint > 65535)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                               "bones[%u]: joint %u does not fit 16 bits", b, bn->joint);
    }
    marey_vec3 lo = {FLT_MAX, FLT_MAX, FLT_MAX}, hi = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    for (uint32_t v = 0; v < mesh->vertex_count; v++) {
        marey_vec3 p = mareyi_vtx(mesh->positions, v);
        if (!isfinite(p.x) || !isfinite(p.y) || !isfinite(p.z))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "vertex %u: non-finite position", v);
        lo = marey_vec3_min(lo, p);
        hi = marey_vec3_max(hi, p);
    }
    for (uint32_t t = 0; t < mesh->triangle_count; t++)
        for (int k = 0; k < 3; k++)
            if (mesh->indices[3 * (size_t)t + k] >= mesh->vertex_count)
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                   "triangle %u: index %u >= vertex count %u", t,
                                   mesh->indices[3 * (size_t)t + k], mesh->vertex_count);
    report->bones = bone_count;
    if (!mesh->vertex_count) return MAREY_OK;
    if (!ctx.opt.no_weld) {
        weld_result wr;
        marey_result wres = weld(mesh, &ctx.opt.allocator, &wr);
        if (wres != MAREY_OK) {
            weld_free(mesh, &ctx.opt.allocator, &wr);
            return mareyi_fail(error, wres, "out of memory (welding)");
        }
        if (wr.unique < mesh->vertex_count) {
            /* Solve on the welded mesh, then copy each welded vertex's weights out. */
            uint32_t k = ctx.opt.max_influences;
            marey_weights_mesh wm = {wr.unique, wr.positions, mesh->triangle_count, wr.indices};
            marey_weights_options o2 = ctx.opt;
            o2.no_weld = true;
            uint16_t *wj = marey_alloc(&ctx.opt.allocator, (size_t)wr.unique * k * sizeof *wj);
            float *ww = marey_alloc(&ctx.opt.allocator, (size_t)wr.unique * k * sizeof *ww);
            marey_result r2 = wj && ww ? marey_weights_compute(&wm, bones, bone_count, &o2, wj, ww, report, error)
                                       : mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
            if (r2 == MAREY_OK)
                for (uint32_t v = 0; v < mesh->vertex_count; v++) {
                    memcpy(out_joints + (size_t)v * k, wj + (size_t)wr.map[v] * k, k * sizeof *wj);
                    memcpy(out_weights + (size_t)v * k, ww + (size_t)wr.map[v] * k, k * sizeof *ww);
                }
            report->vertices_welded = mesh->vertex_count - wr.unique;
            marey_free(&ctx.opt.allocator, wj, (size_t)wr.unique * k * sizeof *wj);
            marey_free(&ctx.opt.allocator, ww, (size_t)wr.unique * k * sizeof *ww);
            weld_free(mesh, &ctx.opt.allocator, &wr);
            report->seconds_total = mareyi_weights_now() - t0;
            return r2;
        }
        weld_free(mesh, &ctx.opt.allocator, &wr);
    }
    ctx.mesh = mesh;
    ctx.bones = bones;
    ctx.bone_count = bone_count;
    ctx.report = report;
    ctx.error = error;
    ctx.allocator = &ctx.opt.allocator;
    ctx.scale = marey_vec3_distance(lo, hi);
    size_t dense_size = (size_t)mesh->vertex_count * bone_count * sizeof(float);
    if (dense_size / sizeof(float) / bone_count != mesh->vertex_count)
        return mareyi_fail(error, MAREY_ERROR_LIMIT, "vertex count x bone count overflows");
    float *dense = marey_alloc(ctx.allocator, dense_size);
    if (!dense) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (%zu bytes)", dense_size);
    marey_result r = MAREY_OK;
    finish_job job;
    memset(&job, 0, sizeof job);
    job.ctx = &ctx;
    job.dense = dense;
    job.joints = out_joints;
    job.weights = out_weights;
    switch (ctx.opt.method) {
    case MAREY_WEIGHTS_METHOD_EUCLIDEAN:
        mareyi_parallel_for(mesh->vertex_count, ctx.opt.thread_count, euclid_range, &job);
        break;
    case MAREY_WEIGHTS_METHOD_HEAT: r = mareyi_weights_heat(&ctx, dense); break;
    case MAREY_WEIGHTS_METHOD_GEODESIC: r = mareyi_weights_geodesic(&ctx, dense); break;
    default: break;
    }
    if (r == MAREY_OK) {
        /* The distinct joints of the bones, in first-seen order. */
        uint32_t *slot = marey_alloc(ctx.allocator, 3 * (size_t)bone_count * sizeof *slot);
        float *sums = marey_alloc(ctx.allocator, bone_count * sizeof *sums);
        if (!slot || !sums) {
            r = mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        } else {
            uint32_t *bone_slot = slot, *slot_joint = slot + bone_count, n_slots = 0;
            for (uint32_t b = 0; b < bone_count; b++) {
                uint32_t s = 0;
                while (s < n_slots && slot_joint[s] != bones[b].joint) s++;
                if (s == n_slots) slot_joint[n_slots++] = bones[b].joint;
                bone_slot[b] = s;
            }
            job.bone_slot = bone_slot;
            job.slot_joint = slot_joint;
            job.slot_count = n_slots;
            job.sums = sums;
            /* Sequential: a light pass over the vertices. */
            for (uint32_t v = 0; v < mesh->vertex_count; v++) finish_vertex(&job, v);
            /* Normalise, then prune against the normalised weights (the dominant one always
             * stays) and renormalise: marey/skin.h's weight tools. */
            uint32_t k = ctx.opt.max_influences;
            marey_weight_report wr;
            /* k <= MAREY_WEIGHTS_MAX_INFLUENCES (16), within the tools' 32: they cannot
             * fail here, and a failure would still be passed on. */
            r = marey_skin_weights_normalize(out_weights, mesh->vertex_count, k, NULL);
            if (r == MAREY_OK && ctx.opt.prune > 0) {
                r = marey_skin_weights_prune(out_weights, mesh->vertex_count, k, ctx.opt.prune, &wr);
                report->weights_pruned = wr.weights_removed;
            }
            if (r != MAREY_OK) mareyi_fail(error, r, "weight post-processing failed");
            /* Pruned slots keep their joint; name joint 0 there, as unused slots do. */
            for (size_t i = 0; i < (size_t)mesh->vertex_count * k; i++)
                if (!(out_weights[i] > 0)) out_joints[i] = 0, out_weights[i] = 0;
            for (uint32_t v = 0; v < mesh->vertex_count; v++) {
                uint32_t used = 0;
                for (uint32_t i = 0; i < k; i++) used += out_weights[(size_t)v * k + i] > 0;
                if (used > report->max_influences_used) report->max_influences_used = used;
            }
        }
        marey_free(ctx.allocator, slot, 3 * (size_t)bone_count * sizeof *slot);
        marey_free(ctx.allocator, sums, bone_count * sizeof *sums);
    }
    mareyi_weights_ctx_release(&ctx);
    marey_free(ctx.allocator, dense, dense_size);
    report->seconds_total = mareyi_weights_now() - t0;
    return r;
}
