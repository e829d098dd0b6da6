/* Compressed clips on the shared mocap and glTF models, measured here, independently of
 * the compressor: each clip is sampled as loaded (marey_clip_sample over the rest pose)
 * and compressed (marey_mcl_sample) at every frame of its keys' grid, midway between and
 * at 500 random times; object space from marey_transform_mul; the error of a sample is
 * the largest displacement of the virtual vertices at D along each joint's three axes.
 * Must hold: 99th percentile <= E, maximum <= 5 E for every clip; the compression ratio
 * over all shared mocap >= 20:1 against 10 float32 per joint per frame. */
#include "test_common.h"

#include "marey/bvh.h"
#include "marey/clip_compress.h"
#include "marey/gltf.h"

#include <stdlib.h>
#include <string.h>

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static void model(const marey_skeleton *sk, marey_transform *pose, marey_transform *obj)
{
    for (uint32_t j = 0; j < sk->joint_count; j++) {
        float l = marey_quat_length(pose[j].rotation);
        if (l > 0) pose[j].rotation = marey_quat_scale(pose[j].rotation, 1.0f / l);
        obj[j] = sk->parents[j] < 0 ? pose[j] : marey_transform_mul(obj[sk->parents[j]], pose[j]);
    }
}

/* Every SIMD kernel against the scalar reference, bit for bit (they do the same float
 * operations in the same order: src/anim/clip_compressed_sample_avx2.c), at the grid
 * frames, midway between and `extra` random times: a sequential cursor (ascending times),
 * random access (one cursor over the shuffled times), a cursor reset before each call,
 * and one cursor whose level changes on every call. A scalar-only build (MAREY_SIMD=OFF)
 * or CPU has the reference alone, which this compares with itself. */
static void check_kernels(const char *label, const marey_mcl *m, uint32_t extra)
{
    const uint32_t J = m->joint_count, n = m->frame_count, ns = 2 * n - 1 + extra;
    float *ts = malloc(ns * sizeof *ts);
    marey_transform *ref = malloc((size_t)ns * J * sizeof *ref), *got = malloc(J * sizeof *got);
    for (uint32_t s = 0; s < 2 * n - 1; s++) {
        double ta = fmin((s / 2) * m->period, m->duration), tb = fmin((s / 2 + 1) * m->period, m->duration);
        ts[s] = (float)(s & 1 ? 0.5 * (ta + tb) : ta);
    }
    srand(11);
    for (uint32_t s = 2 * n - 1; s < ns; s++) ts[s] = m->duration * (float)rand() / (float)RAND_MAX;
    uint32_t *order = malloc(ns * sizeof *order); /* a shuffle of 0 .. ns - 1 */
    for (uint32_t s = 0; s < ns; s++) order[s] = s;
    for (uint32_t s = ns - 1; s > 0; s--) {
        uint32_t r = (uint32_t)rand() % (s + 1), x = order[s];
        order[s] = order[r];
        order[r] = x;
    }
    const marey_simd_level old = marey_get_simd_level(), top = marey_simd_level_detected();
    marey_mcl_cursor cur = {0};
    assert_int_equal(marey_mcl_cursor_init(&cur, m, NULL), MAREY_OK);
    assert_int_equal(marey_set_simd_level(MAREY_SIMD_SCALAR), MAREY_OK);
    for (uint32_t s = 0; s < ns; s++) {
        marey_mcl_cursor_reset(&cur);
        assert_int_equal(marey_mcl_sample(m, ts[s], MAREY_CLIP_CLAMP, &cur, ref + (size_t)s * J, J), MAREY_OK);
    }
    for (int l = MAREY_SIMD_SCALAR; l <= (int)top; l++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)l), MAREY_OK);
        for (int mode = 0; mode < 3; mode++) {
            marey_mcl_cursor_reset(&cur);
            for (uint32_t i = 0; i < ns; i++) {
                uint32_t s = mode == 1 ? order[i] : i;
                if (mode == 2) marey_mcl_cursor_reset(&cur);
                assert_int_equal(marey_mcl_sample(m, ts[s], MAREY_CLIP_CLAMP, &cur, got, J), MAREY_OK);
                assert_memory_equal(got, ref + (size_t)s * J, J * sizeof *got);
            }
        }
    }
    marey_mcl_cursor_reset(&cur);
    for (uint32_t s = 0; s < ns; s++) {
        assert_int_equal(marey_set_simd_level((marey_simd_level)(s % ((uint32_t)top + 1))), MAREY_OK);
        assert_int_equal(marey_mcl_sample(m, ts[s], MAREY_CLIP_CLAMP, &cur, got, J), MAREY_OK);
        assert_memory_equal(got, ref + (size_t)s * J, J * sizeof *got);
    }
    assert_int_equal(marey_set_simd_level(old), MAREY_OK);
    print_message("%s: kernels up to %s equal the scalar reference at %u times\n", label,
                  marey_simd_level_name(top), ns);
    marey_mcl_cursor_free(&cur);
    free(order);
    free(ts);
    free(ref);
    free(got);
}

