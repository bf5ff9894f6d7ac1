"""The analytic controller against the residual policies and pure RL, on a seeded push protocol, with
interval estimates over training seeds and over the protocol's episodes.

    python training/compare.py              # the shipped checkpoints (training/checkpoints/), a few minutes
    python training/compare.py --retrain    # first train every shipped setting x 5 seeds (sweep.py --shipped)
    python training/compare.py --quick      # a coarser protocol (CI-sized)
    python training/compare.py --evaluate DIR...   # other policies on the protocol, beside their law
    python training/compare.py --evaluate DIR... --protocol-seed 1   # the same on 32 other cells
    python training/compare.py --evaluate DIR... --env-kwargs '{"residual_phases": ["balance"]}' --json rows.json
                                            # deployed with other env keywords; the rows also as JSON

For each stance (double support: `NaoBalance`; one foot: `NaoOneLeg`, pushes during the one-foot
balance) and each suite of controllers, all on the `-v2` robot (one hip yaw-pitch motor) — the lecture's
torque drives at 1 kHz (the analytic QR balance law alone; the residual policies on its torques and on its
COG reference), the same with the capture-point stepping law (double support only), and the NAO's
position drives at the DCM's 100 Hz (the analytic law through targets; the residual on its targets; pure
RL over the PD-held pose with the plan's feed-forward, `base="pose", pose_feedforward=True`, the suites'
common pure-RL baseline) — the protocol
draws `cells`: each a randomised robot (the env's domain randomisation and sensor noise, by its seed), a
push direction (stratified over the circle: cell c's direction is uniform in [c, c + 1) x 2 pi / cells)
and a push time uniform in the stance's window. Every cell meets every impulse of the protocol (one
horizontal torso push of 0.1 s through the env's scripted-push option), and once no push at all. An
episode survives if it is not terminated before `push time + duration + watch` (no push: the window's
end + duration + watch). Every controller and every seed of a learned one meets the same cells (common
random numbers). A cell's episodes are the same until the push, so each cell's trunk runs once up to just
before the push time, is saved whole (`VecEnvCore.save`) and branches into its episodes
(`VecEnvCore.restore` with the push as the rest of the schedule): bit for bit the whole episodes
(tested), 3.9x faster on the one-foot protocol. A sub-env with no episode left to run is not stepped
(`VecEnvCore.step(actions, env_ids)`), and the evaluations run in one process per core.

Reported per stance and controller: the episodes lost with no push (robustness to model error, apart
from push recovery); the success rate per impulse with 95 % bootstrap intervals; the 50 % impulse (where
the success rate first falls below 50 %) per training seed, its interquartile mean over seeds with a
95 % stratified-bootstrap interval (`rliable`; Agarwal et al. 2021), and, for every controller, a
95 % interval over the protocol's cells; the gain over the suite's analytic law and the probability of
improvement over it, with intervals, and over the suite's pure-RL baseline; mean return and torque
effort. A suite whose learned checkpoints are missing is reported with what it has.

Writes to `--out` (default `training/results/`): `comparison.json` (every number), `comparison.md` (the
tables), `survival.png` (survival against impulse, with bands), `impulse_50.png` (each controller's 50 %
impulse with its interval and its seeds) and `learning_curves.png` (the
checkpoints' training curves, mean over seeds with a 95 % bootstrap band). These depend on the checkpoints and the
protocol only, so rerunning on the shipped checkpoints leaves them as they are (and `git status` clean).
What depends on the run (wall times, the machine) goes to `run.json` beside them, which git ignores.
"""

from __future__ import annotations

import argparse
import collections
import functools
import json
import os
import platform
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import stats  # noqa: E402
from policies import AnalyticPolicy, load_policy, load_seeds, seed_directories  # noqa: E402

STANCES = {
    # stance: (environment, checkpoint prefix, label); the version is the learned settings' (`env_id`)
    "double": ("floatbase/NaoBalance", "balance", "double support"),
    "single": ("floatbase/NaoOneLeg", "one_leg", "one foot (left)"),
}
CONFIGS = HERE / "configs"
#: The controllers compared, by suite: the stances it covers, the analytic
#: law's keyword arguments, and each learned controller's checkpoint pattern (`<prefix>` filled in per
#: stance); `pure` names the pure-RL baseline the suite's residuals are also compared with: pure RL over
#: the PD-held pose (`base="pose"`, the position suite's), the baseline legged-robot practitioners use, its
#: targets carrying the plan's feed-forward (`pose_feedforward=True`: without it the capped drives sag and
#: no policy trained on it ever lifted the foot), trained on the same pushes. `snapshots`: a learned
#: setting's policies part of the way through its budget (`train.py`'s config `snapshots`, exported at
#: `seed<k>/at_<steps>/` as a run of that budget ends, bit for bit), compared as controllers of their own,
#: so each residual meets pure RL at its own budget (equal environment steps) where the two differ.
SUITES = {
    "torque": {"stances": ("double", "single"),
               "analytic": ("analytic", {"base": "qr", "residual": "torque"}),
               "learned": {"residual_torque": "{}_torque_ppo", "residual_cog": "{}_cog_ppo"}, "pure": "pose_ff_rl"},
    "stepping": {"stances": ("double",),
                 "analytic": ("analytic_stepping", {"base": "qr", "residual": "torque", "stepping": True}),
                 "learned": {"residual_torque_stepping": "{}_torque_stepping_ppo",
                             "residual_cog_stepping": "{}_cog_stepping_ppo"}, "pure": "pose_ff_rl"},
    "position": {"stances": ("double", "single"),
                 "analytic": ("analytic_position", {"drive": "position", "base": "qr"}),
                 "learned": {"residual_target": "{}_target_ppo", "pose_ff_rl": "{}_pose_ff_ppo"}, "pure": "pose_ff_rl",
                 "snapshots": {"pose_ff_rl_1200k": ("pose_ff_rl", 1_200_000)}},
}
#: What `bash scripts/main.sh` compares: every suite.
DEFAULT_SUITES = tuple(SUITES)
CONTROLLERS = tuple(n for s in SUITES.values() for n in (s["analytic"][0], *s["learned"], *s.get("snapshots", {})))
CHECKPOINT = {n: pattern for s in SUITES.values() for n, pattern in s["learned"].items()}  # the trained settings
SNAPSHOT = {n: v for s in SUITES.values() for n, v in s.get("snapshots", {}).items()}  # name -> (setting, steps)
SUITE_OF = {n: name for name, s in SUITES.items() for n in (s["analytic"][0], *s["learned"], *s.get("snapshots", {}))}
LAWS = frozenset(s["analytic"][0] for s in SUITES.values())  # the analytic laws: no seeds, no gain
#: The env keywords that make a policy's base (its "law" in `evaluate`: the same base with residual 0).
LAW_KEYWORDS = ("drive", "base", "residual", "stepping", "step_recentre", "pose_feedforward")


def law_kwargs(env_kwargs: dict) -> dict:
    """The keywords of a policy's env that make its base (`LAW_KEYWORDS`): its law is that env with
    residual 0."""
    return {k: v for k, v in env_kwargs.items() if k in LAW_KEYWORDS}

LABELS = {"analytic": "analytic QR balance law", "residual_torque": "residual (torque) PPO",
          "residual_cog": "residual (COG) PPO",
          "analytic_stepping": "analytic law + stepping", "residual_torque_stepping": "residual (torque) PPO, stepping",
          "residual_cog_stepping": "residual (COG) PPO, stepping",
          "analytic_position": "analytic law, position drives", "residual_target": "residual (targets) PPO, position",
          "pose_ff_rl": "pure RL, pose + feed-forward PPO, position",
          "pose_ff_rl_1200k": "same pure RL at 1.2 M steps (snapshot)"}
#: Line styles of the plots, by suite.
LINESTYLE = {"torque": "-", "stepping": ":", "position": "--"}


def suites_of(stance: str, suites=tuple(SUITES)) -> tuple[str, ...]:
    """The suites among `suites` that cover `stance` (the stepping law is a double-support law)."""
    return tuple(s for s in suites if stance in SUITES[s]["stances"])


