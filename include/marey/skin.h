/* marey/skin.h — linear blend skinning, dual-quaternion skinning, weight tools, and the
 * asset-level helper that poses one primitive of a loaded asset in world space.
 *
 * The lecture's vertex shader, on the CPU:
 *
 *   LBS (linear blend skinning):  p' = Σ_k w_k M_{j_k} p,   M_j = T_j · B_j⁻¹
 *     (T_j the joint's model matrix, B_j⁻¹ its inverse bind matrix: marey_fk_skin_matrices).
 *     With the blended matrix A = Σ_k w_k M_{j_k} (upper 3x3 L):
 *       positions  p' = A p
 *       normals    n' = normalize(cof(L) n),  cof(L) = det(L) · L⁻ᵀ (the cofactor matrix);
 *                  the inverse transpose up to the positive factor det(L), which the
 *                  normalisation removes anyway, so no division and no singular case:
 *                  cof(L)'s columns are the cross products of L's columns
 *                  (L₁×L₂, L₂×L₀, L₀×L₁). When det(L) < 0 (a mirroring joint) cof(L) flips
 *                  the normal, so the result is multiplied by sign(det L), which costs
 *                  one dot product (det L = L₀ · (L₁×L₂)).
 *       tangents   t' = normalize(L t)   (tangents are directions in the surface: they
 *                  move with the surface, by L itself; w, the handedness, is copied).
 *
 *   Rigid palettes (opt-in, marey_skin_job.normals): when every M_j's 3x3 is a rotation
 *     times a uniform positive scale, cof(M_j) = s_j² R_j has M_j's own direction, so a
 *     vertex whose influences share one rotation gets cof(L) n ∥ L n; the fast path
 *     then transforms normals by L like tangents (no cofactor products, no sign fix) and
 *     normalises them only if asked. Where influences with different rotations blend, L
 *     is not a scaled rotation and L n leaves the cofactor normal: by asin(1/3) = 19.5°
 *     at most for two joints 90° apart weighted ½ each (the classical LBS normal, what
 *     ozz-animation's default path and most vertex shaders compute). Hence opt-in.
 *
 *   DQS (Kavan, Collins, Žára, O'Sullivan 2008, "Geometric skinning with approximate
 *     dual quaternion blending"): each M_j's rigid part becomes a unit dual quaternion
 *     q_j; per vertex b = Σ_k s_k w_k q_{j_k}, with s_k = ±1 putting each q_{j_k} in the
 *     hemisphere of the vertex's dominant (largest-weight) influence (the antipodality
 *     fix: q and −q are the same motion, but their sum cancels); then c = b / ‖b₀‖ (the
 *     real part's norm, paper's Algorithm 1) and
 *       p' = p + 2 r₀ × (r₀ × p + w₀ p) + 2 (w₀ r_ε − w_ε r₀ + r₀ × r_ε)
 *       n' = n + 2 r₀ × (r₀ × n + w₀ n)
 *     with c₀ = (r₀, w₀), c_ε = (r_ε, w_ε) (vector, scalar).
 *   Scale and shear (two-phase skinning, Kavan et al. 2008 §4.2): each M_j's 3x3 is
 *     split by the polar decomposition L_j = R_j U_j (R_j a rotation, U_j = R_jᵀ L_j
 *     symmetric: the stretch, applied first, in bind space). Then
 *       phase 1  p₁ = Σ_k w_k U_{j_k} p,  n₁ = cof(Σ_k w_k U_{j_k}) n   (LBS of the stretches)
 *       phase 2  DQS of the rigid parts (R_j, t_j) applied to p₁, n₁.
 *     When every U_j is the identity (within 1e-5: rigid skeletons), phase 1 is skipped.
 *     A mirroring joint (det L_j < 0) keeps the reflection in U_j (R_j is always a proper
 *     rotation, marey_mat3_orthonormalize), which phase 1 handles like any other shear.
 *
 * Layout. Influences are stored per vertex, `count` consecutive (joint, weight) pairs:
 * joints[v*count + k] are uint16 indices into the matrix (or dual quaternion) palette,
 * weights[v*count + k] are float32, or unorm16 / unorm8 (value / 65535, / 255, as glTF
 * normalised weights). Weights are used as given: normalise them first
 * (marey_skin_weights_normalize) if they may not sum to one. Vertex streams are strided:
 * element i of a stream is at (const char *)data + i·stride, with stride 0 meaning packed
 * (12 bytes for xyz, 16 for tangents), so separate arrays and interleaved buffers both
 * work; input and output may be the same memory (in-place skinning).
 *
 * Speed. marey_skin_lbs and marey_skin_dqs run the AVX-512 kernel (16 vertices per step),
 * the AVX2+FMA kernel (8) or the scalar reference by the process-wide SIMD level
 * (marey_get_simd_level in marey/core.h; marey_set_simd_level or MAREY_SIMD_LEVEL lower
 * it); all have fast paths for 1, 2, 4 and 8 influences. A mesh ordered by joint tuple
 * (marey_skin_order_by_joints, below) skins about twice as fast on the SIMD kernels, each
 * vertex to the same result up to the rounding of its influences' new order. The SIMD
 * kernels agree with the
 * reference within a few float ulps per influence (tests/deform/test_skin.c states the
 * bound). Each call takes a vertex range [begin, end) so callers can split a mesh over
 * threads; marey_skin_pool does that with pthreads. Nothing here allocates per call.
 */
