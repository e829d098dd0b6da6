/* The built-in scene's internals: mesh and key builders shared by its stations, and the
 * stations themselves. Not installed. */
#ifndef MAREYI_DEMO_INTERNAL_H
#define MAREYI_DEMO_INTERNAL_H

#include "internal.h"
#include "marey/asset.h"
#include "marey/curve.h"
#include "marey/deform.h"
#include "demo.h"
#include "marey/kinematics.h"
#include "marey/render.h"
#include "marey/view.h"

/* ---- meshes built in code ---------------------------------------------------------------- */
/* A growable triangle mesh (positions, normals, RGBA colours, indices). Built once when
 * the scene is created, then copied where it lives (an asset, or the scene's arena). */
typedef struct mareyi_mesh {
    float *pos, *nrm, *col;
    uint32_t *idx;
    uint32_t vertex_count, index_count;
    uint32_t vertex_cap, index_cap;
    bool failed; /* an allocation failed */
} mareyi_mesh;

void mareyi_mesh_free(mareyi_mesh *m);
/* Appends one vertex; returns its index. */
uint32_t mareyi_mesh_vertex(mareyi_mesh *m, marey_vec3 p, marey_vec3 n, const float color[4]);
void mareyi_mesh_triangle(mareyi_mesh *m, uint32_t a, uint32_t b, uint32_t c);
/* A box with one flat-shaded quad per face. */
void mareyi_mesh_box(mareyi_mesh *m, marey_vec3 min, marey_vec3 max, const float color[4]);
/* A box whose faces are divided into div[axis] quads per axis, each quad with its own
 * vertices and one of two colours in a checkerboard (deformations read at a glance). */
void mareyi_mesh_box_checker(mareyi_mesh *m, marey_vec3 min, marey_vec3 max, const uint32_t div[3],
                             const float a[4], const float b[4]);
/* A frustum (cylinder when r0 == r1) from p0 to p1, smooth sides, flat caps when asked. */
void mareyi_mesh_frustum(mareyi_mesh *m, marey_vec3 p0, marey_vec3 p1, float r0, float r1,
                         uint32_t segments, bool cap0, bool cap1, const float color[4]);
/* A UV sphere: (segments + 1) × (rings + 1) vertices, longitude fastest. */
void mareyi_mesh_sphere(mareyi_mesh *m, marey_vec3 c, float radius, uint32_t segments,
                        uint32_t rings, const float color[4]);

/* A primitive of an asset holding a copy of the mesh (positions, normals, colours when
 * with_colors, indices) in the asset's arena, with material `material`. */
/* `count` nodes in a chain (node j the parent of node j+1), node j carrying mesh j, no
 * skin, named `names[j]`, with identity rest transforms in `rest`. */
marey_result mareyi_demo_chain_nodes(marey_asset *a, const char *const *names, uint32_t count,
                                     marey_transform *rest, marey_error *error);
/* Allocates `mesh_count` meshes and `count` materials with these base colours (roughness
 * 0 = the default) on a procedural asset. */
marey_result mareyi_demo_asset_arrays(marey_asset *a, uint32_t mesh_count, const float (*colors)[4],
                                      uint32_t count, float roughness, marey_error *error);
marey_result mareyi_mesh_to_primitive(const mareyi_mesh *m, marey_asset *a, bool with_colors,
                                      int32_t material, marey_primitive *out);

/* ---- keys ---------------------------------------------------------------------------------- */
/* Per-key tangents for Hermite tracks: AUTO takes the Catmull-Rom tangent (passing keys),
 * FLAT a zero tangent (extremes: slow out of the key and slow in to it), EXPLICIT the
 * given in and out tangents (a broken tangent: the take-off of a jump). */
typedef enum mareyi_key_mode { MAREYI_KEY_AUTO = 0, MAREYI_KEY_FLAT, MAREYI_KEY_EXPLICIT } mareyi_key_mode;

#define MAREYI_KEYS_MAX 96
typedef struct mareyi_keys {
    uint32_t dim, count;
    float times[MAREYI_KEYS_MAX];
    float values[MAREYI_KEYS_MAX * 4];
    float in[MAREYI_KEYS_MAX * 4], out[MAREYI_KEYS_MAX * 4];
    uint8_t mode[MAREYI_KEYS_MAX];
    bool failed; /* too many keys, or a time that does not increase */
} mareyi_keys;

void mareyi_keys_add(mareyi_keys *k, float t, const float *v, mareyi_key_mode mode,
                     const float *in, const float *out);
/* A HERMITE curve over copies of the keys in `arena` (tangents resolved). */
marey_result mareyi_keys_curve(mareyi_keys *k, marey_curve_type type, marey_arena *arena,
                               marey_curve *out, marey_error *error);

/* ---- stations ------------------------------------------------------------------------------ */
typedef struct mareyi_lamp {
    marey_asset *asset;
    marey_view view;
    marey_curve squash; /* s(t): the base's scale is (1/√s, s, 1/√s) */
    float period;       /* the clip loops with this period */
    float chrono_t0, chrono_t1; /* the first jump, for the chronophotograph */
    uint32_t base, head; /* joints */
    marey_vec3 scale;   /* of the base, as last posed */
} mareyi_lamp;

