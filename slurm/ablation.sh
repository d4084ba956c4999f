#!/usr/bin/env bash
# The ablation study end to end: every row of conf/ablation/ x seeds trained with
# experiment=ablation (Hydra multirun; the launcher runs the jobs in parallel), then
# `navrl-study ablation` evaluates all of them against the same adversaries (table + figure).
#
#   slurm/ablation.sh                                   # one SLURM job per run (hydra/launcher=slurm)
#   NAVRL_LAUNCHER=joblib NAVRL_JOBS=2 slurm/ablation.sh  # one machine, 2 runs at once
#   slurm/ablation.sh hydra.launcher.partition=gpu train_device=auto   # extra training overrides
#
# The launcher blocks until every job has ended (run it in tmux/screen on a login node, or as a
# small job). Environment: NAVRL_LAUNCHER (slurm|joblib|basic), NAVRL_JOBS (joblib), NAVRL_SEEDS
# (0,1,2), NAVRL_ROWS (glob(*): all rows), NAVRL_SWEEP_DIR, NAVRL_STUDY_ARGS (extra navrl-study
# overrides, e.g. "adversary_policy=navrl_sigmoid episodes=200"), NAVRL_DRY_RUN=1 (print the two
# commands only). SLURM resources: conf/hydra/launcher/slurm.yaml and its NAVRL_SLURM_* variables.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${NAVRL_PYTHON:-$( [ -x .venv/bin/python ] && echo .venv/bin/python || echo python )}
LAUNCHER=${NAVRL_LAUNCHER:-slurm}
SEEDS=${NAVRL_SEEDS:-0,1,2}
ROWS=${NAVRL_ROWS:-glob(*)}
SWEEP_DIR=${NAVRL_SWEEP_DIR:-multirun/ablation/$(date +%Y-%m-%d_%H-%M-%S)}
case "$LAUNCHER" in
  slurm) LAUNCH=(hydra/launcher=slurm) ;;
  joblib) LAUNCH=(hydra/launcher=joblib "hydra.launcher.n_jobs=${NAVRL_JOBS:-2}" threads=1) ;;
  basic) LAUNCH=() ;;
  *) echo "NAVRL_LAUNCHER=$LAUNCHER: expected slurm, joblib or basic" >&2; exit 2 ;;
esac
TRAIN=("$PY" -m navrl.cli.train -m experiment=ablation "seed=$SEEDS" "ablation=$ROWS" \
  ${LAUNCH[@]+"${LAUNCH[@]}"} "hydra.sweep.dir=$SWEEP_DIR" "$@")
# shellcheck disable=SC2206
STUDY=("$PY" -m navrl.cli.study ablation "sweep_dir=$SWEEP_DIR" "scenarios=[chasing,blocking,crossing]" \
  "hydra.run.dir=$SWEEP_DIR/study" ${NAVRL_STUDY_ARGS:-})
if [ "${NAVRL_DRY_RUN:-0}" = 1 ]; then
  printf '%q ' "${TRAIN[@]}"; echo
  printf '%q ' "${STUDY[@]}"; echo
  exit 0
fi
"${TRAIN[@]}"
"${STUDY[@]}"
