/* Matrices (mat3, mat4, affine) and TRS transforms. Quaternions and dual quaternions are in
 * math_quat.c, Euler angles in math_euler.c.
 *
 * Inverses and determinants are evaluated in double from the float entries: a 3x3 product
 * of floats is then exact to ~1e-16 relative, so the singularity tests below compare a
 * determinant that is not itself polluted by float cancellation. */
#include "marey/math.h"

/* gcc's SLP vectoriser packs these 4-float structs into SSE registers although the ABI
 * passes them as two 8-byte halves; every call then pays a store-forwarding stall
 * (two 8-byte stores read back as one 16-byte load), which tripled the cost of nlerp
 * in bench/bench_math.c. Scalar code is faster here. */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("no-tree-slp-vectorize")
#endif

#include <float.h>
#include <string.h>

/* Column-major element access: row r, column c. */
#define M3(a, r, c) ((a).m[(c) * 3 + (r)])
#define M4(a, r, c) ((a).m[(c) * 4 + (r)])

/* ---- mat3 ---------------------------------------------------------------------------- */

marey_mat3 marey_mat3_identity(void)
{
    marey_mat3 r = {{1, 0, 0, 0, 1, 0, 0, 0, 1}};
    return r;
}

marey_mat3 marey_mat3_mul(marey_mat3 a, marey_mat3 b)
{
    marey_mat3 r;
    for (int c = 0; c < 3; c++)
        for (int i = 0; i < 3; i++)
            M3(r, i, c) = M3(a, i, 0) * M3(b, 0, c) + M3(a, i, 1) * M3(b, 1, c) +
                          M3(a, i, 2) * M3(b, 2, c);
    return r;
}

marey_vec3 marey_mat3_mul_vec3(marey_mat3 m, marey_vec3 v)
{
    return marey_vec3_make(M3(m, 0, 0) * v.x + M3(m, 0, 1) * v.y + M3(m, 0, 2) * v.z,
                           M3(m, 1, 0) * v.x + M3(m, 1, 1) * v.y + M3(m, 1, 2) * v.z,
                           M3(m, 2, 0) * v.x + M3(m, 2, 1) * v.y + M3(m, 2, 2) * v.z);
}

marey_mat3 marey_mat3_transpose(marey_mat3 m)
{
    marey_mat3 r;
    for (int c = 0; c < 3; c++)
        for (int i = 0; i < 3; i++) M3(r, i, c) = M3(m, c, i);
    return r;
}

/* Cofactor matrix in double: cof(i,j) = (-1)^(i+j) minor(i,j), so that
 * det = Σ_j m(0,j) cof(0,j) and inverse = cofᵀ / det. */
static void mat3_cofactors(const marey_mat3 *m, double cof[3][3])
{
    double a[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) a[i][j] = (double)M3(*m, i, j);
    cof[0][0] = a[1][1] * a[2][2] - a[1][2] * a[2][1];
    cof[0][1] = a[1][2] * a[2][0] - a[1][0] * a[2][2];
    cof[0][2] = a[1][0] * a[2][1] - a[1][1] * a[2][0];
    cof[1][0] = a[0][2] * a[2][1] - a[0][1] * a[2][2];
    cof[1][1] = a[0][0] * a[2][2] - a[0][2] * a[2][0];
    cof[1][2] = a[0][1] * a[2][0] - a[0][0] * a[2][1];
    cof[2][0] = a[0][1] * a[1][2] - a[0][2] * a[1][1];
    cof[2][1] = a[0][2] * a[1][0] - a[0][0] * a[1][2];
    cof[2][2] = a[0][0] * a[1][1] - a[0][1] * a[1][0];
}

static double mat3_det_cof(const marey_mat3 *m, double cof[3][3])
{
    return (double)M3(*m, 0, 0) * cof[0][0] + (double)M3(*m, 0, 1) * cof[0][1] +
           (double)M3(*m, 0, 2) * cof[0][2];
}

float marey_mat3_determinant(marey_mat3 m)
{
    double cof[3][3];
    mat3_cofactors(&m, cof);
    return (float)mat3_det_cof(&m, cof);
}

