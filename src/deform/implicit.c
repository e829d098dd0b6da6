/* Implicit skinning (Vaillant et al. 2013): per-joint HRBF fields, their union, and the
 * per-frame projection, tangential relaxation and smoothing. See marey/implicit.h. */
#include "internal.h"
#include "weights_internal.h"

#include "marey/implicit.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#define MAX_INFLUENCES 32
#define CONTACT_STOP 1
/* Vertices sampled for a joint's field: those whose largest weight, that joint's, is at
 * least this fraction of their total: all of its part. Leaving out the blend region
 * (0.75) closed the fields before the joint and left a groove there at rest. */
#define DOMINANT_MIN 0.5f
/* A cap sample sits this many part radii beyond the part's last sample. One radius makes a
 * round (hemisphere-like) end: on an elbow bent to 120°, the outer side of the union then
 * stays within 10% of the rest radius, where half a radius pulled it in by 40% (measured
 * with tests/deform/test_implicit.c's elbow). */
#define CAP_OFFSET 1.0f
/* Projection tolerance on |f − iso|: f is in [0, 1] and changes by ~1/r per unit of
 * distance near the surface (t'(0) = −15/16 / r), so 1e-4 is ~1e-4 r in position. */
#define ISO_TOL 1e-4f

typedef struct field {
    marey_hrbf hrbf;
    float r;          /* compact support radius */
    float lo[3], hi[3]; /* rest-space box of the samples grown by r */
    /* pose: x_rest = inv · x (affine 3x4, column-major), gradient_world = linᵀ g */
    float inv[12];
    /* The HRBF sampled on a grid over [lo, hi]: h and ∇h at each node (4 floats), read by
     * trilinear interpolation (NULL: evaluated exactly, options.exact_fields). */
    float *grid;
    uint32_t dims[3];
    float cell, inv_cell;
} field;

static size_t grid_bytes(const field *f);

typedef struct blend_pair {
    uint32_t a, b; /* indices into active */
    float bulge;
} blend_pair;

/* Field values kept on the stack per evaluation for the blended pairs; contexts with more
 * active fields evaluate a pair's fields again. */
#define FIELD_CACHE 64
/* Blend defaults, chosen on tests/deform/test_implicit.c's elbow bent to 60°, 90°, 120° and
 * 130° (scanning α_b in 0..90°, α_u in 90..170°, bulge 0.25..1): with α_b = 60°, α_u = 100°
 * and a bulge of 0.25 the inner fold moves out by 2–5% of the tube radius against the union
 * with no intersecting triangles at any of those bends; a larger bulge or a union angle of
 * 110° or more bulges further but lets tens to hundreds of triangle pairs cross at 120° and
 * 130° (the blended fold no longer keeps the two skins apart). */
#define DEFAULT_BULGE 0.25f
#define DEFAULT_BLEND_ANGLE (MAREY_PIF / 3.0f)
#define DEFAULT_UNION_ANGLE (5.0f * MAREY_PIF / 9.0f)

struct marey_implicit {
    marey_allocator al;
    marey_implicit_options opt;
    uint32_t n, tris, k, joint_count;
    float *rest_pos, *rest_nrm;
    uint32_t *indices;
    uint16_t *joints;
    float *weights;
    field *fields;        /* joint_count; hrbf.count 0 when none */
    uint32_t *active;     /* joints with a field */
    uint32_t active_count;
    blend_pair *pairs;    /* blended (joint, parent) pairs, as indices into active */
    uint32_t pair_count;
    float cos_blend, cos_union; /* cos α_b > cos α_u */
    marey_mat4 *skin;     /* current skinning matrices */
    marey_dualquat *dq;
    float *iso;           /* rest value per vertex */
    uint32_t *own;        /* the vertex's dominant joint */
    uint32_t *nbr_start;  /* n + 1 */
    uint32_t *nbr;
    float *phi;           /* relaxation weights per neighbour */
    float *tmp;           /* n × 3 scratch */
    float *pnrm;          /* n × 3: rest normals moved by the geometric skinning */
    uint8_t *flags;       /* n: CONTACT_STOP */
    uint8_t *smooth_mask; /* n */
};

/* ---- the composed field ------------------------------------------------------------------ */

/* Trilinear interpolation of the 4 channels (h, ∇h) at rest-space point x (inside the
 * box: the caller checked). Interpolating ∇h rather than differentiating the trilinear h
 * keeps the gradient continuous across cells, which the contact test (an angle between
 * successive gradients) needs. */
static float grid_eval(const field *f, marey_vec3 x, marey_vec3 *grad)
{
    float u[3] = {(x.x - f->lo[0]) * f->inv_cell, (x.y - f->lo[1]) * f->inv_cell,
                  (x.z - f->lo[2]) * f->inv_cell};
    uint32_t i[3];
    float t[3];
    for (int k = 0; k < 3; k++) {
        float fl = floorf(u[k]);
        int64_t ik = (int64_t)fl;
        if (ik < 0) ik = 0, fl = 0;
        if (ik > (int64_t)f->dims[k] - 2) ik = (int64_t)f->dims[k] - 2;
        i[k] = (uint32_t)ik;
        t[k] = marey_clampf(u[k] - (float)ik, 0.0f, 1.0f);
    }
    size_t sx = 4, sy = 4 * (size_t)f->dims[0], sz = sy * f->dims[1];
    const float *g0 = f->grid + i[0] * sx + i[1] * sy + i[2] * sz;
    float acc[4] = {0, 0, 0, 0};
    for (int c = 0; c < 8; c++) {
        float w = ((c & 1) ? t[0] : 1 - t[0]) * ((c & 2) ? t[1] : 1 - t[1]) * ((c & 4) ? t[2] : 1 - t[2]);
        const float *g = g0 + ((c & 1) ? sx : 0) + ((c & 2) ? sy : 0) + ((c & 4) ? sz : 0);
        acc[0] += w * g[0], acc[1] += w * g[1], acc[2] += w * g[2], acc[3] += w * g[3];
    }
    *grad = marey_vec3_make(acc[1], acc[2], acc[3]);
    return acc[0];
}

