/* The core services every tier uses: the allocator hooks (alloc, realloc with and without
 * a realloc hook, free with the size), buffers returned to the caller, the names of
 * warning codes and the version. */
#include "test_common.h"

#include <stdlib.h>
#include <string.h>

/* Hooks that record every call and keep the live byte count. */
typedef struct hooks {
    int allocs, reallocs, frees;
    long live;
    size_t last_free_size;
} hooks;

static void *h_alloc(void *user, size_t size)
{
    hooks *h = user;
    h->allocs++;
    h->live += (long)size;
    return malloc(size ? size : 1);
}

static void *h_realloc(void *user, void *ptr, size_t old_size, size_t new_size)
{
    hooks *h = user;
    h->reallocs++;
    h->live += (long)new_size - (long)old_size;
    return realloc(ptr, new_size ? new_size : 1);
}

static void h_free(void *user, void *ptr, size_t size)
{
    hooks *h = user;
    h->frees++;
    h->live -= (long)size;
    h->last_free_size = size;
    free(ptr);
}

/* A zeroed allocator (and NULL) is the C library's malloc/realloc/free; zero bytes still
 * give a pointer that frees. */
static void test_default_allocator(void **state)
{
    (void)state;
    marey_allocator zero;
    memset(&zero, 0, sizeof zero);
    const marey_allocator *each[2] = {NULL, &zero};
    for (int i = 0; i < 2; i++) {
        unsigned char *p = marey_alloc(each[i], 16);
        assert_non_null(p);
        for (int k = 0; k < 16; k++) p[k] = (unsigned char)k;
        p = marey_realloc(each[i], p, 16, 4096);
        assert_non_null(p);
        for (int k = 0; k < 16; k++) assert_int_equal(p[k], k); /* the content moved along */
        marey_free(each[i], p, 4096);
        void *z = marey_alloc(each[i], 0);
        assert_non_null(z);
        marey_free(each[i], z, 0);
        marey_free(each[i], NULL, 8); /* NULL is accepted */
    }
}

/* With hooks, every call goes to them with the sizes the caller gave. */
static void test_hooks_receive_every_call(void **state)
{
    (void)state;
    hooks h = {0};
    marey_allocator a = {h_alloc, h_realloc, h_free, &h};
    int *p = marey_alloc(&a, 10 * sizeof *p);
    assert_non_null(p);
    assert_int_equal(h.allocs, 1);
    assert_int_equal(h.live, 10 * sizeof *p);
    for (int i = 0; i < 10; i++) p[i] = i * i;
    p = marey_realloc(&a, p, 10 * sizeof *p, 1000 * sizeof *p);
    assert_non_null(p);
    assert_int_equal(h.reallocs, 1);
    assert_int_equal(h.allocs, 1);
    for (int i = 0; i < 10; i++) assert_int_equal(p[i], i * i);
    marey_free(&a, p, 1000 * sizeof *p);
    assert_int_equal(h.frees, 1);
    assert_int_equal(h.last_free_size, 1000 * sizeof *p);
    assert_int_equal(h.live, 0);
    marey_free(&a, NULL, 5); /* NULL never reaches the hook */
    assert_int_equal(h.frees, 1);
}

/* Without a realloc hook, realloc is alloc + copy of min(old, new) bytes + free of the old
 * block with its old size: growing and shrinking both keep the common prefix. */
static void test_realloc_without_realloc_hook(void **state)
{
    (void)state;
    hooks h = {0};
    marey_allocator a = {h_alloc, NULL, h_free, &h};
    unsigned char *p = marey_alloc(&a, 8);
    memcpy(p, "abcdefgh", 8);
    p = marey_realloc(&a, p, 8, 64);
    assert_non_null(p);
    assert_memory_equal(p, "abcdefgh", 8);
    assert_int_equal(h.allocs, 2);
    assert_int_equal(h.frees, 1);
    assert_int_equal(h.last_free_size, 8);
    p = marey_realloc(&a, p, 64, 3);
    assert_memory_equal(p, "abc", 3);
    assert_int_equal(h.last_free_size, 64);
    /* realloc of NULL is an allocation, with nothing to copy or free */
    unsigned char *q = marey_realloc(&a, NULL, 0, 5);
    assert_non_null(q);
    assert_int_equal(h.frees, 2);
    marey_free(&a, p, 3);
    marey_free(&a, q, 5);
    assert_int_equal(h.live, 0);
}

