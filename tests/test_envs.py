"""The Gymnasium environments (issue 5): registration, spaces, Gymnasium's and SB3's checkers with no
warning, determinism (runs and processes), info, scripted pushes, copies, bad input, the analytic
controller under ``residual_scale=0``, rendering and RecordVideo."""

from __future__ import annotations

import copy
import hashlib
import pickle
import subprocess
import sys
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import floatbase as fb
from floatbase.balance import NOMINAL_ROBOT
from floatbase.envs import ENV_IDS, NaoEnv, NaoVectorEnv
from env_modes import MODE_KWARGS, MODES, action_dim

#: Nothing random in the simulated robot or its sensors: the env with residual_scale=0 is the analytic
#: controller on the nominal NAO.
EXACT = dict(residual_scale=0.0, **NOMINAL_ROBOT)


def actions(env, n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1, 1, (n, *env.action_space.shape)).astype(np.float32)


def rollout(env, seed, n, action_seed=0, options=None):
    """Observations and rewards of n steps (resetting after an episode ends), as one float64 array."""
    obs, _ = env.reset(seed=seed, options=options)
    out = [obs.astype(np.float64)]
    for a in actions(env, n, action_seed):
        obs, r, term, trunc, _ = env.step(a)
        out += [obs.astype(np.float64), np.array([r, term, trunc], float)]
        if term or trunc:
            obs, _ = env.reset()
            out.append(obs.astype(np.float64))
    return np.concatenate(out)


# ---------------------------------------------------------------------------------------------------------
# Registration, spaces, checkers
# ---------------------------------------------------------------------------------------------------------

def test_registered_on_import_with_both_entry_points_and_the_id_names_the_task():
    """Each id makes its task in both entry points, and `task` is not one of its keywords (it made the
    one-leg task under the balance id)."""
    for env_id in ENV_IDS:
        spec = gym.spec(env_id)
        task = "one_leg" if "NaoOneLeg" in env_id else "balance"
        assert spec.entry_point == f"floatbase.envs:{task}_env"
        assert spec.vector_entry_point == f"floatbase.envs:{task}_vector_env"
        assert spec.max_episode_steps is None  # the core truncates: no TimeLimit on top
        env = gym.make(env_id)
        venv = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point")
        assert type(env.unwrapped) is NaoEnv and env.unwrapped.config["task"] == task
        assert type(venv) is NaoVectorEnv and venv.config["task"] == task
        other = "balance" if task == "one_leg" else "one_leg"
        with pytest.raises(TypeError, match="unexpected keyword argument 'task'"):
            gym.make(env_id, task=other)
        with pytest.raises(TypeError, match="unexpected keyword argument 'task'"):
            gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", task=other)
        env.close()
        venv.close()


@pytest.mark.parametrize("env_id,mode", MODES)
def test_spaces_dt_names(env_id, mode):
    env = gym.make(env_id, **MODE_KWARGS[mode])
    u = env.unwrapped
    nu = 25  # one hip yaw-pitch motor
    assert env.action_space == gym.spaces.Box(-1, 1, (action_dim(mode, nu),), np.float32)
    assert env.observation_space.dtype == np.float32
    assert np.all(np.isfinite(env.observation_space.low)) and np.all(np.isfinite(env.observation_space.high))
    assert u.dt == pytest.approx(0.01)
    names = u.observation_names
    assert len(names) == env.observation_space.shape[0] == len(set(names))
    assert names[:9] == tuple(f"{s}_{a}" for s in ("gyro", "accelerometer", "gravity") for a in "xyz")
    assert f"previous_action_{env.action_space.shape[0] - 1}" == names[-1]
    assert env.unwrapped.metadata["render_fps"] == 100
    obs, info = env.reset(seed=1)
    assert obs.dtype == np.float32 and obs in env.observation_space and info == {}
    env.close()


