/* Four columns under the global deformers of deform.h (Barr 1984) and a free-form
 * deformation lattice (Sederberg & Parry 1986), each driven by a curve of time:
 * twist (to 180° and back), bend (one way, then the other), vortex (the angle falls off
 * away from the axis, so the faces turn into spirals), and a 3 × 4 × 3 Bernstein lattice
 * whose layers are pulled, widened and turned; the lattice is drawn. The columns are
 * checkered quad by quad so the deformation of every face reads at a glance. */
#include "demo_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { TWIST, BEND, VORTEX, FFD };

#define LX 3
#define LY 4
#define LZ 3

static marey_result make_curve(marey_arena *arena, const float *times, const float *values, int n,
                               marey_curve *out, marey_error *error)
{
    mareyi_keys k;
    memset(&k, 0, sizeof k);
    k.dim = 1;
    for (int i = 0; i < n; i++) mareyi_keys_add(&k, times[i], &values[i], MAREYI_KEY_FLAT, NULL, NULL);
    return mareyi_keys_curve(&k, MAREY_CURVE_SCALAR, arena, out, error);
}

marey_result mareyi_deformers_create(mareyi_deformers *d, marey_arena *arena, marey_vec3 centre,
                                     marey_error *error)
{
    memset(d, 0, sizeof *d);
    d->period = 4.0f;
    static const float colors[4][2][4] = {
        {{0.93f, 0.55f, 0.22f, 1}, {0.97f, 0.88f, 0.72f, 1}},
        {{0.30f, 0.68f, 0.35f, 1}, {0.86f, 0.95f, 0.84f, 1}},
        {{0.55f, 0.35f, 0.75f, 1}, {0.92f, 0.87f, 0.97f, 1}},
        {{0.15f, 0.58f, 0.62f, 1}, {0.84f, 0.95f, 0.95f, 1}}};
    const float spacing = 1.0f;
    marey_result r;
    for (int s = 0; s < MAREYI_DEFORM_SHAPES; s++) {
        mareyi_deform_shape *sh = &d->shapes[s];
        marey_vec3 c = marey_vec3_add(centre, marey_vec3_make(spacing * ((float)s - 1.5f), 0, 0));
        float half = s == VORTEX ? 0.30f : 0.19f, height = s == VORTEX ? 1.0f : 1.3f;
        uint32_t div[3] = {s == VORTEX ? 8u : 4u, s == VORTEX ? 10u : 13u, s == VORTEX ? 8u : 4u};
        mareyi_mesh m;
        memset(&m, 0, sizeof m);
        mareyi_mesh_box_checker(&m, marey_vec3_make(c.x - half, 0.0f, c.z - half),
                                marey_vec3_make(c.x + half, height, c.z + half), div, colors[s][0],
                                colors[s][1]);
        if (m.failed) {
            mareyi_mesh_free(&m);
            return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        }
        sh->vertex_count = m.vertex_count;
        sh->index_count = m.index_count;
        sh->rest = marey_arena_array(arena, m.vertex_count, 12);
        sh->pos = marey_arena_array(arena, m.vertex_count, 12);
        sh->col = marey_arena_array(arena, m.vertex_count, 16);
        sh->idx = marey_arena_array(arena, m.index_count, 4);
        if (sh->rest && sh->pos && sh->col && sh->idx) {
            memcpy(sh->rest, m.pos, (size_t)m.vertex_count * 12);
            memcpy(sh->pos, m.pos, (size_t)m.vertex_count * 12);
            memcpy(sh->col, m.col, (size_t)m.vertex_count * 16);
            memcpy(sh->idx, m.idx, (size_t)m.index_count * 4);
        }
        mareyi_mesh_free(&m);
        if (!sh->rest || !sh->pos || !sh->col || !sh->idx)
            return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        marey_deformer_type type = s == TWIST ? MAREY_DEFORMER_TWIST
                                   : s == BEND ? MAREY_DEFORMER_BEND
                                   : s == VORTEX ? MAREY_DEFORMER_VORTEX
                                                 : MAREY_DEFORMER_FFD;
        marey_deformer df = marey_deformer_default(type);
        df.center = c;
        df.axis = marey_vec3_make(0, 1, 0);
        df.ref = marey_vec3_make(1, 0, 0);
        df.z0 = 0.0f;
        df.z1 = height;
        if (s == VORTEX) df.radius = 0.3f;
        sh->entry.deformer = df;
    }
    /* amounts over the station's 4 s: eased from and to rest */
    static const float t_twist[5] = {0.0f, 0.4f, 1.6f, 2.6f, 3.8f};
    static const float v_twist[5] = {0.0f, 0.0f, MAREY_PIF, MAREY_PIF, 0.0f};
    static const float t_bend[6] = {0.0f, 0.4f, 1.4f, 2.0f, 3.0f, 3.8f};
    static const float v_bend[6] = {0.0f, 0.0f, 1.05f, 1.05f, -0.9f, 0.0f};
    static const float t_vortex[5] = {0.0f, 0.4f, 1.7f, 2.6f, 3.8f};
    static const float v_vortex[5] = {0.0f, 0.0f, 3.6f, 3.6f, 0.0f};
    static const float t_ffd[5] = {0.0f, 0.4f, 1.6f, 2.6f, 3.8f};
    static const float v_ffd[5] = {0.0f, 0.0f, 1.0f, 1.0f, 0.0f};
    r = make_curve(arena, t_twist, v_twist, 5, &d->amount_curve[0], error);
    if (r == MAREY_OK) r = make_curve(arena, t_bend, v_bend, 6, &d->amount_curve[1], error);
    if (r == MAREY_OK) r = make_curve(arena, t_vortex, v_vortex, 5, &d->amount_curve[2], error);
    if (r == MAREY_OK) r = make_curve(arena, t_ffd, v_ffd, 5, &d->ffd_curve, error);
    if (r != MAREY_OK) return r;
    for (int s = 0; s < 3; s++) d->shapes[s].entry.amount = &d->amount_curve[s];
    /* the lattice: a box a little larger than the column */
    mareyi_deform_shape *f = &d->shapes[FFD];
    marey_vec3 fc = f->entry.deformer.center;
    size_t np = LX * LY * LZ;
    d->lattice_rest = marey_arena_array(arena, np, sizeof(marey_vec3));
    marey_vec3 *control = marey_arena_array(arena, np, sizeof(marey_vec3));
    if (!d->lattice_rest || !control) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    uint32_t divs[3] = {LX - 1, LY - 1, LZ - 1};
    d->lattice.basis = MAREY_LATTICE_BERNSTEIN;
    r = marey_lattice_init_box(&d->lattice, marey_vec3_make(fc.x - 0.27f, -0.02f, fc.z - 0.27f),
                               marey_vec3_make(fc.x + 0.27f, 1.34f, fc.z + 0.27f), divs, control, np,
                               error);
    if (r != MAREY_OK) return r;
    memcpy(d->lattice_rest, control, np * sizeof *control);
    f->entry.deformer.lattice = &d->lattice;
    mareyi_deformers_pose(d, 0);
    return MAREY_OK;
}

