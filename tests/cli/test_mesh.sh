#!/usr/bin/env bash
# marey mesh: the bar, the cylinder and the body as OBJ and glTF; their sizes, closedness
# and orientation (each triangle edge shared with exactly one triangle that runs it the
# other way, and a positive volume, the divergence theorem's sum of signed tetrahedra);
# the body fitted to a skeleton rigs to it; exit codes and messages; nothing written on
# failure. Usage: test_mesh.sh /path/to/marey [shared-dir]
set -u
MAREY=${1:?usage: test_mesh.sh /path/to/marey [shared-dir]}
SHARED=${2:-}
dir=$(mktemp -d "${TMPDIR:-/tmp}/marey-mesh-XXXXXX")
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
. "$(dirname "$0")/lib.sh"

# "VERTICES TRIANGLES OPEN_EDGES VOLUME" of an OBJ: OPEN_EDGES counts directed edges
# without their reverse or used twice (0 for a closed, consistently wound surface).
obj_stats() {
    awk '
        $1 == "v" { n++; x[n] = $2; y[n] = $3; z[n] = $4 }
        $1 == "f" {
            t++
            for (k = 2; k <= 4; k++) { split($k, c, "/"); i[k - 1] = c[1] }
            for (k = 1; k <= 3; k++) e[i[k] " " i[k % 3 + 1]]++
            a = i[1]; b = i[2]; d = i[3]
            vol += (x[a] * (y[b] * z[d] - z[b] * y[d]) - y[a] * (x[b] * z[d] - z[b] * x[d]) + \
                    z[a] * (x[b] * y[d] - y[b] * x[d])) / 6
        }
        END {
            for (k in e) { split(k, p, " "); if (e[k] != 1 || e[p[2] " " p[1]] != 1) open++ }
            printf "%d %d %d %.6f\n", n, t, open + 0, vol
        }' "$1"
}
# Positions shared by two vertices: none in the cylinder and the bodies, whose pieces must
# not be sewn together when marey rig welds coincident vertices.
dups() { awk '$1 == "v" { c[$2 " " $3 " " $4]++ } END { for (k in c) if (c[k] > 1) n++; print n + 0 }' "$1"; }
near() { awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; exit !(d <= t && -d <= t) }'; }

# 1. the cylinder: 21 rings of 12 and two cap centres, closed; its volume is that of the
# prism on a regular 12-gon, (12/2) r² sin(2π/12) · 2 = 0.375 (to the 6 digits printed).
"$MAREY" mesh cylinder -o "$dir/cyl.obj" || fail "mesh cylinder exited $?"
read -r v t open vol <<<"$(obj_stats "$dir/cyl.obj")"
[ "$v $t $open" = "254 504 0" ] || fail "cylinder: $v vertices, $t triangles, $open open edges"
near "$vol" 0.375 1e-5 || fail "cylinder volume $vol, not 0.375"
"$MAREY" mesh cylinder --length 3 --radius 0.5 --rings 5 --segments 6 -o "$dir/c2.obj" || fail "cylinder options"
read -r v t open vol <<<"$(obj_stats "$dir/c2.obj")"
# hexagonal prism: (6/2) 0.25 sin(60°) · 3
[ "$v $t $open" = "32 60 0" ] && near "$vol" 1.948557 1e-5 || fail "small cylinder: $v $t $open $vol"

# 2. the bar: 0.4 × 0.4 × 2 (volume 0.32), 2·(2·16)·2 + 2·(2·2) = 136 quads of their own
# four vertices; the quads are not welded, so only the orientation (volume) is checked.
"$MAREY" mesh bar -o "$dir/bar.obj" || fail "mesh bar exited $?"
read -r v t open vol <<<"$(obj_stats "$dir/bar.obj")"
[ "$v $t" = "544 272" ] || fail "bar: $v vertices, $t triangles"
near "$vol" 0.32 1e-5 || fail "bar volume $vol, not 0.32"
json=$("$MAREY" mesh bar --length 1 --width 0.2 --divisions 1 -o "$dir/b2.glb" --json) || fail "bar as glb"
case "$json" in *'"vertices":24,"triangles":12,"min":[-0.100000001,0,-0.100000001],"max":[0.100000001,1,0.100000001]}'*) ;;
*) fail "bar --json: $json" ;; esac
"$MAREY" info "$dir/b2.glb" | grep -q "24 vertices" || fail "the bar's glb does not load back"

