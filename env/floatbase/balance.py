"""``python -m floatbase balance``: SL's balance task on the simulated NAO, with plots and an animation.

Runs the balance task (shift the COG over one foot, lift the other leg, balance on one foot, put it down,
shift back; then the other side) in the simulator with its default options under the analytic balance
controller (COG inverse kinematics, joint PD, QR inverse dynamics), and writes under the output folder:

* ``summary.json``: the run's figures (completed, single-support time per foot, smallest COG margin to the
  support polygon, stance-sole slip, largest torque/limit ratio, COG tracking error, timings), the task's
  parameters and the controller's gains, and with ``--robustness`` the largest torso push survived in 8
  horizontal directions, in double support and on one foot (with ``--stepping`` also in double support
  with the capture-point stepping law, key ``double_stepping``);
* ``cog_top.png`` (the COG's ground projection against the support polygons, seen from above),
  ``cog_time.png`` (COG x, y, z and their targets over time, the margin, phase bands), ``sole_forces.png``
  (the normal force on each sole), ``torques.png`` (|τ| / limit of each leg joint, limit line at 1) and,
  with ``--robustness``, ``robustness.png`` (a polar plot of the survived impulses);
* ``balance.gif``: the robot's collision shapes seen from the side, the front and above (time-lapse);
* with ``--stepping-demo``: the capture-point stepping law on a forward, a lateral and a backward push that
  the no-step law loses (``NaoBalance-v3``, the nominal robot): ``stepping_top.png`` (COM, capture point,
  support polygons and footholds from above) and ``stepping_<push>.gif`` (the collision shapes).

The same as a Python function: ``floatbase.balance.run(out_dir="out/balance", ...)``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import Callable

import numpy as np

import floatbase as fb
from floatbase._cli import integer_at_least

#: Shorter phases for a smoke run (``--quick``): the whole task in 8.6 s of simulated time.
QUICK_PARAMS = dict(start_pause=0.2, shift_time=0.8, lift_time=0.6, balance_time=1.0, down_time=0.6,
                    settle_time=0.2, back_time=0.8, pause=0.2)

#: Colours of the phase bands, by the phase name's prefix.
PHASE_COLOURS = {
    "shift_back": "#c9e7f0",
    "shift": "#cfdcf5",
    "lift": "#fbe0c3",
    "balance_on": "#d5efcf",
    "put_down": "#e6d5f0",
    "settle": "#e8e8e8",
    "pause": None,
    "done": None,
}

SCALARS = ("completed", "failure", "duration", "single_support_time", "min_com_margin", "max_stance_slip",
           "max_torque_ratio", "max_com_error")


def phase_kind(name: str) -> str:
    for k in PHASE_COLOURS:
        if name.startswith(k):
            return k
    return name


def _jsonable(x):
    """Numbers and arrays as plain JSON (inf and NaN as None)."""
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, np.integer):
        return int(x)
    return x


def summary_of(report: dict) -> dict:
    """The report's scalars (what ``summary.json`` holds of a run)."""
    out = {k: report[k] for k in SCALARS}
    out["single_support_time"] = [float(t) for t in report["single_support_time"]]
    return out


# ---------------------------------------------------------------------------------------------------------
# Geometry silhouettes
# ---------------------------------------------------------------------------------------------------------

_CIRCLE = np.stack([np.cos(np.linspace(0, 2 * np.pi, 16, endpoint=False)),
                    np.sin(np.linspace(0, 2 * np.pi, 16, endpoint=False))], axis=1)


def shape_points(shape: str, size: np.ndarray, pose: np.ndarray) -> tuple[np.ndarray, float]:
    """Points whose projections' hull is a shape's silhouette in any axis-aligned view: box corners; sphere,
    capsule or cylinder centres (with the radius to add around them in the view; cylinder rims instead)."""
    R, t = pose[:3, :3], pose[:3, 3]
    if shape == "box":
        s = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)]) * size
        return s @ R.T + t, 0.0
    if shape == "sphere":
        return t[None, :], float(size[0])
    r, h = float(size[0]), float(size[1])
    ends = np.array([t - h * R[:, 2], t + h * R[:, 2]])
    if shape == "capsule":
        return ends, r
    rim = r * (_CIRCLE[:, :1] * R[:, 0] + _CIRCLE[:, 1:] * R[:, 1])
    return np.concatenate([ends[0] + rim, ends[1] + rim]), 0.0


def silhouette(points: np.ndarray, radius: float, axes: tuple[int, int]) -> np.ndarray:
    p = points[:, axes]
    if radius > 0:
        p = (p[:, None, :] + radius * _CIRCLE[None, :, :]).reshape(-1, 2)
    return fb.convex_hull(p)


