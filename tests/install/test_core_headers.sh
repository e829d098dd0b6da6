#!/usr/bin/env bash
# Every function a core header declares is defined in libmarey-core.a, so a program that
# includes only core headers links with marey-core alone (marey/formats.h, gltf.h, ... are
# the io tier's). Arguments: the build folder.
set -eu
build=$1
src=$(cd "$(dirname "$0")/../.." && pwd)
core_headers="core math curve path skeleton clip_runtime clip_compress kinematics asset player
  morph skin pose weights implicit deform rig"
defined=$(nm --defined-only "$build/libmarey-core.a" | awk '$2 == "T" {print $3}' | sort -u)
missing=0
for h in $core_headers; do
  for f in $(tr '\n' ' ' <"$src/include/marey/$h.h" | grep -oE 'MAREY_API[^;(]*\bmarey_[a-z0-9_]+ *\(' |
             sed -E 's/.*\b(marey_[a-z0-9_]+) *\($/\1/'); do
    if ! grep -qx "$f" <<<"$defined"; then
      echo "core header marey/$h.h declares $f, which libmarey-core.a does not define"
      missing=$((missing + 1))
    fi
  done
done
[ "$missing" -eq 0 ] || exit 1
echo "every function of the core headers is in libmarey-core.a"