/* An allocation hook that fails: realloc returns NULL and leaves the old block alone. */
static void *failing_alloc(void *user, size_t size)
{
    (void)user;
    (void)size;
    return NULL;
}

static void test_realloc_failure_keeps_the_block(void **state)
{
    (void)state;
    hooks h = {0};
    marey_allocator ok = {h_alloc, NULL, h_free, &h};
    char *p = marey_alloc(&ok, 4);
    memcpy(p, "keep", 4);
    marey_allocator bad = {failing_alloc, NULL, h_free, &h};
    assert_null(marey_realloc(&bad, p, 4, 400));
    assert_int_equal(h.frees, 0);
    assert_memory_equal(p, "keep", 4);
    marey_free(&ok, p, 4);
    assert_int_equal(h.live, 0);
}

/* A buffer is released with its own allocator and its capacity (not its size), and comes
 * back zeroed; NULL and a zeroed buffer are accepted. */
static void test_buffer_free(void **state)
{
    (void)state;
    hooks h = {0};
    marey_buffer b;
    memset(&b, 0, sizeof b);
    b.allocator = (marey_allocator){h_alloc, h_realloc, h_free, &h};
    b.capacity = 32;
    b.data = marey_alloc(&b.allocator, b.capacity);
    b.size = 5;
    memcpy(b.data, "hello", 6);
    marey_buffer_free(&b);
    assert_int_equal(h.frees, 1);
    assert_int_equal(h.last_free_size, 32);
    assert_int_equal(h.live, 0);
    assert_null(b.data);
    assert_int_equal(b.size, 0);
    assert_int_equal(b.capacity, 0);
    assert_null(b.allocator.alloc_fn);
    marey_buffer_free(&b); /* zeroed: nothing to do */
    assert_int_equal(h.frees, 1);
    marey_buffer_free(NULL);
    /* a buffer from the default allocator */
    memset(&b, 0, sizeof b);
    b.capacity = 8;
    b.data = marey_alloc(NULL, 8);
    marey_buffer_free(&b);
    assert_null(b.data);
}

static void test_warning_code_names(void **state)
{
    (void)state;
    const char *want[MAREY_WARNING_CODE_COUNT] = {"warning", "repaired", "ignored", "approximated",
                                                  "unsupported"};
    for (int c = 0; c < MAREY_WARNING_CODE_COUNT; c++)
        assert_string_equal(marey_warning_code_string((marey_warning_code)c), want[c]);
    /* an unknown code reads as a plain warning, never NULL */
    assert_string_equal(marey_warning_code_string(MAREY_WARNING_CODE_COUNT), "warning");
    assert_string_equal(marey_warning_code_string((marey_warning_code)-1), "warning");
}

/* The version string is the header's MAJOR.MINOR.PATCH. */
static void test_version(void **state)
{
    (void)state;
    char want[32];
    snprintf(want, sizeof want, "%d.%d.%d", MAREY_VERSION_MAJOR, MAREY_VERSION_MINOR,
             MAREY_VERSION_PATCH);
    assert_string_equal(marey_version_string(), want);
    assert_string_equal(marey_version_string(), MAREY_VERSION_STRING);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_default_allocator),
        cmocka_unit_test(test_hooks_receive_every_call),
        cmocka_unit_test(test_realloc_without_realloc_hook),
        cmocka_unit_test(test_realloc_failure_keeps_the_block),
        cmocka_unit_test(test_buffer_free),
        cmocka_unit_test(test_warning_code_names),
        cmocka_unit_test(test_version),
    };
    return marey_test_run(tests, NULL, NULL);
}
