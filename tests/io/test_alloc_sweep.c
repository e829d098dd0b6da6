/* Allocation-failure sweeps of the loaders and writers (see tests/alloc_sweep.h): with
 * the N-th allocation failing, for every N the successful call makes, each call returns
 * MAREY_ERROR_OUT_OF_MEMORY, releases everything and leaves no output file. Inputs are
 * the small files of the fuzz corpus, so the whole program runs in well under a second.
 *
 * What the sweep cannot reach: giflib's and libpng's simplified reader's own state (they
 * take no memory functions). ASan (MAREY_SANITIZE) covers those for leaks. */
#include "test_common.h"

#include "alloc_sweep.h"

#include "marey/formats.h"
#include "marey/bvh.h"
#include "marey/curve.h"
#include "marey/deform.h"
#include "marey/image.h"
#include "marey/obj.h"
#include "marey/urdf.h"
#include "marey/weights.h"

#include <stdlib.h>
#include <string.h>

typedef struct input {
    char *data;
    size_t size;
    char path[1024];
} input;

/* A corpus file without its first byte where the fuzz target reads one as a selector
 * (every format but URDF), also copied to a file of its own for the file loaders. */
static void read_corpus(input *in, const char *name)
{
    char src[1024];
    snprintf(src, sizeof src, "%s/tests/fuzz/corpus/%s", MAREY_SOURCE_DIR, name);
    FILE *f = fopen(src, "rb");
    if (!f) fail_msg("cannot open %s", src);
    char *raw = malloc(1 << 16);
    size_t n = fread(raw, 1, 1 << 16, f);
    fclose(f);
    assert_true(n > 1 && n < (1 << 16));
    size_t skip = strstr(name, "urdf") ? 0 : 1;
    in->size = n - skip;
    in->data = malloc(in->size + 1);
    memcpy(in->data, raw + skip, in->size);
    in->data[in->size] = '\0';
    free(raw);
    const char *base = strrchr(name, '/');
    snprintf(in->path, sizeof in->path, "%s/sweep_in_%s", marey_test_tmpdir(), base ? base + 1 : name);
    f = fopen(in->path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(in->data, 1, in->size, f), in->size);
    fclose(f);
}

static void free_input(input *in)
{
    free(in->data);
    remove(in->path);
}

/* ---- loaders ------------------------------------------------------------------------------- */

static marey_result bvh_load(void *user, const marey_allocator *al, marey_error *err)
{
    input *in = (input *)user;
    marey_load_options o = {0};
    o.allocator = *al;
    marey_asset *a = NULL;
    marey_result r = marey_bvh_load_memory(in->data, in->size, "basic.bvh", &o, &a, err);
    marey_asset_free(a);
    return r;
}

static marey_result bvh_load_file(void *user, const marey_allocator *al, marey_error *err)
{
    input *in = (input *)user;
    marey_load_options o = {0};
    o.allocator = *al;
    marey_asset *a = NULL;
    marey_result r = marey_bvh_load_file(in->path, &o, &a, err);
    marey_asset_free(a);
    return r;
}

static marey_result obj_load(void *user, const marey_allocator *al, marey_error *err)
{
    input *in = (input *)user;
    marey_load_options o = {0};
    o.allocator = *al;
    marey_asset *a = NULL;
    marey_obj_info info;
    marey_result r = marey_obj_load_memory(in->data, in->size, "misc.obj", &o, &a, &info, err);
    marey_asset_free(a);
    return r;
}

static marey_result urdf_load(void *user, const marey_allocator *al, marey_error *err)
{
    input *in = (input *)user;
    marey_load_options o = {0};
    o.allocator = *al;
    marey_urdf *robot = NULL;
    marey_result r = marey_urdf_load_memory(in->data, in->size, "arm.urdf", &o, &robot, err);
    if (r == MAREY_OK) {
        /* The robot as an asset too: marey_asset_load_file's path for .urdf. */
        marey_asset *a = NULL;
        r = marey_urdf_to_asset(robot, &o, &a, err);
        marey_asset_free(a);
    }
    marey_urdf_free(robot);
    return r;
}

