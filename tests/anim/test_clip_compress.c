/* Compressed clips: the compressor's choices on analytic clips, the .mcl round trip, the
 * cursor, and the loader on malformed files. The error is measured here independently
 * of the compressor: marey_transform_mul for object space, the virtual vertices at D
 * along each joint's axes. */
#include "test_common.h"

#include "clip_mcl_internal.h"
#include "marey/clip_compress.h"
#include "marey/mcl.h"

#include <stdlib.h>
#include <string.h>

enum { J = 3, KEYS = 61 };

typedef struct fixture {
    int32_t parents[J];
    char *names[J];
    marey_transform rest[J];
    marey_skeleton sk;
    float times[KEYS];
    float rot[3][KEYS * 4];
    marey_track tracks[3];
    marey_clip clip;
} fixture;

/* A chain of 3 joints 1 unit apart along x. Joint 0: a sine rotation about z (amplitude
 * `amp`), joint 1: a constant rotation of 0.3 rad about y, joint 2: the identity. 2 s
 * at 30 keys/s. */
static void make_chain(fixture *f, float amp)
{
    memset(f, 0, sizeof *f);
    static char n0[] = "root", n1[] = "mid", n2[] = "tip";
    f->names[0] = n0, f->names[1] = n1, f->names[2] = n2;
    for (int j = 0; j < J; j++) {
        f->parents[j] = j - 1;
        f->rest[j] = marey_transform_identity();
        if (j) f->rest[j].translation = marey_vec3_make(1, 0, 0);
    }
    f->sk = (marey_skeleton){J, f->parents, f->names, f->rest, NULL};
    for (int k = 0; k < KEYS; k++) {
        f->times[k] = (float)k / 30.0f;
        marey_quat q[3] = {marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), amp * sinf(3.0f * f->times[k])),
                           marey_quat_from_axis_angle(marey_vec3_make(0, 1, 0), 0.3f), marey_quat_identity()};
        for (int j = 0; j < 3; j++) memcpy(f->rot[j] + 4 * k, &q[j], sizeof q[j]);
    }
    for (int j = 0; j < 3; j++) {
        marey_curve c = {MAREY_CURVE_QUAT, 4, KEYS, f->times, f->rot[j], NULL, NULL, NULL, NULL,
                         MAREY_INTERP_LINEAR, MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT};
        f->tracks[j] = (marey_track){(uint32_t)j, MAREY_TRACK_ROTATION, c};
    }
    static char name[] = "chain";
    f->clip = (marey_clip){name, 2.0f, 3, f->tracks};
}

static void model(const marey_skeleton *sk, const marey_transform *local, marey_transform *obj)
{
    for (uint32_t j = 0; j < sk->joint_count; j++)
        obj[j] = sk->parents[j] < 0 ? local[j] : marey_transform_mul(obj[sk->parents[j]], local[j]);
}

/* The largest virtual-vertex displacement over the joints between two local poses. */
static double pose_error(const marey_skeleton *sk, const marey_transform *a, const marey_transform *b, float d)
{
    marey_transform oa[J], ob[J];
    model(sk, a, oa);
    model(sk, b, ob);
    double worst = 0;
    for (uint32_t j = 0; j < sk->joint_count; j++)
        for (int ax = 0; ax < 3; ax++) {
            marey_vec3 v = marey_vec3_make(ax == 0 ? d : 0, ax == 1 ? d : 0, ax == 2 ? d : 0);
            marey_vec3 pa = marey_transform_point(oa[j], v), pb = marey_transform_point(ob[j], v);
            double e = sqrt((double)(pa.x - pb.x) * (pa.x - pb.x) + (double)(pa.y - pb.y) * (pa.y - pb.y) +
                            (double)(pa.z - pb.z) * (pa.z - pb.z));
            if (e > worst) worst = e;
        }
    return worst;
}

/* The pose error (pose_error, virtual vertices at distance d) of m's samples against the
 * fixture's clip over its 2 s, every 1 ms: the largest at its keys and midway between them
 * (30 keys/s, the times the compressor checks) into *at_keys, the largest elsewhere into
 * *elsewhere. */
static void sweep_error(const fixture *f, const marey_mcl *m, float d, double *at_keys, double *elsewhere)
{
    marey_mcl_cursor cur = {0};
    assert_int_equal(marey_mcl_cursor_init(&cur, m, NULL), MAREY_OK);
    *at_keys = *elsewhere = 0;
    for (int s = 0; s <= 2000; s++) {
        float t = (float)s * 0.001f;
        marey_transform a[J], c[J];
        marey_skeleton_rest_pose(&f->sk, a);
        marey_clip_sample(&f->clip, t, MAREY_CLIP_CLAMP, NULL, a, J, NULL);
        assert_int_equal(marey_mcl_sample(m, t, MAREY_CLIP_CLAMP, &cur, c, J), MAREY_OK);
        double e = pose_error(&f->sk, a, c, d);
        double frames = t * 30.0;
        if (fabs(frames * 2 - floor(frames * 2 + 0.5)) < 1e-3)
            *at_keys = fmax(*at_keys, e);
        else
            *elsewhere = fmax(*elsewhere, e);
    }
    marey_mcl_cursor_free(&cur);
}

static void compress(const fixture *f, float error, marey_buffer *out, marey_compress_stats *st)
{
    marey_compress_options o = {0};
    o.error = error;
    marey_error e = {0};
    assert_int_equal(marey_clip_compress(&f->sk, &f->clip, &o, out, st, &e), MAREY_OK);
}

