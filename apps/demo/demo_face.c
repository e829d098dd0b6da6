/* A blend-shape face: a sphere whose features are painted on its vertices (eyes, mouth,
 * cheeks) and three morph targets that move those vertices over the surface, so the
 * painted features change shape with them:
 *   smile     the mouth's corners rise, the cheeks puff, the eyes narrow a little;
 *   surprise  the mouth opens into an O, the eyes widen, the skull stretches up;
 *   frown     the corners fall, the upper lids drop, the head widens and sinks.
 * A WEIGHTS track (dim 3) moves between the expressions with flat keys, so each one is
 * eased into and held: p = p₀ + Σ w_k d_k (morph.h). */
#include "demo_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define RADIUS 0.45f
#define SEGMENTS 128
#define RINGS 64
#define HEAD_Y 0.80f
#define MOUTH_ROW 38 /* the ring the mouth lies on: e = π/2 − π·38/64 ≈ −0.295 rad */
#define EYE_E 0.20f
#define EYE_PHI 0.33f

static float sstep(float x)
{
    x = marey_clampf(x, 0, 1);
    return x * x * (3 - 2 * x);
}

/* Spherical coordinates of a unit direction: azimuth φ from the front (+z) towards +x,
 * elevation e above the equator. */
static void to_sph(marey_vec3 n, float *phi, float *e)
{
    *phi = atan2f(n.x, n.z);
    *e = asinf(marey_clampf(n.y, -1, 1));
}

static marey_vec3 from_sph(float phi, float e)
{
    return marey_vec3_make(cosf(e) * sinf(phi), sinf(e), cosf(e) * cosf(phi));
}

static float mouth_e(void) { return MAREY_PIF * 0.5f - MAREY_PIF * (float)MOUTH_ROW / (float)RINGS; }

/* Weight of the mouth region (1 on the mouth line's middle, 0 far from it). */
static float mouth_region(float phi, float e, float wide, float tall)
{
    return sstep(1 - fabsf(phi) / wide) * sstep(1 - fabsf(e - mouth_e()) / tall);
}

/* Angular offset of (phi, e) from the eye on `side` (±1), in the tangent plane. */
static void eye_offset(float phi, float e, int side, float *dx, float *dy)
{
    *dx = (phi - (float)side * EYE_PHI) * cosf(e);
    *dy = e - EYE_E;
}

/* Coverage of a feature at signed distance d inside its edge (d > 0 inside), blurred
 * over about one vertex spacing so that the edges, interpolated across the triangles,
 * look smooth instead of stair-stepped. */
static float cover(float d) { return sstep(d / 0.045f + 0.5f); }

static void mix(float *c, const float *f, float k)
{
    for (int i = 0; i < 3; i++) c[i] += (f[i] - c[i]) * k;
}

static void paint(float phi, float e, float out[4])
{
    static const float skin[4] = {0.97f, 0.78f, 0.36f, 1}, white[4] = {0.98f, 0.98f, 0.97f, 1},
                       pupil[4] = {0.08f, 0.07f, 0.10f, 1}, lip[4] = {0.45f, 0.08f, 0.10f, 1},
                       blush[4] = {0.97f, 0.55f, 0.42f, 1};
    memcpy(out, skin, 16);
    if (fabsf(phi) > 1.4f) return;
    for (int side = -1; side <= 1; side += 2) {
        float cx = ((phi - 0.52f * (float)side) * cosf(e)), cy = e + 0.10f;
        mix(out, blush, 0.6f * cover(0.11f - sqrtf(cx * cx + cy * cy)));
        float dx, dy;
        eye_offset(phi, e, side, &dx, &dy);
        mix(out, white, cover(0.135f - sqrtf(dx * dx + dy * dy)));
        float px = dx + 0.02f * (float)side, py = dy + 0.015f;
        mix(out, pupil, cover(0.062f - sqrtf(px * px + py * py)));
    }
    /* the mouth: a band about the mouth ring, thinning towards the corners */
    float u = fabsf(phi) / 0.40f;
    float half = 0.06f * (1 - 0.5f * fminf(u * u, 1));
    mix(out, lip, fminf(cover(half - fabsf(e - mouth_e())), cover(0.06f * (1 - u))));
}