#ifndef MAREY_SKIN_H
#define MAREY_SKIN_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/math.h"
#include "marey/skeleton.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The most influences per vertex the kernels take (glTF files rarely go past 8). */
#define MAREY_SKIN_MAX_INFLUENCES 32

typedef enum marey_weight_format {
    MAREY_WEIGHTS_FLOAT32 = 0,
    MAREY_WEIGHTS_UNORM16, /* uint16, weight = value / 65535 */
    MAREY_WEIGHTS_UNORM8   /* uint8, weight = value / 255 */
} marey_weight_format;

/* How LBS transforms normals (marey_skin_job.normals; DQS ignores it: its normals are
 * rotated, never sheared, unless a stretch palette is given). */
typedef enum marey_skin_normals {
    MAREY_SKIN_NORMALS_COFACTOR = 0,       /* sign(det L) cof(L) n, normalised: exact for any palette */
    MAREY_SKIN_NORMALS_RIGID,              /* L n, normalised, when the palette is rigid; else COFACTOR */
    MAREY_SKIN_NORMALS_RIGID_UNNORMALIZED  /* L n as it is (for a shader that normalises), when
                                            * the palette is rigid; else COFACTOR (normalised) */
} marey_skin_normals;

/* The rigid-palette test's tolerance τ = 2⁻¹⁸ (32 float ulps of 1). With s² the mean
 * squared column length of L_j, a joint passes when every |c_a · c_b − s² δ_ab| ≤ τ s²
 * and det L_j > 0. Then LᵀL = s²(I + G), |G_ab| ≤ τ, and L⁻ᵀ n = L (I + G)⁻¹ n / s² is
 * within ‖G‖₂ ≤ 3τ = 96 ulps (radians) of L n's direction: the SIMD-vs-reference bound
 * of one-influence normals (tests/deform/test_skin.c), while rotations composed along
 * a float32 joint chain (a few ulps per product) pass. */
#define MAREY_SKIN_RIGID_TOLERANCE (1.0f / 262144.0f)

typedef enum marey_skinning_method {
    MAREY_SKINNING_LBS = 0,
    MAREY_SKINNING_DQS
} marey_skinning_method;

/* "lbs", "dqs"; NULL for an invalid value. */
MAREY_API const char *marey_skinning_method_name(marey_skinning_method method);
MAREY_API bool marey_skinning_method_parse(const char *name, marey_skinning_method *out);

/* One skinning job: the palette, the influences and the vertex streams. The job owns no
 * memory. Zero-initialise, then fill. Streams left NULL are not computed (out_normals NULL:
 * no normals, even if in_normals is set). */
