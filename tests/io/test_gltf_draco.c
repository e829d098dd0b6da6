/* The Draco shim (src/io/gltf_draco.h): streams made by libdraco's own encoder
 * (test_gltf_draco.cpp) decoded through the shim and compared with what was encoded, and
 * every kind of bad stream (corrupt, truncated, lying counts, a point cloud, a missing or
 * mismatched attribute) a named status, never a crash; then the glTF loader on GLBs made
 * here around such streams (skin attributes from the stream, a morph target as plain
 * data, and its errors). */
#include "test_common.h"

#ifdef MAREYT_HAVE_DRACO_ENCODER
#include "gltf_draco.h"
#include "marey/gltf.h"
#include "test_gltf_draco.h"

#include <stdlib.h>
#include <string.h>

/* A (G+1) × (G+1) grid in [0, 1]², lifted in z, two triangles a cell, with joints and
 * weights that differ from vertex to vertex. */
#define G 8
#define NV ((G + 1) * (G + 1))
#define NI (G * G * 6)
static float positions[NV * 3];
static uint16_t joints[NV * 4];
static float weights[NV * 4];
static uint8_t weights_u8[NV * 4];
static uint32_t indices[NI];

static int make_grid(void **state)
{
    (void)state;
    for (int j = 0; j <= G; j++)
        for (int i = 0; i <= G; i++) {
            int v = j * (G + 1) + i;
            positions[3 * v] = (float)i / G;
            positions[3 * v + 1] = (float)j / G;
            positions[3 * v + 2] = 0.1f * sinf(3.0f * (float)i / G) * cosf(2.0f * (float)j / G);
            for (int k = 0; k < 4; k++) joints[4 * v + k] = (uint16_t)((v * 7 + k * 300) % 1000);
            float w0 = (float)i / G, w1 = 1.0f - w0;
            weights[4 * v] = 0.5f * w0, weights[4 * v + 1] = 0.5f * w1;
            weights[4 * v + 2] = 0.25f, weights[4 * v + 3] = 0.25f;
            for (int k = 0; k < 4; k++) weights_u8[4 * v + k] = (uint8_t)((v * 13 + k * 50) % 256);
        }
    int n = 0;
    for (int j = 0; j < G; j++)
        for (int i = 0; i < G; i++) {
            uint32_t a = (uint32_t)(j * (G + 1) + i), b = a + 1, c = a + G + 1, d = c + 1;
            uint32_t t[6] = {a, b, d, a, d, c};
            memcpy(indices + n, t, sizeof t);
            n += 6;
        }
    return 0;
}

static mareyt_draco_input grid_input(bool edgebreaker, int bits)
{
    mareyt_draco_input in = {positions, joints, weights, weights_u8, NV, indices, NI,
                             edgebreaker, bits, false, false};
    return in;
}

static mareyt_draco_output encode(const mareyt_draco_input *in)
{
    mareyt_draco_output out;
    assert_int_equal(mareyt_draco_encode(in, &out), 0);
    assert_non_null(out.data);
    return out;
}

static const mareyi_draco_accessor FLOAT = {5126, false};

/* Sequential encoding without quantisation keeps points and faces as they were: the
 * decoded arrays equal the encoded ones exactly, integers and floats alike. */
