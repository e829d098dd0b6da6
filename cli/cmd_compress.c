/* marey compress IN -o OUT.mcl: a clip of a glTF or BVH file compressed within an error
 * bound (marey_clip_compress), with what it measured. OUT.glb / OUT.gltf: the .mcl's kept
 * samples as a skeleton-only glTF (marey_mcl_to_asset_kept), rotations as normalised
 * integers where the bound allows (marey_mcl_quantize_rotations). */
#include "cli.h"

#include "marey/asset.h"
#include "marey/clip_compress.h"
#include "marey/gltf.h"
#include "marey/mcl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char marey_cli_compress_summary[] = "compress a clip (glTF, BVH) into a .mcl within an error bound";

/* OUT for clip `index` of an "all" run: the index before the extension (walk.mcl ->
 * walk.3.mcl). Returns a malloc'd string or NULL. */
static char *numbered_path(const char *out, uint32_t index)
{
    const char *slash = strrchr(out, '/');
    const char *dot = strrchr(out, '.');
    if (!dot || (slash && dot < slash)) dot = out + strlen(out);
    size_t head = (size_t)(dot - out), n = strlen(out) + 16;
    char *p = malloc(n);
    if (p) snprintf(p, n, "%.*s.%u%s", (int)head, out, index, dot);
    return p;
}

static double ratio_of(const marey_compress_stats *s)
{
    return s->compressed_size ? (double)s->raw_size / (double)s->compressed_size : 0;
}

/* The .mcl bytes as glTF: its kept samples as LINEAR keys, rotations as normalised
 * integers where the bound allows (marey_mcl_quantize_rotations, measured against the
 * source clip on its skeleton), unless float_keys. Reports the keys written through
 * *keys, the rotation key types and the error through *qs, and the file's size through
 * stats->compressed_size. */
static marey_result write_gltf(const char *path, const marey_buffer *mcl, const marey_skeleton *sk,
                               const marey_clip *source, bool float_keys, bool quiet, marey_compress_stats *st,
                               uint32_t *keys, marey_quantize_stats *qs, marey_error *err)
{
    marey_mcl *m = NULL;
    marey_asset *a = NULL;
    marey_result r = marey_mcl_load_memory(mcl->data, mcl->size, NULL, &m, err);
    if (r == MAREY_OK) r = marey_mcl_to_asset_kept(m, NULL, &a, err);
    if (r == MAREY_OK && !float_keys) r = marey_mcl_quantize_rotations(m, sk, source, a, qs, err);
    marey_mcl_free(m);
    if (r != MAREY_OK) {
        marey_asset_free(a);
        return r;
    }
    *keys = a->clips[0].track_count ? a->clips[0].tracks[0].curve.key_count : 0;
    marey_gltf_write_options go;
    memset(&go, 0, sizeof go);
    go.container = marey_cli_has_ext(path, ".gltf") ? MAREY_GLTF_CONTAINER_EMBEDDED : MAREY_GLTF_CONTAINER_GLB;
    go.warning = quiet ? NULL : marey_cli_warning;
    go.warning_user = (void *)path;
    go.normalized_rotations = !float_keys;
    marey_buffer b = {0};
    r = marey_gltf_write_memory(a, &go, &b, err);
    marey_asset_free(a);
    if (r == MAREY_OK) {
        r = marey_cli_write_file(path, b.data, b.size, err);
        st->compressed_size = b.size;
    }
    marey_buffer_free(&b);
    return r;
}

static void print_text(const char *in, const char *path, const marey_clip *clip, uint32_t index,
                       const marey_compress_stats *s, uint32_t keys, const marey_quantize_stats *q)
{
    printf("%s: clip %u %s -> %s\n", in, index, clip->name ? clip->name : "(unnamed)", path);
    printf("  %u joints, %u frames at %.6g Hz, %.6g s, %u segments\n", s->joint_count, s->frame_count,
           (double)s->sample_rate, (double)clip->duration, s->segment_count);
    if (keys && q)
        printf("  glTF: %u keys per animated channel (the kept samples); rotations: %u int16, %u int8, %u "
               "float32 (max %.6g, p99 %.6g; float32 keys: max %.6g)\n",
               keys, q->short_tracks, q->byte_tracks, q->float_tracks, (double)q->max_error,
               (double)q->p99_error, (double)q->float_max_error);
    else if (keys)
        printf("  glTF: %u keys per animated channel (the kept samples), float32\n", keys);
    printf("  size: %zu bytes (raw %zu bytes, ratio %.2f:1)\n", s->compressed_size, s->raw_size,
           ratio_of(s));
    printf("  error: max %.6g, p99 %.6g (bound %.6g at distance %.6g; skeleton height %.6g)\n",
           (double)s->max_error, (double)s->p99_error, (double)s->error, (double)s->distance,
           (double)s->height);
    printf("  channels: %u animated, %u constant, %u default; %u tracks left out\n",
           s->animated_channels, s->constant_channels, s->default_channels, s->skipped_tracks);
}