def _no_warnings(fn, *args, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fn(*args, **kwargs)
    messages = [f"{w.category.__name__}: {w.message}" for w in caught]
    assert not messages, messages


@pytest.mark.parametrize("env_id,mode", MODES)
def test_gymnasium_check_env_passes_with_no_warning(env_id, mode):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(env_id, **MODE_KWARGS[mode])
    _no_warnings(check_env, env.unwrapped)  # includes the rgb_array render and the double close checks
    env.close()


@pytest.mark.parametrize("env_id,mode", MODES)
def test_sb3_check_env_passes_with_no_warning(env_id, mode):
    from stable_baselines3.common.env_checker import check_env

    env = gym.make(env_id, **MODE_KWARGS[mode])
    _no_warnings(check_env, env.unwrapped, warn=True)
    env.close()


# ---------------------------------------------------------------------------------------------------------
# Determinism
# ---------------------------------------------------------------------------------------------------------

@pytest.mark.parametrize("env_id,mode", MODES)
def test_seeded_episodes_are_bit_identical_across_runs(env_id, mode):
    kw = MODE_KWARGS[mode]
    a = rollout(gym.make(env_id, **kw, max_episode_steps=40), seed=5, n=60)
    b = rollout(gym.make(env_id, **kw, max_episode_steps=40), seed=5, n=60)
    c = rollout(gym.make(env_id, **kw, max_episode_steps=40), seed=6, n=60)
    assert a.tobytes() == b.tobytes()
    assert a.tobytes() != c.tobytes()
    assert np.all(np.isfinite(a))


DIGEST = """
import hashlib, numpy as np, gymnasium as gym, floatbase
h = hashlib.sha256()
for env_id in floatbase.envs.ENV_IDS:
    for kw in (dict(residual="torque"), dict(residual="cog"), dict(drive="position"), dict(drive="position", base="pose")):
        env = gym.make(env_id, **kw, max_episode_steps=25)
        obs, _ = env.reset(seed=11)
        h.update(obs.tobytes())
        rng = np.random.default_rng(3)
        for _ in range(40):
            obs, r, term, trunc, info = env.step(rng.uniform(-1, 1, env.action_space.shape).astype(np.float32))
            h.update(obs.tobytes()); h.update(np.float64(r).tobytes())
            if term or trunc:
                obs, _ = env.reset(); h.update(obs.tobytes())
print(h.hexdigest())
"""


def test_seeded_episodes_are_bit_identical_across_processes():
    digests = {subprocess.run([sys.executable, "-c", DIGEST], capture_output=True, text=True, check=True,
                              timeout=300).stdout.strip() for _ in range(2)}
    local = {}
    exec(compile(DIGEST.replace("print(h.hexdigest())", "digest = h.hexdigest()"), "digest", "exec"), local)
    assert len(digests) == 1 and digests == {local["digest"]}


def test_unseeded_first_reset_is_random_and_later_resets_continue_the_stream():
    a, b = NaoEnv(), NaoEnv()
    assert not np.array_equal(a.reset()[0], b.reset()[0])  # entropy-seeded (the noise differs)
    a.reset(seed=3)
    b.reset(seed=3)
    assert np.array_equal(a.reset()[0], b.reset()[0])


# ---------------------------------------------------------------------------------------------------------
# Info, scripted pushes, time limit
# ---------------------------------------------------------------------------------------------------------

TERMS = ("reward_alive", "reward_com_margin", "reward_upright", "reward_effort", "reward_residual", "reward_fall")


def test_info_has_every_reward_term_the_pushes_the_phase_diverged_and_the_failure():
    env = gym.make("floatbase/NaoBalance-v3")
    push = {"time": 0.053, "body": "torso", "impulse": [0.4, -0.2, 0.0], "duration": 0.05}
    env.reset(seed=0, options={"pushes": [push]})
    seen = []
    for k in range(10):
        obs, r, term, trunc, info = env.step(np.zeros(env.action_space.shape, np.float32))
        assert set(TERMS) <= set(info) and {"pushes", "phase", "diverged", "failure", "time"} <= set(info)
        assert r == pytest.approx(sum(info[t] for t in TERMS), abs=1e-12)
        assert info["phase"] == "pause" and info["diverged"] is False and info["failure"] is None
        assert info["time"] == pytest.approx(0.01 * (k + 1))
        seen += [(k, p) for p in info["pushes"]]
    assert len(seen) == 1
    k, p = seen[0]
    assert k == 5 and p["body"] == "torso" and p["time"] == pytest.approx(0.053)
    assert np.allclose(p["impulse"], push["impulse"]) and p["duration"] == pytest.approx(0.05)
    # A push far past what the law survives: the episode ends as fallen, the fall penalty with it.
    env.reset(seed=0, options={"pushes": [{"time": 0.2, "body": "torso", "impulse": [8.0, 0.0, 0.0], "duration": 0.1}]})
    for _ in range(300):
        obs, r, term, trunc, info = env.step(np.zeros(env.action_space.shape, np.float32))
        if term or trunc:
            break
    assert term and info["failure"] == "fallen" and info["reward_fall"] == -10.0 and info["diverged"] is False


def test_random_pushes_are_reported_and_scripted_ones_replace_them():
    env = NaoEnv(push_interval=(0.2, 0.3), push_impulse=0.5, push_bodies=("torso", "Head"))
    env.reset(seed=1)
    pushes = []
    for _ in range(100):
        pushes += env.step(np.zeros(env.action_space.shape, np.float32))[4]["pushes"]
    assert 3 <= len(pushes) <= 5
    assert {p["body"] for p in pushes} <= {"torso", "Head"}
    assert all(np.linalg.norm(p["impulse"]) == pytest.approx(0.5) and p["impulse"][2] == 0 for p in pushes)
    env.reset(seed=1, options={"pushes": []})  # no push at all this episode
    assert not any(env.step(np.zeros(env.action_space.shape, np.float32))[4]["pushes"] for _ in range(100))


def test_push_phases_keep_the_random_pushes_of_the_phases_named_and_drop_the_others():
    """The one-leg task with light, frequent pushes: with the lift left out, the pushes are the default
    env's outside the lift, at the same times with the same impulses (the phase is the one the
    observation reports after the step)."""
    def pushes(**kw):
        env = gym.make("floatbase/NaoOneLeg-v3", push_impulse=(0.05, 0.1), push_interval=(0.2, 0.4), **kw)
        env.reset(seed=5)
        out = []
        for _ in range(650):
            obs, r, term, trunc, info = env.step(np.zeros(env.action_space.shape, np.float32))
            assert not term
            out += [(p["time"], tuple(p["impulse"]), info["phase"]) for p in info["pushes"]]
        return out, env.unwrapped.config["push_phases"]
    every, phases = pushes()
    assert phases == ("pause", "shift", "lift", "balance", "put_down", "settle", "shift_back")
    assert {"shift", "lift", "balance"} <= {p[2] for p in every}
    no_lift, phases = pushes(push_phases=["balance", "shift", "pause", "put_down", "settle", "shift_back"])
    assert phases == ("pause", "shift", "balance", "put_down", "settle", "shift_back")  # in the phases' order
    assert no_lift == [p for p in every if p[2] != "lift"]


def test_residual_phases_take_the_action_as_zero_outside_the_phases_named():
    """The one-leg task into its balance with a constant action: with `residual_phases=["balance"]` the
    run is the default env's fed zeros until the observation shows the balance and the action from then on,
    bit for bit, and the observation's last action is the one applied."""
    def make(**kw):
        env = gym.make("floatbase/NaoOneLeg-v3", **kw)
        obs, _ = env.reset(seed=3)
        return env, obs
    (gated, og), (fed, of) = make(residual_phases=["balance"]), make()
    assert gated.unwrapped.config["residual_phases"] == ("balance",)
    names = gated.unwrapped.observation_names
    balance = names.index("phase_balance")
    n = gated.action_space.shape[0]
    a = np.full(n, 0.2, np.float32)
    steps_in_balance = 0
    for _ in range(460):
        in_balance = og[balance] == 1.0
        og, rg, tg, _, _ = gated.step(a)
        of, rf, tf, _, _ = fed.step(a if in_balance else np.zeros(n, np.float32))
        assert not tg and not tf
        assert rg == rf and np.array_equal(og, of)
        assert np.all(og[-n:] == (0.2 if in_balance else 0.0))
        steps_in_balance += in_balance
    assert steps_in_balance > 20


def test_set_random_pushes_changes_the_pushes_drawn_next_in_single_and_vector_envs_alike():
    """Pushes of exactly 0.05 N·s every 0.05 s, then `set_random_pushes` to exactly 0.1 N·s: the pushes
    after it have the new magnitude, in the single env and in the vector env's sub-envs (seed s + i), which
    stay the single envs' bit for bit; bad keywords raise the constructor's errors and change nothing."""
    kw = dict(push_impulse=(0.05, 0.05), push_interval=(0.05, 0.05))
    for env_id in ("floatbase/NaoBalance-v3", "floatbase/NaoOneLeg-v3"):
        env = gym.make(env_id, **kw)
        zero = np.zeros(env.action_space.shape, np.float32)

        def run(step, n):
            out, obs = [], None
            for _ in range(n):
                obs, *_, info = step()
                out.append([float(np.hypot(*p["impulse"][:2])) for p in info["pushes"]])
            return out, obs

        singles = []
        for seed in (3, 4):
            env.reset(seed=seed)
            before, _ = run(lambda: env.step(zero), 10)
            env.unwrapped.set_random_pushes(push_impulse=(0.1, 0.1))
            after, obs = run(lambda: env.step(zero), 10)
            assert np.allclose(sum(before, []), 0.05) and np.allclose(sum(after, []), 0.1), (before, after)
            assert env.unwrapped.config["push_impulse"] == (0.1, 0.1)
            env.unwrapped.set_random_pushes(push_impulse=(0.05, 0.05))
            singles.append((before, after, obs))
        vec = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **kw)
        vec.reset(seed=3)
        zeros = np.zeros((2, *zero.shape), np.float32)

        def vrun(n):
            out, obs = [[], []], None
            for _ in range(n):
                obs, *_, info = vec.step(zeros)
                for i in range(2):
                    out[i].append([float(np.hypot(*p["impulse"][:2])) for p in info["pushes"][i]])
            return out, obs

        before, _ = vrun(10)
        vec.set_random_pushes(push_impulse=(0.1, 0.1))
        after, obs = vrun(10)
        for i in range(2):
            assert (before[i], after[i]) == singles[i][:2]
            assert np.array_equal(obs[i], singles[i][2])
        assert vec.config["push_impulse"] == (0.1, 0.1)
        with pytest.raises(TypeError, match="unexpected keyword argument 'push_bodies'"):
            vec.set_random_pushes(push_bodies="torso")
        with pytest.raises(ValueError, match="push_probability must be at most 1"):
            env.unwrapped.set_random_pushes(push_probability=1.5)
        with pytest.raises(ValueError, match="push_interval"):
            vec.set_random_pushes(push_interval=(2.0, 1.0))
        assert env.unwrapped.config["push_probability"] == 1.0 and vec.config["push_interval"] == (0.05, 0.05)
        vec.close()
        env.close()


