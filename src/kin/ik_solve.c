/* The Jacobian solvers of marey_ik_solve: the lecture's pseudo-inverse, damped least
 * squares (Levenberg–Marquardt), selectively damped least squares, all with Baxter's
 * joint-limit loop, and the random restarts that make them find solutions from anywhere.
 *
 * Notation: J is the weighted Jacobian (rows scaled by √weight, orientation rows also by
 * the orientation weight, a length), e the weighted error, E = ½|e|², n joints, m rows. */
#include "ik_internal.h"

#include <stdint.h>

#define ALIGN_UP(x) (((x) + 15u) & ~(size_t)15u)

typedef enum attempt_end {
    END_CONVERGED = 0,
    END_STATIONARY, /* no direction lowers the error within the limits: a local minimum */
    END_STALLED,    /* the error stopped falling fast enough to be worth more iterations */
    END_ITERATIONS
} attempt_end;

static size_t layout(uint32_t n, uint32_t E, mareyi_ik_ctx *c, uint8_t *base)
{
    uint32_t M = MAREYI_IK_ROWS_PER_EFFECTOR * E;
    uint32_t K = M > n ? M : n;
    size_t off = 0;
#define CARVE(field, type, count)                                                              \
    do {                                                                                       \
        if (c) c->field = (type *)(void *)(base + off);                                        \
        off = ALIGN_UP(off + sizeof(type) * (size_t)(count));                                  \
    } while (0)
    CARVE(frames, marey_ik_frame, n);
    CARVE(jac, double, (size_t)M * n);
    CARVE(err, double, M);
    CARVE(row_w, double, M);
    CARVE(gram, double, 2 * (size_t)K * K);
    CARVE(tmp, double, 5 * (size_t)K + 5 * (size_t)n + 8);
    CARVE(dq, double, n);
    CARVE(q_try, double, n);
    CARVE(q_best, double, n);
    CARVE(q_start, double, n);
    CARVE(z, double, n);
    CARVE(svd_v, double, (size_t)n * n);
    CARVE(svd_s, double, n);
    CARVE(aux, double, 8 * ((size_t)n + 2));
    CARVE(active, uint8_t, n);
#undef CARVE
    return off;
}

/* The workspace also carries n doubles for marey_ik_solve_pose's q, and the SDLS copy of
 * J (m × n) in front of everything. */
size_t marey_ik_workspace_size(const marey_ik_problem *p, const marey_ik_options *o)
{
    if (MAREYI_OPTIONS_DIRTY(o)) return 0;
    if (!p || !p->joint_count) return 0;
    uint32_t n = p->joint_count, E = p->effector_count ? p->effector_count : 1;
    size_t extra = ALIGN_UP(sizeof(double) * n) +
                   ALIGN_UP(sizeof(double) * (size_t)MAREYI_IK_ROWS_PER_EFFECTOR * E * n);
    return layout(n, E, NULL, NULL) + extra + 16;
}

/* Carves the context from the workspace (after the q and SDLS areas). */
static double *carve(mareyi_ik_ctx *c, const marey_ik_problem *p, void *ws)
{
    uint32_t n = p->joint_count, E = p->effector_count;
    uint8_t *b = (uint8_t *)(((uintptr_t)ws + 15u) & ~(uintptr_t)15u);
    b += ALIGN_UP(sizeof(double) * n);
    double *sdls_u = (double *)(void *)b;
    b += ALIGN_UP(sizeof(double) * (size_t)MAREYI_IK_ROWS_PER_EFFECTOR * E * n);
    layout(n, E, c, b);
    return sdls_u;
}

double *mareyi_ik_workspace_q(void *ws)
{
    return (double *)(void *)(((uintptr_t)ws + 15u) & ~(uintptr_t)15u);
}

/* ---- one step over the active joints --------------------------------------------------- */

typedef enum step_kind { STEP_PINV, STEP_DLS, STEP_SDLS } step_kind;

typedef struct step_params {
    step_kind kind;
    double lambda;   /* damping (L² units) */
    double ns_gain;  /* null-space pull, 0: off */
    const double *rest;
    double *sdls_u;  /* m × n scratch */
} step_params;

/* Free step over the active columns for the residual r (length m): dq[idx] for the
 * active indices, others untouched. Returns false when the system is singular and could
 * not be solved even with the fallback damping. */
