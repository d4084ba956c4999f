"""Adversary trunks (MLP, conv) and the per-paradigm routing."""

from __future__ import annotations

import pytest
import torch

from navrl.config.model_schema import ModelConfig
from navrl.models import (
    AdversaryActorNet,
    AdversaryConv,
    AdversaryCriticNet,
    AdversaryMLP,
    PerParadigm,
    make_adversary_trunk,
)

N_OTHERS = 3  # protagonist + 2 other adversaries


def _obs(*batch, seed=0):
    g = torch.Generator().manual_seed(seed)
    return (
        torch.randn(*batch, N_OTHERS, 2, generator=g),
        torch.randn(*batch, 2, generator=g),
        torch.randn(*batch, 2, generator=g),
    )


def _routed_actor(p=3, seed=0):
    torch.manual_seed(seed)
    return PerParadigm.build(lambda: AdversaryActorNet(AdversaryMLP(N_OTHERS), 2), p)


def test_mlp_shapes():
    trunk = AdversaryMLP(N_OTHERS)
    assert trunk.in_features == N_OTHERS * 2 + 2 + 2
    linears = [m for m in trunk.fc if isinstance(m, torch.nn.Linear)]
    assert [(m.in_features, m.out_features) for m in linears] == [(10, 128), (128, 128)]
    assert trunk(*_obs(4, 3)).shape == (4, 3, 128)
    one_layer = AdversaryMLP(N_OTHERS, cfg=ModelConfig(adversary_layers=1, adversary_hidden=64))
    assert [m.out_features for m in one_layer.fc if isinstance(m, torch.nn.Linear)] == [64]


def test_conv_variant_shapes_and_choice():
    cfg = ModelConfig(adversary_network="conv")
    trunk = make_adversary_trunk(N_OTHERS, cfg=cfg)
    assert isinstance(trunk, AdversaryConv)
    assert isinstance(make_adversary_trunk(N_OTHERS), AdversaryMLP)
    # 4 points (3 agents + goal): 4 -> 1 -> 1 with Fig. 2's convs, 32 channels
    assert trunk.flat_features == 32
    assert trunk(*_obs(5, 2, 3)).shape == (5, 2, 3, 128)
    agents, goal, vel = _obs(2, 3)
    assert not torch.allclose(trunk(agents, goal, vel), trunk(agents, goal + 1.0, vel))
    with pytest.raises(ValueError, match="too few"):
        AdversaryConv(1, cfg=cfg)


def test_actor_and_critic_heads():
    actor = AdversaryActorNet(AdversaryMLP(N_OTHERS), 2, init_log_std=0.3)
    loc, scale = actor(*_obs(4, 3))
    assert loc.shape == scale.shape == (4, 3, 2)
    assert torch.allclose(scale, torch.full_like(scale, torch.tensor(0.3).exp().item()))
    assert AdversaryCriticNet(AdversaryMLP(N_OTHERS))(*_obs(4, 3)).shape == (4, 3, 1)


def test_gradient_reaches_only_the_rows_paradigm_net():
    routed = _routed_actor()
    paradigm = torch.tensor([0, 1, 2, 1, 0, 1])[:, None]  # [E, 1]
    loc, scale = routed(*_obs(6, 3), paradigm=paradigm)
    rows = paradigm[:, 0] == 1
    (loc[rows].square().sum() + scale[rows].sum()).backward()
    for p, net in enumerate(routed.nets):
        total = sum(0.0 if q.grad is None else q.grad.abs().sum().item() for q in net.parameters())
        if p == 1:
            assert total > 0
            assert all(q.grad is not None and q.grad.abs().sum() > 0 for q in net.parameters())
        else:
            assert total == 0.0


def test_each_row_uses_its_paradigms_net():
    routed = _routed_actor()
    obs = _obs(6, 3)
    paradigm = torch.tensor([2, 0, 1, 1, 2, 0])
    loc, _ = routed(*obs, paradigm=paradigm)
    for p, net in enumerate(routed.nets):
        direct, _ = net(*obs)
        rows = paradigm == p
        assert torch.allclose(loc[rows], direct[rows])


def test_adversaries_of_a_row_share_its_net():
    routed = _routed_actor()
    agents, goal, vel = _obs(3, 1)
    same = [t.expand(3, 3, *t.shape[2:]) for t in (agents, goal, vel)]  # 3 identical adversaries per row
    loc, _ = routed(*same, paradigm=torch.tensor([[0], [1], [2]]))
    for row in range(3):
        assert torch.allclose(loc[row, 0], loc[row, 1]) and torch.allclose(loc[row, 0], loc[row, 2])


def test_paradigms_are_independent_nets():
    routed = _routed_actor()
    agents, goal, vel = (t.expand(3, *t.shape[1:]) for t in _obs(1, 3))  # the same input in 3 rows
    loc, _ = routed(agents, goal, vel, paradigm=torch.tensor([0, 1, 2]))
    assert not torch.allclose(loc[0], loc[1])
    assert not torch.allclose(loc[1], loc[2])
    assert not torch.allclose(loc[0], loc[2])


def test_paradigm_shapes_and_positional_form_agree():
    routed = _routed_actor()
    obs = _obs(4, 5, 3)  # [E, T, M, ...]
    paradigm = torch.randint(0, 3, (4, 5), generator=torch.Generator().manual_seed(0))
    ref, _ = routed(*obs, paradigm=paradigm)
    assert ref.shape == (4, 5, 3, 2)
    assert torch.equal(routed(*obs, paradigm=paradigm[..., None])[0], ref)  # [E, T, 1]
    assert torch.equal(routed(*obs, paradigm[..., None])[0], ref)  # last positional
    assert torch.equal(routed(*obs, paradigm=paradigm.int())[0], ref)


def test_routed_critic_returns_a_tensor():
    torch.manual_seed(0)
    routed = PerParadigm.build(lambda: AdversaryCriticNet(AdversaryMLP(N_OTHERS)), 3)
    value = routed(*_obs(4, 3), paradigm=torch.tensor([0, 1, 2, 0]))
    assert isinstance(value, torch.Tensor) and value.shape == (4, 3, 1)
    assert routed.n_paradigms == 3
