"""Scripted adversaries: batched, hand-written strategies with the adversary action interface.

Each reads the privileged state (exact positions and velocities, no perception noise) and writes
``("adversary", "action")`` ``[B, M, 2]`` (v m/s, omega rad/s), like a learned adversary actor, so
that the same module drives adversaries in evaluation and in training rows (see :class:`OpponentMix`).

Strategies (agents ordered navigators first; the protagonist is agent 0):
- ``pursuit``: pure pursuit, head for where the protagonist is.
- ``lead``: interception, head for where the protagonist will be if it keeps its velocity (the
  earliest point reachable at the adversary's speed, looked ahead at most ``lead_horizon`` s).
- ``blocker``: a goalkeeper line, each adversary holds a point on the protagonist-goal line
  ``guard_distance`` from the goal (spread ``guard_spacing`` sideways), and charges the protagonist
  once it comes within ``charge_radius``.
- ``still``: a person standing in the way.
- ``walker``: crossing traffic that ignores the robot: it walks straight on along the heading it
  has (omega 0). Adversaries start facing the protagonist's start, so walkers converge on where the
  robot was, from the paradigm's directions, as other robots converge on the centre of a circle swap.

Held out (HELD_OUT_STRATEGIES: no shipped recipe trains against them; conf/suite/heldout.yaml):
- ``ambush``: waits where it stands, turning to face the protagonist, until the protagonist comes
  within ``ambush_radius``; then intercepts it (as ``lead``) at full speed.
- ``cutoff``: intercepts the protagonist's intended path, not its velocity: it heads for where
  the protagonist would be driving straight at its goal at the navigator's top speed.
- ``zigzag``: pursuit along a weaving heading, offset from the protagonist's bearing by
  ``zigzag_angle * sin(2 pi d / zigzag_wavelength)`` where d is its distance to the protagonist.
- ``team``: a mixed team, adversary j plays pursuit, lead, blocker (j mod 3).
- ``shadow``: a person who keeps stepping into the robot's way: each adversary holds a point
  ``shadow_distance`` ahead of the protagonist on its line to the goal (spread ``guard_spacing``
  sideways), a goalkeeper post that moves with the robot.
- ``pincer``: a flank attack: adversary j heads for its slot on a ring of ``pincer_radius`` around
  the protagonist, at the protagonist's heading + pi/2 + 2 pi j / M (the first on its left), and
  charges (as ``lead``) once inside the ring.
- ``orbit``: circles the protagonist: each adversary aims at the point ``orbit_radius`` from the
  protagonist, ``orbit_sweep`` round the ring from its own bearing (even-numbered ones
  anticlockwise, odd ones clockwise), so it spirals in and then keeps crossing the robot's way.
- ``mirror``: walks to meet the protagonist at its goal: heads for the protagonist's reflection
  through the goal (spread ``guard_spacing`` sideways), which reaches the goal when the protagonist
  does; it walks away first when the robot is far and turns back as it comes, and charges (as
  ``blocker``) once the robot is within ``charge_radius``.
- ``procedural``: a continuous family (``opponents.procedural``) rather than one script: each
  adversary of each row draws its own constants and holds a post ``lead_time`` s ahead of the
  protagonist along a blend of its velocity and its straight line to the goal (``goal_weight``),
  shifted ``ahead`` along the goal line and ``flank`` sideways, charging once within
  ``charge_radius``; a ``wait_share`` of them stand still until the protagonist is within
  ``wait_radius``. The draws come from a hash of the row's goal and ``opponent_draw``, so they are
  fixed for an episode and differ between rows in evaluation too (where every row's
  ``opponent_draw`` is 0.5): the suite's ``procedural_1.0`` is its randomised set.

Every strategy drives at ``v_max(tau)`` of the row (the env clips to it anyway); training rows
scale that by ``speed_scale`` drawn per row (``("state", "opponent_draw")``).
"""

from __future__ import annotations

import functools
import math

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torch import Tensor

from navrl.config.schema import POOL_CODE_BASE, SCRIPTED_STRATEGIES, EnvConfig, OpponentConfig
from navrl.game.aggressiveness import aggressiveness
from navrl.sim import heading_command
from navrl.sim.geometry import wrap_angle

