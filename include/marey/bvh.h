/* marey/bvh.h — BVH motion capture in and out.
 *
 * A BVH file is a HIERARCHY (ROOT/JOINT/End Site, OFFSET, CHANNELS in any order and
 * count 0..6, several ROOTs allowed) and a MOTION block (Frames, Frame Time, one line of
 * channel values per frame). Loading gives a marey_asset with one node per joint in file
 * order (End Sites included, named "<parent>/EndSite", a second End Site of the same
 * joint "<parent>/EndSite#2") and, when Frames > 0, one clip. Conventions (those of the
 * common readers, three.js BVHLoader among them):
 *   - rotation channels compose in the order listed, R = R_c1 R_c2 R_c3 (intrinsic; a
 *     joint's channel order maps to the marey_euler_order of the same name, kept in
 *     nodes[].euler_order, and the list itself in nodes[].channels), degrees in the file;
 *   - local translation = OFFSET + (Xposition, Yposition, Zposition), the offset added
 *     for the root too; translation applies outside the rotation (local = T R) wherever
 *     the position channels appear in the list;
 *   - the rest pose (skeleton.rest) is OFFSET with no rotation;
 *   - frame i is at time (float)(i × Frame Time), the product taken in double; the clip
 *     lasts (Frames − 1) × Frame Time.
 * Tracks: a joint with a position channel gets a MAREY_TRACK_TRANSLATION track (LINEAR,
 * dim 3), a joint with a rotation channel a MAREY_TRACK_ROTATION track (MAREY_CURVE_QUAT,
 * LINEAR = slerp, dim 4), one key per frame; the key times are shared by all tracks.
 * Joints without position channels keep OFFSET as their (constant) rest translation and
 * get no translation track. Rotation keys are computed in double and stored as float,
 * normalised in double before rounding.
 * Units are the file's own; no axis change is made.
 *
 * Errors carry the file name (the `name` given to marey_bvh_load_memory, the path for
 * marey_bvh_load_file), the 1-based line and column, and say what was expected:
 * marey_error_format gives e.g. "walk.bvh:57:3: expected '{' after JOINT name, found 'OFFSET'".
 * See docs/bvh.md for the list of errors and limits.
 */
#ifndef MAREY_BVH_H
#define MAREY_BVH_H

#include "marey/asset.h"
#include "marey/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Joints (End Sites included) nested deeper than this are refused with
 * MAREY_ERROR_LIMIT. Real skeletons stay under 40 levels. */
#define MAREY_BVH_MAX_DEPTH 256

/* Loads a BVH file. options may be NULL (defaults); options->memory_limit bounds the
 * file buffer and the asset, and is checked against the Frames count before the keys
 * are allocated. On failure *out_asset is NULL and `error` (may be NULL) says where. */
MAREY_API marey_result marey_bvh_load_file(const char *path, const marey_load_options *options,
                                           marey_asset **out_asset, marey_error *error);
/* The same from memory (`size` bytes, no NUL needed). `name` is used in error messages
 * (NULL: "<memory>") and for the clip's name (its base name without extension). */
MAREY_API marey_result marey_bvh_load_memory(const void *data, size_t size, const char *name,
                                             const marey_load_options *options,
                                             marey_asset **out_asset, marey_error *error);

/* Zero-initialise: zero means the default. */
typedef struct marey_bvh_write_options {
    MAREY_OPTIONS_BEGIN
    uint32_t clip;        /* which clip of the asset (ignored when it has none) */
    float frame_time;     /* seconds per frame; 0: the clip's own key spacing, or 1/30 */
    int precision;        /* significant digits of the values; 0: 9 (float round trip) */
    marey_allocator allocator; /* the text, scratch and temporary file name; zero: malloc */
    /* Warnings (see marey/core.h), such as tracks BVH has no channel for: passed to
     * `warning` as they happen, and their number stored in *warning_count when it is
     * not NULL (0 when there were none). */
    marey_warning_fn warning;
    void *warning_user;
    uint32_t *warning_count;
    MAREY_OPTIONS_END
} marey_bvh_write_options;

/* Writes the asset's skeleton and one clip, sampled at i × frame_time.
 *
 * When the asset came from BVH (asset->format == MAREY_FORMAT_BVH), joints keep their
 * channel lists (nodes[].channels) and leaves without channels named ".../EndSite" are
 * written as End Sites. Rotation channels are the Euler angles of the sampled rotation
 * in the joint's order (marey_euler_from_quat), and of the two angle triples that give
 * each rotation (and their 2π turns) the one closest to the previous frame is written,
 * so the angle curves do not jump by 360°. A rotation list the angles cannot be
 * recovered for (a repeated axis other than a proper Euler order, more than three
 * rotation channels) is written as the three channels of the joint's euler_order.
 *
 * Other assets: the root joints get Xposition Yposition Zposition Zrotation Xrotation
 * Yrotation, other joints Zrotation Xrotation Yrotation (with the three position
 * channels first when the clip has a translation track for them), and leaves that the
 * clip does not animate become End Sites. OFFSET is the rest translation; a rest
 * rotation is carried by the rotation channels of every frame. Scale tracks and
 * morph weights have no BVH channel and are not written (one warning says how many
 * tracks were left out).
 *
 * marey_bvh_write_file writes atomically (a temporary file beside `path`, then renamed:
 * a failure leaves no file). marey_bvh_write_memory fills *out with the NUL-terminated
 * text (out->size bytes without the NUL), allocated with options->allocator: release it
 * with marey_buffer_free(out). On failure *out is empty. */
MAREY_API marey_result marey_bvh_write_file(const marey_asset *asset, const char *path,
                                            const marey_bvh_write_options *options,
                                            marey_error *error);
MAREY_API marey_result marey_bvh_write_memory(const marey_asset *asset,
                                              const marey_bvh_write_options *options,
                                              marey_buffer *out, marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_BVH_H */
