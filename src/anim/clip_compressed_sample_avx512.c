/* The compressed-clip runtime's kernels (clip_compressed_sample_avx2.c) compiled a second
 * time with AVX-512 F/VL/DQ enabled, as mareyi_mcl_*_avx512: the same source and the same
 * float operations in the same order (bit for bit the scalar reference's result, tested),
 * 8 tracks at a time still, but with 32 vector registers instead of 16: the blend's
 * polynomial, both candidate results and the transposition otherwise spill to the stack. */
#define MAREYI_MCL_KERNEL_AVX512 1
#include "clip_compressed_sample_avx2.c"
