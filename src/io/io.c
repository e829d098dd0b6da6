#include "internal.h"
#include "marey/bvh.h"
#include "marey/gltf.h"
#include "marey/io.h"
#include "marey/obj.h"
#include "marey/urdf.h"

#include <string.h>
#include <strings.h>

static bool ends_with(const char *s, const char *ext)
{
    size_t n = strlen(s), e = strlen(ext);
    return n >= e && strcasecmp(s + n - e, ext) == 0;
}

marey_asset_format marey_asset_format_from_path(const char *path)
{
    if (!path) return MAREY_FORMAT_UNKNOWN;
    if (ends_with(path, ".gltf")) return MAREY_FORMAT_GLTF;
    if (ends_with(path, ".glb")) return MAREY_FORMAT_GLB;
    if (ends_with(path, ".bvh")) return MAREY_FORMAT_BVH;
    if (ends_with(path, ".obj")) return MAREY_FORMAT_OBJ;
    if (ends_with(path, ".urdf")) return MAREY_FORMAT_URDF;
    return MAREY_FORMAT_UNKNOWN;
}

const char *marey_asset_format_name(marey_asset_format format)
{
    switch (format) {
    case MAREY_FORMAT_GLTF: return "gltf";
    case MAREY_FORMAT_GLB: return "glb";
    case MAREY_FORMAT_BVH: return "bvh";
    case MAREY_FORMAT_OBJ: return "obj";
    case MAREY_FORMAT_URDF: return "urdf";
    default: return "unknown";
    }
}

static marey_result unknown_format(const char *path, marey_error *error, const char *what)
{
    mareyi_fail(error, MAREY_ERROR_UNSUPPORTED, "cannot %s this format (known: %s)", what,
                ".gltf, .glb, .bvh, .obj; .urdf to load");
    mareyi_error_where(error, path, NULL, 0, 0);
    return MAREY_ERROR_UNSUPPORTED;
}

marey_result marey_asset_load_file(const char *path, const marey_load_options *options,
                                   marey_asset **out_asset, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    *out_asset = NULL;
    switch (marey_asset_format_from_path(path)) {
    case MAREY_FORMAT_GLTF:
    case MAREY_FORMAT_GLB: return marey_gltf_load_file(path, options, out_asset, error);
    case MAREY_FORMAT_BVH: return marey_bvh_load_file(path, options, out_asset, error);
    case MAREY_FORMAT_OBJ: return marey_obj_load_file(path, options, out_asset, NULL, error);
    case MAREY_FORMAT_URDF: {
        /* A robot becomes its link skeleton at joint values 0. */
        marey_urdf *robot = NULL;
        marey_result r = marey_urdf_load_file(path, options, &robot, error);
        if (r != MAREY_OK) return r;
        r = marey_urdf_to_asset(robot, options, out_asset, error);
        marey_urdf_free(robot);
        return r;
    }
    default: return unknown_format(path, error, "load");
    }
}

marey_result marey_asset_write_file(const marey_asset *asset, const char *path, marey_error *error)
{
    switch (marey_asset_format_from_path(path)) {
    case MAREY_FORMAT_GLTF:
    case MAREY_FORMAT_GLB: return marey_gltf_write_file(asset, path, NULL, error);
    case MAREY_FORMAT_BVH: return marey_bvh_write_file(asset, path, NULL, error);
    case MAREY_FORMAT_OBJ: return marey_obj_write_file(asset, path, NULL, error);
    default: return unknown_format(path, error, "write");
    }
}

marey_result marey_write_file(const char *path, const void *data, size_t size, marey_error *error)
{
    return mareyi_write_file_atomic(path, data, size, error);
}
