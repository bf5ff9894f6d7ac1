"""The controllers from Python against Pinocchio as independent truth (same URDF): the QR law and the
force-measurement law satisfy the equations of motion and agree, one simulator step realizes the QR law's
reference acceleration and contact forces, COG IK keeps the feet still and moves the COG as asked (in the
IK and in the simulator), and operational space control's Λ, μ, p, J̄ and null space are what their
definitions say, with a fixed-base hand tracking a circle."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import floatbase as fb

SOLES = ("l_sole", "r_sole")


@pytest.fixture(scope="module")
def pinnao():
    pm = pin.buildModelFromUrdf(fb.nao_urdf_path(), pin.JointModelFreeFlyer())
    return pm, pm.createData()


def standing_q() -> np.ndarray:
    sim = fb.Sim(fb.Model.nao())
    sim.reset()
    return sim.q


def random_states(n: int, seed: int, joint_spread: float = 0.2, v_spread: float = 0.5):
    """Around the standing posture: joints perturbed, a random velocity."""
    rng = np.random.default_rng(seed)
    q0 = standing_q()
    out = []
    for _ in range(n):
        q = q0.copy()
        q[7:] += rng.uniform(-joint_spread, joint_spread, q.size - 7)
        v = rng.uniform(-v_spread, v_spread, q.size - 1)
        out.append((q, v, rng))
    return out


def pin_terms(pm, pd, q, v, frames=SOLES):
    """M (symmetric), h, the stacked LWA frame Jacobians and their drifts, from Pinocchio."""
    M = pin.crba(pm, pd, q)
    M = np.triu(M) + np.triu(M, 1).T
    h = pin.nonLinearEffects(pm, pd, q, v).copy()
    pin.computeJointJacobians(pm, pd, q)
    pin.forwardKinematics(pm, pd, q, v, np.zeros(pm.nv))
    pin.updateFramePlacements(pm, pd)
    J, drift = [], []
    for f in frames:
        fid = pm.getFrameId(f)
        J.append(pin.getFrameJacobian(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED))
        a = pin.getFrameClassicalAcceleration(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)
        drift.append(np.concatenate([a.linear, a.angular]))
    if not frames:
        return M, h, np.zeros((0, pm.nv)), np.zeros(0)
    return M, h, np.vstack(J), np.concatenate(drift)


def rel(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


# ---------------------------------------------------------------------------------------------------------
# Floating-base inverse dynamics
# ---------------------------------------------------------------------------------------------------------

def actuation(m):
    """`B` (nv x nu: the unit columns of the actuated coordinates) and `G` (nv x nr: the coupled
    velocities, q̇ = G ν, each secondary following its primary) of a model."""
    iv = fb.Sim(m).actuated_v_indices
    B = np.zeros((m.nv, len(iv)))
    B[iv, range(len(iv))] = 1.0
    vidx = {n: 6 + i for i, n in enumerate(m.joint_names[1:])}  # joint_names[0] is the free flyer
    secondary = {vidx[s]: (vidx[p], mult) for p, s, mult, _ in m.couplings}
    kept = [k for k in range(m.nv) if k not in secondary]
    G = np.zeros((m.nv, len(kept)))
    G[kept, range(len(kept))] = 1.0
    for s, (p, mult) in secondary.items():
        G[s, kept.index(p)] = mult
    return B, G


@pytest.mark.parametrize("shared", [False, True], ids=["26 actuators", "one hip yaw-pitch motor"])
@pytest.mark.parametrize("contacts", [SOLES, ("l_sole",), ("r_sole",)])
def test_qr_law_satisfies_the_equations_of_motion(pinnao, contacts, shared):
    pm, pd = pinnao
    m = fb.Model.nao(shared_hip_yaw_pitch=shared)
    B, G = actuation(m)
    assert B.shape == (32, 25 if shared else 26)
    for q, v, rng in random_states(6, seed=len(contacts) * 7 + ord(contacts[0][0])):
        v = G @ np.linalg.lstsq(G, v, rcond=None)[0]           # a velocity the coupling allows
        M, h, Jc, drift = pin_terms(pm, pd, q, v, contacts)
        assert rel(fb.contact_jacobian(m, q, contacts), Jc) < 1e-10
        assert rel(fb.contact_drift(m, q, v, contacts), drift) < 1e-10
        qdd = fb.project_consistent(m, q, v, G @ rng.normal(0, 2, G.shape[1]), contacts)
        assert np.max(np.abs(Jc @ qdd + drift)) < 1e-9          # consistent: J_c q̈ + J̇_c v = 0
        assert np.max(np.abs(qdd - G @ np.linalg.lstsq(G, qdd, rcond=None)[0])) < 1e-12  # and coupled
        r = fb.qr_law(m, q, v, qdd, contacts)
        tau, lam = r["tau"], r["lambda"]
        assert tau.shape == (m.nu,) and lam.shape == (6 * len(contacts),)
        # M q̈ + h = B u + J_cᵀλ + gᵀμ: Gᵀ removes the linkage's force μ (G = I, B = Sᵀ without coupling).
        residual = G.T @ (M @ qdd + h - B @ tau - Jc.T @ lam)
        assert np.max(np.abs(residual)) < 1e-8 * max(1.0, np.max(np.abs(h))), np.max(np.abs(residual))
        # The force-measurement law fed the QR law's forces gives its torques back.
        tau_f = fb.force_law(m, q, v, qdd, lam, contacts)
        assert rel(tau_f, tau) < 1e-8


@pytest.mark.parametrize("shared", [False, True], ids=["26 actuators", "one hip yaw-pitch motor"])
def test_qr_law_with_armature(pinnao, shared):
    pm, pd = pinnao
    m = fb.Model.nao(shared_hip_yaw_pitch=shared)
    B, G = actuation(m)
    arm = 0.005
    for q, v, rng in random_states(3, seed=3):
        v = G @ np.linalg.lstsq(G, v, rcond=None)[0]
        M, h, Jc, _ = pin_terms(pm, pd, q, v)
        M += arm * B @ B.T                                        # rotor inertia on the actuated joints
        qdd = fb.project_consistent(m, q, v, G @ rng.normal(0, 1, G.shape[1]))
        r = fb.qr_law(m, q, v, qdd, armature=arm)
        residual = G.T @ (M @ qdd + h - B @ r["tau"] - Jc.T @ r["lambda"])
        assert np.max(np.abs(residual)) < 1e-8
        assert rel(fb.force_law(m, q, v, qdd, r["lambda"], armature=np.full(m.nu, arm)), r["tau"]) < 1e-8


def sole_wrench(sim: fb.Sim, m: fb.Model, q: np.ndarray, sole: str) -> np.ndarray:
    """The ground's wrench on a sole `[f; n]`, moments about the sole frame's origin (world axes)."""
    o = m.frame_placement(q, sole)[:3, 3]
    f, n = np.zeros(3), np.zeros(3)
    for c in sim.contacts():
        if c["geometry"] == sole:
            f += c["force"]
            n += np.cross(c["point"] - o, c["force"])
    return np.concatenate([f, n])


def test_one_simulator_step_realizes_the_qr_reference_and_its_contact_forces():
    """With the drives' passive effects off, sim.step(τ) gives q̈ = q̈_ref and the contact forces λ."""
    m = fb.Model.nao()
    sim = fb.Sim(m, damping=0.0, coulomb=0.0, armature=0.0, torque_limits=False, joint_stops=False)
    rng = np.random.default_rng(11)
    worst_a = worst_f = 0.0
    for _ in range(5):
        sim.reset()
        for _ in range(5):  # settle so the soles carry the weight
            q, v = sim.q, sim.v
            sim.step(fb.qr_law(m, q, v, fb.project_consistent(m, q, v, np.zeros(m.nv)))["tau"])
        q, v = sim.q, sim.v
        qdd = fb.project_consistent(m, q, v, rng.uniform(-1, 1, m.nv))
        r = fb.qr_law(m, q, v, qdd)
        sim.step(r["tau"])
        qdd_sim = (sim.v - v) / sim.dt
        worst_a = max(worst_a, np.max(np.abs(qdd_sim - qdd)) / np.max(np.abs(qdd)))
        wrench = np.concatenate([sole_wrench(sim, m, q, s) for s in SOLES])
        worst_f = max(worst_f, np.max(np.abs(wrench - r["lambda"])) / np.max(np.abs(r["lambda"])))
        # The force-measurement law fed the simulator's forces gives the QR torques.
        tau_f = fb.force_law(m, q, v, qdd, wrench)
        assert np.max(np.abs(tau_f - r["tau"])) < 1e-3 * max(1.0, np.max(np.abs(r["tau"])))
    assert worst_a < 1e-3, worst_a
    assert worst_f < 1e-3, worst_f