static void test_constant_and_default_removed(void **state)
{
    (void)state;
    fixture f;
    make_chain(&f, 0.8f);
    marey_buffer b = {0};
    marey_compress_stats st;
    compress(&f, 1e-4f, &b, &st);
    /* Joint 0's rotation animated; joint 1's constant (0.3 rad about y); joint 2's the
     * identity; translations: joint 0 zero (default), 1 and 2 constant (1, 0, 0); every
     * scale default. */
    assert_int_equal(st.animated_channels, 1);
    assert_int_equal(st.constant_channels, 3);
    assert_int_equal(st.default_channels, 5);
    marey_mcl *m = NULL;
    assert_int_equal(marey_mcl_load_memory(b.data, b.size, NULL, &m, NULL), MAREY_OK);
    assert_int_equal(m->track_count, 1);
    assert_int_equal(m->tracks[0].joint, 0);
    /* The constant rotation comes back within float rounding of a unit quaternion's
     * components (w rebuilt from x, y, z: ~1e-7). */
    marey_quat q = marey_quat_from_axis_angle(marey_vec3_make(0, 1, 0), 0.3f);
    assert_near(m->base[1].rotation.y, q.y, 1e-6);
    assert_near(m->base[1].rotation.w, q.w, 1e-6);
    marey_mcl_free(m);
    marey_buffer_free(&b);
}

static void test_sine_within_bound(void **state)
{
    (void)state;
    fixture f;
    make_chain(&f, 0.8f);
    const float E = 2e-4f;
    marey_buffer b = {0};
    marey_compress_stats st;
    compress(&f, E, &b, &st);
    assert_true(st.max_error <= E);
    assert_true(st.compressed_size < st.raw_size);
    marey_mcl *m = NULL;
    assert_int_equal(marey_mcl_load_memory(b.data, b.size, NULL, &m, NULL), MAREY_OK);
    /* At every key and midway between keys the bound holds (the compressor checks both);
     * anywhere else within 2 E: between grid times the error of linear pieces is not
     * checked, but both curves are within E at each end and midway. */
    double at_keys, elsewhere;
    sweep_error(&f, m, st.distance, &at_keys, &elsewhere);
    /* 1 + 1e-3: float rounding of the independent FK (1e-7 relative on unit lengths). */
    assert_true(at_keys <= E * 1.001);
    assert_true(elsewhere <= 2 * E);
    marey_mcl_free(m);
    marey_buffer_free(&b);
}

static void test_bit_rates_follow_the_bound(void **state)
{
    (void)state;
    fixture f;
    make_chain(&f, 0.8f);
    marey_buffer loose = {0}, tight = {0};
    marey_compress_stats a, b;
    compress(&f, 1e-3f, &loose, &a);
    compress(&f, 1e-5f, &tight, &b);
    /* 100 times tighter is log2(100) = 6.6 more bits per component: a larger file. */
    assert_true(tight.size > loose.size);
    marey_mcl *ml = NULL, *mt = NULL;
    assert_int_equal(marey_mcl_load_memory(loose.data, loose.size, NULL, &ml, NULL), MAREY_OK);
    assert_int_equal(marey_mcl_load_memory(tight.data, tight.size, NULL, &mt, NULL), MAREY_OK);
    uint32_t bl = 0, bt = 0;
    for (int c = 0; c < 3; c++) {
        bl += mareyi_mcl_component_bits(ml->segments[0].bits, 0, c);
        bt += mareyi_mcl_component_bits(mt->segments[0].bits, 0, c);
    }
    assert_true(bt > bl);
    marey_mcl_free(ml);
    marey_mcl_free(mt);
    marey_buffer_free(&loose);
    marey_buffer_free(&tight);
}

static void test_round_trip(void **state)
{
    (void)state;
    fixture f;
    make_chain(&f, 0.8f);
    marey_buffer b = {0};
    marey_compress_stats st;
    compress(&f, 1e-4f, &b, &st);
    char path[512];
    snprintf(path, sizeof path, "%s/chain.mcl", marey_test_tmpdir());
    assert_int_equal(marey_mcl_write_file(path, &b, NULL), MAREY_OK);
    marey_mcl *m = NULL, *mm = NULL;
    assert_int_equal(marey_mcl_load_file(path, NULL, &m, NULL), MAREY_OK);
    assert_int_equal(marey_mcl_load_memory(b.data, b.size, NULL, &mm, NULL), MAREY_OK);
    assert_string_equal(m->name, "chain");
    assert_int_equal(m->joint_count, J);
    assert_string_equal(m->names[2], "tip");
    assert_int_equal(m->parents[2], 1);
    assert_near(m->duration, 2.0, 0);
    assert_int_equal(m->frame_count, st.frame_count);
    assert_true(m->size == b.size && memcmp(m->data, b.data, b.size) == 0);
    /* Sampling the file's copy and the memory's gives the same bits. */
    marey_mcl_cursor c1 = {0}, c2 = {0};
    assert_int_equal(marey_mcl_cursor_init(&c1, m, NULL), MAREY_OK);
    assert_int_equal(marey_mcl_cursor_init(&c2, mm, NULL), MAREY_OK);
    marey_transform p1[J], p2[J];
    assert_int_equal(marey_mcl_sample(m, 0.77f, MAREY_CLIP_LOOP, &c1, p1, J), MAREY_OK);
    assert_int_equal(marey_mcl_sample(mm, 0.77f, MAREY_CLIP_LOOP, &c2, p2, J), MAREY_OK);
    assert_memory_equal(p1, p2, sizeof p1);
    /* Wrong arguments. */
    assert_int_equal(marey_mcl_sample(m, 0, MAREY_CLIP_LOOP, &c2, p1, J), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_mcl_sample(m, 0, MAREY_CLIP_LOOP, &c1, p1, J - 1), MAREY_ERROR_INVALID_ARGUMENT);
    marey_mcl_cursor_free(&c1);
    marey_mcl_cursor_free(&c2);
    marey_mcl_free(m);
    marey_mcl_free(mm);
    marey_buffer_free(&b);
}

