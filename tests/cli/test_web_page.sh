#!/usr/bin/env bash
# The viewer page of the WebAssembly build (web/index.html) in headless Chromium with
# software WebGL 2 (SwiftShader), served on 127.0.0.1: Fox at t = 1 s gets the title
# "marey: ready", shows the fox, and is the frame `marey render` draws at that time with
# the same default camera and size; the query's clip, style and skinning give the frame
# `marey render` gives with the same options; a broken file gives the title
# "marey: error: MESSAGE" with the loader's own message, shown on the page too; a drag
# orbits; the chronophotograph button saves a PNG.
#
# Chromium is driven over its DevTools pipe (--remote-debugging-pipe), polling the title in
# real time: --virtual-time-budget runs out while the browser decodes the Fox's texture
# off the main thread (its decode is not a fetch, which virtual time would wait for), so
# that the page was caught half loaded in some runs and not others.
set -u
marey=$1
shared=$2
here=$(cd "$(dirname "$0")" && pwd)
. "$here/lib.sh"
tmp=$(mktemp -d)
server=
cleanup() {
    if [ -n "$server" ]; then kill "$server" 2>/dev/null; wait "$server" 2>/dev/null; fi
    rm -rf "$tmp"
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

command -v emcc >/dev/null 2>&1 || skip "emcc (Debian's emscripten) is not installed: no web build"
chrome=$(command -v chromium || command -v chromium-browser || command -v google-chrome) \
    || skip "chromium is not installed: the page cannot be opened"
fox="$shared/models/Fox/Fox.glb"
[ -f "$fox" ] || skip "the Fox model is not in $shared/models"
web=$(bash "$here/../web/build_web.sh")
rc=$?
[ $rc -eq 77 ] && skip "the web build cannot be made here"
[ $rc -eq 0 ] || { echo "FAIL: the web build failed"; exit 1; }
for f in index.html viewer.js marey.js marey.wasm; do
    [ -f "$web/$f" ] || { echo "FAIL: the web build has no $f"; exit 1; }
done

# The folder served: the page's files, the Fox linked here (never copied into the
# repository), and a GLB whose header claims more bytes than the file has.
site=$tmp/site
mkdir "$site"
# Copied under the build's lock: another test may be rebuilding marey.js and marey.wasm,
# and a page that got one old and one new would not start.
flock "$web/.lock" cp "$web/index.html" "$web/viewer.js" "$web/marey.js" "$web/marey.wasm" "$site/" \
    || { echo "FAIL: cannot copy the web build"; exit 1; }
ln -s "$fox" "$site/Fox.glb"
printf 'glTF\002\000\000\000\377\000\000\000' >"$site/broken.glb"
python3 -u -m http.server 0 --bind 127.0.0.1 --directory "$site" >"$tmp/http.log" 2>&1 &
server=$!
port=
for _ in $(seq 100); do
    port=$(grep -o 'port [0-9]*' "$tmp/http.log" | grep -o '[0-9]*$')
    [ -n "$port" ] && break
    sleep 0.1
done
[ -n "$port" ] || { echo "FAIL: the HTTP server did not start: $(cat "$tmp/http.log")"; exit 1; }

# cdp.py CHROMIUM W H OUT_DIR JOB...: one browser for every page, each JOB "NAME URL": waits
# (up to 120 s) for a ready or error title, then writes NAME.title, NAME.message (the page's
# error text) and NAME.png (the canvas's pixels, canvas.toDataURL). For the job named "fox"
# it then drags across the canvas (an orbit) and writes fox.orbit.png, and presses the
# chronophotograph button, whose download (Fox-chrono.png) lands in OUT_DIR.
cat >"$tmp/cdp.py" <<'EOF'
import base64, json, os, subprocess, sys, time
chrome, width, height, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
jobs = [j.split(" ", 1) for j in sys.argv[5:]]
cmd_r, cmd_w = os.pipe()      # Chromium reads its commands on fd 3,
reply_r, reply_w = os.pipe()  # and writes its replies on fd 4, each JSON ended by a NUL
def child():
    a, b = os.dup(cmd_r), os.dup(reply_w)  # neither 3 nor 4 is overwritten before it is read
    os.dup2(a, 3)
    os.dup2(b, 4)
    os.set_inheritable(3, True)  # pipes are made close-on-exec
    os.set_inheritable(4, True)
proc = subprocess.Popen([chrome, "--headless", "--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader",
                         "--enable-unsafe-swiftshader", "--remote-debugging-pipe", "--hide-scrollbars",
                         "--window-size=%d,%d" % (width, height), "--no-first-run", "about:blank"],
                        close_fds=False, preexec_fn=child, stdin=subprocess.DEVNULL,
                        stdout=subprocess.DEVNULL, stderr=open(os.path.join(out, "chromium.log"), "w"))
os.close(cmd_r)
os.close(reply_w)
buf, last = b"", 0
def send(method, params=None, session=None):
    global buf, last
    last += 1
    msg = {"id": last, "method": method, "params": params or {}}
    if session: msg["sessionId"] = session
    os.write(cmd_w, json.dumps(msg).encode() + b"\0")
    while True:
        while b"\0" not in buf:
            chunk = os.read(reply_r, 1 << 20)
            if not chunk: raise SystemExit("chromium closed its pipe (see chromium.log)")
            buf += chunk
        text, buf = buf.split(b"\0", 1)
        m = json.loads(text)
        if m.get("id") == last:
            if "error" in m: raise SystemExit("%s: %s" % (method, m["error"]))
            return m["result"]
def value(s, expression, wait=False):
    r = send("Runtime.evaluate", {"expression": expression, "returnByValue": True, "awaitPromise": wait}, s)
    return r["result"].get("value", "")
def canvas(s, path):
    png = value(s, "document.getElementById('canvas').toDataURL('image/png')")
    if png.startswith("data:image/png;base64,"):
        open(path, "wb").write(base64.b64decode(png.split(",", 1)[1]))
def mouse(s, kind, x, y):
    send("Input.dispatchMouseEvent", {"type": kind, "x": x, "y": y, "button": "left",
                                      "buttons": 0 if kind == "mouseReleased" else 1, "clickCount": 1}, s)
try:
    send("Browser.setDownloadBehavior", {"behavior": "allow", "downloadPath": out})
    for name, url in jobs:
        path = lambda ext: os.path.join(out, name + ext)
        target = send("Target.createTarget", {"url": "about:blank"})["targetId"]
        s = send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
        send("Emulation.setDeviceMetricsOverride", {"width": width, "height": height, "deviceScaleFactor": 1,
                                                    "mobile": False}, s)
        send("Page.navigate", {"url": url}, s)
        start, title = time.time(), ""
        while time.time() - start < 120 and not title.startswith(("marey: ready", "marey: error")):
            time.sleep(0.1)
            title = value(s, "document.title")
        print("%s: %s after %.1f s" % (name, title, time.time() - start))
        open(path(".title"), "w").write(title + "\n")
        open(path(".message"), "w").write(value(s, "document.getElementById('message').textContent") + "\n")
        canvas(s, path(".png"))
        if name == "fox" and title == "marey: ready":
            mouse(s, "mousePressed", width / 2, height / 3)
            for k in range(1, 11): mouse(s, "mouseMoved", width / 2 + 10 * k, height / 3 + 2 * k)
            mouse(s, "mouseReleased", width / 2 + 100, height / 3 + 20)
            # two animation frames later the new view is drawn
            value(s, "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(1))))", True)
            canvas(s, path(".orbit.png"))
            value(s, "document.getElementById('chrono').click(), 1")
            for _ in range(600):
                if any(f.endswith("-chrono.png") for f in os.listdir(out)): break
                time.sleep(0.1)
        send("Target.closeTarget", {"targetId": target})
finally:
    try: send("Browser.close")
    except BaseException: pass
    try: proc.wait(timeout=20)
    except subprocess.TimeoutExpired: proc.kill(); proc.wait()
EOF
py() { python3 "$here/pngpixels.py" "$@"; }
ge() { python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) >= float(sys.argv[2]) else 1)" "$1" "$2"; }
size() { python3 -c "import sys; sys.path.insert(0, sys.argv[1]); import pngpixels as p; r = p.read(sys.argv[2]); print('%dx%d' % (len(r[0]), len(r)))" "$here" "$1"; }

