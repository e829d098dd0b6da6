/* Blend shapes: p' = p₀ + Σ_k w_k d_k (marey/morph.h). The loops are plain streams that
 * the compiler vectorises; accumulation is target by target into the output, so the cost
 * is one pass per active (non-zero weight) target. */
#include "marey/morph.h"

#include "internal.h"

#include <math.h>
#include <string.h>

marey_result marey_morph_validate(const marey_morph_job *job, marey_error *error)
{
    if (!job) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "morph job is NULL");
    if (job->target_count && !job->dense == !job->sparse)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "exactly one of dense and sparse must hold the %u targets",
                           job->target_count);
    if ((job->out_positions && !job->base_positions) || (job->out_normals && !job->base_normals) ||
        (job->out_tangents && !job->base_tangents))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "an output has no base array");
    if (job->sparse) {
        for (uint32_t t = 0; t < job->target_count; t++) {
            const marey_morph_sparse_target *s = &job->sparse[t];
            if (s->count && !s->indices)
                return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "sparse target %u has no indices", t);
            for (uint32_t i = 0; i < s->count; i++) {
                if (s->indices[i] >= job->vertex_count)
                    return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                       "sparse target %u: index %u >= vertex count %u", t,
                                       s->indices[i], job->vertex_count);
                if (i && s->indices[i] <= s->indices[i - 1])
                    return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                       "sparse target %u: indices not ascending at %u", t, i);
            }
        }
    }
    return MAREY_OK;
}

static void renormalize(float *v, size_t stride_floats, uint32_t begin, uint32_t end)
{
    for (uint32_t i = begin; i < end; i++) {
        float *n = v + (size_t)i * stride_floats;
        float l2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
        if (l2 > 0.0f && isfinite(l2)) {
            float s = 1.0f / sqrtf(l2);
            n[0] *= s;
            n[1] *= s;
            n[2] *= s;
        }
    }
}

/* out[begin..end) (xyz at stride `so` floats) = base + Σ w_k d_k for one attribute. */
static void apply_attribute(const marey_morph_job *job, int attr, const float *base, float *out,
                            size_t so, uint32_t begin, uint32_t end)
{
    if (out != base) {
        if (so == 3) {
            memcpy(out + (size_t)begin * 3, base + (size_t)begin * 3, (size_t)(end - begin) * 12);
        } else {
            memcpy(out + (size_t)begin * so, base + (size_t)begin * so, (size_t)(end - begin) * so * 4);
        }
    }
    if (!job->weights) return;
    for (uint32_t t = 0; t < job->target_count; t++) {
        float w = job->weights[t];
        if (w == 0.0f) continue;
        if (job->dense) {
            const marey_morph_target *d = &job->dense[t];
            const float *delta = attr == 0 ? d->positions : attr == 1 ? d->normals : d->tangents;
            if (!delta) continue;
            if (so == 3) {
                float *restrict o = out + (size_t)begin * 3;
                const float *restrict dd = delta + (size_t)begin * 3;
                size_t n = (size_t)(end - begin) * 3;
                for (size_t i = 0; i < n; i++) o[i] += w * dd[i];
            } else {
                for (uint32_t i = begin; i < end; i++)
                    for (int c = 0; c < 3; c++) out[(size_t)i * so + c] += w * delta[(size_t)i * 3 + c];
            }
        } else {
            const marey_morph_sparse_target *s = &job->sparse[t];
            const float *delta = attr == 0 ? s->positions : attr == 1 ? s->normals : s->tangents;
            if (!delta || !s->count) continue;
            /* first index >= begin */
            uint32_t lo = 0, hi = s->count;
            while (lo < hi) {
                uint32_t mid = lo + (hi - lo) / 2;
                if (s->indices[mid] < begin) lo = mid + 1;
                else hi = mid;
            }
            for (uint32_t i = lo; i < s->count && s->indices[i] < end; i++) {
                float *o = out + (size_t)s->indices[i] * so;
                for (int c = 0; c < 3; c++) o[c] += w * delta[(size_t)i * 3 + c];
            }
        }
    }
}

void marey_morph_apply(const marey_morph_job *job, uint32_t begin, uint32_t end)
{
    if (!job) return;
    if (end > job->vertex_count) end = job->vertex_count;
    if (begin >= end) return;
    if (job->out_positions) apply_attribute(job, 0, job->base_positions, job->out_positions, 3, begin, end);
    if (job->out_normals) {
        apply_attribute(job, 1, job->base_normals, job->out_normals, 3, begin, end);
        if (!job->no_renormalize) renormalize(job->out_normals, 3, begin, end);
    }
    if (job->out_tangents) {
        apply_attribute(job, 2, job->base_tangents, job->out_tangents, 4, begin, end);
        if (!job->no_renormalize) renormalize(job->out_tangents, 4, begin, end);
    }
}

