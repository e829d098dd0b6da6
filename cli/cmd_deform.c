/* marey deform IN [DEFORMER ...] -o OUT — twist, vortex, bend, taper, squash and lattices
 * applied to every mesh of an OBJ or glTF file, in each mesh's own (object) space. */
#include "cli.h"

#include "marey/formats.h"
#include "marey/asset.h"
#include "marey/deform.h"
#include "marey/gltf.h"
#include "marey/obj.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

const char marey_cli_deform_summary[] = "twist, bend, taper, squash or lattice-deform a mesh";

/* ---- values that may be animated ------------------------------------------------------ */

#define MAX_KEYS 64

typedef struct anim_value {
    bool given;
    float value; /* the constant, or the value at --time */
    uint32_t key_count;
    float times[MAX_KEYS], values[MAX_KEYS];
    marey_curve curve;
} anim_value;

typedef struct deform_spec {
    const char *flag; /* "--twist" */
    marey_deformer d;
    anim_value amount, envelope, from, to;
    const char *lattice_path;
    char *lattice_owned; /* file=PATH, copied out of the argument */
} deform_spec;

static bool parse_num(const char *s, size_t n, float *out)
{
    char buf[64];
    if (n == 0 || n >= sizeof buf) return false;
    memcpy(buf, s, n);
    buf[n] = '\0';
    char *end = NULL;
    errno = 0;
    double d = strtod(buf, &end);
    if (*end || !isfinite(d) || fabs(d) > 3.0e38) return false;
    *out = (float)d;
    return true;
}

/* "x,y,z" */
static bool parse_vec3(const char *s, marey_vec3 *out)
{
    float v[3];
    for (int i = 0; i < 3; i++) {
        const char *c = strchr(s, ',');
        size_t n = c ? (size_t)(c - s) : strlen(s);
        if (!parse_num(s, n, &v[i]) || (i < 2) != (c != NULL)) return false;
        s = c ? c + 1 : s + n;
    }
    *out = marey_vec3_make(v[0], v[1], v[2]);
    return true;
}

/* "x", "-y", ... or "x,y,z". */
static bool parse_axis(const char *s, marey_vec3 *out)
{
    float sign = 1;
    const char *a = s;
    if (*a == '-' || *a == '+') sign = *a++ == '-' ? -1.0f : 1.0f;
    if ((a[0] == 'x' || a[0] == 'X') && !a[1]) return *out = marey_vec3_make(sign, 0, 0), true;
    if ((a[0] == 'y' || a[0] == 'Y') && !a[1]) return *out = marey_vec3_make(0, sign, 0), true;
    if ((a[0] == 'z' || a[0] == 'Z') && !a[1]) return *out = marey_vec3_make(0, 0, sign), true;
    return parse_vec3(s, out);
}

/* A value or keys "V:V:..." / "V@T:V@T:...", times `scale` (degrees to radians). */
static int parse_anim(const char *flag, const char *key, const char *s, float scale, float time,
                      anim_value *out)
{
    out->given = true;
    if (!strchr(s, ':')) {
        if (!parse_num(s, strlen(s), &out->value))
            return marey_cli_usage_error("deform", "%s: key '%s': bad number '%s'", flag, key, s);
        out->value *= scale;
        return 0;
    }
    int timed = -1;
    uint32_t n = 0;
    for (const char *p = s;;) {
        const char *c = strchr(p, ':');
        size_t len = c ? (size_t)(c - p) : strlen(p);
        if (n == MAX_KEYS)
            return marey_cli_usage_error("deform", "%s: key '%s': more than %d keys", flag, key,
                                         MAX_KEYS);
        const char *at = memchr(p, '@', len);
        if (timed >= 0 && timed != (at != NULL))
            return marey_cli_usage_error(
                "deform", "%s: key '%s': give a time to every key (V@T) or to none (V:V:...)",
                flag, key);
        timed = at != NULL;
        size_t vlen = at ? (size_t)(at - p) : len;
        float v, t = (float)n;
        if (!parse_num(p, vlen, &v) || (at && !parse_num(at + 1, len - vlen - 1, &t)))
            return marey_cli_usage_error("deform", "%s: key '%s': bad key '%.*s' in '%s'", flag,
                                         key, (int)len, p, s);
        if (n && !(t > out->times[n - 1]))
            return marey_cli_usage_error("deform",
                                         "%s: key '%s': key times must increase ('%s')", flag, key,
                                         s);
        out->times[n] = t;
        out->values[n] = v * scale;
        n++;
        if (!c) break;
        p = c + 1;
    }
    out->key_count = n;
    memset(&out->curve, 0, sizeof out->curve);
    out->curve.type = MAREY_CURVE_SCALAR;
    out->curve.dim = 1;
    out->curve.key_count = n;
    out->curve.times = out->times;
    out->curve.values = out->values;
    out->curve.interp = MAREY_INTERP_LINEAR;
    out->curve.pre = out->curve.post = MAREY_EXTRAP_CONSTANT;
    marey_curve_eval(&out->curve, time, NULL, &out->value, NULL);
    return 0;
}