static float mat3_max_abs(const marey_mat3 *m)
{
    float mx = 0;
    for (int i = 0; i < 9; i++) mx = fmaxf(mx, fabsf(m->m[i]));
    return mx;
}

bool marey_mat3_inverse(marey_mat3 m, marey_mat3 *out)
{
    double cof[3][3];
    mat3_cofactors(&m, cof);
    double det = mat3_det_cof(&m, cof);
    double mx = (double)mat3_max_abs(&m);
    /* Scale-free test: det is homogeneous of degree 3 in the entries. A NaN entry makes
     * the comparison false and lands here too. */
    if (!(fabs(det) > 1e-30 * mx * mx * mx) || !isfinite(det)) {
        if (out) *out = marey_mat3_identity();
        return false;
    }
    if (out)
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) M3(*out, i, j) = (float)(cof[j][i] / det);
    return true;
}

marey_mat3 marey_mat3_from_axis_angle(marey_vec3 axis, float angle)
{
    marey_vec3 n = marey_vec3_normalize_or(axis, marey_vec3_make(0, 0, 0));
    if (n.x == 0 && n.y == 0 && n.z == 0) return marey_mat3_identity();
    /* R = cos θ I + sin θ [n]× + (1 − cos θ) n nᵀ (Rodrigues). */
    float c = cosf(angle), s = sinf(angle), k = 1.0f - c;
    marey_mat3 r;
    M3(r, 0, 0) = c + k * n.x * n.x;
    M3(r, 1, 1) = c + k * n.y * n.y;
    M3(r, 2, 2) = c + k * n.z * n.z;
    M3(r, 0, 1) = k * n.x * n.y - s * n.z;
    M3(r, 1, 0) = k * n.x * n.y + s * n.z;
    M3(r, 0, 2) = k * n.x * n.z + s * n.y;
    M3(r, 2, 0) = k * n.x * n.z - s * n.y;
    M3(r, 1, 2) = k * n.y * n.z - s * n.x;
    M3(r, 2, 1) = k * n.y * n.z + s * n.x;
    return r;
}

marey_mat3 marey_mat3_rotation_x(float angle)
{
    float c = cosf(angle), s = sinf(angle);
    marey_mat3 r = {{1, 0, 0, 0, c, s, 0, -s, c}};
    return r;
}

marey_mat3 marey_mat3_rotation_y(float angle)
{
    float c = cosf(angle), s = sinf(angle);
    marey_mat3 r = {{c, 0, -s, 0, 1, 0, s, 0, c}};
    return r;
}

marey_mat3 marey_mat3_rotation_z(float angle)
{
    float c = cosf(angle), s = sinf(angle);
    marey_mat3 r = {{c, s, 0, -s, c, 0, 0, 0, 1}};
    return r;
}

marey_mat3 marey_mat3_lerp(marey_mat3 a, marey_mat3 b, float t)
{
    marey_mat3 r;
    for (int i = 0; i < 9; i++) r.m[i] = a.m[i] + (b.m[i] - a.m[i]) * t;
    return r;
}

static marey_vec3 mat3_col(const marey_mat3 *m, int c)
{
    return marey_vec3_make(M3(*m, 0, c), M3(*m, 1, c), M3(*m, 2, c));
}

static void mat3_set_col(marey_mat3 *m, int c, marey_vec3 v)
{
    M3(*m, 0, c) = v.x;
    M3(*m, 1, c) = v.y;
    M3(*m, 2, c) = v.z;
}

/* A unit vector perpendicular to unit n: crossed with the world axis along n's smallest
 * component, which is never close to parallel to n. */
static marey_vec3 any_perpendicular(marey_vec3 n)
{
    float ax = fabsf(n.x), ay = fabsf(n.y), az = fabsf(n.z);
    marey_vec3 e = ax <= ay && ax <= az ? marey_vec3_make(1, 0, 0)
                   : ay <= az           ? marey_vec3_make(0, 1, 0)
                                        : marey_vec3_make(0, 0, 1);
    return marey_vec3_normalize(marey_vec3_cross(n, e));
}

