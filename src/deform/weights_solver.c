/* The built-in solver for bone heat: conjugate gradients (Hestenes & Stiefel 1952)
 * preconditioned by an incomplete Cholesky factorisation with no fill, IC(0) (Meijerink &
 * van der Vorst 1977), one right-hand side per thread slot. See marey/weights.h for the
 * matrix layout and the stopping rule. */
#include "internal.h"
#include "weights_internal.h"

#include <float.h>
#include <math.h>
#include <string.h>

/* Checks the layout marey/weights.h promises: columns in order, each starting with its
 * positive diagonal, rows strictly increasing below it. O(nnz), against an O(nnz) cost
 * per iteration of the solve. */
static marey_result check_matrix(const marey_sparse_spd *A, marey_error *error)
{
    if (!A->col_start || (A->nnz && (!A->row_index || !A->values)))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "sparse matrix: NULL arrays");
    if (A->col_start[0] != 0 || A->col_start[A->n] != A->nnz)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "sparse matrix: col_start must run from 0 to nnz (%u)", A->nnz);
    for (uint32_t j = 0; j < A->n; j++) {
        uint32_t p0 = A->col_start[j], p1 = A->col_start[j + 1];
        if (p1 <= p0 || p1 > A->nnz || A->row_index[p0] != j)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                               "sparse matrix: column %u does not start with its diagonal", j);
        if (!(A->values[p0] > 0) || !isfinite(A->values[p0]))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "sparse matrix: diagonal %u is not positive (%g): not positive definite",
                               j, A->values[p0]);
        for (uint32_t p = p0 + 1; p < p1; p++)
            if (A->row_index[p] <= A->row_index[p - 1] || A->row_index[p] >= A->n ||
                !isfinite(A->values[p]))
                return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                                   "sparse matrix: column %u: rows must increase below the "
                                   "diagonal and stay under n = %u (entry %u)", j, A->n, p);
    }
    return MAREY_OK;
}

/* IC(0), right-looking: L has the pattern of A's lower triangle; for each column k,
 * L_kk = √a_kk, L_ik = a_ik / L_kk, then a_ij −= L_ik L_jk for every (i, j), i ≥ j > k, that
 * is in the pattern (the rest is the dropped fill). Both columns are sorted, so the
 * update of column j is a merge. For an M-matrix (non-positive off-diagonals, positive
 * definite), which the clamped cotangent Laplacian plus A H is, every pivot stays positive
 * (Meijerink & van der Vorst 1977, thm. 2.4); for other matrices false on breakdown. */
static bool ic0_factor(const marey_sparse_spd *A, double *Lx)
{
    const uint32_t *cs = A->col_start, *ri = A->row_index;
    memcpy(Lx, A->values, (size_t)A->nnz * sizeof *Lx);
    for (uint32_t k = 0; k < A->n; k++) {
        uint32_t p0 = cs[k], p1 = cs[k + 1];
        if (!(Lx[p0] > 0)) return false;
        double d = sqrt(Lx[p0]);
        Lx[p0] = d;
        for (uint32_t p = p0 + 1; p < p1; p++) Lx[p] /= d;
        for (uint32_t p = p0 + 1; p < p1; p++) {
            uint32_t j = ri[p];
            double ljk = Lx[p];
            uint32_t r = cs[j], rend = cs[j + 1];
            for (uint32_t q = p; q < p1; q++) {
                uint32_t i = ri[q];
                while (r < rend && ri[r] < i) r++;
                if (r == rend) break;
                if (ri[r] == i) Lx[r] -= Lx[q] * ljk;
            }
        }
    }
    return true;
}

typedef struct pcg_job {
    const marey_sparse_spd *A;
    const double *B;
    double *X;
    uint32_t rhs_count, slots;
    const double *Lx;      /* IC(0) factor, or NULL: Jacobi with inv_diag */
    const double *inv_diag;
    double *scratch;       /* slots × 4n */
    double tol;
    uint32_t max_iterations;
    /* per slot */
    uint32_t *iterations;
    double *residual;
    uint8_t *failed;       /* 1: no convergence, 2: breakdown (not positive definite) */
} pcg_job;

