"""Past snapshots of the learned adversaries (``env.opponents.pool_fraction``, ``pool.every``):
the env's draw of pooled rows, the module that plays them, and the trainer that refreshes it."""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from navrl.config import ConfigError
from navrl.config.schema import POOL_CODE_BASE, SCRIPTED_STRATEGIES, EnvConfig, GameConfig, OpponentConfig
from navrl.game import NavigationGame
from navrl.game.scripted import OpponentMix
from navrl.models.builders import make_adversary_actor
from navrl.studies.robust import result_relevant_env
from navrl.training import Trainer
from navrl.training.checkpoint import load_checkpoint
from navrl.training.pool import AdversaryPool
from navrl.training.ppo import PPOLearner
from tests.training.conftest import tiny_config

ADV = "adversary"
POOLED = ["env.opponents.pool_fraction=0.5", "env.opponents.pool_slots=2", "pool.every=1"]


def _game(**opponents) -> GameConfig:
    env = dataclasses.replace(EnvConfig(compile=False), opponents=OpponentConfig(**opponents))
    return GameConfig(env=env, num_envs=400, seed=4)


def test_the_env_draws_pooled_rows_after_the_scripted_ones():
    env = NavigationGame(_game(scripted_fraction=0.25, pool_fraction=0.5, pool_slots=3))
    code = env.reset()["state", "opponent"].squeeze(-1)
    pooled = code >= POOL_CODE_BASE
    scripted = (code > 0) & ~pooled
    assert 0.4 < float(pooled.float().mean()) < 0.6
    assert 0.15 < float(scripted.float().mean()) < 0.35
    assert set(code[pooled].unique().tolist()) == {POOL_CODE_BASE + s for s in range(3)}
    assert env.full_observation_spec["state", "opponent"].space.n == POOL_CODE_BASE + 3
    check_env_specs(env)
    # Without a pool the code space is what it was (critics trained before the pool still fit).
    plain = NavigationGame(_game(scripted_fraction=0.25))
    assert plain.full_observation_spec["state", "opponent"].space.n == 1 + len(SCRIPTED_STRATEGIES)


def test_the_scripted_mix_leaves_pooled_rows_to_the_pool():
    env = NavigationGame(_game(scripted_fraction=0.3, pool_fraction=0.7))
    td = env.reset()
    learned = torch.full(td["state", "pose"][:, 1:, :2].shape, 0.123)
    td.set((ADV, "action"), learned.clone())
    out = OpponentMix(env.cfg.env)(td)[ADV, "action"]
    code = td["state", "opponent"].squeeze(-1)
    keep = (code == 0) | (code >= POOL_CODE_BASE)
    assert keep.any() and (~keep).any()
    assert torch.equal(out[keep], learned[keep]) and not torch.equal(out[~keep], learned[~keep])


def _pool_td(codes: list[int]) -> tuple[NavigationGame, TensorDict]:
    env = NavigationGame(dataclasses.replace(_game(), num_envs=len(codes)))
    td = env.reset()
    td.set(("state", "opponent"), torch.tensor(codes)[:, None])
    return env, td


def test_the_pool_replaces_only_its_rows_with_its_slots_actions():
    base = POOL_CODE_BASE
    env, td = _pool_td([0, base, base + 1, 1, base + 1])
    spec_o, spec_a = env.full_observation_spec, env.full_action_spec
    actor = make_adversary_actor(spec_o, spec_a, deterministic=True)
    pool = AdversaryPool(actor, slots=2)
    with torch.no_grad():
        for p in pool.snapshots[1].parameters():
            p.add_(torch.randn_like(p))  # slot 1: another policy
        expected = [s(td.clone()).get((ADV, "action")) for s in pool.snapshots]
    learned = torch.full(expected[0].shape, 0.5)
    td.set((ADV, "action"), learned.clone())
    out = pool(td)[ADV, "action"]
    assert torch.equal(out[[0, 3]], learned[[0, 3]])  # learned and scripted rows: untouched
    # Each slot runs on its own rows only: the same maths, a smaller batch (last-bit differences).
    torch.testing.assert_close(out[1], expected[0][1])
    torch.testing.assert_close(out[[2, 4]], expected[1][[2, 4]])
    assert not torch.equal(expected[0][[2, 4]], expected[1][[2, 4]])


