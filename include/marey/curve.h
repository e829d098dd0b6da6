/* marey/curve.h — keyframe curves: keys to continuous functions of time.
 *
 * A marey_curve is a view over caller-owned (or asset-owned) arrays: key times, values,
 * and, for the interpolations that need them, tangents or Bézier handles. It allocates
 * nothing and evaluates at any time; playback keeps a marey_curve_cursor so sequential
 * evaluation costs O(1) per sample (the cursor is a hint: any value is valid).
 *
 * Values have `dim` components per key (1 for a scalar, 3 for a vec3, 4 for a
 * quaternion, N for N morph weights). Tangents are derivatives with respect to time
 * (units per second), so uneven key spacing stays C1: the Hermite segment [t_k, t_k+1]
 * uses the lecture's form γ(u) = h00 P + h01 Q + h10 (Δt v) + h11 (Δt w), u = (t − t_k)/Δt.
 */
#ifndef MAREY_CURVE_H
#define MAREY_CURVE_H

#include "marey/core.h"
#include "marey/math.h"

#ifdef __cplusplus
extern "C" {
#endif

/* How the segment that starts at a key is interpolated. */
typedef enum marey_interp {
    MAREY_INTERP_STEP = 0, /* hold the key's value until the next key */
    MAREY_INTERP_LINEAR,   /* lerp; for quaternion curves slerp on the shorter arc */
    MAREY_INTERP_HERMITE,  /* cubic Hermite with the key's out and the next key's in tangent;
                              for quaternions the glTF CUBICSPLINE rule: component-wise,
                              then normalised */
    MAREY_INTERP_BEZIER,   /* cubic Bézier with 2D (time, value) handles, x(u) = t solved */
    MAREY_INTERP_SQUAD,    /* quaternion curves only: Shoemake's squad, C1 through keys */
    MAREY_INTERP_COUNT
} marey_interp;

/* What happens before the first and after the last key. */
typedef enum marey_extrap {
    MAREY_EXTRAP_CONSTANT = 0, /* hold the end key */
    MAREY_EXTRAP_LINEAR,       /* continue along the end tangent */
    MAREY_EXTRAP_CYCLE,        /* repeat the curve */
    MAREY_EXTRAP_CYCLE_OFFSET, /* repeat, each cycle offset by (last − first) */
    MAREY_EXTRAP_PINGPONG,     /* repeat forwards, backwards, forwards ... */
    MAREY_EXTRAP_COUNT
} marey_extrap;

typedef enum marey_curve_type {
    MAREY_CURVE_SCALAR = 0, /* dim independent components */
    MAREY_CURVE_QUAT        /* dim == 4, a rotation {x, y, z, w} */
} marey_curve_type;

typedef struct marey_curve {
    marey_curve_type type;
    uint32_t dim;       /* components per key (>= 1; 4 for MAREY_CURVE_QUAT) */
    uint32_t key_count; /* >= 1 */
    const float *times; /* key_count, strictly increasing, seconds */
    const float *values; /* key_count * dim */
    /* HERMITE: key_count * dim each, d(value)/dt in units per second. The segment [k, k+1]
     * uses out_tangents[k] and in_tangents[k+1]. NULL when no segment is HERMITE. */
    const float *in_tangents;
    const float *out_tangents;
    /* BEZIER: key_count * dim * 4 floats: for each key and component, the in handle
     * (time, value) then the out handle (time, value), in absolute time and value, as in
     * Blender and Maya F-curves. NULL when no segment is BEZIER. */
    const float *handles;
    /* Per-key interpolation of the segment that starts at the key, or NULL for all
     * segments using `interp`. Values are marey_interp. */
    const uint8_t *key_interp;
    marey_interp interp;
    marey_extrap pre;  /* before times[0] */
    marey_extrap post; /* after times[key_count-1] */
} marey_curve;

/* A playback hint: the segment found last time. Zero-initialise it. */
typedef struct marey_curve_cursor {
    uint32_t key;
} marey_curve_cursor;

/* Checks the arrays, counts and orderings (times strictly increasing, tangents present
 * where HERMITE is used, ...); the error says which key is wrong. */
MAREY_API marey_result marey_curve_validate(const marey_curve *curve, marey_error *error);

/* Value (dim floats) and, when `derivative` is not NULL, its time derivative (units per
 * second; for quaternion curves the derivative of the 4 components) at time t.
 * `cursor` may be NULL. Never allocates. */
MAREY_API void marey_curve_eval(const marey_curve *curve, float t, marey_curve_cursor *cursor,
                                float *value, float *derivative);

/* Index k of the segment [times[k], times[k+1]) holding t (clamped to [0, key_count-1]),
 * starting the search from the cursor: O(1) for sequential times, O(log n) otherwise. */
MAREY_API uint32_t marey_curve_find_key(const marey_curve *curve, float t,
                                        marey_curve_cursor *cursor);


/* Quaternion curves take the shorter arc within each segment, so the rotation is
 * continuous whatever the stored signs; the sign of the output follows the key that starts
 * the segment. For a sign-continuous output (blending, finite differences), flip each key
 * into the hemisphere of the one before, once, offline. Returns how many keys were negated.
 * `values` holds key_count quaternions {x, y, z, w}. */
MAREY_API uint32_t marey_curve_quat_make_continuous(float *values, uint32_t key_count);

/* ---- the Hermite basis -------------------------------------------------------------------
 * h00 = 2u³ − 3u² + 1, h01 = −2u³ + 3u², h10 = u³ − 2u² + u, h11 = u³ − u² (the lecture's
 * basis; h00 + h01 = 1 for every u). `dh` (may be NULL) receives their u-derivatives. */
MAREY_API void marey_curve_hermite_basis(float u, float h[4], float dh[4]);

/* ---- auto tangents ------------------------------------------------------------------------
 * Fills in_tangents and out_tangents (key_count * dim each, units per second) from the keys.
 * Every mode uses the non-uniform formulas, so keys may be unevenly spaced and the curve
 * stays C1 wherever in == out. With h₋ = t_k − t_{k−1}, h₊ = t_{k+1} − t_k and the secant
 * slopes d₋ = (p_k − p_{k−1}) / h₋, d₊ = (p_{k+1} − p_k) / h₊:
 *   CATMULL_ROM  m = (h₊ d₋ + h₋ d₊) / (h₋ + h₊): the derivative at t_k of the parabola
 *                through the three keys (the non-uniform Catmull-Rom / Bessel tangent).
 *   CARDINAL     (1 − tension) times the Catmull-Rom tangent (tension 0: Catmull-Rom,
 *                1: flat).
 *   TCB          Kochanek & Bartels 1984, eq. 8–9, with the ½ weights replaced by the
 *                interval weights above so that T = C = B = 0 is Catmull-Rom:
 *                out = (1−T) [(1+B)(1+C) w₋ d₋ + (1−B)(1−C) w₊ d₊],
 *                in  = (1−T) [(1+B)(1−C) w₋ d₋ + (1−B)(1+C) w₊ d₊],
 *                w₋ = h₊/(h₋+h₊), w₊ = h₋/(h₋+h₊) (both ½ for even spacing: the paper's
 *                formula divided by the interval).
 *                in ≠ out unless continuity is 0.
 *   MONOTONE     Fritsch & Carlson 1980: Catmull-Rom tangents, zero where the secants
 *                change sign or vanish, then scaled into the circle α² + β² ≤ 9 of each
 *                segment, which keeps every segment monotone: the curve never overshoots.
 *   FLAT         all tangents zero (ease in and out of every key).
 * End keys use the secant of their one interval (times (1 − tension) for CARDINAL and
 * TCB). Components are independent (quaternion curves: prefer SQUAD). A single key gets
 * zero tangents. */
typedef enum marey_tangent_mode {
    MAREY_TANGENT_CATMULL_ROM = 0,
    MAREY_TANGENT_CARDINAL,
    MAREY_TANGENT_TCB,
    MAREY_TANGENT_MONOTONE,
    MAREY_TANGENT_FLAT,
    MAREY_TANGENT_MODE_COUNT
} marey_tangent_mode;

/* Zero-initialised: Catmull-Rom. */
typedef struct marey_tangent_options {
    marey_tangent_mode mode;
    float tension;    /* CARDINAL and TCB */
    float continuity; /* TCB */
    float bias;       /* TCB */
    /* TCB per key, or NULL for the three values above: key_count * 3 floats
     * (tension, continuity, bias). */
    const float *tcb;
} marey_tangent_options;

/* `options` may be NULL (Catmull-Rom). Fails on a NULL array, dim 0, no key, or times that
 * do not strictly increase. */
MAREY_API marey_result marey_curve_auto_tangents(const float *times, const float *values,
                                                 uint32_t key_count, uint32_t dim,
                                                 const marey_tangent_options *options,
                                                 float *in_tangents, float *out_tangents,
                                                 marey_error *error);

/* ---- Bézier keys and easing -----------------------------------------------------------------
 * A BEZIER segment from key k to k+1 (one component) has the control points
 * P0 = (t_k, v_k), P1 = out handle of k, P2 = in handle of k+1, P3 = (t_k+1, v_k+1).
 * Handles whose time lies outside the segment are clamped to it, and when the two handle
 * lengths in time add up to more than the interval both are shortened in proportion (as
 * Blender does), so x(u) is monotone and x(u) = t has one solution. */

/* The u in [0, 1] with x(u) = x for the cubic Bézier x0..x3 (x0 <= x1, x2 <= x3, x1 <= x2
 * assumed, x clamped to [x0, x3]): Newton's method from the linear guess, falling back to
 * bisection whenever a step leaves the bracket or x'(u) vanishes, to |x(u) − x| within a
 * few float ulps of the interval. */
MAREY_API float marey_curve_bezier_solve(float x0, float x1, float x2, float x3, float x);

/* Handles that make every BEZIER segment equal to the Hermite segment with these
 * tangents: each handle a third of the interval away in time (the first key's in handle and
 * the last key's out handle mirror the interval next to them). */
MAREY_API void marey_curve_handles_from_tangents(const float *times, const float *values,
                                                 uint32_t key_count, uint32_t dim,
                                                 const float *in_tangents,
                                                 const float *out_tangents, float *handles);

/* Easing presets: cubic Béziers from (0, 0) to (1, 1) with the CSS control points.
 *   IN      (0.42, 0) (1, 1)       starts slowly ("slow out" of the first key)
 *   OUT     (0, 0) (0.58, 1)       ends slowly ("slow in" to the second key)
 *   IN_OUT  (0.42, 0) (0.58, 1)    both: the animator's slow in / slow out */
typedef enum marey_ease {
    MAREY_EASE_LINEAR = 0,
    MAREY_EASE_IN,
    MAREY_EASE_OUT,
    MAREY_EASE_IN_OUT,
    MAREY_EASE_COUNT
} marey_ease;

/* The two inner control points {x1, y1, x2, y2} of a preset, in the unit square. */
MAREY_API void marey_ease_control_points(marey_ease ease, float control[4]);
/* The preset as a function of u in [0, 1] (clamped), and its derivative (may be NULL). */
MAREY_API float marey_ease_eval(marey_ease ease, float u, float *derivative);
/* Handles that make every BEZIER segment follow the preset between its two keys:
 * v(t) = v_k + (v_k+1 − v_k) ease((t − t_k) / Δt). */
MAREY_API void marey_curve_handles_ease(const float *times, const float *values,
                                        uint32_t key_count, uint32_t dim, marey_ease ease,
                                        float *handles);

/* ---- names ------------------------------------------------------------------------------ */
/* "step", "linear", "hermite", "bezier", "squad"; NULL when out of range. */
MAREY_API const char *marey_interp_name(marey_interp interp);
/* "constant", "linear", "cycle", "cycle-offset", "pingpong". */
MAREY_API const char *marey_extrap_name(marey_extrap extrap);
/* "catmull-rom", "cardinal", "tcb", "monotone", "flat". */
MAREY_API const char *marey_tangent_mode_name(marey_tangent_mode mode);
/* "linear", "in", "out", "in-out". */
MAREY_API const char *marey_ease_name(marey_ease ease);

/* ---- curve files (JSON) -------------------------------------------------------------------
 * The format is described in docs/curves.md:
 *   {"curves": [{"name": "x", "interpolation": "hermite", "tangents": "catmull-rom",
 *                "pre": "constant", "post": "cycle",
 *                "keys": [{"time": 0, "value": 1}, {"time": 0.5, "value": [..]}, ...]}]}
 * A loaded set (marey/formats.h loads them) lives in one arena; free it with
 * marey_curve_set_free. */
typedef struct marey_named_curve {
    const char *name;
    marey_curve curve;
} marey_named_curve;

typedef struct marey_curve_set {
    marey_named_curve *curves;
    uint32_t count;
    marey_arena arena;
} marey_curve_set;

/* Loading a set from its JSON is in marey/formats.h (marey-io). */
MAREY_API void marey_curve_set_free(marey_curve_set *set);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_CURVE_H */
