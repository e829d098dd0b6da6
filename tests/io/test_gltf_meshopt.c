/* EXT_meshopt_compression, one bufferView at a time (src/io/gltf_meshopt.c): the
 * extension's rules, round trips through meshoptimizer's encoders for every mode and
 * filter, and streams that are truncated, corrupt or hold another count than they claim,
 * each a named error. */
#include "test_common.h"

#include "gltf_meshopt.h"

#include <stdlib.h>
#include <string.h>

#define REQUIRE_MESHOPT()                                                                        \
    do {                                                                                         \
        if (!mareyi_meshopt_available())                                                         \
            MAREY_SKIP("marey was built without meshoptimizer (libmeshoptimizer-dev)");          \
    } while (0)

static uint32_t rng_state = 12345u;
static uint32_t rng(void)
{
    rng_state = rng_state * 1664525u + 1013904223u;
    return rng_state >> 8;
}

static mareyi_meshopt_view attr_view(size_t count, size_t stride, size_t compressed)
{
    mareyi_meshopt_view v = {0};
    v.byte_length = compressed;
    v.byte_stride = stride;
    v.count = count;
    v.mode = MAREYI_MESHOPT_ATTRIBUTES;
    v.view_length = (uint64_t)count * stride;
    return v;
}

/* Encodes `count` elements of `stride` bytes; returns the stream (malloc) and its size. */
static uint8_t *encode_attrs(const void *data, size_t count, size_t stride, size_t *size)
{
    size_t cap = mareyi_meshopt_attributes_bound(count, stride);
    uint8_t *out = malloc(cap);
    assert_non_null(out);
    *size = mareyi_meshopt_encode_attributes(out, cap, data, count, stride);
    assert_true(*size > 0);
    return out;
}

static void check_ok(const mareyi_meshopt_view *v, uint64_t source)
{
    char msg[256];
    const char *field;
    marey_result r = mareyi_meshopt_check(v, source, msg, sizeof msg, &field);
    if (r != MAREY_OK) fail_msg("check refused a valid view: %s (%s)", msg, field);
}

/* A smooth-ish vertex stream (what the codec is made for) plus noise in the low bytes. */
static void test_attributes_round_trip(void **state)
{
    REQUIRE_MESHOPT();
    static const size_t strides[] = {4, 8, 12, 16, 20, 64, 256};
    static const size_t counts[] = {1, 15, 16, 17, 255, 256, 257, 1000};
    for (size_t s = 0; s < sizeof strides / sizeof *strides; s++)
        for (size_t c = 0; c < sizeof counts / sizeof *counts; c++) {
            size_t stride = strides[s], count = counts[c];
            uint8_t *data = malloc(count * stride), *back = malloc(count * stride);
            for (size_t i = 0; i < count * stride; i++)
                data[i] = (uint8_t)((i / stride) * (i % stride + 1) + (rng() & 3));
            size_t size;
            uint8_t *enc = encode_attrs(data, count, stride, &size);
            mareyi_meshopt_view v = attr_view(count, stride, size);
            check_ok(&v, size);
            char msg[256];
            assert_int_equal(mareyi_meshopt_decode(&v, enc, back, msg, sizeof msg), MAREY_OK);
            assert_memory_equal(data, back, count * stride);
            free(enc);
            free(data);
            free(back);
        }
}

static void test_indices_round_trip(void **state)
{
    REQUIRE_MESHOPT();
    /* A strip-like triangle list over 300 vertices, and a line list for INDICES. */
    enum { N = 900 };
    uint32_t idx[N];
    for (uint32_t t = 0; t < N / 3; t++) {
        idx[3 * t] = t;
        idx[3 * t + 1] = t + 1 + (t & 1);
        idx[3 * t + 2] = t + 2 - (t & 1);
    }
    for (int mode = MAREYI_MESHOPT_TRIANGLES; mode <= MAREYI_MESHOPT_INDICES; mode++)
        for (size_t stride = 2; stride <= 4; stride += 2) {
            size_t cap = mareyi_meshopt_indices_bound(N, 302);
            uint8_t *enc = malloc(cap);
            size_t size = mareyi_meshopt_encode_indices(enc, cap, idx, N,
                                                        mode == MAREYI_MESHOPT_TRIANGLES);
            assert_true(size > 0 && size < N * stride);
            mareyi_meshopt_view v = {0, size, stride, N, (mareyi_meshopt_mode)mode,
                                     MAREYI_MESHOPT_FILTER_NONE, N * stride, 0};
            check_ok(&v, size);
            uint8_t back[N * 4];
            char msg[256];
            assert_int_equal(mareyi_meshopt_decode(&v, enc, back, msg, sizeof msg), MAREY_OK);
            /* TRIANGLES keeps the order of the triangles and their winding but may
             * rotate the corners of each one (meshoptimizer's index codec does, to reuse
             * edges); INDICES keeps every index in place. */
            for (size_t t = 0; t < N / 3; t++) {
                uint32_t got[3];
                for (size_t k = 0; k < 3; k++) {
                    size_t i = 3 * t + k;
                    if (stride == 2) {
                        uint16_t s16;
                        memcpy(&s16, back + 2 * i, 2);
                        got[k] = s16;
                    } else {
                        memcpy(&got[k], back + 4 * i, 4);
                    }
                }
                size_t rot = 0;
                if (mode == MAREYI_MESHOPT_TRIANGLES)
                    while (rot < 3 && got[rot] != idx[3 * t]) rot++;
                assert_true(rot < 3);
                for (size_t k = 0; k < 3; k++) assert_int_equal(got[(k + rot) % 3], idx[3 * t + k]);
            }
            free(enc);
        }
}

