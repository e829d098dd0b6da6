/* .mcl files (marey/mcl.h): reading and writing through the io services; the format
 * itself is core's (src/anim/clip_mcl.c). */
#include "marey/mcl.h"
#include "services.h"

marey_result marey_mcl_load_file(const char *path, const marey_allocator *allocator, marey_mcl **out,
                                 marey_error *error)
{
    if (out) *out = NULL;
    if (!path || !out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "path and out must not be NULL");
    marey_buffer buf = {0};
    marey_result r = mareyi_file_read(path, allocator, 0, &buf, error);
    if (r != MAREY_OK) return r;
    r = marey_mcl_load_memory(buf.data, buf.size, allocator, out, error);
    if (r != MAREY_OK) mareyi_error_where(error, path, NULL, 0, 0);
    marey_buffer_free(&buf);
    return r;
}

marey_result marey_mcl_write_file(const char *path, const marey_buffer *mcl, marey_error *error)
{
    if (!path || !mcl || !mcl->data)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "path and mcl bytes must not be NULL");
    marey_result r = mareyi_file_write_atomic(path, NULL, mcl->data, mcl->size, error);
    if (r != MAREY_OK) mareyi_error_where(error, path, NULL, 0, 0);
    return r;
}

marey_result marey_mcl_load_asset_file(const char *path, const marey_load_options *options, marey_asset **out,
                                       marey_error *error)
{
    if (out) *out = NULL;
    if (!path || !out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "path and out must not be NULL");
    marey_mcl *mcl = NULL;
    marey_result r = marey_mcl_load_file(path, options ? &options->allocator : NULL, &mcl, error);
    if (r != MAREY_OK) return r;
    r = marey_mcl_to_asset(mcl, options, out, error);
    if (r != MAREY_OK) mareyi_error_where(error, path, NULL, 0, 0);
    marey_mcl_free(mcl);
    return r;
}