@functools.cache
def env_id(stance: str, suite: str) -> str:
    """The env (with its version) a suite's controllers meet in a stance: the one its learned settings'
    configs train on (`configs/<setting>.toml`'s `env_id`), which must agree, so the law is compared where
    the residuals were trained and a new env version reaches the comparison with the configs alone."""
    from train import load_config  # (train imports SB3 and torch: only when asked)

    prefix = STANCES[stance][1]
    ids = {load_config(CONFIGS / f"{p.format(prefix)}.toml")["env_id"] for p in SUITES[suite]["learned"].values()}
    if len(ids) != 1 or not next(iter(ids)).startswith(STANCES[stance][0] + "-"):
        raise ValueError(f"the {suite} suite's {stance}-stance configs must share one {STANCES[stance][0]} version, got {sorted(ids)}")
    return ids.pop()


#: The env keywords of the random training pushes.
TRAINING_PUSH_KEYWORDS = ("push_impulse", "push_interval", "push_phases")


def without_training_pushes(env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """A setting's env keywords without its random training pushes (`TRAINING_PUSH_KEYWORDS`): the env a
    protocol, a probe or a trace meets with its own pushes, or none."""
    return {k: v for k, v in env_kwargs.items() if k not in TRAINING_PUSH_KEYWORDS}


#: The longest push a protocol takes (s).
MAX_PUSH_DURATION = 1.0
#: The largest impulse a protocol's grid may be extended to (N·s): ≈ 8× the NAO's weight times 0.1 s.
MAX_IMPULSE_TOP = 40.0


@dataclass
class Protocol:
    """The push protocol of one stance: `cells` random draws (robot, direction, push time in `window`),
    each meeting every impulse (N·s) and one no-push episode. Every push lasts `duration` s on `body` (the
    training pushes' 0.1 s on the torso; other values: conditions the policies never trained on)."""

    impulses: list[float]
    window: tuple[float, float]
    cells: int = 32
    duration: float = 0.1
    watch: float = 1.5
    seed: int = 20_261_215
    body: str = "torso"

    def __post_init__(self):
        lo, hi = self.window
        if not (0.0 <= lo <= hi) or self.cells < 1 or not self.impulses or min(self.impulses) <= 0:
            raise ValueError(f"bad protocol: window {self.window}, cells {self.cells}, impulses {self.impulses}")
        if not 0.0 < self.duration <= MAX_PUSH_DURATION:
            raise ValueError(f"bad protocol: push duration must be in (0, {MAX_PUSH_DURATION:g}] s, got {self.duration}")

    def extended_to(self, top: float) -> "Protocol":
        """The same protocol with its impulse grid continued at its last spacing until it reaches `top`
        N·s (unchanged if it already does): the same cells and the same lower impulses, so the figures
        below the old top are the same episodes, and a 50 % impulse the old top censored is measured."""
        top = float(top)
        if not 0.0 < top <= MAX_IMPULSE_TOP:
            raise ValueError(f"bad protocol: impulse top must be in (0, {MAX_IMPULSE_TOP:g}] N·s, got {top}")
        grid = list(self.impulses)
        step = grid[-1] - grid[-2] if len(grid) > 1 else grid[-1]
        k = 1
        while grid[-1] < top - 1e-9:
            grid.append(round(self.impulses[-1] + k * step, 6))
            k += 1
        return replace(self, impulses=grid)

    def cell_draws(self) -> list[dict[str, Any]]:
        out = []
        for c in range(self.cells):
            rng = np.random.default_rng([self.seed, c])
            direction = 2 * np.pi * (c + rng.uniform()) / self.cells
            t = float(rng.uniform(*self.window))
            out.append({"cell": c, "seed": int(self.seed + c), "direction": float(direction), "time": round(t, 3)})
        return out

    def episodes(self) -> list[dict[str, Any]]:
        """Per cell: the no-push episode (impulse 0) first, then one episode per impulse."""
        out = []
        for d in self.cell_draws():
            out.append({**d, "impulse": 0.0, "push": None, "deadline": self.window[1] + self.duration + self.watch})
            for j in self.impulses:
                push = {"time": d["time"], "body": self.body, "duration": self.duration,
                        "impulse": [float(j * np.cos(d["direction"])), float(j * np.sin(d["direction"])), 0.0]}
                out.append({**d, "impulse": float(j), "push": push, "deadline": d["time"] + self.duration + self.watch})
        return out

    def max_episode_steps(self, control_hz: float) -> int:
        return int(np.ceil((self.window[1] + self.duration + self.watch) * control_hz))

    def describe(self) -> dict[str, Any]:
        out = {"impulses": self.impulses, "window": list(self.window), "cells": self.cells,
               "duration": self.duration, "watch": self.watch, "seed": self.seed,
               "episodes_per_policy": self.cells * (len(self.impulses) + 1)}
        if self.body != "torso":  # (the reported comparison's record stays as it was)
            out["body"] = self.body
        return out


#: The cells of the test set no decision was taken on (`--protocol-seed` with `--out
#: training/results/fresh_cells`; session 29): robots seeded 30,000,000 on, away from the reported cells'
#: (20,261,215 on) and the validation cells' (1 on) that the pre-set rules decided on.
FRESH_CELLS_SEED = 30_000_000


def protocols(quick: bool = False, seed: int | None = None, duration: float | None = None,
              body: str | None = None, impulse_top: float | None = None) -> dict[str, Protocol]:
    """Per stance, the comparison's protocol (`quick`: the coarse one); `seed`: its cells drawn from that
    seed instead of the reported ones'; `duration` (s), `body`: every push that long, on that body, instead
    of the training pushes' 0.1 s on the torso; `impulse_top` (N·s): each stance's impulse grid continued
    at its spacing until it reaches that (`Protocol.extended_to`), for pushes the standard grid's top censors."""
    changes = {k: f(v) for k, f, v in (("seed", int, seed), ("duration", float, duration), ("body", str, body)) if v is not None}
    out = {stance: replace(proto, **changes) for stance, proto in _protocols(quick).items()}  # (checked again)
    return out if impulse_top is None else {stance: proto.extended_to(impulse_top) for stance, proto in out.items()}


def evaluation_record(rows: list[dict[str, Any]], quick: bool = False, protocol_seed: int | None = None,
                      push_duration: float | None = None, push_body: str | None = None,
                      impulse_top: float | None = None, **extra: Any) -> dict[str, Any]:
    """What `compare.py --evaluate ... --json` writes: `evaluate`'s rows and the protocols they ran on
    (with `extra` keys beside them)."""
    protos = protocols(quick, protocol_seed, push_duration, push_body, impulse_top)
    meta = {"protocol_seed": protos["double"].seed, "quick": quick, **extra,
            "protocols": {k: v.describe() for k, v in protos.items()}}
    return {"evaluate": meta, "rows": rows}


def _protocols(quick: bool) -> dict[str, Protocol]:
    # Double support: pushes 1-3 s into standing. One foot: the single support starts at 4 s (0.5 s
    # pause, 2 s COG shift, 1.5 s lift); pushes 0.5-3 s into it.
    if quick:
        return {"double": Protocol([1.0, 2.5, 4.0], (1.0, 3.0), cells=4),
                "single": Protocol([0.5, 1.5, 2.5], (4.5, 7.0), cells=4)}
    return {"double": Protocol([round(0.5 * k, 2) for k in range(1, 11)], (1.0, 3.0)),
            "single": Protocol([round(0.25 * k, 2) for k in range(1, 13)], (4.5, 7.0))}


def lip_ankle_bounds(directions: int = 360, duration: float = 0.1) -> dict[str, dict[str, float]]:
    """Per stance, the linear inverted pendulum's bound on a horizontal push of `duration` seconds (a constant
    force; the protocol's 0.1 s torso push) that the ankle strategy alone can take without a step, over push
    directions. The capture point `xi = c + v / omega` (`omega = sqrt(g / z_c)`) may end the push no further
    out than the support polygon's edge, `d(theta)` from the COG's ground projection along the push, with
    the pressure centre on that edge from the push's start: `xi' = omega (xi - d) + F / (m omega)` gives
    `p_max(theta) = m omega d(theta) * omega T / (1 - exp(-omega T))` for a push of impulse `F T`; the
    factor (1.33 for 0.1 s on this robot) is what the ankle already recovers while the push lasts, and is 1
    for an instant impulse (`duration` 0: `p_max = m omega d`, recorded as `instant_median`). Torque
    limits are not in it (it lets the pressure centre reach the sole's edge), nor the hip strategy (the
    whole-body angular momentum) or a step, which go beyond it. Measured on the nominal robot of SL's
    balance task (torque drives): standing (1 s, both soles) and on the left foot (6 s). Its median over
    directions is where a 50 % impulse over directions spread on the circle would sit for such a
    controller."""
    import floatbase as fb

    if not duration >= 0.0:
        raise ValueError(f"duration must be >= 0 s, got {duration}")
    model = fb.Model.nao()
    samples = fb.run_balance_task(fb.Sim(model))["samples"]
    t = np.asarray(samples["time"])
    out = {}
    for stance, at in (("double", 1.0), ("single", 6.0)):
        i = int(np.argmin(np.abs(t - at)))
        com, poly = np.asarray(samples["com"][i], float), np.asarray(samples["support"][i], float)
        omega = float(np.sqrt(np.linalg.norm(model.gravity) / com[2]))
        wt = omega * duration
        factor = wt / -np.expm1(-wt) if wt > 0 else 1.0
        d = np.array([_ray_to_edge(poly, com[:2], 2 * np.pi * k / directions) for k in range(directions)])
        instant = model.total_mass * omega * d
        p = instant * factor
        out[stance] = {"median": float(np.median(p)), "mean": float(p.mean()), "min": float(p.min()),
                       "max": float(p.max()), "duration": float(duration), "duration_factor": float(factor),
                       "instant_median": float(np.median(instant)), "com_height": float(com[2]), "time": float(t[i])}
    return out


def _ray_to_edge(polygon: np.ndarray, c: np.ndarray, theta: float) -> float:
    """The distance from `c` (inside `polygon`, counter-clockwise vertices) to its edge along `theta`."""
    u = np.array([np.cos(theta), np.sin(theta)])
    best = np.inf
    for k in range(len(polygon)):
        a, e = polygon[k], polygon[(k + 1) % len(polygon)] - polygon[k]
        m = np.array([u, -e]).T
        if abs(np.linalg.det(m)) < 1e-12:
            continue
        dist, r = np.linalg.solve(m, a - c)
        if dist > 0 and -1e-12 <= r <= 1 + 1e-12:
            best = min(best, float(dist))
    return best


def run_protocol(policy, env_id: str, protocol: Protocol, num_threads: int | None, batch: int = 64) -> tuple:
    """Runs every episode of `protocol` with `policy` on the native vector env (Rust threads); returns
    (survived, returns, effort, failure) per episode, in `protocol.episodes()` order (`failure`: the env's
    `info["failure"]` of a lost episode, `"fallen"`, `"lifted_sole_down"` or `"diverged"`; None if survived)."""
    import gymnasium as gym

    import floatbase  # noqa: F401

    episodes = protocol.episodes()
    kwargs = without_training_pushes(policy.env_kwargs)  # scripted pushes replace the random ones
    probe = gym.make(env_id, **kwargs)
    hz = probe.unwrapped.config["control_hz"]
    if getattr(policy, "action_dim", None) is None:
        policy.action_dim = probe.action_space.shape[0]
    probe.close()
    kwargs["max_episode_steps"] = protocol.max_episode_steps(hz)
    n = len(episodes)
    per_cell = len(protocol.impulses) + 1
    survived = np.zeros(n, bool)
    returns = np.zeros(n)
    effort = np.zeros(n)
    failure = np.full(n, None, dtype=object)
    venv = gym.make_vec(env_id, num_envs=min(batch, n), vectorization_mode="vector_entry_point",
                        num_threads=num_threads, **kwargs)
    core, slots = venv.core, venv.num_envs
    obs = np.zeros((slots, venv.single_observation_space.shape[0]), np.float32)

    def run_queue(jobs, begin, finish):
        """Runs `jobs` over the sub-envs as a queue (a sub-env whose job ends starts the next at once):
        `begin(slot, job)` starts a job (returns its observation and its (return, effort, steps) so far),
        `finish(job, failure, acc)` records one (`failure`: the env's, None if not terminated); a job ends on
        termination or at its `stop` step."""
        queue = iter(jobs)
        job = [None] * slots
        acc = np.zeros((slots, 3))
        stop = np.zeros(slots, int)

        def start(i):
            j = next(queue, None)
            job[i] = j
            if j is not None:  # else the slot idles (is not stepped) until the others end
                obs[i], acc[i] = begin(i, j)
                stop[i] = j["stop"]

        for i in range(slots):
            start(i)
        while True:
            active = [i for i in range(slots) if job[i] is not None]
            if not active:
                break
            # The policy sees every slot (idle ones hold their last observation): its batch, and so each
            # row's floating-point result, is the same however many slots are busy.
            actions = policy.act(obs)[active]
            obs[active], rewards, terminated, truncated, infos = core.step(actions, env_ids=active)
            for k, i in enumerate(active):
                acc[i] += (rewards[k], -infos[k]["reward_effort"] / 0.01, 1)
                if terminated[k] or truncated[k] or acc[i, 2] >= stop[i]:
                    finish(job[i], infos[k]["failure"] if terminated[k] else None, acc[i].copy())
                    start(i)

    # Every episode of a cell is the same until its push: each cell's trunk (no push) runs once up to the
    # control step before the push's, is saved there, and branches into the cell's episodes (no push, and
    # each impulse), which continue it exactly as whole episodes would (the env's state is copied whole).
    trunks = [{"cell": c, "seed": d["seed"], "stop": max(0, int(np.floor(d["time"] * hz + 1e-9)) - 1)}
              for c, d in enumerate(protocol.cell_draws())]
    saved: dict[int, tuple[int, np.ndarray, np.ndarray]] = {}
    trunk_slot: dict[int, int] = {}

    def begin_trunk(i, j):
        trunk_slot[j["cell"]] = i
        return core.reset_one(i, seed=j["seed"], pushes=[]), np.zeros(3)

    def finish_trunk(j, lost, acc):
        if lost is not None:  # fell before the push: every episode of the cell is lost, as it would have been
            for k in range(per_cell):
                e = j["cell"] * per_cell + k
                survived[e], returns[e], effort[e], failure[e] = False, acc[0], acc[1] / max(acc[2], 1), lost
            return
        slot = trunk_slot[j["cell"]]
        saved[j["cell"]] = (core.save(slot), obs[slot].copy(), acc)

    core.clear_saved()
    run_queue(trunks, begin_trunk, finish_trunk)
    branches = [{"episode": c * per_cell + k, "cell": c, "stop": int(round(episodes[c * per_cell + k]["deadline"] * hz))}
                for c in saved for k in range(per_cell)]

    def begin_branch(i, j):
        handle, o, acc = saved[j["cell"]]
        e = episodes[j["episode"]]
        core.restore(handle, i, pushes=[e["push"]] if e["push"] else [])
        return o, acc

    def finish_branch(j, lost, acc):
        e = j["episode"]
        survived[e], returns[e], effort[e], failure[e] = lost is None, acc[0], acc[1] / max(acc[2], 1), lost

    run_queue(branches, begin_branch, finish_branch)
    core.clear_saved()
    venv.close()
    return survived, returns, effort, failure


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


def outcome_matrix(values: np.ndarray, protocol: Protocol) -> tuple[np.ndarray, np.ndarray]:
    """Per-episode values as (cells,) with no push and (cells x impulses) with a push."""
    v = np.asarray(values).reshape(protocol.cells, len(protocol.impulses) + 1)
    return v[:, 0], v[:, 1:]


def seed_figures(survived: np.ndarray, protocol: Protocol) -> tuple[float, int]:
    """One run's 50 % impulse and its episodes lost with no push."""
    no_push, pushed = outcome_matrix(survived, protocol)
    return impulse_at_half(protocol.impulses, pushed.mean(axis=0)), int((~no_push.astype(bool)).sum())


def lost_by_failure(failures) -> dict[str, int]:
    """How many episodes each failure ended (`"fallen"`, `"lifted_sole_down"`, `"diverged"`), from arrays
    of per-episode failures (None: survived), in name order."""
    counts = collections.Counter(f for a in failures for f in a if f is not None)
    return dict(sorted(counts.items()))


def describe_failures(counts: dict[str, int]) -> str:
    """`{"fallen": 2, "lifted_sole_down": 1}` -> `" (2 fallen, 1 lifted sole down)"`; none: `""`."""
    parts = [f"{n} {name.replace('_', ' ')}" for name, n in counts.items()]
    return f" ({', '.join(parts)})" if parts else ""


def analyse(runs: list[dict[str, np.ndarray]], protocol: Protocol, seed: int) -> dict[str, Any]:
    """The figures of one controller from its runs (one per training seed; the analytic law: one)."""
    no_push = np.stack([outcome_matrix(r["survived"], protocol)[0] for r in runs])  # seeds x cells
    pushed = np.stack([outcome_matrix(r["survived"], protocol)[1] for r in runs])  # seeds x cells x impulses
    units = pushed.reshape(-1, len(protocol.impulses))  # (seed, cell) units
    rates = stats.rate_intervals(units, seed=seed)
    per_seed = [seed_figures(r["survived"], protocol)[0] for r in runs]
    # The protocol's own sampling error of the 50 % impulse: cells resampled, all seeds pooled per cell.
    by_cell = pushed.transpose(1, 0, 2).reshape(protocol.cells, -1)
    episodes_ci = stats.bootstrap_statistic(
        by_cell, lambda u: impulse_at_half(protocol.impulses, u.reshape(len(u), len(runs), -1).mean(axis=(0, 1))),
        seed=seed)
    no_push_ci = stats.bootstrap_statistic(no_push.reshape(-1, 1), lambda u: float(u.mean()), seed=seed)
    returns = np.concatenate([r["returns"] for r in runs])
    effort = np.concatenate([r["effort"] for r in runs])
    return {
        "seeds": len(runs),
        "no_push_survival": no_push_ci,
        "no_push_lost": int((~no_push.astype(bool)).sum()),
        "no_push_lost_by_failure": lost_by_failure([outcome_matrix(r["failure"], protocol)[0] for r in runs]),
        "success_rate": rates,
        "impulse_50_per_seed": per_seed,
        "impulse_50": stats.iqm(per_seed, seed=seed),
        "impulse_50_episodes": episodes_ci,
        "mean_return": float(returns.mean()),
        "torque_effort": float(effort.mean()),
    }


def controllers(stance: str, checkpoints: Path, suites=tuple(SUITES)) -> dict[str, tuple[str, list[Any]]]:
    """Per suite, the analytic law (residual_scale 0 on the suite's env) and every seed of each learned
    setting found (`<checkpoints>/<setting>/` or its `seed<k>/` directories): name -> (env id, policies)."""
    prefix = STANCES[stance][1]
    out: dict[str, tuple[str, list[Any]]] = {}
    for suite in suites_of(stance, suites):
        spec = SUITES[suite]
        eid = env_id(stance, suite)
        name, kwargs = spec["analytic"]
        out[name] = (eid, [AnalyticPolicy(eid, kwargs)])
        for c, pattern in spec["learned"].items():
            d = checkpoints / pattern.format(prefix)
            if seed_directories(d):
                seeds = load_seeds(d)
                other = sorted({p.env_id for p in seeds} - {eid})
                if other:
                    raise ValueError(f"{d}: trained on {other}, but its config's env, where the comparison runs, is {eid}")
                out[c] = (eid, seeds)
            else:
                print(f"[compare] no checkpoint in {d}: {c} left out", flush=True)
        for c, (setting, steps) in spec.get("snapshots", {}).items():
            # Only where the stance has the setting at a longer budget and every seed a snapshot there.
            dirs = [s / f"at_{steps}" for s in seed_directories(checkpoints / spec["learned"][setting].format(prefix))]
            if dirs and all((d / "model.zip").is_file() for d in dirs):
                out[c] = (eid, [load_policy(d) for d in dirs])
    return out


def budget(policies: list[Any]) -> int | None:
    """The training budget (config `total_timesteps`) of a learned controller's seeds, None for a law."""
    steps = {p.info["config"]["total_timesteps"] for p in policies if not isinstance(p, AnalyticPolicy)}
    return steps.pop() if len(steps) == 1 else None


def pure_rl_p_at_equal_steps(row: dict[str, Any]) -> dict[str, float] | None:
    """A result row's probability of improvement over pure RL, if that pure RL had the row's budget."""
    p = row.get("probability_of_improvement_over_pure_rl")
    return p if p is not None and row["pure_rl"]["equal_steps"] else None


def pure_rl_at_equal_steps(suite: dict[str, Any], steps: int | None, budgets: dict[str, int | None]) -> str | None:
    """The suite's pure-RL baseline at `steps` (the shipped one, or a snapshot of it), else the shipped
    one (at another budget), else None."""
    pure = suite["pure"]
    candidates = [pure] + [n for n, (setting, _) in SNAPSHOT.items() if setting == pure]
    present = [n for n in candidates if n in budgets]
    same = [n for n in present if budgets[n] == steps]
    return same[0] if same else (pure if pure in present else None)


def _worker_init() -> None:
    import torch

    torch.set_num_threads(1)  # the policies' small MLPs: a second thread only contends with the sim's


def _evaluate(job: dict[str, Any]) -> dict[str, Any]:
    """One controller (one seed) through one stance's protocol, in a worker process."""
    t0 = time.time()
    if job["policy"] is None:
        policy = AnalyticPolicy(job["env_id"], job["law_kwargs"])
    else:
        from policies import load_policy

        policy = load_policy(job["policy"])
        policy.env_kwargs.update(job.get("overrides") or {})  # `evaluate`'s deployment keywords
    survived, returns, effort, failure = run_protocol(policy, job["env_id"], job["protocol"], job["threads"])
    return {"survived": survived, "returns": returns, "effort": effort, "failure": failure, "wall": time.time() - t0}


def _run_evaluations(plan: list[dict[str, Any]], jobs: int):
    """Runs `_evaluate` on every job of `plan`, `jobs` at a time in worker processes (1: one after another
    in this process); yields `(index in plan, result)` as each finishes."""
    import concurrent.futures as cf
    import multiprocessing as mp

    if jobs == 1:
        yield from ((i, _evaluate(j)) for i, j in enumerate(plan))
        return
    pool = cf.ProcessPoolExecutor(jobs, mp.get_context("spawn"), initializer=_worker_init)
    try:
        futures = {pool.submit(_evaluate, j): i for i, j in enumerate(plan)}
        yield from ((futures[f], f.result()) for f in cf.as_completed(futures))
    finally:
        pool.shutdown(cancel_futures=True)


def compare(checkpoints: Path, out: Path, quick: bool = False, num_threads: int | None = 1,
            stances=tuple(STANCES), suites=DEFAULT_SUITES, jobs: int | None = None,
            protocol_seed: int | None = None) -> dict[str, Any]:
    """`jobs` evaluations (one controller's seed through one stance's protocol) at a time, each in its own
    process with `num_threads` Rust threads (default: as many processes as cores, one thread each: the
    cores stay busy while a process runs its policy's forward pass, and no step waits for the slowest of
    a few sub-envs; the one-foot torque suite took 111 s instead of 140 s in one process on two threads,
    idle 2-core machine). The figures do not depend on either (tested). `protocol_seed`: the same protocol
    on other cells (robots, directions, push times; `comparison.json` records the seed), e.g. a test set
    no decision was taken on (`FRESH_CELLS_SEED`)."""
    _worker_init()
    jobs = jobs or os.cpu_count() or 1
    out.mkdir(parents=True, exist_ok=True)
    protos = protocols(quick, protocol_seed)
    by_duration = {d: lip_ankle_bounds(duration=d) for d in {p.duration for p in protos.values()}}
    bounds = {stance: by_duration[p.duration][stance] for stance, p in protos.items()}
    report: dict[str, Any] = {"protocol": {}, "results": {}, "policies": {}}
    run: dict[str, Any] = {"eval_wall_s": {}, "jobs": jobs}  # what this run took: written beside, untracked
    start = time.time()
    # Every evaluation of every stance, queued at once, the longer protocol's first (the run ends on short ones).
    ctrl = {stance: controllers(stance, checkpoints, suites) for stance in stances}
    plan = [{"stance": stance, "name": name, "seed_index": k, "env_id": eid, "protocol": protos[stance],
             "threads": num_threads, "law_kwargs": policy.env_kwargs if name in LAWS else None,
             "policy": None if name in LAWS else str(policy.directory)}
            for stance in stances for name, (eid, seeds) in ctrl[stance].items() for k, policy in enumerate(seeds)]
    plan.sort(key=lambda j: -protos[j["stance"]].max_episode_steps(1.0))  # stable: seeds stay in order
    done: dict[tuple[str, str], dict[int, dict[str, Any]]] = {}
    for i, res in _run_evaluations(plan, jobs):
        j = plan[i]
        stance, name = j["stance"], j["name"]
        seeds = done.setdefault((stance, name), {})
        seeds[j["seed_index"]] = res
        if len(seeds) == len(ctrl[stance][name][1]):
            wall = sum(r["wall"] for r in seeds.values())
            run["eval_wall_s"].setdefault(stance, {})[name] = round(wall, 1)
            print(f"[compare] {STANCES[stance][2]:>16s}  {LABELS[name]:<24s} evaluated: {len(seeds)} seed(s) in "
                  f"{wall:.0f} s  ({time.time() - start:.0f} s into the run)", flush=True)
    for stance in stances:
        si = list(STANCES).index(stance)  # the bootstrap's seeds follow the stance, not its place in this run
        proto = protos[stance]
        report["protocol"][stance] = {"env_ids": {s: env_id(stance, s) for s in suites_of(stance, suites)},
                                      **proto.describe(), "lip_ankle_bound": bounds[stance]}
        report["results"][stance] = {}
        raw: dict[str, list[dict[str, np.ndarray]]] = {}
        for name, (eid, seeds) in ctrl[stance].items():
            by_seed = done[(stance, name)]
            raw[name] = [{k: by_seed[i][k] for k in ("survived", "returns", "effort", "failure")} for i in sorted(by_seed)]
            row = {"suite": SUITE_OF[name], "env_id": eid, **analyse(raw[name], proto, seed=1000 * si + CONTROLLERS.index(name))}
            report["results"][stance][name] = row
            if name not in LAWS:
                report["policies"][f"{stance}/{name}"] = [
                    {k: p.info.get(k) for k in ("name", "env_id", "env_kwargs", "algorithm", "total_timesteps", "seed")}
                    for p in seeds]
            i50 = row["impulse_50"]
            print(f"[compare] {STANCES[stance][2]:>16s}  {LABELS[name]:<24s} 50 % impulse {i50['iqm']:5.2f} N·s "
                  f"[{i50['low']:.2f}, {i50['high']:.2f}] over {row['seeds']} seed(s)  lost with no push "
                  f"{row['no_push_lost']}", flush=True)
        results = report["results"][stance]
        budgets = {name: budget(seeds) for name, (eid, seeds) in ctrl[stance].items()}
        for name, row in results.items():
            row["training_steps"] = budgets[name]
            suite = SUITES[row["suite"]]
            law = suite["analytic"][0]
            if name == law:
                continue
            ci = CONTROLLERS.index(name)
            base = results[law]
            ref = base["impulse_50"]["iqm"]
            row["gain"] = stats.ratio_iqm(row["impulse_50_per_seed"], ref, seed=2000 + 10 * si + ci)
            row["probability_of_improvement"] = stats.probability_of_improvement(
                row["impulse_50_per_seed"], base["impulse_50_per_seed"], seed=3000 + 10 * si + ci)
            pure = pure_rl_at_equal_steps(suite, budgets[name], budgets)
            if name != suite["pure"] and name not in SNAPSHOT and pure is not None:
                row["probability_of_improvement_over_pure_rl"] = stats.probability_of_improvement(
                    row["impulse_50_per_seed"], results[pure]["impulse_50_per_seed"], seed=4000 + 10 * si + ci)
                row["pure_rl"] = {"controller": pure, "steps": budgets[pure], "equal_steps": budgets[pure] == budgets[name]}
            # Robots the law keeps with no push and at the smallest impulse, lost by this controller.
            law_ok = outcome_matrix(raw[law][0]["survived"], proto)
            lost = 0
            for r in raw[name]:
                mine = outcome_matrix(r["survived"], proto)
                lost += int((law_ok[0] & ~mine[0]).sum() + (law_ok[1][:, 0] & ~mine[1][:, 0]).sum())
            row["loses_where_the_law_survives"] = lost
    report["training_trend"] = training_trend(checkpoints)
    run["wall_s"] = round(time.time() - start, 1)
    run["machine"] = {"platform": platform.platform(), "processor": platform.processor(), "cpus": os.cpu_count(),
                      "python": platform.python_version(), "threads": num_threads}
    (out / "comparison.json").write_text(json.dumps(report, indent=1) + "\n")
    (out / "run.json").write_text(json.dumps(run, indent=1) + "\n")
    table = markdown(report)
    (out / "comparison.md").write_text(table)
    plot_survival(report, out / "survival.png")
    plot_impulses(report, out / "impulse_50.png")
    curves = ""
    if protocol_seed is None:  # they depend on the checkpoints only: drawn once, with the reported cells
        plot_learning_curves(checkpoints, out / "learning_curves.png")
        curves = ", learning_curves.png"
    print(table)
    print(f"[compare] wrote {out / 'comparison.md'}, comparison.json, survival.png, impulse_50.png{curves} "
          f"({run['wall_s']:.0f} s; its wall times in run.json)")
    return report


def _ci(x: dict[str, float], key: str, fmt: str = "{:.2f}", scale: float = 1.0) -> str:
    return (f"{fmt.format(scale * x[key])} [{fmt.format(scale * x['low'])}, {fmt.format(scale * x['high'])}]")


def markdown(report: dict[str, Any]) -> str:
    lines = []
    for stance, rows in report["results"].items():
        proto = report["protocol"][stance]
        imp = proto["impulses"]
        w = proto["window"]
        envs = ", ".join(f"`{e}`" for e in dict.fromkeys(proto["env_ids"].values()))
        drawn = "" if proto["seed"] == Protocol.seed else f", drawn from protocol seed {proto['seed']}"
        lines.append(f"**{STANCES[stance][2]}** ({envs}; {proto['cells']} cells (randomised robot, "
                     f"direction over the circle, push time uniform in {w[0]:g}–{w[1]:g} s{drawn}) x ({len(imp)} impulses + "
                     f"no push) = {proto['episodes_per_policy']} episodes per policy seed)\n")
        if "lip_ankle_bound" in proto:
            b = proto["lip_ankle_bound"]
            lines.append(f"The linear inverted pendulum's ankle-strategy bound on the nominal robot (COG at "
                         f"{100 * b['com_height']:.1f} cm, no step, no torque limit) for the protocol's "
                         f"{b['duration']:g} s push: median over directions {b['median']:.2f} N·s "
                         f"(min {b['min']:.2f}, max {b['max']:.2f}; for an instant impulse "
                         f"{b['instant_median']:.2f}).\n")
        lines.append("| controller | seeds x training steps | survived with no push (%) | 50 % impulse (N·s), IQM over seeds [95 % CI] "
                     "| same, CI over the protocol's cells | vs its analytic law [95 % CI] | P(better than its analytic law) "
                     "| P(better than pure RL at equal steps) | loses where the law survives | mean return | torque effort |")
        lines.append("|---" * 11 + "|")
        for name, r in rows.items():
            gain = r.get("gain")
            poi = r.get("probability_of_improvement")
            pure = pure_rl_p_at_equal_steps(r)
            steps = r.get("training_steps")
            seeds = f"{r['seeds']}" + ("" if steps is None else f" x {steps / 1e6:g} M")
            lines.append(
                f"| {LABELS[name]} | {seeds} | {_ci(r['no_push_survival'], 'value', '{:.0f}', 100)} | "
                f"{_ci(r['impulse_50'], 'iqm')} | {_ci(r['impulse_50_episodes'], 'value')} | "
                f"{'' if gain is None else _ci(gain, 'gain', '{:+.0f} %', 100).replace(' %', '') + ' %'} | "
                f"{'' if poi is None else _ci(poi, 'p')} | {'' if pure is None else _ci(pure, 'p')} | "
                f"{r.get('loses_where_the_law_survives', '')} | {r['mean_return']:.1f} | {r['torque_effort']:.4f} |")
        lines.append("")
        lines.append("| success (%) at impulse (N·s) | " + " | ".join(f"{j:g}" for j in imp) + " |")
        lines.append("|---" * (len(imp) + 1) + "|")
        for name, r in rows.items():
            sr = r["success_rate"]
            lines.append(f"| {LABELS[name]} | " + " | ".join(
                f"{100 * p:.0f} ({100 * lo:.0f}–{100 * hi:.0f})" for p, lo, hi in zip(sr["rate"], sr["low"], sr["high"])) + " |")
        lines.append("")
    lines.append("Success rate (%) per torso impulse (N·s, 0.1 s push) with its 95 % bootstrap interval over the "
                 "(seed, cell) units; torque effort: mean (τ/τ_max)² over joints and 1 kHz steps; intervals over "
                 "seeds are degenerate with one seed.")
    trend = report.get("training_trend")
    if trend:
        f = next(iter(trend.values()))["fraction"]
        lines.append("")
        lines.append(f"**Do the training curves still rise?** The mean training return over the last "
                     f"{100 * f:.0f} % of the budget against the {100 * f:.0f} % before it, per seed; mean over seeds "
                     f"[95 % bootstrap CI]:\n")
        lines.append("| setting | seeds | training return at the end | change over the last "
                     f"{100 * f:.0f} % (%) [95 % CI] | seeds rising |")
        lines.append("|---" * 5 + "|")
        for name, t in trend.items():
            lines.append(f"| `{name}` | {t['seeds']} | {t['final_return']:.0f} | {_ci(t['change'], 'value', '{:+.1f}', 100)} "
                         f"| {t['rising_seeds']} of {t['seeds']} |")
    return "\n".join(lines) + "\n"


def headline(report: dict[str, Any]) -> str:
    """The front page's table (README.md, tested equal): per stance and controller, the seeds, the 50 %
    impulse (IQM over seeds; the analytic laws: over the protocol's cells) with its 95 % interval, the gain
    over the suite's law with its interval and the probability of improvement, that over pure RL at equal
    steps, and the episodes lost with no push."""
    lines = ["| stance | controller | seeds x steps | 50 % impulse (N·s) [95 % CI] | vs its law [95 % CI] "
             "| P(better than its law) | P(better than pure RL, equal steps) | lost with no push |", "|---" * 8 + "|"]
    for stance, rows in report["results"].items():
        cells = report["protocol"][stance]["cells"]
        for name, r in rows.items():
            law = name in LAWS
            i50 = _ci(r["impulse_50_episodes"], "value") if law else _ci(r["impulse_50"], "iqm")
            gain = "" if law else _ci(r["gain"], "gain", "{:+.0f}", 100) + " %"
            poi = "" if law else f"{r['probability_of_improvement']['p']:.2f}"
            pure = pure_rl_p_at_equal_steps(r)
            pure = "" if pure is None else _ci(pure, "p")
            seeds = "—" if law else f"{r['seeds']} x {r['training_steps'] / 1e6:g} M"
            lines.append(f"| {STANCES[stance][2]} | {LABELS[name]} | {seeds} | {i50} | {gain} | "
                         f"{poi} | {pure} | {r['no_push_lost']} of {r['seeds'] * cells}{describe_failures(r.get('no_push_lost_by_failure', {}))} |")
    return "\n".join(lines) + "\n"


def plot_survival(report: dict[str, Any], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stances = list(report["results"])
    fig, axes = plt.subplots(1, len(stances), figsize=(5.5 * len(stances), 4), squeeze=False)
    for ax, stance in zip(axes[0], stances):
        imp = report["protocol"][stance]["impulses"]
        for k, (name, r) in enumerate(report["results"][stance].items()):
            sr = r["success_rate"]
            color = f"C{CONTROLLERS.index(name)}"
            ls = LINESTYLE[r["suite"]]
            ax.plot(imp, 100 * np.asarray(sr["rate"]), marker="o", ms=4, color=color, ls=ls,
                    label=f"{LABELS[name]} ({r['impulse_50']['iqm']:.2f} N·s, {r['seeds']} seed{'s' * (r['seeds'] > 1)})")
            ax.fill_between(imp, 100 * np.asarray(sr["low"]), 100 * np.asarray(sr["high"]), color=color, alpha=0.15, lw=0)
        ax.axhline(50, color="0.7", lw=0.8, ls="--")
        ax.set_title(f"NAO, {STANCES[stance][2]}")
        ax.set_xlabel("torso impulse (N·s, 0.1 s)")
        ax.set_ylabel("episodes survived (%), 95 % CI band")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, title="controller (50 % impulse, IQM); dotted: stepping, dashed: position drives", title_fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})  # no version stamp: same inputs, same bytes
    plt.close(fig)