typedef struct marey_skin_job {
    uint32_t vertex_count;
    /* influences */
    uint32_t influence_count;        /* per vertex, 1..MAREY_SKIN_MAX_INFLUENCES */
    const uint16_t *joints;          /* vertex_count × influence_count palette indices */
    const void *weights;             /* vertex_count × influence_count in weight_format */
    marey_weight_format weight_format;
    /* palette */
    uint32_t joint_count;            /* entries in the palettes below */
    const marey_mat4 *matrices;      /* LBS: M_j (last row ignored) */
    const marey_dualquat *dualquats; /* DQS: unit dual quaternions of the rigid parts */
    const marey_mat3 *stretch;       /* DQS phase 1: U_j, or NULL when all are rigid */
    /* vertex streams (byte strides, 0 = packed) */
    const float *in_positions; size_t in_position_stride;
    const float *in_normals;   size_t in_normal_stride;
    const float *in_tangents;  size_t in_tangent_stride;  /* xyzw, w copied */
    float *out_positions;      size_t out_position_stride;
    float *out_normals;        size_t out_normal_stride;
    float *out_tangents;       size_t out_tangent_stride;
    /* LBS normals: COFACTOR (0, the default) or the rigid-palette fast path */
    marey_skin_normals normals;
} marey_skin_job;

/* Checks counts, NULLs (positions in and out are required), strides (at least the
 * element size), and, with `check_indices`, that every joint index is below joint_count
 * (a pass over the influences: do it once per mesh, not per frame). The kernels trust a
 * validated job. */
MAREY_API marey_result marey_skin_validate(const marey_skin_job *job, marey_skinning_method method,
                                           bool check_indices, marey_error *error);

/* Whether every matrix's 3x3 is a rotation times a uniform positive scale within
 * MAREY_SKIN_RIGID_TOLERANCE (a mirror, a non-uniform scale or a shear is not; neither
 * is a NULL or empty palette). About 30 flops per joint. */
MAREY_API bool marey_skin_palette_rigid(const marey_mat4 *matrices, uint32_t count);
/* The normal path marey_skin_lbs takes for this job: job->normals when it asks for a
 * fast path and marey_skin_palette_rigid holds for its palette (checked once per call),
 * else MAREY_SKIN_NORMALS_COFACTOR. NULL gives COFACTOR. */
MAREY_API marey_skin_normals marey_skin_lbs_normal_path(const marey_skin_job *job);

/* Skins vertices [begin, end) (end clamped to vertex_count) by LBS with job->matrices. */
MAREY_API void marey_skin_lbs(const marey_skin_job *job, uint32_t begin, uint32_t end);
/* Skins vertices [begin, end) by DQS with job->dualquats (and job->stretch). */
MAREY_API void marey_skin_dqs(const marey_skin_job *job, uint32_t begin, uint32_t end);
/* Either, by method. */
MAREY_API void marey_skin_run(const marey_skin_job *job, marey_skinning_method method,
                              uint32_t begin, uint32_t end);

/* The scalar reference kernels (the SIMD ones are tested against these). */
MAREY_API void marey_skin_lbs_reference(const marey_skin_job *job, uint32_t begin, uint32_t end);
MAREY_API void marey_skin_dqs_reference(const marey_skin_job *job, uint32_t begin, uint32_t end);

/* DQS palette from skinning matrices: dualquats[j] from the rigid part (R_j, t_j) of
 * M_j = [R_j U_j | t_j] (polar decomposition, see above), stretch[j] = U_j when `stretch`
 * is not NULL. Consecutive joints' quaternions are put in one hemisphere (cosmetic: the
 * per-vertex antipodality fix is what makes blending correct). Returns true when some
 * U_j differs from the identity by more than 1e-5 (then pass stretch to the job), false
 * for a rigid palette (then job->stretch may be NULL). */
MAREY_API bool marey_skin_dualquats_from_matrices(const marey_mat4 *matrices, uint32_t count,
                                                  marey_dualquat *dualquats, marey_mat3 *stretch);

