/* marey render [FILE]: an animated asset to pictures (PNG frames, GIF, MP4), or a
 * chronophotograph after Marey's fusil photographique. */
#include "marey/view.h"
#include "cli.h"

#include "demo.h"
#include "marey/image.h"
#include "marey/io.h"
#include "marey/render.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

const char marey_cli_render_summary[] = "render an animation to PNG/GIF/MP4, or a chronophotograph";

typedef struct render_opts {
    const char *file, *out, *clip, *camera, *trail;
    float fps;
    uint32_t width, height;
    marey_view_skinning skinning;
    marey_render_style style;
    bool skeleton, quiet, json;
    int chrono, onion;
    const char *spread; /* NULL or "auto": automatic; else spread_value */
    float spread_value;
    float start, duration;
} render_opts;


typedef struct camera_spec {
    bool explicit_eye;
    marey_vec3 eye, target;
    float az, el, zoom;
    /* --camera file[:N]: from_file, and `index` N or -1 for "the first placed one"; once
     * the file is loaded, `node` is the node that places it and `info` the camera. */
    bool from_file;
    int32_t index, node;
    const marey_camera_info *info;
} camera_spec;

/* `n` characters of `s` as a whole finite number. */
static bool camera_number(const char *s, size_t n, float *out)
{
    char buf[64];
    if (n == 0 || n >= sizeof buf) return false;
    memcpy(buf, s, n);
    buf[n] = '\0';
    double d = 0;
    if (marey_cli_parse_double(NULL, NULL, buf, 0, 0, MAREY_CLI_NO_RANGE | MAREY_CLI_SILENT, &d))
        return false;
    if (!(fabs(d) <= 3.0e38)) return false;
    *out = (float)d;
    return true;
}

static int camera_error(const char *s)
{
    return marey_cli_usage_error("render", "--camera takes az=DEG,el=DEG[,zoom=F], eye=X,Y,Z,"
                                           "target=X,Y,Z, file or file:N, not '%s'", s);
}

/* Parses --camera; every number is read whole. Returns 0 or the usage error's status. */
static int parse_camera(const char *s, camera_spec *c)
{
    c->az = 35, c->el = 15, c->zoom = 1;
    c->explicit_eye = false;
    c->from_file = false;
    c->index = c->node = -1;
    c->info = NULL;
    if (!s) return 0;
    const char *all = s;
    if (!strncmp(s, "file", 4) && (s[4] == 0 || s[4] == ':')) {
        c->from_file = true;
        if (!s[4]) return 0;
        const char *d = s + 5;
        long n = 0;
        if (!*d) return camera_error(all);
        for (; *d; d++) {
            if (*d < '0' || *d > '9' || n > 100000000) return camera_error(all);
            n = 10 * n + (*d - '0');
        }
        c->index = (int32_t)n;
        return 0;
    }
    bool eye = false, target = false;
    /* Comma-separated pieces: key=value, and for eye and target two more numbers. */
    while (*s) {
        const char *eq = strchr(s, '=');
        if (!eq) return camera_error(all);
        size_t klen = (size_t)(eq - s);
        const char *val = eq + 1;
        int want = 1;
        float v[3];
        if ((klen == 3 && !strncmp(s, "eye", 3)) || (klen == 6 && !strncmp(s, "target", 6))) want = 3;
        else if (!((klen == 2 && (!strncmp(s, "az", 2) || !strncmp(s, "el", 2))) ||
                   (klen == 4 && !strncmp(s, "zoom", 4))))
            return camera_error(all);
        const char *p = val;
        for (int i = 0; i < want; i++) {
            size_t n = strcspn(p, ",");
            if (!camera_number(p, n, &v[i]))
                return marey_cli_usage_error("render", "--camera: '%.*s' in '%s' is not a number",
                                             (int)n, p, all);
            p += n;
            if (i + 1 < want) {
                if (*p != ',') return camera_error(all);
                p++;
            }
        }
        if (want == 3) {
            marey_vec3 w = marey_vec3_make(v[0], v[1], v[2]);
            if (s[0] == 'e') c->eye = w, eye = true;
            else c->target = w, target = true;
        } else if (s[0] == 'a') {
            c->az = v[0];
        } else if (s[0] == 'e') {
            c->el = v[0];
        } else if (v[0] > 0) {
            c->zoom = v[0];
        } else {
            return marey_cli_usage_error("render", "--camera: zoom must be > 0, not '%g'", (double)v[0]);
        }
        if (*p == ',') p++;
        else if (*p) return camera_error(all);
        s = p;
    }
    if (eye != target) return camera_error(all);
    c->explicit_eye = eye;
    return 0;
}

/* The output to write and its format: an .mp4 without ffmpeg becomes a .gif beside it,
 * saying so. */
static const char *output_or_fallback(const char *out, bool quiet, char *fallback, size_t size,
                                      marey_video_format *fmt)
{
    *fmt = marey_video_format_from_path(out);
    if (*fmt != MAREY_VIDEO_MP4 || marey_video_ffmpeg_available()) return out;
    snprintf(fallback, size, "%.*s.gif", (int)(strlen(out) - 4), out);
    marey_cli_warn(quiet, out,
                   "MP4 output needs the ffmpeg program, which is not installed "
                   "(apt-get install ffmpeg); writing %s instead", fallback);
    *fmt = MAREY_VIDEO_GIF;
    return fallback;
}

