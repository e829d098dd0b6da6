/* BVH writer: a skeleton and one clip back to HIERARCHY + MOTION text.
 *
 * The clip is sampled at i × frame_time. Rotations become Euler angles in each joint's
 * order; a rotation has two angle triples (and every 2π turn of each angle), and the
 * writer keeps the one closest to the previous frame, so curves stay continuous where
 * the principal values would jump by 360° or flip branch. */
#include "bvh_internal.h"
#include "marey/bvh.h"
#include "services.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h> /* strtod */
#include <string.h>

/* Text goes into a strbuf (sticky failure: checked once at the end). */
typedef mareyi_strbuf wbuf;

static void wput(wbuf *b, const char *s, size_t n) { mareyi_strbuf_append(b, s, n); }

#define wprintf_ mareyi_strbuf_printf

static void wnum(wbuf *b, double v, int precision)
{
    if (v == 0.0) v = 0.0; /* no "-0" */
    mareyi_strbuf_printf(b, "%.*g", precision, v);
}

static void windent(wbuf *b, uint32_t depth)
{
    for (uint32_t i = 0; i < depth; i++) wput(b, "\t", 1);
}

typedef enum { KIND_JOINT, KIND_END } joint_kind;

typedef struct wjoint {
    joint_kind kind;
    uint32_t depth;
    uint8_t channels[6];
    uint32_t channel_count;
    marey_euler_order order;
    int rot_index[3];  /* channel slot of the order's i-th angle, or -1 when not listed */
    int32_t ttrack, rtrack;
    marey_curve_cursor tcur, rcur;
    double prev[3]; /* angles written for the previous frame (radians) */
} wjoint;

static const char *const dof_names[MAREY_DOF_COUNT] = {
    "Xposition", "Yposition", "Zposition", "Xrotation", "Yrotation", "Zrotation"};

/* The blanks the reader trims around a joint name (bvh_read.c's is_blank). */
static bool bvh_name_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}

static bool is_end_site_name(const char *name)
{
    return name && strstr(name, "/EndSite") != NULL;
}

/* (-π, π] around `ref`: x + 2πk closest to ref. */
static double unwrap(double x, double ref)
{
    const double two_pi = 2.0 * MAREY_PI;
    return x + two_pi * floor((ref - x) / two_pi + 0.5);
}

/* q(a0) q(a1) q(a2) in double, for the axes of `order`. */
static void euler_quat_d(const double ang[3], const int axes[3], double q[4])
{
    q[0] = q[1] = q[2] = 0.0;
    q[3] = 1.0;
    for (int i = 0; i < 3; i++) {
        double e[3] = {0, 0, 0}, c = cos(ang[i] * 0.5);
        e[axes[i]] = sin(ang[i] * 0.5);
        double r[4] = {q[3] * e[0] + q[0] * c + q[1] * e[2] - q[2] * e[1],
                       q[3] * e[1] - q[0] * e[2] + q[1] * c + q[2] * e[0],
                       q[3] * e[2] + q[0] * e[1] - q[1] * e[0] + q[2] * c,
                       q[3] * c - q[0] * e[0] - q[1] * e[1] - q[2] * e[2]};
        memcpy(q, r, sizeof r);
    }
}

/* The angle triple for `q` in `order` closest to the previous frame's.
 *
 * Candidates: the principal triple of marey_euler_from_quat and the other branch of the
 * same rotation — Tait-Bryan (a, b, c) ≡ (a + π, π − b, c + π), proper Euler
 * (a, b, c) ≡ (a + π, −b, c + π) — each angle moved by whole turns towards the previous
 * frame. Near gimbal lock (the middle angle within ~0.6° of its limit) the first and
 * third angles are ill-conditioned separately (only their sum or difference is
 * defined), so two more candidates keep the third angle of the previous frame and give
 * the difference to the first; they are used only when they reproduce q to 1e-6 rad
 * (checked in double). Angles not written (a channel list shorter than three) must stay
 * at 0, so a candidate that moves them is refused by a large weight. */
