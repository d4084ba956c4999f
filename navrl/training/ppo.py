"""PPO per group: GAE on the collected [rows, time] batch, then clipped updates on minibatches.

The navigator group has one actor/critic (none when it is frozen). Adversaries have one
actor/critic per paradigm (routed by ``("state", "paradigm")``); their loss is evaluated separately
on each paradigm's rows, so each paradigm's parameters learn only from its own rows and advantages
are normalised per paradigm.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModule
from torch import Tensor, nn
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE

from navrl.config.schema import PARADIGMS, POOL_CODE_BASE, SCENE_KIND_CODE
from navrl.config.train_schema import AlgoConfig
from navrl.models.adversary import PerParadigm

# The command a teacher controller gave on each collected navigator sample (TrainConfig.teacher).
TEACHER_KEY = ("navigator", "teacher_action")
# Which collected samples [rows, time, K, 1] a teacher labelled (a routed one labels some rows only).
TEACHER_MASK_KEY = ("navigator", "teacher_labelled")


def group_keys(group: str) -> dict[str, tuple[str, str]]:
    """The tensordict keys a group's loss and value estimator read and write."""
    return {
        "reward": (group, "reward"),
        "action": (group, "action"),
        "value": (group, "state_value"),
        "done": (group, "done"),
        "terminated": (group, "terminated"),
        "advantage": (group, "advantage"),
        "value_target": (group, "value_target"),
        "sample_log_prob": (group, "action_log_prob"),
    }


def paradigm_parameters(module: nn.Module, paradigm: int) -> list[nn.Parameter]:
    """The parameters of one paradigm's nets inside every PerParadigm router of ``module``."""
    params: list[nn.Parameter] = []
    for sub in module.modules():
        if isinstance(sub, PerParadigm):
            params.extend(sub.nets[paradigm].parameters())
    return params


@dataclass
class GroupLearner:
    """Loss, value estimator and optimiser of one group."""

    group: str
    actor: nn.Module
    critic: TensorDictModule
    loss: ClipPPOLoss
    gae: GAE
    optimizer: torch.optim.Optimizer
    clip_sets: dict[str, list[nn.Parameter]]  # gradient-clipping groups by label
    paradigms: tuple[int, ...] | None  # adversaries: the paradigm codes trained; None: all rows


def _make_learner(
    group: str,
    actor: nn.Module,
    critic: TensorDictModule,
    cfg: AlgoConfig,
    clip_sets: dict[str, list[nn.Parameter]],
    paradigms: tuple[int, ...] | None,
    extra_params: list[nn.Parameter] = (),
    optimizer: torch.optim.Optimizer | None = None,
    lr: float | None = None,
) -> GroupLearner:
    keys = group_keys(group)
    # Adversaries: one unreduced pass over a minibatch of every paradigm, reduced per paradigm in
    # PPOLearner._paradigm_terms (three reduced passes on the split rows cost 1.6x as much).
    reduction = "mean" if paradigms is None else "none"
    loss = ClipPPOLoss(
        actor_network=actor,
        critic_network=critic,
        clip_epsilon=cfg.clip_epsilon,
        entropy_coeff=cfg.entropy_coeff,
        critic_coeff=cfg.critic_coeff,
        loss_critic_type="l2",
        normalize_advantage=False,  # done per group (and per paradigm) on the whole batch
        reduction=reduction,
    )
    loss.set_keys(**keys)
    # Robots that finished (multi-robot rows) and adversaries removed after a crash act no more:
    # their samples are left out of every loss term (see PPOLearner.mark_valid).
    loss.loss_mask_key = (group, "valid")
    # Values come from PPOLearner.estimate_values (one critic pass per sample, not two).
    gae = GAE(gamma=cfg.gamma, lmbda=cfg.lmbda, value_network=None, average_gae=False)
    gae.set_keys(
        **{k: keys[k] for k in ("reward", "value", "done", "terminated", "advantage", "value_target")}
    )
    if optimizer is None:  # a shared one may be given (the scene rows step with the navigator's)
        optimizer = torch.optim.Adam([*loss.parameters(), *extra_params], lr=cfg.lr if lr is None else lr)
    return GroupLearner(group, actor, critic, loss, gae, optimizer, clip_sets, paradigms)


