/* URDF loading: the kinematics read right, and every malformed input named with its line. */
#include "test_common.h"

#include "marey/urdf.h"

#include <stdlib.h>
#include <string.h>

static const char arm[] =
    "<?xml version=\"1.0\"?>\n"
    "<robot name=\"arm\">\n"
    "  <link name=\"base\"/>\n"
    "  <link name=\"upper\"><inertial><mass value=\"1\"/></inertial></link>\n"
    "  <link name=\"lower\"/>\n"
    "  <link name=\"tool\"/>\n"
    "  <joint name=\"shoulder\" type=\"revolute\">\n"
    "    <parent link=\"base\"/><child link=\"upper\"/>\n"
    "    <origin xyz=\"0 0 0.5\" rpy=\"0 0 1.5707963267948966\"/>\n"
    "    <axis xyz=\"0 2 0\"/>\n"
    "    <limit lower=\"-1\" upper=\"1.5\" effort=\"10\" velocity=\"2\"/>\n"
    "  </joint>\n"
    "  <joint name=\"elbow\" type=\"continuous\">\n"
    "    <parent link=\"upper\"/><child link=\"lower\"/>\n"
    "    <origin xyz=\"1 0 0\"/>\n"
    "    <axis xyz=\"0 0 1\"/>\n"
    "  </joint>\n"
    "  <joint name=\"flange\" type=\"fixed\">\n"
    "    <parent link=\"lower\"/><child link=\"tool\"/>\n"
    "    <origin xyz=\"0.5 0 0\" rpy=\"1.5707963267948966 0 0\"/>\n"
    "  </joint>\n"
    "  <transmission name=\"t\"><joint name=\"shoulder\"/></transmission>\n"
    "</robot>\n";

static marey_urdf *load(const char *text, marey_error *err)
{
    marey_urdf *r = NULL;
    marey_result res = marey_urdf_load_memory(text, strlen(text), "arm.urdf", NULL, &r, err);
    if (res != MAREY_OK) return NULL;
    return r;
}

