"""The navigator's conv LIDAR trunk, actor and critic nets (paper Fig. 2)."""

from __future__ import annotations

import pytest
import torch

from navrl.config.model_schema import ModelConfig
from navrl.models import (
    LidarEncoder,
    NavigatorActorNet,
    NavigatorCriticNet,
    conv_out_len,
    lidar_features,
    normalise_scan,
)

MAX_RANGE = 3.5


def _inputs(*batch, frames=3, beams=360, seed=0):
    g = torch.Generator().manual_seed(seed)
    lidar = torch.rand(*batch, frames, beams, generator=g) * MAX_RANGE
    return lidar, torch.randn(*batch, 2, generator=g), torch.randn(*batch, 2, generator=g)


@pytest.mark.parametrize(("beams", "l1", "l2"), [(360, 179, 90), (180, 89, 45), (64, 31, 16)])
def test_conv_output_sizes(beams, l1, l2):
    cfg = ModelConfig()
    assert conv_out_len(beams, 5, 2, 1) == l1
    assert conv_out_len(l1, 3, 2, 1) == l2
    assert lidar_features(beams, cfg) == 32 * l2
    enc = LidarEncoder(3, beams, MAX_RANGE, cfg=cfg)
    lidar, _, _ = _inputs(5, beams=beams)
    convs = enc.conv[:5](normalise_scan(lidar, MAX_RANGE))  # convs, ReLUs and the flatten
    assert convs.shape == (5, 32 * l2)
    assert enc.conv[5].in_features == 32 * l2 and enc.conv[5].out_features == 256
    assert enc.fc[0].in_features == 256 + 4 and enc.fc[0].out_features == 128


def test_360_beams_give_2880_features():
    assert LidarEncoder(3, 360, MAX_RANGE).flat_features == 2880


def test_too_few_beams_is_a_clear_error():
    with pytest.raises(ValueError, match="too few"):
        LidarEncoder(3, 2, MAX_RANGE)


def test_normalise_scan_endpoints():
    scan = torch.tensor([0.0, MAX_RANGE / 2, MAX_RANGE])
    assert torch.allclose(normalise_scan(scan, MAX_RANGE), torch.tensor([-0.5, 0.0, 0.5]))


@pytest.mark.parametrize(("reading", "expected"), [(MAX_RANGE, 0.5), (0.0, -0.5), (1.75, 0.0)])
def test_the_first_conv_sees_scaled_scans(reading, expected):
    enc = LidarEncoder(3, 360, MAX_RANGE)
    seen = []
    enc.conv[0].register_forward_hook(lambda mod, inp, out: seen.append(inp[0]))
    enc(torch.full((2, 3, 360), reading), torch.zeros(2, 2), torch.zeros(2, 2))
    assert seen[0].shape == (2, 3, 360)
    assert torch.allclose(seen[0], torch.full_like(seen[0], expected))


def test_leading_batch_dims_are_flattened_and_restored():
    torch.manual_seed(0)
    enc = LidarEncoder(3, 360, MAX_RANGE)
    lidar, goal, vel = _inputs(2, 3, 4)
    out = enc(lidar, goal, vel)
    assert out.shape == (2, 3, 4, 128)
    flat = enc(lidar.reshape(24, 3, 360), goal.reshape(24, 2), vel.reshape(24, 2))
    assert torch.allclose(out.reshape(24, 128), flat, atol=1e-6)
    # each row depends on its own inputs only
    single = enc(lidar[1, 2, 3], goal[1, 2, 3], vel[1, 2, 3])
    assert torch.allclose(out[1, 2, 3], single, atol=1e-6)


def test_goal_and_velocity_reach_the_output():
    torch.manual_seed(0)
    enc = LidarEncoder(3, 360, MAX_RANGE)
    lidar, goal, vel = _inputs(4)
    base = enc(lidar, goal, vel)
    assert not torch.allclose(base, enc(lidar, goal + 1.0, vel))
    assert not torch.allclose(base, enc(lidar, goal, vel + 1.0))


