/* libpng's memory from a marey_allocator, for the PNG writer (image.c) and decoder
 * (image_decode.c). libpng gives its malloc a size but its free none, so every block
 * carries its size in a 16-byte header (which keeps malloc's alignment). */
#ifndef MAREYI_PNG_INTERNAL_H
#define MAREYI_PNG_INTERNAL_H

#include "marey/core.h"

#include <png.h>
#include <stdbool.h>

/* The mem_ptr given to png_create_*_struct_2 with mareyi_png_alloc and mareyi_png_free. */
typedef struct mareyi_png_memory {
    marey_allocator allocator;
    bool oom; /* an allocation failed */
} mareyi_png_memory;

png_voidp mareyi_png_alloc(png_structp png, png_alloc_size_t size);
void mareyi_png_free(png_structp png, png_voidp ptr);

#endif
