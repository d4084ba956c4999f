"""Per-iteration statistics from a collected batch: rewards per term, episode outcomes."""

from __future__ import annotations

import torch
from tensordict import TensorDictBase

from navrl.config.schema import OPPONENT_KINDS, PARADIGMS, POOL_CODE_BASE


def batch_metrics(data: TensorDictBase) -> dict[str, float]:
    """Mean reward per group and term per step, and outcome rates of the episodes that ended in
    ``data`` ``[rows, time]`` (success = the protagonist/robot reached its goal without collision)."""
    nxt = data.get("next")
    out: dict[str, float] = {}
    for group in ("navigator", "adversary"):
        if group not in nxt.keys():
            continue
        out[f"{group}/reward"] = float(nxt.get((group, "reward")).mean())
        for term, value in nxt.get((group, "info")).items():
            if value.dtype != torch.bool:
                out[f"{group}/reward_{term}"] = float(value.mean())
    done = nxt.get("done").squeeze(-1)  # [rows, time]
    arrived = nxt.get(("navigator", "info", "arrived")).squeeze(-1)  # [rows, time, K]
    collided = nxt.get(("navigator", "info", "collided")).squeeze(-1)
    truncated = nxt.get("truncated").squeeze(-1)
    if "adversary" in nxt.keys():  # one protagonist per row: the row's outcome is its outcome
        success, crash = arrived[..., 0] & ~collided[..., 0], collided[..., 0]
        ended = done
        paradigm = nxt.get(("state", "paradigm")).squeeze(-1)
    else:  # every robot's own outcome, counted when it finishes
        success, crash = (arrived & ~collided), collided
        ended = arrived | collided | truncated[..., None]
        paradigm = None
    n = float(ended.sum())
    out["episodes"] = n
    if n:
        out["success_rate"] = float((success & ended).sum()) / n
        out["collision_rate"] = float((crash & ended).sum()) / n
        timeout = truncated if paradigm is not None else truncated[..., None] & ended & ~(arrived | collided)
        out["timeout_rate"] = float(timeout.sum()) / n
    if paradigm is not None:
        for code, name in enumerate(PARADIGMS):
            sel = ended & (paradigm == code)
            m = float(sel.sum())
            if m:
                out[f"{name}/success_rate"] = float((success & sel).sum()) / m
    opponent = nxt.get(("state", "opponent"), None)
    if paradigm is not None and opponent is not None:
        code_of = opponent.squeeze(-1).clamp_max(POOL_CODE_BASE)  # every pooled slot counts as "pool"
        for code, name in enumerate(OPPONENT_KINDS):
            sel = ended & (code_of == code)
            m = float(sel.sum())
            if m:
                out[f"opponent_{name}/success_rate"] = float((success & sel).sum()) / m
    if n and "adversary" in nxt.keys():
        out["adversary/crashes_per_episode"] = float(nxt.get(("adversary", "info", "crashed")).sum()) / n
    out["tau"] = float(nxt.get(("state", "tau")).mean())
    return out
