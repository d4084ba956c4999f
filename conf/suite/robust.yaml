# @package suite
# The robustness suite's twelve adversary sets (navrl-study robust; docs/results.md): every
# controller meets each at tau = 1 on the same seeded episodes.
sets:
  # (a) co-trained adversaries of the policies shipped in December 2026, at the paper's literal
  # tau = 1 (1.5 m/s). Pinned copies (navrl/pretrained/suite/): re-shipping navrl_discrete & co.
  # does not change the suite.
  - {name: cotrained_discrete, kind: co-trained, adversary_policy: suite/cotrained_discrete}
  - {name: cotrained_linear, kind: co-trained, adversary_policy: suite/cotrained_linear}
  - {name: cotrained_sigmoid, kind: co-trained, adversary_policy: suite/cotrained_sigmoid}
  - {name: cotrained_robust, kind: co-trained, adversary_policy: suite/cotrained_robust}
  # (b) the authors' test adversaries: 1 m/s, perception sigma 1.0 / 0.5 / 0.8 m (rho^2 = 1/sigma^2)
  - name: authors_test
    kind: authors
    adversary_policy: suite/cotrained_discrete
    max_speed: 1.0
    rho2: {chasing: 1.0, blocking: 4.0, crossing: 1.5625, "*": 1.0}
  # (c) scripted adversaries with exact positions (navrl/game/scripted.py)
  - {name: pursuit_1.0, kind: scripted, adversary_policy: pursuit, max_speed: 1.0}
  - {name: pursuit_1.5, kind: scripted, adversary_policy: pursuit, max_speed: 1.5}
  - {name: lead_1.0, kind: scripted, adversary_policy: lead, max_speed: 1.0}
  - {name: lead_1.5, kind: scripted, adversary_policy: lead, max_speed: 1.5}
  - {name: blocker_1.0, kind: scripted, adversary_policy: blocker, max_speed: 1.0}
  - {name: blocker_1.5, kind: scripted, adversary_policy: blocker, max_speed: 1.5}
  # (d) a standing crowd: 5 motionless 0.4 m squares where the paradigm places adversaries
  - {name: standing_crowd, kind: crowd, adversary_policy: still, n_adversaries: 5}
