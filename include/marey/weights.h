/* marey/weights.h — skinning weights computed from a mesh and a skeleton.
 *
 * The lecture: weights are painted by an artist and/or computed automatically (Euclidean,
 * harmonic, geodesic distance). All three methods here work on the bind pose: a triangle
 * mesh and a set of bones, each a segment in the same space as the vertices.
 *
 * Bones. A bone is the segment from a joint (head) to one of its children (tail), and it
 * moves with the head joint: the vertices it wins are skinned by that joint, so a joint
 * with three children (a hip) has three segments, all driving it. A leaf joint (no
 * children: a BVH End Site, a finger tip) has no segment of its own, so by default it
 * drives nothing: the region beyond it goes to its parent's bone, which is how BVH End
 * Sites are meant. With `leaf_bones`, each leaf instead gets a segment from itself along
 * its parent's direction, `leaf_fraction` of the parent bone long (0: 0.5): useful for
 * skeletons whose last joint is a real joint (a hand at the end of an arm). A skeleton of
 * only roots (no parent-child pair) gives one point bone per joint.
 *
 * Methods (w_b is the weight of bone b at a vertex, before the per-joint sum):
 *
 *   EUCLIDEAN  d_b = distance from the vertex to bone b's segment;
 *              w_b = (d_min / d_b)^p with d_min = min_b d_b and p = `falloff` (0: 2),
 *              which is the inverse-power falloff 1/d^p normalised so that it stays
 *              finite: a vertex on a segment (d_min = 0) gets 1 from that bone and 0 from
 *              the others. Monotone: moving towards a bone raises its weight.
 *
 *   HEAT       Baran & Popović 2007 ("Automatic rigging and animation of 3D characters",
 *              §4): for every bone i, (−Δ + H) wⁱ = H pⁱ, with Δ the cotangent Laplacian,
 *              H_jj = k c / d_j² where d_j is the distance from vertex j to the nearest
 *              bone VISIBLE from it (the segment from the vertex to the bone's closest
 *              point crosses no mesh triangle; a BVH makes the test fast), k the number of
 *              bones tied at that distance (within 1e-3 relative), c = `heat_c` (0: 1, the
 *              paper's value), and pⁱ_j = 1/k for the tied nearest visible bones, else 0.
 *              A vertex that sees no bone has H_jj = 0: its weights are the harmonic
 *              interpolation of its neighbours'. Solved in the symmetric form
 *              (L + A H) wⁱ = A H pⁱ, where −Δ = A⁻¹ L, L the cotangent stiffness matrix
 *              (L_jk = −½ (cot α_jk + cot β_jk)) and A the lumped (barycentric, a third of
 *              each incident triangle's area) vertex areas: the matrix is the same for every
 *              bone, so the solver gets it once with one right-hand side per bone (see
 *              "Solvers" below). Then clamped to [0, 1].
 *              Cotangent weights: an edge whose ½ Σ cot is negative (the opposite angles
 *              sum past 180°: obtuse, badly shaped triangles) is clamped to 0, and one
 *              above 1e4 (a near-degenerate triangle) to 1e4: L then has non-positive
 *              off-diagonals and is diagonally dominant, so the system stays positive
 *              definite and the discrete maximum principle keeps every weight in [0, 1]
 *              (counted in report.clamped_cotangents). Triangles of (nearly) zero area
 *              contribute no cotangent (report.degenerate_triangles). Non-manifold edges
 *              (more than two triangles) just add every triangle's cotangent: L stays a
 *              sum of per-triangle positive semi-definite matrices.
 *              Islands: the mesh is split into connected components (by edges of positive
 *              weight). The system is singular on a component where no vertex has H > 0,
 *              which is how other tools end up with all-zero weights; here such a component
 *              (no vertex sees any bone) uses the nearest bone ignoring visibility instead
 *              (report.components_fallback, report.vertices_fallback), a component with no
 *              area at all, and every vertex used by no triangle, gets Euclidean weights
 *              (report.components_euclidean, report.vertices_unreferenced). Every vertex
 *              therefore gets weights, and the report says which route each part took.
 *
 *   GEODESIC   Distances along the surface instead of through space, so weights do not
 *              leak across a gap (between two legs, two fingers). Every vertex is a seed of
 *              its nearest visible bone (as for HEAT, nearest ignoring visibility where it
 *              sees none) with the straight distance to it; g_b(v) = min over the seeds s of
 *              bone b of d_b(s) + path(s, v), path the shortest path along mesh edges
 *              (Dijkstra, one multi-source run per bone). A bone with no seed starts from
 *              the vertex nearest to it. g_b ≥ d_b everywhere (triangle inequality) and
 *              g_b = d_b at bone b's own seeds, so near a bone the weights are the
 *              Euclidean ones, and across a gap they fall off with the walk around it.
 *              Then the EUCLIDEAN falloff on g. Edge paths overestimate true geodesics by
 *              at most the zig-zag factor of the triangulation (≤ 2/√3 on a regular
 *              triangular grid, depending on direction), which only scales the falloff.
 *              A component no seed of bone b reaches gets g_b = ∞ (weight 0).
 *
 * Post-processing, for every method (in this order): the bone weights are summed per joint
 * (bones sharing a head joint), the `max_influences` largest joints are kept (the lecture's
 * "4–5"), each vertex is normalised, weights below `prune` (0: 0.01; negative: none) are
 * dropped (a vertex keeps at least its largest) and it is renormalised to sum to 1 (the
 * last three by marey/skin.h's marey_skin_weights_normalize and _prune). Outputs are sorted by
 * decreasing weight (slot 0 is the dominant joint), unused slots hold joint 0 weight 0.
 *
 * Solvers (HEAT). The system goes to `heat_solver` as a marey_sparse_spd: n × n, symmetric
 * positive definite, in compressed-column form holding the LOWER triangle only (the upper
 * is its mirror): column j's entries are values[col_start[j] .. col_start[j+1]), their rows
 * row_index[...] strictly increasing, the first being the diagonal (row j, > 0). The
 * right-hand sides B and solutions X are column-major, n × rhs_count (column c at
 * B + c·n). The solver writes every entry of X or fails. marey builds this matrix as an
 * M-matrix (positive diagonal, non-positive off-diagonals, diagonally dominant).
 *
 *   NULL (the default): the built-in solver of marey-core, conjugate gradients
 *       preconditioned by an incomplete Cholesky factorisation without fill, IC(0)
 *       (Jacobi if IC(0) breaks down, which it cannot on an M-matrix), one bone per
 *       thread (`thread_count`). Stops when ‖b − A x‖₂ ≤ τ ‖b‖₂ with τ = 2^6 ε √n
 *       (ε = DBL_EPSILON: the rounding floor of a residual in double grows like ε √n,
 *       below which the true residual stalls; 2.0e-12 at n = 20k), after at most
 *       20 √n + 500 iterations (or n + 10, whichever is less), else NOT_CONVERGED. Its
 *       weights match CHOLMOD's within 2^-20 ≈ 1e-6 (tested; float rounding, measured
 *       ≤ 2e-7).
 *   marey_heat_cholmod_solve (marey/heat.h, tier marey-heat): CHOLMOD's sparse Cholesky,
 *       faster on large meshes and many bones (docs/weights.md has both timed).
 *   your own: any marey_sparse_spd_solve_fn; `heat_solver_user` is passed as `user`
 *       (NULL passes a pointer to the options' allocator).
 */
