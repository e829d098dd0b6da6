/* marey retarget SOURCE --to CHARACTER -o OUT: puts the motion of SOURCE (BVH, or glTF
 * with clips) on a skinned glTF character (marey/retarget.h), writing the character with
 * the new clips (glTF/GLB) or its skeleton with one clip (BVH). */
#include "cli.h"

#include "marey/asset.h"
#include "marey/bvh.h"
#include "marey/gltf.h"
#include "marey/io.h"
#include "marey/retarget.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <errno.h>
#include <string.h>

const char marey_cli_retarget_summary[] = "put a motion (BVH, glTF) on a skinned glTF character";

#define CMD "retarget"

/* A joint's name as print-map and messages show it: its name, or "#N" with its node
 * index (glTF) or joint index for unnamed joints. */
static const char *joint_label(const marey_asset *a, uint32_t j, char *buf, size_t size)
{
    const char *n = a->skeleton.names ? a->skeleton.names[j] : NULL;
    if (n && n[0]) return n;
    snprintf(buf, size, "#%u", a->joint_nodes ? a->joint_nodes[j] : j);
    return buf;
}

/* The joint a map file names: a name, or "#N" (node N of a glTF, joint N otherwise). */
static int32_t find_joint(const marey_asset *a, const char *name)
{
    if (name[0] == '#' && name[1]) {
        char *end = NULL;
        unsigned long v = strtoul(name + 1, &end, 10);
        if (end && !*end) {
            if (a->joint_nodes) {
                return v < a->node_count ? (int32_t)a->nodes[v].joint : -1;
            }
            return v < a->skeleton.joint_count ? (int32_t)v : -1;
        }
    }
    return marey_skeleton_find(&a->skeleton, name);
}

/* ---- the map file: one JSON object, {"target joint": "source joint" | null, ...} ---- */

typedef struct map_parser {
    const char *s, *end;
    uint32_t line;
} map_parser;

static void skip_ws(map_parser *p)
{
    while (p->s < p->end && (*p->s == ' ' || *p->s == '\t' || *p->s == '\r' || *p->s == '\n')) {
        if (*p->s == '\n') p->line++;
        p->s++;
    }
}

/* A JSON string into out (malloc'd); false on bad syntax. */
static bool parse_string(map_parser *p, char **out)
{
    if (p->s >= p->end || *p->s != '"') return false;
    p->s++;
    size_t cap = 32, len = 0;
    char *b = malloc(cap);
    if (!b) return false;
    while (p->s < p->end && *p->s != '"') {
        unsigned c = (unsigned char)*p->s++;
        if (c < 0x20) break;
        if (c == '\\') {
            if (p->s >= p->end) break;
            char e = *p->s++;
            unsigned cp = 0;
            switch (e) {
            case '"': case '\\': case '/': c = (unsigned char)e; break;
            case 'n': c = '\n'; break;
            case 't': c = '\t'; break;
            case 'r': c = '\r'; break;
            case 'b': c = '\b'; break;
            case 'f': c = '\f'; break;
            case 'u':
                for (int i = 0; i < 4; i++) {
                    char h = p->s < p->end ? *p->s++ : 0;
                    cp <<= 4;
                    if (h >= '0' && h <= '9') cp |= (unsigned)(h - '0');
                    else if (h >= 'a' && h <= 'f') cp |= (unsigned)(h - 'a' + 10);
                    else if (h >= 'A' && h <= 'F') cp |= (unsigned)(h - 'A' + 10);
                    else { free(b); return false; }
                }
                c = cp;
                break;
            default: free(b); return false;
            }
        }
        char enc[4];
        size_t n = 0;
        if (c < 0x80) enc[n++] = (char)c;
        else if (c < 0x800) enc[n++] = (char)(0xC0 | (c >> 6)), enc[n++] = (char)(0x80 | (c & 0x3F));
        else enc[n++] = (char)(0xE0 | (c >> 12)), enc[n++] = (char)(0x80 | ((c >> 6) & 0x3F)),
             enc[n++] = (char)(0x80 | (c & 0x3F));
        if (len + n + 1 > cap) {
            cap *= 2;
            char *nb = realloc(b, cap);
            if (!nb) { free(b); return false; }
            b = nb;
        }
        memcpy(b + len, enc, n);
        len += n;
    }
    if (p->s >= p->end || *p->s != '"') { free(b); return false; }
    p->s++;
    b[len] = '\0';
    *out = b;
    return true;
}

