"""The Sim API: shapes and properties, and bad inputs — a ValueError naming the problem, the simulator
still usable afterwards; a diverging step raises SimulationDiverged and keeps the last finite state."""

from __future__ import annotations

import os
import re
import subprocess
import sys

import numpy as np
import pytest

import floatbase as fb


@pytest.fixture(scope="module")
def nao() -> fb.Model:
    return fb.Model.nao()


@pytest.fixture
def sim(nao) -> fb.Sim:
    s = fb.Sim(nao)
    s.reset()
    return s


def still_works(sim: fb.Sim):
    t = sim.time
    sim.step(np.zeros(sim.nu))
    assert sim.time == pytest.approx(t + sim.dt)
    assert np.isfinite(sim.q).all() and np.isfinite(sim.v).all()


def test_properties(nao, sim):
    # One motor drives LHipYawPitch and RHipYawPitch: 25 actuators, RHipYawPitch follows LHipYawPitch.
    assert (sim.nq, sim.nv, sim.nu) == (nao.nq, nao.nv, nao.nv - 7) and nao.nu == 25
    assert nao.couplings == [("LHipYawPitch", "RHipYawPitch", 1.0, 0.0)]
    assert sim.dt == 0.001 and sim.friction == 0.8 and sim.time == 0.0 and sim.steps == 0
    assert sim.model is nao
    r = nao.joint_names.index("RHipYawPitch") - 1
    assert sim.actuated_joint_names == [n for n in nao.joint_names[1:] if n != "RHipYawPitch"] == nao.actuated_joint_names
    assert sim.actuated_v_indices == [k for k in range(6, nao.nv) if k != 6 + r]
    assert sim.actuated_q_indices == [k for k in range(7, nao.nq) if k != 7 + r]
    np.testing.assert_array_equal(sim.gravity, [0.0, 0.0, -9.81])
    np.testing.assert_array_equal(sim.ground_normal, [0.0, 0.0, 1.0])
    for a, n in ((sim.q, nao.nq), (sim.v, nao.nv), (sim.targets, sim.nu)):
        assert a.shape == (n,) and a.dtype == np.float64
    q = sim.q
    q[0] = 100.0  # a copy
    assert sim.q[0] != 100.0
    assert "floatbase.Sim" in repr(sim) and "SimState" in repr(sim.get_state())
    o = sim.options
    assert o["dt"] == 0.001 and o["friction"] == 0.8 and o["seed"] == 0 and o["joint_stops"] is True
    assert o["damping"] > 0 and o["armature"] > 0 and o["drive"] == "torque" and o["kp"] == 21.1 and o["kd"] == 1.0
    assert sim.drive == "torque" and sim.stiffness.shape == (sim.nu,)


def test_reset_standing_is_on_the_ground_at_rest(nao, sim):
    q = sim.q
    assert np.all(sim.v == 0)
    assert abs(np.linalg.norm(q[3:7]) - 1) < 1e-12
    # The soles touch the ground, flat.
    for s in ("l_sole", "r_sole"):
        m = nao.frame_placement(q, s)
        assert abs(m[2, 3]) < 1e-3 and m[2, 2] > 0.9999
    np.testing.assert_array_equal(sim.targets, q[sim.actuated_q_indices])  # the position drive's targets follow the reset


