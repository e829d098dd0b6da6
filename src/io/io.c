#include "internal.h"
#include "marey/bvh.h"
#include "marey/gltf.h"
#include "marey/io.h"
#include "marey/obj.h"
#include "marey/stl.h"
#include "marey/urdf.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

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
    if (ends_with(path, ".stl")) return MAREY_FORMAT_STL;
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
    case MAREY_FORMAT_STL: return "stl";
    default: return "unknown";
    }
}

static marey_result unknown_format(const char *path, marey_error *error, const char *what)
{
    mareyi_fail(error, MAREY_ERROR_UNSUPPORTED, "cannot %s this format (known: %s)", what,
                ".gltf, .glb, .bvh, .obj; .urdf, .stl to load");
    mareyi_error_where(error, path, NULL, 0, 0);
    return MAREY_ERROR_UNSUPPORTED;
}

/* ---- formats by content ------------------------------------------------------------------
 * The first bytes of a file name its format more surely than its extension: a supported
 * one is loaded whatever the file is called, and the formats people most often try (other
 * tools' scene files) are named, with what to do instead, rather than failing deep inside
 * a parser ("malformed JSON near byte 0"). */

#define SNIFF_BYTES 1024

/* Formats marey does not read, by extension, with their names. */
static const struct {
    const char *ext, *name;
} foreign_exts[] = {
    {".fbx", "FBX"},          {".blend", "Blender's .blend"}, {".dae", "COLLADA"},
    {".3ds", "3DS"},          {".ply", "PLY"},                {".usd", "USD"},
    {".usda", "USD"},         {".usdc", "USD"},               {".usdz", "USD"},
    {".abc", "Alembic"},      {".ma", "Maya"},                {".mb", "Maya"},
    {".max", "3ds Max"},      {".c4d", "Cinema 4D"},          {".x3d", "X3D"},
};

static bool starts(const unsigned char *b, size_t n, const char *magic)
{
    size_t m = strlen(magic);
    return n >= m && !memcmp(b, magic, m);
}

static bool contains(const unsigned char *b, size_t n, const char *needle)
{
    size_t m = strlen(needle);
    for (size_t i = 0; i + m <= n; i++)
        if (!memcmp(b + i, needle, m)) return true;
    return false;
}

static uint32_t le32(const unsigned char *b)
{
    return (uint32_t)b[0] | ((uint32_t)b[1] << 8) | ((uint32_t)b[2] << 16) | ((uint32_t)b[3] << 24);
}

/* What the first n bytes of a file of file_size bytes are: a format marey reads, or
 * MAREY_FORMAT_UNKNOWN with *foreign naming one it does not (NULL: not recognised). */
static marey_asset_format sniff(const unsigned char *b, size_t n, uint64_t file_size,
                                const char **foreign)
{
    *foreign = NULL;
    if (starts(b, n, "glTF")) return MAREY_FORMAT_GLB;
    if (starts(b, n, "Kaydara FBX Binary")) return *foreign = "FBX (binary)", MAREY_FORMAT_UNKNOWN;
    if (starts(b, n, "BLENDER")) return *foreign = "Blender's .blend", MAREY_FORMAT_UNKNOWN;
    if (starts(b, n, "PXR-USDC")) return *foreign = "USD", MAREY_FORMAT_UNKNOWN;
    if (starts(b, n, "Ogawa")) return *foreign = "Alembic", MAREY_FORMAT_UNKNOWN;
    if (starts(b, n, "\x1f\x8b")) return *foreign = "a gzip-compressed file", MAREY_FORMAT_UNKNOWN;
    if (starts(b, n, "PK\x03\x04")) return *foreign = "a ZIP archive", MAREY_FORMAT_UNKNOWN;
    if (starts(b, n, "ply\n") || starts(b, n, "ply\r\n")) return *foreign = "PLY", MAREY_FORMAT_UNKNOWN;
    /* 3DS: the main chunk 0x4D4D, whose length is the file's. */
    if (n >= 6 && b[0] == 0x4D && b[1] == 0x4D && le32(b + 2) == file_size)
        return *foreign = "3DS", MAREY_FORMAT_UNKNOWN;
    /* Binary STL: an 80-byte header, a triangle count, 50 bytes per triangle. */
    bool binary_stl = n >= 84 && 84 + 50 * (uint64_t)le32(b + 80) == file_size;
    /* Text formats: after a byte-order mark and white space. */
    size_t i = starts(b, n, "\xEF\xBB\xBF") ? 3 : 0;
    while (i < n && (b[i] == ' ' || b[i] == '\t' || b[i] == '\r' || b[i] == '\n')) i++;
    const unsigned char *t = b + i;
    size_t tn = n - i;
    if (starts(t, tn, "; FBX")) return *foreign = "FBX (ASCII)", MAREY_FORMAT_UNKNOWN;
    if (starts(t, tn, "#usda")) return *foreign = "USD", MAREY_FORMAT_UNKNOWN;
    if (starts(t, tn, "//Maya")) return *foreign = "Maya", MAREY_FORMAT_UNKNOWN;
    if (starts(t, tn, "HIERARCHY")) return MAREY_FORMAT_BVH;
    if (starts(t, tn, "{")) return MAREY_FORMAT_GLTF;
    if (starts(t, tn, "<")) {
        if (contains(t, tn, "<COLLADA")) return *foreign = "COLLADA", MAREY_FORMAT_UNKNOWN;
        if (contains(t, tn, "<X3D")) return *foreign = "X3D", MAREY_FORMAT_UNKNOWN;
        if (contains(t, tn, "<robot")) return MAREY_FORMAT_URDF;
        return MAREY_FORMAT_UNKNOWN;
    }
    if (starts(t, tn, "solid") && contains(t, tn, "facet")) return MAREY_FORMAT_STL;
    if (binary_stl) return MAREY_FORMAT_STL;
    /* OBJ: the first statement that is not a comment is one of OBJ's. */
    while (tn && t[0] == '#') {
        while (tn && t[0] != '\n') t++, tn--;
        while (tn && (t[0] == '\n' || t[0] == '\r' || t[0] == ' ' || t[0] == '\t')) t++, tn--;
    }
    static const char *const obj_keys[] = {"v ", "vt ", "vn ", "f ", "o ", "g ", "s ", "mtllib ",
                                           "usemtl "};
    for (size_t k = 0; k < sizeof obj_keys / sizeof obj_keys[0]; k++)
        if (starts(t, tn, obj_keys[k])) return MAREY_FORMAT_OBJ;
    return MAREY_FORMAT_UNKNOWN;
}