ADV = "adversary"
STATE_KEYS = [
    ("state", "pose"),
    ("state", "velocity"),
    ("state", "goal"),
    ("state", "tau"),
    ("state", "opponent"),
    ("state", "opponent_draw"),
]


def steer_towards(pose: Tensor, target: Tensor, speed: Tensor, omega_max: float, gain: float = 2.0) -> Tensor:
    """Unicycle command ``[*B, M, 2]`` that turns ``pose [*B, M, 3]`` towards ``target [*B, M, 2]``
    (m) with a proportional heading gain and drives at ``speed [*B, M]`` (m/s) scaled by cos^2 of
    the heading error (0 when facing away: it turns in place first)."""
    delta = target - pose[..., :2]
    error = wrap_angle(torch.atan2(delta[..., 1], delta[..., 0]) - pose[..., 2])
    return heading_command(error, speed, omega_max, gain)


def intercept_point(
    chaser: Tensor, target: Tensor, target_velocity: Tensor, speed: Tensor, horizon: float
) -> Tensor:
    """Where a chaser at ``chaser [*B, M, 2]`` moving at ``speed [*B, M]`` m/s meets a target at
    ``target [*B, M, 2]`` moving with ``target_velocity [*B, M, 2]`` m/s: the earliest t in
    [0, horizon] s with |target + v t - chaser| = speed t (horizon when it cannot catch up)."""
    d = target - chaser
    a = (target_velocity * target_velocity).sum(-1) - speed**2
    b = 2 * (d * target_velocity).sum(-1)
    c = (d * d).sum(-1)
    disc = (b * b - 4 * a * c).clamp_min(0.0)
    root = disc.sqrt()
    # a < 0 (chaser faster): the positive root is (-b - root) / (2a); a ~ 0: the linear case.
    safe_a = torch.where(a.abs() < 1e-6, torch.full_like(a, -1e-6), a)
    t_quad = (-b - root) / (2 * safe_a)
    t_quad = torch.where((a > 0) & (t_quad < 0), (-b + root) / (2 * safe_a), t_quad)
    t_lin = torch.where(b < 0, -c / b.clamp(max=-1e-9), torch.full_like(b, horizon))
    t = torch.where(a.abs() < 1e-6, t_lin, t_quad)
    t = torch.where(torch.isfinite(t) & (t >= 0), t, torch.full_like(t, horizon)).clamp(0.0, horizon)
    return target + target_velocity * t[..., None]


def row_uniforms(goal: Tensor, draw: Tensor, m: int, n: int) -> Tensor:
    """``n`` uniforms in [0, 1) per adversary ``[*B, m, n]``, a deterministic hash of each row's goal
    ``[*B, 2]`` (m, at mm resolution) and ``draw [*B]``: fixed within an episode, different
    between rows and between adversaries, on any device."""
    mask = 0xFFFFFFFF
    cells = (goal * 1000).round().long()
    seed = cells[..., 0] * 73856093 ^ cells[..., 1] * 19349663 ^ (draw * 2**24).long() * 83492791
    j = torch.arange(m, device=goal.device)[:, None] * 2654435761
    k = torch.arange(n, device=goal.device) * 40503
    x = (seed[..., None, None] + j + k) & mask
    for _ in range(2):  # two rounds of a 32-bit integer mix (multiply, xor-shift)
        x = ((x ^ (x >> 16)) * 0x45D9F3B) & mask
    x = x ^ (x >> 16)
    return x.to(goal.dtype) / 2.0**32


def pick_per_row(commands: Tensor, column: Tensor) -> Tensor:
    """Each row's own strategy: commands ``[B, M, S, 2]``, column ``[B]`` (long) -> ``[B, M, 2]``."""
    pick = column[..., None, None, None].expand(*commands.shape[:-2], 1, 2)
    return commands.gather(-2, pick).squeeze(-2)


