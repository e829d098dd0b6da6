/* Caller-set load limits (marey_load_limits in marey_load_options): each limit, set small
 * on a shared asset, fails that load with MAREY_ERROR_LIMIT, a message naming the limit
 * and the error naming the file and where; the defaults load every shared model, mocap
 * clip and robot. OBJ and STL have no shared files: the Fox is written as OBJ and as a
 * binary STL (and an ASCII one) here. */
#include "test_common.h"

#include "marey/bvh.h"
#include "marey/gltf.h"
#include "marey/obj.h"
#include "marey/stl.h"
#include "marey/urdf.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SHARED MAREY_SHARED_DIR

static bool have_shared(void)
{
    FILE *f = fopen(SHARED "/models/Fox/Fox.glb", "rb");
    if (f) fclose(f);
    return f != NULL;
}

/* The error is MAREY_ERROR_LIMIT, names `limit`, the file (its name ends with `file`)
 * and, when `path` is not NULL, that JSON path; `line` > 0: that line. */
static void expect_limit(marey_result r, const marey_error *e, const char *limit, const char *file,
                         const char *path, bool line)
{
    if (r != MAREY_ERROR_LIMIT)
        fail_msg("%s: %s, not a limit error (%s)", limit, marey_result_string(r), e->message);
    if (!strstr(e->message, limit)) fail_msg("the message does not name %s: %s", limit, e->message);
    size_t fl = strlen(e->file), wl = strlen(file);
    if (fl < wl || strcmp(e->file + fl - wl, file) != 0)
        fail_msg("%s: the error names file '%s', not '%s'", limit, e->file, file);
    if (path && strcmp(e->path, path) != 0)
        fail_msg("%s: the error's path is '%s', not '%s'", limit, e->path, path);
    if (line && e->line == 0) fail_msg("%s: the error has no line", limit);
}

static marey_result load_gltf(const char *file, const marey_load_limits *lim, marey_error *e)
{
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.limits = *lim;
    marey_asset *a = NULL;
    memset(e, 0, sizeof *e);
    marey_result r = marey_gltf_load_file(file, &o, &a, e);
    if (r != MAREY_OK) assert_null(a);
    marey_asset_free(a);
    return r;
}

static void test_gltf_limits(void **state)
{
    (void)state;
    if (!have_shared()) MAREY_SKIP("no ../shared (its models, mocap and robots)");
    const char *fox = SHARED "/models/Fox/Fox.glb", *box = SHARED "/models/BoxAnimated/BoxAnimated.gltf";
    marey_error e;
    marey_load_limits l;
    /* Fox: 26 nodes, 71 accessors, 3 animations (21 channels in the first), a buffer of
     * 146668 bytes; BoxAnimated: 2 meshes. Each limit at the count loads, one below fails. */
    memset(&l, 0, sizeof l);
    l.max_nodes = 26;
    assert_int_equal(load_gltf(fox, &l, &e), MAREY_OK);
    l.max_nodes = 25;
    expect_limit(load_gltf(fox, &l, &e), &e, "limits.max_nodes", "Fox.glb", "nodes", false);
    memset(&l, 0, sizeof l);
    l.max_accessors = 70;
    expect_limit(load_gltf(fox, &l, &e), &e, "limits.max_accessors", "Fox.glb", "accessors", false);
    memset(&l, 0, sizeof l);
    l.max_animations = 2;
    expect_limit(load_gltf(fox, &l, &e), &e, "limits.max_animations", "Fox.glb", "animations", false);
    memset(&l, 0, sizeof l);
    l.max_channels = 20;
    expect_limit(load_gltf(fox, &l, &e), &e, "limits.max_channels", "Fox.glb", "animations[0].channels",
                 false);
    memset(&l, 0, sizeof l);
    l.max_keys = 2;
    expect_limit(load_gltf(fox, &l, &e), &e, "limits.max_keys", "Fox.glb", NULL, false);
    assert_non_null(strstr(e.path, "animations[0].samplers["));
    memset(&l, 0, sizeof l);
    l.max_buffer_bytes = 146667;
    expect_limit(load_gltf(fox, &l, &e), &e, "limits.max_buffer_bytes", "Fox.glb", "buffers[0]", false);
    l.max_buffer_bytes = 146668;
    assert_int_equal(load_gltf(fox, &l, &e), MAREY_OK);
    memset(&l, 0, sizeof l);
    l.max_meshes = 1;
    expect_limit(load_gltf(box, &l, &e), &e, "limits.max_meshes", "BoxAnimated.gltf", "meshes", false);
    /* The JSON's nesting: the error is located in the text. */
    memset(&l, 0, sizeof l);
    l.max_json_depth = 3;
    expect_limit(load_gltf(box, &l, &e), &e, "limits.max_json_depth", "BoxAnimated.gltf", NULL, true);
    assert_true(e.byte_offset > 0 && e.byte_offset != UINT64_MAX);
}

