/* Inverse kinematics in three uses: a robot arm from URDF reaching a 6D pose, a
 * character's arm and legs reaching targets on a pose (several effectors, joint limits),
 * and the analytic two-bone solver planting a foot with the knee towards a pole.
 * Runs headless; the robot part needs ../shared/robots (MAREY_SHARED) and is skipped
 * without it. */
#include "marey/kinematics.h"
#include "marey/urdf.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int robot_arm(void)
{
    const char *shared = getenv("MAREY_SHARED");
    if (!shared) return 0;
    char path[1024];
    snprintf(path, sizeof path, "%s/robots/panda_arm.urdf", shared);
    marey_urdf *robot = NULL;
    marey_error err = {0};
    char msg[1024];
    if (marey_urdf_load_file(path, NULL, &robot, &err) != MAREY_OK) {
        printf("skipping the robot: %s\n", marey_error_format(&err, msg, sizeof msg));
        return 0;
    }
    marey_ik_problem arm;
    if (marey_urdf_ik_problem(robot, "panda_link0", "panda_link8", NULL, &arm, &err) != MAREY_OK) {
        fprintf(stderr, "%s\n", marey_error_format(&err, msg, sizeof msg));
        marey_urdf_free(robot);
        return 1;
    }
    /* The flange 40 cm ahead, 50 cm up, pointing straight down (x axis turned 180°). */
    marey_ik_target target = {0};
    target.type = MAREY_IK_TARGET_POSE;
    target.position[0] = 0.4, target.position[1] = 0.0, target.position[2] = 0.5;
    target.rotation[0] = 1.0; /* {x, y, z, w} = 180° about x */
    size_t size = marey_ik_workspace_size(&arm, NULL);
    void *workspace = malloc(size);
    double q[7] = {0, 0, 0, -1.5, 0, 1.5, 0}; /* the seed: a comfortable pose */
    marey_ik_report report;
    marey_result r = marey_ik_solve(&arm, &target, NULL, q, workspace, size, &report, &err);
    printf("panda: %s in %u iterations, position error %.2g m, orientation error %.2g rad\n",
           marey_result_string(r), report.iterations, report.position_error,
           report.orientation_error);
    for (uint32_t i = 0; i < arm.joint_count; i++)
        printf("  %s = %.4f\n", robot->joints[arm.source[i]].name, q[i]);
    free(workspace);
    marey_ik_problem_reset(&arm);
    marey_urdf_free(robot);
    return r == MAREY_OK ? 0 : 1;
}

/* A stick figure: hips → spine → {arm, two legs}. */
enum { HIPS, SPINE, ARM, ELBOW, HAND, LHIP, LKNEE, LFOOT, RHIP, RKNEE, RFOOT, COUNT };

static int character(void)
{
    static const int32_t parents[COUNT] = {-1, 0, 1, 2, 3, 0, 5, 6, 0, 8, 9};
    static const float offs[COUNT][3] = {{0, 1, 0}, {0, 0.4f, 0}, {0.2f, 0.1f, 0}, {0.3f, 0, 0},
                                         {0.25f, 0, 0}, {0.1f, 0, 0}, {0, -0.45f, 0.02f},
                                         {0, -0.45f, 0}, {-0.1f, 0, 0}, {0, -0.45f, 0.02f},
                                         {0, -0.45f, 0}};
    marey_transform rest[COUNT], pose[COUNT];
    marey_joint_limits limits[COUNT];
    memset(limits, 0, sizeof limits);
    for (int i = 0; i < COUNT; i++) {
        rest[i] = marey_transform_identity();
        rest[i].translation = marey_vec3_make(offs[i][0], offs[i][1], offs[i][2]);
    }
    /* Knees and elbow are hinges with a range. */
    const int hinges[3] = {ELBOW, LKNEE, RKNEE};
    for (int k = 0; k < 3; k++) {
        marey_joint_limits *l = &limits[hinges[k]];
        int axis = hinges[k] == ELBOW ? MAREY_DOF_RY : MAREY_DOF_RX;
        l->locked = (uint8_t)(((1u << MAREY_DOF_RX) | (1u << MAREY_DOF_RY) | (1u << MAREY_DOF_RZ)) & ~(1u << axis));
        l->bounded = (uint8_t)(1u << axis);
        l->min[axis] = hinges[k] == ELBOW ? -2.5f : 0.0f;
        l->max[axis] = hinges[k] == ELBOW ? 0.0f : 2.5f;
    }
    marey_skeleton skel = {COUNT, (int32_t *)parents, NULL, rest, limits};
    const uint32_t ends[3] = {HAND, LFOOT, RFOOT};
    marey_ik_problem body;
    marey_error err = {0};
    if (marey_ik_problem_from_skeleton(&skel, HIPS, ends, 3, NULL, NULL, &body, &err) != MAREY_OK) {
        fprintf(stderr, "%s\n", err.message);
        return 1;
    }
    /* Reach forward with the hand while the feet stay planted (weighted higher). */
    marey_ik_target t[3] = {{0}};
    const double where[3][3] = {{0.45, 1.55, 0.35}, {0.1, 0.1, 0.02}, {-0.1, 0.1, 0.02}};
    for (int e = 0; e < 3; e++) {
        t[e].type = MAREY_IK_TARGET_POSITION;
        memcpy(t[e].position, where[e], sizeof where[e]);
        t[e].weight = e == 0 ? 1.0 : 4.0;
    }
    memcpy(pose, rest, sizeof pose);
    size_t size = marey_ik_workspace_size(&body, NULL);
    void *workspace = malloc(size);
    marey_ik_report report;
    marey_result r = marey_ik_solve_pose(&body, &skel, pose, NULL, t, NULL, workspace, size, &report, &err);
    printf("character: %s, worst effector error %.2g, %u parameters\n", marey_result_string(r),
           report.position_error, body.joint_count);
    free(workspace);
    marey_ik_problem_reset(&body);

    /* Then lift the left foot onto a 25 cm step, the knee pointing forwards. */
    marey_vec3 step = marey_vec3_make(0.1f, 0.25f, 0.25f);
    marey_vec3 pole = marey_vec3_make(0.1f, 0.5f, 1.0f);
    marey_result r2 = marey_ik_two_bone_pose(&skel, pose, NULL, LHIP, LKNEE, LFOOT, step, &pole, 0.02f);
    printf("two-bone foot plant: %s\n", marey_result_string(r2));
    return r == MAREY_OK && r2 == MAREY_OK ? 0 : 1;
}

int main(void)
{
    int rc = robot_arm();
    rc |= character();
    return rc;
}
