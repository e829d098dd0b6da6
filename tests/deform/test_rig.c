/* marey_rig: a tube skinned to a three-joint chain, the result's nodes, skin, inverse bind
 * matrices, world-space positions and weights; skipped primitives and dropped tracks as
 * warnings; each input's failures named; allocation failures. */
#include "test_common.h"

#include "alloc_sweep.h"

#include "marey/asset.h"
#include "marey/rig.h"
#include "marey/skeleton.h"

#include <float.h>
#include <string.h>

#define RINGS 9
#define SIDES 8
#define TUBE_VERTICES (RINGS * SIDES)
#define TUBE_TRIANGLES (2 * (RINGS - 1) * SIDES)

static void *arena_array(marey_asset *a, size_t count, size_t size)
{
    void *p = marey_arena_array(&a->arena, count, size);
    assert_non_null(p);
    memset(p, 0, count * size);
    return p;
}

/* A mesh asset: one node, translated by (0, 0.5, 0), whose mesh is a tube of radius 0.2
 * from y = -0.5 to 1.5 (so 0 to 2 in world space); with `points`, a second primitive
 * of mode POINTS; `bad_index`: one index past the vertices. */
static marey_asset *make_mesh(bool points, bool bad_index)
{
    marey_asset *a = marey_asset_create(NULL);
    assert_non_null(a);
    a->node_count = 1;
    a->nodes = arena_array(a, 1, sizeof *a->nodes);
    a->nodes[0].parent = -1;
    a->nodes[0].mesh = 0;
    a->nodes[0].skin = -1;
    a->nodes[0].camera = -1;
    a->nodes[0].in_scene = true;
    a->mesh_count = 1;
    a->meshes = arena_array(a, 1, sizeof *a->meshes);
    marey_primitive *p = arena_array(a, 2, sizeof *p);
    a->meshes[0].primitives = p;
    a->meshes[0].primitive_count = points ? 2 : 1;
    float *pos = arena_array(a, TUBE_VERTICES * 3, sizeof *pos);
    uint32_t *idx = arena_array(a, TUBE_TRIANGLES * 3, sizeof *idx);
    for (int i = 0; i < RINGS; i++)
        for (int k = 0; k < SIDES; k++) {
            float *v = pos + 3 * (i * SIDES + k);
            float angle = 2.0f * (float)MAREY_PI * (float)k / SIDES;
            v[0] = 0.2f * cosf(angle);
            v[1] = -0.5f + 2.0f * (float)i / (RINGS - 1);
            v[2] = 0.2f * sinf(angle);
        }
    uint32_t t = 0;
    for (uint32_t i = 0; i + 1 < RINGS; i++)
        for (uint32_t k = 0; k < SIDES; k++) {
            uint32_t a0 = i * SIDES + k, b0 = i * SIDES + (k + 1) % SIDES;
            uint32_t q[6] = {a0, a0 + SIDES, b0 + SIDES, a0, b0 + SIDES, b0};
            for (int c = 0; c < 6; c++) idx[t++] = q[c];
        }
    if (bad_index) idx[5] = TUBE_VERTICES;
    p[0].mode = MAREY_PRIMITIVE_TRIANGLES;
    p[0].vertex_count = TUBE_VERTICES;
    p[0].positions = pos;
    p[0].index_count = TUBE_TRIANGLES * 3;
    p[0].indices = idx;
    p[0].material = -1;
    p[1].mode = MAREY_PRIMITIVE_POINTS;
    p[1].vertex_count = 2;
    p[1].positions = pos;
    p[1].material = -1;
    marey_transform rest = marey_transform_identity();
    rest.translation = marey_vec3_make(0, 0.5f, 0);
    assert_int_equal(marey_asset_build_skeleton(a, &rest, NULL), MAREY_OK);
    return a;
}

/* A skeleton asset: root at the origin, mid at y = 1, tip at y = 2 (no skin, no mesh: every
 * joint is kept); `clip`: one clip with a rotation track on mid and a weights track (left
 * out of the rig with a warning). `joints` 0: no node at all. */
