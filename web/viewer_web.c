/* web/viewer_web.c — the C side of the viewer page (web/index.html, web/viewer.js): the
 * project's own renderer (src/render/render.c) and marey_view drawing an asset loaded
 * by web/marey_load_web.c into the page's canvas, through a WebGL 2 context made with
 * Emscripten's HTML5 API, as the desktop viewer (apps/viewer) draws into its GLFW window.
 *
 * The camera opens with `marey render`'s framing (the clip's bounds from 24 poses, seen
 * from azimuth 35°, elevation 15°, an 8% margin, the ground at the lowest point), so the
 * page's first frame is the picture `marey render` writes for the same time and size.
 * Images: the page decodes each of the asset's images with the browser's decoder and
 * hands its RGBA pixels here (marey_webview_image_set); the view makes the textures from
 * them on its first draw, in sRGB for colours as everywhere else. */
#include "marey_web.h"

#include "marey/render.h"
#include "marey/view.h"

#include <emscripten/emscripten.h>
#include <emscripten/html5.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define WEB EMSCRIPTEN_KEEPALIVE

typedef struct marey_webview {
    EMSCRIPTEN_WEBGL_CONTEXT_HANDLE context;
    marey_renderer *r;
    uint32_t width, height;
    const marey_web_asset *source; /* the page's loaded asset (not owned) */
    marey_asset *asset;
    marey_view view;
    bool view_open;
    uint32_t clip;
    marey_view_skinning skinning;
    /* The pixels the page decoded, per asset image (kept: a clip or skinning change opens
     * the view again, which takes its own copies). */
    marey_decoded_image *images;
    uint32_t image_count;
    marey_vec3 box_min, box_max;
    float ground;
    marey_view_orbit orbit; /* the camera, as the desktop viewer's */
    char message[MAREY_WEB_MESSAGE_MAX];
} marey_webview;

static marey_result fail(marey_webview *v, const marey_error *e, marey_result r)
{
    return mareyi_web_fail(v->message, e, r);
}

static void free_images(marey_webview *v)
{
    for (uint32_t i = 0; i < v->image_count; i++) marey_buffer_free(&v->images[i].pixels);
    free(v->images);
    v->images = NULL;
    v->image_count = 0;
}

static void close_view(marey_webview *v)
{
    if (v->view_open) marey_view_reset(&v->view); /* while the renderer its textures live on exists */
    v->view_open = false;
}

/* Copies image i's pixels into the open view, which uploads and releases them on its first
 * draw. */
static marey_result give_image(marey_webview *v, uint32_t i)
{
    const marey_decoded_image *src = &v->images[i];
    if (!v->view_open || !v->view.images || v->view.textures_made || !src->pixels.data) return MAREY_OK;
    marey_decoded_image *dst = &v->view.images[i];
    marey_buffer_free(&dst->pixels);
    size_t n = (size_t)src->width * src->height * 4;
    void *p = marey_alloc(NULL, n);
    if (!p) return MAREY_ERROR_OUT_OF_MEMORY;
    memcpy(p, src->pixels.data, n);
    *dst = *src;
    memset(&dst->pixels, 0, sizeof dst->pixels);
    dst->pixels.data = p;
    dst->pixels.size = dst->pixels.capacity = n;
    return MAREY_OK;
}

/* The clip's bounds from 24 poses over it, as `marey render` frames it. */
static void clip_bounds(marey_webview *v)
{
    marey_view_animated_bounds(&v->view, 0, v->view.duration, &v->box_min, &v->box_max);
    v->ground = v->box_min.y;
}

static marey_result open_view(marey_webview *v)
{
    close_view(v);
    char spec[32];
    snprintf(spec, sizeof spec, "%u", v->clip);
    marey_error e = {0};
    marey_result r = marey_view_init(&v->view, v->asset, v->asset->clip_count ? spec : NULL, v->skinning, &e);
    if (r != MAREY_OK) return fail(v, &e, r);
    v->view_open = true;
    clip_bounds(v);
    if (v->skinning == MAREY_VIEW_SKIN_GPU) v->view.skip_cpu_skinning = true;
    for (uint32_t i = 0; i < v->image_count && i < v->asset->image_count; i++) {
        r = give_image(v, i);
        if (r != MAREY_OK) return fail(v, NULL, r);
    }
    return MAREY_OK;
}

