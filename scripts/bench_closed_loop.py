"""The closed loop's speed table (issue 11) from one run on one machine: every figure measured in the same
few minutes, so that the ratios and the rows can be compared with each other.

    python scripts/bench_closed_loop.py [--json PATH] [--skip-training] [--skip-criterion]

Runs, in this order, and prints one markdown table (the issue's "before" column beside it):

1. criterion (`cargo bench -p floatbase --bench balance --bench env --bench sim`): the controller tick in
   double and single support, the env's observation + reward + termination and its whole control step,
   `sim.step` of the standing NAO (criterion's median of its samples);
2. the counting global allocator (`cargo test --release -p floatbase --test allocations`): heap allocations
   per controller tick and per env control step after warm-up (the test fails on any);
3. `python -m floatbase.bench_env`: `NaoBalance` against MuJoCo's NAO in one process (real-time factors and
   their ratio) and the native vector env's second thread;
4. `training/train.py` on the residual torque setting and the position-drive residual for 40,960 steps
   each (16 sub-envs, 1 Rust thread, 1 torch thread): env steps per second of wall time, one core.

The machine (CPU model, cores) and the load average before and after are printed with the table: a shared
machine's figures vary by tens of per cent from day to day, the ratios measured in one process much less.
Each step shells out to the tool that owns the measurement; this script only runs them and reads their
outputs (criterion's `estimates.json`, `bench_env`'s JSON, the exported `policy.json`).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CRITERION = {  # criterion id -> row key
    "balance_controller/double_support": "tick_double",
    "balance_controller/single_support": "tick_single",
    "env/balance/observe_reward_termination": "observe_balance",
    "env/one_leg/observe_reward_termination": "observe_one_leg",
    "env/balance/step": "env_step_balance",
    "env/one_leg/step": "env_step_one_leg",
    "sim/step_standing": "sim_step",
}
TRAINING = ("balance_torque_ppo", "balance_target_ppo")
TRAIN_STEPS = 40_960


def criterion_median_us(target: Path, bench_id: str) -> float | None:
    """Criterion's median (µs) of `bench_id` from its last run's `estimates.json` (criterion names the
    directory after the id with `/` as `_`), or None if absent."""
    path = target / "criterion" / bench_id.replace("/", "_") / "new" / "estimates.json"
    if not path.exists():
        return None
    return json.loads(path.read_text())["median"]["point_estimate"] / 1000.0


def machine() -> dict:
    model = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": model, "cores": os.cpu_count(), "platform": platform.platform()}


def load() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def run(cmd: list[str], must_pass: bool = True) -> subprocess.CompletedProcess:
    """Runs `cmd` in the repository; a failure of a step that must pass prints its output's end and exits 1."""
    print("[bench] $", " ".join(cmd), flush=True)
    out = subprocess.run(cmd, cwd=ROOT, text=True, capture_output=True)
    if must_pass and out.returncode != 0:
        print(out.stdout[-3000:], out.stderr[-3000:], file=sys.stderr)
        sys.exit(1)
    return out


def fmt(x: float | None, digits: int = 1, unit: str = "") -> str:
    return "—" if x is None else f"{x:.{digits}f}{unit}"


