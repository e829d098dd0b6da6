/* glTF writer: clips to animations.
 *
 * glTF samplers know STEP, LINEAR (slerp for rotations) and CUBICSPLINE (the Hermite form
 * with per-second tangents scaled by the key interval, glTF 2.0 Appendix C). marey's STEP,
 * LINEAR and HERMITE map onto them one to one. Anything else (BEZIER, SQUAD, a curve
 * whose segments mix interpolations) is rebuilt as CUBICSPLINE: a cubic Hermite segment
 * is fixed by its end values and end derivatives, so
 *   - HERMITE segments and scalar LINEAR segments (tangent = secant) are exact,
 *   - STEP segments become a hold key one float ulp before the next key,
 *   - BEZIER, SQUAD and slerp segments are split into pieces whose keys carry the curve's
 *     exact value and derivative; piecewise cubic Hermite interpolation of a smooth f
 *     with exact derivatives errs by at most h⁴/384 · max|f⁗| on pieces of length h
 *     (de Boor, A Practical Guide to Splines, ch. IV).
 * With options.normalized_rotations, a LINEAR or STEP rotation track whose every key
 * component is exactly c / 127 (c / 32767) as a reader decodes it is written as a
 * normalised BYTE (SHORT) output, which core glTF 2.0 allows for rotations: lossless by
 * construction (marey_mcl_quantize_rotations leaves keys so).
 */
#include "gltf_write_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const char *path_names[MAREY_TRACK_PATH_COUNT] = {"translation", "rotation", "scale",
                                                          "weights"};

bool mareyi_gw_mark_animated(mareyi_gw *w)
{
    const marey_asset *a = w->asset;
    for (uint32_t c = 0; c < a->clip_count; c++) {
        const marey_clip *clip = &a->clips[c];
        if (clip->track_count && !clip->tracks)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, NULL, "clip %u: tracks is NULL", c);
        for (uint32_t t = 0; t < clip->track_count; t++) {
            const marey_track *tr = &clip->tracks[t];
            char path[64];
            snprintf(path, sizeof path, "clips[%u].tracks[%u]", c, t);
            if (tr->joint >= a->skeleton.joint_count)
                return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                      "joint %u out of range (%u joints)", tr->joint,
                                      a->skeleton.joint_count);
            if ((unsigned)tr->path >= MAREY_TRACK_PATH_COUNT)
                return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path, "unknown path %d",
                                      (int)tr->path);
            w->animated[a->joint_nodes[tr->joint]] |= (uint8_t)(1u << tr->path);
        }
    }
    return true;
}

/* Keys being built: time, then dim floats each of in-tangent, value, out-tangent, all in
 * one block of cap * (1 + 3 dim) floats from the writer's allocator. */
typedef struct keys {
    uint32_t dim, n, cap;
    bool quat;
    float *block;
    float *t, *in, *v, *out;
} keys;

static size_t keys_floats(const keys *k, uint32_t cap)
{
    return (size_t)cap * (1 + 3 * (size_t)k->dim);
}

static bool keys_push(mareyi_gw *w, keys *k, float t, const float *v, const float *in)
{
    if (k->n == k->cap) {
        uint32_t cap = k->cap ? 2 * k->cap : 16;
        if (cap > (1u << 26)) return mareyi_gw_fail(w, MAREY_ERROR_LIMIT, NULL, "too many keys");
        size_t d = k->dim, old = (size_t)k->cap * d, now = (size_t)cap * d;
        float *b = (float *)mareyi_gw_alloc(w, keys_floats(k, cap), sizeof *b);
        if (!b) return false;
        float *nt = b, *ni = nt + cap, *nv = ni + now, *no = nv + now;
        if (k->block) {
            memcpy(nt, k->t, k->cap * sizeof *nt);
            memcpy(ni, k->in, old * sizeof *ni);
            memcpy(nv, k->v, old * sizeof *nv);
            memcpy(no, k->out, old * sizeof *no);
            mareyi_gw_free(w, k->block, keys_floats(k, k->cap), sizeof *b);
        }
        k->block = b;
        k->t = nt;
        k->in = ni;
        k->v = nv;
        k->out = no;
        k->cap = cap;
    }
    size_t d = k->dim, o = (size_t)k->n * d;
    k->t[k->n] = t;
    memcpy(k->v + o, v, d * sizeof(float));
    if (in)
        memcpy(k->in + o, in, d * sizeof(float));
    else
        memset(k->in + o, 0, d * sizeof(float));
    memcpy(k->out + o, k->in + o, d * sizeof(float));
    k->n++;
    return true;
}

