#!/usr/bin/env bash
# marey deform and marey ffd init: each deformer on a small OBJ written here, vertex count
# and order kept, known vertices moved to known places, animated values, bad flags, missing
# files, atomic output, glTF in and out, and a lattice from 'ffd init' applied back.
# usage: bash test_deform.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
. "$(dirname "$0")/lib.sh"

vcount() { grep -c '^v ' "$1"; }
# vertex FILE N: the N-th (1-based) v line's coordinates
vertex() { awk -v n="$2" '$1 == "v" { if (++k == n) { print $2, $3, $4; exit } }' "$1"; }
# near FILE N X Y Z TOL: the N-th vertex is within TOL of (X, Y, Z)
near() {
    local got
    got=$(vertex "$1" "$2")
    awk -v g="$got" -v x="$3" -v y="$4" -v z="$5" -v t="$6" 'BEGIN {
        split(g, a, " ");
        d = (a[1] - x) ^ 2 + (a[2] - y) ^ 2 + (a[3] - z) ^ 2;
        exit !(d <= t * t) }' || fail "$1 vertex $2 is ($got), wanted ($3 $4 $5) within $6"
}
# same_positions A B TOL: every v line of A within TOL of the same line of B
same_positions() {
    paste <(grep '^v ' "$1") <(grep '^v ' "$2") | awk -v t="$3" '{
        d = ($2 - $6) ^ 2 + ($3 - $7) ^ 2 + ($4 - $8) ^ 2;
        if (d > t * t) { bad++; if (bad == 1) print "line " NR ": " $0 > "/dev/stderr" } }
        END { exit bad > 0 }' || fail "$1 and $2 differ by more than $3"
}

# ---- a square tube along z, 5 rings of 4 vertices (z = 0, 0.5, ... 2), quads ----
awk 'BEGIN {
    for (r = 0; r < 5; r++) {
        z = r * 0.5;
        print "v 1 0 " z; print "v 0 1 " z; print "v -1 0 " z; print "v 0 -1 " z
    }
    for (r = 0; r < 4; r++)
        for (k = 0; k < 4; k++) {
            a = 4 * r + k + 1; b = 4 * r + (k + 1) % 4 + 1;
            print "f", a, b, b + 4, a + 4
        }
    print "f 4 3 2 1"; print "f 17 18 19 20"
}' > "$T/tube.obj"
NV=$(vcount "$T/tube.obj")
[ "$NV" -eq 20 ] || fail "the test mesh has $NV vertices"

# ---- usage ----
expect 0 "help" -- "$MAREY" deform --help
grep -q "usage: marey deform" "$T/out" || fail "help text"
expect 2 "no arguments" -- "$MAREY" deform
err_has "needs IN and -o OUT"
expect 2 "unknown option" -- "$MAREY" deform "$T/tube.obj" --wobble x=1 -o "$T/x.obj"
err_has "unknown option '--wobble'"
expect 2 "bad output format" -- "$MAREY" deform "$T/tube.obj" -o "$T/x.fbx"
err_has "unknown output format"

# ---- every deformer: exit 0, vertex and face counts kept ----
for d in "--twist axis=z,angle=90" "--vortex axis=z,angle=60,radius=2" \
    "--bend axis=z,angle=45,ref=x" "--taper axis=z,scale=0.5" "--squash axis=y,s=1.5" \
    "--twist angle=30,center=0,0,1,axis=0,1,1,envelope=0.5" \
    "--bend curvature=0.3,from=0.5,to=1.5 --twist angle=20 --taper scale=2"; do
    # shellcheck disable=SC2086
    expect 0 "deform $d" -- "$MAREY" deform "$T/tube.obj" $d -o "$T/d.obj"
    [ "$(vcount "$T/d.obj")" -eq "$NV" ] || fail "$d: vertex count $(vcount "$T/d.obj"), wanted $NV"
    [ "$(grep -c '^f ' "$T/d.obj")" -eq 36 ] || fail "$d: face count (36 triangles wanted)"
done

