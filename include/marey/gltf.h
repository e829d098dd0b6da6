/* marey/gltf.h — glTF 2.0 (.gltf with external or data: URI buffers, and .glb) in and out.
 *
 * Loading produces a marey_asset (see asset.h): one arena, one marey_asset_free().
 * Every malformed input is an error naming the file and the JSON path, e.g.
 *   `meshes[2].primitives[0].attributes.WEIGHTS_0: accessor 17 reads past buffer 0`.
 * Unknown extensions and unsupported-but-optional data are warnings in
 * asset->warnings, never failures.
 */
#ifndef MAREY_GLTF_H
#define MAREY_GLTF_H

#include "marey/asset.h"
#include "marey/core.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- loading ------------------------------------------------------------------------ */

/* Loads a .gltf or .glb file: told apart by content (the GLB magic), and a file named
 * .glb is always read as GLB, so a damaged header is reported as such. External buffers
 * are resolved relative to the file's directory (relative URIs only, percent-decoded).
 *
 * What is read (docs/gltf.md has the details):
 *   - buffers from the GLB BIN chunk, strict base64 data: URIs or external files;
 *     bufferViews with byteStride; accessors of every component type, normalised integers
 *     dequantised by the spec's rules (max(c/127, -1), c/255, max(c/32767, -1), c/65535),
 *     matrix column padding, sparse accessors over their base or over zeros;
 *     KHR_mesh_quantization;
 *   - nodes (matrix kept in node.matrix and decomposed into the rest TRS, or TRS as given,
 *     rotations not renormalised); the default scene (`scene`, else scene 0; every node
 *     when there are no scenes) sets node.in_scene;
 *   - meshes: POSITION, NORMAL, TANGENT, TEXCOORD_0, COLOR_0 (RGB gets alpha 1),
 *     JOINTS_n/WEIGHTS_n for n = 0, 1, ... (4 influences per set, weights as stored),
 *     indices, modes, morph targets (POSITION/NORMAL/TANGENT deltas, names from
 *     extras.targetNames) and default weights;
 *   - skins (joints as skeleton joint indices, inverse bind matrices, skeleton root);
 *     a weighted vertex whose joint is past its skin's joint list is an error, an
 *     unweighted one is pointed at joint 0;
 *   - animations as clips: channels on translation/rotation/scale/weights; STEP, LINEAR
 *     and CUBICSPLINE (in-tangent, value, out-tangent triplets split into the curve's
 *     in_tangents/values/out_tangents, per second as glTF stores them); constant
 *     extrapolation; duration = the largest last key time. Channels on other paths
 *     (KHR_animation_pointer) or without a node are skipped with a warning;
 *   - TEXCOORD_1, and COLOR_0 as FLOAT or normalised UNSIGNED_BYTE/UNSIGNED_SHORT;
 *   - images as encoded bytes (never decoded here) from a bufferView, a data: URI (base64
 *     or percent-encoded) or a relative file beside the .gltf; an image that cannot be
 *     read is a warning (data NULL), not a failure; samplers; textures;
 *   - materials: every glTF 2.0 field (pbrMetallicRoughness with both textures, normal,
 *     occlusion and emissive textures, emissive factor, alpha mode and cutoff,
 *     double-sided), KHR_materials_unlit, KHR_materials_emissive_strength and
 *     KHR_texture_transform on every texture reference; cameras.
 *   Extensions honoured: KHR_mesh_quantization, KHR_texture_transform,
 *   KHR_materials_unlit, KHR_materials_emissive_strength. Any other in extensionsUsed is
 *   one warning each; one in extensionsRequired fails with MAREY_ERROR_UNSUPPORTED.
 *
 * Memory: everything lives in the asset's arena. options->memory_limit bounds the arena
 * plus what loading needs on the side (the file, decoded buffers, the JSON tree, which the
 * parser counts as it allocates), checked before each allocation: a hostile count or
 * length fails with MAREY_ERROR_LIMIT. Every allocation, the JSON tree's included, goes
 * through options->allocator; when the allocator
 * fails, loading fails with MAREY_ERROR_OUT_OF_MEMORY and holds nothing. The loader never
 * prints: warnings (with the JSON path they are about) go to asset->warnings and to
 * options->warning as they are met. */
