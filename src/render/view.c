#include "internal.h"
#include "marey/view.h"


#include "marey/kinematics.h"
#include "marey/skin.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Zeroed bytes from the default allocator, or NULL. */
static void *zalloc(size_t size)
{
    void *p = marey_alloc(NULL, size);
    if (p) memset(p, 0, size);
    return p;
}

static const marey_clip *pick_clip(const marey_asset *a, const char *spec, marey_error *error,
                                   bool *ok)
{
    *ok = true;
    if (!a->clip_count || (spec && !strcmp(spec, "none"))) return NULL;
    if (!spec) return &a->clips[0];
    char *end = NULL;
    long n = strtol(spec, &end, 10);
    if (end != spec && *end == '\0') {
        if (n >= 0 && n < (long)a->clip_count) return &a->clips[n];
    } else {
        for (uint32_t i = 0; i < a->clip_count; i++)
            if (a->clips[i].name && !strcmp(a->clips[i].name, spec)) return &a->clips[i];
    }
    *ok = false;
    if (error) {
        error->result = MAREY_ERROR_INVALID_ARGUMENT;
        snprintf(error->message, sizeof error->message,
                 "no clip '%s' (the file has %u clips: 0..%u or their names)", spec, a->clip_count,
                 a->clip_count ? a->clip_count - 1 : 0);
    }
    return NULL;
}

/* Triangle list of a primitive: lists as they are, strips and fans unrolled (glTF 2.0,
 * 3.7.2.1), anything else (points, lines) drawn as nothing. */
static uint32_t *triangles_of(const marey_primitive *p, uint32_t *count)
{
    *count = 0;
    uint32_t n = p->indices ? p->index_count : p->vertex_count;
    if (n < 3) return NULL;
    uint32_t tris = 0;
    if (p->mode == MAREY_PRIMITIVE_TRIANGLES) tris = n / 3;
    else if (p->mode == MAREY_PRIMITIVE_TRIANGLE_STRIP || p->mode == MAREY_PRIMITIVE_TRIANGLE_FAN) tris = n - 2;
    else return NULL;
    uint32_t *out = marey_alloc(NULL, sizeof(uint32_t) * 3 * tris);
    if (!out) return NULL;
    for (uint32_t t = 0; t < tris; t++) {
        uint32_t a, b, c;
        if (p->mode == MAREY_PRIMITIVE_TRIANGLES) {
            a = 3 * t, b = 3 * t + 1, c = 3 * t + 2;
        } else if (p->mode == MAREY_PRIMITIVE_TRIANGLE_STRIP) {
            /* every other triangle swaps its first two vertices to keep the winding */
            a = (t & 1) ? t + 1 : t, b = (t & 1) ? t : t + 1, c = t + 2;
        } else {
            a = 0, b = t + 1, c = t + 2;
        }
        out[3 * t] = p->indices ? p->indices[a] : a;
        out[3 * t + 1] = p->indices ? p->indices[b] : b;
        out[3 * t + 2] = p->indices ? p->indices[c] : c;
    }
    *count = 3 * tris;
    return out;
}

/* The view's memory comes from the default allocator (marey_view_init takes none). The
 * sizes marey_free is told are recomputed from the asset, which the view points into and
 * which outlives it. */
static uint32_t draw_capacity(const marey_asset *a)
{
    uint32_t n = 0;
    for (uint32_t i = 0; i < a->node_count; i++)
        if (a->nodes[i].in_scene && a->nodes[i].mesh >= 0) n += a->meshes[a->nodes[i].mesh].primitive_count;
    return n ? n : 1;
}

static size_t joint_slots(const marey_asset *a) { return a->skeleton.joint_count ? a->skeleton.joint_count : 1; }

/* Bytes of a drawable's positions (and of its normals). */
static size_t vertex_bytes(const marey_asset *a, const marey_view_drawable *d)
{
    const marey_primitive *p = &a->meshes[a->nodes[d->node].mesh].primitives[d->primitive];
    return sizeof(float) * 3 * (p->vertex_count ? p->vertex_count : 1);
}

static size_t palette_bytes(const marey_asset *a, const marey_view_drawable *d)
{
    const marey_skin *skin = &a->skins[a->nodes[d->node].skin];
    return sizeof(marey_mat4) * (skin->joint_count ? skin->joint_count : 1);
}

