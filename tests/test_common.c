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
