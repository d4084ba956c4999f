env:
  dt: 0.1
  max_steps: 200
  arena:
    size: 20.0
    obstacles: []
  limits:
    navigator_half_size: 0.1
    navigator_v_min: 0.0
    navigator_v_max: 1.0
    navigator_omega_max: 1.0
    adversary_omega_max: 1.0
  lidar:
    n_beams: 360
    max_range: 3.5
    n_frames: 3
    noise_std: 0.0
    dropout: 0.0
    cull: true
    cull_compiled_min_pairs: 20480
    cull_eager_min_pairs: 384
    cull_compiled_rays: true
    cull_compiled_rays_min_pairs: 2048
  aggressiveness:
    max_speed:
    - 0.0
    - 1.5
    side:
    - 0.1
    - 0.4
    rho2:
    - 0.2
    - 1000.0
  rewards:
    progress_weight: 2.5
    goal_reward: 15.0
    goal_radius: 0.5
    collision_reward: -15.0
    angular_threshold: 1.05
    angular_weight: -0.1
    adversary_closing_weight: 2.5
    adversary_hit_reward: 15.0
    blocking_progress_weight: 2.5
    time_weight: 0.0
  adversary_crash: remove
  check_actions: true
  compile: true
  tune_allocator: true
  adversary_neighbors: null
  opponents:
    scripted_fraction: 0.5
    strategies:
    - pursuit
    - lead
    - blocker
    - walker
    tau_rehearsal: 0.25
    pool_fraction: 0.2
    pool_slots: 4
    speed_scale:
    - 0.6
    - 1.0
    lead_horizon: 3.0
    guard_distance:
    - 0.8
    - 2.0
    guard_spacing: 0.6
    charge_radius: 1.0
    arrive_gain: 1.5
    post_tolerance: 0.15
scenario:
  name: mixed
  layout: adversarial
  paradigms:
  - chasing
  - blocking
  - crossing
  n_navigators: 1
  n_adversaries: 3
  tau: 0.0
  goal_distance:
  - 4.0
  - 5.5
  chase_radius:
  - 1.0
  - 2.0
  block_radius:
  - 1.0
  - 2.0
  block_spread: 1.5708
  cross_fraction: 0.75
  cross_spread: 3.0
  circle_radius: 4.0
  ring_share: 0.0
  ring_radius:
  - 2.5
  - 4.0
  min_spacing: 0.3
  wall_margin: 1.0
schedule:
  name: constant
  horizon: 400.0
  unit: iterations
  temperature: 1.0
  center: null
  value: 1.0
  levels: 4
  min_success: 0.0
  smoothing: 0.9
  min_pace: 0.0
  gate: level
  slow_smoothing: 0.98
  max_progress: 0.05
algo:
  name: ppo_tuned
  horizon: 64
  gamma: 0.99
  lmbda: 0.95
  minibatch_size: 1024
  epochs: 3
  clip_epsilon: 0.2
  lr: 0.0003
  entropy_coeff: 0.001
  critic_coeff: 0.5
  max_grad_norm: 0.5
  normalize_advantage: true
  navigator_advantage_groups: batch
  train_adversaries: true
  adversary_lr_scale: 1.0
  adversary_train_until: 1.0
  max_nonfinite_updates: 10
model:
  conv_channels: 32
  conv1_kernel: 5
  conv1_stride: 2
  conv1_padding: 1
  conv2_kernel: 3
  conv2_stride: 2
  conv2_padding: 1
  lidar_fc: 256
  hidden: 128
  init_log_std: 0.0
  adversary_network: mlp
  adversary_hidden: 128
  adversary_layers: 2
  precision: fp32
  privileged_critic: true
  privileged_actor: false
  conv_channels_last: true
collector:
  kind: local
  workers: 1
  envs_per_worker: 64
  device: cpu
  launcher: mp
  backend: gloo
  tcp_port: 10003
  slurm:
    partition: cpu
    timeout_min: 60
    cpus_per_task: 8
    gpus_per_node: 0
    mem_gb: 16
logger:
  backend: csv
  project: navrl
  log_every: 1
name: robust_dagger
seed: 0
iterations: 60
checkpoint_every: 10
eval_episodes: 200
resume: null
init_from: navrl_robust_long
init_actors:
- adversary
threads: 0
train_device: cpu
validation:
  every: 10
  start_tau: 1.0
  opponents:
  - pursuit
  - lead
  - blocker
  - still
  max_speed: 1.0
  episodes: 48
  scenes:
  - swap6
  - circle
  scene_navigators: 8
  scene_episodes: 32
  scene_jitter: 0.1
  scene_floor: 0.98
  scene_time_ceiling: null
  later_margin: 0.0
  time_limit: 25.0
  scene_time_limit: 60.0
  seed: 31337
scene_rows:
  envs: 16
  layout: random
  navigators: 8
  wall_margin: 5.0
  horizon: 64
  loss_weight: 0.5
  ring_share: 0.5
  ring_radius:
  - 2.5
  - 4.0
pool:
  every: 50
  league: []
teacher:
  controller: null
  routes:
    learned: navrl_robust_long
    pursuit: docs/results/robust/policies/robust_spec2_pursuit.pt
    lead: docs/results/robust/policies/robust_spec2_lead.pt
    blocker: docs/results/robust/policies/robust_spec_blocker.pt
    still: null
    walker: navrl_robust_long
    pool: navrl_robust_long
  weight: 1.0
  until: 1.0
  mode: imitate
  steps: 100
  replay: 30
  balance_kinds: true
  scene_share: 0.4
  scene: docs/results/robust/policies/robust_pool_seed0_selected.pt
