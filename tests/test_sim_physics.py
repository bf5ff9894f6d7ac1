"""The simulator's physics against independent truth (issue 3, "What it must show").

Standing, friction on slopes, conservation of momentum and energy, falls, random torques and pushes, on
the NAO unless stated. Momentum and energy come from Pinocchio on the same URDF; sole positions from the
model's kinematics; friction from Coulomb's law on an incline.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import floatbase as fb
import pinocchio as pin

from sim_common import G, PD, box_on_slope, box_urdf, downhill, max_penetration, nao_on_slope



@pytest.fixture(scope="module")
def nao() -> fb.Model:
    return fb.Model.nao()


@pytest.fixture(scope="module")
def pin_nao():
    pm = pin.buildModelFromUrdf(fb.nao_urdf_path(), pin.JointModelFreeFlyer())
    return pm, pm.createData()


@pytest.fixture(scope="module")
def box() -> fb.Model:
    return fb.Model.from_urdf_string(box_urdf())


# --- standing ---------------------------------------------------------------------------------------------

def test_nao_stands_still_for_10_s_under_joint_pd(nao):
    sim = fb.Sim(nao)
    sim.reset()
    q0 = sim.q
    pd = PD(sim, q0, kp=20.0, kd=0.3)
    soles0 = {s: nao.frame_placement(q0, s)[:3, 3] for s in ("l_sole", "r_sole")}
    max_drift = max_pen = max_late_speed = 0.0
    for k in range(10_000):
        sim.step(pd(sim))
        q, v = sim.q, sim.v
        max_drift = max(max_drift, float(np.linalg.norm(q[:3] - q0[:3])))
        max_pen = max(max_pen, max_penetration(sim))
        if sim.time > 0.5:
            max_late_speed = max(max_late_speed, float(np.linalg.norm(v[:3])))  # |v| is frame-invariant
    assert sim.time == pytest.approx(10.0)
    slips = {s: float(np.linalg.norm((nao.frame_placement(sim.q, s)[:3, 3] - p)[:2])) for s, p in soles0.items()}
    assert len(sim.contacts()) >= 8  # both soles flat: four corners each
    assert {c["geometry"] for c in sim.contacts()} == {"l_sole", "r_sole"}
    assert max_drift < 1e-3, max_drift
    assert all(s < 5e-4 for s in slips.values()), slips
    assert max_pen < 1e-3, max_pen
    assert max_late_speed < 1e-3, max_late_speed


# --- friction ---------------------------------------------------------------------------------------------

def slide(sim: fb.Sim, seconds: float = 1.0, check_cone: bool = True):
    """Runs a body on its slope; returns (displacement down the slope (m) sampled every step, the worst
    friction-cone excess max(|f_t| - mu f_n) over every contact of every step)."""
    d = downhill(sim)
    n = sim.ground_normal
    x0 = sim.q[:3].copy()
    xs, worst = [], -np.inf
    for _ in range(round(seconds / sim.dt)):
        sim.step()
        xs.append((sim.q[:3] - x0) @ d)
        if check_cone:
            _, f, _ = sim.contact_arrays()
            if len(f):
                fn = f @ n
                ft = np.linalg.norm(f - np.outer(fn, n), axis=1)
                assert np.all(fn >= -1e-9), fn
                worst = max(worst, float(np.max(ft - sim.friction * fn)))
    return np.array(xs), worst


def fitted_acceleration(xs: np.ndarray, dt: float) -> float:
    """Acceleration of a quadratic fitted to the second half of a displacement record."""
    t = np.arange(1, len(xs) + 1) * dt
    h = len(t) // 2
    return 2.0 * np.polyfit(t[h:], xs[h:], 2)[0]


@pytest.mark.parametrize("mu", [0.3, 0.5, 0.8])
def test_box_holds_below_the_friction_angle_and_slides_above(box, mu):
    crit = math.atan(mu)
    for theta in (math.radians(1.0), 0.5 * crit, crit - math.radians(3)):
        xs, worst = slide(box_on_slope(box, theta, mu))
        assert abs(xs[-1]) < 1e-3, (mu, math.degrees(theta), xs[-1])
        assert worst <= 1e-9, worst
    for theta in (crit + math.radians(3), crit + math.radians(8)):
        xs, worst = slide(box_on_slope(box, theta, mu))
        assert worst <= 1e-9, worst
        assert xs[-1] > 0.02, (mu, math.degrees(theta), xs[-1])  # clearly sliding, downhill
        assert fitted_acceleration(xs, 1e-3) > 0.05  # and accelerating


@pytest.mark.parametrize("mu", [0.3, 0.5, 0.8])
def test_box_slope_threshold_and_sliding_acceleration_follow_coulomb(box, mu):
    """Scan the slope angle: the box switches from holding (< 1 mm in 1 s) to sliding within 2 degrees
    of atan(mu), and slides with g (sin(theta) - mu cos(theta)) within 10 %."""
    crit = math.degrees(math.atan(mu))
    offsets = np.arange(-3.75, 3.76, 0.5)  # never exactly at the threshold
    held = []
    for off in offsets:
        theta = math.radians(crit + off)
        xs, worst = slide(box_on_slope(box, theta, mu), check_cone=False)
        held.append(abs(xs[-1]) < 1e-3)
        if off > 1.0:
            expected = G * (math.sin(theta) - mu * math.cos(theta))
            a = fitted_acceleration(xs, 1e-3)
            assert a == pytest.approx(expected, rel=0.10), (mu, crit + off, a, expected)
    held = np.array(held)
    assert held[0] and not held[-1], held  # holds below the threshold, slides above: a switch to place
    first_slide = int(np.argmin(held))
    assert held[:first_slide].all() and not held[first_slide:].any(), held  # one switch
    switch = crit + 0.5 * (offsets[first_slide - 1] + offsets[first_slide])
    assert abs(switch - crit) < 2.0, (switch, crit)


def nao_slip(model: fb.Model, theta: float, mu: float, seconds: float = 1.0) -> dict:
    """Displacement of each sole down the slope after `seconds` of the NAO standing on it under PD."""
    sim, pd = nao_on_slope(model, theta, mu)
    d = downhill(sim)
    s0 = {s: model.frame_placement(sim.q, s)[:3, 3] for s in ("l_sole", "r_sole")}
    for _ in range(round(seconds / sim.dt)):
        sim.step(pd(sim))
    upright = model.frame_placement(sim.q, "torso")[2, 2]
    assert upright > 0.95, "the NAO should not tip over in this set-up"
    return {s: float((model.frame_placement(sim.q, s)[:3, 3] - p) @ d) for s, p in s0.items()}


def test_nao_feet_hold_below_and_slip_above_the_friction_angle(nao):
    """The NAO standing (PD) on a slope with mu = 0.3 (atan = 16.7 deg): its soles hold on slopes up to
    3 degrees below the friction angle and slide on slopes 1.5 degrees and more above it; scanning in
    1-degree steps puts the switch within 2 degrees of atan(mu)."""
    mu = 0.3
    crit = math.degrees(math.atan(mu))
    offsets = [-4.5, -3.0, -1.5, 1.5, 3.0]
    slips = [nao_slip(nao, math.radians(crit + off), mu) for off in offsets]
    for off, s in zip(offsets, slips):
        if off <= -3.0:
            assert all(abs(x) < 1e-3 for x in s.values()), (off, s)
        if off >= 1.5:
            assert all(x > 0.02 for x in s.values()), (off, s)
    held = [all(abs(x) < 1e-3 for x in s.values()) for s in slips]
    first = held.index(False)
    assert all(held[:first]) and not any(held[first:]), (offsets, slips)
    switch = crit + 0.5 * (offsets[first - 1] + offsets[first])
    assert abs(switch - crit) < 2.0, (switch, crit)


# --- conservation -----------------------------------------------------------------------------------------

def pin_momentum(pm, pdata, q, v):
    """World linear momentum and angular momentum about the world origin, from Pinocchio."""
    h = pin.computeCentroidalMomentum(pm, pdata, q, v)  # about the COM, world axes
    p = np.array(h.linear)
    return p, np.array(h.angular) + np.cross(pdata.com[0], p), np.array(h.angular)


def flying_nao(model, rng, gravity=(0.0, 0.0, 0.0), **kw) -> fb.Sim:
    """The NAO in the air, far from the ground, no joint stops, no joint friction, random velocity."""
    sim = fb.Sim(model, gravity=gravity, ground_offset=-1e4, joint_stops=False, damping=0.0, coulomb=0.0, **kw)
    q = model.neutral()
    q[:3] = (0.1, -0.2, 0.3)
    sim.reset(q=q, v=rng.uniform(-1.0, 1.0, model.nv))
    return sim


def test_momentum_is_conserved_under_random_joint_torques_without_gravity(nao, pin_nao):
    pm, pdata = pin_nao
    rng = np.random.default_rng(11)
    sim = flying_nao(nao, rng)
    p0, l0, _ = pin_momentum(pm, pdata, sim.q, sim.v)
    scale = np.linalg.norm(np.r_[p0, l0])
    assert np.linalg.norm(p0) > 1.0 and np.linalg.norm(l0) > 0.1  # a non-trivial initial momentum
    eff = nao.effort_limits[sim.actuated_v_indices]
    vj0 = sim.v[6:]
    worst_p = worst_l = 0.0
    for _ in range(1000):
        sim.step(rng.uniform(-0.5, 0.5, sim.nu) * eff)
        p, l, _ = pin_momentum(pm, pdata, sim.q, sim.v)
        worst_p = max(worst_p, float(np.linalg.norm(p - p0)) / scale)
        worst_l = max(worst_l, float(np.linalg.norm(l - l0)) / scale)
    assert sim.time == pytest.approx(1.0) and not sim.contacts()
    assert np.linalg.norm(sim.v[6:] - vj0) > 1.0  # the torques did move the joints
    assert worst_p < 1e-9 and worst_l < 1e-9, (worst_p, worst_l)


@pytest.mark.parametrize("gravity", [0.0, G])
def test_com_moves_with_the_momentum_and_angular_momentum_about_it_is_kept(nao, pin_nao, gravity):
    """In flight the COM follows the discrete ballistic path of its momentum (semi-implicit Euler:
    c_k = c_0 + v_0 t_k - g (t_k^2 + dt t_k) / 2) and gravity exerts no torque about it."""
    pm, pdata = pin_nao
    rng = np.random.default_rng(5)
    sim = flying_nao(nao, rng, gravity=(0.0, 0.0, -gravity))
    c0 = pin.centerOfMass(pm, pdata, sim.q, sim.v).copy()
    vc0 = pdata.vcom[0].copy()
    _, _, lc0 = pin_momentum(pm, pdata, sim.q, sim.v)
    g = np.array([0.0, 0.0, -gravity])
    for _ in range(10):
        sim.step(n=200)
        t = sim.time
        c = pin.centerOfMass(pm, pdata, sim.q, sim.v)
        _, _, lc = pin_momentum(pm, pdata, sim.q, sim.v)
        assert np.linalg.norm(c - (c0 + vc0 * t + g * 0.5 * (t * t + sim.dt * t))) < 1e-6, t
        assert np.linalg.norm(lc - lc0) < 1e-6 * np.linalg.norm(lc0) + 1e-9, t


def fixed_nao_energy_run(q0, rng, dt=1e-3, seconds=10.0, armature=0.005):
    """The NAO with its torso fixed in the world (a hanging tree), zero torque, no damping, friction or
    stops, from a random velocity; returns (initial energy, max |E - E0|) with Pinocchio's kinetic and
    potential energy plus the rotors' 1/2 a qd^2."""
    path = fb.nao_urdf_path()
    m = fb.Model.from_urdf(path, floating_base=False)
    pm = pin.buildModelFromUrdf(path)
    pdata = pm.createData()

    def energy(q, v):
        return (pin.computeKineticEnergy(pm, pdata, q, v) + 0.5 * armature * v @ v
                + pin.computePotentialEnergy(pm, pdata, q))

    sim = fb.Sim(m, dt=dt, joint_stops=False, damping=0.0, coulomb=0.0, armature=armature, ground_offset=-10.0)
    sim.reset(q=q0, v=rng.uniform(-1.0, 1.0, m.nv))
    e0 = energy(sim.q, sim.v)
    worst = 0.0
    every = round(0.01 / dt)
    for _ in range(round(seconds / 0.01)):
        sim.step(n=every)
        worst = max(worst, abs(energy(sim.q, sim.v) - e0))
    assert not sim.contacts()
    return e0, worst


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_energy_of_the_hanging_nao_drifts_less_than_1_percent_in_10_s(seed):
    """Arms hanging (shoulder pitch 1.5 rad), the rest at zero; the default rotor inertia (armature) is
    part of the energy. Potential energy is zero at the fixed torso."""
    path_model = fb.Model.from_urdf(fb.nao_urdf_path(), floating_base=False)
    q0 = path_model.neutral()
    for j in ("LShoulderPitch", "RShoulderPitch"):
        q0[path_model.joint_names.index(j)] = 1.5
    e0, drift = fixed_nao_energy_run(q0, np.random.default_rng(seed))
    assert drift < 0.01 * abs(e0), (drift, e0)