# ---------------------------------------------------------------------------------------------------------
# COG inverse kinematics
# ---------------------------------------------------------------------------------------------------------

def test_cog_ik_keeps_the_feet_still_and_moves_the_cog(pinnao):
    pm, pd = pinnao
    m = fb.Model.nao()
    q0 = standing_q()
    ik = fb.CogIk(m, q0)
    start = ik.com()
    w = np.pi / 2
    worst_feet = worst_cog = 0.0
    for k in range(2000):
        t = k * 1e-3
        target = start + [0.0, 0.015 * (1 - np.cos(w * t)), 0.0]
        vel = np.array([0.0, 0.015 * w * np.sin(w * t), 0.0])
        q_before = ik.q_des
        v = ik.step(target, vel, contacts=SOLES, dt=1e-3)
        assert np.array_equal(v, ik.v_des)
        if k % 50 == 0:  # J_feet from Pinocchio at the configuration the step started from
            _, _, Jf, _ = pin_terms(pm, pd, q_before, np.zeros(m.nv))
            worst_feet = max(worst_feet, np.max(np.abs(Jf @ v)))
        worst_cog = max(worst_cog, np.linalg.norm(ik.com() - target))
    assert worst_feet < 1e-10, worst_feet
    assert worst_cog < 1e-4, worst_cog
    assert np.linalg.norm(ik.com() - (start + [0, 0.03, 0])) < 1e-4
    # The soles ended where they started (up to the first-order integration of q_des: microns).
    for s in SOLES:
        assert np.linalg.norm(m.frame_placement(ik.q_des, s)[:3, 3] - m.frame_placement(q0, s)[:3, 3]) < 1e-5


