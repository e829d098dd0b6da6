/* marey/marey.h — the whole library. Include the module headers directly to keep
 * compile times down; this umbrella is for convenience.
 *
 *   core        results, errors, allocators, arenas            marey/core.h
 *   math        vectors, matrices, quaternions, Euler, dual q.  marey/math.h
 *   curves      keyframe curves, auto tangents, easing, paths   marey/curve.h, path.h, plot.h
 *   skeleton    joints, limits, clips, sampling, blending       marey/skeleton.h, clip_runtime.h
 *   kinematics  forward and inverse kinematics, robots          marey/kinematics.h, urdf.h
 *   deformation blend shapes, skinning, weights, deformers      marey/morph.h, skin.h, weights.h,
 *                                                               implicit.h, deform.h
 *   io          glTF, BVH, OBJ, by extension                    marey/gltf.h, bvh.h, obj.h, io.h
 *   playback    assets played and drawn                         marey/asset.h, player.h, view.h
 *   render      headless OpenGL ES, PNG/GIF/MP4, built-in scene marey/render.h, image.h, demo.h
 */
#ifndef MAREY_H
#define MAREY_H

#include "marey/core.h"
#include "marey/math.h"
#include "marey/curve.h"
#include "marey/path.h"
#include "marey/plot.h"
#include "marey/skeleton.h"
#include "marey/clip_runtime.h"
#include "marey/kinematics.h"
#include "marey/asset.h"
#include "marey/morph.h"
#include "marey/skin.h"
#include "marey/pose.h"
#include "marey/skin_gpu.h"
#include "marey/weights.h"
#include "marey/implicit.h"
#include "marey/deform.h"
#include "marey/gltf.h"
#include "marey/bvh.h"
#include "marey/obj.h"
#include "marey/urdf.h"
#include "marey/io.h"
#include "marey/formats.h"
#include "marey/mcl.h"
#include "marey/heat.h"
#include "marey/rig.h"
#include "marey/clip_compress.h"
#include "marey/player.h"
#include "marey/view.h"
#include "marey/render.h"
#include "marey/image.h"

#endif
