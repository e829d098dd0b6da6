/* marey view: the window, its input and its frame loop. The drawing is marey-render's
 * (marey_view_draw, marey_demo_render_frame), on the window's context. */
#include "viewer_internal.h"

#include "demo.h"
#include "marey/curve.h"
#include "marey/image.h"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <GLES3/gl3.h>

#include <math.h>
#include <stdio.h>
#include <sys/stat.h>
#include <stdlib.h>
#include <string.h>

/* Scrubbing and stepping move by frames of this rate (the rate `marey render` defaults
 * to, so frame k of the viewer is frame k of a render). */
#define FRAME_RATE 30.0f
#define MARGIN 16.0f        /* pixels between the timeline and the window's sides */
#define HUD_HEIGHT 44.0f    /* the timeline and the status line, at the bottom */
#define TEXT_SCALE 2.0f

static const float speeds[] = {0.1f, 0.25f, 0.5f, 1.0f, 2.0f, 4.0f};
#define SPEED_COUNT (int)(sizeof speeds / sizeof speeds[0])

typedef struct app {
    const marey_viewer_options *o;
    GLFWwindow *window;
    marey_renderer *r;
    uint32_t fb_w, fb_h;
    float cursor_scale; /* framebuffer pixels per window coordinate */
    /* what is shown */
    marey_asset *asset; /* NULL: the built-in scene */
    marey_asset *owned; /* the asset last reloaded (the first one is the caller's) */
    struct stat stamp;  /* of the watched file when last seen */
    double next_poll;
    char reload_error[MAREY_ERROR_MESSAGE_MAX + 64]; /* the last reload's failure, or "" */
    marey_demo *demo;
    const marey_curve_set *curves; /* a curve file instead of an asset */
    float t0;                      /* the curves' first key time */
    uint8_t *demo_rgba; /* the built-in scene reads its frames back; here they are dropped */
    marey_view view;
    bool view_open;
    uint32_t clip; /* index into asset->clips */
    marey_view_skinning skinning;
    marey_render_style style;
    bool skeleton, no_ground, onion, chrono, help, loop, playing;
    bool clip_panel; /* the clip list (Tab): click a clip to play it */
    bool morph_panel; /* the morph weights as sliders (M): a drag pins a weight */
    bool node_panel;  /* the node tree (N): a click selects a node, whose curves show */
    int32_t selected; /* the selected node, or -1 */
    int morph_drag;   /* the slider being dragged, or -1 */
    float pinned[16]; /* per weight (the first 16): the pinned value, or < 0 for the clip's */
    int speed; /* index into speeds */
    float t, duration;
    marey_vec3 box_min, box_max; /* the clip's animated bounds */
    float ground;
    marey_view_orbit orbit; /* the camera */
    /* mouse */
    double mx, my;
    int dragging; /* 0 none, 1 orbit, 2 pan, 3 scrub, 4 the IK target */
    /* frame timing */
    double fps, last_frame;
    uint32_t frames;
    double first_frame;
    mareyv_lines text; /* the HUD's text runs, rebuilt each frame */
    mareyv_ik ik;      /* a URDF arm's IK target (ik.open) */
    char status[256];
    const char *pending_shot; /* a screenshot for the next frame */
    marey_result failure;
    marey_error *error;
} app;

/* ---- overlay segment lists -------------------------------------------------------------- */

void mareyv_lines_add(mareyv_lines *l, float x0, float y0, float x1, float y1)
{
    if (l->count == l->capacity) {
        uint32_t nc = l->capacity ? 2 * l->capacity : 1024;
        float *p = marey_realloc(NULL, l->points, (size_t)l->capacity * 6 * sizeof(float),
                                 (size_t)nc * 6 * sizeof(float));
        if (!p) {
            l->failed = true;
            return;
        }
        l->points = p;
        l->capacity = nc;
    }
    float *q = l->points + 6 * (size_t)l->count++;
    q[0] = x0, q[1] = y0, q[2] = 0, q[3] = x1, q[4] = y1, q[5] = 0;
}

void mareyv_lines_free(mareyv_lines *l)
{
    marey_free(NULL, l->points, (size_t)l->capacity * 6 * sizeof(float));
    memset(l, 0, sizeof *l);
}

static marey_result fail(marey_error *error, marey_result res, const char *msg)
{
    if (error) {
        memset(error, 0, sizeof *error);
        error->result = res;
        snprintf(error->message, sizeof error->message, "%s", msg);
    }
    return res;
}

/* ---- the asset, its clip and the camera --------------------------------------------------- */

static void log_line(const app *a, const char *msg)
{
    if (a->o->log) a->o->log(msg, a->o->log_user);
}

/* Bounds of the whole clip from 24 poses, as `marey render` frames it. */
static void clip_bounds(app *a)
{
    bool skip = a->view.skip_cpu_skinning;
    a->view.skip_cpu_skinning = false; /* bounds need the skinned vertices */
    marey_view_animated_bounds(&a->view, 0, a->duration, &a->box_min, &a->box_max);
    a->view.skip_cpu_skinning = skip;
    a->ground = a->box_min.y;
}

/* F: the framing of `marey render` (azimuth 35°, elevation 15°, margin 8%). */
static void frame_camera(app *a)
{
    float aspect = (float)a->fb_w / (float)(a->fb_h ? a->fb_h : 1);
    a->orbit = marey_view_orbit_frame(a->box_min, a->box_max, aspect);
}

static marey_camera current_camera(const app *a) { return marey_view_orbit_camera(&a->orbit); }

/* Where world point p lands in the window (pixels, y down), as marey_render_begin
 * projects it; false behind the eye. */
static bool project(const app *a, marey_vec3 p, float *x, float *y)
{
    marey_camera c = current_camera(a);
    marey_mat4 view = marey_mat4_look_at(c.eye, c.target, c.up);
    marey_mat4 proj = marey_mat4_perspective(c.fovy, (float)a->fb_w / (float)a->fb_h, c.znear, c.zfar);
    marey_vec4 h = marey_mat4_mul_vec4(marey_mat4_mul(proj, view), marey_vec4_make(p.x, p.y, p.z, 1));
    if (!(h.w > 0)) return false;
    *x = (h.x / h.w * 0.5f + 0.5f) * (float)a->fb_w;
    *y = (0.5f - h.y / h.w * 0.5f) * (float)a->fb_h;
    return true;
}

static void log_ik(const app *a)
{
    marey_vec3 tip = mareyv_ik_tip(&a->ik, &a->view), t = a->ik.target;
    char msg[512];
    snprintf(msg, sizeof msg, "ik: target %.6g,%.6g,%.6g, %s at %.6g,%.6g,%.6g (%.3g away, %s%s)",
             (double)t.x, (double)t.y, (double)t.z, a->ik.tip_name, (double)tip.x, (double)tip.y,
             (double)tip.z, (double)marey_vec3_distance(tip, t),
             a->ik.report.result == MAREY_OK ? "converged" : marey_result_string(a->ik.report.result),
             a->ik.report.within_limits ? ", within limits" : "");
    log_line(a, msg);
}

static marey_result open_view(app *a)
{
    if (a->view_open) marey_view_close(&a->view);
    a->view_open = false;
    char spec[32];
    snprintf(spec, sizeof spec, "%u", a->clip);
    marey_result res = marey_view_open(&a->view, a->asset, a->asset->clip_count ? spec : NULL,
                                       a->skinning, a->error);
    if (res != MAREY_OK) return res;
    a->view_open = true;
    a->duration = a->view.duration;
    if (a->t > a->duration) a->t = a->duration;
    clip_bounds(a);
    if (a->skinning == MAREY_VIEW_SKIN_GPU) a->view.skip_cpu_skinning = true;
    return MAREY_OK;
}

static const char *clip_name(const app *a)
{
    if (a->curves) return "curves";
    if (!a->asset) return "built-in scene";
    if (!a->asset->clip_count) return "rest pose";
    const char *n = a->asset->clips[a->clip].name;
    return n && *n ? n : "unnamed";
}

/* ---- input: one handler per kind, for the window and for scripts alike --------------------- */

static float snap_frame(float t) { return roundf(t * FRAME_RATE) / FRAME_RATE; }

static void set_time(app *a, float t)
{
    if (t < 0) t = 0;
    if (t > a->duration) t = a->duration;
    a->t = t;
}

static bool on_timeline(const app *a, double y) { return y >= (double)a->fb_h - HUD_HEIGHT; }

static void scrub_to(app *a, double x)
{
    float x0 = MARGIN, x1 = (float)a->fb_w - MARGIN;
    float u = ((float)x - x0) / (x1 - x0);
    u = u < 0 ? 0 : u > 1 ? 1 : u;
    set_time(a, snap_frame(u * a->duration));
}

static void select_clip(app *a, uint32_t clip)
{
    if (!a->asset || clip >= a->asset->clip_count || clip == a->clip) return;
    a->clip = clip;
    a->t = 0;
    if (open_view(a) != MAREY_OK) a->failure = MAREY_ERROR_INVALID_DATA;
}

