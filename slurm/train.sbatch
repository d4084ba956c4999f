#!/bin/bash
# One large navrl training run on SLURM with distributed collection (collector=distributed):
# the trainer (rank 0, on the GPU if there is one) and NAVRL_WORKERS collector ranks share this
# allocation (collector.launcher=mp). For workers on other nodes, pass collector.launcher=submitit
# (each worker becomes its own SLURM job, sized by collector.slurm.*).
#
#   sbatch slurm/train.sbatch                                  # experiment=paper, defaults below
#   sbatch --partition=gpu slurm/train.sbatch iterations=600 collector.envs_per_worker=128
#   NAVRL_EXPERIMENT=tuned sbatch slurm/train.sbatch
#   NAVRL_IMAGE=navrl:cpu sbatch slurm/train.sbatch            # in the image (podman run)
#   NAVRL_IMAGE=navrl.sif NAVRL_ENGINE=apptainer sbatch slurm/train.sbatch   # Apptainer
#
# Before training it records into the run dir: the git commit (git_commit.txt, plus git_status.txt
# and git_diff.patch for uncommitted changes) and the resolved config (resolved_config.yaml); a
# requeued start adds its own (git_commit.restart1.txt, ...). NAVRL_DRY_RUN=1 writes only those
# records and prints the training command.
#
# Preemption and time limits: SLURM sends USR1 to this script 5 minutes before the time limit
# (--signal=B:USR1@300; `scancel --batch --signal=USR1 JOB` does the same by hand). The script
# passes SIGTERM to navrl-train, which finishes its iteration and writes checkpoints/last.pt, then
# requeues the job (--requeue); the requeued job (same id, same run dir) resumes from last.pt and
# trains to the same iteration and frame counts as an uninterrupted run. A plain SIGTERM (scancel,
# preemption with PreemptMode=REQUEUE) also ends in a checkpoint; the scheduler decides the rest.
#
# In a container (NAVRL_IMAGE): NAVRL_ENGINE=podman (default) or docker runs the image's
# navrl-train with the run dir mounted at the same path, as the submitting user; apptainer (or
# singularity) runs a .sif built from it (`apptainer build navrl.sif docker-daemon://navrl:cpu`, or
# from `podman save -o navrl.tar navrl:cpu` with docker-archive://navrl.tar).
#SBATCH --job-name=navrl-train
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=32
#SBATCH --gpus-per-node=1
#SBATCH --mem=64G
#SBATCH --time=24:00:00
#SBATCH --output=slurm-%x-%j.out
#SBATCH --open-mode=append
#SBATCH --requeue
#SBATCH --signal=B:USR1@300
set -euo pipefail

cd "${SLURM_SUBMIT_DIR:-$PWD}"
PY=${NAVRL_PYTHON:-.venv/bin/python}
EXPERIMENT=${NAVRL_EXPERIMENT:-paper}
COLLECTOR=${NAVRL_COLLECTOR:-distributed}
JOB=${SLURM_JOB_ID:-local-$(date +%Y%m%d-%H%M%S)}
RUN_DIR=${NAVRL_RUN_DIR:-outputs/$EXPERIMENT-cluster/$JOB}
CPUS=${SLURM_CPUS_PER_TASK:-$(nproc)}
# One rank per core, leaving two for the trainer.
WORKERS=${NAVRL_WORKERS:-$((CPUS > 3 ? CPUS - 2 : 1))}
# A port per job, so that jobs sharing a node do not collide (the store takes PORT + 1).
PORT=${NAVRL_TCP_PORT:-$((20000 + ${SLURM_JOB_ID:-$$} % 20000 * 2))}

mkdir -p "$RUN_DIR"
RUN_DIR=$(cd "$RUN_DIR" && pwd)  # absolute: the same path inside a container
ARGS=(
  "experiment=$EXPERIMENT"
  "collector=$COLLECTOR"
  "collector.workers=$WORKERS"
  "collector.tcp_port=$PORT"
  "train_device=auto"
  "threads=2"
  "hydra.run.dir=$RUN_DIR"
  "$@"
)

