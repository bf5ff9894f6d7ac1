"""What each part of the envs' model error costs the analytic law: the comparison's push protocol run with
the law alone, with all of the default domain randomisation and sensor noise (the comparison's setting),
with each part of it switched off in turn, and with all of it off (the nominal robot, exact sensors).

    python training/model_error.py                      # both stances, the torque drives' law
    python training/model_error.py --stance single --suite position
    python training/model_error.py --json out.json      # the rows also as JSON

The parts: the link masses (±10 %) and COMs (±5 mm), the ground's friction (0.6–1.0; off: the simulator's
0.8), the motor strength (0.9–1.1), the torque command's latency (0–2 ms), and the sensors' noise (gyro,
accelerometer, encoders, FSRs). The protocol is the comparison's (its 32 cells: robots, directions and push
times; `compare.protocols`), so the first row is the comparison's own law row.

Measured (session 22, docs/training.md): none of it costs the law more than 3 %. The torque law's 50 %
impulse is 2.74 N·s with all of it and 2.76 with none on two feet, 1.62 and 1.67 on one foot; no part alone
moves it by more than 0.03 N·s, and no robot is lost with no push in any row. So a residual policy's gain
here is not the law's model error made good.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import compare  # noqa: E402
from policies import AnalyticPolicy  # noqa: E402

NOISE = {"gyro_noise": 0.0, "accelerometer_noise": 0.0, "encoder_noise": 0.0, "encoder_velocity_noise": 0.0,
         "fsr_noise": 0.0}
#: Each row: its label and the env keywords that switch that part of the model error off.
_EACH: dict[str, dict[str, Any]] = {
    "masses and COMs exact": {"mass_randomization": 0.0, "com_randomization": 0.0},
    "friction 0.8": {"friction": (0.8, 0.8)},
    "motor strength 1": {"motor_strength": (1.0, 1.0)},
    "no latency": {"latency": 0},
    "sensors exact": NOISE,
}
PARTS: dict[str, dict[str, Any]] = {
    "all (the comparison's)": {},
    **_EACH,
    "none (nominal robot, exact sensors)": {k: v for off in _EACH.values() for k, v in off.items()},
}


def rows(stance: str, suite: str = "torque", quick: bool = False) -> list[dict[str, Any]]:
    """The law of `suite` in `stance` on the comparison's protocol, once per row of `PARTS`: its 50 %
    impulse with the 95 % interval over the protocol's cells, and the episodes lost with no push."""
    if stance not in compare.SUITES[suite]["stances"]:
        raise ValueError(f"the {suite} suite has no law in stance {stance!r}")
    protocol = compare.protocols(quick)[stance]
    eid = compare.env_id(stance, suite)
    law = compare.SUITES[suite]["analytic"][1]
    si = list(compare.STANCES).index(stance)
    out = []
    for label, off in PARTS.items():
        policy = AnalyticPolicy(eid, {**law, **off})
        survived, returns, effort, failure = compare.run_protocol(policy, eid, protocol, num_threads=1)
        a = compare.analyse([{"survived": survived, "returns": returns, "effort": effort, "failure": failure}],
                            protocol, seed=si)
        row = {"stance": stance, "suite": suite, "env_id": eid, "model_error": label, "switched_off": off,
               "impulse_50": a["impulse_50_per_seed"][0], "impulse_50_ci": a["impulse_50_episodes"],
               "no_push_lost": a["no_push_lost"], "no_push_lost_by_failure": a["no_push_lost_by_failure"],
               "cells": protocol.cells}
        print(f"[model_error] {compare.STANCES[stance][2]:>16s}  {label:<38s} 50 % impulse "
              f"{row['impulse_50']:.2f} N·s [{a['impulse_50_episodes']['low']:.2f}, {a['impulse_50_episodes']['high']:.2f}]"
              f"  lost with no push {row['no_push_lost']} of {protocol.cells}", flush=True)
        out.append(row)
    return out


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--stance", choices=tuple(compare.STANCES), action="append", help="only this stance (repeatable)")
    p.add_argument("--suite", choices=("torque", "position"), default="torque", help="whose law (default torque)")
    p.add_argument("--quick", action="store_true", help="the comparison's coarse protocol")
    p.add_argument("--json", default=None, metavar="PATH", help="also write the rows to PATH as JSON")
    a = p.parse_args(argv)
    out = [r for stance in (a.stance or compare.STANCES) for r in rows(stance, a.suite, a.quick)]
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