/* Gram-Schmidt on the columns, longest first, for matrices too close to singular for
 * the polar iteration: the longest column keeps its direction, the next keeps its
 * component orthogonal to it (any perpendicular when there is none), and the last is
 * the cross product that makes the frame right-handed. All-zero gives the identity. */
static marey_mat3 mat3_gram_schmidt(marey_mat3 m)
{
    marey_vec3 c[3] = {mat3_col(&m, 0), mat3_col(&m, 1), mat3_col(&m, 2)};
    float l[3] = {marey_vec3_length_sq(c[0]), marey_vec3_length_sq(c[1]),
                  marey_vec3_length_sq(c[2])};
    int p = 0;
    for (int i = 1; i < 3; i++)
        if (l[i] > l[p]) p = i;
    int q = (p + 1) % 3, r = (p + 2) % 3;
    if (l[r] > l[q]) {
        int t = q;
        q = r;
        r = t;
    }
    marey_vec3 u[3];
    u[p] = marey_vec3_normalize_or(c[p], marey_vec3_make(0, 0, 0));
    if (u[p].x == 0 && u[p].y == 0 && u[p].z == 0) return marey_mat3_identity();
    marey_vec3 oq = marey_vec3_sub(c[q], marey_vec3_scale(u[p], marey_vec3_dot(u[p], c[q])));
    /* A component below ~1e-6 of the column's own length is rounding, not direction. */
    if (marey_vec3_length_sq(oq) > 1e-12f * l[q] && marey_vec3_length_sq(oq) > 1e-30f)
        u[q] = marey_vec3_normalize(oq);
    else
        u[q] = any_perpendicular(u[p]);
    /* Right-handed: u0 = u1 × u2, u1 = u2 × u0, u2 = u0 × u1. */
    u[r] = marey_vec3_cross(u[(r + 1) % 3], u[(r + 2) % 3]);
    marey_mat3 o;
    for (int i = 0; i < 3; i++) mat3_set_col(&o, i, u[i]);
    return o;
}

marey_mat3 marey_mat3_orthonormalize(marey_mat3 m)
{
    for (int i = 0; i < 9; i++)
        if (!isfinite(m.m[i])) return marey_mat3_identity();
    double cof[3][3];
    mat3_cofactors(&m, cof);
    double det = mat3_det_cof(&m, cof);
    /* A reflection has no nearest rotation in the polar sense; negate the first column
     * (the same choice marey_transform_from_mat4 makes, putting the sign into scale.x). */
    bool flip = det < 0;
    double l0 = marey_vec3_length(mat3_col(&m, 0)), l1 = marey_vec3_length(mat3_col(&m, 1)),
           l2 = marey_vec3_length(mat3_col(&m, 2));
    /* Hadamard: |det| <= l0 l1 l2, with equality for orthogonal columns. Below 1e-6 of
     * that bound the smallest singular value is at float noise level and the polar
     * iteration's inverse would amplify noise; use Gram-Schmidt instead. */
    if (!(fabs(det) > 1e-6 * l0 * l1 * l2)) return mat3_gram_schmidt(m);

    /* Higham (1986) scaled Newton iteration for the polar factor:
     *   X ← ½ (γ X + γ⁻¹ X⁻ᵀ),  γ = (‖X⁻¹‖_F / ‖X‖_F)^½,
     * quadratically convergent; in double, 8-10 steps reach 1e-15 from any condition
     * number that passed the test above. */
    double x[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) x[i][j] = (double)M3(m, i, j) * (flip && j == 0 ? -1 : 1);
    for (int it = 0; it < 30; it++) {
        double c[3][3];
        c[0][0] = x[1][1] * x[2][2] - x[1][2] * x[2][1];
        c[0][1] = x[1][2] * x[2][0] - x[1][0] * x[2][2];
        c[0][2] = x[1][0] * x[2][1] - x[1][1] * x[2][0];
        c[1][0] = x[0][2] * x[2][1] - x[0][1] * x[2][2];
        c[1][1] = x[0][0] * x[2][2] - x[0][2] * x[2][0];
        c[1][2] = x[0][1] * x[2][0] - x[0][0] * x[2][1];
        c[2][0] = x[0][1] * x[1][2] - x[0][2] * x[1][1];
        c[2][1] = x[0][2] * x[1][0] - x[0][0] * x[1][2];
        c[2][2] = x[0][0] * x[1][1] - x[0][1] * x[1][0];
        double d = x[0][0] * c[0][0] + x[0][1] * c[0][1] + x[0][2] * c[0][2];
        if (!(fabs(d) > 1e-300)) return mat3_gram_schmidt(m);
        /* X⁻ᵀ = cof / det. */
        double nx = 0, ni = 0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                nx += x[i][j] * x[i][j];
                ni += c[i][j] * c[i][j];
            }
        ni /= d * d;
        double g = sqrt(sqrt(ni / nx));
        double delta = 0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                double v = 0.5 * (g * x[i][j] + c[i][j] / (d * g));
                delta += (v - x[i][j]) * (v - x[i][j]);
                x[i][j] = v;
            }
        if (delta < 1e-24) break;
    }
    marey_mat3 r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) M3(r, i, j) = (float)x[i][j];
    return r;
}

