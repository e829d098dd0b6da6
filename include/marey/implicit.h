/* marey/implicit.h — implicit skinning (Vaillant et al. 2013, "Implicit skinning: real-time
 * skin deformation with contact modeling"): skinning that keeps contact surfaces instead of
 * letting parts pass through each other.
 *
 * Set-up (marey_implicit_create, once per mesh):
 *   - every vertex belongs to its dominant joint (largest weight); each joint's part is
 *     sampled (farthest-point sampling of its vertices, at most `samples_per_bone`) with
 *     the vertex normals;
 *   - a part that is open at an end of its principal axis (no sample within 10% of that
 *     end whose normal points along the axis) gets a cap sample there: on the axis, one
 *     part radius beyond its last sample, with the axis as normal, so that its field
 *     closes in a round end;
 *   - a Hermite RBF (HRBF, Macêdo, Gois & Velho 2011) is fitted to the samples:
 *         h(x) = Σ_j α_j φ(x − x_j) − β_j · ∇φ(x − x_j) + a · x + b,   φ(v) = |v|³,
 *     with h(x_i) = 0, ∇h(x_i) = n_i at every sample and Σ α_j = 0, Σ (α_j x_j + β_j) = 0
 *     (the side conditions of the degree-1 polynomial that φ = r³ needs), solved densely
 *     (LU with partial pivoting, double). h is ~ a signed distance near the samples:
 *     negative inside, positive outside;
 *   - it is reparametrised to a compact field in [0, 1] (Vaillant et al. 2013, §4.1):
 *         f = t(h / r),  t(u) = −3/16 u⁵ + 5/8 u³ − 15/16 u + 1/2 on [−1, 1],
 *         1 for u < −1, 0 for u > 1,
 *     so f = 0.5 on the surface, 1 deep inside, 0 beyond r outside, C¹ (t' = −15/16
 *     (u² − 1)²); r = `support` × the part's radius (mean distance of its samples to its
 *     axis). Outside the samples' box grown by r, f is taken as 0 (the fields are compact);
 *   - h and ∇h are sampled on a grid over that box (cell r/8, at most 160 nodes an axis)
 *     and read back by trilinear interpolation of the four channels, as the paper samples
 *     its fields into 3D textures: ~2k flops per HRBF evaluation become ~70 (measured on
 *     the elbow: an interpolated h within ~1e-3 r of the exact one). `exact_fields`
 *     evaluates the HRBFs instead;
 *   - the fields are composed by union, f = max_j f_j (the "clean union" of the paper), or,
 *     at the joints where the options ask for it (a joint and its parent), by the
 *     gradient-based blend below: f = max(max_j f_j, max over blended pairs of
 *     g(f_j, f_parent)), a blend at those joints and a union everywhere else. Every vertex
 *     keeps its rest value iso_v = f(p_v) (the fit is not exact between samples, and the
 *     blend moves the rest surface at a joint).
 *
 * The gradient-based blend (after Gourmel, Barthe, Cani et al. 2013, "A gradient-based
 * implicit blend", as Vaillant et al. 2013 use it): how much two fields blend depends on
 * the angle α between their gradients, c = cos α = ∇f1·∇f2 / (|∇f1| |∇f2|):
 *     w(c) = bulge · S((c − cos α_u) / (cos α_b − cos α_u)),  S(t) = 3t² − 2t³ on [0, 1]
 *     (0 below, 1 above): full blend for α ≤ α_b (`blend_angle`, 0: 60°), clean union for
 *     α ≥ α_u (`union_angle`, 0: 100°): surfaces that press against each other
 *     (opposite gradients, a contact) keep the union's sharp, non-bulging junction;
 *     surfaces meeting at an angle are blended, which bulges out the fold between them;
 *     with a = (f1 + f2)/2, d = f1 − f2 and the blend width δ = 2 w a (1 − a):
 *         g = a + δ/4 + d² / (4δ)   where |d| < δ,   g = max(f1, f2) elsewhere.
 *     This is the C¹ "rounded max" (g − max = (δ − |d|)² / (4δ) vanishes with its
 *     gradient on |d| = δ) with a width that vanishes at a = 0 and a = 1, so that:
 *     g ≥ max(f1, f2); g ≤ a + a(1 − a)/2 ≤ 1 (values stay in [0, 1]); g(f, 0) = f (a field
 *     is not changed where the other is absent, δ ≤ |d| there: the blend does not act at a
 *     distance and the compact supports are kept); g is symmetric; and for w = 1 the 0.5
 *     iso-surface meets the diagonal f1 = f2 at 0.382 (a = (3 − √5)/2), i.e. the surface
 *     moves out to where each field alone is 0.382: the bulge. g is C¹ in (f1, f2) for w > 0
 *     and C¹ in c (S is); for w = 0 it is the union, C⁰ on f1 = f2 like the paper's clean
 *     union, which is what lets the projection detect contacts. This is not the paper's
 *     closed form (its operators are C∞, built from the 2D-field operators of Barthe et al.
 *     2003); it has the properties this method needs from it, listed above.
 *     Gradient of the composition: ∇g = ∂g/∂f1 ∇f1 + ∂g/∂f2 ∇f2, analytic; the term
 *     ∂g/∂c ∇c is left out (∇c needs the fields' Hessians, which the gridded fields do not
 *     have), so ∇g is exact where α ≤ α_b or α ≥ α_u (S' = 0) and an approximation in the
 *     transition: the projection only needs a direction that decreases |g − iso|.
 *
 * Per frame (marey_implicit_deform):
 *   1. geometric skinning of the rest positions: DQS (Kavan et al. 2008) by default, or LBS;
 *   2. each field moves rigidly with its joint: f_j(x) = f_j^rest(M_j⁻¹ x);
 *   3. projection: each vertex marches p ← p + σ (iso_v − f(p)) ∇f / |∇f|² (σ = `step`),
 *      until |f − iso_v| < 1e-4, or the angle between successive gradients exceeds
 *      `contact_angle` (55°): a gradient discontinuity of the union, i.e. a contact with
 *      another part, where the vertex stops (§4.3). The step that crossed the contact is
 *      bisected for the ridge of the union (where the largest field changes) and the
 *      vertex stops `contact_margin` × r beyond it on its own part's side: the two skins
 *      that meet there then stay on their own sides instead of lying on one surface.
 *      With blended pairs, a step that changes the largest single field (crosses the
 *      union's ridge) is also a contact: the blend makes the field smooth there, so the
 *      angle test alone would let the skins that DQS pushed into each other slide onto
 *      one blended surface and cross (measured on the 120° elbow: 0 intersecting pairs
 *      with this test at the default bulge, tens to hundreds without it); where the
 *      surfaces meet at an angle the blended surface still bulges out in front of that
 *      ridge;
 *   4. tangential relaxation (§4.4), `relax_iterations` times: every vertex not in contact
 *      moves by `relax_strength` towards Σ_k Φ_k q_k, its one-ring barycentre with weights
 *      Φ computed at rest (the weights closest to uniform that reproduce the rest vertex
 *      from its rest neighbours in its tangent plane), projected on the tangent plane of
 *      its rest normal moved by the geometric skinning (the plane Φ was made in, so a
 *      rigidly moved region and the rest pose do not move at all; the paper uses ∇f's,
 *      which differs a little from the mesh normal and makes every vertex drift), then it
 *      is projected again;
 *   5. smoothing: `smooth_iterations` passes of Laplacian smoothing (halfway to the
 *      one-ring mean) on the one-ring neighbours of the contact vertices, which
 *      smooths the crease next to the contact.
 * Vertices outside every field (∇f = 0) keep their geometric skinning position.
 *
 * Limits (measured on the 120° elbow of tests/deform/test_implicit.c, a tube of radius R):
 * like the 2013 method, it relies on the geometric skinning not having crossed the parts'
 * medial axes; past ~135° of bend DQS pushes vertices through the other part and the
 * projection can no longer tell which side they belong to (at 140° it gives more
 * intersecting triangles than DQS: 227 against 188; at 130°, 0 against 94). The clean union leaves a crease on the outer side of
 * a bent joint (the outer skin sits ~10% of R inside the rest radius at 120°); the blend
 * does not fill it (0.4538 against 0.4547 for R = 0.5): its bulge is at the inner fold
 * (mean distance of the fold's vertices to the joint axis 0.517 against 0.498 for the
 * union and 0.487 for DQS, no intersecting pairs at 3.9k vertices; at 10k vertices, 52
 * against the union's 1 and DQS's 62).
 *
 * Threads: every per-vertex pass is split into `thread_count` vertex ranges (pthreads).
 * Memory: the context owns everything it needs; marey_implicit_deform allocates nothing.
 */
