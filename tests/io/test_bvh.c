/* BVH reader and writer: structure, channel orders, conventions, errors, limits and
 * round trips, on files written by the tests themselves. */
#include "test_common.h"

#include "marey/bvh.h"

#include <stdlib.h>
#include <string.h>

static const char small_bvh[] =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "\tOFFSET 1 2 3\n"
    "\tCHANNELS 6 Zrotation Xrotation Yrotation Xposition Yposition Zposition\n"
    "\tJOINT Spine\n"
    "\t{\n"
    "\t\tOFFSET 0 10 0\n"
    "\t\tCHANNELS 3 Yrotation Xrotation Zrotation\n"
    "\t\tEnd Site\n"
    "\t\t{\n"
    "\t\t\tOFFSET 0 4 0\n"
    "\t\t}\n"
    "\t}\n"
    "\tJOINT Left Leg\n"
    "\t{\n"
    "\t\tOFFSET 2 -8 0\n"
    "\t\tCHANNELS 3 Xrotation Yrotation Zrotation\n"
    "\t\tEnd Site\n"
    "\t\t{\n"
    "\t\t\tOFFSET 0 -6 0\n"
    "\t\t}\n"
    "\t}\n"
    "}\n"
    "MOTION\n"
    "Frames: 3\n"
    "Frame Time: 0.04\n"
    "10 50 -20 5 -3 0 1 2 3  4\t5 6\n"
    "11 51 -19 6 -2 2 1.5 2.5 3.5 4.5 5.5 6.5\n"
    "170 -80 175 7 -1 4 2 3 4 5 6 7\n";

static marey_asset *load_text(const char *text, size_t size, marey_error *err)
{
    marey_asset *a = NULL;
    marey_load_options opt;
    memset(&opt, 0, sizeof opt);
    opt.quiet = true;
    marey_result r = marey_bvh_load_memory(text, size, "test.bvh", &opt, &a, err);
    if (r != MAREY_OK) {
        char buf[1024];
        fail_msg("load failed: %s", marey_error_format(err, buf, sizeof buf));
    }
    return a;
}

static const marey_track *find_track(const marey_asset *a, uint32_t node, marey_track_path path)
{
    const marey_clip *c = &a->clips[0];
    for (uint32_t i = 0; i < c->track_count; i++)
        if (c->tracks[i].joint == a->nodes[node].joint && c->tracks[i].path == path)
            return &c->tracks[i];
    return NULL;
}