MAREY_API marey_result marey_gltf_load_file(const char *path, const marey_load_options *options,
                                            marey_asset **out_asset, marey_error *error);
/* Loads from memory. `base_dir` resolves external URIs (NULL: external URIs are an
 * error); `name` is used in error messages (NULL: "<memory>"). */
MAREY_API marey_result marey_gltf_load_memory(const void *data, size_t size, const char *base_dir,
                                              const char *name, const marey_load_options *options,
                                              marey_asset **out_asset, marey_error *error);

/* ---- writing ------------------------------------------------------------------------
 * What is written, and how marey's model maps onto glTF (docs/convert.md has the details):
 *   - nodes in asset order, with TRS from the skeleton's rest transform, or `matrix` when
 *     the node has one and no clip animates it; the default scene lists the roots that are
 *     in_scene (an asset where no node is in_scene puts every root in the scene); nodes
 *     outside the scene are still written, as glTF allows;
 *   - meshes: POSITION (with min/max), NORMAL, TANGENT, TEXCOORD_0, TEXCOORD_1, COLOR_0 as
 *     float;
 *     JOINTS_n as UNSIGNED_BYTE (or UNSIGNED_SHORT past 255 joints) and WEIGHTS_n as float,
 *     4 influences per set; indices as the smallest of UNSIGNED_BYTE/SHORT/INT that holds
 *     them without the primitive restart value; morph targets with extras.targetNames.
 *     Data the glTF validator would reject is repaired and reported as a warning: normals
 *     and tangents of non-unit length are normalised, tangent w becomes ±1, weights are
 *     renormalised to sum to 1 (a vertex without weight gets joint 0 with weight 1),
 *     a joint repeated within a vertex has its weights merged. Data that needs no repair
 *     is written bit for bit;
 *   - skins with inverseBindMatrices, joints as node indices and skeleton;
 *   - images as their encoded bytes, copied exactly into a bufferView of the one buffer
 *     (the GLB BIN chunk, or the embedded .gltf's data: URI), with their mimeType (the
 *     image's own, else its PNG/JPEG signature); an image without bytes, of unknown
 *     type or neither PNG nor JPEG is left out with a warning and the textures using it
 *     lose their source; a texture reference to a TEXCOORD set that a primitive using the
 *     material lacks is left out with a warning;
 *     samplers (defaults left out); textures;
 *   - materials: every field marey_material holds (factors clamped to [0, 1] as the
 *     schema wants, every texture reference with texCoord, scale/strength and
 *     KHR_texture_transform), KHR_materials_unlit, KHR_materials_emissive_strength, and
 *     extensionsUsed listing the extensions written. A texture index out of range fails,
 *     except in an asset with no textures, where it is a zero-initialised "none";
 *   - one animation per clip, one channel and sampler per track. STEP and LINEAR curves
 *     stay STEP and LINEAR, HERMITE becomes CUBICSPLINE with the same per-second
 *     tangents; BEZIER, SQUAD and per-key mixes are resampled into CUBICSPLINE: every
 *     original key is kept, each segment is split into ceil(Δt × resample_rate) pieces
 *     whose keys carry the curve's exact value and derivative, STEP segments become a
 *     hold key one float ulp before the next key (see docs/convert.md for the error).
 *     Keys before t = 0 (glTF forbids negative times) are replaced by one key at 0 with
 *     the curve's value there. glTF holds the end keys outside the key range, so other
 *     extrapolation modes are reported as warnings.
 * Input that cannot be written as valid glTF (an index out of range, a NaN, a track on a
 * node without morph targets, ...) fails with MAREY_ERROR_INVALID_DATA naming the object,
 * e.g. `meshes[0].primitives[1].indices: index 7 >= vertex count 6`; nothing is written. */

