/* SVG plots of curves (see marey/plot.h). */
#include "marey/plot.h"

#include "internal.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

typedef struct svgw {
    char *buf;
    size_t size, len;
} svgw;

static void w_printf(svgw *w, const char *fmt, ...) MAREYI_PRINTF(2, 3);

static void w_printf(svgw *w, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    bool room = w->buf && w->len < w->size;
    int n = vsnprintf(room ? w->buf + w->len : NULL, room ? w->size - w->len : 0, fmt, ap);
    va_end(ap);
    if (n > 0) w->len += (size_t)n;
}

static void w_escaped(svgw *w, const char *s)
{
    for (; *s; s++) {
        switch (*s) {
        case '&': w_printf(w, "&amp;"); break;
        case '<': w_printf(w, "&lt;"); break;
        case '>': w_printf(w, "&gt;"); break;
        case '"': w_printf(w, "&quot;"); break;
        case '\'': w_printf(w, "&apos;"); break;
        default: w_printf(w, "%c", *s);
        }
    }
}

static const uint32_t palette[] = {0x1f77b4, 0xd62728, 0x2ca02c, 0xff7f0e,
                                   0x9467bd, 0x8c564b, 0xe377c2, 0x17becf};
#define PALETTE_N (sizeof palette / sizeof palette[0])

/* ---- sampling ------------------------------------------------------------------------- */

/* Sample times: the uniform grid over [t0, t1] merged with every key time inside it,
 * each preceded by its left limit, so steps are drawn as vertical jumps and keys are hit
 * exactly. */
typedef struct sampler {
    const marey_curve *c;
    double t0, t1;
    uint32_t n, i; /* uniform index */
    uint32_t k;    /* next key */
    int left;      /* 1: the key's left limit is next */
} sampler;

static void sampler_init(sampler *s, const marey_curve *c, double t0, double t1, uint32_t n)
{
    s->c = c;
    s->t0 = t0;
    s->t1 = t1;
    s->n = n;
    s->i = 0;
    s->k = 0;
    s->left = 1;
    while (s->k < c->key_count && c->times[s->k] <= t0) s->k++;
}

static bool sampler_next(sampler *s, float *t)
{
    double tu = s->i <= s->n ? s->t0 + (s->t1 - s->t0) * s->i / s->n : INFINITY;
    double tk = s->k < s->c->key_count && s->c->times[s->k] < s->t1 ? s->c->times[s->k] : INFINITY;
    if (tu == INFINITY && tk == INFINITY) return false;
    if (tk <= tu) {
        if (s->left) {
            *t = nextafterf((float)tk, -INFINITY);
            s->left = 0;
        } else {
            *t = (float)tk;
            s->left = 1;
            s->k++;
            if (tu == tk) s->i++;
        }
        return true;
    }
    *t = (float)tu;
    s->i++;
    return true;
}

/* ---- layout ----------------------------------------------------------------------------- */

typedef struct panel {
    double x, y, w, h;        /* pixel rectangle of the plot area */
    double vmin, vmax;        /* value range */
    double tmin, tmax;
} panel;

static double px(const panel *p, double t) { return p->x + (t - p->tmin) / (p->tmax - p->tmin) * p->w; }
static double py(const panel *p, double v) { return p->y + p->h - (v - p->vmin) / (p->vmax - p->vmin) * p->h; }

/* A "nice" tick step (1, 2 or 5 times a power of ten) giving about `target` ticks. */
static double nice_step(double range, int target)
{
    double raw = range / target;
    double mag = pow(10.0, floor(log10(raw)));
    double norm = raw / mag;
    double m = norm < 1.5 ? 1 : norm < 3 ? 2 : norm < 7 ? 5 : 10;
    return m * mag;
}

static int decimals_for(double step)
{
    int d = (int)-floor(log10(step) + 1e-9);
    return d < 0 ? 0 : (d > 9 ? 9 : d);
}

static void extend(double *lo, double *hi, double v)
{
    if (!isfinite(v)) return;
    if (v < *lo) *lo = v;
    if (v > *hi) *hi = v;
}

