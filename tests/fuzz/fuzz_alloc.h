/* An allocator for fuzz targets that fails its fail_at-th allocation and counts the bytes
 * outstanding, so a target can check that a load hit by an allocation failure reports
 * MAREY_ERROR_OUT_OF_MEMORY and hands every byte back. A 16-byte header before each block
 * keeps its size, so a free given the wrong size aborts too (the allocator hooks pass the
 * size back: see marey_allocator in marey/core.h). Header-only: each target is one file. */
#ifndef MAREY_FUZZ_ALLOC_H
#define MAREY_FUZZ_ALLOC_H

#include "marey/core.h"

#include <stdlib.h>
#include <string.h>

typedef struct fuzz_failing {
    size_t count, fail_at, outstanding;
} fuzz_failing;

static void *fuzz_failing_alloc(void *user, size_t size)
{
    fuzz_failing *f = (fuzz_failing *)user;
    if (++f->count == f->fail_at) return NULL;
    unsigned char *p = (unsigned char *)malloc(16 + (size ? size : 1));
    if (!p) return NULL;
    memcpy(p, &size, sizeof size);
    f->outstanding += size;
    return p + 16;
}

static void fuzz_failing_free(void *user, void *ptr, size_t size)
{
    fuzz_failing *f = (fuzz_failing *)user;
    if (!ptr) return;
    unsigned char *p = (unsigned char *)ptr - 16;
    size_t real;
    memcpy(&real, p, sizeof real);
    if (real != size) abort();
    f->outstanding -= real;
    free(p);
}

/* The allocator hooks for f, whose fail_at-th allocation fails (0: none does). */
static marey_allocator fuzz_failing_allocator(fuzz_failing *f, size_t fail_at)
{
    memset(f, 0, sizeof *f);
    f->fail_at = fail_at;
    marey_allocator a;
    memset(&a, 0, sizeof a);
    a.alloc_fn = fuzz_failing_alloc;
    a.free_fn = fuzz_failing_free;
    a.user = f;
    return a;
}

#endif