/* One posed field at world point x: f_j and its world gradient (0 and 0 outside its box). */
static float field_value(const field *f, marey_vec3 x, marey_vec3 *grad)
{
    const float *m = f->inv;
    marey_vec3 xr = {m[0] * x.x + m[3] * x.y + m[6] * x.z + m[9],
                     m[1] * x.x + m[4] * x.y + m[7] * x.z + m[10],
                     m[2] * x.x + m[5] * x.y + m[8] * x.z + m[11]};
    if (xr.x < f->lo[0] || xr.y < f->lo[1] || xr.z < f->lo[2] || xr.x > f->hi[0] ||
        xr.y > f->hi[1] || xr.z > f->hi[2]) {
        *grad = marey_vec3_make(0, 0, 0);
        return 0;
    }
    marey_vec3 gr;
    float h = f->grid ? grid_eval(f, xr, &gr) : marey_hrbf_eval(&f->hrbf, xr, &gr);
    float dt;
    float t = marey_implicit_compact(h, f->r, &dt);
    /* chain rule through x_rest = inv x: ∇_x = invᵀ ∇_rest (the 3x3 part) */
    *grad = marey_vec3_make(dt * (m[0] * gr.x + m[1] * gr.y + m[2] * gr.z),
                            dt * (m[3] * gr.x + m[4] * gr.y + m[5] * gr.z),
                            dt * (m[6] * gr.x + m[7] * gr.y + m[8] * gr.z));
    return t;
}

/* The blend of the header with the cosines of α_b and α_u precomputed. */
static float blend_eval(float f1, float f2, float cg, float bulge, float cos_b, float cos_u, float d[3])
{
    float t = (cg - cos_u) / (cos_b - cos_u), s = 0, ds = 0;
    if (t >= 1) s = 1;
    else if (t > 0) s = t * t * (3 - 2 * t), ds = 6 * t * (1 - t) / (cos_b - cos_u);
    float w = bulge * s;
    float a = 0.5f * (f1 + f2), df = f1 - f2;
    float dw = 2 * a * (1 - a); /* ∂δ/∂w */
    float delta = w * dw;
    if (!(delta > fabsf(df))) {
        if (d) {
            d[0] = f1 > f2 ? 1.0f : f1 < f2 ? 0.0f : 0.5f;
            d[1] = 1 - d[0];
            d[2] = 0;
        }
        return f1 > f2 ? f1 : f2;
    }
    float q = df / delta;
    float g = a + 0.25f * delta + 0.25f * df * q;
    if (d) {
        /* g = a + δ/4 + d²/(4δ): ∂g/∂δ = (1 − q²)/4, ∂g/∂d = q/2, δ_a = 2w(1 − 2a) */
        float gd = 0.25f * (1 - q * q);
        float ga = 1 + gd * 2 * w * (1 - 2 * a);
        d[0] = 0.5f * ga + 0.5f * q;
        d[1] = 0.5f * ga - 0.5f * q;
        d[2] = gd * dw * bulge * ds;
    }
    return g;
}

float marey_implicit_blend(float f1, float f2, float cos_angle, float bulge, float blend_angle,
                           float union_angle, float derivatives[3])
{
    if (!(bulge > 0)) bulge = DEFAULT_BULGE;
    if (bulge > 1) bulge = 1;
    if (!(blend_angle > 0)) blend_angle = DEFAULT_BLEND_ANGLE;
    if (!(union_angle > blend_angle)) union_angle = fmaxf(blend_angle, DEFAULT_UNION_ANGLE);
    float cb = cosf(blend_angle), cu = cosf(union_angle);
    if (!(cb > cu)) cu = cb - 1e-3f;
    return blend_eval(f1, f2, cos_angle, bulge, cb, cu, derivatives);
}

/* The composed field at x (see the header) and its gradient; *which (when not NULL) the
 * joint of the largest single field (the ridge of the union that the contact handling
 * looks for), UINT32_MAX where every field is 0. */
static float eval_union_which(const marey_implicit *c, marey_vec3 x, marey_vec3 *grad, uint32_t *which)
{
    float best = 0;
    uint32_t arg = UINT32_MAX;
    marey_vec3 g = {0, 0, 0};
    float cf[FIELD_CACHE];
    marey_vec3 cgr[FIELD_CACHE];
    for (uint32_t a = 0; a < c->active_count; a++) {
        marey_vec3 gr;
        float t = field_value(&c->fields[c->active[a]], x, &gr);
        if (a < FIELD_CACHE) cf[a] = t, cgr[a] = gr;
        if (t > best) {
            best = t;
            arg = c->active[a];
            g = gr;
        }
    }
    for (uint32_t p = 0; p < c->pair_count; p++) {
        const blend_pair *bp = &c->pairs[p];
        marey_vec3 g1, g2;
        float f1 = bp->a < FIELD_CACHE ? (g1 = cgr[bp->a], cf[bp->a]) : field_value(&c->fields[c->active[bp->a]], x, &g1);
        float f2 = bp->b < FIELD_CACHE ? (g2 = cgr[bp->b], cf[bp->b]) : field_value(&c->fields[c->active[bp->b]], x, &g2);
        if (!(f1 > 0) || !(f2 > 0)) continue; /* g(f, 0) = f: nothing to add to the union */
        float n2 = marey_vec3_dot(g1, g1) * marey_vec3_dot(g2, g2);
        if (!(n2 > 1e-30f)) continue; /* deep inside one field (f = 1, ∇f = 0): the union */
        float cg = marey_vec3_dot(g1, g2) / sqrtf(n2);
        float d[3];
        float v = blend_eval(f1, f2, cg, bp->bulge, c->cos_blend, c->cos_union, d);
        if (v > best) {
            best = v;
            /* ∂g/∂f1 ∇f1 + ∂g/∂f2 ∇f2; the ∂g/∂c ∇c term needs the Hessians (see the header) */
            g = marey_vec3_add(marey_vec3_scale(g1, d[0]), marey_vec3_scale(g2, d[1]));
        }
    }
    if (grad) *grad = g;
    if (which) *which = arg;
    return best;
}

static float eval_union(const marey_implicit *c, marey_vec3 x, marey_vec3 *grad)
{
    return eval_union_which(c, x, grad, NULL);
}

float marey_implicit_eval(const marey_implicit *ctx, marey_vec3 x, marey_vec3 *gradient)
{
    return eval_union(ctx, x, gradient);
}

const marey_hrbf *marey_implicit_field(const marey_implicit *ctx, uint32_t joint)
{
    if (!ctx || joint >= ctx->joint_count || !ctx->fields[joint].hrbf.count) return NULL;
    return &ctx->fields[joint].hrbf;
}

float marey_implicit_field_radius(const marey_implicit *ctx, uint32_t joint)
{
    if (!ctx || joint >= ctx->joint_count || !ctx->fields[joint].hrbf.count) return 0;
    return ctx->fields[joint].r;
}

