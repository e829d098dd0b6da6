/* marey demo [-o DIR]: the built-in scene and figures, made in code, written to DIR: the
 * film of the scene (MP4 through ffmpeg, else GIF), the lamp's chronophotograph, and the
 * curve figures. Needs no input. */
#include "cli.h"

#include "marey/curve.h"
#include "demo.h"
#include "marey/image.h"
#include "marey/plot.h"
#include "marey/render.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

const char marey_cli_demo_summary[] = "render the built-in scene (film, chronophotograph) and curve figures to a folder";

marey_result marey_cli_write_plot(const char *path, const marey_plot_curve *curves, uint32_t count,
                                  const marey_plot_options *options, marey_error *error);

/* --json: the paths written, gathered and printed as one JSON object at the end. */
static bool json_output;
static marey_cli_buf json_files;

/* Says that `path` was written: on its own line, or into the JSON list. */
static void wrote(const char *path)
{
    if (!json_output) {
        printf("%s\n", path);
        return;
    }
    if (json_files.size) marey_cli_buf_append(&json_files, ",", 1);
    marey_cli_buf_json_string(&json_files, path);
}

/* mkdir -p */
static int make_dirs(const char *dir)
{
    char buf[4096];
    size_t n = strlen(dir);
    if (n == 0 || n >= sizeof buf) return -1;
    memcpy(buf, dir, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (buf[i] == '/' || buf[i] == '\0') {
            char c = buf[i];
            buf[i] = '\0';
            if (mkdir(buf, 0777) != 0 && errno != EEXIST) return -1;
            buf[i] = c;
        }
    }
    struct stat st;
    return stat(dir, &st) == 0 && S_ISDIR(st.st_mode) ? 0 : -1;
}

typedef struct demo {
    const char *dir;
    int failures;
} demo;

static void emit(demo *d, const char *name, const marey_plot_curve *pc, uint32_t n,
                 const marey_plot_options *opts)
{
    char path[4200];
    snprintf(path, sizeof path, "%s/%s", d->dir, name);
    marey_error err = {0};
    marey_result r = marey_cli_write_plot(path, pc, n, opts, &err);
    if (r != MAREY_OK) {
        marey_cli_report("demo", r, &err);
        d->failures++;
        return;
    }
    wrote(path);
}

static marey_curve scalar(const float *t, const float *v, uint32_t n, marey_interp m)
{
    marey_curve c;
    memset(&c, 0, sizeof c);
    c.dim = 1;
    c.key_count = n;
    c.times = t;
    c.values = v;
    c.interp = m;
    return c;
}

/* Step, linear, Catmull-Rom, monotone and TCB on the same unevenly spaced keys. */
static void fig_interpolation(demo *d)
{
    static const float t[7] = {0.0f, 0.35f, 0.6f, 1.5f, 1.8f, 2.9f, 3.3f};
    static const float v[7] = {0.0f, 1.0f, 1.1f, 3.0f, 0.6f, 0.8f, 2.0f};
    static float cr_in[7], cr_out[7], mo_in[7], mo_out[7], tcb_in[7], tcb_out[7];
    marey_tangent_options cr = {0}, mono = {MAREY_TANGENT_MONOTONE, 0, 0, 0, NULL};
    marey_tangent_options tcb = {MAREY_TANGENT_TCB, 0.0f, -0.4f, 0.3f, NULL};
    marey_curve_auto_tangents(t, v, 7, 1, &cr, cr_in, cr_out, NULL);
    marey_curve_auto_tangents(t, v, 7, 1, &mono, mo_in, mo_out, NULL);
    marey_curve_auto_tangents(t, v, 7, 1, &tcb, tcb_in, tcb_out, NULL);
    marey_curve c[5] = {scalar(t, v, 7, MAREY_INTERP_STEP), scalar(t, v, 7, MAREY_INTERP_LINEAR),
                        scalar(t, v, 7, MAREY_INTERP_HERMITE), scalar(t, v, 7, MAREY_INTERP_HERMITE),
                        scalar(t, v, 7, MAREY_INTERP_HERMITE)};
    c[2].in_tangents = cr_in;
    c[2].out_tangents = cr_out;
    c[3].in_tangents = mo_in;
    c[3].out_tangents = mo_out;
    c[4].in_tangents = tcb_in;
    c[4].out_tangents = tcb_out;
    marey_plot_curve pc[5] = {{&c[0], "step", 0x9a9a9a}, {&c[1], "linear", 0x8c564b},
                              {&c[2], "Catmull-Rom", 0x1f77b4}, {&c[3], "monotone", 0x2ca02c},
                              {&c[4], "TCB c=-0.4 b=0.3", 0xd62728}};
    marey_plot_options o = {0};
    o.title = "One set of uneven keys, five interpolations";
    o.derivative = true;
    o.hide_tangents = true;
    emit(d, "curves_interpolation.svg", pc, 5, &o);
    /* The same Catmull-Rom and TCB curves with their tangent handles. */
    marey_plot_options h = {0};
    h.title = "Tangent handles: Catmull-Rom (in = out) and TCB (continuity splits in and out)";
    marey_plot_curve ph[2] = {pc[2], pc[4]};
    emit(d, "curves_tangents.svg", ph, 2, &h);
}

