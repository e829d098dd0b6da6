/* marey plot FILE [-o out.svg] [--derivative] [--samples N]: curves to SVG — those of a
 * curve file (.json), or the animation curves of a clip of an asset (.gltf, .glb, .bvh),
 * Marey's "courbe d'animation". */
#include "cli.h"

#include "marey/formats.h"
#include "marey/curve.h"
#include "marey/io.h"
#include "marey/plot.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

const char marey_cli_plot_summary[] = "draw animation curves (a curve .json, or a clip of a .gltf/.glb/.bvh) to SVG or PNG";

/* A PNG of the plot through the rsvg-convert program (Debian's librsvg2-bin): the SVG
 * goes to a temporary file, the PNG to another, renamed into place when complete. */
static marey_result svg_to_png(const char *path, const char *svg, size_t len, marey_error *error)
{
    size_t n = strlen(path) + 32;
    char *tmp_svg = malloc(n), *tmp_png = malloc(n);
    if (!tmp_svg || !tmp_png) {
        free(tmp_svg);
        free(tmp_png);
        return MAREY_ERROR_OUT_OF_MEMORY;
    }
    snprintf(tmp_svg, n, "%s.tmp%ld.svg", path, (long)getpid());
    snprintf(tmp_png, n, "%s.tmp%ld.png", path, (long)getpid());
    marey_cli_temp_add(tmp_svg);
    marey_cli_temp_add(tmp_png);
    marey_result r = marey_cli_write_file(tmp_svg, svg, len, error);
    if (r == MAREY_OK) {
        char *argv[] = {"rsvg-convert", "-b", "white", "-o", tmp_png, tmp_svg, NULL};
        int status = marey_cli_run(argv);
        if (status == 127) {
            r = MAREY_ERROR_UNSUPPORTED;
            if (error) {
                error->result = r;
                snprintf(error->message, sizeof error->message,
                         "PNG plots need the rsvg-convert program (apt-get install librsvg2-bin); "
                         "write a .svg instead");
            }
        } else if (status != 0 || rename(tmp_png, path) != 0) {
            r = MAREY_ERROR_IO;
            if (error) {
                error->result = r;
                snprintf(error->file, sizeof error->file, "%s", path);
                snprintf(error->message, sizeof error->message, "rsvg-convert could not make the PNG");
            }
        }
    }
    remove(tmp_svg);
    remove(tmp_png);
    marey_cli_temp_drop(tmp_svg);
    marey_cli_temp_drop(tmp_png);
    free(tmp_svg);
    free(tmp_png);
    return r;
}

/* Renders the curves and writes the SVG (or a PNG of it) atomically. Shared with
 * `marey demo`. */
marey_result marey_cli_write_plot(const char *path, const marey_plot_curve *curves, uint32_t count,
                                  const marey_plot_options *options, marey_error *error);
marey_result marey_cli_write_plot(const char *path, const marey_plot_curve *curves, uint32_t count,
                                  const marey_plot_options *options, marey_error *error)
{
    size_t len = 0;
    marey_result r = marey_plot_svg(curves, count, options, NULL, 0, &len, error);
    if (r != MAREY_ERROR_BUFFER_TOO_SMALL) return r == MAREY_OK ? MAREY_ERROR_INVALID_ARGUMENT : r;
    char *svg = malloc(len + 1);
    if (!svg) return MAREY_ERROR_OUT_OF_MEMORY;
    r = marey_plot_svg(curves, count, options, svg, len + 1, &len, error);
    if (r == MAREY_OK && marey_cli_has_ext(path, ".png"))
        r = svg_to_png(path, svg, len, error);
    else if (r == MAREY_OK)
        r = marey_cli_write_file(path, svg, len, error);
    free(svg);
    return r;
}

static const char *const channel_names[MAREY_TRACK_PATH_COUNT] = {"translation", "rotation", "scale",
                                                                   "weights"};

/* The path written, on stdout (not when the plot itself went there). */
static void print_written(const char *output, bool json)
{
    if (!strcmp(output, "-")) return;
    if (!json) {
        printf("%s\n", output);
        return;
    }
    marey_cli_buf b = {0};
    marey_cli_buf_printf(&b, "{\"output\":");
    marey_cli_buf_json_string(&b, output);
    marey_cli_buf_printf(&b, "}\n");
    if (!b.failed) fwrite(b.data, 1, b.size, stdout);
    marey_cli_buf_free(&b);
}