def test_sampled_pool_actions_come_from_each_rows_own_slot():
    # One draw serves every slot: each row's sample must still follow its own slot's distribution.
    base = POOL_CODE_BASE
    codes = [base, base + 1, 0, base + 2] * 50
    env, td = _pool_td(codes)
    actor = make_adversary_actor(env.full_observation_spec, env.full_action_spec)
    pool = AdversaryPool(actor, slots=3)
    box = env.full_action_spec[ADV, "action"].space
    low, high = box.low.reshape(-1, 2)[0], box.high.reshape(-1, 2)[0]
    with torch.no_grad():
        for slot, bias in enumerate((4.0, -4.0, 0.0)):  # saturate to the box's top, bottom, middle
            for net in pool.snapshots[slot].module[0].module.nets:
                net.head.loc.weight.zero_()
                net.head.loc.bias.fill_(bias)
                net.head.log_std.fill_(-4.0)
    td.set((ADV, "action"), torch.zeros(td["state", "pose"][:, 1:, :2].shape))
    torch.manual_seed(0)
    out = pool(td)[ADV, "action"]
    code = torch.tensor(codes)
    span = high - low
    top, bottom, middle = out[code == base], out[code == base + 1], out[code == base + 2]
    assert ((top - low) / span > 0.99).all() and ((bottom - low) / span < 0.01).all()
    assert ((middle - low) / span - 0.5).abs().max() < 0.1 and middle.std() > 0  # sampled, not the mean
    assert torch.equal(out[code == 0], torch.zeros_like(out[code == 0]))


def test_a_pool_needs_a_probabilistic_actor():
    env, _ = _pool_td([0])
    actor = make_adversary_actor(env.full_observation_spec, env.full_action_spec)
    with pytest.raises(ValueError, match="probabilistic actor"):
        AdversaryPool(actor.module[0], slots=2)


def test_snapshots_copy_the_actor_into_the_oldest_slot_and_stay_frozen():
    env, _ = _pool_td([0])
    actor = make_adversary_actor(env.full_observation_spec, env.full_action_spec)
    pool = AdversaryPool(actor, slots=2)
    assert not any(p.requires_grad for p in pool.parameters())

    def flat(module):
        return torch.cat([p.detach().flatten() for p in module.parameters()])

    start = flat(actor)
    assert all(torch.equal(flat(s), start) for s in pool.snapshots)  # every slot: the initial actor
    versions = []
    for _ in range(3):
        with torch.no_grad():
            for p in actor.parameters():
                p.add_(1.0)
        versions.append(flat(actor))
        pool.snapshot(actor)
    # Slots 0, 1, then 0 again: slot 0 holds the third version, slot 1 the second.
    assert int(pool.taken) == 3
    assert torch.equal(flat(pool.snapshots[0]), versions[2])
    assert torch.equal(flat(pool.snapshots[1]), versions[1])
    with torch.no_grad():
        for p in actor.parameters():
            p.add_(1.0)
    assert torch.equal(flat(pool.snapshots[0]), versions[2])  # copies, not views


def test_pooled_rows_leave_the_adversary_loss():
    rows, time, m = 3, 2, 3
    code = torch.tensor([0, POOL_CODE_BASE, POOL_CODE_BASE + 1])[:, None, None].expand(rows, time, 1)
    state = TensorDict(
        {"active": torch.ones(rows, time, 1 + m, dtype=torch.bool), "opponent": code.clone()}, [rows, time]
    )
    flags = {k: torch.zeros(rows, time, m, 1, dtype=torch.bool) for k in ("terminated", "done")}
    data = TensorDict(
        {
            "state": state,
            ADV: TensorDict({"action": torch.zeros(rows, time, m, 2)}, [rows, time]),
            "next": TensorDict({"state": state.clone(), ADV: TensorDict(flags, [rows, time])}, [rows, time]),
        },
        [rows, time],
    )
    PPOLearner.mark_valid(data, ADV)
    valid = data[ADV, "valid"].squeeze(-1)
    assert valid[0].all() and not valid[1:].any()


