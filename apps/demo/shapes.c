/* The meshes of `marey mesh` (shapes.h), built with the scene's mesh builders. */
#include "demo_internal.h"
#include "shapes.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const float bar_a[4] = {0.93f, 0.55f, 0.22f, 1}, bar_b[4] = {0.96f, 0.90f, 0.80f, 1};
static const float clay[4] = {0.80f, 0.78f, 0.74f, 1};

/* Two unit vectors perpendicular to axis and to each other, e1 × e2 = axis. */
static void shape_basis(marey_vec3 axis, marey_vec3 *e1, marey_vec3 *e2)
{
    marey_vec3 t = fabsf(axis.y) < 0.9f ? marey_vec3_make(0, 1, 0) : marey_vec3_make(1, 0, 0);
    *e1 = marey_vec3_normalize(marey_vec3_cross(t, axis));
    *e2 = marey_vec3_cross(axis, *e1);
}

/* Quads between consecutive rings of `segments` vertices starting at `first` (ring k at
 * first + k · segments), rings running along the axis, vertices round it counter-clockwise
 * about the axis: (a, b, c) has the outward normal. */
static void ring_quads(mareyi_mesh *m, uint32_t first, uint32_t rings, uint32_t segments)
{
    for (uint32_t k = 0; k + 1 < rings; k++)
        for (uint32_t s = 0; s < segments; s++) {
            uint32_t a = first + k * segments + s, b = first + k * segments + (s + 1) % segments;
            uint32_t c = b + segments, d = a + segments;
            mareyi_mesh_triangle(m, a, b, c);
            mareyi_mesh_triangle(m, a, c, d);
        }
}

/* A fan from `pole` to the ring at `ring`: below the rings (bottom) or above them. */
static void pole_fan(mareyi_mesh *m, uint32_t pole, uint32_t ring, uint32_t segments, bool bottom)
{
    for (uint32_t s = 0; s < segments; s++) {
        uint32_t a = ring + s, b = ring + (s + 1) % segments;
        if (bottom)
            mareyi_mesh_triangle(m, pole, b, a);
        else
            mareyi_mesh_triangle(m, pole, a, b);
    }
}

/* The segment p0–p1 swept by a ball of radius r, welded and closed: a pole, `cap` rings
 * per hemisphere, `side` rings between the hemispheres, the other pole. p0 == p1 with
 * side 0 gives a sphere, whose two hemispheres share their equator. */
static void capsule(mareyi_mesh *m, marey_vec3 p0, marey_vec3 p1, float r, uint32_t segments,
                    uint32_t cap, uint32_t side, float phase, const float color[4])
{
    marey_vec3 axis = marey_vec3_normalize_or(marey_vec3_sub(p1, p0), marey_vec3_make(0, 1, 0));
    marey_vec3 e1, e2;
    shape_basis(axis, &e1, &e2);
    uint32_t pole0 = mareyi_mesh_vertex(m, marey_vec3_add(p0, marey_vec3_scale(axis, -r)),
                                        marey_vec3_neg(axis), color);
    bool sphere = side == 0 && marey_vec3_distance(p0, p1) == 0;
    uint32_t first = m->vertex_count, rings = 2 * cap + side - (sphere ? 1 : 0);
    for (uint32_t k = 0; k < rings; k++) {
        /* latitude from −90° (p0's pole) to +90° (p1's), the side rings at 0 */
        marey_vec3 c;
        float phi;
        if (k < cap) {
            c = p0;
            phi = -0.5f * MAREY_PIF + 0.5f * MAREY_PIF * (float)(k + 1) / (float)cap;
        } else if (k < cap + side) {
            c = marey_vec3_lerp(p0, p1, (float)(k - cap + 1) / (float)(side + 1));
            phi = 0;
        } else {
            c = p1;
            phi = 0.5f * MAREY_PIF * (float)(k - cap - side + (sphere ? 1 : 0)) / (float)cap;
        }
        for (uint32_t s = 0; s < segments; s++) {
            float a = 2.0f * MAREY_PIF * ((float)s + phase) / (float)segments;
            marey_vec3 radial = marey_vec3_add(marey_vec3_scale(e1, cosf(a)), marey_vec3_scale(e2, sinf(a)));
            marey_vec3 n = marey_vec3_add(marey_vec3_scale(axis, sinf(phi)), marey_vec3_scale(radial, cosf(phi)));
            mareyi_mesh_vertex(m, marey_vec3_add(c, marey_vec3_scale(n, r)), n, color);
        }
    }
    uint32_t pole1 = mareyi_mesh_vertex(m, marey_vec3_add(p1, marey_vec3_scale(axis, r)), axis, color);
    pole_fan(m, pole0, first, segments, true);
    ring_quads(m, first, rings, segments);
    pole_fan(m, pole1, first + (rings - 1) * segments, segments, false);
}