static const marey_curve *curve_of(const anim_value *a) { return a->key_count ? &a->curve : NULL; }

/* Parses "k=v,k=v" for one deformer. Pieces without '=' continue the previous value
 * (center=1,2,3). Returns 0 or the exit code. */
static int parse_spec(deform_spec *sp, marey_deformer_type type, const char *flag, const char *arg,
                      float time)
{
    memset(sp, 0, sizeof *sp);
    sp->flag = flag;
    sp->d = marey_deformer_default(type);
    if (type == MAREY_DEFORMER_FFD && !strchr(arg, '=')) {
        sp->lattice_path = arg;
        return 0;
    }
    char *copy = strdup(arg);
    if (!copy) return marey_cli_usage_error("deform", "out of memory");
    /* Split into key=value pairs. */
    char *keys[32], *vals[32];
    int n = 0;
    int rc = 0;
    for (char *p = copy, *next; p; p = next) {
        char *c = strchr(p, ',');
        next = c ? c + 1 : NULL;
        if (c) *c = '\0';
        char *eq = strchr(p, '=');
        if (!eq) {
            if (!n || !*p) {
                rc = marey_cli_usage_error("deform", "%s: '%s' is not key=value", flag, p);
                goto done;
            }
            /* Re-join with the previous value: the pieces are adjacent in `copy`. */
            p[-1] = ',';
            continue;
        }
        if (n == 32) {
            rc = marey_cli_usage_error("deform", "%s: too many keys", flag);
            goto done;
        }
        *eq = '\0';
        keys[n] = p;
        vals[n] = eq + 1;
        for (int k = 0; k < n; k++)
            if (!strcmp(keys[k], p)) {
                rc = marey_cli_usage_error("deform", "%s: key '%s' given twice", flag, p);
                goto done;
            }
        n++;
    }
    const float deg = (float)(MAREY_PI / 180.0);
    bool has_main = type == MAREY_DEFORMER_FFD;
    for (int k = 0; k < n && !rc; k++) {
        const char *key = keys[k], *v = vals[k];
        bool frame = type != MAREY_DEFORMER_FFD;
        bool region = frame && type != MAREY_DEFORMER_SQUASH;
        if (!*v) {
            rc = marey_cli_usage_error("deform", "%s: key '%s' has no value", flag, key);
        } else if (!strcmp(key, "envelope")) {
            rc = parse_anim(flag, key, v, 1.0f, time, &sp->envelope);
        } else if (frame && !strcmp(key, "axis")) {
            if (!parse_axis(v, &sp->d.axis))
                rc = marey_cli_usage_error("deform", "%s: key 'axis': '%s' is not x, y, z, -x, "
                                           "-y, -z or x,y,z", flag, v);
        } else if (frame && !strcmp(key, "ref")) {
            if (!parse_axis(v, &sp->d.ref))
                rc = marey_cli_usage_error("deform", "%s: key 'ref': '%s' is not x, y, z or x,y,z",
                                           flag, v);
        } else if (frame && !strcmp(key, "center")) {
            if (!parse_vec3(v, &sp->d.center))
                rc = marey_cli_usage_error("deform", "%s: key 'center': '%s' is not x,y,z", flag, v);
        } else if (region && !strcmp(key, "from")) {
            rc = parse_anim(flag, key, v, 1.0f, time, &sp->from);
        } else if (region && !strcmp(key, "to")) {
            rc = parse_anim(flag, key, v, 1.0f, time, &sp->to);
        } else if ((type == MAREY_DEFORMER_TWIST || type == MAREY_DEFORMER_VORTEX ||
                    type == MAREY_DEFORMER_BEND) && !strcmp(key, "angle")) {
            rc = parse_anim(flag, key, v, deg, time, &sp->amount);
            has_main = true;
        } else if (type == MAREY_DEFORMER_BEND && !strcmp(key, "curvature")) {
            if (strchr(v, ':'))
                rc = marey_cli_usage_error("deform", "%s: key 'curvature' cannot be animated "
                                           "(animate angle instead)", flag);
            else if (!parse_num(v, strlen(v), &sp->d.curvature))
                rc = marey_cli_usage_error("deform", "%s: key 'curvature': bad number '%s'", flag, v);
            has_main = true;
        } else if (type == MAREY_DEFORMER_VORTEX && !strcmp(key, "radius")) {
            if (strchr(v, ':'))
                rc = marey_cli_usage_error("deform", "%s: key 'radius' cannot be animated", flag);
            else if (!parse_num(v, strlen(v), &sp->d.radius))
                rc = marey_cli_usage_error("deform", "%s: key 'radius': bad number '%s'", flag, v);
        } else if (type == MAREY_DEFORMER_TAPER && !strcmp(key, "scale")) {
            rc = parse_anim(flag, key, v, 1.0f, time, &sp->amount);
            has_main = true;
        } else if (type == MAREY_DEFORMER_SQUASH && !strcmp(key, "s")) {
            rc = parse_anim(flag, key, v, 1.0f, time, &sp->amount);
            has_main = true;
        } else if (type == MAREY_DEFORMER_FFD && !strcmp(key, "file")) {
            free(sp->lattice_owned);
            sp->lattice_owned = strdup(v);
            if (!sp->lattice_owned) rc = marey_cli_usage_error("deform", "out of memory");
            sp->lattice_path = sp->lattice_owned;
        } else {
            static const char *known[] = {
                "axis, center, ref, angle, from, to, envelope",
                "axis, center, ref, angle, from, to, radius, envelope",
                "axis, center, ref, angle, curvature, from, to, envelope",
                "axis, center, ref, scale, from, to, envelope",
                "axis, center, ref, s, envelope",
                "file, envelope"};
            rc = marey_cli_usage_error("deform", "%s: unknown key '%s' (keys: %s)", flag, key,
                                       known[type]);
        }
    }
    if (!rc && !has_main) {
        static const char *main_key[] = {"angle", "angle", "angle or curvature", "scale", "s", ""};
        rc = marey_cli_usage_error("deform", "%s: needs %s=", flag, main_key[type]);
    }
    if (!rc && type == MAREY_DEFORMER_FFD && !sp->lattice_path)
        rc = marey_cli_usage_error("deform", "%s: needs file=LATTICE.json", flag);
done:
    free(copy);
    return rc;
}

