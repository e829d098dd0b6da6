/* marey/deform.h — shape deformers (twist, vortex, bend, taper, squash-and-stretch) and
 * free-form deformation lattices (Bernstein and B-spline).
 *
 * Global deformers (the lecture's "déformeurs non-linéaires", Barr 1984) move every point
 * by a matrix that depends on the point: p' = M(p) p. Each deformer works in its own
 * frame: a centre c and a unit axis a (the deformer's local z), and, where a direction
 * across the axis matters (bend), a reference axis r (the local x, made perpendicular to a
 * by Gram-Schmidt). A world point p has local coordinates
 *     x = (p − c)·x̂,  y = (p − c)·ŷ,  z = (p − c)·â,   x̂ = r⊥ / |r⊥|, ŷ = â × x̂,
 * the deformer f acts on (x, y, z), and the result goes back to world space. The region
 * [z0, z1] is measured along the axis from the centre, in the asset's length units.
 *
 *   twist   r(z) = 0 below z0, θmax (z − z0)/(z1 − z0) in between, θmax above;
 *           (x, y, z) → (cos r x − sin r y, sin r x + cos r y, z)          [amount = θmax]
 *   vortex  α = r(z) · exp(−(x² + y²) / ρ²), then the same rotation by α.  [amount = θmax,
 *           radius = ρ: the distance from the axis at which the angle has fallen to 1/e.
 *           ρ = 1 is the lecture's formula exp(−(x² + y²)).]
 *   bend    Barr 1984: the part of the axis between z0 and z1 is rolled onto a circle of
 *           curvature k (radius 1/k) in the local x–z plane, bending towards +x; below z0
 *           nothing moves, above z1 the shape continues straight (rigidly) along the end
 *           tangent. θ(z) = k (clamp(z, z0, z1) − z0):
 *             x' = (1 − cos θ)/k + x cos θ + e sin θ
 *             z' = z0 + sin θ / k − x sin θ + e cos θ       (z ≥ z0; e = max(z − z1, 0))
 *           Give either the total angle θmax = k (z1 − z0) in `amount`, or k in
 *           `curvature` (then `amount` must be 0).
 *   taper   Barr 1984: (x, y, z) → (f(z) x, f(z) y, z) with f = 1 below z0, rising
 *           linearly to `amount` at z1, `amount` above.
 *   squash  (x, y, z) → (x/√s, y/√s, s z), s = `amount` > 0. det = 1: the volume is kept
 *           exactly (Disney's squash and stretch).
 *   ffd     a marey_lattice (below), Sederberg & Parry 1986.
 *
 * Envelope: p'' = p + e (f(p) − p), e in [0, 1]: 0 leaves the mesh alone, 1 is the full
 * deformer. (Squash keeps the volume only at e = 1: the blend of two volume-preserving maps
 * is not volume preserving.)
 *
 * Normals are moved by the inverse transpose of the analytic Jacobian J of p → p''
 * (computed as the cofactor matrix times sign(det J)) and renormalised to unit length.
 *
 * Memory and threads: the kernels write into caller-owned strided arrays (float xyz with a
 * byte stride, so interleaved vertex data works; the output may be the input itself),
 * over a vertex range [begin, end) so that callers can split work over threads. They
 * never allocate. marey_deform_apply_threaded() is a pthreads helper that does the split.
 * Twist, vortex, bend, taper, squash and both FFD bases have AVX2 kernels, used at the
 * AVX2 SIMD level and above (marey_get_simd_level in marey/core.h); the scalar reference
 * runs at MAREY_SIMD_SCALAR (marey_set_simd_level, or MAREY_SIMD_LEVEL=scalar).
 */
#ifndef MAREY_DEFORM_H
#define MAREY_DEFORM_H

