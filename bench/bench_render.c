/* marey-bench render [--json] [--frames N] [--reps N] [--size WxH] [--shared DIR]:
 * frames per second of the built-in scene and of the textured Fox and CesiumMan models
 * (glTF samples, from the reference data: DIR/models/Fox/Fox.glb and
 * DIR/models/CesiumMan/CesiumMan.glb, DIR from --shared, else $MAREY_SHARED, else
 * ../shared beside the build: marey_bench_shared_dir) at 960 × 540, with the time of a frame split into
 *   animate  clip sampling, FK, IK, deformers, morph weights (the CPU work before skinning)
 *   skin     skinning (and morphing) the meshes on the CPU (for an asset, with the world
 *            matrices recomputed first: marey_view_pose_current)
 *   draw     uploading, drawing and reading the frame back (renderer)
 *   encode   adding the frame to an animated GIF (median-cut palette + LZW)
 * Each phase is the median over repetitions of the time for N frames spread over the
 * animation, divided by N, beside a baseline measured in the same run:
 *   animate, skin  a memcpy of the bytes the phase writes (pose and matrices; posed
 *                  vertices), so the ratio says how far above a plain copy the work is;
 *   draw           an empty frame: clear, resolve and read back (the renderer's floor);
 *   encode         a memcpy of the frame's RGBA bytes.
 * The totals (fps) compare with the frame rate of empty frames. The glTF models are timed
 * in the shaded style, and their draw again in the unlit and ink styles. */
#include "bench.h"

#include "demo_internal.h"
#include "marey/image.h"
#include "marey/io.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct ctx {
    marey_renderer *r;
    uint32_t w, h;
    uint32_t frames;
    float duration;
    uint8_t *img;
    /* scene */
    marey_demo *scene;
    /* asset */
    marey_view *view;
    marey_render_style style; /* of the asset's frames */
    marey_camera cam;
    float ground;
    /* copies for the baselines */
    void *copy_dst, *copy_src;
    size_t copy_bytes;
    /* encode */
    marey_video_writer *gif;
    uint8_t *frames_rgba;
    uint32_t stored;
} ctx;

static float frame_time(const ctx *c, uint32_t i) { return c->duration * (float)i / (float)c->frames; }

static void scene_animate(void *p)
{
    ctx *c = p;
    marey_demo *d = c->scene;
    for (uint32_t i = 0; i < c->frames; i++) {
        float t = frame_time(c, i);
        mareyi_lamp_pose(&d->lamp, t);
        mareyi_arm_pose(&d->arm, t);
        mareyi_deformers_pose(&d->deformers, t);
        marey_player_evaluate(&d->face.view.player, d->face.view.clip, mareyi_wrap(t, d->face.period), MAREY_CLIP_CLAMP);
    }
}

static void scene_skin(void *p)
{
    ctx *c = p;
    marey_demo *d = c->scene;
    for (uint32_t i = 0; i < c->frames; i++) {
        mareyi_bars_pose(&d->bars, frame_time(c, i));
        marey_view_pose_current(&d->face.view, NULL); /* morph */
    }
}

static void scene_draw(void *p)
{
    ctx *c = p;
    for (uint32_t i = 0; i < c->frames; i++)
        marey_demo_render_frame(c->scene, c->r, frame_time(c, i), NULL, c->img, NULL);
}

static void asset_animate(void *p)
{
    ctx *c = p;
    for (uint32_t i = 0; i < c->frames; i++)
        marey_player_evaluate(&c->view->player, c->view->clip, frame_time(c, i), MAREY_CLIP_CLAMP);
}

static void asset_skin(void *p)
{
    ctx *c = p;
    for (uint32_t i = 0; i < c->frames; i++) marey_view_pose_current(c->view, NULL);
}

static void asset_draw(void *p)
{
    ctx *c = p;
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.ground_height = c->ground;
    fs.style = c->style;
    for (uint32_t i = 0; i < c->frames; i++) {
        marey_render_begin(c->r, &c->cam, &fs, NULL);
        marey_view_draw(c->view, c->r, 1.0f, NULL, true, NULL);
        marey_render_end(c->r, c->img, NULL);
    }
}

