/* 3D paths: non-uniform Catmull-Rom through points, arc-length reparameterisation.
 *
 * Each segment P1 → P2 (with neighbours P0, P3 and knots t_i+1 = t_i + |P_i+1 − P_i|^α)
 * is written in Hermite form on u in [0, 1] with the tangents of the Barry–Goldman
 * pyramid (Yuksel, Schaefer & Keyser 2011, eq. 2 differentiated at the segment ends):
 *   m1 = (t2 − t1) [ (P1 − P0)/(t1 − t0) − (P2 − P0)/(t2 − t0) + (P2 − P1)/(t2 − t1) ]
 *   m2 = (t2 − t1) [ (P2 − P1)/(t2 − t1) − (P3 − P1)/(t3 − t1) + (P3 − P2)/(t3 − t2) ]
 * The ends get phantom points reflected through the end points (P_−1 = 2 P0 − P1).
 */
#include "marey/path.h"

#include "internal.h"

#include <math.h>
#include <string.h>

static marey_vec3 path_point(const marey_path *p, int32_t i)
{
    int32_t n = (int32_t)p->point_count;
    if (i < 0) return marey_vec3_sub(marey_vec3_scale(p->points[0], 2.0f), p->points[1]);
    if (i >= n) return marey_vec3_sub(marey_vec3_scale(p->points[n - 1], 2.0f), p->points[n - 2]);
    return p->points[i];
}

static double knot_step(marey_vec3 a, marey_vec3 b, double alpha)
{
    double dx = (double)b.x - a.x, dy = (double)b.y - a.y, dz = (double)b.z - a.z;
    double d2 = dx * dx + dy * dy + dz * dz;
    return alpha == 0.0 ? 1.0 : pow(d2, 0.5 * alpha);
}

/* Hermite data of segment k: end points and u-tangents, in double. */
typedef struct segment {
    double p1[3], p2[3], m1[3], m2[3];
} segment;

static void segment_of(const marey_path *p, uint32_t k, segment *s)
{
    marey_vec3 P[4];
    for (int j = 0; j < 4; j++) P[j] = path_point(p, (int32_t)k - 1 + j);
    double a = p->alpha;
    double d01 = knot_step(P[0], P[1], a), d12 = knot_step(P[1], P[2], a),
           d23 = knot_step(P[2], P[3], a);
    const float *f[4] = {&P[0].x, &P[1].x, &P[2].x, &P[3].x};
    for (int c = 0; c < 3; c++) {
        double x0 = f[0][c], x1 = f[1][c], x2 = f[2][c], x3 = f[3][c];
        s->p1[c] = x1;
        s->p2[c] = x2;
        s->m1[c] = d12 * ((x1 - x0) / d01 - (x2 - x0) / (d01 + d12) + (x2 - x1) / d12);
        s->m2[c] = d12 * ((x2 - x1) / d12 - (x3 - x1) / (d12 + d23) + (x3 - x2) / d23);
    }
}

static void segment_eval(const segment *s, double u, double pos[3], double der[3])
{
    double u2 = u * u, u3 = u2 * u;
    double h00 = 2 * u3 - 3 * u2 + 1, h01 = 1 - h00, h10 = u3 - 2 * u2 + u, h11 = u3 - u2;
    double d00 = 6 * u2 - 6 * u, d10 = 3 * u2 - 4 * u + 1, d11 = 3 * u2 - 2 * u;
    for (int c = 0; c < 3; c++) {
        if (pos) pos[c] = h00 * s->p1[c] + h01 * s->p2[c] + h10 * s->m1[c] + h11 * s->m2[c];
        if (der) der[c] = d00 * (s->p1[c] - s->p2[c]) + d10 * s->m1[c] + d11 * s->m2[c];
    }
}

static double speed_at(const segment *s, double u)
{
    double d[3];
    segment_eval(s, u, NULL, d);
    return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

/* ∫_a^b |C'(u)| du by 5-point Gauss–Legendre: exact for polynomials of degree 9, so for
 * a table step of 1/16 of a smooth segment the error is far below float resolution. */
static double arc_length(const segment *s, double a, double b)
{
    static const double x[5] = {0.0, -0.5384693101056831, 0.5384693101056831,
                                -0.9061798459386640, 0.9061798459386640};
    static const double w[5] = {0.5688888888888889, 0.4786286704993665, 0.4786286704993665,
                                0.2369268850561891, 0.2369268850561891};
    double h = 0.5 * (b - a), m = 0.5 * (a + b), sum = 0;
    for (int i = 0; i < 5; i++) sum += w[i] * speed_at(s, m + h * x[i]);
    return sum * h;
}

marey_result marey_path_init(marey_path *path, const marey_vec3 *points, uint32_t point_count,
                             const marey_path_options *options, float *table, size_t table_size,
                             marey_error *error)
{
    if (!path || !points || !table)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "NULL argument");
    memset(path, 0, sizeof *path);
    if (point_count < 2)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "a path needs at least 2 points");
    if (table_size < (size_t)(point_count - 1) + 1 || (table_size - 1) % (point_count - 1) != 0)
        return mareyi_fail(error, MAREY_ERROR_BUFFER_TOO_SMALL,
                           "table_size %zu is not MAREY_PATH_TABLE_SIZE(%u, samples)", table_size,
                           point_count);
    for (uint32_t i = 0; i < point_count; i++) {
        marey_vec3 q = points[i];
        if (!isfinite(q.x) || !isfinite(q.y) || !isfinite(q.z))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "point %u is not finite", i);
        if (i > 0 && marey_vec3_distance(q, points[i - 1]) == 0.0f)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "points %u and %u coincide (the knot interval would be 0)", i - 1, i);
    }
    float alpha = options && options->alpha != 0.0f ? options->alpha : 0.5f;
    if (alpha < 0.0f) alpha = 0.0f;
    path->points = points;
    path->point_count = point_count;
    path->alpha = alpha;
    path->table = table;
    path->samples = (uint32_t)((table_size - 1) / (point_count - 1));
    double total = 0;
    table[0] = 0.0f;
    for (uint32_t k = 0; k + 1 < point_count; k++) {
        segment s;
        segment_of(path, k, &s);
        for (uint32_t j = 0; j < path->samples; j++) {
            double a = (double)j / path->samples, b = (double)(j + 1) / path->samples;
            total += arc_length(&s, a, b);
            table[(size_t)k * path->samples + j + 1] = (float)total;
        }
    }
    path->length = (float)total;
    return MAREY_OK;
}

