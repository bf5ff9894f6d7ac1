"""Bad input to the controller and task bindings raises ValueError naming the problem (never a crash)."""

from __future__ import annotations

import numpy as np
import pytest

import floatbase as fb


@pytest.fixture(scope="module")
def state():
    m = fb.Model.nao()
    sim = fb.Sim(m)
    sim.reset()
    return m, sim.q, sim.v


def nan_at(x, i=0):
    y = np.array(x, dtype=float)
    y[i] = np.nan
    return y


def test_inverse_dynamics_arguments(state):
    m, q, v = state
    a = np.zeros(m.nv)
    cases = [
        (lambda: fb.qr_law(m, q[:-1], v, a), r"q must have shape \(33,\), got \(32,\)"),
        (lambda: fb.qr_law(m, q, v[:-1], a), r"v must have shape \(32,\)"),
        (lambda: fb.qr_law(m, q, v, nan_at(a)), "qdd_ref contains NaN"),
        (lambda: fb.qr_law(m, q, v, a, ["l_sole", "nose"]), "contacts: unknown frame 'nose'"),
        (lambda: fb.qr_law(m, q, v, a, ["l_sole", "l_sole"]), "listed twice"),
        (lambda: fb.qr_law(m, q, v, a, ["l_sole", "LAnkleRoll"]), "same body"),
        (lambda: fb.qr_law(m, q, v, a, ["universe"]), "fixed to the world"),
        (lambda: fb.qr_law(m, q, v, a, [1, 2]), "contacts"),
        (lambda: fb.qr_law(m, q, v, a, armature=-1.0), "armature must be >= 0"),
        (lambda: fb.qr_law(m, q, v, a, armature=np.zeros(3)), r"armature must have shape \(25,\)"),
        (lambda: fb.qr_law(m, nan_at(q, 3), v, a), "^q contains NaN or inf$"),
        (lambda: fb.force_law(m, q, v, a, np.zeros(6)), r"lambda_ must have shape \(12,\)"),
        (lambda: fb.force_law(m, q, v, a, nan_at(np.zeros(12))), "lambda_ contains NaN"),
        (lambda: fb.project_consistent(m, q, v, np.zeros(3)), "qdd must have shape"),
        (lambda: fb.contact_jacobian(m, q, "nose"), "unknown frame 'nose'"),
        (lambda: fb.contact_drift(m, q, np.full(m.nv, np.inf)), "v contains NaN or inf"),
    ]
    for f, msg in cases:
        with pytest.raises(ValueError, match=msg):
            f()
    q2 = q.copy()
    q2[3:7] = [0, 0, 0, 2.0]
    with pytest.raises(ValueError, match="unit norm"):
        fb.qr_law(m, q2, v, a)
    # Empty contact list and a single name are fine.
    assert fb.qr_law(m, q, v, a, [])["lambda"].shape == (0,)
    assert fb.contact_jacobian(m, q, "l_sole").shape == (6, m.nv)


