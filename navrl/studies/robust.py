"""The robustness suite: every controller against named adversary sets on the same seeded episodes.

Each set (``suite.sets``, conf/study.yaml) fixes who drives the adversaries and how capable they
are at tau = 1: a shipped policy's co-trained adversaries, the authors' test adversaries (1 m/s,
noisy perception), scripted strategies with exact positions (navrl/game/scripted.py) or a standing
crowd. For each (set, scenario, controller) cell ``episodes`` seeded episodes run in one batched
env (the same layouts for every controller and set). Scores per controller and paradigm: the mean
success over the sets (95% normal interval from the cells' binomial variances; sets are fixed, not
sampled) and the worst set (its Wilson interval). ``suite.recipes`` groups controllers that are
seeds of one training recipe: each recipe's score is the mean over its seeds, its interval from a
two-level bootstrap (seeds with replacement, then every cell's episodes as a binomial draw), so it
widens with the spread between seeds; the first recipe is the reference of every ``delta``.
``suite.from_results`` scores the cells of saved ``robust.json`` files instead of running any (to
join seeds evaluated in separate runs).

Writes into the run directory: ``robust.json`` (cells and scores), ``robust.csv`` (cells),
``robust.md`` (the matrix and the scores) and ``figures/robust.png`` (a heat map per paradigm).
Cells are cached as JSON (``suite.cache_dir``), keyed by everything that changes their result.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import json
import math
from pathlib import Path
from statistics import NormalDist
from typing import Any

import numpy as np
from tqdm import tqdm

from navrl.config.schema import ENV_RESULT_NEUTRAL_KEYS, LIDAR_RESULT_NEUTRAL_KEYS, ConfigError
from navrl.config.study_schema import AdversarySet, StudyConfig
from navrl.evaluation.metrics import wilson_interval
from navrl.evaluation.report import evaluated_record, json_safe, label
from navrl.evaluation.runner import run_cell
from navrl.evaluation.scenarios import load_scenario
from navrl.evaluation.suite import preflight
from navrl.studies.ablation import bootstrap_seed_means

JSON_NAME, CSV_NAME, MD_NAME, FIGURE = "robust.json", "robust.csv", "robust.md", "robust.png"
CELL_KEYS = ("success_rate", "collision_rate", "timeout_rate", "extra_time", "average_speed")


def set_config(study: StudyConfig, adversaries: AdversarySet, scenario: str) -> StudyConfig:
    """The evaluation config of one (set, scenario): tau = 1, the set's driver, speed, size,
    perception and crowd size; everything else (episodes, seed, time limit) from ``study``."""
    agg = study.env.aggressiveness
    changes: dict[str, Any] = {}
    if adversaries.max_speed is not None:
        changes["max_speed"] = [agg.max_speed[0], float(adversaries.max_speed)]
    if adversaries.side is not None:
        changes["side"] = [agg.side[0], float(adversaries.side)]
    rho2 = adversaries.rho2.get(scenario, adversaries.rho2.get("*"))
    if rho2 is not None:
        changes["rho2"] = [agg.rho2[0], float(rho2)]
    env = dataclasses.replace(study.env, aggressiveness=dataclasses.replace(agg, **changes))
    n_adv = adversaries.n_adversaries if adversaries.n_adversaries is not None else study.n_adversaries
    return dataclasses.replace(
        study, env=env, adversary_policy=adversaries.adversary_policy, tau=1.0, n_adversaries=n_adv
    )


def _fingerprint(name: str) -> str:
    """A controller or adversary name with the content hash of its policy file (a copied or
    renamed file keeps its cached cells; a retrained one at the same path does not)."""
    path = Path(name)
    if name.endswith(".pt") and path.is_file():
        return f"file:{hashlib.sha256(path.read_bytes()).hexdigest()[:16]}"
    from navrl.training.pretrained import pretrained_path

    shipped = pretrained_path(name)
    if shipped is not None:
        return f"file:{hashlib.sha256(shipped.read_bytes()).hexdigest()[:16]}"
    return name


# Env keys that choose between implementations with bit-identical results: left out of the cell
# key, so that switching them keeps every cached cell.
RESULT_NEUTRAL_ENV_KEYS = tuple(("lidar", key) for key in LIDAR_RESULT_NEUTRAL_KEYS) + tuple(
    (key,) for key in ENV_RESULT_NEUTRAL_KEYS
)


# Opponent constants that only these scripted strategies read.
HELD_OUT_CONSTANTS = {
    "ambush_radius": ("ambush",),
    "zigzag_angle": ("zigzag",),
    "zigzag_wavelength": ("zigzag",),
    "shadow_distance": ("shadow",),
    "pincer_radius": ("pincer",),
    "orbit_radius": ("orbit",),
    "orbit_sweep": ("orbit",),
    "procedural": ("procedural",),
}


def result_relevant_env(cfg: StudyConfig) -> dict[str, Any]:
    """``cfg.env`` as a dict without the RESULT_NEUTRAL_ENV_KEYS."""
    env = dataclasses.asdict(cfg.env)
    for *groups, key in RESULT_NEUTRAL_ENV_KEYS:
        where = env
        for group in groups:
            where = where.get(group, {})
        where.pop(key, None)
    opponents = env.get("opponents", {})
    if opponents.get("pool_fraction", 0.0) == 0.0:
        # No row draws a pooled opponent: the pool's keys change nothing (and cells cached before
        # they existed stay valid).
        for key in ("pool_fraction", "pool_slots"):
            opponents.pop(key, None)
    # The held-out strategies' constants change a cell only where one of their strategies drives
    # its adversaries (cells cached before they existed stay valid).
    drawn = set(opponents.get("strategies", [])) if opponents.get("scripted_fraction", 0.0) > 0 else set()
    drivers = drawn | {cfg.adversary_policy}
    for key, users in HELD_OUT_CONSTANTS.items():
        if not drivers & set(users):
            opponents.pop(key, None)
    return env


def cell_key(cfg: StudyConfig, scenario: str, controller: str) -> str:
    """A hash of everything a cell's result depends on."""
    what = {
        "controller": _fingerprint(controller),
        "adversaries": _fingerprint(cfg.adversary_policy),
        "scenario": scenario,
        "env": result_relevant_env(cfg),
        "options": cfg.controller_options.get(controller, {}),
        **{
            k: getattr(cfg, k)
            for k in (
                "episodes",
                "seed",
                "time_limit",
                "tau",
                "n_adversaries",
                "start_jitter",
                "adversary_deterministic",
                "navigator_deterministic",
                "v_ref",
                "ci_level",
                "bootstrap_samples",
            )
        },
    }
    return hashlib.sha256(json.dumps(what, sort_keys=True, default=str).encode()).hexdigest()[:24]


