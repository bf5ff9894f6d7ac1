"""The native vector environment (issue 5): Gymnasium's VectorEnv API with next-step autoreset, equality
with single environments seeded seed + i, 10^5 random steps across the environments, thread counts, and
the Stable-Baselines3 adapter (same-step autoreset, terminal observations, PPO and SAC smoke runs)."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import pytest

from env_modes import MODE_KWARGS, MODES
from floatbase.envs import NaoEnv, NaoVectorEnv


def make_vec(env_id="floatbase/NaoBalance-v3", n=3, **kwargs):
    return gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


def test_make_vec_returns_the_native_vector_env():
    venv = make_vec(n=4, num_threads=2)
    assert isinstance(venv, NaoVectorEnv) and isinstance(venv, gym.vector.VectorEnv)
    assert venv.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    assert venv.num_envs == 4 and venv.num_threads == 2
    single = NaoEnv()
    assert venv.single_action_space == single.action_space
    assert venv.single_observation_space == single.observation_space
    assert venv.action_space.shape == (4, 25) and venv.observation_space.shape == (4, 108)
    assert venv.dt == pytest.approx(0.01) and venv.observation_names == single.observation_names
    obs, info = venv.reset(seed=0)
    assert obs.shape == (4, 108) and obs.dtype == np.float32 and obs in venv.observation_space and info == {}
    obs, rew, term, trunc, info = venv.step(venv.action_space.sample())
    assert rew.dtype == np.float64 and rew.shape == (4,) and term.dtype == bool and trunc.dtype == bool
    assert info["reward_alive"].shape == (4,) and info["_reward_alive"].all() and info["phase"][0] == "pause"
    assert make_vec(n=2).num_threads >= 1  # None: all cores
    with pytest.raises(ValueError, match="actions must have shape \\(4, 25\\), got \\(25,\\)"):
        venv.step(np.zeros(25, np.float32))
    with pytest.raises(ValueError, match=r"actions contains NaN or inf \(at actions\[1, 2\]"):
        a = np.zeros((4, 25), np.float32)
        a[1, 2] = np.nan
        venv.step(a)
    with pytest.raises(ValueError, match="num_envs must be a positive integer"):
        NaoVectorEnv(num_envs=0)
    venv.step(venv.action_space.sample())  # still usable


@pytest.mark.parametrize("env_id,mode", MODES)
def test_the_vector_env_equals_single_envs_seeded_seed_plus_i(env_id, mode):
    """Observations, rewards, flags and infos step by step, through the end of episodes (short ones, and
    pushes every 0.1–0.3 s) and Gymnasium's next-step autoreset."""
    n, seed = 3, 40
    kw = dict(**MODE_KWARGS[mode], max_episode_steps=12, push_interval=(0.1, 0.3))
    venv = make_vec(env_id, n, num_threads=2, **kw)
    envs = [gym.make(env_id, **kw) for _ in range(n)]
    vobs, _ = venv.reset(seed=seed)
    for i, e in enumerate(envs):
        assert e.reset(seed=seed + i)[0].tobytes() == vobs[i].tobytes()
    rng = np.random.default_rng(1)
    pending = [False] * n
    ends = 0
    for _ in range(40):
        a = rng.uniform(-1.2, 1.2, venv.action_space.shape).astype(np.float32)
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(a)
        for i, e in enumerate(envs):
            if pending[i]:  # next-step autoreset: this step resets env i
                obs, _ = e.reset()
                r, term, trunc, info = 0.0, False, False, {}
                assert not vinfo.get("_reward_alive", np.zeros(n, bool))[i]
            else:
                obs, r, term, trunc, info = e.step(a[i])
                for k, v in info.items():
                    assert vinfo["_" + k][i]
                    if k == "pushes":
                        assert len(vinfo[k][i]) == len(v) and all(np.array_equal(p["impulse"], q["impulse"]) for p, q in zip(v, vinfo[k][i]))
                    else:
                        assert vinfo[k][i] == v, k
            assert obs.tobytes() == vobs[i].tobytes()
            assert (r, term, trunc) == (vrew[i], vterm[i], vtrunc[i])
            pending[i] = term or trunc
            ends += pending[i]
    assert ends >= 6