void marey_implicit_set_pose(marey_implicit *c, const marey_mat4 *skin)
{
    for (uint32_t j = 0; j < c->joint_count; j++) {
        c->skin[j] = skin[j];
        c->dq[j] = marey_dualquat_from_mat4(skin[j]);
        field *f = &c->fields[j];
        marey_mat4 inv;
        if (!marey_mat4_inverse(skin[j], &inv)) inv = marey_mat4_identity();
        for (int col = 0; col < 4; col++)
            for (int row = 0; row < 3; row++) f->inv[col * 3 + row] = inv.m[col * 4 + row];
    }
}

/* ---- geometric skinning ------------------------------------------------------------------ */

static void skin_vertex(const marey_implicit *c, marey_implicit_base base, uint32_t v, float *out,
                        float *out_normal)
{
    const uint16_t *jv = c->joints + (size_t)v * c->k;
    const float *wv = c->weights + (size_t)v * c->k;
    marey_vec3 p = mareyi_vtx(c->rest_pos, v);
    if (base == MAREY_IMPLICIT_BASE_LBS) {
        marey_vec3 acc = {0, 0, 0};
        for (uint32_t i = 0; i < c->k; i++) {
            if (!(wv[i] > 0)) continue;
            marey_vec3 q = marey_mat4_transform_point(c->skin[jv[i]], p);
            acc = marey_vec3_add(acc, marey_vec3_scale(q, wv[i]));
        }
        out[0] = acc.x, out[1] = acc.y, out[2] = acc.z;
        if (out_normal) {
            /* the blended matrix's cofactor (inverse transpose up to a positive factor) */
            marey_mat4 b;
            memset(&b, 0, sizeof b);
            for (uint32_t i = 0; i < c->k; i++)
                if (wv[i] > 0)
                    for (int e = 0; e < 16; e++) b.m[e] += wv[i] * c->skin[jv[i]].m[e];
            marey_vec3 q = marey_vec3_normalize_or(
                marey_mat3_mul_vec3(marey_mat4_normal_matrix(b), mareyi_vtx(c->rest_nrm, v)),
                mareyi_vtx(c->rest_nrm, v));
            out_normal[0] = q.x, out_normal[1] = q.y, out_normal[2] = q.z;
        }
        return;
    }
    /* DQS with the dominant influence first: marey_dualquat_blend flips the others into
     * its hemisphere (Kavan et al. 2008's antipodality fix). */
    marey_dualquat q[MAX_INFLUENCES];
    float w[MAX_INFLUENCES];
    uint32_t m = 0, dom = 0;
    for (uint32_t i = 1; i < c->k; i++)
        if (wv[i] > wv[dom]) dom = i;
    q[m] = c->dq[jv[dom]];
    w[m++] = wv[dom];
    for (uint32_t i = 0; i < c->k; i++) {
        if (i == dom || !(wv[i] > 0)) continue;
        q[m] = c->dq[jv[i]];
        w[m++] = wv[i];
    }
    marey_dualquat b = marey_dualquat_blend(q, w, m);
    marey_vec3 r = marey_dualquat_transform_point(b, p);
    out[0] = r.x, out[1] = r.y, out[2] = r.z;
    if (out_normal) {
        marey_vec3 nq = marey_dualquat_transform_vector(b, mareyi_vtx(c->rest_nrm, v));
        out_normal[0] = nq.x, out_normal[1] = nq.y, out_normal[2] = nq.z;
    }
}

void marey_implicit_skin_geometric(const marey_implicit *c, marey_implicit_base base, float *out)
{
    for (uint32_t v = 0; v < c->n; v++) skin_vertex(c, base, v, out + 3 * (size_t)v, NULL);
}

/* ---- per-vertex passes ------------------------------------------------------------------- */

/* Where the last step crossed a contact (from xa, dominated by field a, to xb, by b):
 * bisect the step for the switch of the dominant field (the ridge of the union, where
 * f_a = f_b; 16 halvings leave 1.5e-5 of a step), then stop `margin` beyond the ridge on
 * the side of the vertex's own field (or, belonging to neither, on the side it came
 * from). Both skins that meet at a contact end on the ridge; without the margin they would
 * lie on the same surface and their triangles would cross each other wherever the two
 * triangulations disagree. */
static marey_vec3 stop_at_ridge(const marey_implicit *c, uint32_t own, marey_vec3 xa, uint32_t a,
                                marey_vec3 xb, uint32_t b)
{
    if (a == b) return xa;
    marey_vec3 dir = marey_vec3_normalize_or(marey_vec3_sub(xb, xa), marey_vec3_make(0, 0, 0));
    for (int it = 0; it < 16; it++) {
        marey_vec3 xm = marey_vec3_scale(marey_vec3_add(xa, xb), 0.5f);
        uint32_t m;
        eval_union_which(c, xm, NULL, &m);
        if (m == a) xa = xm;
        else xb = xm, b = m;
    }
    float margin = own < c->joint_count ? c->opt.contact_margin * c->fields[own].r : 0;
    return own == b ? marey_vec3_add(xb, marey_vec3_scale(dir, margin))
                    : marey_vec3_sub(xa, marey_vec3_scale(dir, margin));
}

/* Marches vertex v (position p) towards iso; returns true when it stopped at a contact. */
static bool project(const marey_implicit *c, uint32_t v, float *p)
{
    marey_vec3 x = {p[0], p[1], p[2]};
    float iso = c->iso[v];
    float cos_max = cosf(c->opt.contact_angle);
    marey_vec3 gprev, xprev = x;
    uint32_t wprev = UINT32_MAX;
    bool have_prev = false;
    for (uint32_t it = 0; it < c->opt.max_steps; it++) {
        marey_vec3 g;
        uint32_t w;
        float f = eval_union_which(c, x, &g, &w);
        float g2 = marey_vec3_dot(g, g);
        if (!(g2 > 1e-20f)) break; /* outside every field, or deep inside: nothing to follow */
        if (have_prev) {
            float cg = marey_vec3_dot(g, gprev) / sqrtf(g2 * marey_vec3_dot(gprev, gprev));
            /* With blended pairs the field is smooth across a blended ridge, so a step that
             * changes the largest field is a contact too (see the header). */
            bool crossed = c->pair_count && w != wprev && w != UINT32_MAX && wprev != UINT32_MAX;
            if (cg < cos_max || crossed) {
                x = stop_at_ridge(c, c->own[v], xprev, wprev, x, w);
                p[0] = x.x, p[1] = x.y, p[2] = x.z;
                return true;
            }
        }
        if (fabsf(f - iso) < ISO_TOL) break;
        xprev = x;
        wprev = w;
        x = marey_vec3_add(x, marey_vec3_scale(g, c->opt.step * (iso - f) / g2));
        gprev = g;
        have_prev = true;
    }
    p[0] = x.x, p[1] = x.y, p[2] = x.z;
    return false;
}

