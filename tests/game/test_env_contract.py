"""Env contract: specs, keys and shapes, seeding, partial resets, mixed paradigms, bad input."""

from __future__ import annotations

import pytest
import torch
from torchrl.envs.utils import check_env_specs

from navrl.config import ConfigError
from tests.conftest import act, make_env, place

SCENARIOS = ["chasing", "blocking", "crossing", "mixed", "swap6", "circle", "random"]


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_check_env_specs(scenario):
    env = make_env(scenario, num_envs=4, seed=1)
    check_env_specs(env, seed=1)


@pytest.mark.parametrize("scenario", ["mixed", "swap6"])
def test_every_documented_key_has_its_shape(scenario):
    b = 5
    env = make_env(scenario, num_envs=b, seed=0)
    k, m, n = env.n_navigators, env.n_adversaries, env.n_agents
    td = env.rollout(3, break_when_any_done=False)["next"][:, -1]
    expected = {
        ("navigator", "observation", "lidar"): (b, k, 3, 360),
        ("navigator", "observation", "velocity"): (b, k, 2),
        ("navigator", "observation", "goal_polar"): (b, k, 2),
        ("navigator", "reward"): (b, k, 1),
        ("navigator", "done"): (b, k, 1),
        ("navigator", "terminated"): (b, k, 1),
        ("navigator", "truncated"): (b, k, 1),
        ("state", "pose"): (b, n, 3),
        ("state", "velocity"): (b, n, 2),
        ("state", "half_size"): (b, n),
        ("state", "goal"): (b, k, 2),
        ("state", "tau"): (b, 1),
        ("state", "paradigm"): (b, 1),
        ("done",): (b, 1),
        ("terminated",): (b, 1),
        ("truncated",): (b, 1),
    }
    for term in ("progress", "goal", "collision", "angular", "arrived", "collided"):
        expected["navigator", "info", term] = (b, k, 1)
    if m:
        expected |= {
            ("adversary", "observation", "agents"): (b, m, n - 1, 2),
            ("adversary", "observation", "goal"): (b, m, 2),
            ("adversary", "observation", "velocity"): (b, m, 2),
            ("adversary", "reward"): (b, m, 1),
            ("adversary", "done"): (b, m, 1),
        }
        for term in ("closing", "hit", "protagonist_progress"):
            expected["adversary", "info", term] = (b, m, 1)
    else:
        assert "adversary" not in td
    for key, shape in expected.items():
        assert tuple(td.get(key).shape) == shape, key


def test_lidar_observation_in_range_and_stacked_oldest_first():
    env = make_env("chasing", num_envs=4, seed=0, tau=1.0)
    td = env.reset()
    lidar0 = td["navigator", "observation", "lidar"]
    assert torch.equal(lidar0[:, :, 0], lidar0[:, :, 2]), "reset fills every frame with the first scan"
    nxt = act(env, td, [1.0, 0.5], [1.0, 0.0])
    lidar1 = nxt["navigator", "observation", "lidar"]
    assert torch.equal(lidar1[:, :, 1], lidar0[:, :, 2])
    assert not torch.equal(lidar1[:, :, 2], lidar0[:, :, 2])
    assert lidar1.min() >= 0 and lidar1.max() <= 3.5


def test_same_seed_same_rollout_different_seed_differs():
    def roll(seed):
        env = make_env("mixed", num_envs=6, seed=seed, tau=0.7)
        torch.manual_seed(123)  # the random policy draws from the global RNG
        return env.rollout(30, break_when_any_done=False)

    a, b, c = roll(3), roll(3), roll(4)
    for key in [("next", "state", "pose"), ("next", "adversary", "observation", "agents")]:
        assert torch.equal(a[key], b[key]), key
    assert not torch.equal(a["next", "state", "pose"], c["next", "state", "pose"])