static void test_sequential_lossless(void **state)
{
    (void)state;
    mareyt_draco_input in = grid_input(false, 0);
    mareyt_draco_output enc = encode(&in);
    char msg[MAREYI_DRACO_MESSAGE_MAX];
    mareyi_draco_header h;
    assert_int_equal(mareyi_draco_read_header(enc.data, enc.size, &h, msg), MAREYI_DRACO_OK);
    assert_int_equal(h.method, 0);
    assert_int_equal(h.faces, NI / 3);
    assert_int_equal(h.points, NV);
    mareyi_draco_mesh *m = NULL;
    assert_int_equal(mareyi_draco_decode(enc.data, enc.size, 1 << 20, &m, msg), MAREYI_DRACO_OK);
    assert_int_equal(mareyi_draco_point_count(m), NV);
    assert_int_equal(mareyi_draco_face_count(m), NI / 3);
    uint32_t idx[NI];
    mareyi_draco_indices(m, idx);
    assert_memory_equal(idx, indices, sizeof idx);
    float p[NV * 3], j[NV * 4], w[NV * 4], wu[NV * 4];
    assert_int_equal(mareyi_draco_attribute_components(m, (uint32_t)enc.position_id), 3);
    assert_int_equal(mareyi_draco_read(m, (uint32_t)enc.position_id, 3, FLOAT, p, msg), MAREYI_DRACO_OK);
    assert_memory_equal(p, positions, sizeof p);
    assert_int_equal(mareyi_draco_read(m, (uint32_t)enc.joints_id, 4,
                                       (mareyi_draco_accessor){5123, false}, j, msg),
                     MAREYI_DRACO_OK);
    assert_int_equal(mareyi_draco_read(m, (uint32_t)enc.weights_id, 4, FLOAT, w, msg), MAREYI_DRACO_OK);
    /* The normalised UNSIGNED_BYTE weights are the raw bytes / 255 (glTF §3.11), whatever
     * the stream's own normalisation flag would make of them. */
    assert_int_equal(mareyi_draco_read(m, (uint32_t)enc.weights_u8_id, 4,
                                       (mareyi_draco_accessor){5121, true}, wu, msg),
                     MAREYI_DRACO_OK);
    for (int k = 0; k < NV * 4; k++) {
        assert_float_equal(j[k], joints[k], 0);
        assert_float_equal(w[k], weights[k], 0);
        assert_float_equal(wu[k], weights_u8[k] / 255.0f, 0);
    }
    mareyi_draco_free(m);
    free(enc.data);
}

/* Edgebreaker reorders the points and 14-bit quantisation moves positions by at most half
 * a step of the bounding cube's side (1 here): 0.5 / (2^14 - 1) = 3.1e-5 per coordinate.
 * Each decoded point is matched to the grid vertex it came from (the grid's spacing,
 * 1/8, is far above that bound, so the nearest vertex is the one), its joints and weights
 * must be that vertex's exactly, and the decoded triangles, mapped back, must be the
 * encoded ones (as sets, each possibly rotated). */
static void test_edgebreaker_quantised(void **state)
{
    (void)state;
    mareyt_draco_input in = grid_input(true, 14);
    mareyt_draco_output enc = encode(&in);
    char msg[MAREYI_DRACO_MESSAGE_MAX];
    mareyi_draco_mesh *m = NULL;
    assert_int_equal(mareyi_draco_decode(enc.data, enc.size, 0, &m, msg), MAREYI_DRACO_OK);
    uint32_t n = mareyi_draco_point_count(m);
    assert_int_equal(n, NV);
    assert_int_equal(mareyi_draco_face_count(m), NI / 3);
    float p[NV * 3], j[NV * 4], w[NV * 4];
    assert_int_equal(mareyi_draco_read(m, (uint32_t)enc.position_id, 3, FLOAT, p, msg), MAREYI_DRACO_OK);
    assert_int_equal(mareyi_draco_read(m, (uint32_t)enc.joints_id, 4,
                                       (mareyi_draco_accessor){5123, false}, j, msg),
                     MAREYI_DRACO_OK);
    assert_int_equal(mareyi_draco_read(m, (uint32_t)enc.weights_id, 4, FLOAT, w, msg), MAREYI_DRACO_OK);
    const float bound = 0.5f / 16383.0f + 1e-6f; /* + float rounding of the dequantisation */
    uint32_t orig[NV];
    for (uint32_t v = 0; v < n; v++) {
        uint32_t best = 0;
        float bd = INFINITY;
        for (uint32_t o = 0; o < NV; o++) {
            float dx = p[3 * v] - positions[3 * o], dy = p[3 * v + 1] - positions[3 * o + 1],
                  dz = p[3 * v + 2] - positions[3 * o + 2];
            float d = fmaxf(fabsf(dx), fmaxf(fabsf(dy), fabsf(dz)));
            if (d < bd) bd = d, best = o;
        }
        assert_true(bd <= bound);
        orig[v] = best;
        for (int k = 0; k < 4; k++) {
            assert_float_equal(j[4 * v + k], joints[4 * best + k], 0);
            assert_float_equal(w[4 * v + k], weights[4 * best + k], 0);
        }
    }
    uint32_t idx[NI];
    mareyi_draco_indices(m, idx);
    for (int f = 0; f < NI / 3; f++) {
        uint32_t a = orig[idx[3 * f]], b = orig[idx[3 * f + 1]], c = orig[idx[3 * f + 2]];
        bool found = false;
        for (int g = 0; g < NI / 3 && !found; g++)
            for (int r = 0; r < 3 && !found; r++)
                found = indices[3 * g + r] == a && indices[3 * g + (r + 1) % 3] == b &&
                        indices[3 * g + (r + 2) % 3] == c;
        assert_true(found);
    }
    mareyi_draco_free(m);
    free(enc.data);
}

