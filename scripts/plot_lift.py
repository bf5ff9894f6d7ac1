"""NaoOneLeg-v3's lift against v4's (CHANGELOG.md): the nominal robot with the law alone, 1 s into the
one-foot balance (5 s), from the front and from the right (the lifted leg's) side, written to docs/one_leg_lift_v4.png.

    python scripts/plot_lift.py [OUT.png]
"""
import sys
from pathlib import Path

import gymnasium as gym
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import floatbase  # noqa: F401,E402
from floatbase.balance import NOMINAL_ROBOT  # noqa: E402
from floatbase.envs.render import NaoRenderer  # noqa: E402

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[1] / "docs" / "one_leg_lift_v4.png"
views = {"front": dict(azimuth=0.0, elevation=5.0, distance=0.9), "right side": dict(azimuth=90.0, elevation=5.0, distance=0.9)}
fig, axes = plt.subplots(2, 2, figsize=(8, 6.4))
for row, env_id in enumerate(("floatbase/NaoOneLeg-v3", "floatbase/NaoOneLeg-v4")):
    env = gym.make(env_id, residual_scale=0.0, **NOMINAL_ROBOT)
    env.reset(seed=0, options={"pushes": []})
    for _ in range(500):
        env.step(np.zeros(env.action_space.shape, np.float32))
    state = env.unwrapped.core.render_state()
    c = env.unwrapped.config
    for col, (name, view) in enumerate(views.items()):
        image = NaoRenderer(480, 480, **view).render(state, [], text="")
        ax = axes[row, col]
        ax.imshow(image)
        ax.set_axis_off()
        ax.set_title(f"{env_id.split('/')[1]} (lift_knee {c['lift_knee']:g}, lift_roll {c['lift_roll']:g}): {name}", fontsize=8)
    env.close()
fig.suptitle("The one-foot task's lift, 1 s into the balance on the left foot (nominal robot, the law alone)", fontsize=9)
fig.tight_layout()
fig.savefig(out, dpi=100, metadata={"Software": None})
print(f"wrote {out}")