typedef enum pass_kind { PASS_BASE, PASS_PROJECT, PASS_REPROJECT, PASS_RELAX, PASS_SMOOTH } pass_kind;

typedef struct pass_job {
    marey_implicit *c;
    pass_kind kind;
    float *pos; /* the output positions */
} pass_job;

static void relax_vertex(const marey_implicit *c, uint32_t v, const float *pos, float *out)
{
    const float *p = pos + 3 * (size_t)v;
    out[0] = p[0], out[1] = p[1], out[2] = p[2];
    if (c->flags[v] & CONTACT_STOP) return;
    uint32_t b = c->nbr_start[v], e = c->nbr_start[v + 1];
    if (e == b) return;
    marey_vec3 x = {p[0], p[1], p[2]};
    marey_vec3 g;
    eval_union(c, x, &g);
    if (!(marey_vec3_dot(g, g) > 1e-20f)) return; /* outside every field: left alone */
    /* The tangent plane of the skinned rest normal, not of ∇f: Φ reproduces the vertex in
     * its rest normal's plane, so with this plane a rigidly moved region (and the rest
     * pose) has d = 0 exactly, where ∇f's plane, a little off the mesh normal, would make
     * every vertex drift along the surface. */
    marey_vec3 nrm = marey_vec3_normalize_or(mareyi_vtx(c->pnrm, v), marey_vec3_scale(g, -1));
    marey_vec3 d = {0, 0, 0};
    for (uint32_t i = b; i < e; i++) {
        marey_vec3 q = mareyi_vtx(pos, c->nbr[i]);
        d = marey_vec3_add(d, marey_vec3_scale(marey_vec3_sub(q, x), c->phi[i]));
    }
    d = marey_vec3_sub(d, marey_vec3_scale(nrm, marey_vec3_dot(d, nrm)));
    float mu = c->opt.relax_strength;
    out[0] = x.x + mu * d.x, out[1] = x.y + mu * d.y, out[2] = x.z + mu * d.z;
}

static void smooth_vertex(const marey_implicit *c, uint32_t v, const float *pos, float *out)
{
    const float *p = pos + 3 * (size_t)v;
    out[0] = p[0], out[1] = p[1], out[2] = p[2];
    if (!c->smooth_mask[v]) return;
    uint32_t b = c->nbr_start[v], e = c->nbr_start[v + 1];
    if (e == b) return;
    marey_vec3 m = {0, 0, 0};
    for (uint32_t i = b; i < e; i++) m = marey_vec3_add(m, mareyi_vtx(pos, c->nbr[i]));
    m = marey_vec3_scale(m, 1.0f / (float)(e - b));
    out[0] = 0.5f * (p[0] + m.x), out[1] = 0.5f * (p[1] + m.y), out[2] = 0.5f * (p[2] + m.z);
}

static void pass_range(void *user, uint32_t begin, uint32_t end)
{
    pass_job *j = user;
    marey_implicit *c = j->c;
    for (uint32_t v = begin; v < end; v++) {
        float *p = j->pos + 3 * (size_t)v;
        switch (j->kind) {
        case PASS_BASE: skin_vertex(c, c->opt.base, v, p, c->pnrm + 3 * (size_t)v); break;
        case PASS_PROJECT: c->flags[v] = project(c, v, p) ? CONTACT_STOP : 0; break;
        case PASS_REPROJECT:
            if (!(c->flags[v] & CONTACT_STOP) && project(c, v, p)) c->flags[v] |= CONTACT_STOP;
            break;
        case PASS_RELAX: relax_vertex(c, v, j->pos, c->tmp + 3 * (size_t)v); break;
        case PASS_SMOOTH: smooth_vertex(c, v, j->pos, c->tmp + 3 * (size_t)v); break;
        }
    }
}

static void run_pass(marey_implicit *c, pass_kind kind, float *pos)
{
    pass_job j = {c, kind, pos};
    mareyi_parallel_for(c->n, c->opt.thread_count, pass_range, &j);
}

void marey_implicit_deform(marey_implicit *c, const marey_mat4 *skin, float *out,
                           marey_implicit_report *report)
{
    marey_implicit_set_pose(c, skin);
    run_pass(c, PASS_BASE, out);
    run_pass(c, PASS_PROJECT, out);
    if (!c->opt.no_relaxation)
        for (uint32_t it = 0; it < c->opt.relax_iterations; it++) {
            run_pass(c, PASS_RELAX, out);
            memcpy(out, c->tmp, (size_t)c->n * 3 * sizeof *out);
            run_pass(c, PASS_REPROJECT, out);
        }
    if (!c->opt.no_smoothing && c->opt.smooth_iterations) {
        memset(c->smooth_mask, 0, c->n);
        bool any = false;
        for (uint32_t v = 0; v < c->n; v++)
            if (c->flags[v] & CONTACT_STOP) {
                any = true;
                for (uint32_t i = c->nbr_start[v]; i < c->nbr_start[v + 1]; i++) c->smooth_mask[c->nbr[i]] = 1;
            }
        for (uint32_t it = 0; any && it < c->opt.smooth_iterations; it++) {
            run_pass(c, PASS_SMOOTH, out);
            memcpy(out, c->tmp, (size_t)c->n * 3 * sizeof *out);
        }
    }
    if (report) {
        memset(report, 0, sizeof *report);
        for (uint32_t v = 0; v < c->n; v++) {
            marey_vec3 g;
            float f = eval_union(c, mareyi_vtx(out, v), &g);
            if (marey_vec3_dot(g, g) > 1e-20f) report->vertices_projected++;
            if (c->flags[v] & CONTACT_STOP) {
                report->vertices_contact++;
                continue;
            }
            if (!(marey_vec3_dot(g, g) > 1e-20f)) continue;
            float e = fabsf(f - c->iso[v]);
            if (e > 1e-3f) report->vertices_unconverged++;
            if (e > report->max_iso_error) report->max_iso_error = e;
        }
    }
}

/* ---- set-up ---------------------------------------------------------------------------------- */

