"""floatbase against Pinocchio on the same URDFs, at random states (see conftest.py for the sampling).

The metric throughout is the largest relative error

    err(a, b) = max|a - b| / max(1, max|b|)

with ``a`` floatbase's result and ``b`` Pinocchio's, taken over all entries and over all states (>= 100 per
robot); each comparison must stay at or below ``TOL = 1e-13`` (measured: <= 8e-15), ABA's at or below
``ABA_TOL = 1e-10`` (measured: 2.4e-11; its error grows with the mass matrix's condition number).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest


TOL = 1e-13
ABA_TOL = 1e-10

REFS = {"world": pin.WORLD, "local": pin.LOCAL, "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


def rel_err(a, b) -> float:
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, f"shape {a.shape} != {b.shape}"
    if a.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


class Worst:
    """Tracks the worst error of a comparison over the states, and where it happened."""

    def __init__(self, what: str):
        self.what, self.err, self.where = what, 0.0, None

    def add(self, a, b, where) -> None:
        e = rel_err(a, b)
        if not e <= self.err:  # also catches NaN
            self.err, self.where = e, where

    def check(self, tol: float = TOL) -> None:
        assert self.err <= tol, f"{self.what}: largest relative error {self.err:.3e} > {tol:g} at {self.where}"


def test_structure(robot):
    m, pm = robot.fb, robot.pm
    assert (m.nq, m.nv) == (pm.nq, pm.nv)
    assert list(m.joint_names) == list(pm.names[1:])
    assert abs(m.total_mass - pin.computeTotalMass(pm)) <= 1e-12 * max(1.0, m.total_mass)
    assert rel_err(m.gravity, pm.gravity.linear) == 0.0
    pin_frames = {f.name for f in pm.frames}
    missing = sorted(n for n in pin_frames if n not in set(m.frame_names))
    assert not missing, f"frames Pinocchio has and floatbase lacks: {missing}"


def test_limits(robot):
    m, pm = robot.fb, robot.pm
    # Joint coordinates only: the free flyer's bounds are a convention, not data of the URDF.
    nq0 = 7 if m.has_floating_base else 0
    nv0 = 6 if m.has_floating_base else 0
    np.testing.assert_array_equal(m.lower_limits[nq0:], pm.lowerPositionLimit[nq0:])
    np.testing.assert_array_equal(m.upper_limits[nq0:], pm.upperPositionLimit[nq0:])
    np.testing.assert_array_equal(m.velocity_limits[nv0:], pm.velocityLimit[nv0:])
    np.testing.assert_array_equal(m.effort_limits[nv0:], pm.effortLimit[nv0:])


def test_neutral(robot):
    np.testing.assert_array_equal(robot.fb.neutral(), pin.neutral(robot.pm))


def test_nao_builtin_is_its_urdf_plus_what_it_declares():
    """`Model.nao()` has exactly the kinematic tree and inertias of its URDF text (which the NAO
    comparisons load in Pinocchio: names, mass, RNEA and CRBA bit for bit), and on top of it declares the
    one hip yaw-pitch motor (25 actuators of the URDF's 26), the IMU, the force pads and the standing pose:
    the URDF's model with those declarations has the same sensors, coupling and actuators."""
    import floatbase as fb

    m, m2 = fb.Model.nao(), fb.Model.from_urdf(fb.nao_urdf_path())
    assert m2.joint_names == m.joint_names and m2.frame_names == m.frame_names
    assert m2.total_mass == m.total_mass
    assert (m.nu, m2.nu) == (25, 26) and m2.couplings == [] and m2.sensors["imu"] is None
    declared = fb.Model.from_urdf(fb.nao_urdf_path())
    declared.declare_coupling("LHipYawPitch", "RHipYawPitch", multiplier=1.0, offset=0.0)
    declared.declare_nao_sensors()
    assert declared.nu == m.nu and declared.couplings == m.couplings
    assert declared.sensors["imu"] == m.sensors["imu"] and declared.sensors["force_pads"] == m.sensors["force_pads"]
    np.testing.assert_array_equal(declared.sensors["standing"], m.sensors["standing"])
    for seed in range(10):
        q = m.random_configuration(seed=seed)
        v = np.linspace(-1, 1, m.nv)
        np.testing.assert_array_equal(m2.rnea(q, v, v), m.rnea(q, v, v))
        np.testing.assert_array_equal(m2.crba(q), m.crba(q))


def test_crba(robot):
    w = Worst("crba")
    for k, (q, v, a, tau) in enumerate(robot.states):
        M = pin.crba(robot.pm, robot.pd, q)
        M = np.triu(M) + np.triu(M, 1).T  # Pinocchio fills the upper triangle
        ours = robot.fb.crba(q)
        w.add(ours, M, k)
        assert np.array_equal(ours, ours.T), "M must be exactly symmetric"
    w.check()


def test_rnea(robot):
    w = Worst("rnea")
    for k, (q, v, a, tau) in enumerate(robot.states):
        w.add(robot.fb.rnea(q, v, a), pin.rnea(robot.pm, robot.pd, q, v, a), k)
    w.check()


def test_nle(robot):
    w = Worst("nle")
    wg = Worst("nle at v = 0 (gravity)")
    for k, (q, v, a, tau) in enumerate(robot.states):
        w.add(robot.fb.nle(q, v), pin.nonLinearEffects(robot.pm, robot.pd, q, v), k)
        wg.add(robot.fb.nle(q, 0 * v), pin.computeGeneralizedGravity(robot.pm, robot.pd, q), k)
    w.check()
    wg.check()


def test_aba(robot):
    w = Worst("aba")
    for k, (q, v, a, tau) in enumerate(robot.states):
        w.add(robot.fb.aba(q, v, tau), pin.aba(robot.pm, robot.pd, q, v, tau), k)
    w.check(ABA_TOL)


def test_com(robot):
    w, wj = Worst("com"), Worst("com_jacobian")
    for k, (q, v, a, tau) in enumerate(robot.states):
        w.add(robot.fb.com(q), pin.centerOfMass(robot.pm, robot.pd, q), k)
        wj.add(robot.fb.com_jacobian(q), pin.jacobianCenterOfMass(robot.pm, robot.pd, q), k)
    w.check()
    wj.check()


def test_frame_placements(robot):
    """Every frame the two models share: one at a time and all at once."""
    names = robot.frame_names()
    ids = [robot.pm.getFrameId(n) for n in names]
    ours_index = [robot.fb.frame_names.index(n) for n in names]
    w1, wall = Worst("frame_placement"), Worst("frame_placements")
    step = max(1, len(robot.states) // 25)  # one-at-a-time on a subset: frames x states calls
    for k, (q, v, a, tau) in enumerate(robot.states):
        pin.framesForwardKinematics(robot.pm, robot.pd, q)
        ref = np.array([robot.pd.oMf[i].homogeneous for i in ids])
        allp = robot.fb.frame_placements(q)
        wall.add(allp[ours_index], ref, k)
        if k % step == 0:
            for n, r in zip(names, ref):
                w1.add(robot.fb.frame_placement(q, n), r, (k, n))
    w1.check()
    wall.check()


@pytest.mark.parametrize("reference", list(REFS))
def test_frame_jacobians(robot, reference):
    frames = robot.sample_frames(6)
    w = Worst(f"frame_jacobian({reference})")
    for k, (q, v, a, tau) in enumerate(robot.states):
        for n in frames:
            fid = robot.pm.getFrameId(n)
            J = pin.computeFrameJacobian(robot.pm, robot.pd, q, fid, REFS[reference])
            w.add(robot.fb.frame_jacobian(q, n, reference=reference), J, (k, n))
    w.check()


@pytest.mark.parametrize("reference", list(REFS))
def test_frame_jacobian_drift(robot, reference):
    """J̇ q̇ against the frame acceleration at zero joint acceleration (classical one for LWA)."""
    frames = robot.sample_frames(6)
    w = Worst(f"frame_jacobian_drift({reference})")
    for k, (q, v, a, tau) in enumerate(robot.states):
        pin.forwardKinematics(robot.pm, robot.pd, q, v, 0 * v)
        for n in frames:
            fid = robot.pm.getFrameId(n)
            if reference == "local_world_aligned":
                ref = pin.getFrameClassicalAcceleration(robot.pm, robot.pd, fid, pin.LOCAL_WORLD_ALIGNED)
            else:
                ref = pin.getFrameAcceleration(robot.pm, robot.pd, fid, REFS[reference])
            w.add(robot.fb.frame_jacobian_drift(q, v, n, reference=reference), ref.vector, (k, n))
    w.check()


@pytest.mark.parametrize("reference", ["world", "local"])
def test_frame_jacobian_drift_vs_time_variation(robot, reference):
    """Cross-check: J̇ q̇ = getFrameJacobianTimeVariation(...) @ v."""
    frames = robot.sample_frames(6)
    w = Worst(f"frame_jacobian_drift({reference}) vs dJ v")
    for k, (q, v, a, tau) in enumerate(robot.states):
        pin.computeJointJacobiansTimeVariation(robot.pm, robot.pd, q, v)
        pin.updateFramePlacements(robot.pm, robot.pd)
        for n in frames:
            fid = robot.pm.getFrameId(n)
            dJ = pin.getFrameJacobianTimeVariation(robot.pm, robot.pd, fid, REFS[reference])
            w.add(robot.fb.frame_jacobian_drift(q, v, n, reference=reference), dJ @ v, (k, n))
    w.check()


def _same_quaternion_sign(q, ref, pm):
    """Flips floatbase's quaternions to Pinocchio's hemisphere (q and -q are the same rotation)."""
    q = q.copy()
    for j in pm.joints[1:]:
        if j.nq == 7:  # a free flyer
            s = slice(j.idx_q + 3, j.idx_q + 7)
            if np.dot(q[s], ref[s]) < 0:
                q[s] = -q[s]
    return q


def test_integrate_difference(robot):
    wi, wd = Worst("integrate"), Worst("difference")
    states = robot.states
    for k, (q, v, a, tau) in enumerate(states):
        q1 = states[(k + 1) % len(states)][0]
        ref = pin.integrate(robot.pm, q, v * 0.3)
        wi.add(_same_quaternion_sign(robot.fb.integrate(q, v, 0.3), ref, robot.pm), ref, k)
        wd.add(robot.fb.difference(q, q1), pin.difference(robot.pm, q, q1), k)
    wi.check()
    wd.check(1e-8)  # log of SE(3) near pi loses digits in both libraries
