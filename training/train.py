"""Trains a policy on a floatbase environment with Stable-Baselines3 (PPO, SAC; TQC from sb3-contrib), from a config file.

    python training/train.py training/configs/balance_torque_ppo.toml            # one run
    python training/train.py training/configs/balance_torque_ppo.toml --timesteps 20000 --out /tmp/x
    python training/train.py CONFIG --seed 2 --export-checkpoint training/runs/<name>/seed2 500000 --out DIR

A config (TOML, `training/configs/`) names the environment id and its keyword arguments, the algorithm,
its hyperparameters, the policy network, `VecNormalize`, the seed and the evaluation schedule; it may
`extends` another config file, whose values it overrides. A run trains on the native vector environment
(`floatbase.envs.SB3VecEnv`: Rust threads, GIL released) and writes to `training/runs/<name>/seed<k>/`
(one directory per seed, held by one process at a time): TensorBoard logs (`tb/`), periodic checkpoints
(`checkpoints/`), the evaluations (`evaluations.json`) and the final policy, exported to the directory of
`--out` (default `training/checkpoints/<name>/`) as `model.zip`, `normalization.json` (the observation
statistics) and `policy.json` (env id, keyword arguments, algorithm, budget, wall time, evaluations, the
training curve), which `training/policies.py` loads. A config's `snapshots = [steps, ...]` also exports
the policy on the way, to `<out>/at_<steps>/`, bit for bit what a run of that budget would export.

A residual policy starts as the analytic controller: the layer that outputs the action mean is
initialised to zero (residual policy learning: Silver et al. 2018; Johannink et al. 2019).
"""

from __future__ import annotations

import argparse
import contextlib
import copy
import json
import os
import platform
import sys
import time
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from policies import ALGORITHMS, algorithm_class  # noqa: E402
CONFIGS = HERE / "configs"
RUNS = HERE / "runs"
CHECKPOINTS = HERE / "checkpoints"

# The settings compare.py compares and the repository ships, five seeds each (`training/sweep.py --shipped`
# writes training/checkpoints/<name>/seed<k>/): the lecture's torque drives at 1 kHz (the residual on the QR
# law's torques and on its COG reference, both envs; on NaoBalance also with the capture-point stepping),
# and the NAO's position drives at 100 Hz (the residual on the law's targets; pure RL over the PD-held pose
# with the plan's feed-forward).
SHIPPED = (
    "one_leg_torque_ppo", "balance_torque_ppo", "one_leg_cog_ppo", "balance_cog_ppo",
    "balance_torque_stepping_ppo", "balance_cog_stepping_ppo",
    "one_leg_target_ppo", "balance_target_ppo", "one_leg_pose_ff_ppo", "balance_pose_ff_ppo",
)

TOP_KEYS = {"extends", "env_id", "env_kwargs", "algorithm", "total_timesteps", "seed", "num_envs", "num_threads",
            "torch_threads", "checkpoint_every", "normalize", "policy", "hyperparameters", "eval", "name", "snapshots",
            "curriculum"}
#: The keywords a config's `[curriculum]` ramps (the env's random pushes, `set_random_pushes`), besides `steps`.
CURRICULUM_KEYS = ("push_impulse", "push_interval", "push_probability")


def merge(base: dict, over: dict) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


def load_config(path: str | Path, _seen: tuple = ()) -> dict[str, Any]:
    """Reads a config, following `extends`; checks its keys and values (ValueError naming the problem)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"config {str(path)!r} " + ("is a directory, not a TOML file" if path.is_dir() else "does not exist"))
    if path.resolve() in _seen:
        raise ValueError(f"config {str(path)!r} extends itself")
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"config {str(path)!r} is not valid TOML: {e}") from None
    unknown = sorted(set(raw) - TOP_KEYS)
    if unknown:
        raise ValueError(f"config {str(path)!r}: unknown key(s) {unknown} (expected: {sorted(TOP_KEYS)})")
    if "extends" in raw:
        base = load_config(path.parent / raw.pop("extends"), _seen + (path.resolve(),))
        base.pop("name", None)
        raw = merge(base, raw)
    raw.setdefault("name", path.stem)
    return raw


def on_env_version(cfg: dict[str, Any], env_id: str) -> dict[str, Any]:
    """`cfg` on another version of its env (`floatbase/NaoOneLeg-v4` for a `floatbase/NaoOneLeg-v3` config): what
    a retrain on a new env version, or a probe of it, runs before the configs move to it. A `ValueError` if
    `env_id` is not a version of the config's env."""
    base = str(cfg["env_id"]).rpartition("-v")[0]
    name, _, version = str(env_id).rpartition("-v")
    if name != base or not version.isdigit():
        raise ValueError(f"env_id {env_id!r} is not a version of {cfg.get('name', 'the config')}'s env {cfg['env_id']!r} ({base}-v<N>)")
    return {**cfg, "env_id": str(env_id)}