void marey_view_reset(marey_view *v)
{
    const marey_asset *a = v->asset;
    for (uint32_t i = 0; i < v->draw_count; i++) {
        marey_view_drawable *d = &v->draws[i];
        if (d->gpu) marey_render_skinned_destroy(v->gpu_renderer, d->gpu);
        if (d->palette) marey_free(NULL, d->palette, palette_bytes(a, d));
        marey_free(NULL, d->indices, sizeof(uint32_t) * d->index_count);
        if (d->positions) marey_free(NULL, d->positions, vertex_bytes(a, d));
        if (d->normals) marey_free(NULL, d->normals, vertex_bytes(a, d));
        if (d->tangents) marey_free(NULL, d->tangents, vertex_bytes(a, d) / 3 * 4);
    }
    if (a && v->textures) {
        for (uint32_t t = 0; t < 2 * a->texture_count; t++)
            marey_render_texture_destroy(v->gpu_renderer, v->textures[t]);
        marey_free(NULL, v->textures, 2 * (size_t)a->texture_count * sizeof *v->textures);
    }
    if (a && v->images) {
        for (uint32_t i = 0; i < a->image_count; i++) marey_buffer_free(&v->images[i].pixels);
        marey_free(NULL, v->images, (size_t)a->image_count * sizeof *v->images);
    }
    if (a) {
        marey_free(NULL, v->materials, (a->material_count ? a->material_count : 1) * sizeof *v->materials);
        marey_free(NULL, v->order, draw_capacity(a) * sizeof *v->order);
        marey_free(NULL, v->depth, draw_capacity(a) * sizeof *v->depth);
        marey_free(NULL, v->draws, draw_capacity(a) * sizeof *v->draws);
        marey_free(NULL, v->is_bone, joint_slots(a) * sizeof *v->is_bone);
        marey_free(NULL, v->joint_points, joint_slots(a) * 3 * sizeof(float));
        marey_free(NULL, v->bone_segments, joint_slots(a) * 6 * sizeof(float));
    }
    marey_free(NULL, v->scratch, v->scratch_size ? v->scratch_size : 1);
    marey_player_reset(&v->player);
    memset(v, 0, sizeof *v);
}

/* The texture reference of a material for the renderer: the texture of the given colour
 * space (made on the first draw, so only the slot is known here) and the UV matrix of
 * KHR_texture_transform, T(offset) R(rotation) S(scale) with the extension's rotation
 * (counter-clockwise in UV space, v down): [c s; −s c]. */
static marey_render_texture_ref texture_ref(const marey_texture_ref *t)
{
    marey_render_texture_ref r;
    memset(&r, 0, sizeof r);
    r.texcoord = t->texcoord;
    r.scale = t->scale;
    if (t->has_transform) {
        float c = cosf(t->rotation), s = sinf(t->rotation), sx = t->uv_scale[0], sy = t->uv_scale[1];
        float m[9] = {c * sx, -s * sx, 0, s * sy, c * sy, 0, t->offset[0], t->offset[1], 1};
        memcpy(r.transform, m, sizeof m);
        r.has_transform = true;
    }
    return r;
}

/* Whether texture reference t is usable: a texture with an image that decoded. */
static bool texture_usable(const marey_view *v, int32_t t)
{
    const marey_asset *a = v->asset;
    if (t < 0 || (uint32_t)t >= a->texture_count) return false;
    int32_t img = a->textures[t].source;
    return img >= 0 && (uint32_t)img < a->image_count && v->images[img].pixels.data;
}