static void empty_frames(void *p)
{
    ctx *c = p;
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.no_ground = true;
    for (uint32_t i = 0; i < c->frames; i++) {
        marey_render_begin(c->r, &c->cam, &fs, NULL);
        marey_render_end(c->r, c->img, NULL);
    }
}

static void copies(void *p)
{
    ctx *c = p;
    for (uint32_t i = 0; i < c->frames; i++) memcpy(c->copy_dst, c->copy_src, c->copy_bytes);
    marey_bench_sink += ((volatile unsigned char *)c->copy_dst)[c->copy_bytes / 2];
}

static void encode(void *p)
{
    ctx *c = p;
    for (uint32_t i = 0; i < c->frames; i++)
        marey_video_add_frame(c->gif, c->frames_rgba + (size_t)(i % c->stored) * c->w * c->h * 4, NULL);
}

/* Median of `reps` runs of fn over c->frames frames, in milliseconds per frame. */
static double ms_per_frame(void (*fn)(void *), ctx *c, int reps)
{
    return 1e3 * marey_bench_median(fn, c, reps) / c->frames;
}

static double copy_ms(ctx *c, size_t bytes, int reps)
{
    c->copy_bytes = bytes ? bytes : 1;
    c->copy_src = calloc(1, c->copy_bytes);
    c->copy_dst = calloc(1, c->copy_bytes);
    double ms = c->copy_src && c->copy_dst ? ms_per_frame(copies, c, reps) : 0;
    free(c->copy_src);
    free(c->copy_dst);
    c->copy_src = c->copy_dst = NULL;
    return ms;
}

/* Renders a few frames with `draw`, keeps them, and times their GIF encoding. */
static double encode_ms(ctx *c, void (*draw_one)(ctx *, uint32_t), int reps)
{
    char path[256];
    snprintf(path, sizeof path, "/tmp/marey-bench-render-%d.gif", (int)getpid());
    c->stored = 6;
    c->frames_rgba = malloc((size_t)c->stored * c->w * c->h * 4);
    if (!c->frames_rgba) return 0;
    for (uint32_t i = 0; i < c->stored; i++) {
        draw_one(c, i * c->frames / c->stored);
        memcpy(c->frames_rgba + (size_t)i * c->w * c->h * 4, c->img, (size_t)c->w * c->h * 4);
    }
    double ms = 0;
    if (marey_video_open(path, MAREY_VIDEO_GIF, c->w, c->h, 24, &c->gif, NULL) == MAREY_OK) {
        ms = ms_per_frame(encode, c, reps);
        marey_video_abort(c->gif);
    }
    c->gif = NULL;
    free(c->frames_rgba);
    c->frames_rgba = NULL;
    return ms;
}

static void scene_one(ctx *c, uint32_t i) { marey_demo_render_frame(c->scene, c->r, frame_time(c, i), NULL, c->img, NULL); }

static void asset_one(ctx *c, uint32_t i)
{
    marey_view_pose(c->view, frame_time(c, i), NULL);
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.ground_height = c->ground;
    fs.style = c->style;
    marey_render_begin(c->r, &c->cam, &fs, NULL);
    marey_view_draw(c->view, c->r, 1.0f, NULL, true, NULL);
    marey_render_end(c->r, c->img, NULL);
}

static void report_phases(marey_bench_report *rep, const char *name, double animate, double animate_base,
                          double skin, double skin_base, double draw, double empty, double enc,
                          double enc_base, uint32_t w, uint32_t h)
{
    char cname[128], extra[128];
    snprintf(extra, sizeof extra, "\"width\": %u, \"height\": %u", w, h);
    snprintf(cname, sizeof cname, "%s animate", name);
    marey_bench_case(rep, cname, animate, "ms/frame", animate_base, "memcpy of the pose and matrices", extra);
    snprintf(cname, sizeof cname, "%s skin", name);
    marey_bench_case(rep, cname, skin, "ms/frame", skin_base, "memcpy of the posed vertices", extra);
    snprintf(cname, sizeof cname, "%s draw", name);
    marey_bench_case(rep, cname, draw, "ms/frame", empty, "empty frame (clear + read back)", extra);
    snprintf(cname, sizeof cname, "%s encode gif", name);
    marey_bench_case(rep, cname, enc, "ms/frame", enc_base, "memcpy of the RGBA frame", extra);
    double total = animate + skin + draw;
    snprintf(cname, sizeof cname, "%s fps (animate+skin+draw)", name);
    marey_bench_case(rep, cname, 1e3 / total, "fps", 1e3 / empty, "empty frames", extra);
    snprintf(cname, sizeof cname, "%s fps with gif encode", name);
    marey_bench_case(rep, cname, 1e3 / (total + enc), "fps", 1e3 / (empty + enc_base), "empty frames + memcpy", extra);
}