#define HELP_LINE_COUNT 9
#define LINE_HEIGHT 14.0f
#define CLIP_PANEL_WIDTH (30 * MAREYV_GLYPH_ADVANCE * TEXT_SCALE)
#define CLIP_PANEL_MAX 24
#define MORPH_MAX 16
#define SLIDER_WIDTH 160.0f

/* The node tree, below the clip list (or where it would be): as many rows as fit above
 * the timeline. */
static float clip_panel_top(const app *a);
static uint32_t clip_panel_count(const app *a);
static float node_panel_top(const app *a)
{
    float top = clip_panel_top(a);
    if (a->clip_panel && clip_panel_count(a)) top += LINE_HEIGHT * (float)clip_panel_count(a) + 12 + 10;
    return top;
}

static uint32_t node_panel_rows(const app *a)
{
    if (!a->asset) return 0;
    float room = (float)a->fb_h - HUD_HEIGHT - 12 - node_panel_top(a) - 12;
    uint32_t fit = room > 0 ? (uint32_t)(room / LINE_HEIGHT) : 0;
    return a->asset->node_count < fit ? a->asset->node_count : fit;
}

static int node_hit(const app *a, double x, double y)
{
    if (!a->node_panel || x < MARGIN - 8 || x > MARGIN + CLIP_PANEL_WIDTH + 8) return -1;
    double row = (y - (node_panel_top(a) + 6)) / LINE_HEIGHT;
    if (row < 0 || row >= node_panel_rows(a)) return -1;
    return (int)row;
}

static uint32_t node_depth(const marey_asset *asset, uint32_t n)
{
    uint32_t d = 0;
    for (int32_t p = asset->nodes[n].parent; p >= 0 && d < asset->node_count; p = asset->nodes[p].parent) d++;
    return d;
}

static uint32_t morph_count(const app *a)
{
    uint32_t n = a->view_open ? a->view.player.morph.count : 0;
    return n < MORPH_MAX ? n : MORPH_MAX;
}

/* Slider k's track: from (x0, y) to (x0 + SLIDER_WIDTH, y), at the top right. */
static float slider_x0(const app *a) { return (float)a->fb_w - MARGIN - SLIDER_WIDTH; }
static float slider_y(uint32_t k) { return MARGIN + 6 + LINE_HEIGHT * ((float)k + 0.5f); }

static int morph_hit(const app *a, double x, double y)
{
    if (!a->morph_panel || x < slider_x0(a) - 8 || x > slider_x0(a) + SLIDER_WIDTH + 8) return -1;
    double row = (y - (MARGIN + 6)) / LINE_HEIGHT;
    if (row < 0 || row >= morph_count(a)) return -1;
    return (int)row;
}

static void morph_set(app *a, int k, double x)
{
    float u = ((float)x - slider_x0(a)) / SLIDER_WIDTH;
    a->pinned[k] = u < 0 ? 0 : u > 1 ? 1 : u;
}

/* The clip list's first line (its top, pixels) and how many lines it shows: below the help
 * when the help is up. */
static float clip_panel_top(const app *a)
{
    return a->help ? MARGIN + LINE_HEIGHT * HELP_LINE_COUNT + 12 + 10 : MARGIN;
}

static uint32_t clip_panel_count(const app *a)
{
    uint32_t n = a->asset ? a->asset->clip_count : 0;
    return n < CLIP_PANEL_MAX ? n : CLIP_PANEL_MAX;
}

/* The clip under (x, y) in the clip list, or -1. */
static int clip_panel_hit(const app *a, double x, double y)
{
    if (!a->clip_panel || x < MARGIN - 8 || x > MARGIN + CLIP_PANEL_WIDTH + 8) return -1;
    double row = (y - (clip_panel_top(a) + 6)) / LINE_HEIGHT;
    if (row < 0 || row >= clip_panel_count(a)) return -1;
    return (int)row;
}

static void handle_key(app *a, int key)
{
    switch (key) {
    case GLFW_KEY_ESCAPE:
    case GLFW_KEY_Q: glfwSetWindowShouldClose(a->window, GLFW_TRUE); break;
    case GLFW_KEY_SPACE: a->playing = !a->playing; break;
    case GLFW_KEY_LEFT:
    case GLFW_KEY_RIGHT:
        a->playing = false;
        set_time(a, snap_frame(a->t) + (key == GLFW_KEY_LEFT ? -1.0f : 1.0f) / FRAME_RATE);
        break;
    case GLFW_KEY_HOME: set_time(a, 0); break;
    case GLFW_KEY_END: set_time(a, a->duration); break;
    case GLFW_KEY_LEFT_BRACKET: if (a->speed > 0) a->speed--; break;
    case GLFW_KEY_RIGHT_BRACKET: if (a->speed + 1 < SPEED_COUNT) a->speed++; break;
    case GLFW_KEY_R: a->loop = !a->loop; break;
    case GLFW_KEY_F: if (a->asset) frame_camera(a); break;
    case GLFW_KEY_H: a->help = !a->help; break;
    case GLFW_KEY_TAB: a->clip_panel = !a->clip_panel; break;
    case GLFW_KEY_N: a->node_panel = !a->node_panel; break;
    case GLFW_KEY_I:
        /* IK on the selected node's chain (up to three bones), its target at the node. */
        if (a->ik.open && !a->ik.robot) {
            mareyv_ik_close(&a->ik);
        } else if (!a->ik.open && a->asset && a->selected >= 0 && a->view_open) {
            marey_error ie = {0};
            uint32_t joint = a->asset->nodes[a->selected].joint;
            if (mareyv_ik_open_skeleton(&a->ik, a->asset, joint, &ie) == MAREY_OK) {
                a->ik.target = marey_view_joint_position(&a->view, joint);
                float gx = 0, gy = 0;
                project(a, a->ik.target, &gx, &gy);
                char msg[256];
                snprintf(msg, sizeof msg, "ik: drag the target dot at pixel %.0f,%.0f (tip %s at %.6g,%.6g,%.6g, %u parameters)",
                         gx, gy, a->ik.tip_name, (double)a->ik.target.x, (double)a->ik.target.y,
                         (double)a->ik.target.z, a->ik.problem.joint_count);
                log_line(a, msg);
            } else {
                char msg[MAREY_ERROR_MESSAGE_MAX + 16];
                snprintf(msg, sizeof msg, "ik: %s", ie.message);
                log_line(a, msg);
            }
        }
        break;
    case GLFW_KEY_M:
        /* Closing the sliders gives the weights back to the clip. */
        a->morph_panel = !a->morph_panel;
        for (int k = 0; k < MORPH_MAX; k++) a->pinned[k] = -1;
        break;
    case GLFW_KEY_S:
        a->style = (marey_render_style)((a->style + 1) % MAREY_STYLE_COUNT);
        break;
    case GLFW_KEY_K: a->skeleton = !a->skeleton; break;
    case GLFW_KEY_G: a->no_ground = !a->no_ground; break;
    case GLFW_KEY_O: a->onion = !a->onion; break;
    case GLFW_KEY_P: a->chrono = !a->chrono; break;
    case GLFW_KEY_L:
        if (a->asset) {
            a->skinning = (marey_view_skinning)((a->skinning + 1) % 3);
            if (open_view(a) != MAREY_OK) a->failure = MAREY_ERROR_INVALID_DATA;
        }
        break;
    case GLFW_KEY_C:
        if (a->asset && a->asset->clip_count) select_clip(a, (a->clip + 1) % a->asset->clip_count);
        break;
    default:
        if (key >= GLFW_KEY_1 && key <= GLFW_KEY_9) select_clip(a, (uint32_t)(key - GLFW_KEY_1));
        break;
    }
}

static void handle_button(app *a, int button, bool press)
{
    if (!press) {
        if (a->dragging == 5 && a->morph_drag >= 0) {
            char msg[128];
            snprintf(msg, sizeof msg, "morph: weight %d pinned at %.3f", a->morph_drag + 1,
                     (double)a->pinned[a->morph_drag]);
            log_line(a, msg);
        }
        if (a->dragging == 4) log_ik(a);
        a->dragging = 0;
        return;
    }
    float gx, gy;
    int clip_hit = button == GLFW_MOUSE_BUTTON_LEFT ? clip_panel_hit(a, a->mx, a->my) : -1;
    int morph = button == GLFW_MOUSE_BUTTON_LEFT ? morph_hit(a, a->mx, a->my) : -1;
    int node = button == GLFW_MOUSE_BUTTON_LEFT ? node_hit(a, a->mx, a->my) : -1;
    if (node >= 0) {
        a->selected = node; /* a click in the node tree */
        a->dragging = 0;
        uint32_t tracks = 0;
        const marey_clip *c = a->view.clip;
        for (uint32_t i = 0; c && i < c->track_count; i++)
            tracks += c->tracks[i].joint == a->asset->nodes[node].joint && c->tracks[i].path != MAREY_TRACK_WEIGHTS;
        char msg[256];
        snprintf(msg, sizeof msg, "node: selected %s (node %d, %u tracks in the clip)",
                 a->asset->nodes[node].name ? a->asset->nodes[node].name : "unnamed", node, tracks);
        log_line(a, msg);
    } else if (morph >= 0) {
        a->dragging = 5;
        a->morph_drag = morph;
        morph_set(a, morph, a->mx);
    } else if (clip_hit >= 0) {
        select_clip(a, (uint32_t)clip_hit); /* a click in the clip list */
        a->dragging = 0;
    } else if (a->ik.open && button == GLFW_MOUSE_BUTTON_LEFT && project(a, a->ik.target, &gx, &gy) &&
        (a->mx - gx) * (a->mx - gx) + (a->my - gy) * (a->my - gy) <= 14.0 * 14.0) {
        a->dragging = 4; /* the target dot, grabbed within 14 px */
    } else if (on_timeline(a, a->my)) {
        a->dragging = 3;
        a->playing = false;
        scrub_to(a, a->mx);
    } else {
        a->dragging = button == GLFW_MOUSE_BUTTON_LEFT ? 1 : 2;
    }
}