def test_energy_drift_of_the_flailing_nao_shrinks_at_least_linearly_with_dt():
    """From the zero pose the arms fall from horizontal and the tree flails (joint rates ~10 rad/s). The
    semi-implicit Euler's energy error is bounded (1 % of the energy) and shrinks with dt at least about
    linearly: halving dt divides it by more than 1.5 (seen: 3x, so this bounds the order from below only)."""
    m = fb.Model.from_urdf(fb.nao_urdf_path(), floating_base=False)
    e0, d1 = fixed_nao_energy_run(m.neutral(), np.random.default_rng(0), dt=1e-3)
    _, d2 = fixed_nao_energy_run(m.neutral(), np.random.default_rng(0), dt=5e-4)
    # With the potential measured from the floor the NAO stands on (torso 0.327 m up), E0 ~ 14.8 J.
    e_floor = e0 + m.total_mass * G * 0.327
    assert d1 < 0.01 * e_floor, (d1, e_floor)
    assert d2 < d1 / 1.5, (d1, d2)


def free_fall_energy_error(nao, pin_nao, seed=0):
    """The floating NAO in free fall for 10 s (gravity, zero torque, no contact, random velocity):
    returns (E(10 s) - E0, the ballistic Euler term, max over time of |E - E0 - ballistic term|).

    Semi-implicit Euler drops the COM by an extra g dt t / 2 below the exact parabola (its velocity is
    exact), so the energy falls by m g^2 dt t / 2: 2.55 J over 10 s at 1 ms. The rest is the integration
    error of the internal motion."""
    pm, pdata = pin_nao
    sim = flying_nao(nao, np.random.default_rng(seed), gravity=(0.0, 0.0, -G))

    def energy(q, v):
        return (pin.computeKineticEnergy(pm, pdata, q, v) + 0.5 * 0.005 * v[6:] @ v[6:]
                + pin.computePotentialEnergy(pm, pdata, q))

    e0 = energy(sim.q, sim.v)
    worst = 0.0
    for _ in range(100):
        sim.step(n=100)
        ballistic = -0.5 * nao.total_mass * G * G * sim.dt * sim.time
        de = energy(sim.q, sim.v) - e0
        worst = max(worst, abs(de - ballistic))
    assert not sim.contacts() and sim.time == pytest.approx(10.0)
    return de, ballistic, worst


