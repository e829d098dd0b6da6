/* The skeleton JSON format of `marey rig` (see marey/weights.h). */
#include "internal.h"

#include "marey/weights.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static marey_result fail_at(marey_error *error, marey_result r, const char *file,
                            const char *path, const char *fmt, const char *arg)
{
    mareyi_fail(error, r, fmt, arg ? arg : "");
    mareyi_error_where(error, file, path, 0, 0);
    return r;
}

/* Reads `n` numbers of the array member `key` of `obj` into out; absent: out unchanged. */
static marey_result read_floats(const cJSON *obj, const char *key, float *out, int n,
                                const char *file, const char *path, marey_error *error)
{
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!a || cJSON_IsNull(a)) return MAREY_OK;
    char p[64];
    snprintf(p, sizeof p, "%s.%.16s", path, key);
    if (!cJSON_IsArray(a) || cJSON_GetArraySize(a) != n) {
        char msg[64];
        snprintf(msg, sizeof msg, "%d", n);
        return fail_at(error, MAREY_ERROR_INVALID_DATA, file, p, "expected an array of %s numbers", msg);
    }
    for (int i = 0; i < n; i++) {
        const cJSON *x = cJSON_GetArrayItem(a, i);
        if (!cJSON_IsNumber(x) || !isfinite(x->valuedouble) || fabs(x->valuedouble) > 3.0e38)
            return fail_at(error, MAREY_ERROR_INVALID_DATA, file, p,
                           "expected finite numbers (float range)%s", NULL);
        out[i] = (float)x->valuedouble;
    }
    return MAREY_OK;
}