/* Metadata before the connectivity is stepped over by the header reader. */
static void test_metadata(void **state)
{
    (void)state;
    for (int eb = 0; eb < 2; eb++) {
        mareyt_draco_input in = grid_input(eb, 14);
        in.metadata = true;
        mareyt_draco_output enc = encode(&in);
        char msg[MAREYI_DRACO_MESSAGE_MAX];
        mareyi_draco_header h;
        assert_int_equal(mareyi_draco_read_header(enc.data, enc.size, &h, msg), MAREYI_DRACO_OK);
        assert_int_equal(h.faces, NI / 3);
        mareyi_draco_mesh *m = NULL;
        assert_int_equal(mareyi_draco_decode(enc.data, enc.size, 1 << 20, &m, msg), MAREYI_DRACO_OK);
        assert_int_equal(mareyi_draco_face_count(m), NI / 3);
        mareyi_draco_free(m);
        free(enc.data);
    }
}

/* Writes a varint (Draco's: 7 bits a byte, low group first) at p; returns its length. */
static size_t put_varint(uint8_t *p, uint32_t v)
{
    size_t n = 0;
    do {
        p[n] = (uint8_t)(v & 0x7f);
        v >>= 7;
        if (v) p[n] |= 0x80;
        n++;
    } while (v);
    return n;
}

static size_t get_varint(const uint8_t *p, uint32_t *v)
{
    size_t n = 0;
    *v = 0;
    do {
        *v |= (uint32_t)(p[n] & 0x7f) << (7 * n);
    } while (p[n++] & 0x80);
    return n;
}

/* A sequential stream with its point count replaced by `points`. */
static uint8_t *with_points(const mareyt_draco_output *enc, uint32_t points, size_t *size)
{
    uint32_t faces, old;
    size_t a = get_varint(enc->data + 11, &faces);
    size_t b = get_varint(enc->data + 11 + a, &old);
    uint8_t *s = (uint8_t *)malloc(enc->size + 8);
    assert_non_null(s);
    memcpy(s, enc->data, 11 + a);
    size_t nb = put_varint(s + 11 + a, points);
    memcpy(s + 11 + a + nb, enc->data + 11 + a + b, enc->size - 11 - a - b);
    *size = enc->size - b + nb;
    return s;
}

/* A stream that claims more points than it holds: a few more, and the decoder runs out
 * of attribute data (corrupt); four billion, and the claim alone is over the memory
 * budget, refused before libdraco allocates for it. */