def test_reset_to_a_state_and_options_round_trip(nao):
    sim = fb.Sim(nao, dt=0.002, friction=0.5, seed=4, gravity=(0, 0, -1.62), ground_tilt=0.1,
                 contact_margin=0.003, stabilization=0.3, joint_stops=False, damping=0.01, coulomb=0.0,
                 armature=0.01, torque_limits=False, speed_torque=False, kp=3.0, kd=0.2, gyro_noise=0.1,
                 accelerometer_noise=0.2, fsr_noise=0.3, solver_iterations=50, solver_tolerance=1e-9)
    again = fb.Sim(nao, **sim.options)
    assert again.options == sim.options
    assert sim.dt == 0.002 and sim.friction == 0.5
    np.testing.assert_allclose(sim.ground_normal, [0.0, -np.sin(0.1), np.cos(0.1)])
    q = nao.neutral()
    q[2] = 1.0
    v = np.linspace(-1, 1, nao.nv)
    sim.reset(q=q, v=v)
    np.testing.assert_array_equal(sim.q, q)
    # The coupled joint's velocity follows its primary (LHipYawPitch wins, as on the robot).
    il, ir = (6 + nao.joint_names.index(j) - 1 for j in ("LHipYawPitch", "RHipYawPitch"))
    assert v[ir] != v[il] and sim.v[ir] == v[il]
    v[ir] = v[il]
    np.testing.assert_array_equal(sim.v, v)
    sim.reset(q=q)
    assert np.all(sim.v == 0)
    np.testing.assert_array_equal(sim.on_ground(q)[3:], q[3:])


def test_contacts_are_dicts_of_world_quantities(sim):
    sim.step(np.zeros(sim.nu))
    cs = sim.contacts()
    assert len(cs) == 8
    for c in cs:
        assert set(c) == {"body", "joint", "geometry", "point", "normal", "force", "distance"}
        assert c["geometry"] in ("l_sole", "r_sole") and c["body"] in ("l_ankle", "r_ankle")
        assert c["joint"] in ("LAnkleRoll", "RAnkleRoll")
        assert c["point"].shape == c["normal"].shape == c["force"].shape == (3,)
        assert isinstance(c["distance"], float)
    p, f, d = sim.contact_arrays()
    assert p.shape == f.shape == (8, 3) and d.shape == (8,)
    np.testing.assert_array_equal(f, [c["force"] for c in cs])


def test_position_targets_hold_the_posture(nao):
    """With the position drive (kp, kd) the NAO stands at its held targets (the reset posture)."""
    sim = fb.Sim(nao, drive="position", kp=20.0, kd=0.5)
    sim.reset()
    q0 = sim.q
    sim.step(n=2000)
    assert np.abs(sim.q[7:] - q0[7:]).max() < 0.05 and np.linalg.norm(sim.q[:3] - q0[:3]) < 5e-3
    # New targets move the joints there.
    t = sim.targets
    t[sim.actuated_joint_names.index("HeadYaw")] = 0.5
    sim.step(t, n=1000)
    assert sim.q[7 + sim.actuated_joint_names.index("HeadYaw")] == pytest.approx(0.5, abs=0.02)
    # Without gains the targets do nothing: it collapses.
    limp = fb.Sim(nao)
    limp.reset()
    limp.step(np.zeros(limp.nu), n=2000)
    assert limp.q[2] < q0[2] - 0.05


def test_torques_are_clipped_to_the_limits(nao):
    """A command far above the limits acts as the limit itself."""
    a, b = fb.Sim(nao), fb.Sim(nao)
    a.reset()
    b.reset()
    eff = nao.effort_limits[a.actuated_v_indices]
    sign = np.where(np.arange(a.nu) % 2 == 0, 1.0, -1.0)
    for _ in range(50):
        a.step(1e3 * sign)
        b.step(eff * sign)
    np.testing.assert_array_equal(a.q, b.q)


# --- bad inputs -------------------------------------------------------------------------------------------

def test_bad_tau(sim):
    n = sim.nu
    for bad, shape in [(np.zeros(n - 1), f"({n - 1},)"), (np.zeros(n + 1), f"({n + 1},)"),
                       (np.zeros((n, 1)), f"({n}, 1)"), ([], "(0,)")]:
        with pytest.raises(ValueError, match=re.escape(f"tau must have shape ({n},), got {shape}")):
            sim.step(bad)
    for x in (np.nan, np.inf):
        tau = np.zeros(n)
        tau[3] = x
        with pytest.raises(ValueError, match="^tau contains NaN or inf$"):
            sim.step(tau)
    with pytest.raises(ValueError, match="^tau "):
        sim.step("abc")
    with pytest.raises(ValueError, match="^n must be >= 0, got -1"):
        sim.step(np.zeros(n), n=-1)
    with pytest.raises(ValueError, match="^n must be at most"):  # not OverflowError
        sim.step(np.zeros(n), n=2**64)
    assert sim.steps == 0
    still_works(sim)