/* Says what was written: on stderr unless quiet, or with --json as JSON on stdout. */
static void written(const render_opts *o, const char *path, uint32_t frames, const char *note)
{
    if (o->json) {
        marey_cli_buf b = {0};
        marey_cli_buf_printf(&b, "{\"output\":");
        marey_cli_buf_json_string(&b, path);
        marey_cli_buf_printf(&b, ",\"frames\":%u,\"width\":%u,\"height\":%u,\"fps\":%.9g}\n", frames,
                             o->width, o->height, (double)o->fps);
        if (!b.failed) fwrite(b.data, 1, b.size, stdout);
        marey_cli_buf_free(&b);
    } else if (!o->quiet) {
        fprintf(stderr, "marey render: wrote %s (%s)\n", path, note);
    }
}

/* The file's camera as it is in the view's current pose. glTF cameras look down the
 * local −Z axis with +Y up (glTF 2.0 §3.10.1): the view matrix is the inverse of the
 * node's world matrix, which the renderer rebuilds from eye, target = eye + forward and
 * up. An infinite zfar becomes a finite one past the far side of the animated bounds,
 * since the renderer's projection needs one. */
static marey_camera file_camera(const camera_spec *c, const marey_view *v, marey_vec3 min,
                                marey_vec3 max)
{
    const marey_asset *a = v->asset;
    const float *m = v->player.model[a->nodes[c->node].joint].m;
    marey_camera cam;
    memset(&cam, 0, sizeof cam);
    cam.eye = marey_vec3_make(m[12], m[13], m[14]);
    marey_vec3 fwd = marey_vec3_normalize_or(marey_vec3_make(-m[8], -m[9], -m[10]),
                                             marey_vec3_make(0, 0, -1));
    cam.target = marey_vec3_add(cam.eye, fwd);
    cam.up = marey_vec3_normalize_or(marey_vec3_make(m[4], m[5], m[6]), marey_vec3_make(0, 1, 0));
    cam.fovy = c->info->yfov;
    cam.znear = c->info->znear;
    cam.zfar = c->info->zfar;
    if (c->info->type == MAREY_CAMERA_ORTHOGRAPHIC) {
        /* ymag is half the view's height; its width follows the image (as yfov does) */
        cam.ortho_height = fabsf(c->info->ymag);
        if (!(cam.ortho_height > 0)) cam.ortho_height = 1;
    }
    if (cam.zfar <= 0) {
        marey_vec3 center = marey_vec3_scale(marey_vec3_add(min, max), 0.5f);
        float reach = marey_vec3_distance(cam.eye, center) + marey_vec3_distance(max, center);
        cam.zfar = fmaxf(2.0f * reach, 1000.0f * cam.znear);
    }
    return cam;
}

/* Resolves --camera file[:N] against the loaded asset: the node that places the camera
 * (the first in file order). Returns 0, or the usage error's exit status. */
static int resolve_file_camera(camera_spec *c, const marey_asset *a)
{
    if (!c->from_file) return 0;
    if (!a->camera_count)
        return marey_cli_usage_error("render", "--camera file: the file has no camera");
    if (c->index >= (int32_t)a->camera_count)
        return marey_cli_usage_error("render", "--camera file:%d: the file has %u camera%s (0 to %u)",
                                     c->index, a->camera_count, a->camera_count == 1 ? "" : "s",
                                     a->camera_count - 1);
    int32_t best = -1;
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_camera_info *ci = marey_asset_node_camera(a, i);
        if (!ci) continue;
        int32_t k = a->nodes[i].camera;
        if (c->index >= 0) {
            if (k == c->index) {
                best = (int32_t)i;
                break;
            }
        } else if (best < 0 || k < a->nodes[best].camera) {
            best = (int32_t)i;
        }
    }
    if (best < 0) {
        if (c->index >= 0)
            return marey_cli_usage_error("render", "--camera file:%d: no node places camera %d",
                                         c->index, c->index);
        return marey_cli_usage_error("render", "--camera file: no node places any of the file's cameras");
    }
    c->node = best;
    c->index = a->nodes[best].camera;
    c->info = &a->cameras[c->index];
    return 0;
}

static marey_camera make_camera(const camera_spec *c, marey_vec3 min, marey_vec3 max, float aspect)
{
    if (c->explicit_eye) {
        marey_camera cam;
        memset(&cam, 0, sizeof cam);
        cam.eye = c->eye;
        cam.target = c->target;
        cam.up = marey_vec3_make(0, 1, 0);
        cam.fovy = marey_radians(35);
        return cam;
    }
    marey_camera cam = marey_camera_frame_box(min, max, aspect, marey_radians(c->az),
                                              marey_radians(c->el), 0.08f);
    if (c->zoom != 1) {
        marey_vec3 d = marey_vec3_sub(cam.eye, cam.target);
        cam.eye = marey_vec3_add(cam.target, marey_vec3_scale(d, 1.0f / c->zoom));
    }
    return cam;
}

/* The joints whose trails are drawn: the named ones, or the three bones on different
 * limbs that travel the longest paths over the time range (the "arcs" worth seeing). */