#ifndef MAREY_WEIGHTS_H
#define MAREY_WEIGHTS_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/math.h"
#include "marey/skeleton.h"

#include <stdbool.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The most influences per vertex marey_weights_compute writes. */
#define MAREY_WEIGHTS_MAX_INFLUENCES 16

typedef struct marey_bone {
    marey_vec3 head; /* the driving joint's bind-pose position */
    marey_vec3 tail; /* the child's position (== head for a point bone) */
    uint32_t joint;  /* the index written to the output joints (skeleton joint, palette) */
} marey_bone;

/* Zero-initialise: leaves drive nothing. */
typedef struct marey_bone_options {
    MAREY_OPTIONS_BEGIN
    bool leaf_bones;     /* give each leaf joint a segment along its parent's direction */
    float leaf_fraction; /* its length as a fraction of the parent bone's; 0: 0.5 */
    MAREY_OPTIONS_END
} marey_bone_options;

/* The bones of a skeleton in the pose whose model matrices are `model` (FK of the rest
 * pose for the bind pose), `joint` set to the skeleton joint index. Writes at most
 * `capacity` bones (bones may be NULL with capacity 0) and returns how many there are:
 * call once to count, then to fill. options NULL: defaults. */
MAREY_API uint32_t marey_weights_bones_from_skeleton(const marey_skeleton *skeleton,
                                                     const marey_mat4 *model,
                                                     const marey_bone_options *options,
                                                     marey_bone *bones, uint32_t capacity);