/* The renderer's materials from the asset's, and the used images decoded once each. */
static marey_result make_materials(marey_view *v)
{
    marey_asset *a = v->asset;
    v->materials = zalloc((a->material_count ? a->material_count : 1) * sizeof *v->materials);
    if (!v->materials) return MAREY_ERROR_OUT_OF_MEMORY;
    if (a->texture_count && a->image_count) {
        v->images = zalloc((size_t)a->image_count * sizeof *v->images);
        v->textures = zalloc(2 * (size_t)a->texture_count * sizeof *v->textures);
        if (!v->images || !v->textures) return MAREY_ERROR_OUT_OF_MEMORY;
    }
    bool *tried = a->image_count ? zalloc(a->image_count * sizeof *tried) : NULL;
    if (a->image_count && !tried) return MAREY_ERROR_OUT_OF_MEMORY;
    for (uint32_t m = 0; m < a->material_count; m++) {
        const marey_material *am = &a->materials[m];
        const marey_texture_ref *refs[5] = {&am->base_color_texture, &am->metallic_roughness_texture,
                                            &am->normal_texture, &am->occlusion_texture, &am->emissive_texture};
        for (int k = 0; k < 5 && v->images; k++) {
            int32_t t = refs[k]->texture;
            if (t < 0 || (uint32_t)t >= a->texture_count) continue;
            int32_t img = a->textures[t].source;
            if (img < 0 || (uint32_t)img >= a->image_count || tried[img]) continue;
            tried[img] = true;
#ifndef __EMSCRIPTEN__ /* no PNG or JPEG decoder in the WebAssembly build: its page decodes the
                          image with the browser's and puts the pixels in v->images */
            marey_error e;
            memset(&e, 0, sizeof e);
            if (marey_asset_image_decode(a, (uint32_t)img, NULL, &v->images[img], &e) != MAREY_OK) {
                if (e.result == MAREY_ERROR_OUT_OF_MEMORY) {
                    marey_free(NULL, tried, a->image_count * sizeof *tried);
                    return MAREY_ERROR_OUT_OF_MEMORY;
                }
                marey_asset_warn_at(a, MAREY_WARNING_IGNORED, NULL, 0, "%s; its textures are drawn without it",
                                    e.message);
            }
#endif
        }
        marey_render_material *r = &v->materials[m];
        *r = marey_render_material_default();
        memcpy(r->base_color, am->base_color, sizeof r->base_color);
        r->metallic = am->metallic;
        r->roughness = am->roughness;
        for (int c = 0; c < 3; c++) r->emissive[c] = am->emissive[c] * am->emissive_strength;
        r->alpha_mode = am->alpha_mode;
        r->alpha_cutoff = am->alpha_cutoff;
        r->double_sided = am->double_sided;
        r->unlit = am->unlit;
        r->base_color_texture = texture_ref(&am->base_color_texture);
        r->metallic_roughness_texture = texture_ref(&am->metallic_roughness_texture);
        r->normal_texture = texture_ref(&am->normal_texture);
        r->occlusion_texture = texture_ref(&am->occlusion_texture);
        r->emissive_texture = texture_ref(&am->emissive_texture);
    }
    marey_free(NULL, tried, a->image_count * sizeof *tried);
    return MAREY_OK;
}

/* On the first draw: the GPU textures of the materials (each texture in the colour spaces
 * it is used in), then the decoded pixels are released. A texture the renderer refuses
 * is dropped with a warning. */
static void make_textures(marey_view *v, marey_renderer *r)
{
    marey_asset *a = v->asset;
    v->textures_made = true;
    if (!v->textures) return;
    v->gpu_renderer = r;
    for (uint32_t m = 0; m < a->material_count; m++) {
        const marey_material *am = &a->materials[m];
        marey_render_material *rm = &v->materials[m];
        const marey_texture_ref *refs[5] = {&am->base_color_texture, &am->metallic_roughness_texture,
                                            &am->normal_texture, &am->occlusion_texture, &am->emissive_texture};
        marey_render_texture_ref *out[5] = {&rm->base_color_texture, &rm->metallic_roughness_texture,
                                            &rm->normal_texture, &rm->occlusion_texture, &rm->emissive_texture};
        for (int k = 0; k < 5; k++) {
            int32_t t = refs[k]->texture;
            if (!texture_usable(v, t)) continue;
            bool srgb = k == 0 || k == 4;
            marey_render_texture **slot = &v->textures[2 * (uint32_t)t + (srgb ? 1 : 0)];
            if (!*slot) {
                const marey_texture *tex = &a->textures[t];
                const marey_decoded_image *img = &v->images[tex->source];
                marey_render_texture_desc desc;
                memset(&desc, 0, sizeof desc);
                desc.width = img->width;
                desc.height = img->height;
                desc.rgba = img->pixels.data;
                desc.srgb = srgb;
                if (tex->sampler >= 0 && (uint32_t)tex->sampler < a->sampler_count) {
                    const marey_sampler *sm = &a->samplers[tex->sampler];
                    desc.wrap_s = sm->wrap_s;
                    desc.wrap_t = sm->wrap_t;
                    desc.mag_filter = sm->mag_filter;
                    desc.min_filter = sm->min_filter;
                }
                marey_error e;
                memset(&e, 0, sizeof e);
                if (marey_render_texture_create(r, &desc, slot, &e) != MAREY_OK) {
                    marey_asset_warn_at(a, MAREY_WARNING_IGNORED, NULL, 0, "texture %d: %s; drawn without it", t,
                                        e.message);
                    continue;
                }
            }
            out[k]->texture = *slot;
        }
    }
    for (uint32_t i = 0; i < a->image_count; i++) marey_buffer_free(&v->images[i].pixels);
}

