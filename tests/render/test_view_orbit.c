/* The viewers' orbit camera (marey_view_orbit_*) and a view's bounds over a time range
 * (marey_view_animated_bounds). Nothing here draws: no GL device is needed. */
#include "test_common.h"

#include "marey/asset.h"
#include "marey/view.h"

#include <math.h>
#include <stdlib.h>

/* Float results of a few operations on values near 1: within 1e-5 of the exact value. */
#define TOL 1e-5

static void assert_vec3_near(marey_vec3 a, marey_vec3 b, double tol)
{
    assert_near(a.x, b.x, tol);
    assert_near(a.y, b.y, tol);
    assert_near(a.z, b.z, tol);
}

/* The framing is marey_camera_frame_box's at azimuth 35°, elevation 15°, margin 8%, and
 * the orbit's camera gives that camera back; its eye lies along (sin az cos el, sin el,
 * cos az cos el) from the target. */
static void test_frame_is_render_framing(void **state)
{
    (void)state;
    marey_vec3 lo = marey_vec3_make(-1, 0, -0.5f), hi = marey_vec3_make(1, 2, 0.5f);
    float aspect = 16.0f / 9.0f;
    marey_view_orbit o = marey_view_orbit_frame(lo, hi, aspect);
    marey_camera want = marey_camera_frame_box(lo, hi, aspect, marey_radians(35), marey_radians(15), 0.08f);
    assert_near(o.azimuth, marey_radians(35), 1e-7);
    assert_near(o.elevation, marey_radians(15), 1e-7);
    marey_camera c = marey_view_orbit_camera(&o);
    double d = marey_vec3_distance(want.eye, want.target);
    assert_vec3_near(c.target, want.target, TOL);
    assert_vec3_near(c.eye, want.eye, TOL * d);
    assert_vec3_near(c.up, marey_vec3_make(0, 1, 0), 0);
    assert_near(c.fovy, want.fovy, 1e-7);
    assert_near(c.znear, want.znear, TOL * want.znear);
    assert_near(c.zfar, want.zfar, TOL * want.zfar);
    double az = MAREY_PI * 35 / 180, el = MAREY_PI * 15 / 180;
    marey_vec3 back = marey_vec3_scale(marey_vec3_sub(c.eye, c.target), (float)(1 / d));
    assert_vec3_near(back, marey_vec3_make((float)(sin(az) * cos(el)), (float)sin(el), (float)(cos(az) * cos(el))),
                     TOL);
}

/* The depth range follows the zoom: near and far stay the same multiples of the distance. */
static void test_camera_and_zoom(void **state)
{
    (void)state;
    marey_view_orbit o = {0};
    o.target = marey_vec3_make(1, 2, 3);
    o.distance = 2;
    o.fovy = 0.5f;
    o.near_k = 0.25f;
    o.far_k = 10;
    marey_camera c = marey_view_orbit_camera(&o);
    assert_vec3_near(c.eye, marey_vec3_make(1, 2, 5), TOL); /* azimuth 0: along +Z */
    assert_near(c.znear, 0.5, TOL);
    assert_near(c.zfar, 20, TOL);
    assert_near(c.fovy, 0.5, 0);
    o.azimuth = marey_radians(90);
    c = marey_view_orbit_camera(&o);
    assert_vec3_near(c.eye, marey_vec3_make(3, 2, 3), TOL); /* a quarter turn: along +X */
    marey_view_orbit_zoom(&o, 1);
    assert_near(o.distance, 1.8, TOL);
    marey_view_orbit_zoom(&o, -2);
    assert_near(o.distance, 2 / 0.9, TOL);
    c = marey_view_orbit_camera(&o);
    assert_near(c.znear, 0.25 * 2 / 0.9, TOL);
    marey_view_orbit_zoom(&o, 1000); /* no nearer than 1e-4 */
    assert_near(o.distance, 1e-4, 1e-9);
}

