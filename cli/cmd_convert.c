/* marey convert IN OUT — between glTF (.gltf/.glb), BVH and OBJ, by file extension
 * (URDF robots can be read too). */
#include "cli.h"

#include "marey/asset.h"
#include "marey/bvh.h"
#include "marey/gltf.h"
#include "marey/io.h"
#include "marey/obj.h"
#include "marey/kinematics.h"
#include "marey/mcl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

const char marey_cli_convert_summary[] = "convert between glTF (.gltf, .glb), BVH and OBJ; URDF and .mcl in";

/* ---- --bones: a stick figure for viewers ------------------------------------------------- */

/* One octahedral bone from a to b (bind-pose world space), 8 flat triangles, appended to
 * pos/nrm (24 vertices). The ring sits at a fifth of the length, its radius a tenth. */
static void bone_octahedron(marey_vec3 a, marey_vec3 b, float *pos, float *nrm)
{
    marey_vec3 d = marey_vec3_sub(b, a);
    float len = sqrtf(d.x * d.x + d.y * d.y + d.z * d.z);
    marey_vec3 axis = marey_vec3_scale(d, 1.0f / len);
    marey_vec3 ref = fabsf(axis.y) < 0.9f ? marey_vec3_make(0, 1, 0) : marey_vec3_make(1, 0, 0);
    marey_vec3 u = marey_vec3_make(axis.y * ref.z - axis.z * ref.y, axis.z * ref.x - axis.x * ref.z,
                                   axis.x * ref.y - axis.y * ref.x);
    float ul = sqrtf(u.x * u.x + u.y * u.y + u.z * u.z);
    u = marey_vec3_scale(u, 1.0f / ul);
    marey_vec3 v = marey_vec3_make(axis.y * u.z - axis.z * u.y, axis.z * u.x - axis.x * u.z,
                                   axis.x * u.y - axis.y * u.x);
    marey_vec3 c = marey_vec3_add(a, marey_vec3_scale(d, 0.2f));
    float r = 0.1f * len;
    marey_vec3 ring[4] = {marey_vec3_add(c, marey_vec3_scale(u, r)),
                          marey_vec3_add(c, marey_vec3_scale(v, r)),
                          marey_vec3_sub(c, marey_vec3_scale(u, r)),
                          marey_vec3_sub(c, marey_vec3_scale(v, r))};
    int o = 0;
    for (int k = 0; k < 4; k++) {
        marey_vec3 p = ring[k], q = ring[(k + 1) % 4];
        marey_vec3 tri[2][3] = {{a, q, p}, {p, q, b}};
        for (int t = 0; t < 2; t++) {
            marey_vec3 e1 = marey_vec3_sub(tri[t][1], tri[t][0]);
            marey_vec3 e2 = marey_vec3_sub(tri[t][2], tri[t][0]);
            marey_vec3 n = marey_vec3_make(e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z,
                                           e1.x * e2.y - e1.y * e2.x);
            float nl = sqrtf(n.x * n.x + n.y * n.y + n.z * n.z);
            n = nl > 0 ? marey_vec3_scale(n, 1.0f / nl) : marey_vec3_make(0, 0, 1);
            for (int k2 = 0; k2 < 3; k2++, o++) {
                pos[3 * o] = tri[t][k2].x, pos[3 * o + 1] = tri[t][k2].y, pos[3 * o + 2] = tri[t][k2].z;
                nrm[3 * o] = n.x, nrm[3 * o + 1] = n.y, nrm[3 * o + 2] = n.z;
            }
        }
    }
}

/* Adds a root node "bones" with a mesh of one octahedron per parent-child pair, each
 * rigidly bound to the parent joint, and a skin over every joint whose inverse bind
 * matrices are the inverse rest-pose model matrices. Existing joint indices are kept:
 * the new node is a root after all others, so it becomes the last joint. */
