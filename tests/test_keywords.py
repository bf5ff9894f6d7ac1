"""Python's keyword convention on every public constructor that takes keyword options: an unknown keyword
is a ``TypeError`` worded as Python's own (``f() got an unexpected keyword argument 'x'``), a bad value of
a known one a ``ValueError`` naming it, and nothing is left broken by a rejected call. And the envs inside
Gymnasium's own vector envs (``make_vec`` sync and async) with the usual vector wrappers."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import vector as vw

import floatbase as fb
from floatbase.envs import ENV_IDS, NaoEnv, NaoVectorEnv

UNKNOWN = "no_such_option"


def _model_state():
    m = fb.Model.nao()
    sim = fb.Sim(m)
    sim.reset()
    return m, sim.q


def _sb3(**kw):
    from floatbase.envs import SB3VecEnv

    return SB3VecEnv("floatbase/NaoBalance-v3", num_envs=2, **kw)


def _sb3_existing(**kw):
    from floatbase.envs import SB3VecEnv

    return SB3VecEnv(NaoVectorEnv(2), **kw)


# (name in the message, a callable taking the keyword arguments, one accepted keyword listed in the message)
CONSTRUCTORS = [
    ("NaoEnv", lambda **kw: gym.make("floatbase/NaoBalance-v3", **kw), "residual_scale"),
    ("NaoEnv", lambda **kw: gym.make("floatbase/NaoOneLeg-v3", **kw), "push_impulse"),
    ("NaoEnv", lambda **kw: NaoEnv(task="one_leg", **kw), "render_mode"),
    ("NaoVectorEnv", lambda **kw: gym.make_vec("floatbase/NaoBalance-v3", 2, vectorization_mode="vector_entry_point",
                                              **kw), "latency"),
    ("NaoVectorEnv", lambda **kw: NaoVectorEnv(2, "one_leg", **kw), "base"),
    ("NaoEnv", lambda **kw: gym.make_vec("floatbase/NaoOneLeg-v3", 2, vectorization_mode="sync", **kw), "base"),
    ("NaoVectorEnv", _sb3, "friction"),
    ("SB3VecEnv", _sb3_existing, "environment id"),
    ("Sim", lambda **kw: fb.Sim(fb.Model.nao(), **kw), "solver_iterations"),
    ("BalanceController", lambda **kw: fb.BalanceController(*_model_state(), **kw), "posture_gain"),
    ("BalanceTask", lambda **kw: fb.BalanceTask(*_model_state(), **kw), "balance_time"),
    ("run_balance_task", lambda **kw: fb.run_balance_task(fb.Sim(fb.Model.nao()), **kw), "kp"),
    ("push_survives", lambda **kw: fb.push_survives("double", (1.0, 0, 0), **kw), "com_gain"),
    ("largest_survived_impulse", lambda **kw: fb.largest_survived_impulse("double", 0.0, **kw), "kd"),
]


@pytest.mark.parametrize("name,make,accepted", CONSTRUCTORS, ids=[f"{c[0]}-{i}" for i, c in enumerate(CONSTRUCTORS)])
def test_an_unknown_keyword_is_a_type_error_worded_as_pythons(name, make, accepted):
    with pytest.raises(TypeError) as e:
        make(**{UNKNOWN: 1})
    msg = str(e.value)
    assert msg.startswith(f"{name}() got an unexpected keyword argument '{UNKNOWN}'"), msg
    assert accepted in msg  # and it lists what is accepted


@pytest.mark.parametrize("name,make,bad,message", [
    ("env", lambda **kw: gym.make("floatbase/NaoBalance-v3", **kw), dict(residual_scale=float("nan")), "residual_scale must be finite"),
    ("env", lambda **kw: gym.make("floatbase/NaoBalance-v3", **kw), dict(base="pd"), "base must be one of"),
    ("env", lambda **kw: gym.make("floatbase/NaoOneLeg-v3", **kw), dict(push_impulse=(3.0, 1.0)), "push_impulse must be a range"),
    ("vector env", lambda **kw: NaoVectorEnv(2, **kw), dict(latency=-1), "latency must be an integer in"),
    ("Sim", lambda **kw: fb.Sim(fb.Model.nao(), **kw), dict(kp=-1.0), "kp must be >= 0"),
    ("Sim", lambda **kw: fb.Sim(fb.Model.nao(), **kw), dict(dt=float("inf")), "dt must be finite"),
    ("controller", lambda **kw: fb.BalanceController(*_model_state(), **kw), dict(kd=-2.0), "kd must be >= 0"),
    ("task", lambda **kw: fb.BalanceTask(*_model_state(), **kw), dict(balance_time=float("nan")), "balance_time must be finite"),
])
def test_a_bad_value_of_a_known_keyword_is_a_value_error_naming_it(name, make, bad, message):
    with pytest.raises(ValueError, match=message):
        make(**bad)


def test_the_keywords_are_the_cores_spec_and_numpy_values_convert():
    """The env's, Sim's, the controller's and the task's keyword names, defaults and bounds are the Rust
    core's specs (EnvKwargs, SimKwargs, BalanceGainsKwargs, BalanceTaskKwargs): the TypeError lists them in
    the order of the dicts that read back, and numpy arrays and scalars are accepted as their values."""
    from floatbase.envs.nao import ENV_CONFIG_KEYS

    with pytest.raises(TypeError) as e:
        NaoEnv(**{UNKNOWN: 1})
    render = ("render_mode", "render_width", "render_height")
    assert str(e.value).endswith(f"(accepted: {', '.join(ENV_CONFIG_KEYS + render)})")
    env = NaoEnv(push_impulse=np.array([0.5, 1.0]), latency=np.int64(1), residual_scale=np.float32(0.25),
                 push_bodies=np.array(["torso", "Head"]))
    c = env.unwrapped.config
    assert tuple(c) == ENV_CONFIG_KEYS
    assert (c["push_impulse"], c["latency"], c["residual_scale"], c["push_bodies"]) == ((0.5, 1.0), 1, 0.25, ("torso", "Head"))
    assert NaoEnv(base="none").unwrapped.config["residual_scale"] == 1.0  # the core's default for pure RL
    m, q = _model_state()
    with pytest.raises(TypeError) as e:
        fb.Sim(m, **{UNKNOWN: 1})
    assert str(e.value).endswith(f"(accepted: {', '.join(fb.Sim(m).options)})")
    sim = fb.Sim(m, gravity=np.array([0.0, 0.0, -9.8]), solver_iterations=np.int32(50), joint_stops=np.bool_(False))
    assert (sim.options["gravity"], sim.options["solver_iterations"], sim.options["joint_stops"]) == ((0.0, 0.0, -9.8), 50, False)
    task = fb.BalanceTask(m, q, lift=np.array([-0.3, 0.6, -0.3]), sides="R")
    assert (task.params["lift"], task.params["sides"]) == ((-0.3, 0.6, -0.3), ("right",))
    with pytest.raises(ValueError, match=r"^push_impulse\[1\] must be a number, got str"):
        NaoEnv(push_impulse=(1.0, "2"))


def test_a_client_probing_an_optional_keyword_falls_back_on_the_type_error():
    """What libraries do with an optional keyword: try it, and on ``TypeError: ... unexpected keyword
    argument`` construct without it. A ``ValueError`` would break them."""
    fell_back = []

    def make_with_fallback(env_id, **optional):
        try:
            return gym.make(env_id, **optional)
        except TypeError as e:
            if "unexpected keyword argument" not in str(e):
                raise
            fell_back.append(str(e))
            return gym.make(env_id)

    env = make_with_fallback("floatbase/NaoBalance-v3", frame_skip=4)
    assert fell_back and "unexpected keyword argument 'frame_skip'" in fell_back[0], fell_back
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space
    env.close()


def _trajectory(env, n, seed=3):
    a = np.random.default_rng(seed).uniform(-1, 1, (n, *env.action_space.shape)).astype(np.float32)
    return np.concatenate([np.concatenate([o, [r]]) for o, r, *_ in (env.step(x) for x in a)])


def test_the_env_stays_usable_and_unchanged_after_rejected_calls():
    env, ref = gym.make("floatbase/NaoBalance-v3"), gym.make("floatbase/NaoBalance-v3")
    for e in (env, ref):
        e.reset(seed=11)
    first = _trajectory(env, 5), _trajectory(ref, 5)
    assert first[0].tobytes() == first[1].tobytes()
    rejected = [
        (TypeError, lambda: gym.make("floatbase/NaoBalance-v3", **{UNKNOWN: 1})),
        (ValueError, lambda: gym.make("floatbase/NaoBalance-v3", residual_scale=-1.0)),
        (ValueError, lambda: env.step(np.full(env.action_space.shape, np.nan, np.float32))),
        (ValueError, lambda: env.step(np.zeros(3, np.float32))),
        (ValueError, lambda: env.reset(options={"pushes": [{"time": 1.0, "body": "tail", "impulse": [1, 0, 0]}]})),
        (ValueError, lambda: env.reset(options={"push": []})),
        (ValueError, lambda: env.reset(seed=-1)),
    ]
    for exc, call in rejected:
        with pytest.raises(exc):
            call()
    # The rejected resets changed nothing either: the episode continues exactly as the reference's.
    assert _trajectory(env, 20).tobytes() == _trajectory(ref, 20).tobytes()
    # And a fresh reset after them is the same as the reference's fresh reset.
    assert env.reset(seed=5)[0].tobytes() == ref.reset(seed=5)[0].tobytes()
    env.close()
    ref.close()


@pytest.mark.parametrize("first", [dict(seed=-1), dict(options={"pushes": [None]}), dict(options={"push": []})])
def test_a_rejected_first_reset_through_gym_make_leaves_the_env_usable(first):
    """The first call on a `gym.make` env is a rejected reset (a bad seed or option): a ValueError, and the
    env then resets and steps as a fresh one does (with gymnasium's passive checker on by default, every
    later step raised `TypeError: cannot unpack non-iterable NoneType object`)."""
    env, ref = gym.make("floatbase/NaoBalance-v3"), gym.make("floatbase/NaoBalance-v3")
    with pytest.raises(ValueError):
        env.reset(**first)
    assert env.reset(seed=4)[0].tobytes() == ref.reset(seed=4)[0].tobytes()
    assert _trajectory(env, 5).tobytes() == _trajectory(ref, 5).tobytes()
    env.close()
    ref.close()


def test_the_vector_env_stays_usable_after_rejected_calls():
    venv, ref = NaoVectorEnv(2), NaoVectorEnv(2)
    venv.reset(seed=1), ref.reset(seed=1)
    with pytest.raises(TypeError):
        NaoVectorEnv(2, **{UNKNOWN: 1})
    with pytest.raises(ValueError):
        venv.step(np.full(venv.action_space.shape, np.inf, np.float32))
    a = np.random.default_rng(0).uniform(-1, 1, (10, *venv.action_space.shape)).astype(np.float32)
    for x in a:
        assert venv.step(x)[0].tobytes() == ref.step(x)[0].tobytes()
    venv.close(), ref.close()


VECTOR_WRAPPERS = [vw.RecordEpisodeStatistics, vw.ClipAction, vw.NormalizeObservation, vw.NormalizeReward]


@pytest.mark.parametrize("mode", ["sync", "async"])
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_make_vec_with_the_usual_vector_wrappers(env_id, mode):
    steps = 12
    venv = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode, max_episode_steps=steps)
    wrapped = {}
    for w in VECTOR_WRAPPERS:
        venv = wrapped[w] = w(venv)
    # What reaches the env under ClipAction (its inner wrapper, RecordEpisodeStatistics, records it).
    inner, seen = wrapped[vw.ClipAction].env, []
    inner_step = inner.step
    inner.step = lambda a: (seen.append(np.array(a)), inner_step(a))[1]
    obs, _ = venv.reset(seed=0)
    assert obs.shape == (2, *venv.single_observation_space.shape)
    rng = np.random.default_rng(0)
    ended = 0
    for _ in range(steps + 3):
        obs, reward, term, trunc, info = venv.step(rng.uniform(-3, 3, venv.action_space.shape))
        assert np.all(np.isfinite(obs)) and np.all(np.isfinite(reward))
        if "episode" in info:  # RecordEpisodeStatistics
            done = info["_episode"]
            ended += int(done.sum())
            assert np.all(info["episode"]["l"][done] <= steps)
    assert ended >= 2  # both sub-envs were truncated at max_episode_steps and counted
    # ClipAction: actions far outside [-1, 1] reached the env clipped to it (and some were out).
    space = venv.single_action_space
    assert len(seen) == steps + 3 and all(np.all((a >= space.low) & (a <= space.high)) for a in seen)
    assert any(np.any(np.abs(a) == 1.0) for a in seen)
    # NormalizeObservation and NormalizeReward updated their running statistics at every step.
    assert wrapped[vw.NormalizeObservation].obs_rms.count > 2 * (steps + 3)
    assert wrapped[vw.NormalizeReward].return_rms.count >= 2 * steps  # (not on the autoreset steps)
    venv.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_sync_vector_env_equals_the_native_one(env_id):
    """Gymnasium's SyncVectorEnv seeds sub-env i with seed + i, as the native vector env does: both step
    the same trajectories, bit for bit, through an autoreset (both NEXT_STEP)."""
    steps = 8
    sync = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync", max_episode_steps=steps)
    native = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", max_episode_steps=steps)
    assert sync.reset(seed=4)[0].tobytes() == native.reset(seed=4)[0].tobytes()
    a = np.random.default_rng(1).uniform(-1, 1, (steps + 4, *native.action_space.shape)).astype(np.float32)
    for x in a:
        s, n = sync.step(x), native.step(x)
        for i in range(4):  # obs, reward, terminated, truncated
            assert np.asarray(s[i]).tobytes() == np.asarray(n[i]).astype(np.asarray(s[i]).dtype).tobytes()
    sync.close(), native.close()
