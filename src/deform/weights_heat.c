/* Bone heat weights (Baran & Popović 2007, §4): the system (L + A H) wⁱ = A H pⁱ for every
 * bone, built here in lower-triangle compressed-column form and handed to the solver of
 * the options (NULL: the built-in preconditioned conjugate gradient of weights_solver.c).
 * Per-component fallbacks as marey/weights.h describes. */
#include "internal.h"
#include "weights_internal.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* Edge weights above this are clamped: ½ cot of an angle under ~0.003° (a sliver triangle),
 * whose size would only come from float noise and would make the matrix badly scaled. */
#define COT_MAX 1e4

typedef struct heat_work {
    mareyi_edge *edges;
    uint32_t edge_count;
    double *ew;        /* clamped ½ Σ cot per edge */
    uint8_t *keep;     /* edge weight > 0 */
    double *area;      /* lumped vertex areas */
    uint32_t *comp;    /* component of each vertex */
    float *p;          /* vertex_count × bones: nearest visible bones (1/k) */
    float *nearest;    /* distance to them, −1 when none visible */
    int32_t *row;      /* vertex -> unknown index, −1 when not in the system */
    uint8_t *comp_mode;/* per component: 0 solve, 1 solve ignoring visibility, 2 Euclidean */
} heat_work;

static void free_work(const marey_allocator *al, heat_work *w, uint32_t n, uint32_t nb, uint32_t ncomp)
{
    marey_free(al, w->edges, (w->edge_count ? w->edge_count : 1) * sizeof *w->edges);
    marey_free(al, w->ew, (w->edge_count ? w->edge_count : 1) * sizeof *w->ew);
    marey_free(al, w->keep, w->edge_count ? w->edge_count : 1);
    marey_free(al, w->area, n * sizeof *w->area);
    marey_free(al, w->comp, n * sizeof *w->comp);
    marey_free(al, w->p, (size_t)n * nb * sizeof *w->p);
    marey_free(al, w->nearest, n * sizeof *w->nearest);
    marey_free(al, w->row, n * sizeof *w->row);
    marey_free(al, w->comp_mode, ncomp ? ncomp : 1);
}

/* The system's arrays, allocated together so one helper releases them. */
typedef struct heat_system {
    uint32_t m, nnz, nb;
    uint32_t *col_start; /* m + 1 */
    uint32_t *row_index; /* nnz */
    double *values;      /* nnz */
    double *b, *x;       /* m × nb, column-major */
} heat_system;

static void free_system(const marey_allocator *al, heat_system *s)
{
    size_t mb = (size_t)s->m * s->nb;
    marey_free(al, s->col_start, ((size_t)s->m + 1) * sizeof *s->col_start);
    marey_free(al, s->row_index, (size_t)s->nnz * sizeof *s->row_index);
    marey_free(al, s->values, (size_t)s->nnz * sizeof *s->values);
    marey_free(al, s->b, mb * sizeof *s->b);
    marey_free(al, s->x, mb * sizeof *s->x);
}

static void euclid_vertex(const mareyi_weights_ctx *ctx, uint32_t v, float *row)
{
    uint32_t nb = ctx->bone_count;
    /* Distances in the row itself, then the falloff in place: the minimum is known before
     * any entry is overwritten. */
    for (uint32_t b = 0; b < nb; b++) row[b] = mareyi_weights_bone_distance(ctx, v, b);
    float dmin = FLT_MAX;
    for (uint32_t b = 0; b < nb; b++) dmin = fminf(dmin, row[b]);
    for (uint32_t b = 0; b < nb; b++)
        row[b] = row[b] <= dmin ? 1.0f : powf(dmin / row[b], ctx->opt.falloff);
}