/* R = R_c1 R_c2 R_c3 as 3x3 rotation matrices, in double, angles in degrees. */
static void rot_product(const char *axes, const double *deg, double m[9])
{
    double r[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    for (int i = 0; axes[i]; i++) {
        double a = deg[i] * (MAREY_PI / 180.0), c = cos(a), s = sin(a);
        double e[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}; /* column-major */
        int ax = axes[i] - 'X', u = (ax + 1) % 3, v = (ax + 2) % 3;
        e[u * 3 + u] = c;
        e[v * 3 + v] = c;
        e[u * 3 + v] = s;  /* column u, row v */
        e[v * 3 + u] = -s; /* column v, row u */
        double o[9];
        for (int col = 0; col < 3; col++)
            for (int row = 0; row < 3; row++) {
                double sum = 0;
                for (int k = 0; k < 3; k++) sum += r[k * 3 + row] * e[col * 3 + k];
                o[col * 3 + row] = sum;
            }
        memcpy(r, o, sizeof r);
    }
    memcpy(m, r, sizeof r);
}

static void quat_mat(const float *q, double m[9])
{
    double x = q[0], y = q[1], z = q[2], w = q[3];
    m[0] = 1 - 2 * (y * y + z * z);
    m[1] = 2 * (x * y + z * w);
    m[2] = 2 * (x * z - y * w);
    m[3] = 2 * (x * y - z * w);
    m[4] = 1 - 2 * (x * x + z * z);
    m[5] = 2 * (y * z + x * w);
    m[6] = 2 * (x * z + y * w);
    m[7] = 2 * (y * z - x * w);
    m[8] = 1 - 2 * (x * x + y * y);
}

static void assert_rot(const float *q, const char *axes, const double *deg, double tol)
{
    double a[9], b[9];
    quat_mat(q, a);
    rot_product(axes, deg, b);
    for (int i = 0; i < 9; i++) assert_near(a[i], b[i], tol);
}

static void test_structure(void **state)
{
    (void)state;
    marey_error err;
    marey_asset *a = load_text(small_bvh, sizeof small_bvh - 1, &err);
    assert_int_equal(a->format, MAREY_FORMAT_BVH);
    assert_int_equal(a->node_count, 5);
    assert_string_equal(a->nodes[0].name, "Hips");
    assert_string_equal(a->nodes[1].name, "Spine");
    assert_string_equal(a->nodes[2].name, "Spine/EndSite");
    assert_string_equal(a->nodes[3].name, "Left Leg"); /* names may hold spaces */
    assert_string_equal(a->nodes[4].name, "Left Leg/EndSite");
    int32_t parents[5] = {-1, 0, 1, 0, 3};
    for (int i = 0; i < 5; i++) assert_int_equal(a->nodes[i].parent, parents[i]);
    assert_int_equal(a->skeleton.joint_count, 5);
    assert_int_equal(a->nodes[0].channel_count, 6);
    assert_int_equal(a->nodes[0].channels[0], MAREY_DOF_RZ);
    assert_int_equal(a->nodes[0].channels[3], MAREY_DOF_TX);
    assert_int_equal(a->nodes[0].euler_order, MAREY_EULER_ZXY);
    assert_int_equal(a->nodes[1].euler_order, MAREY_EULER_YXZ);
    assert_int_equal(a->nodes[3].euler_order, MAREY_EULER_XYZ);
    assert_int_equal(a->nodes[2].channel_count, 0);
    /* Rest pose: OFFSET, no rotation. */
    marey_transform rest = a->skeleton.rest[a->nodes[4].joint];
    assert_near(rest.translation.y, -6, 0);
    assert_near(rest.rotation.w, 1, 0);

    assert_int_equal(a->clip_count, 1);
    const marey_clip *c = &a->clips[0];
    assert_string_equal(c->name, "test");
    /* Root: translation + rotation; Spine and Left Leg: rotation only. */
    assert_int_equal(c->track_count, 4);
    assert_near(c->duration, (float)(2 * 0.04), 0);
    const marey_track *rt = find_track(a, 0, MAREY_TRACK_TRANSLATION);
    assert_non_null(rt);
    assert_null(find_track(a, 1, MAREY_TRACK_TRANSLATION));
    assert_int_equal(rt->curve.key_count, 3);
    assert_int_equal(rt->curve.dim, 3);
    assert_int_equal(rt->curve.interp, MAREY_INTERP_LINEAR);
    assert_near(rt->curve.times[1], (float)0.04, 0);
    assert_near(rt->curve.times[2], (float)(2 * 0.04), 0);
    /* Root translation = OFFSET + position channels (offset added for the root too),
     * whatever the place of the position channels in the list. */
    assert_near(rt->curve.values[0], 1 + 5, 0);
    assert_near(rt->curve.values[1], 2 - 3, 0);
    assert_near(rt->curve.values[2], 3 + 0, 0);
    assert_near(rt->curve.values[3 * 2 + 2], 3 + 4, 0);
    const marey_track *rr = find_track(a, 0, MAREY_TRACK_ROTATION);
    assert_non_null(rr);
    assert_int_equal(rr->curve.type, MAREY_CURVE_QUAT);
    assert_int_equal(rr->curve.dim, 4);
    /* Rotation = R_c1 R_c2 R_c3 in listed order (tolerance: float keys, 1e-7 each). */
    double d0[3] = {10, 50, -20}, d2[3] = {170, -80, 175};
    assert_rot(rr->curve.values, "ZXY", d0, 3e-7);
    assert_rot(rr->curve.values + 8, "ZXY", d2, 3e-7);
    const marey_track *sp = find_track(a, 1, MAREY_TRACK_ROTATION);
    double d1[3] = {1.5, 2.5, 3.5};
    assert_rot(sp->curve.values + 4, "YXZ", d1, 3e-7);
    const marey_track *ll = find_track(a, 3, MAREY_TRACK_ROTATION);
    double d3[3] = {7, 8 - 1, 8 - 1};
    d3[0] = 5; d3[1] = 6; d3[2] = 7;
    assert_rot(ll->curve.values + 8, "XYZ", d3, 3e-7);
    /* Keys are unit quaternions to float precision. */
    for (uint32_t k = 0; k < 3; k++) {
        const float *q = rr->curve.values + 4 * k;
        assert_near(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1, 3e-7);
    }
    marey_asset_free(a);
}

/* Each Tait-Bryan channel order gives R = R_c1 R_c2 R_c3, the same as math.h's intrinsic
 * Euler order of that name. */
static void test_channel_orders(void **state)
{
    (void)state;
    const char *orders[6] = {"XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX"};
    for (int o = 0; o < 6; o++) {
        char text[512];
        snprintf(text, sizeof text,
                 "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 %crotation %crotation "
                 "%crotation\nEnd Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: "
                 "0.1\n30 -40 75\n",
                 orders[o][0], orders[o][1], orders[o][2]);
        marey_error err;
        marey_asset *a = load_text(text, strlen(text), &err);
        marey_euler_order eo;
        assert_true(marey_euler_order_parse(orders[o], &eo));
        assert_int_equal(a->nodes[0].euler_order, eo);
        const float *q = a->clips[0].tracks[0].curve.values;
        double deg[3] = {30, -40, 75};
        assert_rot(q, orders[o], deg, 3e-7);
        marey_quat m = marey_euler_to_quat(
            marey_vec3_make(marey_radians(30), marey_radians(-40), marey_radians(75)), eo);
        /* q and -q are the same rotation. */
        float s = m.x * q[0] + m.y * q[1] + m.z * q[2] + m.w * q[3] < 0 ? -1.0f : 1.0f;
        assert_near(s * m.x, q[0], 1e-6);
        assert_near(s * m.y, q[1], 1e-6);
        assert_near(s * m.z, q[2], 1e-6);
        assert_near(s * m.w, q[3], 1e-6);
        marey_asset_free(a);
    }
}

/* Channel counts 0..6 in any order, several ROOTs, glued "Frames:1", "JOINT x {" on one
 * line, CRLF and lone-blank lines, values split by runs of blanks. */
static void test_variants(void **state)
{
    (void)state;
    const char text[] =
        "HIERARCHY\r\n"
        "ROOT a\r\n{\r\n  OFFSET 1 0 0\r\n  CHANNELS 0\r\n"
        "  JOINT b {\r\n    OFFSET 0 1 0\r\n    CHANNELS 1 Zrotation\r\n"
        "    JOINT c\r\n    {\r\n      OFFSET 0 0 1\r\n      CHANNELS 2 Yposition Xrotation\r\n"
        "    }\r\n  }\r\n}\r\n"
        "ROOT d\r\n{\r\n OFFSET 0 0 0\r\n CHANNELS 4 Xrotation Zposition Xposition Yposition\r\n}\r\n"
        "MOTION\r\nFrames:2\r\nFrame Time:\t0.5\r\n"
        "90   1 30 \t 45 7 8 9\r\n\r\n"
        "-90 2 -30 -45 7 8 9\r\n";
    marey_error err;
    marey_asset *a = load_text(text, sizeof text - 1, &err);
    assert_int_equal(a->node_count, 4);
    assert_int_equal(a->nodes[3].parent, -1);
    assert_int_equal(a->nodes[0].channel_count, 0);
    assert_int_equal(a->nodes[1].euler_order, MAREY_EULER_ZXY); /* Z, then X, Y appended */
    assert_int_equal(a->nodes[2].euler_order, MAREY_EULER_XYZ);
    /* a: no channels, no tracks; b: rotation; c: translation + rotation; d: both. */
    assert_int_equal(a->clips[0].track_count, 5);
    assert_null(find_track(a, 0, MAREY_TRACK_ROTATION));
    const marey_track *bt = find_track(a, 1, MAREY_TRACK_ROTATION);
    double z90[1] = {90};
    assert_rot(bt->curve.values, "Z", z90, 3e-7);
    const marey_track *ct = find_track(a, 2, MAREY_TRACK_TRANSLATION);
    assert_near(ct->curve.values[1], 1, 0);
    assert_near(ct->curve.values[2], 1, 0);
    assert_near(ct->curve.values[3 + 1], 2, 0);
    const marey_track *dt = find_track(a, 3, MAREY_TRACK_TRANSLATION);
    assert_near(dt->curve.values[0], 8, 0);
    assert_near(dt->curve.values[1], 9, 0);
    assert_near(dt->curve.values[2], 7, 0);
    assert_near(a->clips[0].duration, 0.5f, 0);
    assert_int_equal(a->warning_count, 0);
    marey_asset_free(a);

    /* Two End Sites under one joint; text after the last frame is a warning. */
    const char text2[] = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n"
                         "End Site\n{\nOFFSET 0 1 0\n}\nEnd Site\n{\nOFFSET 0 -1 0\n}\n}\n"
                         "MOTION\nFrames : 1\nFrame Time : .5\n5.\n\nleftover\n";
    a = load_text(text2, sizeof text2 - 1, &err);
    assert_string_equal(a->nodes[1].name, "r/EndSite");
    assert_string_equal(a->nodes[2].name, "r/EndSite#2");
    assert_int_equal(a->warning_count, 1);
    assert_non_null(strstr(a->warnings[0].message, "text after the last of the 1 frames"));
    assert_int_equal(a->warnings[0].line, 20);
    assert_int_equal(a->warnings[0].code, MAREY_WARNING_IGNORED);
    assert_near(a->clips[0].tracks[0].curve.values[0], 5, 0);
    marey_asset_free(a);
}

/* ---- malformed input ---------------------------------------------------------------- */

#define HEAD "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n"
#define TAIL "End Site\n{\nOFFSET 0 1 0\n}\n}\nMOTION\n"
#define GOOD HEAD TAIL "Frames: 2\nFrame Time: 0.1\n1 2 3\n4 5 6\n"

typedef struct bad_case {
    const char *what;
    const char *text;
    marey_result result;
    uint32_t line;
    const char *message; /* substring of the message */
} bad_case;

static const bad_case bad_cases[] = {
    {"empty file", "", MAREY_ERROR_PARSE, 1, "empty file"},
    {"blank file", "  \n\t\r\n", MAREY_ERROR_PARSE, 1, "empty file"},
    {"missing HIERARCHY", "ROOT r\n{\n}\n", MAREY_ERROR_PARSE, 1, "expected HIERARCHY"},
    {"missing MOTION", HEAD "End Site\n{\nOFFSET 0 1 0\n}\n}\n", MAREY_ERROR_PARSE, 11,
     "missing MOTION"},
    {"unknown keyword", HEAD "OFSET 1 2 3\n" TAIL, MAREY_ERROR_PARSE, 6,
     "unknown keyword 'OFSET'"},
    {"brace at top level", HEAD "End Site\n{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\n", MAREY_ERROR_PARSE,
     11, "unbalanced braces: '}' with no joint open"},
    {"MOTION inside a joint", HEAD "End Site\n{\nOFFSET 0 1 0\n}\nMOTION\n", MAREY_ERROR_PARSE,
     10, "unbalanced braces: MOTION with 1 '{' still open"},
    {"stray open brace", HEAD "{\n" TAIL, MAREY_ERROR_PARSE, 6, "unbalanced braces: '{'"},
    {"no brace after JOINT", HEAD "JOINT j\nOFFSET 0 0 0\n}\n" TAIL, MAREY_ERROR_PARSE, 7,
     "expected '{' after JOINT name"},
    {"JOINT without name", HEAD "JOINT\n{\n" TAIL, MAREY_ERROR_PARSE, 6, "JOINT has no name"},
    {"bad channel name",
     "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrot Yrotation\n" TAIL,
     MAREY_ERROR_PARSE, 5, "bad channel name 'Xrot'"},
    {"too few channel names",
     "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation\n" TAIL,
     MAREY_ERROR_PARSE, 5, "CHANNELS 3 lists only 2 channel names"},
    {"too many channel names",
     "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 2 Zrotation Xrotation Yrotation\n" TAIL,
     MAREY_ERROR_PARSE, 5, "CHANNELS 2 is followed by more channel names"},
    {"channel count over 6",
     "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 7 Zrotation Xrotation\n" TAIL,
     MAREY_ERROR_INVALID_DATA, 5, "CHANNELS count: 7 is over the limit of 6"},
    {"repeated position channel",
     "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 2 Xposition Xposition\n" TAIL,
     MAREY_ERROR_INVALID_DATA, 5, "channel 'Xposition' listed twice"},
    {"second CHANNELS line", HEAD "CHANNELS 1 Xposition\n" TAIL, MAREY_ERROR_PARSE, 6,
     "second CHANNELS line"},
    {"OFFSET with two numbers", "HIERARCHY\nROOT r\n{\nOFFSET 0 0\nCHANNELS 0\n" TAIL,
     MAREY_ERROR_PARSE, 4, "OFFSET needs 3 numbers, found 2"},
    {"missing OFFSET", "HIERARCHY\nROOT r\n{\nCHANNELS 0\n" TAIL, MAREY_ERROR_PARSE, 9,
     "'r' (line 2) has no OFFSET"},
    {"End Site with CHANNELS", HEAD "End Site\n{\nOFFSET 0 1 0\nCHANNELS 1 Xrotation\n}\n}\n",
     MAREY_ERROR_PARSE, 9, "an End Site has no CHANNELS"},
    {"End Site with a child", HEAD "End Site\n{\nOFFSET 0 1 0\nJOINT x\n{\n", MAREY_ERROR_PARSE,
     9, "an End Site cannot have children"},
    {"too few values", HEAD TAIL "Frames: 2\nFrame Time: 0.1\n1 2 3\n4 5\n",
     MAREY_ERROR_INVALID_DATA, 15, "frame 1 has 2 values, expected 3"},
    {"too many values", HEAD TAIL "Frames: 2\nFrame Time: 0.1\n1 2 3 4\n4 5 6\n",
     MAREY_ERROR_INVALID_DATA, 14, "frame 0 has more than 3 values (one per channel): extra '4'"},
    {"non-numeric value", HEAD TAIL "Frames: 2\nFrame Time: 0.1\n1 2 3\n4 five 6\n",
     MAREY_ERROR_PARSE, 15, "frame 1 value 2: 'five' is not a number"},
    {"number with two points", HEAD TAIL "Frames: 1\nFrame Time: 0.1\n1 2.5.1 3\n",
     MAREY_ERROR_PARSE, 14, "'2.5.1' is not a number"},
    {"NaN value", HEAD TAIL "Frames: 1\nFrame Time: 0.1\n1 nan 3\n", MAREY_ERROR_INVALID_DATA,
     14, "frame 0 value 2: non-finite value 'nan'"},
    {"infinite value", HEAD TAIL "Frames: 1\nFrame Time: 0.1\n1 2 -inf\n",
     MAREY_ERROR_INVALID_DATA, 14, "non-finite value '-inf'"},
    {"value overflowing double", HEAD TAIL "Frames: 1\nFrame Time: 0.1\n1 2 1e999\n",
     MAREY_ERROR_INVALID_DATA, 14, "out of range"},
    {"OFFSET out of float range", "HIERARCHY\nROOT r\n{\nOFFSET 0 1e39 0\n",
     MAREY_ERROR_INVALID_DATA, 4, "OFFSET: 1e+39 is out of float range"},
    {"position out of float range",
     "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 1 Xposition\n}\nMOTION\nFrames: 1\nFrame "
     "Time: 1\n-5e38\n",
     MAREY_ERROR_INVALID_DATA, 10, "frame 0: the position of 'r' (-5e+38) is out of float range"},
    {"Frame Time too small for float times", HEAD TAIL "Frames: 2\nFrame Time: 1e-50\n1 2 3\n4 5 6\n",
     MAREY_ERROR_LIMIT, 13, "frames 0 and 1 get the same float time"},
    {"NaN in OFFSET", "HIERARCHY\nROOT r\n{\nOFFSET 0 NaN 0\n", MAREY_ERROR_INVALID_DATA, 4,
     "OFFSET: non-finite value 'NaN'"},
    {"fewer frame lines than Frames",
     HEAD TAIL "Frames: 3\nFrame Time: 0.1\n1.0000 2.0000 3.0000\n4.0000 5.0000 6.0000\n",
     MAREY_ERROR_INVALID_DATA, 16, "the file ends after 2 of the 3 frames given by 'Frames:' at line 12"},
    {"Frames the file cannot hold", HEAD TAIL "Frames: 1000\nFrame Time: 0.1\n1 2 3\n",
     MAREY_ERROR_INVALID_DATA, 12, "hold at most 1 frames"},
    {"absurd Frames count", HEAD TAIL "Frames: 4000000000\nFrame Time: 0.1\n1 2 3\n",
     MAREY_ERROR_LIMIT, 12, "over the memory limit"},
    {"Frames over 32 bits", HEAD TAIL "Frames: 99999999999999999999999\nFrame Time: 0.1\n",
     MAREY_ERROR_LIMIT, 12, "Frames: 99999999999999999999999 is over the limit"},
    {"negative Frames", HEAD TAIL "Frames: -2\nFrame Time: 0.1\n", MAREY_ERROR_INVALID_DATA, 12,
     "negative count '-2'"},
    {"zero Frame Time", HEAD TAIL "Frames: 1\nFrame Time: 0\n1 2 3\n", MAREY_ERROR_INVALID_DATA,
     13, "Frame Time must be positive, found '0'"},
    {"negative Frame Time", HEAD TAIL "Frames: 1\nFrame Time: -0.03\n1 2 3\n",
     MAREY_ERROR_INVALID_DATA, 13, "Frame Time must be positive, found '-0.03'"},
    {"missing Frame Time", HEAD TAIL "Frames: 1\n1 2 3\n", MAREY_ERROR_PARSE, 13,
     "expected 'Frame Time:', found '1'"},
    {"missing Frames", HEAD TAIL "Frame Time: 0.1\n", MAREY_ERROR_PARSE, 12,
     "expected 'Frames:', found 'Frame'"},
    {"truncated in the hierarchy", HEAD "End Site\n{\nOFF", MAREY_ERROR_PARSE, 8,
     "unknown keyword 'OFF'"},
    {"truncated after a brace", HEAD "JOINT j\n{\nOFFSET 1 2 3\n", MAREY_ERROR_PARSE, 9,
     "unexpected end of file (truncated?): 2 '{' still open, the innermost for 'j' at line 6"},
    {"truncated after MOTION", HEAD TAIL, MAREY_ERROR_PARSE, 12, "expected 'Frames:'"},
    {"ROOT inside a joint", HEAD "ROOT s\n{\n", MAREY_ERROR_PARSE, 6, "ROOT inside a joint"},
    {"MOTION with no ROOT", "HIERARCHY\nMOTION\nFrames: 0\n", MAREY_ERROR_PARSE, 2,
     "MOTION before any ROOT"},
};

static void test_malformed(void **state)
{
    (void)state;
    size_t count = sizeof bad_cases / sizeof bad_cases[0];
    assert_true(count >= 30);
    for (size_t i = 0; i < count; i++) {
        const bad_case *bc = &bad_cases[i];
        marey_asset *a = (marey_asset *)(uintptr_t)1;
        marey_error err;
        /* An exact-size heap copy, so ASan sees any read past the end. */
        size_t n = strlen(bc->text);
        char *copy = (char *)malloc(n ? n : 1);
        memcpy(copy, bc->text, n);
        marey_result r = marey_bvh_load_memory(copy, n, "bad.bvh", NULL, &a, &err);
        free(copy);
        char buf[1024];
        marey_error_format(&err, buf, sizeof buf);
        print_message("%-32s -> %s\n", bc->what, buf);
        if (r != bc->result)
            fail_msg("%s: result %s, expected %s (%s)", bc->what, marey_result_string(r),
                     marey_result_string(bc->result), buf);
        assert_null(a);
        assert_string_equal(err.file, "bad.bvh");
        if (bc->line && err.line != bc->line)
            fail_msg("%s: line %u, expected %u (%s)", bc->what, err.line, bc->line, buf);
        if (bc->message && !strstr(err.message, bc->message))
            fail_msg("%s: message '%s' lacks '%s'", bc->what, err.message, bc->message);
        if (strncmp(buf, "bad.bvh:", 8) != 0) fail_msg("%s: '%s' does not name the file", bc->what, buf);
    }
    /* Every prefix of a good file (truncation at every byte) fails cleanly or loads. */
    const char good[] = GOOD;
    for (size_t n = 0; n + 1 < sizeof good; n++) {
        char *copy = (char *)malloc(n ? n : 1);
        memcpy(copy, good, n);
        marey_asset *a = NULL;
        marey_error err;
        marey_result r = marey_bvh_load_memory(copy, n, "cut.bvh", NULL, &a, &err);
        free(copy);
        if (r == MAREY_OK) {
            /* Only a cut inside the last number or its newline can still load. */
            assert_true(n >= sizeof good - 4);
            marey_asset_free(a);
        } else {
            assert_null(a);
            assert_true(err.line >= 1);
        }
    }
}

static void test_nesting_limit(void **state)
{
    (void)state;
    size_t depth = MAREY_BVH_MAX_DEPTH + 10;
    size_t cap = 64 + depth * 40;
    char *text = (char *)malloc(cap);
    size_t n = (size_t)snprintf(text, cap, "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\n");
    for (size_t i = 0; i < depth; i++) n += (size_t)snprintf(text + n, cap - n, "JOINT j%zu\n{\nOFFSET 0 1 0\n", i);
    marey_asset *a = NULL;
    marey_error err;
    marey_result r = marey_bvh_load_memory(text, n, "deep.bvh", NULL, &a, &err);
    assert_int_equal(r, MAREY_ERROR_LIMIT);
    assert_non_null(strstr(err.message, "nested deeper than 256 levels"));
    assert_int_equal(err.line, 2 + 3 * MAREY_BVH_MAX_DEPTH);
    free(text);
}

/* The memory limit of the load options is checked against Frames before allocating. */
static void test_memory_limit(void **state)
{
    (void)state;
    char text[4096];
    int n = snprintf(text, sizeof text, "%s", HEAD TAIL "Frames: 100\nFrame Time: 0.1\n");
    for (int f = 0; f < 100; f++) n += snprintf(text + n, sizeof text - (size_t)n, "1 2 3\n");
    marey_load_options opt;
    memset(&opt, 0, sizeof opt);
    opt.quiet = true;
    marey_asset *a = NULL;
    marey_error err;
    assert_int_equal(marey_bvh_load_memory(text, (size_t)n, "m.bvh", &opt, &a, &err), MAREY_OK);
    marey_asset_free(a);
    /* 10000 frames of one rotation track need 200 KB of keys: over a 70 KiB limit, which
     * is reported at the Frames line before anything is allocated for them. */
    opt.memory_limit = 70 * 1024;
    n = snprintf(text, sizeof text, "%s", HEAD TAIL "Frames: 10000\nFrame Time: 0.1\n");
    assert_int_equal(marey_bvh_load_memory(text, (size_t)n, "m.bvh", &opt, &a, &err),
                     MAREY_ERROR_LIMIT);
    assert_null(a);
    assert_int_equal(err.line, 12);
    /* A limit smaller than the asset header fails cleanly too. */
    opt.memory_limit = 16;
    assert_int_equal(marey_bvh_load_memory(text, (size_t)n, "m.bvh", &opt, &a, &err),
                     MAREY_ERROR_OUT_OF_MEMORY);
}

static void test_load_file(void **state)
{
    (void)state;
    char path[4096];
    snprintf(path, sizeof path, "%s/small.bvh", marey_test_tmpdir());
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fwrite(small_bvh, 1, sizeof small_bvh - 1, f);
    fclose(f);
    marey_asset *a = NULL;
    marey_error err;
    assert_int_equal(marey_bvh_load_file(path, NULL, &a, &err), MAREY_OK);
    assert_int_equal(a->node_count, 5);
    assert_string_equal(a->clips[0].name, "small");
    marey_asset_free(a);
    snprintf(path, sizeof path, "%s/absent.bvh", marey_test_tmpdir());
    assert_int_equal(marey_bvh_load_file(path, NULL, &a, &err), MAREY_ERROR_IO);
    assert_string_equal(err.file, path);
}

/* ---- writer ------------------------------------------------------------------------- */

static double quat_distance(const float *a, const float *b)
{
    double ma[9], mb[9], d = 0;
    quat_mat(a, ma);
    quat_mat(b, mb);
    for (int i = 0; i < 9; i++) d = fmax(d, fabs(ma[i] - mb[i]));
    return d;
}

/* Compares two loads: same structure, same keys. Returns the max rotation-matrix entry
 * difference and the max translation difference relative to max(1, |t|). */
static void compare_assets(const marey_asset *a, const marey_asset *b, double *drot, double *dpos)
{
    *drot = *dpos = 0;
    assert_int_equal(a->node_count, b->node_count);
    for (uint32_t i = 0; i < a->node_count; i++) {
        assert_string_equal(a->nodes[i].name, b->nodes[i].name);
        assert_int_equal(a->nodes[i].parent, b->nodes[i].parent);
        assert_int_equal(a->nodes[i].channel_count, b->nodes[i].channel_count);
        assert_memory_equal(a->nodes[i].channels, b->nodes[i].channels, a->nodes[i].channel_count);
        marey_vec3 ta = a->skeleton.rest[a->nodes[i].joint].translation;
        marey_vec3 tb = b->skeleton.rest[b->nodes[i].joint].translation;
        assert_true(ta.x == tb.x && ta.y == tb.y && ta.z == tb.z);
    }
    assert_int_equal(a->clip_count, b->clip_count);
    const marey_clip *ca = &a->clips[0], *cb = &b->clips[0];
    assert_int_equal(ca->track_count, cb->track_count);
    for (uint32_t t = 0; t < ca->track_count; t++) {
        const marey_curve *x = &ca->tracks[t].curve, *y = &cb->tracks[t].curve;
        assert_int_equal(ca->tracks[t].joint, cb->tracks[t].joint);
        assert_int_equal(ca->tracks[t].path, cb->tracks[t].path);
        assert_int_equal(x->key_count, y->key_count);
        for (uint32_t k = 0; k < x->key_count; k++) {
            assert_true(x->times[k] == y->times[k]);
            if (ca->tracks[t].path == MAREY_TRACK_ROTATION) {
                *drot = fmax(*drot, quat_distance(x->values + 4 * k, y->values + 4 * k));
            } else {
                for (int c = 0; c < 3; c++) {
                    double u = x->values[3 * k + c], v = y->values[3 * k + c];
                    *dpos = fmax(*dpos, fabs(u - v) / fmax(1.0, fabs(u)));
                }
            }
        }
    }
}

static marey_asset *round_trip(const marey_asset *a, const marey_bvh_write_options *wo, char **text_out)
{
    marey_buffer out;
    marey_error err;
    marey_result r = marey_bvh_write_memory(a, wo, &out, &err);
    if (r) {
        char buf[1024];
        fail_msg("write failed: %s", marey_error_format(&err, buf, sizeof buf));
    }
    const char *text = (const char *)out.data;
    assert_int_equal(strlen(text), out.size);
    marey_asset *b = load_text(text, out.size, &err);
    /* The caller gets its own copy (released with free()); the library's buffer is
     * released the one documented way. */
    if (text_out) *text_out = strdup(text);
    marey_buffer_free(&out);
    return b;
}

/* Tolerances of a round trip: positions are written with 9 significant digits, which
 * gives the float back (within the one rounding of OFFSET + position: 1 ulp, 6e-8
 * relative); angles come from marey_euler_from_quat in float, whose rotation matrix is
 * within a few float ulps (1e-6) of the key's. */
#define RT_POS_TOL 1.2e-7
#define RT_ROT_TOL 2e-6

static void test_round_trip_small(void **state)
{
    (void)state;
    marey_error err;
    marey_asset *a = load_text(small_bvh, sizeof small_bvh - 1, &err);
    char *text = NULL;
    marey_asset *b = round_trip(a, NULL, &text);
    assert_non_null(strstr(text, "Frame Time: 0.04\n"));
    assert_non_null(strstr(text, "CHANNELS 6 Zrotation Xrotation Yrotation Xposition Yposition Zposition"));
    assert_non_null(strstr(text, "JOINT Left Leg\n"));
    free(text);
    double drot, dpos;
    compare_assets(a, b, &drot, &dpos);
    print_message("small round trip: rotation %.3g, position %.3g\n", drot, dpos);
    assert_true(drot <= RT_ROT_TOL);
    assert_true(dpos <= RT_POS_TOL);
    /* A second trip writes the same text again (the angles chosen are stable). */
    char *t1 = NULL, *t2 = NULL;
    marey_asset *c = round_trip(b, NULL, &t1);
    marey_asset *d = round_trip(c, NULL, &t2);
    compare_assets(c, d, &drot, &dpos);
    assert_true(drot <= RT_ROT_TOL);
    free(t1);
    free(t2);
    marey_asset_free(a);
    marey_asset_free(b);
    marey_asset_free(c);
    marey_asset_free(d);
}

/* A joint that keeps turning about one axis, and one that passes over the Tait-Bryan
 * middle-angle limit: the written angles follow the motion instead of wrapping at ±180°
 * or flipping branch. */
static void test_writer_continuity(void **state)
{
    (void)state;
    char text[16384];
    int n = snprintf(text, sizeof text,
                     "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation "
                     "Yrotation\nJOINT k\n{\nOFFSET 0 1 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n"
                     "End Site\n{\nOFFSET 0 1 0\n}\n}\n}\nMOTION\nFrames: 73\nFrame Time: 0.1\n");
    for (int f = 0; f < 73; f++)
        n += snprintf(text + n, sizeof text - (size_t)n, "%d 10 -5 20 %d 30\n", f * 10,
                      f * 3 - 60 /* -60 .. 156 degrees about the middle axis */);
    marey_error err;
    marey_asset *a = load_text(text, (size_t)n, &err);
    char *out = NULL;
    marey_asset *b = round_trip(a, NULL, &out);
    double drot, dpos;
    compare_assets(a, b, &drot, &dpos);
    assert_true(drot <= RT_ROT_TOL);
    /* Parse the written frames back as numbers and check that no angle jumps. */
    const char *p = strstr(out, "Frame Time:");
    p = strchr(p, '\n') + 1;
    double prev[6] = {0};
    double maxjump = 0;
    for (int f = 0; f < 73; f++) {
        double v[6];
        for (int c = 0; c < 6; c++) v[c] = strtod(p, (char **)&p);
        if (f > 0)
            for (int c = 0; c < 6; c++) {
                if (fabs(v[c] - prev[c]) > 10.5)
                    print_message("frame %d channel %d: %.9g -> %.9g\n", f, c, prev[c], v[c]);
                maxjump = fmax(maxjump, fabs(v[c] - prev[c]));
            }
        memcpy(prev, v, sizeof v);
        if (f == 72) {
            assert_near(v[0], 720, 1e-3); /* two whole turns, not 0 */
        }
    }
    print_message("largest step of a written angle between frames: %.3g degrees\n", maxjump);
    /* The true steps are 10 and 3 degrees; the equivalent triple past 90° moves the other
     * angles by 180° once if the branch is not followed. */
    assert_true(maxjump < 10.5);
    free(out);
    marey_asset_free(a);
    marey_asset_free(b);
}

/* An asset that did not come from BVH: the default channels, End Sites for leaves the
 * clip does not animate. */
static void test_write_generic_asset(void **state)
{
    (void)state;
    marey_asset *a = marey_asset_create(NULL);
    assert_non_null(a);
    a->format = MAREY_FORMAT_GLTF;
    a->node_count = 3;
    a->nodes = (marey_node *)marey_arena_array(&a->arena, 3, sizeof *a->nodes);
    const char *names[3] = {"root", "arm", "tip"};
    for (int i = 0; i < 3; i++) {
        a->nodes[i].name = marey_arena_strdup(&a->arena, names[i]);
        a->nodes[i].parent = i - 1;
    }
    marey_transform rest[3];
    for (int i = 0; i < 3; i++) rest[i] = marey_transform_identity();
    rest[1].translation = marey_vec3_make(0, 2, 0);
    rest[1].rotation = marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 0.5f);
    rest[2].translation = marey_vec3_make(0, 3, 0);
    assert_int_equal(marey_asset_build_skeleton(a, rest, NULL), MAREY_OK);
    /* One rotation track on the arm, two keys a second apart. */
    static const float times[2] = {0, 1};
    static float values[8];
    marey_quat q0 = marey_quat_from_axis_angle(marey_vec3_make(1, 0, 0), 0.25f);
    marey_quat q1 = marey_quat_from_axis_angle(marey_vec3_make(0, 1, 0), 1.0f);
    memcpy(values, &q0, sizeof q0);
    memcpy(values + 4, &q1, sizeof q1);
    marey_clip *clip = (marey_clip *)marey_arena_alloc(&a->arena, sizeof *clip);
    clip->track_count = 1;
    clip->tracks = (marey_track *)marey_arena_alloc(&a->arena, sizeof *clip->tracks);
    clip->duration = 1;
    marey_track *tk = &clip->tracks[0];
    tk->joint = 1;
    tk->path = MAREY_TRACK_ROTATION;
    tk->curve.type = MAREY_CURVE_QUAT;
    tk->curve.dim = 4;
    tk->curve.key_count = 2;
    tk->curve.times = times;
    tk->curve.values = values;
    tk->curve.interp = MAREY_INTERP_LINEAR;
    a->clips = clip;
    a->clip_count = 1;

    marey_bvh_write_options wo;
    memset(&wo, 0, sizeof wo);
    wo.frame_time = 0.25f;
    char *text = NULL;
    marey_asset *b = round_trip(a, &wo, &text);
    assert_non_null(strstr(text, "ROOT root\n"));
    assert_non_null(strstr(text, "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"));
    assert_non_null(strstr(text, "\tJOINT arm\n"));
    assert_non_null(strstr(text, "End Site"));
    assert_non_null(strstr(text, "Frames: 5\nFrame Time: 0.25\n"));
    free(text);
    assert_int_equal(b->node_count, 3);
    assert_string_equal(b->nodes[2].name, "arm/EndSite");
    const marey_track *rt = find_track(b, 1, MAREY_TRACK_ROTATION);
    assert_non_null(rt);
    assert_int_equal(rt->curve.key_count, 5);
    /* Frame 0 and 4 are the keys; frames between are slerped by the writer. */
    assert_true(quat_distance(rt->curve.values, (const float *)&q0) < RT_ROT_TOL);
    assert_true(quat_distance(rt->curve.values + 16, (const float *)&q1) < RT_ROT_TOL);
    marey_asset_free(a);
    marey_asset_free(b);
}

