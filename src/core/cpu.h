/* The one CPU probe and the process-wide SIMD level (marey_simd_level, marey/core.h) that
 * every module's kernel dispatch reads. Not installed. */
#ifndef MAREYI_CPU_H
#define MAREYI_CPU_H

#include "marey/core.h"

#include <stdatomic.h>

/* The level in use; -1 until the first query has probed the CPU and read MAREY_SIMD_LEVEL. */
extern _Atomic int mareyi_simd_active;
/* Probes once (thread-safe: pthread_once) and returns the level in use. */
marey_simd_level mareyi_simd_level_init(void);

/* The level the kernel dispatch uses now: one relaxed atomic load once initialised, so it
 * may be read on every call. */
static inline marey_simd_level mareyi_simd_level(void)
{
    int l = atomic_load_explicit(&mareyi_simd_active, memory_order_relaxed);
    return l >= 0 ? (marey_simd_level)l : mareyi_simd_level_init();
}

/* What the CPU and its OS support, whatever the build has (for the tests). */
marey_simd_level mareyi_simd_level_cpu(void);
/* The widest level this build has kernels for: SCALAR under MAREY_NO_SIMD or off x86. */
marey_simd_level mareyi_simd_level_built(void);

#endif