float marey_path_length(const marey_path *path) { return path->length; }

/* Segment index and local parameter of a global u. */
static uint32_t split_param(const marey_path *p, double u, double *local)
{
    double last = (double)(p->point_count - 1);
    if (!(u > 0)) u = 0;
    if (u > last) u = last;
    uint32_t k = (uint32_t)u;
    if (k >= p->point_count - 1) k = p->point_count - 2;
    *local = u - k;
    return k;
}

void marey_path_eval(const marey_path *path, float u, marey_vec3 *point, marey_vec3 *derivative)
{
    double local, pos[3], der[3];
    uint32_t k = split_param(path, u, &local);
    segment s;
    segment_of(path, k, &s);
    segment_eval(&s, local, pos, der);
    if (point) *point = marey_vec3_make((float)pos[0], (float)pos[1], (float)pos[2]);
    if (derivative) *derivative = marey_vec3_make((float)der[0], (float)der[1], (float)der[2]);
}

float marey_path_param_at_distance(const marey_path *path, float sf)
{
    double s = sf;
    if (!(s > 0)) return 0.0f;
    if (s >= path->length) return (float)(path->point_count - 1);
    /* The table entry at or below s ... */
    size_t n = (size_t)(path->point_count - 1) * path->samples;
    size_t lo = 0, hi = n; /* table[lo] <= s < table[hi] */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (path->table[mid] <= s)
            lo = mid;
        else
            hi = mid;
    }
    uint32_t k = (uint32_t)(lo / path->samples);
    if (k >= path->point_count - 1) k = path->point_count - 2;
    double step = 1.0 / path->samples;
    double ua = (double)(lo - (size_t)k * path->samples) * step, ub = ua + step;
    if (ub > 1.0) ub = 1.0;
    segment seg;
    segment_of(path, k, &seg);
    double sa = path->table[lo], target = s - sa;
    double span = (double)path->table[hi] - sa;
    /* ... then Newton on L(u) = ∫ |C'|, from the linear guess within the table step,
     * safeguarded by bisection: |C'| is smooth and nonzero inside a segment of distinct
     * points, so two or three steps reach float precision. */
    /* Stop at 1e-9 of the length: a hundred times below the float resolution of s. */
    double tol = 1e-9 * (double)path->length;
    double lo_u = ua, hi_u = ub;
    double u = span > 0 ? ua + (ub - ua) * (target / span) : ua;
    for (int it = 0; it < 20; it++) {
        double f = arc_length(&seg, ua, u) - target;
        if (fabs(f) <= tol) break;
        if (f < 0)
            lo_u = u;
        else
            hi_u = u;
        double d = speed_at(&seg, u);
        double next = d > 0 ? u - f / d : -1;
        u = (next > lo_u && next < hi_u) ? next : 0.5 * (lo_u + hi_u);
        if (hi_u - lo_u < 1e-15) break;
    }
    return (float)((double)k + u);
}

void marey_path_at_distance(const marey_path *path, float s, marey_vec3 *point, marey_vec3 *tangent)
{
    float u = marey_path_param_at_distance(path, s);
    marey_vec3 d;
    marey_path_eval(path, u, point, &d);
    if (tangent) {
        marey_vec3 fallback = marey_vec3_normalize_or(
            marey_vec3_sub(path->points[1], path->points[0]), marey_vec3_make(1, 0, 0));
        *tangent = marey_vec3_normalize_or(d, fallback);
    }
}

void marey_path_at_pace(const marey_path *path, float f, marey_ease ease, marey_vec3 *point,
                        marey_vec3 *tangent, float *speed)
{
    float de;
    float e = marey_ease_eval(ease, f, &de);
    marey_path_at_distance(path, e * path->length, point, tangent);
    if (speed) *speed = de * path->length;
}