static void cylinder(mareyi_mesh *m, float length, float radius, uint32_t rings, uint32_t segments)
{
    marey_vec3 axis = marey_vec3_make(0, 1, 0), e1, e2;
    shape_basis(axis, &e1, &e2);
    for (uint32_t k = 0; k < rings; k++) {
        float y = length * (float)k / (float)(rings - 1);
        for (uint32_t s = 0; s < segments; s++) {
            float a = 2.0f * MAREY_PIF * (float)s / (float)segments;
            marey_vec3 n = marey_vec3_add(marey_vec3_scale(e1, cosf(a)), marey_vec3_scale(e2, sinf(a)));
            mareyi_mesh_vertex(m, marey_vec3_add(marey_vec3_make(0, y, 0), marey_vec3_scale(n, radius)), n, clay);
        }
    }
    uint32_t c0 = mareyi_mesh_vertex(m, marey_vec3_make(0, 0, 0), marey_vec3_neg(axis), clay);
    uint32_t c1 = mareyi_mesh_vertex(m, marey_vec3_make(0, length, 0), axis, clay);
    ring_quads(m, 0, rings, segments);
    pole_fan(m, c0, 0, segments, true);
    pole_fan(m, c1, (rings - 1) * segments, segments, false);
}

void marey_shape_humanoid(float height, const char **names, int32_t *parents, marey_transform *rest)
{
    /* Joint positions in fractions of the height, the figure's left on +x. */
    static const struct {
        const char *name;
        int32_t parent;
        float x, y, z;
    } joints[MAREY_SHAPE_HUMANOID_JOINTS] = {
        {"hips", -1, 0, 0.53f, 0},        {"spine", 0, 0, 0.62f, 0},
        {"chest", 1, 0, 0.74f, 0},        {"neck", 2, 0, 0.83f, 0},
        {"head", 3, 0, 0.87f, 0},         {"head_end", 4, 0, 1.0f, 0},
        {"shoulder_l", 2, 0.09f, 0.81f, 0}, {"elbow_l", 6, 0.26f, 0.81f, 0},
        {"wrist_l", 7, 0.42f, 0.81f, 0},  {"hand_l", 8, 0.50f, 0.81f, 0},
        {"shoulder_r", 2, -0.09f, 0.81f, 0}, {"elbow_r", 10, -0.26f, 0.81f, 0},
        {"wrist_r", 11, -0.42f, 0.81f, 0}, {"hand_r", 12, -0.50f, 0.81f, 0},
        {"hip_l", 0, 0.09f, 0.50f, 0},    {"knee_l", 14, 0.09f, 0.28f, 0},
        {"ankle_l", 15, 0.09f, 0.07f, 0}, {"toe_l", 16, 0.09f, 0.035f, 0.11f},
        {"hip_r", 0, -0.09f, 0.50f, 0},   {"knee_r", 18, -0.09f, 0.28f, 0},
        {"ankle_r", 19, -0.09f, 0.07f, 0}, {"toe_r", 20, -0.09f, 0.035f, 0.11f},
    };
    float h = height > 0 ? height : 1.8f;
    for (uint32_t j = 0; j < MAREY_SHAPE_HUMANOID_JOINTS; j++) {
        names[j] = joints[j].name;
        parents[j] = joints[j].parent;
        rest[j] = marey_transform_identity();
        float px = 0, py = 0, pz = 0;
        if (joints[j].parent >= 0) {
            px = joints[joints[j].parent].x, py = joints[joints[j].parent].y, pz = joints[joints[j].parent].z;
        }
        rest[j].translation = marey_vec3_make(h * (joints[j].x - px), h * (joints[j].y - py), h * (joints[j].z - pz));
    }
}

