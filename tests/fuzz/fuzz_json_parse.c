/* libFuzzer target for marey's JSON reader and writer itself (src/io/json.h): any bytes
 * are parsed; a failure must be located inside the text; a document that parses is
 * printed compact and indented, each text parsed again and compared with the first tree
 * (types, member names, string bytes, numbers bit for bit), and printing the reparsed
 * tree must give the same bytes. */
#include "json.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static void same(const mareyi_json *a, const mareyi_json *b)
{
    if (a->type != b->type || a->count != b->count) abort();
    if ((a->key == NULL) != (b->key == NULL) || (a->key && strcmp(a->key, b->key) != 0)) abort();
    if (a->type == MAREYI_JSON_NUMBER && memcmp(&a->number, &b->number, sizeof a->number) != 0) abort();
    if (a->type == MAREYI_JSON_STRING &&
        (a->string_size != b->string_size || memcmp(a->string, b->string, a->string_size) != 0))
        abort();
    for (int k = 0; k < a->count; k++) same(a->items[k], b->items[k]);
}

static void round_trip(const mareyi_json *root, bool indent)
{
    mareyi_strbuf text, again;
    mareyi_strbuf_init(&text, NULL);
    mareyi_strbuf_init(&again, NULL);
    if (!mareyi_json_print(root, indent, &text)) abort();
    mareyi_json *back = NULL;
    marey_error err;
    memset(&err, 0, sizeof err);
    /* The printed text nests no deeper than the input did, which the default allowed. */
    if (mareyi_json_parse(text.data, text.size, NULL, &back, &err) != MAREY_OK) abort();
    same(root, back);
    if (!mareyi_json_print(back, indent, &again)) abort();
    if (again.size != text.size || memcmp(again.data, text.data, text.size) != 0) abort();
    mareyi_json_free(back);
    mareyi_strbuf_free(&text);
    mareyi_strbuf_free(&again);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    mareyi_json_options o = {.file = "fuzz.json", .memory_limit = (size_t)64 << 20};
    mareyi_json *root = NULL;
    marey_error err;
    memset(&err, 0, sizeof err);
    marey_result r = mareyi_json_parse((const char *)data, size, &o, &root, &err);
    if (r != MAREY_OK) {
        if (root || err.result != r || err.byte_offset > size || err.line == 0 || err.column == 0)
            abort();
        return 0;
    }
    round_trip(root, false);
    round_trip(root, true);
    mareyi_json_free(root);
    return 0;
}
