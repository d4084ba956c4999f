"""Bad input never crashes: fuzzed scenario YAML, config overrides and LaserScan messages.

Three surfaces, each fed ``--n`` seeded random inputs (mutations of valid ones):

* ``scenario``: scenario YAML files (wrong keys and types, NaN/inf, negative and huge values,
  overlapping agents, obstacles on the starts, empty lists, broken YAML) through ``load_scenario``,
  ``check_placement`` and, when those accept it, a real env reset with the placement.
* ``override``: Hydra overrides of ``conf/eval.yaml`` / ``conf/train.yaml`` with bad values through
  ``navrl.config.load`` and the typed ``to_eval_config`` / ``to_train_config``.
* ``scan``: LaserScan / Odometry / goal messages (wrong length, NaN, +-inf, negative, empty, huge,
  mismatched or zero ``angle_increment``, bad stamps, non-numbers) through the ROS node's
  ``CommandBridge`` and ``ScanController``.

An input ends as ``error`` (a ConfigError / LayoutError / ValueError naming what is wrong, raised at
the boundary), ``stop`` (the robot is sent (0, 0)), ``ok`` (accepted: valid, or a command within the
robot's limits) or ``crash`` (any other exception, an exception out of a ROS callback, an error that
does not name the key, NaN in a command or the env state). A soak then runs ``--soak`` valid scans
through the controller and records the RSS growth and the p50/p99 latency of a control step.

    python benchmarks/fuzz_inputs.py                        # 10k per surface, table + JSON
    python benchmarks/fuzz_inputs.py --n 500 --surfaces scan --no-save
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import random
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Callable, Iterator
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import torch
import yaml

RESULTS = Path(__file__).resolve().parent / "results" / "fuzz_inputs.json"
OUTCOMES = ("error", "stop", "ok", "crash")

# Values that break a config key's type or range; some are valid somewhere (they must pass there).
JUNK: list[Any] = [
    math.nan,
    math.inf,
    -math.inf,
    -1,
    -1.0,
    0,
    0.0,
    1e-300,
    1e30,
    -1e30,
    10**40,
    2**63,
    "",
    "abc",
    "???",
    None,
    True,
    False,
    [],
    {},
    [math.nan],
    [1],
    [1, 2, 3],
    [[1, 2]],
    {"a": 1},
    "1e999",
    0.5,
    3,
]
YAML_BREAKERS = ["\t", ": :", "[", "]]", "{", "- -", "!!python/object:os.system", "\x00", "&a *b", "'"]


def rss_bytes() -> int:
    """Resident set size of this process (bytes), from psutil if installed, else /proc."""
    try:
        import psutil

        return int(psutil.Process().memory_info().rss)
    except ImportError:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    return 0


def _tally(outcomes: Counter, crashes: list[str], label: str, run: Callable[[], str]) -> None:
    """Runs one input, counts its outcome, keeps the first crashes' descriptions."""
    try:
        outcome = run()
    except Exception as err:  # anything not classified by `run` is a crash
        outcome = "crash"
        if len(crashes) < 20:
            crashes.append(f"{label}: {type(err).__name__}: {err}\n{traceback.format_exc(limit=3)}")
    if outcome.startswith("crash"):
        if len(crashes) < 20 and outcome != "crash":
            crashes.append(f"{label}: {outcome}")
        outcome = "crash"
    outcomes[outcome] += 1


# ------------------------------------------------------------------------------------------ scenarios


def base_scenarios() -> list[dict[str, Any]]:
    """The shipped scenario presets and explicit placements, as plain dicts (the mutation seeds)."""
    from navrl.config import CONF_DIR

    out = []
    for path in sorted((CONF_DIR / "scenario").rglob("*.yaml")):
        raw = yaml.safe_load(path.read_text())
        raw.pop("defaults", None)
        out.append(raw)
    out.append(
        {
            "name": "two",
            "layout": "explicit",
            "starts": [[-2.0, 0.0, 0.0], [2.0, 0.5, 3.1416]],
            "goals": [[2.0, 0.0], [-2.0, 0.5]],
            "controllers": ["test", "straight"],
        }
    )
    return out