marey_result marey_view_init(marey_view *v, marey_asset *a, const char *clip_spec,
                            marey_view_skinning skinning, marey_error *error)
{
    memset(v, 0, sizeof *v);
    v->asset = a;
    v->skinning = skinning;
    bool ok;
    v->clip = pick_clip(a, clip_spec, error, &ok);
    if (!ok) return MAREY_ERROR_INVALID_ARGUMENT;
    v->duration = v->clip ? v->clip->duration : 0;
    marey_result r = marey_player_init(&v->player, a, NULL, error);
    if (r != MAREY_OK) return r;
    const size_t n = draw_capacity(a), js = joint_slots(a);
    uint32_t joints = a->skeleton.joint_count;
    v->draws = zalloc(n * sizeof *v->draws);
    v->is_bone = zalloc(js * sizeof *v->is_bone);
    v->joint_points = zalloc(js * 3 * sizeof(float));
    v->bone_segments = zalloc(js * 6 * sizeof(float));
    if (!v->draws || !v->is_bone || !v->joint_points || !v->bone_segments) goto oom;
    for (uint32_t i = 0; i < a->node_count; i++) {
        const marey_node *node = &a->nodes[i];
        if (!node->in_scene || node->mesh < 0) continue;
        const marey_mesh *mesh = &a->meshes[node->mesh];
        for (uint32_t k = 0; k < mesh->primitive_count; k++) {
            const marey_primitive *p = &mesh->primitives[k];
            /* Without POSITION (glTF allows it, for extensions) there is nothing to draw. */
            if (!p->positions) continue;
            marey_view_drawable *d = &v->draws[v->draw_count];
            d->indices = triangles_of(p, &d->index_count);
            if (!d->indices) continue;
            d->node = i;
            d->primitive = k;
            d->positions = marey_alloc(NULL, vertex_bytes(a, d));
            d->normals = marey_alloc(NULL, vertex_bytes(a, d));
            if (!d->positions || !d->normals) {
                v->draw_count++;
                goto oom;
            }
            float white[4] = {0.8f, 0.8f, 0.8f, 1};
            memcpy(d->color, white, sizeof white);
            if (p->material >= 0 && (uint32_t)p->material < a->material_count)
                memcpy(d->color, a->materials[p->material].base_color, sizeof d->color);
            if (p->tangents && node->skin < 0 && p->target_count == 0) {
                d->tangents = marey_alloc(NULL, vertex_bytes(a, d) / 3 * 4);
                if (!d->tangents) {
                    v->draw_count++;
                    goto oom;
                }
            }
            v->draw_count++;
        }
    }
    /* One scratch buffer, the largest any primitive needs, so posing allocates nothing. */
    marey_pose_options po;
    memset(&po, 0, sizeof po);
    po.method = skinning == MAREY_VIEW_SKIN_DQS ? MAREY_SKINNING_DQS : MAREY_SKINNING_LBS;
    for (uint32_t i = 0; i < v->draw_count; i++) {
        size_t need = marey_pose_primitive_scratch_size(a, v->draws[i].node, v->draws[i].primitive, &po);
        if (need > v->scratch_size) v->scratch_size = need;
    }
    v->scratch = marey_alloc(NULL, v->scratch_size ? v->scratch_size : 1);
    v->order = zalloc(n * sizeof *v->order);
    v->depth = zalloc(n * sizeof *v->depth);
    if (!v->scratch || !v->order || !v->depth) goto oom;
    if (make_materials(v) != MAREY_OK) goto oom;
    /* Bones: the joints of the skins, or every node when there is no skin (BVH). */
    if (a->skin_count) {
        for (uint32_t s = 0; s < a->skin_count; s++)
            for (uint32_t j = 0; j < a->skins[s].joint_count; j++)
                if (a->skins[s].joints[j] < joints) v->is_bone[a->skins[s].joints[j]] = true;
    } else {
        for (uint32_t j = 0; j < joints; j++) v->is_bone[j] = a->nodes[a->joint_nodes[j]].in_scene;
    }
    return marey_view_pose(v, 0, error);
oom:
    marey_view_reset(v);
    return MAREY_ERROR_OUT_OF_MEMORY;
}

