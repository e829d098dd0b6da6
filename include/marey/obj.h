/* marey/obj.h — Wavefront OBJ meshes in and out (positions, normals, texture coordinates,
 * polygonal faces, and materials from .mtl files: diffuse colour, opacity, diffuse
 * texture).
 *
 * Reading. Statements, one per line (a backslash at the end of a line joins the next one;
 * CRLF and LF line ends; `#` starts a comment):
 *   v x y z [w | r g b | w r g b]   a position; w and vertex colours are read and ignored
 *                                   (w only weights rational curves, which marey does not
 *                                   read; a w other than 1 is reported once as a warning)
 *   vt u [v [w]]                    a texture coordinate (v defaults to 0, w is ignored),
 *                                   stored as (u, 1 − v): OBJ's v runs up from the bottom
 *                                   of the image, marey's (glTF's) down from the top
 *   vn x y z                        a normal (kept as written, not renormalised)
 *   f c1 c2 c3 ...                  a polygon of at least 3 corners, each `v`, `v/vt`,
 *                                   `v//vn` or `v/vt/vn`; indices are 1-based, negative
 *                                   ones count back from the last element read so far
 *                                   (−1 is the last); positive ones may refer forward
 *   mtllib FILE...                  material libraries, relative to the OBJ's directory
 *                                   (marey_obj_load_file only; from memory: a warning)
 *   usemtl NAME                     the material of the faces that follow
 *   o g s                           accepted and ignored, except that the first `o` name
 *                                   names the mesh and node (else the file's base name)
 *   l p                             lines and points: ignored with a warning
 *   anything else                   ignored with a warning naming the line
 * All faces go into one mesh with one MAREY_PRIMITIVE_TRIANGLES primitive: groups and
 * objects do not split it, so that the vertex order below holds for the whole file. Only
 * faces of different materials do: when they use more than one (no material counting as
 * one), the mesh gets one primitive per material, in order of first use, each with the
 * faces of that material in file order and the vertices they use in the order below (a
 * vertex two materials share is in both; one no face uses is left out).
 * A file with vertices but no face gives a MAREY_PRIMITIVE_POINTS primitive;
 * a file with no vertex gives a node without a mesh. The asset has one node (the
 * skeleton is built, one joint with the identity rest transform).
 *
 * Triangulation. Triangles are kept; a polygon is projected onto its best-fit plane
 * (Newell's normal) and, when convex there, split as a fan from its first corner; a
 * concave one is split by ear clipping (each ear the convex corner whose triangle holds no
 * other corner of the remaining polygon). The triangles keep the polygon's winding.
 * Polygons whose Newell normal vanishes (degenerate), that have more than
 * MAREY_OBJ_MAX_EAR_CLIP corners, or that ear clipping cannot finish (self-intersecting)
 * fall back to the fan.
 *
 * Vertex order. Texture coordinates are kept when every face corner has a vt index,
 * normals when every corner has a vn index; when only some corners have one, that
 * attribute is dropped with a warning.
 *   - Direct case: every corner uses the same index for v as for its vt and vn (or has
 *     only v). The output vertices are then exactly the `v` list, in file order, with
 *     texcoords[i] = vt i and normals[i] = vn i.
 *   - Otherwise (split case), output vertex i < (number of v lines) is still `v` line i,
 *     carrying the texture coordinate and normal of the first face corner that uses it;
 *     every further distinct (v, vt, vn) combination of a face corner gets a new vertex,
 *     appended in the order the corners appear in the file. marey_obj_info's
 *     position_index maps each vertex to its `v` line, and marey_obj_write_file given it
 *     writes the same `v` lines back, in the same order.
 * A vertex that no face uses gets texture coordinate (0, 0) and normal (0, 0, 1) when
 * the file gives it none (a vt or vn of the same index).
 *
 * Materials (.mtl). Statements read: `newmtl NAME`, `Kd r [g b]` (the base colour
 * factor, taken as linear), `d a` (opacity) or `Tr t` (transparency: opacity 1 − t; `d`
 * wins when both are given), `map_Kd [options] FILE` (the diffuse texture, relative to the
 * .mtl's directory; options such as -s, -o, -clamp are skipped and ignored). Every other
 * statement is ignored. Each material becomes a marey_material: base_color = (Kd, opacity),
 * metallic 0, roughness 1, BLEND when the opacity is below 1, else OPAQUE; a map_Kd file
 * becomes a marey_image (its bytes, its uri as written, its mime type from the bytes'
 * signature or the name's extension) and a marey_texture (default sampler) that
 * base_color_texture names. Materials are in .mtl order; each primitive's `material`
 * indexes them (-1: none). Not errors, warnings: a .mtl or texture file that cannot be
 * read (left out), a bad statement in a .mtl (skipped; the warning names the .mtl file and
 * line), a usemtl name no .mtl defines (its faces get no material).
 *
 * Errors name the file and line: "bunny.obj:1203: face index 5012 out of range (4000
 * vertices)" (marey_error_format of error->file, error->line and the message). Faults:
 * a bad or non-finite number, too few or too many values, an index of 0, out of range or
 * not an integer, a corner that is not one of the four forms, a face with fewer than 3
 * corners, more than 2^32 − 1 elements. The file and every array are bounded by the load
 * options' memory limit (MAREY_ERROR_LIMIT).
 *
 * Writing. `v`, then `vt` and `vn` when the primitive has them, then `f` (one per
 * triangle), 9 significant digits (enough for float to round-trip). Node transforms are
 * applied: each node (of the scene) that holds a mesh is written as an `o` block where its
 * world matrix (the parents' matrices times its own, from the rest transforms) places it,
 * normals by the inverse transpose and renormalised, corners reversed under a mirroring
 * matrix so that faces keep their outward side; a skinned mesh is written as stored (its
 * bind pose: glTF ignores the transform of a skinned mesh's node), and so is a mesh no
 * node holds. Each primitive is a `g` group. The file's header comment says so. Texture
 * coordinates are written as (u, 1 − v). Materials are not written. TRIANGLES, TRIANGLE_STRIP and
 * TRIANGLE_FAN primitives are written as triangles, POINTS as vertices only; LINES are
 * refused (MAREY_ERROR_UNSUPPORTED). Every vertex gets its own v, vt and vn line, so the
 * written file reads back with the same vertex count and order — except when a
 * position_index is given (above). Files are written atomically (a temporary file beside
 * the path, then renamed): on failure the path is left as it was.
 */
