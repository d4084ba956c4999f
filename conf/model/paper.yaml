# The paper's Fig. 2 navigator tower (authors' layer sizes) and the authors' adversary MLP.
defaults:
  - model_schema
  - _self_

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
# "bf16": autocast the LIDAR trunk (2-3x faster on CPUs with AVX512-BF16/AMX; see model_schema.py).
precision: fp32
# Asymmetric actor-critic: the navigator critic also reads the privileged state (adversarial games).
privileged_critic: false
# A ceiling row, never a robot: the navigator actor also reads every other agent's exact position
# and velocity (evaluation only; navrl-export refuses it).
privileged_actor: false
