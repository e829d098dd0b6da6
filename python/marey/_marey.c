/* marey._marey: the CPython extension behind the `marey` package.
 *
 * Plain C over the CPython and numpy C APIs, linked statically with marey-io and
 * marey-core. The Python layer (marey/__init__.py) adds the error classes, named tuples
 * and argument defaults; everything that touches an array or the library is here.
 *
 * Threads: an Asset or a Chain keeps per-object scratch (a player, a workspace), so its
 * methods run with the GIL held, one at a time per object. Chain.solve_many copies its
 * inputs, releases the GIL and solves on its own threads, each with its own workspace
 * (marey_ik_solve uses no global state and only reads the problem).
 *
 * Matrices: marey stores 4x4 matrices column-major (m[col*4 + row]) acting on column
 * vectors; numpy arrays returned here are row-major (N, 4, 4) with W[r, c] = m[c*4 + r],
 * so that W @ [x, y, z, 1] transforms a point, as in the library. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

#include "marey/asset.h"
#include "marey/clip_runtime.h"
#include "marey/core.h"
#include "marey/curve.h"
#include "marey/deform.h"
#include "marey/io.h"
#include "marey/kinematics.h"
#include "marey/math.h"
#include "marey/player.h"
#include "marey/pose.h"
#include "marey/skin.h"
#include "marey/urdf.h"
#include "marey/weights.h"
#ifdef MAREY_PY_RENDER
#include "marey/render.h"
#include "marey/view.h"
#endif
#include <float.h>

#include <math.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* ---- errors ------------------------------------------------------------------------------ */

/* marey_result -> exception class, set once by marey/__init__.py (_set_error_classes). */
static PyObject *error_classes; /* dict int -> class */
static PyObject *error_base;    /* marey.Error */

static PyObject *set_error_classes(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *base, *classes;
    if (!PyArg_ParseTuple(args, "OO!", &base, &PyDict_Type, &classes)) return NULL;
    Py_INCREF(base);
    Py_INCREF(classes);
    Py_XSETREF(error_base, base);
    Py_XSETREF(error_classes, classes);
    Py_RETURN_NONE;
}

static int set_attr_string(PyObject *o, const char *name, const char *value)
{
    PyObject *v = value && value[0] ? PyUnicode_DecodeUTF8(value, (Py_ssize_t)strlen(value), "replace")
                                    : (Py_INCREF(Py_None), Py_None);
    if (!v) return -1;
    int rc = PyObject_SetAttrString(o, name, v);
    Py_DECREF(v);
    return rc;
}

static int set_attr_uint(PyObject *o, const char *name, unsigned long long value, bool known)
{
    PyObject *v = known ? PyLong_FromUnsignedLongLong(value) : (Py_INCREF(Py_None), Py_None);
    if (!v) return -1;
    int rc = PyObject_SetAttrString(o, name, v);
    Py_DECREF(v);
    return rc;
}

/* Raises the class for `r` with the error record's fields as attributes: result, message,
 * file, path, line, column, byte_offset (None where unknown). Returns NULL. */
static PyObject *raise_marey(marey_result r, const marey_error *err)
{
    marey_error local;
    if (!err || err->result == MAREY_OK) {
        memset(&local, 0, sizeof local);
        local.result = r;
        local.byte_offset = UINT64_MAX;
        snprintf(local.message, sizeof local.message, "%s", marey_result_string(r));
        err = &local;
    }
    char text[MAREY_ERROR_MESSAGE_MAX + MAREY_ERROR_FILE_MAX + MAREY_ERROR_PATH_MAX + 64];
    marey_error_format(err, text, sizeof text);
    PyObject *cls = NULL;
    if (error_classes) {
        PyObject *key = PyLong_FromLong((long)r);
        if (!key) return NULL;
        cls = PyDict_GetItemWithError(error_classes, key);
        Py_DECREF(key);
        if (!cls && PyErr_Occurred()) return NULL;
    }
    if (!cls) cls = error_base ? error_base : PyExc_RuntimeError;
    /* File names need not be UTF-8: undecodable bytes are replaced, never an error. */
    PyObject *msg = PyUnicode_DecodeUTF8(text, (Py_ssize_t)strlen(text), "replace");
    if (!msg) return NULL;
    PyObject *exc = PyObject_CallOneArg(cls, msg);
    Py_DECREF(msg);
    if (!exc) return NULL;
    if (set_attr_uint(exc, "result", (unsigned long long)r, true) < 0 ||
        set_attr_string(exc, "message", err->message[0] ? err->message : marey_result_string(r)) < 0 ||
        set_attr_string(exc, "file", err->file) < 0 || set_attr_string(exc, "path", err->path) < 0 ||
        set_attr_uint(exc, "line", err->line, err->line != 0) < 0 ||
        set_attr_uint(exc, "column", err->column, err->column != 0) < 0 ||
        set_attr_uint(exc, "byte_offset", err->byte_offset, err->byte_offset != UINT64_MAX) < 0) {
        Py_DECREF(exc);
        return NULL;
    }
    PyErr_SetObject((PyObject *)Py_TYPE(exc), exc);
    Py_DECREF(exc);
    return NULL;
}

/* ---- array helpers ----------------------------------------------------------------------- */

/* A C-contiguous array of `type` from `obj` (a new reference; no copy when obj already is
 * one), or NULL with a ValueError naming `name`. `shape` gives the trailing dimensions
 * that must match (-1: any); `min_nd`/`max_nd` bound the number of dimensions. */
static PyArrayObject *as_array(PyObject *obj, int type, const char *name, int min_nd, int max_nd,
                               int tail_nd, const npy_intp *tail)
{
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(obj, type, 0, 0, NPY_ARRAY_CARRAY_RO | NPY_ARRAY_FORCECAST);
    if (!a) {
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s: expected an array of %s", name,
                     type == NPY_FLOAT32 ? "float32" : type == NPY_FLOAT64 ? "float64" : type == NPY_UINT16 ? "uint16" : "numbers");
        return NULL;
    }
    int nd = PyArray_NDIM(a);
    bool ok = nd >= min_nd && nd <= max_nd && nd >= tail_nd;
    for (int i = 0; ok && i < tail_nd; i++)
        if (tail[i] >= 0 && PyArray_DIM(a, nd - tail_nd + i) != tail[i]) ok = false;
    if (!ok) {
        char want[96] = "", *p = want;
        for (int i = 0; i < tail_nd; i++)
            p += snprintf(p, sizeof want - (size_t)(p - want), i ? ", %ld" : "(..., %ld", (long)tail[i]);
        if (tail_nd) snprintf(p, sizeof want - (size_t)(p - want), ")");
        PyErr_Format(PyExc_ValueError, "%s: expected %d to %d dimensions %s, got shape of %d dimensions", name,
                     min_nd, max_nd, want, nd);
        Py_DECREF(a);
        return NULL;
    }
    return a;
}

/* A strict check for arrays written in place: the dtype, the trailing dimension
 * contiguous and the rows equally strided (so a byte stride describes them). */
static bool check_rows(PyArrayObject *a, int type, npy_intp cols, const char *name)
{
    if (PyArray_TYPE(a) != type || PyArray_NDIM(a) != 2 || PyArray_DIM(a, 1) != cols ||
        PyArray_STRIDE(a, 1) != PyArray_ITEMSIZE(a) || PyArray_STRIDE(a, 0) < cols * PyArray_ITEMSIZE(a) ||
        !PyArray_ISALIGNED(a)) {
        PyErr_Format(PyExc_ValueError,
                     "%s: expected a (V, %ld) %s array whose rows are contiguous", name, (long)cols,
                     type == NPY_FLOAT32 ? "float32" : "uint16");
        return false;
    }
    return true;
}

static void mat4_to_rows(const marey_mat4 *m, float *out)
{
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) out[r * 4 + c] = m->m[c * 4 + r];
}

/* ---- Asset ------------------------------------------------------------------------------- */

typedef struct {
    PyObject_HEAD
    marey_asset *asset;
    marey_player player;
    bool player_ready;
    void *scratch;
    size_t scratch_size;
    /* Clip runtimes (marey/clip_runtime.h), prepared on first use, in `arena`. */
    marey_arena arena;
    bool arena_ready;
    marey_clip_runtime *runtimes;     /* clip_count */
    marey_curve_cursor **cursors;     /* clip_count, NULL until prepared */
    marey_transform *pose;            /* joint_count */
    int32_t last_runtime;             /* the clip whose cursors are current */
} AssetObject;

static void asset_dealloc(AssetObject *self)
{
    if (self->player_ready) marey_player_free(&self->player);
    free(self->scratch);
    free(self->runtimes);
    free(self->cursors);
    free(self->pose);
    if (self->arena_ready) marey_arena_free(&self->arena);
    marey_asset_free(self->asset);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

static PyTypeObject AssetType;

static PyObject *load(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *path_obj = NULL, *bytes = NULL;
    PyTypeObject *cls = &AssetType;
    if (!PyArg_ParseTuple(args, "O|O!", &path_obj, &PyType_Type, &cls)) return NULL;
    if (!PyType_IsSubtype(cls, &AssetType)) {
        PyErr_SetString(PyExc_TypeError, "cls must derive from marey._marey.Asset");
        return NULL;
    }
    if (!PyUnicode_FSConverter(path_obj, &bytes)) return NULL;
    const char *path = PyBytes_AS_STRING(bytes);
    marey_asset *a = NULL;
    marey_error err = {0};
    marey_result r;
    Py_BEGIN_ALLOW_THREADS
    r = marey_asset_load_file(path, NULL, &a, &err);
    Py_END_ALLOW_THREADS
    Py_DECREF(bytes);
    if (r != MAREY_OK) return raise_marey(r, &err);
    AssetObject *o = (AssetObject *)cls->tp_alloc(cls, 0);
    if (!o) {
        marey_asset_free(a);
        return NULL;
    }
    o->asset = a;
    r = marey_player_init(&o->player, a, NULL, &err);
    if (r != MAREY_OK) {
        Py_DECREF(o);
        return raise_marey(r, &err);
    }
    o->player_ready = true;
    o->runtimes = calloc(a->clip_count ? a->clip_count : 1, sizeof *o->runtimes);
    o->cursors = calloc(a->clip_count ? a->clip_count : 1, sizeof *o->cursors);
    o->pose = calloc(a->skeleton.joint_count ? a->skeleton.joint_count : 1, sizeof *o->pose);
    o->last_runtime = -1;
    marey_arena_init(&o->arena, NULL, 0);
    o->arena_ready = true;
    if (!o->runtimes || !o->cursors || !o->pose) {
        Py_DECREF(o);
        return PyErr_NoMemory();
    }
    return (PyObject *)o;
}

static PyObject *string_or_none(const char *s)
{
    if (!s) Py_RETURN_NONE;
    return PyUnicode_DecodeUTF8(s, (Py_ssize_t)strlen(s), "replace");
}

/* [(name, parent, mesh, skin, in_scene)] in file order. */
static PyObject *asset_node_info(AssetObject *self, PyObject *unused)
{
    (void)unused;
    const marey_asset *a = self->asset;
    PyObject *list = PyList_New(a->node_count);
    if (!list) return NULL;
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *n = &a->nodes[i];
        PyObject *name = string_or_none(n->name);
        if (!name) goto fail;
        PyObject *t = Py_BuildValue("(NiiiO)", name, (int)n->parent, (int)n->mesh, (int)n->skin,
                                    n->in_scene ? Py_True : Py_False);
        if (!t) goto fail;
        PyList_SET_ITEM(list, i, t);
    }
    return list;
fail:
    Py_DECREF(list);
    return NULL;
}

/* [(name, duration)]. */
static PyObject *asset_clip_info(AssetObject *self, PyObject *unused)
{
    (void)unused;
    const marey_asset *a = self->asset;
    PyObject *list = PyList_New(a->clip_count);
    if (!list) return NULL;
    for (uint32_t i = 0; i < a->clip_count; i++) {
        PyObject *name = string_or_none(a->clips[i].name);
        if (!name) goto fail;
        PyObject *t = Py_BuildValue("(Nd)", name, (double)a->clips[i].duration);
        if (!t) goto fail;
        PyList_SET_ITEM(list, i, t);
    }
    return list;
fail:
    Py_DECREF(list);
    return NULL;
}

/* [(name, [(mode, vertex_count, index_count, influence_count, target_count)])]. */
static PyObject *asset_mesh_info(AssetObject *self, PyObject *unused)
{
    (void)unused;
    const marey_asset *a = self->asset;
    PyObject *list = PyList_New(a->mesh_count);
    if (!list) return NULL;
    for (uint32_t i = 0; i < a->mesh_count; i++) {
        const marey_mesh *m = &a->meshes[i];
        PyObject *prims = PyList_New(m->primitive_count);
        if (!prims) goto fail;
        for (uint32_t k = 0; k < m->primitive_count; k++) {
            const marey_primitive *p = &m->primitives[k];
            PyObject *t = Py_BuildValue("(iIIII)", (int)p->mode, p->vertex_count, p->index_count,
                                        p->influence_count, p->target_count);
            if (!t) {
                Py_DECREF(prims);
                goto fail;
            }
            PyList_SET_ITEM(prims, k, t);
        }
        PyObject *name = string_or_none(m->name);
        if (!name) {
            Py_DECREF(prims);
            goto fail;
        }
        PyObject *t = Py_BuildValue("(NN)", name, prims);
        if (!t) goto fail;
        PyList_SET_ITEM(list, i, t);
    }
    return list;
fail:
    Py_DECREF(list);
    return NULL;
}