def test_push_probability_pushes_that_share_of_episodes_and_leaves_the_rest_quiet():
    """Frequent light pushes over the first 0.2 s of 30 seeded episodes of each env: at
    `push_probability=0.5` an episode is pushed or quiet as a whole, and the share pushed is binomial's
    (bounds > 3 standard deviations); the vector env's sub-env i of seed s is the single env of seed s + i."""
    kw = dict(push_impulse=(0.05, 0.1), push_interval=(0.05, 0.1))
    for env_id in ("floatbase/NaoBalance-v3", "floatbase/NaoOneLeg-v3"):
        env = gym.make(env_id, push_probability=0.5, **kw)
        assert env.unwrapped.config["push_probability"] == 0.5
        zero = np.zeros(env.action_space.shape, np.float32)
        counts = []
        for seed in range(30):
            env.reset(seed=seed)
            counts.append(sum(len(env.step(zero)[4]["pushes"]) for _ in range(20)))
        pushed = sum(n > 0 for n in counts)
        assert 6 <= pushed <= 24, counts
        assert all(n == 0 or n >= 2 for n in counts), counts
        vec = gym.make_vec(env_id, num_envs=3, vectorization_mode="vector_entry_point", push_probability=0.5, **kw)
        vec.reset(seed=7)
        seen = np.zeros(3, int)
        for _ in range(20):
            *_, info = vec.step(np.zeros((3, *zero.shape), np.float32))
            seen += [len(p) for p in info["pushes"]]
        assert list(seen) == counts[7:10]
        vec.close()
        env.close()
    # The default draws nothing for it: every episode pushed.
    env = gym.make("floatbase/NaoBalance-v3", **kw)
    assert env.unwrapped.config["push_probability"] == 1.0
    for seed in range(5):
        env.reset(seed=seed)
        assert sum(len(env.step(np.zeros(env.action_space.shape, np.float32))[4]["pushes"]) for _ in range(20)) >= 2


def test_the_core_truncates_at_max_episode_steps_once():
    assert gym.make("floatbase/NaoBalance-v3").unwrapped.config["max_episode_steps"] == 1000
    assert gym.make("floatbase/NaoOneLeg-v3").unwrapped.config["max_episode_steps"] == 1200
    # gym.make's own max_episode_steps is Gymnasium's TimeLimit, over the core's limit: it shortens.
    env = gym.make("floatbase/NaoBalance-v3", max_episode_steps=5)
    env.reset(seed=0)
    assert [env.step(np.zeros(25, np.float32))[3] for _ in range(5)] == [False] * 4 + [True]
    env = NaoEnv(max_episode_steps=7)
    env.reset(seed=0)
    flags = [env.step(np.zeros(25, np.float32))[2:4] for _ in range(7)]
    assert flags == [(False, False)] * 6 + [(False, True)]
    with pytest.raises(RuntimeError, match="call reset"):
        env.step(np.zeros(25, np.float32))
    env.reset()
    assert env.step(np.zeros(25, np.float32))[3] is False


# ---------------------------------------------------------------------------------------------------------
# Copies and close
# ---------------------------------------------------------------------------------------------------------

def test_deepcopy_is_exact_and_pickle_rebuilds_from_the_kwargs():
    env = gym.make("floatbase/NaoOneLeg-v3", residual="cog", push_interval=(0.1, 0.2)).unwrapped
    env.reset(seed=4)
    for a in actions(env, 15):
        env.step(a)
    twin = copy.deepcopy(env)
    assert twin.core is not env.core and twin.config == env.config
    pushed = 0
    for a in actions(env, 30, 1):
        x, y = env.step(a), twin.step(a)
        assert x[0].tobytes() == y[0].tobytes() and x[1] == y[1]
        assert len(x[4]["pushes"]) == len(y[4]["pushes"])
        for px, py in zip(x[4]["pushes"], y[4]["pushes"]):  # every push, field by field
            assert px.keys() == py.keys() and all(np.array_equal(px[k], py[k]) for k in px)
        pushed += len(x[4]["pushes"])
    assert pushed > 0  # pushes every 0.1-0.2 s: the twin's were compared
    thawed = pickle.loads(pickle.dumps(env))
    assert type(thawed) is NaoEnv and thawed.config == env.config
    assert thawed.observation_space == env.observation_space and thawed.action_space == env.action_space
    assert rollout(thawed, 9, 20).tobytes() == rollout(env, 9, 20).tobytes()
    core = pickle.loads(pickle.dumps(env.core))
    assert core.config == env.core.config


def test_close_twice_and_render_without_a_mode():
    env = gym.make("floatbase/NaoBalance-v3")
    env.reset(seed=0)
    env.close()
    env.close()
    with pytest.warns(UserWarning, match="render_mode"):
        assert env.unwrapped.render() is None
    venv = gym.make_vec("floatbase/NaoBalance-v3", num_envs=2, vectorization_mode="vector_entry_point")
    venv.close()
    venv.close()


# ---------------------------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------------------------

BAD_ACTIONS = [
    (np.zeros(26, np.float32), r"action must have shape \(25,\), got \(26,\)"),
    (np.zeros((1, 25), np.float32), r"action must have shape \(25,\), got \(1, 25\)"),
    (np.float32(0.0), r"action must have shape \(25,\), got \(\)"),
    ([0.0] * 27, r"action must have shape \(25,\), got \(27,\)"),
    (np.zeros(25, np.complex64), r"action must be an array of real numbers .*complex64"),
    (np.array(["a"] * 25), r"action must be an array of real numbers .*<U1"),
    (np.zeros(25, bool), r"action must be an array of real numbers .*bool"),
    (np.array([None] * 25), r"action must be an array of real numbers .*object"),
    (np.r_[np.zeros(3), np.nan, np.zeros(21)].astype(np.float32), r"action contains NaN or inf \(at action\[3\]"),
    (np.r_[np.zeros(24), np.inf], r"action contains NaN or inf \(at action\[24\]"),
    ("no", r"action must be"),
]


