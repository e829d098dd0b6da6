#!/usr/bin/env bash
# Runs a command under a virtual X server of its own, like `xvfb-run -a`, but without its
# race: xvfb-run -a picks the first display number whose lock file is absent and then
# starts the server, so two tests started together (ctest -j) can both pick :99 and one
# fails. Here the server chooses a free display itself and reports it (-displayfd).
#   xvfb_run.sh [-a] [-s "SERVER ARGS"] COMMAND [ARGS...]
# -a is accepted (and is always so); -s replaces the default "-screen 0 1280x1024x24".
# The command's exit status is returned; the server is stopped afterwards.
set -u
server_args="-screen 0 1280x1024x24"
while [ $# -gt 0 ]; do
    case "$1" in
    -a) shift ;;
    -s) server_args=$2; shift 2 ;;
    *) break ;;
    esac
done
[ $# -gt 0 ] || { echo "xvfb_run.sh: no command" >&2; exit 2; }
command -v Xvfb >/dev/null || { echo "xvfb_run.sh: Xvfb (Debian xvfb) is not installed" >&2; exit 2; }

tmp=$(mktemp -d "${TMPDIR:-/tmp}/marey-xvfb-XXXXXX")
# shellcheck disable=SC2086 # server_args is a list of words
Xvfb -displayfd 3 -nolisten tcp $server_args 3>"$tmp/display" 2>"$tmp/log" &
server=$!
stop() { kill "$server" 2>/dev/null; wait "$server" 2>/dev/null; rm -rf "$tmp"; }
trap 'stop; exit 143' TERM INT
# The server writes its display number once it accepts connections (up to 30 s on a
# loaded machine).
for _ in $(seq 300); do
    [ -s "$tmp/display" ] && break
    kill -0 "$server" 2>/dev/null || break
    sleep 0.1
done
display=$(tr -dc '0-9' <"$tmp/display")
if [ -z "$display" ]; then
    echo "xvfb_run.sh: Xvfb did not start:" >&2
    cat "$tmp/log" >&2
    stop
    exit 2
fi
DISPLAY=:$display "$@"
rc=$?
stop
exit $rc
