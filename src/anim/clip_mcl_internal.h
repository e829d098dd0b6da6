/* Compressed clips: what the compressor (clip_compress.c), the format (clip_mcl.c) and the
 * runtime (clip_compressed_sample.c) share. Not installed.
 *
 * The .mcl layout, version 2 (little-endian throughout; every section starts on a 4-byte
 * boundary; offsets are from the start of the file):
 *
 *   header, 64 bytes
 *      0  u8[4]  magic "MCL" 0x1A
 *      4  u16    version (2)          6  u16 header size (64)
 *      8  u32    file size           12  u32 CRC-32 (IEEE 802.3) of bytes [16, file size)
 *     16  u32    joint count         20  u32 track count (animated channels)
 *     24  u32    frame count         28  u32 segment count
 *     32  u32    frames per segment  36  u32 names size (bytes, a multiple of 4)
 *     40  f64    period (s)          48  f32 duration (s)
 *     52  f32    error bound         56  f32 distance    60  u32 constant count
 *   joints, 8 bytes each: i32 parent, u8 kind of translation, rotation, scale
 *      (0 default, 1 constant, 2 animated), u8 0
 *   names: the clip's name, then each joint's, NUL-terminated, zero-padded to 4
 *   constants, 12 bytes each: f32 x y z, in joint then channel order (a rotation's w is
 *      sqrt(1 - x² - y² - z²): stored on the w >= 0 hemisphere)
 *   tracks, 28 bytes each: u16 joint, u8 channel, u8 flags (1: step; 2: relative, rotations
 *      only), f32 min[3], f32 extent[3] (the clip range of each component)
 *   bases, 16 bytes each, one for each relative track in track order: f32 x y z w, a unit
 *      quaternion g; the track stores r = conj(g) q (on r's w >= 0 hemisphere) and decodes
 *      to g r. The compressor picks g, the track's mean rotation, for tracks whose own w
 *      comes near 0 (turns of more than 120 degrees), where w rebuilt from x, y, z loses
 *      precision as dw = d(x² + y² + z²) / 2w and the hemisphere flips widen the ranges.
 *   segments, 12 bytes each: u32 offset, u32 size, u16 stride, u16 sample count
 *   segment data, at each segment's offset: u16 bits[tracks] (bits of components x, y, z,
 *      0..23 each, in bits 0-4, 5-9, 10-14; bit 15 is 0), u8 range[tracks][6] (min then
 *      extent of each component, in 255ths of the clip range), then the samples: sample
 *      after sample, in each the tracks in order, in each its 3 components, packed from the least
 *      significant bit of each byte up; then at least 4 zero bytes (a component is read
 *      with one unaligned 32-bit load).
 *
 * Segment i covers grid frames [i F, min(i F + F, frame count - 1)] (F frames per
 * segment; both ends stored, so interpolation never leaves a segment) and keeps frames
 * i F + m stride for m stride < its length, plus its last frame. */
#ifndef MAREYI_CLIP_MCL_INTERNAL_H
#define MAREYI_CLIP_MCL_INTERNAL_H

#include "internal.h"
#include "marey/clip_compress.h"

#include <math.h>
#include <string.h>

#define MAREYI_MCL_HEADER_SIZE 64u
#define MAREYI_MCL_SEGMENT_FRAMES 16u
#define MAREYI_MCL_MAX_BITS 23u
#define MAREYI_MCL_JOINT_SIZE 8u
#define MAREYI_MCL_TRACK_SIZE 28u
#define MAREYI_MCL_SEGMENT_SIZE 12u

enum { MAREYI_MCL_DEFAULT = 0, MAREYI_MCL_CONSTANT = 1, MAREYI_MCL_ANIMATED = 2 };
enum { MAREYI_MCL_TRANSLATION = 0, MAREYI_MCL_ROTATION = 1, MAREYI_MCL_SCALE = 2 };

struct mareyi_mcl_track {
    uint32_t joint;
    uint8_t channel; /* MAREYI_MCL_TRANSLATION, ROTATION, SCALE */
    uint8_t step;    /* hold the earlier sample (the source track was STEP) */
    uint8_t relative; /* stored relative to basis (rotations) */
    float min[3], ext[3];
    float basis[4];  /* x y z w; the identity when not relative */
};

struct mareyi_mcl_segment {
    uint32_t first_frame, length; /* grid frames first_frame .. first_frame + length */
    uint32_t stride, sample_count;
    uint32_t frame_bits;           /* bits of one sample: the sum of every component's */
    const uint8_t *bits;           /* track_count u16, packed (see above) */
    const uint8_t *ranges;         /* track_count * 6 */
    const uint8_t *samples;        /* sample_count * frame_bits bits, then >= 4 bytes */
};

/* What the compressor hands the writer. */
typedef struct mareyi_mcl_segment_desc {
    uint32_t stride, sample_count;
    const uint8_t *bits;     /* track_count * 3: bits per component */
    const uint8_t *ranges;   /* track_count * 6 */
    const uint32_t *q;       /* sample_count * track_count * 3 quantised values */
} mareyi_mcl_segment_desc;

