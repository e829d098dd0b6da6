/* marey ik --render: a picture of the solution, the arm (or skeleton) in the solved pose
 * with the target drawn as a red dot and cross, the tip as a white one. */
#include "cli.h"

#include "marey/image.h"
#include "marey/kinematics.h"
#include "marey/render.h"
#include "marey/urdf.h"
#include "marey/view.h"

#include <float.h>
#include <stdio.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

static marey_vec3 transform_point(const marey_mat4 *m, const double p[3])
{
    const float *a = m->m;
    float x = (float)p[0], y = (float)p[1], z = (float)p[2];
    return marey_vec3_make(a[0] * x + a[4] * y + a[8] * z + a[12], a[1] * x + a[5] * y + a[9] * z + a[13],
                           a[2] * x + a[6] * y + a[10] * z + a[14]);
}

int marey_cli_ik_render(const char *out, const uint32_t size[2], const char *input,
                        const struct marey_urdf *robot, struct marey_asset *skeleton_asset,
                        const struct marey_ik_problem *problem, const char *base, const char *tip,
                        const double *q, const double target[3], bool quiet)
{
    marey_error e = {0};
    int derr = marey_cli_make_parent_dirs(out);
    if (derr) {
        fprintf(stderr, "marey ik: %s: cannot create its folder: %s\n", out, strerror(derr));
        return 1;
    }
    marey_asset *a = skeleton_asset;
    marey_result res = MAREY_OK;
    if (robot) {
        marey_load_options lo = marey_cli_load_options(input, quiet);
        res = marey_urdf_to_asset(robot, &lo, &a, &e);
        if (res != MAREY_OK) return marey_cli_report("ik", res, &e);
    }
    marey_view v;
    res = marey_view_init(&v, a, "none", MAREY_VIEW_SKIN_LBS, &e);
    if (res != MAREY_OK) {
        if (robot) marey_asset_free(a);
        return marey_cli_report("ik", res, &e);
    }
    /* The solved pose: URDF joint values, or the chain's joints over the rest pose. */
    uint32_t base_joint = 0, tip_joint = 0;
    if (robot) {
        double *values = (double *)calloc(robot->joint_count ? robot->joint_count : 1, sizeof *values);
        if (!values) res = MAREY_ERROR_OUT_OF_MEMORY;
        for (uint32_t i = 0; values && i < problem->joint_count; i++) values[problem->source[i]] = q[i];
        if (values) marey_urdf_pose(robot, a, values, v.player.pose);
        free(values);
        base_joint = a->nodes[marey_asset_find_node(a, base)].joint;
        tip_joint = a->nodes[marey_asset_find_node(a, tip)].joint;
    } else {
        marey_ik_problem_write_pose(problem, &a->skeleton, q, v.player.pose);
        int32_t tj = marey_skeleton_find(&a->skeleton, tip);
        tip_joint = tj >= 0 ? (uint32_t)tj : 0;
    }
    marey_view_pose_current(&v, NULL);
    /* URDF targets are in the base link's frame; skeleton targets in model space, which
     * the view's world is (its up axis is +Y). */
    marey_vec3 tw = robot ? transform_point(&v.player.model[base_joint], target)
                          : marey_vec3_make((float)target[0], (float)target[1], (float)target[2]);
    marey_vec3 tipw = marey_view_joint_position(&v, tip_joint);
    marey_vec3 min = marey_vec3_make(FLT_MAX, FLT_MAX, FLT_MAX), max = marey_vec3_make(-FLT_MAX, -FLT_MAX, -FLT_MAX);
    marey_view_extend_bounds(&v, &min, &max);
    min = marey_vec3_min(min, tw), max = marey_vec3_max(max, tw);
    float ext = fmaxf(max.x - min.x, fmaxf(max.y - min.y, max.z - min.z));
    float arm = ext > 0 ? 0.04f * ext : 0.05f; /* the cross: 4% of the scene */
    marey_renderer *r = NULL;
    marey_render_options ro = {size[0], size[1], 4};
    uint8_t *img = NULL;
    if (res == MAREY_OK) res = marey_renderer_create(&ro, &r, &e);
    if (res == MAREY_OK && !(img = (uint8_t *)malloc((size_t)size[0] * size[1] * 4))) res = MAREY_ERROR_OUT_OF_MEMORY;
    if (res == MAREY_OK) {
        marey_camera cam = marey_camera_frame_box(min, max, (float)size[0] / (float)size[1], marey_radians(35),
                                                  marey_radians(15), 0.08f);
        marey_frame_settings fs;
        memset(&fs, 0, sizeof fs);
        fs.ground_height = min.y;
        static const float red[4] = {0.90f, 0.12f, 0.10f, 1}, white[4] = {1, 1, 1, 1};
        float cross[18] = {tw.x - arm, tw.y, tw.z, tw.x + arm, tw.y, tw.z, tw.x, tw.y - arm, tw.z,
                           tw.x, tw.y + arm, tw.z, tw.x, tw.y, tw.z - arm, tw.x, tw.y, tw.z + arm};
        float dot[3] = {tw.x, tw.y, tw.z}, tipdot[3] = {tipw.x, tipw.y, tipw.z};
        res = marey_render_begin(r, &cam, &fs, &e);
        if (res == MAREY_OK) res = marey_view_draw(&v, r, 1.0f, NULL, true, &e);
        if (res == MAREY_OK && !v.draw_count) res = marey_view_draw_skeleton(&v, r, 1.0f, &e);
        if (res == MAREY_OK) res = marey_render_lines(r, cross, 3, red, 3.0f, true, &e);
        if (res == MAREY_OK) res = marey_render_points(r, tipdot, 1, white, 9.0f, true, &e);
        if (res == MAREY_OK) res = marey_render_points(r, dot, 1, red, 12.0f, true, &e);
        if (res == MAREY_OK) res = marey_render_end(r, img, &e);
        if (res == MAREY_OK) res = marey_image_write_png(out, img, size[0], size[1], &e);
    }
    free(img);
    marey_view_reset(&v); /* its textures live on the renderer: first */
    marey_renderer_destroy(r);
    if (robot) marey_asset_free(a);
    if (res != MAREY_OK) return marey_cli_report("ik", res, &e);
    if (!quiet) fprintf(stderr, "marey ik: wrote %s (%ux%u)\n", out, size[0], size[1]);
    return 0;
}