typedef enum marey_gltf_container {
    MAREY_GLTF_CONTAINER_AUTO = 0, /* from the file extension: .glb binary, else .gltf;
                                      GLB for marey_gltf_write_memory */
    MAREY_GLTF_CONTAINER_GLB,      /* one binary file */
    MAREY_GLTF_CONTAINER_EMBEDDED  /* .gltf JSON with the buffer as a base64 data: URI */
} marey_gltf_container;

/* What a write did, for callers that want to know without a callback. */
typedef struct marey_gltf_write_report {
    uint32_t warning_count;                              /* all warnings */
    uint32_t warnings_by_code[MAREY_WARNING_CODE_COUNT]; /* indexed by marey_warning_code */
} marey_gltf_write_report;

/* Zero-initialise: zero means the default. */
typedef struct marey_gltf_write_options {
    MAREY_OPTIONS_BEGIN
    marey_gltf_container container;
    const char *generator; /* asset.generator; NULL: "marey <version>" */
    /* Rotation outputs (LINEAR or STEP) whose every component is exactly c / 127 or
     * c / 32767, the float a reader decodes from a normalised BYTE or SHORT (as
     * marey_mcl_quantize_rotations leaves them), written as such: core glTF 2.0 allows
     * both for rotations, and nothing changes on reading. Other outputs stay float. */
    bool normalized_rotations;
    /* Keys per second when a curve must be resampled (BEZIER, SQUAD, mixed per-key
     * interpolation, a LINEAR quaternion segment inside a mix); 0: 30. At least one
     * piece per original segment. */
    float resample_rate;
    /* Every allocation of the writer (scratch arrays, the binary buffer, the output of
     * marey_gltf_write_memory, the temporary file name, the JSON document tree and its
     * text). Zero: malloc/realloc/free. When it fails the write
     * fails with MAREY_ERROR_OUT_OF_MEMORY, holds nothing and leaves no file. */
    marey_allocator allocator;
    /* Called once per repair or approximation (resampling, normalised weights, dropped
     * textures, ...) with the JSON path of the output element it concerns
     * ("meshes[0].primitives[0].attributes.NORMAL", "animations[1].samplers[3]"; "" when
     * the warning is about something left out). NULL: warnings are only counted. The
     * library never prints. */
    marey_warning_fn warning;
    void *warning_user;
    /* When not NULL, zeroed and then filled in by the call (on failure too: the
     * warnings met before it). */
    marey_gltf_write_report *report;
    /* EXT_meshopt_compression (required by the file): every buffer view the codec takes
     * (vertex attributes, indices, animation keys, inverse bind matrices) compressed by
     * meshoptimizer, losslessly. MAREY_ERROR_UNSUPPORTED when marey was built without
     * meshoptimizer. */
    bool meshopt;
    /* KHR_mesh_quantization (required by the file), as gltfpack writes by default:
     * positions on a 14-bit grid over the asset's box (only when every mesh is skinned:
     * the dequantisation goes into the inverse bind matrices), normals and tangents as
     * normalised bytes, texture coordinates in [0, 1] as normalised 16-bit, weights as
     * normalised bytes summing to 255. Animation keys stay float. */
    bool quantize;
    MAREY_OPTIONS_END
} marey_gltf_write_options;

/* Writes an asset (nodes, skins with inverse bind matrices, meshes with normals,
 * joints/weights and morph targets, materials, clips with their interpolation kept).
 * The asset's skeleton must hold one joint per node (marey_asset_build_skeleton).
 * The file is written atomically (temporary file beside it + rename): on failure the
 * path is left as it was. options may be NULL. */
MAREY_API marey_result marey_gltf_write_file(const marey_asset *asset, const char *path,
                                             const marey_gltf_write_options *options,
                                             marey_error *error);
/* Writes to memory (a GLB unless options->container is EMBEDDED) into *out, allocated
 * with options->allocator and released with marey_buffer_free(out), whatever the
 * allocator. A .gltf text is NUL-terminated (not counted in out->size). On failure *out
 * is zeroed. */
MAREY_API marey_result marey_gltf_write_memory(const marey_asset *asset,
                                               const marey_gltf_write_options *options,
                                               marey_buffer *out, marey_error *error);

#ifdef __cplusplus
}
#endif

#endif /* MAREY_GLTF_H */
