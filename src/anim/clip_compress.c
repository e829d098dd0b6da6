/* The clip compressor (marey/clip_compress.h). docs/compression.md explains the choices.
 *
 * The error of a pose is ACL's: for joint j with object-space transform M_j (original)
 * and M'_j (decoded), the virtual vertices D e_x, D e_y, D e_z move by
 *     | (M_j - M'_j) D e_a | = | D (c_a - c'_a) + (t - t') |,  a = x, y, z,
 * c_a the a-th column of the 3x3 part (rotation times scale), t the translation; the
 * sample's error is the largest of the three, and the bound applies to every joint of
 * every grid frame (and, in the final check, midway between grid frames). Object space
 * is computed in double from the local transforms, so the measure itself adds nothing.
 *
 * Steps: sample the clip on the grid; classify channels (default, constant, animated);
 * per-clip ranges; then per segment of 16 frames: per-segment ranges, the largest
 * thinning stride whose error with full-precision samples is under half the bound, and
 * bit rates (below); then write, decode with the runtime, measure, and give segments
 * found over the bound more bits.
 *
 * Bit rates per segment (all tracks at once, against object-space error): first, for
 * each track alone (every other track at full precision), the error over its joint's
 * subtree at each bit rate, from 23 bits down until it passes the bound. Then one factor
 * k in (0, 1] for the segment: each track takes the lowest rate whose solo error is at
 * most k E; the largest k whose combined error (every track at its rate, full FK) stays
 * within the target is found by bisection. Tracks near the root, whose error moves many
 * vertices far away, thus get many bits, leaves few, as their solo errors say. */
#include "clip_mcl_internal.h"

#include <float.h>
#include <stdlib.h>

#define NLEVELS 22
static const uint8_t level_bits[NLEVELS] = {0, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 23};
#define TOP (NLEVELS - 1)
#define F MAREYI_MCL_SEGMENT_FRAMES

typedef struct seg_result {
    uint32_t stride, count;
    uint8_t *bits;   /* T */
    uint8_t *ranges; /* T * 6 */
    uint32_t *q;     /* count * T * 3 */
} seg_result;

typedef struct cctx {
    marey_arena *arena;
    uint32_t J, T, n;
    const int32_t *par;
    double period;
    float E, D;
    marey_transform *orig; /* n * J, unit rotations */
    uint8_t *kind;         /* J * 3 */
    uint8_t *step;         /* J * 3 */
    float *constv;         /* J * 3 * 3 */
    struct mareyi_mcl_track *tr;
    float *vals;           /* n * T * 3 */
    /* segment scratch, F + 1 frames */
    double *oo, *oc;       /* object transforms, 12 doubles each */
    marey_transform *lc;   /* decoded local poses */
    uint8_t *mn, *ex;      /* T * 3: the segment's ranges */
    uint8_t *lv;           /* T levels */
    float *errs;           /* T * NLEVELS solo errors */
    uint32_t *sub;         /* J: subtree list */
    uint8_t *mark;         /* J */
    float *dec;            /* (F + 1) * 4 decoded samples of one track */
} cctx;

/* ---- object space, in double -------------------------------------------------------------- */
static void affine_of(const marey_transform *x, double *m)
{
    double qx = x->rotation.x, qy = x->rotation.y, qz = x->rotation.z, qw = x->rotation.w;
    double r[9] = {1 - 2 * (qy * qy + qz * qz), 2 * (qx * qy + qz * qw), 2 * (qx * qz - qy * qw),
                   2 * (qx * qy - qz * qw), 1 - 2 * (qx * qx + qz * qz), 2 * (qy * qz + qx * qw),
                   2 * (qx * qz + qy * qw), 2 * (qy * qz - qx * qw), 1 - 2 * (qx * qx + qy * qy)};
    double s[3] = {x->scale.x, x->scale.y, x->scale.z};
    for (int c = 0; c < 3; c++)
        for (int i = 0; i < 3; i++) m[3 * c + i] = r[3 * c + i] * s[c];
    m[9] = x->translation.x;
    m[10] = x->translation.y;
    m[11] = x->translation.z;
}

static void compose(const double *p, const double *l, double *o)
{
    for (int c = 0; c < 4; c++)
        for (int i = 0; i < 3; i++) {
            double v = p[i] * l[3 * c] + p[3 + i] * l[3 * c + 1] + p[6 + i] * l[3 * c + 2];
            o[3 * c + i] = c == 3 ? v + p[9 + i] : v;
        }
}

static void fk_joint(const int32_t *par, uint32_t j, const marey_transform *local, double *obj)
{
    double l[12];
    affine_of(&local[j], l);
    if (par[j] < 0)
        memcpy(obj + 12 * (size_t)j, l, sizeof l);
    else
        compose(obj + 12 * (size_t)par[j], l, obj + 12 * (size_t)j);
}

static void fk_all(const int32_t *par, uint32_t J, const marey_transform *local, double *obj)
{
    for (uint32_t j = 0; j < J; j++) fk_joint(par, j, local, obj);
}

static double vertex_error(const double *a, const double *b, double D)
{
    double dt[3] = {a[9] - b[9], a[10] - b[10], a[11] - b[11]}, worst = 0;
    for (int c = 0; c < 3; c++) {
        double x = D * (a[3 * c] - b[3 * c]) + dt[0], y = D * (a[3 * c + 1] - b[3 * c + 1]) + dt[1];
        double z = D * (a[3 * c + 2] - b[3 * c + 2]) + dt[2];
        double e = x * x + y * y + z * z;
        if (e > worst) worst = e;
    }
    return sqrt(worst);
}