/* The drawn primitives, in the order `marey sample` lists them: nodes of the default
 * scene with a mesh, by node then primitive: [(node, mesh, primitive, skinned, vertex_count)]. */
static PyObject *asset_drawn_info(AssetObject *self, PyObject *unused)
{
    (void)unused;
    const marey_asset *a = self->asset;
    PyObject *list = PyList_New(0);
    if (!list) return NULL;
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *n = &a->nodes[i];
        if (!n->in_scene || n->mesh < 0) continue;
        const marey_mesh *m = &a->meshes[n->mesh];
        for (uint32_t k = 0; k < m->primitive_count; k++) {
            const marey_primitive *p = &m->primitives[k];
            bool skinned = n->skin >= 0 && p->influence_count > 0;
            PyObject *t = Py_BuildValue("(IiIOI)", i, (int)n->mesh, k, skinned ? Py_True : Py_False,
                                        p->vertex_count);
            if (!t || PyList_Append(list, t) < 0) {
                Py_XDECREF(t);
                Py_DECREF(list);
                return NULL;
            }
            Py_DECREF(t);
        }
    }
    return list;
}

/* A read-only view of one primitive stream, its base the asset (kept alive by the view). */
static PyObject *asset_primitive_array(AssetObject *self, PyObject *args)
{
    unsigned mesh, prim;
    const char *which;
    if (!PyArg_ParseTuple(args, "IIs", &mesh, &prim, &which)) return NULL;
    const marey_asset *a = self->asset;
    if (mesh >= a->mesh_count || prim >= a->meshes[mesh].primitive_count) {
        PyErr_SetString(PyExc_IndexError, "mesh or primitive out of range");
        return NULL;
    }
    const marey_primitive *p = &a->meshes[mesh].primitives[prim];
    void *data = NULL;
    int type = NPY_FLOAT32, nd = 2;
    npy_intp dims[2] = {p->vertex_count, 3};
    if (!strcmp(which, "positions")) data = p->positions;
    else if (!strcmp(which, "normals")) data = p->normals;
    else if (!strcmp(which, "tangents")) data = p->tangents, dims[1] = 4;
    else if (!strcmp(which, "texcoords")) data = p->texcoords, dims[1] = 2;
    else if (!strcmp(which, "colors")) data = p->colors, dims[1] = 4;
    else if (!strcmp(which, "joints")) data = p->joints, dims[1] = p->influence_count, type = NPY_UINT16;
    else if (!strcmp(which, "weights")) data = p->weights, dims[1] = p->influence_count;
    else if (!strcmp(which, "indices")) data = p->indices, nd = 1, dims[0] = p->index_count, type = NPY_UINT32;
    else {
        PyErr_Format(PyExc_ValueError, "which: unknown stream '%s'", which);
        return NULL;
    }
    if (!data || (nd == 2 && dims[1] == 0)) Py_RETURN_NONE;
    PyObject *arr = PyArray_New(&PyArray_Type, nd, dims, type, NULL, data, 0, NPY_ARRAY_CARRAY_RO, NULL);
    if (!arr) return NULL;
    Py_INCREF(self);
    if (PyArray_SetBaseObject((PyArrayObject *)arr, (PyObject *)self) < 0) {
        Py_DECREF(arr);
        return NULL;
    }
    return arr;
}

/* clip: None (rest pose), an int index or a name; -1 = rest pose; NULL (not given) = clip 0.
 * A file without clips samples its rest pose for clip 0, as `marey sample` does. */
static bool resolve_clip(const marey_asset *a, PyObject *clip, const marey_clip **out)
{
    *out = NULL;
    if (!clip) {
        PyObject *zero = PyLong_FromLong(0);
        bool ok = zero && resolve_clip(a, zero, out);
        Py_XDECREF(zero);
        return ok;
    }
    if (clip == Py_None) return true;
    if (PyUnicode_Check(clip)) {
        const char *name = PyUnicode_AsUTF8(clip);
        if (!name) return false;
        for (uint32_t c = 0; c < a->clip_count; c++)
            if (a->clips[c].name && !strcmp(a->clips[c].name, name)) {
                *out = &a->clips[c];
                return true;
            }
        PyErr_Format(PyExc_ValueError, "clip: no clip named '%s' (the asset has %u clips)", name,
                     a->clip_count);
        return false;
    }
    long v = PyLong_AsLong(clip);
    if (v == -1 && PyErr_Occurred()) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "clip: expected None, an index or a name");
        return false;
    }
    if (a->clip_count == 0 && v == 0) return true;
    if (v < 0 || v >= (long)a->clip_count) {
        PyErr_Format(PyExc_ValueError, "clip: index %ld out of range (the asset has %u clips)", v,
                     a->clip_count);
        return false;
    }
    *out = &a->clips[v];
    return true;
}

static void asset_evaluate(AssetObject *self, const marey_clip *clip, double t, marey_clip_wrap wrap,
                           bool normalize)
{
    /* A loaded clip fits its asset (the loader checks), so evaluation cannot fail. */
    (void)marey_player_evaluate(&self->player, clip, (float)t, wrap);
    if (normalize) {
        for (uint32_t j = 0; j < self->asset->skeleton.joint_count; j++)
            self->player.pose[j].rotation = marey_quat_normalize(self->player.pose[j].rotation);
        marey_player_update_model(&self->player);
    }
}

/* t: a scalar (ndim 0) or a 1-D array of seconds, as float64; NULL (not given) = 0 s. */
static PyArrayObject *as_times(PyObject *t)
{
    if (!t) {
        PyObject *zero = PyFloat_FromDouble(0);
        PyArrayObject *a = zero ? as_times(zero) : NULL;
        Py_XDECREF(zero);
        return a;
    }
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(t, NPY_FLOAT64, 0, 1, NPY_ARRAY_CARRAY_RO | NPY_ARRAY_FORCECAST);
    if (!a) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "t: expected a number or a 1-D array of seconds");
    }
    return a;
}

static PyObject *asset_sample_nodes(AssetObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"clip", "t", "loop", "normalize", NULL};
    PyObject *clip_obj = NULL, *t_obj = NULL;
    int loop = 0, normalize = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "|OOpp", names, &clip_obj, &t_obj, &loop, &normalize))
        return NULL;
    const marey_asset *a = self->asset;
    const marey_clip *clip;
    if (!resolve_clip(a, clip_obj, &clip)) return NULL;
    PyArrayObject *times = as_times(t_obj);
    if (!times) return NULL;
    int scalar = PyArray_NDIM(times) == 0;
    npy_intp nt = scalar ? 1 : PyArray_DIM(times, 0);
    npy_intp dims[4] = {nt, a->node_count, 4, 4};
    PyArrayObject *out = (PyArrayObject *)(scalar ? PyArray_SimpleNew(3, dims + 1, NPY_FLOAT32)
                                                  : PyArray_SimpleNew(4, dims, NPY_FLOAT32));
    if (!out) {
        Py_DECREF(times);
        return NULL;
    }
    const double *tv = (const double *)PyArray_DATA(times);
    float *o = (float *)PyArray_DATA(out);
    for (npy_intp f = 0; f < nt; f++) {
        asset_evaluate(self, clip, tv[f], loop ? MAREY_CLIP_LOOP : MAREY_CLIP_CLAMP, normalize);
        for (uint32_t i = 0; i < a->node_count; i++, o += 16)
            mat4_to_rows(&self->player.model[a->nodes[i].joint], o);
    }
    Py_DECREF(times);
    return (PyObject *)out;
}

static bool parse_skinning(const char *s, marey_skinning_method *out)
{
    if (!marey_skinning_method_parse(s, out)) {
        PyErr_Format(PyExc_ValueError, "skinning: expected 'lbs' or 'dqs', got '%s'", s);
        return false;
    }
    return true;
}

static PyObject *asset_sample_positions(AssetObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"clip", "t", "skinning", "influences", "loop", "normalize", NULL};
    PyObject *clip_obj = NULL, *t_obj = NULL;
    const char *skinning = "lbs";
    unsigned influences = 0;
    int loop = 0, normalize = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "|OOsIpp", names, &clip_obj, &t_obj, &skinning,
                                     &influences, &loop, &normalize))
        return NULL;
    const marey_asset *a = self->asset;
    marey_pose_options po = {0};
    if (!parse_skinning(skinning, &po.method)) return NULL;
    po.max_influences = influences;
    const marey_clip *clip;
    if (!resolve_clip(a, clip_obj, &clip)) return NULL;
    size_t need = 1;
    for (uint32_t i = 0; i < a->node_count; i++) {
        if (a->nodes[i].mesh < 0) continue;
        for (uint32_t k = 0; k < a->meshes[a->nodes[i].mesh].primitive_count; k++) {
            size_t s = marey_pose_primitive_scratch_size(a, i, k, &po);
            if (s > need) need = s;
        }
    }
    if (need > self->scratch_size) {
        void *s = realloc(self->scratch, need);
        if (!s) return PyErr_NoMemory();
        self->scratch = s;
        self->scratch_size = need;
    }
    PyArrayObject *times = as_times(t_obj);
    if (!times) return NULL;
    int scalar = PyArray_NDIM(times) == 0;
    npy_intp nt = scalar ? 1 : PyArray_DIM(times, 0);
    const double *tv = (const double *)PyArray_DATA(times);
    PyObject *list = PyList_New(0);
    if (!list) goto fail;
    /* One output array per drawn primitive, filled frame by frame. */
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *n = &a->nodes[i];
        if (!n->in_scene || n->mesh < 0) continue;
        for (uint32_t k = 0; k < a->meshes[n->mesh].primitive_count; k++) {
            npy_intp dims[3] = {nt, a->meshes[n->mesh].primitives[k].vertex_count, 3};
            PyObject *arr = scalar ? PyArray_SimpleNew(2, dims + 1, NPY_FLOAT32)
                                   : PyArray_SimpleNew(3, dims, NPY_FLOAT32);
            if (!arr || PyList_Append(list, arr) < 0) {
                Py_XDECREF(arr);
                goto fail;
            }
            Py_DECREF(arr);
        }
    }
    for (npy_intp f = 0; f < nt; f++) {
        asset_evaluate(self, clip, tv[f], loop ? MAREY_CLIP_LOOP : MAREY_CLIP_CLAMP, normalize);
        Py_ssize_t slot = 0;
        for (uint32_t i = 0; i < a->node_count; i++) {
            const marey_node *n = &a->nodes[i];
            if (!n->in_scene || n->mesh < 0) continue;
            for (uint32_t k = 0; k < a->meshes[n->mesh].primitive_count; k++, slot++) {
                uint32_t vc = a->meshes[n->mesh].primitives[k].vertex_count;
                float *dst = (float *)PyArray_DATA((PyArrayObject *)PyList_GET_ITEM(list, slot)) +
                             (size_t)f * vc * 3;
                marey_error err = {0};
                marey_result r = marey_pose_primitive(a, self->player.model, &self->player.morph, i, k,
                                                      &po, dst, NULL, self->scratch, self->scratch_size,
                                                      &err);
                if (r != MAREY_OK) {
                    raise_marey(r, &err);
                    goto fail;
                }
            }
        }
    }
    Py_DECREF(times);
    return list;
fail:
    Py_XDECREF(list);
    Py_DECREF(times);
    return NULL;
}

/* Local TRS of every node (file order) by the clip runtime: the rest pose, then the clip
 * as marey_clip_runtime_sample plays it (bit for bit marey_clip_sample's result). */
static PyObject *asset_sample_pose(AssetObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"clip", "t", "loop", NULL};
    PyObject *clip_obj = NULL, *t_obj = NULL;
    int loop = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "|OOp", names, &clip_obj, &t_obj, &loop)) return NULL;
    const marey_asset *a = self->asset;
    const marey_clip *clip;
    if (!resolve_clip(a, clip_obj, &clip)) return NULL;
    uint32_t J = a->skeleton.joint_count;
    int32_t ci = clip ? (int32_t)(clip - a->clips) : -1;
    if (ci >= 0 && !self->cursors[ci]) {
        marey_error err = {0};
        marey_result r = marey_clip_prepare(clip, J, &self->arena, &self->runtimes[ci], &err);
        if (r != MAREY_OK) return raise_marey(r, &err);
        uint32_t n = self->runtimes[ci].cursor_count;
        self->cursors[ci] = marey_arena_alloc(&self->arena, sizeof(marey_curve_cursor) * (n ? n : 1));
        if (!self->cursors[ci]) return PyErr_NoMemory();
    }
    PyArrayObject *times = as_times(t_obj);
    if (!times) return NULL;
    int scalar = PyArray_NDIM(times) == 0;
    npy_intp nt = scalar ? 1 : PyArray_DIM(times, 0);
    npy_intp dims[3] = {nt, a->node_count, 3};
    PyObject *tr = NULL, *rot = NULL, *sc = NULL, *result = NULL;
    tr = scalar ? PyArray_SimpleNew(2, dims + 1, NPY_FLOAT32) : PyArray_SimpleNew(3, dims, NPY_FLOAT32);
    sc = scalar ? PyArray_SimpleNew(2, dims + 1, NPY_FLOAT32) : PyArray_SimpleNew(3, dims, NPY_FLOAT32);
    dims[2] = 4;
    rot = scalar ? PyArray_SimpleNew(2, dims + 1, NPY_FLOAT32) : PyArray_SimpleNew(3, dims, NPY_FLOAT32);
    if (!tr || !rot || !sc) goto done;
    if (ci >= 0 && ci != self->last_runtime) {
        memset(self->cursors[ci], 0, sizeof(marey_curve_cursor) * self->runtimes[ci].cursor_count);
        self->last_runtime = ci;
    }
    const double *tv = PyArray_DATA(times);
    float *to = PyArray_DATA((PyArrayObject *)tr), *ro = PyArray_DATA((PyArrayObject *)rot),
          *so = PyArray_DATA((PyArrayObject *)sc);
    for (npy_intp f = 0; f < nt; f++) {
        marey_skeleton_rest_pose(&a->skeleton, self->pose);
        if (ci >= 0) {
            marey_result r = marey_clip_runtime_sample(&self->runtimes[ci], (float)tv[f],
                                                       loop ? MAREY_CLIP_LOOP : MAREY_CLIP_CLAMP,
                                                       self->cursors[ci], self->pose, J, &self->player.morph);
            if (r != MAREY_OK) {
                raise_marey(r, NULL);
                goto done;
            }
        }
        for (uint32_t i = 0; i < a->node_count; i++) {
            const marey_transform *x = &self->pose[a->nodes[i].joint];
            size_t k = (size_t)f * a->node_count + i;
            memcpy(to + 3 * k, &x->translation, 3 * sizeof(float));
            memcpy(ro + 4 * k, &x->rotation, 4 * sizeof(float));
            memcpy(so + 3 * k, &x->scale, 3 * sizeof(float));
        }
    }
    result = Py_BuildValue("(OOO)", tr, rot, sc);