def test_set_seed_reproduces_layouts():
    env = make_env("random", num_envs=8, seed=0)
    env.set_seed(11)
    first = env.reset()["state", "pose"]
    env.set_seed(11)
    assert torch.equal(env.reset()["state", "pose"], first)


def test_partial_reset_leaves_other_rows_untouched():
    def pair():
        env = make_env("mixed", num_envs=6, seed=0, tau=0.5)
        return env, act(env, env.reset(), [0.5, 0.3], [0.5, 0.2])

    (env, nxt), (twin, twin_nxt) = pair(), pair()
    mask = torch.tensor([True, False, True, False, False, False])
    inp = nxt.clone().exclude("state")  # ("state", "pose") in a reset td is an explicit placement
    inp["_reset"] = mask[:, None]
    out = env.reset(inp)
    keep = ~mask
    for key in [("navigator", "observation", "lidar"), ("navigator", "observation", "goal_polar")]:
        assert torch.equal(out[key][keep], nxt[key][keep]), key
        assert not torch.equal(out[key][mask], nxt[key][mask]), key
    assert (out["state", "step_count"][mask] == 0).all()
    # The env's own state in the other rows is untouched: they step on exactly like a twin's.
    after = act(env, out, [0.7, -0.2], [0.3, 0.1])
    twin_after = act(twin, twin_nxt, [0.7, -0.2], [0.3, 0.1])
    for key in [("state", "pose"), ("navigator", "observation", "lidar"), ("state", "step_count")]:
        assert torch.equal(after[key][keep], twin_after[key][keep]), key
    assert (after["state", "step_count"][mask] == 1).all()


def test_mixed_batch_holds_all_paradigms_with_their_layouts():
    env = make_env("mixed", num_envs=30, seed=0)
    td = env.reset()
    para = td["state", "paradigm"].squeeze(-1)
    assert set(para.tolist()) == {0, 1, 2}
    pose, goal = td["state", "pose"], td["state", "goal"][:, 0]
    to_prot = torch.linalg.vector_norm(pose[:, 1:, :2] - pose[:, :1, :2], dim=-1)
    to_goal = torch.linalg.vector_norm(pose[:, 1:, :2] - goal[:, None], dim=-1)
    assert (to_prot[para == 0] <= 2.0 + 1e-5).all(), "chasing: adversaries around the protagonist"
    assert (to_goal[para == 1] <= 2.0 + 1e-5).all(), "blocking: adversaries around the goal"


def test_tau_changes_take_effect_at_next_reset_only():
    env = make_env("chasing", num_envs=4, seed=0, tau=0.0)
    td = env.reset()
    assert torch.allclose(td["state", "half_size"][:, 1:], torch.tensor(0.05))
    env.set_tau(torch.tensor([1.0, 0.0, 0.5, 1.0]))
    nxt = act(env, td, [0.0, 0.0], [1.5, 0.0])
    assert (nxt["state", "tau"] == 0).all()
    assert torch.allclose(nxt["state", "velocity"][:, 1:, 0], torch.tensor(0.0)), "v_max(0) = 0"
    inp = nxt.clone().exclude("state")
    inp["_reset"] = torch.tensor([[True], [True], [False], [True]])
    after = act(env, env.reset(inp), [0.0, 0.0], [1.5, 0.0])
    assert after["state", "tau"].squeeze(-1).tolist() == [1.0, 0.0, 0.0, 1.0], "row 2 not reset yet"
    sides = 2 * after["state", "half_size"][:, 1]
    assert torch.allclose(sides, torch.tensor([0.4, 0.1, 0.1, 0.4]))
    assert torch.allclose(after["state", "velocity"][:, 1, 0], torch.tensor([1.5, 0.0, 0.0, 1.5]))


def test_bad_tau_rejected():
    env = make_env("chasing", num_envs=2)
    with pytest.raises(ValueError, match=r"tau must lie in \[0, 1\]"):
        env.set_tau(1.5)
    with pytest.raises(ConfigError, match=r"scenario.tau=-0.1.*\[0.0, 1.0\]"):
        make_env("chasing", num_envs=2, tau=-0.1)


