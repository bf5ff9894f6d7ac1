"""Trained policies, loaded for use: ``load_policy(directory)``.

    from training.policies import load_policy          # or, from training/: from policies import load_policy
    policy = load_policy("training/checkpoints/balance_torque_ppo")
    env = gym.make(policy.env_id, **policy.env_kwargs)
    obs, _ = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(policy.act(obs))

A directory is what ``training/train.py`` exports: ``model.zip`` (Stable-Baselines3), ``normalization.json``
(the ``VecNormalize`` observation statistics at the end of training) and ``policy.json`` (env id, keyword
arguments, algorithm, budget). ``act`` normalises the observation itself and returns the deterministic
action (the mean), for one observation or a batch of them.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

ALGORITHMS = ("PPO", "SAC", "TQC")


def algorithm_class(name: str):
    """The SB3 class of an algorithm name: PPO and SAC from stable-baselines3, TQC from sb3-contrib."""
    if name == "TQC":
        from sb3_contrib import TQC

        return TQC
    import stable_baselines3

    return getattr(stable_baselines3, name)


class Policy:
    """A trained policy: ``act(obs)``, ``env_id``, ``env_kwargs``, ``name``, ``algorithm``, ``info``."""

    def __init__(self, directory: str | Path):
        directory = Path(directory)
        meta_path, norm_path, model_path = (directory / f for f in ("policy.json", "normalization.json", "model.zip"))
        for p in (meta_path, norm_path, model_path):
            if not p.is_file():
                raise ValueError(f"{str(directory)!r} is not a policy directory: {p.name} is missing")
        try:
            meta = json.loads(meta_path.read_text())
            norm = json.loads(norm_path.read_text())
        except json.JSONDecodeError as e:
            raise ValueError(f"{str(directory)!r}: malformed JSON ({e})") from None
        for key in ("env_id", "env_kwargs", "algorithm"):
            if key not in meta:
                raise ValueError(f"{str(meta_path)!r} has no {key!r}")
        if meta["algorithm"] not in ALGORITHMS:
            raise ValueError(f"{str(meta_path)!r}: unknown algorithm {meta['algorithm']!r} (expected one of {ALGORITHMS})")

        self.directory = directory
        self.info: dict[str, Any] = meta
        self.name: str = meta.get("name", directory.name)
        #: The env the policy was trained on, and the current version of that env (what `env_id` names,
        #: so `gym.make(policy.env_id)` works after a version bump; see CHANGELOG.md).
        self.trained_env_id: str = meta["env_id"]
        self.env_id: str = current_version(meta["env_id"])
        self.env_kwargs: dict[str, Any] = dict(meta["env_kwargs"])
        self.algorithm: str = meta["algorithm"]
        self.model = algorithm_class(self.algorithm).load(model_path, device="cpu")
        self.model.policy.set_training_mode(False)
        from stable_baselines3.common.distributions import DiagGaussianDistribution
        from stable_baselines3.common.policies import ActorCriticPolicy, BasePolicy

        self._extract_features = BasePolicy.extract_features  # the actor's own extractor, shared or not
        self._gaussian_actor = (isinstance(self.model.policy, ActorCriticPolicy)
                                and type(self.model.policy.action_dist) is DiagGaussianDistribution)
        import torch

        self._torch = torch
        self._low, self._high = self.model.action_space.low, self.model.action_space.high
        self._mean = np.asarray(norm["mean"], np.float64)
        self._std = np.sqrt(np.asarray(norm["var"], np.float64) + float(norm["epsilon"]))
        self._clip = float(norm["clip_obs"])
        self._normalize = bool(norm["normalize_obs"])
        self.observation_dim = int(np.prod(self.model.observation_space.shape))
        self.action_dim = int(np.prod(self.model.action_space.shape))
        if self._mean.shape != (self.observation_dim,):
            raise ValueError(f"{str(norm_path)!r}: {self._mean.shape[0]} statistics for a {self.observation_dim}-d observation")

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        if not self._normalize:
            return obs.astype(np.float32)
        return np.clip((obs - self._mean) / self._std, -self._clip, self._clip).astype(np.float32)

    def act(self, obs) -> np.ndarray:
        """The action (float32, in [-1, 1]) for one observation ``(d,)`` or a batch ``(n, d)``."""
        obs = np.asarray(obs, dtype=np.float64)
        if obs.shape[-1:] != (self.observation_dim,) or obs.ndim not in (1, 2):
            raise ValueError(f"obs must have shape ({self.observation_dim},) or (n, {self.observation_dim}), got {obs.shape}")
        if not np.isfinite(obs).all():
            raise ValueError("obs contains NaN or inf")
        # What SB3's `predict(obs, deterministic=True)` computes, without its per-call checks and mode
        # switches (a sixth of the comparison's wall time with the vector env on two threads): the same
        # forward pass, then the squashing or clipping to the action space.
        policy = self.model.policy
        batch = obs.reshape(-1, self.observation_dim)
        with self._torch.inference_mode():
            x = self._torch.as_tensor(self.normalize(batch))
            if self._gaussian_actor:
                # PPO's deterministic action is its Gaussian's mean: the actor's forward pass alone, without
                # building the distribution `_predict` takes the mode of (5 % of a residual's evaluation).
                features = self._extract_features(policy, x, policy.pi_features_extractor)
                action = policy.action_net(policy.mlp_extractor.forward_actor(features)).numpy()
            else:
                action = policy._predict(x, deterministic=True).numpy()
        action = action.reshape(-1, self.action_dim)
        if policy.squash_output:
            action = policy.unscale_action(action)
        else:
            action = np.clip(action, self._low, self._high)
        return np.asarray(action.reshape(obs.shape[:-1] + (self.action_dim,)), np.float32)

    def __repr__(self) -> str:
        return f"Policy({self.name!r}: {self.algorithm} on {self.env_id} {self.env_kwargs})"


class AnalyticPolicy:
    """The analytic controller alone, as a policy: the residual is zero (``residual_scale=0``)."""

    algorithm = "analytic"

    def __init__(self, env_id: str, env_kwargs: dict[str, Any] | None = None, action_dim: int | None = None):
        self.name = "analytic"
        self.env_id = env_id
        self.env_kwargs = {**(env_kwargs or {}), "residual_scale": 0.0}
        self.action_dim = action_dim
        self.info: dict[str, Any] = {}

    def act(self, obs) -> np.ndarray:
        obs = np.asarray(obs)
        if self.action_dim is None:
            raise ValueError("AnalyticPolicy needs action_dim to act")
        return np.zeros(obs.shape[:-1] + (self.action_dim,), np.float32)

    def __repr__(self) -> str:
        return f"AnalyticPolicy({self.env_id} {self.env_kwargs})"


def current_version(env_id: str) -> str:
    """The version that replaced a retired `env_id` (`floatbase/NaoBalance-v0` -> `floatbase/NaoBalance-v1`),
    else the newest registered version of its environment; `env_id` itself if it is current or unknown."""
    import gymnasium as gym

    from floatbase.envs import RETIRED  # importing floatbase registers the environments

    if env_id in RETIRED:
        return RETIRED[env_id]
    if env_id in gym.registry:
        return env_id
    base, _, version = env_id.rpartition("-v")
    versions = [int(k.rpartition("-v")[2]) for k in gym.registry if k.rpartition("-v")[0] == base and k.rpartition("-v")[2].isdigit()]
    return f"{base}-v{max(versions)}" if base and versions else env_id


def load_policy(directory: str | Path) -> Policy:
    """Loads the policy that ``training/train.py`` exported to ``directory`` (ValueError if it is not one)."""
    return Policy(directory)


def seed_directories(directory: str | Path) -> list[Path]:
    """The policy directories of one setting: ``directory`` itself if it holds a policy, else its
    ``seed<k>/`` subdirectories (what ``training/sweep.py`` writes), in seed order."""
    directory = Path(directory)
    if (directory / "model.zip").is_file():
        return [directory]
    seeds = [d for d in directory.glob("seed*") if d.is_dir() and d.name[4:].isdigit() and (d / "model.zip").is_file()]
    return sorted(seeds, key=lambda d: int(d.name[4:]))


def load_seeds(directory: str | Path) -> list[Policy]:
    """Every seed's policy of one setting (``seed_directories``); ValueError if there is none."""
    dirs = seed_directories(directory)
    if not dirs:
        raise ValueError(f"{str(directory)!r} holds no policy (neither model.zip nor seed<k>/model.zip)")
    return [Policy(d) for d in dirs]