def _mutate_value(rng: random.Random, value: Any) -> Any:
    if isinstance(value, list) and value and rng.random() < 0.5:
        value = list(value)
        i = rng.randrange(len(value))
        value[i] = _mutate_value(rng, value[i])
        return value
    return rng.choice(JUNK)


def mutate_scenario(rng: random.Random, base: dict[str, Any]) -> dict[str, Any]:
    """1-3 mutations: a key dropped, added or given junk; agents stacked; goals moved out."""
    raw = json.loads(json.dumps(base))
    for _ in range(rng.randint(1, 3)):
        kind = rng.random()
        keys = list(raw)
        if kind < 0.1 and keys:
            raw.pop(rng.choice(keys))
        elif kind < 0.2:
            raw[rng.choice(["nope", "Layout", "n_adversary", "starts", "half_sizes", "paradigm"])] = (
                rng.choice(JUNK)
            )
        elif kind < 0.35 and isinstance(raw.get("starts"), list) and len(raw["starts"]) > 1:
            j = rng.randrange(1, len(raw["starts"]))
            shift = rng.choice([0.0, 0.05, 0.2, 0.5])
            s0 = raw["starts"][0]
            if isinstance(s0, list) and len(s0) == 3:
                raw["starts"][j] = [s0[0] + shift, s0[1], s0[2]]  # agents on top of each other
        elif kind < 0.45 and isinstance(raw.get("goals"), list) and raw["goals"]:
            raw["goals"][0] = [rng.choice([10.0, -25.0, 1e30, 9.99]), 0.0]
        elif kind < 0.55:
            raw[
                rng.choice(["n_adversaries", "n_navigators", "circle_radius", "min_spacing", "wall_margin"])
            ] = rng.choice([0, 1, 2, 7, 50, 10**6, 10**12, -3, 0.5, 1e9])
        elif keys:
            key = rng.choice(keys)
            raw[key] = _mutate_value(rng, raw[key])
    return raw


def _obstacles(rng: random.Random) -> list[dict[str, float]]:
    """Random env obstacles, often on top of a scenario's starts (x, y near the origin)."""
    return [
        {
            "x": rng.uniform(-4, 4),
            "y": rng.uniform(-4, 4),
            "half_x": rng.uniform(0.05, 2.0),
            "half_y": rng.uniform(0.05, 2.0),
            "angle": rng.uniform(-3, 3),
        }
        for _ in range(rng.randint(1, 3))
    ]


def scenario_inputs(n: int, seed: int) -> Iterator[tuple[str, str, list[dict[str, float]]]]:
    """``n`` (label, YAML text, env obstacles) triples."""
    rng = random.Random(seed)
    bases = base_scenarios()
    for i in range(n):
        raw = mutate_scenario(rng, rng.choice(bases))
        try:
            text = yaml.safe_dump(raw, allow_unicode=True)
        except yaml.YAMLError:
            text = str(raw)
        if rng.random() < 0.08:  # broken YAML: truncated, or with a breaker spliced in
            cut = rng.randrange(len(text) + 1)
            text = text[:cut] + (rng.choice(YAML_BREAKERS) if rng.random() < 0.7 else "")
        obstacles = _obstacles(rng) if rng.random() < 0.3 else []
        yield f"scenario#{i}", text, obstacles


def run_scenarios(n: int, seed: int, env_every: int = 1) -> dict[str, Any]:
    """Fuzzes scenario files; every ``env_every``-th accepted one is also placed in a real env."""
    from navrl.config import load
    from navrl.config.schema import BoxObstacle, ConfigError
    from navrl.evaluation import load_scenario, to_eval_config
    from navrl.evaluation.runner import cell_game_config
    from navrl.evaluation.scenarios import check_placement
    from navrl.game import NavigationGame
    from navrl.sim.layouts import LayoutError

    base = to_eval_config(
        load("eval.yaml", ["controllers=[straight]", "episodes=2", "adversary_policy=still"])
    )
    outcomes, crashes = Counter(), []
    accepted = 0
    with tempfile.TemporaryDirectory() as tmp:
        for label, text, obstacles in scenario_inputs(n, seed):
            path = Path(tmp) / "fuzzed.yaml"
            path.write_text(text)
            cfg = base
            if obstacles:
                arena = replace(base.env.arena, obstacles=[BoxObstacle(**o) for o in obstacles])
                cfg = replace(base, env=replace(base.env, arena=arena))

            def one(path=path, cfg=cfg) -> str:
                nonlocal accepted
                try:
                    sc = load_scenario(str(path))
                    check_placement(sc, cfg.env, cfg.tau)
                    game = cell_game_config(sc, cfg)
                    accepted += 1
                    if accepted % env_every:
                        return "ok"
                    env = NavigationGame(game)
                    state = env.reset(sc.reset_td(game.num_envs))["state"]
                except (ConfigError, LayoutError) as err:
                    return "error" if str(err) else "crash: empty error message"
                if not all(bool(torch.isfinite(v).all()) for v in state.values() if v.is_floating_point()):
                    return "crash: non-finite env state"
                return "ok"

            _tally(outcomes, crashes, label, one)
    return {"tried": n, **{o: outcomes[o] for o in OUTCOMES}, "crash_examples": crashes}