static uint32_t pick_trail_joints(marey_view *v, const char *names, float t0, float t1,
                                  uint32_t *out, uint32_t max_out, marey_error *error)
{
    const marey_skeleton *s = &v->asset->skeleton;
    uint32_t n = 0;
    if (names) {
        char buf[1024];
        snprintf(buf, sizeof buf, "%s", names);
        for (char *tok = strtok(buf, ","); tok && n < max_out; tok = strtok(NULL, ",")) {
            int32_t j = marey_skeleton_find(s, tok);
            if (j < 0) {
                if (error) {
                    char hint[1024];
                    marey_cli_joint_hint(hint, sizeof hint, s, tok);
                    error->result = MAREY_ERROR_INVALID_ARGUMENT;
                    snprintf(error->message, sizeof error->message, "--trail: no joint named '%.64s'; %.380s", tok,
                             hint);
                }
                return UINT32_MAX;
            }
            out[n++] = (uint32_t)j;
        }
        return n;
    }
    uint32_t jc = s->joint_count;
    double *travel = calloc(jc ? jc : 1, sizeof *travel);
    marey_vec3 *prev = calloc(jc ? jc : 1, sizeof *prev);
    if (!travel || !prev) {
        free(travel);
        free(prev);
        return 0;
    }
    const int steps = 48;
    for (int i = 0; i <= steps; i++) {
        marey_view_pose(v, t0 + (t1 - t0) * (float)i / steps, NULL);
        for (uint32_t j = 0; j < jc; j++) {
            marey_vec3 p = marey_view_joint_position(v, j);
            if (i) travel[j] += marey_vec3_distance(p, prev[j]);
            prev[j] = p;
        }
    }
    /* Limbs: a joint with two or more long branches (each at least 15 % of the subject's
     * size: legs, arms, neck; never fingers or toes) starts a limb at each child, and
     * every other joint belongs to its parent's limb. The trails go to the joints that
     * travel most on different limbs, so that a walk shows a foot, the other foot and a
     * hand rather than three fingers of one hand. */
    int32_t *limb = calloc(jc ? jc : 1, sizeof *limb);
    float *reach = calloc(jc ? jc : 1, sizeof *reach);
    marey_vec3 *rest = calloc(jc ? jc : 1, sizeof *rest);
    if (limb && reach && rest) {
        marey_view_pose(v, t0, NULL);
        marey_vec3 lo = {INFINITY, INFINITY, INFINITY}, hi = {-INFINITY, -INFINITY, -INFINITY};
        for (uint32_t j = 0; j < jc; j++) {
            rest[j] = marey_view_joint_position(v, j);
            lo = marey_vec3_min(lo, rest[j]);
            hi = marey_vec3_max(hi, rest[j]);
        }
        float size = jc ? marey_vec3_distance(lo, hi) : 0;
        /* Parents come first: the longest chain below each joint, leaves up. */
        for (uint32_t j = jc; j-- > 0;) {
            int32_t p = s->parents[j];
            if (p >= 0) reach[p] = fmaxf(reach[p], marey_vec3_distance(rest[j], rest[p]) + reach[j]);
        }
        for (uint32_t j = 0; j < jc; j++) {
            int32_t p = s->parents[j];
            if (p < 0) {
                limb[j] = (int32_t)j;
                continue;
            }
            uint32_t long_branches = 0;
            for (uint32_t c = (uint32_t)p + 1; c < jc; c++)
                if (s->parents[c] == p &&
                    marey_vec3_distance(rest[c], rest[p]) + reach[c] >= 0.15f * size)
                    long_branches++;
            limb[j] = long_branches >= 2 ? (int32_t)j : limb[p];
        }
    }
    for (; n < max_out && n < 3; n++) {
        int32_t best = -1;
        for (uint32_t j = 0; j < jc; j++) {
            if (!v->is_bone[j] || travel[j] <= 0) continue;
            bool taken = false;
            for (uint32_t k = 0; k < n; k++)
                taken |= out[k] == j || (limb && reach && rest && limb[out[k]] == limb[j]);
            if (!taken && (best < 0 || travel[j] > travel[best])) best = (int32_t)j;
        }
        if (best < 0) break;
        out[n] = (uint32_t)best;
    }
    free(limb);
    free(reach);
    free(rest);
    free(travel);
    free(prev);
    return n;
}

/* Where a chronophotograph's poses go and how the plate sees them. */
typedef struct chrono_layout {
    camera_spec cs;          /* the camera, turned to a side view for a subject that travels */
    marey_vec3 min, max;     /* bounds of every pose, spread included */
    marey_vec3 step;         /* the shift from one pose to the next (in-place motion) */
    marey_camera file_cam;   /* --camera file, as it is at the start of the range */
} chrono_layout;

