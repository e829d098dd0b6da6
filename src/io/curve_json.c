/* The JSON curve file format (docs/curves.md): parsing into a marey_curve_set.
 *
 * Every error names the JSON path of the offending member, e.g.
 * "curves[1].keys[3].time: times must increase (1.5 after 2)".
 */
#include "marey/formats.h"
#include "marey/curve.h"

#include "services.h"

#include <stdio.h>
#include <string.h>

typedef struct loader {
    marey_arena *arena;
    mareyi_json_ctx json; /* file name and error record for the getters */
} loader;

static marey_result fail_at(loader *ld, marey_result r, const char *path, const char *fmt, ...)
    MAREYI_PRINTF(4, 5);

static marey_result fail_at(loader *ld, marey_result r, const char *path, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    mareyi_json_vfail(&ld->json, r, path, fmt, ap);
    va_end(ap);
    return r;
}

/* A finite number that fits a float. */
static marey_result get_float(loader *ld, const mareyi_json *item, const char *path, float *out)
{
    return mareyi_json_float(&ld->json, item, NULL, path, true, out);
}

/* A number (dim 1) or an array of dim numbers. */
static marey_result get_vector(loader *ld, const mareyi_json *item, const char *path, uint32_t dim,
                               float *out)
{
    if (mareyi_json_is_number(item)) {
        if (dim != 1)
            return fail_at(ld, MAREY_ERROR_INVALID_DATA, path,
                           "expected an array of %u numbers like the first key's value", dim);
        return get_float(ld, item, path, out);
    }
    if (!mareyi_json_is_array(item))
        return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "expected a number or an array of numbers");
    int n = mareyi_json_size(item);
    if ((uint32_t)n != dim)
        return fail_at(ld, MAREY_ERROR_INVALID_DATA, path,
                       "expected %u components like the first key's value, got %d", dim, n);
    char sub[MAREY_ERROR_PATH_MAX];
    int i = 0;
    const mareyi_json *e;
    MAREYI_JSON_FOR_EACH(e, item)
    {
        mareyi_json_path_index(sub, sizeof sub, path, (size_t)i);
        marey_result r = get_float(ld, e, sub, &out[i]);
        if (r) return r;
        i++;
    }
    return MAREY_OK;
}

/* Index of `s` in names[count], or -1. */
static int lookup(const char *s, const char *const *names, int count)
{
    for (int i = 0; i < count; i++)
        if (names[i] && !strcmp(s, names[i])) return i;
    return -1;
}

static marey_result get_enum(loader *ld, const mareyi_json *obj, const char *member, const char *base,
                             const char *const *names, int count, const char *what, int *out)
{
    const mareyi_json *item = mareyi_json_get(obj, member);
    if (!item) return MAREY_OK; /* keep the default */
    char path[MAREY_ERROR_PATH_MAX];
    mareyi_json_path_key(path, sizeof path, base, member);
    if (!mareyi_json_is_string(item))
        return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "expected a string naming the %s", what);
    int v = lookup(item->string, names, count);
    if (v < 0) {
        char list[256] = "";
        size_t len = 0;
        for (int i = 0; i < count; i++)
            if (names[i]) {
                int w = snprintf(list + len, sizeof list - len, "%s%s", len ? ", " : "", names[i]);
                if (w > 0 && (size_t)w < sizeof list - len) len += (size_t)w;
            }
        return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "unknown %s '%s' (%s)", what,
                       item->string, list);
    }
    *out = v;
    return MAREY_OK;
}

static const char *const interp_names[MAREY_INTERP_COUNT] = {"step", "linear", "hermite",
                                                              "bezier", "squad"};
static const char *const extrap_names[MAREY_EXTRAP_COUNT] = {"constant", "linear", "cycle",
                                                              "cycle-offset", "pingpong"};
static const char *const tangent_names[MAREY_TANGENT_MODE_COUNT] = {
    "catmull-rom", "cardinal", "tcb", "monotone", "flat"};
