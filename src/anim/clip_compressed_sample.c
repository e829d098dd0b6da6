/* Sampling a compressed clip (marey/clip_compress.h) straight from its bytes: the cursor,
 * the scalar kernels (the reference of clip_compressed_sample_avx2.c) and the dispatch.
 *
 * A time maps to a grid position f = t / period, a segment (f / 16: O(1), no search) and
 * the two kept samples that bracket f in it (mareyi_mcl_locate). Three kernels do the
 * rest, each over the tracks in blocks of 8 (clip_mcl_internal.h):
 *   segment  on entering a segment: each component's bits, bit offset inside a sample
 *            and dequantisation v = a + b q (6 floats a track, one division each);
 *   decode   a kept sample of every track (three bit reads a track, v = a + b q, w from
 *            the unit norm, g r for relative tracks) into the cursor's slot for it;
 *   blend    the two samples at u (lerp, or the corrected nlerp) into the pose.
 * The cursor keeps the segment and each kept sample decoded so far (a bit mask), so
 * sequential playback decodes each sample of a segment once, however many calls fall
 * between two samples, and a random time decodes at most two. Every cached float is what
 * a fresh decode computes, so cached and uncached results are the same bit for bit.
 *
 * Measured before the AVX2 kernel (perf, cmu_12_01_walk at 60 Hz): the sampling time was
 * about 40% decoding (bit reads, the w square root) and most of the rest the blend's
 * dependent square root and division, one track after another; the kernel does 8 of each
 * at once. */
#include "clip_mcl_internal.h"
#include "cpu.h"

/* Kept samples of the segment with the most. */
static uint32_t max_samples(const marey_mcl *clip)
{
    uint32_t n = 1;
    for (uint32_t s = 0; s < clip->segment_count; s++)
        if (clip->segments[s].sample_count > n) n = clip->segments[s].sample_count;
    return n;
}

marey_result marey_mcl_cursor_init(marey_mcl_cursor *cursor, const marey_mcl *clip,
                                   const marey_allocator *allocator)
{
    if (!cursor || !clip) return MAREY_ERROR_INVALID_ARGUMENT;
    memset(cursor, 0, sizeof *cursor);
    marey_allocator al = allocator ? *allocator : (marey_allocator){0};
    const size_t B = clip->block_count, slots = max_samples(clip);
    const size_t lanes_size = B * sizeof(struct mareyi_mcl_lanes);
    /* 32 bytes of slack to align the tables for the AVX2 kernel's 32-byte rows. */
    size_t sz = lanes_size + slots * B * MAREYI_MCL_SAMPLE_FLOATS * sizeof(float) + 32;
    uint8_t *p = marey_alloc(&al, sz);
    if (!p) return MAREY_ERROR_OUT_OF_MEMORY;
    /* Zeroed: lanes a kernel reads but never stores (padding) hold numbers, not garbage. */
    memset(p, 0, sz);
    uint8_t *q = p + ((32 - ((uintptr_t)p & 31)) & 31);
    cursor->clip = clip;
    cursor->lanes = (struct mareyi_mcl_lanes *)q;
    cursor->samples = (float *)(q + lanes_size);
    cursor->memory = p;
    cursor->allocator = al;
    cursor->alloc_size = sz;
    marey_mcl_cursor_reset(cursor);
    return MAREY_OK;
}

void marey_mcl_cursor_reset(marey_mcl_cursor *cursor)
{
    if (!cursor) return;
    cursor->segment = UINT32_MAX;
    cursor->decoded = 0;
}

void marey_mcl_cursor_free(marey_mcl_cursor *cursor)
{
    if (!cursor) return;
    if (cursor->memory) marey_free(&cursor->allocator, cursor->memory, cursor->alloc_size);
    memset(cursor, 0, sizeof *cursor);
}

/* ---- the scalar kernels ------------------------------------------------------------------- */