/* ---- channels ------------------------------------------------------------------------------- */
static void channel_get(const marey_transform *x, int c, float *v)
{
    if (c == MAREYI_MCL_TRANSLATION) {
        v[0] = x->translation.x, v[1] = x->translation.y, v[2] = x->translation.z;
    } else if (c == MAREYI_MCL_SCALE) {
        v[0] = x->scale.x, v[1] = x->scale.y, v[2] = x->scale.z;
    } else {
        float s = x->rotation.w < 0 ? -1.0f : 1.0f; /* the w >= 0 hemisphere: w is dropped */
        v[0] = s * x->rotation.x, v[1] = s * x->rotation.y, v[2] = s * x->rotation.z, v[3] = s * x->rotation.w;
    }
}

static void channel_set(marey_transform *x, int c, const float *v)
{
    if (c == MAREYI_MCL_TRANSLATION) x->translation = marey_vec3_make(v[0], v[1], v[2]);
    else if (c == MAREYI_MCL_SCALE) x->scale = marey_vec3_make(v[0], v[1], v[2]);
    else x->rotation = marey_quat_make(v[0], v[1], v[2], v[3]);
}

/* The value of channel c of joint j that is not animated: its constant (a rotation's w
 * rebuilt from x, y, z), or the default (identity) for a MAREYI_MCL_DEFAULT channel. */
static void fixed_channel(const cctx *cx, uint32_t j, int c, float v[4])
{
    v[0] = v[1] = v[2] = 0;
    v[3] = 1;
    if (cx->kind[3 * j + (uint32_t)c] == MAREYI_MCL_CONSTANT) {
        memcpy(v, cx->constv + (3 * j + (uint32_t)c) * 3, 3 * sizeof(float));
        if (c == MAREYI_MCL_ROTATION) {
            float w2 = 1 - (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
            v[3] = w2 > 0 ? sqrtf(w2) : 0;
        }
    } else if (c == MAREYI_MCL_SCALE) {
        v[0] = v[1] = v[2] = 1;
    }
}

/* r = conj(g) q in double, on r's w >= 0 hemisphere (v: q's x y z w, becomes r's). */
static void relative_value(const float *g, float *v)
{
    double gx = -(double)g[0], gy = -(double)g[1], gz = -(double)g[2], gw = g[3];
    double x = v[0], y = v[1], z = v[2], w = v[3];
    double r[4] = {gw * x + gx * w + gy * z - gz * y, gw * y - gx * z + gy * w + gz * x,
                   gw * z + gx * y - gy * x + gz * w, gw * w - gx * x - gy * y - gz * z};
    double s = r[3] < 0 ? -1.0 : 1.0;
    for (int i = 0; i < 4; i++) v[i] = (float)(s * r[i]);
}

/* A rotation track whose w comes within 0.5 of 0 (a turn of more than 120 degrees from
 * the identity) is stored relative to its mean rotation (the normalised sum of its
 * samples, each on the first's hemisphere) when that keeps w further from 0. */
static void choose_basis(const marey_transform *orig, uint32_t n, uint32_t J, uint32_t j,
                         struct mareyi_mcl_track *tr)
{
    double sum[4] = {0, 0, 0, 0}, wmin = 1;
    const marey_quat q0 = orig[j].rotation;
    for (uint32_t f = 0; f < n; f++) {
        marey_quat q = orig[(size_t)f * J + j].rotation;
        double d = (double)q.x * q0.x + (double)q.y * q0.y + (double)q.z * q0.z + (double)q.w * q0.w;
        double s = d < 0 ? -1.0 : 1.0;
        sum[0] += s * q.x, sum[1] += s * q.y, sum[2] += s * q.z, sum[3] += s * q.w;
        if (fabs((double)q.w) < wmin) wmin = fabs((double)q.w);
    }
    double l = sqrt(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2] + sum[3] * sum[3]);
    if (!(wmin < 0.5) || !(l > 1e-6 * n)) return;
    float g[4];
    for (int i = 0; i < 4; i++) g[i] = (float)(sum[i] / l);
    double rmin = 1;
    for (uint32_t f = 0; f < n; f++) {
        const marey_quat q = orig[(size_t)f * J + j].rotation;
        float v[4] = {q.x, q.y, q.z, q.w};
        relative_value(g, v);
        if (v[3] < rmin) rmin = v[3];
    }
    if (!(rmin > wmin)) return;
    tr->relative = 1;
    memcpy(tr->basis, g, sizeof g);
}

/* ---- one track of one segment ------------------------------------------------------------- */
static uint32_t quantize(float v, float a, float b, uint32_t bits)
{
    if (bits == 0 || !(b > 0)) return 0;
    double q = floor(((double)v - a) / b + 0.5), top = (double)((1u << bits) - 1u);
    return q < 0 ? 0 : q > top ? (uint32_t)top : (uint32_t)q;
}

/* Decodes track k of the segment at frames f0 .. f0 + len with `stride` and level L into
 * cx->lc (its joint's channel), exactly as the runtime does. q (count * 3) receives the
 * quantised values when not NULL. */
static void track_decode(cctx *cx, uint32_t k, uint32_t f0, uint32_t len, uint32_t stride, const uint8_t *L,
                         uint32_t *q)
{
    const struct mareyi_mcl_track *tr = &cx->tr[k];
    uint32_t count = mareyi_mcl_sample_count(len, stride), bits[3];
    int rot = tr->channel == MAREYI_MCL_ROTATION;
    float a[3], b[3];
    for (int c = 0; c < 3; c++) {
        bits[c] = level_bits[L[c]];
        mareyi_mcl_dequant(tr->min[c], tr->ext[c], cx->mn[3 * k + (uint32_t)c], cx->ex[3 * k + (uint32_t)c], bits[c],
                           &a[c], &b[c]);
    }
    for (uint32_t m = 0; m < count; m++) {
        uint32_t fm = m + 1 == count ? len : m * stride;
        const float *v = cx->vals + ((size_t)(f0 + fm) * cx->T + k) * 3;
        uint32_t qq[3];
        for (int c = 0; c < 3; c++) qq[c] = quantize(v[c], a[c], b[c], bits[c]);
        if (q) memcpy(q + 3 * m, qq, sizeof qq);
        mareyi_mcl_value(a, b, qq, rot, cx->dec + 4 * m);
        if (tr->relative) mareyi_mcl_unrelative(tr->basis, cx->dec + 4 * m);
    }
    for (uint32_t lf = 0; lf <= len; lf++) {
        uint32_t m;
        float u, out[4] = {0, 0, 0, 1};
        mareyi_mcl_locate(len, stride, count, (float)lf, &m, &u);
        uint32_t mb = count > 1 ? m + 1 : m;
        mareyi_mcl_blend(cx->dec + 4 * m, cx->dec + 4 * mb, u, rot, tr->step, out);
        channel_set(&cx->lc[(size_t)lf * cx->J + tr->joint], tr->channel, out);
    }
}