def test_bad_push(sim):
    with pytest.raises(ValueError, match="^unknown body 'nope'"):
        sim.push("nope", [1, 0, 0], 0.1)
    with pytest.raises(ValueError, match="body must be a link or frame name"):
        sim.push(3, [1, 0, 0], 0.1)
    with pytest.raises(ValueError, match="'universe' is fixed to the world"):
        sim.push("universe", [1, 0, 0], 0.1)
    with pytest.raises(ValueError, match=r"^impulse must have shape \(3,\), got \(2,\)"):
        sim.push("torso", [1, 0], 0.1)
    with pytest.raises(ValueError, match="^impulse contains NaN or inf"):
        sim.push("torso", [np.nan, 0, 0], 0.1)
    with pytest.raises(ValueError, match="^duration must be >= 0, got -1"):
        sim.push("torso", [1, 0, 0], -1.0)
    with pytest.raises(ValueError, match="^duration must be finite"):
        sim.push("torso", [1, 0, 0], float("inf"))
    still_works(sim)
    sim.push("LTibia", [0.1, 0, 0], 0.01)  # any link name works, and joint names too
    sim.push("LKneePitch", [0.1, 0, 0])
    still_works(sim)


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"dt": -0.001}, "dt must be > 0, got -0.001"),
        ({"dt": 0.0}, "dt must be > 0, got 0"),
        ({"dt": float("nan")}, "dt must be finite, got NaN"),
        ({"dt": "fast"}, "dt must be a number, got str"),
        ({"dt": 1e300}, r"dt must be in \(0, 1\] s, got 1e300"),
        ({"dt": 2.0}, r"dt must be in \(0, 1\] s, got 2.0"),
        ({"friction": -0.1}, "friction must be >= 0, got -0.1"),
        ({"seed": -1}, r"seed must be an integer in \[0, 2\*\*64\), got -1"),
        ({"seed": 1.5}, "seed must be an integer, got float"),
        ({"gravity": (0, 0)}, r"gravity must have shape \(3,\), got \(2,\)"),
        ({"gravity": (0, 0, np.inf)}, "gravity contains NaN or inf"),
        ({"ground_tilt": 2.0}, r"ground_tilt must be an angle in radians in \(-pi/2, pi/2\), got 2"),
        ({"contact_margin": -1}, "contact_margin must be >= 0, got -1"),
        ({"stabilization": 1.5}, r"stabilization must be in \[0, 1\], got 1.5"),
        ({"joint_stops": "yes"}, "joint_stops must be True or False, got str"),
        ({"torque_limits": 1}, "torque_limits must be True or False, got int"),
        ({"damping": -1}, "damping must be >= 0, got -1"),
        ({"coulomb": np.nan}, "coulomb must be finite, got NaN"),
        ({"coulomb_velocity": 0}, "coulomb_velocity must be > 0, got 0"),
        ({"armature": -0.1}, "armature must be >= 0"),
        ({"kp": -1}, "kp must be >= 0"),
        ({"kd": True}, "kd must be a number, got a bool"),
        ({"gyro_noise": -1}, "gyro_noise must be >= 0"),
        ({"solver_iterations": 0}, r"solver_iterations must be in \[1, 1000000\], got 0"),
        ({"solver_iterations": 2.5}, "solver_iterations must be an integer, got float"),
        ({"solver_tolerance": -1e-3}, "solver_tolerance must be >= 0"),
    ],
)
def test_bad_options(nao, kw, message):
    with pytest.raises(ValueError, match="^" + message):
        fb.Sim(nao, **kw)


