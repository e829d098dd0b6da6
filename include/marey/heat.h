/* marey/heat.h — bone heat solved by CHOLMOD (tier marey-heat: links libcholmod).
 *
 * marey-core computes bone heat weights (marey/weights.h, MAREY_WEIGHTS_METHOD_HEAT) with
 * its own solver, preconditioned conjugate gradients. This tier adds a sparse Cholesky
 * solver for the same system, faster on large meshes and with many bones (one
 * factorisation, then two triangular solves per bone; docs/weights.md has the figures):
 *
 *   marey_weights_options opt = {0};
 *   opt.method = MAREY_WEIGHTS_METHOD_HEAT;
 *   opt.heat_solver = marey_heat_cholmod_solve;
 *
 * Memory: CHOLMOD takes its memory from SuiteSparse_config's malloc/calloc/realloc/free.
 * Since SuiteSparse 4.3 those are process-wide function pointers, no longer fields of
 * cholmod_common, with no user pointer and a free without the size that marey_free needs,
 * so they cannot be routed to one call's marey_allocator without changing every other
 * SuiteSparse user in the process; marey leaves them as the application set them. The
 * function allocates nothing of marey's own: it hands CHOLMOD the caller's matrix and
 * right-hand sides without copying them. `user` (the options' allocator when
 * heat_solver_user is NULL) is therefore unused.
 *
 * Thread-safe: every call has its own cholmod_common. Never prints (cholmod_common.print
 * is 0). */
#ifndef MAREY_HEAT_H
#define MAREY_HEAT_H

#include "marey/core.h"
#include "marey/weights.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A marey_sparse_spd_solve_fn: factors A (AMD ordering, supernodal Cholesky) and solves
 * for the rhs_count columns of B into X. Fails with INVALID_ARGUMENT for NULL arrays,
 * LIMIT past CHOLMOD's int indices (2^31 − 1 rows or entries), NOT_CONVERGED when A is
 * not positive definite, OUT_OF_MEMORY when CHOLMOD's allocations fail. */
MAREY_API marey_result marey_heat_cholmod_solve(void *user, const marey_sparse_spd *A,
                                                const double *B, uint32_t rhs_count, double *X,
                                                marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_HEAT_H */
