/* marey/view.h — an animated asset ready to draw: play a clip, pose every mesh (morph
 * targets, then skinning), and draw the meshes and the skeleton with a marey_renderer.
 *
 * This is what `marey render` and the built-in scene use; it owns the posed copies of
 * the vertices (allocated once, in marey_view_init) so that a frame allocates nothing
 * but what the renderer needs. */
#ifndef MAREY_VIEW_H
#define MAREY_VIEW_H

#include "marey/asset.h"
#include "marey/image.h"
#include "marey/player.h"
#include "marey/render.h"

#ifdef __cplusplus
extern "C" {
#endif

/* LBS and DQS on the CPU (marey_pose_primitive), or LBS in the renderer's vertex stage. */
typedef enum marey_view_skinning { MAREY_VIEW_SKIN_LBS = 0, MAREY_VIEW_SKIN_DQS, MAREY_VIEW_SKIN_GPU } marey_view_skinning;

/* One primitive of one node, with its posed vertices. */
typedef struct marey_view_drawable {
    uint32_t node, primitive;
    uint32_t *indices; /* triangle list (strips and fans converted) */
    uint32_t index_count;
    float *positions, *normals; /* posed, world space */
    float color[4];
    /* GPU skinning (MAREY_VIEW_SKIN_GPU): the rest mesh on the renderer's GPU, made on the
     * first draw, and the palette sent each frame. */
    marey_skin_gpu *gpu;
    marey_mat4 *palette; /* the skin's joint count of skinning matrices */
    /* The glTF tangents of a rigid (unskinned, unmorphed) primitive turned into world space
     * with its node, or NULL (the renderer then computes them from the posed mesh). */
    float *tangents;
} marey_view_drawable;

typedef struct marey_view {
    marey_asset *asset;
    marey_player player;
    const marey_clip *clip; /* NULL: rest pose */
    marey_view_skinning skinning;
    marey_view_drawable *draws;
    uint32_t draw_count;
    bool *is_bone;          /* per joint: drawn in the skeleton overlay */
    float *joint_points;    /* world positions of the bone joints (joint_point_count) */
    uint32_t joint_point_count;
    float *bone_segments;   /* scratch: parent → joint segments */
    uint32_t bone_count;
    float duration;
    marey_vec3 offset;      /* added to everything posed (chronophotograph spreading) */
    marey_renderer *gpu_renderer; /* the renderer the drawables' GPU meshes live on */
    bool skip_cpu_skinning; /* GPU mode: leave skinned vertices to the GPU (bounds then stale) */
    void *scratch;          /* for marey_pose_primitive */
    size_t scratch_size;
    /* Materials: the asset's, with their textures on gpu_renderer (made on the first draw
     * from the images decoded by marey_view_init: each used image once). */
    marey_render_material *materials; /* asset material_count */
    marey_render_texture **textures;  /* 2 per asset texture: linear, sRGB (NULL: unused or dropped) */
    marey_decoded_image *images;      /* decoded, until uploaded (asset image_count); the
                                         WebAssembly build decodes none: its page fills them */
    bool textures_made;
    uint32_t *order;                  /* draw order scratch: opaque, then BLEND back to front */
    float *depth;
} marey_view;

/* Decodes the images the materials use (marey_image_decode): one that fails is a warning
 * through the asset's warning path (marey_asset_warn: its callback, asset->warnings) and
 * its textures are dropped. */
MAREY_API marey_result marey_view_init(marey_view *v, marey_asset *asset, const char *clip_spec,
                            marey_view_skinning skinning, marey_error *error);
/* Releases everything; call it while the renderer it drew with still exists (its
 * textures and GPU meshes live there). */
MAREY_API void marey_view_reset(marey_view *v);
/* The names before 0.2. */
#define marey_view_open marey_view_init
#define marey_view_close marey_view_reset
/* Poses everything at time t (clamped to the clip). */
MAREY_API marey_result marey_view_pose(marey_view *v, float t, marey_error *error);
/* Poses the meshes from player.pose as it is now (after IK or blending edited it):
 * recomputes the world matrices, then morphs and skins. */
MAREY_API marey_result marey_view_pose_current(marey_view *v, marey_error *error);
/* World position of joint j in the current pose. */
MAREY_API marey_vec3 marey_view_joint_position(const marey_view *v, uint32_t joint);
/* Bounds of the posed meshes (or the joints when there are none), widened into box. */
MAREY_API void marey_view_extend_bounds(const marey_view *v, marey_vec3 *min, marey_vec3 *max);
/* Bounds of the posed meshes over [t0, t1], from 24 poses spread over it (one at t0 when
 * t1 <= t0): the box `marey render` frames. Both corners are (0, 0, 0) when nothing is
 * posed. It leaves the view posed at t1. */
MAREY_API void marey_view_animated_bounds(marey_view *v, float t0, float t1, marey_vec3 *min,
                                          marey_vec3 *max);

/* An orbit camera about target, as the viewers steer it: the eye `distance` away at
 * `azimuth` about +Y from +Z and `elevation` above the horizon (marey_camera_frame_box's
 * convention). The depth range is near_k and far_k times distance, so it follows the zoom. */
typedef struct marey_view_orbit {
    marey_vec3 target;
    float distance, azimuth, elevation, fovy;
    float near_k, far_k;
} marey_view_orbit;

/* `marey render`'s framing of the box (azimuth 35°, elevation 15°, margin 8%) for an aspect
 * ratio (width / height), as an orbit; the far plane is where the ground plane ends. */
MAREY_API marey_view_orbit marey_view_orbit_frame(marey_vec3 min, marey_vec3 max, float aspect);
/* The orbit's camera. */
MAREY_API marey_camera marey_view_orbit_camera(const marey_view_orbit *o);
/* A drag of (dx, dy) pixels: 0.01 radian a pixel, the elevation kept within ±89°. */
MAREY_API void marey_view_orbit_turn(marey_view_orbit *o, float dx, float dy);
/* `steps` wheel notches towards the target (negative: away), 10% each, no nearer than 1e-4. */
MAREY_API void marey_view_orbit_zoom(marey_view_orbit *o, float steps);
/* Draws the posed meshes; color_override NULL keeps the materials (textured, vertex
 * coloured; alphaMode BLEND primitives after the others, back to front by the distance of
 * their centroids along the view), an override colour draws them plain. With
 * MAREY_VIEW_SKIN_GPU, skinned primitives (up to 8 influences and 64 morph targets) are
 * skinned in the renderer's vertex stage (the wire style still uses the CPU). */
MAREY_API marey_result marey_view_draw(marey_view *v, marey_renderer *r, float opacity,
                            const float *color_override, bool shadow, marey_error *error);
/* Bones as lines from parent to child, joints as dots, on top of the meshes. */
MAREY_API marey_result marey_view_draw_skeleton(marey_view *v, marey_renderer *r, float opacity,
                                     marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_VIEW_H */
