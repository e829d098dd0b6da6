/* marey ik: inverse kinematics on a URDF arm or a glTF/BVH skeleton chain, one target or
 * the random-target benchmark. */
#include "cli.h"

#include "marey/asset.h"
#include "marey/kinematics.h"
#include "marey/urdf.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char marey_cli_ik_summary[] =
    "inverse kinematics on a URDF arm or a skeleton chain: one target, or the random benchmark";


static const char *result_name(marey_result r)
{
    return r == MAREY_OK ? "converged"
           : r == MAREY_ERROR_UNREACHABLE ? "unreachable"
           : r == MAREY_ERROR_NOT_CONVERGED ? "iteration_limit"
                                           : "error";
}

/* Names are always strings here (an unnamed joint is ""). */
static void json_string(marey_cli_buf *b, const char *s) { marey_cli_buf_json_string(b, s ? s : ""); }

static const char *const dof_names[MAREY_DOF_COUNT] = {"tx", "ty", "tz", "rx", "ry", "rz"};

/* A parameter's display name: the URDF joint, or "skeleton_joint.dof". */
static void param_name(const marey_ik_problem *p, const marey_urdf *robot, const marey_asset *asset,
                       uint32_t i, char *buf, size_t size)
{
    if (robot) {
        snprintf(buf, size, "%s", robot->joints[p->source[i]].name);
    } else {
        const char *n = asset->skeleton.names ? asset->skeleton.names[p->source[i]] : NULL;
        if (n)
            snprintf(buf, size, "%s.%s", n, dof_names[p->source_dof[i]]);
        else
            snprintf(buf, size, "joint%u.%s", p->source[i], dof_names[p->source_dof[i]]);
    }
}

static int emit(const char *text_or_json, marey_cli_buf *b)
{
    (void)text_or_json;
    marey_error err = {0};
    if (b->failed) return marey_cli_report("ik", MAREY_ERROR_OUT_OF_MEMORY, NULL);
    if (marey_cli_write_file("-", b->data, b->size, &err) != MAREY_OK)
        return marey_cli_report("ik", MAREY_ERROR_IO, &err);
    return 0;
}

static const char *link_name_at(const void *robot, size_t i)
{
    return ((const marey_urdf *)robot)->links[i].name;
}