static bool free_step(mareyi_ik_ctx *c, const step_params *sp, const uint32_t *idx, uint32_t na,
                      const double *r, const double *q)
{
    uint32_t n = c->n, m = c->m;
    const double *J = c->jac;
    double *G = c->gram, *y = c->tmp, *rr = c->tmp + (m > n ? m : n);
    if (sp->kind == STEP_SDLS) {
        /* Buss & Kim 2005. One-sided Jacobi SVD of J_A (m × na): rotate column pairs until
         * they are orthogonal; then J_A V = U Σ with σ_j the column norms. */
        double *U = sp->sdls_u, *V = c->svd_v, *S = c->svd_s;
        for (uint32_t i = 0; i < m; i++)
            for (uint32_t a = 0; a < na; a++) U[i * na + a] = J[i * n + idx[a]];
        for (uint32_t a = 0; a < na; a++)
            for (uint32_t b = 0; b < na; b++) V[a * na + b] = a == b ? 1.0 : 0.0;
        for (int sweep = 0; sweep < 30; sweep++) {
            double off = 0;
            for (uint32_t a = 0; a + 1 < na; a++)
                for (uint32_t b = a + 1; b < na; b++) {
                    double al = 0, be = 0, ga = 0;
                    for (uint32_t i = 0; i < m; i++) {
                        double ua = U[i * na + a], ub = U[i * na + b];
                        al += ua * ua, be += ub * ub, ga += ua * ub;
                    }
                    /* Converged pair: |γ| below 1e-15 √(αβ) (double precision). */
                    if (fabs(ga) <= 1e-15 * sqrt(al * be) || ga == 0) continue;
                    off = fmax(off, fabs(ga) / sqrt(al * be));
                    double zeta = (be - al) / (2 * ga);
                    double t = (zeta >= 0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1 + zeta * zeta));
                    double cs = 1 / sqrt(1 + t * t), sn = cs * t;
                    for (uint32_t i = 0; i < m; i++) {
                        double ua = U[i * na + a], ub = U[i * na + b];
                        U[i * na + a] = cs * ua - sn * ub, U[i * na + b] = sn * ua + cs * ub;
                    }
                    for (uint32_t i = 0; i < na; i++) {
                        double va = V[i * na + a], vb = V[i * na + b];
                        V[i * na + a] = cs * va - sn * vb, V[i * na + b] = sn * va + cs * vb;
                    }
                }
            if (off < 1e-15) break;
        }
        double smax = 0;
        for (uint32_t a = 0; a < na; a++) {
            double s = 0;
            for (uint32_t i = 0; i < m; i++) s += U[i * na + a] * U[i * na + a];
            S[a] = sqrt(s);
            smax = fmax(smax, S[a]);
        }
        /* ρ_k = Σ_blocks ‖J block of column k‖: how fast joint k moves the effectors. */
        double *rho = rr;
        for (uint32_t a = 0; a < na; a++) {
            double s = 0;
            for (uint32_t blk = 0; blk + 3 <= m; blk += 3) {
                double v0 = J[blk * n + idx[a]], v1 = J[(blk + 1) * n + idx[a]],
                       v2 = J[(blk + 2) * n + idx[a]];
                s += sqrt(v0 * v0 + v1 * v1 + v2 * v2);
            }
            rho[a] = s;
        }
        double gmax = c->max_step;
        double *acc = y;
        for (uint32_t a = 0; a < na; a++) acc[a] = 0;
        for (uint32_t j = 0; j < na; j++) {
            /* Directions below 1e-12 σ_max are numerically null. */
            if (!(S[j] > 1e-12 * smax)) continue;
            double inv = 1.0 / S[j], alpha = 0, N = 0, Mv = 0;
            for (uint32_t i = 0; i < m; i++) alpha += U[i * na + j] * inv * r[i];
            for (uint32_t blk = 0; blk + 3 <= m; blk += 3) {
                double u0 = U[blk * na + j] * inv, u1 = U[(blk + 1) * na + j] * inv,
                       u2 = U[(blk + 2) * na + j] * inv;
                N += sqrt(u0 * u0 + u1 * u1 + u2 * u2);
            }
            for (uint32_t a = 0; a < na; a++) Mv += fabs(V[a * na + j]) * rho[a];
            Mv *= inv;
            double gamma = (Mv > N ? N / Mv : 1.0) * gmax;
            double pmax = 0;
            for (uint32_t a = 0; a < na; a++) pmax = fmax(pmax, fabs(inv * alpha * V[a * na + j]));
            double sc = pmax > gamma ? gamma / pmax : 1.0;
            for (uint32_t a = 0; a < na; a++) acc[a] += sc * inv * alpha * V[a * na + j];
        }
        for (uint32_t a = 0; a < na; a++) c->dq[idx[a]] = acc[a];
        return true;
    }
    double lambda = sp->kind == STEP_DLS ? sp->lambda : 0.0;
    /* J_A, the active columns, copied contiguous (m × na) so the products below run over
     * plain rows. */
    double *A = sp->sdls_u;
    for (uint32_t i = 0; i < m; i++)
        for (uint32_t a = 0; a < na; a++) A[i * na + a] = J[i * n + idx[a]];
    if (m <= na) {
        /* Right inverse: (J Jᵀ + λI) y = r, Λ = Jᵀ y + z, where z is the null-space pull
         * k (rest − q) projected by I − J⁺J with the undamped J⁺ (the damped one would
         * leak part of the pull into the task and fight convergence). */
        double *z = c->z;
        for (uint32_t a = 0; a < na; a++) {
            uint32_t k = idx[a];
            z[a] = sp->ns_gain > 0 ? sp->ns_gain * (sp->rest[k] - q[k]) : 0.0;
        }
        double tr = 0;
        for (uint32_t i = 0; i < m; i++)
            for (uint32_t j = 0; j <= i; j++) {
                const double *ai = &A[i * na], *aj = &A[j * na];
                double s = 0;
                for (uint32_t a = 0; a < na; a++) s += ai[a] * aj[a];
                G[i * m + j] = G[j * m + i] = s;
            }
        for (uint32_t i = 0; i < m; i++) tr += G[i * m + i];
        if (!(tr > 0)) return false;
        double *L = G + (size_t)m * m;
        if (sp->ns_gain > 0) {
            /* 1e-12 of the trace: the smallest regularisation that keeps Cholesky going
             * at a singular pose. */
            memcpy(L, G, sizeof(double) * m * m);
            for (uint32_t i = 0; i < m; i++) L[i * m + i] += 1e-12 * tr;
            if (mareyi_ik_cholesky(L, m)) {
                for (uint32_t i = 0; i < m; i++) {
                    double s = 0;
                    for (uint32_t a = 0; a < na; a++) s += A[i * na + a] * z[a];
                    y[i] = s;
                }
                mareyi_ik_cholesky_solve(L, m, y);
                for (uint32_t a = 0; a < na; a++) {
                    double s = 0;
                    for (uint32_t i = 0; i < m; i++) s += A[i * na + a] * y[i];
                    z[a] -= s;
                }
            } else {
                for (uint32_t a = 0; a < na; a++) z[a] = 0;
            }
        }
        memcpy(rr, r, sizeof(double) * m);
        for (int attempt = 0; attempt < 2; attempt++) {
            /* The fallback: a rank-deficient J Jᵀ (a singular pose) gets 1e-9 of its trace
             * as damping, enough for Cholesky, too little to matter elsewhere; the step
             * cap then bounds the step along the lost direction. */
            double lam = attempt ? fmax(lambda, 1e-9 * tr) : lambda;
            memcpy(L, G, sizeof(double) * m * m);
            for (uint32_t i = 0; i < m; i++) L[i * m + i] += lam;
            if (!mareyi_ik_cholesky(L, m)) continue;
            memcpy(y, rr, sizeof(double) * m);
            mareyi_ik_cholesky_solve(L, m, y);
            for (uint32_t a = 0; a < na; a++) {
                double s = z[a];
                for (uint32_t i = 0; i < m; i++) s += A[i * na + a] * y[i];
                c->dq[idx[a]] = s;
            }
            return true;
        }
        return false;
    }
    /* Left inverse: (JᵀJ + λI) Λ = Jᵀ r. */
    double tr = 0;
    for (uint32_t a = 0; a < na; a++)
        for (uint32_t b = 0; b <= a; b++) {
            double s = 0;
            for (uint32_t i = 0; i < m; i++) s += A[i * na + a] * A[i * na + b];
            G[a * na + b] = G[b * na + a] = s;
        }
    for (uint32_t a = 0; a < na; a++) tr += G[a * na + a];
    if (!(tr > 0)) return false;
    double *L = G + (size_t)na * na;
    for (int attempt = 0; attempt < 2; attempt++) {
        double lam = attempt ? fmax(lambda, 1e-9 * tr) : lambda;
        memcpy(L, G, sizeof(double) * na * na);
        for (uint32_t a = 0; a < na; a++) L[a * na + a] += lam;
        if (!mareyi_ik_cholesky(L, na)) continue;
        for (uint32_t a = 0; a < na; a++) {
            double s = 0;
            for (uint32_t i = 0; i < m; i++) s += A[i * na + a] * r[i];
            y[a] = s;
        }
        mareyi_ik_cholesky_solve(L, na, y);
        for (uint32_t a = 0; a < na; a++) c->dq[idx[a]] = y[a];
        return true;
    }
    return false;
}