static void handle_move(app *a, double x, double y)
{
    double dx = x - a->mx, dy = y - a->my;
    a->mx = x, a->my = y;
    if (a->dragging == 3) {
        scrub_to(a, x);
    } else if (a->dragging == 5) {
        morph_set(a, a->morph_drag, x);
    } else if (a->dragging == 4) {
        /* The target moves in the plane facing the camera through it, with the cursor. */
        marey_camera c = current_camera(a);
        marey_vec3 fwd = marey_vec3_normalize(marey_vec3_sub(c.target, c.eye));
        marey_vec3 right = marey_vec3_normalize_or(marey_vec3_cross(fwd, marey_vec3_make(0, 1, 0)),
                                                   marey_vec3_make(1, 0, 0));
        marey_vec3 up = marey_vec3_cross(right, fwd);
        float depth = marey_vec3_dot(marey_vec3_sub(a->ik.target, c.eye), fwd);
        float per_px = 2.0f * depth * tanf(0.5f * a->orbit.fovy) / (float)a->fb_h;
        marey_vec3 t = marey_vec3_add(a->ik.target, marey_vec3_add(marey_vec3_scale(right, (float)dx * per_px),
                                                                    marey_vec3_scale(up, -(float)dy * per_px)));
        mareyv_ik_solve(&a->ik, &a->view, t);
    } else if (a->dragging == 1) {
        /* Orbit: a window's width turns the view about 1.5 turns. */
        marey_view_orbit_turn(&a->orbit, (float)dx, (float)dy);
    } else if (a->dragging == 2) {
        /* Pan: the target moves with the cursor at the target's depth. */
        marey_camera c = current_camera(a);
        marey_vec3 fwd = marey_vec3_normalize(marey_vec3_sub(c.target, c.eye));
        marey_vec3 right = marey_vec3_normalize_or(marey_vec3_cross(fwd, marey_vec3_make(0, 1, 0)),
                                                   marey_vec3_make(1, 0, 0));
        marey_vec3 up = marey_vec3_cross(right, fwd);
        float per_px = 2.0f * a->orbit.distance * tanf(0.5f * a->orbit.fovy) / (float)a->fb_h;
        marey_vec3 move = marey_vec3_add(marey_vec3_scale(right, -(float)dx * per_px),
                                         marey_vec3_scale(up, (float)dy * per_px));
        a->orbit.target = marey_vec3_add(a->orbit.target, move);
    }
}

static void handle_scroll(app *a, double dy)
{
    marey_view_orbit_zoom(&a->orbit, (float)dy);
}

static app *app_of(GLFWwindow *w) { return glfwGetWindowUserPointer(w); }

static void key_cb(GLFWwindow *w, int key, int scancode, int action, int mods)
{
    if (action == GLFW_PRESS || action == GLFW_REPEAT) handle_key(app_of(w), key);
}

static void button_cb(GLFWwindow *w, int button, int action, int mods)
{
    handle_button(app_of(w), button, action == GLFW_PRESS);
}

static void cursor_cb(GLFWwindow *w, double x, double y)
{
    app *a = app_of(w);
    handle_move(a, x * a->cursor_scale, y * a->cursor_scale);
}

static void scroll_cb(GLFWwindow *w, double dx, double dy) { handle_scroll(app_of(w), dy); }

/* A scripted event, through the same handlers as the window's. */
static void replay(app *a, const marey_viewer_event *e)
{
    switch (e->kind) {
    case MAREY_VIEWER_KEY: handle_key(a, e->key); break;
    case MAREY_VIEWER_SCROLL: handle_scroll(a, e->y0); break;
    case MAREY_VIEWER_SCREENSHOT: a->pending_shot = e->path; break;
    case MAREY_VIEWER_DRAG: {
        int button = e->button ? GLFW_MOUSE_BUTTON_RIGHT : GLFW_MOUSE_BUTTON_LEFT;
        handle_move(a, e->x0, e->y0);
        handle_button(a, button, true);
        const int steps = 16;
        for (int i = 1; i <= steps; i++) {
            float u = (float)i / steps;
            handle_move(a, e->x0 + (e->x1 - e->x0) * u, e->y0 + (e->y1 - e->y0) * u);
        }
        handle_button(a, button, false);
        break;
    }
    }
}

/* ---- the heads-up display ------------------------------------------------------------------ */

static const char *const help_lines[] = {
    "MOUSE LEFT DRAG  ORBIT     RIGHT DRAG  PAN     WHEEL  ZOOM",
    "F  FRAME THE CLIP          TIMELINE DRAG  SCRUB",
    "SPACE  PLAY/PAUSE          LEFT/RIGHT  STEP A FRAME    HOME/END",
    "[ ]  SPEED *0.1 TO *4      R  LOOP",
    "C  NEXT CLIP               1-9  CLIP BY NUMBER",
    "S  STYLE (SHADED/INK/WIRE) K  SKELETON    G  GROUND AND SHADOWS",
    "L  SKINNING (LBS/DQS/GPU)  O  ONION SKIN  P  CHRONOPHOTOGRAPH",
    "TAB  CLIP LIST (CLICK ONE) M  MORPH WEIGHT SLIDERS (DRAG)",
    "N  NODE TREE (CLICK: CURVES) I  IK ON THE NODE  H  HELP  Q  QUIT",
};

_Static_assert(sizeof help_lines / sizeof help_lines[0] == HELP_LINE_COUNT, "the clip list sits below the help");

static const char *skinning_name(marey_view_skinning s)
{
    return s == MAREY_VIEW_SKIN_DQS ? "DQS" : s == MAREY_VIEW_SKIN_GPU ? "GPU" : "LBS";
}

/* ---- the selected node's curves ------------------------------------------------------------ */

/* A "nice" tick step (1, 2 or 5 times a power of ten) giving about `target` ticks, as
 * `marey plot` picks them (src/render/plot.c). */
static float nice_step(float range, int target)
{
    double raw = (double)range / target, mag = pow(10.0, floor(log10(raw))), norm = raw / mag;
    return (float)((norm < 1.5 ? 1 : norm < 3 ? 2 : norm < 7 ? 5 : 10) * mag);
}

static int tick_decimals(float step)
{
    int d = (int)-floor(log10((double)step) + 1e-9);
    return d < 0 ? 0 : d > 6 ? 6 : d;
}

/* Draws the text added to a->text since `from` in `color`, then drops it. */
static marey_result flush_text(app *a, uint32_t from, const float color[4])
{
    marey_result res = MAREY_OK;
    if (a->text.count > from)
        res = marey_render_lines(a->r, a->text.points + 6 * (size_t)from, a->text.count - from, color, TEXT_SCALE,
                                 false, a->error);
    a->text.count = from;
    return res;
}

/* The selected node's tracks in the current clip, drawn as `marey plot` draws them: one
 * value axis shared by every component, its range over the samples and the keys padded by
 * 6% (a flat range widened so it shows), ticks at 1, 2 or 5 times a power of ten with their
 * values, a faint grid and zero line, key dots, the legend of component names in their
 * palette colours, and the playhead. The panel sits right of the node tree above the
 * timeline and everything stays inside it. */
