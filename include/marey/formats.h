/* marey/formats.h — marey's own JSON formats (marey-io): curve sets, FFD lattices and
 * skeletons for rigging. Their data types are core (marey/curve.h, deform.h, asset.h);
 * reading and writing them needs the io tier (its JSON reader and files).
 */
#ifndef MAREY_FORMATS_H
#define MAREY_FORMATS_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/curve.h"
#include "marey/deform.h"

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- curve sets -------------------------------------------------------------------------
 * The format is in marey/curve.h and docs/curves.md. */
/* Parses `size` bytes of JSON. `filename` (may be NULL) is only copied into the error.
 * Errors name the JSON path: "curves[1].keys[3].time: times must increase". On failure
 * *out is left empty (nothing to free). `allocator` may be NULL. */
MAREY_API marey_result marey_curve_set_load_memory(const char *json, size_t size, const char *filename,
                                             const marey_allocator *allocator,
                                             marey_curve_set *out, marey_error *error);
MAREY_API marey_result marey_curve_set_load_file(const char *path, const marey_allocator *allocator,
                                            marey_curve_set *out, marey_error *error);

/* ---- FFD lattices ------------------------------------------------------------------------ */
/* The lattice file (JSON):
 *   { "format": "marey-lattice", "version": 1,
 *     "basis": "bernstein" | "bspline",     (optional, default "bernstein")
 *     "degree": [3, 3, 3],                  (optional, B-spline only)
 *     "outside": "keep" | "extrapolate",    (optional, default "keep")
 *     "origin": [x, y, z], "axes": [[Sx, Sy, Sz], [Tx, Ty, Tz], [Ux, Uy, Uz]],
 *     "divisions": [l, m, n],
 *     "points": [[x, y, z], ...] }          ((l+1)(m+1)(n+1), i fastest, then j, then k)
 * Errors carry the JSON path of the offending value in error->path ("points[12][1]") and,
 * for syntax errors, the line and column. The control points are allocated in `arena`.
 * `file_name` only labels errors (may be NULL). */
MAREY_API marey_result marey_lattice_load_memory(const char *text, size_t size, const char *file_name,
                                               marey_arena *arena, marey_lattice *out,
                                               marey_error *error);
MAREY_API marey_result marey_lattice_load_file(const char *path, marey_arena *arena,
                                               marey_lattice *out, marey_error *error);
/* Writes the JSON text (NUL-terminated) into buf when size is large enough and returns
 * the length it needs without the NUL (snprintf style: call with NULL, 0 first). Floats
 * are written with 9 significant digits, so load(save(x)) == x bit for bit. */
MAREY_API size_t marey_lattice_write_json(const marey_lattice *lattice, char *buf, size_t size);
/* Options of marey_lattice_write_file. Zero-initialise; every field is optional. */
typedef struct marey_lattice_write_options {
    MAREY_OPTIONS_BEGIN
    marey_allocator allocator; /* the text and the temporary file name; zero: malloc */
    /* Warnings (see marey/core.h): passed to `warning` as they happen and counted into
     * *warning_count when it is not NULL. The lattice writer has none today: a lattice
     * that validates is written exactly. */
    marey_warning_fn warning;
    void *warning_user;
    uint32_t *warning_count;
    MAREY_OPTIONS_END
} marey_lattice_write_options;
/* Validates the lattice and writes its JSON to `path` atomically (a temporary file beside
 * it, renamed when complete: a failure leaves no file). options may be NULL. */
MAREY_API marey_result marey_lattice_write_file(const marey_lattice *lattice, const char *path,
                                               const marey_lattice_write_options *options,
                                               marey_error *error);


/* Names before 0.2. */
#define marey_curve_set_parse marey_curve_set_load_memory
#define marey_curve_set_load marey_curve_set_load_file
#define marey_lattice_load_json marey_lattice_load_memory
#define marey_lattice_save_file marey_lattice_write_file

/* ---- skeleton files for rigging ------------------------------------------------------------
 * A small JSON format for a skeleton to rig a mesh with (`marey rig --skeleton S.json`):
 *
 *   {"joints": [
 *      {"name": "hip",   "parent": null,  "translation": [0, 1, 0]},
 *      {"name": "knee",  "parent": "hip", "translation": [0, -0.5, 0],
 *       "rotation": [0, 0, 0, 1], "scale": [1, 1, 1]},
 *      ...]}
 *
 * Each joint: "name" (a string, required, unique), "parent" (null or absent for a root, the
 * name of a joint listed BEFORE it, or its index in the list), and its rest transform
 * relative to the parent: "translation" [x, y, z] (default 0), "rotation" a unit quaternion
 * [x, y, z, w] (the glTF order; default identity; one further than 1e-3 from unit length is
 * an error, a nearer one is renormalised), "scale" [x, y, z] (default 1). Other members are
 * ignored. Errors name the file and the JSON path: `joints[3].parent: no joint named "knee"
 * before this one`.
 *
 * The result is an asset with one node per joint (in file order, parents first) and its
 * skeleton; no meshes or clips. */
MAREY_API marey_result marey_skeleton_json_load_file(const char *path,
                                                     const marey_load_options *options,
                                                     marey_asset **out_asset, marey_error *error);
/* From memory; `name` is used in error messages (NULL: "<memory>"). */
MAREY_API marey_result marey_skeleton_json_load_memory(const char *text, size_t size,
                                                       const char *name,
                                                       const marey_load_options *options,
                                                       marey_asset **out_asset,
                                                       marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_FORMATS_H */
