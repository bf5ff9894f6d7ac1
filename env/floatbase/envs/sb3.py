"""A Stable-Baselines3 ``VecEnv`` over the native vector environment.

SB3's vector environments reset a finished sub-environment within the same ``step`` and return the
final observation in ``infos[i]["terminal_observation"]`` (with ``infos[i]["TimeLimit.truncated"]``);
the native environment resets at the next step instead. :class:`SB3VecEnv` steps the Rust batch, copies
the final observations, then resets the finished sub-environments in the same call (in parallel, in
Rust: ``VecEnvCore.reset_done``), so each sub-environment's trajectory is the one of Gymnasium's
semantics with the reset steps taken out.

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    from floatbase.envs import SB3VecEnv
    venv = VecMonitor(SB3VecEnv("floatbase/NaoBalance-v1", num_envs=8, residual="cog"))
    PPO("MlpPolicy", venv).learn(100_000)
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv as _SB3VecEnv

from .nao import reset_seed
from .vector import NaoVectorEnv


class SB3VecEnv(_SB3VecEnv):
    """``SB3VecEnv(env="floatbase/NaoBalance-v3", num_envs=1, *, num_threads=None, **kwargs)``.

    ``env`` is a registered id (made with ``gym.make_vec(..., vectorization_mode="vector_entry_point")``
    and the keyword arguments) or an existing :class:`NaoVectorEnv`. ``seed(s)`` seeds sub-environment
    ``i`` with ``s + i`` at the next ``reset()``; ``set_options({"pushes": [...]})`` scripts the pushes of
    the next episodes started by ``reset()``.
    """

    def __init__(self, env: str | NaoVectorEnv = "floatbase/NaoBalance-v3", num_envs: int = 1, *,
                 num_threads: int | None = None, **kwargs: Any):
        if isinstance(env, NaoVectorEnv):
            if kwargs:
                raise TypeError(f"SB3VecEnv() got an unexpected keyword argument {next(iter(kwargs))!r} (environment "
                                "keyword arguments are accepted with an environment id, not with an existing NaoVectorEnv)")
            venv = env
        elif isinstance(env, str):
            venv = gym.make_vec(env, num_envs=num_envs, vectorization_mode="vector_entry_point",
                                num_threads=num_threads, **kwargs)
            if not isinstance(venv, NaoVectorEnv):
                raise ValueError(f"{env!r} is not a floatbase environment (its vector entry point made {type(venv).__name__})")
        else:
            raise ValueError(f"env must be an environment id or a NaoVectorEnv, got {type(env).__name__}")
        self.venv = venv
        self.core = venv.core
        self.actions: np.ndarray | None = None
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)

    def seed(self, seed: int | None = None) -> list[int | None]:
        """As SB3's (sub-environment ``i`` gets ``seed + i`` at the next ``reset()``), with the seed checked
        here rather than at that reset: an integer (a numpy one too) with ``seed + num_envs - 1`` below
        2**64, or None, else a ``ValueError`` naming it, the pending seeds left as they were."""
        if seed is not None:
            reset_seed(seed)
            reset_seed(int(seed) + self.num_envs - 1, f"seed + num_envs - 1 (num_envs {self.num_envs})")
            seed = int(seed)
        return super().seed(seed)

    def reset(self) -> np.ndarray:
        """Resets every sub-environment with the pending seeds and options, which are used up whether or
        not the reset succeeds (a bad option raises once; the next ``reset()`` is an unseeded one)."""
        seeds, options = self._seeds, self._options
        self._reset_seeds()
        self._reset_options()
        pushes = [o.get("pushes") if o else None for o in options]
        unknown = sorted({k for o in options if o for k in o if k != "pushes"})
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown} (expected: pushes)")
        n = self.num_envs
        consecutive = all(s is not None for s in seeds) and all(seeds[i] == seeds[0] + i for i in range(n))
        if (consecutive or all(s is None for s in seeds)) and all(p is None for p in pushes):
            obs, _ = self.venv.reset(seed=seeds[0] if consecutive else None)
        else:
            obs = np.empty((n, self.core.observation_dim), np.float32)
            for i in range(n):
                obs[i] = self.core.reset_one(i, seed=seeds[i], pushes=pushes[i])
        self.reset_infos = [{} for _ in range(n)]
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self.actions = actions

    def step_wait(self):
        if self.actions is None:
            raise RuntimeError("step_wait() called without step_async()")
        actions, self.actions = self.actions, None
        obs, rewards, terminated, truncated, infos = self.core.step(actions)
        dones = terminated | truncated
        for i, info in enumerate(infos):
            info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        if dones.any():
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = obs[i].copy()
            self.core.reset_done()  # same-step autoreset, in parallel
            obs = self.core.observations()
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.venv, attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError(f"SB3VecEnv: the sub-environments live in Rust; cannot set {attr_name!r}")

    def set_random_pushes(self, **kwargs: Any) -> None:
        """:meth:`floatbase.envs.NaoEnv.set_random_pushes` on every sub-environment (all or none)."""
        self.venv.set_random_pushes(**kwargs)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        if method_name == "render":
            frames = self.venv.render()
            return [frames[i] if frames is not None else None for i in self._get_indices(indices)]
        if method_name == "set_random_pushes":  # what reaches it through SB3's wrappers (VecNormalize, ...)
            ids = list(self._get_indices(indices))
            if ids != list(range(self.num_envs)):
                raise ValueError("set_random_pushes applies to every sub-environment (indices=None), got "
                                 f"indices {indices!r}")
            if method_args:
                raise TypeError("set_random_pushes() takes keyword arguments only")
            self.set_random_pushes(**method_kwargs)
            return [None] * self.num_envs
        raise AttributeError(f"SB3VecEnv: the sub-environments live in Rust; no method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def get_images(self):
        frames = self.venv.render()
        return list(frames) if frames is not None else [None] * self.num_envs

    @property
    def dt(self) -> float:
        return self.venv.dt
