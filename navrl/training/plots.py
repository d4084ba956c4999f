"""Training curves as a PNG: reward, success rate and tau against iterations."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def _smooth(values: list[float], window: int) -> list[float]:
    out, acc = [], []
    for v in values:
        acc.append(v)
        if len(acc) > window:
            acc.pop(0)
        out.append(sum(acc) / len(acc))
    return out


def plot_training_curves(history: list[dict[str, float]], path: str | Path, title: str = "") -> Path:
    """Writes reward / success / tau curves from a Trainer history to ``path`` (PNG)."""
    its = [h["iteration"] for h in history]
    window = max(1, len(history) // 40)
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    axes[0].plot(its, _smooth([h["navigator/reward"] for h in history], window), label="navigator")
    if "adversary/reward" in history[0]:
        axes[0].plot(its, _smooth([h["adversary/reward"] for h in history], window), label="adversaries")
    axes[0].set_ylabel("reward / step")
    axes[0].legend()
    for key, label in (
        ("success_rate", "all"),
        ("chasing/success_rate", "chasing"),
        ("blocking/success_rate", "blocking"),
        ("crossing/success_rate", "crossing"),
    ):
        if any(key in h for h in history):
            axes[1].plot(its, _smooth([h.get(key, float("nan")) for h in history], window), label=label)
    axes[1].set_ylabel("training success")
    axes[1].set_ylim(0, 1)
    axes[1].legend(fontsize=8)
    axes[2].plot(its, [h["tau"] for h in history])
    axes[2].set_ylabel("tau")
    axes[2].set_xlabel("iteration")
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