marey_result marey_skeleton_json_load_memory(const char *text, size_t size, const char *name,
                                             const marey_load_options *options,
                                             marey_asset **out_asset, marey_error *error)
{
    if (!out_asset) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out_asset is NULL");
    *out_asset = NULL;
    const char *file = name ? name : "<memory>";
    if (!text) return fail_at(error, MAREY_ERROR_INVALID_ARGUMENT, file, NULL, "no text%s", NULL);
    cJSON *root = cJSON_ParseWithLength(text, size);
    if (!root) {
        const char *at = cJSON_GetErrorPtr();
        mareyi_fail(error, MAREY_ERROR_PARSE, "not valid JSON");
        mareyi_error_where(error, file, NULL, 0, 0);
        if (error && at && at >= text && at <= text + size) {
            uint32_t line = 1, col = 1;
            for (const char *c = text; c < at; c++) {
                if (*c == '\n') line++, col = 1;
                else col++;
            }
            error->line = line;
            error->column = col;
            error->byte_offset = (uint64_t)(at - text);
        }
        return MAREY_ERROR_PARSE;
    }
    marey_result r = MAREY_OK;
    marey_asset *a = NULL;
    const cJSON *joints = cJSON_GetObjectItemCaseSensitive(root, "joints");
    if (!cJSON_IsObject(root) || !cJSON_IsArray(joints)) {
        r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, "joints",
                    "expected an object with a \"joints\" array%s", NULL);
        goto done;
    }
    int n = cJSON_GetArraySize(joints);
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
        r = mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        goto done;
    }
    a->format = MAREY_FORMAT_UNKNOWN;
    a->nodes = marey_arena_array(&a->arena, (size_t)n, sizeof *a->nodes);
    marey_transform *rest = marey_arena_array(&a->arena, (size_t)n, sizeof *rest);
    if (!a->nodes || !rest) {
        r = mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        goto done;
    }
    a->node_count = (uint32_t)n;
    for (int i = 0; i < n; i++) {
        char path[32]; /* "joints[65534]" */
        snprintf(path, sizeof path, "joints[%d]", i);
        const cJSON *j = cJSON_GetArrayItem(joints, i);
        if (!cJSON_IsObject(j)) {
            r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, path, "expected an object%s", NULL);
            goto done;
        }
        marey_node *nd = &a->nodes[i];
        nd->mesh = nd->skin = -1;
        nd->in_scene = true;
        const cJSON *nm = cJSON_GetObjectItemCaseSensitive(j, "name");
        char sub[64];
        snprintf(sub, sizeof sub, "%s.name", path);
        if (!cJSON_IsString(nm) || !nm->valuestring[0]) {
            r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, sub, "expected a non-empty string%s", NULL);
            goto done;
        }
        for (int k = 0; k < i; k++)
            if (strcmp(a->nodes[k].name, nm->valuestring) == 0) {
                r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, sub, "a second joint named \"%s\"",
                            nm->valuestring);
                goto done;
            }
        nd->name = marey_arena_strdup(&a->arena, nm->valuestring);
        if (!nd->name) {
            r = mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
            goto done;
        }
        const cJSON *par = cJSON_GetObjectItemCaseSensitive(j, "parent");
        snprintf(sub, sizeof sub, "%s.parent", path);
        nd->parent = -1;
        if (cJSON_IsString(par)) {
            for (int k = 0; k < i; k++)
                if (strcmp(a->nodes[k].name, par->valuestring) == 0) nd->parent = k;
            if (nd->parent < 0) {
                r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, sub,
                            "no joint named \"%s\" before this one", par->valuestring);
                goto done;
            }
        } else if (cJSON_IsNumber(par)) {
            double pv = par->valuedouble;
            if (!(pv >= 0 && pv < i && pv == floor(pv))) {
                r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, sub,
                            "a parent index must be an earlier joint's index%s", NULL);
                goto done;
            }
            nd->parent = (int32_t)pv;
        } else if (par && !cJSON_IsNull(par)) {
            r = fail_at(error, MAREY_ERROR_INVALID_DATA, file, sub,
                        "expected null, a joint name or an index%s", NULL);
            goto done;
        }
        marey_transform t = marey_transform_identity();
        float tr[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, sc[3] = {1, 1, 1};
        if ((r = read_floats(j, "translation", tr, 3, file, path, error)) != MAREY_OK ||
            (r = read_floats(j, "rotation", q, 4, file, path, error)) != MAREY_OK ||
            (r = read_floats(j, "scale", sc, 3, file, path, error)) != MAREY_OK)
            goto done;
        float ql = sqrtf(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
        if (!(fabsf(ql - 1) <= 1e-3f)) {
            snprintf(sub, sizeof sub, "%s.rotation", path);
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
    cJSON_Delete(root);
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
    if (!out_asset) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out_asset is NULL");
    *out_asset = NULL;
    if (!path) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "path is NULL");
    FILE *f = fopen(path, "rb");
    if (!f) {
        mareyi_fail(error, MAREY_ERROR_IO, "cannot open: %s", strerror(errno));
        mareyi_error_where(error, path, NULL, 0, 0);
        return MAREY_ERROR_IO;
    }
    /* Skeleton files are small; 64 MiB bounds what a wrong path can make us read. */
    const size_t limit = (size_t)64 << 20;
    size_t cap = 4096, len = 0;
    char *buf = malloc(cap);
    while (buf) {
        if (len == cap) {
            if (cap >= limit) break;
            char *nb = realloc(buf, cap * 2);
            if (!nb) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = nb;
            cap *= 2;
        }
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) break;
    }
    bool read_error = ferror(f) != 0;
    fclose(f);
    if (!buf) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory reading %s", path);
    if (read_error || len >= limit) {
        free(buf);
        mareyi_fail(error, read_error ? MAREY_ERROR_IO : MAREY_ERROR_LIMIT,
                    read_error ? "read error" : "larger than 64 MiB");
        mareyi_error_where(error, path, NULL, 0, 0);
        return read_error ? MAREY_ERROR_IO : MAREY_ERROR_LIMIT;
    }
    marey_result r = marey_skeleton_json_load_memory(buf, len, path, options, out_asset, error);
    free(buf);
    return r;
}
