"""``python -m floatbase.completion``: how many default-randomised robots the analytic law alone carries
through the one-leg task (``NaoOneLeg``'s COG shift, lift and one-foot balance) with no push and zero
residual, and why the others fall; or, with ``--random-pushes``, through an episode of the env's random
pushes (``--push-impulse``, ``--push-interval``; ``--stepping`` for the capture-point stepping law, e.g.
``--env floatbase/NaoBalance-v3 --stepping --random-pushes --push-impulse 1 3 --seconds 10``).

Each seed is one robot of the env's default domain randomisation (link masses, COMs, friction, motor
strength, latency) and sensor noise; the episode runs ``--seconds`` of simulated time (default 8 s: the
lift ends at 4 s, then 4 s on one foot). Seeds run on the native vector env (Rust threads). Prints the
completion rate and, per fallen robot, the phase and time of the fall. ``--json PATH`` saves the figures. Pick seeds you did not tune on (``--start``).
"""

from __future__ import annotations

import argparse
import collections
import json
import time

import gymnasium as gym
import numpy as np

import floatbase  # noqa: F401  (registers the environments)
from floatbase._cli import integer_at_least, number_in


def completion(env_id: str = "floatbase/NaoOneLeg-v4", seeds: int = 200, start: int = 10_000, seconds: float = 8.0,
               batch: int = 64, num_threads: int | None = None, random_pushes: bool = False, **kwargs) -> dict:
    """Runs `seeds` robots (seeds start, start + 1, ...) with the analytic law alone, with no push or
    (`random_pushes`) the env's random pushes drawn from each seed; returns the rate, the falls (seed,
    phase, time) and the wall time."""
    probe = gym.make(env_id, **kwargs)
    hz = probe.unwrapped.config["control_hz"]
    probe.close()
    steps = int(round(seconds * hz))
    kwargs = {**kwargs, "residual_scale": 0.0, "max_episode_steps": steps}
    falls, t0 = [], time.perf_counter()
    venv = gym.make_vec(env_id, num_envs=min(batch, seeds), vectorization_mode="vector_entry_point",
                        num_threads=num_threads, **kwargs)
    core, dim = venv.core, venv.single_action_space.shape[0]
    for first in range(0, seeds, venv.num_envs):
        ids = list(range(first, min(first + venv.num_envs, seeds)))
        for i in range(venv.num_envs):
            core.reset_one(i, seed=start + ids[i] if i < len(ids) else 0, pushes=None if random_pushes else [])
        live = np.zeros(venv.num_envs, bool)
        live[:len(ids)] = True
        zero = np.zeros((venv.num_envs, dim), np.float32)
        while live.any():
            _, _, term, trunc, infos = core.step(zero)
            for i in np.flatnonzero(live):
                if term[i]:
                    falls.append({"seed": start + ids[i], "phase": infos[i]["phase"], "time": round(float(infos[i]["time"]), 2),
                                  "diverged": bool(infos[i]["diverged"]), "failure": infos[i]["failure"]})
                    live[i] = False
                elif trunc[i]:
                    live[i] = False
    venv.close()
    return {"env_id": env_id, **kwargs, "random_pushes": random_pushes, "seeds": seeds, "start": start, "seconds": seconds, "completed": seeds - len(falls),
            "rate": (seeds - len(falls)) / seeds, "falls": falls, "wall_s": round(time.perf_counter() - t0, 1)}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="floatbase/NaoOneLeg-v4", help="environment id (default floatbase/NaoOneLeg-v4)")
    p.add_argument("--seeds", type=integer_at_least(1), default=200, help="robots (default 200)")
    p.add_argument("--start", type=integer_at_least(0), default=10_000, help="first seed (default 10000)")
    p.add_argument("--seconds", type=number_in(0.0, 1e4), default=8.0, help="simulated seconds per episode (default 8)")
    p.add_argument("--threads", type=integer_at_least(1), default=None, help="Rust threads (default: all cores)")
    p.add_argument("--json", default=None, help="save the figures here")
    p.add_argument("--drive", choices=("torque", "position"), default="torque",
                   help="the env's drives (default torque; position: the NAO's targets with the law at 100 Hz)")
    p.add_argument("--stepping", action="store_true", help="the law with its capture-point stepping (stepping=True)")
    p.add_argument("--random-pushes", action="store_true", help="the env's random pushes (default: no push)")
    p.add_argument("--push-impulse", type=float, nargs=2, metavar=("LO", "HI"), default=None,
                   help="the random pushes' impulse range, N·s (default: the env's)")
    p.add_argument("--push-interval", type=float, nargs=2, metavar=("LO", "HI"), default=None,
                   help="the random pushes' interval range, s (default: the env's)")
    a = p.parse_args(argv)
    if a.env not in gym.registry:
        p.error(f"--env: no environment {a.env!r} (floatbase's: "
                f"{', '.join(sorted(k for k in gym.registry if k.startswith('floatbase/')))})")
    kwargs = {"drive": a.drive, **({"stepping": True} if a.stepping else {})}
    for key, value in (("push_impulse", a.push_impulse), ("push_interval", a.push_interval)):
        if value is not None:
            kwargs[key] = tuple(value)
    try:
        gym.make(a.env, **kwargs).close()  # its keywords checked before the run: a usage error, named
    except (TypeError, ValueError) as e:
        p.error(f"{a.env}: {e}")
    r = completion(a.env, a.seeds, a.start, a.seconds, num_threads=a.threads, random_pushes=a.random_pushes, **kwargs)
    pushes = "random pushes" + "".join(f", {k} {v}" for k, v in kwargs.items() if k.startswith("push_")) if a.random_pushes else "no push"
    print(f"{a.env} ({', '.join(f'{k}={v}' for k, v in kwargs.items() if not k.startswith('push_'))}): {r['completed']} of "
          f"{r['seeds']} default-randomised robots complete {a.seconds:g} s with the analytic law alone and {pushes} "
          f"({100 * r['rate']:.1f} %; seeds {a.start}-{a.start + a.seeds - 1}; {r['wall_s']:.0f} s)")
    r["falls"].sort(key=lambda f: f["seed"])
    by_phase = collections.Counter(f["phase"] for f in r["falls"])
    if r["falls"]:
        print("falls by phase:", dict(by_phase), "by cause:", dict(collections.Counter(f["failure"] for f in r["falls"])))
        for f in r["falls"][:20]:
            print(f"  seed {f['seed']}: {f['phase']} at {f['time']} s: {f['failure'].replace('_', ' ')}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(r, fh, indent=1)


if __name__ == "__main__":
    main()
