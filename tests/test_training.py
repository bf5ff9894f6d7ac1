"""Training (issue 6): configs, the residual's zero start, a CI-sized PPO run, export and load_policy, and
the comparison's push protocol."""

from __future__ import annotations

import copy
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import floatbase  # noqa: F401

import stable_baselines3  # noqa: F401,E402  (a test dependency: missing is an error, not a skip)
TRAINING = Path(__file__).resolve().parents[1] / "training"
sys.path.insert(0, str(TRAINING))

import compare  # noqa: E402
import train  # noqa: E402
from policies import AnalyticPolicy, load_policy, seed_directories  # noqa: E402

CONFIGS = sorted(p for p in (TRAINING / "configs").glob("*_*.toml"))


def small(name="balance_torque_ppo", **over):
    """A shipped config cut down to CI size: 4 envs, short episodes, frequent updates and evaluations."""
    cfg = train.load_config(TRAINING / "configs" / f"{name}.toml")
    cfg = train.merge(cfg, {"num_envs": 4, "total_timesteps": 4096, "checkpoint_every": 2048,
                            "env_kwargs": {"max_episode_steps": 200},
                            "eval": {"every": 2048, "episodes": 2}})
    if cfg["algorithm"] == "PPO":
        cfg["hyperparameters"].update(n_steps=256, batch_size=256, n_epochs=2)
    cfg.pop("snapshots", None)  # the shipped ones (1.2 M) lie beyond the cut budget
    return train.merge(cfg, over)


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_every_config_loads_and_makes_its_env(path):
    cfg = train.load_config(path)
    train.check_config(cfg)
    assert cfg["name"] == path.stem
    assert cfg["algorithm"] in train.ALGORITHMS and cfg["algorithm"].lower() == path.stem.rsplit("_", 1)[1]
    env = gym.make(cfg["env_id"], **cfg["env_kwargs"])
    config = env.unwrapped.config
    kind = next((k for k in ("pure", "pose", "target") if f"_{k}_" in path.stem), None)
    base = {"pure": "none", "pose": "pose"}.get(kind, "qr")
    assert config["base"] == base
    # Position-drive settings (the residual on targets, and pure RL over the pose) train on them.
    assert config["drive"] == ("position" if kind in ("target", "pose") else "torque")
    # The pose base's feed-forward is the `_pose_ff_` settings' (and only theirs).
    assert config["pose_feedforward"] == ("_pose_ff_" in path.stem)
    # Residual policies start at their base (zero last layer); so does pure RL over the pose (at the pose);
    # pure RL on raw torques starts from a random policy.
    assert cfg["policy"]["zero_init_last_layer"] == (base != "none")


def test_shipped_names_have_configs():
    for name in train.SHIPPED:
        assert (TRAINING / "configs" / f"{name}.toml").is_file()


