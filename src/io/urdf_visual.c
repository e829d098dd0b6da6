/* A URDF robot as an asset: the link skeleton, then each visual's geometry merged in
 * (generated box, cylinder and sphere meshes, or the OBJ, STL and glTF files it names,
 * found through the package path). marey/urdf.h describes the result. */
#include "marey/gltf.h"
#include "marey/obj.h"
#include "marey/stl.h"
#include "marey/urdf.h"
#include "services.h"

#include <math.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#define DEFAULT_MEMORY_LIMIT ((size_t)256 << 20)
#define PATH_LEN 4096
#define SIDES 32 /* cylinder sides and sphere segments: smooth at a robot's usual size */
#define RINGS 16 /* sphere rings, pole to pole */

/* One visual: what it draws and what was loaded for it. */
typedef struct item {
    uint32_t link, index; /* the link, and the visual's place among the link's */
    const marey_urdf_visual *v;
    marey_asset *sub;     /* the mesh file's asset, or NULL */
    bool gltf;            /* sub is glTF (+Y up) */
    marey_buffer texture; /* the URDF material's texture file, or empty */
} item;

typedef struct builder {
    const marey_urdf *r;
    const marey_load_options *o;
    marey_asset *a;
    marey_error *error;
    char dir[PATH_LEN]; /* the URDF's folder, "" for the current one */
    const char *loading; /* the mesh file being loaded, for its warnings */
    bool warn_failed;    /* a warning could not be kept (out of memory) */
} builder;

static marey_quat quat_from_frame(const marey_ik_frame *f)
{
    double q[4];
    marey_ik_frame_rotation_quat(f, q);
    return marey_quat_make((float)q[0], (float)q[1], (float)q[2], (float)q[3]);
}

/* ---- finding files ------------------------------------------------------------------- */

