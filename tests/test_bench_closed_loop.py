"""``scripts/bench_closed_loop.py`` (issue 11's table from one run): it reads criterion's estimates and
``floatbase.bench_env``'s JSON by the names those tools write today, and puts each figure in its row."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load_script():
    spec = importlib.util.spec_from_file_location("bench_closed_loop", ROOT / "scripts" / "bench_closed_loop.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_criterion_ids_are_the_benches_own():
    """Every id the script reads is one that `rust/floatbase/benches/*.rs` registers (a renamed bench
    would leave its row empty)."""
    mod = load_script()
    sources = "\n".join(p.read_text() for p in (ROOT / "rust" / "floatbase" / "benches").glob("*.rs"))
    for bench_id in mod.CRITERION:
        group, name = bench_id.split("/", 1)
        if group == "env":  # `env/{name}/step`, `env/{name}/observe_reward_termination`, name = balance, one_leg
            task, what = name.split("/")
            assert f'"env/{{name}}/{what}"' in sources and f'("{task}", EnvConfig::' in sources, bench_id
        elif group == "balance_controller":
            assert '"balance_controller/{name}"' in sources and f'("{name}",' in sources, bench_id
        else:
            assert f'"{bench_id}"' in sources, bench_id


def test_criterion_medians_are_read_in_microseconds(tmp_path):
    mod = load_script()
    d = tmp_path / "criterion" / "sim_step_standing" / "new"  # criterion's directory for the id
    d.mkdir(parents=True)
    (d / "estimates.json").write_text(json.dumps({"median": {"point_estimate": 14_900.0}, "mean": {"point_estimate": 1.0}}))
    assert mod.criterion_median_us(tmp_path, "sim/step_standing") == 14.9
    assert mod.criterion_median_us(tmp_path, "balance_controller/double_support") is None


def test_the_table_reads_bench_env_by_the_keys_it_writes(tmp_path):
    """`bench_env --quick`'s real JSON goes into the table: the env / MuJoCo ratio and the second
    thread's speed-up are in their rows (MuJoCo's ratio only when its peer is installed)."""
    mod = load_script()
    out = tmp_path / "bench_env.json"
    r = subprocess.run([sys.executable, "-m", "floatbase.bench_env", "--quick", "--json", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = json.loads(out.read_text())["results"]
    report = {"date": "today", "machine": {"cpu": "a CPU", "cores": 2}, "load_before": 0.1, "load_after": 0.2,
              "wall_s": 1.0, "bench_env": rows, "allocations": True,
              "criterion": {"tick_double": 15.04, "sim_step": 14.9}, "training": {"balance_torque_ppo": 1234.0}}
    text = mod.table(report)
    lines = {line.split(" | ")[0]: line for line in text.splitlines() if line.startswith("| ")}
    row = next(v for k, v in lines.items() if "controller tick, double support" in k)
    assert "| 15.0 µs |" in row
    row = next(v for k, v in lines.items() if "2 threads vs 1" in k)
    assert f"| {rows['vector_speedup_2_over_1']:.2f} |" in row
    row = next(v for k, v in lines.items() if "RTF / MuJoCo" in k)
    assert f"position drives" in row and f"RTF {rows['floatbase_env']['rtf']:.1f}" in row
    if "ratio_floatbase_env_over_mujoco_nao_nstep" in rows:
        assert f"{rows['ratio_floatbase_env_over_mujoco_nao_nstep']:.2f} (RTF" in row
    row = next(v for k, v in lines.items() if "env steps/s per core" in k)
    assert "| 1234, — |" in row
    assert "0 (the test passes)" in text and "a CPU (2 cores)" in text
