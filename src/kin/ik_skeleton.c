/* IK problems over skeleton joints, and IK on top of a pose. */
#include "ik_internal.h"

struct mareyi_ik_skeleton_map {
    uint32_t skeleton_joint_count;
    uint32_t root;
    uint32_t count;            /* joints covered, skeleton order */
    uint32_t *joints;          /* count */
    uint8_t *expanded;         /* per skeleton joint: bit (1 << dof) */
    int32_t *frame_param;      /* per skeleton joint: the parameter its frame follows */
    marey_ik_frame *frame_offset; /* per skeleton joint: its frame in that parameter's */
    double *scale;             /* per skeleton joint × 3: accumulated scale */
    float *angles;             /* per skeleton joint × 3: Euler angles of the pose */
    uint32_t *ends;            /* effector_count */
};

static marey_euler_order joint_order(const marey_skeleton *s, uint32_t j)
{
    return s->limits ? s->limits[j].order : MAREY_EULER_XYZ;
}

static uint8_t expanded_dofs(const marey_skeleton *s, uint32_t j, const marey_ik_skeleton_options *o)
{
    uint8_t locked = s->limits ? s->limits[j].locked : 0;
    uint8_t bounded = s->limits ? s->limits[j].bounded : 0;
    uint8_t e = 0;
    for (int d = 0; d < MAREY_DOF_COUNT; d++) {
        if (locked & (1u << d)) continue;
        bool translation = d < MAREY_DOF_RX;
        if (translation && !(bounded & (1u << d)) && !(o && o->free_translations)) continue;
        e |= (uint8_t)(1u << d);
    }
    return e;
}

static marey_ik_frame frame_translation(double x, double y, double z)
{
    marey_ik_frame f = marey_ik_frame_identity();
    f.t[0] = x, f.t[1] = y, f.t[2] = z;
    return f;
}

static marey_ik_frame frame_axis_rotation(int axis, double angle)
{
    marey_ik_frame f = marey_ik_frame_identity();
    double a[3] = {0, 0, 0};
    a[axis] = 1;
    mareyi_ik_axis_angle_matrix(a, angle, f.r);
    return f;
}

static marey_ik_frame frame_rotation(marey_quat q)
{
    double d[4] = {q.x, q.y, q.z, q.w};
    return marey_ik_frame_from_quat(d, NULL);
}

/* Lays out (or re-places) every parameter from `local` (a pose or the rest pose).
 * Writes joints' origins, axes, limits, the map's frames, and q when not NULL. The
 * parameter order depends only on `expanded`, so both passes agree. */
