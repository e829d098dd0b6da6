/* marey/clip_compress.h — compressed clips (.mcl): the compressor, the format, the runtime.
 *
 * marey_clip_compress turns a clip of a skeleton into the bytes of a .mcl file, within an
 * error bound measured the way ACL (the Animation Compression Library) measures it: the
 * object-space displacement of virtual vertices at distance D along each joint's three
 * local axes, with every joint's error propagated through the hierarchy (a joint's
 * vertices move when any of its ancestors' transforms move). Defaults scale with the
 * skeleton: D = height / 60 and E = height / 18000 (3 cm and 0.01 cm on a 1.8 m body),
 * where height is the largest extent of the rest pose's joint positions.
 *
 * What the compressor does (docs/compression.md has the why and the figures):
 *   - the clip is sampled on a uniform grid (the keys' own rate when they lie on one),
 *     each joint's full local pose (rest pose under the tracks, as marey_clip_sample
 *     gives it);
 *   - channels (a joint's translation, rotation or scale) that stay within a small share
 *     of the bound are constant (3 floats) or, at the identity value, default (nothing);
 *   - the others are animated: per-clip ranges (float min and extent per component),
 *     per-segment ranges (8-bit, inside the clip range), quaternions on the w >= 0
 *     hemisphere with w dropped (relative to the track's mean rotation where its own w
 *     comes near 0), and a bit rate per track and segment (0 to 23 bits a
 *     component) chosen against the object-space error of every joint it moves;
 *   - segments of 16 grid frames, each keeping every s-th frame (s = 1 .. 16, chosen per
 *     segment: keyframe reduction by uniform thinning, linear in between);
 *   - the result is decoded with the runtime below and measured at every grid frame and
 *     midway between grid frames; segments over the bound get more bits until they are
 *     within it.
 *
 * The runtime samples the compressed bytes directly into local transforms: no
 * decompression of the clip. It writes every joint (default channels get the identity
 * values), so the caller need not fill the pose first. A caller-owned cursor holds the
 * decoded segment header and the samples of it decoded so far: sequential playback
 * decodes each sample once, random access at most two; the result is the same, bit for
 * bit. An AVX2 kernel (8 tracks at a time) runs where the CPU has it and the build
 * has SIMD kernels (marey_simd_level, marey/core.h); it gives the scalar reference's
 * result bit for bit, so a cursor may be used across level changes. Sampling allocates
 * nothing; a loaded clip is read-only and may be sampled from many threads, each with its
 * own cursor.
 *
 * Morph-weight tracks are not compressed (left out, counted in the stats).
 */
#ifndef MAREY_CLIP_COMPRESS_H
#define MAREY_CLIP_COMPRESS_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/skeleton.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The .mcl format's version this build writes and reads. */
#define MAREY_MCL_VERSION 2u

/* Zero-initialise: zero means the default. */
typedef struct marey_compress_options {
    float error;       /* bound E on the virtual-vertex displacement, asset units; 0: height / 18000 */
    float distance;    /* D, the virtual vertices' distance from the joint; 0: height / 60 */
    float sample_rate; /* grid rate in Hz; 0: the keys' rate (see docs/compression.md) */
    marey_allocator allocator; /* for the output bytes and the scratch memory; zero: malloc */
} marey_compress_options;

/* What marey_clip_compress did and measured. */
typedef struct marey_compress_stats {
    float height;      /* the largest extent of the rest pose's joint positions */
    float error;       /* the bound used (E) */
    float distance;    /* the distance used (D) */
    float sample_rate; /* the grid, Hz */
    uint32_t frame_count, segment_count, joint_count;
    uint32_t animated_channels, constant_channels, default_channels;
    uint32_t skipped_tracks; /* morph-weight tracks and tracks that do not fit the skeleton */
    size_t raw_size;         /* 10 float32 per joint per frame of the keys' own grid */
    size_t compressed_size;  /* bytes of the .mcl */
    /* Measured on the result, with the runtime, at every grid frame and midway between
     * (every joint, its three virtual vertices; a sample's error is its worst vertex). */
    float max_error, p99_error;
    uint32_t refinements; /* segments that needed more bits after the first measurement */
} marey_compress_stats;

