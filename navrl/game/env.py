"""The Markov game as a batched torchrl multi-agent ``EnvBase``."""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torch import Tensor
from torchrl.envs import EnvBase

from navrl.config.schema import (
    PARADIGMS,
    POOL_CODE_BASE,
    RING_JITTER,
    SCRIPTED_STRATEGIES,
    GameConfig,
    validate,
)
from navrl.game.aggressiveness import aggressiveness
from navrl.game.dynamics import GameDynamics
from navrl.game.observations import adversary_view_size, goal_polar
from navrl.game.rewards import ADVERSARY_TERMS, NAVIGATOR_TERMS
from navrl.game.specs import make_specs
from navrl.game.toolchain import compile_blocker, compile_usable
from navrl.runtime import tune_allocator
from navrl.sim import Arena, Obstacles, World
from navrl.sim.layouts import (
    BLOCKING,
    AdversarialLayout,
    circle,
    sample_adversarial,
    sample_random,
    sample_ring,
    swap6,
)
from navrl.sim.rows import for_any_rows

NAV, ADV = "navigator", "adversary"


def observe_placed(rows: tuple, dynamics: GameDynamics) -> dict[str, Tensor]:
    """``dynamics.reset_observations(*rows)``, the row tensors first (see navrl.sim.rows)."""
    return dynamics.reset_observations(*rows)


