"""The environments' modes the env tests run over: each id with the torque drives (a torque or a COG
residual) and with the position drives (a target or a COG residual on the law, and the pose base, with and
without the plan's feed-forward)."""

from floatbase.envs import ENV_IDS

#: Mode name -> the keyword arguments that select it.
MODE_KWARGS = {
    "torque": dict(residual="torque"),
    "cog": dict(residual="cog"),
    "position": dict(drive="position"),
    "position_cog": dict(drive="position", residual="cog"),
    "pose": dict(drive="position", base="pose"),
    "pose_ff": dict(drive="position", base="pose", pose_feedforward=True),
}

MODES = [(env_id, mode) for env_id in ENV_IDS for mode in MODE_KWARGS]


def action_dim(mode: str, nu: int = 25) -> int:
    return nu + (3 if MODE_KWARGS[mode].get("residual") == "cog" else 0)
