/* marey's XML reader (src/io/xml.h), against XML 1.0: the callbacks and their positions,
 * the predefined entities and character references (decoded to UTF-8), attribute-value
 * normalisation (§3.3.3), what is skipped (declaration, comments, processing instructions,
 * text, CDATA), every well-formedness rule xml.h names refused with its line and column,
 * a DOCTYPE refused, the depth, attribute and memory limits, a callback that stops the
 * parse, and a failing allocator at every allocation. */
#include "test_common.h"

#include "alloc_sweep.h"
#include "xml.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The callbacks as text: "S name k=v k=v @line:col;" and "E name @line:col;". */
typedef struct trace {
    char log[4096];
    size_t len;
    int stop_at;  /* start callback number (1-based) that returns INVALID_DATA; 0: none */
    int starts;
} trace;

static void add(trace *t, const char *fmt, ...) MAREYI_PRINTF(2, 3);
static void add(trace *t, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(t->log + t->len, sizeof t->log - t->len, fmt, ap);
    va_end(ap);
    if (n > 0) t->len += (size_t)n;
    if (t->len >= sizeof t->log) t->len = sizeof t->log - 1;
}

static marey_result on_start(void *user, const char *name, const char **atts, uint32_t line, uint32_t column)
{
    trace *t = (trace *)user;
    if (++t->starts == t->stop_at) return MAREY_ERROR_INVALID_DATA;
    add(t, "S %s", name);
    for (int i = 0; atts[i]; i += 2) add(t, " %s=%s", atts[i], atts[i + 1]);
    add(t, " @%u:%u;", line, column);
    return MAREY_OK;
}

static marey_result on_end(void *user, const char *name, uint32_t line, uint32_t column)
{
    add((trace *)user, "E %s @%u:%u;", name, line, column);
    return MAREY_OK;
}

static marey_result parse(const char *text, size_t size, uint32_t max_depth, size_t memory_limit, trace *t,
                          marey_error *e)
{
    mareyi_xml_options o = {0};
    o.file = "t.xml";
    o.max_depth = max_depth;
    o.memory_limit = memory_limit;
    o.start = on_start;
    o.end = on_end;
    o.user = t;
    memset(e, 0, sizeof *e);
    return mareyi_xml_parse(text, size, &o, e);
}

static void ok_n(const char *text, size_t size, const char *want)
{
    trace t = {0};
    marey_error e;
    marey_result r = parse(text, size, 0, 0, &t, &e);
    if (r != MAREY_OK) fail_msg("'%.*s' refused: %s (%u:%u)", (int)size, text, e.message, e.line, e.column);
    if (strcmp(t.log, want)) fail_msg("'%.*s' gave\n  %s\nnot\n  %s", (int)size, text, t.log, want);
}
static void ok(const char *text, const char *want) { ok_n(text, strlen(text), want); }

/* Refused with `want` at line:column with a message containing `needle`. */
static void bad_n(const char *text, size_t size, marey_result want, uint32_t line, uint32_t column,
                  const char *needle)
{
    trace t = {0};
    marey_error e;
    marey_result r = parse(text, size, 0, 0, &t, &e);
    if (r != want || e.result != want || e.line != line || e.column != column || !strstr(e.message, needle))
        fail_msg("'%.*s': %s at %u:%u '%s', not %s at %u:%u '%s'", (int)size, text, marey_result_string(r), e.line,
                 e.column, e.message, marey_result_string(want), line, column, needle);
    assert_string_equal(e.file, "t.xml");
}
static void bad(const char *text, marey_result want, uint32_t line, uint32_t column, const char *needle)
{
    bad_n(text, strlen(text), want, line, column, needle);
}