typedef struct mareyi_mcl_desc {
    const char *name;
    uint32_t joint_count;
    const int32_t *parents;
    char *const *names;      /* NULL, or entries NULL for none */
    const uint8_t *kinds;    /* joint_count * 3 */
    const float *constants;  /* joint_count * 3 * 3: [joint][channel][xyz] */
    uint32_t track_count;
    const struct mareyi_mcl_track *tracks;
    uint32_t frame_count, segment_count;
    double period;
    float duration, error, distance;
    const mareyi_mcl_segment_desc *segments;
} mareyi_mcl_desc;

/* Serialises desc into *out (allocator may be NULL). */
marey_result mareyi_mcl_write(const mareyi_mcl_desc *desc, const marey_allocator *allocator,
                              marey_buffer *out, marey_error *error);

/* CRC-32 (IEEE 802.3, reflected, polynomial 0xEDB88320), nibble-table form. */
uint32_t mareyi_crc32(const uint8_t *data, size_t size);

/* The dequantisation of one component: v = a + b q. The segment range is [mn, mn + ex]
 * in 255ths of the clip range [min, min + ext]; with 0 bits the value is the range's
 * centre. Shared by the compressor and the runtime so that both compute the same floats. */
static inline void mareyi_mcl_dequant(float min, float ext, uint32_t mn, uint32_t ex, uint32_t bits,
                                      float *a, float *b)
{
    const float inv255 = 1.0f / 255.0f;
    if (bits == 0) {
        *a = min + ext * (((float)mn + 0.5f * (float)ex) * inv255);
        *b = 0.0f;
    } else {
        *a = min + ext * ((float)mn * inv255);
        *b = ext * ((float)ex * inv255) / (float)((1u << bits) - 1u);
    }
}