/* The lattice at pull b in [0, 1]: the second layer widens and turns, the third
 * swings sideways and turns back, the top narrows; the bottom stays (the column's foot
 * stays on the ground). */
static void pose_lattice(mareyi_deformers *d, float b)
{
    marey_vec3 c = d->shapes[FFD].entry.deformer.center;
    for (uint32_t k = 0; k < LZ; k++)
        for (uint32_t j = 0; j < LY; j++)
            for (uint32_t i = 0; i < LX; i++) {
                marey_vec3 p = d->lattice_rest[i + LX * (j + LY * k)];
                float scale = 1, turn = 0, shift = 0;
                if (j == 1) scale = 1 + 0.9f * b, turn = 0.5f * b;
                if (j == 2) scale = 1 - 0.2f * b, turn = -0.4f * b, shift = 0.32f * b;
                if (j == 3) scale = 1 - 0.45f * b, shift = 0.12f * b;
                float x = (p.x - c.x) * scale, z = (p.z - c.z) * scale;
                float cs = cosf(turn), sn = sinf(turn);
                p.x = c.x + cs * x + sn * z + shift;
                p.z = c.z - sn * x + cs * z;
                d->lattice.control[i + LX * (j + LY * k)] = p;
            }
    /* edges between neighbouring control points, and the points */
    uint32_t n = 0;
    for (uint32_t k = 0; k < LZ; k++)
        for (uint32_t j = 0; j < LY; j++)
            for (uint32_t i = 0; i < LX; i++) {
                marey_vec3 p = d->lattice.control[i + LX * (j + LY * k)];
                memcpy(d->lattice_points + 3 * (i + LX * (j + LY * k)), &p, 12);
                uint32_t nb[3][3] = {{i + 1, j, k}, {i, j + 1, k}, {i, j, k + 1}};
                for (int e = 0; e < 3; e++) {
                    if (nb[e][0] >= LX || nb[e][1] >= LY || nb[e][2] >= LZ) continue;
                    marey_vec3 q = d->lattice.control[nb[e][0] + LX * (nb[e][1] + LY * nb[e][2])];
                    memcpy(d->lattice_lines + 6 * n, &p, 12);
                    memcpy(d->lattice_lines + 6 * n + 3, &q, 12);
                    n++;
                }
            }
    d->lattice_line_count = n;
    d->lattice_point_count = LX * LY * LZ;
}

