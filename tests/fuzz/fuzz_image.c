/* libFuzzer target for texture decoding (marey_image_decode: PNG through libpng, JPEG
 * through libjpeg, told apart by their signatures).
 *
 * The input is decoded under small caps (512 × 512, 2^16 pixels), so that a header
 * claiming a huge image fails with MAREY_ERROR_LIMIT at once; on success every pixel is
 * read, so the sanitizers see a buffer shorter than width × height × 4. Then the same
 * input is decoded again with an allocator that fails one allocation (which one comes
 * from the input's length): the decode must then fail with MAREY_ERROR_OUT_OF_MEMORY or
 * succeed, and hand back every byte either way.
 * Seeds: tests/fuzz/corpus/image/ (PNG of every colour type, interlaced and 16-bit;
 * baseline, progressive, greyscale and CMYK JPEG; a few pixels each). */
#include "fuzz_alloc.h"
#include "marey/image.h"

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static volatile unsigned sink;

static void touch(const marey_decoded_image *img)
{
    const uint8_t *p = (const uint8_t *)img->pixels.data;
    unsigned acc = 0;
    size_t n = (size_t)img->width * img->height * 4;
    if (img->pixels.size != n) abort();
    for (size_t i = 0; i < n; i++) acc += p[i];
    sink = acc;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    marey_image_decode_options opts = {0};
    opts.max_width = 512;
    opts.max_height = 512;
    opts.max_pixels = (uint64_t)1 << 16;
    marey_decoded_image img;
    marey_error err;
    marey_result r = marey_image_decode(data, size, NULL, &opts, &img, &err);
    if (r == MAREY_OK) touch(&img);
    else if (img.pixels.data || img.width) abort(); /* a failure leaves the output empty */
    marey_decoded_image_free(&img);

    fuzz_failing f;
    opts.allocator = fuzz_failing_allocator(&f, 1 + size % 5);
    r = marey_image_decode(data, size, NULL, &opts, &img, &err);
    if (r == MAREY_OK) touch(&img);
    marey_decoded_image_free(&img);
    if (f.count >= f.fail_at && r != MAREY_ERROR_OUT_OF_MEMORY) abort();
    if (f.outstanding) abort(); /* leaked */
    return 0;
}