/* Compresses `clip` (tracks on skeleton's joints, parents first) into the bytes of a .mcl
 * file in *out (allocated with options->allocator; release with marey_buffer_free).
 * options and stats may be NULL. Fails with MAREY_ERROR_INVALID_ARGUMENT for NULL
 * skeleton/clip/out, a negative or non-finite error, distance or sample rate,
 * MAREY_ERROR_INVALID_DATA when the skeleton does not validate or the clip has a
 * transform track whose curve is invalid, MAREY_ERROR_LIMIT for more than 65535 joints
 * or a grid of more than 2^24 frames, MAREY_ERROR_OUT_OF_MEMORY. On failure *out is
 * zeroed. */
MAREY_API marey_result marey_clip_compress(const marey_skeleton *skeleton, const marey_clip *clip,
                                           const marey_compress_options *options,
                                           marey_buffer *out, marey_compress_stats *stats,
                                           marey_error *error);

struct mareyi_mcl_track;
struct mareyi_mcl_segment;
struct mareyi_mcl_block;
struct mareyi_mcl_lanes;

/* A loaded .mcl: one allocation, released by marey_mcl_free. Read-only. */
typedef struct marey_mcl {
    char *name;              /* the clip's name ("" when it had none) */
    uint32_t joint_count;
    const int32_t *parents;  /* joint_count; -1 for a root; parents[i] < i */
    char *const *names;      /* joint_count; "" for a joint without a name */
    float duration;          /* seconds */
    double period;           /* seconds between grid frames (0 for a single frame) */
    uint32_t frame_count, segment_count, track_count; /* track_count: animated channels */
    float error, distance;   /* what it was compressed with */
    /* the rest is for the runtime */
    const marey_transform *base;  /* joint_count: constant and default channels */
    const struct mareyi_mcl_track *tracks;
    const struct mareyi_mcl_segment *segments;
    const struct mareyi_mcl_block *blocks; /* the tracks 8 at a time, for the kernels */
    uint32_t block_count;
    const uint8_t *data;     /* the file's bytes (a copy, owned) */
    size_t size;
    marey_allocator allocator;
    size_t alloc_size;
} marey_mcl;

/* Reads .mcl bytes (copied: `data` may be released afterwards). Checks everything the
 * runtime relies on, so that sampling a loaded clip never reads outside it: the magic
 * ("MCL" 0x1A), the version (MAREY_ERROR_UNSUPPORTED for another), the size in the header
 * against `size` (MAREY_ERROR_PARSE for a truncated file), the CRC-32 of the content
 * (MAREY_ERROR_INVALID_DATA "checksum mismatch"), every count and offset against the
 * bytes present (MAREY_ERROR_INVALID_DATA, with error->byte_offset where it was read).
 * allocator may be NULL. On failure *out is NULL. */
MAREY_API marey_result marey_mcl_load_memory(const void *data, size_t size,
                                             const marey_allocator *allocator, marey_mcl **out,
                                             marey_error *error);
/* Releases a loaded clip (NULL accepted). */
MAREY_API void marey_mcl_free(marey_mcl *clip);

/* The caller-owned sampling context (ozz's SamplingJob::Context): allocated once for a
 * clip, then reused for every sample of it. Zero-initialise, then marey_mcl_cursor_init.
 * It holds the decoded segment (each track's dequantisation and bit offsets) and every
 * kept sample of it decoded so far, each decoded once while the cursor stays in the
 * segment: sequential playback decodes each sample once, a random time at most two. */
typedef struct marey_mcl_cursor {
    const marey_mcl *clip; /* the clip it was made for */
    uint32_t segment;      /* the decoded segment, UINT32_MAX when none */
    uint32_t decoded;      /* bit m: kept sample m of that segment is decoded */
    struct mareyi_mcl_lanes *lanes; /* per block of 8 tracks: dequantisation, bit offsets */
    float *samples;        /* per kept sample, per block: 4 components of 8 tracks */
    void *memory;          /* the one allocation behind lanes and samples */
    marey_allocator allocator;
    size_t alloc_size;
} marey_mcl_cursor;

MAREY_API marey_result marey_mcl_cursor_init(marey_mcl_cursor *cursor, const marey_mcl *clip,
                                             const marey_allocator *allocator);
/* Forgets the decoded samples (cheaper than a new cursor; results do not depend on it). */
MAREY_API void marey_mcl_cursor_reset(marey_mcl_cursor *cursor);
MAREY_API void marey_mcl_cursor_free(marey_mcl_cursor *cursor);