static void put_json(marey_cli_buf *b, const char *path, const marey_clip *clip, uint32_t index,
                     const marey_compress_stats *s, uint32_t keys, const marey_quantize_stats *q)
{
    marey_cli_buf_printf(b, "{\"index\":%u,", index);
    if (keys) marey_cli_buf_printf(b, "\"gltfKeys\":%u,", keys);
    if (keys && q)
        marey_cli_buf_printf(b,
                             "\"gltfRotations\":{\"int16\":%u,\"int8\":%u,\"float\":%u,\"maxError\":%.9g,"
                             "\"p99Error\":%.9g,\"floatMaxError\":%.9g},",
                             q->short_tracks, q->byte_tracks, q->float_tracks, (double)q->max_error,
                             (double)q->p99_error, (double)q->float_max_error);
    marey_cli_buf_printf(b, "\"name\":");
    marey_cli_buf_json_string(b, clip->name);
    marey_cli_buf_printf(b, ",\"output\":");
    marey_cli_buf_json_string(b, path);
    marey_cli_buf_printf(b,
                         ",\"joints\":%u,\"frames\":%u,\"segments\":%u,\"sampleRate\":%.9g,"
                         "\"duration\":%.9g,\"height\":%.9g,\"error\":%.9g,\"distance\":%.9g,"
                         "\"rawSize\":%zu,\"compressedSize\":%zu,\"ratio\":%.9g,"
                         "\"maxError\":%.9g,\"p99Error\":%.9g,\"animatedChannels\":%u,"
                         "\"constantChannels\":%u,\"defaultChannels\":%u,\"skippedTracks\":%u,"
                         "\"refinements\":%u}",
                         s->joint_count, s->frame_count, s->segment_count, (double)s->sample_rate,
                         (double)clip->duration, (double)s->height, (double)s->error,
                         (double)s->distance, s->raw_size, s->compressed_size, ratio_of(s),
                         (double)s->max_error, (double)s->p99_error, s->animated_channels,
                         s->constant_channels, s->default_channels, s->skipped_tracks,
                         s->refinements);
}

