"""The capture-point stepping law from Python: ``stepping=True`` on the push trials (double support)."""

from __future__ import annotations

import math

import pytest

import floatbase as fb
from floatbase.balance import NOMINAL_ROBOT


def test_a_backward_push_is_survived_only_with_stepping():
    # 2.5 N·s backward is past the no-step law's limit (2.33 N·s); one step behind catches it.
    push = (-2.5, 0.0, 0.0)
    assert not fb.push_survives("double", push)
    assert fb.push_survives("double", push, stepping=True)


def test_a_small_push_is_survived_both_ways_without_a_step_and_stepping_is_no_worse_backward():
    assert fb.push_survives("double", (1.5, 0.0, 0.0), stepping=True)
    assert fb.push_survives("double", (1.5, 0.0, 0.0), stepping=False)
    # The stepping law lifts no foot for it (its standing feedback is not the no-step law's, though).
    assert pushed_episode(True, "torque", 1.5, 0.0) == (True, 0)
    j = fb.largest_survived_impulse("double", math.pi, high=3.0, tolerance=0.1, stepping=True)
    j0 = fb.largest_survived_impulse("double", math.pi, high=3.0, tolerance=0.1)
    # Stepping is never worse backward. (Its gain shrank with the shared hip yaw-pitch motor: +0.09 N·s
    # at 0.1 N·s resolution, against +0.2 with the two joints independent.)
    assert j >= j0


@pytest.mark.parametrize(
    "call, error, match",
    [
        (lambda: fb.push_survives("double", (1, 0, 0), stepping="yes"), ValueError, "stepping must be True or False"),
        (lambda: fb.push_survives("double", (1, 0, 0), stepping=1), ValueError, "stepping must be True or False"),
        (lambda: fb.push_survives("single", (1, 0, 0), stepping=True), ValueError, "stepping=True needs stance=\"double\""),
        (lambda: fb.largest_survived_impulse("single", 0.0, stepping=True), ValueError, "stepping=True needs stance"),
        (lambda: fb.largest_survived_impulse("double", 0.0, stepping=None), ValueError, "stepping must be True or False"),
    ],
)
def test_bad_stepping_values_raise_a_named_error(call, error, match):
    with pytest.raises(error, match=match):
        call()


# ---------------------------------------------------------------------------------------------------------
# The environments' analytic base with stepping=True (NaoBalance)
# ---------------------------------------------------------------------------------------------------------

#: Nothing random: the env with residual_scale=0 is the analytic law on the nominal robot, as the push trials.
EXACT = dict(residual_scale=0.0, **NOMINAL_ROBOT)


def pushed_episode(stepping: bool, drive: str, impulse: float, degrees: float) -> tuple[bool, int]:
    """One 4 s episode of NaoBalance-v3 with a 0.1 s torso push at 1 s: (survived, control steps with a sole
    lifted by the controller)."""
    import gymnasium as gym
    import numpy as np

    env = gym.make("floatbase/NaoBalance-v3", drive=drive, stepping=stepping, max_episode_steps=400, **EXACT)
    a = math.radians(degrees)
    push = {"time": 1.0, "body": "torso", "impulse": [impulse * math.cos(a), impulse * math.sin(a), 0.0], "duration": 0.1}
    obs, _ = env.reset(seed=0, options={"pushes": [push]})
    names = env.unwrapped.observation_names
    flags = [names.index("contact_l_sole"), names.index("contact_r_sole")]
    lifted = 0
    while True:
        obs, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, np.float32))
        lifted += int(min(obs[flags]) < 0.5)
        if terminated or truncated:
            env.close()
            return not terminated, lifted


@pytest.mark.parametrize("drive", ["torque", "position"])
def test_the_env_base_with_stepping_survives_a_push_the_no_step_law_loses(drive):
    # 3.1 N·s toward 45° is past the no-step law's limit there (2.94 N·s); the stepping law holds it (here
    # without lifting a foot: the flags stay down).
    assert pushed_episode(False, drive, 3.1, 45.0) == (False, 0)
    assert pushed_episode(True, drive, 3.1, 45.0) == (True, 0)
    # Below the ankle limit it takes no step.
    assert pushed_episode(True, drive, 1.0, 45.0) == (True, 0)


def test_the_env_base_with_stepping_steps_after_a_large_backward_push():
    survived, lifted = pushed_episode(True, "torque", 2.8, 180.0)
    assert lifted > 0  # it tries a step (and, at 2.8 N·s backward, still falls: issue 12's open goal)


@pytest.mark.parametrize("kwargs, match", [
    (dict(stepping=True, base="none"), "stepping=True is the analytic base's"),
    (dict(stepping=True, drive="position", base="pose"), "stepping=True is the analytic base's"),
    (dict(stepping="yes"), "stepping must be True or False, got str"),
])
def test_bad_env_stepping_values_raise_a_named_error(kwargs, match):
    from floatbase.envs import NaoEnv

    with pytest.raises(ValueError, match=match):
        NaoEnv(**kwargs)