/* Pads a range by 6% and makes a flat one visible. */
static void pad_range(double *lo, double *hi)
{
    if (!(*lo <= *hi)) {
        *lo = -1;
        *hi = 1;
        return;
    }
    double span = *hi - *lo;
    if (span < 1e-12 * (fabs(*lo) + fabs(*hi)) || span == 0) {
        double d = fabs(*lo) > 0 ? 0.5 * fabs(*lo) : 1.0;
        *lo -= d;
        *hi += d;
        return;
    }
    *lo -= 0.06 * span;
    *hi += 0.06 * span;
}

static void draw_axes(svgw *w, const panel *p, int clip_id, const char *x_label,
                      const char *y_label, bool x_labels)
{
    w_printf(w, "<rect x='%.2f' y='%.2f' width='%.2f' height='%.2f' fill='#fbfbfb' stroke='none'/>\n",
             p->x, p->y, p->w, p->h);
    w_printf(w, "<clipPath id='marey-clip%d'><rect x='%.2f' y='%.2f' width='%.2f' height='%.2f'/></clipPath>\n",
             clip_id, p->x, p->y, p->w, p->h);
    double ts = nice_step(p->tmax - p->tmin, 8), vs = nice_step(p->vmax - p->vmin, 6);
    int td = decimals_for(ts), vd = decimals_for(vs);
    w_printf(w, "<g font-family='sans-serif' font-size='11' fill='#333'>\n");
    for (double t = ceil(p->tmin / ts) * ts; t <= p->tmax + 1e-9 * ts; t += ts) {
        double x = px(p, t);
        double tv = fabs(t) < 1e-9 * ts ? 0.0 : t;
        w_printf(w, "<line x1='%.2f' y1='%.2f' x2='%.2f' y2='%.2f' stroke='#e4e4e4'/>\n", x, p->y, x, p->y + p->h);
        w_printf(w, "<line x1='%.2f' y1='%.2f' x2='%.2f' y2='%.2f' stroke='#333'/>\n", x, p->y + p->h, x, p->y + p->h + 5);
        if (x_labels)
            w_printf(w, "<text x='%.2f' y='%.2f' text-anchor='middle'>%.*f</text>\n", x, p->y + p->h + 18, td, tv);
    }
    for (double v = ceil(p->vmin / vs) * vs; v <= p->vmax + 1e-9 * vs; v += vs) {
        double y = py(p, v);
        double vv = fabs(v) < 1e-9 * vs ? 0.0 : v;
        w_printf(w, "<line x1='%.2f' y1='%.2f' x2='%.2f' y2='%.2f' stroke='%s'/>\n", p->x, y, p->x + p->w, y,
                 vv == 0.0 ? "#b0b0b0" : "#e4e4e4");
        w_printf(w, "<line x1='%.2f' y1='%.2f' x2='%.2f' y2='%.2f' stroke='#333'/>\n", p->x - 5, y, p->x, y);
        w_printf(w, "<text x='%.2f' y='%.2f' text-anchor='end'>%.*f</text>\n", p->x - 8, y + 4, vd, vv);
    }
    w_printf(w, "<rect x='%.2f' y='%.2f' width='%.2f' height='%.2f' fill='none' stroke='#333'/>\n", p->x,
             p->y, p->w, p->h);
    if (x_labels && x_label) {
        w_printf(w, "<text x='%.2f' y='%.2f' text-anchor='middle' font-size='12'>", p->x + p->w / 2, p->y + p->h + 36);
        w_escaped(w, x_label);
        w_printf(w, "</text>\n");
    }
    if (y_label) {
        w_printf(w, "<text transform='translate(%.2f %.2f) rotate(-90)' text-anchor='middle' font-size='12'>",
                 p->x - 52, p->y + p->h / 2);
        w_escaped(w, y_label);
        w_printf(w, "</text>\n");
    }
    w_printf(w, "</g>\n");
}

static const char *comp_suffix(uint32_t dim, uint32_t i, char *buf, size_t size)
{
    static const char *const xyzw[4] = {".x", ".y", ".z", ".w"};
    if (dim == 1) return "";
    if (dim <= 4) return xyzw[i];
    snprintf(buf, size, "[%u]", i);
    return buf;
}

