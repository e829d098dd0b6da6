/* Wavefront OBJ writer: see marey/obj.h. Meshes are written where their nodes place them
 * (world matrices from the rest transforms; normals by the inverse transpose), each node
 * that holds a mesh as one `o` block. */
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

/* A mesh as one node places it. */
typedef struct obj_instance {
    uint32_t mesh;
    int32_t node;     /* -1: a mesh no node holds, written as stored */
    bool transformed; /* false: positions and normals as stored (identity) */
    marey_mat4 world;
    marey_mat3 normal; /* inverse transpose of world's 3×3 */
    bool flip;         /* world mirrors (det < 0): corners reversed to keep the winding */
} obj_instance;

static bool is_identity(const marey_mat4 *m)
{
    marey_mat4 id = marey_mat4_identity();
    return !memcmp(m->m, id.m, sizeof id.m);
}

/* World matrices of the nodes, parents first (the skeleton's order): node i's is its
 * parent's times its matrix (as the file gave it) or its rest TRS. Returns false when
 * the asset has no skeleton over its nodes (hand-built meshes): every world is then the
 * identity. */
static bool node_worlds(const marey_asset *a, marey_mat4 *world)
{
    for (uint32_t i = 0; i < a->node_count; i++) world[i] = marey_mat4_identity();
    if (a->skeleton.joint_count != a->node_count || !a->joint_nodes || !a->skeleton.rest)
        return false;
    for (uint32_t j = 0; j < a->skeleton.joint_count; j++) {
        uint32_t n = a->joint_nodes[j];
        if (n >= a->node_count) return false;
        const marey_node *nd = &a->nodes[n];
        marey_mat4 local = nd->has_matrix ? nd->matrix : marey_transform_to_mat4(a->skeleton.rest[j]);
        int32_t pa = nd->parent;
        world[n] = pa >= 0 && (uint32_t)pa < a->node_count ? marey_mat4_mul(world[pa], local) : local;
    }
    return true;
}

/* A Z-up asset (URDF) is written Y-up, as OBJ readers assume and as the glTF writer and
 * marey's view turn it: Rx(−90°) before every world matrix, (x, y, z) → (x, z, −y),
 * exactly (a swap and a negation, no rounding). */
static void upright(marey_mat4 *m)
{
    for (int c = 0; c < 4; c++) {
        float y = m->m[4 * c + 1], z = m->m[4 * c + 2];
        m->m[4 * c + 1] = z, m->m[4 * c + 2] = -y;
    }
}

static obj_instance make_instance(uint32_t mesh, int32_t node, const marey_mat4 *world)
{
    obj_instance in;
    memset(&in, 0, sizeof in);
    in.mesh = mesh;
    in.node = node;
    in.world = world ? *world : marey_mat4_identity();
    in.transformed = world && !is_identity(world);
    if (in.transformed) {
        marey_mat3 m3 = marey_mat4_to_mat3(in.world), inv;
        if (marey_mat3_inverse(m3, &inv)) in.normal = marey_mat3_transpose(inv);
        else in.normal = m3; /* singular: normals stay as directions, renormalised */
        in.flip = marey_mat4_determinant(in.world) < 0;
    }
    return in;
}

static void put_position(obj_buf *b, const obj_instance *in, const float *x, int prec)
{
    float v[3] = {x[0], x[1], x[2]};
    if (in->transformed) {
        marey_vec3 q = marey_mat4_transform_point(in->world, marey_vec3_make(x[0], x[1], x[2]));
        v[0] = q.x + 0.0f, v[1] = q.y + 0.0f, v[2] = q.z + 0.0f; /* + 0: no "-0" from a turn */
    }
    putf(b, "v %.*g %.*g %.*g\n", prec, v[0], prec, v[1], prec, v[2]);
}