def test_a_pooled_run_snapshots_every_k_iterations_checkpoints_the_pool_and_exports_actors_only(tmp_path):
    trainer = Trainer(tiny_config(*POOLED, "eval_episodes=0", "iterations=3"), tmp_path)
    trainer.run()
    pool = trainer.modules["adversary_pool"]
    assert int(pool.taken) == 3
    actor = trainer.modules["adversary_actor"].state_dict()
    newest = pool.snapshots[0].state_dict()  # third snapshot (slots 0, 1, 0): the final actor
    assert all(torch.equal(newest[k], v) for k, v in actor.items())
    last = load_checkpoint(tmp_path / "checkpoints" / "last.pt")
    assert "adversary_pool" in last["modules"]
    assert set(load_checkpoint(tmp_path / "policy.pt")["modules"]) == {"navigator_actor", "adversary_actor"}
    resume = f"resume={tmp_path}/checkpoints/last.pt"
    resumed = Trainer(tiny_config(*POOLED, "eval_episodes=0", "iterations=4", resume), tmp_path / "r")
    again = resumed.modules["adversary_pool"].state_dict()
    for key, value in last["modules"]["adversary_pool"].items():
        assert torch.equal(again[key], value)


def test_a_league_holds_its_slots_for_the_whole_run_and_snapshots_rotate_over_the_rest(tmp_path):
    # Two other runs' adversaries (distinct weights) in slots 0-1; slot 2 rotates the run's own.
    donors = []
    for i in range(2):
        donor = Trainer(tiny_config("eval_episodes=0", "iterations=1", f"seed={10 + i}"), tmp_path / f"d{i}")
        donors.append(donor.export_policy(tmp_path / f"donor{i}.pt"))
    league = f"pool.league=[{donors[0]},{donors[1]}]"
    overrides = ("env.opponents.pool_fraction=0.5", "env.opponents.pool_slots=3", "pool.every=1")
    trainer = Trainer(tiny_config(*overrides, league, "eval_episodes=0", "iterations=2"), tmp_path / "run")
    pool = trainer.modules["adversary_pool"]
    wanted = [load_checkpoint(d)["modules"]["adversary_actor"] for d in donors]
    assert pool.fixed == 2
    trainer.run()
    for slot in (0, 1):
        state = pool.snapshots[slot].state_dict()
        assert all(torch.equal(state[k], v) for k, v in wanted[slot].items())
    assert any(not torch.equal(wanted[0][k], wanted[1][k]) for k in wanted[0])  # two distinct sets
    actor = trainer.modules["adversary_actor"].state_dict()
    newest = pool.snapshots[2].state_dict()
    assert int(pool.taken) == 2 and all(torch.equal(newest[k], v) for k, v in actor.items())


def test_a_pool_of_league_slots_only_takes_no_snapshot():
    env, _ = _pool_td([0])
    actor = make_adversary_actor(env.full_observation_spec, env.full_action_spec)
    pool = AdversaryPool(actor, slots=2, fixed=2)
    before = [p.clone() for p in pool.parameters()]
    with torch.no_grad():
        for p in actor.parameters():
            p.add_(1.0)
    assert pool.snapshot(actor) is None
    assert all(torch.equal(a, b) for a, b in zip(before, pool.parameters()))
    with pytest.raises(ValueError, match="fixed"):
        AdversaryPool(actor, slots=2, fixed=3)


def test_a_league_file_without_fitting_adversaries_is_refused_naming_the_entry(tmp_path):
    from navrl.training.checkpoint import CheckpointError

    overrides = ("env.opponents.pool_fraction=0.5", "env.opponents.pool_slots=2")
    with pytest.raises(CheckpointError, match=r"pool\.league\[0\] 'drlmaca' holds no adversary actor"):
        Trainer(tiny_config(*overrides, "pool.league=[drlmaca]"), tmp_path / "a")
    with pytest.raises(CheckpointError, match="no shipped policy 'navrl_nope'"):
        Trainer(tiny_config(*overrides, "pool.league=[navrl_nope]"), tmp_path / "b")
    wide = Trainer(
        tiny_config("eval_episodes=0", "iterations=1", "model.adversary_hidden=16"), tmp_path / "w"
    ).export_policy(tmp_path / "wide.pt")
    with pytest.raises(CheckpointError, match=r"pool\.league\[0\].*does not match"):
        Trainer(tiny_config(*overrides, f"pool.league=[{wide}]"), tmp_path / "c")