static const float clip_times[2] = {0, 1};
static const float clip_rotations[8] = {0, 0, 0, 1, 0, 0, 0.70710678f, 0.70710678f};
static const float clip_weights[2] = {0, 1};
static marey_asset *make_skeleton(int joints, bool clip)
{
    marey_asset *a = marey_asset_create(NULL);
    assert_non_null(a);
    static const char *const names[3] = {"root", "mid", "tip"};
    marey_transform rest[3];
    a->node_count = (uint32_t)joints;
    a->nodes = arena_array(a, 3, sizeof *a->nodes);
    for (int i = 0; i < joints; i++) {
        a->nodes[i].name = marey_arena_strdup(&a->arena, names[i]);
        a->nodes[i].parent = i - 1;
        a->nodes[i].mesh = a->nodes[i].skin = a->nodes[i].camera = -1;
        a->nodes[i].in_scene = true;
        rest[i] = marey_transform_identity();
        if (i) rest[i].translation = marey_vec3_make(0, 1, 0);
    }
    assert_int_equal(marey_asset_build_skeleton(a, rest, NULL), MAREY_OK);
    if (clip) {
        a->clip_count = 1;
        a->clips = arena_array(a, 1, sizeof *a->clips);
        marey_track *tr = arena_array(a, 2, sizeof *tr);
        a->clips[0].name = marey_arena_strdup(&a->arena, "bend");
        a->clips[0].tracks = tr;
        a->clips[0].track_count = 2;
        tr[0].joint = 1;
        tr[0].path = MAREY_TRACK_ROTATION;
        tr[0].curve.type = MAREY_CURVE_QUAT;
        tr[0].curve.dim = 4;
        tr[0].curve.key_count = 2;
        tr[0].curve.times = clip_times;
        tr[0].curve.values = clip_rotations;
        tr[0].curve.interp = MAREY_INTERP_LINEAR;
        tr[1].joint = 0;
        tr[1].path = MAREY_TRACK_WEIGHTS;
        tr[1].curve.type = MAREY_CURVE_SCALAR;
        tr[1].curve.dim = 1;
        tr[1].curve.key_count = 2;
        tr[1].curve.times = clip_times;
        tr[1].curve.values = clip_weights;
        tr[1].curve.interp = MAREY_INTERP_LINEAR;
        a->clips[0].duration = marey_clip_compute_duration(&a->clips[0]);
    }
    return a;
}

typedef struct warnings_seen {
    int count;
    marey_warning_code codes[8];
} warnings_seen;

static void on_warning(const marey_warning *w, void *user)
{
    warnings_seen *s = user;
    if (s->count < 8) s->codes[s->count] = w->code;
    s->count++;
}