def test_wrong_scan_shape_is_rejected():
    enc = LidarEncoder(3, 360, MAX_RANGE)
    with pytest.raises(ValueError, match=r"\[\*B, 3, 360\]"):
        enc(torch.zeros(2, 3, 180), torch.zeros(2, 2), torch.zeros(2, 2))


def test_actor_scale_is_state_independent_and_learnable():
    torch.manual_seed(0)
    net = NavigatorActorNet(3, 360, MAX_RANGE, 2, cfg=ModelConfig(init_log_std=-0.5))
    loc_a, scale_a = net(*_inputs(4, 1, seed=1))
    loc_b, scale_b = net(*_inputs(4, 1, seed=2))
    assert loc_a.shape == scale_a.shape == (4, 1, 2)
    assert not torch.allclose(loc_a, loc_b)
    assert torch.allclose(scale_a, scale_b)
    assert torch.allclose(scale_a, torch.full_like(scale_a, torch.exp(torch.tensor(-0.5)).item()))
    scale_a.sum().backward()
    assert net.head.log_std.grad is not None and net.head.log_std.grad.abs().sum() > 0


def test_critic_has_its_own_encoder():
    torch.manual_seed(0)
    actor = NavigatorActorNet(3, 360, MAX_RANGE)
    critic = NavigatorCriticNet(3, 360, MAX_RANGE)
    assert not {id(p) for p in actor.parameters()} & {id(p) for p in critic.parameters()}
    value = critic(*_inputs(2, 5, 1))
    assert value.shape == (2, 5, 1, 1)
    value.sum().backward()
    assert critic.encoder.conv[0].weight.grad.abs().sum() > 0
    assert actor.encoder.conv[0].weight.grad is None


def test_bf16_trunk_matches_fp32_closely_and_returns_fp32():
    torch.manual_seed(0)
    enc = LidarEncoder(3, 360, MAX_RANGE)
    fast = LidarEncoder(3, 360, MAX_RANGE, cfg=ModelConfig(precision="bf16"))
    fast.load_state_dict(enc.state_dict())
    lidar, goal, vel = _inputs(64)
    ref, out = enc(lidar, goal, vel), fast(lidar, goal, vel)
    assert out.dtype == torch.float32
    assert not torch.equal(ref, out)  # really computed in bf16
    assert (out - ref).abs().max() < 0.05 * ref.abs().max()


def test_auto_precision_is_bf16_exactly_where_the_cpu_has_it(monkeypatch, tmp_path):
    import navrl.models.precision as precision

    flags = tmp_path / "cpuinfo"
    flags.write_text("processor : 0\nflags : fpu sse avx512f amx_bf16 amx_tile\n")
    assert precision.cpu_has_native_bf16.__wrapped__(str(flags))
    flags.write_text("processor : 0\nflags : fpu sse avx2\n")
    assert not precision.cpu_has_native_bf16.__wrapped__(str(flags))
    assert not precision.cpu_has_native_bf16.__wrapped__(str(tmp_path / "missing"))
    torch.manual_seed(0)
    ref = LidarEncoder(3, 360, MAX_RANGE)
    bf16 = LidarEncoder(3, 360, MAX_RANGE, cfg=ModelConfig(precision="bf16"))
    auto = LidarEncoder(3, 360, MAX_RANGE, cfg=ModelConfig(precision="auto"))
    bf16.load_state_dict(ref.state_dict())
    auto.load_state_dict(ref.state_dict())
    inputs = _inputs(16)
    for native, expected in ((True, bf16(*inputs)), (False, ref(*inputs))):
        monkeypatch.setattr(precision, "cpu_has_native_bf16", lambda native=native: native)
        assert torch.equal(auto(*inputs), expected)


def test_unknown_precision_names_the_key():
    with pytest.raises(ValueError, match=r"model\.precision"):
        LidarEncoder(3, 360, MAX_RANGE, cfg=ModelConfig(precision="fp8"))