static bool moves(const marey_morph_target *d, uint32_t i, float threshold, float *largest)
{
    const float *a[3] = {d->positions, d->normals, d->tangents};
    float m = 0.0f;
    for (int k = 0; k < 3; k++)
        if (a[k])
            for (int c = 0; c < 3; c++) m = fmaxf(m, fabsf(a[k][(size_t)i * 3 + c]));
    if (largest) *largest = m;
    return m > threshold;
}

uint32_t marey_morph_sparse_count(const marey_morph_target *dense, uint32_t vertex_count, float threshold)
{
    if (!dense) return 0;
    uint32_t n = 0;
    for (uint32_t i = 0; i < vertex_count; i++) n += moves(dense, i, threshold, NULL);
    return n;
}

void marey_morph_sparse_fill(const marey_morph_target *dense, uint32_t vertex_count, float threshold,
                             uint32_t *indices, float *positions, float *normals, float *tangents,
                             marey_morph_sparse_target *out, float *max_dropped)
{
    float dropped = 0.0f;
    uint32_t n = 0;
    if (dense && indices) {
        for (uint32_t i = 0; i < vertex_count; i++) {
            float m;
            if (!moves(dense, i, threshold, &m)) {
                dropped = fmaxf(dropped, m);
                continue;
            }
            indices[n] = i;
            if (dense->positions && positions) memcpy(positions + 3 * (size_t)n, dense->positions + 3 * (size_t)i, 12);
            if (dense->normals && normals) memcpy(normals + 3 * (size_t)n, dense->normals + 3 * (size_t)i, 12);
            if (dense->tangents && tangents) memcpy(tangents + 3 * (size_t)n, dense->tangents + 3 * (size_t)i, 12);
            n++;
        }
    }
    if (out) {
        memset(out, 0, sizeof *out);
        out->count = n;
        out->indices = indices;
        out->positions = dense && dense->positions ? positions : NULL;
        out->normals = dense && dense->normals ? normals : NULL;
        out->tangents = dense && dense->tangents ? tangents : NULL;
    }
    if (max_dropped) *max_dropped = dropped;
}

/* Targets of a mesh: the largest target_count over its primitives (glTF requires them
 * equal; a loader may have kept a mismatch). */
static uint32_t mesh_targets(const marey_mesh *m)
{
    uint32_t n = m->weight_count;
    for (uint32_t p = 0; p < m->primitive_count; p++)
        if (m->primitives[p].target_count > n) n = m->primitives[p].target_count;
    return n;
}

uint32_t marey_morph_weights_init(const marey_asset *asset, uint32_t *offsets, float *weights,
                                  marey_morph_weights *out)
{
    if (!asset) return 0;
    uint32_t jc = asset->skeleton.joint_count, total = 0;
    if (offsets)
        for (uint32_t j = 0; j < jc; j++) offsets[j] = MAREY_NO_MORPH;
    for (uint32_t i = 0; i < asset->node_count; i++) {
        const marey_node *nd = &asset->nodes[i];
        if (nd->mesh < 0 || (uint32_t)nd->mesh >= asset->mesh_count) continue;
        const marey_mesh *m = &asset->meshes[nd->mesh];
        uint32_t n = mesh_targets(m);
        if (!n) continue;
        if (offsets && nd->joint < jc) offsets[nd->joint] = total;
        if (weights) {
            for (uint32_t k = 0; k < n; k++) {
                float w = 0.0f;
                if (nd->weight_count) w = k < nd->weight_count ? nd->weights[k] : 0.0f;
                else if (k < m->weight_count) w = m->weights[k];
                weights[total + k] = w;
            }
        }
        total += n;
    }
    if (out) {
        out->weights = weights;
        out->count = total;
        out->offsets = offsets;
    }
    return total;
}

const float *marey_morph_weights_of_node(const marey_asset *asset, const marey_morph_weights *morph,
                                         uint32_t node, uint32_t *count)
{
    if (count) *count = 0;
    if (!asset || !morph || !morph->weights || !morph->offsets || node >= asset->node_count) return NULL;
    const marey_node *nd = &asset->nodes[node];
    if (nd->mesh < 0 || (uint32_t)nd->mesh >= asset->mesh_count || nd->joint >= asset->skeleton.joint_count)
        return NULL;
    uint32_t off = morph->offsets[nd->joint];
    uint32_t n = mesh_targets(&asset->meshes[nd->mesh]);
    if (off == MAREY_NO_MORPH || off > morph->count || n > morph->count - off) return NULL;
    if (count) *count = n;
    return morph->weights + off;
}