done:
    Py_XDECREF(tr);
    Py_XDECREF(rot);
    Py_XDECREF(sc);
    Py_DECREF(times);
    return result;
}

static PyObject *asset_save(AssetObject *self, PyObject *args)
{
    PyObject *path_obj, *bytes = NULL;
    if (!PyArg_ParseTuple(args, "O", &path_obj)) return NULL;
    if (!PyUnicode_FSConverter(path_obj, &bytes)) return NULL;
    marey_error err = {0};
    marey_result r;
    const char *path = PyBytes_AS_STRING(bytes);
    Py_BEGIN_ALLOW_THREADS
    r = marey_asset_write_file(self->asset, path, &err);
    Py_END_ALLOW_THREADS
    Py_DECREF(bytes);
    if (r != MAREY_OK) return raise_marey(r, &err);
    Py_RETURN_NONE;
}

static PyObject *asset_warnings(AssetObject *self, PyObject *unused)
{
    (void)unused;
    const marey_asset *a = self->asset;
    PyObject *list = PyList_New(a->warning_count);
    if (!list) return NULL;
    for (uint32_t i = 0; i < a->warning_count; i++) {
        const marey_warning *w = &a->warnings[i];
        PyObject *t = Py_BuildValue("(isIs)", (int)w->code, w->path ? w->path : "", w->line,
                                    w->message ? w->message : "");
        if (!t) {
            Py_DECREF(list);
            return NULL;
        }
        PyList_SET_ITEM(list, i, t);
    }
    return list;
}

static PyObject *asset_format(AssetObject *self, void *closure)
{
    (void)closure;
    return PyUnicode_FromString(marey_asset_format_name(self->asset->format));
}

static PyMethodDef asset_methods[] = {
    {"_node_info", (PyCFunction)asset_node_info, METH_NOARGS, NULL},
    {"_clip_info", (PyCFunction)asset_clip_info, METH_NOARGS, NULL},
    {"_mesh_info", (PyCFunction)asset_mesh_info, METH_NOARGS, NULL},
    {"_drawn_info", (PyCFunction)asset_drawn_info, METH_NOARGS, NULL},
    {"_warnings", (PyCFunction)asset_warnings, METH_NOARGS, NULL},
    {"_primitive_array", (PyCFunction)asset_primitive_array, METH_VARARGS, NULL},
    {"sample_nodes", (PyCFunction)(void (*)(void))asset_sample_nodes, METH_VARARGS | METH_KEYWORDS,
     "sample_nodes(clip=0, t=0.0, loop=False, normalize=False) -> ndarray\n\n"
     "World matrices of every node (file order) at time t of `clip` (an index, a name or\n"
     "None for the rest pose): float32 (N, 4, 4), W[i] @ [x, y, z, 1] transforms a point.\n"
     "With t a 1-D array of T times: (T, N, 4, 4). loop wraps t modulo the duration\n"
     "(default: clamped); normalize renormalises every rotation first."},
    {"sample_positions", (PyCFunction)(void (*)(void))asset_sample_positions,
     METH_VARARGS | METH_KEYWORDS,
     "sample_positions(clip=0, t=0.0, skinning='lbs', influences=0, loop=False, normalize=False)\n"
     "    -> list[ndarray]\n\n"
     "World-space vertex positions (morph targets, then skinning or the node's matrix) of\n"
     "every drawn primitive, in the order `marey sample` lists them (Asset.drawn): one\n"
     "float32 (V, 3) array each, or (T, V, 3) for an array of times. skinning: 'lbs' or\n"
     "'dqs'; influences: use only the first K per vertex (0: all)."},
    {"sample_pose", (PyCFunction)(void (*)(void))asset_sample_pose, METH_VARARGS | METH_KEYWORDS,
     "sample_pose(clip=0, t=0.0, loop=False) -> (translations, rotations, scales)\n\n"
     "Local transforms of every node (file order) by the clip runtime (marey_clip_prepare,\n"
     "once per clip, then marey_clip_runtime_sample): float32 (N, 3), (N, 4) {x, y, z, w}\n"
     "and (N, 3), with a leading T for an array of times."},
    {"save", (PyCFunction)asset_save, METH_VARARGS,
     "save(path)\n\nWrites the asset by extension (.gltf, .glb, .bvh, .obj), atomically."},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef asset_getset[] = {
    {"format", (getter)asset_format, NULL, "the format it was loaded from: 'gltf', 'glb', 'bvh', ...", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

static PyTypeObject AssetType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "marey._marey.Asset",
    .tp_basicsize = sizeof(AssetObject),
    .tp_dealloc = (destructor)asset_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE,
    .tp_doc = "A loaded asset (made by marey.load). Read-only after loading; its methods use\n"
              "per-asset scratch, so one thread at a time per asset (the GIL sees to that).",
    .tp_methods = asset_methods,
    .tp_getset = asset_getset,
};

/* ---- Chain ------------------------------------------------------------------------------- */

typedef struct {
    PyObject_HEAD
    marey_urdf *robot;
    marey_ik_problem problem;
    bool problem_ready;
    marey_ik_frame *frames; /* joint_count + effector_count */
    double *jacobian;       /* 6 × joint_count */
    void *workspace;
    size_t workspace_size;
} ChainObject;

static PyTypeObject ChainType;

static void chain_dealloc(ChainObject *self)
{
    if (self->problem_ready) marey_ik_problem_free(&self->problem);
    marey_urdf_free(self->robot);
    free(self->frames);
    free(self->jacobian);
    free(self->workspace);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* The leaf link with the longest chain of ancestors (the default tip). */
static const char *deepest_leaf(const marey_urdf *u)
{
    uint32_t best = u->root_link, best_depth = 0;
    for (uint32_t l = 0; l < u->link_count; l++) {
        bool leaf = true;
        for (uint32_t j = 0; j < u->joint_count && leaf; j++)
            if (u->joints[j].parent_link == l) leaf = false;
        if (!leaf) continue;
        uint32_t depth = 0;
        for (int32_t pj = u->links[l].parent_joint; pj >= 0 && depth <= u->link_count;
             pj = u->links[u->joints[pj].parent_link].parent_joint)
            depth++;
        if (depth > best_depth) best = l, best_depth = depth;
    }
    return u->links[best].name;
}

static PyObject *chain_from_urdf(PyObject *cls_obj, PyObject *args, PyObject *kw)
{
    static char *names[] = {"path", "base", "tip", NULL};
    PyObject *path_obj, *bytes = NULL;
    const char *base = NULL, *tip = NULL;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O|zz", names, &path_obj, &base, &tip)) return NULL;
    if (!PyUnicode_FSConverter(path_obj, &bytes)) return NULL;
    PyTypeObject *cls = (PyTypeObject *)cls_obj;
    marey_urdf *u = NULL;
    marey_error err = {0};
    marey_result r = marey_urdf_load_file(PyBytes_AS_STRING(bytes), NULL, &u, &err);
    Py_DECREF(bytes);
    if (r != MAREY_OK) return raise_marey(r, &err);
    ChainObject *o = (ChainObject *)cls->tp_alloc(cls, 0);
    if (!o) {
        marey_urdf_free(u);
        return NULL;
    }
    o->robot = u;
    if (!base) base = u->links[u->root_link].name;
    if (!tip) tip = deepest_leaf(u);
    r = marey_urdf_ik_problem(u, base, tip, NULL, &o->problem, &err);
    if (r != MAREY_OK) {
        Py_DECREF(o);
        return raise_marey(r, &err);
    }
    o->problem_ready = true;
    uint32_t n = o->problem.joint_count;
    o->frames = malloc(sizeof(marey_ik_frame) * (n + o->problem.effector_count + 1));
    o->jacobian = malloc(sizeof(double) * 6 * (n ? n : 1));
    if (!o->frames || !o->jacobian) {
        Py_DECREF(o);
        return PyErr_NoMemory();
    }
    return (PyObject *)o;
}

/* q as a contiguous float64 (dof,) array. */
static PyArrayObject *as_q(ChainObject *self, PyObject *q, const char *name)
{
    npy_intp tail[1] = {self->problem.joint_count};
    return as_array(q, NPY_FLOAT64, name, 1, 1, 1, tail);
}

static PyObject *frame_to_array(const marey_ik_frame *f)
{
    npy_intp dims[2] = {4, 4};
    PyObject *out = PyArray_ZEROS(2, dims, NPY_FLOAT64, 0);
    if (!out) return NULL;
    double *o = (double *)PyArray_DATA((PyArrayObject *)out);
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) o[r * 4 + c] = f->r[c * 3 + r];
        o[r * 4 + 3] = f->t[r];
    }
    o[15] = 1;
    return out;
}

static PyObject *chain_fk(ChainObject *self, PyObject *arg)
{
    PyArrayObject *q = as_q(self, arg, "q");
    if (!q) return NULL;
    uint32_t n = self->problem.joint_count;
    marey_ik_forward(&self->problem, (const double *)PyArray_DATA(q), self->frames, self->frames + n);
    Py_DECREF(q);
    return frame_to_array(&self->frames[n]);
}

/* A 4x4 target (row-major, rigid) as a pose target; false with a ValueError otherwise. */
static void target_from_rows(const double *m, bool position_only, marey_ik_target *t)
{
    memset(t, 0, sizeof *t);
    marey_ik_frame f;
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) f.r[c * 3 + r] = m[r * 4 + c];
        f.t[r] = m[r * 4 + 3];
    }
    t->type = position_only ? MAREY_IK_TARGET_POSITION : MAREY_IK_TARGET_POSE;
    memcpy(t->position, f.t, sizeof t->position);
    marey_ik_frame_rotation_quat(&f, t->rotation);
}

static PyObject *chain_jacobian(ChainObject *self, PyObject *arg)
{
    PyArrayObject *q = as_q(self, arg, "q");
    if (!q) return NULL;
    uint32_t n = self->problem.joint_count, rows = 0;
    marey_ik_target t = {0};
    t.type = MAREY_IK_TARGET_POSE;
    t.rotation[3] = 1;
    marey_ik_jacobian(&self->problem, &t, (const double *)PyArray_DATA(q), self->frames,
                      self->jacobian, &rows);
    Py_DECREF(q);
    npy_intp dims[2] = {rows, n};
    PyObject *out = PyArray_SimpleNew(2, dims, NPY_FLOAT64);
    if (!out) return NULL;
    memcpy(PyArray_DATA((PyArrayObject *)out), self->jacobian, sizeof(double) * rows * n);
    return out;
}

typedef struct solve_args {
    marey_ik_options options;
    bool position_only;
} solve_args;

static bool parse_solve_options(const char *solver, int max_iterations, int restarts, double tol_p,
                                double tol_o, unsigned long long seed, int position_only,
                                solve_args *s)
{
    memset(s, 0, sizeof *s);
    if (!marey_ik_solver_parse(solver, &s->options.solver)) {
        PyErr_Format(PyExc_ValueError,
                     "solver: expected one of auto, pinv, dls, sdls, ccd, fabrik, got '%s'", solver);
        return false;
    }
    if (max_iterations < 0) {
        PyErr_SetString(PyExc_ValueError, "max_iterations: must be >= 0");
        return false;
    }
    s->options.max_iterations = (uint32_t)max_iterations;
    s->options.restarts = restarts;
    s->options.tolerance_position = tol_p;
    s->options.tolerance_orientation = tol_o;
    s->options.random_seed = seed;
    s->position_only = position_only != 0;
    return true;
}

/* Success: converged and within the limits (the solvers keep q inside them). */
static bool solve_one(const marey_ik_problem *p, const solve_args *s, const double *target_rows,
                      double *q, void *ws, size_t ws_size, marey_result *result)
{
    marey_ik_target targets[8];
    uint32_t E = p->effector_count < 8 ? p->effector_count : 8;
    for (uint32_t e = 0; e < E; e++) memset(&targets[e], 0, sizeof targets[e]);
    target_from_rows(target_rows, s->position_only, &targets[0]);
    marey_ik_report rep = {0};
    marey_result r = marey_ik_solve(p, targets, &s->options, q, ws, ws_size, &rep, NULL);
    *result = r;
    return r == MAREY_OK && marey_ik_within_limits(p, q, 1e-9);
}