def check_config(cfg: dict[str, Any]) -> None:
    for key in ("env_id", "algorithm", "total_timesteps", "num_envs"):
        if key not in cfg:
            raise ValueError(f"config {cfg.get('name')!r}: missing {key!r}")
    if cfg["algorithm"] not in ALGORITHMS:
        raise ValueError(f"config {cfg['name']!r}: algorithm must be one of {ALGORITHMS}, got {cfg['algorithm']!r}")
    if cfg.get("policy", {}).get("critic_burn_in") and cfg["algorithm"] == "PPO":
        raise ValueError(f"config {cfg['name']!r}: critic_burn_in is an option of SAC and TQC only")
    for key in ("total_timesteps", "num_envs"):
        v = cfg[key]
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            raise ValueError(f"config {cfg['name']!r}: {key} must be a positive integer, got {v!r}")
    cur = cfg.get("curriculum")
    if cur is not None:
        if not isinstance(cur, dict):
            raise ValueError(f"config {cfg['name']!r}: curriculum must be a table, got {cur!r}")
        unknown = sorted(set(cur) - {"steps", *CURRICULUM_KEYS})
        if unknown:
            raise ValueError(f"config {cfg['name']!r}: unknown curriculum key(s) {unknown} (expected: steps, "
                             f"{', '.join(CURRICULUM_KEYS)})")
        n = cur.get("steps")
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"config {cfg['name']!r}: curriculum steps must be a positive integer, got {n!r}")
        if not set(cur) & set(CURRICULUM_KEYS):
            raise ValueError(f"config {cfg['name']!r}: the curriculum names none of {CURRICULUM_KEYS}")
    marks = cfg.get("snapshots", [])
    if not isinstance(marks, list) or any(isinstance(m, bool) or not isinstance(m, int) or not 0 < m < cfg["total_timesteps"]
                                          for m in marks) or len(set(marks)) != len(marks):
        raise ValueError(f"config {cfg['name']!r}: snapshots must be distinct step counts between 0 and "
                         f"total_timesteps ({cfg['total_timesteps']}), got {marks!r}")


def curriculum_at(cfg: dict[str, Any], final: dict[str, Any], steps_done: int) -> dict[str, Any]:
    """The random pushes' keywords of the config's `[curriculum]` after `steps_done` training steps: each
    start value it gives ramped linearly to the env's own (`final`: the training env's configuration, from
    `env_kwargs` or the defaults) over its first `steps` steps, exactly the env's own from there on. Empty
    without a curriculum. (A ramp of the pushes, so that a policy meets the task before the pushes that
    make it risky; the evaluation env keeps the env's own pushes throughout.)"""
    cur = cfg.get("curriculum")
    if not cur:
        return {}
    f = min(1.0, steps_done / cur["steps"])
    out: dict[str, Any] = {}
    for k in CURRICULUM_KEYS:
        if k in cur:
            a, b = np.asarray(cur[k], float), np.asarray(final[k], float)
            if a.shape != b.shape:
                raise ValueError(f"config {cfg['name']!r}: curriculum {k} must have the shape of the env's "
                                 f"{final[k]!r}, got {cur[k]!r}")
            v = b if f >= 1.0 else a + f * (b - a)
            out[k] = [float(x) for x in v] if v.ndim else float(v)
    return out


def make_venv(cfg: dict[str, Any], num_envs: int, num_threads: int | None):
    from stable_baselines3.common.vec_env import VecMonitor

    import floatbase  # noqa: F401  (registers the environments)
    from floatbase.envs import SB3VecEnv

    return VecMonitor(SB3VecEnv(cfg["env_id"], num_envs=num_envs, num_threads=num_threads, **cfg.get("env_kwargs", {})))