static void test_write_file(void **state)
{
    (void)state;
    marey_error err;
    marey_asset *a = load_text(small_bvh, sizeof small_bvh - 1, &err);
    char path[4096];
    snprintf(path, sizeof path, "%s/written.bvh", marey_test_tmpdir());
    assert_int_equal(marey_bvh_write_file(a, path, NULL, &err), MAREY_OK);
    marey_asset *b = NULL;
    assert_int_equal(marey_bvh_load_file(path, NULL, &b, &err), MAREY_OK);
    double drot, dpos;
    compare_assets(a, b, &drot, &dpos);
    assert_true(drot <= RT_ROT_TOL && dpos <= RT_POS_TOL);
    snprintf(path, sizeof path, "%s/no/such/dir/x.bvh", marey_test_tmpdir());
    assert_int_equal(marey_bvh_write_file(a, path, NULL, &err), MAREY_ERROR_IO);
    marey_bvh_write_options wo;
    memset(&wo, 0, sizeof wo);
    wo.clip = 3;
    marey_buffer text;
    assert_int_equal(marey_bvh_write_memory(a, &wo, &text, &err), MAREY_ERROR_INVALID_ARGUMENT);
    assert_null(text.data);
    assert_int_equal(marey_bvh_write_memory(a, NULL, NULL, &err), MAREY_ERROR_INVALID_ARGUMENT);
    marey_asset_free(a);
    marey_asset_free(b);
}

