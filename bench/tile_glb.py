#!/usr/bin/env python3
"""Makes a larger GLB from a skinned one, for load-time benchmarks: every primitive is
repeated COPIES times in its mesh (the same skin and material), each copy with its own
accessors and bufferViews, so an uncompressed copy holds COPIES times the vertex data and
a compressor (Draco, meshopt) compresses every copy on its own.

usage: tile_glb.py IN.glb OUT.glb COPIES

Five copies of the Khronos CesiumMan (3273 vertices) give 16365 vertices, about the size
of three.js's Xbot (its two skinned meshes hold some 14000 vertices together).
"""
import copy
import json
import struct
import sys


def main():
    src, dst, copies = sys.argv[1], sys.argv[2], int(sys.argv[3])
    d = open(src, "rb").read()
    n = struct.unpack("<I", d[12:16])[0]
    j = json.loads(d[20:20 + n])
    blen = struct.unpack("<I", d[20 + n:24 + n])[0]
    bin_ = bytearray(d[28 + n:28 + n + blen])
    views, accessors = j["bufferViews"], j["accessors"]

    def copy_view(vi, memo):
        if vi not in memo:
            v = copy.deepcopy(views[vi])
            bin_.extend(b"\0" * (-len(bin_) % 16))
            start = len(bin_)
            off = v.get("byteOffset", 0)
            bin_.extend(bin_[off:off + v["byteLength"]])
            v["byteOffset"] = start
            views.append(v)
            memo[vi] = len(views) - 1
        return memo[vi]

    def copy_accessor(ai, memo):
        a = copy.deepcopy(accessors[ai])
        if "bufferView" in a:
            a["bufferView"] = copy_view(a["bufferView"], memo)
        accessors.append(a)
        return len(accessors) - 1

    for mesh in j["meshes"]:
        originals = list(mesh["primitives"])
        for _ in range(copies - 1):
            for p in originals:
                memo = {}
                q = copy.deepcopy(p)
                q["attributes"] = {k: copy_accessor(v, memo) for k, v in p["attributes"].items()}
                if "indices" in p:
                    q["indices"] = copy_accessor(p["indices"], memo)
                if "targets" in p:
                    q["targets"] = [{k: copy_accessor(v, memo) for k, v in t.items()} for t in p["targets"]]
                mesh["primitives"].append(q)
    bin_.extend(b"\0" * (-len(bin_) % 4))
    j["buffers"][0]["byteLength"] = len(bin_)
    text = json.dumps(j, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    out = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + 8 + len(bin_))
    out += struct.pack("<II", len(text), 0x4E4F534A) + text
    out += struct.pack("<II", len(bin_), 0x004E4942) + bytes(bin_)
    open(dst, "wb").write(out)


if __name__ == "__main__":
    main()
