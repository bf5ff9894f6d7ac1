"""``python -m floatbase.bench_sim --quick`` runs, compares with MuJoCo when the peer is there, and reports."""

from __future__ import annotations

import json
import subprocess
import sys

from floatbase import bench_sim


def test_bench_sim_quick(tmp_path):
    out = tmp_path / "bench_sim.json"
    r = subprocess.run([sys.executable, "-m", "floatbase.bench_sim", "--quick", "--json", str(out)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    rows = json.loads(out.read_text())["results"]
    assert rows["floatbase"]["us_per_step"] > 0 and rows["floatbase_batched"]["rtf"] > 0
    assert "floatbase end state: torso z = 0.3" in r.stdout  # still standing at the end
    mj, why = bench_sim.load_mjnao()
    if mj is None:
        assert why.split(";")[0] in r.stderr
    else:
        assert rows["mujoco"]["rtf"] > 0 and rows["ratio_floatbase_over_mujoco"] > 0
        assert "ratio floatbase RTF / MuJoCo RTF" in r.stdout
