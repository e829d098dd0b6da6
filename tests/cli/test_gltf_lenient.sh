#!/usr/bin/env bash
# The command-line tools on glTF files the spec allows and that are easy to refuse by
# mistake (docs/gltf.md, "Lenient where the spec allows"): the seeds that
# tests/io/test_gltf_lenient.c builds, kept in tests/fuzz/corpus/gltf/. A primitive without
# POSITION is reported by marey info, has no positions in marey sample, is written back by
# marey convert (glTF: as it is; OBJ: left out) and is not drawn by marey render.
set -u
marey=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
. "$(dirname "$0")/lib.sh"
corpus="$(cd "$(dirname "$0")/../fuzz/corpus/gltf" && pwd)"
fails=0
bad() { echo "FAIL: $*"; fails=$((fails + 1)); }

nopos="$corpus/lenient_no_position.gltf"
"$marey" info "$nopos" >"$tmp/info.txt" 2>&1 || bad "info: exit $?: $(cat "$tmp/info.txt")"
grep -q "no POSITION" "$tmp/info.txt" || bad "info does not report the primitive without POSITION"
"$marey" info "$nopos" --json >"$tmp/info.json" 2>&1 || bad "info --json: exit $?"
python3 -c 'import json, sys; d = json.load(open(sys.argv[1])); assert d["meshes"][0]["primitives"], d' \
    "$tmp/info.json" || bad "info --json: not the JSON expected"

# sample: primitive 0 (no POSITION) has no positions, primitive 1 has its 3 vertices.
"$marey" sample "$nopos" -o "$tmp/s.json" 2>"$tmp/err" || bad "sample: exit $?: $(cat "$tmp/err")"
python3 - "$tmp/s.json" <<'EOF' || bad "sample: positions not as expected"
import json, sys
f = json.load(open(sys.argv[1]))["clips"][0]["frames"][0]["primitives"]
assert len(f) == 2, f
assert "positions" not in f[0], f[0]
assert len(f[1]["positions"]) == 9, f[1]
EOF

# convert: to glTF it is kept, to OBJ it is left out with a warning.
"$marey" convert "$nopos" "$tmp/out.glb" 2>"$tmp/err" || bad "convert to .glb: exit $?: $(cat "$tmp/err")"
"$marey" info "$tmp/out.glb" 2>&1 | grep -q "no POSITION" || bad "the .glb lost the primitive without POSITION"
"$marey" convert "$nopos" "$tmp/out.obj" 2>"$tmp/err" || bad "convert to .obj: exit $?: $(cat "$tmp/err")"
grep -q "without positions are left out" "$tmp/err" || bad "convert to .obj: no warning: $(cat "$tmp/err")"
[ "$(grep -c '^v ' "$tmp/out.obj")" -eq 3 ] || bad "the OBJ should hold the triangle's 3 vertices"

# The other seeds load and sample.
for f in lenient_buffer_nouri.gltf lenient_buffer0_nouri.gltf lenient_glb_buffer1_nouri.glb \
         lenient_equal_times.gltf lenient_input_zeros_2.gltf lenient_input_sparse.gltf \
         lenient_data_percent.gltf lenient_glb_data_uri.glb lenient_skinned_node_transform.gltf \
         lenient_unknown_extensions.gltf lenient_version_1.gltf; do
    "$marey" sample "$corpus/$f" -o "$tmp/$f.json" 2>"$tmp/err" || bad "sample $f: exit $?: $(cat "$tmp/err")"
done

# render: draws the triangle, skips the other primitive.
"$marey" render "$nopos" --size 64x64 --chrono 1 --quiet -o "$tmp/r.png" 2>"$tmp/err"
rc=$?
if [ $rc -ne 0 ] && no_device "$tmp/err"; then
    skip_part "no EGL/OpenGL ES device: $(cat "$tmp/err")"
elif [ $rc -ne 0 ]; then
    bad "render: exit $rc: $(cat "$tmp/err")"
fi
finish $fails