def test_cog_follows_a_commanded_sway_in_the_simulator():
    """The balance controller (COG IK + PD + QR law) from Python: < 2 mm COG error on the simulated NAO."""
    m = fb.Model.nao()
    sim = fb.Sim(m)
    sim.reset()
    ctrl = fb.BalanceController(m, sim.q)
    start = m.com(sim.q)
    w = np.pi / 2
    worst = 0.0
    for k in range(3000):
        t = k * 1e-3
        com = start + [0.0, 0.02 * (1 - np.cos(w * t)), 0.0]
        com_vel = [0.0, 0.02 * w * np.sin(w * t), 0.0]
        tau = ctrl.compute(sim.q, sim.v, com, com_vel)
        assert tau.shape == (sim.nu,)
        sim.step(tau)
        if k > 100:
            worst = max(worst, np.linalg.norm(m.com(sim.q) - com))
    assert worst < 2e-3, worst
    lam = ctrl.last_lambda
    assert lam.shape == (12,) and abs(lam[2] + lam[8] - m.total_mass * 9.81) < 2.0  # the soles carry the weight


def test_the_force_law_fed_the_planned_wrenches_gives_the_qr_laws_torques():
    """law="force" reads the wrenches it is given: fed the ones the QR law planned (``last_lambda``) at the
    same tick, it gives the same torques (both satisfy the equations of motion with those wrenches)."""
    m = fb.Model.nao()
    sim = fb.Sim(m)
    sim.reset()
    com = m.com(sim.q) + [0.01, -0.005, 0.0]
    qr = fb.BalanceController(m, sim.q)
    tau = qr.compute(sim.q, sim.v, com)
    force = fb.BalanceController(m, sim.q)
    tau_f = force.compute(sim.q, sim.v, com, law="force", measured=qr.last_lambda)
    np.testing.assert_allclose(tau_f, tau, atol=1e-9 * np.abs(tau).max())
    np.testing.assert_array_equal(force.last_lambda, qr.last_lambda)
    # Other wrenches, other torques: the base would not follow q̈_ref (a heavier robot on the soles).
    heavier = qr.last_lambda * 1.2
    tau_h = force.compute(sim.q, sim.v, com, law="force", measured=heavier)
    assert np.abs(tau_h - tau).max() > 0.1


