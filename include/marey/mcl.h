/* marey/mcl.h — compressed clip files (.mcl) on disk: the io tier's side of
 * marey/clip_compress.h (core reads and writes .mcl bytes in memory only). */
#ifndef MAREY_MCL_H
#define MAREY_MCL_H

#include "marey/clip_compress.h"
#include "marey/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Reads the file at `path` and loads it as marey_mcl_load_memory does (allocator may be
 * NULL). Errors name the file in error->file. Files over 1 GiB fail with
 * MAREY_ERROR_LIMIT before they are read. On failure *out is NULL. */
MAREY_API marey_result marey_mcl_load_file(const char *path, const marey_allocator *allocator,
                                           marey_mcl **out, marey_error *error);

/* Writes .mcl bytes (marey_clip_compress's output) to `path` atomically: a temporary file
 * beside it, renamed over `path` once complete. */
MAREY_API marey_result marey_mcl_write_file(const char *path, const marey_buffer *mcl,
                                            marey_error *error);

/* marey_mcl_load_file, then marey_mcl_to_asset: a .mcl file as an asset (options may
 * be NULL: its allocator, memory limit and nothing else are used). Errors name the file. */
MAREY_API marey_result marey_mcl_load_asset_file(const char *path, const marey_load_options *options,
                                                 marey_asset **out, marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_MCL_H */
