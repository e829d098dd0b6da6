/* libFuzzer target for the .mcl loader (marey_mcl_load_memory) and, for inputs that load,
 * the runtime: sampling at a few times, sequential and random, must stay inside the file;
 * then the clip as an asset (marey_mcl_to_asset and _kept).
 *
 * The first byte's low bit asks for the CRC-32 in the header to be recomputed over the
 * rest, so that mutations get past the checksum and reach the checks behind it. */
#include "marey/clip_compress.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static uint32_t crc32(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = c & 1 ? (c >> 1) ^ 0xEDB88320u : c >> 1;
    }
    return c ^ 0xFFFFFFFFu;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0) return 0;
    uint8_t sel = data[0];
    data++;
    size--;
    uint8_t *copy = malloc(size ? size : 1);
    if (!copy) return 0;
    memcpy(copy, data, size);
    if ((sel & 1) && size >= 16) {
        uint32_t c = crc32(copy + 16, size - 16);
        for (int i = 0; i < 4; i++) copy[12 + i] = (uint8_t)(c >> (8 * i));
    }
    marey_mcl *m = NULL;
    marey_error err;
    if (marey_mcl_load_memory(copy, size, NULL, &m, &err) == MAREY_OK) {
        marey_mcl_cursor cur;
        memset(&cur, 0, sizeof cur);
        if (marey_mcl_cursor_init(&cur, m, NULL) == MAREY_OK) {
            marey_transform *pose = malloc((m->joint_count ? m->joint_count : 1) * sizeof *pose);
            if (pose) {
                const float ts[] = {0.0f, 0.01f, 0.5f, 0.25f, 1e9f, -3.0f, m->duration, 0.5f * m->duration};
                for (size_t i = 0; i < sizeof ts / sizeof *ts; i++) {
                    marey_mcl_sample(m, ts[i], MAREY_CLIP_LOOP, &cur, pose, m->joint_count);
                    marey_mcl_sample(m, ts[i], MAREY_CLIP_CLAMP, &cur, pose, m->joint_count);
                }
                free(pose);
            }
            marey_mcl_cursor_free(&cur);
        }
        /* As an asset (what marey info, sample and convert do), every key or the kept
         * ones, within a memory limit that keeps the fuzzer's runs small. */
        marey_load_options lo;
        memset(&lo, 0, sizeof lo);
        lo.memory_limit = (size_t)64 << 20;
        marey_asset *a = NULL;
        if (marey_mcl_to_asset(m, &lo, &a, NULL) == MAREY_OK) marey_asset_free(a);
        else if (a) abort();
        a = NULL;
        if (marey_mcl_to_asset_kept(m, &lo, &a, NULL) == MAREY_OK) marey_asset_free(a);
        else if (a) abort();
        marey_mcl_free(m);
    } else if (m) {
        abort(); /* no clip on failure */
    }
    free(copy);
    return 0;
}
