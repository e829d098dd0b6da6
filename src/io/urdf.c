/* URDF loading with marey's XML reader (xml.h): links, joints and visuals into a marey_urdf, then IK
 * problems, an asset (with the visual meshes, urdf_visual.c) and poses from it. */
#include "marey/urdf.h"
#include "services.h"
#include "xml.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h> /* strtod */
#include <string.h>

#define DEFAULT_MEMORY_LIMIT ((size_t)256 << 20)

typedef struct parse_joint {
    marey_urdf_joint j;
    char *parent_name, *child_name;
    bool has_parent, has_child;
} parse_joint;

/* A visual while parsing: its link, and its material's name until resolve(). */
typedef struct parse_visual {
    marey_urdf_visual v;
    uint32_t link;
    char *material_name;
    bool has_geometry, bad;
} parse_visual;

typedef struct parser_state {
    uint32_t line; /* of the tag being read */
    marey_urdf *robot;
    const char *file;
    marey_error *error;
    marey_result result;
    int depth;
    bool in_joint;  /* inside a top-level <joint> */
    bool in_link;   /* inside a top-level <link> */
    bool in_visual; /* inside a <link>'s <visual> */
    bool in_geometry;
    /* The <material> being read (robot-level, or a visual's), or NULL. */
    marey_urdf_material *material;
    int material_depth;
    uint32_t link_cap, joint_cap, visual_cap, material_cap, warning_cap;
    parse_joint *pj; /* joint_count entries while parsing */
    parse_visual *pv;
    uint32_t visual_count;
    marey_warning_fn warning;
    void *warning_user;
    uint32_t max_links, max_joints; /* limits.max_urdf_links, max_urdf_joints */
} parser_state;

static uint32_t cur_line(parser_state *s) { return s->line; }

static void fail_at(parser_state *s, uint32_t line, marey_result r, const char *fmt, ...)
    MAREYI_PRINTF(4, 5);
static void fail_at(parser_state *s, uint32_t line, marey_result r, const char *fmt, ...)
{
    if (s->result != MAREY_OK) return;
    s->result = r;
    va_list ap;
    va_start(ap, fmt);
    mareyi_vfail(s->error, r, fmt, ap);
    va_end(ap);
    mareyi_error_where(s->error, s->file, NULL, line, 0);
}

static const char *attr(const char **atts, const char *name)
{
    for (int i = 0; atts[i]; i += 2)
        if (!strcmp(atts[i], name)) return atts[i + 1];
    return NULL;
}

/* Parses exactly `count` numbers separated by white space. */
static bool parse_numbers(const char *text, double *out, int count)
{
    const char *p = text;
    for (int i = 0; i < count; i++) {
        char *end;
        double v = strtod(p, &end);
        if (end == p || !isfinite(v)) return false;
        out[i] = v;
        p = end;
    }
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r') p++;
    return *p == '\0';
}

static bool grow(parser_state *s, void **array, uint32_t count, uint32_t *cap, size_t elem)
{
    if (count < *cap) return true;
    uint32_t ncap = *cap ? *cap * 2 : 16;
    void *n = marey_arena_array(&s->robot->arena, ncap, elem);
    if (!n) return false;
    if (count) memcpy(n, *array, count * elem);
    *array = n; /* the old array is abandoned in the arena */
    *cap = ncap;
    return true;
}

/* A recoverable problem: kept in robot->warnings and passed to the callback. */
static void warn_at(parser_state *s, uint32_t line, marey_warning_code code, const char *fmt, ...)
    MAREYI_PRINTF(4, 5);