def sole_outline(model: fb.Model, q: np.ndarray, name: str) -> np.ndarray:
    """The footprint (x, y) of a sole's box at ``q``, counter-clockwise, (4, 2)."""
    geoms = model.geometries
    k = next(i for i, g in enumerate(geoms) if g["name"] == name)
    pose = model.geometry_placements(q)[k]
    pts, _ = shape_points("box", geoms[k]["size"], pose)
    return fb.convex_hull(pts[:, :2])


# ---------------------------------------------------------------------------------------------------------
# Plots
# ---------------------------------------------------------------------------------------------------------

def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _phase_bands(ax, phases, labels: bool = False):
    seen = set()
    for name, start, d in phases:
        kind = phase_kind(name)
        c = PHASE_COLOURS.get(kind)
        if c is None or d <= 0:
            continue
        label = kind.replace("_", " ") if labels and kind not in seen else None
        seen.add(kind)
        ax.axvspan(start, start + d, color=c, lw=0, zorder=0, label=label)


def plot_cog_top(report: dict, model: fb.Model, path: str) -> None:
    """(a) The COG's ground projection against the support polygons, seen from above: both feet's outlines
    at the start, the support polygon (convex hull of the loaded contact points) in the middle of each
    phase, the COG's path and its target."""
    plt = _pyplot()
    s = report["samples"]
    t, phases = s["time"], report["phases"]
    fig, ax = plt.subplots(figsize=(8.2, 5.6))
    q0 = s["q"][0]
    for name, c in (("l_sole", "#1f77b4"), ("r_sole", "#d62728")):
        o = sole_outline(model, q0, name) * 100
        ax.fill(o[:, 0], o[:, 1], fc=c, alpha=0.10, lw=0,
                label=f"{'left' if name[0] == 'l' else 'right'} sole (at the start)")
    styles = {"shift": ("#4c72b0", "--"), "shift_back": ("#4c72b0", "--"), "lift": ("#ff7f0e", "-"),
              "balance_on": ("#2ca02c", "-"), "put_down": ("#9467bd", ":"), "settle": ("#7f7f7f", "-.")}
    drawn = set()
    for name, start, d in phases:
        kind = phase_kind(name)
        if kind not in styles or d <= 0:
            continue
        i = int(np.clip(np.searchsorted(t, start + 0.5 * d), 0, len(t) - 1))
        poly = s["support"][i]
        if len(poly) < 3:
            continue
        colour, ls = styles[kind]
        key = "double support" if kind in ("shift", "shift_back", "settle") else kind.replace("_", " ")
        label = f"support polygon, {key}" if key not in drawn else None
        drawn.add(key)
        closed = np.vstack([poly, poly[:1]]) * 100
        if kind == "balance_on":
            ax.fill(closed[:, 0], closed[:, 1], fc=colour, alpha=0.18, lw=0)
        ax.plot(closed[:, 0], closed[:, 1], ls=ls, color=colour, lw=1.8 if kind == "balance_on" else 1.2,
                label=label)
    com, tgt = s["com"] * 100, s["com_target"] * 100
    ax.plot(com[:, 0], com[:, 1], "-", color="#e377c2", lw=2.5, label="COG (ground projection)")
    ax.plot(tgt[:, 0], tgt[:, 1], "k--", lw=0.9, label="COG target")
    k = int(np.argmin(s["com_margin"]))
    ax.plot(com[k, 0], com[k, 1], "o", ms=8, mfc="none", mec="k",
            label=f"smallest margin, {s['com_margin'][k] * 1000:.1f} mm at {t[k]:.1f} s")
    ax.set_aspect("equal")
    ax.set_xlabel("x (cm, forward)")
    ax.set_ylabel("y (cm, left)")
    ok = "completed" if report["completed"] else f"FAILED: {report['failure']}"
    ss = report["single_support_time"]
    ax.set_title(f"NAO balance task, COG over the support polygon (seen from above)\n{ok}; on one foot "
                 f"{ss[0]:.1f} s (left), {ss[1]:.1f} s (right); smallest COG margin "
                 f"{report['min_com_margin'] * 1000:.1f} mm", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    fig.savefig(path, dpi=80, bbox_inches="tight")
    plt.close(fig)


def plot_cog_time(report: dict, path: str) -> None:
    """(b) COG x, y, z and their targets over time, and the margin, with phase bands."""
    plt = _pyplot()
    s = report["samples"]
    t = s["time"]
    fig, axes = plt.subplots(4, 1, figsize=(9, 8), sharex=True)
    for k, (ax, lab) in enumerate(zip(axes, ("x (forward)", "y (left)", "z (up)"))):
        _phase_bands(ax, report["phases"], labels=k == 0)
        ax.plot(t, s["com_target"][:, k] * 100, "k--", lw=1.0, label="target")
        ax.plot(t, s["com"][:, k] * 100, "-", color="#e377c2", lw=1.5, label="COG")
        ax.set_ylabel(f"COG {lab} (cm)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, ncol=4, loc="upper right")
    ax = axes[3]
    _phase_bands(ax, report["phases"])
    ax.plot(t, s["com_margin"] * 1000, "-", color="#2ca02c", lw=1.2)
    ax.axhline(0, color="r", lw=1)
    ax.set_ylabel("margin to the\nsupport edge (mm)")
    ax.set_xlabel("time (s)")
    ax.grid(alpha=0.3)
    axes[0].set_title(f"COG tracking (largest error {report['max_com_error'] * 1000:.2f} mm)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def plot_sole_forces(report: dict, weight: float, path: str) -> None:
    """(c) The normal force on each sole over time."""
    plt = _pyplot()
    s = report["samples"]
    t = s["time"]
    fig, ax = plt.subplots(figsize=(9, 3.6))
    _phase_bands(ax, report["phases"], labels=True)
    ax.plot(t, s["sole_force"][:, 0], color="#1f77b4", lw=1.3, label="left sole")
    ax.plot(t, s["sole_force"][:, 1], color="#d62728", lw=1.3, label="right sole")
    ax.axhline(weight, color="k", ls=":", lw=1, label=f"weight m g = {weight:.1f} N")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("normal force (N)")
    ss = report["single_support_time"]
    ax.set_title(f"Sole normal forces (one foot loaded: left {ss[0]:.1f} s, right {ss[1]:.1f} s)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.2))
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


LEG_JOINTS = ("HipYawPitch", "HipRoll", "HipPitch", "KneePitch", "AnklePitch", "AnkleRoll")


def plot_torques(report: dict, path: str) -> None:
    """(d) |τ| / limit of each leg joint over time, the limit at 1; the largest over all joints."""
    plt = _pyplot()
    s = report["samples"]
    t = s["time"]
    names = report["joint_names"]
    ratio = np.abs(s["tau"]) / np.asarray(report["effort_limits"])[None, :]
    fig, axes = plt.subplots(3, 1, figsize=(9, 7.5), sharex=True)
    colours = plt.get_cmap("tab10").colors
    for ax, side, label in ((axes[0], "L", "left leg"), (axes[1], "R", "right leg")):
        _phase_bands(ax, report["phases"])
        for c, j in zip(colours, LEG_JOINTS):
            if side + j not in names:
                continue  # RHipYawPitch: one motor with LHipYawPitch, plotted with the left leg
            k = names.index(side + j)
            ax.plot(t, ratio[:, k], lw=1.0, color=c, label=side + j)
        ax.axhline(1.0, color="r", lw=1.2)
        ax.set_ylim(0, 1.1)
        ax.set_ylabel(f"|τ| / limit\n{label}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3, loc="upper right")
    ax = axes[2]
    _phase_bands(ax, report["phases"])
    worst = ratio.max(axis=1)
    ax.plot(t, worst, color="k", lw=1.0, label=f"largest over all {len(names)} motors")
    ax.axhline(1.0, color="r", lw=1.2, label="limit")
    ax.set_ylim(0, 1.1)
    ax.set_ylabel("max |τ| / limit")
    ax.set_xlabel("time (s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    axes[0].set_title(f"Joint torques against their limits (largest ratio {report['max_torque_ratio']:.2f}, "
                      f"every tick)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def plot_robustness(rob: dict, path: str) -> None:
    plt = _pyplot()
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="polar")
    d = np.radians(rob["directions_deg"])
    for key, c, label in (("double", "#1f77b4", "double support"), ("single", "#d62728", "on the left foot"),
                          ("double_stepping", "#2ca02c", "double support, stepping")):
        if key not in rob:
            continue
        j = np.asarray(rob[key])
        ax.plot(np.append(d, d[0]), np.append(j, j[0]), "o-", color=c, label=label)
    ax.set_title(f"Largest torso push survived (N·s, {rob['duration']} s long)\n"
                 "direction of the push, 0° = forward, 90° = left", fontsize=9)
    ax.legend(fontsize=8, loc="lower left", bbox_to_anchor=(-0.1, -0.15))
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------------------
# Animation
# ---------------------------------------------------------------------------------------------------------

def write_animation(report: dict, model: fb.Model, path: str, frames: int = 300, fps: int = 25,
                    progress: Callable[[str], None] = print, title: str = "NAO balance task",
                    target_label: str = "COG target") -> int:
    """A GIF of the robot's collision shapes from the side (x-z), the front (y-z) and above (x-y, with the
    support polygon and the COG), a time-lapse of the run in ``frames`` frames. Returns the frame count.

    The static parts (axes, ground) are drawn once and the moving shapes blitted over them each frame;
    the frames are written by Pillow (what matplotlib's ``PillowWriter`` does, without its full redraw
    per frame)."""
    plt = _pyplot()
    from matplotlib.patches import Polygon
    from PIL import Image

    s = report["samples"]
    n = len(s["time"])
    frames = max(1, min(frames, n))
    idx = np.unique(np.linspace(0, n - 1, frames).round().astype(int))
    geoms = model.geometries

    def colour(name: str) -> str:
        if name.startswith(("l_", "L")):
            return "#4c72b0"
        if name.startswith(("r_", "R")):
            return "#c44e52"
        return "#8c8c8c"

    base = s["q"][0][:3]
    views = ((0, 2), (1, 2), (0, 1))
    fig, axes = plt.subplots(1, 3, figsize=(10.5, 3.9), dpi=70)
    titles = ("side (x forward, z up)", "front (y left, z up)", "from above (x, y): support polygon, COG")
    polys: list[list] = [[] for _ in views]
    moving = []
    for a, (ax, (i, j)) in enumerate(zip(axes, views)):
        ax.set_aspect("equal")
        ax.set_title(titles[a], fontsize=9)
        ax.tick_params(labelsize=7)
        if a < 2:
            c = base[i]
            ax.set_xlim(c - 0.25, c + 0.25)
            ax.set_ylim(-0.02, 0.6)
            ax.axhline(0.0, color="#6b4f2a", lw=2)
        else:
            ax.set_xlim(base[0] - 0.12, base[0] + 0.16)
            ax.set_ylim(base[1] - 0.14, base[1] + 0.14)
            ax.grid(alpha=0.3)
        order = range(len(geoms)) if a < 2 else [k for k, g in enumerate(geoms) if "sole" in g["name"]]
        for k in order:
            p = Polygon(np.zeros((3, 2)), closed=True, fc=colour(geoms[k]["name"]), ec="k", lw=0.5,
                        alpha=0.85 if a < 2 else 0.3)
            ax.add_patch(p)
            polys[a].append((k, p))
            moving.append(p)
    sup = Polygon(np.zeros((3, 2)), closed=True, fc="#2ca02c", alpha=0.3, ec="#2ca02c")
    axes[2].add_patch(sup)
    (com_side,) = axes[0].plot([], [], "x", color="#e377c2", ms=8, mew=2)
    (com_front,) = axes[1].plot([], [], "x", color="#e377c2", ms=8, mew=2)
    (path_top,) = axes[2].plot([], [], "-", color="#e377c2", lw=0.8, alpha=0.6)
    (tgt_top,) = axes[2].plot([], [], "+", color="k", ms=9, label=target_label)
    (com_top,) = axes[2].plot([], [], "o", color="#e377c2", ms=6, label="COG")
    axes[2].legend(fontsize=7, loc="lower right")
    text = fig.text(0.5, 0.95, "", ha="center", va="center", fontsize=10)
    moving += [sup, com_side, com_front, path_top, tgt_top, com_top, text]
    for artist in moving:
        artist.set_animated(True)
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    duration = float(s["time"][-1] - s["time"][0]) if n > 1 else 0.0
    speed = duration / max(len(idx) / fps, 1e-9) if n > 1 else 1.0
    images = []
    t0 = time.time()
    for f, i in enumerate(idx):
        poses = model.geometry_placements(s["q"][i])
        for a, (u, w) in enumerate(views):
            for k, p in polys[a]:
                pts, r = shape_points(geoms[k]["shape"], geoms[k]["size"], poses[k])
                p.set_xy(silhouette(pts, r, (u, w)))
        poly = s["support"][i]
        sup.set_xy(poly if len(poly) >= 3 else np.zeros((3, 2)))
        c, ct = s["com"][i], s["com_target"][i]
        com_side.set_data([c[0]], [0.0])
        com_front.set_data([c[1]], [0.0])
        com_top.set_data([c[0]], [c[1]])
        tgt_top.set_data([ct[0]], [ct[1]])
        path_top.set_data(s["com"][: i + 1, 0], s["com"][: i + 1, 1])
        text.set_text(f"{title}   t = {s['time'][i]:5.2f} s   {s['phase'][i].replace('_', ' ')}"
                      f"   (time-lapse ×{speed:.1f})")
        canvas.restore_region(background)
        for artist in moving:
            fig.draw_artist(artist)
        rgb = np.asarray(canvas.buffer_rgba())[..., :3]
        images.append(Image.fromarray(rgb).quantize(colors=64, method=Image.Quantize.FASTOCTREE))
        if (f + 1) % 50 == 0 or f + 1 == len(idx):
            progress(f"  animation: frame {f + 1}/{len(idx)} ({time.time() - t0:.1f} s)")
    plt.close(fig)
    images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000 / fps), loop=0)
    return len(images)


# ---------------------------------------------------------------------------------------------------------
# Stepping, shown
# ---------------------------------------------------------------------------------------------------------

#: The demonstration's pushes (0.1 s on the torso, 1 s into standing): each is lost by the no-step law and
#: survived with the capture-point stepping law on the nominal robot (tested).
STEPPING_PUSHES = {"forward": (0.0, 3.0), "lateral": (90.0, 2.65), "backward": (180.0, 2.45)}
#: The nominal robot: no domain randomisation, no sensor noise.
NOMINAL_ROBOT = dict(mass_randomization=0.0, com_randomization=0.0, friction=0.8, motor_strength=1.0, latency=0,
                     gyro_noise=0.0, accelerometer_noise=0.0, encoder_noise=0.0, encoder_velocity_noise=0.0,
                     fsr_noise=0.0)


def stepping_trial(direction_deg: float, impulse: float, stepping: bool = True, seconds: float = 4.0,
                   drive: str = "torque") -> dict:
    """One push on the nominal robot standing in ``NaoBalance-v3`` with the analytic law (``stepping``: its
    capture-point stepping): the push, 0.1 s on the torso at 1 s, toward ``direction_deg`` (0: forward, 90:
    left). Returns ``{"fell", "samples": {time, q, com, capture_point, support, phase}}``, one sample per
    control step; the capture point is ``c + ċ / ω`` with ``ω = sqrt(g / z_c)`` and ``ċ`` the COM's
    velocity over the control step."""
    import gymnasium as gym

    import floatbase.envs  # noqa: F401  (registers the environments)

    env = gym.make("floatbase/NaoBalance-v3", stepping=stepping, residual_scale=0.0, drive=drive,
                   max_episode_steps=10**6, **NOMINAL_ROBOT)
    th = math.radians(direction_deg)
    push = {"time": 1.0, "body": "torso", "duration": 0.1,
            "impulse": [impulse * math.cos(th), impulse * math.sin(th), 0.0]}
    env.reset(seed=0, options={"pushes": [push]})
    core = env.unwrapped._core
    model = fb.Model.nao()
    zero = np.zeros(env.action_space.shape, np.float32)
    rows: dict[str, list] = {k: [] for k in ("time", "q", "v", "com", "support", "phase")}
    fell = False

    def record():
        st = core.render_state()
        rows["time"].append(st["time"])
        rows["q"].append(np.asarray(st["q"], float))
        rows["v"].append(np.asarray(st["v"], float))
        rows["com"].append(np.asarray(st["com"], float))
        rows["support"].append(np.asarray(st["support"], float).reshape(-1, 2))
        # Each loaded contact point belongs to the nearer sole (their centres are 10 cm apart).
        centres = np.stack([sole_outline(model, st["q"], name).mean(axis=0) for name in ("l_sole", "r_sole")])
        pts = np.asarray(st["contacts"], float).reshape(-1, 3)[:, :2]
        near = np.argmin(np.linalg.norm(pts[:, None, :] - centres[None], axis=2), axis=1) if len(pts) else []
        soles = [name for k, name in enumerate(("l_sole", "r_sole")) if np.any(near == k)]
        rows["phase"].append({2: "double support", 1: f"on the {'left' if soles == ['l_sole'] else 'right'} foot"}
                             .get(len(soles), "no support"))

    record()
    while rows["time"][-1] < seconds - 1e-9:
        _, _, terminated, truncated, _ = env.step(zero)
        record()
        if terminated or truncated:
            fell = bool(terminated)
            break
    env.close()
    s = {k: (np.asarray(v) if k not in ("support", "phase") else v) for k, v in rows.items()}
    # The COG velocity of the state, J_cog(q) v (not a difference of the sampled COG).
    vel = np.stack([model.com_jacobian(q) @ v for q, v in zip(s["q"], s["v"])])
    omega = np.sqrt(float(np.linalg.norm(model.gravity)) / s["com"][:, 2:3])
    s["capture_point"] = s["com"] + vel / omega
    s["capture_point"][:, 2] = 0.0
    return {"fell": fell, "direction_deg": direction_deg, "impulse": impulse, "samples": s}


def feet_moved(model: fb.Model, samples: dict, tolerance: float = 0.01) -> dict[str, float]:
    """The soles whose centre ends more than ``tolerance`` (m) from where it started, with that distance
    (the footholds a trial's steps made)."""
    out = {}
    for name in ("l_sole", "r_sole"):
        d = float(np.linalg.norm(sole_outline(model, samples["q"][-1], name).mean(axis=0)
                                 - sole_outline(model, samples["q"][0], name).mean(axis=0)))
        if d > tolerance:
            out[name] = d
    return out


def plot_stepping_top(trials: dict[str, dict], model: fb.Model, path: str) -> None:
    """Top view of stepping trials, one panel each: the soles where they start and where they end (the
    footholds), the support polygon before the push, at the largest capture-point excursion and at the end,
    the COM's ground projection and the capture point over time."""
    plt = _pyplot()
    fig, axes = plt.subplots(1, len(trials), figsize=(5.6 * len(trials), 5.0), squeeze=False)
    for ax, (name, tr) in zip(axes[0], trials.items()):
        s = tr["samples"]
        for q, alpha, when in ((s["q"][0], 0.12, "start"), (s["q"][-1], 0.35, "end")):
            for sole, c in (("l_sole", "#1f77b4"), ("r_sole", "#d62728")):
                o = sole_outline(model, q, sole) * 100
                ax.fill(o[:, 0], o[:, 1], fc=c, alpha=alpha, ec=c, lw=0.8,
                        label=f"{'left' if sole[0] == 'l' else 'right'} sole, {when}")
        com, xi = s["com"] * 100, s["capture_point"] * 100
        i_push = int(np.searchsorted(s["time"], 0.95))
        i_far = int(np.argmax(np.linalg.norm(xi[:, :2] - com[0, :2], axis=1)))
        for i, ls, label in ((i_push, "--", "support before the push"),
                             (i_far, ":", "support at the capture point's largest excursion"),
                             (len(s["time"]) - 1, "-", "support at the end")):
            poly = s["support"][i]
            if len(poly) >= 3:
                closed = np.vstack([poly, poly[:1]]) * 100
                ax.plot(closed[:, 0], closed[:, 1], ls=ls, color="#2ca02c", lw=1.4, label=label)
        ax.plot(com[:, 0], com[:, 1], "-", color="#e377c2", lw=2.2, label="COM (ground projection)")
        ax.plot(xi[:, 0], xi[:, 1], "-", color="k", lw=0.9, alpha=0.8, label="capture point c + ċ/ω")
        th = math.radians(tr["direction_deg"])
        ax.annotate("", xy=(com[0, 0] + 6 * math.cos(th), com[0, 1] + 6 * math.sin(th)), xytext=(com[0, 0], com[0, 1]),
                    arrowprops=dict(arrowstyle="->", color="#ff7f0e", lw=2))
        moved = ", ".join(f"{'left' if k[0] == 'l' else 'right'} foot {100 * d:.1f} cm" for k, d in feet_moved(model, s).items())
        ax.set_title(f"{name}: {tr['impulse']:g} N·s toward {tr['direction_deg']:g}° (orange), "
                     f"{'FELL' if tr['fell'] else 'survived'}\nfeet moved: {moved or 'none'}", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("x (cm, forward)")
        ax.set_ylabel("y (cm, left)")
        ax.grid(alpha=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=7, loc="lower center", ncol=4)
    fig.suptitle("NAO, capture-point stepping (nominal robot, torque drives, law at 1 kHz), seen from above", fontsize=10)
    fig.tight_layout(rect=(0, 0.12, 1, 0.95))
    fig.savefig(path, dpi=80, metadata={"Software": None})
    plt.close(fig)


def stepping_demo(out_dir: str = "out/balance", frames: int = 120, fps: int = 25,
                  progress: Callable[[str], None] = print) -> dict:
    """The stepping law shown (issue 12): for each of :data:`STEPPING_PUSHES`, the push with and without
    stepping; writes ``stepping_top.png`` and ``stepping_<name>.gif`` (the collision shapes) to ``out_dir``
    and returns, per push, whether each law fell and the number of steps taken."""
    os.makedirs(out_dir, exist_ok=True)
    model = fb.Model.nao()
    trials, out = {}, {}
    for name, (deg, j) in STEPPING_PUSHES.items():
        tr = stepping_trial(deg, j)
        no_step = stepping_trial(deg, j, stepping=False)
        trials[name] = tr
        moved = feet_moved(model, tr["samples"])
        out[name] = {"direction_deg": deg, "impulse": j, "stepping_fell": tr["fell"], "no_step_fell": no_step["fell"],
                     "feet_moved_m": moved}
        progress(f"stepping, {name} ({j:g} N·s toward {deg:g}°): with stepping {'fell' if tr['fell'] else 'survived'} "
                 f"(feet moved: {', '.join(f'{k} {100 * d:.1f} cm' for k, d in moved.items()) or 'none'}); "
                 f"without {'fell' if no_step['fell'] else 'survived'}")
        s = tr["samples"]
        report = {"samples": {**s, "com_target": s["capture_point"]}}
        gif = os.path.join(out_dir, f"stepping_{name}.gif")
        write_animation(report, model, gif, frames, fps, progress,
                        title=f"NAO, {j:g} N·s toward {deg:g}°, stepping", target_label="capture point")
        out[name]["gif"] = os.path.basename(gif)
    plot_stepping_top(trials, model, os.path.join(out_dir, "stepping_top.png"))
    progress(f"wrote stepping_top.png and {', '.join(v['gif'] for v in out.values())} in {out_dir}")
    return out


# ---------------------------------------------------------------------------------------------------------
# Robustness
# ---------------------------------------------------------------------------------------------------------

def measure_robustness(directions: int = 8, high: float = 4.0, tolerance: float = 0.02, workers: int = 2,
                       progress: Callable[[str], None] = print, stepping: bool = False,
                       options: dict | None = None) -> dict:
    """The largest torso push (N·s, 0.1 s long) survived in ``directions`` horizontal directions, standing
    on both feet and on the left foot in the balance task; trials run in ``workers`` threads (the GIL is
    released). A value equal to ``high`` means "at least ``high``". ``stepping``: also standing on both feet
    with the capture-point stepping law (key ``double_stepping``). ``options``: the ``Sim`` options of the
    trials (e.g. ``{"drive": "position"}``; default: the defaults)."""
    degs = [360.0 * k / directions for k in range(directions)]
    keys = ("double", "single") + (("double_stepping",) if stepping else ())
    jobs = [(key, k) for key in keys for k in range(directions)]
    out = {key: [None] * directions for key in keys}

    def trial(key: str, k: int) -> float:
        if key == "double_stepping":
            return fb.largest_survived_impulse("double", math.radians(degs[k]), high, tolerance, stepping=True,
                                               options=options)
        return fb.largest_survived_impulse(key, math.radians(degs[k]), high, tolerance, options=options)

    t0 = time.time()
    with ThreadPoolExecutor(max_workers=max(1, workers)) as pool:
        futs = {pool.submit(trial, stance, k): (stance, k) for stance, k in jobs}
        for done, fut in enumerate(as_completed(futs), 1):
            stance, k = futs[fut]
            out[stance][k] = float(fut.result())
            progress(f"  robustness {done:2d}/{len(jobs)}: {stance:6s} support, push toward {degs[k]:5.1f}°: "
                     f"{out[stance][k]:.2f} N·s ({time.time() - t0:.0f} s)")
    return {
        "directions_deg": degs,
        **out,
        "high": high,
        "tolerance": tolerance,
        "duration": 0.1,
        "horizon": 3.0,
        "body": "torso",
        "seconds": round(time.time() - t0, 1),
        "note": "largest impulse (N·s) of a 0.1 s torso push survived for 3 s; 'single' is on the left foot, "
                "2 s into the balance phase; a value equal to 'high' means at least that",
    }


# ---------------------------------------------------------------------------------------------------------
# The whole job
# ---------------------------------------------------------------------------------------------------------

def run(out_dir: str = "out/balance", *, quick: bool = False, robustness: bool = False, animation: bool = True,
        frames: int | None = None, fps: int = 25, log_every: int = 10, directions: int = 8,
        workers: int = 2, params: dict | None = None, gains: dict | None = None,
        progress: Callable[[str], None] | None = None, stepping: bool = False, drive: str = "torque") -> dict:
    """Runs the balance task in the simulator (default ``Sim`` options, the analytic controller) and writes
    ``summary.json``, the PNG plots and ``balance.gif`` under ``out_dir``; returns the summary.

    ``drive``: ``"torque"`` (the law's torques at every 1 ms step) or ``"position"`` (the NAO's interface:
    the law every 10 ms, its torques turned into position targets through the drive model; the torque
    figures are then the torques the drives delivered).

    ``quick``: shorter phases (:data:`QUICK_PARAMS`) and 40 animation frames (default 300); ``params`` and
    ``gains`` override the task's parameters and the controller's gains (see ``fb.run_balance_task``);
    ``robustness``: also measure the largest push survived in ``directions`` directions (about a minute).
    """
    say = progress or (lambda m: print(m, flush=True))
    os.makedirs(out_dir, exist_ok=True)
    p = dict(QUICK_PARAMS) if quick else {}
    p.update(params or {})
    g = dict(gains or {})
    frames = frames if frames is not None else (40 if quick else 300)
    model = fb.Model.nao()
    sim = fb.Sim(model, drive=drive)
    sim.reset()
    task = fb.BalanceTask(model, sim.q, **p)
    say(f"balance task: {task.duration:.1f} s simulated at {sim.dt * 1000:g} ms "
        f"({'quick phases' if quick else 'default phases'}), running...")
    t0 = time.time()
    report = fb.run_balance_task(sim, log_every, **p, **g)
    wall = time.time() - t0
    ticks = round(report["duration"] / report["dt"])
    ok = "completed" if report["completed"] else f"FAILED ({report['failure']})"
    ss = report["single_support_time"]
    say(f"  {ok} in {wall:.2f} s ({wall / ticks * 1e6:.1f} µs per 1 ms tick, controller + simulator; "
        f"real-time factor {report['duration'] / wall:.1f})")
    say(f"  one foot loaded: left {ss[0]:.2f} s, right {ss[1]:.2f} s; smallest COG margin "
        f"{report['min_com_margin'] * 1000:.1f} mm; stance slip {report['max_stance_slip'] * 1000:.3f} mm; "
        f"largest |τ|/limit {report['max_torque_ratio']:.3f}; largest COG error "
        f"{report['max_com_error'] * 1000:.2f} mm")

    summary = summary_of(report)
    summary.update({
        "simulated_seconds": report["duration"],
        "wall_seconds": round(wall, 3),
        "us_per_tick": round(wall / ticks * 1e6, 2),
        "dt": report["dt"],
        "quick": quick,
        "params": report["params"],
        "gains": report["gains"],
        "sim_options": sim.options,
        "samples": len(report["samples"]["time"]),
        "log_every": report["log_every"],
    })
    files = {}
    say("plots...")
    t1 = time.time()
    files["cog_top"] = os.path.join(out_dir, "cog_top.png")
    plot_cog_top(report, model, files["cog_top"])
    files["cog_time"] = os.path.join(out_dir, "cog_time.png")
    plot_cog_time(report, files["cog_time"])
    files["sole_forces"] = os.path.join(out_dir, "sole_forces.png")
    plot_sole_forces(report, model.total_mass * float(np.linalg.norm(model.gravity)), files["sole_forces"])
    files["torques"] = os.path.join(out_dir, "torques.png")
    plot_torques(report, files["torques"])
    say(f"  4 plots in {time.time() - t1:.1f} s")
    if animation:
        say(f"animation ({frames} frames at {fps} fps)...")
        t1 = time.time()
        files["animation"] = os.path.join(out_dir, "balance.gif")
        summary["animation_frames"] = write_animation(report, model, files["animation"], frames, fps, say)
        say(f"  written in {time.time() - t1:.1f} s")
    if robustness:
        say(f"robustness: largest torso push survived in {directions} directions, double support and on one "
            f"foot ({workers} threads)...")
        rob = measure_robustness(directions, workers=workers, progress=say, stepping=stepping,
                                 options=None if drive == "torque" else {"drive": drive})
        summary["robustness"] = rob
        files["robustness"] = os.path.join(out_dir, "robustness.png")
        plot_robustness(rob, files["robustness"])
        say("  direction (deg)  " + " ".join(f"{d:6.0f}" for d in rob["directions_deg"]))
        for key in ("double", "single", "double_stepping"):
            if key in rob:
                say(f"  {key:15s}  " + " ".join(f"{j:6.2f}" for j in rob[key]))
    summary["files"] = {k: os.path.basename(v) for k, v in files.items()}
    path = os.path.join(out_dir, "summary.json")
    with open(path, "w", encoding="utf-8") as f:
        json.dump(_jsonable(summary), f, indent=2)
        f.write("\n")
    say(f"wrote {path} and {', '.join(os.path.basename(v) for v in files.values())} in {out_dir}")
    return summary


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m floatbase balance", description=__doc__.split("\n\n")[0],
                                 epilog="Exit status 1 if the task did not complete.")
    ap.add_argument("--out", default="out/balance", help="output folder (default out/balance)")
    ap.add_argument("--quick", action="store_true", help="short phases (8.6 s) and a 40-frame animation")
    ap.add_argument("--robustness", action="store_true",
                    help="also measure the largest torso push survived in 8 directions (about a minute)")
    ap.add_argument("--stepping", action="store_true",
                    help="with --robustness, also the double-support sweep with the capture-point stepping law")
    ap.add_argument("--stepping-demo", action="store_true",
                    help="also show the stepping law on a forward, a lateral and a backward push: stepping_top.png and "
                         "a GIF each")
    ap.add_argument("--directions", type=integer_at_least(1), default=8, help="push directions for --robustness (default 8)")
    ap.add_argument("--workers", type=integer_at_least(1), default=2, help="threads for --robustness (default 2)")
    ap.add_argument("--frames", type=integer_at_least(1), default=None, help="animation frames (default 300; 40 with --quick)")
    ap.add_argument("--fps", type=integer_at_least(1), default=25, help="animation frame rate (default 25)")
    ap.add_argument("--no-animation", action="store_true", help="skip the GIF")
    ap.add_argument("--log-every", type=integer_at_least(1), default=10, help="simulator ticks per logged sample (default 10)")
    ap.add_argument("--drive", choices=("torque", "position"), default="torque",
                    help="torque drives with the law at 1 kHz (default), or the NAO's position drives with the "
                         "law at 100 Hz")
    a = ap.parse_args(argv)
    s = run(a.out, quick=a.quick, robustness=a.robustness, animation=not a.no_animation, frames=a.frames,
            fps=a.fps, log_every=a.log_every, directions=a.directions, workers=a.workers, stepping=a.stepping,
            drive=a.drive)
    if a.stepping_demo:
        stepping_demo(a.out, frames=a.frames or (40 if a.quick else 120), fps=a.fps)
    return 0 if s["completed"] else 1


if __name__ == "__main__":
    sys.exit(main())