static uint32_t subtree(cctx *cx, uint32_t j)
{
    uint32_t c = 0;
    memset(cx->mark, 0, cx->J);
    for (uint32_t i = j; i < cx->J; i++)
        if (i == j || (cx->par[i] >= 0 && cx->mark[cx->par[i]])) {
            cx->mark[i] = 1;
            cx->sub[c++] = i;
        }
    return c;
}

/* FK of the listed joints over the segment's frames and their largest error. */
static double eval_joints(cctx *cx, uint32_t len, const uint32_t *list, uint32_t count)
{
    double worst = 0;
    for (uint32_t lf = 0; lf <= len; lf++) {
        const marey_transform *loc = cx->lc + (size_t)lf * cx->J;
        double *oc = cx->oc + (size_t)lf * cx->J * 12, *oo = cx->oo + (size_t)lf * cx->J * 12;
        for (uint32_t i = 0; i < count; i++) {
            uint32_t j = list ? list[i] : i;
            fk_joint(cx->par, j, loc, oc);
            double e = vertex_error(oo + 12 * (size_t)j, oc + 12 * (size_t)j, cx->D);
            if (e > worst) worst = e;
        }
    }
    return worst;
}

static double eval_levels(cctx *cx, uint32_t f0, uint32_t len, uint32_t stride, const uint8_t *lv)
{
    for (uint32_t k = 0; k < cx->T; k++) track_decode(cx, k, f0, len, stride, lv + 3 * k, NULL);
    return eval_joints(cx, len, NULL, cx->J);
}

/* Bit rates of one segment for one stride, within `target`; returns the sample bits
 * (DBL_MAX when even full precision exceeds the target). */
static double allocate(cctx *cx, uint32_t f0, uint32_t len, uint32_t stride, double target, uint8_t *lv)
{
    uint32_t T = cx->T, count = mareyi_mcl_sample_count(len, stride);
    memset(lv, TOP, 3 * (size_t)T);
    const uint8_t top3[3] = {TOP, TOP, TOP};
    double full = eval_levels(cx, f0, len, stride, lv);
    if (full > target) return DBL_MAX;
    /* Solo errors, every other track at full precision (cx->lc, cx->oc hold that state). */
    for (uint32_t k = 0; k < T; k++) {
        float *e = cx->errs + (size_t)k * NLEVELS;
        for (int L = 0; L < NLEVELS; L++) e[L] = FLT_MAX;
        e[TOP] = (float)full;
        uint32_t ns = subtree(cx, cx->tr[k].joint);
        for (int L = TOP - 1; L >= 0; L--) {
            const uint8_t l3[3] = {(uint8_t)L, (uint8_t)L, (uint8_t)L};
            track_decode(cx, k, f0, len, stride, l3, NULL);
            double err = eval_joints(cx, len, cx->sub, ns);
            e[L] = (float)err;
            if (err > target) break;
        }
        track_decode(cx, k, f0, len, stride, top3, NULL);
        eval_joints(cx, len, cx->sub, ns);
    }
    /* The factor k: the lowest rate whose solo error (and that of every higher rate) is
     * within k * target. */
    double lo = 0, hi = 1;
    uint8_t *best = cx->lv;
    memcpy(best, lv, 3 * (size_t)T);
    for (int it = 0; it < 9; it++) {
        double kf = it == 0 ? 1.0 : 0.5 * (lo + hi);
        for (uint32_t k = 0; k < T; k++) {
            const float *e = cx->errs + (size_t)k * NLEVELS;
            int L = TOP;
            while (L > 0 && e[L - 1] <= kf * target) L--;
            lv[3 * k] = lv[3 * k + 1] = lv[3 * k + 2] = (uint8_t)L;
        }
        double err = eval_levels(cx, f0, len, stride, lv);
        if (err <= target) {
            memcpy(best, lv, 3 * (size_t)T);
            lo = kf;
            if (it == 0) break;
        } else {
            hi = kf;
        }
    }
    memcpy(lv, best, 3 * (size_t)T);
    /* Greedy: lower each component by one rate while the combined error stays in bounds
     * (cx->lc and cx->oc hold the state of `lv` after this evaluation). */
    eval_levels(cx, f0, len, stride, lv);
    for (uint32_t i = 0; i < 6 * T; i++) {
        /* Two sweeps over the components: root to leaves, then leaves to root. */
        uint32_t e = i < 3 * T ? i : 6 * T - 1 - i, k = e / 3;
        uint32_t ns = subtree(cx, cx->tr[k].joint);
        while (lv[e] > 0) {
            lv[e]--;
            track_decode(cx, k, f0, len, stride, lv + 3 * k, NULL);
            if (eval_joints(cx, len, cx->sub, ns) > target) {
                lv[e]++;
                track_decode(cx, k, f0, len, stride, lv + 3 * k, NULL);
                eval_joints(cx, len, cx->sub, ns);
                break;
            }
        }
    }
    double total = 0;
    for (uint32_t e = 0; e < 3 * T; e++) total += (double)level_bits[lv[e]] * count;
    return total;
}