void mareyi_mcl_segment_scalar(const marey_mcl *clip, const struct mareyi_mcl_segment *sg,
                               struct mareyi_mcl_lanes *lanes)
{
    const uint32_t L = MAREYI_MCL_LANES;
    uint32_t off = 0;
    for (uint32_t b = 0; b < clip->block_count; b++) {
        const struct mareyi_mcl_block *bk = &clip->blocks[b];
        struct mareyi_mcl_lanes *ln = &lanes[b];
        for (uint32_t l = 0; l < bk->lanes; l++) {
            uint32_t k = b * L + l;
            const struct mareyi_mcl_track *tr = &clip->tracks[k];
            const uint8_t *rg = sg->ranges + (size_t)k * 6;
            for (int c = 0; c < 3; c++) {
                uint32_t bits = mareyi_mcl_component_bits(sg->bits, k, c);
                mareyi_mcl_dequant(tr->min[c], tr->ext[c], rg[c], rg[3 + c], bits, &ln->a[c][l], &ln->b[c][l]);
                ln->off[c][l] = off;
                ln->mask[c][l] = (1u << bits) - 1u;
                off += bits;
            }
        }
        for (uint32_t l = bk->lanes; l < L; l++)
            for (int c = 0; c < 3; c++) {
                ln->a[c][l] = ln->a[c][bk->lanes - 1];
                ln->b[c][l] = ln->b[c][bk->lanes - 1];
                ln->off[c][l] = ln->off[c][bk->lanes - 1];
                ln->mask[c][l] = ln->mask[c][bk->lanes - 1];
            }
    }
}

static void decode_one(const marey_mcl *clip, const struct mareyi_mcl_segment *sg,
                       const struct mareyi_mcl_lanes *lanes, uint32_t m, float *slot)
{
    const uint32_t L = MAREYI_MCL_LANES;
    const size_t base = (size_t)m * sg->frame_bits;
    for (uint32_t b = 0; b < clip->block_count; b++) {
        const struct mareyi_mcl_block *bk = &clip->blocks[b];
        const struct mareyi_mcl_lanes *ln = &lanes[b];
        float *out = slot + (size_t)b * MAREYI_MCL_SAMPLE_FLOATS;
        for (uint32_t l = 0; l < L; l++) {
            uint32_t q[3];
            for (int c = 0; c < 3; c++) {
                size_t o = base + ln->off[c][l];
                const uint8_t *s = sg->samples + (o >> 3);
                uint32_t w = (uint32_t)s[0] | (uint32_t)s[1] << 8 | (uint32_t)s[2] << 16 | (uint32_t)s[3] << 24;
                q[c] = (w >> (o & 7)) & ln->mask[c][l];
            }
            const float a[3] = {ln->a[0][l], ln->a[1][l], ln->a[2][l]};
            const float bb[3] = {ln->b[0][l], ln->b[1][l], ln->b[2][l]};
            float v[4];
            mareyi_mcl_value(a, bb, q, bk->rotation[l] != 0, v);
            if (bk->relative[l]) {
                const float g[4] = {bk->basis[0][l], bk->basis[1][l], bk->basis[2][l], bk->basis[3][l]};
                mareyi_mcl_unrelative(g, v);
            }
            for (int c = 0; c < 4; c++) out[(uint32_t)c * L + l] = v[c];
        }
    }
}

void mareyi_mcl_decode_scalar(const marey_mcl *clip, const struct mareyi_mcl_segment *sg,
                              const struct mareyi_mcl_lanes *lanes, uint32_t count, const uint32_t *m,
                              float *const *slots)
{
    for (uint32_t i = 0; i < count; i++) decode_one(clip, sg, lanes, m[i], slots[i]);
}

void mareyi_mcl_blend_scalar(const marey_mcl *clip, const float *sa, const float *sb, float u,
                             marey_transform *pose)
{
    const uint32_t L = MAREYI_MCL_LANES;
    for (uint32_t b = 0; b < clip->block_count; b++) {
        const struct mareyi_mcl_block *bk = &clip->blocks[b];
        const float *pa = sa + (size_t)b * MAREYI_MCL_SAMPLE_FLOATS, *pb = sb + (size_t)b * MAREYI_MCL_SAMPLE_FLOATS;
        for (uint32_t l = 0; l < bk->lanes; l++) {
            const float va[4] = {pa[l], pa[L + l], pa[2 * L + l], pa[3 * L + l]};
            const float vb[4] = {pb[l], pb[L + l], pb[2 * L + l], pb[3 * L + l]};
            float v[4];
            int rot = bk->rotation[l] != 0;
            mareyi_mcl_blend(va, vb, u, rot, bk->step[l] != 0, v);
            float *dst = (float *)((uint8_t *)pose + bk->offset[l]);
            memcpy(dst, v, (rot ? 4 : 3) * sizeof(float));
        }
    }
}

