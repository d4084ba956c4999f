"""Specs of the Markov game, built once from the config (shapes follow the key contract)."""

from __future__ import annotations

import torch
from torchrl.data import Bounded, Categorical, Composite, Unbounded

from navrl.config.schema import GameConfig, opponent_codes
from navrl.game.observations import adversary_view_size
from navrl.game.rewards import ADVERSARY_TERMS, NAVIGATOR_TERMS


def _flag(*shape: int) -> Categorical:
    return Categorical(n=2, shape=shape, dtype=torch.bool)


def _box(low: list[float], high: list[float], *shape: int) -> Bounded:
    lo = torch.tensor(low).expand(*shape)
    hi = torch.tensor(high).expand(*shape)
    return Bounded(low=lo.clone(), high=hi.clone(), shape=shape, dtype=torch.float32)


def _done(*shape: int) -> dict[str, Categorical]:
    return {name: _flag(*shape) for name in ("done", "terminated", "truncated")}


def make_specs(cfg: GameConfig, k: int, m: int) -> dict[str, Composite]:
    """Observation, action, reward and done specs for B envs, K navigators and M adversaries."""
    b, n = cfg.num_envs, k + m
    ec = cfg.env
    f, r = ec.lidar.n_frames, ec.lidar.n_beams
    lim = ec.limits
    nav_info = {t: Unbounded((b, k, 1)) for t in NAVIGATOR_TERMS}
    nav_info |= {"arrived": _flag(b, k, 1), "collided": _flag(b, k, 1)}
    observation = {
        "navigator": Composite(
            observation=Composite(
                lidar=Bounded(0.0, ec.lidar.max_range, shape=(b, k, f, r)),
                velocity=Unbounded((b, k, 2)),
                goal_polar=Unbounded((b, k, 2)),
                shape=(b, k),
            ),
            info=Composite(nav_info, shape=(b, k)),
            shape=(b, k),
        ),
        "state": Composite(
            pose=Unbounded((b, n, 3)),
            velocity=Unbounded((b, n, 2)),
            half_size=Unbounded((b, n)),
            goal=Unbounded((b, k, 2)),
            tau=Bounded(0.0, 1.0, shape=(b, 1)),
            paradigm=Categorical(n=3, shape=(b, 1), dtype=torch.int64),
            active=_flag(b, n),
            step_count=Unbounded((b, 1), dtype=torch.int64),
            opponent=Categorical(n=opponent_codes(cfg.env.opponents), shape=(b, 1), dtype=torch.int64),
            opponent_draw=Bounded(0.0, 1.0, shape=(b, 1)),
            ring=_flag(b, 1),
            shape=(b,),
        ),
    }
    action = {
        "navigator": Composite(
            action=_box(
                [lim.navigator_v_min, -lim.navigator_omega_max],
                [lim.navigator_v_max, lim.navigator_omega_max],
                b,
                k,
                2,
            ),
            shape=(b, k),
        )
    }
    reward = {"navigator": Composite(reward=Unbounded((b, k, 1)), shape=(b, k))}
    done = {**_done(b, 1), "navigator": Composite(_done(b, k, 1), shape=(b, k))}
    if m:
        observation["adversary"] = Composite(
            observation=Composite(
                agents=Unbounded((b, m, adversary_view_size(k, m, ec.adversary_neighbors), 2)),
                goal=Unbounded((b, m, 2)),
                velocity=Unbounded((b, m, 2)),
                shape=(b, m),
            ),
            info=Composite(
                {t: Unbounded((b, m, 1)) for t in ADVERSARY_TERMS} | {"crashed": _flag(b, m, 1)},
                shape=(b, m),
            ),
            shape=(b, m),
        )
        speed = ec.aggressiveness.max_speed[1]
        w = lim.adversary_omega_max
        action["adversary"] = Composite(action=_box([0.0, -w], [speed, w], b, m, 2), shape=(b, m))
        reward["adversary"] = Composite(reward=Unbounded((b, m, 1)), shape=(b, m))
        done["adversary"] = Composite(_done(b, m, 1), shape=(b, m))
    return {
        "observation_spec": Composite(observation, shape=(b,)),
        "action_spec": Composite(action, shape=(b,)),
        "reward_spec": Composite(reward, shape=(b,)),
        "done_spec": Composite(done, shape=(b,)),
    }
