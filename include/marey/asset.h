/* marey/asset.h — a loaded asset: skeleton, meshes, skins, materials and clips.
 *
 * Every loader (glTF, BVH, OBJ, URDF) produces a marey_asset. It lives in one arena and
 * is released with one call, marey_asset_free(). Its layout follows glTF, which is the
 * most general of the formats:
 *   - `nodes` are in file order (glTF node index i is nodes[i]; BVH joints in file order,
 *     End Sites included);
 *   - `skeleton` holds every node as a joint, reordered so that parents come first;
 *     nodes[i].joint and joint_nodes[j] map between the two orders;
 *   - clips drive skeleton joints; skins name skeleton joints;
 *   - mesh vertex data is de-interleaved, dequantised float (integer normalised data is
 *     converted by the glTF rules), sparse accessors are applied.
 */
#ifndef MAREY_ASSET_H
#define MAREY_ASSET_H

#include "marey/core.h"
#include "marey/math.h"
#include "marey/skeleton.h"

#include <stdbool.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The glTF primitive modes (same values). */
typedef enum marey_primitive_mode {
    MAREY_PRIMITIVE_POINTS = 0,
    MAREY_PRIMITIVE_LINES = 1,
    MAREY_PRIMITIVE_LINE_LOOP = 2,
    MAREY_PRIMITIVE_LINE_STRIP = 3,
    MAREY_PRIMITIVE_TRIANGLES = 4,
    MAREY_PRIMITIVE_TRIANGLE_STRIP = 5,
    MAREY_PRIMITIVE_TRIANGLE_FAN = 6
} marey_primitive_mode;

/* A blend-shape target: per-vertex deltas (p_i − p_0), dense (vertex_count × 3). */
typedef struct marey_morph_target {
    char *name;        /* from mesh.extras.targetNames when present, else NULL */
    float *positions;  /* or NULL */
    float *normals;    /* or NULL */
    float *tangents;   /* xyz deltas, or NULL */
} marey_morph_target;

typedef struct marey_primitive {
    marey_primitive_mode mode;
    uint32_t vertex_count;
    float *positions; /* vertex_count × 3, or NULL: a glTF primitive without POSITION
                         (valid; loaded with a warning, never drawn or posed) */
    float *normals;   /* vertex_count × 3, or NULL */
    float *tangents;  /* vertex_count × 4 (w: handedness), or NULL */
    float *texcoords; /* vertex_count × 2 (TEXCOORD_0), or NULL */
    float *texcoords1; /* vertex_count × 2 (TEXCOORD_1), or NULL */
    float *colors;    /* vertex_count × 4 linear RGBA (COLOR_0: float, or normalised unsigned
                         byte/short converted by the glTF rules; RGB gets alpha 1), or NULL */
    /* Skinning: influence_count influences per vertex, 4 per JOINTS_n/WEIGHTS_n set
     * (8 with JOINTS_1/WEIGHTS_1). Joint values index the skin's joint list. Weights are
     * as stored in the file, not renormalised. 0 and NULL when unskinned. */
    uint32_t influence_count;
    uint16_t *joints;
    float *weights;
    uint32_t index_count;
    uint32_t *indices; /* or NULL for non-indexed geometry */
    int32_t material;  /* index into materials, or -1 */
    uint32_t target_count;
    marey_morph_target *targets;
} marey_primitive;

typedef struct marey_mesh {
    char *name;
    uint32_t primitive_count;
    marey_primitive *primitives;
    uint32_t weight_count; /* default morph weights (mesh.weights), 0 when absent */
    float *weights;
} marey_mesh;

typedef struct marey_skin {
    char *name;
    uint32_t joint_count;
    uint32_t *joints;          /* skeleton joint indices */
    marey_mat4 *inverse_bind;  /* joint_count; identity when the file gives none */
    int32_t skeleton_root;     /* skeleton joint index of skin.skeleton, or -1 */
} marey_skin;

typedef enum marey_alpha_mode {
    MAREY_ALPHA_OPAQUE = 0,
    MAREY_ALPHA_MASK,
    MAREY_ALPHA_BLEND
} marey_alpha_mode;

/* Texture wrapping and filtering: the glTF sampler values mapped to small enums
 * (glTF 2.0 §5.26). The zero value is glTF's default when the sampler leaves it out:
 * REPEAT, and a filter the viewer picks (marey: LINEAR, LINEAR_MIPMAP_LINEAR). */
typedef enum marey_texture_wrap {
    MAREY_WRAP_REPEAT = 0,        /* 10497 */
    MAREY_WRAP_MIRRORED_REPEAT,   /* 33648 */
    MAREY_WRAP_CLAMP_TO_EDGE      /* 33071 */
} marey_texture_wrap;

