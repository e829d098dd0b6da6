/* marey/render.h — headless OpenGL ES 3 rendering through EGL.
 *
 * The renderer opens a surfaceless EGL display (Mesa's llvmpipe on a server, the GPU's
 * driver on a workstation), draws into an offscreen multisampled framebuffer and reads
 * the pixels back as RGBA rows, top to bottom. Nothing needs a window.
 *
 * A frame is: marey_render_begin (camera, style), any number of meshes, lines and
 * points, then marey_render_end, which returns the image. Meshes take positions (and
 * optionally normals and per-vertex colours) in world space, or a model matrix.
 * Styles:
 *   SHADED  physically based: the glTF metallic-roughness BRDF (GGX distribution,
 *           Smith/Schlick-GGX geometry, Schlick Fresnel) under a key light and a fill,
 *           image-based ambient from an analytic sky/ground gradient, tone mapped and
 *           sRGB-encoded; a ground plane with a grid and a planar shadow of every mesh;
 *   INK     "digital ink and paint": flat two-tone fills in the surface's (textured)
 *           colour and black outlines (the back faces pushed out along the normals by a
 *           constant screen width);
 *   WIRE    triangle edges only;
 *   UNLIT   base colour × texture × vertex colour, sRGB-encoded, nothing else.
 *
 * Materials (marey_render_material) follow glTF 2.0's: textures are made once with
 * marey_render_texture_create (the renderer owns them until marey_render_texture_destroy)
 * and referenced by the meshes drawn. Surfaces are drawn as they come: draw the
 * alphaMode BLEND ones after the opaque ones, back to front (marey_view_draw does).
 */
#ifndef MAREY_RENDER_H
#define MAREY_RENDER_H

#include "marey/asset.h"
#include "marey/core.h"
#include "marey/math.h"
#include "marey/skin.h"
#include "marey/skin_gpu.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum marey_render_style {
    MAREY_STYLE_SHADED = 0,
    MAREY_STYLE_INK,
    MAREY_STYLE_WIRE,
    MAREY_STYLE_UNLIT, /* each surface in its own colour, no lighting: what the asset's
                          colours are, as an artist checks them (glTF's KHR_materials_unlit) */
    MAREY_STYLE_COUNT
} marey_render_style;

/* "shaded", "ink", "wire", "unlit" ↔ style. */
MAREY_API const char *marey_render_style_name(marey_render_style style);
MAREY_API bool marey_render_style_parse(const char *name, marey_render_style *out);

typedef struct marey_camera {
    marey_vec3 eye, target, up; /* up (0,0,0) means +Y */
    float fovy;                 /* vertical field of view, radians; 0 = 40° */
    float znear, zfar;          /* 0 = derived from the distance to the target */
    /* > 0: an orthographic camera whose view volume is 2 ortho_height tall (its width
     * follows the image's aspect ratio), fovy unused; 0: perspective. */
    float ortho_height;
} marey_camera;

/* A camera that frames the box [min, max] for an image of the given aspect ratio,
 * looking from the direction given by azimuth (about +Y, radians, 0 = from +Z) and
 * elevation (radians above the horizon). `margin` 0 = 10% of the size. */
MAREY_API marey_camera marey_camera_frame_box(marey_vec3 min, marey_vec3 max, float aspect,
                                              float azimuth, float elevation, float margin);

/* Zero-initialise: zero means the default. */
typedef struct marey_render_options {
    uint32_t width, height; /* 0 = 960 × 540 */
    uint32_t samples;       /* MSAA samples; 0 = 4, 1 = none */
} marey_render_options;

/* Per-frame settings. Zero-initialise: zero means the default. */
typedef struct marey_frame_settings {
    marey_render_style style;
    float background[4];    /* all zero = a light studio grey */
    bool no_ground;         /* no ground plane, grid or shadows */
    float ground_height;    /* y of the ground plane */
    float grid_spacing;     /* 0 = derived from the camera distance */
    marey_vec3 light_dir;   /* towards the key light; zero = from the upper front left */
} marey_frame_settings;

typedef struct marey_renderer marey_renderer;

/* ---- textures and materials ------------------------------------------------------------ */
typedef struct marey_render_texture marey_render_texture;

/* A texture's pixels and sampling. Zero-initialise: zero means the default (REPEAT, linear
 * filtering with trilinear mipmaps). */