static void test_more_points_than_held(void **state)
{
    (void)state;
    mareyt_draco_input in = grid_input(false, 14);
    mareyt_draco_output enc = encode(&in);
    char msg[MAREYI_DRACO_MESSAGE_MAX];
    mareyi_draco_mesh *m = NULL;
    size_t size;
    uint8_t *s = with_points(&enc, NV + 1000, &size);
    mareyi_draco_status st = mareyi_draco_decode(s, size, 1 << 20, &m, msg);
    assert_int_equal(st, MAREYI_DRACO_CORRUPT);
    assert_null(m);
    assert_non_null(strstr(msg, "libdraco"));
    free(s);
    s = with_points(&enc, 0xfffffff0u, &size);
    assert_int_equal(mareyi_draco_decode(s, size, (uint64_t)1 << 30, &m, msg), MAREYI_DRACO_LIMIT);
    assert_null(m);
    assert_non_null(strstr(msg, "4294967280 points"));
    free(s);
    free(enc.data);
}

/* Every prefix of a stream fails with a status (never a crash), and the ones cut inside
 * the header or the counts say they are truncated. */
static void test_truncated(void **state)
{
    (void)state;
    for (int eb = 0; eb < 2; eb++) {
        mareyt_draco_input in = grid_input(eb, 14);
        mareyt_draco_output enc = encode(&in);
        char msg[MAREYI_DRACO_MESSAGE_MAX];
        for (size_t len = 0; len < enc.size; len++) {
            /* A copy of exactly `len` bytes, so the sanitizers catch any read past it. */
            uint8_t *cut = (uint8_t *)malloc(len ? len : 1);
            assert_non_null(cut);
            memcpy(cut, enc.data, len);
            mareyi_draco_mesh *m = NULL;
            mareyi_draco_status st = mareyi_draco_decode(cut, len, 1 << 24, &m, msg);
            if (st == MAREYI_DRACO_OK) {
                /* libdraco may accept a stream cut in its last attribute's padding;
                 * then the mesh must still be whole. */
                assert_int_equal(mareyi_draco_face_count(m), NI / 3);
                mareyi_draco_free(m);
            } else {
                assert_null(m);
                assert_true(msg[0] != '\0');
                if (len < 14) assert_int_equal(st, MAREYI_DRACO_TRUNCATED);
            }
            free(cut);
        }
        free(enc.data);
    }
}

/* Flipped bytes anywhere: a status or a mesh whose arrays can be read in full, never a
 * crash or a read out of bounds. */
static void test_corrupt(void **state)
{
    (void)state;
    mareyt_draco_input in = grid_input(true, 14);
    mareyt_draco_output enc = encode(&in);
    char msg[MAREYI_DRACO_MESSAGE_MAX];
    uint8_t *s = (uint8_t *)malloc(enc.size);
    assert_non_null(s);
    memcpy(s, enc.data, enc.size);
    s[0] = 'X';
    mareyi_draco_mesh *m = NULL;
    assert_int_equal(mareyi_draco_decode(s, enc.size, 0, &m, msg), MAREYI_DRACO_CORRUPT);
    assert_non_null(strstr(msg, "DRACO"));
    for (size_t at = 5; at < enc.size; at++)
        for (int bit = 0; bit < 8; bit += 3) {
            memcpy(s, enc.data, enc.size);
            s[at] ^= (uint8_t)(1u << bit);
            m = NULL;
            if (mareyi_draco_decode(s, enc.size, 1 << 24, &m, msg) != MAREYI_DRACO_OK) continue;
            uint32_t n = mareyi_draco_point_count(m), f = mareyi_draco_face_count(m);
            uint32_t *idx = (uint32_t *)malloc(3 * (size_t)f * sizeof *idx + 4);
            float *p = (float *)malloc((size_t)n * 4 * sizeof *p + 4);
            assert_true(idx && p);
            mareyi_draco_indices(m, idx);
            for (uint32_t k = 0; k < 3 * f; k++) assert_true(idx[k] < n);
            (void)mareyi_draco_read(m, (uint32_t)enc.position_id, 3, FLOAT, p, msg);
            free(idx);
            free(p);
            mareyi_draco_free(m);
        }
    free(s);
    free(enc.data);
}

