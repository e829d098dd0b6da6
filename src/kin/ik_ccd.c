/* The geometric solvers: cyclic coordinate descent and FABRIK, on a marey_ik_problem. */
#include "ik_internal.h"

static bool effector_uses(const marey_ik_problem *p, uint32_t e, uint32_t joint)
{
    for (int32_t i = (int32_t)p->effectors[e].joint; i >= 0; i = p->joints[i].parent)
        if ((uint32_t)i == joint) return true;
    return false;
}

static void accumulate_pair(const double z[3], const double v[3], const double t[3], double w,
                            double *num, double *den)
{
    double vp[3], tp[3], x[3];
    double dv = mareyi_v3_dot(v, z), dt = mareyi_v3_dot(t, z);
    for (int k = 0; k < 3; k++) vp[k] = v[k] - dv * z[k], tp[k] = t[k] - dt * z[k];
    mareyi_v3_cross(vp, tp, x);
    *num += w * mareyi_v3_dot(z, x);
    *den += w * mareyi_v3_dot(vp, tp);
}

/* The value change of joint k that best aligns the effectors with their targets, joint k
 * alone moving. A revolute joint turning by θ maps v (effector point or axis relative to
 * the joint) to R(θ)v; Σ w |R(θ) v − t|² is smallest at θ = atan2(Σ w z·(v⊥ × t⊥),
 * Σ w v⊥·t⊥) with ⊥ the parts perpendicular to the axis z. A prismatic joint moving by
 * δ along z: δ = Σ w z·(t − p) / Σ w |z|². Orientation targets add the three axis pairs
 * (effector axis, target axis) at the orientation weight. */
static double ccd_delta(const mareyi_ik_ctx *c, uint32_t k, const double point_override[3],
                        const double target_override[3])
{
    const marey_ik_problem *p = c->problem;
    const marey_ik_joint *j = &p->joints[k];
    double z[3];
    mareyi_m3_mul_v3(c->frames[k].r, j->axis, z);
    const double *o = c->frames[k].t;
    double num = 0, den = 0, zz = mareyi_v3_dot(z, z);
    bool rev = j->type == MAREY_IK_JOINT_REVOLUTE;
    if (point_override) {
        double v[3], t[3];
        for (int a = 0; a < 3; a++) v[a] = point_override[a] - o[a], t[a] = target_override[a] - o[a];
        if (rev) {
            accumulate_pair(z, v, t, 1.0, &num, &den);
            return atan2(num, den);
        }
        for (int a = 0; a < 3; a++) num += z[a] * (t[a] - v[a]);
        return zz > 0 ? num / zz : 0.0;
    }
    for (uint32_t e = 0; e < p->effector_count; e++) {
        const marey_ik_target *t = &c->targets[e];
        if (t->type == MAREY_IK_TARGET_NONE || !effector_uses(p, e, k)) continue;
        marey_ik_frame ef;
        mareyi_ik_effector_frame(p, c->frames, e, &ef);
        double w = t->weight > 0 ? t->weight : 1.0;
        bool pos = t->type == MAREY_IK_TARGET_POSITION || t->type == MAREY_IK_TARGET_POSE;
        bool ori = t->type == MAREY_IK_TARGET_ORIENTATION || t->type == MAREY_IK_TARGET_POSE;
        if (pos) {
            double v[3], tt[3];
            for (int a = 0; a < 3; a++) v[a] = ef.t[a] - o[a], tt[a] = t->position[a] - o[a];
            if (rev)
                accumulate_pair(z, v, tt, w, &num, &den);
            else
                for (int a = 0; a < 3; a++) num += w * z[a] * (tt[a] - v[a]), den += w * zz / 3.0;
        }
        if (ori && rev) {
            double ow = t->orientation_weight > 0 ? t->orientation_weight : c->length_scale;
            marey_ik_frame tf = marey_ik_frame_from_quat(t->rotation, NULL);
            for (int a = 0; a < 3; a++)
                accumulate_pair(z, &ef.r[a * 3], &tf.r[a * 3], w * ow * ow, &num, &den);
        }
    }
    if (rev) return (num == 0 && den == 0) ? 0.0 : atan2(num, den);
    return den > 0 ? num / den : 0.0;
}

static double clamp_joint(const marey_ik_joint *j, double v)
{
    if (!j->bounded) return v;
    return v < j->lower ? j->lower : (v > j->upper ? j->upper : v);
}