def test_bad_actions_raise_value_error_and_leave_the_env_unchanged():
    env, ref = NaoEnv(), NaoEnv()
    env.reset(seed=2)
    ref.reset(seed=2)
    a = actions(env, 3)
    env.step(a[0]), ref.step(a[0])
    for bad, message in BAD_ACTIONS:
        with pytest.raises(ValueError, match=message):
            env.step(bad)
    assert env.step(a[1])[0].tobytes() == ref.step(a[1])[0].tobytes()
    # Integer and float64 actions are fine; values beyond [-1, 1] are clipped.
    assert env.step(np.zeros(25, np.int64))[0].dtype == np.float32
    x = env.step(np.full(25, 5.0))[0]
    assert x in env.observation_space and np.all(x[-25:] == 1.0)
    # Finite beyond float32's range is still an action outside the space: clipped (once, by the core).
    x = env.step(np.full(25, -1e300))[0]
    assert np.all(x[-25:] == -1.0)


BAD_KWARGS = [
    (dict(base="pd"), "base must be one of 'qr', 'force', 'none', 'pose', got 'pd'"),
    (dict(residual="joint"), "residual must be one of 'torque', 'cog', 'target'"),
    (dict(base="none", residual="cog"), "residual='cog' needs an analytic base law"),
    (dict(drive="velocity"), "drive must be one of 'torque', 'position', got 'velocity'"),
    (dict(drive=1), "drive must be a string"),
    (dict(base="pose"), "base='pose' holds the pose through position drives: it needs drive='position'"),
    (dict(residual="target"), "residual='target' moves position targets: it needs drive='position'"),
    (dict(drive="position", base="none"), "base='none' commands torques"),
    (dict(drive="position", residual="torque"), "residual='torque' adds torques"),
    (dict(drive="position", base="pose", residual="cog"), "residual='cog' needs an analytic base law"),
    (dict(pose_feedforward=True), "pose_feedforward=True is the pose base's feed-forward \\(base='pose'\\), not base='qr'"),
    (dict(drive="position", pose_feedforward=True), "pose_feedforward=True is the pose base's"),
    (dict(drive="position", base="pose", pose_feedforward="yes"), "pose_feedforward must be True or False, got str"),
    (dict(drive="position", control_hz=83.3), r"control_hz \(83.3\) must divide the simulation rate"),
    (dict(residual_scale=-0.1), "residual_scale must be >= 0"),
    (dict(residual_scale="big"), "residual_scale must be a number, got str"),
    (dict(push_impulse=(2.0, 1.0)), r"push_impulse must be a range \(low, high\)"),
    (dict(push_impulse=(1.0, 2.0, 3.0)), "push_impulse must be a range .* got 3 entries"),
    (dict(push_interval=(0.0, 1.0)), "push_interval must be a range"),
    (dict(push_duration=0.0), "push_duration must be > 0"),
    (dict(push_bodies=("torso", "tail")), "^push_bodies: unknown push body 'tail'"),
    (dict(push_bodies="universe"), "^push_bodies: push body 'universe' is fixed to the world and cannot be pushed"),
    (dict(push_bodies=()), "push_bodies must name at least one body"),
    (dict(push_phases=("balance", "swing")), "push_phases must be one of 'pause', 'shift', 'lift'"),
    (dict(push_phases=()), "push_phases must name at least one phase"),
    (dict(residual_phases=("lift", "stand")), "residual_phases must be one of 'pause', 'shift', 'lift'"),
    (dict(residual_phases=()), "residual_phases must name at least one phase"),
    (dict(push_probability=1.5), "push_probability must be at most 1"),
    (dict(push_probability="often"), "push_probability must be a number, got str"),
    (dict(mass_randomization=1.0), r"mass_randomization must be in \[0, 1\)"),
    (dict(com_randomization=-1e-3), "com_randomization must be >= 0"),
    (dict(friction=(-0.1, 1.0)), "friction must be a range"),
    (dict(motor_strength="strong"), "motor_strength must be a range"),
    (dict(latency=-1), "latency must be an integer in"),
    (dict(latency=1.5), "latency must be an integer, got float"),
    (dict(gyro_noise=-1.0), "gyro_noise must be >= 0"),
    (dict(accelerometer_noise=float("nan")), "accelerometer_noise must be finite"),
    (dict(encoder_noise=-1), "encoder_noise must be >= 0"),
    (dict(encoder_velocity_noise=None, fsr_noise=-2), "fsr_noise must be >= 0"),
    (dict(control_hz=300), r"control_hz \(300\) must divide the simulation rate"),
    (dict(control_hz=0), "control_hz must be > 0"),
    (dict(sim_dt=0.0), "sim_dt must be > 0"),
    (dict(max_episode_steps=0), "max_episode_steps must be an integer in"),
    (dict(task="walk"), "task must be one of 'balance', 'one_leg'"),
    (dict(render_mode="ansi"), "render_mode must be None or one of"),
    (dict(render_mode="rgb_array", render_width=3), "render_width must be an integer in"),
]


@pytest.mark.parametrize("kwargs,message", BAD_KWARGS)
def test_bad_kwargs_raise_value_error_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        NaoEnv(**kwargs)
    with pytest.raises(ValueError, match=message):
        NaoVectorEnv(2, **kwargs)
    if "task" in kwargs:  # the registered ids name their task: not one of their keywords (a TypeError)
        return
    if "max_episode_steps" not in kwargs:  # gym.make takes that name for its own TimeLimit wrapper
        with pytest.raises(ValueError, match=message):
            gym.make("floatbase/NaoBalance-v3", **kwargs)
    with pytest.raises(ValueError, match=message):
        gym.make_vec("floatbase/NaoOneLeg-v3", num_envs=2, vectorization_mode="vector_entry_point", **kwargs)


BAD_OPTIONS = [
    ({"push": []}, "unknown reset option 'push'"),
    ({"pushes": [], "seed": 1}, "unknown reset option 'seed'"),
    ([("pushes", [])], "options must be a dict"),
    ({"pushes": {"time": 1.0}}, "pushes must be a list of dicts"),
    ({"pushes": [{"time": 1.0, "body": "tail", "impulse": [1, 0, 0]}]}, r"pushes\[0\]: unknown push body 'tail'"),
    ({"pushes": [{"time": 0.05, "body": "universe", "impulse": [1, 0, 0]}]}, r"pushes\[0\]: push body 'universe' is fixed to the world"),
    ({"pushes": [{"time": 1.0, "body": "torso", "impulse": [1, 0, 0], "force": 3}]}, r"pushes\[0\]: unknown key 'force'"),
    ({"pushes": [{"time": 1.0, "body": "torso"}]}, r"pushes\[0\] is missing 'impulse'"),
    ({"pushes": [{"time": -1.0, "body": "torso", "impulse": [1, 0, 0]}]}, r"pushes\[0\]\['time'\] must be >= 0"),
    ({"pushes": [{"time": 1.0, "body": "torso", "impulse": [1, 0]}]}, r"pushes\[0\]\['impulse'\] must have shape \(3,\)"),
    ({"pushes": [{"time": 1.0, "body": "torso", "impulse": [1, np.nan, 0]}]}, r"pushes\[0\]\['impulse'\] contains NaN"),
    ({"pushes": [{"time": 1.0, "body": "torso", "impulse": [1, 0, 0], "duration": 0}]}, r"pushes\[0\]\['duration'\] must be > 0"),
]


