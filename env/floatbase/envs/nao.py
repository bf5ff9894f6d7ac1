"""The NAO Gymnasium environments: ``floatbase/NaoBalance-v3`` and ``floatbase/NaoOneLeg-v4``.

The policy acts at ``control_hz`` (100 Hz); under it the analytic balance controller (``base="qr"`` or
``"force"``) and the simulator run at ``1 / sim_dt`` (1 kHz), and the action is a *residual* added to what
the analytic law commands (``residual="torque"``: joint torques, ``residual_scale`` x the effort limits at
``|a| = 1``; ``residual="cog"``: the COG reference, ``residual_scale`` x 2 cm, and the COG IK's joint
targets, ``residual_scale`` x 0.2 rad). With ``residual_scale=0`` the environment *is* the analytic
controller; with ``base="none"`` the action is the whole torque (pure RL). With ``drive="position"`` the
robot takes joint position targets as the NAO does, the law runs at the control rate and the residual
moves the targets (``residual="target"``, rad); ``base="pose"`` holds the standing pose (pure RL).

Observation, reward and termination are computed in Rust (``floatbase.envs.NaoEnvCore``), so the native
vector environment (``floatbase.envs.NaoVectorEnv``) steps with no Python per sub-environment.
"""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .._floatbase import ENV_CONFIG_KEYS as _KEYS
from .._floatbase import NaoEnvCore

ENV_CONFIG_KEYS = tuple(_KEYS)

RESET_OPTION_KEYS = ("pushes",)


def check_render(render_mode, width, height, modes) -> None:
    if render_mode is not None and render_mode not in modes:
        raise ValueError(f"render_mode must be None or one of {modes}, got {render_mode!r}")
    for name, v in (("render_width", width), ("render_height", height)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 16 <= v <= 4096:
            raise ValueError(f"{name} must be an integer in [16, 4096], got {v!r}")


def reset_seed(seed: Any, name: str = "seed") -> int | None:
    """A reset's seed as a Python int (a numpy integer too), checked before anything is reset: an integer
    in [0, 2**64) or None, else a ``ValueError`` naming it."""
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) < 2**64:
        raise ValueError(f"{name} must be an integer in [0, 2**64) or None, got {seed!r}")
    return int(seed)


def reset_pushes(options: Any) -> list | None:
    """The scripted pushes of ``reset(options=...)`` (validated further by the core)."""
    if options is None:
        return None
    if not isinstance(options, dict):
        raise ValueError(f"options must be a dict (keys: {', '.join(RESET_OPTION_KEYS)}), got {type(options).__name__}")
    unknown = sorted(str(k) for k in options if k not in RESET_OPTION_KEYS)
    if unknown:
        raise ValueError(f"unknown reset option{'s' if len(unknown) > 1 else ''} {', '.join(map(repr, unknown))} "
                         f"(expected: {', '.join(RESET_OPTION_KEYS)})")
    return options.get("pushes")


def render_fps(control_hz: float) -> int | float:
    return int(round(control_hz)) if abs(control_hz - round(control_hz)) < 1e-9 else control_hz


class PushTracker:
    """Pushes to draw: each push of a step's ``info["pushes"]`` is shown while it acts (and 0.2 s more)."""

    def __init__(self):
        self.active: list[dict] = []

    def clear(self):
        self.active = []

    def add(self, pushes):
        self.active.extend(pushes)

    def visible(self, model, q, time):
        self.active = [p for p in self.active if time <= p["time"] + p["duration"] + 0.2]
        out = []
        for p in self.active:
            try:
                pose = model.frame_placement(q, p["body"])
            except ValueError:
                continue
            out.append((pose[:3, 3], np.asarray(p["impulse"], float)))
        return out