/* Applies the map file to `map`. Names that are in neither skeleton are all listed. */
static int apply_map_file(const char *path, const marey_asset *src, const marey_asset *tgt,
                          marey_retarget_map *map)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "marey " CMD ": %s: cannot open the map file: %s\n", path, strerror(errno));
        return 1;
    }
    marey_cli_buf text = {0};
    char chunk[4096];
    size_t got;
    while ((got = fread(chunk, 1, sizeof chunk, f)) > 0) marey_cli_buf_append(&text, chunk, got);
    fclose(f);
    if (text.failed) {
        marey_cli_buf_free(&text);
        fprintf(stderr, "marey " CMD ": %s: out of memory reading the map\n", path);
        return 1;
    }
    map_parser p = {text.data ? text.data : "", (text.data ? text.data : "") + text.size, 1};
    marey_cli_buf missing = {0};
    uint32_t missing_count = 0, entries = 0;
    int rc = 0;
    skip_ws(&p);
    if (p.s >= p.end || *p.s != '{') goto syntax;
    p.s++;
    skip_ws(&p);
    if (p.s < p.end && *p.s == '}') p.s++;
    else
        for (;;) {
            char *key = NULL, *val = NULL;
            skip_ws(&p);
            if (!parse_string(&p, &key)) goto syntax;
            skip_ws(&p);
            if (p.s >= p.end || *p.s != ':') { free(key); goto syntax; }
            p.s++;
            skip_ws(&p);
            if (p.end - p.s >= 4 && memcmp(p.s, "null", 4) == 0) p.s += 4;
            else if (!parse_string(&p, &val)) { free(key); goto syntax; }
            entries++;
            int32_t tj = find_joint(tgt, key);
            int32_t sj = val ? find_joint(src, val) : -1;
            if (tj < 0) {
                marey_cli_buf_printf(&missing, "%starget joint '%s'", missing_count++ ? ", " : "", key);
            }
            if (val && sj < 0) {
                marey_cli_buf_printf(&missing, "%ssource joint '%s'", missing_count++ ? ", " : "", val);
            }
            if (tj >= 0 && (sj >= 0 || !val)) marey_retarget_map_set(map, &src->skeleton, (uint32_t)tj, sj);
            free(key);
            free(val);
            skip_ws(&p);
            if (p.s < p.end && *p.s == ',') { p.s++; continue; }
            if (p.s < p.end && *p.s == '}') { p.s++; break; }
            goto syntax;
        }
    skip_ws(&p);
    if (p.s != p.end) goto syntax;
    if (missing_count) {
        fprintf(stderr, "marey " CMD ": %s: the map names %u joint%s that do not exist: %s\n", path,
                missing_count, missing_count == 1 ? "" : "s", missing.data ? missing.data : "");
        rc = 1;
    } else if (entries == 0) {
        fprintf(stderr, "marey " CMD ": %s: the map is empty\n", path);
        rc = 1;
    }
    marey_cli_buf_free(&missing);
    marey_cli_buf_free(&text);
    return rc;
syntax:
    fprintf(stderr,
            "marey " CMD ": %s:%u: not a map: expected one JSON object {\"target joint\": \"source joint\" or null, ...}\n",
            path, p.line);
    marey_cli_buf_free(&missing);
    marey_cli_buf_free(&text);
    return 1;
}

/* ---- --print-map ---- */

