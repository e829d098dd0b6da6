"""Bake a clip to numpy and plot it: the Fox's run, the height of its paws over one cycle.

    python3 bake_clip.py [Fox.glb] [OUT.svg|OUT.png]

The world matrices of every node at 200 times come back as one (T, N, 4, 4) array; the
paws' translations are a slice of it. With matplotlib the plot is drawn by it; without,
the curves are written in marey's curve format and drawn by `marey plot` (the tool found
next to the package's build, on PATH, or in $MAREY_CLI).
"""
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

import numpy as np

import marey

here = pathlib.Path(__file__).resolve()
path = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else here.parents[3] / "shared/models/Fox/Fox.glb"
out = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else "fox_run_feet.svg")

a = marey.load(path)
run = next(c for c in a.clips if c.name == "Run")
t = np.linspace(0, run.duration, 200)
W = a.sample_nodes(run.index, t)                      # (200, N, 4, 4) float32
# The Fox's paws: its hands and the last bone of each foot.
feet = [n for n in a.nodes if n.name and ("Foot02" in n.name or "Hand" in n.name)]
if not feet:  # fall back to the four lowest nodes at t = 0
    feet = [a.nodes[i] for i in np.argsort(W[0, :, 1, 3])[:4]]
heights = {n.name: W[:, n.index, 1, 3] for n in feet}  # the y of each foot's translation
print(f"baked {W.shape[0]} frames x {W.shape[1]} nodes of '{run.name}' ({run.duration:.3f} s)")
for name, y in heights.items():
    print(f"  {name:16s} height {y.min():8.3f} .. {y.max():8.3f}")

try:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    plt = None

if plt:
    for name, y in heights.items():
        plt.plot(t, y, label=name)
    plt.xlabel("time (s)")
    plt.ylabel("height")
    plt.legend()
    plt.title(f"{path.name}: {run.name}")
    plt.savefig(out)
else:
    curves = {"curves": [{"name": name, "interpolation": "linear",
                          "keys": [{"time": float(ti), "value": float(yi)} for ti, yi in zip(t, y)]}
                         for name, y in heights.items()]}
    tool = os.environ.get("MAREY_CLI") or shutil.which("marey")
    if not tool and os.environ.get("MAREY_BUILD_DIR"):
        tool = os.path.join(os.environ["MAREY_BUILD_DIR"], "marey")
    if not tool:
        sys.exit("bake_clip: matplotlib is absent and the marey tool was not found (set MAREY_CLI)")
    with tempfile.TemporaryDirectory() as d:
        src = pathlib.Path(d) / "feet.json"
        src.write_text(json.dumps(curves))
        subprocess.run([tool, "plot", str(src), "-o", str(out), "--title", f"{path.name}: {run.name}",
                        "-q"], check=True)
print("wrote", out)
