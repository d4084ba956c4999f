"""Env-steps/s of the Markov game with random actions, eager vs compiled LIDAR.

Times ``env.step_and_maybe_reset`` (the collector's path: physics, LIDAR, rewards, partial resets
and torchrl's tensordict plumbing) for the adversarial game (1 LIDAR robot + 3 adversaries, mixed
paradigms, tau=1) and the 6-robot swap (6 LIDAR robots), and the step kernel alone (physics,
collisions, LIDAR, rewards; no torchrl plumbing, no resets).

The crowd table steps the circle layout with 6, 12 and 24 LIDAR robots at 1024 envs, with the
dense LIDAR (every beam against every box) and the culled one (env.lidar.cull), rounds of the two
interleaved so that a shared machine's load hits both alike; it prints the 24-vs-6 step-time ratio.
On the fixed 4 m circle more robots also means denser starts (6: neighbours 4.2 m apart, out of
LIDAR range; 24: 1.0 m, several in range), so that ratio measures density as much as N.
``--crowd-spacing S`` keeps the density instead: the radius grows as N S / (2 pi) (the arena with
it), so neighbours start S m apart at every N and a culled scan should cost the same per robot.

    python benchmarks/sim_throughput.py                      # full table, writes results JSON
    python benchmarks/sim_throughput.py --batches 64 1024 --modes eager
    python benchmarks/sim_throughput.py --crowd-only --crowd 6 12 24 --modes eager
    python benchmarks/sim_throughput.py --crowd-only --crowd-spacing 1.5 --modes eager
    python benchmarks/sim_throughput.py --vmas --batches 64 1024 --scenarios swap6 --crowd
    python benchmarks/sim_throughput.py --vmas --vmas-batches 1024 --vmas-rounds 3 --batches 1024
    python benchmarks/sim_throughput.py --overrides env.lidar.cull_compiled_rays=false   # A/B a switch

``--vmas`` (needs ``pip install -e '.[bench]'``; never a runtime dependency) times VMAS's navigation
scenario in the same run, with the swap's robots and beams (6 agents, 360 LIDAR rays), through
torchrl's ``VmasEnv`` (``step_and_maybe_reset`` and ``rollout``, the same plumbing as navrl's), and
prints navrl-swap6 / VMAS ratios for each batch size; ``--vmas-rounds N`` adds N interleaved
rounds of the two (the median ratio), for a host whose speed drifts between the grid and the VMAS
cells. Every cell also times ``env.rollout(N)`` with random actions (``--rollout-steps``), torchrl's
generic loop, which pays the tensordict work navrl's collectors avoid: the median of 3 rollouts
after an untimed first one (its seconds are kept as ``rollout_first_s``), as the steps are timed
after a warm-up.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import statistics
import time
from pathlib import Path

import torch
import yaml
from tensordict import TensorDictBase

import navrl
from navrl.machine import describe_machine, machine_facts

SCENARIOS = {"adversarial": "mixed", "swap6": "swap6"}
# Warm-up of every cell: at least 3 steps, then up to this many steps or seconds, whichever first;
# then on while any of the last WARMUP_QUIET steps took over WARMUP_SPIKE x their median (a
# compilation: a reset kernel compiles at the first partial reset, seconds on a slow CPU), up to
# WARMUP_MAX_SECONDS in all.
WARMUP_STEPS, WARMUP_SECONDS = 200, 2.0
WARMUP_QUIET, WARMUP_SPIKE, WARMUP_MAX_SECONDS = 20, 5.0, 60.0


def time_steps(
    env, num_envs: int, seconds: float, rollout_steps: int, rollout_rounds: int = 3
) -> tuple[dict, TensorDictBase]:
    """Times ``env.step_and_maybe_reset`` with fresh random actions, then ``env.rollout``; returns
    env-steps/s (both), step latency and CPU time a step (ms), warm-up seconds, and the last root
    td (for timing the kernel on a live state). Any torchrl env."""
    specs = {key: env.full_action_spec[key] for key in env.full_action_spec.keys(True, True)}
    td = env.reset()

    def step(td):
        for key, spec in specs.items():
            td[key] = spec.rand()
        return env.step_and_maybe_reset(td)[1]

    # Warm-up: compilation, the recompiles of shape-generic kernels (the culled LIDAR's slab tests
    # recompile twice in their first ~20 steps) and the heap's growth to its working set: a 3-step
    # warm-up left them in the timed window (swap6 at 1024 envs, a process's first cell: 54 ms a
    # step vs ~15 in later rounds).
    t0, n, recent = time.perf_counter(), 0, []

    def settled() -> bool:
        last = recent[-WARMUP_QUIET:]
        return len(last) == WARMUP_QUIET and max(last) <= WARMUP_SPIKE * statistics.median(last)

    while True:
        early = n < 3 or (n < WARMUP_STEPS and time.perf_counter() - t0 < WARMUP_SECONDS)
        if not early and (settled() or time.perf_counter() - t0 > WARMUP_MAX_SECONDS):
            break
        tick = time.perf_counter()
        td = step(td)
        recent.append(time.perf_counter() - tick)
        n += 1
    warmup = time.perf_counter() - t0
    n, start, cpu = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - start < seconds or n < 5:
        td = step(td)
        n += 1
    elapsed = time.perf_counter() - start
    # CPU seconds of this process (all its threads): on a shared machine, steadier than wall time.
    cpu = time.process_time() - cpu
    rollout_rate, rollout_first = float("nan"), float("nan")
    if rollout_steps:
        # The first rollout pays what the step loop never did: a full reset, and the heap's growth
        # to hold a stacked trajectory (at 1024 envs ~0.5 GB for 50 steps; 3x a warm rollout's
        # time). It is reported apart; the rate is the median of the warm ones after it.
        start = time.perf_counter()
        env.rollout(rollout_steps, break_when_any_done=False)
        rollout_first = time.perf_counter() - start
        warm = []
        for _ in range(max(rollout_rounds, 1)):
            start = time.perf_counter()
            env.rollout(rollout_steps, break_when_any_done=False)
            warm.append(time.perf_counter() - start)
        rollout_rate = num_envs * rollout_steps / statistics.median(warm)
    return {
        "num_envs": num_envs,
        "env_steps_per_s": num_envs * n / elapsed,
        "rollout_env_steps_per_s": rollout_rate,
        "rollout_first_s": rollout_first,
        "step_ms": elapsed / n * 1e3,
        "cpu_ms": cpu / n * 1e3,
        "warmup_s": warmup,
        "timed_steps": n,
    }, td


def navrl_env(scenario: str, num_envs: int, compiled: bool, **overrides):
    """The benchmarked navrl env: ``scenario`` preset at tau = 1, seed 0, ``num_envs`` rows."""
    return navrl.make_env(scenario, num_envs=num_envs, seed=0, tau=1.0, compile=compiled, **overrides)


def time_env(
    scenario: str, num_envs: int, compiled: bool, seconds: float, rollout_steps: int = 0, **overrides
) -> dict:
    """Steps one navrl env with fresh random actions; returns env-steps/s (``step_and_maybe_reset``
    and, when ``rollout_steps``, ``env.rollout``), step latency (ms) and the step kernel's (ms)."""
    env = navrl_env(scenario, num_envs, compiled, **overrides)
    timed, td = time_steps(env, num_envs, seconds, rollout_steps)
    specs = {g: env.full_action_spec[g, "action"] for g in env.group_map}
    # The step kernel alone (physics, collisions, LIDAR, rewards), without torchrl or resets.
    args = (
        env._pose,
        env._half,
        env._goal,
        env._goal_dist,
        env._adv_dist,
        env._active,
        env._scans,
        env._tau_active,
        env.paradigm == 1,
        env._steps,
    )
    cmds = [td[g, "action"] for g in specs] + ([None] if len(specs) == 1 else [])
    noise = env._noise(num_envs) if env.n_adversaries else None
    m, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds / 3 or m < 5:
        env._advance(*args, *cmds, noise)
        m += 1
    kernel_ms = (time.perf_counter() - start) / m * 1e3
    return {
        "scenario": scenario,
        "mode": "compiled" if compiled else "eager",
        **timed,
        "kernel_ms": kernel_ms,
    }


