/* The built-in scene: five stations in a row, the shots that film them, and the
 * chronophotograph of the lamp (see marey/demo.h). */
#include "demo_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define TRANSITION 0.9f /* seconds the camera takes to move from one framing to the next */

static const char *const station_names[MAREY_DEMO_STATION_COUNT + 1] = {
    "lamp", "skinning", "ik", "deformers", "morph", "wide"};

const char *marey_demo_station_name(marey_demo_station s)
{
    return (unsigned)s <= MAREY_DEMO_WIDE ? station_names[s] : NULL;
}

/* Where each station stands along the row (x), and how each shot looks at it. */
static const float station_x[MAREY_DEMO_STATION_COUNT] = {-7.2f, -3.6f, 0.0f, 3.6f, 7.0f};
static const float shot_azimuth[MAREY_DEMO_STATION_COUNT + 1] = {0, 28, 22, 14, 0, 32};
static const float shot_elevation[MAREY_DEMO_STATION_COUNT + 1] = {10, 14, 22, 16, 6, 14};
static const float shot_length[MAREY_DEMO_STATION_COUNT + 1] = {3.6f, 3.6f, 4.0f, 3.6f, 3.8f, 2.5f};

static void pose_all(marey_demo *d, float t)
{
    mareyi_lamp_pose(&d->lamp, t - d->station_start[MAREY_DEMO_LAMP]);
    mareyi_bars_pose(&d->bars, t - d->station_start[MAREY_DEMO_SKINNING]);
    mareyi_arm_pose(&d->arm, t - d->station_start[MAREY_DEMO_IK]);
    mareyi_deformers_pose(&d->deformers, t - d->station_start[MAREY_DEMO_DEFORMERS]);
    mareyi_face_pose(&d->face, t - d->station_start[MAREY_DEMO_MORPH]);
}

static void grow_box(marey_vec3 *min, marey_vec3 *max, marey_vec3 p)
{
    *min = marey_vec3_min(*min, p);
    *max = marey_vec3_max(*max, p);
}

/* The box each shot frames: what the station covers over its whole loop. */
static void station_boxes(marey_demo *d)
{
    const marey_vec3 inf = marey_vec3_make(INFINITY, INFINITY, INFINITY), ninf = marey_vec3_neg(inf);
    for (int s = 0; s <= MAREY_DEMO_STATION_COUNT; s++) d->box_min[s] = inf, d->box_max[s] = ninf;
    for (int i = 0; i < 24; i++) {
        mareyi_lamp_pose(&d->lamp, d->lamp.period * (float)i / 24.0f);
        marey_view_extend_bounds(&d->lamp.view, &d->box_min[MAREY_DEMO_LAMP], &d->box_max[MAREY_DEMO_LAMP]);
        mareyi_arm_pose(&d->arm, d->arm.period * (float)i / 24.0f);
        marey_view_extend_bounds(&d->arm.view, &d->box_min[MAREY_DEMO_IK], &d->box_max[MAREY_DEMO_IK]);
        grow_box(&d->box_min[MAREY_DEMO_IK], &d->box_max[MAREY_DEMO_IK], d->arm.target);
    }
    mareyi_bars_bounds(&d->bars, &d->box_min[MAREY_DEMO_SKINNING], &d->box_max[MAREY_DEMO_SKINNING]);
    mareyi_deformers_bounds(&d->deformers, &d->box_min[MAREY_DEMO_DEFORMERS], &d->box_max[MAREY_DEMO_DEFORMERS]);
    marey_vec3 fc = marey_vec3_make(station_x[MAREY_DEMO_MORPH], 0, 0);
    grow_box(&d->box_min[MAREY_DEMO_MORPH], &d->box_max[MAREY_DEMO_MORPH], marey_vec3_add(fc, marey_vec3_make(-0.55f, 0.25f, -0.5f)));
    grow_box(&d->box_min[MAREY_DEMO_MORPH], &d->box_max[MAREY_DEMO_MORPH], marey_vec3_add(fc, marey_vec3_make(0.55f, 1.32f, 0.5f)));
    for (int s = 0; s < MAREY_DEMO_STATION_COUNT; s++) {
        grow_box(&d->box_min[MAREY_DEMO_WIDE], &d->box_max[MAREY_DEMO_WIDE], d->box_min[s]);
        grow_box(&d->box_min[MAREY_DEMO_WIDE], &d->box_max[MAREY_DEMO_WIDE], d->box_max[s]);
    }
}

void marey_demo_destroy(marey_demo *d)
{
    if (!d) return;
    mareyi_lamp_destroy(&d->lamp);
    mareyi_bars_destroy(&d->bars);
    mareyi_arm_destroy(&d->arm);
    mareyi_face_destroy(&d->face);
    marey_arena_reset(&d->arena);
    marey_allocator al = d->allocator;
    marey_free(&al, d, sizeof *d);
}

