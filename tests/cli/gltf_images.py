#!/usr/bin/env python3
"""Prints one line per image of a .glb or .gltf: index, MIME type, byte count and SHA-256 of
the encoded bytes, wherever the file keeps them (a bufferView of the GLB BIN chunk or of a
data: / external buffer, or a data: / file URI). Written from the glTF 2.0 spec alone, so
that the CLI tests compare what marey writes with an independent reading.
usage: gltf_images.py FILE"""
import base64
import hashlib
import json
import os
import struct
import sys
import urllib.parse


def data_uri(uri):
    head, _, data = uri.partition(",")
    if head.endswith(";base64"):
        return base64.b64decode(data, validate=True)
    return urllib.parse.unquote_to_bytes(data)


def main(path):
    raw = open(path, "rb").read()
    bin_chunk = None
    if raw[:4] == b"glTF":
        jlen, jtype = struct.unpack_from("<II", raw, 12)
        assert jtype == 0x4E4F534A, "first chunk is not JSON"
        doc = json.loads(raw[20:20 + jlen])
        at = 20 + jlen
        if at < len(raw):
            blen, btype = struct.unpack_from("<II", raw, at)
            assert btype == 0x004E4942, "second chunk is not BIN"
            bin_chunk = raw[at + 8:at + 8 + blen]
    else:
        doc = json.loads(raw)
    base = os.path.dirname(path)

    def buffer(i):
        b = doc["buffers"][i]
        if "uri" not in b:
            return bin_chunk
        if b["uri"].startswith("data:"):
            return data_uri(b["uri"])
        return open(os.path.join(base, urllib.parse.unquote(b["uri"])), "rb").read()

    for i, img in enumerate(doc.get("images", [])):
        if "bufferView" in img:
            v = doc["bufferViews"][img["bufferView"]]
            off = v.get("byteOffset", 0)
            data = buffer(v["buffer"])[off:off + v["byteLength"]]
        elif img.get("uri", "").startswith("data:"):
            data = data_uri(img["uri"])
        else:
            data = open(os.path.join(base, urllib.parse.unquote(img["uri"])), "rb").read()
        print(i, img.get("mimeType", "-"), len(data), hashlib.sha256(data).hexdigest())


if __name__ == "__main__":
    main(sys.argv[1])
