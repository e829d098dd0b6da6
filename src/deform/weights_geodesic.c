/* Geodesic weights: per bone, a multi-source Dijkstra over the mesh edges from the vertices
 * that bone is nearest to (seeded with their straight distance to it), then the Euclidean
 * falloff on those surface distances. See marey/weights.h. */
#include "internal.h"
#include "weights_internal.h"

#include <float.h>
#include <math.h>
#include <string.h>

typedef struct geo_graph {
    uint32_t *start; /* vertex_count + 1 */
    uint32_t *nbr;   /* 2 × edges */
    float *len;
} geo_graph;

/* A binary min-heap of (distance, vertex) with lazy deletion: a vertex may be pushed
 * several times; stale entries (distance above the vertex's settled one) are skipped. */
typedef struct heap_item {
    float d;
    uint32_t v;
} heap_item;

typedef struct geo_job {
    const mareyi_weights_ctx *ctx;
    const geo_graph *g;
    const float *p;  /* vertex_count × bones: seeds */
    float *dist;     /* vertex_count × bones, row-major (the dense output) */
    uint32_t slots;  /* one task per slot, bones b ≡ slot (mod slots) */
    size_t heap_cap;
    heap_item *heaps; /* slots × heap_cap */
    float *d;        /* slots × vertex_count */
} geo_job;

static void heap_push(heap_item *h, size_t *n, heap_item x)
{
    size_t i = (*n)++;
    while (i > 0) {
        size_t parent = (i - 1) / 2;
        if (h[parent].d <= x.d) break;
        h[i] = h[parent];
        i = parent;
    }
    h[i] = x;
}

static heap_item heap_pop(heap_item *h, size_t *n)
{
    heap_item top = h[0], last = h[--(*n)];
    size_t i = 0;
    for (;;) {
        size_t c = 2 * i + 1;
        if (c >= *n) break;
        if (c + 1 < *n && h[c + 1].d < h[c].d) c++;
        if (h[c].d >= last.d) break;
        h[i] = h[c];
        i = c;
    }
    if (*n) h[i] = last;
    return top;
}

/* The bones b ≡ slot (mod slots), with that slot's heap and distances. */
static void geo_slot(geo_job *j, uint32_t slot)
{
    const mareyi_weights_ctx *ctx = j->ctx;
    uint32_t n = ctx->mesh->vertex_count, nb = ctx->bone_count;
    heap_item *heap = j->heaps + (size_t)slot * j->heap_cap;
    float *d = j->d + (size_t)slot * n;
    size_t cap = j->heap_cap;
    for (uint32_t b = slot; b < nb; b += j->slots) {
        size_t hn = 0;
        uint32_t seeds = 0;
        for (uint32_t v = 0; v < n; v++) {
            d[v] = FLT_MAX;
            if (j->p[(size_t)v * nb + b] > 0) {
                d[v] = mareyi_weights_bone_distance(ctx, v, b);
                heap_push(heap, &hn, (heap_item){d[v], v});
                seeds++;
            }
        }
        if (!seeds) {
            /* A bone nearest to no vertex starts from the vertex nearest to it. */
            uint32_t best = 0;
            float bd = FLT_MAX;
            for (uint32_t v = 0; v < n; v++) {
                float x = mareyi_weights_bone_distance(ctx, v, b);
                if (x < bd) bd = x, best = v;
            }
            d[best] = bd;
            heap_push(heap, &hn, (heap_item){bd, best});
        }
        while (hn) {
            heap_item it = heap_pop(heap, &hn);
            if (it.d > d[it.v]) continue;
            for (uint32_t e = j->g->start[it.v]; e < j->g->start[it.v + 1]; e++) {
                uint32_t u = j->g->nbr[e];
                float nd = it.d + j->g->len[e];
                if (nd < d[u]) {
                    d[u] = nd;
                    if (hn < cap) heap_push(heap, &hn, (heap_item){nd, u});
                }
            }
        }
        for (uint32_t v = 0; v < n; v++) j->dist[(size_t)v * nb + b] = d[v];
    }
}

static void geo_bones(void *user, uint32_t begin, uint32_t end)
{
    for (uint32_t slot = begin; slot < end; slot++) geo_slot(user, slot);
}