def test_energy_in_free_fall_drifts_only_by_the_ballistic_euler_error(nao, pin_nao):
    """The floating base over 10 s of free fall: the energy drift is the ballistic (semi-implicit) Euler
    term `-m g^2 dt t / 2` (2.5 J at 1 ms) up to a small internal integration error (< 0.01 J at every
    second; seen with the COM kept on the momentum: 2.6e-4 J at 1 ms, halving with dt; 5 % of the drift
    before)."""
    _, _, worst = free_fall_energy_error(nao, pin_nao)
    assert worst < 0.01, worst


# --- falls ------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("impulse", [(10.0, 0.0, 0.0), (-10.0, 0.0, 0.0), (0.0, 10.0, 0.0)])
def test_pushed_hard_the_nao_falls_and_comes_to_rest_on_the_ground(nao, impulse):
    sim = fb.Sim(nao)
    sim.reset()
    pd = PD(sim, sim.q)
    sim.push("torso", impulse, 0.1)
    pen, touched = 0.0, set()
    for _ in range(4000):
        sim.step(pd(sim))
        assert np.isfinite(sim.q).all() and np.isfinite(sim.v).all()
        pen = max(pen, max_penetration(sim))
        touched |= {c["geometry"] for c in sim.contacts()}
    assert pen < 5e-3, pen
    assert nao.frame_placement(sim.q, "torso")[2, 2] < 0.5, "the NAO should have fallen"
    assert touched - {"l_sole", "r_sole"}, "it lands on more than its feet"
    assert np.abs(sim.v).max() < 1e-2, np.abs(sim.v).max()  # at rest after a few seconds
    assert sim.q[2] > 0.0  # on the ground, not through it