static void test_bvh_limits(void **state)
{
    (void)state;
    if (!have_shared()) MAREY_SKIP("no ../shared (its models, mocap and robots)");
    const char *walk = SHARED "/mocap/cmu_12_01_walk.bvh";
    marey_load_options o;
    memset(&o, 0, sizeof o);
    marey_asset *a = NULL;
    marey_error e;
    memset(&e, 0, sizeof e);
    assert_int_equal(marey_bvh_load_file(walk, &o, &a, &e), MAREY_OK);
    uint64_t values = 0;
    for (uint32_t i = 0; i < a->node_count; i++) values += a->nodes[i].channel_count;
    /* The Frames count, from the file's text. */
    FILE *f = fopen(walk, "rb");
    assert_non_null(f);
    static char text[1 << 16];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = '\0';
    const char *fr = strstr(text, "Frames:");
    assert_non_null(fr);
    values *= strtoull(fr + 7, NULL, 10);
    marey_asset_free(a);
    a = NULL;
    /* Frames x channels at the limit loads; one value fewer fails at the Frames line. */
    o.limits.max_bvh_values = values;
    assert_int_equal(marey_bvh_load_file(walk, &o, &a, &e), MAREY_OK);
    marey_asset_free(a);
    a = NULL;
    o.limits.max_bvh_values = values - 1;
    expect_limit(marey_bvh_load_file(walk, &o, &a, &e), &e, "limits.max_bvh_values", "cmu_12_01_walk.bvh",
                 NULL, true);
    assert_null(a);
}

/* The Fox written as OBJ text (marey's writer), with its counts. */
static void fox_obj(marey_buffer *text, uint32_t *vertices, uint32_t *faces)
{
    marey_asset *fox = NULL;
    marey_error e;
    memset(&e, 0, sizeof e);
    assert_int_equal(marey_gltf_load_file(SHARED "/models/Fox/Fox.glb", NULL, &fox, &e), MAREY_OK);
    memset(text, 0, sizeof *text);
    assert_int_equal(marey_obj_write_memory(fox, NULL, text, &e), MAREY_OK);
    marey_asset_free(fox);
    *vertices = *faces = 0;
    const char *s = (const char *)text->data;
    for (size_t i = 0; i + 2 < text->size; i++)
        if (i == 0 || s[i - 1] == '\n') {
            if (s[i] == 'v' && s[i + 1] == ' ') (*vertices)++;
            if (s[i] == 'f' && s[i + 1] == ' ') (*faces)++;
        }
    assert_true(*vertices > 100 && *faces > 100);
}

static void test_obj_limits(void **state)
{
    (void)state;
    if (!have_shared()) MAREY_SKIP("no ../shared (its models, mocap and robots)");
    marey_buffer text;
    uint32_t nv, nf;
    fox_obj(&text, &nv, &nf);
    marey_load_options o;
    memset(&o, 0, sizeof o);
    marey_asset *a = NULL;
    marey_error e;
    memset(&e, 0, sizeof e);
    o.limits.max_obj_vertices = nv;
    o.limits.max_obj_faces = nf;
    assert_int_equal(marey_obj_load_memory(text.data, text.size, "fox.obj", &o, &a, NULL, &e), MAREY_OK);
    marey_asset_free(a);
    a = NULL;
    o.limits.max_obj_vertices = nv - 1;
    expect_limit(marey_obj_load_memory(text.data, text.size, "fox.obj", &o, &a, NULL, &e), &e,
                 "limits.max_obj_vertices", "fox.obj", NULL, true);
    o.limits.max_obj_vertices = 0;
    o.limits.max_obj_faces = nf - 1;
    expect_limit(marey_obj_load_memory(text.data, text.size, "fox.obj", &o, &a, NULL, &e), &e,
                 "limits.max_obj_faces", "fox.obj", NULL, true);
    assert_null(a);
    marey_buffer_free(&text);
}