static void fig_easing(demo *d)
{
    static const float t[2] = {0.0f, 1.0f};
    static const float v[2] = {0.0f, 1.0f};
    static float h[MAREY_EASE_COUNT][8];
    marey_curve c[MAREY_EASE_COUNT];
    marey_plot_curve pc[MAREY_EASE_COUNT];
    static const char *const names[MAREY_EASE_COUNT] = {"linear", "ease in (slow start)",
                                                        "ease out (slow end)", "ease in-out"};
    for (int e = 0; e < MAREY_EASE_COUNT; e++) {
        marey_curve_handles_ease(t, v, 2, 1, (marey_ease)e, h[e]);
        c[e] = scalar(t, v, 2, MAREY_INTERP_BEZIER);
        c[e].handles = h[e];
        pc[e].curve = &c[e];
        pc[e].name = names[e];
        pc[e].color = 0;
    }
    marey_plot_options o = {0};
    o.title = "Easing presets: slow in, slow out (Bézier handles)";
    o.derivative = true;
    o.y_label = "fraction of the move";
    o.x_label = "fraction of the time";
    emit(d, "curves_easing.svg", pc, MAREY_EASE_COUNT, &o);
}

static void fig_bezier(demo *d)
{
    static const float t[4] = {0.0f, 1.0f, 1.6f, 3.0f};
    static const float v[4] = {0.0f, 2.0f, 0.5f, 1.5f};
    /* in (t, v), out (t, v) per key: a broken tangent at key 1, an overlong handle at key 2
     * (shortened so x(u) stays monotone), a flat one at key 3. */
    static const float h[16] = {-0.3f, -0.6f, 0.3f, 0.9f,  0.6f, 2.4f, 1.2f, 1.4f,
                                1.2f, 1.6f, 2.9f, -1.2f,  2.5f, 1.5f, 3.4f, 1.5f};
    marey_curve c = scalar(t, v, 4, MAREY_INTERP_BEZIER);
    c.handles = h;
    marey_plot_curve pc = {&c, "F-curve", 0x9467bd};
    marey_plot_options o = {0};
    o.title = "Bézier keys with 2D handles (x(u) = t solved per sample)";
    o.derivative = true;
    emit(d, "curves_bezier.svg", &pc, 1, &o);
}

static void fig_hermite_basis(demo *d)
{
    static const float t[2] = {0.0f, 1.0f};
    static const float v00[2] = {1, 0}, v01[2] = {0, 1}, zero[2] = {0, 0}, one[2] = {1, 1};
    static const float m10_out[2] = {1, 0}, m11_in[2] = {0, 1};
    marey_curve c[5] = {scalar(t, v00, 2, MAREY_INTERP_HERMITE), scalar(t, v01, 2, MAREY_INTERP_HERMITE),
                        scalar(t, zero, 2, MAREY_INTERP_HERMITE), scalar(t, zero, 2, MAREY_INTERP_HERMITE),
                        scalar(t, one, 2, MAREY_INTERP_HERMITE)};
    c[0].in_tangents = c[0].out_tangents = zero;
    c[1].in_tangents = c[1].out_tangents = zero;
    c[2].in_tangents = zero;
    c[2].out_tangents = m10_out;
    c[3].in_tangents = m11_in;
    c[3].out_tangents = zero;
    c[4].in_tangents = c[4].out_tangents = zero;
    marey_plot_curve pc[5] = {{&c[0], "h00 = 2u³−3u²+1", 0x1f77b4}, {&c[1], "h01 = −2u³+3u²", 0xd62728},
                              {&c[2], "h10 = u³−2u²+u", 0x2ca02c}, {&c[3], "h11 = u³−u²", 0xff7f0e},
                              {&c[4], "h00 + h01 = 1", 0x7f7f7f}};
    marey_plot_options o = {0};
    o.title = "The cubic Hermite basis";
    o.x_label = "u";
    o.hide_tangents = true;
    o.t_min = -0.02f;
    o.t_max = 1.02f;
    emit(d, "curves_hermite_basis.svg", pc, 5, &o);
}