#ifndef MAREY_OBJ_H
#define MAREY_OBJ_H

#include "marey/asset.h"
#include "marey/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Polygons with more corners than this are fanned instead of ear clipped (ear clipping
 * costs O(n²) per polygon). */
#define MAREY_OBJ_MAX_EAR_CLIP 1024

/* What the loader can say beyond the asset. Zero-initialise. */
typedef struct marey_obj_info {
    uint32_t position_count;        /* `v` lines read */
    uint32_t texcoord_count;        /* `vt` lines */
    uint32_t normal_count;          /* `vn` lines */
    uint32_t face_count;            /* `f` lines (polygons before triangulation) */
    bool split;                     /* the split case above (vertex_count > position_count
                                       possible) */
    /* For each vertex of the mesh's primitives (the first primitive's, then the next
     * one's, ...), its 0-based `v` line; in the asset's arena, NULL when the file has no
     * vertex. Identity in the direct case of a file with one material. */
    const uint32_t *position_index;
} marey_obj_info;

/* Loads an OBJ file. options may be NULL. `info` may be NULL. On failure *out_asset is
 * NULL and `error` (may be NULL) names the file and line. Warnings (with their line) go
 * to asset->warnings and to options->warning when set; nothing is printed. */
MAREY_API marey_result marey_obj_load_file(const char *path, const marey_load_options *options,
                                           marey_asset **out_asset, marey_obj_info *info,
                                           marey_error *error);
/* The same from memory (`size` bytes, no NUL needed); `name` labels errors (NULL:
 * "<memory>") and names the mesh when the file has no `o`. */
MAREY_API marey_result marey_obj_load_memory(const void *data, size_t size, const char *name,
                                             const marey_load_options *options,
                                             marey_asset **out_asset, marey_obj_info *info,
                                             marey_error *error);

/* Zero-initialise: zero means the default. */
typedef struct marey_obj_write_options {
    MAREY_OPTIONS_BEGIN
    int precision; /* significant digits; 0: 9 */
    /* When set, the asset must have exactly one mesh (the one marey_obj_load gave) and
     * position_index[i] < position_count names the `v` line of its vertex i (counted over
     * its primitives one after the other): the mesh is written once, with position_count
     * `v` lines before its groups, line k holding the position of the first vertex that
     * maps to k (a line no vertex maps to is written as 0 0 0), and faces refer to them.
     * From marey_obj_info, to write back the `v` lines of a split-case file. */
    const uint32_t *position_index;
    uint32_t position_count;
    marey_allocator allocator; /* the text, scratch and temporary file name; zero: malloc */
    /* Warnings (see marey/core.h) for what OBJ cannot hold (point primitives, morph
     * targets, skins and clips): passed to `warning` as they happen, and their number
     * stored in *warning_count when it is not NULL (0 when there were none). */
    marey_warning_fn warning;
    void *warning_user;
    uint32_t *warning_count;
    MAREY_OPTIONS_END
} marey_obj_write_options;

/* Fills *out with the text (NUL-terminated, out->size bytes without the NUL), allocated
 * with options->allocator: release it with marey_buffer_free(out). On failure *out is
 * empty. marey_obj_write_file writes the same text atomically (a temporary file beside
 * `path`, renamed when complete: a failure leaves no file). */
MAREY_API marey_result marey_obj_write_memory(const marey_asset *asset,
                                              const marey_obj_write_options *options,
                                              marey_buffer *out, marey_error *error);
MAREY_API marey_result marey_obj_write_file(const marey_asset *asset, const char *path,
                                            const marey_obj_write_options *options,
                                            marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_OBJ_H */