static void chrono_layout_make(const render_opts *o, marey_view *v, const camera_spec *cs,
                               float t0, float t1, float aspect, chrono_layout *L)
{
    int n = o->chrono;
    memset(L, 0, sizeof *L);
    L->cs = *cs;
    marey_view_animated_bounds(v, t0, t1, &L->min, &L->max);
    marey_vec3 min = L->min, max = L->max;
    marey_vec3 size = marey_vec3_sub(max, min);
    float extent = marey_vec3_length(size);
    marey_view_pose(v, t0, NULL);
    marey_vec3 r0 = marey_view_joint_position(v, 0);
    marey_view_pose(v, t1, NULL);
    marey_vec3 r1 = marey_view_joint_position(v, 0);
    marey_vec3 travel = marey_vec3_make(r1.x - r0.x, 0, r1.z - r0.z);
    bool travels = marey_vec3_distance(r0, r1) >= 0.5f * extent;
    /* The way the subject faces: towards its head when the head is ahead of the root (a
     * quadruped), else along +Z, glTF's "forward". */
    marey_vec3 facing = marey_vec3_make(0, 0, 1);
    int32_t head = -1;
    for (uint32_t j = 0; j < v->asset->skeleton.joint_count && head < 0; j++) {
        const char *nm = v->asset->nodes[v->asset->joint_nodes[j]].name;
        if (nm && (strstr(nm, "Head") || strstr(nm, "head"))) head = (int32_t)j;
    }
    if (head >= 0) {
        marey_view_pose(v, t0, NULL);
        marey_vec3 hd = marey_vec3_sub(marey_view_joint_position(v, (uint32_t)head),
                                       marey_view_joint_position(v, 0));
        hd.y = 0;
        if (marey_vec3_length(hd) > 0.2f * extent) facing = hd;
    }
    /* Marey photographed his subjects from the side as they crossed the plate, and his
     * plates read left to right. Without --camera, the poses are seen at a right angle to
     * the way they go (the path of a subject that travels, else the way it faces, along
     * which they are spread), from a little above, going towards the plate's right: the
     * camera's right, (cos az, 0, −sin az) for marey_camera_frame_box, is that way. */
    marey_vec3 way = travels ? travel : facing;
    if (!o->camera && n > 1 && marey_vec3_length(way) > 1e-6f * extent) {
        L->cs.az = marey_degrees(atan2f(-way.z, way.x));
        L->cs.el = 10;
    }
    /* A file camera is taken as it is at the start of the range: one still, one view. */
    if (cs->from_file) {
        marey_view_pose(v, t0, NULL);
        L->file_cam = file_camera(cs, v, min, max);
    }
    /* An animation that stays in place (its root travels less than half its size) is
     * spread across the view instead, each pose one subject-width further along the
     * camera's horizontal, the way the subject faces. */
    if (n > 1) {
        marey_camera probe = cs->from_file ? L->file_cam : make_camera(&L->cs, min, max, aspect);
        marey_vec3 fwd = marey_vec3_sub(probe.target, probe.eye);
        marey_vec3 right = marey_vec3_normalize_or(marey_vec3_make(-fwd.z, 0, fwd.x), marey_vec3_make(1, 0, 0));
        float width = fabsf(size.x * right.x) + fabsf(size.z * right.z);
        if (marey_vec3_dot(facing, right) < 0) right = marey_vec3_neg(right);
        float d = -1;
        if (o->spread && strcmp(o->spread, "auto"))
            d = o->spread_value;
        else
            d = travels ? 0 : width * 0.8f;
        L->step = marey_vec3_scale(right, d);
        marey_vec3 total = marey_vec3_scale(L->step, (float)(n - 1));
        L->min = marey_vec3_min(min, marey_vec3_add(min, total));
        L->max = marey_vec3_max(max, marey_vec3_add(max, total));
    }
}

/* The height of a chronophotograph `width` pixels wide when the user gave no --size: the
 * plate is framed to its subjects, as wide as they spread along the view's horizontal
 * over their height on screen (the box's extents along the camera's right and up), between
 * 6:1 and the default 16:9. A travelling subject then fills most of the plate's height
 * instead of a fifth of it. */
static uint32_t chrono_plate_height(const chrono_layout *L, uint32_t width)
{
    float az = marey_radians(L->cs.az), el = marey_radians(L->cs.el);
    marey_vec3 right = marey_vec3_make(cosf(az), 0, -sinf(az));
    marey_vec3 back = marey_vec3_make(sinf(az) * cosf(el), sinf(el), cosf(az) * cosf(el));
    marey_vec3 up = marey_vec3_cross(back, right);
    marey_vec3 d = marey_vec3_sub(L->max, L->min);
    float wx = fabsf(d.x * right.x) + fabsf(d.y * right.y) + fabsf(d.z * right.z);
    float hy = fabsf(d.x * up.x) + fabsf(d.y * up.y) + fabsf(d.z * up.z);
    float lo = (float)width / 6.0f, hi = (float)width * 9.0f / 16.0f;
    float h = wx > 0 ? (float)width * hy / wx * 1.15f : hi; /* 1.15: the margins */
    h = fminf(fmaxf(h, lo), hi);
    uint32_t height = (uint32_t)lrintf(h / 2.0f) * 2u;
    return height < 16 ? 16 : height;
}