marey_result mareyi_ik_solve_ccd(mareyi_ik_ctx *c, const marey_ik_options *o, double *q,
                                 uint32_t max_iter, uint32_t *iters)
{
    (void)o;
    const marey_ik_problem *p = c->problem;
    uint32_t n = c->n;
    double mp, mo;
    mareyi_ik_evaluate(c, q, &mp, &mo);
    for (uint32_t it = 0; it < max_iter; it++) {
        if (mp <= c->tol_p && mo <= c->tol_o) return MAREY_OK;
        (*iters)++;
        double moved = 0;
        /* Tip to root: joints come parents first, so the reverse order visits every
         * child before its parent. */
        for (uint32_t kk = n; kk-- > 0;) {
            marey_ik_forward(p, q, c->frames, NULL);
            double nv = clamp_joint(&p->joints[kk], q[kk] + ccd_delta(c, kk, NULL, NULL));
            moved = fmax(moved, fabs(nv - q[kk]));
            q[kk] = nv;
        }
        mareyi_ik_evaluate(c, q, &mp, &mo);
        /* A sweep that moves no joint by more than 1e-13 (rad or length units relative
         * to the reach) is a fixed point of CCD: nothing left to gain. */
        if (moved <= 1e-13 * fmax(1.0, c->length_scale))
            return (mp <= c->tol_p && mo <= c->tol_o) ? MAREY_OK : MAREY_ERROR_UNREACHABLE;
    }
    return (mp <= c->tol_p && mo <= c->tol_o) ? MAREY_OK : MAREY_ERROR_NOT_CONVERGED;
}

/* ---- FABRIK ------------------------------------------------------------------------------ */

static void v3_sub(const double a[3], const double b[3], double o[3])
{
    o[0] = a[0] - b[0], o[1] = a[1] - b[1], o[2] = a[2] - b[2];
}

/* Keeps the unit direction d within `cone` radians of the unit direction `prev`. */
static void apply_cone(double d[3], const double prev[3], double cone)
{
    double cs = mareyi_v3_dot(d, prev);
    if (cs >= cos(cone)) return;
    double perp[3];
    for (int k = 0; k < 3; k++) perp[k] = d[k] - cs * prev[k];
    double pn = mareyi_v3_norm(perp);
    if (pn < 1e-12) {
        /* Pointing straight back: any perpendicular will do. */
        double a[3] = {1, 0, 0};
        if (fabs(prev[0]) > 0.9) a[0] = 0, a[1] = 1;
        mareyi_v3_cross(prev, a, perp);
        pn = mareyi_v3_norm(perp);
    }
    for (int k = 0; k < 3; k++) d[k] = cos(cone) * prev[k] + sin(cone) * perp[k] / pn;
}

