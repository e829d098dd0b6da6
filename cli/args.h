/* The option table of the marey command-line tool: every subcommand describes its options
 * in one array of marey_cli_option, and marey_cli_parse reads argv with it and writes the
 * --help text from it, so that every command parses, checks and documents its options the
 * same way.
 *
 *   - Options are "--name VALUE", "--name=VALUE" or "-x VALUE"; "--" ends the options.
 *   - A number is read whole: "5x", "abc", "" or "inf" is bad usage (exit 2), and so is a
 *     value outside [min, max] (either bound may be exclusive, see the flags).
 *   - -h and --help print the usage and exit 0; every command has them.
 *   - Anything else that starts with '-' (but "-" alone) is an unknown option.
 *   - An option given twice: the last value counts (a CALL option sees every one). */
#ifndef MAREY_CLI_ARGS_H
#define MAREY_CLI_ARGS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

typedef enum marey_cli_kind {
    MAREY_CLI_FLAG,    /* bool *: set to true; takes no value */
    MAREY_CLI_INT,     /* int *: a whole number in [min, max] */
    MAREY_CLI_UINT,    /* uint32_t *: a whole number in [min, max] (and >= 0) */
    MAREY_CLI_U64,     /* uint64_t *: a whole number >= 0 (min and max unused above 2^53) */
    MAREY_CLI_FLOAT,   /* float *: a finite number in [min, max], finite as a float too */
    MAREY_CLI_DOUBLE,  /* double *: a finite number in [min, max] */
    MAREY_CLI_STRING,  /* const char **: the text as given */
    MAREY_CLI_CHOICE,  /* int *: the index of the value in `choices` ("lbs|dqs|gpu") */
    MAREY_CLI_NUMBERS, /* marey_cli_numbers *: comma-separated numbers, each in [min, max] */
    MAREY_CLI_SIZE,    /* uint32_t[2]: "WxH", each side a whole number in [min, max] */
    MAREY_CLI_CALL     /* handler(user, option, value), in the order given; repeatable */
} marey_cli_kind;

/* Flags of an option. */
enum {
    MAREY_CLI_MIN_EXCLUSIVE = 1 << 0, /* the value must be > min (not >= min) */
    MAREY_CLI_MAX_EXCLUSIVE = 1 << 1, /* the value must be < max */
    MAREY_CLI_WHOLE = 1 << 2,         /* NUMBERS: every number a whole one */
    MAREY_CLI_NO_RANGE = 1 << 3,      /* min and max unused (any finite number) */
    MAREY_CLI_SILENT = 1 << 4         /* marey_cli_parse_double: no message, just the status */
};

/* Comma-separated numbers; `values` is allocated (malloc) by the parser: release it with
 * marey_cli_numbers_free. */
typedef struct marey_cli_numbers {
    double *values;
    size_t count;
} marey_cli_numbers;
void marey_cli_numbers_free(marey_cli_numbers *n);

/* A MAREY_CLI_CALL handler: returns 0, or the exit code to stop with (after printing its
 * message, e.g. with marey_cli_usage_error). */
typedef int (*marey_cli_handler)(void *user, const char *option, const char *value);

typedef struct marey_cli_option {
    const char *long_name; /* "--fps"; NULL ends the table */
    char short_name;       /* 'o' for -o; 0 for none */
    marey_cli_kind kind;
    void *dest;
    double min, max; /* the numbers' range (see the flags); CHOICE, STRING: unused */
    /* What --help says; lines after the first are indented under it. A `\n` in it starts
     * a new line. */
    const char *help;
    const char *value_name; /* in --help and messages: "N", "FILE"; NULL: from the kind */
    const char *choices;    /* CHOICE: "shaded|ink|wire" */
    unsigned flags;
    marey_cli_handler handler; /* CALL */
    void *user;                /* CALL */
    unsigned seen;             /* written by the parser: how many times it was given */
} marey_cli_option;

/* The options every command that has them spells and means the same way. */
#define MAREY_CLI_OPT_QUIET(dest)                                                              \
    {"--quiet", 'q', MAREY_CLI_FLAG, (dest), 0, 0, "no warnings, notes or progress bar on stderr", \
     NULL, NULL, 0, NULL, NULL, 0}
#define MAREY_CLI_OPT_JSON(dest)                                                               \
    {"--json", 0, MAREY_CLI_FLAG, (dest), 0, 0, "machine-readable output (JSON) on stdout",   \
     NULL, NULL, 0, NULL, NULL, 0}
#define MAREY_CLI_OPT_OUTPUT(dest, value_name, help)                                           \
    {"--output", 'o', MAREY_CLI_STRING, (dest), 0, 0, (help), (value_name), NULL, 0, NULL, NULL, 0}
#define MAREY_CLI_OPT_END {NULL, 0, MAREY_CLI_FLAG, NULL, 0, 0, NULL, NULL, NULL, 0, NULL, NULL, 0}

typedef struct marey_cli_spec {
    const char *command;     /* "render" */
    const char *synopsis;    /* after "usage: marey render "; more lines with "\n" */
    const char *description; /* paragraphs between the synopsis and the options */
    const char *epilog;      /* after the options (exit status, ...); may be NULL */
    marey_cli_option *options;
    /* Positional arguments: up to max_positionals of them land in positionals[]; one
     * more is "too many arguments". */
    const char **positionals;
    int max_positionals;
    int positional_count; /* written by the parser */
} marey_cli_spec;

/* Returned by marey_cli_parse when the command should go on. */
#define MAREY_CLI_CONTINUE (-1)

/* Parses argv[1..argc-1] (argv[0] is the command's name). Returns MAREY_CLI_CONTINUE, 0
 * after printing --help, or 2 after printing a usage error "marey CMD: ..." to stderr. */
int marey_cli_parse(marey_cli_spec *spec, int argc, char **argv);

/* The usage text made from the table. */
void marey_cli_print_help(const marey_cli_spec *spec, FILE *out);

/* The option of the table named `long_name`, or NULL. */
const marey_cli_option *marey_cli_find(const marey_cli_spec *spec, const char *long_name);
/* True when the option was given. */
bool marey_cli_given(const marey_cli_spec *spec, const char *long_name);

/* Reads a number the way the table does (whole text, finite, in the option's range),
 * printing the same usage error for `option` when it is not. For values found inside
 * other values ("az=35"). Return 0 or 2. */
int marey_cli_parse_double(const char *command, const char *option, const char *text, double min,
                           double max, unsigned flags, double *out);

#endif