static int render_chrono(const render_opts *o, marey_view *v, marey_renderer *r, const camera_spec *cs,
                         float t0, float t1, float ground)
{
    marey_error e = {0};
    uint32_t trails[16];
    uint32_t trail_count = pick_trail_joints(v, o->trail, t0, t1, trails, 16, &e);
    if (trail_count == UINT32_MAX) return marey_cli_report("render", e.result, &e);
    int n = o->chrono;
    chrono_layout L;
    chrono_layout_make(o, v, cs, t0, t1, (float)o->width / (float)o->height, &L);
    marey_vec3 min = L.min, max = L.max, step = L.step;
    marey_camera file_cam = L.file_cam;
#define SPREAD_AT(t) marey_vec3_scale(step, t1 > t0 ? (float)(n - 1) * ((t) - t0) / (t1 - t0) : 0)
    marey_camera cam = cs->from_file ? file_cam : make_camera(&L.cs, min, max, (float)o->width / (float)o->height);
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.style = o->style;
    fs.ground_height = ground;
    /* Older poses are drawn first and fainter, as on Marey's plates. */
    marey_result res = marey_render_begin(r, &cam, &fs, &e);
    for (int i = 0; res == MAREY_OK && i < n; i++) {
        float t = n > 1 ? t0 + (t1 - t0) * (float)i / (float)(n - 1) : t0;
        v->offset = SPREAD_AT(t);
        marey_view_pose(v, t, NULL);
        float opacity = n > 1 ? 0.22f + 0.78f * (float)i / (float)(n - 1) : 1.0f;
        res = marey_view_draw(v, r, opacity, NULL, i == n - 1, &e);
        if (res == MAREY_OK && (o->skeleton || !v->draw_count))
            res = marey_view_draw_skeleton(v, r, opacity, &e);
    }
    /* Motion trails: each joint's path sampled densely, with dots at the drawn poses. */
    static const float palette[4][4] = {{0.85f, 0.15f, 0.15f, 0.9f}, {0.10f, 0.45f, 0.85f, 0.9f},
                                        {0.15f, 0.60f, 0.20f, 0.9f}, {0.60f, 0.25f, 0.70f, 0.9f}};
    const int steps = 160;
    float *seg = malloc(sizeof(float) * 6 * steps);
    float *dots = malloc(sizeof(float) * 3 * (size_t)(n > 0 ? n : 1));
    for (uint32_t k = 0; res == MAREY_OK && seg && dots && k < trail_count; k++) {
        marey_vec3 prev = {0, 0, 0};
        for (int i = 0; i <= steps; i++) {
            float t = t0 + (t1 - t0) * (float)i / steps;
            v->offset = SPREAD_AT(t);
            marey_view_pose(v, t, NULL);
            marey_vec3 p = marey_view_joint_position(v, trails[k]);
            if (i) {
                memcpy(seg + 6 * (i - 1), &prev, 12);
                memcpy(seg + 6 * (i - 1) + 3, &p, 12);
            }
            prev = p;
        }
        for (int i = 0; i < n; i++) {
            float t = n > 1 ? t0 + (t1 - t0) * (float)i / (float)(n - 1) : t0;
            v->offset = SPREAD_AT(t);
            marey_view_pose(v, t, NULL);
            marey_vec3 p = marey_view_joint_position(v, trails[k]);
            memcpy(dots + 3 * i, &p, 12);
        }
        res = marey_render_lines(r, seg, (uint32_t)steps, palette[k % 4], 2.5f, true, &e);
        if (res == MAREY_OK) res = marey_render_points(r, dots, (uint32_t)n, palette[k % 4], 8.0f, true, &e);
    }
#undef SPREAD_AT
    v->offset = marey_vec3_make(0, 0, 0);
    free(seg);
    free(dots);
    uint8_t *img = malloc((size_t)o->width * o->height * 4);
    if (!img) return marey_cli_report("render", MAREY_ERROR_OUT_OF_MEMORY, NULL);
    if (res == MAREY_OK) res = marey_render_end(r, img, &e);
    if (res == MAREY_OK) res = marey_image_write_png(o->out, img, o->width, o->height, &e);
    free(img);
    if (res != MAREY_OK) return marey_cli_report("render", res, &e);
    char note[512];
    int len = snprintf(note, sizeof note, "%d poses", n);
    for (uint32_t k = 0; k < trail_count && len > 0 && (size_t)len < sizeof note; k++) {
        uint32_t node = v->asset->joint_nodes[trails[k]];
        const char *nm = v->asset->nodes[node].name;
        if (nm)
            len += snprintf(note + len, sizeof note - (size_t)len, "%s%s", k ? ", " : "; trails: ", nm);
        else
            len += snprintf(note + len, sizeof note - (size_t)len, "%snode %u", k ? ", " : "; trails: ", node);
    }
    written(o, o->out, 1, note);
    return 0;
}

/* min, max: the animated bounds over [t0, t1], taken while the CPU still skins (with
 * --skinning gpu the view's vertices stop following the pose afterwards). */
