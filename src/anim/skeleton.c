/* Skeletons: validation, lookup, rest pose, hierarchy masks and joint limits. */
#include "marey/skeleton.h"

#include "internal.h"

#include <math.h>
#include <string.h>

static bool finite3(marey_vec3 v) { return isfinite(v.x) && isfinite(v.y) && isfinite(v.z); }

marey_result marey_skeleton_validate(const marey_skeleton *s, marey_error *error)
{
    if (!s) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "skeleton is NULL");
    uint32_t n = s->joint_count;
    if (n == 0) {
        if (s->parents || s->names || s->rest || s->limits)
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                               "joint_count is 0 but joint arrays are not NULL");
        return MAREY_OK;
    }
    if (!s->parents) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "parents is NULL");
    if (!s->rest) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "rest is NULL");
    if (n > (uint32_t)INT32_MAX)
        return mareyi_fail(error, MAREY_ERROR_LIMIT, "joint_count %u exceeds INT32_MAX", n);
    for (uint32_t i = 0; i < n; i++) {
        int32_t p = s->parents[i];
        if (p == (int32_t)i)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "joint %u is its own parent", i);
        if (p < -1 || p >= (int32_t)i)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "joint %u: parent %d does not come before it (parents first)",
                               i, (int)p);
        const marey_transform *r = &s->rest[i];
        marey_quat q = r->rotation;
        if (!finite3(r->translation) || !finite3(r->scale) || !isfinite(q.x) ||
            !isfinite(q.y) || !isfinite(q.z) || !isfinite(q.w))
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "joint %u: rest transform is not finite", i);
        /* 1e-3: far looser than float rounding (~1e-7) but tight enough to catch a
         * rotation that was never normalised or a zero quaternion. */
        if (fabsf(marey_quat_length(q) - 1.0f) > 1e-3f)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "joint %u: rest rotation has length %g, not 1", i,
                               (double)marey_quat_length(q));
        if (s->limits) {
            const marey_joint_limits *l = &s->limits[i];
            if ((unsigned)l->order >= (unsigned)MAREY_EULER_ORDER_COUNT)
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                   "joint %u: limit Euler order %d out of range", i, (int)l->order);
            if ((l->locked | l->bounded) & ~((1u << MAREY_DOF_COUNT) - 1u))
                return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                   "joint %u: limit flags name a DOF beyond 6", i);
            for (int d = 0; d < MAREY_DOF_COUNT; d++) {
                if (!(l->bounded & (1u << d)) || (l->locked & (1u << d))) continue;
                if (!isfinite(l->min[d]) || !isfinite(l->max[d]))
                    return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                       "joint %u: DOF %d bounds are not finite", i, d);
                if (l->min[d] > l->max[d])
                    return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                                       "joint %u: DOF %d has min %g > max %g", i, d,
                                       (double)l->min[d], (double)l->max[d]);
            }
        }
    }
    return MAREY_OK;
}

int32_t marey_skeleton_find(const marey_skeleton *s, const char *name)
{
    if (!s || !s->names || !name) return -1;
    for (uint32_t i = 0; i < s->joint_count; i++)
        if (s->names[i] && !strcmp(s->names[i], name)) return (int32_t)i;
    return -1;
}

void marey_skeleton_rest_pose(const marey_skeleton *s, marey_transform *pose)
{
    if (!s || !pose || !s->joint_count || !s->rest) return;
    memcpy(pose, s->rest, (size_t)s->joint_count * sizeof *pose);
}

/* ---- hierarchy ----------------------------------------------------------------------------- */

bool marey_skeleton_is_descendant(const marey_skeleton *s, uint32_t joint, uint32_t ancestor)
{
    if (!s || joint >= s->joint_count || ancestor >= s->joint_count) return false;
    /* Parents have smaller indices, so the walk can stop as soon as it passes below
     * `ancestor`; the guard on p >= i protects against an unvalidated cycle. */
    int64_t i = joint;
    while (i > (int64_t)ancestor) {
        int32_t p = s->parents[i];
        if (p >= i) return false;
        i = p;
    }
    return i == (int64_t)ancestor;
}

uint32_t marey_skeleton_subtree(const marey_skeleton *s, uint32_t root, uint8_t *in_subtree)
{
    if (!s || !in_subtree) return 0;
    uint32_t n = s->joint_count, count = 0;
    if (root >= n) {
        memset(in_subtree, 0, n);
        return 0;
    }
    memset(in_subtree, 0, root);
    in_subtree[root] = 1;
    count = 1;
    /* Parents first: a joint's flag is final before any child reads it. */
    for (uint32_t i = root + 1; i < n; i++) {
        int32_t p = s->parents[i];
        uint8_t in = (p >= (int32_t)root && p < (int32_t)i) ? in_subtree[p] : 0;
        in_subtree[i] = in;
        count += in;
    }
    return count;
}

uint32_t marey_skeleton_mask_subtree(const marey_skeleton *s, uint32_t root, float weight,
                                     float *mask)
{
    if (!s || !mask || root >= s->joint_count) return 0;
    uint32_t count = 0;
    for (uint32_t i = root; i < s->joint_count; i++)
        if (marey_skeleton_is_descendant(s, i, root)) {
            mask[i] = weight;
            count++;
        }
    return count;
}