static void print_map(const marey_retarget_map *map, const marey_asset *src, const marey_asset *tgt,
                      bool json)
{
    char b1[32], b2[32];
    const marey_retarget_roles *sr = &map->source_roles, *tr = &map->target_roles;
    if (json) {
        marey_cli_buf b = {0};
        marey_cli_buf_printf(&b, "{\"sourceConvention\":\"%s\",\"targetConvention\":\"%s\",\"joints\":[",
                             sr->convention, tr->convention);
        for (uint32_t k = 0; k < map->target_joint_count; k++) {
            marey_cli_buf_printf(&b, "%s{\"target\":", k ? "," : "");
            marey_cli_buf_json_string(&b, joint_label(tgt, k, b1, sizeof b1));
            marey_cli_buf_printf(&b, ",\"source\":");
            if (map->source[k] >= 0) marey_cli_buf_json_string(&b, joint_label(src, (uint32_t)map->source[k], b2, sizeof b2));
            else marey_cli_buf_printf(&b, "null");
            marey_cli_buf_printf(&b, ",\"role\":\"%s\",\"how\":\"%s\"}", marey_retarget_role_name(tr->role[k]),
                                 marey_retarget_match_name(map->source[k] >= 0 ? map->how[k] : MAREY_RETARGET_MATCH_NONE));
        }
        marey_cli_buf_printf(&b, "]}\n");
        if (!b.failed) fwrite(b.data, 1, b.size, stdout);
        marey_cli_buf_free(&b);
        return;
    }
    printf("source names: %s; target names: %s\n", sr->convention, tr->convention);
    for (uint32_t k = 0; k < map->target_joint_count; k++) {
        uint8_t role = tr->role[k];
        const char *tl = joint_label(tgt, k, b1, sizeof b1);
        if (map->source[k] >= 0) {
            const char *why = map->how[k] == MAREY_RETARGET_MATCH_MAP ? "from the map"
                              : map->how[k] == MAREY_RETARGET_MATCH_TOPOLOGY ? "by topology" : "by name";
            if (role == MAREY_RETARGET_ROLE_SPINE || role == MAREY_RETARGET_ROLE_NECK)
                printf("  %-24s <- %-24s %s %u/%u, %s\n", tl, joint_label(src, (uint32_t)map->source[k], b2, sizeof b2),
                       marey_retarget_role_name(role), tr->chain_index[k] + 1u,
                       role == MAREY_RETARGET_ROLE_SPINE ? tr->spine_count : tr->neck_count, why);
            else
                printf("  %-24s <- %-24s %s, %s\n", tl, joint_label(src, (uint32_t)map->source[k], b2, sizeof b2),
                       marey_retarget_role_name(role), why);
        } else if (role != MAREY_RETARGET_ROLE_NONE) {
            printf("  %-24s    (left out: the source has no %s)\n", tl, marey_retarget_role_name(role));
        } else {
            printf("  %-24s    (left out: no humanoid role; keeps its rest pose)\n", tl);
        }
    }
    /* Source joints with a role that nothing follows. */
    for (uint32_t j = 0; j < src->skeleton.joint_count; j++) {
        if (sr->role[j] == MAREY_RETARGET_ROLE_NONE) continue;
        bool used = false;
        for (uint32_t k = 0; k < map->target_joint_count && !used; k++) used = map->source[k] == (int32_t)j;
        if (!used)
            printf("  source %-17s    (left out: the target has no joint for this %s)\n",
                   joint_label(src, j, b2, sizeof b2), marey_retarget_role_name(sr->role[j]));
    }
}

/* The key rate of a clip (its densest track), or 30. */
static float key_rate(const marey_clip *c)
{
    float rate = 0;
    for (uint32_t i = 0; i < c->track_count; i++) {
        const marey_curve *cv = &c->tracks[i].curve;
        if (cv->key_count < 2) continue;
        float span = cv->times[cv->key_count - 1] - cv->times[0];
        if (span > 0) rate = fmaxf(rate, (float)(cv->key_count - 1) / span);
    }
    return rate > 0 ? rate : 30;
}

/* --source-rest / --target-rest: "rest" (NULL) or a frame of the asset's first (chosen)
 * clip, sampled into pose. */
