/* Allocation-failure sweeps (as ufbx's test runner does them): a counting allocator that
 * fails its N-th allocation, and a driver that runs a call with N = 1, 2, ... until the
 * call no longer meets a failure. Every failing run must return
 * MAREY_ERROR_OUT_OF_MEMORY, release everything it allocated (outstanding bytes back to
 * zero, every free given the size that was allocated) and leave no output file.
 *
 * Use (a loader):
 *     static marey_result load(void *user, const marey_allocator *al, marey_error *err)
 *     {
 *         marey_load_options o = {.allocator = *al};
 *         marey_asset *a = NULL;
 *         marey_result r = marey_bvh_load_memory(text, size, "x.bvh", &o, &a, err);
 *         marey_asset_free(a);          // a success must release too: the sweep checks
 *         return r;                     // that nothing is left after every run
 *     }
 *     marey_test_alloc_sweep("bvh load", load, NULL, NULL);
 *
 * Header-only (static functions) so that any test program can include it after
 * test_common.h. */
#ifndef MAREY_TEST_ALLOC_SWEEP_H
#define MAREY_TEST_ALLOC_SWEEP_H

#include "test_common.h"

#include "marey/core.h"

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

typedef struct marey_test_counting_allocator {
    marey_allocator allocator; /* hooks whose user is this struct: pass &c.allocator */
    size_t fail_at;            /* 1-based index of the allocation that fails; 0: none */
    size_t count;              /* allocations (alloc and realloc) attempted so far */
    size_t outstanding_bytes;  /* allocated and not yet freed */
    size_t outstanding_blocks;
    size_t peak_bytes;
    size_t size_mismatches;    /* frees or reallocs given a size other than the block's */
    bool failed;               /* the injected failure happened */
} marey_test_counting_allocator;

/* Every block carries a header with its size, so that the allocator checks the sizes
 * marey passes to free and realloc (marey_free's size argument is part of the contract).
 * 16 bytes keep the 16-byte alignment malloc gives. */
#define MAREY_TEST_ALLOC_HEADER 16u

static inline bool marey_test_counting_fail_now(marey_test_counting_allocator *c)
{
    c->count++;
    if (c->fail_at && c->count == c->fail_at) {
        c->failed = true;
        return true;
    }
    return false;
}

static inline void *marey_test_counting_alloc(void *user, size_t size)
{
    marey_test_counting_allocator *c = (marey_test_counting_allocator *)user;
    if (marey_test_counting_fail_now(c)) return NULL;
    unsigned char *p = (unsigned char *)malloc(MAREY_TEST_ALLOC_HEADER + (size ? size : 1));
    if (!p) return NULL;
    memcpy(p, &size, sizeof size);
    c->outstanding_bytes += size;
    c->outstanding_blocks++;
    if (c->outstanding_bytes > c->peak_bytes) c->peak_bytes = c->outstanding_bytes;
    return p + MAREY_TEST_ALLOC_HEADER;
}

static inline void marey_test_counting_free(void *user, void *ptr, size_t size)
{
    marey_test_counting_allocator *c = (marey_test_counting_allocator *)user;
    if (!ptr) return;
    unsigned char *p = (unsigned char *)ptr - MAREY_TEST_ALLOC_HEADER;
    size_t real;
    memcpy(&real, p, sizeof real);
    if (real != size) c->size_mismatches++;
    c->outstanding_bytes -= real;
    c->outstanding_blocks--;
    free(p);
}

static inline void *marey_test_counting_realloc(void *user, void *ptr, size_t old_size, size_t new_size)
{
    marey_test_counting_allocator *c = (marey_test_counting_allocator *)user;
    if (!ptr) return marey_test_counting_alloc(user, new_size);
    if (marey_test_counting_fail_now(c)) return NULL;
    unsigned char *p = (unsigned char *)ptr - MAREY_TEST_ALLOC_HEADER;
    size_t real;
    memcpy(&real, p, sizeof real);
    if (real != old_size) c->size_mismatches++;
    unsigned char *q = (unsigned char *)realloc(p, MAREY_TEST_ALLOC_HEADER + (new_size ? new_size : 1));
    if (!q) return NULL;
    memcpy(q, &new_size, sizeof new_size);
    c->outstanding_bytes = c->outstanding_bytes - real + new_size;
    if (c->outstanding_bytes > c->peak_bytes) c->peak_bytes = c->outstanding_bytes;
    return q + MAREY_TEST_ALLOC_HEADER;
}

/* A counting allocator whose fail_at-th allocation fails (0: none fails). */
static inline void marey_test_counting_init(marey_test_counting_allocator *c, size_t fail_at)
{
    memset(c, 0, sizeof *c);
    c->allocator.alloc_fn = marey_test_counting_alloc;
    c->allocator.realloc_fn = marey_test_counting_realloc;
    c->allocator.free_fn = marey_test_counting_free;
    c->allocator.user = c;
    c->fail_at = fail_at;
}

/* The call under test: uses `allocator` for everything, releases whatever it made
 * before returning (on success too), and returns its result. */
typedef marey_result (*marey_test_sweep_fn)(void *user, const marey_allocator *allocator,
                                             marey_error *error);

/* Runs fn once without failures (which must succeed), then with the N-th allocation
 * failing for every N up to the count that run needed. `output` (may be NULL) is a file
 * the call writes: it is removed before each run and must not exist after a failing one.
 * Fails the running cmocka test on any violation, naming `what` and N. Returns the
 * number of allocations the successful run made. */
static inline size_t marey_test_alloc_sweep(const char *what, marey_test_sweep_fn fn, void *user,
                                     const char *output)
{
    marey_test_counting_allocator c;
    marey_error err;
    marey_test_counting_init(&c, 0);
    memset(&err, 0, sizeof err);
    if (output) remove(output);
    marey_result r = fn(user, &c.allocator, &err);
    if (r != MAREY_OK) fail_msg("%s: fails without injected failures: %s", what, err.message);
    if (c.outstanding_bytes || c.outstanding_blocks || c.size_mismatches)
        fail_msg("%s: %zu bytes in %zu blocks left, %zu size mismatches after success", what,
                 c.outstanding_bytes, c.outstanding_blocks, c.size_mismatches);
    size_t total = c.count;
    for (size_t n = 1; n <= total; n++) {
        if (output) remove(output);
        marey_test_counting_init(&c, n);
        memset(&err, 0, sizeof err);
        r = fn(user, &c.allocator, &err);
        if (!c.failed)
            fail_msg("%s: run %zu of %zu allocated less than the successful run", what, n, total);
        if (r != MAREY_ERROR_OUT_OF_MEMORY)
            fail_msg("%s: allocation %zu of %zu failed but the call returned %s (%s)", what, n,
                     total, marey_result_string(r), err.message);
        if (err.result != MAREY_ERROR_OUT_OF_MEMORY)
            fail_msg("%s: allocation %zu of %zu: the error record says %s", what, n, total,
                     marey_result_string(err.result));
        if (c.outstanding_bytes || c.outstanding_blocks || c.size_mismatches)
            fail_msg("%s: allocation %zu of %zu failed: %zu bytes in %zu blocks leaked, %zu "
                     "size mismatches",
                     what, n, total, c.outstanding_bytes, c.outstanding_blocks, c.size_mismatches);
        if (output && access(output, F_OK) == 0)
            fail_msg("%s: allocation %zu of %zu failed but %s was written", what, n, total, output);
    }
    if (output) remove(output);
    print_message("%s: %zu allocations, each failed once\n", what, total);
    return total;
}

#endif
