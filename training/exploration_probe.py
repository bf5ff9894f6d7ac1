"""Does a residual's initial exploration noise leave its law able to do the task? The law of a config's env
with Gaussian actions (each entry N(0, std²), clipped to the action space, as PPO samples them at the
start of training, before it has learned anything), no push, over a few seeded episodes: how many run to
the end, and how the others ended (`info["failure"]`, the phase). With `--pushes`, under the config's own
random training pushes: where the training episodes of the law end. With `--policy DIR`, a trained
policy's deterministic actions (plus the noise of `--stds`, default 0) on its own env instead of the law's
zero action: whether it does better than its law at what it was trained on (`--pushes`), and the mean
return of its episodes beside the law's.

    python training/exploration_probe.py training/configs/one_leg_target_ppo.toml
    python training/exploration_probe.py training/configs/one_leg_target_ppo.toml --stds 0 --pushes --episodes 32
    python training/exploration_probe.py training/configs/one_leg_target_ppo.toml --env-id floatbase/NaoOneLeg-v4
    python training/exploration_probe.py --policy training/staging/one_leg_cog_ppo --pushes --episodes 32

A residual policy starts at the law (its mean action is zero), but its first rollouts are the law plus this
noise. If the noise alone fails the task, every early episode ends where it does, and what comes after is
never seen by the learner: on `NaoOneLeg-v3` the target residual at PPO's usual std 0.37 completed no
episode, and three of its first four seeds learned to fail the lift (docs/training.md). The default stds
are PPO's 0.37 (`log_std_init = -1`), 0.2, 0.1, 0.05 and the config's own. The same holds for pushes:
where the law under the training pushes ends most episodes is where the learner spends them (why
`push_phases` exists; training/configs/one_leg_target_balance_pushes_ppo.toml).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))


def probe(cfg: dict[str, Any], std: float, episodes: int = 16, seed: int = 1000, pushes: bool = False,
          policy=None) -> dict[str, Any]:
    """The config's env with the zero-mean noise of `std` on its actions, `episodes` episodes (reset seeds
    `seed`, `seed + 1`, ...; the noise seeded per episode), no push or (`pushes`) the config's random
    training pushes: completed episodes, the ends and the mean return. `policy` (a `load_policy` policy of
    this env): its deterministic action plus the noise instead of the zero action."""
    import gymnasium as gym

    import compare
    import floatbase  # noqa: F401  (registers the envs)

    if not (std >= 0.0 and math.isfinite(std)):
        raise ValueError(f"std must be finite and >= 0, got {std!r}")
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes!r}")
    kwargs = dict(cfg["env_kwargs"]) if pushes else compare.without_training_pushes(cfg["env_kwargs"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        env = gym.make(cfg["env_id"], **kwargs)
    lo, hi = env.action_space.low, env.action_space.high
    ends: dict[str, int] = {}
    times, returns = [], []
    for ep in range(episodes):
        rng = np.random.default_rng([seed, ep])
        obs, _ = env.reset(seed=seed + ep, options=None if pushes else {"pushes": []})
        total = 0.0
        while True:
            mean = 0.0 if policy is None else policy.act(obs)
            a = np.clip(mean + rng.normal(0.0, std, env.action_space.shape), lo, hi).astype(np.float32)
            obs, reward, term, trunc, info = env.step(a)
            total += float(reward)
            if term or trunc:
                key = f"{info['failure']} in {info['phase']}" if term else "completed"
                ends[key] = ends.get(key, 0) + 1
                times.append(float(info["time"]))
                returns.append(total)
                break
    env.close()
    return {"std": std, "pushes": pushes, "episodes": episodes, "completed": ends.get("completed", 0), "ends": ends,
            "mean_end_time_s": round(float(np.mean(times)), 2), "mean_return": round(float(np.mean(returns)), 1)}


def main(argv=None) -> None:
    import train

    from policies import load_policy, seed_directories

    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("config", nargs="?", help="a config file (training/configs/*.toml); not with --policy")
    p.add_argument("--policy", default=None,
                   help="a trained policy's directory (or a setting's, its seed<k>/ each): its actions on its own env, "
                        "its law's beside it (--stds default 0)")
    p.add_argument("--stds", default=None, help="comma-separated action stds (default 0.37,0.2,0.1,0.05 and the config's)")
    p.add_argument("--episodes", type=int, default=16, help="episodes per std (default 16)")
    p.add_argument("--seed", type=int, default=1000, help="first reset seed (default 1000)")
    p.add_argument("--pushes", action="store_true", help="under the config's random training pushes (default: no push)")
    p.add_argument("--env-id", default=None,
                   help="on this version of the config's env (e.g. floatbase/NaoOneLeg-v4 for a -v3 config)")
    a = p.parse_args(argv)
    if (a.config is None) == (a.policy is None):
        p.error("give a config or --policy, not both")
    if a.policy is not None and a.env_id is not None:
        p.error("--env-id is a config's option: a policy runs on the env it was trained on")
    try:
        if a.policy is not None:
            dirs = seed_directories(a.policy)
            if not dirs:
                raise ValueError(f"no policy in {a.policy!r}")
            stds = [float(s) for s in a.stds.split(",")] if a.stds else [0.0]
            laws: dict[str, dict[str, Any]] = {}  # the law once per env and std (a setting's seeds share it)
            for d in dirs:
                pol = load_policy(d)
                cfg = {"env_id": pol.env_id, "env_kwargs": pol.env_kwargs}
                for s in stds:
                    key = json.dumps([cfg, s], sort_keys=True)
                    fresh = key not in laws
                    if fresh:
                        laws[key] = probe(cfg, s, a.episodes, a.seed, a.pushes)
                    own = probe(cfg, s, a.episodes, a.seed, a.pushes, pol)
                    pushed = ", training pushes" if a.pushes else ""
                    for who, r in ([("its law", laws[key])] if fresh else []) + [(str(d), own)]:
                        print(f"[probe] {who} on {pol.env_id}{pushed}, std {s:g}: completed {r['completed']} of "
                              f"{r['episodes']}, mean return {r['mean_return']}, ends {r['ends']}", flush=True)
            return
        cfg = train.load_config(a.config)
        if a.env_id is not None:
            cfg = train.on_env_version(cfg, a.env_id)
        train.check_config(cfg)
        own = round(math.exp(float(cfg.get("policy", {}).get("log_std_init", 0.0))), 4)
        stds = [float(s) for s in a.stds.split(",")] if a.stds else sorted({0.37, 0.2, 0.1, 0.05, own}, reverse=True)
        for s in stds:
            r = probe(cfg, s, a.episodes, a.seed, a.pushes)
            mark = "  (the config's)" if abs(s - own) < 1e-4 else ""
            pushed = ", training pushes" if a.pushes else ""
            print(f"[probe] {cfg['name']} on {cfg['env_id']}{pushed}, std {s:g}{mark}: completed {r['completed']} of "
                  f"{r['episodes']}, ends {r['ends']}, mean end {r['mean_end_time_s']} s", flush=True)
    except ValueError as e:
        p.error(str(e))


if __name__ == "__main__":
    main()