/* Octahedral: unit vectors with K-bit x/y; the decoded vector's error is below the
 * quantisation step of the octahedral square, about 2/(2^(K-1)-1) in x, y and z
 * (Cigolle et al. 2014, section 3: the map stretches by at most a factor of 2). */
static void test_filter_octahedral(void **state)
{
    REQUIRE_MESHOPT();
    enum { N = 500 };
    float in[4 * N];
    for (int i = 0; i < N; i++) {
        float x = (float)(rng() % 2001) / 1000.0f - 1.0f, y = (float)(rng() % 2001) / 1000.0f - 1.0f,
              z = (float)(rng() % 2001) / 1000.0f - 1.0f;
        float l = sqrtf(x * x + y * y + z * z);
        if (l < 1e-3f) x = 1, y = 0, z = 0, l = 1;
        in[4 * i] = x / l, in[4 * i + 1] = y / l, in[4 * i + 2] = z / l, in[4 * i + 3] = (i & 1) ? 1.0f : -1.0f;
    }
    static const struct { size_t stride; int bits; } cases[] = {{4, 8}, {8, 12}, {8, 16}};
    for (size_t k = 0; k < 3; k++) {
        size_t stride = cases[k].stride;
        int bits = cases[k].bits;
        uint8_t filtered[8 * N], back[8 * N];
        mareyi_meshopt_filter_oct(filtered, N, stride, bits, in);
        size_t size;
        uint8_t *enc = encode_attrs(filtered, N, stride, &size);
        mareyi_meshopt_view v = attr_view(N, stride, size);
        v.filter = MAREYI_MESHOPT_FILTER_OCTAHEDRAL;
        check_ok(&v, size);
        char msg[256];
        assert_int_equal(mareyi_meshopt_decode(&v, enc, back, msg, sizeof msg), MAREY_OK);
        /* The decoded components are normalised integers of the stride's size. */
        double tol = 2.0 / ((1 << (bits - 1)) - 1) + (stride == 4 ? 1.0 / 127 : 1.0 / 32767);
        for (int i = 0; i < N; i++)
            for (int c = 0; c < 4; c++) {
                double d;
                if (stride == 4)
                    d = (int8_t)back[4 * i + c] / 127.0;
                else {
                    int16_t s;
                    memcpy(&s, back + 8 * i + 2 * c, 2);
                    d = s / 32767.0;
                }
                assert_near(d, in[4 * i + c], c == 3 ? 1e-6 : tol);
            }
        free(enc);
    }
}

/* Quaternion: three K-bit components plus the index of the largest; each component's
 * error is within one step of [-1/sqrt(2), 1/sqrt(2)] over 2^K - 1 levels, plus the int16
 * output's own rounding; the sign of q may flip (q and -q are one rotation). */