static void warn_at(parser_state *s, uint32_t line, marey_warning_code code, const char *fmt, ...)
{
    marey_urdf *r = s->robot;
    char msg[MAREY_ERROR_MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    marey_warning w = {code, "", line, msg};
    if (s->warning) s->warning(&w, s->warning_user);
    if (!grow(s, (void **)&r->warnings, r->warning_count, &s->warning_cap, sizeof *r->warnings) ||
        !(w.message = marey_arena_strdup(&r->arena, msg)))
        return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory keeping a warning");
    r->warnings[r->warning_count++] = w;
}

/* <color rgba> and <texture filename> of the material being read. */
static void on_material_child(parser_state *s, const char *name, const char **atts, uint32_t line)
{
    marey_urdf_material *m = s->material;
    if (!strcmp(name, "color")) {
        const char *rgba = attr(atts, "rgba");
        double c[4];
        if (!rgba || !parse_numbers(rgba, c, 4)) {
            warn_at(s, line, MAREY_WARNING_IGNORED, "material '%s': <color> without 4 rgba numbers, ignored",
                    m->name ? m->name : "");
            return;
        }
        for (int k = 0; k < 4; k++) m->color[k] = c[k] < 0 ? 0 : c[k] > 1 ? 1 : c[k];
        m->has_color = true;
    } else if (!strcmp(name, "texture")) {
        const char *f = attr(atts, "filename");
        if (!f) return;
        m->texture = marey_arena_strdup(&s->robot->arena, f);
        if (!m->texture) fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
}

static const char *link_name(parser_state *s) { return s->robot->links[s->robot->link_count - 1].name; }

/* A visual's value that cannot be read: the visual is left out with a warning. */
static void bad_visual(parser_state *s, uint32_t line, const char *what, const char *value)
{
    parse_visual *pv = &s->pv[s->visual_count - 1];
    if (pv->bad) return;
    pv->bad = true;
    warn_at(s, line, MAREY_WARNING_IGNORED, "link '%s': a visual's %s '%s' is not valid; the visual is left out",
            link_name(s), what, value ? value : "(missing)");
}

/* Inside <visual> (depth 4) and its <geometry> (depth 5). */
static void on_visual_child(parser_state *s, const char *name, const char **atts, uint32_t line)
{
    marey_urdf *r = s->robot;
    parse_visual *pv = &s->pv[s->visual_count - 1];
    marey_urdf_visual *v = &pv->v;
    if (s->depth == 4) {
        if (!strcmp(name, "origin")) {
            const char *xyz = attr(atts, "xyz"), *rpy = attr(atts, "rpy");
            if (xyz && !parse_numbers(xyz, v->origin_xyz, 3)) return bad_visual(s, line, "origin xyz", xyz);
            if (rpy && !parse_numbers(rpy, v->origin_rpy, 3)) return bad_visual(s, line, "origin rpy", rpy);
        } else if (!strcmp(name, "geometry")) {
            s->in_geometry = true;
        } else if (!strcmp(name, "material")) {
            const char *n = attr(atts, "name");
            if (n && !(pv->material_name = marey_arena_strdup(&r->arena, n)))
                return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
            v->has_material = true;
            v->material.name = pv->material_name;
            v->material.line = line;
            s->material = &v->material;
            s->material_depth = 4;
        }
        return;
    }
    if (s->depth != 5 || !s->in_geometry) return;
    if (pv->has_geometry) {
        warn_at(s, line, MAREY_WARNING_IGNORED, "link '%s': a visual's <geometry> has a second shape <%s>, ignored",
                link_name(s), name);
        return;
    }
    double d[3];
    if (!strcmp(name, "mesh")) {
        const char *f = attr(atts, "filename"), *sc = attr(atts, "scale");
        if (!f || !*f) return bad_visual(s, line, "mesh filename", f);
        v->geometry = MAREY_URDF_GEOMETRY_MESH;
        if (sc) {
            if (!parse_numbers(sc, d, 3)) return bad_visual(s, line, "mesh scale", sc);
            memcpy(v->scale, d, sizeof d);
        }
        if (!(v->filename = marey_arena_strdup(&r->arena, f)))
            return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    } else if (!strcmp(name, "box")) {
        const char *sz = attr(atts, "size");
        if (!sz || !parse_numbers(sz, d, 3) || d[0] < 0 || d[1] < 0 || d[2] < 0)
            return bad_visual(s, line, "box size", sz);
        v->geometry = MAREY_URDF_GEOMETRY_BOX;
        memcpy(v->size, d, sizeof d);
    } else if (!strcmp(name, "cylinder") || !strcmp(name, "sphere")) {
        bool cyl = name[0] == 'c';
        const char *ra = attr(atts, "radius"), *le = attr(atts, "length");
        if (!ra || !parse_numbers(ra, &d[0], 1) || d[0] < 0) return bad_visual(s, line, "radius", ra);
        if (cyl && (!le || !parse_numbers(le, &d[1], 1) || d[1] < 0))
            return bad_visual(s, line, "cylinder length", le);
        v->geometry = cyl ? MAREY_URDF_GEOMETRY_CYLINDER : MAREY_URDF_GEOMETRY_SPHERE;
        v->radius = d[0];
        v->length = cyl ? d[1] : 0;
    } else {
        warn_at(s, line, MAREY_WARNING_UNSUPPORTED, "link '%s': visual geometry <%s> is not one marey draws; "
                "the visual is left out", link_name(s), name);
        pv->bad = true;
        return;
    }
    pv->has_geometry = true;
}

static void start_element(parser_state *s, const char *name, const char **atts)
{
    marey_urdf *r = s->robot;
    s->depth++;
    if (s->result != MAREY_OK) return;
    uint32_t line = cur_line(s);
    if (s->material && s->depth == s->material_depth + 1) return on_material_child(s, name, atts, line);
    if (s->in_visual && s->depth >= 4) return on_visual_child(s, name, atts, line);
    if (s->in_link && s->depth == 3 && !strcmp(name, "visual")) {
        if (!grow(s, (void **)&s->pv, s->visual_count, &s->visual_cap, sizeof *s->pv))
            return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        parse_visual *pv = &s->pv[s->visual_count++];
        memset(pv, 0, sizeof *pv);
        pv->link = r->link_count - 1;
        pv->v.scale[0] = pv->v.scale[1] = pv->v.scale[2] = 1;
        pv->v.line = line;
        const char *n = attr(atts, "name");
        if (n && !(pv->v.name = marey_arena_strdup(&r->arena, n)))
            return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
        s->in_visual = true;
        return;
    }
    if (s->depth == 1) {
        if (strcmp(name, "robot"))
            return fail_at(s, line, MAREY_ERROR_INVALID_DATA, "the root element is <%s>, not <robot>", name);
        const char *n = attr(atts, "name");
        r->name = marey_arena_strdup(&r->arena, n ? n : "");
        return;
    }
    if (s->depth == 2) {
        if (!strcmp(name, "link")) {
            const char *n = attr(atts, "name");
            if (!n) return fail_at(s, line, MAREY_ERROR_INVALID_DATA, "<link> without a name");
            if (r->link_count >= s->max_links)
                return fail_at(s, line, MAREY_ERROR_LIMIT, "more than limits.max_urdf_links (%u) links",
                               s->max_links);
            if (!grow(s, (void **)&r->links, r->link_count, &s->link_cap, sizeof *r->links))
                return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
            marey_urdf_link *l = &r->links[r->link_count++];
            l->name = marey_arena_strdup(&r->arena, n);
            l->parent_joint = -1;
            l->line = line;
            l->visual_count = 0;
            l->visuals = NULL;
            if (!l->name) return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
            s->in_link = true;
        } else if (!strcmp(name, "material")) {
            const char *n = attr(atts, "name");
            if (!n) {
                warn_at(s, line, MAREY_WARNING_IGNORED, "a robot-level <material> without a name, ignored");
                return;
            }
            if (!grow(s, (void **)&r->materials, r->material_count, &s->material_cap, sizeof *r->materials))
                return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
            marey_urdf_material *m = &r->materials[r->material_count++];
            memset(m, 0, sizeof *m);
            m->line = line;
            if (!(m->name = marey_arena_strdup(&r->arena, n)))
                return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
            s->material = m;
            s->material_depth = 2;
        } else if (!strcmp(name, "joint")) {
            const char *n = attr(atts, "name"), *t = attr(atts, "type");
            if (!n) return fail_at(s, line, MAREY_ERROR_INVALID_DATA, "<joint> without a name");
            if (r->joint_count >= s->max_joints)
                return fail_at(s, line, MAREY_ERROR_LIMIT, "more than limits.max_urdf_joints (%u) joints",
                               s->max_joints);
            if (!t)
                return fail_at(s, line, MAREY_ERROR_INVALID_DATA, "joint '%s' has no type", n);
            static const char *const types[] = {"fixed", "revolute", "continuous", "prismatic",
                                                "floating", "planar"};
            int type = -1;
            for (int i = 0; i < 6; i++)
                if (!strcmp(t, types[i])) type = i;
            if (type < 0)
                return fail_at(s, line, MAREY_ERROR_INVALID_DATA,
                               "joint '%s' has unknown type '%s'", n, t);
            if (!grow(s, (void **)&s->pj, r->joint_count, &s->joint_cap, sizeof *s->pj))
                return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
            parse_joint *pj = &s->pj[r->joint_count++];
            memset(pj, 0, sizeof *pj);
            pj->j.name = marey_arena_strdup(&r->arena, n);
            pj->j.type = (marey_urdf_joint_type)type;
            pj->j.axis[0] = 1; /* URDF's default axis */
            pj->j.line = line;
            if (!pj->j.name) return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
            s->in_joint = true;
        }
        return;
    }
    if (s->depth == 3 && s->in_joint) {
        parse_joint *pj = &s->pj[r->joint_count - 1];
        const char *jn = pj->j.name;
        if (!strcmp(name, "origin")) {
            const char *xyz = attr(atts, "xyz"), *rpy = attr(atts, "rpy");
            if (xyz && !parse_numbers(xyz, pj->j.origin_xyz, 3))
                return fail_at(s, line, MAREY_ERROR_PARSE,
                               "joint '%s': origin xyz '%s' is not 3 numbers", jn, xyz);
            if (rpy && !parse_numbers(rpy, pj->j.origin_rpy, 3))
                return fail_at(s, line, MAREY_ERROR_PARSE,
                               "joint '%s': origin rpy '%s' is not 3 numbers", jn, rpy);
        } else if (!strcmp(name, "parent") || !strcmp(name, "child")) {
            const char *l = attr(atts, "link");
            if (!l)
                return fail_at(s, line, MAREY_ERROR_INVALID_DATA,
                               "joint '%s': <%s> without a link attribute", jn, name);
            char *copy = marey_arena_strdup(&r->arena, l);
            if (!copy) return fail_at(s, line, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
            if (name[0] == 'p')
                pj->parent_name = copy, pj->has_parent = true;
            else
                pj->child_name = copy, pj->has_child = true;
        } else if (!strcmp(name, "axis")) {
            const char *xyz = attr(atts, "xyz");
            if (!xyz)
                return fail_at(s, line, MAREY_ERROR_INVALID_DATA,
                               "joint '%s': <axis> without xyz", jn);
            double a[3];
            if (!parse_numbers(xyz, a, 3))
                return fail_at(s, line, MAREY_ERROR_PARSE,
                               "joint '%s': axis '%s' is not 3 numbers", jn, xyz);
            double len = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
            if (pj->j.type != MAREY_URDF_JOINT_FIXED) {
                /* A zero axis has no direction to turn about or slide along. */
                if (!(len > 1e-12))
                    return fail_at(s, line, MAREY_ERROR_INVALID_DATA, "joint '%s': zero axis", jn);
                for (int k = 0; k < 3; k++) pj->j.axis[k] = a[k] / len;
            }
        } else if (!strcmp(name, "limit")) {
            static const char *const keys[4] = {"lower", "upper", "effort", "velocity"};
            double v[4] = {0, 0, 0, 0};
            for (int k = 0; k < 4; k++) {
                const char *t = attr(atts, keys[k]);
                if (!t) {
                    /* lower and upper default to 0; effort and velocity are required. */
                    if (k >= 2 && (pj->j.type == MAREY_URDF_JOINT_REVOLUTE ||
                                   pj->j.type == MAREY_URDF_JOINT_PRISMATIC))
                        return fail_at(s, line, MAREY_ERROR_INVALID_DATA,
                                       "joint '%s': <limit> has no %s", jn, keys[k]);
                    continue;
                }
                if (!parse_numbers(t, &v[k], 1))
                    return fail_at(s, line, MAREY_ERROR_PARSE,
                                   "joint '%s': limit %s '%s' is not a number", jn, keys[k], t);
            }
            if (v[0] > v[1])
                return fail_at(s, line, MAREY_ERROR_INVALID_DATA,
                               "joint '%s': lower limit %g above upper limit %g", jn, v[0], v[1]);
            pj->j.has_limit = true;
            pj->j.lower = v[0], pj->j.upper = v[1], pj->j.effort = v[2], pj->j.velocity = v[3];
        }
    }
}

static void end_element(parser_state *s, const char *name)
{
    if (s->depth == 2 && !strcmp(name, "joint")) s->in_joint = false;
    if (s->depth == 2 && !strcmp(name, "link")) s->in_link = false;
    if (s->material && s->depth == s->material_depth) s->material = NULL;
    if (s->in_visual && s->depth == 4 && !strcmp(name, "geometry")) s->in_geometry = false;
    if (s->in_visual && s->depth == 3) {
        s->in_visual = false;
        s->in_geometry = false;
        parse_visual *pv = &s->pv[s->visual_count - 1];
        if (!pv->bad && !pv->has_geometry && s->result == MAREY_OK) {
            pv->bad = true;
            warn_at(s, pv->v.line, MAREY_WARNING_IGNORED, "link '%s': a visual without geometry is left out",
                    link_name(s));
        }
    }
    s->depth--;
}

static marey_result on_start(void *user, const char *name, const char **atts, uint32_t line, uint32_t column)
{
    (void)column;
    parser_state *s = (parser_state *)user;
    s->line = line;
    start_element(s, name, atts);
    return s->result;
}

static marey_result on_end(void *user, const char *name, uint32_t line, uint32_t column)
{
    (void)column;
    parser_state *s = (parser_state *)user;
    s->line = line;
    end_element(s, name);
    return s->result;
}

/* Visuals onto their links (each link's in file order), their materials merged over the
 * robot-level ones they name. */
static void resolve_visuals(parser_state *s)
{
    marey_urdf *r = s->robot;
    uint32_t *counts = (uint32_t *)marey_arena_array(&r->arena, r->link_count, sizeof *counts);
    if (!counts) return fail_at(s, 1, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    for (uint32_t i = 0; i < s->visual_count; i++)
        if (!s->pv[i].bad) counts[s->pv[i].link]++;
    for (uint32_t l = 0; l < r->link_count; l++) {
        if (!counts[l]) continue;
        r->links[l].visuals = (marey_urdf_visual *)marey_arena_array(&r->arena, counts[l], sizeof(marey_urdf_visual));
        if (!r->links[l].visuals) return fail_at(s, 1, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    for (uint32_t i = 0; i < s->visual_count; i++) {
        parse_visual *pv = &s->pv[i];
        if (pv->bad) continue;
        marey_urdf_visual *v = &pv->v;
        if (pv->material_name) {
            const marey_urdf_material *named = NULL;
            for (uint32_t k = 0; k < r->material_count && !named; k++)
                if (!strcmp(r->materials[k].name, pv->material_name)) named = &r->materials[k];
            if (named) {
                if (!v->material.has_color && named->has_color) {
                    v->material.has_color = true;
                    memcpy(v->material.color, named->color, sizeof v->material.color);
                }
                if (!v->material.texture) v->material.texture = named->texture;
            } else if (!v->material.has_color && !v->material.texture) {
                warn_at(s, v->material.line, MAREY_WARNING_IGNORED,
                        "link '%s': material '%s' is not defined; the visual keeps the default colour",
                        r->links[pv->link].name, pv->material_name);
                if (s->result != MAREY_OK) return;
            }
        }
        marey_urdf_link *l = &r->links[pv->link];
        l->visuals[l->visual_count++] = *v;
    }
}

static int32_t find_link(const marey_urdf *r, const char *name)
{
    for (uint32_t i = 0; i < r->link_count; i++)
        if (!strcmp(r->links[i].name, name)) return (int32_t)i;
    return -1;
}

/* Links, parents and the root once the whole file is read. */
static void resolve(parser_state *s)
{
    marey_urdf *r = s->robot;
    if (r->link_count == 0) return fail_at(s, 1, MAREY_ERROR_INVALID_DATA, "the robot has no links");
    for (uint32_t i = 0; i < r->link_count; i++)
        for (uint32_t k = 0; k < i; k++)
            if (!strcmp(r->links[i].name, r->links[k].name))
                return fail_at(s, r->links[i].line, MAREY_ERROR_INVALID_DATA,
                               "link '%s' is defined twice (first on line %u)", r->links[i].name,
                               r->links[k].line);
    r->joints = (marey_urdf_joint *)marey_arena_array(&r->arena, r->joint_count ? r->joint_count : 1,
                                                      sizeof *r->joints);
    if (!r->joints) return fail_at(s, 1, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    for (uint32_t i = 0; i < r->joint_count; i++) {
        parse_joint *pj = &s->pj[i];
        marey_urdf_joint *j = &pj->j;
        for (uint32_t k = 0; k < i; k++)
            if (!strcmp(s->pj[k].j.name, j->name))
                return fail_at(s, j->line, MAREY_ERROR_INVALID_DATA,
                               "joint '%s' is defined twice (first on line %u)", j->name,
                               s->pj[k].j.line);
        if (!pj->has_parent || !pj->has_child)
            return fail_at(s, j->line, MAREY_ERROR_INVALID_DATA, "joint '%s' has no <%s>", j->name,
                           pj->has_parent ? "child" : "parent");
        if ((j->type == MAREY_URDF_JOINT_REVOLUTE || j->type == MAREY_URDF_JOINT_PRISMATIC) &&
            !j->has_limit)
            return fail_at(s, j->line, MAREY_ERROR_INVALID_DATA,
                           "joint '%s' (%s) has no <limit>", j->name,
                           j->type == MAREY_URDF_JOINT_REVOLUTE ? "revolute" : "prismatic");
        int32_t p = find_link(r, pj->parent_name), c = find_link(r, pj->child_name);
        if (p < 0)
            return fail_at(s, j->line, MAREY_ERROR_INVALID_DATA,
                           "joint '%s': parent link '%s' does not exist", j->name, pj->parent_name);
        if (c < 0)
            return fail_at(s, j->line, MAREY_ERROR_INVALID_DATA,
                           "joint '%s': child link '%s' does not exist", j->name, pj->child_name);
        if (p == c)
            return fail_at(s, j->line, MAREY_ERROR_INVALID_DATA,
                           "joint '%s' joins link '%s' to itself (a cycle)", j->name, pj->child_name);
        if (r->links[c].parent_joint >= 0)
            return fail_at(s, j->line, MAREY_ERROR_INVALID_DATA,
                           "link '%s' is the child of two joints ('%s' and '%s')", pj->child_name,
                           s->pj[r->links[c].parent_joint].j.name, j->name);
        j->parent_link = (uint32_t)p, j->child_link = (uint32_t)c;
        r->links[c].parent_joint = (int32_t)i;
        r->joints[i] = *j;
    }
    int32_t root = -1;
    uint32_t roots = 0;
    for (uint32_t i = 0; i < r->link_count; i++)
        if (r->links[i].parent_joint < 0) roots++, root = root < 0 ? (int32_t)i : root;
    /* Every link has a parent joint: they form cycles. */
    if (roots == 0)
        return fail_at(s, r->links[0].line, MAREY_ERROR_INVALID_DATA,
                       "the joints form a cycle: no link is the root");
    /* Walking up from every link must reach the root within link_count steps. */
    for (uint32_t i = 0; i < r->link_count; i++) {
        uint32_t l = i, steps = 0;
        while (r->links[l].parent_joint >= 0) {
            l = r->joints[r->links[l].parent_joint].parent_link;
            if (++steps > r->link_count)
                return fail_at(s, r->links[i].line, MAREY_ERROR_INVALID_DATA,
                               "link '%s' is on a cycle of joints", r->links[i].name);
        }
    }
    if (roots > 1) {
        int32_t second = -1;
        for (uint32_t i = 0; i < r->link_count; i++)
            if (r->links[i].parent_joint < 0 && (int32_t)i != root) {
                second = (int32_t)i;
                break;
            }
        return fail_at(s, r->links[second].line, MAREY_ERROR_INVALID_DATA,
                       "%u root links ('%s' and '%s' have no parent joint); a robot is one tree",
                       roots, r->links[root].name, r->links[second].name);
    }
    r->root_link = (uint32_t)root;
    resolve_visuals(s);
}

marey_result marey_urdf_load_memory(const void *data, size_t size, const char *name,
                                    const marey_load_options *options, marey_urdf **out,
                                    marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out is NULL");
    *out = NULL;
    if (!data && size) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "data is NULL");
    const char *file = name ? name : "<memory>";
    marey_load_limits lim = marey_load_limits_resolve(options);
    if (size > lim.max_urdf_file_bytes) {
        mareyi_error_where(error, file, NULL, 0, 0);
        return mareyi_fail(error, MAREY_ERROR_LIMIT,
                           "the file has %zu bytes, more than limits.max_urdf_file_bytes (%llu)", size,
                           (unsigned long long)lim.max_urdf_file_bytes);
    }
    marey_arena arena;
    marey_arena_init(&arena, options ? &options->allocator : NULL,
                     options && options->memory_limit ? options->memory_limit : DEFAULT_MEMORY_LIMIT);
    marey_urdf *robot = (marey_urdf *)marey_arena_alloc(&arena, sizeof *robot);
    if (!robot) {
        marey_arena_reset(&arena);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    robot->arena = arena;
    parser_state s;
    memset(&s, 0, sizeof s);
    s.robot = robot;
    s.file = file;
    s.error = error;
    s.max_links = lim.max_urdf_links;
    s.max_joints = lim.max_urdf_joints;
    if (options) s.warning = options->warning, s.warning_user = options->warning_user;
    if (name && !(robot->file = marey_arena_strdup(&robot->arena, name))) {
        marey_urdf_free(robot);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    /* The XML reader's scratch (the open elements' names and the current tag) comes from
     * the caller's allocator, under the same memory limit as the robot. */
    mareyi_xml_options xo = {0};
    xo.file = file;
    xo.memory_limit = robot->arena.limit;
    xo.allocator = &robot->arena.allocator;
    xo.start = on_start;
    xo.end = on_end;
    xo.user = &s;
    marey_result xr = mareyi_xml_parse((const char *)data, size, &xo, error);
    if (xr != MAREY_OK && s.result == MAREY_OK) {
        /* The reader's own error: its message and position are in `error`. */
        s.result = xr;
        char msg[MAREY_ERROR_MESSAGE_MAX];
        snprintf(msg, sizeof msg, "%s", error ? error->message : "");
        if (xr == MAREY_ERROR_PARSE) mareyi_fail(error, xr, "malformed XML: %s", msg);
        else if (xr == MAREY_ERROR_OUT_OF_MEMORY) mareyi_fail(error, xr, "out of memory parsing XML");
    }
    if (s.result == MAREY_OK && !robot->name)
        fail_at(&s, 1, MAREY_ERROR_INVALID_DATA, "no <robot> element");
    if (s.result == MAREY_OK) resolve(&s);
    if (s.result != MAREY_OK) {
        marey_urdf_free(robot);
        return s.result;
    }
    *out = robot;
    return MAREY_OK;
}

marey_result marey_urdf_load_file(const char *path, const marey_load_options *options,
                                  marey_urdf **out, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (out) *out = NULL;
    if (!path) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "path is NULL");
    size_t limit = options && options->memory_limit ? options->memory_limit : DEFAULT_MEMORY_LIMIT;
    /* A file past limits.max_urdf_file_bytes is refused before it is read. */
    uint64_t max_file = marey_load_limits_resolve(options).max_urdf_file_bytes;
    bool by_limit = max_file < limit;
    marey_buffer text;
    marey_result r = mareyi_file_read(path, options ? &options->allocator : NULL,
                                      by_limit ? (size_t)max_file : limit, &text, error);
    if (r == MAREY_ERROR_LIMIT && by_limit) {
        mareyi_fail(error, r, "the file has more than limits.max_urdf_file_bytes (%llu) bytes",
                    (unsigned long long)max_file);
        mareyi_error_where(error, path, NULL, 0, 0);
    }
    if (r) return r;
    r = marey_urdf_load_memory(text.data, text.size, path, options, out, error);
    marey_buffer_free(&text);
    return r;
}

void marey_urdf_free(marey_urdf *robot)
{
    if (!robot) return;
    marey_arena arena = robot->arena;
    marey_arena_reset(&arena);
}

int32_t marey_urdf_find_link(const marey_urdf *robot, const char *name)
{
    return robot && name ? find_link(robot, name) : -1;
}

int32_t marey_urdf_find_joint(const marey_urdf *robot, const char *name)
{
    if (!robot || !name) return -1;
    for (uint32_t i = 0; i < robot->joint_count; i++)
        if (!strcmp(robot->joints[i].name, name)) return (int32_t)i;
    return -1;
}

marey_result marey_urdf_chain(const marey_urdf *r, const char *base, const char *tip,
                              uint32_t *joints, uint32_t capacity, uint32_t *count,
                              marey_error *error)
{
    if (!r || !base || !tip || !count)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "robot, base, tip and count are required");
    int32_t b = find_link(r, base), t = find_link(r, tip);
    if (b < 0) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no link named '%s'", base);
    if (t < 0) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "no link named '%s'", tip);
    uint32_t n = 0;
    int32_t l = t;
    while (l != b) {
        int32_t j = r->links[l].parent_joint;
        if (j < 0)
            return mareyi_fail(error, MAREY_ERROR_INVALID_DATA,
                               "link '%s' is not below link '%s'", tip, base);
        n++;
        l = (int32_t)r->joints[j].parent_link;
    }
    *count = n;
    if (!joints) return MAREY_OK;
    if (capacity < n)
        return mareyi_fail(error, MAREY_ERROR_BUFFER_TOO_SMALL, "the chain has %u joints", n);
    l = t;
    for (uint32_t k = n; k-- > 0;) {
        joints[k] = (uint32_t)r->links[l].parent_joint;
        l = (int32_t)r->joints[joints[k]].parent_link;
    }
    return MAREY_OK;
}

marey_result marey_urdf_ik_problem(const marey_urdf *r, const char *base, const char *tip,
                                   const marey_allocator *allocator, marey_ik_problem *out,
                                   marey_error *error)
{
    if (!out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "out is NULL");
    memset(out, 0, sizeof *out);
    uint32_t len = 0;
    marey_result res = marey_urdf_chain(r, base, tip, NULL, 0, &len, error);
    if (res != MAREY_OK) return res;
    uint32_t moving = 0;
    uint32_t chain_buf[256];
    if (len > 256) return mareyi_fail(error, MAREY_ERROR_LIMIT, "chains longer than 256 joints are not supported");
    res = marey_urdf_chain(r, base, tip, chain_buf, 256, &len, error);
    if (res != MAREY_OK) return res;
    for (uint32_t k = 0; k < len; k++) {
        const marey_urdf_joint *j = &r->joints[chain_buf[k]];
        if (j->type == MAREY_URDF_JOINT_FLOATING || j->type == MAREY_URDF_JOINT_PLANAR)
            return mareyi_fail(error, MAREY_ERROR_UNSUPPORTED,
                               "joint '%s' is %s: IK chains take revolute, continuous, prismatic "
                               "and fixed joints", j->name,
                               j->type == MAREY_URDF_JOINT_FLOATING ? "floating" : "planar");
        if (j->type != MAREY_URDF_JOINT_FIXED) moving++;
    }
    if (moving == 0)
        return mareyi_fail(error, MAREY_ERROR_INVALID_DATA, "no moving joint between '%s' and '%s'",
                           base, tip);
    size_t bytes = sizeof(marey_ik_joint) * moving + sizeof(marey_ik_effector) +
                   sizeof(uint32_t) * moving + 64;
    uint8_t *mem = (uint8_t *)marey_alloc(allocator, bytes);
    if (!mem) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    memset(mem, 0, bytes);
    if (allocator) out->allocator = *allocator;
    out->memory = mem;
    out->memory_size = bytes;
    out->joints = (marey_ik_joint *)(void *)mem;
    out->effectors = (marey_ik_effector *)(void *)(mem + sizeof(marey_ik_joint) * moving);
    out->source = (uint32_t *)(void *)(mem + sizeof(marey_ik_joint) * moving + sizeof(marey_ik_effector));
    out->joint_count = moving;
    out->effector_count = 1;
    /* Fixed joints accumulate into `pending`, which becomes the next moving joint's
     * origin (or the effector's offset after the last one). */
    marey_ik_frame pending = marey_ik_frame_identity();
    double length = 0;
    uint32_t at = 0;
    for (uint32_t k = 0; k < len; k++) {
        const marey_urdf_joint *j = &r->joints[chain_buf[k]];
        marey_ik_frame o = marey_ik_frame_from_xyz_rpy(j->origin_xyz, j->origin_rpy);
        length += sqrt(j->origin_xyz[0] * j->origin_xyz[0] + j->origin_xyz[1] * j->origin_xyz[1] +
                       j->origin_xyz[2] * j->origin_xyz[2]);
        pending = marey_ik_frame_mul(pending, o);
        if (j->type == MAREY_URDF_JOINT_FIXED) continue;
        marey_ik_joint *ij = &out->joints[at];
        ij->type = j->type == MAREY_URDF_JOINT_PRISMATIC ? MAREY_IK_JOINT_PRISMATIC
                                                         : MAREY_IK_JOINT_REVOLUTE;
        ij->parent = (int32_t)at - 1;
        ij->origin = pending;
        memcpy(ij->axis, j->axis, sizeof ij->axis);
        ij->bounded = j->type != MAREY_URDF_JOINT_CONTINUOUS;
        ij->lower = j->lower, ij->upper = j->upper;
        out->source[at] = chain_buf[k];
        at++;
        pending = marey_ik_frame_identity();
    }
    out->effectors[0].joint = moving - 1;
    out->effectors[0].offset = pending;
    out->base = marey_ik_frame_identity();
    out->base_set = true;
    out->length_scale = length > 0 ? length : 1.0;
    return MAREY_OK;
}

void marey_urdf_pose(const marey_urdf *r, const marey_asset *a, const double *values,
                     marey_transform *pose)
{
    for (uint32_t i = 0; i < r->link_count && i < a->node_count; i++) {
        marey_transform t = marey_transform_identity();
        int32_t pj = r->links[i].parent_joint;
        if (pj >= 0) {
            const marey_urdf_joint *j = &r->joints[pj];
            marey_ik_frame o = marey_ik_frame_from_xyz_rpy(j->origin_xyz, j->origin_rpy);
            double q = values ? values[pj] : 0.0;
            marey_ik_frame m = marey_ik_frame_identity();
            if (j->type == MAREY_URDF_JOINT_REVOLUTE || j->type == MAREY_URDF_JOINT_CONTINUOUS) {
                double h = 0.5 * q, s = sin(h);
                double qq[4] = {j->axis[0] * s, j->axis[1] * s, j->axis[2] * s, cos(h)};
                m = marey_ik_frame_from_quat(qq, NULL);
            } else if (j->type == MAREY_URDF_JOINT_PRISMATIC) {
                for (int k = 0; k < 3; k++) m.t[k] = j->axis[k] * q;
            }
            marey_ik_frame f = marey_ik_frame_mul(o, m);
            t.translation = marey_vec3_make((float)f.t[0], (float)f.t[1], (float)f.t[2]);
            double fq[4];
            marey_ik_frame_rotation_quat(&f, fq);
            t.rotation = marey_quat_make((float)fq[0], (float)fq[1], (float)fq[2], (float)fq[3]);
        }
        pose[a->nodes[i].joint] = t;
    }
    /* The visuals' nodes, and whatever their files brought, stay at rest. */
    for (uint32_t i = r->link_count; i < a->node_count; i++)
        pose[a->nodes[i].joint] = a->skeleton.rest[a->nodes[i].joint];
}