def test_bad_configs_are_rejected(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('extends = "x.toml"\n')
    with pytest.raises(ValueError, match="does not exist"):
        train.load_config(bad)
    with pytest.raises(ValueError, match="is a directory, not a TOML file"):
        train.load_config(tmp_path)
    bad.write_text("algorithm = \n")
    with pytest.raises(ValueError, match="not valid TOML"):
        train.load_config(bad)
    bad.write_text('algorithm = "PPO"\nlearning_rte = 1\n')
    with pytest.raises(ValueError, match="unknown key"):
        train.load_config(bad)
    loop = tmp_path / "loop.toml"
    loop.write_text('extends = "loop.toml"\n')
    with pytest.raises(ValueError, match="extends itself"):
        train.load_config(loop)
    with pytest.raises(ValueError, match="algorithm must be one of"):
        train.check_config({"name": "x", "env_id": "floatbase/NaoBalance-v1", "algorithm": "DQN",
                            "total_timesteps": 1, "num_envs": 1})
    with pytest.raises(ValueError, match="num_envs must be a positive integer"):
        train.check_config({"name": "x", "env_id": "floatbase/NaoBalance-v1", "algorithm": "PPO",
                            "total_timesteps": 1, "num_envs": 0})


@pytest.mark.parametrize("name", ["balance_cog_ppo", "one_leg_torque_sac", "one_leg_target_tqc"])
def test_an_untrained_residual_policy_is_the_analytic_controller(name):
    """Zero last layer: the deterministic residual is exactly 0, so the env follows the analytic law
    bit for bit (same observations and rewards as residual_scale=0)."""
    cfg = small(name)
    model, venv, eval_env = train.build(cfg)
    env = gym.make(cfg["env_id"], **cfg["env_kwargs"])
    ref = gym.make(cfg["env_id"], **{**cfg["env_kwargs"], "residual_scale": 0.0})
    obs, _ = env.reset(seed=3)
    obs_ref, _ = ref.reset(seed=3)
    for _ in range(60):
        a, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
        assert not np.any(a)
        obs, r, term, trunc, _ = env.step(a)
        obs_ref, r_ref, *_ = ref.step(np.zeros_like(a))
        assert np.array_equal(obs, obs_ref) and r == r_ref
    venv.close()
    eval_env.close()


def test_a_push_curriculum_ramps_the_training_pushes_to_the_envs_own_and_leaves_the_evaluation_env_alone(tmp_path, monkeypatch):
    """`[curriculum]`: the training env starts at the curriculum's pushes (its first episodes included),
    each rollout start sets them `curriculum_at` the steps done, linear in the steps, exactly the env's own
    from `steps` on; the evaluation env keeps the env's own throughout; bad curricula are named errors."""
    from floatbase.envs import SB3VecEnv

    final = {"push_impulse": (0.8, 3.0), "push_interval": (1.5, 3.0), "push_probability": 1.0}
    cfg = small("one_leg_torque_ppo", curriculum={"steps": 1000, "push_impulse": [0.2, 1.0], "push_probability": 0.5})
    assert train.curriculum_at(cfg, final, 0) == {"push_impulse": [0.2, 1.0], "push_probability": 0.5}
    mid = train.curriculum_at(cfg, final, 250)
    assert np.allclose(mid["push_impulse"], [0.35, 1.5]) and np.isclose(mid["push_probability"], 0.625)
    assert train.curriculum_at(cfg, final, 1000) == train.curriculum_at(cfg, final, 5000) == \
        {"push_impulse": [0.8, 3.0], "push_probability": 1.0}
    assert train.curriculum_at(small(), final, 10) == {}
    for bad, message in [({"steps": 0, "push_impulse": [0, 1]}, "curriculum steps must be a positive integer"),
                         ({"steps": 10}, "names none of"),
                         ({"steps": 10, "push_bodies": "torso"}, "unknown curriculum key"),
                         ([1, 2], "curriculum must be a table")]:
        with pytest.raises(ValueError, match=message):
            train.check_config(small(curriculum=bad))
    with pytest.raises(ValueError, match="shape"):
        train.curriculum_at(small(curriculum={"steps": 10, "push_impulse": 1.0}), final, 0)

    calls = []
    real = SB3VecEnv.set_random_pushes

    def spy(self, **kw):  # records, then sets them for real
        calls.append((self.num_envs, kw))
        real(self, **kw)

    monkeypatch.setattr(SB3VecEnv, "set_random_pushes", spy)
    cfg = small("one_leg_torque_ppo", total_timesteps=4096, curriculum={"steps": 2048, "push_impulse": [0.2, 1.0]})
    model, venv, eval_env = train.build(cfg)
    assert venv.get_attr("config")[0]["push_impulse"] == (0.2, 1.0)
    assert eval_env.get_attr("config")[0]["push_impulse"] == (0.8, 3.0)
    venv.close(), eval_env.close()
    calls.clear()
    out = train.train(cfg, out=tmp_path / "policy", progress=False, run_dir=tmp_path / "run")
    train_calls = [kw["push_impulse"] for n, kw in calls if n == cfg["num_envs"]]
    assert all(n == cfg["num_envs"] for n, _ in calls), "the evaluation env is never set"
    # n_steps 256 x 4 envs: rollouts start at 0, 1024, 2048, 3072 steps (the first set at build, too).
    assert train_calls == [[0.2, 1.0], [0.2, 1.0], [0.5, 2.0], [0.8, 3.0], [0.8, 3.0]], train_calls
    assert json.loads((out / "policy.json").read_text())["config"]["curriculum"]["steps"] == 2048


def test_ppo_smoke_trains_saves_reloads_and_evaluates(tmp_path):
    cfg = small()
    out = train.train(cfg, out=tmp_path / "policy", progress=False, run_dir=tmp_path / "run")
    meta = json.loads((out / "policy.json").read_text())
    assert meta["env_id"] == cfg["env_id"] == "floatbase/NaoBalance-v2" and meta["algorithm"] == "PPO"
    assert meta["total_timesteps"] >= 4096 and meta["evaluations"][-1]["timesteps"] == meta["total_timesteps"]
    assert meta["training_curve"] and meta["training_curve"][-1]["timesteps"] <= meta["total_timesteps"]
    # PPO's update statistics, one row per update SB3 has logged: it logs an update with the rollout after
    # it (1024 steps a rollout here), so the updates on the rollouts ending at 1024, 2048, 3072 steps.
    ups = meta["updates"]
    assert [u["timesteps"] for u in ups] == [2048, 3072, 4096], ups
    assert all(set(train.UPDATE_TAGS) <= set(u) for u in ups)
    assert all(u["approx_kl"] >= 0 and 0 <= u["clip_fraction"] <= 1 and u["std"] > 0 for u in ups)
    # The optimiser steps of each update, out of 2 epochs x 4 minibatches (fewer where target_kl stopped it).
    steps = meta["gradient_steps"]
    assert [g["timesteps"] for g in steps] == [1024, 2048, 3072, 4096] and all(1 <= g["steps"] <= g["of"] == 8 for g in steps), steps
    assert (out / "model.zip").stat().st_size < 3e6
    assert list((tmp_path / "run" / "checkpoints").glob("*.zip")), "periodic checkpoints"
    assert list((tmp_path / "run" / "tb").rglob("events.out.tfevents.*")), "TensorBoard logs"

    policy = load_policy(out)
    assert policy.env_id == cfg["env_id"] and policy.env_kwargs == cfg["env_kwargs"]
    env = gym.make(policy.env_id, **policy.env_kwargs)
    obs, _ = env.reset(seed=0)
    # act() normalises with the exported statistics: the same action as the model on VecNormalize's obs.
    norm = json.loads((out / "normalization.json").read_text())
    manual = np.clip((obs - np.array(norm["mean"])) / np.sqrt(np.array(norm["var"]) + norm["epsilon"]),
                     -norm["clip_obs"], norm["clip_obs"]).astype(np.float32)
    expect, _ = policy.model.predict(manual, deterministic=True)
    a = policy.act(obs)
    assert a.shape == env.action_space.shape and a.dtype == np.float32 and np.array_equal(a, expect)
    batch = np.stack([obs, obs + 0.1, obs - 0.3])  # act() is SB3's predict, bit for bit, on a batch too
    expect, _ = policy.model.predict(policy.normalize(batch), deterministic=True)
    assert policy.act(batch).shape == (3,) + env.action_space.shape and policy.act(batch).tobytes() == expect.tobytes()
    with pytest.raises(ValueError, match="obs must have shape"):
        policy.act(obs[:-1])
    with pytest.raises(ValueError, match="NaN"):
        policy.act(np.full_like(obs, np.nan))

    # A few thousand steps leave the residual small: the policy still stands through a 1 N·s push.
    proto = compare.Protocol([1.0], (0.5, 0.5), cells=4, watch=1.0)
    survived, returns, effort, failure = compare.run_protocol(policy, policy.env_id, proto, num_threads=1)
    assert survived.all() and not any(failure) and np.all(returns > 100) and np.all((effort > 0) & (effort < 1))


def test_a_shorter_budget_than_the_configs_drops_the_snapshots_it_does_not_reach(tmp_path):
    cfg = small(total_timesteps=8192, snapshots=[2048, 6000])
    out = train.train(cfg, out=tmp_path / "policy", timesteps=4096, progress=False, run_dir=tmp_path / "run")
    assert json.loads((out / "policy.json").read_text())["config"]["snapshots"] == [2048]
    assert (out / "at_2048" / "policy.json").is_file() and not (out / "at_6000").exists()


@pytest.mark.parametrize("target_kl, steps, epochs", [(None, 12, 6), ("none", 12, 6), (1e-9, 1, 2)])
def test_the_gradient_steps_counted_are_the_optimisers_and_show_a_kl_stop(tmp_path, target_kl, steps, epochs):
    """Without `target_kl`, every PPO update takes all its 3 epochs x 4 minibatches (of 256) optimiser
    steps (`"none"`, TOML's way to say it, is None); with a `target_kl` that any step exceeds, each update
    stops after its first step (the first
    minibatch's KL is 0, the second's above 1.5 x target_kl): the count is exact, and SB3's own count of
    the epochs begun agrees (3 a full update, 1 a stopped one)."""
    cfg = small(total_timesteps=2048)
    cfg["hyperparameters"].update(target_kl=target_kl, n_epochs=3)
    out = train.train(cfg, out=tmp_path / "policy", progress=False, run_dir=tmp_path / "run")
    meta = json.loads((out / "policy.json").read_text())
    assert meta["gradient_steps"] == [{"timesteps": 1024, "steps": steps, "of": 12}, {"timesteps": 2048, "steps": steps, "of": 12}]
    assert load_policy(out).model._n_updates == epochs


@pytest.mark.parametrize("name", ["one_leg_cog_sac", "one_leg_target_tqc"])
def test_sac_and_tqc_train_and_export_a_loadable_policy(tmp_path, name):
    cfg = small(name, total_timesteps=800)
    cfg["hyperparameters"].update(learning_starts=200, buffer_size=2000, batch_size=64)
    cfg["policy"]["critic_burn_in"] = 0
    cfg["eval"].update(every=400)
    out = train.train(cfg, out=tmp_path / "sac", progress=False, run_dir=tmp_path / "run")
    policy = load_policy(out)
    assert policy.algorithm == cfg["algorithm"] and policy.env_kwargs["residual"] == cfg["env_kwargs"]["residual"]
    assert np.any(policy.model.policy.actor.mu.weight.detach().numpy()), "the actor trained"
    env = gym.make(policy.env_id, **policy.env_kwargs)
    obs, _ = env.reset(seed=1)
    a = policy.act(obs)
    assert a.shape == env.action_space.shape and np.all(np.abs(a) <= 1)
    expect, _ = policy.model.predict(policy.normalize(obs), deterministic=True)  # squashed, as SB3's predict
    assert a.tobytes() == np.asarray(expect, np.float32).tobytes()
    assert "replay_buffer" not in __import__("zipfile").ZipFile(out / "model.zip").namelist()


def test_load_policy_rejects_what_is_not_a_policy(tmp_path):
    with pytest.raises(ValueError, match="model.zip is missing|policy.json is missing"):
        load_policy(tmp_path)
    (tmp_path / "policy.json").write_text("{")
    (tmp_path / "normalization.json").write_text("{}")
    (tmp_path / "model.zip").write_bytes(b"")
    with pytest.raises(ValueError, match="malformed JSON"):
        load_policy(tmp_path)


def test_protocol_cells_meet_every_impulse_and_no_push_with_one_seed_each():
    for proto in compare.protocols().values():
        eps = proto.episodes()
        assert len(eps) == proto.cells * (len(proto.impulses) + 1) == proto.describe()["episodes_per_policy"]
        cells = {}
        for e in eps:
            cells.setdefault(e["cell"], []).append(e)
        assert len(cells) == proto.cells
        for c, group in cells.items():
            # One robot (seed), direction and push time per cell; no push first, then every impulse.
            assert len({(e["seed"], e["direction"], e["time"]) for e in group}) == 1
            assert [e["impulse"] for e in group] == [0.0, *proto.impulses] and group[0]["push"] is None
            for e in group[1:]:
                assert np.isclose(np.hypot(*e["push"]["impulse"][:2]), e["impulse"]) and e["push"]["impulse"][2] == 0
                assert e["deadline"] == pytest.approx(e["time"] + proto.duration + proto.watch)
        draws = proto.cell_draws()
        assert len({d["seed"] for d in draws}) == proto.cells
        # Push times spread over the window (not a few fixed instants), directions over the circle (stratified).
        times = np.array([d["time"] for d in draws])
        lo, hi = proto.window
        assert lo <= times.min() < lo + 0.25 * (hi - lo) and hi - 0.25 * (hi - lo) < times.max() <= hi
        assert len(set(times)) > proto.cells // 2
        angles = np.array([d["direction"] for d in draws])
        assert np.all(np.floor(angles / (2 * np.pi / proto.cells)) == np.arange(proto.cells))
        assert proto.cell_draws() == draws  # seeded


def test_interval_estimates_cover_known_values():
    import stats

    # IQM of 1..8 is the mean of the middle half (3, 4, 5, 6) = 4.5; the interval contains it.
    r = stats.iqm(np.arange(1.0, 9.0), seed=0)
    assert r["iqm"] == pytest.approx(4.5) and r["low"] < 4.5 < r["high"] and r["runs"] == 8
    assert stats.iqm([2.0], seed=0) == {"iqm": 2.0, "low": 2.0, "high": 2.0, "runs": 1}
    g = stats.ratio_iqm([1.2, 1.3, 1.4, 1.3, 1.25], 1.0, seed=0)
    assert 0.2 <= g["low"] < g["gain"] < g["high"] <= 0.4
    p = stats.probability_of_improvement([3.0, 4.0, 5.0], [1.0], seed=0)
    assert p["p"] == 1.0 and p["low"] == 1.0
    assert stats.probability_of_improvement([1.0, 1.0], [1.0], seed=0)["p"] == 0.5
    units = np.zeros((200, 2))
    units[:100, 0] = 1.0
    rates = stats.rate_intervals(units, seed=0)
    assert rates["rate"] == [0.5, 0.0] and rates["low"][0] < 0.5 < rates["high"][0] and rates["high"][1] == 0.0
    assert stats.iqm(np.arange(8.0), seed=3) == stats.iqm(np.arange(8.0), seed=3)  # deterministic


def test_impulse_at_half():
    j = [1.0, 2.0, 3.0, 4.0]
    assert compare.impulse_at_half(j, [1, 1, 0.5, 0]) == pytest.approx(3.0)  # 50 % at 3 N·s exactly
    assert compare.impulse_at_half(j, [1, 0.75, 0.25, 0]) == pytest.approx(2.5)
    assert compare.impulse_at_half(j, [1, 1, 1, 1]) == 4.0
    assert compare.impulse_at_half(j, [0, 0, 0, 0]) == 0.0


def test_the_analytic_policy_is_residual_scale_zero():
    p = AnalyticPolicy("floatbase/NaoBalance-v1", {"residual": "cog"}, action_dim=29)
    assert p.env_kwargs == {"residual": "cog", "residual_scale": 0.0}
    assert p.act(np.zeros((3, 114))).shape == (3, 29) and not p.act(np.zeros(114)).any()


@pytest.mark.parametrize("name", train.SHIPPED)
def test_shipped_checkpoints_load_and_match_their_configs(name):
    """Every trained seed of a shipped setting (training/checkpoints/<name>/seed<k>/) was trained with its
    config as it is now, on its seed, for the whole budget, and acts in its env; so does each of the
    config's snapshots (seed<k>/at_<steps>/: the config with that budget). The `snapshots` key itself
    changes no training (test_a_snapshot_on_the_way_is_the_run_of_that_budget_bit_for_bit), so a run from
    before it was set matches."""
    dirs = seed_directories(TRAINING / "checkpoints" / name)
    assert len(dirs) == 5, f"{name}: {len(dirs)} of 5 seeds shipped (python training/sweep.py {name} --seeds 0-4)"
    full = train.load_config(TRAINING / "configs" / f"{name}.toml")
    marks = full.pop("snapshots", [])
    snaps = [(d / f"at_{m}", dict(full, total_timesteps=m)) for d in dirs for m in marks]
    assert all(s.is_dir() for s, _ in snaps), "every seed has every snapshot of its config"
    for d, cfg in [(d, full) for d in dirs] + snaps:
        seed_dir = d if d.name.startswith("seed") else d.parent
        assert seed_dir.parent.name == name and seed_dir.name.startswith("seed"), "a sweep trial's directory"
        policy = load_policy(d)
        seed = int(seed_dir.name[4:])
        saved = {k: v for k, v in policy.info["config"].items() if k != "snapshots"}
        assert saved == dict(cfg, seed=seed), f"{d}: trained with its config as it is now"
        assert policy.env_id == cfg["env_id"] and policy.env_kwargs == cfg["env_kwargs"]
        assert policy.info["seed"] == seed and policy.info["total_timesteps"] >= cfg["total_timesteps"]
        assert sum(f.stat().st_size for f in d.iterdir() if f.is_file()) < 3e6
        env = gym.make(policy.env_id, **policy.env_kwargs)
        obs, _ = env.reset(seed=0)
        a = policy.act(obs)
        assert a.shape == env.action_space.shape and np.all(np.abs(a) <= 1) and np.isfinite(a).all()
        # act() is SB3's deterministic predict bit for bit on the trained weights, on a batch.
        batch = obs + np.random.default_rng(seed).normal(0.0, 0.5, (5, obs.size))
        expect, _ = policy.model.predict(policy.normalize(batch), deterministic=True)
        assert policy.act(batch).tobytes() == np.asarray(expect, np.float32).tobytes()


def test_two_comparison_runs_write_the_same_bytes_in_one_process_or_two_and_their_wall_times_aside(tmp_path):
    """Two quick runs of the comparison write the same bytes to every file the repository tracks, one in
    one process on two Rust threads, the other in two worker processes on one each: every run-dependent
    figure (wall times, the machine) goes to the untracked run.json. (That a rerun reproduces the
    committed files is checked for the laws' rows, by the next test.)"""
    outs = [tmp_path / "a", tmp_path / "b"]
    for out, jobs, threads in zip(outs, (1, 2), (2, 1)):
        compare.compare(TRAINING / "checkpoints", out, quick=True, num_threads=threads, jobs=jobs, stances=("double",),
                        suites=("position",))
    tracked = ("comparison.json", "comparison.md", "survival.png", "impulse_50.png", "learning_curves.png")
    for name in tracked:
        assert (outs[0] / name).read_bytes() == (outs[1] / name).read_bytes(), name
    text = (outs[0] / "comparison.json").read_text()
    assert "wall" not in text and "machine" not in text
    run = json.loads((outs[0] / "run.json").read_text())
    assert run["wall_s"] > 0 and set(run["eval_wall_s"]["double"]) == set(json.loads(text)["results"]["double"])
    ignored = (TRAINING.parent / ".gitignore").read_text().split()
    assert "/training/results/run.json" in ignored


def test_the_committed_comparisons_law_rows_reproduce_exactly(tmp_path):
    """The full protocol's five analytic laws (no checkpoints: the laws alone), rerun now, give every
    figure of their rows in the committed training/results/comparison.json exactly: success rates and
    their intervals, the 50 % impulses, the episodes lost, the mean return and the torque effort. So the
    env versions the comparison runs on (`NaoBalance-v2`, `-v3` with stepping, `NaoOneLeg-v4`) still
    produce the results they were committed with, and `main.sh` rewrites those rows byte for byte."""
    committed = json.loads((TRAINING / "results" / "comparison.json").read_text())
    (tmp_path / "none").mkdir()
    report = compare.compare(tmp_path / "none", tmp_path / "out", jobs=2)
    checked = 0
    for stance, rows in committed["results"].items():
        assert report["protocol"][stance] == committed["protocol"][stance]
        for name in compare.LAWS:
            if name in rows:
                again = json.loads(json.dumps(report["results"][stance][name]))
                assert again == rows[name], (stance, name)
                checked += 1
    assert checked == 5  # torque, stepping and position laws on two feet; torque and position on one


def test_the_position_suite_compares_its_law_its_residual_and_pure_rl_over_the_pose(tmp_path):
    """The position-drive suite: its analytic law on position drives (on the one-leg env version its
    configs train on), and each learned setting found with its seeds; gains and probabilities of
    improvement are against the suite's own law, the residual's also against the suite's pure-RL baseline."""
    import stats
    report = compare.compare(TRAINING / "checkpoints", tmp_path, quick=True, num_threads=1, stances=("single",),
                             suites=("position",))
    rows = report["results"]["single"]
    assert list(rows)[0] == "analytic_position"
    # The shipped checkpoints hold every learned setting of the suite, five seeds each.
    assert set(rows) == {"analytic_position", "residual_target", "pose_ff_rl", "pose_ff_rl_1200k"}
    assert report["protocol"]["single"]["env_ids"] == {"position": "floatbase/NaoOneLeg-v4"}
    law = rows["analytic_position"]["impulse_50"]["iqm"]
    for name, row in rows.items():
        assert row["suite"] == "position" and row["env_id"] == "floatbase/NaoOneLeg-v4"
        assert ("gain" in row) == (name != "analytic_position")
        if name != "analytic_position":
            assert row["seeds"] == 5 and len(row["impulse_50_per_seed"]) == 5
            iqm = stats.iqm(row["impulse_50_per_seed"])["iqm"]
            assert row["gain"]["gain"] == pytest.approx(iqm / law - 1, abs=1e-12)  # against its own suite's law
    assert "probability_of_improvement_over_pure_rl" in rows["residual_target"]
    assert rows["residual_target"]["pure_rl"] == {"controller": "pose_ff_rl", "steps": 2_400_000, "equal_steps": True}
    assert "probability_of_improvement_over_pure_rl" not in rows["pose_ff_rl"]
    # Pure RL's snapshot: a controller of its own, no baseline of itself.
    assert rows["pose_ff_rl_1200k"]["training_steps"] == 1_200_000 and "pure_rl" not in rows["pose_ff_rl_1200k"]
    assert "analytic law, position drives" in (tmp_path / "comparison.md").read_text()


def test_each_stance_meets_the_suites_that_cover_it_and_the_torque_residuals_meet_pure_rl_over_the_pose():
    """The stepping law is a double-support law: its suite is compared on two feet only, with the stepping
    switched on in its law; every suite's pure-RL baseline is the one over the PD-held pose."""
    assert compare.DEFAULT_SUITES == tuple(compare.SUITES)
    assert compare.suites_of("single") == ("torque", "position") and "stepping" in compare.suites_of("double")
    for stance in compare.STANCES:
        ctrl = compare.controllers(stance, TRAINING / "checkpoints")
        assert ("analytic_stepping" in ctrl) == (stance == "double")
        assert {"analytic", "analytic_position"} <= set(ctrl)
        for name, (eid, policies) in ctrl.items():
            assert eid == compare.env_id(stance, compare.SUITE_OF[name]) and {p.env_id for p in policies} == {eid}
        if stance == "double":
            (law,) = ctrl["analytic_stepping"][1]
            assert law.env_kwargs == {"base": "qr", "residual": "torque", "stepping": True, "residual_scale": 0.0}
    assert {s["pure"] for s in compare.SUITES.values()} == {"pose_ff_rl"}


def test_the_comparison_runs_each_stance_on_its_configs_env_version(tmp_path, monkeypatch):
    """A suite's env id is its learned settings' configs' (`env_id`): they must agree, and a checkpoint
    trained on another version than its config's is refused rather than evaluated where it was not trained."""
    import re
    import shutil

    configs = tmp_path / "configs"
    shutil.copytree(TRAINING / "configs", configs)
    monkeypatch.setattr(compare, "CONFIGS", configs)
    old = train.load_config(configs / "one_leg_target_ppo.toml")["env_id"]
    new = old[:-1] + str(int(old[-1]) + 1)  # the next version

    def retarget(setting):  # the setting's own file names the new version (above any table)
        path = configs / f"{setting}.toml"
        text = re.sub(r"(?m)^env_id = .*\n", "", path.read_text())
        path.write_text(re.sub(r"(?m)^(extends = .*\n)", lambda m: m.group(1) + f'env_id = "{new}"\n', text, count=1))
        assert train.load_config(path)["env_id"] == new

    compare.env_id.cache_clear()
    try:
        assert compare.env_id("single", "position") == old
        retarget("one_leg_target_ppo")
        compare.env_id.cache_clear()
        with pytest.raises(ValueError, match="must share one floatbase/NaoOneLeg version"):
            compare.env_id("single", "position")
        retarget("one_leg_pose_ff_ppo")
        compare.env_id.cache_clear()
        assert compare.env_id("single", "position") == new and compare.env_id("single", "torque") == old
        with pytest.raises(ValueError, match=f"trained on \\['{old}'\\], but its config's env.*is {new}"):
            compare.controllers("single", TRAINING / "checkpoints", suites=("position",))
    finally:
        compare.env_id.cache_clear()


def test_each_residual_meets_pure_rl_at_its_own_budget(tmp_path):
    """In both stances pure RL ships at 2.4 M steps with a snapshot at 1.2 M, the budget of the residuals
    trained 1.2 M steps (on two feet the COG and torque residuals and on one foot the target residual train
    2.4 M): each residual is set against the pure RL of its own budget, and the snapshot is the 2.4 M runs'
    own."""
    for stance, longer in (("double", {"residual_cog", "residual_torque"}), ("single", {"residual_target"})):
        ctrl = compare.controllers(stance, TRAINING / "checkpoints")
        budgets = {name: compare.budget(seeds) for name, (eid, seeds) in ctrl.items()}
        assert budgets["pose_ff_rl"] == 2_400_000 and budgets["pose_ff_rl_1200k"] == 1_200_000
        assert budgets["analytic"] is None and all(budgets[n] == 2_400_000 for n in longer)
        residuals = [n for n in ctrl if n.startswith("residual_")]
        assert len(residuals) == (5 if stance == "double" else 3)
        for name in residuals:
            pure = compare.pure_rl_at_equal_steps(compare.SUITES[compare.SUITE_OF[name]], budgets[name], budgets)
            assert budgets[pure] == budgets[name], name
            assert pure == ("pose_ff_rl" if name in longer else "pose_ff_rl_1200k"), name
        for full, snap in zip(ctrl["pose_ff_rl"][1], ctrl["pose_ff_rl_1200k"][1], strict=True):
            assert snap.directory.parent == full.directory and snap.info["seed"] == full.info["seed"]
            # The 2.4 M run's training curve passes through the 1.2 M one's (the same run up to there).
            n = len(snap.info["training_curve"])
            assert n > 250 and full.info["training_curve"][:n] == snap.info["training_curve"]
        # Without a pure RL at a residual's budget, the shipped one (another budget), flagged by its steps.
        assert compare.pure_rl_at_equal_steps(compare.SUITES["torque"], 600_000, budgets) == "pose_ff_rl"
    # A seed without the snapshot: the snapshot controller is left out rather than half loaded.
    import shutil
    shutil.copytree(TRAINING / "checkpoints" / "balance_pose_ff_ppo", tmp_path / "balance_pose_ff_ppo")
    shutil.rmtree(tmp_path / "balance_pose_ff_ppo" / "seed2" / "at_1200000")
    ctrl = compare.controllers("double", tmp_path, suites=("position",))
    assert len(ctrl["pose_ff_rl"][1]) == 5 and "pose_ff_rl_1200k" not in ctrl


def test_the_lip_ankle_bound_is_the_largest_push_the_pendulum_captures_with_its_cop_at_the_edge():
    """`lip_ankle_bounds`: a push at the bound (a constant force over the push's duration, the protocol's
    0.1 s, and an instant impulse) leaves the linear inverted pendulum (COP held at the support's edge from
    the push's start, integrated numerically) just captured; 2 % more and it falls past the edge."""
    square = 0.05 * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    assert np.isclose(compare._ray_to_edge(square, np.zeros(2), 0.0), 0.05)
    assert np.isclose(compare._ray_to_edge(square, np.zeros(2), np.pi / 4), 0.05 * np.sqrt(2))
    assert np.isclose(compare._ray_to_edge(square, np.array([0.02, 0.0]), np.pi), 0.07)
    mass = floatbase.Model.nao().total_mass
    instant = compare.lip_ankle_bounds(directions=36, duration=0.0)
    pushed = compare.lip_ankle_bounds(directions=36, duration=0.1)
    for bounds, duration in ((instant, 0.0), (pushed, 0.1)):
        for stance, b in bounds.items():
            z = b["com_height"]
            omega = np.sqrt(9.81 / z)
            d = instant[stance]["min"] / (mass * omega)  # the nearest edge: the direction of the smallest bound
            assert 0.01 < d < 0.15 and 0.2 < z < 0.35

            def final_offset(p, dt=1e-4, t_end=1.5):
                x, v = 0.0, (p / mass if duration == 0 else 0.0)  # the COG over the origin, the edge (COP) at d
                force = 0.0 if duration == 0 else p / duration
                for k in range(int(t_end / dt)):
                    a = omega**2 * (x - d) + (force / mass if k * dt < duration else 0.0)
                    v += a * dt
                    x += v * dt
                return x

            assert final_offset(0.98 * b["min"]) < d and final_offset(1.02 * b["min"]) > d
            assert b["min"] <= b["median"] <= b["max"]
            assert b["duration"] == duration and np.isclose(b["instant_median"], instant[stance]["median"])
        assert bounds["single"]["median"] < bounds["double"]["median"]  # one sole is a smaller polygon
    # What the ankle recovers while a 0.1 s push lasts: a third more than an instant impulse of the same size.
    assert 1.25 < pushed["double"]["median"] / instant["double"]["median"] < 1.4
    with pytest.raises(ValueError, match="duration"):
        compare.lip_ankle_bounds(duration=-0.1)


def test_model_error_switches_each_part_off_in_the_env_and_its_first_row_is_the_comparisons_law():
    """`model_error.py`: every row's keywords reach the env (the part switched off there, the rest as the
    default randomisation has it), the last row is the nominal robot with exact sensors, and the first row,
    all model error on, is the comparison's law row on the same protocol."""
    import model_error

    eid = compare.env_id("single", "torque")
    default = gym.make(eid).unwrapped.config
    for label, off in model_error.PARTS.items():
        config = gym.make(eid, **off).unwrapped.config
        for key, value in default.items():
            want = off.get(key, value)
            assert config[key] == (tuple(want) if isinstance(want, list) else want), (label, key)
    nominal = gym.make(eid, **model_error.PARTS["none (nominal robot, exact sensors)"]).unwrapped.config
    assert nominal["mass_randomization"] == nominal["com_randomization"] == nominal["latency"] == 0
    assert nominal["motor_strength"] == (1.0, 1.0) and nominal["friction"] == (0.8, 0.8)
    assert all(nominal[k] == 0.0 for k in model_error.NOISE)
    rows = model_error.rows("single", quick=True)
    assert [r["model_error"] for r in rows] == list(model_error.PARTS)
    proto = compare.protocols(quick=True)["single"]
    law = AnalyticPolicy(eid, compare.SUITES["torque"]["analytic"][1])
    survived = compare.run_protocol(law, eid, proto, num_threads=1)[0]
    assert (rows[0]["impulse_50"], rows[0]["no_push_lost"]) == compare.seed_figures(survived, proto)
    with pytest.raises(ValueError, match="stepping suite has no law in stance 'single'"):
        model_error.rows("single", suite="stepping", quick=True)


def test_the_training_trend_tells_a_rising_curve_from_a_flat_one(tmp_path):
    """training_trend: per seed, the change of the training return over the budget's last fifth against
    the fifth before; a curve rising 1 % per 10 % of the budget gives about +2 % with an interval above 0,
    a flat one (noise only) an interval around 0."""
    rng = np.random.default_rng(0)
    t = np.linspace(4096, 1_000_000, 200)
    for setting, slope in (("one_leg_target_ppo", 0.1), ("one_leg_pose_ff_ppo", 0.0)):
        for k in range(5):
            d = tmp_path / setting / f"seed{k}"
            d.mkdir(parents=True)
            (d / "model.zip").write_bytes(b"")
            r = 500 * (1 + slope * t / 1e6) + rng.normal(0, 2, t.size)
            curve = [{"timesteps": float(a), "mean_return": float(b), "mean_length": 400.0} for a, b in zip(t, r)]
            (d / "policy.json").write_text(json.dumps({"total_timesteps": 1_000_000, "training_curve": curve}))
    trend = compare.training_trend(tmp_path)
    assert set(trend) == {"one_leg_target_ppo", "one_leg_pose_ff_ppo"}
    rising, flat = trend["one_leg_target_ppo"], trend["one_leg_pose_ff_ppo"]
    # 500 (1 + 0.1 x 0.9) against 500 (1 + 0.1 x 0.7): +1.8 %.
    assert rising["change"]["low"] > 0 and abs(rising["change"]["value"] - 0.2 / 10.7) < 0.002
    assert rising["rising_seeds"] == 5 and rising["seeds"] == 5
    assert flat["change"]["low"] < 0 < flat["change"]["high"] and abs(flat["change"]["value"]) < 0.002


def test_an_interrupted_run_resumes_from_its_last_checkpoint(tmp_path):
    """A training process killed after a periodic checkpoint, run again with the same config and run
    directory, goes on from that checkpoint (not from step 0) to the full budget; policy.json says where
    it resumed; a finished run, or another config, starts over."""
    import signal
    import subprocess
    import time as _time

    cfg = small(total_timesteps=12288, checkpoint_every=4096, eval={"every": 4096, "episodes": 2}, snapshots=[5000])
    cfg_path = tmp_path / "cfg.json"
    cfg_path.write_text(json.dumps(cfg))
    run_dir, out = tmp_path / "run", tmp_path / "policy"
    cmd = [sys.executable, "-c", "import json, train; from pathlib import Path; "
           f"cfg = json.loads(Path({str(cfg_path)!r}).read_text()); "
           f"train.train(cfg, out=Path({str(out)!r}), progress=False, run_dir=Path({str(run_dir)!r}))"]
    env = {**__import__("os").environ, "PYTHONPATH": str(TRAINING) + ":" + __import__("os").environ.get("PYTHONPATH", "")}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    # Killed after the checkpoint at 8192 steps, past the snapshot at 5000 (exported before the kill).
    first = run_dir / "checkpoints" / f"{cfg['name']}_8192_steps.zip"
    deadline = _time.time() + 300
    while not (first.is_file() and (run_dir / "progress.json").is_file()) and proc.poll() is None and _time.time() < deadline:
        _time.sleep(0.2)
    assert proc.poll() is None, "the run ended before it could be interrupted:\n" + proc.communicate()[0]
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert not (out / "policy.json").exists()
    point = train.resume_point(cfg, run_dir)
    assert point is not None and point[0] in (4096, 8192)
    # Another config (another seed) does not resume from it.
    assert train.resume_point(train.merge(cfg, {"seed": 5}), run_dir) is None
    rerun = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert f"resuming from the checkpoint at {point[0]} steps" in rerun.stdout
    meta = json.loads((out / "policy.json").read_text())
    assert meta["resumed_from"] == [point[0]] and meta["total_timesteps"] >= 12288
    assert [e["timesteps"] for e in meta["evaluations"]][-1] == meta["total_timesteps"]
    assert sorted({e["timesteps"] for e in meta["evaluations"]}) == [e["timesteps"] for e in meta["evaluations"]]
    assert meta["training_curve"][-1]["timesteps"] <= meta["total_timesteps"]
    # The snapshot is where a 5000-step run ends, whether it was exported before the kill (resumed from
    # 8192 steps: not again) or after the resume (from 4096 steps).
    snap = json.loads((out / "at_5000" / "policy.json").read_text())
    assert snap["total_timesteps"] == 5120 and snap["config"]["total_timesteps"] == 5000
    assert snap.get("resumed_from", []) == ([point[0]] if point[0] < 5000 else [])
    load_policy(out).act(np.zeros(load_policy(out).observation_dim))
    assert train.resume_point(cfg, run_dir) is None  # finished: a rerun starts over



@pytest.mark.parametrize("name", ["one_leg_torque_sac", "one_leg_target_tqc"])
def test_an_off_policy_residual_starts_at_the_law_with_a_small_noise_and_its_actor_waits_for_the_critics(tmp_path, name):
    """SAC and TQC residuals start as PPO's do: mean 0 (the analytic law) and an action std of
    exp(log_std_init) = 0.37, not the std of about 1 of a fresh log-std layer; during `critic_burn_in` the
    actor does not move while the critics learn."""
    import torch

    cfg = small(name, total_timesteps=600)
    cfg["hyperparameters"].update(learning_starts=100, buffer_size=2000, batch_size=64)
    cfg["policy"]["critic_burn_in"] = 10_000  # longer than the run
    cfg["eval"].update(every=10_000)
    model, venv, eval_env = train.build(cfg)
    obs = torch.as_tensor(np.random.default_rng(0).normal(size=(32, venv.observation_space.shape[0])), dtype=torch.float32)
    mean, log_std, _ = model.policy.actor.get_action_dist_params(obs)
    assert torch.all(mean == 0) and torch.allclose(log_std, torch.full_like(log_std, cfg["policy"]["log_std_init"]))
    venv.close()
    eval_env.close()
    out = train.train(cfg, out=tmp_path / "p", progress=False, run_dir=tmp_path / "run")
    trained = load_policy(out).model
    actor = {k: v for k, v in trained.policy.actor.state_dict().items()}
    assert not torch.any(actor["mu.weight"]) and not torch.any(actor["mu.bias"]), "the actor moved during the burn-in"
    fresh = train.build(cfg)[0]
    critic = [(k, v) for k, v in trained.policy.critic.state_dict().items() if k.endswith("weight")]
    assert any(not torch.equal(v, fresh.policy.critic.state_dict()[k]) for k, v in critic), "the critics trained"


def test_the_protocol_names_the_failure_of_each_lost_episode():
    """run_protocol's per-episode failure is the env's `info["failure"]`: None where the episode survived,
    a name where it was lost, in the report's counts of the no-push losses. A torque residual holding the
    right ankle pitch at its limit keeps the lifted sole on the ground: NaoOneLeg-v3 fails those episodes
    as `lifted_sole_down`."""

    class Ankle:
        env_kwargs, action_dim = {"residual_scale": 0.3}, None

        def act(self, obs):
            a = np.zeros((len(obs), self.action_dim), np.float32)
            a[:, ankle] = 1.0
            return a

    env = gym.make("floatbase/NaoOneLeg-v3")
    ankle = list(env.unwrapped.core.actuated_joint_names).index("RAnklePitch")
    env.close()
    proto = compare.protocols(quick=True)["single"]
    survived, _, _, failure = compare.run_protocol(Ankle(), "floatbase/NaoOneLeg-v3", proto, num_threads=1)
    assert (~survived).any() and all(f is None for f in failure[survived])
    assert set(failure[~survived]) == {"lifted_sole_down"}, "the held ankle keeps the lifted sole down"
    counts = compare.lost_by_failure([compare.outcome_matrix(failure, proto)[0]])
    assert sum(counts.values()) == compare.seed_figures(survived, proto)[1]
    assert compare.describe_failures({"fallen": 2, "lifted_sole_down": 1}) == " (2 fallen, 1 lifted sole down)"
    assert compare.describe_failures({}) == ""


def test_evaluate_puts_a_policy_outside_the_shipped_set_beside_its_law_on_the_same_protocol(tmp_path):
    """compare.evaluate (`compare.py --evaluate DIR`): a policy directory's 50 % impulse and no-push losses
    per seed, and its law's, the same figures compare() reports for them on the same protocol."""
    d = TRAINING / "checkpoints" / "one_leg_target_ppo"
    assert seed_directories(d), "one_leg_target_ppo is shipped"
    (row,) = compare.evaluate([seed_directories(d)[0]], quick=True)
    one = tmp_path / "checkpoints" / "one_leg_target_ppo"  # only that seed, so compare() runs it and its law
    one.mkdir(parents=True)
    (one / "seed0").symlink_to(seed_directories(d)[0])
    report = compare.compare(tmp_path / "checkpoints", tmp_path / "out", quick=True, stances=("single",),
                             suites=("position",), jobs=1)
    law, learned = report["results"]["single"]["analytic_position"], report["results"]["single"]["residual_target"]
    assert row["stance"] == "single" and row["algorithm"] == "PPO"
    assert row["law_impulse_50"] == law["impulse_50_per_seed"][0] and row["impulse_50_per_seed"][0] == learned["impulse_50_per_seed"][0]
    assert row["law_no_push_lost"] == law["no_push_lost"]
    assert row["no_push_lost_by_failure"] == learned["no_push_lost_by_failure"]
    assert sum(row["no_push_lost_by_failure"].values()) == row["no_push_lost"][0]
    # --protocol-seed: the same protocol on other cells (a validation set), what run_protocol gives there.
    (other,) = compare.evaluate([seed_directories(d)[0]], quick=True, protocol_seed=1)
    proto = compare.protocols(quick=True)["single"]
    proto.seed = 1
    assert [c["seed"] for c in proto.cell_draws()] != [c["seed"] for c in compare.protocols(quick=True)["single"].cell_draws()]
    policy = load_policy(seed_directories(d)[0])
    assert other["impulse_50_per_seed"][0] == compare.seed_figures(compare.run_protocol(policy, policy.env_id, proto, 1)[0], proto)[0]


def test_the_comparison_on_other_cells_is_run_protocol_there_and_says_so(tmp_path, capsys):
    """`compare.py --protocol-seed S --out DIR`: the whole comparison on the protocol's other cells (the
    fresh cells' test set), each seed's figures what `run_protocol` gives on those cells, the seed in
    comparison.json and comparison.md; never into training/results, whose cells are the reported ones."""
    d = TRAINING / "checkpoints" / "one_leg_target_ppo"
    one = tmp_path / "checkpoints" / "one_leg_target_ppo"
    one.mkdir(parents=True)
    (one / "seed0").symlink_to(seed_directories(d)[0])
    seed = compare.FRESH_CELLS_SEED
    report = compare.compare(tmp_path / "checkpoints", tmp_path / "fresh", quick=True, stances=("single",),
                             suites=("position",), jobs=1, protocol_seed=seed)
    assert report["protocol"]["single"]["seed"] == seed
    assert json.loads((tmp_path / "fresh" / "comparison.json").read_text())["protocol"]["single"]["seed"] == seed
    assert f"drawn from protocol seed {seed}" in (tmp_path / "fresh" / "comparison.md").read_text()
    assert not (tmp_path / "fresh" / "learning_curves.png").exists()  # the checkpoints' alone: drawn once
    proto = compare.protocols(quick=True, seed=seed)["single"]
    reported = compare.protocols(quick=True)["single"]
    assert not {c["seed"] for c in proto.cell_draws()} & {c["seed"] for c in reported.cell_draws()}
    policy = load_policy(seed_directories(d)[0])
    fresh = compare.seed_figures(compare.run_protocol(policy, policy.env_id, proto, 1)[0], proto)[0]
    assert report["results"]["single"]["residual_target"]["impulse_50_per_seed"] == [fresh]
    # The reported results keep their cells: --protocol-seed without another --out is refused.
    capsys.readouterr()
    with pytest.raises(SystemExit):
        compare.main(["--protocol-seed", str(seed), "--quick"])
    assert "another --out than training/results" in capsys.readouterr().err
    # A seed whose cells' robots would be seeded outside [0, 2**64) is a usage error before any work.
    for bad in (-1, 2**64 - 3):
        with pytest.raises(SystemExit):
            compare.main(["--protocol-seed", str(bad), "--quick", "--out", "/nonexistent/never-written"])
        assert "--protocol-seed must be in [0, 2**64 - 4]" in capsys.readouterr().err


def test_evaluate_with_other_pushes_pushes_that_way_and_refuses_a_bad_one(capsys):
    """`compare.py --evaluate DIR --push-duration S --push-body NAME`: conditions the policies never trained
    on. Every protocol push lasts S on NAME (its episode's deadline moves with S); the figures are what
    `run_protocol` gives on that protocol; the reported record keeps its keys (no `body` for the torso);
    a duration outside (0, 1] s, an unknown body, or either flag without --evaluate is a usage error."""
    proto = compare.protocols(quick=True, duration=0.05, body="Head")["double"]
    pushes = [e for e in proto.episodes() if e["push"] is not None]
    assert pushes and all(e["push"]["body"] == "Head" and e["push"]["duration"] == 0.05 for e in pushes)
    assert all(e["deadline"] == pytest.approx(e["time"] + 0.05 + proto.watch) for e in pushes)
    assert proto.describe()["body"] == "Head" and proto.describe()["duration"] == 0.05
    assert "body" not in compare.protocols(quick=True)["double"].describe()
    assert {e["push"]["body"] for e in compare.protocols(quick=True)["double"].episodes() if e["push"]} == {"torso"}
    with pytest.raises(ValueError, match="push duration must be in"):
        compare.Protocol([1.0], (1.0, 2.0), duration=0.0)
    d = seed_directories(TRAINING / "checkpoints" / "one_leg_target_ppo")[0]
    (row,) = compare.evaluate([d], quick=True, push_duration=0.2, push_body="Head")
    single = compare.protocols(quick=True, duration=0.2, body="Head")["single"]
    policy = load_policy(d)
    assert row["impulse_50_per_seed"][0] == compare.seed_figures(compare.run_protocol(policy, policy.env_id, single, 1)[0], single)[0]
    capsys.readouterr()
    for argv, says in ((["--push-duration", "0.05"], "--push-duration goes with --evaluate"),
                       (["--evaluate", str(d), "--push-duration", "0"], "--push-duration must be in (0, 1] s"),
                       (["--evaluate", str(d), "--push-body", "tail"], "push_bodies: unknown push body 'tail'")):
        with pytest.raises(SystemExit):
            compare.main([*argv, "--quick"])
        assert says in capsys.readouterr().err


def test_an_impulse_grid_continued_to_a_top_keeps_its_episodes_below_and_refuses_a_bad_top(capsys):
    """`compare.py --evaluate DIR --impulse-top N`: each stance's grid continues at its spacing until it
    reaches N (a grid already there is unchanged); the episodes below the old top are the same episodes
    with the same outcomes, so only what the old top censored is new; a top outside (0, 40] N·s, or the
    flag without --evaluate, is refused."""
    quick = compare.protocols(quick=True)
    wide = compare.protocols(quick=True, impulse_top=5.0)
    assert wide["single"].impulses == [0.5, 1.5, 2.5, 3.5, 4.5, 5.5]
    assert wide["double"].impulses == [1.0, 2.5, 4.0, 5.5]
    assert compare.protocols(quick=True, impulse_top=2.0)["single"].impulses == quick["single"].impulses
    full = compare.protocols(impulse_top=5.0)["single"]
    assert full.impulses == [round(0.25 * k, 2) for k in range(1, 21)]
    assert compare.protocols(impulse_top=5.0)["double"] == compare.protocols()["double"]
    old, new = quick["single"], wide["single"]
    kept = [e for e in new.episodes() if e["impulse"] in old.impulses or e["push"] is None]
    assert kept == old.episodes()
    policy = AnalyticPolicy("floatbase/NaoOneLeg-v4")
    a = compare.run_protocol(policy, policy.env_id, old, 1)[0]
    b = compare.run_protocol(policy, policy.env_id, new, 1)[0]
    per_cell_old, per_cell_new = len(old.impulses) + 1, len(new.impulses) + 1
    assert all((a[c * per_cell_old:(c + 1) * per_cell_old] == b[c * per_cell_new:c * per_cell_new + per_cell_old]).all()
               for c in range(old.cells))
    assert b.reshape(old.cells, per_cell_new)[:, per_cell_old:].sum() < b.reshape(old.cells, per_cell_new)[:, 1:per_cell_old].sum()
    for top in (0.0, -1.0, 41.0, float("nan")):
        with pytest.raises(ValueError, match="impulse top must be in"):
            compare.protocols(impulse_top=top)
    d = seed_directories(TRAINING / "checkpoints" / "one_leg_target_ppo")[0]
    capsys.readouterr()
    for argv, says in ((["--impulse-top", "5"], "--impulse-top goes with --evaluate"),
                       (["--evaluate", str(d), "--impulse-top", "0"], "--impulse-top must be in (0, 40] N·s")):
        with pytest.raises(SystemExit):
            compare.main([*argv, "--quick"])
        assert says in capsys.readouterr().err


def test_unseen_conditions_reference_is_the_committed_comparison_and_each_setting_is_shipped(tmp_path, monkeypatch):
    """training/unseen_conditions.py: every shipped setting is in its tables (and nothing else); each
    family's reference rows are the committed comparison's figures (IQM and gain over the law with their
    intervals, and the robots lost with no push); pure RL's gain is over the position law, as the comparison
    reports it; a condition's JSON counts as run only on the protocols and keywords it asks for now."""
    import unseen_conditions as uc

    assert sorted(s for stance in uc.SETTINGS.values() for s in stance) == sorted(train.SHIPPED)
    table = uc.collect(TRAINING / "checkpoints")
    report = json.loads((TRAINING / "results" / "comparison.json").read_text())["results"]
    for family, (_, label) in uc.FAMILIES.items():
        ref = table[family][label]
        for stance, settings in uc.SETTINGS.items():
            for ctrl in settings.values():
                row, got = report[stance][ctrl], ref[stance][ctrl]
                for key in ("iqm", "low", "high"):  # (the intervals too: the table prints them)
                    assert got["iqm"][key] == row["impulse_50"][key], (stance, ctrl, key)
                for key in ("gain", "low", "high"):
                    assert got["gain"][key] == row["gain"][key], (stance, ctrl, key)
                assert got["lost"] == row["no_push_lost"]
    md = uc.markdown(table)
    rows = sum(len(conds) for conds in table.values()) * len(uc.SETTINGS)
    assert md.count("| pure RL, pose + feed-forward PPO, position |") == rows
    # A condition recorded on another grid (0.3 s on the standard grid, as in session 31) or with other
    # env keywords is not done; one recorded as it asks now is (whatever its wall time).
    monkeypatch.setattr(uc, "OUT", tmp_path)
    for name, record in (("duration_0.3s", uc.compare.evaluation_record([], push_duration=0.3, condition="duration_0.3s")),
                         ("low_friction", uc.compare.evaluation_record([], env_kwargs={"friction": [0.5, 0.6]}, condition="low_friction"))):
        (tmp_path / f"{name}.json").write_text(json.dumps(record))
        assert not uc.is_done(name)
        now = uc.record_of(name, [])
        now["evaluate"]["wall_s"] = 1.0
        (tmp_path / f"{name}.json").write_text(json.dumps(now))
        assert uc.is_done(name)


def test_each_unseen_robot_condition_makes_every_shipped_settings_env_and_changes_its_robots():
    """Every robot condition of training/unseen_conditions.py is a valid deployment of every shipped
    setting (its env keywords over the policy's own make the env, as `compare.evaluate` will), and it does
    change the robot: the env's config carries the condition's values, not the training's."""
    import unseen_conditions as uc

    for name, (family, _, kwargs) in uc.CONDITIONS.items():
        if family != "robots":
            assert "env_kwargs" not in kwargs
            continue
        overrides = kwargs["env_kwargs"]
        for stance in uc.SETTINGS.values():
            for setting in stance:
                policy = load_policy(seed_directories(TRAINING / "checkpoints" / setting)[0])
                env = gym.make(policy.env_id, **{**policy.env_kwargs, **overrides})
                shipped = gym.make(policy.env_id, **policy.env_kwargs)
                for key, value in overrides.items():
                    got = env.unwrapped.config[key]
                    assert (list(got) if isinstance(got, tuple) else got) == value, (name, setting, key)
                    assert shipped.unwrapped.config[key] != got, (name, setting, key)
                env.close()
                shipped.close()


def test_evaluate_in_parallel_processes_gives_the_sequential_figures(tmp_path):
    """`compare.py --evaluate DIR --jobs 2`: the seeds and the law run in two processes, with the same
    figures as one after another in this one; the deployment keywords reach the workers (a zero residual
    scale makes every seed its law's figures exactly)."""
    d = tmp_path / "one_leg_torque_ppo"
    d.mkdir()
    for k, seed in enumerate(seed_directories(TRAINING / "checkpoints" / "one_leg_torque_ppo")[:2]):
        (d / f"seed{k}").symlink_to(seed)
    (one,) = compare.evaluate([d], quick=True, jobs=1)
    (two,) = compare.evaluate([d], quick=True, jobs=2)
    assert len(one["impulse_50_per_seed"]) == 2 and one == two
    (zero,) = compare.evaluate([d], quick=True, jobs=2, env_kwargs={"residual_scale": 0.0})
    assert zero["impulse_50_per_seed"] == [zero["law_impulse_50"]] * 2 == [one["law_impulse_50"]] * 2
    assert zero["no_push_lost"] == [zero["law_no_push_lost"]] * 2


def test_evaluate_with_env_kwargs_deploys_a_policy_where_it_did_not_train(capsys, tmp_path):
    """`compare.py --evaluate DIR --env-kwargs JSON`: keywords over the policy's own. With the residual's
    scale set to 0 the policy acts not at all, so its figures are its law's exactly (independent truth:
    a zero residual is the law); its interval figures come with the row; and bad JSON is refused by name."""
    d = seed_directories(TRAINING / "checkpoints" / "one_leg_torque_ppo")[0]
    (row,) = compare.evaluate([d], quick=True, env_kwargs={"residual_scale": 0.0})
    assert row["env_kwargs_override"] == {"residual_scale": 0.0}
    assert row["impulse_50_per_seed"] == [row["law_impulse_50"]] and row["no_push_lost"] == [row["law_no_push_lost"]]
    assert row["gain"]["gain"] == 0.0 and row["iqm"]["iqm"] == row["law_impulse_50"]
    (own,) = compare.evaluate([d], quick=True)
    assert own["env_kwargs_override"] == {} and "residual_scale" not in own["env_kwargs_override"]
    # The law beside it meets the deployment's env: a NaoOneLeg-v4 policy with v3's low lift beside v3's law.
    assert load_policy(d).env_id == "floatbase/NaoOneLeg-v4"
    v3_lift = {"lift_knee": 0.7, "lift_roll": 0.0, "arm_abduction": 0.9}
    (moved,) = compare.evaluate([d], quick=True, env_kwargs=v3_lift)
    proto = compare.protocols(quick=True)["single"]
    v3_law = AnalyticPolicy("floatbase/NaoOneLeg-v3", compare.law_kwargs(load_policy(d).env_kwargs))
    survived = compare.run_protocol(v3_law, "floatbase/NaoOneLeg-v3", proto, num_threads=1)[0]
    assert (moved["law_impulse_50"], moved["law_no_push_lost"]) == compare.seed_figures(survived, proto)
    # --json: the rows as printed, with the protocol they ran on.
    out = tmp_path / "rows.json"
    compare.main(["--evaluate", str(d), "--quick", "--env-kwargs", '{"residual_scale": 0.0}', "--json", str(out)])
    saved = json.loads(out.read_text())
    assert saved["rows"][0]["impulse_50_per_seed"] == row["impulse_50_per_seed"]
    assert saved["evaluate"]["quick"] and saved["evaluate"]["protocol_seed"] == compare.Protocol.seed
    capsys.readouterr()
    for bad, says in (("[1]", "must be a JSON object"), ("{x", "is not JSON"), ("{}", "goes with --evaluate"),
                      ('{"foo": 1}', "unexpected keyword argument 'foo'"), ('{"residual_scale": -1}', "residual_scale must be >= 0"),
                      ('{"push_impulse": [1, 2]}', "push_impulse would change nothing")):
        argv = ["--env-kwargs", bad] if bad == "{}" else ["--evaluate", str(d), "--quick", "--env-kwargs", bad]
        with pytest.raises(SystemExit):
            compare.main(argv)
        assert says in capsys.readouterr().err
    # A directory without a policy is a usage error too, before anything runs.
    with pytest.raises(SystemExit):
        compare.main(["--evaluate", str(tmp_path / "nothing"), "--quick"])
    assert "holds no policy" in capsys.readouterr().err
    for flag, value, says in (("--timesteps", "0", "--timesteps must be a positive step count"), ("--seed", "-1", "--seed must be >= 0")):
        with pytest.raises(SystemExit):
            train.main([str(TRAINING / "configs" / "balance_torque_ppo.toml"), flag, value])
        assert says in capsys.readouterr().err


def test_evaluate_puts_each_shipped_policy_beside_its_own_base():
    """The law `evaluate` puts beside a policy is its env with residual 0: every keyword of a shipped
    setting that shapes the base (drive, base, residual, stepping, the pose's feed-forward) is kept; only
    the training pushes, the residual's scale and the phases the policy acts in (one_leg_target_ppo's
    `residual_phases`) are dropped."""
    training_only = {"push_impulse", "push_interval", "residual_scale", "residual_phases"}
    assert any("residual_phases" in train.load_config(TRAINING / "configs" / f"{n}.toml")["env_kwargs"] for n in train.SHIPPED)
    for name in train.SHIPPED:
        kwargs = train.load_config(TRAINING / "configs" / f"{name}.toml")["env_kwargs"]
        assert compare.law_kwargs(kwargs) == {k: v for k, v in kwargs.items() if k not in training_only}, name
    # A probe's keywords of the policy's pushes and phases are not its base's either.
    probe = train.load_config(TRAINING / "configs" / "one_leg_target_balance_only_ppo.toml")["env_kwargs"]
    assert compare.law_kwargs(probe) == {"drive": "position", "base": "qr", "residual": "target"}


def test_a_periodic_checkpoint_exports_as_a_policy_that_acts_as_the_model_saved_there(tmp_path):
    """train.export_checkpoint: a run's checkpoint part of the way through its budget becomes a policy
    directory whose act() is that checkpoint's model on observations normalised with the statistics saved
    beside it; `train.py --export-checkpoint` refuses a run trained with another config."""
    import pickle
    import subprocess

    from stable_baselines3 import PPO

    cfg = small(total_timesteps=8192, checkpoint_every=4096, eval={"every": 4096, "episodes": 2})
    run_dir = tmp_path / "run"
    train.train(cfg, out=tmp_path / "final", progress=False, run_dir=run_dir)
    zips = sorted((run_dir / "checkpoints").glob(f"{cfg['name']}_*_steps.zip"))
    steps = min(int(z.stem.rsplit("_", 2)[-2]) for z in zips)
    out = train.export_checkpoint(run_dir, steps, tmp_path / "early")
    policy = load_policy(out)
    assert policy.info["exported_from"] == {"run": str(run_dir), "steps": steps}
    assert policy.info["total_timesteps"] <= steps < 8192 and policy.env_kwargs == cfg["env_kwargs"]
    model = PPO.load(str(run_dir / "checkpoints" / f"{cfg['name']}_{steps}_steps.zip"), device="cpu")
    with open(run_dir / "checkpoints" / f"{cfg['name']}_vecnormalize_{steps}_steps.pkl", "rb") as f:
        norm = pickle.load(f)
    env = gym.make(policy.env_id, **policy.env_kwargs)
    obs = np.stack([env.reset(seed=s)[0] for s in range(3)])
    manual = np.clip((obs - norm.obs_rms.mean) / np.sqrt(norm.obs_rms.var + norm.epsilon), -norm.clip_obs, norm.clip_obs)
    expect, _ = model.predict(manual.astype(np.float32), deterministic=True)
    assert policy.act(obs).tobytes() == expect.tobytes()
    final = load_policy(tmp_path / "final")
    assert not np.array_equal(final.act(obs), policy.act(obs)), "the checkpoint is not the final policy"
    with pytest.raises(ValueError, match="no checkpoint at 123 steps"):
        train.export_checkpoint(run_dir, 123, tmp_path / "none")
    # The command line: a run trained with another config (another seed) is refused.
    cli = [sys.executable, str(TRAINING / "train.py"), str(TRAINING / "configs" / f"{cfg['name']}.toml"),
           "--export-checkpoint", str(run_dir), str(steps), "--out", str(tmp_path / "cli")]
    bad = subprocess.run(cli, capture_output=True, text=True, timeout=300)
    assert bad.returncode == 2 and "trained with another config" in bad.stderr


def test_a_snapshot_on_the_way_is_the_run_of_that_budget_bit_for_bit(tmp_path):
    """`snapshots = [n]` exports the policy where a run of budget n ends: the same weights, normalisation
    and training curve as that run, its config that run's; the longer run goes on as it would without it."""
    import torch

    short = train.train(small(total_timesteps=3000), out=tmp_path / "short", progress=False, run_dir=tmp_path / "r1")
    long = train.train(small(total_timesteps=6144, snapshots=[3000]), out=tmp_path / "long", progress=False,
                       run_dir=tmp_path / "r2")
    plain = train.train(small(total_timesteps=6144), out=tmp_path / "plain", progress=False, run_dir=tmp_path / "r3")
    snap = long / "at_3000"

    def weights(d):
        return {k: v.clone() for k, v in load_policy(d).model.policy.state_dict().items()}

    a, b = weights(short), weights(snap)
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)
    assert (short / "normalization.json").read_text() == (snap / "normalization.json").read_text()
    ms, mn = (json.loads((d / "policy.json").read_text()) for d in (short, snap))
    assert mn["config"] == ms["config"] and mn["total_timesteps"] == ms["total_timesteps"] == 3072
    assert mn["snapshot_of"] == 6144 and "snapshot_of" not in ms
    assert mn["training_curve"] == ms["training_curve"] and len(ms["training_curve"]) == 3

    def scores(rows):
        return [{k: v for k, v in e.items() if k != "wall_time"} for e in rows]

    assert scores(mn["evaluations"]) == scores([e for e in ms["evaluations"] if e["timesteps"] <= 3000])
    a, b = weights(long), weights(plain)  # the snapshot changes nothing in the run it is taken from
    assert all(torch.equal(a[k], b[k]) for k in a)
    with pytest.raises(ValueError, match="snapshots must be"):
        train.check_config(small(snapshots=[4096]))


