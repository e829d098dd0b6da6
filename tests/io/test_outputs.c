/* Safe outputs: the mode of a new file is 0666 less the umask; a symbolic link is written
 * through (the file it names is replaced, the link stays; a dangling link's target is
 * created; a loop fails); marey_remove_partial_outputs removes the temporary files being
 * written and nothing else; and an MP4 is refused when ffmpeg says it failed or leaves an
 * incomplete file while exiting 0 (a stand-in `ffmpeg` on PATH plays each part). */
#include "test_common.h"

#include "marey/image.h"
#include "marey/io.h"
#include "services.h"

#include <dirent.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void make_dir(char *out, size_t size, const char *name)
{
    snprintf(out, size, "%s/outputs_%s", marey_test_tmpdir(), name);
    mkdir(out, 0755);
}

/* Files in dir whose name holds ".tmp.": temporaries left behind. */
static int temp_files_in(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d) return -1;
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (strstr(e->d_name, ".tmp.")) n++;
    closedir(d);
    return n;
}

static void read_back(const char *path, const char *want)
{
    marey_buffer b;
    marey_error e = {0};
    assert_int_equal(mareyi_file_read(path, NULL, 0, &b, &e), MAREY_OK);
    assert_int_equal(b.size, strlen(want));
    assert_memory_equal(b.data, want, b.size);
    marey_buffer_free(&b);
}

static void test_mode_follows_umask(void **state)
{
    (void)state;
    char dir[1100], path[1200];
    make_dir(dir, sizeof dir, "mode");
    snprintf(path, sizeof path, "%s/m.txt", dir);
    static const mode_t masks[] = {022, 027, 077, 0};
    for (size_t i = 0; i < sizeof masks / sizeof masks[0]; i++) {
        mode_t old = umask(masks[i]);
        marey_error e = {0};
        remove(path);
        marey_result r = marey_write_file(path, "x", 1, &e);
        umask(old);
        assert_int_equal(r, MAREY_OK);
        struct stat st;
        assert_int_equal(stat(path, &st), 0);
        assert_int_equal(st.st_mode & 0777, 0666 & ~masks[i]);
    }
}