static void test_cursor_sequential_equals_random(void **state)
{
    (void)state;
    fixture f;
    make_chain(&f, 1.5f);
    marey_buffer b = {0};
    marey_compress_stats st;
    compress(&f, 1e-4f, &b, &st);
    marey_mcl *m = NULL;
    assert_int_equal(marey_mcl_load_memory(b.data, b.size, NULL, &m, NULL), MAREY_OK);
    marey_mcl_cursor seq = {0}, fresh = {0};
    assert_int_equal(marey_mcl_cursor_init(&seq, m, NULL), MAREY_OK);
    assert_int_equal(marey_mcl_cursor_init(&fresh, m, NULL), MAREY_OK);
    srand(7);
    for (int s = 0; s < 600; s++) {
        float t = s < 300 ? (float)s / 60.0f : 5.0f * (float)rand() / (float)RAND_MAX - 1.0f;
        marey_transform a[J], c[J];
        marey_mcl_cursor_reset(&fresh);
        assert_int_equal(marey_mcl_sample(m, t, MAREY_CLIP_LOOP, &seq, a, J), MAREY_OK);
        assert_int_equal(marey_mcl_sample(m, t, MAREY_CLIP_LOOP, &fresh, c, J), MAREY_OK);
        assert_memory_equal(a, c, sizeof a);
    }
    marey_mcl_cursor_free(&seq);
    marey_mcl_cursor_free(&fresh);
    marey_mcl_free(m);
    marey_buffer_free(&b);
}

/* ---- malformed files ---------------------------------------------------------------- */
static void put32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}

static void refresh_crc(uint8_t *p, size_t size) { put32(p + 12, mareyi_crc32(p + 16, size - 16)); }

static marey_result load(const uint8_t *p, size_t size, marey_error *e)
{
    marey_mcl *m = NULL;
    memset(e, 0, sizeof *e);
    marey_result r = marey_mcl_load_memory(p, size, NULL, &m, e);
    if (r == MAREY_OK) {
        marey_mcl_cursor c = {0};
        marey_transform pose[J];
        assert_int_equal(marey_mcl_cursor_init(&c, m, NULL), MAREY_OK);
        marey_mcl_sample(m, 0.5f, MAREY_CLIP_CLAMP, &c, pose, m->joint_count < J ? m->joint_count : J);
        marey_mcl_cursor_free(&c);
    } else {
        assert_null(m);
    }
    marey_mcl_free(m);
    return r;
}

/* Every single byte after the header's checksum field inverted in turn (in p, a copy's room
 * of b.size bytes), the checksum refreshed: a named error or a clip that loads (load()
 * samples it), never a crash. */
static void flip_every_byte(const marey_buffer *b, uint8_t *p)
{
    marey_error e;
    for (size_t i = 16; i < b->size; i++) {
        memcpy(p, b->data, b->size);
        p[i] ^= 0xFF;
        refresh_crc(p, b->size);
        marey_result r = load(p, b->size, &e);
        assert_true(r == MAREY_OK || r == MAREY_ERROR_INVALID_DATA || r == MAREY_ERROR_PARSE);
    }
}