@pytest.mark.parametrize("options,message", BAD_OPTIONS)
def test_bad_reset_options_raise_value_error_and_leave_the_env_unchanged(options, message):
    env, ref = NaoEnv(), NaoEnv()
    env.reset(seed=2)
    ref.reset(seed=2)
    a = actions(env, 2)
    env.step(a[0]), ref.step(a[0])
    with pytest.raises(ValueError, match=message):
        env.reset(seed=5, options=options)
    assert env.step(a[1])[0].tobytes() == ref.step(a[1])[0].tobytes()
    venv = gym.make_vec("floatbase/NaoBalance-v3", num_envs=2, vectorization_mode="vector_entry_point")
    with pytest.raises(ValueError, match=message):
        venv.reset(seed=5, options=options)


# ---------------------------------------------------------------------------------------------------------
# residual_scale = 0 is the analytic controller
# ---------------------------------------------------------------------------------------------------------

def test_zero_residual_reproduces_the_balance_controller_and_simulator_run_directly():
    """Same trajectory (hence the same torques) as fb.Sim + fb.BalanceController driven by hand, through a
    1.5 N·s push in double support, whatever the actions."""
    push = [1.5, 0.0, 0.0]
    env = NaoEnv(**EXACT)
    env.reset(seed=0, options={"pushes": [{"time": 1.0, "body": "torso", "impulse": push, "duration": 0.1}]})
    model = fb.Model.nao()
    sim = fb.Sim(model, dt=0.001)
    sim.reset()
    ctrl = fb.BalanceController(model, sim.q)
    com0 = model.com(sim.q)
    assert np.array_equal(env.core.q, sim.q)
    worst = 0.0
    for a in actions(env, 300, 7):
        _, _, term, trunc, info = env.step(a)
        for _ in range(10):
            if sim.steps == 1000:
                sim.push("torso", push, 0.1)
            sim.step(ctrl.compute(sim.q, sim.v, com0, contacts={"l_sole": True, "r_sole": True}, dt=0.001))
        assert not term and not trunc
        worst = max(worst, np.abs(env.core.q - sim.q).max(), 1e-3 * np.abs(env.core.v - sim.v).max())
    # The randomization's rebuild of the link inertias (scale 1, offset 0) rounds in the last bit.
    assert worst < 1e-10


@pytest.mark.parametrize("impulse,survives", [(1.5, True), (3.5, False)])
def test_zero_residual_survives_the_pushes_the_controller_survives(impulse, survives):
    assert fb.push_survives("double", impulse=(impulse, 0, 0)) is survives
    env = gym.make("floatbase/NaoBalance-v3", **EXACT)
    env.reset(seed=0, options={"pushes": [{"time": 1.0, "body": "torso", "impulse": [impulse, 0, 0], "duration": 0.1}]})
    fell = False
    for _ in range(410):
        _, _, term, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
        if term:
            fell = True
            assert info["reward_fall"] == -10.0
            break
    assert fell is not survives


def test_zero_residual_one_leg_survives_a_push_on_one_foot():
    assert fb.push_survives("single", impulse=(1.0, 0, 0))
    env = gym.make("floatbase/NaoOneLeg-v3", **EXACT)
    env.reset(seed=0, options={"pushes": [{"time": 6.0, "body": "torso", "impulse": [1.0, 0, 0], "duration": 0.1}]})
    phases = []
    for _ in range(900):
        _, _, term, _, info = env.step(np.zeros(env.action_space.shape, np.float32))
        assert not term, f"fell at {info['time']} s in {info['phase']}"
        phases.append(info["phase"])
    assert phases[0] == "pause" and "shift" in phases and "lift" in phases and phases[-1] == "balance"


def test_one_leg_ends_when_the_lifted_foot_comes_down():
    """On one foot, putting the lifted (right) foot down is the task failing, not a recovery: the episode
    terminates while the robot is still upright. Straighten the right leg with the residual at 4.5 s."""
    env = gym.make("floatbase/NaoOneLeg-v3", **{**EXACT, "residual_scale": 1.0})
    names = env.unwrapped.observation_names
    first = names.index("q_HeadYaw")
    down = np.zeros(env.action_space.shape, np.float32)
    down[names.index("q_RKneePitch") - first] = -1.0
    down[names.index("q_RHipPitch") - first] = 1.0
    env.reset(seed=0, options={"pushes": []})
    for step in range(700):
        action = down if step >= 450 else np.zeros_like(down)
        obs, reward, term, trunc, info = env.step(action)
        if term:
            break
    assert term and info["phase"] == "balance" and info["time"] > 4.5, (step, info["phase"])
    gravity = obs[names.index("gravity_z")]
    assert gravity < -np.cos(0.3), "terminated upright (not a fall)"
    assert info["reward_fall"] == -10.0 and info["failure"] == "lifted_sole_down"


def test_pure_rl_one_leg_observes_the_task_phase():
    """With no analytic law the task's clock still sets the phase in the observation."""
    env = gym.make("floatbase/NaoOneLeg-v3", base="none")
    names = env.unwrapped.observation_names
    first, nu = names.index("q_HeadYaw"), env.action_space.shape[0]
    obs, _ = env.reset(seed=0)
    q0 = obs[first:first + nu].copy()
    phases = []
    for _ in range(80):  # 0.8 s, holding the joints with a PD on the encoders (full torque at 0.05 rad)
        q, dq = obs[first:first + nu], obs[first + nu:first + 2 * nu]
        obs, _, term, _, info = env.step(np.clip(20.0 * (q0 - q) - 0.5 * dq, -1, 1).astype(np.float32))
        phases.append(info["phase"])
        if term:
            break
    assert phases[0] == "pause" and phases[-1] == "shift", phases[::10]
    assert obs[names.index("phase_shift")] == 1.0 and obs[names.index("phase_pause")] == 0.0


# ---------------------------------------------------------------------------------------------------------
# Rendering
# ---------------------------------------------------------------------------------------------------------

def test_rgb_array_frames_follow_the_robot():
    env = gym.make("floatbase/NaoBalance-v3", render_mode="rgb_array", render_width=160, render_height=120)
    env.reset(seed=0, options={"pushes": [{"time": 0.02, "body": "torso", "impulse": [0, 1.5, 0]}]})
    first = env.render()
    assert first.shape == (120, 160, 3) and first.dtype == np.uint8 and first.std() > 10
    frames = [env.step(np.zeros(25, np.float32)) and env.render() for _ in range(5)]
    red = lambda f: np.sum((f[..., 0] > 180) & (f[..., 1] < 80) & (f[..., 2] < 80))  # the push rod, COM dot
    assert red(frames[2]) > red(first)
    assert not np.array_equal(frames[-1], first)


