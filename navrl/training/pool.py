"""Past snapshots of the learned adversaries, driving the game rows coded for them.

Opponent diversity from the learners' own history (fictitious-play style): a protagonist that only
ever meets the current adversaries can overfit to their latest habits, which the robustness suite's
cross-play sets (other runs' adversaries) punish. The env draws which rows a pooled snapshot plays
(``env.opponents.pool_fraction``, codes POOL_CODE_BASE + slot); this module only acts them out.
"""

from __future__ import annotations

import copy

import torch
from tensordict import TensorDictBase
from tensordict.nn import ProbabilisticTensorDictSequential, TensorDictModuleBase

from navrl.config.schema import POOL_CODE_BASE

ADV = "adversary"
OPPONENT = ("state", "opponent")


class AdversaryPool(TensorDictModuleBase):
    """``slots`` frozen copies of an adversary actor; runs after the learned actor and replaces
    the actions of each pooled row (``("state", "opponent")`` = POOL_CODE_BASE + slot) with its
    slot's.

    Every slot starts as ``actor`` as it is now (at the start of training: the untrained adversary).
    The first ``fixed`` slots are a league: other runs' adversaries, loaded once by the
    trainer (``pool.league``) and never replaced. :meth:`snapshot` overwrites the oldest of the other
    slots in place, so collectors that share this module's memory (or receive its parameters with
    the policy's weights) see the new snapshot.
    """

    def __init__(self, actor: TensorDictModuleBase, slots: int, fixed: int = 0) -> None:
        super().__init__()
        if slots < 1:
            raise ValueError(f"an adversary pool needs >= 1 slot, got {slots}")
        if not 0 <= fixed <= slots:
            raise ValueError(f"an adversary pool of {slots} slots holds 0..{slots} fixed ones, got {fixed}")
        self.fixed = fixed
        self.snapshots = torch.nn.ModuleList(copy.deepcopy(actor) for _ in range(slots))
        for parameter in self.snapshots.parameters():
            parameter.requires_grad_(False)
        # Snapshots taken so far: the next one goes to rotating slot taken % (slots - fixed), the oldest.
        self.register_buffer("taken", torch.zeros((), dtype=torch.int64))
        self.in_keys = sorted({*actor.in_keys, OPPONENT, (ADV, "action")}, key=str)
        self.out_keys = [(ADV, "action")]
        self._actor_keys = list(actor.in_keys)
        if not isinstance(actor, ProbabilisticTensorDictSequential) or len(actor.module) != 2:
            raise ValueError(
                "an adversary pool needs a probabilistic actor of two parts (the net, then the draw), "
                f"as navrl.models.builders makes; got {type(actor).__name__}"
            )
        self._dist_keys = list(actor.module[0].out_keys)  # what each net writes; the draw reads them

    @property
    def slots(self) -> int:
        """How many snapshots the pool holds."""
        return len(self.snapshots)

    @torch.no_grad()
    def snapshot(self, actor: TensorDictModuleBase) -> int | None:
        """Copies ``actor``'s weights into the oldest rotating slot; returns its index (None when
        every slot is fixed: nothing is copied)."""
        if self.fixed == self.slots:
            return None
        slot = self.fixed + int(self.taken) % (self.slots - self.fixed)
        self.snapshots[slot].load_state_dict(actor.state_dict())
        self.taken += 1
        return slot

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        """td with ``("adversary", "action")`` ``[*B, M, 2]`` -> the pooled rows' replaced."""
        code = td.get(OPPONENT).squeeze(-1)  # [*B]
        pooled = (code >= POOL_CODE_BASE) & (code < POOL_CODE_BASE + self.slots)
        if not bool(pooled.any()):
            return td
        # Only the pooled rows (a fifth of the batch or so) run: each slot's net on its own rows
        # writes the action distribution's parameters, then one draw serves every slot. The draw
        # (TanhNormal's construction and sampling) costs more than the small nets at the collector's
        # batch sizes, so one draw instead of one per slot is most of this module's time.
        sub = td.select(*self._actor_keys)[pooled]
        sub_code = code[pooled]
        params = None
        for slot, snapshot in enumerate(self.snapshots):
            rows = sub_code == POOL_CODE_BASE + slot
            if not bool(rows.any()):
                continue
            out = snapshot.module[0](sub[rows])
            if params is None:
                params = {k: out.get(k).new_zeros(sub.shape + out.get(k).shape[1:]) for k in self._dist_keys}
            for key in self._dist_keys:
                params[key] = params[key].index_put((rows,), out.get(key))
        for key, value in params.items():
            sub.set(key, value)
        drawn = self.snapshots[0].module[-1](sub).get((ADV, "action"))
        action = td.get((ADV, "action"))
        td.set((ADV, "action"), action.index_put((pooled,), drawn.to(action.dtype)))
        return td