def balanced_indices(
    groups: list[torch.Tensor],
    size: int,
    generator: torch.Generator | None = None,
    first_share: float | None = None,
) -> torch.Tensor:
    """``size`` sample indices drawn with replacement, (nearly) the same number from each of
    ``groups`` (index tensors; the remainder from the first ones); with ``first_share`` the first
    group gets that fraction of ``size`` (rounded) and the others split the rest; ``[size]``."""
    if first_share is not None and len(groups) > 1 and groups[0].numel() > 0:
        first = round(size * first_share)
        rest = [g for g in groups[1:] if g.numel() > 0]
        if not rest:
            return balanced_indices(groups[:1], size, generator)
        head = groups[0][torch.randint(groups[0].numel(), (first,), generator=generator)]
        return torch.cat([head, balanced_indices(rest, size - first, generator)])
    groups = [g for g in groups if g.numel() > 0]
    share, extra = divmod(size, len(groups))
    picks = [
        g[torch.randint(g.numel(), (share + (i < extra),), generator=generator)] for i, g in enumerate(groups)
    ]
    return torch.cat(picks)


class NonFiniteUpdateError(RuntimeError):
    """``algo.max_nonfinite_updates`` minibatch steps in a row had a NaN/inf loss or gradient."""


class UpdateAbandoned(Exception):
    """``update``'s ``should_stop`` said yes between two minibatches: the weights and optimiser
    states are part-way through the update (the caller restores what it saved before)."""