static void test_well_formed(void **state)
{
    (void)state;
    ok("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<r a=\"1\" b='2'>\n  <c/>\n</r>\n",
       "S r a=1 b=2 @2:1;S c @3:3;E c @3:3;E r @4:1;");
    /* Skipped: comments, processing instructions, text, CDATA, white space around the root. */
    ok("<!-- c - > -->\n<?pi data?>\n<r><!--x--><?p?>text &amp; &#65;<![CDATA[<x>&bad;]]><s  x = \"y\" ></s >\n</r>"
       "<!-- after --> \n",
       "S r @3:1;S s x=y @3:53;E s @3:66;E r @4:1;");
    /* A byte order mark, and a declaration in single quotes. */
    ok("\xEF\xBB\xBF<?xml version='1.0'?><r/>", "S r @1:25;E r @1:25;");
    /* Names: ':', '_', '-', '.', digits after the first, non-ASCII. */
    ok("<_a:b-c.d1 x:y='1'/>", "S _a:b-c.d1 x:y=1 @1:1;E _a:b-c.d1 @1:1;");
    ok("<r\xC3\xA9/>", "S r\xC3\xA9 @1:1;E r\xC3\xA9 @1:1;");
    /* Only text[0..size) is read. */
    ok_n("<r/>junk", 4, "S r @1:1;E r @1:1;");
    /* Line ends: LF, CR LF and a lone CR each start a line; columns count bytes. */
    ok("<r>\r\n<a/>\r<b/>\n  <c/></r>", "S r @1:1;S a @2:1;E a @2:1;S b @3:1;E b @3:1;S c @4:3;E c @4:3;E r @4:7;");
}

static void test_references(void **state)
{
    (void)state;
    /* The five predefined entities, decimal and hex references, to 1-4 UTF-8 bytes. */
    ok("<r v=\"&lt;&gt;&amp;&apos;&quot;&#65;&#x42;&#xe9;&#x20AC;&#x1F600;&#1114111;\"/>",
       "S r v=<>&'\"AB\xC3\xA9\xE2\x82\xAC\xF0\x9F\x98\x80\xF4\x8F\xBF\xBF @1:1;E r @1:1;");
    /* The other quote inside a value is plain. */
    ok("<r a='say \"hi\"' b=\"it's\"/>", "S r a=say \"hi\" b=it's @1:1;E r @1:1;");
    /* Normalisation: tab, LF, CR LF, CR each become one space; references to them do not;
     * nothing is trimmed. */
    ok("<r v=\" a\tb\nc\r\nd\re&#10;f&#9;&#13; \"/>", "S r v= a b c d e\nf\t\r  @1:1;E r @1:1;");
    /* '>' is allowed in a value. */
    ok("<r v='a>b'/>", "S r v=a>b @1:1;E r @1:1;");
    bad("<r v='&foo;'/>", MAREY_ERROR_PARSE, 1, 7, "undefined entity &foo;");
    bad("<r v='&amp'/>", MAREY_ERROR_PARSE, 1, 7, "starts a reference");
    bad("<r v='& '/>", MAREY_ERROR_PARSE, 1, 7, "starts a reference");
    bad("<r v='&#;'/>", MAREY_ERROR_PARSE, 1, 7, "&#DIGITS;");
    bad("<r v='&#x;'/>", MAREY_ERROR_PARSE, 1, 7, "&#DIGITS;");
    bad("<r v='&#12a;'/>", MAREY_ERROR_PARSE, 1, 7, "&#DIGITS;");
    bad("<r v='&#0;'/>", MAREY_ERROR_PARSE, 1, 7, "names no character");
    bad("<r v='&#x1F;'/>", MAREY_ERROR_PARSE, 1, 7, "names no character");
    bad("<r v='&#xD800;'/>", MAREY_ERROR_PARSE, 1, 7, "names no character");
    bad("<r v='&#xFFFE;'/>", MAREY_ERROR_PARSE, 1, 7, "names no character");
    bad("<r v='&#x110000;'/>", MAREY_ERROR_PARSE, 1, 7, "names no character");
    bad("<r v='&#99999999999999999999;'/>", MAREY_ERROR_PARSE, 1, 7, "names no character");
    /* References in text are checked too, though text is dropped. */
    bad("<r>\n a &nbsp; b</r>", MAREY_ERROR_PARSE, 2, 4, "undefined entity &nbsp;");
}