/* ---- vertex order ------------------------------------------------------------------------
 * The SIMD kernels skin a block of 16 vertices (AVX-512) or 8 (AVX2) at a time. When the
 * block's vertices have the same joints, slot by slot, its blend needs no palette load per
 * vertex and influence and no transpose: the block's weights times palette entries
 * broadcast (the same products in the same order, so the same bits as the general path).
 * That holds for 1, 2, 4 and 8 influences. A mesh whose vertices are ordered by joint
 * tuple takes that path for most blocks: make the order once per mesh, when it is loaded
 * or built, and skin in that order (docs/skinning.md gives the speed-up and what real
 * meshes reach).
 *
 *   1. marey_skin_influences_sort_by_joint: each vertex's influences by increasing joint,
 *      so that vertices with the same joint set have the same tuple;
 *   2. marey_skin_order_by_joints: the vertex order, grouped by tuple;
 *   3. marey_skin_order_apply to every vertex stream (positions, normals, UVs, joints,
 *      weights...), and the index buffer remapped through marey_skin_order_invert
 *      (new index = inverse[old index]). The mesh draws the same; only its vertex order
 *      changed. */

/* Sorts each vertex's (joint, weight) pairs by increasing joint (stable). Float weights,
 * in place. The skinned result is the same up to float rounding (the sums' order), except
 * that DQS's dominant influence among exactly equal weights is then the lowest joint. */
MAREY_API marey_result marey_skin_influences_sort_by_joint(uint16_t *joints, float *weights,
                                                           uint32_t vertex_count,
                                                           uint32_t influence_count);
/* order[i] = the index, in the given mesh, of the vertex that goes to position i: vertices
 * sorted by their joint tuple (lexicographically, slot by slot), stably, so that vertices
 * with the same tuple keep their relative order. Scratch: vertex_count × 4 bytes from the
 * allocator (NULL: malloc), freed before returning. */
MAREY_API marey_result marey_skin_order_by_joints(const uint16_t *joints, uint32_t vertex_count,
                                                  uint32_t influence_count,
                                                  const marey_allocator *allocator,
                                                  uint32_t *order, marey_error *error);
/* inverse[order[i]] = i. INVALID_ARGUMENT if order is not a permutation of 0..n−1 (then
 * inverse holds nothing useful). */
MAREY_API marey_result marey_skin_order_invert(const uint32_t *order, uint32_t vertex_count,
                                               uint32_t *inverse);
/* dst element i = src element order[i], element_size bytes each, strides in bytes (0 =
 * element_size). src and dst must not overlap. */
MAREY_API marey_result marey_skin_order_apply(const uint32_t *order, uint32_t vertex_count,
                                              const void *src, size_t src_stride,
                                              size_t element_size, void *dst, size_t dst_stride);
/* How many of the whole blocks of `block` vertices (from vertex 0) have the same joints
 * slot by slot: the blocks the kernels blend by broadcast. */
MAREY_API uint32_t marey_skin_shared_joint_blocks(const uint16_t *joints, uint32_t vertex_count,
                                                  uint32_t influence_count, uint32_t block);
/* The block width of the LBS kernel at the process's SIMD level: 16, 8, or 1 (scalar). */
MAREY_API uint32_t marey_skin_block_vertices(void);

/* ---- threads ---------------------------------------------------------------------------
 * A pool of worker threads that split [begin, end) into equal contiguous chunks. Created
 * once (the only allocation); marey_skin_pool_run wakes the workers, does one chunk on the
 * calling thread and waits for the others. thread_count includes the calling thread; 1
 * means no workers. Not re-entrant: one run at a time per pool.
 *
 * Waking a worker costs more than it saves on small meshes, so a run uses
 * t = min(thread_count, max(1, work / min_work)) threads, work = (end − begin) ×
 * influence_count: each thread gets at least min_work vertex-influences, and a run below
 * 2 × min_work stays on the calling thread (no wake-up, no lock). The default is the
 * crossover measured on the development machine (docs/skinning.md). */
#define MAREY_SKIN_POOL_MIN_WORK 65536u
typedef struct marey_skin_pool marey_skin_pool;
MAREY_API marey_result marey_skin_pool_create(uint32_t thread_count, const marey_allocator *allocator,
                                              marey_skin_pool **out, marey_error *error);