/* The phases of one glTF asset in the shaded style, then its draw time in each of the
 * other filled styles (the posing does not depend on the style). */
static void bench_asset(marey_bench_report *rep, ctx *c, const char *name, const char *path, double empty,
                        int reps)
{
    marey_asset *asset = NULL;
    marey_load_options lo;
    memset(&lo, 0, sizeof lo);
    lo.quiet = true;
    marey_error e = {0};
    marey_view v;
    memset(&v, 0, sizeof v);
    if (access(path, R_OK) != 0) {
        fprintf(stderr, "marey-bench render: SKIP %s: %s is absent (give --shared DIR or set MAREY_SHARED)\n",
                name, path);
        return;
    }
    if (marey_asset_load_file(path, &lo, &asset, &e) != MAREY_OK ||
        marey_view_init(&v, asset, NULL, MAREY_VIEW_SKIN_LBS, &e) != MAREY_OK) {
        fprintf(stderr, "marey-bench render: %s: %s\n", name, e.message);
        marey_asset_free(asset);
        return;
    }
    c->view = &v;
    c->duration = v.duration;
    c->style = MAREY_STYLE_SHADED;
    marey_vec3 mn = marey_vec3_make(INFINITY, INFINITY, INFINITY), mx = marey_vec3_neg(mn);
    for (int i = 0; i < 12; i++) {
        marey_view_pose(&v, v.duration * (float)i / 11.0f, NULL);
        marey_view_extend_bounds(&v, &mn, &mx);
    }
    c->ground = mn.y;
    marey_camera saved = c->cam;
    c->cam = marey_camera_frame_box(mn, mx, (float)c->w / (float)c->h, marey_radians(35), marey_radians(15), 0.08f);
    double animate = ms_per_frame(asset_animate, c, reps);
    double skin = ms_per_frame(asset_skin, c, reps);
    double draw = ms_per_frame(asset_draw, c, reps);
    size_t verts = 0;
    for (uint32_t k = 0; k < v.draw_count; k++)
        verts += asset->meshes[asset->nodes[v.draws[k].node].mesh].primitives[v.draws[k].primitive].vertex_count;
    double animate_base = copy_ms(c, asset->skeleton.joint_count * (sizeof(marey_transform) + sizeof(marey_mat4)), reps);
    double skin_base = copy_ms(c, verts * 24, reps);
    double enc = encode_ms(c, asset_one, reps);
    double enc_base = copy_ms(c, (size_t)c->w * c->h * 4, reps);
    report_phases(rep, name, animate, animate_base, skin, skin_base, draw, empty, enc, enc_base, c->w, c->h);
    char cname[128], extra[128];
    snprintf(extra, sizeof extra, "\"width\": %u, \"height\": %u", c->w, c->h);
    static const marey_render_style others[] = {MAREY_STYLE_UNLIT, MAREY_STYLE_INK};
    for (size_t s = 0; s < sizeof others / sizeof others[0]; s++) {
        c->style = others[s];
        double d = ms_per_frame(asset_draw, c, reps);
        snprintf(cname, sizeof cname, "%s draw %s", name, marey_render_style_name(others[s]));
        marey_bench_case(rep, cname, d, "ms/frame", empty, "empty frame (clear + read back)", extra);
        snprintf(cname, sizeof cname, "%s fps %s (animate+skin+draw)", name, marey_render_style_name(others[s]));
        marey_bench_case(rep, cname, 1e3 / (animate + skin + d), "fps", 1e3 / empty, "empty frames", extra);
    }
    c->style = MAREY_STYLE_SHADED;
    c->cam = saved;
    c->view = NULL;
    marey_view_reset(&v);
    marey_asset_free(asset);
}