static void fig_extrapolation(demo *d)
{
    static const float t[4] = {0.0f, 0.4f, 0.7f, 1.0f};
    static const float v[4] = {0.0f, 1.0f, 0.2f, 0.6f};
    static float in[4], out[4];
    marey_curve_auto_tangents(t, v, 4, 1, NULL, in, out, NULL);
    static const marey_extrap modes[5] = {MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_LINEAR, MAREY_EXTRAP_CYCLE,
                                          MAREY_EXTRAP_CYCLE_OFFSET, MAREY_EXTRAP_PINGPONG};
    static const char *const names[5] = {"constant", "linear", "cycle", "cycle with offset", "ping-pong"};
    marey_curve c[5];
    marey_plot_curve pc[5];
    for (int i = 0; i < 5; i++) {
        c[i] = scalar(t, v, 4, MAREY_INTERP_HERMITE);
        c[i].in_tangents = in;
        c[i].out_tangents = out;
        c[i].pre = c[i].post = modes[i];
        pc[i].curve = &c[i];
        pc[i].name = names[i];
        pc[i].color = 0;
    }
    marey_plot_options o = {0};
    o.title = "Extrapolation before the first and after the last key (keys in [0, 1])";
    o.t_min = -1.0f;
    o.t_max = 3.0f;
    o.hide_tangents = true;
    emit(d, "curves_extrapolation.svg", pc, 5, &o);
}


typedef struct demo_opts {
    const char *dir;
    uint32_t width, height;
    float fps;
    marey_demo_frame_options frame;
    const char *format; /* NULL: mp4 when ffmpeg is there, else gif */
    float still;        /* < 0: none */
    bool film, quiet;
} demo_opts;

static int render_film(const demo_opts *o, marey_demo *scene, marey_renderer *r, uint8_t *img)
{
    char path[4200];
    marey_error e = {0};
    bool mp4 = o->format ? !strcmp(o->format, "mp4") : marey_video_ffmpeg_available();
    bool asked_mp4 = mp4, no_ffmpeg = !marey_video_ffmpeg_available();
    if (mp4 && no_ffmpeg) mp4 = false;
    snprintf(path, sizeof path, "%s/demo.%s", o->dir, mp4 ? "mp4" : "gif");
    if (asked_mp4 && no_ffmpeg)
        marey_cli_warn(o->quiet, path, "MP4 needs the ffmpeg program, which is not installed "
                                       "(apt-get install ffmpeg); writing a GIF instead");
    else if (!mp4 && !o->format)
        marey_cli_warn(o->quiet, path, "ffmpeg is not installed, so the film is a GIF "
                                       "(apt-get install ffmpeg for MP4)");
    float duration = marey_demo_duration(scene);
    uint32_t frames = (uint32_t)floorf(duration * o->fps + 1e-3f) + 1;
    marey_video_writer *w = NULL;
    marey_result res = marey_video_open(path, mp4 ? MAREY_VIDEO_MP4 : MAREY_VIDEO_GIF, o->width,
                                        o->height, o->fps, &w, &e);
    if (res != MAREY_OK) return marey_cli_report("demo", res, &e);
    marey_cli_progress prog;
    marey_cli_progress_begin(&prog, "demo", frames, o->quiet);
    for (uint32_t f = 0; res == MAREY_OK && f < frames; f++) {
        res = marey_demo_render_frame(scene, r, (float)f / o->fps, &o->frame, img, &e);
        if (res == MAREY_OK) res = marey_video_add_frame(w, img, &e);
        marey_cli_progress_update(&prog, f + 1);
    }
    marey_cli_progress_end(&prog);
    if (res != MAREY_OK) {
        marey_video_abort(w);
        return marey_cli_report("demo", res, &e);
    }
    res = marey_video_close(w, &e);
    if (res != MAREY_OK) return marey_cli_report("demo", res, &e);
    wrote(path);
    if (!o->quiet)
        fprintf(stderr, "marey demo: %u frames at %g fps, %ux%u\n", frames, (double)o->fps, o->width,
                o->height);
    return 0;
}

static int render_scene(const demo_opts *o)
{
    marey_error e = {0};
    marey_demo *scene = NULL;
    marey_result res = marey_demo_create(NULL, &scene, &e);
    if (res != MAREY_OK) return marey_cli_report("demo", res, &e);
    marey_renderer *r = NULL;
    marey_render_options ro = {o->width, o->height, 4};
    res = marey_renderer_create(&ro, &r, &e);
    if (res != MAREY_OK) {
        marey_demo_destroy(scene);
        return marey_cli_report("demo", res, &e);
    }
    uint8_t *img = malloc((size_t)o->width * o->height * 4);
    int rc = img ? 0 : marey_cli_report("demo", MAREY_ERROR_OUT_OF_MEMORY, NULL);
    char path[4200];
    if (rc == 0 && o->film) rc = render_film(o, scene, r, img);
    if (rc == 0) {
        snprintf(path, sizeof path, "%s/chrono.png", o->dir);
        res = marey_demo_render_chrono(scene, r, &o->frame, img, &e);
        if (res == MAREY_OK) res = marey_image_write_png(path, img, o->width, o->height, &e);
        if (res == MAREY_OK) wrote(path);
        else rc = marey_cli_report("demo", res, &e);
    }
    if (rc == 0 && o->still >= 0) {
        snprintf(path, sizeof path, "%s/still.png", o->dir);
        res = marey_demo_render_frame(scene, r, o->still, &o->frame, img, &e);
        if (res == MAREY_OK) res = marey_image_write_png(path, img, o->width, o->height, &e);
        if (res == MAREY_OK) wrote(path);
        else rc = marey_cli_report("demo", res, &e);
    }
    free(img);
    marey_renderer_destroy(r);
    marey_demo_destroy(scene);
    return rc;
}