static marey_result draw_node_curves(app *a)
{
    marey_error *e = a->error;
    float w = (float)a->fb_w, h = (float)a->fb_h;
    /* `marey plot`'s palette (0x1f77b4, 0xd62728, ...), one colour per component */
    static const float palette[8][4] = {
        {0.12f, 0.47f, 0.71f, 1}, {0.84f, 0.15f, 0.16f, 1}, {0.17f, 0.63f, 0.17f, 1}, {1.00f, 0.50f, 0.05f, 1},
        {0.58f, 0.40f, 0.74f, 1}, {0.55f, 0.34f, 0.29f, 1}, {0.89f, 0.47f, 0.76f, 1}, {0.09f, 0.75f, 0.81f, 1}};
    static const float panel[4] = {0.10f, 0.11f, 0.13f, 0.85f}, grid[4] = {0.24f, 0.25f, 0.28f, 1};
    static const float zero_line[4] = {0.42f, 0.43f, 0.47f, 1}, axis[4] = {0.80f, 0.80f, 0.82f, 1};
    static const float white[4] = {0.96f, 0.96f, 0.96f, 1};
    static const char *const path_names[] = {"TRANS", "ROT", "SCALE"};
    static const char *const xyzw[] = {".X", ".Y", ".Z", ".W"};
    const marey_clip *c = a->view.clip;
    uint32_t joint = a->asset->nodes[a->selected].joint;
    enum { SAMPLES = 240, MAX_TRACKS = 3 };
    const marey_track *tracks[MAX_TRACKS];
    uint32_t nt = 0;
    for (uint32_t i = 0; i < c->track_count && nt < MAX_TRACKS; i++) {
        const marey_track *tr = &c->tracks[i];
        if (tr->joint == joint && tr->path < 3 && tr->curve.dim <= 4 && tr->curve.key_count) tracks[nt++] = tr;
    }
    /* The panel: right of the node tree, up to 560 × 220, above the timeline. */
    float rx0 = MARGIN + CLIP_PANEL_WIDTH + 8 + 12, rx1 = w - MARGIN;
    if (rx1 - rx0 > 560) rx0 = rx1 - 560;
    float ry1 = h - HUD_HEIGHT - 12, ry0 = ry1 - fminf(220, (ry1 - MARGIN) * 0.6f);
    if (rx1 - rx0 < 120 || ry1 - ry0 < 70) return MAREY_OK; /* no room for a readable plot */
    float box[6] = {rx0 + (ry1 - ry0) * 0.5f, (ry0 + ry1) * 0.5f, 0, rx1 - (ry1 - ry0) * 0.5f, (ry0 + ry1) * 0.5f, 0};
    if (box[3] < box[0]) box[3] = box[0];
    marey_result res = marey_render_lines(a->r, box, 1, panel, ry1 - ry0, false, e);
    uint32_t from = a->text.count;
    if (!nt) {
        mareyv_text(&a->text, "NO TRACKS IN THIS CLIP", rx0 + 8, (ry0 + ry1) * 0.5f - 5, TEXT_SCALE);
        return res == MAREY_OK ? flush_text(a, from, white) : res;
    }
    /* The legend, a row (or more) of coloured names across the top. */
    float lx = rx0 + 8, ly = ry0 + 6;
    uint32_t slot = 0;
    for (uint32_t j = 0; j < nt && res == MAREY_OK; j++) {
        for (uint32_t k = 0; k < tracks[j]->curve.dim && res == MAREY_OK; k++, slot++) {
            char name[16];
            snprintf(name, sizeof name, "%s%s", path_names[tracks[j]->path], tracks[j]->curve.dim > 1 ? xyzw[k] : "");
            float iw = 14 + mareyv_text_width(name, TEXT_SCALE) + 12;
            if (lx + iw > rx1 - 4 && lx > rx0 + 8) lx = rx0 + 8, ly += LINE_HEIGHT;
            float swatch[6] = {lx, ly + 5, 0, lx + 10, ly + 5, 0};
            res = marey_render_lines(a->r, swatch, 1, palette[slot % 8], 3, false, e);
            mareyv_text(&a->text, name, lx + 14, ly, TEXT_SCALE);
            if (res == MAREY_OK) res = flush_text(a, from, palette[slot % 8]);
            lx += iw;
        }
    }
    /* The value range over the samples and the keys, padded as `marey plot` pads it. */
    float lo = INFINITY, hi = -INFINITY, v[4];
    for (uint32_t j = 0; j < nt; j++) {
        const marey_curve *cv = &tracks[j]->curve;
        for (int s = 0; s <= SAMPLES; s++) {
            marey_curve_eval(cv, a->duration * (float)s / SAMPLES, NULL, v, NULL);
            for (uint32_t k = 0; k < cv->dim; k++) lo = fminf(lo, v[k]), hi = fmaxf(hi, v[k]);
        }
        for (uint32_t i = 0; i < cv->key_count; i++)
            if (cv->times[i] >= 0 && cv->times[i] <= a->duration)
                for (uint32_t k = 0; k < cv->dim; k++)
                    lo = fminf(lo, cv->values[i * cv->dim + k]), hi = fmaxf(hi, cv->values[i * cv->dim + k]);
    }
    if (!(lo <= hi)) lo = -1, hi = 1;
    if (hi - lo <= 1e-6f * (fabsf(lo) + fabsf(hi)) || hi == lo) {
        float d = fabsf(lo) > 0 ? 0.5f * fabsf(lo) : 1.0f;
        lo -= d, hi += d;
    } else {
        float pad = 0.06f * (hi - lo);
        lo -= pad, hi += pad;
    }
    /* The plot area: room on the left for the widest value label, below for the times. */
    float py0 = ly + LINE_HEIGHT + 6, py1 = ry1 - 8 - 10 - 6;
    int vticks = (int)((py1 - py0) / 20) > 3 ? (int)((py1 - py0) / 20) : 3;
    float vs = nice_step(hi - lo, vticks);
    int vd = tick_decimals(vs);
    char label[32];
    float label_w = 0;
    /* the ticks by index, not by adding steps, so they stay on the grid and end */
    for (int i = 0, i0 = (int)ceilf(lo / vs); i < 64 && (float)(i0 + i) * vs <= hi + 1e-4f * vs; i++) {
        float t = (float)(i0 + i) * vs;
        snprintf(label, sizeof label, "%.*f", vd, fabsf(t) < 1e-4f * vs ? 0.0 : (double)t);
        label_w = fmaxf(label_w, mareyv_text_width(label, TEXT_SCALE));
    }
    float px0 = rx0 + 8 + label_w + 8, px1 = rx1 - 10;
    if (px1 - px0 < 40 || py1 - py0 < 24) return res == MAREY_OK ? flush_text(a, from, white) : res;
#define PX(t) (px0 + (px1 - px0) * (t) / a->duration)
#define PY(y) (py1 - (py1 - py0) * ((y) - lo) / (hi - lo))
    /* grid lines and ticks, with their values */
    for (int i = 0, i0 = (int)ceilf(lo / vs); i < 64 && (float)(i0 + i) * vs <= hi + 1e-4f * vs && res == MAREY_OK;
         i++) {
        float t = (float)(i0 + i) * vs, y = PY(t), tv = fabsf(t) < 1e-4f * vs ? 0.0f : t;
        float g[12] = {px0, y, 0, px1, y, 0, px0 - 4, y, 0, px0, y, 0};
        res = marey_render_lines(a->r, g, 1, tv == 0 ? zero_line : grid, 1, false, e);
        if (res == MAREY_OK) res = marey_render_lines(a->r, g + 6, 1, axis, 1, false, e);
        snprintf(label, sizeof label, "%.*f", vd, (double)tv);
        mareyv_text(&a->text, label, px0 - 6 - mareyv_text_width(label, TEXT_SCALE), y - 5, TEXT_SCALE);
    }
    int tticks = (int)((px1 - px0) / 70) > 2 ? (int)((px1 - px0) / 70) : 2;
    float ts = nice_step(a->duration, tticks);
    int td = tick_decimals(ts);
    for (int i = 0; i < 64 && (float)i * ts <= a->duration + 1e-4f * ts && res == MAREY_OK; i++) {
        float t = (float)i * ts, x = PX(t);
        float g[12] = {x, py0, 0, x, py1, 0, x, py1, 0, x, py1 + 4, 0};
        res = marey_render_lines(a->r, g, 1, grid, 1, false, e);
        if (res == MAREY_OK) res = marey_render_lines(a->r, g + 6, 1, axis, 1, false, e);
        snprintf(label, sizeof label, "%.*f", td, (double)t);
        float tw = mareyv_text_width(label, TEXT_SCALE), tx = x - tw * 0.5f;
        if (tx + tw > rx1 - 4) tx = rx1 - 4 - tw;
        mareyv_text(&a->text, label, tx, py1 + 7, TEXT_SCALE);
    }
    float frame[24] = {px0, py0, 0, px1, py0, 0, px1, py0, 0, px1, py1, 0,
                       px1, py1, 0, px0, py1, 0, px0, py1, 0, px0, py0, 0};
    if (res == MAREY_OK) res = marey_render_lines(a->r, frame, 4, axis, 1, false, e);
    if (res == MAREY_OK) res = flush_text(a, from, white);
    /* the components, then their keys as dots ringed in the component's colour */
    float poly[SAMPLES * 6];
    slot = 0;
    for (uint32_t j = 0; j < nt && res == MAREY_OK; j++) {
        const marey_curve *cv = &tracks[j]->curve;
        for (uint32_t k = 0; k < cv->dim && res == MAREY_OK; k++, slot++) {
            float prev[2] = {0, 0};
            for (int s = 0; s <= SAMPLES; s++) {
                float t = a->duration * (float)s / SAMPLES;
                marey_curve_eval(cv, t, NULL, v, NULL);
                if (s) {
                    float *q = poly + 6 * (s - 1);
                    q[0] = prev[0], q[1] = prev[1], q[2] = 0, q[3] = PX(t), q[4] = PY(v[k]), q[5] = 0;
                }
                prev[0] = PX(t), prev[1] = PY(v[k]);
            }
            res = marey_render_lines(a->r, poly, SAMPLES, palette[slot % 8], 2, false, e);
            for (uint32_t i = 0; i < cv->key_count && res == MAREY_OK; i++) {
                if (cv->times[i] < 0 || cv->times[i] > a->duration) continue;
                float dot[3] = {PX(cv->times[i]), PY(cv->values[i * cv->dim + k]), 0};
                res = marey_render_points(a->r, dot, 1, palette[slot % 8], 7, false, e);
                if (res == MAREY_OK) res = marey_render_points(a->r, dot, 1, white, 3, false, e);
            }
        }
    }
    float head[6] = {PX(a->t), py0, 0, PX(a->t), py1, 0};
    if (res == MAREY_OK) res = marey_render_lines(a->r, head, 1, white, 1.5f, false, e);
#undef PX
#undef PY
    return res;
}