static void put_normal(obj_buf *b, const obj_instance *in, const float *x, int prec)
{
    float v[3] = {x[0], x[1], x[2]};
    if (in->transformed) {
        marey_vec3 q = marey_mat3_mul_vec3(in->normal, marey_vec3_make(x[0], x[1], x[2]));
        float len = marey_vec3_length(q);
        if (len > 0) q = marey_vec3_scale(q, 1.0f / len);
        v[0] = q.x + 0.0f, v[1] = q.y + 0.0f, v[2] = q.z + 0.0f;
    }
    putf(b, "vn %.*g %.*g %.*g\n", prec, v[0], prec, v[1], prec, v[2]);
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
    uint32_t prims = 0, point_prims = 0, morphed = 0, no_positions = 0;
    size_t pidx_at = 0; /* position_index covers the primitives one after the other */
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
            /* A glTF primitive may lack POSITION; an OBJ vertex is a position. */
            if (p->vertex_count && !p->positions) {
                if (pidx)
                    return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                                       "meshes[%u].primitives[%u]: no positions for position_index",
                                       m, k);
                no_positions++;
                continue;
            }
            if (p->indices)
                for (uint32_t i = 0; i < p->index_count; i++)
                    if (p->indices[i] >= p->vertex_count)
                        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                           "meshes[%u].primitives[%u].indices: index %u >= vertex "
                                           "count %u",
                                           m, k, p->indices[i], p->vertex_count);
            if (pidx)
                for (uint32_t i = 0; i < p->vertex_count; i++, pidx_at++)
                    if (pidx[pidx_at] >= pcount)
                        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                                           "position_index[%zu] = %u >= position_count %u", pidx_at,
                                           pidx[pidx_at], pcount);
        }
    }
    if (pidx && asset->mesh_count != 1)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "position_index needs an asset with exactly one mesh (it has %u)",
                           asset->mesh_count);

    /* What OBJ cannot hold, said once each. */
    if (point_prims)
        mareyi_warn(&warn, MAREY_WARNING_UNSUPPORTED, NULL, 0,
                    "%u point primitives are written as vertices without faces", point_prims);
    if (no_positions)
        mareyi_warn(&warn, MAREY_WARNING_IGNORED, NULL, 0,
                    "%u primitives without positions are left out", no_positions);
    if (morphed)
        mareyi_warn(&warn, MAREY_WARNING_UNSUPPORTED, NULL, 0,
                    "the morph targets of %u primitives are not written", morphed);
    if (asset->skin_count || asset->clip_count)
        mareyi_warn(&warn, MAREY_WARNING_UNSUPPORTED, NULL, 0,
                    "%u skins and %u clips are not written (OBJ holds static meshes)",
                    asset->skin_count, asset->clip_count);

    /* Where each mesh goes: one instance per node that holds it (in node order, with the
     * node's world matrix; a skinned mesh as stored, since its joints place it and glTF
     * ignores its node's transform), then the meshes no node holds, as stored. A Z-up
     * asset is turned Y-up on top of that. With a position_index the one mesh is written
     * once. */
    const marey_allocator *al = &opt.allocator;
    size_t nworld = asset->node_count ? asset->node_count : 1;
    size_t ninst_cap = (size_t)asset->node_count + asset->mesh_count + 1;
    marey_mat4 *world = (marey_mat4 *)marey_alloc(al, nworld * sizeof *world);
    obj_instance *inst = (obj_instance *)marey_alloc(al, ninst_cap * sizeof *inst);
    bool *held = (bool *)marey_alloc(al, (size_t)asset->mesh_count + 1);
    if (!world || !inst || !held) {
        marey_free(al, world, world ? nworld * sizeof *world : 0);
        marey_free(al, inst, inst ? ninst_cap * sizeof *inst : 0);
        marey_free(al, held, held ? (size_t)asset->mesh_count + 1 : 0);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory writing OBJ text");
    }
    memset(held, 0, (size_t)asset->mesh_count + 1);
    node_worlds(asset, world);
    bool z_up = asset->up_axis == MAREY_UP_Z;
    marey_mat4 up = marey_mat4_identity();
    if (z_up) {
        upright(&up);
        for (uint32_t n = 0; n < asset->node_count; n++) upright(&world[n]);
    }
    const marey_mat4 *as_stored = z_up ? &up : NULL; /* a mesh no node places */
    size_t ninst = 0;
    for (uint32_t n = 0; n < asset->node_count; n++) {
        const marey_node *nd = &asset->nodes[n];
        if (nd->mesh < 0 || (uint32_t)nd->mesh >= asset->mesh_count || !nd->in_scene) continue;
        if (pidx && ninst) break;
        bool skinned = nd->skin >= 0 && (uint32_t)nd->skin < asset->skin_count;
        inst[ninst++] = make_instance((uint32_t)nd->mesh, (int32_t)n, skinned ? as_stored : &world[n]);
        held[nd->mesh] = true;
    }
    for (uint32_t m = 0; m < asset->mesh_count; m++)
        if (!held[m] && !(pidx && ninst)) inst[ninst++] = make_instance(m, -1, as_stored);

    obj_buf b;
    mareyi_strbuf_init(&b, al);
    putf(&b, "# written by marey %s\n", marey_version_string());
    putf(&b, "%s", "# node transforms applied: positions and normals are in world space "
                   "(skinned meshes in their bind pose)\n");
    if (z_up) putf(&b, "%s", "# turned from Z up to Y up: (x, y, z) -> (x, z, -y)\n");
    uint64_t base_v = 1, base_t = 1, base_n = 1;
    uint32_t *first = NULL;   /* position_index: the first vertex (over all primitives) of */
    uint32_t *first_prim = NULL; /* each v line, and its primitive */
    if (pidx) {
        first = (uint32_t *)marey_alloc(al, ((size_t)pcount + 1) * sizeof *first);
        first_prim = (uint32_t *)marey_alloc(al, ((size_t)pcount + 1) * sizeof *first_prim);
        if (!first || !first_prim) b.failed = true;
    }
    for (size_t q = 0; q < ninst && !b.failed; q++) {
        const obj_instance *in = &inst[q];
        const marey_mesh *me = &asset->meshes[in->mesh];
        const char *oname = me->name && *me->name ? me->name
                            : in->node >= 0 ? asset->nodes[in->node].name : NULL;
        put(&b, "o ", 2);
        put_name(&b, oname, "mesh", in->mesh);
        put(&b, "\n", 1);
        if (pidx) {
            /* The v lines once, before the groups: line v holds the first vertex that maps
             * to it (0 0 0 when none does). */
            for (uint32_t v = 0; v < pcount; v++) first[v] = UINT32_MAX;
            size_t at = 0;
            for (uint32_t k = 0; k < me->primitive_count; k++)
                for (uint32_t i = 0; i < me->primitives[k].vertex_count; i++, at++)
                    if (first[pidx[at]] == UINT32_MAX) first[pidx[at]] = i, first_prim[pidx[at]] = k;
            for (uint32_t v = 0; v < pcount && !b.failed; v++) {
                if (first[v] == UINT32_MAX) {
                    put(&b, "v 0 0 0\n", 8);
                    continue;
                }
                put_position(&b, in, me->primitives[first_prim[v]].positions + 3 * (size_t)first[v], prec);
            }
        }
        size_t at = 0; /* this primitive's first entry in position_index */
        for (uint32_t k = 0; k < me->primitive_count && !b.failed; k++) {
            const marey_primitive *p = &me->primitives[k];
            uint32_t nv = p->vertex_count;
            if (nv && !p->positions) continue; /* left out, said above */
            if (me->primitive_count > 1) {
                put(&b, "g ", 2);
                put_name(&b, oname, "mesh", in->mesh);
                putf(&b, "_%u\n", (unsigned)k);
            }
            if (!pidx)
                for (uint32_t v = 0; v < nv && !b.failed; v++)
                    put_position(&b, in, p->positions + 3 * (size_t)v, prec);
            /* OBJ's v runs up from the bottom of the image, marey's (glTF's) down. */
            if (p->texcoords)
                for (uint32_t v = 0; v < nv && !b.failed; v++)
                    putf(&b, "vt %.*g %.*g\n", prec, p->texcoords[2 * (size_t)v], prec,
                         1.0f - p->texcoords[2 * (size_t)v + 1]);
            if (p->normals)
                for (uint32_t v = 0; v < nv && !b.failed; v++)
                    put_normal(&b, in, p->normals + 3 * (size_t)v, prec);
            size_t tris = tri_count(p);
            for (size_t t = 0; t < tris && !b.failed; t++) {
                uint32_t c[3];
                tri_at(p, t, c);
                if (in->flip) {
                    uint32_t x = c[1];
                    c[1] = c[2];
                    c[2] = x;
                }
                put(&b, "f", 1);
                for (int i = 0; i < 3; i++) {
                    unsigned long long pv = base_v + (pidx ? pidx[at + c[i]] : c[i]);
                    unsigned long long pt = base_t + c[i], pn = base_n + c[i];
                    if (p->texcoords && p->normals) putf(&b, " %llu/%llu/%llu", pv, pt, pn);
                    else if (p->texcoords) putf(&b, " %llu/%llu", pv, pt);
                    else if (p->normals) putf(&b, " %llu//%llu", pv, pn);
                    else putf(&b, " %llu", pv);
                }
                put(&b, "\n", 1);
            }
            if (!pidx) base_v += nv;
            if (p->texcoords) base_t += nv;
            if (p->normals) base_n += nv;
            at += nv;
        }
        if (pidx) base_v += pcount;
    }
    marey_free(al, first, first ? ((size_t)pcount + 1) * sizeof *first : 0);
    marey_free(al, first_prim, first_prim ? ((size_t)pcount + 1) * sizeof *first_prim : 0);
    marey_free(al, world, nworld * sizeof *world);
    marey_free(al, inst, ninst_cap * sizeof *inst);
    marey_free(al, held, (size_t)asset->mesh_count + 1);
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