static double step_cap(const mareyi_ik_ctx *c, uint32_t k)
{
    return c->problem->joints[k].type == MAREY_IK_JOINT_PRISMATIC ? c->max_step * c->length_scale
                                                                  : c->max_step;
}

/* Baxter's loop: solve over the free joints; any joint the step would carry past a
 * limit is set to that limit, its column leaves J (its motion moved into the residual),
 * and the others are solved again, until every joint is within its range. */
static void limited_step(mareyi_ik_ctx *c, const step_params *sp, const double *q)
{
    uint32_t n = c->n, m = c->m;
    const marey_ik_problem *p = c->problem;
    double *r = c->tmp + 2 * (m > n ? m : n) + 2 * n; /* m entries */
    uint32_t *idx = (uint32_t *)(void *)(c->tmp + 3 * (m > n ? m : n) + 2 * n);
    memcpy(r, c->err, sizeof(double) * m);
    for (uint32_t k = 0; k < n; k++) c->active[k] = 1, c->dq[k] = 0;
    for (uint32_t round = 0; round <= n; round++) {
        uint32_t na = 0;
        for (uint32_t k = 0; k < n; k++)
            if (c->active[k]) idx[na++] = k;
        if (na == 0) break;
        if (!free_step(c, sp, idx, na, r, q)) {
            for (uint32_t a = 0; a < na; a++) c->dq[idx[a]] = 0;
            break;
        }
        /* The step cap: a uniform scale of the free part keeps its direction. */
        double scale = 1.0;
        for (uint32_t a = 0; a < na; a++) {
            double cap = step_cap(c, idx[a]), v = fabs(c->dq[idx[a]]);
            if (v > cap) scale = fmin(scale, cap / v);
        }
        if (!(scale == 1.0))
            for (uint32_t a = 0; a < na; a++) c->dq[idx[a]] *= scale;
        bool clamped = false;
        for (uint32_t a = 0; a < na; a++) {
            uint32_t k = idx[a];
            const marey_ik_joint *j = &p->joints[k];
            if (!j->bounded) continue;
            double v = q[k] + c->dq[k], bound;
            if (v < j->lower)
                bound = j->lower;
            else if (v > j->upper)
                bound = j->upper;
            else
                continue;
            c->dq[k] = bound - q[k];
            c->active[k] = 0;
            clamped = true;
            for (uint32_t i = 0; i < m; i++) r[i] -= c->jac[i * n + k] * c->dq[k];
        }
        if (!clamped) break;
    }
}

