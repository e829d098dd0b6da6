"""Shared fixtures, and the skip convention of the project's test scripts.

The reference data lives in ../shared beside the checkout ($MAREY_SHARED overrides); the
command-line tool in $MAREY_CLI, else $MAREY_BUILD_DIR/marey. Tests that need either skip
with the reason when it is absent. Under ctest (MAREY_PYTEST_CTEST=1) a run with skips
ends with exit code 77 (ctest's SKIP_RETURN_CODE) instead of 0, and with
MAREY_FORBID_SKIPS=1 a skip fails the run, so that missing data cannot pass silently.
"""
import os
import pathlib
import shutil

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def _forbid_skips():
    v = os.environ.get("MAREY_FORBID_SKIPS", "")
    return v not in ("", "0")


@pytest.fixture(scope="session")
def shared():
    d = pathlib.Path(os.environ.get("MAREY_SHARED") or REPO.parent / "shared")
    if not (d / "models").is_dir():
        pytest.skip("reference data not found: %s (set MAREY_SHARED)" % d)
    return d


@pytest.fixture(scope="session")
def cli():
    exe = os.environ.get("MAREY_CLI")
    if not exe and os.environ.get("MAREY_BUILD_DIR"):
        exe = os.path.join(os.environ["MAREY_BUILD_DIR"], "marey")
    if not exe:
        exe = shutil.which("marey")
    if not exe or not os.access(exe, os.X_OK):
        pytest.skip("the marey command-line tool was not found (set MAREY_CLI or MAREY_BUILD_DIR)")
    return exe


_skipped = []


def pytest_runtest_logreport(report):
    if report.skipped:
        _skipped.append(report.nodeid)


def pytest_sessionfinish(session, exitstatus):
    if not _skipped or exitstatus != 0:
        return
    if _forbid_skips():
        print("\nFAIL: %d test(s) would skip, and MAREY_FORBID_SKIPS=1 forbids skips" % len(_skipped))
        session.exitstatus = 1
    elif os.environ.get("MAREY_PYTEST_CTEST"):
        print("\nthe tests that ran passed; %d skipped (exit 77)" % len(_skipped))
        session.exitstatus = 77
