/* A main for a fuzz target outside libFuzzer: every file named on the command line, and
 * every file in every folder named, is given once to LLVMFuzzerTestOneInput. Linked with
 * each tests/fuzz/fuzz_NAME.c into replay_NAME, in the ordinary builds (gcc, and the
 * AddressSanitizer + UndefinedBehaviorSanitizer one), so that the committed corpus and
 * the inputs that once broke marey run as regression tests with every test run: a target
 * aborts when an input breaks what it checks, and the test fails.
 *
 *   replay_NAME [--prefix P] PATH...
 * --prefix P: in folders, only the files whose names start with P (the findings folder
 * holds inputs of every target, named fuzz_NAME-...). A folder that does not exist is an
 * error, a file that cannot be read too. */
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static int replay_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fprintf(stderr, "replay: %s: cannot open\n", path);
        return 1;
    }
    /* A buffer of exactly the input's size, as libFuzzer hands the target, so that
     * AddressSanitizer sees a read past the end as libFuzzer would. */
    long size = fseek(f, 0, SEEK_END) == 0 ? ftell(f) : -1;
    uint8_t *data = size >= 0 && fseek(f, 0, SEEK_SET) == 0 ? (uint8_t *)malloc(size ? (size_t)size : 1) : NULL;
    int bad = !data || fread(data, 1, (size_t)size, f) != (size_t)size;
    fclose(f);
    if (bad) {
        fprintf(stderr, "replay: %s: cannot read\n", path);
        free(data);
        return 1;
    }
    LLVMFuzzerTestOneInput(data, (size_t)size);
    free(data);
    return 0;
}

static int compare_names(const void *a, const void *b)
{
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

/* The folder's regular files whose names start with prefix, in name order (so a run is
 * the same on every machine). */
static int replay_folder(const char *dir, const char *prefix, unsigned *count)
{
    DIR *d = opendir(dir);
    if (!d) {
        fprintf(stderr, "replay: %s: cannot open the folder\n", dir);
        return 1;
    }
    char **names = NULL;
    size_t n = 0, cap = 0;
    int failed = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;) {
        if (e->d_name[0] == '.' || strncmp(e->d_name, prefix, strlen(prefix)) != 0) continue;
        if (n == cap) {
            cap = cap ? 2 * cap : 64;
            char **bigger = (char **)realloc(names, cap * sizeof *names);
            if (!bigger) {
                failed = 1;
                break;
            }
            names = bigger;
        }
        size_t len = strlen(dir) + strlen(e->d_name) + 2;
        if (!(names[n] = (char *)malloc(len))) {
            failed = 1;
            break;
        }
        snprintf(names[n++], len, "%s/%s", dir, e->d_name);
    }
    closedir(d);
    if (n) qsort(names, n, sizeof *names, compare_names);
    for (size_t i = 0; i < n; i++) {
        struct stat st;
        if (!failed && stat(names[i], &st) == 0 && S_ISREG(st.st_mode)) {
            failed |= replay_file(names[i]);
            ++*count;
        }
        free(names[i]);
    }
    free(names);
    return failed;
}

int main(int argc, char **argv)
{
    const char *prefix = "";
    unsigned count = 0;
    int failed = 0;
    for (int i = 1; i < argc && !failed; i++) {
        if (!strcmp(argv[i], "--prefix") && i + 1 < argc) {
            prefix = argv[++i];
            continue;
        }
        struct stat st;
        if (stat(argv[i], &st) != 0) {
            fprintf(stderr, "replay: %s: no such file or folder\n", argv[i]);
            failed = 1;
        } else if (S_ISDIR(st.st_mode)) {
            failed |= replay_folder(argv[i], prefix, &count);
        } else {
            failed |= replay_file(argv[i]);
            count++;
        }
    }
    printf("replay: %u inputs%s\n", count, failed ? ", stopped on an error" : ", none broke a check");
    return failed;
}