static bool is_file(const char *p)
{
    struct stat st;
    return stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

static bool join(char *out, size_t n, const char *a, const char *b)
{
    int k = a && *a ? snprintf(out, n, "%s/%s", a, b) : snprintf(out, n, "%s", b);
    return k > 0 && (size_t)k < n;
}

/* Tries a candidate; the first one tried is kept for the warning. */
static bool try_path(const char *cand, char *out, size_t n, char *first, size_t fn)
{
    if (!first[0]) snprintf(first, fn, "%s", cand);
    if (!is_file(cand)) return false;
    snprintf(out, n, "%s", cand);
    return true;
}

/* The length of `dir` without trailing slashes, and where its last component starts. */
static size_t last_component(const char *dir, size_t *start)
{
    size_t n = strlen(dir);
    while (n > 1 && dir[n - 1] == '/') n--;
    size_t s = n;
    while (s > 0 && dir[s - 1] != '/') s--;
    *start = s;
    return n;
}

/* Finds a <mesh filename> or <texture filename> (marey/urdf.h says where it looks). */
static bool resolve(const builder *b, const char *filename, char *out, size_t n, char *first, size_t fn)
{
    char cand[PATH_LEN];
    first[0] = '\0';
    if (!strncmp(filename, "file://", 7)) filename += 7;
    if (strncmp(filename, "package://", 10)) {
        if (filename[0] == '/') return try_path(filename, out, n, first, fn);
        return join(cand, sizeof cand, b->dir, filename) && try_path(cand, out, n, first, fn);
    }
    const char *pkg = filename + 10, *slash = strchr(pkg, '/');
    if (!slash || slash == pkg || !slash[1]) return false;
    char name[256];
    size_t pn = (size_t)(slash - pkg);
    if (pn >= sizeof name) return false;
    memcpy(name, pkg, pn);
    name[pn] = '\0';
    const char *rest = slash + 1;
    const marey_load_options *o = b->o;
    for (uint32_t i = 0; o && i < o->package_path_count; i++) {
        const char *d = o->package_paths[i];
        if (!d || !*d) continue;
        char pdir[PATH_LEN];
        if (join(pdir, sizeof pdir, d, name) && join(cand, sizeof cand, pdir, rest) &&
            try_path(cand, out, n, first, fn))
            return true;
        size_t s, e = last_component(d, &s);
        if (e - s == pn && !strncmp(d + s, name, pn) && join(cand, sizeof cand, d, rest) &&
            try_path(cand, out, n, first, fn))
            return true;
    }
    /* The nearest folder above the URDF named after the package. */
    char up[PATH_LEN];
    snprintf(up, sizeof up, "%s", b->dir);
    for (int depth = 0; depth < 64 && up[0]; depth++) {
        size_t s, e = last_component(up, &s);
        if (e - s == pn && !strncmp(up + s, name, pn)) {
            up[e] = '\0';
            if (join(cand, sizeof cand, up, rest) && try_path(cand, out, n, first, fn)) return true;
            break;
        }
        if (s == 0) break;
        up[s > 1 ? s - 1 : 1] = '\0'; /* drop the component (keep "/" for an absolute root) */
        if (!strcmp(up, "/") || s == 1) break;
    }
    /* PATH from the URDF's folder, then from its parent (a package's urdf/ folder). */
    if (join(cand, sizeof cand, b->dir, rest) && try_path(cand, out, n, first, fn)) return true;
    char parent[PATH_LEN];
    if (join(parent, sizeof parent, b->dir[0] ? b->dir : ".", "..") &&
        join(cand, sizeof cand, parent, rest) && try_path(cand, out, n, first, fn))
        return true;
    return false;
}

/* ---- loading the visuals' files ------------------------------------------------------ */

static void forward_warning(const marey_warning *w, void *user)
{
    builder *b = (builder *)user;
    if (!marey_asset_warn_at(b->a, w->code, w->path, w->line, "%s: %s", b->loading, w->message))
        b->warn_failed = true;
}

static void warn(builder *b, marey_warning_code code, uint32_t line, const char *fmt, ...) MAREYI_PRINTF(4, 5);
static void warn(builder *b, marey_warning_code code, uint32_t line, const char *fmt, ...)
{
    char msg[MAREY_ERROR_MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (!marey_asset_warn_at(b->a, code, NULL, line, "%s", msg)) b->warn_failed = true;
}

static bool has_ext(const char *s, const char *ext)
{
    size_t n = strlen(s), e = strlen(ext);
    return n >= e && !strcasecmp(s + n - e, ext);
}

static const char *link_of(const builder *b, const item *it) { return b->r->links[it->link].name; }

/* Loads a visual's mesh file into it->sub. Files that cannot be found or read are
 * warnings; running out of memory (or over the limit) is the one error. */
static marey_result load_mesh(builder *b, item *it)
{
    const char *fname = it->v->filename;
    char path[PATH_LEN], first[PATH_LEN];
    if (!resolve(b, fname, path, sizeof path, first, sizeof first)) {
        bool pkg = !strncmp(fname, "package://", 10);
        warn(b, MAREY_WARNING_IGNORED, it->v->line,
                            "link '%s': visual mesh '%s' not found (looked for %s%s); the visual is left out",
                            link_of(b, it), fname, first[0] ? first : "a package name and a path",
                            pkg ? " and in the package path; give --package-path DIR or set ROS_PACKAGE_PATH" : "");
        return MAREY_OK;
    }
    marey_load_options so;
    if (b->o) so = *b->o;
    else memset(&so, 0, sizeof so);
    so.warning = forward_warning;
    so.warning_user = b;
    b->loading = path;
    marey_error e;
    memset(&e, 0, sizeof e);
    marey_result res;
    if (has_ext(path, ".gltf") || has_ext(path, ".glb")) {
        it->gltf = true;
        res = marey_gltf_load_file(path, &so, &it->sub, &e);
    } else if (has_ext(path, ".obj")) {
        res = marey_obj_load_file(path, &so, &it->sub, NULL, &e);
    } else if (has_ext(path, ".stl")) {
        res = marey_stl_load_file(path, &so, &it->sub, NULL, &e);
    } else {
        warn(b, MAREY_WARNING_UNSUPPORTED, it->v->line,
                            "link '%s': visual mesh '%s': marey reads .gltf, .glb, .obj and .stl meshes; "
                            "the visual is left out", link_of(b, it), path);
        return MAREY_OK;
    }
    if (res == MAREY_ERROR_OUT_OF_MEMORY || res == MAREY_ERROR_LIMIT) {
        if (b->error) *b->error = e;
        return res;
    }
    if (res != MAREY_OK) {
        char msg[MAREY_ERROR_MESSAGE_MAX + MAREY_ERROR_FILE_MAX + 64];
        marey_error_format(&e, msg, sizeof msg);
        warn(b, MAREY_WARNING_IGNORED, it->v->line,
                            "link '%s': visual mesh '%s' cannot be read (%s); the visual is left out",
                            link_of(b, it), path, msg);
        it->sub = NULL;
        return MAREY_OK;
    }
    const marey_asset *s = it->sub;
    bool dropped = s->skin_count || s->clip_count || s->camera_count;
    for (uint32_t m = 0; m < s->mesh_count; m++)
        for (uint32_t k = 0; k < s->meshes[m].primitive_count; k++)
            dropped = dropped || s->meshes[m].primitives[k].target_count;
    if (dropped)
        warn(b, MAREY_WARNING_IGNORED, it->v->line,
                            "link '%s': visual mesh '%s': its skins, morph targets, cameras and animations "
                            "are left out", link_of(b, it), path);
    return MAREY_OK;
}

/* The URDF material's texture file, read whole (decoded by the renderer). */
static marey_result load_texture(builder *b, item *it)
{
    const char *fname = it->v->material.texture;
    char path[PATH_LEN], first[PATH_LEN];
    if (!resolve(b, fname, path, sizeof path, first, sizeof first)) {
        warn(b, MAREY_WARNING_IGNORED, it->v->material.line,
                            "link '%s': texture '%s' not found (looked for %s); drawn without it",
                            link_of(b, it), fname, first[0] ? first : "a package name and a path");
        return MAREY_OK;
    }
    size_t limit = b->o && b->o->memory_limit ? b->o->memory_limit : DEFAULT_MEMORY_LIMIT;
    marey_error e;
    memset(&e, 0, sizeof e);
    marey_result res = mareyi_file_read(path, b->o ? &b->o->allocator : NULL, limit, &it->texture, &e);
    if (res == MAREY_ERROR_OUT_OF_MEMORY) {
        if (b->error) *b->error = e;
        return res;
    }
    if (res != MAREY_OK) {
        char msg[MAREY_ERROR_MESSAGE_MAX + MAREY_ERROR_FILE_MAX + 64];
        warn(b, MAREY_WARNING_IGNORED, it->v->material.line,
                            "link '%s': texture '%s' cannot be read (%s); drawn without it", link_of(b, it),
                            path, marey_error_format(&e, msg, sizeof msg));
    }
    return MAREY_OK;
}

/* ---- generated geometry -------------------------------------------------------------- */

typedef struct shape {
    uint32_t vertex_count, index_count;
    float *p, *n, *uv;
    uint32_t *idx;
} shape;

static void put(shape *s, uint32_t i, double x, double y, double z, double nx, double ny, double nz,
                double u, double v)
{
    s->p[3 * i] = (float)x, s->p[3 * i + 1] = (float)y, s->p[3 * i + 2] = (float)z;
    s->n[3 * i] = (float)nx, s->n[3 * i + 1] = (float)ny, s->n[3 * i + 2] = (float)nz;
    s->uv[2 * i] = (float)u, s->uv[2 * i + 1] = (float)v;
}

static void tri(shape *s, uint32_t *k, uint32_t a, uint32_t b, uint32_t c)
{
    s->idx[(*k)++] = a, s->idx[(*k)++] = b, s->idx[(*k)++] = c;
}

static void shape_counts(marey_urdf_geometry g, uint32_t *nv, uint32_t *ni)
{
    switch (g) {
    case MAREY_URDF_GEOMETRY_BOX: *nv = 24, *ni = 36; break;
    case MAREY_URDF_GEOMETRY_CYLINDER: *nv = 2 * (SIDES + 1) + 2 * (SIDES + 2), *ni = 12 * SIDES; break;
    default: *nv = (RINGS + 1) * (SIDES + 1), *ni = 6 * SIDES * RINGS; break;
    }
}

/* Counter-clockwise triangles seen from outside, unit normals, and texture coordinates
 * (glTF's convention, v down the image): per face for a box (the image upright when +v,
 * the face's second axis, is up), around (v = 0 at the top) and across the caps for a
 * cylinder, longitude and latitude (v = 0 at +z) for a sphere. URDF's cylinder runs along
 * z, centred on the origin. */
static void make_shape(const marey_urdf_visual *v, shape *s)
{
    uint32_t k = 0;
    const double pi = 3.14159265358979323846;
    if (v->geometry == MAREY_URDF_GEOMETRY_BOX) {
        /* Each face: its normal axis and two axes u, v with u × v = the normal. */
        static const int faces[6][3][3] = {
            {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}},  {{-1, 0, 0}, {0, 0, 1}, {0, 1, 0}},
            {{0, 1, 0}, {0, 0, 1}, {1, 0, 0}},  {{0, -1, 0}, {1, 0, 0}, {0, 0, 1}},
            {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}},  {{0, 0, -1}, {0, 1, 0}, {1, 0, 0}}};
        static const double corner[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
        for (uint32_t f = 0; f < 6; f++) {
            for (uint32_t c = 0; c < 4; c++) {
                double q[3];
                for (int a = 0; a < 3; a++)
                    q[a] = 0.5 * v->size[a] *
                           (faces[f][0][a] + corner[c][0] * faces[f][1][a] + corner[c][1] * faces[f][2][a]);
                put(s, 4 * f + c, q[0], q[1], q[2], faces[f][0][0], faces[f][0][1], faces[f][0][2],
                    0.5 * (corner[c][0] + 1), 0.5 * (1 - corner[c][1]));
            }
            tri(s, &k, 4 * f, 4 * f + 1, 4 * f + 2);
            tri(s, &k, 4 * f, 4 * f + 2, 4 * f + 3);
        }
    } else if (v->geometry == MAREY_URDF_GEOMETRY_CYLINDER) {
        double r = v->radius, h = 0.5 * v->length;
        for (uint32_t i = 0; i <= SIDES; i++) { /* the side, with a seam vertex pair */
            double t = 2 * pi * i / SIDES, c = cos(t), sn = sin(t);
            put(s, 2 * i, r * c, r * sn, -h, c, sn, 0, (double)i / SIDES, 1);
            put(s, 2 * i + 1, r * c, r * sn, h, c, sn, 0, (double)i / SIDES, 0);
        }
        for (uint32_t i = 0; i < SIDES; i++) {
            tri(s, &k, 2 * i, 2 * i + 2, 2 * i + 3);
            tri(s, &k, 2 * i, 2 * i + 3, 2 * i + 1);
        }
        for (uint32_t cap = 0; cap < 2; cap++) { /* top (+z), then bottom (−z) */
            uint32_t base = 2 * (SIDES + 1) + cap * (SIDES + 2);
            double z = cap ? -h : h, nz = cap ? -1 : 1;
            put(s, base, 0, 0, z, 0, 0, nz, 0.5, 0.5);
            for (uint32_t i = 0; i <= SIDES; i++) {
                double t = 2 * pi * i / SIDES, c = cos(t), sn = sin(t);
                put(s, base + 1 + i, r * c, r * sn, z, 0, 0, nz, 0.5 + 0.5 * c, 0.5 - 0.5 * sn);
            }
            for (uint32_t i = 0; i < SIDES; i++) {
                if (cap) tri(s, &k, base, base + 2 + i, base + 1 + i);
                else tri(s, &k, base, base + 1 + i, base + 2 + i);
            }
        }
    } else {
        double r = v->radius;
        for (uint32_t j = 0; j <= RINGS; j++) {
            double ph = pi * j / RINGS, sp = sin(ph), cp = cos(ph);
            for (uint32_t i = 0; i <= SIDES; i++) {
                double t = 2 * pi * i / SIDES, x = sp * cos(t), y = sp * sin(t);
                put(s, j * (SIDES + 1) + i, r * x, r * y, r * cp, x, y, cp, (double)i / SIDES,
                    (double)j / RINGS);
            }
        }
        for (uint32_t j = 0; j < RINGS; j++)
            for (uint32_t i = 0; i < SIDES; i++) {
                uint32_t a = j * (SIDES + 1) + i, c = a + SIDES + 1;
                tri(s, &k, a, c, c + 1);
                tri(s, &k, a, c + 1, a + 1);
            }
    }
}

/* ---- merging ------------------------------------------------------------------------- */

static float srgb_to_linear(double c)
{
    return (float)(c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4));
}