static PyArrayObject *as_target(PyObject *obj, const char *name, int min_nd, int max_nd)
{
    npy_intp tail[2] = {4, 4};
    return as_array(obj, NPY_FLOAT64, name, min_nd, max_nd, 2, tail);
}

static PyObject *chain_solve(ChainObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"target", "q0", "solver", "max_iterations", "restarts",
                            "tolerance_position", "tolerance_orientation", "seed",
                            "position_only", NULL};
    PyObject *target_obj, *q0_obj = Py_None;
    const char *solver = "pinv";
    int max_iterations = 0, restarts = 0, position_only = 0;
    double tol_p = 0, tol_o = 0;
    unsigned long long seed = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O|Osiiddkp", names, &target_obj, &q0_obj, &solver,
                                     &max_iterations, &restarts, &tol_p, &tol_o, &seed,
                                     &position_only))
        return NULL;
    solve_args s;
    if (!parse_solve_options(solver, max_iterations, restarts, tol_p, tol_o, seed, position_only, &s))
        return NULL;
    PyArrayObject *target = as_target(target_obj, "target", 2, 2);
    if (!target) return NULL;
    uint32_t n = self->problem.joint_count;
    npy_intp dims[1] = {n};
    PyArrayObject *q = (PyArrayObject *)PyArray_ZEROS(1, dims, NPY_FLOAT64, 0);
    if (!q) {
        Py_DECREF(target);
        return NULL;
    }
    if (q0_obj != Py_None) {
        PyArrayObject *q0 = as_q(self, q0_obj, "q0");
        if (!q0) {
            Py_DECREF(target);
            Py_DECREF(q);
            return NULL;
        }
        memcpy(PyArray_DATA(q), PyArray_DATA(q0), sizeof(double) * n);
        Py_DECREF(q0);
    }
    size_t need = marey_ik_workspace_size(&self->problem, &s.options);
    if (need > self->workspace_size) {
        void *w = realloc(self->workspace, need);
        if (!w) {
            Py_DECREF(target);
            Py_DECREF(q);
            return PyErr_NoMemory();
        }
        self->workspace = w;
        self->workspace_size = need;
    }
    marey_result r;
    bool ok = solve_one(&self->problem, &s, (const double *)PyArray_DATA(target),
                        (double *)PyArray_DATA(q), self->workspace, self->workspace_size, &r);
    Py_DECREF(target);
    if (r != MAREY_OK && r != MAREY_ERROR_NOT_CONVERGED && r != MAREY_ERROR_UNREACHABLE) {
        Py_DECREF(q);
        return raise_marey(r, NULL);
    }
    return Py_BuildValue("(NO)", q, ok ? Py_True : Py_False);
}

typedef struct batch {
    const marey_ik_problem *problem;
    const solve_args *s;
    const double *targets; /* count × 16 */
    double *q;             /* count × n, seeds in, solutions out */
    npy_bool *ok;
    size_t count;
    size_t workspace_size;
    atomic_size_t next;
    atomic_int failed;     /* an argument error (never expected) */
} batch;

#define BATCH_GRAIN 16

static void *batch_worker(void *v)
{
    batch *b = (batch *)v;
    void *ws = malloc(b->workspace_size);
    if (!ws) {
        atomic_store(&b->failed, MAREY_ERROR_OUT_OF_MEMORY);
        return NULL;
    }
    uint32_t n = b->problem->joint_count;
    for (;;) {
        size_t begin = atomic_fetch_add(&b->next, BATCH_GRAIN);
        if (begin >= b->count) break;
        size_t end = begin + BATCH_GRAIN < b->count ? begin + BATCH_GRAIN : b->count;
        for (size_t i = begin; i < end; i++) {
            marey_result r;
            b->ok[i] = solve_one(b->problem, b->s, b->targets + 16 * i, b->q + (size_t)n * i, ws,
                                 b->workspace_size, &r);
            if (r != MAREY_OK && r != MAREY_ERROR_NOT_CONVERGED && r != MAREY_ERROR_UNREACHABLE)
                atomic_store(&b->failed, (int)r);
        }
    }
    free(ws);
    return NULL;
}

static PyObject *chain_solve_many(ChainObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"targets", "q0", "solver", "max_iterations", "restarts",
                            "tolerance_position", "tolerance_orientation", "seed",
                            "position_only", "threads", NULL};
    PyObject *targets_obj, *q0_obj = Py_None;
    const char *solver = "pinv";
    int max_iterations = 0, restarts = 0, position_only = 0, threads = 0;
    double tol_p = 0, tol_o = 0;
    unsigned long long seed = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O|Osiiddkpi", names, &targets_obj, &q0_obj, &solver,
                                     &max_iterations, &restarts, &tol_p, &tol_o, &seed,
                                     &position_only, &threads))
        return NULL;
    solve_args s;
    if (!parse_solve_options(solver, max_iterations, restarts, tol_p, tol_o, seed, position_only, &s))
        return NULL;
    PyArrayObject *targets = as_target(targets_obj, "targets", 3, 3);
    if (!targets) return NULL;
    uint32_t n = self->problem.joint_count;
    npy_intp count = PyArray_DIM(targets, 0);
    npy_intp qdims[2] = {count, n};
    PyArrayObject *q = (PyArrayObject *)PyArray_ZEROS(2, qdims, NPY_FLOAT64, 0);
    PyArrayObject *ok = (PyArrayObject *)PyArray_ZEROS(1, qdims, NPY_BOOL, 0);
    if (!q || !ok) goto fail;
    if (q0_obj != Py_None) {
        npy_intp tail[1] = {n};
        PyArrayObject *q0 = as_array(q0_obj, NPY_FLOAT64, "q0", 1, 2, 1, tail);
        if (!q0) goto fail;
        if (PyArray_NDIM(q0) == 2 && PyArray_DIM(q0, 0) != count) {
            PyErr_Format(PyExc_ValueError, "q0: expected (%ld, %u) or (%u,), one seed per target",
                         (long)count, n, n);
            Py_DECREF(q0);
            goto fail;
        }
        double *dst = (double *)PyArray_DATA(q);
        const double *src = (const double *)PyArray_DATA(q0);
        for (npy_intp i = 0; i < count; i++)
            memcpy(dst + (size_t)i * n, PyArray_NDIM(q0) == 2 ? src + (size_t)i * n : src,
                   sizeof(double) * n);
        Py_DECREF(q0);
    }
    if (threads <= 0) {
        long c = sysconf(_SC_NPROCESSORS_ONLN);
        threads = c > 0 ? (int)c : 1;
    }
    if (threads > 256) threads = 256;
    if ((npy_intp)threads * BATCH_GRAIN > count) threads = (int)((count + BATCH_GRAIN - 1) / BATCH_GRAIN);
    if (threads < 1) threads = 1;
    batch b;
    b.problem = &self->problem;
    b.s = &s;
    b.targets = (const double *)PyArray_DATA(targets);
    b.q = (double *)PyArray_DATA(q);
    b.ok = (npy_bool *)PyArray_DATA(ok);
    b.count = (size_t)count;
    b.workspace_size = marey_ik_workspace_size(&self->problem, &s.options);
    atomic_init(&b.next, 0);
    atomic_init(&b.failed, 0);
    Py_BEGIN_ALLOW_THREADS
    pthread_t tids[256];
    int started = 0;
    for (int t = 1; t < threads; t++) {
        if (pthread_create(&tids[started], NULL, batch_worker, &b) != 0) break;
        started++;
    }
    batch_worker(&b); /* this thread works too */
    for (int t = 0; t < started; t++) pthread_join(tids[t], NULL);
    Py_END_ALLOW_THREADS
    Py_DECREF(targets);
    targets = NULL;
    if (atomic_load(&b.failed)) {
        raise_marey((marey_result)atomic_load(&b.failed), NULL);
        goto fail;
    }
    return Py_BuildValue("(NN)", q, ok);
fail:
    Py_XDECREF(targets);
    Py_XDECREF(q);
    Py_XDECREF(ok);
    return NULL;
}

static PyObject *chain_trials(ChainObject *self, PyObject *args, PyObject *kw)
{
    static char *names[] = {"count", "seed", "position_only", "solver", "restarts", NULL};
    unsigned count = 1000;
    unsigned long long seed = 1;
    int position_only = 0, restarts = 0;
    const char *solver = "auto";
    if (!PyArg_ParseTupleAndKeywords(args, kw, "|IKpsi", names, &count, &seed, &position_only,
                                     &solver, &restarts))
        return NULL;
    solve_args s;
    if (!parse_solve_options(solver, 0, restarts, 0, 0, 0, position_only, &s)) return NULL;
    marey_ik_trials tr = {0};
    marey_error err = {0};
    marey_result r;
    Py_BEGIN_ALLOW_THREADS
    r = marey_ik_random_trials(&self->problem, count, seed, position_only != 0, &s.options, NULL, &tr,
                               &err);
    Py_END_ALLOW_THREADS
    if (r != MAREY_OK) return raise_marey(r, &err);
    return Py_BuildValue("{s:I,s:I,s:I,s:d,s:d,s:d,s:d,s:d}", "count", tr.count, "succeeded",
                         tr.succeeded, "converged", tr.converged, "success_rate", tr.success_rate,
                         "mean_us", tr.mean_us, "median_us", tr.median_us, "p99_us", tr.p99_us,
                         "mean_iterations", tr.mean_iterations);
}

static PyObject *chain_dof(ChainObject *self, void *closure)
{
    (void)closure;
    return PyLong_FromUnsignedLong(self->problem.joint_count);
}

static PyObject *chain_joint_names(ChainObject *self, void *closure)
{
    (void)closure;
    uint32_t n = self->problem.joint_count;
    PyObject *list = PyList_New(n);
    if (!list) return NULL;
    for (uint32_t i = 0; i < n; i++) {
        uint32_t j = self->problem.source ? self->problem.source[i] : i;
        PyObject *s = string_or_none(j < self->robot->joint_count ? self->robot->joints[j].name : NULL);
        if (!s) {
            Py_DECREF(list);
            return NULL;
        }
        PyList_SET_ITEM(list, i, s);
    }
    return list;
}

static PyObject *chain_limits(ChainObject *self, void *closure)
{
    (void)closure;
    uint32_t n = self->problem.joint_count;
    npy_intp dims[2] = {n, 2};
    PyObject *out = PyArray_SimpleNew(2, dims, NPY_FLOAT64);
    if (!out) return NULL;
    double *o = (double *)PyArray_DATA((PyArrayObject *)out);
    for (uint32_t i = 0; i < n; i++) {
        const marey_ik_joint *j = &self->problem.joints[i];
        o[2 * i] = j->bounded ? j->lower : -INFINITY;
        o[2 * i + 1] = j->bounded ? j->upper : INFINITY;
    }
    return out;
}

static PyMethodDef chain_methods[] = {
    {"from_urdf", (PyCFunction)(void (*)(void))chain_from_urdf, METH_VARARGS | METH_KEYWORDS | METH_CLASS,
     "Chain.from_urdf(path, base=None, tip=None) -> Chain\n\n"
     "The joints from link `base` (default: the root link) to link `tip` (default: the\n"
     "deepest leaf) of a URDF robot, one parameter per revolute, continuous or prismatic\n"
     "joint. Raises marey.Error subclasses naming the file and line."},
    {"fk", (PyCFunction)chain_fk, METH_O,
     "fk(q) -> ndarray\n\nThe tip's frame in the base's frame for joint values q (dof,): float64 (4, 4)."},
    {"jacobian", (PyCFunction)chain_jacobian, METH_O,
     "jacobian(q) -> ndarray\n\nThe geometric Jacobian at q: float64 (6, dof), position rows\n"
     "(z_i x (p - o_i), or z_i for prismatic joints) then orientation rows (z_i)."},
    {"solve", (PyCFunction)(void (*)(void))chain_solve, METH_VARARGS | METH_KEYWORDS,
     "solve(target, q0=None, solver='pinv', max_iterations=0, restarts=0,\n"
     "      tolerance_position=0.0, tolerance_orientation=0.0, seed=0, position_only=False)\n"
     "    -> (q, ok)\n\n"
     "Joint values that put the tip at `target` (a rigid 4x4 in the base's frame), from\n"
     "the seed q0 (default zeros, clamped into the limits). The solution honours the joint\n"
     "limits. ok: converged within the tolerances (0: 1e-6 m and rad) and within limits;\n"
     "q is the closest pose found either way. solver: auto (DLS with random restarts),\n"
     "pinv, dls, sdls, ccd, fabrik. Zero options take the library's defaults."},
    {"solve_many", (PyCFunction)(void (*)(void))chain_solve_many, METH_VARARGS | METH_KEYWORDS,
     "solve_many(targets, q0=None, solver='pinv', ..., threads=0) -> (q, ok)\n\n"
     "solve() for K targets (K, 4, 4) at once: q (K, dof), ok (K,) bool. q0 is None, one\n"
     "seed (dof,) or one per target (K, dof). Runs without the GIL on `threads` threads\n"
     "(0: one per CPU), each with its own workspace; results do not depend on threads."},
    {"trials", (PyCFunction)(void (*)(void))chain_trials, METH_VARARGS | METH_KEYWORDS,
     "trials(count=1000, seed=1, position_only=False, solver='auto', restarts=0) -> dict\n\n"
     "The library's random-target benchmark (marey_ik_random_trials, as marey-bench ik\n"
     "runs it): success rate and solve times in microseconds."},
    {NULL, NULL, 0, NULL}};

