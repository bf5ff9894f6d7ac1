"""The position drive (`Sim(..., drive="position")`, issue 13) and the validated option setters (issue 11).

Independent truth: the analytic step response of a second-order joint (its inertia plus the armature,
kp, kd and the drive's damping), Newton's second law for the delivered torque (`τ = I Δq̇ / dt` from rest
with no passive torque), the zero-torque simulator for stiffness 0, free fall for gravity.
"""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

import floatbase as fb

DT = 0.001
KP, KD = 21.1, 1.0  # the defaults (docs/simulator.md)


def turntable(izz: float, effort: float = 5.0) -> fb.Model:
    """A fixed-base disc on a vertical revolute joint: the COM on the axis, `izz` about it (no gravity torque)."""
    return fb.Model.from_urdf_string(f"""<robot name="turntable"><link name="base"/>
  <joint name="spin" type="revolute"><parent link="base"/><child link="disc"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="{effort}" velocity="100"/></joint>
  <link name="disc"><inertial><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="{izz}"/></inertial></link></robot>""",
                                     floating_base=False)


def linear_sim(izz: float, **kw) -> fb.Sim:
    """The turntable under the position drive, without gravity or Coulomb friction (a linear joint)."""
    return fb.Sim(turntable(izz), drive="position", gravity=(0, 0, 0), coulomb=0.0, **kw)


def second_order_step(kp: float, c: float, inertia: float, t: np.ndarray) -> np.ndarray:
    """Unit step response of I x'' + c x' + kp x = kp from rest, underdamped."""
    wn = math.sqrt(kp / inertia)
    z = c / (2 * math.sqrt(kp * inertia))
    wd = wn * math.sqrt(1 - z * z)
    return 1 - np.exp(-z * wn * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t))


def metrics(x: np.ndarray) -> tuple[float, float, float]:
    """10-90 % rise time (s), overshoot (fraction of the step), final value, of a unit step sampled every DT."""
    first = lambda level: (np.argmax(x >= level) + 1) * DT  # noqa: E731
    return first(0.9) - first(0.1), float(x.max() - 1), float(x[-1])


@pytest.mark.parametrize("izz", [0.1, 0.02])
def test_a_step_target_gives_the_second_order_response_of_the_gains(izz):
    """A 0.1 rad step (2.1 N·m at the start: no limit is reached) against the analytic response of the
    joint's inertia + armature with kp and kd + damping: 0.1 kg·m² gives zeta = 0.35 (a 31 % overshoot),
    0.02 kg·m² zeta = 0.81."""
    sim = linear_sim(izz)
    o = sim.options
    assert (o["kp"], o["kd"]) == (KP, KD)
    inertia, c = izz + o["armature"], o["kd"] + o["damping"]
    step, n = 0.1, 2000
    x = np.empty(n)
    for k in range(n):
        sim.step([step])
        x[k] = sim.q[0] / step
    theory = second_order_step(KP, c, inertia, DT * np.arange(1, n + 1))
    rise, overshoot, end = metrics(x)
    rise_t, overshoot_t, _ = metrics(theory)
    wn, z = math.sqrt(KP / inertia), c / (2 * math.sqrt(KP * inertia))
    print(f"zeta {z:.3f} wn {wn:.1f}: worst {np.abs(x - theory).max():.1e}, rise {rise:.4f} s ({rise_t:.4f}), "
          f"overshoot {overshoot:.4f} ({overshoot_t:.4f}), end {end:.6f}")
    # The integration is first order: the implicit PD adds about wn dt / 4 to zeta (0.0035 at 0.1 kg·m²,
    # 0.008 at 0.02), moving the overshoot by |d overshoot / d zeta| times that; allowed: twice it, 1 % of
    # the step along the whole response, 2 % on the rise time.
    d_overshoot = overshoot_t * math.pi / (1 - z * z) ** 1.5
    assert np.abs(x - theory).max() < 0.01
    assert abs(overshoot - overshoot_t) < 2 * d_overshoot * wn * DT / 4 + 1e-4
    assert abs(rise - rise_t) < 0.02 * rise_t
    assert abs(end - 1) < 1e-3  # no gravity, no friction: it settles on the target


def delivered_torque(sim: fb.Sim, izz: float, target: float) -> float:
    """The drive torque of one step from rest: no passive torque at rest (damping 0, no Coulomb), so
    tau = (I + armature) dv / dt."""
    sim.reset(q=[0.0], v=[0.0])
    sim.step([target])
    return float(sim.v[0]) * (izz + sim.options["armature"]) / sim.dt