static marey_texture_ref no_texture(void)
{
    marey_texture_ref t;
    memset(&t, 0, sizeof t);
    t.texture = -1;
    t.scale = 1;
    t.uv_scale[0] = t.uv_scale[1] = 1;
    return t;
}

static void *dup_bytes(marey_arena *ar, const void *p, size_t bytes, bool *ok)
{
    if (!p) return NULL;
    void *q = marey_arena_alloc(ar, bytes ? bytes : 1);
    if (!q) {
        *ok = false;
        return NULL;
    }
    memcpy(q, p, bytes);
    return q;
}

static char *dup_str(marey_arena *ar, const char *s, bool *ok)
{
    if (!s) return NULL;
    char *d = marey_arena_strdup(ar, s);
    if (!d) *ok = false;
    return d;
}

static int32_t shifted(int32_t i, uint32_t by) { return i >= 0 ? i + (int32_t)by : -1; }

static marey_texture_ref shift_ref(marey_texture_ref t, uint32_t by)
{
    t.texture = shifted(t.texture, by);
    return t;
}

typedef struct counts {
    uint32_t nodes, meshes, materials, textures, images, samplers;
} counts;

static uint32_t scene_nodes(const marey_asset *s)
{
    uint32_t n = 0;
    for (uint32_t i = 0; i < s->node_count; i++) n += s->nodes[i].in_scene;
    return n;
}

