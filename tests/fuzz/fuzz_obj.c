/* libFuzzer target for the OBJ reader (and, for inputs that load, the writer and a second
 * load of what it wrote).
 *
 * The first byte picks a memory limit (64 KiB to 16 MiB), so the limit paths are
 * exercised too; the rest is the file. Loaded assets are written back (with the
 * loader's position index, as marey deform does) and reloaded: the writer must accept
 * everything the reader produces, and the reader must give back as many vertices and
 * indices, and the same v lines (the order of the split vertices after them may change:
 * triangulation can meet a polygon's corners in another order). */
#include "marey/obj.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0) return 0;
    marey_load_options opt;
    memset(&opt, 0, sizeof opt);
    opt.quiet = true;
    opt.memory_limit = (size_t)64 * 1024 << (data[0] % 9);
    data++;
    size--;
    marey_asset *a = NULL;
    marey_obj_info info;
    marey_error err;
    if (marey_obj_load_memory(data, size, "fuzz.obj", &opt, &a, &info, &err) != MAREY_OK) {
        if (a) abort(); /* no asset on failure */
        char buf[1024];
        marey_error_format(&err, buf, sizeof buf);
        return 0;
    }
    marey_obj_write_options wo;
    memset(&wo, 0, sizeof wo);
    wo.position_index = info.position_index;
    wo.position_count = info.position_count;
    marey_buffer out;
    if (marey_obj_write_memory(a, &wo, &out, &err) != MAREY_OK) abort();
    const char *text = (const char *)out.data;
    size_t tsize = out.size;
    marey_asset *b = NULL;
    marey_obj_info info2;
    opt.memory_limit = 0;
    if (marey_obj_load_memory(text, tsize, "rewritten.obj", &opt, &b, &info2, &err) != MAREY_OK)
        abort(); /* what the writer writes, the reader reads */
    if (b->mesh_count != a->mesh_count || info2.position_count != info.position_count) abort();
    if (a->mesh_count) {
        const marey_primitive *p = &a->meshes[0].primitives[0], *q = &b->meshes[0].primitives[0];
        if (p->vertex_count != q->vertex_count || p->index_count != q->index_count) abort();
        /* The first position_count vertices are the v lines, in order, in both. */
        if (memcmp(p->positions, q->positions, (size_t)info.position_count * 3 * sizeof(float)))
            abort();
    }
    marey_asset_free(b);
    marey_buffer_free(&out);
    marey_asset_free(a);
    return 0;
}
