/* marey info FILE [--json]: what an asset file holds. */
#include "cli.h"

#include "marey/io.h"

#include "marey/asset.h"
#include "marey/bvh.h"
#include "marey/gltf.h"
#include "marey/mcl.h"

#include <stdio.h>
#include <string.h>

const char marey_cli_info_summary[] = "describe an asset (.gltf, .glb, .bvh, .obj, .urdf, .mcl): nodes, skins, meshes, clips";

/* An index in JSON: null when negative (none). */
static void index_or_null(marey_cli_buf *b, int32_t i)
{
    if (i >= 0)
        marey_cli_buf_printf(b, "%d", i);
    else
        marey_cli_buf_printf(b, "null");
}

/* ,"key":index (null when negative). */
static void json_index(marey_cli_buf *b, const char *key, int32_t i)
{
    marey_cli_buf_printf(b, ",\"%s\":", key);
    index_or_null(b, i);
}

static const char *interp_label(marey_interp i)
{
    switch (i) {
    case MAREY_INTERP_STEP: return "STEP";
    case MAREY_INTERP_LINEAR: return "LINEAR";
    case MAREY_INTERP_HERMITE: return "CUBICSPLINE";
    case MAREY_INTERP_BEZIER: return "BEZIER";
    case MAREY_INTERP_SQUAD: return "SQUAD";
    default: return "?";
    }
}


typedef struct mesh_stats {
    uint32_t vertices, influences, targets;
} mesh_stats;

static mesh_stats stats_of(const marey_mesh *m)
{
    mesh_stats s = {0, 0, 0};
    for (uint32_t k = 0; k < m->primitive_count; k++) {
        s.vertices += m->primitives[k].vertex_count;
        if (m->primitives[k].influence_count > s.influences)
            s.influences = m->primitives[k].influence_count;
        if (m->primitives[k].target_count > s.targets) s.targets = m->primitives[k].target_count;
    }
    return s;
}

/* Interpolation modes used by a clip, as a bit set over marey_interp. */
static unsigned clip_modes(const marey_clip *c)
{
    unsigned m = 0;
    for (uint32_t t = 0; t < c->track_count; t++) m |= 1u << c->tracks[t].curve.interp;
    return m;
}

static void print_text(const char *file, const marey_asset *a, const marey_mcl *mcl)
{
    printf("%s: %s\n", file, mcl ? "mcl" : marey_asset_format_name(a->format));
    if (mcl)
        printf("compressed: %zu bytes, %u frames every %.9g s, %u segments, %u animated channels, "
               "error bound %.6g at distance %.6g\n",
               mcl->size, mcl->frame_count, mcl->period, mcl->segment_count, mcl->track_count,
               (double)mcl->error, (double)mcl->distance);
    printf("nodes: %u\n", a->node_count);
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *n = &a->nodes[i];
        printf("  [%u] %s", i, n->name ? n->name : "(unnamed)");
        if (n->parent >= 0) printf("  parent %d", n->parent);
        if (n->mesh >= 0) printf("  mesh %d", n->mesh);
        if (n->skin >= 0) printf("  skin %d", n->skin);
        if (!n->in_scene) printf("  (not in the default scene)");
        printf("\n");
    }
    printf("skins: %u\n", a->skin_count);
    for (uint32_t i = 0; i < a->skin_count; i++)
        printf("  [%u] %s  %u joints\n", i, a->skins[i].name ? a->skins[i].name : "(unnamed)",
               a->skins[i].joint_count);
    printf("meshes: %u\n", a->mesh_count);
    for (uint32_t i = 0; i < a->mesh_count; i++) {
        const marey_mesh *m = &a->meshes[i];
        mesh_stats s = stats_of(m);
        printf("  [%u] %s  %u primitives, %u vertices, %u influences, %u morph targets\n", i,
               m->name ? m->name : "(unnamed)", m->primitive_count, s.vertices, s.influences,
               s.targets);
    }
    printf("clips: %u\n", a->clip_count);
    for (uint32_t i = 0; i < a->clip_count; i++) {
        const marey_clip *c = &a->clips[i];
        printf("  [%u] %s  %.6g s, %u channels,", i, c->name ? c->name : "(unnamed)",
               (double)c->duration, c->track_count);
        unsigned modes = clip_modes(c);
        for (int k = 0; k < MAREY_INTERP_COUNT; k++)
            if (modes & (1u << k)) printf(" %s", interp_label((marey_interp)k));
        printf("\n");
    }
    if (a->warning_count) {
        printf("warnings: %u\n", a->warning_count);
        for (uint32_t i = 0; i < a->warning_count; i++) printf("  %s\n", a->warnings[i].message);
    }
}

