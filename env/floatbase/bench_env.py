"""``python -m floatbase.bench_env``: environment speed, floatbase's NAO env against MuJoCo, in one process.

Measured, each as simulated seconds per wall second (the real-time factor, RTF), best of several
interleaved repeats, stepping from a Python loop as a training script does:

* ``floatbase/NaoBalance-v3``: ``env.step(zeros)`` at 100 Hz, each step 10 simulator ticks at 1 kHz with
  the analytic whole-body controller (COG IK, joint PD, the QR law: ``base="qr"``) computed at every
  tick, plus observation and reward; no scripted push (the robot stands). Also ``drive="position"``
  (the NAO's position drives, the controller once per 10 ms step, as the robot's DCM runs it — the
  same interface as MuJoCo's NAO, a position servo per joint) and ``base="none"`` (no controller: the
  environment and simulator alone) for reference;
* MuJoCo's NAO (``../shared/tools/mjnao/mjnao.py``: the same NAO, box soles, a position servo per joint,
  1 ms): ``mj_step(m, d, nstep=10)`` per call (as a Gymnasium MuJoCo env steps its ``frame_skip``) and
  one ``mj_step`` per call;
* Gymnasium's ``Humanoid-v5`` (MuJoCo, 3 ms steps, frame skip 5): ``env.step(zeros)``, reset on a fall;
* the native vector env, 8 sub-environments of ``NaoBalance-v3``, on 1 and on 2 threads, in alternating
  bursts of 10 steps: environment steps per second (medians) and the speed-up of the second thread (the
  median ratio of paired bursts, robust to the load of a shared machine).

Printed: the figures and the ratios (floatbase env RTF / MuJoCo's). ``--quick`` is a smoke run,
``--json PATH`` saves the figures. MuJoCo's runs are skipped, with a message, when the peer or
``mujoco`` is missing.
"""

from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

import floatbase as fb
from floatbase._cli import integer_at_least, number_in
from floatbase.bench_sim import load_mjnao


def time_env(env, steps: int) -> float:
    env.reset(seed=0, options={"pushes": []})
    zero = np.zeros(env.action_space.shape, np.float32)
    step = env.step
    t = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = step(zero)
        if term or trunc:
            env.reset(options={"pushes": []})
    return time.perf_counter() - t


def time_mujoco(mujoco, m, d, calls: int, nstep: int) -> float:
    mujoco.mj_resetData(m, d)
    mujoco.mj_forward(m, d)
    step = mujoco.mj_step
    t = time.perf_counter()
    if nstep == 1:
        for _ in range(calls):
            step(m, d)
    else:
        for _ in range(calls):
            step(m, d, nstep)
            d.qpos.copy(), d.qvel.copy()  # what an env reads back each step
    return time.perf_counter() - t


def time_gym(env, steps: int) -> float:
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, env.action_space.dtype)
    t = time.perf_counter()
    for _ in range(steps):
        _, _, term, trunc, _ = env.step(zero)
        if term or trunc:
            env.reset()
    return time.perf_counter() - t