def test_each_seed_trains_in_its_own_run_directory_and_a_busy_one_is_refused(tmp_path, monkeypatch):
    """train.py's default run directory is per seed (two seeds run at once would otherwise delete each
    other's checkpoints and read each other's logs), each policy's curve is its own run's even when a newer
    run lies in the same directory, and a run directory in use refuses a second run."""
    import os

    monkeypatch.setattr(train, "RUNS", tmp_path / "runs")
    cfg = small(total_timesteps=2048, checkpoint_every=1024)
    p0 = train.train(cfg, out=tmp_path / "p0", seed=0, progress=False)
    d0, d1 = tmp_path / "runs" / cfg["name"] / "seed0", tmp_path / "runs" / cfg["name"] / "seed1"
    assert (d0 / "finished.json").is_file() and list((d0 / "checkpoints").glob("*.zip"))
    # A newer TensorBoard run of another seed beside seed 1's own (what two runs in one directory left).
    (d1 / "tb").mkdir(parents=True)
    import shutil

    (newest,) = (d0 / "tb").glob("run_*")
    shutil.copytree(newest, d1 / "tb" / "run_9")
    future = __import__("time").time() + 3600
    os.utime(d1 / "tb" / "run_9", (future, future))
    p1 = train.train(cfg, out=tmp_path / "p1", seed=1, progress=False)
    assert (d0 / "finished.json").is_file() and list((d0 / "checkpoints").glob("*.zip")), "seed 1 left seed 0's run alone"
    c0, c1 = (json.loads((p / "policy.json").read_text())["training_curve"] for p in (p0, p1))
    assert c0 and c1 and c0 != c1
    assert c1 == train.training_curve(d1, d1 / "tb" / "run_10")
    import fcntl

    with open(d0 / ".lock", "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        with pytest.raises(RuntimeError, match="in use by another training run"):
            train.train(cfg, out=tmp_path / "p2", seed=0, progress=False)


def test_lift_clearance_sees_a_sole_corner_kept_down_and_the_laws_clean_lift():
    """training/lift_clearance.py (the figure of docs/training.md): on the standing robot the lifted
    sole's lowest box corner is on the ground; the law lifts it clear (mm up by the lift's end, never
    down late in the lift); a policy holding the right ankle pitch at its residual's limit through the
    lift (its phase input) keeps a corner on the ground there, which `NaoOneLeg-v2` lets through (to fail
    when the balance begins) and `-v3` ends half-way through the lift."""
    import warnings

    import floatbase as fb
    import lift_clearance as lc

    m = fb.Model.nao()
    g = next(i for i, x in enumerate(m.geometries) if x["name"] == "r_sole")
    sim = fb.Sim(m)
    sim.reset()  # standing at rest, the lowest points on the ground
    assert abs(lc.lowest_corner(m, np.asarray(sim.q), g, np.asarray(m.geometries[g]["size"]))) < 1e-3

    class AnkleHeld:
        def __init__(self, env_id):
            self.env_id, self.env_kwargs = env_id, {"residual_scale": 0.3}
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)
                env = gym.make(env_id, **self.env_kwargs).unwrapped
            self.lift = env.observation_names.index("phase_lift")
            self.ankle = list(env.core.actuated_joint_names).index("RAnklePitch")
            self.action_dim = env.action_space.shape[0]

        def act(self, obs):
            a = np.zeros(self.action_dim, np.float32)
            a[self.ankle] = float(obs[self.lift] == 1.0)
            return a

    law = lc.trace(AnalyticPolicy("floatbase/NaoOneLeg-v3", {}), cells=1)[0]
    t, h = np.asarray(law["time"]), np.asarray(law["height"])
    late = (t >= 3.9 - 1e-9) & (t <= 4.0 + 1e-9)  # the lift's last 0.1 s
    assert law["end"] == "ran" and late.sum() >= 10 and not lc.down_late_in_lift(law)
    assert (h[late] >= lc.DOWN).all() and h[np.argmin(abs(t - 4.0))] > 5e-3, h[late]  # clear, mm up at the lift's end
    held2 = lc.trace(AnkleHeld("floatbase/NaoOneLeg-v2"), cells=1)[0]
    # v2 lets the lift through; this robot raises the corner too late and the balance's check ends it at
    # 4.01 s, as it did the comparison's lost robots.
    assert lc.down_late_in_lift(held2) and held2["end"] == "lifted sole down in balance at 4.01 s"
    held3 = lc.trace(AnkleHeld("floatbase/NaoOneLeg-v3"), cells=1)[0]
    assert held3["end"] == "lifted sole down in lift at 3.25 s"