static int reference_pose(const char *opt, const char *value, const marey_asset *a, const marey_clip *clip,
                          marey_transform **pose)
{
    *pose = NULL;
    if (!value || strcmp(value, "rest") == 0) return 0;
    double frame;
    if (marey_cli_parse_double(CMD, opt, value, 0, 1e9, 0, &frame) != 0) return 2;
    if (frame != floor(frame)) return marey_cli_usage_error(CMD, "%s takes 'rest' or a frame number, not '%s'", opt, value);
    if (!clip) return marey_cli_usage_error(CMD, "%s %s: that file has no clip to take a frame from", opt, value);
    float t = (float)frame / key_rate(clip);
    if (t > clip->duration + 1e-4f)
        return marey_cli_usage_error(CMD, "%s %s: the clip has frames 0 to %.0f", opt, value,
                                     floor(clip->duration * key_rate(clip) + 1e-3));
    *pose = malloc((a->skeleton.joint_count ? a->skeleton.joint_count : 1) * sizeof **pose);
    if (!*pose) return 1;
    marey_skeleton_rest_pose(&a->skeleton, *pose);
    (void)marey_clip_sample(clip, t, MAREY_CLIP_CLAMP, NULL, *pose, a->skeleton.joint_count, NULL);
    return 0;
}

static void json_report(marey_cli_buf *b, const marey_clip *clip, const marey_retarget_report *rep,
                        const marey_asset *src, const marey_asset *tgt)
{
    char b1[32], b2[32];
    marey_cli_buf_printf(b, "{\"name\":");
    marey_cli_buf_json_string(b, clip->name);
    marey_cli_buf_printf(b,
                         ",\"frames\":%u,\"sampleRate\":%g,\"sourceLegLength\":%g,\"targetLegLength\":%g,"
                         "\"scale\":%g,\"meanCosine\":%.6f,\"minCosine\":%.6f,\"sourceFootSlide\":%.6f,"
                         "\"resultFootSlide\":%.6f,\"worstPenetration\":%g,\"unreachableFrames\":%u,\"bones\":[",
                         rep->frame_count, (double)rep->sample_rate, (double)rep->source_leg_length,
                         (double)rep->target_leg_length, (double)rep->scale, (double)rep->mean_cosine,
                         (double)rep->min_cosine, (double)rep->source_foot_slide, (double)rep->result_foot_slide,
                         (double)rep->worst_penetration, rep->unreachable_frames);
    for (uint32_t i = 0; i < rep->bone_count; i++) {
        const marey_retarget_bone_quality *q = &rep->bones[i];
        marey_cli_buf_printf(b, "%s{\"target\":", i ? "," : "");
        marey_cli_buf_json_string(b, joint_label(tgt, q->target_joint, b1, sizeof b1));
        marey_cli_buf_printf(b, ",\"source\":");
        marey_cli_buf_json_string(b, joint_label(src, (uint32_t)q->source_joint, b2, sizeof b2));
        marey_cli_buf_printf(b, ",\"meanCosine\":%.6f,\"minCosine\":%.6f}", (double)q->mean_cosine,
                             (double)q->min_cosine);
    }
    static const char *const limbs[] = {"left foot", "right foot", "left hand", "right hand"};
    marey_cli_buf_printf(b, "],\"contacts\":[");
    for (uint32_t i = 0; i < rep->contact_count; i++) {
        const marey_retarget_contact *c = &rep->contacts[i];
        marey_cli_buf_printf(b, "%s{\"limb\":\"%s\",\"first\":%u,\"last\":%u,\"sourceSlide\":%g,\"resultSlide\":%g}",
                             i ? "," : "", limbs[c->limb], c->first, c->last, (double)c->source_slide,
                             (double)c->result_slide);
    }
    marey_cli_buf_printf(b, "]}");
}