#ifndef MAREY_IMPLICIT_H
#define MAREY_IMPLICIT_H

#include "marey/core.h"
#include "marey/math.h"

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Hermite RBF ---------------------------------------------------------------------- */
typedef struct marey_hrbf {
    uint32_t count;
    float *centers; /* count × 3: the samples */
    float *alpha;   /* count */
    float *beta;    /* count × 3 */
    float a[3], b;  /* the polynomial a · x + b */
} marey_hrbf;

/* Fits h to `count` points with unit normals (both count × 3). Fails with INVALID_ARGUMENT
 * for NULLs or count < 2, INVALID_DATA for a non-finite input or a singular system (two
 * samples at the same place), OUT_OF_MEMORY. Release with marey_hrbf_reset. */
MAREY_API marey_result marey_hrbf_fit(const float *points, const float *normals, uint32_t count,
                                      const marey_allocator *allocator, marey_hrbf *out,
                                      marey_error *error);
MAREY_API void marey_hrbf_reset(marey_hrbf *hrbf, const marey_allocator *allocator);
#define marey_hrbf_free marey_hrbf_reset /* the name before 0.2 */
/* h(x), and ∇h(x) into gradient when not NULL. */
MAREY_API float marey_hrbf_eval(const marey_hrbf *hrbf, marey_vec3 x, marey_vec3 *gradient);
/* The compact reparametrisation t(h / r) above, and its derivative in h when not NULL. */
MAREY_API float marey_implicit_compact(float h, float r, float *derivative);

