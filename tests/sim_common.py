"""Helpers shared by the simulator tests (tests/test_sim_*.py): simple bodies, a joint PD, slope set-ups.

Independent truth comes from outside floatbase's simulator: Pinocchio (momentum, energy), the model's
own kinematics (validated against Pinocchio in test_dynamics_vs_pinocchio.py), closed-form mechanics
(Coulomb on an incline, impulse–momentum) and the figures of the issue.
"""

from __future__ import annotations

import math

import numpy as np

import floatbase as fb

G = 9.81


def box_urdf(size=(0.2, 0.2, 0.1), mass=1.0) -> str:
    """One link with a box collision shape and the box's own inertia (a floating body)."""
    x, y, z = size
    ixx, iyy, izz = (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12, mass * (x * x + y * y) / 12)
    return f"""<robot name="box"><link name="box">
  <inertial><mass value="{mass}"/><inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>
  <collision><geometry><box size="{x} {y} {z}"/></geometry></collision>
</link></robot>"""


def quat_about(axis: str, angle: float) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of a rotation by `angle` about world axis 'x', 'y' or 'z'."""
    q = np.zeros(4)
    q["xyz".index(axis)] = math.sin(angle / 2)
    q[3] = math.cos(angle / 2)
    return q


def quat_mul(a, b) -> np.ndarray:
    """Hamilton product of quaternions in (x, y, z, w) order."""
    x1, y1, z1, w1 = a
    x2, y2, z2, w2 = b
    return np.array([
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
    ])


class PD:
    """The plain joint PD of the issue: tau = kp (q* - q) - kd v on the actuated joints."""

    def __init__(self, sim: fb.Sim, target_q: np.ndarray, kp: float = 20.0, kd: float = 0.3):
        self.iq = np.asarray(sim.actuated_q_indices)
        self.iv = np.asarray(sim.actuated_v_indices)
        self.target = np.asarray(target_q)[self.iq].copy()
        self.kp, self.kd = kp, kd

    def __call__(self, sim: fb.Sim) -> np.ndarray:
        return self.kp * (self.target - sim.q[self.iq]) - self.kd * sim.v[self.iv]


def downhill(sim: fb.Sim) -> np.ndarray:
    """Unit vector along the ground plane pointing down the slope (gravity's in-plane direction)."""
    n, g = sim.ground_normal, sim.gravity
    gt = g - g.dot(n) * n
    return gt / np.linalg.norm(gt)


def box_on_slope(model: fb.Model, theta: float, mu: float) -> fb.Sim:
    """The box resting flat on a plane tilted by `theta` about world x, at rest."""
    sim = fb.Sim(model, friction=mu, ground_tilt=theta)
    q = model.neutral()
    q[3:7] = quat_about("x", theta)  # the box's z axis along the plane normal
    sim.reset(q=sim.on_ground(q))
    return sim


def nao_on_slope(model: fb.Model, theta: float, mu: float) -> tuple[fb.Sim, PD]:
    """The NAO facing up a slope of `theta` (the plane tilted about world x, the robot yawed by 90 deg so
    it looks along +y), body upright, ankles pitched so that both soles lie flat on the plane; a PD holds
    that posture. Both feet carry the same load, so sliding is decided by the friction, not by one
    lightly loaded foot."""
    sim = fb.Sim(model, friction=mu, ground_tilt=theta)
    sim.reset()
    stand = sim.q.copy()
    n = sim.ground_normal
    best = None
    for sign in (1.0, -1.0):
        q = stand.copy()
        q[3:7] = quat_about("z", math.pi / 2)
        for j in ("LAnklePitch", "RAnklePitch"):
            q[model.joint_names.index(j) + 6] += sign * theta  # q index: 7 + (joint index - 1)
        err = 1.0 - model.frame_placement(q, "l_sole")[:3, 2] @ n
        if best is None or err < best[0]:
            best = (err, q)
    assert best[0] < 1e-9, "the soles could not be laid flat on the slope"
    q = sim.on_ground(best[1])
    sim.reset(q=q)
    return sim, PD(sim, q)


def max_penetration(sim: fb.Sim) -> float:
    """The deepest penetration among the last step's contacts (0 when none penetrates)."""
    _, _, d = sim.contact_arrays()
    return float(max(0.0, -d.min())) if len(d) else 0.0
