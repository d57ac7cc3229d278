"""dvs-rg: lane-level variable speed limit control of a freeway merge with deep RL on SUMO.

Importing the package registers the Gymnasium environment ``dvs_rg/Merge-v0`` by name
only: torch and SUMO load when the environment is made, not on ``import dvs_rg``.
"""

__version__ = "0.1.0"
ENV_ID = "dvs_rg/Merge-v0"
__all__ = ["ENV_ID", "__version__", "register"]


def register() -> None:
    """Register ``dvs_rg/Merge-v0`` with Gymnasium (idempotent)."""
    import gymnasium as gym

    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="dvs_rg.envs.gym_env:MergeGymEnv")


register()