static void test_parse_arm(void **state)
{
    (void)state;
    marey_error err = {0};
    marey_urdf *r = load(arm, &err);
    assert_non_null(r);
    assert_string_equal(r->name, "arm");
    assert_int_equal(r->link_count, 4);
    assert_int_equal(r->joint_count, 3); /* the transmission's <joint> is not a joint */
    assert_int_equal(r->root_link, 0);
    const marey_urdf_joint *s = &r->joints[0];
    assert_int_equal(s->type, MAREY_URDF_JOINT_REVOLUTE);
    assert_near(s->axis[1], 1.0, 1e-15); /* normalised */
    assert_near(s->lower, -1, 0);
    assert_near(s->upper, 1.5, 0);
    assert_near(s->effort, 10, 0);
    assert_int_equal(s->line, 7);
    assert_int_equal(r->joints[1].type, MAREY_URDF_JOINT_CONTINUOUS);
    assert_int_equal(marey_urdf_find_link(r, "tool"), 3);
    assert_int_equal(marey_urdf_find_joint(r, "elbow"), 1);

    uint32_t chain[4], n = 0;
    assert_int_equal(marey_urdf_chain(r, "base", "tool", NULL, 0, &n, &err), MAREY_OK);
    assert_int_equal(n, 3);
    assert_int_equal(marey_urdf_chain(r, "base", "tool", chain, 4, &n, &err), MAREY_OK);
    assert_int_equal(chain[0], 0);
    assert_int_equal(chain[2], 2);
    assert_int_equal(marey_urdf_chain(r, "tool", "base", chain, 4, &n, &err), MAREY_ERROR_INVALID_DATA);
    assert_int_equal(marey_urdf_chain(r, "base", "nope", chain, 4, &n, &err), MAREY_ERROR_INVALID_ARGUMENT);

    /* The IK problem: two parameters, the fixed flange folded into the effector. */
    marey_ik_problem p;
    assert_int_equal(marey_urdf_ik_problem(r, "base", "tool", NULL, &p, &err), MAREY_OK);
    assert_int_equal(p.joint_count, 2);
    assert_true(p.joints[0].bounded);
    assert_false(p.joints[1].bounded);
    assert_int_equal(p.source[1], 1);
    /* At q = 0: the shoulder sits at z 0.5 turned 90° about z (x → y); the arm runs 1 + 0.5
     * along the turned x, so the tool is at (0, 1.5, 0.5). */
    double q[2] = {0, 0};
    marey_ik_frame ef;
    marey_ik_forward(&p, q, NULL, &ef);
    assert_near(ef.t[0], 0, 1e-12);
    assert_near(ef.t[1], 1.5, 1e-12);
    assert_near(ef.t[2], 0.5, 1e-12);
    /* Shoulder (axis y in its frame, which is world −x after the yaw) by +0.5. Rotating
     * about −x by 0.5 takes +y towards −z: y' = 1.5 cos 0.5, z' = 0.5 − 1.5 sin 0.5. */
    q[0] = 0.5;
    marey_ik_forward(&p, q, NULL, &ef);
    assert_near(ef.t[1], 1.5 * cos(0.5), 1e-12);
    assert_near(ef.t[2], 0.5 - 1.5 * sin(0.5), 1e-12);
    marey_ik_problem_reset(&p);

    /* As an asset: one node per link, rest = joint origins; a pose from joint values. */
    marey_asset *a = NULL;
    assert_int_equal(marey_urdf_to_asset(r, NULL, &a, &err), MAREY_OK);
    assert_int_equal(a->format, MAREY_FORMAT_URDF);
    assert_int_equal(a->skeleton.joint_count, 4);
    assert_string_equal(a->nodes[3].name, "tool");
    marey_transform pose[4];
    double values[3] = {0.5, 0.3, 0};
    marey_urdf_pose(r, a, values, pose);
    marey_transform m = marey_transform_identity();
    for (uint32_t j = 0; j < 4; j++) m = j == 0 ? pose[0] : marey_transform_mul(m, pose[j]);
    double q2[2] = {0.5, 0.3};
    marey_ik_problem p2;
    assert_int_equal(marey_urdf_ik_problem(r, "base", "tool", NULL, &p2, &err), MAREY_OK);
    marey_ik_forward(&p2, q2, NULL, &ef);
    assert_near(m.translation.x, ef.t[0], 1e-6);
    assert_near(m.translation.y, ef.t[1], 1e-6);
    assert_near(m.translation.z, ef.t[2], 1e-6);
    marey_ik_problem_reset(&p2);
    marey_asset_free(a);
    marey_urdf_free(r);
}

/* Replaces the first `from` in arm[] by `to` and expects an error with `line` and a
 * message containing `needle`. */
static void expect_error(const char *from, const char *to, marey_result result, uint32_t line,
                         const char *needle)
{
    static char buf[4096];
    const char *at = strstr(arm, from);
    assert_non_null(at);
    size_t pre = (size_t)(at - arm);
    snprintf(buf, sizeof buf, "%.*s%s%s", (int)pre, arm, to, at + strlen(from));
    marey_error err = {0};
    marey_urdf *r = NULL;
    marey_result got = marey_urdf_load_memory(buf, strlen(buf), "arm.urdf", NULL, &r, &err);
    if (got != result || err.line != line || !strstr(err.message, needle))
        fail_msg("replacing '%s': result %d line %u message '%s' (wanted %d, line %u, '%s')", from, got,
                 err.line, err.message, result, line, needle);
    assert_null(r);
    assert_string_equal(err.file, "arm.urdf");
}