/* The gradient-based blend g(f1, f2) above for fields f1, f2 in [0, 1] whose gradients
 * make an angle of cosine cos_angle, with bulge in [0, 1] and angles α_b < α_u in radians
 * (0 for each: the defaults 0.25, 60°, 100°). Writes ∂g/∂f1, ∂g/∂f2, ∂g/∂cos_angle into derivatives when not
 * NULL (on f1 = f2 with w = 0, the union's kink, it gives ½, ½). */
MAREY_API float marey_implicit_blend(float f1, float f2, float cos_angle, float bulge,
                                     float blend_angle, float union_angle, float derivatives[3]);

/* ---- implicit skinning --------------------------------------------------------------------- */
typedef enum marey_implicit_base {
    MAREY_IMPLICIT_BASE_DQS = 0,
    MAREY_IMPLICIT_BASE_LBS
} marey_implicit_base;

/* The rest mesh and its weights (copied by marey_implicit_create). */
typedef struct marey_implicit_mesh {
    uint32_t vertex_count;
    const float *positions;  /* vertex_count × 3, rest pose */
    const float *normals;    /* vertex_count × 3, or NULL: area-weighted from the triangles */
    uint32_t triangle_count;
    const uint32_t *indices; /* triangle_count × 3 */
    uint32_t influence_count;
    const uint16_t *joints;  /* vertex_count × influence_count palette indices */
    const float *weights;    /* vertex_count × influence_count, normalised */
    uint32_t joint_count;    /* palette size */
} marey_implicit_mesh;

/* How a joint's field composes with its parent's. */
typedef enum marey_implicit_op {
    MAREY_IMPLICIT_OP_UNION = 0, /* max: contact everywhere, no bulge */
    MAREY_IMPLICIT_OP_BLEND      /* the gradient-based blend above */
} marey_implicit_op;

typedef struct marey_implicit_joint_op {
    marey_implicit_op op;
    float bulge; /* w's scale in [0, 1] for BLEND; 0: 0.25 (values above 1 are clamped) */
} marey_implicit_joint_op;