def test_pooled_training_rows_are_played_by_the_pool(tmp_path):
    trainer = Trainer(tiny_config(*POOLED, "env.opponents.pool_fraction=1.0"), tmp_path)
    pool = trainer.modules["adversary_pool"]
    with torch.no_grad():  # every snapshot: the action tanh(0.321) squashed into the box, noise ~1e-9
        for net in (n for s in pool.snapshots for n in s.module[0].module.nets):
            net.head.loc.weight.zero_()
            net.head.loc.bias.fill_(0.321)
            net.head.log_std.fill_(-20.0)
    collector = trainer._collector(1)
    try:
        data = next(iter(collector))
    finally:
        collector.shutdown()
    assert torch.all(data["state", "opponent"] >= POOL_CODE_BASE)
    probe = NavigationGame(dataclasses.replace(trainer.cfg.game(), num_envs=1))
    box = probe.full_action_spec[ADV, "action"].space
    low, high = box.low.reshape(-1, 2)[0], box.high.reshape(-1, 2)[0]
    expected = low + (high - low) * (math.tanh(0.321) + 1) / 2
    action = data[ADV, "action"]  # every row's adversaries: the pool's one action
    torch.testing.assert_close(action, expected.expand_as(action), atol=1e-5, rtol=0)


def test_cached_robust_cells_keep_their_keys_while_no_row_is_pooled():
    from navrl.config.study_schema import StudyConfig

    env = result_relevant_env(StudyConfig())
    assert "pool_fraction" not in env["opponents"] and "pool_slots" not in env["opponents"]
    pooled = StudyConfig(env=dataclasses.replace(EnvConfig(), opponents=OpponentConfig(pool_fraction=0.2)))
    assert result_relevant_env(pooled)["opponents"]["pool_fraction"] == 0.2


@pytest.mark.parametrize(
    ("overrides", "key"),
    [
        (["env.opponents.scripted_fraction=0.6", "env.opponents.pool_fraction=0.5"], "pool_fraction"),
        (["env.opponents.pool_slots=0"], "env.opponents.pool_slots"),
        (["pool.every=0"], "pool.every"),
        (["env.opponents.pool_fraction=0.2", "algo.train_adversaries=false"], "env.opponents.pool_fraction"),
        (["env.opponents.pool_fraction=0.2", "scenario=swap6"], "env.opponents.pool_fraction"),
        (["pool.league=[navrl_robust]"], "pool.league"),
        (["env.opponents.pool_fraction=0.2", "env.opponents.pool_slots=1", "pool.league=[a,b]"], "league"),
        (["env.opponents.pool_fraction=0.2", "pool.league=[' ']"], "pool.league"),
    ],
)
def test_bad_pool_settings_fail_at_start_up_naming_the_key(overrides, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        tiny_config(*overrides)


@pytest.mark.timeout(300)
def test_a_snapshot_reaches_every_collector_worker(tmp_path):
    from navrl.models.heads import GaussianHead

    overrides = (
        *POOLED,
        "env.opponents.pool_fraction=1.0",
        "collector.workers=2",
        "collector.envs_per_worker=3",
    )
    trainer = Trainer(tiny_config(*overrides), tmp_path)
    actor, pool = trainer.modules["adversary_actor"], trainer.modules["adversary_pool"]
    collector = trainer._collector(2)
    try:
        batches = iter(collector)
        before = next(batches)
        with torch.no_grad():  # an actor that always drives at the top of its action box
            for head in (m for m in actor.modules() if isinstance(m, GaussianHead)):
                head.loc.weight.zero_()
                head.loc.bias.fill_(8.0)
                head.log_std.fill_(-12.0)
        for _ in range(pool.slots):
            pool.snapshot(actor)
        collector.update_policy_weights_()
        after = next(batches)
    finally:
        collector.shutdown()
    high = NavigationGame(trainer.cfg.game()).full_action_spec[ADV, "action"].space.high[0]  # [M, 2]
    gap = lambda data: (data[ADV, "action"] - high).abs().amax(dim=(-1, -2))  # noqa: E731
    assert before.batch_size[0] == 2 and float(gap(before).max()) > 0.1  # [workers, envs, time]
    for worker in range(2):
        assert float(gap(after)[worker].max()) < 1e-3, f"worker {worker} still plays the old pool"
