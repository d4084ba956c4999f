"""The batched 2D world: kinematics, footprints, collisions, LIDAR, layouts. Imports torch only."""

from navrl.sim.geometry import (
    box_corners,
    boxes_outside_arena,
    boxes_overlap,
    polar,
    to_local_frame,
    wrap_angle,
)
from navrl.sim.kinematics import clip_commands, heading_command, unicycle_step
from navrl.sim.layouts import Arena, LayoutError, Obstacles
from navrl.sim.lidar import beam_angles, lidar_scan
from navrl.sim.world import Contacts, World

__all__ = [
    "Arena",
    "Contacts",
    "LayoutError",
    "Obstacles",
    "World",
    "beam_angles",
    "box_corners",
    "boxes_outside_arena",
    "boxes_overlap",
    "clip_commands",
    "heading_command",
    "lidar_scan",
    "polar",
    "to_local_frame",
    "unicycle_step",
    "wrap_angle",
]
