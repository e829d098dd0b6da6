/* marey sample FILE: node world matrices (and vertex positions) at chosen times, in the
 * JSON layout of the three.js reference outputs, so any two outputs compare with one
 * small script. */
#include "cli.h"

#include "marey/asset.h"
#include "marey/kinematics.h"
#include "marey/mcl.h"
#include "marey/player.h"
#include "marey/skeleton.h"
#include "marey/skin.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const char marey_cli_sample_summary[] = "sample an asset's clips: node world matrices and positions as JSON";


/* ---- sampling -------------------------------------------------------------------------- */

typedef struct sampler {
    const marey_asset *asset;
    marey_player player;
    marey_pose_options pose_options;
    void *scratch; /* for marey_pose_primitive, the largest any primitive needs */
    size_t scratch_size;
} sampler;

static uint32_t node_target_count(const marey_asset *a, const marey_node *n)
{
    if (n->mesh < 0 || !a->meshes[n->mesh].primitive_count) return 0;
    return a->meshes[n->mesh].primitives[0].target_count;
}

static bool sampler_init(sampler *s, const marey_asset *a, const marey_pose_options *po)
{
    memset(s, 0, sizeof *s);
    s->asset = a;
    s->pose_options = *po;
    if (marey_player_init(&s->player, a, NULL, NULL) != MAREY_OK) return false;
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *n = &a->nodes[i];
        if (n->mesh < 0) continue;
        for (uint32_t k = 0; k < a->meshes[n->mesh].primitive_count; k++) {
            size_t need = marey_pose_primitive_scratch_size(a, i, k, po);
            if (need > s->scratch_size) s->scratch_size = need;
        }
    }
    s->scratch = malloc(s->scratch_size ? s->scratch_size : 1);
    return s->scratch != NULL;
}

static void sampler_free(sampler *s)
{
    marey_player_free(&s->player);
    free(s->scratch);
}

/* The pose at time t of `clip` (NULL: the rest pose), then the world matrices. */
static bool sampler_eval(sampler *s, const marey_clip *clip, double t, marey_clip_wrap wrap,
                         bool normalize)
{
    /* Every track of a loaded clip fits the asset (the loader checks joints and weight
     * counts), so sampling cannot fail here. */
    (void)marey_player_evaluate(&s->player, clip, (float)t, wrap);
    if (normalize) {
        const marey_asset *a = s->asset;
        for (uint32_t j = 0; j < a->skeleton.joint_count; j++)
            s->player.pose[j].rotation = marey_quat_normalize(s->player.pose[j].rotation);
        marey_player_update_model(&s->player);
    }
    return true;
}

/* World-space positions of one primitive of node `node_index` (morph, then skinning or
 * the node's world matrix: marey_pose_primitive). */
static bool primitive_positions(const sampler *s, uint32_t node_index, uint32_t primitive,
                                float *out)
{
    return marey_pose_primitive(s->asset, s->player.model, &s->player.morph, node_index, primitive,
                                &s->pose_options, out, NULL, s->scratch, s->scratch_size,
                                NULL) == MAREY_OK;
}

/* ---- times ------------------------------------------------------------------------------ */

static int cmp_double(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return a < b ? -1 : a > b;
}

/* Sorts and removes exact duplicates. */
static size_t sort_unique(double *v, size_t n)
{
    qsort(v, n, sizeof *v, cmp_double);
    size_t m = 0;
    for (size_t i = 0; i < n; i++)
        if (m == 0 || v[i] != v[m - 1]) v[m++] = v[i];
    return m;
}

/* The reference oracle's automatic times: -0.1, 0, the first key, about six keys spread
 * over the clip with the midpoint and the 0.3141 point after each, the point 0.77 into the
 * last interval, the end, end + 0.37 and 1.5 end + 1. Keys are the union of every track's
 * key times (float values, compared in double as the oracle does). */