/* A format that marey cannot read: named, with what to do. */
static marey_result foreign_format(const char *path, marey_error *error, const char *name)
{
    mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                "%s is not supported; convert it to glTF (.glb), or give a file that marey "
                "reads: .gltf, .glb, .bvh, .obj, .urdf, .stl",
                name);
    mareyi_error_where(error, path, NULL, 0, 0);
    return MAREY_ERROR_UNSUPPORTED;
}

/* Looks at the file before a loader does: a folder or a file that does not open is said
 * to be so; *sniffed is what its first bytes are (MAREY_FORMAT_UNKNOWN for anything else,
 * and for what is not a regular file, such as a pipe, which is left unread). */
static marey_result look_at(const char *path, marey_asset_format *sniffed, const char **foreign,
                            marey_error *error)
{
    *sniffed = MAREY_FORMAT_UNKNOWN;
    *foreign = NULL;
    struct stat st;
    if (stat(path, &st) != 0) {
        int err = errno;
        mareyi_fail(error, MAREY_ERROR_IO, "cannot open: %s", strerror(err));
        mareyi_error_where(error, path, NULL, 0, 0);
        return MAREY_ERROR_IO;
    }
    if (S_ISDIR(st.st_mode)) {
        mareyi_fail(error, MAREY_ERROR_IO, "is a directory, not a file");
        mareyi_error_where(error, path, NULL, 0, 0);
        return MAREY_ERROR_IO;
    }
    if (!S_ISREG(st.st_mode)) return MAREY_OK;
    FILE *f = fopen(path, "rb");
    if (!f) return MAREY_OK; /* the loader says why */
    unsigned char b[SNIFF_BYTES];
    size_t n = fread(b, 1, sizeof b, f);
    fclose(f);
    *sniffed = sniff(b, n, (uint64_t)st.st_size, foreign);
    return MAREY_OK;
}

marey_result marey_asset_load_file(const char *path, const marey_load_options *options,
                                   marey_asset **out_asset, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    *out_asset = NULL;
    if (!path) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no path");
    marey_asset_format format = marey_asset_format_from_path(path), sniffed;
    const char *foreign = NULL;
    marey_result lr = look_at(path, &sniffed, &foreign, error);
    if (lr != MAREY_OK) return lr;
    if (foreign) return foreign_format(path, error, foreign);
    /* The extension decides when it is a known one (the loaders say what is wrong with
     * the content); the content otherwise. */
    if (format == MAREY_FORMAT_UNKNOWN) format = sniffed;
    if (format == MAREY_FORMAT_UNKNOWN)
        for (size_t i = 0; i < sizeof foreign_exts / sizeof foreign_exts[0]; i++)
            if (ends_with(path, foreign_exts[i].ext))
                return foreign_format(path, error, foreign_exts[i].name);
    switch (format) {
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
    case MAREY_FORMAT_STL: return marey_stl_load_file(path, options, out_asset, NULL, error);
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