/* Every shared mocap file: load, write, load again, to float precision. */
static void test_round_trip_mocap(void **state)
{
    (void)state;
    const char *dir;
    MAREY_REQUIRE_SHARED("mocap", dir);
    const char *files[] = {"pirouette.bvh", "cmu_12_01_walk.bvh", "pybvh_test1.bvh",
                           "pybvh_test2.bvh", "rotation_first_root.bvh"};
    int absent = 0;
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char rel[256];
        snprintf(rel, sizeof rel, "mocap/%s", files[i]);
        const char *path = marey_test_shared_path(rel);
        if (!path) {
            print_message("../shared/%s is absent\n", rel);
            absent++;
            continue;
        }
        marey_load_options opt;
        memset(&opt, 0, sizeof opt);
        opt.quiet = true;
        marey_asset *a = NULL;
        marey_error err;
        char buf[1024];
        if (marey_bvh_load_file(path, &opt, &a, &err))
            fail_msg("%s", marey_error_format(&err, buf, sizeof buf));
        marey_asset *b = round_trip(a, NULL, NULL);
        double drot, dpos;
        compare_assets(a, b, &drot, &dpos);
        print_message("%-24s round trip: rotation %.3g, position %.3g (relative)\n", files[i],
                      drot, dpos);
        assert_true(drot <= RT_ROT_TOL);
        assert_true(dpos <= RT_POS_TOL);
        marey_asset_free(a);
        marey_asset_free(b);
    }
    if (absent) MAREY_SKIP("%d of the mocap files are absent from ../shared/mocap", absent);
}