static const char *const ease_names[MAREY_EASE_COUNT] = {"linear", "in", "out", "in-out"};
static const char *const type_names[2] = {"scalar", "quat"};

/* One handle: [t, v] for a scalar curve, [[t, v], ...] (dim pairs) otherwise. */
static marey_result get_handle(loader *ld, const mareyi_json *item, const char *path, uint32_t dim,
                               float *handles_key, int slot)
{
    if (!mareyi_json_is_array(item))
        return fail_at(ld, MAREY_ERROR_INVALID_DATA, path,
                       dim == 1 ? "expected [time, value]" : "expected %u [time, value] pairs", dim);
    char sub[MAREY_ERROR_PATH_MAX];
    if (dim == 1) {
        float tv[2];
        if (mareyi_json_size(item) != 2)
            return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "expected [time, value]");
        marey_result r = get_vector(ld, item, path, 2, tv);
        if (r) return r;
        handles_key[slot * 2 + 0] = tv[0];
        handles_key[slot * 2 + 1] = tv[1];
        return MAREY_OK;
    }
    if ((uint32_t)mareyi_json_size(item) != dim)
        return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "expected %u [time, value] pairs", dim);
    for (uint32_t i = 0; i < dim; i++) {
        mareyi_json_path_index(sub, sizeof sub, path, i);
        float tv[2];
        marey_result r = get_vector(ld, mareyi_json_at(item, (int)i), sub, 2, tv);
        if (r) return r;
        handles_key[(size_t)i * 4 + slot * 2 + 0] = tv[0];
        handles_key[(size_t)i * 4 + slot * 2 + 1] = tv[1];
    }
    return MAREY_OK;
}

