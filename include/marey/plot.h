/* marey/plot.h — curves drawn to SVG: axes with ticks, the curves, their keys and tangent
 * handles, optionally the derivative in a second panel.
 *
 * The plotter evaluates the curves itself (at any time, with the keys' exact times and
 * their left limits added to the uniform samples so steps and corners stay sharp) and
 * writes text into a caller-owned buffer; it allocates nothing. Call it once with
 * buf = NULL to learn the length, then with a buffer of length + 1 bytes:
 *
 *     size_t len = 0;
 *     marey_plot_svg(curves, n, &opts, NULL, 0, &len, NULL);   // MAREY_ERROR_BUFFER_TOO_SMALL
 *     char *svg = malloc(len + 1);
 *     marey_plot_svg(curves, n, &opts, svg, len + 1, &len, &err); // MAREY_OK
 */
#ifndef MAREY_PLOT_H
#define MAREY_PLOT_H

#include "marey/core.h"
#include "marey/curve.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Components per curve the plotter can draw (quaternions, vec3, a few morph weights). */
#define MAREY_PLOT_MAX_DIM 64

typedef struct marey_plot_curve {
    const marey_curve *curve;
    const char *name;   /* legend text (XML-escaped here); NULL: "curve N" */
    uint32_t color;     /* 0xRRGGBB; 0 takes the next colour of the palette */
} marey_plot_curve;

/* Zero-initialised: 860 wide, 440 high (640 with the derivative panel), 600 samples,
 * keys, handles and legend shown, the keys' time range plus 4% on each side. */
typedef struct marey_plot_options {
    MAREY_OPTIONS_BEGIN
    uint32_t width, height;
    uint32_t samples;
    bool derivative;    /* add a panel with d(value)/dt */
    bool hide_keys;
    bool hide_tangents; /* tangent handles (Hermite: a third of the interval; Bézier: the handles) */
    bool hide_legend;
    float t_min, t_max; /* both 0: automatic */
    const char *title;   /* NULL: none */
    const char *x_label; /* NULL: "time (s)" */
    const char *y_label; /* NULL: "value" */
    MAREY_OPTIONS_END
} marey_plot_options;

/* Writes the SVG document. `length` receives its length in bytes (without the NUL).
 * Returns MAREY_ERROR_BUFFER_TOO_SMALL when size < length + 1 (buf may then be NULL).
 * Fails on an invalid curve (the error names it) or one of more than MAREY_PLOT_MAX_DIM
 * components. `options` may be NULL. */
MAREY_API marey_result marey_plot_svg(const marey_plot_curve *curves, uint32_t count,
                                      const marey_plot_options *options, char *buf, size_t size,
                                      size_t *length, marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_PLOT_H */
