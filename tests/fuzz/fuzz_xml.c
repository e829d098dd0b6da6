/* libFuzzer target for marey's XML reader itself (src/io/xml.h): any bytes are parsed
 * with a small depth and memory limit; every callback must get a non-empty name, a
 * position inside the text and NUL-terminated attribute pairs; every end tag must close
 * the element its start opened (names compared on a stack); a failure must be located
 * inside the text. */
#include "xml.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

#define DEPTH 64

typedef struct state {
    size_t size;
    uint32_t lines; /* line feeds and carriage returns in the text, plus one */
    char *open[DEPTH];
    int depth;
} state;

static void check_position(const state *s, uint32_t line, uint32_t column)
{
    if (line < 1 || line > s->lines || column < 1 || column > s->size + 1) abort();
}

static marey_result on_start(void *user, const char *name, const char **atts, uint32_t line, uint32_t column)
{
    state *s = (state *)user;
    check_position(s, line, column);
    if (!name[0] || s->depth >= DEPTH) abort();
    for (int i = 0; atts[i]; i += 2) {
        if (!atts[i][0] || !atts[i + 1]) abort();
        for (int k = 0; k < i; k += 2)
            if (!strcmp(atts[k], atts[i])) abort(); /* duplicates are refused */
    }
    size_t n = strlen(name) + 1;
    s->open[s->depth] = (char *)malloc(n);
    if (!s->open[s->depth]) abort();
    memcpy(s->open[s->depth], name, n);
    s->depth++;
    return MAREY_OK;
}

static marey_result on_end(void *user, const char *name, uint32_t line, uint32_t column)
{
    state *s = (state *)user;
    check_position(s, line, column);
    if (s->depth <= 0 || strcmp(s->open[s->depth - 1], name)) abort();
    free(s->open[--s->depth]);
    return MAREY_OK;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    state s;
    memset(&s, 0, sizeof s);
    s.size = size;
    s.lines = 1;
    for (size_t i = 0; i < size; i++) s.lines += data[i] == '\n' || data[i] == '\r';
    mareyi_xml_options o = {0};
    o.max_depth = DEPTH;
    o.memory_limit = 1u << 20;
    o.start = on_start;
    o.end = on_end;
    o.user = &s;
    marey_error e;
    memset(&e, 0, sizeof e);
    marey_result r = mareyi_xml_parse((const char *)data, size, &o, &e);
    if (r == MAREY_OK && s.depth != 0) abort();
    if (r != MAREY_OK) {
        if (e.result != r || !e.message[0]) abort();
        check_position(&s, e.line, e.column);
        if (e.byte_offset > size) abort();
    }
    while (s.depth > 0) free(s.open[--s.depth]);
    return 0;
}
