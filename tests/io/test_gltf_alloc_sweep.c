/* Allocation-failure sweeps of the glTF loader and writer: the N-th allocation fails, for
 * N = 1, 2, ... up to what a successful call needs. Every such call must return
 * MAREY_ERROR_OUT_OF_MEMORY, hand back every byte (the counting allocator also checks the
 * size given to each free) and leave no output file (tests/alloc_sweep.h).
 *
 * Inputs: the writer's fixture asset (a skinned quad, a morphed triangle, a clip with a
 * track of each interpolation), written as GLB and as embedded .gltf, so they always
 * exist; the fuzz corpus' seeds (a GLB with a skin, an animation, sparse morph targets with
 * an unknown extension, whose warning must be kept or fail as well; a textured quad with
 * images in a bufferView and in data: URIs; texture fallbacks and unreadable images, seven
 * warnings); a .gltf with an external .bin and one with an image file, for the paths of
 * reading a second file; the fixture with textures, written. The JSON tree comes from the
 * same allocator, so the sweep reaches every node the parser and the writer make. */
#include "test_common.h"

#include "alloc_sweep.h"
#include "gltf_write_fixtures.h"
#include "marey/gltf.h"

#include <stdio.h>
#include <string.h>

/* ---- loading ---------------------------------------------------------------------------- */

typedef struct load_case {
    const void *data; /* from memory when set, else from `path` */
    size_t size;
    const char *path;
    uint32_t want_warnings; /* warnings a successful load keeps */
} load_case;

static marey_result load_once(void *user, const marey_allocator *al, marey_error *err)
{
    const load_case *lc = (const load_case *)user;
    marey_load_options o;
    memset(&o, 0, sizeof o);
    o.allocator = *al;
    marey_asset *a = NULL;
    marey_result r = lc->data ? marey_gltf_load_memory(lc->data, lc->size, NULL, "sweep.gltf", &o,
                                                       &a, err)
                              : marey_gltf_load_file(lc->path, &o, &a, err);
    if (r == MAREY_OK) {
        assert_non_null(a);
        assert_int_equal(a->warning_count, lc->want_warnings);
        assert_true(a->node_count > 0);
    } else {
        assert_null(a);
    }
    marey_asset_free(a);
    return r;
}

/* The fixture asset written with the default allocator. */
static marey_buffer fixture_bytes(marey_gltf_container container)
{
    marey_asset *a = fx_skinned_asset();
    marey_gltf_write_options o;
    memset(&o, 0, sizeof o);
    o.container = container;
    marey_buffer out;
    marey_error err;
    memset(&err, 0, sizeof err);
    if (marey_gltf_write_memory(a, &o, &out, &err) != MAREY_OK)
        fail_msg("writing the fixture: %s: %s", err.path, err.message);
    marey_asset_free(a);
    return out;
}

static void test_load_memory(void **state)
{
    (void)state;
    marey_gltf_container kinds[2] = {MAREY_GLTF_CONTAINER_GLB, MAREY_GLTF_CONTAINER_EMBEDDED};
    for (int k = 0; k < 2; k++) {
        marey_buffer b = fixture_bytes(kinds[k]);
        load_case lc = {b.data, b.size, NULL, 0};
        size_t n = marey_test_alloc_sweep(k ? "load .gltf from memory" : "load .glb from memory",
                                          load_once, &lc, NULL);
        print_message("%s: %zu allocations swept\n", k ? "gltf" : "glb", n);
        /* The asset's arena takes 64 KiB blocks, so the GLB needs only one; the .gltf
         * decodes its data: URI on the side. */
        assert_true(n >= (size_t)(k ? 2 : 1));
        marey_buffer_free(&b);
    }
}

#ifdef MAREY_HAVE_WEBP
#define TEXTURE_FALLBACKS_WARNINGS 6
#else
#define TEXTURE_FALLBACKS_WARNINGS 7
#endif

static void test_load_corpus_files(void **state)
{
    (void)state;
    static const struct {
        const char *name;
        uint32_t warnings;
    } files[] = {{"skin.glb", 0},           {"animation.gltf", 0},       {"sparse_morph.gltf", 1},
                 {"textured_quad.glb", 2} /* data: URIs in a GLB */,
                 /* one warning fewer with libwebp: EXT_texture_webp is then read, not an
                  * unsupported extension */
                 {"texture_fallbacks.glb", TEXTURE_FALLBACKS_WARNINGS},
                 /* the lenient cases (tests/io/test_gltf_lenient.c): a percent-encoded
                  * buffer, repaired key times, data: URIs in a GLB, no POSITION */
                 {"lenient_data_percent.gltf", 0}, {"lenient_equal_times.gltf", 1},
                 {"lenient_glb_data_uri.glb", 2},  {"lenient_no_position.gltf", 1}};
    for (size_t i = 0; i < sizeof files / sizeof files[0]; i++) {
        char path[1024];
        snprintf(path, sizeof path, "%s/tests/fuzz/corpus/gltf/%s", MAREY_SOURCE_DIR,
                 files[i].name);
        load_case lc = {NULL, 0, path, files[i].warnings};
        marey_test_alloc_sweep(files[i].name, load_once, &lc, NULL);
    }
}