typedef enum marey_texture_filter {
    MAREY_FILTER_DEFAULT = 0,
    MAREY_FILTER_NEAREST,                /* 9728 */
    MAREY_FILTER_LINEAR,                 /* 9729 */
    MAREY_FILTER_NEAREST_MIPMAP_NEAREST, /* 9984 (min only) */
    MAREY_FILTER_LINEAR_MIPMAP_NEAREST,  /* 9985 (min only) */
    MAREY_FILTER_NEAREST_MIPMAP_LINEAR,  /* 9986 (min only) */
    MAREY_FILTER_LINEAR_MIPMAP_LINEAR    /* 9987 (min only) */
} marey_texture_filter;

typedef struct marey_sampler {
    char *name;
    marey_texture_filter mag_filter, min_filter;
    marey_texture_wrap wrap_s, wrap_t;
} marey_sampler;

/* An image as the file holds it: encoded bytes (PNG, JPEG, ...), not pixels. The io tier
 * reads the bytes from wherever the file puts them (GLB binary chunk, bufferView, data:
 * URI, relative file) and never decodes them; marey/image.h decodes them (render tier),
 * and the writers copy them byte for byte. */
typedef struct marey_image {
    char *name;       /* may be NULL */
    char *uri;        /* the uri as written when it names a file (not data:), else NULL */
    char *mime_type;  /* "image/png", "image/jpeg", ...: from the file, else sniffed from
                         the bytes' signature; NULL when neither tells */
    const uint8_t *data; /* the encoded bytes, or NULL when they could not be read (a
                            warning says why; textures using it are dropped) */
    size_t size;
} marey_image;

typedef struct marey_texture {
    char *name;      /* may be NULL */
    int32_t source;  /* index into images, or -1 (no usable image: the texture is dropped) */
    int32_t sampler; /* index into samplers, or -1 for the default sampler */
} marey_texture;

/* A material's use of a texture (glTF textureInfo). */
typedef struct marey_texture_ref {
    int32_t texture;   /* index into asset.textures, or -1 for none */
    uint32_t texcoord; /* the TEXCOORD_n set it reads: 0 or 1 */
    float scale;       /* normalTexture.scale or occlusionTexture.strength; 1 otherwise */
    /* KHR_texture_transform: uv' = T(offset) · R(rotation) · S(uv_scale) · uv, with the
     * extension's matrices (rotation in radians, counter-clockwise in UV space).
     * transform_texcoord overrides texcoord when the extension gives texCoord. The
     * identity (offset 0, rotation 0, uv_scale 1) when has_transform is false. */
    bool has_transform;
    float offset[2];
    float rotation;
    float uv_scale[2];
} marey_texture_ref;

/* glTF 2.0 §5.19 materials with pbrMetallicRoughness, and the extensions marey honours:
 * KHR_materials_unlit, KHR_materials_emissive_strength, KHR_texture_transform. Colour
 * factors are linear; colour textures (base colour, emissive) hold sRGB-encoded values,
 * data textures (metallic-roughness, normal, occlusion) linear ones. */
typedef struct marey_material {
    char *name;
    float base_color[4]; /* linear RGBA factor; (1,1,1,1) by default */
    marey_texture_ref base_color_texture;
    float metallic, roughness; /* factors; 1 and 1 by default */
    marey_texture_ref metallic_roughness_texture; /* B: metalness, G: roughness */
    marey_texture_ref normal_texture;             /* tangent space; .scale scales XY */
    marey_texture_ref occlusion_texture;          /* R; .scale is the strength */
    marey_texture_ref emissive_texture;
    float emissive[3];        /* linear factor; 0 by default */
    float emissive_strength;  /* KHR_materials_emissive_strength; 1 by default */
    marey_alpha_mode alpha_mode;
    float alpha_cutoff;
    bool double_sided;
    bool unlit;               /* KHR_materials_unlit */
} marey_material;