def test_lift_clearance_adds_each_law_its_policies_ride_on_once(tmp_path):
    """`lift_clearance.py --law` with policies on the torque law, on the position law and over the pose:
    each distinct law once (two torque policies share one), labelled by its drive, pure RL's start as the
    pose's zero action; each law's episodes are the law's own (the analytic law of the torque residual
    reproduces a trace of AnalyticPolicy with the law's kwargs)."""
    import lift_clearance as lc

    ck = TRAINING / "checkpoints"
    dirs = [ck / "one_leg_torque_ppo" / "seed0", ck / "one_leg_torque_ppo" / "seed1",
            ck / "one_leg_target_ppo" / "seed0", ck / "one_leg_pose_ff_ppo" / "seed0"]
    lc.main([*map(str, dirs), "--law", "--cells", "1", "--json", str(tmp_path / "lift.json")])
    rows = {r["controller"]: r for r in json.loads((tmp_path / "lift.json").read_text())}
    env = "NaoOneLeg-v4"
    laws = [f"analytic law ({env}, torque drives)", f"analytic law ({env}, position drives)",
            f"the pose, zero action ({env}, position drives)"]
    assert list(rows)[4:] == laws, list(rows)
    assert all(rows[n]["episodes"] == 1 for n in rows)
    torque = load_policy(dirs[0])
    own = lc.summarize("law", lc.trace(AnalyticPolicy(torque.env_id, compare.law_kwargs(torque.env_kwargs)), cells=1))
    assert own["median_height_mm"] == rows[laws[0]]["median_height_mm"] and own["ends"] == rows[laws[0]]["ends"]