marey_result marey_demo_create(const marey_demo_options *options, marey_demo **out,
                               marey_error *error)
{
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "demo: out is NULL");
    *out = NULL;
    marey_allocator al;
    memset(&al, 0, sizeof al);
    if (options) al = options->allocator;
    marey_demo *d = marey_alloc(&al, sizeof *d);
    if (!d) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    memset(d, 0, sizeof *d);
    d->allocator = al;
    marey_arena_init(&d->arena, &al, 0);
    marey_vec3 c[MAREY_DEMO_STATION_COUNT];
    for (int s = 0; s < MAREY_DEMO_STATION_COUNT; s++) c[s] = marey_vec3_make(station_x[s], 0, 0);
    marey_result r = mareyi_lamp_create(&d->lamp, c[MAREY_DEMO_LAMP], error);
    if (r == MAREY_OK) r = mareyi_bars_create(&d->bars, &d->arena, c[MAREY_DEMO_SKINNING], error);
    if (r == MAREY_OK) r = mareyi_arm_create(&d->arm, &d->arena, c[MAREY_DEMO_IK], error);
    if (r == MAREY_OK) r = mareyi_deformers_create(&d->deformers, &d->arena, c[MAREY_DEMO_DEFORMERS], error);
    if (r == MAREY_OK) r = mareyi_face_create(&d->face, c[MAREY_DEMO_MORPH], error);
    if (r != MAREY_OK) {
        marey_demo_destroy(d);
        return r;
    }
    /* The film: the row, then each station in turn. */
    float t = 0;
    d->shots[d->shot_count++] = (marey_demo_shot){MAREY_DEMO_WIDE, t, shot_length[MAREY_DEMO_WIDE]};
    d->station_start[MAREY_DEMO_WIDE] = t;
    t += shot_length[MAREY_DEMO_WIDE];
    for (int s = 0; s < MAREY_DEMO_STATION_COUNT; s++) {
        d->shots[d->shot_count++] = (marey_demo_shot){(marey_demo_station)s, t, shot_length[s]};
        d->station_start[s] = t;
        t += shot_length[s];
    }
    d->duration = t;
    station_boxes(d);
    pose_all(d, 0);
    *out = d;
    return MAREY_OK;
}

float marey_demo_duration(const marey_demo *d) { return d ? d->duration : 0; }
uint32_t marey_demo_shot_count(const marey_demo *d) { return d ? d->shot_count : 0; }

bool marey_demo_shot_get(const marey_demo *d, uint32_t i, marey_demo_shot *out)
{
    if (!d || i >= d->shot_count || !out) return false;
    *out = d->shots[i];
    return true;
}

float marey_demo_station_time(const marey_demo *d, marey_demo_station s)
{
    return d && (unsigned)s <= MAREY_DEMO_WIDE ? d->station_start[s] : 0;
}

static uint32_t shot_at(const marey_demo *d, float t)
{
    uint32_t i = 0;
    while (i + 1 < d->shot_count && t >= d->shots[i + 1].start) i++;
    return i;
}

/* The camera of shot i at film time t, before any transition: framed on its subject,
 * drifting a few degrees round it over the shot so that the picture never freezes. */
static marey_camera shot_camera(const marey_demo *d, uint32_t i, float t, float aspect)
{
    const marey_demo_shot *s = &d->shots[i];
    float u = marey_clampf((t - s->start) / s->duration, 0, 1);
    float az = shot_azimuth[s->subject] + 8.0f * (u - 0.5f);
    return marey_camera_frame_box(d->box_min[s->subject], d->box_max[s->subject], aspect,
                                  marey_radians(az), marey_radians(shot_elevation[s->subject]),
                                  s->subject == MAREY_DEMO_WIDE ? 0.03f : 0.08f);
}

static marey_camera film_camera(const marey_demo *d, float t, float aspect)
{
    uint32_t i = shot_at(d, t);
    marey_camera cam = shot_camera(d, i, t, aspect);
    float since = t - d->shots[i].start;
    if (i == 0 || since >= TRANSITION) return cam;
    /* ease out of the previous framing (as it was when its shot ended) into this one */
    marey_camera from = shot_camera(d, i - 1, d->shots[i].start, aspect);
    float u = marey_ease_eval(MAREY_EASE_IN_OUT, since / TRANSITION, NULL);
    cam.eye = marey_vec3_lerp(from.eye, cam.eye, u);
    cam.target = marey_vec3_lerp(from.target, cam.target, u);
    cam.znear = fminf(from.znear, cam.znear);
    cam.zfar = fmaxf(from.zfar, cam.zfar);
    return cam;
}