/* A point cloud, an unknown version, a missing attribute and a wrong component count. */
static void test_refusals(void **state)
{
    (void)state;
    char msg[MAREYI_DRACO_MESSAGE_MAX];
    mareyi_draco_mesh *m = NULL;
    mareyt_draco_input in = grid_input(false, 0);
    in.point_cloud = true;
    mareyt_draco_output enc = encode(&in);
    assert_int_equal(mareyi_draco_decode(enc.data, enc.size, 0, &m, msg), MAREYI_DRACO_UNSUPPORTED);
    assert_non_null(strstr(msg, "point cloud"));
    free(enc.data);

    in = grid_input(false, 0);
    enc = encode(&in);
    enc.data[5] = 9; /* bitstream 9.x */
    assert_int_equal(mareyi_draco_decode(enc.data, enc.size, 0, &m, msg), MAREYI_DRACO_UNSUPPORTED);
    assert_non_null(strstr(msg, "version 9."));
    enc.data[5] = 2;
    assert_int_equal(mareyi_draco_decode(enc.data, enc.size, 0, &m, msg), MAREYI_DRACO_OK);
    float p[NV * 4];
    assert_int_equal(mareyi_draco_attribute_components(m, 77), 0);
    assert_int_equal(mareyi_draco_read(m, 77, 3, FLOAT, p, msg), MAREYI_DRACO_NO_ATTRIBUTE);
    assert_non_null(strstr(msg, "id 77"));
    assert_int_equal(mareyi_draco_read(m, (uint32_t)enc.position_id, 4, FLOAT, p, msg),
                     MAREYI_DRACO_BAD_ATTRIBUTE);
    assert_non_null(strstr(msg, "3 components"));
    mareyi_draco_free(m);
    free(enc.data);
    assert_int_equal(mareyi_draco_decode((const uint8_t *)"DRA", 3, 0, &m, msg), MAREYI_DRACO_TRUNCATED);
    assert_int_equal(mareyi_draco_decode(NULL, 0, 0, &m, msg), MAREYI_DRACO_TRUNCATED);
}


/* ---- the glTF loader on Draco primitives ------------------------------------------------ */

/* A GLB in memory: `json` and a BIN chunk of the Draco stream, then one morph target's
 * positions (NV × VEC3 floats, in the encoded vertex order). */
static float target_deltas[NV * 3];

static uint8_t *glb(const char *json, const uint8_t *stream, size_t stream_size, size_t *size)
{
    marey_test_bytes bin[2] = {{stream, stream_size}, {target_deltas, sizeof target_deltas}};
    return marey_test_glb(json, bin, 2, size);
}

/* The glTF of a Draco primitive (POSITION, JOINTS_0, WEIGHTS_0 in the stream, one morph
 * target as plain data). `counts` is the attribute accessors' count, `mode` the
 * primitive's, `stream_length` the Draco bufferView's byteLength. */