static marey_result curve_load(void *user, const marey_allocator *al, marey_error *err)
{
    input *in = (input *)user;
    marey_curve_set set;
    marey_result r = marey_curve_set_load_memory(in->data, in->size, "curve.json", al, &set, err);
    marey_curve_set_free(&set);
    return r;
}

static marey_result curve_load_file(void *user, const marey_allocator *al, marey_error *err)
{
    input *in = (input *)user;
    marey_curve_set set;
    marey_result r = marey_curve_set_load_file(in->path, al, &set, err);
    marey_curve_set_free(&set);
    return r;
}

static marey_result lattice_load(void *user, const marey_allocator *al, marey_error *err)
{
    input *in = (input *)user;
    marey_arena arena;
    marey_arena_init(&arena, al, 0);
    marey_lattice lat;
    marey_result r = marey_lattice_load_file(in->path, &arena, &lat, err);
    marey_arena_reset(&arena);
    return r;
}

static marey_result skeleton_load(void *user, const marey_allocator *al, marey_error *err)
{
    input *in = (input *)user;
    marey_load_options o = {0};
    o.allocator = *al;
    marey_asset *a = NULL;
    marey_result r = marey_skeleton_json_load_file(in->path, &o, &a, err);
    marey_asset_free(a);
    return r;
}

static void test_loaders(void **state)
{
    (void)state;
    input in;
    size_t n;
    read_corpus(&in, "bvh/basic.bvh");
    n = marey_test_alloc_sweep("BVH from memory", bvh_load, &in, NULL);
    assert_true(n >= 1); /* one arena block holds this small asset */
    n = marey_test_alloc_sweep("BVH from a file", bvh_load_file, &in, NULL);
    assert_true(n >= 2); /* the file's bytes, then the asset */
    free_input(&in);
    read_corpus(&in, "obj/misc");
    assert_true(marey_test_alloc_sweep("OBJ", obj_load, &in, NULL) >= 2);
    free_input(&in);
    read_corpus(&in, "urdf/arm.urdf");
    /* The XML reader's scratch comes from the allocator too: more than the arena's blocks. */
    assert_true(marey_test_alloc_sweep("URDF", urdf_load, &in, NULL) >= 5);
    free_input(&in);
    read_corpus(&in, "json/curve.json");
    assert_true(marey_test_alloc_sweep("curve JSON", curve_load, &in, NULL) >= 1);
    assert_true(marey_test_alloc_sweep("curve JSON file", curve_load_file, &in, NULL) >= 2);
    free_input(&in);
    read_corpus(&in, "json/lattice.json");
    assert_true(marey_test_alloc_sweep("lattice JSON", lattice_load, &in, NULL) >= 2);
    free_input(&in);
    read_corpus(&in, "json/skeleton.json");
    assert_true(marey_test_alloc_sweep("skeleton JSON", skeleton_load, &in, NULL) >= 2);
    free_input(&in);
}

/* ---- writers ---------------------------------------------------------------------------------- */

typedef struct write_job {
    const marey_asset *asset;
    const marey_lattice *lattice;
    const char *path;
    const uint8_t *rgba;
    uint32_t width, height;
} write_job;

static marey_result bvh_write(void *user, const marey_allocator *al, marey_error *err)
{
    write_job *j = (write_job *)user;
    marey_bvh_write_options o = {0};
    o.allocator = *al;
    marey_buffer text;
    marey_result r = marey_bvh_write_memory(j->asset, &o, &text, err);
    marey_buffer_free(&text);
    if (r == MAREY_OK) r = marey_bvh_write_file(j->asset, j->path, &o, err);
    return r;
}

static marey_result obj_write(void *user, const marey_allocator *al, marey_error *err)
{
    write_job *j = (write_job *)user;
    marey_obj_write_options o = {0};
    o.allocator = *al;
    marey_buffer text;
    marey_result r = marey_obj_write_memory(j->asset, &o, &text, err);
    marey_buffer_free(&text);
    if (r == MAREY_OK) r = marey_obj_write_file(j->asset, j->path, &o, err);
    return r;
}