static double *auto_times(const marey_clip *clip, size_t *count)
{
    if (!clip) {
        double *t = malloc(sizeof *t);
        if (t) t[0] = 0;
        *count = 1;
        return t;
    }
    size_t nk = 0;
    for (uint32_t i = 0; i < clip->track_count; i++) nk += clip->tracks[i].curve.key_count;
    double *k = malloc((nk ? nk : 1) * sizeof *k);
    if (!k) return NULL;
    size_t n = 0;
    for (uint32_t i = 0; i < clip->track_count; i++)
        for (uint32_t j = 0; j < clip->tracks[i].curve.key_count; j++)
            k[n++] = (double)clip->tracks[i].curve.times[j];
    n = sort_unique(k, n);
    if (n == 0) k[n++] = 0;
    size_t cap = 8 + 3 * n, m = 0;
    double *t = malloc(cap * sizeof *t);
    if (!t) {
        free(k);
        return NULL;
    }
    double end = k[n - 1];
    t[m++] = -0.1;
    t[m++] = 0;
    t[m++] = k[0];
    t[m++] = end;
    t[m++] = end + 0.37;
    t[m++] = end * 1.5 + 1;
    size_t step = n / 6 > 1 ? n / 6 : 1;
    for (size_t i = 0; i < n; i += step) {
        t[m++] = k[i];
        if (i + 1 < n) {
            t[m++] = (k[i] + k[i + 1]) / 2;
            t[m++] = k[i] + 0.3141 * (k[i + 1] - k[i]);
        }
    }
    if (n > 1) t[m++] = k[n - 2] + 0.77 * (end - k[n - 2]);
    free(k);
    *count = sort_unique(t, m);
    return t;
}

/* ---- JSON output --------------------------------------------------------------------------- */


/* Values computed in float are printed with 9 significant digits (a float round trip). */
static void put_num(marey_cli_buf *b, double v)
{
    if (!isfinite(v)) {
        marey_cli_buf_printf(b, "null");
        return;
    }
    if (v == 0) v = 0; /* no "-0" */
    marey_cli_buf_printf(b, "%.9g", v);
}

static void put_floats(marey_cli_buf *b, const float *v, uint32_t n)
{
    marey_cli_buf_append(b, "[", 1);
    for (uint32_t i = 0; i < n; i++) {
        if (i) marey_cli_buf_append(b, ",", 1);
        put_num(b, v[i]);
    }
    marey_cli_buf_append(b, "]", 1);
}

static void put_index_or_null(marey_cli_buf *b, int32_t v)
{
    if (v >= 0)
        marey_cli_buf_printf(b, "%d", v);
    else
        marey_cli_buf_printf(b, "null");
}

typedef struct options {
    bool normalize;
    bool positions;
    marey_clip_wrap wrap;
    const double *times; /* NULL: automatic */
    size_t time_count;
} options;

static bool is_skinned(const marey_asset *a, const marey_node *n, const marey_primitive *p)
{
    return n->skin >= 0 && p->influence_count > 0;
}