static void test_filter_quaternion(void **state)
{
    REQUIRE_MESHOPT();
    enum { N = 400 };
    float in[4 * N];
    for (int i = 0; i < N; i++) {
        float q[4], l = 0;
        for (int c = 0; c < 4; c++) q[c] = (float)(rng() % 2001) / 1000.0f - 1.0f, l += q[c] * q[c];
        l = sqrtf(l);
        if (l < 1e-3f) q[0] = q[1] = q[2] = 0, q[3] = 1, l = 1;
        for (int c = 0; c < 4; c++) in[4 * i + c] = q[c] / l;
    }
    for (int bits = 8; bits <= 16; bits += 4) {
        uint8_t filtered[8 * N], back[8 * N];
        mareyi_meshopt_filter_quat(filtered, N, bits, in);
        size_t size;
        uint8_t *enc = encode_attrs(filtered, N, 8, &size);
        mareyi_meshopt_view v = attr_view(N, 8, size);
        v.filter = MAREYI_MESHOPT_FILTER_QUATERNION;
        check_ok(&v, size);
        char msg[256];
        assert_int_equal(mareyi_meshopt_decode(&v, enc, back, msg, sizeof msg), MAREY_OK);
        double tol = 1.4142135 / ((1 << bits) - 1) + 2.0 / 32767;
        for (int i = 0; i < N; i++) {
            double d[4], dot = 0;
            for (int c = 0; c < 4; c++) {
                int16_t s;
                memcpy(&s, back + 8 * i + 2 * c, 2);
                d[c] = s / 32767.0;
                dot += d[c] * in[4 * i + c];
            }
            double sign = dot < 0 ? -1 : 1;
            for (int c = 0; c < 4; c++) assert_near(sign * d[c], in[4 * i + c], tol);
        }
        free(enc);
    }
}

/* Exponential: a shared exponent per element and K-bit mantissas; the error of each
 * component is at most half a step of the element's largest magnitude, 2^-(K-1). */
static void test_filter_exponential(void **state)
{
    REQUIRE_MESHOPT();
    enum { N = 300 };
    float in[3 * N];
    for (int i = 0; i < 3 * N; i++)
        in[i] = ((float)(rng() % 200001) / 1000.0f - 100.0f) * (i % 7 == 0 ? 1e-3f : 1.0f);
    for (int bits = 8; bits <= 24; bits += 8) {
        uint8_t filtered[12 * N], back[12 * N];
        mareyi_meshopt_filter_exp(filtered, N, 12, bits, in);
        size_t size;
        uint8_t *enc = encode_attrs(filtered, N, 12, &size);
        mareyi_meshopt_view v = attr_view(N, 12, size);
        v.filter = MAREYI_MESHOPT_FILTER_EXPONENTIAL;
        check_ok(&v, size);
        char msg[256];
        assert_int_equal(mareyi_meshopt_decode(&v, enc, back, msg, sizeof msg), MAREY_OK);
        for (int i = 0; i < N; i++) {
            double m = 0;
            for (int c = 0; c < 3; c++) m = fmax(m, fabs(in[3 * i + c]));
            for (int c = 0; c < 3; c++) {
                float f;
                memcpy(&f, back + 12 * i + 4 * c, 4);
                assert_near(f, in[3 * i + c], m * ldexp(1.0, -(bits - 1)) + 1e-30);
            }
        }
        free(enc);
    }
}

static void expect_refused(mareyi_meshopt_view v, uint64_t source, const char *field,
                           const char *words)
{
    char msg[256];
    const char *f;
    assert_int_equal(mareyi_meshopt_check(&v, source, msg, sizeof msg, &f),
                     MAREY_ERROR_INVALID_DATA);
    assert_string_equal(f, field);
    if (!strstr(msg, words)) fail_msg("message \"%s\" lacks \"%s\"", msg, words);
}