void marey_implicit_destroy(marey_implicit *c)
{
    if (!c) return;
    const marey_allocator *al = &c->al;
    size_t n = c->n, jc = c->joint_count;
    if (c->fields)
        for (uint32_t j = 0; j < jc; j++) {
            marey_hrbf_reset(&c->fields[j].hrbf, al);
            if (c->fields[j].grid) marey_free(al, c->fields[j].grid, grid_bytes(&c->fields[j]));
        }
    size_t nn = c->nbr ? c->nbr_start[n] : 0; /* nbr exists only once nbr_start is filled */
    marey_free(al, c->rest_pos, n * 3 * sizeof(float));
    marey_free(al, c->rest_nrm, n * 3 * sizeof(float));
    marey_free(al, c->indices, (size_t)c->tris * 3 * sizeof(uint32_t) + 1);
    marey_free(al, c->joints, n * c->k * sizeof(uint16_t));
    marey_free(al, c->weights, n * c->k * sizeof(float));
    marey_free(al, c->fields, jc * sizeof(field));
    marey_free(al, c->active, jc * sizeof(uint32_t));
    marey_free(al, c->pairs, jc * sizeof(blend_pair));
    marey_free(al, c->skin, jc * sizeof(marey_mat4));
    marey_free(al, c->dq, jc * sizeof(marey_dualquat));
    marey_free(al, c->iso, n * sizeof(float));
    marey_free(al, c->own, n * sizeof(uint32_t));
    marey_free(al, c->nbr, (nn ? nn : 1) * sizeof(uint32_t));
    marey_free(al, c->phi, (nn ? nn : 1) * sizeof(float));
    marey_free(al, c->nbr_start, (n + 1) * sizeof(uint32_t));
    marey_free(al, c->tmp, n * 3 * sizeof(float));
    marey_free(al, c->pnrm, n * 3 * sizeof(float));
    marey_free(al, c->flags, n);
    marey_free(al, c->smooth_mask, n);
    marey_allocator a = c->al;
    marey_free(&a, c, sizeof *c);
}

/* Symmetric 3x3 eigenvector of the largest eigenvalue by power iteration (covariances
 * of elongated parts have a clear gap; 64 iterations settle well within float). */
static marey_vec3 principal_axis(const double cov[9])
{
    double v[3] = {1, 0.7, 0.3};
    for (int it = 0; it < 64; it++) {
        double w[3] = {cov[0] * v[0] + cov[1] * v[1] + cov[2] * v[2],
                       cov[3] * v[0] + cov[4] * v[1] + cov[5] * v[2],
                       cov[6] * v[0] + cov[7] * v[1] + cov[8] * v[2]};
        double l = sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
        if (!(l > 0)) return marey_vec3_make(1, 0, 0);
        v[0] = w[0] / l, v[1] = w[1] / l, v[2] = w[2] / l;
    }
    return marey_vec3_make((float)v[0], (float)v[1], (float)v[2]);
}

/* Samples h on a grid of cell r / GRID_PER_RADIUS (coarser when an axis would pass
 * GRID_MAX_NODES nodes) covering the field's box. */
#define GRID_PER_RADIUS 8.0f
#define GRID_MAX_NODES 160u
static marey_result build_grid(marey_implicit *c, field *f, marey_error *error)
{
    float ext = fmaxf(f->hi[0] - f->lo[0], fmaxf(f->hi[1] - f->lo[1], f->hi[2] - f->lo[2]));
    float cell = f->r / GRID_PER_RADIUS;
    if (ext / cell > (float)(GRID_MAX_NODES - 1)) cell = ext / (float)(GRID_MAX_NODES - 1);
    size_t total = 4;
    for (int k = 0; k < 3; k++) {
        f->dims[k] = (uint32_t)ceilf((f->hi[k] - f->lo[k]) / cell) + 1;
        if (f->dims[k] < 2) f->dims[k] = 2;
        total *= f->dims[k];
        f->hi[k] = f->lo[k] + cell * (float)(f->dims[k] - 1);
    }
    f->cell = cell;
    f->inv_cell = 1.0f / cell;
    f->grid = marey_alloc(&c->al, total * sizeof(float));
    if (!f->grid) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory (field grid)");
    float *g = f->grid;
    for (uint32_t z = 0; z < f->dims[2]; z++)
        for (uint32_t y = 0; y < f->dims[1]; y++)
            for (uint32_t x = 0; x < f->dims[0]; x++, g += 4) {
                marey_vec3 p = {f->lo[0] + cell * (float)x, f->lo[1] + cell * (float)y,
                                f->lo[2] + cell * (float)z};
                marey_vec3 gr;
                g[0] = marey_hrbf_eval(&f->hrbf, p, &gr);
                g[1] = gr.x, g[2] = gr.y, g[3] = gr.z;
            }
    return MAREY_OK;
}

static size_t grid_bytes(const field *f)
{
    return (size_t)4 * f->dims[0] * f->dims[1] * f->dims[2] * sizeof(float);
}