/* A decoded sample as 4 floats: xyz, and for rotations w >= 0 from the unit norm. */
static inline void mareyi_mcl_value(const float *a, const float *b, const uint32_t *q, int rotation,
                                    float *v)
{
    v[0] = a[0] + b[0] * (float)q[0];
    v[1] = a[1] + b[1] * (float)q[1];
    v[2] = a[2] + b[2] * (float)q[2];
    if (rotation) {
        float w2 = 1.0f - (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        v[3] = w2 > 0.0f ? sqrtf(w2) : 0.0f;
    } else {
        v[3] = 0.0f;
    }
}

/* A relative track's decoded rotation back in its joint's frame: v = g v (Hamilton
 * product, {x, y, z, w}). Shared by the compressor and the runtime, like the rest. */
static inline void mareyi_mcl_unrelative(const float *g, float *v)
{
    float x = v[0], y = v[1], z = v[2], w = v[3];
    v[0] = g[3] * x + g[0] * w + g[1] * z - g[2] * y;
    v[1] = g[3] * y - g[0] * z + g[1] * w + g[2] * x;
    v[2] = g[3] * z + g[0] * y - g[1] * x + g[2] * w;
    v[3] = g[3] * w - g[0] * x - g[1] * y - g[2] * z;
}

/* Between samples va (u = 0) and vb (u = 1): lerp, or for rotations a corrected nlerp on
 * the shorter arc; a step track holds va until u reaches 1. */
static inline void mareyi_mcl_blend(const float *va, const float *vb, float u, int rotation, int step,
                                    float *out)
{
    /* A grid time computed from float seconds lands within ~1e-5 frames of its frame:
     * a step track takes the next sample from 1e-3 frames before it. */
    if (step) u = u >= 0.999f ? 1.0f : 0.0f;
    if (rotation) {
        float d = va[0] * vb[0] + va[1] * vb[1] + va[2] * vb[2] + va[3] * vb[3];
        /* nlerp with its parameter corrected towards slerp's (Kapoulkine 2015,
         * "Approximating slerp": a cubic in u fitted against the keys' cos of the half
         * angle; 1e-4 rad or better at any angle, where plain nlerp is 0.07 rad off at 180
         * degrees). */
        float ad = fabsf(d);
        float A = 1.0904f + ad * (-3.2452f + ad * (3.55645f - ad * 1.43519f));
        float B = 0.848013f + ad * (-1.06021f + ad * 0.215638f);
        float k = A * (u - 0.5f) * (u - 0.5f) + B;
        u = u + u * (u - 0.5f) * (u - 1.0f) * k;
        float ub = d < 0.0f ? -u : u, ua = 1.0f - u;
        float x = ua * va[0] + ub * vb[0], y = ua * va[1] + ub * vb[1];
        float z = ua * va[2] + ub * vb[2], w = ua * va[3] + ub * vb[3];
        float n = x * x + y * y + z * z + w * w;
        float s = n > 0.0f ? 1.0f / sqrtf(n) : 0.0f;
        out[0] = x * s;
        out[1] = y * s;
        out[2] = z * s;
        out[3] = n > 0.0f ? w * s : 1.0f;
    } else {
        out[0] = va[0] + u * (vb[0] - va[0]);
        out[1] = va[1] + u * (vb[1] - va[1]);
        out[2] = va[2] + u * (vb[2] - va[2]);
    }
}

/* Which two kept samples bracket local frame lf (0 <= lf <= length) of a segment, and
 * where between them: m and m + 1, at u in [0, 1]. */
static inline void mareyi_mcl_locate(uint32_t length, uint32_t stride, uint32_t count, float lf,
                                     uint32_t *m, float *u)
{
    if (count < 2) {
        *m = 0;
        *u = 0.0f;
        return;
    }
    if (!(lf > 0.0f)) lf = 0.0f;
    if (lf > (float)length) lf = (float)length;
    uint32_t k = (uint32_t)(lf / (float)stride);
    if (k > count - 2) k = count - 2;
    uint32_t fa = k * stride, fb = (k + 1) * stride;
    if (fb > length) fb = length;
    *m = k;
    float uu = (lf - (float)fa) / (float)(fb - fa);
    *u = uu < 0.0f ? 0.0f : uu > 1.0f ? 1.0f : uu;
}

/* Samples kept by a segment of `length` frames thinned by `stride`. */
static inline uint32_t mareyi_mcl_sample_count(uint32_t length, uint32_t stride)
{
    return length == 0 ? 1u : (length + stride - 1) / stride + 1;
}

/* Bits of component c of track k in a segment's packed table. */
static inline uint32_t mareyi_mcl_component_bits(const uint8_t *bits, uint32_t k, int c)
{
    uint32_t v = (uint32_t)bits[2 * k] | (uint32_t)bits[2 * k + 1] << 8;
    return v >> (5 * c) & 31u;
}

/* Reads `bits` (<= 23) bits at bit offset `off` of p (>= 4 readable bytes from off / 8). */
static inline uint32_t mareyi_mcl_read_bits(const uint8_t *p, size_t off, uint32_t bits)
{
    const uint8_t *s = p + (off >> 3);
    uint32_t w = (uint32_t)s[0] | (uint32_t)s[1] << 8 | (uint32_t)s[2] << 16 | (uint32_t)s[3] << 24;
    return (w >> (off & 7)) & ((1u << bits) - 1u);
}

/* ---- The runtime's lanes (clip_compressed_sample.c and clip_compressed_sample_avx2.c) ----
 * Tracks go 8 to a block, in track order. Lanes of the last block past the last track
 * repeat it, in every table of both kernels, so that each lane's reads stay inside the
 * file; they are never stored into a pose. Both kernels compute every float of this state
 * with the same operations in the same order, so either may continue what the other
 * began. */
#define MAREYI_MCL_LANES 8u

/* What the loader derives from the tracks for each block (read-only). */
struct mareyi_mcl_block {
    float min[3][8], ext[3][8]; /* the clip range of each component */
    float basis[4][8];          /* x y z w; the identity where not relative */
    int32_t rotation[8], step[8], relative[8]; /* -1 where set, else 0 */
    uint32_t track[8];          /* each lane's track (the last one again for padding) */
    uint32_t source[8];         /* each lane's lane holding its track (min(l, lanes - 1)) */
    uint32_t offset[8];         /* byte offset of each lane's channel in a pose */
    uint32_t lanes;             /* lanes in use, 1 .. 8 */
    uint32_t rotation_bits;     /* bit l: lane l is a rotation */
    uint32_t any_relative;      /* some lane is relative */
};

/* What the cursor holds for each block of its decoded segment. */
struct mareyi_mcl_lanes {
    float a[3][8], b[3][8]; /* v = a + b q per component (mareyi_mcl_dequant) */
    uint32_t off[3][8];     /* bit offset of each component inside a sample */
    uint32_t mask[3][8];    /* (1 << bits) - 1 */
};

/* A decoded sample of a block in the cursor: [component][lane], w 0 for vec3 lanes. */
#define MAREYI_MCL_SAMPLE_FLOATS (4u * MAREYI_MCL_LANES)

/* The kernels: the segment's lanes; kept samples m[0 .. count) (count 1 or 2) of segment
 * sg into slots[i] (block_count blocks of MAREYI_MCL_SAMPLE_FLOATS each); the blend of
 * slots sa and sb at u into pose (the tracks' channels only). */
#define MAREYI_MCL_KERNELS(suffix)                                                               \
    void mareyi_mcl_segment_##suffix(const marey_mcl *clip, const struct mareyi_mcl_segment *sg,   \
                                     struct mareyi_mcl_lanes *lanes);                              \
    void mareyi_mcl_decode_##suffix(const marey_mcl *clip, const struct mareyi_mcl_segment *sg,    \
                                    const struct mareyi_mcl_lanes *lanes, uint32_t count,          \
                                    const uint32_t *m, float *const *slots);                       \
    void mareyi_mcl_blend_##suffix(const marey_mcl *clip, const float *sa, const float *sb, float u, \
                                   marey_transform *pose);
MAREYI_MCL_KERNELS(scalar)
#ifndef MAREY_NO_SIMD
MAREYI_MCL_KERNELS(avx2)
MAREYI_MCL_KERNELS(avx512)
#endif

#endif