static marey_result add_bones(marey_asset *a, bool quiet, const char *in, marey_error *err)
{
    uint32_t n = a->node_count, nj = a->skeleton.joint_count;
    marey_arena *ar = &a->arena;
    marey_mat4 *model = malloc((nj ? nj : 1) * sizeof *model);
    if (!model) return MAREY_ERROR_OUT_OF_MEMORY;
    marey_fk_local_to_model(&a->skeleton, a->skeleton.rest, NULL, 0, nj, model);
    uint32_t bones = 0;
    for (uint32_t j = 0; j < nj; j++) {
        int32_t p = a->skeleton.parents[j];
        if (p < 0) continue;
        marey_vec3 pa = {model[p].m[12], model[p].m[13], model[p].m[14]};
        marey_vec3 pb = {model[j].m[12], model[j].m[13], model[j].m[14]};
        marey_vec3 d = marey_vec3_sub(pb, pa);
        if (d.x * d.x + d.y * d.y + d.z * d.z > 0) bones++;
    }
    if (!bones) {
        free(model);
        marey_cli_warn(quiet, in, "--bones: no bone has a length; no mesh added");
        return MAREY_OK;
    }
    uint32_t nv = bones * 24;
    marey_node *nodes = marey_arena_array(ar, n + 1, sizeof *nodes);
    marey_transform *rest = marey_arena_array(ar, n + 1, sizeof *rest);
    marey_mesh *meshes = marey_arena_array(ar, a->mesh_count + 1, sizeof *meshes);
    marey_skin *skins = marey_arena_array(ar, a->skin_count + 1, sizeof *skins);
    marey_primitive *prim = marey_arena_alloc(ar, sizeof *prim);
    float *pos = marey_arena_array(ar, (size_t)nv * 3, sizeof *pos);
    float *nrm = marey_arena_array(ar, (size_t)nv * 3, sizeof *nrm);
    uint16_t *joints = marey_arena_array(ar, (size_t)nv * 4, sizeof *joints);
    float *weights = marey_arena_array(ar, (size_t)nv * 4, sizeof *weights);
    uint32_t *skin_joints = marey_arena_array(ar, nj ? nj : 1, sizeof *skin_joints);
    marey_mat4 *ibm = marey_arena_array(ar, nj ? nj : 1, sizeof *ibm);
    if (!nodes || !rest || !meshes || !skins || !prim || !pos || !nrm || !joints || !weights ||
        !skin_joints || !ibm || nj > 65535) {
        free(model);
        return nj > 65535 ? MAREY_ERROR_LIMIT : MAREY_ERROR_OUT_OF_MEMORY;
    }
    uint32_t v = 0;
    for (uint32_t j = 0; j < nj; j++) {
        int32_t p = a->skeleton.parents[j];
        skin_joints[j] = j;
        marey_mat4_inverse(model[j], &ibm[j]);
        /* The validator wants the last row exactly (0 0 0 1). */
        ibm[j].m[3] = ibm[j].m[7] = ibm[j].m[11] = 0;
        ibm[j].m[15] = 1;
        if (p < 0) continue;
        marey_vec3 pa = {model[p].m[12], model[p].m[13], model[p].m[14]};
        marey_vec3 pb = {model[j].m[12], model[j].m[13], model[j].m[14]};
        marey_vec3 d = marey_vec3_sub(pb, pa);
        if (!(d.x * d.x + d.y * d.y + d.z * d.z > 0)) continue;
        bone_octahedron(pa, pb, pos + 3 * (size_t)v, nrm + 3 * (size_t)v);
        for (uint32_t k = 0; k < 24; k++, v++) {
            joints[4 * (size_t)v] = (uint16_t)p;
            weights[4 * (size_t)v] = 1;
        }
    }
    free(model);
    memcpy(nodes, a->nodes, n * sizeof *nodes);
    for (uint32_t i = 0; i < n; i++) rest[i] = a->skeleton.rest[a->nodes[i].joint];
    rest[n] = marey_transform_identity();
    nodes[n].name = marey_arena_strdup(ar, "bones");
    nodes[n].parent = -1;
    nodes[n].mesh = (int32_t)a->mesh_count;
    nodes[n].skin = (int32_t)a->skin_count;
    nodes[n].in_scene = true;
    prim->mode = MAREY_PRIMITIVE_TRIANGLES;
    prim->vertex_count = nv;
    prim->positions = pos;
    prim->normals = nrm;
    prim->influence_count = 4;
    prim->joints = joints;
    prim->weights = weights;
    prim->material = -1;
    if (a->mesh_count) memcpy(meshes, a->meshes, a->mesh_count * sizeof *meshes);
    meshes[a->mesh_count].name = marey_arena_strdup(ar, "bones");
    meshes[a->mesh_count].primitive_count = 1;
    meshes[a->mesh_count].primitives = prim;
    if (a->skin_count) memcpy(skins, a->skins, a->skin_count * sizeof *skins);
    skins[a->skin_count].name = marey_arena_strdup(ar, "bones");
    skins[a->skin_count].joint_count = nj;
    skins[a->skin_count].joints = skin_joints;
    skins[a->skin_count].inverse_bind = ibm;
    skins[a->skin_count].skeleton_root = -1;
    a->nodes = nodes;
    a->node_count = n + 1;
    a->meshes = meshes;
    a->mesh_count++;
    a->skins = skins;
    a->skin_count++;
    /* Rebuilding keeps every existing joint index (the new root comes last); keep the
     * joint limits, which the rebuild does not know about. */
    marey_joint_limits *limits = a->skeleton.limits;
    marey_result r = marey_asset_build_skeleton(a, rest, err);
    if (r == MAREY_OK && limits) {
        marey_joint_limits *l = marey_arena_array(ar, n + 1, sizeof *l);
        if (!l) return MAREY_ERROR_OUT_OF_MEMORY;
        memcpy(l, limits, nj * sizeof *l);
        a->skeleton.limits = l;
    }
    return r;
}

