/* Mesh helpers for the automatic weights and implicit skinning: a triangle BVH, the edge
 * list with cotangent sums, and range-splitting threads. */
#include "internal.h"
#include "weights_internal.h"

#include <float.h>
#include <math.h>
#include <pthread.h>
#include <string.h>

/* ---- BVH ------------------------------------------------------------------------------- */

typedef struct bvh_build {
    mareyi_bvh *bvh;
    float *centroids; /* 3 per triangle */
    float *boxes;     /* 6 per triangle: lo, hi */
} bvh_build;

/* Quickselect: puts the k-th smallest (by centroid[axis]) of tris[0, n) at k, smaller ones
 * before it (Hoare's FIND, median-of-three pivot). */
static void select_kth(uint32_t *tris, uint32_t n, uint32_t k, const float *cen, int axis)
{
    uint32_t lo = 0, hi = n - 1;
    while (hi > lo) {
        uint32_t mid = lo + (hi - lo) / 2;
        float a = cen[3 * tris[lo] + axis], b = cen[3 * tris[mid] + axis], c = cen[3 * tris[hi] + axis];
        float pivot = a < b ? (b < c ? b : (a < c ? c : a)) : (a < c ? a : (b < c ? c : b));
        uint32_t i = lo, j = hi;
        while (i <= j) {
            while (cen[3 * tris[i] + axis] < pivot) i++;
            while (cen[3 * tris[j] + axis] > pivot) j--;
            if (i <= j) {
                uint32_t t = tris[i];
                tris[i] = tris[j];
                tris[j] = t;
                i++;
                if (j == 0) break;
                j--;
            }
        }
        if (k <= j) hi = j;
        else if (k >= i) lo = i;
        else return;
    }
}

static void build_node(bvh_build *b, uint32_t node, uint32_t first, uint32_t count)
{
    mareyi_bvh *bvh = b->bvh;
    mareyi_bvh_node *nd = &bvh->nodes[node];
    float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    float clo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, chi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    for (uint32_t i = first; i < first + count; i++) {
        uint32_t t = bvh->tris[i];
        for (int k = 0; k < 3; k++) {
            lo[k] = fminf(lo[k], b->boxes[6 * (size_t)t + k]);
            hi[k] = fmaxf(hi[k], b->boxes[6 * (size_t)t + 3 + k]);
            clo[k] = fminf(clo[k], b->centroids[3 * (size_t)t + k]);
            chi[k] = fmaxf(chi[k], b->centroids[3 * (size_t)t + k]);
        }
    }
    memcpy(nd->lo, lo, sizeof lo);
    memcpy(nd->hi, hi, sizeof hi);
    if (count <= 4) {
        nd->first = first;
        nd->count = count;
        return;
    }
    int axis = 0;
    for (int k = 1; k < 3; k++)
        if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
    uint32_t half = count / 2;
    select_kth(bvh->tris + first, count, half, b->centroids, axis);
    uint32_t left = bvh->node_count;
    bvh->node_count += 2;
    nd->first = left;
    nd->count = 0;
    build_node(b, left, first, half);
    build_node(b, left + 1, first + half, count - half);
}

marey_result mareyi_bvh_build(mareyi_bvh *bvh, const float *positions, const uint32_t *indices,
                              uint32_t triangle_count, const marey_allocator *allocator)
{
    memset(bvh, 0, sizeof *bvh);
    if (allocator) bvh->allocator = *allocator;
    bvh->positions = positions;
    bvh->indices = indices;
    bvh->triangle_count = triangle_count;
    if (!triangle_count) return MAREY_OK;
    size_t n = triangle_count;
    bvh->nodes = marey_alloc(&bvh->allocator, 2 * n * sizeof *bvh->nodes);
    bvh->tris = marey_alloc(&bvh->allocator, n * sizeof *bvh->tris);
    bvh_build b = {bvh, marey_alloc(&bvh->allocator, 3 * n * sizeof(float)),
                   marey_alloc(&bvh->allocator, 6 * n * sizeof(float))};
    if (!bvh->nodes || !bvh->tris || !b.centroids || !b.boxes) {
        marey_free(&bvh->allocator, b.centroids, 3 * n * sizeof(float));
        marey_free(&bvh->allocator, b.boxes, 6 * n * sizeof(float));
        mareyi_bvh_free(bvh);
        return MAREY_ERROR_OUT_OF_MEMORY;
    }
    for (size_t t = 0; t < n; t++) {
        bvh->tris[t] = (uint32_t)t;
        for (int k = 0; k < 3; k++) {
            float v0 = positions[3 * (size_t)indices[3 * t] + k];
            float v1 = positions[3 * (size_t)indices[3 * t + 1] + k];
            float v2 = positions[3 * (size_t)indices[3 * t + 2] + k];
            b.boxes[6 * t + k] = fminf(v0, fminf(v1, v2));
            b.boxes[6 * t + 3 + k] = fmaxf(v0, fmaxf(v1, v2));
            b.centroids[3 * t + k] = (v0 + v1 + v2) * (1.0f / 3.0f);
        }
    }
    bvh->node_count = 1;
    build_node(&b, 0, 0, triangle_count);
    marey_free(&bvh->allocator, b.centroids, 3 * n * sizeof(float));
    marey_free(&bvh->allocator, b.boxes, 6 * n * sizeof(float));
    return MAREY_OK;
}

