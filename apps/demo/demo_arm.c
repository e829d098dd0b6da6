/* An arm reaching for a moving target by inverse kinematics, within joint limits.
 *
 * A pedestal carries a shoulder with two rotations (yaw about the vertical, then pitch:
 * Euler order YZX with X locked), an elbow with one (it only bends down, "elbow up") and
 * a wrist, the end effector. Every frame the arm starts from the same bent seed and the
 * damped-least-squares solver (kinematics.h) brings the wrist to the target within the
 * limits. The target's path leaves the reachable set twice: behind the shoulder, past its
 * yaw limit, and too far away. There the solver returns the closest pose within the
 * limits (the arm stops against its yaw limit, or points at the target fully stretched),
 * and the target turns red. */
#include "demo_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

enum { PEDESTAL, SHOULDER, ELBOW, WRIST, JOINTS };

#define SHOULDER_H 0.95f
#define UPPER_L 0.62f
#define FORE_L 0.50f
#define YAW_LIMIT 75.0f /* degrees */

static marey_result build_meshes(marey_asset *a, marey_error *error)
{
    static const float steel[4] = {0.30f, 0.32f, 0.36f, 1}, orange[4] = {0.95f, 0.50f, 0.12f, 1},
                       dark[4] = {0.15f, 0.15f, 0.17f, 1};
    const float colors[3][4] = {{steel[0], steel[1], steel[2], steel[3]},
                                {orange[0], orange[1], orange[2], orange[3]},
                                {dark[0], dark[1], dark[2], dark[3]}};
    marey_result r = mareyi_demo_asset_arrays(a, JOINTS, colors, 3, 0, error);
    if (r != MAREY_OK) return r;
    mareyi_mesh m[JOINTS][2];
    memset(m, 0, sizeof m);
    mareyi_mesh_frustum(&m[PEDESTAL][0], marey_vec3_make(0, 0, 0), marey_vec3_make(0, 0.06f, 0), 0.32f, 0.28f, 40, true, true, steel);
    mareyi_mesh_frustum(&m[PEDESTAL][0], marey_vec3_make(0, 0.06f, 0), marey_vec3_make(0, SHOULDER_H - 0.06f, 0), 0.10f, 0.08f, 28, false, true, steel);
    mareyi_mesh_sphere(&m[SHOULDER][1], marey_vec3_make(0, 0, 0), 0.085f, 24, 12, dark);
    mareyi_mesh_frustum(&m[SHOULDER][0], marey_vec3_make(0.05f, 0, 0), marey_vec3_make(UPPER_L - 0.04f, 0, 0), 0.055f, 0.042f, 24, true, true, orange);
    mareyi_mesh_sphere(&m[ELBOW][1], marey_vec3_make(0, 0, 0), 0.065f, 24, 12, dark);
    mareyi_mesh_frustum(&m[ELBOW][0], marey_vec3_make(0.04f, 0, 0), marey_vec3_make(FORE_L - 0.05f, 0, 0), 0.042f, 0.032f, 24, true, true, orange);
    mareyi_mesh_sphere(&m[WRIST][1], marey_vec3_make(0, 0, 0), 0.045f, 20, 10, dark);
    for (int s = -1; s <= 1; s += 2) /* two fingers */
        mareyi_mesh_box(&m[WRIST][1], marey_vec3_make(0.02f, -0.012f, 0.025f * (float)s - 0.01f),
                        marey_vec3_make(0.10f, 0.012f, 0.025f * (float)s + 0.01f), dark);
    static const int32_t mat0[JOINTS] = {0, 1, 1, 2}, mat1[JOINTS] = {2, 2, 2, 2};
    r = MAREY_OK;
    for (int j = 0; j < JOINTS && r == MAREY_OK; j++) {
        bool has0 = m[j][0].vertex_count > 0;
        uint32_t prims = (has0 ? 1u : 0u) + (m[j][1].vertex_count ? 1u : 0u);
        a->meshes[j].primitive_count = prims;
        a->meshes[j].primitives = marey_arena_array(&a->arena, prims, sizeof(marey_primitive));
        if (!a->meshes[j].primitives) r = MAREY_ERROR_OUT_OF_MEMORY;
        uint32_t p = 0;
        if (r == MAREY_OK && has0) r = mareyi_mesh_to_primitive(&m[j][0], a, false, mat0[j], &a->meshes[j].primitives[p++]);
        if (r == MAREY_OK && m[j][1].vertex_count)
            r = mareyi_mesh_to_primitive(&m[j][1], a, false, mat1[j], &a->meshes[j].primitives[p]);
    }
    for (int j = 0; j < JOINTS; j++) {
        mareyi_mesh_free(&m[j][0]);
        mareyi_mesh_free(&m[j][1]);
    }
    return r == MAREY_OK ? MAREY_OK : mareyi_fail(error, r, "out of memory building the arm");
}

