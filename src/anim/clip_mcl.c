/* The .mcl format (layout in clip_mcl_internal.h): writing to memory and loading from
 * memory. Core does no file I/O; src/io/mcl_file.c reads and writes files.
 *
 * The loader trusts nothing: every count is checked against the bytes that are there
 * before anything is allocated from it (64-bit arithmetic, so no product overflows), and
 * every segment is checked so that the runtime's reads (one unaligned 32-bit load per
 * component) stay inside the file. */
#include "clip_mcl_internal.h"

#include <float.h>

static const uint8_t mcl_magic[4] = {'M', 'C', 'L', 0x1A};

uint32_t mareyi_crc32(const uint8_t *data, size_t size)
{
    /* The CRC-32 table for 4 bits at a time: t[i] = crc of nibble i (two steps a byte). */
    static const uint32_t t[16] = {
        0x00000000u, 0x1DB71064u, 0x3B6E20C8u, 0x26D930ACu, 0x76DC4190u, 0x6B6B51F4u,
        0x4DB26158u, 0x5005713Cu, 0xEDB88320u, 0xF00F9344u, 0xD6D6A3E8u, 0xCB61B38Cu,
        0x9B64C2B0u, 0x86D3D2D4u, 0xA00AE278u, 0xBDBDF21Cu};
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < size; i++) {
        c ^= data[i];
        c = t[c & 15] ^ (c >> 4);
        c = t[c & 15] ^ (c >> 4);
    }
    return c ^ 0xFFFFFFFFu;
}

