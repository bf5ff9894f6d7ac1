"""Shared fixtures: the robots compared with Pinocchio and random states drawn with a fixed seed.

Every robot is loaded from the SAME URDF file into floatbase and into Pinocchio, both with a free-flyer
root. Random states are sampled in numpy from Pinocchio's joint layout (so the sampling does not depend on
floatbase's own code): base position in [-1, 1]^3, a uniform unit quaternion (a normalised Gaussian
4-vector), revolute and prismatic joints uniform within their limits for half of the states and in
[-pi, pi] (prismatic [-1, 1]) ignoring the limits for the other half, continuous joints at a uniform angle
written (cos, sin); v and a uniform in [-2, 2]; tau = RNEA(q, v, a') for another random a'.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from importlib import metadata

import numpy as np
import pytest

import floatbase as fb

import pinocchio as pin  # a test dependency: missing it is an error, not a skip

N_STATES = int(os.environ.get("FLOATBASE_TEST_STATES", "100"))
SEED = 20240613

#: A synthetic URDF exercising what the example robots do not: continuous and prismatic joints,
#: non-axis-aligned joint axes, rotated joint origins and inertial frames, chains of fixed joints
#: (merged into their parent body, kept as frames) and a massless link.
MIXED_URDF = """<?xml version="1.0"?>
<robot name="mixed">
  <link name="base">
    <inertial><origin xyz="0.01 -0.02 0.03" rpy="0.1 0.2 0.3"/><mass value="3.0"/>
      <inertia ixx="0.05" ixy="0.001" ixz="-0.002" iyy="0.06" iyz="0.003" izz="0.07"/></inertial>
  </link>
  <link name="a1"><inertial><origin xyz="0.1 0 0" rpy="0 0.5 0"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial></link>
  <link name="a2"><inertial><origin xyz="0 0.1 0.05"/><mass value="0.7"/>
      <inertia ixx="0.004" ixy="0.0005" ixz="0" iyy="0.005" iyz="0" izz="0.006"/></inertial></link>
  <link name="a3"><inertial><origin xyz="0.02 0.0 -0.1" rpy="0.3 -0.2 0.1"/><mass value="0.4"/>
      <inertia ixx="0.002" ixy="0" ixz="0.0001" iyy="0.003" iyz="0" izz="0.001"/></inertial></link>
  <link name="a3_tool"><inertial><origin xyz="0 0 -0.03"/><mass value="0.2"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0002"/></inertial></link>
  <link name="a3_tip"/>
  <link name="b1"><inertial><origin xyz="0 0 -0.2"/><mass value="1.5"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.005"/></inertial></link>
  <link name="b2"><inertial><origin xyz="0.05 0.05 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.003"/></inertial></link>
  <link name="c1"><inertial><origin xyz="0 0 0.1"/><mass value="0.8"/>
      <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.002"/></inertial></link>
  <joint name="j_a1" type="revolute"><parent link="base"/><child link="a1"/>
    <origin xyz="0.2 0.1 0" rpy="0.2 -0.1 0.4"/><axis xyz="0.3 0.5 -0.8"/>
    <limit lower="-1.5" upper="2.0" effort="20" velocity="5"/></joint>
  <joint name="j_a2" type="continuous"><parent link="a1"/><child link="a2"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/><limit effort="10" velocity="8"/></joint>
  <joint name="j_a3" type="prismatic"><parent link="a2"/><child link="a3"/>
    <origin xyz="0 0.2 0" rpy="0 0 1.0"/><axis xyz="1 1 0"/>
    <limit lower="-0.1" upper="0.3" effort="50" velocity="1"/></joint>
  <joint name="j_a3_tool" type="fixed"><parent link="a3"/><child link="a3_tool"/>
    <origin xyz="0 0 -0.15" rpy="0.5 0 0"/></joint>
  <joint name="j_a3_tip" type="fixed"><parent link="a3_tool"/><child link="a3_tip"/>
    <origin xyz="0 0.01 -0.05" rpy="0 0 -0.7"/></joint>
  <joint name="j_b1" type="revolute"><parent link="base"/><child link="b1"/>
    <origin xyz="-0.2 0 -0.1"/><axis xyz="1 0 0"/>
    <limit lower="-2" upper="2" effort="30" velocity="6"/></joint>
  <joint name="j_b2" type="continuous"><parent link="b1"/><child link="b2"/>
    <origin xyz="0 0 -0.4" rpy="1.2 0 0"/><axis xyz="0 0.6 0.8"/><limit effort="5" velocity="9"/></joint>
  <joint name="j_c1" type="prismatic"><parent link="base"/><child link="c1"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/><limit lower="-0.05" upper="0.05" effort="100" velocity="0.5"/></joint>
