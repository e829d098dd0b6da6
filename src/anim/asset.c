#include "internal.h"
#include "marey/asset.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#define DEFAULT_MEMORY_LIMIT ((size_t)1 << 30)

marey_asset *marey_asset_create(const marey_load_options *options)
{
    if (MAREYI_OPTIONS_DIRTY(options)) return NULL;
    marey_arena arena;
    marey_arena_init(&arena, options ? &options->allocator : NULL,
                     options && options->memory_limit ? options->memory_limit
                                                      : DEFAULT_MEMORY_LIMIT);
    marey_asset *asset = (marey_asset *)marey_arena_alloc(&arena, sizeof *asset);
    if (!asset) {
        marey_arena_reset(&arena);
        return NULL;
    }
    asset->arena = arena;
    if (options) {
        asset->warning = options->warning;
        asset->warning_user = options->warning_user;
    }
    return asset;
}

marey_load_limits marey_load_limits_resolve(const marey_load_options *options)
{
    marey_load_limits l;
    memset(&l, 0, sizeof l);
    if (options) l = options->limits;
#define MAREYI_LIMIT_DEFAULT(field, value) \
    if (!l.field) l.field = (value)
    MAREYI_LIMIT_DEFAULT(max_nodes, 1u << 24);
    MAREYI_LIMIT_DEFAULT(max_meshes, 1u << 24);
    MAREYI_LIMIT_DEFAULT(max_accessors, 1u << 24);
    MAREYI_LIMIT_DEFAULT(max_animations, 1u << 20);
    MAREYI_LIMIT_DEFAULT(max_channels, 1u << 20);
    MAREYI_LIMIT_DEFAULT(max_keys, 1u << 28);
    MAREYI_LIMIT_DEFAULT(max_buffer_bytes, (uint64_t)1 << 36);
    MAREYI_LIMIT_DEFAULT(max_json_depth, 64u);
    MAREYI_LIMIT_DEFAULT(max_bvh_values, (uint64_t)1 << 32);
    MAREYI_LIMIT_DEFAULT(max_obj_vertices, 1u << 28);
    MAREYI_LIMIT_DEFAULT(max_obj_faces, 1u << 28);
    MAREYI_LIMIT_DEFAULT(max_urdf_links, 1u << 16);
    MAREYI_LIMIT_DEFAULT(max_urdf_joints, 1u << 16);
    MAREYI_LIMIT_DEFAULT(max_urdf_file_bytes, (uint64_t)256 << 20);
    MAREYI_LIMIT_DEFAULT(max_stl_triangles, 1u << 28);
#undef MAREYI_LIMIT_DEFAULT
    return l;
}

void marey_asset_free(marey_asset *asset)
{
    if (!asset) return;
    /* The asset lives inside its own arena: copy the arena out before releasing it. */
    marey_arena arena = asset->arena;
    marey_arena_reset(&arena);
}

static bool asset_vwarn(marey_asset *asset, marey_warning_code code, const char *path,
                        uint32_t line, const char *fmt, va_list ap)
{
    if (!asset) return false;
    char buf[512];
    vsnprintf(buf, sizeof buf, fmt, ap);
    marey_warning w = {code, path ? path : "", line, buf};
    if (asset->warning) asset->warning(&w, asset->warning_user);
    /* Warnings grow by doubling inside the arena; the old array is abandoned there. */
    uint32_t n = asset->warning_count;
    if ((n & (n - 1)) == 0) {
        uint32_t cap = n ? 2 * n : 4;
        marey_warning *arr = (marey_warning *)marey_arena_array(&asset->arena, cap, sizeof *arr);
        if (!arr) return false;
        if (n) memcpy(arr, asset->warnings, n * sizeof *arr);
        asset->warnings = arr;
    }
    char *msg = marey_arena_strdup(&asset->arena, buf);
    char *where = marey_arena_strdup(&asset->arena, w.path);
    if (!msg || !where) return false;
    w.message = msg;
    w.path = where;
    asset->warnings[asset->warning_count++] = w;
    return true;
}