static void place(marey_ik_problem *p, const marey_skeleton *s, const marey_transform *local,
                  double *q, bool first)
{
    struct mareyi_ik_skeleton_map *m = p->skeleton_map;
    uint32_t at = 0;
    for (uint32_t c = 0; c < m->count; c++) {
        uint32_t j = m->joints[c];
        int32_t par_param = -1;
        marey_ik_frame pending = marey_ik_frame_identity();
        const double *psc = &m->scale[(size_t)m->skeleton_joint_count * 3]; /* the base's */
        if (j != m->root) {
            uint32_t pj = (uint32_t)s->parents[j];
            par_param = m->frame_param[pj];
            pending = m->frame_offset[pj];
            psc = &m->scale[pj * 3];
        }
        const marey_transform *lt = &local[j];
        const marey_transform *rt = &s->rest[j];
        const marey_joint_limits *lim = s->limits ? &s->limits[j] : NULL;
        uint8_t ex = m->expanded[j];
        double tl[3] = {lt->translation.x, lt->translation.y, lt->translation.z};
        double tr[3] = {rt->translation.x, rt->translation.y, rt->translation.z};
        double tf[3];
        for (int k = 0; k < 3; k++) tf[k] = (ex & (1u << k)) ? tr[k] : tl[k];
        pending = marey_ik_frame_mul(pending, frame_translation(psc[0] * tf[0], psc[1] * tf[1], psc[2] * tf[2]));
        for (int k = 0; k < 3; k++) {
            if (!(ex & (1u << k))) continue;
            marey_ik_joint *ij = &p->joints[at];
            ij->type = MAREY_IK_JOINT_PRISMATIC;
            ij->parent = par_param;
            ij->origin = pending;
            ij->axis[0] = ij->axis[1] = ij->axis[2] = 0;
            /* The parent's scale stretches the offset: q stays in the skeleton's local
             * units while the axis carries the model-space length. */
            ij->axis[k] = psc[k];
            if (first) {
                ij->bounded = lim && (lim->bounded & (1u << k));
                ij->lower = ij->bounded ? lim->min[k] : 0;
                ij->upper = ij->bounded ? lim->max[k] : 0;
                p->source[at] = j;
                p->source_dof[at] = (uint8_t)k;
            }
            if (q) q[at] = tl[k] - tr[k];
            pending = marey_ik_frame_identity();
            par_param = (int32_t)at++;
        }
        if (ex & 0x38u) {
            marey_euler_order order = joint_order(s, j);
            int axes[3];
            marey_euler_order_axes(order, axes);
            marey_quat rel = marey_quat_mul(marey_quat_conjugate(rt->rotation), lt->rotation);
            marey_vec3 e;
            marey_euler_from_quat(marey_quat_normalize(rel), order, &e);
            float ang[3] = {e.x, e.y, e.z};
            memcpy(&m->angles[j * 3], ang, sizeof ang);
            pending = marey_ik_frame_mul(pending, frame_rotation(rt->rotation));
            for (int i = 0; i < 3; i++) {
                int dof = MAREY_DOF_RX + axes[i];
                if (!(ex & (1u << dof))) {
                    pending = marey_ik_frame_mul(pending, frame_axis_rotation(axes[i], ang[i]));
                    continue;
                }
                marey_ik_joint *ij = &p->joints[at];
                ij->type = MAREY_IK_JOINT_REVOLUTE;
                ij->parent = par_param;
                ij->origin = pending;
                ij->axis[0] = ij->axis[1] = ij->axis[2] = 0;
                ij->axis[axes[i]] = 1;
                if (first) {
                    ij->bounded = lim && (lim->bounded & (1u << dof));
                    ij->lower = ij->bounded ? lim->min[dof] : 0;
                    ij->upper = ij->bounded ? lim->max[dof] : 0;
                    p->source[at] = j;
                    p->source_dof[at] = (uint8_t)dof;
                }
                if (q) q[at] = ang[i];
                pending = marey_ik_frame_identity();
                par_param = (int32_t)at++;
            }
        } else {
            pending = marey_ik_frame_mul(pending, frame_rotation(lt->rotation));
        }
        m->frame_param[j] = par_param;
        m->frame_offset[j] = pending;
        m->scale[j * 3 + 0] = psc[0] * lt->scale.x;
        m->scale[j * 3 + 1] = psc[1] * lt->scale.y;
        m->scale[j * 3 + 2] = psc[2] * lt->scale.z;
    }
    for (uint32_t e = 0; e < p->effector_count; e++) {
        uint32_t j = m->ends[e];
        p->effectors[e].joint = m->frame_param[j] < 0 ? 0 : (uint32_t)m->frame_param[j];
        p->effectors[e].offset = m->frame_offset[j];
    }
}

#define ALIGN16(x) (((x) + 15u) & ~(size_t)15u)