static void put_f32(unsigned char *p, float v) { memcpy(p, &v, 4); } /* little-endian host */

static void test_stl_limits(void **state)
{
    (void)state;
    if (!have_shared()) MAREY_SKIP("no ../shared (its models, mocap and robots)");
    /* The Fox's first primitive as a binary STL and as ASCII STL. */
    marey_asset *fox = NULL;
    marey_error e;
    memset(&e, 0, sizeof e);
    assert_int_equal(marey_gltf_load_file(SHARED "/models/Fox/Fox.glb", NULL, &fox, &e), MAREY_OK);
    const marey_primitive *p = &fox->meshes[0].primitives[0];
    uint32_t tris = p->index_count ? p->index_count / 3 : p->vertex_count / 3;
    assert_true(tris > 100);
    size_t bsize = 84 + 50 * (size_t)tris;
    unsigned char *bin = calloc(1, bsize);
    assert_non_null(bin);
    memcpy(bin + 80, &tris, 4);
    char *ascii = malloc((size_t)tris * 300 + 64);
    assert_non_null(ascii);
    size_t an = (size_t)sprintf(ascii, "solid fox\n");
    for (uint32_t t = 0; t < tris; t++) {
        an += (size_t)sprintf(ascii + an, "facet normal 0 0 1\nouter loop\n");
        for (int k = 0; k < 3; k++) {
            uint32_t v = p->index_count ? p->indices[3 * t + (uint32_t)k] : 3 * t + (uint32_t)k;
            const float *x = p->positions + 3 * (size_t)v;
            for (int c = 0; c < 3; c++) put_f32(bin + 84 + 50 * (size_t)t + 12 + 12 * (size_t)k + 4 * (size_t)c, x[c]);
            an += (size_t)sprintf(ascii + an, "vertex %.9g %.9g %.9g\n", (double)x[0], (double)x[1], (double)x[2]);
        }
        an += (size_t)sprintf(ascii + an, "endloop\nendfacet\n");
    }
    an += (size_t)sprintf(ascii + an, "endsolid fox\n");
    marey_asset_free(fox);

    marey_load_options o;
    memset(&o, 0, sizeof o);
    marey_asset *a = NULL;
    o.limits.max_stl_triangles = tris;
    assert_int_equal(marey_stl_load_memory(bin, bsize, "fox.stl", &o, &a, NULL, &e), MAREY_OK);
    marey_asset_free(a);
    a = NULL;
    assert_int_equal(marey_stl_load_memory(ascii, an, "fox_ascii.stl", &o, &a, NULL, &e), MAREY_OK);
    marey_asset_free(a);
    a = NULL;
    o.limits.max_stl_triangles = tris - 1;
    /* Binary: refused from the header's count (byte 80); ASCII: at the facet past it. */
    expect_limit(marey_stl_load_memory(bin, bsize, "fox.stl", &o, &a, NULL, &e), &e,
                 "limits.max_stl_triangles", "fox.stl", NULL, false);
    assert_int_equal(e.byte_offset, 80);
    expect_limit(marey_stl_load_memory(ascii, an, "fox_ascii.stl", &o, &a, NULL, &e), &e,
                 "limits.max_stl_triangles", "fox_ascii.stl", NULL, true);
    assert_int_equal(e.line, 2 + 7 * (tris - 1));
    assert_null(a);
    free(bin);
    free(ascii);
}