static PyGetSetDef chain_getset[] = {
    {"dof", (getter)chain_dof, NULL, "number of joint parameters", NULL},
    {"joint_names", (getter)chain_joint_names, NULL, "URDF names of the moving joints, base to tip", NULL},
    {"limits", (getter)chain_limits, NULL, "(dof, 2) float64 [lower, upper]; +-inf when unbounded", NULL},
    {NULL, NULL, NULL, NULL, NULL}};

static PyTypeObject ChainType = {
    PyVarObject_HEAD_INIT(NULL, 0).tp_name = "marey._marey.Chain",
    .tp_basicsize = sizeof(ChainObject),
    .tp_dealloc = (destructor)chain_dealloc,
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_BASETYPE,
    .tp_doc = "A kinematic chain of a URDF robot, for FK and IK (made by Chain.from_urdf).\n"
              "Methods other than solve_many use per-chain scratch: one thread at a time per chain.",
    .tp_methods = chain_methods,
    .tp_getset = chain_getset,
};

/* ---- math -------------------------------------------------------------------------------- */

static bool parse_order(const char *s, marey_euler_order *o)
{
    if (!marey_euler_order_parse(s, o)) {
        PyErr_Format(PyExc_ValueError, "order: expected one of the 12 orders (XYZ, ZYX, XYX, ...), got '%s'", s);
        return false;
    }
    return true;
}

/* A new float32 array shaped like `in` with its last dimension `last`. */
static PyArrayObject *like(PyArrayObject *in, npy_intp last, int extra_nd, npy_intp extra)
{
    npy_intp dims[NPY_MAXDIMS];
    int nd = PyArray_NDIM(in);
    for (int i = 0; i < nd - 1; i++) dims[i] = PyArray_DIM(in, i);
    dims[nd - 1] = last;
    if (extra_nd) dims[nd] = extra;
    return (PyArrayObject *)PyArray_SimpleNew(nd + extra_nd, dims, NPY_FLOAT32);
}

static PyObject *euler_to_quat(PyObject *self, PyObject *args, PyObject *kw)
{
    (void)self;
    static char *names[] = {"angles", "order", NULL};
    PyObject *obj;
    const char *order_s = "XYZ";
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O|s", names, &obj, &order_s)) return NULL;
    marey_euler_order order;
    if (!parse_order(order_s, &order)) return NULL;
    npy_intp tail[1] = {3};
    PyArrayObject *in = as_array(obj, NPY_FLOAT32, "angles", 1, NPY_MAXDIMS - 1, 1, tail);
    if (!in) return NULL;
    PyArrayObject *out = like(in, 4, 0, 0);
    if (out) {
        const float *a = PyArray_DATA(in);
        float *o = PyArray_DATA(out);
        for (npy_intp i = 0, n = PyArray_SIZE(in) / 3; i < n; i++) {
            marey_quat q = marey_euler_to_quat((marey_vec3){a[3 * i], a[3 * i + 1], a[3 * i + 2]}, order);
            memcpy(o + 4 * i, &q, sizeof q);
        }
    }
    Py_DECREF(in);
    return (PyObject *)out;
}

static PyObject *quat_to_euler(PyObject *self, PyObject *args, PyObject *kw)
{
    (void)self;
    static char *names[] = {"q", "order", NULL};
    PyObject *obj;
    const char *order_s = "XYZ";
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O|s", names, &obj, &order_s)) return NULL;
    marey_euler_order order;
    if (!parse_order(order_s, &order)) return NULL;
    npy_intp tail[1] = {4};
    PyArrayObject *in = as_array(obj, NPY_FLOAT32, "q", 1, NPY_MAXDIMS - 1, 1, tail);
    if (!in) return NULL;
    PyArrayObject *out = like(in, 3, 0, 0);
    if (out) {
        const float *a = PyArray_DATA(in);
        float *o = PyArray_DATA(out);
        for (npy_intp i = 0, n = PyArray_SIZE(in) / 4; i < n; i++) {
            marey_vec3 e;
            (void)marey_euler_from_quat((marey_quat){a[4 * i], a[4 * i + 1], a[4 * i + 2], a[4 * i + 3]},
                                        order, &e);
            o[3 * i] = e.x, o[3 * i + 1] = e.y, o[3 * i + 2] = e.z;
        }
    }
    Py_DECREF(in);
    return (PyObject *)out;
}

static PyObject *quat_to_matrix(PyObject *self, PyObject *obj)
{
    (void)self;
    npy_intp tail[1] = {4};
    PyArrayObject *in = as_array(obj, NPY_FLOAT32, "q", 1, NPY_MAXDIMS - 2, 1, tail);
    if (!in) return NULL;
    PyArrayObject *out = like(in, 3, 1, 3);
    if (out) {
        const float *a = PyArray_DATA(in);
        float *o = PyArray_DATA(out);
        for (npy_intp i = 0, n = PyArray_SIZE(in) / 4; i < n; i++) {
            marey_mat3 m = marey_quat_to_mat3((marey_quat){a[4 * i], a[4 * i + 1], a[4 * i + 2], a[4 * i + 3]});
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++) o[9 * i + 3 * r + c] = m.m[c * 3 + r];
        }
    }
    Py_DECREF(in);
    return (PyObject *)out;
}

static PyObject *quat_slerp(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *ao, *bo;
    double t;
    if (!PyArg_ParseTuple(args, "OOd", &ao, &bo, &t)) return NULL;
    npy_intp tail[1] = {4};
    PyArrayObject *a = as_array(ao, NPY_FLOAT32, "a", 1, NPY_MAXDIMS - 1, 1, tail);
    if (!a) return NULL;
    PyArrayObject *b = as_array(bo, NPY_FLOAT32, "b", 1, NPY_MAXDIMS - 1, 1, tail);
    if (!b) {
        Py_DECREF(a);
        return NULL;
    }
    PyArrayObject *out = NULL;
    if (!PyArray_SAMESHAPE(a, b)) {
        PyErr_SetString(PyExc_ValueError, "b: expected the shape of a");
    } else if ((out = like(a, 4, 0, 0))) {
        const float *x = PyArray_DATA(a), *y = PyArray_DATA(b);
        float *o = PyArray_DATA(out);
        for (npy_intp i = 0, n = PyArray_SIZE(a) / 4; i < n; i++) {
            marey_quat q = marey_quat_slerp((marey_quat){x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]},
                                            (marey_quat){y[4 * i], y[4 * i + 1], y[4 * i + 2], y[4 * i + 3]},
                                            (float)t);
            memcpy(o + 4 * i, &q, sizeof q);
        }
    }
    Py_DECREF(a);
    Py_DECREF(b);
    return (PyObject *)out;
}

/* ---- skinning ---------------------------------------------------------------------------- */

/* The output positions, a new reference: a new C-ordered (V, 3) float32 array for None, else
 * out_o, which must be a writeable (V, 3) float32 array (with whole-float row strides when
 * float_strides is set). NULL with the exception set. */
static PyArrayObject *out_positions(PyObject *out_o, npy_intp V, bool float_strides)
{
    if (out_o == Py_None) {
        npy_intp dims[2] = {V, 3};
        return (PyArrayObject *)PyArray_SimpleNew(2, dims, NPY_FLOAT32);
    }
    if (!PyArray_Check(out_o) || !PyArray_ISWRITEABLE((PyArrayObject *)out_o)) {
        PyErr_SetString(PyExc_ValueError, "out: expected a writeable (V, 3) float32 array");
        return NULL;
    }
    PyArrayObject *out = (PyArrayObject *)out_o;
    if (!check_rows(out, NPY_FLOAT32, 3, "out")) return NULL;
    if (PyArray_DIM(out, 0) != V || (float_strides && PyArray_STRIDE(out, 0) % 4)) {
        PyErr_SetString(PyExc_ValueError, "out: expected as many rows as positions");
        return NULL;
    }
    Py_INCREF(out);
    return out;
}

/* skin_order(joints, weights) -> (order, joints, weights): marey_skin_influences_sort_by_joint
 * on copies, then marey_skin_order_by_joints and the influences in that order. */
static PyObject *skin_order(PyObject *self, PyObject *args, PyObject *kw)
{
    (void)self;
    static char *names[] = {"joints", "weights", NULL};
    PyObject *joints_o, *weights_o;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OO", names, &joints_o, &weights_o)) return NULL;
    PyArrayObject *jnt = NULL, *wts = NULL, *js = NULL, *ws = NULL, *order = NULL, *jo = NULL, *wo = NULL;
    PyObject *result = NULL;
    npy_intp jt[1] = {-1};
    jnt = as_array(joints_o, NPY_UINT16, "joints", 2, 2, 1, jt);
    if (!jnt) goto done;
    wts = as_array(weights_o, NPY_FLOAT32, "weights", 2, 2, 1, jt);
    if (!wts) goto done;
    npy_intp V = PyArray_DIM(jnt, 0), K = PyArray_DIM(jnt, 1);
    if (PyArray_DIM(wts, 0) != V || PyArray_DIM(wts, 1) != K || K < 1 || K > MAREY_SKIN_MAX_INFLUENCES ||
        V > (npy_intp)UINT32_MAX) {
        PyErr_Format(PyExc_ValueError, "joints, weights: expected two (V, K) arrays of the same shape, 1 <= K <= %d",
                     MAREY_SKIN_MAX_INFLUENCES);
        goto done;
    }
    js = (PyArrayObject *)PyArray_NewCopy(jnt, NPY_CORDER);
    ws = (PyArrayObject *)PyArray_NewCopy(wts, NPY_CORDER);
    npy_intp dv[1] = {V}, dvk[2] = {V, K};
    order = (PyArrayObject *)PyArray_SimpleNew(1, dv, NPY_UINT32);
    jo = (PyArrayObject *)PyArray_SimpleNew(2, dvk, NPY_UINT16);
    wo = (PyArrayObject *)PyArray_SimpleNew(2, dvk, NPY_FLOAT32);
    if (!js || !ws || !order || !jo || !wo) goto done;
    marey_error err = {0};
    marey_result r = marey_skin_influences_sort_by_joint(PyArray_DATA(js), PyArray_DATA(ws), (uint32_t)V, (uint32_t)K);
    if (r == MAREY_OK)
        r = marey_skin_order_by_joints(PyArray_DATA(js), (uint32_t)V, (uint32_t)K, NULL, PyArray_DATA(order), &err);
    if (r == MAREY_OK)
        r = marey_skin_order_apply(PyArray_DATA(order), (uint32_t)V, PyArray_DATA(js), 0, 2 * (size_t)K,
                                   PyArray_DATA(jo), 0);
    if (r == MAREY_OK)
        r = marey_skin_order_apply(PyArray_DATA(order), (uint32_t)V, PyArray_DATA(ws), 0, 4 * (size_t)K,
                                   PyArray_DATA(wo), 0);
    if (r != MAREY_OK) {
        raise_marey(r, &err);
        goto done;
    }
    result = Py_BuildValue("(OOO)", order, jo, wo);
done:
    Py_XDECREF(jnt);
    Py_XDECREF(wts);
    Py_XDECREF(js);
    Py_XDECREF(ws);
    Py_XDECREF(order);
    Py_XDECREF(jo);
    Py_XDECREF(wo);
    return result;
}

