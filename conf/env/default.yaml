# World and game constants (SI units). Paper values unless noted; see docs/paper_notes.md.
defaults:
  - env_schema
  - _self_

dt: 0.1            # control step, s
max_steps: 200     # time limit per episode in training (truncation), steps
# An adversary touching another adversary, a wall or an obstacle: "remove" (it leaves the world,
# the robot goes on; the authors' code) or "end_row" (the episode ends; the paper read literally).
adversary_crash: remove
check_actions: true
compile: true      # torch.compile the whole step (faster at every batch size measured)
tune_allocator: true  # glibc malloc keeps step-sized buffers (navrl/runtime.py): faster steps, no result change
# Adversaries observe the protagonist + their nearest `adversary_neighbors` other adversaries
# (null: all of them). Evaluation sets it to what a learned adversary policy was trained with.
adversary_neighbors: null
arena:
  size: 20.0       # side of the walled square arena centred at the origin, m
  obstacles: []    # list of {x, y, half_x, half_y, angle}
limits:
  navigator_half_size: 0.1   # 0.2 m square robot
  navigator_v_min: 0.0
  navigator_v_max: 1.0       # m/s, the authors' action box
  navigator_omega_max: 1.0   # rad/s
  adversary_omega_max: 1.0   # rad/s; adversary v_max comes from tau
lidar:
  n_beams: 360
  max_range: 3.5
  n_frames: 3
  noise_std: 0.0   # Gaussian range noise on every beam of each fresh scan, m (domain randomisation)
  dropout: 0.0     # probability that a beam reads "no return" (= max_range, as the deploy path maps it)
  cull: true       # test each beam only against the boxes it can hit (same readings as all boxes x all beams)
  cull_compiled_min_pairs: 3584   # compiled steps cull from this many (sensor, box) pairs; dense below (faster there)
  cull_eager_min_pairs: 384       # the same for eager scans (resets, env.compile=false)
  cull_compiled_rays: true        # the cull's walls, pair geometry and slab tests as torch.compile kernels (same readings)
  cull_compiled_rays_min_pairs: 2048  # ... from this many (sensor, box) pairs a scan (compiling costs ~3 s)
aggressiveness:    # [value at tau=0, value at tau=1], linear in between
  max_speed: [0.0, 1.5]
  side: [0.1, 0.4]
  rho2: [0.2, 1000.0]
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
  time_weight: 0.0   # reward per second under way, <= 0 (not in the paper; -0.5: waiting 20 s costs -10)
# Who drives a training row's adversaries (navrl/game/scripted.py). Both fractions 0: the learned
# adversaries everywhere and the curriculum's tau in every row (the paper's game).
opponents:
  scripted_fraction: 0.0   # rows whose adversaries play a scripted strategy (drawn per row at reset)
  strategies: [pursuit, lead, blocker]
  tau_rehearsal: 0.0       # rows whose tau is drawn from U[0, tau] at reset
  pool_fraction: 0.0       # rows whose adversaries are a past snapshot of the learned ones (pool.every)
  pool_slots: 4            # snapshots kept (oldest replaced first)
  speed_scale: [0.6, 1.0]  # scripted speed in training rows: v_max(tau) x U[speed_scale]
  lead_horizon: 3.0        # s, interception look-ahead
  guard_distance: [0.8, 2.0]  # m, blocker posts from the goal on the robot-goal line
  guard_spacing: 0.6       # m between blockers' posts
  charge_radius: 1.0       # m, a blocker charges a robot this close
  arrive_gain: 1.5         # 1/s, a blocker slows near its post
  post_tolerance: 0.15     # m, a blocker on its post faces the robot
  # Held-out strategies (sessions 39-40; conf/suite/heldout.yaml): no shipped recipe trains on them.
  ambush_radius: 2.0       # m, an ambusher waits until the robot is this close, then intercepts
  zigzag_angle: 0.8        # rad, a zigzag pursuer's largest heading offset
  zigzag_wavelength: 1.5   # m of closing distance per full swing
  shadow_distance: 1.0     # m, a shadow keeps this far ahead of the robot on its line to the goal
  pincer_radius: 1.2       # m, pincers take flank slots on a ring this wide around the robot, then charge
  orbit_radius: 0.5        # m, orbiters circle the robot this far out (session 42: at 0.9 m a robot that ignores them passed 81 / 48 / 100%)
  orbit_sweep: 0.7         # rad, an orbiter aims this far round the ring ahead of its bearing
  # The procedural family (session 41, a training strategy): each adversary of each row draws its
  # constants uniformly from these [low, high] ranges (navrl/game/scripted.py).
  procedural:
    lead_time: [0.0, 2.5]      # s it aims ahead of the robot ...
    goal_weight: [0.0, 1.0]    # ... along its velocity (0) or its straight line to the goal (1)
    ahead: [-0.5, 1.5]         # m further along the robot's goal line
    flank: [-1.5, 1.5]         # m sideways of it
    charge_radius: [0.3, 1.5]  # m, closer than this it charges the robot
    wait_share: 0.25           # adversaries that stand still facing the robot ...
    wait_radius: [1.5, 3.0]    # ... until it is this near (m)