/* Characters (UTF-8 code points) in s. */
static size_t utf8_length(const char *s)
{
    size_t n = 0;
    for (; *s; s++) n += ((unsigned char)*s & 0xC0) != 0x80;
    return n;
}

/* Shortens s in place to at most max characters by replacing its middle with "…", which
 * keeps what tells curves apart: the joint's name at the front and the channel at the end.
 * Cuts only between UTF-8 code points. The result may be one byte longer than s (two
 * one-byte characters give way to the three-byte ellipsis): s needs that room. */
static void elide_middle(char *s, size_t max)
{
    size_t n = utf8_length(s);
    if (n <= max || max < 5) return;
    size_t keep_tail = (max - 1) / 2, keep_head = max - 1 - keep_tail;
    char *p = s;
    for (size_t c = 0; c < keep_head; c++)
        do p++; while (((unsigned char)*p & 0xC0) == 0x80);
    const char *q = s;
    for (size_t c = 0; c < n - keep_tail; c++)
        do q++; while (((unsigned char)*q & 0xC0) == 0x80);
    static const char ellipsis[] = "\xe2\x80\xa6";
    size_t tail = strlen(q);
    memmove(p + 3, q, tail + 1);
    memcpy(p, ellipsis, 3);
}

/* One polyline per component, broken at non-finite values. */
static void draw_component(svgw *w, const panel *p, const marey_curve *c, uint32_t comp,
                           uint32_t samples, bool derivative, uint32_t color, int clip_id)
{
    float value[MAREY_PLOT_MAX_DIM], deriv[MAREY_PLOT_MAX_DIM];
    marey_curve_cursor cur = {0};
    sampler s;
    sampler_init(&s, c, p->tmin, p->tmax, samples);
    float t;
    bool open = false;
    w_printf(w, "<g clip-path='url(#marey-clip%d)' fill='none' stroke='#%06x' stroke-width='%s' "
                "stroke-linejoin='round'>\n",
             clip_id, (unsigned)color, derivative ? "1.5" : "2");
    while (sampler_next(&s, &t)) {
        marey_curve_eval(c, t, &cur, value, derivative ? deriv : NULL);
        double v = derivative ? deriv[comp] : value[comp];
        if (!isfinite(v)) {
            if (open) w_printf(w, "'/>\n");
            open = false;
            continue;
        }
        if (!open) w_printf(w, "<polyline points='");
        w_printf(w, "%s%.2f,%.2f", open ? " " : "", px(p, t), py(p, v));
        open = true;
    }
    if (open) w_printf(w, "'/>\n");
    w_printf(w, "</g>\n");
}

/* The in and out handle of key k, component i, as drawn; false where no segment on that
 * side uses one. */
static bool handle_of(const marey_curve *c, uint32_t k, uint32_t i, int side, double *ht, double *hv)
{
    uint32_t n = c->key_count, dim = c->dim;
    if (side == 0 && k == 0) return false;
    if (side == 1 && k + 1 >= n) return false;
    uint32_t seg = side == 0 ? k - 1 : k;
    marey_interp m = c->key_interp ? (marey_interp)c->key_interp[seg] : c->interp;
    size_t at = (size_t)k * dim + i;
    double tk = c->times[k], vk = c->values[at];
    if (m == MAREY_INTERP_HERMITE && c->in_tangents && c->out_tangents) {
        double h = side == 0 ? tk - c->times[k - 1] : c->times[k + 1] - tk;
        double m0 = side == 0 ? c->in_tangents[at] : c->out_tangents[at];
        /* A third of the interval: where the equivalent Bézier handle sits. */
        *ht = side == 0 ? tk - h / 3 : tk + h / 3;
        *hv = side == 0 ? vk - m0 * h / 3 : vk + m0 * h / 3;
        return true;
    }
    if (m == MAREY_INTERP_BEZIER && c->handles) {
        *ht = c->handles[at * 4 + (size_t)side * 2];
        *hv = c->handles[at * 4 + (size_t)side * 2 + 1];
        return true;
    }
    return false;
}

