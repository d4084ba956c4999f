"""The paper's figures from saved results: reward curves (Fig. 4), trajectories with footprints
every second (Fig. 5), metric bars with CI error bars (Figs. 6, 7), and one GIF per cell."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter
from matplotlib.patches import Polygon

from navrl.evaluation.report import RESULTS_JSON, load_trajectories, read_results
from navrl.game.outcomes import OUTCOMES

META = "eval_meta.json"  # written by navrl-eval: which scenarios are adversarial, plot settings

BAR_METRICS = (
    ("success_rate", "success rate"),
    ("extra_time", "extra time (s)"),
    ("extra_distance", "extra distance (m)"),
    ("average_speed", "average speed (m/s)"),
)


def _square(x: float, y: float, theta: float, half: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    local = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]], dtype=float) * half
    return local @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def _agent_color(i: int, k: int):
    return plt.cm.tab10(i % 10) if i < k else (0.35, 0.35, 0.35)


def _draw_episode(ax, traj: dict[str, np.ndarray], row: int, footprint_every: float) -> None:
    pose, half, goal = traj["pose"][:, row], traj["half_size"][row], traj["goal"][row]
    k, dt = int(traj["n_navigators"]), float(traj["dt"])
    end = traj["steps"][row]
    every = max(1, round(footprint_every / dt))
    for i in range(pose.shape[1]):
        last = int(end[i]) if i < k else pose.shape[0] - 1
        path = pose[: last + 1, i]
        color = _agent_color(i, k)
        ax.plot(path[:, 0], path[:, 1], color=color, lw=1.0)
        for t in range(0, last + 1, every):
            x, y, th = path[t]
            ax.add_patch(
                Polygon(_square(x, y, th, float(half[i])), closed=True, fill=False, ec=color, lw=0.6)
            )
        if i < k:
            ax.plot(*goal[i], marker="*", color=color, ms=8)
            ax.plot(*path[0, :2], marker="o", color=color, ms=4)
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)


def plot_trajectories(
    trajectories: dict[str, dict[str, np.ndarray]],
    scenario: str,
    path: str | Path,
    footprint_every: float = 1.0,
) -> Path:
    """One panel per controller: row 0's paths with footprints every ``footprint_every`` s (Fig. 5)."""
    names = list(trajectories)
    cols = min(3, len(names))
    rows = math.ceil(len(names) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.6 * rows), squeeze=False)
    for ax, name in zip(axes.flat, names):
        traj = trajectories[name]
        _draw_episode(ax, traj, 0, footprint_every)
        outcomes = [OUTCOMES[int(o)] for o in traj["outcome"][0]]
        ok = sum(o == "success" for o in outcomes)
        ax.set_title(f"{name}: {ok}/{len(outcomes)} arrived", fontsize=10)
    for ax in list(axes.flat)[len(names) :]:
        ax.axis("off")
    fig.suptitle(f"{scenario}: footprints every {footprint_every:g} s")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_metric_bars(records: list[dict[str, Any]], path: str | Path, title: str = "") -> Path:
    """2x2 bars (success, extra time, extra distance, average speed) per scenario and controller,
    with CI error bars (Figs. 6, 7)."""
    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    controllers = list(dict.fromkeys(r["controller"] for r in records))
    by = {(r["scenario"], r["controller"]): r for r in records}
    width = 0.8 / max(1, len(controllers))
    x = np.arange(len(scenarios))
    fig, axes = plt.subplots(2, 2, figsize=(4 + 1.6 * len(scenarios) * max(1, len(controllers)) / 3, 7))
    for ax, (key, ylabel) in zip(axes.flat, BAR_METRICS):
        for j, c in enumerate(controllers):
            vals = np.array([by.get((s, c), {}).get(key, math.nan) for s in scenarios], dtype=float)
            ci = np.array(
                [by.get((s, c), {}).get(f"{key}_ci", [math.nan, math.nan]) for s in scenarios], float
            )
            err = np.abs(np.stack((vals - ci[:, 0], ci[:, 1] - vals)))
            err = np.nan_to_num(err)
            ax.bar(
                x + (j - (len(controllers) - 1) / 2) * width,
                np.nan_to_num(vals),
                width,
                yerr=err,
                capsize=2,
                label=c,
                color=plt.cm.tab10(j % 10),
            )
        ax.set_xticks(x, scenarios)
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)
        if key == "success_rate":
            ax.set_ylim(0, 1.05)
    axes.flat[0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def read_history(path: str | Path, key: str = "navigator/reward") -> tuple[np.ndarray, np.ndarray]:
    """(iteration, ``key``) columns of a training history.csv."""
    with Path(path).open() as f:
        rows = [r for r in csv.DictReader(f) if r.get(key) not in (None, "")]
    its = np.array([float(r.get("iteration", i)) for i, r in enumerate(rows)])
    return its, np.array([float(r[key]) for r in rows])


def plot_reward_curves(logs: dict[str, Path], path: str | Path, key: str = "navigator/reward") -> Path:
    """Navigator reward per iteration of each schedule's training run, smoothed (Fig. 4)."""
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, log in logs.items():
        its, reward = read_history(log, key)
        window = max(1, len(reward) // 40)
        smooth = np.convolve(reward, np.ones(window) / window, mode="valid")
        ax.plot(its[window - 1 :], smooth, label=f"{name} ({Path(log).parent.name}/{Path(log).name})")
    ax.set_xlabel("iteration")
    ax.set_ylabel("navigator reward / step")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def make_gif(traj: dict[str, np.ndarray], path: str | Path, title: str = "", stride: int = 2) -> Path:
    """An animation of row 0 (footprints and trails), one frame every ``stride`` steps (PillowWriter)."""
    pose, half, goal = traj["pose"][:, 0], traj["half_size"][0], traj["goal"][0]
    k, dt = int(traj["n_navigators"]), float(traj["dt"])
    frames = list(range(0, pose.shape[0], stride))
    fig, ax = plt.subplots(figsize=(5, 5))
    pad = 1.0
    xy = np.concatenate((pose[..., :2].reshape(-1, 2), goal))
    ax.set_xlim(xy[:, 0].min() - pad, xy[:, 0].max() + pad)
    ax.set_ylim(xy[:, 1].min() - pad, xy[:, 1].max() + pad)
    ax.set_aspect("equal")
    for i in range(k):
        ax.plot(*goal[i], marker="*", color=_agent_color(i, k), ms=9)
    n = pose.shape[1]
    bodies = [
        ax.add_patch(
            Polygon(_square(*pose[0, i], float(half[i])), closed=True, fc=_agent_color(i, k), alpha=0.8)
        )
        for i in range(n)
    ]
    trails = [ax.plot([], [], color=_agent_color(i, k), lw=1)[0] for i in range(n)]
    clock = ax.set_title(title)

    def draw(t: int):
        for i in range(n):
            bodies[i].set_xy(_square(*pose[t, i], float(half[i])))
            trails[i].set_data(pose[: t + 1, i, 0], pose[: t + 1, i, 1])
        clock.set_text(f"{title}  t = {t * dt:.1f} s")
        return [*bodies, *trails, clock]

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    path = Path(path)
    anim.save(path, writer=PillowWriter(fps=max(1, round(1 / (dt * stride)))))
    plt.close(fig)
    return path


def make_figures(
    run_dir: str | Path,
    records: list[dict[str, Any]],
    trajectories: dict[tuple[str, str], dict[str, np.ndarray]],
    adversarial: dict[str, bool],
    reward_logs: dict[str, Path],
    footprint_every: float = 1.0,
    gif: bool = False,
    gif_stride: int = 2,
) -> list[Path]:
    """Every figure of a run into ``run_dir/figures``; ``adversarial`` maps scenario -> has adversaries."""
    out_dir = Path(run_dir) / "figures"
    out_dir.mkdir(parents=True, exist_ok=True)
    out: list[Path] = []
    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    for s in scenarios:
        per = {c: t for (sc, c), t in trajectories.items() if sc == s}
        if per:
            out.append(plot_trajectories(per, s, out_dir / f"trajectories_{_safe(s)}.png", footprint_every))
    for flag, name, title in (
        (False, "metrics_non_adversarial.png", "non-adversarial scenarios (Fig. 6)"),
        (True, "metrics_adversarial.png", "adversarial scenarios (Fig. 7)"),
    ):
        chosen = [r for r in records if adversarial.get(r["scenario"], False) == flag]
        if chosen:
            out.append(plot_metric_bars(chosen, out_dir / name, title))
    if reward_logs:
        out.append(plot_reward_curves(reward_logs, out_dir / "reward_curves.png"))
    if gif:
        for (s, c), traj in trajectories.items():
            out.append(
                make_gif(traj, out_dir / f"episode_{_safe(s)}_{_safe(c)}.gif", f"{s} / {c}", gif_stride)
            )
    return out


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)


def replot(run_dir: str | Path, gif: bool | None = None) -> list[Path]:
    """Regenerates every figure of a navrl-eval run dir from its saved results (``navrl-plot``)."""
    run_dir = Path(run_dir)
    if not (run_dir / RESULTS_JSON).is_file():
        raise FileNotFoundError(f"{run_dir} holds no {RESULTS_JSON}: is it a navrl-eval run dir?")
    meta = json.loads((run_dir / META).read_text()) if (run_dir / META).is_file() else {}
    logs = {k: Path(v) for k, v in meta.get("reward_logs", {}).items() if Path(v).is_file()}
    return make_figures(
        run_dir,
        read_results(run_dir),
        load_trajectories(run_dir),
        meta.get("adversarial", {}),
        logs,
        meta.get("footprint_every", 1.0),
        meta.get("gif", False) if gif is None else gif,
        meta.get("gif_stride", 2),
    )