def unique_labels(controllers: list[str]) -> dict[str, str]:
    """Controller -> its table label: the file stem of a policy path, or ``<folder>/<stem>`` where
    two stems collide (e.g. the ``policy.pt`` of every run of a multirun)."""
    short = {c: label(c) for c in controllers}
    counts = {v: list(short.values()).count(v) for v in short.values()}
    return {
        c: f"{Path(c).parent.name}/{short[c]}" if counts[short[c]] > 1 and c.endswith(".pt") else short[c]
        for c in controllers
    }


def renamed_labels(labels: dict[str, str], rename: dict[str, str]) -> dict[str, str]:
    """Controller -> the name its rows carry: its label, or ``suite.rename``'s name for it."""
    unknown = sorted(set(rename) - set(labels.values()))
    if unknown:
        raise ConfigError(
            f"suite.rename: {unknown} name no controller's label (labels: {sorted(labels.values())})"
        )
    shown = {c: rename.get(name, name) for c, name in labels.items()}
    if len(set(shown.values())) != len(shown):
        raise ConfigError(f"suite.rename: two rows would share a name ({sorted(shown.values())})")
    return shown


def run_cells(study: StudyConfig, cache_dir: Path, progress: bool = True) -> list[dict[str, Any]]:
    """Every (set, scenario, controller) cell's record, from the cache where it holds one."""
    cache_dir.mkdir(parents=True, exist_ok=True)
    plan = []
    for adversaries in study.suite.selected:
        for scenario in study.scenarios:
            cfg = set_config(study, adversaries, scenario)
            for controller in study.controllers:
                plan.append((adversaries, scenario, controller, cfg))
    for adversaries in study.suite.selected:  # every input checked before the first episode
        preflight(dataclasses.replace(set_config(study, adversaries, study.scenarios[0]), figures=False))
    labels = unique_labels(list(study.controllers))
    if len(set(labels.values())) != len(labels):
        raise ConfigError(f"controllers {list(study.controllers)}: two of them share the label {labels}")
    records = []
    bar = tqdm(plan, desc="suite cells", unit="cell", disable=not progress)
    for adversaries, scenario, controller, cfg in bar:
        bar.set_postfix_str(f"{adversaries.name} x {scenario} x {controller}")
        path = cache_dir / f"{cell_key(cfg, scenario, controller)}.json"
        if path.is_file():
            record = json.loads(path.read_text())
        else:
            result = run_cell(load_scenario(scenario), controller, cfg)
            record = json_safe(evaluated_record(result, cfg))
            path.write_text(json.dumps(record, indent=2))
        records.append(
            record | {"set": adversaries.name, "set_kind": adversaries.kind, "controller": labels[controller]}
        )
    return records