static void keys_free(mareyi_gw *w, keys *k)
{
    if (k->block) mareyi_gw_free(w, k->block, keys_floats(k, k->cap), sizeof(float));
    k->block = NULL;
}

static float *last_v(keys *k) { return k->v + (size_t)(k->n - 1) * k->dim; }
static float *last_out(keys *k) { return k->out + (size_t)(k->n - 1) * k->dim; }

/* Quaternion curves: q and −q are one rotation, but a component-wise cubic between them
 * passes through 0. A sample (value v and derivative d) is flipped into the hemisphere of
 * `ref` so the written keys are sign-continuous. */
static void align(const keys *k, float *v, float *d, const float *ref)
{
    if (!k->quat || !ref) return;
    float dot = v[0] * ref[0] + v[1] * ref[1] + v[2] * ref[2] + v[3] * ref[3];
    if (dot >= 0) return;
    for (int i = 0; i < 4; i++) {
        v[i] = -v[i];
        if (d) d[i] = -d[i];
    }
}

static marey_interp seg_interp(const marey_curve *c, uint32_t k)
{
    return c->key_interp ? (marey_interp)c->key_interp[k] : c->interp;
}

/* Builds keys for curves written as they are (one interpolation, STEP/LINEAR/HERMITE),
 * dropping keys before t = 0 in favour of one key at 0. */
static bool direct_keys(mareyi_gw *w, const marey_curve *c, marey_interp interp, keys *k,
                        bool *cut)
{
    uint32_t n = c->key_count, dim = c->dim;
    uint32_t f = 0;
    while (f < n && c->times[f] < 0) f++;
    float v[64], d[64];
    if (f > 0 && (f == n || c->times[f] > 0)) {
        marey_curve_eval(c, 0.0f, NULL, v, d);
        if (interp != MAREY_INTERP_HERMITE) memset(d, 0, dim * sizeof *d);
        if (!keys_push(w, k, 0.0f, v, d)) return false;
        *cut = true;
    } else if (f > 0) {
        *cut = true;
    }
    for (uint32_t i = f; i < n; i++) {
        const float *in = interp == MAREY_INTERP_HERMITE ? c->in_tangents + (size_t)i * dim : NULL;
        if (!keys_push(w, k, c->times[i], c->values + (size_t)i * dim, in)) return false;
        if (interp == MAREY_INTERP_HERMITE)
            memcpy(last_out(k), c->out_tangents + (size_t)i * dim, dim * sizeof(float));
    }
    return true;
}

