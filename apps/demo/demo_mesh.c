/* Meshes and keys built in code for the built-in scene. */
#include "demo_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void mareyi_mesh_free(mareyi_mesh *m)
{
    free(m->pos);
    free(m->nrm);
    free(m->col);
    free(m->idx);
    memset(m, 0, sizeof *m);
}

static bool grow(void **p, uint32_t *cap, uint32_t need, size_t elem)
{
    if (need <= *cap) return true;
    uint32_t n = *cap ? *cap : 64;
    while (n < need) n *= 2;
    void *q = realloc(*p, (size_t)n * elem);
    if (!q) return false;
    *p = q;
    *cap = n;
    return true;
}

uint32_t mareyi_mesh_vertex(mareyi_mesh *m, marey_vec3 p, marey_vec3 n, const float color[4])
{
    if (m->failed) return 0;
    if (m->vertex_count + 1 > m->vertex_cap) {
        uint32_t cap = m->vertex_cap;
        uint32_t c1 = cap, c2 = cap;
        if (!grow((void **)&m->pos, &cap, m->vertex_count + 1, 12) ||
            !grow((void **)&m->nrm, &c1, m->vertex_count + 1, 12) ||
            !grow((void **)&m->col, &c2, m->vertex_count + 1, 16)) {
            m->failed = true;
            return 0;
        }
        m->vertex_cap = cap;
    }
    uint32_t i = m->vertex_count++;
    memcpy(m->pos + 3 * i, &p, 12);
    memcpy(m->nrm + 3 * i, &n, 12);
    memcpy(m->col + 4 * i, color, 16);
    return i;
}

void mareyi_mesh_triangle(mareyi_mesh *m, uint32_t a, uint32_t b, uint32_t c)
{
    if (m->failed) return;
    if (!grow((void **)&m->idx, &m->index_cap, m->index_count + 3, 4)) {
        m->failed = true;
        return;
    }
    m->idx[m->index_count++] = a;
    m->idx[m->index_count++] = b;
    m->idx[m->index_count++] = c;
}

/* A quad p0 p1 p2 p3 (counter-clockwise seen from outside) with its own four vertices. */
static void quad(mareyi_mesh *m, marey_vec3 p0, marey_vec3 p1, marey_vec3 p2, marey_vec3 p3,
                 const float color[4])
{
    marey_vec3 n = marey_vec3_normalize_or(marey_vec3_cross(marey_vec3_sub(p1, p0), marey_vec3_sub(p3, p0)),
                                           marey_vec3_make(0, 1, 0));
    uint32_t a = mareyi_mesh_vertex(m, p0, n, color), b = mareyi_mesh_vertex(m, p1, n, color),
             c = mareyi_mesh_vertex(m, p2, n, color), d = mareyi_mesh_vertex(m, p3, n, color);
    mareyi_mesh_triangle(m, a, b, c);
    mareyi_mesh_triangle(m, a, c, d);
}

/* The six faces of a box as (corner, edge u, edge v) with u × v pointing out. */
static void box_faces(marey_vec3 lo, marey_vec3 hi, marey_vec3 o[6], marey_vec3 u[6], marey_vec3 v[6])
{
    marey_vec3 d = marey_vec3_sub(hi, lo);
    marey_vec3 X = marey_vec3_make(d.x, 0, 0), Y = marey_vec3_make(0, d.y, 0), Z = marey_vec3_make(0, 0, d.z);
    o[0] = marey_vec3_make(hi.x, lo.y, lo.z), u[0] = Y, v[0] = Z;   /* +x */
    o[1] = lo, u[1] = Z, v[1] = Y;                                  /* -x */
    o[2] = marey_vec3_make(lo.x, hi.y, lo.z), u[2] = Z, v[2] = X;   /* +y */
    o[3] = lo, u[3] = X, v[3] = Z;                                  /* -y */
    o[4] = marey_vec3_make(lo.x, lo.y, hi.z), u[4] = X, v[4] = Y;   /* +z */
    o[5] = lo, u[5] = Y, v[5] = X;                                  /* -z */
}