/* ---- mat4 ---------------------------------------------------------------------------- */

marey_mat4 marey_mat4_identity(void)
{
    marey_mat4 r = {{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}};
    return r;
}

marey_mat4 marey_mat4_mul(marey_mat4 a, marey_mat4 b)
{
    marey_mat4 r;
    for (int c = 0; c < 4; c++)
        for (int i = 0; i < 4; i++)
            M4(r, i, c) = M4(a, i, 0) * M4(b, 0, c) + M4(a, i, 1) * M4(b, 1, c) +
                          M4(a, i, 2) * M4(b, 2, c) + M4(a, i, 3) * M4(b, 3, c);
    return r;
}

marey_vec4 marey_mat4_mul_vec4(marey_mat4 m, marey_vec4 v)
{
    marey_vec4 r;
    r.x = M4(m, 0, 0) * v.x + M4(m, 0, 1) * v.y + M4(m, 0, 2) * v.z + M4(m, 0, 3) * v.w;
    r.y = M4(m, 1, 0) * v.x + M4(m, 1, 1) * v.y + M4(m, 1, 2) * v.z + M4(m, 1, 3) * v.w;
    r.z = M4(m, 2, 0) * v.x + M4(m, 2, 1) * v.y + M4(m, 2, 2) * v.z + M4(m, 2, 3) * v.w;
    r.w = M4(m, 3, 0) * v.x + M4(m, 3, 1) * v.y + M4(m, 3, 2) * v.z + M4(m, 3, 3) * v.w;
    return r;
}

marey_vec3 marey_mat4_transform_point(marey_mat4 m, marey_vec3 p)
{
    return marey_vec3_make(M4(m, 0, 0) * p.x + M4(m, 0, 1) * p.y + M4(m, 0, 2) * p.z + M4(m, 0, 3),
                           M4(m, 1, 0) * p.x + M4(m, 1, 1) * p.y + M4(m, 1, 2) * p.z + M4(m, 1, 3),
                           M4(m, 2, 0) * p.x + M4(m, 2, 1) * p.y + M4(m, 2, 2) * p.z + M4(m, 2, 3));
}

marey_vec3 marey_mat4_transform_vector(marey_mat4 m, marey_vec3 v)
{
    return marey_vec3_make(M4(m, 0, 0) * v.x + M4(m, 0, 1) * v.y + M4(m, 0, 2) * v.z,
                           M4(m, 1, 0) * v.x + M4(m, 1, 1) * v.y + M4(m, 1, 2) * v.z,
                           M4(m, 2, 0) * v.x + M4(m, 2, 1) * v.y + M4(m, 2, 2) * v.z);
}

marey_mat4 marey_mat4_transpose(marey_mat4 m)
{
    marey_mat4 r;
    for (int c = 0; c < 4; c++)
        for (int i = 0; i < 4; i++) M4(r, i, c) = M4(m, c, i);
    return r;
}

/* Inverse by 2x2 sub-determinants (the Laplace expansion along the first two rows),
 * in double. adj receives the adjugate (transposed cofactors); returns det. */