typedef struct marey_render_texture_desc {
    uint32_t width, height;
    const uint8_t *rgba;    /* width × height × 4 bytes, rows top to bottom (glTF's UV origin is
                               the top-left corner, so UVs address it as they are) */
    bool srgb;              /* colour data (base colour, emissive): decoded from sRGB when
                               sampled; false: linear data (normals, metallic-roughness) */
    marey_texture_wrap wrap_s, wrap_t;
    marey_texture_filter mag_filter, min_filter; /* a mipmapped min filter makes the mipmaps */
} marey_render_texture_desc;

/* Uploads a texture (GL_SRGB8_ALPHA8 or GL_RGBA8). Sizes up to 16384 per side. */
MAREY_API marey_result marey_render_texture_create(marey_renderer *renderer,
                                                   const marey_render_texture_desc *desc,
                                                   marey_render_texture **out, marey_error *error);
/* NULL is accepted. */
MAREY_API void marey_render_texture_destroy(marey_renderer *renderer, marey_render_texture *texture);

/* A material's use of a texture. */
typedef struct marey_render_texture_ref {
    const marey_render_texture *texture; /* NULL: none */
    uint32_t texcoord;  /* 0: the mesh's texcoords, 1: its texcoords1 */
    bool has_transform; /* uv' = transform · (u, v, 1), a 3 × 3 column-major matrix
                           (KHR_texture_transform); false: the identity */
    float transform[9];
    float scale;        /* normal map: XY scale; occlusion: strength; unused otherwise */
} marey_render_texture_ref;

/* glTF 2.0 metallic-roughness materials. Not zero-defaulted: start from
 * marey_render_material_default() (glTF's defaults) and change what the asset gives.
 * Factors are linear; base colour = base_color × texture × vertex colour. */
typedef struct marey_render_material {
    float base_color[4];
    marey_render_texture_ref base_color_texture;   /* sRGB */
    float metallic, roughness;
    marey_render_texture_ref metallic_roughness_texture; /* G roughness, B metalness */
    marey_render_texture_ref normal_texture;       /* tangent space */
    marey_render_texture_ref occlusion_texture;    /* R */
    float emissive[3];                             /* × emissive strength, linear */
    marey_render_texture_ref emissive_texture;     /* sRGB */
    marey_alpha_mode alpha_mode;
    float alpha_cutoff;                            /* MASK: alpha below it is cut out */
    bool double_sided;                             /* false: back faces are culled */
    bool unlit;                                    /* KHR_materials_unlit: base colour only */
} marey_render_material;

/* White, metallic 1, roughness 1, no textures, OPAQUE, cut-off 0.5, single-sided (glTF). */
MAREY_API marey_render_material marey_render_material_default(void);

typedef struct marey_draw_mesh {
    const float *positions;   /* vertex_count × 3 (with position_stride bytes apart) */
    size_t position_stride;   /* bytes; 0 = 12 */
    const float *normals;     /* or NULL: smooth normals are computed from the triangles */
    size_t normal_stride;     /* bytes; 0 = 12 */
    const float *colors;      /* vertex_count × 4 RGBA, or NULL to use `color` */
    uint32_t vertex_count;
    const uint32_t *indices;  /* triangle list, or NULL for consecutive triangles */
    uint32_t index_count;
    float color[4];           /* linear RGBA; all zero = a neutral clay colour */
    const marey_mat4 *model;  /* NULL = identity */
    float opacity;            /* 0 = 1 (opaque) */
    bool no_shadow;
    /* With a material: color is ignored (the material's base colour is used) and colors,
     * when given, multiply it. NULL: `color` (or clay), rough dielectric, two-sided. */
    const marey_render_material *material;
    const float *texcoords;   /* vertex_count × 2 (TEXCOORD_0), or NULL */
    const float *texcoords1;  /* vertex_count × 2 (TEXCOORD_1), or NULL */
    const float *tangents;    /* vertex_count × 4 (xyz, w handedness), or NULL: computed from
                                 the positions, normals and the normal map's texcoords when
                                 the material has a normal map */
} marey_draw_mesh;

/* Opens EGL + OpenGL ES 3. Fails with MAREY_ERROR_NO_DEVICE (and says why) when no
 * display or context can be had. */
MAREY_API marey_result marey_renderer_create(const marey_render_options *options,
                                             marey_renderer **out, marey_error *error);
/* The same renderer on the OpenGL ES 3 context current on this thread (a window's, made
 * through EGL, e.g. by GLFW) instead of a headless one of its own: it draws into its own
 * multisampled target as ever, and marey_render_end also copies the resolved picture into
 * the context's framebuffer 0 (the window's back buffer, any format, no multisampling
 * needed), so a window shows exactly what an offscreen renderer reads back. width ×
 * height should be the window framebuffer's size (marey_renderer_resize when it changes);
 * that context must be current whenever the renderer is used and when it is destroyed. */