# The canvas is the window less the 48-pixel control bar: 480 x 270, `marey render`'s size.
W=480 H=270
render_ref() { # OUT FPS marey-render-options...: frame 1 (t = 1 / FPS) of the default framing
    local out=$1 fps=$2
    shift 2
    "$marey" render "$fox" --size ${W}x${H} --fps "$fps" --quiet -o "$tmp/$out%04d.png" "$@" 2>"$tmp/$out.err" \
        && [ -f "$tmp/${out}0001.png" ] && return 0
    if no_device "$tmp/$out.err"; then
        skip_part "no EGL device for marey render: the page's frames are not compared ($(cat "$tmp/$out.err"))"
    else
        fail "marey render $*: $(cat "$tmp/$out.err")"
    fi
    return 1
}
# The page's frame against marey render's. The same renderer draws both, into a 4x
# multisampled target, from the same asset, time and camera; they differ where the two
# software rasterisers do (SwiftShader in Chromium, Mesa's llvmpipe for marey render):
# their multisample positions, so the one-pixel grid lines and the silhouettes shift by
# a fraction of a pixel. Measured on Fox at t = 1: mean 1.4 of 255, 1.2% of the pixels
# over 32, all on the grid lines; the bounds (mean 3, 3%) leave room for rounding
# elsewhere but not for a wrong camera, time, colour or texture (each gives several
# percent of the pixels over 32, and the fox's share of the picture moves).
compare() { # PAGE REF WHAT
    local m over fa fb
    read -r m over < <(py diff "$1" "$2" $H)
    echo "$3: page against marey render: mean difference $m, $over of the pixels over 32"
    ge 3 "$m" && ge 0.03 "$over" || fail "$3: the page's frame differs from marey render's (mean $m, over 32: $over)"
    fa=$(py model "$1" 0 $H)
    fb=$(py model "$2" 0 $H)
    python3 -c "import sys; sys.exit(0 if abs(float(sys.argv[1]) - float(sys.argv[2])) <= 0.005 else 1)" "$fa" "$fb" \
        || fail "$3: the fox covers $fa of the page's frame and $fb of marey render's"
}