static void print_json(marey_cli_buf *b, const char *file, const marey_asset *a, const marey_mcl *mcl)
{
    marey_cli_buf_printf(b, "{\"file\":");
    marey_cli_buf_json_string(b, file);
    marey_cli_buf_printf(b, ",\"format\":\"%s\",", mcl ? "mcl" : marey_asset_format_name(a->format));
    if (mcl)
        marey_cli_buf_printf(b,
                             "\"compressed\":{\"size\":%zu,\"frames\":%u,\"period\":%.17g,"
                             "\"segments\":%u,\"animatedChannels\":%u,\"error\":%.9g,"
                             "\"distance\":%.9g},",
                             mcl->size, mcl->frame_count, mcl->period, mcl->segment_count,
                             mcl->track_count, (double)mcl->error, (double)mcl->distance);
    marey_cli_buf_printf(b, "\"nodes\":[");
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *n = &a->nodes[i];
        marey_cli_buf_printf(b, "%s{\"index\":%u,\"name\":", i ? "," : "", i);
        marey_cli_buf_json_string(b, n->name);
        json_index(b, "parent", n->parent);
        json_index(b, "mesh", n->mesh);
        json_index(b, "skin", n->skin);
        marey_cli_buf_printf(b, ",\"inScene\":%s}", n->in_scene ? "true" : "false");
    }
    marey_cli_buf_printf(b, "],\"skins\":[");
    for (uint32_t i = 0; i < a->skin_count; i++) {
        marey_cli_buf_printf(b, "%s{\"index\":%u,\"name\":", i ? "," : "", i);
        marey_cli_buf_json_string(b, a->skins[i].name);
        marey_cli_buf_printf(b, ",\"joints\":%u}", a->skins[i].joint_count);
    }
    marey_cli_buf_printf(b, "],\"meshes\":[");
    for (uint32_t i = 0; i < a->mesh_count; i++) {
        const marey_mesh *m = &a->meshes[i];
        marey_cli_buf_printf(b, "%s{\"index\":%u,\"name\":", i ? "," : "", i);
        marey_cli_buf_json_string(b, m->name);
        marey_cli_buf_printf(b, ",\"primitives\":[");
        for (uint32_t k = 0; k < m->primitive_count; k++) {
            const marey_primitive *p = &m->primitives[k];
            marey_cli_buf_printf(b,
                                 "%s{\"mode\":%d,\"vertices\":%u,\"indices\":%u,\"influences\":%u,"
                                 "\"morphTargets\":%u,\"material\":",
                                 k ? "," : "", (int)p->mode, p->vertex_count, p->index_count,
                                 p->influence_count, p->target_count);
            index_or_null(b, p->material);
            marey_cli_buf_printf(b, "}");
        }
        marey_cli_buf_printf(b, "]}");
    }
    marey_cli_buf_printf(b, "],\"clips\":[");
    for (uint32_t i = 0; i < a->clip_count; i++) {
        const marey_clip *c = &a->clips[i];
        marey_cli_buf_printf(b, "%s{\"index\":%u,\"name\":", i ? "," : "", i);
        marey_cli_buf_json_string(b, c->name);
        marey_cli_buf_printf(b, ",\"duration\":%.9g,\"channels\":%u,\"interpolations\":[",
                             (double)c->duration, c->track_count);
        unsigned modes = clip_modes(c);
        bool first = true;
        for (int k = 0; k < MAREY_INTERP_COUNT; k++)
            if (modes & (1u << k)) {
                marey_cli_buf_printf(b, "%s\"%s\"", first ? "" : ",", interp_label((marey_interp)k));
                first = false;
            }
        marey_cli_buf_printf(b, "],\"tracks\":[");
        for (uint32_t t = 0; t < c->track_count; t++) {
            const marey_track *tr = &c->tracks[t];
            const char *path = marey_track_path_name(tr->path);
            marey_cli_buf_printf(b, "%s{\"node\":%u,\"path\":\"%s\",\"interpolation\":\"%s\",\"keys\":%u}",
                                 t ? "," : "",
                                 a->joint_nodes ? a->joint_nodes[tr->joint] : tr->joint,
                                 path ? path : "?", interp_label(tr->curve.interp),
                                 tr->curve.key_count);
        }
        marey_cli_buf_printf(b, "]}");
    }
    marey_cli_buf_printf(b, "],\"warnings\":[");
    for (uint32_t i = 0; i < a->warning_count; i++) {
        if (i) marey_cli_buf_printf(b, ",");
        marey_cli_buf_json_string(b, a->warnings[i].message);
    }
    marey_cli_buf_printf(b, "]}\n");
}

