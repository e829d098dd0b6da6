/* Procedural meshes for the weights and implicit skinning tests and benchmarks: closed
 * tubes swept along a path (a straight cylinder, a U-shaped pair of fingers). Header-only
 * so bench/ can include it too. */
#ifndef MAREY_WEIGHTS_FIXTURES_H
#define MAREY_WEIGHTS_FIXTURES_H

#include "marey/math.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>

typedef struct fixture_mesh {
    uint32_t vertex_count, triangle_count;
    float *positions;
    uint32_t *indices;
} fixture_mesh;

static inline void fixture_mesh_free(fixture_mesh *m)
{
    free(m->positions);
    free(m->indices);
    m->positions = NULL;
    m->indices = NULL;
}

/* A closed tube of radius r swept along the path c(s), s in [0, 1] (rings samples, the
 * first and last closed by a fan around a centre vertex), with `segs` vertices per ring.
 * The path lies in the xy plane, so z is normal to it everywhere and the ring frame is
 * (n = z × t, z). Outward-facing triangles (counter-clockwise seen from outside). */
typedef marey_vec3 (*fixture_path_fn)(float s, const void *user);

static inline fixture_mesh fixture_tube(fixture_path_fn path, const void *user, uint32_t rings,
                                        uint32_t segs, float r)
{
    fixture_mesh m;
    m.vertex_count = rings * segs + 2;
    m.triangle_count = 2 * segs * (rings - 1) + 2 * segs;
    m.positions = malloc((size_t)m.vertex_count * 3 * sizeof(float));
    m.indices = malloc((size_t)m.triangle_count * 3 * sizeof(uint32_t));
    if (!m.positions || !m.indices) {
        fixture_mesh_free(&m);
        m.vertex_count = m.triangle_count = 0;
        return m;
    }
    const float ds = 1e-3f;
    for (uint32_t i = 0; i < rings; i++) {
        float s = (float)i / (float)(rings - 1);
        marey_vec3 c = path(s, user);
        marey_vec3 a = path(s > ds ? s - ds : 0, user), b = path(s < 1 - ds ? s + ds : 1, user);
        marey_vec3 t = marey_vec3_normalize_or(marey_vec3_sub(b, a), marey_vec3_make(1, 0, 0));
        marey_vec3 z = marey_vec3_make(0, 0, 1);
        marey_vec3 n = marey_vec3_cross(z, t);
        for (uint32_t k = 0; k < segs; k++) {
            float th = 2.0f * MAREY_PIF * (float)k / (float)segs;
            marey_vec3 p = marey_vec3_add(c, marey_vec3_add(marey_vec3_scale(n, r * cosf(th)),
                                                            marey_vec3_scale(z, r * sinf(th))));
            float *o = m.positions + 3 * ((size_t)i * segs + k);
            o[0] = p.x, o[1] = p.y, o[2] = p.z;
        }
    }
    marey_vec3 c0 = path(0, user), c1 = path(1, user);
    uint32_t v0 = rings * segs, v1 = v0 + 1;
    m.positions[3 * v0] = c0.x, m.positions[3 * v0 + 1] = c0.y, m.positions[3 * v0 + 2] = c0.z;
    m.positions[3 * v1] = c1.x, m.positions[3 * v1 + 1] = c1.y, m.positions[3 * v1 + 2] = c1.z;
    uint32_t *ix = m.indices;
    /* Ring angle θ turns from n towards z, a positive turn about t (n × z = t), so
     * (a, b', a') has normal (b' − a) × (a' − a) ≈ (t + θ̂) × t = θ̂ × t, the outward
     * radial direction. */
    for (uint32_t i = 0; i + 1 < rings; i++)
        for (uint32_t k = 0; k < segs; k++) {
            uint32_t a = i * segs + k, b = i * segs + (k + 1) % segs;
            uint32_t a2 = a + segs, b2 = b + segs;
            *ix++ = a, *ix++ = b2, *ix++ = a2;
            *ix++ = a, *ix++ = b, *ix++ = b2;
        }
    for (uint32_t k = 0; k < segs; k++) {
        uint32_t a = k, b = (k + 1) % segs;
        *ix++ = v0, *ix++ = b, *ix++ = a;
        uint32_t a2 = (rings - 1) * segs + k, b2 = (rings - 1) * segs + (k + 1) % segs;
        *ix++ = v1, *ix++ = a2, *ix++ = b2;
    }
    return m;
}

/* A straight path from (x0, 0, 0) to (x1, 0, 0). */
typedef struct fixture_line {
    float x0, x1;
} fixture_line;

static inline marey_vec3 fixture_line_path(float s, const void *user)
{
    const fixture_line *l = (const fixture_line *)user;
    return marey_vec3_make(l->x0 + (l->x1 - l->x0) * s, 0, 0);
}

/* A cylinder along x from x0 to x1. */
static inline fixture_mesh fixture_cylinder(float x0, float x1, float r, uint32_t rings, uint32_t segs)
{
    fixture_line l = {x0, x1};
    return fixture_tube(fixture_line_path, &l, rings, segs, r);
}

/* Two parallel fingers: up along x = -g from y = h down to 0, a half circle of radius g
 * under the origin, up along x = +g back to y = h. Path length 2h + πg. */
typedef struct fixture_u {
    float g, h;
} fixture_u;

static inline marey_vec3 fixture_u_path(float s, const void *user)
{
    const fixture_u *u = (const fixture_u *)user;
    float total = 2 * u->h + MAREY_PIF * u->g, x = s * total;
    if (x <= u->h) return marey_vec3_make(-u->g, u->h - x, 0);
    x -= u->h;
    float arc = MAREY_PIF * u->g;
    if (x <= arc) {
        float a = MAREY_PIF + x / u->g; /* from (-g, 0) round under the origin to (g, 0) */
        return marey_vec3_make(u->g * cosf(a), u->g * sinf(a), 0);
    }
    x -= arc;
    return marey_vec3_make(u->g, x, 0);
}

/* Counts of a tube for about `target` vertices with near-square quads on a tube of length
 * `length` and radius r. */
static inline void fixture_tube_resolution(uint32_t target, float length, float r,
                                           uint32_t *rings, uint32_t *segs)
{
    double circ = 2 * MAREY_PI * r;
    double s = sqrt((double)target * circ / length);
    *segs = s < 8 ? 8 : (uint32_t)s;
    *rings = (uint32_t)(target / *segs);
    if (*rings < 2) *rings = 2;
}

#endif