static PyObject *skin(PyObject *self, PyObject *args, PyObject *kw)
{
    (void)self;
    static char *names[] = {"positions", "joints", "weights", "matrices", "out", "method", NULL};
    PyObject *pos_o, *joints_o, *weights_o, *mat_o, *out_o = Py_None;
    const char *method_s = "lbs";
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OOOO|Os", names, &pos_o, &joints_o, &weights_o, &mat_o,
                                     &out_o, &method_s))
        return NULL;
    marey_skinning_method method;
    if (!parse_skinning(method_s, &method)) return NULL;
    PyArrayObject *pos = NULL, *jnt = NULL, *wts = NULL, *mat = NULL, *out = NULL;
    PyObject *result = NULL;
    float *palette = NULL;
    marey_dualquat *dq = NULL;
    marey_mat3 *stretch = NULL;
    /* Vertex streams are used where they are when their rows are contiguous (any row
     * stride: a byte stride says it), else converted. */
    pos = (PyArrayObject *)PyArray_FROMANY(pos_o, NPY_FLOAT32, 2, 2, NPY_ARRAY_ALIGNED | NPY_ARRAY_FORCECAST);
    if (!pos || !check_rows(pos, NPY_FLOAT32, 3, "positions")) {
        if (!PyErr_Occurred() || PyErr_ExceptionMatches(PyExc_TypeError)) {
            PyErr_Clear();
            PyErr_SetString(PyExc_ValueError, "positions: expected a (V, 3) float32 array");
        } else if (!pos) {
            PyErr_Clear();
            PyErr_SetString(PyExc_ValueError, "positions: expected a (V, 3) float32 array");
        }
        goto done;
    }
    npy_intp V = PyArray_DIM(pos, 0);
    npy_intp jt[1] = {-1};
    jnt = as_array(joints_o, NPY_UINT16, "joints", 2, 2, 1, jt);
    if (!jnt) goto done;
    wts = as_array(weights_o, NPY_FLOAT32, "weights", 2, 2, 1, jt);
    if (!wts) goto done;
    npy_intp K = PyArray_DIM(jnt, 1);
    if (PyArray_DIM(jnt, 0) != V || PyArray_DIM(wts, 0) != V || PyArray_DIM(wts, 1) != K || K < 1 ||
        K > MAREY_SKIN_MAX_INFLUENCES) {
        PyErr_Format(PyExc_ValueError,
                     "joints, weights: expected (V, K) arrays with V = %ld (the positions) and 1 <= K <= %d",
                     (long)V, MAREY_SKIN_MAX_INFLUENCES);
        goto done;
    }
    npy_intp mt[2] = {4, 4};
    mat = as_array(mat_o, NPY_FLOAT32, "matrices", 3, 3, 2, mt);
    if (!mat) goto done;
    npy_intp J = PyArray_DIM(mat, 0);
    out = out_positions(out_o, V, false);
    if (!out) goto done;
    /* The palette in marey's column-major layout (the transpose of each numpy matrix). */
    palette = malloc(sizeof(marey_mat4) * (size_t)(J ? J : 1));
    if (!palette) {
        PyErr_NoMemory();
        goto done;
    }
    const float *m = PyArray_DATA(mat);
    for (npy_intp j = 0; j < J; j++)
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++) palette[16 * j + c * 4 + r] = m[16 * j + r * 4 + c];
    marey_skin_job job = {0};
    job.vertex_count = (uint32_t)V;
    job.influence_count = (uint32_t)K;
    job.joints = PyArray_DATA(jnt);
    job.weights = PyArray_DATA(wts);
    job.weight_format = MAREY_WEIGHTS_FLOAT32;
    job.joint_count = (uint32_t)J;
    job.matrices = (const marey_mat4 *)palette;
    if (method == MAREY_SKINNING_DQS) {
        dq = malloc(sizeof *dq * (size_t)(J ? J : 1));
        stretch = malloc(sizeof *stretch * (size_t)(J ? J : 1));
        if (!dq || !stretch) {
            PyErr_NoMemory();
            goto done;
        }
        bool stretched = marey_skin_dualquats_from_matrices(job.matrices, (uint32_t)J, dq, stretch);
        job.dualquats = dq;
        job.stretch = stretched ? stretch : NULL;
    }
    job.in_positions = PyArray_DATA(pos);
    job.in_position_stride = (size_t)PyArray_STRIDE(pos, 0);
    job.out_positions = PyArray_DATA(out);
    job.out_position_stride = (size_t)PyArray_STRIDE(out, 0);
    marey_error err = {0};
    marey_result r = marey_skin_validate(&job, method, true, &err);
    if (r != MAREY_OK) {
        raise_marey(r, &err);
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    marey_skin_run(&job, method, 0, job.vertex_count);
    Py_END_ALLOW_THREADS
    result = (PyObject *)out;
    Py_INCREF(result);
done:
    free(palette);
    free(dq);
    free(stretch);
    Py_XDECREF(pos);
    Py_XDECREF(jnt);
    Py_XDECREF(wts);
    Py_XDECREF(mat);
    Py_XDECREF(out);
    return result;
}

/* ---- curves ------------------------------------------------------------------------------ */

static bool parse_named(const char *s, const char *(*name_of)(int), int count, const char *arg, int *out)
{
    for (int i = 0; i < count; i++) {
        const char *n = name_of(i);
        if (n && !strcmp(n, s)) {
            *out = i;
            return true;
        }
    }
    PyErr_Format(PyExc_ValueError, "%s: unknown value '%s'", arg, s);
    return false;
}

static const char *interp_name(int i) { return marey_interp_name((marey_interp)i); }
static const char *extrap_name(int i) { return marey_extrap_name((marey_extrap)i); }
static const char *tangent_name(int i) { return marey_tangent_mode_name((marey_tangent_mode)i); }

/* times (K,), values (K,) or (K, dim): both as contiguous float32, with dim. */
static bool curve_keys(PyObject *to, PyObject *vo, PyArrayObject **times, PyArrayObject **values,
                       uint32_t *dim)
{
    *times = as_array(to, NPY_FLOAT32, "times", 1, 1, 0, NULL);
    if (!*times) return false;
    *values = as_array(vo, NPY_FLOAT32, "values", 1, 2, 0, NULL);
    if (!*values) {
        Py_CLEAR(*times);
        return false;
    }
    npy_intp k = PyArray_DIM(*times, 0);
    *dim = PyArray_NDIM(*values) == 2 ? (uint32_t)PyArray_DIM(*values, 1) : 1;
    if (k < 1 || PyArray_DIM(*values, 0) != k || *dim < 1) {
        PyErr_Format(PyExc_ValueError, "values: expected (%ld,) or (%ld, dim) values, one per key time",
                     (long)k, (long)k);
        Py_CLEAR(*times);
        Py_CLEAR(*values);
        return false;
    }
    return true;
}

static PyObject *curve_tangents(PyObject *self, PyObject *args, PyObject *kw)
{
    (void)self;
    static char *names[] = {"times", "values", "mode", "tension", "continuity", "bias", NULL};
    PyObject *to, *vo;
    const char *mode_s = "catmull-rom";
    marey_tangent_options opt;
    memset(&opt, 0, sizeof opt);
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OO|sfff", names, &to, &vo, &mode_s, &opt.tension,
                                     &opt.continuity, &opt.bias))
        return NULL;
    int mode;
    if (!parse_named(mode_s, tangent_name, MAREY_TANGENT_MODE_COUNT, "mode", &mode)) return NULL;
    opt.mode = (marey_tangent_mode)mode;
    PyArrayObject *times, *values;
    uint32_t dim;
    if (!curve_keys(to, vo, &times, &values, &dim)) return NULL;
    PyObject *in = PyArray_NewLikeArray(values, NPY_CORDER, NULL, 0);
    PyObject *out = PyArray_NewLikeArray(values, NPY_CORDER, NULL, 0);
    PyObject *result = NULL;
    if (in && out) {
        marey_error err = {0};
        marey_result r = marey_curve_auto_tangents(PyArray_DATA(times), PyArray_DATA(values),
                                                   (uint32_t)PyArray_DIM(times, 0), dim, &opt,
                                                   PyArray_DATA((PyArrayObject *)in),
                                                   PyArray_DATA((PyArrayObject *)out), &err);
        if (r != MAREY_OK)
            raise_marey(r, &err);
        else
            result = Py_BuildValue("(OO)", in, out);
    }
    Py_XDECREF(in);
    Py_XDECREF(out);
    Py_DECREF(times);
    Py_DECREF(values);
    return result;
}

static PyObject *curve_eval(PyObject *self, PyObject *args, PyObject *kw)
{
    (void)self;
    static char *names[] = {"times", "values", "t", "interp", "in_tangents", "out_tangents", "pre",
                            "post", "quat", "derivative", NULL};
    PyObject *to, *vo, *tq, *ino = Py_None, *outo = Py_None;
    const char *interp_s = "hermite", *pre_s = "constant", *post_s = "constant";
    int quat = 0, want_derivative = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OOO|sOOsspp", names, &to, &vo, &tq, &interp_s, &ino,
                                     &outo, &pre_s, &post_s, &quat, &want_derivative))
        return NULL;
    int interp, pre, post;
    if (!parse_named(interp_s, interp_name, MAREY_INTERP_COUNT, "interp", &interp) ||
        !parse_named(pre_s, extrap_name, MAREY_EXTRAP_COUNT, "pre", &pre) ||
        !parse_named(post_s, extrap_name, MAREY_EXTRAP_COUNT, "post", &post))
        return NULL;
    if (interp == MAREY_INTERP_BEZIER) {
        PyErr_SetString(PyExc_ValueError, "interp: 'bezier' needs handles, which curve_eval does not take");
        return NULL;
    }
    PyArrayObject *times = NULL, *values = NULL, *tin = NULL, *tout = NULL, *tt = NULL;
    PyObject *value = NULL, *deriv = NULL, *result = NULL;
    uint32_t dim;
    if (!curve_keys(to, vo, &times, &values, &dim)) return NULL;
    uint32_t K = (uint32_t)PyArray_DIM(times, 0);
    float *own = NULL;
    const float *in_t = NULL, *out_t = NULL;
    if (interp == MAREY_INTERP_HERMITE) {
        if ((ino == Py_None) != (outo == Py_None)) {
            PyErr_SetString(PyExc_ValueError, "in_tangents, out_tangents: give both or neither");
            goto done;
        }
        if (ino == Py_None) { /* Catmull-Rom, as marey_curve_auto_tangents makes them */
            own = malloc(sizeof(float) * 2 * K * dim);
            if (!own) {
                PyErr_NoMemory();
                goto done;
            }
            marey_error err = {0};
            marey_result r = marey_curve_auto_tangents(PyArray_DATA(times), PyArray_DATA(values), K,
                                                       dim, NULL, own, own + (size_t)K * dim, &err);
            if (r != MAREY_OK) {
                raise_marey(r, &err);
                goto done;
            }
            in_t = own, out_t = own + (size_t)K * dim;
        } else {
            tin = as_array(ino, NPY_FLOAT32, "in_tangents", 1, 2, 0, NULL);
            if (!tin) goto done;
            tout = as_array(outo, NPY_FLOAT32, "out_tangents", 1, 2, 0, NULL);
            if (!tout) goto done;
            if (PyArray_SIZE(tin) != (npy_intp)K * dim || PyArray_SIZE(tout) != (npy_intp)K * dim) {
                PyErr_SetString(PyExc_ValueError, "in_tangents, out_tangents: expected the shape of values");
                goto done;
            }
            in_t = PyArray_DATA(tin), out_t = PyArray_DATA(tout);
        }
    }
    marey_curve c;
    memset(&c, 0, sizeof c);
    c.type = quat ? MAREY_CURVE_QUAT : MAREY_CURVE_SCALAR;
    c.dim = dim;
    c.key_count = K;
    c.times = PyArray_DATA(times);
    c.values = PyArray_DATA(values);
    c.in_tangents = in_t;
    c.out_tangents = out_t;
    c.interp = (marey_interp)interp;
    c.pre = (marey_extrap)pre;
    c.post = (marey_extrap)post;
    marey_error err = {0};
    marey_result r = marey_curve_validate(&c, &err);
    if (r != MAREY_OK) {
        raise_marey(r, &err);
        goto done;
    }
    tt = (PyArrayObject *)PyArray_FROMANY(tq, NPY_FLOAT32, 0, 1, NPY_ARRAY_CARRAY_RO | NPY_ARRAY_FORCECAST);
    if (!tt) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "t: expected a number or a 1-D array of seconds");
        goto done;
    }
    npy_intp n = PyArray_NDIM(tt) ? PyArray_DIM(tt, 0) : 1;
    npy_intp dims[2] = {n, dim};
    /* Scalar curves of dim 1 give (T,), others (T, dim); a scalar t drops the T. */
    int nd = PyArray_NDIM(tt) ? (PyArray_NDIM(values) == 2 ? 2 : 1) : (PyArray_NDIM(values) == 2 ? 1 : 0);
    npy_intp *shape = PyArray_NDIM(tt) ? dims : dims + 1;
    value = PyArray_SimpleNew(nd, shape, NPY_FLOAT32);
    if (want_derivative) deriv = PyArray_SimpleNew(nd, shape, NPY_FLOAT32);
    if (!value || (want_derivative && !deriv)) goto done;
    const float *tv = PyArray_DATA(tt);
    float *vo_ = PyArray_DATA((PyArrayObject *)value);
    float *dv = deriv ? PyArray_DATA((PyArrayObject *)deriv) : NULL;
    marey_curve_cursor cursor = {0};
    for (npy_intp i = 0; i < n; i++)
        marey_curve_eval(&c, tv[i], &cursor, vo_ + (size_t)i * dim, dv ? dv + (size_t)i * dim : NULL);
    if (want_derivative)
        result = Py_BuildValue("(OO)", value, deriv);
    else {
        result = value;
        Py_INCREF(result);
    }
done:
    free(own);
    Py_XDECREF(times);
    Py_XDECREF(values);
    Py_XDECREF(tin);
    Py_XDECREF(tout);
    Py_XDECREF(tt);
    Py_XDECREF(value);
    Py_XDECREF(deriv);
    return result;
}

/* ---- deformers --------------------------------------------------------------------------- */

static bool vec3_arg(PyObject *o, const char *name, marey_vec3 *v)
{
    if (!o || o == Py_None) return true;
    PyArrayObject *a = (PyArrayObject *)PyArray_FROMANY(o, NPY_FLOAT32, 1, 1, NPY_ARRAY_CARRAY_RO | NPY_ARRAY_FORCECAST);
    if (!a || PyArray_DIM(a, 0) != 3) {
        Py_XDECREF(a);
        PyErr_Clear();
        PyErr_Format(PyExc_ValueError, "%s: expected 3 numbers", name);
        return false;
    }
    const float *f = PyArray_DATA(a);
    *v = (marey_vec3){f[0], f[1], f[2]};
    Py_DECREF(a);
    return true;
}

/* Runs one deformer over positions (V, 3) float32 into out (None: a new array); returns the
   output array, or NULL with the exception set. */
static PyObject *deform_positions(const marey_deformer *d, PyObject *po, PyObject *out_o)
{
    PyArrayObject *pos = (PyArrayObject *)PyArray_FROMANY(po, NPY_FLOAT32, 2, 2, NPY_ARRAY_ALIGNED | NPY_ARRAY_FORCECAST);
    if (!pos) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "positions: expected a (V, 3) float32 array");
        return NULL;
    }
    PyArrayObject *out = NULL;
    PyObject *result = NULL;
    if (!check_rows(pos, NPY_FLOAT32, 3, "positions") || PyArray_STRIDE(pos, 0) % 4) goto done;
    out = out_positions(out_o, PyArray_DIM(pos, 0), true);
    if (!out) goto done;
    marey_deform_vertices v;
    memset(&v, 0, sizeof v);
    v.count = (size_t)PyArray_DIM(pos, 0);
    v.positions_in = PyArray_DATA(pos);
    v.positions_in_stride = (size_t)PyArray_STRIDE(pos, 0);
    v.positions_out = PyArray_DATA(out);
    v.positions_out_stride = (size_t)PyArray_STRIDE(out, 0);
    marey_error err = {0};
    marey_result r;
    Py_BEGIN_ALLOW_THREADS
    r = marey_deform_apply(d, 1, &v, 0, v.count, &err);
    Py_END_ALLOW_THREADS
    if (r != MAREY_OK) {
        raise_marey(r, &err);
        goto done;
    }
    result = (PyObject *)out;
    Py_INCREF(result);