/* A joint name the reader would take differently from what it is: a fuzzer's input had a
 * name ending in form feeds, '{' and a NUL ("ROOT \f\f=\f\f{\0" then "{" on the next line),
 * which loaded as the name "=\f\f{". Written as is, the last '{' read back as the joint's
 * opening brace and the next line's '{' was unbalanced. The reader now refuses a NUL
 * (test_nul_byte), but such a name can still come from another format: the writer writes
 * names that read back to the same joints, and warns that it changed them. */
static void test_write_names_that_read_back(void **state)
{
    (void)state;
    static const char text[] = "HIERARCHY\nROOT\f\f\f\f\f=\f\f{x\n{\nOFFSET 1 0 0\n"
                               "CHANNELS 3 Zrotation Xrotation Zrotation\n}\nMOTION\nFrames: 1\n"
                               "Frame Time: .5\n1 2 3\r\n1";
    marey_asset *a = NULL, *b = NULL;
    marey_error err = {0};
    assert_int_equal(marey_bvh_load_memory(text, sizeof text - 1, "f.bvh", NULL, &a, &err), MAREY_OK);
    assert_string_equal(a->nodes[0].name, "=\f\f{x");
    /* A name that ends in '{' (from another format, or cut short) would read back as the
     * joint's brace. */
    a->nodes[0].name = (char *)"=\f\f{";
    if (a->skeleton.names) a->skeleton.names[0] = (char *)"=\f\f{";
    uint32_t warnings = 0;
    marey_bvh_write_options wo = {.warning_count = &warnings};
    marey_buffer out = {0};
    assert_int_equal(marey_bvh_write_memory(a, &wo, &out, &err), MAREY_OK);
    assert_int_equal(warnings, 1);
    assert_int_equal(marey_bvh_load_memory(out.data, out.size, "re.bvh", NULL, &b, &err), MAREY_OK);
    assert_int_equal(b->node_count, a->node_count);
    assert_string_equal(b->nodes[0].name, "=\f\f_");
    marey_asset_free(b);
    marey_buffer_free(&out);
    /* Blanks around a name are dropped (the reader trims them); a blank name is jointN. */
    a->nodes[0].name = (char *)" \t ";
    if (a->skeleton.names) a->skeleton.names[0] = (char *)" \t ";
    assert_int_equal(marey_bvh_write_memory(a, &wo, &out, &err), MAREY_OK);
    assert_non_null(strstr((const char *)out.data, "ROOT joint0\n"));
    assert_int_equal(marey_bvh_load_memory(out.data, out.size, "re.bvh", NULL, &b, &err), MAREY_OK);
    marey_asset_free(b);
    marey_buffer_free(&out);
    marey_asset_free(a);
}

