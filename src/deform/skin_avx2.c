/* The SIMD skinning kernels (skin_simd.h) eight vertices wide, compiled with -mavx2 -mfma
 * (this file's name): mareyi_skin_lbs_avx2 and mareyi_skin_dqs_avx2. */
#define MAREYI_SKIN_W 8
#include "skin_simd.h"