static marey_result process_segment(cctx *cx, uint32_t s, double target, bool full_precision, seg_result *out)
{
    uint32_t T = cx->T, J = cx->J;
    uint32_t f0 = s * F, len = f0 + F < cx->n - 1 ? F : cx->n - 1 - f0;
    for (uint32_t lf = 0; lf <= len; lf++) {
        memcpy(cx->lc + (size_t)lf * J, cx->orig + (size_t)(f0 + lf) * J, J * sizeof(marey_transform));
        fk_all(cx->par, J, cx->lc + (size_t)lf * J, cx->oo + (size_t)lf * J * 12);
    }
    for (uint32_t lf = 0; lf <= len; lf++)
        for (uint32_t j = 0; j < J; j++)
            for (int c = 0; c < 3; c++) {
                if (cx->kind[3 * j + (uint32_t)c] == MAREYI_MCL_ANIMATED) continue;
                float v[4];
                fixed_channel(cx, j, c, v);
                channel_set(&cx->lc[(size_t)lf * J + j], c, v);
            }
    /* Segment ranges, in 255ths of the clip range, rounded outwards. */
    for (uint32_t k = 0; k < T; k++)
        for (int c = 0; c < 3; c++) {
            float lo = FLT_MAX, hi = -FLT_MAX, mn = cx->tr[k].min[c], ext = cx->tr[k].ext[c];
            for (uint32_t lf = 0; lf <= len; lf++) {
                float v = cx->vals[((size_t)(f0 + lf) * T + k) * 3 + (size_t)c];
                lo = v < lo ? v : lo;
                hi = v > hi ? v : hi;
            }
            double nlo = ext > 0 ? (lo - mn) / (double)ext : 0, nhi = ext > 0 ? (hi - mn) / (double)ext : 0;
            int a = (int)floor(nlo * 255), b = (int)ceil(nhi * 255);
            a = a < 0 ? 0 : a > 255 ? 255 : a;
            b = b < a ? a : b > 255 ? 255 : b;
            cx->mn[3 * k + (uint32_t)c] = (uint8_t)a;
            cx->ex[3 * k + (uint32_t)c] = (uint8_t)(b - a);
        }
    uint8_t *lv = marey_arena_array(cx->arena, T ? 3 * (size_t)T : 1, 1);
    uint8_t *cand = marey_arena_array(cx->arena, T ? 3 * (size_t)T : 1, 1);
    if (!lv || !cand) return MAREY_ERROR_OUT_OF_MEMORY;
    double best = DBL_MAX;
    uint32_t best_stride = 1;
    memset(lv, TOP, 3 * (size_t)T);
    if (!full_precision && T) {
        int feasible = 0;
        for (uint32_t stride = F; stride >= 1 && feasible < 3; stride /= 2) {
            if (stride > 1 && stride > len) continue;
            memset(cand, TOP, 3 * (size_t)T);
            if (stride > 1 && eval_levels(cx, f0, len, stride, cand) > 0.8 * target) continue;
            feasible++;
            double bits = allocate(cx, f0, len, stride, target, cand);
            if (bits < best) {
                best = bits;
                best_stride = stride;
                memcpy(lv, cand, 3 * (size_t)T);
            }
            if (stride == 1) break;
        }
    }
    out->stride = best_stride;
    out->count = mareyi_mcl_sample_count(len, best_stride);
    out->bits = marey_arena_array(cx->arena, T ? 3 * (size_t)T : 1, 1);
    out->ranges = marey_arena_array(cx->arena, T ? (size_t)T * 6 : 1, 1);
    out->q = marey_arena_array(cx->arena, (size_t)out->count * (T ? T : 1) * 3, sizeof(uint32_t));
    if (!out->bits || !out->ranges || !out->q) return MAREY_ERROR_OUT_OF_MEMORY;
    uint32_t *q = marey_arena_array(cx->arena, (size_t)out->count * 3, sizeof(uint32_t));
    if (!q) return MAREY_ERROR_OUT_OF_MEMORY;
    for (uint32_t k = 0; k < T; k++) {
        for (int c = 0; c < 3; c++) {
            out->bits[3 * k + (uint32_t)c] = level_bits[lv[3 * k + (uint32_t)c]];
            out->ranges[6 * k + (uint32_t)c] = cx->mn[3 * k + (uint32_t)c];
            out->ranges[6 * k + 3 + (uint32_t)c] = cx->ex[3 * k + (uint32_t)c];
        }
        track_decode(cx, k, f0, len, best_stride, lv + 3 * k, q);
        for (uint32_t m = 0; m < out->count; m++)
            memcpy(out->q + ((size_t)m * T + k) * 3, q + 3 * m, 3 * sizeof(uint32_t));
    }
    return MAREY_OK;
}

/* ---- the whole clip ------------------------------------------------------------------------ */
static int cmp_float(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}

static void sample_original(const marey_clip *clip, const marey_skeleton *sk, float t, marey_curve_cursor *cur,
                            marey_transform *pose)
{
    marey_skeleton_rest_pose(sk, pose);
    marey_clip_sample(clip, t, MAREY_CLIP_CLAMP, cur, pose, sk->joint_count, NULL);
    for (uint32_t j = 0; j < sk->joint_count; j++) {
        marey_quat q = pose[j].rotation;
        float l = marey_quat_length(q);
        pose[j].rotation = l > 0 && isfinite(l) ? marey_quat_scale(q, 1.0f / l) : marey_quat_identity();
    }
}

static bool pose_finite(const marey_transform *p, uint32_t J)
{
    for (uint32_t j = 0; j < J; j++) {
        const float *f = &p[j].translation.x;
        for (int i = 0; i < 10; i++)
            if (!isfinite(f[i])) return false;
    }
    return true;
}

/* Classifies every channel with tolerance `tol` (first-order displacement: a rotation by
 * angle a moves the vertices below it by at most a R_j, R_j the reach of joint j). */