/* Fits joint j's field from the vertices in `part` (count of them). */
static marey_result fit_field(marey_implicit *c, uint32_t j, const uint32_t *part, uint32_t count,
                              marey_error *error)
{
    const marey_allocator *al = &c->al;
    uint32_t maxs = c->opt.samples_per_bone;
    uint32_t ns = count < maxs ? count : maxs;
    /* +2 for the caps */
    float *pts = marey_alloc(al, ((size_t)ns + 2) * 3 * sizeof(float));
    float *nrm = marey_alloc(al, ((size_t)ns + 2) * 3 * sizeof(float));
    float *dist = marey_alloc(al, (size_t)count * sizeof(float));
    if (!pts || !nrm || !dist) {
        marey_free(al, pts, ((size_t)ns + 2) * 3 * sizeof(float));
        marey_free(al, nrm, ((size_t)ns + 2) * 3 * sizeof(float));
        marey_free(al, dist, (size_t)count * sizeof(float));
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    /* Farthest-point sampling: start from the vertex farthest from the part's centroid,
     * then repeatedly the one farthest from every chosen sample (an even spread, which
     * keeps the HRBF system well conditioned). */
    marey_vec3 cen = {0, 0, 0};
    for (uint32_t i = 0; i < count; i++) cen = marey_vec3_add(cen, mareyi_vtx(c->rest_pos, part[i]));
    cen = marey_vec3_scale(cen, 1.0f / (float)count);
    uint32_t first = 0;
    float fd = -1;
    for (uint32_t i = 0; i < count; i++) {
        float d = marey_vec3_distance(mareyi_vtx(c->rest_pos, part[i]), cen);
        if (d > fd) fd = d, first = i;
    }
    for (uint32_t i = 0; i < count; i++) dist[i] = FLT_MAX;
    uint32_t pick = first;
    for (uint32_t s = 0; s < ns; s++) {
        marey_vec3 p = mareyi_vtx(c->rest_pos, part[pick]);
        marey_vec3 q = mareyi_vtx(c->rest_nrm, part[pick]);
        pts[3 * s] = p.x, pts[3 * s + 1] = p.y, pts[3 * s + 2] = p.z;
        nrm[3 * s] = q.x, nrm[3 * s + 1] = q.y, nrm[3 * s + 2] = q.z;
        float best = -1;
        uint32_t next = pick;
        for (uint32_t i = 0; i < count; i++) {
            float d = marey_vec3_length_sq(marey_vec3_sub(mareyi_vtx(c->rest_pos, part[i]), p));
            if (d < dist[i]) dist[i] = d;
            if (dist[i] > best) best = dist[i], next = i;
        }
        pick = next;
    }
    marey_free(al, dist, (size_t)count * sizeof(float));
    /* Principal axis of the samples, their extent along it and their radius around it. */
    marey_vec3 sc = {0, 0, 0};
    for (uint32_t s = 0; s < ns; s++) sc = marey_vec3_add(sc, mareyi_vtx(pts, s));
    sc = marey_vec3_scale(sc, 1.0f / (float)ns);
    double cov[9] = {0};
    for (uint32_t s = 0; s < ns; s++) {
        marey_vec3 d = marey_vec3_sub(mareyi_vtx(pts, s), sc);
        float dv[3] = {d.x, d.y, d.z};
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++) cov[3 * a + b] += (double)dv[a] * dv[b];
    }
    marey_vec3 axis = principal_axis(cov);
    float tmin = FLT_MAX, tmax = -FLT_MAX, rad = 0;
    for (uint32_t s = 0; s < ns; s++) {
        marey_vec3 d = marey_vec3_sub(mareyi_vtx(pts, s), sc);
        float t = marey_vec3_dot(d, axis);
        tmin = fminf(tmin, t);
        tmax = fmaxf(tmax, t);
        rad += marey_vec3_length(marey_vec3_sub(d, marey_vec3_scale(axis, t)));
    }
    rad /= (float)ns;
    if (!(rad > 0)) rad = 0.5f * (tmax - tmin) + 1e-6f;
    /* Caps where the part is open: no sample within 10% of the extent of that end whose
     * normal points out along the axis. */
    uint32_t total = ns;
    float ext = tmax - tmin;
    for (int side = -1; side <= 1; side += 2) {
        float tend = side > 0 ? tmax : tmin;
        bool closed = false;
        for (uint32_t s = 0; s < ns && !closed; s++) {
            float t = marey_vec3_dot(marey_vec3_sub(mareyi_vtx(pts, s), sc), axis);
            if (fabsf(t - tend) <= 0.1f * ext && (float)side * marey_vec3_dot(mareyi_vtx(nrm, s), axis) > 0.5f)
                closed = true;
        }
        if (closed) continue;
        marey_vec3 p = marey_vec3_add(sc, marey_vec3_scale(axis, tend + (float)side * CAP_OFFSET * rad));
        marey_vec3 q = marey_vec3_scale(axis, (float)side);
        pts[3 * total] = p.x, pts[3 * total + 1] = p.y, pts[3 * total + 2] = p.z;
        nrm[3 * total] = q.x, nrm[3 * total + 1] = q.y, nrm[3 * total + 2] = q.z;
        total++;
    }
    field *f = &c->fields[j];
    marey_result r = marey_hrbf_fit(pts, nrm, total, al, &f->hrbf, error);
    if (r == MAREY_OK) {
        f->r = c->opt.support * rad;
        for (int k = 0; k < 3; k++) {
            f->lo[k] = FLT_MAX;
            f->hi[k] = -FLT_MAX;
        }
        for (uint32_t s = 0; s < total; s++)
            for (int k = 0; k < 3; k++) {
                f->lo[k] = fminf(f->lo[k], pts[3 * s + k] - f->r);
                f->hi[k] = fmaxf(f->hi[k], pts[3 * s + k] + f->r);
            }
        if (!c->opt.exact_fields) r = build_grid(c, f, error);
    } else if (error) {
        char msg[MAREY_ERROR_MESSAGE_MAX];
        snprintf(msg, sizeof msg, "joint %u: %.480s", j, error->message);
        snprintf(error->message, sizeof error->message, "%s", msg);
    }
    marey_free(al, pts, ((size_t)ns + 2) * 3 * sizeof(float));
    marey_free(al, nrm, ((size_t)ns + 2) * 3 * sizeof(float));
    return r;
}

/* Relaxation weights of vertex v (see the header): Φ = u + Aᵀ (A Aᵀ)⁻¹ (e₀ − A u), the
 * least-norm change of the uniform weights u = 1/m that satisfies Σ Φ = 1 and
 * Σ Φ_k (q_k − p) = 0 in the tangent plane. */
static void relax_weights(marey_implicit *c, uint32_t v)
{
    uint32_t b = c->nbr_start[v], e = c->nbr_start[v + 1], m = e - b;
    if (!m) return;
    for (uint32_t i = b; i < e; i++) c->phi[i] = 1.0f / (float)m;
    if (m < 3) return;
    marey_vec3 p = mareyi_vtx(c->rest_pos, v), n = mareyi_vtx(c->rest_nrm, v);
    marey_vec3 ref = fabsf(n.x) < 0.9f ? marey_vec3_make(1, 0, 0) : marey_vec3_make(0, 1, 0);
    marey_vec3 t1 = marey_vec3_normalize(marey_vec3_cross(n, ref)), t2 = marey_vec3_cross(n, t1);
    double G[9] = {0}, r[3] = {0, 0, 0};
    double mean1 = 0, mean2 = 0;
    for (uint32_t i = b; i < e; i++) {
        marey_vec3 d = marey_vec3_sub(mareyi_vtx(c->rest_pos, c->nbr[i]), p);
        double a[3] = {1, marey_vec3_dot(d, t1), marey_vec3_dot(d, t2)};
        mean1 += a[1] / m, mean2 += a[2] / m;
        for (int x = 0; x < 3; x++)
            for (int y = 0; y < 3; y++) G[3 * x + y] += a[x] * a[y];
    }
    r[1] = -mean1, r[2] = -mean2;
    /* Solve G λ = r (3x3, Cramer's rule; a degenerate ring keeps the uniform weights). */
    double det = G[0] * (G[4] * G[8] - G[5] * G[7]) - G[1] * (G[3] * G[8] - G[5] * G[6]) +
                 G[2] * (G[3] * G[7] - G[4] * G[6]);
    double scale = G[0] * G[4] * G[8];
    if (!(fabs(det) > 1e-9 * fabs(scale)) || !(fabs(det) > 0)) return;
    double lam[3];
    for (int col = 0; col < 3; col++) {
        double M[9];
        memcpy(M, G, sizeof M);
        for (int row = 0; row < 3; row++) M[3 * row + col] = r[row];
        lam[col] = (M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) +
                    M[2] * (M[3] * M[7] - M[4] * M[6])) / det;
    }
    for (uint32_t i = b; i < e; i++) {
        marey_vec3 d = marey_vec3_sub(mareyi_vtx(c->rest_pos, c->nbr[i]), p);
        c->phi[i] = (float)(1.0 / m + lam[0] + lam[1] * marey_vec3_dot(d, t1) + lam[2] * marey_vec3_dot(d, t2));
    }
}

