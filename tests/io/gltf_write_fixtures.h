/* Small assets built in code for the glTF writer's tests (unit and validator). */
#ifndef MAREY_TEST_GLTF_WRITE_FIXTURES_H
#define MAREY_TEST_GLTF_WRITE_FIXTURES_H

#include "marey/asset.h"
#include "marey/curve.h"
#include "marey/gltf.h"

#include <string.h>

#define FX_NEW(asset, type, n) ((type *)marey_arena_array(&(asset)->arena, (n), sizeof(type)))

static float *fx_floats(marey_asset *a, const float *v, size_t n)
{
    float *p = FX_NEW(a, float, n);
    memcpy(p, v, n * sizeof *p);
    return p;
}

/* A curve whose arrays live in the asset's arena. */
static marey_curve fx_curve(marey_asset *a, marey_curve_type type, uint32_t dim, uint32_t n,
                            const float *times, const float *values, marey_interp interp)
{
    marey_curve c;
    memset(&c, 0, sizeof c);
    c.type = type;
    c.dim = dim;
    c.key_count = n;
    c.times = fx_floats(a, times, n);
    c.values = fx_floats(a, values, (size_t)n * dim);
    c.interp = interp;
    return c;
}

/* Nodes: 0 "hip" (root joint), 1 "knee" (child of 0), 2 "skinned" (root, mesh 0, skin 0),
 * 3 "morph" (root, mesh 1 with 2 targets), 4 "hidden" (root, not in the scene).
 * Mesh 0: a quad (4 vertices, 6 indices) skinned to 2 joints. Mesh 1: a triangle with two
 * morph targets "up" and "side". One clip "all" with a track of each interpolation. */