/* The body's capsules, one per bone of the skeleton in its rest pose (shapes.h). */
static marey_result body(mareyi_mesh *m, const marey_skeleton *sk, uint32_t segments, marey_error *error)
{
    uint32_t n = sk->joint_count;
    marey_mat4 *model = malloc((size_t)n * sizeof *model);
    uint32_t *children = calloc(n, sizeof *children), *leaves = calloc(n, sizeof *leaves);
    uint32_t *depth = calloc(n, sizeof *depth);
    if (!model || !children || !leaves || !depth) {
        free(model), free(children), free(leaves), free(depth);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    marey_fk_local_to_model(sk, sk->rest, NULL, 0, n, model);
    marey_vec3 lo = marey_vec3_make(INFINITY, INFINITY, INFINITY), hi = marey_vec3_neg(lo);
    for (uint32_t j = 0; j < n; j++) {
        marey_vec3 p = marey_vec3_make(model[j].m[12], model[j].m[13], model[j].m[14]);
        lo = marey_vec3_min(lo, p), hi = marey_vec3_max(hi, p);
        if (sk->parents[j] >= 0) children[sk->parents[j]]++;
        if (sk->parents[j] >= 0) depth[j] = depth[sk->parents[j]] + 1;
    }
    /* leaves below each joint, children first (parents come before their children) */
    for (uint32_t j = n; j-- > 0;) {
        if (!children[j]) leaves[j] = 1;
        if (sk->parents[j] >= 0) leaves[sk->parents[j]] += leaves[j];
    }
    marey_vec3 ext = marey_vec3_sub(hi, lo);
    float H = fmaxf(ext.x, fmaxf(ext.y, ext.z));
    uint32_t bones = 0;
    marey_result r = MAREY_OK;
    if (!(H > 0) || !isfinite(H)) {
        r = mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                        "body: the skeleton's joints all lie at one point in its rest pose");
        goto done;
    }
    for (uint32_t j = 0; j < n; j++) {
        int32_t p = sk->parents[j];
        if (p < 0) continue;
        marey_vec3 a = marey_vec3_make(model[p].m[12], model[p].m[13], model[p].m[14]);
        marey_vec3 b = marey_vec3_make(model[j].m[12], model[j].m[13], model[j].m[14]);
        float L = marey_vec3_distance(a, b);
        if (!(L >= 1e-4f * H)) continue;
        bones++;
        /* A bone and its parent's bone turn their rings half a segment apart: two bones in
         * line with the same radius (a straight leg) would otherwise put a ring of each on
         * the same points where they meet, and welding would sew them together. */
        float phase = (depth[j] & 1) ? 0.5f : 0.0f;
        if (!children[j]) {
            capsule(m, marey_vec3_lerp(a, b, 0.5f), marey_vec3_lerp(a, b, 0.5f),
                    fminf(0.55f * L, 0.065f * H), segments, segments / 2, 0, phase, clay);
            continue;
        }
        float radius = leaves[j] >= 3 ? 0.09f * H : fminf(0.28f * L, 0.045f * H);
        /* rings along the side about every half radius, so that the limb can bend */
        float along = L / (0.5f * radius) - 1;
        uint32_t side = along < 1 ? 1 : along > 48 ? 48 : (uint32_t)along;
        capsule(m, a, b, radius, segments, segments / 4 + 1, side, phase, clay);
    }
    if (!bones)
        r = mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                        "body: the skeleton has no bone longer than 1/10000 of its size");
done:
    free(model), free(children), free(leaves), free(depth);
    return r;
}

static marey_result check_size(float v, const char *name, marey_error *error)
{
    if (v == 0 || (isfinite(v) && v > 0)) return MAREY_OK;
    return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "%s = %g: must be a finite number > 0", name, (double)v);
}

static marey_result check_count(uint32_t v, uint32_t min, uint32_t max, const char *name, marey_error *error)
{
    if (v == 0 || (v >= min && v <= max)) return MAREY_OK;
    return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "%s = %u: must be in %u..%u", name, v, min, max);
}