static bool converged(const mareyi_ik_ctx *c, double mp, double mo)
{
    return mp <= c->tol_p && mo <= c->tol_o;
}

/* |Jᵀe| projected on the directions the limits allow, relative to |J|·|e|: the cosine
 * between the error and what the joints can do. Below 1e-9 nothing moves the effectors
 * towards the targets (to first order): a stationary point. */
static bool stationary(const mareyi_ik_ctx *c, const double *q, double cos_tol)
{
    uint32_t n = c->n, m = c->m;
    double jn = 0, en = 0, gn = 0;
    for (uint32_t i = 0; i < m; i++) en += c->err[i] * c->err[i];
    for (uint32_t k = 0; k < n; k++) {
        double g = 0;
        for (uint32_t i = 0; i < m; i++) {
            g += c->jac[i * n + k] * c->err[i];
            jn += c->jac[i * n + k] * c->jac[i * n + k];
        }
        const marey_ik_joint *j = &c->problem->joints[k];
        /* Boundary tolerance: 1e-12 of the range, so a joint clamped to its limit counts
         * as on it. */
        double tol = j->bounded ? 1e-12 * fmax(1.0, j->upper - j->lower) : 0;
        if (j->bounded && g < 0 && q[k] <= j->lower + tol) g = 0;
        if (j->bounded && g > 0 && q[k] >= j->upper - tol) g = 0;
        gn += g * g;
    }
    return !(gn > cos_tol * cos_tol * jn * en);
}

