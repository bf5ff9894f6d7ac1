"""Entry points of retired environment versions (``floatbase/NaoBalance-v0``, ``NaoOneLeg-v0``).

A retired id stays registered so that calling it follows Python's convention like any other callable: an
unknown keyword argument is a ``TypeError``, a bad value a ``ValueError`` (both checked exactly as the
successor checks them). A call that passes those checks raises Gymnasium's ``DeprecatedEnv`` naming the
successor: the retired version's results cannot be reproduced by the current code (``CHANGELOG.md``),
so no environment is returned under its name.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

#: Each retired id and the version that replaced it.
RETIRED = {"floatbase/NaoBalance-v0": "floatbase/NaoBalance-v1", "floatbase/NaoOneLeg-v0": "floatbase/NaoOneLeg-v1"}


def _replaced(retired: str) -> gym.error.DeprecatedEnv:
    return gym.error.DeprecatedEnv(
        f"{retired} was replaced by {RETIRED[retired]}, whose results differ (see CHANGELOG.md); "
        f"use gym.make({RETIRED[retired]!r})")


def retired_env(*, retired: str, task: str, **kwargs: Any):
    """``gym.make`` of a retired id: the successor's keyword checks, then ``DeprecatedEnv``."""
    from .nao import NaoEnv

    NaoEnv(task=task, **kwargs).close()
    raise _replaced(retired)


def retired_vector_env(num_envs: int = 1, *, retired: str, task: str, **kwargs: Any):
    """``gym.make_vec(..., vectorization_mode="vector_entry_point")`` of a retired id: likewise."""
    from .vector import NaoVectorEnv

    NaoVectorEnv(num_envs, task, **kwargs).close()
    raise _replaced(retired)