/* q = A x from the lower triangle: each off-diagonal a_ij adds to rows i and j. */
static void spmv(const marey_sparse_spd *A, const double *x, double *q)
{
    const uint32_t *cs = A->col_start, *ri = A->row_index;
    const double *v = A->values;
    memset(q, 0, (size_t)A->n * sizeof *q);
    for (uint32_t j = 0; j < A->n; j++) {
        double xj = x[j], qj = v[cs[j]] * xj;
        for (uint32_t p = cs[j] + 1; p < cs[j + 1]; p++) {
            uint32_t i = ri[p];
            q[i] += v[p] * xj;
            qj += v[p] * x[i];
        }
        q[j] += qj;
    }
}

/* z = M⁻¹ r: L y = r (by columns), then Lᵀ z = y (by rows of Lᵀ, i.e. columns of L). */
static void precondition(const pcg_job *job, const double *r, double *z)
{
    const marey_sparse_spd *A = job->A;
    uint32_t n = A->n;
    if (!job->Lx) {
        for (uint32_t i = 0; i < n; i++) z[i] = r[i] * job->inv_diag[i];
        return;
    }
    const uint32_t *cs = A->col_start, *ri = A->row_index;
    const double *L = job->Lx;
    memcpy(z, r, (size_t)n * sizeof *z);
    for (uint32_t j = 0; j < n; j++) {
        double yj = z[j] / L[cs[j]];
        z[j] = yj;
        for (uint32_t p = cs[j] + 1; p < cs[j + 1]; p++) z[ri[p]] -= L[p] * yj;
    }
    for (uint32_t j = n; j-- > 0;) {
        double s = z[j];
        for (uint32_t p = cs[j] + 1; p < cs[j + 1]; p++) s -= L[p] * z[ri[p]];
        z[j] = s / L[cs[j]];
    }
}

static double dot(const double *a, const double *b, uint32_t n)
{
    double s = 0;
    for (uint32_t i = 0; i < n; i++) s += a[i] * b[i];
    return s;
}

static void pcg_slots(void *user, uint32_t begin, uint32_t end)
{
    pcg_job *job = user;
    uint32_t n = job->A->n;
    for (uint32_t slot = begin; slot < end; slot++) {
        double *r = job->scratch + (size_t)slot * 4 * n, *z = r + n, *p = z + n, *q = p + n;
        for (uint32_t c = slot; c < job->rhs_count; c += job->slots) {
            const double *b = job->B + (size_t)c * n;
            double *x = job->X + (size_t)c * n;
            memset(x, 0, (size_t)n * sizeof *x);
            double bnorm = sqrt(dot(b, b, n));
            if (!(bnorm > 0)) continue; /* x = 0 solves A x = 0 exactly */
            memcpy(r, b, (size_t)n * sizeof *r);
            precondition(job, r, z);
            memcpy(p, z, (size_t)n * sizeof *p);
            double rz = dot(r, z, n), rel = 1;
            uint32_t it = 0;
            bool done = false;
            while (it < job->max_iterations) {
                it++;
                spmv(job->A, p, q);
                double pq = dot(p, q, n);
                if (!(pq > 0)) {
                    /* pᵀ A p ≤ 0 for p ≠ 0: A is not positive definite */
                    job->failed[slot] = 2;
                    break;
                }
                double alpha = rz / pq, rr = 0;
                for (uint32_t i = 0; i < n; i++) {
                    x[i] += alpha * p[i];
                    r[i] -= alpha * q[i];
                    rr += r[i] * r[i];
                }
                rel = sqrt(rr) / bnorm;
                if (rel <= job->tol) {
                    done = true;
                    break;
                }
                precondition(job, r, z);
                double rz1 = dot(r, z, n), beta = rz1 / rz;
                rz = rz1;
                for (uint32_t i = 0; i < n; i++) p[i] = z[i] + beta * p[i];
            }
            if (it > job->iterations[slot]) job->iterations[slot] = it;
            if (rel > job->residual[slot]) job->residual[slot] = rel;
            if (!done && !job->failed[slot]) job->failed[slot] = 1;
            if (job->failed[slot]) break;
        }
    }
}