# ------------------------------------------------------------------------------------------ overrides


def _leaf_keys(node: Any, prefix: str = "") -> list[str]:
    from omegaconf import DictConfig

    out = []
    for key in node:
        value = node._get_node(key)
        path = f"{prefix}{key}"
        if isinstance(value, DictConfig):
            out += _leaf_keys(value, path + ".")
        else:
            out.append(path)
    return out


def _override_value(rng: random.Random) -> str:
    value = rng.choice(JUNK)
    if isinstance(value, float) and not math.isfinite(value):
        return {"nan": "nan", "inf": "inf", "-inf": "-inf"}[str(value)]
    if value is None:
        return "null"
    if isinstance(value, str):
        return (
            rng.choice([value, "'" + value + "'", "${oops}", "[a,", "{x:", "1e400", "0x10"])
            if value
            else "''"
        )
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("\n...").strip()


def override_inputs(n: int, seed: int) -> Iterator[tuple[str, str, list[str]]]:
    """``n`` (label, config file, overrides) triples: 1-3 keys of eval.yaml or train.yaml set badly."""
    from omegaconf import OmegaConf

    from navrl.config import load

    keys = {}
    for file in ("eval.yaml", "train.yaml"):
        cfg = load(file)
        keys[file] = [k for k in _leaf_keys(OmegaConf.masked_copy(cfg, [k for k in cfg if k != "hydra"]))]
    rng = random.Random(seed)
    for i in range(n):
        file = rng.choice(list(keys))
        overrides = []
        for _ in range(rng.randint(1, 3)):
            kind = rng.random()
            key = rng.choice(keys[file])
            if kind < 0.05:
                overrides.append(f"+{key}_typo={_override_value(rng)}")
            elif kind < 0.1:
                overrides.append(f"~{key}")
            else:
                overrides.append(f"{key}={_override_value(rng)}")
        yield f"override#{i}", file, overrides


def compose_fast(file: str, overrides: list[str], cache: dict[str, Any]) -> Any:
    """``navrl.config.load(file, overrides)`` for value overrides, without recomposing the file:
    Hydra's own override parser and the step of its config loader that applies them."""
    import copy

    from hydra._internal.config_loader_impl import ConfigLoaderImpl
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from omegaconf import open_dict

    from navrl.config import load

    if file not in cache:
        cache[file] = load(file)
    cfg = copy.deepcopy(cache[file])
    with open_dict(cfg):
        cfg.pop("hydra", None)
    ConfigLoaderImpl._apply_overrides_to_config(OverridesParser.create().parse_overrides(overrides), cfg)
    return cfg


def run_overrides(n: int, seed: int, compose: str = "fast") -> dict[str, Any]:
    """Fuzzes overrides through the config layer the CLIs use (parse, merge, validate);
    ``compose="hydra"`` recomposes every input with ``navrl.config.load`` (slower, same result)."""
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from navrl.config import load, to_train_config
    from navrl.config.schema import ConfigError
    from navrl.evaluation import to_eval_config

    typed = {"eval.yaml": to_eval_config, "train.yaml": to_train_config}
    outcomes, crashes = Counter(), []
    cache: dict[str, Any] = {}
    for label, file, overrides in override_inputs(n, seed):

        def one(file=file, overrides=overrides) -> str:
            try:
                cfg = compose_fast(file, overrides, cache) if compose == "fast" else load(file, overrides)
            except (HydraException, OmegaConfBaseException, ValueError):
                return "error"  # Hydra rejects it at start-up with its one-paragraph message
            try:
                typed[file](cfg)
            except ConfigError as err:
                # The message must name (the leaf of) one of the keys set.
                named = any(
                    o.lstrip("+~").split("=")[0].split(".")[-1].removesuffix("_typo") in str(err)
                    for o in overrides
                )
                return "error" if named or "invalid config" in str(err) else f"crash: unnamed key: {err}"
            return "ok"

        _tally(outcomes, crashes, f"{label} {file} {overrides}", one)
    return {"tried": n, **{o: outcomes[o] for o in OUTCOMES}, "crash_examples": crashes}