static void test_rig_tube(void **state)
{
    (void)state;
    marey_asset *mesh = make_mesh(false, false), *sk = make_skeleton(3, false), *out = NULL;
    marey_rig_options o;
    memset(&o, 0, sizeof o);
    o.format = MAREY_FORMAT_GLB;
    marey_rig_report rep;
    marey_error err = {0};
    assert_int_equal(marey_rig(mesh, sk, &o, &out, &rep, &err), MAREY_OK);
    assert_non_null(out);
    assert_int_equal(out->format, MAREY_FORMAT_GLB);
    /* The three joints, then the mesh node. */
    assert_int_equal(out->node_count, 4);
    assert_string_equal(out->nodes[0].name, "root");
    assert_string_equal(out->nodes[2].name, "tip");
    assert_int_equal(out->nodes[2].parent, 1);
    assert_int_equal(out->nodes[3].mesh, 0);
    assert_int_equal(out->nodes[3].skin, 0);
    assert_int_equal(out->skin_count, 1);
    assert_int_equal(out->skins[0].joint_count, 3);
    /* Two bones (root→mid, mid→tip; the leaf drives nothing), every vertex weighted. */
    assert_int_equal(rep.bones, 2);
    assert_int_equal(rep.joints, 3);
    assert_int_equal(rep.vertices, TUBE_VERTICES);
    assert_int_equal(rep.triangles, TUBE_TRIANGLES);
    assert_int_equal(rep.primitives_skipped, 0);
    const marey_primitive *p = &out->meshes[0].primitives[0];
    assert_int_equal(p->vertex_count, TUBE_VERTICES);
    assert_int_equal(p->influence_count, 4);
    assert_ptr_equal(p->indices, mesh->meshes[0].primitives[0].indices); /* shared */
    /* The mid joint's inverse bind matrix undoes its rest translation (0, 1, 0): exact,
     * the inverse of a pure translation is a negation. */
    assert_float_equal(out->skins[0].inverse_bind[1].m[13], -1.0f, 0.0f);
    assert_float_equal(out->skins[0].inverse_bind[1].m[15], 1.0f, 0.0f);
    for (uint32_t v = 0; v < TUBE_VERTICES; v++) {
        /* World space: the node's translation applied (one float add: exact to an ulp of 2). */
        const float *q = p->positions + 3 * v;
        float y = 2.0f * (float)(v / SIDES) / (RINGS - 1);
        assert_float_equal(q[1], y, 4.0f * FLT_EPSILON);
        /* Four weights summing to one: a rounding of each of the four terms. */
        float sum = 0;
        for (int k = 0; k < 4; k++) sum += p->weights[4 * v + k];
        assert_float_equal(sum, 1.0f, 8.0f * FLT_EPSILON);
        /* The bone nearest the vertex dominates (slot 0): the lower ring on root→mid, the
         * upper one on mid→tip. */
        if (y < 0.3f) assert_int_equal(p->joints[4 * v], 0);
        if (y > 1.7f) assert_int_equal(p->joints[4 * v], 1);
    }
    marey_asset_free(out);
    marey_asset_free(sk);
    marey_asset_free(mesh);
}

static void test_rig_warnings(void **state)
{
    (void)state;
    marey_asset *mesh = make_mesh(true, false), *sk = make_skeleton(3, true), *out = NULL;
    warnings_seen seen = {0, {0}};
    marey_rig_options o;
    memset(&o, 0, sizeof o);
    o.weights.max_influences = 2;
    o.warning = on_warning;
    o.warning_user = &seen;
    marey_rig_report rep;
    assert_int_equal(marey_rig(mesh, sk, &o, &out, &rep, NULL), MAREY_OK);
    assert_int_equal(rep.primitives_skipped, 1);
    assert_int_equal(rep.tracks_dropped, 1);
    assert_int_equal(seen.count, 2);
    assert_int_equal(seen.codes[0], MAREY_WARNING_IGNORED);
    assert_int_equal(seen.codes[1], MAREY_WARNING_IGNORED);
    assert_int_equal(out->warning_count, 2);
    /* The rotation track comes along, on the output's "mid" joint. */
    assert_int_equal(out->clip_count, 1);
    assert_int_equal(out->clips[0].track_count, 1);
    assert_int_equal(out->clips[0].tracks[0].joint, out->nodes[1].joint);
    assert_float_equal(out->clips[0].duration, 1.0f, 0.0f);
    assert_int_equal(out->meshes[0].primitive_count, 1);
    assert_int_equal(out->meshes[0].primitives[0].influence_count, 2);
    marey_asset_free(out);
    marey_asset_free(sk);
    marey_asset_free(mesh);
}

