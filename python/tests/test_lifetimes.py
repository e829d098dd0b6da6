"""Reference counts and memory stay flat over many calls."""
import gc
import os
import sys

import numpy as np

import marey

CALLS = 10_000


def rss_kib():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4


def test_flat_over_many_calls(shared):
    a = marey.load(shared / "models/RiggedSimple/RiggedSimple.glb")
    ch = marey.Chain.from_urdf(shared / "robots/panda_arm.urdf", base="panda_link0", tip="panda_link8")
    q = ch.limits.mean(axis=1)
    T = ch.fk(q)
    t = np.array([0.1, 0.2])
    missing = shared / "models/absent.glb"

    def work():
        a.sample_nodes(0, 0.3)
        a.sample_nodes(0, t)
        a.sample_positions(0, 0.3)
        a.meshes[0].primitives[0].positions
        ch.fk(q)
        ch.solve(T, q0=q)
        try:
            a.sample_nodes("absent", 0)
        except ValueError:
            pass
        try:
            marey.load(missing)
        except marey.FileError:
            pass

    for _ in range(200):  # warm up: caches, free lists
        work()
    gc.collect()
    refs = (sys.getrefcount(a), sys.getrefcount(ch), sys.getrefcount(q), sys.getrefcount(t),
            sys.getrefcount(T), sys.getrefcount(None))
    before = rss_kib()
    for _ in range(CALLS):
        work()
    gc.collect()
    after = rss_kib()
    refs_after = (sys.getrefcount(a), sys.getrefcount(ch), sys.getrefcount(q), sys.getrefcount(t),
                  sys.getrefcount(T), sys.getrefcount(None))
    assert refs_after[:5] == refs[:5]
    # None's count moves with unrelated interpreter state; a leak per call would be 10 000.
    assert abs(refs_after[5] - refs[5]) < 100
    # A leak of one small array per call would be > 10 000 × 100 bytes ≈ 1 MiB. Under
    # AddressSanitizer freed memory waits in its quarantine (up to 256 MiB), so the
    # resident size says nothing there; its own checks watch the heap instead.
    if "libasan" not in os.environ.get("LD_PRELOAD", ""):
        assert after - before < 1024, (before, after)


def test_views_keep_the_asset_alive(shared):
    a = marey.load(shared / "models/Fox/Fox.glb")
    before = sys.getrefcount(a)
    v = a.meshes[0].primitives[0].positions
    assert sys.getrefcount(a) == before + 1
    del v
    assert sys.getrefcount(a) == before
