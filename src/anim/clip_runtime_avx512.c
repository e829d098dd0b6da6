/* The clip runtime's block kernel (clip_runtime_avx2.c) compiled a second time with
 * AVX-512 F/VL/DQ enabled, as mareyi_clip_blocks_avx512: the same source and the same
 * float operations in the same order (bit for bit the scalar reference's result, tested),
 * but the compiler has 32 vector registers instead of 16 (the kernel's SoA keys, times and
 * masks otherwise spill to the stack) and the vec3 channels are written with one-uop
 * AVX-512 masked stores instead of vmaskmovps. */
#define MAREYI_CLIP_KERNEL_AVX512 1
#include "clip_runtime_avx2.c"