static void test_rig_failures(void **state)
{
    (void)state;
    marey_asset *mesh = make_mesh(false, false), *sk = make_skeleton(3, false), *out = NULL;
    marey_rig_report rep;
    marey_error err = {0};
    assert_int_equal(marey_rig(NULL, sk, NULL, &out, &rep, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_rig(mesh, sk, NULL, NULL, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    /* No triangles: the mesh is at fault. */
    marey_asset *pts = make_mesh(true, false);
    pts->meshes[0].primitives[0].mode = MAREY_PRIMITIVE_LINES;
    assert_int_equal(marey_rig(pts, sk, NULL, &out, &rep, &err), MAREY_ERROR_INVALID_DATA);
    assert_null(out);
    assert_int_equal(rep.failed_input, MAREY_RIG_INPUT_MESH);
    assert_non_null(strstr(err.message, "no triangle"));
    /* An index past the vertices. */
    marey_asset *bad = make_mesh(false, true);
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_rig(bad, sk, NULL, &out, &rep, &err), MAREY_ERROR_INVALID_DATA);
    assert_int_equal(rep.failed_input, MAREY_RIG_INPUT_MESH);
    /* No joints: the skeleton is. */
    marey_asset *none = make_skeleton(0, false);
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_rig(mesh, none, NULL, &out, &rep, &err), MAREY_ERROR_INVALID_DATA);
    assert_int_equal(rep.failed_input, MAREY_RIG_INPUT_SKELETON);
    assert_null(out);
    marey_asset_free(none);
    marey_asset_free(bad);
    marey_asset_free(pts);
    marey_asset_free(sk);
    marey_asset_free(mesh);
}

typedef struct sweep_inputs {
    const marey_asset *mesh, *sk;
} sweep_inputs;

static marey_result rig_with(void *user, const marey_allocator *al, marey_error *err)
{
    const sweep_inputs *in = user;
    marey_rig_options o;
    memset(&o, 0, sizeof o);
    o.allocator = *al;
    marey_asset *out = NULL;
    marey_result r = marey_rig(in->mesh, in->sk, &o, &out, NULL, err);
    if (r != MAREY_OK && out) return MAREY_ERROR_INVALID_ARGUMENT; /* a failure returns nothing */
    marey_asset_free(out);
    return r;
}

/* Every allocation of the rig's own (scratch, the result's arena) failed in turn. */
static void test_rig_alloc_failures(void **state)
{
    (void)state;
    sweep_inputs in = {make_mesh(true, false), make_skeleton(3, true)};
    size_t n = marey_test_alloc_sweep("marey_rig", rig_with, &in, NULL);
    assert_true(n > 10);
    marey_asset_free((marey_asset *)in.sk);
    marey_asset_free((marey_asset *)in.mesh);
}


/* What the input mesh carries besides positions is kept: materials, textures, images and
 * samplers (shared), texture coordinates and colours (shared), tangents and morph targets
 * (moved into world space with the node: here a quarter turn about z, x → y, y → −x, so
 * every value below is exact up to the rounding of cos(π/2) ≈ −4.4e-8), and the mesh's
 * default morph weights. With the identity the arrays are shared as they are. */
static void test_rig_keeps_targets_tangents_materials(void **state)
{
    (void)state;
    marey_asset *sk = make_skeleton(3, false);
    for (int turn = 0; turn < 2; turn++) {
        marey_asset *mesh = make_mesh(false, false), *out = NULL;
        marey_primitive *p = &mesh->meshes[0].primitives[0];
        float *nrm = arena_array(mesh, TUBE_VERTICES * 3, sizeof *nrm);
        float *tan = arena_array(mesh, TUBE_VERTICES * 4, sizeof *tan);
        float *uv1 = arena_array(mesh, TUBE_VERTICES * 2, sizeof *uv1);
        float *col = arena_array(mesh, TUBE_VERTICES * 4, sizeof *col);
        float *dpos = arena_array(mesh, TUBE_VERTICES * 3, sizeof *dpos);
        float *dnrm = arena_array(mesh, TUBE_VERTICES * 3, sizeof *dnrm);
        for (int v = 0; v < TUBE_VERTICES; v++) {
            nrm[3 * v] = 1;        /* +x */
            tan[4 * v + 1] = 1;    /* +y, handedness -1 */
            tan[4 * v + 3] = -1;
            dpos[3 * v] = 0.25f;   /* +x/4 */
            dnrm[3 * v] = -1;      /* morphed normal: +y */
            dnrm[3 * v + 1] = 1;
        }
        p->normals = nrm;
        p->tangents = tan;
        p->texcoords1 = uv1;
        p->colors = col;
        p->material = 0;
        p->target_count = 1;
        p->targets = arena_array(mesh, 1, sizeof *p->targets);
        p->targets[0].name = marey_arena_strdup(&mesh->arena, "bulge");
        p->targets[0].positions = dpos;
        p->targets[0].normals = dnrm;
        mesh->meshes[0].weight_count = 1;
        mesh->meshes[0].weights = arena_array(mesh, 1, sizeof(float));
        mesh->meshes[0].weights[0] = 0.25f;
        mesh->material_count = 1;
        mesh->materials = arena_array(mesh, 1, sizeof *mesh->materials);
        mesh->texture_count = mesh->image_count = mesh->sampler_count = 1;
        mesh->textures = arena_array(mesh, 1, sizeof *mesh->textures);
        mesh->images = arena_array(mesh, 1, sizeof *mesh->images);
        mesh->samplers = arena_array(mesh, 1, sizeof *mesh->samplers);
        marey_transform *rest = &mesh->skeleton.rest[0];
        rest->translation = marey_vec3_make(0, 0, 0);
        if (turn) rest->rotation = marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 0.5f * (float)MAREY_PI);
        marey_error err = {0};
        assert_int_equal(marey_rig(mesh, sk, NULL, &out, NULL, &err), MAREY_OK);
        assert_ptr_equal(out->materials, mesh->materials);
        assert_ptr_equal(out->textures, mesh->textures);
        assert_ptr_equal(out->images, mesh->images);
        assert_ptr_equal(out->samplers, mesh->samplers);
        assert_int_equal(out->texture_count, 1);
        assert_int_equal(out->image_count, 1);
        assert_int_equal(out->sampler_count, 1);
        const marey_primitive *q = &out->meshes[0].primitives[0];
        assert_int_equal(q->material, 0);
        assert_ptr_equal(q->texcoords1, uv1);
        assert_ptr_equal(q->colors, col);
        assert_int_equal(q->target_count, 1);
        assert_string_equal(q->targets[0].name, "bulge");
        assert_int_equal(out->meshes[0].weight_count, 1);
        assert_float_equal(out->meshes[0].weights[0], 0.25f, 0.0f);
        assert_non_null(q->tangents);
        if (!turn) {
            assert_ptr_equal(q->targets[0].positions, dpos);
            assert_ptr_equal(q->targets[0].normals, dnrm);
            assert_ptr_equal(q->tangents, tan);
            assert_ptr_equal(q->normals, nrm);
        } else {
            const float tol = 1e-7f; /* cos(π/2) in float, times values of size 1 */
            for (int v = 0; v < TUBE_VERTICES; v++) {
                const float *n = q->normals + 3 * v, *t = q->tangents + 4 * v;
                const float *d = q->targets[0].positions + 3 * v, *dn = q->targets[0].normals + 3 * v;
                assert_float_equal(n[0], 0, tol);
                assert_float_equal(n[1], 1, tol);
                assert_float_equal(t[0], -1, tol);
                assert_float_equal(t[1], 0, tol);
                assert_float_equal(t[3], -1, 0); /* a rotation keeps the handedness */
                assert_float_equal(d[0], 0, tol);
                assert_float_equal(d[1], 0.25f, tol);
                /* (normalised) world normal of the morphed normal +y is −x: delta (−1, −1). */
                assert_float_equal(dn[0], -1, tol);
                assert_float_equal(dn[1], -1, tol);
                assert_float_equal(dn[2], 0, tol);
            }
        }
        marey_asset_free(out);
        marey_asset_free(mesh);
    }
    marey_asset_free(sk);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rig_tube),
        cmocka_unit_test(test_rig_keeps_targets_tangents_materials),
        cmocka_unit_test(test_rig_warnings),
        cmocka_unit_test(test_rig_failures),
        cmocka_unit_test(test_rig_alloc_failures),
    };
    return marey_test_run(tests, NULL, NULL);
}