def vector_rates(vec: dict, bursts: int, steps: int) -> dict:
    """Env steps per second of each vector env over `bursts` short bursts of `steps` steps, alternating
    between the envs (so that a change of machine load or clock hits both alike)."""
    zero = {k: np.zeros(v.action_space.shape, np.float32) for k, v in vec.items()}
    for v in vec.values():
        v.reset(seed=0, options={"pushes": []})
    rates = {k: [] for k in vec}
    for _ in range(bursts):
        for k, v in vec.items():
            t = time.perf_counter()
            for _ in range(steps):
                v.step(zero[k])
            rates[k].append(steps * v.num_envs / (time.perf_counter() - t))
    return {k: np.array(r) for k, r in rates.items()}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m floatbase.bench_env", description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=number_in(0.0, 3600.0), default=5.0, help="simulated seconds per repeat (default 5)")
    p.add_argument("--repeat", type=integer_at_least(1), default=3, help="repeats; the best is kept (default 3)")
    p.add_argument("--envs", type=integer_at_least(1), default=8, help="sub-environments of the vector env (default 8)")
    p.add_argument("--quick", action="store_true", help="a short run (a smoke test)")
    p.add_argument("--json", metavar="PATH", help="also write the results as JSON to PATH")
    args = p.parse_args(argv)
    if args.quick:
        args.seconds, args.repeat, args.envs = 0.3, 1, 2
    import gymnasium as gym

    env = gym.make("floatbase/NaoBalance-v3").unwrapped
    bare = gym.make("floatbase/NaoBalance-v3", base="none").unwrapped
    position = gym.make("floatbase/NaoBalance-v3", drive="position").unwrapped
    control_dt = env.dt
    steps = max(1, round(args.seconds / control_dt))
    ticks = env.core.substeps

    mj, why = load_mjnao()
    if mj is not None:
        import mujoco

        mm = mj.build(env.config["sim_dt"])
        md = mujoco.MjData(mm)
    else:
        print(why, file=sys.stderr)
    try:
        humanoid = gym.make("Humanoid-v5").unwrapped
    except Exception as e:  # gymnasium[mujoco] missing
        print(f"Humanoid-v5 unavailable ({e}); skipping it", file=sys.stderr)
        humanoid = None
    hsteps = max(1, round(args.seconds / humanoid.dt)) if humanoid is not None else 0

    vec = {k: gym.make_vec("floatbase/NaoBalance-v3", num_envs=args.envs, vectorization_mode="vector_entry_point",
                           num_threads=k) for k in (1, 2)}
    bursts = 3 if args.quick else 40

    time_env(env, min(steps, 50))  # warm up
    wall = {}

    def keep(key, w):
        wall[key] = min(wall.get(key, np.inf), w)

    for _ in range(args.repeat):  # interleaved, so that all see the same machine load
        keep("floatbase_env", time_env(env, steps))
        keep("floatbase_env_position", time_env(position, steps))
        keep("floatbase_env_no_controller", time_env(bare, steps))
        if mj is not None:
            keep("mujoco_nao_nstep", time_mujoco(mujoco, mm, md, steps, ticks))
            keep("mujoco_nao_step", time_mujoco(mujoco, mm, md, steps * ticks, 1))
        if humanoid is not None:
            keep("humanoid_v5", time_gym(humanoid, hsteps))

    sim_s = steps * control_dt
    rows: dict[str, dict] = {}
    print(f"floatbase {fb.__version__}: environment speed, best of {args.repeat}, {sim_s:g} simulated s per repeat")
    print(f"{'':<58s} {'RTF':>8s} {'us/tick':>9s}")
    labels = {
        "floatbase_env": "floatbase NaoBalance-v3 env.step, base='qr' (controller)",
        "floatbase_env_position": "floatbase env.step, drive='position' (controller at 100 Hz)",
        "floatbase_env_no_controller": "floatbase env.step, base='none' (zero torque: falls, resets)",
        "mujoco_nao_nstep": f"MuJoCo NAO (mjnao), mj_step(nstep={ticks}) per call",
        "mujoco_nao_step": "MuJoCo NAO (mjnao), one mj_step per call",
    }
    for key, label in labels.items():
        if key in wall:
            rtf = sim_s / wall[key]
            rows[key] = {"rtf": rtf, "us_per_tick": wall[key] / (steps * ticks) * 1e6}
            print(f"{label:<58s} {rtf:8.1f} {rows[key]['us_per_tick']:9.2f}")
    if "humanoid_v5" in wall:
        rtf = hsteps * humanoid.dt / wall["humanoid_v5"]
        rows["humanoid_v5"] = {"rtf": rtf, "us_per_env_step": wall["humanoid_v5"] / hsteps * 1e6}
        print(f"{'Gymnasium Humanoid-v5 env.step (MuJoCo, 3 ms x 5)':<58s} {rtf:8.1f}")
    for key in ("mujoco_nao_nstep", "humanoid_v5"):
        if key in rows:
            r = rows["floatbase_env"]["rtf"] / rows[key]["rtf"]
            rows[f"ratio_floatbase_env_over_{key}"] = r
            print(f"ratio floatbase env (controller on) / {key}: {r:.2f} (goal >= 1.5 against MuJoCo's NAO)")
            r = rows["floatbase_env_position"]["rtf"] / rows[key]["rtf"]
            rows[f"ratio_floatbase_env_position_over_{key}"] = r
            print(f"ratio floatbase env, drive='position' / {key}: {r:.2f}")
    rates = vector_rates(vec, bursts, 10)
    print(f"vector env, {args.envs} x NaoBalance-v3 (controller on), {bursts} alternating bursts of 10 steps:")
    for k in (1, 2):
        sps = float(np.median(rates[k]))
        rows[f"vector_{k}_threads"] = {"env_steps_per_s": sps, "rtf": sps * control_dt,
                                       "p90_env_steps_per_s": float(np.percentile(rates[k], 90))}
        print(f"  {k} thread{'s' if k > 1 else ' '}: {sps:8.0f} env steps/s median (aggregate RTF {sps * control_dt:6.1f}),"
              f" {rows[f'vector_{k}_threads']['p90_env_steps_per_s']:.0f} at the 90th percentile")
    scale = float(np.median(rates[2] / rates[1]))
    rows["vector_speedup_2_over_1"] = scale
    print(f"  speed-up of the second thread (median of the paired bursts): {scale:.2f} (goal >= 1.8)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"floatbase": fb.__version__, "seconds": sim_s, "envs": args.envs, "results": rows}, f, indent=2)
    for v in vec.values():
        v.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