/* How keys are marked at a given density. A key marker is a circle 7.2 px across with
 * its stroke: closer than 9 px apart (mocap: one key per frame), circles merge into a
 * thick band that hides the curve. Keys 3 to 9 px apart get small dots a third of their
 * spacing across, and handles are left out; closer than 3 px, no marker can be told from
 * its neighbours and none is drawn (the legend says so). */
typedef enum key_marks { KEY_MARKS_CIRCLES, KEY_MARKS_DOTS, KEY_MARKS_NONE } key_marks;

static double key_spacing(const panel *p, const marey_curve *c)
{
    uint32_t in = 0;
    for (uint32_t k = 0; k < c->key_count; k++) in += c->times[k] >= p->tmin && c->times[k] <= p->tmax;
    return in > 1 ? p->w / (double)(in - 1) : INFINITY;
}

static key_marks key_marks_for(double spacing)
{
    return spacing >= 9 ? KEY_MARKS_CIRCLES : spacing >= 3 ? KEY_MARKS_DOTS : KEY_MARKS_NONE;
}

static void draw_keys(svgw *w, const panel *p, const marey_curve *c, uint32_t comp, uint32_t color,
                      bool keys, bool handles, int clip_id)
{
    double spacing = key_spacing(p, c);
    key_marks marks = key_marks_for(spacing);
    if (marks != KEY_MARKS_CIRCLES) handles = false;
    if (marks == KEY_MARKS_NONE) keys = false;
    if (!keys && !handles) return;
    w_printf(w, "<g clip-path='url(#marey-clip%d)'>\n", clip_id);
    for (uint32_t k = 0; k < c->key_count; k++) {
        double tk = c->times[k], vk = c->values[(size_t)k * c->dim + comp];
        if (tk < p->tmin || tk > p->tmax) continue;
        if (handles) {
            for (int side = 0; side < 2; side++) {
                double ht, hv;
                if (!handle_of(c, k, comp, side, &ht, &hv)) continue;
                w_printf(w, "<line x1='%.2f' y1='%.2f' x2='%.2f' y2='%.2f' stroke='#%06x' "
                            "stroke-opacity='0.55' stroke-width='1'/>",
                         px(p, tk), py(p, vk), px(p, ht), py(p, hv), (unsigned)color);
                w_printf(w, "<rect x='%.2f' y='%.2f' width='5' height='5' fill='#%06x' fill-opacity='0.7'/>\n",
                         px(p, ht) - 2.5, py(p, hv) - 2.5, (unsigned)color);
            }
        }
        if (keys && marks == KEY_MARKS_CIRCLES)
            w_printf(w, "<circle cx='%.2f' cy='%.2f' r='3.6' fill='white' stroke='#%06x' stroke-width='1.8'/>\n",
                     px(p, tk), py(p, vk), (unsigned)color);
        else if (keys)
            w_printf(w, "<circle cx='%.2f' cy='%.2f' r='%.2f' fill='#%06x'/>\n", px(p, tk), py(p, vk),
                     spacing / 6.0, (unsigned)color);
    }
    w_printf(w, "</g>\n");
}