void mareyi_deformers_pose(mareyi_deformers *d, float t)
{
    float tl = mareyi_wrap(t, d->period);
    float b;
    marey_curve_eval(&d->ffd_curve, tl, NULL, &b, NULL);
    pose_lattice(d, b);
    for (int s = 0; s < MAREYI_DEFORM_SHAPES; s++) {
        mareyi_deform_shape *sh = &d->shapes[s];
        marey_deformer df;
        if (marey_deform_stack_eval(&sh->entry, 1, tl, &df, NULL) != MAREY_OK) continue;
        marey_deform_vertices v;
        memset(&v, 0, sizeof v);
        v.count = sh->vertex_count;
        v.positions_in = sh->rest;
        v.positions_out = sh->pos;
        marey_deform_apply(&df, 1, &v, 0, sh->vertex_count, NULL);
    }
}

void mareyi_deformers_bounds(const mareyi_deformers *d, marey_vec3 *min, marey_vec3 *max)
{
    marey_vec3 a = d->shapes[0].entry.deformer.center, b = d->shapes[MAREYI_DEFORM_SHAPES - 1].entry.deformer.center;
    *min = marey_vec3_min(*min, marey_vec3_make(a.x - 0.45f, 0, a.z - 0.4f));
    *max = marey_vec3_max(*max, marey_vec3_make(b.x + 0.55f, 1.4f, b.z + 0.4f));
}

marey_result mareyi_deformers_draw(mareyi_deformers *d, marey_renderer *r, marey_error *error)
{
    for (int s = 0; s < MAREYI_DEFORM_SHAPES; s++) {
        mareyi_deform_shape *sh = &d->shapes[s];
        marey_draw_mesh m;
        memset(&m, 0, sizeof m);
        m.positions = sh->pos;
        m.colors = sh->col;
        m.vertex_count = sh->vertex_count;
        m.indices = sh->idx;
        m.index_count = sh->index_count;
        marey_result res = marey_render_mesh(r, &m, error);
        if (res != MAREY_OK) return res;
    }
    static const float edge[4] = {0.10f, 0.20f, 0.45f, 0.85f}, point[4] = {0.95f, 0.45f, 0.10f, 1};
    marey_result res = marey_render_lines(r, d->lattice_lines, d->lattice_line_count, edge, 2.0f, false, error);
    if (res == MAREY_OK)
        res = marey_render_points(r, d->lattice_points, d->lattice_point_count, point, 9.0f, false, error);
    return res;
}