def test_a_posture_offset_changes_the_torques_and_a_zero_one_does_not():
    m = fb.Model.nao()
    sim = fb.Sim(m)
    sim.reset()
    com = m.com(sim.q)
    a, b = fb.BalanceController(m, sim.q), fb.BalanceController(m, sim.q)
    offset = np.zeros(m.nq)
    offset[7:] = 0.05
    tau_a = a.compute(sim.q, sim.v, com, posture_offset=offset)
    tau_b = b.compute(sim.q, sim.v, com)
    assert np.abs(tau_a - tau_b).max() > 1e-6
    # A zero offset is no offset.
    c = fb.BalanceController(m, sim.q)
    np.testing.assert_array_equal(c.compute(sim.q, sim.v, com, posture_offset=np.zeros(m.nq)), tau_b)


def test_convex_hull_and_margin_are_the_cores():
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    hull = fb.convex_hull(np.array(square + [[0.5, 0.5], [1, 0], [0.5, 0.0]]))
    np.testing.assert_array_equal(hull, np.array(square, float))       # counter-clockwise, interior dropped
    assert fb.polygon_margin(hull, [0.5, 0.25]) == pytest.approx(0.25)
    assert fb.polygon_margin(hull, [1.5, 0.5]) == pytest.approx(-0.5)
    assert fb.polygon_margin(hull[:2], [0.5, 0.0]) == -np.inf            # an edge supports nothing
    np.testing.assert_array_equal(fb.convex_hull([[1, 0, 5], [0, 0, 5]]), [[0, 0], [1, 0]])  # x, y of 3-D points
    assert fb.convex_hull(np.zeros((0, 2))).shape == (0, 2)


# ---------------------------------------------------------------------------------------------------------
# Operational space control
# ---------------------------------------------------------------------------------------------------------

def secondary_rows(m) -> list[int]:
    """The velocity coordinates of the coupled joints that follow another (floating-base model)."""
    return [6 + m.joint_names[1:].index(s) for _, s, _, _ in m.couplings]


@pytest.mark.parametrize("shared", [False, True], ids=["26 actuators", "one hip yaw-pitch motor"])
@pytest.mark.parametrize("rows,sel", [("position", [0, 1, 2]), ("orientation", [3, 4, 5]), ("pose", list(range(6))),
                                      ([0, 2, 5], [0, 2, 5])])
def test_osc_terms_match_their_definitions(pinnao, rows, sel, shared):
    """Against Pinocchio's M, h, J: with a coupling, M⁻¹ is the coupled robot's inverse inertia
    G (Gᵀ M G)⁻¹ Gᵀ, and the motors' command u = Gᵀ τ through B gives the same task acceleration."""
    pm, pd = pinnao
    m = fb.Model.nao(shared_hip_yaw_pitch=shared)
    B, G = actuation(m)
    osc = fb.OperationalSpace(m, "l_wrist", rows)
    assert osc.rows == sel and osc.dim == len(sel)
    for q, v, rng in random_states(4, seed=21, joint_spread=0.5, v_spread=1.0):
        osc.update(q, v)
        M, h, J, drift = pin_terms(pm, pd, q, v, ("l_wrist",))
        J, drift = J[sel], drift[sel]
        g = pin.computeGeneralizedGravity(pm, pd, q)
        Minv = G @ np.linalg.inv(G.T @ M @ G) @ G.T
        assert rel(osc.jacobian, J) < 1e-10
        assert rel(osc.drift, drift) < 1e-9
        L = np.linalg.inv(J @ Minv @ J.T)
        assert rel(osc.lambda_, L) < 1e-7, rel(osc.lambda_, L)
        assert rel(osc.mu, L @ (J @ Minv @ (h - g) - drift)) < 1e-7
        assert rel(osc.p, L @ J @ Minv @ g) < 1e-7
        assert rel(osc.jbar, Minv @ J.T @ L) < 1e-7
        assert np.max(np.abs(J @ osc.jbar - np.eye(len(sel)))) < 1e-9      # J J̄ = I
        assert osc.regularization == 0.0
        # The null-space projection changes no task acceleration: J M⁻¹ (I − Jᵀ J̄ᵀ) τ = 0.
        t0 = rng.normal(0, 1, m.nv)
        assert np.max(np.abs(J @ Minv @ osc.project_null(t0))) < 1e-9
        # The law realizes the reference: J M⁻¹ (τ − h) + J̇ v = ẍ_ref, with or without τ_null.
        xdd = rng.normal(0, 1, len(sel))
        for tn in (None, t0):
            tau = osc.torque_for(xdd, tn)
            assert rel(J @ Minv @ (tau - h) + drift, xdd) < 1e-8
            assert rel(osc.task_acceleration(Minv @ (tau - h)), xdd) < 1e-8
            # The motors' command u = Gᵀ τ (here with the base's six entries), applied on the independent
            # coordinates alone (E: Gᵀ E = I), moves the task as τ does.
            u = osc.motor_torques
            assert u.shape == (G.shape[1],)
            E = G.copy()
            E[secondary_rows(m)] = 0.0
            assert np.array_equal(G.T @ E, np.eye(G.shape[1]))
            assert rel(J @ Minv @ (E @ u - h) + drift, xdd) < 1e-8