class NaoEnv(gym.Env[np.ndarray, np.ndarray]):
    """The NAO balancing under pushes, the policy's action a residual on the analytic balance controller.

    ``NaoEnv(task="balance" | "one_leg", render_mode=None, **kwargs)``; the keyword arguments (all
    optional; a bad value is a ``ValueError`` naming it, an unknown keyword a ``TypeError``):

    - ``drive="torque" | "position"``: torque drives with the analytic law at every simulator step, or
      the NAO's position drives (targets through a stiffness-capped PD at the simulator rate, as the motor
      boards do) with the law once per control step, its torques turned into targets through the drive
      model (``docs/environments.md``);
    - ``base="qr" | "force" | "none" | "pose"`` (``"none"``: the action is the whole torque; ``"pose"``,
      position drives: the drives hold the standing pose, in ``one_leg`` the task's configuration followed
      kinematically without COG feedback, and the action moves their targets),
      ``residual="torque" | "cog" | "target"`` (``"target"``, position drives' default: the action moves
      the targets by ``residual_scale`` x 0.5 rad at ``|a| = 1``), ``residual_scale`` (0.1; 1 with
      ``base="none"`` or ``"pose"``);
    - ``shared_hip_yaw_pitch`` (True: one hip yaw-pitch motor, 25 actuators, as on the robot);
      ``stepping`` (False; True: the analytic base takes capture-point steps; in the one-leg task while both
      soles are down, after which the task starts over from where the feet are); ``observe_step_target``
      (True; the balance task's, the one-leg task takes only the default: with ``stepping=True`` the
      observed COG target is the stepping law's standing target, which a step moves to the new support's
      centre; False as ``NaoBalance-v2``: the episode's first throughout); ``step_recentre`` (True; with
      ``stepping=True``, at rest after a step the law re-anchors its IK where the soles now lie, brings the
      COG to the new support's centre at the standing height and restarts with a fresh budget of steps;
      False as the ``-v2`` envs: the IK stays anchored at the touchdown, the robot standing 2-3 cm off that
      centre, and in ``NaoBalance-v2`` the episode has one budget of three steps);
      ``pose_feedforward`` (False; True, ``base="pose"`` only: the targets carry the plan's feed-forward,
      its inverse dynamics at its own state through the drive model, so the capped drives hold the pose
      rather than sag under the weight; still no feedback from the measured state);
      ``lift_clear_after`` (0.5; the one-leg task's, the balance task takes only the default: from this
      fraction of the lift on, the lifted sole bearing load ends the episode as failed, as in the one-foot
      balance; 1 as ``NaoOneLeg-v2``); ``lift_knee`` (1.5 rad; the one-leg task's, the balance task takes
      only the default: the lifted knee flexes by this over the lift, hip and ankle pitch half as much back,
      so the sole rises level, ≈ 6 cm; 0.7 as ``NaoOneLeg-v3``, ≈ 1.5 cm); ``lift_roll`` (0.2 rad; likewise:
      the lifted leg rolls away from the stance leg by this, the ankle back, keeping the foot clear of the
      stance leg; 0 as ``NaoOneLeg-v3``); ``arm_abduction`` (1.0 rad; likewise: the stance-side arm raised
      sideways on one foot, easing the stance hip roll that the lifted leg's roll loads; 0.9 as
      ``NaoOneLeg-v3``); ``residual_phases`` (all the task's phases, named as for
      ``push_phases`` below: the phases the action acts in; in the others it is taken as zero, the base
      alone, and the observation's last action and the residual penalty see the zero; the phase is the one
      the observation shows);
    - pushes: ``push_impulse=(lo, hi)`` N·s (horizontal, uniform direction), ``push_interval=(lo, hi)`` s,
      ``push_duration`` s, ``push_bodies=("torso",)``, ``push_phases`` (all the task's phases, the names of
      the observation's phase one-hot: ``"pause"``, ``"shift"``, ``"lift"``, ``"balance"``, ``"put_down"``,
      ``"settle"``, ``"shift_back"``; a random push falling due in another phase is dropped, the others are
      the default's at the same times; ``NaoBalance`` is in ``"pause"`` throughout), ``push_probability``
      (1: the probability, drawn at each reset, that an episode has random pushes at all; the others have
      none);
    - domain randomization of the simulated robot (the controller keeps the nominal model):
      ``mass_randomization`` (each link's mass x [1 - m, 1 + m]), ``com_randomization`` (m per axis),
      ``friction=(lo, hi)``, ``motor_strength=(lo, hi)``, ``latency`` (simulator steps, uniform in
      [0, latency]);
    - sensor noise (standard deviations): ``gyro_noise``, ``accelerometer_noise``, ``encoder_noise``,
      ``encoder_velocity_noise``, ``fsr_noise``;
    - ``control_hz`` (100, the V5 DCM's rate; the V6's LoLA: ``1000 / 12``), ``sim_dt`` (0.001), ``max_episode_steps`` (1000; 1200 for one_leg: the
      episode is truncated by the core after that many steps);
    - ``render_mode=None | "rgb_array"``, ``render_width=480``, ``render_height=360``.

    A range may be given as one number ``x`` for ``(x, x)``. Ranges and defaults are those of
    ``floatbase::envs::EnvConfig`` (``env.unwrapped.config`` holds them all).

    The observation (float32, ``observation_names``): gyro (3), accelerometer (3), gravity direction in
    the trunk frame (3), joint encoders (nu) and rates (nu), the eight FSRs, the two sole contact flags of
    the controller, the task phase one-hot (7) and its progress, the COM and its target relative to the
    soles' midpoint (3 + 3), and the previous action. It is clipped to the bounds of
    ``observation_space`` (physical ranges reached only in a violent fall).

    ``terminated``: a fall (trunk too low or tilted, a body other than the soles touching the ground) or, in
    the one-leg task's balance phase, the lifted sole bearing load.

    ``info`` of a step: every reward term (``reward_alive``, ``reward_com_margin``, ``reward_upright``,
    ``reward_effort``, ``reward_residual``, ``reward_fall``; their sum is the reward), ``pushes`` applied
    during the step (``{time, body, impulse, duration}``), the task ``phase``, ``diverged``, the
    ``failure`` that ended the episode (``"diverged"``, ``"fallen"``: a body other than a sole on the
    ground, the trunk tilted past 0.6 rad or the COG below 0.18 m, ``"lifted_sole_down"``: the one-leg task's lifted sole bearing load; ``None``
    while the episode goes on and when it is truncated) and the simulated ``time``.

    ``reset(seed=..., options={"pushes": [{"time": 1.0, "body": "torso", "impulse": [jx, jy, jz],
    "duration": 0.1}]})`` replaces the episode's random pushes. Actions of the wrong shape or dtype, NaN
    or inf raise ``ValueError`` (the environment is unchanged); values outside [-1, 1] are clipped.

    ``copy.deepcopy(env)`` is an exact copy (simulator, controller, random streams, episode: both
    continue identically). ``pickle`` stores the keyword arguments only: the unpickled environment is a
    fresh one (call ``reset``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, task: str = "balance", render_mode: str | None = None, *, render_width: int = 480,
                 render_height: int = 360, **kwargs: Any):
        # The core owns the keywords' spec: an unknown one is its TypeError (worded as Python's), a bad value
        # its ValueError naming the keyword.
        self._core = NaoEnvCore({**kwargs, "task": task})
        check_render(render_mode, render_width, render_height, self.metadata["render_modes"])
        self._init_args = {"task": task, "render_mode": render_mode, "render_width": render_width,
                           "render_height": render_height, **kwargs}
        self.config: dict[str, Any] = self._core.config
        self.render_mode = render_mode
        self.render_width, self.render_height = int(render_width), int(render_height)
        self.metadata = {**type(self).metadata, "render_fps": render_fps(self.config["control_hz"])}
        self.action_space = spaces.Box(-1.0, 1.0, (self._core.action_dim,), np.float32)
        self.observation_space = spaces.Box(self._core.observation_low, self._core.observation_high, dtype=np.float32)
        self._observation_names = tuple(self._core.observation_names)
        self._seeded = False
        self._renderer = None
        self._pushes = PushTracker()
        self._phase = "pause"
        self._closed = False

    # -- Gymnasium API ------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        pushes = reset_pushes(options)
        seed = reset_seed(seed)
        if seed is not None:
            obs = self._core.reset(seed=seed, pushes=pushes)
            super().reset(seed=seed)
        else:
            super().reset()
            # The first episode of an unseeded environment draws its seed from Gymnasium's entropy-seeded
            # generator; later ones continue the core's random stream.
            core_seed = None if self._seeded else int(self.np_random.integers(0, 2**63))
            obs = self._core.reset(seed=core_seed, pushes=pushes)
        self._seeded = True
        self._pushes.clear()
        self._phase = "pause"
        return obs, {}

    def set_random_pushes(self, **kwargs: Any) -> None:
        """Sets the random pushes' distribution while the env runs (what a push curriculum changes between
        rollouts): ``push_impulse``, ``push_interval``, ``push_probability``, as the constructor's keywords
        (an unknown keyword is a ``TypeError``, a bad value a ``ValueError`` naming it, the env unchanged).
        The next push drawn takes the new impulse range and the interval after it; ``push_probability``
        is drawn at reset, so it applies from the next episode. ``config`` and ``pickle`` carry the new
        values."""
        self._core.set_random_pushes(**kwargs)
        self.config = self._core.config
        self._init_args.update(kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self._core.step(action)
        if self.render_mode is not None:
            self._phase = info["phase"]
            if info["pushes"]:
                self._pushes.add(info["pushes"])
        return obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() was called without a render_mode: pass render_mode='rgb_array' to the environment."
            )
            return None
        if self._renderer is None:
            from .render import NaoRenderer

            self._renderer = NaoRenderer(self.render_width, self.render_height)
        state = self._core.render_state()
        pushes = self._pushes.visible(self._renderer.model, state["q"], state["time"])
        return self._renderer.render(state, pushes, text=f"t = {state['time']:.2f} s   {self._phase}")

    def close(self):
        self._renderer = None
        self._closed = True

    # -- extras -------------------------------------------------------------------------------------------
    @property
    def dt(self) -> float:
        """The control period (s)."""
        return self._core.dt

    @property
    def observation_names(self) -> tuple[str, ...]:
        return self._observation_names

    @property
    def core(self) -> NaoEnvCore:
        """The Rust environment (``floatbase._floatbase.NaoEnvCore``)."""
        return self._core

    @property
    def sim_time(self) -> float:
        return self._core.time

    # -- copying ------------------------------------------------------------------------------------------
    def __getstate__(self):
        return {"init_args": self._init_args, "spec": self.spec}

    def __setstate__(self, state):
        self.__init__(**state["init_args"])
        self.spec = state.get("spec")

    def __copy__(self):
        new = type(self).__new__(type(self))
        new.__dict__.update(self.__dict__)  # shares the core: a shallow copy
        return new

    def __deepcopy__(self, memo):
        new = type(self).__new__(type(self))
        memo[id(self)] = new
        for k, v in self.__dict__.items():
            new.__dict__[k] = None if k == "_renderer" else copy.deepcopy(v, memo)
        return new

    def __repr__(self):
        return f"NaoEnv({self._core!r})"