int marey_cli_ik(int argc, char **argv)
{
    const char *urdf = NULL, *file = NULL, *base = NULL, *tip = NULL, *chain = NULL, *render = NULL;
    uint32_t render_size[2] = {640, 480};
    marey_cli_numbers target = {NULL, 0}, seed_pose = {NULL, 0};
    marey_ik_options opts = {0};
    bool json = false, position_only = false, quiet = false;
    uint32_t random_n = 0, max_iterations = 0, restarts = 0;
    uint64_t seed = 1;
    int solver = 0;
    char solvers[128] = "";
    for (int s = 0; s < MAREY_IK_SOLVER_COUNT; s++)
        snprintf(solvers + strlen(solvers), sizeof solvers - strlen(solvers), "%s%s", s ? "|" : "",
                 marey_ik_solver_name((marey_ik_solver)s));
    marey_cli_option options[] = {
        {"--urdf", 0, MAREY_CLI_STRING, &urdf, 0, 0, "the robot", "ROBOT.urdf", NULL, 0, NULL, NULL, 0},
        {"--base", 0, MAREY_CLI_STRING, &base, 0, 0, "the chain's base link (default: the robot's root link)",
         "LINK", NULL, 0, NULL, NULL, 0},
        {"--tip", 0, MAREY_CLI_STRING, &tip, 0, 0, "the chain's tip link", "LINK", NULL, 0, NULL, NULL, 0},
        {"--chain", 0, MAREY_CLI_STRING, &chain, 0, 0, "FILE's chain: its root and end joints",
         "ROOT..END", NULL, 0, NULL, NULL, 0},
        {"--target", 0, MAREY_CLI_NUMBERS, &target, 0, 0,
         "a position, or a position and a unit quaternion x,y,z,w", "x,y,z[,qx,qy,qz,qw]", NULL,
         MAREY_CLI_NO_RANGE, NULL, NULL, 0},
        {"--solver", 0, MAREY_CLI_CHOICE, &solver, 0, 0,
         "auto (default: damped least squares with random restarts),\npinv, dls, sdls, ccd, fabrik",
         "S", solvers, 0, NULL, NULL, 0},
        {"--seed-pose", 0, MAREY_CLI_NUMBERS, &seed_pose, 0, 0,
         "starting joint values, one per moving joint (default: 0,\nclamped into the limits)",
         "a,b,...", NULL, MAREY_CLI_NO_RANGE, NULL, NULL, 0},
        {"--position-only", 0, MAREY_CLI_FLAG, &position_only, 0, 0,
         "drop the orientation from the target (or, with --random,\nuse 3D targets)", NULL, NULL, 0,
         NULL, NULL, 0},
        {"--random", 0, MAREY_CLI_UINT, &random_n, 1, 100000000,
         "the benchmark: N random configurations within the limits,\n"
         "their forward kinematics as targets, each solved from\n"
         "another random configuration; success = position error\n"
         "< 1e-5, orientation error < 1e-4 rad, all joints in limits",
         "N", NULL, 0, NULL, NULL, 0},
        {"--seed", 0, MAREY_CLI_U64, &seed, 0, 0, "the benchmark's random seed (default 1)", "S", NULL,
         MAREY_CLI_NO_RANGE, NULL, NULL, 0},
        {"--max-iterations", 0, MAREY_CLI_UINT, &max_iterations, 1, 1000000, "solver budget: iterations",
         "N", NULL, 0, NULL, NULL, 0},
        {"--restarts", 0, MAREY_CLI_UINT, &restarts, 0, 1000000, "solver budget: random restarts",
         "N", NULL, 0, NULL, NULL, 0},
        {"--render", 0, MAREY_CLI_STRING, &render, 0, 0,
         "also draw the solution into OUT.png: the arm in the solved\npose (a URDF's visual meshes, through "
         "--package-path),\nthe target as a red dot and cross, the tip as a white dot",
         "OUT.png", NULL, 0, NULL, NULL, 0},
        {"--size", 0, MAREY_CLI_SIZE, render_size, 16, 8192, "the --render picture's size (default 640x480)",
         "WxH", NULL, 0, NULL, NULL, 0},
        MAREY_CLI_OPT_JSON(&json),
        MAREY_CLI_OPT_PACKAGE_PATH("ik"),
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "ik",
        "--urdf ROBOT.urdf [--base LINK] --tip LINK --target x,y,z[,qx,qy,qz,qw] [options]\n"
        "--urdf ROBOT.urdf [--base LINK] --tip LINK --random N [--seed S] [options]\n"
        "FILE --chain ROOT_JOINT..END_JOINT --target x,y,z[,qx,qy,qz,qw] [options]",
        "Solves for joint values that put the tip (the chain's end joint) at the target,\n"
        "a position (3 numbers, in the base link's frame / model space) or a pose (a\n"
        "position and a unit quaternion x,y,z,w). FILE: .gltf, .glb or .bvh; the chain\n"
        "starts from the rest pose.\n",
        "Exit status: 0 solved, 3 not solved (the closest pose is printed), 1 the file\n"
        "could not be loaded or the chain is invalid, 2 bad usage.\n",
        options, &file, 1, 0};
    int prc = marey_cli_parse(&spec, argc, argv);
    int rc = 0;
    if (prc != MAREY_CLI_CONTINUE) {
        marey_cli_numbers_free(&target);
        marey_cli_numbers_free(&seed_pose);
        return prc;
    } else if (!urdf && !file) {
        rc = marey_cli_usage_error("ik", "give --urdf ROBOT.urdf or a FILE");
    } else if (urdf && file) {
        rc = marey_cli_usage_error("ik", "give --urdf or a FILE, not both");
    } else if (urdf && !tip) {
        rc = marey_cli_usage_error("ik", "--tip LINK is required with --urdf");
    } else if (file && !chain) {
        rc = marey_cli_usage_error("ik", "--chain ROOT..END is required with a FILE");
    } else if (!random_n && !target.values) {
        rc = marey_cli_usage_error("ik", "give --target or --random N");
    } else if (random_n && target.values) {
        rc = marey_cli_usage_error("ik", "--target and --random exclude each other");
    } else if (render && random_n) {
        rc = marey_cli_usage_error("ik", "--render draws one solution: give --target, not --random");
    } else if (target.values && target.count != 3 && target.count != 7) {
        rc = marey_cli_usage_error("ik", "--target takes x,y,z or x,y,z,qx,qy,qz,qw, not %zu numbers",
                                   target.count);
    }
    double tv[7] = {0, 0, 0, 0, 0, 0, 1};
    int tn = (int)target.count;
    if (target.values && !rc) memcpy(tv, target.values, (size_t)tn * sizeof *tv);
    marey_cli_numbers_free(&target);
    if (rc) {
        marey_cli_numbers_free(&seed_pose);
        return rc;
    }
    opts.solver = (marey_ik_solver)solver;
    if (opts.solver == MAREY_IK_SOLVER_FABRIK && !position_only && (random_n || tn == 7)) {
        marey_cli_numbers_free(&seed_pose);
        return marey_cli_usage_error("ik", "--solver fabrik solves position targets only (x,y,z, or "
                                     "--position-only); 6D targets take auto, pinv, dls, sdls or ccd");
    }
    if (max_iterations) opts.max_iterations = max_iterations;
    if (marey_cli_given(&spec, "--restarts")) opts.restarts = restarts == 0 ? -1 : (int32_t)restarts;
    const char *seed_s = seed_pose.values ? "" : NULL;

    marey_error err = {0};
    marey_urdf *robot = NULL;
    marey_asset *asset = NULL;
    marey_ik_problem problem;
    memset(&problem, 0, sizeof problem);
    marey_result r;
    double *rest_seed = NULL;
    if (urdf) {
        marey_load_options lo = marey_cli_load_options(urdf, quiet);
        r = marey_urdf_load_file(urdf, &lo, &robot, &err);
        if (r != MAREY_OK) {
            marey_cli_numbers_free(&seed_pose);
            return marey_cli_report("ik", r, &err);
        }
        if (!base) base = robot->links[robot->root_link].name;
        for (int k = 0; k < 2; k++) {
            const char *want = k ? tip : base;
            bool found = false;
            for (uint32_t i = 0; i < robot->link_count && !found; i++)
                found = !strcmp(robot->links[i].name, want);
            if (found) continue;
            char hint[1024];
            marey_cli_names_hint(hint, sizeof hint, "links", want, link_name_at, robot, robot->link_count);
            marey_urdf_free(robot);
            marey_cli_numbers_free(&seed_pose);
            return marey_cli_usage_error("ik", "--%s: %s has no link '%s'; %s", k ? "tip" : "base", urdf,
                                         want, hint);
        }
        r = marey_urdf_ik_problem(robot, base, tip, NULL, &problem, &err);
        if (r != MAREY_OK) {
            marey_urdf_free(robot);
            marey_cli_numbers_free(&seed_pose);
            return marey_cli_report("ik", r, &err);
        }
    } else {
        const char *dots = strstr(chain, "..");
        if (!dots || dots == chain || !dots[2]) {
            marey_cli_numbers_free(&seed_pose);
            return marey_cli_usage_error("ik", "--chain takes ROOT_JOINT..END_JOINT, not '%s'", chain);
        }
        char root_name[256];
        snprintf(root_name, sizeof root_name, "%.*s", (int)(dots - chain), chain);
        r = marey_cli_load_asset(file, quiet, &asset, &err);
        if (r != MAREY_OK) {
            marey_cli_numbers_free(&seed_pose);
            return marey_cli_report("ik", r, &err);
        }
        int32_t rj = marey_skeleton_find(&asset->skeleton, root_name);
        int32_t ej = marey_skeleton_find(&asset->skeleton, dots + 2);
        if (rj < 0 || ej < 0) {
            const char *want = rj < 0 ? root_name : dots + 2;
            char hint[1024];
            marey_cli_joint_hint(hint, sizeof hint, &asset->skeleton, want);
            marey_asset_free(asset);
            marey_cli_numbers_free(&seed_pose);
            return marey_cli_usage_error("ik", "--chain: %s has no joint '%s'; %s", file, want, hint);
        }
        uint32_t end = (uint32_t)ej;
        r = marey_ik_problem_from_skeleton(&asset->skeleton, (uint32_t)rj, &end, 1, NULL, NULL, &problem, &err);
        if (r != MAREY_OK) {
            marey_asset_free(asset);
            marey_cli_numbers_free(&seed_pose);
            return marey_cli_report("ik", r, &err);
        }
        /* Place the chain where the rest pose puts it in model space (its ancestors'
         * transforms included); the seed is the rest pose's values. */
        rest_seed = (double *)calloc(problem.joint_count, sizeof(double));
        if (!rest_seed) {
            marey_ik_problem_reset(&problem);
            marey_asset_free(asset);
            marey_cli_numbers_free(&seed_pose);
            return marey_cli_report("ik", MAREY_ERROR_OUT_OF_MEMORY, NULL);
        }
        marey_ik_problem_set_pose(&problem, &asset->skeleton, asset->skeleton.rest, NULL, rest_seed);
    }
    uint32_t n = problem.joint_count;
    marey_cli_buf b = {0};
    if (random_n > 0) {
        marey_ik_trials t;
        r = marey_ik_random_trials(&problem, (uint32_t)random_n, seed, position_only, &opts, NULL, &t, &err);
        if (r != MAREY_OK) {
            rc = marey_cli_report("ik", r, &err);
        } else if (json) {
            marey_cli_buf_printf(&b,
                                 "{\"robot\": ");
            json_string(&b, robot ? robot->name : file);
            marey_cli_buf_printf(&b,
                                 ", \"solver\": \"%s\", \"dof\": %u, \"targets\": \"%s\", \"count\": %u, "
                                 "\"seed\": %llu, \"success_rate\": %.6f, \"succeeded\": %u, "
                                 "\"converged\": %u, \"unreachable\": %u, \"iteration_limit\": %u, "
                                 "\"outside_limits\": %u, \"mean_us\": %.3f, \"median_us\": %.3f, "
                                 "\"p99_us\": %.3f, \"max_us\": %.3f, \"mean_iterations\": %.2f, "
                                 "\"mean_restarts\": %.3f}\n",
                                 marey_ik_solver_name(opts.solver), n, position_only ? "3d" : "6d",
                                 t.count, (unsigned long long)seed, t.success_rate, t.succeeded, t.converged, t.unreachable,
                                 t.not_converged, t.outside_limits, t.mean_us, t.median_us, t.p99_us,
                                 t.max_us, t.mean_iterations, t.mean_restarts);
            rc = emit("json", &b);
        } else {
            marey_cli_buf_printf(&b,
                                 "%s, %u joints, %s targets, solver %s: %u of %u solved (%.2f%%)\n"
                                 "  converged %u, unreachable %u, iteration limit %u, outside limits %u\n"
                                 "  time per solve: median %.1f us, mean %.1f us, p99 %.1f us, max %.1f us\n"
                                 "  per solve: %.1f iterations, %.2f restarts\n",
                                 robot ? robot->name : file, n, position_only ? "3D" : "6D",
                                 marey_ik_solver_name(opts.solver), t.succeeded, t.count,
                                 100.0 * t.success_rate, t.converged, t.unreachable, t.not_converged,
                                 t.outside_limits, t.median_us, t.mean_us, t.p99_us, t.max_us,
                                 t.mean_iterations, t.mean_restarts);
            rc = emit("text", &b);
        }
    } else {
        double *q = (double *)calloc(n, sizeof(double));
        size_t wsize = marey_ik_workspace_size(&problem, &opts);
        void *ws = malloc(wsize);
        marey_ik_target *targets = (marey_ik_target *)calloc(problem.effector_count, sizeof *targets);
        if (!q || !ws || !targets) {
            rc = marey_cli_report("ik", MAREY_ERROR_OUT_OF_MEMORY, NULL);
            goto done_single;
        }
        if (rest_seed) memcpy(q, rest_seed, sizeof(double) * n);
        if (seed_s) {
            if (seed_pose.count != n) {
                rc = marey_cli_usage_error("ik", "--seed-pose needs %u comma-separated values, not %zu",
                                           n, seed_pose.count);
                goto done_single;
            }
            memcpy(q, seed_pose.values, sizeof(double) * n);
        }
        marey_ik_target *t = &targets[0];
        t->type = (tn == 7 && !position_only) ? MAREY_IK_TARGET_POSE : MAREY_IK_TARGET_POSITION;
        memcpy(t->position, tv, sizeof t->position);
        t->rotation[3] = 1;
        if (tn == 7) {
            double qn = sqrt(tv[3] * tv[3] + tv[4] * tv[4] + tv[5] * tv[5] + tv[6] * tv[6]);
            if (!(qn > 1e-12)) {
                rc = marey_cli_usage_error("ik", "the target quaternion is zero");
                goto done_single;
            }
            for (int k = 0; k < 4; k++) t->rotation[k] = tv[3 + k] / qn;
        }
        marey_ik_report rep;
        r = marey_ik_solve(&problem, targets, &opts, q, ws, wsize, &rep, &err);
        if (r != MAREY_OK && r != MAREY_ERROR_UNREACHABLE && r != MAREY_ERROR_NOT_CONVERGED) {
            rc = marey_cli_report("ik", r, &err);
            goto done_single;
        }
        marey_ik_frame ef;
        marey_ik_forward(&problem, q, NULL, &ef);
        double eq[4];
        marey_ik_frame_rotation_quat(&ef, eq);
        char name[320];
        if (json) {
            marey_cli_buf_printf(&b, "{\"result\": \"%s\", \"solver\": \"%s\", \"iterations\": %u, "
                                     "\"restarts\": %u, \"position_error\": %.9g, "
                                     "\"orientation_error\": %.9g, \"within_limits\": %s,\n \"tip\": "
                                     "{\"position\": [%.9g, %.9g, %.9g], \"rotation\": [%.9g, %.9g, %.9g, %.9g]},\n \"joints\": [",
                                 result_name(r), marey_ik_solver_name(opts.solver), rep.iterations,
                                 rep.restarts, rep.position_error, rep.orientation_error,
                                 rep.within_limits ? "true" : "false", ef.t[0], ef.t[1], ef.t[2], eq[0],
                                 eq[1], eq[2], eq[3]);
            for (uint32_t i = 0; i < n; i++) {
                param_name(&problem, robot, asset, i, name, sizeof name);
                marey_cli_buf_printf(&b, "%s{\"name\": ", i ? ", " : "");
                json_string(&b, name);
                marey_cli_buf_printf(&b, ", \"value\": %.12g}", q[i]);
            }
            marey_cli_buf_printf(&b, "]");
            if (asset) {
                /* The chain's joints as local transforms, ready to drop into a pose. */
                marey_transform *pose = (marey_transform *)malloc(sizeof *pose * asset->skeleton.joint_count);
                if (pose) {
                    memcpy(pose, asset->skeleton.rest, sizeof *pose * asset->skeleton.joint_count);
                    marey_ik_problem_write_pose(&problem, &asset->skeleton, q, pose);
                    marey_cli_buf_printf(&b, ",\n \"pose\": [");
                    bool first = true;
                    for (uint32_t j = 0; j < asset->skeleton.joint_count; j++) {
                        bool used = false;
                        for (uint32_t i = 0; i < n; i++) used = used || problem.source[i] == j;
                        if (!used) continue;
                        marey_transform *lt = &pose[j];
                        marey_cli_buf_printf(&b, "%s{\"joint\": ", first ? "" : ", ");
                        json_string(&b, asset->skeleton.names ? asset->skeleton.names[j] : "");
                        marey_cli_buf_printf(&b, ", \"translation\": [%.9g, %.9g, %.9g], \"rotation\": [%.9g, %.9g, %.9g, %.9g]}",
                                             lt->translation.x, lt->translation.y, lt->translation.z,
                                             lt->rotation.x, lt->rotation.y, lt->rotation.z, lt->rotation.w);
                        first = false;
                    }
                    marey_cli_buf_printf(&b, "]");
                    free(pose);
                }
            }
            marey_cli_buf_printf(&b, "}\n");
        } else {
            marey_cli_buf_printf(&b, "%s after %u iterations (%u restarts), solver %s\n", result_name(r),
                                 rep.iterations, rep.restarts, marey_ik_solver_name(opts.solver));
            marey_cli_buf_printf(&b, "position error %.3g, orientation error %.3g rad, %s\n",
                                 rep.position_error, rep.orientation_error,
                                 rep.within_limits ? "within limits" : "OUTSIDE LIMITS");
            marey_cli_buf_printf(&b, "tip at %.9g %.9g %.9g, rotation %.9g %.9g %.9g %.9g\n", ef.t[0],
                                 ef.t[1], ef.t[2], eq[0], eq[1], eq[2], eq[3]);
            for (uint32_t i = 0; i < n; i++) {
                param_name(&problem, robot, asset, i, name, sizeof name);
                marey_cli_buf_printf(&b, "  %-24s %.12g\n", name, q[i]);
            }
        }
        rc = emit("", &b);
        if (rc == 0 && r != MAREY_OK) rc = 3;
        if (render && (rc == 0 || rc == 3)) { /* the closest pose is drawn too */
            int rrc = marey_cli_ik_render(render, render_size, urdf ? urdf : file, robot, asset, &problem, base,
                                          urdf ? tip : strstr(chain, "..") + 2, q, tv, quiet);
            if (rrc) rc = rrc;
        }
    done_single:
        free(q);
        free(ws);
        free(targets);
    }
    marey_cli_buf_free(&b);
    marey_cli_numbers_free(&seed_pose);
    free(rest_seed);
    marey_ik_problem_reset(&problem);
    marey_urdf_free(robot);
    marey_asset_free(asset);
    return rc;
}