static char *gltf_json(const mareyt_draco_output *enc, size_t stream_length, uint32_t counts,
                       int mode, int position_id)
{
    char *j = (char *)malloc(4096);
    assert_non_null(j);
    size_t s4 = (enc->size + 3) & ~(size_t)3;
    snprintf(j, 4096,
             "{\"asset\":{\"version\":\"2.0\"},"
             "\"extensionsUsed\":[\"KHR_draco_mesh_compression\"],"
             "\"extensionsRequired\":[\"KHR_draco_mesh_compression\"],"
             "\"buffers\":[{\"byteLength\":%zu}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteLength\":%zu},"
             "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu}],"
             "\"accessors\":[{\"componentType\":5125,\"count\":%d,\"type\":\"SCALAR\"},"
             "{\"componentType\":5126,\"count\":%u,\"type\":\"VEC3\"},"
             "{\"componentType\":5123,\"count\":%u,\"type\":\"VEC4\"},"
             "{\"componentType\":5126,\"count\":%u,\"type\":\"VEC4\"},"
             "{\"bufferView\":1,\"componentType\":5126,\"count\":%u,\"type\":\"VEC3\"}],"
             "\"meshes\":[{\"primitives\":[{\"mode\":%d,\"indices\":0,"
             "\"attributes\":{\"POSITION\":1,\"JOINTS_0\":2,\"WEIGHTS_0\":3},"
             "\"targets\":[{\"POSITION\":4}],"
             "\"extensions\":{\"KHR_draco_mesh_compression\":{\"bufferView\":0,"
             "\"attributes\":{\"POSITION\":%d,\"JOINTS_0\":%d,\"WEIGHTS_0\":%d}}}}]}],"
             "\"nodes\":[{\"mesh\":0}]}",
             s4 + sizeof target_deltas, stream_length, s4, sizeof target_deltas, NI, counts,
             counts, counts, counts, mode, position_id, enc->joints_id, enc->weights_id);
    return j;
}

static marey_result load(const mareyt_draco_output *enc, size_t stream_length, uint32_t counts,
                         int mode, int position_id, const marey_load_options *o,
                         marey_asset **a, marey_error *e)
{
    char *j = gltf_json(enc, stream_length, counts, mode, position_id);
    size_t size;
    uint8_t *g = glb(j, enc->data, enc->size, &size);
    marey_result r = marey_gltf_load_memory(g, size, NULL, "draco.glb", o, a, e);
    free(g);
    free(j);
    return r;
}

/* Sequential, lossless: the loaded primitive is the encoded mesh exactly, its joints and
 * weights from the stream's generic attributes, its morph target from plain data. */
static void test_load_sequential(void **state)
{
    (void)state;
    for (int k = 0; k < NV * 3; k++) target_deltas[k] = 0.01f * (float)(k % 7);
    mareyt_draco_input in = grid_input(false, 0);
    in.weights_u8 = NULL;
    mareyt_draco_output enc = encode(&in);
    marey_asset *a = NULL;
    marey_error e = {0};
    assert_int_equal(load(&enc, enc.size, NV, 4, enc.position_id, NULL, &a, &e), MAREY_OK);
    const marey_primitive *p = &a->meshes[0].primitives[0];
    assert_int_equal(p->vertex_count, NV);
    assert_int_equal(p->index_count, NI);
    assert_int_equal(p->mode, MAREY_PRIMITIVE_TRIANGLES);
    assert_memory_equal(p->positions, positions, sizeof positions);
    assert_memory_equal(p->indices, indices, sizeof indices);
    assert_int_equal(p->influence_count, 4);
    for (int k = 0; k < NV * 4; k++) {
        assert_int_equal(p->joints[k], joints[k]);
        assert_float_equal(p->weights[k], weights[k], 0);
    }
    assert_int_equal(p->target_count, 1);
    assert_memory_equal(p->targets[0].positions, target_deltas, sizeof target_deltas);
    marey_asset_free(a);
    free(enc.data);
}

/* Edgebreaker reorders the vertices: every loaded vertex keeps its own joints and weights
 * (matched to the grid vertex its position is nearest, as in test_edgebreaker_quantised),
 * and the triangles index the loaded vertices. */
