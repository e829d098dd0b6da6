"""Lower-level pieces: rotations and the skinning kernels over caller arrays."""
import numpy as np
import pytest

import marey


def test_euler_quaternion_round_trip():
    rng = np.random.default_rng(1)
    # Tait-Bryan middle angle inside (-π/2, π/2), away from the gimbal lock.
    e = rng.uniform([-3, -1.4, -3], [3, 1.4, 3], size=(100, 3)).astype(np.float32)
    for order in ("XYZ", "ZYX", "YXZ"):
        q = marey.euler_to_quat(e, order)
        assert q.shape == (100, 4)
        np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-6)
        # Angles from float rotations: ~1e-6 rad; near the lock the error grows as 1/cos b.
        np.testing.assert_allclose(marey.quat_to_euler(q, order), e, atol=5e-5)


def test_quat_to_matrix_and_slerp():
    q = marey.euler_to_quat(np.array([0, 0, np.pi / 2], np.float32), "XYZ")
    R = marey.quat_to_matrix(q)
    np.testing.assert_allclose(R @ [1, 0, 0], [0, 1, 0], atol=1e-6)
    ident = np.array([0, 0, 0, 1], np.float32)
    half = marey.quat_slerp(ident, q, 0.5)
    np.testing.assert_allclose(marey.quat_to_euler(half, "XYZ"), [0, 0, np.pi / 4], atol=1e-6)
    with pytest.raises(ValueError, match="order"):
        marey.euler_to_quat(np.zeros(3, np.float32), "XQZ")


def test_skin_lbs_and_dqs():
    rng = np.random.default_rng(2)
    V = 50
    pos = rng.normal(size=(V, 3)).astype(np.float32)
    joints = rng.integers(0, 2, size=(V, 2)).astype(np.uint16)
    w = rng.uniform(size=(V, 2)).astype(np.float32)
    w /= w.sum(axis=1, keepdims=True)
    M = np.tile(np.eye(4, dtype=np.float32), (2, 1, 1))
    M[:, :3, 3] = [[1, 2, 3], [1, 2, 3]]
    for method in ("lbs", "dqs"):
        out = marey.skin(pos, joints, w, M, method=method)
        np.testing.assert_allclose(out, pos + [1, 2, 3], atol=1e-5)
    # In place on a strided view: rows of an interleaved (V, 6) buffer.
    buf = np.zeros((V, 6), np.float32)
    buf[:, :3] = pos
    view = buf[:, :3]
    assert marey.skin(view, joints, w, M, out=view) is view
    np.testing.assert_allclose(buf[:, :3], pos + [1, 2, 3], atol=1e-5)
    np.testing.assert_array_equal(buf[:, 3:], 0)


def test_skin_order():
    # Vertices whose influences name the same joints in other orders, interleaved: the
    # order groups them by joint tuple (stably), the influences come back sorted by joint,
    # and skinning the reordered mesh gives each vertex's own result in its new place.
    rng = np.random.default_rng(5)
    V, K = 160, 4
    sets = np.array([[0, 1, 2, 3], [2, 3, 4, 5]], np.uint16)
    joints = np.empty((V, K), np.uint16)
    for v in range(V):
        joints[v] = rng.permutation(sets[v % 2])
    w = rng.uniform(0.1, 1, size=(V, K)).astype(np.float32)
    w /= w.sum(axis=1, keepdims=True)
    order, oj, ow = marey.skin_order(joints, w)
    assert order.dtype == np.uint32 and oj.dtype == np.uint16 and ow.dtype == np.float32
    np.testing.assert_array_equal(np.sort(order), np.arange(V))
    np.testing.assert_array_equal(order[:80], np.arange(0, V, 2))  # the first set, in file order
    np.testing.assert_array_equal(oj[:80], np.tile(sets[0], (80, 1)))
    np.testing.assert_array_equal(oj[80:], np.tile(sets[1], (80, 1)))
    for i in (0, 7, 100):  # the same (joint, weight) pairs
        src = order[i]
        assert dict(zip(oj[i].tolist(), ow[i].tolist())) == dict(zip(joints[src].tolist(), w[src].tolist()))
    pos = rng.normal(size=(V, 3)).astype(np.float32)
    M = np.tile(np.eye(4, dtype=np.float32), (6, 1, 1))
    M[:, :3, 3] = rng.normal(size=(6, 3))
    a = marey.skin(pos, joints, w, M)
    b = marey.skin(pos[order], oj, ow, M)
    np.testing.assert_allclose(b, a[order], atol=1e-5)
    with pytest.raises(ValueError, match="joints"):
        marey.skin_order(joints, w[:, :3])


def test_skin_rejects_bad_arrays():
    pos = np.zeros((4, 3), np.float32)
    j = np.zeros((4, 1), np.uint16)
    w = np.ones((4, 1), np.float32)
    M = np.eye(4, dtype=np.float32)[None]
    with pytest.raises(ValueError, match="positions"):
        marey.skin(np.zeros((4, 2), np.float32), j, w, M)
    with pytest.raises(ValueError, match="joints"):
        marey.skin(pos, np.zeros((3, 1), np.uint16), w, M)
    with pytest.raises(ValueError, match="matrices"):
        marey.skin(pos, j, w, np.eye(3, dtype=np.float32)[None])
    with pytest.raises(ValueError, match="out"):
        marey.skin(pos, j, w, M, out=np.zeros((4, 3), np.float64))
    with pytest.raises(marey.Error):
        marey.skin(pos, np.full((4, 1), 9, np.uint16), w, M)  # a joint outside the palette


