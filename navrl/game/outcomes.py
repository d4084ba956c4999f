"""Episode outcomes and per-robot records, accumulated step by step over a whole batch.

The one place that decides how a robot-episode ended (success, collision, timeout, aborted): the
evaluation runner, the in-training evaluation and the studies all count through
:class:`EpisodeTracker`. One record per (row, navigator): outcome, travel time (simulated s), path
length (m), the start-goal straight distance (m) and the minimum separation to any other agent (m).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

RUNNING, SUCCESS, COLLISION, TIMEOUT, ABORTED = 0, 1, 2, 3, 4
OUTCOMES = ("running", "success", "collision", "timeout", "aborted")

__all__ = [
    "ABORTED",
    "COLLISION",
    "OUTCOMES",
    "RUNNING",
    "SUCCESS",
    "TIMEOUT",
    "EpisodeRecords",
    "EpisodeTracker",
    "separation",
]


@dataclass
class EpisodeRecords:
    """Flat per-robot arrays ``[R]`` (numpy), ``row`` and ``agent`` say where each came from."""

    outcome: np.ndarray  # int, codes of OUTCOMES
    travel_time: np.ndarray  # s until the outcome
    path_length: np.ndarray  # m driven until the outcome
    straight_distance: np.ndarray  # m from start to goal centre
    min_separation: np.ndarray  # m, min over the episode of (centre distance - both half sizes)
    row: np.ndarray
    agent: np.ndarray

    def __len__(self) -> int:
        return int(self.outcome.shape[0])


def separation(pose: Tensor, half: Tensor, k: int, present: Tensor) -> Tensor:
    """Clearance ``[B, K]`` (m) of each navigator to its nearest other agent: centre distance minus
    both half sizes (the gap between the footprints' inscribed circles; < 0 only when touching).

    pose ``[B, N, 3]``, half ``[B, N]``, present ``[B, N]`` bool (agents still in the world).
    """
    xy = pose[..., :2]
    d = torch.cdist(xy[:, :k], xy) - half[:, :k, None] - half[:, None, :]
    n = pose.shape[1]
    self_mask = torch.eye(k, n, dtype=torch.bool, device=pose.device)
    d = d.masked_fill(self_mask | ~present[:, None, :], torch.inf)
    return d.amin(-1)


class EpisodeTracker:
    """Accumulates outcomes, travel time, path length and min separation of K navigators in B rows.

    ``update`` takes the state after one step of ``dt`` s: pose ``[B, N, 3]``, per-robot flags
    ``arrived`` / ``collided`` ``[B, K]`` (events of this step), row flags ``done`` / ``truncated``
    ``[B]`` and ``active [B, N]`` (False for adversaries removed from the world; a navigator that
    turns inactive with no event of its own is *aborted*). A robot's record freezes at its outcome.
    """

    def __init__(self, pose: Tensor, goal: Tensor, half: Tensor, dt: float, adversary_from: int) -> None:
        b, k = goal.shape[:2]
        self.k, self.dt, self.adv_from = k, float(dt), adversary_from
        self.half = half
        self.prev_xy = pose[:, :k, :2].clone()
        self.straight = torch.linalg.vector_norm(pose[:, :k, :2] - goal, dim=-1)
        dev = pose.device
        self.outcome = torch.zeros(b, k, dtype=torch.int64, device=dev)
        self.steps = torch.zeros(b, k, dtype=torch.int64, device=dev)
        self.path = torch.zeros(b, k, dtype=pose.dtype, device=dev)
        present = torch.ones(pose.shape[:2], dtype=torch.bool, device=dev)
        self.min_sep = separation(pose, half, k, present)

    def _present(self, active: Tensor) -> Tensor:
        # Stopped navigators stay in the world as obstacles; inactive adversaries were removed.
        present = torch.ones_like(active)
        present[:, self.adv_from :] = active[:, self.adv_from :]
        return present

    def update(
        self,
        pose: Tensor,
        arrived: Tensor,
        collided: Tensor,
        done: Tensor,
        truncated: Tensor,
        active: Tensor,
        half: Tensor | None = None,
    ) -> None:
        """Takes one step (shapes in the class docstring)."""
        if half is not None:
            self.half = half
        k = self.k
        running = self.outcome == RUNNING
        xy = pose[:, :k, :2]
        self.path += torch.linalg.vector_norm(xy - self.prev_xy, dim=-1) * running
        self.prev_xy = xy.clone()
        self.steps += running.to(self.steps.dtype)
        sep = separation(pose, self.half, k, self._present(active))
        self.min_sep = torch.where(running, torch.minimum(self.min_sep, sep), self.min_sep)
        outcome = torch.where(collided, COLLISION, torch.where(arrived, SUCCESS, RUNNING))
        left = ~active[:, :k] & (outcome == RUNNING)
        outcome = torch.where(left, ABORTED, outcome)
        ended = (outcome == RUNNING) & done[:, None]
        outcome = torch.where(ended, torch.where(truncated[:, None], TIMEOUT, ABORTED), outcome)
        self.outcome = torch.where(running, outcome, self.outcome)

    @property
    def finished(self) -> Tensor:
        """bool ``[B, K]``: robots with an outcome."""
        return self.outcome != RUNNING

    def extra_time(self, goal_radius: float, v_ref: float) -> Tensor:
        """Travel time (s) beyond the straight-line bound ``max(d - goal_radius, 0) / v_ref`` of
        every robot ``[B, K]`` (navrl-eval's extra time, navrl/evaluation/metrics.py)."""
        bound = (self.straight - goal_radius).clamp_min(0.0) / v_ref
        return self.steps.to(self.straight.dtype) * self.dt - bound

    def records(self, scored: Tensor | None = None) -> EpisodeRecords:
        """Records of the robots in ``scored [K]`` (all by default); robots still running count as
        timeouts (the loop stopped at the time limit)."""
        b, k = self.outcome.shape
        scored = torch.ones(k, dtype=torch.bool) if scored is None else scored.cpu()
        outcome = self.outcome.masked_fill(self.outcome == RUNNING, TIMEOUT)
        rows = torch.arange(b)[:, None].expand(b, k)
        agents = torch.arange(k)[None].expand(b, k)

        def flat(t: Tensor) -> np.ndarray:
            return t.detach().cpu()[:, scored].reshape(-1).numpy()

        return EpisodeRecords(
            outcome=flat(outcome),
            travel_time=flat(self.steps.to(torch.float64) * self.dt),
            path_length=flat(self.path.to(torch.float64)),
            straight_distance=flat(self.straight.to(torch.float64)),
            min_separation=flat(self.min_sep.to(torch.float64)),
            row=flat(rows),
            agent=flat(agents),
        )