static double mat4_adjugate(const marey_mat4 *mm, double adj[16])
{
    double a[16];
    for (int i = 0; i < 16; i++) a[i] = (double)mm->m[i];
/* element (row r, col c) */
#define A(r, c) a[(c) * 4 + (r)]
    double s0 = A(0, 0) * A(1, 1) - A(1, 0) * A(0, 1);
    double s1 = A(0, 0) * A(1, 2) - A(1, 0) * A(0, 2);
    double s2 = A(0, 0) * A(1, 3) - A(1, 0) * A(0, 3);
    double s3 = A(0, 1) * A(1, 2) - A(1, 1) * A(0, 2);
    double s4 = A(0, 1) * A(1, 3) - A(1, 1) * A(0, 3);
    double s5 = A(0, 2) * A(1, 3) - A(1, 2) * A(0, 3);
    double c5 = A(2, 2) * A(3, 3) - A(3, 2) * A(2, 3);
    double c4 = A(2, 1) * A(3, 3) - A(3, 1) * A(2, 3);
    double c3 = A(2, 1) * A(3, 2) - A(3, 1) * A(2, 2);
    double c2 = A(2, 0) * A(3, 3) - A(3, 0) * A(2, 3);
    double c1 = A(2, 0) * A(3, 2) - A(3, 0) * A(2, 2);
    double c0 = A(2, 0) * A(3, 1) - A(3, 0) * A(2, 1);
    double det = s0 * c5 - s1 * c4 + s2 * c3 + s3 * c2 - s4 * c1 + s5 * c0;
    if (adj) {
#define B(r, c) adj[(c) * 4 + (r)]
        B(0, 0) = A(1, 1) * c5 - A(1, 2) * c4 + A(1, 3) * c3;
        B(0, 1) = -A(0, 1) * c5 + A(0, 2) * c4 - A(0, 3) * c3;
        B(0, 2) = A(3, 1) * s5 - A(3, 2) * s4 + A(3, 3) * s3;
        B(0, 3) = -A(2, 1) * s5 + A(2, 2) * s4 - A(2, 3) * s3;
        B(1, 0) = -A(1, 0) * c5 + A(1, 2) * c2 - A(1, 3) * c1;
        B(1, 1) = A(0, 0) * c5 - A(0, 2) * c2 + A(0, 3) * c1;
        B(1, 2) = -A(3, 0) * s5 + A(3, 2) * s2 - A(3, 3) * s1;
        B(1, 3) = A(2, 0) * s5 - A(2, 2) * s2 + A(2, 3) * s1;
        B(2, 0) = A(1, 0) * c4 - A(1, 1) * c2 + A(1, 3) * c0;
        B(2, 1) = -A(0, 0) * c4 + A(0, 1) * c2 - A(0, 3) * c0;
        B(2, 2) = A(3, 0) * s4 - A(3, 1) * s2 + A(3, 3) * s0;
        B(2, 3) = -A(2, 0) * s4 + A(2, 1) * s2 - A(2, 3) * s0;
        B(3, 0) = -A(1, 0) * c3 + A(1, 1) * c1 - A(1, 2) * c0;
        B(3, 1) = A(0, 0) * c3 - A(0, 1) * c1 + A(0, 2) * c0;
        B(3, 2) = -A(3, 0) * s3 + A(3, 1) * s1 - A(3, 2) * s0;
        B(3, 3) = A(2, 0) * s3 - A(2, 1) * s1 + A(2, 2) * s0;
#undef B
    }
#undef A
    return det;
}

float marey_mat4_determinant(marey_mat4 m) { return (float)mat4_adjugate(&m, NULL); }

bool marey_mat4_inverse(marey_mat4 m, marey_mat4 *out)
{
    double adj[16];
    double det = mat4_adjugate(&m, adj);
    float mx = 0;
    for (int i = 0; i < 16; i++) mx = fmaxf(mx, fabsf(m.m[i]));
    double mx4 = (double)mx * mx * mx * mx;
    /* Same scale-free test as marey_mat3_inverse (det has degree 4 here). */
    if (!(fabs(det) > 1e-30 * mx4) || !isfinite(det)) {
        if (out) *out = marey_mat4_identity();
        return false;
    }
    if (out)
        for (int i = 0; i < 16; i++) out->m[i] = (float)(adj[i] / det);
    return true;
}

