"""The analytic controller against the residual policies and pure RL, on a fixed, seeded push protocol.

    python training/compare.py              # the shipped checkpoints (training/checkpoints/), a few minutes
    python training/compare.py --retrain    # first train every shipped policy from scratch (train.py --shipped)
    python training/compare.py --quick      # a coarser protocol (CI-sized)

For each stance (double support: `floatbase/NaoBalance-v0`; one foot: `floatbase/NaoOneLeg-v0`, pushes
during the one-foot balance) and each controller (the analytic QR balance law alone; the residual
policies, torque and COG mode; the pure-RL policy trained with the same number of steps), every episode
gets one horizontal torso impulse through the env's scripted-push option (`reset(options={"pushes":
...})`): each magnitude of the protocol x 8 directions x the push times x the repeats. An episode
survives if it is not terminated before `push time + watch` s. The seed of an episode depends on its
direction, push time and repeat only, so every controller and every magnitude meets the same randomized
robots and sensor noise (common random numbers).

Writes to `--out` (default `training/results/`): `comparison.json` (every number), `comparison.md` (the
table: success rate per impulse, the impulse survived 50 % of the time, mean return, torque effort),
`survival.png` (survival against impulse) and `learning_curves.png` (from the checkpoints' evaluations).
These depend on the checkpoints and the protocol only, so rerunning on the shipped checkpoints leaves
them as they are (and `git status` clean). What depends on the run (wall times, the machine, versions)
goes to `run.json` beside them, which git ignores.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from policies import AnalyticPolicy, load_policy  # noqa: E402

STANCES = {
    # stance: (env id, checkpoint prefix, label)
    "double": ("floatbase/NaoBalance-v0", "balance", "double support"),
    "single": ("floatbase/NaoOneLeg-v0", "one_leg", "one foot (left)"),
}
CONTROLLERS = ("analytic", "residual_torque", "residual_cog", "pure_rl")
CHECKPOINT = {"residual_torque": "{}_torque_ppo", "residual_cog": "{}_cog_ppo", "pure_rl": "{}_pure_ppo"}
LABELS = {"analytic": "analytic QR balance law", "residual_torque": "residual (torque) PPO",
          "residual_cog": "residual (COG) PPO", "pure_rl": "pure RL PPO"}


@dataclass
class Protocol:
    """The push protocol of one stance: magnitudes (N·s) x directions x push times (s) x repeats."""

    impulses: list[float]
    push_times: list[float]
    directions: int = 8
    repeats: int = 2
    duration: float = 0.1
    watch: float = 1.5
    seed: int = 20_261_214

    def episodes(self) -> list[dict[str, Any]]:
        out = []
        for r in range(self.repeats):
            for ti, t in enumerate(self.push_times):
                for d in range(self.directions):
                    angle = 2 * np.pi * d / self.directions
                    seed = self.seed + 1000 * r + 100 * ti + d
                    for j in self.impulses:
                        out.append({"impulse": j, "direction": d, "time": t, "repeat": r, "seed": seed,
                                    "push": {"time": t, "body": "torso", "duration": self.duration,
                                             "impulse": [j * np.cos(angle), j * np.sin(angle), 0.0]}})
        return out

    def max_episode_steps(self, control_hz: float) -> int:
        return int(round((max(self.push_times) + self.duration + self.watch) * control_hz))


def protocols(quick: bool = False) -> dict[str, Protocol]:
    if quick:
        return {"double": Protocol([1.0, 2.5, 4.0], [1.0], directions=4, repeats=1),
                "single": Protocol([0.5, 1.5, 2.5], [5.0], directions=4, repeats=1)}
    # Double support: 1 s and 2 s into standing. One foot: the single support starts at 4 s
    # (0.5 s pause, 2 s COG shift, 1.5 s lift); pushes 1 s and 2 s into it.
    return {"double": Protocol([round(0.5 * k, 2) for k in range(1, 11)], [1.0, 2.0]),
            "single": Protocol([round(0.25 * k, 2) for k in range(1, 13)], [5.0, 6.0])}


@dataclass
class Result:
    controller: str
    stance: str
    survived: np.ndarray  # per episode
    returns: np.ndarray
    effort: np.ndarray  # mean (tau / limit)^2 over joints and simulator steps
    episodes: list[dict] = field(repr=False, default_factory=list)


def run_protocol(policy, env_id: str, protocol: Protocol, num_threads: int | None, batch: int = 64) -> tuple:
    """Runs every episode of `protocol` with `policy`; returns (survived, returns, effort) per episode."""
    import gymnasium as gym

    import floatbase  # noqa: F401

    episodes = protocol.episodes()
    kwargs = dict(policy.env_kwargs)
    for k in ("push_impulse", "push_interval"):
        kwargs.pop(k, None)  # scripted pushes replace the random ones
    probe = gym.make(env_id, **kwargs)
    hz = probe.unwrapped.config["control_hz"]
    if getattr(policy, "action_dim", None) is None:
        policy.action_dim = probe.action_space.shape[0]
    probe.close()
    kwargs["max_episode_steps"] = protocol.max_episode_steps(hz)
    n = len(episodes)
    survived = np.zeros(n, bool)
    returns = np.zeros(n)
    effort = np.zeros(n)
    venv = gym.make_vec(env_id, num_envs=min(batch, n), vectorization_mode="vector_entry_point",
                        num_threads=num_threads, **kwargs)
    core = venv.core
    for start in range(0, n, venv.num_envs):
        chunk = episodes[start:start + venv.num_envs]
        m = len(chunk)
        obs = np.stack([core.reset_one(i, seed=e["seed"], pushes=[e["push"]]) for i, e in enumerate(chunk)] +
                       [core.reset_one(i, seed=0, pushes=[]) for i in range(m, venv.num_envs)])
        live = np.zeros(venv.num_envs, bool)
        live[:m] = True
        ret = np.zeros(venv.num_envs)
        eff = np.zeros(venv.num_envs)
        steps = np.zeros(venv.num_envs)
        alive_end = np.zeros(venv.num_envs, bool)
        while live.any():
            actions = policy.act(obs)
            obs, rewards, terminated, truncated, infos = core.step(actions)
            for i in np.flatnonzero(live):
                ret[i] += rewards[i]
                eff[i] += -infos[i]["reward_effort"] / 0.01
                steps[i] += 1
                if terminated[i] or truncated[i]:
                    live[i] = False
                    alive_end[i] = bool(truncated[i] and not terminated[i])
        survived[start:start + m] = alive_end[:m]
        returns[start:start + m] = ret[:m]
        effort[start:start + m] = (eff / np.maximum(steps, 1))[:m]
    venv.close()
    return survived, returns, effort


def success_by_impulse(res: Result, protocol: Protocol) -> np.ndarray:
    j = np.array([e["impulse"] for e in res.episodes])
    return np.array([res.survived[j == x].mean() for x in protocol.impulses])


def impulse_at_half(impulses, rates) -> float:
    """Where the success rate first falls below 50 %, linearly interpolated between protocol magnitudes
    (below the smallest magnitude: 0; never below: the largest, a lower bound)."""
    impulses, rates = np.asarray(impulses, float), np.asarray(rates, float)
    if rates[0] < 0.5:
        return float(impulses[0] * rates[0] / 0.5) if rates[0] > 0 else 0.0
    for k in range(1, len(rates)):
        if rates[k] < 0.5:
            a, b = rates[k - 1], rates[k]
            return float(impulses[k - 1] + (a - 0.5) / (a - b) * (impulses[k] - impulses[k - 1]))
    return float(impulses[-1])


def controllers(stance: str, checkpoints: Path) -> dict[str, Any]:
    """The analytic law (on the env of the torque residual, residual_scale 0) and the shipped policies."""
    env_id, prefix, _ = STANCES[stance]
    policies: dict[str, Any] = {}
    for c in CONTROLLERS[1:]:
        d = checkpoints / CHECKPOINT[c].format(prefix)
        if d.is_dir():
            policies[c] = load_policy(d)
        else:
            print(f"[compare] no checkpoint {d}: {c} left out", flush=True)
    kwargs = policies["residual_torque"].env_kwargs if "residual_torque" in policies else {"base": "qr", "residual": "torque"}
    analytic = AnalyticPolicy(env_id, {k: v for k, v in kwargs.items() if k in ("base", "residual")})
    return {"analytic": analytic, **policies}


def compare(checkpoints: Path, out: Path, quick: bool = False, num_threads: int | None = None,
            stances=tuple(STANCES)) -> dict[str, Any]:
    out.mkdir(parents=True, exist_ok=True)
    protos = protocols(quick)
    report: dict[str, Any] = {"protocol": {}, "results": {}, "policies": {}}
    run: dict[str, Any] = {"eval_wall_s": {}}  # what this run took: written beside, untracked
    start = time.time()
    for stance in stances:
        proto = protos[stance]
        env_id = STANCES[stance][0]
        report["protocol"][stance] = {"env_id": env_id, "impulses": proto.impulses, "push_times": proto.push_times,
                                      "directions": proto.directions, "repeats": proto.repeats,
                                      "duration": proto.duration, "watch": proto.watch, "seed": proto.seed,
                                      "episodes_per_controller": len(proto.episodes())}
        report["results"][stance] = {}
        for name, policy in controllers(stance, checkpoints).items():
            t0 = time.time()
            survived, returns, effort = run_protocol(policy, env_id, proto, num_threads)
            res = Result(name, stance, survived, returns, effort, proto.episodes())
            rates = success_by_impulse(res, proto)
            row = {"success_rate": rates.tolist(), "impulse_50": impulse_at_half(proto.impulses, rates),
                   "mean_return": float(returns.mean()), "torque_effort": float(effort.mean()),
                   "survived_overall": float(survived.mean()), "episodes": int(len(survived))}
            wall = round(time.time() - t0, 1)
            run["eval_wall_s"].setdefault(stance, {})[name] = wall
            report["results"][stance][name] = row
            if name != "analytic":
                report["policies"][policy.name] = {k: policy.info.get(k) for k in
                                                   ("env_id", "env_kwargs", "algorithm", "total_timesteps",
                                                    "seed")}
            print(f"[compare] {STANCES[stance][2]:>16s}  {LABELS[name]:<24s} 50 % impulse {row['impulse_50']:5.2f} N·s  "
                  f"survived {row['survived_overall']:5.1%}  return {row['mean_return']:7.1f}  "
                  f"effort {row['torque_effort']:.4f}  ({wall:.0f} s)", flush=True)
        base = report["results"][stance].get("analytic")
        for name, row in report["results"][stance].items():
            row["impulse_50_gain"] = (row["impulse_50"] / base["impulse_50"] - 1.0) if base and base["impulse_50"] > 0 else None
    run["wall_s"] = round(time.time() - start, 1)
    run["machine"] = {"platform": platform.platform(), "processor": platform.processor(), "cpus": os.cpu_count(),
                      "python": platform.python_version(), "threads": num_threads}
    (out / "comparison.json").write_text(json.dumps(report, indent=1) + "\n")
    (out / "run.json").write_text(json.dumps(run, indent=1) + "\n")
    table = markdown(report)
    (out / "comparison.md").write_text(table)
    plot_survival(report, out / "survival.png")
    plot_learning_curves(checkpoints, out / "learning_curves.png")
    print(table)
    print(f"[compare] wrote {out / 'comparison.md'}, comparison.json, survival.png, learning_curves.png "
          f"({run['wall_s']:.0f} s; its wall times in run.json)")
    return report


def markdown(report: dict[str, Any]) -> str:
    lines = []
    for stance, rows in report["results"].items():
        proto = report["protocol"][stance]
        imp = proto["impulses"]
        lines.append(f"**{STANCES[stance][2]}** (`{proto['env_id']}`; {proto['episodes_per_controller']} episodes per "
                     f"controller: {len(imp)} impulses x {proto['directions']} directions x pushes at "
                     f"{', '.join(f'{t:g}' for t in proto['push_times'])} s x {proto['repeats']} repeats)\n")
        lines.append("| controller | " + " | ".join(f"{j:g}" for j in imp) +
                     " | 50 % impulse (N·s) | vs analytic | mean return | torque effort |")
        lines.append("|---" * (len(imp) + 5) + "|")
        for name, r in rows.items():
            gain = r.get("impulse_50_gain")
            lines.append(f"| {LABELS[name]} | " + " | ".join(f"{100 * s:.0f}" for s in r["success_rate"]) +
                         f" | {r['impulse_50']:.2f} | {'' if gain is None or name == 'analytic' else f'{100 * gain:+.0f} %'}"
                         f" | {r['mean_return']:.1f} | {r['torque_effort']:.4f} |")
        lines.append("")
    lines.append("Success rate (%) per torso impulse (N·s, 0.1 s push); torque effort: mean (τ/τ_max)² over "
                 "joints and 1 kHz steps.")
    return "\n".join(lines) + "\n"


def plot_survival(report: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stances = list(report["results"])
    fig, axes = plt.subplots(1, len(stances), figsize=(5.5 * len(stances), 4), squeeze=False)
    for ax, stance in zip(axes[0], stances):
        imp = report["protocol"][stance]["impulses"]
        for name, r in report["results"][stance].items():
            ax.plot(imp, 100 * np.asarray(r["success_rate"]), marker="o", ms=4,
                    label=f"{LABELS[name]} ({r['impulse_50']:.2f} N·s)")
        ax.axhline(50, color="0.7", lw=0.8, ls="--")
        ax.set_title(f"NAO, {STANCES[stance][2]}")
        ax.set_xlabel("torso impulse (N·s, 0.1 s)")
        ax.set_ylabel("episodes survived (%)")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, title="controller (50 % impulse)", title_fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})  # no version stamp: same inputs, same bytes
    plt.close(fig)


def plot_learning_curves(checkpoints: Path, path: Path) -> None:
    """Per stance: the training episodes' mean return and length (last 100 episodes, after each rollout),
    and the periodic deterministic evaluations (dots), from each checkpoint's policy.json."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex="col")
    for col, stance in enumerate(STANCES):
        prefix = STANCES[stance][1]
        for k, c in enumerate(("residual_torque", "residual_cog", "pure_rl")):
            meta = checkpoints / CHECKPOINT[c].format(prefix) / "policy.json"
            if not meta.is_file():
                continue
            info = json.loads(meta.read_text())
            color = f"C{k + 1}"
            curve = info.get("training_curve", [])
            if curve:
                t = np.array([e["timesteps"] for e in curve]) / 1e6
                axes[0, col].plot(t, [e["mean_return"] for e in curve], color=color, lw=1.2, label=f"{LABELS[c]} (training)")
                axes[1, col].plot(t, [e["mean_length"] / 100.0 for e in curve], color=color, lw=1.2, label=LABELS[c])
            ev = info.get("evaluations", [])
            if ev:
                axes[0, col].plot([e["timesteps"] / 1e6 for e in ev], [e["mean_return"] for e in ev], "o", ms=3,
                                  color=color, alpha=0.6, label=f"{LABELS[c]} (evaluation)")
        axes[0, col].set_title(f"{STANCES[stance][2]}: training under random pushes")
        axes[0, col].set_ylabel("mean episode return")
        axes[1, col].set_ylabel("mean episode length (s)")
        axes[1, col].set_xlabel("environment steps (millions)")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})  # no version stamp: same inputs, same bytes
    plt.close(fig)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--checkpoints", default=str(HERE / "checkpoints"), help="policy directories (default training/checkpoints)")
    p.add_argument("--out", default=str(HERE / "results"), help="where to write the table, JSON and plots")
    p.add_argument("--retrain", action="store_true", help="train every shipped policy from scratch first (about 1 h)")
    p.add_argument("--quick", action="store_true", help="a coarse protocol (3 impulses x 4 directions x 1 time)")
    p.add_argument("--stance", choices=tuple(STANCES), action="append", help="only this stance (repeatable)")
    p.add_argument("--threads", type=int, default=None, help="Rust threads of the vector env (default: all cores)")
    a = p.parse_args(argv)
    if a.retrain:
        import train

        wall = train.train_shipped()
        print(f"[compare] retrained the shipped policies in {wall / 60:.1f} min", flush=True)
    compare(Path(a.checkpoints), Path(a.out), quick=a.quick, num_threads=a.threads,
            stances=tuple(a.stance) if a.stance else tuple(STANCES))


if __name__ == "__main__":
    main()
