/* The CPU probe behind marey_simd_level (marey/core.h): CPUID for the instruction sets,
 * XGETBV for the OS's side. A CPU may report AVX or AVX-512 while the OS does not save
 * those registers on a context switch (XCR0 bits clear); running the kernels there would
 * fault, so both must agree (Intel SDM vol. 1, 13.3 and 15.2: "detection of ... support").
 * The probe runs once; the level is one atomic int read by every dispatch. */
#include "cpu.h"
#include "internal.h"

#include <pthread.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define MAREYI_CPU_X86 1
#include <cpuid.h>
#endif

_Atomic int mareyi_simd_active = -1;

static pthread_once_t probe_once = PTHREAD_ONCE_INIT;
static marey_simd_level cpu_level;      /* written once, inside probe_once */
static marey_simd_level detected_level; /* min(cpu_level, the build's) */
static char env_unknown[32];           /* an unrecognised MAREY_SIMD_LEVEL, or "" */

#ifdef MAREYI_CPU_X86
/* XCR0: which register states the OS saves. XGETBV itself needs CPUID.1:ECX.OSXSAVE. */
static uint64_t read_xcr0(void)
{
    uint32_t lo, hi;
    __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
    return ((uint64_t)hi << 32) | lo;
}
#endif

static marey_simd_level probe(void)
{
#ifdef MAREYI_CPU_X86
    unsigned a, b, c, d;
    if (!__get_cpuid(1, &a, &b, &c, &d)) return MAREY_SIMD_SCALAR;
    const unsigned fma = 1u << 12, osxsave = 1u << 27, avx = 1u << 28; /* CPUID.1:ECX */
    if ((c & (fma | osxsave | avx)) != (fma | osxsave | avx)) return MAREY_SIMD_SCALAR;
    const uint64_t xcr0 = read_xcr0();
    /* bit 1 SSE (XMM), bit 2 AVX (upper YMM halves) */
    if ((xcr0 & 0x6) != 0x6) return MAREY_SIMD_SCALAR;
    if (__get_cpuid_max(0, NULL) < 7) return MAREY_SIMD_SCALAR;
    __cpuid_count(7, 0, a, b, c, d);
    const unsigned avx2 = 1u << 5; /* CPUID.(7,0):EBX */
    if (!(b & avx2)) return MAREY_SIMD_SCALAR;
    /* The AVX-512 kernels are compiled with -mavx512f -mavx512vl -mavx512dq (CMakeLists.txt):
     * those three, and the OS saving the opmask (bit 5) and the ZMM registers (bits 6, 7). */
    const unsigned f = 1u << 16, dq = 1u << 17, vl = 1u << 31;
    if ((b & (f | dq | vl)) == (f | dq | vl) && (xcr0 & 0xE0) == 0xE0) return MAREY_SIMD_AVX512;
    return MAREY_SIMD_AVX2;
#else
    return MAREY_SIMD_SCALAR;
#endif
}

marey_simd_level mareyi_simd_level_built(void)
{
#if defined(MAREY_NO_SIMD) || !defined(MAREYI_CPU_X86)
    return MAREY_SIMD_SCALAR;
#else
    return MAREY_SIMD_AVX512;
#endif
}

static bool parse_level(const char *s, marey_simd_level *out)
{
    for (int l = MAREY_SIMD_SCALAR; l <= MAREY_SIMD_AVX512; l++)
        if (!strcmp(s, marey_simd_level_name((marey_simd_level)l))) {
            *out = (marey_simd_level)l;
            return true;
        }
    return false;
}

static void probe_init(void)
{
    cpu_level = probe();
    marey_simd_level built = mareyi_simd_level_built();
    detected_level = cpu_level < built ? cpu_level : built;
    marey_simd_level level = detected_level, want;
    /* Read once: for benchmarks and tests that run a whole process at one level. */
    const char *env = getenv("MAREY_SIMD_LEVEL");
    if (env && *env && !parse_level(env, &want)) snprintf(env_unknown, sizeof env_unknown, "%s", env);
    else if (env && *env && want < level) level = want;
    atomic_store_explicit(&mareyi_simd_active, (int)level, memory_order_release);
}

marey_simd_level mareyi_simd_level_init(void)
{
    pthread_once(&probe_once, probe_init);
    return (marey_simd_level)atomic_load_explicit(&mareyi_simd_active, memory_order_acquire);
}

marey_simd_level mareyi_simd_level_cpu(void)
{
    pthread_once(&probe_once, probe_init);
    return cpu_level;
}

marey_simd_level marey_simd_level_detected(void)
{
    pthread_once(&probe_once, probe_init);
    return detected_level;
}

const char *marey_simd_level_env_unknown(void)
{
    pthread_once(&probe_once, probe_init);
    return env_unknown[0] ? env_unknown : NULL;
}

marey_result marey_set_simd_level(marey_simd_level level)
{
    if ((unsigned)level > MAREY_SIMD_AVX512) return MAREY_ERROR_INVALID_ARGUMENT;
    pthread_once(&probe_once, probe_init);
    if (level > detected_level) return MAREY_ERROR_UNSUPPORTED;
    atomic_store_explicit(&mareyi_simd_active, (int)level, memory_order_release);
    return MAREY_OK;
}

marey_simd_level marey_get_simd_level(void) { return mareyi_simd_level(); }

const char *marey_simd_level_name(marey_simd_level level)
{
    switch (level) {
    case MAREY_SIMD_SCALAR: return "scalar";
    case MAREY_SIMD_AVX2: return "avx2";
    case MAREY_SIMD_AVX512: return "avx512";
    default: return NULL;
    }
}
