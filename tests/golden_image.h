/* Golden images (the PNG files in tests/golden): a rendered frame against its file, within the
 * caller's tolerances (a pixel differs when some channel is more than `threshold` of 255
 * away; a frame matches when at most `max_fraction` of its pixels differ and the mean
 * difference is at most `max_mean` levels). With MAREY_UPDATE_GOLDEN=1 in the environment
 * the frame is written into the source tree instead of compared.
 *
 * Header-only (static functions), included after test_common.h by the tests that link the
 * render tier. */
#ifndef MAREY_TEST_GOLDEN_IMAGE_H
#define MAREY_TEST_GOLDEN_IMAGE_H

#include "test_common.h"

#include "marey/image.h"

#include <stdlib.h>
#include <string.h>

/* True when the w × h RGBA frame img matches tests/golden/<stem>.png (or was written to
 * it). A missing or unreadable file, or one of another size, fails the test; a frame that
 * differs is kept as <tmpdir>/<stem>_actual.png, said, and gives false. */
static bool golden_image_matches(const char *stem, const uint8_t *img, uint32_t w, uint32_t h,
                                 uint32_t threshold, double max_fraction, double max_mean)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/tests/golden/%s.png", MAREY_SOURCE_DIR, stem);
    const char *update = getenv("MAREY_UPDATE_GOLDEN");
    marey_error e = {0};
    if (update && update[0] && strcmp(update, "0")) {
        assert_int_equal(marey_image_write_png(path, img, w, h, &e), MAREY_OK);
        print_message("wrote %s\n", path);
        return true;
    }
    marey_buffer ref;
    uint32_t rw = 0, rh = 0;
    if (marey_image_read_png(path, NULL, &ref, &rw, &rh, &e) != MAREY_OK)
        fail_msg("%s: %s (MAREY_UPDATE_GOLDEN=1 writes it)", path, e.message);
    assert_int_equal(rw, w);
    assert_int_equal(rh, h);
    marey_image_diff d = marey_image_compare(img, (const uint8_t *)ref.data, w, h, threshold);
    marey_buffer_free(&ref);
    bool ok = d.fraction_over <= max_fraction && d.mean_abs <= max_mean;
    print_message("%-24s mean %.3f  psnr %.1f dB  max %u  over %.4f%%  %s\n", stem, d.mean_abs, d.psnr_db,
                  d.max_abs, 100 * d.fraction_over, ok ? "ok" : "DIFFERS");
    if (!ok) {
        char out[4200];
        snprintf(out, sizeof out, "%s/%s_actual.png", marey_test_tmpdir(), stem);
        marey_image_write_png(out, img, w, h, NULL);
        print_message("  %s differs from %s; the frame rendered now is %s\n", stem, path, out);
    }
    return ok;
}

#endif
