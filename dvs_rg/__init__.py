"""dvs-rg: lane-level variable speed limit control of a freeway merge with deep RL on SUMO.

Importing the package registers the Gymnasium environment ``dvs_rg/Merge-v0``.
"""

from dvs_rg.envs.gym_env import ENV_ID, register

__version__ = "0.1.0"
__all__ = ["ENV_ID", "__version__"]

register()
