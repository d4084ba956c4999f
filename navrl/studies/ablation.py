"""The ablation study: training choices (rows, conf/ablation/*.yaml) x seeds, every run's navigator
evaluated against the same adversaries, one table and one figure.

A row's success is the mean over its seeds of each seed's success rate (seeds weigh equally); its CI
comes from a two-level bootstrap (seeds with replacement, then each seed's episodes as a binomial
draw), so it widens with the spread between seeds and not only with the episode count. ``delta`` is
the row's mean minus the reference row's, with its bootstrap CI.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import OmegaConf
from tqdm import tqdm

from navrl.config.schema import ConfigError
from navrl.config.study_schema import StudyConfig
from navrl.evaluation.report import json_safe
from navrl.evaluation.runner import run_cell
from navrl.evaluation.suite import preflight
from navrl.game.outcomes import SUCCESS

ALL = "all"  # the pooled column: every scenario of the study
# Config keys that differ between runs of one row or say nothing about the training choice (a
# process setting such as env.tune_allocator changes speed, not what is learned).
_IGNORED_KEYS = (
    "seed",
    "resume",
    "threads",
    "name",
    "logger.",
    "checkpoint_every",
    "eval_episodes",
    "env.tune_allocator",
)


@dataclass
class AblationRun:
    """One training run of the sweep: its row, seed, directory and (when finished) policy."""

    row: str
    seed: int
    run_dir: Path
    config: dict[str, Any]
    summary: dict[str, Any] | None = None
    # scenario -> (successes, robot episodes) against the study's adversaries
    counts: dict[str, tuple[int, int]] = field(default_factory=dict)

    @property
    def policy(self) -> Path | None:
        """The run's exported actors, or None when the run did not finish."""
        path = self.run_dir / "policy.pt"
        return path if path.is_file() else None


def _overrides(run_dir: Path) -> dict[str, str]:
    items = OmegaConf.to_container(OmegaConf.load(run_dir / ".hydra" / "overrides.yaml"))
    pairs = (str(item).lstrip("+~").split("=", 1) for item in items)
    return {k: v for k, v in (p for p in pairs if len(p) == 2)}


def discover_runs(sweep_dir: str | Path, row_key: str = "ablation") -> list[AblationRun]:
    """Every Hydra job directory under ``sweep_dir`` (it holds ``.hydra/overrides.yaml``), finished
    or not; the ``row_key`` override names its row ("default" when absent)."""
    runs = []
    for marker in sorted(Path(sweep_dir).rglob("overrides.yaml")):
        if marker.parent.name != ".hydra" or not (marker.parent / "config.yaml").is_file():
            continue
        run_dir = marker.parent.parent
        config = OmegaConf.to_container(OmegaConf.load(marker.parent / "config.yaml"), resolve=False)
        overrides = _overrides(run_dir)
        summary_file = run_dir / "summary.json"
        runs.append(
            AblationRun(
                row=overrides.get(row_key, "default"),
                seed=int(overrides.get("seed", config.get("seed", 0))),
                run_dir=run_dir,
                config=config,
                summary=json.loads(summary_file.read_text()) if summary_file.is_file() else None,
            )
        )
    return runs


