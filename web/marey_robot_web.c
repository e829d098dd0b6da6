/* web/marey_robot_web.c — URDF robots in the WebAssembly module: a robot loaded from bytes
 * (its links and joints), its asset (the skeleton and the visuals the module's file
 * system holds), and IK chains between its links solved as `marey ik --urdf` solves them
 * (marey_urdf_ik_problem, marey_ik_solve from zero joint values clamped into the limits). */
#include "marey_web.h"

#include "marey/urdf.h"

#include <emscripten/emscripten.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define WEB EMSCRIPTEN_KEEPALIVE

/* A robot, or (robot NULL) the message of why it could not be loaded. */
typedef struct marey_web_robot {
    marey_urdf *robot;
    char message[MAREY_WEB_MESSAGE_MAX];
} marey_web_robot;

/* Loads `size` bytes of URDF named `name`; base_dir as for marey_web_load. NULL only when
 * out of memory; otherwise check marey_web_robot_message. */
WEB marey_web_robot *marey_web_robot_load(const uint8_t *data, size_t size, const char *name,
                                          const char *base_dir)
{
    marey_web_robot *h = calloc(1, sizeof *h);
    if (!h) return NULL;
    if (!name || !*name) name = "<memory>";
    marey_load_options options = {0};
    marey_error err = {0};
    marey_result r = marey_urdf_load_memory(data, size, name, &options, &h->robot, &err);
    if (r != MAREY_OK) {
        mareyi_web_fail(h->message, &err, r);
        return h;
    }
    /* Messages name the file as given; its meshes are looked for as if it lay in base_dir
     * (the page's files), where relative and package:// paths then resolve. */
    if (base_dir && *base_dir) {
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", base_dir, name);
        if (!(h->robot->file = marey_arena_strdup(&h->robot->arena, path))) {
            marey_urdf_free(h->robot);
            h->robot = NULL;
            snprintf(h->message, sizeof h->message, "%s: out of memory", name);
        }
    }
    return h;
}

WEB const char *marey_web_robot_message(const marey_web_robot *h) { return h ? h->message : "out of memory"; }
WEB bool marey_web_robot_ok(const marey_web_robot *h) { return h && h->robot; }

WEB void marey_web_robot_free(marey_web_robot *h)
{
    if (!h) return;
    marey_urdf_free(h->robot);
    free(h);
}

WEB const char *marey_web_robot_name(const marey_web_robot *h) { return h->robot->name; }
WEB uint32_t marey_web_robot_link_count(const marey_web_robot *h) { return h->robot->link_count; }
WEB const char *marey_web_robot_link_name(const marey_web_robot *h, uint32_t i)
{
    return i < h->robot->link_count ? h->robot->links[i].name : NULL;
}
WEB uint32_t marey_web_robot_root_link(const marey_web_robot *h) { return h->robot->root_link; }
WEB uint32_t marey_web_robot_joint_count(const marey_web_robot *h) { return h->robot->joint_count; }

static const marey_urdf_joint *joint(const marey_web_robot *h, uint32_t i)
{
    return i < h->robot->joint_count ? &h->robot->joints[i] : NULL;
}
WEB const char *marey_web_robot_joint_name(const marey_web_robot *h, uint32_t i)
{
    return joint(h, i) ? joint(h, i)->name : NULL;
}
/* "fixed", "revolute", "continuous", "prismatic", "floating" or "planar". */
WEB const char *marey_web_robot_joint_type(const marey_web_robot *h, uint32_t i)
{
    static const char *const names[] = {"fixed", "revolute", "continuous", "prismatic", "floating", "planar"};
    const marey_urdf_joint *j = joint(h, i);
    return j && (unsigned)j->type < sizeof names / sizeof *names ? names[j->type] : NULL;
}
WEB int32_t marey_web_robot_joint_parent(const marey_web_robot *h, uint32_t i)
{
    return joint(h, i) ? (int32_t)joint(h, i)->parent_link : -1;
}
WEB int32_t marey_web_robot_joint_child(const marey_web_robot *h, uint32_t i)
{
    return joint(h, i) ? (int32_t)joint(h, i)->child_link : -1;
}
WEB bool marey_web_robot_joint_has_limit(const marey_web_robot *h, uint32_t i)
{
    return joint(h, i) && joint(h, i)->has_limit;
}
WEB double marey_web_robot_joint_lower(const marey_web_robot *h, uint32_t i) { return joint(h, i) ? joint(h, i)->lower : 0; }
WEB double marey_web_robot_joint_upper(const marey_web_robot *h, uint32_t i) { return joint(h, i) ? joint(h, i)->upper : 0; }

/* The robot as an asset handle (marey_urdf_to_asset: links, then the visuals whose meshes
 * the module's file system holds; the others are warnings). As marey_web_load's handles:
 * check marey_web_asset_get, free with marey_web_free. */