def saved_cells(paths: list[str], controllers: list[str]) -> list[dict[str, Any]]:
    """The cells of ``controllers`` (labels) from saved ``robust.json`` files, in ``controllers``
    order. A label's cells are joined over the files (a suite run in ``suite.only`` parts); where
    two files hold the same (set, scenario) cell of a label, the first file's is kept."""
    found: dict[str, dict[tuple[Any, Any], dict[str, Any]]] = {}
    for path in paths:
        try:
            cells = json.loads(Path(path).read_text())["cells"]
            for c in cells:
                found.setdefault(c["controller"], {}).setdefault((c.get("set"), c["scenario"]), c)
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
            raise ConfigError(
                f"suite.from_results: {path} is not a robust.json of navrl-study robust ({err})"
            ) from err
    labels = unique_labels(list(controllers))
    missing = [labels[c] for c in controllers if labels[c] not in found]
    if missing:
        raise ConfigError(f"suite.from_results: no cells for {missing} (the files hold {sorted(found)})")
    return [cell for c in controllers for cell in found[labels[c]].values()]


def successes(record: dict[str, Any]) -> tuple[int, int]:
    """(successful robot-episodes, scored robot-episodes) of a cell record."""
    n = int(record["robot_episodes"])
    return round(record["success_rate"] * n), n


def scores(records: list[dict[str, Any]], level: float = 0.95) -> list[dict[str, Any]]:
    """Per controller and scenario (and ``all``): mean success over the sets with its interval,
    and the worst set with its Wilson interval."""
    z = NormalDist().inv_cdf(0.5 + level / 2)
    out = []
    controllers = list(dict.fromkeys(r["controller"] for r in records))
    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    for controller in controllers:
        for scenario in [*scenarios, "all"]:
            cells = [
                r for r in records if r["controller"] == controller and scenario in (r["scenario"], "all")
            ]
            rates = [r["success_rate"] for r in cells]
            var = sum(p * (1 - p) / successes(r)[1] for p, r in zip(rates, cells, strict=True))
            mean = sum(rates) / len(rates)
            half = z * math.sqrt(var) / len(rates)
            worst = min(cells, key=lambda r: r["success_rate"])
            out.append(
                {
                    "controller": controller,
                    "scenario": scenario,
                    "cells": len(cells),
                    "mean_success": mean,
                    "mean_success_ci": [max(0.0, mean - half), min(1.0, mean + half)],
                    "worst_success": worst["success_rate"],
                    "worst_success_ci": list(wilson_interval(*successes(worst), level)),
                    "worst_set": f"{worst['set']}" + ("" if scenario != "all" else f" ({worst['scenario']})"),
                }
            )
    return out


