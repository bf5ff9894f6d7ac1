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