marey_result marey_implicit_create(const marey_implicit_mesh *mesh, const marey_implicit_options *options,
                                   marey_implicit **out, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out is NULL");
    *out = NULL;
    if (!mesh || !mesh->positions || !mesh->indices || !mesh->joints || !mesh->weights ||
        !mesh->vertex_count || !mesh->triangle_count || !mesh->joint_count)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "marey_implicit_create: needs positions, triangles, joints and weights");
    if (!mesh->influence_count || mesh->influence_count > MAX_INFLUENCES)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "influence_count %u is not in 1..%d",
                           mesh->influence_count, MAX_INFLUENCES);
    uint32_t n = mesh->vertex_count, k = mesh->influence_count, jc = mesh->joint_count;
    for (size_t t = 0; t < 3 * (size_t)mesh->triangle_count; t++)
        if (mesh->indices[t] >= n)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "triangle %zu: index %u >= vertex count %u",
                               t / 3, mesh->indices[t], n);
    for (size_t i = 0; i < (size_t)n * k; i++) {
        if (mesh->joints[i] >= jc && mesh->weights[i] > 0)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "vertex %zu: joint %u >= joint count %u",
                               i / k, mesh->joints[i], jc);
        if (!isfinite(mesh->weights[i]))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "vertex %zu: weight is not finite", i / k);
    }
    if (options && options->parents)
        for (uint32_t j = 0; j < jc; j++)
            if (options->parents[j] >= (int32_t)jc)
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "joint %u: parent %d >= joint count %u", j,
                                   options->parents[j], jc);
    for (size_t i = 0; i < 3 * (size_t)n; i++)
        if (!isfinite(mesh->positions[i]) || (mesh->normals && !isfinite(mesh->normals[i])))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "vertex %zu is not finite", i / 3);
    marey_allocator al;
    memset(&al, 0, sizeof al);
    if (options) al = options->allocator;
    marey_implicit *c = marey_alloc(&al, sizeof *c);
    if (!c) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    memset(c, 0, sizeof *c);
    c->al = al;
    if (options) c->opt = *options;
    if (!c->opt.samples_per_bone) c->opt.samples_per_bone = 64;
    if (!(c->opt.support > 0)) c->opt.support = 1.5f;
    if (!(c->opt.step > 0)) c->opt.step = 0.35f;
    if (!c->opt.max_steps) c->opt.max_steps = 30;
    if (!(c->opt.contact_angle > 0)) c->opt.contact_angle = 55.0f * MAREY_PIF / 180.0f;
    if (!c->opt.relax_iterations) c->opt.relax_iterations = 4;
    if (!(c->opt.relax_strength > 0)) c->opt.relax_strength = 0.5f;
    if (!c->opt.smooth_iterations) c->opt.smooth_iterations = 2;
    if (!c->opt.thread_count) c->opt.thread_count = 1;
    if (!(c->opt.contact_margin > 0)) c->opt.contact_margin = 0.02f;
    if (!(c->opt.blend_angle > 0)) c->opt.blend_angle = DEFAULT_BLEND_ANGLE;
    if (!(c->opt.union_angle > c->opt.blend_angle))
        c->opt.union_angle = fmaxf(c->opt.blend_angle, DEFAULT_UNION_ANGLE);
    c->cos_blend = cosf(c->opt.blend_angle);
    c->cos_union = cosf(c->opt.union_angle);
    if (!(c->cos_blend > c->cos_union)) c->cos_union = c->cos_blend - 1e-3f;
    /* the caller's arrays are read here only (below), not kept */
    const int32_t *parents = c->opt.parents;
    const marey_implicit_joint_op *jops = c->opt.joint_ops;
    c->opt.parents = NULL;
    c->opt.joint_ops = NULL;
    c->n = n;
    c->k = k;
    c->tris = mesh->triangle_count;
    c->joint_count = jc;
    c->rest_pos = marey_alloc(&al, (size_t)n * 3 * sizeof(float));
    c->rest_nrm = marey_alloc(&al, (size_t)n * 3 * sizeof(float));
    c->indices = marey_alloc(&al, (size_t)c->tris * 3 * sizeof(uint32_t) + 1);
    c->joints = marey_alloc(&al, (size_t)n * k * sizeof(uint16_t));
    c->weights = marey_alloc(&al, (size_t)n * k * sizeof(float));
    c->fields = marey_alloc(&al, jc * sizeof(field));
    if (c->fields) memset(c->fields, 0, jc * sizeof(field)); /* destroy frees their HRBFs */
    c->active = marey_alloc(&al, jc * sizeof(uint32_t));
    c->pairs = marey_alloc(&al, jc * sizeof(blend_pair));
    c->skin = marey_alloc(&al, jc * sizeof(marey_mat4));
    c->dq = marey_alloc(&al, jc * sizeof(marey_dualquat));
    c->iso = marey_alloc(&al, (size_t)n * sizeof(float));
    c->own = marey_alloc(&al, (size_t)n * sizeof(uint32_t));
    c->nbr_start = marey_alloc(&al, ((size_t)n + 1) * sizeof(uint32_t));
    c->tmp = marey_alloc(&al, (size_t)n * 3 * sizeof(float));
    c->pnrm = marey_alloc(&al, (size_t)n * 3 * sizeof(float));
    c->flags = marey_alloc(&al, n);
    c->smooth_mask = marey_alloc(&al, n);
    uint32_t *part = marey_alloc(&al, (size_t)n * sizeof(uint32_t));
    uint32_t *part_start = marey_alloc(&al, ((size_t)jc + 1) * sizeof(uint32_t));
    marey_result r = MAREY_OK;
    mareyi_edge *edges = NULL;
    uint32_t ne = 0;
    if (!c->rest_pos || !c->rest_nrm || !c->indices || !c->joints || !c->weights || !c->fields ||
        !c->active || !c->pairs || !c->skin || !c->dq || !c->iso || !c->own || !c->nbr_start || !c->tmp || !c->pnrm || !c->flags ||
        !c->smooth_mask || !part || !part_start) {
        r = mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        goto done;
    }
    memcpy(c->rest_pos, mesh->positions, (size_t)n * 3 * sizeof(float));
    memcpy(c->indices, mesh->indices, (size_t)c->tris * 3 * sizeof(uint32_t));
    memcpy(c->joints, mesh->joints, (size_t)n * k * sizeof(uint16_t));
    memcpy(c->weights, mesh->weights, (size_t)n * k * sizeof(float));
    memset(c->flags, 0, n);
    /* Rest normals: given, or area-weighted face normals (the cross product's length is
     * twice the area, so summing raw cross products weights by area). */
    if (mesh->normals) {
        memcpy(c->rest_nrm, mesh->normals, (size_t)n * 3 * sizeof(float));
    } else {
        memset(c->rest_nrm, 0, (size_t)n * 3 * sizeof(float));
        for (uint32_t t = 0; t < c->tris; t++) {
            const uint32_t *tri = c->indices + 3 * (size_t)t;
            marey_vec3 a = mareyi_vtx(c->rest_pos, tri[0]), b = mareyi_vtx(c->rest_pos, tri[1]),
                       cc = mareyi_vtx(c->rest_pos, tri[2]);
            marey_vec3 fn = marey_vec3_cross(marey_vec3_sub(b, a), marey_vec3_sub(cc, a));
            for (int q = 0; q < 3; q++) {
                float *o = c->rest_nrm + 3 * (size_t)tri[q];
                o[0] += fn.x, o[1] += fn.y, o[2] += fn.z;
            }
        }
    }
    for (uint32_t v = 0; v < n; v++) {
        marey_vec3 q = marey_vec3_normalize_or(mareyi_vtx(c->rest_nrm, v), marey_vec3_make(0, 0, 1));
        c->rest_nrm[3 * v] = q.x, c->rest_nrm[3 * v + 1] = q.y, c->rest_nrm[3 * v + 2] = q.z;
    }
    /* One-ring neighbours from the edges. */
    r = mareyi_mesh_edges(c->rest_pos, n, c->indices, c->tris, &al, &edges, &ne, NULL);
    if (r != MAREY_OK) {
        r = mareyi_fail(error, r, "out of memory");
        goto done;
    }
    memset(c->nbr_start, 0, ((size_t)n + 1) * sizeof(uint32_t));
    for (uint32_t e = 0; e < ne; e++) c->nbr_start[edges[e].a + 1]++, c->nbr_start[edges[e].b + 1]++;
    for (uint32_t v = 0; v < n; v++) c->nbr_start[v + 1] += c->nbr_start[v];
    c->nbr = marey_alloc(&al, ((size_t)c->nbr_start[n] ? c->nbr_start[n] : 1) * sizeof(uint32_t));
    c->phi = marey_alloc(&al, ((size_t)c->nbr_start[n] ? c->nbr_start[n] : 1) * sizeof(float));
    if (!c->nbr || !c->phi) {
        r = mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        goto done;
    }
    {
        uint32_t *cur = part; /* scratch cursors */
        memcpy(cur, c->nbr_start, (size_t)n * sizeof(uint32_t));
        for (uint32_t e = 0; e < ne; e++) {
            c->nbr[cur[edges[e].a]++] = edges[e].b;
            c->nbr[cur[edges[e].b]++] = edges[e].a;
        }
    }
    for (uint32_t v = 0; v < n; v++) relax_weights(c, v);
    /* Parts: vertices by dominant joint, those with a dominant weight of at least 0.75. */
    memset(part_start, 0, ((size_t)jc + 1) * sizeof(uint32_t));
    for (int pass = 0; pass < 2; pass++) {
        for (uint32_t v = 0; v < n; v++) {
            const float *w = c->weights + (size_t)v * k;
            uint32_t dom = 0;
            for (uint32_t i = 1; i < k; i++)
                if (w[i] > w[dom]) dom = i;
            float sum = 0;
            for (uint32_t i = 0; i < k; i++) sum += w[i] > 0 ? w[i] : 0;
            uint32_t j = c->joints[(size_t)v * k + dom];
            if (pass == 0) c->own[v] = j;
            if (!(sum > 0) || w[dom] < DOMINANT_MIN * sum) continue;
            if (pass == 0) part_start[j + 1]++;
            else part[part_start[j]++] = v;
        }
        if (pass == 0)
            for (uint32_t j = 0; j < jc; j++) part_start[j + 1] += part_start[j];
        else
            for (uint32_t j = jc; j > 0; j--) part_start[j] = part_start[j - 1];
        if (pass == 1) part_start[0] = 0;
    }
    for (uint32_t j = 0; j < jc; j++) {
        uint32_t cnt = part_start[j + 1] - part_start[j];
        if (cnt < 4) continue;
        r = fit_field(c, j, part + part_start[j], cnt, error);
        if (r != MAREY_OK) goto done;
        c->active[c->active_count++] = j;
    }
    /* Blended pairs: each joint with its parent, both with fields, where the operator asks. */
    if (parents) {
        uint32_t *slot = part_start; /* joint -> active index + 1 (scratch) */
        memset(slot, 0, ((size_t)jc + 1) * sizeof(uint32_t));
        for (uint32_t a = 0; a < c->active_count; a++) slot[c->active[a]] = a + 1;
        for (uint32_t j = 0; j < jc; j++) {
            int32_t pj = parents[j];
            if (pj < 0 || (uint32_t)pj == j || !slot[j] || !slot[pj]) continue;
            marey_implicit_joint_op op = {c->opt.joint_op, c->opt.bulge};
            if (jops) op = jops[j];
            if (op.op != MAREY_IMPLICIT_OP_BLEND) continue;
            float b = op.bulge > 0 ? fminf(op.bulge, 1.0f) : DEFAULT_BULGE;
            c->pairs[c->pair_count++] = (blend_pair){slot[j] - 1, slot[pj] - 1, b};
        }
    }
    /* Rest pose: identity matrices; every vertex's rest value. */
    for (uint32_t j = 0; j < jc; j++) c->skin[j] = marey_mat4_identity();
    marey_implicit_set_pose(c, c->skin);
    for (uint32_t v = 0; v < n; v++) c->iso[v] = eval_union(c, mareyi_vtx(c->rest_pos, v), NULL);
done:
    marey_free(&al, edges, (ne ? ne : 1) * sizeof *edges);
    marey_free(&al, part, (size_t)n * sizeof(uint32_t));
    marey_free(&al, part_start, ((size_t)jc + 1) * sizeof(uint32_t));
    if (r != MAREY_OK) {
        marey_implicit_destroy(c);
        return r;
    }
    *out = c;
    return MAREY_OK;
}