def test_privileged_critic_reads_the_state_and_the_actor_does_not():
    import navrl
    from navrl.config.model_schema import ModelConfig
    from navrl.models.builders import PRIVILEGED_KEYS, make_navigator_actor, make_navigator_critic
    from navrl.models.navigator import privileged_features

    env = navrl.make_env("chasing", num_envs=3, compile=False)
    cfg = ModelConfig(privileged_critic=True)
    critic = make_navigator_critic(env.full_observation_spec, cfg)
    actor = make_navigator_actor(env.full_observation_spec, env.full_action_spec, cfg)
    assert set(PRIVILEGED_KEYS) <= set(critic.in_keys)
    assert not any(k[0] == "state" for k in actor.in_keys)  # the deployed part sees its sensors only
    td = env.reset()
    value = critic(td.clone())["navigator", "state_value"]
    assert value.shape == (3, 1, 1)
    # Moving one adversary (same scans, goal and velocity) changes the privileged critic's value.
    moved = td.clone()
    moved["state", "pose"][:, 1, :2] += 1.0
    assert not torch.allclose(critic(moved)["navigator", "state_value"], value)
    # Hand-computed features: protagonist at the origin facing +y; adversary 2 m ahead moving at 1 m/s
    # towards it; second adversary removed (all zeros).
    pose = torch.tensor([[[0.0, 0.0, torch.pi / 2], [0.0, 2.0, -torch.pi / 2], [5.0, 5.0, 0.0]]])
    vel = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]]])
    active = torch.tensor([[True, True, False]])
    f = privileged_features(
        pose, vel, active, torch.tensor([[0.5]]), torch.tensor([[1]]), torch.tensor([[2]]), 3, 4
    )
    expected = [2.0, 0.0, -1.0, 0.0, 1.0] + [0.0] * 5 + [0.5] + [0, 1, 0] + [0, 0, 1, 0]
    assert torch.allclose(f, torch.tensor([expected]), atol=1e-5)


@pytest.mark.parametrize(
    ("cin", "cout", "kernel", "stride", "padding", "length"),
    [(3, 32, 5, 2, 1, 360), (32, 32, 3, 2, 1, 179), (4, 8, 3, 1, 0, 17), (2, 5, 7, 3, 3, 40)],
)
def test_channels_last_conv_equals_conv1d(cin, cout, kernel, stride, padding, length):
    """Same state dict, same output and gradients (to float rounding) as nn.Conv1d."""
    from navrl.models.navigator import ChannelsLastConv1d

    torch.manual_seed(0)
    native = torch.nn.Conv1d(cin, cout, kernel, stride, padding).double()
    fast = ChannelsLastConv1d(cin, cout, kernel, stride, padding).double()
    fast.load_state_dict(native.state_dict())
    x = torch.randn(6, cin, length, dtype=torch.float64, requires_grad=True)
    y_native, y_fast = native(x), fast(x)
    assert y_fast.shape == y_native.shape
    torch.testing.assert_close(y_fast, y_native)
    g = torch.randn_like(y_native)
    grads_native = torch.autograd.grad(y_native, (x, native.weight, native.bias), g)
    grads_fast = torch.autograd.grad(y_fast, (x, fast.weight, fast.bias), g)
    for a, b in zip(grads_fast, grads_native, strict=True):
        torch.testing.assert_close(a, b)


def test_conv_layout_switch_keeps_the_state_dict():
    """model.conv_channels_last=false builds nn.Conv1d; both load each other's weights and agree."""
    lidar, goal, vel = _inputs(64)
    fast = LidarEncoder(3, 360, MAX_RANGE, cfg=ModelConfig(conv_channels_last=True))
    native = LidarEncoder(3, 360, MAX_RANGE, cfg=ModelConfig(conv_channels_last=False))
    assert type(native.conv[0]) is torch.nn.Conv1d and type(fast.conv[0]) is not torch.nn.Conv1d
    native.load_state_dict(fast.state_dict())
    torch.testing.assert_close(fast(lidar, goal, vel), native(lidar, goal, vel), rtol=1e-5, atol=1e-6)