static void test_errors(void **state)
{
    (void)state;
    expect_error("</joint>\n  <joint name=\"elbow\"", "</joint>\n  <joint name=\"elbow\"<", MAREY_ERROR_PARSE, 13, "malformed XML");
    expect_error("<robot name=\"arm\">", "<robt name=\"arm\">", MAREY_ERROR_INVALID_DATA, 2, "not <robot>");
    expect_error("</robot>", "</robt>", MAREY_ERROR_PARSE, 23, "malformed XML");
    expect_error(" type=\"continuous\"", "", MAREY_ERROR_INVALID_DATA, 13, "has no type");
    expect_error("type=\"continuous\"", "type=\"ball\"", MAREY_ERROR_INVALID_DATA, 13, "unknown type 'ball'");
    expect_error("<child link=\"lower\"/>", "<child link=\"lowr\"/>", MAREY_ERROR_INVALID_DATA, 13, "'lowr' does not exist");
    expect_error("<parent link=\"base\"/>", "<parent/>", MAREY_ERROR_INVALID_DATA, 8, "without a link");
    expect_error("<axis xyz=\"0 2 0\"/>", "<axis xyz=\"0 0 0\"/>", MAREY_ERROR_INVALID_DATA, 10, "zero axis");
    expect_error("<axis xyz=\"0 2 0\"/>", "<axis xyz=\"0 x 0\"/>", MAREY_ERROR_PARSE, 10, "not 3 numbers");
    expect_error("<limit lower=\"-1\" upper=\"1.5\" effort=\"10\" velocity=\"2\"/>", "", MAREY_ERROR_INVALID_DATA, 7, "no <limit>");
    expect_error(" effort=\"10\"", "", MAREY_ERROR_INVALID_DATA, 11, "no effort");
    expect_error("lower=\"-1\" upper=\"1.5\"", "lower=\"2\" upper=\"1.5\"", MAREY_ERROR_INVALID_DATA, 11, "above upper");
    /* A cycle: the base becomes the child of the tool. */
    expect_error("<transmission", "<joint name=\"back\" type=\"fixed\"><parent link=\"tool\"/><child link=\"base\"/></joint><transmission",
                 MAREY_ERROR_INVALID_DATA, 3, "cycle");
    expect_error("<link name=\"lower\"/>", "<link name=\"lower\"/><link name=\"extra\"/>", MAREY_ERROR_INVALID_DATA, 5, "root links");
    expect_error("<link name=\"lower\"/>", "<link name=\"upper\"/>", MAREY_ERROR_INVALID_DATA, 5, "defined twice");
    expect_error("<child link=\"tool\"/>", "<child link=\"upper\"/>", MAREY_ERROR_INVALID_DATA, 18, "child of two joints");
    expect_error("<link name=\"tool\"/>", "<link/>", MAREY_ERROR_INVALID_DATA, 6, "without a name");

    marey_error err = {0};
    marey_urdf *r = NULL;
    assert_int_equal(marey_urdf_load_file("/nonexistent/x.urdf", NULL, &r, &err), MAREY_ERROR_IO);
    assert_string_equal(err.file, "/nonexistent/x.urdf");
    /* Floating joints parse but cannot be IK chains. */
    static char buf[4096];
    const char *at = strstr(arm, "type=\"continuous\"");
    snprintf(buf, sizeof buf, "%.*stype=\"floating\"%s", (int)(at - arm), arm, at + strlen("type=\"continuous\""));
    assert_int_equal(marey_urdf_load_memory(buf, strlen(buf), NULL, NULL, &r, &err), MAREY_OK);
    marey_ik_problem p;
    assert_int_equal(marey_urdf_ik_problem(r, "base", "tool", NULL, &p, &err), MAREY_ERROR_UNSUPPORTED);
    assert_int_equal(marey_urdf_ik_problem(r, "upper", "upper", NULL, &p, &err), MAREY_ERROR_INVALID_DATA);
    marey_urdf_free(r);
}

/* Truncations of a valid file fail cleanly (no crash, an error, no leak). */
static void test_truncations(void **state)
{
    (void)state;
    size_t n = strlen(arm);
    for (size_t k = 0; k < n; k += 7) {
        marey_urdf *r = NULL;
        marey_error err = {0};
        marey_result res = marey_urdf_load_memory(arm, k, NULL, NULL, &r, &err);
        assert_true(res != MAREY_OK);
        assert_null(r);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse_arm),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_truncations),
    };
    return marey_test_run(tests, NULL, NULL);
}
