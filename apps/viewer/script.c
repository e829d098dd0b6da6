/* The viewer's scripts: "at T key NAME", "at T drag X0,Y0 X1,Y1 [left|right]",
 * "at T scroll DX,DY", "at T screenshot FILE". */
#include "viewer.h"

#include <GLFW/glfw3.h>

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct key_name {
    const char *name;
    int key;
} key_name;

static const key_name key_names[] = {
    {"space", GLFW_KEY_SPACE}, {"left", GLFW_KEY_LEFT},   {"right", GLFW_KEY_RIGHT},
    {"up", GLFW_KEY_UP},       {"down", GLFW_KEY_DOWN},   {"home", GLFW_KEY_HOME},
    {"end", GLFW_KEY_END},     {"escape", GLFW_KEY_ESCAPE}, {"esc", GLFW_KEY_ESCAPE},
    {"[", GLFW_KEY_LEFT_BRACKET}, {"]", GLFW_KEY_RIGHT_BRACKET}, {"tab", GLFW_KEY_TAB},
};

/* A key by name: the names above, a letter or a digit. Returns GLFW_KEY_UNKNOWN when none. */
static int parse_key(const char *s)
{
    for (size_t i = 0; i < sizeof key_names / sizeof key_names[0]; i++)
        if (!strcmp(s, key_names[i].name)) return key_names[i].key;
    if (s[0] && !s[1]) {
        int c = toupper((unsigned char)s[0]);
        if (c >= 'A' && c <= 'Z') return GLFW_KEY_A + (c - 'A');
        if (c >= '0' && c <= '9') return GLFW_KEY_0 + (c - '0');
    }
    return GLFW_KEY_UNKNOWN;
}

static bool parse_number(const char *s, double *out)
{
    char *end = NULL;
    double d = strtod(s, &end);
    if (end == s || *end || !isfinite(d)) return false;
    *out = d;
    return true;
}

static bool parse_pair(const char *s, float *a, float *b)
{
    char buf[64];
    const char *comma = strchr(s, ',');
    if (!comma || (size_t)(comma - s) >= sizeof buf) return false;
    memcpy(buf, s, (size_t)(comma - s));
    buf[comma - s] = '\0';
    double x, y;
    if (!parse_number(buf, &x) || !parse_number(comma + 1, &y)) return false;
    *a = (float)x;
    *b = (float)y;
    return true;
}

static marey_result line_error(marey_error *error, unsigned line, const char *what, const char *text)
{
    if (error) {
        memset(error, 0, sizeof *error);
        error->result = MAREY_ERROR_PARSE;
        snprintf(error->message, sizeof error->message, "script line %u: %s '%s'", line, what, text);
    }
    return MAREY_ERROR_PARSE;
}

/* Frees a script whose array holds `cap` events (while it is being built). */
static void drop(marey_viewer_script *s, uint32_t cap)
{
    marey_free(NULL, s->events, cap * sizeof *s->events);
    memset(s, 0, sizeof *s);
}