void mareyi_mesh_box(mareyi_mesh *m, marey_vec3 min, marey_vec3 max, const float color[4])
{
    marey_vec3 o[6], u[6], v[6];
    box_faces(min, max, o, u, v);
    for (int f = 0; f < 6; f++)
        quad(m, o[f], marey_vec3_add(o[f], u[f]), marey_vec3_add(marey_vec3_add(o[f], u[f]), v[f]),
             marey_vec3_add(o[f], v[f]), color);
}

void mareyi_mesh_box_checker(mareyi_mesh *m, marey_vec3 min, marey_vec3 max, const uint32_t div[3],
                             const float a[4], const float b[4])
{
    marey_vec3 o[6], u[6], v[6];
    box_faces(min, max, o, u, v);
    /* divisions along each face's u and v edges, from the box's per-axis divisions */
    static const int axis_u[6] = {1, 2, 2, 0, 0, 1}, axis_v[6] = {2, 1, 0, 2, 1, 0};
    for (int f = 0; f < 6; f++) {
        uint32_t nu = div[axis_u[f]] ? div[axis_u[f]] : 1, nv = div[axis_v[f]] ? div[axis_v[f]] : 1;
        for (uint32_t j = 0; j < nv; j++)
            for (uint32_t i = 0; i < nu; i++) {
                float u0 = (float)i / (float)nu, u1 = (float)(i + 1) / (float)nu;
                float v0 = (float)j / (float)nv, v1 = (float)(j + 1) / (float)nv;
#define AT(s, t) marey_vec3_add(o[f], marey_vec3_add(marey_vec3_scale(u[f], s), marey_vec3_scale(v[f], t)))
                quad(m, AT(u0, v0), AT(u1, v0), AT(u1, v1), AT(u0, v1), ((i + j) & 1) ? b : a);
#undef AT
            }
    }
}

/* Two unit vectors perpendicular to axis and to each other (right-handed with it). */
static void basis(marey_vec3 axis, marey_vec3 *e1, marey_vec3 *e2)
{
    marey_vec3 t = fabsf(axis.y) < 0.9f ? marey_vec3_make(0, 1, 0) : marey_vec3_make(1, 0, 0);
    *e1 = marey_vec3_normalize(marey_vec3_cross(t, axis));
    *e2 = marey_vec3_cross(axis, *e1);
}

static void disc(mareyi_mesh *m, marey_vec3 c, marey_vec3 e1, marey_vec3 e2, marey_vec3 n,
                 float r, uint32_t segments, bool flip, const float color[4])
{
    uint32_t centre = mareyi_mesh_vertex(m, c, n, color);
    uint32_t first = m->vertex_count;
    for (uint32_t i = 0; i <= segments; i++) {
        float a = 2.0f * MAREY_PIF * (float)i / (float)segments;
        marey_vec3 p = marey_vec3_add(c, marey_vec3_add(marey_vec3_scale(e1, r * cosf(a)), marey_vec3_scale(e2, r * sinf(a))));
        mareyi_mesh_vertex(m, p, n, color);
    }
    for (uint32_t i = 0; i < segments; i++) {
        if (flip)
            mareyi_mesh_triangle(m, centre, first + i + 1, first + i);
        else
            mareyi_mesh_triangle(m, centre, first + i, first + i + 1);
    }
}