static void test_malformed(void **state)
{
    (void)state;
    fixture f;
    make_chain(&f, 0.8f);
    marey_buffer b = {0};
    marey_compress_stats st;
    compress(&f, 1e-3f, &b, &st);
    uint8_t *p = malloc(b.size);
    marey_error e;
    assert_int_equal(load(b.data, b.size, &e), MAREY_OK);
    /* bad magic */
    memcpy(p, b.data, b.size);
    p[0] = 'X';
    assert_int_equal(load(p, b.size, &e), MAREY_ERROR_PARSE);
    assert_non_null(strstr(e.message, "magic"));
    /* another version */
    memcpy(p, b.data, b.size);
    p[4] = MAREY_MCL_VERSION + 1;
    assert_int_equal(load(p, b.size, &e), MAREY_ERROR_UNSUPPORTED);
    p[4] = MAREY_MCL_VERSION - 1;
    assert_int_equal(load(p, b.size, &e), MAREY_ERROR_UNSUPPORTED);
    assert_non_null(strstr(e.message, "version"));
    /* one flipped bit anywhere after the checksum */
    memcpy(p, b.data, b.size);
    p[b.size - 9] ^= 0x10;
    assert_int_equal(load(p, b.size, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "checksum"));
    /* truncated at every byte */
    for (size_t n = 0; n < b.size; n++) {
        uint8_t *t = malloc(n ? n : 1);
        memcpy(t, b.data, n);
        marey_result r = load(t, n, &e);
        assert_true(r == MAREY_ERROR_PARSE);
        assert_non_null(strstr(e.message, "truncated"));
        free(t);
    }
    /* counts past the end, with a valid checksum: joints, tracks, frames, segments */
    const size_t fields[] = {16, 20, 24, 28, 36, 60};
    for (size_t i = 0; i < sizeof fields / sizeof *fields; i++) {
        memcpy(p, b.data, b.size);
        put32(p + fields[i], 0x7FFFFFF0u);
        refresh_crc(p, b.size);
        assert_int_equal(load(p, b.size, &e), MAREY_ERROR_INVALID_DATA);
    }
    /* a segment offset past the end */
    {
        uint32_t Jn = J, T = st.animated_channels, C = st.constant_channels;
        const uint8_t *h = b.data;
        size_t names = (size_t)h[36] | (size_t)h[37] << 8;
        size_t segs = MAREYI_MCL_HEADER_SIZE + Jn * 8 + names + C * 12 + T * 28;
        memcpy(p, b.data, b.size);
        put32(p + segs, (uint32_t)b.size);
        refresh_crc(p, b.size);
        assert_int_equal(load(p, b.size, &e), MAREY_ERROR_INVALID_DATA);
        /* and a bit rate past 23 */
        memcpy(p, b.data, b.size);
        uint32_t off = (uint32_t)p[segs] | (uint32_t)p[segs + 1] << 8 | (uint32_t)p[segs + 2] << 16;
        p[off] = 31;
        refresh_crc(p, b.size);
        assert_int_equal(load(p, b.size, &e), MAREY_ERROR_INVALID_DATA);
    }
    flip_every_byte(&b, p);
    free(p);
    marey_buffer_free(&b);
}

/* The kept samples only: fewer keys, all on the grid, each the runtime's value there.
 * A frame at a segment boundary is stored by both segments, each within the bound; the
 * key holds the one the runtime gives at that time, so the curve may differ from the
 * runtime's next to it by up to that step. Against the source it stays within 2 E at
 * every grid frame (E at the keys, each end of an interpolated piece within E). */
static void test_as_asset_kept(void **state)
{
    (void)state;
    fixture f;
    make_chain(&f, 0.8f);
    marey_buffer b = {0};
    marey_compress_stats st;
    /* A bound loose enough for the segments to thin: 1 % of the chain's length. */
    compress(&f, 2e-2f, &b, &st);
    marey_mcl *m = NULL;
    assert_int_equal(marey_mcl_load_memory(b.data, b.size, NULL, &m, NULL), MAREY_OK);
    marey_asset *a = NULL, *full = NULL;
    assert_int_equal(marey_mcl_to_asset_kept(m, NULL, &a, NULL), MAREY_OK);
    assert_int_equal(marey_mcl_to_asset(m, NULL, &full, NULL), MAREY_OK);
    const marey_curve *c = &a->clips[0].tracks[0].curve, *g = &full->clips[0].tracks[0].curve;
    assert_int_equal(a->clips[0].track_count, 1);
    assert_true(c->key_count >= 2 && c->key_count < m->frame_count);
    /* Every key time is a grid time; the first and the last are the clip's ends. */
    uint32_t at = 0;
    for (uint32_t k = 0; k < c->key_count; k++) {
        while (at < g->key_count && g->times[at] != c->times[k]) at++;
        assert_true(at < g->key_count);
        assert_memory_equal(c->values + 4 * k, g->values + 4 * at, 4 * sizeof(float));
    }
    assert_true(c->times[0] == 0 && c->times[c->key_count - 1] == m->duration);
    marey_curve_cursor cc[J];
    memset(cc, 0, sizeof cc);
    double worst = 0;
    for (uint32_t k = 0; k < g->key_count; k++) {
        marey_transform src[J], pa[J];
        marey_skeleton_rest_pose(&f.sk, src);
        marey_clip_sample(&f.clip, g->times[k], MAREY_CLIP_CLAMP, NULL, src, J, NULL);
        memcpy(pa, a->skeleton.rest, sizeof pa);
        assert_int_equal(marey_clip_sample(&a->clips[0], g->times[k], MAREY_CLIP_CLAMP, cc, pa, J, NULL), MAREY_OK);
        for (int j = 0; j < J; j++) assert_int_equal(a->nodes[j].joint, j); /* a chain: in order */
        worst = fmax(worst, pose_error(&f.sk, src, pa, st.distance));
    }
    assert_true(worst <= 2 * st.error);
    marey_asset_free(a);
    marey_asset_free(full);
    marey_mcl_free(m);
    marey_buffer_free(&b);
}

/* ---- rotations near w = 0: stored relative to their mean ------------------------------- */
/* Joint 0 turns about z by 2.8 + 0.6 sin(3t) rad: through the half turn, where w changes
 * sign. */
static void make_half_turns(fixture *f)
{
    make_chain(f, 0.8f);
    for (int k = 0; k < KEYS; k++) {
        marey_quat q = marey_quat_from_axis_angle(marey_vec3_make(0, 0, 1), 2.8f + 0.6f * sinf(3.0f * f->times[k]));
        memcpy(f->rot[0] + 4 * k, &q, sizeof q);
    }
}