static bool write_clip(marey_cli_buf *b, sampler *s, int32_t ci, const options *o)
{
    const marey_asset *a = s->asset;
    const marey_clip *clip = ci >= 0 ? &a->clips[ci] : NULL;
    marey_cli_buf_printf(b, "{\"clip\":");
    if (clip) {
        marey_cli_buf_printf(b, "{\"index\":%d,\"name\":", ci);
        if (clip->name)
            marey_cli_buf_json_string(b, clip->name);
        else
            marey_cli_buf_printf(b, "\"animation_%d\"", ci);
        marey_cli_buf_printf(b, ",\"duration\":");
        put_num(b, clip->duration);
        marey_cli_buf_printf(b, ",\"gltfName\":");
        marey_cli_buf_json_string(b, clip->name);
        marey_cli_buf_printf(b, "}");
    } else {
        marey_cli_buf_printf(b, "null");
    }
    /* Primitives of the nodes in the default scene, by node then primitive. */
    marey_cli_buf_printf(b, ",\"primitiveInfo\":[");
    bool first = true;
    size_t max_vertices = 0;
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *n = &a->nodes[i];
        if (!n->in_scene || n->mesh < 0) continue;
        const marey_mesh *m = &a->meshes[n->mesh];
        for (uint32_t k = 0; k < m->primitive_count; k++) {
            const marey_primitive *p = &m->primitives[k];
            if (p->vertex_count > max_vertices) max_vertices = p->vertex_count;
            marey_cli_buf_printf(b,
                                 "%s{\"node\":%u,\"mesh\":%d,\"primitive\":%u,\"skinned\":%s,"
                                 "\"vertexCount\":%u,\"morphTargets\":%u}",
                                 first ? "" : ",", i, n->mesh, k,
                                 is_skinned(a, n, p) ? "true" : "false", p->vertex_count,
                                 p->target_count);
            first = false;
        }
    }
    marey_cli_buf_printf(b, "],\"frames\":[");
    size_t nt = o->time_count;
    double *own = NULL;
    const double *times = o->times;
    if (!times) {
        own = auto_times(clip, &nt);
        if (!own) return false;
        times = own;
    }
    float *pos = malloc((max_vertices ? max_vertices : 1) * 3 * sizeof *pos);
    if (!pos) {
        free(own);
        return false;
    }
    for (size_t f = 0; f < nt; f++) {
        double t = times[f];
        if (!sampler_eval(s, clip, t, o->wrap, o->normalize)) {
            free(pos);
            free(own);
            return false;
        }
        marey_cli_buf_printf(b, "%s{\"t\":", f ? "," : "");
        put_num(b, t);
        marey_cli_buf_printf(b, ",\"actionTime\":");
        if (clip)
            put_num(b, marey_clip_local_time(clip, (float)t, o->wrap));
        else
            marey_cli_buf_printf(b, "null");
        marey_cli_buf_printf(b, ",\"nodes\":[");
        for (uint32_t i = 0; i < a->node_count; i++) {
            const marey_node *n = &a->nodes[i];
            if (i) marey_cli_buf_append(b, ",", 1);
            if (!n->in_scene) {
                marey_cli_buf_printf(b, "null");
                continue;
            }
            const marey_transform *tr = &s->player.pose[n->joint];
            marey_cli_buf_printf(b, "{\"index\":%u,\"world\":", i);
            put_floats(b, s->player.model[n->joint].m, 16);
            marey_cli_buf_printf(b, ",\"t\":");
            put_floats(b, &tr->translation.x, 3);
            marey_cli_buf_printf(b, ",\"r\":");
            put_floats(b, &tr->rotation.x, 4);
            marey_cli_buf_printf(b, ",\"s\":");
            put_floats(b, &tr->scale.x, 3);
            uint32_t k = node_target_count(a, n);
            if (k) {
                marey_cli_buf_printf(b, ",\"weights\":");
                put_floats(b, marey_player_node_weights(&s->player, i), k);
            }
            marey_cli_buf_printf(b, "}");
        }
        marey_cli_buf_printf(b, "],\"primitives\":[");
        first = true;
        for (uint32_t i = 0; o->positions && i < a->node_count; i++) {
            const marey_node *n = &a->nodes[i];
            if (!n->in_scene || n->mesh < 0) continue;
            const marey_mesh *m = &a->meshes[n->mesh];
            for (uint32_t k = 0; k < m->primitive_count; k++) {
                const marey_primitive *p = &m->primitives[k];
                marey_cli_buf_printf(b,
                                     "%s{\"node\":%u,\"mesh\":%d,\"primitive\":%u,\"skinned\":%s,"
                                     "\"count\":%u",
                                     first ? "" : ",", i, n->mesh, k,
                                     is_skinned(a, n, p) ? "true" : "false", p->vertex_count);
                first = false;
                if (primitive_positions(s, i, k, pos)) {
                    marey_cli_buf_printf(b, ",\"positions\":");
                    put_floats(b, pos, p->vertex_count * 3);
                }
                const float *w = marey_player_node_weights(&s->player, i);
                if (p->target_count && w) {
                    marey_cli_buf_printf(b, ",\"weights\":");
                    put_floats(b, w, p->target_count);
                }
                marey_cli_buf_printf(b, "}");
            }
        }
        marey_cli_buf_printf(b, "]}");
    }
    marey_cli_buf_printf(b, "],\"warnings\":[],\"check\":null}");
    free(pos);
    free(own);
    return true;
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