# ---- known places ----
# Twist 90° about z over [0, 2]: the top ring turns a quarter, the middle ring 45°.
expect 0 "twist 90" -- "$MAREY" deform "$T/tube.obj" --twist axis=z,angle=90,from=0,to=2 -o "$T/tw.obj"
near "$T/tw.obj" 17 0 1 2 1e-5
near "$T/tw.obj" 18 -1 0 2 1e-5
near "$T/tw.obj" 9 0.70710678 0.70710678 1 1e-5
near "$T/tw.obj" 1 1 0 0 1e-6
# The default region is the mesh's extent along the axis: the same result.
expect 0 "twist default region" -- "$MAREY" deform "$T/tube.obj" --twist angle=90 -o "$T/tw2.obj"
same_positions "$T/tw.obj" "$T/tw2.obj" 1e-6
# Squash s along the axis, 1/sqrt(s) across.
expect 0 "squash" -- "$MAREY" deform "$T/tube.obj" --squash axis=z,s=2 -o "$T/sq.obj"
near "$T/sq.obj" 17 0.70710678 0 4 1e-5
# Taper: scale 0.5 at the top.
expect 0 "taper" -- "$MAREY" deform "$T/tube.obj" --taper axis=z,scale=0.5 -o "$T/tp.obj"
near "$T/tp.obj" 17 0.5 0 2 1e-5
near "$T/tp.obj" 9 0.75 0 1 1e-5
# Deformers apply in the order given: squash along x first, (1, 0, 2) -> (2, 0, sqrt 2),
# then the full twist (sqrt 2 is past to=1.4) -> (0, 2, sqrt 2); the other order twists
# first, (0, 1, 2), and squashes across x: (0, 1/sqrt 2, sqrt 2).
expect 0 "order a" -- "$MAREY" deform "$T/tube.obj" --squash axis=x,s=2 --twist angle=90,from=0,to=1.4 -o "$T/o1.obj"
near "$T/o1.obj" 17 0 2 1.41421356 1e-5
expect 0 "order b" -- "$MAREY" deform "$T/tube.obj" --twist angle=90,from=0,to=1.4 --squash axis=x,s=2 -o "$T/o2.obj"
near "$T/o2.obj" 17 0 0.70710678 1.41421356 1e-5

# ---- animation ----
expect 0 "animated angle" -- "$MAREY" deform "$T/tube.obj" --twist angle=0:90,from=0,to=2 --time 0.5 -o "$T/an.obj"
near "$T/an.obj" 17 0.70710678 0.70710678 2 1e-5
expect 0 "animated with times" -- "$MAREY" deform "$T/tube.obj" --twist "angle=0@0:180@2,from=0,to=2" --time 1 -o "$T/an2.obj"
near "$T/an2.obj" 17 0 1 2 1e-5
expect 0 "animated envelope held after the last key" -- "$MAREY" deform "$T/tube.obj" --twist angle=90,from=0,to=2,envelope=0:1 --time 5 -o "$T/an3.obj"
near "$T/an3.obj" 17 0 1 2 1e-5

# ---- bad flags: exit 2, the flag and key named, nothing written ----
expect 2 "unknown key" -- "$MAREY" deform "$T/tube.obj" --twist angle=9,spin=3 -o "$T/bad.obj"
err_has "\-\-twist: unknown key 'spin'"
expect 2 "bad number" -- "$MAREY" deform "$T/tube.obj" --bend angle=lots -o "$T/bad.obj"
err_has "\-\-bend: key 'angle': bad number 'lots'"
expect 2 "bad axis" -- "$MAREY" deform "$T/tube.obj" --taper axis=w,scale=2 -o "$T/bad.obj"
err_has "\-\-taper: key 'axis'"
expect 2 "not key=value" -- "$MAREY" deform "$T/tube.obj" --squash 2 -o "$T/bad.obj"
err_has "\-\-squash: '2' is not key=value"
expect 2 "missing main key" -- "$MAREY" deform "$T/tube.obj" --squash axis=y -o "$T/bad.obj"
err_has "\-\-squash: needs s="
expect 2 "invalid value" -- "$MAREY" deform "$T/tube.obj" --vortex angle=10,radius=0 -o "$T/bad.obj"
err_has "\-\-vortex: .*radius"
expect 2 "bad region" -- "$MAREY" deform "$T/tube.obj" --twist angle=10,from=2,to=1 -o "$T/bad.obj"
err_has "\-\-twist"
expect 2 "key given twice" -- "$MAREY" deform "$T/tube.obj" --twist angle=10,angle=20 -o "$T/bad.obj"
err_has "key 'angle' given twice"
expect 2 "no value" -- "$MAREY" deform "$T/tube.obj" --twist
err_has "\-\-twist needs a value"
expect 2 "radius not animatable" -- "$MAREY" deform "$T/tube.obj" --vortex angle=9,radius=1:2 -o "$T/bad.obj"
err_has "'radius' cannot be animated"
expect 2 "bad keys" -- "$MAREY" deform "$T/tube.obj" --twist angle=0@0:9 -o "$T/bad.obj"
err_has "give a time to every key"
[ ! -e "$T/bad.obj" ] || fail "an output was written for bad flags"