# One browser, three pages: Fox, clip 0 (Survey), paused at t = 1; the query's clip, style
# and skinning (Run at 0.5 s, ink, DQS); a broken file.
mkdir "$tmp/out"
python3 "$tmp/cdp.py" "$chrome" $W $((H + 48)) "$tmp/out" \
    "fox http://127.0.0.1:$port/index.html?model=Fox.glb&t=1" \
    "run http://127.0.0.1:$port/index.html?model=Fox.glb&clip=Run&t=0.5&style=ink&skinning=dqs" \
    "bad http://127.0.0.1:$port/index.html?model=broken.glb" || fail "the browser run failed"
o=$tmp/out

title=$(cat "$o/fox.title" 2>/dev/null)
[ "$title" = "marey: ready" ] || fail "Fox: the title is '$title', not 'marey: ready' ($(cat "$o/fox.message" 2>/dev/null))"
if [ -f "$o/fox.png" ]; then
    s=$(size "$o/fox.png")
    [ "$s" = "${W}x$H" ] || fail "Fox: the canvas is $s, not ${W}x$H"
    # The fox's orange is the only warm colour of the picture (the studio and ground are greys).
    f=$(py model "$o/fox.png" 0 $H)
    ge "$f" 0.03 || fail "Fox: the fox covers only $f of the canvas"
    [ "$s" = "${W}x$H" ] && render_ref fox 1 && compare "$o/fox.png" "$tmp/fox0001.png" "Fox at 1 s"
else
    fail "Fox: no picture of the canvas"
fi
# A drag orbits: the picture changes, the fox stays in view.
if [ -f "$o/fox.orbit.png" ]; then
    read -r m over < <(py diff "$o/fox.png" "$o/fox.orbit.png" $H)
    ge "$over" 0.05 || fail "Fox: the drag changed only $over of the pixels"
    f=$(py model "$o/fox.orbit.png" 0 $H)
    ge "$f" 0.02 || fail "Fox: after the drag the fox covers only $f of the canvas"
else
    fail "Fox: no picture after the drag"
fi
# The chronophotograph button saves a PNG of the canvas: eight poses over the clip, the
# older fainter, over the current one (Survey turns on the spot: the poses overlap, so the
# fox's share barely grows; measured: 5.6% of the pixels change by more than 32).
if [ -f "$o/Fox-chrono.png" ]; then
    s=$(size "$o/Fox-chrono.png")
    [ "$s" = "${W}x$H" ] || fail "the chronophotograph is $s, not ${W}x$H"
    f=$(py model "$o/Fox-chrono.png" 0 $H)
    ge "$f" 0.03 || fail "the chronophotograph shows too little fox ($f)"
    read -r m over < <(py diff "$o/fox.orbit.png" "$o/Fox-chrono.png" $H)
    ge "$over" 0.03 || fail "the chronophotograph differs from the one pose in only $over of the pixels"
else
    fail "the chronophotograph button saved no PNG: $(ls "$o")"
fi

title=$(cat "$o/run.title" 2>/dev/null)
[ "$title" = "marey: ready" ] || fail "Run: the title is '$title' ($(cat "$o/run.message" 2>/dev/null))"
if [ -f "$o/run.png" ] && render_ref run 2 --clip Run --style ink --skinning dqs; then
    compare "$o/run.png" "$tmp/run0001.png" "Run at 0.5 s, ink, DQS"
fi

# The broken file: the loader's message, as the marey tool prints it, in the title and on the page.
expect=$(cd "$site" && "$marey" info broken.glb 2>&1 >/dev/null | sed 's/^marey info: //')
title=$(cat "$o/bad.title" 2>/dev/null)
[ -n "$expect" ] && [ "$title" = "marey: error: $expect" ] \
    || fail "broken.glb: the title is '$title', not 'marey: error: $expect'"
[ "$(cat "$o/bad.message" 2>/dev/null)" = "$expect" ] \
    || fail "broken.glb: the page shows '$(cat "$o/bad.message" 2>/dev/null)', not '$expect'"

finish $failures