/* Samples the compressed clip at clip time t (marey_clip_local_time's mapping: clamped to
 * [0, duration] or wrapped) into pose[0 .. joint_count): every joint is written.
 * Rotations between two kept samples are nlerp (normalised lerp) on the shorter arc, its
 * parameter corrected towards slerp's (Kapoulkine's cubic; within 1e-4 rad of slerp);
 * translations and scales are lerp. Fails with MAREY_ERROR_INVALID_ARGUMENT for NULL
 * arguments, a cursor made for another clip or joint_count != clip->joint_count.
 * Allocates nothing. */
MAREY_API marey_result marey_mcl_sample(const marey_mcl *clip, float t, marey_clip_wrap wrap,
                                        marey_mcl_cursor *cursor, marey_transform *pose,
                                        uint32_t joint_count);

/* The compressed clip as an asset, for everything that takes one (the player, the glTF
 * and BVH writers): one node per joint (its name, its parent; the rest transform is the
 * pose at time 0), no meshes, and one clip with the .mcl's name and one track for each
 * channel that changes over the clip, with a key at every grid frame: the runtime's
 * output there, so both agree at every grid frame. The curves are LINEAR (slerp for
 * rotations; STEP where the compressed track holds its samples), so between grid frames
 * rotations differ from marey_mcl_sample's by its nlerp correction (within 1e-4 rad).
 * options may be NULL (its allocator and memory limit are used, the format is
 * MAREY_FORMAT_UNKNOWN). Fails with MAREY_ERROR_INVALID_ARGUMENT for NULL mcl or out,
 * MAREY_ERROR_OUT_OF_MEMORY or MAREY_ERROR_LIMIT; on failure *out is NULL. */
MAREY_API marey_result marey_mcl_to_asset(const marey_mcl *mcl, const marey_load_options *options,
                                          marey_asset **out, marey_error *error);
/* As marey_mcl_to_asset, with keys only at the samples the .mcl kept (each segment's
 * first and last frame and every stride-th frame between): the keyframe reduction the
 * compressor chose, for writers (marey compress IN -o OUT.glb). Each key is the runtime's
 * value at its time. Between keys the curves interpolate as the runtime does but for two
 * things: rotations slerp (the runtime's corrected nlerp is within 1e-4 rad of it), and
 * a frame at a segment boundary is stored by both segments, each within the bound, while
 * the key holds one of them; so the bound is not guaranteed between keys, and the tests
 * measure it (within E p99 on the shared clips, 2 E at most on a thinned chain). */
MAREY_API marey_result marey_mcl_to_asset_kept(const marey_mcl *mcl, const marey_load_options *options,
                                               marey_asset **out, marey_error *error);

/* What marey_mcl_quantize_rotations chose and measured. */
typedef struct marey_quantize_stats {
    uint32_t byte_tracks, short_tracks, float_tracks; /* rotation tracks by key type */
    /* Against the source, at every grid frame and midway between (every joint, its three
     * virtual vertices): with the keys chosen, and with float keys (before). */
    float max_error, p99_error, float_max_error;
} marey_quantize_stats;

/* Rounds the rotation keys of `kept` (marey_mcl_to_asset_kept of mcl, changed in place)
 * to normalised integers, track by track, where the error stays within the bound: each
 * component becomes c / 32767 (or c / 127), exactly the float a glTF reader decodes from
 * a normalised SHORT (BYTE) output, so a writer can store them as such (core glTF 2.0
 * allows both for rotations; marey_gltf_write_options.normalized_rotations). The error is
 * the compressor's (the virtual vertices at mcl->distance) against `source` sampled on
 * `skeleton` (what was compressed), at every grid frame and midway between: each track
 * takes the smallest type whose error alone stays within max(E, the float keys' error);
 * while all of them together exceed it, the track whose type adds the most goes up one
 * (byte, short, float). Byte keys must also stay within 0.0075 of unit length (the
 * validator allows 0.00769). Fails with MAREY_ERROR_INVALID_ARGUMENT for NULL arguments
 * or a kept asset or skeleton that does not match the .mcl, MAREY_ERROR_OUT_OF_MEMORY;
 * the keys are then as they were. stats may be NULL. */
MAREY_API marey_result marey_mcl_quantize_rotations(const marey_mcl *mcl, const marey_skeleton *skeleton,
                                                    const marey_clip *source, marey_asset *kept,
                                                    marey_quantize_stats *stats, marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_CLIP_COMPRESS_H */
