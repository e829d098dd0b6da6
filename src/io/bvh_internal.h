/* Shared by the BVH reader and writer. Not installed. */
#ifndef MAREYI_BVH_INTERNAL_H
#define MAREYI_BVH_INTERNAL_H

#include "marey/bvh.h"

/* The Euler order a BVH channel list maps to, from its rotation channels in listed
 * order (marey_dof values). Lists of one or two distinct axes are completed with the
 * missing axes in X, Y, Z order (so the listed angles are the order's first ones and
 * the others are 0); three channels repeating the first axis give the proper order
 * (ZXZ). Returns false for lists that are neither (a repeated axis otherwise, more than
 * three rotation channels), leaving *order MAREY_EULER_ZXY; *rotations receives the
 * number of rotation channels. */
bool mareyi_bvh_channel_order(const uint8_t *channels, uint32_t count, marey_euler_order *order,
                              uint32_t *rotations);

#endif
