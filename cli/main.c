/* marey — the command-line tool. Each subcommand lives in cli/cmd_NAME.c. */
#include "cli.h"

#include "marey/core.h"

#include <stdio.h>
#include <string.h>

typedef struct command {
    const char *name;
    int (*run)(int argc, char **argv);
    const char *summary;
} command;

static const command commands[] = {
#define MAREY_CLI_COMMAND(n) {#n, marey_cli_##n, marey_cli_##n##_summary},
#include "marey_cli_commands.inc"
#undef MAREY_CLI_COMMAND
    {NULL, NULL, NULL}};
static const size_t command_count = sizeof commands / sizeof commands[0] - 1;

static void print_help(FILE *out)
{
    fprintf(out,
            "marey %s — computer animation: curves, skeletons, IK, skinning, deformers\n\n"
            "usage: marey COMMAND [ARGS...]\n"
            "       marey COMMAND --help   (the options of one command)\n\n"
            "commands:\n",
            marey_version_string());
    for (size_t i = 0; i < command_count; i++)
        fprintf(out, "  %-10s %s\n", commands[i].name, commands[i].summary);
    fprintf(out, "\n  --version  print the version\n  --help     this text\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        print_help(stderr);
        return 2;
    }
    const char *cmd = argv[1];
    if (!strcmp(cmd, "--help") || !strcmp(cmd, "-h") || !strcmp(cmd, "help")) {
        print_help(stdout);
        return 0;
    }
    if (!strcmp(cmd, "--version") || !strcmp(cmd, "-V")) {
        printf("marey %s\n", marey_version_string());
        return 0;
    }
    const char *simd = marey_simd_level_env_unknown();
    if (simd)
        fprintf(stderr, "marey: warning: MAREY_SIMD_LEVEL=%s is not scalar, avx2 or avx512; "
                        "ignored\n", simd);
    marey_cli_remove_outputs_on_signals();
    for (size_t i = 0; i < command_count; i++)
        if (!strcmp(cmd, commands[i].name)) return commands[i].run(argc - 1, argv + 1);
    fprintf(stderr, "marey: unknown command '%s' (see 'marey --help')\n", cmd);
    return 2;
}