typedef struct attempt_out {
    attempt_end end;
    uint32_t iterations;
    double E, mp, mo;
} attempt_out;

static void clamp_step_into(const mareyi_ik_ctx *c, const double *q, double *out)
{
    for (uint32_t k = 0; k < c->n; k++) out[k] = q[k] + c->dq[k];
    marey_ik_clamp(c->problem, out);
}

/* Tries the step c->dq from q (clamped into the limits): when it lowers the error E, q,
 * E and its position and orientation errors become the step's, and true. */
static bool take_step_if_lower(mareyi_ik_ctx *c, double *q, double *E, double *mp, double *mo)
{
    clamp_step_into(c, q, c->q_try);
    double tp, to;
    double Et = mareyi_ik_evaluate(c, c->q_try, &tp, &to);
    if (!(Et < *E)) return false;
    memcpy(q, c->q_try, sizeof(double) * c->n);
    *E = Et, *mp = tp, *mo = to;
    return true;
}

/* One descent from q (in/out). */
static attempt_out attempt(mareyi_ik_ctx *c, const marey_ik_options *o, step_params *sp,
                           double *q, uint32_t max_iter, bool give_up_early)
{
    attempt_out out = {END_ITERATIONS, 0, 0, 0, 0};
    uint32_t n = c->n, m = c->m;
    double L2 = c->length_scale * c->length_scale;
    double damping = (o->damping > 0 ? o->damping : 1e-4) * L2;
    double lbar = damping;
    double *err_save = c->tmp + 3 * (m > n ? m : n) + 2 * n + 2 * (n + 1); /* never overlaps */
    double mp, mo;
    double E = mareyi_ik_evaluate(c, q, &mp, &mo);
    double E_check = E;
    for (uint32_t it = 0; it < max_iter; it++) {
        if (converged(c, mp, mo)) {
            out.end = END_CONVERGED;
            break;
        }
        mareyi_ik_build_jacobian(c);
        if (stationary(c, q, 1e-9)) {
            out.end = END_STATIONARY;
            break;
        }
        out.iterations++;
        if (sp->kind == STEP_DLS) {
            /* Levenberg–Marquardt with Sugihara's (2011) damping λ = w E + λ̄: large far from
             * the target (gradient-like steps), vanishing near it (Gauss–Newton, quadratic
             * convergence). A step that does not lower E is refused and λ̄ grows tenfold.
             * Sugihara takes w = 1; on the robot benchmarks w = 0.1 converges in a quarter
             * fewer iterations with the same success rate. */
            memcpy(err_save, c->err, sizeof(double) * m);
            bool accepted = false;
            double gain = sp->ns_gain;
            while (lbar < 1e8 * L2) {
                sp->lambda = 0.1 * E + lbar;
                limited_step(c, sp, q);
                if (take_step_if_lower(c, q, &E, &mp, &mo)) {
                    lbar = fmax(lbar * 0.1, damping * 1e-3);
                    accepted = true;
                    break;
                }
                memcpy(c->err, err_save, sizeof(double) * m);
                /* A refused step with the null-space pull is first tried without it: the
                 * pull is second order in the task error and must not stall the task. */
                if (sp->ns_gain > 0)
                    sp->ns_gain = 0;
                else
                    lbar *= 10;
            }
            sp->ns_gain = gain;
            if (!accepted) {
                /* No damping finds a lower error: a minimum (to working precision). */
                mareyi_ik_evaluate(c, q, &mp, &mo);
                out.end = END_STATIONARY;
                break;
            }
        } else {
            /* The lecture's iteration: Θ ← Θ + Λ. Only a step that would raise the error
             * is halved (up to 20 times); when none lowers it, the pose is a minimum. */
            memcpy(err_save, c->err, sizeof(double) * m);
            limited_step(c, sp, q);
            bool accepted = false;
            for (int h = 0; h < 20 && !accepted; h++) {
                accepted = take_step_if_lower(c, q, &E, &mp, &mo);
                if (!accepted)
                    for (uint32_t k = 0; k < n; k++) c->dq[k] *= 0.5;
            }
            if (!accepted) {
                mareyi_ik_evaluate(c, q, &mp, &mo);
                out.end = END_STATIONARY;
                break;
            }
        }
        /* Progress check every 2 iterations: a descent that lowers E by less than 30%
         * over two iterations is either crawling along a valley or pinned by a limit.
         * Measured on the Panda, UR5 and iiwa benchmarks, abandoning it for a fresh
         * random start halves the iterations per solve (converging descents mostly
         * shrink E by orders of magnitude per step). */
        if (give_up_early && (it & 1) == 1) {
            if (E > 0.7 * E_check && !converged(c, mp, mo)) {
                out.end = END_STALLED;
                break;
            }
            E_check = E;
        }
    }
    if (out.end == END_ITERATIONS && converged(c, mp, mo)) out.end = END_CONVERGED;
    out.E = E, out.mp = mp, out.mo = mo;
    return out;
}