int marey_bench_render(int argc, char **argv)
{
    marey_bench_report rep;
    marey_bench_begin(&rep, "render", argc, argv);
    int reps = (int)marey_bench_arg_long(argc, argv, "--reps", 3);
    ctx c;
    memset(&c, 0, sizeof c);
    c.w = 960, c.h = 540;
    c.frames = (uint32_t)marey_bench_arg_long(argc, argv, "--frames", 24);
    if (c.frames < 1) c.frames = 1;
    marey_render_options ro = {c.w, c.h, 4};
    marey_error e = {0};
    if (marey_renderer_create(&ro, &c.r, &e) != MAREY_OK) {
        fprintf(stderr, "marey-bench render: no OpenGL device: %s\n", e.message);
        marey_bench_end(&rep);
        return 1;
    }
    if (!rep.json) fprintf(stderr, "renderer: %s\n", marey_renderer_description(c.r));
    c.img = malloc((size_t)c.w * c.h * 4);
    c.cam = marey_camera_frame_box(marey_vec3_make(-1, 0, -1), marey_vec3_make(1, 2, 1), (float)c.w / (float)c.h, 0, 0.3f, 0);
    double empty = ms_per_frame(empty_frames, &c, reps);

    /* ---- the built-in scene ---- */
    if (marey_demo_create(NULL, &c.scene, &e) == MAREY_OK && c.img) {
        c.duration = marey_demo_duration(c.scene);
        marey_demo *d = c.scene;
        double animate = ms_per_frame(scene_animate, &c, reps);
        double skin = ms_per_frame(scene_skin, &c, reps);
        /* render_frame poses the scene too: draw is what it adds to that */
        double whole = ms_per_frame(scene_draw, &c, reps);
        double draw = fmax(whole - animate - skin, 0);
        size_t pose_bytes = 0;
        const marey_view *views[3] = {&d->lamp.view, &d->arm.view, &d->face.view};
        for (int k = 0; k < 3; k++)
            pose_bytes += views[k]->asset->skeleton.joint_count * (sizeof(marey_transform) + sizeof(marey_mat4));
        for (int s = 0; s < MAREYI_DEFORM_SHAPES; s++) pose_bytes += (size_t)d->deformers.shapes[s].vertex_count * 12;
        size_t skin_bytes = (size_t)d->bars.vertex_count * 12 * 4 +
                            (size_t)d->face.asset->meshes[0].primitives[0].vertex_count * 24;
        double animate_base = copy_ms(&c, pose_bytes, reps), skin_base = copy_ms(&c, skin_bytes, reps);
        double enc = encode_ms(&c, scene_one, reps), enc_base = copy_ms(&c, (size_t)c.w * c.h * 4, reps);
        report_phases(&rep, "scene", animate, animate_base, skin, skin_base, draw, empty, enc, enc_base, c.w, c.h);
        marey_demo_destroy(c.scene);
    } else {
        fprintf(stderr, "marey-bench render: the built-in scene failed: %s\n", e.message);
    }

    /* ---- the glTF samples, textured ---- */
    static const struct { const char *name, *path; } assets[] = {
        {"fox", "Fox/Fox.glb"}, {"cesiumman", "CesiumMan/CesiumMan.glb"}};
    char models[4096];
    if (!marey_bench_shared_dir(argc, argv, "models", models, sizeof models)) {
        fprintf(stderr, "marey-bench render: SKIP the glTF samples: no shared/models folder (give --shared DIR "
                        "or set MAREY_SHARED)\n");
        models[0] = 0;
    }
    for (size_t k = 0; k < sizeof assets / sizeof assets[0] && models[0]; k++) {
        char path[4096 + 64];
        snprintf(path, sizeof path, "%s/%s", models, assets[k].path);
        bench_asset(&rep, &c, assets[k].name, path, empty, reps);
    }
    free(c.img);
    marey_renderer_destroy(c.r);
    marey_bench_end(&rep);
    return 0;
}
