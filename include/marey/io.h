/* marey/io.h — load and write assets by file extension.
 *
 *   .gltf .glb   glTF 2.0 (marey/gltf.h)
 *   .bvh         BVH motion capture (marey/bvh.h)
 *   .obj         Wavefront OBJ meshes (marey/obj.h)
 *   .urdf        robots: the link skeleton with the visual meshes, Z-up (marey/urdf.h)
 *   .stl         STL triangle meshes, binary or ASCII (marey/stl.h), to load
 *
 * A file is known by its first bytes as well: a supported format under another name is
 * loaded, a folder is said to be one, and formats marey does not read (FBX, Blender,
 * COLLADA, 3DS, PLY, USD, Alembic, Maya) are named as such.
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
/* "gltf", "glb", "bvh", "obj", "urdf", "stl", or "unknown". */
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

/* Every writer of marey (assets, images, videos, marey_write_file) writes a temporary file
 * beside its output and renames it into place when complete. An output path that is a
 * symbolic link is written through: the file the link names is replaced, the link stays.
 * New files get mode 0666 less the umask.
 *
 * marey_remove_partial_outputs removes the temporary files of the outputs being written
 * at this moment, in every thread, and stops the ffmpeg process of an MP4 being encoded.
 * It is async-signal-safe: a program's SIGINT/SIGTERM handler calls it, then restores the
 * default action and raises the signal again, so that an interrupted run leaves no
 * partial file behind. marey itself installs no signal handler. */
MAREY_API void marey_remove_partial_outputs(void);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_IO_H */
