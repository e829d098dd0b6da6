#!/usr/bin/env bash
# Outputs are safe: new files get the umask's mode (GIF included), a render interrupted by
# SIGINT or SIGTERM leaves no temporary or partial file, a write that runs out of room
# (RLIMIT_FSIZE; a small tmpfs when we may mount one) exits 1 and leaves nothing for PNG,
# GIF and MP4, an output that is a symbolic link is written through it, and the folders of
# a frame pattern are made.
set -u
marey=$1
shared=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
. "$(dirname "$0")/lib.sh"
failures=0
fox=$shared/models/Fox/Fox.glb
[ -f "$fox" ] || skip "no $fox"
is_gif() { head -c 6 "$1" | grep -q "GIF89a"; }
mode_of() { stat -c %a "$1"; }
# Anything left in a folder but the named files: a temporary, a partial output.
leftovers() { ls -A "$1"; }

"$marey" render "$fox" --size 64x48 --duration 0.1 -q -o "$tmp/probe.png" 2>"$tmp/err"
rc=$?
if [ $rc -ne 0 ] && no_device "$tmp/err"; then
  skip "no EGL/OpenGL ES device: $(cat "$tmp/err")"
fi
[ $rc -eq 0 ] || { echo "FAIL: a PNG render: exit $rc: $(cat "$tmp/err")"; exit 1; }
have_ffmpeg=1
command -v ffmpeg >/dev/null || have_ffmpeg=0
formats="png gif"
if [ $have_ffmpeg = 1 ]; then formats="png gif mp4"; else skip_part "no ffmpeg: the MP4 checks"; fi

# ---- modes: 0666 less the umask, whatever the format ----
for u in 022 077; do
  d=$tmp/mode$u
  mkdir "$d"
  for f in $formats; do
    (umask $u && "$marey" render "$fox" --size 64x48 --duration 0.1 -q -o "$d/a.$f") ||
      fail "umask $u: .$f render failed"
    want=$(printf '%o' $((0666 & ~0$u)))
    [ "$(mode_of "$d/a.$f")" = "$want" ] || fail "umask $u: .$f has mode $(mode_of "$d/a.$f"), not $want"
  done
  (umask $u && "$marey" convert "$fox" -q -o "$d/b.gltf") || fail "umask $u: convert failed"
  [ "$(mode_of "$d/b.gltf")" = "$(printf '%o' $((0666 & ~0$u)))" ] || fail "umask $u: .gltf mode"
done

