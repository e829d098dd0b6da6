/* The byte-level parts of glTF loading: the GLB container, base64 and percent-encoded
 * data: URIs, image signatures. */
#include "gltf_load_internal.h"

#include <string.h>

static uint32_t read_u32le(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

bool mareyi_glb_detect(const void *data, size_t size)
{
    return data && size >= 4 && read_u32le((const uint8_t *)data) == MAREYI_GLB_MAGIC;
}

static marey_result glb_fail(marey_error *error, const char *name, uint64_t offset,
                             marey_result code, const char *fmt, ...) MAREYI_PRINTF(5, 6);
static marey_result glb_fail(marey_error *error, const char *name, uint64_t offset,
                             marey_result code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    mareyi_vfail(error, code, fmt, ap);
    va_end(ap);
    mareyi_error_where(error, name, "", 0, 0);
    if (error) error->byte_offset = offset;
    return code;
}

/* The GLB's own warnings have no JSON path: they name the chunk and its byte offset. A
 * warning that cannot be kept for want of memory fails the load. */
#define GLB_WARN(at, code, ...)                                                                \
    do {                                                                                       \
        if (asset && !marey_asset_warn_at(asset, (code), NULL, 0, __VA_ARGS__))                \
            return glb_fail(error, name, (at), MAREY_ERROR_OUT_OF_MEMORY,                      \
                            "out of memory keeping a warning");                                \
    } while (0)

marey_result mareyi_glb_split(const void *data, size_t size, const char *name, marey_asset *asset,
                              mareyi_glb *out, marey_error *error)
{
    const uint8_t *p = (const uint8_t *)data;
    memset(out, 0, sizeof *out);
    if (size < 12)
        return glb_fail(error, name, 0, MAREY_ERROR_PARSE,
                        "truncated GLB: %zu bytes, the header alone needs 12", size);
    if (read_u32le(p) != MAREYI_GLB_MAGIC)
        return glb_fail(error, name, 0, MAREY_ERROR_PARSE,
                        "bad GLB magic 0x%08x (expected 0x%08x, \"glTF\")", read_u32le(p),
                        MAREYI_GLB_MAGIC);
    uint32_t version = read_u32le(p + 4);
    if (version != 2)
        return glb_fail(error, name, 4, MAREY_ERROR_UNSUPPORTED,
                        "GLB version %u is not supported (only version 2)", version);
    uint32_t length = read_u32le(p + 8);
    if (length < 12)
        return glb_fail(error, name, 8, MAREY_ERROR_PARSE,
                        "GLB header length %u is shorter than the header itself", length);
    if (length > size)
        return glb_fail(error, name, 8, MAREY_ERROR_PARSE,
                        "truncated GLB: the header says %u bytes, only %zu are present", length,
                        size);
    if (length < size)
        GLB_WARN(length, MAREY_WARNING_IGNORED,
                 "%zu bytes after the end of the GLB (length %u) were ignored", size - length,
                 length);
    size_t at = 12;
    uint32_t chunk = 0;
    while (at < length) {
        if (length - at < 8)
            return glb_fail(error, name, at, MAREY_ERROR_PARSE,
                            "truncated GLB: chunk %u header at byte %zu needs 8 bytes, %zu remain",
                            chunk, at, (size_t)(length - at));
        uint32_t clen = read_u32le(p + at);
        uint32_t ctype = read_u32le(p + at + 4);
        if (clen > length - at - 8)
            return glb_fail(error, name, at, MAREY_ERROR_PARSE,
                            "GLB chunk %u length %u runs past the end of the file (%zu bytes "
                            "remain after its header)",
                            chunk, clen, (size_t)(length - at - 8));
        /* The spec pads every chunk to 4 bytes; files that do not are still readable. */
        if (clen & 3u)
            GLB_WARN(at, MAREY_WARNING_GENERAL, "GLB chunk %u length %u is not a multiple of 4",
                     chunk, clen);
        const uint8_t *cdata = p + at + 8;
        if (chunk == 0) {
            if (ctype != MAREYI_GLB_CHUNK_JSON)
                return glb_fail(error, name, at + 4, MAREY_ERROR_PARSE,
                                "the first GLB chunk has type 0x%08x, not JSON (0x%08x)", ctype,
                                MAREYI_GLB_CHUNK_JSON);
            out->json = cdata;
            out->json_size = clen;
        } else if (chunk == 1 && ctype == MAREYI_GLB_CHUNK_BIN) {
            out->bin = cdata;
            out->bin_size = clen;
        } else if (ctype == MAREYI_GLB_CHUNK_JSON || ctype == MAREYI_GLB_CHUNK_BIN) {
            return glb_fail(error, name, at + 4, MAREY_ERROR_PARSE,
                            "GLB chunk %u is a second %s chunk", chunk,
                            ctype == MAREYI_GLB_CHUNK_JSON ? "JSON" : "BIN");
        } else {
            GLB_WARN(at, MAREY_WARNING_IGNORED, "GLB chunk %u of unknown type 0x%08x was ignored",
                     chunk, ctype);
        }
        at += 8 + (size_t)clen;
        chunk++;
    }
    if (!out->json)
        return glb_fail(error, name, 12, MAREY_ERROR_PARSE, "the GLB has no JSON chunk");
    return MAREY_OK;
}

/* ---- base64 -------------------------------------------------------------------------- */

static int b64_value(unsigned char c)
{
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
}

bool mareyi_base64_decoded_size(const char *text, size_t length, size_t *out_size,
                                size_t *bad_offset)
{
    size_t pad = 0;
    if (length >= 1 && text[length - 1] == '=') pad++;
    if (length >= 2 && text[length - 2] == '=') pad++;
    size_t body = length - pad;
    for (size_t i = 0; i < body; i++) {
        if (b64_value((unsigned char)text[i]) < 0) {
            *bad_offset = i;
            return false;
        }
    }
    /* With padding the length is a multiple of 4; without it, a remainder of 1 cannot
     * encode a whole byte. */
    if ((pad && (length & 3u)) || (body & 3u) == 1) {
        *bad_offset = length;
        return false;
    }
    *out_size = body / 4 * 3 + ((body & 3u) ? (body & 3u) - 1 : 0);
    return true;
}

void mareyi_base64_decode(const char *text, size_t length, uint8_t *out)
{
    while (length && text[length - 1] == '=') length--;
    size_t o = 0;
    uint32_t acc = 0;
    int bits = 0;
    for (size_t i = 0; i < length; i++) {
        acc = (acc << 6) | (uint32_t)b64_value((unsigned char)text[i]);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out[o++] = (uint8_t)(acc >> bits);
        }
    }
}