/* The URDF material as a marey material (URDF's rgba are display values: stored linear). */
static void urdf_material(const marey_urdf_material *m, int32_t texture, marey_material *out)
{
    memset(out, 0, sizeof *out);
    out->base_color[0] = out->base_color[1] = out->base_color[2] = out->base_color[3] = 1;
    if (m->has_color) {
        for (int k = 0; k < 3; k++) out->base_color[k] = srgb_to_linear(m->color[k]);
        out->base_color[3] = (float)m->color[3];
    }
    out->base_color_texture = no_texture();
    out->base_color_texture.texture = texture;
    out->metallic_roughness_texture = no_texture();
    out->normal_texture = no_texture();
    out->occlusion_texture = no_texture();
    out->emissive_texture = no_texture();
    out->metallic = 0, out->roughness = 0.6f; /* painted metal and plastic: no metal look */
    out->emissive_strength = 1;
    out->alpha_mode = out->base_color[3] < 1 ? MAREY_ALPHA_BLEND : MAREY_ALPHA_OPAQUE;
    out->alpha_cutoff = 0.5f;
}

static const char *sniff_mime(const marey_buffer *b)
{
    const uint8_t *d = (const uint8_t *)b->data;
    if (b->size >= 8 && !memcmp(d, "\x89PNG\r\n\x1a\n", 8)) return "image/png";
    if (b->size >= 3 && d[0] == 0xFF && d[1] == 0xD8 && d[2] == 0xFF) return "image/jpeg";
    return NULL;
}

