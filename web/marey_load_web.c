/* web/marey_load_web.c — loading an asset from bytes in the WebAssembly module (marey-io):
 * glTF and GLB (images kept as encoded bytes: the page decodes them), BVH, OBJ, STL and
 * URDF (the robot's skeleton, with the visual meshes found among the files the page gave),
 * picked by the name's extension, else by the first bytes. */
#include "marey_web.h"

#include "marey/bvh.h"
#include "marey/gltf.h"
#include "marey/obj.h"
#include "marey/stl.h"
#include "marey/urdf.h"

#include <emscripten/emscripten.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static bool has_ext(const char *name, const char *ext)
{
    size_t n = strlen(name), e = strlen(ext);
    return n >= e && !strcasecmp(name + n - e, ext);
}

static marey_asset_format guess(const char *name, const uint8_t *b, size_t n)
{
    if (has_ext(name, ".gltf")) return MAREY_FORMAT_GLTF;
    if (has_ext(name, ".glb")) return MAREY_FORMAT_GLB;
    if (has_ext(name, ".bvh")) return MAREY_FORMAT_BVH;
    if (has_ext(name, ".obj")) return MAREY_FORMAT_OBJ;
    if (has_ext(name, ".stl")) return MAREY_FORMAT_STL;
    if (has_ext(name, ".urdf")) return MAREY_FORMAT_URDF;
    if (n >= 4 && !memcmp(b, "glTF", 4)) return MAREY_FORMAT_GLB;
    size_t i = 0;
    if (n >= 3 && !memcmp(b, "\xEF\xBB\xBF", 3)) i = 3; /* a UTF-8 byte order mark */
    while (i < n && (b[i] == ' ' || b[i] == '\t' || b[i] == '\r' || b[i] == '\n')) i++;
    if (i < n && b[i] == '{') return MAREY_FORMAT_GLTF;
    if (n - i >= 9 && !memcmp(b + i, "HIERARCHY", 9)) return MAREY_FORMAT_BVH;
    return MAREY_FORMAT_UNKNOWN;
}

/* Loads `size` bytes named `name` (used for the format and in messages). base_dir: the
 * folder (in the module's file system) that a .gltf's relative URIs resolve in, or NULL /
 * "" for none (an external URI is then an error). Returns a handle that holds the asset,
 * or, when loading failed, the loader's message (marey_web_message); NULL only when out of
 * memory. */
EMSCRIPTEN_KEEPALIVE marey_web_asset *marey_web_load(const uint8_t *data, size_t size, const char *name,
                                                     const char *base_dir)
{
    marey_web_asset *h = calloc(1, sizeof *h);
    if (!h) return NULL;
    if (!name || !*name) name = "<memory>";
    if (base_dir && !*base_dir) base_dir = NULL;
    marey_load_options options = {0};
    marey_error err = {0};
    marey_asset *asset = NULL;
    marey_result r;
    switch (guess(name, data, size)) {
    case MAREY_FORMAT_GLTF:
    case MAREY_FORMAT_GLB:
        r = marey_gltf_load_memory(data, size, base_dir, name, &options, &asset, &err);
        break;
    case MAREY_FORMAT_BVH:
        r = marey_bvh_load_memory(data, size, name, &options, &asset, &err);
        break;
    case MAREY_FORMAT_OBJ:
        r = marey_obj_load_memory(data, size, name, &options, &asset, NULL, &err);
        break;
    case MAREY_FORMAT_STL:
        r = marey_stl_load_memory(data, size, name, &options, &asset, NULL, &err);
        break;
    case MAREY_FORMAT_URDF: {
        /* Messages name the file as given; its meshes are looked for as if it lay in
         * base_dir, so relative and package:// paths resolve among the page's files. */
        marey_urdf *robot = NULL;
        r = marey_urdf_load_memory(data, size, name, &options, &robot, &err);
        if (r == MAREY_OK && base_dir) {
            char path[1024];
            snprintf(path, sizeof path, "%s/%s", base_dir, name);
            if (!(robot->file = marey_arena_strdup(&robot->arena, path))) {
                marey_urdf_free(robot);
                snprintf(h->message, sizeof h->message, "%s: out of memory", name);
                return h;
            }
        }
        if (r == MAREY_OK) r = marey_urdf_to_asset(robot, &options, &asset, &err);
        marey_urdf_free(robot);
        break;
    }
    default:
        snprintf(h->message, sizeof h->message,
                 "%s: not a glTF, GLB, BVH, OBJ, STL or URDF file (name it .gltf, .glb, .bvh, .obj, .stl "
                 "or .urdf)", name);
        return h;
    }
    if (r != MAREY_OK) {
        mareyi_web_fail(h->message, &err, r);
        return h;
    }
    mareyi_web_adopt(h, asset);
    return h;
}
