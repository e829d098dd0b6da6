"""Assets: the bindings give what `marey sample` gives, to float rounding."""
import json
import subprocess

import numpy as np
import pytest

import marey

MODELS = ["AnimatedMorphCube/AnimatedMorphCube.gltf", "AnimatedTriangle/AnimatedTriangle.gltf",
          "BoxAnimated/BoxAnimated.gltf", "CesiumMan/CesiumMan.glb", "Fox/Fox.glb",
          "InterpolationTest/InterpolationTest.gltf", "MorphPrimitivesTest/MorphPrimitivesTest.gltf",
          "RiggedFigure/RiggedFigure.glb", "RiggedSimple/RiggedSimple.glb",
          "SimpleMorph/SimpleMorph.gltf", "SimpleSkin/SimpleSkin.gltf",
          "SimpleSparseAccessor/SimpleSparseAccessor.gltf"]
TIMES = [-0.1, 0.0, 0.31, 0.77, 1.5, 100.0]


def close(a, b):
    """Equal to float rounding: both sides run the same float code, and the tool prints 9
    significant digits (a float round trip), so any difference beyond a few float epsilons
    of the magnitude is a real one."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    assert a.shape == b.shape
    tol = 4 * np.finfo(np.float32).eps * max(1.0, float(np.abs(b).max(initial=0)))
    np.testing.assert_allclose(a, b, rtol=0, atol=tol)


def cli_sample(cli, path, tmp_path, *extra):
    out = tmp_path / "sample.json"
    subprocess.run([cli, "sample", str(path), "--clip", "all", "--times", ",".join(map(str, TIMES)),
                    "-o", str(out), "-q", *extra], check=True)
    return json.loads(out.read_text())


@pytest.mark.parametrize("model", MODELS)
def test_matches_cli(shared, cli, tmp_path, model):
    path = shared / "models" / model
    ref = cli_sample(cli, path, tmp_path)
    a = marey.load(path)
    assert [n.name for n in a.nodes] == [n["name"] for n in ref["nodes"]]
    for c in ref["clips"]:
        clip = c["clip"]["index"] if c["clip"] else None
        times = [f["t"] for f in c["frames"]]
        W = a.sample_nodes(clip, np.array(times))
        P = a.sample_positions(clip, np.array(times))
        # The clip runtime gives marey_clip_sample's pose bit for bit (clip_runtime.h).
        Tr, R, S = a.sample_pose(clip, np.array(times))
        assert [(d.node, d.mesh, d.primitive, d.skinned, d.vertex_count) for d in a.drawn] == \
            [(p["node"], p["mesh"], p["primitive"], p["skinned"], p["vertexCount"]) for p in c["primitiveInfo"]]
        for f, frame in enumerate(c["frames"]):
            for node in frame["nodes"]:
                if node is None:
                    continue
                # The tool prints column-major matrices; ours are row-major.
                close(W[f, node["index"]], np.array(node["world"]).reshape(4, 4).T)
                i = node["index"]
                close(Tr[f, i], node["t"])
                close(R[f, i], node["r"])
                close(S[f, i], node["s"])
            assert len(frame["primitives"]) == len(P)
            for k, prim in enumerate(frame["primitives"]):
                close(P[k][f], np.array(prim["positions"]).reshape(-1, 3))


@pytest.mark.parametrize("model", ["CesiumMan/CesiumMan.glb", "RiggedFigure/RiggedFigure.glb"])
def test_dqs_matches_cli(shared, cli, tmp_path, model):
    path = shared / "models" / model
    ref = cli_sample(cli, path, tmp_path, "--skinning", "dqs")
    a = marey.load(path)
    c = ref["clips"][0]
    P = a.sample_positions(0, np.array([f["t"] for f in c["frames"]]), skinning="dqs")
    for f, frame in enumerate(c["frames"]):
        for k, prim in enumerate(frame["primitives"]):
            close(P[k][f], np.array(prim["positions"]).reshape(-1, 3))


def test_metadata_and_views(shared):
    a = marey.load(shared / "models/Fox/Fox.glb")
    assert a.format == "glb"
    assert [c.name for c in a.clips] == ["Survey", "Walk", "Run"]
    assert all(c.duration > 0 for c in a.clips)
    nodes = a.nodes
    assert all(n.parent < len(nodes) for n in nodes)
    prim = a.meshes[0].primitives[0]
    pos = prim.positions
    assert pos.shape == (prim.vertex_count, 3) and pos.dtype == np.float32
    assert not pos.flags.writeable
    del a  # the view keeps the asset alive
    assert np.isfinite(pos.sum())
    W = marey.load(shared / "models/Fox/Fox.glb").sample_nodes("Run", 0.25)
    assert W.shape == (len(nodes), 4, 4) and W.dtype == np.float32
    np.testing.assert_array_equal(W[:, 3], np.tile([0, 0, 0, 1], (len(nodes), 1)))


def test_scalar_and_array_times_agree(shared):
    a = marey.load(shared / "models/CesiumMan/CesiumMan.glb")
    t = np.linspace(0, a.clips[0].duration, 7)
    W = a.sample_nodes(0, t)
    for i, ti in enumerate(t):
        np.testing.assert_array_equal(W[i], a.sample_nodes(0, float(ti)))
    looped = a.sample_nodes(0, a.clips[0].duration + 0.1, loop=True)
    np.testing.assert_allclose(looped, a.sample_nodes(0, 0.1), atol=1e-4)


@pytest.mark.parametrize("ext", ["gltf", "glb", "bvh"])
def test_save_round_trip(shared, tmp_path, ext):
    a = marey.load(shared / "models/CesiumMan/CesiumMan.glb")
    out = tmp_path / ("out." + ext)
    a.save(out)
    b = marey.load(out)
    assert len(b.clips) == len(a.clips)
    if ext != "bvh":  # BVH keeps the skeleton and motion, in its own node layout
        close(b.sample_nodes(0, 0.5), a.sample_nodes(0, 0.5))


def test_save_obj(shared, tmp_path):
    a = marey.load(shared / "models/Fox/Fox.glb")
    a.save(tmp_path / "fox.obj")
    b = marey.load(tmp_path / "fox.obj")
    assert b.format == "obj"
    assert sum(p.vertex_count for m in b.meshes for p in m.primitives) > 0


def test_bad_arguments(shared):
    a = marey.load(shared / "models/Fox/Fox.glb")
    with pytest.raises(ValueError, match="clip"):
        a.sample_nodes("NoSuchClip", 0)
    with pytest.raises(ValueError, match="clip"):
        a.sample_nodes(7, 0)
    with pytest.raises(ValueError, match="^t"):
        a.sample_nodes(0, np.zeros((2, 2)))
    with pytest.raises(ValueError, match="skinning"):
        a.sample_positions(0, 0, skinning="xyz")