def recipe_scores(
    records: list[dict[str, Any]],
    recipes: dict[str, list[str]],
    level: float = 0.95,
    samples: int = 4000,
    seed: int = 0,
) -> list[dict[str, Any]]:
    """Per recipe (``name -> member labels``, as in ``records``) and scenario (and ``all``): the mean
    over its seeds of each seed's mean success over the sets, a seed-resampling bootstrap interval,
    the per-seed means and the difference to the first recipe (with its interval)."""
    rng = np.random.default_rng(seed)
    alpha = (1 - level) / 2
    scenarios = [*dict.fromkeys(r["scenario"] for r in records), "all"]

    def cells_of(member: str, scenario: str) -> np.ndarray:
        """(successes, episodes) of each of a member's cells ``[C, 2]``, in a fixed (set, scenario) order."""
        cells = sorted(
            (r for r in records if r["controller"] == member and scenario in (r["scenario"], "all")),
            key=lambda r: (r["set"], r["scenario"]),
        )
        if not cells:
            raise ConfigError(f"suite.recipes: {member!r} has no cells in the {scenario!r} results")
        return np.array([successes(r) for r in cells], dtype=float)

    draws, out = {}, []
    for name, members in recipes.items():
        for scenario in scenarios:
            per_member = [cells_of(m, scenario) for m in members]
            if len({c.shape for c in per_member}) > 1:
                sizes = {m: len(c) for m, c in zip(members, per_member, strict=True)}
                raise ConfigError(
                    f"suite.recipes.{name}: its seeds have different cells in {scenario!r} ({sizes})"
                )
            counts = np.stack(per_member)  # [S, C, 2]
            draws[name, scenario] = bootstrap_seed_means(counts, samples, rng)
            per_seed = (counts[..., 0] / counts[..., 1]).mean(axis=1)
            record = {
                "recipe": name,
                "scenario": scenario,
                "seeds": list(members),
                "mean_success": float(per_seed.mean()),
                "mean_success_ci": [float(np.quantile(draws[name, scenario], q)) for q in (alpha, 1 - alpha)],
                "per_seed": [float(x) for x in per_seed],
            }
            reference = next(iter(recipes))
            if name != reference:
                diff = draws[name, scenario] - draws[reference, scenario]
                base = next(r for r in out if r["recipe"] == reference and r["scenario"] == scenario)
                record["delta"] = record["mean_success"] - base["mean_success"]
                record["delta_ci"] = [float(np.quantile(diff, q)) for q in (alpha, 1 - alpha)]
            out.append(record)
    return out


def recipe_markdown(rows: list[dict[str, Any]]) -> str:
    """The recipes' table: mean over seeds [interval] per scenario, per-seed means, delta."""
    scenarios = list(dict.fromkeys(r["scenario"] for r in rows))
    recipes = list(dict.fromkeys(r["recipe"] for r in rows))
    at = {(r["recipe"], r["scenario"]): r for r in rows}
    head = ["recipe", "seeds", *scenarios, "per seed (all)", f"delta vs {recipes[0]} (all)"]
    lines = [
        "### recipes (mean over seeds [95% CI, seeds resampled])",
        "",
        "| " + " | ".join(head) + " |",
        "|" + "---|" * len(head),
    ]
    for name in recipes:
        row = [name, str(len(at[name, scenarios[0]]["seeds"]))]
        for s in scenarios:
            r = at[name, s]
            lo, hi = r["mean_success_ci"]
            row.append(f"{100 * r['mean_success']:.1f}% [{100 * lo:.1f}, {100 * hi:.1f}]")
        whole = at[name, "all"]
        row.append(" / ".join(f"{100 * x:.1f}" for x in whole["per_seed"]))
        if "delta" in whole:
            lo, hi = whole["delta_ci"]
            row.append(f"{100 * whole['delta']:+.1f} [{100 * lo:+.1f}, {100 * hi:+.1f}]")
        else:
            row.append("-")
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def _pct(value: float) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{100 * value:.0f}%"