def test_operational_space_arguments(state):
    m, q, v = state
    with pytest.raises(ValueError, match="unknown frame 'nose'"):
        fb.OperationalSpace(m, "nose")
    with pytest.raises(ValueError, match="fixed to the world"):
        fb.OperationalSpace(m, "universe")
    with pytest.raises(ValueError, match="rows must be 'position'"):
        fb.OperationalSpace(m, "l_wrist", "velocity")
    with pytest.raises(ValueError, match="rows: row indices must be in 0..6"):
        fb.OperationalSpace(m, "l_wrist", [0, 7])
    with pytest.raises(ValueError, match="listed twice"):
        fb.OperationalSpace(m, "l_wrist", [1, 1])
    with pytest.raises(ValueError, match="rows must not be empty"):
        fb.OperationalSpace(m, "l_wrist", [])
    with pytest.raises(ValueError, match="damping must be >= 0"):
        fb.OperationalSpace(m, "l_wrist", damping=-0.1)
    osc = fb.OperationalSpace(m, "l_wrist", "position")
    with pytest.raises(ValueError, match=r"call update\(q, v\) first"):
        osc.control([0, 0, 0])
    with pytest.raises(ValueError, match=r"v must have shape"):
        osc.update(q, v[:3])
    osc.update(q, v)
    with pytest.raises(ValueError, match="target_position .* is required"):
        osc.control()
    with pytest.raises(ValueError, match="target_position must have shape"):
        osc.control([0, 0])
    with pytest.raises(ValueError, match="target_rotation given"):
        osc.control([0, 0, 0], target_rotation=np.eye(3))
    with pytest.raises(ValueError, match=r"target_velocity must have shape \(3,\)"):
        osc.control([0, 0, 0], [1, 2])
    with pytest.raises(ValueError, match="kp and kd must be >= 0"):
        osc.control([0, 0, 0], kp=-1.0)
    with pytest.raises(ValueError, match="kd contains NaN"):
        osc.control([0, 0, 0], kd=[1.0, np.nan, 1.0])
    with pytest.raises(ValueError, match=r"tau_null must have shape \(32,\)"):
        osc.control([0, 0, 0], tau_null=np.zeros(3))
    with pytest.raises(ValueError, match=r"xdd_ref must have shape \(3,\)"):
        osc.torque_for(np.zeros(6))
    with pytest.raises(ValueError, match="tau must have shape"):
        osc.project_null(np.zeros(3))
    ori = fb.OperationalSpace(m, "l_wrist", "orientation")
    ori.update(q, v)
    with pytest.raises(ValueError, match="target_rotation must be a rotation matrix"):
        ori.control(target_rotation=2 * np.eye(3))
    with pytest.raises(ValueError, match=r"target_rotation must have shape \(3, 3\)"):
        ori.control(target_rotation=np.eye(4))
    with pytest.raises(ValueError, match="target_position given"):
        ori.control([0, 0, 0], target_rotation=np.eye(3))


