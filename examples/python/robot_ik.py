"""Robot IK with marey, notebook style: load an arm from URDF, move its tool, solve.

    python3 robot_ik.py [panda_arm.urdf]      (default: ../shared/robots beside the checkout)

Each "cell" below is what one would type in a notebook.
"""
import pathlib
import sys
import time

import numpy as np

import marey

here = pathlib.Path(__file__).resolve()
urdf = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else here.parents[3] / "shared/robots/panda_arm.urdf"

# %% The chain from the base link to the flange.
ch = marey.Chain.from_urdf(urdf, base="panda_link0", tip="panda_link8")
print(ch)
for name, (lo, hi) in zip(ch.joint_names, ch.limits):
    print(f"  {name:14s} [{lo:+.3f}, {hi:+.3f}] rad")

# %% Forward kinematics: the flange at the middle of every joint's range.
q_mid = ch.limits.mean(axis=1)
T = ch.fk(q_mid)
print("flange at", np.round(T[:3, 3], 4), "m")

# %% Move the target 10 cm down and solve from the middle pose (the limits are honoured).
target = T.copy()
target[2, 3] -= 0.10
q, ok = ch.solve(target, q0=q_mid, solver="pinv")
print("pinv:", "converged" if ok else "did not converge",
      "error %.2e m" % np.linalg.norm(ch.fk(q)[:3, 3] - target[:3, 3]))

# %% The Jacobian says how the flange moves per radian of each joint.
J = ch.jacobian(q)
print("manipulability sqrt(det(J J^T)) = %.4f" % np.sqrt(np.linalg.det(J @ J.T)))

# %% A batch: a circle of 1000 targets, solved on every core without the GIL.
angles = np.linspace(0, 2 * np.pi, 1000, endpoint=False)
targets = np.repeat(target[None], len(angles), axis=0)
targets[:, 0, 3] += 0.15 * np.cos(angles)
targets[:, 1, 3] += 0.15 * np.sin(angles)
start = time.perf_counter()
Q, ok = ch.solve_many(targets, q0=q, solver="auto")
dt = time.perf_counter() - start
print(f"solve_many: {ok.sum()}/{len(ok)} solved in {dt * 1e3:.1f} ms ({len(ok) / dt:.0f} solves/s)")