void mareyi_mesh_frustum(mareyi_mesh *m, marey_vec3 p0, marey_vec3 p1, float r0, float r1,
                         uint32_t segments, bool cap0, bool cap1, const float color[4])
{
    marey_vec3 d = marey_vec3_sub(p1, p0);
    float len = marey_vec3_length(d);
    marey_vec3 axis = marey_vec3_normalize_or(d, marey_vec3_make(0, 1, 0));
    marey_vec3 e1, e2;
    basis(axis, &e1, &e2);
    /* The side's normal leans along the axis by the slope of the frustum. */
    float slope = len > 0 ? (r0 - r1) / len : 0;
    uint32_t first = m->vertex_count;
    for (uint32_t i = 0; i <= segments; i++) {
        float a = 2.0f * MAREY_PIF * (float)i / (float)segments;
        marey_vec3 radial = marey_vec3_add(marey_vec3_scale(e1, cosf(a)), marey_vec3_scale(e2, sinf(a)));
        marey_vec3 n = marey_vec3_normalize(marey_vec3_add(radial, marey_vec3_scale(axis, slope)));
        mareyi_mesh_vertex(m, marey_vec3_add(p0, marey_vec3_scale(radial, r0)), n, color);
        mareyi_mesh_vertex(m, marey_vec3_add(p1, marey_vec3_scale(radial, r1)), n, color);
    }
    for (uint32_t i = 0; i < segments; i++) {
        uint32_t a = first + 2 * i, b = a + 1, c = a + 2, e = a + 3;
        mareyi_mesh_triangle(m, a, c, e);
        mareyi_mesh_triangle(m, a, e, b);
    }
    if (cap0) disc(m, p0, e1, e2, marey_vec3_neg(axis), r0, segments, true, color);
    if (cap1) disc(m, p1, e1, e2, axis, r1, segments, false, color);
}

void mareyi_mesh_sphere(mareyi_mesh *m, marey_vec3 c, float radius, uint32_t segments,
                        uint32_t rings, const float color[4])
{
    uint32_t first = m->vertex_count;
    for (uint32_t j = 0; j <= rings; j++) {
        float th = MAREY_PIF * (float)j / (float)rings; /* from the north pole */
        for (uint32_t i = 0; i <= segments; i++) {
            /* from the back (−z) round: the seam, where normals are not shared, is behind */
            float ph = 2.0f * MAREY_PIF * (float)i / (float)segments - MAREY_PIF;
            marey_vec3 n = marey_vec3_make(sinf(th) * sinf(ph), cosf(th), sinf(th) * cosf(ph));
            mareyi_mesh_vertex(m, marey_vec3_add(c, marey_vec3_scale(n, radius)), n, color);
        }
    }
    for (uint32_t j = 0; j < rings; j++)
        for (uint32_t i = 0; i < segments; i++) {
            uint32_t a = first + j * (segments + 1) + i, b = a + 1, d = a + segments + 1, e = d + 1;
            mareyi_mesh_triangle(m, a, d, e);
            mareyi_mesh_triangle(m, a, e, b);
        }
}

marey_result mareyi_mesh_to_primitive(const mareyi_mesh *m, marey_asset *a, bool with_colors,
                                      int32_t material, marey_primitive *out)
{
    memset(out, 0, sizeof *out);
    if (m->failed) return MAREY_ERROR_OUT_OF_MEMORY;
    out->mode = MAREY_PRIMITIVE_TRIANGLES;
    out->vertex_count = m->vertex_count;
    out->index_count = m->index_count;
    out->material = material;
    out->positions = marey_arena_array(&a->arena, m->vertex_count, 12);
    out->normals = marey_arena_array(&a->arena, m->vertex_count, 12);
    out->indices = marey_arena_array(&a->arena, m->index_count, 4);
    if (with_colors) out->colors = marey_arena_array(&a->arena, m->vertex_count, 16);
    if (!out->positions || !out->normals || !out->indices || (with_colors && !out->colors))
        return MAREY_ERROR_OUT_OF_MEMORY;
    memcpy(out->positions, m->pos, (size_t)m->vertex_count * 12);
    memcpy(out->normals, m->nrm, (size_t)m->vertex_count * 12);
    memcpy(out->indices, m->idx, (size_t)m->index_count * 4);
    if (with_colors) memcpy(out->colors, m->col, (size_t)m->vertex_count * 16);
    return MAREY_OK;
}