void mareyi_bvh_free(mareyi_bvh *bvh)
{
    if (!bvh) return;
    size_t n = bvh->triangle_count;
    marey_free(&bvh->allocator, bvh->nodes, 2 * n * sizeof *bvh->nodes);
    marey_free(&bvh->allocator, bvh->tris, n * sizeof *bvh->tris);
    bvh->nodes = NULL;
    bvh->tris = NULL;
    bvh->node_count = 0;
}

bool mareyi_segment_triangle(marey_vec3 p, marey_vec3 d, marey_vec3 a, marey_vec3 b,
                             marey_vec3 c, float t_lo, float t_hi)
{
    marey_vec3 e1 = marey_vec3_sub(b, a), e2 = marey_vec3_sub(c, a);
    marey_vec3 h = marey_vec3_cross(d, e2);
    float det = marey_vec3_dot(e1, h);
    /* A segment parallel to the triangle's plane (|det| tiny against the edge and segment
     * lengths) is taken as missing it: a grazing touch is no occlusion. */
    float scale = marey_vec3_length(e1) * marey_vec3_length(e2) * marey_vec3_length(d);
    if (!(fabsf(det) > 1e-7f * scale)) return false;
    float inv = 1.0f / det;
    marey_vec3 s = marey_vec3_sub(p, a);
    /* Barycentric bounds widened by 1e-5: a segment through a shared edge or vertex must
     * hit one of the triangles there, which exact bounds miss in float about half of the
     * time (the test is not watertight); the margin (1e-5 of a triangle) only ever adds
     * hits right at a triangle's border. */
    const float eps = 1e-5f;
    float u = marey_vec3_dot(s, h) * inv;
    if (u < -eps || u > 1.0f + eps) return false;
    marey_vec3 qv = marey_vec3_cross(s, e1);
    float v = marey_vec3_dot(d, qv) * inv;
    if (v < -eps || u + v > 1.0f + eps) return false;
    float t = marey_vec3_dot(e2, qv) * inv;
    return t > t_lo && t < t_hi;
}

/* Slab test of the segment p + t d, t in [t_lo, t_hi], against a box. */
static bool segment_box(const float o[3], const float inv[3], float t_lo, float t_hi,
                        const float lo[3], const float hi[3])
{
    for (int k = 0; k < 3; k++) {
        float t0 = (lo[k] - o[k]) * inv[k], t1 = (hi[k] - o[k]) * inv[k];
        if (t0 > t1) {
            float t = t0;
            t0 = t1;
            t1 = t;
        }
        /* NaN (0 · inf when the segment lies in a slab plane) must not reject: fmax/fmin
         * ignore it. */
        t_lo = fmaxf(t_lo, t0);
        t_hi = fminf(t_hi, t1);
        if (t_lo > t_hi) return false;
    }
    return true;
}