static void choose_angles(wjoint *w, marey_quat q)
{
    marey_vec3 e;
    marey_euler_from_quat(q, w->order, &e);
    bool proper = w->order >= MAREY_EULER_XYX;
    double cand[6][3];
    int nc = 0;
    double p[3] = {e.x, e.y, e.z};
    double middle_cos = proper ? sin(p[1]) : cos(p[1]);
    memcpy(cand[nc++], p, sizeof p);
    if (fabs(middle_cos) < 1e-2 && w->rot_index[2] >= 0) {
        int axes[3];
        marey_euler_order_axes(w->order, axes);
        double qd[4] = {q.x, q.y, q.z, q.w}, l = 0;
        for (int k = 0; k < 4; k++) l += qd[k] * qd[k];
        l = sqrt(l);
        for (int k = 0; k < 4; k++) qd[k] /= l;
        for (int s = -1; s <= 1; s += 2) {
            double c[3] = {p[0] + s * (w->prev[2] - p[2]), p[1], w->prev[2]};
            double qc[4];
            euler_quat_d(c, axes, qc);
            double dot = fabs(qc[0] * qd[0] + qc[1] * qd[1] + qc[2] * qd[2] + qc[3] * qd[3]);
            /* 1 − |cos(θ/2)| ≈ θ²/8: θ below 1e-6 rad. */
            if (1.0 - dot < 1.25e-13) memcpy(cand[nc++], c, sizeof c);
        }
    }
    for (int k = 0, m = nc; k < m; k++) {
        double *c = cand[nc++];
        c[0] = cand[k][0] + MAREY_PI;
        c[1] = proper ? -cand[k][1] : MAREY_PI - cand[k][1];
        c[2] = cand[k][2] + MAREY_PI;
    }
    double best = INFINITY;
    double out[3] = {p[0], p[1], p[2]};
    for (int c = 0; c < nc; c++) {
        double cost = 0.0, v[3];
        for (int i = 0; i < 3; i++) {
            if (w->rot_index[i] >= 0) {
                v[i] = unwrap(cand[c][i], w->prev[i]);
                cost += (v[i] - w->prev[i]) * (v[i] - w->prev[i]);
            } else {
                v[i] = unwrap(cand[c][i], 0.0);
                cost += 1e6 * v[i] * v[i];
            }
        }
        if (cost < best) {
            best = cost;
            memcpy(out, v, sizeof out);
        }
    }
    memcpy(w->prev, out, sizeof out);
}

/* Value of a track at time t: the key itself when t is a key time (the common case of a
 * BVH-sourced clip written at its own rate), else the curve evaluator. */
static void sample(const marey_curve *c, float t, uint32_t frame, marey_curve_cursor *cur,
                   float *out)
{
    if (frame < c->key_count && c->times[frame] == t) {
        memcpy(out, c->values + (size_t)frame * c->dim, c->dim * sizeof(float));
        cur->key = frame;
        return;
    }
    marey_curve_eval(c, t, cur, out, NULL);
}

/* The clip's frame time: the mean key spacing of its first multi-key track, shortened to
 * the fewest significant digits (6 to 9) that give back every key time as
 * (float)(k × ft) — so a loaded "Frame Time: 0.00833333" is written the same. */
static double clip_frame_time(const marey_clip *clip)
{
    for (uint32_t i = 0; clip && i < clip->track_count; i++) {
        const marey_curve *c = &clip->tracks[i].curve;
        if (c->key_count < 2 || !c->times) continue;
        uint32_t n = c->key_count;
        double ft = ((double)c->times[n - 1] - (double)c->times[0]) / (double)(n - 1);
        if (!(ft > 0.0) || c->times[0] != 0.0f) return ft > 0.0 ? ft : 1.0 / 30.0;
        for (int digits = 6; digits <= 9; digits++) {
            char buf[64];
            snprintf(buf, sizeof buf, "%.*g", digits, ft);
            double cand = strtod(buf, NULL);
            bool ok = cand > 0.0;
            for (uint32_t k = 0; ok && k < n; k++)
                if ((float)((double)k * cand) != c->times[k]) ok = false;
            if (ok) return cand;
        }
        return ft;
    }
    return 1.0 / 30.0;
}