static marey_result draw_hud(app *a)
{
    marey_error *e = a->error;
    float w = (float)a->fb_w, h = (float)a->fb_h;
    a->text.count = 0;
    /* The timeline: a track, the part played and the playhead. */
    float ty = h - 32, x0 = MARGIN, x1 = w - MARGIN;
    float u = a->duration > 0 ? a->t / a->duration : 0;
    static const float panel[4] = {0.10f, 0.11f, 0.13f, 0.78f}, track[4] = {0.35f, 0.36f, 0.40f, 1};
    static const float played[4] = {0.95f, 0.55f, 0.15f, 1}, white[4] = {0.96f, 0.96f, 0.96f, 1};
    float band[6] = {0, h - HUD_HEIGHT * 0.5f, 0, w, h - HUD_HEIGHT * 0.5f, 0};
    marey_result res = marey_render_lines(a->r, band, 1, panel, HUD_HEIGHT, false, e);
    float seg[6] = {x0, ty, 0, x1, ty, 0};
    if (res == MAREY_OK) res = marey_render_lines(a->r, seg, 1, track, 6, false, e);
    seg[3] = x0 + (x1 - x0) * u;
    if (res == MAREY_OK && u > 0) res = marey_render_lines(a->r, seg, 1, played, 6, false, e);
    float head[6] = {seg[3], ty - 8, 0, seg[3], ty + 8, 0};
    if (res == MAREY_OK) res = marey_render_lines(a->r, head, 1, white, 3, false, e);
    /* The status line. */
    snprintf(a->status, sizeof a->status, "%s  %.2f/%.2f S  FRAME %d  *%g%s%s  %.0f FPS  %s  %s%s%s",
             clip_name(a), (double)a->t, (double)a->duration, (int)lroundf(a->t * FRAME_RATE),
             (double)speeds[a->speed], a->playing ? "" : "  PAUSED", a->loop ? "  LOOP" : "", a->fps,
             a->asset ? skinning_name(a->skinning) : "", marey_render_style_name(a->style),
             a->onion ? "  ONION" : "", a->chrono ? "  CHRONO" : "");
    mareyv_text(&a->text, a->status, MARGIN, h - 16, TEXT_SCALE);
    const char *hint = "H  HELP";
    float hint_x = w - MARGIN - mareyv_text_width(hint, TEXT_SCALE);
    if (hint_x > MARGIN + mareyv_text_width(a->status, TEXT_SCALE) + 16)
        mareyv_text(&a->text, hint, hint_x, h - 16, TEXT_SCALE);
    if (a->help) {
        size_t n = sizeof help_lines / sizeof help_lines[0];
        float lh = 14, bw = 0;
        for (size_t i = 0; i < n; i++) {
            float tw = mareyv_text_width(help_lines[i], TEXT_SCALE);
            if (tw > bw) bw = tw;
        }
        float by0 = MARGIN, bh = lh * (float)n + 12;
        float box[6] = {MARGIN - 8, by0 + bh * 0.5f, 0, MARGIN + bw + 8, by0 + bh * 0.5f, 0};
        /* A line reaches half its width past its ends: shorten it by that much. */
        box[0] += bh * 0.5f, box[3] -= bh * 0.5f;
        if (box[3] < box[0]) box[3] = box[0];
        if (res == MAREY_OK) res = marey_render_lines(a->r, box, 1, panel, bh, false, e);
        for (size_t i = 0; i < n; i++) mareyv_text(&a->text, help_lines[i], MARGIN, by0 + 8 + lh * (float)i, TEXT_SCALE);
    }
    if (a->reload_error[0] && res == MAREY_OK) {
        /* The failed reload, on a red band above the timeline, until a reload succeeds. */
        static const float alarm[4] = {0.62f, 0.10f, 0.08f, 0.88f};
        float y = h - HUD_HEIGHT - 10;
        float bar[6] = {0, y, 0, w, y, 0};
        res = marey_render_lines(a->r, bar, 1, alarm, 20, false, e);
        mareyv_text(&a->text, a->reload_error, MARGIN, y - 5, TEXT_SCALE);
    }
    if (a->ik.open && a->ik.robot && res == MAREY_OK) {
        /* The chain's joint values against their limits, at the top right. */
        const marey_ik_problem *p = &a->ik.problem;
        float lh = 14, pw = 34 * MAREYV_GLYPH_ADVANCE * TEXT_SCALE, x = w - MARGIN - pw;
        float ph = lh * (float)p->joint_count + 12, py = MARGIN - 6 + ph * 0.5f;
        /* a dark panel under the text (a line reaches half its width past its ends) */
        float box[6] = {x - 8 + ph * 0.5f, py, 0, x + pw + 8 - ph * 0.5f, py, 0};
        if (box[3] < box[0]) box[3] = box[0];
        res = marey_render_lines(a->r, box, 1, panel, ph, false, e);
        for (uint32_t i = 0; i < p->joint_count; i++) {
            const marey_ik_joint *j = &p->joints[i];
            bool prismatic = j->type == MAREY_IK_JOINT_PRISMATIC;
            double k = prismatic ? 1.0 : 57.29577951308232; /* radians to degrees */
            char line[96];
            if (j->bounded)
                snprintf(line, sizeof line, "%-12.12s %7.1f [%.0f %.0f]", a->ik.robot->joints[p->source[i]].name,
                         a->ik.q[i] * k, j->lower * k, j->upper * k);
            else
                snprintf(line, sizeof line, "%-12.12s %7.1f", a->ik.robot->joints[p->source[i]].name, a->ik.q[i] * k);
            mareyv_text(&a->text, line, x, MARGIN + lh * (float)i, TEXT_SCALE);
        }
    }
    if (a->clip_panel && clip_panel_count(a) && res == MAREY_OK) {
        /* The clip list: number, name and length; the current clip on a lighter band. */
        uint32_t n = clip_panel_count(a);
        float top = clip_panel_top(a), ph = LINE_HEIGHT * (float)n + 12;
        float box[6] = {MARGIN - 8 + ph * 0.5f, top + ph * 0.5f, 0, MARGIN + CLIP_PANEL_WIDTH + 8 - ph * 0.5f,
                        top + ph * 0.5f, 0};
        if (box[3] < box[0]) box[3] = box[0];
        res = marey_render_lines(a->r, box, 1, panel, ph, false, e);
        static const float current[4] = {0.95f, 0.55f, 0.15f, 0.55f};
        float cy = top + 6 + LINE_HEIGHT * ((float)a->clip + 0.5f) - 1;
        float mark[6] = {MARGIN - 4 + 6, cy, 0, MARGIN + CLIP_PANEL_WIDTH + 4 - 6, cy, 0};
        if (res == MAREY_OK && a->clip < n) res = marey_render_lines(a->r, mark, 1, current, 12, false, e);
        for (uint32_t i = 0; i < n; i++) {
            const marey_clip *c = &a->asset->clips[i];
            char line[96];
            snprintf(line, sizeof line, "%2u  %-18.18s %6.2f S", i + 1, c->name && *c->name ? c->name : "unnamed",
                     (double)c->duration);
            mareyv_text(&a->text, line, MARGIN, top + 6 + LINE_HEIGHT * (float)i + 2, TEXT_SCALE);
        }
    }
    if (a->node_panel && a->asset && res == MAREY_OK) {
        /* The node tree: names indented by depth, the selected node marked. */
        uint32_t n = node_panel_rows(a);
        float top = node_panel_top(a), ph = LINE_HEIGHT * (float)(n ? n : 1) + 12;
        float box[6] = {MARGIN - 8 + ph * 0.5f, top + ph * 0.5f, 0, MARGIN + CLIP_PANEL_WIDTH + 8 - ph * 0.5f,
                        top + ph * 0.5f, 0};
        if (box[3] < box[0]) box[3] = box[0];
        res = marey_render_lines(a->r, box, 1, panel, ph, false, e);
        static const float mark_color[4] = {0.95f, 0.55f, 0.15f, 0.55f};
        if (res == MAREY_OK && a->selected >= 0 && (uint32_t)a->selected < n) {
            float cy = top + 6 + LINE_HEIGHT * ((float)a->selected + 0.5f) - 1;
            float mark[6] = {MARGIN + 2, cy, 0, MARGIN + CLIP_PANEL_WIDTH - 2, cy, 0};
            res = marey_render_lines(a->r, mark, 1, mark_color, 12, false, e);
        }
        for (uint32_t i = 0; i < n; i++) {
            uint32_t d = node_depth(a->asset, i);
            char line[96];
            snprintf(line, sizeof line, "%*s%s", (int)(d < 12 ? d : 12), "",
                     a->asset->nodes[i].name ? a->asset->nodes[i].name : "unnamed");
            line[29] = '\0';
            mareyv_text(&a->text, line, MARGIN, top + 6 + LINE_HEIGHT * (float)i + 2, TEXT_SCALE);
        }
    }
    if (a->node_panel && a->selected >= 0 && a->view.clip && a->duration > 0 && res == MAREY_OK)
        res = draw_node_curves(a);
    if (a->morph_panel && res == MAREY_OK) {
        /* One slider per morph weight (every mesh's, in node order): the track, the value
         * (pinned ones orange), its number and value. */
        uint32_t n = morph_count(a);
        float sx0 = slider_x0(a), lx = sx0 - 12 * MAREYV_GLYPH_ADVANCE * TEXT_SCALE;
        float ph = LINE_HEIGHT * (float)(n ? n : 1) + 12, top = MARGIN;
        float box[6] = {lx - 8 + ph * 0.5f, top + ph * 0.5f, 0, sx0 + SLIDER_WIDTH + 8 - ph * 0.5f, top + ph * 0.5f, 0};
        if (box[3] < box[0]) box[3] = box[0];
        res = marey_render_lines(a->r, box, 1, panel, ph, false, e);
        if (!n) mareyv_text(&a->text, "NO MORPH TARGETS", lx, top + 8, TEXT_SCALE);
        for (uint32_t k = 0; k < n && res == MAREY_OK; k++) {
            float wv = a->view.player.morph.weights[k], y = slider_y(k);
            float wu = wv < 0 ? 0 : wv > 1 ? 1 : wv;
            float slider[6] = {sx0, y, 0, sx0 + SLIDER_WIDTH, y, 0};
            res = marey_render_lines(a->r, slider, 1, track, 4, false, e);
            slider[3] = sx0 + SLIDER_WIDTH * wu;
            if (res == MAREY_OK && wu > 0)
                res = marey_render_lines(a->r, slider, 1, a->pinned[k] >= 0 ? played : white, 4, false, e);
            char line[32];
            snprintf(line, sizeof line, "W%-2u %5.2f", k + 1, (double)wv);
            mareyv_text(&a->text, line, lx, y - 5, TEXT_SCALE);
        }
    }
    if (a->text.failed) return fail(e, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    if (res == MAREY_OK)
        res = marey_render_lines(a->r, a->text.points, a->text.count, white, TEXT_SCALE, false, e);
    return res;
}

/* ---- a frame ------------------------------------------------------------------------------- */

static marey_result draw_asset(app *a)
{
    marey_error *e = a->error;
    marey_view *v = &a->view;
    marey_camera cam = current_camera(a);
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.style = a->style;
    fs.ground_height = a->ground;
    fs.no_ground = a->no_ground;
    marey_result res = marey_render_begin(a->r, &cam, &fs, e);
    static const float before[4] = {0.35f, 0.45f, 0.95f, 1}, after[4] = {0.35f, 0.85f, 0.45f, 1};
    if (res == MAREY_OK && a->chrono && a->duration > 0) {
        /* A chronophotograph in place: eight poses over the clip, the older fainter. */
        const int n = 8;
        for (int i = 0; i < n && res == MAREY_OK; i++) {
            marey_view_pose(v, a->duration * (float)i / (float)(n - 1), NULL);
            res = marey_view_draw(v, a->r, 0.25f + 0.5f * (float)i / (float)(n - 1), NULL, false, e);
        }
    }
    if (res == MAREY_OK && a->onion) {
        /* Ghosts two and four frames before and after, as `marey render --onion 2`. */
        for (int k = 2; k >= 1 && res == MAREY_OK; k--) {
            float fade = 0.35f * (float)(2 - k + 1) / 3.0f;
            for (int side = -1; side <= 1 && res == MAREY_OK; side += 2) {
                float tk = a->t + (float)(side * k * 3) / FRAME_RATE;
                if (tk < 0 || tk > a->duration) continue;
                marey_view_pose(v, tk, NULL);
                res = marey_view_draw(v, a->r, fade, side < 0 ? before : after, false, e);
            }
        }
    }
    if (res == MAREY_OK && a->ik.open && a->ik.robot) mareyv_ik_apply(&a->ik, v); /* the arm as IK left it */
    else if (res == MAREY_OK) res = marey_view_pose(v, a->t, e);
    if (res == MAREY_OK && a->ik.open && !a->ik.robot) {
        /* the picked chain reaches for its target on top of the clip */
        if (v->skip_cpu_skinning) v->skip_cpu_skinning = false, mareyv_ik_apply(&a->ik, v), v->skip_cpu_skinning = true;
        else mareyv_ik_apply(&a->ik, v);
    }
    bool pinned = false;
    for (uint32_t k = 0; res == MAREY_OK && a->morph_panel && k < morph_count(a); k++)
        if (a->pinned[k] >= 0) v->player.morph.weights[k] = a->pinned[k], pinned = true;
    if (pinned) res = marey_view_pose_current(v, e); /* morph and skin again with the pins */
    if (res == MAREY_OK) res = marey_view_draw(v, a->r, 1.0f, NULL, !a->no_ground, e);
    if (res == MAREY_OK && (a->skeleton || !v->draw_count)) res = marey_view_draw_skeleton(v, a->r, 1.0f, e);
    if (res == MAREY_OK && a->ik.open) {
        /* The target: a red dot, and a line to it from the tip. */
        static const float target_color[4] = {0.90f, 0.12f, 0.10f, 1}, reach[4] = {0.90f, 0.12f, 0.10f, 0.6f};
        marey_vec3 tip = mareyv_ik_tip(&a->ik, v);
        float seg[6] = {tip.x, tip.y, tip.z, a->ik.target.x, a->ik.target.y, a->ik.target.z};
        res = marey_render_lines(a->r, seg, 1, reach, 2, true, e);
        if (res == MAREY_OK) res = marey_render_points(a->r, seg + 3, 1, target_color, 14, true, e);
    }
    if (res == MAREY_OK) res = marey_render_overlay_begin(a->r, e);
    return res;
}

/* A curve file: every component of every curve over [t0, t0 + duration], framed with
 * a margin, zero and the key times as faint lines, keys as dots, the values at the
 * playhead as bigger dots, and each curve's name in its colour. */
static marey_result draw_curves(app *a)
{
    marey_error *e = a->error;
    marey_camera cam;
    memset(&cam, 0, sizeof cam);
    cam.eye = marey_vec3_make(0, 0, 1);
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.no_ground = true;
    marey_result res = marey_render_begin(a->r, &cam, &fs, e);
    if (res == MAREY_OK) res = marey_render_overlay_begin(a->r, e);
    const marey_curve_set *cs = a->curves;
    float w = (float)a->fb_w, h = (float)a->fb_h;
    float px0 = 60, px1 = w - 30, py0 = 40, py1 = h - HUD_HEIGHT - 30;
    enum { SAMPLES = 400 };
    /* the value range over the plotted time */
    float lo = INFINITY, hi = -INFINITY, v[64];
    for (uint32_t c = 0; c < cs->count; c++) {
        uint32_t dim = cs->curves[c].curve.dim < 64 ? cs->curves[c].curve.dim : 64;
        for (int i = 0; i <= SAMPLES; i++) {
            marey_curve_eval(&cs->curves[c].curve, a->t0 + a->duration * (float)i / SAMPLES, NULL, v, NULL);
            for (uint32_t k = 0; k < dim; k++) lo = fminf(lo, v[k]), hi = fmaxf(hi, v[k]);
        }
    }
    if (!(hi > lo)) lo -= 1, hi += 1;
    float pad = 0.08f * (hi - lo);
    lo -= pad, hi += pad;
#define PX(t) (px0 + (px1 - px0) * ((t) - a->t0) / a->duration)
#define PY(y) (py1 - (py1 - py0) * ((y) - lo) / (hi - lo))
    static const float axis[4] = {0.45f, 0.46f, 0.50f, 1}, faint[4] = {0.70f, 0.71f, 0.74f, 1};
    static const float colors[6][4] = {{0.85f, 0.20f, 0.15f, 1}, {0.15f, 0.40f, 0.85f, 1}, {0.20f, 0.62f, 0.25f, 1},
                                       {0.60f, 0.25f, 0.70f, 1}, {0.90f, 0.55f, 0.10f, 1}, {0.10f, 0.60f, 0.65f, 1}};
    float frame[24] = {px0, py0, 0, px1, py0, 0, px1, py0, 0, px1, py1, 0,
                       px1, py1, 0, px0, py1, 0, px0, py1, 0, px0, py0, 0};
    if (res == MAREY_OK) res = marey_render_lines(a->r, frame, 4, axis, 1.5f, false, e);
    if (res == MAREY_OK && lo < 0 && hi > 0) {
        float zero[6] = {px0, PY(0), 0, px1, PY(0), 0};
        res = marey_render_lines(a->r, zero, 1, faint, 1, false, e);
    }
    float poly[SAMPLES * 6];
    for (uint32_t c = 0; c < cs->count && res == MAREY_OK; c++) {
        const marey_curve *cv = &cs->curves[c].curve;
        uint32_t dim = cv->dim < 64 ? cv->dim : 64;
        const float *col = colors[c % 6];
        for (uint32_t k = 0; k < dim && res == MAREY_OK; k++) {
            float prev[2] = {0, 0};
            for (int i = 0; i <= SAMPLES; i++) {
                float t = a->t0 + a->duration * (float)i / SAMPLES;
                marey_curve_eval(cv, t, NULL, v, NULL);
                float x = PX(t), y = PY(v[k]);
                if (i) {
                    float *q = poly + 6 * (i - 1);
                    q[0] = prev[0], q[1] = prev[1], q[2] = 0, q[3] = x, q[4] = y, q[5] = 0;
                }
                prev[0] = x, prev[1] = y;
            }
            res = marey_render_lines(a->r, poly, SAMPLES, col, 2, false, e);
            /* keys */
            for (uint32_t i = 0; i < cv->key_count && res == MAREY_OK; i++) {
                float kt = cv->times[i];
                if (kt < a->t0 || kt > a->t0 + a->duration) continue;
                float dot[3] = {PX(kt), PY(cv->values[i * cv->dim + k]), 0};
                res = marey_render_points(a->r, dot, 1, col, 7, false, e);
            }
            marey_curve_eval(cv, a->t0 + a->t, NULL, v, NULL);
            float now[3] = {PX(a->t0 + a->t), PY(v[k]), 0};
            if (res == MAREY_OK) res = marey_render_points(a->r, now, 1, col, 11, false, e);
        }
        char label[96];
        snprintf(label, sizeof label, "%s", cs->curves[c].name ? cs->curves[c].name : "curve");
        mareyv_text(&a->text, label, px0 + 8, py0 + 8 + LINE_HEIGHT * (float)c, TEXT_SCALE);
        if (res == MAREY_OK && a->text.count) {
            res = marey_render_lines(a->r, a->text.points, a->text.count, col, TEXT_SCALE, false, e);
            a->text.count = 0;
        }
    }
    float head[6] = {PX(a->t0 + a->t), py0, 0, PX(a->t0 + a->t), py1, 0};
    if (res == MAREY_OK) res = marey_render_lines(a->r, head, 1, axis, 1.5f, false, e);
    char range[96];
    snprintf(range, sizeof range, "%.2f", (double)hi);
    mareyv_text(&a->text, range, 8, py0, TEXT_SCALE);
    snprintf(range, sizeof range, "%.2f", (double)lo);
    mareyv_text(&a->text, range, 8, py1 - 10, TEXT_SCALE);
    snprintf(range, sizeof range, "%.2f S", (double)(a->t0 + a->duration));
    mareyv_text(&a->text, range, px1 - mareyv_text_width(range, TEXT_SCALE), py1 + 8, TEXT_SCALE);
    snprintf(range, sizeof range, "%.2f S", (double)a->t0);
    mareyv_text(&a->text, range, px0, py1 + 8, TEXT_SCALE);
    static const float ink[4] = {0.15f, 0.15f, 0.17f, 1};
    if (res == MAREY_OK) res = marey_render_lines(a->r, a->text.points, a->text.count, ink, TEXT_SCALE, false, e);
    a->text.count = 0;
#undef PX
#undef PY
    return res;
}

static marey_result draw_frame(app *a, uint8_t *rgba)
{
    marey_result res;
    if (a->curves) {
        res = draw_curves(a);
    } else if (a->asset) {
        res = draw_asset(a);
    } else {
        marey_demo_frame_options fo;
        memset(&fo, 0, sizeof fo);
        fo.style = a->style;
        fo.skeleton = a->skeleton;
        res = marey_demo_render_frame(a->demo, a->r, a->t, &fo, a->demo_rgba, a->error);
        if (res == MAREY_OK) res = marey_render_overlay_begin(a->r, a->error);
    }
    if (res == MAREY_OK) res = draw_hud(a);
    marey_result end = marey_render_end(a->r, rgba, res == MAREY_OK ? a->error : NULL);
    return res != MAREY_OK ? res : end;
}

static marey_result screenshot(app *a, const char *path)
{
    size_t bytes = (size_t)a->fb_w * a->fb_h * 4;
    uint8_t *img = marey_alloc(NULL, bytes);
    if (!img) return fail(a->error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    /* The frame is drawn again into the back buffer and read before it is shown. */
    marey_result res = draw_frame(a, img);
    if (res == MAREY_OK) res = marey_image_write_png(path, img, a->fb_w, a->fb_h, a->error);
    marey_free(NULL, img, bytes);
    if (res == MAREY_OK) {
        marey_camera c = current_camera(a);
        char msg[512];
        snprintf(msg, sizeof msg, "wrote %s (%ux%u, clip %s, t=%.4f s, frame %d, eye=%.6g,%.6g,%.6g, target=%.6g,%.6g,%.6g)",
                 path, a->fb_w, a->fb_h, clip_name(a), (double)a->t, (int)lroundf(a->t * FRAME_RATE), (double)c.eye.x,
                 (double)c.eye.y, (double)c.eye.z, (double)c.target.x, (double)c.target.y,
                 (double)c.target.z);
        log_line(a, msg);
    }
    return res;
}

/* ---- the window ---------------------------------------------------------------------------- */

static char glfw_message[256];

static void glfw_error(int code, const char *description)
{
    snprintf(glfw_message, sizeof glfw_message, "%s", description ? description : "unknown error");
}

static GLFWwindow *open_window(const marey_viewer_options *o, uint32_t w, uint32_t h)
{
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_ES_API);
    glfwWindowHint(GLFW_CONTEXT_CREATION_API, GLFW_EGL_CONTEXT_API);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 0);
    /* No depth, stencil or multisampling of its own: the renderer draws into its own 4×
     * multisampled target and copies the resolved picture into the window. */
    glfwWindowHint(GLFW_DEPTH_BITS, 0);
    glfwWindowHint(GLFW_STENCIL_BITS, 0);
    glfwWindowHint(GLFW_SAMPLES, 0);
    const char *title = o->title ? o->title : "marey view";
    return glfwCreateWindow((int)w, (int)h, title, NULL, NULL);
}

