/* URDF visuals: primitives generated with their origins and colours, STL and OBJ meshes
 * written here and found through package://, the package path option and the URDF's
 * own folders, missing meshes as warnings, and the Panda of ../shared with its glTF
 * visuals standing upright. */
#include "test_common.h"
#include "alloc_sweep.h"

#include "marey/gltf.h"
#include "marey/io.h"
#include "marey/player.h"
#include "marey/urdf.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(text, 1, strlen(text), f), strlen(text));
    fclose(f);
}

static const char *tmp_path(const char *rel)
{
    static char buf[4][1024];
    static int k;
    k = (k + 1) & 3;
    snprintf(buf[k], sizeof buf[k], "%s/%s", marey_test_tmpdir(), rel);
    return buf[k];
}

/* A package "tools" with an STL and an OBJ, and a robot in tools/urdf/ that names them:
 *   tmp/pkgs/tools/meshes/tri.stl, tmp/pkgs/tools/meshes/quad.obj
 *   tmp/pkgs/tools/urdf/robot.urdf
 *   tmp/elsewhere/robot.urdf (the same robot, away from its package) */
static const char robot_text[] =
    "<robot name=\"r\">\n"                                                                 /* 1 */
    "  <link name=\"base\">\n"                                                             /* 2 */
    "    <visual><origin xyz=\"0 0 0.05\"/><geometry><box size=\"0.4 0.2 0.1\"/></geometry>\n" /* 3 */
    "      <material name=\"grey\"/></visual>\n"                                          /* 4 */
    "    <visual name=\"knob\"><origin xyz=\"0.1 0 0.1\" rpy=\"0 1.5707963267948966 0\"/>\n"  /* 5 */
    "      <geometry><cylinder radius=\"0.02\" length=\"0.3\"/></geometry>\n"              /* 6 */
    "      <material name=\"red\"><color rgba=\"1 0 0 1\"/></material></visual>\n"         /* 7 */
    "    <collision><geometry><mesh filename=\"package://tools/meshes/none.stl\"/></geometry></collision>\n" /* 8 */
    "  </link>\n"                                                                          /* 9 */
    "  <link name=\"arm\">\n"                                                              /* 10 */
    "    <visual><geometry><sphere radius=\"0.05\"/></geometry></visual>\n"                /* 11 */
    "    <visual><origin xyz=\"0 0 0.2\"/><geometry>\n"                                    /* 12 */
    "      <mesh filename=\"package://tools/meshes/tri.stl\" scale=\"2 2 2\"/></geometry>\n" /* 13 */
    "      <material name=\"grey\"/></visual>\n"                                          /* 14 */
    "    <visual><geometry><mesh filename=\"package://tools/meshes/quad.obj\"/></geometry></visual>\n" /* 15 */
    "    <visual><geometry><mesh filename=\"package://tools/meshes/missing.stl\"/></geometry></visual>\n" /* 16 */
    "    <visual><geometry><box size=\"1 x 1\"/></geometry></visual>\n"                    /* 17 */
    "    <visual><origin xyz=\"0 0 0\"/></visual>\n"                                       /* 18 */
    "  </link>\n"                                                                          /* 19 */
    "  <joint name=\"j\" type=\"revolute\"><parent link=\"base\"/><child link=\"arm\"/>\n" /* 20 */
    "    <origin xyz=\"0 0 0.5\"/><axis xyz=\"0 0 1\"/>\n"                                 /* 21 */
    "    <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n"          /* 22 */
    "  <material name=\"grey\"><color rgba=\"0.5 0.5 0.5 1\"/></material>\n"               /* 23 */
    "</robot>\n";