marey_vec3 marey_view_joint_position(const marey_view *v, uint32_t j)
{
    const float *m = v->player.model[j].m;
    return marey_vec3_add(marey_vec3_make(m[12], m[13], m[14]), v->offset);
}

/* Morph (node weights override mesh weights), then skinning or the node's world matrix,
 * by the skinning module (the glTF rules; weights renormalised as viewers do). */
static bool gpu_skinnable(const marey_view *v, const marey_view_drawable *d)
{
    const marey_node *node = &v->asset->nodes[d->node];
    const marey_primitive *p = &v->asset->meshes[node->mesh].primitives[d->primitive];
    return v->skinning == MAREY_VIEW_SKIN_GPU && node->skin >= 0 && p->influence_count &&
           p->influence_count <= 8 && p->target_count <= 64;
}

static void pose_drawable(marey_view *v, marey_view_drawable *d)
{
    if (v->skip_cpu_skinning && gpu_skinnable(v, d)) return;
    marey_pose_options po;
    memset(&po, 0, sizeof po);
    po.method = v->skinning == MAREY_VIEW_SKIN_DQS ? MAREY_SKINNING_DQS : MAREY_SKINNING_LBS;
    const marey_primitive *p = &v->asset->meshes[v->asset->nodes[d->node].mesh].primitives[d->primitive];
    if (marey_pose_primitive(v->asset, v->player.model, &v->player.morph, d->node, d->primitive, &po,
                             d->positions, p->normals ? d->normals : NULL, v->scratch,
                             v->scratch_size, NULL) != MAREY_OK) {
        /* Invalid skin data was refused at load; keep the rest shape rather than garbage. */
        memcpy(d->positions, p->positions, sizeof(float) * 3 * p->vertex_count);
    }
    if (d->tangents) {
        /* A rigid primitive: its tangents turn with its node (the world matrix's 3 × 3). */
        const float *m = v->player.model[v->asset->nodes[d->node].joint].m;
        for (uint32_t i = 0; i < p->vertex_count; i++) {
            const float *t = p->tangents + 4 * i;
            float *o = d->tangents + 4 * i;
            for (int k = 0; k < 3; k++) o[k] = m[k] * t[0] + m[4 + k] * t[1] + m[8 + k] * t[2];
            o[3] = t[3];
        }
    }
    if (v->offset.x != 0 || v->offset.y != 0 || v->offset.z != 0)
        for (uint32_t i = 0; i < p->vertex_count; i++) {
            d->positions[3 * i] += v->offset.x;
            d->positions[3 * i + 1] += v->offset.y;
            d->positions[3 * i + 2] += v->offset.z;
        }
}

static void pose_meshes(marey_view *v);

/* A Z-up asset (URDF) stands upright in the view's Y-up world: world = Rx(−90°) · model,
 * (x, y, z) → (x, z, −y), on every world matrix (marey/asset.h, marey_up_axis). */
static void upright(marey_view *v)
{
    if (v->asset->up_axis != MAREY_UP_Z) return;
    for (uint32_t j = 0; j < v->asset->skeleton.joint_count; j++) {
        float *m = v->player.model[j].m;
        for (int c = 0; c < 4; c++) {
            float y = m[4 * c + 1], z = m[4 * c + 2];
            m[4 * c + 1] = z, m[4 * c + 2] = -y;
        }
    }
}

marey_result marey_view_pose(marey_view *v, float t, marey_error *error)
{
    (void)error;
    marey_player_evaluate(&v->player, v->clip, t, MAREY_CLIP_CLAMP);
    upright(v);
    pose_meshes(v);
    return MAREY_OK;
}

marey_result marey_view_pose_current(marey_view *v, marey_error *error)
{
    (void)error;
    marey_player_update_model(&v->player);
    upright(v);
    pose_meshes(v);
    return MAREY_OK;
}

