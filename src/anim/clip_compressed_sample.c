/* Sampling a compressed clip (marey/clip_compress.h) straight from its bytes.
 *
 * A time maps to a grid position f = t / period, a segment (f / 32: O(1), no search) and
 * the two kept samples that bracket f in it (mareyi_mcl_locate). The cursor caches, per
 * track, the segment's dequantisation (v = a + b q, 6 floats) and the two decoded
 * samples, so that sequential playback, which stays between the same two samples for
 * several calls at typical rates, only blends; a new pair of samples costs 6 bit reads
 * per track, a new segment also its 6 dequantisation coefficients per track. The cached
 * floats are those a fresh decode computes, so cached and uncached results are the same
 * bit for bit.
 *
 * The kernel is scalar: per track it is a dozen bit operations and two FMAs per
 * component, then a blend. */
#include "clip_mcl_internal.h"

enum { STATE = 14 }; /* per track: a[3] b[3] va[4] vb[4] */

marey_result marey_mcl_cursor_init(marey_mcl_cursor *cursor, const marey_mcl *clip,
                                   const marey_allocator *allocator)
{
    if (!cursor || !clip) return MAREY_ERROR_INVALID_ARGUMENT;
    memset(cursor, 0, sizeof *cursor);
    marey_allocator al = allocator ? *allocator : (marey_allocator){0};
    size_t T = clip->track_count;
    size_t sz = T * (STATE * sizeof(float) + sizeof(uint32_t) + 3) + 16;
    uint8_t *p = marey_alloc(&al, sz);
    if (!p) return MAREY_ERROR_OUT_OF_MEMORY;
    cursor->clip = clip;
    cursor->track_state = (float *)p;
    cursor->bit_offset = (uint32_t *)(p + T * STATE * sizeof(float));
    cursor->bits = p + T * (STATE * sizeof(float) + sizeof(uint32_t));
    cursor->allocator = al;
    cursor->alloc_size = sz;
    marey_mcl_cursor_reset(cursor);
    return MAREY_OK;
}

void marey_mcl_cursor_reset(marey_mcl_cursor *cursor)
{
    if (!cursor) return;
    cursor->segment = UINT32_MAX;
    cursor->sample = UINT32_MAX;
}

void marey_mcl_cursor_free(marey_mcl_cursor *cursor)
{
    if (!cursor) return;
    if (cursor->track_state) marey_free(&cursor->allocator, cursor->track_state, cursor->alloc_size);
    memset(cursor, 0, sizeof *cursor);
}

/* The segment's per-track coefficients and bit offsets into the cursor. */
static void load_segment(const marey_mcl *clip, uint32_t s, marey_mcl_cursor *cur)
{
    const struct mareyi_mcl_segment *sg = &clip->segments[s];
    uint32_t off = 0;
    for (uint32_t k = 0; k < clip->track_count; k++) {
        const struct mareyi_mcl_track *tr = &clip->tracks[k];
        float *st = cur->track_state + (size_t)k * STATE;
        const uint8_t *rg = sg->ranges + (size_t)k * 6;
        cur->bit_offset[k] = off;
        for (int c = 0; c < 3; c++) {
            uint32_t b = mareyi_mcl_component_bits(sg->bits, k, c);
            mareyi_mcl_dequant(tr->min[c], tr->ext[c], rg[c], rg[3 + c], b, &st[c], &st[3 + c]);
            cur->bits[3 * k + (uint32_t)c] = (uint8_t)b;
            off += b;
        }
    }
    cur->frame_bits = sg->frame_bits;
    cur->segment = s;
    cur->sample = UINT32_MAX;
}

static void decode_sample(const struct mareyi_mcl_segment *sg, const marey_mcl_cursor *cur, uint32_t k,
                          uint32_t m, int rotation, float *v)
{
    const float *st = cur->track_state + (size_t)k * STATE;
    const uint8_t *b = cur->bits + 3 * (size_t)k;
    size_t o = (size_t)m * cur->frame_bits + cur->bit_offset[k];
    uint32_t q[3] = {mareyi_mcl_read_bits(sg->samples, o, b[0]), mareyi_mcl_read_bits(sg->samples, o + b[0], b[1]),
                     mareyi_mcl_read_bits(sg->samples, o + b[0] + b[1], b[2])};
    mareyi_mcl_value(st, st + 3, q, rotation, v);
}

marey_result marey_mcl_sample(const marey_mcl *clip, float t, marey_clip_wrap wrap, marey_mcl_cursor *cursor,
                              marey_transform *pose, uint32_t joint_count)
{
    if (!clip || !cursor || !pose || cursor->clip != clip || joint_count != clip->joint_count)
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
    memcpy(pose, clip->base, (size_t)joint_count * sizeof *pose);
    if (cursor->segment != s) load_segment(clip, s, cursor);
    uint32_t T = clip->track_count;
    uint32_t mb = sg->sample_count > 1 ? m + 1 : m;
    if (cursor->sample != m) {
        for (uint32_t k = 0; k < T; k++) {
            float *st = cursor->track_state + (size_t)k * STATE;
            int rot = clip->tracks[k].channel == MAREYI_MCL_ROTATION;
            decode_sample(sg, cursor, k, m, rot, st + 6);
            decode_sample(sg, cursor, k, mb, rot, st + 10);
            if (clip->tracks[k].relative) {
                mareyi_mcl_unrelative(clip->tracks[k].basis, st + 6);
                mareyi_mcl_unrelative(clip->tracks[k].basis, st + 10);
            }
        }
        cursor->sample = m;
    }
    for (uint32_t k = 0; k < T; k++) {
        const struct mareyi_mcl_track *tr = &clip->tracks[k];
        const float *st = cursor->track_state + (size_t)k * STATE;
        float v[4];
        int rot = tr->channel == MAREYI_MCL_ROTATION;
        mareyi_mcl_blend(st + 6, st + 10, u, rot, tr->step, v);
        marey_transform *x = &pose[tr->joint];
        if (rot)
            x->rotation = marey_quat_make(v[0], v[1], v[2], v[3]);
        else if (tr->channel == MAREYI_MCL_TRANSLATION)
            x->translation = marey_vec3_make(v[0], v[1], v[2]);
        else
            x->scale = marey_vec3_make(v[0], v[1], v[2]);
    }
    return MAREY_OK;
}
