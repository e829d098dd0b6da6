"""Robots: FK, Jacobian and IK on the three URDF arms of the IK benchmark."""
import numpy as np
import pytest

import marey

ROBOTS = [("panda_arm.urdf", "panda_link0", "panda_link8"), ("ur5.urdf", "base_link", "tool0"),
          ("iiwa14.urdf", "base", "iiwa_link_ee")]
COUNT = 300


@pytest.fixture(params=ROBOTS, ids=lambda r: r[0].split(".")[0])
def chain(request, shared):
    path = shared / "robots" / request.param[0]
    if not path.exists():
        pytest.skip("%s not found" % path)
    return marey.Chain.from_urdf(path, base=request.param[1], tip=request.param[2])


def random_q(ch, rng, n):
    lo, hi = ch.limits.T
    lo, hi = np.where(np.isfinite(lo), lo, -np.pi), np.where(np.isfinite(hi), hi, np.pi)
    return rng.uniform(lo, hi, size=(n, ch.dof))


def rotation_angle(a, b):
    c = (np.trace(a[:3, :3].T @ b[:3, :3]) - 1) / 2
    return float(np.arccos(np.clip(c, -1, 1)))


def test_metadata(chain):
    assert chain.dof == len(chain.joint_names) >= 6
    assert chain.limits.shape == (chain.dof, 2)
    assert np.all(chain.limits[:, 0] <= chain.limits[:, 1])


def test_jacobian_is_the_derivative_of_fk(chain):
    q = random_q(chain, np.random.default_rng(3), 1)[0]
    J = chain.jacobian(q)
    assert J.shape == (6, chain.dof)
    # Central differences: error O(h²) ~ 1e-12 plus rounding ~ 1e-16 / h ~ 1e-10.
    h = 1e-6
    for i in range(chain.dof):
        dq = np.zeros(chain.dof)
        dq[i] = h
        d = (chain.fk(q + dq)[:3, 3] - chain.fk(q - dq)[:3, 3]) / (2 * h)
        np.testing.assert_allclose(J[:3, i], d, atol=1e-7)


def success(chain, targets, q, ok):
    """The benchmark's judgement: 1e-5 m, 1e-4 rad and within the limits, measured again."""
    good = np.zeros(len(q), bool)
    for k in range(len(q)):
        T = chain.fk(q[k])
        within = np.all(q[k] >= chain.limits[:, 0] - 1e-9) and np.all(q[k] <= chain.limits[:, 1] + 1e-9)
        good[k] = (np.linalg.norm(T[:3, 3] - targets[k][:3, 3]) < 1e-5 and
                   rotation_angle(T, targets[k]) < 1e-4 and within)
    assert np.all(good[ok]), "a solve reported ok but misses its target"
    return good.mean()


@pytest.mark.parametrize("solver", ["auto", "pinv"])
def test_success_rate_matches_the_benchmark(chain, solver):
    rng = np.random.default_rng(20240501)
    goals = random_q(chain, rng, COUNT)
    targets = np.stack([chain.fk(g) for g in goals])
    seeds = random_q(chain, rng, COUNT)
    q, ok = chain.solve_many(targets, q0=seeds, solver=solver)
    ours = success(chain, targets, q, ok)
    bench = chain.trials(COUNT, seed=7, solver=solver)["success_rate"]
    # Two independent samples of COUNT trials: the standard error of a difference of
    # rates p is sqrt(2 p (1 - p) / COUNT) <= 0.041; 0.12 is about three of them.
    assert abs(ours - bench) <= 0.12, (ours, bench)
    if solver == "auto":
        assert ours >= 0.95


def test_solve_honours_limits_and_seed(chain):
    rng = np.random.default_rng(11)
    goal = random_q(chain, rng, 1)[0]
    T = chain.fk(goal)
    q, ok = chain.solve(T, q0=random_q(chain, rng, 1)[0], solver="auto")
    assert ok
    assert np.all(q >= chain.limits[:, 0] - 1e-9) and np.all(q <= chain.limits[:, 1] + 1e-9)
    np.testing.assert_allclose(chain.fk(q)[:3, 3], T[:3, 3], atol=1e-5)


def test_solve_many_is_independent_of_threads(chain):
    rng = np.random.default_rng(5)
    targets = np.stack([chain.fk(g) for g in random_q(chain, rng, 64)])
    seeds = random_q(chain, rng, 64)
    q1, ok1 = chain.solve_many(targets, q0=seeds, solver="dls", threads=1)
    q4, ok4 = chain.solve_many(targets, q0=seeds, solver="dls", threads=4)
    np.testing.assert_array_equal(q1, q4)
    np.testing.assert_array_equal(ok1, ok4)
    q, ok = chain.solve(targets[3], q0=seeds[3], solver="dls")
    np.testing.assert_array_equal(q, q1[3])


def test_bad_arguments(chain):
    with pytest.raises(ValueError, match="^q"):
        chain.fk(np.zeros(chain.dof + 1))
    with pytest.raises(ValueError, match="target"):
        chain.solve(np.eye(3))
    with pytest.raises(ValueError, match="targets"):
        chain.solve_many(np.eye(4))
    with pytest.raises(ValueError, match="solver"):
        chain.solve(np.eye(4), solver="newton")


def test_default_base_and_tip(shared):
    # The root link and the deepest leaf: the whole arm.
    ch = marey.Chain.from_urdf(shared / "robots/ur5.urdf")
    assert ch.dof == 6 and ch.joint_names[0] == "shoulder_pan_joint"
    with pytest.raises(marey.ArgumentError, match="nope"):
        marey.Chain.from_urdf(shared / "robots/ur5.urdf", base="nope")
