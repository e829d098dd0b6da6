#!/usr/bin/env bash
# `marey sample` against the three.js references of every shared model: node world
# matrices and the world-space (morphed, skinned) vertex positions. Where a model's keys
# are not unit quaternions, matching the normalized-rotations reference is right too.
set -u
marey=$1
shared=$2
here=$(cd "$(dirname "$0")" && pwd)
. "$here/lib.sh"
[ -d "$shared/refs" ] || skip "$shared/refs is absent; this test needs ../shared"
command -v python3 >/dev/null || skip "python3 is needed to compare the JSON"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
failed=0
for ref in "$shared"/refs/*.json; do
  name=$(basename "$ref" .json)
  case "$name" in *.normalized-rotations) continue ;; esac
  model=$(ls "$shared/models/$name/"*.gltf "$shared/models/$name/"*.glb 2>/dev/null | head -n 1)
  [ -n "$model" ] || { echo "no model for $name"; failed=1; continue; }
  times=$(python3 -c "import json,sys; r=json.load(open(sys.argv[1])); print(','.join(repr(f['t']) for f in r['clips'][0]['frames']))" "$ref")
  clip=$(python3 -c "import json,sys; r=json.load(open(sys.argv[1])); c=r['clips']; print('all' if len(c)>1 else ('none' if c[0]['clip'] is None else str(c[0]['clip']['index'])))" "$ref")
  # The references sample each clip at its own times: per clip when there are several.
  ok=0
  for variant in plain normalized; do
    r="$ref"; flag=""
    if [ $variant = normalized ]; then
      r="$shared/refs/$name.normalized-rotations.json"; flag="--normalize-rotations"
      [ -f "$r" ] || continue
    fi
    out="$tmp/$name.$variant.json"
    python3 - "$marey" "$model" "$r" "$out" $flag <<'PY' || continue
import json, subprocess, sys
marey, model, ref, out = sys.argv[1:5]
flags = sys.argv[5:]
r = json.load(open(ref))
clips = []
for c in r["clips"]:
    spec = "none" if c["clip"] is None else str(c["clip"]["index"])
    times = ",".join(repr(f["t"]) for f in c["frames"])
    res = subprocess.run([marey, "sample", model, "--clip", spec, "--times", times,
                          "--influences", "4"] + flags, capture_output=True, text=True)
    if res.returncode != 0:
        sys.stderr.write(res.stderr)
        sys.exit(1)
    clips.extend(json.loads(res.stdout)["clips"])
json.dump({"clips": clips}, open(out, "w"))
PY
    if msg=$(python3 "$here/compare_refs.py" "$out" "$r"); then
      echo "$name ($variant): $msg"; ok=1; break
    else
      echo "$name ($variant) does not match: $msg"
    fi
  done
  [ $ok = 1 ] || failed=1
done
[ $failed = 0 ] && echo "every model matches its reference" || echo "FAIL: some models do not match"
exit $failed
