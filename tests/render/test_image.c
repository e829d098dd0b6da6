/* PNG round trip, GIF and PNG-sequence writers, the image comparison used by the
 * golden-image tests. */
#include "test_common.h"

#include "marey/image.h"

#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static uint8_t *gradient(uint32_t w, uint32_t h, int phase)
{
    uint8_t *p = malloc((size_t)w * h * 4);
    for (uint32_t y = 0; y < h; y++)
        for (uint32_t x = 0; x < w; x++) {
            uint8_t *q = p + ((size_t)y * w + x) * 4;
            q[0] = (uint8_t)(x * 255 / (w - 1));
            q[1] = (uint8_t)(y * 255 / (h - 1));
            q[2] = (uint8_t)((x + y + (uint32_t)phase * 10) & 255);
            q[3] = 255;
        }
    return p;
}

static void test_png_round_trip(void **state)
{
    (void)state;
    uint32_t w = 37, h = 23; /* odd sizes catch row-stride mistakes */
    uint8_t *img = gradient(w, h, 0);
    char path[4200];
    snprintf(path, sizeof path, "%s/round.png", marey_test_tmpdir());
    marey_error e = {0};
    assert_int_equal(marey_image_write_png(path, img, w, h, &e), MAREY_OK);
    marey_buffer back_buf;
    uint32_t bw = 0, bh = 0;
    assert_int_equal(marey_image_read_png(path, NULL, &back_buf, &bw, &bh, &e), MAREY_OK);
    const uint8_t *back = (const uint8_t *)back_buf.data;
    assert_int_equal(back_buf.size, (size_t)w * h * 4);
    assert_int_equal(bw, w);
    assert_int_equal(bh, h);
    /* PNG is lossless: every byte comes back. */
    assert_memory_equal(back, img, (size_t)w * h * 4);
    marey_image_diff d = marey_image_compare(img, back, w, h, 0);
    assert_true(isinf(d.psnr_db));
    assert_int_equal(d.max_abs, 0);
    marey_buffer_free(&back_buf);
    free(img);
}

static void test_png_errors(void **state)
{
    (void)state;
    marey_error e = {0};
    uint8_t px[4] = {0};
    assert_int_equal(marey_image_write_png("/nonexistent-dir/x.png", px, 1, 1, &e), MAREY_ERROR_IO);
    assert_string_equal(e.file, "/nonexistent-dir/x.png");
    marey_buffer out;
    uint32_t w, h;
    char path[4200];
    snprintf(path, sizeof path, "%s/not.png", marey_test_tmpdir());
    FILE *f = fopen(path, "wb");
    fputs("this is not a png", f);
    fclose(f);
    assert_int_equal(marey_image_read_png(path, NULL, &out, &w, &h, &e), MAREY_ERROR_IO);
    assert_null(out.data);
}

static void test_compare_metrics(void **state)
{
    (void)state;
    uint32_t w = 16, h = 16;
    uint8_t *a = gradient(w, h, 0), *b = gradient(w, h, 0);
    b[0] = (uint8_t)(b[0] + 40); /* one channel of one pixel */
    marey_image_diff d = marey_image_compare(a, b, w, h, 10);
    assert_int_equal(d.max_abs, 40);
    assert_near(d.mean_abs, 40.0 / (3.0 * w * h), 1e-12);
    assert_near(d.fraction_over, 1.0 / (w * h), 1e-12);
    /* MSE = 1600 / (3 w h); PSNR = 10 log10(255² / MSE) */
    assert_near(d.psnr_db, 10.0 * log10(255.0 * 255.0 * 3.0 * w * h / 1600.0), 1e-9);
    free(a);
    free(b);
}

static long file_size(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 ? (long)st.st_size : -1;
}