/* The general case: every segment rebuilt as cubic Hermite pieces (see the top). */
static bool hermite_keys(mareyi_gw *w, const marey_curve *c, keys *k, uint32_t *resampled,
                         bool *cut)
{
    uint32_t n = c->key_count, dim = c->dim;
    float v[64], d[64];
    for (uint32_t s = 0; s + 1 < n; s++) {
        float a = c->times[s], b = c->times[s + 1];
        if (b <= 0) {
            *cut = true;
            continue;
        }
        float a0 = a < 0 ? 0.0f : a;
        if (a < 0) *cut = true;
        marey_interp in = seg_interp(c, s);
        bool resample = in == MAREY_INTERP_BEZIER || in == MAREY_INTERP_SQUAD ||
                        (in == MAREY_INTERP_LINEAR && c->type == MAREY_CURVE_QUAT);
        const float *pk = c->values + (size_t)s * dim, *qk = c->values + (size_t)(s + 1) * dim;
        if (k->n == 0) {
            if (a0 == a)
                memcpy(v, pk, dim * sizeof *v);
            else
                marey_curve_eval(c, a0, NULL, v, NULL);
            if (!keys_push(w, k, a0, v, NULL)) return false;
        }
        /* The out tangent of the key that starts this piece. */
        float *out = last_out(k);
        if (in == MAREY_INTERP_STEP) {
            memset(out, 0, dim * sizeof *out);
        } else if (in == MAREY_INTERP_LINEAR && !resample) {
            for (uint32_t i = 0; i < dim; i++)
                out[i] = (float)(((double)qk[i] - (double)pk[i]) / ((double)b - (double)a));
        } else if (in == MAREY_INTERP_HERMITE && a0 == a) {
            memcpy(v, pk, dim * sizeof *v);
            memcpy(d, c->out_tangents + (size_t)s * dim, dim * sizeof *d);
            align(k, v, d, last_v(k));
            memcpy(out, d, dim * sizeof *d);
        } else {
            marey_curve_eval(c, a0, NULL, v, d);
            align(k, v, d, last_v(k));
            memcpy(out, d, dim * sizeof *d);
        }
        if (in == MAREY_INTERP_STEP) {
            float h = nextafterf(b, -INFINITY);
            if (h > k->t[k->n - 1]) {
                memcpy(v, last_v(k), dim * sizeof *v);
                if (!keys_push(w, k, h, v, NULL)) return false;
            }
            memcpy(v, qk, dim * sizeof *v);
            align(k, v, NULL, last_v(k));
            if (!keys_push(w, k, b, v, NULL)) return false;
        } else if (!resample) {
            memcpy(v, qk, dim * sizeof *v);
            if (in == MAREY_INTERP_HERMITE)
                memcpy(d, c->in_tangents + (size_t)(s + 1) * dim, dim * sizeof *d);
            else
                memcpy(d, out, dim * sizeof *d); /* the secant */
            align(k, v, d, last_v(k));
            if (!keys_push(w, k, b, v, d)) return false;
        } else {
            double pieces = ceil(((double)b - (double)a0) * (double)w->resample_rate);
            if (pieces < 1) pieces = 1;
            if (pieces > 1e6)
                return mareyi_gw_fail(w, MAREY_ERROR_LIMIT, NULL,
                                      "segment %u would need %.0f keys", s, pieces);
            uint32_t m = (uint32_t)pieces;
            for (uint32_t j = 1; j < m; j++) {
                float t = (float)((double)a0 + ((double)b - (double)a0) * j / m);
                if (!(t > k->t[k->n - 1]) || !(t < b)) continue;
                marey_curve_eval(c, t, NULL, v, d);
                align(k, v, d, last_v(k));
                if (!keys_push(w, k, t, v, d)) return false;
            }
            /* The segment's derivative at its end, from just inside it: eval at b itself
             * belongs to the next segment. 2⁻¹⁰ of a piece away, the error of the
             * derivative is that fraction of the piece times |f''|. */
            float te = (float)((double)b - ((double)b - (double)a0) / m / 1024.0);
            if (!(te > k->t[k->n - 1])) te = k->t[k->n - 1];
            float vv[64];
            marey_curve_eval(c, te, NULL, vv, d);
            align(k, vv, d, last_v(k));
            memcpy(v, qk, dim * sizeof *v);
            float dot = 0;
            for (uint32_t i = 0; k->quat && i < 4; i++) dot += v[i] * vv[i];
            if (dot < 0)
                for (uint32_t i = 0; i < 4; i++) v[i] = -v[i];
            if (!keys_push(w, k, b, v, d)) return false;
            (*resampled)++;
        }
    }
    if (k->n == 0) {
        /* Every key lies at or before 0: the curve's value at 0 holds for all time. */
        marey_curve_eval(c, 0.0f, NULL, v, NULL);
        if (c->times[n - 1] == 0) memcpy(v, c->values + (size_t)(n - 1) * dim, dim * sizeof *v);
        if (!keys_push(w, k, n == 1 && c->times[0] > 0 ? c->times[0] : 0.0f, v, NULL))
            return false;
    }
    return true;
}

/* Normalised-integer rotation outputs (options.normalized_rotations): 127 when every
 * component is exactly the float a reader decodes from a normalised BYTE (glTF 2.0 3.11:
 * max(c / 127, -1), computed in double as marey's loader does), 32767 for SHORT, else 0. */
static int integer_scale(const float *v, size_t n)
{
    static const int scales[2] = {127, 32767};
    for (int s = 0; s < 2; s++) {
        size_t i = 0;
        for (; i < n; i++) {
            double c = nearbyint((double)v[i] * scales[s]);
            if (fabs(c) > scales[s] || (float)(c / scales[s]) != v[i]) break;
        }
        if (i == n) return scales[s];
    }
    return 0;
}

