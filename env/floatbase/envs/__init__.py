"""Gymnasium environments of the NAO (issue 5), registered when ``floatbase`` is imported:

- ``floatbase/NaoBalance-v3``: standing on both feet while random pushes hit the torso;
- ``floatbase/NaoOneLeg-v4``: the balance task's sequence (COG shift, lift, one-foot balance), with
  smaller random pushes; the lifted sole must be off the ground from half-way through the lift, and the
  lift raises it ≈ 6 cm, rolled clear of the stance leg;
- ``floatbase/NaoOneLeg-v3``: the same with the lecture's low lift (≈ 1.5 cm: ``lift_knee=0.7,
  lift_roll=0``), kept for the checkpoints trained on it;
- ``floatbase/NaoOneLeg-v2``: the same with the lifted sole checked from the one-foot balance on only
  (``lift_clear_after=1``) and, with ``stepping=True``, no recentre at rest after a step
  (``step_recentre=False``), kept for the checkpoints trained on it;
- ``floatbase/NaoBalance-v2``: ``NaoBalance-v3``, but with ``stepping=True`` the law stays anchored where it
  touched down (``step_recentre=False``) and the observed COG target stays the episode's first after a
  step (``observe_step_target=False``), kept for the checkpoints trained on it;
- ``floatbase/NaoBalance-v1``, ``floatbase/NaoOneLeg-v1``: ``NaoBalance-v2`` and ``NaoOneLeg-v2`` on the
  previous robot, whose two hip yaw-pitch joints are independent (26 actuators; the v2 NAO has one motor
  for both, 25).

>>> import gymnasium as gym, floatbase
>>> env = gym.make("floatbase/NaoBalance-v3", residual="cog")
>>> venv = gym.make_vec("floatbase/NaoBalance-v3", num_envs=8, vectorization_mode="vector_entry_point")

:class:`NaoEnv` is the single environment, :class:`NaoVectorEnv` the native vector environment (Rust,
thread pool) and ``SB3VecEnv`` (imported on first use: it needs ``stable-baselines3``) an adapter of it
to Stable-Baselines3.
"""

from __future__ import annotations

from .nao import NaoEnv
from .retired import RETIRED
from .vector import NaoVectorEnv

ENV_IDS = ("floatbase/NaoBalance-v3", "floatbase/NaoOneLeg-v4")
# Earlier versions whose results the current code reproduces, kept live (CHANGELOG.md), each with the
# keywords that make it: with `stepping=True`, -v2 neither recentres the law at rest after a step nor
# observes the COG target a step moved to (NaoBalance-v2 without stepping is -v3: the shipped two-feet
# checkpoints but the stepping ones were trained on it); NaoOneLeg-v2 checks the lifted sole from the
# one-foot balance on only; -v1 is -v2 with the two hip yaw-pitch joints independent (26 actuators);
# NaoOneLeg-v3 and before lift the foot as the lecture's task does, ≈ 1.5 cm and not rolled away.
_V2_STEPPING = {"step_recentre": False}
_V3_LIFT = {"lift_knee": 0.7, "lift_roll": 0.0, "arm_abduction": 0.9}
_LEGACY_KWARGS = {"floatbase/NaoBalance-v1": {"shared_hip_yaw_pitch": False, "observe_step_target": False, **_V2_STEPPING},
                  "floatbase/NaoBalance-v2": {"observe_step_target": False, **_V2_STEPPING},
                  "floatbase/NaoOneLeg-v1": {"shared_hip_yaw_pitch": False, "lift_clear_after": 1.0, **_V2_STEPPING, **_V3_LIFT},
                  "floatbase/NaoOneLeg-v2": {"lift_clear_after": 1.0, **_V2_STEPPING, **_V3_LIFT},
                  "floatbase/NaoOneLeg-v3": _V3_LIFT}
LEGACY_IDS = tuple(_LEGACY_KWARGS)

__all__ = ["NaoEnv", "NaoVectorEnv", "SB3VecEnv", "ENV_IDS", "LEGACY_IDS", "RETIRED", "register_envs"]


def _entry_points(task: str, kind: str):
    """The single and vector entry points of the ids of `task`: the id names the task, so
    `gym.make("floatbase/NaoBalance-v3", task="one_leg")` is a TypeError rather than the one-leg task
    under the balance id."""

    def refuse_task(kwargs: dict) -> None:
        if "task" in kwargs:
            raise TypeError(f"{kind}() got an unexpected keyword argument 'task' (the environment id names its "
                            "task; NaoEnv(task=...) and NaoVectorEnv(task=...) take one)")

    def single(**kwargs) -> NaoEnv:
        refuse_task(kwargs)
        return NaoEnv(task=task, **kwargs)

    def vector(num_envs: int = 1, **kwargs) -> NaoVectorEnv:
        refuse_task(kwargs)
        return NaoVectorEnv(num_envs, task=task, **kwargs)

    return single, vector


balance_env, balance_vector_env = _entry_points("balance", "NaoBalance")
one_leg_env, one_leg_vector_env = _entry_points("one_leg", "NaoOneLeg")


def register_envs() -> None:
    """Registers the environments with Gymnasium (idempotent)."""
    import gymnasium as gym

    for env_id in ENV_IDS + LEGACY_IDS:
        if env_id not in gym.registry:
            task = "one_leg" if "/NaoOneLeg-" in env_id else "balance"
            extra = _LEGACY_KWARGS.get(env_id, {})  # (every registered id names its task: no `task` keyword)
            # No `max_episode_steps` here: the core truncates episodes itself (`max_episode_steps`
            # keyword), so Gymnasium adds no TimeLimit (which would count the same limit twice).
            # No passive env checker by default (`gym.make(..., disable_env_checker=False)` adds it): in
            # gymnasium 1.4 a rejected first reset (a bad seed or option) leaves its wrapper marked as
            # checked with no data, and every later step then raises TypeError. The envs pass Gymnasium's
            # and SB3's full `check_env` in the tests instead.
            gym.register(
                id=env_id,
                entry_point=f"floatbase.envs:{task}_env",
                vector_entry_point=f"floatbase.envs:{task}_vector_env",
                kwargs=dict(extra),
                disable_env_checker=True,
            )
    # The retired versions: their keywords are checked as the successor's, then DeprecatedEnv names it.
    for retired, task in zip(RETIRED, ("balance", "one_leg")):
        if retired not in gym.registry:
            gym.register(id=retired, entry_point="floatbase.envs.retired:retired_env",
                         vector_entry_point="floatbase.envs.retired:retired_vector_env",
                         kwargs={"task": task, "retired": retired})


def __getattr__(name):
    if name == "SB3VecEnv":
        from .sb3 import SB3VecEnv

        return SB3VecEnv
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