typedef enum marey_weights_method {
    MAREY_WEIGHTS_METHOD_EUCLIDEAN = 0,
    MAREY_WEIGHTS_METHOD_HEAT,
    MAREY_WEIGHTS_METHOD_GEODESIC,
    MAREY_WEIGHTS_METHOD_COUNT
} marey_weights_method;

/* "euclid", "heat", "geodesic"; NULL for an invalid value. */
MAREY_API const char *marey_weights_method_name(marey_weights_method method);
/* Accepts those names (and "euclidean"). */
MAREY_API bool marey_weights_method_parse(const char *name, marey_weights_method *out);

/* A triangle mesh in the bones' space. */
typedef struct marey_weights_mesh {
    uint32_t vertex_count;
    const float *positions;  /* vertex_count × 3 */
    uint32_t triangle_count;
    const uint32_t *indices; /* triangle_count × 3 */
} marey_weights_mesh;

/* A sparse symmetric positive-definite matrix: lower triangle, compressed columns (see
 * "Solvers" above). */
typedef struct marey_sparse_spd {
    uint32_t n;                 /* rows = columns */
    uint32_t nnz;               /* entries stored (lower triangle with the diagonal) */
    const uint32_t *col_start;  /* n + 1; col_start[0] = 0, col_start[n] = nnz */
    const uint32_t *row_index;  /* nnz; per column increasing, the diagonal first */
    const double *values;       /* nnz */
} marey_sparse_spd;

/* Solves A X = B for rhs_count right-hand sides (B, X: n × rhs_count, column-major). */
typedef marey_result (*marey_sparse_spd_solve_fn)(void *user, const marey_sparse_spd *A,
                                                  const double *B, uint32_t rhs_count,
                                                  double *X, marey_error *error);

/* The built-in solver as a marey_sparse_spd_solve_fn (one thread; user: a const
 * marey_allocator * or NULL). INVALID_ARGUMENT for a matrix not laid out as above,
 * INVALID_DATA for a non-positive diagonal, NOT_CONVERGED when CG breaks down (A not
 * positive definite) or misses the tolerance within the iteration cap. */
MAREY_API marey_result marey_sparse_spd_solve_pcg(void *user, const marey_sparse_spd *A,
                                                  const double *B, uint32_t rhs_count,
                                                  double *X, marey_error *error);

