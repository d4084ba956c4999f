"""Controllers with the same in/out keys as a learned navigator policy."""

from navrl.baselines.straight import StraightToGoal, straight_controller, straight_to_goal_command

__all__ = ["StraightToGoal", "straight_controller", "straight_to_goal_command"]