#include "marey/core.h"
#include "marey/curve.h"
#include "marey/math.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- free-form deformation lattices -----------------------------------------------------
 * Sederberg & Parry 1986. A parallelepiped with origin q and edge vectors S, T, U (any
 * three independent vectors, not only orthogonal ones). A point X has lattice coordinates
 *     s = (T×U)·(X − q) / (T×U)·S,  t = (U×S)·(X − q) / (U×S)·T,  u = (S×T)·(X − q) / (S×T)·U
 * (so X = q + s S + t T + u U), in [0, 1]³ inside the lattice. The control points g_ijk,
 * i < points[0], j < points[1], k < points[2], define
 *     X'(s, t, u) = Σ_i Σ_j Σ_k g_ijk B_i(s) B_j(t) B_k(u).
 *
 * MAREY_LATTICE_BERNSTEIN: B_i = Bernstein polynomials of degree points[axis] − 1 (the
 *   paper's l, m, n). Every control point influences the whole lattice.
 * MAREY_LATTICE_BSPLINE: clamped (open) uniform B-splines of degree[axis] (0 = cubic,
 *   reduced to points − 1 when there are fewer points): knots 0 (degree + 1 times), the
 *   interior knots j / (points − degree) evenly spaced, 1 (degree + 1 times). A control
 *   point only moves the points whose lattice coordinate lies in its support of
 *   degree + 1 knot spans (local control); the clamped ends make the lattice faces
 *   interpolate the outer control points. With no interior knots this is Bernstein.
 *
 * Rest positions: g_ijk = q + ξ_i S + ξ_j T + ξ_k U with ξ the Greville abscissae of the
 * knots (ξ_i = (t_{i+1} + … + t_{i+p}) / p; i / l for Bernstein). There, the map is the
 * identity (linear precision); marey_lattice_rest_point() gives them and
 * marey_lattice_init_box() places every point there.
 *
 * Points outside [0, 1]³:
 *   MAREY_LATTICE_OUTSIDE_KEEP (default): left where they are. The mesh tears at the
 *     lattice faces unless the outer control points are left at rest.
 *   MAREY_LATTICE_OUTSIDE_EXTRAPOLATE: the polynomials of the end spans are evaluated
 *     beyond [0, 1] (continuous, but grows quickly far away from the lattice).
 */
typedef enum marey_lattice_basis {
    MAREY_LATTICE_BERNSTEIN = 0,
    MAREY_LATTICE_BSPLINE
} marey_lattice_basis;

typedef enum marey_lattice_outside {
    MAREY_LATTICE_OUTSIDE_KEEP = 0,
    MAREY_LATTICE_OUTSIDE_EXTRAPOLATE
} marey_lattice_outside;

/* Most control points along one axis (a degree-31 Bernstein lattice). */
#define MAREY_LATTICE_MAX_POINTS 32

typedef struct marey_lattice {
    marey_vec3 origin;  /* q */
    marey_vec3 axes[3]; /* S, T, U: full edge vectors (not unit) */
    uint32_t points[3]; /* control points per axis: l + 1, m + 1, n + 1, each 2..32 */
    uint32_t degree[3]; /* B-spline degree per axis; 0 = 3; ignored for Bernstein */
    marey_lattice_basis basis;
    marey_lattice_outside outside;
    /* points[0]·points[1]·points[2] points, g_ijk at i + points[0]·(j + points[1]·k).
     * Caller-owned (or in the arena given to marey_lattice_load_memory). */
    marey_vec3 *control;
} marey_lattice;

/* Checks counts, the axes (independent: |det[S T U]| above 1e-6 of |S||T||U|),
 * finiteness of the control points. */
MAREY_API marey_result marey_lattice_validate(const marey_lattice *lattice, marey_error *error);
/* points[0]·points[1]·points[2] (0 when any is 0). */
MAREY_API size_t marey_lattice_point_count(const marey_lattice *lattice);
/* The degree actually used along an axis (points − 1 for Bernstein). */
MAREY_API uint32_t marey_lattice_axis_degree(const marey_lattice *lattice, int axis);
/* The undeformed position of control point (i, j, k) (Greville abscissae, see above). */
MAREY_API marey_vec3 marey_lattice_rest_point(const marey_lattice *lattice, uint32_t i, uint32_t j,
                                              uint32_t k);
/* Lattice coordinates (s, t, u) of a world point. */
MAREY_API marey_vec3 marey_lattice_local(const marey_lattice *lattice, marey_vec3 p);
/* Sets origin and axes to the box [min, max] (an axis of zero extent is widened
 * symmetrically to 1e-3 of the largest extent, or to 1 when the box is a point, so that a
 * flat mesh still gets a valid lattice), points to divisions + 1, and fills
 * `control` (capacity `control_capacity` points) with the rest positions. The basis,
 * degree and outside fields are kept as the caller set them. divisions of 0 or above 31
 * are rejected. */
MAREY_API marey_result marey_lattice_init_box(marey_lattice *lattice, marey_vec3 min, marey_vec3 max,
                                              const uint32_t divisions[3], marey_vec3 *control,
                                              size_t control_capacity, marey_error *error);
/* Evaluates the lattice map at one point, with its Jacobian (column-major 3×3, world to
 * world) when `jacobian` is not NULL. Points outside follow `outside`. */
MAREY_API marey_vec3 marey_lattice_eval(const marey_lattice *lattice, marey_vec3 p,
                                        marey_mat3 *jacobian);

/* The lattice JSON format, its loader and writer are in marey/formats.h (marey-io). */

/* ---- deformers ------------------------------------------------------------------------ */
typedef enum marey_deformer_type {
    MAREY_DEFORMER_TWIST = 0,
    MAREY_DEFORMER_VORTEX,
    MAREY_DEFORMER_BEND,
    MAREY_DEFORMER_TAPER,
    MAREY_DEFORMER_SQUASH,
    MAREY_DEFORMER_FFD,
    MAREY_DEFORMER_TYPE_COUNT
} marey_deformer_type;

/* One deformer. Start from marey_deformer_default(type) (axis +z, envelope 1, radius 1,
 * region [0, 1], amount 0 = no change for twist/vortex/bend, 1 for taper/squash); a
 * zeroed struct has envelope 0, which leaves the mesh alone. */
typedef struct marey_deformer {
    marey_deformer_type type;
    marey_vec3 center; /* c: origin of the local frame */
    marey_vec3 axis;   /* â: local z; any non-zero length (normalised here) */
    marey_vec3 ref;    /* local x before Gram-Schmidt; zero: any vector perpendicular to
                          the axis (the world axis least aligned with it) */
    float z0, z1;      /* region along the axis, z0 < z1 (twist, vortex, bend, taper) */
    float amount;      /* twist/vortex: θmax (radians); bend: total angle (radians);
                          taper: scale at z1; squash: s */
    float curvature;   /* bend only: k (1/length) instead of the total angle, or 0 */
    float radius;      /* vortex: ρ > 0 */
    float envelope;    /* 0..1 */
    const marey_lattice *lattice; /* ffd: the lattice (world space; frame fields unused) */
} marey_deformer;

MAREY_API marey_deformer marey_deformer_default(marey_deformer_type type);
/* "twist", "vortex", "bend", "taper", "squash", "ffd"; NULL for an invalid type. */
MAREY_API const char *marey_deformer_type_name(marey_deformer_type type);
/* Checks the parameters: a zero or non-finite axis, a reference axis parallel to it,
 * z0 >= z1, radius <= 0, squash s <= 0, an envelope outside [0, 1], a bend given both
 * an angle and a curvature, an invalid lattice. The message names the field. */
MAREY_API marey_result marey_deformer_validate(const marey_deformer *deformer, marey_error *error);

/* Vertices: caller-owned float xyz arrays with byte strides (0 = tightly packed, 12;
 * otherwise a multiple of 4 and at least 12). positions_out (and normals_out) may be
 * the same array as the input; partly overlapping arrays are not allowed. Normals are
 * optional (normals_in NULL: none written). */
typedef struct marey_deform_vertices {
    size_t count;
    const float *positions_in;
    size_t positions_in_stride;
    float *positions_out;
    size_t positions_out_stride;
    const float *normals_in; /* or NULL */
    size_t normals_in_stride;
    float *normals_out;      /* required when normals_in is set */
    size_t normals_out_stride;
} marey_deform_vertices;

/* Applies deformers[0], then deformers[1], ... to vertices [begin, end) of `v`. Validates
 * everything first (O(count), nothing touched on failure); never allocates. With no
 * deformers the input is copied to the output. Work goes in blocks of a few hundred
 * vertices through the whole stack, so a stack costs one pass over memory. */
MAREY_API marey_result marey_deform_apply(const marey_deformer *deformers, size_t count,
                                          const marey_deform_vertices *v, size_t begin, size_t end,
                                          marey_error *error);
/* The same over all v->count vertices, split into `threads` contiguous ranges run on
 * pthreads (threads <= 1: the calling thread only). Creates the threads per call (tens of
 * microseconds), so use it for large meshes. */
MAREY_API marey_result marey_deform_apply_threaded(const marey_deformer *deformers, size_t count,
                                                   const marey_deform_vertices *v, int threads,
                                                   marey_error *error);
/* One point through one deformer, with the Jacobian of p → p'' when `jacobian` is not
 * NULL (scalar reference; the deformer must be valid). */
MAREY_API marey_vec3 marey_deformer_eval(const marey_deformer *deformer, marey_vec3 p,
                                         marey_mat3 *jacobian);

/* ---- a stack driven by curves -------------------------------------------------------------
 * Each entry is a deformer and optional scalar curves (dim 1) that replace its amount,
 * envelope and region bounds at a time t. marey_deform_stack_eval writes the deformers for
 * time t into `out` (count entries, caller-owned), ready for marey_deform_apply. */
typedef struct marey_deform_stack_entry {
    marey_deformer deformer;
    const marey_curve *amount;   /* or NULL: deformer.amount */
    const marey_curve *envelope; /* or NULL: deformer.envelope (values clamped to [0, 1]) */
    const marey_curve *z0;       /* or NULL */
    const marey_curve *z1;       /* or NULL */
} marey_deform_stack_entry;

MAREY_API marey_result marey_deform_stack_eval(const marey_deform_stack_entry *entries, size_t count,
                                               float t, marey_deformer *out, marey_error *error);

/* ---- fold check ---------------------------------------------------------------------------
 * Deformers can make a surface pass through itself (the lecture's known limit).
 * marey_deform_check_folds counts triangles whose normal turned over against the original:
 * (n_original · n_deformed) < 0, with n = (b − a) × (c − a). That is exact for deformations
 * that turn no part of the surface by more than 90°; a bend of 180° turns sound triangles
 * over too. marey_deform_check_folds_stack compares instead with the original normal
 * carried by the stack's Jacobian at the triangle's centroid (sign(det J) cof(J) n, chain
 * rule through the stack): rotations never count, and a triangle counts when the mesh is
 * turned inside out there (det J < 0, e.g. a bend beyond its centre of curvature) or when
 * the triangle is too large for the deformation to be near-linear over it. `deformed`
 * must be the output of that stack. Triangles of zero area in either mesh are counted in
 * `degenerate` instead (their orientation is undefined). */
typedef struct marey_fold_report {
    size_t triangles;  /* triangles checked */
    size_t folded;     /* normal flipped */
    size_t degenerate; /* zero area before or after */
} marey_fold_report;

MAREY_API marey_result marey_deform_check_folds(const float *original, size_t original_stride,
                                                const float *deformed, size_t deformed_stride,
                                                size_t vertex_count, const uint32_t *indices,
                                                size_t triangle_count, marey_fold_report *report,
                                                marey_error *error);
MAREY_API marey_result marey_deform_check_folds_stack(const marey_deformer *deformers, size_t count,
                                                      const float *original, size_t original_stride,
                                                      const float *deformed, size_t deformed_stride,
                                                      size_t vertex_count, const uint32_t *indices,
                                                      size_t triangle_count, marey_fold_report *report,
                                                      marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_DEFORM_H */
