# As model/paper, with the paper's conv adversary network instead of the authors' MLP.
defaults:
  - paper
  - _self_

adversary_network: conv