static void test_ill_formed(void **state)
{
    (void)state;
    bad("", MAREY_ERROR_PARSE, 1, 1, "no root element");
    bad("  <!-- only -->\n", MAREY_ERROR_PARSE, 2, 1, "no root element");
    bad("<r>\n<a>", MAREY_ERROR_PARSE, 2, 4, "ends with <a> open");
    bad("<r>\n <a></b></r>", MAREY_ERROR_PARSE, 2, 5, "mismatched tag: </b> where <a> is open");
    bad("<r/>\n<s/>", MAREY_ERROR_PARSE, 2, 1, "second root element");
    bad("</r>", MAREY_ERROR_PARSE, 1, 1, "no element open");
    bad("x<r/>", MAREY_ERROR_PARSE, 1, 1, "text outside the root");
    bad("<r/>\n x", MAREY_ERROR_PARSE, 2, 2, "text outside the root");
    bad("<r a='1' a='2'/>", MAREY_ERROR_PARSE, 1, 10, "attribute a is given twice");
    bad("<r a=1/>", MAREY_ERROR_PARSE, 1, 6, "must be quoted");
    bad("<r a/>", MAREY_ERROR_PARSE, 1, 5, "expected '='");
    bad("<r a='1'b='2'/>", MAREY_ERROR_PARSE, 1, 9, "white space is needed");
    bad("<r a='<'/>", MAREY_ERROR_PARSE, 1, 7, "'<' in the value of attribute a");
    bad("<r a='1\n", MAREY_ERROR_PARSE, 1, 6, "is not closed");
    bad("<r a='1'", MAREY_ERROR_PARSE, 1, 1, "the tag <r is not closed");
    bad("<r a='1' <s/>", MAREY_ERROR_PARSE, 1, 10, "expected an attribute, '>' or '/>'");
    bad("<r / >", MAREY_ERROR_PARSE, 1, 4, "expected '/>'");
    bad("<1/>", MAREY_ERROR_PARSE, 1, 2, "expected an element name");
    bad("< r/>", MAREY_ERROR_PARSE, 1, 2, "expected an element name");
    bad("<r></ r>", MAREY_ERROR_PARSE, 1, 6, "expected an element name after '</'");
    bad("<r></r", MAREY_ERROR_PARSE, 1, 4, "the end tag </r is not closed");
    bad("<r><!-- a -- b --></r>", MAREY_ERROR_PARSE, 1, 11, "'--' inside a comment");
    bad("<r><!-- a --->", MAREY_ERROR_PARSE, 1, 11, "'--' inside a comment");
    bad("<r>\n<!-- a </r>", MAREY_ERROR_PARSE, 2, 1, "comment is not closed");
    bad("<r><?pi x</r>", MAREY_ERROR_PARSE, 1, 4, "'<?pi' is not closed");
    bad("<r><? x?></r>", MAREY_ERROR_PARSE, 1, 4, "needs a target name");
    bad("<r><?pi\x01?></r>", MAREY_ERROR_PARSE, 1, 8, "control character 0x01");
    bad("<r/><?xml version='1.0'?>", MAREY_ERROR_PARSE, 1, 5, "may only come first");
    bad("\n<?xml version='1.0'?><r/>", MAREY_ERROR_PARSE, 2, 1, "may only come first");
    bad("<?XML version='1.0'?><r/>", MAREY_ERROR_PARSE, 1, 1, "may only come first");
    bad("<?xml encoding='UTF-8'?><r/>", MAREY_ERROR_PARSE, 1, 7, "must start with version=");
    bad("<r>]]></r>", MAREY_ERROR_PARSE, 1, 4, "']]>' is not allowed");
    bad("<r><![CDATA[x</r>", MAREY_ERROR_PARSE, 1, 4, "CDATA section is not closed");
    bad("<![CDATA[x]]><r/>", MAREY_ERROR_PARSE, 1, 1, "CDATA section outside");
    bad("<r><!ELEMENT r ANY></r>", MAREY_ERROR_PARSE, 1, 4, "'<!' starts only");
    /* Characters: control characters (NUL included), malformed UTF-8, U+FFFF. */
    bad_n("<r>\0</r>", 8, MAREY_ERROR_PARSE, 1, 4, "control character 0x00");
    bad("<r>\n\x1B</r>", MAREY_ERROR_PARSE, 2, 1, "control character 0x1B");
    bad("<r a='\xC0\x80'/>", MAREY_ERROR_PARSE, 1, 7, "invalid UTF-8");     /* overlong */
    bad("<r a='\xE0\x80\x80'/>", MAREY_ERROR_PARSE, 1, 7, "invalid UTF-8"); /* overlong */
    bad("<r a='\xED\xA0\x80'/>", MAREY_ERROR_PARSE, 1, 7, "invalid UTF-8"); /* a surrogate */
    bad("<r a='\xF4\x90\x80\x80'/>", MAREY_ERROR_PARSE, 1, 7, "invalid UTF-8"); /* past U+10FFFF */
    bad("<r a='\x80'/>", MAREY_ERROR_PARSE, 1, 7, "invalid UTF-8");
    bad("<r a='\xC3'/>", MAREY_ERROR_PARSE, 1, 7, "invalid UTF-8");
    bad("<r a='\xEF\xBF\xBF'/>", MAREY_ERROR_PARSE, 1, 7, "U+FFFF");
}

