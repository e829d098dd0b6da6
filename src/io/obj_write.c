/* Wavefront OBJ writer: see marey/obj.h. */
#include "marey/obj.h"
#include "services.h"

#include <string.h>

/* Text goes into a strbuf (sticky failure: checked once at the end). */
typedef mareyi_strbuf obj_buf;

static void put(obj_buf *b, const char *s, size_t n) { mareyi_strbuf_append(b, s, n); }

#define putf mareyi_strbuf_printf

/* A name fit for an `o` / `g` line: no line breaks, no leading/trailing blanks. */
static void put_name(obj_buf *b, const char *s, const char *fallback, uint32_t n)
{
    if (!s || !*s) {
        putf(b, "%s%u", fallback, (unsigned)n);
        return;
    }
    for (; *s; s++) {
        char c = *s == '\n' || *s == '\r' || *s == '#' || *s == '\\' ? '_' : *s;
        put(b, &c, 1);
    }
}

/* Triangles of a primitive as vertex indices; returns how many, or SIZE_MAX when
 * `mode` has none (points) . */
static size_t tri_count(const marey_primitive *p)
{
    size_t n = p->indices ? p->index_count : p->vertex_count;
    switch (p->mode) {
    case MAREY_PRIMITIVE_TRIANGLES: return n / 3;
    case MAREY_PRIMITIVE_TRIANGLE_STRIP:
    case MAREY_PRIMITIVE_TRIANGLE_FAN: return n >= 3 ? n - 2 : 0;
    default: return 0;
    }
}

static void tri_at(const marey_primitive *p, size_t t, uint32_t out[3])
{
    size_t k[3];
    switch (p->mode) {
    case MAREY_PRIMITIVE_TRIANGLE_STRIP:
        /* Every other strip triangle is flipped to keep the winding (glTF spec 3.7.2.1). */
        if (t % 2 == 0) k[0] = t, k[1] = t + 1, k[2] = t + 2;
        else k[0] = t + 1, k[1] = t, k[2] = t + 2;
        break;
    case MAREY_PRIMITIVE_TRIANGLE_FAN: k[0] = 0, k[1] = t + 1, k[2] = t + 2; break;
    default: k[0] = 3 * t, k[1] = 3 * t + 1, k[2] = 3 * t + 2; break;
    }
    for (int i = 0; i < 3; i++) out[i] = p->indices ? p->indices[k[i]] : (uint32_t)k[i];
}