def zero_last_layer(model, log_std_init: float | None = None) -> None:
    """The action-mean layer set to zero: the residual starts at 0, the policy at the analytic law. For
    SAC and TQC, whose log std is a network output (about 0 at initialisation: a std of 1, full-scale
    residual noise that fells the law in its first steps), also the log-std layer's weights, and its bias
    to `log_std_init` when given (as PPO's state-independent `log_std_init`)."""
    import torch

    on_policy = type(model).__name__ == "PPO"
    layer = model.policy.action_net if on_policy else model.policy.actor.mu
    with torch.no_grad():
        layer.weight.zero_()
        layer.bias.zero_()
        if not on_policy and log_std_init is not None:
            model.policy.actor.log_std.weight.zero_()
            model.policy.actor.log_std.bias.fill_(float(log_std_init))


class Evaluations:
    """SB3 EvalCallback hook: records each evaluation (return, length, survival) and prints a line."""

    def __init__(self, max_steps: int, out: Path, start: float):
        self.rows: list[dict[str, float]] = []
        self.max_steps, self.out, self.start = max_steps, out, start

    def __call__(self, callback) -> bool:
        returns = np.asarray(callback.evaluations_results[-1], float)
        lengths = np.asarray(callback.evaluations_length[-1], float)
        row = {"timesteps": int(callback.num_timesteps), "wall_time": time.time() - self.start,
               "mean_return": float(returns.mean()), "std_return": float(returns.std()),
               "mean_length": float(lengths.mean()), "survival": float((lengths >= self.max_steps).mean())}
        self.rows.append(row)
        self.out.write_text(json.dumps(self.rows, indent=1))
        print(f"[eval] {row['timesteps']:>9d} steps  return {row['mean_return']:8.1f} +- {row['std_return']:6.1f}  "
              f"length {row['mean_length']:6.0f}  survived {row['survival']:.0%}  ({row['wall_time']:.0f} s)", flush=True)
        return True


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{os.cpu_count()} cores, {cpu}, {platform.system()}"


def hyperparameters(cfg: dict[str, Any]) -> dict[str, Any]:
    """The config's `[hyperparameters]` as the algorithm's keyword arguments: the string "none" is None
    (TOML has no null; e.g. `target_kl = "none"` turns PPO's KL stop off, SB3's own default)."""
    return {k: None if v == "none" else v for k, v in cfg.get("hyperparameters", {}).items()}


def build(cfg: dict[str, Any], run_dir: Path | None = None, resume: tuple[int, Path, Path] | None = None):
    """The model (zero-initialised residual if asked), its VecNormalize'd vector env and the eval env; with
    `resume` = (steps, model.zip, vecnormalize.pkl) of a periodic checkpoint, the model and the
    normalisation statistics as they were there."""
    import torch
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import VecNormalize

    check_config(cfg)
    torch.set_num_threads(int(cfg.get("torch_threads", 1)))
    set_random_seed(int(cfg["seed"]))
    norm = cfg.get("normalize", {})
    venv = make_venv(cfg, cfg["num_envs"], cfg.get("num_threads"))
    venv.seed(int(cfg["seed"]) + (resume[0] if resume else 0))  # a resumed run starts fresh episodes
    if cfg.get("curriculum"):  # the first episodes (reset when learning starts) meet the curriculum's pushes
        venv.env_method("set_random_pushes", **curriculum_at(cfg, venv.get_attr("config")[0], resume[0] if resume else 0))
    if resume:
        venv = VecNormalize.load(str(resume[2]), venv)
    else:
        venv = VecNormalize(venv, norm_obs=norm.get("obs", True), norm_reward=norm.get("reward", True),
                            clip_obs=norm.get("clip_obs", 10.0), gamma=norm.get("gamma", 0.99))
    ev = cfg.get("eval", {})
    eval_env = VecNormalize(make_venv(cfg, min(int(ev.get("episodes", 8)), 8), 1), training=False, norm_reward=False,
                            norm_obs=norm.get("obs", True), clip_obs=norm.get("clip_obs", 10.0))
    eval_env.seed(int(ev.get("seed", 10_000)))
    pol = cfg.get("policy", {})
    policy_kwargs = {"net_arch": list(pol.get("net_arch", [128, 128]))}
    if "log_std_init" in pol and cfg["algorithm"] == "PPO":  # SAC's and TQC's: the log-std layer's bias
        policy_kwargs["log_std_init"] = float(pol["log_std_init"])
    algo = algorithm_class(cfg["algorithm"])
    if resume:
        model = algo.load(str(resume[1]), env=venv, device="cpu",
                          tensorboard_log=str(run_dir / "tb") if run_dir is not None else None)
        model.set_random_seed(int(cfg["seed"]) + resume[0])
        return model, venv, eval_env
    model = algo("MlpPolicy", venv, seed=int(cfg["seed"]), device="cpu", verbose=0, policy_kwargs=policy_kwargs,
                 tensorboard_log=str(run_dir / "tb") if run_dir is not None else None,
                 **hyperparameters(cfg))
    if pol.get("zero_init_last_layer", False):
        zero_last_layer(model, pol.get("log_std_init"))
    return model, venv, eval_env


