/* One parser and one --help writer for every subcommand's option table (cli/args.h). */
#include "args.h"

#include "cli.h"

#include <ctype.h>
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

void marey_cli_numbers_free(marey_cli_numbers *n)
{
    free(n->values);
    n->values = NULL;
    n->count = 0;
}

const marey_cli_option *marey_cli_find(const marey_cli_spec *spec, const char *long_name)
{
    for (const marey_cli_option *o = spec->options; o && o->long_name; o++)
        if (!strcmp(o->long_name, long_name)) return o;
    return NULL;
}

bool marey_cli_given(const marey_cli_spec *spec, const char *long_name)
{
    const marey_cli_option *o = marey_cli_find(spec, long_name);
    return o && o->seen;
}

/* "[0, 240]", "(0, 240]", "> 0", ">= 1": the range an option accepts, for messages. */
static void range_text(double min, double max, unsigned flags, char *buf, size_t size)
{
    bool lo_x = flags & MAREY_CLI_MIN_EXCLUSIVE, hi_x = flags & MAREY_CLI_MAX_EXCLUSIVE;
    if (isinf(max) && isinf(min))
        snprintf(buf, size, "any number");
    else if (isinf(max))
        snprintf(buf, size, "%s %.10g", lo_x ? ">" : ">=", min);
    else if (isinf(min))
        snprintf(buf, size, "%s %.10g", hi_x ? "<" : "<=", max);
    else
        snprintf(buf, size, "%c%.10g, %.10g%c", lo_x ? '(' : '[', min, max, hi_x ? ')' : ']');
}

static bool in_range(double v, double min, double max, unsigned flags)
{
    if (flags & MAREY_CLI_NO_RANGE) return true;
    if (flags & MAREY_CLI_MIN_EXCLUSIVE ? !(v > min) : !(v >= min)) return false;
    if (flags & MAREY_CLI_MAX_EXCLUSIVE ? !(v < max) : !(v <= max)) return false;
    return true;
}

/* Reads the whole of `s` (exactly `n` characters) as a number. whole: an integer, which
 * must be exact in a double (|v| <= 2^53). Returns NULL or what is wrong with it. */
static const char *read_number(const char *s, size_t n, bool whole, double *out)
{
    char buf[128];
    if (n == 0 || n >= sizeof buf || isspace((unsigned char)s[0])) return "is not a number";
    memcpy(buf, s, n);
    buf[n] = '\0';
    char *end = NULL;
    errno = 0;
    if (whole) {
        long long v = strtoll(buf, &end, 10);
        if (*end) {
            /* "1.5" or "1e3" read as a double: a number, but not a whole one. */
            char *dend = NULL;
            double d = strtod(buf, &dend);
            (void)d;
            return *dend ? "is not a number" : "is not a whole number";
        }
        if (errno == ERANGE || v > (1LL << 53) || v < -(1LL << 53)) return "is out of range";
        *out = (double)v;
        return NULL;
    }
    double v = strtod(buf, &end);
    if (*end) return "is not a number";
    if (!isfinite(v)) return "is not a finite number";
    *out = v;
    return NULL;
}

/* The bounds of an option, with the type's own limits folded in. */
static void bounds_of(const marey_cli_option *o, double *min, double *max, unsigned *flags)
{
    *flags = o->flags;
    *min = o->min;
    *max = o->max;
    if (o->flags & MAREY_CLI_NO_RANGE) {
        *min = -INFINITY;
        *max = INFINITY;
        *flags &= ~(unsigned)(MAREY_CLI_NO_RANGE | MAREY_CLI_MIN_EXCLUSIVE | MAREY_CLI_MAX_EXCLUSIVE);
    }
    double tmin = -INFINITY, tmax = INFINITY;
    switch (o->kind) {
    case MAREY_CLI_INT: tmin = INT32_MIN, tmax = INT32_MAX; break;
    case MAREY_CLI_UINT:
    case MAREY_CLI_SIZE: tmin = 0, tmax = UINT32_MAX; break;
    case MAREY_CLI_U64: tmin = 0, tmax = 9007199254740992.0; break;
    case MAREY_CLI_FLOAT: tmin = -FLT_MAX, tmax = FLT_MAX; break;
    default: break;
    }
    if (*min < tmin) *min = tmin, *flags &= ~(unsigned)MAREY_CLI_MIN_EXCLUSIVE;
    if (*max > tmax) *max = tmax, *flags &= ~(unsigned)MAREY_CLI_MAX_EXCLUSIVE;
}

static int bad_range(const char *command, const char *option, const char *text, double min,
                     double max, unsigned flags)
{
    char range[96];
    range_text(min, max, flags, range, sizeof range);
    if (isinf(max) || isinf(min))
        return marey_cli_usage_error(command, "%s: '%s' must be %s", option, text, range);
    return marey_cli_usage_error(command, "%s: '%s' is not in %s", option, text, range);
}

