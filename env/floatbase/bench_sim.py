"""``python -m floatbase.bench_sim``: simulation speed on the standing NAO, floatbase against MuJoCo.

Both simulators run in this process, at the same time step (1 ms by default), on the NAO standing under
a position servo, stepped from a Python loop one step per call, as a Gymnasium environment does:

* MuJoCo: the NAO of ``../shared/tools/mjnao/mjnao.py`` (the same NAO V5 URDF, box soles, a floor, a
  position servo kp = 20, kv = 0.5 per joint at the zero pose, implicit-fast integrator), ``mj_step``;
* floatbase: ``Sim(Model.nao(), drive="position", kp=20, kd=0.5)`` (its position drive, the same gains)
  standing from ``sim.reset()``, ``sim.step(targets)`` with the targets at the standing pose.

Reported: microseconds per step, the real-time factor (simulated seconds per wall second) and the ratio
floatbase RTF / MuJoCo RTF (above 1: floatbase is faster); also floatbase's batched call
``sim.step(tau, n=1000)`` (no Python loop) for reference. Best of several repeats, interleaved so that
both see the same machine load.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import sys
import time
from pathlib import Path

import numpy as np

import floatbase as fb
from floatbase._cli import integer_at_least, number_in

MJNAO = Path(__file__).resolve().parents[2] / ".." / "shared" / "tools" / "mjnao" / "mjnao.py"


def load_mjnao():
    """The mjnao module, or (None, why) when it or MuJoCo is missing."""
    path = MJNAO.resolve()
    if not path.is_file():
        return None, f"the MuJoCo NAO is not there ({path}); skipping MuJoCo"
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return None, "MuJoCo is not installed (pip install mujoco); skipping MuJoCo"
    spec = importlib.util.spec_from_file_location("mjnao", path)
    mod = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(mod)
    except Exception as e:  # pragma: no cover - a broken peer is reported, not fatal
        return None, f"cannot load {path}: {e}; skipping MuJoCo"
    return mod, ""


def time_floatbase(sim: fb.Sim, steps: int) -> float:
    """Wall seconds for `steps` single-step calls from standing."""
    sim.reset()
    targets = sim.targets  # the reset posture
    step = sim.step
    t = time.perf_counter()
    for _ in range(steps):
        step(targets)
    return time.perf_counter() - t


def time_floatbase_batched(sim: fb.Sim, steps: int, batch: int = 1000) -> float:
    sim.reset()
    targets = sim.targets
    t = time.perf_counter()
    done = 0
    while done < steps:
        n = min(batch, steps - done)
        sim.step(targets, n=n)
        done += n
    return time.perf_counter() - t


def time_mujoco(mujoco, m, d, steps: int) -> float:
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    step = mujoco.mj_step
    t = time.perf_counter()
    for _ in range(steps):
        step(m, d)
    return time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m floatbase.bench_sim", description=__doc__.split("\n\n")[0])
    p.add_argument("--dt", type=number_in(0.0, 1.0), default=0.001, help="time step in s (default 0.001)")
    p.add_argument("--seconds", type=number_in(0.0, 1e6), default=5.0, help="simulated seconds per repeat (default 5)")
    p.add_argument("--repeat", type=integer_at_least(1), default=5, help="repeats; the best is kept (default 5)")
    p.add_argument("--quick", action="store_true", help="a short run (a smoke test)")
    p.add_argument("--json", metavar="PATH", help="also write the results as JSON to PATH")
    args = p.parse_args(argv)
    if args.quick:
        args.seconds, args.repeat = 0.2, 1
    steps = max(1, round(args.seconds / args.dt))

    sim = fb.Sim(fb.Model.nao(), dt=args.dt, drive="position", kp=20.0, kd=0.5)
    mj, why = load_mjnao()
    if mj is not None:
        import mujoco

        mm = mj.build(args.dt)
        md = mujoco.MjData(mm)
        peer = f"MuJoCo {mujoco.__version__} (mjnao: nq={mm.nq}, nv={mm.nv}, nu={mm.nu})"
    else:
        print(why, file=sys.stderr)
        peer = "MuJoCo: not run"

    time_floatbase(sim, min(steps, 200))  # warm up
    best = {"floatbase": np.inf, "floatbase_batched": np.inf, "mujoco": np.inf}
    for _ in range(args.repeat):  # interleaved
        best["floatbase"] = min(best["floatbase"], time_floatbase(sim, steps))
        fb_state = (float(sim.q[2]), len(sim.contacts()))
        best["floatbase_batched"] = min(best["floatbase_batched"], time_floatbase_batched(sim, steps))
        if mj is not None:
            best["mujoco"] = min(best["mujoco"], time_mujoco(mujoco, mm, md, steps))
            mj_state = (float(md.qpos[2]), int(md.ncon))

    sim_s = steps * args.dt
    print(f"floatbase {fb.__version__} vs {peer}; the standing NAO at dt = {args.dt * 1e3:g} ms, "
          f"{sim_s:g} s simulated, best of {args.repeat}")
    print(f"{'simulator':<42s} {'us/step':>9s} {'RTF':>8s}")
    rows = {}
    labels = {"floatbase": "floatbase sim.step(tau), Python loop",
              "floatbase_batched": "floatbase sim.step(tau, n=1000), batched",
              "mujoco": "MuJoCo mj_step, Python loop"}
    for key, label in labels.items():
        wall = best[key]
        if not np.isfinite(wall):
            continue
        us, rtf = wall / steps * 1e6, sim_s / wall
        rows[key] = {"us_per_step": us, "rtf": rtf}
        print(f"{label:<42s} {us:9.2f} {rtf:8.1f}")
    print(f"floatbase end state: torso z = {fb_state[0]:.3f} m, {fb_state[1]} contacts")
    if "mujoco" in rows:
        print(f"MuJoCo end state:    torso z = {mj_state[0]:.3f} m, {mj_state[1]} contacts")
        ratio = rows["floatbase"]["rtf"] / rows["mujoco"]["rtf"]
        rows["ratio_floatbase_over_mujoco"] = ratio
        print(f"ratio floatbase RTF / MuJoCo RTF (one step per call): {ratio:.2f} (goal >= 1.5)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"floatbase": fb.__version__, "dt": args.dt, "seconds": sim_s, "results": rows}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