def resume_point(cfg: dict[str, Any], run_dir: Path) -> tuple[int, Path, Path] | None:
    """The last periodic checkpoint (steps, model, normalisation statistics) in `run_dir` of an unfinished
    run of this very config (`run_dir/config.json` equal to `cfg`, budget and seed included), or None. PPO
    only: SAC's checkpoints keep no replay buffer, so an interrupted SAC run starts over."""
    if cfg["algorithm"] != "PPO" or run_config(run_dir) != _as_json(cfg) or (Path(run_dir) / "finished.json").is_file():
        return None
    best = None
    for z in (Path(run_dir) / "checkpoints").glob(f"{cfg['name']}_*_steps.zip"):
        steps = z.stem.rsplit("_", 2)[-2]
        if not steps.isdigit():
            continue
        _, pkl = checkpoint_files(run_dir, cfg["name"], int(steps))
        if pkl.is_file() and int(steps) < cfg["total_timesteps"] and (best is None or int(steps) > best[0]):
            best = (int(steps), z, pkl)
    return best


def checkpoint_files(run_dir: Path, name: str, steps: int) -> tuple[Path, Path]:
    """The model and the VecNormalize statistics of `run_dir`'s periodic checkpoint at `steps`, as SB3's
    CheckpointCallback (`name_prefix=name`, `save_vecnormalize`) names them."""
    folder = Path(run_dir) / "checkpoints"
    return folder / f"{name}_{steps}_steps.zip", folder / f"{name}_vecnormalize_{steps}_steps.pkl"


def run_config(run_dir: Path) -> dict[str, Any] | None:
    """The config `run_dir` was trained with (its `config.json`), or None if it has none (or no readable one)."""
    try:
        return json.loads((Path(run_dir) / "config.json").read_text())
    except (OSError, ValueError):
        return None


def _as_json(cfg: dict[str, Any]) -> Any:
    return json.loads(json.dumps(cfg))  # as config.json holds it (tuples as lists)


def train(cfg: dict[str, Any], out: Path | None = None, timesteps: int | None = None, seed: int | None = None,
          progress: bool = True, run_dir: Path | None = None, resume: bool = True) -> Path:
    """Trains one config; returns the directory of the exported policy. `run_dir` (default
    `training/runs/<name>/seed<k>/`, one per seed, as `sweep.py` lays its trials out) holds the run's
    periodic checkpoints, evaluations and TensorBoard logs; one process at a time may use it (a second
    gets a RuntimeError). With `resume` (the default) an interrupted run of the same config in the same
    `run_dir` goes on from its last periodic checkpoint (`checkpoint_every` steps) instead of starting
    over: the steps before it are not retrained, and policy.json's `resumed_from` lists where it picked up
    (such a run is not bit for bit the uninterrupted one: its episodes after the checkpoint start afresh).

    The config's `snapshots` (step counts below the budget; with `timesteps` below the config's, those it
    still reaches) export the policy on the way, to
    `<out>/at_<steps>/`, where a run of that budget ends (after the update of the rollout that reaches
    it): its model and normalisation are those of a run of that budget bit for bit, so one run gives a
    setting at both budgets (pure RL at the residuals' budget, for a comparison at equal steps)."""
    cfg = copy.deepcopy(cfg)
    if timesteps is not None:
        cfg["total_timesteps"] = int(timesteps)
        if "snapshots" in cfg:  # a shorter run than the config's: the snapshots it no longer reaches go
            cfg["snapshots"] = [m for m in cfg["snapshots"] if m < cfg["total_timesteps"]]
    if seed is not None:
        cfg["seed"] = int(seed)
    check_config(cfg)
    name = cfg["name"]
    out = Path(out) if out is not None else CHECKPOINTS / name
    run_dir = Path(run_dir) if run_dir is not None else RUNS / name / f"seed{cfg['seed']}"
    run_dir.mkdir(parents=True, exist_ok=True)
    with _exclusive(run_dir):
        return _train(cfg, out, progress, run_dir, resume)


