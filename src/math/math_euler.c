/* Euler angles in the 12 intrinsic orders (see marey_euler_order in math.h).
 *
 * Extraction works for every order with two solvers, one for Tait-Bryan (XYZ) and one for
 * proper Euler (XYX): the matrix is first relabelled M'(r, s) = R(p[r], p[s]) with
 * p = (first, second, remaining axis). For a cyclic p (XYZ, YZX, ZXY ...) that relabelling
 * is a rotation of the coordinate frame and M' = Rx(a) Ry(b) Rz(c) exactly; for the other
 * three it is a reflection, which reverses the sense of every rotation, so
 * M' = Rx(−a) Ry(−b) Rz(−c) and the solved angles are negated (the parity trick of
 * Shoemake, Graphics Gems IV, "Euler angle conversion"). */
#include "marey/math.h"

/* gcc's SLP vectoriser packs these 4-float structs into SSE registers although the ABI
 * passes them as two 8-byte halves; every call then pays a store-forwarding stall
 * (two 8-byte stores read back as one 16-byte load), which tripled the cost of nlerp
 * in bench/bench_math.c. Scalar code is faster here. */
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC optimize("no-tree-slp-vectorize")
#endif

#include <ctype.h>

#define M3(a, r, c) ((a).m[(c) * 3 + (r)])

/* Below this |cos(middle)| (Tait-Bryan) or |sin(middle)| (proper) the first and third
 * axes coincide to float precision: entries of a rotation built in float carry ~1e-7
 * absolute error, so 1e-6 is about 8 ulps of 1, above the noise of a rotation that is
 * exactly at the lock and a round trip through a quaternion. */
#define EULER_LOCK_EPS 1e-6f