marey_result marey_ik_problem_from_skeleton(const marey_skeleton *s, uint32_t root,
                                            const uint32_t *ends, uint32_t end_count,
                                            const marey_ik_skeleton_options *options,
                                            const marey_allocator *allocator, marey_ik_problem *out,
                                            marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out is NULL");
    memset(out, 0, sizeof *out);
    if (!s || !s->parents || !s->rest || !ends || end_count == 0)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "a skeleton and at least one end joint are required");
    uint32_t J = s->joint_count;
    if (root >= J) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "root joint %u of %u", root, J);
    /* Which joints lie on a path root → end. */
    uint32_t covered = 0, params = 0;
    size_t bytes = 0;
    uint8_t *mark_scratch = (uint8_t *)marey_alloc(allocator, J);
    if (!mark_scratch) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    memset(mark_scratch, 0, J);
    for (uint32_t e = 0; e < end_count; e++) {
        if (ends[e] >= J) {
            marey_free(allocator, mark_scratch, J);
            return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "end joint %u of %u", ends[e], J);
        }
        int32_t k = (int32_t)ends[e];
        while (k >= 0 && (uint32_t)k != root) {
            mark_scratch[k] = 1;
            k = s->parents[k];
        }
        if (k < 0) {
            marey_free(allocator, mark_scratch, J);
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "joint %u (%s) is not below joint %u (%s)",
                               ends[e], s->names && s->names[ends[e]] ? s->names[ends[e]] : "?", root,
                               s->names && s->names[root] ? s->names[root] : "?");
        }
    }
    mark_scratch[root] = 1;
    for (uint32_t j = 0; j < J; j++)
        if (mark_scratch[j]) {
            covered++;
            uint8_t ex = expanded_dofs(s, j, options);
            for (int d = 0; d < MAREY_DOF_COUNT; d++) params += (ex >> d) & 1u;
        }
    if (params == 0) {
        marey_free(allocator, mark_scratch, J);
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "every DOF on the chain is locked");
    }
    bytes = ALIGN16(sizeof(struct mareyi_ik_skeleton_map)) + ALIGN16(sizeof(marey_ik_joint) * params) +
            ALIGN16(sizeof(marey_ik_effector) * end_count) + ALIGN16(sizeof(uint32_t) * params) +
            ALIGN16(params) + ALIGN16(sizeof(uint32_t) * covered) + ALIGN16(J) +
            ALIGN16(sizeof(int32_t) * J) + ALIGN16(sizeof(marey_ik_frame) * J) +
            ALIGN16(sizeof(double) * 3 * (J + 1)) + ALIGN16(sizeof(float) * 3 * J) +
            ALIGN16(sizeof(uint32_t) * end_count) + 16;
    uint8_t *mem = (uint8_t *)marey_alloc(allocator, bytes);
    if (!mem) {
        marey_free(allocator, mark_scratch, J);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    memset(mem, 0, bytes);
    uint8_t *b = (uint8_t *)(((uintptr_t)mem + 15u) & ~(uintptr_t)15u);
#define TAKE(ptr, type, count)                                                                 \
    do {                                                                                       \
        ptr = (type *)(void *)b;                                                               \
        b += ALIGN16(sizeof(type) * (size_t)(count));                                          \
    } while (0)
    struct mareyi_ik_skeleton_map *m;
    TAKE(m, struct mareyi_ik_skeleton_map, 1);
    TAKE(out->joints, marey_ik_joint, params);
    TAKE(out->effectors, marey_ik_effector, end_count);
    TAKE(out->source, uint32_t, params);
    TAKE(out->source_dof, uint8_t, params);
    TAKE(m->joints, uint32_t, covered);
    TAKE(m->expanded, uint8_t, J);
    TAKE(m->frame_param, int32_t, J);
    TAKE(m->frame_offset, marey_ik_frame, J);
    TAKE(m->scale, double, 3 * (J + 1));
    TAKE(m->angles, float, 3 * J);
    TAKE(m->ends, uint32_t, end_count);
#undef TAKE
    if (allocator) out->allocator = *allocator;
    out->memory = mem;
    out->memory_size = bytes;
    out->skeleton_map = m;
    out->joint_count = params;
    out->effector_count = end_count;
    m->skeleton_joint_count = J;
    m->root = root;
    for (uint32_t j = 0; j < J; j++)
        if (mark_scratch[j]) {
            m->joints[m->count++] = j;
            m->expanded[j] = expanded_dofs(s, j, options);
        }
    marey_free(allocator, mark_scratch, J);
    memcpy(m->ends, ends, sizeof(uint32_t) * end_count);
    for (int k = 0; k < 3; k++) m->scale[3 * J + k] = 1.0;
    out->base = marey_ik_frame_identity();
    out->base_set = true;
    place(out, s, s->rest, NULL, true);
    /* An end joint whose frame no parameter moves cannot be steered. */
    for (uint32_t e = 0; e < end_count; e++)
        if (m->frame_param[ends[e]] < 0) {
            marey_ik_problem_reset(out);
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "no free DOF between joint %u and end joint %u", root, ends[e]);
        }
    /* The reach: the sum of the bone lengths on the chain. */
    double len = 0;
    for (uint32_t c = 0; c < m->count; c++)
        if (m->joints[c] != root) {
            marey_vec3 t = s->rest[m->joints[c]].translation;
            len += sqrt((double)t.x * t.x + (double)t.y * t.y + (double)t.z * t.z);
        }
    out->length_scale = len > 0 ? len : 1.0;
    return MAREY_OK;
}

/* The model-space frame (rigid part) and accumulated scale of joint j's parent, from the
 * pose and model_root. */
