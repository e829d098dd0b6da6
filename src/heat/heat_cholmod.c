/* marey_heat_cholmod_solve: the bone heat system (marey/weights.h) by a sparse Cholesky
 * factorisation, CHOLMOD's supernodal LLᵀ, factored once and solved for every bone. */
#include "internal.h"

#include "marey/heat.h"

#include <cholmod.h>
#include <limits.h>
#include <string.h>

marey_result marey_heat_cholmod_solve(void *user, const marey_sparse_spd *A, const double *B,
                                      uint32_t rhs_count, double *X, marey_error *error)
{
    (void)user; /* see marey/heat.h: nothing of marey's own is allocated here */
    if (!A || (rhs_count && (!B || !X)))
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "sparse solve: NULL matrix or vectors");
    if (!A->n || !rhs_count) return MAREY_OK;
    if (!A->col_start || !A->row_index || !A->values)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "sparse matrix: NULL arrays");
    /* CHOLMOD's int interface: 32-bit signed indices. */
    if (A->n > INT_MAX || A->nnz > INT_MAX)
        return mareyi_fail(error, MAREY_ERROR_LIMIT, "sparse matrix too large for CHOLMOD's int "
                           "interface (n = %u, nnz = %u)", A->n, A->nnz);
    cholmod_common cc;
    cholmod_start(&cc);
    cc.print = 0; /* the library never prints: CHOLMOD reports through cc.status only */
    /* The caller's arrays as a CHOLMOD matrix, without a copy: lower triangle (stype −1),
     * sorted and packed columns. uint32_t and int may alias (C11 6.5 §7) and every index is
     * below INT_MAX, checked above. CHOLMOD only reads A and B. */
    cholmod_sparse As;
    memset(&As, 0, sizeof As);
    As.nrow = As.ncol = A->n;
    As.nzmax = A->nnz;
    As.p = (void *)A->col_start;
    As.i = (void *)A->row_index;
    As.x = (void *)A->values;
    As.stype = -1;
    As.itype = CHOLMOD_INT;
    As.xtype = CHOLMOD_REAL;
    As.dtype = CHOLMOD_DOUBLE;
    As.sorted = 1;
    As.packed = 1;
    cholmod_dense Bs;
    memset(&Bs, 0, sizeof Bs);
    Bs.nrow = A->n;
    Bs.ncol = rhs_count;
    Bs.nzmax = (size_t)A->n * rhs_count;
    Bs.d = A->n;
    Bs.x = (void *)B;
    Bs.xtype = CHOLMOD_REAL;
    Bs.dtype = CHOLMOD_DOUBLE;
    /* AMD alone: CHOLMOD's default also tries METIS when AMD's fill looks high, which on
     * mesh Laplacians saves ~20% of the factor's entries but costs more in the analysis
     * than it saves in the factorisation (measured at 20k and 100k vertices: AMD 0.035 s
     * and 0.28 s of factorisation with 0.005 s and 0.027 s of analysis; METIS 0.06 s and
     * 0.36 s of analysis alone). */
    cc.nmethods = 1;
    cc.method[0].ordering = CHOLMOD_AMD;
    cholmod_factor *L = cholmod_analyze(&As, &cc);
    int ok = L && cholmod_factorize(&As, L, &cc);
    bool not_posdef = L && cc.status == CHOLMOD_NOT_POSDEF;
    if (ok && !not_posdef && !L->is_super && !L->is_ll) {
        /* On small systems CHOLMOD picks a simplicial LDLᵀ, which goes through an
         * indefinite matrix without complaint: positive definite iff every D_jj > 0 (the
         * first entry of column j of the factor). */
        const int *Lp = L->p;
        const double *Lx = L->x;
        for (size_t j = 0; j < L->n && !not_posdef; j++) not_posdef = !(Lx[Lp[j]] > 0);
    }
    cholmod_dense *Xs = ok && !not_posdef ? cholmod_solve(CHOLMOD_A, L, &Bs, &cc) : NULL;
    if (Xs) memcpy(X, Xs->x, (size_t)A->n * rhs_count * sizeof *X);
    int status = cc.status;
    bool solved = Xs != NULL;
    cholmod_free_dense(&Xs, &cc);
    cholmod_free_factor(&L, &cc);
    cholmod_finish(&cc);
    if (not_posdef)
        return mareyi_fail(error, MAREY_ERROR_NOT_CONVERGED,
                           "heat matrix is not positive definite (CHOLMOD)");
    if (!ok || !solved)
        return mareyi_fail(error, status == CHOLMOD_OUT_OF_MEMORY ? MAREY_ERROR_OUT_OF_MEMORY
                                                                   : MAREY_ERROR_INVALID_DATA,
                           "CHOLMOD failed (status %d)", status);
    return MAREY_OK;
}
