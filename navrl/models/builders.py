"""Builders of the torchrl actors and critics, with every shape read from the env's specs.

Pass ``env.full_observation_spec`` / ``env.full_action_spec`` (batched or ``*_unbatched``; only
trailing dims are read). Keys follow the env contract::

    navigator actor   in  ("navigator", "observation", "lidar" | "goal_polar" | "velocity")
                      out ("navigator", "loc" | "scale" | "action" | "action_log_prob")
    navigator critic  out ("navigator", "state_value")                        [*B, K, 1]
                      (model.privileged_critic, adversarial games: in also PRIVILEGED_KEYS)
    adversary actor   in  ("adversary", "observation", "agents" | "goal" | "velocity"),
                          ("state", "paradigm")                               [*B, 1] int64
                      out ("adversary", "loc" | "scale" | "action" | "action_log_prob")
    adversary critic  out ("adversary", "state_value")                        [*B, M, 1]

Actions are TanhNormal samples squashed into the action spec's box (per dim). Under
``set_exploration_type(ExplorationType.DETERMINISTIC)`` (or ``deterministic=True``) an actor
returns the squashed mean ``low + (high - low) * (tanh(loc) + 1) / 2``.

Example:
    >>> actor = make_navigator_actor(env.full_observation_spec, env.full_action_spec)
    >>> td = actor(env.reset())
    >>> td["navigator", "action"].shape, td["navigator", "action_log_prob"].shape
    (torch.Size([B, K, 2]), torch.Size([B, K]))
"""

from __future__ import annotations

import torch
from tensordict.nn import InteractionType, TensorDictModule
from torch import Tensor, nn
from torchrl.data import Composite, TensorSpec
from torchrl.modules import ProbabilisticActor, TanhNormal, ValueOperator

from navrl.config.model_schema import ModelConfig, validate_model
from navrl.models.adversary import AdversaryActorNet, AdversaryCriticNet, PerParadigm, make_adversary_trunk
from navrl.models.navigator import (
    NavigatorActorNet,
    NavigatorCriticNet,
    PrivilegedActorNet,
    PrivilegedCriticNet,
)

NAV, ADV = "navigator", "adversary"
NAVIGATOR_IN_KEYS = [
    (NAV, "observation", "lidar"),
    (NAV, "observation", "goal_polar"),
    (NAV, "observation", "velocity"),
]
ADVERSARY_IN_KEYS = [
    (ADV, "observation", "agents"),
    (ADV, "observation", "goal"),
    (ADV, "observation", "velocity"),
]
PARADIGM_KEY = ("state", "paradigm")
# What a privileged navigator critic (model.privileged_critic) reads besides the observation.
PRIVILEGED_KEYS = [("state", k) for k in ("pose", "velocity", "active", "tau", "paradigm", "opponent")]
# What a privileged navigator actor (model.privileged_actor, a ceiling row) reads besides the observation.
PRIVILEGED_ACTOR_KEYS = [("state", k) for k in ("pose", "velocity", "active")]


def _leaf(spec: Composite, key: tuple[str, ...], what: str) -> TensorSpec:
    try:
        leaf = spec[key]
    except KeyError:
        raise KeyError(
            f"{what} has no entry {key}; pass env.full_observation_spec / full_action_spec"
        ) from None
    if leaf is None:
        raise KeyError(f"{what} has no entry {key}")
    return leaf


def _uniform(t: Tensor, tail: int, key: tuple[str, ...], bound: str) -> Tensor:
    rows = t.reshape(-1, *t.shape[t.ndim - tail :]) if tail else t.reshape(-1, 1)
    if not torch.equal(rows, rows[:1].expand_as(rows)):
        raise ValueError(f"{key}: the {bound} bound differs across envs/agents; a shared network needs one")
    return rows[0] if tail else rows[0, 0]


def action_box(action_spec: Composite, group: str) -> tuple[Tensor, Tensor]:
    """(low [D], high [D]) of ``(group, "action")``, the same for every env and agent (SI units)."""
    key = (group, "action")
    leaf = _leaf(action_spec, key, "action_spec")
    low = _uniform(leaf.space.low, 1, key, "low")
    high = _uniform(leaf.space.high, 1, key, "high")
    if not torch.all(high > low):
        raise ValueError(f"{key}: the action box needs high > low in every dim, got {low} and {high}")
    return low.clone(), high.clone()


def lidar_range(observation_spec: Composite) -> float:
    """The LIDAR range (m): the high bound of ``("navigator", "observation", "lidar")``."""
    key = NAVIGATOR_IN_KEYS[0]
    high = _uniform(_leaf(observation_spec, key, "observation_spec").space.high, 0, key, "high")
    return float(high)


def n_paradigms_of(observation_spec: Composite) -> int:
    """Number of paradigms P: the ``n`` of the Categorical ``("state", "paradigm")``."""
    return int(_leaf(observation_spec, PARADIGM_KEY, "observation_spec").space.n)


def _on_spec_device(module: nn.Module, spec: Composite) -> nn.Module:
    return module.to(spec.device) if spec.device is not None else module


def _actor(
    net: nn.Module,
    in_keys: list,
    group: str,
    leaf: TensorSpec,
    low: Tensor,
    high: Tensor,
    deterministic: bool,
) -> ProbabilisticActor:
    module = TensorDictModule(net, in_keys=in_keys, out_keys=[(group, "loc"), (group, "scale")])
    return ProbabilisticActor(
        module,
        in_keys={"loc": (group, "loc"), "scale": (group, "scale")},
        out_keys=[(group, "action")],
        spec=leaf,
        distribution_class=TanhNormal,
        distribution_kwargs={"low": low, "high": high},
        return_log_prob=True,
        log_prob_key=(group, "action_log_prob"),
        default_interaction_type=InteractionType.DETERMINISTIC if deterministic else InteractionType.RANDOM,
    )