def test_the_exploration_probe_sees_the_initial_noise_fail_the_lift_and_the_target_residuals_own_keep_it():
    """training/exploration_probe.py (the rule behind the one-foot target residual's initial action std:
    0.05 on NaoOneLeg-v3; on -v4 it allows 0.1, and 0.05 won a pre-set comparison there): the target
    residual's law on -v3 with zero noise completes its episodes; with PPO's usual initial std 0.37 every
    episode fails in the lift (the lifted sole down or a fall), with -v3's 0.05 none does. On its own -v4,
    whose lift raises the sole 5.7 cm, the same 0.37 leaves the first episodes standing, and the rule's 0.1
    and the config's own std (exp(log_std_init), 0.05) complete them. The recipe acting in every phase
    (one_leg_target_all_phases_ppo, whose std the shipped one_leg_target_ppo keeps): its noise reaches the
    lift. A bad std or episode count is a ValueError naming it."""
    import math

    import exploration_probe as ep

    cfg = train.load_config(TRAINING / "configs" / "one_leg_target_all_phases_ppo.toml")
    shipped = train.load_config(TRAINING / "configs" / "one_leg_target_ppo.toml")
    assert shipped["policy"] == cfg["policy"] and shipped["env_kwargs"] == dict(cfg["env_kwargs"], residual_phases=["balance"])
    assert cfg["env_id"] == "floatbase/NaoOneLeg-v4" and math.isclose(math.exp(cfg["policy"]["log_std_init"]), 0.05, rel_tol=0.01)
    v3 = train.on_env_version(cfg, "floatbase/NaoOneLeg-v3")  # `--env-id`
    assert ep.probe(v3, 0.0, episodes=2)["completed"] == 2
    noisy = ep.probe(v3, 0.37, episodes=2)
    assert noisy["completed"] == 0 and all(k.endswith(" in lift") for k in noisy["ends"]), noisy
    assert ep.probe(v3, 0.05, episodes=2)["completed"] == 2
    with pytest.raises(ValueError, match="std"):
        ep.probe(cfg, -0.1)
    with pytest.raises(ValueError, match="episodes"):
        ep.probe(cfg, 0.1, episodes=0)
    # On -v4 (12 of 16 episodes complete at 0.37 from seed 1000, 32 of 32 at 0.1; the first four all do).
    assert ep.probe(cfg, 0.37, episodes=4)["completed"] == 4
    assert ep.probe(cfg, 0.1, episodes=4)["completed"] == 4
    assert ep.probe(cfg, math.exp(cfg["policy"]["log_std_init"]), episodes=4)["completed"] == 4
    with pytest.raises(ValueError, match="is not a version of one_leg_target_all_phases_ppo's env"):
        train.on_env_version(cfg, "floatbase/NaoBalance-v3")


