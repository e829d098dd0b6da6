/* OBJ materials and the OBJ writer's node transforms: mtllib/usemtl with Kd, d, Tr and
 * map_Kd read from files written here (the texture's bytes kept as they are, shared
 * between materials), one primitive per material, missing and broken .mtl and texture
 * files as warnings; the writer placing each mesh where its node's world matrix puts it,
 * with normals by the inverse transpose and mirrored nodes keeping their winding. */
#include "test_common.h"

#include "marey/obj.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static char dir[4200];

static const char *path_in(const char *name)
{
    static char p[2][4400];
    static int k;
    k ^= 1;
    snprintf(p[k], sizeof p[k], "%s/%s", dir, name);
    return p[k];
}

static void write_file(const char *name, const void *data, size_t size)
{
    FILE *f = fopen(path_in(name), "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, size, f), size);
    fclose(f);
}

static void write_text(const char *name, const char *text)
{
    write_file(name, text, strlen(text));
}

/* Not a decodable image: the reader keeps the bytes and never decodes them. */
static const uint8_t fake_png[] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 1, 2, 3, 4, 5};

static int setup(void **state)
{
    (void)state;
    snprintf(dir, sizeof dir, "%s/obj_material", marey_test_tmpdir());
    mkdir(dir, 0777);
    char sub[4400];
    snprintf(sub, sizeof sub, "%s/tex", dir);
    mkdir(sub, 0777);
    write_file("tex/skin.png", fake_png, sizeof fake_png);
    return 0;
}

static marey_asset *load_file_ok(const char *name, marey_obj_info *info)
{
    marey_asset *a = NULL;
    marey_error err;
    marey_result r = marey_obj_load_file(path_in(name), NULL, &a, info, &err);
    if (r != MAREY_OK) {
        char buf[1024];
        fail_msg("load failed: %s", marey_error_format(&err, buf, sizeof buf));
    }
    return a;
}

static bool has_warning(const marey_asset *a, const char *text, uint32_t line)
{
    for (uint32_t i = 0; i < a->warning_count; i++)
        if (strstr(a->warnings[i].message, text) && a->warnings[i].line == line) return true;
    return false;
}

/* Two quads sharing an edge (v 2 and 3), one red and half transparent, one textured. */
static const char *two_quads =
    "mtllib two.mtl\n"
    "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\n"
    "vt 0 0\nvt 0.5 0\nvt 0.5 1\nvt 0 1\nvt 1 0\nvt 1 1\n"
    "usemtl red\nf 1/1 2/2 3/3 4/4\n"
    "usemtl skin\nf 2/2 5/5 6/6 3/3\n";

static const char *two_mtl =
    "# two materials and one nobody uses\n"
    "newmtl red\nKd 1 0 0\nd 0.5\nTr 0.9\n"
    "newmtl skin\nKa 0 0 0\nKd 0.8\nTr 0\nNs 10\nillum 2\nmap_Kd -s 1 1 1 -clamp on tex\\skin.png\n"
    "newmtl spare\nKd 0 0 1\nmap_Kd tex/skin.png\n";