static void test_doctype(void **state)
{
    (void)state;
    bad("<?xml version=\"1.0\"?>\n<!DOCTYPE r [<!ENTITY a \"b\">]>\n<r v=\"&a;\"/>", MAREY_ERROR_UNSUPPORTED, 2, 1,
        "DOCTYPE is not supported");
    /* The "billion laughs": refused at the DOCTYPE, before any entity could be declared. */
    bad("<!DOCTYPE lolz [\n <!ENTITY lol \"lol\">\n <!ENTITY lol2 \"&lol;&lol;&lol;&lol;&lol;&lol;&lol;&lol;\">\n"
        " <!ENTITY lol3 \"&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;&lol2;\">\n]>\n<lolz>&lol3;</lolz>",
        MAREY_ERROR_UNSUPPORTED, 1, 1, "DOCTYPE");
    bad("<r><!DOCTYPE r></r>", MAREY_ERROR_UNSUPPORTED, 1, 4, "DOCTYPE");
}

static void test_limits(void **state)
{
    (void)state;
    trace t = {0};
    marey_error e;
    const char *nest = "<a><b><c><d/></c></b></a>";
    assert_int_equal(parse(nest, strlen(nest), 4, 0, &t, &e), MAREY_OK);
    memset(&t, 0, sizeof t);
    assert_int_equal(parse(nest, strlen(nest), 3, 0, &t, &e), MAREY_ERROR_LIMIT);
    assert_int_equal(e.line, 1);
    assert_int_equal(e.column, 10);
    assert_non_null(strstr(e.message, "deeper than 3"));
    /* The default depth limit (256) holds 256 levels and refuses 257. */
    char deep[257 * 8 + 1];
    for (int levels = 256; levels <= 257; levels++) {
        size_t n = 0;
        for (int i = 0; i < levels; i++) n += (size_t)sprintf(deep + n, "<a>");
        for (int i = 0; i < levels; i++) n += (size_t)sprintf(deep + n, "</a>");
        trace d = {0};
        mareyi_xml_options o = {0};
        o.user = &d;
        memset(&e, 0, sizeof e);
        assert_int_equal(mareyi_xml_parse(deep, n, &o, &e), levels == 256 ? MAREY_OK : MAREY_ERROR_LIMIT);
    }
    /* MAREYI_XML_MAX_ATTRIBUTES attributes, and one more. */
    size_t cap = 16 * (MAREYI_XML_MAX_ATTRIBUTES + 2);
    char *many = (char *)malloc(cap);
    assert_non_null(many);
    for (unsigned extra = 0; extra <= 1; extra++) {
        size_t n = (size_t)sprintf(many, "<r");
        for (unsigned i = 0; i < MAREYI_XML_MAX_ATTRIBUTES + extra; i++) n += (size_t)sprintf(many + n, " a%u='1'", i);
        n += (size_t)sprintf(many + n, "/>");
        mareyi_xml_options o = {0};
        memset(&e, 0, sizeof e);
        assert_int_equal(mareyi_xml_parse(many, n, &o, &e), extra ? MAREY_ERROR_LIMIT : MAREY_OK);
    }
    free(many);
    /* The memory limit: a 2000-byte value does not fit in 1000 bytes of scratch. */
    char big[2100];
    memcpy(big, "<r v='", 6);
    memset(big + 6, 'x', 2000);
    memcpy(big + 2006, "'/>", 4);
    memset(&t, 0, sizeof t);
    assert_int_equal(parse(big, strlen(big), 0, 1000, &t, &e), MAREY_ERROR_LIMIT);
    assert_non_null(strstr(e.message, "memory limit (1000 bytes)"));
    memset(&t, 0, sizeof t);
    assert_int_equal(parse(big, strlen(big), 0, 8192, &t, &e), MAREY_OK);
}