typedef struct mareyi_bars {
    uint32_t vertex_count, index_count, rings, ring_vertices;
    float *rest_pos, *rest_nrm, *col_lbs, *col_dqs;
    uint32_t *idx;
    uint16_t *joints;
    float *weights;
    float *lbs_pos, *lbs_nrm, *dqs_pos, *dqs_nrm;
    marey_vec3 axis, root, joint, tip; /* shared by both bars (the DQS bar sits below) */
    float lift;                       /* height between the LBS bar and the DQS bar */
    mareyi_mesh post;
    marey_curve twist; /* θ(t) of the second bone */
    float period, angle;
} mareyi_bars;

typedef struct mareyi_arm {
    marey_asset *asset;
    marey_view view;
    marey_ik_problem problem;
    void *workspace;
    size_t workspace_size;
    marey_curve path; /* the target, shoulder-relative, vec3 */
    float period;
    uint32_t shoulder, end;
    float reach, min_reach;
    marey_vec3 target, end_pos;
    bool within_limits, reached;
    float trail[3 * 2 * 96]; /* the target's path as segments */
    uint32_t trail_segments;
} mareyi_arm;

#define MAREYI_DEFORM_SHAPES 4
typedef struct mareyi_deform_shape {
    uint32_t vertex_count, index_count;
    float *rest, *pos, *col;
    uint32_t *idx;
    marey_deform_stack_entry entry;
} mareyi_deform_shape;

typedef struct mareyi_deformers {
    mareyi_deform_shape shapes[MAREYI_DEFORM_SHAPES];
    marey_curve amount_curve[3]; /* twist, bend, vortex */
    marey_curve ffd_curve;       /* 0..1: how far the lattice is pulled */
    marey_lattice lattice;
    marey_vec3 *lattice_rest;
    float lattice_lines[3 * 2 * 96], lattice_points[3 * 48]; /* 3 × 4 × 3: 75 edges, 36 points */
    uint32_t lattice_line_count, lattice_point_count;
    float period;
} mareyi_deformers;

typedef struct mareyi_face {
    marey_asset *asset;
    marey_view view;
    float period;
    mareyi_mesh stand;
    float weights[3];
} mareyi_face;

/* Station builders: everything placed around `centre` on the ground (y = 0). */
marey_result mareyi_lamp_create(mareyi_lamp *l, marey_vec3 centre, marey_error *error);
void mareyi_lamp_destroy(mareyi_lamp *l);
/* Poses the lamp at its own time t (looping). */
void mareyi_lamp_pose(mareyi_lamp *l, float t);

marey_result mareyi_bars_create(mareyi_bars *b, marey_arena *arena, marey_vec3 centre,
                                marey_error *error);
void mareyi_bars_destroy(mareyi_bars *b);
void mareyi_bars_pose(mareyi_bars *b, float t);
marey_result mareyi_bars_draw(mareyi_bars *b, marey_renderer *r, bool skeleton, marey_error *error);
void mareyi_bars_bounds(const mareyi_bars *b, marey_vec3 *min, marey_vec3 *max);

marey_result mareyi_arm_create(mareyi_arm *a, marey_arena *arena, marey_vec3 centre,
                               marey_error *error);
void mareyi_arm_destroy(mareyi_arm *a);
void mareyi_arm_pose(mareyi_arm *a, float t);
marey_result mareyi_arm_draw(mareyi_arm *a, marey_renderer *r, bool skeleton, marey_error *error);

marey_result mareyi_deformers_create(mareyi_deformers *d, marey_arena *arena, marey_vec3 centre,
                                     marey_error *error);
void mareyi_deformers_pose(mareyi_deformers *d, float t);
marey_result mareyi_deformers_draw(mareyi_deformers *d, marey_renderer *r, marey_error *error);
void mareyi_deformers_bounds(const mareyi_deformers *d, marey_vec3 *min, marey_vec3 *max);

marey_result mareyi_face_create(mareyi_face *f, marey_vec3 centre, marey_error *error);
void mareyi_face_destroy(mareyi_face *f);
void mareyi_face_pose(mareyi_face *f, float t);
marey_result mareyi_face_draw(mareyi_face *f, marey_renderer *r, marey_error *error);

/* The scene (marey/demo.h): its stations, the shots and the framing of each. */
#define SHOT_MAX 8
#define CHRONO_POSES 11

struct marey_demo {
    marey_allocator allocator;
    marey_arena arena;
    mareyi_lamp lamp;
    mareyi_bars bars;
    mareyi_arm arm;
    mareyi_deformers deformers;
    mareyi_face face;
    marey_vec3 box_min[MAREY_DEMO_STATION_COUNT + 1], box_max[MAREY_DEMO_STATION_COUNT + 1];
    float station_start[MAREY_DEMO_STATION_COUNT + 1];
    marey_demo_shot shots[SHOT_MAX];
    uint32_t shot_count;
    float duration;
    float chrono_trails[2][3 * 2 * 160];
    float chrono_dots[2][3 * CHRONO_POSES];
};

/* Positive modulo: t wrapped into [0, period). */
static inline float mareyi_wrap(float t, float period)
{
    if (!(period > 0)) return 0;
    float r = fmodf(t, period);
    if (r < 0) r += period;
    return r;
}

#endif