def test_the_render_state_carries_the_cores_support_polygon():
    """The support polygon the frames draw is the core's hull of the loaded contacts (the one the reward's
    COG margin is measured to), not a copy in Python."""
    env = gym.make("floatbase/NaoBalance-v1", render_mode="rgb_array", render_width=160, render_height=120)
    env.reset(seed=0)
    env.step(np.zeros(26, np.float32))
    state = env.unwrapped.core.render_state()
    support, contacts = state["support"], state["contacts"]
    assert support.shape[1] == 2 and len(support) >= 4                  # both soles' corners, standing
    np.testing.assert_array_equal(support, fb.convex_hull(contacts[:, :2]))
    assert fb.polygon_margin(support, state["com"][:2]) > 0.0              # the COG over its feet


def test_record_video_writes_a_video(tmp_path):
    import moviepy  # noqa: F401  (a test dependency: RecordVideo needs it; missing is an error, not a skip)

    env = gym.make("floatbase/NaoBalance-v3", render_mode="rgb_array", render_width=160, render_height=120,
                   max_episode_steps=20)
    env = gym.wrappers.RecordVideo(env, str(tmp_path / "videos"), episode_trigger=lambda e: True, disable_logger=True)
    env.reset(seed=0)
    done = False
    while not done:
        _, _, term, trunc, _ = env.step(env.action_space.sample())
        done = term or trunc
    env.close()
    videos = list((tmp_path / "videos").glob("*.mp4"))
    assert len(videos) == 1 and videos[0].stat().st_size > 1000
    import imageio.v2 as imageio

    with imageio.get_reader(str(videos[0]), "ffmpeg") as reader:
        assert reader.get_meta_data()["fps"] == pytest.approx(100)
        frames = [f for f in reader]
    assert len(frames) == 21 and frames[0].shape == (120, 160, 3)


@pytest.mark.parametrize("old,new", [("floatbase/NaoBalance-v0", "floatbase/NaoBalance-v1"),
                                     ("floatbase/NaoOneLeg-v0", "floatbase/NaoOneLeg-v1")])
