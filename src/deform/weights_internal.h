/* Internal pieces shared by the automatic weights (weights*.c) and implicit skinning
 * (implicit*.c): a triangle BVH for segment and box queries, the mesh edge list, and a
 * small range-splitting thread helper. Not installed. */
#ifndef MAREYI_WEIGHTS_INTERNAL_H
#define MAREYI_WEIGHTS_INTERNAL_H

#include "marey/core.h"
#include "marey/math.h"
#include "marey/weights.h"

#include <stdbool.h>
#include <stdint.h>

/* ---- triangle BVH ------------------------------------------------------------------------
 * A binary tree over triangles, split at the median centroid of the longest axis (so its
 * depth is ~log2(n) whatever the mesh looks like), leaves of at most 4 triangles. */
typedef struct mareyi_bvh_node {
    float lo[3], hi[3];
    uint32_t first; /* leaf: first entry in tris; inner: index of the left child */
    uint32_t count; /* leaf: number of triangles (> 0); inner: 0, right child = left + 1 */
} mareyi_bvh_node;

typedef struct mareyi_bvh {
    uint32_t node_count;
    mareyi_bvh_node *nodes;
    uint32_t *tris;            /* triangle indices in leaf order */
    const float *positions;    /* the mesh (not owned) */
    const uint32_t *indices;
    uint32_t triangle_count;
    marey_allocator allocator;
} mareyi_bvh;

marey_result mareyi_bvh_build(mareyi_bvh *bvh, const float *positions, const uint32_t *indices,
                              uint32_t triangle_count, const marey_allocator *allocator);
void mareyi_bvh_free(mareyi_bvh *bvh);
/* True when the open segment p + t (q − p), t in (t_lo, t_hi), crosses a triangle that does
 * not use vertex `skip_vertex` (UINT32_MAX: none). */
bool mareyi_bvh_segment_blocked(const mareyi_bvh *bvh, marey_vec3 p, marey_vec3 q, float t_lo,
                                float t_hi, uint32_t skip_vertex);
/* Calls fn(user, triangle) for every triangle whose leaf box overlaps [lo, hi]. */
void mareyi_bvh_query_box(const mareyi_bvh *bvh, const float lo[3], const float hi[3],
                          void (*fn)(void *user, uint32_t triangle), void *user);

/* Segment against one triangle (Möller & Trumbore 1997), t in (t_lo, t_hi). */
bool mareyi_segment_triangle(marey_vec3 p, marey_vec3 d, marey_vec3 a, marey_vec3 b,
                             marey_vec3 c, float t_lo, float t_hi);

/* ---- mesh edges ------------------------------------------------------------------------
 * Every undirected edge once (a < b), sorted by (a, b), with the number of triangles that
 * use it (1: boundary, 2: manifold, more: non-manifold) and, for the cotangent Laplacian,
 * Σ cot of the angles opposite it over those triangles. */
typedef struct mareyi_edge {
    uint32_t a, b;
    uint32_t triangles;
    double cot_sum;
} mareyi_edge;

/* edges: allocated with `allocator` (release with marey_free(allocator, *edges,
 * *count * sizeof **edges)). degenerate (may be NULL) counts triangles with a repeated
 * index or an area of (nearly) zero; their cotangents are left out. */
marey_result mareyi_mesh_edges(const float *positions, uint32_t vertex_count,
                               const uint32_t *indices, uint32_t triangle_count,
                               const marey_allocator *allocator, mareyi_edge **edges,
                               uint32_t *count, uint32_t *degenerate);

/* ---- threads ---------------------------------------------------------------------------
 * Runs fn(user, begin, end) over [0, n) split into thread_count contiguous ranges, one
 * pthread each (the calling thread takes the first). Falls back to one range when a
 * thread cannot be started. */
void mareyi_parallel_for(uint32_t n, uint32_t thread_count,
                         void (*fn)(void *user, uint32_t begin, uint32_t end), void *user);

/* Closest point on segment [a, b] to p (a point when a == b). */
static inline marey_vec3 mareyi_segment_closest(marey_vec3 a, marey_vec3 b, marey_vec3 p)
{
    marey_vec3 ab = marey_vec3_sub(b, a);
    float l2 = marey_vec3_dot(ab, ab);
    if (!(l2 > 0)) return a;
    float t = marey_vec3_dot(marey_vec3_sub(p, a), ab) / l2;
    t = marey_clampf(t, 0.0f, 1.0f);
    return marey_vec3_add(a, marey_vec3_scale(ab, t));
}

