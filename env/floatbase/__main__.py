"""``python -m floatbase``: a short tour of the built-in NAO and a dynamics check.

``python -m floatbase balance [--quick] [--robustness] [--out DIR]`` runs the balance task instead (see
``floatbase.balance``).

Loads the NAO, prints its size, mass and centre of mass at the neutral pose, then checks the dynamics at
random states: ``aba(q, v, rnea(q, v, a)) = a``, ``M(q)`` symmetric positive definite,
``integrate(q, difference(q, q1)) = q1``, and, when Pinocchio (``pin``) is installed, the largest relative
difference of CRBA, RNEA, ABA, ``h``, COM and a sole Jacobian to Pinocchio's on the same URDF.
Exits with status 1 if a check fails.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

import floatbase as fb
from floatbase._cli import integer_at_least, number_in


def rel_err(a, b) -> float:
    """``max|a - b| / max(1, max|b|)``."""
    a, b = np.asarray(a), np.asarray(b)
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def random_state(m: fb.Model, rng: np.random.Generator, seed: int):
    q = m.random_configuration(seed=seed)
    v = rng.uniform(-1.0, 1.0, m.nv)
    a = rng.uniform(-1.0, 1.0, m.nv)
    return q, v, a


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "balance":
        from .balance import main as balance_main

        return balance_main(argv[1:])
    p = argparse.ArgumentParser(prog="python -m floatbase", description=__doc__.split("\n\n")[0],
                                epilog="Subcommand: 'python -m floatbase balance --help' (the balance task).")
    p.add_argument("--seed", type=integer_at_least(0), default=0, help="seed of the random states (default 0)")
    p.add_argument("--states", type=integer_at_least(1), default=20, help="number of random states checked (default 20)")
    args = p.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    tol = 1e-9
    failures: list[str] = []

    def check(label: str, value: float, limit: float = tol) -> None:
        ok = value <= limit
        print(f"  {label:<52s} {value:10.3e}  {'ok' if ok else 'FAIL'}")
        if not ok:
            failures.append(label)

    m = fb.Model.nao()
    print(f"floatbase {fb.__version__}: tour of the built-in NAO")
    print(f"  model '{m.name}': nq = {m.nq}, nv = {m.nv}, {len(m.joint_names)} joints "
          f"(incl. the free-flyer root), {len(m.frame_names)} frames")
    print(f"  total mass: {m.total_mass:.4f} kg")
    q0 = m.neutral()
    c = m.com(q0)
    print(f"  COM at the neutral pose: [{c[0]:+.5f}, {c[1]:+.5f}, {c[2]:+.5f}] m")
    for name in ("l_sole", "r_sole"):
        if name in m.frame_names:
            t = m.frame_placement(q0, name)[:3, 3]
            print(f"  {name} at the neutral pose: [{t[0]:+.5f}, {t[1]:+.5f}, {t[2]:+.5f}] m")
    h = m.nle(q0, np.zeros(m.nv))
    print(f"  vertical base force holding it still at neutral, h(q0, 0)[2]: {h[2]:.4f} N "
          f"(m |g| = {m.total_mass * np.linalg.norm(m.gravity):.4f} N)")

    print(f"\nDynamics laws at {args.states} random states (seed {args.seed}):")
    e_aba = e_sym = e_int = 0.0
    min_eig = np.inf
    states = [random_state(m, rng, args.seed * 100003 + k) for k in range(args.states)]
    for q, v, a in states:
        tau = m.rnea(q, v, a)
        e_aba = max(e_aba, rel_err(m.aba(q, v, tau), a))
        M = m.crba(q)
        e_sym = max(e_sym, rel_err(M, M.T))
        min_eig = min(min_eig, float(np.linalg.eigvalsh(M).min()))
        q1 = m.random_configuration(seed=int(rng.integers(1 << 62)))
        # Compared on the manifold: q and -q are the same base orientation.
        e_int = max(e_int, rel_err(m.difference(q1, m.integrate(q, m.difference(q, q1))), np.zeros(m.nv)))
    check("aba(q, v, rnea(q, v, a)) vs a", e_aba)
    check("M(q) vs M(q)^T", e_sym)
    print(f"  {'smallest eigenvalue of M(q)':<52s} {min_eig:10.3e}  {'ok' if min_eig > 0 else 'FAIL'}")
    if not min_eig > 0:
        failures.append("M positive definite")
    check("difference(q1, integrate(q, difference(q, q1)))", e_int, 1e-8)

    try:
        import pinocchio as pin
    except ImportError:
        print("\nPinocchio is not installed (pip install pin): skipping the comparison.")
    else:
        path = fb.nao_urdf_path()
        pm = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
        pd = pm.createData()
        fid = pm.getFrameId("l_sole") if pm.existFrame("l_sole") else pm.nframes - 1
        fname = pm.frames[fid].name
        print(f"\nAgainst Pinocchio {pin.__version__} on the same URDF (largest relative difference "
              f"max|a - b| / max(1, max|b|) over the states):")
        errs = dict.fromkeys(["crba", "rnea", "aba", "nle", "com", "com_jacobian",
                              f"frame_jacobian({fname}, local_world_aligned)"], 0.0)
        for q, v, a in states:
            M = pin.crba(pm, pd, q)
            M = np.triu(M) + np.triu(M, 1).T
            errs["crba"] = max(errs["crba"], rel_err(m.crba(q), M))
            tau = pin.rnea(pm, pd, q, v, a).copy()
            errs["rnea"] = max(errs["rnea"], rel_err(m.rnea(q, v, a), tau))
            errs["aba"] = max(errs["aba"], rel_err(m.aba(q, v, tau), pin.aba(pm, pd, q, v, tau)))
            errs["nle"] = max(errs["nle"], rel_err(m.nle(q, v), pin.nonLinearEffects(pm, pd, q, v)))
            errs["com"] = max(errs["com"], rel_err(m.com(q), pin.centerOfMass(pm, pd, q)))
            errs["com_jacobian"] = max(errs["com_jacobian"],
                                       rel_err(m.com_jacobian(q), pin.jacobianCenterOfMass(pm, pd, q)))
            k = f"frame_jacobian({fname}, local_world_aligned)"
            J = pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED)
            errs[k] = max(errs[k], rel_err(m.frame_jacobian(q, fname), J))
        for k, e in errs.items():
            check(k, e)

    print()
    if failures:
        print(f"FAILED: {', '.join(failures)}")
        return 1
    print("All checks passed.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