# A requeued job (preempted, or USR1 before its time limit) continues from its last checkpoint.
if [[ -f $RUN_DIR/checkpoints/last.pt ]]; then
  ARGS+=("resume=$RUN_DIR/checkpoints/last.pt")
fi

if [[ -n ${NAVRL_IMAGE:-} ]]; then
  ENGINE=${NAVRL_ENGINE:-podman}
  case "$ENGINE" in
    podman | docker)
      # The image's entrypoint (tini, navrl-train) passes SIGTERM on; files stay the submitter's.
      TRAIN=("$ENGINE" run --rm --user "$(id -u):$(id -g)" -e OMP_NUM_THREADS=1 -e HOME=/tmp
        -v "$RUN_DIR:$RUN_DIR" -w "$RUN_DIR" "$NAVRL_IMAGE") ;;
    apptainer | singularity)
      TRAIN=("$ENGINE" run --bind "$RUN_DIR" --pwd "$RUN_DIR" "$NAVRL_IMAGE") ;;
    *) echo "NAVRL_ENGINE=$ENGINE: expected podman, docker, apptainer or singularity" >&2; exit 2 ;;
  esac
else
  TRAIN=("$PY" -m navrl.cli.train)
fi

# A requeued start runs the checkout as it is then: its records go beside the first start's.
REC=""
((${SLURM_RESTART_COUNT:-0} > 0)) && REC=".restart$SLURM_RESTART_COUNT"
git rev-parse HEAD >"$RUN_DIR/git_commit$REC.txt"
git status --porcelain >"$RUN_DIR/git_status$REC.txt"
git diff HEAD >"$RUN_DIR/git_diff$REC.patch"
"${TRAIN[@]}" "${ARGS[@]}" --cfg job --resolve >"$RUN_DIR/resolved_config$REC.yaml"
echo "navrl: commit $(cat "$RUN_DIR/git_commit$REC.txt"), run dir $RUN_DIR, $WORKERS collector ranks," \
  "restart ${SLURM_RESTART_COUNT:-0}"

export OMP_NUM_THREADS=${OMP_NUM_THREADS:-1}
if [[ "${NAVRL_DRY_RUN:-0}" == 1 ]]; then
  echo "${TRAIN[*]} ${ARGS[*]}"
  exit 0
fi

REQUEUE=0
# TERM to the training itself: srun would take its own TERM as a cancel and kill the step.
# `scancel --signal` without --batch/--full reaches the job's steps only, not this script.
stop_training() {
  if [[ -n ${SLURM_JOB_ID:-} ]]; then scancel --signal=TERM "$SLURM_JOB_ID"; else kill -TERM "$CHILD"; fi 2>/dev/null || true
}
on_usr1() { REQUEUE=1; echo "navrl: USR1, checkpointing before requeue"; stop_training; }
# scancel and preemption send TERM to the job's steps themselves: only wait for them here.
on_term() { echo "navrl: TERM, waiting for the checkpoint"; }
trap on_usr1 USR1
trap on_term TERM
# srun inside an allocation (accounting, signals); plain run when tried outside SLURM. In the
# background so that the traps run while it trains (bash defers traps during a foreground child).
${SLURM_JOB_ID:+srun --ntasks=1} "${TRAIN[@]}" "${ARGS[@]}" &
CHILD=$!
status=0
while :; do
  wait "$CHILD" && status=0 || status=$?
  # wait returns early (status > 128) when a trap ran; the child may still be training.
  kill -0 "$CHILD" 2>/dev/null || break
done
if ((REQUEUE)) && [[ -n ${SLURM_JOB_ID:-} ]]; then
  trap - TERM USR1
  echo "navrl: requeueing job $SLURM_JOB_ID (exit $status)"
  scontrol requeue "$SLURM_JOB_ID"
fi
exit "$status"