/* A triangle whose buffer is an external file beside the .gltf. */
static void test_load_external_buffer(void **state)
{
    (void)state;
    char gltf[512], bin[512];
    snprintf(gltf, sizeof gltf, "%s/sweep_external.gltf", marey_test_tmpdir());
    /* The file's name has a space, which the URI percent-encodes. */
    snprintf(bin, sizeof bin, "%s/sweep external.bin", marey_test_tmpdir());
    static const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    FILE *f = fopen(bin, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(pos, 1, sizeof pos, f), sizeof pos);
    fclose(f);
    f = fopen(gltf, "wb");
    assert_non_null(f);
    fputs("{\"asset\":{\"version\":\"2.0\"},\"buffers\":[{\"uri\":\"sweep%20external.bin\","
          "\"byteLength\":36}],\"bufferViews\":[{\"buffer\":0,\"byteLength\":36}],"
          "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\","
          "\"min\":[0,0,0],\"max\":[1,1,0]}],\"meshes\":[{\"primitives\":[{\"attributes\":"
          "{\"POSITION\":0}}]}],\"nodes\":[{\"mesh\":0}]}",
          f);
    fclose(f);
    load_case lc = {NULL, 0, gltf, 0};
    marey_test_alloc_sweep("load .gltf with an external buffer", load_once, &lc, NULL);
    /* An image file beside it, read and copied into the arena. */
    char img[512];
    snprintf(img, sizeof img, "%s/sweep image.png", marey_test_tmpdir());
    f = fopen(img, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite("\x89PNG\r\n\x1a\nbytes", 1, 13, f), 13);
    fclose(f);
    f = fopen(gltf, "wb");
    assert_non_null(f);
    fputs("{\"asset\":{\"version\":\"2.0\"},\"images\":[{\"uri\":\"sweep%20image.png\"}],"
          "\"textures\":[{\"source\":0}],\"nodes\":[{}]}",
          f);
    fclose(f);
    marey_test_alloc_sweep("load .gltf with an image file", load_once, &lc, NULL);
    remove(img);
    remove(gltf);
    remove(bin);
}

/* ---- writing ---------------------------------------------------------------------------- */

typedef struct write_case {
    const marey_asset *asset;
    marey_gltf_container container;
    const char *path; /* NULL: to memory */
} write_case;

static marey_result write_once(void *user, const marey_allocator *al, marey_error *err)
{
    const write_case *wc = (const write_case *)user;
    marey_gltf_write_options o;
    memset(&o, 0, sizeof o);
    o.container = wc->container;
    o.allocator = *al;
    marey_gltf_write_report report;
    o.report = &report;
    if (wc->path) return marey_gltf_write_file(wc->asset, wc->path, &o, err);
    marey_buffer out;
    marey_result r = marey_gltf_write_memory(wc->asset, &o, &out, err);
    if (r == MAREY_OK) {
        assert_non_null(out.data);
        assert_true(out.size > 0);
    } else {
        assert_null(out.data);
    }
    marey_buffer_free(&out);
    return r;
}

static void test_write(void **state)
{
    (void)state;
    marey_asset *a = fx_skinned_asset(), *t = fx_skinned_asset();
    fx_add_textures(t);
    char glb[512], gltf[512];
    snprintf(glb, sizeof glb, "%s/sweep.glb", marey_test_tmpdir());
    snprintf(gltf, sizeof gltf, "%s/sweep.gltf", marey_test_tmpdir());
    const struct {
        const char *what;
        write_case wc;
    } cases[] = {
        {"write .glb to memory", {a, MAREY_GLTF_CONTAINER_GLB, NULL}},
        {"write .gltf to memory", {a, MAREY_GLTF_CONTAINER_EMBEDDED, NULL}},
        {"write .glb to a file", {a, MAREY_GLTF_CONTAINER_AUTO, glb}},
        {"write .gltf to a file", {a, MAREY_GLTF_CONTAINER_AUTO, gltf}},
        {"write textures .glb to memory", {t, MAREY_GLTF_CONTAINER_GLB, NULL}},
        {"write textures .gltf to a file", {t, MAREY_GLTF_CONTAINER_AUTO, gltf}},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        size_t n = marey_test_alloc_sweep(cases[i].what, write_once, (void *)&cases[i].wc,
                                          cases[i].wc.path);
        print_message("%s: %zu allocations swept\n", cases[i].what, n);
        assert_true(n >= 10);
    }
    marey_asset_free(t);
    marey_asset_free(a);
}

/* A real model (skin, animation, 1728 vertices): the arena needs several blocks, and the
 * writer many more scratch arrays. */
static void test_fox(void **state)
{
    (void)state;
    const char *path;
    MAREY_REQUIRE_SHARED("models/Fox/Fox.glb", path);
    load_case lc = {NULL, 0, path, 0};
    size_t n = marey_test_alloc_sweep("load Fox.glb", load_once, &lc, NULL);
    print_message("load Fox.glb: %zu allocations swept\n", n);
    assert_true(n >= 3);
    marey_asset *a = NULL;
    marey_error err;
    memset(&err, 0, sizeof err);
    assert_int_equal(marey_gltf_load_file(path, NULL, &a, &err), MAREY_OK);
    write_case wc = {a, MAREY_GLTF_CONTAINER_GLB, NULL};
    n = marey_test_alloc_sweep("write Fox.glb to memory", write_once, &wc, NULL);
    print_message("write Fox.glb: %zu allocations swept\n", n);
    marey_asset_free(a);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_load_memory),
        cmocka_unit_test(test_load_corpus_files),
        cmocka_unit_test(test_load_external_buffer),
        cmocka_unit_test(test_write),
        cmocka_unit_test(test_fox),
    };
    return marey_test_run(tests, NULL, NULL);
}