def vmas_env(num_envs: int, n_agents: int = 6, rays: int = 360):
    """VMAS navigation with ``n_agents`` agents and ``rays`` LIDAR rays through torchrl's VmasEnv
    (episodes of 100 steps, as navrl's plumbing resets)."""
    from torchrl.envs.libs.vmas import VmasEnv

    return VmasEnv(
        "navigation",
        num_envs=num_envs,
        n_agents=n_agents,
        n_lidar_rays=rays,
        max_steps=100,
        continuous_actions=True,
        device="cpu",
        seed=0,
    )


def time_vmas(num_envs: int, seconds: float, rollout_steps: int, n_agents: int = 6, rays: int = 360) -> dict:
    """:func:`vmas_env` timed: the same figures as ``time_env``."""
    timed, _ = time_steps(vmas_env(num_envs, n_agents, rays), num_envs, seconds, rollout_steps)
    return {
        "scenario": f"vmas_navigation_{n_agents}x{rays}",
        "mode": "eager",
        **timed,
        "kernel_ms": float("nan"),
    }


def _over(r: dict, v: dict) -> dict:
    """Throughput ratios of one navrl cell ``r`` over one VMAS cell ``v`` (both of time_steps)."""
    return {
        "step_and_maybe_reset": r["env_steps_per_s"] / v["env_steps_per_s"],
        "rollout": r["rollout_env_steps_per_s"] / v["rollout_env_steps_per_s"],
    }