static marey_asset *fx_skinned_asset(void)
{
    marey_asset *a = marey_asset_create(NULL);
    a->format = MAREY_FORMAT_GLTF;
    a->node_count = 5;
    a->nodes = FX_NEW(a, marey_node, 5);
    const char *names[5] = {"hip", "knee", "skinned", "morph", "hidden"};
    int32_t parents[5] = {-1, 0, -1, -1, -1};
    marey_transform rest[5];
    for (int i = 0; i < 5; i++) {
        a->nodes[i].name = marey_arena_strdup(&a->arena, names[i]);
        a->nodes[i].parent = parents[i];
        a->nodes[i].mesh = -1;
        a->nodes[i].skin = -1;
        a->nodes[i].in_scene = i != 4;
        rest[i] = marey_transform_identity();
    }
    rest[0].translation = marey_vec3_make(0, 1, 0);
    rest[1].translation = marey_vec3_make(0, 0.5f, 0);
    rest[1].rotation = marey_quat_make(0, 0, 0.38268343f, 0.92387953f);
    rest[3].scale = marey_vec3_make(2, 2, 2);
    rest[4].translation = marey_vec3_make(5, 0, 0);
    a->nodes[2].mesh = 0;
    a->nodes[2].skin = 0;
    a->nodes[3].mesh = 1;
    marey_asset_build_skeleton(a, rest, NULL);

    a->mesh_count = 2;
    a->meshes = FX_NEW(a, marey_mesh, 2);
    /* mesh 0: skinned quad */
    marey_mesh *m = &a->meshes[0];
    m->name = marey_arena_strdup(&a->arena, "quad");
    m->primitive_count = 1;
    m->primitives = FX_NEW(a, marey_primitive, 1);
    marey_primitive *p = &m->primitives[0];
    static const float pos[12] = {-0.5f, 0, 0, 0.5f, 0, 0, 0.5f, 1.5f, 0, -0.5f, 1.5f, 0};
    static const float nrm[12] = {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    static const float uv[8] = {0, 0, 1, 0, 1, 1, 0, 1};
    static const float wts[16] = {1, 0, 0, 0, 0.75f, 0.25f, 0, 0, 0.5f, 0.5f, 0, 0, 0, 1, 0, 0};
    static const uint16_t jts[16] = {0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0};
    static const uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    p->mode = MAREY_PRIMITIVE_TRIANGLES;
    p->vertex_count = 4;
    p->positions = fx_floats(a, pos, 12);
    p->normals = fx_floats(a, nrm, 12);
    p->texcoords = fx_floats(a, uv, 8);
    p->influence_count = 4;
    p->weights = fx_floats(a, wts, 16);
    p->joints = FX_NEW(a, uint16_t, 16);
    memcpy(p->joints, jts, sizeof jts);
    p->index_count = 6;
    p->indices = FX_NEW(a, uint32_t, 6);
    memcpy(p->indices, idx, sizeof idx);
    p->material = 0;
    /* mesh 1: morph triangle */
    m = &a->meshes[1];
    m->name = marey_arena_strdup(&a->arena, "tri");
    m->primitive_count = 1;
    m->primitives = FX_NEW(a, marey_primitive, 1);
    p = &m->primitives[0];
    static const float tpos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    static const float up[9] = {0, 0, 0, 0, 0, 0, 0, 0.5f, 0};
    static const float side[9] = {0, 0, 0, 0.25f, 0, 0, 0, 0, 0};
    static const float dn[9] = {0, 0, 0, 0, 0.1f, 0, 0, 0, 0};
    p->mode = MAREY_PRIMITIVE_TRIANGLES;
    p->vertex_count = 3;
    p->positions = fx_floats(a, tpos, 9);
    p->normals = fx_floats(a, nrm, 9);
    p->material = -1;
    p->target_count = 2;
    p->targets = FX_NEW(a, marey_morph_target, 2);
    p->targets[0].name = marey_arena_strdup(&a->arena, "up");
    p->targets[0].positions = fx_floats(a, up, 9);
    p->targets[0].normals = fx_floats(a, dn, 9);
    p->targets[1].name = marey_arena_strdup(&a->arena, "side");
    p->targets[1].positions = fx_floats(a, side, 9);
    m->weight_count = 2;
    static const float mw[2] = {0.25f, 0};
    m->weights = fx_floats(a, mw, 2);

    /* skin over hip and knee, bind pose = rest pose: inverse of the joints' model matrices */
    a->skin_count = 1;
    a->skins = FX_NEW(a, marey_skin, 1);
    marey_skin *s = &a->skins[0];
    s->name = marey_arena_strdup(&a->arena, "legs");
    s->joint_count = 2;
    s->joints = FX_NEW(a, uint32_t, 2);
    s->joints[0] = a->nodes[0].joint;
    s->joints[1] = a->nodes[1].joint;
    s->inverse_bind = FX_NEW(a, marey_mat4, 2);
    marey_mat4 m0 = marey_transform_to_mat4(rest[0]);
    marey_mat4 m1 = marey_mat4_mul(m0, marey_transform_to_mat4(rest[1]));
    marey_mat4_inverse(m0, &s->inverse_bind[0]);
    marey_mat4_inverse(m1, &s->inverse_bind[1]);
    /* The validator wants an exact (0 0 0 1) last row. */
    for (int j = 0; j < 2; j++) {
        s->inverse_bind[j].m[3] = s->inverse_bind[j].m[7] = s->inverse_bind[j].m[11] = 0;
        s->inverse_bind[j].m[15] = 1;
    }
    s->skeleton_root = (int32_t)a->nodes[0].joint;

    a->material_count = 1;
    a->materials = FX_NEW(a, marey_material, 1);
    marey_material *mat = &a->materials[0];
    mat->name = marey_arena_strdup(&a->arena, "skin");
    mat->base_color[0] = 0.8f;
    mat->base_color[1] = 0.5f;
    mat->base_color[2] = 0.25f;
    mat->base_color[3] = 1;
    mat->base_color_texture.texture = -1;
    mat->metallic_roughness_texture.texture = -1;
    mat->normal_texture.texture = -1;
    mat->occlusion_texture.texture = -1;
    mat->emissive_texture.texture = -1;
    mat->emissive_strength = 1;
    mat->metallic = 0;
    mat->roughness = 0.5f;
    mat->alpha_mode = MAREY_ALPHA_OPAQUE;
    mat->alpha_cutoff = 0.5f;
    mat->double_sided = true;

    /* The clip: a track of each interpolation. */
    a->clip_count = 1;
    a->clips = FX_NEW(a, marey_clip, 1);
    marey_clip *c = &a->clips[0];
    c->name = marey_arena_strdup(&a->arena, "all");
    c->duration = 1;
    c->track_count = 6;
    c->tracks = FX_NEW(a, marey_track, 6);
    static const float t3[3] = {0, 0.5f, 1};
    /* 0: STEP translation of the knee */
    static const float step_v[9] = {0, 0.5f, 0, 0.1f, 0.5f, 0, 0, 0.6f, 0};
    c->tracks[0].joint = a->nodes[1].joint;
    c->tracks[0].path = MAREY_TRACK_TRANSLATION;
    c->tracks[0].curve = fx_curve(a, MAREY_CURVE_SCALAR, 3, 3, t3, step_v, MAREY_INTERP_STEP);
    /* 1: LINEAR rotation of the knee */
    static const float rot_v[12] = {0, 0, 0.38268343f, 0.92387953f, 0, 0, 0, 1,
                                    0, 0, -0.38268343f, 0.92387953f};
    c->tracks[1].joint = a->nodes[1].joint;
    c->tracks[1].path = MAREY_TRACK_ROTATION;
    c->tracks[1].curve = fx_curve(a, MAREY_CURVE_QUAT, 4, 3, t3, rot_v, MAREY_INTERP_LINEAR);
    /* 2: HERMITE scale of the hip, with unequal in and out tangents */
    static const float sc_v[9] = {1, 1, 1, 1.5f, 1, 1, 1, 1, 1};
    static const float sc_in[9] = {0, 0, 0, 0.5f, 0, 0, -1, 0, 0};
    static const float sc_out[9] = {2, 0, 0, -0.5f, 0, 0, 0, 0, 0};
    c->tracks[2].joint = a->nodes[0].joint;
    c->tracks[2].path = MAREY_TRACK_SCALE;
    c->tracks[2].curve = fx_curve(a, MAREY_CURVE_SCALAR, 3, 3, t3, sc_v, MAREY_INTERP_HERMITE);
    c->tracks[2].curve.in_tangents = fx_floats(a, sc_in, 9);
    c->tracks[2].curve.out_tangents = fx_floats(a, sc_out, 9);
    /* 3: BEZIER translation of the hip (ease in-out handles) */
    static const float bz_v[9] = {0, 1, 0, 0, 1.25f, 0, 0.5f, 1, 0};
    c->tracks[3].joint = a->nodes[0].joint;
    c->tracks[3].path = MAREY_TRACK_TRANSLATION;
    c->tracks[3].curve = fx_curve(a, MAREY_CURVE_SCALAR, 3, 3, t3, bz_v, MAREY_INTERP_BEZIER);
    float *h = FX_NEW(a, float, 3 * 3 * 4);
    marey_curve_handles_ease(t3, bz_v, 3, 3, MAREY_EASE_IN_OUT, h);
    c->tracks[3].curve.handles = h;
    /* 4: SQUAD rotation of the hip */
    static const float t4[4] = {0, 0.25f, 0.75f, 1};
    float sq_v[16];
    for (int k = 0; k < 4; k++) {
        marey_quat q = marey_quat_from_axis_angle(marey_vec3_make(0.3f, 1, 0.2f),
                                                  0.6f * (float)k - 0.2f * (float)(k * k));
        sq_v[4 * k] = q.x, sq_v[4 * k + 1] = q.y, sq_v[4 * k + 2] = q.z, sq_v[4 * k + 3] = q.w;
    }
    c->tracks[4].joint = a->nodes[0].joint;
    c->tracks[4].path = MAREY_TRACK_ROTATION;
    c->tracks[4].curve = fx_curve(a, MAREY_CURVE_QUAT, 4, 4, t4, sq_v, MAREY_INTERP_SQUAD);
    /* 5: LINEAR morph weights */
    static const float mw_v[6] = {0, 0, 1, 0.5f, 0, 1};
    c->tracks[5].joint = a->nodes[3].joint;
    c->tracks[5].path = MAREY_TRACK_WEIGHTS;
    c->tracks[5].curve = fx_curve(a, MAREY_CURVE_SCALAR, 2, 3, t3, mw_v, MAREY_INTERP_LINEAR);
    return a;
}

/* Encoded images for the writer: io copies them and never decodes them, so a signature and
 * a few bytes stand for a PNG and a JPEG. */
#define FX_PNG_BYTES {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A, 0, 1, 2, 3, 4}
#define FX_JPEG_BYTES {0xFF, 0xD8, 0xFF, 0xE0, 9, 8, 7}

static inline marey_texture_ref fx_tex_ref(int32_t texture, uint32_t texcoord, float scale)
{
    marey_texture_ref r;
    memset(&r, 0, sizeof r);
    r.texture = texture;
    r.texcoord = texcoord;
    r.scale = scale;
    r.uv_scale[0] = r.uv_scale[1] = 1;
    return r;
}

/* Adds to the fixture asset: images 0 (PNG, with its MIME type), 1 (JPEG, type left to its
 * signature), 2 (no bytes: left out by the writer); samplers 0 (NEAREST, clamp/mirror) and
 * 1 (all defaults); textures 0 (image 0, sampler 0), 1 (image 1, no sampler), 2 (image 2);
 * every texture reference of material 0 (base colour with KHR_texture_transform on set 1),
 * emissive factor and strength, unlit; TEXCOORD_1 and COLOR_0 on the quad. */
static inline void fx_add_textures(marey_asset *a)
{
    static const uint8_t fx_png_bytes[] = FX_PNG_BYTES, fx_jpeg_bytes[] = FX_JPEG_BYTES;
    a->image_count = 3;
    a->images = FX_NEW(a, marey_image, 3);
    a->images[0].name = marey_arena_strdup(&a->arena, "checker");
    a->images[0].mime_type = marey_arena_strdup(&a->arena, "image/png");
    uint8_t *png = FX_NEW(a, uint8_t, sizeof fx_png_bytes);
    memcpy(png, fx_png_bytes, sizeof fx_png_bytes);
    a->images[0].data = png;
    a->images[0].size = sizeof fx_png_bytes;
    uint8_t *jpg = FX_NEW(a, uint8_t, sizeof fx_jpeg_bytes);
    memcpy(jpg, fx_jpeg_bytes, sizeof fx_jpeg_bytes);
    a->images[1].data = jpg;
    a->images[1].size = sizeof fx_jpeg_bytes;
    a->images[2].uri = marey_arena_strdup(&a->arena, "missing.png");
    a->sampler_count = 2;
    a->samplers = FX_NEW(a, marey_sampler, 2);
    a->samplers[0].mag_filter = MAREY_FILTER_NEAREST;
    a->samplers[0].min_filter = MAREY_FILTER_LINEAR_MIPMAP_NEAREST;
    a->samplers[0].wrap_s = MAREY_WRAP_CLAMP_TO_EDGE;
    a->samplers[0].wrap_t = MAREY_WRAP_MIRRORED_REPEAT;
    a->texture_count = 3;
    a->textures = FX_NEW(a, marey_texture, 3);
    a->textures[0].source = 0;
    a->textures[0].sampler = 0;
    a->textures[0].name = marey_arena_strdup(&a->arena, "base");
    a->textures[1].source = 1;
    a->textures[1].sampler = -1;
    a->textures[2].source = 2;
    a->textures[2].sampler = 1;
    marey_material *m = &a->materials[0];
    m->base_color_texture = fx_tex_ref(0, 1, 1);
    m->base_color_texture.has_transform = true;
    m->base_color_texture.offset[0] = 0.5f;
    m->base_color_texture.offset[1] = -0.25f;
    m->base_color_texture.rotation = 0.75f;
    m->base_color_texture.uv_scale[0] = 2;
    m->base_color_texture.uv_scale[1] = 4;
    m->metallic_roughness_texture = fx_tex_ref(1, 0, 1);
    m->normal_texture = fx_tex_ref(1, 0, 0.5f);
    m->occlusion_texture = fx_tex_ref(0, 1, 0.25f);
    m->emissive_texture = fx_tex_ref(2, 0, 1);
    m->emissive[0] = 1;
    m->emissive[1] = 0.5f;
    m->emissive[2] = 0.125f;
    m->emissive_strength = 3;
    m->unlit = true;
    m->alpha_mode = MAREY_ALPHA_MASK;
    m->alpha_cutoff = 0.25f;
    marey_primitive *p = &a->meshes[0].primitives[0];
    static const float uv1[8] = {0.5f, 0.5f, 1, 0.5f, 1, 1, 0.5f, 1};
    static const float col[16] = {1, 0, 0, 1, 0, 1, 0, 0.5f, 0, 0, 1, 1, 0.25f, 0.5f, 0.75f, 1};
    p->texcoords1 = fx_floats(a, uv1, 8);
    p->colors = fx_floats(a, col, 16);
}

#endif