/* Copies a mesh file's scene nodes, meshes and materials into the asset after the counts
 * `at`, its roots under node `parent`, turned by `fix` (glTF's +Y up to URDF's +Z up). */
static bool merge(marey_asset *a, marey_transform *rest, const marey_asset *s, uint32_t parent,
                  marey_quat fix, int32_t material_override, counts *at)
{
    bool ok = true;
    marey_arena *ar = &a->arena;
    counts base = *at;
    for (uint32_t i = 0; i < s->image_count; i++) {
        const marey_image *im = &s->images[i];
        marey_image *d = &a->images[at->images++];
        d->name = dup_str(ar, im->name, &ok);
        d->uri = dup_str(ar, im->uri, &ok);
        d->mime_type = dup_str(ar, im->mime_type, &ok);
        d->data = (const uint8_t *)dup_bytes(ar, im->data, im->size, &ok);
        d->size = d->data ? im->size : 0;
    }
    for (uint32_t i = 0; i < s->sampler_count; i++) {
        marey_sampler *d = &a->samplers[at->samplers++];
        *d = s->samplers[i];
        d->name = dup_str(ar, s->samplers[i].name, &ok);
    }
    for (uint32_t i = 0; i < s->texture_count; i++) {
        marey_texture *d = &a->textures[at->textures++];
        *d = s->textures[i];
        d->name = dup_str(ar, s->textures[i].name, &ok);
        d->source = shifted(d->source, base.images);
        d->sampler = shifted(d->sampler, base.samplers);
    }
    for (uint32_t i = 0; i < s->material_count; i++) {
        marey_material *d = &a->materials[at->materials++];
        *d = s->materials[i];
        d->name = dup_str(ar, s->materials[i].name, &ok);
        d->base_color_texture = shift_ref(d->base_color_texture, base.textures);
        d->metallic_roughness_texture = shift_ref(d->metallic_roughness_texture, base.textures);
        d->normal_texture = shift_ref(d->normal_texture, base.textures);
        d->occlusion_texture = shift_ref(d->occlusion_texture, base.textures);
        d->emissive_texture = shift_ref(d->emissive_texture, base.textures);
    }
    for (uint32_t m = 0; m < s->mesh_count; m++) {
        const marey_mesh *sm = &s->meshes[m];
        marey_mesh *d = &a->meshes[at->meshes++];
        d->name = dup_str(ar, sm->name, &ok);
        d->primitive_count = sm->primitive_count;
        d->primitives = (marey_primitive *)marey_arena_array(ar, sm->primitive_count ? sm->primitive_count : 1,
                                                             sizeof *d->primitives);
        if (!d->primitives) return false;
        for (uint32_t k = 0; k < sm->primitive_count; k++) {
            const marey_primitive *sp = &sm->primitives[k];
            marey_primitive *p = &d->primitives[k];
            size_t nv = sp->vertex_count;
            p->mode = sp->mode;
            p->vertex_count = sp->vertex_count;
            p->positions = (float *)dup_bytes(ar, sp->positions, nv * 3 * sizeof(float), &ok);
            p->normals = (float *)dup_bytes(ar, sp->normals, nv * 3 * sizeof(float), &ok);
            p->tangents = (float *)dup_bytes(ar, sp->tangents, nv * 4 * sizeof(float), &ok);
            p->texcoords = (float *)dup_bytes(ar, sp->texcoords, nv * 2 * sizeof(float), &ok);
            p->texcoords1 = (float *)dup_bytes(ar, sp->texcoords1, nv * 2 * sizeof(float), &ok);
            p->colors = (float *)dup_bytes(ar, sp->colors, nv * 4 * sizeof(float), &ok);
            p->index_count = sp->index_count;
            p->indices = (uint32_t *)dup_bytes(ar, sp->indices, (size_t)sp->index_count * sizeof(uint32_t), &ok);
            p->material = material_override >= 0 ? material_override : shifted(sp->material, base.materials);
        }
    }
    /* Scene nodes only, in file order; a node whose parent is not copied hangs from
     * `parent`. */
    int32_t *map = (int32_t *)marey_arena_array(ar, s->node_count ? s->node_count : 1, sizeof *map);
    if (!map) return false;
    for (uint32_t i = 0; i < s->node_count; i++) map[i] = s->nodes[i].in_scene ? (int32_t)at->nodes++ : -1;
    for (uint32_t i = 0; i < s->node_count; i++) {
        if (map[i] < 0) continue;
        const marey_node *sn = &s->nodes[i];
        uint32_t di = (uint32_t)map[i];
        marey_node *d = &a->nodes[di];
        d->name = dup_str(ar, sn->name, &ok);
        d->mesh = shifted(sn->mesh, base.meshes);
        d->skin = -1;
        d->camera = -1;
        d->in_scene = true;
        marey_transform t = s->skeleton.rest[sn->joint];
        int32_t sp = sn->parent;
        if (sp >= 0 && map[sp] >= 0) {
            d->parent = map[sp];
        } else {
            d->parent = (int32_t)parent;
            t.translation = marey_quat_rotate(fix, t.translation);
            t.rotation = marey_quat_mul(fix, t.rotation);
        }
        rest[di] = t;
    }
    return ok;
}