static void frame_settings(const marey_demo_frame_options *o, marey_frame_settings *fs)
{
    memset(fs, 0, sizeof *fs);
    fs->style = o ? o->style : MAREY_STYLE_SHADED;
    fs->ground_height = 0;
    fs->grid_spacing = 0.5f; /* fixed, so the grid does not jump as the camera moves */
}

/* True when the box (widened by `pad` for shadows and lines) may be in the picture: false
 * only when all its corners lie beyond one side of the view (a frame need not draw the
 * stations the shot does not see). */
static bool box_visible(const marey_camera *cam, float aspect, marey_vec3 min, marey_vec3 max, float pad)
{
    marey_vec3 up = marey_vec3_length_sq(cam->up) > 0 ? cam->up : marey_vec3_make(0, 1, 0);
    marey_mat4 vp = marey_mat4_mul(marey_mat4_perspective(cam->fovy > 0 ? cam->fovy : marey_radians(40), aspect, 0.01f, 1e4f),
                                   marey_mat4_look_at(cam->eye, cam->target, up));
    int outside[4] = {0, 0, 0, 0};
    for (int c = 0; c < 8; c++) {
        marey_vec3 p = marey_vec3_make(c & 1 ? max.x + pad : min.x - pad, c & 2 ? max.y + pad : min.y - pad,
                                       c & 4 ? max.z + pad : min.z - pad);
        marey_vec4 q = marey_mat4_mul_vec4(vp, marey_vec4_make(p.x, p.y, p.z, 1));
        outside[0] += q.x < -q.w, outside[1] += q.x > q.w, outside[2] += q.y < -q.w, outside[3] += q.y > q.w;
    }
    for (int k = 0; k < 4; k++)
        if (outside[k] == 8) return false;
    return true;
}

static marey_result draw_all(marey_demo *d, marey_renderer *r, const marey_camera *cam, float aspect,
                             bool skeleton, marey_error *error)
{
    bool vis[MAREY_DEMO_STATION_COUNT];
    for (int s = 0; s < MAREY_DEMO_STATION_COUNT; s++)
        vis[s] = !cam || box_visible(cam, aspect, d->box_min[s], d->box_max[s], 1.0f);
    marey_result res = MAREY_OK;
    if (vis[MAREY_DEMO_LAMP]) res = marey_view_draw(&d->lamp.view, r, 1.0f, NULL, true, error);
    if (res == MAREY_OK && skeleton && vis[MAREY_DEMO_LAMP]) res = marey_view_draw_skeleton(&d->lamp.view, r, 1.0f, error);
    if (res == MAREY_OK && vis[MAREY_DEMO_SKINNING]) res = mareyi_bars_draw(&d->bars, r, skeleton, error);
    if (res == MAREY_OK && vis[MAREY_DEMO_IK]) res = mareyi_arm_draw(&d->arm, r, skeleton, error);
    if (res == MAREY_OK && vis[MAREY_DEMO_DEFORMERS]) res = mareyi_deformers_draw(&d->deformers, r, error);
    if (res == MAREY_OK && vis[MAREY_DEMO_MORPH]) res = mareyi_face_draw(&d->face, r, error);
    return res;
}

marey_result marey_demo_render_frame(marey_demo *d, marey_renderer *r, float t,
                                     const marey_demo_frame_options *options, uint8_t *rgba,
                                     marey_error *error)
{
    if (!d || !r || !rgba) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "demo: NULL argument");
    if (!(t >= 0)) t = 0;
    if (t > d->duration) t = d->duration;
    uint32_t w, h;
    marey_renderer_size(r, &w, &h);
    pose_all(d, t);
    float aspect = (float)w / (float)h;
    marey_camera cam = film_camera(d, t, aspect);
    marey_frame_settings fs;
    frame_settings(options, &fs);
    marey_result res = marey_render_begin(r, &cam, &fs, error);
    if (res == MAREY_OK) res = draw_all(d, r, &cam, aspect, options && options->skeleton, error);
    if (res != MAREY_OK) {
        marey_render_end(r, rgba, NULL);
        return res;
    }
    return marey_render_end(r, rgba, error);
}

