# @package suite
# Held-out strategies (sessions 39-40): hand-written adversaries that no shipped recipe trains
# against (navrl/game/scripted.py's HELD_OUT_STRATEGIES), all at the robot's own speed (1 m/s),
# exact positions, tau = 1 sizes. They ask whether robustness carries to strategies never met:
#   navrl-study robust suite=heldout "controllers=[navrl_robust_dagger,cadrl,orca]" \
#     "scenarios=[chasing,blocking,crossing]" episodes=200
sets:
  # waits facing the robot until it is within env.opponents.ambush_radius, then intercepts
  - {name: ambush_1.0, kind: held-out, adversary_policy: ambush, max_speed: 1.0}
  # intercepts the robot's straight line to its goal (its intention, not its velocity)
  - {name: cutoff_1.0, kind: held-out, adversary_policy: cutoff, max_speed: 1.0}
  # pursuit on a weaving heading (env.opponents.zigzag_angle, zigzag_wavelength)
  - {name: zigzag_1.0, kind: held-out, adversary_policy: zigzag, max_speed: 1.0}
  # a mixed team: adversary j plays pursuit, lead, blocker (j mod 3), with the scenario's count ...
  - {name: team_1.0, kind: held-out, adversary_policy: team, max_speed: 1.0}
  # ... and five of them (two pursuers, two interceptors, a blocker)
  - {name: team5_1.0, kind: held-out, adversary_policy: team, max_speed: 1.0, n_adversaries: 5}
  # a goalkeeper post that moves with the robot, env.opponents.shadow_distance ahead on its goal line (session 40)
  - {name: shadow_1.0, kind: held-out, adversary_policy: shadow, max_speed: 1.0}
  # flank slots on a ring of env.opponents.pincer_radius around the robot, then a charge (session 40)
  - {name: pincer_1.0, kind: held-out, adversary_policy: pincer, max_speed: 1.0}
  # circles the robot on a ring of env.opponents.orbit_radius, crossing its way (session 41)
  - {name: orbit_1.0, kind: held-out, adversary_policy: orbit, max_speed: 1.0}
  # heads for the robot's reflection through its goal, they meet at the goal; charges within env.opponents.charge_radius (session 41-42)
  - {name: mirror_1.0, kind: held-out, adversary_policy: mirror, max_speed: 1.0}
  # the procedural family (env.opponents.procedural, session 42): every adversary of every episode
  # draws its own post from continuous ranges, so the set is many strategies, none hand-picked.
  # It is a training strategy, but no shipped recipe trains on it.
  - {name: procedural_1.0, kind: held-out, adversary_policy: procedural, max_speed: 1.0}