marey_mat4 marey_mat4_translation(marey_vec3 t)
{
    marey_mat4 r = marey_mat4_identity();
    M4(r, 0, 3) = t.x;
    M4(r, 1, 3) = t.y;
    M4(r, 2, 3) = t.z;
    return r;
}

marey_mat4 marey_mat4_scaling(marey_vec3 s)
{
    marey_mat4 r = marey_mat4_identity();
    M4(r, 0, 0) = s.x;
    M4(r, 1, 1) = s.y;
    M4(r, 2, 2) = s.z;
    return r;
}

marey_mat4 marey_mat4_from_mat3(marey_mat3 m)
{
    marey_mat4 r = marey_mat4_identity();
    for (int c = 0; c < 3; c++)
        for (int i = 0; i < 3; i++) M4(r, i, c) = M3(m, i, c);
    return r;
}

marey_mat4 marey_mat4_from_quat(marey_quat q) { return marey_mat4_from_mat3(marey_quat_to_mat3(q)); }

marey_mat3 marey_mat4_to_mat3(marey_mat4 m)
{
    marey_mat3 r;
    for (int c = 0; c < 3; c++)
        for (int i = 0; i < 3; i++) M3(r, i, c) = M4(m, i, c);
    return r;
}

marey_mat4 marey_mat4_look_at(marey_vec3 eye, marey_vec3 target, marey_vec3 up)
{
    /* gluLookAt: the camera sits at eye, looks down its -Z towards target, +Y up, +X
     * right (right-handed view space). Degenerate inputs get fallbacks instead of NaN:
     * target == eye looks down world -Z, and an up parallel to the view direction is
     * replaced by any perpendicular. */
    marey_vec3 f = marey_vec3_normalize_or(marey_vec3_sub(target, eye), marey_vec3_make(0, 0, -1));
    marey_vec3 s = marey_vec3_cross(f, up);
    /* |f × up| below ~1e-6 |up|: up is parallel to f within float noise. */
    if (!(marey_vec3_length_sq(s) > 1e-12f * marey_vec3_length_sq(up)) ||
        !(marey_vec3_length_sq(s) > 1e-30f))
        s = any_perpendicular(f);
    s = marey_vec3_normalize(s);
    marey_vec3 u = marey_vec3_cross(s, f);
    marey_mat4 r = marey_mat4_identity();
    M4(r, 0, 0) = s.x;
    M4(r, 0, 1) = s.y;
    M4(r, 0, 2) = s.z;
    M4(r, 1, 0) = u.x;
    M4(r, 1, 1) = u.y;
    M4(r, 1, 2) = u.z;
    M4(r, 2, 0) = -f.x;
    M4(r, 2, 1) = -f.y;
    M4(r, 2, 2) = -f.z;
    M4(r, 0, 3) = -marey_vec3_dot(s, eye);
    M4(r, 1, 3) = -marey_vec3_dot(u, eye);
    M4(r, 2, 3) = marey_vec3_dot(f, eye);
    return r;
}

marey_mat4 marey_mat4_perspective(float fovy, float aspect, float znear, float zfar)
{
    /* gluPerspective: maps view-space z = -znear to NDC -1 and z = -zfar to +1, the
     * OpenGL clip cube [-1, 1]³; w_clip = -z_view. */
    float f = 1.0f / tanf(0.5f * fovy);
    marey_mat4 r;
    memset(&r, 0, sizeof r);
    M4(r, 0, 0) = f / aspect;
    M4(r, 1, 1) = f;
    M4(r, 2, 2) = (zfar + znear) / (znear - zfar);
    M4(r, 2, 3) = 2.0f * zfar * znear / (znear - zfar);
    M4(r, 3, 2) = -1.0f;
    return r;
}

marey_mat4 marey_mat4_ortho(float l, float r, float b, float t, float n, float f)
{
    /* glOrtho: the box [l,r]×[b,t]×[-n,-f] (view space, looking down -Z) to [-1,1]³. */
    marey_mat4 o = marey_mat4_identity();
    M4(o, 0, 0) = 2.0f / (r - l);
    M4(o, 1, 1) = 2.0f / (t - b);
    M4(o, 2, 2) = -2.0f / (f - n);
    M4(o, 0, 3) = -(r + l) / (r - l);
    M4(o, 1, 3) = -(t + b) / (t - b);
    M4(o, 2, 3) = -(f + n) / (f - n);
    return o;
}