static inline marey_vec3 mareyi_vtx(const float *positions, uint32_t i)
{
    return marey_vec3_make(positions[3 * (size_t)i], positions[3 * (size_t)i + 1],
                           positions[3 * (size_t)i + 2]);
}

/* ---- the weights computation, shared by its methods ----------------------------------- */
typedef struct mareyi_weights_ctx {
    const marey_weights_mesh *mesh;
    const marey_bone *bones;
    uint32_t bone_count;
    marey_weights_options opt; /* defaults resolved */
    marey_weights_report *report;
    marey_error *error;
    const marey_allocator *allocator;
    mareyi_bvh bvh;    /* built by the methods that test visibility */
    bool have_bvh;
    float scale;       /* the bounding box diagonal (0 for a single point) */
    /* Per-thread scratch of mareyi_weights_nearest past 256 bones (below, the stack):
     * nearest_slots × 2 × bone_count floats, allocated by mareyi_weights_nearest_all and
     * released by marey_weights_compute. */
    float *nearest_scratch;
    uint32_t nearest_slots;
} mareyi_weights_ctx;

/* Distance from vertex v to bone b. */
float mareyi_weights_bone_distance(const mareyi_weights_ctx *ctx, uint32_t v, uint32_t b);
/* Euclidean weights of vertex v into row[bone_count]. */
void mareyi_weights_euclid_row(const mareyi_weights_ctx *ctx, const float *distances, float *row);
/* Nearest (visible, unless `visible` is false or the options ignore visibility) bones of
 * every vertex in [begin, end): p[v·B + b] = 1/k for the k tied nearest, 0 elsewhere, and
 * nearest[v] = their distance, or −1 when no bone is visible (p row all 0). `slot` picks
 * the scratch (< nearest_slots; 0 outside the threaded pass); only after
 * mareyi_weights_nearest_all succeeded. */
void mareyi_weights_nearest(const mareyi_weights_ctx *ctx, bool visible, uint32_t begin,
                            uint32_t end, float *p, float *nearest, uint32_t slot);
/* The same over every vertex with the options' threads; builds the BVH and the scratch
 * when needed. */
marey_result mareyi_weights_nearest_all(mareyi_weights_ctx *ctx, float *p, float *nearest);
void mareyi_weights_ctx_release(mareyi_weights_ctx *ctx);

/* ---- the built-in sparse solver (weights_solver.c) ---------------------------------------- */
typedef struct mareyi_pcg_stats {
    uint32_t iterations; /* the most of any right-hand side */
    double residual;     /* the largest final ‖b − A x‖ / ‖b‖ (CG's updated residual) */
    bool jacobi;         /* IC(0) broke down: Jacobi preconditioner */
} mareyi_pcg_stats;

/* marey_sparse_spd_solve_pcg with the right-hand sides spread over thread_count threads
 * (scratch allocated up front, so `allocator` is only called from this thread). */
marey_result mareyi_sparse_spd_pcg(const marey_sparse_spd *A, const double *B, uint32_t rhs_count,
                                   double *X, const marey_allocator *allocator,
                                   uint32_t thread_count, mareyi_pcg_stats *stats,
                                   marey_error *error);
double mareyi_pcg_tolerance(uint32_t n);
uint32_t mareyi_pcg_max_iterations(uint32_t n);

/* dense: vertex_count × bone_count, row-major, filled by the method. */
marey_result mareyi_weights_heat(mareyi_weights_ctx *ctx, float *dense);
marey_result mareyi_weights_geodesic(mareyi_weights_ctx *ctx, float *dense);

/* Union-find over the vertices joined by `edges` (those with keep[e] != 0, or all when
 * keep is NULL): comp[v] is a component id in [0, count). Returns the count. */
uint32_t mareyi_components(uint32_t vertex_count, const mareyi_edge *edges, uint32_t edge_count,
                           const uint8_t *keep, uint32_t *comp);

double mareyi_weights_now(void);

#endif
