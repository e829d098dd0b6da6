/* marey/io.h — load and write assets by file extension.
 *
 *   .gltf .glb   glTF 2.0 (marey/gltf.h)
 *   .bvh         BVH motion capture (marey/bvh.h)
 *   .obj         Wavefront OBJ meshes (marey/obj.h)
 *   .urdf        robot descriptions, loaded as their link skeleton (marey/urdf.h)
 *
 * These dispatch to the format's own loader or writer; use those directly for their
 * options. */
#ifndef MAREY_IO_H
#define MAREY_IO_H

#include "marey/asset.h"
#include "marey/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The format a path names by its extension (case-insensitive), or MAREY_FORMAT_UNKNOWN. */
MAREY_API marey_asset_format marey_asset_format_from_path(const char *path);
/* "gltf", "glb", "bvh", "obj", "urdf", or "unknown". */
MAREY_API const char *marey_asset_format_name(marey_asset_format format);

MAREY_API marey_result marey_asset_load_file(const char *path, const marey_load_options *options,
                                             marey_asset **out_asset, marey_error *error);
/* Writes by extension (.gltf, .glb, .bvh, .obj), atomically. */
MAREY_API marey_result marey_asset_write_file(const marey_asset *asset, const char *path,
                                              marey_error *error);

/* Writes `size` bytes to `path` atomically: to a temporary file beside it, then renamed
 * over `path`, so a failure never leaves a half-written file (and an existing one stays
 * as it was). */
MAREY_API marey_result marey_write_file(const char *path, const void *data, size_t size,
                                        marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_IO_H */