/* The tracks of one clip of an asset, for one joint (and channel), to SVG. */
static int plot_asset(const char *input, const char *output, const char *clip_spec,
                      const char *joint_name, const char *channel, marey_plot_options *opts,
                      bool quiet, bool json)
{
    marey_error err = {0};
    marey_load_options lo = marey_cli_load_options(input, quiet);
    marey_asset *a = NULL;
    marey_result r = marey_asset_load_file(input, &lo, &a, &err);
    if (r != MAREY_OK) return marey_cli_report("plot", r, &err);
    int rc = 0;
    const marey_clip *clip = NULL;
    if (!a->clip_count) {
        fprintf(stderr, "marey plot: %s has no animation clip to draw\n", input);
        marey_asset_free(a);
        return 1;
    }
    if (!clip_spec) {
        clip = &a->clips[0];
    } else {
        char *end;
        long n = strtol(clip_spec, &end, 10);
        if (end != clip_spec && !*end && n >= 0 && n < (long)a->clip_count) clip = &a->clips[n];
        for (uint32_t i = 0; !clip && i < a->clip_count; i++)
            if (a->clips[i].name && !strcmp(a->clips[i].name, clip_spec)) clip = &a->clips[i];
    }
    if (!clip) {
        int urc = marey_cli_no_clip_error("plot", input, a, clip_spec);
        marey_asset_free(a);
        return urc;
    }
    int32_t joint = -1;
    if (joint_name) {
        int32_t node = marey_asset_find_node(a, joint_name);
        if (node < 0) {
            char hint[1024];
            marey_cli_joint_hint(hint, sizeof hint, &a->skeleton, joint_name);
            int urc = marey_cli_usage_error("plot", "%s: no joint or node named '%s'; %s", input,
                                           joint_name, hint);
            marey_asset_free(a);
            return urc;
        }
        joint = (int32_t)a->nodes[node].joint;
    } else if (clip->track_count) {
        joint = (int32_t)clip->tracks[0].joint;
    }
    marey_plot_curve *pc = calloc(clip->track_count ? clip->track_count : 1, sizeof *pc);
    char (*names)[160] = calloc(clip->track_count ? clip->track_count : 1, sizeof *names);
    uint32_t n = 0;
    if (!pc || !names) {
        rc = marey_cli_report("plot", MAREY_ERROR_OUT_OF_MEMORY, NULL);
        goto done;
    }
    const char *jname = joint >= 0 ? a->nodes[a->joint_nodes[joint]].name : NULL;
    for (uint32_t i = 0; i < clip->track_count; i++) {
        const marey_track *t = &clip->tracks[i];
        if ((int32_t)t->joint != joint || t->path >= MAREY_TRACK_PATH_COUNT) continue;
        if (channel && strcmp(channel, channel_names[t->path])) continue;
        snprintf(names[n], sizeof names[n], "%s %s", jname ? jname : "joint", channel_names[t->path]);
        pc[n].curve = &t->curve;
        pc[n].name = names[n];
        n++;
    }
    if (!n) {
        fprintf(stderr, "marey plot: %s: clip '%s' has no %s track on '%s'\n", input,
                clip->name ? clip->name : "?", channel ? channel : "", jname ? jname : "?");
        rc = 1;
        goto done;
    }
    char title[256];
    if (!opts->title) {
        const char *base = strrchr(input, '/');
        snprintf(title, sizeof title, "%s: clip '%s', %s (%s)", base ? base + 1 : input,
                 clip->name ? clip->name : "", jname ? jname : "",
                 marey_interp_name(pc[0].curve->interp));
        opts->title = title;
    }
    r = marey_cli_write_plot(output, pc, n, opts, &err);
    if (r != MAREY_OK)
        rc = marey_cli_report("plot", r, &err);
    else
        print_written(output, json);
done:
    free(pc);
    free(names);
    marey_asset_free(a);
    return rc;
}

