# Skips shared by the command-line tests (sourced: . "$(dirname "$0")/lib.sh").
#
# A test that cannot run here says why and exits 77, ctest's SKIP_RETURN_CODE, so that it
# reads as skipped rather than passed:
#   skip REASON          skips the whole script now;
#   skip_part REASON     notes that some checks could not run and carries on;
#   finish FAILURES      ends the script: 1 when any check failed, else 77 when a part was
#                        skipped, else 0.
# With MAREY_FORBID_SKIPS=1 (CI) either kind of skip fails at once (exit 1, with the
# reason), so that a missing device, tool or data set cannot pass silently.

marey_skipped_parts=0

skips_forbidden() { [ -n "${MAREY_FORBID_SKIPS:-}" ] && [ "${MAREY_FORBID_SKIPS}" != 0 ]; }

skip() {
    if skips_forbidden; then
        echo "FAIL: this test would skip ($*), and MAREY_FORBID_SKIPS=1 forbids skips"
        exit 1
    fi
    echo "SKIP: $*"
    exit 77
}

skip_part() {
    if skips_forbidden; then
        echo "FAIL: part of this test would skip ($*), and MAREY_FORBID_SKIPS=1 forbids skips"
        exit 1
    fi
    echo "SKIP (partly): $*"
    marey_skipped_parts=$((marey_skipped_parts + 1))
}

finish() {
    if [ "${1:-0}" -ne 0 ]; then
        echo "$1 check(s) failed"
        exit 1
    fi
    if [ "$marey_skipped_parts" -ne 0 ]; then
        echo "the checks that ran passed; $marey_skipped_parts part(s) skipped (exit 77)"
        exit 77
    fi
    exit 0
}

# True when FILE (a command's stderr) says that no graphics device could be opened: the
# two messages of marey's EGL set-up (src/render/gl_context.c). Any other failure of a
# rendering command is a failure of the test, never a skip.
no_device() { grep -q "no EGL display could be opened\|no OpenGL ES 3 context" "$1"; }
