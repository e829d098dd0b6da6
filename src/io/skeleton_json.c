/* The skeleton JSON format of `marey rig` (see marey/weights.h). */

#include "marey/formats.h"
#include "marey/weights.h"

#include "services.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static marey_result fail_at(marey_error *error, marey_result r, const char *file,
                            const char *path, const char *fmt, const char *arg)
{
    mareyi_json_ctx c = {file, error};
    return mareyi_json_fail(&c, r, path, fmt, arg ? arg : "");
}

marey_result marey_skeleton_json_load_memory(const char *text, size_t size, const char *name,
                                             const marey_load_options *options,
                                             marey_asset **out_asset, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (!out_asset) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out_asset is NULL");
    *out_asset = NULL;
    const char *file = name ? name : "<memory>";
    if (!text) return fail_at(error, MAREY_ERROR_INVALID_ARGUMENT, file, NULL, "no text%s", NULL);
    /* Skeleton files are small; 64 MiB bounds what a wrong path can make us parse. */
    mareyi_json_options jo = {.file = file, .max_size = (size_t)64 << 20};
    if (options && options->memory_limit) jo.memory_limit = options->memory_limit;
    if (options) jo.allocator = &options->allocator;
    mareyi_json *root = NULL;
    marey_result pr = mareyi_json_parse(text, size, &jo, &root, error);
    if (pr) return pr;
    mareyi_json_ctx jc = {file, error};
    marey_result r = MAREY_OK;
    marey_asset *a = NULL;
    const mareyi_json *joints = mareyi_json_get(root, "joints");
    if (!mareyi_json_is_object(root) || !mareyi_json_is_array(joints)) {
        r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, "joints",
                    "expected an object with a \"joints\" array%s", NULL);
        goto done;
    }
    int n = mareyi_json_size(joints);
    if (n <= 0) {
        r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, "joints", "no joints%s", NULL);
        goto done;
    }
    if (n > 65535) {
        r = fail_at(error, MAREY_ERROR_LIMIT, file, "joints", "more than 65535 joints%s", NULL);
        goto done;
    }
    a = marey_asset_create(options);
    if (!a) {
        r = fail_at(error, MAREY_ERROR_OUT_OF_MEMORY, file, NULL, "out of memory%s", NULL);
        goto done;
    }
    a->format = MAREY_FORMAT_UNKNOWN;
    a->nodes = marey_arena_array(&a->arena, (size_t)n, sizeof *a->nodes);
    marey_transform *rest = marey_arena_array(&a->arena, (size_t)n, sizeof *rest);
    if (!a->nodes || !rest) {
        r = fail_at(error, MAREY_ERROR_OUT_OF_MEMORY, file, NULL, "out of memory%s", NULL);
        goto done;
    }
    a->node_count = (uint32_t)n;
    for (int i = 0; i < n; i++) {
        char path[MAREY_ERROR_PATH_MAX], sub[MAREY_ERROR_PATH_MAX];
        mareyi_json_path_index(path, sizeof path, "joints", (size_t)i);
        const mareyi_json *j = mareyi_json_at(joints, i);
        if (!mareyi_json_is_object(j)) {
            r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, path, "expected an object%s", NULL);
            goto done;
        }
        marey_node *nd = &a->nodes[i];
        nd->mesh = nd->skin = -1;
        nd->in_scene = true;
        const mareyi_json *nm = mareyi_json_get(j, "name");
        mareyi_json_path_key(sub, sizeof sub, path, "name");
        if (!mareyi_json_is_string(nm) || !nm->string[0]) {
            r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, sub, "expected a non-empty string%s", NULL);
            goto done;
        }
        for (int k = 0; k < i; k++)
            if (strcmp(a->nodes[k].name, nm->string) == 0) {
                r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, sub, "a second joint named \"%s\"",
                            nm->string);
                goto done;
            }
        nd->name = marey_arena_strdup(&a->arena, nm->string);
        if (!nd->name) {
            r = fail_at(error, MAREY_ERROR_OUT_OF_MEMORY, file, NULL, "out of memory%s", NULL);
            goto done;
        }
        const mareyi_json *par = mareyi_json_get(j, "parent");
        mareyi_json_path_key(sub, sizeof sub, path, "parent");
        nd->parent = -1;
        if (mareyi_json_is_string(par)) {
            for (int k = 0; k < i; k++)
                if (strcmp(a->nodes[k].name, par->string) == 0) nd->parent = k;
            if (nd->parent < 0) {
                r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, sub,
                            "no joint named \"%s\" before this one", par->string);
                goto done;
            }
        } else if (mareyi_json_is_number(par)) {
            double pv = par->number;
            if (!(pv >= 0 && pv < i && pv == floor(pv))) {
                r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, sub,
                            "a parent index must be an earlier joint's index%s", NULL);
                goto done;
            }
            nd->parent = (int32_t)pv;
        } else if (par && !mareyi_json_is_null(par)) {
            r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, sub,
                        "expected null, a joint name or an index%s", NULL);
            goto done;
        }
        marey_transform t = marey_transform_identity();
        float tr[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, sc[3] = {1, 1, 1};
        if ((r = mareyi_json_floats(&jc, j, "translation", path, false, tr, 3)) != MAREY_OK ||
            (r = mareyi_json_floats(&jc, j, "rotation", path, false, q, 4)) != MAREY_OK ||
            (r = mareyi_json_floats(&jc, j, "scale", path, false, sc, 3)) != MAREY_OK)
            goto done;
        float ql = sqrtf(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (!(fabsf(ql - 1) <= 1e-3f)) {
            mareyi_json_path_key(sub, sizeof sub, path, "rotation");
            r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, sub,
                        "not a unit quaternion [x, y, z, w]%s", NULL);
            goto done;
        }
        t.translation = marey_vec3_make(tr[0], tr[1], tr[2]);
        t.rotation = (marey_quat){q[0] / ql, q[1] / ql, q[2] / ql, q[3] / ql};
        t.scale = marey_vec3_make(sc[0], sc[1], sc[2]);
        rest[i] = t;
    }
    r = marey_asset_build_skeleton(a, rest, error);
    if (r != MAREY_OK) mareyi_error_where(error, file, NULL, 0, 0);
done:
    mareyi_json_free(root);
    if (r != MAREY_OK) {
        marey_asset_free(a);
        return r;
    }
    *out_asset = a;
    return MAREY_OK;
}

marey_result marey_skeleton_json_load_file(const char *path, const marey_load_options *options,
                                           marey_asset **out_asset, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (!out_asset) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out_asset is NULL");
    *out_asset = NULL;
    if (!path) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "path is NULL");
    /* Skeleton files are small; 64 MiB bounds what a wrong path can make us read. */
    marey_buffer buf;
    marey_result r = mareyi_file_read(path, options ? &options->allocator : NULL, (size_t)64 << 20,
                                      &buf, error);
    if (r) return r;
    r = marey_skeleton_json_load_memory((const char *)buf.data, buf.size, path, options, out_asset,
                                        error);
    marey_buffer_free(&buf);
    return r;
}