done:
    Py_XDECREF(pos);
    Py_XDECREF(out);
    return result;
}


static const char *deformer_name(int i) { return marey_deformer_type_name((marey_deformer_type)i); }

static PyObject *deform(PyObject *self, PyObject *args, PyObject *kw)
{
    (void)self;
    static char *names[] = {"positions", "kind", "amount", "center", "axis", "ref", "z0", "z1",
                            "curvature", "radius", "envelope", "out", NULL};
    PyObject *po, *center = NULL, *axis = NULL, *ref = NULL, *out_o = Py_None;
    const char *kind;
    double amount = NAN, z0 = NAN, z1 = NAN, curvature = NAN, radius = NAN, envelope = NAN;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "Os|$dOOOdddddO", names, &po, &kind, &amount, &center,
                                     &axis, &ref, &z0, &z1, &curvature, &radius, &envelope, &out_o))
        return NULL;
    int type;
    if (!parse_named(kind, deformer_name, MAREY_DEFORMER_TYPE_COUNT, "kind", &type)) return NULL;
    if (type == MAREY_DEFORMER_FFD) {
        PyErr_SetString(PyExc_ValueError, "kind: 'ffd' needs a lattice, which deform does not take");
        return NULL;
    }
    marey_deformer d = marey_deformer_default((marey_deformer_type)type);
    if (!isnan(amount)) d.amount = (float)amount;
    if (!isnan(z0)) d.z0 = (float)z0;
    if (!isnan(z1)) d.z1 = (float)z1;
    if (!isnan(curvature)) d.curvature = (float)curvature;
    if (!isnan(radius)) d.radius = (float)radius;
    if (!isnan(envelope)) d.envelope = (float)envelope;
    if (!vec3_arg(center, "center", &d.center) || !vec3_arg(axis, "axis", &d.axis) ||
        !vec3_arg(ref, "ref", &d.ref))
        return NULL;
    return deform_positions(&d, po, out_o);
}

/* ---- automatic weights ------------------------------------------------------------------- */

static PyObject *weights(PyObject *self, PyObject *args, PyObject *kw)
{
    (void)self;
    static char *names[] = {"positions", "triangles", "bones", "joints", "method", "max_influences",
                            "falloff", "prune", "threads", NULL};
    PyObject *po, *io, *bo, *jo = Py_None;
    const char *method_s = "heat";
    unsigned max_influences = 4, threads = 0;
    float falloff = 0, prune = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "OOO|OsIffI", names, &po, &io, &bo, &jo, &method_s,
                                     &max_influences, &falloff, &prune, &threads))
        return NULL;
    marey_weights_options opt;
    memset(&opt, 0, sizeof opt);
    if (!marey_weights_method_parse(method_s, &opt.method)) {
        PyErr_Format(PyExc_ValueError, "method: expected euclid, heat or geodesic, got '%s'", method_s);
        return NULL;
    }
    if (max_influences < 1 || max_influences > MAREY_WEIGHTS_MAX_INFLUENCES) {
        PyErr_Format(PyExc_ValueError, "max_influences: expected 1 to %d", MAREY_WEIGHTS_MAX_INFLUENCES);
        return NULL;
    }
    opt.max_influences = max_influences;
    opt.falloff = falloff;
    opt.prune = prune;
    opt.thread_count = threads ? threads : (uint32_t)(sysconf(_SC_NPROCESSORS_ONLN) > 0 ? sysconf(_SC_NPROCESSORS_ONLN) : 1);
    npy_intp t3[1] = {3}, t23[2] = {2, 3};
    PyArrayObject *pos = NULL, *tri = NULL, *bon = NULL, *jnt = NULL;
    PyObject *oj = NULL, *ow = NULL, *result = NULL;
    marey_bone *bones = NULL;
    pos = as_array(po, NPY_FLOAT32, "positions", 2, 2, 1, t3);
    if (!pos) goto done;
    tri = as_array(io, NPY_UINT32, "triangles", 2, 2, 1, t3);
    if (!tri) goto done;
    bon = as_array(bo, NPY_FLOAT32, "bones", 3, 3, 2, t23);
    if (!bon) goto done;
    npy_intp B = PyArray_DIM(bon, 0), V = PyArray_DIM(pos, 0);
    if (jo != Py_None) {
        jnt = as_array(jo, NPY_UINT32, "joints", 1, 1, 0, NULL);
        if (!jnt) goto done;
        if (PyArray_DIM(jnt, 0) != B) {
            PyErr_SetString(PyExc_ValueError, "joints: expected one joint index per bone");
            goto done;
        }
    }
    bones = malloc(sizeof *bones * (size_t)(B ? B : 1));
    if (!bones) {
        PyErr_NoMemory();
        goto done;
    }
    const float *bf = PyArray_DATA(bon);
    for (npy_intp b = 0; b < B; b++) {
        bones[b].head = (marey_vec3){bf[6 * b], bf[6 * b + 1], bf[6 * b + 2]};
        bones[b].tail = (marey_vec3){bf[6 * b + 3], bf[6 * b + 4], bf[6 * b + 5]};
        bones[b].joint = jnt ? ((const uint32_t *)PyArray_DATA(jnt))[b] : (uint32_t)b;
    }
    npy_intp dims[2] = {V, max_influences};
    oj = PyArray_SimpleNew(2, dims, NPY_UINT16);
    ow = PyArray_SimpleNew(2, dims, NPY_FLOAT32);
    if (!oj || !ow) goto done;
    marey_weights_mesh mesh = {(uint32_t)V, PyArray_DATA(pos), (uint32_t)PyArray_DIM(tri, 0), PyArray_DATA(tri)};
    marey_error err = {0};
    marey_result r;
    Py_BEGIN_ALLOW_THREADS
    r = marey_weights_compute(&mesh, bones, (uint32_t)B, &opt, PyArray_DATA((PyArrayObject *)oj),
                              PyArray_DATA((PyArrayObject *)ow), NULL, &err);
    Py_END_ALLOW_THREADS
    if (r != MAREY_OK) {
        raise_marey(r, &err);
        goto done;
    }
    result = Py_BuildValue("(OO)", oj, ow);
done:
    free(bones);
    Py_XDECREF(pos);
    Py_XDECREF(tri);
    Py_XDECREF(bon);
    Py_XDECREF(jnt);
    Py_XDECREF(oj);
    Py_XDECREF(ow);
    return result;
}

/* ---- rendering (when built with marey-render) -------------------------------------------- */

#ifdef MAREY_PY_RENDER
/* Poses at times[0..n) drawn into one picture, older ones fainter (n > 1, as on Marey's
 * plates), each moved by spread · t; the camera frames them all. */
static PyObject *render_poses(AssetObject *ao, const marey_clip *clip, const double *times, int n,
                              marey_vec3 spread, unsigned width, unsigned height, const char *style_s,
                              double azimuth, double elevation, int skeleton)
{
    if (width < 1 || height < 1 || width > 8192 || height > 8192) {
        PyErr_SetString(PyExc_ValueError, "size: expected (width, height), each 1 to 8192");
        return NULL;
    }
    marey_frame_settings fs;
    memset(&fs, 0, sizeof fs);
    if (!marey_render_style_parse(style_s, &fs.style)) {
        PyErr_Format(PyExc_ValueError, "style: unknown style '%s'", style_s);
        return NULL;
    }
    char spec[16];
    if (clip)
        snprintf(spec, sizeof spec, "%d", (int)(clip - ao->asset->clips));
    else
        snprintf(spec, sizeof spec, "none");
    npy_intp dims[3] = {height, width, 4};
    PyObject *rgba = PyArray_SimpleNew(3, dims, NPY_UINT8);
    if (!rgba) return NULL;
    uint8_t *px = PyArray_DATA((PyArrayObject *)rgba);
    marey_error err = {0};
    marey_result r;
    Py_BEGIN_ALLOW_THREADS
    marey_render_options ro;
    memset(&ro, 0, sizeof ro);
    ro.width = width;
    ro.height = height;
    marey_renderer *rd = NULL;
    marey_view v;
    memset(&v, 0, sizeof v);
    bool view_open = false;
    r = marey_renderer_create(&ro, &rd, &err);
    if (r == MAREY_OK) {
        r = marey_view_open(&v, ao->asset, spec, MAREY_VIEW_SKIN_LBS, &err);
        view_open = r == MAREY_OK;
    }
    marey_vec3 lo = {FLT_MAX, FLT_MAX, FLT_MAX}, hi = {-FLT_MAX, -FLT_MAX, -FLT_MAX};
    for (int i = 0; r == MAREY_OK && i < n; i++) {
        v.offset = marey_vec3_scale(spread, (float)times[i]);
        r = marey_view_pose(&v, (float)times[i], &err);
        if (r == MAREY_OK) marey_view_extend_bounds(&v, &lo, &hi);
    }
    if (r == MAREY_OK) {
        marey_camera cam = marey_camera_frame_box(lo, hi, (float)width / (float)height,
                                                  (float)(azimuth * M_PI / 180), (float)(elevation * M_PI / 180), 0.08f);
        fs.ground_height = lo.y;
        r = marey_render_begin(rd, &cam, &fs, &err);
        for (int i = 0; r == MAREY_OK && i < n; i++) {
            v.offset = marey_vec3_scale(spread, (float)times[i]);
            r = marey_view_pose(&v, (float)times[i], &err);
            float opacity = n > 1 ? 0.22f + 0.78f * (float)i / (float)(n - 1) : 1.0f;
            if (r == MAREY_OK) r = marey_view_draw(&v, rd, opacity, NULL, i == n - 1, &err);
            if (r == MAREY_OK && (skeleton || !v.draw_count)) r = marey_view_draw_skeleton(&v, rd, opacity, &err);
        }
        if (r == MAREY_OK) r = marey_render_end(rd, px, &err);
    }
    if (view_open) marey_view_close(&v);
    marey_renderer_destroy(rd);
    Py_END_ALLOW_THREADS
    if (r != MAREY_OK) {
        Py_DECREF(rgba);
        return raise_marey(r, &err);
    }
    /* The RGB channels: a view of the RGBA pixels (rows top to bottom), no copy. */
    PyObject *three = PyLong_FromLong(3);
    PyObject *slice = three ? PySlice_New(NULL, three, NULL) : NULL;
    Py_XDECREF(three);
    PyObject *key = slice ? Py_BuildValue("(ON)", Py_Ellipsis, slice) : NULL;
    PyObject *out = key ? PyObject_GetItem(rgba, key) : NULL;
    Py_XDECREF(key);
    Py_DECREF(rgba);
    return out;
}

static PyObject *render(PyObject *self, PyObject *args, PyObject *kw)
{
    (void)self;
    static char *names[] = {"asset", "clip", "t", "size", "style", "azimuth", "elevation", "skeleton", NULL};
    PyObject *asset_obj, *clip_obj = NULL;
    double t = 0, azimuth = 30, elevation = 15;
    unsigned width = 640, height = 480;
    const char *style_s = "shaded";
    int skeleton = 0;
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O!|Od(II)sddp", names, &AssetType, &asset_obj, &clip_obj,
                                     &t, &width, &height, &style_s, &azimuth, &elevation, &skeleton))
        return NULL;
    AssetObject *ao = (AssetObject *)asset_obj;
    const marey_clip *clip;
    if (!resolve_clip(ao->asset, clip_obj, &clip)) return NULL;
    return render_poses(ao, clip, &t, 1, (marey_vec3){0, 0, 0}, width, height, style_s, azimuth,
                        elevation, skeleton);
}

static PyObject *render_chrono(PyObject *self, PyObject *args, PyObject *kw)
{
    (void)self;
    static char *names[] = {"asset", "clip", "count", "t0", "t1", "spread", "size", "style", "azimuth",
                            "elevation", "skeleton", NULL};
    PyObject *asset_obj, *clip_obj = NULL, *spread_o = NULL, *t1_o = Py_None;
    double t0 = 0, azimuth = 30, elevation = 15;
    int count = 6, skeleton = 0;
    unsigned width = 960, height = 360;
    const char *style_s = "shaded";
    if (!PyArg_ParseTupleAndKeywords(args, kw, "O!|OidOO(II)sddp", names, &AssetType, &asset_obj, &clip_obj,
                                     &count, &t0, &t1_o, &spread_o, &width, &height, &style_s, &azimuth,
                                     &elevation, &skeleton))
        return NULL;
    if (count < 1 || count > 256) {
        PyErr_SetString(PyExc_ValueError, "count: expected 1 to 256 poses");
        return NULL;
    }
    AssetObject *ao = (AssetObject *)asset_obj;
    const marey_clip *clip;
    if (!resolve_clip(ao->asset, clip_obj, &clip)) return NULL;
    double t1 = clip ? clip->duration : 0;
    if (t1_o != Py_None) {
        t1 = PyFloat_AsDouble(t1_o);
        if (t1 == -1 && PyErr_Occurred()) {
            PyErr_Clear();
            PyErr_SetString(PyExc_ValueError, "t1: expected a number of seconds or None");
            return NULL;
        }
    }
    marey_vec3 spread = {0, 0, 0};
    if (!vec3_arg(spread_o, "spread", &spread)) return NULL;
    double times[256];
    for (int i = 0; i < count; i++) times[i] = count > 1 ? t0 + (t1 - t0) * i / (count - 1) : t0;
    return render_poses(ao, clip, times, count, spread, width, height, style_s, azimuth, elevation,
                        skeleton);
}
#endif