int marey_cli_parse_double(const char *command, const char *option, const char *text, double min,
                           double max, unsigned flags, double *out)
{
    double v;
    const char *why = read_number(text, strlen(text), false, &v);
    bool silent = flags & MAREY_CLI_SILENT;
    if (why) return silent ? 2 : marey_cli_usage_error(command, "%s: '%s' %s", option, text, why);
    if (flags & MAREY_CLI_NO_RANGE) min = -INFINITY, max = INFINITY;
    if (!in_range(v, min, max, flags))
        return silent ? 2 : bad_range(command, option, text, min, max, flags);
    *out = v;
    return 0;
}

/* Converts one value into the option's destination. Returns 0 or 2. */
static int set_value(const char *cmd, marey_cli_option *o, const char *value)
{
    const char *name = o->long_name;
    double min, max, v = 0;
    unsigned flags;
    bounds_of(o, &min, &max, &flags);
    switch (o->kind) {
    case MAREY_CLI_FLAG: *(bool *)o->dest = true; return 0;
    case MAREY_CLI_STRING: *(const char **)o->dest = value; return 0;
    case MAREY_CLI_CALL: return o->handler(o->user, name, value);
    case MAREY_CLI_CHOICE: {
        int index = 0;
        for (const char *c = o->choices; *c; index++) {
            size_t n = strcspn(c, "|");
            if (strlen(value) == n && !strncmp(c, value, n)) {
                *(int *)o->dest = index;
                return 0;
            }
            c += n;
            if (*c == '|') c++;
        }
        /* "lbs, dqs or gpu" */
        char list[256];
        size_t k = 0;
        int count = 0;
        for (const char *c = o->choices; *c; c++) count += *c == '|';
        int seen = 0;
        for (const char *c = o->choices; *c && k + 8 < sizeof list; c++) {
            if (*c == '|') {
                seen++;
                const char *sep = seen == count ? " or " : ", ";
                size_t sl = strlen(sep);
                memcpy(list + k, sep, sl);
                k += sl;
            } else {
                list[k++] = *c;
            }
        }
        list[k] = '\0';
        return marey_cli_usage_error(cmd, "%s takes %s, not '%s'", name, list, value);
    }
    case MAREY_CLI_SIZE: {
        const char *x = strpbrk(value, "xX");
        double w = 0, h = 0;
        if (!x || read_number(value, (size_t)(x - value), true, &w) ||
            read_number(x + 1, strlen(x + 1), true, &h))
            return marey_cli_usage_error(cmd, "%s: '%s' is not WxH (e.g. 960x540)", name, value);
        if (!in_range(w, min, max, flags) || !in_range(h, min, max, flags)) {
            char range[96];
            range_text(min, max, flags, range, sizeof range);
            return marey_cli_usage_error(cmd, "%s: '%s': each side must be in %s", name, value,
                                         range);
        }
        uint32_t *wh = o->dest;
        wh[0] = (uint32_t)w;
        wh[1] = (uint32_t)h;
        return 0;
    }
    case MAREY_CLI_NUMBERS: {
        marey_cli_numbers *out = o->dest;
        size_t cap = 1;
        for (const char *p = value; *p; p++) cap += *p == ',';
        double *vals = malloc(cap * sizeof *vals);
        if (!vals) return marey_cli_usage_error(cmd, "out of memory");
        size_t n = 0;
        for (const char *p = value;;) {
            size_t len = strcspn(p, ",");
            const char *why = read_number(p, len, flags & MAREY_CLI_WHOLE, &vals[n]);
            if (!why && !in_range(vals[n], min, max, flags)) {
                char range[96];
                range_text(min, max, flags, range, sizeof range);
                free(vals);
                return marey_cli_usage_error(cmd, "%s: '%.*s' in '%s' is not %s%s", name,
                                             (int)len, p, value,
                                             isinf(max) || isinf(min) ? "" : "in ", range);
            }
            if (why) {
                free(vals);
                return marey_cli_usage_error(cmd, "%s: '%.*s' in '%s' %s", name, (int)len, p,
                                             value, why);
            }
            n++;
            if (!p[len]) break;
            p += len + 1;
        }
        free(out->values);
        out->values = vals;
        out->count = n;
        return 0;
    }
    case MAREY_CLI_INT:
    case MAREY_CLI_UINT:
    case MAREY_CLI_U64:
    case MAREY_CLI_FLOAT:
    case MAREY_CLI_DOUBLE: break;
    }
    bool whole = o->kind == MAREY_CLI_INT || o->kind == MAREY_CLI_UINT || o->kind == MAREY_CLI_U64;
    const char *why = read_number(value, strlen(value), whole, &v);
    if (why) return marey_cli_usage_error(cmd, "%s: '%s' %s", name, value, why);
    if (!in_range(v, min, max, flags)) return bad_range(cmd, name, value, min, max, flags);
    switch (o->kind) {
    case MAREY_CLI_INT: *(int *)o->dest = (int)v; break;
    case MAREY_CLI_UINT: *(uint32_t *)o->dest = (uint32_t)v; break;
    case MAREY_CLI_U64: *(uint64_t *)o->dest = (uint64_t)v; break;
    case MAREY_CLI_FLOAT: *(float *)o->dest = (float)v; break;
    default: *(double *)o->dest = v; break;
    }
    return 0;
}

