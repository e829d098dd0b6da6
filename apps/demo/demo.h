/* demo.h — the built-in scene: what `marey demo` (and `make demo`) renders with no
 * input at all, made entirely in code.
 *
 * Five stations stand in a row on one ground plane, each showing one idea of the course:
 *
 *   lamp       a jumping desk lamp: a rigid hierarchy (base, lower arm, upper arm, head)
 *              animated by a clip of Hermite keys. Slow in / slow out (flat tangents at
 *              the extremes), anticipation (a crouch before each jump), squash and
 *              stretch of the base with a volume-preserving scale (1/√s, s, 1/√s), follow-
 *              through of the head (its keys lag and overshoot), and arcs (the flight of
 *              the root is one Hermite segment whose end tangents are a parabola's, so it
 *              is that parabola exactly).
 *   skinning   one bar skinned with LBS above the same bar skinned with DQS, two bones,
 *              the tip twisting to 180° and back: LBS pinches the middle to a point (the
 *              candy wrapper), DQS keeps its section.
 *   ik         an arm with joint limits reaching for a moving target (the dot): it
 *              follows while the target is reachable and stops at its limits when the
 *              target leaves the reachable range (too far, or behind the shoulder).
 *   deformers  four columns under twist, bend, vortex and a free-form-deformation
 *              lattice (drawn: control points and the lines between them).
 *   morph      a blend-shape face changing expression: a sphere with three morph
 *              targets (smile, surprise, frown) driven by a WEIGHTS track.
 *
 * The film is a list of shots: an establishing wide shot of the row, then one shot per
 * station with the camera framed on it (the camera eases from one framing to the next).
 * Every station is a function of time alone, so any frame can be rendered on its own and
 * in any order (golden-image tests render a few chosen frames).
 *
 *     marey_demo *d;
 *     marey_demo_create(NULL, &d, &err);
 *     for (f = 0; f < frames; f++)
 *         marey_demo_render_frame(d, renderer, f / fps, NULL, rgba, &err);
 *     marey_demo_render_chrono(d, renderer, NULL, rgba, &err);   // the lamp's jump, one still
 *     marey_demo_destroy(d);
 *
 * Everything the scene needs is allocated in marey_demo_create; a frame allocates nothing
 * but what the renderer itself does.
 */
#ifndef MAREY_DEMO_H
#define MAREY_DEMO_H

#include "marey/core.h"
#include "marey/math.h"
#include "marey/render.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct marey_demo marey_demo;

/* Zero-initialise: zero means the default. */
typedef struct marey_demo_options {
    marey_allocator allocator;
} marey_demo_options;

MAREY_API marey_result marey_demo_create(const marey_demo_options *options, marey_demo **out,
                                         marey_error *error);
MAREY_API void marey_demo_destroy(marey_demo *demo);

/* Length of the film in seconds (the sum of the shots). */
MAREY_API float marey_demo_duration(const marey_demo *demo);

typedef enum marey_demo_station {
    MAREY_DEMO_LAMP = 0,
    MAREY_DEMO_SKINNING,
    MAREY_DEMO_IK,
    MAREY_DEMO_DEFORMERS,
    MAREY_DEMO_MORPH,
    MAREY_DEMO_STATION_COUNT,
    MAREY_DEMO_WIDE = MAREY_DEMO_STATION_COUNT /* the establishing shot of every station */
} marey_demo_station;

/* "lamp", "skinning", "ik", "deformers", "morph", "wide". */
MAREY_API const char *marey_demo_station_name(marey_demo_station station);

typedef struct marey_demo_shot {
    marey_demo_station subject; /* a station, or MAREY_DEMO_WIDE */
    float start, duration;      /* seconds of film time */
} marey_demo_shot;

MAREY_API uint32_t marey_demo_shot_count(const marey_demo *demo);
/* Shot i (0 .. count-1); false when out of range. */
MAREY_API bool marey_demo_shot_get(const marey_demo *demo, uint32_t index, marey_demo_shot *out);

/* Per-frame choices. Zero-initialise: zero means the default. */
typedef struct marey_demo_frame_options {
    marey_render_style style; /* shaded (default), ink or wire */
    bool skeleton;            /* bones and joints drawn over the lamp and the arm */
} marey_demo_frame_options;

/* Poses every station at film time t and draws the frame the shot at t shows, writing
 * width × height × 4 bytes (RGBA, top row first; the renderer's size). `options` may be
 * NULL. t is clamped to [0, duration]. */
MAREY_API marey_result marey_demo_render_frame(marey_demo *demo, marey_renderer *renderer, float t,
                                               const marey_demo_frame_options *options,
                                               uint8_t *rgba, marey_error *error);

/* The chronophotograph of the lamp's first jump, after Marey's fusil photographique: a
 * dozen poses from the anticipation to the settle in one still, older ones fainter, with
 * the motion trails of the head (red) and the base (blue) and dots at the drawn poses. */
MAREY_API marey_result marey_demo_render_chrono(marey_demo *demo, marey_renderer *renderer,
                                                const marey_demo_frame_options *options,
                                                uint8_t *rgba, marey_error *error);

/* ---- what the scene is doing, for tests and captions ------------------------------------ */

/* The state of every station at one film time, filled by marey_demo_evaluate. The arrays
 * point into the scene and stay valid until the next call on it. */
typedef struct marey_demo_state {
    /* lamp */
    marey_vec3 lamp_base_scale;    /* (1/√s, s, 1/√s): product 1 */
    marey_vec3 lamp_base_position; /* world position of the base joint */
    marey_vec3 lamp_head_position; /* world position of the head joint */
    /* skinning: the two bars, the same rest mesh (rings of vertices along the bar axis) */
    const float *bar_rest;        /* bar_vertex_count × 3, world space, before skinning */
    const float *bar_lbs;         /* bar_vertex_count × 3, skinned by LBS */
    const float *bar_dqs;         /* bar_vertex_count × 3, skinned by DQS */
    uint32_t bar_vertex_count;
    uint32_t bar_ring_count;      /* rings along the axis, first to last */
    uint32_t bar_ring_vertices;   /* vertices per ring: ring r is r·n .. r·n + n − 1 */
    marey_vec3 bar_axis;          /* unit direction of the bars */
    float bar_twist;              /* twist of the second bone, radians */
    /* ik */
    marey_vec3 ik_shoulder;       /* world position of the arm's first joint */
    marey_vec3 ik_target;         /* where the target is */
    marey_vec3 ik_end;            /* where the arm's end is */
    float ik_reach;               /* the summed bone lengths */
    float ik_min_reach;           /* the closest the hand comes to the shoulder (the elbow's
                                     bend is limited) */
    marey_vec3 ik_forward;        /* unit horizontal direction the arm rests along */
    float ik_yaw_limit;           /* the shoulder turns at most this far from it, radians */
    bool ik_within_limits;        /* every joint within its limits (checked after the solve) */
    /* morph */
    float morph_weights[3];       /* smile, surprise, frown */
} marey_demo_state;

/* Poses the scene at film time t (as marey_demo_render_frame does) without drawing. */
MAREY_API marey_result marey_demo_evaluate(marey_demo *demo, float t, marey_demo_state *out,
                                           marey_error *error);
/* Film time at which the shot of `station` starts (the establishing shot for
 * MAREY_DEMO_WIDE). Stations play their animation from the start of their shot. */
MAREY_API float marey_demo_station_time(const marey_demo *demo, marey_demo_station station);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_DEMO_H */
