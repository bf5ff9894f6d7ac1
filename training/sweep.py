"""Configs x seeds as Ray Tune trials: the multi-seed training of the comparison, resumable.

    python training/sweep.py balance_torque_ppo one_leg_cog_ppo --seeds 0-4     # 10 trials, 1 CPU each
    python training/sweep.py --shipped --seeds 0-4                              # every shipped setting
    python training/sweep.py one_leg_cog_ppo --seeds 0,1 --timesteps 20000 --out /tmp/sweep
    python training/sweep.py ... --address auto                                 # an existing Ray cluster
    python training/sweep.py --shipped --status                                 # what is done, what is left
    python training/sweep.py one_leg_cog_ppo --env-id floatbase/NaoOneLeg-v3 --out training/staging  # a new env version

Each trial is one `train.py` run (`train.train`: the config's algorithm, env and budget, with the trial's
seed) on one CPU (one Rust thread, one torch thread), and exports its policy where `load_policy` finds it:
`<out>/<setting>/seed<k>/` (`model.zip`, `normalization.json`, `policy.json`; default out:
`training/checkpoints/`). Its TensorBoard logs and periodic checkpoints go to `training/runs/<setting>/
seed<k>/`, Ray's own records to `training/runs/ray/`.

Resumable: a trial whose `policy.json` already records the full budget is not run again, so a sweep cut
short (a session's end) continues where it stopped when the same command is given again, and finished
trials can be committed as they complete. A trial cut short goes on from its last periodic checkpoint
in `training/runs/<setting>/seed<k>/` (every 250 k steps; `train.resume_point`: same config, PPO), so a
session's end loses at most that much of it; its `policy.json` lists where it was resumed.

Ray is an optional dependency (`pip install -e ".[sweep]"`; `scripts/setup.sh` installs it). With
`--address`, `ray.init(address=...)` joins an existing cluster: then `--out` must be a path every node
sees (a shared file system), since each trial writes its policy where it runs.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import train  # noqa: E402


def parse_seeds(text: str) -> list[int]:
    """`"0-4"` -> [0, 1, 2, 3, 4]; `"0,2,7"` -> [0, 2, 7]; ranges and lists combine (`"0-2,9"`)."""
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        try:
            if "-" in part:
                lo, hi = (int(x) for x in part.split("-", 1))
                if hi < lo:
                    raise ValueError
                seeds.extend(range(lo, hi + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise ValueError(f"seeds must be integers or ranges like 0-4, separated by commas; got {text!r}") from None
    if not seeds or min(seeds) < 0 or len(set(seeds)) != len(seeds):
        raise ValueError(f"seeds must be distinct non-negative integers, got {text!r}")
    return seeds


def trial_dir(out: Path, setting: str, seed: int) -> Path:
    return Path(out) / setting / f"seed{seed}"


def is_finished(directory: Path, budget: int, env_id: str | None = None) -> bool:
    """A trial is finished when its exported policy records at least the budget's steps (and, given
    `env_id`, was trained on that env: a policy of another version of it is not this trial)."""
    meta = Path(directory) / "policy.json"
    if not (meta.is_file() and (Path(directory) / "model.zip").is_file()):
        return False
    try:
        info = json.loads(meta.read_text())
        return int(info.get("total_timesteps", 0)) >= budget and (env_id is None or info.get("env_id") == env_id)
    except (ValueError, TypeError):
        return False


def trial_config(setting: str, env_id: str | None = None) -> dict[str, Any]:
    """A setting's config (`configs/<setting>.toml`), checked; with `env_id`, on that version of its env
    instead of the config's (`floatbase/NaoOneLeg-v3` for a `floatbase/NaoOneLeg-v2` config): what a
    retrain on a new env version runs before the configs move to it."""
    cfg = train.load_config(train.CONFIGS / f"{setting}.toml")
    if env_id is not None:
        cfg = train.on_env_version(cfg, env_id)
    train.check_config(cfg)
    return cfg


def plan(settings: list[str], seeds: list[int], out: Path, timesteps: int | None = None,
         env_id: str | None = None) -> list[dict[str, Any]]:
    """The sweep's trials, each `{setting, seed, timesteps, env_id, out, finished}`, in a fixed order
    (`env_id`: see `trial_config`)."""
    trials = []
    for setting in settings:
        cfg = trial_config(setting, env_id)
        budget = int(timesteps if timesteps is not None else cfg["total_timesteps"])
        for seed in seeds:
            d = trial_dir(out, setting, seed)
            trials.append({"setting": setting, "seed": seed, "timesteps": budget, "env_id": cfg["env_id"], "out": str(d),
                           "finished": is_finished(d, budget, cfg["env_id"])})
    return trials


def status(trials: list[dict[str, Any]], cpus: int = 2) -> dict[str, Any]:
    """What a sweep has done and what is left, from the trials' exported `policy.json`: per setting the
    finished seeds and their wall times; the core-hours spent, and the wall time of the whole sweep from
    scratch on `cpus` cores, one trial per core (a setting's unfinished trials counted at the mean of its
    finished ones; a setting with none at the mean of all finished trials)."""
    rows: dict[str, dict[str, Any]] = {}
    for t in trials:
        r = rows.setdefault(t["setting"], {"seeds": [], "finished": [], "wall_s": []})
        r["seeds"].append(t["seed"])
        if t["finished"]:
            r["finished"].append(t["seed"])
            r["wall_s"].append(float(json.loads((Path(t["out"]) / "policy.json").read_text())["wall_time_s"]))
    walls = [w for r in rows.values() for w in r["wall_s"]]
    overall = sum(walls) / len(walls) if walls else float("nan")
    total = 0.0
    for r in rows.values():
        mean = sum(r["wall_s"]) / len(r["wall_s"]) if r["wall_s"] else overall
        r["mean_wall_s"] = mean
        total += mean * len(r["seeds"])
    return {"settings": rows, "spent_core_h": sum(walls) / 3600, "from_scratch_core_h": total / 3600,
            "from_scratch_wall_h": total / 3600 / cpus, "cpus": cpus,
            "left": sum(len(r["seeds"]) - len(r["finished"]) for r in rows.values())}


def print_status(report: dict[str, Any]) -> None:
    print("| setting | seeds finished | mean wall time per trial (min) |\n|---|---|---|")
    for name, r in report["settings"].items():
        print(f"| `{name}` | {len(r['finished'])} of {len(r['seeds'])} | {r['mean_wall_s'] / 60:.1f} |")
    print(f"\n{report['left']} trial(s) left; spent {report['spent_core_h']:.2f} core-h; the whole sweep from scratch "
          f"≈ {report['from_scratch_core_h']:.2f} core-h = {report['from_scratch_wall_h']:.2f} h of wall time on "
          f"{report['cpus']} cores (one trial per core)", flush=True)


def _run_trial(config: dict[str, Any]) -> None:
    """The Ray Tune function trainable: one training run, its final evaluation reported to Tune."""
    from ray import tune

    spec = config["spec"]
    sys.path.insert(0, spec["training_dir"])
    import train as train_module  # the worker process imports it afresh

    cfg = train_module.load_config(Path(spec["training_dir"]) / "configs" / f"{spec['setting']}.toml")
    cfg["env_id"] = spec["env_id"]  # the config's, or the version the sweep was given (checked in `plan`)
    out = train_module.train(cfg, out=Path(spec["out"]), timesteps=spec["timesteps"], seed=spec["seed"],
                             progress=False, run_dir=Path(spec["runs_dir"]) / spec["setting"] / f"seed{spec['seed']}")
    info = json.loads((out / "policy.json").read_text())
    last = info["evaluations"][-1] if info["evaluations"] else {}
    tune.report({"timesteps": info["total_timesteps"], "wall_time_s": info["wall_time_s"],
                 "eval_mean_return": last.get("mean_return", float("nan")),
                 "eval_mean_length": last.get("mean_length", float("nan"))})


def sweep(settings: list[str], seeds: list[int], out: Path = train.CHECKPOINTS, timesteps: int | None = None,
          address: str | None = None, cpus: int | None = None, runs_dir: Path = train.RUNS,
          env_id: str | None = None) -> list[dict[str, Any]]:
    """Runs every unfinished trial of `settings` x `seeds` as a Ray Tune trial (1 CPU each), on `env_id`
    if given (a version of each config's env, see `trial_config`); returns the plan, each trial marked
    `finished` (before) and `ran` (now)."""
    trials = plan(settings, seeds, Path(out), timesteps, env_id)
    todo = [t for t in trials if not t["finished"]]
    for t in trials:
        t["ran"] = False
        state = "done, skipped" if t["finished"] else "to run"
        print(f"[sweep] {t['setting']} seed {t['seed']}: {state} ({t['out']})", flush=True)
    if not todo:
        print("[sweep] every trial is finished", flush=True)
        return trials
    import ray
    from ray import cloudpickle, tune

    # The trainable travels by value (this file need not be importable on the workers); it imports train.py
    # from the training directory, which the workers see (this machine, or a shared file system).
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    runs_dir = Path(runs_dir).resolve()
    if address is not None:
        ray.init(address=address, ignore_reinit_error=True)
    else:
        ray.init(num_cpus=cpus, include_dashboard=False, ignore_reinit_error=True)
    specs = [{"setting": t["setting"], "seed": t["seed"], "timesteps": t["timesteps"], "env_id": t["env_id"],
              "out": str(Path(t["out"]).resolve()), "training_dir": str(HERE), "runs_dir": str(runs_dir)}
             for t in todo]
    tuner = tune.Tuner(
        tune.with_resources(_run_trial, {"cpu": 1}),
        param_space={"spec": tune.grid_search(specs)},  # one trial per (setting, seed)
        tune_config=tune.TuneConfig(num_samples=1),
        # A name of its own per invocation: two sweeps may run at once (resuming is by policy.json, not Tune).
        run_config=tune.RunConfig(name=f"sweep-{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}",
                                  storage_path=str(runs_dir / "ray"), verbose=1,
                                  failure_config=tune.FailureConfig(max_failures=0)),
    )
    try:
        results = tuner.fit()
    finally:
        if address is None:
            ray.shutdown()  # the local instance this call started
    failed = [r for r in results if r.error is not None]
    for t in todo:
        t["ran"] = is_finished(Path(t["out"]), t["timesteps"], t["env_id"])
    if failed:
        raise SystemExit(f"[sweep] {len(failed)} trial(s) failed: " + "; ".join(str(r.error)[:200] for r in failed))
    return trials


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("settings", nargs="*", help="config names in training/configs/ (e.g. balance_torque_ppo)")
    p.add_argument("--shipped", action="store_true", help="every shipped setting (train.SHIPPED)")
    p.add_argument("--seeds", default="0-4", help="seeds: a range 0-4 and/or a list 0,1,7 (default 0-4)")
    p.add_argument("--timesteps", type=int, default=None, help="override every config's budget")
    p.add_argument("--out", default=str(train.CHECKPOINTS), help="where <setting>/seed<k>/ go (default training/checkpoints)")
    p.add_argument("--address", default=None, help="join an existing Ray cluster (e.g. auto or ray://host:10001)")
    p.add_argument("--cpus", type=int, default=None, help="CPUs of the local Ray instance (default: all)")
    p.add_argument("--env-id", default=None,
                   help="train on this version of each config's env (e.g. floatbase/NaoOneLeg-v3 for -v2 configs): a "
                        "retrain on a new env version before the configs move to it")
    p.add_argument("--status", action="store_true",
                   help="run nothing: print what is finished, the wall times, and the whole sweep's estimated wall time")
    a = p.parse_args(argv)
    settings = list(a.settings) + (list(train.SHIPPED) if a.shipped else [])
    if not settings:
        p.error("name at least one setting, or --shipped")
    try:
        seeds = parse_seeds(a.seeds)
        if a.status:
            print_status(status(plan(settings, seeds, Path(a.out), a.timesteps, a.env_id), cpus=a.cpus or os.cpu_count() or 1))
            return
        sweep(settings, seeds, Path(a.out), a.timesteps, a.address, a.cpus, env_id=a.env_id)
    except ValueError as e:
        p.error(str(e))


if __name__ == "__main__":
    main()