int marey_cli_retarget(int argc, char **argv)
{
    const char *in = NULL, *to = NULL, *out = NULL, *map_file = NULL, *clip_sel = "all";
    const char *source_rest = NULL, *target_rest = NULL;
    int contacts_choice = 0;
    bool quiet = false, json = false, print = false, no_align = false;
    float rate = 0;
    marey_cli_option options[] = {
        {"--to", 0, MAREY_CLI_STRING, &to, 0, 0, "the character: a .glb or .gltf with a skinned mesh", "CHARACTER",
         NULL, 0, NULL, NULL, 0},
        MAREY_CLI_OPT_OUTPUT(&out, "OUT", "the .glb, .gltf (character and clips) or .bvh (skeleton, one clip)"),
        {"--map", 0, MAREY_CLI_STRING, &map_file, 0, 0,
         "JSON {\"target joint\": \"source joint\" or null, ...} over the\n"
         "automatic map; \"#N\" names node N of a glTF (joint N of a BVH)",
         "FILE", NULL, 0, NULL, NULL, 0},
        {"--clip", 0, MAREY_CLI_STRING, &clip_sel, 0, 0, "which source clip: an index, a name or all (default)",
         "N|NAME|all", NULL, 0, NULL, NULL, 0},
        {"--print-map", 0, MAREY_CLI_FLAG, &print, 0, 0,
         "print what was matched and what was left out, and why\n(on stdout; alone, without -o, nothing else is done)",
         NULL, NULL, 0, NULL, NULL, 0},
        {"--contacts", 0, MAREY_CLI_CHOICE, &contacts_choice, 0, 0,
         "which contacts of the source to keep with IK (default feet)", NULL, "feet|hands|all|none", 0, NULL, NULL, 0},
        {"--source-rest", 0, MAREY_CLI_STRING, &source_rest, 0, 0,
         "the source's reference pose: rest (default) or a frame of its clip", "rest|FRAME", NULL, 0, NULL, NULL, 0},
        {"--target-rest", 0, MAREY_CLI_STRING, &target_rest, 0, 0,
         "the character's reference pose: rest (default) or a frame of its\nfirst clip",
         "rest|FRAME", NULL, 0, NULL, NULL, 0},
        {"--no-align", 0, MAREY_CLI_FLAG, &no_align, 0, 0,
         "do not align the bone directions of the two reference poses\n(for poses that already agree)", NULL, NULL,
         0, NULL, NULL, 0},
        {"--rate", 0, MAREY_CLI_FLOAT, &rate, 0, 1000, "keys per second of the result (default: the source's)", "HZ",
         NULL, MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        MAREY_CLI_OPT_JSON(&json),
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        CMD,
        "SOURCE.(bvh|glb|gltf) --to CHARACTER.(glb|gltf) -o OUT.(glb|gltf|bvh)\n"
        "    [--map FILE] [--clip N|NAME|all] [--print-map] [--contacts feet|hands|all|none] [options]",
        "Puts the motion of SOURCE on the character. Joints are matched by their names (Mixamo,\n"
        "CMU, Biovision, HumanIK, VRM, Unreal, Biped conventions) or, failing that, by the\n"
        "shape of the tree; --map overrides. Rotations are carried over relative to each\n"
        "skeleton's reference pose in world-aligned frames (a T-pose motion on an A-pose\n"
        "character works), the hips' travel is scaled by the ratio of leg lengths, bone\n"
        "lengths stay the character's, and planted feet stay planted (two-bone IK).\n"
        "OUT (written atomically) holds the character's meshes, skin and materials with the\n"
        "retargeted clips in place of its own; a .bvh OUT holds its skeleton and one clip.\n"
        "Reports on stderr, or as JSON on stdout with --json; see docs/retarget.md.",
        "Exit status: 0 ok, 1 an input could not be loaded or used (no humanoid found, a map\n"
        "naming missing joints, a clip shorter than a frame, no skin) or OUT written, 2 bad usage.\n",
        options, &in, 1, 0};
    int prc = marey_cli_parse(&spec, argc, argv);
    if (prc != MAREY_CLI_CONTINUE) return prc;
    if (!in) return marey_cli_usage_error(CMD, "needs a SOURCE (.bvh, .glb, .gltf)");
    if (!to) return marey_cli_usage_error(CMD, "needs --to CHARACTER.(glb|gltf)");
    if (!out && !print) return marey_cli_usage_error(CMD, "needs -o OUT.(glb|gltf|bvh) (or --print-map)");
    if (!marey_cli_has_ext(to, ".glb") && !marey_cli_has_ext(to, ".gltf"))
        return marey_cli_usage_error(CMD, "'%s': the character must be a .glb or .gltf", to);
    bool bvh_out = out && marey_cli_has_ext(out, ".bvh");
    if (out && !bvh_out && !marey_cli_has_ext(out, ".glb") && !marey_cli_has_ext(out, ".gltf"))
        return marey_cli_usage_error(CMD, "'%s': the output must be .glb, .gltf or .bvh", out);

    marey_error err;
    memset(&err, 0, sizeof err);
    marey_asset *src = NULL, *tgt = NULL;
    marey_result r = marey_cli_load_asset(in, quiet, &src, &err);
    if (r != MAREY_OK) return marey_cli_report(CMD, r, &err);
    memset(&err, 0, sizeof err);
    r = marey_cli_load_asset(to, quiet, &tgt, &err);
    if (r != MAREY_OK) {
        marey_asset_free(src);
        return marey_cli_report(CMD, r, &err);
    }
    int rc = 0;
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_transform *sref = NULL, *tref = NULL;
    marey_clip *clips = NULL;
    uint32_t *picked = NULL, npicked = 0;
    marey_cli_buf report = {0};

    if (tgt->skin_count == 0) {
        fprintf(stderr, "marey " CMD ": %s: the character has no skin (no skinned mesh): retarget needs a rigged character\n", to);
        rc = 1;
        goto done;
    }
    if (src->clip_count == 0) {
        fprintf(stderr, "marey " CMD ": %s: the source has no motion (no clip)\n", in);
        rc = 1;
        goto done;
    }
    /* Which clips. */
    picked = malloc(src->clip_count * sizeof *picked);
    if (!picked) { rc = 1; goto done; }
    if (strcmp(clip_sel, "all") == 0) {
        for (uint32_t i = 0; i < src->clip_count; i++) picked[npicked++] = i;
    } else {
        char *end = NULL;
        unsigned long v = strtoul(clip_sel, &end, 10);
        if (end && !*end && clip_sel[0] >= '0' && clip_sel[0] <= '9') {
            if (v >= src->clip_count) {
                rc = marey_cli_usage_error(CMD, "--clip %s: the source has %u clip%s (0 to %u)", clip_sel,
                                           src->clip_count, src->clip_count == 1 ? "" : "s", src->clip_count - 1);
                goto done;
            }
            picked[npicked++] = (uint32_t)v;
        } else {
            for (uint32_t i = 0; i < src->clip_count; i++)
                if (src->clips[i].name && strcmp(src->clips[i].name, clip_sel) == 0) picked[npicked++] = i;
            if (!npicked) {
                rc = marey_cli_usage_error(CMD, "--clip %s: the source has no clip of that name", clip_sel);
                goto done;
            }
        }
    }
    if (bvh_out && npicked > 1) {
        rc = marey_cli_usage_error(CMD, "a .bvh holds one clip and the source has %u: pick one with --clip", npicked);
        goto done;
    }
    rc = reference_pose("--source-rest", source_rest, src, &src->clips[picked[0]], &sref);
    if (rc == 0) rc = reference_pose("--target-rest", target_rest, tgt, tgt->clip_count ? &tgt->clips[0] : NULL, &tref);
    if (rc) goto done;

    /* The map: automatic, then the file's entries over it. */
    marey_retarget_map map;
    memset(&err, 0, sizeof err);
    r = marey_retarget_map_auto(&src->skeleton, &tgt->skeleton, &arena, &map, &err);
    if (r != MAREY_OK && !(r == MAREY_ERROR_INVALID_DATA && map.source)) {
        rc = marey_cli_report(CMD, r, &err);
        goto done;
    }
    if (map_file) {
        rc = apply_map_file(map_file, src, tgt, &map);
        if (rc) goto done;
        r = MAREY_OK;
    }
    if (print) print_map(&map, src, tgt, json && !out);
    if (r != MAREY_OK) {
        /* Say which file lacks a humanoid. */
        bool source_side = strstr(err.message, "source") != NULL;
        fprintf(stderr, "marey " CMD ": %s: %s (give the joints with --map FILE)\n", source_side ? in : to, err.message);
        rc = 1;
        goto done;
    }
    memset(&err, 0, sizeof err);
    r = marey_retarget_map_check(&map, &src->skeleton, &tgt->skeleton, &err);
    if (r != MAREY_OK) {
        fprintf(stderr, "marey " CMD ": %s: %s\n", map_file ? map_file : to, err.message);
        rc = 1;
        goto done;
    }
    if (!out) goto done;

    marey_retarget_options ro;
    memset(&ro, 0, sizeof ro);
    ro.source_reference = sref;
    ro.target_reference = tref;
    ro.no_alignment = no_align;
    ro.sample_rate = rate;
    ro.no_foot_contacts = contacts_choice == 1 || contacts_choice == 3;
    ro.hand_contacts = contacts_choice == 1 || contacts_choice == 2;
    clips = calloc(npicked, sizeof *clips);
    if (!clips) { rc = 1; goto done; }
    double t0 = marey_cli_now_seconds();
    if (json) marey_cli_buf_printf(&report, "{\"source\":");
    if (json) marey_cli_buf_json_string(&report, in);
    if (json) marey_cli_buf_printf(&report, ",\"character\":");
    if (json) marey_cli_buf_json_string(&report, to);
    if (json) marey_cli_buf_printf(&report, ",\"output\":");
    if (json) marey_cli_buf_json_string(&report, out);
    if (json) marey_cli_buf_printf(&report, ",\"sourceConvention\":\"%s\",\"targetConvention\":\"%s\",\"clips\":[",
                                   map.source_roles.convention, map.target_roles.convention);
    for (uint32_t i = 0; i < npicked; i++) {
        const marey_clip *c = &src->clips[picked[i]];
        marey_retarget_report rep;
        memset(&err, 0, sizeof err);
        r = marey_retarget_clip(&src->skeleton, c, &tgt->skeleton, &map, &ro, &arena, &clips[i], &rep, &err);
        if (r != MAREY_OK) {
            if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", in);
            rc = marey_cli_report(CMD, r, &err);
            goto done;
        }
        if (!clips[i].name || !clips[i].name[0]) {
            char nm[32];
            snprintf(nm, sizeof nm, "clip%u", picked[i]);
            clips[i].name = marey_arena_strdup(&arena, nm);
        }
        if (json) {
            if (i) marey_cli_buf_printf(&report, ",");
            json_report(&report, &clips[i], &rep, src, tgt);
        } else if (!quiet) {
            fprintf(stderr,
                    "marey " CMD ": %s: %u frames at %g Hz, scale %.4g, %u bones agree to a mean cosine of %.4f "
                    "(least %.4f), %u contacts, foot slide %.2f%% of the leg in the source, %.2f%% in the result\n",
                    clips[i].name, rep.frame_count, (double)rep.sample_rate, (double)rep.scale, rep.bone_count,
                    (double)rep.mean_cosine, (double)rep.min_cosine, rep.contact_count,
                    100.0 * rep.source_foot_slide, 100.0 * rep.result_foot_slide);
        }
    }
    double seconds = marey_cli_now_seconds() - t0;
    if (json) marey_cli_buf_printf(&report, "],\"seconds\":%.6f}\n", seconds);

    /* The character with the new clips in place of its own (a shallow copy: the clips
     * are the only change). */
    marey_asset o = *tgt;
    o.clips = clips;
    o.clip_count = npicked;
    memset(&err, 0, sizeof err);
    if (bvh_out) {
        marey_bvh_write_options bo;
        memset(&bo, 0, sizeof bo);
        bo.warning = quiet ? NULL : marey_cli_warning;
        bo.warning_user = (void *)out;
        r = marey_bvh_write_file(&o, out, &bo, &err);
    } else {
        marey_gltf_write_options go;
        memset(&go, 0, sizeof go);
        go.warning = quiet ? NULL : marey_cli_warning;
        go.warning_user = (void *)out;
        r = marey_gltf_write_file(&o, out, &go, &err);
    }
    if (r != MAREY_OK) {
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", out);
        rc = marey_cli_report(CMD, r, &err);
        goto done;
    }
    if (json && !report.failed) fwrite(report.data, 1, report.size, stdout);

done:
    marey_cli_buf_free(&report);
    free(clips);
    free(picked);
    free(sref);
    free(tref);
    marey_arena_reset(&arena);
    marey_asset_free(tgt);
    marey_asset_free(src);
    return rc;
}
