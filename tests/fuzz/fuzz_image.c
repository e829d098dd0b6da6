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

typedef struct failing {
    size_t count, fail_at, outstanding;
} failing;

static void *f_alloc(void *user, size_t size)
{
    failing *f = (failing *)user;
    if (++f->count == f->fail_at) return NULL;
    unsigned char *p = (unsigned char *)malloc(16 + (size ? size : 1));
    if (!p) return NULL;
    memcpy(p, &size, sizeof size);
    f->outstanding += size;
    return p + 16;
}

static void f_free(void *user, void *ptr, size_t size)
{
    failing *f = (failing *)user;
    if (!ptr) return;
    unsigned char *p = (unsigned char *)ptr - 16;
    size_t real;
    memcpy(&real, p, sizeof real);
    if (real != size) abort();
    f->outstanding -= real;
    free(p);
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

    failing f = {0, 1 + size % 5, 0};
    opts.allocator.alloc_fn = f_alloc;
    opts.allocator.free_fn = f_free;
    opts.allocator.user = &f;
    r = marey_image_decode(data, size, NULL, &opts, &img, &err);
    if (r == MAREY_OK) touch(&img);
    marey_decoded_image_free(&img);
    if (f.count >= f.fail_at && r != MAREY_ERROR_OUT_OF_MEMORY) abort();
    if (f.outstanding) abort(); /* leaked */
    return 0;
}