static void classify(cctx *cx, const double *reach, double tol)
{
    uint32_t J = cx->J, n = cx->n;
    for (uint32_t j = 0; j < J; j++)
        for (int c = 0; c < 3; c++) {
            double dev_id = 0, dev_c = 0;
            float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX}, r0[4];
            channel_get(&cx->orig[j], c, r0);
            for (uint32_t f = 0; f < n; f++) {
                float v[4];
                channel_get(&cx->orig[(size_t)f * J + j], c, v);
                for (int i = 0; i < 3; i++) {
                    lo[i] = v[i] < lo[i] ? v[i] : lo[i];
                    hi[i] = v[i] > hi[i] ? v[i] : hi[i];
                }
                if (c == MAREYI_MCL_ROTATION) {
                    double d = fabs((double)v[0] * r0[0] + (double)v[1] * r0[1] + (double)v[2] * r0[2] + (double)v[3] * r0[3]);
                    double a = 2 * acos(d > 1 ? 1 : d), aid = 2 * acos(fabs(v[3]) > 1 ? 1 : fabs((double)v[3]));
                    dev_c = fmax(dev_c, a * reach[j]);
                    dev_id = fmax(dev_id, aid * reach[j]);
                } else {
                    double base = c == MAREYI_MCL_SCALE ? 1.0 : 0.0, k = c == MAREYI_MCL_SCALE ? reach[j] : 1.0;
                    double d2 = 0;
                    for (int i = 0; i < 3; i++) d2 += (v[i] - base) * (v[i] - base);
                    dev_id = fmax(dev_id, sqrt(d2) * k);
                }
            }
            float *cv = cx->constv + (3 * j + (uint32_t)c) * 3;
            if (c != MAREYI_MCL_ROTATION) {
                double k = c == MAREYI_MCL_SCALE ? reach[j] : 1.0, d2 = 0;
                for (int i = 0; i < 3; i++) {
                    cv[i] = 0.5f * (lo[i] + hi[i]);
                    d2 += 0.25 * ((double)hi[i] - lo[i]) * ((double)hi[i] - lo[i]);
                }
                dev_c = sqrt(d2) * k;
            } else {
                memcpy(cv, r0, 3 * sizeof(float));
            }
            uint8_t kd = dev_id <= tol ? MAREYI_MCL_DEFAULT : dev_c <= tol ? MAREYI_MCL_CONSTANT : MAREYI_MCL_ANIMATED;
            cx->kind[3 * j + (uint32_t)c] = kd;
        }
}

/* The largest error of every grid frame with the default and constant channels applied
 * (animated ones exact). */
static double constants_error(cctx *cx, marey_transform *pose, double *o1, double *o2)
{
    double worst = 0;
    uint32_t J = cx->J;
    for (uint32_t f = 0; f < cx->n; f++) {
        const marey_transform *src = cx->orig + (size_t)f * J;
        memcpy(pose, src, J * sizeof *pose);
        for (uint32_t j = 0; j < J; j++)
            for (int c = 0; c < 3; c++) {
                if (cx->kind[3 * j + (uint32_t)c] == MAREYI_MCL_ANIMATED) continue;
                float v[4];
                fixed_channel(cx, j, c, v);
                channel_set(&pose[j], c, v);
            }
        fk_all(cx->par, J, src, o1);
        fk_all(cx->par, J, pose, o2);
        for (uint32_t j = 0; j < J; j++) worst = fmax(worst, vertex_error(o1 + 12 * j, o2 + 12 * j, cx->D));
    }
    return worst;
}

/* Time of grid frame f: f * period, the last frame at the duration. */
static float frame_time(const cctx *cx, double dur, uint32_t f)
{
    return f + 1 < cx->n ? (float)(f * cx->period) : (float)dur;
}

/* The largest error midway between grid frames of linear interpolation (nlerp for
 * rotations, held for step tracks) of the exact grid samples. */
static double grid_error(cctx *cx, const marey_clip *clip, const marey_skeleton *sk, double dur,
                         marey_curve_cursor *cur, marey_transform *pose, double *o1, double *o2)
{
    uint32_t J = cx->J;
    double worst = 0;
    memset(cur, 0, (clip->track_count ? clip->track_count : 1) * sizeof *cur);
    marey_transform *mid = pose + J;
    for (uint32_t f = 0; f + 1 < cx->n; f++) {
        float ta = frame_time(cx, dur, f), tb = frame_time(cx, dur, f + 1);
        sample_original(clip, sk, 0.5f * (ta + tb), cur, pose);
        const marey_transform *a = cx->orig + (size_t)f * J, *b = a + J;
        for (uint32_t j = 0; j < J; j++) {
            float va[4], vb[4], v[4];
            mid[j] = pose[j];
            for (int c = 0; c < 3; c++) {
                channel_get(&a[j], c, va);
                channel_get(&b[j], c, vb);
                mareyi_mcl_blend(va, vb, 0.5f, c == MAREYI_MCL_ROTATION, cx->step[3 * j + (uint32_t)c], v);
                channel_set(&mid[j], c, v);
            }
        }
        fk_all(cx->par, J, pose, o1);
        fk_all(cx->par, J, mid, o2);
        for (uint32_t j = 0; j < J; j++) worst = fmax(worst, vertex_error(o1 + 12 * j, o2 + 12 * j, cx->D));
    }
    return worst;
}

