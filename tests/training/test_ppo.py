"""Per-group PPO: each loss moves only its own group's (and paradigm's) parameters."""

from __future__ import annotations

import pytest
import torch

from navrl.training import Trainer
from navrl.training.ppo import paradigm_parameters
from tests.training.conftest import tiny_config


def _snapshot(module):
    return [p.detach().clone() for p in module.parameters()]


def _changed(module, before):
    return [not torch.equal(p, q) for p, q in zip(module.parameters(), before)]


def _batch(trainer):
    collector = trainer._collector(1)
    try:
        data = next(iter(collector))
    finally:
        collector.shutdown()
    data = data.reshape(-1, data.shape[-1])
    trainer.learner.compute_advantages(data)
    return data


def test_navigator_loss_moves_only_navigator_parameters(tmp_path):
    trainer = Trainer(tiny_config(), tmp_path)
    data = _batch(trainer)
    mods = trainer.modules
    before = {name: _snapshot(m) for name, m in mods.items()}
    trainer.learner._step(trainer.learner.learners["navigator"], data.reshape(-1))
    assert any(_changed(mods["navigator_actor"], before["navigator_actor"]))
    assert any(_changed(mods["navigator_critic"], before["navigator_critic"]))
    for name in ("adversary_actor", "adversary_critic"):
        assert not any(_changed(mods[name], before[name])), name


def test_adversary_paradigm_rows_move_only_that_paradigms_nets(tmp_path):
    trainer = Trainer(tiny_config(), tmp_path)
    data = _batch(trainer).reshape(-1)
    actor = trainer.modules["adversary_actor"]
    per = {p: [q.detach().clone() for q in paradigm_parameters(actor, p)] for p in range(3)}
    nav_before = _snapshot(trainer.modules["navigator_actor"])
    blocking_rows = data[data["state", "paradigm"].reshape(-1) == 1]
    learner = trainer.learner.learners["adversary"]
    learner.paradigms = (1,)  # train the blocking adversaries alone
    trainer.learner._step(learner, blocking_rows)
    moved = {
        p: any(not torch.equal(a, b) for a, b in zip(paradigm_parameters(actor, p), per[p])) for p in per
    }
    assert moved == {0: False, 1: True, 2: False}
    assert not any(_changed(trainer.modules["navigator_actor"], nav_before))


def test_adversaries_share_parameters_within_a_paradigm_and_differ_across(tmp_path):
    trainer = Trainer(tiny_config(), tmp_path)
    actor = trainer.modules["adversary_actor"]
    p0, p1 = paradigm_parameters(actor, 0), paradigm_parameters(actor, 1)
    assert len(p0) == len(p1) > 0
    assert all(a.shape == b.shape for a, b in zip(p0, p1))
    assert any(not torch.equal(a, b) for a, b in zip(p0, p1)), "independent initialisation"
    # All adversaries of a row use the row's paradigm net: identical inputs give identical actions.
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    obs = TensorDict(
        {
            "adversary": TensorDict(
                {
                    "observation": TensorDict(
                        {
                            "agents": torch.ones(2, 3, 3, 2),
                            "goal": torch.ones(2, 3, 2),
                            "velocity": torch.zeros(2, 3, 2),
                        },
                        [2, 3],
                    )
                },
                [2, 3],
            ),
            "state": TensorDict({"paradigm": torch.tensor([[0], [1]])}, [2]),
        },
        [2],
    )
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        act = actor(obs)["adversary", "action"]
    assert torch.allclose(act[0, 0], act[0, 1]) and torch.allclose(act[0, 0], act[0, 2])
    assert not torch.allclose(act[0, 0], act[1, 0])