static void pose_meshes(marey_view *v)
{
    for (uint32_t i = 0; i < v->draw_count; i++) pose_drawable(v, &v->draws[i]);
    const marey_skeleton *s = &v->asset->skeleton;
    v->bone_count = 0;
    v->joint_point_count = 0;
    for (uint32_t j = 0; j < s->joint_count; j++) {
        marey_vec3 p = marey_view_joint_position(v, j);
        if (v->is_bone[j]) memcpy(v->joint_points + 3 * v->joint_point_count++, &p, 12);
        int32_t parent = s->parents[j];
        if (v->is_bone[j] && parent >= 0 && v->is_bone[parent]) {
            marey_vec3 q = marey_view_joint_position(v, (uint32_t)parent);
            float *seg = v->bone_segments + 6 * v->bone_count++;
            memcpy(seg, &q, 12);
            memcpy(seg + 3, &p, 12);
        }
    }
}

void marey_view_extend_bounds(const marey_view *v, marey_vec3 *min, marey_vec3 *max)
{
    bool any = false;
    for (uint32_t i = 0; i < v->draw_count; i++) {
        const marey_view_drawable *d = &v->draws[i];
        const marey_primitive *p = &v->asset->meshes[v->asset->nodes[d->node].mesh].primitives[d->primitive];
        for (uint32_t k = 0; k < p->vertex_count; k++) {
            marey_vec3 q = marey_vec3_make(d->positions[3 * k], d->positions[3 * k + 1], d->positions[3 * k + 2]);
            *min = marey_vec3_min(*min, q);
            *max = marey_vec3_max(*max, q);
            any = true;
        }
    }
    if (any) return;
    for (uint32_t j = 0; j < v->asset->skeleton.joint_count; j++) {
        if (!v->is_bone[j]) continue;
        marey_vec3 q = marey_view_joint_position(v, j);
        *min = marey_vec3_min(*min, q);
        *max = marey_vec3_max(*max, q);
    }
}

void marey_view_animated_bounds(marey_view *v, float t0, float t1, marey_vec3 *min, marey_vec3 *max)
{
    *min = marey_vec3_make(INFINITY, INFINITY, INFINITY);
    *max = marey_vec3_make(-INFINITY, -INFINITY, -INFINITY);
    int n = t1 > t0 ? 24 : 1;
    for (int i = 0; i < n; i++) {
        marey_view_pose(v, n > 1 ? t0 + (t1 - t0) * (float)i / (float)(n - 1) : t0, NULL);
        marey_view_extend_bounds(v, min, max);
    }
    if (!(min->x <= max->x)) *min = *max = marey_vec3_make(0, 0, 0);
}

marey_view_orbit marey_view_orbit_frame(marey_vec3 min, marey_vec3 max, float aspect)
{
    marey_camera c = marey_camera_frame_box(min, max, aspect, marey_radians(35), marey_radians(15), 0.08f);
    marey_view_orbit o;
    memset(&o, 0, sizeof o);
    o.target = c.target;
    o.distance = marey_vec3_distance(c.eye, c.target);
    o.azimuth = marey_radians(35);
    o.elevation = marey_radians(15);
    o.fovy = c.fovy;
    o.near_k = o.distance > 0 ? c.znear / o.distance : 0;
    o.far_k = o.distance > 0 ? c.zfar / o.distance : 0;
    return o;
}

marey_camera marey_view_orbit_camera(const marey_view_orbit *o)
{
    marey_camera c;
    memset(&c, 0, sizeof c);
    marey_vec3 back = marey_vec3_make(sinf(o->azimuth) * cosf(o->elevation), sinf(o->elevation),
                                      cosf(o->azimuth) * cosf(o->elevation));
    c.eye = marey_vec3_add(o->target, marey_vec3_scale(back, o->distance));
    c.target = o->target;
    c.up = marey_vec3_make(0, 1, 0);
    c.fovy = o->fovy;
    c.znear = o->near_k * o->distance;
    c.zfar = o->far_k * o->distance;
    return c;
}

void marey_view_orbit_turn(marey_view_orbit *o, float dx, float dy)
{
    o->azimuth -= dx * 0.01f;
    o->elevation += dy * 0.01f;
    const float lim = marey_radians(89);
    o->elevation = o->elevation > lim ? lim : o->elevation < -lim ? -lim : o->elevation;
}

void marey_view_orbit_zoom(marey_view_orbit *o, float steps)
{
    o->distance *= powf(0.9f, steps);
    if (o->distance < 1e-4f) o->distance = 1e-4f;
}

/* The rest mesh of a skinned primitive on the renderer's GPU, with its weights
 * renormalised as marey_pose_primitive does (w / Σ w, all-zero → the first influence). */