/* ---- percent-encoded data: URIs ------------------------------------------------------- */

static int hex_digit(char ch)
{
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

bool mareyi_percent_decode(const char *text, size_t length, uint8_t *out, size_t *out_size,
                           size_t *bad_offset)
{
    size_t o = 0;
    for (size_t i = 0; i < length; i++) {
        if (text[i] != '%') {
            out[o++] = (uint8_t)text[i];
            continue;
        }
        if (length - i < 3 || hex_digit(text[i + 1]) < 0 || hex_digit(text[i + 2]) < 0) {
            *bad_offset = i;
            return false;
        }
        out[o++] = (uint8_t)(hex_digit(text[i + 1]) * 16 + hex_digit(text[i + 2]));
        i += 2;
    }
    *out_size = o;
    return true;
}

/* ---- image signatures ------------------------------------------------------------------ */

const char *mareyi_image_sniff(const uint8_t *data, size_t size)
{
    static const uint8_t png[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
    static const uint8_t ktx2[12] = {0xAB, 'K', 'T', 'X', ' ', '2', '0', 0xBB, 0x0D, 0x0A, 0x1A, 0x0A};
    if (!data) return NULL;
    if (size >= 8 && !memcmp(data, png, 8)) return "image/png";
    if (size >= 3 && data[0] == 0xFF && data[1] == 0xD8 && data[2] == 0xFF) return "image/jpeg";
    if (size >= 12 && !memcmp(data, "RIFF", 4) && !memcmp(data + 8, "WEBP", 4)) return "image/webp";
    if (size >= 12 && !memcmp(data, ktx2, 12)) return "image/ktx2";
    return NULL;
}