@pytest.mark.parametrize("seed, options", [(0, {}), (1, {"speed_torque": False}), (2, {"joint_stops": False})])
def test_random_torques_at_the_limits_never_break_the_simulation(nao, seed, options):
    """10^4 steps of torques at +-effort (random signs each step): no exception at all (not even
    SimulationDiverged), finite states, nothing deeper than 5 mm in the ground."""
    sim = fb.Sim(nao, **options)
    sim.reset()
    rng = np.random.default_rng(seed)
    eff = nao.effort_limits[sim.actuated_v_indices]
    pen = 0.0
    for _ in range(10_000):
        sim.step(rng.choice([-1.0, 1.0], sim.nu) * eff)
        pen = max(pen, max_penetration(sim))
    assert np.isfinite(sim.q).all() and np.isfinite(sim.v).all()
    assert pen < 5e-3, pen


# --- pushes -----------------------------------------------------------------------------------------------

@pytest.mark.parametrize("body, duration", [("torso", 0.1), ("torso", 0.0), ("l_wrist", 0.02), ("RTibia", 0.05)])
def test_an_impulse_changes_the_momentum_by_that_impulse_in_free_flight(nao, pin_nao, body, duration):
    pm, pdata = pin_nao
    rng = np.random.default_rng(3)
    sim = flying_nao(nao, rng)
    eff = nao.effort_limits[sim.actuated_v_indices]
    tau = rng.uniform(-0.3, 0.3, sim.nu) * eff
    p0, _, _ = pin_momentum(pm, pdata, sim.q, sim.v)
    impulse = np.array([3.0, -2.0, 1.5])
    sim.push(body, impulse, duration)
    sim.step(tau, n=200)  # the push is over long before
    p, _, _ = pin_momentum(pm, pdata, sim.q, sim.v)
    # The simulator keeps the momentum's book exactly (gravity, pushes and contact impulses, each step).
    assert np.linalg.norm(p - p0 - impulse) < 1e-9 * (1.0 + np.linalg.norm(p0)), p - p0 - impulse