WEB marey_web_asset *marey_web_robot_asset(const marey_web_robot *h)
{
    marey_web_asset *a = calloc(1, sizeof *a);
    if (!a) return NULL;
    marey_load_options options = {0};
    marey_error err = {0};
    marey_asset *asset = NULL;
    marey_result r = marey_urdf_to_asset(h->robot, &options, &asset, &err);
    if (r != MAREY_OK) {
        mareyi_web_fail(a->message, &err, r);
        return a;
    }
    mareyi_web_adopt(a, asset);
    return a;
}

/* ---- IK chains between links ------------------------------------------------------------ */

typedef struct marey_web_robot_chain {
    mareyi_web_ik ik;
    double *q; /* ik.problem.joint_count values: the last solve's, or forward's input */
    const marey_web_robot *robot;
} marey_web_robot_chain;

/* The chain from link `base` (NULL or "": the root link) to link `tip`; NULL only when out
 * of memory, else check marey_web_robot_chain_message (empty when it is usable). */
WEB marey_web_robot_chain *marey_web_robot_chain_create(const marey_web_robot *h, const char *base,
                                                        const char *tip)
{
    marey_web_robot_chain *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    c->robot = h;
    if (!base || !*base) base = h->robot->links[h->robot->root_link].name;
    marey_error err = {0};
    marey_result r = marey_urdf_ik_problem(h->robot, base, tip, NULL, &c->ik.problem, &err);
    if (!mareyi_web_ik_init(&c->ik, r, &err)) return c;
    uint32_t n = c->ik.problem.joint_count;
    c->q = calloc(n ? n : 1, sizeof *c->q);
    if (!c->q) mareyi_web_fail(c->ik.message, NULL, MAREY_ERROR_OUT_OF_MEMORY);
    return c;
}

WEB const char *marey_web_robot_chain_message(const marey_web_robot_chain *c)
{
    return c ? c->ik.message : "out of memory";
}

WEB void marey_web_robot_chain_free(marey_web_robot_chain *c)
{
    if (!c) return;
    mareyi_web_ik_reset(&c->ik);
    free(c->q);
    free(c);
}

WEB uint32_t marey_web_robot_chain_parameter_count(const marey_web_robot_chain *c) { return c->ik.problem.joint_count; }
/* The URDF joint (index into the robot's joints) of parameter i. */
WEB int32_t marey_web_robot_chain_parameter_joint(const marey_web_robot_chain *c, uint32_t i)
{
    return i < c->ik.problem.joint_count ? (int32_t)c->ik.problem.source[i] : -1;
}
/* The chain's joint values (parameter_count doubles), read and written by the calls below. */
WEB double *marey_web_robot_chain_values(marey_web_robot_chain *c) { return c->q; }

/* The tip's frame for the current values: out[0..3) the position in the base link's
 * frame, out[3..7) the rotation as a unit quaternion x, y, z, w. */
WEB void marey_web_robot_chain_forward(const marey_web_robot_chain *c, double *out)
{
    marey_ik_frame ef;
    marey_ik_forward(&c->ik.problem, c->q, NULL, &ef);
    memcpy(out, ef.t, 3 * sizeof *out);
    marey_ik_frame_rotation_quat(&ef, out + 3);
}

/* Solves for the tip at (x, y, z) in the base link's frame, with orientation (qx, qy, qz,
 * qw) when `pose` (else a position target), starting from the current values, which
 * `from_zero` first resets to zero (clamped into the limits by the solver, as `marey ik`
 * starts). The values become the solution. Returns MAREY_OK, MAREY_ERROR_NOT_CONVERGED,
 * MAREY_ERROR_UNREACHABLE, or an error with the message set. */
WEB int marey_web_robot_chain_solve(marey_web_robot_chain *c, double x, double y, double z, double qx, double qy,
                                    double qz, double qw, bool pose, bool from_zero)
{
    marey_ik_target t;
    memset(&t, 0, sizeof t);
    t.type = pose ? MAREY_IK_TARGET_POSE : MAREY_IK_TARGET_POSITION;
    t.position[0] = x, t.position[1] = y, t.position[2] = z;
    t.rotation[0] = qx, t.rotation[1] = qy, t.rotation[2] = qz, t.rotation[3] = pose ? qw : 1;
    if (from_zero) memset(c->q, 0, c->ik.problem.joint_count * sizeof *c->q);
    marey_error err = {0};
    mareyi_web_ik *ik = &c->ik;
    memset(&ik->report, 0, sizeof ik->report);
    marey_result r = marey_ik_solve(&ik->problem, &t, &ik->options, c->q, ik->workspace, ik->workspace_size,
                                    &ik->report, &err);
    (void)mareyi_web_ik_solved(ik, &r, &err);
    return r;
}

WEB double marey_web_robot_chain_position_error(const marey_web_robot_chain *c) { return c->ik.report.position_error; }
WEB double marey_web_robot_chain_orientation_error(const marey_web_robot_chain *c) { return c->ik.report.orientation_error; }
WEB uint32_t marey_web_robot_chain_iterations(const marey_web_robot_chain *c) { return c->ik.report.iterations; }
WEB uint32_t marey_web_robot_chain_restarts(const marey_web_robot_chain *c) { return c->ik.report.restarts; }
WEB bool marey_web_robot_chain_within_limits(const marey_web_robot_chain *c) { return c->ik.report.within_limits; }
