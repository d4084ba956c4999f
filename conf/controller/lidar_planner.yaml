# The oracle's predictive-sampling planner on the robot's own senses (LIDAR frames, goal, its
# velocity): deployable, unlike the oracle. People are the scan's narrow segments, their velocity
# their displacement since the previous frame; each is predicted as the worst of the generic models
# at its observed speed clamped to speed_bounds. navrl/baselines/lidar_planner.py.
defaults:
  - lidar_planner_schema
  - _self_

name: lidar_planner
n_speeds: 5          # candidate speeds over [v_min, v_max]
n_turns: 7           # candidate turn rates over [-omega_max, omega_max]
horizon_steps: 8     # prediction steps
prediction_dt: 0.2   # s per prediction step (1.6 s look-ahead)
models: [pursuit, lead, blocker, constant_velocity]   # the worst of these predictions is scored
collision_cost: 100.0
progress_weight: 1.0     # per m of progress towards the goal over the horizon
margin: 0.3              # m of clearance below which ...
clearance_weight: 2.0    # ... each m costs this much per s
segment_gap: 0.3         # m between neighbouring hits of one segment
max_obstacle_width: 0.8  # m; wider segments are static (walls, obstacles, a packed crowd)
half_size: [0.05, 0.2]   # m, a person's half size: half its segment's chord, clamped
max_tracks: 8            # the nearest segments tracked
static_points: 96        # the nearest static hits kept
speed_bounds: [0.5, 1.5] # m/s, a person's predicted speed: its observed speed clamped
moving_speed: 0.1        # m/s; slower people are taken to face the robot
nominal_weight: 1.0      # + this x the cost under constant velocity (the tie-break where all fail the worst case)
facing_twins: true       # the strategies' predictions also try each person facing the robot (heading unseen)
guide: null              # a navigator policy whose command is kept unless it scores guide_slack worse
guide_slack: 10.0        # ... than the best candidate (a collision costs collision_cost): a safety filter
guide_override: any      # any: override whenever it scores guide_slack worse; safe: only by a command no model sees collide
                         # safe_nominal: safe, or where the guide collides under constant velocity and the pick does not
                         # escape: only where no way out (each candidate after escape_steps of the guide's command) survives every model
escape_steps: 1          # prediction steps the guide's command is held before a way out (escape rule)
doomed_slack: null       # safe rules, where every command collides: the guide stands unless doomed_slack worse (null: always)