def test_one_adversary_pass_equals_a_reduced_loss_on_each_paradigms_rows(tmp_path):
    from torchrl.objectives import ClipPPOLoss

    from navrl.training.ppo import group_keys

    # No entropy term: TanhNormal's entropy is a Monte-Carlo estimate, drawn anew on every call.
    trainer = Trainer(tiny_config("algo.entropy_coeff=0"), tmp_path)
    flat = _batch(trainer).reshape(-1)
    code = flat["state", "paradigm"].reshape(-1)
    assert all(bool((code == p).any()) for p in (0, 1, 2)), "the tiny batch mixes the paradigms"
    flat["state", "active"][: flat.shape[0] // 3, 2] = False  # some invalid samples too
    trainer.learner.mark_valid(flat, "adversary")
    learner = trainer.learner.learners["adversary"]
    algo = trainer.cfg.algo
    reference = ClipPPOLoss(
        actor_network=learner.actor,
        critic_network=learner.critic,
        clip_epsilon=algo.clip_epsilon,
        entropy_coeff=algo.entropy_coeff,
        critic_coeff=algo.critic_coeff,
        loss_critic_type="l2",
        normalize_advantage=False,
    )
    reference.set_keys(**group_keys("adversary"))
    reference.loss_mask_key = ("adversary", "valid")
    params = [p for p in learner.actor.parameters()] + [p for p in learner.critic.parameters()]

    expected, per_paradigm = 0.0, {}
    for p in (0, 1, 2):
        out = reference(flat[code == p])
        per_paradigm[p] = float(out["loss_objective"].detach())
        expected = expected + out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
    expected_grads = torch.autograd.grad(expected, params, allow_unused=True)
    total, stats = trainer.learner._paradigm_terms(learner, flat)
    grads = torch.autograd.grad(total, params, allow_unused=True)
    assert float(total.detach()) == pytest.approx(float(expected.detach()), rel=1e-5, abs=1e-6)
    for p in (0, 1, 2):
        assert stats[f"adversary/p{p}/loss_objective"] == pytest.approx(per_paradigm[p], rel=1e-5, abs=1e-6)
    for got, want in zip(grads, expected_grads):
        if want is None:
            assert got is None or not got.any()
        else:
            assert torch.allclose(got, want, rtol=1e-4, atol=1e-6)
    # Rows of paradigm 1 only: the other paradigms' nets get no gradient.
    only = flat[code == 1]
    total, stats = trainer.learner._paradigm_terms(learner, only)
    assert set(k for k in stats if "/p" in k) == {"adversary/p1/loss_objective", "adversary/p1/loss_critic"}
    total.backward()
    for p in (0, 2):
        assert all(q.grad is None or not q.grad.any() for q in paradigm_parameters(learner.actor, p))


def test_one_update_runs_and_reports_diagnostics(tmp_path):
    trainer = Trainer(tiny_config(), tmp_path)
    data = _batch(trainer)
    ev = trainer.learner.compute_advantages(data)
    stats = trainer.learner.update(data)
    assert "navigator/explained_variance" in ev
    for key in (
        "navigator/kl_approx",
        "navigator/clip_fraction",
        "navigator/entropy",
        "adversary/p0/loss_objective",
        "adversary/p2/grad_norm",
    ):
        assert key in stats, key
    adv = data["navigator", "advantage"]
    assert abs(float(adv.mean())) < 1e-4 and abs(float(adv.std()) - 1) < 1e-3, "normalised"


def test_inactive_agents_are_left_out_of_the_loss_and_end_their_gae_trajectory(tmp_path):
    trainer = Trainer(tiny_config(), tmp_path)
    data = _batch(trainer)  # [rows, time]
    learner = trainer.learner.learners["adversary"]
    flat = data.reshape(-1)
    # Deactivate adversary 0 everywhere: its samples are not valid and must not move the loss.
    flat["state", "active"][:, 1] = False
    trainer.learner.mark_valid(flat, "adversary")
    valid = flat["adversary", "valid"].squeeze(-1)
    assert not valid[:, 0].any() and valid[:, 1:].all()
    out = learner.loss(flat)
    scrambled = flat.clone()
    scrambled["adversary", "advantage"][:, 0] = 1e6
    scrambled["adversary", "value_target"][:, 0] = -1e6
    again = learner.loss(scrambled)
    for key in ("loss_objective", "loss_critic"):
        assert torch.allclose(out[key], again[key]), key
    # An adversary that leaves mid-trajectory: its GAE stops at that step.
    data = _batch(trainer)
    active = data["state", "active"].clone()
    active[:, 5:, 2] = False
    data["state", "active"] = active
    data["next", "state", "active"] = torch.cat((active[:, 1:], active[:, -1:]), dim=1)
    trainer.learner.mark_valid(data, "adversary")
    assert data["next", "adversary", "terminated"][:, 4, 1].all()  # agent index 2 = adversary 1
    assert not data["adversary", "valid"][:, 5:, 1].any()


def test_one_pass_values_equal_the_critic_on_every_next_observation(tmp_path):
    trainer = Trainer(tiny_config("env.max_steps=5"), tmp_path)  # 16-step batches cross resets
    data = _batch(trainer)
    assert data["next", "done"].any(), "the tiny run should contain episode ends"
    for group in ("navigator", "adversary"):
        critic = trainer.learner.learners[group].critic
        key = (group, "state_value")
        with torch.no_grad():
            trainer.learner.estimate_values(critic, data, key)
            direct = critic(data["next"].select(*critic.in_keys).clone())[key]
            root = critic(data.select(*critic.in_keys).clone())[key]
        assert torch.allclose(data["next", *key], direct, atol=1e-5), group
        assert torch.allclose(data[key], root, atol=1e-5), group


def _flat(module):
    return torch.cat([p.detach().flatten() for p in module.parameters()])


def test_adversaries_can_learn_on_a_slower_timescale(tmp_path):
    trainer = Trainer(tiny_config("algo.adversary_lr_scale=0.25", "algo.lr=4e-4"), tmp_path)
    lrs = {
        name: [g["lr"] for g in g_.optimizer.param_groups] for name, g_ in trainer.learner.learners.items()
    }
    assert lrs["navigator"] == [4e-4] and lrs["adversary"] == [1e-4]


def test_adversaries_stop_learning_after_their_share_of_the_run(tmp_path):
    trainer = Trainer(
        tiny_config("iterations=3", "algo.adversary_train_until=0.3", "eval_episodes=0"), tmp_path
    )
    adversary, navigator = trainer.modules["adversary_actor"], trainer.modules["navigator_actor"]
    seen = [(_flat(adversary), _flat(navigator))]
    update = trainer.learner.update

    def recording(*args, **kwargs):
        out = update(*args, **kwargs)
        seen.append((_flat(adversary), _flat(navigator)))
        return out

    trainer.learner.update = recording
    trainer.run()
    assert len(seen) == 4
    assert not torch.equal(seen[0][0], seen[1][0])  # the first iteration (0 < 0.3 x 3) learns
    assert torch.equal(seen[1][0], seen[2][0]) and torch.equal(seen[2][0], seen[3][0])  # then frozen
    assert not torch.equal(seen[1][1], seen[3][1])  # the navigator learns on

    def adversary_losses(row):
        return [k for k in row if k.startswith("adversary/") and k.endswith("loss_objective")]

    assert adversary_losses(trainer.history[0]) and not adversary_losses(trainer.history[-1])


@pytest.mark.parametrize(
    ("override", "key"),
    [
        ("algo.adversary_lr_scale=0", "algo.adversary_lr_scale"),
        ("algo.adversary_train_until=0", "algo.adversary_train_until"),
        ("algo.adversary_train_until=1.5", "algo.adversary_train_until"),
        ("algo.navigator_advantage_groups=task", "algo.navigator_advantage_groups"),
    ],
)
def test_bad_adversary_timescales_name_the_key(override, key):
    from navrl.config import ConfigError

    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        tiny_config(override)


@pytest.mark.parametrize("groups", ["batch", "opponent"])
def test_navigator_advantages_are_standardised_per_opponent_cell_when_asked(tmp_path, groups):
    from tensordict import TensorDict

    from navrl.config.schema import POOL_CODE_BASE

    trainer = Trainer(tiny_config(f"algo.navigator_advantage_groups={groups}"), tmp_path)
    rows, time = 8, 50
    g = torch.Generator().manual_seed(0)
    # Rows 0-3 learned adversaries, 4-5 pursuit, 6-7 two pool slots (one kind); paradigms differ.
    opponent = torch.tensor([0, 0, 0, 0, 1, 1, POOL_CODE_BASE, POOL_CODE_BASE + 1])
    paradigm = torch.tensor([0, 0, 2, 2, 1, 1, 1, 1])
    scale = torch.tensor([1.0, 1.0, 10.0, 10.0, 0.1, 0.1, 3.0, 3.0])[:, None]
    adv = (torch.randn(rows, time, generator=g) * scale + scale)[..., None, None]
    valid = torch.ones(rows, time, 1, 1, dtype=torch.bool)
    valid[0, :5] = False  # invalid samples are left out of every cell's statistics
    data = TensorDict(
        {
            ("navigator", "advantage"): adv.clone(),
            ("navigator", "valid"): valid,
            ("state", "opponent"): opponent[:, None, None].expand(rows, time, 1).clone(),
            ("state", "paradigm"): paradigm[:, None].expand(rows, time).clone(),
        },
        [rows, time],
    )
    trainer.learner._normalize(trainer.learner.learners["navigator"], data)
    out = data["navigator", "advantage"]
    cells = [[0, 1], [2, 3], [4, 5], [6, 7]] if groups == "opponent" else [list(range(rows))]
    for cell in cells:
        values = out[cell][valid[cell]]
        assert float(values.mean()) == pytest.approx(0.0, abs=1e-5)
        assert float(values.std()) == pytest.approx(1.0, abs=1e-4)
    if groups == "batch":  # one scale for all: the quiet pursuit rows stay quiet
        assert float(out[[4, 5]].std()) < 0.1