bool marey_asset_warn_at(marey_asset *asset, marey_warning_code code, const char *path,
                         uint32_t line, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    bool ok = asset_vwarn(asset, code, path, line, fmt, ap);
    va_end(ap);
    return ok;
}

bool marey_asset_warn(marey_asset *asset, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    bool ok = asset_vwarn(asset, MAREY_WARNING_GENERAL, NULL, 0, fmt, ap);
    va_end(ap);
    return ok;
}

int32_t marey_asset_find_node(const marey_asset *asset, const char *name)
{
    if (!asset || !name) return -1;
    for (uint32_t i = 0; i < asset->node_count; i++)
        if (asset->nodes[i].name && !strcmp(asset->nodes[i].name, name)) return (int32_t)i;
    return -1;
}

marey_result marey_asset_build_skeleton(marey_asset *asset, const marey_transform *rest,
                                        marey_error *error)
{
    uint32_t n = asset->node_count;
    marey_arena *a = &asset->arena;
    marey_skeleton *s = &asset->skeleton;
    s->joint_count = n;
    s->parents = (int32_t *)marey_arena_array(a, n ? n : 1, sizeof *s->parents);
    s->names = (char **)marey_arena_array(a, n ? n : 1, sizeof *s->names);
    s->rest = (marey_transform *)marey_arena_array(a, n ? n : 1, sizeof *s->rest);
    asset->joint_nodes = (uint32_t *)marey_arena_array(a, n ? n : 1, sizeof *asset->joint_nodes);
    /* Children lists in file order, as first-child / next-sibling links. */
    int32_t *first = (int32_t *)marey_arena_array(a, n ? n : 1, sizeof *first);
    int32_t *next = (int32_t *)marey_arena_array(a, n ? n : 1, sizeof *next);
    int32_t *last = (int32_t *)marey_arena_array(a, n ? n : 1, sizeof *last);
    int32_t *stack = (int32_t *)marey_arena_array(a, n ? n : 1, sizeof *stack);
    if (!s->parents || !s->names || !s->rest || !asset->joint_nodes || !first || !next || !last ||
        !stack)
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory building the skeleton");
    for (uint32_t i = 0; i < n; i++) first[i] = next[i] = last[i] = -1;
    for (uint32_t i = 0; i < n; i++) {
        int32_t p = asset->nodes[i].parent;
        if (p < -1 || p >= (int32_t)n || p == (int32_t)i)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "node %u has an invalid parent %d",
                               i, p);
        if (p < 0) continue;
        if (last[p] < 0)
            first[p] = (int32_t)i;
        else
            next[last[p]] = (int32_t)i;
        last[p] = (int32_t)i;
    }
    /* Depth-first from each root in file order; a node reached twice or never is part
     * of a cycle. */
    uint32_t count = 0;
    for (uint32_t r = 0; r < n; r++) {
        if (asset->nodes[r].parent >= 0) continue;
        int32_t sp = 0;
        stack[sp++] = (int32_t)r;
        while (sp > 0) {
            int32_t node = stack[--sp];
            if (count >= n)
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "the node hierarchy has a cycle");
            uint32_t j = count++;
            asset->nodes[node].joint = j;
            asset->joint_nodes[j] = (uint32_t)node;
            int32_t p = asset->nodes[node].parent;
            s->parents[j] = p < 0 ? -1 : (int32_t)asset->nodes[p].joint;
            s->names[j] = asset->nodes[node].name;
            s->rest[j] = rest ? rest[node] : marey_transform_identity();
            /* Push children in reverse so they are visited in file order. */
            int32_t k = 0;
            for (int32_t c = first[node]; c >= 0; c = next[c]) k++;
            if (sp + k > (int32_t)n)
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "the node hierarchy has a cycle");
            int32_t at = sp + k;
            for (int32_t c = first[node]; c >= 0; c = next[c]) stack[--at] = c;
            sp += k;
        }
    }
    if (count != n)
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                           "the node hierarchy has a cycle (%u of %u nodes reachable from a root)",
                           count, n);
    return MAREY_OK;
}
