"""floatbase: a floating-base humanoid simulator and whole-body controller written in Rust.

The dynamics follow Pinocchio's conventions, so results compare one to one:

* ``q = [x y z qx qy qz qw, joints]`` (base position and unit quaternion, then the joints in the URDF's
  depth-first order; a continuous joint takes two coordinates ``(cos, sin)``),
* ``v = [base linear, base angular (both in the base frame), joint rates]``,
* 6-D quantities ordered ``[linear; angular]``.

>>> import floatbase as fb
>>> m = fb.Model.nao()
>>> q = m.neutral()
>>> tau = m.rnea(q, 0 * q[:-1], 0 * q[:-1])   # gravity compensation at the neutral pose
>>> sim = fb.Sim(m, dt=0.001, friction=0.8)       # the NAO on the ground
>>> sim.reset()                                  # standing at rest
>>> sim.step(0 * sim.q[7:])                      # one 1 ms step with zero joint torques
"""

from __future__ import annotations

import hashlib
import os
import tempfile

from ._floatbase import (
    BalanceController,
    BalanceTask,
    CogIk,
    Model,
    OperationalSpace,
    Sim,
    SimState,
    SimulationDiverged,
    __version__,
    contact_drift,
    contact_jacobian,
    convex_hull,
    force_law,
    largest_survived_impulse,
    nao_urdf,
    polygon_margin,
    project_consistent,
    push_survives,
    qr_law,
    run_balance_task,
)

__all__ = [
    "Model", "Sim", "SimState", "SimulationDiverged", "nao_urdf", "nao_urdf_path", "__version__",
    # controllers and tasks (issue 4)
    "OperationalSpace", "qr_law", "force_law", "project_consistent", "contact_jacobian", "contact_drift",
    "CogIk", "BalanceController", "BalanceTask", "run_balance_task", "push_survives",
    "largest_survived_impulse",
    # the support polygon's geometry (the core's)
    "convex_hull", "polygon_margin",
]


def nao_urdf_path() -> str:
    """Path of a file holding the built-in NAO URDF (``nao_urdf()``), e.g. to load it in Pinocchio.

    The file is written once per content into the temporary directory and reused afterwards.
    """
    text = nao_urdf()
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    folder = os.path.join(tempfile.gettempdir(), f"floatbase-{digest}")
    path = os.path.join(folder, "nao_floatbase.urdf")
    if not os.path.isfile(path):
        os.makedirs(folder, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, suffix=".urdf.tmp")
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    return path


# Gymnasium environments (issue 5): `floatbase/NaoBalance-v3`, `floatbase/NaoOneLeg-v4` and the live older
# versions are registered on import when gymnasium is installed (`floatbase.envs`).
def _register_envs() -> None:
    import importlib.util

    if importlib.util.find_spec("gymnasium") is not None:
        from .envs import register_envs

        register_envs()


_register_envs()
