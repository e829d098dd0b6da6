/* Internal pieces of the glTF loader shared by src/io/gltf_load*.c. Not installed. */
#ifndef MAREYI_GLTF_LOAD_INTERNAL_H
#define MAREYI_GLTF_LOAD_INTERNAL_H

#include "internal.h"
#include "marey/asset.h"
#include "marey/core.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* The GLB container (glTF 2.0 spec, section 4.4): a 12-byte header (magic "glTF",
 * version 2, total length), then chunks of (length, type, data), the first one JSON, an
 * optional second one BIN. */
#define MAREYI_GLB_MAGIC 0x46546C67u      /* "glTF" little-endian */
#define MAREYI_GLB_CHUNK_JSON 0x4E4F534Au /* "JSON" */
#define MAREYI_GLB_CHUNK_BIN 0x004E4942u  /* "BIN\0" */

typedef struct mareyi_glb {
    const uint8_t *json;
    size_t json_size;
    const uint8_t *bin; /* NULL when the file has no BIN chunk */
    size_t bin_size;
} mareyi_glb;

/* True when the data starts with the GLB magic. */
bool mareyi_glb_detect(const void *data, size_t size);
/* Splits a GLB into its JSON and BIN chunks (pointers into `data`). Checks the header,
 * the version, the total length and every chunk length against the data actually
 * present. `name` is the file name put in the error; `asset` (may be NULL) collects
 * warnings about misaligned chunks, unknown chunk types and trailing bytes (failing with
 * MAREY_ERROR_OUT_OF_MEMORY when one cannot be kept). */
marey_result mareyi_glb_split(const void *data, size_t size, const char *name, marey_asset *asset,
                              mareyi_glb *out, marey_error *error);

/* Strict base64 (RFC 4648, section 4): the standard alphabet, '=' padding only at the
 * end, no whitespace. mareyi_base64_decoded_size gives the exact decoded size (or fails
 * with the offset of the first bad character); the decoder writes that many bytes. */
bool mareyi_base64_decoded_size(const char *text, size_t length, size_t *out_size,
                                size_t *bad_offset);
void mareyi_base64_decode(const char *text, size_t length, uint8_t *out);

/* Percent-decoding of the data of a data: URI without ";base64" (RFC 2397, RFC 3986
 * section 2.1): "%XX" is the byte 0xXX, every other character stands for itself. Writes
 * at most `length` bytes to `out` and their count to *out_size; false (with the offset of
 * the bad '%' in *bad_offset) when a '%' is not followed by two hexadecimal digits. */
bool mareyi_percent_decode(const char *text, size_t length, uint8_t *out, size_t *out_size,
                           size_t *bad_offset);

/* The MIME type told by an encoded image's signature: "image/png", "image/jpeg",
 * "image/webp", "image/ktx2", or NULL when none matches. */
const char *mareyi_image_sniff(const uint8_t *data, size_t size);

#endif