def test_seed_lists_and_scripted_pushes_in_the_vector_env():
    venv = make_vec(n=2)
    obs, _ = venv.reset(seed=[7, 3])
    assert obs[0].tobytes() == NaoEnv().reset(seed=7)[0].tobytes()
    assert obs[1].tobytes() == NaoEnv().reset(seed=3)[0].tobytes()
    # A numpy array of seeds is a list of them (it was refused as "not an integer").
    assert venv.reset(seed=np.array([7, 3]))[0].tobytes() == obs.tobytes()
    with pytest.raises(ValueError, match=r"seed\[0\] must be an integer"):
        venv.reset(seed=np.array([1.5, 2.0]))
    push = {"time": 0.0, "body": "Head", "impulse": [0.0, 0.3, 0.0], "duration": 0.02}
    venv.reset(seed=0, options={"pushes": [push]})
    _, _, _, _, info = venv.step(np.zeros((2, 25), np.float32))
    assert [len(p) for p in info["pushes"]] == [1, 1] and info["pushes"][1][0]["body"] == "Head"


def test_1e5_random_steps_stay_finite_and_inside_the_observation_space():
    """10^5 steps of uniform random actions over both ids and every mode (8 environments each on the
    2 cores), plus a pure-RL batch that falls often: no NaN, no panic, observations in their space, and a
    failure named exactly where an episode ended as failed."""
    total, t0 = 0, time.perf_counter()
    ends, falls = 0, []
    rng = np.random.default_rng(0)
    for k, (env_id, mode) in enumerate(MODES + [("floatbase/NaoBalance-v3", "torque")]):
        extra = dict(base="none") if k == len(MODES) else {}
        steps = 1000 if extra else -(-100_000 // (8 * len(MODES)))
        venv = make_vec(env_id, 8, **MODE_KWARGS[mode], num_threads=2, **extra)
        space = venv.single_observation_space
        obs, _ = venv.reset(seed=100 + k)
        for _ in range(steps):
            obs, rew, term, trunc, info = venv.step(rng.uniform(-1, 1, venv.action_space.shape).astype(np.float32))
            assert np.all(np.isfinite(obs)) and np.all(np.isfinite(rew))
            assert np.all((obs >= space.low) & (obs <= space.high))
            ends += int(np.sum(term | trunc))
            if extra:
                falls += [f for f in info["failure"][term]] if "failure" in info else [None] * int(term.sum())
            if "diverged" in info:
                assert not np.any(info["diverged"])
                live = info["_failure"]  # a failure named exactly where an episode ended as failed
                assert all((f is not None) == bool(t) for f, t in zip(info["failure"][live], term[live]))
                assert set(info["failure"][live]) <= {None, "fallen", "lifted_sole_down"}
        total += steps * 8
        venv.close()
    elapsed = time.perf_counter() - t0
    print(f"\n{total} random steps in {elapsed:.1f} s ({total / elapsed:.0f} steps/s), {ends} episode ends")
    assert ends > 0
    # The pure-RL batch falls (terminated, not truncated at its 1000 steps), each fall named: the failed
    # episode ends and their resets were exercised too.
    assert falls and "fallen" in falls and None not in falls, falls[:10]


def test_more_threads_give_the_same_trajectories():
    def run(threads):
        venv = make_vec(n=4, num_threads=threads, residual="cog")
        out = [venv.reset(seed=5)[0]]
        rng = np.random.default_rng(2)
        for _ in range(20):
            out.append(venv.step(rng.uniform(-1, 1, venv.action_space.shape).astype(np.float32))[0])
        return np.stack(out)

    assert run(1).tobytes() == run(2).tobytes() == run(3).tobytes()


# ---------------------------------------------------------------------------------------------------------
# Stable-Baselines3
# ---------------------------------------------------------------------------------------------------------

def test_sb3_adapter_autoresets_in_the_same_step_with_terminal_observations():
    from floatbase.envs import SB3VecEnv

    n, seed, length = 2, 9, 6
    sb3 = SB3VecEnv("floatbase/NaoBalance-v3", num_envs=n, max_episode_steps=length)
    native = make_vec(n=n, max_episode_steps=length)
    sb3.seed(seed)
    obs = sb3.reset()
    nobs, _ = native.reset(seed=seed)
    assert obs.tobytes() == nobs.tobytes()
    rng = np.random.default_rng(0)
    for step in range(1, 3 * length + 1):
        a = rng.uniform(-1, 1, (n, 25)).astype(np.float32)
        obs, rew, done, infos = sb3.step(a)
        nobs, nrew, nterm, ntrunc, _ = native.step(a)
        assert rew.dtype == np.float32 and np.allclose(rew, nrew)
        assert np.array_equal(done, nterm | ntrunc) and done.all() == (step % length == 0)
        if done.any():
            for i in range(n):
                assert infos[i]["terminal_observation"].tobytes() == nobs[i].tobytes()
                assert infos[i]["TimeLimit.truncated"] is True
            nobs, nrew, _, _, ninfo = native.step(a)  # the native env's reset step
            assert ninfo == {} and np.all(nrew == 0)
        else:
            assert "terminal_observation" not in infos[0] and infos[0]["TimeLimit.truncated"] is False
        assert obs.tobytes() == nobs.tobytes()
    assert sb3.get_attr("dt") == [pytest.approx(0.01)] * n and sb3.env_is_wrapped(gym.Wrapper) == [False] * n
    sb3.close()
    sb3.close()


def test_sb3_adapter_checks_a_seed_when_it_is_given_and_a_failed_reset_leaves_it_usable():
    """`SB3VecEnv.seed(s)`: a bad seed is a ValueError at `seed()` (it used to be accepted and then fail
    every later `reset()`); a reset with a bad option raises once, and the next reset works; a good
    seed still gives sub-environment i the reset of seed s + i."""
    from floatbase.envs import SB3VecEnv

    sb3 = SB3VecEnv("floatbase/NaoBalance-v3", num_envs=2)
    for bad in (-1, 1.5, True, "3", 2**64 - 1):
        with pytest.raises(ValueError, match="seed"):
            sb3.seed(bad)
    assert sb3.seed(np.int64(7)) == [7, 8]
    single = gym.make("floatbase/NaoBalance-v3")
    assert np.array_equal(sb3.reset()[1], single.reset(seed=8)[0])
    sb3.set_options({"colour": 1})
    with pytest.raises(ValueError, match="unknown reset option"):
        sb3.reset()
    sb3.seed(3)
    assert np.array_equal(sb3.reset()[0], single.reset(seed=3)[0])
    sb3.close()
    single.close()


def test_sb3_ppo_and_sac_train_on_the_adapter():
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import VecMonitor

    from floatbase.envs import SB3VecEnv

    venv = VecMonitor(SB3VecEnv("floatbase/NaoBalance-v3", num_envs=4, num_threads=2, max_episode_steps=50,
                                residual="cog"))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=128, n_epochs=2, seed=0, device="cpu", verbose=0)
    model.learn(total_timesteps=1024)
    assert model.num_timesteps >= 1024 and len(model.ep_info_buffer) >= 4
    assert all(ep["l"] <= 50 for ep in model.ep_info_buffer)
    act, _ = model.predict(venv.reset(), deterministic=True)
    assert act.shape == (4, 28)
    sac = SAC("MlpPolicy", SB3VecEnv("floatbase/NaoOneLeg-v3", num_envs=2, max_episode_steps=40), learning_starts=64,
              batch_size=64, buffer_size=2000, policy_kwargs={"net_arch": [64, 64]}, seed=0, device="cpu")
    sac.learn(total_timesteps=256)
    assert sac.num_timesteps >= 256


