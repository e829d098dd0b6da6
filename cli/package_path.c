/* The package path that URDF meshes (package://NAME/...) are found in: the directories
 * of --package-path, in the order given, then those of ROS_PACKAGE_PATH. The library
 * reads no environment variable: the tool reads this one and passes the list in the
 * load options. */
#include "cli.h"

#include <stdlib.h>
#include <string.h>

#define MAX_DIRS 64

static char store[16384]; /* the directories' text, NUL-separated */
static size_t used;
static const char *dirs[MAX_DIRS];
static uint32_t dir_count;
static bool env_read;

/* Appends each non-empty ':'-separated entry of `list`; false when they do not fit. */
static bool add_list(const char *list)
{
    for (const char *p = list; *p;) {
        const char *e = strchr(p, ':');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        if (n) {
            if (dir_count == MAX_DIRS || used + n + 1 > sizeof store) return false;
            memcpy(store + used, p, n);
            store[used + n] = '\0';
            dirs[dir_count++] = store + used;
            used += n + 1;
        }
        p += n;
        if (*p == ':') p++;
    }
    return true;
}

int marey_cli_package_path_option(void *user, const char *option, const char *value)
{
    /* ROS_PACKAGE_PATH comes after every --package-path: read it only once they are in. */
    if (!add_list(value))
        return marey_cli_usage_error(user ? (const char *)user : "", "%s: more than %d directories or %zu characters in all", option,
                                     MAX_DIRS, sizeof store);
    return 0;
}

void marey_cli_package_paths(marey_load_options *options)
{
    if (!env_read) {
        env_read = true;
        const char *env = getenv("ROS_PACKAGE_PATH");
        if (env) add_list(env); /* what does not fit is left out, as a shell would truncate */
    }
    options->package_paths = dir_count ? dirs : NULL;
    options->package_path_count = dir_count;
}