/* ---- dispatch ----------------------------------------------------------------------------- */

typedef struct kernels {
    void (*segment)(const marey_mcl *, const struct mareyi_mcl_segment *, struct mareyi_mcl_lanes *);
    void (*decode)(const marey_mcl *, const struct mareyi_mcl_segment *, const struct mareyi_mcl_lanes *, uint32_t,
                   const uint32_t *, float *const *);
    void (*blend)(const marey_mcl *, const float *, const float *, float, marey_transform *);
} kernels;

#define KERNELS(suffix) {mareyi_mcl_segment_##suffix, mareyi_mcl_decode_##suffix, mareyi_mcl_blend_##suffix}
static const kernels scalar_kernels = KERNELS(scalar);
#ifndef MAREY_NO_SIMD
static const kernels avx2_kernels = KERNELS(avx2), avx512_kernels = KERNELS(avx512);
#endif

static const kernels *kernels_for(marey_simd_level level)
{
    switch (level) {
#ifndef MAREY_NO_SIMD
    case MAREY_SIMD_AVX512: return &avx512_kernels;
    case MAREY_SIMD_AVX2: return &avx2_kernels;
#endif
    default: return &scalar_kernels;
    }
}

marey_result marey_mcl_sample(const marey_mcl *clip, float t, marey_clip_wrap wrap, marey_mcl_cursor *cursor,
                              marey_transform *pose, uint32_t joint_count)
{
    if (!clip || !cursor || !pose || cursor->clip != clip || !cursor->memory || joint_count != clip->joint_count)
        return MAREY_ERROR_INVALID_ARGUMENT;
    marey_clip c = {0};
    c.duration = clip->duration;
    float lt = marey_clip_local_time(&c, t, wrap);
    /* Grid frame i is at i * period, the last one at the duration (a last interval that
     * may be shorter than the others, so that keys on a 1/rate grid stay on it). */
    double f = clip->period > 0 ? (double)lt / clip->period : 0.0;
    double last = (double)(clip->frame_count - 1);
    if (clip->frame_count >= 2 && f > last - 1) {
        double t0 = (last - 1) * clip->period, span = (double)clip->duration - t0;
        f = span > 0 ? last - 1 + ((double)lt - t0) / span : last;
    }
    if (!(f > 0)) f = 0;
    if (f > last) f = last;
    uint32_t s = (uint32_t)(f / MAREYI_MCL_SEGMENT_FRAMES);
    if (s >= clip->segment_count) s = clip->segment_count - 1;
    const struct mareyi_mcl_segment *sg = &clip->segments[s];
    uint32_t m;
    float u;
    mareyi_mcl_locate(sg->length, sg->stride, sg->sample_count, (float)(f - (double)sg->first_frame), &m, &u);
    uint32_t mb = sg->sample_count > 1 ? m + 1 : m;
    memcpy(pose, clip->base, (size_t)joint_count * sizeof *pose);
    if (!clip->block_count) return MAREY_OK;
    const kernels *k = kernels_for(mareyi_simd_level());
    if (cursor->segment != s) {
        k->segment(clip, sg, cursor->lanes);
        cursor->segment = s;
        cursor->decoded = 0;
    }
    const size_t slot = (size_t)clip->block_count * MAREYI_MCL_SAMPLE_FLOATS;
    float *sa = cursor->samples + m * slot, *sb = cursor->samples + mb * slot;
    uint32_t want[2], n = 0;
    float *slots[2];
    if (!(cursor->decoded >> m & 1u)) want[n] = m, slots[n++] = sa;
    if (mb != m && !(cursor->decoded >> mb & 1u)) want[n] = mb, slots[n++] = sb;
    if (n) k->decode(clip, sg, cursor->lanes, n, want, slots);
    cursor->decoded |= 1u << m | 1u << mb;
    k->blend(clip, sa, sb, u, pose);
    return MAREY_OK;
}