def test_options_are_keyword_only(nao):
    with pytest.raises(TypeError):
        fb.Sim(nao, 0.001)
    with pytest.raises(TypeError):
        fb.Sim("not a model")


def test_bad_reset_and_targets(nao, sim):
    q = nao.neutral()
    with pytest.raises(ValueError, match=rf"^q must have shape \({nao.nq},\), got \({nao.nq - 1},\)"):
        sim.reset(q=q[:-1])
    bad = q.copy()
    bad[3:7] = (0, 0, 0, 2.0)
    with pytest.raises(ValueError, match=r"^q: the base quaternion q\[3:7\] must have unit norm, got 2"):
        sim.reset(q=bad)
    with pytest.raises(ValueError, match=rf"^v must have shape \({nao.nv},\)"):
        sim.reset(q=q, v=np.zeros(3))
    with pytest.raises(ValueError, match="^v contains NaN or inf"):
        sim.reset(q=q, v=np.full(nao.nv, np.nan))
    with pytest.raises(ValueError, match="^seed must be an integer in"):
        sim.reset(seed=-3)
    pos = fb.Sim(nao, drive="position")
    with pytest.raises(ValueError, match=rf"^targets must have shape \({sim.nu},\)"):
        pos.step(np.zeros(3))
    with pytest.raises(ValueError, match="^targets contains NaN or inf"):
        pos.step(np.full(sim.nu, np.inf))
    with pytest.raises(ValueError, match="^stiffness must be in"):
        pos.set_stiffness(1.5)
    with pytest.raises(ValueError, match="^the stiffness is the position drive's"):
        sim.set_stiffness(0.5)
    with pytest.raises(ValueError, match=r"^q: the base quaternion"):
        sim.on_ground(bad)
    assert sim.steps == 0 and sim.q[2] > 0.3  # untouched: still standing
    still_works(sim)


def test_bad_states(nao, sim):
    box = fb.Model.from_urdf_string(
        '<robot name="b"><link name="b"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" '
        'iyy="0.01" iyz="0" izz="0.01"/></inertial><collision><geometry><sphere radius="0.1"/></geometry>'
        "</collision></link></robot>")
    other = fb.Sim(box)
    with pytest.raises(ValueError, match="^the state does not belong to this simulator's model"):
        sim.set_state(other.get_state())
    for junk in (b"", b"garbage", sim.get_state().to_bytes()[:-3], sim.get_state().to_bytes() + b"x"):
        with pytest.raises(ValueError, match="^not a floatbase SimState"):
            fb.SimState.from_bytes(junk)
    with pytest.raises(TypeError):
        sim.set_state("state")
    still_works(sim)


def test_a_diverging_step_raises_simulation_diverged_and_keeps_the_last_finite_state(nao):
    sim = fb.Sim(nao, torque_limits=False, joint_stops=False)
    sim.reset()
    assert issubclass(fb.SimulationDiverged, RuntimeError)
    huge = np.full(sim.nu, 1e200)
    with pytest.raises(fb.SimulationDiverged, match="diverged at t = "):
        for _ in range(5):
            sim.step(huge)
    assert np.isfinite(sim.q).all() and np.isfinite(sim.v).all()
    before = sim.get_state()
    with pytest.raises(fb.SimulationDiverged):
        sim.step(huge, n=3)
    assert sim.get_state() == before  # nothing committed
    sim.reset()
    still_works(sim)