def test_nan_action_raises_and_out_of_box_is_clipped(far_adversaries):
    env = make_env("chasing", num_envs=1, seed=0, tau=0.4)
    td = place(env, [[0.0, 0.0, 0.0], *far_adversaries], [[5.0, 0.0]])
    with pytest.raises(ValueError, match="NaN in the navigator action"):
        act(env, td, [float("nan"), 0.0])
    nxt = act(env, td, [7.0, -9.0], [9.0, 3.0])
    assert torch.allclose(nxt["state", "velocity"][0, 0], torch.tensor([1.0, -1.0]))
    assert torch.allclose(nxt["state", "velocity"][0, 1], torch.tensor([0.6, 1.0])), "v_max(0.4)=0.6"


def test_explicit_placement_starts_exactly_there_and_rejects_overlap(far_adversaries):
    env = make_env("chasing", num_envs=2, seed=0)
    pose = [[1.0, 2.0, 0.3], *far_adversaries]
    td = place(env, pose, [[4.0, 2.0]], half_size=[0.1, 0.2, 0.2, 0.2])
    assert torch.allclose(td["state", "pose"][0], torch.tensor(pose))
    assert torch.allclose(td["state", "half_size"][1], torch.tensor([0.1, 0.2, 0.2, 0.2]))
    assert torch.allclose(td["navigator", "observation", "goal_polar"][0, 0, 0], torch.tensor(3.0))
    clash = [[0.0, 0.0, 0.0], [0.25, 0.0, 0.0], *far_adversaries[1:]]
    with pytest.raises(ValueError, match="overlaps"):
        place(env, clash, [[4.0, 0.0]], half_size=[0.1, 0.2, 0.2, 0.2])
    with pytest.raises(ValueError, match="goal outside the arena"):
        place(env, pose, [[40.0, 0.0]])
    with pytest.raises(ValueError, match="shape"):
        place(env, [[0.0, 0.0, 0.0]], [[4.0, 0.0]])


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("navigator_half_size", -0.1, r"env.limits.navigator_half_size=-0.1"),
        ("n_beams", 0, r"env.lidar.n_beams=0.*>= 1"),
        ("paradigms", ["chasing", "dancing"], r"scenario.paradigms\[1\]='dancing'.*one of"),
        ("layout", "maze", r"scenario.layout='maze'"),
        ("goal_distance", [4.0, 50.0], r"scenario.goal_distance\[1\]=50.0"),
        ("max_steps", 0, r"env.max_steps=0"),
        ("num_envs", 0, r"num_envs=0"),
        ("rho2", [0.0, 1000.0], r"env.aggressiveness.rho2\[0\]"),
    ],
)
def test_invalid_config_names_key_and_range(key, value, message):
    with pytest.raises(ConfigError, match=message):
        make_env("chasing", **({"num_envs": 2} | {key: value}))


@pytest.mark.parametrize(
    ("scenario", "overrides", "message"),
    [
        ("random", {"ring_share": 1.5}, r"scenario.ring_share=1.5.*\[0.0, 1.0\]"),
        ("circle", {"ring_share": 0.5}, r"scenario.ring_share=0.5.*unless scenario.layout is random"),
        ("random", {"ring_share": 0.5, "ring_radius": [0.5, 3.0]}, r"scenario.ring_radius\[0\]=0.5"),
        ("random", {"ring_share": 0.5, "ring_radius": [3.0, 9.5]}, r"scenario.ring_radius\[1\]=9.5"),
    ],
)
def test_bad_ring_crossings_fail_naming_the_key(scenario, overrides, message):
    with pytest.raises(ConfigError, match=message):
        make_env(scenario, num_envs=2, **overrides)