double mareyi_pcg_tolerance(uint32_t n)
{
    /* Rounding floor: a residual computed in double carries an error of about ε |A| |x| per
     * row, and n such independent errors add up to ~ε √n relative in the 2-norm. Below
     * it, CG's recursively updated residual keeps falling but the true one stalls
     * (Greenbaum 1997, §7.3), so further iterations buy nothing. 2^6 above the floor
     * (2.0e-12 at n = 20k, 6.4e-11 at 10^6) costs ~10% more iterations than 2^10 and
     * brings the weights to CHOLMOD's within float rounding (measured: ≤ 1.8e-7 on the
     * test fixtures, against 1.1e-6 at 2^10). */
    return 64.0 * DBL_EPSILON * sqrt((double)(n ? n : 1));
}

uint32_t mareyi_pcg_max_iterations(uint32_t n)
{
    /* Exact CG ends within n steps. On a surface mesh the iterations grow like the square
     * root of the condition number, ~ the mesh's resolution across the distance to the
     * bones, ~√n for a mesh refined uniformly; 20 √n + 500 is several times what the
     * fixtures take (docs/weights.md), so reaching it means a system CG cannot handle. */
    double cap = 20.0 * sqrt((double)n) + 500.0;
    return cap < (double)n + 10 ? (uint32_t)cap : n + 10;
}

marey_result mareyi_sparse_spd_pcg(const marey_sparse_spd *A, const double *B, uint32_t rhs_count,
                                   double *X, const marey_allocator *al, uint32_t thread_count,
                                   mareyi_pcg_stats *stats, marey_error *error)
{
    if (stats) memset(stats, 0, sizeof *stats);
    if (!A || (rhs_count && (!B || !X)))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "sparse solve: NULL matrix or vectors");
    if (!A->n || !rhs_count) return MAREY_OK;
    marey_result r = check_matrix(A, error);
    if (r != MAREY_OK) return r;
    uint32_t n = A->n;
    uint32_t slots = thread_count ? thread_count : 1;
    if (slots > rhs_count) slots = rhs_count;
    if (slots > 64) slots = 64;
    size_t scratch_n = (size_t)slots * 4 * n;
    double *scratch = marey_alloc(al, scratch_n * sizeof *scratch);
    double *Lx = marey_alloc(al, (size_t)A->nnz * sizeof *Lx);
    double *inv_diag = NULL;
    uint32_t iterations[64] = {0};
    double residual[64] = {0};
    uint8_t failed[64] = {0};
    if (!scratch || !Lx) {
        r = mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (sparse solve, n = %u)", n);
        goto done;
    }
    pcg_job job = {A, B, X, rhs_count, slots, Lx, NULL, scratch, mareyi_pcg_tolerance(n),
                   mareyi_pcg_max_iterations(n), iterations, residual, failed};
    if (!ic0_factor(A, Lx)) {
        /* A non-M-matrix can break IC(0) down; Jacobi always exists for a positive diagonal. */
        inv_diag = Lx; /* nnz >= n: reuse */
        for (uint32_t j = 0; j < n; j++) inv_diag[j] = 1.0 / A->values[A->col_start[j]];
        job.Lx = NULL;
        job.inv_diag = inv_diag;
        if (stats) stats->jacobi = true;
    }
    mareyi_parallel_for(slots, slots, pcg_slots, &job);
    uint32_t it = 0;
    double res = 0;
    int fail = 0;
    for (uint32_t s = 0; s < slots; s++) {
        if (iterations[s] > it) it = iterations[s];
        if (residual[s] > res) res = residual[s];
        if (failed[s] > fail) fail = failed[s];
    }
    if (stats) {
        stats->iterations = it;
        stats->residual = res;
    }
    if (fail == 2)
        r = mareyi_fail(error, MAREY_ERROR_NOT_CONVERGED,
                        "conjugate gradients broke down: the matrix is not positive definite");
    else if (fail == 1)
        r = mareyi_fail(error, MAREY_ERROR_NOT_CONVERGED,
                        "conjugate gradients: relative residual %.3g after %u iterations, above "
                        "the tolerance %.3g (n = %u)", res, it, job.tol, n);
done:
    marey_free(al, scratch, scratch_n * sizeof *scratch);
    marey_free(al, Lx, (size_t)A->nnz * sizeof *Lx);
    return r;
}

marey_result marey_sparse_spd_solve_pcg(void *user, const marey_sparse_spd *A, const double *B,
                                        uint32_t rhs_count, double *X, marey_error *error)
{
    return mareyi_sparse_spd_pcg(A, B, rhs_count, X, (const marey_allocator *)user, 1, NULL, error);
}