int marey_cli_compress(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *clip_arg = "0";
    bool json = false, quiet = false, float_keys = false;
    marey_compress_options co;
    memset(&co, 0, sizeof co);
    marey_cli_option table[] = {
        MAREY_CLI_OPT_OUTPUT(&out, "OUT", "the compressed clip, .mcl (or .glb, .gltf); required"),
        {"--error", 0, MAREY_CLI_FLOAT, &co.error, 0, INFINITY,
         "the bound E on the virtual vertices' displacement, in the\n"
         "file's units (default: skeleton height / 18000)",
         "E", NULL, MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        {"--distance", 0, MAREY_CLI_FLOAT, &co.distance, 0, INFINITY,
         "the virtual vertices' distance D from each joint, in the\n"
         "file's units (default: skeleton height / 60)",
         "D", NULL, MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        {"--clip", 0, MAREY_CLI_STRING, &clip_arg, 0, 0,
         "which clip (default 0); 'all' writes each clip to its own file,\n"
         "its index before OUT's extension (walk.mcl: walk.0.mcl, ...)",
         "N|NAME|all", NULL, 0, NULL, NULL, 0},
        {"--float-keys", 0, MAREY_CLI_FLAG, &float_keys, 0, 0,
         "glTF output: every key float32 (no normalised-integer rotations)", NULL, NULL, 0, NULL,
         NULL, 0},
        MAREY_CLI_OPT_JSON(&json),
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "compress", "IN.(gltf|glb|bvh) -o OUT.(mcl|glb|gltf) [--error E] [--distance D] [--clip N|NAME|all] [--float-keys] [--json]",
        "Compresses a clip of IN into a .mcl file: constant and default channels removed,\n"
        "rotations with w dropped, range reduction per clip and per 16-frame segment, a\n"
        "bit rate per track and segment and keyframe thinning, chosen against the error\n"
        "at virtual vertices D away from each joint along its three axes, in object space\n"
        "(ACL's metric). The result is decoded and measured at every grid frame and midway\n"
        "between; the size, the ratio to raw (10 float32 per joint per frame) and the\n"
        "maximum and 99th-percentile error are printed (or as JSON with --json).\n"
        "OUT.glb or OUT.gltf gets the .mcl's kept samples as keys, a skeleton-only glTF\n"
        "any viewer plays: rotations as normalised int16 (or int8) where the error,\n"
        "measured against IN track by track, stays within the bound, else float32\n"
        "(--float-keys: all float32); the figures are still the .mcl's, the size the\n"
        "glTF's, and the glTF line gives the rotation key types and their error.\n"
        "The output is written atomically.\n",
        "Exit status: 0 ok, 1 IN could not be loaded or compressed or OUT written,\n"
        "2 bad usage.\n",
        table, &in, 1, 0};
    int prc = marey_cli_parse(&spec, argc, argv);
    if (prc != MAREY_CLI_CONTINUE) return prc;
    if (!in) return marey_cli_usage_error("compress", "missing IN");
    if (!out) return marey_cli_usage_error("compress", "missing -o OUT.mcl");
    bool gltf = marey_cli_has_ext(out, ".glb") || marey_cli_has_ext(out, ".gltf");
    if (!marey_cli_has_ext(out, ".mcl") && !gltf)
        return marey_cli_usage_error("compress", "'%s': the output must be a .mcl, .glb or .gltf file", out);
    if (float_keys && !gltf)
        return marey_cli_usage_error("compress", "--float-keys is for a .glb or .gltf output, not '%s'", out);
    marey_asset *asset = NULL;
    marey_error err = {0};
    marey_result r = marey_cli_load_asset(in, quiet, &asset, &err);
    if (r != MAREY_OK) return marey_cli_report("compress", r, &err);
    uint32_t first = 0, last = 0;
    bool all = !strcmp(clip_arg, "all");
    if (asset->clip_count == 0) {
        fprintf(stderr, "marey compress: %s has no clips\n", in);
        marey_asset_free(asset);
        return 1;
    }
    if (all) {
        last = asset->clip_count - 1;
    } else {
        int32_t found = marey_cli_find_clip(asset, clip_arg);
        if (found < 0) {
            int rc = marey_cli_no_clip_error("compress", in, asset, clip_arg);
            marey_asset_free(asset);
            return rc;
        }
        first = last = (uint32_t)found;
    }
    marey_cli_buf b = {0};
    if (json) {
        marey_cli_buf_printf(&b, "{\"input\":");
        marey_cli_buf_json_string(&b, in);
        marey_cli_buf_printf(&b, ",\"clips\":[");
    }
    int rc = 0;
    for (uint32_t c = first; c <= last && !rc; c++) {
        const marey_clip *clip = &asset->clips[c];
        char *path = all ? numbered_path(out, c) : NULL;
        const char *target = all ? path : out;
        marey_buffer mcl = {0};
        marey_compress_stats st;
        memset(&st, 0, sizeof st);
        uint32_t keys = 0;
        marey_quantize_stats qs;
        memset(&qs, 0, sizeof qs);
        const marey_quantize_stats *qp = gltf && !float_keys ? &qs : NULL;
        memset(&err, 0, sizeof err);
        if (!target) {
            rc = marey_cli_report("compress", MAREY_ERROR_OUT_OF_MEMORY, NULL);
        } else if ((r = marey_clip_compress(&asset->skeleton, clip, &co, &mcl, &st, &err)) != MAREY_OK) {
            if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", in);
            rc = marey_cli_report("compress", r, &err);
        } else if ((r = gltf ? write_gltf(target, &mcl, &asset->skeleton, clip, float_keys, quiet, &st, &keys, &qs, &err)
                             : marey_mcl_write_file(target, &mcl, &err)) != MAREY_OK) {
            if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", target);
            rc = marey_cli_report("compress", r, &err);
        } else if (json) {
            if (c > first) marey_cli_buf_append(&b, ",", 1);
            put_json(&b, target, clip, c, &st, keys, qp);
        } else {
            print_text(in, target, clip, c, &st, keys, qp);
        }
        if (!rc && st.skipped_tracks)
            marey_cli_warn(quiet, in, "clip %u: %u morph-weight or unfit tracks left out", c,
                           st.skipped_tracks);
        marey_buffer_free(&mcl);
        free(path);
    }
    if (json && !rc) {
        marey_cli_buf_printf(&b, "]}\n");
        if (b.failed)
            rc = marey_cli_report("compress", MAREY_ERROR_OUT_OF_MEMORY, NULL);
        else if ((r = marey_cli_write_file("-", b.data, b.size, &err)) != MAREY_OK)
            rc = marey_cli_report("compress", r, &err);
    }
    marey_cli_buf_free(&b);
    marey_asset_free(asset);
    return rc;
}