static void test_half_turns_relative(void **state)
{
    (void)state;
    fixture f;
    make_half_turns(&f);
    const float E = 2e-4f;
    marey_buffer b = {0};
    marey_compress_stats st;
    compress(&f, E, &b, &st);
    assert_true(st.max_error <= E);
    marey_mcl *m = NULL;
    assert_int_equal(marey_mcl_load_memory(b.data, b.size, NULL, &m, NULL), MAREY_OK);
    assert_int_equal(m->track_count, 1);
    assert_true(m->tracks[0].relative);
    /* The basis is the mean turn, 2.8 rad about z (the sine averages out over 2 s). */
    const float *g = m->tracks[0].basis;
    assert_near(fabsf(g[2]), sinf(1.4f), 0.02);
    assert_near(fabsf(g[3]), cosf(1.4f), 0.1);
    /* The bound as for the sine: at keys and midpoints, 2 E elsewhere. Stored absolute, the
     * rebuilt w of these samples (|w| < 0.17) was off by up to dw = d(|v|²) / 2w. */
    double at_keys, elsewhere;
    sweep_error(&f, m, st.distance, &at_keys, &elsewhere);
    assert_true(at_keys <= E * 1.001);
    assert_true(elsewhere <= 2 * E);
    marey_mcl_free(m);
    /* A small turn stays absolute. */
    marey_buffer b2 = {0};
    make_chain(&f, 0.8f);
    compress(&f, E, &b2, &st);
    assert_int_equal(marey_mcl_load_memory(b2.data, b2.size, NULL, &m, NULL), MAREY_OK);
    assert_false(m->tracks[0].relative);
    marey_mcl_free(m);
    marey_buffer_free(&b2);
    /* A basis that is not a unit quaternion is refused; every byte changed is a named
     * error or a clip that samples. The basis follows the one 28-byte track. */
    uint8_t *p = malloc(b.size);
    marey_error e;
    const uint8_t *h = b.data;
    size_t names = (size_t)h[36] | (size_t)h[37] << 8;
    size_t basis = MAREYI_MCL_HEADER_SIZE + J * 8 + names + (size_t)st.constant_channels * 12 + 28;
    memcpy(p, b.data, b.size);
    p[basis + 11] ^= 0x01; /* z's exponent (bit 24 of the float): z times 4 or 1/4 */
    refresh_crc(p, b.size);
    assert_int_equal(load(p, b.size, &e), MAREY_ERROR_INVALID_DATA);
    assert_non_null(strstr(e.message, "basis"));
    flip_every_byte(&b, p);
    free(p);
    marey_buffer_free(&b);
}

/* ---- the SIMD kernels against the scalar reference ------------------------------------ */
/* 5 joints with a translation, a rotation and a scale track each: 15 tracks, so a full
 * block of 8 and one of 7 with a padding lane; joint 0 turns through the half turn (a
 * relative track), joint 1's translation is STEP, the rest are sines of their own
 * frequency. Every level this CPU and build run gives the scalar kernel's poses bit for
 * bit, sequentially at 60 and 240 Hz, at random times, and with the level changing
 * between calls on one cursor (both kernels fill the cursor with the same floats). */
static void test_kernels_agree(void **state)
{
    (void)state;
    enum { KJ = 5, KK = 61 };
    static int32_t par[KJ];
    static marey_transform rest[KJ];
    static float times[KK], vals[KJ * 3][KK * 4];
    static marey_track tr[KJ * 3];
    for (int j = 0; j < KJ; j++) {
        par[j] = j - 1;
        rest[j] = marey_transform_identity();
        if (j) rest[j].translation = marey_vec3_make(1, 0, 0);
    }
    for (int k = 0; k < KK; k++) times[k] = (float)k / 30.0f;
    for (int i = 0; i < KJ * 3; i++) {
        marey_track_path path = (marey_track_path)(i % 3);
        int j = i / 3;
        float w = 1.0f + 0.7f * (float)i;
        for (int k = 0; k < KK; k++) {
            float sn = sinf(w * times[k]);
            if (path == MAREY_TRACK_ROTATION) {
                float angle = j == 0 ? 2.8f + 0.6f * sn : 0.5f * sn;
                marey_quat q = marey_quat_from_axis_angle(
                    marey_vec3_normalize(marey_vec3_make(0.3f * (float)j, 1.0f, 0.5f)), angle);
                memcpy(vals[i] + 4 * k, &q, sizeof q);
            } else if (path == MAREY_TRACK_TRANSLATION) {
                float x = j == 1 ? (float)(k / 7) * 0.05f : 0.1f * sn;
                vals[i][3 * k] = (j ? 1.0f : 0.0f) + x, vals[i][3 * k + 1] = 0.05f * sn, vals[i][3 * k + 2] = 0;
            } else {
                vals[i][3 * k] = vals[i][3 * k + 1] = vals[i][3 * k + 2] = 1.0f + 0.1f * sn;
            }
        }
        marey_curve c = {path == MAREY_TRACK_ROTATION ? MAREY_CURVE_QUAT : MAREY_CURVE_SCALAR,
                         path == MAREY_TRACK_ROTATION ? 4u : 3u, KK, times, vals[i], NULL, NULL, NULL, NULL,
                         j == 1 && path == MAREY_TRACK_TRANSLATION ? MAREY_INTERP_STEP : MAREY_INTERP_LINEAR,
                         MAREY_EXTRAP_CONSTANT, MAREY_EXTRAP_CONSTANT};
        tr[i] = (marey_track){(uint32_t)j, path, c};
    }
    marey_skeleton sk = {KJ, par, NULL, rest, NULL};
    static char name[] = "kernels";
    marey_clip clip = {name, 2.0f, KJ * 3, tr};
    marey_buffer b = {0};
    marey_compress_options o = {0};
    o.error = 1e-4f;
    assert_int_equal(marey_clip_compress(&sk, &clip, &o, &b, NULL, NULL), MAREY_OK);
    marey_mcl *m = NULL;
    assert_int_equal(marey_mcl_load_memory(b.data, b.size, NULL, &m, NULL), MAREY_OK);
    assert_int_equal(m->track_count, KJ * 3);
    assert_int_equal(m->block_count, 2);
    assert_true(m->tracks[1].relative);
    assert_true(m->tracks[3].step);
    enum { N = 1500 };
    static float ts[N];
    static marey_transform ref[N][KJ];
    srand(9);
    for (int s = 0; s < N; s++)
        ts[s] = s < 300 ? (float)s / 60.0f : s < 900 ? (float)(s - 300) / 240.0f
                                                     : -0.2f + 2.4f * (float)rand() / (float)RAND_MAX;
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    marey_mcl_cursor cur = {0};
    assert_int_equal(marey_mcl_cursor_init(&cur, m, NULL), MAREY_OK);
    assert_int_equal(marey_set_simd_level(MAREY_SIMD_SCALAR), MAREY_OK);
    for (int s = 0; s < N; s++) {
        marey_mcl_cursor_reset(&cur);
        assert_int_equal(marey_mcl_sample(m, ts[s], MAREY_CLIP_CLAMP, &cur, ref[s], KJ), MAREY_OK);
    }
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        marey_mcl_cursor_reset(&cur);
        for (int s = 0; s < N; s++) {
            marey_transform p[KJ];
            assert_int_equal(marey_mcl_sample(m, ts[s], MAREY_CLIP_CLAMP, &cur, p, KJ), MAREY_OK);
            assert_memory_equal(p, ref[s], sizeof p);
        }
    }
    for (int s = 0; s < N; s++) {
        marey_transform p[KJ];
        assert_int_equal(marey_set_simd_level((marey_simd_level)(s % ((int)top + 1))), MAREY_OK);
        assert_int_equal(marey_mcl_sample(m, ts[s], MAREY_CLIP_CLAMP, &cur, p, KJ), MAREY_OK);
        assert_memory_equal(p, ref[s], sizeof p);
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
    /* The STEP translation holds its sample between grid frames. */
    assert_true(ref[1][1].translation.x == ref[0][1].translation.x);
    marey_mcl_cursor_free(&cur);
    marey_mcl_free(m);
    marey_buffer_free(&b);
}