/* The three targets' displaced unit directions (times a radial factor) for one vertex. */
static marey_vec3 smile(float phi, float e)
{
    float wm = mouth_region(phi, e, 0.78f, 0.30f);
    float corner = fminf((phi / 0.40f) * (phi / 0.40f), 1.3f);
    float e2 = e + wm * (0.15f * corner - 0.035f);
    float phi2 = phi * (1 + 0.12f * wm);
    for (int side = -1; side <= 1; side += 2) {
        float dx, dy;
        eye_offset(phi, e, side, &dx, &dy);
        float we = sstep(1 - sqrtf(dx * dx + dy * dy) / 0.30f);
        e2 -= we * 0.35f * dy; /* narrowed vertically */
    }
    float cheek = 0;
    for (int side = -1; side <= 1; side += 2) {
        float cx = (phi - 0.50f * (float)side) * cosf(e), cy = e + 0.12f;
        cheek += sstep(1 - sqrtf(cx * cx + cy * cy) / 0.30f);
    }
    return marey_vec3_scale(from_sph(phi2, e2), 1 + 0.07f * cheek);
}

static marey_vec3 surprise(float phi, float e)
{
    float wm = mouth_region(phi, e, 0.55f, 0.30f);
    float e2 = mouth_e() + (e - mouth_e()) * (1 + 3.0f * wm);
    float phi2 = phi * (1 - 0.35f * wm);
    for (int side = -1; side <= 1; side += 2) {
        float dx, dy;
        eye_offset(phi, e, side, &dx, &dy);
        float we = sstep(1 - sqrtf(dx * dx + dy * dy) / 0.32f);
        e2 += we * 0.45f * dy;
        phi2 += we * 0.35f * dx / cosf(e);
    }
    marey_vec3 p = from_sph(phi2, e2);
    p.y *= 1 + 0.16f * sstep(p.y + 0.3f);
    return p;
}

static marey_vec3 frown(float phi, float e)
{
    float wm = mouth_region(phi, e, 0.78f, 0.30f);
    float corner = fminf((phi / 0.40f) * (phi / 0.40f), 1.3f);
    float e2 = e - wm * (0.13f * corner - 0.03f);
    for (int side = -1; side <= 1; side += 2) {
        float dx, dy;
        eye_offset(phi, e, side, &dx, &dy);
        float we = sstep(1 - sqrtf(dx * dx + dy * dy) / 0.28f);
        if (dy > -0.02f) e2 -= we * 0.55f * (dy + 0.02f); /* upper lids down */
    }
    marey_vec3 p = from_sph(phi, e2);
    p.x *= 1.08f, p.z *= 1.05f, p.y *= 0.92f;
    return p;
}

