/* A 3 × 5 bitmap font of the viewer's own (capitals, digits and the punctuation of its
 * status line and help; small letters are drawn as capitals), turned into runs of lit
 * pixels: each run is one thick line of the renderer's overlay pass, so a line of text
 * costs a few dozen quads. */
#include "viewer_internal.h"

#include <ctype.h>
#include <string.h>

/* Bit r·3 + c is the pixel of row r (top first) and column c (left first). */
typedef struct glyph {
    char c;
    uint16_t bits;
} glyph;

static const glyph glyphs[] = {
    {'!', 0x2092}, /* .#. .#. .#. ... .#. */
    {'#', 0x5f7d}, /* #.# ### #.# ### #.# */
    {'%', 0x52a5}, /* #.# ..# .#. #.. #.# */
    {'\'', 0x0012}, /* .#. .#. ... ... ... */
    {'(', 0x224a}, /* .#. #.. #.. #.. .#. */
    {')', 0x2922}, /* .#. ..# ..# ..# .#. */
    {'*', 0x0aa8}, /* ... #.# .#. #.# ... */
    {'+', 0x05d0}, /* ... .#. ### .#. ... */
    {',', 0x1400}, /* ... ... ... .#. #.. */
    {'-', 0x01c0}, /* ... ... ### ... ... */
    {'.', 0x2000}, /* ... ... ... ... .#. */
    {'/', 0x12a4}, /* ..# ..# .#. #.. #.. */
    {'0', 0x7b6f}, /* ### #.# #.# #.# ### */
    {'1', 0x749a}, /* .#. ##. .#. .#. ### */
    {'2', 0x72a3}, /* ##. ..# .#. #.. ### */
    {'3', 0x38a3}, /* ##. ..# .#. ..# ##. */
    {'4', 0x49ed}, /* #.# #.# ### ..# ..# */
    {'5', 0x38cf}, /* ### #.. ##. ..# ##. */
    {'6', 0x7bce}, /* .## #.. ### #.# ### */
    {'7', 0x24a7}, /* ### ..# .#. .#. .#. */
    {'8', 0x7bef}, /* ### #.# ### #.# ### */
    {'9', 0x39ef}, /* ### #.# ### ..# ##. */
    {':', 0x0410}, /* ... .#. ... .#. ... */
    {'<', 0x4454}, /* ..# .#. #.. .#. ..# */
    {'=', 0x0e38}, /* ... ### ... ### ... */
    {'>', 0x1511}, /* #.. .#. ..# .#. #.. */
    {'?', 0x20a3}, /* ##. ..# .#. ... .#. */
    {'A', 0x5bea}, /* .#. #.# ### #.# #.# */
    {'B', 0x3aeb}, /* ##. #.# ##. #.# ##. */
    {'C', 0x624e}, /* .## #.. #.. #.. .## */
    {'D', 0x3b6b}, /* ##. #.# #.# #.# ##. */
    {'E', 0x72cf}, /* ### #.. ##. #.. ### */
    {'F', 0x12cf}, /* ### #.. ##. #.. #.. */
    {'G', 0x6b4e}, /* .## #.. #.# #.# .## */
    {'H', 0x5bed}, /* #.# #.# ### #.# #.# */
    {'I', 0x7497}, /* ### .#. .#. .#. ### */
    {'J', 0x2b24}, /* ..# ..# ..# #.# .#. */
    {'K', 0x5aed}, /* #.# #.# ##. #.# #.# */
    {'L', 0x7249}, /* #.. #.. #.. #.. ### */
    {'M', 0x5bfd}, /* #.# ### ### #.# #.# */
    {'N', 0x5b6b}, /* ##. #.# #.# #.# #.# */
    {'O', 0x2b6a}, /* .#. #.# #.# #.# .#. */
    {'P', 0x12eb}, /* ##. #.# ##. #.. #.. */
    {'Q', 0x676a}, /* .#. #.# #.# ##. .## */
    {'R', 0x5aeb}, /* ##. #.# ##. #.# #.# */
    {'S', 0x388e}, /* .## #.. .#. ..# ##. */
    {'T', 0x2497}, /* ### .#. .#. .#. .#. */
    {'U', 0x7b6d}, /* #.# #.# #.# #.# ### */
    {'V', 0x2b6d}, /* #.# #.# #.# #.# .#. */
    {'W', 0x5fed}, /* #.# #.# ### ### #.# */
    {'X', 0x5aad}, /* #.# #.# .#. #.# #.# */
    {'Y', 0x24ad}, /* #.# #.# .#. .#. .#. */
    {'Z', 0x72a7}, /* ### ..# .#. #.. ### */
    {'[', 0x324b}, /* ##. #.. #.. #.. ##. */
    {']', 0x6926}, /* .## ..# ..# ..# .## */
    {'_', 0x7000}, /* ... ... ... ... ### */
    {'|', 0x2492}, /* .#. .#. .#. .#. .#. */
};

static uint16_t glyph_bits(char c)
{
    c = (char)toupper((unsigned char)c);
    for (size_t i = 0; i < sizeof glyphs / sizeof glyphs[0]; i++)
        if (glyphs[i].c == c) return glyphs[i].bits;
    return 0; /* space and anything unknown */
}

float mareyv_text_width(const char *s, float scale)
{
    return (float)strlen(s) * MAREYV_GLYPH_ADVANCE * scale;
}

void mareyv_text(mareyv_lines *out, const char *s, float x, float y, float scale)
{
    /* A run from column c0 to c1 of row r covers [c0, c1 + 1) × [r, r + 1) in glyph pixels:
     * the overlay's lines reach half their width past each end point, so the end points
     * are the centres of the first and last pixels. */
    for (float pen = x; *s; s++, pen += MAREYV_GLYPH_ADVANCE * scale) {
        uint16_t b = glyph_bits(*s);
        for (int r = 0; b && r < 5; r++) {
            for (int c = 0; c < 3; c++) {
                if (!(b >> (r * 3 + c) & 1)) continue;
                int c1 = c;
                while (c1 + 1 < 3 && (b >> (r * 3 + c1 + 1) & 1)) c1++;
                float yy = y + ((float)r + 0.5f) * scale;
                mareyv_lines_add(out, pen + ((float)c + 0.5f) * scale, yy, pen + ((float)c1 + 0.5f) * scale, yy);
                c = c1;
            }
        }
    }
}