def test_the_replaced_version_checks_its_keywords_then_names_the_new_one(old, new):
    """v1 changed results (CHANGELOG.md): v0 is not silently the new env. Its keywords are checked as any
    callable's (TypeError for an unknown one, ValueError for a bad value), then DeprecatedEnv names v1."""
    assert gym.spec(old).entry_point == "floatbase.envs.retired:retired_env" and new in gym.registry
    with pytest.warns(DeprecationWarning), pytest.raises(gym.error.DeprecatedEnv, match=new):
        gym.make(old)
    with pytest.warns(DeprecationWarning), pytest.raises(TypeError, match="unexpected keyword argument 'zz_unknown'"):
        gym.make(old, zz_unknown=1)
    with pytest.warns(DeprecationWarning), pytest.raises(ValueError, match="residual_scale"):
        gym.make(old, residual_scale=-1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # Gymnasium's "out of date" notice
        with pytest.raises(TypeError, match="unexpected keyword argument 'zz_unknown'"):
            gym.make_vec(old, 2, vectorization_mode="vector_entry_point", zz_unknown=1)
        with pytest.raises(gym.error.DeprecatedEnv, match=new):
            gym.make_vec(old, 2, vectorization_mode="vector_entry_point")
    assert (Path(__file__).resolve().parents[1] / "CHANGELOG.md").read_text().count(new.split("/")[1]) >= 1


@pytest.mark.parametrize("task", ["NaoBalance", "NaoOneLeg"])
def test_v2_has_one_hip_yaw_pitch_motor_and_v1_keeps_the_two_joints_independent(task):
    """-v2 is the NAO as built (LHipYawPitch and RHipYawPitch one motor: 25 actuators, the simulator holds
    the two angles equal, through random actions and falls); -v1 stays registered with the two joints
    independent (26): the same code with `shared_hip_yaw_pitch=False`, its results reproducible."""
    v2, v1 = gym.make(f"floatbase/{task}-v2").unwrapped, gym.make(f"floatbase/{task}-v1").unwrapped
    assert (v2.action_space.shape, v1.action_space.shape) == ((25,), (26,))
    assert "RHipYawPitch" not in v2.core.actuated_joint_names and "RHipYawPitch" in v1.core.actuated_joint_names
    names = v2.observation_names
    assert "q_LHipYawPitch" in names and "q_RHipYawPitch" not in names
    m = fb.Model.nao()
    il, ir = (7 + m.joint_names[1:].index(j) for j in ("LHipYawPitch", "RHipYawPitch"))
    rng = np.random.default_rng(0)
    worst, moved = 0.0, 0.0
    for episode in range(3):
        v2.reset(seed=episode)
        q0 = v2.core.q[il]
        while True:
            _, _, term, trunc, _ = v2.step(rng.uniform(-1, 1, 25).astype(np.float32))
            q = v2.core.q
            worst, moved = max(worst, abs(q[il] - q[ir])), max(moved, abs(q[il] - q0))
            if term or trunc:
                break
    assert worst <= 1e-15 and moved > 0.01, (worst, moved)  # equal to rounding
    v2.close()
    v1.close()
    # -v1 is -v2's code with the joints independent: bit for bit the same episode, and the same again.
    def episode(env_id, **kwargs):
        env = gym.make(env_id, **kwargs)
        obs, _ = env.reset(seed=5)
        rng = np.random.default_rng(5)
        out = [obs.tobytes()]
        for _ in range(60):
            obs, reward, term, trunc, _ = env.step(rng.uniform(-1, 1, 26).astype(np.float32))
            out.append(obs.tobytes() + np.float64(reward).tobytes())
            if term or trunc:
                break
        env.close()
        return out

    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium: -v1 is out of date
        first = episode(f"floatbase/{task}-v1")
        assert first == episode(f"floatbase/{task}-v1")
    assert first == episode(f"floatbase/{task}-v2", shared_hip_yaw_pitch=False)


def test_one_leg_v3_fails_a_lift_that_keeps_the_sole_down_and_v2_stays_as_it_was():
    """NaoOneLeg-v3 (CHANGELOG.md): from half-way through the lift the lifted sole bearing load ends the
    episode as failed, as it does in the one-foot balance. A torque residual that holds the right ankle
    pitch at its limit through the lift (2.5-4 s) keeps a sole corner on the ground; v3 ends that episode
    half-way through the lift (3.25 s), v2 (`lift_clear_after=1`, kept for the checkpoints trained on
    it) lets it through, bit for bit as v3 with `lift_clear_after=1`. The keyword is checked."""
    import warnings

    assert gym.make("floatbase/NaoOneLeg-v3").unwrapped.config["lift_clear_after"] == 0.5
    with pytest.raises(ValueError, match="lift_clear_after=0.3 is the one-leg task's"):
        gym.make("floatbase/NaoBalance-v3", lift_clear_after=0.3)
    with pytest.raises(ValueError, match="lift_clear_after must be at most 1, got 1.5"):
        gym.make("floatbase/NaoOneLeg-v3", lift_clear_after=1.5)
    with pytest.raises(ValueError, match="lift_clear_after must be a number, got str"):
        gym.make("floatbase/NaoOneLeg-v3", lift_clear_after="half")

    def episode(env_id, **kwargs):
        env = gym.make(env_id, residual_scale=0.3, **kwargs)
        ankle = list(env.unwrapped.core.actuated_joint_names).index("RAnklePitch")
        obs, _ = env.reset(seed=0, options={"pushes": []})
        out, a = [obs.tobytes()], np.zeros(env.action_space.shape, np.float32)
        for step in range(450):
            a[ankle] = 1.0 if 250 <= step < 400 else 0.0
            obs, reward, term, trunc, info = env.step(a)
            out.append(obs.tobytes() + np.float64(reward).tobytes())
            if term or trunc:
                break
        env.close()
        return out, (round(info["time"], 2), info["phase"], term, info["failure"])

    v3, end3 = episode("floatbase/NaoOneLeg-v3")
    assert end3 == (3.25, "lift", True, "lifted_sole_down")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # gymnasium: -v2 is out of date
        assert gym.make("floatbase/NaoOneLeg-v2").unwrapped.config["lift_clear_after"] == 1.0
        v2, end2 = episode("floatbase/NaoOneLeg-v2")
    assert end2 == (4.5, "balance", False, None), "v2 lets the lift through"
    assert v2 == episode("floatbase/NaoOneLeg-v3", lift_clear_after=1.0)[0]
    assert v2[:len(v3) - 1] == v3[:-1], "the same episode until v3 ends it"


def _sole_gap(model, q) -> tuple[float, float]:
    """The lifted (right) sole's height (its box's lowest corner above the ground) and its box's distance
    to the stance (left) sole's box and to the stance tibia's capsule (the shapes' surfaces sampled on a
    9 x 9 grid per face; 0 when they touch or overlap)."""
    shapes = {g["name"]: g for g in model.geometries}
    placed = dict(zip([g["name"] for g in model.geometries], (np.asarray(x) for x in model.geometry_placements(q))))
    half = shapes["r_sole"]["size"]
    u = np.linspace(-1, 1, 9)
    local = np.array([[a, b, c] for a in u for b in u for c in (-1, 1)] + [[a, c, b] for a in u for b in u for c in (-1, 1)]
                     + [[c, a, b] for a in u for b in u for c in (-1, 1)]) * half
    T = placed["r_sole"]
    pts = local @ T[:3, :3].T + T[:3, 3]
    S, hs = placed["l_sole"], shapes["l_sole"]["size"]
    in_stance = (pts - S[:3, 3]) @ S[:3, :3]
    to_sole = float(np.linalg.norm(np.maximum(np.abs(in_stance) - hs, 0.0), axis=1).min())
    C, (radius, half_length) = placed["LTibia"], shapes["LTibia"]["size"]
    a, b = C[:3, 3] + C[:3, 2] * half_length, C[:3, 3] - C[:3, 2] * half_length
    t = np.clip((pts - a) @ (b - a) / ((b - a) @ (b - a)), 0.0, 1.0)
    to_tibia = float(max(0.0, (np.linalg.norm(pts - (a + t[:, None] * (b - a)), axis=1) - radius).min()))
    return float(pts[:, 2].min()), min(to_sole, to_tibia)


def test_one_leg_v4_lifts_the_sole_high_and_clear_of_the_stance_leg_and_v3_is_v4_with_the_low_lift():
    """NaoOneLeg-v4 (CHANGELOG.md): the lift raises the sole ≈ 6 cm, rolled away from the stance leg; through
    the one-foot balance (nominal robot, the law alone) its lowest corner stays above 5 cm and its box at
    least 1 cm from the stance sole and tibia. NaoOneLeg-v3 (kept for its checkpoints) lifts it 1.3 cm and
    brings it within 1 mm of the stance sole's box (on a randomised robot the two meet); it is v4 with
    `lift_knee=0.7, lift_roll=0, arm_abduction=0.9` bit for bit. The keywords are checked."""
    model = fb.Model.nao()

    def run(env_id, **kwargs):
        env = gym.make(env_id, **EXACT, **kwargs)
        obs, _ = env.reset(seed=0, options={"pushes": []})
        out, low, gap = [obs.tobytes()], np.inf, np.inf
        for step in range(700):
            obs, reward, term, trunc, info = env.step(np.zeros(env.action_space.shape, np.float32))
            out.append(obs.tobytes() + np.float64(reward).tobytes())
            assert not term, info
            if step >= 420 and step % 10 == 0:  # the one-foot balance, from 0.2 s after the lift
                h, g = _sole_gap(model, np.asarray(env.unwrapped.core.q))
                low, gap = min(low, h), min(gap, g)
        config = env.unwrapped.config
        env.close()
        return out, low, gap, (config["lift_knee"], config["lift_roll"], config["arm_abduction"])

    v4, low4, gap4, lift4 = run("floatbase/NaoOneLeg-v4")
    v3, low3, gap3, lift3 = run("floatbase/NaoOneLeg-v3")
    assert lift4 == (1.5, 0.2, 1.0) and lift3 == (0.7, 0.0, 0.9)
    assert low4 > 0.05 and gap4 > 0.01, (low4, gap4)
    assert low3 < 0.015 and gap3 < 0.003, (low3, gap3)
    assert v3 == run("floatbase/NaoOneLeg-v4", lift_knee=0.7, lift_roll=0.0, arm_abduction=0.9)[0]
    assert v3[:50] == v4[:50] and v3[300] != v4[300], "the same until the COG shift (0.5 s), where v4 raises the arm higher"
    with pytest.raises(ValueError, match="lift_knee=0.7 is the one-leg task's"):
        gym.make("floatbase/NaoBalance-v3", lift_knee=0.7)
    with pytest.raises(ValueError, match="lift_knee must be at most 1.5 rad, got 1.6"):
        gym.make("floatbase/NaoOneLeg-v4", lift_knee=1.6)
    with pytest.raises(ValueError, match="lift_roll must be >= 0, got -0.1"):
        gym.make("floatbase/NaoOneLeg-v4", lift_roll=-0.1)
    with pytest.raises(ValueError, match="lift_roll must be a number, got str"):
        gym.make("floatbase/NaoOneLeg-v4", lift_roll="out")
    with pytest.raises(ValueError, match="arm_abduction=0.5 is the one-leg task's"):
        gym.make("floatbase/NaoBalance-v3", arm_abduction=0.5)


def test_naobalance_v3_after_a_step_recentres_and_observes_the_new_target_and_v2_is_v3_with_both_off():
    """NaoBalance-v3 (CHANGELOG.md), with `stepping=True`, after a 2.45 N·s backward push that makes the law
    step (nominal robot, residual 0): at rest the law re-anchors its IK where the soles now lie and brings
    the COG to the new support's centre (`step_recentre`), and the observed COG target is that centre
    (`observe_step_target`). Without the recentre the motion is the same until well after the touchdown,
    and the robot stays standing off its target; without the observed target the two COG-target entries
    alone differ, from the touchdown on, the old target a step away. The v2 registration is v3 with both
    off, bit for bit, and without stepping v3 itself. (That v3 with both off is the previous code's law is
    not checked here: it was compared when -v3 was made, by the lines `rust/floatbase/tests/fingerprints.rs`
    prints, an ignored printer with no stored reference, before and after the change.) The keywords are
    checked."""
    import warnings

    config = gym.make("floatbase/NaoBalance-v3").unwrapped.config
    assert config["observe_step_target"] is True and config["step_recentre"] is True
    with pytest.raises(ValueError, match="observe_step_target=False is the balance task's"):
        gym.make("floatbase/NaoOneLeg-v3", observe_step_target=False)
    with pytest.raises(ValueError, match="observe_step_target"):
        gym.make("floatbase/NaoBalance-v3", observe_step_target="no")
    with pytest.raises(ValueError, match="step_recentre"):
        gym.make("floatbase/NaoOneLeg-v3", step_recentre=1.5)

    def episode(env_id, options=None, steps=150, **kwargs):
        env = gym.make(env_id, **kwargs)
        obs, _ = env.reset(seed=3, options=options)
        rng = np.random.default_rng(3)
        out = [(obs, 0.0)]
        for _ in range(steps):
            a = rng.uniform(-1, 1, env.action_space.shape).astype(np.float32)
            obs, reward, term, trunc, _ = env.step(a)
            out.append((obs, reward))
            if term or trunc:
                break
        env.close()
        return out

    def same(a, b):
        return [(o.tobytes(), r) for o, r in a] == [(o.tobytes(), r) for o, r in b]

    push = {"time": 1.0, "body": "torso", "impulse": [-2.45, 0.0, 0.0], "duration": 0.1}
    kw = dict(options={"pushes": [push]}, steps=400, stepping=True, **EXACT)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # gymnasium: -v2 is out of date
        v2_config = gym.make("floatbase/NaoBalance-v2").unwrapped.config
        assert v2_config["observe_step_target"] is False and v2_config["step_recentre"] is False
        v2_plain = episode("floatbase/NaoBalance-v2")
        v2 = episode("floatbase/NaoBalance-v2", **kw)
    assert same(v2_plain, episode("floatbase/NaoBalance-v3"))
    assert same(v2, episode("floatbase/NaoBalance-v3", observe_step_target=False, step_recentre=False, **kw))
    new = episode("floatbase/NaoBalance-v3", **kw)
    stale = episode("floatbase/NaoBalance-v3", observe_step_target=False, **kw)
    anchored = episode("floatbase/NaoBalance-v3", step_recentre=False, **kw)
    assert len(new) == len(stale) == len(anchored) == 401, "all survive the push (the law steps)"

    names = gym.make("floatbase/NaoBalance-v3").unwrapped.observation_names
    target = [names.index("com_target_x"), names.index("com_target_y")]
    com = [names.index("com_x"), names.index("com_y")]
    flags = [names.index("contact_l_sole"), names.index("contact_r_sole")]
    rest = [k for k in range(len(names)) if k not in target]
    lifted = next(k for k, (o, _) in enumerate(new) if min(o[flags]) < 0.5)
    landed = next(k for k in range(lifted, len(new)) if min(new[k][0][flags]) > 0.5)
    # The observed target: the same motion, the target entries differ from the touchdown on.
    first = next(k for k, ((a, _), (b, _)) in enumerate(zip(new, stale)) if a.tobytes() != b.tobytes())
    assert lifted < first <= landed + 1, (lifted, first, landed)
    assert all(a[rest].tobytes() == b[rest].tobytes() and ra == rb for (a, ra), (b, rb) in zip(new, stale))
    near, far = np.linalg.norm(new[-1][0][target]), np.linalg.norm(stale[-1][0][target])
    assert near < 0.025 < 0.04 < far, (near, far)  # relative to the new soles' midpoint
    # The recentre: the same until the settle after the touchdown is over (0.8 s), then at rest the COG
    # on its target, where without it the robot stands centimetres off.
    first = next(k for k, ((a, _), (b, _)) in enumerate(zip(new, anchored)) if a.tobytes() != b.tobytes())
    assert first >= landed + 80, (landed, first)
    gap = lambda run: np.linalg.norm(run[-1][0][target] - run[-1][0][com])
    assert gap(new) < 2e-3 and gap(anchored) > 0.015, (gap(new), gap(anchored))


@pytest.mark.parametrize("vector", [False, True], ids=["single", "vector"])
def test_a_law_driven_out_of_its_range_ends_the_episode_as_diverged_not_nan(vector):
    """A COG residual scaled so far (1e200) that the law's command is not finite: the step ends the episode
    with the failure 'diverged', a finite observation and reward (the command is not applied), and the
    env resets and runs again, instead of raising on this and every later step."""
    kwargs = dict(residual="cog", residual_scale=1e200)
    if vector:
        env = gym.make_vec("floatbase/NaoBalance-v3", num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
        shape = env.action_space.shape
    else:
        env = gym.make("floatbase/NaoBalance-v3", **kwargs)
        shape = env.action_space.shape
    env.reset(seed=0)
    obs, reward, term, trunc, info = env.step(np.ones(shape, np.float32))
    assert np.all(term) and not np.any(trunc)
    assert np.isfinite(obs).all() and np.isfinite(reward).all()
    failures = info["failure"] if vector else [info["failure"]]
    assert list(failures) == ["diverged"] * len(failures)
    env.reset(seed=1)
    obs, reward, term, *_ = env.step(np.zeros(shape, np.float32))  # a zero action: the law alone
    assert not np.any(term) and np.isfinite(obs).all()
    env.close()


def test_a_rejected_reset_changes_nothing_and_numpy_seeds_are_seeds():
    """A bad seed in a vector reset's list is a ValueError naming it before any sub-env is reset; a numpy
    integer seed is the same seed as the Python int."""
    venvs = [gym.make_vec("floatbase/NaoBalance-v3", num_envs=2, vectorization_mode="vector_entry_point") for _ in range(2)]
    zero = np.zeros(venvs[0].action_space.shape, np.float32)
    for venv in venvs:
        venv.reset(seed=5)
        for _ in range(20):
            venv.step(zero)
    for bad, says in (([1, -1], r"seed\[1\] must be an integer in \[0, 2\*\*64\)"), ([1.5, 2], r"seed\[0\] must be an integer"),
                      (True, "seed must be an integer")):
        with pytest.raises(ValueError, match=says):
            venvs[0].reset(seed=bad)
    # The rejected resets left both sub-envs where they were: the next steps are the untouched twin's.
    for _ in range(3):
        assert venvs[0].step(zero)[0].tobytes() == venvs[1].step(zero)[0].tobytes()
    for venv in venvs:
        venv.close()
    env = gym.make("floatbase/NaoBalance-v3")
    assert np.array_equal(env.reset(seed=np.int64(3))[0], env.reset(seed=3)[0])
    with pytest.raises(ValueError, match="seed must be an integer"):
        env.reset(seed=np.float64(3.0))
    env.close()