static marey_result lattice_write(void *user, const marey_allocator *al, marey_error *err)
{
    write_job *j = (write_job *)user;
    marey_lattice_write_options o = {0};
    o.allocator = *al;
    return marey_lattice_write_file(j->lattice, j->path, &o, err);
}

static marey_result png_write(void *user, const marey_allocator *al, marey_error *err)
{
    write_job *j = (write_job *)user;
    marey_image_write_options o = {0};
    o.allocator = *al;
    return marey_image_write_png_with(j->path, j->rgba, j->width, j->height, &o, err);
}

static marey_result gif_write(void *user, const marey_allocator *al, marey_error *err)
{
    write_job *j = (write_job *)user;
    marey_image_write_options o = {0};
    o.allocator = *al;
    marey_video_writer *w = NULL;
    marey_result r = marey_video_open_with(j->path, MAREY_VIDEO_GIF, j->width, j->height, 10.0f,
                                           &o, &w, err);
    if (r) return r;
    for (int f = 0; f < 2 && r == MAREY_OK; f++) r = marey_video_add_frame(w, j->rgba, err);
    if (r) {
        marey_video_abort(w);
        return r;
    }
    return marey_video_close(w, err);
}

static void test_writers(void **state)
{
    (void)state;
    char path[1200];
    write_job j;
    memset(&j, 0, sizeof j);
    j.path = path;
    marey_error err = {0};

    input in;
    read_corpus(&in, "bvh/basic.bvh");
    marey_asset *a = NULL;
    assert_int_equal(marey_bvh_load_memory(in.data, in.size, "basic.bvh", NULL, &a, &err), MAREY_OK);
    free_input(&in);
    j.asset = a;
    snprintf(path, sizeof path, "%s/sweep.bvh", marey_test_tmpdir());
    assert_true(marey_test_alloc_sweep("BVH write", bvh_write, &j, path) >= 3);
    marey_asset_free(a);

    read_corpus(&in, "obj/misc");
    assert_int_equal(marey_obj_load_memory(in.data, in.size, "misc.obj", NULL, &a, NULL, &err), MAREY_OK);
    free_input(&in);
    j.asset = a;
    snprintf(path, sizeof path, "%s/sweep.obj", marey_test_tmpdir());
    assert_true(marey_test_alloc_sweep("OBJ write", obj_write, &j, path) >= 3);
    marey_asset_free(a);

    read_corpus(&in, "json/lattice.json");
    marey_arena arena;
    marey_arena_init(&arena, NULL, 0);
    marey_lattice lat;
    assert_int_equal(marey_lattice_load_memory(in.data, in.size, NULL, &arena, &lat, &err), MAREY_OK);
    free_input(&in);
    j.lattice = &lat;
    snprintf(path, sizeof path, "%s/sweep_lattice.json", marey_test_tmpdir());
    assert_true(marey_test_alloc_sweep("lattice write", lattice_write, &j, path) >= 2);
    marey_arena_reset(&arena);

    uint8_t rgba[8 * 6 * 4];
    for (size_t i = 0; i < sizeof rgba; i++) rgba[i] = (uint8_t)(i * 37);
    j.rgba = rgba;
    j.width = 8;
    j.height = 6;
    snprintf(path, sizeof path, "%s/sweep.png", marey_test_tmpdir());
    /* libpng's structs and zlib's state come from the allocator: several blocks. */
    assert_true(marey_test_alloc_sweep("PNG write", png_write, &j, path) >= 4);
    snprintf(path, sizeof path, "%s/sweep.gif", marey_test_tmpdir());
    assert_true(marey_test_alloc_sweep("GIF write", gif_write, &j, path) >= 4);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_loaders),
        cmocka_unit_test(test_writers),
    };
    return marey_test_run(tests, NULL, NULL);
}