/* 0.01 radian a pixel; the elevation stops at ±89° (the camera never turns over). */
static void test_turn(void **state)
{
    (void)state;
    marey_view_orbit o = {0};
    o.distance = 1;
    marey_view_orbit_turn(&o, 100, -50);
    assert_near(o.azimuth, -1, TOL);
    assert_near(o.elevation, -0.5, TOL);
    marey_view_orbit_turn(&o, 0, 1e4f);
    assert_near(o.elevation, marey_radians(89), 1e-7);
    marey_view_orbit_turn(&o, -100, -1e5f);
    assert_near(o.elevation, -marey_radians(89), 1e-7);
    assert_near(o.azimuth, 0, TOL);
}

/* One node, moved in a straight line from the origin at 0 s to (2, 1, -1) at 1 s. */
static marey_asset *make_mover(void)
{
    marey_asset *a = marey_asset_create(NULL);
    a->node_count = 1;
    a->nodes = marey_arena_array(&a->arena, 1, sizeof *a->nodes);
    marey_transform rest = marey_transform_identity();
    a->nodes[0].parent = -1;
    a->nodes[0].mesh = a->nodes[0].skin = a->nodes[0].camera = -1;
    a->nodes[0].in_scene = true;
    assert_int_equal(marey_asset_build_skeleton(a, &rest, NULL), MAREY_OK);
    a->clip_count = 1;
    a->clips = marey_arena_array(&a->arena, 1, sizeof *a->clips);
    a->clips[0].duration = 1;
    a->clips[0].track_count = 1;
    marey_track *t = marey_arena_array(&a->arena, 1, sizeof *t);
    a->clips[0].tracks = t;
    static const float times[2] = {0, 1};
    static const float moves[6] = {0, 0, 0, 2, 1, -1};
    t->joint = a->nodes[0].joint;
    t->path = MAREY_TRACK_TRANSLATION;
    t->curve.type = MAREY_CURVE_SCALAR;
    t->curve.dim = 3;
    t->curve.key_count = 2;
    t->curve.times = times;
    t->curve.values = moves;
    t->curve.interp = MAREY_INTERP_LINEAR;
    return a;
}

/* Without meshes the bounds are the joints'. Over the whole clip the line's end points
 * bound it (the first and last of the 24 poses); an empty range, or one ending before it
 * starts, poses once at t0; with nothing to bound both corners are the origin. Linear
 * interpolation of these values is within float rounding: 1e-6. */
static void test_animated_bounds(void **state)
{
    (void)state;
    marey_asset *a = make_mover();
    marey_view v;
    marey_error e = {0};
    assert_int_equal(marey_view_init(&v, a, NULL, MAREY_VIEW_SKIN_LBS, &e), MAREY_OK);
    marey_vec3 lo, hi;
    marey_view_animated_bounds(&v, 0, 1, &lo, &hi);
    assert_vec3_near(lo, marey_vec3_make(0, 0, -1), 1e-6);
    assert_vec3_near(hi, marey_vec3_make(2, 1, 0), 1e-6);
    /* left posed at t1 */
    assert_vec3_near(marey_view_joint_position(&v, 0), marey_vec3_make(2, 1, -1), 1e-6);
    marey_view_animated_bounds(&v, 0.5f, 0.5f, &lo, &hi);
    assert_vec3_near(lo, marey_vec3_make(1, 0.5f, -0.5f), 1e-6);
    assert_vec3_near(hi, lo, 0);
    marey_view_animated_bounds(&v, 0.25f, 0.1f, &lo, &hi);
    assert_vec3_near(lo, marey_vec3_make(0.5f, 0.25f, -0.25f), 1e-6);
    assert_vec3_near(hi, lo, 0);
    v.is_bone[0] = false; /* nothing drawn: nothing to bound */
    marey_view_animated_bounds(&v, 0, 1, &lo, &hi);
    assert_vec3_near(lo, marey_vec3_make(0, 0, 0), 0);
    assert_vec3_near(hi, marey_vec3_make(0, 0, 0), 0);
    marey_view_reset(&v);
    marey_asset_free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_is_render_framing),
        cmocka_unit_test(test_camera_and_zoom),
        cmocka_unit_test(test_turn),
        cmocka_unit_test(test_animated_bounds),
    };
    return marey_test_run(tests, NULL, NULL);
}