static marey_result make_gpu_mesh(marey_view *v, marey_view_drawable *d, marey_renderer *r,
                                  marey_error *error)
{
    const marey_asset *a = v->asset;
    const marey_node *node = &a->nodes[d->node];
    const marey_primitive *p = &a->meshes[node->mesh].primitives[d->primitive];
    const marey_skin *skin = &a->skins[node->skin];
    uint32_t n = p->vertex_count, c = p->influence_count;
    const size_t wbytes = sizeof(float) * (size_t)n * c;
    float *w = marey_alloc(NULL, wbytes);
    d->palette = marey_alloc(NULL, palette_bytes(a, d));
    if (!w || !d->palette) {
        marey_free(NULL, w, wbytes);
        return mareyi_fail(error, MAREY_ERROR_OUT_OF_MEMORY, "out of memory");
    }
    for (uint32_t i = 0; i < n; i++) {
        float sum = 0;
        for (uint32_t k = 0; k < c; k++) sum += p->weights[i * c + k];
        for (uint32_t k = 0; k < c; k++)
            w[i * c + k] = sum > 0 ? p->weights[i * c + k] / sum : (k == 0 ? 1.0f : 0.0f);
    }
    marey_skin_gpu_mesh gm;
    memset(&gm, 0, sizeof gm);
    gm.vertex_count = n;
    gm.positions = p->positions;
    gm.normals = p->normals;
    gm.influence_count = c;
    gm.joints = p->joints;
    gm.weights = w;
    gm.joint_count = skin->joint_count;
    gm.target_count = p->target_count;
    gm.targets = p->targets;
    gm.texcoords = p->texcoords;
    gm.texcoords1 = p->texcoords1;
    gm.colors = p->colors;
    marey_result res = marey_render_skinned_create(r, &gm, &d->gpu, error);
    marey_free(NULL, w, wbytes);
    return res;
}

static marey_result draw_gpu(marey_view *v, marey_view_drawable *d, marey_renderer *r, float opacity,
                             const float *color_override, const marey_render_material *material, bool shadow,
                             marey_error *error)
{
    if (v->gpu_renderer && v->gpu_renderer != r)
        return mareyi_fail(error, MAREY_ERROR_INVALID_ARGUMENT,
                           "a view draws its GPU-skinned meshes (and its textures) with one renderer only");
    v->gpu_renderer = r;
    if (!d->gpu) {
        marey_result res = make_gpu_mesh(v, d, r, error);
        if (res != MAREY_OK) return res;
    }
    const marey_asset *a = v->asset;
    const marey_node *node = &a->nodes[d->node];
    const marey_skin *skin = &a->skins[node->skin];
    marey_fk_skin_matrices(v->player.model, skin->joints, skin->inverse_bind, skin->joint_count, d->palette);
    for (uint32_t j = 0; j < skin->joint_count; j++) { /* the view's offset, T(offset) · M_j */
        d->palette[j].m[12] += v->offset.x;
        d->palette[j].m[13] += v->offset.y;
        d->palette[j].m[14] += v->offset.z;
    }
    marey_draw_skinned ds;
    memset(&ds, 0, sizeof ds);
    ds.mesh = d->gpu;
    ds.method = MAREY_SKINNING_LBS;
    ds.matrices = d->palette;
    ds.morph_weights = marey_player_node_weights(&v->player, d->node);
    ds.indices = d->indices;
    ds.index_count = d->index_count;
    memcpy(ds.color, color_override ? color_override : d->color, sizeof ds.color);
    ds.material = color_override ? NULL : material;
    ds.opacity = opacity;
    ds.no_shadow = !shadow;
    return marey_render_skinned(r, &ds, error);
}

/* The material of a drawable, as this renderer can draw it: the view's, or a copy without
 * textures when the view's textures live on another renderer. NULL: none. */
static const marey_render_material *drawable_material(const marey_view *v, const marey_view_drawable *d,
                                                      const marey_renderer *r, marey_render_material *copy)
{
    int32_t m = v->asset->meshes[v->asset->nodes[d->node].mesh].primitives[d->primitive].material;
    if (m < 0 || (uint32_t)m >= v->asset->material_count) return NULL;
    const marey_render_material *mat = &v->materials[m];
    if (!v->textures || v->gpu_renderer == r) return mat;
    *copy = *mat;
    copy->base_color_texture.texture = copy->metallic_roughness_texture.texture = NULL;
    copy->normal_texture.texture = copy->occlusion_texture.texture = copy->emissive_texture.texture = NULL;
    return copy;
}

