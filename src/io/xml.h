/* marey's XML reader: a strict, streaming (SAX-style) XML 1.0 parser for what URDF needs.
 * Not installed.
 *
 * mareyi_xml_parse reads text[0..size) (not necessarily NUL-terminated; nothing past size
 * is read) once, front to back, and calls options->start for each start tag (and each
 * empty-element tag, followed at once by options->end) and options->end for each end tag.
 * It keeps no tree: only the names of the open elements and the current tag's attributes.
 *
 *   - the text must be UTF-8 (overlong forms, UTF-16 surrogates, code points past U+10FFFF
 *     and U+FFFE / U+FFFF refused) with no control characters but tab, line feed and
 *     carriage return (so no NUL: every name and value handed out is NUL-terminated);
 *     a UTF-8 byte order mark at the start is skipped;
 *   - the XML declaration (<?xml ...?>, only as the very first thing), comments and
 *     processing instructions are skipped; "--" inside a comment is refused, as XML 1.0
 *     says; a declaration anywhere else is refused;
 *   - a DOCTYPE is refused with MAREY_ERROR_UNSUPPORTED: no DTD is read and no entity
 *     declared, so nothing expands (no "billion laughs");
 *   - character data and CDATA sections are checked (references well-formed, no "]]>" in
 *     text) and dropped: URDF keeps everything in attributes;
 *   - attribute values: the five predefined entities (&lt; &gt; &amp; &apos; &quot;) and
 *     character references (&#NN; &#xHH;, which must name a character XML allows) are
 *     decoded, the references to UTF-8; each literal tab, line feed, carriage return and
 *     carriage return + line feed becomes one space (XML 1.0 §3.3.3, CDATA-type
 *     normalisation: no other trimming); '<' and any other entity are refused;
 *   - well-formedness: every end tag matches the open element, exactly one root element,
 *     nothing but comments, processing instructions and white space around it, attribute
 *     names unique within a tag and their values quoted (' or "), white space between
 *     attributes;
 *   - names are ASCII letters, digits, '_', ':', '-', '.' (not a digit, '-' or '.' first)
 *     and any non-ASCII character;
 *   - elements nested deeper than max_depth and tags with more than
 *     MAREYI_XML_MAX_ATTRIBUTES attributes are refused with MAREY_ERROR_LIMIT;
 *   - every byte the parser holds comes from options->allocator and counts against
 *     options->memory_limit (MAREY_ERROR_LIMIT past it, MAREY_ERROR_OUT_OF_MEMORY when
 *     the allocator fails); it holds about the names of the open elements plus the current
 *     tag, whatever the size of the document.
 *
 * Positions: lines are 1-based and counted at line feeds, carriage return + line feed and
 * lone carriage returns; columns are 1-based bytes into the line. A callback gets the
 * position of its tag's '<'. An error fills the caller's marey_error (no global state):
 * its message (without the location), line, column and byte offset, and the file when
 * options->file is set. */
#ifndef MAREYI_XML_H
#define MAREYI_XML_H

#include "internal.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#define MAREYI_XML_MAX_DEPTH_DEFAULT 256u
#define MAREYI_XML_MAX_ATTRIBUTES 1024u

/* A start tag: its name and its attributes as name, value, name, value, ..., NULL (decoded,
 * in document order). Both live until the callback returns. Anything but MAREY_OK stops
 * the parse, which then returns that result and leaves `error` to the callback. */
typedef marey_result (*mareyi_xml_start_fn)(void *user, const char *name, const char **attributes,
                                            uint32_t line, uint32_t column);
typedef marey_result (*mareyi_xml_end_fn)(void *user, const char *name, uint32_t line, uint32_t column);

typedef struct mareyi_xml_options {
    const char *file;                 /* names the input in errors (NULL: none) */
    size_t memory_limit;              /* bytes the parser may hold at once; 0: no limit */
    uint32_t max_depth;               /* element nesting; 0: MAREYI_XML_MAX_DEPTH_DEFAULT */
    const marey_allocator *allocator; /* NULL: the C library's */
    mareyi_xml_start_fn start;        /* NULL: none */
    mareyi_xml_end_fn end;            /* NULL: none */
    void *user;                       /* passed to both */
} mareyi_xml_options;

/* Parses text[0..size). MAREY_OK, MAREY_ERROR_PARSE (not well-formed), MAREY_ERROR_UNSUPPORTED
 * (a DOCTYPE), MAREY_ERROR_LIMIT, MAREY_ERROR_OUT_OF_MEMORY, a callback's result, or
 * MAREY_ERROR_INVALID_ARGUMENT for NULL options or NULL text with a size. */
MAREYI_API marey_result mareyi_xml_parse(const char *text, size_t size, const mareyi_xml_options *options,
                                         marey_error *error);

#endif