@contextlib.contextmanager
def _exclusive(run_dir: Path):
    """Holds `run_dir` for one process: two runs in one directory would delete each other's checkpoints
    and read each other's logs."""
    import fcntl

    with open(run_dir / ".lock", "w") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RuntimeError(f"{str(run_dir)!r} is in use by another training run (give each run its own run_dir)") from None
        try:
            yield
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)


def _train(cfg: dict[str, Any], out: Path, progress: bool, run_dir: Path, resume: bool) -> Path:
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback

    name = cfg["name"]
    point = resume_point(cfg, run_dir) if resume else None
    done = point[0] if point else 0
    progress_file = run_dir / "progress.json"  # per checkpoint: wall time so far, the resumes before it
    history = json.loads(progress_file.read_text()) if point and progress_file.is_file() else {}
    at = history.get(str(done), {"wall": 0.0, "resumed_from": []})
    resumed_from = at["resumed_from"] + ([done] if point else [])
    if not point:
        for stale in (run_dir / "checkpoints").glob("*"):
            stale.unlink()  # another config's or a finished run's: not this run's
        (run_dir / "finished.json").unlink(missing_ok=True)
    (run_dir / "config.json").write_text(json.dumps(cfg, indent=1))
    model, venv, eval_env = build(cfg, run_dir, point)
    max_steps = int(venv.get_attr("config")[0]["max_episode_steps"])
    ev = cfg.get("eval", {})
    start = time.time() - at["wall"]
    log = Evaluations(max_steps, run_dir / "evaluations.json", start)
    if point and log.out.is_file():
        log.rows = [r for r in json.loads(log.out.read_text()) if r["timesteps"] <= done]
    every = max(int(ev.get("every", 100_000)) // cfg["num_envs"], 1)
    ckpt = max(int(cfg.get("checkpoint_every", 250_000)) // cfg["num_envs"], 1)
    evaluation = EvalCallback(eval_env, n_eval_episodes=int(ev.get("episodes", 8)), eval_freq=every,
                              deterministic=True, verbose=0, callback_after_eval=_Hook(log), log_path=str(run_dir))
    checkpoint = CheckpointCallback(ckpt, str(run_dir / "checkpoints"), name_prefix=name, save_vecnormalize=True)
    record = _Progress(ckpt, progress_file, history, start, resumed_from)
    burn_in = int(cfg.get("policy", {}).get("critic_burn_in", 0))
    steps = _GradientSteps()
    snapshots = _Snapshots(cfg, venv, out, log, start, run_dir, resumed_from, done, steps.rows)
    extra = ([_BurnIn(burn_in)] if burn_in else []) + ([_Curriculum(cfg, venv, eval_env.get_attr("config")[0])]
                                                      if cfg.get("curriculum") else [])
    callbacks = CallbackList([evaluation, checkpoint, record, steps, snapshots] + extra)
    for c in (evaluation, checkpoint, record):
        c.n_calls = done // cfg["num_envs"]  # the schedules go on where they were
    print(f"[train] {name}: {cfg['algorithm']} on {cfg['env_id']} {cfg.get('env_kwargs', {})}, "
          f"{cfg['total_timesteps']} steps, {cfg['num_envs']} envs, seed {cfg['seed']}"
          + (f"; resuming from the checkpoint at {done} steps" if point else ""), flush=True)
    model.learn(cfg["total_timesteps"] - done, callback=callbacks, progress_bar=progress, tb_log_name="run",
                reset_num_timesteps=not point)
    wall = time.time() - start
    if not log.rows or log.rows[-1]["timesteps"] != model.num_timesteps:
        # A last evaluation at the end of the budget, so the learning curve ends where training did.
        evaluation.eval_freq = 1
        evaluation.on_step()
    model.logger.close() if hasattr(model.logger, "close") else None  # flush TensorBoard
    export(model, venv, cfg, out, wall, log.rows, run_dir, resumed_from, gradient_steps=steps.rows)
    (run_dir / "finished.json").write_text(json.dumps({"timesteps": int(model.num_timesteps), "policy": str(out)}))
    print(f"[train] {name}: done in {wall:.0f} s, policy in {out}", flush=True)
    venv.close()
    eval_env.close()
    return out


def _Snapshots(cfg: dict[str, Any], venv, out: Path, log: "Evaluations", start: float, run_dir: Path,
               resumed_from: list[int], done: int = 0, gradient_steps: list[dict] | None = None):
    """Exports the policy at each of the config's `snapshots` as a run of that budget ends: at the start of
    the first rollout after the budget is reached (SB3's loop stops there: the steps of that rollout, its
    update), so the model and normalisation are that run's. Its policy.json is that run's config (budget
    `steps`, no snapshots) with `snapshot_of` the whole run's budget; its evaluations and training curve
    are the run's up to there (a run of that budget adds one evaluation at its very end). A run resumed
    from a checkpoint at `done` steps exports only the snapshots after it: those before were exported
    before the interruption (a resumed snapshot is, like the run, not bit for bit the uninterrupted one)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Snapshots(BaseCallback):
        def __init__(self):
            super().__init__()
            self.todo = sorted(m for m in cfg.get("snapshots", []) if m > done)

        def _on_rollout_start(self) -> None:
            while self.todo and self.model.num_timesteps >= self.todo[0]:
                mark = self.todo.pop(0)
                at = {k: v for k, v in cfg.items() if k != "snapshots"}
                at["total_timesteps"] = mark
                rows = [r for r in log.rows if r["timesteps"] <= self.model.num_timesteps]
                for fmt in self.model.logger.output_formats:  # the curve so far, on disk
                    if hasattr(fmt, "writer"):
                        fmt.writer.flush()
                export(self.model, venv, at, out / f"at_{mark}", time.time() - start, rows, run_dir,
                       resumed_from, snapshot_of=int(cfg["total_timesteps"]), gradient_steps=gradient_steps)

        def _on_step(self) -> bool:
            return True

    return Snapshots()


def _BurnIn(steps: int):
    """SAC and TQC: the actor is held where it starts (the analytic law, a small residual noise) for the
    first `steps` environment steps, while the critics learn its values from its own transitions; then it
    trains. (Without it the actor follows a critic that knows nothing yet, and the residual fells the law
    before the critic has seen the law keep the robot up.) The entropy temperature adapts throughout."""
    from stable_baselines3.common.callbacks import BaseCallback

    class BurnIn(BaseCallback):
        def _on_training_start(self) -> None:
            self.model.policy.actor.requires_grad_(self.model.num_timesteps >= steps)

        def _on_step(self) -> bool:
            if self.model.num_timesteps >= steps:
                self.model.policy.actor.requires_grad_(True)
            return True

    return BurnIn()


def _GradientSteps():
    """PPO: the optimiser steps each update took (`rows`: `{timesteps, steps, of}`, `timesteps` the end of
    the rollout the update learned from, `of` its `n_epochs` x minibatches), counted by a hook on the
    optimiser's step: fewer than `of` when the update stopped early on `target_kl` (SB3 stops an epoch,
    and the update, at the first minibatch whose approximate KL exceeds 1.5 x `target_kl`). Nothing for
    SAC and TQC, whose updates are a fixed number of steps."""
    from stable_baselines3.common.callbacks import BaseCallback

    class GradientSteps(BaseCallback):
        def __init__(self):
            super().__init__()
            self.rows: list[dict] = []
            self.count = 0
            self.at: int | None = None  # the end of the last rollout, whose update is not counted yet
            self.of: int | None = None  # steps a full update takes (PPO only)

        def _on_training_start(self) -> None:
            if type(self.model).__name__ != "PPO":
                return
            m = self.model
            self.of = int(m.n_epochs * -(-m.n_steps * m.n_envs // m.batch_size))
            m.policy.optimizer.register_step_post_hook(self._count)

        def _count(self, *_) -> None:
            self.count += 1

        def _record(self) -> None:
            if self.at is not None and self.of is not None:
                self.rows.append({"timesteps": self.at, "steps": self.count, "of": self.of})
            self.count = 0

        def _on_rollout_start(self) -> None:
            self._record()
            self.at = None

        def _on_rollout_end(self) -> None:
            self.at = int(self.model.num_timesteps)

        def _on_training_end(self) -> None:
            self._record()

        def _on_step(self) -> bool:
            return True

    return GradientSteps()


def _Curriculum(cfg: dict[str, Any], venv, final: dict[str, Any]):
    """Sets the training env's random pushes to `curriculum_at` the steps done at the start of each rollout
    (`final`: the env's own configuration, which the evaluation env keeps)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Curriculum(BaseCallback):
        def _on_rollout_start(self) -> None:
            venv.env_method("set_random_pushes", **curriculum_at(cfg, final, self.model.num_timesteps))

        def _on_step(self) -> bool:
            return True

    return Curriculum()


def _Progress(every: int, path: Path, history: dict, start: float, resumed_from: list[int]):
    """Records at each periodic checkpoint the wall time so far and the resumes before it (what a resumed
    run's policy.json reports)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Progress(BaseCallback):
        def _on_step(self) -> bool:
            if self.n_calls % every == 0:
                history[str(self.num_timesteps)] = {"wall": time.time() - start, "resumed_from": resumed_from}
                path.write_text(json.dumps(history, indent=1))
            return True

    return Progress()


def _Hook(log: Evaluations):
    from stable_baselines3.common.callbacks import BaseCallback

    class Hook(BaseCallback):
        def _on_step(self) -> bool:
            return log(self.parent)

    return Hook()


def training_curve(run_dir: Path, tb_dir: str | Path | None = None, upto: int | None = None) -> list[dict[str, float]]:
    """The mean return and length of the last 100 training episodes after each rollout (TensorBoard), from
    `tb_dir` (the run's own log directory) or else the newest `run_*` under `run_dir/tb`; up to `upto` steps."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    runs = [Path(tb_dir)] if tb_dir is not None else sorted((Path(run_dir) / "tb").glob("run_*"), key=lambda p: p.stat().st_mtime)
    if not runs:
        return []
    acc = EventAccumulator(str(runs[-1]), size_guidance={"scalars": 0})
    acc.Reload()
    tags = acc.Tags()["scalars"]
    if "rollout/ep_rew_mean" not in tags:
        return []
    lengths = {e.step: e.value for e in acc.Scalars("rollout/ep_len_mean")} if "rollout/ep_len_mean" in tags else {}
    return [{"timesteps": int(e.step), "mean_return": round(float(e.value), 3),
             "mean_length": round(float(lengths.get(e.step, float("nan"))), 2)} for e in acc.Scalars("rollout/ep_rew_mean")
            if upto is None or e.step <= upto]


#: The optimiser's statistics of each update that SB3 logs (TensorBoard tag `train/<name>`), which
#: `update_statistics` keeps: how far each update moved the policy (PPO: the approximate KL against its
#: `target_kl`, the share of clipped ratios), how well the critic predicts the returns, the action noise.
UPDATE_TAGS = ("approx_kl", "clip_fraction", "explained_variance", "std", "entropy_loss", "value_loss")


def update_statistics(tb_dir: str | Path | None, upto: int | None = None) -> list[dict[str, float]]:
    """Per update the `UPDATE_TAGS` the run's TensorBoard log holds, at the step count SB3 logs them with
    (that of the rollout after the update: the update on the rollout that ended at N − n_steps·num_envs
    is logged at N, and the last update of a run is not logged), up to `upto` steps; empty without a log.
    PPO logs them all; SAC and TQC log other statistics, of these at most `std`."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    if tb_dir is None or not Path(tb_dir).is_dir():
        return []
    acc = EventAccumulator(str(tb_dir), size_guidance={"scalars": 0})
    acc.Reload()
    tags = [t for t in UPDATE_TAGS if f"train/{t}" in acc.Tags()["scalars"]]
    rows: dict[int, dict[str, float]] = {}
    for t in tags:
        for e in acc.Scalars(f"train/{t}"):
            if upto is None or e.step <= upto:
                rows.setdefault(int(e.step), {"timesteps": int(e.step)})[t] = round(float(e.value), 5)
    return [rows[k] for k in sorted(rows)]


def export(model, venv, cfg: dict[str, Any], out: Path, wall: float, evaluations: list[dict],
           run_dir: Path | None = None, resumed_from: list[int] | None = None,
           exported_from: dict[str, Any] | None = None, snapshot_of: int | None = None,
           gradient_steps: list[dict] | None = None) -> None:
    """Writes model.zip, normalization.json and policy.json (what `policies.load_policy` reads). The
    training curve is read from the model's own TensorBoard run (so never another run's in `run_dir`);
    `gradient_steps`: `_GradientSteps`' rows so far."""
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip", exclude=["replay_buffer"])
    rms = venv.obs_rms
    (out / "normalization.json").write_text(json.dumps({
        "normalize_obs": bool(venv.norm_obs), "clip_obs": float(venv.clip_obs), "epsilon": float(venv.epsilon),
        "mean": rms.mean.tolist(), "var": rms.var.tolist()}))
    (out / "policy.json").write_text(json.dumps({
        "name": cfg["name"], "env_id": cfg["env_id"], "env_kwargs": cfg.get("env_kwargs", {}),
        "algorithm": cfg["algorithm"], "total_timesteps": int(model.num_timesteps), "seed": cfg["seed"],
        "wall_time_s": round(wall, 1), "machine": machine(), **({"resumed_from": resumed_from} if resumed_from else {}),
        **({"exported_from": exported_from} if exported_from else {}),
        **({"snapshot_of": snapshot_of} if snapshot_of else {}),
        "config": cfg, "evaluations": evaluations,
        "training_curve": training_curve(run_dir, _tb_dir(model), upto=int(model.num_timesteps)) if run_dir is not None else [],
        "updates": update_statistics(_tb_dir(model), upto=int(model.num_timesteps)) if run_dir is not None else [],
        "gradient_steps": list(gradient_steps or []),
        "versions": versions()}, indent=1))


def _tb_dir(model) -> str | None:
    """The TensorBoard directory SB3's logger writes this model's run to, if it has one."""
    logger = getattr(model, "_logger", None)
    return (logger.get_dir() or None) if logger is not None else None


def export_checkpoint(run_dir: Path, steps: int, out: Path, cfg: dict[str, Any] | None = None) -> Path:
    """Exports the periodic checkpoint of `run_dir` at `steps` (model and VecNormalize statistics) as a
    policy directory `load_policy` reads, so `compare.py --evaluate` scores a run part of the way through
    its budget. `cfg`: the run's config (default its `config.json`; a `cfg` other than that is refused).
    policy.json's `total_timesteps` is the checkpoint's; its `exported_from` names the run and the step."""
    import pickle

    run_dir, out = Path(run_dir), Path(out)
    saved = run_config(run_dir)
    if cfg is None:
        if saved is None:
            raise ValueError(f"{str(run_dir / 'config.json')!r} is missing: pass the run's config")
        cfg = saved
    elif saved is not None and saved != _as_json(cfg):
        raise ValueError(f"{run_dir} was trained with another config than {cfg['name']!r} (its seed?)")
    zip_path, pkl_path = checkpoint_files(run_dir, cfg["name"], int(steps))
    for f in (zip_path, pkl_path):
        if not f.is_file():
            raise ValueError(f"no checkpoint at {steps} steps: {str(f)!r} is missing")
    model = algorithm_class(cfg["algorithm"]).load(str(zip_path), device="cpu")
    with open(pkl_path, "rb") as f:
        norm = pickle.load(f)  # VecNormalize without its env: only its statistics are read
    export(model, norm, cfg, out, 0.0, [], exported_from={"run": str(run_dir), "steps": int(steps)})
    return out


def versions() -> dict[str, str]:
    import gymnasium
    import stable_baselines3
    import torch

    import floatbase

    return {"floatbase": floatbase.__version__, "stable_baselines3": stable_baselines3.__version__,
            "torch": torch.__version__, "gymnasium": gymnasium.__version__, "numpy": np.__version__,
            "python": platform.python_version()}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("config", help="a config file (training/configs/*.toml); every shipped setting x seeds: sweep.py --shipped")
    p.add_argument("--export-checkpoint", nargs=2, metavar=("RUN_DIR", "STEPS"),
                   help="train nothing: export RUN_DIR's periodic checkpoint at STEPS (trained with this config) to --out")
    p.add_argument("--timesteps", type=int, help="override total_timesteps")
    p.add_argument("--seed", type=int, help="override the seed")
    p.add_argument("--out", help="where to export the policy (default training/checkpoints/<name>/)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    a = p.parse_args(argv)
    if a.timesteps is not None and a.timesteps < 1:
        p.error(f"--timesteps must be a positive step count, got {a.timesteps}")
    if a.seed is not None and a.seed < 0:
        p.error(f"--seed must be >= 0, got {a.seed}")
    try:
        cfg = load_config(a.config)
        check_config(cfg)
    except ValueError as e:
        p.error(str(e))
    if a.export_checkpoint:
        if a.out is None:
            p.error("--export-checkpoint needs --out")
        run_dir, steps = a.export_checkpoint
        if not steps.isdigit():
            p.error(f"--export-checkpoint: STEPS must be a step count, got {steps!r}")
        if a.seed is not None:
            cfg["seed"] = a.seed
        try:
            print(export_checkpoint(Path(run_dir), int(steps), Path(a.out), cfg))
        except ValueError as e:
            p.error(str(e))
        return
    train(cfg, out=a.out, timesteps=a.timesteps, seed=a.seed, progress=not a.no_progress)


if __name__ == "__main__":
    main()