/* The spec's deformer at the chosen time (z0/z1 still to be set). */
static marey_deformer spec_at_time(const deform_spec *sp)
{
    marey_deformer d = sp->d;
    if (sp->amount.given) d.amount = sp->amount.value;
    if (sp->envelope.given) d.envelope = sp->envelope.value;
    return d;
}

/* ---- applying ------------------------------------------------------------------------- */

typedef struct deform_run {
    deform_spec *specs;
    size_t count;
    float time;
    int threads;
    bool quiet;
    const char *in; /* the input, named in warnings */
} deform_run;

static float axis_dot(const marey_deformer *d, const float *p)
{
    marey_vec3 a = marey_vec3_normalize(d->axis);
    return (p[0] - d->center.x) * a.x + (p[1] - d->center.y) * a.y + (p[2] - d->center.z) * a.z;
}

/* The mesh's stack at the chosen time: regions default to the mesh's extent along each
 * deformer's axis. */
static marey_result mesh_stack(const deform_run *run, const marey_mesh *mesh, marey_deformer *out,
                               marey_error *err, size_t *bad)
{
    marey_deform_stack_entry *e = calloc(run->count ? run->count : 1, sizeof *e);
    if (!e) return MAREY_ERROR_OUT_OF_MEMORY;
    for (size_t k = 0; k < run->count; k++) {
        const deform_spec *sp = &run->specs[k];
        e[k].deformer = sp->d;
        if (sp->amount.given && !sp->amount.key_count) e[k].deformer.amount = sp->amount.value;
        if (sp->envelope.given && !sp->envelope.key_count)
            e[k].deformer.envelope = sp->envelope.value;
        e[k].amount = curve_of(&sp->amount);
        e[k].envelope = curve_of(&sp->envelope);
        e[k].z0 = curve_of(&sp->from);
        e[k].z1 = curve_of(&sp->to);
        marey_deformer_type t = sp->d.type;
        if (t == MAREY_DEFORMER_SQUASH || t == MAREY_DEFORMER_FFD) continue;
        float lo = INFINITY, hi = -INFINITY;
        for (uint32_t q = 0; q < mesh->primitive_count; q++) {
            const marey_primitive *p = &mesh->primitives[q];
            for (uint32_t v = 0; p->positions && v < p->vertex_count; v++) {
                float z = axis_dot(&sp->d, p->positions + 3 * (size_t)v);
                lo = z < lo ? z : lo;
                hi = z > hi ? z : hi;
            }
        }
        if (!(lo <= hi)) lo = 0, hi = 1;
        float z0 = sp->from.given ? sp->from.value : lo;
        float z1 = sp->to.given ? sp->to.value : hi;
        /* A mesh flat across the axis still needs z0 < z1. */
        if (!sp->to.given && !(z1 > z0)) z1 = z0 + 1.0f;
        if (!sp->from.given && !(z1 > z0)) z0 = z1 - 1.0f;
        e[k].deformer.z0 = z0;
        e[k].deformer.z1 = z1;
    }
    marey_result r = marey_deform_stack_eval(e, run->count, run->time, out, err);
    for (size_t k = 0; k < run->count && r == MAREY_OK; k++) {
        if ((r = marey_deformer_validate(&out[k], err)) != MAREY_OK) *bad = k;
    }
    free(e);
    return r;
}