static void test_symlinks_written_through(void **state)
{
    (void)state;
    char dir[1100], real[1200], link[1200], twice[1200], target[1300];
    make_dir(dir, sizeof dir, "links");
    snprintf(real, sizeof real, "%s/real", dir);
    mkdir(real, 0755);
    /* A link to an existing file, relative to the link's folder. */
    snprintf(target, sizeof target, "%s/real/a.txt", dir);
    snprintf(link, sizeof link, "%s/a.txt", dir);
    remove(link);
    assert_int_equal(marey_write_file(target, "old", 3, NULL), MAREY_OK);
    assert_int_equal(symlink("real/a.txt", link), 0);
    marey_error e = {0};
    assert_int_equal(marey_write_file(link, "new", 3, &e), MAREY_OK);
    struct stat st;
    assert_int_equal(lstat(link, &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    read_back(target, "new");
    assert_int_equal(temp_files_in(real), 0);
    assert_int_equal(temp_files_in(dir), 0);
    /* A link to a dangling link (absolute): the final target is created. */
    snprintf(target, sizeof target, "%s/real/b.txt", dir);
    snprintf(link, sizeof link, "%s/b.txt", dir);
    snprintf(twice, sizeof twice, "%s/b2.txt", dir);
    remove(target), remove(link), remove(twice);
    assert_int_equal(symlink(target, link), 0);
    assert_int_equal(symlink("b.txt", twice), 0);
    assert_int_equal(marey_write_file(twice, "made", 4, &e), MAREY_OK);
    read_back(target, "made");
    assert_int_equal(lstat(twice, &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    /* A loop: an I/O error naming the path and saying why. */
    snprintf(link, sizeof link, "%s/loop1", dir);
    snprintf(twice, sizeof twice, "%s/loop2", dir);
    remove(link), remove(twice);
    assert_int_equal(symlink("loop2", link), 0);
    assert_int_equal(symlink("loop1", twice), 0);
    assert_int_equal(marey_write_file(link, "x", 1, &e), MAREY_ERROR_IO);
    assert_string_equal(e.file, link);
    assert_non_null(strstr(e.message, strerror(ELOOP)));
    assert_int_equal(temp_files_in(dir), 0);
}

static void test_remove_partial_outputs(void **state)
{
    (void)state;
    char dir[1100], path[1200];
    make_dir(dir, sizeof dir, "partial");
    /* More files than the registry has slots (64): every one opens; the first 64 are
     * removed, the rest only untracked. */
    enum { N = 70 };
    mareyi_atomic_file af[N];
    marey_error e = {0};
    for (int i = 0; i < N; i++) {
        snprintf(path, sizeof path, "%s/f%02d.txt", dir, i);
        assert_int_equal(mareyi_atomic_open(&af[i], path, NULL, &e), MAREY_OK);
        fputs("partial", af[i].file);
        fflush(af[i].file);
    }
    assert_int_equal(temp_files_in(dir), N);
    /* One committed before the signal: it stays. */
    snprintf(path, sizeof path, "%s/f00.txt", dir);
    assert_int_equal(mareyi_atomic_commit(&af[0], &e), MAREY_OK);
    marey_remove_partial_outputs();
    int left = temp_files_in(dir);
    assert_true(left >= 0 && left <= N - 64);
    read_back(path, "partial");
    /* What a program does after a removal it did not die of: abort is still clean. */
    for (int i = 1; i < N; i++) mareyi_atomic_abort(&af[i]);
    assert_int_equal(temp_files_in(dir), 0);
    /* The slots are free again: a new file is tracked and removed. */
    snprintf(path, sizeof path, "%s/again.txt", dir);
    mareyi_atomic_file one;
    assert_int_equal(mareyi_atomic_open(&one, path, NULL, &e), MAREY_OK);
    assert_int_equal(temp_files_in(dir), 1);
    marey_remove_partial_outputs();
    assert_int_equal(temp_files_in(dir), 0);
    mareyi_atomic_abort(&one);
    assert_int_equal(access(path, F_OK), -1);
}

/* ---- MP4 through a stand-in ffmpeg --------------------------------------------------------
 * It answers -version, reads the frames, then writes its last argument (the temporary
 * file) as MAREY_TEST_FFMPEG says: "good" a complete file (ftyp, mdat, moov boxes),
 * "truncated" an mdat whose size runs past the end, "nomoov" ftyp and mdat only,
 * "trailer" the good file and ffmpeg's message after a failed trailer write, "fail" exit 1.
 * Every one but "fail" exits 0, as ffmpeg does after "Error writing trailer". */
static const char fake_ffmpeg[] =
    "#!/bin/sh\n"
    "case \"$1\" in -version) echo 'ffmpeg version stand-in'; exit 0;; esac\n"
    "for out; do :; done\n"
    "cat >/dev/null\n"
    "ftyp='\\0\\0\\0\\020ftypisom\\0\\0\\0\\0'\n"
    "mdat='\\0\\0\\0\\020mdat\\1\\2\\3\\4\\5\\6\\7\\10'\n"
    "moov='\\0\\0\\0\\010moov'\n"
    "case \"$MAREY_TEST_FFMPEG\" in\n"
    "good) printf \"$ftyp$mdat$moov\" >\"$out\";;\n"
    "truncated) printf \"$ftyp\\0\\0\\3\\350mdat\\1\\2\\3\" >\"$out\";;\n"
    "nomoov) printf \"$ftyp$mdat\" >\"$out\";;\n"
    "trailer) printf \"$ftyp$mdat$moov\" >\"$out\";\n"
    "  echo \"[out#0/mp4] Error writing trailer: No space left on device\" >&2;;\n"
    "fail) exit 1;;\n"
    "esac\n"
    "exit 0\n";

static char fake_dir[1100], old_path[8192];

static int fake_setup(void **state)
{
    (void)state;
    make_dir(fake_dir, sizeof fake_dir, "ffmpeg");
    char script[1200];
    snprintf(script, sizeof script, "%s/ffmpeg", fake_dir);
    FILE *f = fopen(script, "w");
    if (!f) return -1;
    fputs(fake_ffmpeg, f);
    fclose(f);
    chmod(script, 0755);
    const char *p = getenv("PATH");
    snprintf(old_path, sizeof old_path, "%s", p ? p : "/usr/bin:/bin");
    char path[9400];
    snprintf(path, sizeof path, "%s:%s", fake_dir, old_path);
    return setenv("PATH", path, 1);
}

static int fake_teardown(void **state)
{
    (void)state;
    unsetenv("MAREY_TEST_FFMPEG");
    return setenv("PATH", old_path, 1);
}

/* Writes two 4x4 frames to DIR/v.mp4 with the stand-in in `mode`. */
static marey_result encode(const char *mode, marey_error *e)
{
    setenv("MAREY_TEST_FFMPEG", mode, 1);
    char out[1200];
    snprintf(out, sizeof out, "%s/v.mp4", fake_dir);
    remove(out);
    marey_video_writer *w = NULL;
    marey_result r = marey_video_open(out, MAREY_VIDEO_MP4, 4, 4, 10, &w, e);
    if (r != MAREY_OK) return r;
    uint8_t px[4 * 4 * 4];
    memset(px, 128, sizeof px);
    for (int i = 0; i < 2 && r == MAREY_OK; i++) r = marey_video_add_frame(w, px, e);
    if (r != MAREY_OK) {
        marey_video_abort(w);
        return r;
    }
    return marey_video_close(w, e);
}

static void test_mp4_checked(void **state)
{
    (void)state;
    char out[1200];
    snprintf(out, sizeof out, "%s/v.mp4", fake_dir);
    marey_error e = {0};
    assert_int_equal(encode("good", &e), MAREY_OK);
    assert_int_equal(access(out, F_OK), 0);
    static const struct {
        const char *mode, *says;
    } bad[] = {
        {"truncated", "incomplete MP4"},
        {"nomoov", "incomplete MP4"},
        {"trailer", "Error writing trailer: No space left on device"},
        {"fail", "ffmpeg failed"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        memset(&e, 0, sizeof e);
        assert_int_equal(encode(bad[i].mode, &e), MAREY_ERROR_IO);
        if (!strstr(e.message, bad[i].says)) fail_msg("%s: '%s'", bad[i].mode, e.message);
        assert_string_equal(e.file, out);
        assert_int_equal(access(out, F_OK), -1);
        assert_int_equal(temp_files_in(fake_dir), 0);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mode_follows_umask),
        cmocka_unit_test(test_symlinks_written_through),
        cmocka_unit_test(test_remove_partial_outputs),
        cmocka_unit_test_setup_teardown(test_mp4_checked, fake_setup, fake_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