/* Whether the handle holds an asset (else marey_web_message says why not). */
WEB int marey_webview_loaded(const marey_web_asset *h) { return marey_web_asset_get(h) != NULL; }

/* ---- the viewer -------------------------------------------------------------------------- */

/* A viewer drawing into the canvas the CSS selector names (e.g. "#canvas"), width × height
 * pixels. Check marey_webview_ok: on failure the handle keeps the reason. */
WEB marey_webview *marey_webview_create(const char *canvas, uint32_t width, uint32_t height)
{
    marey_webview *v = calloc(1, sizeof *v);
    if (!v) return NULL;
    EmscriptenWebGLContextAttributes attrs;
    emscripten_webgl_init_context_attributes(&attrs);
    attrs.majorVersion = 2; /* WebGL 2 = OpenGL ES 3.0, which the renderer is written for */
    attrs.minorVersion = 0;
    /* The renderer draws into its own 4x multisampled target and copies the resolved
     * picture into the canvas: the canvas needs no depth, stencil, alpha or antialiasing.
     * Its drawing buffer is kept after compositing so that a PNG saved later is the frame. */
    attrs.alpha = EM_FALSE;
    attrs.depth = EM_FALSE;
    attrs.stencil = EM_FALSE;
    attrs.antialias = EM_FALSE;
    attrs.preserveDrawingBuffer = EM_TRUE;
    v->context = emscripten_webgl_create_context(canvas, &attrs);
    if (v->context <= 0) {
        snprintf(v->message, sizeof v->message, "no WebGL 2 context on %s (error %d): this browser has no WebGL 2",
                 canvas, (int)v->context);
        v->context = 0;
        return v;
    }
    emscripten_webgl_make_context_current(v->context);
    emscripten_set_canvas_element_size(canvas, (int)width, (int)height);
    marey_render_options ro = {width, height, 4};
    marey_error e = {0};
    marey_result r = marey_renderer_create_current(&ro, &v->r, &e);
    if (r != MAREY_OK) fail(v, &e, r);
    v->width = width;
    v->height = height;
    return v;
}

WEB int marey_webview_ok(const marey_webview *v) { return v && v->r; }
WEB const char *marey_webview_message(const marey_webview *v) { return v ? v->message : "out of memory"; }
WEB const char *marey_webview_renderer(const marey_webview *v) { return v->r ? marey_renderer_description(v->r) : ""; }

WEB void marey_webview_destroy(marey_webview *v)
{
    if (!v) return;
    if (v->context) emscripten_webgl_make_context_current(v->context);
    close_view(v);
    free_images(v);
    marey_renderer_destroy(v->r);
    if (v->context) emscripten_webgl_destroy_context(v->context);
    free(v);
}

/* The canvas's new size in pixels (between frames). */
WEB int marey_webview_resize(marey_webview *v, uint32_t width, uint32_t height)
{
    marey_error e = {0};
    if (width == v->width && height == v->height) return MAREY_OK;
    marey_result r = marey_renderer_resize(v->r, width, height, &e);
    if (r != MAREY_OK) return fail(v, &e, r);
    v->width = width;
    v->height = height;
    return MAREY_OK;
}

/* `marey render`'s framing of the clip's bounds for the canvas's aspect ratio. */
WEB void marey_webview_frame(marey_webview *v)
{
    float aspect = (float)v->width / (float)(v->height ? v->height : 1);
    v->orbit = marey_view_orbit_frame(v->box_min, v->box_max, aspect);
}

/* Shows the page's asset (marey_web_asset, loaded by web/marey_web.c), clip `clip` (its
 * index; ignored without clips), skinned with `skinning` (0 LBS, 1 DQS on the CPU, 2 LBS in
 * the vertex stage), and frames it. The images are the page's to give next. */
WEB int marey_webview_show(marey_webview *v, const marey_web_asset *source, uint32_t clip, int skinning)
{
    emscripten_webgl_make_context_current(v->context);
    close_view(v);
    free_images(v);
    v->source = source;
    v->asset = marey_web_asset_get(source);
    if (!v->asset) return fail(v, NULL, MAREY_ERROR_INVALID_ARGUMENT);
    if (v->asset->image_count) {
        v->images = calloc(v->asset->image_count, sizeof *v->images);
        if (!v->images) return fail(v, NULL, MAREY_ERROR_OUT_OF_MEMORY);
        v->image_count = v->asset->image_count;
    }
    v->clip = v->asset->clip_count && clip < v->asset->clip_count ? clip : 0;
    v->skinning = skinning >= 0 && skinning <= 2 ? (marey_view_skinning)skinning : MAREY_VIEW_SKIN_LBS;
    marey_result r = open_view(v);
    if (r == MAREY_OK) marey_webview_frame(v);
    return r;
}

