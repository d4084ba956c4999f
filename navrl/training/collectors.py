"""Collector construction from the ``collector`` config group: local (in-process or multiprocess)
or distributed over torch.distributed (torchrl's ``DistributedCollector``, sync mode).

Every kind runs the same collection policy (``CurriculumTau`` + actors), so tau, a buffer of that
policy, reaches every worker through ``collector.update_policy_weights_()``:

- local, 1 worker: the collector holds the trainer's policy itself (or a copy on
  ``collector.device``, refreshed by ``update_policy_weights_``).
- local, N workers (``MultiSyncCollector``): shared-memory weights, buffers included.
- distributed: the default ``DistributedWeightSyncScheme`` builds its send/receive buffers with
  ``TensorDict.from_module(policy)``, which holds parameters *and* buffers, so the tau buffer is
  sent to every rank with the weights (tests/training/test_distributed.py checks both workers).

Distributed collection is synchronous (``sync=True``): the trainer sends "continue" to every
worker, waits for all of them and returns their batches stacked ``[workers, envs, time]``, so
PPO stays on-policy: the weights sent after an update are the ones that collect the next batch.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import importlib.util
import multiprocessing
import os
import signal
import threading

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.collectors import BaseCollector, Collector, MultiSyncCollector

from navrl.config.schema import GameConfig
from navrl.config.train_schema import TrainConfig, resolve_device
from navrl.game import NavigationGame

WORKER_SEED_STRIDE = 1000  # worker i's envs are seeded cfg.seed + WORKER_SEED_STRIDE * i (+ iteration)


class EnvFactory:
    """Picklable env constructor for collector workers (spawned processes)."""

    def __init__(self, game: GameConfig) -> None:
        self.game = game

    def __call__(self) -> NavigationGame:
        """A fresh env from the stored config. In a worker process, Ctrl-C is left to the trainer:
        a terminal's SIGINT reaches the whole process group, and a worker that died of it would
        leave the trainer waiting for its batch instead of checkpointing (navrl/training/signals.py)."""
        if (
            multiprocessing.parent_process() is not None
            and threading.current_thread() is threading.main_thread()
        ):
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        return NavigationGame(self.game)


def worker_games(cfg: TrainConfig, iteration: int = 0) -> list[GameConfig]:
    """One GameConfig per worker, each with its own seed (``cfg.seed + stride * i + iteration``)."""
    game = cfg.game()
    return [
        dataclasses.replace(game, seed=cfg.seed + WORKER_SEED_STRIDE * i + iteration)
        for i in range(cfg.collector.workers)
    ]


# Every single-process collector: the policy is navrl's own (no spec checks, no env transforms).
LOCAL_OPTIONS = {"trust_policy": True, "auto_register_policy_transforms": False}


def _common(cfg: TrainConfig, policy: TensorDictModuleBase, frames: int, iterations: int) -> dict:
    """Collector arguments of ``iterations`` batches of ``frames`` frames on ``collector.device``."""
    device = torch.device(resolve_device(cfg.collector.device))
    return {
        "policy": policy,
        "frames_per_batch": frames,
        "total_frames": iterations * frames,
        "device": device,
        "storing_device": device,
    }


def make_collector(
    cfg: TrainConfig, policy: TensorDictModuleBase, iterations: int, iteration: int = 0
) -> BaseCollector:
    """A collector yielding ``iterations`` batches of ``cfg.frames_per_iteration`` frames each,
    on ``collector.device``; ``iteration`` (where a resumed run starts) offsets the seeds."""
    common = _common(cfg, policy, cfg.frames_per_iteration, iterations)
    if cfg.collector.kind == "distributed":
        return _distributed(cfg, iteration, **common)
    local = common | LOCAL_OPTIONS
    if cfg.collector.workers == 1:
        collector = Collector(EnvFactory(cfg.game()), **local)
    else:
        collector = MultiSyncCollector([EnvFactory(g) for g in worker_games(cfg)], **local)
    collector.set_seed(cfg.seed + iteration)
    return collector


def make_scene_collector(
    cfg: TrainConfig, policy: TensorDictModuleBase, iterations: int, iteration: int = 0
) -> Collector | None:
    """The in-process collector of the navigator's self-play rows (``cfg.scene_rows``; None when
    off): ``iterations`` batches of ``envs x horizon`` steps, every robot driven by ``policy``. It
    runs in the trainer's process whatever ``collector.kind`` is (a few envs; its policy is the
    trainer's own navigator, so it needs no weight sync)."""
    game = cfg.scene_game()
    if game is None:
        return None
    frames = cfg.scene_rows.envs * cfg.scene_rows.horizon
    collector = Collector(EnvFactory(game), **_common(cfg, policy, frames, iterations), **LOCAL_OPTIONS)
    collector.set_seed(game.seed + iteration)
    return collector


