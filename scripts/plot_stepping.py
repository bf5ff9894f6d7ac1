"""Top view of push trials with the capture-point stepping law: COM, capture point, support polygons and
footholds, from the CSV logs of ``cargo run --release --example stepping_log -- <deg> <N·s>``.

Usage: python scripts/plot_stepping.py out.png log1.csv [log2.csv ...]
"""

from __future__ import annotations

import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Polygon  # noqa: E402


def load(path: str):
    rows, meta = [], []
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip().split(",")
        for line in f:
            if line.startswith("#"):
                meta.append(line[1:].strip())
            elif line.strip():
                rows.append([float(x) for x in line.split(",")])
    return header, np.array(rows), meta


def main(argv: list[str]) -> int:
    out, logs = argv[0], argv[1:]
    fig, axes = plt.subplots(1, len(logs), figsize=(4.2 * len(logs), 4.6), squeeze=False)
    for ax, path in zip(axes[0], logs):
        _, a, meta = load(path)
        t = a[:, 0]
        pushed = t >= 0.95
        a, t = a[pushed], t[pushed]
        fp = a[:, 11:27].reshape(len(a), 2, 4, 2)
        # Footprints: the initial ones, and each sole wherever it is loaded after a change of the flags.
        drawn = set()
        for k in range(len(a)):
            for s in range(2):
                on = a[k, 9 + s] > 0.5
                key = (s, round(fp[k, s, :, 0].mean(), 3), round(fp[k, s, :, 1].mean(), 3))
                if on and (k == 0 or k == len(a) - 1 or a[k - 1, 9 + s] < 0.5) and key not in drawn:
                    drawn.add(key)
                    ax.add_patch(Polygon(fp[k, s], closed=True, fill=False, ec="tab:blue" if s == 0 else "tab:red",
                                         lw=1.0 if k == 0 else 1.8, alpha=0.5 if k == 0 else 0.9))
        ax.plot(a[:, 1], a[:, 2], "k-", lw=1.2, label="COM")
        ax.plot(a[:, 3], a[:, 4], "-", color="tab:orange", lw=1.0, label="capture point")
        ax.plot(a[:, 5], a[:, 6], ":", color="tab:blue", lw=0.8, label="left sole centre")
        ax.plot(a[:, 7], a[:, 8], ":", color="tab:red", lw=0.8, label="right sole centre")
        for m in meta:
            if m.startswith("step"):
                tx, ty = map(float, re.search(r"target=(\S+) (\S+)", m).groups())
                ax.plot(tx, ty, "x", color="tab:green", ms=8)
        title = [m for m in meta if m.startswith("survived")][0]
        f = dict(kv.split("=", 1) for kv in title.split())
        ax.set_title(f"{float(f['impulse']):.1f} N·s toward {float(f['direction']):.0f}°: "
                     f"{'survived' if f['survived'] == 'true' else 'fell'}, "
                     f"{sum(m.startswith('step') for m in meta)} step(s)", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(-0.25, 0.3)
        ax.set_ylim(-0.25, 0.25)
        ax.set_xlabel("x (m, forward)")
        ax.set_ylabel("y (m, left)")
        ax.grid(alpha=0.3)
    axes[0][0].plot([], [], "x", color="tab:green", label="planned foothold")
    axes[0][0].legend(fontsize=7, loc="lower left")
    fig.suptitle("Capture-point stepping (NAO, torso push 0.1 s at t = 1 s)\nthin outlines: initial feet", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
