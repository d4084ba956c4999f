"""The adversaries' networks and the per-paradigm routing that gives each paradigm its own policy.

An adversary sees the other N-1 agents' noisy positions (protagonist first) and the protagonist's
goal, both in its own frame (m), and its own velocity (m/s, rad/s). ``*B`` is any number of leading
batch dims; the adversary dim M is part of it for the trunks and heads.

In the authors' code each paradigm is its own training run, so each has its own network shared by
that paradigm's three adversaries. :class:`PerParadigm` keeps that: P independent copies of a net,
each env row routed to its paradigm's copy, the M adversaries of a row sharing it.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import torch
from torch import Tensor, nn

from navrl.config.model_schema import ModelConfig, validate_model
from navrl.models.heads import GaussianHead, ValueHead
from navrl.models.navigator import fig2_conv_lengths, fig2_convs


def _mlp(in_features: int, hidden: int, layers: int) -> nn.Sequential:
    mods: list[nn.Module] = []
    for i in range(layers):
        mods += [nn.Linear(in_features if i == 0 else hidden, hidden), nn.ReLU()]
    return nn.Sequential(*mods)


class AdversaryMLP(nn.Module):
    """(agents [*B, N-1, 2] m, goal [*B, 2] m, velocity [*B, 2]) -> [*B, adversary_hidden], flat inputs."""

    def __init__(
        self,
        n_others: int,
        point_dim: int = 2,
        goal_dim: int = 2,
        velocity_dim: int = 2,
        cfg: ModelConfig | None = None,
    ) -> None:
        super().__init__()
        cfg = validate_model(cfg if cfg is not None else ModelConfig())
        self.n_others, self.point_dim = int(n_others), int(point_dim)
        self.in_features = n_others * point_dim + goal_dim + velocity_dim
        self.out_features = cfg.adversary_hidden
        self.fc = _mlp(self.in_features, cfg.adversary_hidden, cfg.adversary_layers)

    def forward(self, agents: Tensor, goal: Tensor, velocity: Tensor) -> Tensor:
        return self.fc(torch.cat((agents.flatten(-2), goal, velocity), dim=-1))


class AdversaryConv(nn.Module):
    """(agents [*B, N-1, 2] m, goal [*B, 2] m, velocity [*B, 2]) -> [*B, adversary_hidden]; conv over points.

    The paper says the adversaries use "the same architecture as Fig. 2"; the authors' code uses an
    MLP (:class:`AdversaryMLP`). Here the N-1 agents and the goal form a sequence of N points
    (protagonist, other adversaries, goal: the env's order), the point's (x, y) are the channels,
    and Fig. 2's two convs (``model.conv*`` sizes) run along that sequence; the flattened features
    and the velocity then go through the same FC stack as the MLP (``adversary_hidden`` x
    ``adversary_layers``). The sequence is short (N = 4), so the convs mix neighbouring agents in
    the env's fixed order rather than extracting spatial structure as they do on a scan.
    """

    def __init__(
        self,
        n_others: int,
        point_dim: int = 2,
        goal_dim: int = 2,
        velocity_dim: int = 2,
        cfg: ModelConfig | None = None,
    ) -> None:
        super().__init__()
        cfg = validate_model(cfg if cfg is not None else ModelConfig())
        if goal_dim != point_dim:
            raise ValueError(f"the conv adversary needs goal_dim == point_dim, got {goal_dim}, {point_dim}")
        self.n_points, self.point_dim = int(n_others) + 1, int(point_dim)
        hint = "use model.adversary_network=mlp or smaller model.conv1_kernel/conv2_kernel"
        what = f"{self.n_points} points (N-1 agents + goal)"
        self.conv = nn.Sequential(*fig2_convs(point_dim, cfg))
        self.flat_features = cfg.conv_channels * fig2_conv_lengths(self.n_points, cfg, what, hint)
        self.out_features = cfg.adversary_hidden
        self.fc = _mlp(self.flat_features + velocity_dim, cfg.adversary_hidden, cfg.adversary_layers)

    def forward(self, agents: Tensor, goal: Tensor, velocity: Tensor) -> Tensor:
        points = torch.cat((agents, goal.unsqueeze(-2)), dim=-2)  # [*B, N, 2]
        batch = points.shape[:-2]
        seq = points.reshape(-1, self.n_points, self.point_dim).transpose(-1, -2)  # [B', 2, N]
        z = self.conv(seq).reshape(*batch, -1)
        return self.fc(torch.cat((z, velocity), dim=-1))


def make_adversary_trunk(
    n_others: int,
    point_dim: int = 2,
    goal_dim: int = 2,
    velocity_dim: int = 2,
    cfg: ModelConfig | None = None,
) -> AdversaryMLP | AdversaryConv:
    """The trunk chosen by ``cfg.adversary_network`` ("mlp" or "conv"), output [*B, adversary_hidden]."""
    cfg = validate_model(cfg if cfg is not None else ModelConfig())
    cls = AdversaryConv if cfg.adversary_network == "conv" else AdversaryMLP
    return cls(n_others, point_dim, goal_dim, velocity_dim, cfg)


class AdversaryActorNet(nn.Module):
    """(agents [*B, N-1, 2], goal [*B, 2], velocity [*B, 2]) -> (loc [*B, D], scale [*B, D]), pre-tanh."""

    def __init__(self, trunk: nn.Module, action_dim: int = 2, init_log_std: float = 0.0) -> None:
        super().__init__()
        self.trunk = trunk
        self.head = GaussianHead(trunk.out_features, action_dim, init_log_std)

    def forward(self, agents: Tensor, goal: Tensor, velocity: Tensor) -> tuple[Tensor, Tensor]:
        return self.head(self.trunk(agents, goal, velocity))


class AdversaryCriticNet(nn.Module):
    """(agents [*B, N-1, 2], goal [*B, 2], velocity [*B, 2]) -> state value [*B, 1]."""

    def __init__(self, trunk: nn.Module) -> None:
        super().__init__()
        self.trunk = trunk
        self.head = ValueHead(trunk.out_features)

    def forward(self, agents: Tensor, goal: Tensor, velocity: Tensor) -> Tensor:
        return self.head(self.trunk(agents, goal, velocity))


def _route(outputs: Sequence[Tensor], paradigm: Tensor) -> Tensor:
    stacked = torch.stack(tuple(outputs))  # [P, *S, D]
    target = stacked.shape[1:-1]
    p = paradigm
    # Paradigm is per env row: align its leading dims with the output's, broadcast over the rest.
    while p.ndim > len(target):
        p = p.squeeze(-1)
    while p.ndim < len(target):
        p = p.unsqueeze(-1)
    idx = p.to(torch.long).expand(target).unsqueeze(0).unsqueeze(-1)
    return stacked.gather(0, idx.expand(1, *stacked.shape[1:])).squeeze(0)


class PerParadigm(nn.Module):
    """P independent nets: (*inputs [*B, M, ...], paradigm [*B] or [*B, 1] int) -> its net's output per row.

    Every net runs on every row and each row's output is gathered from its paradigm's net, so a loss
    on rows of paradigm p only reaches net p. ``paradigm`` may also be passed as the last positional
    argument (how a ``TensorDictModule`` feeds it). Its leading dims match the inputs' leading
    dims; it is broadcast over the trailing ones (the M adversaries of a row share the row's net).
    The nets' outputs (a tensor or a tuple of tensors) end in one feature dim.
    """

    def __init__(self, nets: Sequence[nn.Module]) -> None:
        super().__init__()
        if len(nets) < 1:
            raise ValueError("PerParadigm needs at least one net")
        self.nets = nn.ModuleList(nets)

    @classmethod
    def build(cls, factory: Callable[[], nn.Module], n_paradigms: int) -> PerParadigm:
        """P independently initialised nets from ``factory()``."""
        return cls([factory() for _ in range(n_paradigms)])

    @property
    def n_paradigms(self) -> int:
        """Number of nets P."""
        return len(self.nets)

    def forward(self, *inputs: Tensor, paradigm: Tensor | None = None) -> Tensor | tuple[Tensor, ...]:
        if paradigm is None:
            *inputs, paradigm = inputs
        outs = [net(*inputs) for net in self.nets]
        if isinstance(outs[0], Tensor):
            return _route(outs, paradigm)
        return tuple(_route([o[j] for o in outs], paradigm) for j in range(len(outs[0])))
