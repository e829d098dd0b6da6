/* Deformers: a bar twisted then bent (the lecture's "Bend + Twist"), animated by a curve,
 * then squashed, and a lattice (FFD) built around it and saved as a lattice file. Prints
 * where the bar's tip goes and whether the mesh folded. */
#include "marey/formats.h"
#include "marey/deform.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A square bar along z: rings of 4 vertices from z = 0 to z = 4, two triangles per quad. */
enum { RINGS = 33, NV = RINGS * 4, NT = (RINGS - 1) * 8 };

int main(void)
{
    static float pos[NV * 3], out[NV * 3];
    static uint32_t tri[NT * 3];
    for (int r = 0; r < RINGS; r++) {
        static const float sq[4][2] = {{-0.2f, -0.2f}, {0.2f, -0.2f}, {0.2f, 0.2f}, {-0.2f, 0.2f}};
        for (int k = 0; k < 4; k++) {
            float *v = pos + 3 * (r * 4 + k);
            v[0] = sq[k][0], v[1] = sq[k][1], v[2] = 4.0f * (float)r / (RINGS - 1);
        }
    }
    size_t t = 0;
    for (int r = 0; r + 1 < RINGS; r++)
        for (int k = 0; k < 4; k++) {
            uint32_t a = (uint32_t)(r * 4 + k), b = (uint32_t)(r * 4 + (k + 1) % 4), c = a + 4, d = b + 4;
            tri[t++] = a, tri[t++] = b, tri[t++] = d;
            tri[t++] = a, tri[t++] = d, tri[t++] = c;
        }

    /* The twist angle is animated: 0 at t = 0 s, 180° at t = 2 s. */
    float times[2] = {0, 2}, angles[2] = {0, (float)MAREY_PI};
    marey_curve twist_angle = {0};
    twist_angle.type = MAREY_CURVE_SCALAR;
    twist_angle.dim = 1;
    twist_angle.key_count = 2;
    twist_angle.times = times;
    twist_angle.values = angles;
    twist_angle.interp = MAREY_INTERP_LINEAR;

    marey_deform_stack_entry stack[3];
    memset(stack, 0, sizeof stack);
    stack[0].deformer = marey_deformer_default(MAREY_DEFORMER_TWIST);
    stack[0].deformer.z1 = 4;
    stack[0].amount = &twist_angle;
    stack[1].deformer = marey_deformer_default(MAREY_DEFORMER_BEND);
    stack[1].deformer.z1 = 4;
    stack[1].deformer.amount = (float)MAREY_PI / 2; /* a quarter circle of radius 8/π */
    stack[2].deformer = marey_deformer_default(MAREY_DEFORMER_SQUASH);
    stack[2].deformer.axis = marey_vec3_make(1, 0, 0);
    stack[2].deformer.amount = 1.2f; /* stretch 1.2 along x, 1/√1.2 across: same volume */

    marey_error err = {0};
    char msg[1024];
    for (int frame = 0; frame <= 2; frame++) {
        float time = (float)frame;
        marey_deformer ds[3];
        if (marey_deform_stack_eval(stack, 3, time, ds, &err) != MAREY_OK) goto fail;
        marey_deform_vertices v = {NV, pos, 0, out, 0, NULL, 0, NULL, 0};
        if (marey_deform_apply_threaded(ds, 3, &v, 2, &err) != MAREY_OK) goto fail;
        /* Folds against the normals the deformers carry (a plain comparison with the
         * original normals would count every face turned by more than 90° here). */
        marey_fold_report folds;
        if (marey_deform_check_folds_stack(ds, 3, pos, 0, out, 0, NV, tri, NT, &folds, &err) != MAREY_OK) goto fail;
        const float *tip = out + 3 * (NV - 4);
        printf("t = %.0f s: twist %.0f deg, first tip vertex (%.3f, %.3f, %.3f), %zu of %zu triangles folded\n",
               (double)time, (double)marey_degrees(ds[0].amount), (double)tip[0], (double)tip[1], (double)tip[2],
               folds.folded, folds.triangles);
    }

    /* A 2×2×4 Bernstein lattice around the bar; pull its top layer sideways. */
    marey_vec3 lo = {-0.2f, -0.2f, 0}, hi = {0.2f, 0.2f, 4};
    uint32_t div[3] = {2, 2, 4};
    static marey_vec3 ctrl[3 * 3 * 5];
    marey_lattice lat;
    memset(&lat, 0, sizeof lat);
    if (marey_lattice_init_box(&lat, lo, hi, div, ctrl, 45, &err) != MAREY_OK) goto fail;
    for (int i = 0; i < 9; i++) ctrl[4 * 9 + i].x += 1.0f;
    marey_deformer ffd = marey_deformer_default(MAREY_DEFORMER_FFD);
    ffd.lattice = &lat;
    marey_deform_vertices v = {NV, pos, 0, out, 0, NULL, 0, NULL, 0};
    if (marey_deform_apply(&ffd, 1, &v, 0, NV, &err) != MAREY_OK) goto fail;
    printf("ffd: base vertex x %.3f -> %.3f, tip vertex x %.3f -> %.3f\n", (double)pos[0], (double)out[0],
           (double)pos[3 * (NV - 4)], (double)out[3 * (NV - 4)]);
    if (marey_lattice_write_file(&lat, "deformers_lattice.json", NULL, &err) != MAREY_OK) goto fail;
    printf("wrote deformers_lattice.json\n");
    return 0;
fail:
    fprintf(stderr, "deformers: %s\n", marey_error_format(&err, msg, sizeof msg));
    return 1;
}
