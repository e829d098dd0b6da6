/* marey's JSON reader and writer: a document tree parsed from bounded text (RFC 8259,
 * strictly), built by the writers and printed back. Not installed.
 *
 * Parsing (mareyi_json_parse):
 *   - the text is text[0..size): it need not be NUL-terminated, and nothing past size is read;
 *   - strict RFC 8259: no trailing commas, no leading zeros ("01"), no "+1", ".5" or "1.",
 *     no comments, no single quotes, no control characters (below U+0020) inside strings,
 *     only the eight escapes \" \\ \/ \b \f \n \r \t and \uXXXX, and the text must be UTF-8
 *     (overlong forms, surrogates encoded in UTF-8 and code points past U+10FFFF refused);
 *   - \uD83D\uDE00 (a UTF-16 surrogate pair) becomes the code point's UTF-8; a lone
 *     surrogate (a high one not followed by a low one, or a low one alone) is refused, as
 *     it names no character;
 *   - \u0000 is kept in strings: string_size counts the bytes, and the NUL-terminated view
 *     stops there; member names are NUL-terminated only, so a name is cut at a \u0000;
 *   - a UTF-8 byte order mark at the start is refused (RFC 8259 §8.1: JSON text must not
 *     begin with one; glTF's JSON chunk must not either);
 *   - numbers are the value strtod gives in the C locale whatever the process's locale,
 *     correctly rounded; a number whose magnitude overflows a double (1e400) is refused,
 *     so every parsed number is finite (glTF has no use for infinities); underflow gives
 *     the nearest double (1e-400 reads as 0, -1e-400 as -0);
 *   - duplicate keys in an object: both members stay in the tree (mareyi_json_at and the
 *     FOR_EACH see both, in order), and mareyi_json_get returns the last one, as
 *     ECMAScript's JSON.parse does;
 *   - nesting deeper than max_depth arrays and objects is refused before any more is read,
 *     the error located at the bracket that went too deep; max_depth is at most
 *     MAREYI_JSON_MAX_DEPTH_CAP (the parser recurses once per level);
 *   - every byte of the tree and of the parser's scratch comes from options->allocator
 *     and counts against options->memory_limit (the peak of what is held at once);
 *   - errors go into the caller's marey_error (no global state): MAREY_ERROR_PARSE with
 *     the byte offset and the 1-based line and column of the failure, MAREY_ERROR_LIMIT
 *     for the size, depth, element count and memory limits, MAREY_ERROR_OUT_OF_MEMORY when
 *     the allocator fails.
 *
 * The tree: every value is one mareyi_json. Arrays and objects hold their elements in
 * order in `items`, so mareyi_json_at is constant time; an object's elements carry their
 * member names in `key`. Values remember the allocator they came from (a pointer: the
 * allocator must outlive them), and mareyi_json_free releases a value with all it holds.
 *
 * Printing (mareyi_json_print): compact, or indented with one tab per level (objects one
 * member per line as "key":<tab>value, arrays on one line separated by ", "). Numbers
 * print as integers when they are integers below 2^53 in magnitude, otherwise with the
 * fewest of 15, 16 or 17 significant digits that read back as the same double; -0
 * prints as -0. Strings escape '"', '\\' and every control character (\b \f \n \r \t,
 * the rest as \u00XX); other bytes are copied. Printing is locale-independent too. */
#ifndef MAREYI_JSON_H
#define MAREYI_JSON_H

#include "internal.h"
#include "strbuf.h"

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define MAREYI_JSON_MAX_DEPTH_DEFAULT 64u
#define MAREYI_JSON_MAX_DEPTH_CAP 4096u

typedef enum mareyi_json_type {
    MAREYI_JSON_NULL = 0,
    MAREYI_JSON_FALSE,
    MAREYI_JSON_TRUE,
    MAREYI_JSON_NUMBER,
    MAREYI_JSON_STRING,
    MAREYI_JSON_ARRAY,
    MAREYI_JSON_OBJECT,
} mareyi_json_type;

typedef struct mareyi_json mareyi_json;
struct mareyi_json {
    mareyi_json **items;       /* arrays and objects: count elements, in order */
    const char *key;           /* member name (NUL-terminated) in an object; NULL otherwise */
    const char *string;        /* strings: the value, NUL-terminated; NULL otherwise */
    double number;             /* numbers: the value (finite once parsed) */
    size_t string_size;        /* bytes of string, without the NUL (it may hold NULs) */
    const marey_allocator *allocator; /* what this value came from; NULL: the C library's */
    size_t block_size;         /* bytes of this value's own allocation */
    int count;                 /* arrays and objects: elements */
    int capacity;              /* room in items */
    uint8_t type;              /* mareyi_json_type */
    uint8_t own;               /* which of key / string are separate allocations (json.c) */
};

typedef struct mareyi_json_options {
    const char *file;             /* names the input in errors (NULL: none) */
    size_t max_size;              /* bytes of text; 0: MAREYI_FILE_MAX_DEFAULT (services.h) */
    size_t memory_limit;          /* bytes the tree and the parser's scratch may hold; 0: no limit */
    uint32_t max_depth;           /* nesting of arrays and objects; 0: MAREYI_JSON_MAX_DEPTH_DEFAULT */
    const marey_allocator *allocator; /* NULL: the C library's; must outlive the tree */
    const char *depth_name;       /* the caller's name of max_depth, said in its error (NULL: none) */
} mareyi_json_options;

