/* marey batch RECIPE.json: one chain of marey commands run on every input of a recipe, as
 * independent tasks: in a local pool (--jobs N), or handed to GNU parallel (--emit tasks)
 * or to a Slurm job array (--emit slurm). A task whose outputs are up to date is skipped;
 * outputs appear only once their step succeeded; every task leaves a record, and the
 * report (OUT/batch.json, OUT/index.html) is made from the records. The format and the
 * rules are in docs/batch.md (schema: docs/batch.schema.json). */
#include "cli.h"

#include "marey/core.h"

#include "json.h"
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <glob.h>
#include <limits.h>
#include <signal.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

extern char **environ;

const char marey_cli_batch_summary[] = "run a recipe of commands on many inputs (pool, parallel, Slurm)";

/* The hidden folder inside OUT: the task records and the running tasks' scratch folders. */
#define STATE_DIR ".batch"
/* A recipe or list file larger than this is refused rather than read. */
#define TEXT_MAX ((size_t)64 << 20)
/* How much of a step's stderr is read back for its error and warnings. */
#define STDERR_TAIL 65536
/* Warnings kept per task in its record (the rest are counted). */
#define WARNINGS_KEPT 16

/* ---- the recipe ---------------------------------------------------------------------------- */

typedef struct batch_step {
    const char *run;    /* the marey command */
    const char **args;  /* its arguments after the input */
    uint32_t arg_count;
    const char *to;     /* the output's extension; NULL: a check, no output */
    const char *suffix; /* after the stem in the output's name ("" by default) */
    bool capture;       /* "stdout": the command's standard output is the output */
    int32_t from;       /* the step whose output is this one's input; -1: the task's input */
} batch_step;

typedef struct batch_recipe {
    const char *path;
    mareyi_json *root; /* owns every string above and below */
    const char *out;
    batch_step *steps;
    uint32_t step_count;
    char **inputs;
    size_t input_count;
    struct timespec mtime;
} batch_recipe;

typedef enum task_status { TASK_PENDING, TASK_SKIPPED, TASK_DONE, TASK_FAILED } task_status;
static const char *const status_names[] = {"pending", "skipped", "done", "failed"};

typedef struct batch_task {
    const char *input;
    char *stem;
    char **outputs; /* per step: OUT/STEM[SUFFIX].TO, or NULL for a check */
    task_status status;
    double seconds;  /* < 0: unknown */
    int32_t failed_step;
    char *error;
    marey_cli_buf warnings; /* a JSON array's elements, comma-separated */
    uint32_t warning_count;
    bool selected;
} batch_task;

