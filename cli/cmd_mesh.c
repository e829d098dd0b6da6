/* marey mesh bar|cylinder|body [options] -o OUT — the meshes the examples of the docs use,
 * built in code (apps/demo/shapes.h). */
#include "cli.h"

#include "marey/formats.h"
#include "marey/io.h"
#include "shapes.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char marey_cli_mesh_summary[] = "write a bar, a cylinder or a body fitted to a skeleton (OBJ, glTF)";

static int fail(marey_result r, marey_error *err, const char *file)
{
    if (!err->file[0] && file) snprintf(err->file, sizeof err->file, "%s", file);
    return marey_cli_report("mesh", r, err);
}

int marey_cli_mesh(int argc, char **argv)
{
    const char *kind = NULL, *out = NULL, *skeleton = NULL;
    bool quiet = false, json = false;
    marey_cli_numbers divisions = {NULL, 0};
    marey_shape_options so;
    memset(&so, 0, sizeof so);
    marey_cli_option options[] = {
        MAREY_CLI_OPT_OUTPUT(&out, "OUT", "the output (.obj, .gltf or .glb)"),
        {"--length", 0, MAREY_CLI_FLOAT, &so.length, 0, 1e6, "bar, cylinder: the length along +y (default 2)",
         "L", NULL, MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        {"--width", 0, MAREY_CLI_FLOAT, &so.width, 0, 1e6, "bar: the side of its square section (default 0.4)",
         "W", NULL, MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        {"--divisions", 0, MAREY_CLI_NUMBERS, &divisions, 1, MAREY_SHAPE_MAX_DIVISIONS,
         "bar: quads per face along x, y, z (default 2,16,2)", "x,y,z", NULL, MAREY_CLI_WHOLE, NULL,
         NULL, 0},
        {"--radius", 0, MAREY_CLI_FLOAT, &so.radius, 0, 1e6, "cylinder: its radius (default 0.25)", "R", NULL,
         MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        {"--rings", 0, MAREY_CLI_UINT, &so.rings, 2, MAREY_SHAPE_MAX_RINGS,
         "cylinder: rings of vertices along it (default 21)", "N", NULL, 0, NULL, NULL, 0},
        {"--segments", 0, MAREY_CLI_UINT, &so.segments, 3, MAREY_SHAPE_MAX_SEGMENTS,
         "cylinder, body: vertices round (default 12)", "N", NULL, 0, NULL, NULL, 0},
        {"--skeleton", 0, MAREY_CLI_STRING, &skeleton, 0, 0,
         "body: the skeleton to fit, in its rest pose (.bvh, .glb, .gltf, .json);\n"
         "without it, a built-in figure in a T-pose",
         "FILE", NULL, 0, NULL, NULL, 0},
        {"--height", 0, MAREY_CLI_FLOAT, &so.height, 0, 1e6, "body without --skeleton: its height (default 1.8)",
         "H", NULL, MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        MAREY_CLI_OPT_JSON(&json),
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "mesh", "bar|cylinder|body [options] -o OUT.(obj|gltf|glb)",
        "Writes a mesh built in code, Y-up, for trying the other commands without a file:\n"
        "  bar       a box along +y from y = 0 to 2, 0.4 x 0.4, each face divided into a\n"
        "            checkerboard of quads (2 x 16 x 2): for marey deform and marey ffd\n"
        "  cylinder  a closed cylinder along +y from y = 0 to 2, radius 0.25, 21 rings of\n"
        "            12 vertices and a centre per cap: for marey rig with a chain of bones\n"
        "  body      one capsule per bone of a skeleton in its rest pose (--skeleton), so\n"
        "            that marey rig can skin it to that skeleton as it is; without\n"
        "            --skeleton, a figure of 22 joints in a T-pose, 1.8 tall\n"
        "The sizes of the body are in docs/weights.md. The output is written atomically.\n",
        "Exit status: 0 ok, 1 the skeleton could not be loaded or OUT written, 2 bad usage.\n",
        options, &kind, 1, 0};
    int rc = marey_cli_parse(&spec, argc, argv);
    if (rc != MAREY_CLI_CONTINUE) {
        marey_cli_numbers_free(&divisions);
        return rc;
    }
    rc = 0;
    static const char *const kinds[3] = {"bar", "cylinder", "body"};
    int k = -1;
    for (int i = 0; kind && i < 3; i++)
        if (!strcmp(kind, kinds[i])) k = i;
    if (!kind)
        rc = marey_cli_usage_error("mesh", "which mesh? bar, cylinder or body");
    else if (k < 0)
        rc = marey_cli_usage_error("mesh", "unknown mesh '%s' (known: bar, cylinder, body)", kind);
    else if (!out)
        rc = marey_cli_usage_error("mesh", "needs -o OUT.(obj|gltf|glb)");
    else if (!marey_cli_has_ext(out, ".obj") && !marey_cli_has_ext(out, ".gltf") && !marey_cli_has_ext(out, ".glb"))
        rc = marey_cli_usage_error("mesh", "'%s': unknown output format (.obj, .gltf, .glb)", out);
    else if (divisions.count && divisions.count != 1 && divisions.count != 3)
        rc = marey_cli_usage_error("mesh", "--divisions takes x,y,z or one number, not %zu numbers", divisions.count);
    else if (skeleton && !marey_cli_has_ext(skeleton, ".json") && !marey_cli_has_ext(skeleton, ".glb") &&
             !marey_cli_has_ext(skeleton, ".gltf") && !marey_cli_has_ext(skeleton, ".bvh"))
        rc = marey_cli_usage_error("mesh", "'%s': the skeleton must be .bvh, .glb, .gltf or .json", skeleton);
    /* each option belongs to some shapes only: say so rather than ignore it */
    static const struct {
        const char *option;
        unsigned shapes; /* bit k: kinds[k] */
    } belongs[] = {{"--length", 3}, {"--width", 1},    {"--divisions", 1}, {"--radius", 2},
                   {"--rings", 2},  {"--segments", 6}, {"--skeleton", 4},  {"--height", 4}};
    for (size_t i = 0; !rc && i < sizeof belongs / sizeof belongs[0]; i++)
        if (marey_cli_given(&spec, belongs[i].option) && !(belongs[i].shapes & (1u << k)))
            rc = marey_cli_usage_error("mesh", "%s is not an option of the %s", belongs[i].option, kinds[k]);
    if (!rc && skeleton && marey_cli_given(&spec, "--height"))
        rc = marey_cli_usage_error("mesh", "--height is for the built-in figure; the body takes the skeleton's size");
    for (int i = 0; !rc && i < 3 && divisions.count; i++)
        so.divisions[i] = (uint32_t)divisions.values[divisions.count == 3 ? i : 0];
    marey_cli_numbers_free(&divisions);
    if (rc) return rc;
    so.kind = (marey_shape_kind)k;

    marey_error err;
    memset(&err, 0, sizeof err);
    marey_asset *sk = NULL, *mesh = NULL;
    marey_result r = MAREY_OK;
    if (skeleton) {
        marey_load_options lo = marey_cli_load_options(skeleton, quiet);
        r = marey_cli_has_ext(skeleton, ".json") ? marey_skeleton_json_load_file(skeleton, &lo, &sk, &err)
                                                 : marey_asset_load_file(skeleton, &lo, &sk, &err);
        if (r != MAREY_OK) return fail(r, &err, skeleton);
        so.skeleton = &sk->skeleton;
    }
    r = marey_shape_create(&so, &mesh, &err);
    if (r != MAREY_OK) {
        rc = fail(r, &err, skeleton);
        marey_asset_free(sk);
        return rc;
    }
    r = marey_asset_write_file(mesh, out, &err);
    if (r != MAREY_OK) {
        rc = fail(r, &err, out);
    } else if (json) {
        const marey_primitive *p = &mesh->meshes[0].primitives[0];
        float lo3[3] = {INFINITY, INFINITY, INFINITY}, hi3[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (uint32_t v = 0; v < p->vertex_count; v++)
            for (int c = 0; c < 3; c++) {
                lo3[c] = fminf(lo3[c], p->positions[3 * (size_t)v + c]);
                hi3[c] = fmaxf(hi3[c], p->positions[3 * (size_t)v + c]);
            }
        marey_cli_buf b = {0};
        marey_cli_buf_printf(&b, "{\"output\":");
        marey_cli_buf_json_string(&b, out);
        marey_cli_buf_printf(&b, ",\"mesh\":\"%s\",\"vertices\":%u,\"triangles\":%u,", kinds[k], p->vertex_count,
                             p->index_count / 3);
        marey_cli_buf_printf(&b, "\"min\":[%.9g,%.9g,%.9g],\"max\":[%.9g,%.9g,%.9g]}\n", lo3[0], lo3[1], lo3[2],
                             hi3[0], hi3[1], hi3[2]);
        if (b.failed) rc = marey_cli_report("mesh", MAREY_ERROR_OUT_OF_MEMORY, NULL);
        else fwrite(b.data, 1, b.size, stdout);
        marey_cli_buf_free(&b);
    }
    marey_asset_free(mesh);
    marey_asset_free(sk);
    return rc;
}