/* ---- keys ---------------------------------------------------------------------------------- */
void mareyi_keys_add(mareyi_keys *k, float t, const float *v, mareyi_key_mode mode,
                     const float *in, const float *out)
{
    if (k->failed) return;
    if (k->count >= MAREYI_KEYS_MAX || (k->count && !(t > k->times[k->count - 1]))) {
        k->failed = true;
        return;
    }
    uint32_t i = k->count++, d = k->dim;
    k->times[i] = t;
    memcpy(k->values + i * d, v, d * sizeof(float));
    k->mode[i] = (uint8_t)mode;
    for (uint32_t c = 0; c < d; c++) {
        k->in[i * d + c] = mode == MAREYI_KEY_EXPLICIT && in ? in[c] : 0;
        k->out[i * d + c] = mode == MAREYI_KEY_EXPLICIT && out ? out[c] : 0;
    }
}

marey_result mareyi_keys_curve(mareyi_keys *k, marey_curve_type type, marey_arena *arena,
                               marey_curve *out, marey_error *error)
{
    if (k->failed || k->count == 0)
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "demo: a track has keys out of order");
    uint32_t n = k->count, d = k->dim;
    float *times = marey_arena_array(arena, n, sizeof(float));
    float *values = marey_arena_array(arena, (size_t)n * d, sizeof(float));
    float *in = marey_arena_array(arena, (size_t)n * d, sizeof(float));
    float *outt = marey_arena_array(arena, (size_t)n * d, sizeof(float));
    if (!times || !values || !in || !outt) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    memcpy(times, k->times, n * sizeof(float));
    memcpy(values, k->values, (size_t)n * d * sizeof(float));
    /* Catmull-Rom everywhere, then the keys that asked for flat or given tangents. */
    marey_result r = marey_curve_auto_tangents(times, values, n, d, NULL, in, outt, error);
    if (r != MAREY_OK) return r;
    for (uint32_t i = 0; i < n; i++)
        if (k->mode[i] != MAREYI_KEY_AUTO)
            for (uint32_t c = 0; c < d; c++) {
                in[i * d + c] = k->in[i * d + c];
                outt[i * d + c] = k->out[i * d + c];
            }
    memset(out, 0, sizeof *out);
    out->type = type;
    out->dim = d;
    out->key_count = n;
    out->times = times;
    out->values = values;
    out->in_tangents = in;
    out->out_tangents = outt;
    out->interp = n > 1 ? MAREY_INTERP_HERMITE : MAREY_INTERP_STEP;
    return marey_curve_validate(out, error);
}

marey_result mareyi_demo_asset_arrays(marey_asset *a, uint32_t mesh_count, const float (*colors)[4],
                                      uint32_t count, float roughness, marey_error *error)
{
    a->material_count = count;
    a->materials = marey_arena_array(&a->arena, count, sizeof(marey_material));
    a->mesh_count = mesh_count;
    a->meshes = marey_arena_array(&a->arena, mesh_count, sizeof(marey_mesh));
    if (!a->materials || !a->meshes) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    for (uint32_t i = 0; i < count; i++) {
        memcpy(a->materials[i].base_color, colors[i], 16);
        /* no textures (a zero would name texture 0) */
        a->materials[i].base_color_texture.texture = -1;
        a->materials[i].metallic_roughness_texture.texture = -1;
        a->materials[i].normal_texture.texture = -1;
        a->materials[i].occlusion_texture.texture = -1;
        a->materials[i].emissive_texture.texture = -1;
        a->materials[i].roughness = roughness;
    }
    return MAREY_OK;
}

marey_result mareyi_demo_chain_nodes(marey_asset *a, const char *const *names, uint32_t count,
                                     marey_transform *rest, marey_error *error)
{
    a->node_count = count;
    a->nodes = marey_arena_array(&a->arena, count, sizeof(marey_node));
    if (!a->nodes) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    for (uint32_t j = 0; j < count; j++) {
        a->nodes[j].name = marey_arena_strdup(&a->arena, names[j]);
        a->nodes[j].parent = (int32_t)j - 1;
        a->nodes[j].mesh = (int32_t)j;
        a->nodes[j].skin = -1;
        a->nodes[j].in_scene = true;
        rest[j] = marey_transform_identity();
    }
    return MAREY_OK;
}