static int render_animation(const render_opts *o, marey_view *v, marey_renderer *r,
                            const camera_spec *cs, float t0, float t1, float ground,
                            marey_vec3 min, marey_vec3 max)
{
    marey_error e = {0};
    marey_camera cam = make_camera(cs, min, max, (float)o->width / (float)o->height);
    char fallback[4096];
    marey_video_format fmt;
    const char *out = output_or_fallback(o->out, o->quiet, fallback, sizeof fallback, &fmt);
    uint32_t frames = t1 > t0 ? (uint32_t)floorf((t1 - t0) * o->fps + 1e-3f) + 1 : 1;
    if (fmt == MAREY_VIDEO_PNG_SEQUENCE && !strchr(out, '%')) frames = 1;
    marey_video_writer *w = NULL;
    marey_result res = marey_video_open(out, fmt, o->width, o->height, o->fps, &w, &e);
    if (res != MAREY_OK) return marey_cli_report("render", res, &e);
    uint8_t *img = malloc((size_t)o->width * o->height * 4);
    if (!img) {
        marey_video_abort(w);
        return marey_cli_report("render", MAREY_ERROR_OUT_OF_MEMORY, NULL);
    }
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    fs.style = o->style;
    fs.ground_height = ground;
    marey_cli_progress prog;
    marey_cli_progress_begin(&prog, "render", frames, o->quiet);
    static const float before[4] = {0.35f, 0.45f, 0.95f, 1}, after[4] = {0.35f, 0.85f, 0.45f, 1};
    const int onion_step = 3;
    for (uint32_t f = 0; res == MAREY_OK && f < frames; f++) {
        float t = t0 + (float)f / o->fps;
        if (cs->from_file) { /* the camera node may be animated: place it at t */
            marey_view_pose(v, t, NULL);
            cam = file_camera(cs, v, min, max);
        }
        res = marey_render_begin(r, &cam, &fs, &e);
        /* The current pose first, opaque: the ghosts then blend over it where they pass in
         * front and are hidden where they pass behind, so it never shows their holes. The
         * ghosts may come from outside the rendered range, as long as the clip has them. */
        if (res == MAREY_OK) marey_view_pose(v, t, NULL);
        if (res == MAREY_OK) res = marey_view_draw(v, r, 1.0f, NULL, true, &e);
        for (int k = o->onion; res == MAREY_OK && k >= 1; k--) {
            float fade = 0.35f * (float)(o->onion - k + 1) / (float)(o->onion + 1);
            for (int side = -1; side <= 1 && res == MAREY_OK; side += 2) {
                float tk = t + (float)(side * k * onion_step) / o->fps;
                if (tk < 0 || tk > fmaxf(v->duration, t1)) continue;
                marey_view_pose(v, tk, NULL);
                res = marey_view_draw(v, r, fade, side < 0 ? before : after, false, &e);
            }
        }
        if (o->onion && res == MAREY_OK) marey_view_pose(v, t, NULL); /* for the skeleton */
        if (res == MAREY_OK && (o->skeleton || !v->draw_count)) res = marey_view_draw_skeleton(v, r, 1.0f, &e);
        if (res == MAREY_OK) res = marey_render_end(r, img, &e);
        if (res == MAREY_OK) res = marey_video_add_frame(w, img, &e);
        marey_cli_progress_update(&prog, f + 1);
    }
    marey_cli_progress_end(&prog);
    free(img);
    if (res != MAREY_OK) {
        marey_video_abort(w);
        return marey_cli_report("render", res, &e);
    }
    res = marey_video_close(w, &e);
    if (res != MAREY_OK) return marey_cli_report("render", res, &e);
    char note[96];
    snprintf(note, sizeof note, "%u frames at %g fps", frames, (double)o->fps);
    written(o, out, frames, note);
    return 0;
}

/* No input file: the built-in scene. Its film has its own shots and camera moves; a
 * chronophotograph is the lamp's jump. */
static int render_builtin(const render_opts *o)
{
    marey_error e = {0};
    if (o->clip || o->camera || o->trail || o->onion || o->spread || o->start != 0 || o->duration >= 0 ||
        o->skinning != MAREY_VIEW_SKIN_LBS)
        return marey_cli_usage_error("render", "the built-in scene takes only -o, --fps, --size, --style, "
                                               "--skeleton, --chrono and --quiet");
    marey_demo *demo = NULL;
    marey_result res = marey_demo_create(NULL, &demo, &e);
    if (res != MAREY_OK) return marey_cli_report("render", res, &e);
    marey_renderer *r = NULL;
    marey_render_options ro = {o->width, o->height, 4};
    res = marey_renderer_create(&ro, &r, &e);
    uint8_t *img = malloc((size_t)o->width * o->height * 4);
    marey_demo_frame_options fo;
    memset(&fo, 0, sizeof fo);
    fo.style = o->style;
    fo.skeleton = o->skeleton;
    int rc = 0;
    if (res == MAREY_OK && !img) res = MAREY_ERROR_OUT_OF_MEMORY;
    if (res == MAREY_OK && o->chrono) {
        res = marey_demo_render_chrono(demo, r, &fo, img, &e);
        if (res == MAREY_OK) res = marey_image_write_png(o->out, img, o->width, o->height, &e);
        if (res == MAREY_OK) written(o, o->out, 1, "the lamp's jump");
    } else if (res == MAREY_OK) {
        char fallback[4096];
        marey_video_format fmt;
        const char *out = output_or_fallback(o->out, o->quiet, fallback, sizeof fallback, &fmt);
        float duration = marey_demo_duration(demo);
        uint32_t frames = (uint32_t)floorf(duration * o->fps) + 1;
        if (fmt == MAREY_VIDEO_PNG_SEQUENCE && !strchr(out, '%')) frames = 1;
        marey_video_writer *w = NULL;
        res = marey_video_open(out, fmt, o->width, o->height, o->fps, &w, &e);
        marey_cli_progress prog;
        marey_cli_progress_begin(&prog, "render", frames, o->quiet);
        for (uint32_t f = 0; res == MAREY_OK && f < frames; f++) {
            res = marey_demo_render_frame(demo, r, (float)f / o->fps, &fo, img, &e);
            if (res == MAREY_OK) res = marey_video_add_frame(w, img, &e);
            marey_cli_progress_update(&prog, f + 1);
        }
        marey_cli_progress_end(&prog);
        if (res == MAREY_OK)
            res = marey_video_close(w, &e);
        else
            marey_video_abort(w);
        char note[96];
        snprintf(note, sizeof note, "%u frames of the built-in scene", frames);
        if (res == MAREY_OK) written(o, out, frames, note);
    }
    if (res != MAREY_OK) rc = marey_cli_report("render", res, &e);
    free(img);
    marey_renderer_destroy(r);
    marey_demo_destroy(demo);
    return rc;
}

