"""A navigator that is run but never trained: the protagonist of a best-response run."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase


class FrozenNavigator(TensorDictModuleBase):
    """Runs ``module`` (any TensorDictModule writing ``("navigator", "action")`` ``[*B, K, 2]``)
    without gradients and in eval mode, whatever mode its parent is put in.

    Its parameters (a learned policy's, CADRL's network) stay out of every loss and optimiser: the
    Trainer builds no navigator critic, loss or optimiser when given one (navrl/training/loop.py).
    """

    def __init__(self, module: TensorDictModuleBase) -> None:
        super().__init__()
        self.module = module
        self.in_keys, self.out_keys = list(module.in_keys), list(module.out_keys)
        if ("navigator", "action") not in self.out_keys:
            raise ValueError(
                f"a frozen navigator must write ('navigator', 'action'); it writes {self.out_keys}"
            )
        self.module.eval()

    def train(self, mode: bool = True) -> FrozenNavigator:
        """Keeps the wrapped module in eval mode (dropout, batch norm stay frozen too)."""
        super().train(mode)
        self.module.eval()
        return self

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """td -> td with the navigator's action (no autograd graph is recorded)."""
        with torch.no_grad():
            return self.module(tensordict)