int marey_cli_sample(int argc, char **argv)
{
    const char *file = NULL, *clip_arg = "0", *out = "-";
    marey_cli_numbers times = {NULL, 0};
    options o = {false, true, MAREY_CLIP_CLAMP, NULL, 0};
    marey_pose_options pose_options;
    memset(&pose_options, 0, sizeof pose_options);
    int loop = 0, skinning = 0;
    bool no_positions = false, quiet = false;
    marey_cli_option table[] = {
        {"--clip", 0, MAREY_CLI_STRING, &clip_arg, 0, 0,
         "which clip (default 0); 'all' samples each clip from the\n"
         "rest pose; 'none' (or a file without clips) the rest pose",
         "N|NAME|all|none", NULL, 0, NULL, NULL, 0},
        {"--times", 0, MAREY_CLI_NUMBERS, &times, 0, 0,
         "seconds; default: -0.1, 0, key times, midpoints and 0.3141\n"
         "fractions between keys, the end, end+0.37, 1.5*end+1",
         "T,...", NULL, MAREY_CLI_NO_RANGE, NULL, NULL, 0},
        {"--loop", 0, MAREY_CLI_CHOICE, &loop, 0, 0,
         "clamp to [0, duration] (default) or wrap modulo duration", NULL, "once|repeat", 0, NULL,
         NULL, 0},
        {"--normalize-rotations", 0, MAREY_CLI_FLAG, &o.normalize, 0, 0,
         "normalise every node rotation before the matrices", NULL, NULL, 0, NULL, NULL, 0},
        {"--skinning", 0, MAREY_CLI_CHOICE, &skinning, 0, 0,
         "linear blend (default) or dual-quaternion skinning", NULL, "lbs|dqs", 0, NULL, NULL, 0},
        {"--influences", 0, MAREY_CLI_UINT, &pose_options.max_influences, 1, 64,
         "use only the first K influences per vertex (default: all;\n"
         "4 = JOINTS_0/WEIGHTS_0 only, as three.js does)",
         "K", NULL, 0, NULL, NULL, 0},
        {"--no-positions", 0, MAREY_CLI_FLAG, &no_positions, 0, 0, "leave the vertex positions out",
         NULL, NULL, 0, NULL, NULL, 0},
        MAREY_CLI_OPT_OUTPUT(&out, "OUT.json", "output file (default: standard output)"),
        MAREY_CLI_OPT_PACKAGE_PATH("sample"),
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "sample",
        "FILE [--clip N|NAME|all|none] [--times T,...] [--loop once|repeat] [options] [-o OUT.json]",
        "Samples FILE (.gltf, .glb, .bvh, .obj, .urdf, .mcl) and writes, as JSON, for every time, the\n"
        "world matrix and the local t, r, s of every node (null for nodes outside the default\n"
        "scene) and the world-space vertex positions of every primitive: morph targets,\n"
        "then skinning (or the node's world matrix). The output is always JSON.\n",
        "Exit status: 0 ok, 1 the file could not be loaded or written, 2 bad usage.\n",
        table, &file, 1, 0};
    int prc = marey_cli_parse(&spec, argc, argv);
    if (prc != MAREY_CLI_CONTINUE) {
        marey_cli_numbers_free(&times);
        return prc;
    }
    o.wrap = loop ? MAREY_CLIP_LOOP : MAREY_CLIP_CLAMP;
    o.positions = !no_positions;
    pose_options.method = skinning ? MAREY_SKINNING_DQS : MAREY_SKINNING_LBS;
    if (!file) {
        marey_cli_numbers_free(&times);
        return marey_cli_usage_error("sample", "missing FILE");
    }
    if (times.values) {
        o.times = times.values;
        o.time_count = times.count;
    }
    marey_asset *asset = NULL;
    marey_error err = {0};
    /* A compressed clip samples as its asset: its skeleton, one clip, keys at its grid. */
    marey_result r = marey_cli_has_ext(file, ".mcl") ? marey_mcl_load_asset_file(file, NULL, &asset, &err)
                                                     : marey_cli_load_asset(file, quiet, &asset, &err);
    if (r != MAREY_OK) {
        marey_cli_numbers_free(&times);
        return marey_cli_report("sample", r, &err);
    }
    /* Which clips: -1 stands for "no clip" (the rest pose). */
    int32_t first = 0, last = 0;
    if (!strcmp(clip_arg, "none") || asset->clip_count == 0) {
        first = last = -1;
    } else if (!strcmp(clip_arg, "all")) {
        first = 0;
        last = (int32_t)asset->clip_count - 1;
    } else {
        int32_t found = marey_cli_find_clip(asset, clip_arg);
        if (found < 0) {
            int rc = marey_cli_no_clip_error("sample", file, asset, clip_arg);
            marey_asset_free(asset);
            marey_cli_numbers_free(&times);
            return rc;
        }
        first = last = found;
    }
    sampler s;
    marey_cli_buf b = {0};
    bool ok = sampler_init(&s, asset, &pose_options);
    if (ok) {
        marey_cli_buf_printf(&b,
                             "{\"oracle\":{\"engine\":\"marey %s\",\"loop\":\"%s\","
                             "\"matrixOrder\":\"column-major\",\"normalizeRotations\":%s,\"args\":[",
                             marey_version_string(),
                             o.wrap == MAREY_CLIP_LOOP ? "LoopRepeat" : "LoopOnce+clampWhenFinished",
                             o.normalize ? "true" : "false");
        for (int i = 1; i < argc; i++) {
            if (i > 1) marey_cli_buf_append(&b, ",", 1);
            marey_cli_buf_json_string(&b, argv[i]);
        }
        marey_cli_buf_printf(&b, "]},\"model\":");
        marey_cli_buf_json_string(&b, base_name(file));
        marey_cli_buf_printf(&b, ",\"nodes\":[");
        for (uint32_t i = 0; i < asset->node_count; i++) {
            const marey_node *n = &asset->nodes[i];
            marey_cli_buf_printf(&b, "%s{\"index\":%u,\"name\":", i ? "," : "", i);
            marey_cli_buf_json_string(&b, n->name);
            marey_cli_buf_printf(&b, ",\"mesh\":");
            put_index_or_null(&b, n->mesh);
            marey_cli_buf_printf(&b, ",\"skin\":");
            put_index_or_null(&b, n->skin);
            marey_cli_buf_printf(&b, "}");
        }
        marey_cli_buf_printf(&b, "],\"clips\":[");
        for (int32_t c = first; ok && c <= last; c++) {
            if (c > first) marey_cli_buf_append(&b, ",", 1);
            ok = write_clip(&b, &s, c, &o);
        }
        marey_cli_buf_printf(&b, "]}\n");
    }
    int rc = 0;
    if (!ok || b.failed) {
        rc = marey_cli_report("sample", MAREY_ERROR_OUT_OF_MEMORY, NULL);
    } else if ((r = marey_cli_write_file(out, b.data, b.size, &err)) != MAREY_OK) {
        rc = marey_cli_report("sample", r, &err);
    }
    marey_cli_buf_free(&b);
    sampler_free(&s);
    marey_asset_free(asset);
    marey_cli_numbers_free(&times);
    return rc;
}