@pytest.mark.parametrize("env_id, drive, pushes, steps, amplitude", [
    ("floatbase/NaoBalance-v3", "torque", dict(push_interval=(0.5, 1.0), push_impulse=(2.5, 3.5)), 200, 1.0),
    ("floatbase/NaoBalance-v3", "position", dict(push_interval=(0.5, 1.0), push_impulse=(2.5, 3.5)), 200, 1.0),
    # The one-leg task: pushes large enough to step in its pause and shift, small actions so that it gets there.
    ("floatbase/NaoOneLeg-v3", "torque", dict(push_interval=(0.3, 0.6), push_impulse=(2.0, 3.0)), 300, 0.2),
])
def test_the_env_with_stepping_passes_the_checkers_and_repeats_bit_for_bit(env_id, drive, pushes, steps, amplitude):
    import warnings

    import gymnasium as gym
    import numpy as np
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, drive=drive, stepping=True)
    assert env.unwrapped.config["stepping"] is True
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped, warn=True)
    runs = []
    names = env.unwrapped.observation_names
    flags = [names.index("contact_l_sole"), names.index("contact_r_sole")]
    for _ in range(2):
        env = gym.make(env_id, drive=drive, stepping=True, **pushes)
        obs, _ = env.reset(seed=4)
        rng = np.random.default_rng(0)
        out = [obs]
        stepped = 0  # control steps with a sole lifted in the pause (by the stepping law; the task lifts only in its lift)
        for _ in range(steps):
            obs, r, term, trunc, info = env.step(rng.uniform(-amplitude, amplitude, env.action_space.shape).astype(np.float32))
            out += [obs, np.array([r, term], np.float32)]
            stepped += info["phase"] == "pause" and min(obs[flags]) < 0.5
            if term or trunc:
                obs, _ = env.reset()
        runs.append(np.concatenate(out).tobytes())
        assert stepped > 0  # the runs compared take steps
    assert runs[0] == runs[1]


def test_the_stepping_demo_shows_pushes_the_no_step_law_loses_and_the_stepping_law_survives(tmp_path):
    """`python -m floatbase balance --stepping-demo`: each of its pushes is lost without stepping and
    survived with it on the nominal robot; the top view and one GIF per push are written; the capture point
    of the trial is the LIP's c + ċ/ω (ċ = J_cog v, checked against a difference of the sampled COG)."""
    import numpy as np

    from floatbase import balance

    out = balance.stepping_demo(str(tmp_path), frames=3, progress=lambda m: None)
    assert set(out) == set(balance.STEPPING_PUSHES)
    for name, r in out.items():
        assert r["no_step_fell"] and not r["stepping_fell"], name
        assert (tmp_path / r["gif"]).stat().st_size > 0
    assert (tmp_path / "stepping_top.png").stat().st_size > 0
    tr = balance.stepping_trial(*balance.STEPPING_PUSHES["lateral"], seconds=1.5)
    s = tr["samples"]
    # Against a central difference of the sampled COG (10 ms apart: O(dt²) error) during the push's recovery.
    k = int(np.searchsorted(s["time"], 1.2))
    v = (s["com"][k + 1] - s["com"][k - 1]) / (s["time"][k + 1] - s["time"][k - 1])
    xi = s["com"][k, :2] + v[:2] / np.sqrt(9.81 / s["com"][k, 2])
    assert np.linalg.norm(v[:2]) > 0.1  # moving: the velocity term matters
    assert np.allclose(s["capture_point"][k, :2], xi, atol=5e-4), (s["capture_point"][k, :2], xi)  # seen: 0.09 mm
    assert s["phase"][k] in ("double support", "on the left foot", "on the right foot")


# ---------------------------------------------------------------------------------------------------------
# NaoOneLeg's analytic base with stepping=True: steps in the task's double-support phases, then the task
# starts over
# ---------------------------------------------------------------------------------------------------------

def one_leg_pushed(stepping: bool, impulse: float, degrees: float, time: float) -> tuple[str | None, int, int]:
    """10 s of NaoOneLeg-v3 on the nominal robot with zero residual and one 0.1 s torso push: (the failure
    or None, control steps in the balance, control steps with the left sole's flag off in the first 1.5 s)."""
    import gymnasium as gym
    import numpy as np

    env = gym.make("floatbase/NaoOneLeg-v3", stepping=stepping, max_episode_steps=1000, **EXACT)
    a = math.radians(degrees)
    push = {"time": time, "body": "torso", "impulse": [impulse * math.cos(a), impulse * math.sin(a), 0.0], "duration": 0.1}
    obs, _ = env.reset(seed=0, options={"pushes": [push]})
    names = env.unwrapped.observation_names
    left = names.index("contact_l_sole")
    balance, lifted = 0, 0
    for k in range(1000):
        obs, _, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, np.float32))
        balance += info["phase"] == "balance"
        lifted += obs[left] < 0.5 and k < 150
        if terminated or truncated:
            break
    env.close()
    return info["failure"], balance, lifted


def test_the_one_leg_base_with_stepping_steps_in_the_pause_and_starts_the_task_over():
    # 2.4 N·s backward at 0.2 s, before the COG shift: the no-step law falls; with stepping the left sole
    # steps back (its flag is off within the first 1.5 s, long before the task's lift at 2.5 s), the robot
    # settles, and the task starts over into the one-foot balance, held to the end.
    failure, balance, lifted = one_leg_pushed(False, 2.4, 180.0, 0.2)
    assert failure == "fallen" and balance == 0 and lifted == 0
    failure, balance, lifted = one_leg_pushed(True, 2.4, 180.0, 0.2)
    assert failure is None and lifted > 0
    assert 100 < balance < 600  # less than without a push (from 4 s on: 600), the task having started over
