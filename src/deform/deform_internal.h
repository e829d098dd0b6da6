/* Internal interface between the deformer front end (deform.c), the scalar reference
 * kernels (deform_ref.c, ffd.c) and the AVX2 kernels (deform_avx2.c, ffd_avx2.c). */
#ifndef MAREYI_DEFORM_INTERNAL_H
#define MAREYI_DEFORM_INTERNAL_H

#include "marey/deform.h"

#include <stdbool.h>
#include <stddef.h>

/* A lattice with everything per-call precomputed: the gradients of s, t, u, the knots. */
typedef struct mareyi_lattice_prep {
    float q[3];
    float grad[3][3];        /* grad[r] = ∇(s, t, u)[r] = (T×U)/((T×U)·S), ... */
    int n[3];                /* control points per axis */
    int p[3];                /* degree per axis */
    bool bspline;
    bool extrapolate;
    /* Clamped knots t[0 .. n + p] (B-spline only). */
    float knots[3][2 * MAREY_LATTICE_MAX_POINTS + 2];
    const float *ctrl;       /* xyz per control point, i fastest */
} mareyi_lattice_prep;

/* A deformer in its prepared form: orthonormal frame, reciprocals. */
typedef struct mareyi_deform_prep {
    marey_deformer_type type;
    float c[3];
    float B[9];   /* columns x̂, ŷ, â (world coordinates) */
    float z0, z1;
    float inv_len; /* 1 / (z1 − z0) */
    float amount;  /* θmax, taper end scale, squash s */
    float k;       /* bend curvature */
    float inv_r2;  /* vortex 1/ρ² */
    float sq;      /* squash 1/√s */
    float env;
    const mareyi_lattice_prep *lattice;
} mareyi_deform_prep;

/* Strided vertex span: count vertices starting at the given pointers. */
typedef struct mareyi_span {
    const char *pin;
    size_t pis;
    char *pout;
    size_t pos;
    const char *nin; /* NULL: no normals */
    size_t nis;
    char *nout;
    size_t nos;
    size_t count;
} mareyi_span;

void mareyi_deform_prepare(const marey_deformer *d, const mareyi_lattice_prep *lattice,
                           mareyi_deform_prep *out);
void mareyi_lattice_prepare(const marey_lattice *lat, mareyi_lattice_prep *out);

/* Scalar reference kernels. */
void mareyi_deform_ref(const mareyi_deform_prep *d, const mareyi_span *s);
/* One point through the local map of a (non-FFD) deformer with the envelope, in world
 * space; J (column-major) may be NULL. */
void mareyi_deform_point_ref(const mareyi_deform_prep *d, const float p[3], float out[3],
                             float J[9]);
/* One point through a lattice (world space), J may be NULL. */
void mareyi_ffd_point_ref(const mareyi_lattice_prep *L, float env, const float p[3], float out[3],
                          float J[9]);
/* Bases along one axis at coordinate x: fills B (and dB when not NULL) for the n control
 * points (zeros outside the B-spline support). Returns the first index of the support
 * and writes its length to *len (n for Bernstein). */
int mareyi_lattice_bases(const mareyi_lattice_prep *L, int axis, float x, float *B, float *dB,
                         int *len);

/* Moves a normal by the cofactor of J (= det J · J^-T), with the sign of det J, and
 * normalises it. A zero result leaves the zero vector. */
void mareyi_transform_normal(const float J[9], const float n[3], float out[3]);

/* A point is inside the lattice when each of its (s, t, u) is in [−tol, 1 + tol]: a point
 * on a face (t = 0 exactly, as a mesh on its lattice's boundary) comes out a few ulps either
 * side of it depending on how grad · d is rounded (separate products in the reference,
 * FMAs in the AVX2 kernel), and must be inside for both. 1e-6 is 8 float ulps of 1, above
 * the rounding of a three-term dot product whose terms are O(1). */
#define MAREYI_LATTICE_INSIDE_TOL 1e-6f

/* AVX2 kernels; false when the deformer type has no AVX2 version. Only called at the AVX2
 * SIMD level or above (src/core/cpu.h); not built under MAREY_NO_SIMD. */
bool mareyi_deform_avx2(const mareyi_deform_prep *d, const mareyi_span *s);
bool mareyi_ffd_avx2(const mareyi_deform_prep *d, const mareyi_span *s);

#endif