class NavigationGame(EnvBase):
    """Navigators (LIDAR robots) among adversaries (privileged, noisy view) in a walled arena.

    Agents are ordered navigators first (K of them), then adversaries (M; 0 in the multi-robot
    layouts). Each env row has its own paradigm (chasing / blocking / crossing) and tau; setting
    :attr:`tau` takes effect at each row's next reset.

    Specs (B = num_envs, F = LIDAR frames, R = beams, N = K + M):
        ("navigator", "observation", "lidar")       [B, K, F, R]  m, oldest frame first
        ("navigator", "observation", "velocity")    [B, K, 2]     (v m/s, omega rad/s)
        ("navigator", "observation", "goal_polar")  [B, K, 2]     (m, rad in (-pi, pi])
        ("navigator", "action")                     [B, K, 2]     box [v_min, v_max] x [-w, w]
        ("navigator", "reward" | "done" | "terminated" | "truncated")  [B, K, 1]
        ("navigator", "info", term)                 [B, K, 1]     progress, goal, collision,
                                                                  angular; arrived, collided (bool)
        ("adversary", "observation", "agents")      [B, M, V, 2]  others' noisy positions in the
                                                                  adversary's frame, protagonist first;
                                                                  V = N-1, or 1 + env.adversary_neighbors
                                                                  (the nearest other adversaries)
        ("adversary", "observation", "goal")        [B, M, 2]     protagonist's goal, noisy, own frame
        ("adversary", "observation", "velocity")    [B, M, 2]
        ("adversary", "action")                     [B, M, 2]     clipped to v <= v_max(tau) per row
        ("adversary", "info", term)                 [B, M, 1]     closing, hit, protagonist_progress;
                                                                  crashed (bool: touched another
                                                                  adversary, a wall or an obstacle)
        ("state", "pose" | "velocity" | "half_size" | "goal" | "tau" | "paradigm" | "active" |
         "step_count" | "opponent" | "opponent_draw" | "ring")  privileged: centralised baselines
                                                    only; ring [B, 1]: the row is a ring crossing
                                                    (random layout, scenario.ring_share);
                                                    opponent: 0 learned adversaries, 1 + index in
                                                    SCRIPTED_STRATEGIES, POOL_CODE_BASE + slot of
                                                    a pooled past snapshot (env.opponents)
        "done" | "terminated" | "truncated"         [B, 1]

    With ``env.lidar.noise_std`` / ``env.lidar.dropout`` > 0 every fresh navigator scan gets range
    noise and dropped beams (read as ``max_range``), drawn from the env's seeded generator.

    Group done flags equal the row's (torchrl resets rows, not agents); in multi-robot rows a robot
    that arrived or crashed stops, becomes a static obstacle and has ``("state", "active")`` False.
    An adversary that crashes (``env.adversary_crash="remove"``, the default) leaves the world: it
    is no longer seen or touched, its rewards are 0 and its ``("state", "active")`` is False; with
    ``"end_row"`` the crash ends the row instead.

    Example:
        >>> import navrl
        >>> env = navrl.make_env("chasing", num_envs=8, seed=0)
        >>> rollout = env.rollout(20)
        >>> rollout["next", "navigator", "observation", "lidar"].shape
        torch.Size([8, 20, 1, 3, 360])
    """

    batch_locked = True

    def __init__(self, cfg: GameConfig, device: str | torch.device | None = None) -> None:
        validate(cfg)
        if cfg.env.tune_allocator:
            tune_allocator()  # a process setting: every process that steps an env builds one here
        device = torch.device(device if device is not None else cfg.device)
        super().__init__(device=device, batch_size=torch.Size([cfg.num_envs]))
        self.cfg = cfg
        sc, ec = cfg.scenario, cfg.env
        self.n_navigators = 1 if sc.layout == "adversarial" else sc.n_navigators
        self.n_adversaries = sc.n_adversaries if sc.layout == "adversarial" else 0
        self.n_agents = self.n_navigators + self.n_adversaries
        self.adversarial = self.n_adversaries > 0
        self.adversary_view_size = adversary_view_size(
            self.n_navigators, self.n_adversaries, ec.adversary_neighbors
        )
        self._layout = AdversarialLayout(
            goal_distance=tuple(sc.goal_distance),
            chase_radius=tuple(sc.chase_radius),
            block_radius=tuple(sc.block_radius),
            block_spread=sc.block_spread,
            cross_fraction=sc.cross_fraction,
            cross_spread=sc.cross_spread,
            wall_margin=sc.wall_margin,
            min_spacing=sc.min_spacing,
        )
        b, k, n = cfg.num_envs, self.n_navigators, self.n_agents
        f, r = ec.lidar.n_frames, ec.lidar.n_beams
        codes = torch.tensor([PARADIGMS.index(p) for p in sc.paradigms], device=device)
        buffers = {
            "paradigm": codes[torch.arange(b, device=device) % len(codes)],
            "tau": torch.full((b,), float(sc.tau), device=device),
            "_tau_active": torch.full((b,), float(sc.tau), device=device),
            "_pose": torch.zeros(b, n, 3, device=device),
            "_velocity": torch.zeros(b, n, 2, device=device),
            "_half": torch.zeros(b, n, device=device),
            "_goal": torch.zeros(b, k, 2, device=device),
            "_active": torch.ones(b, n, dtype=torch.bool, device=device),
            "_steps": torch.zeros(b, dtype=torch.int64, device=device),
            "_opponent": torch.zeros(b, dtype=torch.int64, device=device),
            "_opponent_draw": torch.full((b,), 0.5, device=device),
            "_ring": torch.zeros(b, dtype=torch.bool, device=device),
            "_scans": torch.zeros(b, k, f, r, device=device),
            "_goal_dist": torch.zeros(b, k, device=device),
            "_goal_polar": torch.zeros(b, k, 2, device=device),
            "_adv_dist": torch.zeros(b, self.n_adversaries, device=device),
            "_adv_obs_agents": torch.zeros(b, self.n_adversaries, self.adversary_view_size, 2, device=device),
            "_adv_obs_goal": torch.zeros(b, self.n_adversaries, 2, device=device),
        }
        for name, value in buffers.items():
            self.register_buffer(name, value, persistent=False)
        self._build_world(device)
        self.rng = torch.Generator(device=device)
        self._seed = cfg.seed
        self.rng.manual_seed(cfg.seed)
        for key, spec in make_specs(cfg, k, self.n_adversaries).items():
            setattr(self, key, spec)

    # -- construction helpers -------------------------------------------------------------
    def _build_world(self, device: torch.device) -> None:
        ec = self.cfg.env
        boxes = ec.arena.obstacles
        if boxes:
            obstacles = Obstacles(
                torch.tensor([[o.x, o.y] for o in boxes], device=device),
                torch.tensor([o.angle for o in boxes], device=device),
                torch.tensor([[o.half_x, o.half_y] for o in boxes], device=device),
            )
        else:
            obstacles = Obstacles.empty(device=device)
        self.world = World(
            Arena(ec.arena.size / 2, obstacles),
            ec.lidar.n_beams,
            ec.lidar.max_range,
            device=device,
            noise_std=ec.lidar.noise_std,
            dropout=ec.lidar.dropout,
            cull=ec.lidar.cull,
            cull_compiled_min_pairs=ec.lidar.cull_compiled_min_pairs,
            cull_eager_min_pairs=ec.lidar.cull_eager_min_pairs,
            # Without a toolchain the slab tests run eagerly: the same readings, slower.
            cull_compiled_rays=ec.lidar.cull_compiled_rays
            and compile_blocker(torch.device(device).type) is None,
            cull_compiled_rays_min_pairs=ec.lidar.cull_compiled_rays_min_pairs,
        )
        self.dynamics = GameDynamics(ec, self.world, self.n_navigators, self.n_adversaries)
        # The whole step (physics, LIDAR, rewards) compiles into a few fused kernels. Shapes are
        # static at first; a second batch size makes dynamo compile one shape-generic version.
        # Without a compiler toolchain the step runs eagerly (compile_usable warns once).
        compiled = ec.compile and compile_usable(device)
        self._advance = torch.compile(self.dynamics) if compiled else self.dynamics
        # Resets too, in the sampled layouts (adversarial, random), whose rows end a few at a time
        # at almost every step: they are placed and observed by kernels compiled for any row count
        # (eagerly ~60 small ops, a third of a 1024-env game step), compiled in the first steps.
        # The same draws from the env's RNG; the floats may differ from the eager ones in the last
        # bits. Fixed layouts (swap6, circle) mostly reset whole batches at once, rarely a few rows:
        # compiling there would cost seconds at some late first partial reset and save little.
        self._compiled_resets = compiled and self.cfg.scenario.layout in ("adversarial", "random")
        self._observe_placed = for_any_rows(observe_placed) if self._compiled_resets else observe_placed

    def to(self, device) -> NavigationGame:
        """Moves the env, its state and its static geometry; the RNG is re-seeded on the device."""
        device = torch.device(device)
        if device == self.device:
            return self
        super().to(device)
        self._build_world(device)
        self.rng = torch.Generator(device=device)
        self.rng.manual_seed(self._seed)
        return self

    def _set_seed(self, seed: int | None) -> None:
        if seed is None:
            seed = int(torch.empty((), dtype=torch.int64).random_().item())
        self._seed = int(seed)
        self.rng = torch.Generator(device=self.device)
        self.rng.manual_seed(self._seed)

    def set_tau(self, tau: float | Tensor) -> None:
        """Sets tau (scalar or ``[B]``, in [0, 1]); each row takes it at its next reset.

        The same happens when the tensordict given to ``step`` carries a root ``"tau"`` ``[B]`` or
        ``[B, 1]`` (clamped into [0, 1]): a policy-side buffer written there reaches envs in
        collector worker processes or on remote machines with the policy weights.
        """
        tau = torch.as_tensor(tau, dtype=self.tau.dtype, device=self.device).expand_as(self.tau)
        if torch.any((tau < 0) | (tau > 1)) or not torch.isfinite(tau).all():
            raise ValueError(f"tau must lie in [0, 1], got {tau.unique().tolist()[:8]}")
        self.tau = tau.clone()

    # -- reset ---------------------------------------------------------------------------
    def _reset_mask(self, td: TensorDictBase | None) -> Tensor:
        b = self.batch_size[0]
        if td is None:
            return torch.ones(b, dtype=torch.bool, device=self.device)
        mask = None
        for key in ("_reset", (NAV, "_reset"), (ADV, "_reset")):
            value = td.get(key, None)
            if value is not None:
                row = value.reshape(b, -1).any(-1)
                mask = row if mask is None else mask | row
        if mask is None:
            return torch.ones(b, dtype=torch.bool, device=self.device)
        return mask

    def _sizes(self, tau: Tensor) -> Tensor:
        k, m = self.n_navigators, self.n_adversaries
        nav = torch.full((tau.shape[0], k), self.cfg.env.limits.navigator_half_size, device=self.device)
        if not m:
            return nav
        adv = (aggressiveness(tau, self.cfg.env.aggressiveness).side / 2)[:, None].expand(-1, m)
        return torch.cat((nav, adv), dim=1)

    def _sample_layout(self, rows: Tensor, half: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """Start poses ``[R, N, 3]``, goals ``[R, K, 2]`` and ring-crossing flags ``[R]`` of ``rows``."""
        sc = self.cfg.scenario
        arena = self.world.arena
        everyone = torch.ones(rows.shape[0], dtype=torch.bool, device=self.device)
        compiled = self._compiled_resets
        if sc.layout == "adversarial":
            paradigm = self.paradigm[rows]
            pose, goal = sample_adversarial(self.rng, paradigm, half, arena, self._layout, everyone, compiled)
            return pose, goal, ~everyone
        if sc.layout == "swap6":
            return *swap6(half), ~everyone
        if sc.layout == "circle":
            return *circle(half, sc.circle_radius), ~everyone
        # Ring rows are drawn first (the RNG order every ring_share > 0 run has used).
        ring = (
            torch.rand(rows.shape[0], generator=self.rng, device=self.device) < sc.ring_share
            if sc.ring_share > 0
            else None
        )
        pose, goal = sample_random(
            self.rng,
            half,
            arena,
            tuple(sc.goal_distance),
            sc.wall_margin,
            sc.min_spacing,
            everyone if ring is None else ~ring,
            compiled,
        )
        if ring is None:
            return pose, goal, ~everyone
        ring_pose, ring_goal = sample_ring(
            self.rng, half, arena, tuple(sc.ring_radius), sc.wall_margin, sc.min_spacing, ring, RING_JITTER
        )
        pose = torch.where(ring[:, None, None], ring_pose, pose)
        return pose, torch.where(ring[:, None, None], ring_goal, goal), ring

    def _explicit_placement(
        self, td: TensorDictBase, rows: Tensor, half: Tensor
    ) -> tuple[Tensor, Tensor, Tensor] | None:
        pose = td.get(("state", "pose"), None)
        if pose is None:
            return None
        b, n, k = self.batch_size[0], self.n_agents, self.n_navigators
        goal = td.get(("state", "goal"), None)
        if goal is None:
            raise ValueError("an explicit ('state', 'pose') needs ('state', 'goal') [B, K, 2] too")
        given_half = td.get(("state", "half_size"), None)
        checks = [("pose", pose, (b, n, 3)), ("goal", goal, (b, k, 2))]
        if given_half is not None:
            checks.append(("half_size", given_half, (b, n)))
        for name, t, shape in checks:
            if tuple(t.shape) != shape:
                raise ValueError(f"('state', '{name}') must have shape {list(shape)}, got {list(t.shape)}")
            if not torch.isfinite(t).all():
                raise ValueError(f"('state', '{name}') holds NaN or inf")
        pose = pose.to(self.device, torch.float32)[rows]
        goal = goal.to(self.device, torch.float32)[rows]
        if given_half is not None:
            half = given_half.to(self.device, torch.float32)[rows]
            if torch.any(half <= 0):
                raise ValueError("('state', 'half_size') must be > 0 m")
        contacts = self.world.contacts(pose, half)
        clash = contacts.agents.flatten(1).any(-1) | contacts.static.any(-1)
        if clash.any():
            raise ValueError(
                f"explicit placement overlaps (agents with each other, a wall or an obstacle) in "
                f"rows {rows[clash].tolist()[:8]}: every footprint must be clear"
            )
        limit = self.world.arena.half
        outside = (goal.abs() >= limit).flatten(1).any(-1)
        if outside.any():
            raise ValueError(
                f"explicit goal outside the arena in rows {rows[outside].tolist()[:8]}:"
                f" allowed |x|, |y| < {limit} m"
            )
        return pose, goal, half

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        mask = self._reset_mask(tensordict)
        # Work on the reset rows only: a partial reset touches a few rows of a large batch.
        rows = mask.nonzero().squeeze(-1)
        if rows.numel():
            self._reset_rows(rows, tensordict)
        zeros = torch.zeros(self.batch_size[0], dtype=torch.bool, device=self.device)
        return self._output(zeros, zeros, None, None)

    def _reset_rows(self, rows: Tensor, tensordict: TensorDictBase | None) -> None:
        tau = self._draw_opponents(rows)
        # State tensors are replaced, never written in place: outputs then share them safely.
        put = self._put_rows
        put("_tau_active", rows, tau)
        half = self._sizes(tau)
        placed = self._explicit_placement(tensordict, rows, half) if tensordict is not None else None
        if placed is None:
            pose, goal, ring = self._sample_layout(rows, half)
        else:
            pose, goal, half = placed
            ring = torch.zeros_like(rows, dtype=torch.bool)
        put("_ring", rows, ring)
        put("_pose", rows, pose)
        put("_goal", rows, goal)
        put("_half", rows, half)
        put("_velocity", rows, torch.zeros_like(pose[..., :2]))
        put("_active", rows, torch.ones_like(half, dtype=torch.bool))
        put("_steps", rows, torch.zeros_like(rows))
        # The first scan (noisy with a noisy LIDAR) fills every frame of the stack.
        lidar_normal, lidar_uniform = self._lidar_draws(rows.numel())
        noise = self._noise(rows.numel()) if self.adversarial else None
        placed_rows = (pose, goal, half, tau, lidar_normal, lidar_uniform, noise)
        # As in the step: scans of many (sensor, box) pairs cull, eagerly; a compiled caller would
        # only add graph breaks around them (a 1024-row swap6 reset: 30k pairs).
        pairs = rows.numel() * self.n_navigators * self.world.boxes_seen(self.n_agents)
        observe = observe_placed if self.world.culls(pairs, compiling=True) else self._observe_placed
        seen = observe(placed_rows, self.dynamics)
        self._goal_dist[rows] = seen["goal_dist"]
        put("_goal_polar", rows, seen["goal_polar"])
        put("_scans", rows, seen["scan"].unsqueeze(-2).expand(-1, -1, self._scans.shape[-2], -1))
        if self.adversarial:
            self._adv_dist[rows] = seen["adv_dist"]
            put("_adv_obs_agents", rows, seen["adv_agents"])
            put("_adv_obs_goal", rows, seen["adv_goal"])

    @torch.no_grad()
    def load_state(self, state: TensorDictBase) -> TensorDictBase:
        """Sets every row to ``state`` ``[B]`` (entries as the env's own ``("state", ...)``: pose
        ``[B, N, 3]``, velocity ``[B, N, 2]``, goal ``[B, K, 2]``, half_size ``[B, N]``, tau ``[B, 1]``,
        active ``[B, N]``; step_count, paradigm, opponent, opponent_draw ``[B, 1]`` optional) and returns
        what it observes, shaped as a reset's output. For planners that branch running episodes:
        unlike an explicit-placement reset it keeps velocities and removed agents and checks no
        overlap (a state the env produced may end in contact); every LIDAR frame holds the current scan."""
        b, n, k = self.batch_size[0], self.n_agents, self.n_navigators
        shapes = {
            "pose": (b, n, 3),
            "velocity": (b, n, 2),
            "goal": (b, k, 2),
            "half_size": (b, n),
            "tau": (b, 1),
            "active": (b, n),
        }
        optional = {"step_count": "_steps", "paradigm": "paradigm", "opponent": "_opponent",
                    "opponent_draw": "_opponent_draw", "ring": "_ring"}  # fmt: skip
        values = {}
        for name, shape in shapes.items():
            t = state.get(name, None)
            if t is None:
                raise ValueError(f"load_state needs ('state', '{name}') {list(shape)}")
            if tuple(t.shape) != shape:
                raise ValueError(f"('state', '{name}') must have shape {list(shape)}, got {list(t.shape)}")
            if t.is_floating_point() and not torch.isfinite(t).all():
                raise ValueError(f"('state', '{name}') holds NaN or inf")
            values[name] = t.to(self.device)
        pose, goal = values["pose"].float(), values["goal"].float()
        half, tau = values["half_size"].float(), values["tau"].float().reshape(b)
        active = values["active"].bool()
        self._pose, self._velocity, self._goal = pose, values["velocity"].float(), goal
        self._half, self._tau_active, self._active = half, tau, active
        self._steps = torch.zeros(b, dtype=torch.int64, device=self.device)
        for name, buffer in optional.items():
            t = state.get(name, None)
            if t is not None:
                setattr(self, buffer, t.to(self.device, getattr(self, buffer).dtype).reshape(b))
        lidar_normal, lidar_uniform = self._lidar_draws(b)
        noise = self._noise(b) if self.adversarial else None
        # Removed adversaries are absent from every view, as after the step that removed them.
        present = active if self.adversarial else None
        scan = self.world.scan(pose, half, k, present, lidar_normal, lidar_uniform)
        self._scans = scan.unsqueeze(-2).expand(-1, -1, self._scans.shape[-2], -1).clone()
        self._goal_dist = torch.linalg.vector_norm(pose[:, :k, :2] - goal, dim=-1)
        self._goal_polar = goal_polar(pose[:, :k], goal)
        if self.adversarial:
            self._adv_dist = torch.linalg.vector_norm(pose[:, k:, :2] - pose[:, :1, :2], dim=-1)
            agents, goal_seen = self.dynamics.adversary_view(pose, goal, tau, noise, active)
            self._adv_obs_agents, self._adv_obs_goal = agents, goal_seen
        zeros = torch.zeros(b, dtype=torch.bool, device=self.device)
        return self._output(zeros, zeros, None, None)

    def _draw_opponents(self, rows: Tensor) -> Tensor:
        """Each reset row's tau ``[R]`` (rehearsal: U[0, tau] with probability tau_rehearsal) and its
        opponent code (0 learned, 1 + index in SCRIPTED_STRATEGIES, POOL_CODE_BASE + pool slot) and
        per-row draw U[0, 1]; draws nothing when every fraction is 0 (rollouts as before)."""
        oc = self.cfg.env.opponents
        tau = self.tau[rows]
        if not self.adversarial:
            return tau
        kw = {"generator": self.rng, "device": self.device}
        if oc.tau_rehearsal > 0:
            u = torch.rand((2, rows.numel()), **kw)
            tau = torch.where(u[0] < oc.tau_rehearsal, tau * u[1], tau)
        if oc.scripted_fraction > 0 or oc.pool_fraction > 0:
            u = torch.rand((3, rows.numel()), **kw)
            codes = torch.tensor(
                [1 + SCRIPTED_STRATEGIES.index(s) for s in oc.strategies], device=self.device
            )
            pick = (u[1] * len(codes)).long().clamp_max(len(codes) - 1)
            code = torch.where(u[0] < oc.scripted_fraction, codes[pick], torch.zeros_like(pick))
            if oc.pool_fraction > 0:  # u[0] in [scripted, scripted + pool): a pooled snapshot's row
                slot = (u[1] * oc.pool_slots).long().clamp_max(oc.pool_slots - 1)
                pooled = (u[0] >= oc.scripted_fraction) & (u[0] < oc.scripted_fraction + oc.pool_fraction)
                code = torch.where(pooled, POOL_CODE_BASE + slot, code)
            self._put_rows("_opponent", rows, code)
            self._put_rows("_opponent_draw", rows, u[2])
        return tau

    def _put_rows(self, name: str, rows: Tensor, values: Tensor) -> None:
        setattr(self, name, getattr(self, name).index_put((rows,), values.to(getattr(self, name).dtype)))

    # -- step ----------------------------------------------------------------------------
    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        m = self.n_adversaries
        tau = tensordict.get("tau", None)
        if tau is not None:  # a curriculum's tau rides along with the actions (see set_tau)
            self.tau = tau.to(self.tau).reshape(self.tau.shape).clamp(0.0, 1.0)
        nav_cmd = tensordict.get((NAV, "action"))
        adv_cmd = tensordict.get((ADV, "action")) if m else None
        if self.cfg.env.check_actions:
            for group, cmd in ((NAV, nav_cmd), (ADV, adv_cmd)):
                if cmd is not None and torch.isnan(cmd).any():
                    raise ValueError(f"NaN in the {group} action")
        noise = self._noise(self.batch_size[0]) if m else None
        lidar_normal, lidar_uniform = self._lidar_draws(self.batch_size[0])
        out = self._advance(
            self._pose,
            self._half,
            self._goal,
            self._goal_dist,
            self._adv_dist,
            self._active,
            self._scans,
            self._tau_active,
            self.paradigm == BLOCKING,
            self._steps,
            nav_cmd,
            adv_cmd,
            noise,
            lidar_normal,
            lidar_uniform,
        )
        self._pose, self._velocity, self._active = out["pose"], out["velocity"], out["active"]
        self._goal_dist, self._adv_dist, self._steps = out["goal_dist"], out["adv_dist"], out["steps"]
        self._scans, self._goal_polar = out["scans"], out["goal_polar"]
        if m:
            self._adv_obs_agents, self._adv_obs_goal = out["adv_agents"], out["adv_goal"]
        return self._output(out["terminated"], out["truncated"], out["nav_info"], out.get("adv_info"))

    def _step_and_maybe_reset(self, tensordict: TensorDictBase) -> tuple[TensorDictBase, TensorDictBase]:
        """Steps, then resets the rows that ended, without torchrl's generic key-by-key merge.

        The env's own state already holds every row (the reset rows fresh, the others as stepped),
        so the next root is the step_mdp of the step with this state written over it. Same result
        as :meth:`EnvBase.step_and_maybe_reset` (a test compares both), a few ms faster per step.
        """
        tensordict = self.step(tensordict)
        root = self._step_mdp(tensordict)
        done = tensordict.get(("next", "done")).squeeze(-1)
        rows = done.nonzero().squeeze(-1)
        if rows.numel():
            self._reset_rows(rows, None)
            zeros = torch.zeros_like(done)
            # Infos and actions carried over keep their values in the rows that go on and are zeroed
            # in the reset rows, exactly as torchrl's generic merge (pad=0) leaves them.
            infos, reset = {}, done[:, None, None]
            for group in self.group_map:
                infos[group] = root.get((group, "info")).apply(lambda x: x.masked_fill(reset, 0))
                action = root.get((group, "action"), None)
                if action is not None:
                    root.set((group, "action"), action.masked_fill(reset, 0))
            root.update(self._output(zeros, zeros, None, None, infos))
        return tensordict, root

    def _noise(self, rows: int) -> Tensor:
        """Standard normal draws for the adversaries' view of ``rows`` rows, from the env's RNG."""
        shape = (rows, self.n_adversaries, self.n_agents + 1, 2)
        return torch.randn(shape, generator=self.rng, dtype=self._pose.dtype, device=self.device)

    def _lidar_draws(self, rows: int) -> tuple[Tensor | None, Tensor | None]:
        """Standard normal and U[0, 1) draws ``[rows, K, R]`` for a noisy LIDAR, from the env's RNG
        (None for a parameter that is 0, so a clean LIDAR draws nothing and scans as before)."""
        lidar = self.cfg.env.lidar
        shape = (rows, self.n_navigators, lidar.n_beams)
        kw = {"generator": self.rng, "dtype": self._pose.dtype, "device": self.device}
        normal = torch.randn(shape, **kw) if lidar.noise_std > 0 else None
        uniform = torch.rand(shape, **kw) if lidar.dropout > 0 else None
        return normal, uniform

    # -- output --------------------------------------------------------------------------
    def _output(
        self,
        terminated: Tensor,
        truncated: Tensor,
        nav_info: dict[str, Tensor] | None,
        adv_info: dict[str, Tensor] | None,
        info_tds: dict[str, TensorDictBase] | None = None,
    ) -> TensorDictBase:
        """The step's (or, with no infos, a reset's) output tensordict ``[B]``; ``info_tds`` gives
        each group's info tensordict ready-made (the reset rows' root after a step)."""
        is_reset = nav_info is None
        b, k, m = self.batch_size[0], self.n_navigators, self.n_adversaries
        dev = self.device
        # Every entry is built here with its batch shape: the unchecked constructor skips
        # tensordict's per-entry validation (a fifth of this function's time at 1024 envs).
        new = TensorDict._new_unsafe
        done = terminated | truncated
        flags = {"done": done, "terminated": terminated, "truncated": truncated}
        out = new({name: f[:, None] for name, f in flags.items()}, batch_size=torch.Size([b]), device=dev)
        groups = [(NAV, k, nav_info, self._nav_info_zeros)]
        if m:
            groups.append((ADV, m, adv_info, self._adv_info_zeros))
        for group, count, info, zeros in groups:
            shape = torch.Size([b, count])
            # Real copies, not expanded views: collectors write into buffers shaped like these.
            entries = {name: f[:, None, None].expand(b, count, 1).clone() for name, f in flags.items()}
            if info_tds is not None:
                entries["info"] = info_tds[group]
            else:
                info = {name: t.unsqueeze(-1) for name, t in (zeros(count) if info is None else info).items()}
                if not is_reset:
                    entries["reward"] = sum(v for v in info.values() if v.dtype != torch.bool)
                entries["info"] = new(info, batch_size=shape, device=dev)
            entries["observation"] = new(self._group_observation(group), batch_size=shape, device=dev)
            out.set(group, new(entries, batch_size=shape, device=dev))
        out.set("state", new(self._state(), batch_size=torch.Size([b]), device=dev))
        return out

    def _nav_info_zeros(self, count: int) -> dict[str, Tensor]:
        b = self.batch_size[0]
        terms = {name: torch.zeros(b, count, device=self.device) for name in NAVIGATOR_TERMS}
        flags = {
            name: torch.zeros(b, count, dtype=torch.bool, device=self.device)
            for name in ("arrived", "collided")
        }
        return terms | flags

    def _adv_info_zeros(self, count: int) -> dict[str, Tensor]:
        b = self.batch_size[0]
        terms = {name: torch.zeros(b, count, device=self.device) for name in ADVERSARY_TERMS}
        return terms | {"crashed": torch.zeros(b, count, dtype=torch.bool, device=self.device)}

    def _group_observation(self, group: str) -> dict[str, Tensor]:
        k = self.n_navigators
        if group == NAV:
            return {
                "lidar": self._scans,
                "velocity": self._velocity[:, :k],
                "goal_polar": self._goal_polar,
            }
        return {
            "agents": self._adv_obs_agents,
            "goal": self._adv_obs_goal,
            "velocity": self._velocity[:, k:],
        }

    def _state(self) -> dict[str, Tensor]:
        return {
            "pose": self._pose,
            "velocity": self._velocity,
            "half_size": self._half,
            "goal": self._goal,
            "tau": self._tau_active[:, None],
            "paradigm": self.paradigm[:, None],
            "active": self._active,
            "step_count": self._steps[:, None],
            "opponent": self._opponent[:, None],
            "opponent_draw": self._opponent_draw[:, None],
            "ring": self._ring[:, None],
        }

    @property
    def group_map(self) -> dict[str, list[str]]:
        """Agent names per group (as torchrl's multi-agent envs expose them), navigators first."""
        groups = {NAV: [f"{NAV}_{i}" for i in range(self.n_navigators)]}
        if self.n_adversaries:
            groups[ADV] = [f"{ADV}_{i}" for i in range(self.n_adversaries)]
        return groups

    @property
    def max_episode_time(self) -> float:
        """Time limit of an episode in simulated seconds."""
        return self.cfg.env.max_steps * self.cfg.env.dt

    def __repr__(self) -> str:
        sc = self.cfg.scenario
        return (
            f"NavigationGame(scenario={sc.name!r}, num_envs={self.batch_size[0]}, "
            f"navigators={self.n_navigators}, adversaries={self.n_adversaries}, "
            f"device={self.device}, tau~{float(self.tau.mean()):.3g})"
        )


def jittered_starts(td: TensorDictBase, jitter: float, seed: int) -> TensorDict:
    """A reset td whose every start moved by a seeded uniform +-``jitter`` (m) in x and y: passed
    to ``env.reset`` it varies fixed layouts (swap6, circle), whose identical rows would otherwise
    replay one episode (and hold a perfectly symmetric crowd of identical policies in deadlock)."""
    state = td["state"]
    pose = state["pose"].clone()
    gen = torch.Generator(device=pose.device).manual_seed(seed)
    noise = torch.rand(pose[..., :2].shape, generator=gen, device=pose.device, dtype=pose.dtype)
    pose[..., :2] += jitter * (2 * noise - 1)
    placed = {"pose": pose, "goal": state["goal"].clone(), "half_size": state["half_size"].clone()}
    return TensorDict({"state": TensorDict(placed, td.batch_size)}, td.batch_size, device=td.device)
