/* The viewer's internals: segment lists for the overlay and the bitmap font. */
#ifndef MAREYV_VIEWER_INTERNAL_H
#define MAREYV_VIEWER_INTERNAL_H

#include "viewer.h"

#include "marey/kinematics.h"
#include "marey/urdf.h"

#include <stdbool.h>
#include <stdint.h>

/* Glyphs are 3 × 5 pixels of `scale` screen pixels each, 4 apart. */
#define MAREYV_GLYPH_ADVANCE 4.0f
#define MAREYV_GLYPH_HEIGHT 5.0f

/* Overlay segments (x, y, 0 per end point), grown as needed and kept between frames. */
typedef struct mareyv_lines {
    float *points;
    uint32_t count, capacity; /* segments */
    bool failed;              /* an allocation failed: some segments are missing */
} mareyv_lines;

void mareyv_lines_add(mareyv_lines *l, float x0, float y0, float x1, float y1);
void mareyv_lines_free(mareyv_lines *l);

/* Appends the runs of `s` with its top-left corner at (x, y); draw them with width `scale`. */
void mareyv_text(mareyv_lines *out, const char *s, float x, float y, float scale);
float mareyv_text_width(const char *s, float scale);

/* An IK target on a URDF arm's chain from its root link to `tip`, or on a skeleton's
 * chain ending at a picked joint (robot NULL). */
typedef struct mareyv_ik {
    bool open;
    const marey_urdf *robot;
    const marey_asset *asset; /* skeleton mode: the asset whose skeleton it solves */
    const char *tip_name;
    uint32_t tip_joint;       /* the tip link's skeleton joint in the asset */
    marey_ik_problem problem; /* in the root link's frame */
    double *q;                /* problem.joint_count: the last solution */
    double *values;           /* robot->joint_count, for marey_urdf_pose */
    void *workspace;
    size_t workspace_size;
    marey_vec3 target;
    marey_ik_report report;
} mareyv_ik;

marey_result mareyv_ik_open(mareyv_ik *ik, const marey_urdf *robot, const marey_asset *asset,
                            const char *tip, marey_error *error);
/* A chain of up to three bones ending at skeleton joint `tip`, solved on top of the
 * clip's pose each frame. */
marey_result mareyv_ik_open_skeleton(mareyv_ik *ik, const marey_asset *asset, uint32_t tip,
                                     marey_error *error);
void mareyv_ik_close(mareyv_ik *ik);
/* Poses the view with the current joint values (URDF), or solves for the target on top
 * of the view's current pose (skeleton). */
void mareyv_ik_apply(mareyv_ik *ik, marey_view *v);
/* Solves for the tip at `target` from the last solution, then poses the view. */
marey_result mareyv_ik_solve(mareyv_ik *ik, marey_view *v, marey_vec3 target);
marey_vec3 mareyv_ik_tip(const mareyv_ik *ik, const marey_view *v);

#endif