# ------------------------------------------------------------------------------------------ scans


def _header(stamp: Any) -> SimpleNamespace:
    if isinstance(stamp, int | float) and math.isfinite(stamp) and abs(stamp) < 2**62:
        sec = math.floor(stamp)
        return SimpleNamespace(
            stamp=SimpleNamespace(sec=sec, nanosec=round((stamp - sec) * 1e9)), frame_id="scan"
        )
    return SimpleNamespace(stamp=SimpleNamespace(sec=stamp, nanosec=0), frame_id="scan")


def lds_ranges(rng: np.random.Generator, n: int = 360) -> np.ndarray:
    """An LDS-01-like scan [n] m: ranges in [0.12, 5], some 0 (no echo) and inf."""
    r = rng.uniform(0.12, 5.0, n).astype(np.float32)
    r[rng.random(n) < 0.1] = 0.0
    r[rng.random(n) < 0.05] = np.inf
    return r


def scan_inputs(n: int, seed: int) -> Iterator[tuple[str, SimpleNamespace, SimpleNamespace | None]]:
    """``n`` (kind, LaserScan-like message, bad Odometry-like message or None) triples."""
    rng = np.random.default_rng(seed)
    kinds = [
        "valid",
        "length",
        "nan",
        "all_nan",
        "inf",
        "neg_inf",
        "negative",
        "zeros",
        "empty",
        "huge",
        "long",
        "increment",
        "zero_increment",
        "bad_increment",
        "angle_min",
        "stamp",
        "not_numbers",
        "two_d",
        "odometry",
    ]
    for _ in range(n):
        kind = kinds[rng.integers(len(kinds))]
        beams = 360
        ranges: Any = lds_ranges(rng, beams)
        angle_min, inc, stamp = -math.pi, 2 * math.pi / beams, float(rng.uniform(0, 100))
        odom = None
        if kind == "length":
            beams = int(rng.choice([1, 2, 7, 359, 361, 720, 1081, 4000]))
            ranges = lds_ranges(rng, beams)
        elif kind in ("nan", "inf", "neg_inf", "negative", "huge"):
            value = {"nan": np.nan, "inf": np.inf, "neg_inf": -np.inf}.get(kind)
            if kind == "negative":
                value = -float(rng.uniform(0, 1e3))
            if kind == "huge":
                value = float(rng.choice([1e30, 3.5e38, 1e300, 2**64]))
            ranges = np.asarray(ranges, dtype=np.float64)
            ranges[rng.random(beams) < rng.uniform(0.01, 1.0)] = value
        elif kind == "all_nan":
            ranges = np.full(beams, np.nan)
        elif kind == "zeros":
            ranges = np.zeros(beams)
        elif kind == "empty":
            ranges = rng.choice([[], np.zeros(0)])
        elif kind == "long":
            beams = int(rng.choice([10_000, 100_000]))
            ranges = lds_ranges(rng, beams)
        elif kind == "increment":
            inc = float(rng.choice([-1, 1]) * rng.uniform(1e-4, 1.0))  # any field of view, any direction
        elif kind == "zero_increment":
            inc = 0.0
        elif kind == "bad_increment":
            inc = float(rng.choice([np.nan, np.inf, -np.inf, 1e300]))
        elif kind == "angle_min":
            angle_min = float(rng.choice([np.nan, np.inf, 1e20, -7.0, 100.0]))
        elif kind == "stamp":
            stamp = float(rng.choice([np.nan, np.inf, -np.inf, -5.0, 0.0, 1e12]))
        elif kind == "not_numbers":
            ranges = [None, "abc", [["a"]], [None, 1.0], [1.0, "x"], 5.0, {"a": 1}][int(rng.integers(7))]
        elif kind == "two_d":
            ranges = np.asarray(ranges).reshape(rng.choice([2, 3, 4]), -1)
        elif kind == "odometry":
            v = float(rng.choice([np.nan, np.inf, -np.inf, 1e300]))
            point = SimpleNamespace(x=v if rng.random() < 0.5 else 0.0, y=v, z=0.0)
            quat = SimpleNamespace(x=0.0, y=0.0, z=v if rng.random() < 0.5 else 0.0, w=1.0)
            twist = SimpleNamespace(linear=SimpleNamespace(x=v), angular=SimpleNamespace(z=0.0))
            odom = SimpleNamespace(
                pose=SimpleNamespace(pose=SimpleNamespace(position=point, orientation=quat)),
                twist=SimpleNamespace(twist=twist),
                header=SimpleNamespace(frame_id="odom"),
            )
        msg = SimpleNamespace(ranges=ranges, angle_min=angle_min, angle_increment=inc, header=_header(stamp))
        yield kind, msg, odom