/* ---- little-endian access ----------------------------------------------------------------- */
static void put_u16(uint8_t *p, uint32_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); }
static void put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static void put_f32(uint8_t *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, 4);
    put_u32(p, v);
}
static void put_f64(uint8_t *p, double d)
{
    uint64_t v;
    memcpy(&v, &d, 8);
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static uint32_t get_u16(const uint8_t *p) { return (uint32_t)p[0] | (uint32_t)p[1] << 8; }
static uint32_t get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static float get_f32(const uint8_t *p)
{
    uint32_t v = get_u32(p);
    float f;
    memcpy(&f, &v, 4);
    return f;
}
static double get_f64(const uint8_t *p)
{
    uint64_t v = 0;
    for (int i = 0; i < 8; i++) v |= (uint64_t)p[i] << (8 * i);
    double d;
    memcpy(&d, &v, 8);
    return d;
}

static size_t align4(size_t n) { return (n + 3) & ~(size_t)3; }

/* Bytes of a segment's data: header (bits and ranges) + samples + 4 spare, to a multiple of 4. */
static uint64_t segment_bytes(uint64_t tracks, uint64_t frame_bits, uint64_t count)
{
    uint64_t head = tracks * 8;
    return head + ((frame_bits * count + 7) / 8 + 4 + 3) / 4 * 4;
}

/* ---- writing ------------------------------------------------------------------------------ */
marey_result mareyi_mcl_write(const mareyi_mcl_desc *d, const marey_allocator *allocator,
                              marey_buffer *out, marey_error *error)
{
    memset(out, 0, sizeof *out);
    uint32_t J = d->joint_count, T = d->track_count;
    size_t names = strlen(d->name ? d->name : "") + 1;
    for (uint32_t j = 0; j < J; j++) names += strlen(d->names && d->names[j] ? d->names[j] : "") + 1;
    names = align4(names);
    uint32_t constants = 0;
    for (size_t c = 0; c < (size_t)J * 3; c++) constants += d->kinds[c] == MAREYI_MCL_CONSTANT;
    uint32_t relative = 0;
    for (uint32_t k = 0; k < T; k++) relative += d->tracks[k].relative != 0;
    size_t at = MAREYI_MCL_HEADER_SIZE + (size_t)J * MAREYI_MCL_JOINT_SIZE + names +
                (size_t)constants * 12 + (size_t)T * MAREYI_MCL_TRACK_SIZE + (size_t)relative * 16 +
                (size_t)d->segment_count * MAREYI_MCL_SEGMENT_SIZE;
    size_t seg_start = at;
    for (uint32_t s = 0; s < d->segment_count; s++) {
        const mareyi_mcl_segment_desc *sd = &d->segments[s];
        uint64_t fb = 0;
        for (uint32_t k = 0; k < 3 * T; k++) fb += sd->bits[k];
        at += (size_t)segment_bytes(T, fb, sd->sample_count);
    }
    if (at > UINT32_MAX) return mareyi_fail(error, MAREY_ERROR_LIMIT, "%zu bytes: too large for .mcl", at);
    marey_allocator al = allocator ? *allocator : (marey_allocator){0};
    uint8_t *p = marey_alloc(&al, at + 1);
    if (!p) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (%zu bytes)", at);
    memset(p, 0, at + 1);
    memcpy(p, mcl_magic, 4);
    put_u16(p + 4, MAREY_MCL_VERSION);
    put_u16(p + 6, MAREYI_MCL_HEADER_SIZE);
    put_u32(p + 8, (uint32_t)at);
    put_u32(p + 16, J);
    put_u32(p + 20, T);
    put_u32(p + 24, d->frame_count);
    put_u32(p + 28, d->segment_count);
    put_u32(p + 32, MAREYI_MCL_SEGMENT_FRAMES);
    put_u32(p + 36, (uint32_t)names);
    put_f64(p + 40, d->period);
    put_f32(p + 48, d->duration);
    put_f32(p + 52, d->error);
    put_f32(p + 56, d->distance);
    put_u32(p + 60, constants);
    uint8_t *w = p + MAREYI_MCL_HEADER_SIZE;
    for (uint32_t j = 0; j < J; j++, w += MAREYI_MCL_JOINT_SIZE) {
        put_u32(w, (uint32_t)d->parents[j]);
        for (int c = 0; c < 3; c++) w[4 + c] = d->kinds[(size_t)j * 3 + (size_t)c];
    }
    {
        uint8_t *n0 = w;
        size_t l = strlen(d->name ? d->name : "");
        memcpy(w, d->name ? d->name : "", l);
        w += l + 1;
        for (uint32_t j = 0; j < J; j++) {
            const char *s = d->names && d->names[j] ? d->names[j] : "";
            l = strlen(s);
            memcpy(w, s, l);
            w += l + 1;
        }
        w = n0 + names;
    }
    for (size_t c = 0; c < (size_t)J * 3; c++) {
        if (d->kinds[c] != MAREYI_MCL_CONSTANT) continue;
        for (int i = 0; i < 3; i++, w += 4) put_f32(w, d->constants[c * 3 + (size_t)i]);
    }
    for (uint32_t k = 0; k < T; k++, w += MAREYI_MCL_TRACK_SIZE) {
        const struct mareyi_mcl_track *tr = &d->tracks[k];
        put_u16(w, tr->joint);
        w[2] = tr->channel;
        w[3] = (uint8_t)((tr->step ? 1 : 0) | (tr->relative ? 2 : 0));
        for (int i = 0; i < 3; i++) {
            put_f32(w + 4 + 4 * i, tr->min[i]);
            put_f32(w + 16 + 4 * i, tr->ext[i]);
        }
    }
    for (uint32_t k = 0; k < T; k++)
        if (d->tracks[k].relative)
            for (int i = 0; i < 4; i++, w += 4) put_f32(w, d->tracks[k].basis[i]);
    size_t off = seg_start;
    for (uint32_t s = 0; s < d->segment_count; s++, w += MAREYI_MCL_SEGMENT_SIZE) {
        const mareyi_mcl_segment_desc *sd = &d->segments[s];
        uint64_t fb = 0;
        for (uint32_t k = 0; k < 3 * T; k++) fb += sd->bits[k];
        size_t size = (size_t)segment_bytes(T, fb, sd->sample_count);
        put_u32(w, (uint32_t)off);
        put_u32(w + 4, (uint32_t)size);
        put_u16(w + 8, sd->stride);
        put_u16(w + 10, sd->sample_count);
        uint8_t *sp = p + off;
        for (uint32_t k = 0; k < T; k++)
            put_u16(sp + 2 * k, (uint32_t)sd->bits[3 * k] | (uint32_t)sd->bits[3 * k + 1] << 5 |
                                    (uint32_t)sd->bits[3 * k + 2] << 10);
        memcpy(sp + 2 * T, sd->ranges, (size_t)T * 6);
        uint8_t *bits = sp + (size_t)T * 8;
        size_t bo = 0;
        for (uint32_t m = 0; m < sd->sample_count; m++)
            for (uint32_t k = 0; k < T; k++)
                for (int c = 0; c < 3; c++) {
                    uint32_t b = sd->bits[3 * k + (uint32_t)c], q = sd->q[((size_t)m * T + k) * 3 + (size_t)c];
                    for (uint32_t i = 0; i < b; i++, bo++)
                        if (q >> i & 1u) bits[bo >> 3] |= (uint8_t)(1u << (bo & 7));
                }
        off += size;
    }
    put_u32(p + 12, mareyi_crc32(p + 16, at - 16));
    out->data = p;
    out->size = at;
    out->capacity = at + 1;
    out->allocator = al;
    return MAREY_OK;
}

/* ---- loading ------------------------------------------------------------------------------ */
static marey_result bad(marey_error *error, marey_result r, uint64_t at, const char *what)
{
    mareyi_fail(error, r, "%s", what);
    if (error) error->byte_offset = at;
    return r;
}

/* The runtime's per-block tables (clip_mcl_internal.h): lanes past the last track repeat it. */
static void build_blocks(const struct mareyi_mcl_track *tracks, uint32_t T, struct mareyi_mcl_block *blocks)
{
    const uint32_t L = MAREYI_MCL_LANES;
    for (uint32_t b = 0; b * L < T; b++) {
        struct mareyi_mcl_block *bk = &blocks[b];
        memset(bk, 0, sizeof *bk);
        bk->lanes = T - b * L < L ? T - b * L : L;
        for (uint32_t l = 0; l < L; l++) {
            uint32_t src = l < bk->lanes ? l : bk->lanes - 1, k = b * L + src;
            const struct mareyi_mcl_track *tr = &tracks[k];
            for (int c = 0; c < 3; c++) {
                bk->min[c][l] = tr->min[c];
                bk->ext[c][l] = tr->ext[c];
            }
            for (int c = 0; c < 4; c++) bk->basis[c][l] = tr->basis[c];
            bk->rotation[l] = tr->channel == MAREYI_MCL_ROTATION ? -1 : 0;
            bk->step[l] = tr->step ? -1 : 0;
            bk->relative[l] = tr->relative ? -1 : 0;
            bk->track[l] = k;
            bk->source[l] = src;
            size_t off = (size_t)tr->joint * sizeof(marey_transform);
            if (tr->channel == MAREYI_MCL_ROTATION) off += offsetof(marey_transform, rotation);
            if (tr->channel == MAREYI_MCL_SCALE) off += offsetof(marey_transform, scale);
            bk->offset[l] = (uint32_t)off;
            if (l < bk->lanes && tr->channel == MAREYI_MCL_ROTATION) bk->rotation_bits |= 1u << l;
            if (tr->relative) bk->any_relative = 1;
        }
    }
}

marey_result marey_mcl_load_memory(const void *data, size_t size, const marey_allocator *allocator,
                                   marey_mcl **out, marey_error *error)
{
    if (out) *out = NULL;
    if (!data || !out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "data and out must not be NULL");
    const uint8_t *p = data;
    if (size < 8) return bad(error, MAREY_ERROR_PARSE, size, "truncated .mcl: shorter than its header");
    if (memcmp(p, mcl_magic, 4) != 0) return bad(error, MAREY_ERROR_PARSE, 0, "not an .mcl file (bad magic)");
    uint32_t version = get_u16(p + 4);
    if (version != MAREY_MCL_VERSION) {
        mareyi_fail(error, MAREY_ERROR_UNSUPPORTED, ".mcl version %u (this build reads version %u)", version,
                    MAREY_MCL_VERSION);
        if (error) error->byte_offset = 4;
        return MAREY_ERROR_UNSUPPORTED;
    }
    if (size < MAREYI_MCL_HEADER_SIZE) return bad(error, MAREY_ERROR_PARSE, size, "truncated .mcl: shorter than its header");
    if (get_u16(p + 6) != MAREYI_MCL_HEADER_SIZE) return bad(error, MAREY_ERROR_INVALID_DATA, 6, "bad header size");
    uint64_t fsize = get_u32(p + 8);
    if (fsize > size) {
        mareyi_fail(error, MAREY_ERROR_PARSE, "truncated .mcl: %zu bytes of %llu", size, (unsigned long long)fsize);
        if (error) error->byte_offset = size;
        return MAREY_ERROR_PARSE;
    }
    if (fsize < MAREYI_MCL_HEADER_SIZE || fsize % 4) return bad(error, MAREY_ERROR_INVALID_DATA, 8, "bad file size in header");
    if (mareyi_crc32(p + 16, (size_t)fsize - 16) != get_u32(p + 12))
        return bad(error, MAREY_ERROR_INVALID_DATA, 12, "checksum mismatch: the .mcl is corrupted");
    uint64_t J = get_u32(p + 16), T = get_u32(p + 20), n = get_u32(p + 24), S = get_u32(p + 28);
    uint64_t F = get_u32(p + 32), names = get_u32(p + 36), C = get_u32(p + 60);
    double period = get_f64(p + 40);
    float duration = get_f32(p + 48), err = get_f32(p + 52), dist = get_f32(p + 56);
    if (J > 65535) return bad(error, MAREY_ERROR_INVALID_DATA, 16, "joint count past 65535");
    if (n == 0 || n > ((uint64_t)1 << 24)) return bad(error, MAREY_ERROR_INVALID_DATA, 24, "bad frame count");
    if (F != MAREYI_MCL_SEGMENT_FRAMES) return bad(error, MAREY_ERROR_INVALID_DATA, 32, "bad frames per segment");
    if (S != (n <= 1 ? 1 : (n - 1 + F - 1) / F)) return bad(error, MAREY_ERROR_INVALID_DATA, 28, "segment count does not match the frame count");
    if (!isfinite(period) || period < 0 || (n > 1 && !(period > 0)))
        return bad(error, MAREY_ERROR_INVALID_DATA, 40, "bad period");
    if (!isfinite(duration) || duration < 0) return bad(error, MAREY_ERROR_INVALID_DATA, 48, "bad duration");
    if (!isfinite(err) || !isfinite(dist)) return bad(error, MAREY_ERROR_INVALID_DATA, 52, "bad error or distance");
    if (names % 4 || C > J * 3 || T > J * 3) return bad(error, MAREY_ERROR_INVALID_DATA, 20, "bad counts");
    uint64_t o_joints = MAREYI_MCL_HEADER_SIZE, o_names = o_joints + J * MAREYI_MCL_JOINT_SIZE;
    uint64_t o_const = o_names + names, o_tracks = o_const + C * 12;
    uint64_t o_bases = o_tracks + T * MAREYI_MCL_TRACK_SIZE;
    if (o_bases > fsize) return bad(error, MAREY_ERROR_INVALID_DATA, 16, "counts run past the end of the file");
    uint64_t R = 0; /* relative tracks: one basis each after the tracks */
    for (uint64_t k = 0; k < T; k++) R += p[o_tracks + k * MAREYI_MCL_TRACK_SIZE + 3] >> 1 & 1;
    uint64_t o_segs = o_bases + R * 16, o_data = o_segs + S * MAREYI_MCL_SEGMENT_SIZE;
    if (o_data > fsize) return bad(error, MAREY_ERROR_INVALID_DATA, 16, "counts run past the end of the file");

    /* One block: the struct, the file's bytes, then the native tables. */
    size_t a_struct = align4(sizeof(marey_mcl)) + 12, a_bytes = align4((size_t)fsize);
    size_t sz = a_struct + a_bytes + (size_t)J * sizeof(int32_t) + (size_t)J * sizeof(char *) +
                (size_t)J * sizeof(marey_transform) + (size_t)T * sizeof(struct mareyi_mcl_track) +
                (size_t)S * sizeof(struct mareyi_mcl_segment) +
                (size_t)((T + MAREYI_MCL_LANES - 1) / MAREYI_MCL_LANES) * sizeof(struct mareyi_mcl_block) + 96;
    marey_allocator al = allocator ? *allocator : (marey_allocator){0};
    uint8_t *blk = marey_alloc(&al, sz);
    if (!blk) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (%zu bytes)", sz);
    memset(blk, 0, sz);
    marey_mcl *m = (marey_mcl *)blk;
    size_t at = align4(sizeof(marey_mcl));
    at = (at + 15) & ~(size_t)15;
    uint8_t *bytes = blk + at;
    memcpy(bytes, p, (size_t)fsize);
    at += a_bytes;
    at = (at + 15) & ~(size_t)15;
    marey_transform *base = (marey_transform *)(blk + at);
    at += (size_t)J * sizeof(marey_transform);
    struct mareyi_mcl_track *tracks = (struct mareyi_mcl_track *)(blk + at);
    at += (size_t)T * sizeof *tracks;
    at = (at + 7) & ~(size_t)7;
    struct mareyi_mcl_segment *segs = (struct mareyi_mcl_segment *)(blk + at);
    at += (size_t)S * sizeof *segs;
    at = (at + 7) & ~(size_t)7;
    at = (at + 31) & ~(size_t)31;
    struct mareyi_mcl_block *blocks = (struct mareyi_mcl_block *)(blk + at);
    const uint32_t B = (uint32_t)((T + MAREYI_MCL_LANES - 1) / MAREYI_MCL_LANES);
    at += (size_t)B * sizeof *blocks;
    at = (at + 7) & ~(size_t)7;
    char **nm = (char **)(blk + at);
    at += (size_t)J * sizeof(char *);
    int32_t *parents = (int32_t *)(blk + at);
    m->allocator = al;
    m->alloc_size = sz;
    marey_result r = MAREY_OK;
    uint64_t where = 0;
    const char *why = NULL;
#define MCL_CHECK(cond, at_, msg)                                                                \
    do {                                                                                         \
        if (!(cond)) {                                                                           \
            where = (at_);                                                                       \
            why = (msg);                                                                         \
            goto fail;                                                                           \
        }                                                                                        \
    } while (0)
    /* joints */
    uint32_t animated = 0, constant = 0;
    for (uint32_t j = 0; j < J; j++) {
        const uint8_t *e = bytes + o_joints + (size_t)j * MAREYI_MCL_JOINT_SIZE;
        int32_t par = (int32_t)get_u32(e);
        MCL_CHECK(par >= -1 && par < (int32_t)j, e - bytes, "a joint's parent is not before it");
        parents[j] = par;
        for (int c = 0; c < 3; c++) {
            MCL_CHECK(e[4 + c] <= MAREYI_MCL_ANIMATED, e + 4 + c - bytes, "bad channel kind");
            animated += e[4 + c] == MAREYI_MCL_ANIMATED;
            constant += e[4 + c] == MAREYI_MCL_CONSTANT;
        }
        MCL_CHECK(e[7] == 0, e + 7 - bytes, "bad joint padding");
        base[j] = (marey_transform){{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}};
    }
    MCL_CHECK(animated == T, 20, "track count does not match the animated channels");
    MCL_CHECK(constant == C, 60, "constant count does not match the constant channels");
    /* names: J + 1 strings inside the blob, zero padding after */
    {
        const char *s = (const char *)bytes + o_names, *end = s + names;
        for (uint32_t i = 0; i <= J; i++) {
            const char *z = memchr(s, 0, (size_t)(end - s));
            MCL_CHECK(z, (uint64_t)((const uint8_t *)end - bytes), "names run past their section");
            if (i == 0)
                m->name = (char *)s;
            else
                nm[i - 1] = (char *)s;
            s = z + 1;
        }
        for (; s < end; s++) MCL_CHECK(*s == 0, (uint64_t)((const uint8_t *)s - bytes), "bad names padding");
    }
    /* constants */
    {
        const uint8_t *e = bytes + o_const;
        for (uint32_t j = 0; j < J; j++)
            for (int c = 0; c < 3; c++) {
                if (bytes[o_joints + (size_t)j * MAREYI_MCL_JOINT_SIZE + 4 + (size_t)c] != MAREYI_MCL_CONSTANT)
                    continue;
                float v[3];
                for (int i = 0; i < 3; i++) {
                    v[i] = get_f32(e + 4 * i);
                    MCL_CHECK(isfinite(v[i]) && fabsf(v[i]) <= FLT_MAX / 4, e + 4 * i - bytes, "bad constant");
                }
                marey_transform *b = &base[j];
                if (c == MAREYI_MCL_TRANSLATION) b->translation = marey_vec3_make(v[0], v[1], v[2]);
                if (c == MAREYI_MCL_SCALE) b->scale = marey_vec3_make(v[0], v[1], v[2]);
                if (c == MAREYI_MCL_ROTATION) {
                    float w2 = 1.0f - (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
                    MCL_CHECK(w2 > -1e-3f, e - bytes, "a constant rotation is longer than 1");
                    b->rotation = marey_quat_make(v[0], v[1], v[2], w2 > 0 ? sqrtf(w2) : 0.0f);
                }
                e += 12;
            }
    }
    /* tracks: each animated channel once */
    {
        uint8_t seen[3 * 65536 / 8 + 1];
        memset(seen, 0, sizeof seen);
        uint32_t relative_seen = 0;
        for (uint32_t k = 0; k < T; k++) {
            const uint8_t *e = bytes + o_tracks + (size_t)k * MAREYI_MCL_TRACK_SIZE;
            struct mareyi_mcl_track *tr = &tracks[k];
            tr->joint = get_u16(e);
            tr->channel = e[2];
            tr->step = e[3] & 1;
            tr->relative = e[3] >> 1 & 1;
            MCL_CHECK(tr->joint < J && tr->channel < 3 && e[3] <= 3 &&
                          (!tr->relative || tr->channel == MAREYI_MCL_ROTATION),
                      e - bytes, "bad track");
            tr->basis[0] = tr->basis[1] = tr->basis[2] = 0.0f;
            tr->basis[3] = 1.0f;
            if (tr->relative) {
                const uint8_t *g = bytes + o_bases + 16 * (size_t)relative_seen++;
                float l = 0;
                for (int i = 0; i < 4; i++) {
                    tr->basis[i] = get_f32(g + 4 * i);
                    MCL_CHECK(isfinite(tr->basis[i]), g - bytes, "bad rotation basis");
                    l += tr->basis[i] * tr->basis[i];
                }
                /* Written normalised in float: within a few float epsilons of 1. */
                MCL_CHECK(fabsf(l - 1.0f) <= 1e-5f, g - bytes, "a rotation basis is not a unit quaternion");
            }
            size_t ch = (size_t)tr->joint * 3 + tr->channel;
            MCL_CHECK(bytes[o_joints + (size_t)tr->joint * MAREYI_MCL_JOINT_SIZE + 4 + tr->channel] ==
                              MAREYI_MCL_ANIMATED && !(seen[ch >> 3] >> (ch & 7) & 1),
                      e - bytes, "a track's channel is not animated, or has two tracks");
            seen[ch >> 3] |= (uint8_t)(1u << (ch & 7));
            for (int i = 0; i < 3; i++) {
                tr->min[i] = get_f32(e + 4 + 4 * i);
                tr->ext[i] = get_f32(e + 16 + 4 * i);
                MCL_CHECK(isfinite(tr->min[i]) && isfinite(tr->ext[i]) && tr->ext[i] >= 0 &&
                              fabsf(tr->min[i]) <= FLT_MAX / 4 && tr->ext[i] <= FLT_MAX / 4,
                          e + 4 - bytes, "bad track range");
            }
        }
    }
    /* segments */
    for (uint32_t s = 0; s < S; s++) {
        const uint8_t *e = bytes + o_segs + (size_t)s * MAREYI_MCL_SEGMENT_SIZE;
        uint64_t off = get_u32(e), ssz = get_u32(e + 4);
        uint32_t stride = get_u16(e + 8), count = get_u16(e + 10);
        struct mareyi_mcl_segment *sg = &segs[s];
        sg->first_frame = (uint32_t)(s * F);
        uint64_t last = sg->first_frame + F < n - 1 ? sg->first_frame + F : n - 1;
        sg->length = (uint32_t)(last - sg->first_frame);
        MCL_CHECK(stride >= 1 && stride <= F && count == mareyi_mcl_sample_count(sg->length, stride), e + 8 - bytes,
                  "bad segment stride or sample count");
        MCL_CHECK(off >= o_data && off % 4 == 0 && off + ssz <= fsize, e - bytes, "segment past the end of the file");
        uint64_t head = T * 8;
        MCL_CHECK(head <= ssz, e + 4 - bytes, "segment too short");
        const uint8_t *d = bytes + off;
        uint64_t fb = 0;
        for (uint32_t k = 0; k < T; k++) {
            MCL_CHECK(!(d[2 * k + 1] & 0x80), off + 2 * k, "bad bit rate");
            for (int c = 0; c < 3; c++) {
                uint32_t b = mareyi_mcl_component_bits(d, k, c);
                MCL_CHECK(b <= MAREYI_MCL_MAX_BITS, off + 2 * k, "bad bit rate");
                fb += b;
                MCL_CHECK((uint32_t)d[2 * T + 6 * k + c] + d[2 * T + 6 * k + 3 + c] <= 255, off + 2 * T + 6 * k,
                          "bad segment range");
            }
        }
        MCL_CHECK(segment_bytes(T, fb, count) <= ssz, e + 4 - bytes, "segment samples run past its size");
        sg->stride = stride;
        sg->sample_count = count;
        sg->frame_bits = (uint32_t)fb;
        sg->bits = d;
        sg->ranges = d + 2 * T;
        sg->samples = d + head;
    }
#undef MCL_CHECK
    build_blocks(tracks, (uint32_t)T, blocks);
    m->joint_count = (uint32_t)J;
    m->parents = parents;
    m->names = nm;
    m->duration = duration;
    m->period = period;
    m->frame_count = (uint32_t)n;
    m->segment_count = (uint32_t)S;
    m->track_count = (uint32_t)T;
    m->error = err;
    m->distance = dist;
    m->base = base;
    m->tracks = tracks;
    m->segments = segs;
    m->blocks = blocks;
    m->block_count = B;
    m->data = bytes;
    m->size = (size_t)fsize;
    *out = m;
    return MAREY_OK;
fail:
    r = bad(error, MAREY_ERROR_INVALID_DATA, where, why);
    marey_free(&al, blk, sz);
    return r;
}

void marey_mcl_free(marey_mcl *clip)
{
    if (!clip) return;
    marey_allocator al = clip->allocator;
    marey_free(&al, clip, clip->alloc_size);
}