def test_bench_env_quick(tmp_path):
    import json
    import subprocess
    import sys

    out = tmp_path / "bench_env.json"
    r = subprocess.run([sys.executable, "-m", "floatbase.bench_env", "--quick", "--json", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "ratio floatbase env" in r.stdout and "speed-up of the second thread" in r.stdout
    rows = json.loads(out.read_text())["results"]
    assert rows["floatbase_env"]["rtf"] > 0 and rows["vector_speedup_2_over_1"] > 0


def test_steps_release_the_gil():
    """A long native step (≈ 0.3-1 s) runs in a worker thread; this thread, woken 20 ms after the worker
    started it, runs Python and finds the step still in flight. A step holding the GIL would let this
    thread run only once it had returned (no rate threshold: a loaded machine only makes the step longer)."""
    import threading

    from floatbase._floatbase import NaoEnvCore, VecEnvCore

    single = NaoEnvCore({"control_hz": 1})  # one step: 1000 simulator ticks with the controller
    vec = VecEnvCore({"control_hz": 10}, 24, 1)  # one step: 24 x 100 ticks on one thread
    single.reset(seed=0)
    vec.reset(seed=0)
    for name, call in (("NaoEnvCore.step", lambda: single.step(np.zeros(25, np.float32))),
                       ("VecEnvCore.step", lambda: vec.step(np.zeros((24, 25), np.float32)))):
        started, done = threading.Event(), threading.Event()

        def work():
            started.set()
            call()
            done.set()

        th = threading.Thread(target=work)
        th.start()
        started.wait()
        time.sleep(0.02)  # gives up the GIL: the worker enters the step
        in_flight = not done.is_set()  # Python: needs the GIL
        th.join()
        assert done.is_set()
        assert in_flight, f"{name} held the GIL: this thread ran only after it returned"


@pytest.mark.parametrize("drive", ["torque", "position"])
def test_a_saved_episode_branches_into_push_trials_bit_for_bit(drive):
    """save/restore copy a sub-env's whole state: an episode saved before its push time and restored with
    the push as the rest of its schedule is, step by step, the episode reset with that push (what the
    comparison's protocol relies on), and not the episode without it; bad handles are named errors."""
    venv = make_vec("floatbase/NaoOneLeg-v3", 3, num_threads=1, drive=drive)
    core = venv.core
    push = {"time": 0.57, "body": "torso", "impulse": [1.2, -0.4, 0.0], "duration": 0.1}
    rng = np.random.default_rng(5)
    acts = rng.uniform(-1, 1, (120,) + venv.single_action_space.shape).astype(np.float32)
    core.reset_one(0, seed=9, pushes=[push])   # the whole episode with the push
    core.reset_one(1, seed=9, pushes=[])       # saved at 0.5 s, restored with the push
    core.reset_one(2, seed=9, pushes=[])       # never pushed
    runs = [[], [], []]
    for k in range(120):
        if k == 50:
            handle = core.save(1)
            obs1 = core.restore(handle, 1, pushes=[push])
            assert obs1.tobytes() == core.observations()[1].tobytes()
        obs, rew, term, trunc, info = core.step(np.stack([acts[k]] * 3))
        for i in range(3):
            runs[i].append((obs[i].tobytes(), rew[i], term[i]))
        if term.any():
            break
    assert runs[0] == runs[1]
    assert runs[0][:57] == runs[2][:57] and runs[0][58:] != runs[2][58:]  # the push acted at 0.57 s
    with pytest.raises(ValueError, match="no saved environment 7"):
        core.restore(7, 0)
    with pytest.raises(ValueError, match="handle must be one save\\(\\) returned, got -1"):  # not OverflowError
        core.restore(-1, 0)
    with pytest.raises(IndexError, match="out of range"):
        core.save(5)
    core.clear_saved()
    with pytest.raises(ValueError, match="no saved environment 0"):
        core.restore(0, 0)


def test_stepping_some_sub_envs_leaves_the_others_and_changes_no_trajectory():
    """`step(actions, env_ids)` (EnvPool's `env_id`) steps only those sub-envs, rows in `env_ids` order:
    each one's trajectory, autoreset included, is bit for bit the one stepping every sub-env gives, and
    the sub-envs left out do not move; bad `env_ids` are named errors."""
    n, steps = 4, 160
    full = make_vec("floatbase/NaoOneLeg-v3", n, num_threads=2, max_episode_steps=45).core
    some = make_vec("floatbase/NaoOneLeg-v3", n, num_threads=2, max_episode_steps=45).core
    dim = full.action_dim
    acts = np.random.default_rng(3).uniform(-1, 1, (steps, n, dim)).astype(np.float32)
    full.reset(seed=11)
    some.reset(seed=11)
    # Sub-env 0 steps every time, 1 every other step, 2 every third step, 3 never; each meets its own k-th
    # action row on its k-th step, as the full vector env's sub-envs do.
    runs_full = [[] for _ in range(n)]
    for k in range(steps):
        obs, rew, term, trunc, info = full.step(acts[k])
        for i in range(n):
            runs_full[i].append((obs[i].tobytes(), rew[i], term[i], trunc[i], sorted(info[i].items())[:3]))
    runs_some = [[] for _ in range(n)]
    count = [0] * n
    frozen = some.observations()[3].tobytes()
    for k in range(steps):
        ids = [i for i, every in ((0, 1), (1, 2), (2, 3)) if k % every == 0][::-1]  # not in index order
        obs, rew, term, trunc, info = some.step(np.stack([acts[count[i], i] for i in ids]), env_ids=ids)
        assert obs.shape == (len(ids), full.observation_dim) and len(info) == len(ids)
        for r, i in enumerate(ids):
            runs_some[i].append((obs[r].tobytes(), rew[r], term[r], trunc[r], sorted(info[r].items())[:3]))
            count[i] += 1
    for i in range(3):
        assert runs_some[i] == runs_full[i][:count[i]], f"sub-env {i}"
    assert count[0] == steps and sum(t for _, _, _, t, _ in runs_full[0]) >= 3, "the run should cross autoresets"
    assert some.observations()[3].tobytes() == frozen
    with pytest.raises(ValueError, match="distinct"):
        some.step(np.zeros((2, dim), np.float32), env_ids=[1, 1])
    with pytest.raises(IndexError, match="out of range"):
        some.step(np.zeros((1, dim), np.float32), env_ids=[4])
    with pytest.raises(ValueError, match=r"shape \(2, "):
        some.step(np.zeros((3, dim), np.float32), env_ids=[0, 1])
    with pytest.raises(ValueError, match="env_ids"):
        some.step(np.zeros((1, dim), np.float32), env_ids="0")