def _odom_msg(x: float, y: float, yaw: float, v: float) -> SimpleNamespace:
    point = SimpleNamespace(x=x, y=y, z=0.0)
    quat = SimpleNamespace(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    twist = SimpleNamespace(linear=SimpleNamespace(x=v), angular=SimpleNamespace(z=0.0))
    return SimpleNamespace(
        pose=SimpleNamespace(pose=SimpleNamespace(position=point, orientation=quat)),
        twist=SimpleNamespace(twist=twist),
        header=SimpleNamespace(frame_id="odom"),
    )


GOOD_ODOM = _odom_msg(0.5, -0.2, 0.3, 0.1)
GOAL = SimpleNamespace(
    pose=SimpleNamespace(position=SimpleNamespace(x=4.0, y=2.0)), header=SimpleNamespace(frame_id="odom")
)


def make_controller():
    """A ScanController around a randomly initialised Fig. 2 navigator (weights do not matter here)."""
    import navrl
    from navrl.config.deploy_schema import DeployConfig
    from navrl.deploy.controller import ScanController
    from navrl.deploy.export import meta_from_game
    from navrl.deploy.policy import DeterministicNavigator
    from navrl.deploy.runtime import TorchRunner
    from navrl.models.builders import make_navigator_actor

    torch.manual_seed(0)
    env = navrl.make_env("crossing", num_envs=1, compile=False)
    actor = make_navigator_actor(env.full_observation_spec, env.full_action_spec)
    meta = meta_from_game(env.cfg, "random Fig. 2 navigator")
    return ScanController(TorchRunner(DeterministicNavigator.from_actor(actor)), meta, DeployConfig())


def run_scans(n: int, seed: int, controller=None) -> dict[str, Any]:
    """Fuzzes the robot side: each message through the bridge (ROS callbacks) and the controller."""
    from navrl.deploy.ros_node import CommandBridge

    ctl = controller if controller is not None else make_controller()
    limit = (ctl.cfg.v_max, ctl.cfg.omega_max)
    outcomes, crashes, kinds = Counter(), [], Counter()
    now = 0.0
    for i, (kind, msg, odom) in enumerate(scan_inputs(n, seed)):
        kinds[kind] += 1
        now += 0.02

        def one(msg=msg, odom=odom, now=now) -> str:
            bridge = CommandBridge(ctl)
            ctl.reset()
            # The boundary: the controller raises ValueError on a malformed scan, or accepts it.
            try:
                ctl.observe_scan(msg.ranges, msg.angle_min, msg.angle_increment, float(msg.header.stamp.sec))
                boundary = "ok"
            except ValueError as err:
                boundary = "error" if str(err) else "crash: empty error message"
            ctl.reset()
            # The robot: ROS callbacks never raise; the tick gives a finite command within limits.
            bridge.on_odom(odom if odom is not None else GOOD_ODOM, now)
            bridge.on_goal(GOAL)
            bridge.on_scan(msg, now)
            v, w = bridge.tick(now)
            if not (math.isfinite(v) and math.isfinite(w)):
                return f"crash: non-finite command ({v}, {w})"
            if abs(v) > limit[0] + 1e-9 or abs(w) > limit[1] + 1e-9:
                return f"crash: command ({v}, {w}) beyond the robot's limits"
            if boundary != "ok":
                return boundary if (v, w) == (0.0, 0.0) else "crash: moved after a rejected scan"
            return "stop" if (v, w) == (0.0, 0.0) else "ok"

        _tally(outcomes, crashes, f"scan#{i} {kind}", one)
    return {"tried": n, **{o: outcomes[o] for o in OUTCOMES}, "kinds": dict(kinds), "crash_examples": crashes}


def soak(steps: int, seed: int, controller=None, warmup: int = 200) -> dict[str, Any]:
    """``steps`` valid scans through ScanController.step: RSS growth and step latency."""
    from navrl.deploy.controller import Odometry2D

    ctl = controller if controller is not None else make_controller()
    rng = np.random.default_rng(seed)
    odom, goal = Odometry2D(0.5, -0.2, 0.3, 0.1, 0.0), (4.0, 2.0)
    inc = 2 * math.pi / 360
    for i in range(warmup):  # allocator pools and caches fill up before the first reading
        ctl.step(lds_ranges(rng), -math.pi, inc, 0.2 * i, odom, goal)
    gc.collect()
    start = rss_bytes()
    times = np.empty(steps)
    for i in range(steps):
        scan = lds_ranges(rng)
        t0 = time.perf_counter()
        ctl.step(scan, -math.pi, inc, 0.2 * (warmup + i), odom, goal)
        times[i] = time.perf_counter() - t0
    gc.collect()
    end = rss_bytes()
    ms = times * 1e3
    return {
        "steps": steps,
        "rss_start_mb": start / 2**20,
        "rss_end_mb": end / 2**20,
        "rss_growth_mb": (end - start) / 2**20,
        "p50_ms": float(np.percentile(ms, 50)),
        "p99_ms": float(np.percentile(ms, 99)),
        "max_ms": float(ms.max()),
    }


SURFACES = {"scenario": run_scenarios, "override": run_overrides, "scan": run_scans}


def main() -> None:
    """Runs the surfaces and the soak, prints the table; writes the JSON unless --no-save."""
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--n", type=int, default=10_000, help="inputs per surface")
    parser.add_argument("--soak", type=int, default=10_000, help="valid scans through the controller")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--surfaces", nargs="+", default=list(SURFACES), choices=list(SURFACES))
    parser.add_argument("--no-save", action="store_true")
    args = parser.parse_args()
    torch.set_num_threads(1)
    results, wall = {}, {}
    for name in args.surfaces:
        t0 = time.perf_counter()
        results[name] = SURFACES[name](args.n, args.seed)
        wall[name] = time.perf_counter() - t0
    soaked = soak(args.soak, args.seed) if args.soak else None
    print(f"{'surface':<10} {'tried':>7} {'error':>7} {'stop':>7} {'ok':>7} {'crash':>7} {'wall s':>8}")
    for name, r in results.items():
        print(
            f"{name:<10} {r['tried']:>7} {r['error']:>7} {r['stop']:>7} {r['ok']:>7} {r['crash']:>7}"
            f" {wall[name]:>8.1f}"
        )
        for example in r["crash_examples"][:5]:
            print("  crash:", example.splitlines()[0][:300])
    if soaked:
        print(
            f"soak: {soaked['steps']} scans, RSS {soaked['rss_start_mb']:.1f} ->"
            f" {soaked['rss_end_mb']:.1f} MB ({soaked['rss_growth_mb']:+.2f} MB), step p50"
            f" {soaked['p50_ms']:.3f} ms, p99 {soaked['p99_ms']:.3f} ms"
        )
    if not args.no_save:
        RESULTS.parent.mkdir(parents=True, exist_ok=True)
        record = {
            "benchmark": "fuzz_inputs",
            "machine": {
                "platform": platform.platform(),
                "python": platform.python_version(),
                "torch": torch.__version__,
                "load_average_1min": os.getloadavg()[0],
            },
            "seed": args.seed,
            "surfaces": {k: v | {"wall_s": wall[k]} for k, v in results.items()},
            "soak": soaked,
        }
        RESULTS.write_text(json.dumps(record, indent=2, default=str) + "\n")
        print(f"wrote {RESULTS}")


if __name__ == "__main__":
    main()