# ---- interruption: nothing left behind ----
# SIGINT reaches a background job only with its default action restored (a non-interactive
# shell starts background jobs with SIGINT ignored), so python starts marey in its own
# session with SIGINT at its default, waits until the temporary file exists, and signals.
interrupt() { # SIGNAL OUTPUT
  python3 - "$marey" "$fox" "$1" "$2" <<'EOF'
import glob, os, signal, subprocess, sys, time
marey, fox, sig, out = sys.argv[1:]
p = subprocess.Popen([marey, "render", fox, "--fps", "240", "--size", "320x240", "-q", "-o", out],
                     start_new_session=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
deadline = time.time() + 60
while time.time() < deadline and not glob.glob(glob.escape(out) + ".tmp.*") and p.poll() is None:
    time.sleep(0.02)
time.sleep(0.3)  # well inside the render: some frames are written
if p.poll() is not None:
    print("finished before the signal (exit %d)" % p.returncode)
    sys.exit(3)
p.send_signal(getattr(signal, sig))
rc = p.wait(timeout=60)
print("exit %d" % rc)
sys.exit(0 if rc == -getattr(signal, sig) else 4)
EOF
}
# (A PNG sequence writes each frame atomically: what an interruption leaves are whole frames.)
for sig in SIGINT SIGTERM; do
  for f in gif mp4; do
    [ $f = mp4 ] && [ $have_ffmpeg = 0 ] && continue
    d=$tmp/int-$sig-$f
    mkdir "$d"
    msg=$(interrupt $sig "$d/out.$f")
    [ $? -eq 0 ] || fail "$sig during a .$f render: $msg"
    sleep 0.2 # ffmpeg, killed with marey, has let go of the folder
    [ -z "$(leftovers "$d")" ] || fail "$sig during a .$f render left: $(leftovers "$d")"
  done
done

# ---- out of room: exit 1, nothing left ----
# SIGXFSZ ignored (as the process inherits it), so that writes past the limit fail with
# EFBIG instead of killing marey; 8 KiB is less than any of these 320x240 outputs.
for f in $formats; do
  d=$tmp/full-$f
  mkdir "$d"
  (trap '' XFSZ; ulimit -f 8; exec "$marey" render "$fox" --size 320x240 --duration 0.5 -q -o "$d/out.$f") 2>"$tmp/err"
  rc=$?
  [ $rc -eq 1 ] || fail "RLIMIT_FSIZE: .$f exit $rc, not 1: $(cat "$tmp/err")"
  grep -q "out.$f" "$tmp/err" || fail "RLIMIT_FSIZE: .$f: the message names the file: $(cat "$tmp/err")"
  grep -qi "too large\|no space\|incomplete" "$tmp/err" || fail "RLIMIT_FSIZE: .$f: no reason given: $(cat "$tmp/err")"
  [ -z "$(leftovers "$d")" ] || fail "RLIMIT_FSIZE: .$f left: $(leftovers "$d")"
done
# A full disk: a 64 KiB tmpfs, mounted directly as root or in a user namespace (unshare
# -rm) otherwise, filled but for 8 KiB; the checks run where it is mounted.
cat >"$tmp/full.sh" <<'EOF'
set -u
marey=$1 fox=$2 mnt=$3 err=$4
shift 4
mount -t tmpfs -o size=64k tmpfs "$mnt" || exit 77
mkdir "$mnt/out"
head -c 57344 /dev/zero >"$mnt/fill"
bad=0
for f in "$@"; do
  "$marey" render "$fox" --size 320x240 --duration 0.5 -q -o "$mnt/out/out.$f" 2>"$err"
  rc=$?
  [ $rc -eq 1 ] || { echo "full tmpfs: .$f exit $rc, not 1: $(cat "$err")"; bad=1; }
  grep -qi "no space\|incomplete" "$err" || { echo "full tmpfs: .$f: no reason given: $(cat "$err")"; bad=1; }
  [ -z "$(ls -A "$mnt/out")" ] || { echo "full tmpfs: .$f left: $(ls -A "$mnt/out")"; bad=1; }
  rm -f "$mnt"/out/* 2>/dev/null
done
umount "$mnt"
exit $bad
EOF
mnt=$tmp/small
mkdir "$mnt"
rc=77
if [ "$(id -u)" = 0 ]; then
  msg=$(bash "$tmp/full.sh" "$marey" "$fox" "$mnt" "$tmp/err" $formats 2>&1)
  rc=$?
fi
if [ $rc -eq 77 ] && command -v unshare >/dev/null && unshare -rm true 2>/dev/null; then
  msg=$(unshare -rm bash "$tmp/full.sh" "$marey" "$fox" "$mnt" "$tmp/err" $formats 2>&1)
  rc=$?
fi
if [ $rc -eq 77 ]; then
  skip_part "cannot mount a small tmpfs here (as root or in a user namespace): the full-disk checks"
elif [ $rc -ne 0 ]; then
  fail "$msg"
fi

# ---- a symbolic link is written through ----
d=$tmp/link
mkdir "$d" "$d/real"
for f in $formats; do
  : >"$d/real/target.$f"
  ln -s real/target.$f "$d/link.$f"
  "$marey" render "$fox" --size 64x48 --duration 0.1 -q -o "$d/link.$f" || fail "render through a .$f link"
  [ -L "$d/link.$f" ] || fail ".$f: the link was replaced by a file"
  [ -s "$d/real/target.$f" ] || fail ".$f: the link's target was not written"
done
is_gif "$d/real/target.gif" || fail "the GIF written through a link is not a GIF"
# A dangling link: its target is created; links to links are followed to the end.
ln -s real/new.gltf "$d/dangling.gltf"
ln -s dangling.gltf "$d/twice.gltf"
"$marey" convert "$fox" -q -o "$d/twice.gltf" || fail "convert through two links"
[ -L "$d/twice.gltf" ] && [ -L "$d/dangling.gltf" ] && [ -s "$d/real/new.gltf" ] ||
  fail "a link to a dangling link: the final target was not written"
[ -z "$(ls -A "$d/real" | grep tmp)" ] || fail "links: a temporary file was left: $(ls -A "$d/real")"
ln -s loop1.png "$d/loop2.png"
ln -s loop2.png "$d/loop1.png"
"$marey" render "$fox" --size 64x48 --duration 0.1 -q -o "$d/loop1.png" 2>"$tmp/err"
[ $? -eq 1 ] || fail "a link loop must exit 1"
grep -qi "symbolic links\|link" "$tmp/err" || fail "a link loop: the message says so: $(cat "$tmp/err")"

# ---- the folders of an output are made ----
"$marey" render "$fox" --size 64x48 --duration 0.1 --fps 20 -q -o "$tmp/deep/frames/%04d.png" ||
  fail "render into frames/ that does not exist"
[ -f "$tmp/deep/frames/0000.png" ] && [ -f "$tmp/deep/frames/0002.png" ] || fail "frames/%04d.png: no frames"
: >"$tmp/plainfile"
"$marey" render "$fox" --size 64x48 --duration 0.1 -q -o "$tmp/plainfile/x.png" 2>"$tmp/err"
[ $? -eq 1 ] || fail "a folder that is a file must exit 1"
grep -q "Not a directory" "$tmp/err" || fail "a folder that is a file: the reason: $(cat "$tmp/err")"

# ---- outputs that cannot be created say why ----
mkdir "$tmp/ro"
chmod 555 "$tmp/ro"
if [ "$(id -u)" != 0 ]; then
  for f in png gif; do
    "$marey" render "$fox" --size 64x48 --duration 0.1 -q -o "$tmp/ro/x.$f" 2>"$tmp/err"
    [ $? -eq 1 ] || fail "a read-only folder: .$f must exit 1"
    grep -q "Permission denied" "$tmp/err" || fail "a read-only folder: .$f: the reason: $(cat "$tmp/err")"
  done
fi
"$marey" convert "$fox" -q -o "$tmp/missing-dir/x.glb" 2>"$tmp/err"
[ $? -eq 1 ] || fail "convert into a missing folder must exit 1"
grep -q "No such file or directory" "$tmp/err" || fail "convert into a missing folder: the reason: $(cat "$tmp/err")"
chmod 755 "$tmp/ro"

finish $failures