static void test_materials_and_texture(void **state)
{
    (void)state;
    write_text("two.obj", two_quads);
    write_text("two.mtl", two_mtl);
    marey_obj_info info;
    marey_asset *a = load_file_ok("two.obj", &info);
    if (a->warning_count)
        fail_msg("%u warnings, the first: %s", a->warning_count, a->warnings[0].message);
    assert_int_equal(a->material_count, 3);
    const marey_material *red = &a->materials[0], *skin = &a->materials[1], *spare = &a->materials[2];
    assert_string_equal(red->name, "red");
    assert_string_equal(skin->name, "skin");
    /* Kd is the base colour factor; d the opacity (it wins over the Tr after it) */
    assert_near(red->base_color[0], 1, 0);
    assert_near(red->base_color[1], 0, 0);
    assert_near(red->base_color[3], 0.5, 0);
    assert_int_equal(red->alpha_mode, MAREY_ALPHA_BLEND);
    assert_int_equal(red->base_color_texture.texture, -1);
    /* one Kd value is grey; Tr 0 is opaque */
    for (int c = 0; c < 3; c++) assert_near(skin->base_color[c], 0.8, 1e-7);
    assert_near(skin->base_color[3], 1, 0);
    assert_int_equal(skin->alpha_mode, MAREY_ALPHA_OPAQUE);
    assert_near(skin->metallic, 0, 0);
    /* the texture: its bytes as the file holds them, one image shared by both materials
     * that name the file (the backslash of the first name read as a separator) */
    assert_int_equal(a->image_count, 1);
    assert_int_equal(a->texture_count, 1);
    assert_int_equal(skin->base_color_texture.texture, 0);
    assert_int_equal(spare->base_color_texture.texture, 0);
    assert_int_equal(skin->base_color_texture.texcoord, 0);
    assert_near(skin->base_color_texture.uv_scale[0], 1, 0);
    assert_false(skin->base_color_texture.has_transform);
    assert_int_equal(a->textures[0].source, 0);
    assert_int_equal(a->textures[0].sampler, -1);
    const marey_image *im = &a->images[0];
    assert_string_equal(im->uri, "tex/skin.png");
    assert_string_equal(im->mime_type, "image/png");
    assert_int_equal(im->size, sizeof fake_png);
    assert_memory_equal(im->data, fake_png, sizeof fake_png);

    /* one primitive per material, in order of first use */
    assert_int_equal(a->mesh_count, 1);
    const marey_mesh *m = &a->meshes[0];
    assert_int_equal(m->primitive_count, 2);
    const marey_primitive *p0 = &m->primitives[0], *p1 = &m->primitives[1];
    assert_int_equal(p0->material, 0);
    assert_int_equal(p1->material, 1);
    assert_int_equal(p0->vertex_count, 4);
    assert_int_equal(p0->index_count, 6);
    /* the second quad's vertices in file order: v 2, 3, 5, 6 */
    assert_int_equal(p1->vertex_count, 4);
    assert_int_equal(p1->index_count, 6);
    static const float p1_pos[12] = {1, 0, 0, 1, 1, 0, 2, 0, 0, 2, 1, 0};
    assert_memory_equal(p1->positions, p1_pos, sizeof p1_pos);
    /* the quad's corners 2 5 6 3 are the primitive's vertices 0 2 3 1 */
    static const uint32_t p1_idx[6] = {0, 2, 3, 0, 3, 1};
    assert_memory_equal(p1->indices, p1_idx, sizeof p1_idx);
    /* texture coordinates flipped to marey's v-down convention: vt 0.5 1 -> (0.5, 0) */
    assert_near(p1->texcoords[2], 0.5, 0);
    assert_near(p1->texcoords[3], 0.0, 0);
    assert_near(p0->texcoords[1], 1.0, 0);
    /* position_index covers both primitives */
    static const uint32_t pidx[8] = {0, 1, 2, 3, 1, 2, 4, 5};
    assert_int_equal(info.position_count, 6);
    assert_memory_equal(info.position_index, pidx, sizeof pidx);

    /* Written back with the position index: six v lines in file order, read back as the
     * same two quads (without their materials, which the writer leaves out: one
     * primitive over the six v lines). */
    marey_obj_write_options wo = {.position_index = info.position_index, .position_count = 6};
    marey_buffer out;
    marey_error err;
    assert_int_equal(marey_obj_write_memory(a, &wo, &out, &err), MAREY_OK);
    const char *text = (const char *)out.data;
    assert_non_null(strstr(text, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 2 1 0\ng "));
    /* vt written back as in the file (dyadic values flip exactly) */
    assert_non_null(strstr(text, "vt 0.5 1\n"));
    marey_asset *b = NULL;
    assert_int_equal(marey_obj_load_memory(text, out.size, "back.obj", NULL, &b, NULL, &err), MAREY_OK);
    assert_int_equal(b->meshes[0].primitive_count, 1);
    assert_int_equal(b->meshes[0].primitives[0].index_count, 12);
    assert_memory_equal(b->meshes[0].primitives[0].positions, p0->positions, 4 * 3 * sizeof(float));
    marey_asset_free(b);
    marey_buffer_free(&out);
    marey_asset_free(a);
}

/* A single material keeps the single primitive and the whole v list (a vertex no face
 * uses included). */
static void test_single_material(void **state)
{
    (void)state;
    write_text("one.mtl", "newmtl only\nKd 0.25 0.5 0.75\n");
    write_text("one.obj", "mtllib one.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 5 5 5\nusemtl only\nf 1 2 3\n");
    marey_asset *a = load_file_ok("one.obj", NULL);
    assert_int_equal(a->meshes[0].primitive_count, 1);
    assert_int_equal(a->meshes[0].primitives[0].vertex_count, 4);
    assert_int_equal(a->meshes[0].primitives[0].material, 0);
    assert_near(a->materials[0].base_color[2], 0.75, 0);
    assert_int_equal(a->image_count, 0);
    marey_asset_free(a);
    /* faces before the first usemtl have none: two primitives, -1 first */
    write_text("mixed.obj", "mtllib one.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nusemtl only\nf 3 2 1\n");
    a = load_file_ok("mixed.obj", NULL);
    assert_int_equal(a->meshes[0].primitive_count, 2);
    assert_int_equal(a->meshes[0].primitives[0].material, -1);
    assert_int_equal(a->meshes[0].primitives[1].material, 0);
    marey_asset_free(a);
}

static void test_missing_and_broken(void **state)
{
    (void)state;
    /* no .mtl file: a warning naming it; the faces have no material */
    write_text("nomtl.obj", "mtllib absent.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n");
    marey_asset *a = load_file_ok("nomtl.obj", NULL);
    assert_true(has_warning(a, "mtllib absent.mtl: cannot read", 1));
    assert_true(has_warning(a, "usemtl red: no such material", 0));
    assert_int_equal(a->material_count, 0);
    assert_int_equal(a->meshes[0].primitives[0].material, -1);
    marey_asset_free(a);

    /* a missing texture and bad statements: warnings naming the .mtl and its line; the
     * material keeps its colour */
    write_text("broken.mtl", "Kd 1 1 1\nnewmtl m\nKd 1 zero 0\nd\nKd 0 1 0\nmap_Kd gone.png\n");
    write_text("broken.obj", "mtllib broken.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl m\nf 1 2 3\n");
    a = load_file_ok("broken.obj", NULL);
    assert_true(has_warning(a, "Kd before any newmtl", 1));
    assert_true(has_warning(a, "bad Kd in material 'm'", 3));
    assert_true(has_warning(a, "bad d in material 'm'", 4));
    assert_true(has_warning(a, "map_Kd gone.png of material 'm': cannot read", 6));
    for (uint32_t i = 0; i < a->warning_count; i++)
        if (a->warnings[i].line) assert_non_null(strstr(a->warnings[i].path, "broken.mtl"));
    assert_int_equal(a->material_count, 1);
    assert_near(a->materials[0].base_color[1], 1, 0);
    assert_near(a->materials[0].base_color[0], 0, 0);
    assert_int_equal(a->materials[0].base_color_texture.texture, -1);
    assert_int_equal(a->image_count, 0);
    assert_int_equal(a->meshes[0].primitives[0].material, 0);
    marey_asset_free(a);

    /* a .mtl that is not text stops at its NUL byte with a warning */
    write_file("nul.mtl", "newmtl a\nKd 1 0 0\n\0garbage", 27);
    write_text("nul.obj", "mtllib nul.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n");
    a = load_file_ok("nul.obj", NULL);
    assert_true(has_warning(a, "NUL byte", 3));
    assert_int_equal(a->material_count, 1);
    marey_asset_free(a);
}

/* Many usemtl names (looked up by hash, so this stays linear): 1000 distinct ones used
 * three times each, none defined: 16 warnings naming them and one counting the rest. */
static void test_many_usemtl_names(void **state)
{
    (void)state;
    size_t cap = 200000, n = 0;
    char *text = malloc(cap);
    n += (size_t)snprintf(text + n, cap - n, "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
    for (int i = 0; i < 3000; i++)
        n += (size_t)snprintf(text + n, cap - n, "usemtl m%d\nf 1 2 3\n", i % 1000);
    marey_asset *a = NULL;
    marey_error err;
    assert_int_equal(marey_obj_load_memory(text, n, "many.obj", NULL, &a, NULL, &err), MAREY_OK);
    assert_int_equal(a->meshes[0].primitive_count, 1);
    assert_int_equal(a->meshes[0].primitives[0].index_count, 9000);
    assert_int_equal(a->warning_count, 17);
    assert_non_null(strstr(a->warnings[0].message, "usemtl m0: no such material"));
    assert_non_null(strstr(a->warnings[16].message, "984 more usemtl names"));
    marey_asset_free(a);
    free(text);
}

/* ---- the writer's node transforms ------------------------------------------------------- */

/* A triangle in a tilted plane (its normal (0, −1, 1)/√2), held by a child node
 * (rotation 90° about z, scale (2, 1, 1)) of a translated root, and by a mirrored root
 * (scale (−1, 1, 1)). */
static marey_asset *transformed_asset(void)
{
    marey_asset *a = marey_asset_create(NULL);
    marey_arena *ar = &a->arena;
    a->node_count = 3;
    a->nodes = marey_arena_array(ar, 3, sizeof *a->nodes);
    const int32_t parent[3] = {-1, 0, -1}, mesh[3] = {-1, 0, 0};
    for (int i = 0; i < 3; i++) {
        a->nodes[i].parent = parent[i];
        a->nodes[i].mesh = mesh[i];
        a->nodes[i].skin = -1;
        a->nodes[i].camera = -1;
        a->nodes[i].in_scene = true;
    }
    a->nodes[1].name = "child";
    marey_transform rest[3] = {marey_transform_identity(), marey_transform_identity(),
                               marey_transform_identity()};
    rest[0].translation = marey_vec3_make(1, 2, 3);
    rest[1].rotation = marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 1.57079633f);
    rest[1].scale = marey_vec3_make(2, 1, 1);
    rest[2].scale = marey_vec3_make(-1, 1, 1);
    assert_int_equal(marey_asset_build_skeleton(a, rest, NULL), MAREY_OK);
    static const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 1};
    const float s = 0.70710678f;
    static float nrm[9];
    for (int v = 0; v < 3; v++) nrm[3 * v] = 0, nrm[3 * v + 1] = -s, nrm[3 * v + 2] = s;
    a->mesh_count = 1;
    a->meshes = marey_arena_alloc(ar, sizeof *a->meshes);
    a->meshes[0].name = "tri";
    a->meshes[0].primitive_count = 1;
    marey_primitive *p = marey_arena_alloc(ar, sizeof *p);
    a->meshes[0].primitives = p;
    p->mode = MAREY_PRIMITIVE_TRIANGLES;
    p->vertex_count = 3;
    p->positions = (float *)pos;
    p->normals = nrm;
    p->material = -1;
    return a;
}

static marey_vec3 vec(const float *p)
{
    return marey_vec3_make(p[0], p[1], p[2]);
}

static void test_writer_applies_node_transforms(void **state)
{
    (void)state;
    marey_asset *a = transformed_asset();
    marey_buffer out;
    marey_error err;
    assert_int_equal(marey_obj_write_memory(a, NULL, &out, &err), MAREY_OK);
    const char *text = (const char *)out.data;
    assert_non_null(strstr(text, "# node transforms applied: positions and normals are in world space"));
    /* the mesh twice, once per node that holds it */
    assert_non_null(strstr(text, "o tri\n"));
    assert_non_null(strstr(strstr(text, "o tri\n") + 1, "o tri\n"));
    marey_asset *b = NULL;
    assert_int_equal(marey_obj_load_memory(text, out.size, "w.obj", NULL, &b, NULL, &err), MAREY_OK);
    const marey_primitive *p = &b->meshes[0].primitives[0];
    assert_int_equal(p->vertex_count, 6);
    assert_int_equal(p->index_count, 6);
    /* child: world = T(1,2,3) · Rz(90°) · S(2,1,1): (1,0,0) -> (2,0,0) -> (0,2,0) ->
     * (1,4,3); (0,1,1) -> (0,1,1) -> (−1,0,1) -> (0,2,4). 9 digits: float exact here
     * but for the rotation's cos(90°) ≈ −4.4e-8 (tolerance 1e-6). */
    assert_near(p->positions[0], 1, 1e-6);
    assert_near(p->positions[1], 2, 1e-6);
    assert_near(p->positions[2], 3, 1e-6);
    assert_near(p->positions[3], 1, 1e-6);
    assert_near(p->positions[4], 4, 1e-6);
    assert_near(p->positions[5], 3, 1e-6);
    assert_near(p->positions[6], 0, 1e-6);
    assert_near(p->positions[7], 2, 1e-6);
    assert_near(p->positions[8], 4, 1e-6);
    /* mirror: x negated */
    assert_near(p->positions[12], -1, 0);
    /* Both instances: the written normal is the unit normal of the written triangle, in
     * the winding the file gives it. This holds only with the inverse transpose (the
     * scale (2,1,1) tilts the plane) and with the mirrored copy's corners reversed.
     * Tolerance 1e-5: float positions and normals printed with 9 digits. */
    for (uint32_t t = 0; t < 2; t++) {
        const uint32_t *c = p->indices + 3 * t;
        marey_vec3 e1 = marey_vec3_sub(vec(p->positions + 3 * c[1]), vec(p->positions + 3 * c[0]));
        marey_vec3 e2 = marey_vec3_sub(vec(p->positions + 3 * c[2]), vec(p->positions + 3 * c[0]));
        marey_vec3 fn = marey_vec3_cross(e1, e2);
        fn = marey_vec3_scale(fn, 1.0f / marey_vec3_length(fn));
        for (int k = 0; k < 3; k++) {
            marey_vec3 n = vec(p->normals + 3 * c[k]);
            assert_near(marey_vec3_length(n), 1, 1e-5);
            assert_near(marey_vec3_dot(n, fn), 1, 1e-5);
        }
    }
    marey_asset_free(b);
    marey_buffer_free(&out);

    /* A skinned mesh's node transform is not applied (its joints place it). */
    a->skin_count = 1;
    a->skins = marey_arena_alloc(&a->arena, sizeof *a->skins);
    a->nodes[1].skin = 0;
    assert_int_equal(marey_obj_write_memory(a, NULL, &out, &err), MAREY_OK);
    text = (const char *)out.data;
    assert_non_null(strstr(text, "o tri\nv 0 0 0\nv 1 0 0\nv 0 1 1\n"));
    marey_buffer_free(&out);
    marey_asset_free(a);
}

/* A Z-up asset (URDF's convention) is written Y-up, the same turn the glTF writer and the
 * view make: Rx(−90°), (x, y, z) → (x, z, −y), after the node transforms, and on a mesh
 * written as stored too. The turn is a swap and a negation: exact. */
static void test_writer_turns_z_up(void **state)
{
    (void)state;
    marey_asset *a = transformed_asset();
    a->up_axis = MAREY_UP_Z;
    a->skin_count = 1; /* the child's instance as stored: the turn alone */
    a->skins = marey_arena_alloc(&a->arena, sizeof *a->skins);
    a->nodes[1].skin = 0;
    marey_buffer out;
    marey_error err;
    assert_int_equal(marey_obj_write_memory(a, NULL, &out, &err), MAREY_OK);
    const char *text = (const char *)out.data;
    assert_non_null(strstr(text, "# turned from Z up to Y up"));
    /* as stored: (0,0,0) (1,0,0) (0,1,1) -> (0,0,0) (1,0,0) (0,1,-1), printed without -0 */
    assert_non_null(strstr(text, "o tri\nv 0 0 0\nv 1 0 0\nv 0 1 -1\n"));
    marey_asset *b = NULL;
    assert_int_equal(marey_obj_load_memory(text, out.size, "w.obj", NULL, &b, NULL, &err), MAREY_OK);
    const float *x = b->meshes[0].primitives[0].positions, *n = b->meshes[0].primitives[0].normals;
    /* the normal (0, −s, s) turns to (0, s, s) */
    assert_near(n[0], 0, 0);
    assert_near(n[1], 0.70710678, 1e-7);
    assert_near(n[2], 0.70710678, 1e-7);
    /* the mirrored root, S(−1,1,1) then the turn: (1,0,0) -> (−1,0,0); (0,1,1) -> (0,1,−1),
     * corners reversed (the mirror), so the second triangle's vertices are 3..5 in some
     * order: look for each expected corner. */
    const float want[3][3] = {{0, 0, 0}, {-1, 0, 0}, {0, 1, -1}};
    for (int w = 0; w < 3; w++) {
        bool found = false;
        for (int v = 3; v < 6; v++)
            found |= x[3 * v] == want[w][0] && x[3 * v + 1] == want[w][1] && x[3 * v + 2] == want[w][2];
        assert_true(found);
    }
    marey_asset_free(b);
    marey_buffer_free(&out);
    /* Y up (the default) is written untouched */
    a->up_axis = MAREY_UP_Y;
    assert_int_equal(marey_obj_write_memory(a, NULL, &out, &err), MAREY_OK);
    assert_null(strstr((const char *)out.data, "turned from Z up"));
    assert_non_null(strstr((const char *)out.data, "o tri\nv 0 0 0\nv 1 0 0\nv 0 1 1\n"));
    marey_buffer_free(&out);
    marey_asset_free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_materials_and_texture),
        cmocka_unit_test(test_single_material),
        cmocka_unit_test(test_missing_and_broken),
        cmocka_unit_test(test_many_usemtl_names),
        cmocka_unit_test(test_writer_applies_node_transforms),
        cmocka_unit_test(test_writer_turns_z_up),
    };
    return marey_test_run(tests, setup, NULL);
}
