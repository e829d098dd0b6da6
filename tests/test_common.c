#include "test_common.h"

#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* Tests run one after another in one process (cmocka longjmps out of a failed or skipped
 * test), so a plain counter is enough. */
static unsigned skipped;

bool marey_test_skips_forbidden(void)
{
    const char *v = getenv("MAREY_FORBID_SKIPS");
    return v && v[0] && strcmp(v, "0") != 0;
}

unsigned marey_test_skipped(void) { return skipped; }

void marey_test_note_skip(const char *file, int line, const char *fmt, ...)
{
    char reason[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(reason, sizeof reason, fmt, ap);
    va_end(ap);
    if (marey_test_skips_forbidden()) {
        print_error("FAIL: this test would skip (%s), and MAREY_FORBID_SKIPS=1 forbids skips\n",
                    reason);
        _fail(file, line);
    }
    print_message("SKIP: %s\n", reason);
    skipped++;
}

int marey_test_exit_code(int failed)
{
    if (failed) return 1; /* a count: 256 failures must not wrap to 0 */
    if (skipped) {
        print_message("%u test(s) skipped (each says why above): exit 77, reported as skipped\n",
                      skipped);
        return 77;
    }
    return 0;
}

const char *marey_test_shared_path(const char *relative)
{
    static char buf[4096];
    const char *root = getenv("MAREY_SHARED");
    if (!root || !root[0]) root = MAREY_SHARED_DIR;
    snprintf(buf, sizeof buf, "%s/%s", root, relative);
    struct stat st;
    if (stat(buf, &st) != 0) return NULL;
    return buf;
}

const char *marey_test_tmpdir(void)
{
    static char dir[4096];
    if (!dir[0]) {
        const char *base = getenv("TMPDIR");
        if (!base || !base[0]) base = "/tmp";
        snprintf(dir, sizeof dir, "%s/marey-test-XXXXXX", base);
        if (!mkdtemp(dir)) snprintf(dir, sizeof dir, "%s", base);
    }
    return dir;
}

char *marey_test_base64(const void *data, size_t n)
{
    static const char tab[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const uint8_t *p = (const uint8_t *)data;
    char *out = malloc(4 * ((n + 2) / 3) + 1);
    assert_non_null(out);
    size_t o = 0;
    for (size_t i = 0; i < n; i += 3) {
        uint32_t v = (uint32_t)p[i] << 16;
        if (i + 1 < n) v |= (uint32_t)p[i + 1] << 8;
        if (i + 2 < n) v |= p[i + 2];
        out[o++] = tab[(v >> 18) & 63];
        out[o++] = tab[(v >> 12) & 63];
        out[o++] = i + 1 < n ? tab[(v >> 6) & 63] : '=';
        out[o++] = i + 2 < n ? tab[v & 63] : '=';
    }
    out[o] = '\0';
    return out;
}

char *marey_test_read_file(const char *path, size_t *size)
{
    if (size) *size = 0;
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    char *s = NULL;
    long n = -1;
    if (fseek(f, 0, SEEK_END) == 0) n = ftell(f);
    if (n >= 0 && fseek(f, 0, SEEK_SET) == 0) s = malloc((size_t)n + 1);
    if (s && fread(s, 1, (size_t)n, f) != (size_t)n) {
        free(s);
        s = NULL;
    }
    fclose(f);
    if (!s) return NULL;
    s[n] = '\0';
    if (size) *size = (size_t)n;
    return s;
}

uint8_t *marey_test_glb(const char *json, const marey_test_bytes *pieces, size_t piece_count,
                        size_t *size)
{
    size_t jn = strlen(json), jp = (jn + 3) & ~(size_t)3, bp = 0;
    for (size_t i = 0; i < piece_count; i++) bp += (pieces[i].size + 3) & ~(size_t)3;
    size_t total = 12 + 8 + jp + (piece_count ? 8 + bp : 0);
    uint8_t *g = calloc(1, total);
    assert_non_null(g);
    uint32_t h[5] = {0x46546C67u /* "glTF" */, 2, (uint32_t)total, (uint32_t)jp, 0x4E4F534Au /* "JSON" */};
    memcpy(g, h, sizeof h);
    memcpy(g + 20, json, jn);
    memset(g + 20 + jn, ' ', jp - jn);
    if (piece_count) {
        uint32_t b[2] = {(uint32_t)bp, 0x004E4942u /* "BIN" */};
        memcpy(g + 20 + jp, b, 8);
        uint8_t *p = g + 28 + jp;
        for (size_t i = 0; i < piece_count; i++) {
            if (pieces[i].size) memcpy(p, pieces[i].data, pieces[i].size);
            p += (pieces[i].size + 3) & ~(size_t)3;
        }
    }
    *size = total;
    return g;
}