/* ---- FFD lattices ------------------------------------------------------------------------ */

/* The lattice over the box [lo, hi] with `points` control points per axis; control (its
 * point_count) is filled with the rest positions. */
static bool lattice_box(PyObject *lo_o, PyObject *hi_o, const uint32_t points[3], const char *basis_s,
                        PyObject *degree_o, const char *outside_s, marey_lattice *L, marey_vec3 *control,
                        size_t capacity)
{
    memset(L, 0, sizeof *L);
    marey_vec3 lo = {0, 0, 0}, hi = {1, 1, 1}, deg = {0, 0, 0};
    if (!vec3_arg(lo_o, "box_min", &lo) || !vec3_arg(hi_o, "box_max", &hi) || !vec3_arg(degree_o, "degree", &deg))
        return false;
    if (!strcmp(basis_s, "bernstein")) L->basis = MAREY_LATTICE_BERNSTEIN;
    else if (!strcmp(basis_s, "bspline")) L->basis = MAREY_LATTICE_BSPLINE;
    else {
        PyErr_Format(PyExc_ValueError, "basis: expected 'bernstein' or 'bspline', got '%s'", basis_s);
        return false;
    }
    if (!strcmp(outside_s, "keep")) L->outside = MAREY_LATTICE_OUTSIDE_KEEP;
    else if (!strcmp(outside_s, "extrapolate")) L->outside = MAREY_LATTICE_OUTSIDE_EXTRAPOLATE;
    else {
        PyErr_Format(PyExc_ValueError, "outside: expected 'keep' or 'extrapolate', got '%s'", outside_s);
        return false;
    }
    L->degree[0] = (uint32_t)deg.x, L->degree[1] = (uint32_t)deg.y, L->degree[2] = (uint32_t)deg.z;
    uint32_t div[3] = {points[0] - 1, points[1] - 1, points[2] - 1};
    marey_error err = {0};
    marey_result r = marey_lattice_init_box(L, lo, hi, div, control, capacity, &err);
    if (r != MAREY_OK) {
        raise_marey(r, &err);
        return false;
    }
    return true;
}

static bool lattice_points(PyObject *o, uint32_t points[3])
{
    npy_intp n[3];
    if (!PyArg_ParseTuple(o, "nnn", &n[0], &n[1], &n[2])) {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, "divisions: expected three integers");
        return false;
    }
    for (int a = 0; a < 3; a++) {
        if (n[a] < 1 || n[a] >= MAREY_LATTICE_MAX_POINTS) {
            PyErr_Format(PyExc_ValueError, "divisions: each 1 to %d", MAREY_LATTICE_MAX_POINTS - 1);
            return false;
        }
        points[a] = (uint32_t)n[a] + 1;
    }
    return true;
}

/* _lattice_rest(box_min, box_max, divisions, basis, degree) -> (nk, nj, ni, 3) rest points. */
static PyObject *lattice_rest(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *lo, *hi, *div, *degree;
    const char *basis;
    if (!PyArg_ParseTuple(args, "OOOsO", &lo, &hi, &div, &basis, &degree)) return NULL;
    uint32_t pts[3];
    if (!lattice_points(div, pts)) return NULL;
    npy_intp dims[4] = {pts[2], pts[1], pts[0], 3};
    PyObject *out = PyArray_SimpleNew(4, dims, NPY_FLOAT32);
    if (!out) return NULL;
    marey_lattice L;
    if (!lattice_box(lo, hi, pts, basis, degree, "keep", &L, PyArray_DATA((PyArrayObject *)out),
                     (size_t)pts[0] * pts[1] * pts[2])) {
        Py_DECREF(out);
        return NULL;
    }
    return out;
}

/* _ffd(positions, control (nk, nj, ni, 3), box_min, box_max, basis, degree, outside, out). */
static PyObject *ffd(PyObject *self, PyObject *args)
{
    (void)self;
    PyObject *po, *co, *lo, *hi, *degree, *out_o;
    const char *basis, *outside;
    if (!PyArg_ParseTuple(args, "OOOOsOsO", &po, &co, &lo, &hi, &basis, &degree, &outside, &out_o))
        return NULL;
    npy_intp t3[1] = {3};
    PyArrayObject *ctrl = as_array(co, NPY_FLOAT32, "control", 4, 4, 1, t3);
    if (!ctrl) return NULL;
    uint32_t pts[3] = {(uint32_t)PyArray_DIM(ctrl, 2), (uint32_t)PyArray_DIM(ctrl, 1), (uint32_t)PyArray_DIM(ctrl, 0)};
    PyObject *result = NULL;
    marey_vec3 *rest = NULL;
    for (int a = 0; a < 3; a++)
        if (pts[a] < 2 || pts[a] > MAREY_LATTICE_MAX_POINTS) {
            PyErr_Format(PyExc_ValueError, "control: expected 2 to %d points per axis", MAREY_LATTICE_MAX_POINTS);
            goto done;
        }
    size_t np_ = (size_t)pts[0] * pts[1] * pts[2];
    rest = malloc(sizeof *rest * np_);
    if (!rest) {
        PyErr_NoMemory();
        goto done;
    }
    marey_lattice L;
    if (!lattice_box(lo, hi, pts, basis, degree, outside, &L, rest, np_)) goto done;
    L.control = PyArray_DATA(ctrl);
    marey_deformer d = marey_deformer_default(MAREY_DEFORMER_FFD);
    d.lattice = &L;
    result = deform_positions(&d, po, out_o);
done:
    free(rest);
    Py_XDECREF(ctrl);
    return result;
}

static PyObject *simd_level(PyObject *self, PyObject *unused)
{
    (void)self;
    (void)unused;
    return PyUnicode_FromString(marey_simd_level_name(marey_get_simd_level()));
}

static PyObject *version(PyObject *self, PyObject *unused)
{
    (void)self;
    (void)unused;
    return PyUnicode_FromString(marey_version_string());
}

static PyMethodDef module_methods[] = {
    {"_set_error_classes", set_error_classes, METH_VARARGS, NULL},
    {"_load", load, METH_VARARGS, "_load(path, cls) -> Asset"},
    {"euler_to_quat", (PyCFunction)(void (*)(void))euler_to_quat, METH_VARARGS | METH_KEYWORDS,
     "euler_to_quat(angles, order='XYZ') -> ndarray\n\nQuaternions {x, y, z, w} (..., 4) of Euler angles (..., 3) in radians,\n"
     "intrinsic order (marey/math.h)."},
    {"quat_to_euler", (PyCFunction)(void (*)(void))quat_to_euler, METH_VARARGS | METH_KEYWORDS,
     "quat_to_euler(q, order='XYZ') -> ndarray\n\nEuler angles (..., 3) of unit quaternions (..., 4)."},
    {"quat_to_matrix", quat_to_matrix, METH_O,
     "quat_to_matrix(q) -> ndarray\n\nRotation matrices (..., 3, 3) of unit quaternions (..., 4), acting on column vectors."},
    {"quat_slerp", quat_slerp, METH_VARARGS,
     "quat_slerp(a, b, t) -> ndarray\n\nShortest-arc spherical interpolation of quaternions (..., 4)."},
    {"skin_order", (PyCFunction)(void (*)(void))skin_order, METH_VARARGS | METH_KEYWORDS,
     "skin_order(joints, weights) -> (order, joints, weights)\n\n"
     "A vertex order that groups vertices with the same joints, so that the SIMD kernels blend\n"
     "whole blocks by broadcast (about twice as fast; docs/skinning.md): each vertex's\n"
     "influences sorted by joint, then the vertices sorted by their joint tuple, stably.\n"
     "joints (V, K) uint16, weights (V, K) float32. Returns order (V,) uint32, with\n"
     "order[i] the old index of new vertex i, and the influences in the new order. Apply it\n"
     "to every vertex array (positions[order], ...) and remap indices with the inverse\n"
     "(np.argsort(order)[indices])."},
    {"skin", (PyCFunction)(void (*)(void))skin, METH_VARARGS | METH_KEYWORDS,
     "skin(positions, joints, weights, matrices, out=None, method='lbs') -> ndarray\n\n"
     "Skins V vertices: positions (V, 3) float32, joints (V, K) uint16 palette indices,\n"
     "weights (V, K) float32, matrices (J, 4, 4) float32 skinning matrices (row-major,\n"
     "M @ [x, y, z, 1]). Writes `out` (V, 3) in place when given (it may be `positions`),\n"
     "rows read and written where they are (any row stride). method: 'lbs' or 'dqs'."},
    {"curve_tangents", (PyCFunction)(void (*)(void))curve_tangents, METH_VARARGS | METH_KEYWORDS,
     "curve_tangents(times, values, mode='catmull-rom', tension=0, continuity=0, bias=0)\n"
     "    -> (in_tangents, out_tangents)\n\n"
     "Automatic Hermite tangents (per second) of keys: times (K,), values (K,) or (K, dim).\n"
     "mode: catmull-rom, cardinal, tcb, monotone, flat (docs/curves.md)."},
    {"curve_eval", (PyCFunction)(void (*)(void))curve_eval, METH_VARARGS | METH_KEYWORDS,
     "curve_eval(times, values, t, interp='hermite', in_tangents=None, out_tangents=None,\n"
     "           pre='constant', post='constant', quat=False, derivative=False)\n\n"
     "Evaluates a keyframe curve at t (a number or a 1-D array): values shaped like one key\n"
     "(times the number of t), and with derivative=True also d(value)/dt per second.\n"
     "interp: step, linear, hermite (tangents default to Catmull-Rom), squad (quat=True).\n"
     "pre/post: constant, linear, cycle, cycle-offset, pingpong."},
    {"deform", (PyCFunction)(void (*)(void))deform, METH_VARARGS | METH_KEYWORDS,
     "deform(positions, kind, *, amount=..., center=(0,0,0), axis=(0,0,1), ref=None, z0=0, z1=1,\n"
     "       curvature=0, radius=1, envelope=1, out=None) -> ndarray\n\n"
     "One deformer over (V, 3) float32 positions: kind twist, vortex, bend, taper or squash\n"
     "(marey/deform.h; unset parameters keep marey_deformer_default's values). Writes `out`\n"
     "in place when given (it may be `positions`); any row stride."},
    {"weights", (PyCFunction)(void (*)(void))weights, METH_VARARGS | METH_KEYWORDS,
     "weights(positions, triangles, bones, joints=None, method='heat', max_influences=4,\n"
     "        falloff=0, prune=0, threads=0) -> (joints, weights)\n\n"
     "Automatic skin weights (marey/weights.h) of a triangle mesh: positions (V, 3),\n"
     "triangles (F, 3), bones (B, 2, 3) head and tail points, joints (B,) the index written\n"
     "for each bone (default 0..B-1). method: euclid, heat (bone heat, built-in solver) or\n"
     "geodesic. Returns (V, k) uint16 joints and float32 weights. Runs without the GIL."},
#ifdef MAREY_PY_RENDER
    {"render", (PyCFunction)(void (*)(void))render, METH_VARARGS | METH_KEYWORDS,
     "render(asset, clip=0, t=0.0, size=(640, 480), style='shaded', azimuth=30, elevation=15,\n"
     "       skeleton=False) -> ndarray\n\n"
     "The asset posed at time t of `clip` and drawn headless (EGL, OpenGL ES 3) as `marey\n"
     "render` draws it, framed from azimuth/elevation degrees: an (h, w, 3) uint8 image,\n"
     "rows top to bottom. Raises NoDeviceError when no EGL device can be opened."},
    {"render_chrono", (PyCFunction)(void (*)(void))render_chrono, METH_VARARGS | METH_KEYWORDS,
     "render_chrono(asset, clip=0, count=6, t0=0.0, t1=None, spread=(0, 0, 0), size=(960, 360),\n"
     "              style='shaded', azimuth=30, elevation=15, skeleton=False) -> ndarray\n\n"
     "A chronophotograph: `count` poses evenly spaced over [t0, t1] (t1 None: the clip's\n"
     "duration) in one picture, older ones fainter, each moved by spread * t (units per\n"
     "second, to lay a walk cycle out across the plate): an (h, w, 3) uint8 image."},
#endif
    {"_lattice_rest", lattice_rest, METH_VARARGS, NULL},
    {"_ffd", ffd, METH_VARARGS, NULL},
    {"simd_level", simd_level, METH_NOARGS, "simd_level() -> str\n\nThe SIMD level the kernels run at."},
    {"version", version, METH_NOARGS, "version() -> str\n\nThe library's version."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_marey",
                                    "The C extension behind the marey package.", -1, module_methods,
                                    NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__marey(void)
{
    import_array();
    if (PyType_Ready(&AssetType) < 0 || PyType_Ready(&ChainType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (!m) return NULL;
    Py_INCREF(&AssetType);
    Py_INCREF(&ChainType);
    if (PyModule_AddObject(m, "Asset", (PyObject *)&AssetType) < 0 ||
        PyModule_AddObject(m, "Chain", (PyObject *)&ChainType) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