static void parent_model(const marey_skeleton *s, const marey_transform *pose,
                         const marey_mat4 *model_root, uint32_t j, marey_ik_frame *frame,
                         double scale[3])
{
    /* Compose root-most first: collect the ancestors. */
    uint32_t chain[256];
    uint32_t n = 0;
    for (int32_t k = s->parents[j]; k >= 0 && n < 256; k = s->parents[k]) chain[n++] = (uint32_t)k;
    marey_ik_frame f = marey_ik_frame_identity();
    double sc[3] = {1, 1, 1};
    if (model_root) {
        marey_transform t;
        if (marey_transform_from_mat4(*model_root, &t)) {
            f = marey_ik_frame_from_transform(t);
            sc[0] = t.scale.x, sc[1] = t.scale.y, sc[2] = t.scale.z;
        }
    }
    while (n-- > 0) {
        const marey_transform *t = &pose[chain[n]];
        marey_ik_frame l = frame_rotation(t->rotation);
        l.t[0] = sc[0] * t->translation.x, l.t[1] = sc[1] * t->translation.y,
        l.t[2] = sc[2] * t->translation.z;
        f = marey_ik_frame_mul(f, l);
        sc[0] *= t->scale.x, sc[1] *= t->scale.y, sc[2] *= t->scale.z;
    }
    *frame = f;
    memcpy(scale, sc, sizeof sc);
}

void marey_ik_problem_set_pose(marey_ik_problem *p, const marey_skeleton *s,
                               const marey_transform *pose, const marey_mat4 *model_root, double *q)
{
    struct mareyi_ik_skeleton_map *m = p ? p->skeleton_map : NULL;
    if (!m || !s || !pose || s->joint_count != m->skeleton_joint_count) return;
    parent_model(s, pose, model_root, m->root, &p->base, &m->scale[3 * (size_t)m->skeleton_joint_count]);
    p->base_set = true;
    place(p, s, pose, q, false);
}

void marey_ik_problem_write_pose(const marey_ik_problem *p, const marey_skeleton *s,
                                 const double *q, marey_transform *pose)
{
    const struct mareyi_ik_skeleton_map *m = p ? p->skeleton_map : NULL;
    if (!m || !s || !q || !pose) return;
    uint32_t at = 0;
    for (uint32_t c = 0; c < m->count; c++) {
        uint32_t j = m->joints[c];
        uint8_t ex = m->expanded[j];
        marey_transform *lt = &pose[j];
        const marey_transform *rt = &s->rest[j];
        float *tv[3] = {&lt->translation.x, &lt->translation.y, &lt->translation.z};
        const float rv[3] = {rt->translation.x, rt->translation.y, rt->translation.z};
        for (int k = 0; k < 3; k++)
            if (ex & (1u << k)) *tv[k] = (float)(rv[k] + q[at++]);
        if (!(ex & 0x38u)) continue;
        marey_euler_order order = joint_order(s, j);
        int axes[3];
        marey_euler_order_axes(order, axes);
        float ang[3];
        memcpy(ang, &m->angles[j * 3], sizeof ang);
        for (int i = 0; i < 3; i++)
            if (ex & (1u << (MAREY_DOF_RX + axes[i]))) ang[i] = (float)q[at++];
        marey_quat r = marey_quat_mul(rt->rotation,
                                      marey_euler_to_quat(marey_vec3_make(ang[0], ang[1], ang[2]), order));
        r = marey_quat_normalize(r);
        /* Stay in the input's hemisphere so a blend with the source pose takes the short arc. */
        if (marey_quat_dot(r, lt->rotation) < 0) r = marey_quat_negate(r);
        lt->rotation = r;
    }
}

marey_result marey_ik_solve_pose(marey_ik_problem *p, const marey_skeleton *s,
                                 marey_transform *pose, const marey_mat4 *model_root,
                                 const marey_ik_target *targets, const marey_ik_options *options,
                                 void *workspace, size_t workspace_size, marey_ik_report *report,
                                 marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (!p || !p->skeleton_map || !s || !pose || !workspace)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "a skeleton problem, its skeleton, a pose and a workspace are required");
    if (s->joint_count != p->skeleton_map->skeleton_joint_count)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "the skeleton has %u joints, the problem was built for %u", s->joint_count,
                           p->skeleton_map->skeleton_joint_count);
    size_t need = marey_ik_workspace_size(p, options);
    if (workspace_size < need)
        return mareyi_fail(error, MAREY_ERROR_BUFFER_TOO_SMALL,
                           "the IK workspace has %zu bytes, the problem needs %zu", workspace_size, need);
    double *q = mareyi_ik_workspace_q(workspace);
    marey_ik_problem_set_pose(p, s, pose, model_root, q);
    marey_result r = marey_ik_solve(p, targets, options, q, workspace, workspace_size, report, error);
    if (r == MAREY_OK || r == MAREY_ERROR_NOT_CONVERGED || r == MAREY_ERROR_UNREACHABLE)
        marey_ik_problem_write_pose(p, s, q, pose);
    return r;
}
