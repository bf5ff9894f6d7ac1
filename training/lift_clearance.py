"""How high the one-leg task's lifted sole is through the lift: per controller, the lowest corner of the
lifted (right) sole's collision box above the ground against time, over the comparison's one-foot
protocol robots with no push.

    python training/lift_clearance.py training/probes/one_leg_torque_ppo_v3 --law --out docs/lift_clearance.png  # -v3's
    python training/lift_clearance.py training/checkpoints/one_leg_{torque,cog,target,pose_ff}_ppo --law --out docs/lift_clearance_v4.png

`NaoOneLeg-v2` checked the lifted sole only from the one-foot balance on (4 s), and learned policies kept a
corner of it on the ground through the lift as a third support; `NaoOneLeg-v3` fails a lift whose sole
bears load from half-way through it (3.25 s, `lift_clear_after`). For each policy directory (a setting's
`seed<k>/` or one policy), every seed meets the protocol's one-foot cells (`compare.protocols()`: the
randomised robot of each cell, no push) until 4.5 s or the episode's end; `--law` adds the analytic laws
the policies ride on (each distinct one once: the torque law, the position law; for pure RL over the
pose, its zero action). Prints, per controller, the share of episodes whose sole had a corner on the
ground (below 0.5 mm) through the lift's last 0.1 s and how the episodes ended; plots the median and
the 5-95 % band of the corner height. Reads the sole's box from the model (`Model.geometries`).
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

DOWN = 5e-4  # m: a corner this close to the ground counts as on it (the contact's own threshold is finer)


def lowest_corner(model, q: np.ndarray, geometry: int, half: np.ndarray) -> float:
    """The lowest corner of box `geometry` (half sizes `half`) above the ground at `q` (m)."""
    from floatbase.balance import shape_points

    corners, _ = shape_points("box", half, model.geometry_placements(q)[geometry])
    return float(corners[:, 2].min())


def trace(policy, cells: int, until: float = 4.5) -> list[dict]:
    """Each protocol cell's episode with `policy` and no push: times, corner heights, how it ended."""
    import gymnasium as gym

    import compare
    import floatbase as fb

    proto = compare.protocols()["single"]
    kwargs = compare.without_training_pushes(policy.env_kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # an older env version's "out of date" notice
        env = gym.make(policy.env_id, **kwargs)
    hz = round(1.0 / env.unwrapped.dt)
    if getattr(policy, "action_dim", None) is None:  # the analytic law: zero actions of the env's size
        policy.action_dim = env.action_space.shape[0]
    model = fb.Model.nao(shared_hip_yaw_pitch=env.unwrapped.config["shared_hip_yaw_pitch"])
    g = next(i for i, x in enumerate(model.geometries) if x["name"] == "r_sole")
    half = np.asarray(model.geometries[g]["size"], float)
    out = []
    for d in proto.cell_draws()[:cells]:
        obs, _ = env.reset(seed=d["seed"], options={"pushes": []})
        t, h, end = [], [], "ran"
        for _ in range(int(round(until * hz))):
            obs, _, term, trunc, info = env.step(policy.act(obs))
            t.append(info["time"])
            h.append(lowest_corner(model, np.asarray(env.unwrapped.core.q), g, half))
            if term or trunc:
                how = info["failure"].replace("_", " ") if term else "truncated"
                end = f"{how} in {info['phase']} at {info['time']:.2f} s"
                break
        out.append({"cell": d["cell"], "time": t, "height": h, "end": end})
    env.close()
    return out


def down_late_in_lift(episode: dict) -> bool:
    """The corner on the ground through the lift's last 0.1 s (3.9-4.0 s), the episode still running."""
    t, h = np.asarray(episode["time"]), np.asarray(episode["height"])
    late = (t >= 3.9 - 1e-9) & (t <= 4.0 + 1e-9)
    return bool(late.sum() >= 10 and (h[late] < DOWN).all())


def summarize(name: str, episodes: list[dict]) -> dict:
    ends: dict[str, int] = {}
    for e in episodes:
        key = e["end"].split(" at ")[0]
        ends[key] = ends.get(key, 0) + 1
    def median_at(t: float) -> float | None:
        h = [e["height"][i] for e in episodes for i, x in enumerate(e["time"]) if abs(x - t) < 1e-6]
        return round(float(np.median(h)) * 1000, 2) if h else None

    return {"controller": name, "episodes": len(episodes), "down_late_in_lift": sum(map(down_late_in_lift, episodes)),
            "ends": ends, "median_height_mm": {"3.25": median_at(3.25), "4.0": median_at(4.0)}}


def plot(results: dict[str, list[dict]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.5, 4.0 + 0.25 * ((len(results) + 1) // 2)))
    for name, episodes in results.items():
        grid = np.round(np.arange(2.5, 4.5 + 1e-9, 0.01), 2)
        rows = []
        for e in episodes:
            t, h = np.round(np.asarray(e["time"]), 2), np.asarray(e["height"]) * 1000
            row = np.full(grid.size, np.nan)
            idx = np.searchsorted(grid, t)
            ok = (idx < grid.size) & (grid[np.minimum(idx, grid.size - 1)] == t)
            row[idx[ok]] = h[ok]
            rows.append(row)
        rows = np.asarray(rows)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # columns after every episode ended
            med, lo, hi = (np.nanpercentile(rows, p, axis=0) for p in (50, 5, 95))
        line, = ax.plot(grid, med, label=name)
        ax.fill_between(grid, lo, hi, color=line.get_color(), alpha=0.2, linewidth=0)
    for x, label in ((3.25, "sole clear from here (v3 on)"), (4.0, "one-foot balance")):
        ax.axvline(x, color="0.4", linestyle=":", linewidth=1)
        ax.text(x + 0.02, ax.get_ylim()[1] * 0.5, label, fontsize=8, va="center", rotation=90, color="0.3")
    ax.set_xlabel("time (s): the lift is 2.5-4 s")
    ax.set_ylabel("lifted sole's lowest corner (mm)")
    ax.set_title("NAO one-leg task, no push: the lifted sole through the lift (median, 5-95 %)")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=2, frameon=False)  # below the axes
    fig.tight_layout()
    fig.savefig(path, dpi=110, metadata={"Software": None})
    plt.close(fig)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("policies", nargs="+", help="policy directories (a setting's seed<k>/ or one policy)")
    p.add_argument("--law", action="store_true", help="add the analytic laws the policies ride on (each once)")
    p.add_argument("--cells", type=int, default=32, help="protocol cells per seed (default 32, all)")
    p.add_argument("--out", default=None, help="the plot (PNG)")
    p.add_argument("--json", default=None, help="the per-controller figures")
    a = p.parse_args(argv)
    import compare
    from policies import AnalyticPolicy, load_seeds

    results: dict[str, list[dict]] = {}
    laws: dict[tuple[str, str], tuple[str, dict]] = {}  # (env id, law kwargs) -> (label, kwargs), in order
    for d in a.policies:
        seeds = load_seeds(d)
        if not seeds:
            raise SystemExit(f"{d!r} holds no policy")
        law = compare.law_kwargs(seeds[0].env_kwargs)
        key = (seeds[0].env_id, json.dumps(law, sort_keys=True))
        if key not in laws:
            what = "the pose, zero action" if law.get("base") == "pose" else "analytic law"  # pure RL's start
            law_label = f"{what} ({seeds[0].env_id.split('/')[-1]}, {law.get('drive', 'torque')} drives)"
            if any(lbl == law_label for lbl, _ in laws.values()):
                law_label += f" {law}"  # another law on the same env and drive: its kwargs tell them apart
            laws[key] = (law_label, law)
        parts = Path(d).parts  # the setting, its seed and a snapshot's budget name it
        label = "/".join(parts[-3:] if parts[-1].startswith("at_") else parts[-2:] if parts[-1].startswith("seed") else parts[-1:])
        name = f"{label} ({seeds[0].env_id.split('/')[-1]}, {len(seeds)} seed{'s' if len(seeds) > 1 else ''})"
        results[name] = [e for s in seeds for e in trace(s, a.cells)]
    if a.law:
        for (eid, _), (law_label, law) in laws.items():
            results[law_label] = trace(AnalyticPolicy(eid, law), a.cells)
    rows = [summarize(n, e) for n, e in results.items()]
    for r in rows:
        print(f"[lift] {r['controller']}: a corner down through 3.9-4.0 s in {r['down_late_in_lift']} of "
              f"{r['episodes']} episodes; ends {r['ends']}; median corner height (mm) {r['median_height_mm']}", flush=True)
    if a.out:
        plot(results, Path(a.out))
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1) + "\n")


if __name__ == "__main__":
    main()
