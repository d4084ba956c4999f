"""The training loop: config -> env factory -> models -> collector -> per-group PPO -> logs/checkpoints."""

from __future__ import annotations

import collections
import copy
import dataclasses
import json
import math
import time
import warnings
from pathlib import Path
from typing import Any

import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from tqdm import tqdm

from navrl.config.schema import PARADIGMS, POOL_CODE_BASE, SCENE_KIND_CODE, fail, opponent_kind_code
from navrl.config.train_schema import (
    SCENE_RING_TEACHER,
    SCENE_TEACHER,
    SCENE_TEACHERS,
    TrainConfig,
    resolve_device,
    validate_train,
)
from navrl.curriculum import PathClock, Schedule
from navrl.game import NavigationGame
from navrl.game.scripted import OpponentMix
from navrl.machine import machine_facts
from navrl.models.builders import (
    make_adversary_actor,
    make_adversary_critic,
    make_navigator_actor,
    make_navigator_critic,
)
from navrl.training.checkpoint import CheckpointError, load_checkpoint, load_modules, save_checkpoint
from navrl.training.collectors import EnvFactory, flatten_batch, make_collector, make_scene_collector
from navrl.training.curriculum_tau import CurriculumTau
from navrl.training.evaluate import evaluate_policy
from navrl.training.frozen import FrozenNavigator
from navrl.training.loggers import make_logger
from navrl.training.metrics import batch_metrics
from navrl.training.plots import plot_training_curves
from navrl.training.pool import AdversaryPool
from navrl.training.ppo import TEACHER_KEY, TEACHER_MASK_KEY, PPOLearner, UpdateAbandoned
from navrl.training.signals import StopRequest
from navrl.training.validation import Validator, placed_scene

__all__ = ["EnvFactory", "Trainer", "config_dict"]


def config_dict(cfg: TrainConfig) -> dict[str, Any]:
    """The config as plain data (for checkpoints and logs)."""
    return dataclasses.asdict(cfg)