marey_result marey_viewer_script_parse(const char *text, marey_viewer_script *out, marey_error *error)
{
    memset(out, 0, sizeof *out);
    uint32_t cap = 0;
    unsigned line_no = 0;
    for (const char *p = text; p && *p;) {
        const char *eol = strchr(p, '\n');
        size_t n = eol ? (size_t)(eol - p) : strlen(p);
        char line[512];
        line_no++;
        if (n >= sizeof line) {
            drop(out, cap);
            return line_error(error, line_no, "line too long:", "...");
        }
        memcpy(line, p, n);
        line[n] = '\0';
        p = eol ? eol + 1 : NULL;
        char *tok[6] = {0};
        int nt = 0;
        for (char *t = strtok(line, " \t\r"); t && nt < 6; t = strtok(NULL, " \t\r")) tok[nt++] = t;
        if (!nt || tok[0][0] == '#') continue;
        marey_viewer_event ev;
        memset(&ev, 0, sizeof ev);
        double at = 0;
        marey_result bad = MAREY_OK;
        if (nt < 3 || strcmp(tok[0], "at") || !parse_number(tok[1], &at) || at < 0) {
            bad = line_error(error, line_no, "expected 'at SECONDS COMMAND ...', not", nt ? tok[0] : "");
        } else if (!strcmp(tok[2], "key") && nt == 4) {
            ev.kind = MAREY_VIEWER_KEY;
            ev.key = parse_key(tok[3]);
            if (ev.key == GLFW_KEY_UNKNOWN) bad = line_error(error, line_no, "unknown key", tok[3]);
        } else if (!strcmp(tok[2], "drag") && (nt == 5 || nt == 6)) {
            ev.kind = MAREY_VIEWER_DRAG;
            if (!parse_pair(tok[3], &ev.x0, &ev.y0) || !parse_pair(tok[4], &ev.x1, &ev.y1))
                bad = line_error(error, line_no, "drag takes X0,Y0 X1,Y1, not", tok[3]);
            else if (nt == 6 && strcmp(tok[5], "left") && strcmp(tok[5], "right"))
                bad = line_error(error, line_no, "drag's button is left or right, not", tok[5]);
            ev.button = nt == 6 && !strcmp(tok[5], "right");
        } else if (!strcmp(tok[2], "scroll") && nt == 4) {
            ev.kind = MAREY_VIEWER_SCROLL;
            if (!parse_pair(tok[3], &ev.x0, &ev.y0))
                bad = line_error(error, line_no, "scroll takes DX,DY, not", tok[3]);
        } else if (!strcmp(tok[2], "screenshot") && nt == 4) {
            ev.kind = MAREY_VIEWER_SCREENSHOT;
            if (strlen(tok[3]) >= sizeof ev.path) bad = line_error(error, line_no, "path too long:", tok[3]);
            else snprintf(ev.path, sizeof ev.path, "%s", tok[3]);
        } else {
            bad = line_error(error, line_no, "unknown command (key, drag, scroll, screenshot)", tok[2]);
        }
        if (bad != MAREY_OK) {
            drop(out, cap);
            return bad;
        }
        ev.at = at;
        if (out->count == cap) {
            uint32_t nc = cap ? 2 * cap : 16;
            marey_viewer_event *e = marey_realloc(NULL, out->events, cap * sizeof *e, nc * sizeof *e);
            if (!e) {
                drop(out, cap);
                if (error) {
                    memset(error, 0, sizeof *error);
                    error->result = MAREY_ERROR_OUT_OF_MEMORY;
                    snprintf(error->message, sizeof error->message, "out of memory");
                }
                return MAREY_ERROR_OUT_OF_MEMORY;
            }
            out->events = e;
            cap = nc;
        }
        out->events[out->count++] = ev;
    }
    /* Sorted by time; lines of the same time keep their order (insertion sort is stable,
     * and scripts are a few lines long). */
    for (uint32_t i = 1; i < out->count; i++) {
        marey_viewer_event e = out->events[i];
        uint32_t j = i;
        while (j > 0 && out->events[j - 1].at > e.at) {
            out->events[j] = out->events[j - 1];
            j--;
        }
        out->events[j] = e;
    }
    /* The capacity is not kept: trim to the count, so marey_viewer_script_free knows the size. */
    if (cap > out->count && out->count) {
        marey_viewer_event *e = marey_realloc(NULL, out->events, cap * sizeof *e, out->count * sizeof *e);
        if (e) out->events = e;
        else {
            drop(out, cap);
            return MAREY_ERROR_OUT_OF_MEMORY;
        }
    } else if (!out->count) {
        marey_free(NULL, out->events, cap * sizeof *out->events);
        out->events = NULL;
    }
    return MAREY_OK;
}

void marey_viewer_script_free(marey_viewer_script *s)
{
    if (!s) return;
    marey_free(NULL, s->events, s->count * sizeof *s->events);
    memset(s, 0, sizeof *s);
}
