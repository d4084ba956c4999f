# @package _global_
# The distillation stage (sessions 31-33, docs/results.md "Why the distilled student keeps only
# part of its specialists"): robust_long's rows, its adversaries from navrl_robust_long, for 60 iterations
# at tau 1, in which the protagonist's actor learns only by aggregated DAgger. The rows against
# each scripted strategy are labelled by that strategy's specialist (a fine-tune of
# navrl_robust_long that met only it, docs/results/robust/policies/robust_spec_*.pt), every other
# row by navrl_robust_long, and every robot of the self-play rows by robust_pool_seed0_selected;
# after each PPO update (its critic and the adversaries still learn) the actor takes 100
# minibatches from the labels of the last 30 iterations, every kind drawn equally. The self-play
# rows are denser than robust_long's (16 envs of 8 robots in a 10 m square) so that the
# multi-robot manners are taught there too. Half the self-play episodes are ring crossings, and
# selection keeps the best-scored validated iteration whose swap6 and circle hold 98% (session
# 34). Since session 38 the navigator starts fresh (only the adversaries load navrl_robust_long's),
# taught by session 33's iterated pursuit and lead specialists, the self-play labels 40% of each
# replay minibatch (docs/results.md "A fresh student ..."). ~15-20 min on 2 cores. Seeds 0 / 1 / 2
# (session 38): suite 47.0 / 47.3 / 45.5% (navrl_robust_long 43.7% on the same cells), swap6
# 99.7 / 98.5 / 97.2%, circle 99.8 / 100.0 / 99.8%; seed 0 ships as navrl_robust_dagger.
# Paths are relative to the repository root (run it from there):
#   navrl-train experiment=robust_dagger seed=0
defaults:
  - robust_long
  - override /schedule: constant
  - _self_

name: robust_dagger
init_from: navrl_robust_long
# A fresh navigator (session 37): only the adversaries start as navrl_robust_long's.
init_actors: [adversary]
iterations: 60
validation:
  every: 10
  # Keep the best-scored iteration among those that still validate >= 98% in swap6 and circle:
  # the adversarial gains come first only where the multi-robot manners held (session 34).
  scene_floor: 0.98
scene_rows:
  envs: 16
  navigators: 8
  wall_margin: 5.0  # 8 robots do not always fit 6 m inside the walls (an 8 m square)
  # Half the self-play episodes are ring crossings (radius 2.5-4 m, random centre, rotation and
  # spacing, goals antipodal), where all 8 robots meet at once (session 34: circle held 96-100%
  # in validation where plain random rows fell to 82-90% after iteration 20).
  ring_share: 0.5
teacher:
  routes:
    # Session 33's iterated specialists (routed bound 50.5%), which teach a fresh student best.
    pursuit: docs/results/robust/policies/robust_spec2_pursuit.pt
    lead: docs/results/robust/policies/robust_spec2_lead.pt
    blocker: docs/results/robust/policies/robust_spec_blocker.pt
    learned: navrl_robust_long
    walker: navrl_robust_long
    pool: navrl_robust_long
  # The self-play rows' teacher: the pool seed 0 policy holds circle 99.7% where
  # navrl_robust_long holds 98.6%, and the student keeps what its scene teacher has (session 35:
  # circle 99.3-99.7% where navrl_robust_long's labels left it at 96.7-98.7%).
  scene: docs/results/robust/policies/robust_pool_seed0_selected.pt
  weight: 1.0
  until: 1.0
  mode: imitate
  steps: 100
  replay: 30
  balance_kinds: true
  # The self-play rows' labels are 40% of each replay minibatch (an equal share is 1/7): a fresh
  # student's multi-robot manners come from them alone (sessions 37-38).
  scene_share: 0.4