def plot_impulses(report: dict[str, Any], path: Path) -> None:
    """Per stance, the 50 % impulse of every controller: the IQM over seeds with its 95 % stratified-
    bootstrap interval (a law: its value with the interval over the protocol's cells), each seed's own
    value as a dot, the suite's law as a thin line, and the LIP's ankle-strategy bound for the protocol's push (no
    step; `lip_ankle_bounds`)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stances = list(report["results"])
    rows = max(len(report["results"][s]) for s in stances)
    fig, axes = plt.subplots(1, len(stances), figsize=(6.8 * len(stances), 0.45 * rows + 1.6), squeeze=False)
    for ax, stance in zip(axes[0], stances):
        results = report["results"][stance]
        names = list(results)
        for k, name in enumerate(names):
            r, y = results[name], len(names) - 1 - k
            color = f"C{CONTROLLERS.index(name)}"
            law = name in LAWS
            c = r["impulse_50_episodes"] if law else r["impulse_50"]
            mid = c["value"] if law else c["iqm"]
            ax.plot([c["low"], c["high"]], [y, y], color=color, lw=6, alpha=0.35, solid_capstyle="butt")
            ax.plot([mid], [y], "|", color=color, ms=14, mew=2)
            if not law:
                ax.plot(r["impulse_50_per_seed"], [y] * len(r["impulse_50_per_seed"]), "o", color=color, ms=3.5,
                        mfc="none")
            else:
                ax.axvline(mid, color=color, lw=0.6, ls=LINESTYLE[r["suite"]], alpha=0.6)
        bound = report["protocol"][stance].get("lip_ankle_bound")
        title = f"NAO, {STANCES[stance][2]}"
        if bound:
            ax.axvline(bound["median"], color="0.3", lw=1, ls="-.")
            title += f"; dash-dot: LIP ankle bound, {bound['duration']:g} s push, {bound['median']:.2f} N·s"
        ax.set_yticks(range(len(names)), [f"{LABELS[n]} ({results[n]['seeds']})" if n not in LAWS else LABELS[n]
                                          for n in reversed(names)], fontsize=7)
        ax.set_xlabel("50 % impulse (N·s)")
        ax.set_title(title, fontsize=8.5)
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle("50 % impulse: bar, the 95 % CI (learned: stratified bootstrap over seeds, the IQM marked; laws: over "
                 "the protocol's cells); dots: the seeds; thin lines: the laws", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})  # no version stamp: same inputs, same bytes
    plt.close(fig)


def _curves_over_seeds(infos: list[dict], key: str, field: str):
    """Per-seed curves on a common grid of timesteps: (grid, mean, low, high); low/high: a 95 % percentile
    bootstrap interval of the mean over seeds (seeds resampled; seeded, so the plot is the same bytes)."""
    curves = [(np.array([e["timesteps"] for e in i.get(key, [])], float), np.array([e[field] for e in i.get(key, [])], float))
              for i in infos]
    curves = [c for c in curves if len(c[0])]
    if not curves:
        return None
    end = min(c[0][-1] for c in curves)
    grid = np.linspace(max(c[0][0] for c in curves), end, 100) if len(curves) > 1 else curves[0][0]
    ys = np.stack([np.interp(grid, t, y) for t, y in curves])
    rng = np.random.default_rng(7)
    boot = np.stack([ys[rng.integers(0, len(ys), len(ys))].mean(axis=0) for _ in range(1000)])
    lo, hi = np.percentile(boot, [2.5, 97.5], axis=0)
    return grid, ys.mean(axis=0), lo, hi


def training_trend(checkpoints: Path, fraction: float = 0.2) -> dict[str, dict[str, Any]]:
    """Per shipped learned setting with checkpoints: does its training curve still rise at the end of the
    budget? Per seed, the relative change of the mean training return (last 100 episodes, after each
    rollout) from the `fraction` of the budget before the last one to the last; its mean over seeds with a
    95 % bootstrap interval (seeds resampled). An interval above 0 says: train longer."""
    out = {}
    for stance in STANCES:
        for c, pattern in CHECKPOINT.items():
            name = pattern.format(STANCES[stance][1])
            dirs = seed_directories(checkpoints / name)
            if name in out or not dirs:
                continue
            changes, last = [], []
            for d in dirs:
                info = json.loads((d / "policy.json").read_text())
                t = np.array([e["timesteps"] for e in info.get("training_curve", [])], float)
                r = np.array([e["mean_return"] for e in info.get("training_curve", [])], float)
                if len(t) < 10:
                    continue
                end = float(info["total_timesteps"])
                prev = r[(t >= (1 - 2 * fraction) * end) & (t < (1 - fraction) * end)]
                tail = r[t >= (1 - fraction) * end]
                if len(prev) and len(tail):
                    changes.append(tail.mean() / prev.mean() - 1.0)
                    last.append(tail.mean())
            if not changes:
                continue
            ci = stats.bootstrap_statistic(np.array(changes)[:, None], lambda u: float(u.mean()),
                                           seed=5000 + sorted(CHECKPOINT).index(c))
            out[name] = {"seeds": len(changes), "final_return": float(np.mean(last)), "change": ci,
                         "rising_seeds": int(sum(x > 0 for x in changes)), "fraction": fraction}
    return out


def plot_learning_curves(checkpoints: Path, path: Path) -> None:
    """Per stance: the training episodes' mean return and length (last 100 episodes, after each rollout),
    mean over seeds with their range as a band, and the periodic deterministic evaluations (dots)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex="col")
    for col, stance in enumerate(STANCES):
        prefix = STANCES[stance][1]
        for c in CHECKPOINT:
            dirs = seed_directories(checkpoints / CHECKPOINT[c].format(prefix))
            if not dirs:
                continue
            infos = [json.loads((d / "policy.json").read_text()) for d in dirs]
            color = f"C{CONTROLLERS.index(c)}"
            n = f"{len(infos)} seed{'s' * (len(infos) > 1)}"
            for row, field, scale in ((0, "mean_return", 1.0), (1, "mean_length", 0.01)):
                cur = _curves_over_seeds(infos, "training_curve", field)
                if cur is not None:
                    t, mean, lo, hi = cur
                    ls = LINESTYLE[SUITE_OF[c]]
                    axes[row, col].plot(t / 1e6, scale * mean, color=color, lw=1.2, ls=ls, label=f"{LABELS[c]} ({n})")
                    if len(infos) > 1:
                        axes[row, col].fill_between(t / 1e6, scale * lo, scale * hi, color=color, alpha=0.15, lw=0)
            for info in infos:
                ev = info.get("evaluations", [])
                if ev:
                    axes[0, col].plot([e["timesteps"] / 1e6 for e in ev], [e["mean_return"] for e in ev], "o", ms=3,
                                      color=color, alpha=0.5)
        axes[0, col].set_title(f"{STANCES[stance][2]}: training under random pushes")
        axes[0, col].set_ylabel("mean episode return (dots: evaluations)")
        axes[1, col].set_ylabel("mean episode length (s)")
        axes[1, col].set_xlabel("environment steps (millions)")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})  # no version stamp: same inputs, same bytes
    plt.close(fig)