marey_mat3 marey_mat4_normal_matrix(marey_mat4 m)
{
    marey_mat3 a = marey_mat4_to_mat3(m);
    double cof[3][3];
    mat3_cofactors(&a, cof);
    double det = mat3_det_cof(&a, cof);
    /* (A⁻¹)ᵀ = cof(A) / det. For a singular A the cofactor matrix itself is returned:
     * it still maps the normals of the surviving directions correctly up to length,
     * which the caller renormalises anyway. */
    double mx = (double)mat3_max_abs(&a);
    double k = (fabs(det) > 1e-30 * mx * mx * mx && isfinite(det)) ? 1.0 / det : 1.0;
    marey_mat3 r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) M3(r, i, j) = (float)(cof[i][j] * k);
    return r;
}

/* ---- affine 3x4 ---------------------------------------------------------------------- */

#define AF(a, r, c) ((a).m[(c) * 3 + (r)])

marey_affine marey_affine_identity(void)
{
    marey_affine r = {{1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0}};
    return r;
}

marey_affine marey_affine_from_mat4(marey_mat4 m)
{
    marey_affine r;
    for (int c = 0; c < 4; c++)
        for (int i = 0; i < 3; i++) AF(r, i, c) = M4(m, i, c);
    return r;
}

marey_mat4 marey_affine_to_mat4(marey_affine a)
{
    marey_mat4 r = marey_mat4_identity();
    for (int c = 0; c < 4; c++)
        for (int i = 0; i < 3; i++) M4(r, i, c) = AF(a, i, c);
    return r;
}

marey_affine marey_affine_mul(marey_affine a, marey_affine b)
{
    marey_affine r;
    for (int c = 0; c < 4; c++)
        for (int i = 0; i < 3; i++)
            AF(r, i, c) = AF(a, i, 0) * AF(b, 0, c) + AF(a, i, 1) * AF(b, 1, c) +
                          AF(a, i, 2) * AF(b, 2, c) + (c == 3 ? AF(a, i, 3) : 0.0f);
    return r;
}

marey_vec3 marey_affine_transform_point(marey_affine a, marey_vec3 p)
{
    return marey_vec3_make(AF(a, 0, 0) * p.x + AF(a, 0, 1) * p.y + AF(a, 0, 2) * p.z + AF(a, 0, 3),
                           AF(a, 1, 0) * p.x + AF(a, 1, 1) * p.y + AF(a, 1, 2) * p.z + AF(a, 1, 3),
                           AF(a, 2, 0) * p.x + AF(a, 2, 1) * p.y + AF(a, 2, 2) * p.z + AF(a, 2, 3));
}

marey_vec3 marey_affine_transform_vector(marey_affine a, marey_vec3 v)
{
    return marey_vec3_make(AF(a, 0, 0) * v.x + AF(a, 0, 1) * v.y + AF(a, 0, 2) * v.z,
                           AF(a, 1, 0) * v.x + AF(a, 1, 1) * v.y + AF(a, 1, 2) * v.z,
                           AF(a, 2, 0) * v.x + AF(a, 2, 1) * v.y + AF(a, 2, 2) * v.z);
}

bool marey_affine_inverse(marey_affine a, marey_affine *out)
{
    /* [L t]⁻¹ = [L⁻¹  −L⁻¹ t]. */
    marey_mat3 l;
    memcpy(l.m, a.m, sizeof l.m);
    marey_mat3 li;
    if (!marey_mat3_inverse(l, &li)) {
        if (out) *out = marey_affine_identity();
        return false;
    }
    marey_vec3 t = marey_mat3_mul_vec3(li, marey_vec3_make(AF(a, 0, 3), AF(a, 1, 3), AF(a, 2, 3)));
    if (out) {
        memcpy(out->m, li.m, sizeof li.m);
        AF(*out, 0, 3) = -t.x;
        AF(*out, 1, 3) = -t.y;
        AF(*out, 2, 3) = -t.z;
    }
    return true;
}