/* ---- normalised-integer rotation keys (marey_mcl_quantize_rotations) ------------------ */
/* True when every component of the curve is exactly c / scale as a glTF reader decodes it. */
static bool on_grid(const marey_curve *c, double scale)
{
    for (size_t i = 0; i < (size_t)c->key_count * c->dim; i++) {
        double q = nearbyint((double)c->values[i] * scale);
        if ((float)(q / scale) != c->values[i]) return false;
    }
    return true;
}

/* The kept asset's clip against the source, measured here at the grid frames and midway
 * between (30 Hz keys: 121 times over 2 s): the largest virtual-vertex displacement. */
static double kept_error(const fixture *f, const marey_asset *a, float d)
{
    double worst = 0;
    for (int s = 0; s <= 120; s++) {
        float t = (float)s / 60.0f;
        marey_transform src[J], got[J];
        marey_skeleton_rest_pose(&f->sk, src);
        marey_clip_sample(&f->clip, t, MAREY_CLIP_CLAMP, NULL, src, J, NULL);
        memcpy(got, a->skeleton.rest, sizeof got);
        marey_clip_sample(&a->clips[0], t, MAREY_CLIP_CLAMP, NULL, got, J, NULL);
        for (int j = 0; j < J; j++) got[j].rotation = marey_quat_normalize(got[j].rotation);
        worst = fmax(worst, pose_error(&f->sk, src, got, d));
    }
    return worst;
}