class Trainer:
    """Trains the navigator and the adversaries of a TrainConfig; see :meth:`run`.

    ``frozen_navigator``: any TensorDictModule writing ``("navigator", "action")`` (a baseline, or a
    learned actor in the mode it is evaluated in). It then drives the navigator unchanged: there is
    no navigator critic, loss or optimiser, and only freshly initialised adversaries learn (their
    best response to it; navrl/studies/best_response.py).

    ``teacher``: the controller named by ``cfg.teacher.controller`` (any TensorDictModule writing
    ``("navigator", "action")`` from the collected keys, built by the caller: navrl-train builds it
    from navrl.baselines or a policy file), or a mapping with one such module per name of
    ``cfg.teacher.names()`` (``"*"`` for ``controller``, an opponent kind per route). They label
    each collected batch for the navigator's imitation term.
    """

    def __init__(
        self,
        cfg: TrainConfig,
        run_dir: str | Path = ".",
        frozen_navigator: TensorDictModuleBase | None = None,
        teacher: TensorDictModuleBase | dict[str, TensorDictModuleBase] | None = None,
    ) -> None:
        self.cfg = validate_train(cfg)
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        if cfg.threads:
            torch.set_num_threads(cfg.threads)
        torch.manual_seed(cfg.seed)
        self.generator = torch.Generator().manual_seed(cfg.seed)
        self.device = torch.device(resolve_device(cfg.train_device))
        teachers = {"*": teacher} if isinstance(teacher, TensorDictModuleBase) else dict(teacher or {})
        names = cfg.teacher.names()
        if set(teachers) != set(names):
            routed = {k: v for k, v in names.items() if k != "*"}
            key = "teacher.routes" if routed or any(k != "*" for k in teachers) else "teacher.controller"
            if set(teachers) ^ set(names) == {SCENE_TEACHER}:
                key, routed = "teacher.scene", cfg.teacher.scene
            if set(teachers) ^ set(names) == {SCENE_RING_TEACHER}:
                key, routed = "teacher.scene_ring", cfg.teacher.scene_ring
            fail(
                key,
                cfg.teacher.controller if key == "teacher.controller" else routed,
                "a name exactly when the Trainer is given that teacher module (navrl-train builds them)",
            )
        self.teachers = {k: t.to(self.device) for k, t in teachers.items()}
        game = cfg.game()
        probe = NavigationGame(dataclasses.replace(game, num_envs=1), device=self.device)
        obs, act = probe.full_observation_spec, probe.full_action_spec
        self.adversarial = probe.n_adversaries > 0
        self.frozen = frozen_navigator is not None
        if self.frozen and self.teachers:
            fail("teacher.controller", cfg.teacher.controller, "null with a frozen navigator")
        if self.frozen and not (self.adversarial and cfg.algo.train_adversaries):
            raise ValueError(
                "a frozen navigator needs adversaries to train: an adversarial scenario and"
                " algo.train_adversaries=true"
            )
        self.modules: dict[str, torch.nn.Module] = {}
        if not self.frozen:
            self.modules["navigator_actor"] = make_navigator_actor(obs, act, cfg.model)
            self.modules["navigator_critic"] = make_navigator_critic(obs, cfg.model)
        # The navigator's self-play rows (scene_rows): their own env, and a critic of their own.
        scene_game = None if self.frozen else cfg.scene_game()
        if scene_game is not None:
            scene_probe = placed_scene(scene_game, "scene_rows.navigators", self.device)
            self.modules["navigator_scene_critic"] = make_navigator_critic(
                scene_probe.full_observation_spec, cfg.model
            )
        if self.adversarial:
            self.modules["adversary_actor"] = make_adversary_actor(obs, act, cfg.model, len(PARADIGMS))
            self.modules["adversary_critic"] = make_adversary_critic(obs, cfg.model, len(PARADIGMS))
        for module in self.modules.values():
            module.to(self.device)
        # Before the pool: its snapshots start as copies of the (initialised) adversary actor.
        self.initialised_from = self._init_actors(cfg.init_from) if cfg.init_from and not cfg.resume else []
        s = cfg.schedule
        self.schedule = Schedule(s.name, s.horizon, s.temperature, s.center, s.value, s.levels)
        self.clock = PathClock(
            s.min_success, s.smoothing, s.min_pace, s.gate, s.slow_smoothing, s.max_progress
        )
        self.tau = CurriculumTau(self.schedule(0)).to(self.device)
        # The navigator that drives the protagonist: trained here, or frozen (never in self.modules,
        # so never checkpointed, exported or handed to the learner).
        self.navigator = (
            FrozenNavigator(frozen_navigator).to(self.device)
            if self.frozen
            else self.modules["navigator_actor"]
        )
        parts = [self.tau, self.navigator]
        if self.adversarial:
            parts.append(self.modules["adversary_actor"])
            if game.env.opponents.pool_fraction > 0:
                # Checkpointed with the modules (a resumed run keeps its snapshots), never exported.
                league = cfg.pool.league
                slots = game.env.opponents.pool_slots
                pool = AdversaryPool(self.modules["adversary_actor"], slots, len(league))
                if not cfg.resume:  # a resumed run restores every slot, league included, from its checkpoint
                    self._load_league(pool, league)
                self.modules["adversary_pool"] = pool.to(self.device)
                parts.append(pool)
            if game.env.opponents.scripted_fraction > 0:
                parts.append(OpponentMix(game.env, probe.n_navigators))
        self.policy = TensorDictSequential(*parts)
        paradigms = tuple(PARADIGMS.index(p) for p in cfg.scenario.paradigms)
        self.learner = PPOLearner(
            cfg.algo,
            self.modules.get("navigator_actor"),
            self.modules.get("navigator_critic"),
            self.modules.get("adversary_actor"),
            self.modules.get("adversary_critic"),
            paradigms,
            self.modules.get("navigator_scene_critic"),
            cfg.scene_rows.loss_weight,
        )
        self.learner.imitation_only = bool(self.teachers) and cfg.teacher.mode == "imitate"
        self.learner.imitation_in_minibatches = cfg.teacher.steps == 0
        # DAgger's aggregated set (teacher.steps > 0): the labelled samples of recent iterations.
        # Not checkpointed (it is large): a resumed run refills it.
        self._replay: collections.deque = collections.deque(maxlen=cfg.teacher.replay)
        self._scenes = self._scene_iter = None  # the self-play rows' collector while run() collects
        self.validator = (
            Validator(cfg.validation, dataclasses.replace(game, device=str(self.device)))
            if cfg.validation.every > 0 and not self.frozen
            else None
        )
        self._warn_if_never_validated()
        # The best validation so far: {"iteration", "score", "tau"} (None: none yet).
        self.best: dict[str, float] | None = None
        self.iteration = 0
        self.frames = 0
        self.history: list[dict[str, float]] = []
        if cfg.resume:
            self.load(cfg.resume)

    # -- progress and curriculum ------------------------------------------------------------
    def progress(self) -> float:
        """Training progress in the schedule's unit."""
        return float(self.iteration if self.cfg.schedule.unit == "iterations" else self.frames)

    def _advance_curriculum(self, frames: int, success: float | None) -> None:
        """Moves the schedule's clock by this iteration (if the protagonist keeps up) and sets tau."""
        step = 1 if self.cfg.schedule.unit == "iterations" else frames
        self.tau.set(self.schedule(self.clock.advance(step, success)))

    def _collector(self, remaining: int):
        """The collector of the next ``remaining`` iterations (see navrl/training/collectors.py)."""
        return make_collector(self.cfg, self.policy, remaining, self.iteration)

    def _scene_batches(self, remaining: int):
        """The self-play rows' collector of the next ``remaining`` iterations (None when off)."""
        if "navigator_scene_critic" not in self.modules:
            return None
        return make_scene_collector(self.cfg, self.navigator, remaining, self.iteration)

    # -- the loop -------------------------------------------------------------------------
    def run(self) -> dict[str, Any]:
        """Trains until ``cfg.iterations``; returns the final summary (also written to summary.json).

        SIGTERM or SIGINT (a scheduler's preemption, ``docker stop``, Ctrl-C) ends the run at the
        last whole iteration: an update in flight is abandoned (weights, optimisers and RNGs go
        back to where the iteration began; its batch is collected again on resume), a due
        validation is left for the resumed run, ``checkpoints/last.pt`` is written and the summary
        says ``interrupted`` (no final evaluation); a second signal stops at once. NaN/inf updates:
        see PPOLearner (NonFiniteUpdateError leaves the last checkpoint untouched)."""
        cfg = self.cfg
        remaining = cfg.iterations - self.iteration
        logger = make_logger(cfg.logger, self.run_dir, cfg.name, OmegaConf.create(config_dict(cfg)))
        start = time.perf_counter()
        stop = StopRequest()
        last = self.run_dir / "checkpoints" / "last.pt"
        if self._validation_pending():
            self._validate(logger)  # a stopped run leaves its due validation to the resumed one
        if remaining > 0:
            collector = self._collector(remaining)
            scenes = self._scene_batches(remaining)
            self._scenes, self._scene_iter = scenes, iter(scenes) if scenes is not None else None
            bar = tqdm(total=cfg.iterations, initial=self.iteration, desc="training", unit="it")
            try:
                with stop.on_signals():
                    tick = time.perf_counter()
                    for data in stop.until_requested(collector):
                        if not self._iterate(collector, data, tick, logger, bar, stop):
                            break
                        if not stop.requested:
                            self._validate(logger)
                        if self.iteration % cfg.checkpoint_every == 0 or self.iteration >= cfg.iterations:
                            self.save(last)
                        tick = time.perf_counter()
                        if self.iteration >= cfg.iterations or stop.requested:
                            break
            finally:
                if stop.requested and self.iteration > 0:
                    # The modules and counters are those of the last whole iteration.
                    self.save(last)
                collector.shutdown()
                if scenes is not None:
                    scenes.shutdown()
                self._scenes = self._scene_iter = None
                bar.close()
        if stop.requested:
            summary = self.interrupted_summary(time.perf_counter() - start, stop.signal_name)
            (self.run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
            return summary
        summary = self.summarize(time.perf_counter() - start)
        self.export_policy(self.run_dir / "policy.pt")
        (self.run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
        if self.history:
            plot_training_curves(self.history, self.run_dir / "curves.png", title=self.cfg.name)
        return summary

    def _iterate(self, collector, data, tick: float, logger, bar, stop: StopRequest | None = None) -> bool:
        """One PPO iteration on a collected batch: advantages, update, counters, tau, logs.
        Returns False (and leaves the trainer as it was) when ``stop`` was requested mid-update."""
        cfg = self.cfg
        if stop is not None and stop.requested:
            return False
        scene = None
        if self._scene_iter is not None:
            scene = flatten_batch(next(self._scene_iter)).to(self.device)
        collected = time.perf_counter()
        data = flatten_batch(data).to(self.device)
        stats = batch_metrics(data)
        if scene is not None:
            stats |= {f"scene/{k}": v for k, v in batch_metrics(scene).items() if k != "tau"}
        self.learner.adversaries_frozen = self.iteration >= cfg.algo.adversary_train_until * cfg.iterations
        stats |= self.learner.compute_advantages(data, scene)
        advantaged = time.perf_counter()
        self.learner.teacher_weight = self.teacher_weight()
        if self.teachers and self.learner.teacher_weight > 0:
            self._label_with_teacher(data)
            if scene is not None and SCENE_TEACHER in self.teachers:
                self._label_scene(scene)
            stats["teacher_weight"] = self.learner.teacher_weight
        labelled = time.perf_counter()
        # What to go back to if a stop lands mid-update (a few MB; nothing to keep without a stop).
        before = None if stop is None else copy.deepcopy(self._learning_state())
        should_stop = None if stop is None else (lambda: stop.requested)
        try:
            stats |= self.learner.update(data, self.generator, should_stop, scene)
        except UpdateAbandoned:
            self._restore_learning_state(before, "the copy taken before the abandoned update")
            return False
        if cfg.teacher.steps > 0 and self.learner.teacher_weight > 0:
            samples = self._labelled_samples(data)
            if scene is not None and TEACHER_KEY in scene.keys(True):
                samples = torch.cat([samples, self._labelled_samples(scene, SCENE_KIND_CODE)])
            self._replay.append(samples)
            t = cfg.teacher
            stats |= self.learner.imitate(
                list(self._replay), t.steps, t.balance_kinds, self.generator, t.scene_share
            )
            stats["teacher_replay_samples"] = float(sum(part.shape[0] for part in self._replay))
        done = time.perf_counter()
        self.iteration += 1
        frames = data.numel() + (scene.numel() if scene is not None else 0)
        self.frames += frames
        self._advance_curriculum(frames, stats.get("success_rate"))
        pool = self.modules.get("adversary_pool")
        if pool is not None and self.iteration % cfg.pool.every == 0:
            pool.snapshot(self.modules["adversary_actor"])
        collector.update_policy_weights_()
        if self._scenes is not None:  # a no-op unless it holds a copy (collector.device != train_device)
            self._scenes.update_policy_weights_()
        wall = done - tick
        stats |= {
            "iteration": self.iteration,
            "frames": self.frames,
            "frames_per_s": frames / wall,
            "time/collect_s": collected - tick,
            "time/gae_s": advantaged - collected,
            "time/teacher_s": labelled - advantaged,
            "time/update_s": done - labelled,
            "next_tau": float(self.tau.tau),
            "schedule_progress": self.clock.progress,
        }
        if stats["nonfinite_skipped_updates"]:
            tqdm.write(
                f"navrl-train: iteration {self.iteration}: skipped {stats['nonfinite_skipped_updates']:.0f} "
                "minibatch updates with a NaN/inf loss or gradient"
            )
        self.history.append(stats)
        if logger is not None and self.iteration % cfg.logger.log_every == 0:
            for key, value in stats.items():
                logger.log_scalar(key, float(value), step=self.iteration)
        bar.update(1)
        bar.set_postfix(
            fps=f"{stats['frames_per_s']:.0f}",
            tau=f"{stats['tau']:.2f}",
            success=f"{stats.get('success_rate', float('nan')):.2f}",
        )
        return True

    def teacher_weight(self) -> float:
        """The imitation term's weight this iteration: ``teacher.weight`` decaying linearly to 0 at
        ``teacher.until`` of the iterations (0 without a teacher)."""
        t = self.cfg.teacher
        if not self.teachers:
            return 0.0
        return t.weight * max(0.0, 1.0 - self.iteration / (t.until * self.cfg.iterations))

    @torch.no_grad()
    def _label_with_teacher(self, data) -> None:
        """Writes the teachers' commands for the samples of ``data`` ``[rows, time]`` at
        ``TEACHER_KEY`` and which samples they labelled at ``TEACHER_MASK_KEY``, from the keys each
        reads (the collected state, not a new rollout); a routed teacher labels the samples whose
        ``("state", "opponent")`` kind it is routed to."""
        flat = data.reshape(-1)
        action = flat.get(("navigator", "action"))
        commands = torch.zeros_like(action)
        labelled = torch.zeros(flat.shape, dtype=torch.bool, device=action.device)
        kind = flat.get(("state", "opponent"), None)
        kind = kind.reshape(flat.shape).clamp_max(POOL_CODE_BASE) if kind is not None else None
        # The routes first; the default teacher ("*") then labels only the rows none of them took.
        for route, teacher in sorted(self.teachers.items(), key=lambda item: item[0] == "*"):
            if route in SCENE_TEACHERS:  # the self-play rows' (_label_scene)
                continue
            if route == "*":
                rows = ~labelled
            elif kind is None:  # no opponent codes: every row's adversaries are the learned ones
                rows = torch.full_like(labelled, route == "learned")
            else:
                rows = kind == opponent_kind_code(route)
            if not bool(rows.any()):
                continue
            part = flat.select(*teacher.in_keys)[rows]
            commands[rows] = teacher(part).get(("navigator", "action")).to(commands.dtype)
            labelled |= rows
        shape = data.get(("navigator", "action")).shape  # [rows, time, K, 2]
        data.set(TEACHER_KEY, commands.reshape(shape))
        data.set(TEACHER_MASK_KEY, labelled.reshape(*data.shape, 1, 1).expand(*shape[:-1], 1).clone())

    @torch.no_grad()
    def _label_scene(self, scene) -> None:
        """Writes ``teacher.scene``'s commands for every robot of the self-play rows ``scene``
        ``[rows, time]`` at ``TEACHER_KEY`` (all labelled, ``TEACHER_MASK_KEY``); with
        ``teacher.scene_ring``, that teacher's on the samples of ring crossings."""
        flat = scene.reshape(-1)
        action = flat.get(("navigator", "action"))
        commands = torch.empty_like(action)
        ring = torch.zeros(flat.shape, dtype=torch.bool, device=action.device)
        if SCENE_RING_TEACHER in self.teachers:
            ring = flat.get(("state", "ring")).reshape(flat.shape)
        # Each sample is labelled by one teacher: the ring crossings' where it is set, else the scene's.
        for route, rows in ((SCENE_TEACHER, ~ring), (SCENE_RING_TEACHER, ring)):
            if bool(rows.any()):
                teacher = self.teachers[route]
                part = flat.select(*teacher.in_keys)
                part = part if bool(rows.all()) else part[rows]
                commands[rows] = teacher(part).get(("navigator", "action")).to(action.dtype)
        shape = scene.get(("navigator", "action")).shape  # [rows, time, K, 2]
        scene.set(TEACHER_KEY, commands.reshape(shape))
        scene.set(TEACHER_MASK_KEY, torch.ones(*shape[:-1], 1, dtype=torch.bool, device=action.device))

    def _labelled_samples(self, data, kind: int | None = None) -> Any:
        """The robots of ``data`` ``[rows, time]`` (each ``[.., K]`` navigators) a teacher labelled
        and that are valid, one sample each, with what the imitation loss reads: the actor's inputs,
        the label, the masks and the opponent kind (``kind`` for every sample when given: the
        self-play rows have none); ``[S]`` samples of one navigator, so that rows of different K
        share a replay."""
        flat = data.reshape(-1)
        in_keys = self.modules["navigator_actor"].in_keys
        if any(key[0] != "navigator" for key in in_keys):  # a privileged actor reads whole rows
            keep = flat.get(TEACHER_MASK_KEY)
            if ("navigator", "valid") in flat.keys(True):
                keep = keep & flat.get(("navigator", "valid"))
            keys = [*in_keys, TEACHER_KEY, TEACHER_MASK_KEY]
            keys += [k for k in (("navigator", "valid"), ("state", "opponent")) if k in flat.keys(True)]
            return flat.select(*keys)[keep.reshape(flat.shape[0], -1).any(-1)]
        robots = flat.get("navigator").select(
            *[k[1:] for k in in_keys],
            TEACHER_KEY[1:],
            TEACHER_MASK_KEY[1:],
            *(["valid"] if ("navigator", "valid") in flat.keys(True) else []),
        )  # [N, K]
        n, k = robots.shape[:2]
        robots = robots.reshape(n * k).unsqueeze(-1)  # [N*K, 1]
        keep = robots.get(TEACHER_MASK_KEY[1:])
        if "valid" in robots.keys():
            keep = keep & robots.get("valid")
        samples = TensorDict({"navigator": robots}, batch_size=[n * k], device=flat.device)
        code = flat.get(("state", "opponent"), None)
        if kind is not None:
            code = torch.full((n, 1), kind, dtype=torch.long, device=flat.device)
        elif code is None:  # no opponent codes: every row's adversaries are the learned ones
            code = torch.full((n, 1), opponent_kind_code("learned"), dtype=torch.long, device=flat.device)
        code = code.reshape(n, -1)[:, :1].long()
        samples.set(("state", "opponent"), code.repeat_interleave(k, 0))  # every part has one
        return samples[keep.reshape(n * k)]

    def _learning_state(self) -> dict[str, Any]:
        """What an update changes, in the checkpoint's format: module weights, optimiser states and
        RNG states (live references: copy them to keep them)."""
        return {
            "modules": {name: m.state_dict() for name, m in self.modules.items()},
            "optimizers": self.learner.state_dict(),
            "rng": {"torch": torch.get_rng_state(), "trainer": self.generator.get_state()},
        }

    def _restore_learning_state(self, state: dict[str, Any], source: str) -> None:
        """Loads what :meth:`_learning_state` returned (from a checkpoint or an in-memory copy);
        raises CheckpointError naming ``source`` when it does not fit these modules."""
        load_modules(self.modules, state["modules"], source)
        try:
            self.learner.load_state_dict(state["optimizers"])
        except (KeyError, ValueError) as err:
            raise CheckpointError(f"checkpoint {source!r}: optimiser state does not match: {err}") from err
        torch.set_rng_state(state["rng"]["torch"])
        self.generator.set_state(state["rng"]["trainer"])

    def _validation_due(self) -> bool:
        """Whether this iteration is one that ``validation.*`` scores."""
        v = self.cfg.validation
        if self.validator is None:
            return False
        due = self.iteration % v.every == 0 or self.iteration >= self.cfg.iterations
        return due and float(self.tau.tau) >= v.start_tau - 1e-9

    def _validation_pending(self) -> bool:
        """A due validation that a stopped run left undone (its last history row has no score)."""
        return self._validation_due() and bool(self.history) and "validation/score" not in self.history[-1]

    def _validate(self, logger) -> None:
        """Every ``validation.every`` iterations once tau >= ``validation.start_tau``: scores the
        navigator (navrl/training/validation.py); a new best writes ``checkpoints/best.pt`` and
        ``best_policy.pt``. The scores join this iteration's history row and logs."""
        if not self._validation_due():
            return
        tau = float(self.tau.tau)
        adversary = self.modules.get("adversary_actor")
        scores = self.validator(self.navigator, adversary)
        score = scores["validation/score"]
        self.history[-1].update(scores)
        if logger is not None:
            for key, value in scores.items():
                logger.log_scalar(key, float(value), step=self.iteration)
        floor = self.cfg.validation.scene_floor
        scenes = self.validator.scenes
        scene_rates = {layout: scores[f"validation/{layout}/success_rate"] for layout in scenes}
        ceiling = self.cfg.validation.scene_time_ceiling
        extra = {layout: scores.get(f"validation/{layout}/extra_time", math.nan) for layout in scenes}
        # NaN (no robot arrived) fails the ceiling too: "not above it" is not "fast enough"
        slow = [] if ceiling is None else [layout for layout, t in extra.items() if not t <= ceiling]
        held = all(rate >= floor for rate in scene_rates.values()) and not slow
        top = self._selected_top(held, score) if math.isfinite(score) else None
        if top is not None:
            self.best = {
                "iteration": self.iteration,
                "score": score,
                "tau": tau,
                "scene_floor_held": held,
                "top_score": top,
            }
            self.save(self.run_dir / "checkpoints" / "best.pt")
            self.export_policy(self.run_dir / "best_policy.pt")
        rates = [(key.split("/")[1], val) for key, val in scores.items() if key.endswith("rate")]
        parts = "  ".join(f"{entry} {val:.0%}" + self._extra_time_note(scores, entry) for entry, val in rates)
        if not held:
            # One decimal: a scene at 97.8% prints as 98% above, the same as a 98% floor.
            below = [f"{layout} {rate:.1%}" for layout, rate in scene_rates.items() if rate < floor]
            if below:
                parts += f"; below scene_floor {floor:.1%}: {', '.join(below)}"
            if slow:
                slower = ", ".join(f"{layout} {extra[layout]:+.2f} s" for layout in slow)
                parts += f"; above scene_time_ceiling {ceiling:.2f} s: {slower}"
        tqdm.write(
            f"navrl-train: iteration {self.iteration}: validation {score:.1%} ({parts}); "
            f"best {self.best['score']:.1%} at iteration {self.best['iteration']}"
            if self.best
            else f"navrl-train: iteration {self.iteration}: validation {score:.1%} ({parts})"
        )

    @staticmethod
    def _extra_time_note(scores: dict[str, float], entry: str) -> str:
        """`` +2.7 s`` after a scene's rate in the validation line (its extra time), else ``""``."""
        extra = scores.get(f"validation/{entry}/extra_time")
        return f" {extra:+.1f} s" if extra is not None and math.isfinite(extra) else ""

    def _selected_top(self, held: bool, score: float) -> float | None:
        """The top score of the selected iteration's group if this validation (scene floor
        ``held``, ``score``) becomes the selected iteration, else None. Holding the floor outranks
        not holding it (a best from before scene_floor held it); within a group, a score at least
        the group's top minus ``validation.later_margin`` wins, so that ties and near-ties go to
        the later snapshot (it has trained longer: a robots-only run can validate 100% at several
        iterations and the last of them drove faster in session 11)."""
        best = self.best
        if best is None or held != bool(best.get("scene_floor_held", True)):
            return score if best is None or held else None
        top = float(best.get("top_score", best["score"]))  # a best from before later_margin: its own
        return max(score, top) if score >= top - self.cfg.validation.later_margin else None

    def interrupted_summary(self, wall_s: float, signal_name: str) -> dict[str, Any]:
        """What a run stopped by a signal reports: counters, the checkpoint to resume from."""
        return {
            "name": self.cfg.name,
            "interrupted": signal_name,
            "iterations": self.iteration,
            "frames": self.frames,
            "wall_s": wall_s,
            "final_tau": float(self.tau.tau),
            "resume": str(self.run_dir / "checkpoints" / "last.pt"),
            "machine": machine_facts(),
        }

    def summarize(self, wall_s: float) -> dict[str, Any]:
        """Evaluates the trained navigator against tau=1 adversaries (or its scenario) and
        collects the run's figures (``eval_episodes`` = 0 skips the evaluation). With a selected
        iteration (``validation``) its actors are evaluated too (``best_eval_tau*``)."""
        adversary = self.modules.get("adversary_actor")
        results = self._evaluate(self.navigator, adversary)
        best_results = {0.0: None, 1.0: None}
        if self.best is not None and self.cfg.eval_episodes > 0:
            actors = load_checkpoint(self.run_dir / "best_policy.pt")["modules"]
            navigator = copy.deepcopy(self.navigator)
            navigator.load_state_dict(actors["navigator_actor"])
            best_adversary = copy.deepcopy(adversary) if adversary is not None else None
            if best_adversary is not None:
                best_adversary.load_state_dict(actors["adversary_actor"])
            best_results = self._evaluate(navigator, best_adversary)
        fps = [h["frames_per_s"] for h in self.history]
        return {
            "name": self.cfg.name,
            "iterations": self.iteration,
            "frames": self.frames,
            "wall_s": wall_s,
            "mean_frames_per_s": sum(fps) / len(fps) if fps else 0.0,
            "final_tau": float(self.tau.tau),
            "frozen_navigator": self.frozen,
            "eval_tau0": results[0.0],
            "eval_tau1": results[1.0],
            "last_train_success_rate": self.history[-1].get("success_rate") if self.history else None,
            "best": self._best_summary(),
            "best_eval_tau0": best_results[0.0],
            "best_eval_tau1": best_results[1.0],
            "machine": machine_facts(),
        }

    def _evaluate(self, navigator, adversary) -> dict[float, dict[str, float] | None]:
        """``{tau: evaluate_policy(...)}`` for tau 0 and 1 on the final-evaluation seeds."""
        game = dataclasses.replace(self.cfg.game(), device=str(self.device))  # next to the models
        return {
            tau: evaluate_policy(
                game,
                navigator,
                adversary,
                tau=tau,
                episodes_per_paradigm=self.cfg.eval_episodes,
                seed=self.cfg.seed + 777,
            )
            if self.cfg.eval_episodes > 0
            else None
            for tau in (0.0, 1.0)
        }

    def _best_summary(self) -> dict[str, Any] | None:
        """The selected checkpoint (None without validation)."""
        if self.best is None:
            return None
        return self.best | {
            "checkpoint": str(self.run_dir / "checkpoints" / "best.pt"),
            "policy": str(self.run_dir / "best_policy.pt"),
        }

    # -- persistence ----------------------------------------------------------------------
    def save(self, path: str | Path) -> Path:
        """Atomic checkpoint: modules, optimisers, tau, counters, config, RNG states."""
        return save_checkpoint(
            path,
            {
                **self._learning_state(),
                "tau": float(self.tau.tau),
                "schedule_clock": self.clock.state_dict(),
                "iteration": self.iteration,
                "frames": self.frames,
                "config": config_dict(self.cfg),
                "history": self.history,
                "validation_best": self.best,
            },
        )

    def _warn_if_never_validated(self) -> None:
        """Warns when a run that validates has a fixed schedule that never brings tau to
        ``validation.start_tau``: such a run keeps no best_policy.pt (its last iteration ships)."""
        cfg = self.cfg
        if self.validator is None or cfg.schedule.min_success > 0:  # an adaptive clock may lag
            return
        end = cfg.iterations if cfg.schedule.unit == "iterations" else cfg.total_frames
        final = float(self.schedule(end))
        if final < cfg.validation.start_tau:
            warnings.warn(
                f"validation.start_tau={cfg.validation.start_tau} is never reached: the schedule ends at "
                f"tau {final:.3g}, so no iteration is validated and no best_policy.pt is kept "
                f"(set validation.start_tau <= {final:.3g})",
                stacklevel=2,
            )

    def _init_actors(self, source: str) -> list[str]:
        """Loads the actors of a shipped name or policy file into this run's actors (``init_from``;
        only those ``init_actors`` names); returns the names loaded. Raises CheckpointError when
        the file is unusable, holds none of those actors, or they do not fit this run's env and
        model."""
        from navrl.training.pretrained import policy_file

        states = load_checkpoint(policy_file(source)).get("modules", {})
        chosen = {f"{group}_actor" for group in self.cfg.init_actors}
        wanted = {name: module for name, module in self.modules.items() if name in chosen and name in states}
        if not wanted:
            trained = [n for n in self.modules if n in chosen]
            raise CheckpointError(
                f"init_from {source!r} holds none of this run's actors that init_actors names {trained}"
            )
        load_modules(wanted, states, f"init_from {source}")
        return list(wanted)

    @staticmethod
    def _load_league(pool: AdversaryPool, league: list[str]) -> None:
        """Loads each ``pool.league`` entry's adversary actor into the pool's fixed slot of the same
        index. Raises CheckpointError when a file is unusable, holds no adversary actor, or its
        actor does not fit this run's env and model."""
        from navrl.training.pretrained import policy_file

        for slot, source in enumerate(league):
            states = load_checkpoint(policy_file(source)).get("modules", {})
            if "adversary_actor" not in states:
                raise CheckpointError(f"pool.league[{slot}] {source!r} holds no adversary actor")
            load_modules({"adversary_actor": pool.snapshots[slot]}, states, f"pool.league[{slot}] {source}")

    def load(self, path: str | Path) -> None:
        """Restores a checkpoint written by :meth:`save` (raises CheckpointError when unusable)."""
        payload = load_checkpoint(path)
        self._restore_learning_state(payload, str(path))
        self.tau.set(payload["tau"])
        self.iteration, self.frames = payload["iteration"], payload["frames"]
        # Checkpoints from before the adaptive clock ran a fixed schedule: its clock is the progress.
        clock = payload.get("schedule_clock") or {"progress": self.progress(), "success": None}
        try:
            self.clock.load_state_dict(clock)
        except (KeyError, TypeError, ValueError) as err:
            raise CheckpointError(f"checkpoint {str(path)!r}: unreadable schedule_clock ({err!r})") from err
        self.history = payload.get("history", [])
        self.best = payload.get("validation_best")

    def export_policy(self, path: str | Path) -> Path:
        """Actors only (no critics, no optimiser state) with the config: what ships in the repo.
        With a frozen navigator only the adversary actor is saved (``frozen_navigator: True``)."""
        actors = {n: m.state_dict() for n, m in self.modules.items() if n.endswith("_actor")}
        payload = {"modules": actors, "config": config_dict(self.cfg), "tau": 1.0}
        return save_checkpoint(path, payload | {"frozen_navigator": self.frozen})