static void test_callbacks_and_arguments(void **state)
{
    (void)state;
    /* A callback's result stops the parse at once and is returned; error is the callback's. */
    trace t = {0};
    t.stop_at = 2;
    marey_error e;
    const char *doc = "<r><a/><b/></r>";
    assert_int_equal(parse(doc, strlen(doc), 0, 0, &t, &e), MAREY_ERROR_INVALID_DATA);
    assert_string_equal(t.log, "S r @1:1;");
    assert_int_equal(e.result, MAREY_OK);
    /* No callbacks at all is fine. */
    mareyi_xml_options o = {0};
    assert_int_equal(mareyi_xml_parse(doc, strlen(doc), &o, &e), MAREY_OK);
    assert_int_equal(mareyi_xml_parse(doc, strlen(doc), NULL, &e), MAREY_ERROR_INVALID_ARGUMENT);
    assert_int_equal(mareyi_xml_parse(NULL, 3, &o, &e), MAREY_ERROR_INVALID_ARGUMENT);
    memset(&e, 0, sizeof e);
    assert_int_equal(mareyi_xml_parse(NULL, 0, &o, &e), MAREY_ERROR_PARSE);
    assert_non_null(strstr(e.message, "no root element"));
    assert_int_equal(mareyi_xml_parse(doc, strlen(doc), &o, NULL), MAREY_OK);
    assert_int_equal(mareyi_xml_parse("<r>", 3, &o, NULL), MAREY_ERROR_PARSE);
    /* The byte offset of an error. */
    memset(&t, 0, sizeof t);
    assert_int_equal(parse("<r>\n</s>", 8, 0, 0, &t, &e), MAREY_ERROR_PARSE);
    assert_int_equal(e.byte_offset, 4);
}

static const char sweep_doc[] =
    "<?xml version=\"1.0\"?>\n<robot name=\"arm\">\n"
    "  <link name=\"base\"><visual><geometry><box size=\"1 2 3\"/></geometry></visual></link>\n"
    "  <joint name=\"j\" type=\"revolute\"><parent link=\"base\"/><child link=\"tip\"/>"
    "<limit lower=\"-1\" upper=\"1\" effort=\"&#49;0\" velocity=\"2\"/></joint>\n"
    "  <link name=\"tip_with_a_long_name_that_makes_the_name_stack_grow_past_its_first_block_of_bytes\"/>\n"
    "</robot>\n";

static marey_result sweep_once(void *user, const marey_allocator *al, marey_error *err)
{
    (void)user;
    trace t = {0};
    mareyi_xml_options o = {0};
    o.allocator = al;
    o.start = on_start;
    o.end = on_end;
    o.user = &t;
    return mareyi_xml_parse(sweep_doc, sizeof sweep_doc - 1, &o, err);
}

static void test_allocation_failures(void **state)
{
    (void)state;
    assert_true(marey_test_alloc_sweep("XML parse", sweep_once, NULL, NULL) >= 5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_well_formed),
        cmocka_unit_test(test_references),
        cmocka_unit_test(test_ill_formed),
        cmocka_unit_test(test_doctype),
        cmocka_unit_test(test_limits),
        cmocka_unit_test(test_callbacks_and_arguments),
        cmocka_unit_test(test_allocation_failures),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