def test_cog_ik_and_balance_controller_arguments(state):
    m, q, v = state
    with pytest.raises(ValueError, match=r"q0 must have shape"):
        fb.CogIk(m, q[:5])
    with pytest.raises(ValueError, match="accel_filter must be"):
        fb.CogIk(m, q, accel_filter=0.0)
    with pytest.raises(ValueError, match="com_gain must be"):
        fb.CogIk(m, q, com_gain=float("nan"))
    # Finite inputs so far out of range that the law overflows: an error, not NaN torques; reset() recovers.
    sim = fb.Sim(m)
    sim.reset()
    ctrl = fb.BalanceController(m, sim.q)
    with pytest.raises(ValueError, match="the law's torques are not finite: .* reset\\(q\\) the controller"):
        ctrl.compute(sim.q, sim.v, np.full(3, 1e300))
    ctrl.reset(sim.q)
    assert np.isfinite(ctrl.compute(sim.q, sim.v, m.com(sim.q))).all()
    # A bool is no gain or time step (it would be taken as 1.0 or 0.0).
    for make, says in ((lambda: fb.CogIk(m, q, com_gain=True), "^com_gain must be a number, got a bool$"),
                       (lambda: fb.CogIk(m, q, accel_filter=False), "^accel_filter must be a number, got a bool$"),
                       (lambda: fb.CogIk(m, q).step(np.zeros(3), dt=True), "^dt must be a number, got a bool$"),
                       (lambda: m.integrate(q, np.zeros(m.nv), True), "^dt must be a number, got a bool$")):
        with pytest.raises(ValueError, match=says):
            make()
    ik = fb.CogIk(m, q)
    c = m.com(q)
    with pytest.raises(ValueError, match=r"com must have shape \(3,\)"):
        ik.step(c[:2])
    with pytest.raises(ValueError, match="dt must be in"):
        ik.step(c, dt=0.0)
    with pytest.raises(ValueError, match="contacts: unknown frame"):
        ik.step(c, contacts=["foot"])
    with pytest.raises(ValueError, match="joints: unknown joint 'Knee'"):
        ik.step(c, joints={"Knee": 0.1})
    with pytest.raises(ValueError, match="not a 1-DoF joint"):
        ik.step(c, joints={"root_joint": 0.1})
    with pytest.raises(ValueError, match="joints must be a dict"):
        ik.step(c, joints=[1, 2])
    with pytest.raises(ValueError, match="com_vel contains NaN"):
        ik.step(c, [np.nan, 0, 0])

    with pytest.raises(TypeError, match=r"^BalanceController\(\) got an unexpected keyword argument 'kq' \(accepted: kp, kd"):
        fb.BalanceController(m, q, kq=1.0)
    with pytest.raises(ValueError, match="kp must be >= 0"):
        fb.BalanceController(m, q, kp=-1.0)
    with pytest.raises(ValueError, match="coulomb_velocity must be > 0"):
        fb.BalanceController(m, q, coulomb_velocity=0.0)
    with pytest.raises(ValueError, match="kd must be a number"):
        fb.BalanceController(m, q, kd="fast")
    fixed = fb.Model.from_urdf(fb.nao_urdf_path(), floating_base=False)
    with pytest.raises(ValueError, match="floating-base"):
        fb.BalanceController(fixed, fixed.neutral())
    ctrl = fb.BalanceController(m, q, kp=300.0)
    assert ctrl.gains["kp"] == 300.0
    with pytest.raises(ValueError, match="contacts: unknown contact 'l_foot'"):
        ctrl.compute(q, v, c, contacts={"l_foot": True})
    with pytest.raises(ValueError, match=r"contacts\['r_sole'\] must be True or False"):
        ctrl.compute(q, v, c, contacts={"r_sole": "yes"})
    with pytest.raises(ValueError, match=r"joints\['LKneePitch'\] must have shape \(2,\)"):
        ctrl.compute(q, v, c, joints={"LKneePitch": 0.3})
    with pytest.raises(ValueError, match=r"frames\['l_sole'\] needs a 'position'"):
        ctrl.compute(q, v, c, frames={"l_sole": {}})
    with pytest.raises(ValueError, match="unknown key 'pos'"):
        ctrl.compute(q, v, c, frames={"l_sole": {"pos": [0, 0, 0]}})
    with pytest.raises(ValueError, match="frames: unknown frame 'x'"):
        ctrl.compute(q, v, c, frames={"x": {"position": [0, 0, 0]}})
    with pytest.raises(ValueError, match="q contains NaN"):
        ctrl.compute(nan_at(q, 10), v, c)
    # A list of active soles works like the dict.
    tau = ctrl.compute(q, v, c, contacts=["r_sole"])
    assert ctrl.contacts == {"l_sole": False, "r_sole": True} and tau.shape == (25,)
    # The law and its measurements are arguments of the tick: no silent fall back to the QR law.
    with pytest.raises(ValueError, match=r"^law must be 'qr' or 'force', got 'fast'"):
        ctrl.compute(q, v, c, law="fast")
    with pytest.raises(ValueError, match=r"^measured: law='force' needs the measured wrenches of the active soles, an array of shape \(12,\)"):
        ctrl.compute(q, v, c, law="force")
    with pytest.raises(ValueError, match=r"^measured must have shape \(6,\), got \(12,\)"):
        ctrl.compute(q, v, c, contacts=["l_sole"], law="force", measured=np.zeros(12))
    with pytest.raises(ValueError, match=r"^measured: only law='force' reads measured wrenches"):
        ctrl.compute(q, v, c, measured=np.zeros(12))
    with pytest.raises(ValueError, match="measured contains NaN"):
        ctrl.compute(q, v, c, law="force", measured=nan_at(np.zeros(12)))
    with pytest.raises(ValueError, match=r"^posture_offset must have shape \(33,\), got \(26,\)"):
        ctrl.compute(q, v, c, posture_offset=np.zeros(26))
    with pytest.raises(TypeError, match="unexpected keyword argument 'wrenches'"):
        ctrl.compute(q, v, c, wrenches=np.zeros(12))
    assert ctrl.contacts == {"l_sole": False, "r_sole": True}, "a rejected call changes nothing"