static marey_result load_curve(loader *ld, const mareyi_json *cj, uint32_t index, marey_named_curve *out)
{
    char base[MAREY_ERROR_PATH_MAX], path[MAREY_ERROR_PATH_MAX];
    marey_result r;
    mareyi_json_path_index(base, sizeof base, "curves", index);
    if (!mareyi_json_is_object(cj)) return fail_at(ld, MAREY_ERROR_INVALID_DATA, base, "expected an object");

    const mareyi_json *name = mareyi_json_get(cj, "name");
    char defname[32];
    snprintf(defname, sizeof defname, "curve%u", index);
    if (name && !mareyi_json_is_string(name)) {
        mareyi_json_path_key(path, sizeof path, base, "name");
        return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "expected a string");
    }
    out->name = marey_arena_strdup(ld->arena, name ? name->string : defname);
    if (!out->name) return fail_at(ld, MAREY_ERROR_OUT_OF_MEMORY, base, "out of memory");

    int type = MAREY_CURVE_SCALAR;
    if ((r = get_enum(ld, cj, "type", base, type_names, 2, "curve type", &type))) return r;

    const mareyi_json *keys = mareyi_json_get(cj, "keys");
    mareyi_json_path_key(path, sizeof path, base, "keys");
    if (!mareyi_json_is_array(keys)) return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "expected an array of keys");
    int nkeys = mareyi_json_size(keys);
    if (nkeys < 1) return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "a curve needs at least one key");
    uint32_t n = (uint32_t)nkeys;

    /* The first key's value sets the dimension. */
    const mareyi_json *k0 = mareyi_json_at(keys, 0);
    const mareyi_json *v0 = mareyi_json_is_object(k0) ? mareyi_json_get(k0, "value") : NULL;
    uint32_t dim = 1;
    if (mareyi_json_is_array(v0)) {
        int d = mareyi_json_size(v0);
        if (d < 1) {
            mareyi_json_path_key(path, sizeof path, base, "keys[0].value");
            return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "a value needs at least one component");
        }
        dim = (uint32_t)d;
    }
    if (type == MAREY_CURVE_QUAT && dim != 4) {
        mareyi_json_path_key(path, sizeof path, base, "keys[0].value");
        return fail_at(ld, MAREY_ERROR_INVALID_DATA, path,
                       "a quaternion key has 4 components [x, y, z, w], not %u", dim);
    }

    int interp = type == MAREY_CURVE_QUAT ? MAREY_INTERP_LINEAR : MAREY_INTERP_HERMITE;
    int tmode = MAREY_TANGENT_CATMULL_ROM, ease = -1;
    int pre = MAREY_EXTRAP_CONSTANT, post = MAREY_EXTRAP_CONSTANT, both = -1;
    if ((r = get_enum(ld, cj, "interpolation", base, interp_names, MAREY_INTERP_COUNT,
                      "interpolation", &interp)))
        return r;
    if ((r = get_enum(ld, cj, "tangents", base, tangent_names, MAREY_TANGENT_MODE_COUNT,
                      "tangent mode", &tmode)))
        return r;
    if ((r = get_enum(ld, cj, "ease", base, ease_names, MAREY_EASE_COUNT, "ease", &ease))) return r;
    if ((r = get_enum(ld, cj, "extrapolation", base, extrap_names, MAREY_EXTRAP_COUNT,
                      "extrapolation", &both)))
        return r;
    if (both >= 0) pre = post = both;
    if ((r = get_enum(ld, cj, "pre", base, extrap_names, MAREY_EXTRAP_COUNT, "extrapolation", &pre)))
        return r;
    if ((r = get_enum(ld, cj, "post", base, extrap_names, MAREY_EXTRAP_COUNT, "extrapolation", &post)))
        return r;

    marey_tangent_options topt = {0};
    topt.mode = (marey_tangent_mode)tmode;
    static const char *const tcb_members[3] = {"tension", "continuity", "bias"};
    float *tcb_defaults[3] = {&topt.tension, &topt.continuity, &topt.bias};
    for (int j = 0; j < 3; j++) {
        const mareyi_json *it = mareyi_json_get(cj, tcb_members[j]);
        if (!it) continue;
        mareyi_json_path_key(path, sizeof path, base, tcb_members[j]);
        if ((r = get_float(ld, it, path, tcb_defaults[j]))) return r;
    }

    size_t nv = (size_t)n * dim;
    float *times = marey_arena_array(ld->arena, n, sizeof(float));
    float *values = marey_arena_array(ld->arena, nv, sizeof(float));
    float *tin = marey_arena_array(ld->arena, nv, sizeof(float));
    float *tout = marey_arena_array(ld->arena, nv, sizeof(float));
    float *tcb = marey_arena_array(ld->arena, (size_t)n * 3, sizeof(float));
    uint8_t *kinterp = marey_arena_array(ld->arena, n, 1);
    if (!times || !values || !tin || !tout || !tcb || !kinterp)
        return fail_at(ld, MAREY_ERROR_OUT_OF_MEMORY, base, "out of memory");

    /* Pass 1: times, values, interpolations, per-key TCB. */
    bool any_bezier = false;
    for (uint32_t k = 0; k < n; k++) {
        const mareyi_json *key = mareyi_json_at(keys, (int)k);
        char kp[MAREY_ERROR_PATH_MAX];
        mareyi_json_path_index(mareyi_json_path_key(kp, sizeof kp, base, "keys"), sizeof kp, kp, k);
        if (!mareyi_json_is_object(key)) return fail_at(ld, MAREY_ERROR_INVALID_DATA, kp, "expected an object");
        const mareyi_json *t = mareyi_json_get(key, "time");
        mareyi_json_path_key(path, sizeof path, kp, "time");
        if (!t) return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "missing");
        if ((r = get_float(ld, t, path, &times[k]))) return r;
        if (k > 0 && !(times[k] > times[k - 1]))
            return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "times must increase (%g after %g)",
                           (double)times[k], (double)times[k - 1]);
        const mareyi_json *v = mareyi_json_get(key, "value");
        mareyi_json_path_key(path, sizeof path, kp, "value");
        if (!v) return fail_at(ld, MAREY_ERROR_INVALID_DATA, path, "missing");
        if ((r = get_vector(ld, v, path, dim, values + (size_t)k * dim))) return r;
        int ki = interp;
        if ((r = get_enum(ld, key, "interpolation", kp, interp_names, MAREY_INTERP_COUNT,
                          "interpolation", &ki)))
            return r;
        mareyi_json_path_key(path, sizeof path, kp, "interpolation");
        if (ki == MAREY_INTERP_BEZIER && type == MAREY_CURVE_QUAT)
            return fail_at(ld, MAREY_ERROR_INVALID_DATA, path,
                           "bezier is for scalar curves; quaternion curves use step, linear, "
                           "hermite or squad");
        if (ki == MAREY_INTERP_SQUAD && type != MAREY_CURVE_QUAT)
            return fail_at(ld, MAREY_ERROR_INVALID_DATA, path,
                           "squad is for quaternion curves (\"type\": \"quat\")");
        kinterp[k] = (uint8_t)ki;
        if (ki == MAREY_INTERP_BEZIER && k + 1 < n) any_bezier = true;
        float kt[3] = {topt.tension, topt.continuity, topt.bias};
        for (int j = 0; j < 3; j++) {
            const mareyi_json *it = mareyi_json_get(key, tcb_members[j]);
            if (!it) continue;
            mareyi_json_path_key(path, sizeof path, kp, tcb_members[j]);
            if ((r = get_float(ld, it, path, &kt[j]))) return r;
        }
        memcpy(tcb + (size_t)k * 3, kt, sizeof kt);
    }
    topt.tcb = tcb;
    if ((r = marey_curve_auto_tangents(times, values, n, dim, &topt, tin, tout, NULL)))
        return fail_at(ld, r, base, "cannot compute the tangents");

    /* Pass 2: explicit tangents override the automatic ones key by key. */
    for (uint32_t k = 0; k < n; k++) {
        const mareyi_json *key = mareyi_json_at(keys, (int)k);
        char kp[MAREY_ERROR_PATH_MAX];
        mareyi_json_path_index(mareyi_json_path_key(kp, sizeof kp, base, "keys"), sizeof kp, kp, k);
        const mareyi_json *both_t = mareyi_json_get(key, "tangent");
        const mareyi_json *in = mareyi_json_get(key, "in");
        const mareyi_json *outt = mareyi_json_get(key, "out");
        if (both_t) {
            mareyi_json_path_key(path, sizeof path, kp, "tangent");
            if ((r = get_vector(ld, both_t, path, dim, tin + (size_t)k * dim))) return r;
            memcpy(tout + (size_t)k * dim, tin + (size_t)k * dim, dim * sizeof(float));
        }
        if (in) {
            mareyi_json_path_key(path, sizeof path, kp, "in");
            if ((r = get_vector(ld, in, path, dim, tin + (size_t)k * dim))) return r;
        }
        if (outt) {
            mareyi_json_path_key(path, sizeof path, kp, "out");
            if ((r = get_vector(ld, outt, path, dim, tout + (size_t)k * dim))) return r;
        }
    }

    float *handles = NULL;
    if (any_bezier) {
        handles = marey_arena_array(ld->arena, nv, 4 * sizeof(float));
        if (!handles) return fail_at(ld, MAREY_ERROR_OUT_OF_MEMORY, base, "out of memory");
        /* Default handles: the ease preset when one is named, otherwise the handles of
         * the Hermite curve with the tangents above (Blender's "auto" handles). */
        if (ease >= 0)
            marey_curve_handles_ease(times, values, n, dim, (marey_ease)ease, handles);
        else
            marey_curve_handles_from_tangents(times, values, n, dim, tin, tout, handles);
        for (uint32_t k = 0; k < n; k++) {
            const mareyi_json *key = mareyi_json_at(keys, (int)k);
            const mareyi_json *h = mareyi_json_get(key, "handles");
            if (!h) continue;
            char kp[MAREY_ERROR_PATH_MAX];
            mareyi_json_path_index(mareyi_json_path_key(kp, sizeof kp, base, "keys"), sizeof kp, kp, k);
            mareyi_json_path_key(kp, sizeof kp, kp, "handles");
            if (!mareyi_json_is_object(h))
                return fail_at(ld, MAREY_ERROR_INVALID_DATA, kp, "expected {\"in\": ..., \"out\": ...}");
            static const char *const slots[2] = {"in", "out"};
            for (int s = 0; s < 2; s++) {
                const mareyi_json *hs = mareyi_json_get(h, slots[s]);
                if (!hs) continue;
                mareyi_json_path_key(path, sizeof path, kp, slots[s]);
                if ((r = get_handle(ld, hs, path, dim, handles + (size_t)k * dim * 4, s))) return r;
            }
        }
    }

    marey_curve *c = &out->curve;
    memset(c, 0, sizeof *c);
    c->type = (marey_curve_type)type;
    c->dim = dim;
    c->key_count = n;
    c->times = times;
    c->values = values;
    c->in_tangents = tin;
    c->out_tangents = tout;
    c->handles = handles;
    c->key_interp = kinterp;
    c->interp = (marey_interp)interp;
    c->pre = (marey_extrap)pre;
    c->post = (marey_extrap)post;
    marey_error verr = {0};
    if ((r = marey_curve_validate(c, &verr)) != MAREY_OK)
        return fail_at(ld, r, base, "%s", verr.message);
    return MAREY_OK;
}

