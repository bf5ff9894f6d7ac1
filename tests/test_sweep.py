"""training/sweep.py: configs x seeds as Ray Tune trials, end to end on a tiny local sweep, resumable."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

import ray  # noqa: F401,E402  (the sweep extra: the set-up installs it; missing is an error, not a skip)
import stable_baselines3  # noqa: F401,E402
TRAINING = Path(__file__).resolve().parents[1] / "training"
sys.path.insert(0, str(TRAINING))

import sweep  # noqa: E402
from policies import load_policy  # noqa: E402


def test_seed_lists():
    assert sweep.parse_seeds("0-4") == [0, 1, 2, 3, 4]
    assert sweep.parse_seeds("0-2,9") == [0, 1, 2, 9]
    for bad in ("", "a", "3-1", "1,1", "-2"):
        with pytest.raises(ValueError, match="seeds"):
            sweep.parse_seeds(bad)


def test_a_tiny_local_sweep_end_to_end_and_resumed(tmp_path):
    out, runs = tmp_path / "checkpoints", tmp_path / "runs"
    trials = sweep.sweep(["balance_torque_ppo"], [0, 1], out=out, timesteps=4096, cpus=2, runs_dir=runs)
    assert [(t["seed"], t["finished"], t["ran"]) for t in trials] == [(0, False, True), (1, False, True)]
    weights = []
    for seed in (0, 1):
        d = out / "balance_torque_ppo" / f"seed{seed}"
        policy = load_policy(d)  # where load_policy finds it
        info = json.loads((d / "policy.json").read_text())
        assert info["seed"] == seed and info["total_timesteps"] >= 4096 and info["evaluations"]
        assert (runs / "balance_torque_ppo" / f"seed{seed}" / "tb").is_dir()
        weights.append((d / "model.zip").read_bytes())
        assert policy.env_id == "floatbase/NaoBalance-v2"
    assert weights[0] != weights[1]  # two seeds, two policies
    stamps = {p: p.stat().st_mtime_ns for p in out.rglob("policy.json")}
    # Resumed: nothing left to run, nothing rewritten; a larger budget would run them again.
    again = sweep.sweep(["balance_torque_ppo"], [0, 1], out=out, timesteps=4096, runs_dir=runs)
    assert all(t["finished"] and not t["ran"] for t in again)
    assert stamps == {p: p.stat().st_mtime_ns for p in out.rglob("policy.json")}
    assert not any(t["finished"] for t in sweep.plan(["balance_torque_ppo"], [0, 1], out, timesteps=10**6))
    # The status: both seeds finished, their own wall times; a third seed counted at their mean.
    walls = [json.loads((out / "balance_torque_ppo" / f"seed{k}" / "policy.json").read_text())["wall_time_s"] for k in (0, 1)]
    st = sweep.status(sweep.plan(["balance_torque_ppo"], [0, 1, 2], out, timesteps=4096), cpus=2)
    row = st["settings"]["balance_torque_ppo"]
    assert row["finished"] == [0, 1] and row["wall_s"] == walls and st["left"] == 1
    assert abs(st["from_scratch_wall_h"] - 3 * sum(walls) / 2 / 3600 / 2) < 1e-9


def test_a_sweep_on_another_version_of_the_configs_env(tmp_path):
    """--env-id: the settings trained on another version of their configs' env (a retrain before the
    configs move to it); a policy of another version in the output is not a finished trial of this one."""
    import train

    config_id = train.load_config(TRAINING / "configs" / "one_leg_torque_ppo.toml")["env_id"]
    other = "floatbase/NaoOneLeg-v2" if config_id.endswith("-v3") else "floatbase/NaoOneLeg-v3"
    with pytest.raises(ValueError, match="is not a version of one_leg_torque_ppo's env"):
        sweep.plan(["one_leg_torque_ppo"], [0], tmp_path, env_id="floatbase/NaoBalance-v2")
    out, runs = tmp_path / "checkpoints", tmp_path / "runs"
    (trial,) = sweep.sweep(["one_leg_torque_ppo"], [0], out=out, timesteps=2048, cpus=1, runs_dir=runs, env_id=other)
    assert trial["env_id"] == other and trial["ran"]
    d = out / "one_leg_torque_ppo" / "seed0"
    info = json.loads((d / "policy.json").read_text())
    assert load_policy(d).env_id == other and info["config"]["env_id"] == other
    assert {k: v for k, v in info["config"].items() if k not in ("env_id", "seed", "total_timesteps")} == {
        k: v for k, v in train.load_config(TRAINING / "configs" / "one_leg_torque_ppo.toml").items()
        if k not in ("env_id", "seed", "total_timesteps")}, "the config as it is, but for the env id"
    assert sweep.plan(["one_leg_torque_ppo"], [0], out, timesteps=2048, env_id=other)[0]["finished"]
    assert not sweep.plan(["one_leg_torque_ppo"], [0], out, timesteps=2048)[0]["finished"], "another version's policy"


def test_the_command_line_rejects_bad_arguments(capsys):
    with pytest.raises(SystemExit):
        sweep.main([])
    with pytest.raises(SystemExit):
        sweep.main(["balance_torque_ppo", "--seeds", "x"])
    assert "seeds must be" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        sweep.main(["no_such_config", "--seeds", "0"])
    assert "does not exist" in capsys.readouterr().err
