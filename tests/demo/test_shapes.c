/* The meshes of `marey mesh` (apps/demo/shapes.h): counts, closed and consistently wound
 * surfaces, unit normals, sizes, the built-in figure's skeleton, and every refusal. */
#include "test_common.h"

#include "shapes.h"

#include <stdlib.h>
#include <string.h>

/* Every directed edge (a, b) of the triangles appears once, and (b, a) once: the surface
 * is closed, manifold and wound one way. Counted by sorting the directed edges. */
static int cmp_edge(const void *a, const void *b)
{
    const uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

static bool closed(const marey_primitive *p)
{
    size_t n = p->index_count;
    uint64_t *e = malloc(n * sizeof *e);
    assert_non_null(e);
    for (size_t t = 0; t < n; t += 3)
        for (int k = 0; k < 3; k++)
            e[t + k] = (uint64_t)p->indices[t + k] << 32 | p->indices[t + (k + 1) % 3];
    qsort(e, n, sizeof *e, cmp_edge);
    bool ok = true;
    for (size_t i = 0; i < n && ok; i++) {
        if (i + 1 < n && e[i] == e[i + 1]) ok = false; /* an edge run twice the same way */
        uint64_t rev = (e[i] & 0xffffffffu) << 32 | e[i] >> 32;
        if (!bsearch(&rev, e, n, sizeof *e, cmp_edge)) ok = false;
    }
    free(e);
    return ok;
}

/* The signed volume, Σ (a · (b × c)) / 6: positive when the triangles face outward. */
static double volume(const marey_primitive *p)
{
    double v = 0;
    for (uint32_t t = 0; t < p->index_count; t += 3) {
        const float *a = p->positions + 3 * (size_t)p->indices[t], *b = p->positions + 3 * (size_t)p->indices[t + 1],
                    *c = p->positions + 3 * (size_t)p->indices[t + 2];
        v += (a[0] * ((double)b[1] * c[2] - (double)b[2] * c[1]) - a[1] * ((double)b[0] * c[2] - (double)b[2] * c[0]) +
              a[2] * ((double)b[0] * c[1] - (double)b[1] * c[0])) / 6;
    }
    return v;
}

static const marey_primitive *make(const marey_shape_options *o, marey_asset **a)
{
    marey_error e = {0};
    assert_int_equal(marey_shape_create(o, a, &e), MAREY_OK);
    assert_int_equal((*a)->mesh_count, 1);
    assert_int_equal((*a)->meshes[0].primitive_count, 1);
    const marey_primitive *p = &(*a)->meshes[0].primitives[0];
    for (uint32_t v = 0; v < p->vertex_count; v++) {
        const float *n = p->normals + 3 * (size_t)v;
        /* unit normals: float rounding of cos/sin products, a few ulps */
        assert_float_equal(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0f, 1e-5f);
    }
    return p;
}

static void test_cylinder(void **state)
{
    (void)state;
    marey_asset *a = NULL;
    marey_shape_options o = {0};
    o.kind = MAREY_SHAPE_CYLINDER;
    const marey_primitive *p = make(&o, &a);
    assert_int_equal(p->vertex_count, 21 * 12 + 2);
    assert_int_equal(p->index_count, 3 * (2 * 20 * 12 + 2 * 12));
    assert_true(closed(p));
    /* the prism on a regular 12-gon of radius 0.25, 2 long: (12/2) r² sin(30°) · 2 = 0.375;
     * float positions, a few 1e-7 relative */
    assert_float_equal(volume(p), 0.375, 1e-5);
    marey_asset_free(a);
    o.rings = 2, o.segments = 3, o.length = 1, o.radius = 1;
    p = make(&o, &a);
    assert_int_equal(p->vertex_count, 8);
    assert_true(closed(p));
    assert_float_equal(volume(p), 3 * sqrt(3.0) / 4, 1e-5); /* an equilateral prism */
    marey_asset_free(a);
}

static void test_bar(void **state)
{
    (void)state;
    marey_asset *a = NULL;
    marey_shape_options o = {0};
    const marey_primitive *p = make(&o, &a); /* zero: the bar */
    assert_int_equal(p->vertex_count, 4 * (2 * 2 * 32 + 2 * 4));
    assert_non_null(p->colors);
    assert_float_equal(volume(p), 0.4 * 0.4 * 2, 1e-5);
    float lo = 1e9f, hi = -1e9f;
    for (uint32_t v = 0; v < p->vertex_count; v++) {
        lo = fminf(lo, p->positions[3 * v + 1]);
        hi = fmaxf(hi, p->positions[3 * v + 1]);
    }
    assert_true(lo == 0 && hi == 2);
    marey_asset_free(a);
    o.divisions[0] = 1, o.divisions[1] = 1, o.divisions[2] = 3, o.length = 3, o.width = 1;
    p = make(&o, &a);
    assert_int_equal(p->vertex_count, 4 * (2 * 3 + 2 * 3 + 2 * 1));
    assert_float_equal(volume(p), 3, 1e-5);
    marey_asset_free(a);
}

static void test_body(void **state)
{
    (void)state;
    const char *names[MAREY_SHAPE_HUMANOID_JOINTS];
    int32_t parents[MAREY_SHAPE_HUMANOID_JOINTS];
    marey_transform rest[MAREY_SHAPE_HUMANOID_JOINTS];
    marey_shape_humanoid(0, names, parents, rest);
    marey_skeleton sk = {MAREY_SHAPE_HUMANOID_JOINTS, parents, NULL, rest, NULL};
    marey_error e = {0};
    assert_int_equal(marey_skeleton_validate(&sk, &e), MAREY_OK);
    for (uint32_t i = 0; i < MAREY_SHAPE_HUMANOID_JOINTS; i++)
        for (uint32_t j = 0; j < i; j++) assert_string_not_equal(names[i], names[j]);

    marey_asset *a = NULL;
    marey_shape_options o = {0};
    o.kind = MAREY_SHAPE_BODY;
    const marey_primitive *p = make(&o, &a);
    assert_true(closed(p)); /* each capsule closed, so the whole too */
    assert_true(volume(p) > 0);
    float top = -1e9f, bottom = 1e9f;
    for (uint32_t v = 0; v < p->vertex_count; v++) {
        top = fmaxf(top, p->positions[3 * v + 1]);
        bottom = fminf(bottom, p->positions[3 * v + 1]);
    }
    /* the head's sphere, radius 0.065 H round 0.935 H, touches H; the feet reach just
     * below 0 (shapes.h: "its feet at y ≈ 0") */
    assert_float_equal(top, 1.8f, 1e-4f);
    assert_true(bottom > -0.03f && bottom < 0.01f);
    double v18 = volume(p);
    marey_asset_free(a);
    /* a given skeleton: the figure at twice the height has 8 times the volume */
    marey_shape_humanoid(3.6f, names, parents, rest);
    o.skeleton = &sk;
    p = make(&o, &a);
    assert_float_equal(volume(p) / v18, 8.0, 1e-4);
    marey_asset_free(a);
}

static void test_refusals(void **state)
{
    (void)state;
    marey_asset *a = (marey_asset *)&a;
    marey_error e = {0};
    marey_shape_options o = {0};
    assert_int_equal(marey_shape_create(&o, NULL, &e), MAREY_ERROR_INVALID_ARGUMENT);
    o.kind = (marey_shape_kind)7;
    assert_int_equal(marey_shape_create(&o, &a, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_null(a);
    struct {
        float length, width, radius, height;
        uint32_t div, rings, segments;
        const char *says;
    } bad[] = {{-1, 0, 0, 0, 0, 0, 0, "length"},   {NAN, 0, 0, 0, 0, 0, 0, "length"},
               {0, INFINITY, 0, 0, 0, 0, 0, "width"}, {0, 0, -0.5f, 0, 0, 0, 0, "radius"},
               {0, 0, 0, -2, 0, 0, 0, "height"},   {0, 0, 0, 0, 5000, 0, 0, "divisions"},
               {0, 0, 0, 0, 0, 1, 0, "rings"},     {0, 0, 0, 0, 0, 0, 2, "segments"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        memset(&o, 0, sizeof o);
        o.length = bad[i].length, o.width = bad[i].width, o.radius = bad[i].radius, o.height = bad[i].height;
        o.divisions[1] = bad[i].div, o.rings = bad[i].rings, o.segments = bad[i].segments;
        assert_int_equal(marey_shape_create(&o, &a, &e), MAREY_ERROR_INVALID_ARGUMENT);
        assert_non_null(strstr(e.message, bad[i].says));
        assert_null(a);
    }
    /* skeletons a body cannot be made of: all joints at one point; only a zero-length bone
     * (two roots apart, one with a child on itself); a bad parent order */
    int32_t parents[3] = {-1, 0, -1};
    marey_transform rest[3] = {marey_transform_identity(), marey_transform_identity(), marey_transform_identity()};
    marey_skeleton sk = {2, parents, NULL, rest, NULL};
    memset(&o, 0, sizeof o);
    o.kind = MAREY_SHAPE_BODY;
    o.skeleton = &sk;
    assert_int_equal(marey_shape_create(&o, &a, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "one point"));
    sk.joint_count = 3;
    rest[2].translation = marey_vec3_make(1, 0, 0);
    assert_int_equal(marey_shape_create(&o, &a, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "no bone"));
    parents[1] = 1;
    assert_int_equal(marey_shape_create(&o, &a, &e), MAREY_ERROR_INVALID_DATA);
    assert_null(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cylinder),
        cmocka_unit_test(test_bar),
        cmocka_unit_test(test_body),
        cmocka_unit_test(test_refusals),
    };
    return marey_test_run(tests, NULL, NULL);
}
