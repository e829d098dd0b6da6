/* web/marey_web.h — the C side of the WebAssembly module (internal to the web build).
 *
 * The JavaScript API (web/marey_api.js) calls these through the module; C code of a page
 * linked into the same module (web/viewer_web.c) may use them too, and reach the loaded
 * marey_asset with marey_web_asset_get(). Every handle is made by one call and released by
 * one; a handle that could not do its job keeps the library's message
 * (marey_error_format: "file:line:column: path: message"), so nothing here keeps global
 * error state. */
#ifndef MAREY_WEB_H
#define MAREY_WEB_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/kinematics.h"
#include "marey/player.h"
#include "marey/pose.h"
#include "marey/skin.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define MAREY_WEB_MESSAGE_MAX (MAREY_ERROR_MESSAGE_MAX + MAREY_ERROR_FILE_MAX + MAREY_ERROR_PATH_MAX + 64)

/* A loaded asset with what playing it needs (the player: pose, world matrices, morph
 * weights, cursors) and the scratch memory of marey_pose_primitive, allocated once. */
typedef struct marey_web_asset {
    marey_asset *asset; /* NULL when loading failed: `message` says why */
    marey_player player;
    bool player_ready;
    void *scratch;
    size_t scratch_size;
    char message[MAREY_WEB_MESSAGE_MAX];
} marey_web_asset;

/* The asset of a handle, or NULL (a failed load or a NULL handle). */
marey_asset *marey_web_asset_get(const marey_web_asset *handle);
/* Takes ownership of a loaded asset: prepares the player and the scratch memory. On
 * failure the asset is released and the message set. */
marey_result mareyi_web_adopt(marey_web_asset *handle, marey_asset *asset);
/* Keeps `error` (formatted) as the handle's message; returns error->result. */
marey_result mareyi_web_fail(char *message, const marey_error *error, marey_result result);

/* The IK half of a chain handle (a skeleton's, web/marey_web.c; a robot's,
 * web/marey_robot_web.c): the problem, its options, the workspace allocated once, the last
 * solve's report and the handle's message. */
typedef struct mareyi_web_ik {
    marey_ik_problem problem;
    bool problem_ready;
    marey_ik_options options;
    void *workspace;
    size_t workspace_size;
    marey_ik_report report;
    char message[MAREY_WEB_MESSAGE_MAX];
} mareyi_web_ik;

/* Takes what making ik->problem returned (r, with error): when it was made, allocates the
 * workspace. False with the message set when it was not, or memory ran out. */
bool mareyi_web_ik_init(mareyi_web_ik *ik, marey_result r, const marey_error *error);
/* Releases the problem and the workspace. */
void mareyi_web_ik_reset(mareyi_web_ik *ik);
/* Whether a solve's result *r leaves a pose to use: MAREY_OK, MAREY_ERROR_NOT_CONVERGED or
 * MAREY_ERROR_UNREACHABLE (the closest pose is kept). Any other error is kept as the
 * message, and *r becomes what mareyi_web_fail returns. */
bool mareyi_web_ik_solved(mareyi_web_ik *ik, marey_result *r, const marey_error *error);

#endif /* MAREY_WEB_H */