def test_the_exploration_probe_runs_a_trained_policy_beside_its_law_on_its_own_env(capsys):
    """`probe(..., policy=)`: a policy acting zero is its law exactly (the same ends and returns, bit for
    bit), a shipped policy acts (its returns are its own); `--policy` prints both on the policy's env,
    and refuses a config beside it or `--env-id`."""
    import exploration_probe as ep

    pol = load_policy(TRAINING / "checkpoints" / "one_leg_torque_ppo" / "seed0")
    cfg = {"env_id": pol.env_id, "env_kwargs": pol.env_kwargs}
    shape = gym.make(pol.env_id, **pol.env_kwargs).action_space.shape

    class Zero:
        def act(self, obs):
            return np.zeros(shape, np.float32)

    law = ep.probe(cfg, 0.0, episodes=2, pushes=True)
    assert ep.probe(cfg, 0.0, episodes=2, pushes=True, policy=Zero()) == law
    own = ep.probe(cfg, 0.0, episodes=2, pushes=True, policy=pol)
    assert own["mean_return"] != law["mean_return"] and own["episodes"] == 2
    ep.main(["--policy", str(TRAINING / "checkpoints" / "one_leg_torque_ppo" / "seed0"), "--episodes", "1"])
    out = capsys.readouterr().out
    assert f"[probe] its law on {pol.env_id}" in out and f"one_leg_torque_ppo/seed0 on {pol.env_id}" in out
    for bad in (["training/configs/one_leg_target_ppo.toml", "--policy", "x"], [],
                ["--policy", "x", "--env-id", "floatbase/NaoOneLeg-v4"]):
        with pytest.raises(SystemExit):
            ep.main(bad)