/* The keys as a normalised BYTE or SHORT VEC4 accessor. */
static int integer_accessor(mareyi_gw *w, const float *v, uint32_t count, int scale)
{
    size_t n = (size_t)count * 4, size = scale == 127 ? 1 : 2;
    uint8_t *d = (uint8_t *)mareyi_gw_alloc(w, n, size);
    if (!d) return -1;
    for (size_t i = 0; i < n; i++) {
        int c = (int)nearbyint((double)v[i] * scale);
        if (size == 1) {
            d[i] = (uint8_t)(int8_t)c;
        } else {
            int16_t c16 = (int16_t)c;
            memcpy(d + 2 * i, &c16, 2); /* glTF is little-endian, as the writer's hosts */
        }
    }
    int acc = mareyi_gw_accessor(w, d, n * size, 0, scale == 127 ? MAREYI_GL_BYTE : MAREYI_GL_SHORT, count, "VEC4",
                                 NULL, NULL, 4);
    mareyi_gw_free(w, d, n, size);
    if (acc < 0) return -1;
    mareyi_json *a = mareyi_json_at(w->accessors, (size_t)acc);
    mareyi_json *t = mareyi_json_new_bool(&w->allocator, true);
    if (!t || !mareyi_json_put(a, "normalized", t)) {
        mareyi_json_free(t);
        mareyi_gw_oom(w);
        return -1;
    }
    return acc;
}

/* One input accessor per distinct list of times (BVH clips share one for every track). */
static int input_accessor(mareyi_gw *w, const float *t, uint32_t n)
{
    for (uint32_t i = 0; i < w->input_count; i++)
        if (w->inputs[i].count == n && !memcmp(w->inputs[i].times, t, n * sizeof *t))
            return w->inputs[i].accessor;
    if (w->input_count == w->input_cap) {
        uint32_t cap = w->input_cap ? 2 * w->input_cap : 16;
        mareyi_gw_input *p =
            (mareyi_gw_input *)mareyi_gw_grow(w, w->inputs, w->input_cap, cap, sizeof *p);
        if (!p) return -1;
        w->inputs = p;
        w->input_cap = cap;
    }
    float *copy = (float *)mareyi_gw_alloc(w, n, sizeof *copy);
    if (!copy) return -1;
    memcpy(copy, t, n * sizeof *copy);
    /* Animation inputs need min and max (glTF 2.0 §5.3.4). */
    int acc = mareyi_gw_float_accessor(w, t, n, 1, 0, true);
    if (acc < 0) {
        mareyi_gw_free(w, copy, n, sizeof *copy);
        return -1;
    }
    w->inputs[w->input_count].times = copy;
    w->inputs[w->input_count].count = n;
    w->inputs[w->input_count].accessor = acc;
    w->input_count++;
    return acc;
}

/* Track ti of clip ci becomes sampler (and channel) `sampler_index` of output animation
 * `anim_index`: errors name the track, warnings the sampler written. */
