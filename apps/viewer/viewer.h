/* viewer.h — `marey view`: an interactive window on an asset (or the built-in scene),
 * drawn by marey-render on the window's own OpenGL ES 3 context (GLFW, EGL).
 *
 * The viewer is an application on top of the libraries: it poses the asset with
 * marey_view, draws it with the renderer made by marey_renderer_create_current, and
 * draws its heads-up display (timeline, status line, help) in the renderer's overlay
 * pass with a small bitmap font. Every input, from the window or from a script, goes
 * through the same handlers, so a script drives the viewer as a user does:
 *
 *     at 0.5 key space
 *     at 1 drag 100,100 300,120          (left button; "right" after it pans)
 *     at 1.5 scroll 0,-2
 *     at 2 screenshot a.png
 *
 * Lines starting with '#' and blank lines are ignored. */
#ifndef MAREY_VIEWER_H
#define MAREY_VIEWER_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/render.h"
#include "marey/view.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum marey_viewer_event_kind {
    MAREY_VIEWER_KEY = 0,
    MAREY_VIEWER_DRAG,
    MAREY_VIEWER_SCROLL,
    MAREY_VIEWER_SCREENSHOT
} marey_viewer_event_kind;

typedef struct marey_viewer_event {
    double at; /* seconds since the window opened */
    marey_viewer_event_kind kind;
    int key;                  /* KEY: the GLFW key code */
    int button;               /* DRAG: 0 left, 1 right */
    float x0, y0, x1, y1;     /* DRAG: from, to (window pixels); SCROLL: x0, y0 the offsets */
    char path[256];           /* SCREENSHOT */
} marey_viewer_event;

typedef struct marey_viewer_script {
    marey_viewer_event *events; /* sorted by time (stable: same-time lines keep their order) */
    uint32_t count;
} marey_viewer_script;

/* Parses a script's text; errors name the line ("line 3: unknown key 'spcae'"). */
marey_result marey_viewer_script_parse(const char *text, marey_viewer_script *out, marey_error *error);
void marey_viewer_script_free(marey_viewer_script *script);

/* Zero-initialise: zero means the default. */
typedef struct marey_viewer_options {
    uint32_t width, height;     /* the window's size; 0 = 1280 × 720 */
    const char *clip;           /* N or NAME; NULL = the first clip */
    double exit_after;          /* seconds; 0 = until the window is closed */
    const char *screenshot;     /* PNG of the last frame, written just before exiting */
    const marey_viewer_script *script;
    marey_view_skinning skinning;
    marey_render_style style;
    const char *title;          /* the window's title; NULL = "marey view" */
    void (*log)(const char *message, void *user); /* what the viewer did (screenshots, reloads), or NULL */
    void *log_user;
    /* Reload: when `watch` (the file the asset came from) changes on disk, `reload` loads it
     * again; a file that fails to load keeps the last good state and shows the loader's
     * message in the status line. NULL: no watching. */
    const char *watch;
    marey_result (*reload)(const char *path, marey_asset **out, marey_error *error, void *user);
    void *reload_user;
    /* A URDF arm (the robot the asset was made from): a target dot at its tip that a left
     * drag moves, the chain root → ik_tip following by IK. NULL: none. */
    const struct marey_urdf *robot;
    const char *ik_tip; /* a link; NULL = the deepest link */
    /* With no asset: a curve file's curves, plotted over their keys' time range (and as
     * far again past it, to show the extrapolation) with the playhead. */
    const struct marey_curve_set *curves;
} marey_viewer_options;

typedef struct marey_viewer_stats {
    uint32_t frames;  /* frames drawn */
    double seconds;   /* from the first frame to the last */
} marey_viewer_stats;

/* Opens the window on `asset` (NULL: options->curves, or the built-in scene) and runs until it is closed, Esc
 * or Q is pressed, or exit_after has passed. Fails with MAREY_ERROR_NO_DEVICE when no
 * display or no OpenGL ES 3 context can be had (the message says why), before drawing
 * anything. The asset stays the caller's (assets reloaded since are the viewer's, freed
 * before it returns). */
marey_result marey_viewer_run(marey_asset *asset, const marey_viewer_options *options,
                              marey_viewer_stats *stats, marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_VIEWER_H */