def vmas_ratios(rows: list[dict], vmas_rows: list[dict]) -> list[dict]:
    """navrl swap6 / VMAS throughput at each batch size both ran, per mode; prints and returns them."""
    out = []
    for v in vmas_rows:
        for r in rows:
            if r["scenario"] != "swap6" or r["num_envs"] != v["num_envs"]:
                continue
            ratio = {"num_envs": v["num_envs"], "navrl_mode": r["mode"], **_over(r, v)}
            out.append(ratio)
            print(
                f"swap6 ({r['mode']}) / VMAS navigation at {v['num_envs']} envs: "
                f"step_and_maybe_reset {ratio['step_and_maybe_reset']:.1f}x, rollout {ratio['rollout']:.1f}x"
            )
    return out


def paired_vmas(
    batches: list[int], modes: list[str], seconds: float, rollout_steps: int, rounds: int, overrides: dict
) -> list[dict]:
    """navrl swap6 / VMAS navigation ratios from ``rounds`` interleaved rounds at each batch size
    (per round: VMAS, then swap6 in each mode, every env built once), so that a host whose speed
    drifts during the run moves both sides of each ratio alike. Prints and returns each mode's
    per-round ratios and their median."""
    out = []
    for b in batches:
        envs = {mode: navrl_env(SCENARIOS["swap6"], b, mode == "compiled", **overrides) for mode in modes}
        vmas = vmas_env(b)
        per = {mode: [] for mode in modes}
        for _ in range(rounds):
            v, _ = time_steps(vmas, b, seconds, rollout_steps)
            for mode, env in envs.items():
                r, _ = time_steps(env, b, seconds, rollout_steps)
                per[mode].append(
                    {
                        "navrl_env_steps_per_s": r["env_steps_per_s"],
                        "vmas_env_steps_per_s": v["env_steps_per_s"],
                        **_over(r, v),
                    }
                )
        for mode, rs in per.items():
            row = {"num_envs": b, "navrl_mode": mode, "rounds": rs}
            for key in ("step_and_maybe_reset", "rollout"):
                row[key] = statistics.median(r[key] for r in rs)
            out.append(row)
            steps = ", ".join(f"{r['step_and_maybe_reset']:.1f}" for r in rs)
            print(
                f"swap6 ({mode}) / VMAS navigation at {b} envs, {rounds} interleaved rounds: "
                f"step_and_maybe_reset median {row['step_and_maybe_reset']:.1f}x ({steps}), "
                f"rollout median {row['rollout']:.1f}x",
                flush=True,
            )
    return out