MAREY_API void marey_skin_pool_destroy(marey_skin_pool *pool);
MAREY_API uint32_t marey_skin_pool_thread_count(const marey_skin_pool *pool);
/* Sets min_work (0: MAREY_SKIN_POOL_MIN_WORK; 1: every thread on every run). Not during a run. */
MAREY_API void marey_skin_pool_set_min_work(marey_skin_pool *pool, uint32_t min_work);
/* The threads a run of that many vertices and influences uses; 0 for a NULL pool. */
MAREY_API uint32_t marey_skin_pool_threads_for(const marey_skin_pool *pool, uint32_t vertices,
                                               uint32_t influences);
MAREY_API void marey_skin_pool_run(marey_skin_pool *pool, const marey_skin_job *job,
                                   marey_skinning_method method, uint32_t begin, uint32_t end);

/* ---- weight tools ------------------------------------------------------------------------
 * Each works in place on float weights (vertex_count × influence_count, with their joints)
 * and fills a report (NULL allowed). "Change" is the absolute change of one weight. Each
 * fails, changing nothing, with INVALID_ARGUMENT for NULL arrays or influence_count 0 and
 * LIMIT for influence_count above MAREY_SKIN_MAX_INFLUENCES (32). */
typedef struct marey_weight_report {
    uint32_t vertices_changed;  /* vertices with at least one weight changed */
    uint32_t weights_changed;   /* individual weights changed */
    uint32_t zero_sum_vertices; /* normalize: vertices whose weights summed to 0 */
    uint32_t weights_removed;   /* prune / keep-largest: weights set to 0 */
    float max_change;           /* the largest |Δw| */
    float max_sum_error;        /* quantize: the largest |Σ q/scale − Σ w| after the step */
} marey_weight_report;

/* w /= Σ w per vertex. A vertex whose weights sum to 0 (or to a non-finite value) gets
 * weight 1 on its first influence and 0 elsewhere (three.js and the glTF validator's
 * rule), counted in zero_sum_vertices. Negative weights are clamped to 0 first. */
MAREY_API marey_result marey_skin_weights_normalize(float *weights, uint32_t vertex_count,
                                                    uint32_t influence_count,
                                                    marey_weight_report *report);
/* Weights below `threshold` become 0 (joint kept, so the layout stays fixed), then each
 * vertex is renormalised; a vertex whose weights would all go is left with its largest. */
MAREY_API marey_result marey_skin_weights_prune(float *weights, uint32_t vertex_count,
                                                uint32_t influence_count, float threshold,
                                                marey_weight_report *report);
/* Keeps the k largest weights of each vertex (the lecture's 4–5), sorted by decreasing
 * weight into the first k slots with their joints, the rest 0 (joint 0), renormalised.
 * Sorting also makes slot 0 the dominant influence. */
MAREY_API marey_result marey_skin_weights_keep_largest(uint16_t *joints, float *weights,
                                                       uint32_t vertex_count,
                                                       uint32_t influence_count, uint32_t k,
                                                       marey_weight_report *report);
/* Quantises normalised weights to unorm8 (bits 8, into uint8_t) or unorm16 (bits 16,
 * into uint16_t) so that each vertex's quantised weights sum exactly to 255 (65535):
 * floor every w·scale, then give the remaining units to the weights with the largest
 * remainders (largest-remainder / Hamilton apportionment: no weight moves by a whole
 * unit or more, i.e. |Δw| < 1/scale). `out` holds vertex_count × influence_count values.
 * max_sum_error is then 0 for every vertex whose input summed to 1. Fails with
 * INVALID_ARGUMENT for other bit counts. */
MAREY_API marey_result marey_skin_weights_quantize(const float *weights, uint32_t vertex_count,
                                                   uint32_t influence_count, uint32_t bits,
                                                   void *out, marey_weight_report *report);

#ifdef __cplusplus
}
#endif

/* Posing an asset's primitive (morph, skin, node transform) is declared in marey/pose.h,
 * included here for code written before the split; GPU skinning is in marey/skin_gpu.h
 * (marey-render), which a core header does not include. */
#include "marey/pose.h"

#endif /* MAREY_SKIN_H */