static void update_size(app *a)
{
    int fw = 0, fh = 0, ww = 0, wh = 0;
    glfwGetFramebufferSize(a->window, &fw, &fh);
    glfwGetWindowSize(a->window, &ww, &wh);
    if (fw <= 0 || fh <= 0) return; /* minimised */
    a->cursor_scale = ww > 0 ? (float)fw / (float)ww : 1.0f;
    if ((uint32_t)fw == a->fb_w && (uint32_t)fh == a->fb_h) return;
    size_t old = (size_t)a->fb_w * a->fb_h * 4;
    if (marey_renderer_resize(a->r, (uint32_t)fw, (uint32_t)fh, NULL) != MAREY_OK) return;
    if (a->demo) {
        uint8_t *p = marey_realloc(NULL, a->demo_rgba, old, (size_t)fw * (size_t)fh * 4);
        if (!p) {
            marey_renderer_resize(a->r, a->fb_w, a->fb_h, NULL);
            return;
        }
        a->demo_rgba = p;
    }
    a->fb_w = (uint32_t)fw;
    a->fb_h = (uint32_t)fh;
}

/* The watched file's modification time and size, or false when it cannot be read. */
static bool file_stamp(const char *path, struct stat *st) { return stat(path, st) == 0; }

static bool same_stamp(const struct stat *x, const struct stat *y)
{
    return x->st_size == y->st_size && x->st_mtim.tv_sec == y->st_mtim.tv_sec &&
           x->st_mtim.tv_nsec == y->st_mtim.tv_nsec;
}