static const char euler_names[MAREY_EULER_ORDER_COUNT][4] = {
    "XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "XYX", "XZX", "YXY", "YZY", "ZXZ", "ZYZ"};

const char *marey_euler_order_name(marey_euler_order order)
{
    if ((int)order < 0 || order >= MAREY_EULER_ORDER_COUNT) return NULL;
    return euler_names[order];
}

bool marey_euler_order_parse(const char *name, marey_euler_order *out)
{
    if (!name) return false;
    for (int o = 0; o < MAREY_EULER_ORDER_COUNT; o++) {
        int i = 0;
        while (i < 3 && name[i] && toupper((unsigned char)name[i]) == euler_names[o][i]) i++;
        if (i == 3 && name[3] == '\0') {
            if (out) *out = (marey_euler_order)o;
            return true;
        }
    }
    return false;
}

void marey_euler_order_axes(marey_euler_order order, int axes[3])
{
    const char *n = marey_euler_order_name(order);
    if (!n) n = euler_names[0];
    for (int i = 0; i < 3; i++) axes[i] = n[i] - 'X';
}

static marey_mat3 axis_rotation(int axis, float angle)
{
    return axis == 0 ? marey_mat3_rotation_x(angle)
           : axis == 1 ? marey_mat3_rotation_y(angle)
                       : marey_mat3_rotation_z(angle);
}

marey_mat3 marey_euler_to_mat3(marey_vec3 angles, marey_euler_order order)
{
    int ax[3];
    marey_euler_order_axes(order, ax);
    const float a[3] = {angles.x, angles.y, angles.z};
    return marey_mat3_mul(marey_mat3_mul(axis_rotation(ax[0], a[0]), axis_rotation(ax[1], a[1])),
                          axis_rotation(ax[2], a[2]));
}

static marey_quat axis_quat(int axis, float angle)
{
    float s = sinf(0.5f * angle), c = cosf(0.5f * angle);
    return marey_quat_make(axis == 0 ? s : 0, axis == 1 ? s : 0, axis == 2 ? s : 0, c);
}

marey_quat marey_euler_to_quat(marey_vec3 angles, marey_euler_order order)
{
    int ax[3];
    marey_euler_order_axes(order, ax);
    return marey_quat_mul(marey_quat_mul(axis_quat(ax[0], angles.x), axis_quat(ax[1], angles.y)),
                          axis_quat(ax[2], angles.z));
}

/* (−π, π]: atan2's range, kept after negating or adding π. */
static float wrap_pi(float a)
{
    if (a <= -MAREY_PIF) a += 2.0f * MAREY_PIF;
    if (a > MAREY_PIF) a -= 2.0f * MAREY_PIF;
    return a;
}

bool marey_euler_from_mat3(marey_mat3 m, marey_euler_order order, marey_vec3 *angles)
{
    int ax[3];
    if ((int)order < 0 || order >= MAREY_EULER_ORDER_COUNT) order = MAREY_EULER_XYZ;
    marey_euler_order_axes(order, ax);
    bool proper = ax[0] == ax[2];
    int p[3] = {ax[0], ax[1], 3 - ax[0] - ax[1]};
    bool odd = (p[1] - p[0] + 3) % 3 != 1;
    float r[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) r[i][j] = M3(m, p[i], p[j]);

    float a, b, c;
    bool lock;
    /* In both forms the lock solution sets c = 0, so M' = R0(a) R1(b) and its column 1
     * is R0(a) e1 = (0, cos a, sin a) whatever b is. Away from the lock, a comes from the
     * small entries and c from the large ones after undoing R0(a) (Eigen's approach), so
     * the angles reproduce the matrix to float precision even when a itself is poorly
     * conditioned near the lock. */
    if (!proper) {
        /* Rx(a) Ry(b) Rz(c): row 0 = (cb cc, −cb sc, sb), column 2 = (sb, −sa cb, ca cb). */
        float cb = hypotf(r[0][0], r[0][1]);
        b = atan2f(r[0][2], cb);
        lock = cb < EULER_LOCK_EPS;
        if (lock) {
            c = 0;
            a = atan2f(r[2][1], r[1][1]);
        } else {
            a = atan2f(-r[1][2], r[2][2]);
            float ca = cosf(a), sa = sinf(a);
            /* Rx(−a) M' = Ry(b) Rz(c), whose row 1 is (sc, cc, 0). */
            c = atan2f(ca * r[1][0] + sa * r[2][0], ca * r[1][1] + sa * r[2][1]);
        }
    } else {
        /* Rx(a) Ry(b) Rx(c): row 0 = (cb, sb sc, sb cc), column 0 = (cb, sa sb, −ca sb). */
        float sb = hypotf(r[0][1], r[0][2]);
        b = atan2f(sb, r[0][0]);
        lock = sb < EULER_LOCK_EPS;
        if (lock) {
            c = 0;
            a = atan2f(r[2][1], r[1][1]);
        } else {
            a = atan2f(r[1][0], -r[2][0]);
            float ca = cosf(a), sa = sinf(a);
            /* Rx(−a) M' = Ry(b) Rx(c), whose row 1 is (0, cc, −sc). */
            c = atan2f(-(ca * r[1][2] + sa * r[2][2]), ca * r[1][1] + sa * r[2][1]);
        }
    }
    if (odd) {
        a = -a;
        b = -b;
        c = -c;
        if (proper && b < 0) {
            if (lock) {
                b = -b; /* R1(−π) = R1(π), and R1(−0) = R1(0) */
            } else {
                /* Ri(a) Rj(b) Ri(c) = Ri(a + π) Rj(−b) Ri(c + π): back into [0, π]. */
                b = -b;
                a += MAREY_PIF;
                c += MAREY_PIF;
            }
        }
        a = wrap_pi(a);
        c = wrap_pi(c);
    }
    if (c == 0) c = 0.0f; /* no −0 in the reported lock solution */
    if (angles) *angles = marey_vec3_make(a, b, c);
    return lock;
}

bool marey_euler_from_quat(marey_quat q, marey_euler_order order, marey_vec3 *angles)
{
    return marey_euler_from_mat3(marey_quat_to_mat3(q), order, angles);
}

marey_vec3 marey_euler_lerp(marey_vec3 a, marey_vec3 b, float t) { return marey_vec3_lerp(a, b, t); }