def markdown(records: list[dict[str, Any]], score_rows: list[dict[str, Any]]) -> str:
    """The success matrix per scenario (controllers x sets) and the robust scores."""
    sets = list(dict.fromkeys(r["set"] for r in records))
    controllers = list(dict.fromkeys(r["controller"] for r in records))
    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    cell = {(r["controller"], r["scenario"], r["set"]): r for r in records}
    score = {(s["controller"], s["scenario"]): s for s in score_rows}
    parts = []
    for scenario in scenarios:
        head = ["controller", *sets, "mean [95% CI]", "worst"]
        lines = [f"### {scenario}", "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
        for c in controllers:
            row = [
                _pct(cell[c, scenario, s]["success_rate"]) if (c, scenario, s) in cell else "" for s in sets
            ]
            sc = score[c, scenario]
            lo, hi = sc["mean_success_ci"]
            row += [f"{_pct(sc['mean_success'])} [{_pct(lo)}, {_pct(hi)}]", f"{_pct(sc['worst_success'])}"]
            lines.append(f"| {c} | " + " | ".join(row) + " |")
        parts.append("\n".join(lines))
    head = ["controller", *[f"{s} mean / worst" for s in [*scenarios, "all"]]]
    lines = ["### robust score (mean over sets [95% CI] / worst set)", "", "| " + " | ".join(head) + " |"]
    lines.append("|" + "---|" * len(head))
    for c in controllers:
        row = []
        for s in [*scenarios, "all"]:
            sc = score[c, s]
            lo, hi = sc["mean_success_ci"]
            row.append(f"{_pct(sc['mean_success'])} [{_pct(lo)}, {_pct(hi)}] / {_pct(sc['worst_success'])}")
        lines.append(f"| {c} | " + " | ".join(row) + " |")
    parts.append("\n".join(lines))
    return "\n\n".join(parts)


def plot_matrix(records: list[dict[str, Any]], path: str | Path, title: str = "") -> Path:
    """A heat map of success per scenario: controllers (rows) x adversary sets (columns)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    sets = list(dict.fromkeys(r["set"] for r in records))
    controllers = list(dict.fromkeys(r["controller"] for r in records))
    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    cell = {(r["controller"], r["scenario"], r["set"]): r["success_rate"] for r in records}
    fig, axes = plt.subplots(
        1,
        len(scenarios),
        figsize=(0.55 * len(sets) * len(scenarios) + 3, 0.45 * len(controllers) + 2.2),
        squeeze=False,
    )
    for ax, scenario in zip(axes[0], scenarios, strict=True):
        grid = np.array([[cell.get((c, scenario, s), np.nan) for s in sets] for c in controllers])
        image = ax.imshow(grid, vmin=0, vmax=1, cmap="viridis", aspect="auto")
        for (i, j), v in np.ndenumerate(grid):
            if np.isfinite(v):
                ax.text(
                    j,
                    i,
                    f"{100 * v:.0f}",
                    ha="center",
                    va="center",
                    fontsize=7,
                    color="white" if v < 0.6 else "black",
                )
        ax.set_xticks(range(len(sets)), sets, rotation=60, ha="right", fontsize=7)
        # Controller names on the first panel only: the panels share their rows.
        ax.set_yticks(range(len(controllers)), controllers if ax is axes[0][0] else [], fontsize=8)
        ax.set_title(scenario)
    fig.colorbar(image, ax=axes[0].tolist(), shrink=0.8, label="success")
    if title:
        fig.suptitle(title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


def write_csv(records: list[dict[str, Any]], path: Path) -> Path:
    """One row per cell: set, scenario, controller, counts and the main metrics with CIs."""
    fields = ["set", "set_kind", "scenario", "controller", "controller_source", "episodes"]
    for key in CELL_KEYS:
        fields += [key, f"{key}_low", f"{key}_high"]
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        writer.writeheader()
        for r in records:
            row = dict(r)
            for key in CELL_KEYS:
                row[f"{key}_low"], row[f"{key}_high"] = (r.get(f"{key}_ci") or [None, None])[:2]
            writer.writerow(row)
    return path


def run_robust(study: StudyConfig, run_dir: str | Path, progress: bool = True) -> str:
    """Runs the suite; writes robust.json/.csv/.md and the figure; returns the Markdown."""
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    if study.suite.from_results:
        records = saved_cells(study.suite.from_results, list(study.controllers))
    else:
        cache = Path(study.suite.cache_dir) if study.suite.cache_dir else run_dir / "cells"
        records = run_cells(study, cache, progress)
    labels = unique_labels(list(study.controllers))
    shown = renamed_labels(labels, study.suite.rename)
    for r in records:
        r["controller"] = study.suite.rename.get(r["controller"], r["controller"])
    score_rows = scores(records, study.ci_level)
    recipes = {name: [shown[m] for m in members] for name, members in study.suite.recipes.items()}
    recipe_rows = recipe_scores(records, recipes, study.ci_level) if recipes else []
    results = {"cells": records, "scores": score_rows} | ({"recipes": recipe_rows} if recipe_rows else {})
    (run_dir / JSON_NAME).write_text(json.dumps(json_safe(results), indent=2))
    write_csv(records, run_dir / CSV_NAME)
    text = markdown(records, score_rows)
    if recipe_rows:
        text += "\n\n" + recipe_markdown(recipe_rows)
    (run_dir / MD_NAME).write_text(text + "\n")
    if study.figures:
        plot_matrix(records, run_dir / "figures" / FIGURE, "success against each adversary set (tau = 1)")
    return text
