/* The viewer's IK target on a URDF arm: the chain from the root link to the tip follows a
 * target the user drags, solved by marey_ik_solve (position only, seeded with the last
 * solution so the arm moves continuously), and the URDF pose is what is drawn. */
#include "viewer_internal.h"

#include <stdio.h>
#include <string.h>

/* The link with the most joints above it (the last such in file order): the tool. */
static uint32_t deepest_link(const marey_urdf *robot)
{
    uint32_t best = robot->root_link, best_depth = 0;
    for (uint32_t l = 0; l < robot->link_count; l++) {
        uint32_t depth = 0;
        for (int32_t j = robot->links[l].parent_joint; j >= 0 && depth <= robot->joint_count;
             j = robot->links[robot->joints[j].parent_link].parent_joint)
            depth++;
        if (depth >= best_depth) best = l, best_depth = depth;
    }
    return best;
}

static marey_result ik_fail(marey_error *error, marey_result res, const char *msg, const char *name)
{
    if (error) {
        memset(error, 0, sizeof *error);
        error->result = res;
        snprintf(error->message, sizeof error->message, "%s%s", msg, name ? name : "");
    }
    return res;
}

marey_result mareyv_ik_open(mareyv_ik *ik, const marey_urdf *robot, const marey_asset *asset,
                            const char *tip, marey_error *error)
{
    memset(ik, 0, sizeof *ik);
    ik->robot = robot;
    const char *tip_name = tip ? tip : robot->links[deepest_link(robot)].name;
    int32_t node = marey_asset_find_node(asset, tip_name);
    if (node < 0)
        return ik_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no link named ", tip_name);
    ik->tip_joint = (uint32_t)asset->nodes[node].joint;
    ik->tip_name = tip_name;
    marey_result res = marey_urdf_ik_problem(robot, robot->links[robot->root_link].name, tip_name,
                                             NULL, &ik->problem, error);
    if (res != MAREY_OK) return res;
    uint32_t n = ik->problem.joint_count;
    ik->q = marey_alloc(NULL, (n ? n : 1) * sizeof *ik->q);
    ik->values = marey_alloc(NULL, (robot->joint_count ? robot->joint_count : 1) * sizeof *ik->values);
    ik->workspace_size = marey_ik_workspace_size(&ik->problem, NULL);
    ik->workspace = marey_alloc(NULL, ik->workspace_size ? ik->workspace_size : 1);
    if (!ik->q || !ik->values || !ik->workspace) {
        mareyv_ik_close(ik);
        return ik_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory", NULL);
    }
    memset(ik->q, 0, (n ? n : 1) * sizeof *ik->q);
    memset(ik->values, 0, (robot->joint_count ? robot->joint_count : 1) * sizeof *ik->values);
    ik->open = true;
    return MAREY_OK;
}

marey_result mareyv_ik_open_skeleton(mareyv_ik *ik, const marey_asset *asset, uint32_t tip,
                                     marey_error *error)
{
    memset(ik, 0, sizeof *ik);
    const marey_skeleton *sk = &asset->skeleton;
    /* The root: three joints up from the tip (an arm or a leg: shoulder, elbow, wrist). */
    uint32_t root = tip;
    for (int k = 0; k < 3 && sk->parents[root] >= 0; k++) root = (uint32_t)sk->parents[root];
    ik->asset = asset;
    ik->tip_joint = tip;
    ik->tip_name = sk->names && sk->names[tip] ? sk->names[tip] : "joint";
    marey_result res = marey_ik_problem_from_skeleton(sk, root, &tip, 1, NULL, NULL, &ik->problem, error);
    if (res != MAREY_OK) return res;
    ik->workspace_size = marey_ik_workspace_size(&ik->problem, NULL);
    ik->workspace = marey_alloc(NULL, ik->workspace_size ? ik->workspace_size : 1);
    if (!ik->workspace) {
        mareyv_ik_close(ik);
        return ik_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory", NULL);
    }
    ik->open = true;
    return MAREY_OK;
}

void mareyv_ik_close(mareyv_ik *ik)
{
    if (!ik->robot && ik->asset) {
        marey_free(NULL, ik->workspace, ik->workspace_size ? ik->workspace_size : 1);
        marey_ik_problem_reset(&ik->problem);
        memset(ik, 0, sizeof *ik);
        return;
    }
    if (!ik->robot) return;
    uint32_t n = ik->problem.joint_count, jc = ik->robot->joint_count;
    marey_free(NULL, ik->q, (n ? n : 1) * sizeof *ik->q);
    marey_free(NULL, ik->values, (jc ? jc : 1) * sizeof *ik->values);
    marey_free(NULL, ik->workspace, ik->workspace_size ? ik->workspace_size : 1);
    marey_ik_problem_reset(&ik->problem);
    memset(ik, 0, sizeof *ik);
}

static marey_ik_target position_target(marey_vec3 p)
{
    marey_ik_target t;
    memset(&t, 0, sizeof t);
    t.type = MAREY_IK_TARGET_POSITION;
    t.position[0] = p.x, t.position[1] = p.y, t.position[2] = p.z;
    return t;
}

void mareyv_ik_apply(mareyv_ik *ik, marey_view *v)
{
    if (!ik->robot) {
        /* On top of the clip's pose: the chain reaches for the target in model space (the
         * player's model matrices are world matrices: every node is a joint). */
        marey_ik_target t = position_target(ik->target);
        marey_ik_options o;
        memset(&o, 0, sizeof o);
        o.restarts = 8;
        marey_ik_solve_pose(&ik->problem, &ik->asset->skeleton, v->player.pose, NULL, &t, &o, ik->workspace,
                            ik->workspace_size, &ik->report, NULL);
        marey_view_pose_current(v, NULL);
        return;
    }
    for (uint32_t i = 0; i < ik->problem.joint_count; i++) ik->values[ik->problem.source[i]] = ik->q[i];
    marey_urdf_pose(ik->robot, v->asset, ik->values, v->player.pose);
    marey_view_pose_current(v, NULL);
}

marey_vec3 mareyv_ik_tip(const mareyv_ik *ik, const marey_view *v)
{
    return marey_view_joint_position(v, ik->tip_joint);
}

marey_result mareyv_ik_solve(mareyv_ik *ik, marey_view *v, marey_vec3 target)
{
    ik->target = target;
    if (!ik->robot) { /* solved where the frame is drawn, over the clip's pose */
        mareyv_ik_apply(ik, v);
        return ik->report.result;
    }
    /* The problem's space is the root link's frame: the asset places it at the origin,
     * and the view turns it upright (URDF is Z-up), so the target goes back through it. */
    marey_mat4 to_root;
    marey_vec3 local = target;
    if (marey_mat4_inverse(v->player.model[v->asset->nodes[ik->robot->root_link].joint], &to_root))
        local = marey_mat4_transform_point(to_root, target);
    marey_ik_target t;
    memset(&t, 0, sizeof t);
    t.type = MAREY_IK_TARGET_POSITION;
    t.position[0] = local.x, t.position[1] = local.y, t.position[2] = local.z;
    marey_ik_options o;
    memset(&o, 0, sizeof o);
    o.restarts = 8; /* interactive: a few restarts, then the closest pose */
    marey_result res = marey_ik_solve(&ik->problem, &t, &o, ik->q, ik->workspace, ik->workspace_size,
                                      &ik->report, NULL);
    mareyv_ik_apply(ik, v);
    return res;
}
