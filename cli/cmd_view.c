/* marey view [FILE]: an interactive window on an asset or the built-in scene (apps/viewer). */
#include "cli.h"

#include "marey/curve.h"
#include "marey/formats.h"
#include "marey/heat.h"
#include "marey/io.h"
#include "marey/rig.h"
#include "marey/weights.h"
#include "marey/image.h"
#include "marey/render.h"
#include "marey/urdf.h"
#include "marey/view.h"

#ifdef MAREY_HAVE_VIEWER
#include "viewer.h"
#endif

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char marey_cli_view_summary[] = "open an interactive viewer window (GLFW; orbit, scrub, styles)";

#ifdef MAREY_HAVE_VIEWER
/* The whole script file, NUL-terminated, or NULL with the error filled in. */
static char *read_text(const char *path, marey_error *e)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    size_t n = 0, cap = 0;
    if (f) {
        for (;;) {
            if (n + 4096 + 1 > cap) {
                cap = cap ? 2 * cap : 8192;
                char *p = realloc(buf, cap);
                if (!p) break;
                buf = p;
            }
            size_t got = fread(buf + n, 1, cap - n - 1, f);
            n += got;
            if (got == 0) break;
        }
        bool bad = ferror(f) != 0;
        fclose(f);
        if (buf && !bad) {
            buf[n] = '\0';
            return buf;
        }
    }
    free(buf);
    memset(e, 0, sizeof *e);
    e->result = MAREY_ERROR_IO;
    snprintf(e->file, sizeof e->file, "%s", path);
    snprintf(e->message, sizeof e->message, "the script could not be read");
    return NULL;
}

static marey_result reload(const char *path, marey_asset **out, marey_error *error, void *quiet)
{
    return marey_cli_load_asset(path, *(bool *)quiet, out, error);
}

static void log_stderr(const char *message, void *quiet)
{
    if (!*(bool *)quiet) fprintf(stderr, "marey view: %s\n", message);
}

static const char *link_name_at(const void *robot, size_t i)
{
    return ((const marey_urdf *)robot)->links[i].name;
}
#endif

