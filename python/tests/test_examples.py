"""The examples in examples/python run headless."""
import os
import pathlib
import subprocess
import sys

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples" / "python"


def run(script, *args, env=None):
    return subprocess.run([sys.executable, str(EXAMPLES / script), *map(str, args)], check=True,
                          capture_output=True, text=True, env=env, timeout=120).stdout


def test_robot_ik(shared):
    out = run("robot_ik.py", shared / "robots/panda_arm.urdf")
    assert "pinv: converged" in out and "solve_many: 1000/1000" in out


def test_bake_clip(shared, cli, tmp_path):
    svg = tmp_path / "feet.svg"
    out = run("bake_clip.py", shared / "models/Fox/Fox.glb", svg, env=dict(os.environ, MAREY_CLI=cli))
    assert "baked 200 frames" in out
    assert svg.read_text().lstrip().startswith("<")