def test_osc_fixed_base_hand_tracks_a_circle_with_null_space_posture():
    """The NAO with its torso welded (the URDF without a free flyer) in the simulator (ground 10 m below,
    default drives): the left hand tracks a 5 cm circle at 0.5 Hz with < 5 mm error while a null-space
    posture torque holds the other joints."""
    m = fb.Model.from_urdf(fb.nao_urdf_path(), floating_base=False)
    sim = fb.Sim(m, ground_offset=-10.0)
    q = m.neutral()
    for name, angle in (("LShoulderPitch", 0.3), ("LShoulderRoll", 0.3), ("LElbowYaw", -1.0), ("LElbowRoll", -1.0),
                        ("LHand", 0.5)):
        q[m.joint_names.index(name)] = angle
    sim.reset(q)
    o = sim.options
    osc = fb.OperationalSpace(m, "l_gripper", "position", armature=o["armature"], damping=o["damping"])
    osc.update(sim.q, sim.v)
    centre = osc.placement[:3, 3] - [0.0, 0.0, 0.025]
    dt, w, r = sim.dt, 2 * np.pi * 0.5, 0.025
    worst = 0.0
    for k in range(2500):
        t = k * dt
        p_d = centre + r * np.array([0.0, np.sin(w * t), np.cos(w * t)])
        v_d = r * w * np.array([0.0, np.cos(w * t), -np.sin(w * t)])
        a_d = -r * w * w * np.array([0.0, np.sin(w * t), np.cos(w * t)])
        osc.update(sim.q, sim.v)
        if k > 500:
            worst = max(worst, np.linalg.norm(osc.placement[:3, 3] - p_d))
        tau_null = osc.g + 10.0 * (q - sim.q) - 1.0 * sim.v
        tau = osc.control(p_d, v_d, a_d, kp=400.0, kd=40.0, tau_null=tau_null)
        sim.step(tau)
    assert worst < 5e-3, worst


def rodrigues(w: np.ndarray) -> np.ndarray:
    """exp([w]x): the rotation by |w| about w (Rodrigues' formula)."""
    angle = np.linalg.norm(w)
    k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]]) / angle
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def test_osc_orientation_target_error_and_torque_match_pinocchio():
    """A fixed-base hand orientation task (the wrist's three angular rows: the NAO's arm has five joints,
    so a 6-D pose task would be singular) off its target by a known rotation w (R_d = exp([w]x) R, world
    frame): at rest its reference is kp w, and its torque the law's definition with Pinocchio's J, M and
    g: τ = Jᵀ (Λ ẍ_ref + p), Λ = (J M⁻¹ Jᵀ)⁻¹, p = Λ J M⁻¹ g."""
    path = fb.nao_urdf_path()
    m = fb.Model.from_urdf(path, floating_base=False)
    pm = pin.buildModelFromUrdf(path)
    pd = pm.createData()
    assert pm.nv == m.nv
    q = m.neutral()
    q[m.joint_names[1:].index("RShoulderPitch")] = -0.6  # off the arm's stretched, singular pose
    q[m.joint_names[1:].index("RElbowRoll")] = 0.8
    osc = fb.OperationalSpace(m, "r_wrist", "orientation")
    osc.update(q, np.zeros(m.nv))
    T = osc.placement
    pin.framesForwardKinematics(pm, pd, q)
    fid = pm.getFrameId("r_wrist")
    assert np.allclose(T, pd.oMf[fid].homogeneous, atol=1e-12)
    w, kp = np.array([0.1, -0.2, 0.15]), np.array([100.0, 50.0, 80.0])
    tau = osc.control(target_rotation=rodrigues(w) @ T[:3, :3], kp=kp, kd=20.0)
    np.testing.assert_allclose(osc.xdd_ref, kp * w, atol=1e-12)
    J = pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)[3:]  # the angular rows
    M = pin.crba(pm, pd, q)
    M = np.triu(M) + np.triu(M, 1).T
    g = pin.computeGeneralizedGravity(pm, pd, q)
    L = np.linalg.inv(J @ np.linalg.solve(M, J.T))
    expected = J.T @ (L @ osc.xdd_ref + L @ J @ np.linalg.solve(M, g))
    assert rel(tau, expected) < 1e-8, rel(tau, expected)
    assert np.abs(osc.mu).max() < 1e-9  # at rest no Coriolis term
    # The sign: the commanded angular acceleration, J M⁻¹ (τ − g), turns the hand toward the target.
    assert rel(J @ np.linalg.solve(M, tau - g), kp * w) < 1e-8