/* Zero-initialise: zero means the default. */
typedef struct marey_implicit_options {
    MAREY_OPTIONS_BEGIN
    uint32_t samples_per_bone;  /* 0: 64 */
    float support;              /* r / part radius; 0: 1.5 */
    float step;                 /* σ; 0: 0.35 (the paper's) */
    uint32_t max_steps;         /* projection steps per pass; 0: 30 */
    float contact_angle;        /* radians; 0: 55° */
    float contact_margin;       /* gap kept on each side of a contact, / r; 0: 0.02 */
    uint32_t relax_iterations;  /* 0: 4 */
    float relax_strength;       /* 0: 0.5 */
    uint32_t smooth_iterations; /* 0: 2; use no_smoothing for none */
    bool exact_fields;          /* evaluate the HRBFs exactly instead of on their grids */
    bool no_relaxation;
    bool no_smoothing;
    marey_implicit_base base;
    /* Composition (copied by marey_implicit_create). parents: joint_count palette indices
     * of each joint's parent, negative for a root; NULL: no joint pairs, a union of all
     * fields. joint_ops: joint_count entries, how joint j's field composes with its
     * parent's; NULL: `joint_op` with `bulge` at every joint. A pair is blended only when
     * both joints have fields. */
    const int32_t *parents;
    const marey_implicit_joint_op *joint_ops;
    marey_implicit_op joint_op; /* 0: union */
    float bulge;                /* 0: 0.25 */
    float blend_angle;          /* α_b, radians; 0: 60° */
    float union_angle;          /* α_u, radians; 0: 100° (must exceed α_b, else the default) */
    uint32_t thread_count;      /* 0 or 1: the calling thread */
    marey_allocator allocator;
    MAREY_OPTIONS_END
} marey_implicit_options;

typedef struct marey_implicit_report {
    uint32_t vertices_projected; /* inside some field's support */
    uint32_t vertices_contact;   /* stopped at a gradient discontinuity */
    uint32_t vertices_unconverged; /* left more than 1e-3 off their iso-value */
    float max_iso_error;         /* |f − iso| after the last projection, over non-contact ones */
} marey_implicit_report;

typedef struct marey_implicit marey_implicit;

/* Builds the fields. Fails with INVALID_ARGUMENT (NULLs, zero counts, influence_count
 * above 32), INVALID_DATA (an index, joint or parent out of range, non-finite data; an HRBF fit
 * that fails names the joint), OUT_OF_MEMORY. */
MAREY_API marey_result marey_implicit_create(const marey_implicit_mesh *mesh,
                                             const marey_implicit_options *options,
                                             marey_implicit **out, marey_error *error);
MAREY_API void marey_implicit_destroy(marey_implicit *ctx);
/* The field of palette joint j (NULL when its part was too small to fit: under 4 samples). */
MAREY_API const marey_hrbf *marey_implicit_field(const marey_implicit *ctx, uint32_t joint);
/* The support radius r of joint j's field (0 without a field). */
MAREY_API float marey_implicit_field_radius(const marey_implicit *ctx, uint32_t joint);

/* Poses the fields with the skinning matrices (joint_count of them, M_j = T_j B_j⁻¹; their
 * rigid parts are used for DQS and for the fields). */
MAREY_API void marey_implicit_set_pose(marey_implicit *ctx, const marey_mat4 *skin_matrices);
/* The composed field f at x in the current pose (the rest pose before any set_pose), with
 * its gradient when not NULL. */
MAREY_API float marey_implicit_eval(const marey_implicit *ctx, marey_vec3 x, marey_vec3 *gradient);
/* Geometric skinning only (step 1) of the rest mesh in the current pose. */
MAREY_API void marey_implicit_skin_geometric(const marey_implicit *ctx, marey_implicit_base base,
                                             float *out_positions);
/* One frame: set_pose, then steps 1–5 into out_positions (vertex_count × 3). */
MAREY_API void marey_implicit_deform(marey_implicit *ctx, const marey_mat4 *skin_matrices,
                                     float *out_positions, marey_implicit_report *report);

/* Pairs of triangles of a mesh that intersect each other, not counting pairs that share a
 * vertex index (neighbours always touch). Two non-coplanar triangles intersect when an
 * edge of one crosses the other (segment–triangle test, Möller & Trumbore); exactly
 * coplanar pairs are not counted. Candidate pairs come from a BVH over the triangles. */
MAREY_API marey_result marey_implicit_count_self_intersections(const float *positions,
                                                               uint32_t vertex_count,
                                                               const uint32_t *indices,
                                                               uint32_t triangle_count,
                                                               const marey_allocator *allocator,
                                                               uint64_t *out_pairs,
                                                               marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_IMPLICIT_H */
