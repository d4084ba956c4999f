# navrl-train: the paper's method (PPO along a path-following curriculum) on the Markov game.
defaults:
  - env: default
  - scenario: mixed
  - schedule: discrete
  - algo: ppo_paper
  - model: paper
  - collector: default
  - logger: csv
  - _self_
  - experiment: null
  - ablation: null  # a row of the ablation study (conf/ablation/, with experiment=ablation)

name: default
seed: 0
iterations: 100
checkpoint_every: 10
eval_episodes: 200
resume: null
# A shipped policy name or policy.pt whose actors start the run (fine-tuning); critics, optimisers,
# tau and counters start fresh. resume wins where both are given.
init_from: null
init_actors: [navigator, adversary]  # which of init_from's actors load ([adversary]: a fresh navigator)
threads: 0
train_device: cpu  # models, GAE, losses; collector.device is where envs step ("auto": cuda if present)

# Checkpoint selection (navrl/training/validation.py): every `every` iterations once the
# curriculum's tau >= start_tau, score the navigator on held-out episodes (scripted adversaries at
# max_speed in each paradigm, multi-robot scenes) and keep the best as checkpoints/best.pt and
# best_policy.pt. The training itself is unchanged (the validation has its own RNG).
validation:
  every: 0            # iterations; 0: off
  start_tau: 1.0
  opponents: [pursuit, lead, blocker, still]   # scripted strategies, or learned (the run's own)
  max_speed: 1.0      # m/s of the validation adversaries at tau = 1 (null: v_max at tau = 1)
  episodes: 48        # per opponent and paradigm
  scenes: [circle]    # multi-robot layouts: swap6, circle, random
  scene_navigators: 8
  scene_episodes: 32
  scene_jitter: 0.1   # m on each scene start (fixed layouts would replay one episode)
  # An iteration whose every scene validates at >= scene_floor outranks any that does not; the
  # score decides within each group (0: off, the score alone).
  scene_floor: 0.0
  # s: holding the floor also needs every scene's extra time <= this (null: off)
  scene_time_ceiling: null
  # Within a group, a later iteration scoring >= the group's best - later_margin is kept instead
  # (0: the best score; ties go to the later).
  later_margin: 0.0
  time_limit: 25.0    # s, adversarial episodes (goals 4-5.5 m away)
  scene_time_limit: 60.0  # s, multi-robot scenes (swap6 crosses 16 m)
  seed: 31337

# Self-play rows for the navigator (navrl/training/loop.py): `envs` extra envs of a multi-robot
# layout, every robot driven by the learned navigator, no adversaries (the DRLMACA setup, collected
# beside the game). Their samples join the navigator's PPO loss with their own critic, so the
# policy also learns manners among robots that avoid it back. 0 envs: off.
scene_rows:
  envs: 0
  layout: random      # random, circle, swap6
  navigators: 6
  wall_margin: 6.0    # m; starts and goals inside the central 8 m of the 20 m arena, where robots meet
  horizon: 64         # steps per scene env per iteration (episodes run on across iterations)
  loss_weight: 1.0
  # random layout: this share of the episodes is a ring crossing (starts on a ring of radius
  # U[ring_radius] m, random centre and rotation, goals antipodal: every robot meets every other)
  ring_share: 0.0
  ring_radius: [2.5, 4.0]

# Past snapshots of the learned adversaries (env.opponents.pool_fraction of the rows play one).
pool:
  every: 50           # iterations between snapshots (the oldest of env.opponents.pool_slots goes)
  # A league: other runs' adversaries (shipped names or policy .pt paths) in the first slots, never
  # replaced; the other pool_slots rotate snapshots. e.g. "pool.league=[navrl_discrete,runs/a/policy.pt]"
  league: []

# Imitation of a teacher controller on the navigator's own rows (DAgger-style): the teacher (e.g.
# the privileged `oracle` planner) labels each collected state with its command, and the actor's
# deterministic command is pulled towards it (squared error, each dim scaled by its range) with a
# weight that decays linearly from `weight` to 0 over the first `until` of the iterations. The
# actor still reads only LIDAR, goal and velocity. null: off.
teacher:
  controller: null    # a navrl-eval controller (oracle, oracle_lidar_range, cadrl, orca, ...) or a policy
  # Distillation of specialists: the rows whose adversaries are of a kind get that kind's teacher
  # (the same names as controller), e.g. teacher.routes.pursuit=runs/pursuit/policy.pt; the rows
  # no route takes get `controller`, or no imitation when it is null.
  routes: {learned: null, pursuit: null, lead: null, blocker: null, still: null, walker: null, ambush: null, cutoff: null, zigzag: null, team: null, shadow: null, pincer: null, procedural: null, orbit: null, mirror: null, pool: null}
  weight: 1.0
  until: 0.5
  # mix: imitation added to PPO's loss; imitate: the navigator actor learns from the teachers only
  # (no PPO objective or entropy bonus for it; its critic still learns), pure DAgger.
  mode: mix
  # Aggregated DAgger: steps > 0 keeps the labelled samples of the last `replay` iterations and
  # takes `steps` imitation-only minibatches from them after each PPO update (instead of an
  # imitation term in PPO's minibatches); balance_kinds: each draws every opponent kind equally.
  steps: 0
  replay: 20
  balance_kinds: false
  # With balance_kinds: the fraction of each replay minibatch taken from the self-play rows'
  # samples (the opponent kinds split the rest equally); null: an equal share, one kind among them.
  scene_share: null
  # The self-play rows' (scene_rows) teacher: a shipped policy or path/to/policy.pt, e.g. the one
  # init_from loads, so that the multi-robot manners are labelled too; null: no labels there.
  scene: null
  # The teacher of the self-play rows that are ring crossings (scene_rows.ring_share > 0), in place
  # of `scene` there, e.g. an assertive `scene` for swap-like layouts and a courteous one for rings
  # (session 42); null: `scene` labels every self-play row.
  scene_ring: null
  # A safety filter over the adversarial rows' teachers (controller and routes; not scene ones): a
  # planner with a guide option (lidar_planner) that keeps each teacher's command unless it scores
  # filter_options.guide_slack worse than its best, e.g. teacher.filter=lidar_planner
  # +teacher.filter_options.guide_slack=20 (the planner's conf/controller keys, not guide); null: off.
  filter: null
  filter_options: {}

hydra:
  run:
    dir: outputs/${name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${name}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.override_dirname}
  job:
    chdir: false
