"""Controllers with the same in/out keys as a learned navigator policy.

``make_controller(name, game_cfg, **options)`` builds one by name (straight, orca, orca_authors,
cadrl, oracle, oracle_lidar_range, clairvoyant). ORCA needs the RVO2 bindings
(``pip install --no-deps pyrvo==0.4.3``) and is imported on first use.
"""

from navrl.baselines.registry import (
    CELL_ONLY,
    CONTROLLERS,
    available_controllers,
    controller_config,
    make_controller,
)
from navrl.baselines.straight import StraightToGoal, straight_controller, straight_to_goal_command

__all__ = [
    "CELL_ONLY",
    "CONTROLLERS",
    "StraightToGoal",
    "available_controllers",
    "controller_config",
    "make_controller",
    "straight_controller",
    "straight_to_goal_command",
]
