/* marey ffd init IN --divisions l,m,n -o LATTICE.json — a rest lattice around a mesh. */
#include "cli.h"

#include "marey/formats.h"
#include "marey/asset.h"
#include "marey/deform.h"
#include "marey/gltf.h"
#include "marey/obj.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char marey_cli_ffd_summary[] = "start a free-form deformation lattice around a mesh";

int marey_cli_ffd(int argc, char **argv)
{
    const char *pos[2] = {NULL, NULL}, *out = NULL;
    uint32_t div[3] = {0, 0, 0}, deg[3] = {0, 0, 0};
    marey_cli_numbers divisions = {NULL, 0}, degree = {NULL, 0};
    int basis = 0, outside = 0;
    bool quiet = false;
    float margin = 0.05f;
    marey_lattice lat;
    memset(&lat, 0, sizeof lat);
    marey_cli_option options[] = {
        {"--divisions", 0, MAREY_CLI_NUMBERS, &divisions, 1, MAREY_LATTICE_MAX_POINTS - 1,
         "cells per axis, 1..31 each (or one number for all three)", "l,m,n", NULL,
         MAREY_CLI_WHOLE, NULL, NULL, 0},
        {"--basis", 0, MAREY_CLI_CHOICE, &basis, 0, 0, "bernstein (default; degree l, m, n) or bspline",
         NULL, "bernstein|bspline", 0, NULL, NULL, 0},
        {"--degree", 0, MAREY_CLI_NUMBERS, &degree, 1, MAREY_LATTICE_MAX_POINTS - 1,
         "B-spline degree, D or a,b,c (default 3); implies bspline", "D", NULL, MAREY_CLI_WHOLE,
         NULL, NULL, 0},
        {"--margin", 0, MAREY_CLI_FLOAT, &margin, 0, 100,
         "grow the box on every side by F times its largest extent\n"
         "(default 0.05), so the mesh lies strictly inside",
         "F", NULL, 0, NULL, NULL, 0},
        {"--outside", 0, MAREY_CLI_CHOICE, &outside, 0, 0,
         "keep (default) or extrapolate: points outside the lattice", NULL, "keep|extrapolate", 0,
         NULL, NULL, 0},
        MAREY_CLI_OPT_OUTPUT(&out, "LATTICE.json", "the output"),
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "ffd", "init IN.(obj|gltf|glb) --divisions l,m,n [options] -o LATTICE.json",
        "Writes a lattice of (l+1)(m+1)(n+1) control points at rest (the identity map)\n"
        "around the bounding box of every mesh's positions, in object space (the space in\n"
        "which 'marey deform --ffd' applies it). Move its points in the JSON and apply it\n"
        "with 'marey deform IN --ffd LATTICE.json -o OUT'.\n",
        "Exit status: 0 ok, 1 IN could not be loaded or the lattice written, 2 bad usage.\n",
        options, pos, 2, 0};
    int rc = marey_cli_parse(&spec, argc, argv);
    if (rc != MAREY_CLI_CONTINUE) {
        marey_cli_numbers_free(&divisions);
        marey_cli_numbers_free(&degree);
        return rc;
    }
    rc = 0;
    if (!pos[0]) {
        marey_cli_print_help(&spec, stderr);
        rc = 2;
        goto parsed;
    }
    if (strcmp(pos[0], "init")) {
        rc = marey_cli_usage_error("ffd", "unknown action '%s' (known: init)", pos[0]);
        goto parsed;
    }
    if (!pos[1] || !out) {
        rc = marey_cli_usage_error("ffd", "init needs IN and -o LATTICE.json");
        goto parsed;
    }
    if (!divisions.count) {
        rc = marey_cli_usage_error("ffd", "init needs --divisions l,m,n");
        goto parsed;
    }
    if (divisions.count != 1 && divisions.count != 3) {
        rc = marey_cli_usage_error("ffd", "--divisions takes l,m,n or one number, not %zu numbers",
                                   divisions.count);
        goto parsed;
    }
    if (degree.count && degree.count != 1 && degree.count != 3) {
        rc = marey_cli_usage_error("ffd", "--degree takes D or a,b,c, not %zu numbers", degree.count);
        goto parsed;
    }
    for (int k = 0; k < 3; k++) {
        div[k] = (uint32_t)divisions.values[divisions.count == 3 ? k : 0];
        if (degree.count) deg[k] = (uint32_t)degree.values[degree.count == 3 ? k : 0];
    }
    lat.basis = basis ? MAREY_LATTICE_BSPLINE : MAREY_LATTICE_BERNSTEIN;
    lat.outside = outside ? MAREY_LATTICE_OUTSIDE_EXTRAPOLATE : MAREY_LATTICE_OUTSIDE_KEEP;
    if (degree.count && marey_cli_given(&spec, "--basis") && lat.basis != MAREY_LATTICE_BSPLINE) {
        rc = marey_cli_usage_error("ffd", "--degree is for --basis bspline");
        goto parsed;
    }
parsed:
    if (rc) {
        marey_cli_numbers_free(&divisions);
        marey_cli_numbers_free(&degree);
        return rc;
    }
    bool have_deg = degree.count > 0;
    marey_cli_numbers_free(&divisions);
    marey_cli_numbers_free(&degree);
    const char *in = pos[1];
    if (have_deg) {
        lat.basis = MAREY_LATTICE_BSPLINE;
        memcpy(lat.degree, deg, sizeof deg);
    }
    bool in_obj = marey_cli_has_ext(in, ".obj");
    if (!in_obj && !marey_cli_has_ext(in, ".gltf") && !marey_cli_has_ext(in, ".glb"))
        return marey_cli_usage_error("ffd", "'%s': unknown input format (.obj, .gltf, .glb)", in);

    marey_load_options lo = marey_cli_load_options(in, quiet);
    marey_error err;
    memset(&err, 0, sizeof err);
    marey_asset *asset = NULL;
    marey_result r = in_obj ? marey_obj_load_file(in, &lo, &asset, NULL, &err)
                            : marey_gltf_load_file(in, &lo, &asset, &err);
    if (r != MAREY_OK) {
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", in);
        return marey_cli_report("ffd", r, &err);
    }
    float lo3[3] = {INFINITY, INFINITY, INFINITY}, hi3[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (uint32_t m = 0; m < asset->mesh_count; m++)
        for (uint32_t q = 0; q < asset->meshes[m].primitive_count; q++) {
            const marey_primitive *p = &asset->meshes[m].primitives[q];
            for (uint32_t v = 0; p->positions && v < p->vertex_count; v++)
                for (int k = 0; k < 3; k++) {
                    float x = p->positions[3 * (size_t)v + k];
                    lo3[k] = x < lo3[k] ? x : lo3[k];
                    hi3[k] = x > hi3[k] ? x : hi3[k];
                }
        }
    marey_asset_free(asset);
    if (!(lo3[0] <= hi3[0])) {
        fprintf(stderr, "marey ffd: %s: no mesh vertex to put a lattice around\n", in);
        return 1;
    }
    float big = 0;
    for (int k = 0; k < 3; k++) big = hi3[k] - lo3[k] > big ? hi3[k] - lo3[k] : big;
    for (int k = 0; k < 3; k++) lo3[k] -= margin * big, hi3[k] += margin * big;
    size_t cap = (size_t)(div[0] + 1) * (div[1] + 1) * (div[2] + 1);
    marey_vec3 *control = malloc(cap * sizeof *control);
    if (!control) return marey_cli_report("ffd", MAREY_ERROR_OUT_OF_MEMORY, NULL);
    r = marey_lattice_init_box(&lat, marey_vec3_make(lo3[0], lo3[1], lo3[2]),
                               marey_vec3_make(hi3[0], hi3[1], hi3[2]), div, control, cap, &err);
    if (r == MAREY_OK) r = marey_lattice_validate(&lat, &err);
    if (r == MAREY_OK) {
        /* In memory first, then written atomically. */
        size_t need = marey_lattice_write_json(&lat, NULL, 0);
        char *text = malloc(need + 1);
        if (!text) {
            r = MAREY_ERROR_OUT_OF_MEMORY;
        } else {
            marey_lattice_write_json(&lat, text, need + 1);
            r = marey_cli_write_file(out, text, need, &err);
            free(text);
        }
    }
    free(control);
    if (r != MAREY_OK) {
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", out);
        return marey_cli_report("ffd", r, &err);
    }
    return 0;
}