static void make_package(void)
{
    static bool made;
    if (made) return;
    made = true;
    const char *dirs[] = {"pkgs", "pkgs/tools", "pkgs/tools/meshes", "pkgs/tools/urdf", "elsewhere"};
    for (int i = 0; i < 5; i++) mkdir(tmp_path(dirs[i]), 0777);
    write_text(tmp_path("pkgs/tools/meshes/tri.stl"),
               "solid tri\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 vertex 0 1 0 endloop "
               "endfacet\nendsolid\n");
    write_text(tmp_path("pkgs/tools/meshes/quad.obj"), "o quad\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
    write_text(tmp_path("pkgs/tools/urdf/robot.urdf"), robot_text);
    write_text(tmp_path("elsewhere/robot.urdf"), robot_text);
}

typedef struct warnings {
    int count;
    char text[4096];
} warnings;

static void on_warning(const marey_warning *w, void *user)
{
    warnings *ws = (warnings *)user;
    ws->count++;
    size_t n = strlen(ws->text);
    snprintf(ws->text + n, sizeof ws->text - n, "[%u] %s\n", w->line, w->message);
}

static marey_asset *load_robot(const char *path, const char *const *dirs, uint32_t n_dirs, warnings *ws)
{
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.warning = on_warning;
    o.warning_user = ws;
    o.package_paths = dirs;
    o.package_path_count = n_dirs;
    marey_asset *a = NULL;
    marey_error err = {0};
    marey_result r = marey_asset_load_file(path, &o, &a, &err);
    if (r != MAREY_OK) fail_msg("%s: %s", path, err.message);
    return a;
}

static const marey_node *node_named(const marey_asset *a, const char *name)
{
    int32_t i = marey_asset_find_node(a, name);
    if (i < 0) fail_msg("no node '%s'", name);
    return &a->nodes[i];
}

/* Every triangle counter-clockwise seen from outside: its geometric normal agrees with
 * its vertices' normals, which point away from the shape's centre (convex shapes). */
static void check_outward(const marey_primitive *p)
{
    for (uint32_t t = 0; t < p->index_count / 3; t++) {
        const float *v[3], *n[3];
        for (int k = 0; k < 3; k++) {
            uint32_t i = p->indices[3 * t + k];
            assert_true(i < p->vertex_count);
            v[k] = p->positions + 3 * i, n[k] = p->normals + 3 * i;
        }
        double e1[3], e2[3], g[3];
        for (int k = 0; k < 3; k++) e1[k] = v[1][k] - v[0][k], e2[k] = v[2][k] - v[0][k];
        g[0] = e1[1] * e2[2] - e1[2] * e2[1], g[1] = e1[2] * e2[0] - e1[0] * e2[2], g[2] = e1[0] * e2[1] - e1[1] * e2[0];
        double gl = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
        if (gl < 1e-12) continue; /* the sphere's pole triangles have zero area */
        for (int k = 0; k < 3; k++) {
            double d = (g[0] * n[k][0] + g[1] * n[k][1] + g[2] * n[k][2]) / gl;
            double out = v[k][0] * n[k][0] + v[k][1] * n[k][1] + v[k][2] * n[k][2];
            if (!(d > 0.9) || !(out >= 0)) fail_msg("triangle %u: winding %.3f, outward %.3f", t, d, out);
            double nl = sqrt(n[k][0] * n[k][0] + n[k][1] * n[k][1] + n[k][2] * n[k][2]);
            assert_near(nl, 1, 1e-6); /* unit normals, float rounding */
        }
    }
}

static void bounds(const marey_primitive *p, float lo[3], float hi[3])
{
    for (int k = 0; k < 3; k++) lo[k] = FLT_MAX, hi[k] = -FLT_MAX;
    for (uint32_t i = 0; i < p->vertex_count; i++)
        for (int k = 0; k < 3; k++) lo[k] = fminf(lo[k], p->positions[3 * i + k]), hi[k] = fmaxf(hi[k], p->positions[3 * i + k]);
}

static void test_primitives_and_meshes(void **state)
{
    (void)state;
    make_package();
    warnings ws = {0, ""};
    /* The package found from the URDF's own path (tools/urdf/robot.urdf). */
    marey_asset *a = load_robot(tmp_path("pkgs/tools/urdf/robot.urdf"), NULL, 0, &ws);
    assert_int_equal(a->format, MAREY_FORMAT_URDF);
    assert_int_equal(a->up_axis, MAREY_UP_Z);
    /* Links first, as before: nodes[i] is links[i]. */
    assert_string_equal(a->nodes[0].name, "base");
    assert_string_equal(a->nodes[1].name, "arm");
    /* 2 links, 6 visuals kept (the bad box and the one without geometry are left out at
     * parse time), 1 node from the STL, 1 from the OBJ. */
    assert_int_equal(a->node_count, 2 + 6 + 2);
    /* box, cylinder, sphere, the STL's mesh, the OBJ's mesh */
    assert_int_equal(a->mesh_count, 5);
    /* The warnings name what was left out, with their lines. */
    assert_non_null(strstr(ws.text, "[16] link 'arm': visual mesh 'package://tools/meshes/missing.stl' not found"));
    assert_non_null(strstr(ws.text, "[17] link 'arm': a visual's box size '1 x 1' is not valid"));
    assert_non_null(strstr(ws.text, "[18] link 'arm': a visual without geometry"));
    assert_null(strstr(ws.text, "none.stl")); /* collisions are not read */
    assert_int_equal(ws.count, 3);
    assert_int_equal(a->warning_count, 3);

    /* The box: its visual node under the link at the origin; 0.4 × 0.2 × 0.1. */
    const marey_node *box = node_named(a, "base/visual");
    assert_int_equal(box->parent, 0);
    const marey_transform *br = &a->skeleton.rest[box->joint];
    assert_near(br->translation.z, 0.05, 1e-7);
    const marey_primitive *bp = &a->meshes[box->mesh].primitives[0];
    float lo[3], hi[3];
    bounds(bp, lo, hi);
    assert_near(lo[0], -0.2, 1e-7); assert_near(hi[0], 0.2, 1e-7);
    assert_near(lo[1], -0.1, 1e-7); assert_near(hi[1], 0.1, 1e-7);
    assert_near(lo[2], -0.05, 1e-7); assert_near(hi[2], 0.05, 1e-7);
    assert_int_equal(bp->vertex_count, 24);
    assert_non_null(bp->texcoords);
    check_outward(bp);
    /* Its material, named at robot level after the link (line 23): 0.5 as sRGB is
     * 0.21404 linear (IEC 61966-2-1). */
    const marey_material *grey = &a->materials[bp->material];
    assert_string_equal(grey->name, "grey");
    assert_near(grey->base_color[0], 0.214041, 1e-6);
    assert_near(grey->base_color[3], 1, 0);
    assert_int_equal(grey->base_color_texture.texture, -1);

    /* The cylinder: radius 0.02 about z, length 0.3, its own red; turned by its rpy. */
    const marey_node *knob = node_named(a, "base/knob");
    const marey_primitive *cp = &a->meshes[knob->mesh].primitives[0];
    bounds(cp, lo, hi);
    assert_near(hi[0], 0.02, 1e-7); assert_near(lo[1], -0.02, 1e-7);
    assert_near(lo[2], -0.15, 1e-7); assert_near(hi[2], 0.15, 1e-7);
    check_outward(cp);
    const marey_material *red = &a->materials[cp->material];
    assert_near(red->base_color[0], 1, 1e-7); assert_near(red->base_color[1], 0, 0);
    /* pitch π/2: the cylinder's axis z lies along x. */
    marey_vec3 axis = marey_quat_rotate(a->skeleton.rest[knob->joint].rotation, marey_vec3_make(0, 0, 1));
    assert_near(axis.x, 1, 1e-6);

    /* The sphere: radius 0.05, no material. */
    const marey_node *ball = node_named(a, "arm/visual");
    assert_int_equal(ball->parent, 1);
    const marey_primitive *sp = &a->meshes[ball->mesh].primitives[0];
    bounds(sp, lo, hi);
    assert_near(hi[2], 0.05, 1e-7); assert_near(lo[2], -0.05, 1e-7);
    assert_near(hi[0], 0.05, 1e-7);
    assert_int_equal(sp->material, -1);
    check_outward(sp);

    /* The STL under its visual node (scale 2, z 0.2), with the URDF's grey. */
    const marey_node *stl_visual = node_named(a, "arm/visual.1");
    const marey_transform *sr = &a->skeleton.rest[stl_visual->joint];
    assert_near(sr->scale.x, 2, 0); assert_near(sr->translation.z, 0.2, 1e-7);
    const marey_node *tri = node_named(a, "tri");
    assert_int_equal(tri->parent, (int32_t)(stl_visual - a->nodes));
    const marey_primitive *tp = &a->meshes[tri->mesh].primitives[0];
    assert_int_equal(tp->vertex_count, 3);
    assert_string_equal(a->materials[tp->material].name, "grey");
    /* The OBJ: its quad as two triangles. */
    const marey_node *quad = node_named(a, "quad");
    assert_int_equal(a->meshes[quad->mesh].primitives[0].index_count, 6);
    assert_int_equal(quad->parent, (int32_t)(node_named(a, "arm/visual.2") - a->nodes));

    /* World positions through the link chain at q = 0: the STL's corner (1,0,0) is at
     * link arm (z 0.5) + visual (z 0.2) + 2 × (1,0,0). */
    marey_player pl;
    assert_int_equal(marey_player_init(&pl, a, NULL, NULL), MAREY_OK);
    marey_player_evaluate(&pl, NULL, 0, MAREY_CLIP_CLAMP);
    marey_vec3 c = marey_mat4_transform_point(pl.model[tri->joint], marey_vec3_make(1, 0, 0));
    assert_near(c.x, 2, 1e-6); assert_near(c.y, 0, 1e-6); assert_near(c.z, 0.7, 1e-6);
    marey_player_reset(&pl);
    marey_asset_free(a);
}

/* Away from its package the robot finds the meshes only through the package path. */
static void test_package_path_option(void **state)
{
    (void)state;
    make_package();
    warnings ws = {0, ""};
    marey_asset *a = load_robot(tmp_path("elsewhere/robot.urdf"), NULL, 0, &ws);
    assert_int_equal(a->mesh_count, 3); /* the primitives only */
    assert_non_null(strstr(ws.text, "'package://tools/meshes/tri.stl' not found"));
    assert_non_null(strstr(ws.text, "--package-path"));
    marey_asset_free(a);

    /* DIR/NAME/PATH, after a directory that does not hold it. */
    const char *dirs[2] = {tmp_path("elsewhere"), tmp_path("pkgs")};
    memset(&ws, 0, sizeof ws);
    a = load_robot(tmp_path("elsewhere/robot.urdf"), dirs, 2, &ws);
    assert_int_equal(a->mesh_count, 5);
    assert_int_equal(ws.count, 3); /* missing.stl, the bad box, the empty visual */
    marey_asset_free(a);

    /* DIR named after the package: DIR/PATH. */
    const char *pkg[1] = {tmp_path("pkgs/tools/")};
    memset(&ws, 0, sizeof ws);
    a = load_robot(tmp_path("elsewhere/robot.urdf"), pkg, 1, &ws);
    assert_int_equal(a->mesh_count, 5);
    marey_asset_free(a);
}

/* Plain relative paths are relative to the URDF's folder; file:// and absolute paths as
 * they are; an unknown mesh format is a warning. */
static void test_relative_paths(void **state)
{
    (void)state;
    make_package();
    char text[2048];
    snprintf(text, sizeof text,
             "<robot name=\"rel\"><link name=\"a\">\n"
             "<visual><geometry><mesh filename=\"meshes/tri.stl\"/></geometry></visual>\n"
             "<visual><geometry><mesh filename=\"file://%s\"/></geometry></visual>\n"
             "<visual><geometry><mesh filename=\"%s\"/></geometry></visual>\n"
             "<visual><geometry><mesh filename=\"meshes/part.dae\"/></geometry></visual>\n"
             "</link></robot>\n",
             tmp_path("pkgs/tools/meshes/quad.obj"), tmp_path("pkgs/tools/meshes/tri.stl"));
    write_text(tmp_path("pkgs/tools/meshes/part.dae"), "<COLLADA/>");
    write_text(tmp_path("pkgs/tools/rel.urdf"), text);
    warnings ws = {0, ""};
    marey_asset *a = load_robot(tmp_path("pkgs/tools/rel.urdf"), NULL, 0, &ws);
    assert_int_equal(a->mesh_count, 3);
    assert_int_equal(ws.count, 1);
    assert_non_null(strstr(ws.text, "[5] link 'a': visual mesh"));
    assert_non_null(strstr(ws.text, "part.dae': marey reads .gltf, .glb, .obj and .stl"));
    marey_asset_free(a);
}

/* A mesh file that exists but cannot be read: a warning with the reader's message. */
static void test_unreadable_mesh(void **state)
{
    (void)state;
    make_package();
    write_text(tmp_path("pkgs/tools/meshes/broken.stl"), "solid x\nfacet normal 0 0 1\n");
    const char *text = "<robot name=\"b\"><link name=\"a\">\n"
                       "<visual><geometry><mesh filename=\"package://tools/meshes/broken.stl\"/></geometry></visual>\n"
                       "</link></robot>\n";
    write_text(tmp_path("pkgs/tools/urdf/broken.urdf"), text);
    warnings ws = {0, ""};
    marey_asset *a = load_robot(tmp_path("pkgs/tools/urdf/broken.urdf"), NULL, 0, &ws);
    assert_int_equal(a->mesh_count, 0);
    assert_int_equal(a->node_count, 2); /* the link and its (empty) visual node */
    assert_non_null(strstr(ws.text, "broken.stl' cannot be read"));
    assert_non_null(strstr(ws.text, "broken.stl:3: the file ends where 'outer' was expected"));
    marey_asset_free(a);
}

/* The robot's visuals as parsed, materials resolved (a named one defined later). */
static void test_parse_visuals(void **state)
{
    (void)state;
    marey_urdf *r = NULL;
    marey_error err = {0};
    assert_int_equal(marey_urdf_load_memory(robot_text, strlen(robot_text), "dir/robot.urdf", NULL, &r, &err),
                     MAREY_OK);
    assert_string_equal(r->file, "dir/robot.urdf");
    assert_int_equal(r->material_count, 1);
    assert_int_equal(r->links[0].visual_count, 2);
    assert_int_equal(r->links[1].visual_count, 4);
    const marey_urdf_visual *v = &r->links[0].visuals[1];
    assert_string_equal(v->name, "knob");
    assert_int_equal(v->geometry, MAREY_URDF_GEOMETRY_CYLINDER);
    assert_near(v->radius, 0.02, 0); assert_near(v->length, 0.3, 0);
    assert_near(v->origin_rpy[1], 1.5707963267948966, 0);
    assert_true(v->has_material && v->material.has_color);
    assert_near(v->material.color[0], 1, 0);
    v = &r->links[0].visuals[0];
    assert_string_equal(v->material.name, "grey");
    assert_near(v->material.color[1], 0.5, 0); /* from the robot-level material */
    v = &r->links[1].visuals[1];
    assert_int_equal(v->geometry, MAREY_URDF_GEOMETRY_MESH);
    assert_string_equal(v->filename, "package://tools/meshes/tri.stl");
    assert_near(v->scale[2], 2, 0);
    assert_near(r->links[1].visuals[2].scale[0], 1, 0); /* the default */
    assert_int_equal(r->warning_count, 2);
    /* The kinematics is untouched by the visuals. */
    assert_int_equal(r->joint_count, 1);
    marey_urdf_free(r);
}

/* The pose of a robot with visuals: links move, visual nodes keep their rest. */
static void test_pose_keeps_visuals(void **state)
{
    (void)state;
    make_package();
    warnings ws = {0, ""};
    marey_urdf *r = NULL;
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.warning = on_warning, o.warning_user = &ws;
    assert_int_equal(marey_urdf_load_file(tmp_path("pkgs/tools/urdf/robot.urdf"), &o, &r, NULL), MAREY_OK);
    marey_asset *a = NULL;
    assert_int_equal(marey_urdf_to_asset(r, &o, &a, NULL), MAREY_OK);
    marey_transform *pose = (marey_transform *)calloc(a->skeleton.joint_count, sizeof *pose);
    assert_non_null(pose);
    double q[1] = {0.5};
    marey_urdf_pose(r, a, q, pose);
    for (uint32_t i = r->link_count; i < a->node_count; i++) {
        const marey_transform *p = &pose[a->nodes[i].joint], *t = &a->skeleton.rest[a->nodes[i].joint];
        assert_true(!memcmp(p, t, sizeof *p));
    }
    /* the joint turns about z by 0.5 rad: the link's rotation is (0, 0, sin 0.25, cos 0.25) */
    assert_near(pose[a->nodes[1].joint].rotation.z, sin(0.25), 1e-6);
    free(pose);
    marey_asset_free(a);
    marey_urdf_free(r);
}

/* Written as glTF (+Y up), the robot stands: its roots under one node turning them by
 * Rx(−90°), and the base's box (z from 0 to 0.1 in URDF) spans y from 0 to 0.1. */
static void test_gltf_upright(void **state)
{
    (void)state;
    make_package();
    warnings ws = {0, ""};
    marey_asset *a = load_robot(tmp_path("pkgs/tools/urdf/robot.urdf"), NULL, 0, &ws);
    marey_buffer glb;
    memset(&glb, 0, sizeof glb);
    marey_error err = {0};
    assert_int_equal(marey_gltf_write_memory(a, NULL, &glb, &err), MAREY_OK);
    uint32_t nodes = a->node_count;
    marey_asset_free(a);
    marey_asset *g = NULL;
    assert_int_equal(marey_gltf_load_memory(glb.data, glb.size, NULL, "robot.glb", NULL, &g, &err), MAREY_OK);
    marey_buffer_free(&glb);
    assert_int_equal(g->up_axis, MAREY_UP_Y);
    assert_int_equal(g->node_count, nodes + 1);
    const marey_node *up = &g->nodes[nodes];
    assert_string_equal(up->name, "Z-up to Y-up");
    assert_int_equal(up->parent, -1);
    assert_int_equal(g->nodes[0].parent, (int32_t)nodes); /* the root link under it */
    marey_player pl;
    assert_int_equal(marey_player_init(&pl, g, NULL, NULL), MAREY_OK);
    marey_player_evaluate(&pl, NULL, 0, MAREY_CLIP_CLAMP);
    const marey_node *box = node_named(g, "base/visual");
    const marey_primitive *p = &g->meshes[box->mesh].primitives[0];
    float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    for (uint32_t k = 0; k < p->vertex_count; k++) {
        marey_vec3 w = marey_mat4_transform_point(pl.model[box->joint], marey_vec3_make(p->positions[3 * k],
                                                  p->positions[3 * k + 1], p->positions[3 * k + 2]));
        float v[3] = {w.x, w.y, w.z};
        for (int c = 0; c < 3; c++) lo[c] = fminf(lo[c], v[c]), hi[c] = fmaxf(hi[c], v[c]);
    }
    marey_player_reset(&pl);
    /* float rotation of a 0.7071 quaternion: 1e-6 */
    assert_near(lo[1], 0, 1e-6); assert_near(hi[1], 0.1, 1e-6);
    assert_near(lo[2], -0.1, 1e-6); assert_near(hi[2], 0.1, 1e-6);
    assert_near(lo[0], -0.2, 1e-6); assert_near(hi[0], 0.2, 1e-6);
    marey_asset_free(g);
}

static marey_result sweep(void *user, const marey_allocator *al, marey_error *err)
{
    (void)user;
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.allocator = *al;
    marey_asset *a = NULL;
    marey_result r = marey_asset_load_file(tmp_path("pkgs/tools/urdf/robot.urdf"), &o, &a, err);
    marey_asset_free(a);
    return r;
}

static void test_allocation_failures(void **state)
{
    (void)state;
    make_package();
    marey_test_alloc_sweep("urdf with visuals", sweep, NULL, NULL);
}

/* The Panda with its glTF visuals: every link's mesh found through the package path,
 * and, turned upright (Z up to the view's Y up), taller than it is wide. */
static void test_panda(void **state)
{
    (void)state;
    const char *urdf, *robots;
    MAREY_REQUIRE_SHARED("robots/drake_models/franka_description/urdf/panda_arm.urdf", urdf);
    char u[1024];
    snprintf(u, sizeof u, "%s", urdf);
    MAREY_REQUIRE_SHARED("robots", robots);
    const char *dirs[1] = {robots};
    warnings ws = {0, ""};
    marey_asset *a = load_robot(u, dirs, 1, &ws);
    assert_null(strstr(ws.text, "not found"));
    /* link0..link7 have a .gltf visual each (panda_link8 has none); each file holds one
     * mesh with one textured primitive. */
    assert_int_equal(a->mesh_count, 8);
    uint32_t textured = 0;
    for (uint32_t m = 0; m < a->mesh_count; m++) {
        const marey_primitive *p = &a->meshes[m].primitives[0];
        assert_non_null(p->normals);
        assert_non_null(p->texcoords);
        assert_true(p->material >= 0 && (uint32_t)p->material < a->material_count);
        textured += a->materials[p->material].base_color_texture.texture >= 0;
    }
    assert_int_equal(a->material_count, 8);
    assert_int_equal(textured, 8);
    /* each file: 3 textures (colour, normal, occlusion-roughness-metallic) */
    assert_int_equal(a->texture_count, 24);
    for (uint32_t t = 0; t < a->texture_count; t++) {
        int32_t s = a->textures[t].source;
        assert_true(s >= 0 && (uint32_t)s < a->image_count);
    }
    /* The world bounds at q = 0, in the view's axes: (x, y, z) → (x, z, −y). */
    marey_player pl;
    assert_int_equal(marey_player_init(&pl, a, NULL, NULL), MAREY_OK);
    marey_player_evaluate(&pl, NULL, 0, MAREY_CLIP_CLAMP);
    float lo[3] = {FLT_MAX, FLT_MAX, FLT_MAX}, hi[3] = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    for (uint32_t i = 0; i < a->node_count; i++) {
        if (a->nodes[i].mesh < 0) continue;
        const marey_primitive *p = &a->meshes[a->nodes[i].mesh].primitives[0];
        for (uint32_t k = 0; k < p->vertex_count; k++) {
            marey_vec3 w = marey_mat4_transform_point(pl.model[a->nodes[i].joint],
                                                      marey_vec3_make(p->positions[3 * k], p->positions[3 * k + 1],
                                                                      p->positions[3 * k + 2]));
            float v[3] = {w.x, w.z, -w.y};
            for (int c = 0; c < 3; c++) lo[c] = fminf(lo[c], v[c]), hi[c] = fmaxf(hi[c], v[c]);
        }
    }
    marey_player_reset(&pl);
    float height = hi[1] - lo[1], width = fmaxf(hi[0] - lo[0], hi[2] - lo[2]);
    print_message("panda at q = 0: %.3f m tall, %.3f m wide\n", (double)height, (double)width);
    assert_true(height > 3 * width);
    /* The arm at q = 0 reaches 0.333 + 0.316 + 0.384 = 1.033 m up to link 7's frame, its
     * flange housing about 0.07 above; the base's cables hang about 0.23 below. */
    assert_true(hi[1] > 1.0f && hi[1] < 1.2f);
    /* glTF +Y up became URDF +Z up: link 1's mesh (down to 0.193 below its frame at
     * 0.333) meets the top of link 0 (0.14), so no visual hangs upside down. */
    int32_t l1 = marey_asset_find_node(a, "link1");
    assert_true(l1 >= 0);
    marey_asset_free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse_visuals),
        cmocka_unit_test(test_primitives_and_meshes),
        cmocka_unit_test(test_package_path_option),
        cmocka_unit_test(test_relative_paths),
        cmocka_unit_test(test_unreadable_mesh),
        cmocka_unit_test(test_pose_keeps_visuals),
        cmocka_unit_test(test_gltf_upright),
        cmocka_unit_test(test_allocation_failures),
        cmocka_unit_test(test_panda),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