def _distributed(cfg: TrainConfig, iteration: int, **common) -> BaseCollector:
    """torchrl's DistributedCollector in sync mode, one single-process collector per rank."""
    from torchrl.collectors.distributed import DistributedCollector  # optional machinery: lazy

    c = cfg.collector
    policy = common.pop("policy")
    source = None
    if any(t.device.type != "cpu" for t in TensorDict.from_module(policy).values(True, True)):
        # gloo sends CPU tensors only: workers get a CPU mirror of the policy, refreshed from the
        # trainer's (e.g. CUDA) policy at each update_policy_weights_().
        source, policy = policy, copy.deepcopy(policy).cpu()
    # Batches travel to the trainer as CPU tensors (gloo); the loop moves them to train_device.
    common["storing_device"] = torch.device("cpu")
    if c.launcher == "submitit" and importlib.util.find_spec("submitit") is None:
        raise ImportError(
            "collector.launcher=submitit needs the submitit package: pip install -e '.[cluster]'"
        )
    # Loopback only for workers on this machine (gloo otherwise picks the first interface).
    if c.launcher == "mp":
        os.environ.setdefault("GLOO_SOCKET_IFNAME", "lo")
    # DistributedCollector.set_seed is unusable in torchrl 0.15 (the worker parses the instruction
    # with bytes.split and the trainer expects the status b"updated"): seeds go into the factories.
    collector = (DistributedCollector if source is None else _mirrored_collector_class())(
        [EnvFactory(g) for g in worker_games(cfg, iteration)],
        collector_class=Collector,
        collector_kwargs=dict(LOCAL_OPTIONS),
        sync=True,
        launcher=c.launcher,
        backend=c.backend,
        tcp_port=c.tcp_port,
        slurm_kwargs={
            "slurm_partition": c.slurm.partition,
            "timeout_min": c.slurm.timeout_min,
            "slurm_cpus_per_task": c.slurm.cpus_per_task,
            "slurm_gpus_per_node": c.slurm.gpus_per_node,
            "slurm_mem": f"{c.slurm.mem_gb}G",
        },
        policy=policy,
        **common,
    )
    if source is not None:
        collector.source = source
    return collector


@functools.cache
def _mirrored_collector_class() -> type:
    """DistributedCollector sending a CPU mirror of the trainer's policy (gloo moves CPU tensors
    only); each weight update first copies the trainer's parameters and buffers into it."""
    from torchrl.collectors.distributed import DistributedCollector

    class MirroredDistributedCollector(DistributedCollector):
        source: TensorDictModuleBase

        def update_policy_weights_(self, *args, **kwargs):
            """Copies the trainer's weights (tau included) into the CPU mirror, then sends them."""
            TensorDict.from_module(self.policy).data.update_(TensorDict.from_module(self.source).data)
            return super().update_policy_weights_(*args, **kwargs)

    return MirroredDistributedCollector


def flatten_batch(data: TensorDictBase) -> TensorDictBase:
    """A collected batch ``[*workers, envs, time]`` as ``[rows, time]`` (dense, even when the
    distributed collector returns a lazy stack over workers)."""
    if data.ndim > 2:
        data = data.contiguous() if hasattr(data, "tensordicts") else data
        data = data.reshape(-1, data.shape[-1])
    return data