/* Parses text[0..size) into *out_root (NULL on failure), released with mareyi_json_free.
 * MAREY_ERROR_INVALID_ARGUMENT for NULL text or out_root. options may be NULL. */
MAREYI_API marey_result mareyi_json_parse(const char *text, size_t size,
                                          const mareyi_json_options *options,
                                          mareyi_json **out_root, marey_error *error);

/* Releases v and everything it holds. NULL is accepted. v must not be an element of
 * another value (the parent would keep a dangling pointer). */
MAREYI_API void mareyi_json_free(mareyi_json *v);

/* ---- reading. Each accepts NULL (and a value of the wrong type) and then gives NULL,
 * 0 or false. */
/* Member `key` of an object (exact bytes, case-sensitive; the last of duplicates). */
MAREYI_API mareyi_json *mareyi_json_get(const mareyi_json *obj, const char *key);
/* Element `index` of an array or object. */
MAREYI_API mareyi_json *mareyi_json_at(const mareyi_json *v, size_t index);
/* Elements of an array or object; 0 for anything else. */
MAREYI_API int mareyi_json_size(const mareyi_json *v);

static inline bool mareyi_json_is_null(const mareyi_json *v) { return v && v->type == MAREYI_JSON_NULL; }
static inline bool mareyi_json_is_bool(const mareyi_json *v)
{
    return v && (v->type == MAREYI_JSON_TRUE || v->type == MAREYI_JSON_FALSE);
}
static inline bool mareyi_json_is_true(const mareyi_json *v) { return v && v->type == MAREYI_JSON_TRUE; }
static inline bool mareyi_json_is_number(const mareyi_json *v) { return v && v->type == MAREYI_JSON_NUMBER; }
static inline bool mareyi_json_is_string(const mareyi_json *v) { return v && v->type == MAREYI_JSON_STRING; }
static inline bool mareyi_json_is_array(const mareyi_json *v) { return v && v->type == MAREYI_JSON_ARRAY; }
static inline bool mareyi_json_is_object(const mareyi_json *v) { return v && v->type == MAREYI_JSON_OBJECT; }
/* The number (NaN when v is not one, so that a range check on it fails) and the string
 * (NULL when v is not one). */
static inline double mareyi_json_number_value(const mareyi_json *v)
{
    return v && v->type == MAREYI_JSON_NUMBER ? v->number : (double)NAN;
}
static inline const char *mareyi_json_string_value(const mareyi_json *v)
{
    return v && v->type == MAREYI_JSON_STRING ? v->string : NULL;
}

/* for each element `el` (a pointer declared by the caller) of array or object `v`. */
#define MAREYI_JSON_FOR_EACH(el, v) \
    for (size_t el##_index_ = 0; ((el) = mareyi_json_at((v), el##_index_)) != NULL; el##_index_++)

/* ---- building. Each new value comes from `allocator` (NULL: the C library's); NULL when
 * that fails. */
MAREYI_API mareyi_json *mareyi_json_new_null(const marey_allocator *allocator);
MAREYI_API mareyi_json *mareyi_json_new_bool(const marey_allocator *allocator, bool b);
MAREYI_API mareyi_json *mareyi_json_new_number(const marey_allocator *allocator, double d);
/* A copy of s (NULL: ""). */
MAREYI_API mareyi_json *mareyi_json_new_string(const marey_allocator *allocator, const char *s);
/* s itself, not copied: it must outlive the value, and is never released by it. */
MAREYI_API mareyi_json *mareyi_json_new_string_ref(const marey_allocator *allocator, const char *s);
MAREYI_API mareyi_json *mareyi_json_new_array(const marey_allocator *allocator);
MAREYI_API mareyi_json *mareyi_json_new_object(const marey_allocator *allocator);

/* Appends item to an array (key NULL) or, as member `key` (copied), to an object. On
 * success the container owns item; false (item still the caller's, the container
 * unchanged) when the container is NULL or of the wrong kind, item is NULL or already
 * has a key, or memory runs out. */
MAREYI_API bool mareyi_json_append(mareyi_json *array, mareyi_json *item);
MAREYI_API bool mareyi_json_put(mareyi_json *obj, const char *key, mareyi_json *item);
/* New members of obj made from the object's allocator; the new value, or NULL when it
 * could not be made or added. */
MAREYI_API mareyi_json *mareyi_json_put_number(mareyi_json *obj, const char *key, double d);
MAREYI_API mareyi_json *mareyi_json_put_string(mareyi_json *obj, const char *key, const char *s);
MAREYI_API mareyi_json *mareyi_json_put_array(mareyi_json *obj, const char *key);
MAREYI_API mareyi_json *mareyi_json_put_object(mareyi_json *obj, const char *key);

/* ---- printing. Appends v's text to out (indented: see the top); false when out failed
 * (out of memory). */
MAREYI_API bool mareyi_json_print(const mareyi_json *v, bool indent, mareyi_strbuf *out);

#endif