def test_support_geometry_arguments():
    with pytest.raises(ValueError, match=r"^points must have shape \(n, 2\), got \(3,\)"):
        fb.convex_hull([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="points contains NaN"):
        fb.convex_hull([[0.0, 0.0], [np.nan, 1.0]])
    with pytest.raises(ValueError, match="points must be an array of float64"):
        fb.convex_hull([["a", "b"]])
    with pytest.raises(ValueError, match=r"^point must have shape \(2,\)"):
        fb.polygon_margin([[0, 0], [1, 0], [0, 1]], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"^polygon must have shape \(n, 2\)"):
        fb.polygon_margin([[[0, 0]]], [0.0, 0.0])


def test_task_and_run_arguments(state):
    m, q, _ = state
    with pytest.raises(TypeError, match=r"^BalanceTask\(\) got an unexpected keyword argument 'balance' \(accepted: "):
        fb.BalanceTask(m, q, balance=3.0)
    with pytest.raises(ValueError, match="balance_time must be >= 0"):
        fb.BalanceTask(m, q, balance_time=-1.0)
    with pytest.raises(ValueError, match="shift_time must be finite"):
        fb.BalanceTask(m, q, shift_time=float("inf"))
    with pytest.raises(ValueError, match="each entry of sides must be 'left' or 'right', got 'up'"):
        fb.BalanceTask(m, q, sides=["left", "up"])
    with pytest.raises(ValueError, match="sides must list 1 to 16"):
        fb.BalanceTask(m, q, sides=[])
    with pytest.raises(ValueError, match=r"lift must have shape \(3,\)"):
        fb.BalanceTask(m, q, lift=(0.1, 0.2))
    with pytest.raises(ValueError, match="com_offset must be within"):
        fb.BalanceTask(m, q, com_offset=(1.0, 0.0))
    arm = fb.Model.from_urdf_string(
        '<robot name="a"><link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" '
        'iyz="0" izz="1"/></inertial></link></robot>')
    with pytest.raises(ValueError, match="needs the NAO"):
        fb.BalanceTask(arm, arm.neutral())
    task = fb.BalanceTask(m, q)
    with pytest.raises(ValueError, match="side must be 'left' or 'right'"):
        task.stance_com("middle")
    with pytest.raises(ValueError, match="q_des must have shape"):
        task.targets(0.0, q[:3])
    with pytest.raises(ValueError, match="t must be finite"):
        task.targets(float("nan"), q)

    sim = fb.Sim(m)
    with pytest.raises(ValueError, match="log_every must be >= 1"):
        fb.run_balance_task(sim, 0)
    with pytest.raises(ValueError, match="log_every must be an integer"):
        fb.run_balance_task(sim, 2.5)
    with pytest.raises(TypeError, match=r"^run_balance_task\(\) got an unexpected keyword argument 'speed'"):
        fb.run_balance_task(sim, speed=2)
    with pytest.raises(ValueError, match="kp must be >= 0"):
        fb.run_balance_task(sim, kp=-3)
    other = fb.Sim(arm)
    with pytest.raises(ValueError, match="needs the NAO"):
        fb.run_balance_task(other)


def test_push_arguments():
    cases = [
        (lambda: fb.push_survives("sitting", (1, 0, 0)), "stance must be 'double' or 'single', got 'sitting'"),
        (lambda: fb.push_survives("double", (1, 0)), r"impulse must have shape \(3,\)"),
        (lambda: fb.push_survives("double", (np.nan, 0, 0)), "impulse contains NaN"),
        (lambda: fb.push_survives("double", (1, 0, 0), duration=-0.1), "duration must be in"),
        (lambda: fb.push_survives("double", (1, 0, 0), horizon=1e9), "horizon must be in"),
        (lambda: fb.push_survives("double", (1, 0, 0), options={"dt": 0.0}), "dt must be > 0"),
        (lambda: fb.push_survives("double", (1, 0, 0), options={"bogus": 1}), r"options: Sim\(\) got an unexpected keyword argument 'bogus'"),
        (lambda: fb.push_survives("double", (1, 0, 0), options=[1]), "options must be a dict"),
        (lambda: fb.largest_survived_impulse("double", float("nan")), "direction must be finite"),
        (lambda: fb.largest_survived_impulse("double", 0.0, high=-1.0), "high must be in"),
        (lambda: fb.largest_survived_impulse("double", 0.0, tolerance=0.0), "tolerance must be in"),
        (lambda: fb.largest_survived_impulse("double", 0.0, high=1.0, tolerance=2.0), "tolerance must be in"),
        (lambda: fb.largest_survived_impulse("single", 0.0, high=100.0, tolerance=1e-5), "tolerance is too small"),
    ]
    for f, msg in cases:
        with pytest.raises(ValueError, match=msg):
            f()


def test_geometry_placements_arguments(state):
    m, q, _ = state
    with pytest.raises(ValueError, match=r"q must have shape \(33,\)"):
        m.geometry_placements(q[:4])
    with pytest.raises(ValueError, match="q contains NaN"):
        m.geometry_placements(nan_at(q))