class ScriptedAdversary(TensorDictModuleBase):
    """Every adversary of every row plays one scripted strategy (or, with ``strategy=None``, the
    strategy coded in ``("state", "opponent")``: 1 + its index in SCRIPTED_STRATEGIES; 0 rows get
    pursuit). ``speed_from_draw``: scale each row's v_max(tau) by ``opponent.speed_scale`` at the
    row's draw (training), else drive at v_max(tau) (evaluation); ``among``: the strategies that
    rows may be coded with (only those are computed)."""

    def __init__(
        self,
        env: EnvConfig,
        n_navigators: int = 1,
        strategy: str | None = None,
        speed_from_draw: bool = False,
        among: tuple[str, ...] = SCRIPTED_STRATEGIES,
    ) -> None:
        super().__init__()
        for name in (strategy, *among):
            if name is not None and name not in SCRIPTED_STRATEGIES:
                raise ValueError(f"unknown scripted strategy {name!r}; allowed {list(SCRIPTED_STRATEGIES)}")
        self.env, self.k, self.strategy, self.speed_from_draw = env, n_navigators, strategy, speed_from_draw
        # Rows coded with a strategy outside ``among`` fall back to its first (never drawn there).
        self.among = tuple(among)
        column_of = torch.zeros(len(SCRIPTED_STRATEGIES), dtype=torch.long)
        for i, name in enumerate(self.among):
            column_of[SCRIPTED_STRATEGIES.index(name)] = i
        self.register_buffer("_column_of", column_of, persistent=False)
        self.in_keys = list(STATE_KEYS)
        self.out_keys = [(ADV, "action")]

    @property
    def opponents(self) -> OpponentConfig:
        """The strategies' constants."""
        return self.env.opponents

    def commands(self, state: TensorDictBase, strategies: tuple[str, ...] = SCRIPTED_STRATEGIES) -> Tensor:
        """Commands ``[B, M, len(strategies), 2]`` of each named strategy for every adversary (only
        those are computed); a ``max_speed`` ``[B, M]`` (m/s) entry in ``state`` sets each
        adversary's speed in place of v_max(tau)."""
        oc, k = self.opponents, self.k
        pose, velocity, goal = state["pose"], state["velocity"], state["goal"][..., 0, :]
        tau, draw = state["tau"].squeeze(-1), state["opponent_draw"].squeeze(-1)
        adv = pose[..., k:, :]
        m = adv.shape[-2]
        if "max_speed" in state.keys():  # [*B, M] m/s per adversary: a planner's guess of each one
            speed = state["max_speed"]
        else:
            speed = aggressiveness(tau, self.env.aggressiveness, check=False).max_speed
            if self.speed_from_draw:
                low, high = oc.speed_scale
                speed = speed * (low + (high - low) * draw)
            speed = speed[..., None].expand(*speed.shape, m)
        robot = pose[..., :1, :2].expand_as(adv[..., :2])
        omega_max = self.env.limits.adversary_omega_max
        # Strategies built from others (team, ambush, pincer) and the shared geometry below are
        # cached for this call: each is computed once however many strategies ask for it.
        once = functools.cache

        @once
        def robot_distance() -> Tensor:  # [*B, M] m from each adversary to the protagonist
            return torch.linalg.vector_norm(adv[..., :2] - robot, dim=-1)

        @once
        def towards_goal() -> Tensor:  # [*B, 2] unit vector from the protagonist to its goal
            to_goal = goal - pose[..., 0, :2]
            return to_goal / torch.linalg.vector_norm(to_goal, dim=-1, keepdim=True).clamp_min(1e-6)

        @once
        def across_goal() -> Tensor:  # [*B, 2] towards_goal turned +90 deg (the robot's left)
            along = towards_goal()
            return torch.stack((-along[..., 1], along[..., 0]), -1)

        @once
        def intended_velocity() -> Tensor:  # [*B, M, 2] m/s: straight at the goal at top speed
            return (towards_goal() * self.env.limits.navigator_v_max)[..., None, :].expand_as(robot)

        @once
        def facing_robot() -> Tensor:  # [*B, M, 2] stand still, turning towards the protagonist
            return steer_towards(adv, robot, torch.zeros_like(speed), omega_max)

        @once
        def pursuit() -> Tensor:
            return steer_towards(adv, robot, speed, omega_max)

        @once
        def robot_velocity() -> Tensor:  # [*B, M, 2] m/s, the protagonist's velocity vector
            heading = pose[..., 0, 2]
            moving = velocity[..., 0, :1] * torch.stack((heading.cos(), heading.sin()), -1)
            return moving[..., None, :].expand_as(robot)

        @once
        def lead() -> Tensor:
            target = intercept_point(adv[..., :2], robot, robot_velocity(), speed, oc.lead_horizon)
            return steer_towards(adv, target, speed, omega_max)

        offsets = (torch.arange(m, device=pose.device, dtype=pose.dtype) - (m - 1) / 2) * oc.guard_spacing

        def hold(post: Tensor, charge: Tensor) -> Tensor:
            """Drive to ``post`` [*B, M, 2] slowing on arrival and facing the robot there; rows of
            ``charge`` [*B, M] head for the robot at full speed instead."""
            target = torch.where(charge[..., None], robot, post)
            # Hold the post: slow down on arrival instead of circling it.
            to_post = torch.linalg.vector_norm(target - adv[..., :2], dim=-1)
            hold_speed = torch.where(charge, speed, speed.minimum(oc.arrive_gain * to_post))
            # On its post it faces the protagonist rather than spinning about the post.
            at_post = (to_post < oc.post_tolerance)[..., None]
            return steer_towards(adv, torch.where(at_post, robot, target), hold_speed, omega_max)

        @once
        def blocker() -> Tensor:
            # Goalkeeper line: guard_distance from the goal towards the robot (never past half the way).
            to_robot = pose[..., 0, :2] - goal
            gap = torch.linalg.vector_norm(to_robot, dim=-1, keepdim=True).clamp_min(1e-6)
            along = to_robot / gap
            side = torch.stack((-along[..., 1], along[..., 0]), -1)
            g_low, g_high = oc.guard_distance
            guard = (g_low + (g_high - g_low) * draw)[..., None].minimum(0.5 * gap)
            post = (goal + along * guard)[..., None, :] + offsets[:, None] * side[..., None, :]
            return hold(post, robot_distance() < oc.charge_radius)

        def still() -> Tensor:  # a person standing in the way
            return adv.new_zeros(*adv.shape[:-1], 2)

        def walker() -> Tensor:  # crossing traffic: straight on, whatever the robot does
            return torch.stack((speed, torch.zeros_like(speed)), -1)

        def ambush() -> Tensor:  # waits facing the robot, intercepts once it is near
            near = robot_distance() < oc.ambush_radius
            return torch.where(near[..., None], lead(), facing_robot())

        def cutoff() -> Tensor:  # intercepts the robot's straight line to its goal
            target = intercept_point(adv[..., :2], robot, intended_velocity(), speed, oc.lead_horizon)
            return steer_towards(adv, target, speed, omega_max)

        def zigzag() -> Tensor:  # pursuit on a weaving heading
            delta = robot - adv[..., :2]
            distance = torch.linalg.vector_norm(delta, dim=-1)
            weave = oc.zigzag_angle * torch.sin(2 * math.pi * distance / oc.zigzag_wavelength)
            bearing = torch.atan2(delta[..., 1], delta[..., 0]) + weave
            return heading_command(wrap_angle(bearing - adv[..., 2]), speed, omega_max, 2.0)

        def team() -> Tensor:  # adversary j plays pursuit, lead, blocker (j mod 3)
            roles = torch.stack((pursuit(), lead(), blocker()), dim=-2)  # [*B, M, 3, 2]
            role = (torch.arange(m, device=pose.device) % 3)[:, None, None].expand(m, 1, 2)
            return roles.gather(-2, role.expand(*roles.shape[:-2], 1, 2)).squeeze(-2)

        def shadow() -> Tensor:  # a goalkeeper post shadow_distance ahead of the robot, moving with it
            ahead = pose[..., 0, :2] + towards_goal() * oc.shadow_distance
            post = ahead[..., None, :] + offsets[:, None] * across_goal()[..., None, :]
            return hold(post, torch.zeros_like(speed, dtype=torch.bool))

        def pincer() -> Tensor:  # flank slots around the robot, then a charge from inside the ring
            j = torch.arange(m, device=pose.device, dtype=pose.dtype)
            angle = pose[..., :1, 2] + math.pi / 2 + 2 * math.pi * j / m  # [*B, M]
            slot = robot + oc.pincer_radius * torch.stack((angle.cos(), angle.sin()), -1)
            inside = robot_distance() < oc.pincer_radius
            return torch.where(inside[..., None], lead(), steer_towards(adv, slot, speed, omega_max))

        def procedural() -> Tensor:  # one post per adversary from its own draw of the family
            pc = oc.procedural
            u = row_uniforms(goal, draw, m, 7).unbind(-1)  # each [*B, M]

            def drawn(bounds: list[float], x: Tensor) -> Tensor:
                return bounds[0] + (bounds[1] - bounds[0]) * x

            weight = drawn(pc.goal_weight, u[1])[..., None]
            aim = (1 - weight) * robot_velocity() + weight * intended_velocity()
            post = (
                robot
                + drawn(pc.lead_time, u[0])[..., None] * aim
                + drawn(pc.ahead, u[2])[..., None] * towards_goal()[..., None, :]
                + drawn(pc.flank, u[3])[..., None] * across_goal()[..., None, :]
            )
            command = hold(post, robot_distance() < drawn(pc.charge_radius, u[4]))
            waiting = (u[5] < pc.wait_share) & (robot_distance() > drawn(pc.wait_radius, u[6]))
            return torch.where(waiting[..., None], facing_robot(), command)

        def orbit() -> Tensor:
            bearing = adv[..., :2] - robot
            sign = 1.0 - 2.0 * (torch.arange(m, device=pose.device) % 2).to(pose.dtype)  # +, -, +, ...
            angle = torch.atan2(bearing[..., 1], bearing[..., 0]) + sign * oc.orbit_sweep
            target = robot + oc.orbit_radius * torch.stack((angle.cos(), angle.sin()), -1)
            return steer_towards(adv, target, speed, omega_max)

        def mirror() -> Tensor:
            reflection = 2 * goal - pose[..., 0, :2]
            target = reflection[..., None, :] + offsets[:, None] * across_goal()[..., None, :]
            return hold(target, robot_distance() < oc.charge_radius)

        by_name = {
            "pursuit": pursuit,
            "lead": lead,
            "blocker": blocker,
            "still": still,
            "walker": walker,
            "ambush": ambush,
            "cutoff": cutoff,
            "zigzag": zigzag,
            "team": team,
            "shadow": shadow,
            "pincer": pincer,
            "procedural": procedural,
            "orbit": orbit,
            "mirror": mirror,
        }
        return torch.stack([by_name[s]() for s in strategies], dim=-2)

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        """td -> td with ``("adversary", "action")`` ``[B, M, 2]``."""
        if self.strategy is not None:
            action = self.commands(td["state"], (self.strategy,))[..., 0, :]
        else:
            # Only the strategies rows can be coded with are computed; rows that are not scripted
            # (learned, pooled) take the first column, which callers ignore.
            code = (td["state", "opponent"].squeeze(-1) - 1).clamp(0, len(SCRIPTED_STRATEGIES) - 1)  # [B]
            column = self._column_of.to(code.device)[code]
            action = pick_per_row(self.commands(td["state"], self.among), column)
        td.set((ADV, "action"), action)
        return td


class OpponentMix(TensorDictModuleBase):
    """Runs after the learned adversary actor: rows whose ``("state", "opponent")`` codes a scripted
    strategy (1 .. POOL_CODE_BASE - 1) get the strategy's actions instead (the learned actor's
    log-probs stay, but those rows are left out of the adversary loss: see PPOLearner.mark_valid)."""

    def __init__(self, env: EnvConfig, n_navigators: int = 1) -> None:
        super().__init__()
        self.scripted = ScriptedAdversary(
            env, n_navigators, None, speed_from_draw=True, among=tuple(env.opponents.strategies)
        )
        self.in_keys = [*STATE_KEYS, (ADV, "action")]
        self.out_keys = [(ADV, "action")]

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        """td with learned ``("adversary", "action")`` -> td with scripted rows replaced."""
        learned = td.get((ADV, "action"))
        scripted = self.scripted(td.select(*STATE_KEYS).clone(False)).get((ADV, "action"))
        code = td["state", "opponent"]
        use = ((code > 0) & (code < POOL_CODE_BASE))[..., None]  # [B, 1, 1]: the scripted rows
        td.set((ADV, "action"), torch.where(use, scripted.to(learned.dtype), learned))
        return td