marey_result mareyi_face_create(mareyi_face *f, marey_vec3 centre, marey_error *error)
{
    memset(f, 0, sizeof *f);
    marey_asset *a = marey_asset_create(NULL);
    if (!a) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    f->asset = a;
    a->node_count = 1;
    a->nodes = marey_arena_array(&a->arena, 1, sizeof(marey_node));
    a->mesh_count = 1;
    a->meshes = marey_arena_array(&a->arena, 1, sizeof(marey_mesh));
    if (!a->nodes || !a->meshes) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    a->nodes[0].name = marey_arena_strdup(&a->arena, "face");
    a->nodes[0].parent = -1;
    a->nodes[0].mesh = 0;
    a->nodes[0].skin = -1;
    a->nodes[0].in_scene = true;
    marey_transform rest = marey_transform_identity();
    rest.translation = marey_vec3_add(centre, marey_vec3_make(0, HEAD_Y, 0));
    marey_result r = marey_asset_build_skeleton(a, &rest, error);
    if (r != MAREY_OK) return r;
    static const float white[4] = {1, 1, 1, 1};
    mareyi_mesh m;
    memset(&m, 0, sizeof m);
    mareyi_mesh_sphere(&m, marey_vec3_make(0, 0, 0), RADIUS, SEGMENTS, RINGS, white);
    a->meshes[0].name = marey_arena_strdup(&a->arena, "face");
    a->meshes[0].primitive_count = 1;
    a->meshes[0].primitives = marey_arena_array(&a->arena, 1, sizeof(marey_primitive));
    if (!a->meshes[0].primitives) r = MAREY_ERROR_OUT_OF_MEMORY;
    if (r == MAREY_OK) r = mareyi_mesh_to_primitive(&m, a, true, -1, &a->meshes[0].primitives[0]);
    mareyi_mesh_free(&m);
    if (r != MAREY_OK) return mareyi_fail(error, r, "out of memory building the face");
    marey_primitive *p = &a->meshes[0].primitives[0];
    p->target_count = 3;
    p->targets = marey_arena_array(&a->arena, 3, sizeof(marey_morph_target));
    if (!p->targets) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    static const char *const names[3] = {"smile", "surprise", "frown"};
    for (int k = 0; k < 3; k++) {
        p->targets[k].name = marey_arena_strdup(&a->arena, names[k]);
        p->targets[k].positions = marey_arena_array(&a->arena, p->vertex_count, 12);
        if (!p->targets[k].positions) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    for (uint32_t i = 0; i < p->vertex_count; i++) {
        marey_vec3 n = marey_vec3_normalize_or(marey_vec3_make(p->positions[3 * i], p->positions[3 * i + 1], p->positions[3 * i + 2]),
                                               marey_vec3_make(0, 1, 0));
        float phi, e;
        to_sph(n, &phi, &e);
        paint(phi, e, p->colors + 4 * i);
        /* The poles and the back stay put (the targets only touch the front). */
        marey_vec3 q[3] = {smile(phi, e), surprise(phi, e), frown(phi, e)};
        if (fabsf(n.y) > 0.999f) q[0] = q[1] = n;
        for (int k = 0; k < 3; k++) {
            marey_vec3 d = marey_vec3_scale(marey_vec3_sub(q[k], n), RADIUS);
            memcpy(p->targets[k].positions + 3 * i, &d, 12);
        }
    }
    /* the clip: neutral, smile, surprise, frown, neutral; each held a moment */
    a->clip_count = 1;
    a->clips = marey_arena_array(&a->arena, 1, sizeof(marey_clip));
    marey_track *track = marey_arena_array(&a->arena, 1, sizeof(marey_track));
    if (!a->clips || !track) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    mareyi_keys k;
    memset(&k, 0, sizeof k);
    k.dim = 3;
    static const float times[9] = {0.0f, 0.3f, 0.8f, 1.3f, 1.8f, 2.3f, 2.8f, 3.4f, 4.0f};
    static const float w[9][3] = {{0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {1, 0, 0}, {0, 1, 0},
                                  {0, 1, 0}, {0, 0, 1}, {0, 0, 1}, {0, 0, 0}};
    for (int i = 0; i < 9; i++) mareyi_keys_add(&k, times[i], w[i], MAREYI_KEY_FLAT, NULL, NULL);
    f->period = times[8];
    track->joint = a->nodes[0].joint;
    track->path = MAREY_TRACK_WEIGHTS;
    r = mareyi_keys_curve(&k, MAREY_CURVE_SCALAR, &a->arena, &track->curve, error);
    if (r != MAREY_OK) return r;
    a->clips[0].name = marey_arena_strdup(&a->arena, "expressions");
    a->clips[0].track_count = 1;
    a->clips[0].tracks = track;
    a->clips[0].duration = marey_clip_compute_duration(&a->clips[0]);
    r = marey_view_init(&f->view, a, NULL, MAREY_VIEW_SKIN_LBS, error);
    if (r != MAREY_OK) return r;
    /* the neck and the foot it stands on */
    static const float steel[4] = {0.30f, 0.32f, 0.36f, 1};
    mareyi_mesh_frustum(&f->stand, centre, marey_vec3_add(centre, marey_vec3_make(0, 0.05f, 0)), 0.30f, 0.27f, 40, true, true, steel);
    mareyi_mesh_frustum(&f->stand, centre, marey_vec3_add(centre, marey_vec3_make(0, HEAD_Y - 0.3f, 0)), 0.07f, 0.06f, 20, false, true, steel);
    if (f->stand.failed) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    mareyi_face_pose(f, 0);
    return MAREY_OK;
}

void mareyi_face_destroy(mareyi_face *f)
{
    if (f->view.asset) marey_view_reset(&f->view);
    marey_asset_free(f->asset);
    mareyi_mesh_free(&f->stand);
    memset(f, 0, sizeof *f);
}

void mareyi_face_pose(mareyi_face *f, float t)
{
    marey_view_pose(&f->view, mareyi_wrap(t, f->period), NULL);
    const float *w = marey_player_node_weights(&f->view.player, 0);
    for (int k = 0; k < 3; k++) f->weights[k] = w ? w[k] : 0;
}

marey_result mareyi_face_draw(mareyi_face *f, marey_renderer *r, marey_error *error)
{
    const marey_view_drawable *d = &f->view.draws[0];
    const marey_primitive *p = &f->asset->meshes[0].primitives[0];
    marey_draw_mesh m;
    memset(&m, 0, sizeof m);
    m.positions = d->positions;
    m.normals = NULL; /* recomputed from the morphed triangles */
    m.colors = p->colors;
    m.vertex_count = p->vertex_count;
    m.indices = d->indices;
    m.index_count = d->index_count;
    marey_result res = marey_render_mesh(r, &m, error);
    if (res != MAREY_OK) return res;
    memset(&m, 0, sizeof m);
    m.positions = f->stand.pos;
    m.normals = f->stand.nrm;
    m.colors = f->stand.col;
    m.vertex_count = f->stand.vertex_count;
    m.indices = f->stand.idx;
    m.index_count = f->stand.index_count;
    return marey_render_mesh(r, &m, error);
}
