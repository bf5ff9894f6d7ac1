"""The shipped policies under pushes unlike the training's: shorter, longer, or on another body.

Every shipped setting trained with random 0.1 s pushes on the torso, and the comparison pushes the same
way. Here the comparison's own cells (the same robots, directions and push times, protocol seed
20261215) meet pushes of another shape: 0.05 s (sharper, twice the force for the same impulse), 0.3 s
(longer, a third of it), or 0.1 s on the head instead of the torso (higher up, it pitches the body more).
Each policy and each law meets the same pushes (`compare.evaluate`, `--push-duration`, `--push-body`).
Per condition and setting: the 50 % impulse's IQM over the five seeds with its 95 % stratified-bootstrap
interval, the gain over the law it rides on (pure RL: over the position law, as in the comparison), the
robots lost with no push, and the probability of improvement over pure RL (after its 2.4 M steps).

    python training/push_shapes.py            # the conditions not yet run (resumable), then the report
    python training/push_shapes.py --report   # only the report, from the JSON already written

Writes `training/results/push_shapes/<condition>.json` (as `compare.py --evaluate ... --json`), and
`push_shapes.md` and `push_shapes.png` beside them; the reference column (0.1 s on the torso) is the
committed comparison's `training/results/comparison.json`.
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

OUT = HERE / "results" / "push_shapes"
#: condition -> (label, `compare.evaluate` keywords); the reference, 0.1 s on the torso, is the comparison's.
CONDITIONS = {
    "duration_0.05s": ("0.05 s on the torso", {"push_duration": 0.05}),
    # 0.3 s pushes are soft enough that on one foot most seeds and laws survive the grid's top (3 N·s):
    # the grid is continued at its spacing to 5 N·s (two feet: its own top), so nothing is censored.
    "duration_0.3s": ("0.3 s on the torso", {"push_duration": 0.3, "impulse_top": 5.0}),
    "head": ("0.1 s on the head", {"push_body": "Head"}),
}
REFERENCE = "0.1 s on the torso (trained; the comparison)"
#: per stance, setting (checkpoint directory) -> the comparison's controller, from the comparison's suites
SETTINGS = {stance: {pattern.format(prefix): ctrl for suite in compare.SUITES.values() if stance in suite["stances"]
                     for ctrl, pattern in suite["learned"].items()}
            for stance, (_, prefix, _) in compare.STANCES.items()}
PURE_RL = compare.SUITES["position"]["pure"]
POSITION_LAW_OF = "residual_target"  # pure RL's gain is over the position law, the target residual's


def run_condition(name: str, checkpoints: Path, jobs: int | None) -> None:
    """Every shipped setting through the protocol under condition `name`, written to `OUT/<name>.json`."""
    _, kwargs = CONDITIONS[name]
    dirs = [checkpoints / s for stance in SETTINGS.values() for s in stance]
    start = time.time()
    rows = compare.evaluate(dirs, jobs=jobs, **kwargs)
    record = compare.evaluation_record(rows, **kwargs, condition=name, wall_s=round(time.time() - start, 1))
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / f"{name}.json").write_text(json.dumps(record, indent=1) + "\n")


def protocols_of(name: str) -> dict[str, dict[str, Any]]:
    """The protocols (as recorded) condition `name` runs on."""
    return compare.evaluation_record([], **CONDITIONS[name][1])["evaluate"]["protocols"]


def is_done(name: str) -> bool:
    """Condition `name` has its JSON, run on the protocols it asks for now (else it is run again)."""
    path = OUT / f"{name}.json"
    return path.is_file() and json.loads(path.read_text())["evaluate"]["protocols"] == protocols_of(name)


def figures(per_seed: list[float], lost: list[int] | int, law: float, pure: list[float] | None,
            top: float) -> dict[str, Any]:
    """One setting under one condition: IQM, gain over `law`, lost with no push, P over pure RL; `top`:
    the largest impulse of its protocol (a 50 % impulse there is a bound from below)."""
    out = {"per_seed": per_seed, "iqm": stats.iqm(per_seed, seed=0), "gain": stats.ratio_iqm(per_seed, law, seed=0),
           "lost": int(np.sum(lost)), "law": law, "top": top}
    out["p_pure"] = stats.probability_of_improvement(per_seed, pure, seed=0) if pure is not None else None
    return out


def collect(checkpoints: Path) -> dict[str, dict[str, dict[str, Any]]]:
    """condition -> stance -> controller -> figures, for the reference and every condition run."""
    comparison = json.loads((HERE / "results" / "comparison.json").read_text())
    report = comparison["results"]
    table: dict[str, dict[str, dict[str, Any]]] = {}
    ref: dict[str, dict[str, Any]] = {}
    for stance, settings in SETTINGS.items():
        res = report[stance]
        top = max(comparison["protocol"][stance]["impulses"])
        ref[stance] = {}
        for ctrl in settings.values():
            law = res[compare.SUITES[res[ctrl]["suite"]]["analytic"][0]]  # (pure RL's: the position law)
            pure = res[PURE_RL]["impulse_50_per_seed"] if ctrl != PURE_RL else None
            ref[stance][ctrl] = figures(res[ctrl]["impulse_50_per_seed"], res[ctrl]["no_push_lost"],
                                        law["impulse_50_per_seed"][0], pure, top)
            # The comparison's own IQM and gain, intervals and all (its bootstrap seeds are its own); only
            # P over pure RL is this table's (against pure RL after 2.4 M steps, not at equal steps).
            ref[stance][ctrl].update(iqm=res[ctrl]["impulse_50"], gain=res[ctrl]["gain"])
    table[REFERENCE] = ref
    for name, (label, _) in CONDITIONS.items():
        if not is_done(name):
            continue
        record = json.loads((OUT / f"{name}.json").read_text())
        rows = {Path(r["directory"]).name: r for r in record["rows"]}
        table[label] = {}
        for stance, settings in SETTINGS.items():
            pure_row = rows[next(s for s, c in settings.items() if c == PURE_RL)]
            target_row = rows[next(s for s, c in settings.items() if c == POSITION_LAW_OF)]
            table[label][stance] = {}
            for setting, ctrl in settings.items():
                r = rows[setting]
                law = target_row["law_impulse_50"] if ctrl == PURE_RL else r["law_impulse_50"]
                pure = pure_row["impulse_50_per_seed"] if ctrl != PURE_RL else None
                top = max(record["evaluate"]["protocols"][stance]["impulses"])
                table[label][stance][ctrl] = figures(r["impulse_50_per_seed"], r["no_push_lost"], law, pure, top)
    return table


def _ci(d: dict[str, float], key: str, fmt: str = "{:.2f}", scale: float = 1.0) -> str:
    return f"{fmt.format(d[key] * scale)} [{fmt.format(d['low'] * scale)}, {fmt.format(d['high'] * scale)}]"


def markdown(table: dict[str, dict[str, dict[str, Any]]]) -> str:
    lines = ["# The shipped policies under pushes unlike the training's", "",
             "The comparison's 32 cells per stance (protocol seed 20261215: the same robots, directions and push "
             "times), pushes of another duration or on another body; `python training/push_shapes.py`. Per "
             "setting: 50 % impulse (N·s), IQM over 5 seeds [95 % CI]; gain over the law it rides on (pure RL: "
             "over the position law); robots lost with no push (of 160); P(better than pure RL after its 2.4 M steps: equal steps for the residuals trained 2.4 M, twice theirs for those trained 1.2 M).", ""]
    for stance, settings in SETTINGS.items():
        # A 50 % impulse at a grid's top is censored: the success rate stays at 50 % or more up to it.
        tops = {cond: next(iter(by_stance[stance].values()))["top"] for cond, by_stance in table.items()}
        top = tops[REFERENCE]
        wider = [f"{cond}: {t:g} N·s, the grid continued at its spacing" for cond, t in tops.items() if t != top]
        lines += [f"## {compare.STANCES[stance][2]}", "",
                  f"(The protocol's largest impulse here is {top:g} N·s" + (f" ({'; '.join(wider)})" if wider else "")
                  + ": a seed or law whose success rate stays at 50 % or more up to its grid's top scores "
                  "the top, a bound from below, marked.)", "",
                  "| controller | pushes | law (N·s) | 50 % impulse, IQM | gain over the law | lost with no push | P(> pure RL at 2.4 M) |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for ctrl in settings.values():
            for cond, by_stance in table.items():
                f = by_stance[stance][ctrl]
                p = _ci(f["p_pure"], "p") if f["p_pure"] is not None else ""
                capped = sum(x >= f["top"] for x in f["per_seed"])
                law = f"{f['law']:.2f}" + (" (the top)" if f["law"] >= f["top"] else "")
                iqm = _ci(f["iqm"], "iqm") + (f" ({capped} of {len(f['per_seed'])} seeds at the top)" if capped else "")
                lines.append(f"| {compare.LABELS[ctrl]} | {cond} | {law} | {iqm} | "
                             f"{_ci(f['gain'], 'gain', '{:+.0f}', 100)} % | {f['lost']} | {p} |")
        lines.append("")
    return "\n".join(lines)


def plot(table: dict[str, dict[str, dict[str, Any]]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), gridspec_kw={"width_ratios": [6, 4]})
    conds = list(table)
    width = 0.8 / len(conds)
    for ax, (stance, settings) in zip(axes, SETTINGS.items()):
        ctrls = list(settings.values())
        for k, cond in enumerate(conds):
            g = [table[cond][stance][c]["gain"] for c in ctrls]
            x = np.arange(len(ctrls)) + (k - (len(conds) - 1) / 2) * width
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
    fig.suptitle("Shipped policies, pushes unlike the training's (pure RL: over the position law)")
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
                print(f"[push_shapes] {name}: done before, kept", flush=True)
                continue
            if (OUT / f"{name}.json").is_file():
                print(f"[push_shapes] {name}: run before on other protocols (its impulse grid or pushes changed): again", flush=True)
            print(f"[push_shapes] {name}: every shipped setting and its law ...", flush=True)
            run_condition(name, Path(a.checkpoints), a.jobs)
    table = collect(Path(a.checkpoints))
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "push_shapes.md").write_text(markdown(table) + "\n")
    plot(table, OUT / "push_shapes.png")
    print(f"[push_shapes] wrote {OUT / 'push_shapes.md'} and push_shapes.png ({len(table) - 1} of {len(CONDITIONS)} conditions)")


if __name__ == "__main__":
    main()
