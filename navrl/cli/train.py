"""``navrl-train``: Hydra entry point of the training loop (``navrl-train experiment=quick``)."""

from __future__ import annotations

import json
import sys

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig
from tensordict.nn import TensorDictModuleBase

from navrl.config import CONF_DIR, to_train_config
from navrl.config.schema import ConfigError
from navrl.config.train_schema import TrainConfig
from navrl.machine import describe_machine


def build_teachers(train_cfg: TrainConfig) -> dict[str, TensorDictModuleBase]:
    """The modules of ``teacher.controller`` / ``teacher.routes`` by what they label (``"*"``: every
    unrouted row): baselines from navrl.baselines, which training does not import, and learned
    policies (their deterministic command, read through the training env's LIDAR, or its newest
    frames for a policy that stacked fewer); ``"scene"`` / ``"scene_ring"`` for ``teacher.scene`` /
    ``teacher.scene_ring`` (the self-play rows, baselines built for their env)."""
    from navrl.baselines import CELL_ONLY, available_controllers
    from navrl.config.schema import fail
    from navrl.config.train_schema import SCENE_RING_TEACHER, SCENE_TEACHER, SCENE_TEACHERS
    from navrl.evaluation.controllers import (
        LatestFrames,
        build_controller,
        check_controller,
        check_sensors,
        fewer_frames,
    )
    from navrl.training.pretrained import available

    game, scene_game = train_cfg.game(), train_cfg.scene_game()
    baselines = [c for c in available_controllers() if c not in CELL_ONLY]
    shipped = available()
    teachers = {}
    for route, name in train_cfg.teacher.names().items():
        keys = {"*": "teacher.controller", SCENE_TEACHER: "teacher.scene"}
        keys[SCENE_RING_TEACHER] = "teacher.scene_ring"
        key = keys.get(route, f"teacher.routes.{route}")
        if name in baselines:
            # the self-play rows carry the same state keys as the game's, from their own env
            # (build_controller: a planner preset with a guide, e.g. lidar_guard, gets its guide bound)
            teachers[route] = build_controller(name, scene_game if route in SCENE_TEACHERS else game)
            continue
        if name in available_controllers():  # evaluation-only (reads what a trainer does not collect)
            fail(key, name, f"one of {baselines}, a shipped policy, a path/to/policy.pt or null")
        allowed = f"one of {baselines}, a shipped policy ({shipped}), a path/to/policy.pt or null"
        if not (name.endswith(".pt") or name in shipped):
            fail(key, name, allowed)
        try:  # a policy: it must have a navigator actor that reads this env's LIDAR (or fewer frames)
            check_controller(name)
            frames = fewer_frames(name, game.env)
            if not frames:
                check_sensors(name, game.env)
        except ConfigError as err:
            fail(key, name, f"{allowed}: {err}")
        teachers[route] = build_controller(name, game)
        if frames:  # a teacher with a shorter history than the student's reads its newest frames
            teachers[route] = LatestFrames(teachers[route], frames)
    if train_cfg.teacher.filter is not None:
        teachers = filtered_teachers(train_cfg, teachers)
    return teachers


def filtered_teachers(
    train_cfg: TrainConfig, teachers: dict[str, TensorDictModuleBase]
) -> dict[str, TensorDictModuleBase]:
    """``teachers`` with each adversarial route's module the guide of its own ``teacher.filter``
    planner (built with ``teacher.filter_options``); the self-play rows' teachers unchanged."""
    from tensordict.utils import unravel_key

    from navrl.baselines import available_controllers, controller_config, make_controller
    from navrl.config.schema import fail
    from navrl.config.train_schema import SCENE_TEACHERS

    t, game = train_cfg.teacher, train_cfg.game()
    need = "a planner with a guide option (lidar_planner) or null"
    if t.filter not in available_controllers():
        fail("teacher.filter", t.filter, need)
    options = dict(t.filter_options)
    try:
        planner_cfg = controller_config(t.filter, **options)
    except ConfigError as err:
        fail("teacher.filter_options", options, str(err))
    if not hasattr(planner_cfg, "guide"):
        fail("teacher.filter", t.filter, need)
    out = dict(teachers)
    for route, guide in teachers.items():
        if route in SCENE_TEACHERS:
            continue
        planner = make_controller(t.filter, game, **options)
        # The planner hands its guide only its own keys (the navigator's observation).
        if not {unravel_key(k) for k in guide.in_keys} <= {unravel_key(k) for k in planner.in_keys}:
            name = t.names()[route]
            fail("teacher.filter", t.filter, f"null with teacher {name} (it reads more than the observation)")
        planner.bind_guide(guide)
        out[route] = planner
    return out


@hydra.main(config_path=str(CONF_DIR), config_name="train", version_base=None)
def main(cfg: DictConfig) -> float:
    """Builds the trainer from the composed config, trains, prints a summary; returns success."""
    from navrl.sim.layouts import LayoutError
    from navrl.training import Trainer
    from navrl.training.checkpoint import CheckpointError
    from navrl.training.ppo import NonFiniteUpdateError

    run_dir = HydraConfig.get().runtime.output_dir
    try:
        train_cfg = to_train_config(cfg)
        summary = Trainer(train_cfg, run_dir, teacher=build_teachers(train_cfg)).run()
    except (ConfigError, CheckpointError, LayoutError) as err:
        print(f"navrl-train: {err}", file=sys.stderr)
        sys.exit(2)
    except NonFiniteUpdateError as err:
        print(f"navrl-train: {err}", file=sys.stderr)
        sys.exit(1)
    if summary.get("interrupted"):
        print(
            f"\nnavrl-train {summary['name']}: stopped by {summary['interrupted']} after "
            f"{summary['iterations']} iterations ({summary['frames']:,} frames); resume with\n"
            f"  navrl-train ... resume={summary['resume']}"
        )
        return float("nan")
    ev, ev0 = summary["eval_tau1"], summary["eval_tau0"]
    print(
        f"\nnavrl-train {summary['name']}: {summary['iterations']} iterations, "
        f"{summary['frames']:,} frames in {summary['wall_s']:.0f} s "
        f"({summary['mean_frames_per_s']:,.0f} frames/s) on {describe_machine(summary['machine'])}"
    )
    best = summary.get("best")
    if best:
        score = f"validation score {best['score']:.1%}"
        print(f"selected: iteration {best['iteration']} ({score}) -> {best['policy']}")
    if ev is None:  # eval_episodes=0: no final evaluation
        print(f"run dir: {run_dir}\n{json.dumps({'final_tau': summary['final_tau']})}")
        return float("nan")
    print(f"{'success':<10} {'vs tau=0':>9} {'vs tau=1':>9}")
    for key in ev:
        if key.endswith("success_rate"):
            label = key.removesuffix("success_rate").removesuffix("/") or "all"
            print(f"{label:<10} {ev0[key]:>9.1%} {ev[key]:>9.1%}")
    print(
        f"vs tau=1: collision {ev['collision_rate']:.1%}  timeout {ev['timeout_rate']:.1%}  "
        f"aborted by adversaries {ev['aborted_rate']:.1%}"
    )
    best_ev = summary.get("best_eval_tau1")
    if best_ev:
        print(
            f"selected iteration: {summary['best_eval_tau0']['success_rate']:.1%} vs tau=0, "
            f"{best_ev['success_rate']:.1%} vs tau=1 (best_policy.pt)"
        )
    print(f"run dir: {run_dir}\n{json.dumps({'final_tau': summary['final_tau']})}")
    return float(ev["success_rate"])


if __name__ == "__main__":
    main()