/* ---- TRS transforms ------------------------------------------------------------------ */

marey_transform marey_transform_identity(void)
{
    marey_transform t = {{0, 0, 0}, {0, 0, 0, 1}, {1, 1, 1}};
    return t;
}

marey_mat4 marey_transform_to_mat4(marey_transform t)
{
    marey_mat3 r = marey_quat_to_mat3(t.rotation);
    const float s[3] = {t.scale.x, t.scale.y, t.scale.z};
    marey_mat4 m = marey_mat4_identity();
    for (int c = 0; c < 3; c++)
        for (int i = 0; i < 3; i++) M4(m, i, c) = M3(r, i, c) * s[c];
    M4(m, 0, 3) = t.translation.x;
    M4(m, 1, 3) = t.translation.y;
    M4(m, 2, 3) = t.translation.z;
    return m;
}

bool marey_transform_from_mat4(marey_mat4 m, marey_transform *out)
{
    /* The last row of an affine matrix built in float is exact (0 0 0 1) after products,
     * but not always after a general inverse (m[15] = det3/det4 rounds); 1e-5 admits
     * that rounding and still rejects any projective matrix. */
    bool affine = fabsf(M4(m, 3, 0)) <= 1e-5f && fabsf(M4(m, 3, 1)) <= 1e-5f &&
                  fabsf(M4(m, 3, 2)) <= 1e-5f && fabsf(M4(m, 3, 3) - 1.0f) <= 1e-5f;
    if (!out) return affine;
    marey_transform t = marey_transform_identity();
    t.translation = marey_vec3_make(M4(m, 0, 3), M4(m, 1, 3), M4(m, 2, 3));
    marey_mat3 a = marey_mat4_to_mat3(m);
    float s[3];
    marey_mat3 n = a;
    for (int c = 0; c < 3; c++) {
        marey_vec3 col = mat3_col(&a, c);
        s[c] = marey_vec3_length(col);
        /* Zero columns stay zero: orthonormalize's Gram-Schmidt path completes them. */
        mat3_set_col(&n, c, s[c] > 0 ? marey_vec3_scale(col, 1.0f / s[c]) : col);
    }
    if (marey_mat3_determinant(a) < 0) {
        s[0] = -s[0];
        mat3_set_col(&n, 0, marey_vec3_neg(mat3_col(&n, 0)));
    }
    t.rotation = marey_quat_from_mat3(marey_mat3_orthonormalize(n));
    t.scale = marey_vec3_make(s[0], s[1], s[2]);
    *out = t;
    return affine;
}

marey_transform marey_transform_mul(marey_transform a, marey_transform b)
{
    marey_transform r;
    r.translation = marey_vec3_add(a.translation,
                                   marey_quat_rotate(a.rotation, marey_vec3_mul(a.scale, b.translation)));
    r.rotation = marey_quat_normalize(marey_quat_mul(a.rotation, b.rotation));
    r.scale = marey_vec3_mul(a.scale, b.scale);
    return r;
}

static float inv_or_zero(float s) { return s != 0 ? 1.0f / s : 0.0f; }

marey_transform marey_transform_inverse(marey_transform t)
{
    /* (T R S)⁻¹ = S⁻¹ R⁻¹ T⁻¹ ≈ T' R⁻¹ S⁻¹ with T' = −S⁻¹ R⁻¹ t (exact for uniform S). */
    marey_transform r;
    r.scale = marey_vec3_make(inv_or_zero(t.scale.x), inv_or_zero(t.scale.y), inv_or_zero(t.scale.z));
    r.rotation = marey_quat_conjugate(marey_quat_normalize(t.rotation));
    r.translation = marey_vec3_neg(marey_vec3_mul(r.scale, marey_quat_rotate(r.rotation, t.translation)));
    return r;
}

marey_vec3 marey_transform_point(marey_transform t, marey_vec3 p)
{
    return marey_vec3_add(t.translation, marey_quat_rotate(t.rotation, marey_vec3_mul(t.scale, p)));
}