def table(r: dict) -> str:
    """The issue's table: measure, before (the issue's figures), this run, goal."""
    env = r.get("bench_env", {})
    ratio = env.get("ratio_floatbase_env_over_mujoco_nao_nstep")
    ratio_pos = env.get("ratio_floatbase_env_position_over_mujoco_nao_nstep")
    rtf = env.get("floatbase_env", {}).get("rtf")
    rtf_pos = env.get("floatbase_env_position", {}).get("rtf")
    rtf_mj = env.get("mujoco_nao_nstep", {}).get("rtf")
    vec = env.get("vector_speedup_2_over_1")
    c = r.get("criterion", {})
    alloc = r.get("allocations")
    alloc_s = "—" if alloc is None else ("0 (the test passes)" if alloc else "the test FAILS")
    tr = r.get("training", {})
    rows = [
        ("`cargo bench --bench balance`, controller tick, double support", "26–31 µs", fmt(c.get("tick_double"), 1, " µs"), "≤ 12 µs"),
        ("same, one foot", "20–25 µs", fmt(c.get("tick_single"), 1, " µs"), "≤ 10 µs"),
        ("heap allocations per controller tick and per env control step, after warm-up (`tests/allocations.rs`)", "≈ 80 per tick", alloc_s, "0"),
        ("observation + reward + termination per control step (`--bench env`: balance, one leg)", "≈ 60 µs",
         f"{fmt(c.get('observe_balance'), 2)}, {fmt(c.get('observe_one_leg'), 2)} µs", "≤ 5 µs"),
        ("env control step, 10 ticks (`--bench env`: balance, one leg)", "",
         f"{fmt(c.get('env_step_balance'), 0)}, {fmt(c.get('env_step_one_leg'), 0)} µs", ""),
        ("`sim.step`, standing NAO at 1 ms (`--bench sim`)", "≈ 15 µs", fmt(c.get("sim_step"), 1, " µs"), "≤ 10 µs"),
        ("`python -m floatbase.bench_env`: `NaoBalance` RTF / MuJoCo NAO RTF (`nstep=10`), same process", "0.52",
         f"{fmt(ratio, 2)} (RTF {fmt(rtf)} against {fmt(rtf_mj)}); position drives {fmt(ratio_pos, 2)} (RTF {fmt(rtf_pos)})",
         "≥ 1.0 (aim 1.5)"),
        ("residual PPO, env steps/s per core (`train.py`, 16 sub-envs, 1 thread; torque residual, target residual)", "≈ 1,050",
         ", ".join(fmt(tr.get(n), 0) for n in TRAINING), "≥ 2,500"),
        ("native vector env, 2 threads vs 1 (`bench_env`)", "1.75", fmt(vec, 2), "≥ 1.85"),
    ]
    m = r.get("machine", {})
    head = (f"Measured {r.get('date', '?')} on {m.get('cpu', '?')} ({m.get('cores', '?')} cores), load average "
            f"{fmt(r.get('load_before'), 2)} before and {fmt(r.get('load_after'), 2)} after; {r.get('wall_s', 0):.0f} s.\n\n")
    lines = ["| measure | before (issue 11) | this run | goal |", "| --- | --- | --- | --- |"]
    lines += [f"| {a} | {b} | {c_} | {d} |" for a, b, c_, d in rows]
    return head + "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", metavar="PATH", help="also write the figures as JSON to PATH")
    p.add_argument("--skip-training", action="store_true", help="leave out the train.py rows")
    p.add_argument("--skip-criterion", action="store_true", help="read criterion's last results instead of running it")
    a = p.parse_args(argv)
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    t0 = time.time()
    r: dict = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "machine": machine(), "load_before": load()}

    if not a.skip_criterion:
        run(["cargo", "bench", "-p", "floatbase", "--bench", "balance", "--bench", "env", "--bench", "sim", "--", "--noplot"])
    r["criterion"] = {key: criterion_median_us(target, bid) for bid, key in CRITERION.items()}

    r["allocations"] = run(["cargo", "test", "--release", "-p", "floatbase", "--test", "allocations"], must_pass=False).returncode == 0

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench_env.json"
        print(run([sys.executable, "-m", "floatbase.bench_env", "--json", str(path)]).stdout, flush=True)
        r["bench_env"] = json.loads(path.read_text())["results"]

        r["training"] = {}
        if not a.skip_training:
            for name in TRAINING:
                dest = Path(tmp) / name
                run([sys.executable, "-c", (
                    "import sys; sys.path.insert(0, 'training'); import train; "
                    f"cfg = train.load_config('training/configs/{name}.toml'); "
                    f"train.train(cfg, out='{dest / 'policy'}', timesteps={TRAIN_STEPS}, progress=False, "
                    f"run_dir='{dest / 'run'}', resume=False)")])
                info = json.loads((dest / "policy" / "policy.json").read_text())
                r["training"][name] = info["total_timesteps"] / info["wall_time_s"]
    r["load_after"] = load()
    r["wall_s"] = time.time() - t0
    text = table(r)
    print(text)
    if a.json:
        Path(a.json).write_text(json.dumps(r, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