marey_result marey_curve_set_load_memory(const char *json, size_t size, const char *filename,
                                   const marey_allocator *allocator, marey_curve_set *out,
                                   marey_error *error)
{
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out is NULL");
    memset(out, 0, sizeof *out);
    if (!json) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "json is NULL");
    loader ld = {NULL, {filename, error}};
    mareyi_json_options jo = {.file = filename, .allocator = allocator};
    mareyi_json *root = NULL;
    marey_result r = mareyi_json_parse(json, size, &jo, &root, error);
    if (r) return r;
    marey_curve_set set;
    memset(&set, 0, sizeof set);
    marey_arena_init(&set.arena, allocator, 0);
    ld.arena = &set.arena;
    const mareyi_json *curves = mareyi_json_is_object(root) ? mareyi_json_get(root, "curves") : NULL;
    if (!mareyi_json_is_array(curves)) {
        r = fail_at(&ld, MAREY_ERROR_INVALID_DATA, "curves", "expected an array of curves");
        goto done;
    }
    int count = mareyi_json_size(curves);
    if (count < 1) {
        r = fail_at(&ld, MAREY_ERROR_INVALID_DATA, "curves", "the file has no curve");
        goto done;
    }
    set.curves = marey_arena_array(&set.arena, (size_t)count, sizeof *set.curves);
    if (!set.curves) {
        r = fail_at(&ld, MAREY_ERROR_OUT_OF_MEMORY, "curves", "out of memory");
        goto done;
    }
    set.count = (uint32_t)count;
    for (uint32_t i = 0; i < set.count; i++) {
        r = load_curve(&ld, mareyi_json_at(curves, (int)i), i, &set.curves[i]);
        if (r) goto done;
    }
done:
    mareyi_json_free(root);
    if (r != MAREY_OK) {
        marey_arena_reset(&set.arena);
        return r;
    }
    *out = set;
    return MAREY_OK;
}

marey_result marey_curve_set_load_file(const char *path, const marey_allocator *allocator,
                                  marey_curve_set *out, marey_error *error)
{
    if (out) memset(out, 0, sizeof *out);
    if (!path || !out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "NULL argument");
    marey_buffer data;
    marey_result r = mareyi_file_read(path, allocator, 0, &data, error);
    if (r) return r;
    r = marey_curve_set_load_memory((const char *)data.data, data.size, path, allocator, out, error);
    marey_buffer_free(&data);
    return r;
}