# ---- missing and broken files: exit 1, nothing written, an existing output kept ----
expect 1 "missing input" -- "$MAREY" deform "$T/none.obj" --twist angle=9 -o "$T/x.obj"
err_has "none.obj"
[ ! -e "$T/x.obj" ] || fail "an output was written for a missing input"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n' > "$T/broken.obj"
cp "$T/tw.obj" "$T/keep.obj"
expect 1 "broken input" -- "$MAREY" deform "$T/broken.obj" --twist angle=9 -o "$T/keep.obj"
err_has "broken.obj:4: face index 7 out of range (3 vertices)"
cmp -s "$T/tw.obj" "$T/keep.obj" || fail "a failed run changed the existing output"
expect 1 "missing lattice" -- "$MAREY" deform "$T/tube.obj" --ffd "$T/none.json" -o "$T/keep.obj"
err_has "\-\-ffd: .*none.json"
printf '{"format": "marey-lattice", "version": 1, "origin": [0, 0, 0],\n "axes": [[1, 0, 0], [0, 1, 0], [0, 0, "x"]]}\n' > "$T/bad.json"
expect 1 "bad lattice" -- "$MAREY" deform "$T/tube.obj" --ffd "$T/bad.json" -o "$T/keep.obj"
err_has "bad.json"
err_has "axes\[2\]"
cmp -s "$T/tw.obj" "$T/keep.obj" || fail "a failed run changed the existing output"
ls "$T" | grep -q tmp && fail "a temporary file was left behind: $(ls "$T")"