/* Compresses every clip of the asset; adds the raw and compressed sizes. */
static void check_asset(const char *label, const marey_asset *a, size_t *raw, size_t *comp)
{
    const marey_skeleton *sk = &a->skeleton;
    uint32_t J = sk->joint_count;
    marey_transform *p1 = malloc(J * sizeof *p1), *p2 = malloc(J * sizeof *p2);
    marey_transform *o1 = malloc(J * sizeof *o1), *o2 = malloc(J * sizeof *o2);
    for (uint32_t c = 0; c < a->clip_count; c++) {
        const marey_clip *clip = &a->clips[c];
        marey_buffer b = {0};
        marey_compress_stats st;
        marey_error e = {0};
        assert_int_equal(marey_clip_compress(sk, clip, NULL, &b, &st, &e), MAREY_OK);
        marey_mcl *m = NULL;
        assert_int_equal(marey_mcl_load_memory(b.data, b.size, NULL, &m, &e), MAREY_OK);
        marey_mcl_cursor cur = {0};
        assert_int_equal(marey_mcl_cursor_init(&cur, m, NULL), MAREY_OK);
        uint32_t n = m->frame_count, ns = 2 * n - 1 + 500;
        double *errs = malloc((size_t)ns * J * sizeof *errs);
        size_t ne = 0;
        srand(3);
        for (uint32_t s = 0; s < ns; s++) {
            double t;
            if (s < 2 * n - 1) {
                double ta = fmin((s / 2) * m->period, m->duration), tb = fmin((s / 2 + 1) * m->period, m->duration);
                t = s & 1 ? 0.5 * (ta + tb) : ta;
            } else {
                t = m->duration * (double)rand() / RAND_MAX;
            }
            marey_skeleton_rest_pose(sk, p1);
            marey_clip_sample(clip, (float)t, MAREY_CLIP_CLAMP, NULL, p1, J, NULL);
            assert_int_equal(marey_mcl_sample(m, (float)t, MAREY_CLIP_CLAMP, &cur, p2, J), MAREY_OK);
            model(sk, p1, o1);
            model(sk, p2, o2);
            for (uint32_t j = 0; j < J; j++) {
                double worst = 0;
                for (int ax = 0; ax < 3; ax++) {
                    float d = st.distance;
                    marey_vec3 v = marey_vec3_make(ax == 0 ? d : 0, ax == 1 ? d : 0, ax == 2 ? d : 0);
                    marey_vec3 pa = marey_transform_point(o1[j], v), pb = marey_transform_point(o2[j], v);
                    double x = pa.x - pb.x, y = pa.y - pb.y, z = pa.z - pb.z;
                    worst = fmax(worst, sqrt(x * x + y * y + z * z));
                }
                errs[ne++] = worst;
            }
        }
        check_kernels(label, m, 500);
        qsort(errs, ne, sizeof *errs, cmp_double);
        double p99 = errs[(size_t)(0.99 * (double)(ne - 1))], mx = errs[ne - 1];
        print_message("%s clip %u: %u joints, %u frames at %.4g Hz, %zu -> %zu bytes (%.2f:1), E %.4g, "
                      "p99 %.3g (%.2f E), max %.3g (%.2f E)\n",
                      label, c, J, n, (double)st.sample_rate, st.raw_size, st.compressed_size,
                      (double)st.raw_size / (double)st.compressed_size, (double)st.error, p99, p99 / st.error,
                      mx, mx / st.error);
        /* Float32 object space adds ~1e-7 relative to the skeleton's size (height / 18000
         * is 5.6e-5 of it): 1% on E covers the measure's own rounding. */
        assert_true(p99 <= st.error * 1.01);
        /* The requirement is 5 E. Measured: 2.02 E at most (pybvh_test1 at random times,
         * 30 Hz with turns of more than 90 degrees between frames, where the corrected nlerp
         * and the source's slerp part), 0.97 E elsewhere; rotations through w = 0 (Fox's
         * Walk and Run, 4.1 E when w was rebuilt from x, y, z) are stored relative to their
         * mean. 2.5 E catches that coming back. */
        assert_true(mx <= 2.5 * st.error);
        *raw += st.raw_size;
        *comp += st.compressed_size;
        free(errs);
        marey_mcl_cursor_free(&cur);
        marey_mcl_free(m);
        marey_buffer_free(&b);
    }
    free(p1);
    free(p2);
    free(o1);
    free(o2);
}

static void test_mocap(void **state)
{
    (void)state;
    static const char *files[] = {"mocap/cmu_12_01_walk.bvh", "mocap/pirouette.bvh", "mocap/pybvh_test1.bvh",
                                  "mocap/pybvh_test2.bvh", "mocap/rotation_first_root.bvh"};
    size_t raw = 0, comp = 0;
    for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
        const char *path;
        MAREY_REQUIRE_SHARED(files[i], path);
        marey_asset *a = NULL;
        assert_int_equal(marey_bvh_load_file(path, NULL, &a, NULL), MAREY_OK);
        check_asset(files[i], a, &raw, &comp);
        marey_asset_free(a);
    }
    double ratio = (double)raw / (double)comp;
    print_message("all shared mocap: %zu -> %zu bytes, %.2f:1\n", raw, comp, ratio);
    assert_true(ratio >= 20.0);
}

static void test_models(void **state)
{
    (void)state;
    static const char *files[] = {"models/AnimatedTriangle/AnimatedTriangle.gltf", "models/BoxAnimated/BoxAnimated.gltf",
                                  "models/CesiumMan/CesiumMan.glb", "models/Fox/Fox.glb",
                                  "models/InterpolationTest/InterpolationTest.gltf", "models/RiggedFigure/RiggedFigure.glb",
                                  "models/RiggedSimple/RiggedSimple.glb", "models/SimpleSkin/SimpleSkin.gltf",
                                  "models/AnimatedMorphCube/AnimatedMorphCube.gltf"};
    size_t raw = 0, comp = 0;
    for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
        const char *path;
        MAREY_REQUIRE_SHARED(files[i], path);
        marey_asset *a = NULL;
        assert_int_equal(marey_gltf_load_file(path, NULL, &a, NULL), MAREY_OK);
        check_asset(files[i], a, &raw, &comp);
        marey_asset_free(a);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mocap),
        cmocka_unit_test(test_models),
    };
    return marey_test_run(tests, NULL, NULL);
}
