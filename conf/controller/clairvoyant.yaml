# A rollout planner whose model is the game itself (navrl/baselines/clairvoyant.py): each running
# episode is branched into copies of its exact state and every candidate command is played ahead
# against the cell's own adversaries (their networks or scripted strategies, fresh noise and
# sampled actions). A ceiling for what any controller of this robot can win in a set, not a
# deployable controller; it runs in navrl-eval / navrl-study cells only.
defaults:
  - clairvoyant_schema
  - _self_

name: clairvoyant
n_speeds: 5            # constant candidate speeds over [v_min, v_max]
n_turns: 7             # constant candidate turn rates over [-omega_max, omega_max]
horizon_steps: 24      # env steps played ahead (2.4 s at dt = 0.1 s)
commit_steps: [4, 24]  # each candidate holds its command this many steps, then heads for the goal
samples: 2             # rollouts per candidate (the adversaries' noise and sampled actions differ)
collision_cost: 100.0
arrival_bonus: 20.0
progress_weight: 1.0   # per m towards the goal over the horizon
margin: 0.2            # m of clearance below which ...
clearance_weight: 2.0  # ... each m costs this much per s
risk: mean             # a candidate's samples combined: mean, or worst (the costliest)
lidar_beams: 1         # the rollouts never read the robot's LIDAR
