"""Straight-to-goal: turn towards the goal and drive; the lower bound and a sanity check."""

from __future__ import annotations

from tensordict.nn import TensorDictModule
from torch import Tensor, nn

from navrl.sim import heading_command


def straight_to_goal_command(
    goal_polar: Tensor, v_max: float = 1.0, omega_max: float = 1.0, heading_gain: float = 2.0
) -> Tensor:
    """(v, omega) ``[..., 2]`` from goal (distance m, bearing rad) ``[..., 2]``: turn with a
    proportional gain, drive at v_max scaled by how well the robot faces the goal."""
    return heading_command(goal_polar[..., 1], v_max, omega_max, heading_gain)


class StraightToGoal(nn.Module):
    """nn.Module form of :func:`straight_to_goal_command`."""

    def __init__(self, v_max: float = 1.0, omega_max: float = 1.0, heading_gain: float = 2.0):
        super().__init__()
        self.v_max, self.omega_max, self.heading_gain = v_max, omega_max, heading_gain

    def forward(self, goal_polar: Tensor) -> Tensor:
        """goal_polar ``[..., 2]`` -> command ``[..., 2]``."""
        return straight_to_goal_command(goal_polar, self.v_max, self.omega_max, self.heading_gain)


def straight_controller(**kwargs) -> TensorDictModule:
    """A controller writing ``("navigator", "action")`` from the navigator's goal_polar."""
    return TensorDictModule(
        StraightToGoal(**kwargs),
        in_keys=[("navigator", "observation", "goal_polar")],
        out_keys=[("navigator", "action")],
    )