/* Zero-initialise: zero means the default. */
typedef struct marey_weights_options {
    MAREY_OPTIONS_BEGIN
    marey_weights_method method;
    uint32_t max_influences; /* 1..MAREY_WEIGHTS_MAX_INFLUENCES; 0: 4 */
    float falloff;           /* EUCLIDEAN, GEODESIC: the exponent p; 0: 2 */
    float heat_c;            /* HEAT: c in H_jj = c / d_j²; 0: 1 */
    float prune;             /* drop weights below this; 0: 0.01; negative: keep all */
    bool ignore_visibility;  /* HEAT, GEODESIC: every bone counts as visible */
    /* Vertices at exactly the same position are welded into one for the computation and
     * get the same weights (meshes are split at UV and normal seams, which would cut the
     * surface into pieces that heat and geodesic distances cannot cross). true: keep them
     * apart. */
    bool no_weld;
    uint32_t thread_count;   /* visibility, distances, built-in solver; 0 or 1: this thread */
    marey_allocator allocator;
    marey_sparse_spd_solve_fn heat_solver; /* HEAT: NULL: the built-in (CG with IC(0)) */
    void *heat_solver_user;  /* its `user`; NULL: a pointer to `allocator` */
    MAREY_OPTIONS_END
} marey_weights_options;

/* What was done. Zeroed by marey_weights_compute before it fills it. */
typedef struct marey_weights_report {
    uint32_t bones;
    uint32_t vertices_welded;       /* vertices merged into an earlier one at the same spot */
    uint32_t components;            /* connected parts (HEAT, GEODESIC) */
    uint32_t components_fallback;   /* HEAT: parts where no vertex sees a bone */
    uint32_t components_euclidean;  /* HEAT: parts without area: Euclidean weights */
    uint32_t vertices_fallback;     /* vertices in those two kinds of parts */
    uint32_t vertices_invisible;    /* vertices that see no bone (before any fallback) */
    uint32_t vertices_unreferenced; /* in no triangle: Euclidean weights */
    uint32_t degenerate_triangles;  /* no cotangent (repeated index or no area) */
    uint32_t clamped_cotangents;    /* HEAT: edge weights clamped to [0, 1e4] */
    uint32_t boundary_edges;        /* edges of one triangle */
    uint32_t nonmanifold_edges;     /* edges of more than two triangles */
    uint32_t weights_pruned;        /* weights set to 0 by `prune` */
    uint32_t max_influences_used;   /* the largest number of non-zero weights of a vertex */
    uint32_t solver_iterations;     /* HEAT, built-in solver: the most CG iterations of a bone */
    double solver_residual;         /* HEAT, built-in solver: the largest ‖b − A x‖ / ‖b‖ */
    double seconds_visibility;      /* nearest visible bones */
    double seconds_factor;          /* HEAT: building the system (edges, areas, H, matrix) */
    double seconds_solve;           /* HEAT: the solver (CHOLMOD: analysis, factorisation and
                                     * solves; built-in: IC(0) and CG); GEODESIC: Dijkstra */
    double seconds_total;
} marey_weights_report;

/* Computes weights for every vertex: out_joints and out_weights hold vertex_count × k
 * entries (k = max_influences), joints being the bones' `joint` values. Fails with
 * INVALID_ARGUMENT for NULL inputs, no bones, k out of range, a bone joint above 65535;
 * INVALID_DATA (naming the vertex, triangle or bone) for a non-finite position or bone, an
 * index out of range; OUT_OF_MEMORY; and whatever the heat solver returns: NOT_CONVERGED
 * when it finds the matrix not positive definite (which the clamping above is there to
 * prevent) or, for the built-in, misses its tolerance. report and error may be NULL. */
MAREY_API marey_result marey_weights_compute(const marey_weights_mesh *mesh,
                                             const marey_bone *bones, uint32_t bone_count,
                                             const marey_weights_options *options,
                                             uint16_t *out_joints, float *out_weights,
                                             marey_weights_report *report, marey_error *error);

/* The skeleton JSON format used for rigging is loaded by marey/formats.h (marey-io). */

#ifdef __cplusplus
}
#endif

#endif /* MAREY_WEIGHTS_H */