bool mareyi_bvh_segment_blocked(const mareyi_bvh *bvh, marey_vec3 p, marey_vec3 q, float t_lo,
                                float t_hi, uint32_t skip_vertex)
{
    if (!bvh->node_count) return false;
    marey_vec3 d = marey_vec3_sub(q, p);
    float o[3] = {p.x, p.y, p.z};
    float inv[3] = {1.0f / d.x, 1.0f / d.y, 1.0f / d.z};
    uint32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp) {
        const mareyi_bvh_node *nd = &bvh->nodes[stack[--sp]];
        if (!segment_box(o, inv, t_lo, t_hi, nd->lo, nd->hi)) continue;
        if (nd->count) {
            for (uint32_t i = nd->first; i < nd->first + nd->count; i++) {
                const uint32_t *tri = bvh->indices + 3 * (size_t)bvh->tris[i];
                if (tri[0] == skip_vertex || tri[1] == skip_vertex || tri[2] == skip_vertex) continue;
                if (mareyi_segment_triangle(p, d, mareyi_vtx(bvh->positions, tri[0]),
                                            mareyi_vtx(bvh->positions, tri[1]),
                                            mareyi_vtx(bvh->positions, tri[2]), t_lo, t_hi))
                    return true;
            }
        } else if (sp + 2 <= 128) {
            stack[sp++] = nd->first;
            stack[sp++] = nd->first + 1;
        }
    }
    return false;
}

void mareyi_bvh_query_box(const mareyi_bvh *bvh, const float lo[3], const float hi[3],
                          void (*fn)(void *user, uint32_t triangle), void *user)
{
    if (!bvh->node_count) return;
    uint32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp) {
        const mareyi_bvh_node *nd = &bvh->nodes[stack[--sp]];
        if (nd->lo[0] > hi[0] || nd->hi[0] < lo[0] || nd->lo[1] > hi[1] || nd->hi[1] < lo[1] ||
            nd->lo[2] > hi[2] || nd->hi[2] < lo[2])
            continue;
        if (nd->count) {
            for (uint32_t i = nd->first; i < nd->first + nd->count; i++) fn(user, bvh->tris[i]);
        } else if (sp + 2 <= 128) {
            stack[sp++] = nd->first;
            stack[sp++] = nd->first + 1;
        }
    }
}

/* ---- edges ------------------------------------------------------------------------------ */