marey_result marey_shape_create(const marey_shape_options *options, marey_asset **out, marey_error *error)
{
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out is NULL");
    *out = NULL;
    marey_shape_options o;
    memset(&o, 0, sizeof o);
    if (options) o = *options;
    if (o.kind > MAREY_SHAPE_BODY)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "unknown shape %d", (int)o.kind);
    marey_result r = MAREY_OK;
    static const char *const axis_names[3] = {"divisions x", "divisions y", "divisions z"};
    if (r == MAREY_OK) r = check_size(o.length, "length", error);
    if (r == MAREY_OK) r = check_size(o.width, "width", error);
    if (r == MAREY_OK) r = check_size(o.radius, "radius", error);
    if (r == MAREY_OK) r = check_size(o.height, "height", error);
    for (int k = 0; k < 3 && r == MAREY_OK; k++)
        r = check_count(o.divisions[k], 1, MAREY_SHAPE_MAX_DIVISIONS, axis_names[k], error);
    if (r == MAREY_OK) r = check_count(o.rings, 2, MAREY_SHAPE_MAX_RINGS, "rings", error);
    if (r == MAREY_OK) r = check_count(o.segments, 3, MAREY_SHAPE_MAX_SEGMENTS, "segments", error);
    if (r != MAREY_OK) return r;
    if (o.kind == MAREY_SHAPE_BODY && o.skeleton) {
        r = marey_skeleton_validate(o.skeleton, error);
        if (r != MAREY_OK) return r;
    }

    mareyi_mesh m;
    memset(&m, 0, sizeof m);
    static const char *const names[3] = {"bar", "cylinder", "body"};
    switch (o.kind) {
    case MAREY_SHAPE_BAR: {
        float len = o.length ? o.length : 2.0f, w = o.width ? o.width : 0.4f;
        static const uint32_t defaults[3] = {2, 16, 2};
        uint32_t div[3];
        for (int k = 0; k < 3; k++) div[k] = o.divisions[k] ? o.divisions[k] : defaults[k];
        mareyi_mesh_box_checker(&m, marey_vec3_make(-0.5f * w, 0, -0.5f * w), marey_vec3_make(0.5f * w, len, 0.5f * w),
                                div, bar_a, bar_b);
        break;
    }
    case MAREY_SHAPE_CYLINDER:
        cylinder(&m, o.length ? o.length : 2.0f, o.radius ? o.radius : 0.25f, o.rings ? o.rings : 21,
                 o.segments ? o.segments : 12);
        break;
    case MAREY_SHAPE_BODY: {
        const char *jn[MAREY_SHAPE_HUMANOID_JOINTS];
        int32_t parents[MAREY_SHAPE_HUMANOID_JOINTS];
        marey_transform rest[MAREY_SHAPE_HUMANOID_JOINTS];
        marey_skeleton built = {MAREY_SHAPE_HUMANOID_JOINTS, parents, NULL, rest, NULL};
        if (!o.skeleton) marey_shape_humanoid(o.height, jn, parents, rest);
        r = body(&m, o.skeleton ? o.skeleton : &built, o.segments ? o.segments : 12, error);
        break;
    }
    }
    if (r != MAREY_OK) {
        mareyi_mesh_free(&m);
        return r;
    }
    if (m.failed) {
        mareyi_mesh_free(&m);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory building the %s", names[o.kind]);
    }

    marey_asset *a = marey_asset_create(NULL);
    if (!a) {
        mareyi_mesh_free(&m);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    marey_transform rest = marey_transform_identity();
    r = mareyi_demo_asset_arrays(a, 1, &clay, 1, 0.6f, error);
    if (r == MAREY_OK) r = mareyi_demo_chain_nodes(a, &names[o.kind], 1, &rest, error);
    if (r == MAREY_OK) r = marey_asset_build_skeleton(a, &rest, error);
    if (r == MAREY_OK) {
        a->meshes[0].name = marey_arena_strdup(&a->arena, names[o.kind]);
        a->meshes[0].primitive_count = 1;
        a->meshes[0].primitives = marey_arena_array(&a->arena, 1, sizeof(marey_primitive));
        if (!a->meshes[0].name || !a->meshes[0].primitives) r = MAREY_ERROR_OUT_OF_MEMORY;
        /* the bar keeps its checkerboard as vertex colours (glTF COLOR_0; OBJ has none) */
        if (r == MAREY_OK)
            r = mareyi_mesh_to_primitive(&m, a, o.kind == MAREY_SHAPE_BAR, 0, &a->meshes[0].primitives[0]);
        if (r != MAREY_OK) r = mareyi_fail(error, r, "out of memory");
    }
    mareyi_mesh_free(&m);
    if (r != MAREY_OK) {
        marey_asset_free(a);
        return r;
    }
    *out = a;
    return MAREY_OK;
}