def _navigator_dims(observation_spec: Composite) -> tuple[int, int, float, int]:
    lidar, goal, velocity = (_leaf(observation_spec, k, "observation_spec") for k in NAVIGATOR_IN_KEYS)
    n_frames, n_beams = lidar.shape[-2:]
    return n_frames, n_beams, lidar_range(observation_spec), goal.shape[-1] + velocity.shape[-1]


def make_navigator_actor(
    observation_spec: Composite,
    action_spec: Composite,
    cfg: ModelConfig | None = None,
    *,
    deterministic: bool = False,
) -> ProbabilisticActor:
    """Navigator policy: obs [*B, K, ...] -> action [*B, K, D] in the action box, log-prob [*B, K]."""
    cfg = validate_model(cfg if cfg is not None else ModelConfig())
    f, r, max_range, extra = _navigator_dims(observation_spec)
    leaf = _leaf(action_spec, (NAV, "action"), "action_spec")
    low, high = action_box(action_spec, NAV)
    if cfg.privileged_actor:
        net = PrivilegedActorNet(f, r, max_range, leaf.shape[-1], extra, cfg)
        in_keys = NAVIGATOR_IN_KEYS + PRIVILEGED_ACTOR_KEYS
    else:
        net, in_keys = NavigatorActorNet(f, r, max_range, leaf.shape[-1], extra, cfg), NAVIGATOR_IN_KEYS
    actor = _actor(net, in_keys, NAV, leaf, low, high, deterministic)
    return _on_spec_device(actor, observation_spec)


def make_navigator_critic(observation_spec: Composite, cfg: ModelConfig | None = None) -> ValueOperator:
    """Navigator value: obs [*B, K, ...] -> ("navigator", "state_value") [*B, K, 1]."""
    cfg = validate_model(cfg if cfg is not None else ModelConfig())
    f, r, max_range, extra = _navigator_dims(observation_spec)
    n_adversaries = _leaf(observation_spec, ("state", "pose"), "observation_spec").shape[-2] - 1
    if cfg.privileged_critic and n_adversaries > 0 and ADV in observation_spec.keys():
        opponents = _leaf(observation_spec, ("state", "opponent"), "observation_spec").space.n
        net = PrivilegedCriticNet(
            f, r, max_range, extra, cfg, n_adversaries, n_paradigms_of(observation_spec), opponents
        )
        critic = ValueOperator(
            net, in_keys=NAVIGATOR_IN_KEYS + PRIVILEGED_KEYS, out_keys=[(NAV, "state_value")]
        )
    else:
        net = NavigatorCriticNet(f, r, max_range, extra, cfg)
        critic = ValueOperator(net, in_keys=NAVIGATOR_IN_KEYS, out_keys=[(NAV, "state_value")])
    return _on_spec_device(critic, observation_spec)


def _adversary_factory(observation_spec: Composite, cfg: ModelConfig, action_dim: int | None):
    agents, goal, velocity = (_leaf(observation_spec, k, "observation_spec") for k in ADVERSARY_IN_KEYS)
    n_others, point_dim = agents.shape[-2:]

    def factory() -> nn.Module:
        trunk = make_adversary_trunk(n_others, point_dim, goal.shape[-1], velocity.shape[-1], cfg)
        if action_dim is None:
            return AdversaryCriticNet(trunk)
        return AdversaryActorNet(trunk, action_dim, cfg.init_log_std)

    return factory


def _paradigms(observation_spec: Composite, n_paradigms: int | None) -> int:
    spec_n = n_paradigms_of(observation_spec)
    if n_paradigms is None:
        return spec_n
    if n_paradigms < spec_n:
        raise ValueError(
            f"n_paradigms={n_paradigms} is below the {spec_n} paradigms of ('state', 'paradigm')"
        )
    return int(n_paradigms)


def make_adversary_actor(
    observation_spec: Composite,
    action_spec: Composite,
    cfg: ModelConfig | None = None,
    n_paradigms: int | None = None,
    *,
    deterministic: bool = False,
) -> ProbabilisticActor:
    """Adversary policy, one net per paradigm (P from the spec): obs [*B, M, ...] -> action [*B, M, D]."""
    cfg = validate_model(cfg if cfg is not None else ModelConfig())
    leaf = _leaf(action_spec, (ADV, "action"), "action_spec")
    low, high = action_box(action_spec, ADV)
    factory = _adversary_factory(observation_spec, cfg, leaf.shape[-1])
    net = PerParadigm.build(factory, _paradigms(observation_spec, n_paradigms))
    actor = _actor(net, [*ADVERSARY_IN_KEYS, PARADIGM_KEY], ADV, leaf, low, high, deterministic)
    return _on_spec_device(actor, observation_spec)


def make_adversary_critic(
    observation_spec: Composite, cfg: ModelConfig | None = None, n_paradigms: int | None = None
) -> ValueOperator:
    """Adversary value, one net per paradigm: obs [*B, M, ...] -> ("adversary", "state_value") [*B, M, 1]."""
    cfg = validate_model(cfg if cfg is not None else ModelConfig())
    factory = _adversary_factory(observation_spec, cfg, None)
    net = PerParadigm.build(factory, _paradigms(observation_spec, n_paradigms))
    critic = ValueOperator(net, in_keys=[*ADVERSARY_IN_KEYS, PARADIGM_KEY], out_keys=[(ADV, "state_value")])
    return _on_spec_device(critic, observation_spec)