def _flat(tree: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(tree, dict):
        out: dict[str, Any] = {}
        for key, value in tree.items():
            out |= _flat(value, f"{prefix}{key}.")
        return out
    return {prefix[:-1]: tree}


def config_difference(config: dict[str, Any], reference: dict[str, Any], limit: int = 6) -> str:
    """The training-config keys where ``config`` differs from ``reference`` ("k=v, ..."), seeds and
    bookkeeping keys left out."""
    mine, theirs = _flat(config), _flat(reference)
    changed = [
        f"{k}={mine.get(k)}"
        for k in sorted(set(mine) | set(theirs))
        if mine.get(k) != theirs.get(k) and not any(k == i or k.startswith(i) for i in _IGNORED_KEYS)
    ]
    if len(changed) > limit:
        changed = [*changed[:limit], f"... ({len(changed) - limit} more)"]
    return ", ".join(changed) or "-"


def bootstrap_seed_means(counts: np.ndarray, samples: int, rng: np.random.Generator) -> np.ndarray:
    """Bootstrap draws ``[samples]`` of the mean over seeds of per-seed success rates.

    ``counts [S, 2]``: (successes, episodes) per seed, or ``[S, C, 2]`` per seed and cell (a seed's
    rate is then the mean of its C cells' rates). Seeds are resampled with replacement, then each
    resampled cell's rate is redrawn as Binomial(episodes, rate) / episodes.
    """
    counts = counts[:, None] if counts.ndim == 2 else counts  # [S, C, 2]
    successes, episodes = counts[..., 0].astype(float), counts[..., 1].astype(np.int64)
    rates = successes / episodes
    pick = rng.integers(0, len(rates), size=(samples, len(rates)))
    draws = rng.binomial(episodes[pick], rates[pick]) / episodes[pick]
    return draws.mean(axis=(1, 2))


def aggregate(
    runs: list[AblationRun],
    scenarios: list[str],
    reference_row: str,
    level: float = 0.95,
    samples: int = 2000,
    seed: int = 0,
) -> list[dict[str, Any]]:
    """One record per row: per scenario (and ``all`` pooled per seed) the mean success over seeds,
    its CI, the per-seed rates and the difference to ``reference_row``."""
    finished = [r for r in runs if r.counts]
    rows = list(dict.fromkeys(r.row for r in finished))
    if reference_row in rows:
        rows.remove(reference_row)
        rows.insert(0, reference_row)
    rng = np.random.default_rng(seed)
    alpha = (1 - level) / 2
    columns = [*scenarios, ALL]

    by_row = {row: sorted((r for r in finished if r.row == row), key=lambda r: r.seed) for row in rows}
    reference = by_row[reference_row][0] if reference_row in by_row else None

    def counts_of(row: str, column: str) -> np.ndarray:
        """(successes, episodes) per seed ``[S, 2]`` of ``row`` in ``column`` (ALL: every scenario)."""
        if column == ALL:
            return np.array([np.sum(list(r.counts.values()), axis=0) for r in by_row[row]])
        return np.array([r.counts[column] for r in by_row[row]])

    draws = {(row, c): bootstrap_seed_means(counts_of(row, c), samples, rng) for row in rows for c in columns}
    records = []
    for row in rows:
        members = by_row[row]
        summaries = [r.summary for r in members if r.summary]
        record: dict[str, Any] = {
            "row": row,
            "seeds": [r.seed for r in members],
            "changes": config_difference(members[0].config, reference.config) if reference else "-",
            "wall_s": float(np.mean([x["wall_s"] for x in summaries])) if summaries else math.nan,
            "frames": int(np.mean([x["frames"] for x in summaries])) if summaries else 0,
        }
        for column in columns:
            c = counts_of(row, column)
            rates = c[:, 0] / c[:, 1]
            d = draws[(row, column)]
            record[f"{column}/success_rate"] = float(rates.mean())
            record[f"{column}/success_rate_ci"] = [
                float(np.quantile(d, alpha)),
                float(np.quantile(d, 1 - alpha)),
            ]
            record[f"{column}/per_seed"] = [float(x) for x in rates]
            record[f"{column}/episodes"] = int(c[:, 1].sum())
            if reference is not None and row != reference_row:
                base = counts_of(reference_row, column)
                diff = d - draws[(reference_row, column)]
                record[f"{column}/delta"] = float(rates.mean() - (base[:, 0] / base[:, 1]).mean())
                record[f"{column}/delta_ci"] = [
                    float(np.quantile(diff, alpha)),
                    float(np.quantile(diff, 1 - alpha)),
                ]
        records.append(record)
    return records


def _pct(x: float) -> str:
    return f"{100 * x:.1f}"


def markdown(records: list[dict[str, Any]], scenarios: list[str], caption: str) -> str:
    """The ablation table: success % [CI] per scenario and pooled, delta to the reference."""
    head = [
        "row",
        "seeds",
        f"{ALL} % [CI]",
        "delta vs ref (pp) [CI]",
        *[f"{s} %" for s in scenarios],
        "per-seed (all)",
        "what differs from the reference",
    ]
    lines = [caption, "", "| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    for r in records:
        lo, hi = r[f"{ALL}/success_rate_ci"]
        delta = "-"
        if f"{ALL}/delta" in r:
            dlo, dhi = r[f"{ALL}/delta_ci"]
            mark = " *" if dlo > 0 or dhi < 0 else ""
            delta = f"{100 * r[f'{ALL}/delta']:+.1f} [{100 * dlo:+.1f}, {100 * dhi:+.1f}]{mark}"
        cells = [
            r["row"],
            str(len(r["seeds"])),
            f"{_pct(r[f'{ALL}/success_rate'])} [{_pct(lo)}, {_pct(hi)}]",
            delta,
            *[_pct(r[f"{s}/success_rate"]) for s in scenarios],
            " / ".join(_pct(x) for x in r[f"{ALL}/per_seed"]),
            r["changes"],
        ]
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("`*`: the delta's CI excludes 0. CIs: two-level bootstrap over seeds and episodes.")
    return "\n".join(lines)


def plot_ablation(records: list[dict[str, Any]], scenarios: list[str], path: str | Path, title: str) -> Path:
    """Horizontal bars of each row's pooled success with CI whiskers, per-seed dots and per-scenario
    markers; the reference row's mean as a dashed line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    n = len(records)
    fig, ax = plt.subplots(figsize=(8, 0.45 * n + 1.6))
    ys = np.arange(n)[::-1]
    means = np.array([r[f"{ALL}/success_rate"] for r in records])
    ci = np.array([r[f"{ALL}/success_rate_ci"] for r in records])
    ax.barh(ys, means, xerr=[means - ci[:, 0], ci[:, 1] - means], color="#9ecae1", capsize=3, label=f"{ALL}")
    for y, r in zip(ys, records):
        seeds = r[f"{ALL}/per_seed"]
        ax.scatter(seeds, [y] * len(seeds), color="k", s=10, zorder=3)
    for i, (scenario, marker) in enumerate(zip(scenarios, "^sDvo")):
        ax.scatter(
            [r[f"{scenario}/success_rate"] for r in records],
            ys + 0.25 - 0.25 * i,
            marker=marker,
            s=22,
            zorder=3,
            label=scenario,
        )
    ax.axvline(means[0], color="gray", ls="--", lw=1)
    ax.set_yticks(ys, [r["row"] for r in records])
    top = max([*ci[:, 1], *(r[f"{s}/success_rate"] for r in records for s in scenarios)])
    ax.set_xlim(0, min(1.0, max(0.1, 1.15 * top)))  # low rates stay readable
    ax.set_xlabel("success rate (mean over seeds; black dots: seeds)")
    ax.set_title(title, fontsize=10)
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


CACHE_DIR = "ablation_eval"  # inside each run dir: one JSON per (evaluation settings, scenario)


def evaluation_key(study: StudyConfig, scenario: str, policy: Path) -> str:
    """A digest of everything that decides a cell's outcome counts (settings, scenario, policy file)."""
    settings = {
        "scenario": scenario,
        "env": dataclasses.asdict(study.env),
        "policy_mtime_ns": policy.stat().st_mtime_ns,
        "policy_size": policy.stat().st_size,
        **{
            k: getattr(study, k)
            for k in (
                "episodes",
                "seed",
                "tau",
                "time_limit",
                "adversary_policy",
                "adversary_deterministic",
                "navigator_deterministic",
                "start_jitter",
            )
        },
    }
    return hashlib.sha1(json.dumps(settings, sort_keys=True, default=str).encode()).hexdigest()[:16]


def evaluate_runs(study: StudyConfig, runs: list[AblationRun], progress: bool = True) -> None:
    """Fills each finished run's ``counts``: its navigator on every study scenario vs the study's
    adversaries (``adversary_policy`` at ``tau``), ``episodes`` seeded episodes per cell.

    Counts are cached in ``<run_dir>/ablation_eval/<key>.json``: rerunning the study while a sweep
    is still going evaluates only the runs (and settings) it has not seen."""
    cells = [(run, sc) for run in runs if run.policy is not None for sc in study.scenarios]
    bar = tqdm(total=len(cells), desc="ablation cells", unit="cell", disable=not progress)
    for run in runs:
        if run.policy is None:
            continue
        cfg = dataclasses.replace(study, controllers=[str(run.policy)], controller_options={})
        for scenario in preflight(cfg):
            bar.set_postfix_str(f"{run.row} seed {run.seed} {scenario.name}")
            cache = run.run_dir / CACHE_DIR / f"{evaluation_key(study, scenario.name, run.policy)}.json"
            if cache.is_file():
                hits, n = json.loads(cache.read_text())["counts"]
            else:
                records = run_cell(scenario, str(run.policy), cfg).records
                hits, n = int((records.outcome == SUCCESS).sum()), len(records)
                cache.parent.mkdir(exist_ok=True)
                tmp = cache.with_suffix(".tmp")
                tmp.write_text(json.dumps({"scenario": scenario.name, "counts": [hits, n]}))
                tmp.replace(cache)
            run.counts[scenario.name] = (hits, n)
            bar.update(1)
    bar.close()


def run_ablation(study: StudyConfig, run_dir: str | Path, progress: bool = True) -> str:
    """Discovers the sweep's runs, evaluates them, writes ablation.json/.csv/.md and
    figures/ablation.png into ``run_dir``; returns the Markdown table."""
    runs = discover_runs(study.sweep_dir, study.row_key)
    if not any(r.policy for r in runs):
        raise ConfigError(
            f"sweep_dir={study.sweep_dir!r}: no finished run (a job directory with .hydra/ and policy.pt);"
            ' run `navrl-train -m experiment=ablation "ablation=glob(*)" seed=0,1,2` first'
        )
    evaluate_runs(study, runs, progress)
    records = aggregate(
        runs, list(study.scenarios), study.reference_row, study.ci_level, study.bootstrap_samples, study.seed
    )
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    unfinished = [str(r.run_dir) for r in runs if r.policy is None]
    adversaries = f"{study.adversary_policy} adversaries at tau={study.tau:g}"
    caption = (
        f"Success of each ablation row's navigator vs {adversaries}, {study.episodes} episodes per"
        f" scenario and seed; {len(runs) - len(unfinished)} finished runs in {study.sweep_dir}."
    )
    table = markdown(records, list(study.scenarios), caption)
    if unfinished:
        table += f"\n\nNot finished (no policy.pt; left out): {', '.join(unfinished)}"
    payload = {
        "sweep_dir": str(study.sweep_dir),
        "adversaries": adversaries,
        "episodes": study.episodes,
        "scenarios": list(study.scenarios),
        "rows": records,
        "runs": [
            {
                "row": r.row,
                "seed": r.seed,
                "run_dir": str(r.run_dir),
                "counts": r.counts,
                "own_adversaries_tau1": (r.summary or {}).get("eval_tau1", {}).get("success_rate"),
            }
            for r in runs
        ],
        "unfinished": unfinished,
    }
    (run_dir / "ablation.json").write_text(json.dumps(json_safe(payload), indent=2))
    (run_dir / "ablation.md").write_text(table + "\n")
    with open(run_dir / "ablation.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["row", "seed", "scenario", "successes", "episodes"])
        for r in runs:
            for scenario, (hits, n) in r.counts.items():
                writer.writerow([r.row, r.seed, scenario, hits, n])
    if study.figures:
        plot_ablation(
            records, list(study.scenarios), run_dir / "figures" / "ablation.png", f"ablation vs {adversaries}"
        )
    return table