static void test_load_edgebreaker(void **state)
{
    (void)state;
    mareyt_draco_input in = grid_input(true, 14);
    in.weights_u8 = NULL;
    mareyt_draco_output enc = encode(&in);
    marey_asset *a = NULL;
    marey_error e = {0};
    assert_int_equal(load(&enc, enc.size, NV, 5, enc.position_id, NULL, &a, &e), MAREY_OK);
    const marey_primitive *p = &a->meshes[0].primitives[0];
    assert_int_equal(p->mode, MAREY_PRIMITIVE_TRIANGLES); /* a strip decodes to a list */
    for (uint32_t v = 0; v < p->vertex_count; v++) {
        uint32_t best = 0;
        float bd = INFINITY;
        for (uint32_t o = 0; o < NV; o++) {
            float d = fabsf(p->positions[3 * v] - positions[3 * o]) +
                      fabsf(p->positions[3 * v + 1] - positions[3 * o + 1]) +
                      fabsf(p->positions[3 * v + 2] - positions[3 * o + 2]);
            if (d < bd) bd = d, best = o;
        }
        for (int k = 0; k < 4; k++) assert_int_equal(p->joints[4 * v + k], joints[4 * best + k]);
    }
    for (uint32_t i = 0; i < p->index_count; i++) assert_true(p->indices[i] < p->vertex_count);
    marey_asset_free(a);
    free(enc.data);
}

/* What the loader refuses, each naming its JSON path: accessors whose count differs from
 * the decoded points, an attribute id the stream lacks, a mode the extension does not
 * allow, a cut stream, and a stream claiming more points than the memory limit allows. */
static void test_load_errors(void **state)
{
    (void)state;
    mareyt_draco_input in = grid_input(false, 14);
    in.weights_u8 = NULL;
    mareyt_draco_output enc = encode(&in);
    marey_asset *a = NULL;
    marey_error e = {0};
    assert_int_equal(load(&enc, enc.size, NV + 1, 4, enc.position_id, NULL, &a, &e),
                     MAREY_ERROR_INVALID_DATA);
    assert_string_equal(e.path, "meshes[0].primitives[0].attributes.POSITION");
    assert_non_null(strstr(e.message, "decodes 81 points"));
    assert_int_equal(load(&enc, enc.size, NV, 4, 9, NULL, &a, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "no attribute with id 9"));
    assert_int_equal(load(&enc, enc.size, NV, 0, enc.position_id, NULL, &a, &e),
                     MAREY_ERROR_INVALID_DATA);
    assert_string_equal(e.path, "meshes[0].primitives[0].mode");
    assert_int_equal(load(&enc, enc.size / 2, NV, 4, enc.position_id, NULL, &a, &e),
                     MAREY_ERROR_INVALID_DATA);
    assert_string_equal(e.path, "meshes[0].primitives[0].extensions.KHR_draco_mesh_compression.bufferView");
    assert_non_null(strstr(e.message, "Draco: corrupt stream"));
    size_t size;
    uint8_t *s = with_points(&enc, 0x0fffffffu, &size);
    mareyt_draco_output lie = enc;
    lie.data = s;
    lie.size = size;
    marey_load_options o = {.memory_limit = (size_t)64 << 20};
    assert_int_equal(load(&lie, lie.size, NV, 4, enc.position_id, &o, &a, &e), MAREY_ERROR_LIMIT);
    assert_non_null(strstr(e.message, "268435455 points"));
    assert_null(a);
    free(s);
    free(enc.data);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sequential_lossless),
        cmocka_unit_test(test_edgebreaker_quantised),
        cmocka_unit_test(test_metadata),
        cmocka_unit_test(test_more_points_than_held),
        cmocka_unit_test(test_truncated),
        cmocka_unit_test(test_corrupt),
        cmocka_unit_test(test_refusals),
        cmocka_unit_test(test_load_sequential),
        cmocka_unit_test(test_load_edgebreaker),
        cmocka_unit_test(test_load_errors),
    };
    return marey_test_run(tests, make_grid, NULL);
}

#else

static void test_no_draco(void **state)
{
    (void)state;
    MAREY_SKIP("built without libdraco (MAREY_DRACO=OFF or libdraco-dev absent)");
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_no_draco)};
    return marey_test_run(tests, NULL, NULL);
}

#endif