/* The folders of -o (frames/%04d.png needs frames/): made as mkdir -p does. Returns 0, or
 * 1 after saying why not. */
static int make_output_folder(const render_opts *o)
{
    int err = marey_cli_make_parent_dirs(o->out);
    if (!err) return 0;
    fprintf(stderr, "marey render: %s: cannot create its folder: %s\n", o->out, strerror(err));
    return 1;
}

int marey_cli_render(int argc, char **argv)
{
    render_opts o;
    memset(&o, 0, sizeof o);
    o.fps = 30;
    o.start = 0;
    o.duration = -1;
    uint32_t size[2] = {960, 540};
    int skinning = 0, style = 0;
    marey_cli_option options[] = {
        MAREY_CLI_OPT_OUTPUT(&o.out, "OUT",
                             ".mp4 (needs ffmpeg; falls back to .gif), .gif, .png (one frame or\n"
                             "the chronophotograph), or a pattern such as frames/%04d.png\n"
                             "(default: out.gif, or chrono.png with --chrono)"),
        {"--clip", 0, MAREY_CLI_STRING, &o.clip, 0, 0, "which clip (default 0); none: the rest pose",
         "N|NAME|none", NULL, 0, NULL, NULL, 0},
        {"--fps", 0, MAREY_CLI_FLOAT, &o.fps, 0, 240, "frame rate (default 30)", "X", NULL,
         MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        {"--size", 0, MAREY_CLI_SIZE, size, 16, 8192,
         "image size (default 960x540; a chronophotograph of a file is 960\n"
         "wide and as high as its subjects need, from 6:1 to 16:9)", NULL, NULL, 0, NULL,
         NULL, 0},
        {"--skinning", 0, MAREY_CLI_CHOICE, &skinning, 0, 0,
         "lbs (default) or dqs on the CPU, gpu: LBS in the vertex shader", NULL, "lbs|dqs|gpu", 0,
         NULL, NULL, 0},
        {"--style", 0, MAREY_CLI_CHOICE, &style, 0, 0, "shaded (default), ink (outlines and flat fills), wire, or unlit (each\nsurface in its own colour, no light)",
         NULL, "shaded|ink|wire|unlit", 0, NULL, NULL, 0},
        {"--skeleton", 0, MAREY_CLI_FLAG, &o.skeleton, 0, 0, "draw bones and joints over the meshes", NULL,
         NULL, 0, NULL, NULL, 0},
        {"--chrono", 0, MAREY_CLI_INT, &o.chrono, 1, 200,
         "one still with N evenly spaced poses, older ones fading, and the\n"
         "motion trails of --trail joints (default: the three that travel most)",
         "N", NULL, 0, NULL, NULL, 0},
        {"--trail", 0, MAREY_CLI_STRING, &o.trail, 0, 0, "--chrono: the joints whose trails are drawn",
         "JOINT,...", NULL, 0, NULL, NULL, 0},
        {"--spread", 0, MAREY_CLI_STRING, &o.spread, 0, 0,
         "shift each chronophotograph pose by D along the screen's horizontal\n"
         "(auto: spread in-place motion by the subject's width, 0: never)",
         "auto|D", NULL, 0, NULL, NULL, 0},
        {"--onion", 0, MAREY_CLI_INT, &o.onion, 0, 8,
         "onion skinning: ghosts of K frames before and after each frame", "K", NULL, 0, NULL, NULL, 0},
        {"--camera", 0, MAREY_CLI_STRING, &o.camera, 0, 0,
         "az=DEG,el=DEG[,zoom=F] or eye=X,Y,Z,target=X,Y,Z (default: framed\n"
         "from the animated bounds, az=35,el=15, even when the file has\n"
         "cameras); file or file:N: the glTF file's camera (N: its index\n"
         "in `cameras`; file: the lowest one a node places), following its\n"
         "node's animation, with its yfov (orthographic: ymag) and the image's aspect ratio",
         "SPEC", NULL, 0, NULL, NULL, 0},
        {"--start", 0, MAREY_CLI_FLOAT, &o.start, 0, 0, "the start of the time range, within the clip (default 0)", "S",
         NULL, MAREY_CLI_NO_RANGE, NULL, NULL, 0},
        {"--duration", 0, MAREY_CLI_FLOAT, &o.duration, 0, INFINITY,
         "the length of the time range (default: to the end of the clip)", "S", NULL, 0, NULL, NULL, 0},
        MAREY_CLI_OPT_JSON(&o.json),
        MAREY_CLI_OPT_PACKAGE_PATH("render"),
        MAREY_CLI_OPT_QUIET(&o.quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "render", "[FILE] [--clip N|NAME|none] [--chrono N] [options] [-o OUT]",
        "Renders FILE (.gltf, .glb, .bvh, .obj, .urdf) headless through OpenGL ES (EGL);\n"
        "without FILE, the built-in scene (the film of `marey demo`, or its lamp's jump as\n"
        "a chronophotograph with --chrono). Says what it wrote on stderr (with --json: as\n"
        "{\"output\", \"frames\", \"width\", \"height\", \"fps\"} on stdout).\n",
        "Exit status: 0 ok, 1 failure (load, render, write), 2 bad usage.\n",
        options, &o.file, 1, 0};
    int prc = marey_cli_parse(&spec, argc, argv);
    if (prc != MAREY_CLI_CONTINUE) return prc;
    o.width = size[0];
    o.height = size[1];
    bool size_given = false;
    for (int i = 1; i < argc; i++) size_given |= !strncmp(argv[i], "--size", 6);
    o.skinning = (marey_view_skinning)skinning;
    o.style = (marey_render_style)style;
    if (o.spread && strcmp(o.spread, "auto")) {
        double d = 0;
        int rc = marey_cli_parse_double("render", "--spread", o.spread, 0, 0, MAREY_CLI_NO_RANGE, &d);
        if (rc) return rc;
        o.spread_value = (float)d;
    }
    camera_spec cs;
    int crc = parse_camera(o.camera, &cs);
    if (crc) return crc;
    if (!o.out) o.out = o.chrono ? "chrono.png" : "out.gif";
    if (o.chrono && marey_video_format_from_path(o.out) != MAREY_VIDEO_PNG_SEQUENCE)
        return marey_cli_usage_error("render", "--chrono writes one still: give -o FILE.png");

    if (!o.file) return make_output_folder(&o) ? 1 : render_builtin(&o);

    marey_error e = {0};
    marey_load_options lo = marey_cli_load_options(o.file, o.quiet);
    marey_asset *asset = NULL;
    marey_result res = marey_asset_load_file(o.file, &lo, &asset, &e);
    if (res != MAREY_OK) return marey_cli_report("render", res, &e);
    /* A file's own camera is used only when asked for: the cameras of sample models are
     * often set for another aspect ratio or frame only part of the animation, while the
     * automatic framing always keeps the whole animated subject in view. */
    int urc = resolve_file_camera(&cs, asset);
    if (urc) {
        marey_asset_free(asset);
        return urc;
    }
    if (!cs.from_file && !o.camera && asset->camera_count && !o.quiet)
        fprintf(stderr, "marey render: the file has %u camera%s; framing automatically "
                "(--camera file uses %s)\n", asset->camera_count,
                asset->camera_count == 1 ? "" : "s", asset->camera_count == 1 ? "it" : "them");
    int clip_rc = marey_cli_check_clip("render", asset, o.clip);
    if (clip_rc || make_output_folder(&o)) {
        marey_asset_free(asset);
        return clip_rc ? clip_rc : 1;
    }
    marey_view v;
    res = marey_view_init(&v, asset, o.clip, o.skinning, &e);
    if (res != MAREY_OK) {
        marey_asset_free(asset);
        return marey_cli_report("render", res, &e);
    }
    /* A range that starts outside the clip would show one held pose: refused. One that
     * runs past its end holds the last pose there: said. */
    if (v.clip && (o.start < 0 || o.start > v.duration)) {
        double end = (double)v.duration;
        marey_view_reset(&v);
        marey_asset_free(asset);
        return marey_cli_usage_error("render", "--start %g is outside the clip, which runs from 0 to "
                                     "%g s", (double)o.start, end);
    }
    if (v.clip && o.duration >= 0 && o.start + o.duration > v.duration + 1e-4f)
        marey_cli_warn(o.quiet, o.file, "the range runs to %g s, past the clip's end at %g s: the "
                       "last pose holds", (double)(o.start + o.duration), (double)v.duration);
    float t0 = o.start, t1 = o.duration >= 0 ? o.start + o.duration : v.duration;
    if (t1 < t0) t1 = t0;
    marey_vec3 min, max;
    marey_view_animated_bounds(&v, t0, t1, &min, &max);
    float ground = min.y;
    /* The bounds are known: from here the GPU does the skinning (the CPU only poses the
     * joints, for trails and the skeleton). Chronophotographs keep CPU vertices for their
     * own bounds. */
    if (o.skinning == MAREY_VIEW_SKIN_GPU && !o.chrono) v.skip_cpu_skinning = true;
    if (o.chrono && !size_given) {
        chrono_layout L;
        chrono_layout_make(&o, &v, &cs, t0, t1, (float)o.width / (float)o.height, &L);
        o.height = chrono_plate_height(&L, o.width);
    }
    marey_renderer *r = NULL;
    marey_render_options ro = {o.width, o.height, 4};
    res = marey_renderer_create(&ro, &r, &e);
    int rc;
    if (res != MAREY_OK) {
        rc = marey_cli_report("render", res, &e);
    } else if (o.chrono) {
        rc = render_chrono(&o, &v, r, &cs, t0, t1, ground);
    } else {
        rc = render_animation(&o, &v, r, &cs, t0, t1, ground, min, max);
    }
    marey_view_reset(&v); /* before the renderer: GPU-skinned meshes live on it */
    marey_renderer_destroy(r);
    marey_asset_free(asset);
    return rc;
}