static marey_result fail(marey_error *e, const char *file, const char *path, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;

static marey_result fail(marey_error *e, const char *file, const char *path, const char *fmt, ...)
{
    memset(e, 0, sizeof *e);
    e->result = MAREY_ERROR_INVALID_DATA;
    e->byte_offset = UINT64_MAX;
    snprintf(e->file, sizeof e->file, "%s", file ? file : "");
    snprintf(e->path, sizeof e->path, "%s", path ? path : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e->message, sizeof e->message, fmt, ap);
    va_end(ap);
    return MAREY_ERROR_INVALID_DATA;
}

static char *str_printf(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

static char *str_printf(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (n < 0) return NULL;
    char *s = malloc((size_t)n + 1);
    if (!s) return NULL;
    va_start(ap, fmt);
    vsnprintf(s, (size_t)n + 1, fmt, ap);
    va_end(ap);
    return s;
}

/* The whole file, NUL-terminated; NULL with the reason in *e. */
static char *read_text(const char *path, size_t *size, const char *key_path, marey_error *e)
{
    FILE *f = fopen(path, "rb");
    if (!f) {
        fail(e, path, key_path, "cannot open: %s", strerror(errno));
        e->result = MAREY_ERROR_IO;
        return NULL;
    }
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    while (buf) {
        if (n + 1 >= cap) {
            char *p = cap < TEXT_MAX ? realloc(buf, cap * 2) : NULL;
            if (!p) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = p;
            cap *= 2;
        }
        size_t got = fread(buf + n, 1, cap - n - 1, f);
        n += got;
        if (got == 0) break;
    }
    bool bad = ferror(f) != 0;
    fclose(f);
    if (!buf || bad) {
        free(buf);
        fail(e, path, key_path, bad ? "cannot read" : "larger than %zu bytes", TEXT_MAX);
        e->result = bad ? MAREY_ERROR_IO : MAREY_ERROR_LIMIT;
        return NULL;
    }
    buf[n] = '\0';
    *size = n;
    return buf;
}

static bool has_magic(const char *s) { return strpbrk(s, "*?[") != NULL; }

static marey_result add_input(batch_recipe *r, const char *path)
{
    for (size_t i = 0; i < r->input_count; i++)
        if (!strcmp(r->inputs[i], path)) return MAREY_OK;
    if ((r->input_count & (r->input_count + 1)) == 0 || r->input_count == 0) {
        size_t cap = r->input_count ? 2 * (r->input_count + 1) : 16;
        char **p = realloc(r->inputs, cap * sizeof *p);
        if (!p) return MAREY_ERROR_OUT_OF_MEMORY;
        r->inputs = p;
    }
    if (!(r->inputs[r->input_count] = strdup(path))) return MAREY_ERROR_OUT_OF_MEMORY;
    r->input_count++;
    return MAREY_OK;
}

/* One pattern of "inputs": its matches in glob's (sorted) order; a pattern without
 * wildcards is taken as it is, so a missing file fails as its task (with the loader's
 * message) rather than vanishing from the batch. */
static marey_result add_pattern(batch_recipe *r, const char *pattern, const char *key, marey_error *e)
{
    if (!*pattern) return fail(e, r->path, key, "an empty pattern");
    if (!has_magic(pattern)) return add_input(r, pattern);
    glob_t g;
    memset(&g, 0, sizeof g);
    int rc = glob(pattern, 0, NULL, &g);
    marey_result res = MAREY_OK;
    if (rc == GLOB_NOMATCH)
        res = fail(e, r->path, key, "'%s' matches no file", pattern);
    else if (rc != 0)
        res = fail(e, r->path, key, "'%s': %s", pattern, rc == GLOB_NOSPACE ? "out of memory" : "cannot read a folder");
    for (size_t i = 0; res == MAREY_OK && i < g.gl_pathc; i++) {
        struct stat st;
        /* Folders matched by a pattern are not clips. */
        if (stat(g.gl_pathv[i], &st) == 0 && S_ISDIR(st.st_mode)) continue;
        res = add_input(r, g.gl_pathv[i]);
    }
    globfree(&g);
    return res;
}

/* "list": one input per line; blank lines and lines starting with '#' are skipped, and
 * the blanks at either end of a line are not part of the name. */
static marey_result add_list(batch_recipe *r, const char *list, marey_error *e)
{
    size_t size = 0;
    char *text = read_text(list, &size, NULL, e);
    if (!text) {
        /* Name the key that pointed there too. */
        char why[sizeof e->message];
        snprintf(why, sizeof why, "%s", e->message);
        marey_result res = e->result;
        fail(e, r->path, "list", "'%s': %s", list, why);
        e->result = res;
        return res;
    }
    marey_result res = MAREY_OK;
    uint32_t line = 0;
    for (char *p = text; res == MAREY_OK && *p;) {
        char *end = strchr(p, '\n');
        char *next = end ? end + 1 : p + strlen(p);
        if (end) *end = '\0';
        line++;
        while (*p == ' ' || *p == '\t') p++;
        size_t n = strlen(p);
        while (n && (p[n - 1] == ' ' || p[n - 1] == '\t' || p[n - 1] == '\r')) p[--n] = '\0';
        if (n && *p != '#') res = add_input(r, p);
        p = next;
    }
    free(text);
    if (res == MAREY_OK && r->input_count == 0) return fail(e, r->path, "list", "'%s' names no input", list);
    return res;
}

static bool safe_extension(const char *s)
{
    if (!*s || strlen(s) > 16) return false;
    for (const char *p = s; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9'))) return false;
    return true;
}

/* The commands a step may run: every one of this tool but those that need a window or
 * would nest batches. */
static bool known_command(const char *name)
{
    static const char *const names[] = {
#define MAREY_CLI_COMMAND(n) #n,
#include "marey_cli_commands.inc"
#undef MAREY_CLI_COMMAND
        NULL};
    for (size_t i = 0; names[i]; i++)
        if (!strcmp(names[i], name)) return true;
    return false;
}

static marey_result parse_step(batch_recipe *r, const mareyi_json *s, uint32_t index, marey_error *e)
{
    char at[64], key[96];
    snprintf(at, sizeof at, "steps[%u]", index);
    if (!mareyi_json_is_object(s)) return fail(e, r->path, at, "expected an object");
    batch_step *st = &r->steps[index];
    st->suffix = "";
    st->from = -1;
    for (int32_t k = (int32_t)index - 1; k >= 0; k--)
        if (r->steps[k].to) {
            st->from = k;
            break;
        }
    const mareyi_json *m;
    MAREYI_JSON_FOR_EACH(m, s) {
        snprintf(key, sizeof key, "%s.%s", at, m->key);
        if (!strcmp(m->key, "run")) {
            if (!mareyi_json_is_string(m)) return fail(e, r->path, key, "expected a string (a marey command)");
            st->run = m->string;
            if (!strcmp(st->run, "batch") || !strcmp(st->run, "view"))
                return fail(e, r->path, key, "'%s' cannot be a step", st->run);
            if (!known_command(st->run))
                return fail(e, r->path, key, "unknown command '%s' (see 'marey --help')", st->run);
        } else if (!strcmp(m->key, "args")) {
            if (!mareyi_json_is_array(m)) return fail(e, r->path, key, "expected an array of strings");
            uint32_t n = (uint32_t)mareyi_json_size(m);
            st->args = calloc(n ? n : 1, sizeof *st->args);
            if (!st->args) return MAREY_ERROR_OUT_OF_MEMORY;
            for (uint32_t i = 0; i < n; i++) {
                const mareyi_json *a = mareyi_json_at(m, i);
                snprintf(key, sizeof key, "%s.args[%u]", at, i);
                if (!mareyi_json_is_string(a)) return fail(e, r->path, key, "expected a string");
                if (!strcmp(a->string, "-o") || !strcmp(a->string, "--output") ||
                    !strncmp(a->string, "--output=", 9))
                    return fail(e, r->path, key, "the output is the batch's to name (leave out '%s')",
                                a->string);
                st->args[i] = a->string;
            }
            st->arg_count = n;
        } else if (!strcmp(m->key, "to")) {
            if (!mareyi_json_is_string(m) || !safe_extension(m->string))
                return fail(e, r->path, key, "expected a file extension (letters and digits, such as \"glb\")");
            st->to = m->string;
        } else if (!strcmp(m->key, "suffix")) {
            if (!mareyi_json_is_string(m) || strchr(m->string, '/'))
                return fail(e, r->path, key, "expected a string without '/'");
            st->suffix = m->string;
        } else if (!strcmp(m->key, "stdout")) {
            if (!mareyi_json_is_bool(m)) return fail(e, r->path, key, "expected true or false");
            st->capture = mareyi_json_is_true(m);
        } else if (!strcmp(m->key, "from")) {
            if (mareyi_json_is_string(m) && !strcmp(m->string, "input")) {
                st->from = -1;
            } else if (mareyi_json_is_number(m) && m->number >= 0 && m->number < index &&
                       m->number == (double)(int32_t)m->number) {
                st->from = (int32_t)m->number;
                if (!r->steps[st->from].to)
                    return fail(e, r->path, key, "step %d writes no output", st->from);
            } else {
                return fail(e, r->path, key, "expected \"input\" or the index of an earlier step (0 to %d)",
                            (int)index - 1);
            }
        } else if (strcmp(m->key, "description") != 0) {
            return fail(e, r->path, key, "unknown member (a step has run, args, to, suffix, stdout, from, description)");
        }
    }
    snprintf(key, sizeof key, "%s.run", at);
    if (!st->run) return fail(e, r->path, key, "missing required member");
    if (st->capture && !st->to) {
        snprintf(key, sizeof key, "%s.stdout", at);
        return fail(e, r->path, key, "needs \"to\": the extension of the file stdout goes to");
    }
    for (uint32_t k = 0; st->to && k < index; k++) {
        const batch_step *o = &r->steps[k];
        if (o->to && !strcmp(o->to, st->to) && !strcmp(o->suffix, st->suffix)) {
            snprintf(key, sizeof key, "%s.to", at);
            return fail(e, r->path, key, "steps %u and %u would both write STEM%s.%s (give one a \"suffix\")", k,
                        index, st->suffix, st->to);
        }
    }
    return MAREY_OK;
}

static void recipe_free(batch_recipe *r)
{
    for (uint32_t i = 0; r->steps && i < r->step_count; i++) free(r->steps[i].args);
    free(r->steps);
    for (size_t i = 0; i < r->input_count; i++) free(r->inputs[i]);
    free(r->inputs);
    mareyi_json_free(r->root);
    memset(r, 0, sizeof *r);
}

static marey_result recipe_load(const char *path, batch_recipe *r, marey_error *e)
{
    memset(r, 0, sizeof *r);
    r->path = path;
    struct stat st;
    if (stat(path, &st) != 0) {
        fail(e, path, NULL, "cannot open: %s", strerror(errno));
        return e->result = MAREY_ERROR_IO;
    }
    r->mtime = st.st_mtim;
    size_t size = 0;
    char *text = read_text(path, &size, NULL, e);
    if (!text) return e->result;
    /* The parser's error names the file, the line and column and what it expected. */
    mareyi_json_options jo = {.file = path};
    marey_result pr = mareyi_json_parse(text, size, &jo, &r->root, e);
    free(text);
    if (pr != MAREY_OK) return pr;
    const mareyi_json *root = r->root;
    if (!mareyi_json_is_object(root)) return fail(e, path, NULL, "expected a JSON object (inputs, out, steps)");
    const mareyi_json *inputs = NULL, *list = NULL, *out = NULL, *steps = NULL;
    const mareyi_json *m;
    MAREYI_JSON_FOR_EACH(m, root) {
        if (!strcmp(m->key, "inputs")) inputs = m;
        else if (!strcmp(m->key, "list")) list = m;
        else if (!strcmp(m->key, "out")) out = m;
        else if (!strcmp(m->key, "steps")) steps = m;
        else if (strcmp(m->key, "$schema") != 0 && strcmp(m->key, "description") != 0)
            return fail(e, path, m->key, "unknown member (a recipe has inputs or list, out, steps, description)");
    }
    if (!out) return fail(e, path, "out", "missing required member (the output folder)");
    if (!mareyi_json_is_string(out) || !*out->string) return fail(e, path, "out", "expected a folder name");
    r->out = out->string;
    if (!steps) return fail(e, path, "steps", "missing required member");
    if (!mareyi_json_is_array(steps) || mareyi_json_size(steps) == 0)
        return fail(e, path, "steps", "expected a non-empty array of steps");
    r->step_count = (uint32_t)mareyi_json_size(steps);
    if (!(r->steps = calloc(r->step_count, sizeof *r->steps))) return MAREY_ERROR_OUT_OF_MEMORY;
    for (uint32_t i = 0; i < r->step_count; i++) {
        marey_result res = parse_step(r, mareyi_json_at(steps, i), i, e);
        if (res != MAREY_OK) return res;
    }
    if (!inputs == !list)
        return fail(e, path, inputs ? "list" : "inputs",
                    inputs ? "give either inputs or list, not both" : "missing required member (or a list)");
    if (list) {
        if (!mareyi_json_is_string(list) || !*list->string) return fail(e, path, "list", "expected a file name");
        return add_list(r, list->string, e);
    }
    if (mareyi_json_is_string(inputs)) return add_pattern(r, inputs->string, "inputs", e);
    if (!mareyi_json_is_array(inputs) || mareyi_json_size(inputs) == 0)
        return fail(e, path, "inputs", "expected a pattern or a non-empty array of patterns");
    for (uint32_t i = 0; i < (uint32_t)mareyi_json_size(inputs); i++) {
        const mareyi_json *p = mareyi_json_at(inputs, i);
        char key[32];
        snprintf(key, sizeof key, "inputs[%u]", i);
        if (!mareyi_json_is_string(p)) return fail(e, path, key, "expected a string (a file or a pattern)");
        marey_result res = add_pattern(r, p->string, key, e);
        if (res != MAREY_OK) return res;
    }
    return MAREY_OK;
}

/* ---- tasks ---------------------------------------------------------------------------------- */

static char *stem_of(const char *path)
{
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    const char *dot = strrchr(base, '.');
    size_t n = dot && dot > base ? (size_t)(dot - base) : strlen(base);
    char *s = malloc(n + 1);
    if (s) {
        memcpy(s, base, n);
        s[n] = '\0';
    }
    return s;
}

static void tasks_free(batch_task *t, size_t n, uint32_t steps)
{
    for (size_t i = 0; t && i < n; i++) {
        for (uint32_t k = 0; t[i].outputs && k < steps; k++) free(t[i].outputs[k]);
        free(t[i].outputs);
        free(t[i].stem);
        free(t[i].error);
        marey_cli_buf_free(&t[i].warnings);
    }
    free(t);
}

static bool same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    return stat(a, &sa) == 0 && stat(b, &sb) == 0 && sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

/* One task per input, with its outputs' names. Two inputs of the same stem would write the
 * same files: refused, naming both. */
static marey_result tasks_plan(const batch_recipe *r, batch_task **out, marey_error *e)
{
    batch_task *t = calloc(r->input_count, sizeof *t);
    if (!t) return MAREY_ERROR_OUT_OF_MEMORY;
    *out = t;
    for (size_t i = 0; i < r->input_count; i++) {
        t[i].input = r->inputs[i];
        t[i].seconds = -1;
        t[i].failed_step = -1;
        if (!(t[i].stem = stem_of(r->inputs[i]))) return MAREY_ERROR_OUT_OF_MEMORY;
        if (!*t[i].stem || t[i].stem[0] == '.')
            return fail(e, r->path, "inputs", "'%s': an input's name must not start with '.'", r->inputs[i]);
        for (size_t j = 0; j < i; j++)
            if (!strcmp(t[i].stem, t[j].stem))
                return fail(e, r->path, "inputs", "'%s' and '%s' would write the same outputs (%s/%s.*)",
                            t[j].input, t[i].input, r->out, t[i].stem);
        if (!(t[i].outputs = calloc(r->step_count, sizeof *t[i].outputs))) return MAREY_ERROR_OUT_OF_MEMORY;
        for (uint32_t k = 0; k < r->step_count; k++) {
            const batch_step *s = &r->steps[k];
            if (!s->to) continue;
            t[i].outputs[k] = str_printf("%s/%s%s.%s", r->out, t[i].stem, s->suffix, s->to);
            if (!t[i].outputs[k]) return MAREY_ERROR_OUT_OF_MEMORY;
            char key[64];
            snprintf(key, sizeof key, "steps[%u].to", k);
            if (!strcmp(t[i].outputs[k], t[i].input) || same_file(t[i].outputs[k], t[i].input))
                return fail(e, r->path, key, "%s would overwrite its input", t[i].outputs[k]);
            const char *base = strrchr(t[i].outputs[k], '/') + 1;
            if (!strcmp(base, "batch.json") || !strcmp(base, "index.html"))
                return fail(e, r->path, key, "%s is the report's name", t[i].outputs[k]);
        }
    }
    return MAREY_OK;
}

static bool newer_or_same(struct timespec a, struct timespec b)
{
    return a.tv_sec > b.tv_sec || (a.tv_sec == b.tv_sec && a.tv_nsec >= b.tv_nsec);
}

static char *record_path(const batch_recipe *r, const batch_task *t)
{
    return str_printf("%s/" STATE_DIR "/%s.json", r->out, t->stem);
}

/* The task's record when it is at least as new as its input and the recipe (else it
 * describes another version of them): NULL when there is none. Release with mareyi_json_free. */
static mareyi_json *record_load(const batch_recipe *r, const batch_task *t)
{
    char *path = record_path(r, t);
    if (!path) return NULL;
    struct stat rs, is;
    mareyi_json *root = NULL;
    if (stat(path, &rs) == 0 && newer_or_same(rs.st_mtim, r->mtime) &&
        (stat(t->input, &is) != 0 || newer_or_same(rs.st_mtim, is.st_mtim))) {
        marey_error e;
        size_t size = 0;
        char *text = read_text(path, &size, NULL, &e);
        if (text && mareyi_json_parse(text, size, NULL, &root, &e) != MAREY_OK) root = NULL;
        free(text);
        const mareyi_json *in = mareyi_json_get(root, "input");
        if (!mareyi_json_is_string(in) || strcmp(in->string, t->input) != 0) {
            mareyi_json_free(root);
            root = NULL;
        }
    }
    free(path);
    return root;
}

static const char *record_status(const mareyi_json *rec)
{
    const mareyi_json *s = mareyi_json_get(rec, "status");
    return mareyi_json_is_string(s) ? s->string : "";
}

/* Up to date: every output exists and is at least as new as the input and the recipe,
 * and the task did not fail last time (a failing check leaves earlier outputs behind); a
 * task of checks alone is up to date when its record says it passed. */
static bool task_up_to_date(const batch_recipe *r, const batch_task *t)
{
    struct stat in;
    if (stat(t->input, &in) != 0) return false;
    uint32_t outputs = 0;
    for (uint32_t k = 0; k < r->step_count; k++) {
        if (!t->outputs[k]) continue;
        struct stat os;
        if (stat(t->outputs[k], &os) != 0 || !newer_or_same(os.st_mtim, in.st_mtim) ||
            !newer_or_same(os.st_mtim, r->mtime))
            return false;
        outputs++;
    }
    mareyi_json *rec = record_load(r, t);
    bool ok = rec ? strcmp(record_status(rec), "failed") != 0 && (outputs || !strcmp(record_status(rec), "done"))
                  : outputs > 0;
    mareyi_json_free(rec);
    return ok;
}

/* ---- files and folders ---------------------------------------------------------------------- */

static int mkdir_p(const char *path)
{
    char *p = strdup(path);
    if (!p) return -1;
    int rc = 0;
    for (char *s = p + 1; rc == 0; s++) {
        if (*s != '/' && *s != '\0') continue;
        char c = *s;
        *s = '\0';
        if (mkdir(p, 0777) != 0 && errno != EEXIST) rc = -1;
        *s = c;
        if (!c) break;
    }
    free(p);
    return rc;
}

/* Removes a scratch folder and everything in it (the steps' outputs and whatever a killed
 * command left behind). */
static void remove_tree(const char *path, int depth)
{
    DIR *d = opendir(path);
    if (d) {
        struct dirent *de;
        while ((de = readdir(d))) {
            if (!strcmp(de->d_name, ".") || !strcmp(de->d_name, "..")) continue;
            char *child = str_printf("%s/%s", path, de->d_name);
            if (!child) continue;
            struct stat st;
            if (lstat(child, &st) == 0 && S_ISDIR(st.st_mode) && depth < 8)
                remove_tree(child, depth + 1);
            else
                unlink(child);
            free(child);
        }
        closedir(d);
    }
    rmdir(path);
}

/* Scratch folders of runs on this host whose process is gone (killed with SIGKILL, or the
 * machine went down): removed, so they never pile up. */
static void remove_stale_scratch(const char *state_dir, const char *host)
{
    DIR *d = opendir(state_dir);
    if (!d) return;
    size_t hn = strlen(host);
    struct dirent *de;
    while ((de = readdir(d))) {
        const char *n = de->d_name;
        if (strncmp(n, "run-", 4) != 0 || strncmp(n + 4, host, hn) != 0 || n[4 + hn] != '-') continue;
        char *end;
        long pid = strtol(n + 5 + hn, &end, 10);
        if (pid <= 0 || *end != '-' || (kill((pid_t)pid, 0) == 0 || errno != ESRCH)) continue;
        char *p = str_printf("%s/%s", state_dir, n);
        if (p) remove_tree(p, 0);
        free(p);
    }
    closedir(d);
}

static long long file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long long)st.st_size : -1;
}

/* ---- the records and the report ------------------------------------------------------------ */

static void put_outputs(marey_cli_buf *b, const batch_recipe *r, const batch_task *t)
{
    marey_cli_buf_printf(b, "\"outputs\":[");
    bool first = true;
    for (uint32_t k = 0; k < r->step_count; k++) {
        if (!t->outputs[k]) continue;
        long long size = file_size(t->outputs[k]);
        if (size < 0) continue;
        marey_cli_buf_printf(b, "%s{\"step\":%u,\"run\":", first ? "" : ",", k);
        marey_cli_buf_json_string(b, r->steps[k].run);
        marey_cli_buf_printf(b, ",\"path\":");
        marey_cli_buf_json_string(b, t->outputs[k]);
        marey_cli_buf_printf(b, ",\"size\":%lld}", size);
        first = false;
    }
    marey_cli_buf_printf(b, "]");
}

static void put_task(marey_cli_buf *b, const batch_recipe *r, const batch_task *t)
{
    marey_cli_buf_printf(b, "{\"input\":");
    marey_cli_buf_json_string(b, t->input);
    marey_cli_buf_printf(b, ",\"name\":");
    marey_cli_buf_json_string(b, t->stem);
    marey_cli_buf_printf(b, ",\"status\":\"%s\",\"seconds\":", status_names[t->status]);
    if (t->seconds >= 0) marey_cli_buf_printf(b, "%.3f", t->seconds);
    else marey_cli_buf_printf(b, "null");
    marey_cli_buf_printf(b, ",");
    put_outputs(b, r, t);
    marey_cli_buf_printf(b, ",\"failedStep\":");
    if (t->failed_step >= 0) marey_cli_buf_printf(b, "%d", t->failed_step);
    else marey_cli_buf_printf(b, "null");
    marey_cli_buf_printf(b, ",\"error\":");
    marey_cli_buf_json_string(b, t->error);
    marey_cli_buf_printf(b, ",\"warningCount\":%u,\"warnings\":[", t->warning_count);
    if (t->warnings.data) marey_cli_buf_append(b, t->warnings.data, t->warnings.size);
    marey_cli_buf_printf(b, "]}");
}

static marey_result record_write(const batch_recipe *r, const batch_task *t, marey_error *e)
{
    char *path = record_path(r, t);
    marey_cli_buf b = {0};
    put_task(&b, r, t);
    marey_cli_buf_append(&b, "\n", 1);
    marey_result res = !path || b.failed ? MAREY_ERROR_OUT_OF_MEMORY : marey_cli_write_file(path, b.data, b.size, e);
    marey_cli_buf_free(&b);
    free(path);
    return res;
}

/* Fills a task that did not run now from its record (when fresh): status, time, error. */
static void task_from_record(const batch_recipe *r, batch_task *t, task_status if_up_to_date)
{
    bool fresh = task_up_to_date(r, t);
    mareyi_json *rec = record_load(r, t);
    const char *status = record_status(rec);
    if (!strcmp(status, "failed")) {
        t->status = TASK_FAILED;
        const mareyi_json *err = mareyi_json_get(rec, "error");
        const mareyi_json *step = mareyi_json_get(rec, "failedStep");
        free(t->error);
        t->error = mareyi_json_is_string(err) ? strdup(err->string) : NULL;
        t->failed_step = mareyi_json_is_number(step) && step->number >= 0 && step->number <= INT_MAX
                             ? (int)step->number
                             : -1;
    } else {
        t->status = fresh ? if_up_to_date : TASK_PENDING;
    }
    const mareyi_json *secs = mareyi_json_get(rec, "seconds");
    if (t->status != TASK_PENDING && t->status != TASK_SKIPPED && mareyi_json_is_number(secs))
        t->seconds = secs->number;
    const mareyi_json *w = mareyi_json_get(rec, "warnings");
    const mareyi_json *wc = mareyi_json_get(rec, "warningCount");
    if (t->status != TASK_PENDING && mareyi_json_is_array(w)) {
        marey_cli_buf_free(&t->warnings);
        const mareyi_json *x;
        MAREYI_JSON_FOR_EACH(x, w)
            if (mareyi_json_is_string(x)) {
                if (t->warnings.size) marey_cli_buf_append(&t->warnings, ",", 1);
                marey_cli_buf_json_string(&t->warnings, x->string);
            }
        t->warning_count = mareyi_json_is_number(wc) ? (uint32_t)wc->number : 0;
    }
    mareyi_json_free(rec);
}

static void html_text(marey_cli_buf *b, const char *s)
{
    for (; s && *s; s++) {
        switch (*s) {
        case '<': marey_cli_buf_printf(b, "&lt;"); break;
        case '>': marey_cli_buf_printf(b, "&gt;"); break;
        case '&': marey_cli_buf_printf(b, "&amp;"); break;
        case '"': marey_cli_buf_printf(b, "&quot;"); break;
        case '\'': marey_cli_buf_printf(b, "&#39;"); break;
        default: marey_cli_buf_append(b, s, 1);
        }
    }
}

/* A file name as a relative URL: every byte but the unreserved ones percent-encoded. */
static void html_url(marey_cli_buf *b, const char *s)
{
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if ((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
            *p == '-' || *p == '_' || *p == '.' || *p == '~')
            marey_cli_buf_append(b, p, 1);
        else
            marey_cli_buf_printf(b, "%%%02X", *p);
    }
}

static bool is_preview(const char *path)
{
    return marey_cli_has_ext(path, ".png") || marey_cli_has_ext(path, ".gif");
}

/* The contact sheet: one card per task, its previews (the PNG and GIF outputs) linked by
 * their names beside index.html, its name and status, and a failure's step and message.
 * No script, no outside resource: it works from the folder, offline. */
static void put_html(marey_cli_buf *b, const batch_recipe *r, const batch_task *t, size_t n,
                     const size_t counts[4])
{
    marey_cli_buf_printf(b, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>marey batch: ");
    html_text(b, r->path);
    marey_cli_buf_printf(
        b, "</title>\n<style>\n"
           "body { font: 14px/1.4 sans-serif; margin: 16px; background: #f4f4f4; color: #222; }\n"
           ".sheet { display: flex; flex-wrap: wrap; gap: 12px; }\n"
           "figure { margin: 0; padding: 8px; width: 240px; background: #fff; border: 1px solid #ccc; }\n"
           "figure.failed { border-color: #c00; background: #fff4f4; }\n"
           "figure.pending { opacity: 0.6; }\n"
           "figure img { display: block; max-width: 100%%; margin-bottom: 4px; }\n"
           "figcaption .name { font-weight: bold; word-break: break-all; }\n"
           ".status { color: #666; }\n"
           ".error { color: #a00; white-space: pre-wrap; word-break: break-word; font-family: monospace; font-size: 12px; }\n"
           "</style>\n</head>\n<body>\n<h1>marey batch: ");
    html_text(b, r->path);
    marey_cli_buf_printf(b, "</h1>\n<p>%zu inputs: %zu done, %zu skipped (up to date), %zu failed, %zu not run.</p>\n"
                            "<div class=\"sheet\">\n",
                         n, counts[TASK_DONE], counts[TASK_SKIPPED], counts[TASK_FAILED], counts[TASK_PENDING]);
    for (size_t i = 0; i < n; i++) {
        marey_cli_buf_printf(b, "<figure class=\"%s\">\n", status_names[t[i].status]);
        for (uint32_t k = 0; t[i].status != TASK_FAILED && t[i].status != TASK_PENDING && k < r->step_count; k++) {
            const char *o = t[i].outputs[k];
            if (!o || !is_preview(o) || file_size(o) < 0) continue;
            const char *base = strrchr(o, '/') + 1;
            marey_cli_buf_printf(b, "<a href=\"");
            html_url(b, base);
            marey_cli_buf_printf(b, "\"><img src=\"");
            html_url(b, base);
            marey_cli_buf_printf(b, "\" alt=\"");
            html_text(b, base);
            marey_cli_buf_printf(b, "\"></a>\n");
        }
        marey_cli_buf_printf(b, "<figcaption><span class=\"name\">");
        html_text(b, t[i].stem);
        marey_cli_buf_printf(b, "</span> <span class=\"status\">%s", status_names[t[i].status]);
        if (t[i].seconds >= 0) marey_cli_buf_printf(b, ", %.1f s", t[i].seconds);
        marey_cli_buf_printf(b, "</span><br><span class=\"status\">");
        html_text(b, t[i].input);
        marey_cli_buf_printf(b, "</span>");
        if (t[i].status == TASK_FAILED) {
            marey_cli_buf_printf(b, "<div class=\"error\">");
            if (t[i].failed_step >= 0 && (uint32_t)t[i].failed_step < r->step_count)
                marey_cli_buf_printf(b, "step %d (%s): ", t[i].failed_step, r->steps[t[i].failed_step].run);
            html_text(b, t[i].error ? t[i].error : "failed");
            marey_cli_buf_printf(b, "</div>");
        }
        marey_cli_buf_printf(b, "</figcaption>\n</figure>\n");
    }
    marey_cli_buf_printf(b, "</div>\n</body>\n</html>\n");
}

static marey_result report_write(const batch_recipe *r, const batch_task *t, size_t n, double seconds,
                                 marey_error *e)
{
    size_t counts[4] = {0, 0, 0, 0};
    for (size_t i = 0; i < n; i++) counts[t[i].status]++;
    marey_cli_buf b = {0};
    marey_cli_buf_printf(&b, "{\"recipe\":");
    marey_cli_buf_json_string(&b, r->path);
    marey_cli_buf_printf(&b, ",\"out\":");
    marey_cli_buf_json_string(&b, r->out);
    marey_cli_buf_printf(&b, ",\"marey\":");
    marey_cli_buf_json_string(&b, marey_version_string());
    marey_cli_buf_printf(&b, ",\"seconds\":");
    if (seconds >= 0) marey_cli_buf_printf(&b, "%.3f", seconds);
    else marey_cli_buf_printf(&b, "null");
    marey_cli_buf_printf(&b, ",\"inputs\":%zu,\"done\":%zu,\"skipped\":%zu,\"failed\":%zu,\"pending\":%zu,\"tasks\":[",
                         n, counts[TASK_DONE], counts[TASK_SKIPPED], counts[TASK_FAILED], counts[TASK_PENDING]);
    for (size_t i = 0; i < n; i++) {
        if (i) marey_cli_buf_append(&b, ",\n", 2);
        put_task(&b, r, &t[i]);
    }
    marey_cli_buf_printf(&b, "]}\n");
    marey_cli_buf h = {0};
    put_html(&h, r, t, n, counts);
    char *json_path = str_printf("%s/batch.json", r->out);
    char *html_path = str_printf("%s/index.html", r->out);
    marey_result res = MAREY_OK;
    if (b.failed || h.failed || !json_path || !html_path)
        res = MAREY_ERROR_OUT_OF_MEMORY;
    else if ((res = marey_cli_write_file(json_path, b.data, b.size, e)) == MAREY_OK)
        res = marey_cli_write_file(html_path, h.data, h.size, e);
    free(json_path);
    free(html_path);
    marey_cli_buf_free(&b);
    marey_cli_buf_free(&h);
    return res;
}

/* ---- the pool -------------------------------------------------------------------------------- */

typedef struct batch_slot {
    pid_t pid; /* 0: free */
    size_t task;
    uint32_t step;
    char *scratch;  /* OUT/.batch/run-HOST-PID-N: this task's outputs until they are done */
    char *tmp_out;  /* the running step's output inside scratch, or NULL */
    char *err_path; /* the running step's stderr */
    double start_s;
} batch_slot;

typedef struct batch_run {
    const batch_recipe *r;
    batch_task *tasks;
    const char *exe;
    char host[128];
    batch_slot *slots;
    int jobs;
    sigset_t signals; /* blocked while the pool runs: TERM, INT, HUP, CHLD */
} batch_run;

/* The error of a failed step: the last line a marey command wrote that is not a warning
 * ("marey convert: walk.bvh: line 12: ..."); the warnings are added to the task. */
static void read_step_stderr(batch_task *t, const char *err_path, bool failed)
{
    FILE *f = fopen(err_path, "rb");
    if (!f) return;
    char *buf = malloc(STDERR_TAIL + 1);
    size_t n = 0;
    if (buf) {
        if (fseek(f, 0, SEEK_END) == 0) {
            long size = ftell(f);
            if (size > STDERR_TAIL) fseek(f, size - STDERR_TAIL, SEEK_SET);
            else fseek(f, 0, SEEK_SET);
        }
        n = fread(buf, 1, STDERR_TAIL, f);
        buf[n] = '\0';
    }
    fclose(f);
    if (!buf) return;
    const char *last = NULL, *last_error = NULL;
    size_t last_n = 0, last_error_n = 0;
    for (char *p = buf; *p;) {
        char *end = strchr(p, '\n');
        size_t len = end ? (size_t)(end - p) : strlen(p);
        if (len && p[len - 1] == '\r') len--;
        if (len >= 16 && !strncmp(p, "marey: warning: ", 16)) {
            if (t->warning_count++ < WARNINGS_KEPT) {
                char save = p[len];
                p[len] = '\0';
                if (t->warnings.size) marey_cli_buf_append(&t->warnings, ",", 1);
                marey_cli_buf_json_string(&t->warnings, p + 16);
                p[len] = save;
            }
        } else if (len) {
            last = p, last_n = len;
            if (!strncmp(p, "marey ", 6)) last_error = p, last_error_n = len;
        }
        if (!end) break;
        p = end + 1;
    }
    if (failed && (last_error || last)) {
        free(t->error);
        const char *s = last_error ? last_error : last;
        size_t len = last_error ? last_error_n : last_n;
        t->error = malloc(len + 1);
        if (t->error) {
            memcpy(t->error, s, len);
            t->error[len] = '\0';
        }
    }
    free(buf);
}

static void slot_release(batch_slot *s)
{
    if (s->scratch) remove_tree(s->scratch, 0);
    free(s->scratch);
    free(s->tmp_out);
    free(s->err_path);
    memset(s, 0, sizeof *s);
}

static void task_failed(batch_task *t, int32_t step, char *message)
{
    t->status = TASK_FAILED;
    t->failed_step = step;
    if (message) {
        free(t->error);
        t->error = message;
    }
}

/* Starts step s->step of the slot's task: `marey RUN IN ARGS... -o SCRATCH/NAME`, or with
 * stdout into SCRATCH/NAME ("stdout": true), or with no output (a check). */
static bool step_start(batch_run *b, batch_slot *s)
{
    const batch_recipe *r = b->r;
    batch_task *t = &b->tasks[s->task];
    const batch_step *st = &r->steps[s->step];
    const char *in = st->from < 0 ? t->input : t->outputs[st->from];
    free(s->tmp_out);
    free(s->err_path);
    s->tmp_out = NULL;
    s->err_path = str_printf("%s/step%u.err", s->scratch, s->step);
    if (st->to) s->tmp_out = str_printf("%s/%s", s->scratch, strrchr(t->outputs[s->step], '/') + 1);
    size_t argc = 3 + st->arg_count + 2;
    char **argv = calloc(argc + 1, sizeof *argv);
    if (!s->err_path || (st->to && !s->tmp_out) || !argv) {
        free(argv);
        task_failed(t, (int32_t)s->step, strdup("out of memory"));
        return false;
    }
    size_t a = 0;
    argv[a++] = (char *)b->exe;
    argv[a++] = (char *)st->run;
    argv[a++] = (char *)in;
    for (uint32_t i = 0; i < st->arg_count; i++) argv[a++] = (char *)st->args[i];
    if (st->to && !st->capture) {
        argv[a++] = "-o";
        argv[a++] = s->tmp_out;
    }
    argv[a] = NULL;
    posix_spawn_file_actions_t fa;
    posix_spawnattr_t at;
    posix_spawn_file_actions_init(&fa);
    posix_spawnattr_init(&at);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, st->capture ? s->tmp_out : "/dev/null", O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, s->err_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    /* The command gets the signals' default actions and an empty mask, in a process group
     * of its own, so that the pool alone decides when it is stopped (and stops its
     * children too, e.g. ffmpeg). */
    sigset_t none;
    sigemptyset(&none);
    posix_spawnattr_setsigmask(&at, &none);
    posix_spawnattr_setsigdefault(&at, &b->signals);
    posix_spawnattr_setpgroup(&at, 0);
    posix_spawnattr_setflags(&at, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETPGROUP);
    pid_t pid = 0;
    int rc = posix_spawn(&pid, b->exe, &fa, &at, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&at);
    free(argv);
    if (rc != 0) {
        task_failed(t, (int32_t)s->step, str_printf("cannot run %s: %s", b->exe, strerror(rc)));
        return false;
    }
    s->pid = pid;
    return true;
}

/* Removes the outputs of steps from..last: after a failure they no longer belong to the
 * input, and a stale preview must not stand in the contact sheet for a failed task. */
static void remove_outputs_from(const batch_recipe *r, const batch_task *t, uint32_t from)
{
    for (uint32_t k = from; k < r->step_count; k++)
        if (t->outputs[k]) unlink(t->outputs[k]);
}

static void task_finish(batch_run *b, batch_slot *s, marey_cli_progress *bar, size_t *finished, bool quiet)
{
    batch_task *t = &b->tasks[s->task];
    t->seconds = marey_cli_now_seconds() - s->start_s;
    if (t->status == TASK_FAILED) remove_outputs_from(b->r, t, (uint32_t)t->failed_step);
    else t->status = TASK_DONE;
    marey_error e = {0};
    if (record_write(b->r, t, &e) != MAREY_OK && !quiet) {
        char msg[1024];
        marey_error_format(&e, msg, sizeof msg);
        if (bar->drawn) fputc('\n', stderr);
        fprintf(stderr, "marey batch: warning: the record of %s: %s\n", t->input, msg);
    }
    slot_release(s);
    (*finished)++;
    marey_cli_progress_update(bar, *finished);
}

/* A step's command ended: its output moves into OUT, then the next step starts, or the
 * task ends (done, or failed at this step). */
static void step_end(batch_run *b, batch_slot *s, int status, marey_cli_progress *bar, size_t *finished, bool quiet)
{
    batch_task *t = &b->tasks[s->task];
    const batch_step *st = &b->r->steps[s->step];
    s->pid = 0;
    bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    read_step_stderr(t, s->err_path, !ok);
    if (!ok) {
        char *why = WIFEXITED(status) ? str_printf("marey %s exited with status %d", st->run, WEXITSTATUS(status))
                                      : str_printf("marey %s was killed by signal %d", st->run, WTERMSIG(status));
        if (t->error) free(why);
        else t->error = why;
        task_failed(t, (int32_t)s->step, NULL);
    } else if (st->to) {
        struct stat os;
        if (stat(s->tmp_out, &os) != 0 || !S_ISREG(os.st_mode))
            task_failed(t, (int32_t)s->step, str_printf("marey %s did not write %s", st->run, t->outputs[s->step]));
        else if (rename(s->tmp_out, t->outputs[s->step]) != 0)
            task_failed(t, (int32_t)s->step,
                        str_printf("cannot move the output to %s: %s", t->outputs[s->step], strerror(errno)));
    }
    if (t->status != TASK_FAILED && s->step + 1 < b->r->step_count) {
        s->step++;
        if (step_start(b, s)) return;
    }
    task_finish(b, s, bar, finished, quiet);
}

static bool slot_start(batch_run *b, batch_slot *s, size_t task, size_t serial)
{
    memset(s, 0, sizeof *s);
    s->task = task;
    s->start_s = marey_cli_now_seconds();
    s->scratch = str_printf("%s/" STATE_DIR "/run-%s-%ld-%zu", b->r->out, b->host, (long)getpid(), serial);
    batch_task *t = &b->tasks[task];
    free(t->error);
    t->error = NULL;
    marey_cli_buf_free(&t->warnings);
    t->warning_count = 0;
    t->failed_step = -1;
    t->status = TASK_PENDING;
    if (!s->scratch || mkdir(s->scratch, 0777) != 0) {
        task_failed(t, 0, str_printf("cannot create a folder in %s/" STATE_DIR ": %s", b->r->out, strerror(errno)));
        return false;
    }
    return step_start(b, s);
}

/* Runs the selected tasks that are not up to date, `jobs` at a time. Returns 0, or the
 * signal that stopped it (the running commands are stopped, their scratch removed and
 * their tasks left pending). */
static int pool_run(batch_run *b, size_t count, bool force, bool quiet)
{
    const batch_recipe *r = b->r;
    marey_cli_progress bar;
    size_t todo = 0, finished = 0;
    for (size_t i = 0; i < count; i++) {
        batch_task *t = &b->tasks[i];
        if (!t->selected) continue;
        if (!force && task_up_to_date(r, t)) task_from_record(r, t, TASK_SKIPPED);
        else todo++;
    }
    marey_cli_progress_begin(&bar, "batch", todo, quiet);
    int stopped = 0;
    size_t next = 0, serial = 0;
    while (finished < todo && !stopped) {
        for (int j = 0; j < b->jobs && next < count; j++) {
            if (b->slots[j].pid || b->slots[j].scratch) continue;
            while (next < count && (!b->tasks[next].selected || b->tasks[next].status == TASK_SKIPPED)) next++;
            if (next >= count) break;
            if (!slot_start(b, &b->slots[j], next, serial++)) task_finish(b, &b->slots[j], &bar, &finished, quiet);
            next++;
        }
        struct timespec wait = {0, 100 * 1000 * 1000};
        siginfo_t info;
        int sig = sigtimedwait(&b->signals, &info, &wait);
        if (sig == SIGTERM || sig == SIGINT || sig == SIGHUP) stopped = sig;
        int status;
        pid_t pid;
        while (!stopped && (pid = waitpid(-1, &status, WNOHANG)) > 0)
            for (int j = 0; j < b->jobs; j++)
                if (b->slots[j].pid == pid) step_end(b, &b->slots[j], status, &bar, &finished, quiet);
        marey_cli_progress_update(&bar, finished);
    }
    if (stopped) {
        for (int j = 0; j < b->jobs; j++)
            if (b->slots[j].pid) kill(-b->slots[j].pid, SIGTERM);
        /* Give them 5 s to go, then kill them. */
        double deadline = marey_cli_now_seconds() + 5;
        for (;;) {
            bool running = false;
            for (int j = 0; j < b->jobs; j++) {
                batch_slot *s = &b->slots[j];
                if (s->pid && waitpid(s->pid, NULL, WNOHANG) == s->pid) s->pid = 0;
                if (s->pid) running = true;
            }
            if (!running) break;
            if (marey_cli_now_seconds() > deadline)
                for (int j = 0; j < b->jobs; j++)
                    if (b->slots[j].pid) kill(-b->slots[j].pid, SIGKILL);
            struct timespec nap = {0, 10 * 1000 * 1000};
            nanosleep(&nap, NULL);
        }
        for (int j = 0; j < b->jobs; j++) {
            if (b->slots[j].scratch) b->tasks[b->slots[j].task].status = TASK_PENDING;
            slot_release(&b->slots[j]);
        }
        if (bar.drawn) fputc('\n', stderr);
    } else {
        marey_cli_progress_end(&bar);
    }
    return stopped;
}

/* ---- --emit ------------------------------------------------------------------------------- */

/* A word for a POSIX shell: in single quotes, each ' as '\''. */
static void shell_word(marey_cli_buf *b, const char *s)
{
    marey_cli_buf_append(b, "'", 1);
    for (; *s; s++) {
        if (*s == '\'') marey_cli_buf_printf(b, "'\\''");
        else marey_cli_buf_append(b, s, 1);
    }
    marey_cli_buf_append(b, "'", 1);
}

static void emit_tasks(marey_cli_buf *b, const batch_task *t, size_t n, const char *cwd, const char *exe,
                       const char *recipe)
{
    for (size_t i = 0; i < n; i++) {
        if (!t[i].selected) continue;
        marey_cli_buf_printf(b, "cd ");
        shell_word(b, cwd);
        marey_cli_buf_printf(b, " && ");
        shell_word(b, exe);
        marey_cli_buf_printf(b, " batch ");
        shell_word(b, recipe);
        marey_cli_buf_printf(b, " --jobs 1 --only ");
        shell_word(b, t[i].input);
        marey_cli_buf_printf(b, "\n");
    }
}

typedef struct sbatch_lines {
    const char **lines;
    size_t count;
} sbatch_lines;

static void emit_slurm(marey_cli_buf *b, const batch_recipe *r, const batch_task *t, size_t n, const char *cwd,
                       const char *exe, const char *recipe, uint32_t per_index, uint32_t throttle, int jobs,
                       const sbatch_lines *extra)
{
    size_t selected = 0;
    for (size_t i = 0; i < n; i++) selected += t[i].selected;
    size_t indices = (selected + per_index - 1) / per_index;
    marey_cli_buf_printf(b, "#!/bin/bash\n");
    marey_cli_buf_printf(b, "# marey batch: %zu inputs of ", selected);
    marey_cli_buf_printf(b, "%s, %u per array index (%zu indices).\n", r->path, per_index, indices);
    marey_cli_buf_printf(b, "# Submit with sbatch; then collect the report with:\n#   cd ");
    shell_word(b, cwd);
    marey_cli_buf_printf(b, " && ");
    shell_word(b, exe);
    marey_cli_buf_printf(b, " batch ");
    shell_word(b, recipe);
    marey_cli_buf_printf(b, " --report\n");
    marey_cli_buf_printf(b, "#SBATCH --job-name=marey-batch\n#SBATCH --array=0-%zu", indices ? indices - 1 : 0);
    if (throttle) marey_cli_buf_printf(b, "%%%u", throttle);
    marey_cli_buf_printf(b, "\n#SBATCH --chdir=%s\n", cwd);
    marey_cli_buf_printf(b, "#SBATCH --output=%s/" STATE_DIR "/slurm-%%A_%%a.log\n", r->out);
    marey_cli_buf_printf(b, "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=%d\n", jobs);
    for (size_t i = 0; i < extra->count; i++) marey_cli_buf_printf(b, "#SBATCH %s\n", extra->lines[i]);
    marey_cli_buf_printf(b, "set -u\ninputs=(\n");
    for (size_t i = 0; i < n; i++) {
        if (!t[i].selected) continue;
        shell_word(b, t[i].input);
        marey_cli_buf_printf(b, "\n");
    }
    marey_cli_buf_printf(b, ")\nfirst=$((SLURM_ARRAY_TASK_ID * %u))\nargs=()\n", per_index);
    marey_cli_buf_printf(b, "for ((i = first; i < first + %u && i < ${#inputs[@]}; i++)); do\n"
                            "    args+=(--only \"${inputs[i]}\")\ndone\n", per_index);
    marey_cli_buf_printf(b, "cd ");
    shell_word(b, cwd);
    marey_cli_buf_printf(b, " || exit 1\nexec ");
    shell_word(b, exe);
    marey_cli_buf_printf(b, " batch ");
    shell_word(b, recipe);
    marey_cli_buf_printf(b, " --jobs \"${SLURM_CPUS_PER_TASK:-1}\" \"${args[@]}\"\n");
}

/* ---- the command -------------------------------------------------------------------------- */

typedef struct only_list {
    const char **values;
    size_t count;
} only_list;

static int on_only(void *user, const char *option, const char *value)
{
    only_list *l = user;
    const char **p = realloc(l->values, (l->count + 1) * sizeof *p);
    if (!p) return marey_cli_report("batch", MAREY_ERROR_OUT_OF_MEMORY, NULL);
    p[l->count++] = value;
    l->values = p;
    return 0;
}

static int on_sbatch(void *user, const char *option, const char *value)
{
    sbatch_lines *l = user;
    if (strchr(value, '\n')) return marey_cli_usage_error("batch", "%s: one option per line", option);
    const char **p = realloc(l->lines, (l->count + 1) * sizeof *p);
    if (!p) return marey_cli_report("batch", MAREY_ERROR_OUT_OF_MEMORY, NULL);
    p[l->count++] = value;
    l->lines = p;
    return 0;
}

static int print_failures(const batch_task *t, size_t n, const batch_recipe *r)
{
    size_t failed = 0;
    for (size_t i = 0; i < n; i++) failed += t[i].selected && t[i].status == TASK_FAILED;
    if (!failed) return 0;
    fprintf(stderr, "marey batch: %zu task%s failed:\n", failed, failed == 1 ? "" : "s");
    for (size_t i = 0; i < n; i++) {
        if (!t[i].selected || t[i].status != TASK_FAILED) continue;
        fprintf(stderr, "  %s", t[i].input);
        if (t[i].failed_step >= 0) fprintf(stderr, " (step %d, %s)", t[i].failed_step, r->steps[t[i].failed_step].run);
        fprintf(stderr, ": %s\n", t[i].error ? t[i].error : "failed");
    }
    return 1;
}

int marey_cli_batch(int argc, char **argv)
{
    const char *recipe_path = NULL, *out = NULL;
    int jobs = 0, emit = 0;
    uint32_t per_index = 1, throttle = 0;
    bool force = false, report_only = false, quiet = false;
    only_list only = {NULL, 0};
    sbatch_lines extra = {NULL, 0};
    marey_cli_option table[] = {
        {"--jobs", 'j', MAREY_CLI_INT, &jobs, 1, 1024,
         "run N tasks at a time (default: the number of processors);\n"
         "--emit slurm: the processors of each array index",
         "N", NULL, 0, NULL, NULL, 0},
        {"--only", 0, MAREY_CLI_CALL, NULL, 0, 0,
         "run the task of this input only (repeatable); the input as the\n"
         "recipe gives it, or the same file by another path",
         "INPUT", NULL, 0, on_only, &only, 0},
        {"--force", 0, MAREY_CLI_FLAG, &force, 0, 0, "run tasks that are up to date too", NULL, NULL, 0, NULL, NULL, 0},
        {"--report", 0, MAREY_CLI_FLAG, &report_only, 0, 0,
         "run nothing: write OUT/batch.json and OUT/index.html from the\n"
         "tasks' records (after --emit runs)",
         NULL, NULL, 0, NULL, NULL, 0},
        {"--emit", 0, MAREY_CLI_CHOICE, &emit, 0, 0,
         "run nothing: print one shell command per input (tasks, for GNU\n"
         "parallel) or write an sbatch array script (slurm)",
         "tasks|slurm", "tasks|slurm", 0, NULL, NULL, 0},
        MAREY_CLI_OPT_OUTPUT(&out, "FILE", "--emit: write to FILE instead of stdout"),
        {"--tasks-per-index", 0, MAREY_CLI_UINT, &per_index, 1, 1000000,
         "--emit slurm: inputs run by each array index (default 1)", "K", NULL, 0, NULL, NULL, 0},
        {"--throttle", 0, MAREY_CLI_UINT, &throttle, 1, 1000000,
         "--emit slurm: at most T array indices at a time (sbatch's %T)", "T", NULL, 0, NULL, NULL, 0},
        {"--sbatch", 0, MAREY_CLI_CALL, NULL, 0, 0,
         "--emit slurm: one more #SBATCH line, such as --partition=short\n"
         "or --time=0:10:00 (repeatable)",
         "OPTION", NULL, 0, on_sbatch, &extra, 0},
        MAREY_CLI_OPT_QUIET(&quiet),
        MAREY_CLI_OPT_END,
    };
    marey_cli_spec spec = {
        "batch", "RECIPE.json [--jobs N] [--only INPUT]... [--force]\n"
                 "       marey batch RECIPE.json --report\n"
                 "       marey batch RECIPE.json --emit tasks|slurm [-o FILE] [--tasks-per-index K] [--throttle T]",
        "Runs the recipe's chain of marey commands (its steps) on each of its inputs, one\n"
        "task per input, N tasks at a time, with a progress bar on a terminal. Each step\n"
        "runs `marey RUN IN ARGS... -o OUT/STEM.TO` on the previous step's output, and its\n"
        "output appears only once it succeeded. A task whose outputs are at least as new\n"
        "as its input and the recipe is skipped. Each task leaves a record; a local run\n"
        "ends by writing the report (OUT/batch.json and the contact sheet OUT/index.html)\n"
        "and listing the failed tasks. SIGTERM or SIGINT stops the running commands and\n"
        "removes their unfinished outputs; a rerun does the rest.\n"
        "Paths in the recipe are taken from the current folder. The format is in\n"
        "docs/batch.md.\n",
        "Exit status: 0 every task done or up to date, 1 a task failed (--report: or has\n"
        "not run) or the recipe is invalid, 2 bad usage, 128+signal when stopped.\n",
        table, &recipe_path, 1, 0};
    int prc = marey_cli_parse(&spec, argc, argv);
    if (prc != MAREY_CLI_CONTINUE) {
        free(only.values);
        free(extra.lines);
        return prc;
    }
    int rc = 0;
    bool emitting = marey_cli_given(&spec, "--emit");
    if (!recipe_path) rc = marey_cli_usage_error("batch", "missing RECIPE.json");
    else if (emitting && report_only) rc = marey_cli_usage_error("batch", "--emit and --report do not go together");
    else if (out && !emitting) rc = marey_cli_usage_error("batch", "-o is for --emit (the outputs go to the recipe's out)");
    else if (!emitting && (marey_cli_given(&spec, "--tasks-per-index") || marey_cli_given(&spec, "--throttle") || extra.count))
        rc = marey_cli_usage_error("batch", "--tasks-per-index, --throttle and --sbatch are for --emit slurm");
    else if (emitting && emit == 0 && (marey_cli_given(&spec, "--tasks-per-index") || marey_cli_given(&spec, "--throttle") || extra.count))
        rc = marey_cli_usage_error("batch", "--tasks-per-index, --throttle and --sbatch are for --emit slurm");
    if (rc) {
        free(only.values);
        free(extra.lines);
        return rc;
    }
    batch_recipe r;
    batch_task *tasks = NULL;
    marey_error err = {0};
    marey_result res = recipe_load(recipe_path, &r, &err);
    if (res == MAREY_OK) res = tasks_plan(&r, &tasks, &err);
    if (res != MAREY_OK) {
        rc = marey_cli_report("batch", res, &err);
        if (rc == 2) rc = 1;
        goto done;
    }
    for (size_t i = 0; i < r.input_count; i++) tasks[i].selected = only.count == 0;
    for (size_t k = 0; k < only.count; k++) {
        /* The input as the recipe names it; else the same file under another name (two
         * inputs may be links to one file: the name decides first). */
        size_t i = 0;
        while (i < r.input_count && strcmp(only.values[k], tasks[i].input) != 0) i++;
        if (i == r.input_count)
            for (i = 0; i < r.input_count && !same_file(only.values[k], tasks[i].input);) i++;
        if (i == r.input_count) {
            rc = marey_cli_usage_error("batch", "--only '%s': not an input of %s", only.values[k], recipe_path);
            goto done;
        }
        tasks[i].selected = true;
    }
    char exe[PATH_MAX + 1];
    ssize_t en = readlink("/proc/self/exe", exe, PATH_MAX);
    if (en <= 0) {
        fprintf(stderr, "marey batch: cannot find the marey program (/proc/self/exe): %s\n", strerror(errno));
        rc = 1;
        goto done;
    }
    exe[en] = '\0';
    if (emitting) {
        char *cwd = getcwd(NULL, 0);
        char *recipe_abs = !cwd ? NULL : recipe_path[0] == '/' ? strdup(recipe_path) : str_printf("%s/%s", cwd, recipe_path);
        marey_cli_buf b = {0};
        if (!cwd || !recipe_abs) {
            rc = marey_cli_report("batch", MAREY_ERROR_IO, NULL);
        } else if (emit == 0) {
            emit_tasks(&b, tasks, r.input_count, cwd, exe, recipe_abs);
        } else {
            /* Slurm opens each index's log before marey runs: the folder must exist. */
            char *state = str_printf("%s/" STATE_DIR, r.out);
            if (!state || mkdir_p(state) != 0) {
                fprintf(stderr, "marey batch: cannot create %s/" STATE_DIR ": %s\n", r.out, strerror(errno));
                rc = 1;
            }
            free(state);
            emit_slurm(&b, &r, tasks, r.input_count, cwd, exe, recipe_abs, per_index, throttle, jobs ? jobs : 1, &extra);
        }
        if (!rc && b.failed) rc = marey_cli_report("batch", MAREY_ERROR_OUT_OF_MEMORY, NULL);
        if (!rc && (res = marey_cli_write_file(out ? out : "-", b.data, b.size, &err)) != MAREY_OK)
            rc = marey_cli_report("batch", res, &err);
        marey_cli_buf_free(&b);
        free(cwd);
        free(recipe_abs);
        goto done;
    }
    if (report_only) {
        for (size_t i = 0; i < r.input_count; i++) task_from_record(&r, &tasks[i], TASK_DONE);
        if (mkdir_p(r.out) != 0) {
            fprintf(stderr, "marey batch: cannot create %s: %s\n", r.out, strerror(errno));
            rc = 1;
            goto done;
        }
        if ((res = report_write(&r, tasks, r.input_count, -1, &err)) != MAREY_OK) {
            rc = marey_cli_report("batch", res, &err);
            goto done;
        }
        size_t pending = 0;
        for (size_t i = 0; i < r.input_count; i++) {
            tasks[i].selected = true;
            pending += tasks[i].status == TASK_PENDING;
        }
        rc = print_failures(tasks, r.input_count, &r);
        if (pending) {
            fprintf(stderr, "marey batch: %zu of %zu tasks have not run:\n", pending, r.input_count);
            for (size_t i = 0; i < r.input_count; i++)
                if (tasks[i].status == TASK_PENDING) fprintf(stderr, "  %s\n", tasks[i].input);
            rc = 1;
        }
        if (!quiet) fprintf(stderr, "marey batch: wrote %s/batch.json and %s/index.html\n", r.out, r.out);
        goto done;
    }

    /* The local pool. */
    char *state = str_printf("%s/" STATE_DIR, r.out);
    if (!state || mkdir_p(state) != 0) {
        fprintf(stderr, "marey batch: cannot create %s/" STATE_DIR ": %s\n", r.out, strerror(errno));
        free(state);
        rc = 1;
        goto done;
    }
    batch_run b;
    memset(&b, 0, sizeof b);
    b.r = &r;
    b.tasks = tasks;
    b.exe = exe;
    if (gethostname(b.host, sizeof b.host - 1) != 0) snprintf(b.host, sizeof b.host, "host");
    for (char *p = b.host; *p; p++)
        if (*p == '/' || *p == '-') *p = '_';
    remove_stale_scratch(state, b.host);
    free(state);
    long cpus = sysconf(_SC_NPROCESSORS_ONLN);
    b.jobs = jobs ? jobs : (int)(cpus > 0 && cpus < 1024 ? cpus : 1);
    if (!(b.slots = calloc((size_t)b.jobs, sizeof *b.slots))) {
        rc = marey_cli_report("batch", MAREY_ERROR_OUT_OF_MEMORY, NULL);
        goto done;
    }
    /* The stopping signals the pool was not told to ignore (nohup ignores SIGHUP, a shell
     * SIGINT for background jobs): blocked, and taken in turn with the children's ends. */
    sigemptyset(&b.signals);
    sigaddset(&b.signals, SIGCHLD);
    static const int stops[] = {SIGTERM, SIGINT, SIGHUP};
    for (size_t i = 0; i < sizeof stops / sizeof stops[0]; i++) {
        struct sigaction sa;
        if (sigaction(stops[i], NULL, &sa) == 0 && sa.sa_handler == SIG_IGN) continue;
        sigaddset(&b.signals, stops[i]);
    }
    sigset_t old;
    sigprocmask(SIG_BLOCK, &b.signals, &old);
    double t0 = marey_cli_now_seconds();
    int stopped = pool_run(&b, r.input_count, force, quiet);
    double seconds = marey_cli_now_seconds() - t0;
    free(b.slots);
    if (stopped) {
        fprintf(stderr, "marey batch: stopped by signal %d; the unfinished tasks' outputs were removed\n", stopped);
        rc = 128 + stopped;
        /* The signals stay blocked: the command ends now, as the signal asked. */
        goto done;
    }
    sigprocmask(SIG_SETMASK, &old, NULL);
    size_t counts[4] = {0, 0, 0, 0};
    for (size_t i = 0; i < r.input_count; i++)
        if (tasks[i].selected) counts[tasks[i].status]++;
    if (only.count == 0) {
        if ((res = report_write(&r, tasks, r.input_count, seconds, &err)) != MAREY_OK) rc = marey_cli_report("batch", res, &err);
    }
    if (!quiet)
        fprintf(stderr, "marey batch: %zu task%s: %zu done, %zu up to date, %zu failed (%.1f s)%s%s%s\n",
                counts[0] + counts[1] + counts[2] + counts[3], counts[0] + counts[1] + counts[2] + counts[3] == 1 ? "" : "s",
                counts[TASK_DONE], counts[TASK_SKIPPED], counts[TASK_FAILED], seconds,
                only.count ? "" : "; report in ", only.count ? "" : r.out, only.count ? "" : "/index.html");
    if (print_failures(tasks, r.input_count, &r)) rc = 1;
done:
    if (tasks) tasks_free(tasks, r.input_count, r.step_count);
    recipe_free(&r);
    free(only.values);
    free(extra.lines);
    return rc;
}
