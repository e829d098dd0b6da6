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

/* --package-path DIR (repeatable, or DIR:DIR:...; the handler's user is the command's
 * name, for its messages): the directories URDF meshes named
 * package://NAME/... are found in (DIR/NAME/...), before those of ROS_PACKAGE_PATH.
 * marey_cli_load_options passes them on (marey_cli_package_paths). */
int marey_cli_package_path_option(void *user, const char *option, const char *value);
void marey_cli_package_paths(marey_load_options *options);

/* marey ik --render OUT.png: the robot (URDF, its asset made here with the package path)
 * or the skeleton asset in the solved pose q of `problem`, the target (x, y, z in the
 * base link's frame, or model space for a skeleton) drawn as a red dot and cross, the
 * tip (link or joint `tip`) as a white dot. Returns the exit status (0, or 1 with a
 * message). */
struct marey_urdf;
struct marey_ik_problem;
int marey_cli_ik_render(const char *out, const uint32_t size[2], const char *input,
                        const struct marey_urdf *robot, struct marey_asset *skeleton_asset,
                        const struct marey_ik_problem *problem, const char *base, const char *tip,
                        const double *q, const double target[3], bool quiet);
#define MAREY_CLI_OPT_PACKAGE_PATH(command)                                                    \
    {"--package-path", 0, MAREY_CLI_CALL, NULL, 0, 0,                                          \
     "URDF meshes package://NAME/PATH are looked for in\nDIR/NAME/PATH (repeatable, or "       \
     "DIR:DIR; then\nROS_PACKAGE_PATH, then beside the URDF)",                                 \
     "DIR", NULL, 0, marey_cli_package_path_option, (void *)(command), 0}

/* Loads any supported file by its extension or its content (marey_asset_load_file); stdin
 * or a pipe with no known extension is tried as glTF, which tells .gltf from .glb by its
 * content. Warnings as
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

/* Installs handlers of SIGINT, SIGTERM and SIGHUP (those not ignored already) that remove
 * the temporary files of the outputs being written (marey_remove_partial_outputs) and
 * then end the process by the same signal. */
void marey_cli_remove_outputs_on_signals(void);

/* Names a temporary file of the tool's own for those handlers to remove (up to 8 at a
 * time; `path` must stay valid until dropped), and stops naming it. */
void marey_cli_temp_add(const char *path);
void marey_cli_temp_drop(const char *path);

/* Creates the folders above `path` (mkdir -p of its dirname) with mode 0777 less the
 * umask. Returns 0, or the errno of the folder that could not be made. */
int marey_cli_make_parent_dirs(const char *path);

/* "WHAT: a, b, c[, ... (N more)][ (did you mean 'x'?)]" into buf: the names of a list
 * (about 400 characters of them) and the one nearest `wanted` by edit distance (ignoring
 * case) when it is close; "there are no WHAT" for an empty list. */
void marey_cli_names_hint(char *buf, size_t size, const char *what, const char *wanted,
                          const char *(*name_at)(const void *ctx, size_t i), const void *ctx,
                          size_t count);
/* The same for an asset's clips ("clips: ...") and a skeleton's joints ("joints: ..."). */
void marey_cli_clip_hint(char *buf, size_t size, const marey_asset *asset, const char *wanted);
void marey_cli_joint_hint(char *buf, size_t size, const marey_skeleton *skeleton, const char *wanted);
/* Checks a --clip value (an index, a name or "none") against the asset: 0, or the usage
 * error's status (2) after "no clip 'Runn'; clips: Survey, Walk, Run (did you mean
 * 'Run'?)". */
int marey_cli_check_clip(const char *command, const marey_asset *asset, const char *spec);
/* The clip a --clip value picks: its index (all digits) or else its name; -1 for none. */
int32_t marey_cli_find_clip(const marey_asset *asset, const char *spec);
/* The usage error "FILE: no clip 'SPEC'; clips: ..." (with marey_cli_clip_hint's
 * suggestion); returns its status (2). */
int marey_cli_no_clip_error(const char *command, const char *file, const marey_asset *asset,
                            const char *spec);

/* Runs a program (argv[0] looked up in PATH) with stdin/stdout/stderr on /dev/null and
 * waits for it (a fatal signal meanwhile stops it too). Returns its exit status, or 127 when it could not be started. */
int marey_cli_run(char *const argv[]);

#endif