marey_result marey_bvh_write_memory(const marey_asset *asset,
                                    const marey_bvh_write_options *options, marey_buffer *out,
                                    marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (out) memset(out, 0, sizeof *out);
    if (!asset || !out)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "marey_bvh_write_memory: NULL asset or out");
    marey_bvh_write_options opt;
    memset(&opt, 0, sizeof opt);
    if (options) opt = *options;
    mareyi_warn_sink warn = {opt.warning, opt.warning_user, 0};
    if (opt.warning_count) *opt.warning_count = 0;
    const marey_skeleton *sk = &asset->skeleton;
    uint32_t n = sk->joint_count;
    if (n == 0 || !sk->parents || !sk->rest)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "the asset has no skeleton to write as BVH");
    int precision = opt.precision > 0 ? opt.precision : 9;
    if (precision > 17) precision = 17;
    const marey_clip *clip = NULL;
    if (asset->clip_count > 0) {
        if (opt.clip >= asset->clip_count)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                               "clip %u does not exist (the asset has %u)", opt.clip,
                               asset->clip_count);
        clip = &asset->clips[opt.clip];
    }
    for (uint32_t j = 0; j < n; j++)
        if (sk->parents[j] >= (int32_t)j)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "joint %u comes before its parent %d", j, sk->parents[j]);
    bool from_bvh = asset->format == MAREY_FORMAT_BVH && asset->joint_nodes && asset->nodes;

    const marey_allocator *al = &opt.allocator;
    /* Scratch: the joints' plans, then five index arrays of n. */
    size_t bytes = (size_t)n * (sizeof(wjoint) + 5 * sizeof(uint32_t));
    unsigned char *mem = (unsigned char *)marey_alloc(al, bytes);
    if (!mem) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    memset(mem, 0, bytes);
    wjoint *wj = (wjoint *)mem;
    uint32_t *order = (uint32_t *)(mem + (size_t)n * sizeof(wjoint));
    uint32_t *nchildren = order + n;
    uint32_t *child_start = nchildren + n;
    uint32_t *children = child_start + n; /* children of each joint, grouped by parent */
    uint32_t *stack = children + n;

    /* Tracks of each joint (the first one found for each path). */
    for (uint32_t j = 0; j < n; j++) wj[j].ttrack = wj[j].rtrack = -1;
    uint32_t unwritten = 0; /* tracks BVH has no channel for, or that are not usable */
    for (uint32_t i = 0; clip && i < clip->track_count; i++) {
        const marey_track *tk = &clip->tracks[i];
        if (tk->joint >= n || tk->curve.key_count == 0 || !tk->curve.times || !tk->curve.values) {
            unwritten++;
            continue;
        }
        if (tk->path == MAREY_TRACK_TRANSLATION && tk->curve.dim == 3 &&
            wj[tk->joint].ttrack < 0)
            wj[tk->joint].ttrack = (int32_t)i;
        else if (tk->path == MAREY_TRACK_ROTATION && tk->curve.dim == 4 && wj[tk->joint].rtrack < 0)
            wj[tk->joint].rtrack = (int32_t)i;
        else
            unwritten++;
    }
    if (unwritten)
        mareyi_warn(&warn, MAREY_WARNING_UNSUPPORTED, NULL, 0,
                    "%u of the clip's %u tracks are not written (scale, morph weights, a "
                    "second track of one joint, or no joint or keys)",
                    unwritten, clip->track_count);

    /* Depth-first order with children in skeleton order: a counting sort of the joints
     * by parent, then a walk with an explicit stack (children pushed in reverse). */
    for (uint32_t j = 0; j < n; j++)
        if (sk->parents[j] >= 0) nchildren[sk->parents[j]]++;
    for (uint32_t j = 0, acc = 0; j < n; j++) {
        child_start[j] = acc;
        acc += nchildren[j];
    }
    for (uint32_t j = 0; j < n; j++) wj[j].depth = 0; /* used as fill counters first */
    for (uint32_t j = 0; j < n; j++) {
        int32_t p = sk->parents[j];
        if (p >= 0) children[child_start[p] + wj[p].depth++] = j;
    }
    {
        uint32_t at = 0, sp = 0;
        for (uint32_t r = n; r-- > 0;)
            if (sk->parents[r] < 0) stack[sp++] = r;
        while (sp > 0) {
            uint32_t j = stack[--sp];
            order[at++] = j;
            wj[j].depth = sk->parents[j] >= 0 ? wj[sk->parents[j]].depth + 1 : 0;
            for (uint32_t c = nchildren[j]; c-- > 0;) stack[sp++] = children[child_start[j] + c];
        }
    }

    /* Channels of each joint. */
    for (uint32_t j = 0; j < n; j++) {
        wjoint *w = &wj[j];
        const marey_node *nd = from_bvh ? &asset->nodes[asset->joint_nodes[j]] : NULL;
        for (int i = 0; i < 3; i++) w->rot_index[i] = -1;
        if (from_bvh) {
            if (nd->channel_count == 0 && nchildren[j] == 0 && sk->parents[j] >= 0 &&
                is_end_site_name(nd->name)) {
                w->kind = KIND_END;
                continue;
            }
            uint32_t rotations;
            bool ok = mareyi_bvh_channel_order(nd->channels, nd->channel_count, &w->order,
                                               &rotations);
            uint32_t m = 0;
            if (ok) {
                int slot = 0;
                for (uint32_t c = 0; c < nd->channel_count && c < 6; c++) {
                    w->channels[m] = nd->channels[c];
                    if (nd->channels[c] >= MAREY_DOF_RX) w->rot_index[slot++] = (int)m;
                    m++;
                }
            } else {
                /* Positions as listed, then the three rotations of the joint's order. */
                w->order = nd->euler_order < MAREY_EULER_ORDER_COUNT ? nd->euler_order
                                                                     : MAREY_EULER_ZXY;
                for (uint32_t c = 0; c < nd->channel_count && c < 6; c++)
                    if (nd->channels[c] < MAREY_DOF_RX) w->channels[m++] = nd->channels[c];
                int axes[3];
                marey_euler_order_axes(w->order, axes);
                for (int i = 0; i < 3 && m < 6; i++) {
                    w->rot_index[i] = (int)m;
                    w->channels[m++] = (uint8_t)(MAREY_DOF_RX + axes[i]);
                }
            }
            w->channel_count = m;
        } else {
            if (nchildren[j] == 0 && sk->parents[j] >= 0 && w->ttrack < 0 && w->rtrack < 0) {
                w->kind = KIND_END;
                continue;
            }
            uint32_t m = 0;
            if (sk->parents[j] < 0 || w->ttrack >= 0)
                for (int i = 0; i < 3; i++) w->channels[m++] = (uint8_t)(MAREY_DOF_TX + i);
            w->order = MAREY_EULER_ZXY;
            static const uint8_t zxy[3] = {MAREY_DOF_RZ, MAREY_DOF_RX, MAREY_DOF_RY};
            for (int i = 0; i < 3; i++) {
                w->rot_index[i] = (int)m;
                w->channels[m++] = zxy[i];
            }
            w->channel_count = m;
        }
    }

    wbuf b;
    mareyi_strbuf_init(&b, al);
    wput(&b, "HIERARCHY\n", 10);
    uint32_t open = 0; /* braces open */
    for (uint32_t k = 0; k < n; k++) {
        uint32_t j = order[k];
        wjoint *w = &wj[j];
        while (open > w->depth) {
            open--;
            windent(&b, open);
            wput(&b, "}\n", 2);
        }
        windent(&b, w->depth);
        const char *name = sk->names ? sk->names[j] : NULL;
        if (from_bvh) name = asset->nodes[asset->joint_nodes[j]].name;
        if (w->kind == KIND_END) {
            wput(&b, "End Site\n", 9);
        } else {
            wprintf_(&b, "%s ", sk->parents[j] < 0 ? "ROOT" : "JOINT");
            /* The reader takes the rest of the line, trimmed of blanks, as the name, and a
             * last '{' as the joint's opening brace. So a name is written on one line
             * (line breaks become underscores), without its leading and trailing blanks,
             * and a last '{' becomes '_': the file then reads back with the same joints.
             * A name with nothing left is written as jointN. Changed names are warned of. */
            const char *s0 = name ? name : "", *s1 = s0 + strlen(s0);
            while (s0 < s1 && bvh_name_blank(*s0)) s0++;
            while (s1 > s0 && bvh_name_blank(s1[-1])) s1--;
            bool changed = name && (s0 != name || *s1 != '\0');
            if (s0 == s1) {
                wprintf_(&b, "joint%u\n", j);
            } else {
                for (const char *c = s0; c < s1; c++) {
                    char ch = *c;
                    if (ch == '\n' || ch == '\r' || (c + 1 == s1 && ch == '{')) {
                        ch = '_';
                        changed = true;
                    }
                    wput(&b, &ch, 1);
                }
                wput(&b, "\n", 1);
            }
            if (changed)
                mareyi_warn(&warn, MAREY_WARNING_REPAIRED, NULL, 0,
                            "joint %u's name is written as the BVH reader will read it (blanks "
                            "at its ends dropped, line breaks and a last '{' as '_')", j);
        }
        windent(&b, w->depth);
        wput(&b, "{\n", 2);
        windent(&b, w->depth + 1);
        wput(&b, "OFFSET", 6);
        marey_vec3 off = sk->rest[j].translation;
        float o[3] = {off.x, off.y, off.z};
        for (int i = 0; i < 3; i++) {
            wput(&b, " ", 1);
            wnum(&b, o[i], precision);
        }
        wput(&b, "\n", 1);
        if (w->kind == KIND_END) {
            windent(&b, w->depth);
            wput(&b, "}\n", 2);
            open = w->depth;
            continue;
        }
        windent(&b, w->depth + 1);
        wprintf_(&b, "CHANNELS %u", w->channel_count);
        for (uint32_t c = 0; c < w->channel_count; c++) wprintf_(&b, " %s", dof_names[w->channels[c]]);
        wput(&b, "\n", 1);
        open = w->depth + 1;
    }
    while (open > 0) {
        open--;
        windent(&b, open);
        wput(&b, "}\n", 2);
    }

    double ft = opt.frame_time > 0.0f ? (double)opt.frame_time : clip_frame_time(clip);
    uint32_t frames = 1;
    if (clip && clip->duration > 0.0f) {
        double f = ceil((double)clip->duration / ft - 1e-3) + 1.0;
        if (!(f < 4.0e9)) {
            marey_free(al, mem, bytes);
            mareyi_strbuf_free(&b);
            return mareyi_fail(error, MAREY_ERROR_LIMIT,
                               "%g s at %g s per frame is too many frames", clip->duration, ft);
        }
        frames = (uint32_t)f;
    }
    char ftbuf[64];
    snprintf(ftbuf, sizeof ftbuf, "%.*g", precision, ft);
    wprintf_(&b, "MOTION\nFrames: %u\nFrame Time: %s\n", frames, ftbuf);

    for (uint32_t f = 0; f < frames && !b.failed; f++) {
        float t = (float)((double)f * ft);
        bool first = true;
        for (uint32_t k = 0; k < n; k++) {
            uint32_t j = order[k];
            wjoint *w = &wj[j];
            if (w->kind == KIND_END || w->channel_count == 0) continue;
            marey_vec3 tr = sk->rest[j].translation;
            marey_quat q = sk->rest[j].rotation;
            if (w->ttrack >= 0) {
                float v[3];
                sample(&clip->tracks[w->ttrack].curve, t, f, &w->tcur, v);
                tr = marey_vec3_make(v[0], v[1], v[2]);
            }
            if (w->rtrack >= 0) {
                float v[4];
                sample(&clip->tracks[w->rtrack].curve, t, f, &w->rcur, v);
                q = marey_quat_make(v[0], v[1], v[2], v[3]);
            }
            double pos[3] = {(double)tr.x - (double)sk->rest[j].translation.x,
                             (double)tr.y - (double)sk->rest[j].translation.y,
                             (double)tr.z - (double)sk->rest[j].translation.z};
            choose_angles(w, marey_quat_normalize(q));
            for (uint32_t c = 0; c < w->channel_count; c++) {
                double v = 0.0;
                if (w->channels[c] < MAREY_DOF_RX) {
                    v = pos[w->channels[c]];
                } else {
                    for (int i = 0; i < 3; i++)
                        if (w->rot_index[i] == (int)c) v = w->prev[i] * (180.0 / MAREY_PI);
                }
                if (!first) wput(&b, " ", 1);
                first = false;
                wnum(&b, v, precision);
            }
        }
        wput(&b, "\n", 1);
    }
    marey_free(al, mem, bytes);
    if (!mareyi_strbuf_take(&b, out))
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory writing BVH text");
    if (opt.warning_count) *opt.warning_count = warn.count;
    return MAREY_OK;
}

marey_result marey_bvh_write_file(const marey_asset *asset, const char *path,
                                  const marey_bvh_write_options *options, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (!path)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "marey_bvh_write_file: NULL path");
    marey_buffer text;
    marey_result r = marey_bvh_write_memory(asset, options, &text, error);
    if (r) return r;
    r = mareyi_file_write_atomic(path, options ? &options->allocator : NULL, text.data, text.size,
                                 error);
    marey_buffer_free(&text);
    return r;
}