marey_result marey_plot_svg(const marey_plot_curve *curves, uint32_t count,
                            const marey_plot_options *options, char *buf, size_t size,
                            size_t *length, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    static const marey_plot_options defaults = {0};
    const marey_plot_options *o = options ? options : &defaults;
    if (length) *length = 0;
    if (!curves || count == 0) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no curve to plot");
    for (uint32_t j = 0; j < count; j++) {
        marey_error e = {0};
        marey_result r = marey_curve_validate(curves[j].curve, &e);
        if (r) return mareyi_fail(error, r, "curve %u (%s): %s", j, curves[j].name ? curves[j].name : "", e.message);
        if (curves[j].curve->dim > MAREY_PLOT_MAX_DIM)
            return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED, "curve %u has %u components; the plot draws up to %d",
                               j, curves[j].curve->dim, MAREY_PLOT_MAX_DIM);
    }
    uint32_t samples = o->samples ? o->samples : 600;
    if (samples > 1000000) samples = 1000000;
    double width = o->width ? o->width : 860;
    double height = o->height ? o->height : (o->derivative ? 640 : 440);

    /* Time range. */
    double tmin = o->t_min, tmax = o->t_max;
    if (!(tmax > tmin)) {
        tmin = INFINITY;
        tmax = -INFINITY;
        for (uint32_t j = 0; j < count; j++) {
            const marey_curve *c = curves[j].curve;
            extend(&tmin, &tmax, c->times[0]);
            extend(&tmin, &tmax, c->times[c->key_count - 1]);
        }
        double span = tmax - tmin;
        if (!(span > 0)) span = 2.0;
        tmin -= 0.04 * span;
        tmax += 0.04 * span;
    }

    /* Value ranges from the samples (and the keys and handles that are drawn). */
    double vlo = INFINITY, vhi = -INFINITY, dlo = INFINITY, dhi = -INFINITY;
    float value[MAREY_PLOT_MAX_DIM], deriv[MAREY_PLOT_MAX_DIM];
    for (uint32_t j = 0; j < count; j++) {
        const marey_curve *c = curves[j].curve;
        marey_curve_cursor cur = {0};
        sampler s;
        sampler_init(&s, c, tmin, tmax, samples);
        float t;
        while (sampler_next(&s, &t)) {
            marey_curve_eval(c, t, &cur, value, deriv);
            for (uint32_t i = 0; i < c->dim; i++) {
                extend(&vlo, &vhi, value[i]);
                extend(&dlo, &dhi, deriv[i]);
            }
        }
        for (uint32_t k = 0; k < c->key_count; k++) {
            if (c->times[k] < tmin || c->times[k] > tmax) continue;
            for (uint32_t i = 0; i < c->dim; i++) {
                extend(&vlo, &vhi, c->values[(size_t)k * c->dim + i]);
                double ht, hv;
                for (int side = 0; side < 2 && !o->hide_tangents; side++)
                    if (handle_of(c, k, i, side, &ht, &hv)) extend(&vlo, &vhi, hv);
            }
        }
    }
    pad_range(&vlo, &vhi);
    pad_range(&dlo, &dhi);

    /* The legend's column is as wide as its longest label (up to 40 % of the picture;
     * longer labels lose their middle to an ellipsis): 12 px sans-serif averages under
     * 7 px per character. */
    size_t longest = 0;
    for (uint32_t j = 0; j < count && !o->hide_legend; j++) {
        char sb[24];
        size_t n = curves[j].name ? utf8_length(curves[j].name) : 12;
        n += strlen(comp_suffix(curves[j].curve->dim, curves[j].curve->dim - 1, sb, sizeof sb));
        if (n > longest) longest = n;
    }
    const double char_w = 7.0, legend_max = 0.4 * width;
    double right = o->hide_legend ? 24 : fmax(170, 14 + 28 + char_w * (double)longest + 12);
    if (right > legend_max) right = legend_max;
    size_t label_max = o->hide_legend ? 0 : (size_t)((right - 14 - 28 - 12) / char_w);
    const double left = 78, top = o->title ? 40 : 18;
    const double bottom = 50, gap = 34;
    double plot_h = height - top - bottom;
    panel pv, pd;
    pv.x = pd.x = left;
    pv.w = pd.w = width - left - right;
    pv.tmin = pd.tmin = tmin;
    pv.tmax = pd.tmax = tmax;
    if (o->derivative) {
        pv.h = (plot_h - gap) * 0.62;
        pd.h = plot_h - gap - pv.h;
    } else {
        pv.h = plot_h;
        pd.h = 0;
    }
    pv.y = top;
    pd.y = top + pv.h + gap;
    pv.vmin = vlo;
    pv.vmax = vhi;
    pd.vmin = dlo;
    pd.vmax = dhi;
    if (pv.w < 10 || pv.h < 10)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "the picture is too small for the plot");

    svgw w = {buf, size, 0};
    w_printf(&w, "<?xml version='1.0' encoding='UTF-8'?>\n");
    w_printf(&w, "<svg xmlns='http://www.w3.org/2000/svg' width='%.0f' height='%.0f' viewBox='0 0 %.0f %.0f'>\n",
             width, height, width, height);
    w_printf(&w, "<rect width='100%%' height='100%%' fill='white'/>\n");
    if (o->title) {
        w_printf(&w, "<text x='%.2f' y='24' font-family='sans-serif' font-size='15' font-weight='bold' "
                     "text-anchor='middle' fill='#222'>",
                 left + pv.w / 2);
        w_escaped(&w, o->title);
        w_printf(&w, "</text>\n");
    }
    const char *xl = o->x_label ? o->x_label : "time (s)";
    const char *yl = o->y_label ? o->y_label : "value";
    draw_axes(&w, &pv, 0, xl, yl, !o->derivative);
    if (o->derivative) draw_axes(&w, &pd, 1, xl, "d/dt (per s)", true);

    uint32_t slot = 0, entries = 0, unlisted = 0;
    for (uint32_t j = 0; j < count; j++) entries += curves[j].curve->dim;
    /* Entries 18 px apart; those that do not fit beside the plot are counted instead. */
    uint32_t room = (uint32_t)fmax(1, (plot_h - 18) / 18);
    double ly = top + 12;
    double densest = INFINITY;
    for (uint32_t j = 0; j < count; j++) {
        const marey_curve *c = curves[j].curve;
        for (uint32_t i = 0; i < c->dim; i++, slot++) {
            uint32_t color = curves[j].color && c->dim == 1 ? curves[j].color : palette[slot % PALETTE_N];
            draw_component(&w, &pv, c, i, samples, false, color, 0);
            if (o->derivative) draw_component(&w, &pd, c, i, samples, true, color, 1);
            if (!o->hide_keys || !o->hide_tangents)
                draw_keys(&w, &pv, c, i, color, !o->hide_keys, !o->hide_tangents, 0);
            densest = fmin(densest, key_spacing(&pv, c));
            if (!o->hide_legend && slot >= room - (entries > room ? 1 : 0)) {
                unlisted++;
            } else if (!o->hide_legend) {
                char sb[24], nb[32], label[512];
                double lx = pv.x + pv.w + 14;
                w_printf(&w, "<line x1='%.2f' y1='%.2f' x2='%.2f' y2='%.2f' stroke='#%06x' stroke-width='2.5'/>",
                         lx, ly, lx + 22, ly, (unsigned)color);
                w_printf(&w, "<text x='%.2f' y='%.2f' font-family='sans-serif' font-size='12' fill='#222'>", lx + 28, ly + 4);
                if (!curves[j].name) snprintf(nb, sizeof nb, "curve %u", j);
                /* Room for elide_middle: its ellipsis (3 bytes) may replace only 2. */
                snprintf(label, sizeof label - 2, "%s%s", curves[j].name ? curves[j].name : nb,
                         comp_suffix(c->dim, i, sb, sizeof sb));
                elide_middle(label, label_max);
                w_escaped(&w, label);
                w_printf(&w, "</text>\n");
                ly += 18;
            }
        }
    }
    if (!o->hide_legend && unlisted) {
        w_printf(&w, "<text x='%.2f' y='%.2f' font-family='sans-serif' font-size='12' fill='#555'>"
                     "and %u more</text>\n", pv.x + pv.w + 14, ly + 4, unlisted);
        ly += 18;
    }
    if (!o->hide_legend && !o->hide_keys && key_marks_for(densest) != KEY_MARKS_CIRCLES) {
        w_printf(&w, "<text x='%.2f' y='%.2f' font-family='sans-serif' font-size='11' fill='#555'>"
                     "%s</text>\n", pv.x + pv.w + 14, ly + 8,
                 key_marks_for(densest) == KEY_MARKS_DOTS ? "keys as dots (dense)"
                                                          : "keys too dense to mark");
    }
    w_printf(&w, "</svg>\n");
    if (length) *length = w.len;
    if (!buf || w.len + 1 > size) return MAREY_ERROR_BUFFER_TOO_SMALL;
    return MAREY_OK;
}