def test_curves():
    t = np.array([0, 1, 2], np.float32)
    v = np.array([0, 1, 0], np.float32)
    # Catmull-Rom: the middle tangent is the secant of its neighbours (0), the ends the
    # secant of their one interval (±1); Hermite at u = 1/2 gives (P+Q)/2 + Δt(v−w)/8.
    tin, tout = marey.curve_tangents(t, v)
    np.testing.assert_array_equal(tout, [1, 0, -1])
    np.testing.assert_array_equal(tin, tout)
    np.testing.assert_allclose(marey.curve_eval(t, v, 0.5), 0.5 + 1 / 8, rtol=1e-6)
    np.testing.assert_allclose(marey.curve_eval(t, v, [0.5, 1.5], interp="linear"), [0.5, 0.5])
    value, d = marey.curve_eval(t, v, [0.0, 1.0, 2.0], derivative=True)
    np.testing.assert_allclose(d, tout, atol=1e-6)
    two = marey.curve_eval(t, np.stack([v, 2 * v], axis=1), [0.5, 2.5], post="cycle")
    assert two.shape == (2, 2)
    np.testing.assert_allclose(two[1], two[0], rtol=1e-6)
    with pytest.raises(marey.Error, match="key 1"):
        marey.curve_eval([1, 0], [0, 1], 0.5)
    with pytest.raises(ValueError, match="interp"):
        marey.curve_eval(t, v, 0.5, interp="cubic")


def test_deformers():
    p = np.array([[1, 0, 0.0], [1, 0, 1.0]], np.float32)
    # A twist of π/2 over z in [0, 1] turns the point at z = 1 by π/2 and leaves z = 0.
    out = marey.deform(p, "twist", amount=np.pi / 2)
    np.testing.assert_allclose(out, [[1, 0, 0], [0, 1, 1]], atol=1e-6)
    buf = np.zeros((2, 4), np.float32)
    buf[:, :3] = p
    marey.deform(buf[:, :3], "squash", amount=2.0, out=buf[:, :3])
    assert buf[1, 2] != 1 and np.all(buf[:, 3] == 0)
    with pytest.raises(marey.Error, match="axis"):
        marey.deform(p, "twist", axis=(0, 0, 0))
    with pytest.raises(ValueError, match="kind"):
        marey.deform(p, "melt")


@pytest.mark.parametrize("method", ["euclid", "heat", "geodesic"])
def test_weights_on_a_bar(method):
    # A bar along x from 0 to 2 (a strip of quads in the xy plane) and two bones along it:
    # the vertices near each end belong to that end's bone.
    xs = np.linspace(0, 2, 21, dtype=np.float32)
    pos = np.array([[x, y, 0] for x in xs for y in (0.0, 0.1)], np.float32)
    tris = []
    for i in range(len(xs) - 1):
        a, b, c, d = 2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3
        tris += [[a, c, b], [b, c, d]]
    bones = np.array([[[0, 0.05, 0], [1, 0.05, 0]], [[1, 0.05, 0], [2, 0.05, 0]]], np.float32)
    j, w = marey.weights(pos, np.array(tris, np.uint32), bones, joints=[3, 7], method=method,
                         max_influences=2)
    assert j.shape == w.shape == (len(pos), 2) and j.dtype == np.uint16
    np.testing.assert_allclose(w.sum(axis=1), 1, atol=1e-5)
    first = j[0][np.argmax(w[0])], j[-1][np.argmax(w[-1])]
    assert first == (3, 7)
    with pytest.raises(ValueError, match="bones"):
        marey.weights(pos, np.array(tris, np.uint32), bones[:, 0])


@pytest.mark.parametrize("basis", ["bernstein", "bspline"])
def test_ffd(basis):
    rng = np.random.default_rng(4)
    p = rng.uniform(0.1, 0.9, size=(40, 3)).astype(np.float32)
    g = marey.lattice_rest([0, 0, 0], [1, 1, 1], divisions=(3, 3, 3), basis=basis)
    assert g.shape == (4, 4, 4, 3)
    np.testing.assert_allclose(g[3, 0, 0], [1, 0, 0], atol=1e-6)  # indexed [i, j, k] along x, y, z
    # At rest the map is the identity (linear precision), to float rounding.
    np.testing.assert_allclose(marey.ffd(p, g, [0, 0, 0], [1, 1, 1], basis=basis), p, atol=1e-5)
    # Moving every control point by d moves every point inside by d (partition of unity).
    moved = marey.ffd(p, g + np.float32([0.5, 0, 0]), [0, 0, 0], [1, 1, 1], basis=basis)
    np.testing.assert_allclose(moved - p, np.tile([0.5, 0, 0], (len(p), 1)), atol=1e-5)
    with pytest.raises(ValueError, match="control"):
        marey.ffd(p, g[..., :2], [0, 0, 0], [1, 1, 1])