marey_result mareyi_weights_geodesic(mareyi_weights_ctx *ctx, float *dense)
{
    const marey_weights_mesh *mesh = ctx->mesh;
    const marey_allocator *al = ctx->allocator;
    uint32_t n = mesh->vertex_count, nb = ctx->bone_count;
    mareyi_edge *edges = NULL;
    uint32_t ne = 0;
    marey_result r = mareyi_mesh_edges(mesh->positions, n, mesh->indices, mesh->triangle_count, al,
                                       &edges, &ne, &ctx->report->degenerate_triangles);
    if (r != MAREY_OK) return mareyi_fail(ctx->error, r, "out of memory (mesh edges)");
    geo_graph g;
    g.start = marey_alloc(al, ((size_t)n + 1) * sizeof *g.start);
    g.nbr = marey_alloc(al, (2 * (size_t)ne + 1) * sizeof *g.nbr);
    g.len = marey_alloc(al, (2 * (size_t)ne + 1) * sizeof *g.len);
    float *p = marey_alloc(al, (size_t)n * nb * sizeof *p);
    float *nearest = marey_alloc(al, (size_t)n * sizeof *nearest);
    uint32_t *comp = marey_alloc(al, (size_t)n * sizeof *comp);
    if (!g.start || !g.nbr || !g.len || !p || !nearest || !comp) {
        r = mareyi_fail(ctx->error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (geodesic weights)");
        goto done;
    }
    for (uint32_t e = 0; e < ne; e++) {
        if (edges[e].triangles == 1) ctx->report->boundary_edges++;
        else if (edges[e].triangles > 2) ctx->report->nonmanifold_edges++;
    }
    {
        uint8_t *used = (uint8_t *)comp;
        memset(used, 0, n * sizeof *comp);
        for (uint32_t t = 0; t < mesh->triangle_count; t++)
            for (int k = 0; k < 3; k++) used[mesh->indices[3 * (size_t)t + k]] = 1;
        for (uint32_t v = 0; v < n; v++) ctx->report->vertices_unreferenced += !used[v];
    }
    ctx->report->components = mareyi_components(n, edges, ne, NULL, comp) -
                              ctx->report->vertices_unreferenced;
    memset(g.start, 0, ((size_t)n + 1) * sizeof *g.start);
    for (uint32_t e = 0; e < ne; e++) {
        g.start[edges[e].a + 1]++;
        g.start[edges[e].b + 1]++;
    }
    for (uint32_t v = 0; v < n; v++) g.start[v + 1] += g.start[v];
    {
        uint32_t *cur = comp; /* reuse as cursors */
        memcpy(cur, g.start, n * sizeof *cur);
        for (uint32_t e = 0; e < ne; e++) {
            uint32_t a = edges[e].a, b = edges[e].b;
            float l = marey_vec3_distance(mareyi_vtx(mesh->positions, a), mareyi_vtx(mesh->positions, b));
            g.nbr[cur[a]] = b;
            g.len[cur[a]++] = l;
            g.nbr[cur[b]] = a;
            g.len[cur[b]++] = l;
        }
    }
    r = mareyi_weights_nearest_all(ctx, p, nearest);
    if (r != MAREY_OK) goto done;
    /* A vertex that sees no bone seeds its nearest bone ignoring visibility. */
    for (uint32_t v = 0; v < n; v++)
        if (nearest[v] < 0) {
            mareyi_weights_nearest(ctx, false, v, v + 1, p, nearest, 0);
            ctx->report->vertices_fallback++;
        }
    double t0 = mareyi_weights_now();
    /* Each slot's heap and distances come from this thread, before the workers start, so
     * the allocator is never called from two threads at once. Every push relaxes one
     * directed edge or seeds one vertex, so a heap never holds more than 2E + n entries. */
    uint32_t slots = ctx->opt.thread_count < nb ? ctx->opt.thread_count : nb;
    if (slots > 64) slots = 64; /* mareyi_parallel_for's most */
    if (slots < 1) slots = 1;
    geo_job job = {ctx, &g, p, dense, slots, (size_t)g.start[n] + n + 1, NULL, NULL};
    job.heaps = marey_alloc(al, slots * job.heap_cap * sizeof *job.heaps);
    job.d = marey_alloc(al, (size_t)slots * n * sizeof *job.d);
    if (job.heaps && job.d) mareyi_parallel_for(slots, slots, geo_bones, &job);
    marey_free(al, job.heaps, slots * job.heap_cap * sizeof *job.heaps);
    marey_free(al, job.d, (size_t)slots * n * sizeof *job.d);
    if (!job.heaps || !job.d) {
        r = mareyi_fail(ctx->error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (Dijkstra)");
        goto done;
    }
    /* The falloff on the surface distances, in place. */
    for (uint32_t v = 0; v < n; v++) {
        float *row = dense + (size_t)v * nb;
        float dmin = FLT_MAX;
        for (uint32_t b = 0; b < nb; b++) dmin = fminf(dmin, row[b]);
        for (uint32_t b = 0; b < nb; b++) {
            if (!(row[b] < FLT_MAX)) row[b] = 0;
            else row[b] = row[b] <= dmin ? 1.0f : powf(dmin / row[b], ctx->opt.falloff);
        }
    }
    ctx->report->seconds_solve = mareyi_weights_now() - t0;
done:
    marey_free(al, edges, (ne ? ne : 1) * sizeof *edges);
    marey_free(al, g.start, ((size_t)n + 1) * sizeof *g.start);
    marey_free(al, g.nbr, (2 * (size_t)ne + 1) * sizeof *g.nbr);
    marey_free(al, g.len, (2 * (size_t)ne + 1) * sizeof *g.len);
    marey_free(al, p, (size_t)n * nb * sizeof *p);
    marey_free(al, nearest, (size_t)n * sizeof *nearest);
    marey_free(al, comp, (size_t)n * sizeof *comp);
    return r;
}