static bool write_track(mareyi_gw *w, uint32_t ci, uint32_t ti, int anim_index, mareyi_json *channels,
                        mareyi_json *samplers, int sampler_index)
{
    const marey_asset *a = w->asset;
    const marey_track *tr = &a->clips[ci].tracks[ti];
    const marey_curve *c = &tr->curve;
    uint32_t node = a->joint_nodes[tr->joint];
    char path[80], opath[80], what[64];
    snprintf(path, sizeof path, "clips[%u].tracks[%u]", ci, ti);
    snprintf(opath, sizeof opath, "animations[%d].samplers[%d]", anim_index, sampler_index);
    snprintf(what, sizeof what, "track %u of clip %u", ti, ci);
    uint32_t want = 3;
    if (tr->path == MAREY_TRACK_ROTATION) {
        want = 4;
        if (c->type != MAREY_CURVE_QUAT)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                  "a rotation track needs a quaternion curve");
    } else if (tr->path == MAREY_TRACK_WEIGHTS) {
        int32_t mesh = a->nodes[node].mesh;
        want = mesh >= 0 && a->meshes[mesh].primitive_count
                   ? a->meshes[mesh].primitives[0].target_count
                   : 0;
        if (!want)
            return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                                  "a weights track on node %u, which has no morph targets", node);
    }
    if (c->dim != want)
        return mareyi_gw_fail(w, MAREY_ERROR_INVALID_DATA, path,
                              "a %s track needs %u components, the curve has %u",
                              path_names[tr->path], want, c->dim);
    if (want > 64)
        return mareyi_gw_fail(w, MAREY_ERROR_UNSUPPORTED, path,
                              "more than 64 morph targets are not written");
    marey_error cerr;
    memset(&cerr, 0, sizeof cerr);
    if (marey_curve_validate(c, &cerr) != MAREY_OK)
        return mareyi_gw_fail(w, cerr.result ? cerr.result : MAREY_ERROR_INVALID_DATA, path,
                              "%s", cerr.message);
    if (!mareyi_gw_check_finite(w, c->values, (size_t)c->key_count * c->dim, path)) return false;

    /* Which way to write it. */
    uint32_t n = c->key_count;
    bool uniform = true;
    marey_interp interp = c->key_interp && n > 1 ? (marey_interp)c->key_interp[0] : c->interp;
    for (uint32_t s = 1; c->key_interp && s + 1 < n; s++) uniform &= c->key_interp[s] == interp;
    bool direct = uniform && (interp == MAREY_INTERP_STEP || interp == MAREY_INTERP_LINEAR ||
                              interp == MAREY_INTERP_HERMITE);
    keys k;
    memset(&k, 0, sizeof k);
    k.dim = c->dim;
    k.quat = c->type == MAREY_CURVE_QUAT;
    bool cut = false, ok;
    uint32_t resampled = 0;
    if (n == 1 || direct)
        ok = direct_keys(w, c, n == 1 ? MAREY_INTERP_LINEAR : interp, &k, &cut);
    else
        ok = hermite_keys(w, c, &k, &resampled, &cut);
    const char *gl_interp = "LINEAR";
    bool cubic = false;
    if (ok) {
        if (k.n == 1)
            gl_interp = "LINEAR";
        else if (direct && interp == MAREY_INTERP_STEP)
            gl_interp = "STEP";
        else if (direct && interp == MAREY_INTERP_LINEAR)
            gl_interp = "LINEAR";
        else
            gl_interp = "CUBICSPLINE", cubic = true;
    }
    /* The messages name the source track; the path is the sampler that holds it. */
    if (ok && !direct && n > 1)
        mareyi_gw_warn(w, MAREY_WARNING_APPROXIMATED, opath,
                       "%s: %s curve rebuilt as CUBICSPLINE (%u segments resampled at %g keys/s, "
                       "%u keys)",
                       what, uniform ? marey_interp_name(interp) : "mixed-interpolation",
                       resampled, (double)w->resample_rate, k.n);
    if (ok && cut)
        mareyi_gw_warn(w, MAREY_WARNING_APPROXIMATED, opath,
                       "%s: keys before t = 0 replaced by a key at 0 (glTF times are >= 0)", what);
    if (ok && n > 1 && (c->pre != MAREY_EXTRAP_CONSTANT || c->post != MAREY_EXTRAP_CONSTANT))
        mareyi_gw_warn(w, MAREY_WARNING_UNSUPPORTED, opath,
                       "%s: %s/%s extrapolation is not kept (glTF holds the end keys)", what,
                       marey_extrap_name(c->pre), marey_extrap_name(c->post));
    /* Keys on a normalised-integer grid are kept as they are: their length is within
     * the quantisation's step of 1 (what the validator allows), and normalising would
     * take them off the grid. */
    int scale = ok && w->normalized_rotations && tr->path == MAREY_TRACK_ROTATION && !cubic
                    ? integer_scale(k.v, (size_t)k.n * 4)
                    : 0;
    uint32_t fixed = 0;
    for (uint32_t i = 0; ok && k.quat && !scale && i < k.n; i++) fixed += mareyi_gw_unit_quat(k.v + 4 * i);
    if (fixed)
        mareyi_gw_warn(w, MAREY_WARNING_REPAIRED, opath,
                       "%s: %u key rotations normalised to unit length", what, fixed);
    int in_acc = ok ? input_accessor(w, k.t, k.n) : -1;
    int out_acc = -1;
    if (in_acc >= 0 && scale) {
        out_acc = integer_accessor(w, k.v, k.n, scale);
    } else if (in_acc >= 0) {
        size_t d = k.dim, per = cubic ? 3 * d : d;
        size_t total = (size_t)k.n * per;
        float *o = (float *)mareyi_gw_alloc(w, total, sizeof *o);
        if (o) {
            for (uint32_t i = 0; i < k.n; i++) {
                float *dst = o + (size_t)i * per;
                if (cubic) {
                    memcpy(dst, k.in + i * d, d * sizeof *dst);
                    memcpy(dst + d, k.v + i * d, d * sizeof *dst);
                    memcpy(dst + 2 * d, k.out + i * d, d * sizeof *dst);
                } else {
                    memcpy(dst, k.v + i * d, d * sizeof *dst);
                }
            }
            bool finite = mareyi_gw_check_finite(w, o, (size_t)k.n * per, path);
            /* Weights are SCALAR elements, target count of them per key. */
            int ncomp = tr->path == MAREY_TRACK_WEIGHTS ? 1 : (int)d;
            uint32_t count = (uint32_t)((size_t)k.n * per / (size_t)ncomp);
            if (finite) out_acc = mareyi_gw_float_accessor(w, o, count, ncomp, 0, false);
            mareyi_gw_free(w, o, total, sizeof *o);
        }
    }
    keys_free(w, &k);
    if (out_acc < 0) return false;
    /* Each object goes into its parent as soon as it exists, so a failure part way
     * leaves nothing to free but the document. */
    mareyi_json *smp = mareyi_json_new_object(&w->allocator);
    if (!smp || !mareyi_json_append(samplers, smp)) {
        mareyi_json_free(smp);
        return mareyi_gw_oom(w);
    }
    mareyi_json *ch = mareyi_json_new_object(&w->allocator);
    if (!ch || !mareyi_json_append(channels, ch)) {
        mareyi_json_free(ch);
        return mareyi_gw_oom(w);
    }
    mareyi_json *target = mareyi_json_put_object(ch, "target");
    if (!mareyi_json_put_number(smp, "input", in_acc) ||
        !mareyi_json_put_string(smp, "interpolation", gl_interp) ||
        !mareyi_json_put_number(smp, "output", out_acc) ||
        !mareyi_json_put_number(ch, "sampler", sampler_index) || !target ||
        !mareyi_json_put_number(target, "node", node) ||
        !mareyi_json_put_string(target, "path", path_names[tr->path]))
        return mareyi_gw_oom(w);
    return true;
}