marey_result mareyi_mesh_edges(const float *positions, uint32_t vertex_count,
                               const uint32_t *indices, uint32_t triangle_count,
                               const marey_allocator *allocator, mareyi_edge **edges,
                               uint32_t *count, uint32_t *degenerate)
{
    *edges = NULL;
    *count = 0;
    if (degenerate) *degenerate = 0;
    size_t half_edges = 3 * (size_t)triangle_count;
    /* Bucket the half-edges by their smaller vertex (a counting sort), then sort each
     * bucket by the larger one: buckets hold a vertex's few neighbours, so insertion sort
     * is the fast choice and the whole pass is linear in practice. */
    uint32_t *start = marey_alloc(allocator, ((size_t)vertex_count + 1) * sizeof *start);
    mareyi_edge *tmp = marey_alloc(allocator, (half_edges ? half_edges : 1) * sizeof *tmp);
    if (!start || !tmp) {
        marey_free(allocator, start, ((size_t)vertex_count + 1) * sizeof *start);
        marey_free(allocator, tmp, (half_edges ? half_edges : 1) * sizeof *tmp);
        return MAREY_ERROR_OUT_OF_MEMORY;
    }
    memset(start, 0, ((size_t)vertex_count + 1) * sizeof *start);
    for (size_t t = 0; t < triangle_count; t++)
        for (int k = 0; k < 3; k++) {
            uint32_t a = indices[3 * t + k], b = indices[3 * t + (k + 1) % 3];
            if (a == b) continue;
            start[(a < b ? a : b) + 1]++;
        }
    for (uint32_t v = 0; v < vertex_count; v++) start[v + 1] += start[v];
    uint32_t degen = 0;
    for (size_t t = 0; t < triangle_count; t++) {
        const uint32_t *tri = indices + 3 * t;
        marey_vec3 p[3] = {mareyi_vtx(positions, tri[0]), mareyi_vtx(positions, tri[1]),
                           mareyi_vtx(positions, tri[2])};
        /* cot of the angle at corner k = (u·v) / |u × v| with u, v the two edges from it.
         * A triangle whose doubled area is below 1e-12 of its squared longest edge (angles
         * under ~1e-12 rad, or a repeated vertex) gives no cotangent: its weights would be
         * float noise of unbounded size. */
        marey_vec3 n = marey_vec3_cross(marey_vec3_sub(p[1], p[0]), marey_vec3_sub(p[2], p[0]));
        double area2 = marey_vec3_length(n);
        double lmax = fmax(marey_vec3_length_sq(marey_vec3_sub(p[1], p[0])),
                           fmax(marey_vec3_length_sq(marey_vec3_sub(p[2], p[1])),
                                marey_vec3_length_sq(marey_vec3_sub(p[0], p[2]))));
        bool degen_tri = tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] ||
                         !(area2 > 1e-12 * lmax);
        if (degen_tri) degen++;
        for (int k = 0; k < 3; k++) {
            uint32_t a = tri[k], b = tri[(k + 1) % 3];
            if (a == b) continue;
            double cot = 0;
            if (!degen_tri) {
                marey_vec3 c = p[(k + 2) % 3];
                marey_vec3 u = marey_vec3_sub(p[k], c), v = marey_vec3_sub(p[(k + 1) % 3], c);
                cot = (double)marey_vec3_dot(u, v) / area2;
            }
            uint32_t lo = a < b ? a : b, hi = a < b ? b : a;
            mareyi_edge *e = &tmp[start[lo]++];
            e->a = lo;
            e->b = hi;
            e->triangles = 1;
            e->cot_sum = cot;
        }
    }
    /* start[v] now holds the end of bucket v; rebuild the beginnings while merging. */
    uint32_t out = 0, begin = 0;
    for (uint32_t v = 0; v < vertex_count; v++) {
        uint32_t end = start[v];
        for (uint32_t i = begin + 1; i < end; i++) {
            mareyi_edge e = tmp[i];
            uint32_t j = i;
            while (j > begin && tmp[j - 1].b > e.b) {
                tmp[j] = tmp[j - 1];
                j--;
            }
            tmp[j] = e;
        }
        for (uint32_t i = begin; i < end; i++) {
            if (out > 0 && tmp[out - 1].a == tmp[i].a && tmp[out - 1].b == tmp[i].b) {
                tmp[out - 1].triangles++;
                tmp[out - 1].cot_sum += tmp[i].cot_sum;
            } else {
                tmp[out++] = tmp[i];
            }
        }
        begin = end;
    }
    marey_free(allocator, start, ((size_t)vertex_count + 1) * sizeof *start);
    /* Shrink to what is used so the caller's size for marey_free is exact. */
    mareyi_edge *final = marey_alloc(allocator, (out ? out : 1) * sizeof *final);
    if (!final) {
        marey_free(allocator, tmp, (half_edges ? half_edges : 1) * sizeof *tmp);
        return MAREY_ERROR_OUT_OF_MEMORY;
    }
    memcpy(final, tmp, out * sizeof *final);
    marey_free(allocator, tmp, (half_edges ? half_edges : 1) * sizeof *tmp);
    *edges = final;
    *count = out;
    if (degenerate) *degenerate = degen;
    return MAREY_OK;
}

/* ---- threads ---------------------------------------------------------------------------- */

typedef struct range_task {
    void (*fn)(void *user, uint32_t begin, uint32_t end);
    void *user;
    uint32_t begin, end;
} range_task;

static void *range_main(void *p)
{
    range_task *t = p;
    t->fn(t->user, t->begin, t->end);
    return NULL;
}

void mareyi_parallel_for(uint32_t n, uint32_t thread_count,
                         void (*fn)(void *user, uint32_t begin, uint32_t end), void *user)
{
    enum { MAX_THREADS = 64 };
    if (thread_count > MAX_THREADS) thread_count = MAX_THREADS;
    if (thread_count > n) thread_count = n;
    if (thread_count <= 1) {
        if (n) fn(user, 0, n);
        return;
    }
    range_task tasks[MAX_THREADS];
    pthread_t threads[MAX_THREADS];
    bool started[MAX_THREADS];
    for (uint32_t i = 0; i < thread_count; i++) {
        tasks[i].fn = fn;
        tasks[i].user = user;
        tasks[i].begin = (uint32_t)((uint64_t)n * i / thread_count);
        tasks[i].end = (uint32_t)((uint64_t)n * (i + 1) / thread_count);
        started[i] = false;
    }
    for (uint32_t i = 1; i < thread_count; i++)
        started[i] = pthread_create(&threads[i], NULL, range_main, &tasks[i]) == 0;
    fn(user, tasks[0].begin, tasks[0].end);
    for (uint32_t i = 1; i < thread_count; i++) {
        if (started[i]) pthread_join(threads[i], NULL);
        else fn(user, tasks[i].begin, tasks[i].end); /* could not start: do it here */
    }
}