int marey_cli_convert(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *output = NULL;
    bool quiet = false, bones = false;
    marey_bvh_write_options bo;
    memset(&bo, 0, sizeof bo);
    marey_gltf_write_options go;
    memset(&go, 0, sizeof go);
    marey_cli_option options[] = {
        MAREY_CLI_OPT_OUTPUT(&output, "OUT", "the output (instead of the second argument)"),
        {"--bones", 0, MAREY_CLI_FLAG, &bones, 0, 0,
         "add a skinned bone-stick mesh (one octahedron per bone) so that\n"
         "glTF viewers show a skeleton that has no mesh (BVH input)",
         NULL, NULL, 0, NULL, NULL, 0},
        {"--clip", 0, MAREY_CLI_UINT, &bo.clip, 0, UINT32_MAX,
         "BVH output: which clip to write (default 0)", "N", NULL, 0, NULL, NULL, 0},
        {"--frame-time", 0, MAREY_CLI_FLOAT, &bo.frame_time, 0, INFINITY,
         "BVH output: seconds per frame (default: the clip's key spacing)", "S", NULL,
         MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        {"--resample-rate", 0, MAREY_CLI_FLOAT, &go.resample_rate, 0, 100000,
         "glTF output: keys per second for curves glTF cannot express\n"
         "(Bezier, squad, mixed interpolation); default 30",
         "R", NULL, MAREY_CLI_MIN_EXCLUSIVE, NULL, NULL, 0},
        {"--meshopt", 0, MAREY_CLI_FLAG, &go.meshopt, 0, 0,
         "glTF output: compress the buffer views (EXT_meshopt_compression,\n"
         "lossless; the file then requires the extension)",
         NULL, NULL, 0, NULL, NULL, 0},
        {"--quantize", 0, MAREY_CLI_FLAG, &go.quantize, 0, 0,
         "glTF output: quantised vertex attributes (KHR_mesh_quantization:\n"
         "14-bit positions of skinned meshes, 8-bit normals and weights,\n"
         "16-bit texture coordinates); animation is left as it is",
         NULL, NULL, 0, NULL, NULL, 0},
        MAREY_CLI_OPT_PACKAGE_PATH("convert"),
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    const char *pos[2] = {NULL, NULL};
    marey_cli_spec spec = {
        "convert", "IN.(gltf|glb|bvh|obj|urdf|mcl) OUT.(gltf|glb|bvh|obj) [--meshopt] [--quantize] [options]",
        "Loads IN and writes OUT, each format chosen by its extension. .glb is binary\n"
        "glTF, .gltf is JSON with the buffer embedded. A .mcl (marey compress) becomes its\n"
        "skeleton and its clip, a key at every grid frame. The output is written atomically:\n"
        "on any error OUT is left as it was.\n",
        "Exit status: 0 ok, 1 IN could not be loaded or OUT written, 2 bad usage.\n",
        options, pos, 2, 0};
    int prc = marey_cli_parse(&spec, argc, argv);
    if (prc != MAREY_CLI_CONTINUE) return prc;
    in = pos[0];
    out = pos[1];
    if (output && out) return marey_cli_usage_error("convert", "give OUT or -o OUT, not both");
    if (output) out = output;
    if (!in || !out) return marey_cli_usage_error("convert", "needs IN and OUT");
    marey_asset_format fin = marey_asset_format_from_path(in), fout = marey_asset_format_from_path(out);
    bool mcl_in = marey_cli_has_ext(in, ".mcl");
    /* An unknown extension on a file that exists is the loader's to judge by its content
     * (it names a folder, or a format marey does not read). */
    struct stat in_st;
    if (fin == MAREY_FORMAT_UNKNOWN && !mcl_in && stat(in, &in_st) != 0)
        return marey_cli_usage_error("convert", "'%s': unknown input format (.gltf, .glb, .bvh, .obj, .urdf, .mcl)",
                                     in);
    if (fout == MAREY_FORMAT_UNKNOWN || fout == MAREY_FORMAT_URDF || fout == MAREY_FORMAT_STL)
        return marey_cli_usage_error("convert", "'%s': unknown output format (.gltf, .glb, .bvh, .obj)",
                                     out);
    if ((go.meshopt || go.quantize) && fout != MAREY_FORMAT_GLTF && fout != MAREY_FORMAT_GLB)
        return marey_cli_usage_error("convert", "--meshopt and --quantize need a .gltf or .glb output");
    marey_load_options lo = marey_cli_load_options(in, quiet);
    marey_error err;
    memset(&err, 0, sizeof err);
    marey_asset *asset = NULL;
    /* A compressed clip decompresses to its skeleton and one clip with keys at its grid. */
    marey_result r = mcl_in ? marey_mcl_load_asset_file(in, &lo, &asset, &err)
                            : marey_asset_load_file(in, &lo, &asset, &err);
    if (r != MAREY_OK) {
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", in);
        return marey_cli_report("convert", r, &err);
    }
    if (bones) {
        if (fout == MAREY_FORMAT_BVH) {
            marey_cli_warn(quiet, out, "--bones has no effect on BVH output");
        } else if ((r = add_bones(asset, quiet, in, &err)) != MAREY_OK) {
            marey_asset_free(asset);
            return marey_cli_report("convert", r, &err);
        }
    }
    memset(&err, 0, sizeof err);
    if (fout == MAREY_FORMAT_BVH) {
        r = marey_bvh_write_file(asset, out, &bo, &err);
    } else if (fout == MAREY_FORMAT_OBJ) {
        marey_obj_write_options oo = {0};
        oo.warning = quiet ? NULL : marey_cli_warning; /* what OBJ cannot hold */
        oo.warning_user = (void *)out;
        r = marey_obj_write_file(asset, out, &oo, &err);
    } else {
        go.warning = quiet ? NULL : marey_cli_warning;
        go.warning_user = (void *)out;
        r = marey_gltf_write_file(asset, out, &go, &err);
    }
    marey_asset_free(asset);
    if (r != MAREY_OK) {
        if (!err.file[0]) snprintf(err.file, sizeof err.file, "%s", out);
        return marey_cli_report("convert", r, &err);
    }
    return 0;
}