marey_result marey_clip_compress(const marey_skeleton *sk, const marey_clip *clip,
                                 const marey_compress_options *options, marey_buffer *out,
                                 marey_compress_stats *stats, marey_error *error)
{
    if (out) memset(out, 0, sizeof *out);
    if (stats) memset(stats, 0, sizeof *stats);
    if (!sk || !clip || !out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "skeleton, clip and out must not be NULL");
    marey_compress_options opt = options ? *options : (marey_compress_options){0};
    if (!isfinite(opt.error) || opt.error < 0 || !isfinite(opt.distance) || opt.distance < 0 ||
        !isfinite(opt.sample_rate) || opt.sample_rate < 0)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "error, distance and sample_rate must be finite and >= 0");
    if (clip->track_count && !clip->tracks)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "track_count %u but tracks is NULL", clip->track_count);
    marey_result r = marey_skeleton_validate(sk, error);
    if (r != MAREY_OK) return r;
    uint32_t J = sk->joint_count;
    if (J == 0 || J > 65535) return mareyi_fail(error, MAREY_ERROR_LIMIT, "%u joints: .mcl holds 1 to 65535", J);
    if (!isfinite(clip->duration) || clip->duration < 0)
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "clip duration %g", (double)clip->duration);

    marey_arena arena;
    marey_arena_init(&arena, &opt.allocator, 0);
    cctx cx = {0};
    cx.arena = &arena;
    cx.J = J;
    cx.par = sk->parents;
    uint32_t skipped = 0;
    double min_dt = DBL_MAX;
    uint32_t densest = 0;
    for (uint32_t i = 0; i < clip->track_count; i++) {
        const marey_track *tr = &clip->tracks[i];
        if (tr->path >= MAREY_TRACK_WEIGHTS || tr->joint >= J) {
            skipped++;
            continue;
        }
        marey_error ce = {0};
        if (marey_curve_validate(&tr->curve, &ce) != MAREY_OK) {
            marey_arena_free(&arena);
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "tracks[%u] (joint %u): %s", i, tr->joint,
                               ce.message);
        }
        /* The keys' own rate from the track with the most keys: its span over its
         * intervals (one rounding of the span, not one per key difference). */
        uint32_t kc = tr->curve.key_count;
        if (kc >= 2 && kc > densest) {
            double span = (double)tr->curve.times[kc - 1] - tr->curve.times[0];
            if (span > 1e-6) {
                densest = kc;
                min_dt = span / (kc - 1);
            }
        }
    }
    /* Rest pose: height, reach of every joint. */
    marey_transform *pose = marey_arena_array(&arena, 2 * (size_t)J, sizeof *pose);
    double *o1 = marey_arena_array(&arena, (size_t)J * 12, sizeof(double));
    double *o2 = marey_arena_array(&arena, (size_t)J * 12, sizeof(double));
    double *reach = marey_arena_array(&arena, J, sizeof(double));
    marey_curve_cursor *cur = marey_arena_array(&arena, clip->track_count ? clip->track_count : 1, sizeof *cur);
    if (!pose || !o1 || !o2 || !reach || !cur) goto oom;
    marey_skeleton_rest_pose(sk, pose);
    for (uint32_t j = 0; j < J; j++) pose[j].rotation = marey_quat_normalize(pose[j].rotation);
    fk_all(cx.par, J, pose, o1);
    double bmin[3] = {DBL_MAX, DBL_MAX, DBL_MAX}, bmax[3] = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
    for (uint32_t j = 0; j < J; j++)
        for (int i = 0; i < 3; i++) {
            bmin[i] = fmin(bmin[i], o1[12 * j + 9 + (uint32_t)i]);
            bmax[i] = fmax(bmax[i], o1[12 * j + 9 + (uint32_t)i]);
        }
    double height = fmax(bmax[0] - bmin[0], fmax(bmax[1] - bmin[1], bmax[2] - bmin[2]));
    if (!(height > 0) || !isfinite(height)) height = 1.0;
    cx.E = opt.error > 0 ? opt.error : (float)(height / 18000.0);
    cx.D = opt.distance > 0 ? opt.distance : (float)(height / 60.0);
    for (uint32_t j = 0; j < J; j++) reach[j] = cx.D;
    for (uint32_t k = 0; k < J; k++)
        for (int32_t a = (int32_t)k; a >= 0; a = cx.par[a]) {
            double d = 0;
            for (int i = 0; i < 3; i++) {
                double x = o1[12 * k + 9 + (uint32_t)i] - o1[12 * (uint32_t)a + 9 + (uint32_t)i];
                d += x * x;
            }
            reach[a] = fmax(reach[a], sqrt(d) + cx.D);
        }

    /* The grid: the lowest common frame rate (or the keys' own) on which every key time
     * lies, raised to at least 30 Hz by a whole factor; 240 Hz when none fits. Frame i is
     * at i / rate, the last frame at the duration. Then, while linear interpolation of
     * exact grid samples misses the clip by more than a quarter of the bound midway
     * between frames (cubic curves), the rate doubles (up to 3 times). */
    double dur = clip->duration, rate = opt.sample_rate;
    if (!(rate > 0)) {
        const double cands[] = {min_dt < DBL_MAX ? 1.0 / min_dt : 30.0,
                                24, 25, 30, 48, 50, 60, 100, 120, 240};
        rate = 0;
        for (size_t ci = 0; ci < sizeof cands / sizeof *cands; ci++) {
            double rc = cands[ci];
            if (!(rc > 0) || rc > 240 || (rate > 0 && rc >= rate)) continue;
            bool aligned = true;
            for (uint32_t i = 0; i < clip->track_count && aligned; i++) {
                const marey_track *tr = &clip->tracks[i];
                if (tr->path >= MAREY_TRACK_WEIGHTS || tr->joint >= J) continue;
                for (uint32_t k = 0; k < tr->curve.key_count && aligned; k++) {
                    double x = tr->curve.times[k] * rc;
                    aligned = fabs(x - floor(x + 0.5)) <= 1e-3 || fabs((double)tr->curve.times[k] - dur) <= 1e-6;
                }
            }
            if (aligned) rate = rc;
        }
        if (!(rate > 0)) rate = 240;
        if (rate < 30) rate *= ceil(30.0 / rate - 1e-9);
    }
    cx.kind = marey_arena_array(&arena, (size_t)J * 3, 1);
    cx.step = marey_arena_array(&arena, (size_t)J * 3, 1);
    cx.constv = marey_arena_array(&arena, (size_t)J * 9, sizeof(float));
    if (!cx.kind || !cx.step || !cx.constv) goto oom;
    for (uint32_t i = 0; i < clip->track_count; i++) {
        const marey_track *tr = &clip->tracks[i];
        if (tr->path < MAREY_TRACK_WEIGHTS && tr->joint < J)
            cx.step[3 * tr->joint + (uint32_t)tr->path] = tr->curve.interp == MAREY_INTERP_STEP;
    }
    /* Doubling pays for curves (cubic: the midpoint error falls 4 times a doubling); where
     * it falls by less than half (rotations of 90 degrees and more between keys, which
     * nlerp follows less closely than slerp) the previous rate is kept. */
    uint32_t n = 0, raw_frames = 0;
    double prev_err = DBL_MAX;
    bool revert = false;
    for (int doubling = 0;; doubling++) {
        double frames = dur > 0 ? ceil(dur * rate - 1e-4) : 0;
        if (frames + 1 > (double)(1u << 24)) {
            marey_arena_free(&arena);
            return mareyi_fail(error, MAREY_ERROR_LIMIT, "%.0f grid frames: more than 2^24", frames + 1);
        }
        n = cx.n = (uint32_t)frames + 1;
        if (doubling == 0) raw_frames = n;
        cx.period = frames > 0 ? 1.0 / rate : 0;
        cx.orig = marey_arena_array(&arena, (size_t)n * J, sizeof(marey_transform));
        if (!cx.orig) goto oom;
        memset(cur, 0, (clip->track_count ? clip->track_count : 1) * sizeof *cur);
        for (uint32_t f = 0; f < n; f++) {
            marey_transform *p = cx.orig + (size_t)f * J;
            sample_original(clip, sk, frame_time(&cx, dur, f), cur, p);
            if (!pose_finite(p, J)) {
                marey_arena_free(&arena);
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "the clip gives a non-finite pose at %g s",
                                   (double)frame_time(&cx, dur, f));
            }
        }
        if (revert || opt.sample_rate > 0 || doubling >= 3 || n < 2) break;
        double ge = grid_error(&cx, clip, sk, dur, cur, pose, o1, o2);
        if (ge <= 0.25 * cx.E) break;
        if (ge > 0.5 * prev_err) {
            rate *= 0.5; /* back to the previous grid, and stop */
            revert = true;
            continue;
        }
        prev_err = ge;
        rate *= 2;
    }
    /* Channels: the tolerance shrinks until default and constant channels together keep
     * every vertex within a quarter of the bound. */
    {
        double tol = cx.E / 16.0;
        for (int it = 0;; it++) {
            classify(&cx, reach, it < 6 ? tol : 0.0);
            if (it >= 6 || constants_error(&cx, pose, o1, o2) <= 0.25 * cx.E) break;
            tol *= 0.25;
        }
    }
    uint32_t T = 0, nconst = 0, ndef = 0;
    for (uint32_t c = 0; c < J * 3; c++) {
        T += cx.kind[c] == MAREYI_MCL_ANIMATED;
        nconst += cx.kind[c] == MAREYI_MCL_CONSTANT;
        ndef += cx.kind[c] == MAREYI_MCL_DEFAULT;
    }
    cx.T = T;
    cx.tr = marey_arena_array(&arena, T ? T : 1, sizeof *cx.tr);
    cx.vals = marey_arena_array(&arena, (size_t)n * (T ? T : 1) * 3, sizeof(float));
    if (!cx.tr || !cx.vals) goto oom;
    {
        uint32_t k = 0;
        for (uint32_t j = 0; j < J; j++)
            for (int c = 0; c < 3; c++) {
                if (cx.kind[3 * j + (uint32_t)c] != MAREYI_MCL_ANIMATED) continue;
                struct mareyi_mcl_track *tr = &cx.tr[k];
                tr->joint = j;
                tr->channel = (uint8_t)c;
                tr->step = cx.step[3 * j + (uint32_t)c];
                tr->basis[3] = 1.0f;
                if (c == MAREYI_MCL_ROTATION) choose_basis(cx.orig, n, J, j, tr);
                float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
                for (uint32_t f = 0; f < n; f++) {
                    float v[4];
                    channel_get(&cx.orig[(size_t)f * J + j], c, v);
                    if (tr->relative) relative_value(tr->basis, v);
                    float *d = cx.vals + ((size_t)f * T + k) * 3;
                    for (int i = 0; i < 3; i++) {
                        d[i] = v[i];
                        lo[i] = v[i] < lo[i] ? v[i] : lo[i];
                        hi[i] = v[i] > hi[i] ? v[i] : hi[i];
                    }
                }
                for (int i = 0; i < 3; i++) {
                    tr->min[i] = lo[i];
                    /* Rounded up so that min + ext covers hi in float. */
                    tr->ext[i] = nextafterf(hi[i] - lo[i], FLT_MAX);
                    if (hi[i] == lo[i]) tr->ext[i] = 0;
                }
                k++;
            }
    }
    uint32_t S = n <= 1 ? 1 : (n - 1 + F - 1) / F;
    cx.oo = marey_arena_array(&arena, (size_t)(F + 1) * J * 12, sizeof(double));
    cx.oc = marey_arena_array(&arena, (size_t)(F + 1) * J * 12, sizeof(double));
    cx.lc = marey_arena_array(&arena, (size_t)(F + 1) * J, sizeof(marey_transform));
    cx.mn = marey_arena_array(&arena, (size_t)(T ? T : 1) * 3, 1);
    cx.ex = marey_arena_array(&arena, (size_t)(T ? T : 1) * 3, 1);
    cx.lv = marey_arena_array(&arena, T ? 3 * (size_t)T : 1, 1);
    cx.errs = marey_arena_array(&arena, (size_t)(T ? T : 1) * NLEVELS, sizeof(float));
    cx.sub = marey_arena_array(&arena, J, sizeof(uint32_t));
    cx.mark = marey_arena_array(&arena, J, 1);
    cx.dec = marey_arena_array(&arena, (F + 2) * 4, sizeof(float));
    seg_result *segs = marey_arena_array(&arena, S, sizeof *segs);
    mareyi_mcl_segment_desc *sd = marey_arena_array(&arena, S, sizeof *sd);
    uint8_t *refine = marey_arena_array(&arena, S, 1);
    uint8_t *bad = marey_arena_array(&arena, S, 1);
    size_t nsamp = (size_t)(2 * n - 1) * J;
    float *all_err = marey_arena_array(&arena, nsamp, sizeof(float));
    if (!cx.oo || !cx.oc || !cx.lc || !cx.mn || !cx.ex || !cx.lv || !cx.errs || !cx.sub || !cx.mark || !cx.dec ||
        !segs || !sd || !refine || !bad || !all_err)
        goto oom;
    /* The target inside the compressor: 95% of the bound at grid frames, the rest for the
     * final check midway between them. */
    for (uint32_t s = 0; s < S; s++) {
        r = process_segment(&cx, s, 0.95 * cx.E, false, &segs[s]);
        if (r != MAREY_OK) goto oom;
    }
    marey_buffer buf = {0};
    double max_err = 0;
    uint32_t refinements = 0;
    for (int round = 0;; round++) {
        for (uint32_t s = 0; s < S; s++)
            sd[s] = (mareyi_mcl_segment_desc){segs[s].stride, segs[s].count, segs[s].bits, segs[s].ranges, segs[s].q};
        const char *name = clip->name ? clip->name : "";
        mareyi_mcl_desc desc = {name, J, sk->parents, sk->names, cx.kind, cx.constv, T, cx.tr, n, S,
                                cx.period, clip->duration, cx.E, cx.D, sd};
        marey_buffer_free(&buf);
        r = mareyi_mcl_write(&desc, &opt.allocator, &buf, error);
        if (r != MAREY_OK) {
            marey_arena_free(&arena);
            return r;
        }
        /* Measure the result with the runtime, at grid frames and midway between. */
        marey_mcl *m = NULL;
        marey_mcl_cursor mc = {0};
        r = marey_mcl_load_memory(buf.data, buf.size, &opt.allocator, &m, error);
        if (r == MAREY_OK) r = marey_mcl_cursor_init(&mc, m, &opt.allocator);
        if (r != MAREY_OK) {
            marey_mcl_free(m);
            marey_buffer_free(&buf);
            marey_arena_free(&arena);
            return r == MAREY_ERROR_OUT_OF_MEMORY ? mareyi_fail(error, r, "out of memory") : r;
        }
        memset(bad, 0, S);
        memset(cur, 0, (clip->track_count ? clip->track_count : 1) * sizeof *cur);
        max_err = 0;
        size_t ne = 0;
        for (uint32_t h = 0; h < 2 * n - 1; h++) {
            double tt = h & 1 ? 0.5 * ((double)frame_time(&cx, dur, h / 2) + frame_time(&cx, dur, h / 2 + 1))
                              : (double)frame_time(&cx, dur, h / 2);
            const marey_transform *ref = cx.orig + (size_t)(h / 2) * J;
            if (h & 1) {
                sample_original(clip, sk, (float)tt, cur, pose);
                ref = pose;
            }
            fk_all(cx.par, J, ref, o1);
            marey_transform *dec = cx.lc; /* scratch of J transforms at least */
            marey_mcl_sample(m, (float)tt, MAREY_CLIP_CLAMP, &mc, dec, J);
            fk_all(cx.par, J, dec, o2);
            double worst = 0;
            for (uint32_t j = 0; j < J; j++) {
                double e = vertex_error(o1 + 12 * j, o2 + 12 * j, cx.D);
                all_err[ne++] = (float)e;
                worst = fmax(worst, e);
            }
            max_err = fmax(max_err, worst);
            if (worst > cx.E) {
                uint32_t s = (h / 2) / F;
                bad[s < S ? s : S - 1] = 1;
            }
        }
        marey_mcl_cursor_free(&mc);
        marey_mcl_free(m);
        bool any = false;
        for (uint32_t s = 0; s < S; s++) any |= bad[s] && refine[s] < 4;
        if (!any) break;
        for (uint32_t s = 0; s < S; s++) {
            if (!bad[s] || refine[s] >= 4) continue;
            refine[s]++;
            refinements++;
            r = process_segment(&cx, s, 0.95 * cx.E * pow(0.4, refine[s]), refine[s] >= 4, &segs[s]);
            if (r != MAREY_OK) {
                marey_buffer_free(&buf);
                goto oom;
            }
        }
    }
    if (stats) {
        qsort(all_err, nsamp, sizeof *all_err, cmp_float);
        stats->height = (float)height;
        stats->error = cx.E;
        stats->distance = cx.D;
        stats->sample_rate = cx.period > 0 ? (float)(1.0 / cx.period) : 0.0f;
        stats->frame_count = n;
        stats->segment_count = S;
        stats->joint_count = J;
        stats->animated_channels = T;
        stats->constant_channels = nconst;
        stats->default_channels = ndef;
        stats->skipped_tracks = skipped;
        stats->raw_size = (size_t)raw_frames * J * 10 * sizeof(float);
        stats->compressed_size = buf.size;
        stats->max_error = (float)max_err;
        stats->p99_error = all_err[(size_t)floor(0.99 * (double)(nsamp - 1))];
        stats->refinements = refinements;
    }
    *out = buf;
    marey_arena_free(&arena);
    return MAREY_OK;
oom:
    marey_arena_free(&arena);
    return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
}
