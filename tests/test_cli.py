"""The command-line entry points run and report success."""

from __future__ import annotations

import subprocess
import sys


def run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=600)


def test_tour():
    r = run("-m", "floatbase")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "total mass: 5.305" in r.stdout
    assert "Against Pinocchio" in r.stdout and "All checks passed." in r.stdout


def test_bench_quick(tmp_path):
    out = tmp_path / "bench.json"
    r = run("-m", "floatbase.bench", "--quick", "--json", str(out))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "rnea" in r.stdout and "ratio" in r.stdout
    import json

    rows = json.loads(out.read_text())["results"]
    assert {row["kernel"] for row in rows} >= {"rnea", "crba", "aba", "com_jacobian"}
    assert all(row["floatbase_us"] > 0 and row["pinocchio_us"] > 0 for row in rows)


import pytest  # noqa: E402


@pytest.mark.parametrize("args, says", [
    (("-m", "floatbase", "--seed", "-1"), "argument --seed: must be an integer >= 0, got -1"),
    (("-m", "floatbase", "--states", "0"), "argument --states: must be an integer >= 1, got 0"),
    (("-m", "floatbase.bench_sim", "--dt", "0"), "argument --dt: must be a number in (0, 1], got 0"),
    (("-m", "floatbase.bench_sim", "--dt", "nan"), "argument --dt: must be a number in (0, 1], got nan"),
    (("-m", "floatbase.completion", "--seeds", "0"), "argument --seeds: must be an integer >= 1, got 0"),
    (("-m", "floatbase.bench", "--states", "0"), "argument --states: must be an integer >= 1, got 0"),
    (("-m", "floatbase.bench", "--number", "0"), "argument --number: must be an integer >= 1, got 0"),
    (("-m", "floatbase.bench", "--repeat", "0"), "argument --repeat: must be an integer >= 1, got 0"),
    (("-m", "floatbase.bench_env", "--envs", "0"), "argument --envs: must be an integer >= 1, got 0"),
    (("-m", "floatbase.bench_env", "--repeat", "0"), "argument --repeat: must be an integer >= 1, got 0"),
    (("-m", "floatbase.bench_env", "--seconds", "-1"), "argument --seconds: must be a number in (0, 3600], got -1"),
    (("-m", "floatbase", "balance", "--workers", "0"), "argument --workers: must be an integer >= 1, got 0"),
    (("-m", "floatbase", "balance", "--fps", "0"), "argument --fps: must be an integer >= 1, got 0"),
    (("-m", "floatbase.completion", "--threads", "-1"), "argument --threads: must be an integer >= 1, got -1"),
    (("-m", "floatbase.completion", "--env", "nope"), "--env: no environment 'nope'"),
    (("-m", "floatbase.completion", "--random-pushes", "--push-impulse", "3", "1"), "push_impulse must be a range"),
])
def test_a_bad_flag_is_a_usage_error_naming_it(args, says):
    """Exit status 2 with argparse's message naming the flag, before anything runs: no traceback, and no
    vacuous success (`--states 0` used to check nothing and report all checks passed)."""
    r = run(*args)
    assert r.returncode == 2 and says in r.stderr and "Traceback" not in r.stderr, r.stderr