typedef struct marey_node {
    char *name;        /* may be NULL */
    uint32_t joint;    /* index of this node in asset.skeleton */
    int32_t parent;    /* parent node index (file order), or -1 */
    int32_t mesh;      /* or -1 */
    int32_t skin;      /* or -1 */
    uint32_t weight_count; /* node.weights (override the mesh's), 0 when absent */
    float *weights;
    bool has_matrix;   /* the file gave a matrix; `matrix` holds it exactly and the rest
                          transform is its TRS decomposition */
    marey_mat4 matrix;
    bool in_scene;     /* part of the default scene (glTF); true for other formats */
    /* Formats that store rotations as Euler angles (BVH) keep the source order and
     * channels so writers can reproduce them. */
    marey_euler_order euler_order;
    uint8_t channel_count;    /* 0 when not from such a format */
    uint8_t channels[6];      /* marey_dof values, in file order */
    /* glTF node.camera: index into asset.cameras, or -1. Code that builds nodes by hand
     * and leaves this 0 is safe only because readers treat a node as a camera when
     * 0 <= camera < asset.camera_count (see marey_asset_node_camera). */
    int32_t camera;
} marey_node;

typedef enum marey_camera_type {
    MAREY_CAMERA_PERSPECTIVE = 0,
    MAREY_CAMERA_ORTHOGRAPHIC
} marey_camera_type;

/* A glTF camera (glTF 2.0 §5.12-5.14). It looks down the −Z axis of the node that holds
 * it, with +Y up; the node's world matrix places it (scale should be 1). Lengths are in
 * the file's units (metres for glTF), angles in radians. */
typedef struct marey_camera_info {
    char *name;                /* may be NULL */
    marey_camera_type type;
    /* Perspective: vertical field of view (> 0, < π), width/height of the viewport
     * (0 when the file leaves it to the viewer), near plane (> 0) and far plane
     * (0 = infinite, else > znear). */
    float yfov, aspect_ratio;
    /* Orthographic: half the width and height of the view volume (non-zero). */
    float xmag, ymag;
    float znear, zfar; /* both types; orthographic zfar > znear >= 0 */
} marey_camera_info;

typedef enum marey_asset_format {
    MAREY_FORMAT_UNKNOWN = 0,
    MAREY_FORMAT_GLTF,
    MAREY_FORMAT_GLB,
    MAREY_FORMAT_BVH,
    MAREY_FORMAT_OBJ,
    MAREY_FORMAT_URDF,
    MAREY_FORMAT_STL
} marey_asset_format;

/* Which axis of the asset's space points up. glTF, BVH and OBJ are +Y up (the view's
 * convention); URDF is +Z up (ROS REP 103: x forward, y left, z up). A viewer draws a
 * Z-up asset upright by turning the whole asset by Rx(−90°), which takes +Z to +Y and +Y
 * to −Z (x stays): world = Rx(−90°) · model (marey_view does; see docs/urdf.md). The
 * asset's own data (nodes, meshes, poses) stays in its own axes. */
typedef enum marey_up_axis {
    MAREY_UP_Y = 0,
    MAREY_UP_Z
} marey_up_axis;

typedef struct marey_asset {
    marey_asset_format format;
    marey_skeleton skeleton;  /* one joint per node, parents first */
    uint32_t *joint_nodes;    /* skeleton.joint_count: node index of each joint */
    uint32_t node_count;
    marey_node *nodes;        /* file order */
    uint32_t mesh_count;
    marey_mesh *meshes;
    uint32_t skin_count;
    marey_skin *skins;
    uint32_t material_count;
    marey_material *materials;
    uint32_t clip_count;
    marey_clip *clips;
    /* Recoverable problems met while loading (unknown extensions, ignored data), in the
     * order met; their strings live in the arena. */
    uint32_t warning_count;
    marey_warning *warnings;
    marey_arena arena; /* owns everything above and the asset itself */
    /* Cameras (glTF `cameras`); nodes[i].camera indexes them. 0 and NULL when none. */
    uint32_t camera_count;
    marey_camera_info *cameras;
    /* Textures, their images (encoded bytes) and samplers, indexed by materials. 0 and NULL
     * when none. */
    uint32_t texture_count;
    marey_texture *textures;
    uint32_t image_count;
    marey_image *images;
    uint32_t sampler_count;
    marey_sampler *samplers;
    /* The options' warning callback, called by marey_asset_warn as each warning is kept. */
    marey_warning_fn warning;
    void *warning_user;
    marey_up_axis up_axis; /* MAREY_UP_Y unless the format says otherwise (URDF: Z) */
} marey_asset;

/* Caller-set bounds on what a file may make a loader build, each checked as soon as the
 * file states the count (before anything is allocated for it). Zero-initialise: zero
 * means the default, chosen so that no real asset reaches it on a 64-bit desktop (the
 * memory limit usually stops a hostile file first). A file past a limit fails with
 * MAREY_ERROR_LIMIT, the message naming the limit ("limits.max_nodes") and the error
 * the file and where (JSON path, line). Each loader reads the fields of its format. */