marey_result mareyi_ik_solve_fabrik(mareyi_ik_ctx *c, const marey_ik_options *o, double *q,
                                    uint32_t max_iter, uint32_t *iters, marey_error *error)
{
    const marey_ik_problem *p = c->problem;
    int32_t eff = -1;
    for (uint32_t e = 0; e < p->effector_count; e++) {
        if (c->targets[e].type == MAREY_IK_TARGET_NONE) continue;
        if (eff >= 0 || c->targets[e].type != MAREY_IK_TARGET_POSITION)
            return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                               "FABRIK solves one position target; use dls or ccd for "
                               "orientation or several effectors");
        eff = (int32_t)e;
    }
    if (eff < 0) return MAREY_OK;
    /* The chain, root first, and its groups: joints whose origins coincide (a zero
     * origin translation) turn about one point and form one FABRIK joint. */
    uint32_t n = c->n;
    uint32_t *chain = (uint32_t *)(void *)c->svd_v; /* n entries */
    uint32_t *group_first = chain + n;               /* index into chain, G + 1 entries */
    uint32_t len = 0;
    for (int32_t i = (int32_t)p->effectors[eff].joint; i >= 0; i = p->joints[i].parent) len++;
    uint32_t at = len;
    for (int32_t i = (int32_t)p->effectors[eff].joint; i >= 0; i = p->joints[i].parent)
        chain[--at] = (uint32_t)i;
    uint32_t G = 0;
    for (uint32_t a = 0; a < len; a++) {
        const marey_ik_joint *j = &p->joints[chain[a]];
        if (j->type != MAREY_IK_JOINT_REVOLUTE)
            return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                               "FABRIK keeps bone lengths: joint %u is prismatic", chain[a]);
        /* 1e-9 of the reach: a translation that small is a coincident origin. */
        if (a == 0 || mareyi_v3_norm(j->origin.t) > 1e-9 * c->length_scale) group_first[G++] = a;
    }
    group_first[G] = len;
    double *P = c->aux;           /* (G + 1) × 3 points */
    double *X = P + 3 * (G + 1);  /* (G + 1) × 3: the FABRIK solution */
    double *d = X + 3 * (G + 1);  /* G bone lengths */
    const double *target = c->targets[eff].position;
    double mp, mo;
    mareyi_ik_evaluate(c, q, &mp, &mo);
    for (uint32_t it = 0; it < max_iter; it++) {
        if (mp <= c->tol_p) return MAREY_OK;
        (*iters)++;
        marey_ik_forward(p, q, c->frames, NULL);
        for (uint32_t g = 0; g < G; g++) memcpy(&P[3 * g], c->frames[chain[group_first[g]]].t, 3 * sizeof(double));
        marey_ik_frame ef;
        mareyi_ik_effector_frame(p, c->frames, (uint32_t)eff, &ef);
        memcpy(&P[3 * G], ef.t, 3 * sizeof(double));
        double reach = 0;
        for (uint32_t g = 0; g < G; g++) {
            double v[3];
            v3_sub(&P[3 * (g + 1)], &P[3 * g], v);
            d[g] = mareyi_v3_norm(v);
            reach += d[g];
        }
        memcpy(X, P, sizeof(double) * 3 * (G + 1));
        double bt[3];
        v3_sub(target, &X[0], bt);
        if (mareyi_v3_norm(bt) >= reach) {
            /* Out of reach: every bone along the line to the target. */
            double u[3], nb = mareyi_v3_norm(bt);
            for (int k = 0; k < 3; k++) u[k] = nb > 0 ? bt[k] / nb : 0;
            for (uint32_t g = 0; g < G; g++)
                for (int k = 0; k < 3; k++) X[3 * (g + 1) + k] = X[3 * g + k] + d[g] * u[k];
        } else {
            /* Forward: from the target back to the root; backward: from the root out. */
            memcpy(&X[3 * G], target, 3 * sizeof(double));
            for (uint32_t g = G; g-- > 0;) {
                double v[3];
                v3_sub(&X[3 * g], &X[3 * (g + 1)], v);
                double nv = mareyi_v3_norm(v);
                if (nv < 1e-300) continue;
                for (int k = 0; k < 3; k++) v[k] /= nv;
                /* The cone at the next joint holds bone g against bone g + 1 here too
                 * (seen from the tip: −v within the cone about bone g + 1). */
                double cone = g + 1 < G && o->cone_limits ? o->cone_limits[chain[group_first[g + 1]]] : 0;
                if (cone > 0) {
                    double nx[3];
                    v3_sub(&X[3 * (g + 2)], &X[3 * (g + 1)], nx);
                    double nn = mareyi_v3_norm(nx);
                    if (nn > 1e-300) {
                        double mv[3] = {-v[0], -v[1], -v[2]};
                        for (int k = 0; k < 3; k++) nx[k] /= nn;
                        apply_cone(mv, nx, cone);
                        for (int k = 0; k < 3; k++) v[k] = -mv[k];
                    }
                }
                for (int k = 0; k < 3; k++) X[3 * g + k] = X[3 * (g + 1) + k] + d[g] * v[k];
            }
            memcpy(&X[0], &P[0], 3 * sizeof(double));
            for (uint32_t g = 0; g < G; g++) {
                double v[3];
                v3_sub(&X[3 * (g + 1)], &X[3 * g], v);
                double nv = mareyi_v3_norm(v);
                if (nv < 1e-300) continue;
                for (int k = 0; k < 3; k++) v[k] /= nv;
                double cone = o->cone_limits ? o->cone_limits[chain[group_first[g]]] : 0;
                if (g > 0 && cone > 0) {
                    double pv[3];
                    v3_sub(&X[3 * g], &X[3 * (g - 1)], pv);
                    double pn = mareyi_v3_norm(pv);
                    if (pn > 1e-300) {
                        for (int k = 0; k < 3; k++) pv[k] /= pn;
                        apply_cone(v, pv, cone);
                    }
                }
                for (int k = 0; k < 3; k++) X[3 * (g + 1) + k] = X[3 * g + k] + d[g] * v[k];
            }
        }
        /* Back to joint values: each group, root first, aims its bone end at the FABRIK
         * point by coordinate descent over its own joints, within their limits. */
        double moved = 0;
        for (uint32_t g = 0; g < G; g++) {
            for (int pass = 0; pass < 4; pass++)
                for (uint32_t a = group_first[g + 1]; a-- > group_first[g];) {
                    uint32_t k = chain[a];
                    marey_ik_forward(p, q, c->frames, NULL);
                    double end[3];
                    if (g + 1 < G) {
                        memcpy(end, c->frames[chain[group_first[g + 1]]].t, sizeof end);
                    } else {
                        mareyi_ik_effector_frame(p, c->frames, (uint32_t)eff, &ef);
                        memcpy(end, ef.t, sizeof end);
                    }
                    double nv = clamp_joint(&p->joints[k], q[k] + ccd_delta(c, k, end, &X[3 * (g + 1)]));
                    moved = fmax(moved, fabs(nv - q[k]));
                    q[k] = nv;
                }
        }
        mareyi_ik_evaluate(c, q, &mp, &mo);
        if (moved <= 1e-13) return mp <= c->tol_p ? MAREY_OK : MAREY_ERROR_UNREACHABLE;
    }
    return mp <= c->tol_p ? MAREY_OK : MAREY_ERROR_NOT_CONVERGED;
}