/* The target's path in the shoulder's rest frame (x: the arm's rest direction, y: up). */
static const float path_times[8] = {0.0f, 0.8f, 1.45f, 2.05f, 2.75f, 3.35f, 3.9f, 4.4f};
static const float path_points[8][3] = {
    {0.78f, -0.38f, 0.10f},  /* in reach, low in front */
    {0.55f, 0.22f, -0.42f},  /* up and to the side */
    {0.02f, 0.12f, -0.85f},  /* swinging round ... */
    {-0.40f, -0.05f, -0.70f}, /* ... behind the shoulder: past the yaw limit */
    {0.70f, 0.05f, 0.22f},   /* back in reach */
    {1.45f, 0.30f, 0.32f},   /* too far: out of reach */
    {0.90f, -0.20f, 0.15f},
    {0.78f, -0.38f, 0.10f}};

marey_result mareyi_arm_create(mareyi_arm *arm, marey_arena *arena, marey_vec3 centre,
                               marey_error *error)
{
    memset(arm, 0, sizeof *arm);
    marey_asset *a = marey_asset_create(NULL);
    if (!a) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    arm->asset = a;
    static const char *const names[JOINTS] = {"pedestal", "shoulder", "elbow", "wrist"};
    marey_transform rest[JOINTS];
    marey_result chain = mareyi_demo_chain_nodes(a, names, JOINTS, rest, error);
    if (chain != MAREY_OK) return chain;
    /* The arm rests pointing along +x turned 15° away from the viewer, across the picture. */
    rest[PEDESTAL].translation = centre;
    rest[PEDESTAL].rotation = marey_quat_from_axis_angle(marey_vec3_make(0, 1, 0), marey_radians(15));
    rest[SHOULDER].translation = marey_vec3_make(0, SHOULDER_H, 0);
    rest[ELBOW].translation = marey_vec3_make(UPPER_L, 0, 0);
    rest[WRIST].translation = marey_vec3_make(FORE_L, 0, 0);
    marey_result r = marey_asset_build_skeleton(a, rest, error);
    if (r == MAREY_OK) r = build_meshes(a, error);
    if (r != MAREY_OK) return r;
    /* Limits: relative to the rest rotation, R = R_rest · E(angles). */
    marey_skeleton *s = &a->skeleton;
    s->limits = marey_arena_array(&a->arena, JOINTS, sizeof(marey_joint_limits));
    if (!s->limits) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    const uint8_t all = 0x3f, trans = (1 << MAREY_DOF_TX) | (1 << MAREY_DOF_TY) | (1 << MAREY_DOF_TZ);
    arm->shoulder = a->nodes[SHOULDER].joint;
    arm->end = a->nodes[WRIST].joint;
    s->limits[a->nodes[PEDESTAL].joint].locked = all;
    s->limits[a->nodes[WRIST].joint].locked = all;
    marey_joint_limits *sh = &s->limits[arm->shoulder];
    sh->order = MAREY_EULER_YZX;
    sh->locked = trans | (1 << MAREY_DOF_RX);
    sh->bounded = (1 << MAREY_DOF_RY) | (1 << MAREY_DOF_RZ);
    sh->min[MAREY_DOF_RY] = marey_radians(-YAW_LIMIT), sh->max[MAREY_DOF_RY] = marey_radians(YAW_LIMIT);
    sh->min[MAREY_DOF_RZ] = marey_radians(-70), sh->max[MAREY_DOF_RZ] = marey_radians(85);
    marey_joint_limits *el = &s->limits[a->nodes[ELBOW].joint];
    el->order = MAREY_EULER_XYZ;
    el->locked = trans | (1 << MAREY_DOF_RX) | (1 << MAREY_DOF_RY);
    el->bounded = 1 << MAREY_DOF_RZ;
    el->min[MAREY_DOF_RZ] = marey_radians(-150), el->max[MAREY_DOF_RZ] = 0;
    r = marey_skeleton_validate(s, error);
    if (r != MAREY_OK) return r;
    uint32_t end = arm->end;
    r = marey_ik_problem_from_skeleton(s, arm->shoulder, &end, 1, NULL, NULL, &arm->problem, error);
    if (r != MAREY_OK) return r;
    marey_ik_options o;
    memset(&o, 0, sizeof o);
    o.solver = MAREY_IK_SOLVER_DLS;
    arm->workspace_size = marey_ik_workspace_size(&arm->problem, &o);
    arm->workspace = marey_arena_alloc(arena, arm->workspace_size);
    if (!arm->workspace) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    arm->reach = UPPER_L + FORE_L;
    /* law of cosines at the elbow's largest bend */
    float bend = -el->min[MAREY_DOF_RZ];
    arm->min_reach = sqrtf(UPPER_L * UPPER_L + FORE_L * FORE_L - 2 * UPPER_L * FORE_L * cosf(MAREY_PIF - bend));
    mareyi_keys k;
    memset(&k, 0, sizeof k);
    k.dim = 3;
    for (int i = 0; i < 8; i++) mareyi_keys_add(&k, path_times[i], path_points[i], MAREYI_KEY_AUTO, NULL, NULL);
    arm->period = path_times[7];
    r = mareyi_keys_curve(&k, MAREY_CURVE_SCALAR, arena, &arm->path, error);
    if (r != MAREY_OK) return r;
    r = marey_view_init(&arm->view, a, NULL, MAREY_VIEW_SKIN_LBS, error);
    if (r != MAREY_OK) return r;
    /* The target's whole path, as segments in world space (for the faint trail). */
    marey_mat4 frame = marey_mat4_mul(arm->view.player.model[a->nodes[PEDESTAL].joint],
                                      marey_mat4_translation(rest[SHOULDER].translation));
    const uint32_t n = sizeof arm->trail / sizeof arm->trail[0] / 6;
    marey_vec3 prev = {0, 0, 0};
    for (uint32_t i = 0; i <= n; i++) {
        float p[3];
        marey_curve_eval(&arm->path, arm->period * (float)i / (float)n, NULL, p, NULL);
        marey_vec3 w = marey_mat4_transform_point(frame, marey_vec3_make(p[0], p[1], p[2]));
        if (i) {
            memcpy(arm->trail + 6 * (i - 1), &prev, 12);
            memcpy(arm->trail + 6 * (i - 1) + 3, &w, 12);
        }
        prev = w;
    }
    arm->trail_segments = n;
    mareyi_arm_pose(arm, 0);
    return MAREY_OK;
}