/* Polled four times a second: a changed file is loaded again. A failure (a half-written
 * export, a broken file) keeps everything as it was and says why in the status line; the
 * next change tries again. The clip, the time and the camera carry over. */
static void poll_reload(app *a, double now)
{
    const marey_viewer_options *o = a->o;
    if (!o->watch || !o->reload || !a->asset || now < a->next_poll) return;
    a->next_poll = now + 0.25;
    struct stat st;
    if (!file_stamp(o->watch, &st) || same_stamp(&st, &a->stamp)) return;
    a->stamp = st;
    marey_error e = {0};
    marey_asset *fresh = NULL;
    marey_result res = o->reload(o->watch, &fresh, &e, o->reload_user);
    char msg[2 * sizeof a->reload_error + 64];
    if (res == MAREY_OK) {
        marey_asset *old = a->asset;
        uint32_t clip = a->clip;
        if (a->view_open) marey_view_close(&a->view);
        a->view_open = false;
        a->asset = fresh;
        a->clip = clip < fresh->clip_count ? clip : 0;
        marey_error *keep = a->error;
        a->error = &e;
        res = open_view(a);
        a->error = keep;
        if (res == MAREY_OK) {
            if (a->ik.open && !a->ik.robot) mareyv_ik_close(&a->ik); /* it solved the old skeleton */
            a->selected = -1;
            if (a->owned) marey_asset_free(a->owned);
            a->owned = fresh;
            (void)old;
            a->reload_error[0] = '\0';
            snprintf(msg, sizeof msg, "reloaded %s", o->watch);
            log_line(a, msg);
            return;
        }
        /* Loaded but not viewable: back to the last good asset. */
        a->asset = old;
        a->clip = clip;
        marey_asset_free(fresh);
        a->error = &e;
        marey_result back = open_view(a);
        a->error = keep;
        if (back != MAREY_OK) a->failure = back;
    }
    char text[MAREY_ERROR_MESSAGE_MAX + 32];
    marey_error_format(&e, text, sizeof text);
    snprintf(a->reload_error, sizeof a->reload_error, "reload failed: %s", text);
    snprintf(msg, sizeof msg, "%s: %s (keeping the last good state)", o->watch, a->reload_error);
    log_line(a, msg);
}

