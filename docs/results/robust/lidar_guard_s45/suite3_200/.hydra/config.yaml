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
    cull_compiled_min_pairs: 3584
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
  compile: false
  tune_allocator: true
  adversary_neighbors: null
  opponents:
    scripted_fraction: 0.0
    strategies:
    - pursuit
    - lead
    - blocker
    tau_rehearsal: 0.0
    pool_fraction: 0.0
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
    ambush_radius: 2.0
    zigzag_angle: 0.8
    zigzag_wavelength: 1.5
    shadow_distance: 1.0
    pincer_radius: 1.2
    orbit_radius: 0.5
    orbit_sweep: 0.7
    procedural:
      lead_time:
      - 0.0
      - 2.5
      goal_weight:
      - 0.0
      - 1.0
      ahead:
      - -0.5
      - 1.5
      flank:
      - -1.5
      - 1.5
      charge_radius:
      - 0.3
      - 1.5
      wait_share: 0.25
      wait_radius:
      - 1.5
      - 3.0
controllers:
- lidar_guard
scenarios:
- chasing
- blocking
- crossing
controller_options: {}
episodes: 200
seed: 0
time_limit: 60.0
adversary_policy: suite/cotrained_discrete
adversary_deterministic: false
navigator_deterministic: true
tau: 1.0
n_adversaries: null
start_jitter: 0.0
v_ref: 1.0
ci_level: 0.95
bootstrap_samples: 2000
keep_rows: 1
figures: true
gif: false
gif_stride: 2
footprint_every: 1.0
reward_logs: {}
device: cpu
kind: robust
sweep:
  max_speed:
  - 0.0
  - 0.25
  - 0.5
  - 0.75
  - 1.0
  - 1.25
  - 1.5
  side:
  - 0.1
  - 0.15
  - 0.2
  - 0.25
  - 0.3
  - 0.35
  - 0.4
  rho2:
  - 0.2
  - 1.0
  - 4.0
  - 16.0
  - 64.0
  - 250.0
  - 1000.0
  tau:
  - 0.0
  - 0.17
  - 0.33
  - 0.5
  - 0.67
  - 0.83
  - 1.0
  lidar_noise:
  - 0.0
  - 0.02
  - 0.05
  - 0.1
  - 0.15
  - 0.2
  - 0.3
  beam_dropout:
  - 0.0
  - 0.1
  - 0.2
  - 0.3
  - 0.4
  - 0.5
  - 0.6
  n_adversaries:
  - 1.0
  - 2.0
  - 3.0
  - 4.0
  - 5.0
  - 7.0
  - 9.0
parameters:
- max_speed
- side
- rho2
- tau
sweep_dir: null
row_key: ablation
reference_row: reference
best_response:
  frames: 200000
  seeds:
  - 0
  train_overrides:
  - algo=ppo_tuned
suite:
  sets:
  - name: cotrained_discrete
    kind: co-trained
    adversary_policy: suite/cotrained_discrete
    max_speed: null
    side: null
    rho2: {}
    n_adversaries: null
  - name: cotrained_linear
    kind: co-trained
    adversary_policy: suite/cotrained_linear
    max_speed: null
    side: null
    rho2: {}
    n_adversaries: null
  - name: cotrained_sigmoid
    kind: co-trained
    adversary_policy: suite/cotrained_sigmoid
    max_speed: null
    side: null
    rho2: {}
    n_adversaries: null
  - name: cotrained_robust
    kind: co-trained
    adversary_policy: suite/cotrained_robust
    max_speed: null
    side: null
    rho2: {}
    n_adversaries: null
  - name: authors_test
    kind: authors
    adversary_policy: suite/cotrained_discrete
    max_speed: 1.0
    side: null
    rho2:
      chasing: 1.0
      blocking: 4.0
      crossing: 1.5625
      '*': 1.0
    n_adversaries: null
  - name: pursuit_1.0
    kind: scripted
    adversary_policy: pursuit
    max_speed: 1.0
    side: null
    rho2: {}
    n_adversaries: null
  - name: pursuit_1.5
    kind: scripted
    adversary_policy: pursuit
    max_speed: 1.5
    side: null
    rho2: {}
    n_adversaries: null
  - name: lead_1.0
    kind: scripted
    adversary_policy: lead
    max_speed: 1.0
    side: null
    rho2: {}
    n_adversaries: null
  - name: lead_1.5
    kind: scripted
    adversary_policy: lead
    max_speed: 1.5
    side: null
    rho2: {}
    n_adversaries: null
  - name: blocker_1.0
    kind: scripted
    adversary_policy: blocker
    max_speed: 1.0
    side: null
    rho2: {}
    n_adversaries: null
  - name: blocker_1.5
    kind: scripted
    adversary_policy: blocker
    max_speed: 1.5
    side: null
    rho2: {}
    n_adversaries: null
  - name: standing_crowd
    kind: crowd
    adversary_policy: still
    max_speed: null
    side: null
    rho2: {}
    n_adversaries: 5
  only:
  - authors_test
  - pursuit_1.0
  - lead_1.0
  cache_dir: null
  recipes: {}
  from_results: []
  rename: {}
