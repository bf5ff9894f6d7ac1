"""The native vector environment: N NAO environments stepped in Rust on a thread pool, GIL released.

``gym.make_vec("floatbase/NaoBalance-v1", num_envs=N, vectorization_mode="vector_entry_point",
num_threads=None)`` returns a :class:`NaoVectorEnv`. It autoresets at the next step
(``metadata["autoreset_mode"] = AutoresetMode.NEXT_STEP``, as Gymnasium's own vector environments): the
step after sub-environment ``i``'s episode ends resets it and returns its first observation, reward 0,
``terminated = truncated = False`` and no info. ``reset(seed=s)`` seeds sub-environment ``i`` with
``s + i``, so its trajectories equal those of N single environments reset with those seeds.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import logger, spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .._floatbase import VecEnvCore
from .nao import PushTracker, check_render, render_fps, reset_pushes, reset_seed

_FLOAT_INFO = ("reward_alive", "reward_com_margin", "reward_upright", "reward_effort", "reward_residual",
               "reward_fall", "time")


class NaoVectorEnv(VectorEnv):
    """``NaoVectorEnv(num_envs=1, task="balance", *, num_threads=None, render_mode=None, **kwargs)``.

    The keyword arguments are those of :class:`floatbase.envs.NaoEnv`; ``num_threads`` is the size of the
    Rust thread pool (``None``: all cores). ``infos`` follow Gymnasium's vector convention (a dict of
    arrays, each key ``k`` with its mask ``_k``): the reward terms, ``time`` and ``diverged`` as arrays,
    ``phase``, ``pushes`` and ``failure`` as object arrays. ``render()`` returns one frame per sub-environment.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(self, num_envs: int = 1, task: str = "balance", *, num_threads: int | None = None,
                 render_mode: str | None = None, render_width: int = 480, render_height: int = 360,
                 **kwargs: Any):
        check_render(render_mode, render_width, render_height, self.metadata["render_modes"])
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        if num_threads is not None and (isinstance(num_threads, bool) or not isinstance(num_threads, (int, np.integer))
                                        or num_threads < 0):
            raise ValueError(f"num_threads must be None (all cores) or a non-negative integer, got {num_threads!r}")
        self._init_args = {"num_envs": num_envs, "task": task, "num_threads": num_threads, "render_mode": render_mode,
                           "render_width": render_width, "render_height": render_height, **kwargs}
        self.core = VecEnvCore({**kwargs, "task": task}, int(num_envs), num_threads)
        self.config: dict[str, Any] = self.core.config
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.render_width, self.render_height = int(render_width), int(render_height)
        self.metadata = {**type(self).metadata, "render_fps": render_fps(self.config["control_hz"])}
        self.single_action_space = spaces.Box(-1.0, 1.0, (self.core.action_dim,), np.float32)
        self.single_observation_space = spaces.Box(self.core.observation_low, self.core.observation_high,
                                                   dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._observation_names = tuple(self.core.observation_names)
        self._seeded = False
        self._renderer = None
        self._pushes = [PushTracker() for _ in range(self.num_envs)]

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        pushes = reset_pushes(options)
        if isinstance(seed, np.ndarray) and seed.ndim == 1:  # a numpy array of seeds, as a list is
            seed = seed.tolist()
        if isinstance(seed, (list, tuple)):
            if len(seed) != self.num_envs:
                raise ValueError(f"seed must be an int or a list of {self.num_envs} seeds, got {len(seed)}")
            seed = [reset_seed(s, f"seed[{i}]") for i, s in enumerate(seed)]  # all checked before any reset
            obs = np.empty((self.num_envs, self.core.observation_dim), np.float32)
            for i, s in enumerate(seed):
                first = None if s is not None or self._seeded else int(self.np_random.integers(0, 2**63))
                obs[i] = self.core.reset_one(i, seed=s if s is not None else first, pushes=pushes)
            if seed[0] is not None:
                self._np_random, self._np_random_seed = seeding.np_random(seed[0])
        elif (seed := reset_seed(seed)) is not None:
            obs = self.core.reset(seed=seed, pushes=pushes)
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        else:
            core_seed = None if self._seeded else int(self.np_random.integers(0, 2**63))
            obs = self.core.reset(seed=core_seed, pushes=pushes)
        self._seeded = True
        for p in self._pushes:
            p.clear()
        return obs, {}

    def set_random_pushes(self, **kwargs: Any) -> None:
        """:meth:`floatbase.envs.NaoEnv.set_random_pushes` on every sub-environment (all or none)."""
        self.core.set_random_pushes(**kwargs)
        self.config = self.core.config
        self._init_args.update(kwargs)

    def step(self, actions):
        obs, rewards, terminated, truncated, infos = self.core.step(actions)
        if self.render_mode is not None:
            for i, info in enumerate(infos):
                if not info:
                    self._pushes[i].clear()
                elif info["pushes"]:
                    self._pushes[i].add(info["pushes"])
        return obs, rewards, terminated, truncated, self._batch(infos)

    def _batch(self, infos: list[dict]) -> dict[str, Any]:
        """Per-environment info dicts as Gymnasium's vector infos (``key`` arrays with ``_key`` masks)."""
        live = [i for i, info in enumerate(infos) if info]
        if not live:
            return {}
        n = self.num_envs
        mask = np.zeros(n, bool)
        mask[live] = True
        out: dict[str, Any] = {}
        for key in _FLOAT_INFO:
            a = np.zeros(n)
            a[live] = [infos[i][key] for i in live]
            out[key], out["_" + key] = a, mask.copy()
        a = np.zeros(n, bool)
        a[live] = [infos[i]["diverged"] for i in live]
        out["diverged"], out["_diverged"] = a, mask.copy()
        for key in ("phase", "pushes", "failure"):
            a = np.full(n, None, dtype=object)
            for i in live:
                a[i] = infos[i][key]
            out[key], out["_" + key] = a, mask.copy()
        return out

    def render(self):
        if self.render_mode is None:
            logger.warn("render() was called without a render_mode: pass render_mode='rgb_array'.")
            return None
        from .render import NaoRenderer

        if self._renderer is None:
            self._renderer = [NaoRenderer(self.render_width, self.render_height) for _ in range(self.num_envs)]
        frames = []
        for i, r in enumerate(self._renderer):
            state = self.core.render_state(i)
            pushes = self._pushes[i].visible(r.model, state["q"], state["time"])
            frames.append(r.render(state, pushes, text=f"env {i}  t = {state['time']:.2f} s"))
        return tuple(frames)

    def close_extras(self, **kwargs):
        self._renderer = None

    @property
    def dt(self) -> float:
        """The control period (s)."""
        return self.core.dt

    @property
    def observation_names(self) -> tuple[str, ...]:
        return self._observation_names

    @property
    def num_threads(self) -> int:
        return self.core.num_threads

    def __getstate__(self):
        return {"init_args": self._init_args}

    def __setstate__(self, state):
        self.__init__(**state["init_args"])

    def __repr__(self):
        return f"NaoVectorEnv({self.core!r})"