static void test_gif_animation(void **state)
{
    (void)state;
    uint32_t w = 64, h = 48;
    char path[4200];
    snprintf(path, sizeof path, "%s/anim.gif", marey_test_tmpdir());
    marey_video_writer *v = NULL;
    marey_error e = {0};
    assert_int_equal(marey_video_format_from_path(path), MAREY_VIDEO_GIF);
    assert_int_equal(marey_video_open(path, MAREY_VIDEO_AUTO, w, h, 30, &v, &e), MAREY_OK);
    for (int i = 0; i < 5; i++) {
        uint8_t *img = gradient(w, h, i);
        assert_int_equal(marey_video_add_frame(v, img, &e), MAREY_OK);
        free(img);
    }
    /* Until closed, only the temporary file exists: no half-written output. */
    assert_int_equal(file_size(path), -1);
    assert_int_equal(marey_video_close(v, &e), MAREY_OK);
    assert_true(file_size(path) > 100);
    FILE *f = fopen(path, "rb");
    char magic[6];
    assert_int_equal(fread(magic, 1, 6, f), 6);
    fclose(f);
    assert_memory_equal(magic, "GIF89a", 6);
}

static void test_video_abort_leaves_nothing(void **state)
{
    (void)state;
    char path[4200];
    snprintf(path, sizeof path, "%s/aborted.gif", marey_test_tmpdir());
    marey_video_writer *v = NULL;
    assert_int_equal(marey_video_open(path, MAREY_VIDEO_GIF, 8, 8, 10, &v, NULL), MAREY_OK);
    uint8_t img[8 * 8 * 4] = {0};
    assert_int_equal(marey_video_add_frame(v, img, NULL), MAREY_OK);
    marey_video_abort(v);
    assert_int_equal(file_size(path), -1);
    char tmp[4300];
    snprintf(tmp, sizeof tmp, "%s.tmp%ld", path, (long)getpid());
    assert_int_equal(file_size(tmp), -1);
}

static void test_png_sequence(void **state)
{
    (void)state;
    char pattern[4200], first[4200];
    snprintf(pattern, sizeof pattern, "%s/seq_%%03d.png", marey_test_tmpdir());
    snprintf(first, sizeof first, "%s/seq_001.png", marey_test_tmpdir());
    marey_video_writer *v = NULL;
    marey_error e = {0};
    assert_int_equal(marey_video_open(pattern, MAREY_VIDEO_AUTO, 4, 4, 24, &v, &e), MAREY_OK);
    uint8_t img[4 * 4 * 4] = {0};
    assert_int_equal(marey_video_add_frame(v, img, &e), MAREY_OK);
    assert_int_equal(marey_video_add_frame(v, img, &e), MAREY_OK);
    assert_int_equal(marey_video_close(v, &e), MAREY_OK);
    assert_true(file_size(first) > 0);
    /* a bad pattern (two conversions) is refused */
    snprintf(pattern, sizeof pattern, "%s/bad_%%d_%%d.png", marey_test_tmpdir());
    assert_int_equal(marey_video_open(pattern, MAREY_VIDEO_AUTO, 4, 4, 24, &v, &e), MAREY_OK);
    assert_int_not_equal(marey_video_add_frame(v, img, &e), MAREY_OK);
    marey_video_abort(v);
}

static void test_unknown_format(void **state)
{
    (void)state;
    marey_video_writer *v = NULL;
    marey_error e = {0};
    assert_int_equal(marey_video_open("out.xyz", MAREY_VIDEO_AUTO, 4, 4, 24, &v, &e),
                     MAREY_ERROR_INVALID_ARGUMENT);
    assert_null(v);
    assert_non_null(strstr(e.message, "format"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_png_round_trip),   cmocka_unit_test(test_png_errors),
        cmocka_unit_test(test_compare_metrics),  cmocka_unit_test(test_gif_animation),
        cmocka_unit_test(test_video_abort_leaves_nothing), cmocka_unit_test(test_png_sequence),
        cmocka_unit_test(test_unknown_format),
    };
    return marey_test_run(tests, NULL, NULL);
}