int marey_cli_plot(int argc, char **argv)
{
    const char *input = NULL, *output = NULL, *clip = NULL, *joint = NULL;
    int channel_index = -1;
    bool quiet = false, json = false;
    marey_plot_options opts = {0};
    marey_cli_option options[] = {
        MAREY_CLI_OPT_OUTPUT(&output, "OUT.svg",
                             "output file, .svg or .png (default: FILE with .svg in place\n"
                             "of its extension; - for stdout)"),
        {"--clip", 0, MAREY_CLI_STRING, &clip, 0, 0, "asset: which clip (default 0)", "N|NAME", NULL, 0,
         NULL, NULL, 0},
        {"--joint", 0, MAREY_CLI_STRING, &joint, 0, 0,
         "asset: the joint (node) whose tracks to draw (default: the\nfirst animated)", "NAME", NULL,
         0, NULL, NULL, 0},
        {"--channel", 0, MAREY_CLI_CHOICE, &channel_index, 0, 0,
         "asset: only this channel (default: every channel of the joint)", "C",
         "translation|rotation|scale|weights", 0, NULL, NULL, 0},
        {"--derivative", 0, MAREY_CLI_FLAG, &opts.derivative, 0, 0, "add a panel with the time derivative",
         NULL, NULL, 0, NULL, NULL, 0},
        {"--samples", 0, MAREY_CLI_UINT, &opts.samples, 2, 1000000,
         "samples across the time range (default 600)", "N", NULL, 0, NULL, NULL, 0},
        {"--title", 0, MAREY_CLI_STRING, &opts.title, 0, 0, "a title above the plot", "TEXT", NULL, 0,
         NULL, NULL, 0},
        MAREY_CLI_OPT_JSON(&json),
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "plot",
        "FILE.json [-o OUT.(svg|png)] [--derivative] [--samples N] [--title TEXT]\n"
        "FILE.(gltf|glb|bvh) [--clip N|NAME] [--joint NAME] [--channel C] [-o OUT] ...",
        "Draws curves to SVG, or to PNG when OUT ends in .png (through the rsvg-convert\n"
        "program): axes with ticks, the curves, their keys and tangent handles.\n"
        "A .json file is the curve format of docs/curves.md (every curve is drawn). For an\n"
        "asset, the tracks of one clip are drawn, time on x. Prints the path written (with\n"
        "--json: {\"output\": PATH}).\n",
        "Exit status: 0 ok, 1 the file could not be loaded or written, 2 bad usage.\n",
        options, &input, 1, 0};
    int prc = marey_cli_parse(&spec, argc, argv);
    if (prc != MAREY_CLI_CONTINUE) return prc;
    const char *channel = channel_index >= 0 ? channel_names[channel_index] : NULL;
    if (!input) return marey_cli_usage_error("plot", "no input file");
    bool is_asset = marey_asset_format_from_path(input) != MAREY_FORMAT_UNKNOWN;
    if (!is_asset && (clip || joint || channel))
        return marey_cli_usage_error("plot", "--clip, --joint and --channel apply to .gltf/.glb/.bvh files");

    char *default_out = NULL;
    if (!output) {
        size_t n = strlen(input);
        default_out = malloc(n + 5);
        if (!default_out) return marey_cli_report("plot", MAREY_ERROR_OUT_OF_MEMORY, NULL);
        memcpy(default_out, input, n + 1);
        char *dot = strrchr(default_out, '.');
        if (dot && !strchr(dot, '/')) *dot = '\0';
        strcat(default_out, ".svg");
        output = default_out;
    }

    marey_error err = {0};
    if (is_asset) {
        int rc = plot_asset(input, output, clip, joint, channel, &opts, quiet, json);
        free(default_out);
        return rc;
    }
    marey_curve_set set;
    marey_result r = marey_curve_set_load_file(input, NULL, &set, &err);
    if (r != MAREY_OK) {
        free(default_out);
        return marey_cli_report("plot", r, &err);
    }
    marey_plot_curve *pc = calloc(set.count, sizeof *pc);
    if (!pc) {
        marey_curve_set_free(&set);
        free(default_out);
        return marey_cli_report("plot", MAREY_ERROR_OUT_OF_MEMORY, NULL);
    }
    for (uint32_t i = 0; i < set.count; i++) {
        pc[i].curve = &set.curves[i].curve;
        pc[i].name = set.curves[i].name;
    }
    r = marey_cli_write_plot(output, pc, set.count, &opts, &err);
    int rc = 0;
    if (r != MAREY_OK)
        rc = marey_cli_report("plot", r, &err);
    else
        print_written(output, json);
    free(pc);
    marey_curve_set_free(&set);
    free(default_out);
    return rc;
}