marey_result marey_ik_solve(const marey_ik_problem *p, const marey_ik_target *targets,
                            const marey_ik_options *options, double *q, void *workspace,
                            size_t workspace_size, marey_ik_report *report, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    marey_ik_options defaults = {0};
    const marey_ik_options *o = options ? options : &defaults;
    if (report) memset(report, 0, sizeof *report);
    marey_result vr = marey_ik_problem_validate(p, error);
    if (vr != MAREY_OK) return vr;
    if (!targets || !q || !workspace)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "targets, q and workspace are required");
    if ((unsigned)o->solver >= MAREY_IK_SOLVER_COUNT)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "unknown solver %d", (int)o->solver);
    size_t need = marey_ik_workspace_size(p, o);
    if (workspace_size < need)
        return mareyi_fail(error, MAREY_ERROR_BUFFER_TOO_SMALL,
                           "the IK workspace has %zu bytes, the problem needs %zu", workspace_size,
                           need);
    mareyi_ik_ctx c;
    memset(&c, 0, sizeof c);
    double *sdls_u = carve(&c, p, workspace);
    c.problem = p;
    c.targets = targets;
    c.n = p->joint_count;
    c.m = 0;
    for (uint32_t e = 0; e < p->effector_count; e++) {
        const marey_ik_target *t = &targets[e];
        if ((unsigned)t->type > MAREY_IK_TARGET_POSE)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "target %u: unknown type", e);
        c.m += t->type == MAREY_IK_TARGET_NONE ? 0 : t->type == MAREY_IK_TARGET_POSE ? 6 : 3;
        for (int k = 0; k < 3; k++)
            if (!isfinite(t->position[k]))
                return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "target %u: non-finite position", e);
        if (t->type >= MAREY_IK_TARGET_ORIENTATION) {
            double qn = 0;
            for (int k = 0; k < 4; k++) qn += t->rotation[k] * t->rotation[k];
            /* 1e-3 admits quaternions typed with a few digits; frame_from_quat normalises. */
            if (!(fabs(sqrt(qn) - 1.0) < 1e-3))
                return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                                   "target %u: rotation is not a unit quaternion", e);
        }
    }
    c.length_scale = mareyi_ik_length_scale(p);
    c.tol_p = o->tolerance_position > 0 ? o->tolerance_position : 1e-6;
    c.tol_o = o->tolerance_orientation > 0 ? o->tolerance_orientation : 1e-6;
    c.max_step = o->max_step > 0 ? o->max_step : 0.5;
    uint32_t n = c.n;
    marey_ik_clamp(p, q);
    memcpy(c.q_start, q, sizeof(double) * n);
    marey_result result = MAREY_OK;
    uint32_t iterations = 0, restarts_done = 0;
    double mp = 0, mo = 0;
    if (c.m == 0) {
        /* Nothing asked: the seed is the answer. */
    } else if (o->solver == MAREY_IK_SOLVER_CCD || o->solver == MAREY_IK_SOLVER_FABRIK) {
        uint32_t max_iter = o->max_iterations ? o->max_iterations : 200;
        result = o->solver == MAREY_IK_SOLVER_CCD
                     ? mareyi_ik_solve_ccd(&c, o, q, max_iter, &iterations)
                     : mareyi_ik_solve_fabrik(&c, o, q, max_iter, &iterations, error);
        if (result == MAREY_ERROR_UNSUPPORTED || result == MAREY_ERROR_INVALID_ARGUMENT)
            return result;
        mareyi_ik_evaluate(&c, q, &mp, &mo);
    } else {
        step_params sp = {STEP_DLS, 0, 0, NULL, sdls_u};
        if (o->solver == MAREY_IK_SOLVER_PINV) sp.kind = STEP_PINV;
        if (o->solver == MAREY_IK_SOLVER_SDLS) sp.kind = STEP_SDLS;
        if (o->nullspace_gain > 0 && sp.kind == STEP_DLS) {
            sp.ns_gain = o->nullspace_gain;
            sp.rest = o->rest ? o->rest : c.q_start;
        }
        uint32_t max_iter = o->max_iterations ? o->max_iterations : 64;
        int32_t restarts = o->restarts < 0 ? 0
                           : o->restarts > 0 ? o->restarts
                           : o->solver == MAREY_IK_SOLVER_AUTO ? 200
                                                               : 0;
        uint64_t rng = o->random_seed ? o->random_seed : 0x6d617265794b4du;
        attempt_out best = attempt(&c, o, &sp, q, max_iter, restarts > 0);
        iterations += best.iterations;
        memcpy(c.q_best, q, sizeof(double) * n);
        for (int32_t r = 0; r < restarts && best.end != END_CONVERGED; r++) {
            marey_ik_random_configuration(p, &rng, q);
            attempt_out a = attempt(&c, o, &sp, q, max_iter, r + 1 < restarts);
            iterations += a.iterations;
            restarts_done++;
            if (a.end == END_CONVERGED || a.E < best.E) {
                best = a;
                memcpy(c.q_best, q, sizeof(double) * n);
            }
        }
        if (restarts > 0 && (best.end == END_STALLED || best.end == END_ITERATIONS)) {
            /* Every attempt was cut short: carry the best one on without the early exit,
             * to reach the target or a true stationary point (an unreachable target). */
            memcpy(q, c.q_best, sizeof(double) * n);
            attempt_out a = attempt(&c, o, &sp, q, max_iter, false);
            iterations += a.iterations;
            if (a.end == END_CONVERGED || a.E <= best.E) {
                best = a;
                memcpy(c.q_best, q, sizeof(double) * n);
            }
        }
        memcpy(q, c.q_best, sizeof(double) * n);
        mp = best.mp, mo = best.mo;
        if (best.end == END_STALLED || best.end == END_ITERATIONS) {
            /* Slow to the end (the pseudo-inverse crawls near singular poses): call the
             * pose a minimum when the error is within 1e-4 (cosine) of orthogonal to
             * everything the free joints can do, i.e. a full gradient step could lower
             * E by at most ~1e-8 of itself. */
            mareyi_ik_evaluate(&c, q, NULL, NULL);
            mareyi_ik_build_jacobian(&c);
            if (stationary(&c, q, 1e-4)) best.end = END_STATIONARY;
        }
        result = best.end == END_CONVERGED    ? MAREY_OK
                 : best.end == END_STATIONARY ? MAREY_ERROR_UNREACHABLE
                                              : MAREY_ERROR_NOT_CONVERGED;
    }
    if (result == MAREY_OK && !(mp <= c.tol_p && mo <= c.tol_o)) result = MAREY_ERROR_NOT_CONVERGED;
    if (report) {
        report->result = result;
        report->iterations = iterations;
        report->restarts = restarts_done;
        report->position_error = mp;
        report->orientation_error = mo;
        report->within_limits = marey_ik_within_limits(p, q, 0.0);
    }
    if (result != MAREY_OK && error)
        mareyi_fail(error, result, "IK stopped %s: position error %.3g, orientation error %.3g rad",
                    result == MAREY_ERROR_UNREACHABLE ? "at the closest pose it found (unreachable)"
                                                      : "at the iteration limit",
                    mp, mo);
    return result;
}