MAREY_API marey_result marey_renderer_create_current(const marey_render_options *options,
                                                     marey_renderer **out, marey_error *error);
MAREY_API void marey_renderer_destroy(marey_renderer *renderer);
MAREY_API void marey_renderer_size(const marey_renderer *renderer, uint32_t *width, uint32_t *height);
/* A renderer on the caller's context (marey_renderer_create_current) follows its window's size; called
 * between frames. Others keep the size they were made with (MAREY_ERROR_INVALID_ARGUMENT). */
MAREY_API marey_result marey_renderer_resize(marey_renderer *renderer, uint32_t width, uint32_t height,
                                             marey_error *error);
/* "OpenGL ES 3.2 Mesa ... (llvmpipe ...)" */
MAREY_API const char *marey_renderer_description(const marey_renderer *renderer);

MAREY_API marey_result marey_render_begin(marey_renderer *renderer, const marey_camera *camera,
                                          const marey_frame_settings *settings, marey_error *error);
MAREY_API marey_result marey_render_mesh(marey_renderer *renderer, const marey_draw_mesh *mesh,
                                         marey_error *error);
/* Line segments (points[2i], points[2i+1], xyz each) of a constant width in pixels,
 * depth-tested unless on_top. */
MAREY_API marey_result marey_render_lines(marey_renderer *renderer, const float *points,
                                          uint32_t segment_count, const float color[4],
                                          float width_px, bool on_top, marey_error *error);
/* Round dots of a constant diameter in pixels. */
MAREY_API marey_result marey_render_points(marey_renderer *renderer, const float *points,
                                           uint32_t count, const float color[4], float size_px,
                                           bool on_top, marey_error *error);
/* ---- meshes skinned on the GPU ----------------------------------------------------------
 * The skinning vertex shaders (shaders/skin_lbs_vert.glsl, skin_dqs_vert.glsl: the same
 * ones marey_skin_gpu runs with transform feedback) are the vertex stage here: the rest
 * mesh is uploaded once, and each draw sends only the palette and the morph weights.
 * Shaded and ink styles draw the fills (ink outlines need the posed vertices on the
 * CPU); the wire style needs them too, so it is refused here. */
MAREY_API marey_result marey_render_skinned_create(marey_renderer *renderer,
                                                   const marey_skin_gpu_mesh *mesh,
                                                   marey_skin_gpu **out, marey_error *error);
MAREY_API void marey_render_skinned_destroy(marey_renderer *renderer, marey_skin_gpu *mesh);

typedef struct marey_draw_skinned {
    marey_skin_gpu *mesh;           /* from marey_render_skinned_create on this renderer */
    marey_skinning_method method;
    const marey_mat4 *matrices;     /* LBS: skinning matrices M_j (mesh joint_count) */
    const marey_dualquat *dualquats; /* DQS: unit dual quaternions (joint_count) */
    const marey_mat3 *stretch;      /* DQS: scale/shear parts, or NULL when rigid */
    const float *morph_weights;     /* target_count, or NULL */
    const uint32_t *indices;        /* triangle list */
    uint32_t index_count;
    float color[4];                 /* all zero = clay */
    float opacity;                  /* 0 = 1 */
    bool no_shadow;
    /* As marey_draw_mesh's: the texcoords and colours are the skinned mesh's (given to
     * marey_render_skinned_create); a normal map takes its tangent frame from the screen-space
     * derivatives of the position and texcoords. */
    const marey_render_material *material;
} marey_draw_skinned;

MAREY_API marey_result marey_render_skinned(marey_renderer *renderer, const marey_draw_skinned *draw,
                                            marey_error *error);

/* Switches the frame to its overlay pass, for a heads-up display: from here lines and
 * points take pixel coordinates (x right, y down from the top-left corner, z unused), are
 * drawn over everything in the order given, and meshes are refused. Called after
 * marey_render_end instead, it opens a frame over the picture just finished (not cleared),
 * to be ended again. */
MAREY_API marey_result marey_render_overlay_begin(marey_renderer *renderer, marey_error *error);

/* The depth of world point p in the frame begun: its distance from the eye along the view
 * direction (for drawing translucent surfaces back to front). */
MAREY_API float marey_render_depth(const marey_renderer *renderer, marey_vec3 p);

/* Finishes the frame and writes width × height × 4 bytes (RGBA, top row first), or, with
 * rgba NULL, nothing (a renderer on the caller's context has copied it to the window,
 * which shows it when swapped). */
MAREY_API marey_result marey_render_end(marey_renderer *renderer, uint8_t *rgba, marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_RENDER_H */