def test_geometry_placements_and_sizes_match_pinocchios_collision_model():
    """The collision shapes against Pinocchio's own reading of the URDF's <collision> elements
    (`buildGeomFromUrdf`): the same 14 shapes, sizes (box half extents, sphere radius, a cylinder's radius
    and half length: the file marks those cylinders `floatbase:capsule`, and other parsers read their
    cylindrical parts) and world placements at a random configuration."""
    m = fb.Model.nao()
    pm = pin.buildModelFromUrdf(fb.nao_urdf_path(), pin.JointModelFreeFlyer())
    pd = pm.createData()
    gm = pin.buildGeomFromUrdf(pm, fb.nao_urdf_path(), pin.COLLISION)
    gd = pin.GeometryData(gm)
    q = m.random_configuration(seed=4)
    pin.updateGeometryPlacements(pm, pd, gm, gd, q)
    geoms = m.geometries
    poses = m.geometry_placements(q)
    assert poses.shape == (len(geoms), 4, 4) and len(geoms) == len(gm.geometryObjects) == 14
    kinds = {"box": "Box", "sphere": "Sphere", "capsule": "Cylinder"}
    for g, T in zip(geoms, poses):
        i = gm.getGeometryId(g["name"] + "_0")
        shape = gm.geometryObjects[i].geometry
        assert type(shape).__name__ == kinds[g["shape"]], g["name"]
        size = {"Box": lambda: shape.halfSide, "Sphere": lambda: [shape.radius],
                "Cylinder": lambda: [shape.radius, shape.halfLength]}[type(shape).__name__]()
        np.testing.assert_allclose(g["size"], size, rtol=0, atol=1e-15)
        assert np.abs(T - gd.oMg[i].homogeneous).max() < 1e-12, g["name"]
        # ... and the shape rides its joint's frame (the placement the model reports).
        assert np.allclose(T, m.frame_placement(q, g["joint"]) @ g["placement"], atol=1e-12)
    assert {"l_sole", "r_sole", "torso"} <= {g["name"] for g in geoms}


def test_array_arguments_are_read_by_index_not_memory_order():
    """A Fortran-ordered argument (a transpose, a fancy-indexed column pair) means what its indices say:
    the same hull, margin and rotation target as its C-ordered copy (they were read in memory order)."""
    rng = np.random.default_rng(0)
    pts = rng.normal(size=(3, 12)).T  # (12, 3), Fortran-ordered
    xy = pts[:, (0, 2)]
    assert xy.flags.f_contiguous and not xy.flags.c_contiguous
    assert np.array_equal(fb.convex_hull(xy), fb.convex_hull(np.ascontiguousarray(xy)))
    hull = fb.convex_hull(np.ascontiguousarray(xy))
    assert fb.polygon_margin(np.asfortranarray(hull), [0.0, 0.0]) == fb.polygon_margin(hull, [0.0, 0.0])
    m = fb.Model.from_urdf(fb.nao_urdf_path(), floating_base=False)
    osc = fb.OperationalSpace(m, "r_wrist", "pose")
    osc.update(m.neutral(), np.zeros(m.nv))
    c, s = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ osc.placement[:3, :3]
    target = osc.placement[:3, 3]
    a = osc.control(target, target_rotation=np.ascontiguousarray(R.T).T, kp=100.0, kd=20.0)  # Fortran-ordered R
    b = osc.control(target, target_rotation=np.ascontiguousarray(R), kp=100.0, kd=20.0)
    assert np.array_equal(a, b)
    assert not np.allclose(b, osc.control(target, target_rotation=np.ascontiguousarray(R.T), kp=100.0, kd=20.0))