static void test_urdf_limits(void **state)
{
    (void)state;
    if (!have_shared()) MAREY_SKIP("no ../shared (its models, mocap and robots)");
    const char *ur5 = SHARED "/robots/ur5.urdf";
    marey_load_options o;
    memset(&o, 0, sizeof o);
    marey_urdf *u = NULL;
    marey_error e;
    memset(&e, 0, sizeof e);
    assert_int_equal(marey_urdf_load_file(ur5, &o, &u, &e), MAREY_OK);
    uint32_t links = u->link_count, joints = u->joint_count;
    marey_urdf_free(u);
    u = NULL;
    assert_true(links > 2 && joints > 2);
    o.limits.max_urdf_links = links;
    o.limits.max_urdf_joints = joints;
    assert_int_equal(marey_urdf_load_file(ur5, &o, &u, &e), MAREY_OK);
    marey_urdf_free(u);
    u = NULL;
    o.limits.max_urdf_links = links - 1;
    expect_limit(marey_urdf_load_file(ur5, &o, &u, &e), &e, "limits.max_urdf_links", "ur5.urdf", NULL, true);
    o.limits.max_urdf_links = 0;
    o.limits.max_urdf_joints = joints - 1;
    expect_limit(marey_urdf_load_file(ur5, &o, &u, &e), &e, "limits.max_urdf_joints", "ur5.urdf", NULL, true);
    /* The file's size: refused before it is read (file) or parsed (memory). */
    o.limits.max_urdf_joints = 0;
    o.limits.max_urdf_file_bytes = 100;
    expect_limit(marey_urdf_load_file(ur5, &o, &u, &e), &e, "limits.max_urdf_file_bytes", "ur5.urdf", NULL,
                 false);
    const char *tiny = "<robot name=\"r\"><link name=\"a\"/></robot>";
    o.limits.max_urdf_file_bytes = strlen(tiny) - 1;
    expect_limit(marey_urdf_load_memory(tiny, strlen(tiny), "tiny.urdf", &o, &u, &e), &e,
                 "limits.max_urdf_file_bytes", "tiny.urdf", NULL, false);
    o.limits.max_urdf_file_bytes = strlen(tiny);
    assert_int_equal(marey_urdf_load_memory(tiny, strlen(tiny), "tiny.urdf", &o, &u, &e), MAREY_OK);
    marey_urdf_free(u);
}

/* Every file of `dir` (and its subfolders) ending in one of `exts` loads with the
 * default limits; returns how many. */
static int load_all(const char *dir, const char *const *exts, int n_ext)
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    int count = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        if (de->d_name[0] == '.') continue;
        char path[2048];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        size_t nl = strlen(de->d_name);
        int which = -1;
        for (int k = 0; k < n_ext; k++) {
            size_t el = strlen(exts[k]);
            if (nl > el && strcmp(de->d_name + nl - el, exts[k]) == 0) which = k;
        }
        if (which < 0) {
            count += load_all(path, exts, n_ext); /* a folder (or another file: nothing) */
            continue;
        }
        marey_error e;
        memset(&e, 0, sizeof e);
        marey_result r;
        if (!strcmp(exts[which], ".bvh")) {
            marey_asset *a = NULL;
            r = marey_bvh_load_file(path, NULL, &a, &e);
            marey_asset_free(a);
        } else if (!strcmp(exts[which], ".urdf")) {
            marey_urdf *u = NULL;
            r = marey_urdf_load_file(path, NULL, &u, &e);
            marey_urdf_free(u);
        } else {
            marey_asset *a = NULL;
            r = marey_gltf_load_file(path, NULL, &a, &e);
            marey_asset_free(a);
        }
        if (r != MAREY_OK) fail_msg("%s does not load with the default limits: %s", path, e.message);
        count++;
    }
    closedir(d);
    return count;
}

static void test_defaults_load_everything(void **state)
{
    (void)state;
    if (!have_shared()) MAREY_SKIP("no ../shared (its models, mocap and robots)");
    static const char *const gltf[] = {".gltf", ".glb"}, *const bvh[] = {".bvh"}, *const urdf[] = {".urdf"};
    int models = load_all(SHARED "/models", gltf, 2);
    int mocap = load_all(SHARED "/mocap", bvh, 1);
    int robots = load_all(SHARED "/robots", urdf, 1);
    print_message("default limits: %d models, %d mocap clips, %d robots loaded\n", models, mocap, robots);
    assert_true(models >= 13 && mocap >= 5 && robots >= 4);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gltf_limits), cmocka_unit_test(test_bvh_limits),
        cmocka_unit_test(test_obj_limits),  cmocka_unit_test(test_stl_limits),
        cmocka_unit_test(test_urdf_limits), cmocka_unit_test(test_defaults_load_everything),
    };
    return marey_test_run(tests, NULL, NULL);
}