static marey_result oom(builder *b)
{
    mareyi_error_where(b->error, b->r->file ? b->r->file : "<memory>", NULL, 0, 0);
    return mareyi_fail(b->error, mareyi_arena_failure(&b->a->arena), "out of memory building the robot's asset");
}

static void node_name(builder *b, const item *it, char *buf, size_t n)
{
    const char *link = link_of(b, it);
    if (it->v->name) snprintf(buf, n, "%s/%s", link, it->v->name);
    else if (it->index == 0) snprintf(buf, n, "%s/visual", link);
    else snprintf(buf, n, "%s/visual.%u", link, it->index);
}

static marey_result build(builder *b, item *items, uint32_t n_items)
{
    const marey_urdf *r = b->r;
    marey_asset *a = b->a;
    counts total = {r->link_count + n_items, 0, 0, 0, 0, 0};
    for (uint32_t i = 0; i < n_items; i++) {
        const item *it = &items[i];
        bool tex = it->texture.data != NULL;
        if (it->v->geometry != MAREY_URDF_GEOMETRY_MESH) {
            total.meshes++;
            total.materials += it->v->has_material;
        } else if (it->sub) {
            const marey_asset *s = it->sub;
            total.nodes += scene_nodes(s);
            total.meshes += s->mesh_count;
            total.materials += s->material_count + (!it->gltf && it->v->has_material);
            total.textures += s->texture_count;
            total.images += s->image_count;
            total.samplers += s->sampler_count;
        } else {
            tex = false;
        }
        total.textures += tex, total.images += tex;
    }
    marey_arena *ar = &a->arena;
#define ARRAY(field, count) \
    ((count) ? marey_arena_array(ar, (count), sizeof *a->field) : NULL)
    a->nodes = (marey_node *)ARRAY(nodes, total.nodes);
    a->meshes = (marey_mesh *)ARRAY(meshes, total.meshes);
    a->materials = (marey_material *)ARRAY(materials, total.materials);
    a->textures = (marey_texture *)ARRAY(textures, total.textures);
    a->images = (marey_image *)ARRAY(images, total.images);
    a->samplers = (marey_sampler *)ARRAY(samplers, total.samplers);
#undef ARRAY
    marey_transform *rest = (marey_transform *)marey_arena_array(ar, total.nodes, sizeof *rest);
    if (!a->nodes || !rest || (total.meshes && !a->meshes) || (total.materials && !a->materials) ||
        (total.textures && !a->textures) || (total.images && !a->images) || (total.samplers && !a->samplers))
        return oom(b);
    bool ok = true;
    for (uint32_t i = 0; i < r->link_count; i++) {
        marey_node *node = &a->nodes[i];
        node->name = dup_str(ar, r->links[i].name, &ok);
        node->mesh = node->skin = node->camera = -1;
        node->in_scene = true;
        int32_t pj = r->links[i].parent_joint;
        node->parent = pj < 0 ? -1 : (int32_t)r->joints[pj].parent_link;
        rest[i] = marey_transform_identity();
        if (pj >= 0) {
            const marey_urdf_joint *j = &r->joints[pj];
            marey_ik_frame o = marey_ik_frame_from_xyz_rpy(j->origin_xyz, j->origin_rpy);
            rest[i].translation = marey_vec3_make((float)o.t[0], (float)o.t[1], (float)o.t[2]);
            rest[i].rotation = quat_from_frame(&o);
        }
    }
    counts at = {r->link_count, 0, 0, 0, 0, 0};
    /* Rx(+90°): glTF's +Y up becomes URDF's +Z up (and +Z, glTF's front, becomes −Y). */
    const marey_quat to_z_up = marey_quat_make(0.70710678f, 0, 0, 0.70710678f);
    const marey_quat none = marey_quat_make(0, 0, 0, 1);
    for (uint32_t i = 0; i < n_items && ok; i++) {
        item *it = &items[i];
        const marey_urdf_visual *v = it->v;
        uint32_t vn = at.nodes++;
        marey_node *node = &a->nodes[vn];
        char name[600];
        node_name(b, it, name, sizeof name);
        node->name = dup_str(ar, name, &ok);
        node->parent = (int32_t)it->link;
        node->mesh = node->skin = node->camera = -1;
        node->in_scene = true;
        marey_ik_frame o = marey_ik_frame_from_xyz_rpy(v->origin_xyz, v->origin_rpy);
        rest[vn] = marey_transform_identity();
        rest[vn].translation = marey_vec3_make((float)o.t[0], (float)o.t[1], (float)o.t[2]);
        rest[vn].rotation = quat_from_frame(&o);
        bool mesh_file = v->geometry == MAREY_URDF_GEOMETRY_MESH;
        if (mesh_file) rest[vn].scale = marey_vec3_make((float)v->scale[0], (float)v->scale[1], (float)v->scale[2]);
        if (mesh_file && !it->sub) continue;
        int32_t texture = -1;
        if (it->texture.data) {
            marey_image *im = &a->images[at.images];
            im->name = dup_str(ar, v->material.texture, &ok);
            im->uri = im->name;
            im->mime_type = dup_str(ar, sniff_mime(&it->texture), &ok);
            im->data = (const uint8_t *)dup_bytes(ar, it->texture.data, it->texture.size, &ok);
            im->size = it->texture.size;
            marey_texture *t = &a->textures[at.textures];
            t->name = im->name;
            t->source = (int32_t)at.images++;
            t->sampler = -1;
            texture = (int32_t)at.textures++;
        }
        int32_t material = -1;
        if (v->has_material && !(mesh_file && it->gltf)) {
            material = (int32_t)at.materials++;
            urdf_material(&v->material, texture, &a->materials[material]);
            a->materials[material].name = dup_str(ar, v->material.name, &ok);
        }
        if (mesh_file) {
            ok = ok && merge(a, rest, it->sub, vn, it->gltf ? to_z_up : none, material, &at);
            continue;
        }
        shape sh;
        memset(&sh, 0, sizeof sh);
        shape_counts(v->geometry, &sh.vertex_count, &sh.index_count);
        sh.p = (float *)marey_arena_array(ar, sh.vertex_count, 3 * sizeof(float));
        sh.n = (float *)marey_arena_array(ar, sh.vertex_count, 3 * sizeof(float));
        sh.uv = (float *)marey_arena_array(ar, sh.vertex_count, 2 * sizeof(float));
        sh.idx = (uint32_t *)marey_arena_array(ar, sh.index_count, sizeof(uint32_t));
        marey_primitive *p = (marey_primitive *)marey_arena_alloc(ar, sizeof *p);
        if (!sh.p || !sh.n || !sh.uv || !sh.idx || !p) return oom(b);
        make_shape(v, &sh);
        p->mode = MAREY_PRIMITIVE_TRIANGLES;
        p->vertex_count = sh.vertex_count;
        p->positions = sh.p, p->normals = sh.n, p->texcoords = sh.uv;
        p->index_count = sh.index_count;
        p->indices = sh.idx;
        p->material = material;
        static const char *const shape_names[] = {"mesh", "box", "cylinder", "sphere"};
        marey_mesh *m = &a->meshes[at.meshes];
        m->name = dup_str(ar, shape_names[v->geometry], &ok);
        m->primitive_count = 1;
        m->primitives = p;
        node->mesh = (int32_t)at.meshes++;
    }
    if (!ok) return oom(b);
    a->node_count = at.nodes;
    a->mesh_count = at.meshes;
    a->material_count = at.materials;
    a->texture_count = at.textures;
    a->image_count = at.images;
    a->sampler_count = at.samplers;
    return marey_asset_build_skeleton(a, rest, b->error);
}