static void test_quantize_rotations(void **state)
{
    (void)state;
    fixture f;
    make_chain(&f, 1.5f);
    /* A 16-bit key is off by up to ~6e-5 rad, an 8-bit one by ~0.016 rad; times the
     * chain's reach of 2 units: 1e-3 takes 16 bits but not 8, 1e-6 neither. The
     * compressor spends nearly all of its bound, so for 8 bits the clip is compressed
     * within 1e-4 and its header then given a bound of 0.05 (the CRC made again). */
    const float bounds[3] = {1e-3f, 0.05f, 1e-6f};
    for (int i = 0; i < 3; i++) {
        marey_buffer b = {0};
        marey_compress_stats st;
        compress(&f, i == 1 ? 1e-4f : bounds[i], &b, &st);
        if (i == 1) {
            uint8_t *h = (uint8_t *)b.data;
            memcpy(h + 52, &bounds[1], 4); /* f32 error bound, little-endian like the host */
            refresh_crc(h, b.size);
        }
        marey_mcl *m = NULL;
        assert_int_equal(marey_mcl_load_memory(b.data, b.size, NULL, &m, NULL), MAREY_OK);
        marey_asset *a = NULL;
        assert_int_equal(marey_mcl_to_asset_kept(m, NULL, &a, NULL), MAREY_OK);
        const double before = kept_error(&f, a, st.distance);
        marey_quantize_stats qs;
        assert_int_equal(marey_mcl_quantize_rotations(m, &f.sk, &f.clip, a, &qs, NULL), MAREY_OK);
        const double after = kept_error(&f, a, st.distance);
        uint32_t rot = 0, bytes = 0, shorts = 0;
        for (uint32_t t = 0; t < a->clips[0].track_count; t++) {
            const marey_curve *c = &a->clips[0].tracks[t].curve;
            if (a->clips[0].tracks[t].path != MAREY_TRACK_ROTATION) continue;
            rot++;
            if (on_grid(c, 127.0)) bytes++;
            else if (on_grid(c, 32767.0)) shorts++;
            /* every key within the validator's unit-length bound */
            for (uint32_t k = 0; k < c->key_count; k++) {
                const float *q = c->values + 4 * k;
                assert_true(fabs(sqrt((double)q[0] * q[0] + (double)q[1] * q[1] + (double)q[2] * q[2] +
                                      (double)q[3] * q[3]) - 1.0) <= 0.0075);
            }
        }
        assert_int_equal(qs.byte_tracks, bytes);
        assert_int_equal(qs.short_tracks, shorts);
        assert_int_equal(qs.byte_tracks + qs.short_tracks + qs.float_tracks, rot);
        /* Measured here as marey_mcl_quantize_rotations measures (grid frames and
         * midpoints): within max(E, the float keys' error), float32 poses adding ~1e-7. */
        assert_true(after <= fmax(bounds[i], before) + 1e-6);
        assert_true(qs.max_error <= fmax(bounds[i], qs.float_max_error) * 1.0001f);
        print_message("E %g: %u byte, %u short, %u float tracks, error %.3g -> %.3g\n", (double)bounds[i],
                      qs.byte_tracks, qs.short_tracks, qs.float_tracks, before, after);
        if (i == 0) assert_true(qs.short_tracks >= 1 && qs.byte_tracks == 0);
        if (i == 1) assert_true(qs.byte_tracks >= 1);
        if (i == 2) assert_int_equal(qs.short_tracks + qs.byte_tracks, 0);
        /* A skeleton that is not the .mcl's is refused, the keys left alone. */
        marey_skeleton other = f.sk;
        other.joint_count = 2;
        marey_error e = {0};
        assert_int_equal(marey_mcl_quantize_rotations(m, &other, &f.clip, a, NULL, &e), MAREY_ERROR_INVALID_ARGUMENT);
        assert_non_null(strstr(e.message, "joints"));
        assert_int_equal(marey_mcl_quantize_rotations(NULL, &f.sk, &f.clip, a, NULL, NULL),
                         MAREY_ERROR_INVALID_ARGUMENT);
        marey_asset_free(a);
        marey_mcl_free(m);
        marey_buffer_free(&b);
    }
}

/* ---- allocation failures -------------------------------------------------------------- */
typedef struct counting {
    int fail_at, calls, live;
} counting;
static void *c_alloc(void *user, size_t size)
{
    counting *c = user;
    if (c->calls++ == c->fail_at) return NULL;
    c->live++;
    return malloc(size);
}
static void c_free(void *user, void *ptr, size_t size)
{
    (void)size;
    counting *c = user;
    if (ptr) c->live--;
    free(ptr);
}

static void test_allocation_failures(void **state)
{
    (void)state;
    fixture f;
    make_chain(&f, 0.8f);
    for (int k = 0;; k++) {
        counting c = {k, 0, 0};
        marey_compress_options o = {0};
        o.error = 1e-3f;
        o.allocator = (marey_allocator){c_alloc, NULL, c_free, &c};
        marey_buffer b = {0};
        marey_result r = marey_clip_compress(&f.sk, &f.clip, &o, &b, NULL, NULL);
        if (r == MAREY_OK) {
            assert_int_equal(b.allocator.user, &c);
            marey_buffer_free(&b);
            assert_int_equal(c.live, 0);
            assert_true(k > 3);
            break;
        }
        assert_int_equal(r, MAREY_ERROR_OUT_OF_MEMORY);
        assert_null(b.data);
        assert_int_equal(c.live, 0);
    }
}