@pytest.mark.parametrize("stiffness, cap", [(1.0, 5.0), (0.5, 2.5), (0.25, 1.25), (0.0, 0.0)])
def test_the_stiffness_caps_the_torque_at_its_fraction_of_the_effort_limit(stiffness, cap):
    sim = linear_sim(0.1, damping=0.0)
    np.testing.assert_array_equal(sim.stiffness, [1.0])
    sim.set_stiffness(stiffness)
    np.testing.assert_array_equal(sim.stiffness, [stiffness])
    # A 2 rad error asks for 42 N·m: exactly the cap comes out, both ways.
    assert delivered_torque(sim, 0.1, 2.0) == pytest.approx(cap, abs=1e-12)
    assert sim.drive_torques[0] == pytest.approx(cap, abs=1e-12)
    assert delivered_torque(sim, 0.1, -2.0) == pytest.approx(-cap, abs=1e-12)
    assert sim.drive_torques[0] == pytest.approx(-cap, abs=1e-12)
    # The stiffness is kept across resets (delivered_torque resets) and snapshots: a state saved here and
    # restored into a simulator at another stiffness brings this one back, and the cap with it.
    np.testing.assert_array_equal(sim.stiffness, [stiffness])
    saved = sim.get_state()
    other = linear_sim(0.1, damping=0.0)
    other.set_stiffness(0.75)
    other.set_state(saved)
    np.testing.assert_array_equal(other.stiffness, [stiffness])
    assert delivered_torque(other, 0.1, 2.0) == pytest.approx(cap, abs=1e-12)


def test_a_small_error_is_not_capped():
    """0.05 rad at stiffness 0.5 asks for 1.05 N·m < 2.5 N·m: the implicit PD's torque,
    kp e / (1 + dt (kd + dt kp / 2) / I), not the cap."""
    sim = linear_sim(0.1, damping=0.0)
    sim.set_stiffness(0.5)
    inertia = 0.1 + sim.options["armature"]
    expected = KP * 0.05 / (1 + DT * (KD + DT * KP / 2) / inertia)
    assert delivered_torque(sim, 0.1, 0.05) == pytest.approx(expected, rel=1e-12)
    # What the simulator reports as delivered is that torque (the implicit one, not kp e).
    assert sim.drive_torques[0] == pytest.approx(expected, rel=1e-12)
    sim.reset(q=[0.0], v=[0.0])
    np.testing.assert_array_equal(sim.drive_torques, [0.0])


def test_stiffness_zero_leaves_the_nao_free_as_zero_torque_does(nao):
    limp = fb.Sim(nao)
    free = fb.Sim(nao, drive="position")
    limp.reset()
    free.reset()
    free.set_stiffness(0.0)
    rng = np.random.default_rng(3)
    for _ in range(150):
        free.step(rng.uniform(-1, 1, free.nu), n=10)  # any targets, held for a DCM cycle
        limp.step(np.zeros(limp.nu), n=10)
        np.testing.assert_array_equal(free.q, limp.q)
        np.testing.assert_array_equal(free.v, limp.v)
    assert free.q[2] < 0.2  # it collapsed


def test_position_runs_are_deterministic_and_replay_with_their_stiffness(nao):
    def run(sim, seed, cycles=40):
        rng = np.random.default_rng(seed)
        out = []
        base = sim.targets
        for _ in range(cycles):
            sim.set_stiffness(rng.uniform(0.3, 1.0, sim.nu))
            sim.step(base + rng.normal(0, 0.02, sim.nu), n=10)
            out.append(np.concatenate([sim.q, sim.v, sim.fsr()]))
        return np.array(out)

    a, b = (fb.Sim(nao, drive="position", fsr_noise=0.1, seed=4) for _ in range(2))
    a.reset()
    b.reset()
    np.testing.assert_array_equal(run(a, 1), run(b, 1))
    state = a.get_state()
    stiffness = a.stiffness
    first = run(a, 2)
    a.set_stiffness(0.1)
    a.set_state(state)
    np.testing.assert_array_equal(a.stiffness, stiffness)
    np.testing.assert_array_equal(run(a, 2), first)
    # Through bytes and pickle, into a fresh simulator, and the simulator itself pickled.
    c = fb.Sim(nao, drive="position", fsr_noise=0.1, seed=4)
    c.set_state(fb.SimState.from_bytes(state.to_bytes()))
    np.testing.assert_array_equal(run(c, 2), first)
    a.set_state(state)
    twin = pickle.loads(pickle.dumps(a))
    assert twin.drive == "position"
    np.testing.assert_array_equal(run(twin, 2), first)


def test_the_standing_nao_holds_its_pose_for_5_s_under_the_position_drive(nao):
    sim = fb.Sim(nao, drive="position")
    sim.reset()
    q0, targets = sim.q, sim.targets
    iq = np.asarray(sim.actuated_q_indices)
    for _ in range(50):
        sim.step(targets, n=100)
        assert sim.q[2] > q0[2] - 0.02  # upright all along
    sag = q0[2] - sim.q[2]
    err = np.abs(sim.q[iq] - targets)
    worst = sim.actuated_joint_names[int(err.argmax())]
    print(f"after 5 s: the base {sag * 1e3:.2f} mm lower, joints {err.max():.4f} rad off at worst ({worst}), "
          f"mean {err.mean():.4f} rad, base speed {np.linalg.norm(sim.v[:3]):.1e} m/s")
    assert sim.time == pytest.approx(5.0)
    assert sag < 0.01 and err.max() < 0.1
    assert {c["geometry"] for c in sim.contacts()} == {"l_sole", "r_sole"}
    assert np.linalg.norm(sim.v[:3]) < 1e-3  # at rest


