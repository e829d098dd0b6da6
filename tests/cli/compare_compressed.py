#!/usr/bin/env python3
"""Compares two `marey sample` outputs of one asset, an original and a compressed copy.

usage: compare_compressed.py ORIGINAL.json COMPRESSED.json MATRIX_TOL HAUSDORFF_TOL [LABEL]

Nodes are matched by name (gltfpack and glTF-Transform may reorder or drop nodes; a node
of the original without a namesake in the copy is left out), clips by index, frames by
time. Prints the largest errors and exits 1 when one exceeds its tolerance:
  world matrices: every entry within MATRIX_TOL x max(1, |entry|) for the linear part,
    MATRIX_TOL x size for the translation;
  skinned surfaces: the symmetric Hausdorff distance between the two frames' vertex sets
    (all primitives together: the compressors merge and reorder vertices), within
    HAUSDORFF_TOL x size.
size: the diagonal of the bounding box of the original's vertices over all frames.
A distance is found up to four times its tolerance (a grid of that cell size); beyond,
it is reported as four times the tolerance. Nodes without names are matched by index
when both files have as many nodes.
"""
import json
import sys

def points(frame):
    out = []
    for p in frame.get("primitives", []):
        v = p.get("positions") or []
        out.extend(v[i:i + 3] for i in range(0, len(v), 3))
    return out


def directed(a, b, cell):
    """max over a of the distance to the nearest point of b, looked up in a grid of
    `cell`-sized boxes (the 27 around each point): a point with nothing that near counts
    as `cell` away, which is enough to judge a tolerance below `cell`."""
    if not a or not b:
        return 0.0 if not a and not b else float("inf")
    grid = {}
    for q in b:
        grid.setdefault(tuple(int(x // cell) for x in q), []).append(q)
    worst = 0.0
    for p in a:
        k = tuple(int(x // cell) for x in p)
        best = cell * cell
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for q in grid.get((k[0] + dx, k[1] + dy, k[2] + dz), ()):
                        d = (p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2
                        if d < best:
                            best = d
        worst = max(worst, best)
    return worst ** 0.5


def main():
    orig = json.load(open(sys.argv[1]))
    comp = json.load(open(sys.argv[2]))
    mtol, htol = float(sys.argv[3]), float(sys.argv[4])
    label = sys.argv[5] if len(sys.argv) > 5 else sys.argv[2]
    lo, hi = [float("inf")] * 3, [float("-inf")] * 3
    for clip in orig["clips"]:
        for fr in clip["frames"]:
            for p in points(fr):
                lo = [min(a, b) for a, b in zip(lo, p)]
                hi = [max(a, b) for a, b in zip(hi, p)]
    has_points = lo[0] <= hi[0]
    size = sum((h - l) ** 2 for l, h in zip(lo, hi)) ** 0.5 if has_points else 1.0
    same_count = len(orig["nodes"]) == len(comp["nodes"])
    names_o = {n["index"]: n.get("name") or (f"#{n['index']}" if same_count else None)
               for n in orig["nodes"]}
    index_c = {n.get("name") or (f"#{n['index']}" if same_count else None): n["index"]
               for n in comp["nodes"]}
    index_c.pop(None, None)
    if len(orig["clips"]) != len(comp["clips"]):
        print(f"FAIL: {label}: {len(comp['clips'])} clips, the original has {len(orig['clips'])}")
        return 1
    worst_m, worst_t, worst_h, matched, frames = 0.0, 0.0, 0.0, 0, 0
    for co, cc in zip(orig["clips"], comp["clips"]):
        if len(co["frames"]) != len(cc["frames"]):
            print(f"FAIL: {label}: clip {co['clip']['index']}: {len(cc['frames'])} frames, "
                  f"the original has {len(co['frames'])}")
            return 1
        for fo, fc in zip(co["frames"], cc["frames"]):
            frames += 1
            wc = {n["index"]: n["world"] for n in fc["nodes"]}
            for n in fo["nodes"]:
                name = names_o.get(n["index"])
                if name not in index_c or index_c[name] not in wc:
                    continue
                matched += 1
                a, b = n["world"], wc[index_c[name]]
                for k in range(16):
                    if k in (12, 13, 14):
                        worst_t = max(worst_t, abs(a[k] - b[k]) / size)
                    elif k % 4 != 3:
                        worst_m = max(worst_m, abs(a[k] - b[k]) / max(1.0, abs(a[k])))
            po, pc = points(fo), points(fc)
            cell = 4 * htol * size
            h = max(directed(po, pc, cell), directed(pc, po, cell)) / size
            worst_h = max(worst_h, h)
    print(f"{label}: {frames} frames, {matched} node matrices matched by name, size {size:.4g}: "
          f"matrix linear {worst_m:.3g}, translation {worst_t:.3g} x size (tolerance {mtol:g}); "
          f"Hausdorff {worst_h:.3g} x size (tolerance {htol:g})")
    # Unnamed nodes in files with different node counts (gltfpack drops and merges nodes)
    # cannot be matched: only the surfaces are compared then, if there are any.
    bad = worst_m > mtol or worst_t > mtol or worst_h > htol or (matched == 0 and not has_points)
    if matched == 0:
        print(f"{label}: no node matched by name or index; the surfaces alone are compared")
    if bad:
        print(f"FAIL: {label}: beyond tolerance")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