static bool drawable_blends(const marey_view *v, const marey_view_drawable *d)
{
    int32_t m = v->asset->meshes[v->asset->nodes[d->node].mesh].primitives[d->primitive].material;
    return m >= 0 && (uint32_t)m < v->asset->material_count && v->asset->materials[m].alpha_mode == MAREY_ALPHA_BLEND;
}

/* The draw order: the opaque and masked primitives in file order, then the BLEND ones
 * from the farthest to the nearest (their centroids' depth along the view; insertion sort:
 * few such primitives, no allocation). */
static uint32_t draw_order(marey_view *v, const marey_renderer *r)
{
    uint32_t n = 0, first_blend;
    for (uint32_t i = 0; i < v->draw_count; i++)
        if (!drawable_blends(v, &v->draws[i])) v->order[n++] = i;
    first_blend = n;
    for (uint32_t i = 0; i < v->draw_count; i++) {
        const marey_view_drawable *d = &v->draws[i];
        if (!drawable_blends(v, d)) continue;
        const marey_primitive *p = &v->asset->meshes[v->asset->nodes[d->node].mesh].primitives[d->primitive];
        double c[3] = {0, 0, 0};
        for (uint32_t k = 0; k < p->vertex_count; k++)
            for (int j = 0; j < 3; j++) c[j] += d->positions[3 * k + j];
        float inv = p->vertex_count ? 1.0f / (float)p->vertex_count : 0;
        float depth = marey_render_depth(r, marey_vec3_make((float)c[0] * inv, (float)c[1] * inv, (float)c[2] * inv));
        uint32_t k = n++;
        while (k > first_blend && v->depth[k - 1] < depth) {
            v->order[k] = v->order[k - 1];
            v->depth[k] = v->depth[k - 1];
            k--;
        }
        v->order[k] = i;
        v->depth[k] = depth;
    }
    return n;
}

marey_result marey_view_draw(marey_view *v, marey_renderer *r, float opacity,
                            const float *color_override, bool shadow, marey_error *error)
{
    if (!v->textures_made) make_textures(v, r);
    uint32_t count = draw_order(v, r);
    for (uint32_t o = 0; o < count; o++) {
        marey_view_drawable *d = &v->draws[v->order[o]];
        const marey_primitive *p = &v->asset->meshes[v->asset->nodes[d->node].mesh].primitives[d->primitive];
        marey_render_material copy;
        const marey_render_material *mat = color_override ? NULL : drawable_material(v, d, r, &copy);
        if (gpu_skinnable(v, d)) {
            marey_result res = draw_gpu(v, d, r, opacity, color_override, mat, shadow, error);
            if (res != MAREY_ERROR_UNSUPPORTED) {
                if (res != MAREY_OK) return res;
                continue;
            }
            /* the wire style: draw the CPU-posed vertices instead */
            if (v->skip_cpu_skinning) {
                v->skip_cpu_skinning = false;
                pose_drawable(v, d);
                v->skip_cpu_skinning = true;
            }
        }
        marey_draw_mesh m;
        memset(&m, 0, sizeof m);
        m.positions = d->positions;
        m.normals = p->normals ? d->normals : NULL;
        m.vertex_count = p->vertex_count;
        m.indices = d->indices;
        m.index_count = d->index_count;
        memcpy(m.color, color_override ? color_override : d->color, sizeof m.color);
        m.opacity = opacity;
        m.no_shadow = !shadow;
        m.material = mat;
        if (!color_override) m.colors = p->colors; /* glTF's default material: white × COLOR_0 */
        if (mat) {
            m.texcoords = p->texcoords;
            m.texcoords1 = p->texcoords1;
            m.tangents = d->tangents;
        }
        marey_result res = marey_render_mesh(r, &m, error);
        if (res != MAREY_OK) return res;
    }
    return MAREY_OK;
}

marey_result marey_view_draw_skeleton(marey_view *v, marey_renderer *r, float opacity,
                                     marey_error *error)
{
    float bone[4] = {0.10f, 0.35f, 0.85f, opacity};
    float joint[4] = {0.95f, 0.55f, 0.10f, opacity};
    marey_result res = marey_render_lines(r, v->bone_segments, v->bone_count, bone, 3.0f, true, error);
    if (res != MAREY_OK) return res;
    return marey_render_points(r, v->joint_points, v->joint_point_count, joint, 7.0f, true, error);
}