/* Image i of the asset, decoded by the page: width × height RGBA pixels, rows top to bottom
 * (copied). Given before the first draw, it is drawn from then on. */
WEB int marey_webview_image_set(marey_webview *v, uint32_t i, uint32_t width, uint32_t height, const uint8_t *rgba)
{
    if (i >= v->image_count || !width || !height || !rgba) return fail(v, NULL, MAREY_ERROR_INVALID_ARGUMENT);
    marey_decoded_image *im = &v->images[i];
    marey_buffer_free(&im->pixels);
    size_t n = (size_t)width * height * 4;
    im->pixels.data = marey_alloc(NULL, n);
    if (!im->pixels.data) return fail(v, NULL, MAREY_ERROR_OUT_OF_MEMORY);
    memcpy(im->pixels.data, rgba, n);
    im->pixels.size = im->pixels.capacity = n;
    im->width = width;
    im->height = height;
    im->channels = 4;
    marey_result r = give_image(v, i);
    return r == MAREY_OK ? MAREY_OK : fail(v, NULL, r);
}

/* Another clip or skinning method: the view opens again (the camera stays). */
WEB int marey_webview_select(marey_webview *v, uint32_t clip, int skinning)
{
    if (!v->asset) return fail(v, NULL, MAREY_ERROR_INVALID_ARGUMENT);
    if (v->asset->clip_count && clip >= v->asset->clip_count) return fail(v, NULL, MAREY_ERROR_INVALID_ARGUMENT);
    emscripten_webgl_make_context_current(v->context);
    v->clip = v->asset->clip_count ? clip : 0;
    v->skinning = skinning >= 0 && skinning <= 2 ? (marey_view_skinning)skinning : MAREY_VIEW_SKIN_LBS;
    return open_view(v);
}

WEB float marey_webview_duration(const marey_webview *v) { return v->view_open ? v->view.duration : 0; }

/* A drag of (dx, dy) pixels orbits, as in the desktop viewer. */
WEB void marey_webview_orbit(marey_webview *v, float dx, float dy)
{
    marey_view_orbit_turn(&v->orbit, dx, dy);
}

/* `steps` wheel notches towards the target (negative: away). */
WEB void marey_webview_zoom(marey_webview *v, float steps)
{
    marey_view_orbit_zoom(&v->orbit, steps);
}

/* Draws the frame at time t (clamped to the clip) in `style` (0 shaded, 1 ink, 2 wire, 3
 * unlit), with the skeleton over it when asked; chrono: eight poses over the clip, older
 * ones fainter, with the current one on top (the desktop viewer's chronophotograph). */
WEB int marey_webview_draw(marey_webview *v, float t, int style, int skeleton, int chrono)
{
    if (!v->view_open) return fail(v, NULL, MAREY_ERROR_INVALID_ARGUMENT);
    emscripten_webgl_make_context_current(v->context);
    marey_view *view = &v->view;
    marey_camera cam = marey_view_orbit_camera(&v->orbit);
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.style = style >= 0 && style < MAREY_STYLE_COUNT ? (marey_render_style)style : MAREY_STYLE_SHADED;
    fs.ground_height = v->ground;
    marey_error e = {0};
    marey_result r = marey_render_begin(v->r, &cam, &fs, &e);
    if (r == MAREY_OK && chrono && view->duration > 0) {
        const int n = 8;
        for (int i = 0; i < n && r == MAREY_OK; i++) {
            marey_view_pose(view, view->duration * (float)i / (float)(n - 1), NULL);
            r = marey_view_draw(view, v->r, 0.25f + 0.5f * (float)i / (float)(n - 1), NULL, false, &e);
        }
    }
    if (r == MAREY_OK) r = marey_view_pose(view, t, &e);
    if (r == MAREY_OK) r = marey_view_draw(view, v->r, 1.0f, NULL, true, &e);
    if (r == MAREY_OK && (skeleton || !view->draw_count)) r = marey_view_draw_skeleton(view, v->r, 1.0f, &e);
    if (r == MAREY_OK) r = marey_render_end(v->r, NULL, &e);
    return r == MAREY_OK ? MAREY_OK : fail(v, &e, r);
}