def test_relative_agents_by_hand():
    from navrl.models.navigator import relative_agents

    # Navigator 0 at the origin facing +y; agent 1 2 m ahead moving at 1 m/s towards it; agent 2 out.
    pose = torch.tensor([[[0.0, 0.0, torch.pi / 2], [0.0, 2.0, -torch.pi / 2], [5.0, 5.0, 0.0]]])
    vel = torch.tensor([[[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]]])
    active = torch.tensor([[True, True, False]])
    features, present = relative_agents(pose, vel, active, 1)
    assert features.shape == (1, 1, 3, 4) and present.tolist() == [[[False, True, False]]]
    expected = [[0.0] * 4, [2.0, 0.0, -1.0, 0.0], [0.0] * 4]
    assert torch.allclose(features[0, 0], torch.tensor(expected), atol=1e-6)
    # Seen from agent 1 (two navigators): navigator 0 is 2 m ahead of it, closing at 1 m/s.
    features, present = relative_agents(pose, vel, active, 2)
    assert present[0, 1].tolist() == [True, False, False]
    assert torch.allclose(features[0, 1, 0], torch.tensor([2.0, 0.0, -1.0, 0.0]), atol=1e-6)


def test_privileged_actor_reads_the_state_for_any_number_of_agents():
    import navrl
    from navrl.config.model_schema import ModelConfig
    from navrl.models.builders import PRIVILEGED_ACTOR_KEYS, make_navigator_actor

    env = navrl.make_env("chasing", num_envs=3, compile=False)
    torch.manual_seed(0)
    actor = make_navigator_actor(
        env.full_observation_spec,
        env.full_action_spec,
        ModelConfig(privileged_actor=True),
        deterministic=True,
    )
    assert set(PRIVILEGED_ACTOR_KEYS) <= set(actor.in_keys)
    td = env.reset()
    action = actor(td.clone())["navigator", "action"]
    assert action.shape == (3, 1, 2)
    moved = td.clone()
    moved["state", "pose"][:, 1, :2] += 1.0  # same scans, goal and velocity
    assert not torch.allclose(actor(moved)["navigator", "action"], action)
    swapped = td.clone()  # the adversaries' order does not matter (max-pooled)
    for key in ("pose", "velocity", "active"):
        swapped["state", key] = td["state", key][:, [0, 3, 1, 2]]
    assert torch.allclose(actor(swapped)["navigator", "action"], action, atol=1e-6)
    # The same weights in a crowd of 5 and among 6 robots (no adversaries).
    for scenario, overrides, shape in (
        ("swap6", {}, (2, 6, 2)),
        ("blocking", {"n_adversaries": 5}, (2, 1, 2)),
    ):
        other = navrl.make_env(scenario, num_envs=2, compile=False, **overrides).reset()
        assert other["state", "pose"].shape[1] == 6
        assert actor(other)["navigator", "action"].shape == shape


def test_privileged_actor_is_refused_by_the_robot_side():
    import navrl
    from navrl.config.model_schema import ModelConfig, validate_model
    from navrl.config.schema import ConfigError
    from navrl.deploy.policy import DeterministicNavigator
    from navrl.models.builders import make_navigator_actor

    env = navrl.make_env("chasing", num_envs=1, compile=False)
    actor = make_navigator_actor(
        env.full_observation_spec, env.full_action_spec, ModelConfig(privileged_actor=True)
    )
    with pytest.raises(TypeError, match="privileged_actor"):
        DeterministicNavigator.from_actor(actor)
    with pytest.raises(ConfigError, match=r"model\.privileged_actor"):
        validate_model(ModelConfig(privileged_actor="yes"))