class PPOLearner:
    """Per-group PPO on batches from the Markov game.

    A minibatch step whose loss or gradient norm is not finite is skipped (no optimiser step, so
    the weights and Adam's moments stay as they were) and counted in ``nonfinite_skipped``;
    ``algo.max_nonfinite_updates`` skipped in a row raise NonFiniteUpdateError.
    """

    def __init__(
        self,
        cfg: AlgoConfig,
        navigator_actor: nn.Module | None,
        navigator_critic: TensorDictModule | None,
        adversary_actor: nn.Module | None = None,
        adversary_critic: TensorDictModule | None = None,
        paradigms: tuple[int, ...] = (0, 1, 2),
        scene_critic: TensorDictModule | None = None,
        scene_weight: float = 1.0,
    ) -> None:
        """``navigator_actor``/``navigator_critic`` None: a frozen navigator (best-response runs);
        it then has no loss and no optimiser, and only the adversaries learn. ``scene_critic``:
        the value of the navigator's self-play rows (TrainConfig.scene_rows), whose loss joins the
        navigator's with weight ``scene_weight`` in the same optimiser step."""
        self.cfg = cfg
        self.learners: dict[str, GroupLearner] = {}
        self.nonfinite_in_a_row: dict[str, int] = defaultdict(int)  # per group
        self.nonfinite_skipped = 0
        self.scene: GroupLearner | None = None
        self.scene_weight = scene_weight
        # Set by the trainer once algo.adversary_train_until is reached: adversaries stop learning.
        self.adversaries_frozen = False
        # Set by the trainer each iteration (TrainConfig.teacher): the weight of the navigator's
        # imitation term on samples that carry TEACHER_KEY; 0: off.
        self.teacher_weight = 0.0
        # Set by the trainer (TrainConfig.teacher.mode == "imitate"): the navigator actor learns
        # only from the imitation term (its PPO objective and entropy bonus are dropped).
        self.imitation_only = False
        # Set by the trainer (teacher.steps > 0): imitation runs in replay steps (:meth:`imitate`),
        # not as a term of PPO's minibatches.
        self.imitation_in_minibatches = True
        if navigator_actor is not None and navigator_critic is not None:
            scene_params = list(scene_critic.parameters()) if scene_critic is not None else []
            nav_params = [*navigator_actor.parameters(), *navigator_critic.parameters(), *scene_params]
            self.learners["navigator"] = _make_learner(
                "navigator", navigator_actor, navigator_critic, cfg, {"": nav_params}, None, scene_params
            )
            if scene_critic is not None:
                # Same actor, its own critic; one optimiser (the navigator's) steps both losses.
                shared = self.learners["navigator"].optimizer
                self.scene = _make_learner(
                    "navigator", navigator_actor, scene_critic, cfg, {}, None, optimizer=shared
                )
        if adversary_actor is not None and adversary_critic is not None:
            sets = {
                f"/p{p}": paradigm_parameters(adversary_actor, p) + paradigm_parameters(adversary_critic, p)
                for p in paradigms
            }
            self.learners["adversary"] = _make_learner(
                "adversary",
                adversary_actor,
                adversary_critic,
                cfg,
                sets,
                tuple(paradigms),
                lr=cfg.lr * cfg.adversary_lr_scale,
            )

    @property
    def trained_groups(self) -> list[str]:
        """Groups whose parameters this learner updates."""
        groups = [g for g in ("navigator",) if g in self.learners]
        if "adversary" in self.learners and self.cfg.train_adversaries and not self.adversaries_frozen:
            groups.append("adversary")
        return groups

    @staticmethod
    def mark_valid(data: TensorDictBase, group: str) -> None:
        """Writes ``(group, "valid")`` ``[rows, time, A, 1]`` (the agent acted: it was active before
        the step, and for adversaries the row's were learned, not scripted) and ends each agent's
        trajectory for GAE at the step it became inactive."""
        n_group = data.get((group, "action")).shape[-2]
        agents = slice(0, n_group) if group == "navigator" else slice(-n_group, None)
        valid = data.get(("state", "active"))[..., agents].unsqueeze(-1)
        left = valid & ~data.get(("next", "state", "active"))[..., agents].unsqueeze(-1)
        opponent = data.get(("state", "opponent"), None)
        if group == "adversary" and opponent is not None:
            # Rows played by scripted adversaries (env.opponents) teach the learned ones nothing:
            # their actions were not sampled from the learned actor.
            valid = valid & (opponent == 0)[..., None, :]
        data.set((group, "valid"), valid)
        for flag in ("terminated", "done"):
            key = ("next", group, flag)
            data.set(key, data.get(key) | left)

    @staticmethod
    def estimate_values(critic: TensorDictModule, data: TensorDictBase, key: tuple[str, str]) -> None:
        """Writes ``key`` and ``("next", *key)`` into ``data`` ``[rows, time]`` with one critic pass
        over the steps: the next value of step t is the value of step t+1, except after the last
        step and where the row ended (its next observation is the terminal one, not a reset's)."""
        value = critic(data.select(*critic.in_keys)).get(key)
        boundary = data.get(("next", "done")).squeeze(-1).clone()  # [rows, time]
        boundary[:, -1] = True
        following = critic(data.get("next")[boundary].select(*critic.in_keys)).get(key)
        next_value = torch.cat((value[:, 1:], value[:, -1:]), dim=1)
        next_value[boundary] = following
        data.set(key, value)
        data.set(("next", *key), next_value)

    @torch.no_grad()
    def compute_advantages(
        self, data: TensorDictBase, scene: TensorDictBase | None = None
    ) -> dict[str, float]:
        """Writes validity, advantage and value target per group into ``data`` ``[rows, time]``
        (and the navigator's into ``scene``, the self-play rows, when given); returns the explained
        variance of each group's critic over its valid samples."""
        stats = {}
        for name in self.trained_groups:
            stats[f"{name}/explained_variance"] = self._advantages(self.learners[name], data)
        if scene is not None:
            if self.scene is None:
                raise ValueError("scene rows were given, but this learner was built without a scene_critic")
            stats["navigator/scene_explained_variance"] = self._advantages(self.scene, scene)
        return stats

    def _advantages(self, learner: GroupLearner, data: TensorDictBase) -> float:
        name = learner.group
        self.mark_valid(data, name)
        self.estimate_values(learner.critic, data, (name, "state_value"))
        learner.gae(data)
        if self.cfg.normalize_advantage:
            self._normalize(learner, data)
        valid = data.get((name, "valid"))
        value = data.get((name, "state_value"))[valid]
        target = data.get((name, "value_target"))[valid]
        var = target.var() if target.numel() > 1 else target.new_zeros(())
        return float(1 - (target - value).var() / var) if var > 0 else 0.0

    def _normalize(self, learner: GroupLearner, data: TensorDictBase) -> None:
        """Standardises advantages over the valid samples of the batch, separately for each
        adversary paradigm, and for the navigator in each (opponent kind, paradigm) cell when
        ``algo.navigator_advantage_groups`` is "opponent" and the rows carry those codes."""
        key = (learner.group, "advantage")
        adv = data.get(key)
        valid = data.get((learner.group, "valid")).expand_as(adv)

        def state_code(name: str) -> Tensor:
            return data.get(("state", name)).reshape(*data.shape, *([1] * (adv.ndim - data.ndim)))

        if learner.paradigms is not None:
            code = state_code("paradigm")
            selections = [(code == p).expand_as(adv) & valid for p in learner.paradigms]
        elif self.cfg.navigator_advantage_groups == "opponent" and all(
            ("state", k) in data.keys(True) for k in ("opponent", "paradigm")
        ):
            # Pooled snapshots (codes POOL_CODE_BASE + slot) are one kind: one past population.
            kind = state_code("opponent").clamp_max(POOL_CODE_BASE)
            cell = (kind * len(PARADIGMS) + state_code("paradigm")).expand_as(adv)
            selections = [(cell == c) & valid for c in torch.unique(cell[valid]).tolist()]
        else:
            selections = [valid]
        out = adv.clone()
        for sel in selections:
            if int(sel.sum()) > 1:
                values = adv[sel]
                out[sel] = (values - values.mean()) / values.std().clamp_min(1e-8)
        data.set(key, out)

    def update(
        self,
        data: TensorDictBase,
        generator: torch.Generator | None = None,
        should_stop: Callable[[], bool] | None = None,
        scene: TensorDictBase | None = None,
    ) -> dict[str, float]:
        """Runs ``epochs`` passes of minibatch updates over ``data`` (advantages already computed).
        ``scene`` (the navigator's self-play rows, advantaged too) is cut into as many minibatches
        as ``data`` each epoch, and each joins the navigator's step on a game minibatch.
        Returns mean PPO diagnostics per group. ``should_stop`` is asked before each minibatch; a
        yes raises UpdateAbandoned (a scheduler's SIGTERM need not wait for the whole update)."""
        flat = data.reshape(-1)
        n = flat.shape[0]
        size = min(self.cfg.minibatch_size, n)
        steps = n // size
        scene_flat = scene.reshape(-1) if scene is not None and "navigator" in self.trained_groups else None
        scene_size = scene_flat.shape[0] // steps if scene_flat is not None else 0
        sums: dict[str, float] = defaultdict(float)
        counts: dict[str, int] = defaultdict(int)
        skipped_before = self.nonfinite_skipped
        for _ in range(self.cfg.epochs):
            order = torch.randperm(n, generator=generator)
            scene_order = torch.randperm(scene_flat.shape[0], generator=generator) if scene_size else None
            for step in range(steps):
                if should_stop is not None and should_stop():
                    raise UpdateAbandoned
                batch = flat[order[step * size : (step + 1) * size]]
                for name in self.trained_groups:
                    extra = None
                    if name == "navigator" and scene_order is not None:
                        extra = scene_flat[scene_order[step * scene_size : (step + 1) * scene_size]]
                    for key, value in self._step(self.learners[name], batch, extra).items():
                        sums[key] += value
                        counts[key] += 1
        stats = {key: sums[key] / counts[key] for key in sums}
        stats["nonfinite_skipped_updates"] = float(self.nonfinite_skipped - skipped_before)
        return stats

    def _step(
        self, learner: GroupLearner, batch: TensorDictBase, scene: TensorDictBase | None = None
    ) -> dict[str, float]:
        name = learner.group
        if learner.paradigms is None:
            total, stats, parts = None, {}, [(name, learner.loss, 1.0, batch)]
        else:  # per-paradigm nets: one unreduced pass, reduced per paradigm
            (total, stats), parts = self._paradigm_terms(learner, batch), []
        if scene is not None:
            parts.append((f"{name}/scene", self.scene.loss, self.scene_weight, scene))
        for label, loss_module, weight, part in parts:
            if part.shape[0] == 0:
                continue
            out = loss_module(part)
            if name == "navigator" and self.imitation_only:
                loss = out["loss_critic"]
            else:
                loss = out["loss_objective"] + out["loss_critic"] + out.get("loss_entropy", 0.0)
            loss = loss * weight
            total = loss if total is None else total + loss
            for key in ("loss_objective", "loss_critic", "entropy", "kl_approx", "clip_fraction"):
                if key in out.keys():
                    stats[f"{label}/{key}"] = float(out[key].detach().mean())
            if (
                name == "navigator"
                and self.teacher_weight > 0
                and self.imitation_in_minibatches
                and TEACHER_KEY in part.keys(True)
            ):
                imitation = self.imitation_loss(learner.actor, part)
                total = total + self.teacher_weight * imitation
                stats[f"{label}/loss_imitation"] = float(imitation.detach())
        if total is None:
            return stats
        learner.optimizer.zero_grad(set_to_none=True)
        finite = bool(torch.isfinite(total.detach()).all())
        if finite:
            total.backward()
            for suffix, params in learner.clip_sets.items():
                norm = torch.nn.utils.clip_grad_norm_(params, self.cfg.max_grad_norm or float("inf"))
                stats[f"{name}{suffix}/grad_norm"] = float(norm)
                finite = finite and bool(torch.isfinite(norm))
        if not finite:
            learner.optimizer.zero_grad(set_to_none=True)
            self.nonfinite_skipped += 1
            self.nonfinite_in_a_row[name] += 1
            if self.nonfinite_in_a_row[name] >= self.cfg.max_nonfinite_updates:
                raise NonFiniteUpdateError(
                    f"{self.nonfinite_in_a_row[name]} {name} minibatch updates in a row had a NaN/inf loss "
                    "or gradient "
                    f"(algo.max_nonfinite_updates={self.cfg.max_nonfinite_updates}); stopped, the last "
                    "checkpoint is untouched"
                )
            return {key: value for key, value in stats.items() if math.isfinite(value)}
        self.nonfinite_in_a_row[name] = 0
        learner.optimizer.step()
        return stats

    @staticmethod
    def _paradigm_terms(learner: GroupLearner, batch: TensorDictBase) -> tuple[torch.Tensor | None, dict]:
        """The loss of a per-paradigm group on a minibatch ``[rows]`` of mixed paradigms: one pass of
        its unreduced loss, then each loss term averaged over each paradigm's own valid samples and
        summed over the paradigms present (each weighs the same whatever its share of the rows, and
        its nets get gradient only from its rows). Returns (loss or None, stats): per paradigm
        ``{group}/p{p}/loss_*``, and the entropy, approximate KL and clip fraction of the whole pass
        as ``{group}/...``."""
        name = learner.group
        code = batch.get(("state", "paradigm")).reshape(-1)
        present = [p for p in learner.paradigms if bool((code == p).any())]
        if not present:
            return None, {}
        out = learner.loss(batch)  # masked samples hold zeros
        valid = batch.get((name, "valid"))
        total = None
        stats: dict[str, float] = {}
        for p in present:
            rows = (code == p).reshape(-1, *([1] * (valid.ndim - 1)))
            count = (rows & valid).sum().clamp_min(1)
            for key in ("loss_objective", "loss_critic", "loss_entropy"):
                if key not in out.keys():
                    continue
                term = out[key]
                term = torch.where(rows.reshape(-1, *([1] * (term.ndim - 1))), term, 0.0).sum() / count
                total = term if total is None else total + term
                if key != "loss_entropy":
                    stats[f"{name}/p{p}/{key}"] = float(term.detach())
        for key in ("entropy", "kl_approx", "clip_fraction"):
            if key in out.keys():
                stats[f"{name}/{key}"] = float(out[key].detach().mean())
        return total, stats

    @staticmethod
    def imitation_loss(actor: nn.Module, batch: TensorDictBase) -> torch.Tensor:
        """Mean squared error between the actor's deterministic command (its squashed mean, what
        navrl-eval runs) and ``TEACHER_KEY`` over the valid samples of ``batch`` that a teacher
        labelled (``TEACHER_MASK_KEY``, when present), each command dim scaled by its range
        (so 1 is an error of the whole box); a scalar."""
        dist = actor.get_dist(batch)
        command = dist.deterministic_sample  # [*B, K, 2]
        target = batch.get(TEACHER_KEY)
        error = ((command - target) / (dist.high - dist.low)).pow(2).mean(-1, keepdim=True)
        valid = batch.get(("navigator", "valid"), None)
        labelled = batch.get(TEACHER_MASK_KEY, None)
        if labelled is not None:
            valid = labelled if valid is None else valid & labelled
        if valid is None:
            return error.mean()
        valid = valid.expand_as(error)
        return error[valid].mean() if bool(valid.any()) else error.sum() * 0.0

    def imitate(
        self,
        replay: TensorDictBase | Sequence[TensorDictBase],
        steps: int,
        balance_kinds: bool = False,
        generator: torch.Generator | None = None,
        scene_share: float | None = None,
    ) -> dict[str, float]:
        """``steps`` minibatches (``algo.minibatch_size``) of the navigator actor's imitation loss
        alone, times ``teacher_weight``, on ``replay`` ``[S]`` (labelled samples of past iterations:
        DAgger's aggregated set; or its parts, one per iteration, read in place), drawn with
        replacement; with ``balance_kinds`` each minibatch draws every ``("state", "opponent")``
        kind present equally often, or, with ``scene_share``, the scene rows' samples
        (``SCENE_KIND_CODE``) that fraction of it and the other kinds equal parts of the rest.
        Returns the mean loss."""
        learner = self.learners["navigator"]
        parts = [replay] if isinstance(replay, TensorDictBase) else list(replay)
        sizes = [part.shape[0] for part in parts]
        count = sum(sizes)
        if steps <= 0 or self.teacher_weight <= 0 or count == 0:
            return {}
        size = min(self.cfg.minibatch_size, count)
        groups = [torch.arange(count)]
        codes = [part.get(("state", "opponent"), None) for part in parts] if balance_kinds else [None]
        if all(code is not None for code in codes):  # none: every row's adversaries are the learned ones
            code = torch.cat([c.reshape(n).cpu() for c, n in zip(codes, sizes, strict=True)])
            code = code.clamp_max(POOL_CODE_BASE)
            kinds = code.unique().tolist()
            if scene_share is not None and SCENE_KIND_CODE in kinds:
                kinds.remove(SCENE_KIND_CODE)
                kinds.insert(0, SCENE_KIND_CODE)  # balanced_indices' first group takes scene_share
            else:
                scene_share = None
            groups = [(code == c).nonzero().squeeze(-1) for c in kinds]
        offsets = torch.tensor([0, *sizes]).cumsum(0)
        actor_params = [p for p in learner.actor.parameters() if p.requires_grad]
        total, taken = 0.0, 0
        for _ in range(steps):
            idx = balanced_indices(groups, size, generator, scene_share)
            part_of = torch.searchsorted(offsets, idx, right=True) - 1
            batch = torch.cat(
                [parts[p][idx[part_of == p] - offsets[p]] for p in part_of.unique().tolist()]
            )  # the minibatch alone is copied, never the whole replay
            loss = self.teacher_weight * self.imitation_loss(learner.actor, batch)
            learner.optimizer.zero_grad(set_to_none=True)
            loss.backward()
            norm = torch.nn.utils.clip_grad_norm_(actor_params, self.cfg.max_grad_norm or float("inf"))
            if not (torch.isfinite(loss.detach()) and torch.isfinite(norm)):
                learner.optimizer.zero_grad(set_to_none=True)
                self.nonfinite_skipped += 1
                continue
            learner.optimizer.step()
            total, taken = total + float(loss.detach()), taken + 1
        return {"navigator/loss_imitation_replay": total / max(taken, 1) / self.teacher_weight}

    def state_dict(self) -> dict:
        """Optimiser states per group (module weights are saved by the caller)."""
        return {name: learner.optimizer.state_dict() for name, learner in self.learners.items()}

    def load_state_dict(self, state: dict) -> None:
        """Restores optimiser states saved by :meth:`state_dict`."""
        for name, learner in self.learners.items():
            learner.optimizer.load_state_dict(state[name])