</robot>
"""


def erd_path(rel: str) -> str:
    """Path of a file of the example-robot-data package (e.g. ``talos_data/robots/talos_reduced.urdf``)."""
    try:
        import example_robot_data  # older, non-cmeel wheels

        return example_robot_data.getModelPath(rel) + "/" + rel  # pragma: no cover
    except (ImportError, AttributeError):
        pass
    dist = metadata.distribution("example-robot-data")
    for f in dist.files or []:
        if str(f).replace("\\", "/").endswith("robots/" + rel):
            return str(dist.locate_file(f))
    raise FileNotFoundError(f"{rel} is not in the example-robot-data package")


@dataclass
class Robot:
    """One robot in both libraries, with random states."""

    name: str
    path: str
    fb: fb.Model
    pm: object
    pd: object
    states: list = field(default_factory=list)

    def frame_names(self) -> list[str]:
        """Frame names present in both models and unique in each (so a name means the same frame)."""
        pin_names = [f.name for f in self.pm.frames]
        ours = self.fb.frame_names
        return [n for n in pin_names if pin_names.count(n) == 1 and ours.count(n) == 1]

    def sample_frames(self, k: int, prefer=("l_sole", "r_sole")) -> list[str]:
        """A fixed selection of `k` common frames plus the preferred ones that exist."""
        names = [n for n in self.frame_names() if n != "universe"]
        chosen = [n for n in prefer if n in names]
        rng = np.random.default_rng(SEED + 1)
        rest = [n for n in names if n not in chosen]
        chosen += [rest[i] for i in sorted(rng.choice(len(rest), size=min(k, len(rest)), replace=False))]
        return chosen


def random_q(pm, rng: np.random.Generator, within_limits: bool) -> np.ndarray:
    q = np.zeros(pm.nq)
    for j in pm.joints[1:]:
        iq, kind = j.idx_q, j.shortname()  # JointModelFreeFlyer, RX/RY/RZ/RevoluteUnaligned,
        # RUBX/RUBY/RUBZ/RevoluteUnboundedUnaligned (continuous, nq = 2), PX/PY/PZ/PrismaticUnaligned
        if j.nq == 7:
            q[iq : iq + 3] = rng.uniform(-1, 1, 3)
            quat = rng.normal(size=4)
            q[iq + 3 : iq + 7] = quat / np.linalg.norm(quat)
        elif j.nq == 2:
            t = rng.uniform(-math.pi, math.pi)
            q[iq : iq + 2] = (math.cos(t), math.sin(t))
        else:
            span = 1.0 if kind.startswith("JointModelP") else math.pi
            lo, hi = pm.lowerPositionLimit[iq], pm.upperPositionLimit[iq]
            if within_limits and np.isfinite(lo) and np.isfinite(hi) and lo <= hi:
                q[iq] = rng.uniform(lo, hi)
            else:
                q[iq] = rng.uniform(-span, span)
    return q


def make_states(pm, pd, n: int, seed: int) -> list:
    rng = np.random.default_rng(seed)
    out = []
    for k in range(n):
        q = random_q(pm, rng, within_limits=k % 2 == 0)
        v = rng.uniform(-2, 2, pm.nv)
        a = rng.uniform(-2, 2, pm.nv)
        tau = pin.rnea(pm, pd, q, v, rng.uniform(-2, 2, pm.nv)).copy()
        out.append((q, v, a, tau))
    return out


def _write_mixed(tmp_dir) -> str:
    path = os.path.join(tmp_dir, "mixed.urdf")
    with open(path, "w") as f:
        f.write(MIXED_URDF)
    return path


ROBOTS = {
    "nao": lambda tmp: fb.nao_urdf_path(),
    "talos_reduced": lambda tmp: erd_path("talos_data/robots/talos_reduced.urdf"),
    "solo12": lambda tmp: erd_path("solo_description/robots/solo12.urdf"),
    "go1": lambda tmp: erd_path("go1_description/urdf/go1.urdf"),
    "mixed": _write_mixed,
}


@pytest.fixture(scope="session", params=list(ROBOTS))
def robot(request, tmp_path_factory) -> Robot:
    """Each robot in floatbase and Pinocchio (free-flyer root) from the same URDF, with random states."""
    name = request.param
    path = ROBOTS[name](str(tmp_path_factory.mktemp(name)))
    model = fb.Model.nao() if name == "nao" else fb.Model.from_urdf(path, floating_base=True)
    pm = pin.buildModelFromUrdf(path, pin.JointModelFreeFlyer())
    pd = pm.createData()
    r = Robot(name, path, model, pm, pd)
    r.states = make_states(pm, pd, N_STATES, SEED + sum(map(ord, name)))
    return r


@pytest.fixture
def nao() -> fb.Model:
    return fb.Model.nao()
