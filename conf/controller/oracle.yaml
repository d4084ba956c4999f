# A predictive-sampling planner with the privileged state (exact poses, the adversaries' v_max and
# the scripted strategies' equations): the suite's ceiling row, not a deployable controller.
defaults:
  - oracle_schema
  - _self_

name: oracle
n_speeds: 5          # candidate speeds over [v_min, v_max]
n_turns: 7           # candidate turn rates over [-omega_max, omega_max]
horizon_steps: 8     # prediction steps
prediction_dt: 0.2   # s per prediction step (1.6 s look-ahead)
models: [pursuit, lead, blocker, constant_velocity]   # the worst of these predictions is scored
collision_cost: 100.0
progress_weight: 1.0     # per m of progress towards the goal over the horizon
margin: 0.3              # m of clearance below which ...
clearance_weight: 2.0    # ... each m costs this much per s
sensing: full            # full: every adversary; lidar_range: only those within env.lidar.max_range