# 3. the built-in body: closed pieces, 1.8 tall (the head's sphere touches 1.8), or --height
json=$("$MAREY" mesh body -o "$dir/body.obj" --json) || fail "mesh body exited $?"
read -r v t open vol <<<"$(obj_stats "$dir/body.obj")"
[ "$open" = 0 ] || fail "body: $open open edges"
[ "$(dups "$dir/body.obj")" = 0 ] || fail "body: $(dups "$dir/body.obj") positions shared by two vertices"
[ "$(dups "$dir/cyl.obj")" = 0 ] || fail "cylinder: positions shared by two vertices"
awk -v v="$vol" 'BEGIN { exit !(v > 0.02 && v < 0.2) }' || fail "body volume $vol m³ (a person is about 0.07)"
case "$json" in *'"max":[0.907'*',1.79999'*) ;; *) fail "body --json: $json" ;; esac
json=$("$MAREY" mesh body --height 2 -o "$dir/body2.gltf" --json) || fail "body --height"
case "$json" in *',1.99999'*|*',2,'*|*',2.0000'*) ;; *) fail "body --height 2: $json" ;; esac

# 4. a body fitted to the CMU walk rigs to that skeleton, every piece closed
if [ -n "$SHARED" ] && [ -f "$SHARED/mocap/cmu_12_01_walk.bvh" ]; then
    walk="$SHARED/mocap/cmu_12_01_walk.bvh"
    "$MAREY" mesh body --skeleton "$walk" -o "$dir/walk_body.obj" || fail "body --skeleton exited $?"
    read -r v t open vol <<<"$(obj_stats "$dir/walk_body.obj")"
    [ "$open" = 0 ] && [ "$v" -gt 1000 ] || fail "walk body: $v vertices, $open open edges"
    # the CMU legs are straight: thigh and shin meet ring to ring, turned half a segment apart
    [ "$(dups "$dir/walk_body.obj")" = 0 ] || fail "walk body: positions shared by two vertices"
    "$MAREY" rig "$dir/walk_body.obj" --skeleton "$walk" -o "$dir/rigged.glb" -q || fail "rig of the body exited $?"
    "$MAREY" info "$dir/rigged.glb" | grep -q "^skins: 1" || fail "the rigged body has no skin"
    "$MAREY" mesh body --skeleton "$walk" --segments 6 -o "$dir/w6.obj" || fail "body --segments"
    read -r v6 t6 open vol <<<"$(obj_stats "$dir/w6.obj")"
    [ "$v6" -lt "$v" ] && [ "$open" = 0 ] || fail "body --segments 6: $v6 vertices (12: $v), $open open"
else
    skip_part "the shared CMU walk is absent: the body was not fitted to a skeleton"
fi

# 5. errors: usage (2) or the skeleton (1, naming it); no output either way
expect() { # CODE PATTERN ARGS...
    local code=$1 pat=$2
    shift 2
    "$MAREY" mesh "$@" >"$dir/out" 2>"$dir/err"
    local rc=$?
    [ "$rc" = "$code" ] || fail "mesh $*: exit $rc, not $code ($(cat "$dir/err"))"
    grep -q -- "$pat" "$dir/err" || fail "mesh $*: message '$(cat "$dir/err")' lacks '$pat'"
    [ ! -e "$dir/x.obj" ] || fail "mesh $*: wrote x.obj"
}
expect 2 "which mesh" -o "$dir/x.obj"
expect 2 "unknown mesh 'cube'" cube -o "$dir/x.obj"
expect 2 "needs -o" bar
expect 2 "unknown output format" bar -o "$dir/x.stl"
expect 2 "not an option of the bar" bar --radius 1 -o "$dir/x.obj"
expect 2 "not an option of the cylinder" cylinder --skeleton a.bvh -o "$dir/x.obj"
expect 2 "--length" bar --length 0 -o "$dir/x.obj"
expect 2 "--rings" cylinder --rings 1 -o "$dir/x.obj"
expect 2 "--segments" cylinder --segments 2 -o "$dir/x.obj"
expect 2 "--divisions" bar --divisions 1,2 -o "$dir/x.obj"
expect 2 "--divisions" bar --divisions 0 -o "$dir/x.obj"
expect 2 "must be .bvh" body --skeleton "$dir/s.txt" -o "$dir/x.obj"
expect 2 "--height is for the built-in" body --skeleton "$dir/s.bvh" --height 2 -o "$dir/x.obj"
expect 1 "$dir/missing.bvh" body --skeleton "$dir/missing.bvh" -o "$dir/x.obj"
printf 'HIERARCHY\nROOT a\n{\n OFFSET 0 0 0\n CHANNELS 0\n}\nMOTION\nFrames: 0\nFrame Time: 0.1\n' >"$dir/point.bvh"
expect 1 "one point" body --skeleton "$dir/point.bvh" -o "$dir/x.obj"
"$MAREY" mesh bar -o "$dir/no/such/dir/x.obj" 2>"$dir/err"
[ $? = 1 ] || fail "an unwritable output did not exit 1"
"$MAREY" mesh --help | grep -q "body" || fail "--help lacks the body"
finish 0