static void warn(const deform_run *run, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static void warn(const deform_run *run, const char *fmt, ...)
{
    if (run->quiet) return;
    char buf[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    marey_cli_warn(false, run->in, "%s", buf);
}

static marey_result deform_primitive(const deform_run *run, const marey_deformer *stack,
                                     const char *mesh_name, uint32_t pi, marey_primitive *p,
                                     marey_error *err)
{
    size_t n = p->vertex_count;
    if (!n) return MAREY_OK;
    float *orig = malloc(n * 3 * sizeof *orig);
    float *orig_n = p->normals ? malloc(n * 3 * sizeof *orig_n) : NULL;
    if (!orig || (p->normals && !orig_n)) {
        free(orig);
        free(orig_n);
        return MAREY_ERROR_OUT_OF_MEMORY;
    }
    memcpy(orig, p->positions, n * 3 * sizeof *orig);
    if (orig_n) memcpy(orig_n, p->normals, n * 3 * sizeof *orig_n);
    marey_deform_vertices v;
    memset(&v, 0, sizeof v);
    v.count = n;
    v.positions_in = orig;
    v.positions_out = p->positions;
    v.normals_in = orig_n;
    v.normals_out = p->normals;
    marey_result r = marey_deform_apply_threaded(stack, run->count, &v, run->threads, err);
    /* Tangents: t' = J t with J the chain of the stack's Jacobians at the original point
     * (tangents are carried like edges; normals use the cofactor, inside the library). */
    for (size_t i = 0; r == MAREY_OK && p->tangents && i < n; i++) {
        marey_vec3 q = marey_vec3_make(orig[3 * i], orig[3 * i + 1], orig[3 * i + 2]);
        float *t = p->tangents + 4 * i;
        marey_vec3 tv = marey_vec3_make(t[0], t[1], t[2]);
        for (size_t k = 0; k < run->count; k++) {
            marey_mat3 J;
            q = marey_deformer_eval(&stack[k], q, &J);
            tv = marey_mat3_mul_vec3(J, tv);
        }
        float len = marey_vec3_length(tv);
        if (len > 0 && isfinite(len)) t[0] = tv.x / len, t[1] = tv.y / len, t[2] = tv.z / len;
    }
    /* Morph targets hold deltas from the base: deform the target shape itself and store
     * its difference from the deformed base, so that a full weight gives the deformed
     * target exactly (intermediate weights blend linearly, as before). */
    bool tangent_deltas = false;
    for (uint32_t ti = 0; r == MAREY_OK && ti < p->target_count; ti++) {
        marey_morph_target *mt = &p->targets[ti];
        tangent_deltas |= mt->tangents != NULL;
        if (!mt->positions && !mt->normals) continue;
        float *tp = malloc(n * 3 * sizeof *tp);
        float *tn = orig_n ? malloc(n * 3 * sizeof *tn) : NULL;
        if (!tp || (orig_n && !tn)) {
            free(tp);
            free(tn);
            r = MAREY_ERROR_OUT_OF_MEMORY;
            break;
        }
        for (size_t i = 0; i < 3 * n; i++) {
            tp[i] = orig[i] + (mt->positions ? mt->positions[i] : 0.0f);
            if (tn) tn[i] = orig_n[i] + (mt->normals ? mt->normals[i] : 0.0f);
        }
        marey_deform_vertices tv;
        memset(&tv, 0, sizeof tv);
        tv.count = n;
        tv.positions_in = tp;
        tv.positions_out = tp;
        tv.normals_in = tn;
        tv.normals_out = tn;
        r = marey_deform_apply_threaded(stack, run->count, &tv, run->threads, err);
        for (size_t i = 0; r == MAREY_OK && i < 3 * n; i++) {
            if (mt->positions) mt->positions[i] = tp[i] - p->positions[i];
            if (mt->normals && tn) mt->normals[i] = tn[i] - p->normals[i];
        }
        free(tp);
        free(tn);
    }
    if (tangent_deltas)
        warn(run, "mesh '%s' primitive %u: morph target tangent deltas are kept undeformed",
             mesh_name, pi);
    /* Folds: a warning, the output is still written. */
    if (r == MAREY_OK && p->mode == MAREY_PRIMITIVE_TRIANGLES) {
        size_t tris = (p->indices ? p->index_count : p->vertex_count) / 3;
        uint32_t *seq = NULL;
        const uint32_t *idx = p->indices;
        if (!idx && tris) {
            seq = malloc(tris * 3 * sizeof *seq);
            if (!seq) r = MAREY_ERROR_OUT_OF_MEMORY;
            for (size_t i = 0; seq && i < tris * 3; i++) seq[i] = (uint32_t)i;
            idx = seq;
        }
        marey_fold_report rep;
        memset(&rep, 0, sizeof rep);
        if (r == MAREY_OK && tris)
            r = marey_deform_check_folds_stack(stack, run->count, orig, 0, p->positions, 0, n, idx,
                                               tris, &rep, err);
        if (r == MAREY_OK && rep.folded)
            warn(run, "mesh '%s' primitive %u: %zu of %zu triangles fold over (the surface "
                 "turns inside out or passes through itself there)",
                 mesh_name, pi, rep.folded, rep.triangles);
        free(seq);
    }
    free(orig);
    free(orig_n);
    return r;
}

/* The deformer options, gathered in the order given; parsed once --time is known. */
typedef struct deform_args {
    int count;
    const char *flags[256];
    const char *values[256];
} deform_args;

static int on_deformer(void *user, const char *option, const char *value)
{
    deform_args *d = user;
    if (d->count == 256) return marey_cli_usage_error("deform", "more than 256 deformers");
    d->flags[d->count] = option;
    d->values[d->count] = value;
    d->count++;
    return 0;
}

int marey_cli_deform(int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    deform_run run;
    memset(&run, 0, sizeof run);
    long ncpu = sysconf(_SC_NPROCESSORS_ONLN);
    run.threads = ncpu < 1 ? 1 : ncpu > 8 ? 8 : (int)ncpu;
    static const struct {
        const char *flag;
        marey_deformer_type type;
        const char *value_name;
    } kinds[] = {{"--twist", MAREY_DEFORMER_TWIST, "axis=z,angle=A[,from=Z0,to=Z1]"},
                 {"--vortex", MAREY_DEFORMER_VORTEX, "axis=z,angle=A[,from=Z0,to=Z1,radius=R]"},
                 {"--bend", MAREY_DEFORMER_BEND, "axis=z,angle=A|curvature=K[,from=Z0,to=Z1,ref=x]"},
                 {"--taper", MAREY_DEFORMER_TAPER, "axis=z,scale=S[,from=Z0,to=Z1]"},
                 {"--squash", MAREY_DEFORMER_SQUASH, "axis=z,s=S"},
                 {"--ffd", MAREY_DEFORMER_FFD, "LATTICE.json | file=LATTICE.json,envelope=W"}};
    static const char *const kind_help[] = {
        "twist about the axis, angle A degrees over [from, to]",
        "twist fading with the distance from the axis (radius R)",
        "bend about the ref axis (angle over the region, or curvature K)",
        "scale across the axis from 1 to S over the region",
        "s along the axis, 1/sqrt(s) across it (volume kept)",
        "free-form deformation by a lattice (marey ffd init)"};
    deform_args dargs;
    dargs.count = 0;
    marey_cli_option options[] = {
        {kinds[0].flag, 0, MAREY_CLI_CALL, NULL, 0, 0, kind_help[0], kinds[0].value_name, NULL, 0, on_deformer, &dargs, 0},
        {kinds[1].flag, 0, MAREY_CLI_CALL, NULL, 0, 0, kind_help[1], kinds[1].value_name, NULL, 0, on_deformer, &dargs, 0},
        {kinds[2].flag, 0, MAREY_CLI_CALL, NULL, 0, 0, kind_help[2], kinds[2].value_name, NULL, 0, on_deformer, &dargs, 0},
        {kinds[3].flag, 0, MAREY_CLI_CALL, NULL, 0, 0, kind_help[3], kinds[3].value_name, NULL, 0, on_deformer, &dargs, 0},
        {kinds[4].flag, 0, MAREY_CLI_CALL, NULL, 0, 0, kind_help[4], kinds[4].value_name, NULL, 0, on_deformer, &dargs, 0},
        {kinds[5].flag, 0, MAREY_CLI_CALL, NULL, 0, 0, kind_help[5], kinds[5].value_name, NULL, 0, on_deformer, &dargs, 0},
        MAREY_CLI_OPT_OUTPUT(&out, "OUT", "the output (.obj, .glb or .gltf)"),
        {"--time", 0, MAREY_CLI_FLOAT, &run.time, 0, 0, "seconds: the time animated values are taken at (default 0)",
         "T", NULL, MAREY_CLI_NO_RANGE, NULL, NULL, 0},
        {"--threads", 0, MAREY_CLI_INT, &run.threads, 1, 64,
         "threads for large meshes (default: the processors, at most 8)", "N", NULL, 0, NULL, NULL, 0},
        MAREY_CLI_OPT_QUIET(&run.quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "deform", "IN.(obj|gltf|glb) [DEFORMER ...] [--time T] -o OUT.(obj|gltf|glb)",
        "Applies the deformers in the order given to the positions and normals of every\n"
        "mesh (tangents and morph targets follow), in each mesh's own object space, as\n"
        "Blender's modifiers do. Vertex count and order are kept. The output is written\n"
        "atomically: on any error OUT is left as it was.\n\n"
        "Deformers take comma-separated key=value pairs; angles in degrees. Every deformer\n"
        "but --ffd also takes center=x,y,z (default 0,0,0), ref=x|y|z or x,y,z (the local x\n"
        "axis), and all take envelope=W (0..1, default 1). axis is x, y, z, -x, -y, -z or\n"
        "x,y,z. from and to are distances along the axis from the center; by default the\n"
        "mesh's extent along the axis.\n\n"
        "Animation: angle, scale, s, from, to and envelope take keys V0:V1:... at times\n"
        "0, 1, 2 ... seconds, or V@T:V@T:... at the times given, interpolated linearly\n"
        "and held outside the keys: angle=0:90 turns from 0 at t = 0 to 90 degrees at\n"
        "t = 1. --time T picks the time (default 0). axis, center, ref, radius and\n"
        "curvature cannot be animated.\n",
        "Exit status: 0 ok, 1 IN or a lattice could not be loaded or OUT written, 2 bad usage.\n",
        options, &in, 1, 0};
    int rc = marey_cli_parse(&spec, argc, argv);
    if (rc != MAREY_CLI_CONTINUE) return rc;
    rc = 0;
    bool time_given = marey_cli_given(&spec, "--time");
    run.specs = calloc((size_t)dargs.count + 1, sizeof *run.specs);
    if (!run.specs) return marey_cli_usage_error("deform", "out of memory");
    for (int i = 0; i < dargs.count && !rc; i++) {
        int kind = 0;
        for (int k = 0; k < 6; k++)
            if (!strcmp(dargs.flags[i], kinds[k].flag)) kind = k;
        rc = parse_spec(&run.specs[run.count], kinds[kind].type, kinds[kind].flag, dargs.values[i],
                        run.time);
        if (!rc) run.count++;
    }
    marey_asset *asset = NULL;
    marey_arena lattices;
    marey_arena_init(&lattices, NULL, 0);
    marey_lattice *lat = NULL;
    marey_deformer *stack = NULL;
    marey_error err;
    memset(&err, 0, sizeof err);
    if (rc) goto done;
    if (!in || !out) {
        rc = marey_cli_usage_error("deform", "needs IN and -o OUT");
        goto done;
    }
    bool in_obj = marey_cli_has_ext(in, ".obj");
    if (!in_obj && !marey_cli_has_ext(in, ".gltf") && !marey_cli_has_ext(in, ".glb")) {
        rc = marey_cli_usage_error("deform", "'%s': unknown input format (.obj, .gltf, .glb)", in);
        goto done;
    }
    bool out_obj = marey_cli_has_ext(out, ".obj");
    if (!out_obj && !marey_cli_has_ext(out, ".gltf") && !marey_cli_has_ext(out, ".glb")) {
        rc = marey_cli_usage_error("deform", "'%s': unknown output format (.obj, .gltf, .glb)", out);
        goto done;
    }
    bool animated = false;
    for (size_t k = 0; k < run.count; k++) {
        deform_spec *sp = &run.specs[k];
        animated |= sp->amount.key_count || sp->envelope.key_count || sp->from.key_count ||
                    sp->to.key_count;
        /* Check the parameters now (with a stand-in region where the mesh gives it), so
         * that a bad flag fails before any file is read. */
        marey_deformer d = spec_at_time(sp);
        if (sp->from.given) d.z0 = sp->from.value;
        if (sp->to.given) d.z1 = sp->to.value;
        if (sp->from.given && !sp->to.given) d.z1 = d.z0 + 1;
        if (sp->to.given && !sp->from.given) d.z0 = d.z1 - 1;
        if (d.type == MAREY_DEFORMER_FFD) {
            /* The lattice itself is checked when it is loaded. */
            if (!(d.envelope >= 0.0f && d.envelope <= 1.0f)) {
                rc = marey_cli_usage_error("deform", "%s: key 'envelope': %g is not in [0, 1]",
                                           sp->flag, d.envelope);
                goto done;
            }
            continue;
        }
        if (marey_deformer_validate(&d, &err) != MAREY_OK) {
            rc = marey_cli_usage_error("deform", "%s: %s", sp->flag, err.message);
            goto done;
        }
    }
    if (animated && !time_given && !run.quiet)
        fprintf(stderr, "marey deform: note: animated values evaluated at --time 0\n");
    run.in = in;
    /* Lattices. */
    lat = calloc(run.count ? run.count : 1, sizeof *lat);
    stack = calloc(run.count ? run.count : 1, sizeof *stack);
    if (!lat || !stack) {
        rc = marey_cli_report("deform", MAREY_ERROR_OUT_OF_MEMORY, NULL);
        goto done;
    }
    for (size_t k = 0; k < run.count; k++) {
        deform_spec *sp = &run.specs[k];
        if (sp->d.type != MAREY_DEFORMER_FFD) continue;
        memset(&err, 0, sizeof err);
        marey_result r = marey_lattice_load_file(sp->lattice_path, &lattices, &lat[k], &err);
        if (r != MAREY_OK) {
            if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", sp->lattice_path);
            char buf[1024];
            marey_error_format(&err, buf, sizeof buf);
            fprintf(stderr, "marey deform: %s: %s\n", sp->flag, buf);
            rc = 1;
            goto done;
        }
        sp->d.lattice = &lat[k];
    }
    /* The input. */
    marey_load_options lo = marey_cli_load_options(in, run.quiet);
    marey_obj_info info;
    memset(&info, 0, sizeof info);
    memset(&err, 0, sizeof err);
    marey_result r = in_obj ? marey_obj_load_file(in, &lo, &asset, &info, &err)
                            : marey_gltf_load_file(in, &lo, &asset, &err);
    if (r != MAREY_OK) {
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", in);
        rc = marey_cli_report("deform", r, &err);
        goto done;
    }
    for (uint32_t m = 0; m < asset->mesh_count; m++) {
        marey_mesh *mesh = &asset->meshes[m];
        char name[64];
        snprintf(name, sizeof name, "%s", mesh->name ? mesh->name : "");
        if (!mesh->name) snprintf(name, sizeof name, "meshes[%u]", m);
        size_t bad = 0;
        memset(&err, 0, sizeof err);
        r = mesh_stack(&run, mesh, stack, &err, &bad);
        if (r != MAREY_OK) {
            rc = marey_cli_usage_error("deform", "%s on mesh '%s': %s", run.specs[bad].flag, name,
                                       err.message);
            goto done;
        }
        for (uint32_t q = 0; q < mesh->primitive_count; q++) {
            marey_primitive *p = &mesh->primitives[q];
            if (!p->positions) continue;
            memset(&err, 0, sizeof err);
            r = deform_primitive(&run, stack, name, q, p, &err);
            if (r != MAREY_OK) {
                rc = marey_cli_report("deform", r, &err);
                goto done;
            }
        }
    }
    memset(&err, 0, sizeof err);
    if (out_obj) {
        marey_obj_write_options wo;
        memset(&wo, 0, sizeof wo);
        /* Write the v lines back as they were read (split-case files). */
        if (in_obj && info.position_index && asset->mesh_count == 1) {
            wo.position_index = info.position_index;
            wo.position_count = info.position_count;
        }
        r = marey_obj_write_file(asset, out, &wo, &err);
    } else {
        marey_gltf_write_options go;
        memset(&go, 0, sizeof go);
        go.warning = run.quiet ? NULL : marey_cli_warning;
        go.warning_user = (void *)out;
        r = marey_gltf_write_file(asset, out, &go, &err);
    }
    if (r != MAREY_OK) {
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", out);
        rc = marey_cli_report("deform", r, &err);
    }
done:
    /* run.count counts the parsed specs; a spec that failed may own a copy too. */
    for (int k = 0; run.specs && k <= dargs.count; k++) free(run.specs[k].lattice_owned);
    free(run.specs);
    free(lat);
    free(stack);
    marey_arena_reset(&lattices);
    marey_asset_free(asset);
    return rc;
}