def test_ring_share_mixes_ring_crossings_into_the_random_layout():
    env = make_env("random", num_envs=64, seed=3, n_navigators=6, ring_share=0.5)
    td = env.reset()
    pose, goal = td["state", "pose"][..., :2], td["state", "goal"]
    centre = (pose + goal) / 2
    # A ring row: every robot's start-goal midpoint is the same point (antipodal goals).
    ring = (centre - centre[:, :1]).norm(dim=-1).amax(-1) < 1e-4
    assert 16 <= int(ring.sum()) <= 48  # about half of 64 rows
    r = (pose[ring] - centre[ring]).norm(dim=-1)
    assert float(r.min()) >= 2.5 - 1e-4 and float(r.max()) <= 4.0 + 1e-4
    assert float((r - r[:, :1]).abs().max()) < 1e-4
    # The env says which rows are ring crossings (teacher.scene_ring reads it), and keeps it.
    assert torch.equal(td["state", "ring"].reshape(-1), ring)
    assert torch.equal(env.rand_step(td)["next", "state", "ring"].reshape(-1), ring)
    plain = make_env("random", num_envs=64, seed=3, n_navigators=6).reset()
    assert not bool(plain["state", "ring"].any())
    plain_centre = (plain["state", "pose"][..., :2] + plain["state", "goal"]) / 2
    assert not bool(((plain_centre - plain_centre[:, :1]).norm(dim=-1).amax(-1) < 1e-4).any())


def test_unknown_and_ambiguous_override_keys():
    from navrl.config import _resolve_key

    with pytest.raises(ConfigError, match="unknown config key 'n_beamz'"):
        make_env("chasing", n_beamz=3)
    with pytest.raises(ConfigError, match="ambiguous config key 'x'"):
        _resolve_key("x", ["a.x", "b.x"])
    env = make_env("chasing", num_envs=2, **{"env.lidar.n_beams": 90, "max_steps": 7})
    assert env.cfg.env.lidar.n_beams == 90 and env.cfg.env.max_steps == 7
    assert env.reset()["navigator", "observation", "lidar"].shape[-1] == 90


def test_env_moves_to_device_and_keeps_stepping():
    env = make_env("chasing", num_envs=2, seed=0)
    env = env.to("cpu")
    assert env.rollout(5).device == torch.device("cpu")
    if torch.cuda.is_available():
        env = env.to("cuda")
        out = env.rollout(5)
        assert out["next", "navigator", "observation", "lidar"].is_cuda


def test_rollout_keeps_terminal_observations_and_starts_fresh_after_reset():
    env = make_env("chasing", num_envs=16, seed=0, tau=1.0)
    torch.manual_seed(0)
    ro = env.rollout(40, break_when_any_done=False)
    done = ro["next", "done"].squeeze(-1)  # [B, T]
    assert done[:, :-1].any(), "tau=1 random adversaries should end some episodes"
    nxt_pose, pose = ro["next", "state", "pose"], ro["state", "pose"]
    steps_next, steps = ro["next", "state", "step_count"], ro["state", "step_count"]
    b, t = torch.nonzero(done[:, :-1], as_tuple=True)
    # After a done step the next root state is a fresh episode ...
    assert (steps[b, t + 1] == 0).all()
    # ... while the stored "next" of the done step is the terminal state, not the reset one.
    assert (steps_next[b, t] >= 1).all()
    assert not torch.equal(nxt_pose[b, t], pose[b, t + 1])
    # Where not done, next state at t is the state at t+1.
    keep_b, keep_t = torch.nonzero(~done[:, :-1], as_tuple=True)
    assert torch.equal(nxt_pose[keep_b, keep_t], pose[keep_b, keep_t + 1])
    lidar_next = ro["next", "navigator", "observation", "lidar"]
    lidar = ro["navigator", "observation", "lidar"]
    assert torch.equal(lidar_next[keep_b, keep_t], lidar[keep_b, keep_t + 1])