static void test_invalid_arguments(void **state)
{
    (void)state;
    fixture f;
    make_chain(&f, 0.8f);
    marey_buffer b = {0};
    marey_compress_options o = {0};
    o.error = -1;
    assert_int_equal(marey_clip_compress(&f.sk, &f.clip, &o, &b, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(marey_clip_compress(NULL, &f.clip, NULL, &b, NULL, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    f.parents[1] = 2;
    assert_int_equal(marey_clip_compress(&f.sk, &f.clip, NULL, &b, NULL, NULL), MAREY_ERROR_INVALID_DATA);
    assert_null(b.data);
}

/* ---- the compressed clip as an asset ------------------------------------------------- */
static void test_as_asset(void **state)
{
    (void)state;
    fixture f;
    make_chain(&f, 0.8f);
    marey_buffer b = {0};
    marey_compress_stats st;
    compress(&f, 1e-4f, &b, &st);
    marey_mcl *m = NULL;
    assert_int_equal(marey_mcl_load_memory(b.data, b.size, NULL, &m, NULL), MAREY_OK);
    marey_asset *a = NULL;
    marey_error e = {0};
    assert_int_equal(marey_mcl_to_asset(m, NULL, &a, &e), MAREY_OK);
    assert_int_equal(a->node_count, J);
    assert_int_equal(a->skeleton.joint_count, J);
    assert_int_equal(a->mesh_count, 0);
    assert_string_equal(a->nodes[0].name, "root");
    assert_string_equal(a->nodes[2].name, "tip");
    assert_int_equal(a->nodes[2].parent, 1);
    assert_int_equal(a->clip_count, 1);
    const marey_clip *clip = &a->clips[0];
    assert_string_equal(clip->name, "chain");
    assert_near(clip->duration, 2.0, 0);
    /* Only joint 0's rotation changes: joint 1's constant rotation is in the rest pose. */
    assert_int_equal(clip->track_count, 1);
    assert_int_equal(clip->tracks[0].path, MAREY_TRACK_ROTATION);
    assert_int_equal(clip->tracks[0].curve.key_count, m->frame_count);
    assert_int_equal(clip->tracks[0].curve.interp, MAREY_INTERP_LINEAR);
    marey_quat q1 = marey_quat_from_axis_angle(marey_vec3_make(0, 1, 0), 0.3f);
    const marey_quat r1 = a->skeleton.rest[a->nodes[1].joint].rotation;
    /* A constant channel keeps float32 (2^-24 relative) values. */
    assert_near(fabsf(r1.x * q1.x + r1.y * q1.y + r1.z * q1.z + r1.w * q1.w), 1.0, 1e-6);
    /* At every grid frame the asset's clip is the runtime's output. The keys are that
     * output, and slerp at a key returns it to within a few float ulps. */
    marey_mcl_cursor c = {0};
    assert_int_equal(marey_mcl_cursor_init(&c, m, NULL), MAREY_OK);
    marey_curve_cursor cc[J];
    memset(cc, 0, sizeof cc);
    for (uint32_t k = 0; k < m->frame_count; k++) {
        float t = clip->tracks[0].curve.times[k];
        marey_transform pm[J], pa[J];
        assert_int_equal(marey_mcl_sample(m, t, MAREY_CLIP_CLAMP, &c, pm, J), MAREY_OK);
        memcpy(pa, a->skeleton.rest, sizeof pa);
        assert_int_equal(marey_clip_sample(clip, t, MAREY_CLIP_CLAMP, cc, pa, J, NULL), MAREY_OK);
        for (int j = 0; j < J; j++) {
            const marey_transform *x = &pm[j], *y = &pa[a->nodes[j].joint];
            float dot = x->rotation.x * y->rotation.x + x->rotation.y * y->rotation.y +
                        x->rotation.z * y->rotation.z + x->rotation.w * y->rotation.w;
            assert_near(fabsf(dot), 1.0, 4e-7);
            assert_near(x->translation.x, y->translation.x, 1e-6);
            assert_near(x->scale.y, y->scale.y, 1e-6);
        }
    }
    marey_mcl_cursor_free(&c);
    marey_asset_free(a);
    assert_int_equal(marey_mcl_to_asset(NULL, NULL, &a, NULL), MAREY_ERROR_INVALID_ARGUMENT);
    assert_null(a);
    /* The poses of every frame (the grid's frames of 3 joints, 40 bytes each) one byte
     * past the memory limit: refused before anything is allocated. */
    {
        marey_load_options lim = {0};
        lim.memory_limit = (size_t)m->frame_count * J * sizeof(marey_transform) - 1;
        assert_int_equal(marey_mcl_to_asset(m, &lim, &a, &e), MAREY_ERROR_LIMIT);
        assert_null(a);
        assert_non_null(strstr(e.message, "memory limit"));
    }
    /* Every allocation failing in turn: out of memory, nothing left behind. */
    for (int k = 0;; k++) {
        counting cnt = {k, 0, 0};
        marey_load_options lo = {0};
        lo.allocator = (marey_allocator){c_alloc, NULL, c_free, &cnt};
        marey_result r = marey_mcl_to_asset(m, &lo, &a, NULL);
        if (r == MAREY_OK) {
            marey_asset_free(a);
            assert_int_equal(cnt.live, 0);
            break;
        }
        assert_int_equal(r, MAREY_ERROR_OUT_OF_MEMORY);
        assert_null(a);
        assert_int_equal(cnt.live, 0);
    }
    /* The file form names the file. */
    char path[512];
    snprintf(path, sizeof path, "%s/asset.mcl", marey_test_tmpdir());
    assert_int_equal(marey_mcl_write_file(path, &b, NULL), MAREY_OK);
    assert_int_equal(marey_mcl_load_asset_file(path, NULL, &a, NULL), MAREY_OK);
    assert_int_equal(a->clips[0].track_count, 1);
    marey_asset_free(a);
    snprintf(path, sizeof path, "%s/absent.mcl", marey_test_tmpdir());
    assert_int_not_equal(marey_mcl_load_asset_file(path, NULL, &a, &e), MAREY_OK);
    assert_non_null(strstr(e.file, "absent.mcl"));
    marey_mcl_free(m);
    marey_buffer_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_constant_and_default_removed),
        cmocka_unit_test(test_sine_within_bound),
        cmocka_unit_test(test_bit_rates_follow_the_bound),
        cmocka_unit_test(test_round_trip),
        cmocka_unit_test(test_cursor_sequential_equals_random),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_allocation_failures),
        cmocka_unit_test(test_invalid_arguments),
        cmocka_unit_test(test_as_asset),
        cmocka_unit_test(test_as_asset_kept),
        cmocka_unit_test(test_half_turns_relative),
        cmocka_unit_test(test_kernels_agree),
        cmocka_unit_test(test_quantize_rotations),
    };
    return marey_test_run(tests, NULL, NULL);
}
