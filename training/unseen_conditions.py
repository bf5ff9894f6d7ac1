"""The shipped policies under conditions their training never had: pushes of another shape, and robots
outside the training's randomisation.

Every shipped setting trained with random 0.1 s pushes on the torso, on robots randomised as the envs'
defaults (links' masses ×[0.9, 1.1], COMs ±5 mm, friction 0.6–1.0, motor strength 0.9–1.1, 0–2 steps of
latency), and the comparison pushes and randomises the same way. Here the comparison's own cells (the same
directions, push times and robot seeds, protocol seed 20261215) meet

- *pushes* of another shape: 0.05 s (sharper, twice the force for the same impulse), 0.3 s (longer, a
  third of it; its impulse grid continued to 5 N·s, since on one foot the standard grid's top, 3 N·s,
  censors it), or 0.1 s on the head instead of the torso (higher up, it pitches the body more);
- *robots* outside the training's ranges: every motor 10–20 % weaker (strength 0.8–0.9), links' masses and
  COMs randomised twice as widely (×[0.8, 1.2], ±10 mm), a slipperier floor (friction 0.4–0.6), up to
  4 simulator steps of latency (the training's 2), or three times the training's sensor noise.

Each policy and each law meets the same conditions (`compare.evaluate`: `--push-duration`, `--push-body`,
`--impulse-top`, `--env-kwargs`). Per condition and setting: the 50 % impulse's IQM over the five seeds
with its 95 % stratified-bootstrap interval, the gain over the law it rides on (pure RL: over the position
law, as in the comparison), the robots lost with no push, and the probability of improvement over pure RL
(after its 2.4 M steps).

    python training/unseen_conditions.py            # the conditions not yet run (resumable), then the report
    python training/unseen_conditions.py --report   # only the report, from the JSON already written

Writes `training/results/unseen_conditions/<condition>.json` (as `compare.py --evaluate ... --json`; a
condition whose recorded protocols or keywords differ from what it asks now is run again), and
`unseen_conditions.md`, `pushes.png` and `robots.png` beside them; the reference rows (the training's
pushes and robots) are the committed comparison's `training/results/comparison.json`.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import compare  # noqa: E402
import stats  # noqa: E402

OUT = HERE / "results" / "unseen_conditions"
#: condition -> (family, label, `compare.evaluate` keywords); the reference is the comparison's.
CONDITIONS = {
    "duration_0.05s": ("pushes", "0.05 s on the torso", {"push_duration": 0.05}),
    # 0.3 s pushes are soft enough that on one foot most seeds and laws survive the grid's top (3 N·s):
    # the grid is continued at its spacing to 5 N·s (two feet: its own top), so nothing is censored.
    "duration_0.3s": ("pushes", "0.3 s on the torso", {"push_duration": 0.3, "impulse_top": 5.0}),
    "head": ("pushes", "0.1 s on the head", {"push_body": "Head"}),
    "weak_motors": ("robots", "motors at 0.8-0.9 of their strength", {"env_kwargs": {"motor_strength": [0.8, 0.9]}}),
    "wide_mass": ("robots", "masses x[0.8, 1.2], COMs +-10 mm",
                  {"env_kwargs": {"mass_randomization": 0.2, "com_randomization": 0.01}}),
    "low_friction": ("robots", "friction 0.4-0.6", {"env_kwargs": {"friction": [0.4, 0.6]}}),
    "long_latency": ("robots", "latency 0-4 steps", {"env_kwargs": {"latency": 4}}),
    # (Added after the four above had run, under the same five checks: sensor noise, three times the
    # training's on every sensor.)
    "noisy_sensors": ("robots", "sensor noise x3", {"env_kwargs": {
        "gyro_noise": 0.03, "accelerometer_noise": 0.15, "encoder_noise": 0.003, "encoder_velocity_noise": 0.06,
        "fsr_noise": 0.6}}),
}
FAMILIES = {"pushes": ("pushes unlike the training's", "0.1 s on the torso (trained; the comparison)"),
            "robots": ("robots outside the training's randomisation",
                       "the training's randomisation (the comparison)")}
#: per stance, setting (checkpoint directory) -> the comparison's controller, from the comparison's suites
SETTINGS = {stance: {pattern.format(prefix): ctrl for suite in compare.SUITES.values() if stance in suite["stances"]
                     for ctrl, pattern in suite["learned"].items()}
            for stance, (_, prefix, _) in compare.STANCES.items()}
PURE_RL = compare.SUITES["position"]["pure"]
POSITION_LAW_OF = "residual_target"  # pure RL's gain is over the position law, the target residual's


#: What in a condition's record decides its results (its name, wall time and the like do not).
RESULT_KEYS = ("protocol_seed", "quick", "protocols", "env_kwargs")


def record_of(name: str, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """What condition `name` writes: `compare.evaluation_record` of its rows, the condition named."""
    return compare.evaluation_record(rows, **CONDITIONS[name][2], condition=name)


def is_done(name: str) -> bool:
    """Condition `name` has its JSON, run on the protocols and keywords it asks for now (else it is run again)."""
    path = OUT / f"{name}.json"
    if not path.is_file():
        return False
    recorded, asked = json.loads(path.read_text())["evaluate"], record_of(name, [])["evaluate"]
    return all(recorded.get(k) == asked.get(k) for k in RESULT_KEYS)


def run_condition(name: str, checkpoints: Path, jobs: int | None) -> None:
    """Every shipped setting through the protocol under condition `name`, written to `OUT/<name>.json`."""
    kwargs = CONDITIONS[name][2]
    dirs = [checkpoints / s for stance in SETTINGS.values() for s in stance]
    start = time.time()
    rows = compare.evaluate(dirs, jobs=jobs, **kwargs)
    record = record_of(name, rows)
    record["evaluate"]["wall_s"] = round(time.time() - start, 1)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / f"{name}.json").write_text(json.dumps(record, indent=1) + "\n")


def figures(per_seed: list[float], lost: list[int] | int, law: float, pure: list[float] | None,
            top: float) -> dict[str, Any]:
    """One setting under one condition: IQM, gain over `law`, lost with no push, P over pure RL; `top`:
    the largest impulse of its protocol (a 50 % impulse there is a bound from below)."""
    out = {"per_seed": per_seed, "iqm": stats.iqm(per_seed, seed=0), "gain": stats.ratio_iqm(per_seed, law, seed=0),
           "lost": int(np.sum(lost)), "law": law, "top": top}
    out["p_pure"] = stats.probability_of_improvement(per_seed, pure, seed=0) if pure is not None else None
    return out


def reference() -> dict[str, dict[str, Any]]:
    """stance -> controller -> figures of the committed comparison (its own IQM and gain, intervals and all;
    only P over pure RL is this table's, against pure RL after 2.4 M steps rather than at equal steps)."""
    comparison = json.loads((HERE / "results" / "comparison.json").read_text())
    ref: dict[str, dict[str, Any]] = {}
    for stance, settings in SETTINGS.items():
        res = comparison["results"][stance]
        top = max(comparison["protocol"][stance]["impulses"])
        ref[stance] = {}
        for ctrl in settings.values():
            law = res[compare.SUITES[res[ctrl]["suite"]]["analytic"][0]]  # (pure RL's: the position law)
            pure = res[PURE_RL]["impulse_50_per_seed"] if ctrl != PURE_RL else None
            ref[stance][ctrl] = figures(res[ctrl]["impulse_50_per_seed"], res[ctrl]["no_push_lost"],
                                        law["impulse_50_per_seed"][0], pure, top)
            ref[stance][ctrl].update(iqm=res[ctrl]["impulse_50"], gain=res[ctrl]["gain"])
    return ref


def collect(checkpoints: Path) -> dict[str, dict[str, dict[str, dict[str, Any]]]]:
    """family -> label -> stance -> controller -> figures: the reference and every condition run."""
    ref = reference()
    table: dict[str, dict[str, dict[str, dict[str, Any]]]] = {f: {label: ref} for f, (_, label) in FAMILIES.items()}
    for name, (family, label, _) in CONDITIONS.items():
        if not is_done(name):
            continue
        record = json.loads((OUT / f"{name}.json").read_text())
        rows = {Path(r["directory"]).name: r for r in record["rows"]}
        by_stance: dict[str, dict[str, dict[str, Any]]] = {}
        for stance, settings in SETTINGS.items():
            pure_row = rows[next(s for s, c in settings.items() if c == PURE_RL)]
            target_row = rows[next(s for s, c in settings.items() if c == POSITION_LAW_OF)]
            top = max(record["evaluate"]["protocols"][stance]["impulses"])
            by_stance[stance] = {}
            for setting, ctrl in settings.items():
                r = rows[setting]
                law = target_row["law_impulse_50"] if ctrl == PURE_RL else r["law_impulse_50"]
                pure = pure_row["impulse_50_per_seed"] if ctrl != PURE_RL else None
                by_stance[stance][ctrl] = figures(r["impulse_50_per_seed"], r["no_push_lost"], law, pure, top)
                by_stance[stance][ctrl]["law_lost"] = (target_row if ctrl == PURE_RL else r)["law_no_push_lost"]
        table[family][label] = by_stance
    return table


def _ci(d: dict[str, float], key: str, fmt: str = "{:.2f}", scale: float = 1.0) -> str:
    return f"{fmt.format(d[key] * scale)} [{fmt.format(d['low'] * scale)}, {fmt.format(d['high'] * scale)}]"


def markdown(table: dict[str, dict[str, dict[str, dict[str, Any]]]]) -> str:
    lines = ["# The shipped policies under conditions their training never had", "",
             "The comparison's 32 cells per stance (protocol seed 20261215: the same directions, push times and robot "
             "seeds), with pushes of another duration or on another body, or robots outside the training's "
             "randomisation; `python training/unseen_conditions.py`. Per setting: 50 % impulse (N·s), IQM over 5 seeds "
             "[95 % CI]; gain over the law it rides on (pure RL: over the position law), the law meeting the same "
             "condition; robots lost with no push (of 160; the law's, of 32, beside it where it loses any); P(better than "
             "pure RL after its 2.4 M steps: equal steps for the residuals trained 2.4 M, twice theirs for those trained 1.2 M).", ""]
    for family, (title, _) in FAMILIES.items():
        conds = table[family]
        lines += [f"## {title[0].upper()}{title[1:]}", ""]
        for stance, settings in SETTINGS.items():
            # A 50 % impulse at a grid's top is censored: the success rate stays at 50 % or more up to it.
            tops = {cond: next(iter(by_stance[stance].values()))["top"] for cond, by_stance in conds.items()}
            top = tops[FAMILIES[family][1]]
            wider = [f"{cond}: {t:g} N·s, the grid continued at its spacing" for cond, t in tops.items() if t != top]
            lines += [f"### {compare.STANCES[stance][2]}", "",
                      f"(The protocol's largest impulse here is {top:g} N·s" + (f" ({'; '.join(wider)})" if wider else "")
                      + ": a seed or law whose success rate stays at 50 % or more up to its grid's top scores "
                      "the top, a bound from below, marked.)", "",
                      f"| controller | {family} | law (N·s) | 50 % impulse, IQM | gain over the law | lost with no push | P(> pure RL at 2.4 M) |",
                      "| --- | --- | --- | --- | --- | --- | --- |"]
            for ctrl in settings.values():
                for cond, by_stance in conds.items():
                    f = by_stance[stance][ctrl]
                    p = _ci(f["p_pure"], "p") if f["p_pure"] is not None else ""
                    capped = sum(x >= f["top"] for x in f["per_seed"])
                    law = f"{f['law']:.2f}" + (" (the top)" if f["law"] >= f["top"] else "")
                    iqm = _ci(f["iqm"], "iqm") + (f" ({capped} of {len(f['per_seed'])} seeds at the top)" if capped else "")
                    lost = str(f["lost"]) + (f" (law {f['law_lost']})" if f.get("law_lost") else "")
                    lines.append(f"| {compare.LABELS[ctrl]} | {cond} | {law} | {iqm} | "
                                 f"{_ci(f['gain'], 'gain', '{:+.0f}', 100)} % | {lost} | {p} |")
            lines.append("")
    return "\n".join(lines)


def plot(conds: dict[str, dict[str, dict[str, Any]]], title: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [6, 4]})
    names = list(conds)
    width = 0.8 / len(names)
    for ax, (stance, settings) in zip(axes, SETTINGS.items()):
        ctrls = list(settings.values())
        for k, cond in enumerate(names):
            g = [conds[cond][stance][c]["gain"] for c in ctrls]
            x = np.arange(len(ctrls)) + (k - (len(names) - 1) / 2) * width
            mid = np.array([d["gain"] for d in g]) * 100
            err = np.array([[d["gain"] - d["low"], d["high"] - d["gain"]] for d in g]).T * 100
            ax.bar(x, mid, width, yerr=err, capsize=2, label=cond)
        ax.axhline(0, color="k", lw=0.8)
        ax.set_xticks(np.arange(len(ctrls)))
        ax.set_xticklabels([compare.LABELS[c].replace(" PPO", "").replace(", position", "") for c in ctrls],
                           rotation=25, ha="right", fontsize=8)
        ax.set_title(compare.STANCES[stance][2])
        ax.set_ylabel("50 % impulse over the law (%), IQM, 95 % CI")
    axes[0].legend(fontsize=8, loc="lower left")
    fig.suptitle(f"Shipped policies, {title} (pure RL: over the position law)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--checkpoints", default=str(HERE / "checkpoints"), help="policy directories (default training/checkpoints)")
    p.add_argument("--report", action="store_true", help="only the report, from the conditions already run")
    p.add_argument("--condition", choices=tuple(CONDITIONS), action="append", help="only this condition (repeatable)")
    p.add_argument("--jobs", type=int, default=None, help="evaluations at once (default: one per core)")
    a = p.parse_args(argv)
    if a.jobs is not None and a.jobs < 1:
        p.error(f"--jobs must be at least 1, got {a.jobs}")
    if not a.report:
        for name in a.condition or CONDITIONS:
            if is_done(name):
                print(f"[unseen_conditions] {name}: done before, kept", flush=True)
                continue
            if (OUT / f"{name}.json").is_file():
                print(f"[unseen_conditions] {name}: run before on other protocols or keywords: again", flush=True)
            print(f"[unseen_conditions] {name}: every shipped setting and its law ...", flush=True)
            run_condition(name, Path(a.checkpoints), a.jobs)
    table = collect(Path(a.checkpoints))
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "unseen_conditions.md").write_text(markdown(table) + "\n")
    for family, (title, _) in FAMILIES.items():
        plot(table[family], title, OUT / f"{family}.png")
    done = sum(len(t) - 1 for t in table.values())
    print(f"[unseen_conditions] wrote {OUT / 'unseen_conditions.md'}, pushes.png and robots.png "
          f"({done} of {len(CONDITIONS)} conditions)")


if __name__ == "__main__":
    main()