marey_result marey_urdf_to_asset(const marey_urdf *r, const marey_load_options *options,
                                 marey_asset **out, marey_error *error)
{
    MAREYI_CHECK_OPTIONS(options, error);
    if (!r || !out) return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT, "robot and out are required");
    *out = NULL;
    marey_asset *a = marey_asset_create(options);
    if (!a) return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    a->format = MAREY_FORMAT_URDF;
    a->up_axis = MAREY_UP_Z;
    builder b;
    memset(&b, 0, sizeof b);
    b.r = r, b.o = options, b.a = a, b.error = error;
    if (r->file) {
        const char *slash = strrchr(r->file, '/');
        if (slash) snprintf(b.dir, sizeof b.dir, "%.*s", slash == r->file ? 1 : (int)(slash - r->file), r->file);
    }
    /* The parse warnings, kept in the asset too (the callback has had them). */
    marey_warning_fn fn = a->warning;
    a->warning = NULL;
    bool kept = true;
    for (uint32_t i = 0; i < r->warning_count; i++)
        kept = kept && marey_asset_warn_at(a, r->warnings[i].code, r->warnings[i].path, r->warnings[i].line,
                                           "%s", r->warnings[i].message);
    a->warning = fn;
    uint32_t n_items = 0;
    for (uint32_t l = 0; l < r->link_count; l++) n_items += r->links[l].visual_count;
    const marey_allocator *al = options ? &options->allocator : NULL;
    size_t bytes = sizeof(item) * (n_items ? n_items : 1);
    item *items = (item *)marey_alloc(al, bytes);
    marey_result res = kept && items ? MAREY_OK : MAREY_ERROR_OUT_OF_MEMORY;
    if (res != MAREY_OK) mareyi_fail(error, res, "out of memory");
    if (items) memset(items, 0, bytes);
    uint32_t at = 0;
    for (uint32_t l = 0; res == MAREY_OK && l < r->link_count; l++)
        for (uint32_t k = 0; res == MAREY_OK && k < r->links[l].visual_count; k++) {
            item *it = &items[at++];
            it->link = l, it->index = k;
            it->v = &r->links[l].visuals[k];
            if (it->v->geometry == MAREY_URDF_GEOMETRY_MESH) res = load_mesh(&b, it);
            if (res == MAREY_OK && it->v->has_material && it->v->material.texture &&
                !(it->v->geometry == MAREY_URDF_GEOMETRY_MESH && (!it->sub || it->gltf)))
                res = load_texture(&b, it);
        }
    if (res == MAREY_OK) res = build(&b, items, n_items);
    if (res == MAREY_OK && b.warn_failed) res = mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory keeping a warning");
    for (uint32_t i = 0; items && i < n_items; i++) {
        marey_asset_free(items[i].sub);
        marey_buffer_free(&items[i].texture);
    }
    marey_free(al, items, bytes);
    if (res != MAREY_OK) {
        marey_asset_free(a);
        return res;
    }
    *out = a;
    return MAREY_OK;
}
