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
- swap6
- circle
controller_options: {}
episodes: 200
seed: 0
time_limit: 60.0
adversary_policy: suite/cotrained_discrete
adversary_deterministic: false
navigator_deterministic: true
tau: 1.0
n_adversaries: null
start_jitter: 0.1
v_ref: 1.0
ci_level: 0.95
bootstrap_samples: 2000
keep_rows: 1
figures: true
gif: false
gif_stride: 2
footprint_every: 1.0
reward_logs:
  discrete:
  - navrl/pretrained/navrl_discrete.history.csv
  - docs/runs/discrete_tuned_s1/history.csv
  linear:
  - navrl/pretrained/navrl_linear.history.csv
  sigmoid:
  - navrl/pretrained/navrl_sigmoid.history.csv
device: cpu