def test_a_one_step_push_gives_the_angular_impulse_about_the_origin(nao, pin_nao):
    """A push through a body's COM over one step: the angular momentum about the origin changes by
    r x J, r the body's COM (Pinocchio) at the start of the step."""
    pm, pdata = pin_nao
    sim = flying_nao(nao, np.random.default_rng(4))
    _, l0, _ = pin_momentum(pm, pdata, sim.q, sim.v)
    pin.forwardKinematics(pm, pdata, sim.q)
    j = pm.frames[pm.getFrameId("l_wrist")].parentJoint
    r = pdata.oMi[j].act(pm.inertias[j].lever)
    impulse = np.array([0.5, 1.0, -2.0])
    sim.push("l_wrist", impulse)
    sim.step()
    _, l1, _ = pin_momentum(pm, pdata, sim.q, sim.v)
    np.testing.assert_allclose(l1 - l0, np.cross(r, impulse), atol=1e-9)


def test_a_push_in_free_fall_adds_to_gravity(nao, pin_nao):
    pm, pdata = pin_nao
    sim = flying_nao(nao, np.random.default_rng(6), gravity=(0.0, 0.0, -G))
    p0, _, _ = pin_momentum(pm, pdata, sim.q, sim.v)
    impulse = np.array([-4.0, 1.0, 6.0])
    sim.push("torso", impulse, 0.1)
    sim.step(n=300)
    p, _, _ = pin_momentum(pm, pdata, sim.q, sim.v)
    expected = impulse + nao.total_mass * np.array([0.0, 0.0, -G]) * sim.time
    assert np.linalg.norm(p - p0 - expected) < 1e-9 * (1.0 + np.linalg.norm(p0) + np.linalg.norm(expected)), p - p0 - expected