marey_result mareyi_weights_heat(mareyi_weights_ctx *ctx, float *dense)
{
    const marey_weights_mesh *mesh = ctx->mesh;
    const marey_allocator *al = ctx->allocator;
    marey_weights_report *rep = ctx->report;
    uint32_t n = mesh->vertex_count, nb = ctx->bone_count;
    heat_work w;
    memset(&w, 0, sizeof w);
    uint32_t ncomp = 0;
    marey_result r;
    double t_factor = mareyi_weights_now();

    r = mareyi_mesh_edges(mesh->positions, n, mesh->indices, mesh->triangle_count, al, &w.edges,
                          &w.edge_count, &rep->degenerate_triangles);
    if (r != MAREY_OK) return mareyi_fail(ctx->error, r, "out of memory (mesh edges)");
    size_t ne = w.edge_count ? w.edge_count : 1;
    w.ew = marey_alloc(al, ne * sizeof *w.ew);
    w.keep = marey_alloc(al, ne);
    w.area = marey_alloc(al, n * sizeof *w.area);
    w.comp = marey_alloc(al, n * sizeof *w.comp);
    w.p = marey_alloc(al, (size_t)n * nb * sizeof *w.p);
    w.nearest = marey_alloc(al, n * sizeof *w.nearest);
    w.row = marey_alloc(al, n * sizeof *w.row);
    if (!w.ew || !w.keep || !w.area || !w.comp || !w.p || !w.nearest || !w.row) {
        free_work(al, &w, n, nb, 0);
        return mareyi_fail(ctx->error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (heat weights)");
    }
    for (uint32_t e = 0; e < w.edge_count; e++) {
        double x = 0.5 * w.edges[e].cot_sum;
        if (w.edges[e].triangles == 1) rep->boundary_edges++;
        else if (w.edges[e].triangles > 2) rep->nonmanifold_edges++;
        if (x < 0 || x > COT_MAX) {
            rep->clamped_cotangents++;
            x = x < 0 ? 0 : COT_MAX;
        }
        w.ew[e] = x;
        w.keep[e] = x > 0;
    }
    /* Lumped (barycentric) areas: a third of every incident triangle. */
    memset(w.area, 0, n * sizeof *w.area);
    uint8_t *referenced = (uint8_t *)w.row; /* reuse: row is filled later */
    memset(referenced, 0, n * sizeof *w.row);
    for (uint32_t t = 0; t < mesh->triangle_count; t++) {
        const uint32_t *tri = mesh->indices + 3 * (size_t)t;
        marey_vec3 a = mareyi_vtx(mesh->positions, tri[0]), b = mareyi_vtx(mesh->positions, tri[1]),
                   c = mareyi_vtx(mesh->positions, tri[2]);
        double ar = 0.5 * marey_vec3_length(marey_vec3_cross(marey_vec3_sub(b, a), marey_vec3_sub(c, a)));
        for (int k = 0; k < 3; k++) {
            w.area[tri[k]] += ar / 3.0;
            referenced[tri[k]] = 1;
        }
    }
    uint32_t unreferenced = 0;
    for (uint32_t v = 0; v < n; v++) unreferenced += !referenced[v];
    rep->vertices_unreferenced = unreferenced;
    ncomp = mareyi_components(n, w.edges, w.edge_count, w.keep, w.comp);
    w.comp_mode = marey_alloc(al, ncomp ? ncomp : 1);
    if (!w.comp_mode) {
        free_work(al, &w, n, nb, 0);
        return mareyi_fail(ctx->error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (heat weights)");
    }
    t_factor = mareyi_weights_now() - t_factor;

    r = mareyi_weights_nearest_all(ctx, w.p, w.nearest);
    if (r != MAREY_OK) {
        free_work(al, &w, n, nb, ncomp);
        return r;
    }

    double t1 = mareyi_weights_now();
    /* Per component: does some vertex with area see a bone? (Otherwise its block of the
     * matrix is the bare Laplacian, singular.) Has it any area? Unreferenced vertices are
     * single-vertex components without area. */
    double *comp_area = NULL;
    uint8_t *comp_h = NULL;
    comp_area = marey_alloc(al, (ncomp ? ncomp : 1) * sizeof *comp_area);
    comp_h = marey_alloc(al, ncomp ? ncomp : 1);
    if (!comp_area || !comp_h) {
        marey_free(al, comp_area, (ncomp ? ncomp : 1) * sizeof *comp_area);
        marey_free(al, comp_h, ncomp ? ncomp : 1);
        free_work(al, &w, n, nb, ncomp);
        return mareyi_fail(ctx->error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (heat weights)");
    }
    memset(comp_area, 0, ncomp * sizeof *comp_area);
    memset(comp_h, 0, ncomp);
    for (uint32_t v = 0; v < n; v++) {
        comp_area[w.comp[v]] += w.area[v];
        if (w.area[v] > 0 && w.nearest[v] >= 0) comp_h[w.comp[v]] = 1;
    }
    uint32_t referenced_comps = 0;
    for (uint32_t c = 0; c < ncomp; c++) {
        if (!(comp_area[c] > 0)) w.comp_mode[c] = 2;
        else w.comp_mode[c] = comp_h[c] ? 0 : 1;
    }
    for (uint32_t v = 0; v < n; v++) {
        uint8_t m = w.comp_mode[w.comp[v]];
        if (m == 1) {
            /* No vertex of this part sees a bone: the nearest bone ignoring visibility. */
            mareyi_weights_nearest(ctx, false, v, v + 1, w.p, w.nearest, 0);
            rep->vertices_fallback++;
        } else if (m == 2 && referenced[v]) {
            rep->vertices_fallback++;
        }
    }
    /* Components as the report counts them: the parts that have triangles. */
    for (uint32_t v = 0; v < n; v++) {
        uint32_t c = w.comp[v];
        if (referenced[v] && comp_h[c] != 2) {
            referenced_comps++;
            if (w.comp_mode[c] == 1) rep->components_fallback++;
            if (w.comp_mode[c] == 2) rep->components_euclidean++;
            comp_h[c] = 2; /* counted */
        }
    }
    rep->components = referenced_comps;
    marey_free(al, comp_area, (ncomp ? ncomp : 1) * sizeof *comp_area);
    marey_free(al, comp_h, ncomp ? ncomp : 1);

    /* Unknowns: the vertices of solved components, numbered in vertex order. */
    uint32_t m = 0;
    for (uint32_t v = 0; v < n; v++) {
        if (w.comp_mode[w.comp[v]] == 2) {
            w.row[v] = -1;
            euclid_vertex(ctx, v, dense + (size_t)v * nb);
        } else {
            w.row[v] = (int32_t)m++;
        }
    }
    if (m == 0) {
        free_work(al, &w, n, nb, ncomp);
        rep->seconds_factor = t_factor + (mareyi_weights_now() - t1);
        return MAREY_OK;
    }

    /* The lower triangle of L + A H in compressed columns: the edge (a, b), a < b, is the
     * entry (row[b], row[a]) of column row[a], after that column's diagonal. The edges come
     * sorted by (a, b) and the unknowns are numbered in vertex order, so filling the
     * columns in edge order leaves every column's rows increasing: no sort needed. */
    heat_system s;
    memset(&s, 0, sizeof s);
    s.m = m;
    s.nb = nb;
    size_t nnz_off = 0;
    for (uint32_t e = 0; e < w.edge_count; e++)
        if (w.keep[e] && w.row[w.edges[e].a] >= 0) nnz_off++;
    if (nnz_off + m > UINT32_MAX) {
        free_work(al, &w, n, nb, ncomp);
        return mareyi_fail(ctx->error, MAREY_ERROR_LIMIT, "heat matrix has more than 2^32 entries");
    }
    s.nnz = (uint32_t)(nnz_off + m);
    size_t mb = (size_t)m * nb;
    s.col_start = marey_alloc(al, ((size_t)m + 1) * sizeof *s.col_start);
    s.row_index = marey_alloc(al, (size_t)s.nnz * sizeof *s.row_index);
    s.values = marey_alloc(al, (size_t)s.nnz * sizeof *s.values);
    s.b = marey_alloc(al, mb * sizeof *s.b);
    s.x = marey_alloc(al, mb * sizeof *s.x);
    if (!s.col_start || !s.row_index || !s.values || !s.b || !s.x) {
        free_system(al, &s);
        free_work(al, &w, n, nb, ncomp);
        return mareyi_fail(ctx->error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (heat matrix)");
    }
    memset(s.b, 0, mb * sizeof *s.b);
    /* Column lengths: 1 (the diagonal) + the edges to later unknowns. */
    for (uint32_t j = 0; j <= m; j++) s.col_start[j] = j < m ? 1 : 0;
    for (uint32_t e = 0; e < w.edge_count; e++)
        if (w.keep[e] && w.row[w.edges[e].a] >= 0) s.col_start[w.row[w.edges[e].a]]++;
    uint32_t acc = 0;
    for (uint32_t j = 0; j <= m; j++) {
        uint32_t len = s.col_start[j];
        s.col_start[j] = acc;
        acc += len;
    }
    /* H_jj = k c / d²; d is floored at 1e-4 of the mesh size so that a vertex lying on a
     * bone gives a large but finite diagonal (it then keeps pⁱ to ~1e-8). The diagonal
     * entry of column j, first in it, is A_jj H_jj + Σ of its edges' weights. */
    double dfloor = 1e-4 * (ctx->scale > 0 ? ctx->scale : 1.0);
    for (uint32_t v = 0; v < n; v++) {
        int32_t j = w.row[v];
        if (j < 0) continue;
        double h = 0;
        if (w.nearest[v] >= 0) {
            uint32_t k = 0;
            for (uint32_t b = 0; b < nb; b++) k += w.p[(size_t)v * nb + b] > 0;
            double d = fmax((double)w.nearest[v], dfloor);
            h = (double)k * ctx->opt.heat_c / (d * d);
        }
        double ah = w.area[v] * h;
        uint32_t at = s.col_start[j];
        s.row_index[at] = (uint32_t)j;
        s.values[at] = ah;
        if (ah > 0)
            for (uint32_t b = 0; b < nb; b++)
                s.b[(size_t)b * m + (uint32_t)j] = ah * w.p[(size_t)v * nb + b];
    }
    /* cursor: the next free slot of each column, reusing w.comp (no longer needed) when it
     * is long enough, which it always is (m <= n). */
    uint32_t *cursor = w.comp;
    for (uint32_t j = 0; j < m; j++) cursor[j] = s.col_start[j] + 1;
    for (uint32_t e = 0; e < w.edge_count; e++) {
        if (!w.keep[e]) continue;
        int32_t ja = w.row[w.edges[e].a], jb = w.row[w.edges[e].b];
        if (ja < 0 || jb < 0) continue;
        uint32_t at = cursor[ja]++;
        s.row_index[at] = (uint32_t)jb;
        s.values[at] = -w.ew[e];
        s.values[s.col_start[ja]] += w.ew[e];
        s.values[s.col_start[jb]] += w.ew[e];
    }
    rep->seconds_factor = t_factor + (mareyi_weights_now() - t1);

    double t2 = mareyi_weights_now();
    marey_sparse_spd A = {m, s.nnz, s.col_start, s.row_index, s.values};
    if (ctx->opt.heat_solver) {
        void *user = ctx->opt.heat_solver_user ? ctx->opt.heat_solver_user : (void *)ctx->allocator;
        r = ctx->opt.heat_solver(user, &A, s.b, nb, s.x, ctx->error);
    } else {
        mareyi_pcg_stats st;
        r = mareyi_sparse_spd_pcg(&A, s.b, nb, s.x, ctx->allocator, ctx->opt.thread_count, &st,
                                  ctx->error);
        rep->solver_iterations = st.iterations;
        rep->solver_residual = st.residual;
    }
    if (r == MAREY_OK) {
        for (uint32_t v = 0; v < n; v++) {
            int32_t j = w.row[v];
            if (j < 0) continue;
            float *out = dense + (size_t)v * nb;
            for (uint32_t b = 0; b < nb; b++) {
                double x = s.x[(size_t)b * m + (uint32_t)j];
                /* NaN (a solver's garbage) becomes 0, the clamp of the maximum principle */
                out[b] = (float)(x > 0 ? (x < 1 ? x : 1) : 0);
            }
        }
    }
    rep->seconds_solve = mareyi_weights_now() - t2;
    free_system(al, &s);
    free_work(al, &w, n, nb, ncomp);
    return r;
}
