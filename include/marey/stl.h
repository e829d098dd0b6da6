/* marey/stl.h — STL triangle meshes in (binary and ASCII), the format most URDF robots
 * name for their link meshes.
 *
 * Binary: an 80-byte header, a little-endian uint32 triangle count, then 50 bytes per
 * triangle (normal and three vertices as little-endian float32 xyz, a uint16 attribute,
 * ignored). A file is binary when its size is exactly 84 + 50 × count; a file of another
 * size is ASCII when it starts with `solid` (after blanks), else an error stating the
 * size the count implies. (Binary headers may start with "solid" too, hence the size
 * test first.)
 *
 * ASCII: `solid [name]`, then per triangle `facet normal nx ny nz`, `outer loop`, three
 * `vertex x y z`, `endloop`, `endfacet`, and `endsolid [name]`; several solids in one
 * file are read one after another into the same mesh. Keywords are case-insensitive,
 * white space of any kind separates them. A missing keyword, a bad or non-finite number,
 * a loop without exactly three vertices or text after the last solid is an error naming
 * the line.
 *
 * The asset: one node (named after the first solid, else the file's base name), one mesh
 * with one MAREY_PRIMITIVE_TRIANGLES primitive, non-indexed: vertex 3t + k is corner k of
 * triangle t, in file order. Every corner of a triangle gets the triangle's normal: the
 * unit cross product (v1 − v0) × (v2 − v0) (counter-clockwise winding is the outside, as
 * the format requires), or the file's normal, normalised, when the triangle is degenerate
 * (zero area), or (0, 0, 1) when both vanish. The file's normals are not trusted over the
 * winding because many exporters write zeros. No material (−1). STL has no units: lengths
 * are as written (URDF meshes are usually metres; <mesh scale> converts others).
 *
 * Memory: the triangle count is checked against the file's size before any allocation,
 * and the asset against the load options' memory limit (MAREY_ERROR_LIMIT). An empty
 * mesh (0 triangles) loads as a node without a mesh.
 */
#ifndef MAREY_STL_H
#define MAREY_STL_H

#include "marey/asset.h"
#include "marey/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What the loader can say beyond the asset. Zero-initialise. */
typedef struct marey_stl_info {
    bool binary;
    uint32_t triangle_count;
    uint32_t degenerate_count; /* triangles of zero area (normal from the file or +Z) */
} marey_stl_info;

/* Loads an STL file (asset format MAREY_FORMAT_STL). options and info may be NULL. On
 * failure *out_asset is NULL and `error` (may be NULL) names the file and line (ASCII) or
 * byte offset (binary). */
MAREY_API marey_result marey_stl_load_file(const char *path, const marey_load_options *options,
                                           marey_asset **out_asset, marey_stl_info *info,
                                           marey_error *error);
/* The same from memory; `name` labels errors (NULL: "<memory>") and names the node when
 * the file names no solid. */
MAREY_API marey_result marey_stl_load_memory(const void *data, size_t size, const char *name,
                                             const marey_load_options *options,
                                             marey_asset **out_asset, marey_stl_info *info,
                                             marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_STL_H */