typedef struct marey_load_limits {
    /* glTF: array lengths (0: 2^24 nodes, meshes and accessors; 2^20 animations and
     * channels per animation), key frames per animation sampler (0: 2^28), a buffer's
     * byteLength (0: 2^36 bytes) and the JSON's nesting of arrays and objects (0: 64;
     * above 4096, 4096: the reader recurses once per level). */
    uint32_t max_nodes;
    uint32_t max_meshes;
    uint32_t max_accessors;
    uint32_t max_animations;
    uint32_t max_channels;
    uint32_t max_keys;
    uint64_t max_buffer_bytes;
    uint32_t max_json_depth;
    /* BVH: Frames times the channels of the hierarchy (0: 2^32 values). */
    uint64_t max_bvh_values;
    /* OBJ: v lines and f lines (0: 2^28 each). */
    uint32_t max_obj_vertices;
    uint32_t max_obj_faces;
    /* URDF: <link> and <joint> elements (0: 2^16 each) and the file's bytes (0: 256 MiB). */
    uint32_t max_urdf_links;
    uint32_t max_urdf_joints;
    uint64_t max_urdf_file_bytes;
    /* STL: triangles (0: 2^28). */
    uint32_t max_stl_triangles;
} marey_load_limits;

/* Options for every loader. Zero-initialise: zero means the default. */
typedef struct marey_load_options {
    MAREY_OPTIONS_BEGIN
    marey_allocator allocator;
    size_t memory_limit; /* bytes the asset may use; 0 = 1 GiB */
    /* Called once per warning as it is met (see marey/core.h); NULL: warnings are only
     * kept in asset->warnings. The library never prints them. */
    marey_warning_fn warning;
    void *warning_user;
    bool quiet; /* kept for source compatibility: the library never prints */
    /* URDF: the directories `package://NAME/PATH` resolves in, in order (DIR/NAME/PATH, or
     * DIR/PATH when DIR is itself named NAME), as ROS_PACKAGE_PATH lists them. The library
     * never reads the environment: callers that honour ROS_PACKAGE_PATH pass its entries
     * here (the marey tool does). NULL/0: none (the URDF's own folders are still tried). */
    const char *const *package_paths;
    uint32_t package_path_count;
    marey_load_limits limits; /* zero: the defaults (see marey_load_limits) */
    MAREY_OPTIONS_END
} marey_load_options;

/* options->limits with every zero replaced by its default (options may be NULL). */
MAREY_API marey_load_limits marey_load_limits_resolve(const marey_load_options *options);

/* A new empty asset whose arena uses the options' allocator and memory limit (NULL:
 * defaults). Used by the loaders and by code that builds assets (procedural scenes,
 * `marey rig`). Allocate its arrays with marey_arena_alloc(&asset->arena, ...). */
MAREY_API marey_asset *marey_asset_create(const marey_load_options *options);
/* Releases an asset and everything it owns. NULL is accepted. */
MAREY_API void marey_asset_free(marey_asset *asset);
/* Appends a warning (formatted) to asset->warnings and passes it to asset->warning when
 * set. `path` (JSON/XML path, NULL for none) and `line` (0 for none) say where in the
 * input. Returns false when out of memory (the callback is still called). */
MAREY_API bool marey_asset_warn_at(marey_asset *asset, marey_warning_code code, const char *path,
                                   uint32_t line, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 5, 6)))
#endif
    ;
/* marey_asset_warn_at with MAREY_WARNING_GENERAL and no location. */
MAREY_API bool marey_asset_warn(marey_asset *asset, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
/* Builds asset->skeleton and asset->joint_nodes from nodes[].parent (file order) and
 * each node's rest transform given in `rest` (node order): joints are the nodes in a
 * parents-first order (depth-first from the roots, children in file order), and
 * nodes[i].joint is set. Fails with INVALID_DATA on a cycle or a bad parent index. */
MAREY_API marey_result marey_asset_build_skeleton(marey_asset *asset, const marey_transform *rest,
                                                  marey_error *error);
/* The camera of node `node` (file order), or NULL when it has none, node is out of range
 * or nodes[node].camera is not a valid index into asset->cameras. */
static inline const marey_camera_info *marey_asset_node_camera(const marey_asset *asset,
                                                               uint32_t node)
{
    if (!asset || node >= asset->node_count) return NULL;
    int32_t k = asset->nodes[node].camera;
    return k >= 0 && (uint32_t)k < asset->camera_count ? &asset->cameras[k] : NULL;
}
/* Index of the node named `name`, or -1. */
MAREY_API int32_t marey_asset_find_node(const marey_asset *asset, const char *name);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_ASSET_H */