# ---- ffd init, then --ffd: the rest lattice is the identity ----
expect 0 "ffd init" -- "$MAREY" ffd init "$T/tube.obj" --divisions 2,2,3 -o "$T/lat.json"
grep -q '"divisions": \[2, 2, 3\]' "$T/lat.json" || fail "lattice divisions: $(head -c 300 "$T/lat.json")"
expect 0 "ffd apply" -- "$MAREY" deform "$T/tube.obj" --ffd "$T/lat.json" -o "$T/ffd.obj"
same_positions "$T/tube.obj" "$T/ffd.obj" 1e-5
expect 0 "ffd init bspline" -- "$MAREY" ffd init "$T/tube.obj" --divisions 4 --degree 2 --margin 0.1 -o "$T/lat2.json"
grep -q '"bspline"' "$T/lat2.json" || fail "--degree gave no B-spline lattice"
expect 0 "ffd apply with envelope" -- "$MAREY" deform "$T/tube.obj" --ffd "file=$T/lat2.json,envelope=0.5" -o "$T/ffd2.obj"
same_positions "$T/tube.obj" "$T/ffd2.obj" 1e-5
# Moving every control point by +1 in x translates the mesh by it (linear precision).
awk '/"points"/ { p = 1; print; next }
     p && /^ *\[/ { match($0, /\[[^,]*/); x = substr($0, RSTART + 1, RLENGTH - 1) + 1;
                    $0 = substr($0, 1, RSTART) x substr($0, RSTART + RLENGTH) }
     { print }' "$T/lat.json" > "$T/moved.json"
expect 0 "moved lattice" -- "$MAREY" deform "$T/tube.obj" --ffd "$T/moved.json" -o "$T/ffd3.obj"
near "$T/ffd3.obj" 17 2 0 2 1e-5
near "$T/ffd3.obj" 3 0 0 0 1e-5
expect 2 "ffd envelope out of range" -- "$MAREY" deform "$T/tube.obj" --ffd "file=$T/lat.json,envelope=2" -o "$T/bad.obj"
err_has "\-\-ffd: key 'envelope'"
expect 2 "ffd init without divisions" -- "$MAREY" ffd init "$T/tube.obj" -o "$T/l.json"
err_has "needs --divisions"
expect 2 "ffd bad divisions" -- "$MAREY" ffd init "$T/tube.obj" --divisions 2,0,2 -o "$T/l.json"
err_has "\-\-divisions"
expect 1 "ffd missing input" -- "$MAREY" ffd init "$T/none.obj" --divisions 2 -o "$T/l.json"
[ ! -e "$T/l.json" ] || fail "ffd init wrote a lattice for a missing input"

# ---- folds are reported, the output still written ----
printf 'v -1 0 0\nv 1.5 0 0\nv -1 0 2\nv 1.5 0 2\nv -1 0 4\nv 1.5 0 4\nf 1 2 4 3\nf 3 4 6 5\n' > "$T/strip.obj"
expect 0 "bend past the centre of curvature" -- "$MAREY" deform "$T/strip.obj" --bend angle=180,from=0,to=2 -o "$T/fold.obj"
err_has "fold over"
[ "$(vcount "$T/fold.obj")" -eq 6 ] || fail "folded output"

# ---- OBJ whose corners split vertices: the v lines keep their count and order ----
printf 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nvn 0 0 -1\nvn 0 -1 0\nvt 0 0\n' > "$T/split.obj"
printf 'f 1/1/1 4/1/1 3/1/1 2/1/1\nf 1/1/2 2/1/2 5/1/2\n' >> "$T/split.obj"
expect 0 "split OBJ" -- "$MAREY" deform "$T/split.obj" --taper scale=1 -o "$T/split2.obj"
[ "$(vcount "$T/split2.obj")" -eq 5 ] || fail "split OBJ: $(vcount "$T/split2.obj") v lines, wanted 5"
same_positions "$T/split.obj" "$T/split2.obj" 1e-6

# ---- OBJ to glTF and back ----
expect 0 "obj to glb" -- "$MAREY" deform "$T/tube.obj" --twist angle=90 -o "$T/tw.glb"
head -c 4 "$T/tw.glb" | grep -q glTF || fail "tw.glb is not a GLB"
expect 0 "glb to obj" -- "$MAREY" deform "$T/tw.glb" -o "$T/tw3.obj"
same_positions "$T/tw.obj" "$T/tw3.obj" 1e-6

# ---- glTF models from the shared data ----
if [ -n "$SHARED" ] && [ -f "$SHARED/models/SimpleSkin/SimpleSkin.gltf" ]; then
    IN="$SHARED/models/SimpleSkin/SimpleSkin.gltf"
    expect 0 "gltf to glb" -- "$MAREY" deform "$IN" --twist axis=y,angle=45 --squash axis=y,s=0.9 -o "$T/ss.glb"
    head -c 4 "$T/ss.glb" | grep -q glTF || fail "ss.glb is not a GLB"
    "$MAREY" info "$IN" 2> /dev/null | grep -o '[0-9]* vertices' > "$T/v_in"
    "$MAREY" info "$T/ss.glb" 2> /dev/null | grep -o '[0-9]* vertices' > "$T/v_out"
    [ -s "$T/v_in" ] && cmp -s "$T/v_in" "$T/v_out" || fail "SimpleSkin vertex counts: $(cat "$T/v_in") vs $(cat "$T/v_out")"
    expect 0 "gltf to obj" -- "$MAREY" deform "$IN" --bend axis=y,angle=30 -o "$T/ss.obj"
    [ "$(vcount "$T/ss.obj")" -eq "$(grep -o '^[0-9]*' "$T/v_in" | head -1)" ] || fail "SimpleSkin OBJ vertex count"
    expect 0 "ffd init on glTF" -- "$MAREY" ffd init "$IN" --divisions 1,3,1 -o "$T/ss.json"
    expect 0 "ffd rest on glTF" -- "$MAREY" deform "$IN" --ffd "$T/ss.json" -o "$T/ss2.obj"
    expect 0 "no deformer" -- "$MAREY" deform "$IN" -o "$T/ss3.obj"
    same_positions "$T/ss3.obj" "$T/ss2.obj" 1e-5
else
    skip_part "../shared/models/SimpleSkin is absent; the glTF checks were not run"
fi

if [ "$fails" -ne 0 ]; then
    echo "$fails check(s) failed"
    exit 1
fi
echo "all deform CLI checks passed"
finish 0