/* ---- joint limits --------------------------------------------------------------------------- */

#define ROT_DOFS ((1u << MAREY_DOF_RX) | (1u << MAREY_DOF_RY) | (1u << MAREY_DOF_RZ))

/* Euler angles are stored per axis of the order (angles[i] is about the i-th axis named),
 * while the DOFs are named by axis: the DOF of angle i is RX + axes[i]. */
static float limit_angle(const marey_joint_limits *l, int dof, float a, bool *changed)
{
    float r = a;
    if (l->locked & (1u << dof))
        r = 0.0f;
    else if (l->bounded & (1u << dof))
        r = marey_clampf(a, l->min[dof], l->max[dof]);
    /* 1e-6 rad: the Euler decomposition of a float quaternion is only that accurate, so a
     * smaller change is its noise (a locked angle that is already 0), not a limit. */
    if (fabsf(r - a) > 1e-6f) *changed = true;
    return r;
}

static float limit_offset(const marey_joint_limits *l, int dof, float d)
{
    if (l->locked & (1u << dof)) return 0.0f;
    if (l->bounded & (1u << dof)) return marey_clampf(d, l->min[dof], l->max[dof]);
    return d;
}

/* The rotation of local relative to rest as Euler angles in the limits' order: a[i] is
 * the angle about axis axes[i] (0 X, 1 Y, 2 Z). */
static void rest_relative_euler(const marey_joint_limits *l, marey_transform rest, marey_transform local,
                                float a[3], int axes[3])
{
    marey_quat rel = marey_quat_mul(marey_quat_conjugate(rest.rotation), local.rotation);
    marey_vec3 e;
    marey_euler_from_quat(rel, l->order, &e);
    marey_euler_order_axes(l->order, axes);
    a[0] = e.x, a[1] = e.y, a[2] = e.z;
}

marey_transform marey_joint_limits_apply(const marey_joint_limits *l, marey_transform rest,
                                         marey_transform local)
{
    if (!l || !(l->locked | l->bounded)) return local;
    marey_transform out = local;
    if ((l->locked | l->bounded) & 7u) {
        marey_vec3 d = marey_vec3_sub(local.translation, rest.translation);
        d.x = limit_offset(l, MAREY_DOF_TX, d.x);
        d.y = limit_offset(l, MAREY_DOF_TY, d.y);
        d.z = limit_offset(l, MAREY_DOF_TZ, d.z);
        out.translation = marey_vec3_add(rest.translation, d);
    }
    if ((l->locked | l->bounded) & ROT_DOFS) {
        int axes[3];
        float a[3];
        rest_relative_euler(l, rest, local, a, axes);
        bool changed = false;
        for (int i = 0; i < 3; i++) a[i] = limit_angle(l, MAREY_DOF_RX + axes[i], a[i], &changed);
        /* Unchanged angles: keep the exact input rather than its Euler round trip. */
        if (changed) {
            marey_quat q = marey_quat_mul(
                rest.rotation, marey_euler_to_quat(marey_vec3_make(a[0], a[1], a[2]), l->order));
            q = marey_quat_normalize(q);
            if (marey_quat_dot(q, local.rotation) < 0.0f) q = marey_quat_negate(q);
            out.rotation = q;
        }
    }
    return out;
}

bool marey_joint_limits_check(const marey_joint_limits *l, marey_transform rest,
                              marey_transform local, float tolerance)
{
    if (!l || !(l->locked | l->bounded)) return true;
    marey_vec3 d = marey_vec3_sub(local.translation, rest.translation);
    float dv[3] = {d.x, d.y, d.z};
    for (int i = 0; i < 3; i++) {
        if (l->locked & (1u << i)) {
            if (fabsf(dv[i]) > tolerance) return false;
        } else if (l->bounded & (1u << i)) {
            if (dv[i] < l->min[i] - tolerance || dv[i] > l->max[i] + tolerance) return false;
        }
    }
    if ((l->locked | l->bounded) & ROT_DOFS) {
        int axes[3];
        float a[3];
        rest_relative_euler(l, rest, local, a, axes);
        for (int i = 0; i < 3; i++) {
            int dof = MAREY_DOF_RX + axes[i];
            if (l->locked & (1u << dof)) {
                if (fabsf(a[i]) > tolerance) return false;
            } else if (l->bounded & (1u << dof)) {
                if (a[i] < l->min[dof] - tolerance || a[i] > l->max[dof] + tolerance) return false;
            }
        }
    }
    return true;
}

void marey_skeleton_apply_limits(const marey_skeleton *s, marey_transform *pose, uint32_t begin,
                                 uint32_t end)
{
    if (!s || !s->limits || !pose) return;
    if (end > s->joint_count) end = s->joint_count;
    for (uint32_t i = begin; i < end; i++)
        pose[i] = marey_joint_limits_apply(&s->limits[i], s->rest[i], pose[i]);
}