int marey_cli_info(int argc, char **argv)
{
    const char *file = NULL;
    bool json = false, quiet = false;
    marey_cli_option options[] = {
        MAREY_CLI_OPT_JSON(&json),
        MAREY_CLI_OPT_PACKAGE_PATH("info"),
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "info", "FILE [--json]",
        "Prints the nodes, skins (joint counts), meshes (vertex counts, influences, morph\n"
        "targets), clips (name, duration, channels, interpolation modes) and the loader's\n"
        "warnings of FILE: .gltf or .glb (glTF 2.0), .bvh (motion capture), .obj, .urdf, .mcl\n"
        "(a compressed clip: its size, grid and bound too).\n"
        "The warnings are part of the output, so they are not printed to stderr too.\n",
        "Exit status: 0 ok, 1 the file could not be loaded, 2 bad usage.\n",
        options, &file, 1, 0};
    int prc = marey_cli_parse(&spec, argc, argv);
    if (prc != MAREY_CLI_CONTINUE) return prc;
    if (!file) return marey_cli_usage_error("info", "missing FILE");
    marey_asset *asset = NULL;
    marey_error err = {0};
    marey_mcl *mcl = NULL;
    marey_result r;
    if (marey_cli_has_ext(file, ".mcl")) {
        /* A compressed clip: what the header says, then the clip as an asset. */
        r = marey_mcl_load_file(file, NULL, &mcl, &err);
        if (r == MAREY_OK && (r = marey_mcl_to_asset(mcl, NULL, &asset, &err)) != MAREY_OK)
            snprintf(err.file, sizeof err.file, "%s", file);
    } else {
        r = marey_cli_load_asset(file, true, &asset, &err);
    }
    if (r != MAREY_OK) {
        marey_mcl_free(mcl);
        return marey_cli_report("info", r, &err);
    }
    int rc = 0;
    if (json) {
        marey_cli_buf b = {0};
        print_json(&b, file, asset, mcl);
        if (b.failed) {
            rc = marey_cli_report("info", MAREY_ERROR_OUT_OF_MEMORY, NULL);
        } else if (marey_cli_write_file("-", b.data, b.size, &err) != MAREY_OK) {
            rc = marey_cli_report("info", MAREY_ERROR_IO, &err);
        }
        marey_cli_buf_free(&b);
    } else {
        print_text(file, asset, mcl);
    }
    marey_asset_free(asset);
    marey_mcl_free(mcl);
    return rc;
}