def evaluate(directories: list[Path], quick: bool = False, num_threads: int | None = 1,
             protocol_seed: int | None = None, env_kwargs: dict[str, Any] | None = None,
             jobs: int | None = 1, push_duration: float | None = None,
             push_body: str | None = None, impulse_top: float | None = None) -> list[dict[str, Any]]:
    """Policies outside the shipped set (a probe, a recipe trial) on the comparison's protocol of the
    stance their env trains: per policy directory (a seed's, or a setting's with its seeds), its 50 %
    impulse per seed, their interquartile mean and its gain over the law with 95 % stratified-bootstrap
    intervals, and the episodes lost with no push, beside the same figures of the law it rides on (the
    analytic base of its env and drive, residual 0). `protocol_seed`: the same protocol with other cells
    (robots, directions, push times), a validation set beside the reported one. `env_kwargs`: keywords
    that override the policies' own env keywords where they are evaluated (a deployment other than the
    training's, e.g. `{"residual_phases": ["balance"]}`: the policy acts in the one-foot balance only; or
    `{"lift_knee": 1.5, "lift_roll": 0.2, "arm_abduction": 1.0}`: a `NaoOneLeg-v3` policy on `-v4`'s task),
    the law beside it then meeting the same env. `jobs`: evaluations (one seed, or one law, through the
    protocol) at a time, each in its own process as in `compare` (None: one per core); the figures do not
    depend on it. `push_duration` (s), `push_body`: the protocol's pushes that long, on that body (pushes
    unlike the training's; the law meets the same ones); `impulse_top` (N·s): the impulse grids continued
    until they reach that (for pushes the standard grid's top would censor). Writes nothing."""
    jobs = jobs or os.cpu_count() or 1
    protos = protocols(quick, protocol_seed, push_duration, push_body, impulse_top)
    overrides = dict(env_kwargs or {})
    plan, rows, laws = [], [], {}  # laws: (env id, base keywords) -> index of its job in `plan`
    for d in directories:
        seeds = load_seeds(d)  # (a ValueError if there is none)
        p0 = seeds[0]
        stance = next(s for s, (env, *_) in STANCES.items() if p0.env_id.startswith(env + "-"))
        proto = protos[stance]
        first = len(plan)
        plan += [{"policy": str(p.directory), "overrides": overrides, "env_id": p.env_id, "protocol": proto,
                  "threads": num_threads} for p in seeds]
        # The law meets the deployment's env too: its base's keywords and the overrides (a zero residual
        # makes the policy's own keywords, e.g. `residual_phases`, moot; the task's, e.g. `lift_knee`, not).
        base_kwargs = {**law_kwargs(p0.env_kwargs), **overrides}
        key = (p0.env_id, json.dumps(base_kwargs, sort_keys=True))
        if key not in laws:
            laws[key] = len(plan)
            plan.append({"policy": None, "law_kwargs": base_kwargs, "env_id": p0.env_id, "protocol": proto,
                         "threads": num_threads})
        rows.append((d, seeds, stance, proto, range(first, first + len(seeds)), laws[key]))
    jobs = min(jobs, len(plan))
    if jobs > 1:
        _worker_init()
    results = dict(_run_evaluations(plan, jobs))
    out = []
    for d, seeds, stance, proto, seed_jobs, law_job in rows:
        p0 = seeds[0]
        runs = [results[i] for i in seed_jobs]
        figures = [seed_figures(r["survived"], proto) for r in runs]
        causes = lost_by_failure([outcome_matrix(r["failure"], proto)[0] for r in runs])
        law = seed_figures(results[law_job]["survived"], proto)
        row = {"directory": str(d), "stance": stance, "env_id": p0.env_id, "algorithm": p0.algorithm,
               "total_timesteps": [p.info.get("total_timesteps") for p in seeds],
               "impulse_50_per_seed": [f[0] for f in figures], "no_push_lost": [f[1] for f in figures],
               "no_push_lost_by_failure": causes, "law_impulse_50": law[0], "law_no_push_lost": law[1],
               "env_kwargs_override": overrides}
        row["iqm"] = stats.iqm(row["impulse_50_per_seed"], seed=0)
        row["gain"] = stats.ratio_iqm(row["impulse_50_per_seed"], law[0], seed=0)
        out.append(row)
        why = describe_failures(causes)
        print(f"[evaluate] {d}: {p0.algorithm} on {p0.env_id} ({STANCES[stance][2]}): 50 % impulse per seed "
              + ", ".join(f"{x:.2f}" for x in row["impulse_50_per_seed"]) + f" N·s (its law {law[0]:.2f}); "
              + f"IQM {_ci(row['iqm'], 'iqm')} N·s, {_ci(row['gain'], 'gain', '{:+.0f}', 100)} % over the law; "
              + "lost with no push " + ", ".join(map(str, row["no_push_lost"])) + f" of {proto.cells}{why} (its law {law[1]})",
              flush=True)
    return out


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--checkpoints", default=str(HERE / "checkpoints"), help="policy directories (default training/checkpoints)")
    p.add_argument("--out", default=str(HERE / "results"), help="where to write the table, JSON and plots")
    p.add_argument("--retrain", action="store_true",
                   help="first train every shipped setting x 5 seeds from scratch (sweep.py --shipped; resumable)")
    p.add_argument("--quick", action="store_true", help="a coarse protocol (3 impulses x 4 cells)")
    p.add_argument("--stance", choices=tuple(STANCES), action="append", help="only this stance (repeatable)")
    p.add_argument("--suite", choices=tuple(SUITES), action="append",
                   help="this suite of controllers (repeatable; default: all)")
    p.add_argument("--jobs", type=int, default=None,
                   help="evaluations (a seed or a law through a protocol) run at once, each in its own process (default: one per core; with --evaluate too)")
    p.add_argument("--threads", type=int, default=1, help="Rust threads of each evaluation's vector env (default 1)")
    p.add_argument("--evaluate", nargs="+", metavar="DIR",
                   help="instead: these policy directories on the protocol, beside their law (writes nothing but --json)")
    p.add_argument("--json", default=None, metavar="PATH",
                   help="with --evaluate: also write its rows (every figure printed, with the per-seed values) to PATH as JSON")
    p.add_argument("--env-kwargs", default=None, metavar="JSON",
                   help='with --evaluate: env keywords over the policies\' own, as a JSON object (e.g. \'{"residual_phases": ["balance"]}\')')
    p.add_argument("--protocol-seed", type=int, default=None,
                   help=f"the protocol's cells drawn from this seed (default {Protocol.seed}, the reported ones; 1: the "
                        f"validation cells the pre-set rules decide on; {FRESH_CELLS_SEED}: the fresh cells, "
                        f"training/results/fresh_cells/); without --evaluate only with an --out other than training/results")
    p.add_argument("--push-duration", type=float, default=None, metavar="S",
                   help="with --evaluate: every protocol push lasts S seconds, in (0, 1] (default 0.1, the training pushes')")
    p.add_argument("--push-body", default=None, metavar="NAME",
                   help="with --evaluate: the protocol pushes act on this link or frame of the NAO (default torso, the training pushes')")
    p.add_argument("--impulse-top", type=float, default=None, metavar="N",
                   help=f"with --evaluate: each stance's impulse grid continued at its spacing until it reaches N N·s, in (0, "
                        f"{MAX_IMPULSE_TOP:g}] (default: the comparison's grids, to 5 N·s on two feet and 3 on one foot)")
    a = p.parse_args(argv)
    for flag, v in (("--jobs", a.jobs), ("--threads", a.threads)):
        if v is not None and v < 1:
            p.error(f"{flag} must be at least 1, got {v}")
    cells = max(pr.cells for pr in _protocols(a.quick).values())  # the robots are seeded protocol_seed + cell
    if a.protocol_seed is not None and not 0 <= a.protocol_seed <= 2**64 - cells:
        p.error(f"--protocol-seed must be in [0, 2**64 - {cells}] (the robots of its {cells} cells are seeded from it on), got {a.protocol_seed}")
    if a.protocol_seed is not None and not a.evaluate and Path(a.out).resolve() == (HERE / "results").resolve():
        p.error("--protocol-seed writes the comparison to another --out than training/results (the reported "
                "comparison keeps its cells)")
    overrides = None
    if a.env_kwargs is not None:
        if not a.evaluate:
            p.error("--env-kwargs goes with --evaluate (the reported comparison evaluates where it trained)")
        try:
            overrides = json.loads(a.env_kwargs)
        except json.JSONDecodeError as e:
            p.error(f"--env-kwargs is not JSON: {e}")
        if not isinstance(overrides, dict):
            p.error(f"--env-kwargs must be a JSON object, got {a.env_kwargs!r}")
    if a.json is not None and not a.evaluate:
        p.error("--json goes with --evaluate (the comparison writes to --out)")
    for flag, v in (("--push-duration", a.push_duration), ("--push-body", a.push_body), ("--impulse-top", a.impulse_top)):
        if v is not None and not a.evaluate:
            p.error(f"{flag} goes with --evaluate (the reported comparison pushes as the training did)")
    if a.push_duration is not None and not 0.0 < a.push_duration <= MAX_PUSH_DURATION:
        p.error(f"--push-duration must be in (0, {MAX_PUSH_DURATION:g}] s, got {a.push_duration}")
    if a.impulse_top is not None and not 0.0 < a.impulse_top <= MAX_IMPULSE_TOP:
        p.error(f"--impulse-top must be in (0, {MAX_IMPULSE_TOP:g}] N·s, got {a.impulse_top}")
    if a.evaluate:
        dropped = sorted(set(overrides or {}) & set(TRAINING_PUSH_KEYWORDS))
        if dropped:
            p.error(f"--env-kwargs: {', '.join(dropped)} would change nothing: the protocol's scripted pushes "
                    "replace the random training pushes")
        # Every directory holds a policy, and the deployment's env (its keywords and the overrides) is
        # made once here, so that a bad directory, an unknown keyword or a bad value is a usage error
        # before any evaluation runs.
        import gymnasium as gym

        for d in a.evaluate:
            try:
                dirs = seed_directories(d)  # one seed's policy is enough to make the deployment's env
                first = load_policy(dirs[0]) if dirs else load_seeds(d)[0]  # (load_seeds raises: no policy in d)
                gym.make(first.env_id, **{**first.env_kwargs, **(overrides or {})}).close()
                if a.push_body is not None:  # the env's own check of a push body, as a usage error
                    gym.make(first.env_id, push_bodies=(a.push_body,)).close()
            except (TypeError, ValueError, FileNotFoundError) as e:
                p.error(f"--evaluate {d}: {e}")
        rows = evaluate([Path(d) for d in a.evaluate], quick=a.quick, num_threads=a.threads,
                        protocol_seed=a.protocol_seed, env_kwargs=overrides, jobs=a.jobs,
                        push_duration=a.push_duration, push_body=a.push_body, impulse_top=a.impulse_top)
        if a.json is not None:
            record = evaluation_record(rows, a.quick, a.protocol_seed, a.push_duration, a.push_body, a.impulse_top)
            Path(a.json).write_text(json.dumps(record, indent=1) + "\n")
        return
    if a.retrain:
        import sweep

        start = time.time()
        sweep.main(["--shipped", "--seeds", "0-4", "--out", a.checkpoints])
        print(f"[compare] retrained the shipped settings in {(time.time() - start) / 60:.1f} min", flush=True)
    compare(Path(a.checkpoints), Path(a.out), quick=a.quick, num_threads=a.threads, jobs=a.jobs,
            stances=tuple(a.stance) if a.stance else tuple(STANCES), suites=tuple(a.suite) if a.suite else DEFAULT_SUITES,
            protocol_seed=a.protocol_seed)


if __name__ == "__main__":
    main()
