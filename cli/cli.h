/* Shared declarations of the marey command-line tool. */
#ifndef MAREY_CLI_H
#define MAREY_CLI_H

#include "marey/asset.h"
#include "marey/core.h"

#include "args.h"

#include <stdbool.h>
#include <stdio.h>

/* Every subcommand: cli/cmd_NAME.c defines these two. The table in main.c is generated
 * from the file names by CMake. */
#define MAREY_CLI_COMMAND(name)                                                                \
    int marey_cli_##name(int argc, char **argv);                                               \
    extern const char marey_cli_##name##_summary[];
#include "marey_cli_commands.inc"
#undef MAREY_CLI_COMMAND

/* Prints "marey CMD: <formatted error>" to stderr and returns the exit code to use
 * (2 for usage errors, 1 for everything else). */
int marey_cli_report(const char *command, marey_result result, const marey_error *error);
/* Prints "marey CMD: message" to stderr and returns 2 (a usage error). */
int marey_cli_usage_error(const char *command, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* The CLI's one warning printer, a marey_warning_fn whose `user` is the file's name:
 * "marey: warning: FILE: [path: | line N: ]message" on stderr. */
void marey_cli_warning(const marey_warning *warning, void *file);
/* A warning of the tool itself, through the same printer; nothing when quiet. */
void marey_cli_warn(bool quiet, const char *file, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;
/* Load options whose warnings go to marey_cli_warning (none when quiet). `path` must
 * outlive the load. */
marey_load_options marey_cli_load_options(const char *path, bool quiet);

/* Loads any supported file by its extension (marey_asset_load_file); a file with no known
 * extension is tried as glTF, which tells .gltf from .glb by its content. Warnings as
 * marey_cli_load_options; an error without a file names `path`. */
marey_result marey_cli_load_asset(const char *path, bool quiet, marey_asset **out,
                                  marey_error *error);

/* True when path ends with ext (case-insensitive), e.g. ".glb". */
bool marey_cli_has_ext(const char *path, const char *ext);

/* Writes `size` bytes to `path` atomically: to a temporary file beside it, then renamed,
 * so a failure never leaves a half-written output. "-" writes to stdout. */
marey_result marey_cli_write_file(const char *path, const void *data, size_t size,
                                  marey_error *error);

/* A growable text buffer for outputs built in memory before they are written. */
typedef struct marey_cli_buf {
    char *data;
    size_t size, capacity;
    bool failed; /* an allocation failed: the contents are incomplete */
} marey_cli_buf;
void marey_cli_buf_printf(marey_cli_buf *b, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
void marey_cli_buf_append(marey_cli_buf *b, const void *data, size_t size);
void marey_cli_buf_free(marey_cli_buf *b);
/* A JSON string literal (quotes and escapes), or null for NULL. */
void marey_cli_buf_json_string(marey_cli_buf *b, const char *s);

/* Progress bar on stderr (frames done, rate, time left). Silent when stderr is not a
 * terminal, when quiet is set, or for work that finishes within a second. */
typedef struct marey_cli_progress {
    const char *label;
    size_t total;
    double start_s;
    double last_draw_s;
    bool enabled;
    bool drawn;
} marey_cli_progress;
void marey_cli_progress_begin(marey_cli_progress *p, const char *label, size_t total, bool quiet);
void marey_cli_progress_update(marey_cli_progress *p, size_t done);
void marey_cli_progress_end(marey_cli_progress *p);

double marey_cli_now_seconds(void);

/* Runs a program (argv[0] looked up in PATH) with stdin/stdout/stderr on /dev/null and
 * waits for it. Returns its exit status, or 127 when it could not be started. */
int marey_cli_run(char *const argv[]);

#endif
