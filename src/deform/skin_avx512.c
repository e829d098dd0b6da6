/* The SIMD skinning kernels (skin_simd.h) sixteen vertices wide, compiled with -mavx512f
 * -mavx512vl -mavx512dq (this file's name): mareyi_skin_lbs_avx512 and
 * mareyi_skin_dqs_avx512. */
#define MAREYI_SKIN_W 16
#include "skin_simd.h"