def test_random_garbage_never_crashes(nao):
    """Junk of every kind through every method: only ValueError/TypeError, no panic, no crash."""
    code = r"""
import sys, numpy as np, floatbase as fb
m = fb.Model.nao(); sim = fb.Sim(m); sim.reset(); pos = fb.Sim(m, drive="position")
rng = np.random.default_rng(int(sys.argv[1]))
def junk(n):
    k = rng.integers(9)
    if k == 0: return rng.normal(size=rng.integers(0, 2 * n + 2))
    if k == 1: return rng.normal(size=(n, 2))
    if k == 2: return rng.choice([np.nan, np.inf, 1e308, -0.0, 5e-324], size=n)
    if k == 3: return None
    if k == 4: return "x"
    if k == 5: return rng.normal(size=n) * 10.0 ** rng.integers(-300, 300)
    if k == 6: return float(rng.normal())
    if k == 7: return [1.0] * n
    return object()
names = ["step", "reset", "push", "set_stiffness", "on_ground", "set_state", "from_bytes"]
ok = err = 0
for it in range(1500):
    name = names[rng.integers(len(names))]
    try:
        if name == "step": sim.step(junk(sim.nu), n=int(rng.integers(-1, 3)))
        elif name == "reset": sim.reset(q=junk(m.nq), v=junk(m.nv))
        elif name == "push": sim.push(["torso", "nope", 1, None][rng.integers(4)], junk(3), junk(1))
        elif name == "set_stiffness": pos.set_stiffness(junk(sim.nu)); pos.step(junk(sim.nu))
        elif name == "on_ground": sim.on_ground(junk(m.nq))
        elif name == "set_state": sim.set_state(junk(3))
        else: fb.SimState.from_bytes(bytes(rng.integers(0, 256, rng.integers(0, 64), dtype=np.uint8)))
        ok += 1
    except (ValueError, TypeError, fb.SimulationDiverged):
        err += 1
    except RuntimeError as e:
        print("RuntimeError (a caught panic):", e); sys.exit(3)
    if not (np.isfinite(sim.q).all() and np.isfinite(sim.v).all()):
        print("non-finite state"); sys.exit(4)
sim.reset(); sim.step(np.zeros(sim.nu), n=10)
print(ok, err)
"""
    for seed in (1, 2):
        r = subprocess.run([sys.executable, "-c", code, str(seed)], capture_output=True, text=True, timeout=300,
                           env=dict(os.environ, RUST_BACKTRACE="0"))
        assert r.returncode == 0, f"exit {r.returncode}\n{r.stdout}\n{r.stderr[-3000:]}"
        assert "panicked" not in r.stderr, r.stderr[-3000:]


@pytest.mark.parametrize("drive", ["torque", "position"])
def test_the_hip_yaw_pitch_pair_stays_one_angle_through_random_commands_pushes_and_falls(nao, drive):
    """3 s of random commands at the limits (torques, or targets across the joint ranges), a 6 N·s
    push on the torso every 0.5 s and the falls they cause: RHipYawPitch equals LHipYawPitch to 1e-9
    rad, its velocity too, and nothing diverges."""
    sim = fb.Sim(nao, drive=drive)
    sim.reset()
    il, ir = (7 + nao.joint_names[1:].index(j) for j in ("LHipYawPitch", "RHipYawPitch"))
    vl, vr = il - 1, ir - 1
    rng = np.random.default_rng(3)
    lo, hi = nao.lower_limits[sim.actuated_q_indices], nao.upper_limits[sim.actuated_q_indices]
    effort = nao.effort_limits[sim.actuated_v_indices]
    worst, fell = 0.0, False
    for k in range(3000):
        if k % 500 == 100:
            a = rng.uniform(0, 2 * np.pi)
            sim.push("torso", [6 * np.cos(a), 6 * np.sin(a), 0.0], 0.1)
        if k % 20 == 0:
            u = rng.uniform(lo, hi) if drive == "position" else rng.choice([-1.0, 1.0], sim.nu) * effort
        sim.step(u)
        q, v = sim.q, sim.v
        worst = max(worst, abs(q[il] - q[ir]), abs(v[vl] - v[vr]))
        fell |= sim.q[2] < 0.2
    assert worst <= 1e-12, worst  # the pair equal to a few ulps of its rates (tens of rad/s): eliminated, not penalised
    assert fell and np.isfinite(sim.q).all()
