"""What the Python layer costs over the C calls underneath.

    python3 overhead.py [SHARED_DIR]     (default: ../shared beside the checkout)

- sample_nodes on Fox: one call per time against one call for 1000 times (the C loop
  alone, per frame): the difference is the binding's cost per call.
- Chain.solve on the Panda against the library's own random-target benchmark
  (marey_ik_random_trials, the loop `marey-bench ik` times) on the same protocol.
- solve_many throughput on every core, against solve one at a time.
"""
import pathlib
import sys
import time

import numpy as np

import marey

shared = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[3] / "shared"


def best(f, repeat=5):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


a = marey.load(shared / "models/Fox/Fox.glb")
N = 1000
ts = np.linspace(0, a.clips[2].duration, N)
per_call = best(lambda: [a.sample_nodes(2, float(t)) for t in ts]) / N
per_frame = best(lambda: a.sample_nodes(2, ts)) / N
print(f"sample_nodes Fox (26 nodes): {per_call * 1e6:.2f} us per call, {per_frame * 1e6:.2f} us per frame "
      f"in one call of {N} times: binding overhead {(per_call - per_frame) * 1e6:.2f} us")

ch = marey.Chain.from_urdf(shared / "robots/panda_arm.urdf", base="panda_link0", tip="panda_link8")
rng = np.random.default_rng(1)
lo, hi = ch.limits.T
K = 2000
goals = rng.uniform(lo, hi, size=(K, ch.dof))
seeds = rng.uniform(lo, hi, size=(K, ch.dof))
targets = np.stack([ch.fk(g) for g in goals])
for solver in ("pinv", "auto"):
    t0 = time.perf_counter()
    ok = sum(ch.solve(targets[k], q0=seeds[k], solver=solver)[1] for k in range(K))
    py = (time.perf_counter() - t0) / K
    c = ch.trials(K, seed=1, solver=solver)
    t0 = time.perf_counter()
    _, okm = ch.solve_many(targets, q0=seeds, solver=solver)
    many = time.perf_counter() - t0
    t0 = time.perf_counter()
    _, ok1 = ch.solve_many(targets, q0=seeds, solver=solver, threads=1)
    one = time.perf_counter() - t0
    print(f"Panda solve ({solver}): Python {py * 1e6:.1f} us per call ({ok / K:.3f} solved); "
          f"C benchmark mean {c['mean_us']:.1f} us ({c['success_rate']:.3f} solved); "
          f"solve_many {K / many:.0f} solves/s on all cores, {K / one:.0f} on one")
t0 = time.perf_counter()
for k in range(K):
    ch.fk(goals[k])
print(f"Panda fk: {(time.perf_counter() - t0) / K * 1e6:.2f} us per call")
