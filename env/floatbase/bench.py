"""``python -m floatbase.bench``: floatbase's Python calls against Pinocchio's, side by side on the NAO.

Both libraries load the same URDF (the built-in NAO, Pinocchio with a free-flyer root) in one process and
are timed on the same random states with ``timeit``, best of several repeats, interleaved so that both
see the same machine load. Prints microseconds per call and the ratio floatbase / Pinocchio (below 1:
floatbase is faster). The cost measured is the whole Python call: argument conversion, the kernel and
building the numpy result.
"""

from __future__ import annotations

import argparse
import json
import sys
import timeit

import numpy as np

import floatbase as fb
from floatbase._cli import integer_at_least


def _cases(m: fb.Model, pin, pm, pd, frame: str):
    """(name, floatbase call, pinocchio call), each taking one state (q, v, a, tau)."""
    fid = pm.getFrameId(frame)
    LWA = pin.LOCAL_WORLD_ALIGNED
    return [
        ("rnea", lambda q, v, a, t: m.rnea(q, v, a), lambda q, v, a, t: pin.rnea(pm, pd, q, v, a)),
        ("nle", lambda q, v, a, t: m.nle(q, v), lambda q, v, a, t: pin.nonLinearEffects(pm, pd, q, v)),
        ("crba", lambda q, v, a, t: m.crba(q), lambda q, v, a, t: pin.crba(pm, pd, q)),
        ("aba", lambda q, v, a, t: m.aba(q, v, t), lambda q, v, a, t: pin.aba(pm, pd, q, v, t)),
        ("com", lambda q, v, a, t: m.com(q), lambda q, v, a, t: pin.centerOfMass(pm, pd, q)),
        ("com_jacobian", lambda q, v, a, t: m.com_jacobian(q),
         lambda q, v, a, t: pin.jacobianCenterOfMass(pm, pd, q)),
        (f"frame_jacobian({frame}, lwa)", lambda q, v, a, t: m.frame_jacobian(q, frame),
         lambda q, v, a, t: pin.computeFrameJacobian(pm, pd, q, fid, LWA)),
        (f"frame_jacobian({frame}, local)", lambda q, v, a, t: m.frame_jacobian(q, frame, "local"),
         lambda q, v, a, t: pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL)),
        (f"frame_jacobian_drift({frame}, lwa)", lambda q, v, a, t: m.frame_jacobian_drift(q, v, frame),
         lambda q, v, a, t: (pin.forwardKinematics(pm, pd, q, v, 0 * v),
                             pin.getFrameClassicalAcceleration(pm, pd, fid, LWA))),
        (f"frame_placement({frame})", lambda q, v, a, t: m.frame_placement(q, frame),
         lambda q, v, a, t: (pin.forwardKinematics(pm, pd, q), pin.updateFramePlacement(pm, pd, fid))),
        ("forward kinematics, all frames", lambda q, v, a, t: m.frame_placements(q),
         lambda q, v, a, t: pin.framesForwardKinematics(pm, pd, q)),
        ("integrate", lambda q, v, a, t: m.integrate(q, v, 0.01),
         lambda q, v, a, t: pin.integrate(pm, q, v * 0.01)),
        ("difference", lambda q, v, a, t: m.difference(q, q),
         lambda q, v, a, t: pin.difference(pm, q, q)),
    ]


def _time(fn, states, number: int, repeat: int) -> float:
    def run():
        for s in states:
            fn(*s)

    return min(timeit.repeat(run, number=number, repeat=repeat)) / (number * len(states)) * 1e6


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m floatbase.bench", description=__doc__.split("\n\n")[0])
    p.add_argument("--states", type=integer_at_least(1), default=64, help="random states cycled through (default 64)")
    p.add_argument("--number", type=integer_at_least(1), default=50, help="passes over the states per repeat (default 50)")
    p.add_argument("--repeat", type=integer_at_least(1), default=7, help="repeats; the best is kept (default 7)")
    p.add_argument("--frame", default="l_sole", help="frame for the frame kernels (default l_sole)")
    p.add_argument("--quick", action="store_true", help="a few iterations only (a smoke test)")
    p.add_argument("--json", metavar="PATH", help="also write the results as JSON to PATH")
    args = p.parse_args(argv)
    if args.quick:
        args.states, args.number, args.repeat = 4, 2, 2
    try:
        import pinocchio as pin
    except ImportError:
        print("Pinocchio is not installed (pip install pin); nothing to compare with.", file=sys.stderr)
        return 2

    m = fb.Model.nao()
    pm = pin.buildModelFromUrdf(fb.nao_urdf_path(), pin.JointModelFreeFlyer())
    pd = pm.createData()
    if (pm.nq, pm.nv) != (m.nq, m.nv):
        print(f"model mismatch: floatbase nq={m.nq} nv={m.nv}, pinocchio nq={pm.nq} nv={pm.nv}", file=sys.stderr)
        return 1
    rng = np.random.default_rng(0)
    states = []
    for k in range(args.states):
        q = m.random_configuration(seed=k)
        v, a = rng.uniform(-1, 1, m.nv), rng.uniform(-1, 1, m.nv)
        states.append((q, v, a, pin.rnea(pm, pd, q, v, a).copy()))

    print(f"floatbase {fb.__version__} vs Pinocchio {pin.__version__}, Python calls on the NAO "
          f"(nq={m.nq}, nv={m.nv}); µs per call, best of {args.repeat} x {args.number} x {args.states} states")
    print(f"{'kernel':<36s} {'floatbase':>10s} {'pinocchio':>10s} {'ratio':>7s}")
    rows = []
    for name, f_fb, f_pin in _cases(m, pin, pm, pd, args.frame):
        _time(f_fb, states, 1, 1), _time(f_pin, states, 1, 1)  # warm up
        best_fb = best_pin = np.inf
        for _ in range(args.repeat):  # interleaved
            best_fb = min(best_fb, _time(f_fb, states, args.number, 1))
            best_pin = min(best_pin, _time(f_pin, states, args.number, 1))
        ratio = best_fb / best_pin
        rows.append({"kernel": name, "floatbase_us": best_fb, "pinocchio_us": best_pin, "ratio": ratio})
        print(f"{name:<36s} {best_fb:10.3f} {best_pin:10.3f} {ratio:7.2f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"floatbase": fb.__version__, "pinocchio": pin.__version__, "results": rows}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