/* The extension's rules, each a named error (these need no meshoptimizer). */
static void test_rules(void **state)
{
    mareyi_meshopt_view ok = attr_view(10, 12, 50);
    check_ok(&ok, 50);
    mareyi_meshopt_view v = ok;
    v.view_stride = 16;
    expect_refused(v, 50, "byteStride", "differs from the bufferView's byteStride 16");
    v = ok, v.byte_stride = 6, v.view_length = 60;
    expect_refused(v, 50, "byteStride", "multiple of 4");
    v = ok, v.byte_stride = 260, v.view_length = 2600;
    expect_refused(v, 50, "byteStride", "multiple of 4");
    v = ok, v.view_length = 121;
    expect_refused(v, 50, "count", "is not the bufferView's byteLength 121");
    v = ok, v.count = 0;
    expect_refused(v, 50, "count", "at least 1");
    v = ok;
    expect_refused(v, 49, "byteLength", "past the end of their buffer");
    v = ok, v.byte_offset = 1;
    expect_refused(v, 50, "byteLength", "past the end");
    v = ok, v.byte_offset = UINT64_MAX;
    expect_refused(v, 50, "byteLength", "past the end");
    v = ok, v.filter = MAREYI_MESHOPT_FILTER_QUATERNION;
    expect_refused(v, 50, "byteStride", "QUATERNION filter needs 8");
    v = ok, v.filter = MAREYI_MESHOPT_FILTER_OCTAHEDRAL;
    expect_refused(v, 50, "byteStride", "OCTAHEDRAL filter needs 4 or 8");
    v = ok, v.filter = MAREYI_MESHOPT_FILTER_EXPONENTIAL;
    check_ok(&v, 50);
    v = ok, v.mode = MAREYI_MESHOPT_TRIANGLES, v.byte_stride = 4, v.count = 30;
    check_ok(&v, 50);
    v.count = 33;
    expect_refused(v, 50, "count", "is not the bufferView's byteLength");
    v.count = 31, v.view_length = 124;
    expect_refused(v, 50, "count", "multiple of 3");
    v = ok, v.mode = MAREYI_MESHOPT_INDICES, v.byte_stride = 1, v.count = 10, v.view_length = 10;
    expect_refused(v, 50, "byteStride", "INDICES need 2 or 4");
    v = ok, v.mode = MAREYI_MESHOPT_INDICES, v.byte_stride = 2, v.count = 60, v.view_length = 120;
    v.filter = MAREYI_MESHOPT_FILTER_EXPONENTIAL;
    expect_refused(v, 50, "filter", "take no filter");
    /* A count so large that count x byteStride would wrap 64 bits. */
    v = ok, v.count = UINT64_MAX / 4, v.view_length = 12;
    expect_refused(v, 50, "count", "is not the bufferView's byteLength");

    mareyi_meshopt_mode m;
    mareyi_meshopt_filter f;
    assert_true(mareyi_meshopt_mode_parse("TRIANGLES", &m) && m == MAREYI_MESHOPT_TRIANGLES);
    assert_false(mareyi_meshopt_mode_parse("triangles", &m));
    assert_true(mareyi_meshopt_filter_parse("EXPONENTIAL", &f) && f == MAREYI_MESHOPT_FILTER_EXPONENTIAL);
    assert_false(mareyi_meshopt_filter_parse("", &f));
}

/* Every truncation of a valid stream is refused (or, where the cut falls in the tail's
 * padding... there is none: the tail is fixed size, so every shorter length fails). */
static void test_truncated(void **state)
{
    REQUIRE_MESHOPT();
    enum { N = 200, S = 16 };
    uint8_t data[N * S], back[N * S];
    for (size_t i = 0; i < sizeof data; i++) data[i] = (uint8_t)(rng() & 0x1f);
    size_t size;
    uint8_t *enc = encode_attrs(data, N, S, &size);
    for (size_t len = 0; len < size; len++) {
        uint8_t *cut = malloc(len ? len : 1); /* exact size, so ASan sees any over-read */
        memcpy(cut, enc, len);
        mareyi_meshopt_view v = attr_view(N, S, len);
        char msg[256];
        const char *field;
        if (len == 0) {
            assert_int_equal(mareyi_meshopt_check(&v, 0, msg, sizeof msg, &field),
                             MAREY_ERROR_INVALID_DATA);
        } else {
            assert_int_equal(mareyi_meshopt_decode(&v, cut, back, msg, sizeof msg),
                             MAREY_ERROR_INVALID_DATA);
            assert_non_null(strstr(msg, "cannot be decoded"));
        }
        free(cut);
    }
    /* Indices cut short. */
    uint32_t idx[300];
    for (uint32_t i = 0; i < 300; i++) idx[i] = (i * 7) % 101;
    size_t cap = mareyi_meshopt_indices_bound(300, 101);
    uint8_t *ienc = malloc(cap);
    size_t isize = mareyi_meshopt_encode_indices(ienc, cap, idx, 300, true);
    for (size_t len = 1; len < isize; len += 3) {
        mareyi_meshopt_view v = {0, len, 4, 300, MAREYI_MESHOPT_TRIANGLES,
                                 MAREYI_MESHOPT_FILTER_NONE, 1200, 0};
        char msg[256];
        uint8_t ib[1200];
        assert_int_equal(mareyi_meshopt_decode(&v, ienc, ib, msg, sizeof msg),
                         MAREY_ERROR_INVALID_DATA);
    }
    free(ienc);
    free(enc);
}

/* A wrong header byte is named; random byte flips never crash (they may decode to
 * garbage, which the format cannot tell from data). */