int marey_cli_view(int argc, char **argv)
{
    const char *file = NULL, *clip = NULL, *screenshot = NULL, *script_path = NULL, *tip = NULL;
    const char *skeleton_path = NULL;
    int weights_method = MAREY_WEIGHTS_METHOD_HEAT;
    double exit_after = 0;
    uint32_t size[2] = {1280, 720};
    int skinning = 0, style = 0;
    bool quiet = false, no_reload = false;
    marey_cli_option options[] = {
        {"--clip", 0, MAREY_CLI_STRING, &clip, 0, 0, "the clip to open with (default 0)", "N|NAME", NULL, 0,
         NULL, NULL, 0},
        {"--size", 0, MAREY_CLI_SIZE, size, 16, 8192, "the window's size (default 1280x720)", NULL, NULL, 0,
         NULL, NULL, 0},
        {"--skinning", 0, MAREY_CLI_CHOICE, &skinning, 0, 0, "lbs (default), dqs or gpu; L switches", NULL,
         "lbs|dqs|gpu", 0, NULL, NULL, 0},
        {"--style", 0, MAREY_CLI_CHOICE, &style, 0, 0, "shaded (default), ink, wire or unlit; S switches", NULL,
         "shaded|ink|wire|unlit", 0, NULL, NULL, 0},
        {"--exit-after", 0, MAREY_CLI_DOUBLE, &exit_after, 0, 86400, "close the window after S seconds", "S",
         NULL, MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        {"--screenshot", 0, MAREY_CLI_STRING, &screenshot, 0, 0,
         "write the last frame to OUT.png just before exiting", "OUT.png", NULL, 0, NULL, NULL, 0},
        {"--script", 0, MAREY_CLI_STRING, &script_path, 0, 0,
         "replay timed input: lines 'at T key NAME', 'at T drag X0,Y0 X1,Y1\n"
         "[left|right]', 'at T scroll DX,DY', 'at T screenshot FILE.png'",
         "FILE", NULL, 0, NULL, NULL, 0},
        {"--no-reload", 0, MAREY_CLI_FLAG, &no_reload, 0, 0,
         "do not reload FILE when it changes on disk (a file that fails to\n"
         "load keeps the last good state and shows why in the status line)", NULL, NULL, 0, NULL,
         NULL, 0},
        {"--tip", 0, MAREY_CLI_STRING, &tip, 0, 0,
         "a .urdf arm: the link the IK target drags (default: the deepest)", "LINK", NULL, 0, NULL,
         NULL, 0},
        {"--skeleton", 0, MAREY_CLI_STRING, &skeleton_path, 0, 0,
         "skin FILE (an .obj, .gltf or .glb mesh) to this skeleton (.json, .bvh, .gltf,\n"
         ".glb) with automatic weights, as `marey rig` does, and view the result with\n"
         "the skeleton file's clips", "SKELETON", NULL, 0, NULL, NULL, 0},
        {"--weights", 0, MAREY_CLI_CHOICE, &weights_method, 0, 0,
         "with --skeleton: the weights, euclid, heat (default) or geodesic", NULL,
         "euclid|heat|geodesic", 0, NULL, NULL, 0},
        MAREY_CLI_OPT_PACKAGE_PATH("view"),
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "view", "[FILE] [--clip N|NAME] [--size WxH] [--exit-after S] [--screenshot OUT.png] [--script FILE]",
        "Opens FILE (.gltf, .glb, .bvh, .obj, .urdf) in a window, drawn by the same renderer\n"
        "as `marey render`, or plots a curve file (.json); without FILE, the built-in scene. Needs a display: on a server,\n"
        "run it under xvfb-run -a, or use `marey render` for pictures.\n"
        "\n"
        "Mouse: left drag orbits, right drag pans, the wheel zooms, dragging the timeline\n"
        "scrubs. Keys: space play/pause, left/right a frame, [ ] speed, R loop, F frame,\n"
        "C / 1-9 clip, S style, K skeleton, G ground, L skinning, O onion skin,\n"
        "P chronophotograph, H help, Esc quit.\n",
        "Exit status: 0 ok, 1 failure (load, no display, screenshot), 2 bad usage.\n", options, &file, 1,
        0};
    int prc = marey_cli_parse(&spec, argc, argv);
    if (prc != MAREY_CLI_CONTINUE) return prc;
    if (screenshot && !marey_cli_has_ext(screenshot, ".png"))
        return marey_cli_usage_error("view", "--screenshot writes a .png, not '%s'", screenshot);
#ifndef MAREY_HAVE_VIEWER
    (void)file, (void)clip, (void)script_path, (void)exit_after, (void)skinning, (void)style, (void)no_reload,
        (void)tip, (void)skeleton_path, (void)weights_method;
    fprintf(stderr, "marey view: this marey was built without GLFW 3 (libglfw3-dev), so it has no "
                    "viewer; `marey render` draws pictures without a window\n");
    return 1;
#else
    marey_error e = {0};
    marey_viewer_script script = {0};
    if (script_path) {
        char *text = read_text(script_path, &e);
        if (!text) return marey_cli_report("view", e.result, &e);
        marey_result sr = marey_viewer_script_parse(text, &script, &e);
        free(text);
        if (sr != MAREY_OK) {
            snprintf(e.file, sizeof e.file, "%s", script_path);
            return marey_cli_report("view", sr, &e);
        }
    }
    marey_asset *asset = NULL;
    marey_curve_set curves;
    memset(&curves, 0, sizeof curves);
    bool have_curves = false;
    if (file && marey_cli_has_ext(file, ".json")) {
        /* A curve file (docs/curves.md): plotted, with the playhead. */
        marey_result cr = marey_curve_set_load_file(file, NULL, &curves, &e);
        if (cr != MAREY_OK) {
            if (!e.file[0]) snprintf(e.file, sizeof e.file, "%s", file);
            marey_viewer_script_free(&script);
            return marey_cli_report("view", cr, &e);
        }
        if (!curves.count) {
            marey_curve_set_free(&curves);
            marey_viewer_script_free(&script);
            fprintf(stderr, "marey view: %s: the file has no curves\n", file);
            return 1;
        }
        have_curves = true;
    } else if (file) {
        /* The loader's message, before any window opens. */
        marey_result lr = marey_cli_load_asset(file, quiet, &asset, &e);
        if (lr != MAREY_OK) {
            marey_viewer_script_free(&script);
            return marey_cli_report("view", lr, &e);
        }
        int clip_rc = marey_cli_check_clip("view", asset, clip);
        if (clip_rc) {
            marey_viewer_script_free(&script);
            marey_asset_free(asset);
            return clip_rc;
        }
    } else if (clip) {
        marey_viewer_script_free(&script);
        return marey_cli_usage_error("view", "the built-in scene has no clips to pick with --clip");
    }
    /* --skeleton: the mesh rigged to it in memory (marey_rig, marey/rig.h). The rigged
     * asset shares the inputs' data, so they stay loaded until it is freed. */
    marey_asset *rig_mesh = NULL, *rig_skeleton = NULL;
    if (skeleton_path) {
        if (!asset || have_curves) {
            marey_viewer_script_free(&script);
            if (have_curves) marey_curve_set_free(&curves);
            return marey_cli_usage_error("view", "--skeleton needs a mesh FILE (.obj, .gltf or .glb)");
        }
        marey_load_options lo = marey_cli_load_options(skeleton_path, quiet);
        marey_result sr = marey_cli_has_ext(skeleton_path, ".json")
                              ? marey_skeleton_json_load_file(skeleton_path, &lo, &rig_skeleton, &e)
                              : marey_asset_load_file(skeleton_path, &lo, &rig_skeleton, &e);
        marey_asset *rigged = NULL;
        marey_rig_report rep;
        if (sr == MAREY_OK) {
            marey_rig_options ro;
            memset(&ro, 0, sizeof ro);
            ro.weights.method = (marey_weights_method)weights_method;
            ro.weights.heat_solver = marey_heat_cholmod_solve;
            ro.warning = quiet ? NULL : marey_cli_warning;
            ro.warning_user = (void *)file;
            memset(&e, 0, sizeof e);
            sr = marey_rig(asset, rig_skeleton, &ro, &rigged, &rep, &e);
            if (sr != MAREY_OK && !e.file[0])
                snprintf(e.file, sizeof e.file, "%s",
                         rep.failed_input == MAREY_RIG_INPUT_SKELETON ? skeleton_path : file);
        } else if (!e.file[0]) {
            snprintf(e.file, sizeof e.file, "%s", skeleton_path);
        }
        if (sr != MAREY_OK) {
            marey_asset_free(rig_skeleton);
            marey_asset_free(asset);
            marey_viewer_script_free(&script);
            return marey_cli_report("view", sr, &e);
        }
        rig_mesh = asset;
        asset = rigged;
    }
    /* A URDF arm gets an IK target: the robot itself, beside the asset made from it. */
    marey_urdf *robot = NULL;
    if (file && marey_cli_has_ext(file, ".urdf")) {
        marey_load_options lo = marey_cli_load_options(file, true);
        marey_result ur = marey_urdf_load_file(file, &lo, &robot, &e);
        if (ur == MAREY_OK && tip && marey_urdf_find_link(robot, tip) < 0) {
            char hint[1024];
            marey_cli_names_hint(hint, sizeof hint, "links", tip, link_name_at, robot, robot->link_count);
            marey_urdf_free(robot);
            marey_asset_free(asset);
            marey_viewer_script_free(&script);
            return marey_cli_usage_error("view", "--tip: the robot has no link '%s'; %s", tip, hint);
        }
        if (ur != MAREY_OK) {
            marey_asset_free(asset);
            marey_viewer_script_free(&script);
            return marey_cli_report("view", ur, &e);
        }
    } else if (tip) {
        marey_asset_free(asset);
        marey_viewer_script_free(&script);
        return marey_cli_usage_error("view", "--tip is for a .urdf arm");
    }
    marey_viewer_options vo;
    memset(&vo, 0, sizeof vo);
    vo.width = size[0];
    vo.height = size[1];
    vo.clip = clip;
    vo.exit_after = exit_after;
    vo.screenshot = screenshot;
    vo.script = script_path ? &script : NULL;
    vo.skinning = (marey_view_skinning)skinning;
    vo.style = (marey_render_style)style;
    vo.log = log_stderr;
    vo.log_user = &quiet;
    vo.robot = robot;
    vo.curves = have_curves ? &curves : NULL;
    vo.ik_tip = tip;
    /* A reloaded robot would leave its IK behind, and a reloaded mesh its rig. */
    if (file && !no_reload && !robot && !have_curves && !skeleton_path) {
        vo.watch = file;
        vo.reload = reload;
        vo.reload_user = &quiet;
    }
    marey_viewer_stats stats;
    marey_result res = marey_viewer_run(asset, &vo, &stats, &e);
    int rc = 0;
    if (res != MAREY_OK) {
        rc = marey_cli_report("view", res, &e);
        if (rc == 2 && res != MAREY_ERROR_INVALID_ARGUMENT) rc = 1;
    } else if (!quiet && stats.frames > 1 && stats.seconds > 0) {
        fprintf(stderr, "marey view: %u frames in %.2f s (%.1f fps)\n", stats.frames, stats.seconds,
                (double)stats.frames / stats.seconds);
    }
    marey_asset_free(asset); /* the rigged asset before the inputs it shares data with */
    marey_asset_free(rig_skeleton);
    marey_asset_free(rig_mesh);
    if (have_curves) marey_curve_set_free(&curves);
    marey_urdf_free(robot);
    marey_viewer_script_free(&script);
    return rc;
#endif
}
