"""The balance task and the push trials from Python, and the `python -m floatbase balance` command."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import floatbase as fb
from floatbase.balance import QUICK_PARAMS


@pytest.fixture(scope="module")
def full_run():
    """The balance task with its default phases (36 s simulated) on the default simulator."""
    sim = fb.Sim(fb.Model.nao())
    return sim, fb.run_balance_task(sim)


def test_the_nao_completes_the_balance_task(full_run):
    sim, r = full_run
    assert r["completed"] and r["failure"] is None
    assert r["duration"] == pytest.approx(36.1)
    ss = r["single_support_time"]
    assert ss.shape == (2,) and np.all(ss >= 10.0), ss          # >= 10 s on each foot alone
    assert r["min_com_margin"] > 0.0                          # COG always over the support polygon
    assert r["max_stance_slip"] < 2e-3                         # the stance sole does not slip
    assert r["max_torque_ratio"] <= 0.8                        # torque margin on one foot (issue 12: seen 0.763)
    assert r["max_com_error"] < 2e-3
    s = r["samples"]
    n = len(s["time"])
    assert n == round(r["duration"] / (r["dt"] * r["log_every"]))
    assert s["com"].shape == (n, 3) and s["com_target"].shape == (n, 3)
    assert s["com_margin"].shape == (n,) and np.min(s["com_margin"]) >= r["min_com_margin"]
    assert s["sole_force"].shape == (n, 2) and s["tau"].shape == (n, sim.nu)
    assert s["soles"].shape == (n, 2, 3) and s["q"].shape == (n, sim.nq)
    assert len(s["phase"]) == n and len(s["support"]) == n
    assert all(p.ndim == 2 and p.shape[1] == 2 for p in s["support"])
    assert np.all(np.abs(s["tau"]) <= np.asarray(r["effort_limits"]) + 1e-12)
    # The phases, in order, both sides.
    names = [p[0] for p in r["phases"]]
    assert names[:4] == ["pause", "shift_left", "lift_right", "balance_on_left"]
    assert "balance_on_right" in names and set(s["phase"]) <= set(names)
    # While balancing on the left foot, the right one carries nothing.
    on_left = np.array([p == "balance_on_left" for p in s["phase"]])
    assert np.all(s["sole_force"][on_left, 1] == 0.0) and np.all(s["sole_force"][on_left, 0] > 40.0)
    # The simulator was left at the end of the run.
    assert sim.time == pytest.approx(r["duration"])


def test_runs_are_deterministic():
    a = fb.run_balance_task(fb.Sim(fb.Model.nao()), **QUICK_PARAMS)
    b = fb.run_balance_task(fb.Sim(fb.Model.nao()), **QUICK_PARAMS)
    assert a["completed"] and b["completed"]
    for k in ("single_support_time", "min_com_margin", "max_stance_slip", "max_torque_ratio", "max_com_error"):
        assert np.array_equal(a[k], b[k]), k
    for k, x in a["samples"].items():
        if k == "support":
            assert all(np.array_equal(p, q) for p, q in zip(x, b["samples"][k]))
        elif k == "phase":
            assert x == b["samples"][k]
        else:
            assert np.array_equal(x, b["samples"][k]), k


def test_the_python_loop_reproduces_run_balance_task_exactly():
    """BalanceTask.targets + BalanceController.compute + Sim.step from Python, tick by tick, give the
    run_balance_task trajectory bit for bit (the bindings pass targets, contacts, joints, frames exactly)."""
    params = dict(QUICK_PARAMS, balance_time=0.3, sides=["right"])
    ref = fb.run_balance_task(fb.Sim(fb.Model.nao()), 10, **params)
    assert ref["completed"]
    m = fb.Model.nao()
    sim = fb.Sim(m)
    sim.reset()
    task = fb.BalanceTask(m, sim.q, **params)
    assert task.duration == pytest.approx(ref["duration"])
    assert task.phases == ref["phases"]
    ctrl = fb.BalanceController(m, sim.q)
    ticks = round(task.duration / sim.dt)
    qs, seen = [], set()
    for tick in range(ticks):
        t = tick * sim.dt
        tg = task.targets(t, ctrl.q_des)
        phase = tg.pop("phase")
        seen.add(phase)
        assert task.phase_at(t)[0] == phase
        tau = ctrl.compute(sim.q, sim.v, **tg, dt=sim.dt)
        sim.step(tau)
        if tick % 10 == 0:
            qs.append(sim.q)
    assert {"lift_left", "put_down_left", "balance_on_right"} <= seen
    assert np.array_equal(np.array(qs), ref["samples"]["q"])


def test_balance_task_targets():
    m = fb.Model.nao()
    sim = fb.Sim(m)
    sim.reset()
    task = fb.BalanceTask(m, sim.q, balance_time=2.0, sides=("right", "left"), com_offset=(0.01, 0.0))
    assert task.params["sides"] == ("right", "left") and task.params["balance_time"] == 2.0
    assert task.phases[1][0] == "shift_right"
    c = task.stance_com("right")
    assert c[1] < -0.03 and np.isclose(c[2], task.initial_com[2])
    q = sim.q
    tg = task.targets(0.1, q)
    assert tg["phase"] == "pause" and tg["contacts"] == {"l_sole": True, "r_sole": True}
    assert np.allclose(tg["com"], task.initial_com) and tg["joints"] == {} and tg["frames"] == {}
    start, _ = [(p[1], p[2]) for p in task.phases if p[0] == "lift_left"][0]
    tg = task.targets(start + 0.5, q)
    assert tg["contacts"] == {"l_sole": False, "r_sole": True}
    # The lifted leg follows its joint trajectory, and the stance-side arm is held raised sideways.
    assert set(tg["joints"]) == {"LHipYawPitch", "LHipRoll", "LHipPitch", "LKneePitch", "LAnklePitch", "LAnkleRoll",
                                 "RShoulderRoll"}
    assert tg["joints"]["RShoulderRoll"][0] == pytest.approx(q[m.joint_names.index("RShoulderRoll") + 6] - 0.9)
    start, _ = [(p[1], p[2]) for p in task.phases if p[0] == "put_down_left"][0]
    tg = task.targets(start + 0.1, q)
    assert set(tg["frames"]) == {"l_sole"} and tg["frames"]["l_sole"]["rotation"].shape == (3, 3)
    assert set(tg["joints"]) == {"RShoulderRoll"}
    flat = fb.BalanceTask(m, sim.q, arm_abduction=0.0).targets(start + 0.1, q)
    assert "RShoulderRoll" not in flat["joints"]
    assert task.phase_at(task.duration + 1.0)[0] == "done"
    # `lift_roll`: the lifted leg's hip rolls away from the stance leg over the lift and its ankle back by as
    # much (the sole level): the left leg lifted (on the right foot), its hip roll away is positive.
    held = [p[1] for p in task.phases if p[0] == "balance_on_right"][0] + 0.1  # the lift's end, held
    low = fb.BalanceTask(m, sim.q, sides=("right", "left")).targets(held, q)["joints"]
    rolled = fb.BalanceTask(m, sim.q, sides=("right", "left"), lift_roll=0.2).targets(held, q)["joints"]
    assert rolled["LHipRoll"][0] == pytest.approx(low["LHipRoll"][0] + 0.2)
    assert rolled["LAnkleRoll"][0] == pytest.approx(low["LAnkleRoll"][0] - 0.2)
    assert all(rolled[j] == low[j] for j in ("LHipPitch", "LKneePitch", "LAnklePitch"))
    with pytest.raises(ValueError, match="lift_roll must be >= 0, got -0.1"):
        fb.BalanceTask(m, sim.q, lift_roll=-0.1)


@pytest.mark.parametrize("stance", ["double", "single"])
def test_a_small_push_is_survived_and_a_huge_one_is_not(stance):
    assert fb.push_survives(stance, (0.05, 0.0, 0.0), horizon=2.0)
    assert not fb.push_survives(stance, (5.0, 0.0, 0.0), horizon=2.0)
    assert not fb.push_survives(stance, (0.0, -5.0, 0.0), duration=0.1, horizon=2.0)


def test_largest_survived_impulse_is_bracketed_by_trials():
    j = fb.largest_survived_impulse("double", 0.0, high=4.0, tolerance=0.5)
    assert 0.0 < j < 4.0
    assert fb.push_survives("double", (j, 0.0, 0.0))
    assert not fb.push_survives("double", (j + 0.5, 0.0, 0.0))


def test_push_options_are_the_simulators():
    assert fb.push_survives("double", (0.05, 0, 0), horizon=0.5, options=fb.Sim(fb.Model.nao()).options)
    with pytest.raises(ValueError, match="friction"):
        fb.push_survives("double", (0.05, 0, 0), options={"friction": -1.0})


def test_balance_command_writes_the_summary_plots_and_animation(tmp_path):
    out = tmp_path / "balance"
    r = subprocess.run([sys.executable, "-m", "floatbase", "balance", "--quick", "--frames", "12", "--out", str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "completed" in r.stdout and "animation" in r.stdout
    s = json.loads((out / "summary.json").read_text())
    assert s["completed"] is True and s["quick"] is True
    for k in ("single_support_time", "min_com_margin", "max_stance_slip", "max_torque_ratio", "max_com_error",
              "params", "gains", "sim_options", "wall_seconds", "us_per_tick"):
        assert k in s, k
    assert s["min_com_margin"] > 0 and s["max_torque_ratio"] <= 1.0 and s["animation_frames"] == 12
    for name in ("cog_top.png", "cog_time.png", "sole_forces.png", "torques.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
    from PIL import Image

    with Image.open(out / "balance.gif") as im:
        assert im.format == "GIF" and im.n_frames == 12


def test_balance_function_without_animation(tmp_path):
    from floatbase import balance

    msgs = []
    s = balance.run(str(tmp_path), quick=True, animation=False, params={"sides": ["left"]}, progress=msgs.append)
    assert s["completed"] and tuple(s["params"]["sides"]) == ("left",)
    assert not (tmp_path / "balance.gif").exists() and (tmp_path / "summary.json").exists()
    assert any("completed" in m for m in msgs)


def test_the_completion_measure_runs_and_counts(tmp_path):
    from floatbase import completion

    r = completion.completion(seeds=3, start=7, seconds=0.5, num_threads=1)
    assert r["seeds"] == 3 and r["completed"] + len(r["falls"]) == 3 and 0 <= r["rate"] <= 1
    out = tmp_path / "c.json"
    completion.main(["--seeds", "2", "--seconds", "0.3", "--threads", "1", "--json", str(out)])
    assert json.loads(out.read_text())["seeds"] == 2


def test_the_completion_measure_takes_the_envs_random_pushes_when_asked(tmp_path):
    """With `random_pushes` the episodes get the env's random pushes, drawn from each seed: 4-5 N·s every
    0.3-0.5 s fell every robot of NaoBalance (the stepping law's too) within 2 s, where with no push (the
    default) every one stands, and the same seeds fall the same way again; the CLI passes the stepping law
    and the push ranges through."""
    from floatbase import completion

    hard = dict(push_impulse=(4.0, 5.0), push_interval=(0.3, 0.5))
    kw = dict(env_id="floatbase/NaoBalance-v3", seeds=3, seconds=2.0, num_threads=1, stepping=True, **hard)
    assert completion.completion(**kw)["rate"] == 1.0
    pushed = completion.completion(random_pushes=True, **kw)
    assert pushed["rate"] == 0.0 and {f["failure"] for f in pushed["falls"]} == {"fallen"}, pushed["falls"]
    assert completion.completion(random_pushes=True, **kw)["falls"] == pushed["falls"], "the same seeds, the same falls"
    out = tmp_path / "p.json"
    completion.main(["--env", "floatbase/NaoBalance-v3", "--stepping", "--random-pushes", "--push-impulse", "4", "5",
                     "--push-interval", "0.3", "0.5", "--seeds", "2", "--seconds", "2", "--threads", "1", "--json", str(out)])
    saved = json.loads(out.read_text())
    assert saved["stepping"] is True and saved["random_pushes"] is True and saved["push_impulse"] == [4.0, 5.0]
    assert saved["rate"] == 0.0


@pytest.mark.parametrize("strength", [0.9, 1.05, 1.1])
def test_the_one_leg_task_survives_motors_weaker_or_stronger_than_the_model(strength):
    """The failure the margins fixed: with everything else nominal, a motor strength of 1.05 used to fell
    every robot in the lift (the swing sole was held at zero load and tilted on its edge)."""
    from floatbase import completion

    exact = dict(mass_randomization=0.0, com_randomization=0.0, friction=0.8, latency=0, gyro_noise=0.0,
                 accelerometer_noise=0.0, encoder_noise=0.0, encoder_velocity_noise=0.0, fsr_noise=0.0)
    r = completion.completion(seeds=2, seconds=6.0, num_threads=1, motor_strength=strength, **exact)
    assert r["rate"] == 1.0, r["falls"]


def test_default_randomised_one_leg_robots_complete_with_the_law_alone():
    """A CI-sized sample of `python -m floatbase.completion` (200 of 200 measured on seeds 10000-10199)."""
    from floatbase import completion

    r = completion.completion(seeds=24, start=20_000, seconds=6.0)
    assert r["completed"] == 24, r["falls"]