def crowd_layout(n: int, spacing: float | None) -> dict:
    """Overrides of the circle for ``n`` robots: the preset (4 m radius, 20 m arena) when ``spacing``
    is None, else a radius with neighbours ``spacing`` m apart and an arena 4 m wider than it."""
    if spacing is None:
        return {}
    radius = max(n * spacing / (2 * math.pi), 1.0)
    return {"scenario.circle_radius": radius, "env.arena.size": max(20.0, 2 * radius + 4.0)}


def crowd_table(
    sizes: list[int],
    num_envs: int,
    modes: list[str],
    seconds: float,
    rounds: int,
    spacing: float | None = None,
    lidars: tuple[str, ...] = ("dense", "culled"),
    overrides: dict | None = None,
) -> list[dict]:
    """Circle crowds, dense vs culled LIDAR; prints the table and the step-time ratios, returns rows."""
    where = "4 m radius" if spacing is None else f"neighbours {spacing} m apart"
    print(f"\ncrowd: circle ({where}), {num_envs} envs; step ms = median over {rounds} interleaved rounds")
    header = f"{'robots':>6} {'mode':<9} {'lidar':<6} {'env-steps/s':>12} {'step ms':>9} {'cpu ms':>9}"
    header += f" {'kernel ms':>9}"
    print(header)
    print("-" * len(header))
    rows = []
    for mode in modes:
        for n in sizes:
            cells = {lidar: [] for lidar in lidars}
            for _ in range(rounds):  # interleaved: load spikes land on both paths
                for lidar in cells:
                    over = {
                        **(overrides or {}),
                        "n_navigators": n,
                        "env.lidar.cull": lidar == "culled",
                        **crowd_layout(n, spacing),
                    }
                    cells[lidar].append(time_env("circle", num_envs, mode == "compiled", seconds, **over))
            for lidar, runs in cells.items():
                runs.sort(key=lambda r: r["step_ms"])
                r = runs[len(runs) // 2] | {
                    "scenario": "circle",
                    "robots": n,
                    "lidar": lidar,
                    "spacing_m": spacing,
                }
                r["step_ms_all"] = [x["step_ms"] for x in runs]
                r["cpu_ms"] = sorted(x["cpu_ms"] for x in runs)[len(runs) // 2]
                rows.append(r)
                print(
                    f"{n:>6} {mode:<9} {lidar:<6} {r['env_steps_per_s']:>12,.0f} "
                    f"{r['step_ms']:>9.2f} {r['cpu_ms']:>9.2f} {r['kernel_ms']:>9.2f}",
                    flush=True,
                )
    for mode in modes:
        for what in ("step_ms", "cpu_ms"):
            t = {(r["robots"], r["lidar"]): r[what] for r in rows if r["mode"] == mode}
            lo, hi = min(sizes), max(sizes)
            ratios = [f"{lidar} {hi}/{lo} robots {t[hi, lidar] / t[lo, lidar]:.2f}" for lidar in lidars]
            if len(lidars) == 2:
                ratios += [f"dense/culled at {n} {t[n, 'dense'] / t[n, 'culled']:.2f}" for n in sizes]
            print(f"{mode} {what}: " + "; ".join(ratios))
    return rows


def main() -> None:
    """Runs the grid, prints a table and writes JSON."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--batches", type=int, nargs="+", default=[1, 64, 1024, 4096])
    parser.add_argument("--scenarios", nargs="+", default=list(SCENARIOS), choices=list(SCENARIOS))
    parser.add_argument("--modes", nargs="+", default=["eager", "compiled"], choices=["eager", "compiled"])
    parser.add_argument("--seconds", type=float, default=2.0, help="timed seconds per cell")
    parser.add_argument("--out", default="benchmarks/results/sim_throughput.json")
    parser.add_argument("--crowd", type=int, nargs="*", default=[6, 12, 24], help="robots on the circle")
    parser.add_argument("--crowd-envs", type=int, default=1024)
    parser.add_argument(
        "--crowd-spacing", type=float, default=None, help="m between circle neighbours (default: 4 m radius)"
    )
    parser.add_argument(
        "--crowd-lidars",
        nargs="+",
        default=["dense", "culled"],
        choices=["dense", "culled"],
        help="LIDAR paths of the crowd table (dense costs seconds a step in tight crowds)",
    )
    parser.add_argument(
        "--rounds", type=int, default=3, help="interleaved dense/culled rounds per crowd cell"
    )
    parser.add_argument("--crowd-only", action="store_true", help="skip the scenario grid")
    parser.add_argument(
        "--overrides",
        nargs="*",
        default=[],
        metavar="KEY=VALUE",
        help="env config keys for every navrl cell (env.lidar.cull_compiled_rays=false), YAML values",
    )
    parser.add_argument(
        "--rollout-steps", type=int, default=50, help="steps of the timed env.rollout a cell (0: skip it)"
    )
    parser.add_argument(
        "--vmas", action="store_true", help="also time VMAS navigation (6 agents, 360 rays) at --vmas-batches"
    )
    parser.add_argument(
        "--vmas-rounds",
        type=int,
        default=0,
        help="with --vmas: also N interleaved swap6/VMAS rounds at --vmas-batches (median ratio)",
    )
    parser.add_argument(
        "--vmas-batches",
        type=int,
        nargs="+",
        default=None,
        help="batch sizes of the VMAS cells (default: those of --batches up to 1024; VMAS takes ~0.6 s"
        " a step at 1024 envs)",
    )
    args = parser.parse_args()
    if args.vmas:
        try:
            import vmas  # noqa: F401
        except ImportError:
            parser.exit(2, "--vmas needs vmas: pip install -e '.[bench]'\n")
    if args.crowd_only:
        args.scenarios = []
    overrides = {}
    for item in args.overrides:
        key, sep, value = item.partition("=")
        if not sep:
            parser.exit(2, f"--overrides: {item!r} is not KEY=VALUE\n")
        overrides[key] = yaml.safe_load(value)
    if args.vmas_rounds and not args.vmas:
        parser.exit(2, "--vmas-rounds needs --vmas\n")
    rows = []
    print(f"machine: {describe_machine()}")
    header = f"{'scenario':<12} {'envs':>5} {'mode':<9} {'env-steps/s':>12} {'rollout/s':>10} {'step ms':>9}"
    header += f" {'kernel ms':>9}"
    print(header)
    print("-" * len(header))

    def show(name: str, r: dict) -> None:
        print(
            f"{name:<12} {r['num_envs']:>5} {r['mode']:<9} {r['env_steps_per_s']:>12,.0f} "
            f"{r['rollout_env_steps_per_s']:>10,.0f} {r['step_ms']:>9.2f} {r['kernel_ms']:>9.2f}",
            flush=True,
        )

    for name in args.scenarios:
        for b in args.batches:
            for mode in args.modes:
                r = time_env(
                    SCENARIOS[name], b, mode == "compiled", args.seconds, args.rollout_steps, **overrides
                )
                r["scenario"] = name
                rows.append(r)
                show(name, r)
    vmas_rows, ratios, paired = [], [], []
    if args.vmas:
        vmas_batches = args.vmas_batches or [b for b in args.batches if b <= 1024]
        for b in vmas_batches:
            vmas_rows.append(time_vmas(b, args.seconds, args.rollout_steps))
            show("vmas_nav6", vmas_rows[-1])
        ratios = vmas_ratios(rows, vmas_rows)
        if args.vmas_rounds > 0:
            paired = paired_vmas(
                vmas_batches, args.modes, args.seconds, args.rollout_steps, args.vmas_rounds, overrides
            )
    crowd = []
    if args.crowd:
        crowd = crowd_table(
            args.crowd,
            args.crowd_envs,
            args.modes,
            args.seconds,
            args.rounds,
            args.crowd_spacing,
            tuple(args.crowd_lidars),
            overrides,
        )
    meta = {
        "torch": torch.__version__,
        "threads": torch.get_num_threads(),
        "machine": platform.machine(),
        "processor": platform.processor(),
        "python": platform.python_version(),
        "navrl": navrl.__version__,
        "overrides": overrides,
        "machine_facts": machine_facts(),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        json.dumps(
            {
                "meta": meta,
                "results": rows,
                "crowd": crowd,
                "vmas": vmas_rows,
                "vmas_ratios": ratios,
                "vmas_paired": paired,
            },
            indent=2,
        )
    )
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