def test_compiled_step_matches_eager_step():
    def roll(compiled):
        env = make_env("mixed", num_envs=8, seed=5, tau=0.8, compile=compiled)
        torch.manual_seed(0)
        return env.rollout(12, break_when_any_done=False)

    eager, compiled = roll(False), roll(True)
    for key in [
        ("next", "state", "pose"),
        ("next", "navigator", "observation", "lidar"),
        ("next", "navigator", "reward"),
        ("next", "adversary", "reward"),
        ("next", "adversary", "observation", "agents"),
        ("next", "done"),
    ]:
        torch.testing.assert_close(compiled[key], eager[key], atol=1e-4, rtol=1e-4)


@pytest.mark.parametrize("scenario", ["mixed", "random"])
def test_compiled_resets_place_and_observe_as_the_eager_ones(scenario):
    # Rows end every 6 steps, so most steps reset a few rows: the compiled placement and first
    # observation must take the same draws from the env's RNG and give the eager values.
    def roll(compiled):
        env = make_env(scenario, num_envs=16, seed=7, tau=1.0, compile=compiled, max_steps=6)
        td, roots = env.reset(), []
        torch.manual_seed(0)
        for _ in range(20):
            for key in env.full_action_spec.keys(True, True):
                td[key] = env.full_action_spec[key].rand()
            _, td = env.step_and_maybe_reset(td)
            roots.append(td.select("state", "navigator", *(["adversary"] if env.adversarial else [])).clone())
        return torch.stack(roots), env.rng.get_state()

    (eager, eager_rng), (compiled, compiled_rng) = roll(False), roll(True)
    assert torch.equal(eager_rng, compiled_rng)  # the same number of draws, in the same order
    keys = [("state", "pose"), ("state", "goal"), ("navigator", "observation", "lidar")]
    if scenario == "mixed":
        keys += [("adversary", "observation", "agents"), ("adversary", "observation", "goal")]
    for key in keys:
        torch.testing.assert_close(compiled[key], eager[key], atol=1e-4, rtol=1e-4)


def test_fast_step_and_maybe_reset_equals_torchrl_generic_path():
    from torchrl.envs import EnvBase

    def run(fast):
        env = make_env("mixed", num_envs=16, seed=2, tau=1.0)
        gen = torch.Generator().manual_seed(0)
        td, frames = env.reset(), []
        for _ in range(25):
            for g in env.group_map:
                shape = env.full_action_spec[g, "action"].shape
                td[g, "action"] = torch.rand(shape, generator=gen) * 2 - 0.5
            stepped, td = env.step_and_maybe_reset(td) if fast else EnvBase._step_and_maybe_reset(env, td)
            frames.append((stepped.clone(), td.clone()))
        return frames

    fast, generic = run(True), run(False)
    assert any(s["next", "done"].any() for s, _ in fast), "some rows must have been reset"
    for (fs, fr), (gs, gr) in zip(fast, generic):
        assert set(fr.keys(True, True)) == set(gr.keys(True, True))
        for key in gr.keys(True, True):
            assert torch.equal(fr[key], gr[key]), key
        for key in gs.keys(True, True):
            assert torch.equal(fs[key], gs[key]), key


def test_tau_carried_in_the_step_tensordict_reaches_the_next_reset():
    env = make_env("chasing", num_envs=3, seed=0, tau=0.0)
    td = env.reset()
    td["tau"] = torch.full((3, 1), 0.75)
    nxt = act(env, td, [0.0, 0.0])
    assert (nxt["state", "tau"] == 0).all(), "running episodes keep their tau"
    assert torch.allclose(env.tau, torch.tensor(0.75))
    inp = nxt.clone().exclude("state")
    inp["_reset"] = torch.ones(3, 1, dtype=torch.bool)
    out = env.reset(inp)
    assert torch.allclose(out["state", "tau"], torch.tensor(0.75))
    assert torch.allclose(out["state", "half_size"][:, 1:], torch.tensor((0.1 + 0.75 * 0.3) / 2))