def test_the_exploration_probe_under_training_pushes_ends_the_balance_pushes_setting_in_the_balance():
    """`exploration_probe.probe(..., pushes=True)` keeps the config's random training pushes: the law of
    one_leg_target_balance_pushes_ppo (pushes in the one-foot balance only) ends no episode before the
    balance, while the shipped setting's pushes fell it in the shift or the lift on the same seeds."""
    import exploration_probe as ep

    held = train.load_config(TRAINING / "configs" / "one_leg_target_balance_pushes_ppo.toml")
    assert held["env_id"] == "floatbase/NaoOneLeg-v3", "the probe stays on the version it ran on"
    base = train.on_env_version(train.load_config(TRAINING / "configs" / "one_leg_target_all_phases_ppo.toml"), held["env_id"])
    assert held["env_kwargs"]["push_phases"] == ["balance"]
    assert {k: v for k, v in held["env_kwargs"].items() if k != "push_phases"} == base["env_kwargs"]
    # No push, the law completes the task on these seeds; with the balance's pushes some end there, none
    # before; with the shipped setting's pushes some end in the shift or the lift.
    assert ep.probe(held, 0.0, episodes=4, seed=1000)["completed"] == 4
    kept = ep.probe(held, 0.0, episodes=4, seed=1000, pushes=True)
    assert kept["completed"] < 4
    assert all(k == "completed" or k.endswith(" in balance") for k in kept["ends"]), kept
    early = ep.probe(base, 0.0, episodes=4, seed=1000, pushes=True)
    assert any(k.endswith((" in lift", " in shift")) for k in early["ends"]), early


