"""The batched world: collisions and LIDAR scans for agents in an arena (torch only)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from torch import Tensor

from navrl.sim.geometry import boxes_outside_arena, boxes_overlap, square_half
from navrl.sim.layouts import Arena
from navrl.sim.lidar import beam_angles, corrupt_ranges, lidar_scan


@dataclass(frozen=True)
class Contacts:
    """Who touches what: ``agents [*B, N, N]`` (symmetric, false on the diagonal) and
    ``static [*B, N]`` (walls or obstacles)."""

    agents: Tensor
    static: Tensor


class World:
    """Static geometry (arena, obstacles, LIDAR beams) and the batched queries on agent states.

    ``noise_std`` (m) and ``dropout`` (probability) describe the LIDAR's imperfections: see
    :func:`~navrl.sim.lidar.corrupt_ranges`; :meth:`scan` applies them when given random draws.
    ``cull``: cast each beam only against the boxes it can hit (same readings as the dense test of
    every beam against every box; see :func:`~navrl.sim.lidar.lidar_scan`). The culled test has
    data-dependent shapes, so it runs eagerly even inside a compiled step, where the dense test
    fuses into a few kernels: a compiled scan with fewer than ``cull_compiled_min_pairs``
    (sensor, box) pairs (batch x K x boxes each sensor sees) uses the dense test, and an eager one
    with fewer than ``cull_eager_min_pairs`` (where the cull's fixed cost of a few dozen small ops
    exceeds what it saves). ``cull_compiled_rays``: the cull's walls, pair geometry and slab tests
    run as compiled kernels (same readings; the caller checks that torch.compile can build here) in
    scans of at least ``cull_compiled_rays_min_pairs`` pairs.
    """

    def __init__(
        self,
        arena: Arena,
        n_beams: int,
        max_range: float,
        dtype: torch.dtype = torch.float32,
        device: torch.device | str = "cpu",
        noise_std: float = 0.0,
        dropout: float = 0.0,
        cull: bool = True,
        cull_compiled_min_pairs: int = 0,
        cull_eager_min_pairs: int = 0,
        cull_compiled_rays: bool = False,
        cull_compiled_rays_min_pairs: int = 0,
    ) -> None:
        self.arena = arena
        self.cull = bool(cull)
        self.cull_compiled_rays = bool(cull_compiled_rays)
        self.cull_compiled_rays_min_pairs = int(cull_compiled_rays_min_pairs)
        self.cull_compiled_min_pairs = int(cull_compiled_min_pairs)
        self.cull_eager_min_pairs = int(cull_eager_min_pairs)
        self.max_range = float(max_range)
        self.noise_std, self.dropout = float(noise_std), float(dropout)
        angles = beam_angles(n_beams, dtype=dtype, device=device)
        self.beam_cos, self.beam_sin = torch.cos(angles), torch.sin(angles)

    def contacts(self, pose: Tensor, half_size: Tensor, present: Tensor | None = None) -> Contacts:
        """Collisions of square agents: pose ``[*B, N, 3]``, half_size ``[*B, N]`` (m); agents with
        ``present [*B, N]`` False have left the world and touch nothing."""
        xy, th, half = pose[..., :2], pose[..., 2], square_half(half_size)
        pair = boxes_overlap(xy, th, half, xy, th, half)
        n = pose.shape[-2]
        pair &= ~torch.eye(n, dtype=torch.bool, device=pose.device)
        static = boxes_outside_arena(xy, th, half, self.arena.half)
        obs = self.arena.obstacles
        if obs.count:
            batch = pose.shape[:-2]
            static |= boxes_overlap(
                xy,
                th,
                half,
                obs.center.expand(*batch, -1, -1),
                obs.angle.expand(*batch, -1),
                obs.half.expand(*batch, -1, -1),
            ).any(-1)
        if present is not None:
            pair = pair & present[..., :, None] & present[..., None, :]
            static = static & present
        return Contacts(pair, static)

    def culls(self, pairs: int, compiling: bool) -> bool:
        """Whether a scan of ``pairs`` (sensor, box) pairs uses the culled test, inside a compiled
        caller (``compiling``) or eagerly (see the class docstring)."""
        least = self.cull_compiled_min_pairs if compiling else self.cull_eager_min_pairs
        return self.cull and pairs >= least

    def boxes_seen(self, n_agents: int) -> int:
        """Boxes each sensor's scan tests among ``n_agents`` agents: the others, then the obstacles."""
        return n_agents - 1 + self.arena.obstacles.count

    @property
    def noisy(self) -> bool:
        """Whether the LIDAR corrupts its readings (noise_std > 0 or dropout > 0)."""
        return self.noise_std > 0 or self.dropout > 0

    def scan(
        self,
        pose: Tensor,
        half_size: Tensor,
        n_sensors: int,
        present: Tensor | None = None,
        normal: Tensor | None = None,
        uniform: Tensor | None = None,
    ) -> Tensor:
        """LIDAR of the first ``n_sensors`` agents: pose ``[*B, N, 3]`` -> ``[*B, K, n_beams]`` (m).

        Each sensor sees every other agent's square, the walls and the obstacles, not itself, nor
        agents with ``present [*B, N]`` False (they have left the world). With a noisy LIDAR,
        ``normal`` / ``uniform`` ``[*B, K, n_beams]`` are the standard normal / U[0, 1) draws of
        :func:`~navrl.sim.lidar.corrupt_ranges` (needed for noise_std > 0 / dropout > 0).
        """
        n = pose.shape[-2]
        batch = pose.shape[:-2]
        others = _others_index(n, n_sensors, pose.device)  # [K, N-1]
        center = pose[..., others, :2]  # [*B, K, N-1, 2]
        angle = pose[..., others, 2]
        half = square_half(half_size[..., others])
        visible = None if present is None else present[..., others]
        obs = self.arena.obstacles
        if obs.count:
            shape = (*batch, n_sensors, obs.count)
            center = torch.cat((center, obs.center.expand(*shape, 2)), -2)
            angle = torch.cat((angle, obs.angle.expand(*shape)), -1)
            half = torch.cat((half, obs.half.expand(*shape, 2)), -2)
            if visible is not None:
                visible = torch.cat((visible, visible.new_ones(shape)), -1)
        noisy = self.noisy
        pairs = math.prod(center.shape[:-1])  # shapes are static under compile, so is this choice
        cull = self.culls(pairs, torch.compiler.is_compiling())
        compiled_rays = cull and self.cull_compiled_rays and pairs >= self.cull_compiled_rays_min_pairs
        ranges = lidar_scan(
            pose[..., :n_sensors, :],
            center,
            angle,
            half,
            self.beam_cos,
            self.beam_sin,
            self.arena.half,
            math.inf if noisy else self.max_range,  # noise goes on before the clip
            visible,
            cull,
            compiled_rays,
        )
        if not noisy:
            return ranges
        return corrupt_ranges(ranges, self.max_range, self.noise_std, self.dropout, normal, uniform)


_OTHERS_CACHE: dict[tuple[int, int, str], Tensor] = {}


def _others_index(n: int, k: int, device: torch.device) -> Tensor:
    """Row i lists every agent index except i, for the first k agents: ``[k, n-1]`` (long)."""
    if torch.compiler.is_compiling():  # traced into the kernel (a cache lookup would be guarded on)
        return _others(n, k, device)
    key = (n, k, str(device))
    if key not in _OTHERS_CACHE:
        _OTHERS_CACHE[key] = _others(n, k, device)
    return _OTHERS_CACHE[key]


def _others(n: int, k: int, device: torch.device) -> Tensor:
    # Column j of row i is j, or j + 1 from the diagonal on: no data-dependent shapes.
    j = torch.arange(n - 1, device=device)
    return j + (j >= torch.arange(k, device=device)[:, None])