void mareyi_arm_destroy(mareyi_arm *a)
{
    marey_ik_problem_reset(&a->problem);
    if (a->view.asset) marey_view_reset(&a->view);
    marey_asset_free(a->asset);
    memset(a, 0, sizeof *a);
}

void mareyi_arm_pose(mareyi_arm *arm, float t)
{
    marey_view *v = &arm->view;
    const marey_skeleton *s = &arm->asset->skeleton;
    marey_player_evaluate(&v->player, NULL, 0, MAREY_CLIP_CLAMP);
    /* The same seed every frame (shoulder raised, elbow bent), so a frame depends on t
     * alone; within the limits the reach has one solution, so the arm moves smoothly. */
    marey_transform *pose = v->player.pose;
    uint32_t elbow = (uint32_t)s->parents[arm->end];
    pose[arm->shoulder].rotation = marey_quat_mul(s->rest[arm->shoulder].rotation,
                                                  marey_euler_to_quat(marey_vec3_make(0, marey_radians(25), 0), MAREY_EULER_YZX));
    pose[elbow].rotation = marey_quat_mul(s->rest[elbow].rotation,
                                          marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), marey_radians(-60)));
    float p[3];
    marey_curve_eval(&arm->path, mareyi_wrap(t, arm->period), NULL, p, NULL);
    marey_mat4 frame = marey_mat4_mul(v->player.model[s->parents[arm->shoulder]],
                                      marey_mat4_translation(s->rest[arm->shoulder].translation));
    arm->target = marey_mat4_transform_point(frame, marey_vec3_make(p[0], p[1], p[2]));
    marey_ik_target target;
    memset(&target, 0, sizeof target);
    target.type = MAREY_IK_TARGET_POSITION;
    target.position[0] = arm->target.x, target.position[1] = arm->target.y, target.position[2] = arm->target.z;
    marey_ik_options o;
    memset(&o, 0, sizeof o);
    o.solver = MAREY_IK_SOLVER_DLS;
    o.restarts = -1; /* no random restarts: the same descent from the same seed */
    o.max_iterations = 100;
    marey_ik_report rep;
    memset(&rep, 0, sizeof rep);
    marey_ik_solve_pose(&arm->problem, s, pose, NULL, &target, &o, arm->workspace,
                        arm->workspace_size, &rep, NULL);
    arm->within_limits = rep.within_limits;
    marey_view_pose_current(v, NULL);
    arm->end_pos = marey_view_joint_position(v, arm->end);
    arm->reached = marey_vec3_distance(arm->end_pos, arm->target) < 0.01f;
}

marey_result mareyi_arm_draw(mareyi_arm *arm, marey_renderer *r, bool skeleton, marey_error *error)
{
    marey_result res = marey_view_draw(&arm->view, r, 1.0f, NULL, true, error);
    if (res == MAREY_OK && skeleton) res = marey_view_draw_skeleton(&arm->view, r, 1.0f, error);
    static const float trail[4] = {0.25f, 0.25f, 0.30f, 0.45f};
    if (res == MAREY_OK) res = marey_render_lines(r, arm->trail, arm->trail_segments, trail, 1.5f, false, error);
    /* green on the target when the hand holds it, red when out of reach */
    static const float green[4] = {0.10f, 0.70f, 0.25f, 1}, red[4] = {0.90f, 0.12f, 0.12f, 1};
    float p[3] = {arm->target.x, arm->target.y, arm->target.z};
    if (res == MAREY_OK && !arm->reached) {
        float seg[6] = {arm->end_pos.x, arm->end_pos.y, arm->end_pos.z, p[0], p[1], p[2]};
        static const float miss[4] = {0.90f, 0.12f, 0.12f, 0.6f};
        res = marey_render_lines(r, seg, 1, miss, 1.5f, false, error);
    }
    /* on top: a held target sits inside the hand */
    if (res == MAREY_OK) res = marey_render_points(r, p, 1, arm->reached ? green : red, 16.0f, true, error);
    return res;
}