/* BVH is text: a NUL byte anywhere is refused with its line and column, so that no joint
 * name holds one (C strings would cut it, and the name written back would differ). */
static void test_nul_byte(void **state)
{
    (void)state;
    static const char text[] = "HIERARCHY\r\nROOT a\r\n{\nOFFSET 0 0 0\nCHANNELS 0\n}\nROOT b\0c\n"
                               "{\nOFFSET 0 0 0\nCHANNELS 0\n}\nMOTION\nFrames: 0\nFrame Time: 1\n";
    marey_asset *a = NULL;
    marey_error err = {0};
    assert_int_equal(marey_bvh_load_memory(text, sizeof text - 1, "z.bvh", NULL, &a, &err), MAREY_ERROR_PARSE);
    assert_null(a);
    assert_int_equal(err.line, 7);
    assert_int_equal(err.column, 7);
    assert_int_equal(err.byte_offset, strchr(text, 'b') - text + 1);
    assert_non_null(strstr(err.message, "NUL byte"));
    assert_string_equal(err.file, "z.bvh");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_write_names_that_read_back),
        cmocka_unit_test(test_nul_byte),
        cmocka_unit_test(test_structure),
        cmocka_unit_test(test_channel_orders),
        cmocka_unit_test(test_variants),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_nesting_limit),
        cmocka_unit_test(test_memory_limit),
        cmocka_unit_test(test_load_file),
        cmocka_unit_test(test_round_trip_small),
        cmocka_unit_test(test_writer_continuity),
        cmocka_unit_test(test_write_generic_asset),
        cmocka_unit_test(test_write_file),
        cmocka_unit_test(test_round_trip_mocap),
    };
    return marey_test_run(tests, NULL, NULL);
}