#: The shipped settings trained before the pin, with torch 2.15.0 (training/constraints.txt says so).
TRAINED_WITH_TORCH_2_15 = {"balance_target_ppo"}


def test_each_shipped_setting_records_the_training_stack_it_was_trained_with():
    """Every shipped seed (and snapshot) records its torch and Stable-Baselines3 releases in policy.json;
    one release per setting; the settings trained before the pin are the ones constraints.txt names, the
    rest at the pinned torch."""
    pins = dict(line.split("#", 1)[0].strip().split("==") for line in (TRAINING / "constraints.txt").read_text().splitlines()
                if line.split("#", 1)[0].strip())
    text = (TRAINING / "constraints.txt").read_text()
    for name in train.SHIPPED:
        torches = {json.loads(f.read_text())["versions"]["torch"].split("+")[0]
                   for f in (TRAINING / "checkpoints" / name).glob("seed*/**/policy.json")}
        assert len(torches) == 1, (name, torches)
        (torch,) = torches
        if name in TRAINED_WITH_TORCH_2_15:
            assert torch == "2.15.0" and name in text, name
        else:
            assert torch == pins["torch"], (name, torch)


def test_the_set_up_installed_the_pinned_training_stack():
    """scripts/setup.sh installs with `-c training/constraints.txt`: the training stack is at the releases
    pinned there (another torch release trains other weights from the same seed), and train.py records
    each of them in policy.json's `versions`."""
    from importlib.metadata import version

    pins = {}
    for line in (TRAINING / "constraints.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, pinned = line.split("==")
            pins[name] = pinned
    assert {"torch", "stable-baselines3", "numpy"} <= set(pins)
    for name, pinned in pins.items():
        assert version(name).split("+")[0] == pinned, f"{name} {version(name)} installed, {pinned} pinned"
    recorded = train.versions()
    assert recorded["torch"].split("+")[0] == pins["torch"] and recorded["numpy"] == pins["numpy"]
    assert recorded["stable_baselines3"] == pins["stable-baselines3"] and recorded["gymnasium"] == pins["gymnasium"]