static void test_corrupt(void **state)
{
    REQUIRE_MESHOPT();
    enum { N = 100, S = 12 };
    uint8_t data[N * S], back[N * S];
    for (size_t i = 0; i < sizeof data; i++) data[i] = (uint8_t)(i * 31);
    size_t size;
    uint8_t *enc = encode_attrs(data, N, S, &size);
    uint8_t *bad = malloc(size);
    memcpy(bad, enc, size);
    bad[0] = 0xa1; /* a vertex stream of version 1, which 0.18 does not read */
    mareyi_meshopt_view v = attr_view(N, S, size);
    char msg[256];
    assert_int_equal(mareyi_meshopt_decode(&v, bad, back, msg, sizeof msg), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(msg, "header byte"));
    bad[0] = 0xe1; /* an index stream's header where attributes are expected */
    assert_int_equal(mareyi_meshopt_decode(&v, bad, back, msg, sizeof msg), MAREY_ERROR_INVALID_DATA);
    for (int trial = 0; trial < 2000; trial++) {
        memcpy(bad, enc, size);
        for (int k = 0; k < 3; k++) bad[rng() % size] ^= (uint8_t)(1u << (rng() % 8));
        (void)mareyi_meshopt_decode(&v, bad, back, msg, sizeof msg);
    }
    /* The same for index streams: out-of-range indices may come out, never a crash. */
    uint32_t idx[99];
    for (uint32_t i = 0; i < 99; i++) idx[i] = (i * 5) % 40;
    size_t cap = mareyi_meshopt_indices_bound(99, 40);
    uint8_t *ienc = malloc(cap);
    size_t isize = mareyi_meshopt_encode_indices(ienc, cap, idx, 99, true);
    uint8_t *ibad = malloc(isize);
    mareyi_meshopt_view iv = {0, isize, 2, 99, MAREYI_MESHOPT_TRIANGLES,
                              MAREYI_MESHOPT_FILTER_NONE, 198, 0};
    uint8_t ib[198];
    for (int trial = 0; trial < 2000; trial++) {
        memcpy(ibad, ienc, isize);
        for (int k = 0; k < 2; k++) ibad[rng() % isize] ^= (uint8_t)(1u << (rng() % 8));
        (void)mareyi_meshopt_decode(&iv, ibad, ib, msg, sizeof msg);
    }
    ibad[0] = 0x00;
    assert_int_equal(mareyi_meshopt_decode(&iv, ibad, ib, msg, sizeof msg), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(msg, "header byte"));
    free(ibad);
    free(ienc);
    free(bad);
    free(enc);
}

/* A count that lies: the stream was made for N elements, the extension says otherwise
 * (and the bufferView agrees with the lie, so only the stream can tell). */
static void test_count_lies(void **state)
{
    REQUIRE_MESHOPT();
    enum { N = 100, S = 8 };
    uint8_t data[N * S];
    for (size_t i = 0; i < sizeof data; i++) data[i] = (uint8_t)(rng());
    size_t size;
    uint8_t *enc = encode_attrs(data, N, S, &size);
    /* Elements come in groups of 16, with 2 header bits per group padded to a byte
     * (Appendix A), so a count in the stream's last group (97 to 112 for 100) cannot be
     * told from the truth, nor can one whose extra groups fall in the header padding
     * and read as "all deltas zero" (up to 128 here): those decode, into exactly count
     * elements, without reading or writing out of range. These others are refused. */
    static const size_t lies[] = {1, 50, 96, 129, 200, 5000};
    for (size_t k = 0; k < sizeof lies / sizeof *lies + 2; k++) {
        size_t n = k < 6 ? lies[k] : k == 6 ? 97 : 112;
        uint8_t *back = malloc(n * S); /* exact size, so ASan sees any over-write */
        mareyi_meshopt_view v = attr_view(n, S, size);
        check_ok(&v, size);
        char msg[256];
        marey_result r = mareyi_meshopt_decode(&v, enc, back, msg, sizeof msg);
        if (k < 6 && r != MAREY_ERROR_INVALID_DATA)
            fail_msg("a stream of %d elements decoded as %zu", N, n);
        if (k >= 6) assert_int_equal(r, MAREY_OK);
        free(back);
    }
    free(enc);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_attributes_round_trip), cmocka_unit_test(test_indices_round_trip),
        cmocka_unit_test(test_filter_octahedral),     cmocka_unit_test(test_filter_quaternion),
        cmocka_unit_test(test_filter_exponential),    cmocka_unit_test(test_rules),
        cmocka_unit_test(test_truncated),             cmocka_unit_test(test_corrupt),
        cmocka_unit_test(test_count_lies),
    };
    return marey_test_run(tests, NULL, NULL);
}