bool mareyi_gw_animations(mareyi_gw *w)
{
    const marey_asset *a = w->asset;
    if (!a->clip_count) return true;
    mareyi_json *anims = mareyi_json_new_array(&w->allocator);
    if (!anims) return mareyi_gw_oom(w);
    uint8_t *seen = (uint8_t *)mareyi_gw_alloc(w, a->node_count, 1);
    if (!seen) {
        mareyi_json_free(anims);
        return false;
    }
    for (uint32_t ci = 0; ci < a->clip_count && w->result == MAREY_OK; ci++) {
        const marey_clip *clip = &a->clips[ci];
        memset(seen, 0, a->node_count ? a->node_count : 1);
        int anim_index = mareyi_json_size(anims);
        mareyi_json *anim = mareyi_json_new_object(&w->allocator);
        mareyi_json *channels = anim ? mareyi_json_put_array(anim, "channels") : NULL;
        mareyi_json *samplers = anim ? mareyi_json_put_array(anim, "samplers") : NULL;
        if (!channels || !samplers) {
            mareyi_json_free(anim);
            mareyi_gw_oom(w);
            break;
        }
        int used = 0;
        for (uint32_t ti = 0; ti < clip->track_count && w->result == MAREY_OK; ti++) {
            const marey_track *tr = &clip->tracks[ti];
            uint32_t node = a->joint_nodes[tr->joint];
            uint8_t bit = (uint8_t)(1u << tr->path);
            if (seen[node] & bit) {
                /* glTF allows one channel per node and path in an animation. */
                mareyi_gw_warn(w, MAREY_WARNING_IGNORED, "",
                               "track %u of clip %u: a second %s track on node %u is left out",
                               ti, ci, path_names[tr->path], node);
                continue;
            }
            seen[node] |= bit;
            if (write_track(w, ci, ti, anim_index, channels, samplers, used)) used++;
        }
        if (w->result == MAREY_OK && used == 0)
            mareyi_gw_warn(w, MAREY_WARNING_IGNORED, "", "clip %u has no tracks; it is left out",
                           ci);
        if (w->result != MAREY_OK || used == 0 ||
            (clip->name && !mareyi_json_put_string(anim, "name", clip->name)) ||
            !mareyi_json_append(anims, anim)) {
            mareyi_json_free(anim);
            if (w->result == MAREY_OK && used) mareyi_gw_oom(w);
        }
    }
    mareyi_gw_free(w, seen, a->node_count, 1);
    if (w->result != MAREY_OK || mareyi_json_size(anims) == 0) {
        mareyi_json_free(anims);
        return w->result == MAREY_OK;
    }
    if (!mareyi_json_put(w->root, "animations", anims)) {
        mareyi_json_free(anims);
        return mareyi_gw_oom(w);
    }
    return true;
}
