"""Builders on real env specs and tensordicts: keys, shapes, action boxes, log-probs, routing."""

from __future__ import annotations

import pytest
import torch
from tensordict.nn import TensorDictSequential
from torchrl.data import Bounded, Composite
from torchrl.envs.utils import ExplorationType, set_exploration_type

from navrl.config.model_schema import ModelConfig
from navrl.models import (
    PerParadigm,
    action_box,
    lidar_range,
    make_adversary_actor,
    make_adversary_critic,
    make_navigator_actor,
    make_navigator_critic,
)
from tests.conftest import make_env

NAV_LP = ("navigator", "action_log_prob")
ADV_LP = ("adversary", "action_log_prob")


@pytest.fixture(scope="module")
def models(mixed_env):
    torch.manual_seed(0)
    obs, act = mixed_env.full_observation_spec, mixed_env.full_action_spec
    return {
        "nav_actor": make_navigator_actor(obs, act),
        "nav_critic": make_navigator_critic(obs),
        "adv_actor": make_adversary_actor(obs, act),
        "adv_critic": make_adversary_critic(obs),
    }


@pytest.fixture
def reset_td(mixed_env):
    return mixed_env.reset()


def _apply_all(models, td):
    for name in ("nav_actor", "nav_critic", "adv_actor", "adv_critic"):
        td = models[name](td)
    return td


def test_keys_and_shapes_on_a_reset(models, reset_td):
    td = _apply_all(models, reset_td)
    assert td["navigator", "action"].shape == (4, 1, 2)
    assert td[NAV_LP].shape == (4, 1)
    assert td["navigator", "state_value"].shape == (4, 1, 1)
    assert td["adversary", "action"].shape == (4, 3, 2)
    assert td[ADV_LP].shape == (4, 3)
    assert td["adversary", "state_value"].shape == (4, 3, 1)
    for value in (td[NAV_LP], td[ADV_LP], td["navigator", "state_value"]):
        assert torch.isfinite(value).all()


def test_log_prob_key_names(models, reset_td):
    td = models["adv_actor"](models["nav_actor"](reset_td))
    assert models["nav_actor"].log_prob_key == NAV_LP
    assert models["adv_actor"].log_prob_key == ADV_LP
    keys = set(td.keys(include_nested=True, leaves_only=True))
    assert NAV_LP in keys and ADV_LP in keys
    for stray in ("sample_log_prob", "action_log_prob", ("navigator", "sample_log_prob")):
        assert stray not in keys


def test_navigator_never_reads_privileged_state(models):
    for name in ("nav_actor", "nav_critic"):
        assert all(key[0] == "navigator" for key in models[name].in_keys)


def test_actions_lie_in_the_action_boxes(mixed_env, reset_td):
    obs, act = mixed_env.full_observation_spec, mixed_env.full_action_spec
    torch.manual_seed(1)
    # a wide Gaussian pushes many samples into tanh saturation, at the box edges
    cfg = ModelConfig(init_log_std=2.0)
    nav, adv = make_navigator_actor(obs, act, cfg), make_adversary_actor(obs, act, cfg)
    td = reset_td.expand(64, 4).clone()
    with torch.no_grad():
        td = adv(nav(td))
    a_nav, a_adv = td["navigator", "action"], td["adversary", "action"]
    assert (a_nav[..., 0] >= 0).all() and (a_nav[..., 0] <= 1).all()
    assert (a_nav[..., 1] >= -1).all() and (a_nav[..., 1] <= 1).all()
    assert (a_adv[..., 0] >= 0).all() and (a_adv[..., 0] <= 1.5).all()
    assert (a_adv[..., 1] >= -1).all() and (a_adv[..., 1] <= 1).all()
    assert a_adv[..., 0].max() > 1.0  # the adversary box really is wider than the navigator's
    for group, a in (("navigator", a_nav), ("adversary", a_adv)):
        assert act[group, "action"].is_in(a[0])


def test_action_box_and_range_come_from_the_specs(mixed_env):
    low, high = action_box(mixed_env.full_action_spec, "navigator")
    assert torch.equal(low, torch.tensor([0.0, -1.0])) and torch.equal(high, torch.tensor([1.0, 1.0]))
    low, high = action_box(mixed_env.full_action_spec, "adversary")
    assert torch.equal(low, torch.tensor([0.0, -1.0])) and torch.equal(high, torch.tensor([1.5, 1.0]))
    assert lidar_range(mixed_env.full_observation_spec) == pytest.approx(3.5)


def test_stored_log_prob_matches_the_distribution(models, reset_td):
    torch.manual_seed(2)
    td = models["adv_actor"](models["nav_actor"](reset_td))
    for name, group in (("nav_actor", "navigator"), ("adv_actor", "adversary")):
        dist = models[name].get_dist(td)
        recomputed = dist.log_prob(td[group, "action"])
        assert recomputed.shape == td[group, "action_log_prob"].shape
        assert torch.allclose(recomputed, td[group, "action_log_prob"], atol=1e-4)