int marey_cli_parse(marey_cli_spec *spec, int argc, char **argv)
{
    const char *cmd = spec->command;
    bool options_done = false;
    spec->positional_count = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!options_done && !strcmp(a, "--")) {
            options_done = true;
            continue;
        }
        if (options_done || a[0] != '-' || !a[1]) {
            if (spec->positional_count >= spec->max_positionals)
                return marey_cli_usage_error(cmd, "too many arguments ('%s')", a);
            spec->positionals[spec->positional_count++] = a;
            continue;
        }
        if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
            marey_cli_print_help(spec, stdout);
            return 0;
        }
        marey_cli_option *o = NULL;
        const char *inline_value = NULL;
        if (a[1] == '-') {
            const char *eq = strchr(a, '=');
            size_t n = eq ? (size_t)(eq - a) : strlen(a);
            for (marey_cli_option *p = spec->options; p && p->long_name && !o; p++)
                if (strlen(p->long_name) == n && !strncmp(p->long_name, a, n)) o = p;
            if (o && eq) inline_value = eq + 1;
        } else if (!a[2]) {
            for (marey_cli_option *p = spec->options; p && p->long_name && !o; p++)
                if (p->short_name == a[1]) o = p;
        }
        if (!o) return marey_cli_usage_error(cmd, "unknown option '%s'", a);
        o->seen++;
        if (o->kind == MAREY_CLI_FLAG) {
            if (inline_value) return marey_cli_usage_error(cmd, "%s takes no value", o->long_name);
            *(bool *)o->dest = true;
            continue;
        }
        const char *value = inline_value;
        if (!value) {
            if (i + 1 >= argc) return marey_cli_usage_error(cmd, "%s needs a value", a);
            value = argv[++i];
        }
        int rc = set_value(cmd, o, value);
        if (rc) return rc;
    }
    return MAREY_CLI_CONTINUE;
}

/* The option's left column: "-o, --output FILE", "--fps X". */
static void label_of(const marey_cli_option *o, char *buf, size_t size)
{
    const char *v = o->value_name;
    if (!v) {
        switch (o->kind) {
        case MAREY_CLI_FLAG: v = NULL; break;
        case MAREY_CLI_INT:
        case MAREY_CLI_UINT:
        case MAREY_CLI_U64: v = "N"; break;
        case MAREY_CLI_FLOAT:
        case MAREY_CLI_DOUBLE: v = "X"; break;
        case MAREY_CLI_CHOICE: v = o->choices; break;
        case MAREY_CLI_NUMBERS: v = "X,..."; break;
        case MAREY_CLI_SIZE: v = "WxH"; break;
        default: v = "VALUE"; break;
        }
    }
    if (o->short_name)
        snprintf(buf, size, "-%c, %s%s%s", o->short_name, o->long_name, v ? " " : "", v ? v : "");
    else
        snprintf(buf, size, "%s%s%s", o->long_name, v ? " " : "", v ? v : "");
}

static void print_entry(FILE *out, const char *label, const char *help)
{
    enum { COLUMN = 22 };
    int n = (int)strlen(label);
    fprintf(out, "  %s", label);
    if (n > COLUMN) fprintf(out, "\n%*s", COLUMN + 2, "");
    else fprintf(out, "%*s", COLUMN - n, "");
    for (const char *h = help ? help : ""; *h;) {
        size_t len = strcspn(h, "\n");
        fprintf(out, "  %.*s\n", (int)len, h);
        h += len;
        if (*h == '\n') {
            h++;
            if (*h) fprintf(out, "%*s", COLUMN + 2, "");
        }
    }
    if (!help || !*help) fputc('\n', out);
}

void marey_cli_print_help(const marey_cli_spec *spec, FILE *out)
{
    const char *s = spec->synopsis ? spec->synopsis : "";
    bool first = true;
    do {
        size_t len = strcspn(s, "\n");
        fprintf(out, "%s marey %s %.*s\n", first ? "usage:" : "      ", spec->command, (int)len, s);
        first = false;
        s += len;
        if (*s) s++;
    } while (*s);
    if (spec->description) fprintf(out, "\n%s", spec->description);
    if (spec->description && spec->description[0] &&
        spec->description[strlen(spec->description) - 1] != '\n')
        fputc('\n', out);
    fprintf(out, "\noptions:\n");
    char label[160];
    for (const marey_cli_option *o = spec->options; o && o->long_name; o++) {
        label_of(o, label, sizeof label);
        print_entry(out, label, o->help);
    }
    print_entry(out, "-h, --help", "this text");
    if (spec->epilog) fprintf(out, "%s", spec->epilog);
}
