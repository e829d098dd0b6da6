/* The viewer's internals: segment lists for the overlay and the bitmap font. */
#ifndef MAREYV_VIEWER_INTERNAL_H
#define MAREYV_VIEWER_INTERNAL_H

#include "viewer.h"

#include <stdbool.h>
#include <stdint.h>

/* Glyphs are 3 × 5 pixels of `scale` screen pixels each, 4 apart. */
#define MAREYV_GLYPH_ADVANCE 4.0f
#define MAREYV_GLYPH_HEIGHT 5.0f

/* Overlay segments (x, y, 0 per end point), grown as needed and kept between frames. */
typedef struct mareyv_lines {
    float *points;
    uint32_t count, capacity; /* segments */
    bool failed;              /* an allocation failed: some segments are missing */
} mareyv_lines;

void mareyv_lines_add(mareyv_lines *l, float x0, float y0, float x1, float y1);
void mareyv_lines_free(mareyv_lines *l);

/* Appends the runs of `s` with its top-left corner at (x, y); draw them with width `scale`. */
void mareyv_text(mareyv_lines *out, const char *s, float x, float y, float scale);
float mareyv_text_width(const char *s, float scale);

#endif