int marey_cli_demo(int argc, char **argv)
{
    demo_opts o;
    memset(&o, 0, sizeof o);
    o.dir = "out";
    o.width = 960;
    o.height = 540;
    o.fps = 24;
    o.still = -1;
    o.film = true;
    uint32_t size[2] = {960, 540};
    int style = 0, format = -1;
    bool no_film = false;
    marey_cli_option options[] = {
        MAREY_CLI_OPT_OUTPUT(&o.dir, "DIR", "the folder to write to (default out/)"),
        {"--size", 0, MAREY_CLI_SIZE, size, 16, 8192, "image size of the film (default 960x540)", NULL,
         NULL, 0, NULL, NULL, 0},
        {"--fps", 0, MAREY_CLI_FLOAT, &o.fps, 0, 120, "frame rate of the film (default 24)", "X", NULL,
         MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        {"--style", 0, MAREY_CLI_CHOICE, &style, 0, 0, "shaded (default), ink (outlines and flat fills) or wire",
         NULL, "shaded|ink|wire|unlit", 0, NULL, NULL, 0},
        {"--skeleton", 0, MAREY_CLI_FLAG, &o.frame.skeleton, 0, 0,
         "draw bones and joints over the lamp, the bars and the arm", NULL, NULL, 0, NULL, NULL, 0},
        {"--format", 0, MAREY_CLI_CHOICE, &format, 0, 0,
         "the film's format (default: mp4 when ffmpeg is installed, else gif)", NULL, "mp4|gif", 0,
         NULL, NULL, 0},
        {"--still", 0, MAREY_CLI_FLOAT, &o.still, 0, INFINITY, "also write the frame at T seconds to DIR/still.png",
         "T", NULL, 0, NULL, NULL, 0},
        {"--no-film", 0, MAREY_CLI_FLAG, &no_film, 0, 0, "skip the film (the chronophotograph and figures only)",
         NULL, NULL, 0, NULL, NULL, 0},
        MAREY_CLI_OPT_JSON(&json_output),
        MAREY_CLI_OPT_QUIET(&o.quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "demo", "[-o DIR] [--size 960x540] [--fps 24] [--style shaded|ink|wire|unlit] [options]",
        "Renders the built-in scene, made in code and needing no input, into DIR (default\n"
        "out/): a jumping desk lamp (slow in/out, anticipation, squash and stretch, follow-\n"
        "through, arcs), a twisted bar skinned by LBS beside one skinned by DQS, an arm\n"
        "reaching for a moving target by IK within joint limits, twist/bend/vortex/FFD\n"
        "deformers, and a blend-shape face. Writes\n"
        "  DIR/demo.mp4   the film (needs the ffmpeg program; DIR/demo.gif without it)\n"
        "  DIR/chrono.png the chronophotograph of the lamp's jump\n"
        "  DIR/curves_*.svg  figures of the interpolation modes, easing, Bezier keys, the\n"
        "                 Hermite basis and extrapolation\n"
        "and prints each path written (with --json: {\"files\": [PATH, ...]}).\n",
        "Exit status: 0 ok, 1 a file could not be written or no OpenGL device, 2 bad usage.\n",
        options, NULL, 0, 0};
    int prc = marey_cli_parse(&spec, argc, argv);
    if (prc != MAREY_CLI_CONTINUE) return prc;
    o.width = size[0];
    o.height = size[1];
    o.frame.style = (marey_render_style)style;
    o.format = format == 0 ? "mp4" : format == 1 ? "gif" : NULL;
    o.film = !no_film;
    if (make_dirs(o.dir) != 0) {
        fprintf(stderr, "marey demo: %s: cannot create the folder: %s\n", o.dir, strerror(errno));
        return 1;
    }
    demo d = {o.dir, 0};
    fig_interpolation(&d);
    fig_easing(&d);
    fig_bezier(&d);
    fig_hermite_basis(&d);
    fig_extrapolation(&d);
    int rc = d.failures ? 1 : render_scene(&o);
    if (json_output) {
        if (rc == 0) printf("{\"files\":[%s]}\n", json_files.data ? json_files.data : "");
        marey_cli_buf_free(&json_files);
    }
    return rc;
}