def test_deterministic_is_the_squashed_mean(mixed_env, models, reset_td):
    obs, act = mixed_env.full_observation_spec, mixed_env.full_action_spec
    for name, group in (("nav_actor", "navigator"), ("adv_actor", "adversary")):
        actor = models[name]
        with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
            a1 = actor(reset_td.clone())
            a2 = actor(reset_td.clone())
        assert torch.equal(a1[group, "action"], a2[group, "action"])
        low, high = action_box(act, group)
        mean = low + (high - low) * (torch.tanh(a1[group, "loc"]) + 1) / 2
        assert torch.allclose(a1[group, "action"], mean, atol=1e-5)
        with torch.no_grad():
            r1, r2 = actor(reset_td.clone()), actor(reset_td.clone())
        assert not torch.equal(r1[group, "action"], r2[group, "action"])  # default: sampled
    torch.manual_seed(3)
    det = make_navigator_actor(obs, act, deterministic=True)
    with torch.no_grad():
        d1, d2 = det(reset_td.clone()), det(reset_td.clone())
    assert torch.equal(d1["navigator", "action"], d2["navigator", "action"])


def test_rollout_and_critics_on_time_batches(mixed_env, models):
    policy = TensorDictSequential(models["nav_actor"], models["adv_actor"])
    with torch.no_grad():
        rollout = mixed_env.rollout(3, policy=policy)
        td = models["adv_critic"](models["nav_critic"](rollout))
    assert rollout["state", "paradigm"].shape == (4, 3, 1)
    assert td["navigator", "state_value"].shape == (4, 3, 1, 1)
    assert td["adversary", "state_value"].shape == (4, 3, 3, 1)
    assert td[ADV_LP].shape == (4, 3, 3)


def test_adversary_rows_are_routed_by_the_env_paradigm(models, reset_td):
    actor = models["adv_actor"]
    routed = actor.module[0].module
    assert isinstance(routed, PerParadigm) and routed.n_paradigms == 3
    td = actor(reset_td.clone())
    paradigm = reset_td["state", "paradigm"][:, 0]
    assert paradigm.tolist() == [0, 1, 2, 0]
    obs = [reset_td[key] for key in actor.module[0].in_keys[:3]]
    for p, net in enumerate(routed.nets):
        direct, _ = net(*obs)
        assert torch.allclose(td["adversary", "loc"][paradigm == p], direct[paradigm == p])
    # a policy-gradient-style loss on paradigm-1 rows only moves net 1
    actor.zero_grad()
    log_prob = actor.get_dist(td).log_prob(td["adversary", "action"].detach())
    log_prob[paradigm == 1].sum().backward()
    grads = [
        sum(q.grad.abs().sum().item() for q in net.parameters() if q.grad is not None) for net in routed.nets
    ]
    assert grads[1] > 0 and grads[0] == 0 and grads[2] == 0
    actor.zero_grad()


def test_multi_robot_swap6_navigators(swap6_env):
    obs, act = swap6_env.full_observation_spec, swap6_env.full_action_spec
    actor, critic = make_navigator_actor(obs, act), make_navigator_critic(obs)
    td = critic(actor(swap6_env.reset()))
    assert td["navigator", "action"].shape == (2, 6, 2)
    assert td[NAV_LP].shape == (2, 6)
    assert td["navigator", "state_value"].shape == (2, 6, 1)
    assert act["navigator", "action"].is_in(td["navigator", "action"])
    with pytest.raises(KeyError, match="adversary"):
        make_adversary_actor(obs, act)


def test_unbatched_specs_build_the_same_shapes(swap6_env):
    torch.manual_seed(0)
    obs, act = swap6_env.full_observation_spec_unbatched, swap6_env.full_action_spec_unbatched
    td = make_navigator_actor(obs, act)(swap6_env.reset())
    assert td["navigator", "action"].shape == (2, 6, 2)


def test_beam_count_is_read_from_the_spec():
    env = make_env("chasing", num_envs=2, seed=0, n_beams=180)
    actor = make_navigator_actor(env.full_observation_spec, env.full_action_spec)
    encoder = actor.module[0].module.encoder
    assert encoder.n_beams == 180 and encoder.flat_features == 32 * 45
    assert actor(env.reset())["navigator", "action"].shape == (2, 1, 2)


def test_a_box_that_differs_across_agents_is_rejected():
    low = torch.tensor([[0.0, -1.0], [0.0, -2.0]])
    spec = Composite(
        navigator=Composite(action=Bounded(low=low, high=low + 1, shape=(2, 2)), shape=(2,)),
    )
    with pytest.raises(ValueError, match="differs"):
        action_box(spec, "navigator")


def test_navigator_parameter_count(models):
    n = sum(p.numel() for p in models["nav_actor"].parameters())
    conv = (3 * 32 * 5 + 32) + (32 * 32 * 3 + 32)
    fc = (2880 * 256 + 256) + ((256 + 4) * 128 + 128)
    head = 128 * 2 + 2 + 2  # loc weights, loc bias, log_std
    print(f"navigator actor parameters: {n}")
    assert n == conv + fc + head == 774_820
    assert 2880 * 256 / n > 0.9  # the flattened-scan FC dominates
