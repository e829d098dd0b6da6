/* Self-intersection count of a triangle mesh: candidate pairs from a BVH, an exact-enough
 * edge-against-triangle test for each. Used to measure what implicit skinning prevents. */
#include "internal.h"
#include "weights_internal.h"

#include "marey/implicit.h"

#include <float.h>
#include <math.h>
#include <string.h>

typedef struct isect_job {
    const mareyi_bvh *bvh;
    const float *pos;
    const uint32_t *idx;
    uint64_t count;
    uint32_t current;
} isect_job;

/* Two triangles that share no vertex intersect (when not coplanar) exactly when some edge
 * of one crosses the other: their intersection is a segment whose ends lie on edges. */
static bool tri_tri(const float *pos, const uint32_t *a, const uint32_t *b)
{
    marey_vec3 A[3] = {mareyi_vtx(pos, a[0]), mareyi_vtx(pos, a[1]), mareyi_vtx(pos, a[2])};
    marey_vec3 B[3] = {mareyi_vtx(pos, b[0]), mareyi_vtx(pos, b[1]), mareyi_vtx(pos, b[2])};
    for (int e = 0; e < 3; e++) {
        marey_vec3 p = A[e], d = marey_vec3_sub(A[(e + 1) % 3], A[e]);
        if (mareyi_segment_triangle(p, d, B[0], B[1], B[2], 0.0f, 1.0f)) return true;
        p = B[e], d = marey_vec3_sub(B[(e + 1) % 3], B[e]);
        if (mareyi_segment_triangle(p, d, A[0], A[1], A[2], 0.0f, 1.0f)) return true;
    }
    return false;
}

static void visit(void *user, uint32_t other)
{
    isect_job *j = user;
    /* each unordered pair once */
    if (other <= j->current) return;
    const uint32_t *a = j->idx + 3 * (size_t)j->current, *b = j->idx + 3 * (size_t)other;
    for (int x = 0; x < 3; x++)
        for (int y = 0; y < 3; y++)
            if (a[x] == b[y]) return;
    if (tri_tri(j->pos, a, b)) j->count++;
}

marey_result marey_implicit_count_self_intersections(const float *positions, uint32_t vertex_count,
                                                     const uint32_t *indices, uint32_t triangle_count,
                                                     const marey_allocator *allocator,
                                                     uint64_t *out_pairs, marey_error *error)
{
    if (!out_pairs || (triangle_count && (!positions || !indices)))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "NULL mesh or output");
    *out_pairs = 0;
    for (size_t t = 0; t < 3 * (size_t)triangle_count; t++)
        if (indices[t] >= vertex_count)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "triangle %zu: index %u >= vertex count %u",
                               t / 3, indices[t], vertex_count);
    mareyi_bvh bvh;
    marey_result r = mareyi_bvh_build(&bvh, positions, indices, triangle_count, allocator);
    if (r != MAREY_OK) return mareyi_fail(error, r, "out of memory (BVH)");
    isect_job j = {&bvh, positions, indices, 0, 0};
    for (uint32_t t = 0; t < triangle_count; t++) {
        float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
        for (int k = 0; k < 3; k++)
            for (int c = 0; c < 3; c++) {
                float x = positions[3 * (size_t)indices[3 * (size_t)t + k] + c];
                lo[c] = fminf(lo[c], x);
                hi[c] = fmaxf(hi[c], x);
            }
        j.current = t;
        mareyi_bvh_query_box(&bvh, lo, hi, visit, &j);
    }
    mareyi_bvh_free(&bvh);
    *out_pairs = j.count;
    return MAREY_OK;
}
