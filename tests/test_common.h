/* Helpers shared by marey's cmocka tests.
 *
 * Skips. A test that cannot run here (no reference data, no graphics device, no
 * validator) calls MAREY_SKIP with the reason, never cmocka's bare skip(): cmocka alone
 * exits 0 when tests skip, which reads as "passed". Every test program's main ends with
 *     return marey_test_run(tests, setup, teardown);
 * which exits
 *     1   when any test failed (a skip never hides a failure: the other tests still run),
 *     77  when none failed but at least one skipped (ctest's SKIP_RETURN_CODE: the program
 *         is reported as skipped, not passed, even if only one of its tests skipped),
 *     0   when every test ran and passed.
 * With MAREY_FORBID_SKIPS=1 in the environment (CI), a would-be skip fails the test
 * instead, with the reason, so that a missing dependency cannot pass silently. */
#ifndef MAREY_TEST_COMMON_H
#define MAREY_TEST_COMMON_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <math.h>
#include <stdbool.h>
#include <stdio.h>

#include "marey/core.h"

#if defined(__GNUC__)
#define MAREY_TEST_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define MAREY_TEST_PRINTF(f, a)
#endif

/* Records a skip of the running test and prints "SKIP: <reason>"; under
 * MAREY_FORBID_SKIPS=1 fails the test with the reason instead (and does not return). */
void marey_test_note_skip(const char *file, int line, const char *fmt, ...)
    MAREY_TEST_PRINTF(3, 4);
/* Skips the running test, saying why (printf-style). */
#define MAREY_SKIP(...)                                                                          \
    do {                                                                                         \
        marey_test_note_skip(__FILE__, __LINE__, __VA_ARGS__);                                   \
        _skip(__FILE__, __LINE__);                                                               \
    } while (0)
/* cmocka's bare skip() would neither say why nor be counted: use MAREY_SKIP. */
#undef skip
#define skip() use_MAREY_SKIP_with_a_reason_instead_of_skip()

/* True when MAREY_FORBID_SKIPS is set to anything but "" or "0". */
bool marey_test_skips_forbidden(void);
/* How many tests of this program have skipped so far. */
unsigned marey_test_skipped(void);

/* Runs a group of tests and turns cmocka's count of failures into the exit code above. */
int marey_test_exit_code(int failed);
#define marey_test_run(tests, setup, teardown)                                                   \
    marey_test_exit_code(cmocka_run_group_tests(tests, setup, teardown))

/* Path of a file under ../shared (the reference data), or NULL when ../shared is absent.
 * The returned string is static storage, overwritten by the next call. */
const char *marey_test_shared_path(const char *relative);
/* Skips the current test with a message when ../shared/<relative> is absent. */
#define MAREY_REQUIRE_SHARED(relative_path, out_path)                                            \
    do {                                                                                         \
        (out_path) = marey_test_shared_path(relative_path);                                      \
        if (!(out_path))                                                                         \
            MAREY_SKIP("../shared/%s is absent; this test needs the reference data",            \
                       (relative_path));                                                         \
    } while (0)

/* The result of opening a graphics device (marey_renderer_create, marey_skin_gpu_create):
 * MAREY_ERROR_NO_DEVICE skips the test (no EGL / OpenGL ES 3 device here); any other
 * failure is a failure of the test, never a skip. `message` is the error's text. */
#define MAREY_REQUIRE_DEVICE(result, message)                                                    \
    do {                                                                                         \
        marey_result r_ = (result);                                                              \
        if (r_ == MAREY_ERROR_NO_DEVICE)                                                         \
            MAREY_SKIP("no EGL/OpenGL ES 3 device: %s", (message));                              \
        if (r_ != MAREY_OK)                                                                      \
            fail_msg("opening the graphics device failed (%s), which is not a missing "         \
                     "device: %s", marey_result_string(r_), (message));                          \
    } while (0)

/* A temporary directory for the test's outputs (created on first use). */
const char *marey_test_tmpdir(void);

/* The whole of the file at `path` in a buffer the caller frees, with a NUL after its bytes
 * (so that a text file reads as a string); *size, when size is not NULL, is its length
 * without the NUL. NULL when the file cannot be opened or read. */
char *marey_test_read_file(const char *path, size_t *size);

/* The base64 (RFC 4648 §4, padded) of n bytes, NUL-terminated, in a buffer the caller
 * frees: the payload of a ";base64" data: URI. */
char *marey_test_base64(const void *data, size_t n);

/* A piece of bytes (of a GLB's BIN chunk). */
typedef struct marey_test_bytes {
    const void *data;
    size_t size;
} marey_test_bytes;

/* A GLB (glTF 2.0's binary container) built in memory: the 12-byte header, the JSON chunk
 * (`json`, padded with spaces to a multiple of 4), then, when `piece_count` > 0, a BIN
 * chunk of the pieces one after another, each starting on a multiple of 4 (zero bytes
 * between them and at the end). The buffer is the caller's to free; *size is its length. */
uint8_t *marey_test_glb(const char *json, const marey_test_bytes *pieces, size_t piece_count,
                        size_t *size);

/* assert |a - b| <= tol with the values printed on failure. */
#define assert_near(a, b, tol)                                                                   \
    do {                                                                                         \
        double a_ = (double)(a), b_ = (double)(b), t_ = (double)(tol);                           \
        if (!(fabs(a_ - b_) <= t_)) fail_msg("%s = %.9g, %s = %.9g, |diff| %.3g > %.3g", #a, a_, \
                                             #b, b_, fabs(a_ - b_), t_);                         \
    } while (0)

#endif
