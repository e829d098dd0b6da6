/* Bone heat weights (Baran & Popović 2007, §4): (L + A H) wⁱ = A H pⁱ per bone, factored
 * once with CHOLMOD. Per-component fallbacks as marey/weights.h describes. */
#include "internal.h"
#include "weights_internal.h"

#include <float.h>
#include <math.h>
#include <string.h>
#include <suitesparse/cholmod.h>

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

static void euclid_vertex(const mareyi_weights_ctx *ctx, uint32_t v, float *row)
{
    uint32_t nb = ctx->bone_count;
    float dstack[256];
    /* Distances into the row itself first when there are many bones (no scratch needed). */
    float *d = nb <= 256 ? dstack : row;
    for (uint32_t b = 0; b < nb; b++) d[b] = mareyi_weights_bone_distance(ctx, v, b);
    if (d != row) {
        mareyi_weights_euclid_row(ctx, d, row);
        return;
    }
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
            mareyi_weights_nearest(ctx, false, v, v + 1, w.p, w.nearest);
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

    /* Unknowns: the vertices of solved components. */
    int32_t m = 0;
    for (uint32_t v = 0; v < n; v++) {
        if (w.comp_mode[w.comp[v]] == 2) {
            w.row[v] = -1;
            euclid_vertex(ctx, v, dense + (size_t)v * nb);
        } else {
            w.row[v] = m++;
        }
    }
    if (m == 0) {
        free_work(al, &w, n, nb, ncomp);
        rep->seconds_factor = t_factor + (mareyi_weights_now() - t1);
        return MAREY_OK;
    }

    /* Assemble the upper triangle of L + A H (CSC, stype 1): the edge (a, b), a < b, is
     * the entry (row[a], row[b]) of column row[b]; the diagonal, the largest row of its
     * column, comes last. */
    cholmod_common cc;
    cholmod_start(&cc);
    cc.print = 0;
    int nnz_off = 0;
    for (uint32_t e = 0; e < w.edge_count; e++)
        if (w.keep[e] && w.row[w.edges[e].a] >= 0) nnz_off++;
    cholmod_sparse *A = cholmod_allocate_sparse((size_t)m, (size_t)m, (size_t)(nnz_off + m), 1, 1, 1,
                                                CHOLMOD_REAL, &cc);
    cholmod_dense *B = cholmod_allocate_dense((size_t)m, nb, (size_t)m, CHOLMOD_REAL, &cc);
    double *diag = marey_alloc(al, (size_t)m * sizeof *diag);
    if (!A || !B || !diag) {
        cholmod_free_sparse(&A, &cc);
        cholmod_free_dense(&B, &cc);
        cholmod_finish(&cc);
        marey_free(al, diag, (size_t)m * sizeof *diag);
        free_work(al, &w, n, nb, ncomp);
        return mareyi_fail(ctx->error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (heat matrix)");
    }
    int *Ap = A->p, *Ai = A->i;
    double *Ax = A->x, *Bx = B->x;
    memset(Bx, 0, (size_t)m * nb * sizeof *Bx);
    /* H_jj = k c / d²; d is floored at 1e-4 of the mesh size so that a vertex lying on a
     * bone gives a large but finite diagonal (it then keeps pⁱ to ~1e-8). */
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
        diag[j] = ah;
        if (ah > 0)
            for (uint32_t b = 0; b < nb; b++)
                Bx[(size_t)b * m + j] = ah * w.p[(size_t)v * nb + b];
    }
    for (uint32_t e = 0; e < w.edge_count; e++) {
        if (!w.keep[e]) continue;
        int32_t ja = w.row[w.edges[e].a], jb = w.row[w.edges[e].b];
        if (ja < 0 || jb < 0) continue;
        diag[ja] += w.ew[e];
        diag[jb] += w.ew[e];
    }
    /* Column counts: off-diagonal entries (row min(ja, jb), column max). Row indices are
     * increasing in vertex order, which is the order of the unknowns. */
    memset(Ap, 0, ((size_t)m + 1) * sizeof *Ap);
    for (uint32_t e = 0; e < w.edge_count; e++) {
        if (!w.keep[e]) continue;
        int32_t jb = w.row[w.edges[e].b];
        if (jb >= 0 && w.row[w.edges[e].a] >= 0) Ap[jb + 1]++;
    }
    for (int32_t j = 0; j < m; j++) Ap[j + 1] += Ap[j] + 1; /* + the diagonal */
    /* Fill with a cursor per column, then sort each column's rows (columns are as short
     * as a vertex's valence, so insertion sort is the cheap choice). */
    int *cursor = marey_alloc(al, (size_t)m * sizeof *cursor);
    if (!cursor) {
        cholmod_free_sparse(&A, &cc);
        cholmod_free_dense(&B, &cc);
        cholmod_finish(&cc);
        marey_free(al, diag, (size_t)m * sizeof *diag);
        free_work(al, &w, n, nb, ncomp);
        return mareyi_fail(ctx->error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (heat matrix)");
    }
    for (int32_t j = 0; j < m; j++) cursor[j] = Ap[j];
    for (uint32_t e = 0; e < w.edge_count; e++) {
        if (!w.keep[e]) continue;
        int32_t ja = w.row[w.edges[e].a], jb = w.row[w.edges[e].b];
        if (ja < 0 || jb < 0) continue;
        int at = cursor[jb]++;
        Ai[at] = ja;
        Ax[at] = -w.ew[e];
    }
    for (int32_t j = 0; j < m; j++) {
        int at = cursor[j];
        Ai[at] = j;
        Ax[at] = diag[j];
        /* sort the off-diagonal part of the column by row */
        for (int i = Ap[j] + 1; i < at; i++) {
            int ri = Ai[i];
            double xi = Ax[i];
            int q = i;
            while (q > Ap[j] && Ai[q - 1] > ri) {
                Ai[q] = Ai[q - 1];
                Ax[q] = Ax[q - 1];
                q--;
            }
            Ai[q] = ri;
            Ax[q] = xi;
        }
    }
    marey_free(al, cursor, (size_t)m * sizeof *cursor);
    marey_free(al, diag, (size_t)m * sizeof *diag);

    /* AMD alone: CHOLMOD's default also tries METIS when AMD's fill looks high, which on
     * mesh Laplacians saves ~20% of the factor's entries but costs more in the analysis
     * than it saves in the factorisation (measured at 20k and 100k vertices: AMD 0.035 s
     * and 0.28 s of factorisation with 0.005 s and 0.027 s of analysis; METIS 0.06 s and
     * 0.36 s of analysis alone). */
    cc.nmethods = 1;
    cc.method[0].ordering = CHOLMOD_AMD;
    cholmod_factor *L = cholmod_analyze(A, &cc);
    int ok = L && cholmod_factorize(A, L, &cc);
    bool not_posdef = L && cc.status == CHOLMOD_NOT_POSDEF;
    rep->seconds_factor = t_factor + (mareyi_weights_now() - t1);
    double t2 = mareyi_weights_now();
    cholmod_dense *X = ok && !not_posdef ? cholmod_solve(CHOLMOD_A, L, B, &cc) : NULL;
    if (X) {
        const double *Xx = X->x;
        for (uint32_t v = 0; v < n; v++) {
            int32_t j = w.row[v];
            if (j < 0) continue;
            float *out = dense + (size_t)v * nb;
            for (uint32_t b = 0; b < nb; b++) {
                double x = Xx[(size_t)b * m + j];
                out[b] = (float)(x < 0 ? 0 : x > 1 ? 1 : x);
            }
        }
    }
    rep->seconds_solve = mareyi_weights_now() - t2;
    bool solved = X != NULL;
    cholmod_free_dense(&X, &cc);
    cholmod_free_factor(&L, &cc);
    cholmod_free_sparse(&A, &cc);
    cholmod_free_dense(&B, &cc);
    cholmod_finish(&cc);
    free_work(al, &w, n, nb, ncomp);
    if (not_posdef)
        return mareyi_fail(ctx->error, MAREY_ERROR_NOT_CONVERGED,
                           "heat matrix is not positive definite (CHOLMOD)");
    if (!ok || !solved)
        return mareyi_fail(ctx->error, MAREY_ERROR_OUT_OF_MEMORY,
                           "CHOLMOD failed (status %d)", cc.status);
    return MAREY_OK;
}