marey_result marey_obj_write_memory(const marey_asset *asset, const marey_obj_write_options *options,
                                    marey_buffer *out, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (out) memset(out, 0, sizeof *out);
    if (!asset || !out)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "marey_obj_write_memory: NULL asset or out");
    marey_obj_write_options opt = {0};
    if (options) opt = *options;
    if (opt.warning_count) *opt.warning_count = 0;
    mareyi_warn_sink warn = {opt.warning, opt.warning_user, 0};
    int prec = opt.precision > 0 ? opt.precision : 9;
    if (prec > 17) prec = 17;
    const uint32_t *pidx = opt.position_index;
    uint32_t pcount = opt.position_count;
    uint32_t prims = 0, point_prims = 0, morphed = 0;
    for (uint32_t m = 0; m < asset->mesh_count; m++) {
        const marey_mesh *me = &asset->meshes[m];
        for (uint32_t k = 0; k < me->primitive_count; k++) {
            const marey_primitive *p = &me->primitives[k];
            prims++;
            if (p->mode == MAREY_PRIMITIVE_POINTS) point_prims++;
            if (p->target_count) morphed++;
            if (p->mode != MAREY_PRIMITIVE_TRIANGLES && p->mode != MAREY_PRIMITIVE_TRIANGLE_STRIP &&
                p->mode != MAREY_PRIMITIVE_TRIANGLE_FAN && p->mode != MAREY_PRIMITIVE_POINTS)
                return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                                   "meshes[%u].primitives[%u]: lines cannot be written to OBJ", m, k);
            if (p->vertex_count && !p->positions)
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                   "meshes[%u].primitives[%u]: no positions", m, k);
            if (p->indices)
                for (uint32_t i = 0; i < p->index_count; i++)
                    if (p->indices[i] >= p->vertex_count)
                        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                           "meshes[%u].primitives[%u].indices: index %u >= vertex "
                                           "count %u",
                                           m, k, p->indices[i], p->vertex_count);
            if (pidx)
                for (uint32_t i = 0; i < p->vertex_count; i++)
                    if (pidx[i] >= pcount)
                        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                                           "position_index[%u] = %u >= position_count %u", i,
                                           pidx[i], pcount);
        }
    }
    if (pidx && prims != 1)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "position_index needs an asset with exactly one primitive (it has %u)",
                           prims);

    /* What OBJ cannot hold, said once each. */
    if (point_prims)
        mareyi_warn(&warn, MAREY_WARNING_UNSUPPORTED, NULL, 0,
                    "%u point primitives are written as vertices without faces", point_prims);
    if (morphed)
        mareyi_warn(&warn, MAREY_WARNING_UNSUPPORTED, NULL, 0,
                    "the morph targets of %u primitives are not written", morphed);
    if (asset->skin_count || asset->clip_count)
        mareyi_warn(&warn, MAREY_WARNING_UNSUPPORTED, NULL, 0,
                    "%u skins and %u clips are not written (OBJ holds static meshes)",
                    asset->skin_count, asset->clip_count);

    const marey_allocator *al = &opt.allocator;
    obj_buf b;
    mareyi_strbuf_init(&b, al);
    putf(&b, "# written by marey %s\n", marey_version_string());
    uint64_t base_v = 1, base_t = 1, base_n = 1;
    for (uint32_t m = 0; m < asset->mesh_count; m++) {
        const marey_mesh *me = &asset->meshes[m];
        put(&b, "o ", 2);
        put_name(&b, me->name, "mesh", m);
        put(&b, "\n", 1);
        for (uint32_t k = 0; k < me->primitive_count && !b.failed; k++) {
            const marey_primitive *p = &me->primitives[k];
            uint32_t nv = p->vertex_count;
            if (me->primitive_count > 1) {
                put(&b, "g ", 2);
                put_name(&b, me->name, "mesh", m);
                putf(&b, "_%u\n", (unsigned)k);
            }
            uint32_t vlines = pidx ? pcount : nv;
            /* With a position_index: line v holds the first vertex that maps to it. */
            uint32_t *first = NULL;
            if (pidx) {
                first = (uint32_t *)marey_alloc(al, ((size_t)pcount + 1) * sizeof *first);
                if (!first) {
                    b.failed = true;
                    break;
                }
                for (uint32_t v = 0; v < pcount; v++) first[v] = UINT32_MAX;
                for (uint32_t i = nv; i-- > 0;) first[pidx[i]] = i;
            }
            for (uint32_t v = 0; v < vlines && !b.failed; v++) {
                uint32_t i = first ? first[v] : v;
                if (i == UINT32_MAX) {
                    put(&b, "v 0 0 0\n", 8);
                    continue;
                }
                const float *x = p->positions + 3 * (size_t)i;
                putf(&b, "v %.*g %.*g %.*g\n", prec, x[0], prec, x[1], prec, x[2]);
            }
            marey_free(al, first, first ? ((size_t)pcount + 1) * sizeof *first : 0);
            if (p->texcoords)
                for (uint32_t v = 0; v < nv && !b.failed; v++)
                    putf(&b, "vt %.*g %.*g\n", prec, p->texcoords[2 * (size_t)v], prec,
                         p->texcoords[2 * (size_t)v + 1]);
            if (p->normals)
                for (uint32_t v = 0; v < nv && !b.failed; v++)
                    putf(&b, "vn %.*g %.*g %.*g\n", prec, p->normals[3 * (size_t)v], prec,
                         p->normals[3 * (size_t)v + 1], prec, p->normals[3 * (size_t)v + 2]);
            size_t tris = tri_count(p);
            for (size_t t = 0; t < tris && !b.failed; t++) {
                uint32_t c[3];
                tri_at(p, t, c);
                put(&b, "f", 1);
                for (int i = 0; i < 3; i++) {
                    unsigned long long pv = base_v + (pidx ? pidx[c[i]] : c[i]);
                    unsigned long long pt = base_t + c[i], pn = base_n + c[i];
                    if (p->texcoords && p->normals) putf(&b, " %llu/%llu/%llu", pv, pt, pn);
                    else if (p->texcoords) putf(&b, " %llu/%llu", pv, pt);
                    else if (p->normals) putf(&b, " %llu//%llu", pv, pn);
                    else putf(&b, " %llu", pv);
                }
                put(&b, "\n", 1);
            }
            base_v += vlines;
            if (p->texcoords) base_t += nv;
            if (p->normals) base_n += nv;
        }
    }
    if (!mareyi_strbuf_take(&b, out))
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory writing OBJ text");
    if (opt.warning_count) *opt.warning_count = warn.count;
    return MAREY_OK;
}

marey_result marey_obj_write_file(const marey_asset *asset, const char *path,
                                  const marey_obj_write_options *options, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (!path)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "marey_obj_write_file: NULL path");
    marey_buffer text;
    marey_result r = marey_obj_write_memory(asset, options, &text, error);
    if (r) {
        mareyi_error_where(error, path, NULL, 0, 0);
        return r;
    }
    r = mareyi_file_write_atomic(path, options ? &options->allocator : NULL, text.data, text.size,
                                 error);
    marey_buffer_free(&text);
    return r;
}
