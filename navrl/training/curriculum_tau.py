"""The curriculum's tau as part of the collection policy, so that it travels with the weights."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase


class CurriculumTau(TensorDictModuleBase):
    """Writes its ``tau`` buffer into every tensordict it sees as a root ``"tau"`` ``[*B, 1]``.

    The env reads that key at each step and applies it at each row's next reset. Because tau is a
    buffer of the policy, ``collector.update_policy_weights_()`` carries it to collector workers
    (in-process, multi-process or distributed) with no side channel.
    """

    def __init__(self, tau: float = 0.0) -> None:
        super().__init__()
        self.in_keys, self.out_keys = [], ["tau"]
        self.register_buffer("tau", torch.tensor(float(tau)))

    def set(self, tau: float) -> None:
        """Sets tau in [0, 1] (in place, so shared or synced copies follow)."""
        if not 0.0 <= tau <= 1.0:
            raise ValueError(f"tau must lie in [0, 1], got {tau}")
        self.tau.fill_(tau)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Adds ``"tau"`` ``[*B, 1]`` to ``tensordict`` (returned)."""
        tau = self.tau.to(tensordict.device) if tensordict.device is not None else self.tau
        tensordict.set("tau", tau.expand(*tensordict.batch_size, 1).clone())
        return tensordict