def test_step_without_targets_holds_the_last_ones():
    a, b = linear_sim(0.05), linear_sim(0.05)
    a.step([0.3])
    b.step([0.3])
    a.step(n=200)
    b.step([0.3], n=200)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.targets, [0.3])


def test_drive_options_are_validated(nao):
    with pytest.raises(ValueError, match="^drive must be one of 'torque', 'position', got 'velocity'"):
        fb.Sim(nao, drive="velocity")
    with pytest.raises(ValueError, match="^drive must be a string"):
        fb.Sim(nao, drive=1)
    with pytest.raises(ValueError, match="^kp must be >= 0"):
        fb.Sim(nao, drive="position", kp=-1.0)
    with pytest.raises(ValueError, match="^kd must be finite"):
        fb.Sim(nao, drive="position", kd=float("nan"))
    sim = fb.Sim(nao, drive="position", kp=30.0, kd=0.5)
    assert sim.drive == "position" and sim.options["kp"] == 30.0 and sim.options["kd"] == 0.5
    assert fb.Sim(nao, **sim.options).options == sim.options
    for bad, message in [(1.5, r"^stiffness must be in \[0, 1\], got 1.5"), (-0.1, r"^stiffness must be in \[0, 1\]"),
                         (True, "^stiffness must be a number, got a bool"), (np.nan, "^stiffness must be finite"),
                         (np.zeros(3), rf"^stiffness must have shape \({sim.nu},\)"), ("x", "^stiffness must be")]:
        with pytest.raises(ValueError, match=message):
            sim.set_stiffness(bad)
    np.testing.assert_array_equal(sim.stiffness, np.ones(sim.nu))  # unchanged
    with pytest.raises(ValueError, match="^the stiffness is the position drive's"):
        fb.Sim(nao).set_stiffness(0.5)


# --- options through their setter (issue 11) -----------------------------------------------------------

def test_gravity_set_after_construction_drives_the_dynamics_and_the_imu(nao):
    sim = fb.Sim(nao)
    sim.reset()
    q = sim.q  # the standing posture (all joints inside their limits)
    q[2] = 10.0  # in the air
    sim.set_options(gravity=(0.0, 0.0, -1.62))
    np.testing.assert_array_equal(sim.gravity, [0.0, 0.0, -1.62])
    assert list(sim.options["gravity"]) == [0.0, 0.0, -1.62]
    sim.reset(q=q)
    sim.step()
    assert sim.v[2] == pytest.approx(-1.62 * sim.dt, abs=1e-9)  # free fall at the new g
    assert np.abs(sim.imu()["accelerometer"]).max() < 1e-6  # and the IMU, falling with it, reads nothing


def test_a_bad_option_through_the_setter_raises_and_changes_nothing(nao):
    sim = fb.Sim(nao, friction=0.6)
    sim.reset()
    before, state = sim.options, sim.get_state()
    with pytest.raises(ValueError, match="^friction must be >= 0, got -0.5"):
        sim.set_options(friction=-0.5)
    with pytest.raises(ValueError, match="^dt must be > 0"):
        sim.set_options(friction=0.3, dt=0.0)
    with pytest.raises(TypeError, match=r"^Sim.set_options\(\) got an unexpected keyword argument 'frction'"):
        sim.set_options(frction=0.3)
    assert sim.options == before and sim.friction == 0.6 and sim.get_state() == state
    sim.set_options(friction=0.3, drive="position")
    assert sim.friction == 0.3 and sim.drive == "position" and sim.options["dt"] == before["dt"]
    assert fb.Sim(nao, **sim.options).options == sim.options


@pytest.fixture(scope="module")
def nao() -> fb.Model:
    return fb.Model.nao()


def test_the_balance_law_through_position_drives_completes_the_task_and_survives_a_push():
    """The law at 100 Hz, its torques turned into targets (q* = q + τ/kp + (kd/kp + dt/2) q̇): the quick
    balance task completes inside the same margins as with torque drives, the delivered torques stay under
    the limits, and the push trials run on position drives (a 1 N·s push survived, 4 N·s not)."""
    from floatbase.balance import QUICK_PARAMS

    runs = {}
    for drive in ("torque", "position"):
        sim = fb.Sim(fb.Model.nao(), drive=drive)
        sim.reset()
        runs[drive] = fb.run_balance_task(sim, **QUICK_PARAMS)
        assert runs[drive]["completed"], (drive, runs[drive]["failure"])
    t, p = runs["torque"], runs["position"]
    assert p["max_torque_ratio"] < 0.9
    assert p["min_com_margin"] > 0.03 and abs(p["min_com_margin"] - t["min_com_margin"]) < 5e-3
    assert p["max_com_error"] < 5e-3
    position = {"drive": "position"}
    assert fb.push_survives("double", (1.0, 0.0, 0.0), options=position)
    assert not fb.push_survives("double", (4.0, 0.0, 0.0), options=position)