marey_result marey_demo_render_chrono(marey_demo *d, marey_renderer *r,
                                      const marey_demo_frame_options *options, uint8_t *rgba,
                                      marey_error *error)
{
    if (!d || !r || !rgba) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "demo: NULL argument");
    mareyi_lamp *l = &d->lamp;
    const float t0 = l->chrono_t0, t1 = l->chrono_t1;
    /* Trails: the head's and the base's paths sampled densely; dots where poses are drawn. */
    const uint32_t steps = 160;
    marey_vec3 min = marey_vec3_make(INFINITY, INFINITY, INFINITY), max = marey_vec3_neg(min);
    marey_vec3 prev[2] = {{0, 0, 0}, {0, 0, 0}};
    for (uint32_t i = 0; i <= steps; i++) {
        mareyi_lamp_pose(l, t0 + (t1 - t0) * (float)i / (float)steps);
        marey_view_extend_bounds(&l->view, &min, &max);
        marey_vec3 p[2] = {marey_view_joint_position(&l->view, l->head), marey_view_joint_position(&l->view, l->base)};
        for (int k = 0; k < 2; k++) {
            if (i) {
                memcpy(d->chrono_trails[k] + 6 * (i - 1), &prev[k], 12);
                memcpy(d->chrono_trails[k] + 6 * (i - 1) + 3, &p[k], 12);
            }
            prev[k] = p[k];
        }
    }
    uint32_t w, h;
    marey_renderer_size(r, &w, &h);
    marey_camera cam = marey_camera_frame_box(min, max, (float)w / (float)h, 0, marey_radians(8), 0.06f);
    marey_frame_settings fs;
    frame_settings(options, &fs);
    fs.grid_spacing = 0.25f;
    marey_result res = marey_render_begin(r, &cam, &fs, error);
    /* Older poses first and fainter, as on Marey's plates; only the last casts a shadow. */
    for (int i = 0; res == MAREY_OK && i < CHRONO_POSES; i++) {
        float u = (float)i / (float)(CHRONO_POSES - 1);
        mareyi_lamp_pose(l, t0 + (t1 - t0) * u);
        res = marey_view_draw(&l->view, r, 0.25f + 0.75f * u, NULL, i == CHRONO_POSES - 1, error);
        if (res == MAREY_OK && options && options->skeleton)
            res = marey_view_draw_skeleton(&l->view, r, 0.25f + 0.75f * u, error);
        marey_vec3 p[2] = {marey_view_joint_position(&l->view, l->head), marey_view_joint_position(&l->view, l->base)};
        for (int k = 0; k < 2; k++) memcpy(d->chrono_dots[k] + 3 * i, &p[k], 12);
    }
    static const float colors[2][4] = {{0.85f, 0.15f, 0.15f, 0.9f}, {0.10f, 0.40f, 0.85f, 0.9f}};
    for (int k = 0; res == MAREY_OK && k < 2; k++) {
        res = marey_render_lines(r, d->chrono_trails[k], steps, colors[k], 2.5f, true, error);
        if (res == MAREY_OK) res = marey_render_points(r, d->chrono_dots[k], CHRONO_POSES, colors[k], 9.0f, true, error);
    }
    if (res != MAREY_OK) {
        marey_render_end(r, rgba, NULL);
        return res;
    }
    return marey_render_end(r, rgba, error);
}

marey_result marey_demo_evaluate(marey_demo *d, float t, marey_demo_state *out, marey_error *error)
{
    if (!d || !out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "demo: NULL argument");
    pose_all(d, t);
    memset(out, 0, sizeof *out);
    out->lamp_base_scale = d->lamp.scale;
    out->lamp_base_position = marey_view_joint_position(&d->lamp.view, d->lamp.base);
    out->lamp_head_position = marey_view_joint_position(&d->lamp.view, d->lamp.head);
    const mareyi_bars *b = &d->bars;
    out->bar_rest = b->rest_pos;
    out->bar_lbs = b->lbs_pos;
    out->bar_dqs = b->dqs_pos;
    out->bar_vertex_count = b->vertex_count;
    out->bar_ring_count = b->rings;
    out->bar_ring_vertices = b->ring_vertices;
    out->bar_axis = b->axis;
    out->bar_twist = b->angle;
    const mareyi_arm *a = &d->arm;
    out->ik_shoulder = marey_view_joint_position(&a->view, a->shoulder);
    out->ik_target = a->target;
    out->ik_end = a->end_pos;
    out->ik_reach = a->reach;
    out->ik_min_reach = a->min_reach;
    const marey_mat4 *ped = &a->view.player.model[a->asset->skeleton.parents[a->shoulder]];
    out->ik_forward = marey_vec3_normalize(marey_vec3_make(ped->m[0], 0, ped->m[2]));
    out->ik_yaw_limit = a->asset->skeleton.limits[a->shoulder].max[MAREY_DOF_RY];
    out->ik_within_limits = a->within_limits;
    memcpy(out->morph_weights, d->face.weights, sizeof out->morph_weights);
    return MAREY_OK;
}