static marey_result run_loop(app *a)
{
    const marey_viewer_options *o = a->o;
    uint32_t next_event = 0;
    double start = glfwGetTime(), last = start;
    a->first_frame = start;
    double fps_t0 = start;
    uint32_t fps_frames = 0;
    marey_result res = MAREY_OK;
    while (res == MAREY_OK && !glfwWindowShouldClose(a->window)) {
        glfwPollEvents();
        update_size(a);
        double now = glfwGetTime(), elapsed = now - start;
        poll_reload(a, now);
        if (a->playing && a->duration > 0) {
            float t = a->t + (float)(now - last) * speeds[a->speed];
            if (t > a->duration) t = a->loop ? fmodf(t, a->duration) : a->duration;
            if (!a->loop && t >= a->duration) a->playing = false;
            a->t = t;
        }
        last = now;
        bool ending = o->exit_after > 0 && elapsed >= o->exit_after;
        const marey_viewer_script *s = o->script;
        while (s && next_event < s->count && (s->events[next_event].at <= elapsed || ending)) {
            replay(a, &s->events[next_event++]);
            if (a->pending_shot) {
                res = screenshot(a, a->pending_shot);
                a->pending_shot = NULL;
                if (res != MAREY_OK) return res;
            }
        }
        if (a->failure != MAREY_OK) return a->failure;
        if (ending) {
            if (o->screenshot) res = screenshot(a, o->screenshot);
            break;
        }
        res = draw_frame(a, NULL);
        if (res != MAREY_OK) break;
        glfwSwapBuffers(a->window);
        a->frames++;
        fps_frames++;
        a->last_frame = glfwGetTime();
        if (a->last_frame - fps_t0 >= 0.5) {
            a->fps = fps_frames / (a->last_frame - fps_t0);
            fps_t0 = a->last_frame;
            fps_frames = 0;
        }
    }
    if (res == MAREY_OK && !(o->exit_after > 0) && o->screenshot) {
        /* Closed by the user: the last frame is still in the back buffer's place. */
        res = screenshot(a, o->screenshot);
    }
    return res;
}

marey_result marey_viewer_run(marey_asset *asset, const marey_viewer_options *options,
                              marey_viewer_stats *stats, marey_error *error)
{
    static const marey_viewer_options defaults;
    const marey_viewer_options *o = options ? options : &defaults;
    if (stats) memset(stats, 0, sizeof *stats);
    app *a = marey_alloc(NULL, sizeof *a);
    if (!a) return fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    memset(a, 0, sizeof *a);
    a->o = o;
    a->error = error;
    a->asset = asset;
    a->skinning = o->skinning;
    a->style = o->style;
    a->speed = 3; /* ×1 */
    a->loop = true;
    a->playing = true;
    a->cursor_scale = 1;
    a->morph_drag = -1;
    a->selected = -1;
    for (int k = 0; k < MORPH_MAX; k++) a->pinned[k] = -1;
    uint32_t w = o->width ? o->width : 1280, h = o->height ? o->height : 720;
    marey_result res = MAREY_OK;
    /* Everything that can fail on the input is done before a window opens. */
    if (asset) {
        a->clip = 0;
        if (o->clip && asset->clip_count) {
            marey_view probe;
            res = marey_view_open(&probe, asset, o->clip, MAREY_VIEW_SKIN_LBS, error);
            if (res == MAREY_OK) {
                a->clip = (uint32_t)(probe.clip - asset->clips);
                marey_view_close(&probe);
            }
        }
    } else if (o->curves && o->curves->count) {
        /* The keys' time range, and as far again past it to show the extrapolation. */
        a->curves = o->curves;
        float t0 = INFINITY, t1 = -INFINITY;
        for (uint32_t c = 0; c < o->curves->count; c++) {
            const marey_curve *cv = &o->curves->curves[c].curve;
            t0 = fminf(t0, cv->times[0]);
            t1 = fmaxf(t1, cv->times[cv->key_count - 1]);
        }
        a->t0 = t0;
        a->duration = t1 > t0 ? 2 * (t1 - t0) : 1;
    } else {
        res = marey_demo_create(NULL, &a->demo, error);
        if (res == MAREY_OK) a->duration = marey_demo_duration(a->demo);
    }
    if (res != MAREY_OK) {
        if (a->demo) marey_demo_destroy(a->demo);
        marey_free(NULL, a, sizeof *a);
        return res;
    }
    glfw_message[0] = '\0';
    glfwSetErrorCallback(glfw_error);
    if (!glfwInit()) {
        char msg[512];
        snprintf(msg, sizeof msg,
                 "no display (%s); `marey render` draws pictures without a window, or run the "
                 "viewer under a virtual display: xvfb-run -a marey view ...",
                 glfw_message[0] ? glfw_message : "the window system could not be opened");
        if (a->demo) marey_demo_destroy(a->demo);
        marey_free(NULL, a, sizeof *a);
        return fail(error, MAREY_ERROR_NO_DEVICE, msg);
    }
    a->window = open_window(o, w, h);
    if (!a->window) {
        char msg[512];
        snprintf(msg, sizeof msg, "no OpenGL ES 3 window could be made (%s); `marey render` draws "
                 "without a window", glfw_message);
        res = fail(error, MAREY_ERROR_NO_DEVICE, msg);
    } else {
        glfwSetWindowUserPointer(a->window, a);
        glfwMakeContextCurrent(a->window);
        glfwSwapInterval(o->exit_after > 0 ? 0 : 1); /* automated runs go as fast as they can */
        int fw = 0, fh = 0;
        glfwGetFramebufferSize(a->window, &fw, &fh);
        a->fb_w = fw > 0 ? (uint32_t)fw : w;
        a->fb_h = fh > 0 ? (uint32_t)fh : h;
        marey_render_options ro;
        memset(&ro, 0, sizeof ro);
        ro.width = a->fb_w;
        ro.height = a->fb_h;
        res = marey_renderer_create_current(&ro, &a->r, error);
    }
    if (o->watch) file_stamp(o->watch, &a->stamp);
    if (res == MAREY_OK && asset) {
        res = open_view(a);
        if (res == MAREY_OK) frame_camera(a);
        if (res == MAREY_OK && o->robot) {
            res = mareyv_ik_open(&a->ik, o->robot, asset, o->ik_tip, error);
            if (res == MAREY_OK) {
                mareyv_ik_apply(&a->ik, &a->view);
                a->ik.target = mareyv_ik_tip(&a->ik, &a->view);
                float gx = 0, gy = 0;
                project(a, a->ik.target, &gx, &gy);
                char msg[256];
                snprintf(msg, sizeof msg, "ik: drag the target dot at pixel %.0f,%.0f (tip %s at %.6g,%.6g,%.6g, %u joints)",
                         gx, gy, a->ik.tip_name, (double)a->ik.target.x, (double)a->ik.target.y,
                         (double)a->ik.target.z, a->ik.problem.joint_count);
                log_line(a, msg);
            }
        }
    }
    if (res == MAREY_OK && a->demo) {
        a->demo_rgba = marey_alloc(NULL, (size_t)a->fb_w * a->fb_h * 4);
        if (!a->demo_rgba) res = fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    if (res == MAREY_OK) {
        glfwSetKeyCallback(a->window, key_cb);
        glfwSetMouseButtonCallback(a->window, button_cb);
        glfwSetCursorPosCallback(a->window, cursor_cb);
        glfwSetScrollCallback(a->window, scroll_cb);
        double x, y;
        glfwGetCursorPos(a->window, &x, &y);
        a->mx = x * a->cursor_scale, a->my = y * a->cursor_scale;
        res = run_loop(a);
    }
    if (stats) {
        stats->frames = a->frames;
        stats->seconds = a->frames ? a->last_frame - a->first_frame : 0;
    }
    mareyv_ik_close(&a->ik);
    if (a->view_open) marey_view_close(&a->view); /* before the renderer: GPU meshes live there */
    marey_renderer_destroy(a->r);
    if (a->window) glfwDestroyWindow(a->window);
    glfwTerminate();
    marey_free(NULL, a->demo_rgba, (size_t)a->fb_w * a->fb_h * 4);
    if (a->demo) marey_demo_destroy(a->demo);
    if (a->owned) marey_asset_free(a->owned);
    mareyv_lines_free(&a->text);
    marey_free(NULL, a, sizeof *a);
    return res;
}
